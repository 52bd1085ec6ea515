//! The seed engine's run from rest (starter, then combustion) and what the flywheel-whirl and
//! clutch-whoop examples derive from it: crank speed, twist, flywheel nodding at the probe,
//! steady state, and order spectra (seed 002 §3.6, Figs 4, 5, 11, 12).

use crate::engine::{Combustion, Crankshaft, EngineParts, EngineSpec};
use crate::orders::{OrderComponent, OrderSpectrum, order_spectrum};
use anyhow::Context;
use mbd_core::results::{CsvSink, ResultSink};
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_model::Override;
use std::f64::consts::PI;
use std::path::Path;

use crate::runs::unwrap::AngleUnwrap;

/// The crank angle of a shaft body: its rotation about +x from the build pose (body x up).
pub fn shaft_angle(orientation: &mbd_core::math::Rot3) -> f64 {
    let x = orientation * mbd_core::math::Vec3::x();
    (-x.y).atan2(x.z)
}

/// The axial position (m, global x) of the flywheel's face seen by a probe fixed on the block
/// at `probe` (global), for the flywheel at `position` with `orientation`: the face is the
/// plane through the face centre with the spin axis as its normal.
pub fn probe_reading(
    parts: &EngineParts,
    position: &mbd_core::math::Vec3,
    orientation: &mbd_core::math::Rot3,
) -> f64 {
    probe_reading_at(parts, &parts.probe, position, orientation)
}

/// The three nodding probes of the seed's measurement (eddy-current probes at the flywheel
/// rim, fixed to the block): `parts.probe` (above the axis) and the same point turned by 120°
/// and 240° about the crank axis (global x), global, m.
pub fn probe_positions(parts: &EngineParts) -> [mbd_core::math::Vec3; 3] {
    let p = parts.probe;
    [0.0f64, 120.0, 240.0].map(|d| {
        let (s, c) = d.to_radians().sin_cos();
        mbd_core::math::Vec3::new(p.x, c * p.y - s * p.z, s * p.y + c * p.z)
    })
}

/// The reading of a block-fixed probe at `probe` (global, m) on the flywheel face: as
/// [`probe_reading`], for any probe position.
pub fn probe_reading_at(
    parts: &EngineParts,
    probe: &mbd_core::math::Vec3,
    position: &mbd_core::math::Vec3,
    orientation: &mbd_core::math::Rot3,
) -> f64 {
    let c = position + orientation * parts.face_centre;
    let n = orientation * parts.face_normal;
    c.x - (n.y * (probe.y - c.y) + n.z * (probe.z - c.z)) / n.x
}

/// The flywheel face's tilt in the block frame: the slopes `(n_y/n_x, n_z/n_x)` of its normal
/// `n` (global), rad. A probe at `(y, z)` from the face centre reads the centre's axial
/// position less `y n_y/n_x + z n_z/n_x`.
pub fn face_tilt(parts: &EngineParts, orientation: &mbd_core::math::Rot3) -> (f64, f64) {
    let n = orientation * parts.face_normal;
    (n.y / n.x, n.z / n.x)
}

/// The recorded signals of a run, one sample per output step.
#[derive(Debug, Clone, Default)]
pub struct Signals {
    /// Time, s.
    pub t: Vec<f64>,
    /// Crank angle at journal 1 (unwrapped), rad.
    pub crank_angle: Vec<f64>,
    /// Crank speed at journal 1, rad/s.
    pub crank_speed: Vec<f64>,
    /// Flywheel speed, rad/s.
    pub flywheel_speed: Vec<f64>,
    /// Twist: flywheel angle minus journal 1 angle, rad.
    pub twist: Vec<f64>,
    /// Axial displacement of the flywheel face at the probe from its initial position, m.
    pub nodding: Vec<f64>,
    /// Readings of the three block-fixed probes ([`probe_positions`]), m (absolute: axial
    /// position of the face at each probe).
    pub probes: [Vec<f64>; 3],
    /// The face's tilt in the block frame ([`face_tilt`]): slope towards +y, rad.
    pub tilt_y: Vec<f64>,
    /// Slope towards +z, rad.
    pub tilt_z: Vec<f64>,
    /// The tilt seen in the flywheel's own (rotating) frame: the slope towards the body's x
    /// axis (cylinder 1's throw), rad.
    pub tilt_shaft_x: Vec<f64>,
    /// The slope towards the body's y axis (90° ahead of cylinder 1's throw in the sense of
    /// rotation: the throw reaches it a quarter turn later), rad.
    pub tilt_shaft_y: Vec<f64>,
    /// The gas torque on the crank, `Σ_j −F_j v_j / ω` (the gas power on the pistons over the
    /// crank speed at journal 1), N m; empty if the model has no gas channels.
    pub gas_torque: Vec<f64>,
    /// The film's force on journal `k` (`main_bearing{k+1}.fx`, `.fy`: the shell's axes, N)
    /// per sample; empty without hydrodynamic bearings.
    pub bearing_force: Vec<Vec<[f64; 2]>>,
    /// The film's friction torque on each journal summed over the journals
    /// (`main_bearingK.friction_torque`, N m) per sample; empty without hydrodynamic bearings.
    pub bearing_friction: Vec<f64>,
}

/// A running state kept for the modal analysis ([`engine_modes_running`]): the operating
/// point and where each journal centre and bearing-shell centre are (global, m).
#[derive(Debug, Clone)]
pub struct RunningState {
    /// Crank speed at journal 1, rad/s.
    pub crank_speed: f64,
    /// The state.
    pub op: mbd_core::linear::OperatingPoint,
    /// Journal `k`'s centre marker (`journal{k+1}.centre`), global, m.
    pub journal_centres: Vec<mbd_core::math::Vec3>,
    /// Bearing `k`'s shell centre marker (`main_bearing{k+1}.shell.centre`), global, m.
    pub shell_centres: Vec<mbd_core::math::Vec3>,
    /// Journal `k`'s centre marker velocity less its body's centre-of-mass velocity
    /// (`ω × A s`, s the marker's offset from the centre of mass), global, m/s.
    pub journal_offset_velocities: Vec<mbd_core::math::Vec3>,
}

/// A finished (or failed) run.
pub struct EngineRun {
    /// The signals up to the end or the failure.
    pub signals: Signals,
    /// Solver statistics.
    pub statistics: mbd_core::ida::Statistics,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Restarts out of IDA's order-1 lock (`Simulation::order_one_restarts`).
    pub order_one_restarts: usize,
    /// Step caps out of IDA's order-1 lock (`Simulation::order_one_caps`).
    pub order_one_caps: usize,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
    /// The running states of the last output samples (from `capture_from` of
    /// [`run_engine`]), for [`engine_modes_running`].
    pub captured: Vec<RunningState>,
}

/// Build the engine model turning at `initial_speed` (rad/s); `extra` may add more (the
/// clutch) before compiling.
pub fn build_engine(
    spec: &EngineSpec,
    shaft: Crankshaft,
    combustion: &Combustion,
    initial_speed: f64,
    extra: impl FnOnce(&mut ModelBuilder, &EngineParts) -> anyhow::Result<()>,
) -> anyhow::Result<(Model, EngineParts)> {
    let mut mb = ModelBuilder::new();
    let parts = spec
        .build(&mut mb, shaft, combustion, initial_speed)
        .map_err(|e| anyhow::anyhow!("building {}: {e}", spec.name))?;
    extra(&mut mb, &parts)?;
    let model = mb.build().context("compiling the engine model")?;
    Ok((model, parts))
}

