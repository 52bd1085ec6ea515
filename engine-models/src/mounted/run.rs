//! Running the mounted engine: the fully coupled model (FCM, one multibody model) and the
//! one-way coupled model (OWCM: the crank train on a fixed block, its block reactions
//! recorded, then the mounted block alone driven by them), the mount forces, and the
//! energy balance of each.
//!
//! **Mount forces** are the forces the mounts transmit to the supporting structure (what the
//! seed's load cells read), global axes: the negative of each bushing's force on the block
//! ([`crate::block::mount_force_on_structure`]), static preload included.
//!
//! **Block reactions (OWCM).** On the fixed block, the loads of the crank train on the block
//! are the reactions of the main bearing and of every cylinder's translational joint
//! (constraint channels `NAME.fx .. NAME.tz`: on the block, whose marker is each joint's
//! marker I, the torque about I's origin) and the gas force's reaction on the head, `+F z` at
//! the piston; summed as one force and one moment about the reference point (the origin),
//! global axes. The dynamometer acts between the crank and ground and is no block load.
//! The OWCM block carries the whole engine's mass properties (Table 1, as the classical OWCM
//! does): the moving parts ride with the block, and their motion relative to it is already in
//! the recorded reactions. The reactions are applied at the reference point in the block's
//! axes (they turn with it), interpolated in time by a natural cubic spline through the
//! recorded samples.
//!
//! **Settling.** The mount modes are lightly damped (with the identified positions the fourth,
//! 13.9 Hz front lateral, at 0.8 % of critical: the optimized front mount has no lateral
//! damping), and the crank speed settles on the dynamometer with a time constant of 0.29 s,
//! so the start-up transient lasts seconds. The settling cycles ([`RunOptions::settle_cycles`],
//! default 7) reach the periodic state sooner in two parts; the analysis window that follows
//! is the physical model alone.
//! - The *damped settling* (the cycles before the last [`RunOptions::shooting_cycles`]: 4
//!   by default) takes the bulk of the transient out with two aids that act during it only:
//!   - a *settling damper* on the block: a force `−α m v` at its centre of mass and a torque
//!     `−α I ω` (mass-proportional damping, global axes, `m`, `I` the whole engine's,
//!     Table 1, in the FCM as in the OWCM; rate [`RunOptions::settling_damping`]);
//!   - a *settling dynamometer* on the crank: `−g_s (ω − ω_set)` about the crank axis,
//!     `g_s` [`RunOptions::settling_speed_gain`] times the dynamometer's gain (default
//!     [`SETTLING_SPEED_GAIN`]: the speed's time constant 29 ms instead of 0.29 s), in the
//!     FCM and on the OWCM's crank train;
//!
//!   both at full rate for the first quarter of the damped settling, falling to zero as a
//!   half cosine over the next half ([`settling_schedule`]), and zero for its last quarter.
//! - The *shooting cycles* ([`super::shooting`]): the state at the start of the first is
//!   recorded, and at the end of each (the last ends where the window starts) the block (in
//!   the FCM with the crank train it carries) is moved to the estimate of the periodic state
//!   from the cycle before, with the rigid engine's
//!   monodromy matrix; the size of each correction in mount force is reported
//!   ([`MountRun::shooting_corrections_n`]). The OWCM's block is shot the same way, with the
//!   crank angle of its crank train's run.
//!
//! Measured at 1200 rpm (docs/engine-mounts.md), against 60 cycles of the damper and the
//! settling dynamometer (and 40 of the damper alone, which agree with them to 0.06 %): the
//! default's analysed orders are within about 0.1 % of a channel's largest order (the 20
//! cycles of damper alone this replaces: 0.66 %), in 57 % of the steps.
//! With [`RunOptions::shooting_cycles`] 0 the settling is the damper's (and the
//! dynamometer's) over all the settling cycles.
//!
//! **Looser settling.** The first [`TIGHTEN_AT`] of the damped settling (to the middle of the
//! aids' fall) runs at [`RunOptions::settle_rtol`] (default [`SETTLE_RTOL`]), then at
//! [`RunOptions::rtol`] ([`mbd_core::Simulation::set_rtol`], no restart): what the looser
//! steps leave in the mount modes decays with the start-up transient while the damper is
//! still strong, and the shooting corrects what is left (measured, test
//! `the_looser_settling_leaves_the_settled_orders`: the analysed orders move by 0.09 %).
//! Outputs nothing reads are
//! visited every [`SETTLING_OUTPUT_DEG`] only (IDA's steps depend on its output times only
//! through its first step and the order-1 lock watch, which looks at outputs; measured, the
//! FCM's analysis window is unchanged to the digit).
//!
//! **Energy balance.** Over the analysis window `[t₀, t₁]`:
//! `residual = ΔE − (W_gas + W_load − D)`, with `E` = kinetic energy of every body + the
//! mounts' elastic energy (`½ k d² − f₀ d` per axis, `f₀` the preload), `W_gas = ∫ Σ f_k ·
//! (v_piston − v_block(piston)) dt` the gas forces' work on the pair piston-block, `W_load =
//! ∫ T ω dt` the dynamometer's, `D = ∫ Σ c v² dt` the mounts' dissipation; the integrals by
//! composite Simpson over the output grid (an even number of steps). The FCM's residual,
//! relative to `W_gas`, is at integration-error level (every force is in the balance). The
//! OWCM's: the crank train's `ΔE` and works on the fixed block, plus the block's `ΔE` and
//! its mounts' dissipation, against the same work in; the work the applied reactions do on
//! the moving block has no source in the crank train, so it is the residual
//! (`owcm_residual_relative`).

