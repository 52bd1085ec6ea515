//! A whole sweep into a results folder, in parallel and resumable.
//!
//! ```text
//! DIR/spec.ron                 the resolved spec (a rerun with another spec is refused)
//! DIR/runs/<id>/summary.json   each run's summary
//! DIR/runs/<id>/row.json       its row (parameters, outputs, error, wall time): written last,
//!                              it marks the point done
//! DIR/table.csv                one row per point, in point order
//! ```
//!
//! Points run side by side on a rayon pool of `threads` threads (each run single-threaded).
//! A point whose `row.json` is in DIR is not run again: a sweep killed part way keeps the
//! points it finished, and its rerun runs only the rest. The table is written at the end in
//! point order from the rows on disk, so that it does not depend on the order the points
//! finished in: every column but the last, `wall_time_s`, is the same byte for byte whatever
//! the threads. Numbers are written shortest round-trip (`{}` of `f64`, `{:e}` outside
//! 1e-4..1e15), so the table reads back to the same `f64`.

use crate::points::Point;
use crate::run::{Row, run_point};
use crate::spec::SweepSpec;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// How a sweep runs.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Points run at once (threads of the pool); `None`: the machine's cores.
    pub threads: Option<usize>,
    /// Draw a progress bar on the terminal (stderr).
    pub progress: bool,
    /// Once set (a signal handler's flag), no further point starts; the points running
    /// finish and are kept, and the table of the points done is written.
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Every point's row that is done, in point order (those of earlier runs included).
    pub rows: Vec<Row>,
    /// Points run now.
    pub ran: usize,
    /// Points found done in the folder and not run again.
    pub skipped: usize,
    /// Points not run because the sweep was stopped.
    pub not_run: usize,
    /// Rows with an error.
    pub failed: usize,
    /// The table written.
    pub table: PathBuf,
}

/// A number as the table writes it: shortest round-trip, exponent form outside 1e-4..1e15.
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| anyhow::anyhow!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .map_err(|e| anyhow::anyhow!("renaming {} to {}: {e}", tmp.display(), path.display()))
}

/// The folder's record of its spec, checked against `spec_text`: a fresh folder gets it; a
/// folder of another spec, or a non-empty folder that is no sweep's, is refused.
fn claim_folder(dir: &Path, spec: &SweepSpec, spec_text: &str) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir.join("runs"))
        .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.join("runs").display()))?;
    let record = dir.join("spec.ron");
    match std::fs::read_to_string(&record) {
        Ok(old) if old == spec_text => Ok(()),
        Ok(old) => {
            let old_hash = SweepSpec::from_str(&old, &record.display().to_string())
                .ok()
                .and_then(|s| s.hash().ok())
                .unwrap_or_else(|| "unreadable".into());
            anyhow::bail!(
                "{} holds the results of another sweep (spec {old_hash}; this one is {}): its \
                 points would not be this sweep's. Give another --out, or remove the folder to \
                 start again",
                dir.display(),
                spec.hash()?
            )
        }
        Err(_) => {
            let other = std::fs::read_dir(dir)?
                .filter_map(Result::ok)
                .any(|e| e.file_name() != "runs");
            let runs = std::fs::read_dir(dir.join("runs"))?.next().is_some();
            if other || runs {
                anyhow::bail!(
                    "{} is not empty and holds no sweep (no spec.ron): give an empty or new \
                     folder",
                    dir.display()
                );
            }
            write_atomic(&record, spec_text)
        }
    }
}

