//! Running a model: consistent start, IDA integration with re-basing, outputs.
//!
//! **Re-basing.** Every body is watched by an IDA root function `sin²θ − s²` (`s` = 0.5 by
//! default: measured on a tumbling body, 0.5 takes 35 % fewer steps than 0.1 and drifts 7x
//! less in energy, because the Euler rates grow like `1/sin θ` near the singularity). When it crosses, the body gets a new reference rotation such that its angles are
//! `(0, π/2, 0)` again (orientation and angular velocity unchanged), the multipliers and
//! derivatives are recomputed from the index-1 system, and IDA restarts from that consistent
//! state. No orientation is ever singular for the integrator.

use crate::assembly::AssemblyError;
use crate::body::{BodyId, BodyRef};
use crate::dae::Dae;
use crate::ida::{Ida, IdaError, IdaOptions, Statistics, StepOutcome};
use crate::kinematics::{BodyKin, Kinematics};
use crate::math::{Euler313, Mat3, Rot3, Vec3};
use crate::model::Model;
use crate::results::ResultSink;

/// Absolute tolerances per kind of unknown (DESIGN.md §6): IDA's Newton test weights every
/// component, the algebraic ones included, so each kind gets a tolerance in its own unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (all components).
    pub rtol: f64,
    /// Positions, m.
    pub position: f64,
    /// Euler angles, rad.
    pub angle: f64,
    /// Velocities, m/s.
    pub velocity: f64,
    /// Euler rates, rad/s.
    pub angle_rate: f64,
    /// Momenta `Γ`, N m s.
    pub momentum: f64,
    /// Multipliers `λ`, N (or N m).
    pub multiplier: f64,
    /// GGL multipliers `μ` (velocity units).
    pub ggl_multiplier: f64,
}

/// Fraction of their scale to which the multipliers are converged (see [`Tolerances::for_state`]).
const MULTIPLIER_FRACTION: f64 = 1e-4;

impl Tolerances {
    /// Tolerances scaled to a model at its consistent initial state `y`, `yp` (see
    /// [`crate::layout`]): length `L` from [`Model::length_scale`]; acceleration `a` the
    /// largest initial `|v'|` or `|ë| L`; speed `V` the largest of the initial `|v|`,
    /// `|ω| L`, `sqrt((g + a) L)` (the speed gained over a distance `L`) and 1e-3 m/s; force
    /// the largest of the initial `|λ|` and `M (g + a + V²/L)` with `M` the total mass;
    /// momenta from the largest inertia; each absolute tolerance is `rtol` times its scale.
    /// (Scaling by the accelerations too matters for a model started at rest without gravity
    /// and driven by a torque: measured, a disc on an oblique revolute joint then cannot take
    /// its first step at rtol 1e-8 with velocity-only scales.)
    ///
    /// The multipliers `λ`, `μ` get `max(rtol, 1e-4)` of their scale, not `rtol`: they are
    /// outside the error test, and in the index-2 iteration matrix their Newton corrections
    /// carry round-off amplified by `1/h`, so a tighter test cannot be met at small steps
    /// (measured: the slider-crank at rtol 1e-9 cannot take its first step with `rtol` on
    /// `λ` and `μ`, and runs to 1e-4 rad crank-angle accuracy with this choice).
    pub fn for_state(model: &Model, y: &[f64], yp: &[f64], rtol: f64) -> Self {
        let layout = crate::layout::Layout {
            n_bodies: model.bodies().len(),
            n_rows: model.n_constraint_rows(),
        };
        let l = model.length_scale();
        let g = model.gravity().norm();
        let mut accel: f64 = 0.0;
        for b in 0..layout.n_bodies {
            let a = &yp[layout.u(b)];
            accel = accel
                .max(Vec3::new(a[0], a[1], a[2]).norm())
                .max(Vec3::new(a[3], a[4], a[5]).norm() * l);
        }
        let mut speed: f64 = ((g + accel) * l).sqrt().max(1e-3);
        let mut mass = 0.0;
        let mut inertia: f64 = 0.0;
        for (b, body) in model.bodies().iter().enumerate() {
            let u = &y[layout.u(b)];
            let e = &y[layout.q(b)][3..];
            let omega = crate::math::Euler313::new(e[0], e[1], e[2]).omega_map_body()
                * Vec3::new(u[3], u[4], u[5]);
            let v = Vec3::new(u[0], u[1], u[2]).norm();
            speed = speed.max(v).max(omega.norm() * l);
            mass += body.mass;
            inertia = inertia.max(body.inertia.abs().max());
        }
        let lambda_max = y[layout.lambda()]
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let force = (mass * (g + accel + speed * speed / l)).max(lambda_max);
        let rate = speed / l;
        let loose = rtol.max(MULTIPLIER_FRACTION);
        Tolerances {
            rtol,
            position: rtol * l,
            angle: rtol,
            velocity: rtol * speed,
            angle_rate: rtol * rate,
            momentum: rtol * inertia.max(mass * l * l) * rate,
            multiplier: loose * force,
            ggl_multiplier: loose * speed,
        }
    }

    /// The absolute tolerance of every unknown of `dae`, the angles and Euler rates of each
    /// body scaled by its factor of [`RotationTolerance`].
    pub fn vector(&self, dae: &Dae, rotation: RotationTolerance) -> Vec<f64> {
        let l = dae.layout();
        let scale = rotation.factors(dae.model());
        let mut atol = vec![0.0; l.len()];
        for (b, f) in scale.iter().enumerate() {
            let (q, u, g) = (l.q(b), l.u(b), l.gamma(b));
            atol[q.start..q.start + 3].fill(self.position);
            atol[q.start + 3..q.end].fill(self.angle * f);
            atol[u.start..u.start + 3].fill(self.velocity);
            atol[u.start + 3..u.end].fill(self.angle_rate * f);
            atol[g].fill(self.momentum);
        }
        atol[l.lambda()].fill(self.multiplier);
        atol[l.mu()].fill(self.ggl_multiplier);
        atol
    }
}

/// How the absolute tolerances of a body's Euler angles and Euler rates are set.
///
/// [`Tolerances`] give one angle tolerance `rtol` (rad) and one rate tolerance
/// `rtol V/L` (rad/s) for every body, `L` the model's length scale and `V` its speed scale.
/// An angle error `δe` moves the points of a body of size `ℓ` by about `ℓ δe`, so for a body
/// much smaller than the model that is far tighter than the position tolerance `rtol L`
/// asks of its points. In a chain of a thousand 0.1 m links (`L` = 100 m) the links' angles
/// were converged 2000 times tighter than their positions, and IDA's Newton test was led by
/// the links' Euler rates: it failed with a one-step-old matrix at almost every other step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RotationTolerance {
    /// The same angle and rate tolerances for every body (the default).
    #[default]
    Model,
    /// Body `b`'s angle and rate tolerances multiplied by `L/ℓ_b`, kept within
    /// 1..=[`MAX_ROTATION_FACTOR`], `ℓ_b` the body's size: the largest distance of its
    /// markers from its centre of mass, at least its largest radius of gyration. Its points
    /// then move by the position tolerance when its angles err by their own.
    ///
    /// Measured (`mbd-bench --rotation-tolerance body-size`): the pendulum chain of 1000 links
    /// runs 1 s at rtol 1e-6 in 102 steps instead of 760 (0.53 s, not 4.7 s), but its links
    /// end 1.5e-3 m from the reference (the model tolerances: 1.3e-5 m), over the check's
    /// 5e-4 m; at rtol 1e-7 (case `chain-1000-body-size`) 2.5e-4 m in 1.3 s. The clutch model
    /// runs 14 % and the elastic four-cylinder 6 % faster, the seed engine 6 % slower; the
    /// clutch whoop's sweep 1500-4500 rpm then errs by up to −1.4 % (−0.6 % with the model
    /// tolerances). Not the default: the elastic engine started from rest (`flywheel-whirl`)
    /// then falls, from t ≈ 0.13 s, into IDA's order-1 lock again and again (see
    /// [`Simulation::order_one_restarts`]; the default tolerances do at rtol 3e-6): 7 step
    /// caps and 4 restarts, 17 680 steps and 1.7 s instead of 15 186 steps and 1.4 s (27 087
    /// steps and 4.7 s without the escape). Those figures are with IDA's own Newton test;
    /// with the default one (`NEWTON_RATE_FLOOR`): chain-1000 at rtol 1e-7 1.22 s, links
    /// 7.5e-5 m; `flywheel-whirl` 7 caps and 4 restarts, 17 662 steps and 1.73 s against
    /// 14 672 steps and 1.45 s.
    BodySize,
}

