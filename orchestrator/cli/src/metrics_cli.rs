//! `react metrics FILE.mcap…`: the figures of recorded runs, as `react experiment` reports
//! them ([`react_lab::recorded_run`]).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct MetricsArgs {
    /// Recordings of graphs with the sim, the tether and the replanner (`react run`).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// One JSON object a line, with every figure, instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &MetricsArgs) -> anyhow::Result<()> {
    if !args.json {
        println!(
            "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9} {:>13}",
            "planner",
            "total s",
            "area seen",
            "paper's",
            "max m",
            "L_max m",
            "over s",
            "recover",
            "end m",
            "slips/jumps"
        );
    }
    for file in &args.files {
        let m = react_lab::recorded_run::metrics(file)?;
        if args.json {
            let mut json = serde_json::to_value(&m)?;
            json["file"] = serde_json::json!(file);
            println!("{json}");
            continue;
        }
        println!(
            "{:<10} {:>9.1} {:>8.2}% {:>8.2}% {:>9.2} {:>9.2} {:>10.1} {:>9} {:>9.2} {:>13}   {}",
            m.planner,
            m.total_s,
            m.coverage_percent,
            m.coverage_paper,
            m.max_tether_m,
            m.l_max_m,
            m.time_over_l_max_s,
            m.recovery_events,
            m.final_tether_m,
            format!("{} / {}", m.tether_slips, m.tether_jumps),
            file.display()
        );
    }
    Ok(())
}
