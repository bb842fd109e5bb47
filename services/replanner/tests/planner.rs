//! The planner state machine on the basin pipe, with a kinematic vehicle and the tether model
//! in the loop: what a mission does, without processes.

use nalgebra::Vector3;
use react_replanner::planner::{BaselineHome, Mode, Planner, PlannerConfig, PlannerKind};
use react_replanner::recovery::SoftLimit;
use react_sdf::scene::Pipe;
use react_sdf::sdf::SdfGrid;
use react_tether_model::taut::{TautTether, TetherParams};
use shared_types::{PlannerReference, Waypoint};

const HOME: [f64; 3] = [0.0, -2.5, 1.5];

/// Waypoints that take the vehicle twice round the pipe's barrel at 0.8 m from the axis.
fn wrapping_waypoints() -> Vec<Waypoint> {
    wrapping_waypoints_at(0.8)
}

/// Twice round the barrel at `radius` from the axis.
fn wrapping_waypoints_at(radius: f64) -> Vec<Waypoint> {
    (1..=16)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 8.0;
            Waypoint {
                position: [0.0, -radius * a.cos(), 1.5 - radius * a.sin()],
                yaw: 0.0,
                pitch: 0.0,
            }
        })
        .collect()
}

fn config(kind: PlannerKind, l_max: f64) -> PlannerConfig {
    PlannerConfig {
        kind,
        l_max,
        clearance: 0.3,
        tolerance: 0.1,
        look_ahead: false,
        soft_limit: SoftLimit::Direct,
        carrot: false,
        baseline_home: BaselineHome::Tether,
        refine: None,
    }
}

/// The kinematic vehicle: 2 cm a tick towards the planner's target.
fn towards(vehicle: Vector3<f64>, target: Vector3<f64>) -> Vector3<f64> {
    let to = target - vehicle;
    vehicle
        + if to.norm() > 0.02 {
            to.normalize() * 0.02
        } else {
            to
        }
}

struct Outcome {
    max_tether: f64,
    final_tether: f64,
    recoveries: u32,
    modes: Vec<u32>,
    done: bool,
    final_turns: f64,
    /// Turns of the tether about the pipe when the way home began.
    turns_at_coverage_end: f64,
    /// Ticks spent on the coverage and on the way home.
    coverage_ticks: usize,
    home_ticks: usize,
}

/// Flies the mission: the vehicle moves 2 cm a tick towards the planner's target.
fn fly(kind: PlannerKind, l_max: f64) -> Outcome {
    fly_with(config(kind, l_max))
}

fn fly_with(config: PlannerConfig) -> Outcome {
    fly_along(config, wrapping_waypoints())
}

fn fly_along(config: PlannerConfig, waypoints: Vec<Waypoint>) -> Outcome {
    let pipe = Pipe::BASIN;
    let grid = SdfGrid::sample(&pipe.bounds().expanded(2.5), 0.05, |p| pipe.distance(p));
    let field = grid.view();
    let mut planner = Planner::new(config, waypoints, HOME);
    let mut tether = TautTether::new(
        Vector3::from(HOME),
        TetherParams {
            clearance: 0.2,
            delta: 0.05,
        },
    );
    let mut vehicle = Vector3::from(HOME);
    let (mut max_tether, mut modes) = (0.0f64, Vec::new());
    let mut turns_at_coverage_end = 0.0;
    let (mut coverage_ticks, mut home_ticks) = (0, 0);
    for _ in 0..20_000 {
        let step = planner.step(&field, &tether, vehicle, 0.0);
        match step.mode {
            PlannerReference::MODE_RETURN_HOME => home_ticks += 1,
            PlannerReference::MODE_DONE => {}
            _ => coverage_ticks += 1,
        }
        if modes.last() != Some(&step.mode) {
            modes.push(step.mode);
            if step.mode == PlannerReference::MODE_RETURN_HOME {
                turns_at_coverage_end =
                    tether.turns_about(Vector3::new(0.0, 0.0, 1.5), Vector3::x());
            }
        }
        if *planner.mode() == Mode::Done {
            break;
        }
        vehicle = towards(vehicle, step.position);
        tether.update(&field, vehicle);
        max_tether = max_tether.max(tether.length());
    }
    Outcome {
        max_tether,
        final_tether: tether.length(),
        recoveries: planner.recovery_events(),
        modes,
        done: *planner.mode() == Mode::Done,
        final_turns: tether.turns_about(Vector3::new(0.0, 0.0, 1.5), Vector3::x()),
        turns_at_coverage_end,
        coverage_ticks,
        home_ticks,
    }
}

