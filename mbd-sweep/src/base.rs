//! Running one point of a resolved spec's base with its overrides: a model file as
//! `mbd run` runs it, or the clutch whoop as `clutch-whoop` runs it. Each run is
//! single-threaded; a sweep runs points side by side.

use crate::spec::{Base, Description};
use engine_models::runs::whirl::{clutch_spec_from_str, engine_spec_from_str, split_overrides};
use engine_models::runs::whoop::{
    WHOOP_RTOL, WhoopCase, clutch_modes, refuse_pedal_timing, run_whoop, summarize,
};
use mbd_core::SimulationOptions;
use mbd_core::results::{History, ResultSink};
use mbd_model::cli::flags::Allowed;
use mbd_model::{Override, Registry};
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// The most output rows a model run inside a sweep keeps in memory for its channel
/// statistics (at a hundred channels, 800 MB): a longer run is refused with the row count.
pub const MAX_KEPT_ROWS: f64 = 1e6;

/// What one run gives: its summary (JSON) and, for a model run asked for channel
/// statistics, its output channels; `error` says why the run failed, if it did (the summary
/// then says what it can).
pub struct BaseRun {
    /// The run's summary: `mbd run --summary`'s or `clutch-whoop`'s `summary.json`.
    pub summary: serde_json::Value,
    /// The output channels, when kept.
    pub history: Option<History>,
    /// Why the run failed.
    pub error: Option<String>,
}

/// A sink that keeps nothing (a run whose channels are not analysed).
struct Discard;