/// Largest factor [`RotationTolerance::BodySize`] puts on a body's angle and rate
/// tolerances, so that the rotation of a body far smaller than the model stays
/// error-controlled (at rtol 1e-6, to 1e-2 rad at least). The chain of 1000 0.1 m links
/// needs 2000.
pub const MAX_ROTATION_FACTOR: f64 = 1e4;

impl RotationTolerance {
    /// Per body, the factor on its angle and rate tolerances.
    pub fn factors(self, model: &Model) -> Vec<f64> {
        let n = model.bodies().len();
        match self {
            RotationTolerance::Model => vec![1.0; n],
            RotationTolerance::BodySize => {
                let l = model.length_scale();
                body_sizes(model)
                    .iter()
                    .map(|&size| {
                        if size > 0.0 {
                            (l / size).clamp(1.0, MAX_ROTATION_FACTOR)
                        } else {
                            1.0
                        }
                    })
                    .collect()
            }
        }
    }
}

/// Per body, its size `ℓ_b`, m: the largest distance of its markers from its centre of mass,
/// at least its largest radius of gyration `sqrt(J_max/m)` (`J_max` its largest principal
/// moment; 0 for a body of no mass and no markers, whose factor is then 1).
pub fn body_sizes(model: &Model) -> Vec<f64> {
    let mut size: Vec<f64> = model
        .bodies()
        .iter()
        .map(|b| {
            let j = b
                .inertia
                .symmetric_eigenvalues()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            if b.mass > 0.0 {
                (j / b.mass).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    for m in model.markers() {
        if let crate::body::BodyRef::Body(id) = m.body {
            size[id.0] = size[id.0].max(m.frame.origin.norm());
        }
    }
    size
}

/// How IDA's linear systems are solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// SUNDIALS' dense LU with IDA's difference-quotient Jacobian: the reference path.
    Dense,
    /// The element-by-element sparse iteration matrix and faer's sparse LU, attached to IDA
    /// as a direct solver (IDA decides when to refactor).
    #[default]
    Sparse,
}

/// How to integrate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// Start time, s.
    pub t_start: f64,
    /// Relative tolerance, used when `tolerances` is `None`.
    pub rtol: f64,
    /// Explicit tolerances; `None` = [`Tolerances::for_state`] with `rtol`.
    pub tolerances: Option<Tolerances>,
    /// Per-body scaling of the angle and rate tolerances (explicit or derived).
    pub rotation_tolerance: RotationTolerance,
    /// Largest step, s.
    pub max_step: Option<f64>,
    /// First step, s (`None`: IDA's own estimate, or the longer one from the initial
    /// accelerations, see `second_order_initial_step`).
    pub init_step: Option<f64>,
    /// Largest BDF order (1-5; 2 is the largest A-stable one). `None`: 5. Which is faster
    /// depends on the model (`mbd-bench --max-order K`, measured): the slider-crank needs 5
    /// (at 2 it takes 80 721 steps instead of 12 892 and misses its 1e-4 rad check), and so
    /// does the rigid crank train (0.19 s at 2 against 0.13 s); the pendulum chains run
    /// faster at 2 (chain-1000 1.95 s against 4.8 s, for about the same 760 steps; in
    /// chain-100 the Newton iteration needed a new matrix in 18-30 % of the step attempts at
    /// orders 2-5 when 5 was allowed, in 6 % when 2 was the largest), the clutch engine a
    /// little (0.78 s against 0.84 s) but with its whoop sweep less accurate (worst −1.48 %
    /// against −0.58 %). (Measured with IDA's own Newton test; with the default one,
    /// chain-1000 takes 1.55 s at order 2 and 4.7 s at 5.)
    pub max_order: Option<usize>,
    /// Newton iterations per step before IDA declares a convergence failure (`None`: IDA's
    /// default, 4). More let the watch accept slowly converging iterations instead of forming
    /// a new matrix: measured with 6, the rigid crank train and the chains run 10 % faster, but
    /// the flywheel-whirl run from rest takes 24 728 steps instead of 15 227 (5.3 s, not
    /// 1.7 s; measured with IDA's own Newton test).
    pub max_nonlinear_iterations: Option<usize>,
    /// Internal steps allowed between two outputs.
    pub max_steps_per_output: usize,
    /// `|sin θ|` below which a body is re-based.
    pub rebase_threshold: f64,
    /// Dense reference path or sparse fast path.
    pub linear_solver: LinearSolver,
    /// With the sparse path: restart IDA's modified Newton iteration with a new matrix as
    /// soon as it is on course to fail (see [`IdaOptions::watch_newton`]).
    pub watch_newton: bool,
    /// The least rate estimate `s = ρ/(1 − ρ)` with which Newton's first correction of a
    /// step is judged when the iteration matrix is from an earlier attempt; 0 is IDA's own
    /// test (see [`crate::ida::NEWTON_RATE_FLOOR`], the default, for why and the measured
    /// effect).
    pub newton_rate_floor: f64,
    /// Cap IDA's step when it is caught in the order-1 lock, and restart it from the current
    /// output state if the order still stays at 1 (see [`Simulation::order_one_restarts`]).
    pub escape_order_one_lock: bool,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            t_start: 0.0,
            rtol: 1e-6,
            tolerances: None,
            rotation_tolerance: RotationTolerance::Model,
            max_step: None,
            init_step: None,
            max_order: None,
            max_nonlinear_iterations: None,
            max_steps_per_output: 100_000,
            rebase_threshold: 0.5,
            linear_solver: LinearSolver::default(),
            watch_newton: true,
            newton_rate_floor: crate::ida::NEWTON_RATE_FLOOR,
            escape_order_one_lock: true,
        }
    }
}

/// Internal steps over which [`Simulation::advance_to`] looks for the order-1 lock.
pub const LOCK_WINDOW_STEPS: u64 = 100;

/// Error-test failures in a window, as a fraction of its steps, from which the window
/// counts as the lock (when its last step was at order 1).
pub const LOCK_FAILURE_FRACTION: f64 = 0.9;

/// Below this relative tolerance IDA's first step is [`second_order_initial_step`]'s (when
/// longer than IDA's estimate). At and above it IDA's own estimate is kept: every benchmark
/// and test model was measured with it, and the Newton watch's claim of changing no step
/// (`tests/tests/newton_watch.rs`, the crank train at rtol 1e-6) holds with it, not with the
/// longer first step (178 steps with the watch, 164 without). The squeezer mechanism runs
/// at 1e-9 with IDA's estimate and failed at t = 0 with it at every rtol from 1e-10 down.
pub const SECOND_ORDER_FIRST_STEP_RTOL: f64 = 1e-9;

/// IDA's first step, when it is longer than IDA's own estimate, from the error the first
/// (order 1) step makes in the positions and angles, `½ h² ‖q''‖` at half the tolerance:
/// `h = 1/sqrt(‖q''‖)` (WRMS norm with IDA's weights, `q''` the consistent initial
/// accelerations). IDA's estimate `0.5/‖y'‖` over every differential unknown lets the
/// velocities change by half their tolerance in the first step: a model started at rest
/// with large accelerations gets a step that shrinks with the tolerance (the squeezer
/// mechanism at rtol 1e-12: about 4e-15 s, where the index-2 Newton corrections of the
/// multipliers carry round-off times `c_j² = 1/h²` and IDA failed at t = 0 whatever the step
/// reduction; `tests/tests/squeezer.rs`). A first step too long for the velocities' error
/// is cut by IDA's error test as any other step; at the first output time `t_out` it is
/// capped at `0.001 (t_out − t0)`, as IDA caps its own.
fn second_order_initial_step(
    layout: crate::layout::Layout,
    y: &[f64],
    yp: &[f64],
    atol: &[f64],
    rtol: f64,
) -> Option<f64> {
    let id = layout.differential();
    let weight = |i: usize| 1.0 / (rtol * y[i].abs() + atol[i]);
    let n = id.iter().filter(|d| **d).count().max(1) as f64;
    let ida: f64 = (0..y.len())
        .filter(|&i| id[i])
        .map(|i| (yp[i] * weight(i)).powi(2))
        .sum::<f64>();
    let ida = (ida / n).sqrt();
    let mut second: f64 = 0.0;
    let mut m = 0usize;
    for b in 0..layout.n_bodies {
        for (qi, ui) in layout.q(b).zip(layout.u(b)) {
            second += (yp[ui] * weight(qi)).powi(2);
            m += 1;
        }
    }
    let second = (second / m.max(1) as f64).sqrt();
    if !(second > 0.0 && second.is_finite()) {
        return None;
    }
    let h = 1.0 / second.sqrt();
    (ida > 0.0 && h > 0.5 / ida).then_some(h)
}

