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
//! Rotation angles must be continuous over many turns. `atan2` gives them modulo 2π, so each
//! coordinate keeps the last angle it returned and unwraps the next one to within π of it.
//! That is exact as long as two successive evaluations differ by less than half a turn, which
//! holds for any integration step that resolves the motion (at 6000 rpm, steps under 5 ms).
//! The remembered angle is the only state; it is updated through an atomic so the coupler
//! stays `Sync`.

use mbd_core::MarkerId;
use mbd_core::constraint::{Constraint, JacobianBlocks};
use mbd_core::kinematics::Kinematics;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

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
    /// Marker I of the joint.
    pub i: MarkerId,
    /// Marker J of the joint.
    pub j: MarkerId,
    /// Which coordinate.
    pub coordinate: JointCoordinate,
    /// The factor `r` (1/rad or 1/m scaled as the user wants; the equation is `Σ r s = c`).
    pub ratio: f64,
    /// Last angle returned (f64 bits), for unwrapping.
    last: AtomicU64,
}

impl CouplerTerm {
    /// A term `ratio · s` of the joint between markers `i` and `j`.
    pub fn new(i: MarkerId, j: MarkerId, coordinate: JointCoordinate, ratio: f64) -> Self {
        CouplerTerm {
            i,
            j,
            coordinate,
            ratio,
            last: AtomicU64::new(f64::NAN.to_bits()),
        }
    }

    /// The joint coordinate at `kin` (rotation unwrapped against the last value).
    fn value(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        match self.coordinate {
            JointCoordinate::Translation => mi.axis(2).dot(&(mj.origin() - mi.origin())),
            JointCoordinate::Rotation => {
                let xj = mj.axis(0);
                let raw = mi.axis(1).dot(&xj).atan2(mi.axis(0).dot(&xj));
                let last = f64::from_bits(self.last.load(Ordering::Relaxed));
                let angle = if last.is_nan() {
                    raw
                } else {
                    raw + 2.0 * PI * ((last - raw) / (2.0 * PI)).round()
                };
                self.last.store(angle.to_bits(), Ordering::Relaxed);
                angle
            }
        }
    }

    /// Gradient of the coordinate with respect to the bodies of I (slot 0) and J (slot 1).
    fn gradient(&self, kin: &Kinematics) -> ([f64; 6], [f64; 6]) {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        match self.coordinate {
            JointCoordinate::Translation => {
                let z = mi.axis(2);
                let d = mj.origin() - mi.origin();
                let gi = mi.axis_gradient(2, &d);
                let oi = mi.origin_gradient(&z);
                (
                    std::array::from_fn(|k| gi[k] - oi[k]),
                    mj.origin_gradient(&z),
                )
            }
            JointCoordinate::Rotation => {
                // θ = atan2(s, c): dθ = (c ds − s dc) / (c² + s²).
                let (xi, yi, xj) = (mi.axis(0), mi.axis(1), mj.axis(0));
                let (c, s) = (xi.dot(&xj), yi.dot(&xj));
                let n = c * c + s * s;
                let (a, b) = (c / n, -s / n);
                let (gsi, gci) = (mi.axis_gradient(1, &xj), mi.axis_gradient(0, &xj));
                let gi = std::array::from_fn(|k| a * gsi[k] + b * gci[k]);
                let gj = mj.axis_gradient(0, &(yi * a + xi * b));
                (gi, gj)
            }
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
        let markers = terms.iter().flat_map(|t| [t.i, t.j]).collect();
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
    // γ: the finite-difference default (`mbd_core::constraint::numeric`), which is used only
    // for initial conditions.
}