/// The engine of the RON file `path` (`engine-models/models/engine_1_8l.ron` is the seed's),
/// or the seed engine when `None`.
pub fn engine_spec(path: Option<&Path>) -> anyhow::Result<EngineSpec> {
    engine_spec_with(path, &[])
}

/// The text of a description file, or the bundled one (with its name for errors).
pub(crate) fn description(
    path: Option<&Path>,
    bundled: &str,
    name: &str,
) -> anyhow::Result<(String, String)> {
    match path {
        Some(p) => Ok((
            mbd_model::read_model(p).map_err(located)?,
            p.display().to_string(),
        )),
        None => Ok((bundled.to_string(), name.to_string())),
    }
}

/// A located description error: file:line:column, the message and its help.
pub(crate) fn located(e: mbd_model::LoadError) -> anyhow::Error {
    match e.help_text() {
        Some(h) => anyhow::anyhow!("{e} ({h})"),
        None => anyhow::anyhow!("{e}"),
    }
}

/// [`engine_spec`] with parameter overrides ([`mbd_model::overrides`], paths into the
/// engine description: `shaft.web_width`, `bearings.housing_stiffness`).
pub fn engine_spec_with(path: Option<&Path>, overrides: &[Override]) -> anyhow::Result<EngineSpec> {
    let (src, file) = description(path, crate::engine::SEED_ENGINE_RON, "engine_1_8l.ron")?;
    engine_spec_from_str(&src, &file, overrides)
}

/// The engine description `src` (named `file` in errors) with parameter overrides, as
/// [`engine_spec_with`] reads a file (a sweep carries the text, not the file).
pub fn engine_spec_from_str(
    src: &str,
    file: &str,
    overrides: &[Override],
) -> anyhow::Result<EngineSpec> {
    let src = mbd_model::apply_overrides_as::<EngineSpec>(src, file, overrides).map_err(located)?;
    EngineSpec::from_ron(&src, file).map_err(located)
}

/// The clutch description `path` (the bundled `clutch_220mm.ron` by default,
/// [`crate::clutch::SEED_CLUTCH_RON`]) with parameter overrides (`lever_mass`,
/// `pivot.frequency_hz`, `pedal.travel`).
pub fn clutch_spec_with(
    path: Option<&Path>,
    overrides: &[Override],
) -> anyhow::Result<crate::clutch::ClutchSpec> {
    use crate::clutch::SEED_CLUTCH_RON;
    let (src, file) = description(path, SEED_CLUTCH_RON, "clutch_220mm.ron")?;
    clutch_spec_from_str(&src, &file, overrides)
}

/// The clutch description `src` (named `file` in errors) with parameter overrides, as
/// [`clutch_spec_with`] reads a file.
pub fn clutch_spec_from_str(
    src: &str,
    file: &str,
    overrides: &[Override],
) -> anyhow::Result<crate::clutch::ClutchSpec> {
    use crate::clutch::ClutchSpec;
    let src = mbd_model::apply_overrides_as::<ClutchSpec>(src, file, overrides).map_err(located)?;
    ClutchSpec::from_ron(&src, file).map_err(located)
}

/// `--set` of the engine examples split by the description it names: `engine.PATH=VALUE`
/// and `clutch.PATH=VALUE` (the first step names the file; the rest is the path in it).
/// Anything else is refused with the two prefixes.
pub fn split_overrides(sets: &[Override]) -> anyhow::Result<(Vec<Override>, Vec<Override>)> {
    let (mut engine, mut clutch) = (Vec::new(), Vec::new());
    for o in sets {
        let target = match o.path.split_once('.') {
            Some(("engine", rest)) => Some((&mut engine, rest)),
            Some(("clutch", rest)) => Some((&mut clutch, rest)),
            _ => None,
        };
        let Some((list, rest)) = target else {
            anyhow::bail!(
                "--set {}: name the description first: `engine.PATH=VALUE` (the engine RON) or \
                 `clutch.PATH=VALUE` (the clutch RON)",
                o.path
            );
        };
        let mut inner = Override::new(rest, o.value).map_err(anyhow::Error::msg)?;
        // Messages name the path as the user wrote it, prefix included.
        inner.path.clone_from(&o.path);
        list.push(inner);
    }
    Ok((engine, clutch))
}

