//! `react-mapping` refuses bad arguments with a clear error and a non-zero exit, before it
//! touches the bus.

use react_e2e::assert_cli_refused;

#[test]
fn bad_arguments_are_refused() {
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-mapping"),
        &["--scene", "nope"],
        "--scene 'nope'",
    );
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-mapping"),
        &["--voxel=0"],
        "--voxel 0 must be positive",
    );
    let broken = std::env::temp_dir().join(format!("react-mapping-cli-{}.ply", std::process::id()));
    std::fs::write(
        &broken,
        "ply\nformat ascii 1.0\nelement vertex 1\nend_header\n",
    )
    .unwrap();
    assert_cli_refused(
        env!("CARGO_BIN_EXE_react-mapping"),
        &["--scene", broken.to_str().unwrap()],
        "the vertex element lacks x, y or z",
    );
    std::fs::remove_file(&broken).unwrap();
}