/// The smallest relative tolerance a run accepts. The squeezer mechanism
/// (`tests/tests/squeezer.rs`) runs down to rtol 1e-12 with its positions converging with the
/// tolerance; below 1e-13 a tolerance is no longer a hundred times above the round-off of
/// the residual's terms (unit round-off 1.1e-16 times the largest term), and IDA's Newton
/// test could only be met by chance.
pub const MIN_RTOL: f64 = 1e-13;

/// A failed run names the constraint equations whose rows of `Φ_q` (weighted as in assembly)
/// keep less than this fraction of their norm after elimination by the rows before them
/// ([`SimulationError::SingularPosition`]).
pub const NEAR_RANK_LOSS: f64 = 1e-3;

/// At most ten equations, then how many more.
fn list_equations(equations: &[String]) -> String {
    let mut s = equations
        .iter()
        .take(10)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if equations.len() > 10 {
        s += &format!(" and {} more", equations.len() - 10);
    }
    s
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// No consistent initial (or restart) state.
    #[error("at t = {t} s: {source}")]
    Assembly {
        /// Time, s.
        t: f64,
        /// The cause.
        #[source]
        source: AssemblyError,
    },
    /// The integrator failed.
    #[error("integration failed at t = {t} s: {source}")]
    Integration {
        /// Simulated time reached, s.
        t: f64,
        /// IDA's error.
        #[source]
        source: IdaError,
    },
    /// The integrator failed where the constraint Jacobian is (nearly) rank deficient: a
    /// singular position, such as a flat four-bar, where some constraints' rows became
    /// dependent on the others.
    #[error(
        "integration failed at t = {t} s at a singular position: the rows of {} are within \
         1e-3 of depending on the constraints before them; {source}", list_equations(.equations)
    )]
    SingularPosition {
        /// Simulated time reached, s.
        t: f64,
        /// The nearly dependent equations, as "\"constraint\" (equation k)".
        equations: Vec<String>,
        /// IDA's error.
        #[source]
        source: IdaError,
    },
    /// [`Simulation::move_rigidly`] would break a constraint: a moved body is jointed to one
    /// that was not moved (the state is left as it was).
    #[error(
        "at t = {t} s: moving the bodies rigidly breaks constraint \"{constraint}\" (its \
         residual grows by {residual:.3e} m, more than {RIGID_MOVE_RESIDUAL:e} of the length \
         scale): it joins a moved body to one that is not moved"
    )]
    BrokenConstraint {
        /// Time, s.
        t: f64,
        /// The constraint's name.
        constraint: String,
        /// How much its residual grew, m (the position residual's 2-norm, or the velocity
        /// residual's times the length scale over the largest speed, whichever grew more).
        residual: f64,
    },
    /// [`Simulation::move_rigidly`] was given a body that is not the model's (or twice), or a
    /// motion that is not finite (the state is left as it was).
    #[error("at t = {t} s: move_rigidly: {message}")]
    IllegalMove {
        /// Time, s.
        t: f64,
        /// What is wrong.
        message: String,
    },
    /// A stop was requested through [`Simulation::set_interrupt`] during an integration: the
    /// state is that of the last completed internal step.
    #[error("stopped on request at t = {t} s")]
    Interrupted {
        /// Simulated time reached (the last completed internal step), s.
        t: f64,
    },
    /// A relative tolerance outside what double precision can deliver, or not a tolerance.
    #[error(
        "rtol {rtol:e} is outside [1e-13, 1): below 1e-13 double precision (unit round-off \
         1.1e-16) cannot deliver it, since the residual of a step carries round-off of about \
         1e-15 of its terms"
    )]
    Tolerance {
        /// The refused relative tolerance.
        rtol: f64,
    },
    /// The sparse linear solver could not be set up (its symbolic analysis failed).
    #[error("the sparse linear solver could not be set up: {message}")]
    LinearSolver {
        /// faer's message.
        message: String,
    },
    /// Writing results failed.
    #[error("writing results failed at t = {t} s: {source}")]
    Output {
        /// Simulated time, s.
        t: f64,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// A rigid motion given at once to a set of bodies ([`Simulation::move_rigidly`]): every
/// point `x` of them goes to `about + translation + rotation (x − about)`, and every velocity
/// `w` at it to `rotation w + velocity + angular_velocity × (x' − about − translation)`,
/// `x'` the moved point; angular velocities `ω` become `rotation ω + angular_velocity`.
/// Their motion relative to one another is kept: what a body carried by the others (an
/// engine block carrying its crank train) does when its own state is changed. Global axes,
/// SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMove {
    /// The point the rotation is about, m.
    pub about: Vec3,
    /// The rotation.
    pub rotation: Rot3,
    /// The displacement of `about`, m.
    pub translation: Vec3,
    /// The velocity added at the moved `about`, m/s.
    pub velocity: Vec3,
    /// The angular velocity added, rad/s.
    pub angular_velocity: Vec3,
}

/// Largest growth of a constraint's residual, relative to the model's length scale
/// (velocity residuals relative to the largest speed), a [`Simulation::move_rigidly`] may
/// make; a larger one means a moved body is jointed to one that was not moved (1e-9 m on a
/// 1 m model: far below any position tolerance).
pub const RIGID_MOVE_RESIDUAL: f64 = 1e-9;

/// Per constraint of `dae`'s model at `(t, y)`: the 2-norms of its position residual `Φ`
/// and of its velocity residual `Φ_q u + Φ_t` times the length scale over `speed` (m).
fn constraint_residuals(dae: &mut Dae, t: f64, y: &[f64], speed: f64) -> Vec<(f64, f64)> {
    let l = dae.layout();
    dae.update_kinematics(y);
    dae.update_constraints(t, false);
    let mut rates = dae.ws.phi_t.clone();
    dae.for_each_jacobian_entry(|row, b, col, v| rates[row] += v * y[l.u(b).start + col]);
    let model = dae.model();
    let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    (0..model.constraints().len())
        .map(|c| {
            let rows = model.constraint_rows(c);
            (
                norm(&dae.ws.phi[rows.clone()]),
                norm(&rates[rows]) / speed * model.length_scale(),
            )
        })
        .collect()
}

/// Kinematic state of one body.
#[derive(Debug, Clone, Copy)]
pub struct BodyState {
    /// Centre of mass, global, m.
    pub position: Vec3,
    /// Orientation, body to global.
    pub orientation: Rot3,
    /// Velocity of the centre of mass, global, m/s.
    pub velocity: Vec3,
    /// Angular velocity, global, rad/s.
    pub angular_velocity: Vec3,
    /// Angular velocity, body frame, rad/s.
    pub angular_velocity_body: Vec3,
}

/// Force and torque of a constraint on the body of its first marker (I), global frame; the
/// torque is about the origin of marker I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force: Vec3,
    /// Torque, N m.
    pub torque: Vec3,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Time reached, s.
    pub t_end: f64,
    /// IDA's counters (summed over restarts).
    pub statistics: Statistics,
    /// Re-basings done.
    pub rebasings: usize,
    /// Largest `|Φ|` seen at the outputs.
    pub max_constraint_violation: f64,
    /// Wall time of the integration, s.
    pub wall_time_s: f64,
}

