//! A force or torque at a marker scaled by a scalar function of time, of a joint angle or of
//! a relative angular speed: a cylinder-pressure trace over 720° of crank angle, a
//! starter-motor torque-speed curve, a harmonic excitation.

use mbd_core::MarkerId;
use mbd_core::force::{
    CoordinateJacobian, Direction, ForceElement, ForceJacobian, ForceSink, LoadKind, TwistJacobian,
    arm_twist, axis_twist, coordinate_jacobian,
};
use mbd_core::function::ScalarFunction;
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Mat3, Vec3, skew};
use mbd_joints::RotationAngle;
use std::sync::Arc;

/// What a [`FunctionLoad`]'s function is evaluated at.
#[derive(Debug)]
pub enum Argument {
    /// Time `t`, s.
    Time,
    /// The rotation angle of marker J about the z axis of marker I, rad, continuous over
    /// many turns (unwrapped against its previous evaluation, see [`RotationAngle`]).
    Angle(RotationAngle),
    /// The relative angular speed `(ω_j − ω_i)·z_i` about the z axis of marker `i`, rad/s.
    Speed {
        /// Marker I (its z axis is the axis).
        i: MarkerId,
        /// Marker J.
        j: MarkerId,
    },
}

impl Argument {
    /// The argument at `kin`: s, rad or rad/s.
    pub fn value(&self, kin: &Kinematics) -> f64 {
        match self {
            Argument::Time => kin.t,
            Argument::Angle(a) => a.value(kin),
            Argument::Speed { i, j } => {
                let (mi, mj) = (kin.marker(*i), kin.marker(*j));
                (mj.body.omega() - mi.body.omega()).dot(&mi.axis(2))
            }
        }
    }

    /// `∂x/∂(q, u)` of the bodies of the argument's markers `(i, j)` (zero for time): the
    /// angle's gradient ([`RotationAngle::gradient`], no velocity dependence), or for the
    /// speed `x = (ω_j − ω_i)·z_i`: `∂x = z_i·(δω_j − δω_i) + (z_i × (ω_j − ω_i))·δπ_i`.
    pub fn gradient(&self, kin: &Kinematics) -> [[f64; 12]; 2] {
        let mut g = [[0.0; 12]; 2];
        match self {
            Argument::Time => {}
            Argument::Angle(a) => {
                let (gi, gj) = a.gradient(kin);
                g[0][..6].copy_from_slice(&gi);
                g[1][..6].copy_from_slice(&gj);
            }
            Argument::Speed { i, j } => {
                let (mi, mj) = (kin.marker(*i), kin.marker(*j));
                let z = mi.axis(2);
                let w = mj.body.omega() - mi.body.omega();
                let zw = z.cross(&w);
                let row = |pi: &Vec3, omega: &Vec3| {
                    let mut t = TwistJacobian::zeros();
                    for k in 0..3 {
                        t.0[(0, 3 + k)] = pi[k];
                        t.0[(0, 9 + k)] = omega[k];
                    }
                    t
                };
                let ci = coordinate_jacobian(mi.body, &row(&zw, &-z));
                let cj = coordinate_jacobian(mj.body, &row(&Vec3::zeros(), &z));
                g[0].copy_from_slice(ci.0.row(0).transpose().as_slice());
                g[1].copy_from_slice(cj.0.row(0).transpose().as_slice());
            }
        }
        g
    }

    /// The markers the argument reads.
    fn markers(&self) -> Vec<MarkerId> {
        match self {
            Argument::Time => Vec::new(),
            Argument::Angle(a) => vec![a.i, a.j],
            Argument::Speed { i, j } => vec![*i, *j],
        }
    }
}

/// A force (N) at the origin of a marker, or a pure torque (N m) on its body, equal to
/// `value · f(x)`: a constant vector `value` (N or N m, components in the global frame or in
/// the marker's axes, as for [`mbd_core::force::Applied`]) times a dimensionless factor
/// `f(x)` of the [`Argument`] `x` (time s, joint angle rad, or relative angular speed
/// rad/s; the function's abscissa is in that unit).
///
/// The load acts on the marker's body only; nothing reacts on the bodies of the argument's
/// markers (the argument is only *read*). A torque that is a function of its own body's angle
/// or speed is a nonlinear torsion spring or damper to ground; one of another joint's angle is
/// e.g. a gas force driven by the crank angle.
///
/// Channels: `NAME.argument` (x, s, rad or rad/s) and `NAME.factor` (`f(x)`).
pub struct FunctionLoad {
    name: String,
    kind: LoadKind,
    direction: Direction,
    value: Vec3,
    function: Arc<dyn ScalarFunction>,
    argument: Argument,
    /// The load marker first, then the argument's markers.
    markers: Vec<MarkerId>,
}

