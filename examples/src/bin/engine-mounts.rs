//! An inline engine on its mounts, by default the seed-000 inline six on its three mounts
//! (Hoffman & Dowling 2001, Figs 1-4): the fully coupled model (FCM) and the one-way coupled
//! model (OWCM), the perfect and the imperfect engine (Table 5), at one operating point; the
//! mount forces' order spectra and their third-order low-passed time histories (also with the
//! other parameter set), the FCM/OWCM difference per order, the perfect/imperfect ratio and
//! both energy balances. Writes `summary.json`, `mount_forces.csv` and PNG plots.
//!
//! `cargo run --release --bin engine-mounts -- --out DIR [--rpm 1200 --load 2061]
//! [--params optimized|original] [--plot fcm|owcm|perfect|imperfect] [--engine FILE.ron]
//! [--set PATH=VALUE]`

use anyhow::Context;
use clap::{Parser, ValueEnum};
use engine_models::block::MountSpec;
use engine_models::mounted::run::{MountRun, RunOptions, run_fcm, run_owcm};
use engine_models::mounted::{Calibration, MountedEngineSpec, OperatingPoint, Params, Variant};
use engine_models::mounts::identify::InertiaBounds;
use engine_models::mounts::report::{ModalReport, ModeReport, modal_report_with};
use engine_models::orders::{OrderComponent, OrderSpectrum};
use engine_models::runs::mounts::{AXES, max_relative_difference, spectra};
use mbd_model::cli::flags::Allowed;
use mbd_plot::mounts::{GridKind, grid_plot, order_cells, time_cells};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Load torques any engine description may be run at, N m (a small engine's part load to a
/// large diesel's peak torque); a description's own range is narrower ([`engine_range`]).
const LOAD: Allowed = Allowed::closed(1.0, 20000.0, "N m");

/// Crank speeds any engine description may be run at, rpm (a large diesel's idle to a car
/// engine's limit); a description's own range is narrower ([`engine_range`]).
const RPM: Allowed = Allowed::closed(100.0, 10000.0, "rpm");

/// The speeds and loads `spec` may be run at, rpm and N m: from half its lowest operating
/// point's speed (a heavy-duty diesel's idle is about half its peak-torque speed) to 1.1
/// times its highest (above rated speed), and from 5 % to 150 % of its largest
/// operating-point torque. The bundled six: 600-2310 rpm, 103-3092 N m.
fn engine_range(spec: &MountedEngineSpec) -> ((f64, f64), (f64, f64)) {
    let rpm = |f: fn(f64, f64) -> f64, start: f64| {
        spec.operating_points.iter().map(|p| p.rpm).fold(start, f)
    };
    let torque = spec
        .operating_points
        .iter()
        .map(|p| p.torque)
        .fold(0.0, f64::max);
    (
        (0.5 * rpm(f64::min, f64::INFINITY), 1.1 * rpm(f64::max, 0.0)),
        (0.05 * torque, 1.5 * torque),
    )
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ParamsArg {
    Optimized,
    Original,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PlotArg {
    /// The FCM, imperfect engine.
    Fcm,
    /// The OWCM, imperfect engine.
    Owcm,
    /// The FCM, perfect engine.
    Perfect,
    /// The FCM, imperfect engine (as `fcm`).
    Imperfect,
}

#[derive(Parser)]
#[command(
    about = "An inline engine on its mounts (the seed 000 six by default): FCM and OWCM mount forces, summary.json, CSV, PNG plots"
)]
struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/engine-mounts")]
    out: PathBuf,
    /// Engine description (RON, `engine_models::mounted::MountedEngineSpec`, any cylinder
    /// count and mounts; docs/engine-mounts.md); the bundled seed-000 six,
    /// `engine-models/models/six_cylinder_12_7l.ron`, by default.
    #[arg(long)]
    engine: Option<PathBuf>,
    /// Set a number of the engine description, `PATH=VALUE` (repeatable):
    /// `dynamometer.speed_gain=20`, `optimized.mounts[mount_front].stiffness[2]=1.0e7`
    /// (docs/model-format.md, "Overrides").
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = mbd_model::cli::flags::set)]
    set: Vec<mbd_model::Override>,
    /// Crank speed, rpm (default: the description's first operating point, 1200 for the
    /// bundled six; the charge is that of the nearest operating point; the description's
    /// range: half its lowest operating point's speed to 1.1 times its highest, 600-2310 rpm
    /// for the bundled six).
    #[arg(long, allow_hyphen_values = true, value_parser = |s: &str| RPM.parse(s))]
    rpm: Option<f64>,
    /// Load torque, N m (default: the operating point's, 2061 at 1200 rpm, 1640 at 2100 for
    /// the bundled six; the description's range: 5-150 % of its largest operating-point
    /// torque).
    #[arg(long, allow_hyphen_values = true, value_parser = |s: &str| LOAD.parse(s))]
    load: Option<f64>,
    /// Table 1-2 parameter set.
    #[arg(long, value_enum, default_value_t = ParamsArg::Optimized)]
    params: ParamsArg,
    /// Which case the single-case spectrum plot draws.
    #[arg(long, value_enum, default_value_t = PlotArg::Fcm)]
    plot: PlotArg,
    /// Engine cycles run before the analysis window (the mount modes' start-up transient):
    /// the damped ones, then the `--shooting-cycles` (so more than those, unless they are 0).
    #[arg(long, default_value_t = RunOptions::default().settle_cycles, allow_hyphen_values = true, value_parser = examples::flags::count(0..=1000))]
    settle_cycles: usize,
    /// Engine cycles analysed.
    #[arg(long, default_value_t = RunOptions::default().cycles, allow_hyphen_values = true, value_parser = examples::flags::count(examples::flags::CYCLES))]
    cycles: usize,
    /// Output points per engine cycle (720°), even: the spectra's and the energy integrals'
    /// sampling.
    #[arg(long, default_value_t = RunOptions::default().points_per_cycle, allow_hyphen_values = true, value_parser = examples::flags::count(8..=14_400))]
    points_per_cycle: usize,
    /// The settling damper's rate, 1/s (mass-proportional damping on the block during the
    /// damped settling cycles only, `engine_models::mounted::run`; 0 for none).
    #[arg(long, default_value_t = RunOptions::default().settling_damping, allow_hyphen_values = true, value_parser = examples::flags::settling_damping)]
    settling_damping: f64,
    /// The settling dynamometer's gain, as a multiple of the dynamometer's own: a
    /// speed-proportional torque on the crank during the damped settling only, so that the
    /// crank speed settles in tens of milliseconds (`engine_models::mounted::run`; 0 for none).
    #[arg(long, default_value_t = RunOptions::default().settling_speed_gain, allow_hyphen_values = true, value_parser = examples::flags::settling_speed_gain)]
    settling_speed_gain: f64,
    /// Of the settling cycles, the last ones run as shooting iterations: the block moved to
    /// the periodic state's estimate at the end of each (`engine_models::mounted::shooting`;
    /// 0 for none, fewer than `--settle-cycles` otherwise).
    #[arg(long, default_value_t = RunOptions::default().shooting_cycles, allow_hyphen_values = true, value_parser = examples::flags::count(0..=1000))]
    shooting_cycles: usize,
    /// IDA's relative tolerance.
    #[arg(long, default_value_t = RunOptions::default().rtol, allow_hyphen_values = true, value_parser = examples::flags::rtol)]
    rtol: f64,
    /// IDA's relative tolerance for the first half of the damped settling cycles, while the
    /// settling aids are at or above half their rate (then `--rtol`; `engine_models::mounted::run`);
    /// the value of `--rtol` (or any tighter) for `--rtol` throughout.
    #[arg(long, default_value_t = RunOptions::default().settle_rtol, allow_hyphen_values = true, value_parser = examples::flags::rtol)]
    settle_rtol: f64,
    /// Fit Table 1's moments Ixx, Iyy, Izz too (factors within 0.8-1.2, the spread of
    /// Table 1's own two sets), along with the mount positions; the runs then use the fitted
    /// inertia with the identified positions (`engine_models::mounts::identify`).
    #[arg(long)]
    fit_inertia: bool,
    /// Threads the five runs share (0: one per run, all at once: on two cores, two threads
    /// run the five equal runs in three rounds, the last with a core idle; five share the
    /// cores throughout).
    #[arg(long, default_value_t = 0, value_parser = examples::flags::count(0..=64))]
    threads: usize,
    /// Mount positions of the running engine: identified from the description's measured
    /// modal frequencies (its `modal_test`: Table 3 for the bundled six;
    /// `engine_models::mounts::report`), or as chosen in the description. Default:
    /// identified when the description has a modal test, else chosen.
    #[arg(long, value_enum)]
    mounts: Option<MountsArg>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum MountsArg {
    Identified,
    Chosen,
}

