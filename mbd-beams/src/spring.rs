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
//! `∫ s(x) dx` (`k (l − l0)²/2` for the linear one). At `l = 0` the line is undefined and the
//! element applies nothing.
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
//! are parallel `θ'` is the exact rate of `θ` and the undamped spring is conservative.

use crate::error::{Check, ElementError};
use crate::relative::marker_axes;
use mbd_core::MarkerId;
use mbd_core::force::{ForceElement, ForceSink};
use mbd_core::function::{Extrapolation, PiecewiseLinear, ScalarFunction};
use mbd_core::kinematics::Kinematics;
use std::f64::consts::PI;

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
        let l = r.norm();
        if l == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let rate = r.dot(&(i.velocity() - j.velocity())) / l;
        let f = -(self.spring_force(l - self.free_length) + self.damping * rate) + self.preload;
        (l, rate, f)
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
        let r = i.origin() - j.origin();
        let l = r.norm();
        if l == 0.0 {
            return;
        }
        let u = r / l;
        let rate = u.dot(&(i.velocity() - j.velocity()));
        let f = -(self.spring_force(l - self.free_length) + self.damping * rate) + self.preload;
        sink.add_force_at_marker(&i, &(u * f));
        sink.add_force_at_marker(&j, &(u * -f));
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
        let theta = x_i.dot(&a_j.column(1)).atan2(x_i.dot(&a_j.column(0)));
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
