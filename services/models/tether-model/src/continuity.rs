//! Telling a taut tether's honest changes from a model's defects: its length can change no
//! faster than the vehicle moves, except when a wrap slips off an end or an edge and the
//! tether snaps shorter.

use nalgebra::Vector3;

/// How much faster than the vehicle a length may change before it counts (m): what a
/// recording's single-precision nodes and a map's resolution leave as noise.
pub const JUMP_SLACK: f64 = 0.02;

/// Counts the jumps in a sequence of tether states: lengths growing faster than the vehicle
/// end moved (plus [`JUMP_SLACK`]), or shortening that fast outside a logged slip.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Continuity {
    last: Option<(f64, Vector3<f64>, u32)>,
    pub jumps: u32,
    pub slips: u32,
}

impl Continuity {
    /// The next state: its length, the vehicle end, the slip count so far and whether this
    /// state is part of a slip. Returns whether it was a jump.
    pub fn record(
        &mut self,
        length: f64,
        vehicle: Vector3<f64>,
        slips: u32,
        slipping: bool,
    ) -> bool {
        let jump = self.last.is_some_and(|(before, from, slips_before)| {
            let moved = (vehicle - from).norm();
            let grown = length - before;
            let slipped = slips > slips_before || slipping;
            grown > moved + JUMP_SLACK || (-grown > moved + JUMP_SLACK && !slipped)
        });
        self.jumps += u32::from(jump);
        self.slips = slips;
        self.last = Some((length, vehicle, slips));
        jump
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Vector3<f64> {
        Vector3::new(x, 0.0, 0.0)
    }

    #[test]
    fn a_length_change_faster_than_the_vehicle_is_a_jump_unless_the_tether_slipped() {
        let mut steady = Continuity::default();
        assert!(!steady.record(1.0, at(1.0), 0, false));
        assert!(!steady.record(1.02, at(1.02), 0, false));
        // 10 cm shorter in a 2 cm move, nothing logged: a jump.
        let mut snapped = Continuity::default();
        snapped.record(1.0, at(1.0), 0, false);
        assert!(snapped.record(0.9, at(1.02), 0, false));
        assert_eq!(snapped.jumps, 1);
        // The same with a slip logged, as a new count or as one going on: none.
        let mut slipped = Continuity::default();
        slipped.record(1.0, at(1.0), 0, false);
        assert!(!slipped.record(0.9, at(1.02), 1, true));
        assert_eq!((slipped.jumps, slipped.slips), (0, 1));
        let mut going_on = Continuity::default();
        going_on.record(1.0, at(1.0), 1, true);
        assert!(!going_on.record(0.9, at(1.02), 1, true));
        // Growing faster than the vehicle moves is always a jump, slip or not.
        let mut grown = Continuity::default();
        grown.record(1.0, at(1.0), 1, false);
        assert!(grown.record(1.1, at(1.02), 1, true));
    }
}