/// Eq 2 of seed 000 between two runs, mean removed, at the two bandwidths.
#[derive(serde::Serialize)]
struct Correlation {
    /// Low-passed at the third order (the seed's Table 6 "≤ 3rd order").
    order_3: f64,
    /// Every order analysed (to the sixth).
    order_6: f64,
}

fn correlation(a: &Case, b: &Case) -> anyhow::Result<Correlation> {
    Ok(Correlation {
        order_3: engine_models::runs::mounts::correlation(&a.spectra, &b.spectra, 3.0)?,
        order_6: engine_models::runs::mounts::correlation(&a.spectra, &b.spectra, 6.0)?,
    })
}

/// Per mount, direction and order: amplitude and phase, N and rad.
type OrderTable = BTreeMap<String, BTreeMap<String, Vec<OrderComponent>>>;

fn order_table(names: &[String], s: &[[OrderSpectrum; 3]]) -> OrderTable {
    names
        .iter()
        .zip(s)
        .map(|(n, m)| {
            (
                n.clone(),
                AXES.iter()
                    .zip(m)
                    .map(|(a, sp)| (a.to_string(), sp.components()))
                    .collect(),
            )
        })
        .collect()
}

#[derive(serde::Serialize)]
struct EnergySummary {
    /// FCM (imperfect engine): residual relative to the gas work.
    residual_relative: f64,
    /// OWCM (imperfect engine): residual relative to the gas work.
    owcm_residual_relative: f64,
    /// The OWCM: work of the applied reactions on the moving block, J.
    owcm_reaction_work_j: f64,
    fcm: engine_models::mounted::run::EnergyBalance,
    owcm: engine_models::mounted::run::EnergyBalance,
    fcm_perfect: engine_models::mounted::run::EnergyBalance,
}

