//! `react-mapping` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use std::process::Command;

fn refused(args: &[&str], expected: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_react-mapping"))
        .args(args)
        .env("REACT_NAMESPACE", "cli-test")
        .output()
        .expect("run react-mapping");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} accepted");
    assert!(
        stderr.contains(expected),
        "{args:?}: '{expected}' not in: {stderr}"
    );
}

#[test]
fn bad_arguments_are_refused() {
    refused(&["--scene", "nope"], "--scene 'nope'");
    refused(&["--voxel=0"], "--voxel 0 must be positive");
}