/// A model being integrated.
pub struct Simulation<'m> {
    ida: Ida<Dae<'m>>,
    rebasings: usize,
    /// Statistics of IDA runs before the last restart.
    previous: Statistics,
    scratch: (Vec<f64>, Vec<f64>),
    /// The state at the current time with the multipliers recomputed from the index-1
    /// system (see [`Simulation::advance_to`]), when `output_fresh`; what the outputs that
    /// need multipliers read.
    output: Vec<f64>,
    /// The derivatives of the output state: the accelerations of the index-1 system at the
    /// output's positions and velocities (IDA's interpolated `y'` if that solve fails).
    output_yp: Vec<f64>,
    /// Whether `output` is the current time's (it is recomputed on demand: most outputs
    /// need only positions and velocities).
    output_fresh: bool,
    /// Whether to escape the order-1 lock, the (steps, error-test failures) at the start of
    /// the window being watched, the step cap in force (s) and the caps and restarts so far.
    lock_watch: bool,
    lock_mark: (u64, u64),
    lock_cap: Option<f64>,
    lock_caps: usize,
    lock_restarts: usize,
    /// The largest step size of the options, s (0: unlimited), restored when a cap is lifted.
    max_step: f64,
    /// The first step from the initial accelerations (see `second_order_initial_step`), set
    /// at the first output time, capped like IDA's own at 0.001 of the way to it.
    pending_init_step: Option<f64>,
    /// The tolerances in force and the per-body rotation scaling of their vector.
    tolerances: Tolerances,
    rotation_tolerance: RotationTolerance,
    /// The consistent initial state `(y, y')` the tolerances were derived from (`None`:
    /// explicit tolerances), for [`Simulation::set_rtol`].
    derived_from: Option<(Vec<f64>, Vec<f64>)>,
}

impl<'m> Simulation<'m> {
    /// Assemble a consistent initial state and set up IDA.
    pub fn new(model: &'m Model, options: &SimulationOptions) -> Result<Self, SimulationError> {
        let t0 = options.t_start;
        let rtol = options.tolerances.map_or(options.rtol, |t| t.rtol);
        if !(MIN_RTOL..1.0).contains(&rtol) {
            return Err(SimulationError::Tolerance { rtol });
        }
        let mut dae = Dae::new(model, options.rebase_threshold);
        let (y, yp) = dae
            .consistent_initial_state(t0)
            .map_err(|source| SimulationError::Assembly { t: t0, source })?;
        let tol = options
            .tolerances
            .unwrap_or_else(|| Tolerances::for_state(model, &y, &yp, options.rtol));
        let atol = tol.vector(&dae, options.rotation_tolerance);
        let pending_init_step = match options.init_step {
            Some(_) => None,
            None if tol.rtol < SECOND_ORDER_FIRST_STEP_RTOL => {
                second_order_initial_step(dae.layout(), &y, &yp, &atol, tol.rtol)
            }
            None => None,
        };
        let ida_options = IdaOptions {
            rtol: tol.rtol,
            atol,
            max_step: options.max_step,
            init_step: options.init_step,
            max_order: options.max_order,
            max_nonlinear_iterations: options.max_nonlinear_iterations,
            max_num_steps: Some(options.max_steps_per_output),
            suppress_algebraic_error_test: true,
            stop_time: None,
            magnitude_cap: dae.layout().angle_caps(),
            watch_newton: options.watch_newton,
            newton_rate_floor: Some(options.newton_rate_floor),
        };
        if options.linear_solver == LinearSolver::Sparse {
            dae.use_sparse_solver()
                .map_err(|message| SimulationError::LinearSolver { message })?;
        }
        let id = dae.layout().differential();
        let ida = Ida::new(dae, t0, &y, &yp, &id, &ida_options)
            .map_err(|source| SimulationError::Integration { t: t0, source })?;
        let n = y.len();
        Ok(Simulation {
            ida,
            rebasings: 0,
            previous: Statistics::default(),
            scratch: (vec![0.0; n], vec![0.0; n]),
            output: y.clone(),
            output_yp: yp.clone(),
            output_fresh: true,
            // At a largest order of 1 a restart could not raise it.
            lock_watch: options.escape_order_one_lock && options.max_order != Some(1),
            lock_mark: (0, 0),
            lock_cap: None,
            lock_caps: 0,
            lock_restarts: 0,
            max_step: options.max_step.unwrap_or(0.0),
            pending_init_step,
            tolerances: tol,
            rotation_tolerance: options.rotation_tolerance,
            derived_from: options.tolerances.is_none().then_some((y, yp)),
        })
    }

    /// The tolerances in force.
    pub fn tolerances(&self) -> Tolerances {
        self.tolerances
    }

    /// Change the tolerances from the next internal step on, without restarting IDA (see
    /// [`Ida::set_tolerances`]): its order, step and history carry on, and after a
    /// tightening its next steps fail their error test and shorten until the error is within
    /// the new tolerance. The per-body rotation scaling of the options applies. For a run
    /// whose early part needs less accuracy than the rest, such as a transient that is
    /// discarded (measured on the mounted six-cylinder engine, docs/engine-mounts.md).
    pub fn set_tolerances(&mut self, tol: Tolerances) -> Result<(), SimulationError> {
        if !(MIN_RTOL..1.0).contains(&tol.rtol) {
            return Err(SimulationError::Tolerance { rtol: tol.rtol });
        }
        let atol = tol.vector(self.ida.problem(), self.rotation_tolerance);
        self.ida.set_tolerances(tol.rtol, &atol).map_err(|source| {
            SimulationError::Integration {
                t: self.ida.t(),
                source,
            }
        })?;
        self.tolerances = tol;
        Ok(())
    }

    /// Change the relative tolerance from the next internal step on
    /// ([`Simulation::set_tolerances`]): with derived tolerances, to those
    /// [`SimulationOptions::rtol`] `= rtol` would have given ([`Tolerances::for_state`] at
    /// the initial state), so a run can start loose and end exactly as tight as one run at
    /// `rtol` throughout; with explicit ones, only their `rtol`.
    pub fn set_rtol(&mut self, rtol: f64) -> Result<(), SimulationError> {
        if !(MIN_RTOL..1.0).contains(&rtol) {
            return Err(SimulationError::Tolerance { rtol });
        }
        let tol = match &self.derived_from {
            Some((y, yp)) => Tolerances::for_state(self.model(), y, yp, rtol),
            None => Tolerances {
                rtol,
                ..self.tolerances
            },
        };
        self.set_tolerances(tol)
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.ida.problem().model()
    }

    /// Current time, s.
    pub fn t(&self) -> f64 {
        self.ida.t()
    }

    /// The state vector at the current time (see [`crate::layout`]), with the multipliers
    /// taken from the index-1 system (see [`Simulation::advance_to`]).
    pub fn y(&mut self) -> &[f64] {
        self.ensure_output();
        &self.output
    }

    /// The current state as an operating point for [`crate::linear::modes`] (the state of a
    /// run at its current time).
    pub fn operating_point(&mut self) -> crate::linear::OperatingPoint {
        self.ensure_output();
        crate::linear::OperatingPoint {
            t: self.ida.t(),
            y: self.output.clone(),
            reference: self.ida.problem().reference.clone(),
        }
    }

    /// Times the sparse solver grew the iteration matrix's pattern by entries that became
    /// nonzero during the run (see [`crate::jacobian`]); 0 with the dense solver.
    pub fn pattern_growths(&self) -> usize {
        self.ida.problem().pattern_growths()
    }

    /// Poll `flag` at every residual evaluation: once it is non-zero (a signal handler stores
    /// the signal's number there), [`Simulation::advance_to`] stops within one residual
    /// evaluation with [`SimulationError::Interrupted`], at the last completed internal step,
    /// however long its output interval.
    pub fn set_interrupt(&mut self, flag: std::sync::Arc<std::sync::atomic::AtomicUsize>) {
        self.ida.problem_mut().interrupt = Some(flag);
    }

    /// Re-basings done so far.
    pub fn rebasings(&self) -> usize {
        self.rebasings
    }

    /// IDA's counters, summed over restarts.
    pub fn statistics(&self) -> Statistics {
        let s = self.ida.statistics();
        let p = self.previous;
        Statistics {
            steps: s.steps + p.steps,
            residual_evals: s.residual_evals + p.residual_evals,
            jacobian_evals: s.jacobian_evals + p.jacobian_evals,
            linear_residual_evals: s.linear_residual_evals + p.linear_residual_evals,
            newton_iterations: s.newton_iterations + p.newton_iterations,
            newton_failures: s.newton_failures + p.newton_failures,
            newton_early_restarts: s.newton_early_restarts + p.newton_early_restarts,
            error_test_failures: s.error_test_failures + p.error_test_failures,
            linear_setups: s.linear_setups + p.linear_setups,
            linear_solves: s.linear_solves + p.linear_solves,
            ..s
        }
    }

