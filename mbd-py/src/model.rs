//! `mbd._mbd.Model`: a RON model compiled with its overrides, keeping its text so that it
//! can be pickled (to a Dask worker) and reloaded with more overrides (`rtol=`, `max_step=`
//! of a run).

use crate::errors::{ModesError, argument_error, model_error};
use crate::overrides;
use mbd_core::results::History;
use mbd_model::cli::flags;
use mbd_model::modes::At;
use mbd_model::{CheckReport, LoadedModel, Override, Registry, load_str_with, read_model};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A model compiled from RON text with parameter overrides (`docs/model-format.md`).
#[pyclass(frozen, module = "mbd._mbd")]
pub struct Model {
    /// The RON text as read, before the overrides.
    source: String,
    /// The file name the errors and reports use.
    name: String,
    /// The overrides applied to `source`.
    overrides: Vec<Override>,
    /// The compiled model.
    loaded: LoadedModel,
}

/// Compile `source` with `overrides` (GIL released).
fn compile(
    py: Python<'_>,
    source: String,
    name: String,
    overrides: Vec<Override>,
) -> PyResult<Model> {
    let loaded = py.detach(|| load_str_with(&source, &name, &Registry::new(), &overrides));
    match loaded {
        Ok(loaded) => Ok(Model {
            source,
            name,
            overrides,
            loaded,
        }),
        Err(e) => Err(model_error(py, &e)),
    }
}

/// A number of an argument, checked against its range like the `mbd` flag of that name.
fn checked(py: Python<'_>, what: &str, v: f64, allowed: flags::Allowed) -> PyResult<f64> {
    if v.is_finite() && allowed.contains(v) {
        Ok(v)
    } else {
        Err(argument_error(
            py,
            format!("{what} = {v}: out of range, expected a number in {allowed}"),
        ))
    }
}

/// The rows of a run in one buffer, row after row, and the channel names.
fn rows_bytes<'py>(py: Python<'py>, history: &History) -> Bound<'py, PyBytes> {
    let n = history.channels.len();
    let mut bytes = Vec::with_capacity(history.rows.len() * n * 8);
    for row in &history.rows {
        for v in row.iter().take(n) {
            bytes.extend_from_slice(&v.to_ne_bytes());
        }
    }
    PyBytes::new(py, &bytes)
}

#[pymethods]
impl Model {
    /// Load the model file `path` with the overrides `set` (a dict `{path: value}`, a list
    /// of "PATH=VALUE" strings or (path, value) pairs). Raises `ModelError` with the file,
    /// line and column of what is wrong.
    #[staticmethod]
    #[pyo3(signature = (path, set=None))]
    fn load(
        py: Python<'_>,
        path: std::path::PathBuf,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let overrides = overrides::extract(py, set)?;
        let source = py
            .detach(|| read_model(Path::new(&path)))
            .map_err(|e| model_error(py, &e))?;
        compile(py, source, path.display().to_string(), overrides)
    }

    /// Compile the RON text `text` (named `name` in errors) with the overrides `set`.
    #[staticmethod]
    #[pyo3(signature = (text, name="<string>".to_string(), set=None))]
    fn loads(
        py: Python<'_>,
        text: String,
        name: String,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let overrides = overrides::extract(py, set)?;
        compile(py, text, name, overrides)
    }

