//! The seed engine's run from rest (starter, then combustion) and what the flywheel-whirl and
//! clutch-whoop examples derive from it: crank speed, twist, flywheel nodding at the probe,
//! steady state, and order spectra (seed 002 §3.6, Figs 4, 5, 11, 12).

use anyhow::Context;
use engine_models::engine::{Combustion, Crankshaft, EngineParts, EngineSpec};
use engine_models::orders::{OrderSpectrum, order_spectrum};
use mbd_core::results::{CsvSink, ResultSink};
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};
use std::f64::consts::PI;
use std::path::Path;

use crate::unwrap::AngleUnwrap;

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
    let c = position + orientation * parts.face_centre;
    let n = orientation * parts.face_normal;
    let p = parts.probe;
    c.x - (n.y * (p.y - c.y) + n.z * (p.z - c.z)) / n.x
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
    match path {
        Some(p) => EngineSpec::from_file(p).map_err(|e| anyhow::anyhow!("{e}")),
        None => Ok(EngineSpec::seed()),
    }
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
    let (mut crank, mut fly) = (AngleUnwrap::default(), AngleUnwrap::default());
    let mut s = Signals::default();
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
        sim.channel_values(&mut channels);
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
    })
}

/// Steady-state measures of a run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SteadyState {
    /// Time after which every engine cycle's mean speed stays within 1 % of the last cycle's,
    /// s: the start of the window analysed.
    pub time_to_steady_state_s: f64,
    /// Mean crank speed over the steady window, rpm.
    pub mean_speed_rpm: f64,
    /// Half the peak-to-peak crank speed over the steady window, rpm.
    pub speed_fluctuation_rpm: f64,
    /// Whole cycles analysed.
    pub cycles: usize,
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
        cycles: cycles.len() - first,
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
