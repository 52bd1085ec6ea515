//! Clutch whoop of the seed's 1.81 L diesel (seed 002 §3.6, Figs 13-15): the flywheel-whirl
//! engine with the clutch release system, running at a governed speed while the pedal is
//! depressed, held and released. Writes CSV, PNG plots of the flywheel nodding, the impact
//! force at the release bearing (Fig 14) and the clutch response spectrum with the whoop
//! marked (Fig 15), and `summary.json`; `--sweep 1500:4500:500` runs a speed sweep in parallel
//! (Fig 13).
//!
//! `cargo run --release --bin clutch-whoop -- --out out/clutch-whoop [--fix] [--sweep A:B:STEP]`

use anyhow::Context;
use clap::Parser;
use engine_models::clutch::ClutchSpec;
use engine_models::engine::EngineSpec;
use engine_models::runs::whoop::{
    WHOOP_BAND, WhoopCase, WhoopEstimate, WhoopRun, clutch_modes, run_whoop, summarize,
    whoop_frequency, whoop_intensity,
};
use examples::tolerance::RotationArg;
use mbd_core::SimulationOptions;
use mbd_plot::chart::{
    LineOptions, LineStyle, Series, SeriesStyle, SpectrumOptions, line_plot, line_plot_with,
    spectrum_plot_with,
};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    about = "Clutch whoop of the seed 002 four-cylinder diesel: CSV, PNG plots, summary.json"
)]
struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/clutch-whoop")]
    out: PathBuf,
    /// Engine description (RON); the bundled seed engine by default.
    #[arg(long)]
    engine: Option<PathBuf>,
    /// Clutch description (RON); the bundled `engine-models/models/clutch_220mm.ron` by
    /// default. A `fix` in it is fitted (and is the fix of the sweep's fixed half); `--fix`
    /// fits the seed's palliative to a clutch without one. The pedal's timing comes from the
    /// run's speed (only `pedal.travel` is the file's).
    #[arg(long)]
    clutch: Option<PathBuf>,
    /// Set a number of the engine or clutch description, `engine.PATH=VALUE` or
    /// `clutch.PATH=VALUE` (repeatable): `clutch.lever_mass=0.2`, `engine.shaft.web_width=0.06`
    /// (docs/model-format.md, "Overrides").
    #[arg(long = "set", value_name = "PREFIX.PATH=VALUE", value_parser = mbd_model::cli::flags::set)]
    set: Vec<mbd_model::Override>,
    /// Governed engine speed, rpm.
    #[arg(long, default_value_t = 3660.0, allow_hyphen_values = true, value_parser = examples::flags::rpm)]
    rpm: f64,
    /// With the seed's palliative: a mass and a rubber damper on the release lever.
    #[arg(long)]
    fix: bool,
    /// Whole engine cycles analysed with the pedal held down.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = examples::flags::count(examples::flags::CYCLES))]
    cycles: usize,
    /// Speed sweep `FROM:TO:STEP` in rpm, run in parallel on the available cores.
    #[arg(long, allow_hyphen_values = true, value_parser = examples::flags::sweep)]
    sweep: Option<String>,
    /// Output step, s.
    #[arg(long, default_value_t = 5e-5, allow_hyphen_values = true, value_parser = examples::flags::output_step)]
    output_step: f64,
    /// Relative tolerance (see `engine_models::runs::whoop::WHOOP_RTOL` for the choice).
    #[arg(long, default_value_t = engine_models::runs::whoop::WHOOP_RTOL, allow_hyphen_values = true, value_parser = examples::flags::rtol)]
    rtol: f64,
    /// Angle and Euler-rate tolerances of the bodies (see `mbd_core::RotationTolerance`).
    #[arg(long, value_enum, default_value_t = RotationArg::Model)]
    rotation_tolerance: RotationArg,
}

fn options(args: &Args) -> SimulationOptions {
    SimulationOptions {
        rtol: args.rtol,
        rotation_tolerance: args.rotation_tolerance.into(),
        ..Default::default()
    }
}