    /// The file name the model was loaded as.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The RON text as read, before the overrides.
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// The overrides applied, as "PATH=VALUE" strings.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.iter().map(|o| o.to_string()).collect()
    }

    /// The body names, in the model's order.
    #[getter]
    fn bodies(&self) -> Vec<String> {
        self.loaded
            .model
            .bodies()
            .iter()
            .map(|b| b.name.clone())
            .collect()
    }

    /// The model's end time (`solver.end_time`), s.
    #[getter]
    fn end_time(&self) -> f64 {
        self.loaded.end_time
    }

    /// The model's output interval (`solver.output_step`), s.
    #[getter]
    fn output_step(&self) -> f64 {
        self.loaded.output_step
    }

    /// The relative tolerance of its runs (`solver.rtol`).
    #[getter]
    fn rtol(&self) -> f64 {
        self.loaded.options.rtol
    }

    /// This model with more overrides `set` (added to those it has; naming a value twice
    /// is an error, as on the command line).
    #[pyo3(signature = (set))]
    fn with_set(&self, py: Python<'_>, set: &Bound<'_, PyAny>) -> PyResult<Model> {
        let mut all = self.overrides.clone();
        all.extend(overrides::extract(py, Some(set))?);
        compile(py, self.source.clone(), self.name.clone(), all)
    }

    /// What `mbd check` reports, as a dict (`bodies`, `constraints`, `forces`, `dof`,
    /// `gruebler_dof`, `redundant_equations`, `assembly_residual`, `consistent`, `error`,
    /// `help`) with the command's text under `text`. A model that cannot be assembled is
    /// reported (`consistent` False, `error` why), not raised.
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let report = py.detach(|| CheckReport::new(&self.loaded, &self.name));
        let dict = pythonize::pythonize(py, &report)?;
        dict.set_item("text", report.text())?;
        Ok(dict)
    }

    /// Run the model from `solver.t_start` to `t_end` (s; default `solver.end_time`), with
    /// `rtol` and `max_step` (s) short for the overrides `solver.rtol` and
    /// `solver.max_step`. Returns `(channels, rows, summary, error)`: the channel names,
    /// the output rows as float64 bytes row after row, the summary of `mbd run --summary`
    /// as a dict, and the failure message (None after a complete run). Ctrl-C stops the
    /// run; the KeyboardInterrupt is returned in place of `error`, with the rows done kept.
    #[pyo3(signature = (t_end=None, rtol=None, max_step=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        t_end: Option<f64>,
        rtol: Option<f64>,
        max_step: Option<f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let t_end = t_end
            .map(|t| checked(py, "t_end", t, flags::END_TIME))
            .transpose()?;
        let mut extra = Vec::new();
        if let Some(r) = rtol {
            let r = checked(py, "rtol", r, flags::RTOL)?;
            extra.push(Override::new("solver.rtol", r).map_err(|m| argument_error(py, m))?);
        }
        if let Some(h) = max_step {
            let h = checked(py, "max_step", h, flags::TIME_STEP)?;
            extra.push(Override::new("solver.max_step", h).map_err(|m| argument_error(py, m))?);
        }
        let reloaded;
        let loaded = if extra.is_empty() {
            &self.loaded
        } else {
            let mut all = self.overrides.clone();
            all.extend(extra);
            reloaded = compile(py, self.source.clone(), self.name.clone(), all)?;
            &reloaded.loaded
        };
        let end = if t_end.is_some() {
            "t_end"
        } else {
            "solver.end_time"
        };
        let t_end = t_end.unwrap_or(loaded.end_time);
        if let Some(message) = mbd_model::run::output_rows_error(
            loaded.options.t_start,
            t_end,
            loaded.output_step,
            end,
        ) {
            return Err(argument_error(py, message));
        }
        let stop = Arc::new(AtomicUsize::new(0));
        let mut history = History::default();
        let mut signal: Option<PyErr> = None;
        let (summary, failure) = py.detach(|| {
            mbd_model::run::run(loaded, &self.name, t_end, &mut history, &stop, |_| {
                // Python's signal handlers run only with the GIL held: take it for a moment
                // after each row (a no-op off the main thread).
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    signal = Some(e);
                    stop.store(2, Ordering::Relaxed);
                }
            })
        });
        let summary_py = pythonize::pythonize(py, &summary)?;
        let error: Bound<'py, PyAny> = match (failure, signal) {
            (Some(e), _) => {
                let message = format!("{}: simulation failed: {e}", self.name);
                message.into_pyobject(py)?.into_any()
            }
            (None, Some(e)) => e.into_value(py).into_bound(py).into_any(),
            (None, None) => py.None().into_bound(py),
        };
        (
            history.channels.clone(),
            rows_bytes(py, &history),
            summary_py,
            error,
        )
            .into_pyobject(py)
    }

    /// The modes about the static equilibrium (or, with `at_time` (s), about the running
    /// state then; with `spin` also, about the relative equilibrium in the frame turning
    /// with the named joint or motion): the report of `mbd modes --json` as a dict.
    #[pyo3(signature = (at_time=None, spin=None))]
    fn modes<'py>(
        &self,
        py: Python<'py>,
        at_time: Option<f64>,
        spin: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let at = match at_time {
            Some(t) => At::Time(checked(py, "at_time", t, flags::TIME)?),
            None => At::Equilibrium,
        };
        if spin.is_some() && at_time.is_none() {
            return Err(argument_error(
                py,
                "spin= needs at_time= (the running state to linearize about)".to_string(),
            ));
        }
        let report = py.detach(|| {
            mbd_model::modes::analyse_spinning(&self.loaded, &self.name, at, spin.as_deref())
        });
        match report {
            Ok(r) => Ok(pythonize::pythonize(py, &r)?),
            Err(e) => Err(ModesError::new_err(format!("{}: {e}", self.name))),
        }
    }

    /// Pickling: the text, the name and the overrides; unpickling compiles them again.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        let loads = py.get_type::<Model>().getattr("_from_parts")?;
        let args = (this.source.clone(), this.name.clone(), this.overrides());
        (loads, args).into_pyobject(py)
    }

    /// Rebuild a pickled model (see `__reduce__`).
    #[staticmethod]
    fn _from_parts(
        py: Python<'_>,
        source: String,
        name: String,
        overrides: Vec<String>,
    ) -> PyResult<Model> {
        let overrides = overrides
            .iter()
            .map(|s| s.parse::<Override>().map_err(|m| argument_error(py, m)))
            .collect::<PyResult<Vec<_>>>()?;
        compile(py, source, name, overrides)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({:?}, bodies={}, overrides={:?})",
            self.name,
            self.loaded.model.bodies().len(),
            self.overrides()
        )
    }
}