use super::block_loads::FixedBlockLoads;
use super::shooting::Shooting;
use super::{Calibration, Drive, MountedEngineSpec, MountedParts, OperatingPoint, Params, Variant};
use crate::block::{MountSpec, add_mounts};
use crate::mounts::modal::RigidEngine;
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::function::{CubicSpline, Extrapolation, ScalarFunction};
use mbd_core::math::{Frame, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use std::f64::consts::PI;
use std::sync::Arc;

/// How long and how finely to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Engine cycles (720°) run before the analysis window, to let the start-up transient
    /// of the mount modes decay.
    pub settle_cycles: usize,
    /// Engine cycles analysed.
    pub cycles: usize,
    /// Output points per cycle (even).
    pub points_per_cycle: usize,
    /// IDA's relative tolerance.
    pub rtol: f64,
    /// IDA's relative tolerance for the first [`TIGHTEN_AT`] of the damped settling cycles
    /// (module docs), then `rtol`; `rtol` (or any tighter value) for `rtol` throughout.
    pub settle_rtol: f64,
    /// The settling damper's full rate `α`, 1/s (module docs); 0 for none.
    pub settling_damping: f64,
    /// The settling dynamometer's gain as a multiple of the dynamometer's own (module docs),
    /// over the damped settling; 0 for none.
    pub settling_speed_gain: f64,
    /// The last settling cycles run as shooting iterations ([`super::shooting`]): the
    /// settling aids and the looser tolerance act over the cycles before them, and the block
    /// is moved to the fixed-point estimate at the end of each; 0 for none, otherwise fewer
    /// than `settle_cycles`.
    pub shooting_cycles: usize,
}

impl Default for RunOptions {
    /// 7 cycles to settle (0.7 s at 1200 rpm): 4 with the settling damper at
    /// [`SETTLING_DAMPING`] and the settling dynamometer at [`SETTLING_SPEED_GAIN`], then
    /// [`SHOOTING_CYCLES`] shooting; 4 analysed, 2° output, rtol 1e-8 (the FCM's energy
    /// residual is then about 1e-5 of the gas work; 1e-4 at rtol 1e-7). Without any aid the
    /// fourth mode's transient (time constant 1.4 s) leaves 4 % of a channel's largest order
    /// amplitude after 20 cycles and 0.9 % after 40; with the damper alone 0.6 % after 20;
    /// this default about 0.1 % (docs/engine-mounts.md, against 40 and 60 damped cycles).
    fn default() -> Self {
        RunOptions {
            settle_cycles: 7,
            cycles: 4,
            points_per_cycle: 360,
            rtol: 1e-8,
            settle_rtol: SETTLE_RTOL,
            settling_damping: SETTLING_DAMPING,
            settling_speed_gain: SETTLING_SPEED_GAIN,
            shooting_cycles: SHOOTING_CYCLES,
        }
    }
}

/// The default relative tolerance of the first part of the settling ([`TIGHTEN_AT`]).
pub const SETTLE_RTOL: f64 = 1e-6;

/// The fraction of the damped settling after which the tolerance is tightened from
/// [`RunOptions::settle_rtol`] to [`RunOptions::rtol`]: the middle of the settling aids'
/// fall, where they still have half their rate, so that what the looser steps left in the
/// mount modes decays as the rest of the start-up transient does.
pub const TIGHTEN_AT: f64 = 0.5;

/// The default settling damper's rate `α`, 1/s: `ζ = α / 2ω`, 0.2 at the fourth mount mode
/// (13.9 Hz, whose transient is the slowest), 0.5 at the first (5.7 Hz), 0.1 at the sixth.
pub const SETTLING_DAMPING: f64 = 35.0;

/// The default [`RunOptions::settling_speed_gain`]: the settling dynamometer adds nine
/// times the dynamometer's gain, so that the crank speed's time constant, `J/g` = 0.29 s
/// with the bundled engine's 2.9 kg m² and 10 N m s/rad, is 29 ms while it acts at full
/// rate.
pub const SETTLING_SPEED_GAIN: f64 = 9.0;

/// The default [`RunOptions::shooting_cycles`].
pub const SHOOTING_CYCLES: usize = 3;

/// The settling damper's share of its full rate at `t` for `settle` s of settling (module
/// docs): 1, then a half cosine down to 0 from `settle / 4` to `3 settle / 4`, then 0.
pub fn settling_schedule(t: f64, settle: f64) -> f64 {
    let (t1, t2) = (0.25 * settle, 0.75 * settle);
    if t <= t1 {
        1.0
    } else if t >= t2 {
        0.0
    } else {
        0.5 * (1.0 + (PI * (t - t1) / (t2 - t1)).cos())
    }
}