fn parse_sweep(s: &str) -> anyhow::Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(':')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--sweep {s:?}: expected FROM:TO:STEP in rpm"))?;
    anyhow::ensure!(
        v.len() == 3 && v[0] > 0.0 && v[1] >= v[0] && v[2] > 0.0,
        "--sweep {s:?}: expected FROM:TO:STEP with 0 < FROM <= TO and STEP > 0"
    );
    let n = ((v[1] - v[0]) / v[2] + 1e-9).floor() as usize;
    Ok((0..=n).map(|k| v[0] + k as f64 * v[2]).collect())
}

fn plots(out: &Path, run: &WhoopRun, est: &WhoopEstimate, f_lever: f64) -> anyhow::Result<()> {
    let s = &run.signals;
    let series = |v: &[f64], scale: f64| {
        s.t.iter()
            .copied()
            .zip(v.iter().map(|x| x * scale))
            .collect::<Vec<_>>()
    };
    line_plot(
        &out.join("flywheel_nodding.png"),
        "Flywheel nodding and axial motion at the clutch face",
        "time (s)",
        "axial displacement (mm)",
        &[
            Series {
                label: "rim probe (nodding)",
                points: series(&s.nodding, 1e3),
            },
            Series {
                label: "face centre",
                points: series(&s.face_axial, 1e3),
            },
        ],
    )?;
    line_plot(
        &out.join("impact_force.png"),
        "Release bearing contact force during clutch actuation (seed Fig. 14)",
        "time (s)",
        "force (N)",
        &[Series {
            label: "bearing on fingers",
            points: series(&s.contact_force, 1.0),
        }],
    )?;
    let whoop = format!("whoop {:.1} Hz", est.frequency_hz);
    let modal = format!("lever mode {f_lever:.1} Hz");
    spectrum_plot_with(
        &out.join("clutch_spectrum.png"),
        "Clutch lever response at the half orders, Hann window corrected (seed Fig. 15)",
        "frequency (Hz)",
        "cable-end line amplitude, half peak to peak (mm)",
        &est.response_lines,
        &[
            (est.frequency_hz, whoop.as_str()),
            (f_lever, modal.as_str()),
        ],
        &SpectrumOptions {
            log_y: true,
            log_floor_ratio: 1e-4,
            ..Default::default()
        },
    )?;
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    examples::flags::check_output_step::<Args>(
        args.output_step,
        examples::flags::whoop_run_length(args.rpm, args.cycles, args.sweep.as_deref()),
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let (engine_sets, clutch_sets) = engine_models::runs::whirl::split_overrides(&args.set)?;
    engine_models::runs::whoop::refuse_pedal_timing(&clutch_sets)?;
    let spec = engine_models::runs::whirl::engine_spec_with(args.engine.as_deref(), &engine_sets)?;
    let clutch =
        engine_models::runs::whirl::clutch_spec_with(args.clutch.as_deref(), &clutch_sets)?;
    if let Some(sweep) = &args.sweep {
        return run_sweep(&args, &spec, &clutch, &parse_sweep(sweep)?);
    }
    let case = WhoopCase {
        rpm: args.rpm,
        fix: args.fix || clutch.fix.is_some(),
        cycles: args.cycles,
    };
    let (f_lever, modes) = clutch_modes(&case.clutch(&clutch), &spec)?;
    let end = case.schedule().end;
    let bar = indicatif::ProgressBar::new((end * 1000.0).round() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} ms simulated, {elapsed}",
    )?);
    let csv = args.out.join("results.csv");
    let run = run_whoop(
        &spec,
        &clutch,
        case,
        args.output_step,
        &options(&args),
        Some(&csv),
        |t| bar.set_position((t * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    if let Some(f) = &run.failure {
        anyhow::bail!("{f}; the results up to then are in {}", csv.display());
    }
    let (summary, est) = summarize(&spec, &run, f_lever, modes)?;
    plots(&args.out, &run, &est, f_lever)?;
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    println!(
        "{} rpm{}: lever mode {:.1} Hz (linear analysis), whoop {:.1} Hz in the response ({:+.2} %), orders near it {:?}, contact force peak {:.0} N, {} separations ({} while held); {:.2} s wall, {} steps; plots, CSV and summary.json in {}",
        summary.mean_speed_rpm.round(),
        if case.fix { " with the fix" } else { "" },
        f_lever,
        summary.whoop_frequency_hz,
        100.0 * summary.whoop_error_relative,
        summary.orders_near_whoop,
        summary.impact_force_peak_n,
        summary.contact.separations,
        summary.contact.separations_held,
        summary.solver.wall_time_s,
        summary.solver.steps,
        args.out.display()
    );
    Ok(())
}

#[derive(serde::Serialize)]
struct SweepPoint {
    rpm: f64,
    fix: bool,
    whoop_frequency_hz: Option<f64>,
    /// Whoop intensity: the lever's response near its mode, cable end, mm ([`intensity`]).
    lever_response_near_mode_mm: Option<f64>,
    error: Option<String>,
    wall_time_s: f64,
}

/// The sweep: every speed with the baseline clutch and with the fix (`--fix` is not needed
/// here), the whoop frequency and intensity of each.
fn run_sweep(
    args: &Args,
    spec: &EngineSpec,
    clutch: &ClutchSpec,
    speeds: &[f64],
) -> anyhow::Result<()> {
    let cases: Vec<WhoopCase> = [false, true]
        .iter()
        .flat_map(|&fix| {
            speeds.iter().map(move |&rpm| WhoopCase {
                rpm,
                fix,
                cycles: args.cycles,
            })
        })
        .collect();
    let (f_lever, _) = clutch_modes(&cases[0].clutch(clutch), spec)?;
    let (f_fixed, _) = clutch_modes(&cases[cases.len() - 1].clutch(clutch), spec)?;
    let lever_of = |fix: bool| if fix { f_fixed } else { f_lever };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let bar = indicatif::ProgressBar::new(cases.len() as u64);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads.min(cases.len()) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&case) = cases.get(k) else { break };
                    let point = match run_whoop(
                        spec,
                        clutch,
                        case,
                        args.output_step,
                        &options(args),
                        None,
                        |_| {},
                    )
                    .and_then(|run| {
                        if let Some(f) = &run.failure {
                            anyhow::bail!("{f}");
                        }
                        Ok((whoop_frequency(&run, WHOOP_BAND)?, run.wall_time_s))
                    }) {
                        Ok((est, wall)) => SweepPoint {
                            rpm: est.mean_rpm,
                            fix: case.fix,
                            whoop_frequency_hz: Some(est.frequency_hz),
                            lever_response_near_mode_mm: whoop_intensity(&est, lever_of(case.fix)),
                            error: None,
                            wall_time_s: wall,
                        },
                        Err(e) => SweepPoint {
                            rpm: case.rpm,
                            fix: case.fix,
                            whoop_frequency_hz: None,
                            lever_response_near_mode_mm: None,
                            error: Some(format!("{e:#}")),
                            wall_time_s: 0.0,
                        },
                    };
                    results.lock().expect("no panics hold the lock").push(point);
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut points = results.into_inner().expect("no panics hold the lock");
    points.sort_by(|a, b| a.rpm.total_cmp(&b.rpm));
    let found_of = |fix: bool| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|p| p.fix == fix)
            .filter_map(|p| p.whoop_frequency_hz.map(|f| (p.rpm, f)))
            .collect()
    };
    let found = found_of(false);
    let found_fixed = found_of(true);
    let mut series = vec![
        Series {
            label: "whoop frequency (response)",
            points: found.clone(),
        },
        Series {
            label: "whoop frequency with the fix",
            points: found_fixed.clone(),
        },
    ];
    let lo = speeds[0];
    let hi = *speeds.last().unwrap_or(&lo);
    let labels: Vec<String> = [4.0, 4.5, 8.0]
        .iter()
        .map(|o| format!("order {o}"))
        .collect();
    for (o, label) in [4.0, 4.5, 8.0].iter().zip(&labels) {
        series.push(Series {
            label,
            points: vec![(lo, o * lo / 60.0), (hi, o * hi / 60.0)],
        });
    }
    series.push(Series {
        label: "lever mode (linear analysis)",
        points: vec![(lo, f_lever), (hi, f_lever)],
    });
    series.push(Series {
        label: "lever mode with the fix",
        points: vec![(lo, f_fixed), (hi, f_fixed)],
    });
    let intensity_of = |fix: bool| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|p| p.fix == fix)
            .filter_map(|p| p.lever_response_near_mode_mm.map(|a| (p.rpm, a)))
            .collect()
    };
    // One panel each: the fix's response is 40-190 times smaller and would lie on the axis
    // of a shared linear scale.
    let (base, fixed) = (intensity_of(false), intensity_of(true));
    let base_series = [Series {
        label: "baseline",
        points: base,
    }];
    let fixed_series = [Series {
        label: "with the fix",
        points: fixed,
    }];
    let markers = || LineOptions::default().style(0, SeriesStyle::markers());
    mbd_plot::chart::panel_plot(
        &args.out.join("whoop_intensity.png"),
        "Whoop intensity: lever response within 10 % of its mode",
        "engine speed (rpm)",
        &[
            mbd_plot::chart::Panel::new(
                "baseline: cable end (mm, true line amplitude)",
                &base_series,
            )
            .options(markers()),
            mbd_plot::chart::Panel::new("with the fix: cable end (mm)", &fixed_series)
                .options(markers()),
        ],
    )?;
    line_plot_with(
        &args.out.join("whoop_sweep.png"),
        "Whoop frequency against engine speed (seed Fig. 13)",
        "engine speed (rpm)",
        "frequency (Hz)",
        &series,
        &LineOptions::default()
            .style(0, SeriesStyle::markers())
            .style(1, SeriesStyle::markers())
            .style(5, SeriesStyle::line(LineStyle::Dashed))
            .style(6, SeriesStyle::line(LineStyle::Dotted)),
    )?;
    #[derive(serde::Serialize)]
    struct Sweep<'a> {
        release_lever_natural_frequency_hz: f64,
        fixed_lever_natural_frequency_hz: f64,
        /// How each speed is held.
        operating_point: &'static str,
        points: &'a [SweepPoint],
        max_whoop_error_relative: Option<f64>,
        max_whoop_error_relative_fixed: Option<f64>,
    }
    let worst_of = |found: &[(f64, f64)], f_lever: f64| {
        found
            .iter()
            .map(|(_, f)| (f / f_lever - 1.0).abs())
            .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))))
    };
    let worst = worst_of(&found, f_lever);
    let worst_fixed = worst_of(&found_fixed, f_fixed);
    std::fs::write(
        args.out.join("sweep.json"),
        serde_json::to_string_pretty(&Sweep {
            release_lever_natural_frequency_hz: f_lever,
            fixed_lever_natural_frequency_hz: f_fixed,
            operating_point: "full trace; the load calibrated per speed (EngineSpec::calibrated_load) and a governor from that speed to 3 % above to hold it (WhoopCase::engine)",
            points: &points,
            max_whoop_error_relative: worst,
            max_whoop_error_relative_fixed: worst_fixed,
        })?,
    )?;
    for p in &points {
        match (p.whoop_frequency_hz, &p.error) {
            (Some(f), _) => println!(
                "{:6.0} rpm{}: whoop {f:.1} Hz ({:+.2} % of the lever mode {:.1} Hz), intensity {:.3e} mm, {:.1} s wall",
                p.rpm,
                if p.fix { " fix" } else { "" },
                100.0 * (f / lever_of(p.fix) - 1.0),
                lever_of(p.fix),
                p.lever_response_near_mode_mm.unwrap_or(f64::NAN),
                p.wall_time_s
            ),
            (None, Some(e)) => println!(
                "{:6.0} rpm{}: failed: {e}",
                p.rpm,
                if p.fix { " fix" } else { "" }
            ),
            _ => {}
        }
    }
    println!("sweep plot and sweep.json in {}", args.out.display());
    Ok(())
}
