//! Translational and rotational spring-dampers between two markers, and the piecewise-linear
//! characteristic a nonlinear spring is given by.
//!
//! **Translational** ([`TranslationalSpringDamper`]), along the line between the marker
//! origins, `u = (p_I − p_J)/l`, `l = |p_I − p_J|`, `l' = u·(v_I − v_J)`:
//!
//! ```text
//! F = −(k (l − l0) + c l') + f0        force on I along u, N   (−F u on J)
//! ```
//!
//! with `k` N/m, `c` N s/m, free length `l0` m and preload `f0` N (positive pushes the
//! markers apart). A nonlinear characteristic replaces `k (l − l0)` by a table `s(l − l0)` of
//! spring force (N, positive in tension, i.e. with the sign of `k (l − l0)`) against
//! deflection (m). The two forces are collinear, so the pair is in equilibrium without a
//! moment transfer; the undamped spring is exactly conservative with the energy
//! `∫ s(x) dx` (`k (l − l0)²/2` for the linear one). Below `l` = [`MIN_LENGTH`] the line is
//! undefined (and the derivative of `u`, `(I − u uᵀ)/l`, unbounded): the element applies
//! nothing there, and its Jacobian is zero.
//!
//! **Rotational** ([`RotationalSpringDamper`]), about the common z axis of I and J (kept
//! parallel by a revolute or cylindrical joint, say):
//!
//! ```text
//! θ  = atan2(x_I·y_J, x_I·x_J)             angle of I's x axis about J's z axis, rad
//! Δ  = θ − θ0 wrapped into [−π, π)          no state, so no unwrapping over turns
//! θ' = z_J·(ω_I − ω_J)                      rad/s
//! T  = −k Δ − c θ' + t0                     torque on I about z_J, N m   (−T z_J on J)
//! ```
//!
//! with `k` N m/rad, `c` N m s/rad, `t0` N m. The torque jumps where `Δ` passes a half-turn
//! (±π): the element is meant for relative rotations well inside one turn. When the z axes
//! are parallel `θ'` is the exact rate of `θ` and the undamped spring is conservative. Where
//! `x_I` is (within [`MIN_PROJECTION`]) parallel to `z_J` the angle is undefined: `θ = 0`
//! there (as `atan2(0, 0)`), and its derivative zero.

use crate::error::{Check, ElementError};
use crate::relative::marker_axes;
use mbd_core::MarkerId;
use mbd_core::force::{
    ForceElement, ForceJacobian, ForceSink, TwistJacobian, angular_velocity_twist, arm_twist,
    axis_twist, point_twist, point_velocity_twist,
};
use mbd_core::function::{Extrapolation, PiecewiseLinear, ScalarFunction};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Mat3, Vec3};
use std::f64::consts::PI;

/// The shortest line a [`TranslationalSpringDamper`] acts along, m: 1 nm, far below any
/// spring's length and far above the rounding of positions of the order of metres (~1e-16 m),
/// so that the direction `u` is accurate where it is used.
pub const MIN_LENGTH: f64 = 1e-9;

/// The smallest projection `|x_I − (x_I·z_J) z_J|` of I's x axis on J's xy plane for which a
/// [`RotationalSpringDamper`]'s angle is defined (module docs): 1e-9, where the angle's
/// derivative (its inverse) is 1e9 rad/rad, far beyond any meaningful use.
pub const MIN_PROJECTION: f64 = 1e-9;

/// The line from J to I, `(l, u)`, if at least [`MIN_LENGTH`] long.
fn line(r: &Vec3) -> Option<(f64, Vec3)> {
    let l = r.norm();
    (l >= MIN_LENGTH).then(|| (l, r / l))
}

/// `(θ, (∂θ/∂a, ∂θ/∂b))` with `θ = atan2(a, b)` (`a = x_I·y_J`, `b = x_I·x_J`):
/// `∂θ/∂(a, b) = (b, −a)/(a² + b²)`; `(0, (0, 0))` where the projection `√(a² + b²)` is below
/// [`MIN_PROJECTION`] (module docs).
fn angle(a: f64, b: f64) -> (f64, (f64, f64)) {
    let n2 = a * a + b * b;
    if n2 < MIN_PROJECTION * MIN_PROJECTION {
        (0.0, (0.0, 0.0))
    } else {
        (a.atan2(b), (b / n2, -a / n2))
    }
}