/// Add the settling damper (module docs) of rate `alpha` (1/s) to the body `block`, for a
/// mass `mass` (kg) and inertia `inertia` (kg m², body axes), active for `settle` s; nothing
/// when `alpha` or `settle` is zero.
fn add_settling_damper(
    mb: &mut ModelBuilder,
    block: BodyId,
    mass: f64,
    inertia: mbd_core::math::Mat3,
    alpha: f64,
    settle: f64,
) {
    if alpha <= 0.0 || settle <= 0.0 {
        return;
    }
    let at = mb.add_marker(
        "block.settling",
        BodyRef::Body(block),
        Frame::at(Vec3::zeros()),
    );
    mb.add_force(Applied::force(
        "settling_force",
        at,
        Direction::Global,
        move |t, kin| -alpha * settling_schedule(t, settle) * mass * kin.velocity(),
    ));
    mb.add_force(Applied::torque(
        "settling_torque",
        at,
        Direction::Global,
        move |t, kin| {
            let a = kin.body.a;
            let i_global = a * inertia * a.transpose();
            -alpha * settling_schedule(t, settle) * (i_global * kin.body.omega())
        },
    ));
}

/// Add the settling dynamometer (module docs) to the crank: a torque `−g_s s(t) (ω − ω_set)`
/// about global x, `g_s` N m s/rad, `s` the [`settling_schedule`] over `settle` s; nothing
/// when `gain` or `settle` is zero.
fn add_settling_dynamometer(
    mb: &mut ModelBuilder,
    crank: BodyId,
    gain: f64,
    omega_set: f64,
    settle: f64,
) {
    if gain <= 0.0 || settle <= 0.0 {
        return;
    }
    let at = mb.add_marker(
        "crankshaft.settling",
        BodyRef::Body(crank),
        Frame::at(Vec3::zeros()),
    );
    mb.add_force(Applied::torque(
        "settling_dynamometer",
        at,
        Direction::Global,
        move |t, kin| {
            let s = settling_schedule(t, settle);
            Vec3::new(-gain * s * (kin.body.omega().x - omega_set), 0.0, 0.0)
        },
    ));
}

/// The mount force channels (three per mount) and the crank's motion over the analysis window.
#[derive(Debug, Clone, Default)]
pub struct MountHistory {
    /// Time, s.
    pub time: Vec<f64>,
    /// Unwrapped crank angle, rad (0: piston 1 at TDC at the start).
    pub crank_angle: Vec<f64>,
    /// Crank speed, rpm.
    pub speed_rpm: Vec<f64>,
    /// Mount forces on the structure, N: per mount `[fx, fy, fz]`, mounts in the order of the
    /// parameter set.
    pub forces: Vec<Vec<[f64; 3]>>,
}

/// The terms of an energy balance over the analysis window, J.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct EnergyBalance {
    /// Work of the gas forces.
    pub work_gas: f64,
    /// Work of the dynamometer (negative: absorbed).
    pub work_load: f64,
    /// Energy dissipated in the mounts (positive).
    pub dissipated: f64,
    /// Change of the kinetic energy.
    pub delta_kinetic: f64,
    /// Change of the mounts' elastic energy.
    pub delta_elastic: f64,
    /// `ΔE − (W_gas + W_load − D)`.
    pub residual: f64,
    /// `residual / W_gas`.
    pub residual_relative: f64,
}

impl EnergyBalance {
    fn close(mut self) -> Self {
        self.residual = self.delta_kinetic + self.delta_elastic
            - (self.work_gas + self.work_load - self.dissipated);
        self.residual_relative = self.residual / self.work_gas;
        self
    }
}

/// One run's result.
#[derive(Debug, Clone)]
pub struct MountRun {
    /// Mount forces and crank motion.
    pub history: MountHistory,
    /// Energy balance over the window.
    pub energy: EnergyBalance,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// IDA's counters at the end of the run (the OWCM: of the crank train's run).
    pub statistics: mbd_core::ida::Statistics,
    /// Wall time spent stepping and sampling, s.
    pub wall_time_s: f64,
    /// The largest mount-force change of each shooting correction, N (empty without
    /// shooting; the OWCM: of its block's).
    pub shooting_corrections_n: Vec<f64>,
    /// Whether the shooting stopped at a divergent correction, the last of
    /// `shooting_corrections_n`, not applied ([`super::shooting::Shooting::stopped`]).
    pub shooting_stopped: bool,
}

/// Composite Simpson over uniformly spaced samples `y` (odd count) with step `h`.
fn simpson(y: &[f64], h: f64) -> f64 {
    let n = y.len() - 1;
    debug_assert!(n.is_multiple_of(2));
    let mut s = y[0] + y[n];
    for (i, v) in y.iter().enumerate().take(n).skip(1) {
        s += if i % 2 == 1 { 4.0 * v } else { 2.0 * v };
    }
    s * h / 3.0
}

/// The crank angle of the crank body (its x axis is cylinder 1's throw), wrapped, rad.
fn crank_angle_of(orientation: &mbd_core::math::Rot3) -> f64 {
    let x = orientation * Vec3::x();
    (-x.y).atan2(x.z)
}

