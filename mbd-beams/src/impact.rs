//! One-sided impact contact along marker J's z axis (ADAMS's IMPACT function; the clutch
//! finger impact of DESIGN.md §8).
//!
//! With `x = z_J·(p_I − p_J)` the gap (the z component of I's origin in J's frame, m) and
//! `x'` its exact time derivative (m/s), the contact force on I along `z_J` is
//!
//! ```text
//! F = max(0, k (x1 − x)^e − STEP(x, x1 − d, c_max, x1, 0) · x')     for x < x1
//! F = 0                                                              for x ≥ x1
//! ```
//!
//! with stiffness `k` (N/m^e), exponent `e ≥ 1`, largest damping `c_max` (N s/m), reached at
//! the penetration depth `d` (m, > 0), and trigger distance `x1` (m): contact begins when the
//! gap falls below `x1`. STEP is ADAMS's cubic ([`mbd_core::function::Step`]), so the
//! damping grows smoothly from 0 at first touch to `c_max` at penetration `d` and the force
//! is continuous at touch-down.
//! The force is repulsive only: the clamp at 0 removes the "sticky" pull the damping term
//! would give while the bodies separate. J receives `−F z_J` along the same line of action
//! (through `p_I`), so the pair is in equilibrium.
//!
//! The elastic part is conservative with the energy `k (x1 − x)^(e+1) / (e + 1)`
//! ([`Impact::elastic_energy`]), and the power of the force is exactly `F x'`.
//!
//! **Integrating a contact.** The integrator sees the force only where it evaluates it. Near
//! separation the damping ramp falls faster than the elastic term, so after the clamp has
//! held the force at zero it comes back briefly as a small bump (~0.2 % of the peak in the
//! ball test); IDA, its steps grown over the clamped (force-free) phase, can stride over it.
//! Where the energy balance of a damped contact matters, bound
//! `SimulationOptions::max_step` to a small fraction of the contact duration (the test uses
//! 1/500).

use crate::error::{Check, ElementError};
use crate::relative::{LocalWrench, RelativeMotion, apply_pair, marker_axes};
use crate::relative_jacobian::{RelativeJacobian, apply_pair_jacobian};
use mbd_core::MarkerId;
use mbd_core::force::{ForceElement, ForceJacobian, ForceSink, TwistJacobian};
use mbd_core::function::{ScalarFunction, Step};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Mat3, Vec3};

/// Parameters of an impact contact (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactProperties {
    /// Stiffness `k`, N/m^e.
    pub stiffness: f64,
    /// Force exponent `e` (≥ 1; 1.5 for Hertzian point contact).
    pub exponent: f64,
    /// Largest damping `c_max`, N s/m.
    pub damping: f64,
    /// Penetration `d` at which the damping reaches `c_max`, m.
    pub penetration: f64,
    /// Trigger gap `x1`: contact when `x < x1`, m.
    pub trigger: f64,
}

/// A one-sided contact along marker J's z axis acting on marker I: module docs.
#[derive(Debug, Clone)]
pub struct Impact {
    name: String,
    markers: [MarkerId; 2],
    p: ImpactProperties,
    /// `STEP(x, x1 − d, c_max, x1, 0)`, N s/m against m.
    ramp: Step,
}