/// Integrate `model` to `t_end`, sampling every `output_step`; write every sample (with the
/// model channels whose names start with one of `channel_prefixes`) to `csv`, and call
/// `progress(t)` after each. A solver failure ends the run early with what it had.
#[allow(clippy::too_many_arguments)]
pub fn run_engine(
    model: &Model,
    parts: &EngineParts,
    options: &SimulationOptions,
    t_end: f64,
    output_step: f64,
    csv: &Path,
    channel_prefixes: &[&str],
    capture_from: f64,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<EngineRun> {
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(model, options).context("starting the engine run")?;
    let mut sink = CsvSink::create(csv).with_context(|| format!("creating {}", csv.display()))?;
    let all = sim.channel_names();
    let keep: Vec<usize> = (1..all.len())
        .filter(|&k| channel_prefixes.iter().any(|p| all[k].starts_with(p)))
        .collect();
    let mut names: Vec<String> = [
        "time",
        "crank_angle_rad",
        "crank_speed_rpm",
        "flywheel_speed_rpm",
        "twist_rad",
        "nodding_mm",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.extend(keep.iter().map(|&k| all[k].clone()));
    sink.begin(&names)?;
    let journal = parts.journals[0];
    let gas: Vec<usize> = (1..=parts.crank_train.pistons.len())
        .filter_map(|k| all.iter().position(|n| *n == format!("gas{k}.force")))
        .collect();
    let probes = probe_positions(parts);
    let (mut crank, mut fly) = (AngleUnwrap::default(), AngleUnwrap::default());
    let mut s = Signals::default();
    let bearings = bearing_channels(model, &all);
    s.bearing_force = vec![Vec::new(); bearings.len()];
    let mut captured = Vec::new();
    let mut probe0 = None;
    let (mut row, mut channels) = (Vec::new(), Vec::new());
    let n = (t_end / output_step).round() as usize;
    let mut failure = None;
    for k in 0..=n {
        if k > 0
            && let Err(e) = sim.advance_to(k as f64 * output_step)
        {
            failure = Some(format!("the run failed at t = {:.6} s: {e}", sim.t()));
            break;
        }
        let j = sim.body(journal);
        let f = sim.body(parts.flywheel);
        let a = crank.update(shaft_angle(&j.orientation));
        let b = fly.update(shaft_angle(&f.orientation));
        let x = probe_reading(parts, &f.position, &f.orientation);
        let x0 = *probe0.get_or_insert(x);
        s.t.push(sim.t());
        s.crank_angle.push(a);
        s.crank_speed.push(j.angular_velocity.x);
        s.flywheel_speed.push(f.angular_velocity.x);
        s.twist.push(b - a);
        s.nodding.push(x - x0);
        for (v, p) in s.probes.iter_mut().zip(&probes) {
            v.push(probe_reading_at(parts, p, &f.position, &f.orientation));
        }
        let (ty, tz) = face_tilt(parts, &f.orientation);
        s.tilt_y.push(ty);
        s.tilt_z.push(tz);
        // The body x axis at the flywheel's angle b is (0, −sin b, cos b).
        let (sb, cb) = shaft_angle(&f.orientation).sin_cos();
        s.tilt_shaft_x.push(-ty * sb + tz * cb);
        // The body y axis there is (0, −cos b, −sin b).
        s.tilt_shaft_y.push(-ty * cb - tz * sb);
        sim.channel_values(&mut channels);
        if gas.len() == parts.crank_train.pistons.len() {
            let power: f64 = gas
                .iter()
                .zip(&parts.crank_train.pistons)
                .map(|(&c, &p)| -channels[c] * sim.body(p).velocity.z)
                .sum();
            s.gas_torque.push(power / j.angular_velocity.x);
        }
        if !bearings.is_empty() {
            for (f, b) in s.bearing_force.iter_mut().zip(&bearings) {
                f.push([channels[b.fx], channels[b.fy]]);
            }
            s.bearing_friction
                .push(bearings.iter().map(|b| channels[b.torque]).sum());
            if sim.t() >= capture_from {
                // A marker's position and the part of its velocity its body's rotation adds.
                let at = |m: mbd_core::MarkerId| {
                    let mk = &model.markers()[m.0];
                    match mk.body {
                        mbd_core::body::BodyRef::Ground => {
                            (mk.frame.origin, mbd_core::math::Vec3::zeros())
                        }
                        mbd_core::body::BodyRef::Body(b) => {
                            let st = sim.body(b);
                            let arm = st.orientation * mk.frame.origin;
                            (st.position + arm, st.angular_velocity.cross(&arm))
                        }
                    }
                };
                let journal_centres = bearings.iter().map(|b| at(b.journal).0).collect();
                let journal_offset_velocities = bearings.iter().map(|b| at(b.journal).1).collect();
                let shell_centres = bearings.iter().map(|b| at(b.shell).0).collect();
                captured.push(RunningState {
                    crank_speed: j.angular_velocity.x,
                    op: sim.operating_point(),
                    journal_centres,
                    shell_centres,
                    journal_offset_velocities,
                });
            }
        }
        row.clear();
        row.extend([
            sim.t(),
            a,
            j.angular_velocity.x * 30.0 / PI,
            f.angular_velocity.x * 30.0 / PI,
            b - a,
            (x - x0) * 1e3,
        ]);
        row.extend(keep.iter().map(|&k| channels[k]));
        sink.record(&row)?;
        progress(sim.t());
    }
    sink.finish()?;
    Ok(EngineRun {
        signals: s,
        statistics: sim.statistics(),
        wall_time_s: start.elapsed().as_secs_f64(),
        order_one_restarts: sim.order_one_restarts(),
        order_one_caps: sim.order_one_caps(),
        failure,
        captured,
    })
}

/// Where a hydrodynamic main bearing's channels and markers are.
struct BearingChannels {
    /// Index of `main_bearingK.fx`.
    fx: usize,
    /// Index of `main_bearingK.fy`.
    fy: usize,
    /// Index of `main_bearingK.friction_torque`.
    torque: usize,
    journal: mbd_core::MarkerId,
    shell: mbd_core::MarkerId,
}

/// The hydrodynamic main bearings `main_bearing1, 2, ...` of an engine model, in order;
/// empty for other supports.
fn bearing_channels(model: &Model, names: &[String]) -> Vec<BearingChannels> {
    let mut out = Vec::new();
    for k in 1.. {
        let at = |c: &str| {
            names
                .iter()
                .position(|n| *n == format!("main_bearing{k}.{c}"))
        };
        let (Some(fx), Some(fy), Some(torque), Some(journal), Some(shell)) = (
            at("fx"),
            at("fy"),
            at("friction_torque"),
            model.marker_id(&format!("journal{k}.centre")),
            model.marker_id(&format!("main_bearing{k}.shell.centre")),
        ) else {
            break;
        };
        out.push(BearingChannels {
            fx,
            fy,
            torque,
            journal,
            shell,
        });
    }
    out
}

/// The flywheel's tilt fixed in the rotating shaft: the time means over the steady window of
/// its slopes towards the body's x and y axes ([`Signals::tilt_shaft_x`], `tilt_shaft_y`),
/// rad. A tilt that turns with the shaft reads at order 1 at a block-fixed probe, with the
/// amplitude `|tilt| r` at probe radius `r`.
pub fn shaft_fixed_tilt(s: &Signals, st: &SteadyState) -> [f64; 2] {
    let (k0, k1) = st.window;
    [&s.tilt_shaft_x, &s.tilt_shaft_y].map(|v| time_mean(&s.t, v, k0, k1).0)
}

/// The cycle-mean film force on each journal over the steady window (time means, the
/// shell's axes, N): what the journal presses on the film with is its negative.
pub fn mean_bearing_forces(s: &Signals, st: &SteadyState) -> Vec<mbd_core::math::Vec3> {
    let (k0, k1) = st.window;
    s.bearing_force
        .iter()
        .map(|f| {
            let x: Vec<f64> = f.iter().map(|v| v[0]).collect();
            let y: Vec<f64> = f.iter().map(|v| v[1]).collect();
            mbd_core::math::Vec3::new(
                time_mean(&s.t, &x, k0, k1).0,
                time_mean(&s.t, &y, k0, k1).0,
                0.0,
            )
        })
        .collect()
}

/// The cycle-mean film friction torque on the shaft (summed over the journals, N m, negative
/// against the rotation) over the steady window; `None` without hydrodynamic bearings.
pub fn mean_bearing_friction(s: &Signals, st: &SteadyState) -> Option<f64> {
    (!s.bearing_friction.is_empty())
        .then(|| time_mean(&s.t, &s.bearing_friction, st.window.0, st.window.1).0)
}

/// Steady-state measures of a run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SteadyState {
    /// Time after which every engine cycle's mean speed stays within 1 % of the last cycle's,
    /// s: the start of the window analysed.
    pub time_to_steady_state_s: f64,
    /// Mean crank speed over the steady window, rpm.
    pub mean_speed_rpm: f64,
    /// Half the peak-to-peak crank speed over the steady window, rpm (the seed's "amplitude
    /// oscillation", Fig 4).
    pub speed_fluctuation_rpm: f64,
    /// Peak-to-peak crank speed over the steady window, rpm.
    pub speed_fluctuation_p2p_rpm: f64,
    /// Whole cycles analysed.
    pub cycles: usize,
    /// Sample indices of the window's first and last sample (whole cycles).
    #[serde(skip)]
    pub window: (usize, usize),
}

/// Cycle means of the crank speed (one per 720° from the first sample); returns the times at
/// each cycle's end and the means.
fn cycle_means(s: &Signals) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    let mut k0 = 0;
    for k in 1..s.t.len() {
        if s.crank_angle[k] - s.crank_angle[k0] >= 4.0 * PI {
            let dt = s.t[k] - s.t[k0];
            out.push((k0, k, (s.crank_angle[k] - s.crank_angle[k0]) / dt));
            k0 = k;
        }
    }
    out
}

/// Find the steady state after `after` s: the first cycle from which all later cycle means
/// stay within 1 % of the last one; the window is the whole cycles from there to the end.
pub fn steady_state(s: &Signals, after: f64) -> Option<SteadyState> {
    let cycles: Vec<_> = cycle_means(s)
        .into_iter()
        .filter(|c| s.t[c.0] >= after)
        .collect();
    let last = cycles.last()?.2;
    let first = cycles
        .iter()
        .rposition(|c| (c.2 - last).abs() > 0.01 * last)
        .map_or(0, |k| k + 1);
    if first >= cycles.len() {
        return None;
    }
    let (k0, k1) = (cycles[first].0, cycles.last()?.1);
    let w = &s.crank_speed[k0..=k1];
    let mean = (s.crank_angle[k1] - s.crank_angle[k0]) / (s.t[k1] - s.t[k0]);
    let (lo, hi) = w
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    Some(SteadyState {
        time_to_steady_state_s: s.t[k0],
        mean_speed_rpm: mean * 30.0 / PI,
        speed_fluctuation_rpm: 0.5 * (hi - lo) * 30.0 / PI,
        speed_fluctuation_p2p_rpm: (hi - lo) * 30.0 / PI,
        cycles: cycles.len() - first,
        window: (k0, k1),
    })
}