/// What one output of a run yields for the balance and the histories.
#[derive(Default)]
struct Sample {
    power_gas: f64,
    power_load: f64,
    dissipation: f64,
    kinetic: f64,
    elastic: f64,
    forces: Vec<[f64; 3]>,
    /// The crank train's loads on a fixed block about the origin (OWCM step 1).
    block_wrench: [f64; 6],
    /// Whether this output was sampled.
    sampled: bool,
}

/// Reads a [`Sample`] from the current state of a run of the model `parts` describes.
struct Probe {
    names: Vec<String>,
    mounts: Vec<MountSpec>,
    block: Option<BodyId>,
    /// The block's centre of mass at the build configuration (its frame was the global one).
    block_initial: Vec3,
    crank: Option<BodyId>,
    pistons: Vec<BodyId>,
    point: Option<(f64, f64, f64)>,
    row: Vec<f64>,
    index: std::collections::HashMap<String, usize>,
    /// On a fixed block and with pistons: the crank train's loads on it.
    block_loads: Option<FixedBlockLoads>,
}

impl Probe {
    #[allow(clippy::too_many_arguments)]
    fn new(
        sim: &Simulation,
        block: Option<BodyId>,
        crank: Option<BodyId>,
        pistons: Vec<BodyId>,
        mounts: &[MountSpec],
        point: Option<&OperatingPoint>,
        dyno_gain: f64,
    ) -> Result<Self, String> {
        // The force elements' channels only (gas, mounts): no reactions or accelerations to
        // solve for at every output; the block reactions are read from their constraints.
        let names = sim.model().force_channel_names();
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        let block_loads = match block {
            None if !pistons.is_empty() => Some(FixedBlockLoads::new(sim.model(), &pistons)?),
            _ => None,
        };
        Ok(Probe {
            names,
            mounts: mounts.to_vec(),
            block,
            block_initial: block
                .map(|b| sim.model().bodies()[b.0].position)
                .unwrap_or_default(),
            crank,
            pistons,
            point: point.map(|p| (p.torque, p.omega(), dyno_gain)),
            row: Vec::new(),
            index,
            block_loads,
        })
    }

    fn ch(&self, name: &str) -> f64 {
        self.row[self.index[name]]
    }

    fn sample(&mut self, sim: &mut Simulation) -> Sample {
        sim.force_channel_values(&mut self.row);
        debug_assert_eq!(self.row.len(), self.names.len());
        let block = self.block.map(|b| sim.body(b));
        let block_point_velocity = |p: &Vec3| match &block {
            Some(b) => b.velocity + b.angular_velocity.cross(&(p - b.position)),
            None => Vec3::zeros(),
        };
        let z_block = match &block {
            Some(b) => b.orientation * Vec3::z(),
            None => Vec3::z(),
        };
        let mut power_gas = 0.0;
        for (k, &pid) in self.pistons.iter().enumerate() {
            let c = k + 1;
            let piston = sim.body(pid);
            let f_mag = self.ch(&format!("gas{c}.force"));
            let f = -z_block * f_mag;
            power_gas += f.dot(&(piston.velocity - block_point_velocity(&piston.position)));
        }
        let wrench = match &self.block_loads {
            Some(loads) => loads.wrench(sim, &self.row),
            None => [0.0; 6],
        };
        let omega = self
            .crank
            .map(|c| sim.body(c).angular_velocity.x)
            .unwrap_or(0.0);
        let power_load = match self.point {
            Some((t, w, g)) => -(t + g * (omega - w)) * omega,
            None => 0.0,
        };
        let (mut dissipation, mut elastic) = (0.0, 0.0);
        let mut forces = Vec::with_capacity(self.mounts.len());
        for m in &self.mounts {
            let mut f = [0.0; 3];
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let d = self.ch(&format!("{}.d{axis}", m.name));
                elastic += 0.5 * m.stiffness[i] * d * d - m.preload[i] * d;
                f[i] = -self.ch(&format!("{}.f{axis}", m.name));
            }
            if let Some(b) = &block {
                let p = Vec3::from(m.position);
                // The mount point on the block (at the build configuration, the block frame
                // was the global one) and its velocity.
                let r = b.orientation * (p - self.block_initial);
                let v = b.velocity + b.angular_velocity.cross(&r);
                for i in 0..3 {
                    dissipation += m.damping[i] * v[i] * v[i];
                }
            }
            forces.push(f);
        }
        Sample {
            power_gas,
            power_load,
            dissipation,
            kinetic: sim.kinetic_energy(),
            elastic,
            forces,
            block_wrench: wrench,
            sampled: true,
        }
    }
}