/// `∫_0^x f` for a piecewise-linear table extended linearly beyond its ends (exact: the
/// trapezoidal rule on each linear piece between 0, the knots inside `(0, x)` and `x`).
fn table_integral(t: &PiecewiseLinear, x: f64) -> f64 {
    let (lo, hi) = if x >= 0.0 { (0.0, x) } else { (x, 0.0) };
    let mut points = vec![lo];
    points.extend(t.knots().iter().copied().filter(|k| *k > lo && *k < hi));
    points.push(hi);
    let s: f64 = points
        .windows(2)
        .map(|w| 0.5 * (t.value(w[0]) + t.value(w[1])) * (w[1] - w[0]))
        .sum();
    if x >= 0.0 { s } else { -s }
}

/// A spring-damper along the line between two marker origins: module docs.
#[derive(Debug, Clone)]
pub struct TranslationalSpringDamper {
    name: String,
    markers: [MarkerId; 2],
    /// `k`, N/m (unused with a table).
    stiffness: f64,
    /// `c`, N s/m.
    damping: f64,
    /// `l0`, m.
    free_length: f64,
    /// `f0`, N (positive pushes apart).
    preload: f64,
    /// `s(l − l0)`, N against m, replacing `k (l − l0)`.
    table: Option<PiecewiseLinear>,
}

impl TranslationalSpringDamper {
    /// A linear spring-damper between markers `i` and `j` with stiffness `k` (N/m), damping
    /// `c` (N s/m) and free length `free_length` (m); all non-negative and finite.
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        k: f64,
        c: f64,
        free_length: f64,
    ) -> Result<Self, ElementError> {
        let name = name.into();
        let check = Check {
            kind: "spring-damper",
            name: &name,
        };
        check.non_negative("stiffness k (N/m)", k)?;
        check.non_negative("damping c (N s/m)", c)?;
        check.non_negative("free length l0 (m)", free_length)?;
        Ok(TranslationalSpringDamper {
            name,
            markers: [i, j],
            stiffness: k,
            damping: c,
            free_length,
            preload: 0.0,
            table: None,
        })
    }

    /// The same element with preload `f0` (N, positive pushes the markers apart).
    pub fn with_preload(mut self, f0: f64) -> Result<Self, ElementError> {
        let check = Check {
            kind: "spring-damper",
            name: &self.name,
        };
        self.preload = check.finite("preload f0 (N)", f0)?;
        Ok(self)
    }

    /// The same element with the spring force given by a table of `(deflection l − l0 (m),
    /// force (N, positive in tension))` points instead of `k (l − l0)`: at least two, with
    /// strictly increasing deflections; extended linearly beyond the ends.
    pub fn with_force_table(mut self, points: &[(f64, f64)]) -> Result<Self, ElementError> {
        let (x, y): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
        let table = PiecewiseLinear::new(x, y, Extrapolation::Linear).map_err(|source| {
            ElementError::InvalidTable {
                kind: "spring-damper",
                name: self.name.clone(),
                source,
            }
        })?;
        self.table = Some(table);
        Ok(self)
    }

    /// Spring force (N, positive in tension) at deflection `x = l − l0` (m).
    pub fn spring_force(&self, x: f64) -> f64 {
        match &self.table {
            Some(t) => t.value(x),
            None => self.stiffness * x,
        }
    }

    /// Spring stiffness `ds/dx` (N/m) at deflection `x = l − l0` (m): `k`, or the slope of
    /// the table's piece holding `x`.
    pub fn spring_stiffness(&self, x: f64) -> f64 {
        match &self.table {
            Some(t) => t.derivative(x),
            None => self.stiffness,
        }
    }

    /// Elastic energy at deflection `x = l − l0` (m), J (joules): `∫_0^x s`.
    pub fn spring_energy(&self, x: f64) -> f64 {
        match &self.table {
            Some(t) => table_integral(t, x),
            None => 0.5 * self.stiffness * x * x,
        }
    }

    /// `(l, l', F)`: length (m), its rate (m/s), and the force on I along `u` (N) at `kin`.
    pub fn state(&self, kin: &Kinematics) -> (f64, f64, f64) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let r = i.origin() - j.origin();
        let Some((l, u)) = line(&r) else {
            return (r.norm(), 0.0, 0.0);
        };
        let rate = u.dot(&(i.velocity() - j.velocity()));
        (l, rate, self.line_force(l, rate))
    }

    /// `F = −(s(l − l0) + c l') + f0` at length `l` (m) and rate `l'` (m/s), N.
    fn line_force(&self, l: f64, rate: f64) -> f64 {
        -(self.spring_force(l - self.free_length) + self.damping * rate) + self.preload
    }

    /// Force on I along `u = (p_I − p_J)/l` at `kin`, N (negative pulls I towards J).
    pub fn force_on_i(&self, kin: &Kinematics) -> f64 {
        self.state(kin).2
    }

    /// Length `l` between the marker origins at `kin`, m.
    pub fn length(&self, kin: &Kinematics) -> f64 {
        self.state(kin).0
    }

    /// Free length `l0`, m.
    pub fn free_length(&self) -> f64 {
        self.free_length
    }
}

