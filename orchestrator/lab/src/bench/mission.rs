//! A long lockstep mission for benchmarks: the built-in pipe mission with its helix wound
//! many times, every process in the loop, recorded and read back.

use react_recording::mcap_read::{Loaded, RecordedMessage};

use super::undisturbed;

/// Runs the built-in pipe graph with a helix of `turns` turns (instead of two) and returns
/// its recording.
pub fn run_long_pipe_mission(turns: u32) -> Result<Loaded, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find react: {e}"))?;
    let (_, text) = react_supervisor::graph::source_text(std::path::Path::new("pipe"))?;
    let long = text.replace(r#""--turns", "2""#, &format!(r#""--turns", "{turns}""#));
    if long == text {
        return Err("the built-in pipe graph no longer has a two-turn helix to lengthen".into());
    }
    let dir = std::env::temp_dir();
    let graph = dir.join(format!("react-bench-mission-{}.toml", std::process::id()));
    std::fs::write(&graph, long).map_err(|e| format!("{}: {e}", graph.display()))?;
    let record = dir.join(format!("react-bench-mission-{}.mcap", std::process::id()));
    let out = std::process::Command::new(&exe)
        .arg("run")
        .arg(&graph)
        .args(["--json", "--record"])
        .arg(&record)
        .output()
        .map_err(|e| format!("react run: {e}"))?;
    let _ = std::fs::remove_file(&graph);
    if !out.status.success() {
        let _ = std::fs::remove_file(&record);
        return Err(format!(
            "react run: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    if let Err(e) = undisturbed(String::from_utf8_lossy(&out.stdout).trim()) {
        let _ = std::fs::remove_file(&record);
        return Err(e);
    }
    let loaded = react_recording::mcap_read::load(&record);
    let _ = std::fs::remove_file(&record);
    loaded
}

/// The recorded messages on `topic`, in order.
pub fn on<'a>(loaded: &'a Loaded, topic: &str) -> Vec<&'a RecordedMessage> {
    loaded
        .messages
        .iter()
        .filter(|m| m.topic == topic)
        .collect()
}