#[derive(serde::Serialize)]
struct Calibrated {
    fuel_mg_per_cycle: f64,
    peak_pressure_mpa: f64,
    peak_angle_deg: f64,
    pressure_scale_imperfect: Vec<f64>,
}

#[derive(serde::Serialize)]
struct Summary {
    engine: String,
    params: Params,
    rpm: f64,
    load_n_m: f64,
    mean_speed_rpm: f64,
    calibration: Calibrated,
    /// The quiescent modes at the mount positions run (six: frequency, damping ratio,
    /// force signature per mount).
    modes: Vec<ModeReport>,
    /// Eq 1 against Table 3's measured frequencies at the identified positions (a fit; none
    /// without a modal test).
    modal_frequency_rms_error: Option<f64>,
    /// Eq 1 against Table 4's measured damping (`ζ f`) at the identified positions (a
    /// prediction; none without a modal test).
    modal_damping_rms_error: Option<f64>,
    /// Mount positions identified from Table 3 (the parameter set run), m (none without a
    /// modal test).
    identified_mount_positions_m: Option<BTreeMap<String, [f64; 3]>>,
    /// Which positions the running engine used: "identified" or "chosen".
    mount_positions_run: &'static str,
    /// The modal comparison in full, for both parameter sets (chosen and identified
    /// positions, bounds, coordinates on a bound).
    modal: BTreeMap<String, ModalReport>,
    /// Eq 2, FCM against OWCM (imperfect engine).
    fcm_owcm_correlation: Correlation,
    /// Eq 2, the parameter set run against the other (FCM, imperfect engine).
    params_correlation: Correlation,
    /// FCM, imperfect engine: per mount, direction, order (N, rad).
    mount_force_orders: OrderTable,
    /// Every case: `fcm_imperfect`, `fcm_perfect`, `owcm_imperfect`, `owcm_perfect`, and
    /// `fcm_imperfect_<other set>`.
    mount_force_orders_by_case: BTreeMap<String, OrderTable>,
    /// Per order: `max |c_fcm − c_owcm| / max |c_fcm|` over the mount channels (nine for
    /// three mounts), imperfect engine.
    fcm_owcm_max_difference: BTreeMap<String, f64>,
    /// The same for the perfect engine.
    fcm_owcm_max_difference_perfect: BTreeMap<String, f64>,
    /// FCM order 1: the perfect engine's amplitude over the imperfect's, per channel, and
    /// the ratio of the RMS over the mount channels.
    perfect_over_imperfect_order1: PerfectRatio,
    energy_balance: EnergySummary,
    /// Per case: the run's wall time and IDA's counters (the OWCM: of its crank train on
    /// the fixed block).
    runs: BTreeMap<String, RunStatistics>,
    /// When each part of the work was done, s from the start (the parts overlap: a run
    /// starts as soon as its set's mount positions and its calibration are ready).
    wall_time_marks_s: WallTimeMarks,
    wall_time_s: f64,
    simulated_s: f64,
}

