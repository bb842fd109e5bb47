//! `react bench`: measurements that go into `docs/benchmarks.md`, each printed with the
//! command that produced it. Timing lives here, never in tests.

pub mod bridge;
pub mod cable;
pub mod camera;
pub mod coverage;
mod error;
pub mod idle;
pub mod latency;
mod mission;
pub mod path;
pub mod recovery;
mod replay_recovery;
pub mod sdf;
pub mod sim;
pub mod soak;
pub mod tether;

use crate::Error;
pub use error::BenchError;

/// Checks the `react run --json` report of a benchmark's graph: a node that exited and was
/// restarted during the run makes every figure of it meaningless, so it is an error, never
/// a number.
pub(crate) fn undisturbed(report: &str) -> Result<(), Error> {
    let report: serde_json::Value =
        serde_json::from_str(report).map_err(|source| BenchError::NoReport {
            report: report.to_string(),
            source,
        })?;
    let restarted: Vec<String> = report["restarts"]
        .as_object()
        .into_iter()
        .flatten()
        .filter(|(_, n)| n.as_u64().unwrap_or(1) > 0)
        .map(|(id, n)| format!("{id} ({n} times)"))
        .collect();
    if restarted.is_empty() {
        Ok(())
    } else {
        Err(BenchError::Restarted { nodes: restarted }.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_graph_whose_node_restarted_gives_no_figure() {
        assert!(undisturbed(r#"{"restarts":{}}"#).is_ok());
        let err = undisturbed(r#"{"restarts":{"coverage":3}}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("coverage (3 times)"), "{err}");
        assert!(undisturbed("react: error").is_err());
    }
}
