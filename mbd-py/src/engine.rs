//! The engine examples from Python: `clutch_whoop` (what the `clutch-whoop` binary runs for
//! one speed, with its `summary.json`) through the library the binary calls
//! (`engine_models::runs::whoop`), with the engine and clutch descriptions' overrides
//! (`engine.PATH=VALUE`, `clutch.PATH=VALUE`) located in their files.

use crate::errors::{SimulationError, argument_error, model_error};
use crate::overrides;
use engine_models::clutch::ClutchSpec;
use engine_models::engine::{EngineSpec, SEED_ENGINE_RON};
use engine_models::runs::whirl::split_overrides;
use engine_models::runs::whoop::{
    WHOOP_RTOL, WhoopCase, clutch_modes, refuse_pedal_timing, run_whoop, summarize,
};
use mbd_core::SimulationOptions;
use mbd_model::cli::flags::{self, Allowed};
use mbd_model::{LoadError, Override, apply_overrides_as, read_model};
use pyo3::prelude::*;
use std::path::PathBuf;

/// Engine speeds of the examples, rpm (the `--rpm` range of the example programs).
const RPM: Allowed = Allowed::closed(300.0, 8000.0, "rpm");

/// A description's text and name: the file `path`, or the bundled one.
fn description(
    py: Python<'_>,
    path: Option<PathBuf>,
    bundled: &str,
    name: &str,
) -> PyResult<(String, String)> {
    match path {
        Some(p) => {
            let text = read_model(&p).map_err(|e| model_error(py, &e))?;
            Ok((text, p.display().to_string()))
        }
        None => Ok((bundled.to_string(), name.to_string())),
    }
}

/// The description `text` (named `file`) with `sets` applied, parsed by `parse`; errors are
/// `ModelError`s located in the file.
fn described<T: serde::de::DeserializeOwned>(
    py: Python<'_>,
    text: &str,
    file: &str,
    sets: &[Override],
    parse: impl FnOnce(&str, &str) -> Result<T, LoadError>,
) -> PyResult<T> {
    let text = apply_overrides_as::<T>(text, file, sets).map_err(|e| model_error(py, &e))?;
    parse(&text, file).map_err(|e| model_error(py, &e))
}

/// A number in its range, or a `ModelError` naming the argument and the range.
fn checked(py: Python<'_>, what: &str, v: f64, allowed: Allowed) -> PyResult<f64> {
    if v.is_finite() && allowed.contains(v) {
        Ok(v)
    } else {
        Err(argument_error(
            py,
            format!("{what} = {v}: out of range, expected a number in {allowed}"),
        ))
    }
}

/// The clutch whoop of the seed engine at `rpm` (the `clutch-whoop` binary's run, seed 002
/// §3.6): the engine held at that speed with the clutch release system on its flywheel
/// while the pedal is depressed, held for `cycles` engine cycles and released. Returns the
/// binary's `summary.json` as a dict (lever mode and whoop frequency in Hz, engine orders
/// near it, contact force in N, `whoop_intensity_mm`: the lever response within 10 % of its
/// mode, cable end, mm; solver counters, wall time in s).
///
/// `set`: overrides `engine.PATH=VALUE` / `clutch.PATH=VALUE` (of the pedal only
/// `clutch.pedal.travel`); `engine`, `clutch`: description files instead of the bundled
/// ones; `fix`: the seed's palliative on the lever; `output_step` (s), `rtol`: the solver's.
/// The GIL is released during the run.
#[pyfunction]
#[pyo3(signature = (rpm=3660.0, *, fix=false, cycles=4, set=None, engine=None, clutch=None, output_step=5e-5, rtol=WHOOP_RTOL))]
#[allow(clippy::too_many_arguments)]
pub fn clutch_whoop<'py>(
    py: Python<'py>,
    rpm: f64,
    fix: bool,
    cycles: usize,
    set: Option<&Bound<'py, PyAny>>,
    engine: Option<PathBuf>,
    clutch: Option<PathBuf>,
    output_step: f64,
    rtol: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let rpm = checked(py, "rpm", rpm, RPM)?;
    let rtol = checked(py, "rtol", rtol, flags::RTOL)?;
    if !(1..=1000).contains(&cycles) {
        return Err(argument_error(
            py,
            format!("cycles = {cycles}: out of range, expected 1 to 1000"),
        ));
    }
    let sets = overrides::extract(py, set)?;
    let (engine_sets, clutch_sets) =
        split_overrides(&sets).map_err(|e| argument_error(py, format!("{e:#}")))?;
    refuse_pedal_timing(&clutch_sets).map_err(|e| argument_error(py, format!("{e:#}")))?;
    let (text, file) = description(py, engine, SEED_ENGINE_RON, "engine_1_8l.ron")?;
    let spec: EngineSpec = described(py, &text, &file, &engine_sets, EngineSpec::from_ron)?;
    let (text, file) = description(
        py,
        clutch,
        engine_models::clutch::SEED_CLUTCH_RON,
        "clutch_220mm.ron",
    )?;
    let clutch: ClutchSpec = described(py, &text, &file, &clutch_sets, ClutchSpec::from_ron)?;
    let case = WhoopCase {
        rpm,
        fix: fix || clutch.fix.is_some(),
        cycles,
    };
    let run_length = case.schedule().end;
    let output_step = checked(
        py,
        "output_step",
        output_step,
        Allowed::closed(flags::TIME_STEP.min, run_length, "s"),
    )?;
    let options = SimulationOptions {
        rtol,
        ..Default::default()
    };
    let outcome = py.detach(|| -> anyhow::Result<_> {
        let (f_lever, modes) = clutch_modes(&case.clutch(&clutch), &spec)?;
        let run = run_whoop(&spec, &clutch, case, output_step, &options, None, |_| {})?;
        if let Some(f) = &run.failure {
            anyhow::bail!("{f}");
        }
        Ok(summarize(&spec, &run, f_lever, modes)?.0)
    });
    let summary = outcome.map_err(|e| {
        SimulationError::new_err(format!("clutch whoop at {rpm} rpm failed: {e:#}"))
    })?;
    pythonize::pythonize(py, &summary).map_err(Into::into)
}

