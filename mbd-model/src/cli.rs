//! The `mbd` command line: check, run and analyse RON multibody models.
//!
//! ```text
//! mbd check MODEL.ron [--set PATH=VALUE ...]
//! mbd run MODEL.ron [--set PATH=VALUE ...] [--t-end T] [--rtol R] [--max-step H] [--out results.csv] [--summary summary.json]
//! mbd modes MODEL.ron [--set PATH=VALUE ...] [--at-time T [--spin NAME]] [--json modes.json]
//! mbd sweep SWEEP.ron --out DIR [--threads N]      (added by mbd-cli from mbd-sweep)
//! ```
//!
//! The `mbd` binary is `mbd-cli`'s: it adds `sweep` ([`main_with_commands`]), which needs the
//! engine examples, above this crate.
//!
//! Exit status: 0 success; 1 the model cannot be assembled (`check`), the simulation
//! failed (`run`: the CSV up to the failure is kept), or no equilibrium or modes were found
//! (`modes`); 2 bad input (a model file with an error, a bad argument or one out of its
//! range, an output file that cannot be created or that is the model file or another
//! output); 130 / 143 `run` stopped by SIGINT / SIGTERM (the CSV has every complete row up
//! to then, the summary says `"interrupted": true`).

use crate::modes::At;
use crate::{LoadError, LoadedModel, Override, Registry, load_file_with};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mbd_core::results::CsvSink;
use std::io::IsTerminal;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Parser)]
#[command(
    name = "mbd",
    version,
    about = "Check and run multibody models written in RON (docs/model-format.md)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model and report its bodies, constraints, degrees of freedom, redundant
    /// constraints and assembly residual, without integrating.
    Check {
        /// The model file.
        model: PathBuf,
        /// Set a number of the model before it is checked and compiled, `PATH=VALUE`
        /// (repeatable): `bodies[crank].mass=12.5`, `elements[mount].stiffness.z=2e6`,
        /// `solver.rtol=1e-8` (docs/model-format.md, "Overrides").
        #[arg(long = "set", value_name = "PATH=VALUE", value_parser = flags::set)]
        set: Vec<Override>,
    },
    /// Simulate a model, writing CSV channels as it goes and optionally a JSON summary.
    Run {
        /// The model file.
        model: PathBuf,
        /// End time, s (overrides `solver.end_time`), positive.
        #[arg(long, allow_hyphen_values = true, value_parser = flags::end_time)]
        t_end: Option<f64>,
        /// Set a number of the model before it is checked and compiled, `PATH=VALUE`
        /// (repeatable): `bodies[crank].mass=12.5`, `elements[mount].stiffness.z=2e6`,
        /// `solver.rtol=1e-8` (docs/model-format.md, "Overrides").
        #[arg(long = "set", value_name = "PATH=VALUE", value_parser = flags::set)]
        set: Vec<Override>,
        /// Relative tolerance, in [1e-13, 0.1): short for `--set solver.rtol=R`.
        #[arg(long, allow_hyphen_values = true, value_parser = flags::rtol)]
        rtol: Option<f64>,
        /// Largest step, s, at least 1e-9 s: short for `--set solver.max_step=H`.
        #[arg(long, allow_hyphen_values = true, value_parser = flags::time_step)]
        max_step: Option<f64>,
        /// CSV file (overrides `output.csv`; default `results.csv`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// JSON summary file: solver statistics, wall time, final state, max residual.
        #[arg(long)]
        summary: Option<PathBuf>,
    },
    /// Linearize a model about its static equilibrium (or its running state at a time) and
    /// report the natural frequencies, damping ratios and mode shapes.
    Modes {
        /// The model file.
        model: PathBuf,
        /// Set a number of the model before it is checked and compiled, `PATH=VALUE`
        /// (repeatable): `bodies[crank].mass=12.5`, `elements[mount].stiffness.z=2e6`,
        /// `solver.rtol=1e-8` (docs/model-format.md, "Overrides").
        #[arg(long = "set", value_name = "PATH=VALUE", value_parser = flags::set)]
        set: Vec<Override>,
        /// Run the model to this time (s) and linearize about the running state there,
        /// instead of the static equilibrium; 0 or later.
        #[arg(long, allow_hyphen_values = true, value_parser = flags::time)]
        at_time: Option<f64>,
        /// With --at-time: the joint or motion (marker I on ground) that turns the model
        /// steadily about its marker I's z axis; linearize about that relative equilibrium
        /// in the co-rotating frame (Coriolis and centrifugal terms included).
        #[arg(long, requires = "at_time")]
        spin: Option<String>,
        /// JSON file with every mode: eigenvalue, frequencies, damping ratio, per-body shape
        /// and kinetic-energy fractions.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// Exit status for bad input.
const BAD_INPUT: u8 = 2;
/// Exit status for a model that cannot be assembled or a run that failed.
const FAILED: u8 = 1;

/// A failure outside the model file (arguments, output files, the simulation).
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("{message}")]
struct Failure {
    message: String,
    #[help]
    help: Option<String>,
}

