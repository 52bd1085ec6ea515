//! Torques on the crankshaft: the starter motor (seed 002, eq 18) and Petroff journal-bearing
//! friction (eq 19). Both act about the z axis of a marker on the block (the crank axis) on the
//! body of a marker on the shaft, with the reaction on the block.

use mbd_beams::Argument;
use mbd_core::MarkerId;
use mbd_core::force::{CoordinateJacobian, ForceElement, ForceJacobian, ForceSink, axis_twist};
use mbd_core::kinematics::Kinematics;

/// Relative spin of the shaft marker about the block marker's z axis, rad/s, and that axis.
fn spin(kin: &Kinematics, shaft: MarkerId, block: MarkerId) -> (f64, mbd_core::math::Vec3) {
    let (s, b) = (kin.marker(shaft), kin.marker(block));
    let z = b.axis(2);
    ((s.body.omega() - b.body.omega()).dot(&z), z)
}

/// The derivatives of a torque `n = z T(ω)` on the shaft marker's body (and `−n` on the block
/// marker's body) about the block marker's z axis, with `T_ω = dT/dω` and `ω` the relative
/// spin: `∂n = z T_ω ∂ω − [n]ₓ δπ_block` (`∂ω` as [`Argument::Speed`]).
fn axial_torque_jacobian(
    kin: &Kinematics,
    jac: &mut ForceJacobian,
    [shaft, block]: [MarkerId; 2],
    torque: f64,
    slope: f64,
) {
    let (s, b) = (kin.marker(shaft), kin.marker(block));
    let z = b.axis(2);
    let n = z * torque;
    if slope != 0.0 {
        let g = Argument::Speed { i: block, j: shaft }.gradient(kin);
        for (k, body) in [b.body_ref, s.body_ref].iter().enumerate() {
            let d_n = CoordinateJacobian::from_fn(|r, c| z[r] * slope * g[k][c]);
            jac.add_coordinates(s.body_ref, *body, &CoordinateJacobian::zeros(), &d_n);
            jac.add_coordinates(b.body_ref, *body, &CoordinateJacobian::zeros(), &-d_n);
        }
    }
    let d_n = axis_twist(&n);
    jac.add_torque(s.body_ref, b.body_ref, b.body, &d_n);
    jac.add_torque(b.body_ref, b.body_ref, b.body, &-d_n);
}

/// A starter motor with a linear torque-speed characteristic, engaged from `t_on` to `t_off`:
///
/// ```text
/// T = T_stall (1 − ω / ω_free)   (ω ≥ 0, and not below 0 above ω_free: it overruns freely)
/// ```
///
/// Seed 002's eq 18 is of this form with a 300 N m maximum for the first 0.1 s ("M (300 −
/// ω_cr)" in the extracted text: a stall torque of 300 N m falling with the crank speed); the
/// free-running speed is the motor's, referred to the crank through the pinion ratio.
#[derive(Debug)]
pub struct StarterMotor {
    name: String,
    /// [shaft marker, block marker].
    markers: [MarkerId; 2],
    /// Stall torque, N m.
    pub stall_torque: f64,
    /// Crank speed at which the torque falls to zero, rad/s.
    pub free_speed: f64,
    /// Engagement window, s.
    pub window: (f64, f64),
}

impl StarterMotor {
    /// A starter on the shaft of `shaft` about the z axis of `block`. Errors for a
    /// non-positive stall torque or free speed, or an empty window.
    pub fn new(
        name: impl Into<String>,
        shaft: MarkerId,
        block: MarkerId,
        stall_torque: f64,
        free_speed: f64,
        window: (f64, f64),
    ) -> Result<Self, String> {
        let name = name.into();
        if !(stall_torque > 0.0 && free_speed > 0.0 && window.1 > window.0) {
            return Err(format!(
                "starter \"{name}\": need stall torque > 0 and free speed > 0 and t_off > t_on, got {stall_torque} N m, {free_speed} rad/s, {window:?} s"
            ));
        }
        Ok(StarterMotor {
            name,
            markers: [shaft, block],
            stall_torque,
            free_speed,
            window,
        })
    }

    /// The torque about the axis at `kin`, N m.
    pub fn torque(&self, kin: &Kinematics) -> f64 {
        if kin.t < self.window.0 || kin.t > self.window.1 {
            return 0.0;
        }
        let (w, _) = spin(kin, self.markers[0], self.markers[1]);
        self.stall_torque * (1.0 - w.max(0.0) / self.free_speed).max(0.0)
    }

    /// `dT/dω` at `kin`, N m s/rad: `−T_stall/ω_free` while engaged with `0 < ω < ω_free`, 0
    /// otherwise.
    fn torque_slope(&self, kin: &Kinematics) -> f64 {
        let (w, _) = spin(kin, self.markers[0], self.markers[1]);
        let engaged = kin.t >= self.window.0 && kin.t <= self.window.1;
        if engaged && w > 0.0 && w < self.free_speed {
            -self.stall_torque / self.free_speed
        } else {
            0.0
        }
    }
}

impl ForceElement for StarterMotor {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (_, z) = spin(kin, self.markers[0], self.markers[1]);
        let n = z * self.torque(kin);
        sink.add_torque(kin.marker(self.markers[0]).body_ref, &n);
        sink.add_torque(kin.marker(self.markers[1]).body_ref, &(-n));
    }
    /// Analytic: `∂n = z T_ω ∂ω − [n]ₓ δπ_block` with `T_ω = −T_stall/ω_free` on the
    /// characteristic's sloped part.
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (t, slope) = (self.torque(kin), self.torque_slope(kin));
        axial_torque_jacobian(kin, jac, self.markers, t, slope);
        true
    }
    fn channel_names(&self) -> Vec<String> {
        vec![format!("{}.torque", self.name)]
    }
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        row.push(self.torque(kin));
    }
}

