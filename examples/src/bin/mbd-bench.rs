//! The benchmark suite of issue "Speed": the models of `shared/BENCHMARKS.md`, each run to
//! its simulated time and checked against its reference so that a fast wrong answer fails.
//!
//! `cargo run --release --bin mbd-bench -- [--case NAME] [--json FILE] [--linear dense|sparse]`

use clap::{Parser, ValueEnum};
use engine_models::crank_train::CrankTrain;
use engine_models::engine::{Combustion, Crankshaft, EngineSpec};
use engine_models::orders::order_spectrum;
use engine_models::runs::unwrap::AngleUnwrap;
use engine_models::runs::whirl::{build_engine, shaft_angle};
use engine_models::runs::whoop::{
    WhoopCase, build_whoop, clutch_modes, simulate_whoop, whoop_frequency,
};
use examples::chain::{ChainJoint, pendulum_chain};
use examples::slider_crank::{Drive, SliderCrank, crank_angle};
use examples::tolerance::RotationArg;
use mbd_core::math::Vec3;
use mbd_core::simulation::LinearSolver;
use mbd_core::{Model, ModelBuilder, RotationTolerance, Simulation, SimulationOptions};
use std::f64::consts::PI;

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Linear {
    Dense,
    Sparse,
}

#[derive(Parser)]
#[command(about = "Benchmark suite: shared/BENCHMARKS.md models, timed and checked")]
struct Args {
    /// Run only the case of this name, or else the cases whose names contain this.
    #[arg(long)]
    case: Option<String>,
    /// Write the results as JSON here.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
    /// Linear solver inside IDA.
    #[arg(long, value_enum, default_value_t = Linear::Sparse)]
    linear: Linear,
    /// Newton iterations per step before a convergence failure (IDA's default: 4).
    #[arg(long, allow_hyphen_values = true, value_parser = examples::flags::count(1..=100))]
    newton_iterations: Option<usize>,
    /// Relative tolerance of every timed run instead of each case's own, for tolerance
    /// studies (every check still applies).
    #[arg(long, allow_hyphen_values = true, value_parser = examples::flags::rtol)]
    rtol: Option<f64>,
    /// Largest BDF order of every run (IDA's default: 5).
    #[arg(long, allow_hyphen_values = true, value_parser = examples::flags::count(1..=5))]
    max_order: Option<usize>,
    /// The least rate estimate for a first Newton correction with an old matrix (0: IDA's
    /// own test; see `mbd_core::ida::NEWTON_RATE_FLOOR`, the default).
    #[arg(long, default_value_t = mbd_core::ida::NEWTON_RATE_FLOOR, allow_hyphen_values = true, value_parser = examples::flags::newton_rate_floor)]
    newton_rate_floor: f64,
    /// Turn the Newton watch off (`mbd_core::SimulationOptions::watch_newton`): IDA's
    /// iteration with an old matrix runs to its last allowed iteration before it fails and a
    /// new matrix is formed, instead of restarting as soon as it is on course to fail.
    #[arg(long)]
    no_newton_watch: bool,
    /// Angle and Euler-rate tolerances: the same for every body (`model`), or scaled per
    /// body by the model's size over the body's (`body-size`).
    #[arg(long, value_enum, default_value_t = RotationArg::Model)]
    rotation_tolerance: RotationArg,
    /// Runs of each case; the wall time reported is their median, the upper one for an even
    /// number (the runs are deterministic: the same steps each time, only the time varies).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
}

/// `--rtol`, when given.
static RTOL_OVERRIDE: std::sync::OnceLock<f64> = std::sync::OnceLock::new();

/// The relative tolerance of a timed run: the case's own, or `--rtol`.
fn case_rtol(own: f64) -> f64 {
    RTOL_OVERRIDE.get().copied().unwrap_or(own)
}

