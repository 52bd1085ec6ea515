//! Piston-ring friction (seed 002, eq 21).
//!
//! The seed's friction force between the compression rings and the liner, extracted as
//! "Ff 0:25Af _ffcr 2ptan1100vp", reads
//!
//! ```text
//! F_f = −0.25 A f(|ω_cr|) (2/π) atan(100 v_p)
//! ```
//!
//! with `A = π B²/4` the piston crown area (m²), `f(ω)` an effective friction pressure (Pa) as
//! a function of the crank speed `ω_cr` (rad/s), and `v_p` the piston velocity relative to the
//! block along the cylinder axis (m/s). `(2/π) atan(k v)` with `k = 100 s/m` is a smooth sign
//! function: it crosses zero with slope `2k/π` at the dead centres and is within 1 % of ±1
//! for `|v| > 0.64 m/s`, so away from the dead centres the force has the constant magnitude
//! `0.25 A f(ω)`.
//!
//! **The meaning of `f`.** A force of constant magnitude `F₀` against the motion does the work
//! `4 F₀ S` per four-stroke cycle (four strokes of length `S`); equating it to `fmep·A·S`
//! gives `F₀ = 0.25 A fmep`. So the seed's factor 0.25 makes `f(ω)` the friction mean
//! effective pressure of the piston assembly, and the default
//! ([`piston_assembly_fmep`]) is taken from a published fmep correlation.

use mbd_beams::Argument;
use mbd_core::MarkerId;
use mbd_core::force::{
    CoordinateJacobian, ForceElement, ForceJacobian, ForceSink, TwistJacobian, arm_twist,
    axis_twist, centre_twist, point_twist, point_velocity_twist, twist_from,
};
use mbd_core::function::{Polynomial, ScalarFunction};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Mat3, Vec3, skew};
use std::f64::consts::PI;
use std::sync::Arc;

/// The seed's smoothing constant `k` in `(2/π) atan(k v_p)`, s/m.
pub const SEED_SMOOTHING: f64 = 100.0;

/// Invalid input to a [`RingFriction`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrictionError {
    /// A parameter out of its physical range.
    #[error("ring friction \"{element}\": {field} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The element's name.
        element: String,
        /// The argument at fault.
        field: &'static str,
        /// The value given, SI.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
}

/// The default effective friction pressure `f(ω)` of the piston assembly, Pa, as a polynomial
/// in the crank speed `ω` (rad/s):
///
/// ```text
/// f = ½ (0.97 + 0.15 (N/1000) + 0.05 (N/1000)²) bar,   N = 30 ω / π  (rev/min)
///   = 48 500 + 71.62 ω + 0.2280 ω²  Pa
/// ```
///
/// The bracket is the total motored friction mean effective pressure correlation for
/// four-cylinder engines of 0.85-2 L quoted by Heywood (*Internal Combustion Engine
/// Fundamentals*, 1988, ch. 13), and the factor ½ is the share of the piston assembly (piston,
/// rings and pin), which Heywood's friction breakdowns put at about half of the mechanical
/// friction. At 3600 rpm it gives 1.08 bar, i.e. a ring-pack force of about 144 N on the seed
/// engine's 82.5 mm piston, the order of the piston-assembly forces measured in firing
/// engines. It is a gasoline-engine correlation used for want of a diesel one in the seed;
/// supply your own `f` to [`RingFriction::new`] where you have measurements.
pub fn piston_assembly_fmep() -> Polynomial {
    // (N/1000) = ω · 30/(1000 π); coefficients in Pa, Pa s/rad, Pa s²/rad².
    let n_per_omega = 30.0 / (1000.0 * PI);
    let half_bar = 0.5e5;
    Polynomial::new([
        half_bar * 0.97,
        half_bar * 0.15 * n_per_omega,
        half_bar * 0.05 * n_per_omega * n_per_omega,
    ])
    .expect("finite coefficients")
}

/// The friction law `F_f = −0.25 A f (2/π) atan(k v_p)` (N) for the crown area `area` (m²),
/// the friction pressure `friction_pressure` (Pa), the smoothing `k` (s/m) and the piston
/// velocity `v_p` (m/s): positive `F_f` points along the cylinder axis, against `v_p`.
pub fn ring_friction_force(area: f64, friction_pressure: f64, smoothing: f64, v_p: f64) -> f64 {
    -0.25 * area * friction_pressure * (2.0 / PI) * (smoothing * v_p).atan()
}