impl Impact {
    /// A contact pushing marker `i` along marker `j`'s z axis. Refuses negative stiffness or
    /// damping, an exponent below 1, a non-positive penetration depth and non-finite values.
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        properties: ImpactProperties,
    ) -> Result<Self, ElementError> {
        let name = name.into();
        let c = Check {
            kind: "impact",
            name: &name,
        };
        let p = &properties;
        c.non_negative("stiffness k (N/m^e)", p.stiffness)?;
        c.at_least("exponent e", "at least 1 and finite", p.exponent, 1.0)?;
        c.non_negative("damping c_max (N s/m)", p.damping)?;
        c.positive("penetration depth d (m)", p.penetration)?;
        c.finite("trigger distance x1 (m)", p.trigger)?;
        let ramp =
            Step::new(p.trigger - p.penetration, p.damping, p.trigger, 0.0).map_err(|_| {
                ElementError::InvalidParameter {
                    kind: "impact",
                    name: name.clone(),
                    parameter: "penetration depth d (m)",
                    requirement: "resolvable at the trigger distance x1 (x1 − d < x1)",
                    value: p.penetration,
                }
            })?;
        Ok(Impact {
            name,
            markers: [i, j],
            p: properties,
            ramp,
        })
    }

    /// The parameters.
    pub fn properties(&self) -> &ImpactProperties {
        &self.p
    }

    /// The elastic and damping parts `(k (x1 − x)^e, −STEP(..)·x')` of the force before the
    /// clamp (N; both 0 out of contact), at gap `x` (m) and gap rate `x'` (m/s).
    pub fn force_parts(&self, x: f64, x_dot: f64) -> (f64, f64) {
        let p = &self.p;
        if x >= p.trigger {
            return (0.0, 0.0);
        }
        let elastic = p.stiffness * (p.trigger - x).powf(p.exponent);
        (elastic, -self.ramp.value(x) * x_dot)
    }

    /// Force on I along `z_J` (N, never negative) at gap `x` (m) and gap rate `x'` (m/s).
    pub fn force_at(&self, x: f64, x_dot: f64) -> f64 {
        let (elastic, damping) = self.force_parts(x, x_dot);
        (elastic + damping).max(0.0)
    }

    /// Elastic energy `k (x1 − x)^(e+1) / (e + 1)` at gap `x` (m), J (joules); 0 out of
    /// contact.
    pub fn elastic_energy(&self, x: f64) -> f64 {
        let p = &self.p;
        if x >= p.trigger {
            0.0
        } else {
            p.stiffness * (p.trigger - x).powf(p.exponent + 1.0) / (p.exponent + 1.0)
        }
    }

    /// `(∂F/∂x, ∂F/∂x')` at gap `x` (m) and gap rate `x'` (m/s): `(−k e (x1 − x)^(e−1) −
    /// STEP'(x) x', −STEP(x))` in contact, `(0, 0)` out of contact or where the clamp holds
    /// the force at zero (N/m, N s/m).
    pub fn force_derivatives(&self, x: f64, x_dot: f64) -> (f64, f64) {
        let p = &self.p;
        if self.force_at(x, x_dot) <= 0.0 {
            return (0.0, 0.0);
        }
        let d_elastic = -p.stiffness * p.exponent * (p.trigger - x).powf(p.exponent - 1.0);
        (
            d_elastic - self.ramp.derivative(x) * x_dot,
            -self.ramp.value(x),
        )
    }

    /// Gap `x` (m) and its rate `x'` (m/s) at `kin`.
    pub fn gap(&self, kin: &Kinematics) -> (f64, f64) {
        let rel = RelativeMotion::of(&kin.marker(self.markers[0]), &kin.marker(self.markers[1]));
        (rel.position.z, rel.velocity.z)
    }

    /// Contact force on I along `z_J` at `kin`, N (never negative).
    pub fn contact_force(&self, kin: &Kinematics) -> f64 {
        let (x, v) = self.gap(kin);
        self.force_at(x, v)
    }
}