#[derive(serde::Serialize)]
struct CaseResult {
    name: String,
    unknowns: usize,
    /// Entries of the iteration matrix's pattern at the start (before any growth).
    nonzeros: usize,
    /// Entries of its LU factors at the consistent initial state (`c_j` = 1e4), if that
    /// factorization succeeds.
    factor_nonzeros: Option<usize>,
    simulated_s: f64,
    /// The median over the runs (`--repeat`).
    wall_s: f64,
    /// The fastest run.
    wall_min_s: f64,
    steps: u64,
    residual_evals: u64,
    jacobian_evals: u64,
    newton_iterations: u64,
    /// Steps whose Newton iteration failed to converge (each costs a new Jacobian).
    newton_failures: u64,
    /// Newton iterations with an old matrix stopped early for a new one (counted in the
    /// failures too).
    newton_early_restarts: u64,
    /// Steps rejected by the local error test.
    error_test_failures: u64,
    real_time_factor: f64,
    check: String,
    passed: bool,
}

struct Case {
    name: &'static str,
    run: fn(&SimulationOptions) -> anyhow::Result<(Model, Outcome)>,
}

struct Outcome {
    simulated: f64,
    wall: f64,
    stats: mbd_core::ida::Statistics,
    check: String,
    passed: bool,
}

fn timed(
    model: &Model,
    options: &SimulationOptions,
    t_end: f64,
    dt: f64,
    mut each: impl FnMut(&Simulation),
) -> anyhow::Result<(f64, mbd_core::ida::Statistics)> {
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(model, options)?;
    let n = (t_end / dt).round() as usize;
    for k in 0..=n {
        sim.advance_to(k as f64 * dt)?;
        each(&sim);
    }
    Ok((start.elapsed().as_secs_f64(), sim.statistics()))
}

fn slider_crank(base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let (model, ids) = SliderCrank::default().build(Drive::Free)?;
    // rtol 1e-10: 1e-9 leaves 2e-4 rad at 1 s (measured), over the 1e-4 target.
    let options = SimulationOptions {
        rtol: case_rtol(1e-10),
        ..base.clone()
    };
    let mut angle = AngleUnwrap::default();
    let mut last = 0.0;
    let (wall, stats) = timed(&model, &options, 1.0, 1e-3, |sim| {
        last = angle.update(crank_angle(&sim.body(ids.crank).orientation))
    })?;
    let err = (last - 80.947491).abs();
    Ok((
        model,
        Outcome {
            simulated: 1.0,
            wall,
            stats,
            check: format!("crank angle error {err:.2e} rad (< 1e-4)"),
            passed: err < 1e-4,
        },
    ))
}

fn crank_speed_spectrum(
    angles: &[f64],
    speeds: &[f64],
) -> anyhow::Result<engine_models::orders::OrderSpectrum> {
    Ok(order_spectrum(angles, speeds, 4.0 * PI, 10, 8.0)?)
}

/// Relative tolerance of the timed rigid four-cylinder run, chosen where the crank-speed
/// accuracy target holds with margin for every tolerance nearby. Measured, the largest speed
/// error over the run against rtol 1e-9, relative to the mean (the reference itself is within
/// 4e-6 of rtol 1e-10): 5.5e-5 at 5e-8, 5.7e-5 at 8e-8, 1.3e-4 at 9e-8, 5.9e-4 at 1e-7
/// (0.160 s), 4.1e-4 at 1.1e-7, 3.8e-4 at 1.2e-7, 4.2e-4 at 1.3e-7; but 1.1e-3 at 1.5e-7,
/// 6.0e-4 at 2e-7, 1.2e-3 at 2.2e-7 and 1.4e-3 at 3e-7: above 1e-7 the error does not fall
/// steadily with the tolerance. It enters in jumps at firing TDCs and is then carried as a
/// slow drift of the mean speed, which the crank angle integrates. (Those figures are with
/// IDA's own Newton test; with the default `NEWTON_RATE_FLOOR`: 8.6e-5 at 1e-7 (0.086 s),
/// 4.9e-5 at 2e-7, 4.4e-4 at 3e-7, 5.1e-4 at 1e-6.)
const RIGID_FOUR_RTOL: f64 = 1e-7;