/// Film extent of a journal bearing for Petroff's law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Film {
    /// Full 2π film: `T = 2π η ω R³ l / c`.
    Full,
    /// Half (π) film, as in seed 002 eq 19: `T = π η ω R³ l / c`.
    Half,
}

/// Petroff's hydrodynamic friction torque of a concentric journal bearing (seed 002, eq 19):
/// `T_f = k π η v R l / c` with the entraining speed `v = ω R`, i.e. a viscous torque
/// `−c_t ω` with `c_t = k π η R³ l / c` (`k` = 2 for a full film, 1 for a π film).
#[derive(Debug)]
pub struct PetroffBearing {
    name: String,
    markers: [MarkerId; 2],
    /// Torque per unit relative speed, N m s/rad.
    pub coefficient: f64,
}

/// Journal-bearing geometry and lubricant, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JournalBearing {
    /// Lubricant dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Journal radius, m.
    pub radius: f64,
    /// Bearing width, m.
    pub width: f64,
    /// Radial clearance, m.
    pub clearance: f64,
    /// Film extent.
    pub film: Film,
}

impl PetroffBearing {
    /// Petroff friction of `bearing` between the shaft marker and the block marker (axis z).
    /// Errors for non-positive geometry or viscosity.
    pub fn new(
        name: impl Into<String>,
        shaft: MarkerId,
        block: MarkerId,
        bearing: &JournalBearing,
    ) -> Result<Self, String> {
        let name = name.into();
        let b = bearing;
        if ![b.viscosity, b.radius, b.width, b.clearance]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(format!(
                "bearing \"{name}\": viscosity, radius, width and clearance must be positive, got {} Pa s, {} m, {} m, {} m",
                b.viscosity, b.radius, b.width, b.clearance
            ));
        }
        let k = match b.film {
            Film::Full => 2.0,
            Film::Half => 1.0,
        };
        let coefficient =
            k * std::f64::consts::PI * b.viscosity * b.radius.powi(3) * b.width / b.clearance;
        Ok(PetroffBearing {
            name,
            markers: [shaft, block],
            coefficient,
        })
    }

    /// The friction torque on the shaft about the axis at `kin`, N m.
    pub fn torque(&self, kin: &Kinematics) -> f64 {
        -self.coefficient * spin(kin, self.markers[0], self.markers[1]).0
    }
}

impl ForceElement for PetroffBearing {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (_, z) = spin(kin, self.markers[0], self.markers[1]);
        let n = z * self.torque(kin);
        sink.add_torque(kin.marker(self.markers[0]).body_ref, &n);
        sink.add_torque(kin.marker(self.markers[1]).body_ref, &(-n));
    }
    /// Analytic: `∂n = −c_t z ∂ω − [n]ₓ δπ_block`.
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let t = self.torque(kin);
        axial_torque_jacobian(kin, jac, self.markers, t, -self.coefficient);
        true
    }
    fn channel_names(&self) -> Vec<String> {
        vec![format!("{}.torque", self.name)]
    }
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        row.push(self.torque(kin));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gas::jacobian_tests::engine;
    use mbd_core::force::{MixedJacobian, check_jacobian};
    use mbd_core::kinematics::BodyKin;

    /// The starter on the sloped part of its characteristic and the Petroff bearing, between
    /// a spinning crank and a moving block: the analytic Jacobians against central differences
    /// of the loads. Bound 1e-7 of each row's scale (the torques are linear in the spin, which
    /// varies on the scale of 1 rad through the axis). The controls fail it: the starter with
    /// the Jacobian of one with the same torque at the state but a third of the slope (twice
    /// the free speed, two thirds of the stall torque), the bearing with that of one twice as viscous.
    #[test]
    fn jacobians_match_differences_of_the_loads() {
        let (model, m, bodies) = engine();
        let ground = BodyKin::ground();
        let kin = Kinematics::new(0.0, &model, &bodies, &ground);
        let (w, _) = spin(&kin, m[1], m[0]);
        assert!(w > 10.0, "the fixture's crank spins forwards: {w}");
        let starter =
            StarterMotor::new("starter", m[1], m[0], 300.0, 2.0 * w, (-1.0, 1.0)).unwrap();
        let bearing = JournalBearing {
            viscosity: 0.01,
            radius: 0.03,
            width: 0.02,
            clearance: 3e-5,
            film: Film::Full,
        };
        let petroff = PetroffBearing::new("petroff", m[1], m[0], &bearing).unwrap();
        // T = 300 (1 − w/(2w)) = 150 N m = 200 (1 − w/(4w)).
        let flatter =
            StarterMotor::new("starter", m[1], m[0], 200.0, 4.0 * w, (-1.0, 1.0)).unwrap();
        assert!((flatter.torque(&kin) - starter.torque(&kin)).abs() < 1e-9);
        let viscous = PetroffBearing::new(
            "petroff",
            m[1],
            m[0],
            &JournalBearing {
                viscosity: 0.02,
                ..bearing
            },
        )
        .unwrap();
        let pairs: [(&dyn ForceElement, &dyn ForceElement); 2] =
            [(&starter, &flatter), (&petroff, &viscous)];
        for (e, wrong) in pairs {
            let check = check_jacobian(e, &model, &bodies).expect("analytic");
            println!("{}: {check}", e.name());
            assert!(check.worst < 1e-7, "{}: {check}", e.name());
            let bad = check_jacobian(&MixedJacobian::new(e, wrong), &model, &bodies).unwrap();
            println!("{}: wrong Jacobian caught: {bad}", e.name());
            assert!(bad.worst > 1e-3, "{}: {bad}", e.name());
        }
    }
}