/// The order spectrum of `values` over the steady window's whole cycles, to order 12.
pub fn orders_of(s: &Signals, values: &[f64], st: &SteadyState) -> anyhow::Result<OrderSpectrum> {
    let k0 =
        s.t.iter()
            .position(|&t| t >= st.time_to_steady_state_s)
            .unwrap_or(0);
    Ok(order_spectrum(
        &s.crank_angle[k0..],
        &values[k0..],
        4.0 * PI,
        st.cycles,
        12.0,
    )?)
}

/// The time mean of `v` over samples `k0..=k1` (trapezoid) and the window's mid-time.
fn time_mean(t: &[f64], v: &[f64], k0: usize, k1: usize) -> (f64, f64) {
    let area: f64 = (k0..k1)
        .map(|k| 0.5 * (v[k] + v[k + 1]) * (t[k + 1] - t[k]))
        .sum();
    (area / (t[k1] - t[k0]), 0.5 * (t[k0] + t[k1]))
}

/// Peak-to-peak of `values` over the steady window's whole cycles after removing their mean
/// and a straight drift in time through the first and the last cycle's means (a slow drift of
/// the mean position is not nodding). Cycle means hold none of the half orders, so the drift
/// is found free of them; a least-squares line over the window would not be (the line fitted
/// to a sine over `n` periods has a slope, `6/(2π n)` of the sine's amplitude across the
/// window). In the unit of `values`.
pub fn detrended_p2p(s: &Signals, values: &[f64], st: &SteadyState) -> f64 {
    let (k0, k1) = st.window;
    let first = s.crank_angle[k0] + 4.0 * PI;
    let last = s.crank_angle[k1] - 4.0 * PI;
    let c1 = (k0..=k1).find(|&k| s.crank_angle[k] >= first).unwrap_or(k1);
    let c2 = (k0..=k1)
        .rev()
        .find(|&k| s.crank_angle[k] <= last)
        .unwrap_or(k0);
    let (m1, t1) = time_mean(&s.t, values, k0, c1);
    let (m2, t2) = time_mean(&s.t, values, c2, k1);
    let slope = if st.cycles >= 2 && t2 > t1 {
        (m2 - m1) / (t2 - t1)
    } else {
        0.0
    };
    let (t, v) = (&s.t[k0..=k1], &values[k0..=k1]);
    let (mt, mv) = (t1, m1);
    let (lo, hi) = t
        .iter()
        .zip(v)
        .map(|(ti, vi)| vi - mv - slope * (ti - mt))
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    hi - lo
}

/// The flywheel nodding as the seed measured it: three block-fixed probes 120° apart at the
/// rim ([`probe_positions`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Nodding {
    /// Half the peak-to-peak (mean and drift removed, [`detrended_p2p`]) over the steady
    /// window, the largest of the three probes, mm: the seed's "maximum amplitude" (Fig 11).
    pub amplitude_mm: f64,
    /// Peak to peak of that probe, mm.
    pub p2p_mm: f64,
    /// Which probe (0: above the axis, 1 and 2 at 120° and 240° about +x).
    pub probe: usize,
    /// Peak to peak of each probe, mm.
    pub p2p_per_probe_mm: [f64; 3],
}

/// The nodding measures of a run over its steady window.
pub fn nodding(s: &Signals, st: &SteadyState) -> Nodding {
    let p2p = [0, 1, 2].map(|k| 1e3 * detrended_p2p(s, &s.probes[k], st));
    let probe = (0..3)
        .max_by(|&a, &b| p2p[a].total_cmp(&p2p[b]))
        .unwrap_or(0);
    Nodding {
        amplitude_mm: 0.5 * p2p[probe],
        p2p_mm: p2p[probe],
        probe,
        p2p_per_probe_mm: p2p,
    }
}

/// One cylinder's gas torque on the crank at `phi` rad after its firing TDC, N m:
/// `(s p(φ) − p_cc) A ds/dφ` (the kinematic lever of [`EngineSpec::piston_stroke_rate`]).
fn cylinder_torque(spec: &EngineSpec, combustion: &Combustion, k: usize, phi: f64) -> f64 {
    let area = 0.25 * PI * spec.bore * spec.bore;
    let p_cc = spec.crank_train().crankcase_pressure;
    (combustion.scale[k] * combustion.fired.pressure(phi) - p_cc)
        * area
        * spec.piston_stroke_rate(phi)
}

/// The analytic order content of seed 002 eqs 1-5 from the applied pressure trace: each
/// cylinder's gas torque (`cylinder_torque`) analysed over its own cycle at 0.05° into the
/// cycle harmonics `p_{j,k}`, then the resultant torque (eq 1,
/// [`crate::orders::analytic_torque_orders`], N m) and the torsion-deflection twist
/// (eqs 4-5, [`crate::orders::analytic_twist_orders`] with the in-line levers
/// `B (1.5, 0.5, −0.5, −1.5)` divided by `G J`, rad) for the rigidity `gj` (N m²/rad), up to
/// order 12.
pub fn analytic_orders(
    spec: &EngineSpec,
    combustion: &Combustion,
    gj: f64,
) -> anyhow::Result<(Vec<OrderComponent>, Vec<OrderComponent>)> {
    use crate::orders::{analytic_torque_orders, analytic_twist_orders, inline_lever_arms};
    let n = 14_400;
    let grid: Vec<f64> = (0..=n)
        .map(|m| -2.0 * PI + 4.0 * PI * m as f64 / n as f64)
        .collect();
    let harmonics: Vec<Vec<crate::orders::Phasor>> = (0..spec.n_cylinders())
        .map(|k| {
            let v: Vec<f64> = grid
                .iter()
                .map(|&phi| cylinder_torque(spec, combustion, k, phi))
                .collect();
            Ok(order_spectrum(&grid, &v, 4.0 * PI, 1, 12.0)?.cycle_harmonics())
        })
        .collect::<anyhow::Result<_>>()?;
    let firing = spec.firing_angles();
    let torque = analytic_torque_orders(&firing, &harmonics)?;
    let levers = inline_lever_arms(spec.n_cylinders(), spec.cylinder_pitch);
    let twist = analytic_twist_orders(&firing, &levers, &harmonics)?
        .into_iter()
        .map(|c| OrderComponent {
            amplitude: c.amplitude / gj,
            ..c
        })
        .collect();
    Ok((torque, twist))
}

/// One engine mode of [`engine_modes`], classified by its kinetic energy.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EngineMode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// `torsion`, `bending` (crank bending / flywheel rocking), `axial` or `local` (the
    /// largest of the shares below; `local`: pistons and conrods on their own), `film whirl`
    /// (a bending mode damped beyond [`RESONANT_DAMPING_RATIO`]: the shaft on its oil films),
    /// or `rigid rotation` (the whole shaft turning alike, an artefact of the frozen
    /// linearization).
    pub kind: &'static str,
    /// Kinetic-energy share in the shaft bodies' spin about the crank axis, plus the
    /// pistons, conrods and cam gear that a torsion drives.
    pub torsion: f64,
    /// Share in the shaft bodies' tilt and radial translation.
    pub bending: f64,
    /// Share in the shaft bodies' axial translation.
    pub axial: f64,
    /// Of the bending share, the flywheel's tilt (rocking).
    pub flywheel_rocking: f64,
    /// Of the bending share, the journals' and pins' tilt and radial translation.
    pub crank_bending: f64,
}