impl ResultSink for Discard {
    fn begin(&mut self, _channels: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn record(&mut self, _values: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
}

/// Run `base` (resolved) with `overrides`, keeping the channels if `keep_channels`.
pub fn run_base(
    base: &Base,
    overrides: &[Override],
    keep_channels: bool,
) -> anyhow::Result<BaseRun> {
    match base {
        Base::Model { file, text } => {
            let text = text
                .as_deref()
                .ok_or_else(|| anyhow::anyhow!("the spec is not resolved (no model text)"))?;
            let name = file.as_deref().unwrap_or("model.ron");
            run_model(text, name, overrides, keep_channels)
        }
        Base::ClutchWhoop { engine, clutch } => {
            run_clutch_whoop(engine.as_ref(), clutch.as_ref(), overrides)
        }
    }
}

fn located(e: mbd_model::LoadError) -> anyhow::Error {
    match e.help_text() {
        Some(h) => anyhow::anyhow!("{e} ({h})"),
        None => anyhow::anyhow!("{e}"),
    }
}

/// A model run from 0 to its `solver.end_time`, as `mbd run` does it.
fn run_model(
    text: &str,
    name: &str,
    overrides: &[Override],
    keep_channels: bool,
) -> anyhow::Result<BaseRun> {
    let loaded =
        mbd_model::load_str_with(text, name, &Registry::new(), overrides).map_err(located)?;
    let t0 = loaded.options.t_start;
    if let Some(e) = mbd_model::run::output_rows_error(
        t0,
        loaded.end_time,
        loaded.output_step,
        "solver.end_time",
    ) {
        anyhow::bail!("{e}");
    }
    let rows = mbd_model::run::output_rows(t0, loaded.end_time, loaded.output_step);
    if keep_channels && rows > MAX_KEPT_ROWS {
        anyhow::bail!(
            "the run writes {rows:.3e} rows, more than the {MAX_KEPT_ROWS:e} a sweep keeps for \
             channel statistics: lengthen solver.output_step"
        );
    }
    let stop = Arc::new(AtomicUsize::new(0));
    let mut history = History::default();
    let mut discard = Discard;
    let sink: &mut dyn ResultSink = if keep_channels {
        &mut history
    } else {
        &mut discard
    };
    let (summary, failure) =
        mbd_model::run::run(&loaded, name, loaded.end_time, sink, &stop, |_| {});
    Ok(BaseRun {
        summary: serde_json::to_value(&summary)?,
        history: keep_channels.then_some(history),
        error: failure.map(|e| e.to_string()),
    })
}

/// Engine speeds of a whoop point, rpm (the range of `clutch-whoop --rpm`).
pub const WHOOP_RPM: Allowed = Allowed::closed(300.0, 8000.0, "rpm");

/// The settings of a whoop point that are not in a description: `case.*` and `run.*`.
struct WhoopSettings {
    case: WhoopCase,
    output_step: f64,
    rtol: f64,
}

fn whoop_settings(overrides: &[Override]) -> anyhow::Result<(WhoopSettings, Vec<Override>)> {
    let mut s = WhoopSettings {
        case: WhoopCase {
            rpm: 3660.0,
            fix: false,
            cycles: 4,
        },
        output_step: 5e-5,
        rtol: WHOOP_RTOL,
    };
    let mut rest = Vec::new();
    let bad = |o: &Override, why: &str| anyhow::anyhow!("{}={}: {why}", o.path, o.value);
    for o in overrides {
        match o.path.as_str() {
            "case.rpm" => {
                s.case.rpm = WHOOP_RPM
                    .parse(&o.value.to_string())
                    .map_err(|e| bad(o, &e))?;
            }
            "case.cycles" => {
                if o.value.fract() != 0.0 || !(1.0..=1000.0).contains(&o.value) {
                    return Err(bad(o, "a whole number of cycles, 1 to 1000"));
                }
                s.case.cycles = o.value as usize;
            }
            "case.fix" => {
                s.case.fix = match o.value {
                    0.0 => false,
                    1.0 => true,
                    _ => return Err(bad(o, "0 (baseline) or 1 (the seed's palliative)")),
                }
            }
            "run.output_step" => {
                s.output_step = mbd_model::cli::flags::time_step(&o.value.to_string())
                    .map_err(|e| bad(o, &e))?;
            }
            "run.rtol" => {
                s.rtol =
                    mbd_model::cli::flags::rtol(&o.value.to_string()).map_err(|e| bad(o, &e))?;
            }
            p if p.starts_with("case.") || p.starts_with("run.") => {
                return Err(bad(
                    o,
                    "a clutch-whoop point takes case.rpm, case.cycles, case.fix, run.output_step \
                     and run.rtol",
                ));
            }
            _ => rest.push(o.clone()),
        }
    }
    let end = s.case.schedule().end;
    if s.output_step > end {
        anyhow::bail!(
            "run.output_step={}: longer than the run ({end} s)",
            s.output_step
        );
    }
    Ok((s, rest))
}

/// The text of a description and its name in errors: embedded, or the bundled one when none
/// is named. A description naming a file whose text is not embedded (an unresolved spec) is
/// an error, not the bundled description in its place.
fn text_of<'a>(
    d: Option<&'a Description>,
    bundled: &'a str,
    name: &'a str,
) -> anyhow::Result<(&'a str, &'a str)> {
    match d {
        Some(d) => match (&d.text, &d.file) {
            (Some(text), file) => Ok((text, file.as_deref().unwrap_or(name))),
            (None, Some(file)) => anyhow::bail!(
                "the description {file} is not embedded: resolve the sweep first (SweepSpec::resolve)"
            ),
            (None, None) => Ok((bundled, name)),
        },
        None => Ok((bundled, name)),
    }
}

/// The clutch whoop at one point, as `clutch-whoop` runs it (without CSV and plots).
fn run_clutch_whoop(
    engine: Option<&Description>,
    clutch: Option<&Description>,
    overrides: &[Override],
) -> anyhow::Result<BaseRun> {
    let (settings, descriptions) = whoop_settings(overrides)?;
    let (engine_sets, clutch_sets) = split_overrides(&descriptions)?;
    refuse_pedal_timing(&clutch_sets)?;
    let (src, file) = text_of(
        engine,
        engine_models::engine::SEED_ENGINE_RON,
        "engine_1_8l.ron",
    )?;
    let spec = engine_spec_from_str(src, file, &engine_sets)?;
    let (src, file) = text_of(
        clutch,
        engine_models::clutch::SEED_CLUTCH_RON,
        "clutch_220mm.ron",
    )?;
    let clutch = clutch_spec_from_str(src, file, &clutch_sets)?;
    let case = WhoopCase {
        fix: settings.case.fix || clutch.fix.is_some(),
        ..settings.case
    };
    let (f_lever, modes) = clutch_modes(&case.clutch(&clutch), &spec)?;
    let options = SimulationOptions {
        rtol: settings.rtol,
        ..Default::default()
    };
    let run = run_whoop(
        &spec,
        &clutch,
        case,
        settings.output_step,
        &options,
        None,
        |_| {},
    )?;
    if let Some(f) = &run.failure {
        return Ok(BaseRun {
            summary: serde_json::json!({
                "engine": spec.name,
                "rpm_governed": case.rpm,
                "fix": case.fix,
                "release_lever_natural_frequency_hz": f_lever,
                "wall_time_s": run.wall_time_s,
                "error": f,
            }),
            history: None,
            error: Some(f.clone()),
        });
    }
    let (summary, _) = summarize(&spec, &run, f_lever, modes)?;
    Ok(BaseRun {
        summary: serde_json::to_value(&summary)?,
        history: None,
        error: None,
    })
}