    /// Integrate to `t_out`, re-basing bodies as their roots fire. A `t_out` not after the
    /// current time does nothing.
    ///
    /// IDA returns the state at `t_out` interpolated from its last steps. The differential
    /// unknowns are error-controlled there; the multipliers are not (they are outside the
    /// error test, and a motion that BDF integrates exactly, such as constant angular
    /// acceleration, lets the steps grow far beyond the period of a rotating reaction). So the
    /// outputs take `λ` from the index-1 system at the interpolated positions and velocities.
    pub fn advance_to(&mut self, t_out: f64) -> Result<(), SimulationError> {
        if t_out <= self.ida.t() {
            return Ok(());
        }
        // Whatever happens below, IDA's state moves on (even when a step fails).
        self.output_fresh = false;
        let first_step = self.pending_init_step.take();
        if let Some(h) = first_step {
            let h = h.min(1e-3 * (t_out - self.ida.t()));
            self.ida
                .set_init_step(h)
                .map_err(|source| SimulationError::Integration {
                    t: self.ida.t(),
                    source,
                })?;
        }
        loop {
            let outcome = match self.ida.solve(t_out) {
                Ok(outcome) => outcome,
                Err(source) => return Err(self.integration_error(source)),
            };
            if first_step.is_some() && self.ida.statistics().steps > 0 {
                // Later restarts (re-basing) let IDA estimate their first step again.
                self.ida
                    .set_init_step(0.0)
                    .map_err(|source| SimulationError::Integration {
                        t: self.ida.t(),
                        source,
                    })?;
            }
            match outcome {
                StepOutcome::Reached { .. } | StepOutcome::StopTime { .. } => break,
                StepOutcome::Root { t } => self.rebase(t)?,
            }
        }
        self.output_fresh = false;
        if self.lock_watch {
            self.watch_order_one_lock()?;
        }
        Ok(())
    }

    /// The error of a failed integration: [`SimulationError::SingularPosition`] when rows of
    /// `Φ_q` are nearly dependent at the state IDA reached, else
    /// [`SimulationError::Integration`].
    fn integration_error(&mut self, source: IdaError) -> SimulationError {
        let t = self.ida.t();
        if let IdaError::ResidualFailed { message, .. } = &source
            && message == crate::dae::INTERRUPTED
        {
            return SimulationError::Interrupted { t };
        }
        let y = self.ida.y().to_vec();
        let dae = self.ida.problem_mut();
        dae.update_kinematics(&y);
        dae.update_constraints(t, false);
        let equations = dae.nearly_dependent_equations(NEAR_RANK_LOSS);
        if equations.is_empty() {
            SimulationError::Integration { t, source }
        } else {
            SimulationError::SingularPosition {
                t,
                equations,
                source,
            }
        }
    }

    /// The escape from the order-1 lock, at an output time (see
    /// [`Simulation::order_one_restarts`]): cap the step of a locked run; lift the cap at the
    /// end of the next window, and restart IDA if that window still ended at order 1.
    fn watch_order_one_lock(&mut self) -> Result<(), SimulationError> {
        let Some((locked, last_order)) = self.completed_lock_window() else {
            return Ok(());
        };
        match self.lock_cap {
            None if locked => {
                // The last successful step, at which order 1 passes its test, rounded down to
                // a power of two: IDA limits a growing step to `h (1/(h hmax⁻¹))`, which for
                // an arbitrary cap can alternate by one unit in the last place from step to
                // step, and every change of step resets the count of equal steps that a
                // higher order needs (measured: 16 of 91 caps at rtol 1e-5 did so).
                let last = self.ida.statistics().last_step;
                let mut h = f64::from_bits(last.to_bits() & 0xFFF0_0000_0000_0000);
                if self.max_step > 0.0 {
                    h = h.min(self.max_step);
                }
                if !(h.is_finite() && h > 0.0) {
                    return Ok(());
                }
                self.set_max_step(h)?;
                self.lock_cap = Some(h);
                self.lock_caps += 1;
            }
            None => {}
            Some(_) => {
                self.set_max_step(self.max_step)?;
                self.lock_cap = None;
                if last_order == 1 {
                    match self.restart(self.ida.t()) {
                        Ok(()) => self.lock_restarts += 1,
                        // No consistent state to restart from (IDA is untouched): carry on
                        // locked rather than stop.
                        Err(SimulationError::Assembly { .. }) => {}
                        Err(e) => return Err(e),
                    }
                }
            }
        }
        Ok(())
    }

    /// IDA's largest step size, s (0: unlimited).
    fn set_max_step(&mut self, h: f64) -> Result<(), SimulationError> {
        self.ida
            .set_max_step(h)
            .map_err(|source| SimulationError::Integration {
                t: self.ida.t(),
                source,
            })
    }

    /// When the window of at least [`LOCK_WINDOW_STEPS`] steps since the last one (checked at
    /// output times) is complete: whether it was the order-1 lock, and the order of its last
    /// step. Starts the next window.
    fn completed_lock_window(&mut self) -> Option<(bool, i32)> {
        let s = self.statistics();
        let (steps, failures) = self.lock_mark;
        let window = s.steps.saturating_sub(steps);
        if window < LOCK_WINDOW_STEPS {
            return None;
        }
        self.lock_mark = (s.steps, s.error_test_failures);
        let failed = s.error_test_failures.saturating_sub(failures);
        let locked = s.last_order == 1 && failed as f64 >= LOCK_FAILURE_FRACTION * window as f64;
        Some((locked, s.last_order))
    }

    /// Restarts IDA caught in the order-1 lock so far (see
    /// [`SimulationOptions::escape_order_one_lock`]).
    ///
    /// The lock: IDA at order 1, every step failing its error test once. A success at `h`
    /// with a small error makes IDA double the step, the error at `2h` is many times more
    /// than order 1 predicts (a stiff, lightly damped mode that steps this small resolve),
    /// the step fails and is halved. The step size never stays the same for the three steps
    /// IDA needs before it considers a higher order, and the state is absorbing. Measured on the seed
    /// engine run up from rest (`flywheel-whirl`): at rtol 3e-6 it locked at t ≈ 0.13 s
    /// (about 220 rad/s), ran at h ≈ 1.6e-5 s to the end and took 130 787 steps (36 s) for a
    /// fluctuation of ±74.7 rpm (converged ±81.9). The crankpins' and a conrod's vertical
    /// velocities led the failures.
    ///
    /// The escape, checked at output times over windows of [`LOCK_WINDOW_STEPS`] or more
    /// steps (and only when the largest order allowed is above 1):
    /// 1. A window whose error-test failures reach [`LOCK_FAILURE_FRACTION`] of its steps,
    ///    its last step at order 1, is the lock: IDA's step is capped at its last successful
    ///    one, rounded down to a power of two ([`Simulation::order_one_caps`]). After the
    ///    doubled step already chosen has failed once more, IDA's wish to double is refused,
    ///    the step can stay the same for the three steps a higher order needs, and IDA may
    ///    raise the order.
    /// 2. At the end of the next window the cap is lifted (the options' largest step is
    ///    restored). If that window still ended at order 1, IDA is also restarted at the
    ///    output time from the output state (the multipliers re-solved, as after a
    ///    re-basing): its start-up raises the order and doubles the step until a step fails,
    ///    past the mode.
    ///
    /// Measured, `flywheel-whirl --rtol R` (restarts alone, then caps first; converged
    /// fluctuation ±81.9 rpm): at 3e-6 1.50 s and ±81.1 rpm, then 1.37 s and ±83.2 rpm (3
    /// caps, no restart); at 4e-6 4.5 s, then 1.6 s (10 caps, 3 restarts); at 1e-5 16.5 s,
    /// then 5.4 s (95 caps, 24 restarts; the lock comes back again and again); with
    /// body-size tolerances at 1e-6 2.2 s, then 1.7 s. Runs that do not lock are never
    /// capped nor restarted.
    ///
    /// Those figures are with IDA's own Newton test (`newton_rate_floor` 0). The default test
    /// ([`crate::ida::NEWTON_RATE_FLOOR`]) does not accept unconverged first corrections, and
    /// the lock is much rarer with it: `flywheel-whirl` at rtol 3e-6, 4e-6 and 1e-5 is never
    /// capped (1.21, 1.18 and 1.07 s, ±81.8, ±82.0 and ±87.6 rpm); at 6e-6 3 caps and no
    /// restart (1.26 s); with body-size tolerances at 1e-6 still 7 caps and 4 restarts
    /// (1.73 s). So the escape stays.
    pub fn order_one_restarts(&self) -> usize {
        self.lock_restarts
    }

