//! `report.md`: the two runs side by side, with the paper's figures and the plots.

use super::builtin::Experiment;
use super::metrics::Metrics;

fn seconds(value: Option<f64>) -> String {
    value.map_or("—".into(), |v| format!("{v:.1}"))
}

/// The report of `experiment`, whose plan has `waypoints` waypoints that see
/// `plan_coverage` % of the scene, flown by each of `runs`.
pub fn markdown(
    experiment: &Experiment,
    waypoints: usize,
    plan_coverage: f64,
    runs: &[Metrics],
) -> String {
    let rows = table_rows(runs);
    let mut out = format!(
        "# Experiment `{}`\n\nScene `{}` (scale {}), {} waypoints that see {:.2} % of its area by \
         the camera model, L_max = {} m, L_phys = {}{}, lockstep, seed {}.\n\n",
        experiment.name,
        experiment.scene,
        experiment.scale,
        waypoints,
        plan_coverage,
        experiment.l_max,
        experiment
            .l_phys
            .map_or("unset".to_string(), |l| format!("{l} m")),
        experiment.cable.map_or(String::new(), |c| format!(
            " (the physical cable{}, friction {}{})",
            if c.winch { " on a winch" } else { "" },
            c.friction,
            if c.attach == [0.0; 3] {
                String::new()
            } else {
                format!(", attached at {:?} m from the vehicle's centre", c.attach)
            }
        )),
        experiment.seed
    );
    out.push_str("| | ");
    out.push_str(
        &runs
            .iter()
            .map(|m| m.planner.as_str())
            .collect::<Vec<_>>()
            .join(" | "),
    );
    out.push_str(" |\n| --- |");
    out.push_str(&" ---: |".repeat(runs.len()));
    out.push('\n');
    for (name, cells) in rows {
        out.push_str(&format!("| {name} | {} |\n", cells.join(" | ")));
    }
    out.push_str(&format!(
        "\nFor comparison, {}.\n\n\
         ![coverage](coverage.png)\n\n![tether](tether.png)\n\n![top](top.png)\n\n![side](side.png)\n\n\
         The recordings are `react.mcap` and `baseline.mcap`; `react inspect`, `react echo` and \
         `react profile` read them.\n",
        experiment.paper
    ));
    out
}

/// The report's table: one row per figure, one cell per run.
fn table_rows(runs: &[Metrics]) -> Vec<(&'static str, Vec<String>)> {
    let mut rows: Vec<(&'static str, Vec<String>)> = vec![
        ("inspection (s)", vec![]),
        ("recovery, home and unwound (s)", vec![]),
        ("total (s)", vec![]),
        ("coverage, of the area (%)", vec![]),
        ("coverage, of the triangles: paper / occluded (%)", vec![]),
        ("max tether (m)", vec![]),
        ("max physical tether (m)", vec![]),
        ("model − cable length p50 / p95 / max (m)", vec![]),
        ("model and cable apart about a wrap (% of the time)", vec![]),
        ("time over L_max (s)", vec![]),
        ("tether slips / jumps", vec![]),
        ("recovery events", vec![]),
        ("replanning p50 / p99 / max (ms)", vec![]),
        ("stuck", vec![]),
        ("completed", vec![]),
    ];
    for m in runs {
        let cells = [
            format!("{:.1}", m.inspection_s),
            seconds(m.recovery_s),
            format!("{:.1}", m.total_s),
            format!("{:.2}", m.coverage_percent),
            format!(
                "{:.2} / {}",
                m.coverage_paper,
                m.coverage_occluded
                    .map_or("—".into(), |c| format!("{c:.2}"))
            ),
            format!("{:.2}", m.max_tether_m),
            m.max_physical_tether_m
                .map_or("—".into(), |l| format!("{l:.2}")),
            m.model_against_cable.as_ref().map_or("—".into(), |c| {
                let e = c.length_error_m;
                format!("{:.2} / {:.2} / {:.2}", e.p50, e.p95, e.max)
            }),
            m.model_against_cable
                .as_ref()
                .and_then(|c| c.wrap_disagreement)
                .map_or("—".into(), |share| format!("{:.1}", share * 100.0)),
            format!("{:.1}", m.time_over_l_max_s),
            format!("{} / {}", m.tether_slips, m.tether_jumps),
            m.recovery_events.to_string(),
            m.replanning_ms.map_or("—".into(), |p| {
                format!("{:.2} / {:.2} / {:.2}", p.p50, p.p99, p.max)
            }),
            if m.stuck { "yes" } else { "no" }.into(),
            if m.completed { "yes" } else { "no" }.into(),
        ];
        for (row, cell) in rows.iter_mut().zip(cells) {
            row.1.push(cell);
        }
    }
    rows
}