fn rigid_four(base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let mut mb = ModelBuilder::new();
    let parts = CrankTrain::add_benchmark_rigid(&mut mb).map_err(anyhow::Error::msg)?;
    let model = mb.build()?;
    let run = |rtol: f64| {
        let options = SimulationOptions {
            rtol,
            ..base.clone()
        };
        let (mut angles, mut speeds, mut unwrap) = (vec![], vec![], AngleUnwrap::default());
        let (wall, stats) = timed(&model, &options, 0.5, 1e-4, |sim| {
            let x = sim.body(parts.shaft[0]).orientation * Vec3::x();
            angles.push(unwrap.update((-x.y).atan2(x.z)));
            speeds.push(sim.body(parts.shaft[0]).angular_velocity.x * 30.0 / PI);
        })?;
        anyhow::Ok((wall, stats, angles, speeds))
    };
    // The accuracy target (crank speed to 1e-3 relative) against a reference run at rtol
    // 1e-9, not timed.
    let (_, _, _, reference) = run(1e-9)?;
    let (wall, stats, angles, speeds) = run(case_rtol(RIGID_FOUR_RTOL))?;
    let s = crank_speed_spectrum(&angles, &speeds)?;
    let error = speeds
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / s.mean;
    let ok = (s.mean / 3568.0 - 1.0).abs() < 2e-3 && error < 1e-3;
    Ok((
        model,
        Outcome {
            simulated: 0.5,
            wall,
            stats,
            check: format!(
                "speed error {error:.1e} of the mean (< 1e-3); mean {:.1} rpm (3568), order 2 {:.1} rpm (59)",
                s.mean,
                s.amplitude_at(2.0).unwrap_or(f64::NAN)
            ),
            passed: ok,
        },
    ))
}

fn elastic_four(base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let mut mb = ModelBuilder::new();
    let parts = CrankTrain::add_benchmark_elastic(&mut mb).map_err(anyhow::Error::msg)?;
    let model = mb.build()?;
    let options = SimulationOptions {
        rtol: case_rtol(1e-6),
        max_order: Some(2),
        ..base.clone()
    };
    let flywheel = *parts.shaft.last().expect("segments");
    let (mut angles, mut speeds, mut unwrap) = (vec![], vec![], AngleUnwrap::default());
    let (wall, stats) = timed(&model, &options, 0.5, 1e-4, |sim| {
        let x = sim.body(flywheel).orientation * Vec3::x();
        angles.push(unwrap.update((-x.y).atan2(x.z)));
        speeds.push(sim.body(flywheel).angular_velocity.x * 30.0 / PI);
    })?;
    let s = crank_speed_spectrum(&angles, &speeds)?;
    let o2 = s.amplitude_at(2.0).unwrap_or(f64::NAN);
    Ok((
        model,
        Outcome {
            simulated: 0.5,
            wall,
            stats,
            check: format!(
                "flywheel mean {:.1} rpm, order 2 {o2:.1} rpm (76), 3.5 {:.1} (55)",
                s.mean,
                s.amplitude_at(3.5).unwrap_or(f64::NAN)
            ),
            passed: (o2 / 76.0 - 1.0).abs() < 0.1,
        },
    ))
}

/// The seed engine (elastic crankpins, elastic bearings, cam gear, ring and bearing friction)
/// at its bundled operating point (the full pressure trace against the load calibrated for
/// 3660 rpm, no governor) fired from 3660 rpm for 0.5 s: checked by its mean speed (within
/// 3500-3800 rpm: the mean-speed transient of the load lasts about 1.6 s, so 0.5 s from the
/// balance speed stays close to it) and its order-2 dominated crank speed.
fn seed_engine(base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let mut spec = EngineSpec::seed();
    spec.ignition_time = 0.0;
    spec.starter = None;
    let combustion = Combustion::seed(spec.n_cylinders()).map_err(anyhow::Error::msg)?;
    let (model, parts) = build_engine(
        &spec,
        Crankshaft::Elastic,
        &combustion,
        3660.0 * PI / 30.0,
        |_, _| Ok(()),
    )?;
    let options = SimulationOptions {
        rtol: case_rtol(1e-6),
        ..base.clone()
    };
    let (mut angles, mut speeds, mut unwrap) = (vec![], vec![], AngleUnwrap::default());
    let (wall, stats) = timed(&model, &options, 0.5, 5e-5, |sim| {
        let b = sim.body(parts.journals[0]);
        angles.push(unwrap.update(shaft_angle(&b.orientation)));
        speeds.push(b.angular_velocity.x * 30.0 / PI);
    })?;
    let s = order_spectrum(&angles, &speeds, 4.0 * PI, 6, 8.0)?;
    let o2 = s.amplitude_at(2.0).unwrap_or(f64::NAN);
    let dominant = s.dominant_order(0.5).map(|c| c.order);
    Ok((
        model,
        Outcome {
            simulated: 0.5,
            wall,
            stats,
            check: format!(
                "mean {:.0} rpm (3500-3800, calibrated load), order 2 {o2:.1} rpm dominant",
                s.mean
            ),
            passed: (3500.0..3800.0).contains(&s.mean) && dominant == Some(2.0),
        },
    ))
}