#[test]
fn wrapping_the_pipe_triggers_recovery_and_react_keeps_the_tether_near_l_max() {
    let l_max = 4.0;
    let react = fly(PlannerKind::React, l_max);
    let baseline = fly(PlannerKind::Baseline, l_max);
    eprintln!(
        "react: max {:.2} m, {} recoveries, final {:.2} m, turns {:.2}; baseline: max {:.2} m, final {:.2} m, turns {:.2}",
        react.max_tether,
        react.recoveries,
        react.final_tether,
        react.final_turns,
        baseline.max_tether,
        baseline.final_tether,
        baseline.final_turns
    );
    assert!(react.done && baseline.done);
    assert!(react.recoveries >= 1, "no recovery triggered");
    assert!(
        react.modes.contains(&PlannerReference::MODE_RECOVERY),
        "{:?}",
        react.modes
    );
    // The baseline winds the tether round the pipe twice and far past L_max.
    assert_eq!(baseline.recoveries, 0);
    assert!(
        baseline.max_tether > l_max + 2.0,
        "baseline max {}",
        baseline.max_tether
    );
    assert!(
        baseline.turns_at_coverage_end.abs() > 0.5,
        "baseline's coverage left the tether unwound: {}",
        baseline.turns_at_coverage_end
    );
    // Both go home back along the tether, which unwinds it.
    assert!(
        baseline.final_turns.abs() < 0.1,
        "baseline came home wound: {}",
        baseline.final_turns
    );
    // REACT overshoots L_max only by what one tick of travel and the search's detour add,
    // and comes home unwound.
    assert!(
        react.max_tether < l_max * 1.25,
        "react max {}",
        react.max_tether
    );
    assert!(
        react.final_turns.abs() < 0.1,
        "react came home wound: {}",
        react.final_turns
    );
    assert!(
        react.final_tether < 0.2,
        "react ends {} m from the anchor",
        react.final_tether
    );
}

#[test]
fn below_the_shortest_possible_tether_the_planner_goes_on_under_the_soft_limit() {
    // No tether from home to the far side of the pipe is that short.
    let soft = fly(PlannerKind::React, 0.6);
    assert!(soft.done);
    assert!(
        soft.modes.contains(&PlannerReference::MODE_SOFT_LIMIT),
        "{:?}",
        soft.modes
    );
}

#[test]
fn a_planner_resumed_from_its_saved_state_mid_recovery_goes_on_exactly_as_the_original() {
    let pipe = Pipe::BASIN;
    let grid = SdfGrid::sample(&pipe.bounds().expanded(2.5), 0.05, |p| pipe.distance(p));
    let field = grid.view();
    let config = config(PlannerKind::React, 4.0);
    let mut planner = Planner::new(config, wrapping_waypoints(), HOME);
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    let mut tether = TautTether::new(Vector3::from(HOME), params);
    let mut vehicle = Vector3::from(HOME);
    let mut resumed: Option<Planner> = None;
    let mut compared = 0;
    for _ in 0..20_000 {
        let step = planner.step(&field, &tether, vehicle, 0.0);
        if let Some(twin) = resumed.as_mut() {
            let twin_step = twin.step(&field, &tether, vehicle, 0.0);
            assert_eq!(twin_step.position, step.position);
            assert_eq!(twin_step.mode, step.mode);
            assert_eq!(twin_step.waypoint_index, step.waypoint_index);
            compared += 1;
        } else if step.mode == PlannerReference::MODE_RECOVERY {
            // Saved through JSON, as the replanner saves it, into a fresh planner.
            let text = serde_json::to_string(&planner.state(42)).unwrap();
            let mut twin = Planner::new(config, wrapping_waypoints(), HOME);
            twin.resume(serde_json::from_str(&text).unwrap()).unwrap();
            assert_eq!(twin.progress(), planner.progress());
            resumed = Some(twin);
        }
        if *planner.mode() == Mode::Done {
            break;
        }
        vehicle = towards(vehicle, step.position);
        tether.update(&field, vehicle);
    }
    assert!(compared > 100, "only {compared} ticks after the resume");
    assert_eq!(*resumed.unwrap().mode(), Mode::Done);
}

