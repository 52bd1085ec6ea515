//! `mbd sweep SWEEP.ron --out DIR [--threads N]`: the subcommand the `mbd` binary adds to
//! `mbd_model::cli` ([`command`]).
//!
//! Exit status: 0 every point ran; 1 some points failed (their rows say why; the table is
//! written); 2 bad input (the sweep file, a flag, a results folder of another sweep);
//! 130 / 143 stopped by SIGINT / SIGTERM (the points running finish and are kept, with the
//! table of the points done; a rerun runs the rest).

use crate::spec::SweepSpec;
use crate::sweep::{SweepOptions, run_sweep};
use clap::{Args, FromArgMatches};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The arguments of `mbd sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep file (RON, docs/sweeps.md).
    pub spec: PathBuf,
    /// The results folder: table.csv, runs/<id>/summary.json, spec.ron. Rerunning into it
    /// runs only the points not done.
    #[arg(long)]
    pub out: PathBuf,
    /// Points run at once, 1 to 1024 (default: the machine's cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Print the resolved spec (the base's files embedded) and exit.
    #[arg(long)]
    pub resolved: bool,
}

/// The `sweep` subcommand for `mbd_model::cli::main_with_commands`.
pub fn command() -> mbd_model::cli::ExtraCommand {
    mbd_model::cli::ExtraCommand {
        command: SweepArgs::augment_args(clap::Command::new("sweep").about(
            "Run a parameter sweep (docs/sweeps.md): the points in parallel, one table, resumable",
        )),
        run: Box::new(|m| match SweepArgs::from_arg_matches(m) {
            Ok(a) => sweep(&a),
            Err(e) => e.exit(),
        }),
    }
}

/// Run `mbd sweep` (module docs for the exit status).
pub fn sweep(args: &SweepArgs) -> ExitCode {
    let spec = match SweepSpec::from_file(&args.spec) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{:?}", miette::Report::new(e));
            return ExitCode::from(2);
        }
    };
    let dir = args
        .spec
        .parent()
        .map_or_else(|| PathBuf::from("."), PathBuf::from);
    let spec = match spec.resolve(&dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    if args.resolved {
        return match spec.to_ron_string() {
            Ok(t) => {
                println!("{t}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e:#}");
                ExitCode::from(2)
            }
        };
    }
    let stop = Arc::new(AtomicBool::new(false));
    let signal = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(s, Arc::clone(&stop));
        let _ = signal_hook::flag::register_usize(s, Arc::clone(&signal), s as usize);
    }
    let start = std::time::Instant::now();
    let options = SweepOptions {
        threads: args.threads.map(usize::from),
        progress: true,
        stop: Some(Arc::clone(&stop)),
    };
    let report = match run_sweep(&spec, &args.out, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    for r in report.rows.iter().filter(|r| r.error.is_some()) {
        eprintln!(
            "point {} ({}): {}",
            r.id,
            r.parameters
                .iter()
                .map(|(p, v)| format!("{p}={v}"))
                .collect::<Vec<_>>()
                .join(", "),
            r.error.as_deref().unwrap_or_default()
        );
    }
    println!(
        "{} points: {} run now, {} done before, {} failed{}; {:.1} s wall; table in {}",
        report.rows.len() + report.not_run,
        report.ran,
        report.skipped,
        report.failed,
        if report.not_run > 0 {
            format!(", {} not run (stopped: rerun to finish)", report.not_run)
        } else {
            String::new()
        },
        start.elapsed().as_secs_f64(),
        report.table.display()
    );
    match signal.load(std::sync::atomic::Ordering::Relaxed) {
        0 if report.failed > 0 => ExitCode::from(1),
        0 => ExitCode::SUCCESS,
        s => ExitCode::from(128 + s as u8),
    }
}
