//! `react-replanner`: turns the coverage plan, the vehicle state, the tether and the map into
//! the controller's reference, one `planner/reference` per `tether/path`; publishes recovery
//! paths and the mission's progress. Its state is saved whenever it changes, and a restarted
//! replanner goes on from it ([`react_replanner::node`]).

use std::process::ExitCode;

use clap::Parser;
use react_replanner::node::{Args, ReplannerNode, fill_recovery_path};
use react_sdf::sdf::SdfRef;
use shared_types::checkpoint::Persistence;
use shared_types::namespace::seed_from_env;
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::{
    MISSION_STATUS, MISSION_WAYPOINTS, PLANNER_RECOVERY_PATH, PLANNER_REFERENCE, ROV_STATE,
    TETHER_PATH,
};
use shared_types::{Bus, Flow};

fn main() -> ExitCode {
    run_main("react-replanner", || {
        let mut node = ReplannerNode::new(unless_only_checking(Args::parse()), seed_from_env())?;
        let bus = Bus::from_env("replanner")?;
        let persistence = Persistence::if_supervised(bus.namespace(), bus.node_id());
        node.keep_track_in(persistence.point_log("track"));
        let maps = bus.map_subscriber()?;
        let plans = bus.subscriber(&MISSION_WAYPOINTS)?;
        let states = bus.subscriber(&ROV_STATE)?;
        let tethers = bus.subscriber(&TETHER_PATH)?;
        let references = bus.publisher(&PLANNER_REFERENCE)?;
        let recovery_paths = bus.publisher(&PLANNER_RECOVERY_PATH)?;
        let status = bus.publisher(&MISSION_STATUS)?;
        let (mut map, mut latest_tether, mut ready) = (None, None, false);
        bus.event_loop()
            .wake_on(&maps)
            .wake_on(&plans)
            .wake_on(&states)
            .wake_on(&tethers)
            .serve(&status)
            .serve(&recovery_paths)
            .run(|_| {
                if let Some(view) = maps.receive()? {
                    SdfRef::new(view.header(), view.values())?;
                    map = Some(view);
                }
                if let Some(plan) = plans.receive_valid()? {
                    node.on_plan(&plan, &persistence)?;
                }
                if !ready && map.is_some() && node.has_plan() {
                    ready = true;
                    bus.set_ready()?;
                }
                while let Some(state) = states.receive_valid()? {
                    node.on_state(&state);
                }
                if let Some(reference) = node.take_resend() {
                    references.send(&reference)?;
                }
                while let Some(tether) = tethers.receive_valid()? {
                    latest_tether = Some(tether);
                }
                let (Some(view), Some(message)) = (map.as_ref(), latest_tether.as_ref()) else {
                    return Ok(Flow::Continue);
                };
                let field = SdfRef::new(view.header(), view.values())?;
                let Some(answer) = node.answer(&field, message, |n| persistence.save(n))? else {
                    return Ok(Flow::Continue);
                };
                references.send(&answer.reference)?;
                if let Some((stamp, recovery)) = &answer.recovery {
                    recovery_paths.send_with(|p| fill_recovery_path(p, *stamp, recovery))?;
                }
                if let Some(phase) = &answer.status {
                    status.send(phase)?;
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