/// Output step, the number of outputs, the first output of the analysis window and the
/// number of window intervals for `options` at the set speed `omega`.
fn grid(options: &RunOptions, omega: f64) -> Result<(f64, usize, usize, usize), String> {
    let ppc = options.points_per_cycle;
    if ppc < 8 || !ppc.is_multiple_of(2) || options.cycles == 0 {
        return Err(format!(
            "points_per_cycle must be even and at least 8 ({ppc}), cycles at least 1 ({})",
            options.cycles
        ));
    }
    if !(options.settling_damping.is_finite() && options.settling_damping >= 0.0) {
        return Err(format!(
            "settling_damping must be a finite rate of at least 0 1/s ({})",
            options.settling_damping
        ));
    }
    if !(options.settling_speed_gain.is_finite() && options.settling_speed_gain >= 0.0) {
        return Err(format!(
            "settling_speed_gain must be a finite multiple of at least 0 ({})",
            options.settling_speed_gain
        ));
    }
    if !(options.settle_rtol.is_finite() && options.settle_rtol > 0.0 && options.settle_rtol < 1.0)
    {
        return Err(format!(
            "settle_rtol must be a relative tolerance in (0, 1) ({})",
            options.settle_rtol
        ));
    }
    if options.shooting_cycles > 0 && options.shooting_cycles >= options.settle_cycles {
        return Err(format!(
            "shooting_cycles ({}) must be fewer than settle_cycles ({}): the cycles before the \
             shooting settle the start with the damper",
            options.shooting_cycles, options.settle_cycles
        ));
    }
    let h = 4.0 * PI / omega / ppc as f64;
    let first = options.settle_cycles * ppc;
    let window = options.cycles * ppc;
    // A margin of 1/20 cycle (at least one output) so the crank covers the whole cycles of
    // the window.
    let total = first + window + (ppc / 20).max(1);
    Ok((h, total, first, window))
}

/// The outputs of the damped settling: those before the shooting cycles (all of the
/// settling without them; `first`: the first output of the analysis window).
fn damped_outputs(options: &RunOptions, first: usize) -> usize {
    first - options.shooting_cycles * options.points_per_cycle
}

/// The output after which the tolerance is tightened to `rtol` and the looser one run to
/// it, when the run starts looser: [`TIGHTEN_AT`] of the damped settling.
fn tightening(options: &RunOptions, first: usize) -> Option<(usize, f64)> {
    let at = (TIGHTEN_AT * damped_outputs(options, first) as f64).round() as usize;
    (options.settle_rtol > options.rtol && at > 0).then_some((at, options.settle_rtol))
}

/// The outputs at which the shooting records or corrects the state: the start of each
/// shooting cycle and the start of the window (none without shooting).
fn shooting_boundaries(options: &RunOptions, first: usize) -> Vec<usize> {
    if options.shooting_cycles == 0 {
        return Vec::new();
    }
    let ppc = options.points_per_cycle;
    (0..=options.shooting_cycles)
        .map(|i| damped_outputs(options, first) + i * ppc)
        .collect()
}

/// Crank angle between the outputs visited where nothing is sampled, degrees: the settling
/// of the FCM and of the OWCM's block, and the looser part of the settling of the OWCM's
/// crank train, whose reactions that drive the block are sampled at this spacing there (15
/// samples per period of order 6). The crank angle is followed through them.
pub const SETTLING_OUTPUT_DEG: f64 = 8.0;

/// Every how many outputs one is visited where nothing is sampled: about
/// [`SETTLING_OUTPUT_DEG`], and at least every eighth of a cycle (90°, so that the crank
/// angle is followed).
fn settling_stride(points_per_cycle: usize) -> usize {
    let stride = (SETTLING_OUTPUT_DEG / 720.0 * points_per_cycle as f64).round() as usize;
    stride.clamp(1, (points_per_cycle / 8).max(1))
}

/// The simulation options of a run, starting at `start_rtol`.
fn options_of(start_rtol: f64) -> SimulationOptions {
    SimulationOptions {
        rtol: start_rtol,
        ..Default::default()
    }
}

/// The energy terms of samples `s[first..=first + window]` (step `h`); `power_extra` adds to
/// the work in (the applied reactions of the OWCM block).
fn balance(s: &[Sample], extra: &[f64], first: usize, window: usize, h: f64) -> EnergyBalance {
    let w = &s[first..=first + window];
    let int = |f: &dyn Fn(&Sample) -> f64| simpson(&w.iter().map(f).collect::<Vec<_>>(), h);
    let (a, b) = (&w[0], &w[window]);
    EnergyBalance {
        work_gas: int(&|x| x.power_gas),
        work_load: int(&|x| x.power_load) + simpson(&extra[first..=first + window], h),
        dissipated: int(&|x| x.dissipation),
        delta_kinetic: b.kinetic - a.kinetic,
        delta_elastic: b.elastic - a.elastic,
        ..Default::default()
    }
    .close()
}

/// Samples, extra powers, unwrapped crank angles (rad) and speeds (rpm) of a sweep.
type Sweep = (Vec<Sample>, Vec<f64>, Vec<f64>, Vec<f64>);