impl FunctionLoad {
    /// A force `value · f(x)` (N) at the origin of `marker`, components in `direction`'s frame.
    pub fn force(
        name: impl Into<String>,
        marker: MarkerId,
        direction: Direction,
        value: Vec3,
        function: Arc<dyn ScalarFunction>,
        argument: Argument,
    ) -> Self {
        Self::new(
            name,
            LoadKind::Force,
            marker,
            direction,
            value,
            function,
            argument,
        )
    }

    /// A torque `value · f(x)` (N m) on the body of `marker`, components in `direction`'s frame.
    pub fn torque(
        name: impl Into<String>,
        marker: MarkerId,
        direction: Direction,
        value: Vec3,
        function: Arc<dyn ScalarFunction>,
        argument: Argument,
    ) -> Self {
        Self::new(
            name,
            LoadKind::Torque,
            marker,
            direction,
            value,
            function,
            argument,
        )
    }

    fn new(
        name: impl Into<String>,
        kind: LoadKind,
        marker: MarkerId,
        direction: Direction,
        value: Vec3,
        function: Arc<dyn ScalarFunction>,
        argument: Argument,
    ) -> Self {
        let mut markers = vec![marker];
        markers.extend(argument.markers());
        FunctionLoad {
            name: name.into(),
            kind,
            direction,
            value,
            function,
            argument,
            markers,
        }
    }

    /// What the function is evaluated at.
    pub fn argument(&self) -> &Argument {
        &self.argument
    }
}