fn report(e: impl miette::Diagnostic + Send + Sync + 'static) {
    eprintln!("{:?}", miette::Report::new(e));
}

fn fail(message: impl Into<String>, help: Option<String>) {
    report(Failure {
        message: message.into(),
        help,
    });
}

/// The `mbd` command line with the user constraints of `registry`: a crate that adds its
/// own joint primitives builds its own `mbd` with a three-line `main` (see
/// `docs/extending.md` and `examples/src/bin/mbd-user.rs`).
pub fn main_with(registry: Registry) -> ExitCode {
    main_with_commands(registry, Vec::new())
}

/// A subcommand added to `mbd` by a crate above this one (`mbd sweep`, from `mbd-sweep`,
/// which needs the engine examples that this crate cannot depend on): its clap command
/// (name, arguments, help) and what runs it with the parsed arguments.
pub struct ExtraCommand {
    /// The subcommand, listed in `mbd --help` after `check`, `run` and `modes`.
    pub command: clap::Command,
    /// Runs the subcommand; its exit status is `mbd`'s.
    pub run: Box<dyn Fn(&clap::ArgMatches) -> ExitCode>,
}

/// [`main_with`] with `extra` subcommands (the `mbd` binary of `mbd-cli` adds `sweep`).
pub fn main_with_commands(registry: Registry, extra: Vec<ExtraCommand>) -> ExitCode {
    use clap::{CommandFactory, FromArgMatches};
    let mut command = Cli::command();
    for e in &extra {
        command = command.subcommand(e.command.clone());
    }
    let matches = command.get_matches();
    // Wrap reports to the terminal's width; unwrapped into files and pipes (logs, tests).
    let wrap = std::io::stderr().is_terminal();
    let _ = miette::set_hook(Box::new(move |_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(wrap).build())
    }));
    if let Some((name, sub)) = matches.subcommand()
        && let Some(e) = extra.iter().find(|e| e.command.get_name() == name)
    {
        return (e.run)(sub);
    }
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match cli.command {
        Command::Check { model, set } => check(&model, &registry, &set),
        Command::Run {
            model,
            mut set,
            t_end,
            rtol,
            max_step,
            out,
            summary,
        } => run(
            &model,
            &registry,
            Overrides {
                t_end,
                set: {
                    // The shorthands are overrides like any other (a clash with a `--set`
                    // of the same value is reported as such).
                    let short = |path: &str, v: Option<f64>| {
                        v.map(|v| Override::new(path, v).expect("a valid path"))
                    };
                    set.extend(short("solver.rtol", rtol));
                    set.extend(short("solver.max_step", max_step));
                    set
                },
            },
            out,
            summary,
        ),
        Command::Modes {
            model,
            set,
            at_time,
            spin,
            json,
        } => modes(&model, &registry, &set, at_time, spin.as_deref(), json),
    }
}

