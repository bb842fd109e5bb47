//! Fuzz target for graph files (TOML), which `react run` reads. The mutation engine is
//! `react_e2e::fuzz`, shared with the scene and plan parsers' targets.

use std::path::Path;

use react_e2e::fuzz::{fuzz, one_line};

#[test]
fn graph_files() {
    // Commands that resolve on any machine, so that the seeds are accepted as they are.
    let pipe = include_str!("../graphs/pipe.toml")
        .lines()
        .map(|line| match line.strip_prefix("run = ") {
            Some(_) => "run = \"/bin/sh\"".to_string(),
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let small = r#"
[graph]
name = "small"
clock = "realtime"
seed = 3
spin_us = 0
grace_ms = 500

[[node]]
id = "a"
run = "/bin/sh"
args = ["-c", "sleep 1"]
env = { RUST_LOG = "debug" }
restart = { policy = "always", max = 2, backoff_ms = 10 }
liveness_ms = 800
required = false

[record]
path = "recordings/{name}-{run}.mcap"
topics = ["rov/*", "tether/path"]
"#;
    let sibling = std::env::temp_dir();
    fuzz(
        "graph",
        vec![pipe.into_bytes(), small.as_bytes().to_vec()],
        |bytes| {
            let Ok(text) = std::str::from_utf8(bytes) else {
                return Ok(false);
            };
            match crate::graph::parse(Path::new("fuzz.toml"), text, &sibling) {
                Err(e) => one_line(&e.to_string()),
                Ok(graph) => {
                    let mut ids: Vec<&str> = graph.nodes.iter().map(|n| n.id.as_str()).collect();
                    ids.sort();
                    ids.dedup();
                    if ids.len() != graph.nodes.len() || graph.nodes.is_empty() {
                        return Err("duplicate node ids or no node accepted".into());
                    }
                    Ok(true)
                }
            }
        },
    );
}