#[test]
fn a_saved_state_that_does_not_fit_the_plan_is_refused() {
    let config = config(PlannerKind::React, 4.0);
    let mut planner = Planner::new(config, wrapping_waypoints(), HOME);
    let mut state = planner.state(0);
    state.waypoint_index = 17;
    let err = planner.resume(state.clone()).unwrap_err();
    assert!(
        err.to_string().contains("beyond the plan's 16 waypoints"),
        "{err}"
    );
    state.waypoint_index = 3;
    state.mode = Mode::Recovery {
        path: vec![Vector3::new(0.0, f64::NAN, 1.0)],
        next: 0,
        soft_limit: false,
    };
    assert!(planner.resume(state.clone()).is_err());
    state.mode = Mode::ReturnHome {
        path: vec![Vector3::zeros()],
        next: 2,
    };
    assert!(planner.resume(state).is_err());
    assert_eq!(
        planner.waypoint_index(),
        0,
        "a refused state changes nothing"
    );
}

#[test]
fn looking_ahead_recovers_before_the_limit_is_crossed() {
    let l_max = 4.0;
    let reactive = fly(PlannerKind::React, l_max);
    let ahead = fly_with(PlannerConfig {
        look_ahead: true,
        ..config(PlannerKind::React, l_max)
    });
    eprintln!(
        "reactive: max {:.3} m, {} recoveries; looking ahead: max {:.3} m, {} recoveries",
        reactive.max_tether, reactive.recoveries, ahead.max_tether, ahead.recoveries
    );
    assert!(ahead.done, "the mission did not end");
    assert!(ahead.recoveries >= 1);
    assert!(ahead.final_turns.abs() < 0.1, "came home wound");
    // Searched from within the limit, the recovery keeps the tether there: the reactive
    // planner crosses L_max before it searches.
    assert!(
        ahead.max_tether <= l_max + 0.05,
        "looking ahead, max {:.3} m",
        ahead.max_tether
    );
    assert!(reactive.max_tether > ahead.max_tether);
}

#[test]
fn the_baseline_going_home_by_its_own_track_unwinds_what_its_coverage_wound() {
    let track = fly_with(PlannerConfig {
        baseline_home: BaselineHome::Track,
        ..config(PlannerKind::Baseline, 4.0)
    });
    assert!(track.done);
    // Back the way it came takes about as long as the coverage.
    assert!(
        track.home_ticks as f64 > 0.8 * track.coverage_ticks as f64,
        "home in {} ticks after {} of coverage",
        track.home_ticks,
        track.coverage_ticks
    );
    assert!(
        track.turns_at_coverage_end.abs() > 0.5,
        "the coverage left the tether unwound: {}",
        track.turns_at_coverage_end
    );
    assert!(
        track.final_turns.abs() < 0.1 && track.final_tether < 0.2,
        "came home wound: {} turns, {} m",
        track.final_turns,
        track.final_tether
    );
}

#[test]
fn following_paths_by_a_carrot_keeps_reacts_tether_near_l_max_and_comes_home_unwound() {
    let l_max = 4.0;
    let carrot = fly_with(PlannerConfig {
        carrot: true,
        ..config(PlannerKind::React, l_max)
    });
    assert!(carrot.done && carrot.recoveries >= 1);
    assert!(
        carrot.max_tether < l_max * 1.25,
        "max {}",
        carrot.max_tether
    );
    assert!(
        carrot.final_turns.abs() < 0.1 && carrot.final_tether < 0.2,
        "came home wound: {} turns, {} m",
        carrot.final_turns,
        carrot.final_tether
    );
}

#[test]
fn waypoints_closer_to_the_pipe_than_the_paths_clearance_still_get_their_recoveries() {
    // 0.3 m from the barrel (radius 0.35 m), inside the paths' 0.4 m clearance (0.3 m and
    // the 0.1 m tolerance): searched for from just outside it, then flown to.
    let l_max = 4.0;
    let react = fly_along(
        config(PlannerKind::React, l_max),
        wrapping_waypoints_at(0.65),
    );
    eprintln!(
        "max {:.2} m, {} recoveries, final {:.2} m",
        react.max_tether, react.recoveries, react.final_tether
    );
    assert!(react.done);
    assert!(react.recoveries >= 1, "no recovery triggered");
    assert!(
        react.max_tether < l_max * 1.25,
        "the tether reached {:.2} m",
        react.max_tether
    );
}
