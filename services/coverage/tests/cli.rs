//! `react-coverage` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-coverage"),
        &["helix", "--radius=0"],
        "radius 0 must be positive",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-coverage"),
        &["helix", "--axis-start=1,1,1", "--axis-end=1,1,1"],
        "coincide",
    );
}