/// Piston-ring friction between a piston and the block (seed 002, eq 21; see the
/// [module docs](self)): a force `F_f z` on the piston at its marker, with `z` the block
/// marker's z axis (the cylinder axis), and `−F_f z` on the block at the same point.
///
/// `v_p = (v_piston − v_block(p))·z` is the velocity of the piston marker relative to the
/// block body point it passes; `ω_cr = (ω_crank − ω_block)·z_axis` is the crank speed about
/// the z axis of the block's crank-axis marker.
pub struct RingFriction {
    name: String,
    /// [crank axis on the block, crank, piston, block (cylinder axis)].
    markers: [MarkerId; 4],
    /// Piston crown area `A`, m².
    area: f64,
    /// `k` in `atan(k v_p)`, s/m.
    smoothing: f64,
    /// `f(ω)`, Pa, of the crank speed in rad/s.
    friction_pressure: Arc<dyn ScalarFunction>,
}

impl RingFriction {
    /// Ring friction of a piston of bore `bore` (m) with the effective friction pressure
    /// `friction_pressure` (`f(ω)`, Pa, evaluated at `|ω_cr|` in rad/s; e.g.
    /// [`piston_assembly_fmep`]) and the seed's smoothing [`SEED_SMOOTHING`]. The crank speed
    /// is the spin of marker `crank` about the z axis of `crank_axis` (a block marker); the
    /// force acts at the origin of `piston` along the z axis of `block`. Errors for a
    /// non-positive or non-finite bore.
    pub fn new(
        name: impl Into<String>,
        crank_axis: MarkerId,
        crank: MarkerId,
        piston: MarkerId,
        block: MarkerId,
        bore: f64,
        friction_pressure: Arc<dyn ScalarFunction>,
    ) -> Result<Self, FrictionError> {
        let name = name.into();
        if !(bore.is_finite() && bore > 0.0) {
            return Err(FrictionError::InvalidParameter {
                element: name,
                field: "bore",
                value: bore,
                reason: "must be finite and > 0",
            });
        }
        Ok(RingFriction {
            name,
            markers: [crank_axis, crank, piston, block],
            area: 0.25 * PI * bore * bore,
            smoothing: SEED_SMOOTHING,
            friction_pressure,
        })
    }

    /// The same element with the smoothing `k` (s/m) in `atan(k v_p)` instead of the seed's
    /// 100 s/m. Errors for a non-positive or non-finite `k`.
    pub fn with_smoothing(mut self, smoothing: f64) -> Result<Self, FrictionError> {
        if !(smoothing.is_finite() && smoothing > 0.0) {
            return Err(FrictionError::InvalidParameter {
                element: self.name,
                field: "smoothing",
                value: smoothing,
                reason: "must be finite and > 0",
            });
        }
        self.smoothing = smoothing;
        Ok(self)
    }

    /// Piston crown area `A`, m².
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Smoothing `k`, s/m.
    pub fn smoothing(&self) -> f64 {
        self.smoothing
    }

    /// Crank speed `ω_cr` relative to the block about the crank-axis marker's z, rad/s.
    pub fn crank_speed(&self, kin: &Kinematics) -> f64 {
        let (c, b) = (kin.marker(self.markers[1]), kin.marker(self.markers[0]));
        (c.body.omega() - b.body.omega()).dot(&b.axis(2))
    }

    /// Piston velocity relative to the block along the cylinder axis `v_p`, m/s, and the
    /// axis (global unit vector).
    fn piston_velocity_and_axis(&self, kin: &Kinematics) -> (f64, Vec3) {
        let (piston, block) = (kin.marker(self.markers[2]), kin.marker(self.markers[3]));
        let z = block.axis(2);
        let p = piston.origin();
        let v_block = block.body.v + block.body.omega().cross(&(p - block.body.r));
        ((piston.velocity() - v_block).dot(&z), z)
    }

    /// Piston velocity relative to the block along the cylinder axis `v_p`, m/s.
    pub fn piston_velocity(&self, kin: &Kinematics) -> f64 {
        self.piston_velocity_and_axis(kin).0
    }

    /// The friction force on the piston along the cylinder axis `F_f`, N.
    pub fn force(&self, kin: &Kinematics) -> f64 {
        let f = self.friction_pressure.value(self.crank_speed(kin).abs());
        ring_friction_force(self.area, f, self.smoothing, self.piston_velocity(kin))
    }
}