/// Advance `sim` over the grid, sampling with `probe` at every output (`t = k h`), and
/// `extra(sim)` too; also the unwrapped crank angle and speed of `crank` (or of the set
/// speed when there is none).
///
/// With `tighten = Some((at, _))`, the tolerance becomes `rtol` at output `at`. Before it,
/// and before `sample_from`, only every `stride`-th output is visited (the others get a
/// default sample, `NaN` angle and speed, and `sampled` false): nothing reads them but the
/// crank angle's unwrapping (IDA's steps depend on its output times only through its first
/// step and the order-1 lock watch).
#[allow(clippy::too_many_arguments)]
fn sweep(
    sim: &mut Simulation,
    probe: &mut Probe,
    total: usize,
    sample_from: usize,
    h: f64,
    tighten: Option<(usize, f64)>,
    stride: usize,
    rtol: f64,
    mut extra: impl FnMut(&mut Simulation) -> f64,
    boundaries: &[usize],
    shooting: Option<(&mut Shooting, Option<&[f64]>)>,
) -> Result<Sweep, String> {
    let mut shooting = shooting;
    let (mut samples, mut extras, mut angle, mut speed) = (vec![], vec![], vec![], vec![]);
    let mut last = 0.0;
    let mut turns = 0.0;
    for k in 0..=total {
        let at = tighten.map(|(at, _)| at);
        // Outputs nothing reads: before the tightening, and before the samples when there
        // is no drive to record.
        let skipped = !k.is_multiple_of(stride)
            && at != Some(k)
            && !boundaries.contains(&k)
            && (at.is_some_and(|at| k < at) || k < sample_from);
        if skipped {
            samples.push(Sample::default());
            extras.push(0.0);
            if probe.crank.is_some() {
                angle.push(f64::NAN);
                speed.push(f64::NAN);
            }
            continue;
        }
        if k > 0 {
            sim.advance_to(k as f64 * h)
                .map_err(|e| format!("at t = {:.4} s: {e}", k as f64 * h))?;
        }
        if tighten.is_some_and(|(at, _)| at == k) {
            sim.set_rtol(rtol)
                .map_err(|e| format!("at t = {:.4} s: {e}", k as f64 * h))?;
        }
        if let Some((s, angles)) = shooting.as_mut()
            && boundaries.contains(&k)
        {
            // The crank angle: this run's, or that of the run whose forces drive it.
            let crank_angle = match (probe.crank, angles) {
                (Some(c), _) => {
                    let a = crank_angle_of(&sim.body(c).orientation);
                    a + turns + if a < last - PI { 2.0 * PI } else { 0.0 }
                }
                (None, Some(angles)) => angles[k],
                (None, None) => return Err("shooting needs the crank angle".into()),
            };
            s.boundary(sim, crank_angle)?;
        }
        if k >= sample_from {
            samples.push(Sample {
                sampled: true,
                ..probe.sample(sim)
            });
            extras.push(extra(sim));
        } else {
            // Before the outputs that are used: only the crank angle is followed.
            samples.push(Sample::default());
            extras.push(0.0);
        }
        if let Some(c) = probe.crank {
            let b = sim.body(c);
            let a = crank_angle_of(&b.orientation);
            if k > 0 && a < last - PI {
                turns += 2.0 * PI;
            }
            last = a;
            angle.push(a + turns);
            speed.push(b.angular_velocity.x * 30.0 / PI);
        }
    }
    Ok((samples, extras, angle, speed))
}

fn history(samples: &[Sample], angle: &[f64], speed: &[f64], first: usize, h: f64) -> MountHistory {
    MountHistory {
        time: (first..samples.len()).map(|k| k as f64 * h).collect(),
        crank_angle: angle[first..].to_vec(),
        speed_rpm: speed[first..].to_vec(),
        forces: samples[first..].iter().map(|s| s.forces.clone()).collect(),
    }
}

/// The engine running at `point` on its calibrated traces, mounted (the FCM) or on a fixed
/// block (the OWCM's first step), built into a model, with the settling aids `settling =
/// (α, speed gain factor, damped settling time)`: the settling dynamometer, and mounted the
/// settling damper.
fn running_model(
    spec: &MountedEngineSpec,
    params: Params,
    variant: Variant,
    mounted: bool,
    point: &OperatingPoint,
    calibration: &Calibration,
    settling: (f64, f64, f64),
) -> Result<(Model, MountedParts), String> {
    let drive = Drive::Running {
        point: *point,
        traces: calibration.traces.clone(),
    };
    let mut mb = ModelBuilder::new();
    let parts = spec.build(&mut mb, params, variant, mounted, &drive)?;
    let (alpha, speed_gain, settle) = settling;
    add_settling_dynamometer(
        &mut mb,
        parts.crank,
        speed_gain * spec.dynamometer.speed_gain,
        point.omega(),
        settle,
    );
    if let Some(block) = parts.block {
        let set = spec.params(params);
        add_settling_damper(
            &mut mb,
            block,
            spec.mass(),
            set.inertia.tensor(),
            alpha,
            settle,
        );
    }
    let model = mb.build().map_err(|e| e.to_string())?;
    Ok((model, parts))
}

