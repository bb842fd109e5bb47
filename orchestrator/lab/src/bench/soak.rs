//! `react bench soak`: the pipe graph in real time for a long while (30 min by default),
//! sampling every process's resident memory and open file descriptors and the run's files in
//! /dev/shm and the iceoryx2 root. A leak shows as growth quarter after quarter of the run, a
//! cache that fills as levelling off; the figures go into `docs/benchmarks.md`.
//!
//! The mission is the built-in pipe mission with its helix wound far more often than the run
//! can fly, so the graph is busy (tracking, wrapping, recovering, recording) throughout.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use shared_types::Namespace;

use super::BenchError;
use crate::Error;

/// One look at the run.
#[derive(Debug, Clone, Default)]
struct Sample {
    at: Duration,
    /// Resident memory (kB) and open descriptors per process, by node id.
    rss_kb: BTreeMap<String, u64>,
    fds: BTreeMap<String, u64>,
    /// Files of the run's namespace.
    files: u64,
}

pub fn run(minutes: f64, every: f64, json: bool) -> Result<(), Error> {
    if !(minutes.is_finite() && minutes > 0.0 && every.is_finite() && every > 0.0) {
        return Err(BenchError::SoakNotPositive.into());
    }
    let duration = Duration::from_secs_f64(minutes * 60.0);
    let exe = std::env::current_exe().map_err(Error::CurrentExe)?;
    let (_, text) = react_supervisor::graph::source_text(Path::new("pipe"))?;
    let soak = text
        .replace(r#""--turns", "2""#, r#""--turns", "400""#)
        .replace(r#"clock = "lockstep""#, r#"clock = "realtime""#);
    if !soak.contains(r#""--turns", "400""#) || !soak.contains(r#"clock = "realtime""#) {
        return Err(BenchError::SoakGraphUnmade.into());
    }
    let dir = std::env::temp_dir();
    let id = std::process::id();
    let graph = dir.join(format!("react-soak-{id}.toml"));
    let record = dir.join(format!("react-soak-{id}.mcap"));
    std::fs::write(&graph, soak).map_err(|source| Error::Io {
        path: graph.clone(),
        source,
    })?;
    let run_id = format!("soak-{id}");
    let namespace = Namespace::new(&run_id)?;
    let mut child = std::process::Command::new(&exe)
        .arg("run")
        .arg(&graph)
        .args(["--run-id", &run_id, "--json", "--record"])
        .arg(&record)
        .args(["--duration", &format!("{}", duration.as_secs_f64())])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .map_err(|source| Error::Spawn {
            command: "react run",
            source,
        })?;
    let react_pid = child.id();
    let started = Instant::now();
    let progress = indicatif::ProgressBar::new(duration.as_secs());
    let mut samples = Vec::new();
    loop {
        std::thread::sleep(Duration::from_secs_f64(every));
        if child.try_wait().map_err(Error::Os)?.is_some() {
            break;
        }
        samples.push(sample(started.elapsed(), react_pid, &run_id, &namespace));
        progress.set_position(started.elapsed().as_secs().min(duration.as_secs()));
    }
    progress.finish_and_clear();
    let out = child.wait_with_output().map_err(Error::Os)?;
    let _ = std::fs::remove_file(&graph);
    let recorded = std::fs::metadata(&record).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&record);
    let report = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if !out.status.success() {
        return Err(BenchError::SoakFailed { report }.into());
    }
    super::undisturbed(&report)?;
    let left = namespace.leftover_files().len();
    print_report(&samples, recorded, left, &report, json);
    Ok(())
}

fn sample(at: Duration, react_pid: u32, run_id: &str, namespace: &Namespace) -> Sample {
    let mut sample = Sample {
        at,
        files: namespace.leftover_files().len() as u64,
        ..Sample::default()
    };
    let mut processes = shared_types::namespace::processes_of_run(run_id);
    processes.push((react_pid, "react".into()));
    for (pid, node) in processes {
        let proc = Path::new("/proc").join(pid.to_string());
        let rss = std::fs::read_to_string(proc.join("status"))
            .ok()
            .and_then(|status| {
                status
                    .lines()
                    .find_map(|l| l.strip_prefix("VmRSS:"))
                    .and_then(|v| v.split_whitespace().next()?.parse().ok())
            });
        let fds = std::fs::read_dir(proc.join("fd")).map(|d| d.count() as u64);
        if let (Some(rss), Ok(fds)) = (rss, fds) {
            sample.rss_kb.insert(node.clone(), rss);
            sample.fds.insert(node, fds);
        }
    }
    sample
}

/// The median of each quarter of a series (a short series repeats samples): a leak grows
/// quarter after quarter, a cache that fills levels off.
fn quarters(values: &[u64]) -> [u64; 4] {
    let median = |part: &[u64]| {
        let mut part = part.to_vec();
        part.sort_unstable();
        part[part.len() / 2]
    };
    let n = values.len();
    std::array::from_fn(|q| {
        let start = (q * n / 4).min(n - 1);
        let end = ((q + 1) * n / 4).max(start + 1);
        median(&values[start..end])
    })
}

fn print_report(samples: &[Sample], recorded: u64, left: usize, run: &str, json: bool) {
    let Some(last) = samples.last() else {
        eprintln!("react bench soak: the run ended before the first sample");
        return;
    };
    let nodes: Vec<&String> = last.rss_kb.keys().collect();
    let series =
        |f: &dyn Fn(&Sample) -> Option<u64>| -> Vec<u64> { samples.iter().filter_map(f).collect() };
    let mut rows = Vec::new();
    for node in &nodes {
        let rss = series(&|s| s.rss_kb.get(*node).copied());
        let fds = series(&|s| s.fds.get(*node).copied());
        rows.push(serde_json::json!({
            "process": node,
            "rss_kb_quarters": quarters(&rss),
            "rss_kb_max": rss.iter().max(),
            "fds_quarters": quarters(&fds),
            "fds_max": fds.iter().max(),
        }));
    }
    let files = series(&|s| Some(s.files));
    let [files_first, _, _, files_last] = quarters(&files);
    let summary = serde_json::json!({
        "minutes": last.at.as_secs_f64() / 60.0,
        "samples": samples.len(),
        "processes": rows,
        "files_quarters": quarters(&files),
        "files_max": files.iter().max(),
        "files_left_after": left,
        "recording_bytes": recorded,
        "run": serde_json::from_str::<serde_json::Value>(run).unwrap_or_default(),
    });
    if json {
        println!("{summary}");
        return;
    }
    println!(
        "soak: {:.1} min of the pipe graph in real time, {} samples (react bench soak)",
        last.at.as_secs_f64() / 60.0,
        samples.len()
    );
    println!(
        "{:<10} {:>31} {:>8} {:>19}",
        "process", "RSS kB, median of each quarter", "RSS max", "fds, each quarter"
    );
    for row in &rows {
        let list = |key: &str| {
            row[key]
                .as_array()
                .map(|v| {
                    v.iter()
                        .map(|x| x.as_u64().unwrap_or(0).to_string())
                        .collect::<Vec<_>>()
                        .join(" ")
                })
                .unwrap_or_default()
        };
        println!(
            "{:<10} {:>31} {:>8} {:>19}",
            row["process"].as_str().unwrap_or(""),
            list("rss_kb_quarters"),
            row["rss_kb_max"].as_u64().unwrap_or(0),
            list("fds_quarters")
        );
    }
    println!(
        "namespace files: {files_first} (1st ¼), {files_last} (last ¼), {left} left after the run; recording {:.1} MB",
        recorded as f64 / 1e6
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarters_are_the_medians_of_each_quarter() {
        assert_eq!(quarters(&[5]), [5; 4]);
        assert_eq!(quarters(&[1, 9, 2, 3, 4, 5, 6, 8]), [9, 3, 5, 8]);
        assert_eq!(
            quarters(&[10, 10, 10, 10, 20, 20, 20, 30]),
            [10, 10, 20, 30]
        );
        assert_eq!(quarters(&[1, 2, 3]), [1, 1, 2, 3]);
    }
}
