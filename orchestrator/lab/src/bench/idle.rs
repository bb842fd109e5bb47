//! CPU use of a graph with nothing to do: every service up and blocked on its WaitSet, only
//! heartbeats flowing.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::BenchError;
use crate::Error;

/// A graph of five services and the recorder without a sim: nothing ever moves.
const IDLE_GRAPH: &str = r#"
[graph]
name = "idle"

[[node]]
id = "mapping"
run = "react-mapping"

[[node]]
id = "coverage"
run = "react-coverage"
args = ["--source", "helix"]

[[node]]
id = "tether"
run = "react-tether"

[[node]]
id = "replanner"
run = "react-replanner"

[[node]]
id = "control"
run = "react-control"

[record]
path = "{tmp}/idle.mcap"
"#;

pub fn run(seconds: f64, json: bool) -> Result<(), Error> {
    if !(seconds.is_finite() && seconds >= 1.0) {
        return Err(BenchError::WindowTooShort { seconds }.into());
    }
    let dir = std::env::temp_dir().join(format!("react-bench-idle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(Error::Os)?;
    let graph = dir.join("idle.toml");
    std::fs::write(
        &graph,
        IDLE_GRAPH.replace("{tmp}", &dir.display().to_string()),
    )
    .map_err(Error::Os)?;
    let exe = std::env::current_exe().map_err(Error::Os)?;
    let run_id = format!("idle-{}", std::process::id());
    let mut react = Command::new(&exe)
        .args([
            "run",
            &graph.display().to_string(),
            "--run-id",
            &run_id,
            "--duration",
        ])
        .arg(format!("{}", seconds + 30.0))
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(Error::Os)?;
    let result = measure(react.id(), seconds);
    // SAFETY: plain kill(2) of our own child.
    unsafe { libc::kill(react.id() as i32, libc::SIGTERM) };
    let _ = react.wait();
    let _ = std::fs::remove_dir_all(&dir);
    let (processes, percent, elapsed) = result?;
    if json {
        println!(
            "{}",
            serde_json::json!({ "processes": processes, "window_s": elapsed, "cpu_percent_of_one_core": percent })
        );
    } else {
        println!(
            "idle graph: {processes} processes over {elapsed:.1} s use {percent:.2} % of one core in total"
        );
    }
    Ok(())
}

/// The CPU share (% of one core) that the `react run` process `react_pid` and its children
/// use over `seconds`, once at least six are up and settled: the processes counted, the share
/// and the window (s).
fn measure(react_pid: u32, seconds: f64) -> Result<(usize, f64, f64), Error> {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut pids = Vec::new();
    while pids.len() < 6 {
        if Instant::now() > deadline {
            return Err(BenchError::IdleGraphDown { pids }.into());
        }
        std::thread::sleep(Duration::from_millis(100));
        pids = children_of(react_pid);
    }
    // Let start-up work (SDF sampling, plan publishing) finish.
    std::thread::sleep(Duration::from_secs(2));
    pids.push(react_pid);
    let ticks = |pids: &[u32]| -> Result<Vec<u64>, BenchError> {
        pids.iter()
            .map(|&pid| cpu_ticks(pid).ok_or(BenchError::NodeExited { pid }))
            .collect()
    };
    let before = ticks(&pids)?;
    let started = Instant::now();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let elapsed = started.elapsed().as_secs_f64();
    let after = ticks(&pids)?;
    // A node restarted under the same pid cannot be told apart, but its ticks start
    // again from zero: fewer ticks than before is a restart, never a figure.
    let mut used = 0;
    for ((a, b), pid) in after.iter().zip(&before).zip(&pids) {
        used += a
            .checked_sub(*b)
            .ok_or(BenchError::NodeRestarted { pid: *pid })?;
    }
    let ticks_per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    let percent = used as f64 / ticks_per_s / elapsed * 100.0;
    if !percent.is_finite() || percent > 100.0 * pids.len() as f64 {
        return Err(BenchError::ImpossibleCpuShare { percent }.into());
    }
    Ok((pids.len(), percent, elapsed))
}

/// Direct children of `parent`, from /proc.
fn children_of(parent: u32) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if stat_fields(pid).and_then(|f| f.get(1).and_then(|p| p.parse::<u32>().ok()))
            == Some(parent)
        {
            found.push(pid);
        }
    }
    found
}

/// The fields of /proc/PID/stat after the command name, starting with the state.
fn stat_fields(pid: u32) -> Option<Vec<String>> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after_name = &stat[stat.rfind(')')? + 2..];
    Some(after_name.split_whitespace().map(str::to_string).collect())
}

/// User plus system CPU time of a process, in clock ticks; `None` once it is gone.
fn cpu_ticks(pid: u32) -> Option<u64> {
    let f = stat_fields(pid)?;
    // utime and stime are fields 14 and 15 of stat, 11 and 12 after the state; a zombie
    // (state Z) has exited.
    if f.first().is_some_and(|state| state == "Z") {
        return None;
    }
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}
