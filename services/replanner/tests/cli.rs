//! `react-replanner` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-replanner"),
        &["--tolerance=0"],
        "--tolerance 0 must be positive",
    );
}