fn load(path: &Path, registry: &Registry, set: &[Override]) -> Result<LoadedModel, ExitCode> {
    load_file_with(path, registry, set).map_err(|e: LoadError| {
        report(e);
        ExitCode::from(BAD_INPUT)
    })
}

/// The widest name column a table pads to, characters: longer names overflow their column
/// rather than widen it (a `{:width$}` width must also stay below 65 536, or formatting
/// panics).
pub const NAME_COLUMN_MAX: usize = 40;

/// The width of a table's name column: the longest of `names` in characters, at most
/// [`NAME_COLUMN_MAX`].
pub fn name_column_width<'a>(names: impl Iterator<Item = &'a str>) -> usize {
    names
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0)
        .min(NAME_COLUMN_MAX)
}

fn check(path: &Path, registry: &Registry, set: &[Override]) -> ExitCode {
    let loaded = match load(path, registry, set) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let report = crate::check::CheckReport::new(&loaded, &path.display().to_string());
    print!("{}", report.text());
    match &report.error {
        None => ExitCode::SUCCESS,
        Some(e) => {
            fail(format!("{}: {e}", path.display()), report.help.clone());
            ExitCode::from(FAILED)
        }
    }
}

/// Refuse, before anything is written, files of which two are the same: an output that is
/// the model file or another output (also through another spelling of the path, a symbolic
/// or a hard link). Each entry is (what the file is, its path); the first is the input.
fn distinct_files(files: &[(&str, &Path)]) -> Result<(), ExitCode> {
    let ids: Vec<Option<FileId>> = files.iter().map(|(_, p)| FileId::of(p)).collect();
    for (b, (what_b, path_b)) in files.iter().enumerate().skip(1) {
        for (a, (what_a, path_a)) in files.iter().enumerate().take(b) {
            if ids[a].is_some() && ids[a] == ids[b] {
                let hint = if a == 0 {
                    format!("writing the {what_b} would overwrite the {what_a}; give another path")
                } else {
                    "the two outputs would overwrite each other; give them different paths"
                        .to_string()
                };
                fail(
                    format!(
                        "the {what_b} {} is the {what_a} {}",
                        path_b.display(),
                        path_a.display()
                    ),
                    Some(hint),
                );
                return Err(ExitCode::from(BAD_INPUT));
            }
        }
    }
    Ok(())
}

/// Which file a path names: an existing file by its device and inode (Unix; elsewhere by
/// its canonical path), a file still to be created by its absolute path, symbolic links in
/// its existing folders resolved.
#[derive(Debug, PartialEq)]
enum FileId {
    Existing(u64, u64),
    Path(PathBuf),
}

impl FileId {
    fn of(path: &Path) -> Option<FileId> {
        #[cfg(unix)]
        if let Ok(m) = std::fs::metadata(path) {
            use std::os::unix::fs::MetadataExt;
            return Some(FileId::Existing(m.dev(), m.ino()));
        }
        // The longest existing folder resolved, the rest (still to be created) by name.
        let abs = std::path::absolute(path).ok()?;
        let parts: Vec<Component> = abs.components().collect();
        for k in (1..=parts.len()).rev() {
            let Ok(mut id) = parts[..k].iter().collect::<PathBuf>().canonicalize() else {
                continue;
            };
            for part in &parts[k..] {
                match part {
                    Component::ParentDir => {
                        id.pop();
                    }
                    Component::CurDir => {}
                    other => id.push(other),
                }
            }
            return Some(FileId::Path(id));
        }
        Some(FileId::Path(abs))
    }
}

fn create(path: &Path, what: &str) -> Result<std::fs::File, ExitCode> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
        && let Err(e) = std::fs::create_dir_all(dir)
    {
        fail(
            format!(
                "cannot create the folder {} for the {what}: {e}",
                dir.display()
            ),
            None,
        );
        return Err(ExitCode::from(BAD_INPUT));
    }
    std::fs::File::create(path).map_err(|e| {
        fail(
            format!("cannot create the {what} {}: {e}", path.display()),
            None,
        );
        ExitCode::from(BAD_INPUT)
    })
}