/// One order line: order (per crank revolution) and amplitude (half peak to peak, in the
/// signal's unit).
#[derive(serde::Serialize)]
struct OrderLine {
    order: f64,
    amplitude: f64,
}

fn lines(sp: &engine_models::orders::OrderSpectrum) -> Vec<OrderLine> {
    sp.orders
        .iter()
        .zip(&sp.amplitude)
        .map(|(&order, &amplitude)| OrderLine { order, amplitude })
        .collect()
}

/// The order with the largest amplitude.
fn dominant(sp: &engine_models::orders::OrderSpectrum) -> f64 {
    sp.orders
        .iter()
        .zip(&sp.amplitude)
        .fold(
            (0.0, f64::MIN),
            |m, (&o, &a)| if a > m.1 { (o, a) } else { m },
        )
        .0
}

/// What [`flywheel_whirl`] returns: the steady running and the flywheel's motion.
#[derive(serde::Serialize)]
struct WhirlSummary {
    engine: String,
    crankshaft: &'static str,
    t_end_s: f64,
    /// Mean crank speed, speed fluctuation (half and full peak to peak, rpm), time to the
    /// steady state (s) and the whole cycles analysed.
    steady_state: engine_models::runs::whirl::SteadyState,
    /// Flywheel speed orders, rpm.
    torsional_orders_rpm: Vec<OrderLine>,
    dominant_torsional_order: f64,
    /// Twist (flywheel angle minus journal 1's) orders, rad.
    twist_orders_rad: Vec<OrderLine>,
    /// The nodding at the three block-fixed rim probes, mm.
    nodding: engine_models::runs::whirl::Nodding,
    /// Orders of the axial displacement at the probe with the largest nodding, mm.
    nodding_orders_mm: Vec<OrderLine>,
    dominant_nodding_order: f64,
    #[serde(flatten)]
    solver: engine_models::runs::report::SolverReport,
}