impl ForceElement for TranslationalSpringDamper {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let Some((l, u)) = line(&(i.origin() - j.origin())) else {
            return;
        };
        let f = self.line_force(l, u.dot(&(i.velocity() - j.velocity())));
        sink.add_force_at_marker(&i, &(u * f));
        sink.add_force_at_marker(&j, &(u * -f));
    }

    /// Analytic, with `r = p_I − p_J`, `ṙ = v_I − v_J` (marker velocities):
    ///
    /// ```text
    /// ∂l = uᵀ ∂r       ∂u = (I − u uᵀ) ∂r / l       ∂l' = ṙᵀ ∂u + uᵀ ∂ṙ
    /// ∂F = −s'(l − l0) ∂l − c ∂l'                    ∂(u F) = F ∂u + u ∂F
    /// ```
    ///
    /// applied at the two marker origins (`s'` the table's slope on the piece holding the
    /// deflection: at a knot, the piece to the right). Zero below [`MIN_LENGTH`] (no load).
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let Some((l, u)) = line(&(i.origin() - j.origin())) else {
            return true;
        };
        let r_dot = i.velocity() - j.velocity();
        let rate = u.dot(&r_dot);
        let f = self.line_force(l, rate);
        let k = self.spring_stiffness(l - self.free_length);
        let (rho_i, rho_j) = (i.body.a * i.s_body, j.body.a * j.s_body);
        let project = (Mat3::identity() - u * u.transpose()) / l;
        let sides = [
            (
                point_twist(&rho_i),
                point_velocity_twist(&i.body.omega(), &rho_i),
            ),
            (
                -point_twist(&rho_j),
                -point_velocity_twist(&j.body.omega(), &rho_j),
            ),
        ];
        for (s, (d_r, d_r_dot)) in sides.iter().enumerate() {
            let (body, bk) = if s == 0 {
                (i.body_ref, i.body)
            } else {
                (j.body_ref, j.body)
            };
            let d_u = project * *d_r;
            let d_l = u.transpose() * *d_r;
            let d_rate = r_dot.transpose() * d_u + u.transpose() * *d_r_dot;
            let d_f_scalar = d_l * -k - d_rate * self.damping;
            let d_f = d_u * f + u * d_f_scalar;
            let zero = TwistJacobian::zeros();
            let (arm_i, arm_j) = if s == 0 {
                (arm_twist(&rho_i), zero)
            } else {
                (zero, arm_twist(&rho_j))
            };
            jac.add_force_at(i.body_ref, body, bk, &rho_i, &(u * f), &d_f, &arm_i);
            jac.add_force_at(j.body_ref, body, bk, &rho_j, &(u * -f), &-d_f, &arm_j);
        }
        true
    }

    fn channel_names(&self) -> Vec<String> {
        ["length", "rate", "force"]
            .iter()
            .map(|c| format!("{}.{c}", self.name))
            .collect()
    }

    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let (l, v, f) = self.state(kin);
        row.extend([l, v, f]);
    }
}

