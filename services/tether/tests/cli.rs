//! `react-tether` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-tether"),
        &["--delta=0"],
        "--delta 0 must be positive",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-tether"),
        &["--anchor=1,x,2"],
        "'x' is not a number",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-tether"),
        &["--resume", "/nonexistent/tether.csv"],
        "/nonexistent/tether.csv: cannot read",
    );
}