/// `mbd run`'s overrides: the end time, and the model's numbers (`--set`, `--rtol`,
/// `--max-step`; checked when parsed and again as the model's own values).
struct Overrides {
    t_end: Option<f64>,
    set: Vec<Override>,
}

fn run(
    path: &Path,
    registry: &Registry,
    overrides: Overrides,
    out: Option<PathBuf>,
    summary_path: Option<PathBuf>,
) -> ExitCode {
    let loaded = match load(path, registry, &overrides.set) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let t_end = overrides.t_end.unwrap_or(loaded.end_time);
    if let Some(message) = crate::run::output_rows_error(
        loaded.options.t_start,
        t_end,
        loaded.output_step,
        if overrides.t_end.is_some() {
            "--t-end"
        } else {
            "solver.end_time"
        },
    ) {
        fail(message, None);
        return ExitCode::from(BAD_INPUT);
    }
    let csv_path = out
        .or_else(|| loaded.output.csv.clone())
        .unwrap_or_else(|| PathBuf::from("results.csv"));
    let mut files = vec![("model file", path), ("CSV file", csv_path.as_path())];
    if let Some(p) = &summary_path {
        files.push(("summary file", p));
    }
    if let Err(code) = distinct_files(&files) {
        return code;
    }
    // SIGINT / SIGTERM store their number here; the run stops within one residual evaluation.
    // A second signal while the first is handled ends the process at once (128 + number).
    let stop = Arc::new(AtomicUsize::new(0));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let exit = 128 + signal;
        let registered = signal_hook::flag::register_conditional_shutdown(
            signal,
            exit,
            Arc::new(std::sync::atomic::AtomicBool::new(false)),
        )
        .and_then(|_| {
            signal_hook::flag::register_usize(signal, Arc::clone(&stop), signal as usize)
        });
        if let Err(e) = registered {
            fail(
                format!("cannot install the handler of signal {signal}: {e}"),
                None,
            );
            return ExitCode::from(FAILED);
        }
    }
    let csv_file = match create(&csv_path, "CSV file") {
        Ok(f) => f,
        Err(code) => return code,
    };
    let summary_file = match &summary_path {
        Some(p) => match create(p, "summary file") {
            Ok(f) => Some(f),
            Err(code) => return code,
        },
        None => None,
    };
    let mut sink = CsvSink::new(std::io::BufWriter::new(csv_file));
    let bar = if std::io::stderr().is_terminal() {
        let n = (t_end / loaded.output_step).ceil().max(1.0) as u64;
        let bar = ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} [{elapsed_precise}]")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let h = loaded.output_step;
    let (summary, failure) = crate::run::run(
        &loaded,
        &path.display().to_string(),
        t_end,
        &mut sink,
        &stop,
        |t| {
            bar.set_position((t / h).round() as u64);
            bar.set_message(format!("t = {t:.4} s"));
        },
    );
    bar.finish_and_clear();
    drop(sink);
    let mut code = ExitCode::SUCCESS;
    if let Some(e) = &failure {
        let kept = if summary.rows > 0 {
            format!(
                "results up to t = {} s ({} rows) are in {}",
                summary.t_end_s,
                summary.rows,
                csv_path.display()
            )
        } else {
            format!(
                "no results were computed; {} has the header only",
                csv_path.display()
            )
        };
        fail(
            format!("{}: simulation failed: {e}", path.display()),
            Some(kept),
        );
        code = ExitCode::from(FAILED);
    } else if summary.interrupted {
        let signal = stop.load(Ordering::Relaxed);
        let name = match signal as i32 {
            signal_hook::consts::SIGINT => "SIGINT".to_string(),
            signal_hook::consts::SIGTERM => "SIGTERM".to_string(),
            other => format!("signal {other}"),
        };
        fail(
            format!(
                "{}: interrupted by {name} at t = {} s of {} s",
                path.display(),
                summary.t_end_s,
                t_end
            ),
            Some(format!(
                "the {} complete rows up to then are in {}",
                summary.rows,
                csv_path.display()
            )),
        );
        code = ExitCode::from(u8::try_from(128 + signal).unwrap_or(FAILED));
    } else {
        println!(
            "{}: simulated to t = {} s in {:.3} s wall, {} steps; {} rows in {}; max |Φ| {:.3e}",
            path.display(),
            summary.t_end_s,
            summary.wall_time_s,
            summary.statistics.steps,
            summary.rows,
            csv_path.display(),
            summary.max_constraint_residual
        );
    }
    if let (Some(file), Some(p)) = (summary_file, &summary_path) {
        let written = serde_json::to_writer_pretty(std::io::BufWriter::new(file), &summary);
        if let Err(e) = written {
            fail(
                format!("cannot write the summary {}: {e}", p.display()),
                None,
            );
            return ExitCode::from(FAILED);
        }
    }
    code
}

