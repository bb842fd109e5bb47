//! Bad input is one clear line on stderr and a non-zero exit, with nothing left running.

use react_e2e::*;

fn assert_refused(args: &[&str], expected: &[&str]) {
    let out = run_react(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "accepted {args:?}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr}");
    assert!(lines[0].starts_with("react: error: "), "{stderr}");
    for part in expected {
        assert!(lines[0].contains(part), "'{part}' missing from: {stderr}");
    }
}

fn graph_with(dir: &TempDir, body: &str) -> String {
    dir.write("graph.toml", &format!("[graph]\nname = \"bad\"\n{body}"))
        .display()
        .to_string()
}

#[test]
fn a_malformed_graph_file_names_the_file_and_line() {
    let dir = TempDir::new("bad-toml");
    let graph = graph_with(
        &dir,
        "[[node]]\nid = \"sim\"\nrun = \"react-sim\"\nargs = [\"unclosed\"\n",
    );
    assert_refused(&["run", &graph], &[&graph, ":6:"]);
}

#[test]
fn an_unknown_node_command_is_refused_before_anything_starts() {
    let dir = TempDir::new("bad-command");
    let graph = graph_with(
        &dir,
        "[[node]]\nid = \"sim\"\nrun = \"react-sim\"\n[[node]]\nid = \"x\"\nrun = \"no-such-service\"\n",
    );
    let id = run_id("bad-command");
    assert_refused(
        &["run", &graph, "--run-id", &id],
        &[&graph, "node 'x'", "'no-such-service' not found"],
    );
    assert!(processes_of_run(&id).is_empty());
    assert!(leftover_files(&id).is_empty());
}

#[test]
fn duplicate_node_ids_are_refused() {
    let dir = TempDir::new("bad-dup");
    let graph = graph_with(
        &dir,
        "[[node]]\nid = \"sim\"\nrun = \"react-sim\"\n[[node]]\nid = \"sim\"\nrun = \"react-tether\"\n",
    );
    assert_refused(&["run", &graph], &[&graph, "duplicate node id 'sim'"]);
}

#[test]
fn an_unwritable_recording_path_is_refused_before_anything_starts() {
    let dir = TempDir::new("bad-record");
    let graph = graph_with(&dir, "[[node]]\nid = \"sim\"\nrun = \"react-sim\"\n");
    // A folder that cannot exist: its parent is a regular file.
    let blocker = dir.write("file", "");
    let record = blocker.join("out.mcap").display().to_string();
    let id = run_id("bad-record");
    assert_refused(
        &["run", &graph, "--run-id", &id, "--record", &record],
        &[&record],
    );
    assert!(processes_of_run(&id).is_empty());
    assert!(leftover_files(&id).is_empty());
}

#[test]
fn a_missing_graph_file_and_a_bad_run_id_are_refused() {
    assert_refused(
        &["run", "/nonexistent/graph.toml"],
        &["/nonexistent/graph.toml", "cannot read"],
    );
    let dir = TempDir::new("bad-id");
    let graph = graph_with(&dir, "[[node]]\nid = \"sim\"\nrun = \"react-sim\"\n");
    assert_refused(
        &["run", &graph, "--run-id", "Not Valid"],
        &["invalid run id 'Not Valid'"],
    );
}