/// The damping ratio below which a mode counts as a resonance: at `ζ = 0.5` a
/// single-degree-of-freedom oscillator's largest displacement amplification over its static
/// value is `1/(2ζ√(1 − ζ²))` = 1.15 (and none at all from `ζ = 1/√2`). The shaft's whirl on
/// its oil films (35-70 Hz, ζ ≈ 0.5-0.9: the squeeze films' damping) is a bending mode with
/// the flywheel rocking but no resonance: its kind is `film whirl`, and no `first_*` mode is
/// taken from modes damped beyond this.
pub const RESONANT_DAMPING_RATIO: f64 = 0.5;

/// The seed engine's modes ([`engine_modes`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct EngineModes {
    /// Where the linearization was taken.
    pub state: String,
    /// The crank speed at the linearization, rpm.
    pub speed_rpm: f64,
    /// Each main bearing's eccentricity ratio at the linearization (empty for the start
    /// state).
    pub bearing_eccentricity: Vec<f64>,
    /// Oscillating modes below 2 kHz, by frequency.
    pub modes: Vec<EngineMode>,
    /// The lowest torsion mode damped below [`RESONANT_DAMPING_RATIO`], Hz (a prediction).
    pub first_torsional_mode_hz: Option<f64>,
    /// The lowest resonant bending mode (damping ratio below [`RESONANT_DAMPING_RATIO`]) in
    /// which the flywheel rocks (at least 10 % of the mode's kinetic energy in its tilt and
    /// radial motion), the seed's "torsion-deflection" mode, Hz (a prediction). The flywheel
    /// rocks only by bending the flange, the webs and pins or the supports, so its strain
    /// energy is in the beams and films; their light bodies carry little kinetic energy
    /// (`crank_bending` is often below 1 %), which is why no share of it is required.
    pub first_torsion_deflection_mode_hz: Option<f64>,
}

/// The seed engine without gas pressure (every cylinder at crankcase pressure, so that the
/// frozen pressure slope of a firing cylinder adds no stiffness of its own to the torsion),
/// elastic crankshaft, turning at `rpm` from t = 0: the model the modes are taken on.
pub fn flat_engine(spec: &EngineSpec, rpm: f64) -> anyhow::Result<(Model, EngineParts)> {
    use crate::gas::GaussianPressure;
    use std::sync::Arc;
    let mut e = spec.clone();
    e.ignition_time = 0.0;
    e.starter = None;
    let p_cc = e.crank_train().crankcase_pressure;
    let flat = Arc::new(GaussianPressure {
        base: p_cc,
        peak: 0.0,
        peak_angle: 0.0,
        width: 1.0,
    });
    let combustion = Combustion {
        fired: flat.clone(),
        motored: flat,
        scale: vec![1.0; e.n_cylinders()],
    };
    build_engine(
        &e,
        Crankshaft::Elastic,
        &combustion,
        rpm * PI / 30.0,
        |_, _| Ok(()),
    )
}

/// The linear modes of the engine at its start state: built turning at `rpm` without gas
/// pressure ([`flat_engine`]), run for 10 ms (the start transient of the shaft's kHz modes
/// dies out in a few ms) and linearized there by `mbd_core::linear::modes`: the frozen-time
/// linearization about the spinning state, gyroscopic terms included, the bearings at their
/// state there. For the fired engine use [`engine_modes_running`].
pub fn engine_modes(spec: &EngineSpec, rpm: f64) -> anyhow::Result<EngineModes> {
    let (model, parts) = flat_engine(spec, rpm)?;
    let options = SimulationOptions {
        rtol: 1e-6,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).context("starting the modal run")?;
    let t_lin = 0.01;
    sim.advance_to(t_lin)
        .context("the run to the linearization state")?;
    let speed = sim.body(parts.journals[0]).angular_velocity.x * 30.0 / PI;
    let op = sim.operating_point();
    let analysis = mbd_core::linear::modes(&model, &op).context("the modal analysis")?;
    Ok(classify_modes(
        &analysis,
        &parts,
        format!(
            "frozen: linearized about the running state {t_lin} s after a start at {rpm} rpm without gas pressure ({speed:.0} rpm there), bearings at that state"
        ),
        speed,
        Vec::new(),
    ))
}

/// The linear modes of the fired engine at a running state of its steady window, with the
/// main bearings linearized at the cycle-mean load eccentricity: each journal is moved, in
/// `running`'s state, to the position at which its film, spinning at that state's speed,
/// carries `mean_forces[k]` (the cycle-mean film force of [`mean_bearing_forces`]) steadily
/// ([`mbd_beams::JournalBearing::steady_position`]), with no squeeze velocity against its
/// shell; the rest of the state (speeds, the shaft's deflection, the housing) is the running
/// one. The model linearized is [`flat_engine`]'s (no pressure slope), which has the fired
/// model's layout. Frozen-time linearization ([`mbd_core::linear::modes`]), gyroscopic terms
/// at the running speed included.
pub fn engine_modes_running(
    spec: &EngineSpec,
    running: &RunningState,
    mean_forces: &[mbd_core::math::Vec3],
) -> anyhow::Result<EngineModes> {
    let rpm = running.crank_speed * 30.0 / PI;
    let (model, parts) = flat_engine(spec, rpm)?;
    let (op, eccentricity) = mean_load_state(spec, &model, running, mean_forces)?;
    let analysis = mbd_core::linear::modes(&model, &op).context("the modal analysis")?;
    Ok(classify_modes(
        &analysis,
        &parts,
        format!(
            "frozen: linearized about a running state of the fired steady window ({rpm:.0} rpm, t = {:.3} s), main bearings at their cycle-mean load eccentricity (steady film, no squeeze), cylinders at crankcase pressure",
            op.t
        ),
        rpm,
        eccentricity,
    ))
}

