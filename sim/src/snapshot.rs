//! The world as a checkpoint: everything a restarted sim needs to go on from the very step
//! its predecessor reached, bit for bit. What the arguments rebuild (the map, the coverage
//! model, the parameters) is not in it; [`WorldSnapshot::restore`] checks that the snapshot
//! fits the world they built.

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::Error;
use crate::world::{StepReport, World};
use react_vehicle::VehicleState;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSnapshot {
    pub eta: Vector4<f64>,
    pub nu: Vector4<f64>,
    pub collisions: u64,
    pub last: StepReport,
    /// The triangles seen, one bit each, as hex (a few kB where a JSON list of booleans
    /// would take ten times that).
    pub seen: Option<String>,
    /// The same by the paper's metric, when the sim's own is the occluded one.
    #[serde(default)]
    pub seen_paper: Option<String>,
    /// The physical tether's vertices, anchor first.
    pub tether: Option<Vec<Vector3<f64>>>,
    /// The physical cable, when the sim has one.
    #[serde(default)]
    pub cable: Option<react_cable::CableState>,
    pub disturbance_rng: Option<u64>,
}

impl WorldSnapshot {
    pub fn of(world: &World) -> WorldSnapshot {
        WorldSnapshot {
            eta: world.state.eta,
            nu: world.state.nu,
            collisions: world.collisions,
            last: *world.last(),
            seen: world
                .coverage
                .as_ref()
                .map(|c| c.tally.seen_hex().to_owned()),
            seen_paper: world
                .coverage
                .as_ref()
                .and_then(|c| c.paper.as_ref())
                .map(|paper| paper.seen_hex().to_owned()),
            tether: world.tether.as_ref().map(|t| t.model.vertices().to_vec()),
            cable: world.cable.as_ref().map(|c| c.cable.state()),
            disturbance_rng: world.disturbance.as_ref().map(|d| d.rng_state()),
        }
    }

    /// Puts the snapshot's state into `world`, which the same arguments built. Refuses a
    /// snapshot of another kind of world (a tether, a coverage model or a disturbance that
    /// one has and the other has not, another number of triangles).
    pub fn restore(&self, world: &mut World) -> Result<(), Error> {
        let finite = self.eta.iter().chain(self.nu.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(Error::NonFiniteVehicle);
        }
        match (&mut world.coverage, &self.seen) {
            (Some(coverage), Some(hex)) => {
                let triangles = coverage.model.triangle_count();
                coverage
                    .tally
                    .restore(&coverage.model, unpack_bits(hex, triangles)?)?;
                match (&mut coverage.paper, &self.seen_paper) {
                    (Some(paper), Some(hex)) => {
                        paper.restore(&coverage.model, unpack_bits(hex, triangles)?)?
                    }
                    (None, None) => {}
                    _ => return Err(Error::OtherScene),
                }
            }
            (None, None) => {}
            _ => return Err(Error::OtherScene),
        }
        match (&mut world.tether, &self.tether) {
            (Some(tether), Some(vertices)) => {
                if vertices.first() != Some(&tether.model.anchor()) {
                    return Err(Error::TetherOffAnchor);
                }
                tether.model = react_tether_model::taut::TautTether::from_vertices(
                    vertices.clone(),
                    tether.model.params(),
                )
                .ok_or(Error::TooFewTetherVertices)?;
            }
            (None, None) => {}
            _ => return Err(Error::OtherTetherLength),
        }
        match (&mut world.cable, &self.cable) {
            (Some(cable), Some(state)) => {
                if state.positions.first() != Some(&cable.anchor) {
                    return Err(Error::TetherOffAnchor);
                }
                cable
                    .cable
                    .restore(state.clone())
                    .map_err(|_| Error::OtherCable)?;
            }
            (None, None) => {}
            _ => return Err(Error::OtherCable),
        }
        match (&mut world.disturbance, self.disturbance_rng) {
            (Some(disturbance), Some(state)) => disturbance.set_rng_state(state),
            (None, None) => {}
            _ => return Err(Error::OtherDisturbance),
        }
        world.state = VehicleState {
            eta: self.eta,
            nu: self.nu,
        };
        world.collisions = self.collisions;
        world.set_last(self.last);
        Ok(())
    }
}