impl ForceElement for RingFriction {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (v_p, z) = self.piston_velocity_and_axis(kin);
        let f = self.friction_pressure.value(self.crank_speed(kin).abs());
        let force = z * ring_friction_force(self.area, f, self.smoothing, v_p);
        let (piston, block) = (kin.marker(self.markers[2]), kin.marker(self.markers[3]));
        sink.add_force_at_marker(&piston, &force);
        // The liner reacts at the piston's position.
        sink.add_force_at(block.body_ref, &block.body.r, &piston.origin(), &(-force));
    }
    /// Analytic. With `F = −0.25 A f(|ω_cr|) (2/π) atan(k v_p)`, `u = v_piston − v_block(p)`
    /// (so `v_p = z·u`) and the force `z F` at the piston point `p`:
    ///
    /// ```text
    /// ∂F = −0.25 A (2/π) (f' sign(ω_cr) atan(k v_p) ∂ω_cr + f k/(1 + k² v_p²) ∂v_p)
    /// ∂v_p = zᵀ ∂u + uᵀ ∂z      ∂u: piston  π → −[ω_p]ₓ[ρ]ₓ + [ω_b]ₓ[ρ]ₓ, r → −[ω_b]ₓ, v → I, ω → −[ρ]ₓ
    ///                             block   r → [ω_b]ₓ, v → −I, ω → [p − r_b]ₓ
    /// ∂(z F) = z ∂F + F ∂z       (∂z = −[z]ₓ δπ_block; ∂ω_cr as Argument::Speed)
    /// ```
    ///
    /// applied at `p` on both bodies, as the gas force.
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (piston, block) = (kin.marker(self.markers[2]), kin.marker(self.markers[3]));
        let z = block.axis(2);
        let p = piston.origin();
        let arm = p - block.body.r;
        let rho = piston.body.a * piston.s_body;
        let (w_p, w_b) = (piston.body.omega(), block.body.omega());
        let u = piston.velocity() - (block.body.v + w_b.cross(&arm));
        let v_p = u.dot(&z);
        let w = self.crank_speed(kin);
        let (fp, fp_slope) = (
            self.friction_pressure.value(w.abs()),
            self.friction_pressure.derivative(w.abs()),
        );
        let scale = -0.25 * self.area * (2.0 / PI);
        let kv = self.smoothing * v_p;
        let f_omega = scale * fp_slope * w.signum() * kv.atan();
        let f_v = scale * fp * self.smoothing / (1.0 + kv * kv);
        let f = scale * fp * kv.atan();
        let force = z * f;
        // Through the crank speed (bodies of markers 0 and 1): coordinate form.
        let g = Argument::Speed {
            i: self.markers[0],
            j: self.markers[1],
        }
        .gradient(kin);
        for (k, grad) in g.iter().enumerate() {
            let body = kin.marker(self.markers[k]).body_ref;
            let d_f = CoordinateJacobian::from_fn(|r, c| z[r] * f_omega * grad[c]);
            jac.add_reacted_force_coordinates(
                piston.body_ref,
                &rho,
                block.body_ref,
                &arm,
                body,
                &d_f,
            );
        }
        // Through v_p, the axis and the arms: twist form, piston then block.
        let du_piston = point_velocity_twist(&w_p, &rho) - skew(&w_b) * point_twist(&rho);
        let du_block = twist_from(&skew(&w_b), &Mat3::zeros(), &-Mat3::identity(), &skew(&arm));
        let d_z = axis_twist(&z);
        let sides = [
            (
                du_piston,
                TwistJacobian::zeros(),
                piston.body_ref,
                piston.body,
            ),
            (du_block, d_z, block.body_ref, block.body),
        ];
        for (k, &(du, dz, body, bk)) in sides.iter().enumerate() {
            let d_vp = z.transpose() * du + u.transpose() * dz;
            let d_force = z * (d_vp * f_v) + dz * f;
            let (arm_p, arm_b) = if k == 0 {
                (arm_twist(&rho), point_twist(&rho))
            } else {
                (TwistJacobian::zeros(), -centre_twist())
            };
            jac.add_force_at(piston.body_ref, body, bk, &rho, &force, &d_force, &arm_p);
            jac.add_force_at(block.body_ref, body, bk, &arm, &-force, &-d_force, &arm_b);
        }
        true
    }
    /// `"{name}.force"`: `F_f`, N, on the piston along the cylinder axis.
    fn channel_names(&self) -> Vec<String> {
        vec![format!("{}.force", self.name)]
    }
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        row.push(self.force(kin));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default `f(ω)` reproduces half of the quoted correlation at 1000, 3600 and
    /// 6000 rpm (to rounding, 1e-9 relative).
    #[test]
    fn default_friction_pressure_is_half_the_correlation() {
        let f = piston_assembly_fmep();
        for rpm in [1000.0f64, 3600.0, 6000.0] {
            let n = rpm / 1000.0;
            let bar = 0.5 * (0.97 + 0.15 * n + 0.05 * n * n);
            let got = f.value(rpm * PI / 30.0);
            assert!((got / (bar * 1e5) - 1.0).abs() < 1e-9, "{rpm}: {got}");
        }
        let c = f.coefficients();
        assert!((c[0] - 48_500.0).abs() < 1e-9);
        assert!(
            (c[1] - 71.62).abs() < 0.005 && (c[2] - 0.2280).abs() < 5e-5,
            "{c:?}"
        );
    }

    /// Sign against the velocity, odd in `v`, magnitude `0.25 A f` far from `v = 0`
    /// (`(2/π) atan(100 v)` is within `2/(100 π v)` of 1: 6.4e-4 at 10 m/s), slope `2k/π`
    /// at 0.
    #[test]
    fn law_opposes_velocity_and_saturates() {
        let (a, f, k) = (5.3e-3, 1.0e5, SEED_SMOOTHING);
        let f0 = 0.25 * a * f;
        for v in [1e-4, 0.01, 0.3, 2.0, 15.0] {
            let (fp, fm) = (
                ring_friction_force(a, f, k, v),
                ring_friction_force(a, f, k, -v),
            );
            assert!(fp < 0.0 && fm > 0.0 && (fp + fm).abs() < 1e-12);
            assert!(fp.abs() < f0);
        }
        let big = ring_friction_force(a, f, k, 10.0);
        assert!((big.abs() / f0 - 1.0).abs() < 2.0 / (100.0 * PI * 10.0) + 1e-12);
        let h = 1e-9;
        let slope = ring_friction_force(a, f, k, h) / h;
        assert!((slope / (-f0 * 2.0 * k / PI) - 1.0).abs() < 1e-9);
        assert_eq!(ring_friction_force(a, f, k, 0.0), 0.0);
    }
}