/// The fully coupled model at `point` ([`MountedEngineSpec::build`], mounted): the mount
/// forces over the analysis window and the energy balance (module docs).
pub fn run_fcm(
    spec: &MountedEngineSpec,
    params: Params,
    variant: Variant,
    point: &OperatingPoint,
    calibration: &Calibration,
    options: &RunOptions,
) -> Result<MountRun, String> {
    let (h, total, first, window) = grid(options, point.omega())?;
    let tighten = tightening(options, first);
    let stride = settling_stride(options.points_per_cycle);
    let start_rtol = tighten.map_or(options.rtol, |(_, r)| r);
    let settle = damped_outputs(options, first) as f64 * h;
    let (model, parts) = running_model(
        spec,
        params,
        variant,
        true,
        point,
        calibration,
        (
            options.settling_damping,
            options.settling_speed_gain,
            settle,
        ),
    )?;
    let mut sim = Simulation::new(&model, &options_of(start_rtol)).map_err(|e| e.to_string())?;
    let mut probe = Probe::new(
        &sim,
        parts.block,
        Some(parts.crank),
        parts.crank_train.pistons.clone(),
        &parts.mount_specs,
        Some(point),
        spec.dynamometer.speed_gain,
    )?;
    let boundaries = shooting_boundaries(options, first);
    let mut shooting = match (boundaries.is_empty(), parts.block) {
        (false, Some(block)) => Some(Shooting::new(
            &RigidEngine::of(spec, params),
            &parts.mount_specs,
            point.omega(),
            block,
            (0..model.bodies().len()).map(BodyId).collect(),
        )?),
        _ => None,
    };
    let clock = std::time::Instant::now();
    let (samples, extra, angle, speed) = sweep(
        &mut sim,
        &mut probe,
        total,
        first,
        h,
        tighten,
        stride,
        options.rtol,
        |_| 0.0,
        &boundaries,
        shooting.as_mut().map(|s| (s, None)),
    )?;
    Ok(MountRun {
        energy: balance(&samples, &extra, first, window, h),
        history: history(&samples, &angle, &speed, first, h),
        simulated_s: total as f64 * h,
        statistics: sim.statistics(),
        wall_time_s: clock.elapsed().as_secs_f64(),
        shooting_stopped: shooting.as_ref().is_some_and(|s| s.stopped()),
        shooting_corrections_n: shooting.map_or_else(Vec::new, |s| s.corrections().to_vec()),
    })
}

/// The OWCM's result: the mounted block's run and the crank train's on the fixed block.
#[derive(Debug, Clone)]
pub struct OwcmRun {
    /// The mounted block driven by the recorded reactions (mount forces; the crank angle and
    /// speed of the crank train's run); its energy balance is the whole OWCM's (module docs).
    pub run: MountRun,
    /// The crank train's balance on the fixed block (no mounts: its residual is at
    /// integration-error level).
    pub crank_train: EnergyBalance,
    /// The work of the applied reactions on the moving block over the window, J: energy
    /// with no source in the crank train.
    pub reaction_work: f64,
    /// The recorded block loads over the whole run: time (s) and `[fx fy fz mx my mz]`
    /// about the reference point, global axes (N, N m); at every output, but every
    /// [`SETTLING_OUTPUT_DEG`] in the looser part of the settling ([`RunOptions::settle_rtol`]).
    pub reactions: (Vec<f64>, Vec<[f64; 6]>),
}