    /// Step caps out of the order-1 lock so far (see [`Simulation::order_one_restarts`]).
    pub fn order_one_caps(&self) -> usize {
        self.lock_caps
    }

    /// Restart IDA at `t` from its state there, with the multipliers re-solved.
    fn restart(&mut self, t: f64) -> Result<(), SimulationError> {
        let (y, yp) = &mut self.scratch;
        y.copy_from_slice(self.ida.y());
        yp.copy_from_slice(self.ida.yp());
        self.reinit_from_scratch(t)
    }

    /// Re-solve the multipliers and accelerations of the state in `scratch` and restart IDA
    /// from it at `t`.
    fn reinit_from_scratch(&mut self, t: f64) -> Result<(), SimulationError> {
        let (y, yp) = &mut self.scratch;
        self.ida
            .problem_mut()
            .solve_accelerations(t, y, yp)
            .map_err(|source| SimulationError::Assembly { t, source })?;
        // IDAReInit zeroes IDA's counters: keep the running totals (only once it succeeded).
        let totals = self.statistics();
        let (y, yp) = &self.scratch;
        self.ida
            .reinit(t, y, yp)
            .map_err(|source| SimulationError::Integration { t, source })?;
        self.previous = totals;
        Ok(())
    }

    /// Recompute the multipliers of the output state if they are not the current time's.
    fn ensure_output(&mut self) {
        if !self.output_fresh {
            self.refresh_output();
            self.output_fresh = true;
        }
    }

    fn refresh_output(&mut self) {
        let t = self.ida.t();
        let (y, yp) = &mut self.scratch;
        y.copy_from_slice(self.ida.y());
        yp.copy_from_slice(self.ida.yp());
        match self.ida.problem_mut().solve_accelerations(t, y, yp) {
            Ok(()) => {
                self.output.copy_from_slice(y);
                self.output_yp.copy_from_slice(yp);
            }
            Err(_) => {
                self.output.copy_from_slice(self.ida.y());
                self.output_yp.copy_from_slice(self.ida.yp());
            }
        }
    }

    /// Move `bodies` at the current time as one rigid whole by `motion` ([`RigidMove`]), and
    /// restart IDA from there: their multipliers and accelerations re-solved (at order 1,
    /// as after an event). Every constraint must hold after the move to
    /// [`RIGID_MOVE_RESIDUAL`] of the length scale as well as before it (its residual may grow
    /// by no more: IDA meets the constraints to its Newton tolerance only), which is the case
    /// when the moved bodies are jointed only to one another (forces, such as bushings to
    /// ground, may join them to anything), in position and in velocity (`Φ_q u + Φ_t`, as a
    /// fraction of the largest speed times the length scale); otherwise nothing changes and
    /// the error names the constraint. A shooting method's
    /// correction of a mounted engine's block (`engine_models::mounted::run`) is one use.
    pub fn move_rigidly(
        &mut self,
        bodies: &[BodyId],
        motion: &RigidMove,
    ) -> Result<(), SimulationError> {
        let t = self.ida.t();
        let n_bodies = self.ida.problem().layout().n_bodies;
        let finite = [
            motion.about,
            motion.translation,
            motion.velocity,
            motion.angular_velocity,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && motion.rotation.matrix().iter().all(|x| x.is_finite());
        let mut seen = vec![false; n_bodies];
        for id in bodies {
            if id.0 >= n_bodies || std::mem::replace(&mut seen[id.0], true) {
                return Err(SimulationError::IllegalMove {
                    t,
                    message: format!(
                        "body {} is not one of the model's {n_bodies} or is listed twice",
                        id.0
                    ),
                });
            }
        }
        if !finite {
            return Err(SimulationError::IllegalMove {
                t,
                message: format!("the motion is not finite ({motion:?})"),
            });
        }
        let (y, yp) = &mut self.scratch;
        y.copy_from_slice(self.ida.y());
        yp.copy_from_slice(self.ida.yp());
        let dae = self.ida.problem_mut();
        let l = dae.layout();
        let rot = motion.rotation.matrix();
        let centre = motion.about + motion.translation;
        let references: Vec<Mat3> = (0..l.n_bodies).map(|b| *dae.reference(b)).collect();
        // Each constraint's position and velocity residuals (2-norms, the latter scaled to
        // a length by the largest speed, `|v|` or `|ω| L` of any body) before the move: IDA
        // meets the constraints to its Newton tolerance only, and a rigid move keeps these
        // norms.
        let length = dae.model().length_scale();
        let speed = (0..l.n_bodies).fold(1.0f64, |s, b| {
            let k = BodyKin::new(&references[b], &y[l.q(b)], &y[l.u(b)][..3], &y[l.u(b)][3..]);
            s.max(k.v.norm()).max(k.omega_body.norm() * length)
        });
        let before = constraint_residuals(dae, t, y, speed);
        for id in bodies {
            let b = id.0;
            let k = BodyKin::new(&references[b], &y[l.q(b)], &y[l.u(b)][..3], &y[l.u(b)][3..]);
            let r = centre + rot * (k.r - motion.about);
            let a = rot * k.a;
            let v = rot * k.v + motion.velocity + motion.angular_velocity.cross(&(r - centre));
            let omega = rot * k.omega() + motion.angular_velocity;
            dae.set_body_motion(b, y, r, a, v, a.transpose() * omega);
        }
        let after = constraint_residuals(dae, t, y, speed);
        let model = dae.model();
        let limit = RIGID_MOVE_RESIDUAL * model.length_scale();
        let broken = before
            .iter()
            .zip(&after)
            .enumerate()
            .find(|(_, (b, a))| !(a.0 - b.0 <= limit && a.1 - b.1 <= limit))
            .map(|(c, (b, a))| (c, (a.0 - b.0).max(a.1 - b.1)));
        if let Some((c, residual)) = broken {
            let constraint = model.constraints()[c].name().to_owned();
            dae.set_references(&references);
            return Err(SimulationError::BrokenConstraint {
                t,
                constraint,
                residual,
            });
        }
        let restarted = self.reinit_from_scratch(t);
        if restarted.is_err() {
            // IDA's state is the one before the move: so must the angles' references be.
            self.ida.problem_mut().set_references(&references);
        }
        restarted?;
        self.output_fresh = false;
        self.ensure_output();
        Ok(())
    }

    fn rebase(&mut self, t: f64) -> Result<(), SimulationError> {
        let (y, yp) = &mut self.scratch;
        y.copy_from_slice(self.ida.y());
        yp.copy_from_slice(self.ida.yp());
        let dae = self.ida.problem_mut();
        let l = dae.layout();
        let limit = dae.rebase_threshold * 1.001;
        for b in 0..l.n_bodies {
            if y[l.q(b).start + 4].sin().abs() <= limit {
                dae.rebase(b, y);
                self.rebasings += 1;
            }
        }
        self.reinit_from_scratch(t)
    }

    fn body_kin(&self, b: usize) -> BodyKin {
        let dae = self.ida.problem();
        let l = dae.layout();
        // Positions and velocities are IDA's (the output state differs in multipliers only).
        let y = self.ida.y();
        BodyKin::new(
            dae.reference(b),
            &y[l.q(b)],
            &y[l.u(b)][..3],
            &y[l.u(b)][3..],
        )
    }

    /// Position, orientation and velocities of body `id`.
    pub fn body(&self, id: BodyId) -> BodyState {
        let k = self.body_kin(id.0);
        BodyState {
            position: k.r,
            orientation: Rot3::from_matrix_unchecked(k.a),
            velocity: k.v,
            angular_velocity: k.omega(),
            angular_velocity_body: k.omega_body,
        }
    }

    /// Acceleration of the centre of mass (global, m/s²) and angular acceleration (global,
    /// rad/s²) of body `id` at the current time, from the index-1 system at the output state:
    /// `v'`, and `α = A (B ë + Ḃ ė)` (the body-frame `ω'` rotated to global; the term
    /// `A ω̃' ω'` of `d(A ω')/dt` vanishes).
    pub fn body_acceleration(&mut self, id: BodyId) -> (Vec3, Vec3) {
        self.ensure_output();
        self.body_acceleration_current(id.0)
    }

    fn body_acceleration_current(&self, b: usize) -> (Vec3, Vec3) {
        let l = self.ida.problem().layout();
        let a = &self.output_yp[l.u(b)];
        let k = self.body_kin(b);
        let e_dd = Vec3::new(a[3], a[4], a[5]);
        (
            Vec3::new(a[0], a[1], a[2]),
            k.a * (k.b * e_dd + k.b_dot_e_dot),
        )
    }

    /// Total kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        let model = self.model();
        (0..model.bodies().len())
            .map(|b| {
                let k = self.body_kin(b);
                let body = &model.bodies()[b];
                0.5 * body.mass * k.v.norm_squared()
                    + 0.5 * k.omega_body.dot(&(body.inertia * k.omega_body))
            })
            .sum()
    }

