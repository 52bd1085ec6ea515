//! Sweeps from Python (`mbd-sweep`, the schema of `mbd sweep`; `docs/sweeps.md`): the spec
//! resolved to text that embeds its base's files, its points, one point run from that text
//! (what a Dask task runs on a worker), all points run on this machine's cores, and the
//! table of the command line (`table.csv`, the same digits).
//!
//! Rows cross into Python as JSON text (`mbd_sweep::Row`'s serde form), so that the table is
//! written from the very rows the workers returned.

use crate::errors::{MbdError, argument_error, model_error};
use mbd_sweep::{Point, Row, SweepOptions, SweepSpec, run_point};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A resolved spec from its text (a worker's payload), or a `ModelError`.
fn parse(py: Python<'_>, text: &str) -> PyResult<SweepSpec> {
    let spec = SweepSpec::from_str(text, "<sweep>").map_err(|e| model_error(py, &e))?;
    if !spec.is_resolved() {
        return Err(argument_error(
            py,
            "the sweep text names files it does not embed: resolve it first (mbd.sweep does)"
                .to_string(),
        ));
    }
    Ok(spec)
}

/// The point `index` of `spec`, or an `IndexError`-like `ModelError`.
fn point(py: Python<'_>, spec: &SweepSpec, index: usize) -> PyResult<Point> {
    let points = spec.points();
    let n = points.len();
    points.into_iter().nth(index).ok_or_else(|| {
        argument_error(
            py,
            format!(
                "point {index}: the sweep has {n} points (0 to {})",
                n.saturating_sub(1)
            ),
        )
    })
}

fn row_json(row: &Row) -> PyResult<String> {
    serde_json::to_string(row).map_err(|e| MbdError::new_err(format!("row {}: {e}", row.index)))
}

/// Read the sweep file `path` (or, with `text`, the sweep text, named `name` in errors and
/// with its files relative to the working directory), check it and embed its base's files:
/// the resolved spec as RON text, which runs wherever it is sent.
#[pyfunction]
#[pyo3(signature = (path=None, text=None, name="<string>".to_string()))]
pub fn sweep_resolve(
    py: Python<'_>,
    path: Option<PathBuf>,
    text: Option<String>,
    name: String,
) -> PyResult<String> {
    let (spec, dir) = match (path, text) {
        (Some(p), None) => {
            let spec = SweepSpec::from_file(&p).map_err(|e| model_error(py, &e))?;
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
            (spec, dir)
        }
        (None, Some(t)) => (
            SweepSpec::from_str(&t, &name).map_err(|e| model_error(py, &e))?,
            PathBuf::from("."),
        ),
        _ => {
            return Err(argument_error(
                py,
                "sweep_resolve takes a path or a text".to_string(),
            ));
        }
    };
    let resolved = spec
        .resolve(&dir)
        .map_err(|e| argument_error(py, format!("{e:#}")))?;
    payload(&resolved)
}

/// The resolved spec as the text that travels: RON written with `implicit_some`, so that
/// it reads back (`SweepSpec::to_ron_string` writes `Some((..))` around an embedded engine
/// or clutch description, which the loader's `implicit_some` does not read back); checked
/// to read back equal.
fn payload(spec: &SweepSpec) -> PyResult<String> {
    let text = spec
        .to_ron_string()
        .map_err(|e| MbdError::new_err(format!("writing the resolved sweep: {e:#}")))?;
    match SweepSpec::from_str(&text, "<sweep>") {
        Ok(back) if &back == spec => Ok(text),
        Ok(_) => Err(MbdError::new_err(
            "the resolved sweep does not read back equal to itself".to_string(),
        )),
        Err(e) => Err(MbdError::new_err(format!(
            "the resolved sweep does not read back: {e}"
        ))),
    }
}

/// A point as Python gets it: `(index, id, [(path, value), ...])`.
type PointTuple = (usize, String, Vec<(String, f64)>);

/// The points of the resolved sweep `spec`: `(index, id, [(path, value), ...])`.
#[pyfunction]
pub fn sweep_points(py: Python<'_>, spec: &str) -> PyResult<Vec<PointTuple>> {
    let spec = parse(py, spec)?;
    Ok(spec
        .points()
        .into_iter()
        .map(|p| (p.index, p.id, p.values))
        .collect())
}

/// Run point `index` of the resolved sweep `spec` (GIL released): its row as JSON. Never
/// raises for the run itself: a failed run is a row with its `error`.
#[pyfunction]
pub fn sweep_run_point(py: Python<'_>, spec: &str, index: usize) -> PyResult<String> {
    let spec = parse(py, spec)?;
    let p = point(py, &spec, index)?;
    let row = py.detach(|| run_point(&spec, &p));
    row_json(&row)
}

/// Run every point of the resolved sweep `spec` on `threads` threads of this machine (all
/// its cores by default; GIL released), in memory: the rows as JSON, in point order.
#[pyfunction]
#[pyo3(signature = (spec, threads=None))]
pub fn sweep_run_local(
    py: Python<'_>,
    spec: &str,
    threads: Option<usize>,
) -> PyResult<Vec<String>> {
    let spec = parse(py, spec)?;
    let points = spec.points();
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| MbdError::new_err(format!("starting {threads} threads: {e}")))?;
    let rows: Vec<Row> =
        py.detach(|| pool.install(|| points.par_iter().map(|p| run_point(&spec, p)).collect()));
    rows.iter().map(row_json).collect()
}

/// Run the resolved sweep `spec` into the results folder `out` as `mbd sweep --out` does
/// (resumable: points done there are not run again; `table.csv`, `runs/<id>/`), on `threads`
/// threads (GIL released). Returns the rows as JSON, in point order.
#[pyfunction]
#[pyo3(signature = (spec, out, threads=None))]
pub fn sweep_run_into(
    py: Python<'_>,
    spec: &str,
    out: PathBuf,
    threads: Option<usize>,
) -> PyResult<Vec<String>> {
    let spec = parse(py, spec)?;
    let options = SweepOptions {
        threads,
        ..SweepOptions::default()
    };
    let report = py
        .detach(|| mbd_sweep::run_sweep(&spec, &out, &options))
        .map_err(|e| MbdError::new_err(format!("{e:#}")))?;
    report.rows.iter().map(row_json).collect()
}

/// The table `mbd sweep` writes (`table.csv`) of the rows (JSON, any order) of the resolved
/// sweep `spec`, in point order.
#[pyfunction]
pub fn sweep_table_csv(py: Python<'_>, spec: &str, rows: Vec<String>) -> PyResult<String> {
    let spec = parse(py, spec)?;
    let mut parsed: Vec<Row> = rows
        .iter()
        .map(|r| serde_json::from_str(r).map_err(|e| argument_error(py, format!("a row: {e}"))))
        .collect::<PyResult<_>>()?;
    parsed.sort_by_key(|r| r.index);
    mbd_sweep::sweep::table_csv(&spec, &spec.points(), &parsed)
        .map_err(|e| MbdError::new_err(format!("{e:#}")))
}