fn modes(
    path: &Path,
    registry: &Registry,
    set: &[Override],
    at_time: Option<f64>,
    spin: Option<&str>,
    json_path: Option<PathBuf>,
) -> ExitCode {
    let loaded = match load(path, registry, set) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let at = match at_time {
        Some(t) => At::Time(t),
        None => At::Equilibrium,
    };
    if let Some(p) = &json_path
        && let Err(code) = distinct_files(&[("model file", path), ("JSON file", p)])
    {
        return code;
    }
    let json_file = match &json_path {
        Some(p) => match create(p, "JSON file") {
            Ok(f) => Some(f),
            Err(code) => return code,
        },
        None => None,
    };
    let report =
        match crate::modes::analyse_spinning(&loaded, &path.display().to_string(), at, spin) {
            Ok(r) => r,
            Err(e @ crate::modes::ModesError::Spin(_)) => {
                fail(format!("{}: {e}", path.display()), None);
                return ExitCode::from(BAD_INPUT);
            }
            Err(e) => {
                let help = match at {
                    At::Equilibrium => Some(
                        "the static equilibrium needs stiffness against every load; for a running \
                     machine linearize about its motion with --at-time T"
                            .to_string(),
                    ),
                    At::Time(_) => None,
                };
                fail(format!("{}: {e}", path.display()), help);
                return ExitCode::from(FAILED);
            }
        };
    let point = match (at, &report.operating_point.spin) {
        (_, Some(s)) => format!(
            "relative equilibrium at t = {} s, in the frame turning with \"{}\" at {} rad/s",
            report.operating_point.t_s, s.name, s.rate_rad_s
        ),
        (At::Equilibrium, None) => {
            format!("static equilibrium at t = {} s", report.operating_point.t_s)
        }
        (At::Time(_), None) => format!("running state at t = {} s", report.operating_point.t_s),
    };
    for w in &report.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    println!(
        "{}: {} mode{} about the {point} ({} degree{} of freedom)",
        path.display(),
        report.modes.len(),
        if report.modes.len() == 1 { "" } else { "s" },
        report.dof,
        if report.dof == 1 { "" } else { "s" },
    );
    print!("{}", report.table());
    if let (Some(file), Some(p)) = (json_file, &json_path) {
        let written = serde_json::to_writer_pretty(std::io::BufWriter::new(file), &report);
        if let Err(e) = written {
            fail(format!("cannot write {}: {e}", p.display()), None);
            return ExitCode::from(FAILED);
        }
    }
    ExitCode::SUCCESS
}

/// Parse-time checks of numeric command-line flags (clap `value_parser` functions), shared
/// with the example programs: a value outside its range is refused with the range in the
/// message, and clap exits with status 2 naming the flag
/// (`error: invalid value '2' for '--rtol <RTOL>': out of range: 2 is not in [1e-13, 0.1)`).
pub mod flags {
    use crate::loader::{MAX_MAGNITUDE, MAX_RTOL, MIN_RTOL, MIN_TIME_STEP};
    use std::fmt;

