//! `react-sim` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use std::process::Command;

fn refused(args: &[&str], expected: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_react-sim"))
        .args(args)
        .env("REACT_NAMESPACE", "cli-test")
        .output()
        .expect("run react-sim");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} accepted");
    assert!(
        stderr.contains(expected),
        "{args:?}: '{expected}' not in: {stderr}"
    );
}

#[test]
fn bad_arguments_are_refused() {
    refused(&["--dt=0"], "--dt 0 must be in (0, 1] s");
    refused(&["--start=1,2"], "expected x,y,z");
}