    /// Potential energy of gravity, `−Σ m g·r`, J.
    pub fn potential_energy(&self) -> f64 {
        let model = self.model();
        let g = model.gravity();
        (0..model.bodies().len())
            .map(|b| -model.bodies()[b].mass * g.dot(&self.body_kin(b).r))
            .sum()
    }

    /// Total angular momentum about the global origin, N m s.
    pub fn angular_momentum(&self) -> Vec3 {
        let model = self.model();
        (0..model.bodies().len())
            .map(|b| {
                let k = self.body_kin(b);
                let body = &model.bodies()[b];
                k.r.cross(&(body.mass * k.v)) + k.a * (body.inertia * k.omega_body)
            })
            .sum()
    }

    /// Largest `|Φ|` over all constraint equations at the current state.
    pub fn constraint_violation(&mut self) -> f64 {
        self.ensure_output();
        let t = self.ida.t();
        let y = &self.output;
        let dae = self.ida.problem_mut();
        dae.update_kinematics(y);
        dae.update_constraints(t, false);
        dae.ws.phi.iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    /// Reaction wrench of constraint `c` on the body of its first marker I (ground if I is a
    /// ground marker; the body of J receives the opposite force), global components, the
    /// torque about I's origin (see [`Wrench`]): the channels `NAME.fx .. NAME.tz`.
    pub fn reaction(&mut self, c: usize) -> Wrench {
        self.constraint_violation();
        self.reaction_current(c)
    }

    /// [`Simulation::reaction`] of each constraint of `cs`, in that order, with the
    /// kinematics and constraints updated once for all of them.
    pub fn reactions(&mut self, cs: &[usize]) -> Vec<Wrench> {
        self.constraint_violation();
        cs.iter().map(|&c| self.reaction_current(c)).collect()
    }

    /// [`Simulation::reaction`] with the workspace already at the output state.
    fn reaction_current(&self, c: usize) -> Wrench {
        let y = &self.output;
        let dae = self.ida.problem();
        let model = dae.model();
        let l = dae.layout();
        let rows = model.constraint_rows(c);
        let lambda = &y[l.lambda()][rows.clone()];
        let markers = model.constraints()[c].markers();
        let marker_i = markers[0];
        let body_i = model.markers()[marker_i.0].body;
        // The body whose generalized constraint force we read: I's, or else J's.
        let (target, sign) = match body_i {
            BodyRef::Body(b) => (b.0, 1.0),
            BodyRef::Ground => match model.markers()[markers[1].0].body {
                BodyRef::Body(b) => (b.0, -1.0),
                BodyRef::Ground => unreachable!("validated: not all markers on ground"),
            },
        };
        let mut g = [0.0; 6];
        dae.for_each_constraint_entry(c, |row, b, col, v| {
            if b == target {
                g[col] -= v * lambda[row - rows.start];
            }
        });
        let k = &dae.ws.bodies[target];
        let force = Vec3::new(g[0], g[1], g[2]);
        let q_e = Vec3::new(g[3], g[4], g[5]);
        let b_inv_t = k.b.transpose().try_inverse().unwrap_or_else(Mat3::zeros);
        let torque_cm = k.a * (b_inv_t * q_e);
        let kin = Kinematics::new(self.ida.t(), model, &dae.ws.bodies, &dae.ws.ground);
        let p_i = kin.marker(marker_i).origin();
        if sign > 0.0 {
            Wrench {
                force,
                torque: torque_cm - (p_i - k.r).cross(&force),
            }
        } else {
            Wrench {
                force: -force,
                torque: -(torque_cm + (k.r - p_i).cross(&force)),
            }
        }
    }

    /// The reaction of constraint `c` as [`Simulation::reaction`], with components in the
    /// frame of its marker I (a bearing load in the bearing's own axes): the channels
    /// `NAME.lfx .. NAME.ltz`.
    pub fn reaction_in_marker_frame(&mut self, c: usize) -> Wrench {
        self.constraint_violation();
        self.reaction_in_marker_frame_current(c)
    }

    fn reaction_in_marker_frame_current(&self, c: usize) -> Wrench {
        self.in_marker_frame(c, &self.reaction_current(c))
    }

    /// `w` (global components) in the axes of marker I of constraint `c` at the output state.
    fn in_marker_frame(&self, c: usize, w: &Wrench) -> Wrench {
        let dae = self.ida.problem();
        let model = dae.model();
        let kin = Kinematics::new(self.ida.t(), model, &dae.ws.bodies, &dae.ws.ground);
        let m = kin.marker(model.constraints()[c].markers()[0]);
        let axes_t = (m.body.a * m.axes_body).transpose();
        Wrench {
            force: axes_t * w.force,
            torque: axes_t * w.torque,
        }
    }

    /// Names of the result channels: `time`; per body `x y z psi theta phi vx vy vz wx wy wz
    /// ax ay az alphax alphay alphaz` (3-1-3 angles of the orientation, rad; angular velocity
    /// global, rad/s; acceleration of the centre of mass and angular acceleration, global,
    /// m/s² and rad/s², see [`Simulation::body_acceleration`]); per constraint
    /// `fx fy fz tx ty tz`: the force (N) and torque (N m, about the origin of marker I) the
    /// constraint exerts on the body of its marker I (ground included), in global axes, and
    /// `lfx lfy lfz ltx lty ltz`: the same wrench in the axes of marker I at that time; then
    /// each constraint's read-outs ([`crate::constraint::Constraint::channel_names`]); then
    /// each force element's own channels ([`crate::force::ForceElement::channel_names`]).
    pub fn channel_names(&self) -> Vec<String> {
        self.model().channel_names()
    }

    /// Values of the channels at the current time, into `row`.
    pub fn channel_values(&mut self, row: &mut Vec<f64>) {
        row.clear();
        row.push(self.t());
        // Bring the workspace to the output state once for all accelerations, reactions and
        // element channels.
        self.constraint_violation();
        for b in 0..self.model().bodies().len() {
            let s = self.body(BodyId(b));
            let (e, _) = Euler313::from_rotation(&s.orientation);
            row.extend(s.position.iter());
            row.extend([e.psi, e.theta, e.phi]);
            row.extend(s.velocity.iter());
            row.extend(s.angular_velocity.iter());
            let (acc, alpha) = self.body_acceleration_current(b);
            row.extend(acc.iter());
            row.extend(alpha.iter());
        }
        for c in 0..self.model().constraints().len() {
            let w = self.reaction_current(c);
            let local = self.in_marker_frame(c, &w);
            row.extend(w.force.iter());
            row.extend(w.torque.iter());
            row.extend(local.force.iter());
            row.extend(local.torque.iter());
        }
        let t = self.ida.t();
        let dae = self.ida.problem();
        let kin = Kinematics::new(t, dae.model(), &dae.ws.bodies, &dae.ws.ground);
        for c in dae.model().constraints() {
            c.channel_values(&kin, row);
        }
        for f in dae.model().forces() {
            f.channel_values(&kin, row);
        }
    }

    /// Values of the force elements' channels at the current time, into `row` (named by
    /// [`Model::force_channel_names`]): the tail of [`Simulation::channel_values`], without
    /// the reactions and so without re-solving the multipliers.
    pub fn force_channel_values(&mut self, row: &mut Vec<f64>) {
        self.force_channels(None, row);
    }

    /// Values of the channels of force element `force` alone (an index into
    /// [`Model::forces`], channels named by its `channel_names`) at the current time, into
    /// `row`; empty for an index past the last element.
    pub fn force_element_channel_values(&mut self, force: usize, row: &mut Vec<f64>) {
        self.force_channels(Some(force), row);
    }

    fn force_channels(&mut self, only: Option<usize>, row: &mut Vec<f64>) {
        row.clear();
        let t = self.ida.t();
        let (y, _) = &mut self.scratch;
        y.copy_from_slice(self.ida.y());
        let dae = self.ida.problem_mut();
        match only {
            // One element reads only the bodies of its markers (as its Jacobian does).
            Some(k) => {
                if let Some(f) = dae.model().forces().get(k) {
                    dae.update_kinematics_of(y, f.markers());
                }
            }
            None => dae.update_kinematics(y),
        }
        let kin = Kinematics::new(t, dae.model(), &dae.ws.bodies, &dae.ws.ground);
        for (i, f) in dae.model().forces().iter().enumerate() {
            if only.is_none_or(|k| k == i) {
                f.channel_values(&kin, row);
            }
        }
    }

    /// Integrate to `t_end`, recording every `output_step` into `sink`. On failure the rows
    /// up to the last output time are in the sink, which is finished either way.
    pub fn run(
        &mut self,
        t_end: f64,
        output_step: f64,
        sink: &mut dyn ResultSink,
    ) -> Result<RunSummary, SimulationError> {
        let start = std::time::Instant::now();
        let out = |t: f64| move |source| SimulationError::Output { t, source };
        sink.begin(&self.channel_names()).map_err(out(self.t()))?;
        let mut row = Vec::new();
        let mut max_violation: f64 = 0.0;
        let t0 = self.t();
        let n = ((t_end - t0) / output_step - 1e-9).ceil().max(0.0) as usize;
        let mut result = Ok(());
        for i in 0..=n {
            if i > 0 {
                let t = (t0 + i as f64 * output_step).min(t_end);
                if let Err(e) = self.advance_to(t) {
                    result = Err(e);
                    break;
                }
            }
            self.channel_values(&mut row);
            max_violation = max_violation.max(self.constraint_violation());
            if let Err(e) = sink.record(&row) {
                result = Err(out(self.t())(e));
                break;
            }
        }
        let finished = sink.finish().map_err(out(self.t()));
        result?;
        finished?;
        Ok(RunSummary {
            t_end: self.t(),
            statistics: self.statistics(),
            rebasings: self.rebasings,
            max_constraint_violation: max_violation,
            wall_time_s: start.elapsed().as_secs_f64(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{Body, BodyRef};
    use crate::force::{Applied, Direction};
    use crate::math::{Frame, Mat3};
    use crate::model::ModelBuilder;

    /// A 2 kg body on a linear spring to the origin along x, natural frequency 1 Hz, started
    /// at x = 0.1 m with 0.3 m/s: its motion repeats after each second exactly.
    fn oscillator() -> crate::model::Model {
        let (m, w) = (2.0, 2.0 * std::f64::consts::PI);
        let k = m * w * w;
        let mut mb = ModelBuilder::new();
        let b = mb.add_body(
            Body::new("mass", m, Mat3::identity() * 0.01)
                .at(Vec3::new(0.1, 0.0, 0.0))
                .with_velocity(Vec3::new(0.3, 0.0, 0.0)),
        );
        let at = mb.add_marker("mass.cm", BodyRef::Body(b), Frame::at(Vec3::zeros()));
        mb.add_force(Applied::force(
            "spring",
            at,
            Direction::Global,
            move |_, kin| -k * kin.origin(),
        ));
        mb.build().unwrap()
    }

    /// Run at `first` to 1 s, then at `second` to 2.5 s: the steps taken after the switch,
    /// and the error over the period from 1.5 s (both ends outputs of the second
    /// tolerance), `|x(2.5) − x(1.5)| + |v(2.5) − v(1.5)|/ω`.
    fn switched(model: &crate::model::Model, first: f64, second: f64) -> (u64, f64) {
        let options = SimulationOptions {
            rtol: first,
            ..Default::default()
        };
        let mut sim = Simulation::new(model, &options).unwrap();
        sim.advance_to(1.0).unwrap();
        let steps = sim.statistics().steps;
        sim.set_rtol(second).unwrap();
        assert_eq!(sim.tolerances().rtol, second);
        sim.advance_to(1.5).unwrap();
        let (x1, v1) = (
            sim.body(BodyId(0)).position.x,
            sim.body(BodyId(0)).velocity.x,
        );
        sim.advance_to(2.5).unwrap();
        let (x2, v2) = (
            sim.body(BodyId(0)).position.x,
            sim.body(BodyId(0)).velocity.x,
        );
        let w = 2.0 * std::f64::consts::PI;
        (
            sim.statistics().steps - steps,
            (x2 - x1).abs() + (v2 - v1).abs() / w,
        )
    }

    /// A run switched from rtol 1e-4 to 1e-10 at 1 s runs the period from 1.5 s with the
    /// accuracy of a run at 1e-10 throughout (against the exact periodic motion) and a
    /// hundred times that of one left at 1e-4; switched the other way, it takes as few steps
    /// as the loose run and errs as much. "The accuracy of": within a factor of ten, in
    /// half to 1.25 times the steps. IDA keeps a step while it is within a factor of two of
    /// the one its error estimate asks for, so two runs at one tolerance can settle at
    /// steps up to twice apart, and at order 5 errors up to 2⁵ apart (measured: the
    /// switched run at order 5 with a step 1.47 times the other's, 421 steps against 581,
    /// 2.0e-9 against 4.5e-10; left at 1e-4, 2.0e-5). Derived tolerances are those
    /// of a run at the new rtol from the start.
    #[test]
    fn a_tolerance_switch_takes_effect_at_the_next_step() {
        let model = oscillator();
        let (tight_steps, tight_error) = switched(&model, 1e-10, 1e-10);
        let (loose_steps, loose_error) = switched(&model, 1e-4, 1e-4);
        let (up_steps, up_error) = switched(&model, 1e-4, 1e-10);
        let (down_steps, down_error) = switched(&model, 1e-10, 1e-4);
        eprintln!(
            "steps/error: tight {tight_steps} {tight_error:e}, loose {loose_steps} \
             {loose_error:e}, tightened {up_steps} {up_error:e}, loosened {down_steps} \
             {down_error:e}"
        );
        assert!(tight_error < 1e-8, "{tight_error:e}");
        assert!(
            up_error < 10.0 * tight_error,
            "{up_error:e} vs {tight_error:e}"
        );
        assert!(
            up_error * 100.0 < loose_error,
            "{up_error:e} vs {loose_error:e}"
        );
        assert!(
            (up_steps as f64) < 1.25 * tight_steps as f64
                && (up_steps as f64) > 0.5 * tight_steps as f64,
            "{up_steps} vs {tight_steps}"
        );
        assert!(
            (down_steps as f64) < 1.25 * loose_steps as f64,
            "{down_steps} vs {loose_steps}"
        );
        assert!(down_error > 100.0 * tight_error, "{down_error:e}");
        // Derived: the initial state's tolerances at the new rtol.
        let options = SimulationOptions {
            rtol: 1e-4,
            ..Default::default()
        };
        let mut sim = Simulation::new(&model, &options).unwrap();
        let at_start = Simulation::new(
            &model,
            &SimulationOptions {
                rtol: 1e-9,
                ..Default::default()
            },
        )
        .unwrap()
        .tolerances();
        sim.advance_to(0.3).unwrap();
        sim.set_rtol(1e-9).unwrap();
        assert_eq!(sim.tolerances(), at_start);
        assert!(matches!(
            sim.set_rtol(0.0),
            Err(SimulationError::Tolerance { .. })
        ));
        assert_eq!(sim.tolerances(), at_start);
    }
}
