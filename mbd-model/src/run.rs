//! Running a loaded model to its end time: channel selection, progress, and the JSON summary
//! that `mbd run --summary` writes.

use crate::loader::LoadedModel;
use mbd_core::results::ResultSink;
use mbd_core::{Simulation, SimulationError};
use serde::Serialize;
use serde::ser::SerializeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The most output rows a run writes: 1e8 (at a hundred channels of about 20 bytes, 200 GB
/// of CSV; more is a mistake in `end_time` or `output_step`, not a result anyone reads). A
/// model or `mbd run --t-end` asking for more is refused before the run (exit code 2),
/// naming the fields ([`output_rows_error`]).
pub const MAX_OUTPUT_ROWS: f64 = 1e8;

/// The rows a run from `t_start` to `t_end` writes every `output_step` (s): the start's and
/// one per step, the last one at `t_end` (as [`run`] writes them).
pub fn output_rows(t_start: f64, t_end: f64, output_step: f64) -> f64 {
    ((t_end - t_start) / output_step - 1e-9).ceil().max(0.0) + 1.0
}

/// Why a run of `output_rows` rows is refused, if it is: more than [`MAX_OUTPUT_ROWS`].
/// `end` names where the end time comes from (`solver.end_time` or `--t-end`).
pub fn output_rows_error(t_start: f64, t_end: f64, output_step: f64, end: &str) -> Option<String> {
    let rows = output_rows(t_start, t_end, output_step);
    (rows.is_nan() || rows > MAX_OUTPUT_ROWS).then(|| {
        // The least step, rounded up to three significant digits.
        let least = (t_end - t_start) / (MAX_OUTPUT_ROWS - 1.0);
        let unit = 10f64.powf(least.log10().floor() - 2.0);
        format!(
            "{end} = {t_end:e} s with solver.output_step = {output_step:e} s asks for {rows:.3e} \
             output rows, more than the limit of 1e8: lengthen output_step to at least {:.2e} s \
             or shorten the run",
            (least / unit).ceil() * unit
        )
    })
}

/// IDA's counters, summed over restarts.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct SolverStatistics {
    /// Internal steps.
    pub steps: u64,
    /// Residual evaluations (excluding the Jacobian's).
    pub residual_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// Residual evaluations for difference-quotient Jacobians.
    pub linear_residual_evals: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Newton convergence failures.
    pub newton_failures: u64,
    /// Local error test failures.
    pub error_test_failures: u64,
    /// BDF order of the last step.
    pub last_order: i32,
    /// Size of the last step, s.
    pub last_step_s: f64,
}

impl From<mbd_core::ida::Statistics> for SolverStatistics {
    fn from(s: mbd_core::ida::Statistics) -> Self {
        SolverStatistics {
            steps: s.steps,
            residual_evals: s.residual_evals,
            jacobian_evals: s.jacobian_evals,
            linear_residual_evals: s.linear_residual_evals,
            newton_iterations: s.newton_iterations,
            newton_failures: s.newton_failures,
            error_test_failures: s.error_test_failures,
            last_order: s.last_order,
            last_step_s: s.last_step,
        }
    }
}

/// Every channel's value at one time, serialized as an ordered map `name → value`.
#[derive(Debug, Clone, Default)]
pub struct ChannelValues {
    /// Channel names.
    pub names: Vec<String>,
    /// Values, in the order of `names`.
    pub values: Vec<f64>,
}

impl ChannelValues {
    /// The value of channel `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = self.names.iter().position(|n| n == name)?;
        self.values.get(k).copied()
    }
}

impl Serialize for ChannelValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.names.len()))?;
        for (n, v) in self.names.iter().zip(&self.values) {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

/// What `mbd run --summary` writes.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The model file.
    pub model: String,
    /// `"ok"`, `"failed"`, or `"interrupted"` (stopped by a signal, see `interrupted`).
    pub status: &'static str,
    /// Whether the run was stopped by a signal (SIGINT, SIGTERM) before its end time; the
    /// rows up to `t_end_s` are complete.
    pub interrupted: bool,
    /// Why the run failed (with the simulated time), if it did.
    pub error: Option<String>,
    /// Requested end time, s.
    pub t_end_requested_s: f64,
    /// Relative tolerance of the run (`solver.rtol`, or `mbd run --rtol`).
    pub rtol: f64,
    /// Largest step of the run, s (`solver.max_step`, or `mbd run --max-step`; `None`: IDA's
    /// own choice).
    pub max_step_s: Option<f64>,
    /// Simulated time reached, s.
    pub t_end_s: f64,
    /// Output rows written.
    pub rows: usize,
    /// Wall time of the run (assembly and integration), s.
    pub wall_time_s: f64,
    /// Largest `|Φ|` over all constraint equations at the output times.
    pub max_constraint_residual: f64,
    /// Body re-basings done.
    pub rebasings: usize,
    /// Restarts out of the order-1 lock (`Simulation::order_one_restarts`).
    pub order_one_restarts: usize,
    /// Step caps out of the order-1 lock (`Simulation::order_one_caps`).
    pub order_one_caps: usize,
    /// IDA's counters.
    pub statistics: SolverStatistics,
    /// Every channel at the last output time (`time` included).
    pub final_state: ChannelValues,
}