/// The row of a point done in an earlier run, if its `row.json` is there (the summary read
/// back beside it).
fn done_row(dir: &Path, point: &Point) -> Option<Row> {
    let folder = dir.join("runs").join(&point.id);
    let mut row: Row =
        serde_json::from_str(&std::fs::read_to_string(folder.join("row.json")).ok()?).ok()?;
    if row.index != point.index || row.parameters != point.values {
        return None;
    }
    row.summary = std::fs::read_to_string(folder.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(serde_json::Value::Null);
    Some(row)
}

/// Write a finished point: its summary, then its row (which marks it done).
fn record_row(dir: &Path, row: &Row) -> anyhow::Result<()> {
    let folder = dir.join("runs").join(&row.id);
    std::fs::create_dir_all(&folder)
        .map_err(|e| anyhow::anyhow!("creating {}: {e}", folder.display()))?;
    write_atomic(
        &folder.join("summary.json"),
        &serde_json::to_string_pretty(&row.summary)?,
    )?;
    let bare = Row {
        summary: serde_json::Value::Null,
        ..row.clone()
    };
    write_atomic(
        &folder.join("row.json"),
        &serde_json::to_string_pretty(&bare)?,
    )
}

/// The table of `rows` (in point order) as CSV: `index, id`, the parameters, the outputs,
/// `error`, `wall_time_s`; an empty cell where a value is missing.
pub fn table_csv(spec: &SweepSpec, points: &[Point], rows: &[Row]) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["index".to_string(), "id".to_string()];
    if let Some(p) = points.first() {
        header.extend(p.values.iter().map(|(path, _)| path.clone()));
    }
    header.extend(spec.outputs.iter().map(|o| o.name()));
    header.extend(["error".to_string(), "wall_time_s".to_string()]);
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.index.to_string(), r.id.clone()];
        rec.extend(r.parameters.iter().map(|(_, v)| format_number(*v)));
        rec.extend(
            r.outputs
                .iter()
                .map(|(_, v)| v.map(format_number).unwrap_or_default()),
        );
        rec.push(r.error.clone().unwrap_or_default());
        rec.push(format!("{:.3}", r.wall_time_s));
        w.write_record(&rec)?;
    }
    Ok(String::from_utf8(w.into_inner()?)?)
}

/// Run every point of `spec` not yet done in `out_dir` (module docs), `spec` resolved
/// ([`SweepSpec::resolve`]). Errors only for the folder (another sweep's, not writable) or an
/// unresolved spec; a failed point is a row with its error.
pub fn run_sweep(
    spec: &SweepSpec,
    out_dir: &Path,
    options: &SweepOptions,
) -> anyhow::Result<SweepReport> {
    anyhow::ensure!(
        spec.is_resolved(),
        "the spec is not resolved: SweepSpec::resolve embeds its files first"
    );
    let spec_text = spec.to_ron_string()?;
    claim_folder(out_dir, spec, &spec_text)?;
    let points = spec.points();
    let mut done: Vec<Option<Row>> = points.iter().map(|p| done_row(out_dir, p)).collect();
    let todo: Vec<&Point> = points
        .iter()
        .zip(&done)
        .filter(|(_, d)| d.is_none())
        .map(|(p, _)| p)
        .collect();
    let skipped = points.len() - todo.len();
    let threads = options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|k| format!("mbd-sweep-{k}"))
        .build()?;
    let bar = if options.progress {
        let b = ProgressBar::new(todo.len() as u64);
        b.set_style(ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points, {elapsed} ({eta} left) {msg}",
        )?);
        if skipped > 0 {
            b.set_message(format!("({skipped} done before)"));
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let stopped = |o: &SweepOptions| o.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed));
    let fresh: Vec<anyhow::Result<Option<Row>>> = pool.install(|| {
        todo.par_iter()
            .map(|p| {
                if stopped(options) {
                    return Ok(None);
                }
                let row = run_point(spec, p);
                record_row(out_dir, &row)?;
                bar.inc(1);
                Ok(Some(row))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut ran = 0;
    for (p, r) in todo.iter().zip(fresh) {
        if let Some(row) = r? {
            done[p.index] = Some(row);
            ran += 1;
        }
    }
    let rows: Vec<Row> = done.into_iter().flatten().collect();
    let table = out_dir.join("table.csv");
    write_atomic(&table, &table_csv(spec, &points, &rows)?)?;
    Ok(SweepReport {
        failed: rows.iter().filter(|r| r.error.is_some()).count(),
        not_run: points.len() - rows.len(),
        rows,
        ran,
        skipped,
        table,
    })
}
