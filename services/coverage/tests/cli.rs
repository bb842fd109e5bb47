//! `react-coverage` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use std::process::Command;

fn refused(args: &[&str], expected: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_react-coverage"))
        .args(args)
        .env("REACT_NAMESPACE", "cli-test")
        .output()
        .expect("run react-coverage");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} accepted");
    assert!(
        stderr.contains(expected),
        "{args:?}: '{expected}' not in: {stderr}"
    );
}

#[test]
fn bad_arguments_are_refused() {
    refused(&["helix", "--radius=0"], "radius 0 must be positive");
    refused(
        &["helix", "--axis-start=1,1,1", "--axis-end=1,1,1"],
        "coincide",
    );
}