/// The state [`engine_modes_running`] linearizes `model` (an engine of `spec`'s layout) at:
/// `running`'s, with each journal's centre moved to the steady position of its film under
/// `mean_forces[k]` (the shell's axes) and moving with its shell; and each bearing's
/// eccentricity ratio there.
pub fn mean_load_state(
    spec: &EngineSpec,
    model: &Model,
    running: &RunningState,
    mean_forces: &[mbd_core::math::Vec3],
) -> anyhow::Result<(mbd_core::linear::OperatingPoint, Vec<f64>)> {
    use mbd_core::body::BodyRef;
    let mut op = running.op.clone();
    anyhow::ensure!(
        mean_forces.len() == running.journal_centres.len()
            && op.reference.len() == model.bodies().len()
            && op.y.len() >= mbd_core::layout::BODY_SLOTS * model.bodies().len(),
        "the running state is not one of this engine's hydrodynamic-bearing models"
    );
    let axes = crate::engine::shaft_axes();
    let film = spec.bearings.film(&spec.shaft);
    // Only the bodies' slots are indexed (`q`, `u`), which do not depend on the rows.
    let layout = mbd_core::layout::Layout {
        n_bodies: model.bodies().len(),
        n_rows: 0,
    };
    let mut eccentricity = Vec::new();
    for (k, f) in mean_forces.iter().enumerate() {
        let name = format!("main_bearing{}", k + 1);
        let journal = model
            .marker_id(&format!("journal{}.centre", k + 1))
            .context("a journal centre marker")?;
        let shell = model
            .marker_id(&format!("{name}.shell.centre"))
            .context("a shell centre marker")?;
        let (BodyRef::Body(jb), BodyRef::Body(sb)) = (
            model.markers()[journal.0].body,
            model.markers()[shell.0].body,
        ) else {
            anyhow::bail!("{name}: journal or shell on ground");
        };
        let b = mbd_beams::JournalBearing::new(&name, journal, shell, film)?;
        let target = b
            .steady_position(f, running.crank_speed)
            .with_context(|| format!("{name}: no steady film carries the mean load {f:?} N"))?;
        let now = axes.inverse() * (running.journal_centres[k] - running.shell_centres[k]);
        let shift = axes * mbd_core::math::Vec3::new(target.x - now.x, target.y - now.y, 0.0);
        for (i, d) in shift.iter().enumerate() {
            op.y[layout.q(jb.0).start + i] += d;
        }
        // No squeeze: the journal centre moves in the bearing's plane with its shell (its
        // centre of mass less the part its rotation adds at the marker).
        let (uj, us) = (layout.u(jb.0).start, layout.u(sb.0).start);
        let offset = running.journal_offset_velocities[k];
        for i in 1..3 {
            op.y[uj + i] = op.y[us + i] - offset[i];
        }
        eccentricity.push(target.norm() / film.clearance);
    }
    Ok((op, eccentricity))
}

/// Classify the modes of an engine analysis by where their kinetic energy lies
/// ([`EngineMode`]) and pick the first torsional and torsion-deflection modes.
fn classify_modes(
    analysis: &mbd_core::linear::ModalAnalysis,
    parts: &EngineParts,
    state: String,
    speed_rpm: f64,
    bearing_eccentricity: Vec<f64>,
) -> EngineModes {
    // The shaft: journals, pins and (with web beams) the webs: every body of an elastic
    // pair but the flywheel.
    let fly = parts.flywheel.0;
    let mut shaft: Vec<usize> = parts.journals.iter().map(|b| b.0).collect();
    shaft.extend(parts.pins.iter().map(|b| b.0));
    shaft.extend(
        parts
            .crank_train
            .elastic
            .iter()
            .flat_map(|(a, b)| [a.0, b.0]),
    );
    shaft.sort_unstable();
    shaft.dedup();
    shaft.retain(|&b| b != fly);
    let mut driven: Vec<usize> = parts.crank_train.pistons.iter().map(|b| b.0).collect();
    driven.extend(parts.crank_train.conrods.iter().map(|b| b.0));
    driven.push(parts.cam_gear.0);
    let modes: Vec<EngineMode> = analysis
        .modes
        .iter()
        .filter(|m| m.damped_frequency_hz > 0.0 && m.frequency_hz > 1.0 && m.frequency_hz < 2000.0)
        .map(|m| {
            let en = &m.energy;
            let (mut torsion, mut crank_bending, mut axial) = (0.0, 0.0, 0.0);
            for &b in shaft.iter().chain([&fly]) {
                let x = &en[b];
                torsion += x.rotation[2];
                axial += x.translation[0];
                if b != fly {
                    crank_bending +=
                        x.rotation[0] + x.rotation[1] + x.translation[1] + x.translation[2];
                }
            }
            let f = &en[fly];
            let flywheel_rocking =
                f.rotation[0] + f.rotation[1] + f.translation[1] + f.translation[2];
            let local: f64 = driven.iter().map(|&b| en[b].fraction).sum();
            let bending = crank_bending + flywheel_rocking;
            // The driven parts follow a torsion; alone (little shaft spin) they are local.
            let torsion_all = torsion + if torsion > 0.05 { local } else { 0.0 };
            let local = if torsion > 0.05 { 0.0 } else { local };
            let kind = [
                ("torsion", torsion_all),
                ("bending", bending),
                ("axial", axial),
                ("local", local),
            ]
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("local", |k| k.0);
            // A torsion in which every shaft body turns alike (within 20 %) is the rigid
            // rotation of the whole shaft, held at a frequency only by the frozen
            // linearization (the reciprocating inertia torque's slope with the crank angle at
            // a fixed speed), not a torsional mode.
            let spin: Vec<f64> = shaft
                .iter()
                .chain([&fly])
                .map(|&b| m.shape[b].rotation.x)
                .collect();
            let (lo, hi) = spin
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            let big = lo.abs().max(hi.abs());
            let kind = if kind == "torsion" && big > 0.0 && hi - lo < 0.2 * big {
                "rigid rotation"
            } else if kind == "bending" && m.damping_ratio >= RESONANT_DAMPING_RATIO {
                "film whirl"
            } else {
                kind
            };
            EngineMode {
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                kind,
                torsion: torsion_all,
                bending,
                axial,
                flywheel_rocking,
                crank_bending,
            }
        })
        .collect();
    let first_torsional_mode_hz = modes
        .iter()
        .find(|m| m.kind == "torsion" && m.damping_ratio < RESONANT_DAMPING_RATIO)
        .map(|m| m.frequency_hz);
    let first_torsion_deflection_mode_hz = modes
        .iter()
        .find(|m| {
            m.kind == "bending"
                && m.flywheel_rocking >= 0.1
                && m.damping_ratio < RESONANT_DAMPING_RATIO
        })
        .map(|m| m.frequency_hz);
    EngineModes {
        state,
        speed_rpm,
        bearing_eccentricity,
        modes,
        first_torsional_mode_hz,
        first_torsion_deflection_mode_hz,
    }
}

/// A crossing of an engine order with a mode in the Campbell diagram.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct CampbellCrossing {
    /// The engine order.
    pub order: f64,
    /// The mode's frequency, Hz.
    pub frequency_hz: f64,
    /// The mode's kind ([`EngineMode::kind`]).
    pub kind: &'static str,
    /// The crank speed at which the order meets the mode, rpm.
    pub rpm: f64,
}

/// Where the half orders `0.5..=max_order` meet the (speed-independent, frozen) `modes`
/// within `range` (rpm): `rpm = 60 f / order`.
pub fn campbell_crossings(
    modes: &[EngineMode],
    max_order: f64,
    range: (f64, f64),
) -> Vec<CampbellCrossing> {
    let mut out = Vec::new();
    for m in modes {
        for k in 1..=(2.0 * max_order).round() as usize {
            let order = 0.5 * k as f64;
            let rpm = 60.0 * m.frequency_hz / order;
            if rpm >= range.0 && rpm <= range.1 {
                out.push(CampbellCrossing {
                    order,
                    frequency_hz: m.frequency_hz,
                    kind: m.kind,
                    rpm,
                });
            }
        }
    }
    out
}

/// The steady measures over the last `cycles` whole engine cycles of a record (a run that
/// started at speed; the mean-speed transient of a changed load is left to
/// [`balance_speed_rpm`]).
pub fn last_cycles(s: &Signals, cycles: usize) -> Option<SteadyState> {
    let k1 = s.t.len().checked_sub(1)?;
    let target = s.crank_angle[k1] - cycles as f64 * 4.0 * PI;
    // The last sample at or before the window's start: the window holds whole cycles.
    let k0 = s.crank_angle.iter().rposition(|&a| a <= target)?;
    if k1 <= k0 {
        return None;
    }
    let w = &s.crank_speed[k0..=k1];
    let (lo, hi) = w
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let mean = (s.crank_angle[k1] - s.crank_angle[k0]) / (s.t[k1] - s.t[k0]);
    Some(SteadyState {
        time_to_steady_state_s: s.t[k0],
        mean_speed_rpm: mean * 30.0 / PI,
        speed_fluctuation_rpm: 0.5 * (hi - lo) * 30.0 / PI,
        speed_fluctuation_p2p_rpm: (hi - lo) * 30.0 / PI,
        cycles,
        window: (k0, k1),
    })
}