/// The clutch-whoop example's run (seed engine with the clutch at 3660 rpm, pedal depressed,
/// held, released; 0.67 s): checked by its whoop frequency against the lever mode (2 %).
fn clutch_whoop(base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let spec = EngineSpec::seed();
    let case = WhoopCase {
        rpm: 3660.0,
        fix: false,
        cycles: 4,
    };
    let clutch = engine_models::clutch::ClutchSpec::seed_default();
    let (lever, _) = clutch_modes(&case.clutch(&clutch), &spec)?;
    let built = build_whoop(&spec, &clutch, case)?;
    let options = SimulationOptions {
        rtol: case_rtol(engine_models::runs::whoop::WHOOP_RTOL),
        ..base.clone()
    };
    let run = simulate_whoop(&built, 5e-5, &options, None, |_| {})?;
    if let Some(f) = &run.failure {
        anyhow::bail!("{f}");
    }
    let est = whoop_frequency(&run, engine_models::runs::whoop::WHOOP_BAND)?;
    let err = est.frequency_hz / lever - 1.0;
    Ok((
        built.model,
        Outcome {
            simulated: case.schedule().end,
            wall: run.wall_time_s,
            stats: run.statistics,
            check: format!(
                "whoop {:.1} Hz vs lever mode {lever:.1} Hz ({:+.2} %, < 2 %)",
                est.frequency_hz,
                100.0 * err
            ),
            passed: err.abs() < 0.02,
        },
    ))
}

/// Positions (x, y) of links 1, 5, 10, 50 and 100 (those the chain has) at t = 1 s, m, from
/// runs with the model tolerances at rtol 1e-10 (N = 10, 100) and 1e-8 (N = 1000; within
/// 1.1e-5 m of a body-size run at 1e-8).
fn chain_reference(n: usize) -> &'static [(f64, f64)] {
    match n {
        10 => &[
            (-0.0395817, -0.0305498),
            (-0.4041308, -0.0000482),
            (-0.8589970, -0.1125952),
        ],
        100 => &[
            (0.0226536, -0.0445737),
            (0.2060587, -0.4000450),
            (0.4421499, -0.8407873),
            (2.7341249, -4.1026915),
            (7.4840877, -4.9050000),
        ],
        1000 => &[
            (0.0433084, -0.0249876),
            (0.3905182, -0.2235941),
            (0.8266257, -0.4681513),
            (4.4000522, -2.2629127),
            (9.0801576, -4.0116022),
        ],
        _ => &[],
    }
}

/// The links of [`chain_reference`].
const CHAIN_PROBES: [usize; 5] = [0, 4, 9, 49, 99];

/// Largest distance of a probed link from its reference position allowed, m. Measured: 6.4e-5
/// m at most with the model tolerances at rtol 1e-6, 2.5e-4 m with the body-size ones at
/// 1e-7 (chain-1000; 1.7e-5 m for chain-100).
const CHAIN_POSITION_LIMIT: f64 = 5e-4;