fn unpack_bits(hex: &str, len: usize) -> Result<Vec<bool>, Error> {
    if hex.len() != len.div_ceil(4) {
        return Err(Error::CoverageLength {
            digits: hex.len(),
            triangles: len,
        });
    }
    let mut bits = Vec::with_capacity(len);
    for c in hex.chars() {
        let value = c.to_digit(16).ok_or(Error::NotHex { digit: c })?;
        bits.extend((0..4).map(|i| value & (1 << i) != 0));
    }
    if bits[len..].iter().any(|&b| b) {
        return Err(Error::CoveragePastEnd);
    }
    bits.truncate(len);
    Ok(bits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::PhysicalTether;
    use react_tether_model::taut::TetherParams;
    use react_vehicle::Params;
    use shared_types::rng::SplitMix64;

    #[test]
    fn bits_pack_and_unpack_for_every_length_and_pattern() {
        let mut rng = SplitMix64::new(5);
        for len in 0..70 {
            let bits: Vec<bool> = (0..len).map(|_| rng.unit() < 0.5).collect();
            let hex = react_camera::hex_of(&bits);
            assert_eq!(unpack_bits(&hex, len).unwrap(), bits);
        }
        assert!(unpack_bits("f", 2).is_err(), "bits past the end");
        assert!(unpack_bits("g", 4).is_err(), "not hex");
        assert!(unpack_bits("00", 4).is_err(), "wrong length");
    }

    fn world() -> World {
        let mut world = World::new(
            Params::BLUEROV2,
            VehicleState::at_rest([0.0, 0.0, 1.0], 0.0),
            0.05,
        );
        world.disturbance = Some(crate::world::Disturbance::new(
            Vector3::new(0.1, 0.0, 0.0),
            2.0,
            9,
        ));
        world
    }

    /// Steps a world `make` builds, saves it through JSON (as the checkpoint file holds it),
    /// restores the save into a second world `make` builds, and steps both alike: every
    /// step's report and state must be the same. Returns both, and the snapshot.
    fn restored_alike(make: fn() -> World) -> (World, World, WorldSnapshot) {
        let mut original = make();
        for _ in 0..40 {
            original.step([20.0, 5.0, -3.0, 1.0], 0.0);
        }
        let text = serde_json::to_string(&WorldSnapshot::of(&original)).unwrap();
        let snapshot: WorldSnapshot = serde_json::from_str(&text).unwrap();
        let mut restored = make();
        snapshot.restore(&mut restored).unwrap();
        for _ in 0..40 {
            let a = original.step([10.0, -5.0, 2.0, 0.0], 0.0);
            let b = restored.step([10.0, -5.0, 2.0, 0.0], 0.0);
            assert_eq!(a, b);
            assert_eq!(original.state, restored.state);
        }
        (original, restored, snapshot)
    }

    #[test]
    fn a_restored_world_steps_exactly_as_the_original_goes_on() {
        restored_alike(world);
    }

    /// A world whose tether is the physical cable, 3 m of it from the origin, paid out by a
    /// winch.
    fn cabled() -> World {
        let mut world = world();
        let anchor = Vector3::zeros();
        let cable = react_cable::Cable::new(
            anchor,
            world.state.position(),
            1.0,
            react_cable::CableParams::default(),
        )
        .unwrap()
        .with_payout(react_cable::Payout::winch(3.0))
        .unwrap();
        world.cable = Some(crate::world::CableTether {
            cable,
            anchor,
            attach: Vector3::zeros(),
        });
        world
    }

    #[test]
    fn a_restored_world_with_the_cable_steps_exactly_as_the_original_goes_on() {
        let (original, restored, snapshot) = restored_alike(cabled);
        let (a, b) = (
            &original.cable.unwrap().cable,
            &restored.cable.unwrap().cable,
        );
        assert_eq!(a.nodes(), b.nodes());
        assert_eq!(a.deployed_length(), b.deployed_length());
        // A world without the cable refuses it, and the other way round.
        assert!(snapshot.restore(&mut world()).is_err());
        assert!(WorldSnapshot::of(&world()).restore(&mut cabled()).is_err());
    }

    /// A plate facing −x at `x`, `half` wide each way round (y, z) = (0, 1).
    fn plate(x: f64, half: f64) -> react_sdf::mesh::TriangleMesh {
        react_sdf::mesh::TriangleMesh {
            vertices: vec![
                [x, -half, 1.0 - half],
                [x, half, 1.0 - half],
                [x, half, 1.0 + half],
                [x, -half, 1.0 + half],
            ],
            triangles: vec![[0, 3, 2], [0, 2, 1]],
        }
        .refined(0.05)
    }

    /// A world whose camera looks at a wall with a smaller plate in front of it, counting
    /// by both metrics.
    fn watching() -> World {
        let mut world = world();
        let mut scene = plate(3.0, 2.0);
        scene.append(&plate(2.0, 0.3));
        let model = react_camera::CoverageModel::new(&scene, react_camera::Camera::default(), true)
            .unwrap();
        world.coverage = Some(crate::world::CameraCoverage::new(model));
        world
    }

    #[test]
    fn a_restored_world_goes_on_counting_coverage_by_both_metrics() {
        let (original, restored, snapshot) = restored_alike(watching);
        let (a, b) = (original.coverage.unwrap(), restored.coverage.unwrap());
        assert_eq!(a.tally.seen(), b.tally.seen());
        assert_eq!(a.paper_tally().seen(), b.paper_tally().seen());
        // The plate hides part of the wall from the occluded count alone.
        assert!(a.tally.count() > 0 && a.paper_tally().count() > a.tally.count());
        // A snapshot without the paper's tally does not fit a world that keeps one.
        let mut partial = snapshot.clone();
        partial.seen_paper = None;
        assert!(partial.restore(&mut watching()).is_err());
    }

    #[test]
    fn a_snapshot_of_another_kind_of_world_is_refused() {
        let snapshot = WorldSnapshot::of(&world());
        let mut tethered = world();
        tethered.tether = Some(PhysicalTether::new(
            Vector3::zeros(),
            5.0,
            TetherParams {
                clearance: 0.2,
                delta: 0.05,
            },
        ));
        let err = snapshot.restore(&mut tethered).unwrap_err();
        assert!(err.to_string().contains("--tether-length"), "{err}");
        let mut calm = world();
        calm.disturbance = None;
        assert!(snapshot.restore(&mut calm).is_err());
        let mut broken = snapshot.clone();
        broken.eta[0] = f64::NAN;
        assert!(broken.restore(&mut world()).is_err());
    }
}