#[derive(serde::Serialize)]
struct RunStatistics {
    wall_time_s: f64,
    simulated_s: f64,
    steps: u64,
    jacobians: u64,
    newton_iterations: u64,
    error_test_failures: u64,
    /// The largest mount-force change of each shooting correction, N (none without
    /// shooting): how far from periodic each cycle boundary still was.
    shooting_corrections_n: Vec<f64>,
    /// Whether the shooting stopped at a divergent correction (the last above, not
    /// applied; `engine_models::mounted::shooting`).
    shooting_stopped: bool,
}

#[derive(serde::Serialize, Default, Clone, Copy)]
struct WallTimeMarks {
    /// Both sets' modal analyses and identifications.
    modal_done: f64,
    /// Both calibrations.
    calibrations_done: f64,
    /// The five runs and their spectra.
    runs_done: f64,
    /// The summary, CSV and plots: the wall time.
    outputs_done: f64,
}

/// `f()`, a panic in it turned into an error (a thread waiting for its result must not wait
/// forever).
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|_| Err("failed (panic)".to_string()))
}

#[derive(serde::Serialize)]
struct PerfectRatio {
    rms: f64,
    per_channel: BTreeMap<String, f64>,
}

/// A parameter set's modal report and its mounts at the identified positions.
type ModalResult = Result<(ModalReport, Vec<MountSpec>), String>;

/// A run's case and, for the OWCM, the work of the applied reactions, J.
type JobResult = anyhow::Result<(Case, Option<f64>)>;

struct Case {
    key: String,
    label: String,
    run: MountRun,
    spectra: Vec<[OrderSpectrum; 3]>,
}

fn write_csv(path: &Path, names: &[String], cases: &[&Case]) -> anyhow::Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    let mut header = vec![
        "time_s".to_string(),
        "crank_angle_deg".into(),
        "speed_rpm".into(),
    ];
    for c in cases {
        for n in names {
            for a in AXES {
                header.push(format!("{}.{n}.f{a}_n", c.key));
            }
        }
    }
    writeln!(f, "{}", header.join(","))?;
    let h0 = &cases[0].run.history;
    let rows = cases
        .iter()
        .map(|c| c.run.history.time.len())
        .min()
        .unwrap_or(0);
    for k in 0..rows {
        let mut row = vec![
            format!("{:e}", h0.time[k]),
            format!("{:e}", h0.crank_angle[k].to_degrees()),
            format!("{:e}", h0.speed_rpm[k]),
        ];
        for c in cases {
            for m in &c.run.history.forces[k] {
                row.extend(m.iter().map(|v| format!("{v:e}")));
            }
        }
        writeln!(f, "{}", row.join(","))?;
    }
    Ok(())
}

fn set_name(p: Params) -> &'static str {
    match p {
        Params::Optimized => "optimized",
        Params::Original => "original",
    }
}