/// The pendulum chain of `n` links for 1 s, at `rtol` with `base`'s other settings:
/// checked by its energy and by the positions of some links against a tight reference.
fn chain(n: usize, rtol: f64, base: &SimulationOptions) -> anyhow::Result<(Model, Outcome)> {
    let model = pendulum_chain(n, ChainJoint::Revolute)?;
    let options = SimulationOptions {
        rtol: case_rtol(rtol),
        ..base.clone()
    };
    let mut e0 = None;
    let mut drift: f64 = 0.0;
    let scale = 0.1 * n as f64 * 9.81 * 0.05 * n as f64; // m g times the chain's half length
    let reference = chain_reference(n);
    let probes = CHAIN_PROBES.iter().filter(|&&b| b < n).count();
    anyhow::ensure!(
        reference.len() == probes,
        "no reference positions for a chain of {n} links"
    );
    // None until the positions at 1 s are compared; NaN positions stay NaN (and fail).
    let mut deviation: Option<f64> = None;
    let (wall, stats) = timed(&model, &options, 1.0, 1e-2, |sim| {
        let e = sim.kinetic_energy() + sim.potential_energy();
        let e0 = *e0.get_or_insert(e);
        drift = drift.max((e - e0).abs() / scale);
        if sim.t() >= 1.0 - 1e-12 {
            let mut worst: f64 = 0.0;
            for (&b, &(x, y)) in CHAIN_PROBES.iter().zip(reference) {
                let p = sim.body(mbd_core::BodyId(b)).position;
                let d = (p.x - x).hypot(p.y - y);
                worst = if d.is_nan() { d } else { worst.max(d) };
            }
            deviation = Some(worst);
        }
    })?;
    let deviation = deviation.unwrap_or(f64::NAN);
    Ok((
        model,
        Outcome {
            simulated: 1.0,
            wall,
            stats,
            check: format!(
                "energy drift {drift:.1e} of m g L/2 (< 1e-3); links within {deviation:.1e} m of the reference (< {CHAIN_POSITION_LIMIT:.0e})"
            ),
            passed: drift < 1e-3 && deviation < CHAIN_POSITION_LIMIT,
        },
    ))
}

/// `base` with the per-body rotation tolerances.
fn body_size(base: &SimulationOptions) -> SimulationOptions {
    SimulationOptions {
        rotation_tolerance: RotationTolerance::BodySize,
        ..base.clone()
    }
}

/// `base` with BDF orders up to 2 only (the largest A-stable one).
fn bdf2(base: &SimulationOptions) -> SimulationOptions {
    SimulationOptions {
        max_order: Some(2),
        ..base.clone()
    }
}

