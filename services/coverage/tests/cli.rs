//! `react-coverage` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    let program = env!("CARGO_BIN_EXE_react-coverage");
    assert_cli_refused(
        program,
        &["--source", "helix", "--radius=0"],
        "radius 0 must be positive",
    );
    assert_cli_refused(
        program,
        &[
            "--source",
            "helix",
            "--axis-start=1,1,1",
            "--axis-end=1,1,1",
        ],
        "coincide",
    );
    assert_cli_refused(program, &["--source", "fc-planner"], "needs --file");
    let bad = std::env::temp_dir().join(format!("react-coverage-cli-{}.txt", std::process::id()));
    std::fs::write(
        &bad,
        "TIMESTAMP: 0, X: 1, Y: 2, Z: 3, PITCH: 0, YAW: 0\nTIMESTAMP: 0.1, X: 1\n",
    )
    .unwrap();
    assert_cli_refused(
        program,
        &["--source", "fc-planner", "--file", bad.to_str().unwrap()],
        &format!("{}:2: 2 fields", bad.display()),
    );
    assert_cli_refused(
        program,
        &["--source", "viewpoints", "--scene", "scene:nope"],
        "unknown scene 'nope'",
    );
    std::fs::remove_file(&bad).unwrap();
}