    /// An interval of allowed values and their unit.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Allowed {
        /// Lower end.
        pub min: f64,
        /// Whether `min` itself is allowed.
        pub min_included: bool,
        /// Upper end.
        pub max: f64,
        /// Whether `max` itself is allowed.
        pub max_included: bool,
        /// Unit shown after the interval (`""` for a pure number).
        pub unit: &'static str,
    }

    impl Allowed {
        /// `[min, max]`.
        pub const fn closed(min: f64, max: f64, unit: &'static str) -> Self {
            Allowed {
                min,
                min_included: true,
                max,
                max_included: true,
                unit,
            }
        }

        /// `[min, max)`.
        pub const fn half_open(min: f64, max: f64, unit: &'static str) -> Self {
            Allowed {
                max_included: false,
                ..Self::closed(min, max, unit)
            }
        }

        /// `(min, MAX_MAGNITUDE]`: above `min`, up to the largest magnitude a model accepts.
        pub const fn above(min: f64, unit: &'static str) -> Self {
            Allowed {
                min_included: false,
                ..Self::closed(min, MAX_MAGNITUDE, unit)
            }
        }

        /// Whether `v` is allowed (never for a NaN).
        pub fn contains(&self, v: f64) -> bool {
            let low = if self.min_included {
                v >= self.min
            } else {
                v > self.min
            };
            let high = if self.max_included {
                v <= self.max
            } else {
                v < self.max
            };
            low && high
        }

        /// The allowed number in `s`, or why not (with the interval).
        pub fn parse(&self, s: &str) -> Result<f64, String> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| format!("expected a number in {self}"))?;
            if !v.is_finite() {
                return Err(format!(
                    "{s} is not a finite number; expected one in {self}"
                ));
            }
            if !self.contains(v) {
                return Err(format!("out of range: {s} is not in {self}"));
            }
            Ok(v)
        }
    }

    impl fmt::Display for Allowed {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(
                f,
                "{}{}, {}{}",
                if self.min_included { '[' } else { '(' },
                number(self.min),
                number(self.max),
                if self.max_included { ']' } else { ')' },
            )?;
            if !self.unit.is_empty() {
                write!(f, " {}", self.unit)?;
            }
            Ok(())
        }
    }

    /// `v` as people write it: `8000`, `0.1`, `1e-13`, `1e150`.
    pub fn number(v: f64) -> String {
        if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    }

    /// End times, s: positive.
    pub const END_TIME: Allowed = Allowed::above(0.0, "s");
    /// Times, s: 0 or later.
    pub const TIME: Allowed = Allowed::closed(0.0, MAX_MAGNITUDE, "s");
    /// Relative tolerances: [`MIN_RTOL`] up to [`MAX_RTOL`], excluded.
    pub const RTOL: Allowed = Allowed::half_open(MIN_RTOL, MAX_RTOL, "");
    /// Output and largest-step intervals, s: at least [`MIN_TIME_STEP`].
    pub const TIME_STEP: Allowed = Allowed::closed(MIN_TIME_STEP, MAX_MAGNITUDE, "s");

    /// An end time ([`END_TIME`]).
    pub fn end_time(s: &str) -> Result<f64, String> {
        END_TIME.parse(s)
    }

    /// A time ([`TIME`]).
    pub fn time(s: &str) -> Result<f64, String> {
        TIME.parse(s)
    }

    /// A parameter override `PATH=VALUE` ([`crate::overrides`]).
    pub fn set(s: &str) -> Result<crate::Override, String> {
        s.parse()
    }

    /// A relative tolerance ([`RTOL`]).
    pub fn rtol(s: &str) -> Result<f64, String> {
        RTOL.parse(s)
    }

    /// An output or largest-step interval ([`TIME_STEP`]).
    pub fn time_step(s: &str) -> Result<f64, String> {
        TIME_STEP.parse(s)
    }
}