impl ForceElement for FunctionLoad {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let factor = self.function.value(self.argument.value(kin));
        let m = kin.marker(self.markers[0]);
        let local = self.value * factor;
        let global = match self.direction {
            Direction::Global => local,
            Direction::Marker => m.body.a * (m.axes_body * local),
        };
        match self.kind {
            LoadKind::Force => sink.add_force_at_marker(&m, &global),
            LoadKind::Torque => sink.add_torque(m.body_ref, &global),
        }
    }

    /// Analytic, with the load `g = R v f(x)` (`R = I` for global components, the marker's
    /// axes `A_m` otherwise): `∂g = R v f'(x) ∂x − [g]ₓ δπ_m` (the second term for marker
    /// components only), and for a force at the marker origin `∂n = [ρ]ₓ ∂g − [g]ₓ ∂ρ`
    /// (ρ the marker's arm about its body's centre of mass).
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let x = self.argument.value(kin);
        let (factor, slope) = (self.function.value(x), self.function.derivative(x));
        let m = kin.marker(self.markers[0]);
        let axes = match self.direction {
            Direction::Global => Mat3::identity(),
            Direction::Marker => m.body.a * m.axes_body,
        };
        let g = axes * self.value * factor;
        let rho = m.body.a * m.s_body;
        // Through the load marker's own rotation and arm.
        let rotates = self.direction == Direction::Marker;
        let d_g = if rotates {
            axis_twist(&g)
        } else {
            TwistJacobian::zeros()
        };
        match self.kind {
            LoadKind::Force => jac.add_force_at(
                m.body_ref,
                m.body_ref,
                m.body,
                &rho,
                &g,
                &d_g,
                &arm_twist(&rho),
            ),
            LoadKind::Torque => jac.add_torque(m.body_ref, m.body_ref, m.body, &d_g),
        }
        // Through the argument.
        let dir = axes * self.value * slope;
        let grads = self.argument.gradient(kin);
        for (s, grad) in grads.iter().enumerate() {
            let Some(&marker) = self.markers.get(1 + s) else {
                break;
            };
            let body = kin.marker(marker).body_ref;
            let d_g = CoordinateJacobian::from_fn(|r, c| dir[r] * grad[c]);
            match self.kind {
                LoadKind::Force => jac.add_coordinates(m.body_ref, body, &d_g, &(skew(&rho) * d_g)),
                LoadKind::Torque => {
                    jac.add_coordinates(m.body_ref, body, &CoordinateJacobian::zeros(), &d_g)
                }
            }
        }
        true
    }

    fn channel_names(&self) -> Vec<String> {
        vec![
            format!("{}.argument", self.name),
            format!("{}.factor", self.name),
        ]
    }

    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let x = self.argument.value(kin);
        row.push(x);
        row.push(self.function.value(x));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relative_jacobian::tests::{pair_state, two_bodies};
    use mbd_core::force::MixedJacobian;
    use mbd_core::force::check_jacobian_at;
    use mbd_core::function::{Harmonic, Polynomial};

    /// Forces and torques in global and marker components, scaled by functions of time, of
    /// a joint angle and of a relative speed, on two spinning bodies: the analytic Jacobian
    /// against central differences of the load. Bound 1e-7 of each row's scale: the loads
    /// (~1e3 N) vary on the scale of 1 rad and 0.1 m, so truncation is ~1e-12 and round-off
    /// ~1e-9 of the row. The control: each load of an angle or a speed with the Jacobian of
    /// the same load scaled by a constant equal to its function's value at the state (the
    /// same load there, without the argument's derivative) fails the bound.
    #[test]
    fn jacobian_matches_differences_of_the_load() {
        let (model, mi, mj) = two_bodies();
        let wave: Arc<dyn ScalarFunction> = Arc::new(Harmonic::new(0.8, 3.0, 0.4, 0.5).unwrap());
        let poly: Arc<dyn ScalarFunction> =
            Arc::new(Polynomial::new(vec![0.2, 0.01, 1e-4]).unwrap());
        let v = Vec3::new(300.0, -500.0, 800.0);
        let argument = |name: &str| match name {
            "time" => Argument::Time,
            "angle" => Argument::Angle(RotationAngle::new(mj, mi)),
            _ => Argument::Speed { i: mj, j: mi },
        };
        // (torque?, marker, components, function, argument)
        let specs = [
            (false, mi, Direction::Marker, wave.clone(), "time"),
            (false, mi, Direction::Global, wave.clone(), "angle"),
            (true, mj, Direction::Marker, wave, "angle"),
            (false, mi, Direction::Marker, poly.clone(), "speed"),
            (true, mi, Direction::Global, poly, "speed"),
        ];
        type Spec = (
            bool,
            MarkerId,
            Direction,
            Arc<dyn ScalarFunction>,
            &'static str,
        );
        let build = |(torque, m, dir, _, arg): &Spec, f: Arc<dyn ScalarFunction>| {
            if *torque {
                FunctionLoad::torque(*arg, *m, *dir, v, f, argument(arg))
            } else {
                FunctionLoad::force(*arg, *m, *dir, v, f, argument(arg))
            }
        };
        let ground = mbd_core::kinematics::BodyKin::ground();
        let (mut worst, mut caught) = (0.0f64, f64::INFINITY);
        for (d, theta) in [
            (Vec3::new(0.1, 0.02, -0.03), Vec3::new(0.3, -0.2, 0.6)),
            (Vec3::new(-0.05, 0.1, 0.0), Vec3::new(-0.2, 0.5, 2.0)),
        ] {
            let rates = (Vec3::new(0.1, 0.2, -0.3), Vec3::new(4.0, -3.0, 20.0));
            let bodies = pair_state(&model, (mi, mj), d, theta, 150.0, rates);
            let kin = Kinematics::new(0.3, &model, &bodies, &ground);
            for spec in &specs {
                let load = build(spec, spec.3.clone());
                let check = check_jacobian_at(&load, &model, 0.3, &bodies).expect("analytic");
                assert!(check.worst < 1e-7, "{}: {check}", spec.4);
                worst = worst.max(check.worst);
                if spec.4 == "time" {
                    continue;
                }
                let held = spec.3.value(load.argument().value(&kin));
                let frozen = build(spec, Arc::new(Polynomial::new(vec![held]).unwrap()));
                let bad =
                    check_jacobian_at(&MixedJacobian::new(&load, &frozen), &model, 0.3, &bodies)
                        .unwrap();
                assert!(
                    bad.worst > 1e-3,
                    "{}: the argument's derivative is not checked: {bad}",
                    spec.4
                );
                caught = caught.min(bad.worst);
            }
        }
        println!(
            "function load: worst relative difference {worst:.1e}; wrong Jacobians caught at {caught:.1e} or more"
        );
    }
}
