//! Cylinder pressure and the gas force on the piston crown.
//!
//! The pressure of cylinder `k` is a function of its own cycle angle: the crank angle after
//! that cylinder's firing top dead centre, wrapped to `[−360°, 360°)` for a four-stroke
//! engine. The force on the piston is `F = −(p − p_crankcase) A` along the cylinder axis
//! (towards the crank); its reaction on the block is applied to the block body (dropped when
//! the block is ground).

use mbd_beams::Argument;
use mbd_core::MarkerId;
use mbd_core::force::{
    CoordinateJacobian, ForceElement, ForceJacobian, ForceSink, TwistJacobian, arm_twist,
    axis_twist, centre_twist, point_twist,
};
use mbd_core::function::ScalarFunction;
use mbd_core::kinematics::Kinematics;
use mbd_joints::RotationAngle;
use std::f64::consts::PI;
use std::sync::Arc;

/// Cylinder pressure as a function of the cycle angle (rad after firing TDC, in
/// `[−2π, 2π)`), Pa absolute.
pub trait PressureTrace: Send + Sync {
    /// Pressure, Pa.
    fn pressure(&self, cycle_angle: f64) -> f64;
    /// `dp/dφ`, Pa/rad (for the gas force's analytic Jacobian). By default a central
    /// difference with step 1e-5 rad: truncation `h² p'''/6`, ~1e-7 of `p'` for a trace
    /// varying on the scale of 0.4 rad (the benchmark's 25° combustion bump).
    fn derivative(&self, cycle_angle: f64) -> f64 {
        let h = 1e-5;
        (self.pressure(cycle_angle + h) - self.pressure(cycle_angle - h)) / (2.0 * h)
    }
}

/// `p = p_base + p_peak exp(−½ ((φ − φ_peak) / width)²)`: the analytic trace of
/// `shared/BENCHMARKS.md` (0.1 MPa + 3.35 MPa, peak 13° after TDC, 25° wide).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianPressure {
    /// Base pressure, Pa.
    pub base: f64,
    /// Peak pressure rise, Pa.
    pub peak: f64,
    /// Angle of the peak after firing TDC, rad.
    pub peak_angle: f64,
    /// Standard deviation of the bump, rad.
    pub width: f64,
}

impl GaussianPressure {
    /// The benchmark trace: 0.1 MPa + 3.35 MPa exp(−½((φ − 13°)/25°)²).
    pub fn benchmark() -> Self {
        GaussianPressure {
            base: 0.1e6,
            peak: 3.35e6,
            peak_angle: 13f64.to_radians(),
            width: 25f64.to_radians(),
        }
    }
}

impl PressureTrace for GaussianPressure {
    fn pressure(&self, phi: f64) -> f64 {
        self.base + self.peak * (-0.5 * ((phi - self.peak_angle) / self.width).powi(2)).exp()
    }
    fn derivative(&self, phi: f64) -> f64 {
        let u = (phi - self.peak_angle) / self.width;
        -self.peak * u / self.width * (-0.5 * u * u).exp()
    }
}

/// A measured trace: a periodic function of the cycle angle over 720° (its argument is the
/// cycle angle in rad; a [`mbd_core::function::PeriodicSpline`] with period 4π, say).
pub struct TracePressure(pub Arc<dyn ScalarFunction>);

impl PressureTrace for TracePressure {
    fn pressure(&self, phi: f64) -> f64 {
        self.0.value(phi)
    }
    fn derivative(&self, phi: f64) -> f64 {
        self.0.derivative(phi)
    }
}

/// Wrap a crank angle to a cycle angle in `[−2π, 2π)` (one four-stroke cycle, 720°).
pub fn wrap_cycle(angle: f64) -> f64 {
    (angle + 2.0 * PI).rem_euclid(4.0 * PI) - 2.0 * PI
}