/// A torsional spring-damper about the common z axis of I and J: module docs.
#[derive(Debug, Clone)]
pub struct RotationalSpringDamper {
    name: String,
    markers: [MarkerId; 2],
    /// `k`, N m/rad.
    stiffness: f64,
    /// `c`, N m s/rad.
    damping: f64,
    /// `θ0`, rad.
    free_angle: f64,
    /// `t0`, N m.
    preload: f64,
}

impl RotationalSpringDamper {
    /// A torsional spring-damper on marker `i` about marker `j`'s z axis, stiffness `k`
    /// (N m/rad) and damping `c` (N m s/rad) non-negative, free angle `theta0` (rad) finite.
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        k: f64,
        c: f64,
        theta0: f64,
    ) -> Result<Self, ElementError> {
        let name = name.into();
        let check = Check {
            kind: "rotational spring-damper",
            name: &name,
        };
        check.non_negative("stiffness k (N m/rad)", k)?;
        check.non_negative("damping c (N m s/rad)", c)?;
        check.finite("free angle θ0 (rad)", theta0)?;
        Ok(RotationalSpringDamper {
            name,
            markers: [i, j],
            stiffness: k,
            damping: c,
            free_angle: theta0,
            preload: 0.0,
        })
    }

    /// The same element with preload torque `t0` (N m, on I about z_J).
    pub fn with_preload(mut self, t0: f64) -> Result<Self, ElementError> {
        let check = Check {
            kind: "rotational spring-damper",
            name: &self.name,
        };
        self.preload = check.finite("preload t0 (N m)", t0)?;
        Ok(self)
    }

    /// `(θ, Δ, θ', T)` at `kin`: angle in (−π, π], deflection in [−π, π) (rad), rate
    /// (rad/s), torque on I about z_J (N m).
    pub fn state(&self, kin: &Kinematics) -> (f64, f64, f64, f64) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let (a_i, a_j) = (marker_axes(&i), marker_axes(&j));
        let x_i = a_i.column(0);
        let (theta, _) = angle(x_i.dot(&a_j.column(1)), x_i.dot(&a_j.column(0)));
        let delta = wrap(theta - self.free_angle);
        let rate = a_j.column(2).dot(&(i.body.omega() - j.body.omega()));
        let t = -self.stiffness * delta - self.damping * rate + self.preload;
        (theta, delta, rate, t)
    }

    /// Torque on I about J's z axis at `kin`, N m.
    pub fn torque_on_i(&self, kin: &Kinematics) -> f64 {
        self.state(kin).3
    }

    /// Elastic energy `k Δ²/2` at `kin`, J (joules).
    pub fn spring_energy(&self, kin: &Kinematics) -> f64 {
        let d = self.state(kin).1;
        0.5 * self.stiffness * d * d
    }
}

/// `a` wrapped into `[−π, π)` (unchanged, hence exact, when already there).
fn wrap(a: f64) -> f64 {
    if (-PI..PI).contains(&a) {
        a
    } else {
        (a + PI).rem_euclid(2.0 * PI) - PI
    }
}

