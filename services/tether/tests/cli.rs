//! `react-tether` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use std::process::Command;

fn refused(args: &[&str], expected: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_react-tether"))
        .args(args)
        .env("REACT_NAMESPACE", "cli-test")
        .output()
        .expect("run react-tether");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} accepted");
    assert!(
        stderr.contains(expected),
        "{args:?}: '{expected}' not in: {stderr}"
    );
}

#[test]
fn bad_arguments_are_refused() {
    refused(&["--delta=0"], "--delta 0 must be positive");
    refused(&["--anchor=1,x,2"], "'x' is not a number");
    refused(
        &["--resume", "/nonexistent/tether.csv"],
        "/nonexistent/tether.csv: cannot read",
    );
}