/// The gas force on one piston.
pub struct GasForce {
    name: String,
    /// [crank axis on the block, crank, piston crown, block].
    markers: [MarkerId; 4],
    crank_angle: RotationAngle,
    /// Crank angle of this cylinder's firing TDC, rad.
    firing_angle: f64,
    /// Piston crown area, m².
    area: f64,
    /// Crankcase pressure, Pa.
    crankcase: f64,
    trace: Arc<dyn PressureTrace>,
    /// Before this time (s) the cylinder is motored: the pressure follows the second trace.
    ignition: Option<(f64, Arc<dyn PressureTrace>)>,
    /// Fuel governor.
    governor: Option<Governor>,
}

/// A droop governor: full fuel up to the crank speed `full`, none from `none` (rad/s), a
/// cubic smooth step between ([`Governor::fraction`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Governor {
    /// Highest speed with full fuel, rad/s.
    full: f64,
    /// Lowest speed with no fuel, rad/s.
    none: f64,
}

impl Governor {
    /// A governor with full fuel up to `full` and none from `none` (rad/s). Errors unless
    /// both are finite and `none > full` (the ramp's width divides the fraction's argument).
    pub fn new(full: f64, none: f64) -> Result<Self, String> {
        if !(full.is_finite() && none.is_finite() && none > full) {
            return Err(format!(
                "governor: the no-fuel speed ({none} rad/s) must be finite and exceed the full-fuel speed ({full} rad/s)"
            ));
        }
        Ok(Governor { full, none })
    }

    /// The ramp's coordinate `s = (ω − full)/(none − full)`.
    fn ramp(&self, omega: f64) -> f64 {
        (omega - self.full) / (self.none - self.full)
    }

    /// The fuel fraction at crank speed `omega` (rad/s): 1 up to `full`, 0 from `none`, a
    /// cubic smooth step `1 − s²(3 − 2s)` between (`s` of [`Governor::new`]'s ramp).
    pub fn fraction(&self, omega: f64) -> f64 {
        let s = self.ramp(omega).clamp(0.0, 1.0);
        1.0 - s * s * (3.0 - 2.0 * s)
    }

    /// `d/dω` of [`Governor::fraction`], s/rad: `−6 s (1 − s)/(none − full)` between, 0
    /// outside.
    pub fn slope(&self, omega: f64) -> f64 {
        let s = self.ramp(omega);
        if (0.0..1.0).contains(&s) {
            -6.0 * s * (1.0 - s) / (self.none - self.full)
        } else {
            0.0
        }
    }
}

/// Where a cylinder's pressure comes from at one instant ([`GasForce::blend`]).
enum Blend<'a> {
    /// One trace: the motored one before ignition, the fired one after (ungoverned).
    Only(&'a dyn PressureTrace),
    /// `p_m + g (p_f − p_m)` with the fuel fraction `g` and its slope `∂g/∂ω` (s/rad).
    Governed {
        motored: &'a dyn PressureTrace,
        fuel: f64,
        fuel_slope: f64,
    },
}