#[cfg(test)]
mod jacobian_tests {
    use super::*;
    use crate::gas::jacobian_tests::engine;
    use mbd_core::force::{MixedJacobian, check_jacobian};
    use mbd_core::kinematics::BodyKin;

    /// Ring friction with the default fmep between a spinning crank, a moving piston and a
    /// moving block, with the seed's smoothing (100 s/m: the fixture's piston speed is on the
    /// saturated part of the smoothed sign) and with 0.2 s/m (on its linear part): the
    /// analytic Jacobian against central differences of the load. Bound 1e-7 of each row's
    /// scale (the force varies on the scale of 0.01 m/s in `v_p` at 100 s/m, far beyond the
    /// velocity steps of ~1e-6 m/s). The control: the Jacobian of the same friction with
    /// `f` held at its value at the state (a constant fmep: the same force there, without
    /// the `f'(ω) ∂ω_cr` term) fails it.
    #[test]
    fn jacobian_matches_differences_of_the_load() {
        let (model, m, bodies) = engine();
        let fmep: Arc<dyn ScalarFunction> = Arc::new(piston_assembly_fmep());
        let ground = BodyKin::ground();
        let kin = Kinematics::new(0.0, &model, &bodies, &ground);
        for k in [SEED_SMOOTHING, 0.2] {
            let r = RingFriction::new("rings", m[0], m[1], m[2], m[3], 0.09, fmep.clone())
                .unwrap()
                .with_smoothing(k)
                .unwrap();
            let check = check_jacobian(&r, &model, &bodies).expect("analytic");
            println!("ring friction, k = {k} s/m: {check}");
            assert!(check.worst < 1e-7, "k = {k}: {check}");
            let held = fmep.value(r.crank_speed(&kin).abs());
            let constant: Arc<dyn ScalarFunction> = Arc::new(Polynomial::new([held]).unwrap());
            let frozen = RingFriction::new("rings", m[0], m[1], m[2], m[3], 0.09, constant)
                .unwrap()
                .with_smoothing(k)
                .unwrap();
            let bad = check_jacobian(&MixedJacobian::new(&r, &frozen), &model, &bodies).unwrap();
            println!("wrong Jacobian caught, k = {k} s/m: {bad}");
            assert!(bad.worst > 1e-3, "k = {k}: f' is not checked: {bad}");
        }
    }
}