/// The crank speed (rpm) at which the description's load takes what the gas gives less the
/// friction ([`EngineSpec::torque_balance`]): the steady mean speed of the quasi-static
/// energy balance, by bisection on 100-20 000 rpm to 1e-6 rpm.
pub fn balance_speed_rpm(spec: &EngineSpec, combustion: &Combustion) -> Option<f64> {
    let excess =
        |rpm: f64| spec.torque_balance(combustion, rpm).load - spec.load_torque(rpm * PI / 30.0);
    let (mut lo, mut hi) = (100.0, 20_000.0);
    if excess(lo) <= 0.0 || excess(hi) >= 0.0 {
        return None;
    }
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// One row of the sensitivity table ([`sensitivity_row`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct SensitivityRow {
    /// What was changed.
    pub parameter: String,
    /// Its value in the row.
    pub value: String,
    /// Steady mean speed of the energy balance with the RON's load, rpm.
    pub mean_speed_rpm: Option<f64>,
    /// Half the peak-to-peak crank speed, rpm.
    pub speed_fluctuation_rpm: Option<f64>,
    /// Flywheel nodding, three probes, half the largest peak to peak, mm.
    pub nodding_amplitude_mm: Option<f64>,
    /// The nodding probe's order 0.5, 1, 2, 2.5 amplitudes, mm.
    pub nodding_orders_mm: Option<[f64; 4]>,
    /// The first torsional mode, Hz.
    pub first_torsional_mode_hz: Option<f64>,
    /// The first torsion-deflection mode, Hz.
    pub first_torsion_deflection_mode_hz: Option<f64>,
    /// The clutch lever's mode on this engine's flywheel, Hz (linear analysis).
    pub lever_mode_hz: Option<f64>,
    /// The whoop found in the lever response of a `clutch-whoop` run at the load's speed, Hz.
    pub whoop_frequency_hz: Option<f64>,
    /// The lever's largest true line amplitude within ±10 % of its mode, cable end, mm
    /// ([`crate::runs::whoop::whoop_intensity`]).
    pub whoop_intensity_mm: Option<f64>,
    /// Why a measure is missing.
    pub error: Option<String>,
}

/// Run `spec` fired on `combustion` from 3660 rpm (its load's reference speed) for `t_end` s
/// and measure the last two engine cycles; the mean speed is the balance's, the modes from
/// [`modes_of_run`]; with `whoop`, a `clutch-whoop` run at the load's speed (4 cycles held,
/// the whoop case's calibrated load and governor on the bundled pressure trace, whatever
/// `combustion` is) for the whoop and its intensity. A failure is recorded in the row, not
/// returned.
pub fn sensitivity_row(
    parameter: &str,
    value: &str,
    spec: &EngineSpec,
    combustion: &Combustion,
    t_end: f64,
    csv: &Path,
    whoop: bool,
) -> SensitivityRow {
    let mut row = SensitivityRow {
        parameter: parameter.into(),
        value: value.into(),
        mean_speed_rpm: balance_speed_rpm(spec, combustion),
        speed_fluctuation_rpm: None,
        nodding_amplitude_mm: None,
        nodding_orders_mm: None,
        first_torsional_mode_hz: None,
        first_torsion_deflection_mode_hz: None,
        lever_mode_hz: None,
        whoop_frequency_hz: None,
        whoop_intensity_mm: None,
        error: None,
    };
    let mut e = spec.clone();
    e.ignition_time = 0.0;
    e.starter = None;
    let run =
        || -> anyhow::Result<(SteadyState, Nodding, [f64; 4], anyhow::Result<EngineModes>)> {
            let (model, parts) = build_engine(
                &e,
                Crankshaft::Elastic,
                combustion,
                e.load.speed_rpm * PI / 30.0,
                |_, _| Ok(()),
            )?;
            let options = SimulationOptions {
                rtol: 1e-6,
                ..Default::default()
            };
            let r = run_engine(
                &model,
                &parts,
                &options,
                t_end,
                5e-5,
                csv,
                &[],
                t_end - CAPTURE_S,
                |_| {},
            )?;
            if let Some(f) = r.failure {
                anyhow::bail!(f);
            }
            let st = last_cycles(&r.signals, 2).context("the run is shorter than two cycles")?;
            let nod = nodding(&r.signals, &st);
            let mm: Vec<f64> = r.signals.probes[nod.probe]
                .iter()
                .map(|x| x * 1e3)
                .collect();
            let sp = orders_of(&r.signals, &mm, &st)?;
            let o = [0.5, 1.0, 2.0, 2.5].map(|o| sp.amplitude_at(o).unwrap_or(f64::NAN));
            let modes = modes_of_run(spec, &r, &st);
            Ok((st, nod, o, modes))
        };
    match run() {
        Ok((st, nod, o, modes)) => {
            row.speed_fluctuation_rpm = Some(st.speed_fluctuation_rpm);
            row.nodding_amplitude_mm = Some(nod.amplitude_mm);
            row.nodding_orders_mm = Some(o);
            match modes {
                Ok(m) => {
                    row.first_torsional_mode_hz = m.first_torsional_mode_hz;
                    row.first_torsion_deflection_mode_hz = m.first_torsion_deflection_mode_hz;
                }
                Err(err) => row.error = Some(format!("modes: {err:#}")),
            }
        }
        Err(err) => row.error = Some(format!("{err:#}")),
    }
    if whoop {
        use crate::runs::whoop::{
            WHOOP_BAND, WHOOP_RTOL, WhoopCase, clutch_modes, run_whoop, whoop_frequency,
            whoop_intensity,
        };
        let case = WhoopCase {
            rpm: spec.load.speed_rpm,
            fix: false,
            cycles: 4,
        };
        let measured = || -> anyhow::Result<(f64, f64, Option<f64>)> {
            let clutch = crate::clutch::ClutchSpec::seed_default();
            let (f_lever, _) = clutch_modes(&case.clutch(&clutch), spec)?;
            let options = SimulationOptions {
                rtol: WHOOP_RTOL,
                ..Default::default()
            };
            // `build_whoop` holds the case's speed on the bundled trace (`WhoopCase::engine`):
            // the row's combustion (a scaled trace) does not reach the whoop run.
            let run = run_whoop(spec, &clutch, case, 5e-5, &options, None, |_| {})?;
            if let Some(f) = &run.failure {
                anyhow::bail!("{f}");
            }
            let est = whoop_frequency(&run, WHOOP_BAND)?;
            Ok((f_lever, est.frequency_hz, whoop_intensity(&est, f_lever)))
        };
        match measured() {
            Ok((f_lever, f, a)) => {
                row.lever_mode_hz = Some(f_lever);
                row.whoop_frequency_hz = Some(f);
                row.whoop_intensity_mm = a;
            }
            Err(err) => {
                row.error = Some(format!(
                    "{}whoop: {err:#}",
                    row.error.map_or(String::new(), |e| e + "; ")
                ))
            }
        }
    }
    row
}

/// How long before the end of a run its running states are kept for the modes, s (more than
/// one engine cycle above 2400 rpm).
pub const CAPTURE_S: f64 = 0.05;