impl ForceElement for RotationalSpringDamper {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let z_j = marker_axes(&j).column(2).into_owned();
        let t = self.state(kin).3;
        sink.add_torque(i.body_ref, &(z_j * t));
        sink.add_torque(j.body_ref, &(z_j * -t));
    }

    /// Analytic, with `a = x_I·y_J`, `b = x_I·x_J` (so `θ = atan2(a, b)`), `w = ω_I − ω_J`
    /// and the small rotations `δπ_I`, `δπ_J` of the bodies:
    ///
    /// ```text
    /// ∂θ = (b ∂a − a ∂b) / (a² + b²)    ∂a = (x_I × y_J)·δπ_I + (y_J × x_I)·δπ_J   (b: x_J for y_J)
    ///                                  (zero below MIN_PROJECTION, as θ = 0 there)
    /// ∂θ' = z_J·(δω_I − δω_J) + (z_J × w)·δπ_J        ∂T = −k ∂θ − c ∂θ'
    /// ∂(z_J T) = z_J ∂T − T [z_J]ₓ δπ_J               (the negative on J)
    /// ```
    ///
    /// (`Δ` has the derivative of `θ` except at the wrap, where the torque jumps.)
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let (a_i, a_j) = (marker_axes(&i), marker_axes(&j));
        let x_i = a_i.column(0).into_owned();
        let (x_j, y_j, z_j) = (
            a_j.column(0).into_owned(),
            a_j.column(1).into_owned(),
            a_j.column(2).into_owned(),
        );
        let (a, b) = (x_i.dot(&y_j), x_i.dot(&x_j));
        let w = i.body.omega() - j.body.omega();
        let t = self.state(kin).3;
        let d_omega = angular_velocity_twist();
        let (d_x_i, d_x_j, d_y_j) = (axis_twist(&x_i), axis_twist(&x_j), axis_twist(&y_j));
        let d_z_j = axis_twist(&z_j);
        let (_, (theta_a, theta_b)) = angle(a, b);
        let sides = [
            (
                y_j.transpose() * d_x_i,
                x_j.transpose() * d_x_i,
                z_j.transpose() * d_omega,
                i.body_ref,
                i.body,
            ),
            (
                x_i.transpose() * d_y_j,
                x_i.transpose() * d_x_j,
                w.transpose() * d_z_j - z_j.transpose() * d_omega,
                j.body_ref,
                j.body,
            ),
        ];
        for (s, (d_a, d_b, d_rate, body, bk)) in sides.iter().enumerate() {
            let d_theta = *d_a * theta_a + *d_b * theta_b;
            let d_t = d_theta * -self.stiffness - *d_rate * self.damping;
            let mut d_n: TwistJacobian = z_j * d_t;
            if s == 1 {
                d_n += d_z_j * t;
            }
            jac.add_torque(i.body_ref, *body, bk, &d_n);
            jac.add_torque(j.body_ref, *body, bk, &-d_n);
        }
        true
    }

    fn channel_names(&self) -> Vec<String> {
        ["angle", "rate", "torque"]
            .iter()
            .map(|c| format!("{}.{c}", self.name))
            .collect()
    }

    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let (theta, _, rate, t) = self.state(kin);
        row.extend([theta, rate, t]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relative_jacobian::tests::{pair_state, two_bodies};
    use mbd_core::force::MixedJacobian;
    use mbd_core::force::check_jacobian;
    use mbd_core::math::Vec3;

    /// Relative placements of I in J's frame `(d, θ, (d', ω))` for the spring checks.
    fn placements() -> [(Vec3, Vec3, (Vec3, Vec3)); 3] {
        [
            (
                Vec3::new(0.202, 0.0, 0.0),
                Vec3::zeros(),
                (Vec3::zeros(), Vec3::zeros()),
            ),
            (
                Vec3::new(0.15, 0.12, -0.05),
                Vec3::new(0.1, -0.2, 0.3),
                (Vec3::new(0.3, -0.2, 0.5), Vec3::new(2.0, -1.0, 3.0)),
            ),
            (
                Vec3::new(-0.05, 0.1, 0.17),
                Vec3::new(-0.4, 0.1, 1.2),
                (Vec3::new(-0.4, 0.1, 0.2), Vec3::new(-3.0, 2.0, 5.0)),
            ),
        ]
    }

    /// A damped, preloaded spring with a force table (the deflections, 2, −1.5 and 3.5 mm,
    /// stay 1.5 mm or more from the knots, far beyond the steps) and a linear one, between two bodies spinning
    /// at 200 rad/s: the analytic Jacobian against central differences of the load. Bound
    /// 1e-7 of each row's scale: truncation `h² f'''/6` ~1e-11 (the line's direction varies on
    /// the scale of `l` = 0.2 m), round-off `ε |f| / h` ~ 2e-16 · 1e3 N / 1e-6 m ~ 2e-7 N/m
    /// against row scales ~1e5 N/m. The table's Jacobian built with the linear stiffness
    /// fails it.
    #[test]
    fn translational_jacobian_matches_differences_of_the_load() {
        let (model, mi, mj) = two_bodies();
        let linear = TranslationalSpringDamper::new("s", mi, mj, 2e5, 300.0, 0.2)
            .unwrap()
            .with_preload(150.0)
            .unwrap();
        let tabled = linear
            .clone()
            .with_force_table(&[(-0.01, -3000.0), (0.0, 0.0), (0.005, 2000.0), (0.02, 2e4)])
            .unwrap();
        let mut worst = 0.0f64;
        for (d, theta, rates) in placements() {
            let bodies = pair_state(&model, (mi, mj), d, theta, 200.0, rates);
            for spring in [&linear, &tabled] {
                let check = check_jacobian(spring, &model, &bodies).expect("analytic");
                assert!(check.worst < 1e-7, "d {d:?}: {check}");
                worst = worst.max(check.worst);
            }
            let bad =
                check_jacobian(&MixedJacobian::new(&tabled, &linear), &model, &bodies).unwrap();
            println!("wrong Jacobian caught: {:.1e}", bad.worst);
            assert!(bad.worst > 1e-3, "a wrong table slope passes: {bad}");
        }
        println!("translational spring-damper: worst relative difference {worst:.1e}");
    }

    /// A damped, preloaded torsional spring at general (non-parallel z axes) relative
    /// placements: bound and round-off as for the translational spring (torques ~1e2 N m,
    /// row scales ~1e3 N m/rad). Without the preload's turning with `z_J` in the Jacobian
    /// (the Jacobian of the unloaded spring) the check fails.
    #[test]
    fn rotational_jacobian_matches_differences_of_the_load() {
        let (model, mi, mj) = two_bodies();
        let plain = RotationalSpringDamper::new("r", mi, mj, 800.0, 2.0, 0.3).unwrap();
        let loaded = plain.clone().with_preload(-40.0).unwrap();
        let mut worst = 0.0f64;
        for (d, theta, rates) in placements() {
            let bodies = pair_state(&model, (mi, mj), d, theta, 200.0, rates);
            for spring in [&plain, &loaded] {
                let check = check_jacobian(spring, &model, &bodies).expect("analytic");
                assert!(check.worst < 1e-7, "θ {theta:?}: {check}");
                worst = worst.max(check.worst);
            }
            let bad =
                check_jacobian(&MixedJacobian::new(&loaded, &plain), &model, &bodies).unwrap();
            println!("wrong Jacobian caught: {:.1e}", bad.worst);
            assert!(
                bad.worst > 1e-3,
                "the preload's turning is not checked: {bad}"
            );
        }
        println!("rotational spring-damper: worst relative difference {worst:.1e}");
    }

    /// I's x axis along J's z axis (θ = atan2(0, 0) undefined, `a² + b²` ~ 1e-33): the
    /// Jacobian is finite, the angle's part zero (as `load`'s θ = 0 there); 0.1 rad from that
    /// pose it matches the differences to the bound of the test above (there `a² + b²` ~ 1e-2,
    /// the angle's derivative ~10 rad/rad and its third derivative ~1e3: truncation ~1e-9).
    /// And the translational spring's line is undefined below [`MIN_LENGTH`].
    #[test]
    fn rotational_jacobian_is_finite_where_the_angle_is_undefined() {
        let (model, mi, mj) = two_bodies();
        let spring = RotationalSpringDamper::new("r", mi, mj, 800.0, 2.0, 0.3)
            .unwrap()
            .with_preload(-40.0)
            .unwrap();
        let rates = (Vec3::new(0.3, -0.2, 0.5), Vec3::new(2.0, -1.0, 3.0));
        let d = Vec3::new(0.05, 0.1, 0.17);
        let ground = mbd_core::kinematics::BodyKin::ground();
        // R_y(−π/2) takes x to z: x_I ∥ z_J.
        let at = pair_state(
            &model,
            (mi, mj),
            d,
            Vec3::new(0.0, -PI / 2.0, 0.0),
            200.0,
            rates,
        );
        let kin = Kinematics::new(0.0, &model, &at, &ground);
        let (theta, _, _, t) = spring.state(&kin);
        assert_eq!(theta, 0.0);
        assert!(t.is_finite());
        // The differences jump with θ here, but are finite: so is every analytic entry (a NaN
        // or an infinity would make the worst difference infinite).
        let check = check_jacobian(&spring, &model, &at).expect("analytic");
        assert!(check.worst.is_finite(), "{check}");
        let mut worst = 0.0f64;
        for off in [0.1, -0.1, 0.3] {
            let near = Vec3::new(0.02, -PI / 2.0 + off, -0.03);
            let bodies = pair_state(&model, (mi, mj), d, near, 200.0, rates);
            let check = check_jacobian(&spring, &model, &bodies).expect("analytic");
            assert!(check.worst < 1e-7, "{off} rad off: {check}");
            worst = worst.max(check.worst);
        }
        println!("rotational spring near x_I ∥ z_J: worst relative difference {worst:.1e}");
        let line = line(&Vec3::new(0.0, 0.5 * MIN_LENGTH, 0.0));
        assert!(line.is_none());
    }

    fn table(points: &[(f64, f64)]) -> TranslationalSpringDamper {
        TranslationalSpringDamper::new("s", MarkerId(0), MarkerId(1), 0.0, 0.0, 0.1)
            .unwrap()
            .with_force_table(points)
            .unwrap()
    }

    #[test]
    fn table_interpolates_extends_and_integrates() {
        let t = table(&[(-1.0, -2.0), (0.0, 0.0), (2.0, 1.0)]);
        assert_eq!(t.spring_force(0.5), 0.25);
        assert_eq!(t.spring_force(4.0), 2.0); // last segment extended, slope 0.5
        assert_eq!(t.spring_force(-2.0), -4.0); // first segment extended, slope 2
        // ∫_0^2 = 1 (triangle), ∫_0^-1 of 2x = 1, ∫_0^4 = 1 + ∫_2^4 (1 + (x − 2)/2) = 4,
        // ∫_0^-2 = 4; and a table not through the origin: ∫_0^1 (1 + x) = 1.5.
        for (x, e) in [
            (2.0, 1.0),
            (-1.0, 1.0),
            (4.0, 4.0),
            (-2.0, 4.0),
            (0.5, 0.0625),
        ] {
            assert!(
                (t.spring_energy(x) - e).abs() < 1e-15,
                "∫_0^{x} = {}",
                t.spring_energy(x)
            );
        }
        let u = table(&[(-3.0, -2.0), (3.0, 4.0)]);
        assert!((u.spring_energy(1.0) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn bad_tables_are_refused() {
        let s =
            TranslationalSpringDamper::new("s", MarkerId(0), MarkerId(1), 1.0, 0.0, 0.1).unwrap();
        let e = s.clone().with_force_table(&[(0.0, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("at least 2 points"), "{e}");
        let e = s
            .clone()
            .with_force_table(&[(0.0, 0.0), (1.0, 1.0), (1.0, 3.0)])
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("spring-damper \"s\": force table: PiecewiseLinear: expected strictly increasing abscissae"),
            "{e}"
        );
        assert!(s.with_force_table(&[(0.0, 1.0), (f64::NAN, 2.0)]).is_err());
    }

    #[test]
    fn bad_spring_parameters_are_refused() {
        let (i, j) = (MarkerId(0), MarkerId(1));
        assert!(TranslationalSpringDamper::new("s", i, j, -1.0, 0.0, 0.1).is_err());
        assert!(TranslationalSpringDamper::new("s", i, j, 1.0, f64::NAN, 0.1).is_err());
        assert!(TranslationalSpringDamper::new("s", i, j, 1.0, 0.0, -0.1).is_err());
        assert!(RotationalSpringDamper::new("r", i, j, 1.0, -1.0, 0.0).is_err());
        assert!(RotationalSpringDamper::new("r", i, j, 1.0, 0.0, f64::INFINITY).is_err());
    }

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap(0.3), 0.3);
        assert!((wrap(0.3 + 4.0 * PI) - 0.3).abs() < 1e-14);
        assert!((wrap(PI) + PI).abs() < 1e-15);
        assert!((wrap(-PI) + PI).abs() < 1e-15);
        assert!((wrap(3.0 - (-3.0)) - (6.0 - 2.0 * PI)).abs() < 1e-15);
    }
}
