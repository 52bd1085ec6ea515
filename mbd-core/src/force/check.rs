//! Checking an element's analytic [`ForceElement::jacobian`] against central differences of
//! its [`ForceElement::load`], through the same body coordinates (`BodyKin::perturbed`).

use super::jacobian::BLOCK;
use super::{ForceElement, ForceJacobian, ForceSink};
use crate::kinematics::{BodyKin, Kinematics};
use crate::math::Vec3;
use crate::model::Model;
use std::fmt;

/// The worst entry of a Jacobian check ([`check_jacobian`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianCheck {
    /// `|analytic − numeric| / scale` at the worst entry.
    pub worst: f64,
    /// Output body (`BodyId` index) of the worst entry.
    pub out: usize,
    /// Input body of the worst entry.
    pub inp: usize,
    /// Row: 0..3 force, 3..6 torque.
    pub row: usize,
    /// Column: 0..6 coordinates `q`, 6..12 velocities `u`.
    pub col: usize,
    /// The analytic entry.
    pub analytic: f64,
    /// The central difference.
    pub numeric: f64,
    /// The scale the difference is divided by: the largest central difference in the same
    /// row of the same output body (over all inputs and columns), at least 1e-9 of the
    /// largest of all.
    pub scale: f64,
}

impl fmt::Display for JacobianCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "worst relative difference {:.2e} at body {} row {} / body {} column {}: analytic {:e}, central difference {:e} (row scale {:e})",
            self.worst,
            self.out,
            self.row,
            self.inp,
            self.col,
            self.analytic,
            self.numeric,
            self.scale
        )
    }
}

