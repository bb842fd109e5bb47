//! `react-sim` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-sim"),
        &["--dt=0"],
        "--dt 0 must be in (0, 1] s",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-sim"),
        &["--start=1,2"],
        "expected x,y,z",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-sim"),
        &["--cable"],
        "--tether-length",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-sim"),
        &[
            "--scene",
            "pipe",
            "--cable",
            "--tether-length",
            "5",
            "--friction=-1",
        ],
        "--friction -1 must not be negative",
    );
}