impl GasForce {
    /// The gas force of a cylinder of bore `bore` (m) whose firing TDC is at crank angle
    /// `firing_angle` (rad). The crank angle is the rotation of marker `crank` about the z
    /// axis of `crank_axis` (on the block); the force acts at the origin of `piston` along
    /// the z axis of `block` (the cylinder axis, pointing to the head), towards the crank.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: impl Into<String>,
        crank_axis: MarkerId,
        crank: MarkerId,
        piston: MarkerId,
        block: MarkerId,
        bore: f64,
        firing_angle: f64,
        crankcase: f64,
        trace: Arc<dyn PressureTrace>,
    ) -> Self {
        GasForce {
            name: name.into(),
            markers: [crank_axis, crank, piston, block],
            crank_angle: RotationAngle::starting_near(crank_axis, crank, 0.0),
            firing_angle,
            area: 0.25 * PI * bore * bore,
            crankcase,
            trace,
            ignition: None,
            governor: None,
        }
    }

    /// The same cylinder with a fuel governor: the pressure is `p_m + g(ω) (p − p_m)` with
    /// the motored trace `p_m` (from [`GasForce::with_ignition`]; required) and the fuel
    /// fraction `g` of the governor ([`Governor::fraction`]): a diesel injection pump's
    /// all-speed governor with droop.
    pub fn with_governor(mut self, governor: Governor) -> Self {
        self.governor = Some(governor);
        self
    }

    /// The same cylinder motored (pressure from `motored`: compression and expansion without
    /// fuel) until time `start` (s), fired after: the seed's start-up, where the starter turns
    /// the engine for 0.1 s before combustion begins.
    pub fn with_ignition(mut self, start: f64, motored: Arc<dyn PressureTrace>) -> Self {
        self.ignition = Some((start, motored));
        self
    }

    /// The cycle angle (rad) and the source of the pressure at `kin`.
    fn blend(&self, kin: &Kinematics) -> (f64, Blend<'_>) {
        let alpha = self.crank_angle.value(kin);
        let cycle = wrap_cycle(alpha - self.firing_angle);
        let blend = match (&self.ignition, self.governor) {
            (Some((start, motored)), _) if kin.t < *start => Blend::Only(motored.as_ref()),
            (Some((_, motored)), Some(governor)) => {
                let (a, c) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
                let omega = (c.body.omega() - a.body.omega()).dot(&a.axis(2));
                Blend::Governed {
                    motored: motored.as_ref(),
                    fuel: governor.fraction(omega),
                    fuel_slope: governor.slope(omega),
                }
            }
            _ => Blend::Only(self.trace.as_ref()),
        };
        (cycle, blend)
    }

    /// Cylinder pressure at the current kinematics, Pa.
    pub fn pressure(&self, kin: &Kinematics) -> f64 {
        match self.blend(kin) {
            (cycle, Blend::Only(trace)) => trace.pressure(cycle),
            (cycle, Blend::Governed { motored, fuel, .. }) => {
                let pm = motored.pressure(cycle);
                pm + fuel * (self.trace.pressure(cycle) - pm)
            }
        }
    }

    /// `(p, ∂p/∂α, ∂p/∂ω)` at `kin`: the pressure (Pa), its derivatives with respect to the
    /// crank angle α (Pa/rad) and, with a governor, the crank speed ω (Pa s/rad).
    fn pressure_derivatives(&self, kin: &Kinematics) -> (f64, f64, f64) {
        match self.blend(kin) {
            (cycle, Blend::Only(trace)) => (trace.pressure(cycle), trace.derivative(cycle), 0.0),
            (
                cycle,
                Blend::Governed {
                    motored,
                    fuel,
                    fuel_slope,
                },
            ) => {
                let (pm, dpm) = (motored.pressure(cycle), motored.derivative(cycle));
                let (pf, dpf) = (self.trace.pressure(cycle), self.trace.derivative(cycle));
                (
                    pm + fuel * (pf - pm),
                    dpm + fuel * (dpf - dpm),
                    fuel_slope * (pf - pm),
                )
            }
        }
    }
}