/// Compare `element`'s analytic Jacobian at time `t` and per-body kinematics `bodies` (of
/// `model`, indexed by `BodyId`) with central differences of its load, extrapolated from the
/// steps `h = 1e-6 (1 + |x|)` (`|x|` at most π for an angle) and `h/2`: `(4 D(h/2) − D(h))/3`,
/// whose truncation error `~h⁴ f⁽⁵⁾` stays below 1e-8 of the row scale even for a load
/// varying on the scale of 20 µm (a contact's penetration), ~1e-20 for one varying on the
/// scale of 1 m or 1 rad; the round-off is `~2 ε |f| / h`, 4e-10 of `|f|` per unit
/// coordinate.
///
/// `None` when the element provides no Jacobian, when all its markers are on ground (there is
/// nothing to compare), and when `bodies` holds fewer kinematics than `model` has bodies.
pub fn check_jacobian_at(
    element: &dyn ForceElement,
    model: &Model,
    t: f64,
    bodies: &[BodyKin],
) -> Option<JacobianCheck> {
    let mut unique: Vec<usize> = element
        .markers()
        .iter()
        .filter_map(|m| model.markers()[m.0].body.id().map(|b| b.0))
        .collect();
    unique.sort_unstable();
    unique.dedup();
    if unique.is_empty() || bodies.len() < model.bodies().len() {
        return None;
    }
    let n = unique.len();
    let ground = BodyKin::ground();
    let kin = Kinematics::new(t, model, bodies, &ground);
    let mut blocks = vec![0.0; n * n * BLOCK];
    let mut jac = ForceJacobian::new(&unique, &mut blocks);
    if !element.jacobian(&kin, &mut jac) {
        return None;
    }
    let analytic = |o: usize, i: usize, r: usize, c: usize| jac.block(o, i)[12 * r + c];
    let mut force = vec![Vec3::zeros(); bodies.len()];
    let mut torque = vec![Vec3::zeros(); bodies.len()];
    let mut load = |kin: &Kinematics| {
        force.iter_mut().for_each(|f| *f = Vec3::zeros());
        torque.iter_mut().for_each(|f| *f = Vec3::zeros());
        element.load(kin, &mut ForceSink::new(&mut force, &mut torque));
        unique
            .iter()
            .map(|&b| [force[b], torque[b]])
            .collect::<Vec<_>>()
    };
    // Row r of block (out so, in si), columns 0..12, at ((so · 6 + r) · n + si).
    let at = |so: usize, r: usize, si: usize| (so * 6 + r) * n + si;
    let mut numeric = vec![[0.0; 12]; 6 * n * n];
    for (si, &b) in unique.iter().enumerate() {
        let k0 = bodies[b];
        let (q, u) = (k0.coordinates(), k0.velocities());
        for c in 0..12 {
            let x = if c < 6 { q[c] } else { u[c - 6] };
            let h = 1e-6 * (1.0 + BodyKin::step_magnitude(c, x));
            // Central differences at h and h/2, extrapolated (Richardson): (4 D(h/2) − D(h))/3.
            let mut central = |h: f64| {
                let (kp, km) = (k0.perturbed(c, h), k0.perturbed(c, -h));
                let lp = load(&kin.replacing(b, &kp));
                let lm = load(&kin.replacing(b, &km));
                let mut d = vec![[0.0; 6]; n];
                for so in 0..n {
                    for r in 0..6 {
                        d[so][r] = (lp[so][r / 3][r % 3] - lm[so][r / 3][r % 3]) / (2.0 * h);
                    }
                }
                d
            };
            let (coarse, fine) = (central(h), central(0.5 * h));
            for so in 0..n {
                for r in 0..6 {
                    numeric[at(so, r, si)][c] = (4.0 * fine[so][r] - coarse[so][r]) / 3.0;
                }
            }
        }
    }
    let largest = numeric.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = JacobianCheck {
        worst: 0.0,
        out: unique[0],
        inp: unique[0],
        row: 0,
        col: 0,
        analytic: 0.0,
        numeric: 0.0,
        scale: 0.0,
    };
    for so in 0..n {
        for r in 0..6 {
            let row_scale = (0..n)
                .flat_map(|si| numeric[at(so, r, si)].iter())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = row_scale.max(1e-9 * largest).max(f64::MIN_POSITIVE);
            for si in 0..n {
                for (c, &d) in numeric[at(so, r, si)].iter().enumerate() {
                    let a = analytic(so, si, r, c);
                    let e = (a - d).abs() / scale;
                    if e > worst.worst || e.is_nan() {
                        worst = JacobianCheck {
                            worst: if e.is_nan() { f64::INFINITY } else { e },
                            out: unique[so],
                            inp: unique[si],
                            row: r,
                            col: c,
                            analytic: a,
                            numeric: d,
                            scale,
                        };
                    }
                }
            }
        }
    }
    Some(worst)
}

/// An element with the load of one element and the Jacobian of another: the failing control
/// of a Jacobian test, showing that [`check_jacobian`] catches a wrong Jacobian (the
/// Jacobian of the same element without one of its terms, say).
pub struct MixedJacobian<'a> {
    /// The element whose name, markers and load are used.
    pub load: &'a dyn ForceElement,
    /// The element whose Jacobian is used.
    pub jacobian: &'a dyn ForceElement,
}

impl<'a> MixedJacobian<'a> {
    /// The load of `load` with the Jacobian of `jacobian`.
    pub fn new(load: &'a dyn ForceElement, jacobian: &'a dyn ForceElement) -> Self {
        MixedJacobian { load, jacobian }
    }
}

impl ForceElement for MixedJacobian<'_> {
    fn name(&self) -> &str {
        self.load.name()
    }
    fn markers(&self) -> &[crate::body::MarkerId] {
        self.load.markers()
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        self.load.load(kin, sink)
    }
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        self.jacobian.jacobian(kin, jac)
    }
}