/// Entries of the LU factors of `dae`'s iteration matrix at its consistent initial state.
fn factor_size(dae: &mut mbd_core::dae::Dae) -> Option<usize> {
    use mbd_core::ida::DaeProblem;
    let (y, yp) = dae.consistent_initial_state(0.0).ok()?;
    dae.use_sparse_solver().ok()?;
    let mut r = vec![0.0; y.len()];
    dae.residual(0.0, &y, &yp, &mut r).ok()?;
    dae.setup_linear(0.0, 1e4, &y, &yp, &r).ok()?;
    dae.factor_nnz()
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if let Some(rtol) = args.rtol {
        RTOL_OVERRIDE.set(rtol).expect("set once, here");
    }
    let base = SimulationOptions {
        linear_solver: if args.linear == Linear::Sparse {
            LinearSolver::Sparse
        } else {
            LinearSolver::Dense
        },
        max_nonlinear_iterations: args.newton_iterations,
        max_order: args.max_order,
        rotation_tolerance: args.rotation_tolerance.into(),
        newton_rate_floor: args.newton_rate_floor,
        watch_newton: !args.no_newton_watch,
        ..Default::default()
    };
    let cases = [
        Case {
            name: "slider-crank",
            run: slider_crank,
        },
        Case {
            name: "rigid-four-cylinder",
            run: rigid_four,
        },
        Case {
            name: "elastic-four-cylinder",
            run: elastic_four,
        },
        Case {
            name: "seed-engine",
            run: seed_engine,
        },
        Case {
            name: "clutch-whoop",
            run: clutch_whoop,
        },
        Case {
            name: "chain-10",
            run: |o| chain(10, 1e-6, o),
        },
        Case {
            name: "chain-100",
            run: |o| chain(100, 1e-6, o),
        },
        Case {
            name: "chain-1000",
            run: |o| chain(1000, 1e-6, o),
        },
        // The tolerances a chain of small links calls for (`RotationTolerance::BodySize`), at
        // the rtol that keeps the links within the reference's limit.
        Case {
            name: "chain-100-body-size",
            run: |o| chain(100, 1e-7, &body_size(o)),
        },
        Case {
            name: "chain-1000-body-size",
            run: |o| chain(1000, 1e-7, &body_size(o)),
        },
        // The model tolerances with BDF orders up to 2: with orders up to 5 the chain's Newton
        // iterations need a new matrix in 18-30 % of the step attempts, with orders up to 2 in
        // 6 % (chain-100, measured), for about the same number of steps.
        Case {
            name: "chain-100-bdf2",
            run: |o| chain(100, 1e-6, &bdf2(o)),
        },
        Case {
            name: "chain-1000-bdf2",
            run: |o| chain(1000, 1e-6, &bdf2(o)),
        },
    ];
    println!(
        "{:<24} {:>8} {:>8} {:>8} {:>7} {:>9} {:>7} {:>9} {:>7} {:>7} {:>8} {:>6} {:>6} {:>7}  check",
        "case",
        "unknowns",
        "nonzeros",
        "factor",
        "sim s",
        "wall s",
        "steps",
        "residuals",
        "jacs",
        "restarts",
        "newton",
        "nfail",
        "efail",
        "RTF"
    );
    let mut results = Vec::new();
    // A case's full name selects it alone (`chain-10` is not `chain-100`).
    let exact = |n: &str| cases.iter().any(|c| c.name == n);
    for case in cases.iter().filter(|c| {
        args.case.as_ref().is_none_or(|n| {
            if exact(n) {
                c.name == n.as_str()
            } else {
                c.name.contains(n.as_str())
            }
        })
    }) {
        let (model, o) = (case.run)(&base)?;
        let mut walls = vec![o.wall];
        for _ in 1..args.repeat {
            walls.push((case.run)(&base)?.1.wall);
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        let mut dae = mbd_core::dae::Dae::new(&model, 0.5);
        let unknowns = mbd_core::ida::DaeProblem::len(&dae);
        let nonzeros = dae.jacobian_pattern().nnz();
        let factor_nonzeros = factor_size(&mut dae);
        let r = CaseResult {
            name: case.name.into(),
            unknowns,
            nonzeros,
            factor_nonzeros,
            simulated_s: o.simulated,
            wall_s: wall,
            wall_min_s: walls[0],
            steps: o.stats.steps,
            residual_evals: o.stats.residual_evals + o.stats.linear_residual_evals,
            jacobian_evals: o.stats.jacobian_evals.max(o.stats.linear_setups),
            newton_iterations: o.stats.newton_iterations,
            newton_failures: o.stats.newton_failures,
            newton_early_restarts: o.stats.newton_early_restarts,
            error_test_failures: o.stats.error_test_failures,
            real_time_factor: wall / o.simulated,
            check: o.check,
            passed: o.passed,
        };
        println!(
            "{:<24} {:>8} {:>8} {:>8} {:>7.2} {:>9.3} {:>7} {:>9} {:>7} {:>7} {:>8} {:>6} {:>6} {:>7.3}  {} {}",
            r.name,
            r.unknowns,
            r.nonzeros,
            r.factor_nonzeros.map_or("-".to_string(), |n| n.to_string()),
            r.simulated_s,
            r.wall_s,
            r.steps,
            r.residual_evals,
            r.jacobian_evals,
            r.newton_early_restarts,
            r.newton_iterations,
            r.newton_failures,
            r.error_test_failures,
            r.real_time_factor,
            if r.passed { "ok" } else { "FAILED" },
            r.check
        );
        results.push(r);
    }
    if let Some(path) = args.json {
        std::fs::write(&path, serde_json::to_string_pretty(&results)?)?;
    }
    if results.iter().any(|r| !r.passed) {
        anyhow::bail!("a benchmark's answer is wrong (see the check column)");
    }
    Ok(())
}