/// The flywheel whirl of the seed engine (the `flywheel-whirl` binary's run, seed 002 §3):
/// from rest, the starter then combustion, for `t_end` s; the elastic crankshaft, or the
/// rigid one with `rigid`. Returns the steady running (mean speed and its fluctuation, rpm),
/// the flywheel speed and twist orders, and the nodding at the three rim probes (mm) with
/// its orders, with the solver's counters: the binary's `summary.json` without its plots,
/// modes and seed-figure tables. `set`: `engine.PATH=VALUE` overrides; `engine`: a
/// description file; `weak_cylinder_scale`: cylinder 1's pressure scale. GIL released.
#[pyfunction]
#[pyo3(signature = (t_end=2.0, *, rigid=false, set=None, engine=None, output_step=5e-5, rtol=1e-6, weak_cylinder_scale=1.0))]
#[allow(clippy::too_many_arguments)]
pub fn flywheel_whirl<'py>(
    py: Python<'py>,
    t_end: f64,
    rigid: bool,
    set: Option<&Bound<'py, PyAny>>,
    engine: Option<PathBuf>,
    output_step: f64,
    rtol: f64,
    weak_cylinder_scale: f64,
) -> PyResult<Bound<'py, PyAny>> {
    use engine_models::engine::{Combustion, Crankshaft};
    use engine_models::runs::whirl::{
        CAPTURE_S, build_engine, nodding, orders_of, run_engine, steady_state,
    };
    let t_end = checked(py, "t_end", t_end, Allowed::closed(0.0, 1000.0, "s")).and_then(|t| {
        (t > 0.0).then_some(t).ok_or_else(|| {
            argument_error(py, "t_end = 0: out of range, expected (0, 1000] s".into())
        })
    })?;
    let rtol = checked(py, "rtol", rtol, flags::RTOL)?;
    let output_step = checked(
        py,
        "output_step",
        output_step,
        Allowed::closed(flags::TIME_STEP.min, t_end, "s"),
    )?;
    let scale = checked(
        py,
        "weak_cylinder_scale",
        weak_cylinder_scale,
        Allowed::closed(0.0, 2.0, ""),
    )?;
    let sets = overrides::extract(py, set)?;
    let (engine_sets, clutch_sets) =
        split_overrides(&sets).map_err(|e| argument_error(py, format!("{e:#}")))?;
    if let Some(o) = clutch_sets.first() {
        return Err(argument_error(
            py,
            format!(
                "set {}: flywheel_whirl runs no clutch (clutch_whoop does)",
                o.path
            ),
        ));
    }
    let (text, file) = description(py, engine, SEED_ENGINE_RON, "engine_1_8l.ron")?;
    let spec: EngineSpec = described(py, &text, &file, &engine_sets, EngineSpec::from_ron)?;
    let shaft = if rigid {
        Crankshaft::Rigid
    } else {
        Crankshaft::Elastic
    };
    let options = SimulationOptions {
        rtol,
        ..Default::default()
    };
    // The run writes its channels as CSV; here to a scratch file, removed afterwards.
    let csv = std::env::temp_dir().join(format!(
        "mbd-flywheel-whirl-{}-{:?}.csv",
        std::process::id(),
        std::thread::current().id()
    ));
    let outcome = py.detach(|| -> anyhow::Result<WhirlSummary> {
        let mut combustion = Combustion::seed(spec.n_cylinders()).map_err(anyhow::Error::msg)?;
        combustion.scale[0] = scale;
        let (model, parts) = build_engine(&spec, shaft, &combustion, 0.0, |_, _| Ok(()))?;
        let run = run_engine(
            &model,
            &parts,
            &options,
            t_end,
            output_step,
            &csv,
            &["gas", "main_bearing", "starter", "petroff"],
            (t_end - CAPTURE_S).max(0.0),
            |_| {},
        );
        let _ = std::fs::remove_file(&csv);
        let run = run?;
        if let Some(f) = &run.failure {
            anyhow::bail!("{f}");
        }
        let s = &run.signals;
        let st = steady_state(s, spec.ignition_time).ok_or_else(|| {
            anyhow::anyhow!("the run never reached a steady speed: run longer (t_end)")
        })?;
        let fly_rpm: Vec<f64> = s
            .flywheel_speed
            .iter()
            .map(|w| w * 30.0 / std::f64::consts::PI)
            .collect();
        let torsion = orders_of(s, &fly_rpm, &st)?;
        let twist = orders_of(s, &s.twist, &st)?;
        let nod = nodding(s, &st);
        let probe_mm: Vec<f64> = s.probes[nod.probe].iter().map(|x| x * 1e3).collect();
        let nod_orders = orders_of(s, &probe_mm, &st)?;
        Ok(WhirlSummary {
            engine: spec.name.clone(),
            crankshaft: if rigid { "rigid" } else { "elastic" },
            t_end_s: t_end,
            steady_state: st,
            dominant_torsional_order: dominant(&torsion),
            torsional_orders_rpm: lines(&torsion),
            twist_orders_rad: lines(&twist),
            nodding: nod,
            dominant_nodding_order: dominant(&nod_orders),
            nodding_orders_mm: lines(&nod_orders),
            solver: engine_models::runs::report::SolverReport::new(
                &run.statistics,
                run.wall_time_s,
            ),
        })
    });
    let summary = outcome.map_err(|e| {
        SimulationError::new_err(format!("flywheel whirl to {t_end} s failed: {e:#}"))
    })?;
    pythonize::pythonize(py, &summary).map_err(Into::into)
}
