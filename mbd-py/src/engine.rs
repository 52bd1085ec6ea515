//! The engine examples from Python: `clutch_whoop` (what the `clutch-whoop` binary runs for
//! one speed, with its `summary.json`) through the library the binary calls
//! (`engine_models::runs::whoop`), with the engine and clutch descriptions' overrides
//! (`engine.PATH=VALUE`, `clutch.PATH=VALUE`) located in their files.

use crate::errors::{SimulationError, argument_error, model_error};
use crate::overrides;
use engine_models::clutch::ClutchSpec;
use engine_models::engine::{EngineSpec, SEED_ENGINE_RON};
use engine_models::runs::whoop::{
    WHOOP_RTOL, WhoopCase, clutch_modes, refuse_pedal_timing, run_whoop, summarize,
    whoop_intensity,
};
use engine_models::runs::whirl::split_overrides;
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
/// near it, contact force in N, solver counters, wall time in s) with
/// `whoop_intensity_mm`: the lever response within 10 % of its mode, cable end, mm.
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
        let (summary, est) = summarize(&spec, &run, f_lever, modes)?;
        Ok((summary, whoop_intensity(&est, f_lever)))
    });
    let (summary, intensity) = outcome.map_err(|e| {
        SimulationError::new_err(format!("clutch whoop at {rpm} rpm failed: {e:#}"))
    })?;
    let dict = pythonize::pythonize(py, &summary)?;
    dict.set_item("whoop_intensity_mm", intensity)?;
    Ok(dict)
}
