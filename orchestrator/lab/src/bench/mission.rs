//! A long lockstep mission for benchmarks: the built-in pipe mission with its helix wound
//! many times, every process in the loop, recorded and read back.

use react_recording::mcap_read::{Loaded, RecordedMessage};

use super::{BenchError, undisturbed};
use crate::Error;

/// Runs the built-in pipe graph with a helix of `turns` turns (instead of two) and returns
/// its recording.
pub fn run_long_pipe_mission(turns: u32) -> Result<Loaded, Error> {
    let exe = std::env::current_exe().map_err(Error::CurrentExe)?;
    let (_, text) = react_supervisor::graph::source_text(std::path::Path::new("pipe"))?;
    let long = text.replace(r#""--turns", "2""#, &format!(r#""--turns", "{turns}""#));
    if long == text {
        return Err(BenchError::NoHelixToLengthen.into());
    }
    let dir = std::env::temp_dir();
    let graph = dir.join(format!("react-bench-mission-{}.toml", std::process::id()));
    std::fs::write(&graph, long).map_err(|source| Error::Io {
        path: graph.clone(),
        source,
    })?;
    let record = dir.join(format!("react-bench-mission-{}.mcap", std::process::id()));
    let out = std::process::Command::new(&exe)
        .arg("run")
        .arg(&graph)
        .args(["--json", "--record"])
        .arg(&record)
        .output()
        .map_err(|source| Error::Spawn {
            command: "react run",
            source,
        })?;
    let _ = std::fs::remove_file(&graph);
    if !out.status.success() {
        let _ = std::fs::remove_file(&record);
        return Err(BenchError::MissionFailed {
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        }
        .into());
    }
    if let Err(e) = undisturbed(String::from_utf8_lossy(&out.stdout).trim()) {
        let _ = std::fs::remove_file(&record);
        return Err(e);
    }
    let loaded = react_recording::mcap_read::load(&record);
    let _ = std::fs::remove_file(&record);
    loaded.map_err(Error::from)
}

/// The recorded messages on `topic`, in order.
pub fn on<'a>(loaded: &'a Loaded, topic: &str) -> Vec<&'a RecordedMessage> {
    loaded
        .messages
        .iter()
        .filter(|m| m.topic == topic)
        .collect()
}
