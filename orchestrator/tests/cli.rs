//! `react`'s own commands on bad input: one line on stderr, non-zero exit.

use std::process::Command;

fn react(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_react"))
        .args(args)
        .output()
        .expect("run react")
}

fn one_line_error(out: &std::process::Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("react: error: ") && stderr.contains(expected),
        "{stderr}"
    );
}

#[test]
fn inspecting_a_missing_or_foreign_file_is_a_clear_error() {
    one_line_error(
        &react(&["inspect", "/nonexistent.mcap"]),
        "/nonexistent.mcap: cannot read",
    );
    let path = std::env::temp_dir().join(format!("not-mcap-{}.mcap", std::process::id()));
    std::fs::write(&path, b"hello, this is not a recording").unwrap();
    one_line_error(
        &react(&["inspect", path.to_str().unwrap()]),
        "not an MCAP file",
    );
    one_line_error(
        &react(&["echo", path.to_str().unwrap()]),
        "not an MCAP file",
    );
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_options_are_refused() {
    one_line_error(
        &react(&["replay", "x.mcap", "--namespace", "ok", "--rate=-1"]),
        "--rate -1",
    );
    one_line_error(
        &react(&["record", "--namespace", "Bad Id", "-o", "/tmp/x.mcap"]),
        "invalid run id",
    );
}

#[test]
fn the_built_in_graph_is_known_by_name() {
    // A graph that does not exist under that name is neither a file nor built in.
    one_line_error(&react(&["run", "no-such-graph"]), "built-in graphs: pipe");
}