impl ForceElement for Impact {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let rel = RelativeMotion::of(&i, &j);
        let f = self.force_at(rel.position.z, rel.velocity.z);
        if f > 0.0 {
            let z_j = marker_axes(&j).column(2).into_owned();
            apply_pair(sink, &i, &j, &(z_j * f), &Vec3::zeros());
        }
    }

    /// Analytic: the force on I in J's frame is `(0, 0, F(x, x'))` with `x`, `x'` the z
    /// components of the relative position and velocity, so `∂w_f = e_z (F_x ∂x + F_x' ∂x')`
    /// ([`Impact::force_derivatives`]), applied as a pair ([`crate::relative_jacobian`]).
    /// Zero out of contact and where the clamp holds (no load).
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let rel = RelativeMotion::of(&i, &j);
        let (x, x_dot) = (rel.position.z, rel.velocity.z);
        let f = self.force_at(x, x_dot);
        if f <= 0.0 {
            return true;
        }
        let (f_x, f_v) = self.force_derivatives(x, x_dot);
        let d = RelativeJacobian::of(&i, &j, &rel);
        let (pick_x, pick_v) = (
            Mat3::from_diagonal(&Vec3::new(0.0, 0.0, f_x)),
            Mat3::from_diagonal(&Vec3::new(0.0, 0.0, f_v)),
        );
        let d_local = [0, 1].map(|s| {
            (
                pick_x * d.position[s] + pick_v * d.velocity[s],
                TwistJacobian::zeros(),
            )
        });
        let local = LocalWrench {
            force: Vec3::new(0.0, 0.0, f),
            torque: Vec3::zeros(),
        };
        apply_pair_jacobian(jac, &i, &j, &local, &d_local);
        true
    }

    fn channel_names(&self) -> Vec<String> {
        ["gap", "rate", "force"]
            .iter()
            .map(|c| format!("{}.{c}", self.name))
            .collect()
    }

    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let (x, v) = self.gap(kin);
        row.extend([x, v, self.force_at(x, v)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relative_jacobian::tests::{pair_state, two_bodies};
    use mbd_core::force::MixedJacobian;
    use mbd_core::force::check_jacobian;

    /// A Hertzian contact (e = 1.5, k = 1e8) between two spinning bodies: approaching on
    /// the damping ramp, approaching beyond it, separating (damping reduces the force but the
    /// clamp does not hold), in the gap and clamped: the analytic Jacobian against central
    /// differences of the load. Bound 1e-7 of each row's scale, as for the bushing (force
    /// ~1e2-1e3 N, row scales ~1e6 N/m; the penetrations, ≥ 20 µm, and the ramp's ends are
    /// far beyond the steps ~1e-6 of the positions; the ramp is C1 and `(x1 − x)^e` smooth
    /// there). Outside contact and under the clamp both are zero (an exact check). A
    /// Jacobian without damping fails it.
    #[test]
    fn jacobian_matches_differences_of_the_load_in_and_out_of_contact() {
        let (model, mi, mj) = two_bodies();
        let c = contact();
        let undamped = Impact::new(
            "c",
            mi,
            mj,
            ImpactProperties {
                damping: 0.0,
                ..*c.properties()
            },
        )
        .unwrap();
        let c = Impact::new("c", mi, mj, *c.properties()).unwrap();
        let mut worst = 0.0f64;
        for (z, z_dot, in_contact) in [
            (-5e-5, -2.0, true),
            (-2.5e-4, -0.5, true),
            (-2e-4, 0.3, true),
            (1e-3, -2.0, false),
            (-2e-5, 5.0, false),
        ] {
            let d = Vec3::new(0.05, -0.02, z);
            let theta = Vec3::new(0.2, -0.1, 0.3);
            let rates = (Vec3::new(0.3, -0.4, z_dot), Vec3::new(1.0, 2.0, -1.0));
            let bodies = pair_state(&model, (mi, mj), d, theta, 200.0, rates);
            let ground = mbd_core::kinematics::BodyKin::ground();
            let kin = Kinematics::new(0.0, &model, &bodies, &ground);
            assert_eq!(c.contact_force(&kin) > 0.0, in_contact, "z {z}, z' {z_dot}");
            let check = check_jacobian(&c, &model, &bodies).expect("analytic");
            assert!(check.worst < 1e-7, "z {z}, z' {z_dot}: {check}");
            if !in_contact {
                assert_eq!((check.worst, check.numeric), (0.0, 0.0), "{check}");
            } else {
                let bad =
                    check_jacobian(&MixedJacobian::new(&c, &undamped), &model, &bodies).unwrap();
                println!("wrong Jacobian caught: {:.1e}", bad.worst);
                assert!(bad.worst > 1e-3, "the damping is not checked: {bad}");
            }
            worst = worst.max(check.worst);
        }
        println!("impact: worst relative difference {worst:.1e}");
    }

    fn contact() -> Impact {
        let p = ImpactProperties {
            stiffness: 1e8,
            exponent: 1.5,
            damping: 500.0,
            penetration: 1e-4,
            trigger: 0.0,
        };
        Impact::new("c", MarkerId(0), MarkerId(1), p).unwrap()
    }

    #[test]
    fn law_and_clamp() {
        let c = contact();
        assert_eq!(c.force_at(1e-3, -5.0), 0.0, "open gap");
        assert_eq!(c.force_at(0.0, -5.0), 0.0, "at touch: no force, no damping");
        // Half the ramp: STEP = 500 · (1 − 0.5) = 250 N s/m exactly (s = 0.5).
        let x = -0.5e-4;
        let expected = 1e8 * 0.5e-4f64.powf(1.5) + 250.0 * 2.0;
        assert!((c.force_at(x, -2.0) / expected - 1.0).abs() < 1e-15);
        // Beyond d the damping is c_max.
        let x = -2e-4;
        let expected = 1e8 * 2e-4f64.powf(1.5) + 500.0 * 1.0;
        assert!((c.force_at(x, -1.0) / expected - 1.0).abs() < 1e-15);
        // Separating fast: the damping would pull; the force is clamped at zero.
        assert_eq!(c.force_at(-1e-5, 10.0), 0.0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let good = *contact().properties();
        for (p, what) in [
            (
                ImpactProperties {
                    exponent: 0.9,
                    ..good
                },
                "exponent",
            ),
            (
                ImpactProperties {
                    penetration: 0.0,
                    ..good
                },
                "penetration",
            ),
            (
                ImpactProperties {
                    stiffness: -1.0,
                    ..good
                },
                "stiffness",
            ),
            (
                ImpactProperties {
                    damping: f64::NAN,
                    ..good
                },
                "damping",
            ),
            (
                ImpactProperties {
                    trigger: f64::INFINITY,
                    ..good
                },
                "trigger",
            ),
        ] {
            let e = Impact::new("clutch", MarkerId(0), MarkerId(1), p).unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
    }
}
