//! One point of a sweep, run: [`run_point`] never panics and never fails; what went wrong is
//! the row's `error`.

use crate::base::run_base;
use crate::points::Point;
use crate::spec::{OutputSpec, SweepSpec};
use crate::stats::outputs_of;
use mbd_model::Override;
use serde::{Deserialize, Serialize};

/// The result of one point: a row of the table, and the run's full summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The point's index.
    pub index: usize,
    /// The point's id.
    pub id: String,
    /// `(path, value)` of the point's parameters.
    pub parameters: Vec<(String, f64)>,
    /// `(column, value)` per output of the spec; `None` where the run or the output failed.
    pub outputs: Vec<(String, Option<f64>)>,
    /// Why the run, or an output, failed.
    pub error: Option<String>,
    /// Wall time of the point (loading, run, analysis), s.
    pub wall_time_s: f64,
    /// The run's summary (`mbd run --summary`'s or `clutch-whoop`'s `summary.json`);
    /// `null` when the run did not start.
    #[serde(default)]
    pub summary: serde_json::Value,
}

impl Row {
    /// The value of output `name`, if the run gave it.
    pub fn output(&self, name: &str) -> Option<f64> {
        self.outputs
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| *v)
    }
}

/// The message of a caught panic.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// Run `point` of `spec` (resolved: [`SweepSpec::resolve`]): the base with the spec's `set`
/// and the point's values as overrides, then the outputs. A failure at any step (a bad
/// override, a solver failure, a missing output, even a panic) is the row's `error`; the
/// outputs the run did give are kept.
pub fn run_point(spec: &SweepSpec, point: &Point) -> Row {
    let start = std::time::Instant::now();
    let mut row = Row {
        index: point.index,
        id: point.id.clone(),
        parameters: point.values.clone(),
        outputs: spec.outputs.iter().map(|o| (o.name(), None)).collect(),
        error: None,
        wall_time_s: 0.0,
        summary: serde_json::Value::Null,
    };
    let body = || -> anyhow::Result<_> {
        let mut overrides = spec.fixed_overrides().map_err(anyhow::Error::msg)?;
        for (path, value) in &point.values {
            overrides.push(Override::new(path, *value).map_err(anyhow::Error::msg)?);
        }
        let keep = spec
            .outputs
            .iter()
            .any(|o| matches!(o, OutputSpec::Channel { .. }));
        let run = run_base(&spec.base, &overrides, keep)?;
        let outputs = outputs_of(&spec.outputs, &run.summary, run.history.as_ref());
        Ok((run, outputs))
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(body));
    let mut errors = Vec::new();
    match result {
        Ok(Ok((run, outputs))) => {
            if let Some(e) = run.error {
                errors.push(e);
            }
            row.summary = run.summary;
            let run_failed = !errors.is_empty();
            for (k, (_, v)) in outputs.into_iter().enumerate() {
                match v {
                    // A failed run's outputs stay empty (docs/sweeps.md): numbers from a
                    // run cut short would pass for results.
                    Ok(v) if !run_failed => row.outputs[k].1 = Some(v),
                    Ok(_) => {}
                    // A failed run's missing outputs say nothing more than its error.
                    Err(e) if !run_failed => errors.push(e),
                    Err(_) => {}
                }
            }
        }
        Ok(Err(e)) => errors.push(format!("{e:#}")),
        Err(p) => errors.push(format!("the run panicked: {}", panic_message(p.as_ref()))),
    }
    if !errors.is_empty() {
        row.error = Some(errors.join("; "));
    }
    row.wall_time_s = start.elapsed().as_secs_f64();
    row
}