/// [`check_jacobian_at`] at time 0.
pub fn check_jacobian(
    element: &dyn ForceElement,
    model: &Model,
    bodies: &[BodyKin],
) -> Option<JacobianCheck> {
    check_jacobian_at(element, model, 0.0, bodies)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{Body, BodyRef, MarkerId, cuboid_inertia};
    use crate::force::{TwistJacobian, arm_twist, point_twist};
    use crate::math::{Euler313, Frame};
    use crate::model::ModelBuilder;

    /// A spring from a body point to a fixed point; `wrong` drops the moment-arm term
    /// `−[f]ₓ ∂ρ` of the torque derivative.
    struct Anchor {
        m: [MarkerId; 1],
        wrong: bool,
    }

    const K: f64 = 1e4;

    impl ForceElement for Anchor {
        fn name(&self) -> &str {
            "anchor"
        }
        fn markers(&self) -> &[MarkerId] {
            &self.m
        }
        fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
            let m = kin.marker(self.m[0]);
            sink.add_force_at_marker(&m, &(-K * m.origin()));
        }
        fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
            let m = kin.marker(self.m[0]);
            let rho = m.body.a * m.s_body;
            let d_arm = if self.wrong {
                TwistJacobian::zeros()
            } else {
                arm_twist(&rho)
            };
            let f = -K * m.origin();
            jac.add_force_at(
                m.body_ref,
                m.body_ref,
                m.body,
                &rho,
                &f,
                &(point_twist(&rho) * -K),
                &d_arm,
            );
            true
        }
    }

    /// The right Jacobian passes at 1e-7 (central differences agree to ~1e-10 here); one
    /// missing term, of relative size |f|·|ρ| / (k |ρ|²) ~ |r|/|ρ| ~ 0.2, fails it.
    #[test]
    fn the_check_passes_a_right_and_catches_a_wrong_jacobian() {
        let mut mb = ModelBuilder::new();
        let b = mb.add_body(Body::new("b", 1.0, cuboid_inertia(1.0, 0.1, 0.1, 0.1)));
        let m = mb.add_marker(
            "b.m",
            BodyRef::Body(b),
            Frame::at(Vec3::new(0.1, 0.02, -0.03)),
        );
        let model = mb.build().unwrap();
        let r_ref = Euler313::new(0.2, 0.4, 0.6).matrix();
        let body = BodyKin::new(
            &r_ref,
            &[0.02, -0.01, 0.005, 0.3, 1.1, -0.4],
            &[0.1, 0.2, 0.3],
            &[1.0, -2.0, 3.0],
        );
        let right = check_jacobian(
            &Anchor {
                m: [m],
                wrong: false,
            },
            &model,
            &[body],
        )
        .unwrap();
        assert!(right.worst < 1e-7, "{right}");
        let wrong = check_jacobian(
            &Anchor {
                m: [m],
                wrong: true,
            },
            &model,
            &[body],
        )
        .unwrap();
        assert!(wrong.worst > 1e-2, "{wrong}");
        assert!(
            (3..6).contains(&wrong.row) && (3..6).contains(&wrong.col),
            "{wrong}"
        );
    }

    /// An element on ground only, and fewer kinematics than bodies: `None`, not a panic.
    #[test]
    fn nothing_to_check_is_none() {
        let mut mb = ModelBuilder::new();
        let b = mb.add_body(Body::new("b", 1.0, cuboid_inertia(1.0, 0.1, 0.1, 0.1)));
        let on_ground = mb.add_marker("g.m", BodyRef::Ground, Frame::at(Vec3::zeros()));
        let on_body = mb.add_marker("b.m", BodyRef::Body(b), Frame::at(Vec3::zeros()));
        let model = mb.build().unwrap();
        let body = BodyKin::ground();
        let grounded = Anchor {
            m: [on_ground],
            wrong: false,
        };
        assert_eq!(check_jacobian(&grounded, &model, &[body]), None);
        let anchored = Anchor {
            m: [on_body],
            wrong: false,
        };
        assert_eq!(check_jacobian(&anchored, &model, &[]), None);
    }
}