/// Integrate `loaded` from 0 to `t_end` (s), writing the selected channels every
/// `loaded.output_step` into `sink`; `progress` is called with the simulated time after each
/// output. `stop` is polled before each output step and at every residual evaluation
/// ([`Simulation::set_interrupt`]): once it is non-zero (a signal handler stores the signal's
/// number there) the run stops within one residual evaluation, however long the output
/// interval, keeping the rows completed before it (the row being integrated towards is
/// dropped), with `interrupted` set in the summary. Returns the summary and, if the run failed, why. The
/// sink has every row up to the failure or the stop and is finished either way.
pub fn run(
    loaded: &LoadedModel,
    model_name: &str,
    t_end: f64,
    sink: &mut dyn ResultSink,
    stop: &Arc<AtomicUsize>,
    mut progress: impl FnMut(f64),
) -> (RunSummary, Option<SimulationError>) {
    let start = std::time::Instant::now();
    let mut summary = RunSummary {
        model: model_name.to_string(),
        status: "failed",
        error: None,
        interrupted: false,
        t_end_requested_s: t_end,
        rtol: loaded.options.rtol,
        max_step_s: loaded.options.max_step,
        t_end_s: loaded.options.t_start,
        rows: 0,
        wall_time_s: 0.0,
        max_constraint_residual: 0.0,
        rebasings: 0,
        order_one_restarts: 0,
        order_one_caps: 0,
        statistics: SolverStatistics::default(),
        final_state: ChannelValues::default(),
    };
    let mut sim = match Simulation::new(&loaded.model, &loaded.options) {
        Ok(s) => s,
        Err(e) => {
            summary.error = Some(e.to_string());
            summary.wall_time_s = start.elapsed().as_secs_f64();
            let _ = sink.finish();
            return (summary, Some(e));
        }
    };
    crate::accuracy::warn_long_run(&mut sim, loaded.options.rtol, t_end);
    sim.set_interrupt(Arc::clone(stop));
    let names = sim.channel_names();
    let selected = loaded.output.select(&names);
    let selected_names: Vec<String> = selected.iter().map(|&k| names[k].clone()).collect();
    let output_err = |t: f64| move |source| SimulationError::Output { t, source };
    let mut failure = sink.begin(&selected_names).err().map(output_err(sim.t()));
    let (mut row, mut out) = (Vec::new(), Vec::new());
    let t0 = sim.t();
    let h = loaded.output_step;
    let n = output_rows(t0, t_end, h) as usize - 1;
    for i in 0..=n {
        if failure.is_some() {
            break;
        }
        if i > 0 && stop.load(Ordering::Relaxed) != 0 {
            summary.interrupted = true;
            break;
        }
        if i > 0 {
            let t = (t0 + i as f64 * h).min(t_end);
            match sim.advance_to(t) {
                Ok(()) => {}
                Err(SimulationError::Interrupted { .. }) => {
                    summary.interrupted = true;
                    break;
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        sim.channel_values(&mut row);
        summary.max_constraint_residual = summary
            .max_constraint_residual
            .max(sim.constraint_violation());
        out.clear();
        out.extend(selected.iter().map(|&k| row[k]));
        if let Err(e) = sink.record(&out) {
            failure = Some(output_err(sim.t())(e));
            break;
        }
        summary.rows += 1;
        summary.final_state = ChannelValues {
            names: names.clone(),
            values: row.clone(),
        };
        progress(sim.t());
    }
    if let Err(e) = sink.finish()
        && failure.is_none()
    {
        failure = Some(output_err(sim.t())(e));
    }
    summary.t_end_s = summary.final_state.get("time").unwrap_or(t0);
    summary.statistics = sim.statistics().into();
    summary.rebasings = sim.rebasings();
    summary.order_one_restarts = sim.order_one_restarts();
    summary.order_one_caps = sim.order_one_caps();
    summary.wall_time_s = start.elapsed().as_secs_f64();
    match &failure {
        None if summary.interrupted => summary.status = "interrupted",
        None => summary.status = "ok",
        Some(e) => summary.error = Some(e.to_string()),
    }
    (summary, failure)
}