/// The one-way coupled model at `point` (module docs): the crank train on a fixed block, its
/// block reactions, the mounted block (Table 1 of `params`, the whole engine) driven by them.
pub fn run_owcm(
    spec: &MountedEngineSpec,
    params: Params,
    variant: Variant,
    point: &OperatingPoint,
    calibration: &Calibration,
    options: &RunOptions,
) -> Result<OwcmRun, String> {
    let (h, total, first, window) = grid(options, point.omega())?;
    let tighten = tightening(options, first);
    let stride = settling_stride(options.points_per_cycle);
    let start_rtol = tighten.map_or(options.rtol, |(_, r)| r);
    // Step 1: the crank train on ground.
    let (model, parts) = running_model(
        spec,
        params,
        variant,
        false,
        point,
        calibration,
        (
            0.0,
            options.settling_speed_gain,
            damped_outputs(options, first) as f64 * h,
        ),
    )?;
    let mut sim = Simulation::new(&model, &options_of(start_rtol)).map_err(|e| e.to_string())?;
    let mut probe = Probe::new(
        &sim,
        None,
        Some(parts.crank),
        parts.crank_train.pistons.clone(),
        &[],
        Some(point),
        spec.dynamometer.speed_gain,
    )?;
    let clock = std::time::Instant::now();
    // Every output: the reactions drive the block from t = 0.
    let (s1, e1, angle, speed) = sweep(
        &mut sim,
        &mut probe,
        total,
        0,
        h,
        tighten,
        stride,
        options.rtol,
        |_| 0.0,
        // Visited (their crank angles drive the block's shooting), not corrected.
        &shooting_boundaries(options, first),
        None,
    )?;
    let statistics = sim.statistics();
    let crank_train = balance(&s1, &e1, first, window, h);
    // The sampled outputs (all but the skipped ones of the looser settling).
    let times: Vec<f64> = (0..=total)
        .filter(|&k| s1[k].sampled)
        .map(|k| k as f64 * h)
        .collect();
    let wrenches: Vec<[f64; 6]> = s1
        .iter()
        .filter(|s| s.sampled)
        .map(|s| s.block_wrench)
        .collect();
    let splines: Vec<Arc<CubicSpline>> = (0..6)
        .map(|i| {
            CubicSpline::natural(
                times.clone(),
                wrenches.iter().map(|w| w[i]).collect::<Vec<_>>(),
                Extrapolation::Constant,
            )
            .map(Arc::new)
            .map_err(|e| e.to_string())
        })
        .collect::<Result<_, _>>()?;
    // Step 2: the block alone, the whole engine's mass properties, on the mounts.
    let set = spec.params(params);
    let mut mb = ModelBuilder::new();
    let block = mb.add_body(
        Body::new("block", spec.mass(), set.inertia.tensor())
            .at(set.inertia.centre())
            .with_velocity(Vec3::zeros())
            .with_angular_velocity(Vec3::zeros()),
    );
    add_settling_damper(
        &mut mb,
        block,
        spec.mass(),
        set.inertia.tensor(),
        options.settling_damping,
        damped_outputs(options, first) as f64 * h,
    );
    let mounts = super::preloaded(
        &set.mounts,
        Vec3::zeros(),
        Vec3::new(-point.torque, 0.0, 0.0),
    )?;
    add_mounts(&mut mb, block, &mounts)?;
    let at = mb.add_marker_global(
        "block.reference",
        BodyRef::Body(block),
        Frame::at(Vec3::zeros()),
    );
    let (sf, st) = (splines.clone(), splines.clone());
    mb.add_force(Applied::force(
        "reaction_force",
        at,
        Direction::Marker,
        move |t, _| Vec3::new(sf[0].value(t), sf[1].value(t), sf[2].value(t)),
    ));
    mb.add_force(Applied::torque(
        "reaction_moment",
        at,
        Direction::Marker,
        move |t, _| Vec3::new(st[3].value(t), st[4].value(t), st[5].value(t)),
    ));
    let model = mb.build().map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&model, &options_of(start_rtol)).map_err(|e| e.to_string())?;
    let mut probe = Probe::new(&sim, Some(block), None, vec![], &mounts, None, 0.0)?;
    let boundaries = shooting_boundaries(options, first);
    let mut shooting = if boundaries.is_empty() {
        None
    } else {
        Some(Shooting::new(
            &RigidEngine::of(spec, params),
            &mounts,
            point.omega(),
            block,
            vec![block],
        )?)
    };
    let c0 = set.inertia.centre();
    let (s2, applied, _, _) = sweep(
        &mut sim,
        &mut probe,
        total,
        first,
        h,
        tighten,
        stride,
        options.rtol,
        |sim| {
            let t = sim.t();
            let b = sim.body(block);
            let r = b.orientation;
            let f = r * Vec3::new(
                splines[0].value(t),
                splines[1].value(t),
                splines[2].value(t),
            );
            let m = r * Vec3::new(
                splines[3].value(t),
                splines[4].value(t),
                splines[5].value(t),
            );
            let arm = r * (Vec3::zeros() - c0);
            let v = b.velocity + b.angular_velocity.cross(&arm);
            f.dot(&v) + m.dot(&b.angular_velocity)
        },
        &boundaries,
        shooting.as_mut().map(|s| (s, Some(angle.as_slice()))),
    )?;
    // The whole OWCM: the crank train's terms and the block's, the applied reactions' work
    // not counted as work in (nothing pays for it).
    let block_balance = balance(&s2, &vec![0.0; s2.len()], first, window, h);
    let energy = EnergyBalance {
        work_gas: crank_train.work_gas,
        work_load: crank_train.work_load,
        dissipated: block_balance.dissipated,
        delta_kinetic: crank_train.delta_kinetic + block_balance.delta_kinetic,
        delta_elastic: block_balance.delta_elastic,
        ..Default::default()
    }
    .close();
    let reaction_work = simpson(&applied[first..=first + window], h);
    Ok(OwcmRun {
        reaction_work,
        run: MountRun {
            history: history(&s2, &angle, &speed, first, h),
            energy,
            simulated_s: 2.0 * total as f64 * h,
            statistics,
            wall_time_s: clock.elapsed().as_secs_f64(),
            shooting_stopped: shooting.as_ref().is_some_and(|s| s.stopped()),
            shooting_corrections_n: shooting.map_or_else(Vec::new, |s| s.corrections().to_vec()),
        },
        crank_train,
        reactions: (times, wrenches),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule is 1 for the first quarter, 0 from three quarters on, continuous and
    /// non-increasing between, and a half at the middle.
    #[test]
    fn the_settling_schedule_falls_smoothly_from_one_to_zero() {
        let settle = 2.0;
        assert_eq!(settling_schedule(0.0, settle), 1.0);
        assert_eq!(settling_schedule(0.5, settle), 1.0);
        assert!((settling_schedule(1.0, settle) - 0.5).abs() < 1e-15);
        assert_eq!(settling_schedule(1.5, settle), 0.0);
        assert_eq!(settling_schedule(3.0, settle), 0.0);
        let mut last = 1.0;
        for k in 0..=2000 {
            let v = settling_schedule(k as f64 * 1e-3, settle);
            assert!(
                v <= last && last - v < 4e-3,
                "at {} s: {v} after {last}",
                k as f64 * 1e-3
            );
            last = v;
        }
    }
}
