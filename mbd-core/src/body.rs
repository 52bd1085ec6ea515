//! Rigid bodies, markers and ground: the immutable description a model is built from.

use crate::math::{Frame, Mat3, Rot3, Vec3};

/// Index of a body in its model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(pub usize);

/// Index of a marker in its model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MarkerId(pub usize);

/// What a marker or an element is attached to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyRef {
    /// The fixed global frame.
    Ground,
    /// A moving rigid body.
    Body(BodyId),
}

impl BodyRef {
    /// The body id, or `None` for ground.
    pub fn id(self) -> Option<BodyId> {
        match self {
            BodyRef::Ground => None,
            BodyRef::Body(id) => Some(id),
        }
    }
}

/// A rigid body. Its body frame has its origin at the centre of mass.
#[derive(Debug, Clone)]
pub struct Body {
    /// Unique name, used in errors and result channels.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the centre of mass in the body frame (products of inertia
    /// included, `J_xy = -∫ x y dm`), kg m².
    pub inertia: Mat3,
    /// Initial position of the centre of mass in the global frame, m.
    pub position: Vec3,
    /// Initial orientation: maps body-frame vectors to global.
    pub orientation: Rot3,
    /// Initial velocity of the centre of mass, global frame, m/s, per component; `Some`
    /// components are kept exactly by the velocity projection, `None` are free (start at 0).
    pub velocity: [Option<f64>; 3],
    /// Initial angular velocity, global frame, rad/s, per component (`Some` = kept).
    pub angular_velocity: [Option<f64>; 3],
    /// Position components (global x, y, z) that the assembly must not move.
    pub fixed_position: [bool; 3],
    /// Keep the initial orientation exactly during assembly.
    pub fixed_orientation: bool,
}

impl Body {
    /// A body at rest at the origin with the global orientation.
    pub fn new(name: impl Into<String>, mass: f64, inertia: Mat3) -> Self {
        Body {
            name: name.into(),
            mass,
            inertia,
            position: Vec3::zeros(),
            orientation: Rot3::identity(),
            velocity: [None; 3],
            angular_velocity: [None; 3],
            fixed_position: [false; 3],
            fixed_orientation: false,
        }
    }

    /// The same body with its centre of mass initially at `position` (global, m).
    pub fn at(mut self, position: Vec3) -> Self {
        self.position = position;
        self
    }

    /// The same body with initial orientation `orientation` (body to global).
    pub fn oriented(mut self, orientation: Rot3) -> Self {
        self.orientation = orientation;
        self
    }

    /// The same body with every component of its initial velocity stated (global, m/s).
    pub fn with_velocity(mut self, v: Vec3) -> Self {
        self.velocity = [Some(v.x), Some(v.y), Some(v.z)];
        self
    }

    /// The same body with every component of its initial angular velocity stated (global, rad/s).
    pub fn with_angular_velocity(mut self, w: Vec3) -> Self {
        self.angular_velocity = [Some(w.x), Some(w.y), Some(w.z)];
        self
    }

    /// Frame of the body's centre of mass at the initial configuration.
    pub fn initial_frame(&self) -> Frame {
        Frame {
            origin: self.position,
            rotation: self.orientation,
        }
    }
}

/// A frame attached to a body (or ground) where joints and forces act.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Unique name, used in errors and result channels.
    pub name: String,
    /// The body the marker is fixed to.
    pub body: BodyRef,
    /// Marker frame in the body frame (origin relative to the centre of mass, m), or in the
    /// global frame for ground markers.
    pub frame: Frame,
}

/// Inertia tensor of a uniform solid cuboid with edges `a`, `b`, `c` (m) along the body x, y,
/// z axes, about its centre, kg m².
pub fn cuboid_inertia(mass: f64, a: f64, b: f64, c: f64) -> Mat3 {
    let k = mass / 12.0;
    Mat3::from_diagonal(&Vec3::new(
        k * (b * b + c * c),
        k * (a * a + c * c),
        k * (a * a + b * b),
    ))
}

/// Why a body is physically impossible, or `None` if it is fine.
///
/// The inertia tensor must be symmetric and positive definite, and its principal moments must
/// satisfy the triangle inequality `I1 + I2 >= I3` (a real mass distribution).
pub fn body_defect(body: &Body) -> Option<String> {
    if !(body.mass.is_finite() && body.mass > 0.0) {
        return Some(format!(
            "mass must be positive and finite, got {} kg",
            body.mass
        ));
    }
    let j = &body.inertia;
    if j.iter().any(|v| !v.is_finite()) {
        return Some("inertia tensor has a non-finite entry".into());
    }
    let scale = j.abs().max().max(f64::MIN_POSITIVE);
    if (j - j.transpose()).abs().max() > 1e-9 * scale {
        return Some(format!("inertia tensor is not symmetric: {j}"));
    }
    let eig = j.symmetric_eigenvalues();
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    if p[0] <= 0.0 {
        return Some(format!(
            "inertia tensor is not positive definite: principal moments {:.6e}, {:.6e}, {:.6e} kg m²",
            p[0], p[1], p[2]
        ));
    }
    if p[0] + p[1] < p[2] * (1.0 - 1e-9) {
        return Some(format!(
            "principal moments {:.6e}, {:.6e}, {:.6e} kg m² violate the triangle inequality I1 + I2 >= I3",
            p[0], p[1], p[2]
        ));
    }
    let det = body.orientation.matrix().determinant();
    if (det - 1.0).abs() > 1e-9 {
        return Some(format!(
            "initial orientation is not a proper rotation (det = {det})"
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_body_has_no_defect() {
        let b = Body::new("crank", 4.2, cuboid_inertia(4.2, 0.1, 0.2, 0.3));
        assert_eq!(body_defect(&b), None);
    }

    #[test]
    fn negative_mass_is_refused() {
        let b = Body::new("crank", -1.0, Mat3::identity());
        assert!(body_defect(&b).unwrap().contains("mass must be positive"));
    }

    #[test]
    fn indefinite_inertia_is_refused() {
        let mut j = Mat3::identity();
        j[(0, 1)] = 2.0;
        j[(1, 0)] = 2.0;
        let b = Body::new("web", 1.0, j);
        assert!(body_defect(&b).unwrap().contains("not positive definite"));
    }

    #[test]
    fn triangle_inequality_is_checked() {
        let b = Body::new("disc", 1.0, Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 3.0)));
        assert!(body_defect(&b).unwrap().contains("triangle inequality"));
    }

    #[test]
    fn asymmetric_inertia_is_refused() {
        let mut j = Mat3::identity();
        j[(0, 1)] = 0.1;
        let b = Body::new("web", 1.0, j);
        assert!(body_defect(&b).unwrap().contains("not symmetric"));
    }
}