/// Refuse the arguments as clap refuses a bad value: the message, exit 2, before any work.
fn refuse(kind: clap::error::ErrorKind, message: String) -> ! {
    use clap::CommandFactory;
    Args::command()
        .bin_name("engine-mounts")
        .error(kind, message)
        .exit()
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.shooting_cycles > 0 && args.shooting_cycles >= args.settle_cycles {
        refuse(
            clap::error::ErrorKind::ArgumentConflict,
            format!(
                "--shooting-cycles ({}) must be 0 or fewer than --settle-cycles ({}): the \
                 settling cycles before the shooting ones start the run with the settling aids",
                args.shooting_cycles, args.settle_cycles
            ),
        );
    }
    let start = std::time::Instant::now();
    let spec = engine_models::runs::mounts::mounted_spec_with(args.engine.as_deref(), &args.set)?;
    let described = args
        .engine
        .as_ref()
        .map_or("the bundled description".to_string(), |p| {
            p.display().to_string()
        });
    let mounts = match (args.mounts, spec.modal_test.is_some()) {
        (Some(MountsArg::Identified), false) => refuse(
            clap::error::ErrorKind::ArgumentConflict,
            format!(
                "--mounts identified needs measured modes, and {described} has no modal_test: \
                 run at the chosen positions (--mounts chosen)"
            ),
        ),
        (Some(m), _) => m,
        (None, true) => MountsArg::Identified,
        (None, false) => MountsArg::Chosen,
    };
    if args.fit_inertia && spec.modal_test.is_none() {
        refuse(
            clap::error::ErrorKind::ArgumentConflict,
            format!("--fit-inertia needs measured modes, and {described} has no modal_test"),
        );
    }
    // Validated: a description has at least one operating point.
    let rpm = args.rpm.unwrap_or(spec.operating_points[0].rpm);
    let ((rpm_lo, rpm_hi), (load_lo, load_hi)) = engine_range(&spec);
    // The bounds as a reader wants them (to 0.01; the check uses them exactly).
    let shown = |v: f64| (v * 100.0).round() / 100.0;
    if !(rpm_lo..=rpm_hi).contains(&rpm) {
        refuse(
            clap::error::ErrorKind::ValueValidation,
            format!(
                "--rpm {} is outside {described}'s range [{}, {}] rpm (half its lowest \
                 operating point's speed to 1.1 times its highest)",
                rpm,
                shown(rpm_lo),
                shown(rpm_hi)
            ),
        );
    }
    if let Some(t) = args.load
        && !(load_lo..=load_hi).contains(&t)
    {
        refuse(
            clap::error::ErrorKind::ValueValidation,
            format!(
                "--load {t} is outside {described}'s range [{}, {}] N m (5 % to 150 % of its \
                 largest operating-point torque)",
                shown(load_lo),
                shown(load_hi)
            ),
        );
    }
    let (params, other) = match args.params {
        ParamsArg::Optimized => (Params::Optimized, Params::Original),
        ParamsArg::Original => (Params::Original, Params::Optimized),
    };
    // The charge of the nearest operating point; its torque unless --load.
    let nearest = spec
        .operating_points
        .iter()
        .min_by(|a, b| (a.rpm - rpm).abs().total_cmp(&(b.rpm - rpm).abs()))
        .context("the description has no operating point")?;
    let torque = match args.load {
        Some(t) => t,
        None if nearest.rpm == rpm => nearest.torque,
        // Refused like a bad value (exit 2, before any work): only the description knows its
        // operating points.
        None => refuse(
            clap::error::ErrorKind::MissingRequiredArgument,
            format!(
                "--rpm {} is not an operating point of the description ({}): give --load",
                rpm,
                spec.operating_points
                    .iter()
                    .map(|p| format!("{} rpm", p.rpm))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ),
    };
    let point = OperatingPoint {
        rpm,
        torque,
        ..*nearest
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let opts = RunOptions {
        settle_cycles: args.settle_cycles,
        cycles: args.cycles,
        rtol: args.rtol,
        settle_rtol: args.settle_rtol,
        points_per_cycle: args.points_per_cycle,
        settling_damping: args.settling_damping,
        shooting_cycles: args.shooting_cycles,
        settling_speed_gain: args.settling_speed_gain,
    };
    let names: Vec<String> = spec
        .params(params)
        .mounts
        .iter()
        .map(|m| m.name.clone())
        .collect();
    // The work, each part as soon as what it needs is ready (each run builds its own
    // model): the quiescent modal analysis and the identification of the mount positions of
    // both parameter sets (the model as run, no gravity: see docs/engine-mounts.md), the two
    // calibrations, and the five runs, each waiting for its set's mount positions and its
    // calibration.
    let jobs: Vec<(String, String, bool, Params, Variant)> = vec![
        (
            "fcm_imperfect".into(),
            "FCM imperfect".into(),
            true,
            params,
            Variant::Imperfect,
        ),
        (
            "owcm_imperfect".into(),
            "OWCM imperfect".into(),
            false,
            params,
            Variant::Imperfect,
        ),
        (
            "fcm_perfect".into(),
            "FCM perfect".into(),
            true,
            params,
            Variant::Perfect,
        ),
        (
            "owcm_perfect".into(),
            "OWCM perfect".into(),
            false,
            params,
            Variant::Perfect,
        ),
        (
            format!("fcm_imperfect_{}", set_name(other)),
            format!("FCM imperfect, {} parameters", set_name(other)),
            true,
            other,
            Variant::Imperfect,
        ),
    ];
    // One thread per run by default: the five runs are of about equal length, and on two
    // cores two threads would leave one idle through the fifth run.
    let threads = match args.threads {
        0 => jobs.len(),
        n => n,
    };
    let sets = [params, other];
    let set_index = |set: Params| usize::from(set != params);
    let modal_done: [OnceLock<ModalResult>; 2] = Default::default();
    let calibrated: [OnceLock<Result<Calibration, String>>; 2] = Default::default();
    let marks = Mutex::new(WallTimeMarks::default());
    let mark = |f: fn(&mut WallTimeMarks) -> &mut f64| {
        let mut m = marks.lock().expect("marks");
        let at = f(&mut m);
        *at = at.max(start.elapsed().as_secs_f64());
    };
    let queue = Mutex::new(jobs.iter().enumerate());
    let out = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for (i, set) in sets.into_iter().enumerate() {
            let (spec, modal_done, mark) = (&spec, &modal_done, &mark);
            scope.spawn(move || {
                let inertia = args.fit_inertia.then(InertiaBounds::table_1_spread);
                let r = guarded(|| modal_report_with(spec, set, false, inertia));
                mark(|m| &mut m.modal_done);
                let _ = modal_done[i].set(r);
            });
        }
        for (i, variant) in [Variant::Imperfect, Variant::Perfect]
            .into_iter()
            .enumerate()
        {
            let (spec, calibrated, point, mark) = (&spec, &calibrated, &point, &mark);
            scope.spawn(move || {
                let r = guarded(|| spec.calibrate(point, variant));
                mark(|m| &mut m.calibrations_done);
                let _ = calibrated[i].set(r);
            });
        }
        for _ in 0..threads.min(jobs.len()) {
            scope.spawn(|| {
                loop {
                    let Some((k, (key, label, fcm, set, variant))) =
                        queue.lock().expect("queue").next()
                    else {
                        break;
                    };
                    let r = (|| -> anyhow::Result<(Case, Option<f64>)> {
                        let (report, identified) = modal_done[set_index(*set)]
                            .wait()
                            .as_ref()
                            .map_err(|e| anyhow::anyhow!("{e}"))
                            .context("the quiescent modal analysis")?;
                        let cal = calibrated[usize::from(*variant == Variant::Perfect)]
                            .wait()
                            .as_ref()
                            .map_err(|e| anyhow::anyhow!("{e}"))
                            .context("calibrating the cylinders")?;
                        let mut spec = spec.clone();
                        if let MountsArg::Identified = mounts {
                            spec.params_mut(*set).mounts = identified.clone();
                            // Fitted with the positions (`--fit-inertia`): Table 1 as fitted.
                            spec.params_mut(*set).inertia.inertia = report.inertia_kg_m2;
                        }
                        eprintln!("{label} ...");
                        let (run, work) = if *fcm {
                            let r = run_fcm(&spec, *set, *variant, &point, cal, &opts)
                                .map_err(anyhow::Error::msg)?;
                            (r, None)
                        } else {
                            let r = run_owcm(&spec, *set, *variant, &point, cal, &opts)
                                .map_err(anyhow::Error::msg)?;
                            (r.run, Some(r.reaction_work))
                        };
                        let st = &run.statistics;
                        eprintln!(
                            "{label}: {:.2} s wall, {} steps, {} Jacobians, {} Newton iterations, {} error-test failures",
                            run.wall_time_s,
                            st.steps,
                            st.jacobian_evals,
                            st.newton_iterations,
                            st.error_test_failures
                        );
                        if run.shooting_stopped {
                            eprintln!(
                                "warning: {label}: the shooting diverged and stopped (corrections \
                                 {:.3?} N, the last not applied): its analysis window carries what \
                                 is left of the start-up transient; more --settle-cycles with \
                                 --shooting-cycles 0 settle it by the damper alone",
                                run.shooting_corrections_n
                            );
                        }
                        let spectra = spectra(&run.history, args.cycles).with_context(|| format!("{label}: the mount-force orders"))?;
                        Ok((
                            Case {
                                key: key.clone(),
                                label: label.clone(),
                                run,
                                spectra,
                            },
                            work,
                        ))
                    })();
                    out.lock().expect("results").push((k, r));
                }
            });
        }
    });
    mark(|m| &mut m.runs_done);
    let mut modal = BTreeMap::new();
    for (set, done) in sets.into_iter().zip(modal_done) {
        let (report, _) = done
            .into_inner()
            .expect("set by its thread")
            .map_err(anyhow::Error::msg)
            .context("the quiescent modal analysis")?;
        modal.insert(set_name(set).to_string(), report);
    }
    let this_modal = &modal[set_name(params)];
    let modes_run = match mounts {
        MountsArg::Identified => this_modal.modes.clone(),
        MountsArg::Chosen => this_modal.modes_at_chosen_positions.clone(),
    };
    let cal_imperfect = calibrated[0]
        .get()
        .expect("set by its thread")
        .as_ref()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("calibrating the cylinders")?;
    let mut results: Vec<(usize, JobResult)> = out.into_inner().expect("results");
    results.sort_by_key(|(k, _)| *k);
    let mut cases: Vec<Case> = Vec::new();
    let mut energy = BTreeMap::new();
    let mut reaction_work = 0.0;
    let mut simulated = 0.0;
    for (_, r) in results {
        let (case, work) = r?;
        simulated += case.run.simulated_s;
        energy.insert(case.key.clone(), case.run.energy);
        if case.key == "owcm_imperfect" {
            reaction_work = work.unwrap_or(0.0);
        }
        cases.push(case);
    }
    let case = |key: &str| {
        cases
            .iter()
            .find(|c| c.key == key)
            .expect("every case is run")
    };
    let (fi, fp, oi, op) = (
        case("fcm_imperfect"),
        case("fcm_perfect"),
        case("owcm_imperfect"),
        case("owcm_perfect"),
    );
    let alt = case(&format!("fcm_imperfect_{}", set_name(other)));
    let orders: Vec<f64> = fi.spectra[0][0].orders.clone();
    let diff = |a: &Case, b: &Case| -> BTreeMap<String, f64> {
        orders
            .iter()
            .map(|&o| {
                (
                    format!("{o}"),
                    max_relative_difference(&a.spectra, &b.spectra, o),
                )
            })
            .collect()
    };
    let mut per_channel = BTreeMap::new();
    let (mut sp, mut si) = (0.0, 0.0);
    for (m, n) in names.iter().enumerate() {
        for (a, ax) in AXES.iter().enumerate() {
            let p = fp.spectra[m][a].amplitude_at(1.0).unwrap_or(0.0);
            let i = fi.spectra[m][a].amplitude_at(1.0).unwrap_or(0.0);
            per_channel.insert(format!("{n}.{ax}"), p / i);
            sp += p * p;
            si += i * i;
        }
    }
    let h = &fi.run.history;
    let mean_speed = h.speed_rpm.iter().sum::<f64>() / h.speed_rpm.len() as f64;
    let cal = &cal_imperfect;
    let summary = Summary {
        engine: spec.name.clone(),
        params,
        rpm: point.rpm,
        load_n_m: point.torque,
        mean_speed_rpm: mean_speed,
        modes: modes_run,
        modal_frequency_rms_error: this_modal.modal_frequency_rms_error,
        modal_damping_rms_error: this_modal.modal_damping_rms_error,
        identified_mount_positions_m: this_modal.identified_mount_positions_m.clone(),
        mount_positions_run: match mounts {
            MountsArg::Identified => "identified",
            MountsArg::Chosen => "chosen",
        },
        fcm_owcm_correlation: correlation(fi, oi)?,
        params_correlation: correlation(fi, alt)?,
        modal: modal.clone(),
        calibration: Calibrated {
            fuel_mg_per_cycle: cal.fuel_mass * 1e6,
            peak_pressure_mpa: cal.peak_pressure * 1e-6,
            peak_angle_deg: cal.peak_angle_deg,
            pressure_scale_imperfect: cal.scales.clone(),
        },
        mount_force_orders: order_table(&names, &fi.spectra),
        mount_force_orders_by_case: cases
            .iter()
            .map(|c| (c.key.clone(), order_table(&names, &c.spectra)))
            .collect(),
        fcm_owcm_max_difference: diff(fi, oi),
        fcm_owcm_max_difference_perfect: diff(fp, op),
        perfect_over_imperfect_order1: PerfectRatio {
            rms: (sp / si).sqrt(),
            per_channel,
        },
        energy_balance: EnergySummary {
            residual_relative: energy["fcm_imperfect"].residual_relative,
            owcm_residual_relative: energy["owcm_imperfect"].residual_relative,
            owcm_reaction_work_j: reaction_work,
            fcm: energy["fcm_imperfect"],
            owcm: energy["owcm_imperfect"],
            fcm_perfect: energy["fcm_perfect"],
        },
        runs: cases
            .iter()
            .map(|c| {
                let st = &c.run.statistics;
                (
                    c.key.clone(),
                    RunStatistics {
                        wall_time_s: c.run.wall_time_s,
                        simulated_s: c.run.simulated_s,
                        steps: st.steps,
                        jacobians: st.jacobian_evals,
                        newton_iterations: st.newton_iterations,
                        error_test_failures: st.error_test_failures,
                        shooting_corrections_n: c.run.shooting_corrections_n.clone(),
                        shooting_stopped: c.run.shooting_stopped,
                    },
                )
            })
            .collect(),
        wall_time_marks_s: WallTimeMarks::default(),
        wall_time_s: 0.0,
        simulated_s: simulated,
    };
    // Outputs.
    write_csv(
        &args.out.join("mount_forces.csv"),
        &names,
        &[fi, fp, oi, op, alt],
    )?;
    let rows: Vec<String> = names.clone();
    let shown = match args.plot {
        PlotArg::Fcm | PlotArg::Imperfect => fi,
        PlotArg::Owcm => oi,
        PlotArg::Perfect => fp,
    };
    let at = format!(
        "{} rpm, {} N m, {} parameters",
        point.rpm,
        point.torque,
        set_name(params)
    );
    let orders_kind = GridKind::Orders { decades: 4.0 };
    // The seed's figure a plot is, for the bundled engine only.
    let seed_figure = |f: &str| match args.engine {
        None => format!(" (seed Fig. {f})"),
        Some(_) => String::new(),
    };
    grid_plot(
        &args.out.join("mount_orders.png"),
        &format!(
            "Mount force orders, {}: {at}{}",
            shown.label,
            seed_figure("1/2")
        ),
        &rows,
        "engine order",
        "amplitude (N)",
        &order_cells(&[(shown.label.as_str(), &shown.spectra)]),
        orders_kind,
    )?;
    grid_plot(
        &args.out.join("mount_orders_perfect_vs_imperfect.png"),
        &format!("Mount force orders, FCM perfect vs imperfect engine: {at}"),
        &rows,
        "engine order",
        "amplitude (N)",
        &order_cells(&[
            (fi.label.as_str(), &fi.spectra),
            (fp.label.as_str(), &fp.spectra),
        ]),
        GridKind::Orders { decades: 5.0 },
    )?;
    grid_plot(
        &args.out.join("mount_orders_fcm_vs_owcm.png"),
        &format!("Mount force orders, FCM vs OWCM, imperfect engine: {at}"),
        &rows,
        "engine order",
        "amplitude (N)",
        &order_cells(&[
            (fi.label.as_str(), &fi.spectra),
            (oi.label.as_str(), &oi.spectra),
        ]),
        orders_kind,
    )?;
    let this = format!("FCM imperfect, {} parameters", set_name(params));
    grid_plot(
        &args.out.join("mount_forces_time.png"),
        &format!(
            "Dynamic mount forces (mean removed), two revolutions, low-passed at order 3: {} rpm, {} N m{}",
            point.rpm,
            point.torque,
            seed_figure("3/4")
        ),
        &rows,
        "crank angle after piston 1's TDC (deg)",
        "force on the structure (kN)",
        &time_cells(&[
            (this.as_str(), &fi.spectra),
            (alt.label.as_str(), &alt.spectra),
        ]),
        GridKind::Lines,
    )?;
    let wall = start.elapsed().as_secs_f64();
    let summary = Summary {
        wall_time_marks_s: WallTimeMarks {
            outputs_done: wall,
            ..*marks.lock().expect("marks")
        },
        wall_time_s: wall,
        ..summary
    };
    let json = serde_json::to_string_pretty(&summary)?;
    std::fs::write(args.out.join("summary.json"), json + "\n")?;
    println!(
        "{}: FCM energy residual {:.2e}, OWCM {:.2e}; perfect/imperfect order 1 (RMS) {:.3}; wall time {:.2} s for {:.2} s simulated; wrote {}",
        spec.name,
        summary.energy_balance.residual_relative,
        summary.energy_balance.owcm_residual_relative,
        summary.perfect_over_imperfect_order1.rms,
        summary.wall_time_s,
        summary.simulated_s,
        args.out.display()
    );
    Ok(())
}