impl ForceElement for GasForce {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let p = self.pressure(kin);
        let axis = kin.marker(self.markers[3]).axis(2);
        let piston = kin.marker(self.markers[2]);
        let block = kin.marker(self.markers[3]);
        let f = axis * (-(p - self.crankcase) * self.area);
        sink.add_force_at_marker(&piston, &f);
        // The head reacts on the block at the piston's position.
        sink.add_force_at(block.body_ref, &block.body.r, &piston.origin(), &(-f));
    }
    /// Analytic. With `f = −(p − p_cc) A z` (z the block marker's z axis), `ρ` the piston
    /// marker's arm and `a = p_piston − r_block` the arm of the reaction:
    ///
    /// ```text
    /// ∂f = −A z (p_α ∂α + p_ω ∂ω) − [f]ₓ δπ_block        ∂α: RotationAngle::gradient
    /// piston: ∂F = ∂f,   ∂n = [ρ]ₓ ∂f − [f]ₓ ∂ρ           ∂ρ = −[ρ]ₓ δπ_piston
    /// block:  ∂F = −∂f,  ∂n = −[a]ₓ ∂f + [f]ₓ ∂a          ∂a = ∂p_piston − δr_block
    /// ```
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (p, p_alpha, p_omega) = self.pressure_derivatives(kin);
        let piston = kin.marker(self.markers[2]);
        let block = kin.marker(self.markers[3]);
        let z = block.axis(2);
        let f = z * (-(p - self.crankcase) * self.area);
        let rho = piston.body.a * piston.s_body;
        let arm = piston.origin() - block.body.r;
        let zero = TwistJacobian::zeros();
        // Through the pressure: the crank angle and speed of the bodies of markers 0 and 1.
        let (g_alpha_a, g_alpha_c) = self.crank_angle.gradient(kin);
        let g_omega = if p_omega != 0.0 {
            Argument::Speed {
                i: self.markers[0],
                j: self.markers[1],
            }
            .gradient(kin)
        } else {
            [[0.0; 12]; 2]
        };
        let dir = z * (-self.area);
        for (s, g_alpha) in [g_alpha_a, g_alpha_c].iter().enumerate() {
            let body = kin.marker(self.markers[s]).body_ref;
            let d_f = CoordinateJacobian::from_fn(|r, c| {
                let a = if c < 6 { g_alpha[c] } else { 0.0 };
                dir[r] * (p_alpha * a + p_omega * g_omega[s][c])
            });
            jac.add_reacted_force_coordinates(
                piston.body_ref,
                &rho,
                block.body_ref,
                &arm,
                body,
                &d_f,
            );
        }
        // Through the cylinder axis (the block's rotation) and the arms.
        let d_f_block = axis_twist(&f);
        let d_arm_block = -centre_twist();
        jac.add_force_at(
            piston.body_ref,
            block.body_ref,
            block.body,
            &rho,
            &f,
            &d_f_block,
            &zero,
        );
        jac.add_force_at(
            block.body_ref,
            block.body_ref,
            block.body,
            &arm,
            &-f,
            &-d_f_block,
            &d_arm_block,
        );
        jac.add_force_at(
            piston.body_ref,
            piston.body_ref,
            piston.body,
            &rho,
            &f,
            &zero,
            &arm_twist(&rho),
        );
        jac.add_force_at(
            block.body_ref,
            piston.body_ref,
            piston.body,
            &arm,
            &-f,
            &zero,
            &point_twist(&rho),
        );
        true
    }
    fn channel_names(&self) -> Vec<String> {
        vec![
            format!("{}.pressure", self.name),
            format!("{}.force", self.name),
        ]
    }
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let p = self.pressure(kin);
        row.push(p);
        row.push((p - self.crankcase) * self.area);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_cycle_maps_to_one_four_stroke_cycle() {
        for (a, w) in [
            (0.0, 0.0),
            (4.0 * PI, 0.0),
            (2.0 * PI, -2.0 * PI),
            (-2.0 * PI, -2.0 * PI),
            (5.0 * PI, PI),
        ] {
            assert!(
                (wrap_cycle(a) - w).abs() < 1e-12,
                "{a} -> {} (expected {w})",
                wrap_cycle(a)
            );
        }
    }

    #[test]
    fn benchmark_trace_peaks_at_13_degrees() {
        let g = GaussianPressure::benchmark();
        assert!((g.pressure(13f64.to_radians()) - 3.45e6).abs() < 1e-6);
        assert!((g.pressure(-PI) - 0.1e6).abs() < 1.0);
    }
}

#[cfg(test)]
pub(crate) mod jacobian_tests {
    use super::*;
    use mbd_beams::snapshot::body_kin;
    use mbd_core::body::{Body, BodyRef, cuboid_inertia};
    use mbd_core::force::{MixedJacobian, check_jacobian_at};
    use mbd_core::kinematics::BodyKin;
    use mbd_core::math::{Frame, Rot3, Vec3};
    use mbd_core::{Model, ModelBuilder};

