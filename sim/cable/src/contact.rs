//! Contact of one node with the scene and the seabed, and Coulomb friction there, both as
//! position projections at the end of a substep.

use nalgebra::Vector3;
use react_sdf::sdf::DistanceField;

/// What a node touches.
pub struct Obstacles<'a, F: DistanceField> {
    pub field: Option<&'a F>,
    /// Depth of the seabed (m, NED: the cable stays at `z ≤ seabed`).
    pub seabed: Option<f64>,
    /// How far a node's centre keeps from every surface.
    pub radius: f64,
    pub friction_static: f64,
    pub friction_kinetic: f64,
}

/// How far beyond its contact radius a node may start a substep and still be taken as
/// resting on a surface (m): a node pushed out sits on the radius to within the field's
/// interpolation, well inside this.
pub const RESTING_SLOP: f64 = 1e-3;

impl<F: DistanceField> Obstacles<'_, F> {
    /// The outward normal of the surface a node at `p` rests on, if friction could hold it
    /// there: the scene's, else the seabed's.
    pub fn resting_normal(&self, p: Vector3<f64>, clear: &mut Clear) -> Option<Vector3<f64>> {
        if self.friction_static == 0.0 {
            return None;
        }
        let reach = self.radius + RESTING_SLOP;
        if let Some((_, normal)) = self.scene_within(p, reach, clear) {
            return Some(normal);
        }
        match self.seabed {
            Some(seabed) if p.z > seabed - reach => Some(-Vector3::z()),
            _ => None,
        }
    }

    /// Pushes the node at `p` out of what it touches, then applies friction to its slide.
    /// `touch` carries what the substep's earlier rounds did to this node, so that over a
    /// substep friction stops at most μ times the whole normal impulse. Returns whether it
    /// touched anything.
    pub fn resolve(&self, p: &mut Vector3<f64>, touch: &mut Touch, clear: &mut Clear) -> bool {
        let mut touched = false;
        if let Some((distance, normal)) = self.scene_within(*p, self.radius, clear) {
            let depth = self.radius - distance;
            *p += normal * depth;
            touch.pressed += depth;
            self.rub(p, touch, normal);
            touched = true;
        }
        if let Some(seabed) = self.seabed {
            let floor = seabed - self.radius;
            if p.z > floor {
                touch.pressed += p.z - floor;
                p.z = floor;
                self.rub(p, touch, -Vector3::z());
                touched = true;
            }
        }
        touched
    }

    /// The scene's distance at `p` and its outward normal there, if it is nearer than
    /// `reach`. The field is asked only where `clear` cannot rule that out, and `clear` then
    /// moves to `p`.
    fn scene_within(
        &self,
        p: Vector3<f64>,
        reach: f64,
        clear: &mut Clear,
    ) -> Option<(f64, Vector3<f64>)> {
        let field = self.field?;
        if clear.rules_out(p, reach) {
            return None;
        }
        let distance = field.distance(p);
        *clear = Clear { at: p, distance };
        if distance >= reach {
            return None;
        }
        field
            .gradient(p)
            .try_normalize(1e-9)
            .map(|normal| (distance, normal))
    }

    /// Coulomb friction on a node pushed out along `normal`: the depths it was pushed out by
    /// are the normal impulse of the substep (times dt/m), and the friction impulse over all
    /// rounds of the substep, as a vector, is at most μ times their sum. Bounding the sum of
    /// each round's correction instead would spend the bound on rounds that pull the node
    /// back and forth, and let a wrap slip below the capstan ratio.
    fn rub(&self, p: &mut Vector3<f64>, touch: &mut Touch, normal: Vector3<f64>) {
        if self.friction_static == 0.0 {
            return;
        }
        let moved = *p - touch.start;
        let slide = moved - normal * moved.dot(&normal);
        // The slide the node would have made over the substep without friction.
        let free = slide - touch.friction;
        let free = free - normal * free.dot(&normal);
        let length = free.norm();
        let total = if length <= self.friction_static * touch.pressed {
            -free
        } else {
            -free * (self.friction_kinetic * touch.pressed / length)
        };
        *p += total - touch.friction;
        touch.friction = total;
    }
}

/// The scene's distance where a node was last asked about: the trilinear field changes by at
/// most √3 per metre moved, so while the node stays within (distance − radius)/√3 of there
/// it cannot touch, and the field need not be asked again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clear {
    pub at: Vector3<f64>,
    pub distance: f64,
}

impl Clear {
    /// Nothing known: the field is asked at once.
    pub const UNKNOWN: Clear = Clear {
        at: Vector3::new(0.0, 0.0, 0.0),
        distance: f64::NEG_INFINITY,
    };

    fn rules_out(&self, p: Vector3<f64>, radius: f64) -> bool {
        let margin = self.distance - radius;
        margin > 0.0 && 3.0 * (p - self.at).norm_squared() < margin * margin
    }
}

/// What contact did to one node over a substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// Where the node was when the substep began.
    pub start: Vector3<f64>,
    /// The sum of the depths it was pushed out by (m).
    pub pressed: f64,
    /// The displacement friction has applied over the substep (m).
    pub friction: Vector3<f64>,
}

impl Touch {
    pub fn at(start: Vector3<f64>) -> Self {
        Touch {
            start,
            pressed: 0.0,
            friction: Vector3::zeros(),
        }
    }
}