/// The modes of a finished run: with hydrodynamic bearings, [`engine_modes_running`] at the
/// kept running state whose crank speed is nearest the steady mean, the bearings at the
/// window's cycle-mean load; otherwise (linear bearing springs, whose stiffness does not
/// depend on the load) [`engine_modes`] from a start at the steady mean speed.
pub fn modes_of_run(
    spec: &EngineSpec,
    run: &EngineRun,
    st: &SteadyState,
) -> anyhow::Result<EngineModes> {
    let mean = st.mean_speed_rpm * PI / 30.0;
    match run.captured.iter().min_by(|a, b| {
        (a.crank_speed - mean)
            .abs()
            .total_cmp(&(b.crank_speed - mean).abs())
    }) {
        Some(state) => engine_modes_running(spec, state, &mean_bearing_forces(&run.signals, st)),
        None => engine_modes(spec, st.mean_speed_rpm),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbd_core::math::{Rot3, Vec3};

    fn seed_parts() -> EngineParts {
        let spec = EngineSpec::seed();
        let c = Combustion::seed(spec.n_cylinders()).unwrap();
        let mut mb = ModelBuilder::new();
        spec.build(&mut mb, Crankshaft::Elastic, &c, 0.0).unwrap()
    }

    /// The three probes lie 120° apart at the probe radius on the face plane; for a face
    /// tilted by small slopes and shifted axially, each reads the closed form
    /// `x_c − y n_y/n_x − z n_z/n_x`, and their mean is the face's axial position on the
    /// block's axis (the tilt terms cancel over three probes 120° apart), to round-off.
    #[test]
    fn three_probes_read_tilt_and_axial_motion() {
        let parts = seed_parts();
        let p = probe_positions(&parts);
        let r = parts.probe.z;
        for (k, q) in p.iter().enumerate() {
            assert!((q.y.hypot(q.z) - r).abs() < 1e-15);
            let a = (k as f64 * 120.0).to_radians();
            assert!((q.y - (-a.sin() * r)).abs() < 1e-15 && (q.z - a.cos() * r).abs() < 1e-15);
        }
        let base = crate::engine::shaft_axes();
        let tilt = Rot3::from_axis_angle(&Vec3::y_axis(), 1e-3)
            * Rot3::from_axis_angle(&Vec3::z_axis(), -2e-3);
        let o = tilt * base;
        let pos = Vec3::new(0.4, 1e-5, -2e-5);
        let c = pos + o * parts.face_centre;
        let (sy, sz) = face_tilt(&parts, &o);
        let mut mean = 0.0;
        for q in &p {
            let x = probe_reading_at(&parts, q, &pos, &o);
            let expect = c.x - sy * (q.y - c.y) - sz * (q.z - c.z);
            assert!((x - expect).abs() < 1e-15, "{x} vs {expect}");
            mean += x / 3.0;
        }
        // The mean is the face's axial position on the block's axis (y = z = 0).
        let on_axis = c.x + sy * c.y + sz * c.z;
        assert!((mean - on_axis).abs() < 1e-15, "{mean} vs {on_axis}");
        assert!(
            sy.abs() > 1e-4 && sz.abs() > 1e-4,
            "the face is tilted: {sy} {sz}"
        );
    }

    /// Nodding over whole cycles: a 40 µm order-2 sine on a mean drifting by 2 mm/s reads
    /// 80 µm peak to peak, the drift removed; the bound 5e-9 m is the sampling of the
    /// extremes (1e-5 s steps: (800 rad/s · 1e-5 s)²/2 of 40 µm = 1.3e-9 m at each).
    #[test]
    fn detrended_peak_to_peak_removes_the_drift() {
        let n = 20_000;
        let mut s = Signals::default();
        for k in 0..n {
            let t = k as f64 * 1e-5;
            s.t.push(t);
            s.crank_angle.push(400.0 * t);
            s.crank_speed.push(400.0);
            s.probes[0].push(0.01 + 0.002 * t + 40e-6 * (2.0 * 400.0 * t).sin());
        }
        let cycles = ((400.0 * s.t[n - 1]) / (4.0 * PI)).floor() as usize;
        let st = last_cycles(&s, cycles).unwrap();
        let p2p = detrended_p2p(&s, &s.probes[0], &st);
        assert!((p2p - 80e-6).abs() < 5e-9, "{p2p}");
    }

    /// `rpm = 60 f / order`: a 100 Hz mode meets order 2 at 3000 rpm and order 1.5 at 4000;
    /// order 1 (6000 rpm) and order 6.5 (923 rpm) lie outside 1000-5000 rpm.
    #[test]
    fn campbell_crossings_are_where_order_times_speed_is_the_mode() {
        let m = EngineMode {
            frequency_hz: 100.0,
            damping_ratio: 0.01,
            kind: "torsion",
            torsion: 1.0,
            bending: 0.0,
            axial: 0.0,
            flywheel_rocking: 0.0,
            crank_bending: 0.0,
        };
        let c = campbell_crossings(&[m], 12.0, (1000.0, 5000.0));
        let orders: Vec<f64> = c.iter().map(|c| c.order).collect();
        assert_eq!(
            orders,
            vec![1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0]
        );
        assert!((c[1].rpm - 3000.0).abs() < 1e-9);
    }

    /// Seed eqs 1-5 from the bundled trace: identical cylinders firing every 180° leave only
    /// the even orders in the torque (the others cancel to round-off, < 1e-9 of order 2) with
    /// order 2 equal to four times one cylinder's, and only the half orders in the twist
    /// (whole orders < 1e-9 of order 0.5). And the RON's load holds 3660 rpm in the balance
    /// (its 4 decimals: within 0.01 rpm).
    #[test]
    fn analytic_orders_follow_eqs_1_to_5() {
        let spec = EngineSpec::seed();
        let c = Combustion::seed(4).unwrap();
        let (torque, twist) = analytic_orders(&spec, &c, 1.0).unwrap();
        let t2 = torque[3].amplitude;
        for t in &torque {
            let even = (t.order / 2.0 - (t.order / 2.0).round()).abs() < 1e-9;
            if !even {
                assert!(
                    t.amplitude < 1e-9 * t2,
                    "order {}: {}",
                    t.order,
                    t.amplitude
                );
            }
        }
        let one = Combustion {
            scale: vec![1.0, 0.0, 0.0, 0.0],
            ..c.clone()
        };
        // Cylinders 2-4 at zero pressure still feel the crankcase pressure: remove its share
        // (three quarters of the all-zero engine's).
        let (single, _) = analytic_orders(&spec, &one, 1.0).unwrap();
        let (cc, _) = analytic_orders(
            &spec,
            &Combustion {
                scale: vec![0.0; 4],
                ..c.clone()
            },
            1.0,
        )
        .unwrap();
        let one_cyl = (single[3].phasor().re - 0.75 * cc[3].phasor().re)
            .hypot(single[3].phasor().im - 0.75 * cc[3].phasor().im);
        assert!(
            (t2 / (4.0 * one_cyl) - 1.0).abs() < 1e-9,
            "{t2} vs 4 x {one_cyl}"
        );
        let w05 = twist[0].amplitude;
        for w in twist
            .iter()
            .filter(|w| (w.order - w.order.round()).abs() < 1e-9)
        {
            assert!(
                w.amplitude < 1e-9 * w05,
                "twist order {}: {}",
                w.order,
                w.amplitude
            );
        }
        let rpm = balance_speed_rpm(&spec, &c).unwrap();
        assert!((rpm - 3660.0).abs() < 0.01, "{rpm}");
    }
}
