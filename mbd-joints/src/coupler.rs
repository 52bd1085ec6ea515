//! Couplers: a linear relation between the coordinates of two or three joints (a 2:1 cam
//! gear, a gear pair, a rack and pinion).
//!
//! ```text
//! Φ = Σ_k r_k s_k(q) − c = 0
//! ```
//!
//! with `s_k` the coordinate of joint `k` measured between its markers I and J: for a
//! [`JointCoordinate::Rotation`] the angle from `x_i` to `x_j` about `z_i` (rad), for a
//! [`JointCoordinate::Translation`] the displacement of J's origin along `z_i` (m).
//!
//! Rotation angles are continuous over many turns (see [`RotationAngle`]).

use crate::measure::{RotationAngle, Translation};
use mbd_core::MarkerId;
use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
use mbd_core::kinematics::Kinematics;

/// Which coordinate of a joint a coupler reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointCoordinate {
    /// The angle from `x_i` to `x_j` about `z_i`, rad (revolute, cylindrical).
    Rotation,
    /// The displacement of J's origin along `z_i`, m (translational, cylindrical).
    Translation,
}

/// One term `r s(q)` of a coupler.
#[derive(Debug)]
pub struct CouplerTerm {
    /// Which coordinate.
    pub coordinate: JointCoordinate,
    /// The factor `r` (the equation is `Σ r s = c`).
    pub ratio: f64,
    /// The two markers and, for rotations, the unwrapping state.
    angle: RotationAngle,
}

impl CouplerTerm {
    /// A term `ratio · s` of the joint between markers `i` and `j`.
    pub fn new(i: MarkerId, j: MarkerId, coordinate: JointCoordinate, ratio: f64) -> Self {
        CouplerTerm {
            coordinate,
            ratio,
            angle: RotationAngle::new(i, j),
        }
    }

    fn translation(&self) -> Translation {
        Translation::new(self.angle.i, self.angle.j)
    }

    /// The joint coordinate at `kin` (rotation unwrapped against the last value).
    fn value(&self, kin: &Kinematics) -> f64 {
        match self.coordinate {
            JointCoordinate::Translation => self.translation().value(kin),
            JointCoordinate::Rotation => self.angle.value(kin),
        }
    }

    /// Gradient of the coordinate with respect to the bodies of I (slot 0) and J (slot 1).
    fn gradient(&self, kin: &Kinematics) -> ([f64; 6], [f64; 6]) {
        match self.coordinate {
            JointCoordinate::Translation => self.translation().gradient(kin),
            JointCoordinate::Rotation => self.angle.gradient(kin),
        }
    }

    /// Second derivatives of the coordinate, slots as in [`CouplerTerm::gradient`]: those of
    /// the in-plane separation `z_i·d` for a translation, of the angle for a rotation.
    fn hessian(&self, kin: &Kinematics) -> crate::curvature::PairHessian {
        match self.coordinate {
            JointCoordinate::Translation => self.translation().hessian(kin),
            JointCoordinate::Rotation => self.angle.hessian(kin),
        }
    }
}

/// `Σ r_k s_k − c = 0` over two or three joint coordinates.
#[derive(Debug)]
pub struct Coupler {
    name: String,
    terms: Vec<CouplerTerm>,
    markers: Vec<MarkerId>,
    /// The constant `c`.
    constant: f64,
}

impl Coupler {
    /// A coupler of `terms` (two or three) with constant `c`. Errors for another number of
    /// terms or a non-finite or all-zero ratio.
    pub fn new(
        name: impl Into<String>,
        terms: Vec<CouplerTerm>,
        constant: f64,
    ) -> Result<Self, String> {
        let name = name.into();
        if !(2..=3).contains(&terms.len()) {
            return Err(format!(
                "coupler \"{name}\" needs 2 or 3 joint coordinates, got {}",
                terms.len()
            ));
        }
        if terms.iter().any(|t| !t.ratio.is_finite())
            || terms.iter().all(|t| t.ratio == 0.0)
            || !constant.is_finite()
        {
            return Err(format!(
                "coupler \"{name}\" needs finite ratios, not all zero, and a finite constant"
            ));
        }
        let markers = terms.iter().flat_map(|t| [t.angle.i, t.angle.j]).collect();
        Ok(Coupler {
            name,
            terms,
            markers,
            constant,
        })
    }

    /// A gear pair: `s_driven = ratio · s_driver + offset` (e.g. the cam gear at `ratio` 0.5
    /// of the crank), as `ratio s_driver − s_driven = −offset`.
    pub fn gear(
        name: impl Into<String>,
        driver: (MarkerId, MarkerId),
        driven: (MarkerId, MarkerId),
        ratio: f64,
        offset: f64,
    ) -> Result<Self, String> {
        let terms = vec![
            CouplerTerm::new(driver.0, driver.1, JointCoordinate::Rotation, ratio),
            CouplerTerm::new(driven.0, driven.1, JointCoordinate::Rotation, -1.0),
        ];
        Self::new(name, terms, -offset)
    }
}

impl Constraint for Coupler {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        phi[0] = self
            .terms
            .iter()
            .map(|t| t.ratio * t.value(kin))
            .sum::<f64>()
            - self.constant;
    }
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        for (k, t) in self.terms.iter().enumerate() {
            let (gi, gj) = t.gradient(kin);
            jac.add(2 * k, 0, &gi.map(|v| v * t.ratio));
            jac.add(2 * k + 1, 0, &gj.map(|v| v * t.ratio));
        }
    }
    fn phi_t(&self, _kin: &Kinematics, phi_t: &mut [f64]) {
        phi_t.fill(0.0);
    }
    /// `Σ r_k ∇²s_k`, term `k` on slots `2k, 2k + 1`; `Φ_t = 0`.
    fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
        for (k, t) in self.terms.iter().enumerate() {
            crate::curvature::add_pair(h, 0, [2 * k, 2 * k + 1], &t.hessian(kin), t.ratio);
        }
        true
    }
    // γ: the finite-difference default (`mbd_core::constraint::numeric`), which is used only
    // for initial conditions.
}