    /// A moving block, crank and piston, with turned markers: [crank axis on the block,
    /// crank, piston crown, cylinder axis on the block].
    pub(crate) fn engine() -> (Model, [MarkerId; 4], Vec<BodyKin>) {
        let mut mb = ModelBuilder::new();
        let inertia = cuboid_inertia(1.0, 0.1, 0.1, 0.1);
        let names = ["block", "crank", "piston"];
        let b: Vec<_> = names
            .iter()
            .map(|n| BodyRef::Body(mb.add_body(Body::new(*n, 1.0, inertia))))
            .collect();
        let frame = |o: Vec3, r: Vec3| {
            let mut f = Frame::at(o);
            f.rotation = Rot3::from_scaled_axis(r);
            f
        };
        let m = [
            mb.add_marker(
                "a",
                b[0],
                frame(Vec3::new(0.0, 0.0, -0.1), Vec3::new(0.1, 0.0, 0.2)),
            ),
            mb.add_marker(
                "c",
                b[1],
                frame(Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, -0.2, 0.1)),
            ),
            mb.add_marker("p", b[2], frame(Vec3::new(0.0, 0.02, 0.03), Vec3::zeros())),
            mb.add_marker(
                "z",
                b[0],
                frame(Vec3::new(0.0, 0.0, 0.2), Vec3::new(0.3, 0.1, 0.0)),
            ),
        ];
        let bodies = vec![
            body_kin(
                &Vec3::new(0.01, -0.02, 0.0),
                Rot3::from_scaled_axis(Vec3::new(0.05, 0.1, -0.02)).matrix(),
                &Vec3::new(0.1, 0.0, -0.2),
                &Vec3::new(1.0, -2.0, 0.5),
            ),
            body_kin(
                &Vec3::new(0.0, 0.0, -0.1),
                Rot3::from_scaled_axis(Vec3::new(0.1, -0.05, 1.3)).matrix(),
                &Vec3::new(0.0, 0.3, 0.1),
                &Vec3::new(0.5, 1.0, 300.0),
            ),
            body_kin(
                &Vec3::new(0.02, 0.01, 0.15),
                Rot3::from_scaled_axis(Vec3::new(0.0, 0.2, 0.0)).matrix(),
                &Vec3::new(0.0, 1.0, 5.0),
                &Vec3::new(0.0, 20.0, 0.0),
            ),
        ];
        (mb.build().unwrap(), m, bodies)
    }

    /// The gas force fired (near the peak of the benchmark trace, where `p'` is largest),
    /// motored before ignition (a measured trace through a periodic spline) and governed
    /// (the fuel fraction on its ramp): the analytic Jacobian against central differences of
    /// the load. Bound 1e-6 of each row's scale: the default trace derivative's truncation
    /// (~1e-7 of `p'`) and the differences' round-off (~1e-9). The controls fail it: the
    /// governed force with the Jacobian of a ramp ten times as wide with the same fuel
    /// fraction at the state (so the governor's slope a tenth of the right one), and the fired
    /// force with the motored one's Jacobian.
    #[test]
    fn jacobian_matches_differences_of_the_load() {
        let (model, m, bodies) = engine();
        let ground = BodyKin::ground();
        let kin = Kinematics::new(0.0, &model, &bodies, &ground);
        let alpha = RotationAngle::new(m[0], m[1]).value(&kin);
        let omega = {
            let (a, c) = (kin.marker(m[0]), kin.marker(m[1]));
            (c.body.omega() - a.body.omega()).dot(&a.axis(2))
        };
        let fired: Arc<dyn PressureTrace> = Arc::new(GaussianPressure::benchmark());
        let xs: Vec<f64> = (0..72)
            .map(|k| -2.0 * PI + k as f64 * 4.0 * PI / 72.0)
            .collect();
        let ys: Vec<f64> = xs.iter().map(|x| 1e5 + 2e6 * (-x * x).exp()).collect();
        let spline = mbd_core::function::PeriodicSpline::new(xs, ys, 4.0 * PI).unwrap();
        let motored: Arc<dyn PressureTrace> = Arc::new(TracePressure(Arc::new(spline)));
        let gas = |firing: f64| {
            GasForce::new(
                "gas",
                m[0],
                m[1],
                m[2],
                m[3],
                0.09,
                firing,
                1e5,
                fired.clone(),
            )
        };
        let cases = [
            ("fired", gas(alpha - 0.3), 0.0),
            (
                "motored",
                gas(alpha - 0.2).with_ignition(0.1, motored.clone()),
                0.0,
            ),
            (
                "governed",
                gas(alpha - 0.3)
                    .with_ignition(0.1, motored.clone())
                    .with_governor(Governor::new(omega - 20.0, omega + 30.0).unwrap()),
                0.2,
            ),
        ];
        let mut worst = 0.0f64;
        for (what, g, t) in &cases {
            let check = check_jacobian_at(g, &model, *t, &bodies).expect("analytic");
            assert!(check.worst < 1e-6, "{what}: {check}");
            worst = worst.max(check.worst);
        }
        println!("gas force: worst relative difference {worst:.1e}");
        // s = 0.4 on both ramps: the same fraction, the slope 50/500 of the right one.
        let wide = gas(alpha - 0.3)
            .with_ignition(0.1, motored.clone())
            .with_governor(Governor::new(omega - 200.0, omega + 300.0).unwrap());
        let governed = &cases[2].1;
        let fired_kin = Kinematics::new(0.2, &model, &bodies, &ground);
        let (p_wide, p_right) = (
            wide.pressure_derivatives(&fired_kin),
            governed.pressure_derivatives(&fired_kin),
        );
        assert!(
            (p_wide.0 - p_right.0).abs() < 1e-6 * p_right.0,
            "{p_wide:?} {p_right:?}"
        );
        let slope =
            check_jacobian_at(&MixedJacobian::new(governed, &wide), &model, 0.2, &bodies).unwrap();
        let motored = check_jacobian_at(
            &MixedJacobian::new(&cases[0].1, &cases[1].1),
            &model,
            0.0,
            &bodies,
        )
        .unwrap();
        println!(
            "wrong Jacobians caught: governor slope {:.1e}, trace {:.1e}",
            slope.worst, motored.worst
        );
        assert!(
            slope.worst > 1e-3,
            "the governor slope is not checked: {slope}"
        );
        assert!(motored.worst > 1e-3, "the trace is not checked: {motored}");
    }

    /// A governor whose no-fuel speed does not exceed its full-fuel speed is refused (its
    /// ramp would divide by a zero or negative width).
    #[test]
    fn degenerate_governor_is_refused() {
        for (full, none) in [(300.0, 300.0), (300.0, 200.0), (f64::NAN, 400.0)] {
            let e = Governor::new(full, none).unwrap_err();
            assert!(e.contains("must be finite and exceed"), "{e}");
        }
        let g = Governor::new(300.0, 400.0).unwrap();
        assert_eq!((g.fraction(250.0), g.fraction(450.0)), (1.0, 0.0));
        assert_eq!(g.fraction(350.0), 0.5);
    }

    /// The benchmark trace's analytic derivative against a central difference (step 1e-5
    /// rad: truncation ~0.1 Pa/rad of ~1e7 Pa/rad).
    #[test]
    fn gaussian_derivative_matches_a_difference() {
        let g = GaussianPressure::benchmark();
        for phi in [-1.0, 0.0, 0.2, 0.5, 3.0] {
            let h = 1e-5;
            let fd = (g.pressure(phi + h) - g.pressure(phi - h)) / (2.0 * h);
            assert!((g.derivative(phi) - fd).abs() < 1.0, "{phi}");
        }
    }
}
