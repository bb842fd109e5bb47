//! `react-tether`: for every `rov/state`, publishes the tether on `tether/path` with the
//! state's sequence as `cause_seq`.

use std::process::ExitCode;

use clap::Parser;
use nalgebra::Vector3;
use react_tether::straight::StraightTether;
use shared_types::service::{parse_vec3, require_positive, run_main};
use shared_types::topics::{ROV_STATE, TETHER_PATH};
use shared_types::{Bus, Flow, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes the tether estimate on tether/path")]
struct Args {
    /// Deployment point of the tether (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "-3,0,0.5")]
    anchor: [f64; 3],
    /// Node spacing δ (m).
    #[arg(long, default_value_t = 0.05)]
    delta: f64,
}

fn main() -> ExitCode {
    run_main("react-tether", || {
        let args = Args::parse();
        require_positive("--delta", args.delta)?;
        let model = StraightTether {
            anchor: Vector3::from(args.anchor),
            delta: args.delta,
        };
        let bus = Bus::from_env("tether")?;
        let states = bus.subscriber(&ROV_STATE)?;
        let paths = bus.publisher(&TETHER_PATH)?;
        let mut seq = 0;
        bus.set_ready()?;
        bus.event_loop().wake_on(&states).run(|_| {
            while let Some(state) = states.receive()? {
                seq += 1;
                paths.send_with(|path| {
                    path.stamp = Stamp::new(seq, state.stamp.mission_time_ns, state.stamp.seq);
                    model.fill(Vector3::from(state.position), path);
                })?;
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}
