//! A force or torque at a marker scaled by a scalar function of time, of a joint angle or of
//! a relative angular speed: a cylinder-pressure trace over 720° of crank angle, a
//! starter-motor torque-speed curve, a harmonic excitation.

use mbd_core::MarkerId;
use mbd_core::force::{Direction, ForceElement, ForceSink, LoadKind};
use mbd_core::function::ScalarFunction;
use mbd_core::kinematics::Kinematics;
use mbd_core::math::Vec3;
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
