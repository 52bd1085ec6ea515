//! Flywheel whirl of the seed's 1.81 L four-cylinder diesel (seed 002 §3.6): 0.5 s from rest,
//! the starter for 0.1 s, then combustion; crank speed and its orders (Figs 4, 5), flywheel
//! nodding at the eddy-current probe and its orders (Figs 11, 12), a JSON summary.
//!
//! `cargo run --release --bin flywheel-whirl -- --out out/flywheel-whirl [--rigid]`

use anyhow::Context;
use clap::Parser;
use engine_models::bearing::SupportSpec;
use engine_models::engine::{Combustion, Crankshaft};
use engine_models::orders::OrderSpectrum;
use engine_models::runs::report::SolverReport;
use engine_models::runs::whirl::{build_engine, orders_of, run_engine, steady_state};
use examples::tolerance::RotationArg;
use mbd_core::SimulationOptions;
use mbd_plot::chart::{
    LineOptions, LineStyle, Panel, Series, SeriesStyle, SpectrumOptions, is_round_off, line_plot,
    note_plot, panel_plot, spectrum_plot_with,
};
use std::f64::consts::PI;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    about = "Flywheel whirl of the seed 002 four-cylinder diesel: CSV, PNG plots, summary.json"
)]
struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/flywheel-whirl")]
    out: PathBuf,
    /// Engine description (RON); the bundled seed engine by default.
    #[arg(long)]
    engine: Option<PathBuf>,
    /// Set a number of the engine description, `engine.PATH=VALUE` (repeatable):
    /// `engine.shaft.web_width=0.06` (docs/model-format.md, "Overrides").
    #[arg(long = "set", value_name = "engine.PATH=VALUE", value_parser = mbd_model::cli::flags::set)]
    set: Vec<mbd_model::Override>,
    /// Rigid crankshaft instead of the elastic one.
    #[arg(long)]
    rigid: bool,
    /// Simulated time, s. The seed shows 0.5 s, steady from 0.4 s; with the bundled pressure
    /// trace in full (3.4 bar IMEP) against the calibrated water-brake load this engine's
    /// cycle means settle within 1 % at about 1.6 s (the load's slope sets a mean-speed time
    /// constant of about 0.5 s).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true, value_parser = examples::flags::t_end)]
    t_end: f64,
    /// Output step, s.
    #[arg(long, default_value_t = 5e-5, allow_hyphen_values = true, value_parser = examples::flags::output_step)]
    output_step: f64,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true, value_parser = examples::flags::rtol)]
    rtol: f64,
    /// Pressure scale of cylinder 1 (1 = like the others; 0.8 = a weak cylinder).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = examples::flags::cylinder_scale)]
    weak_cylinder_scale: f64,
    /// Angle and Euler-rate tolerances of the bodies (see `mbd_core::RotationTolerance`).
    #[arg(long, value_enum, default_value_t = RotationArg::Model)]
    rotation_tolerance: RotationArg,
    /// Write the sensitivity table (`sensitivity.csv`, `sensitivity.md`) instead of the run:
    /// each row a run from 3660 rpm of `--sensitivity-time` s with one parameter changed.
    #[arg(long)]
    sensitivity: bool,
    /// Simulated time of each sensitivity run, s (the last two engine cycles are measured).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true, value_parser = examples::flags::t_end)]
    sensitivity_time: f64,
}

/// The sensitivity table of `docs/seed-engine.md`: one parameter at a time away from the
/// bundled description, each row from [`engine_models::runs::whirl::sensitivity_row`], run on the
/// available cores.
fn run_sensitivity(
    args: &Args,
    spec: &engine_models::engine::EngineSpec,
    combustion: &Combustion,
) -> anyhow::Result<()> {
    type Variant = (
        String,
        String,
        engine_models::engine::EngineSpec,
        Combustion,
    );
    let mut variants: Vec<Variant> = vec![(
        "baseline".into(),
        "engine_1_8l.ron".into(),
        spec.clone(),
        combustion.clone(),
    )];
    // Each row: one parameter at a value inside its documented range (the RON's comments and
    // docs/seed-engine.md give the ranges and their sources), or an alternative model (rigid
    // webs, the linear support) or reading (eq 8 taken literally), said so in the row's name.
    let mut vary = |name: &str,
                    values: &[f64],
                    set: &dyn Fn(&mut engine_models::engine::EngineSpec, f64),
                    unit: &str| {
        for &v in values {
            let mut e = spec.clone();
            set(&mut e, v);
            variants.push((
                name.into(),
                format!("{v:.3e} {unit}"),
                e,
                combustion.clone(),
            ));
        }
    };
    fn hydro(
        e: &mut engine_models::engine::EngineSpec,
    ) -> Option<&mut engine_models::bearing::HydrodynamicSupport> {
        match &mut e.bearings.support {
            SupportSpec::Hydrodynamic(h) => Some(h),
            SupportSpec::Linear { .. } => None,
        }
    }
    let hydrodynamic = match &spec.bearings.support {
        SupportSpec::Hydrodynamic(h) => Some(*h),
        SupportSpec::Linear { .. } => None,
    };
    if let Some(h0) = hydrodynamic {
        vary(
            "housing stiffness (shell, cap, block; 1e8-1e9)",
            &[1.0e8, 2.5e8, 1.0e9],
            &|e, v| {
                if let Some(h) = hydro(e) {
                    h.housing_stiffness = v
                }
            },
            "N/m",
        );
        // 1 and 5 % of the critical damping 2 √(k m) of the shell node on the housing.
        let critical = 2.0 * (h0.housing_stiffness * h0.node_mass).sqrt();
        vary(
            "housing damping (1-5 % of critical)",
            &[0.01 * critical, 0.05 * critical],
            &|e, v| {
                if let Some(h) = hydro(e) {
                    h.housing_damping = v
                }
            },
            "N s/m",
        );
    }
    vary(
        "bearings.viscosity (10W-30 near 100 °C: 0.008-0.011)",
        &[0.008, 0.011],
        &|e, v| e.bearings.viscosity = v,
        "Pa s",
    );
    vary(
        "bearings.clearance (20-40 µm)",
        &[2.0e-5, 3.0e-5],
        &|e, v| e.bearings.clearance = v,
        "m",
    );
    vary(
        "bearings.end_float (0.05-0.25 mm)",
        &[5.0e-5, 2.5e-4],
        &|e, v| e.bearings.end_float = Some(v),
        "m",
    );
    vary(
        "shaft.web_width: web beams (55-75 mm; omitted: rigid webs)",
        &[0.055, 0.075],
        &|e, v| e.shaft.web_width = Some(v),
        "m",
    );
    vary(
        "shaft.c_ratio (eq 8 damping D = c K; 1e-6-2e-5 s: 0.3-6 % of critical at 1 kHz)",
        &[1.0e-6, 2.0e-5],
        &|e, v| e.shaft.c_ratio = v,
        "s",
    );
    vary(
        "shaft.c_ratio, eq 8 read literally (D = 1 % of K, numerically)",
        &[0.01],
        &|e, v| e.shaft.c_ratio = v,
        "s",
    );
    if spec.shaft.web_width.is_some() {
        let mut e = spec.clone();
        e.shaft.web_width = None;
        variants.push((
            "shaft.web_width omitted: rigid webs lumped into the journals".into(),
            "-".into(),
            e,
            combustion.clone(),
        ));
    }
    if hydrodynamic.is_some() {
        let mut e = spec.clone();
        e.bearings.support = SupportSpec::Linear {
            radial_stiffness: 5.0e8,
            radial_damping: 3.0e4,
        };
        variants.push((
            "bearings.support: Linear (film, shell and housing as one spring, Petroff friction)"
                .into(),
            "5e8 N/m, 3e4 N s/m".into(),
            e,
            combustion.clone(),
        ));
    }
    for k in [0.9, 1.1] {
        let mut c = combustion.clone();
        c.scale.iter_mut().for_each(|s| *s *= k);
        variants.push((
            "pressure trace scale (peak)".into(),
            format!("x{k}"),
            spec.clone(),
            c,
        ));
    }
    let dir = args.out.join("sensitivity");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let rows = std::sync::Mutex::new(Vec::new());
    let bar = indicatif::ProgressBar::new(variants.len() as u64);
    std::thread::scope(|scope| {
        for _ in 0..threads.min(variants.len()) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((name, value, e, c)) = variants.get(k) else {
                        break;
                    };
                    let csv = dir.join(format!("row{k}.csv"));
                    let row = engine_models::runs::whirl::sensitivity_row(
                        name,
                        value,
                        e,
                        c,
                        args.sensitivity_time,
                        &csv,
                        true,
                    );
                    rows.lock().expect("no panics hold the lock").push((k, row));
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut rows = rows.into_inner().expect("no panics hold the lock");
    rows.sort_by_key(|r| r.0);
    let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
    let mut csv = String::from(
        "parameter,value,mean_speed_rpm,speed_fluctuation_rpm,nodding_amplitude_mm,nodding_o0.5_mm,nodding_o1_mm,nodding_o2_mm,nodding_o2.5_mm,first_torsional_mode_hz,first_torsion_deflection_mode_hz,lever_mode_hz,whoop_frequency_hz,whoop_intensity_mm,error\n",
    );
    let mut md = String::from(
        "| parameter | value | mean speed (rpm) | speed fluctuation ± (rpm) | nodding ± (mm) | nodding orders 0.5 / 1 / 2 / 2.5 (µm) | first torsion / torsion-deflection mode (Hz) | whoop / lever mode (Hz) | whoop intensity (µm) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (_, r) in &rows {
        let o = r.nodding_orders_mm;
        csv.push_str(&format!(
            "\"{}\",\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            r.parameter,
            r.value,
            f(r.mean_speed_rpm, 1),
            f(r.speed_fluctuation_rpm, 2),
            f(r.nodding_amplitude_mm, 5),
            f(o.map(|o| o[0]), 6),
            f(o.map(|o| o[1]), 6),
            f(o.map(|o| o[2]), 6),
            f(o.map(|o| o[3]), 6),
            f(r.first_torsional_mode_hz, 1),
            f(r.first_torsion_deflection_mode_hz, 1),
            f(r.lever_mode_hz, 2),
            f(r.whoop_frequency_hz, 2),
            f(r.whoop_intensity_mm, 7),
            r.error.clone().unwrap_or_default()
        ));
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} / {} | {} |\n",
            r.parameter,
            r.value,
            f(r.mean_speed_rpm, 0),
            f(r.speed_fluctuation_rpm, 1),
            f(r.nodding_amplitude_mm, 4),
            o.map_or("-".into(), |o| format!(
                "{:.2} / {:.2} / {:.2} / {:.2}",
                o[0] * 1e3,
                o[1] * 1e3,
                o[2] * 1e3,
                o[3] * 1e3
            )),
            f(r.first_torsional_mode_hz, 0),
            f(r.first_torsion_deflection_mode_hz, 0),
            f(r.whoop_frequency_hz, 1),
            f(r.lever_mode_hz, 1),
            f(r.whoop_intensity_mm.map(|a| a * 1e3), 3),
        ));
    }
    std::fs::write(args.out.join("sensitivity.csv"), csv)?;
    std::fs::write(args.out.join("sensitivity.md"), &md)?;
    print!("{md}");
    Ok(())
}

#[derive(serde::Serialize)]
struct Order {
    order: f64,
    amplitude: f64,
    phase_rad: f64,
}

fn orders(sp: &OrderSpectrum) -> Vec<Order> {
    sp.orders
        .iter()
        .zip(&sp.amplitude)
        .zip(&sp.phase)
        .map(|((&o, &a), &p)| Order {
            order: o,
            amplitude: a,
            phase_rad: p,
        })
        .collect()
}

fn dominant(sp: &OrderSpectrum) -> f64 {
    let k = (0..sp.orders.len())
        .max_by(|&a, &b| sp.amplitude[a].total_cmp(&sp.amplitude[b]))
        .unwrap_or(0);
    sp.orders[k]
}

/// One line of the flywheel's tilt spectrum, mrad.
#[derive(serde::Serialize)]
struct TiltOrder {
    order: f64,
    /// Slope of the face normal towards +y (block frame).
    block_y_mrad: f64,
    /// Slope towards +z (block frame, towards the probe above the axis).
    block_z_mrad: f64,
    /// Slope towards the flywheel's own x axis (rotating with the shaft).
    shaft_frame_mrad: f64,
}

/// One line of the analytic-against-simulated order table (seed eqs 1-5).
#[derive(serde::Serialize)]
struct OrderRow {
    order: f64,
    /// Eq 1: resultant gas torque of the applied traces, N m.
    torque_analytic_nm: f64,
    /// The simulated gas torque `Σ −F v / ω`, N m.
    torque_simulated_nm: f64,
    /// Eqs 4-5: torsion-deflection twist `Σ L_j T_jk / (G J)`, rad.
    twist_analytic_rad: f64,
    /// The simulated twist, flywheel less journal 1, rad.
    twist_simulated_rad: f64,
}

#[derive(serde::Serialize)]
struct OperatingPoint {
    /// Where the pressure comes from.
    pressure_trace: &'static str,
    /// Ignition (full trace on every cylinder from here), s.
    ignition_time_s: f64,
    load: engine_models::engine::LoadSpec,
    /// The cycle-mean balance the load was calibrated from, at the load's reference speed.
    balance: engine_models::engine::TorqueBalance,
    governor: Option<engine_models::engine::GovernorSpec>,
}

#[derive(serde::Serialize)]
struct Summary {
    engine: String,
    crankshaft: &'static str,
    t_end_s: f64,
    operating_point: OperatingPoint,
    /// An input through the load (calibrated for the seed's 3660 rpm).
    mean_speed_rpm: f64,
    /// Half the peak to peak of the crank speed at journal 1 (the seed's "amplitude
    /// oscillation"), rpm: a prediction.
    speed_fluctuation_rpm: f64,
    speed_fluctuation_p2p_rpm: f64,
    /// A prediction.
    time_to_steady_state_s: f64,
    steady_cycles: usize,
    /// An input: the trace's peak (times the largest cylinder scale).
    peak_cylinder_pressure_mpa: f64,
    peak_cylinder_pressure_angle_deg: f64,
    dominant_torsional_order: f64,
    /// Orders of the flywheel speed, rpm.
    torsional_order_amplitudes: Vec<Order>,
    twist_order_amplitudes_rad: Vec<Order>,
    /// Seed eqs 1-5 against the simulation.
    analytic_order_table: Vec<OrderRow>,
    /// The rigidity `G J` the analytic twist is divided by (the crank pin's section), N m².
    analytic_twist_rigidity_nm2: f64,
    /// Three block-fixed probes 120° apart at the rim; half the largest peak to peak.
    flywheel_nodding_amplitude_mm: f64,
    flywheel_nodding_p2p_mm: f64,
    nodding: engine_models::runs::whirl::Nodding,
    dominant_nodding_order: f64,
    /// Orders of the axial displacement at the probe with the largest nodding, mm.
    nodding_order_amplitudes: Vec<Order>,
    /// Orders of the face's tilt: in the block frame and in the shaft's rotating frame.
    tilt_order_amplitudes: Vec<TiltOrder>,
    /// The tilt fixed in the rotating shaft (the mean slopes towards the flywheel body's x
    /// and y axes over the steady window), mrad, and what it alone gives at the probe radius
    /// as order 1 (`|tilt| r`), mm: the synchronous whirl of the bent, spinning shaft.
    shaft_fixed_tilt_mrad: [f64; 2],
    shaft_fixed_tilt_order1_at_probe_mm: f64,
    /// The engine's linear modes (elastic crankshaft only), classified; predictions.
    modes: Vec<engine_models::runs::whirl::EngineMode>,
    /// Where the modes were linearized.
    modes_state: Option<String>,
    /// Why there are no modes, if the modal analysis failed.
    modes_error: Option<String>,
    /// Each main bearing's eccentricity ratio at the modes' linearization (its cycle-mean
    /// load carried steadily).
    modes_bearing_eccentricity: Vec<f64>,
    /// The cycle-mean film force on each journal over the steady window (the shell's x, y
    /// axes: global +z, up, and global −y), N.
    mean_bearing_force_n: Vec<[f64; 2]>,
    /// The film friction torque on the shaft, cycle mean over the steady window, summed over
    /// the journals, N m (negative: against the rotation); the load's calibration counts the
    /// Petroff torque of the concentric film instead (`operating_point.balance`).
    mean_bearing_friction_nm: Option<f64>,
    first_torsional_mode_hz: Option<f64>,
    first_torsion_deflection_mode_hz: Option<f64>,
    /// Engine orders 0.5-12 meeting a torsion or bending mode between 1000 and 5000 rpm.
    campbell_crossings: Vec<engine_models::runs::whirl::CampbellCrossing>,
    seed: SeedFigures,
    #[serde(flatten)]
    solver: SolverReport,
    /// Restarts out of IDA's order-1 lock (`Simulation::order_one_restarts`).
    order_one_restarts: usize,
    /// Step caps out of IDA's order-1 lock (`Simulation::order_one_caps`).
    order_one_caps: usize,
}

#[derive(serde::Serialize)]
struct SeedFigures {
    mean_speed_rpm: f64,
    peak_cylinder_pressure_mpa: f64,
    speed_fluctuation_rpm: f64,
    time_to_steady_state_s: f64,
    flywheel_nodding_amplitude_mm_simulated: f64,
    flywheel_nodding_amplitude_mm_measured: f64,
}

/// The Campbell diagram: the half engine orders 0.5-12 against the speed, and the frozen
/// torsion and bending modes below order 12 at the top speed as horizontal lines. Each group
/// is one series drawn as a zig-zag whose connecting legs lie on the plot's left and right
/// edges, so that one legend entry names it.
fn campbell(
    path: &std::path::Path,
    modes: &[engine_models::runs::whirl::EngineMode],
    range: (f64, f64),
    state: &str,
    frozen_rpm: f64,
) -> anyhow::Result<()> {
    let (lo, hi) = range;
    // Every line is drawn out and back along itself, and the legs between lines lie on the
    // left axis (x = lo), so that one series (one legend entry) draws a family of lines
    // without visible connectors. The frequency range reaches the first torsion mode.
    let first_torsion = modes
        .iter()
        .filter(|m| m.kind == "torsion")
        .map(|m| m.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    let f_max = if first_torsion.is_finite() {
        (12.0 * hi / 60.0).max(1.05 * first_torsion)
    } else {
        12.0 * hi / 60.0
    };
    let mut orders = Vec::new();
    for k in 1..=24 {
        let o = 0.5 * k as f64;
        let (a, b) = ((lo, o * lo / 60.0), (hi, o * hi / 60.0));
        orders.extend([a, b, a]);
    }
    let lines = |kind: &str| {
        let mut v = Vec::new();
        for m in modes
            .iter()
            .filter(|m| m.kind == kind && m.frequency_hz <= f_max)
        {
            let (a, b) = ((lo, m.frequency_hz), (hi, m.frequency_hz));
            v.extend([a, b, a]);
        }
        v
    };
    let title = if state.starts_with("frozen") {
        format!(
            "Campbell diagram: engine orders 0.5-12 and the modes frozen at {frozen_rpm:.0} rpm"
        )
    } else {
        "Campbell diagram: engine orders 0.5-12 and the modes".to_string()
    };
    line_plot(
        path,
        &title,
        "engine speed (rpm)",
        "frequency (Hz)",
        &[
            Series {
                label: "engine orders 0.5, 1, ..., 12",
                points: orders,
            },
            Series {
                label: "torsion modes",
                points: lines("torsion"),
            },
            Series {
                label: "crank bending / flywheel rocking modes",
                points: lines("bending"),
            },
        ],
    )
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    examples::flags::check_output_step::<Args>(args.output_step, args.t_end);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let (engine_sets, clutch_sets) = engine_models::runs::whirl::split_overrides(&args.set)?;
    if let Some(o) = clutch_sets.first() {
        anyhow::bail!(
            "--set {}: flywheel-whirl runs no clutch (clutch-whoop does)",
            o.path
        );
    }
    let spec = engine_models::runs::whirl::engine_spec_with(args.engine.as_deref(), &engine_sets)?;
    let shaft = if args.rigid {
        Crankshaft::Rigid
    } else {
        Crankshaft::Elastic
    };
    let mut combustion = Combustion::seed(spec.n_cylinders()).map_err(anyhow::Error::msg)?;
    combustion.scale[0] = args.weak_cylinder_scale;
    if args.sensitivity {
        return run_sensitivity(&args, &spec, &combustion);
    }
    let (model, parts) = build_engine(&spec, shaft, &combustion, 0.0, |_, _| Ok(()))?;
    let options = SimulationOptions {
        rtol: args.rtol,
        rotation_tolerance: args.rotation_tolerance.into(),
        ..Default::default()
    };
    let bar = indicatif::ProgressBar::new((args.t_end * 1000.0).round() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} ms simulated, {elapsed}",
    )?);
    let csv = args.out.join("results.csv");
    let run = run_engine(
        &model,
        &parts,
        &options,
        args.t_end,
        args.output_step,
        &csv,
        &["gas", "main_bearing", "starter", "petroff"],
        args.t_end - engine_models::runs::whirl::CAPTURE_S,
        |t| bar.set_position((t * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    let s = &run.signals;
    let rpm: Vec<f64> = s.crank_speed.iter().map(|w| w * 30.0 / PI).collect();
    let fly_rpm: Vec<f64> = s.flywheel_speed.iter().map(|w| w * 30.0 / PI).collect();
    let nod_mm: Vec<f64> = s.nodding.iter().map(|x| x * 1e3).collect();
    let series = |v: &[f64]| {
        s.t.iter()
            .copied()
            .zip(v.iter().copied())
            .collect::<Vec<_>>()
    };
    // Journal 1 dashed over the flywheel: both visible where they coincide, and their
    // difference in a panel of its own.
    let speeds = [
        Series {
            label: "journal 1",
            points: series(&rpm),
        },
        Series {
            label: "flywheel",
            points: series(&fly_rpm),
        },
    ];
    let journal_minus_flywheel: Vec<f64> = rpm.iter().zip(&fly_rpm).map(|(a, b)| a - b).collect();
    let difference = [Series {
        label: "journal 1 − flywheel",
        points: series(&journal_minus_flywheel),
    }];
    let peak_rpm = fly_rpm.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let mut difference_options = LineOptions::default();
    if is_round_off(&journal_minus_flywheel, peak_rpm) {
        difference_options =
            difference_options.note("rigid: no twist (the difference is round-off)");
    }
    panel_plot(
        &args.out.join("crank_speed.png"),
        "Crank speed (seed Fig. 4)",
        "time (s)",
        &[
            Panel::new("speed (rpm)", &speeds).options(
                LineOptions::default()
                    .secondary_y("speed (deg/s)", 6.0)
                    .style(0, SeriesStyle::line(LineStyle::Dashed))
                    .style(1, SeriesStyle::line(LineStyle::Solid)),
            ),
            Panel::new("difference (rpm)", &difference)
                .weight(0.45)
                .options(difference_options),
        ],
    )?;
    // A rigid crankshaft's probe reading is the difference of two equal positions: round-off
    // of the probe's coordinates (about 1e-13 mm), not nodding.
    let rigid_nodding = is_round_off(&s.nodding, parts.probe.norm());
    let (lo_all, hi_all) = nod_mm
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let no_nodding = format!(
        "rigid: no nodding (probe peak to peak {:.1e} mm: round-off)",
        hi_all - lo_all
    );
    if rigid_nodding {
        note_plot(
            &args.out.join("flywheel_nodding.png"),
            "Flywheel nodding at the probe (seed Fig. 11)",
            &[no_nodding.as_str()],
        )?;
    } else {
        // The three block-fixed rim probes, each from its own start, one panel each (their
        // readings overlap too closely to tell apart in one).
        let from_start = |v: &[f64]| {
            let v0 = v.first().copied().unwrap_or(0.0);
            v.iter().map(|x| (x - v0) * 1e3).collect::<Vec<f64>>()
        };
        let probe_series: Vec<[Series; 1]> =
            ["probe at 0° (top)", "probe at 120°", "probe at 240°"]
                .iter()
                .zip(&s.probes)
                .map(|(label, v)| {
                    [Series {
                        label,
                        points: series(&from_start(v)),
                    }]
                })
                .collect();
        let panels: Vec<Panel> = probe_series
            .iter()
            .map(|p| Panel::new("axial from start (mm)", p))
            .collect();
        panel_plot(
            &args.out.join("flywheel_nodding.png"),
            "Flywheel nodding at the three rim probes (seed Fig. 11)",
            "time (s)",
            &panels,
        )?;
    }
    if let Some(f) = &run.failure {
        anyhow::bail!("{f}; the results up to then are in {}", csv.display());
    }
    let st = steady_state(s, spec.ignition_time)
        .context("the run never reached a steady speed: run longer (--t-end)")?;
    let torsion = orders_of(s, &fly_rpm, &st)?;
    let twist = orders_of(s, &s.twist, &st)?;
    let nod = engine_models::runs::whirl::nodding(s, &st);
    let probe_mm: Vec<f64> = s.probes[nod.probe].iter().map(|x| x * 1e3).collect();
    let nodding = orders_of(s, &probe_mm, &st)?;
    let mrad = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<f64>>();
    let tilt = [&s.tilt_y, &s.tilt_z, &s.tilt_shaft_x]
        .map(|v| orders_of(s, &mrad(v), &st))
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let tilt_orders: Vec<TiltOrder> = (0..tilt[0].orders.len())
        .map(|k| TiltOrder {
            order: tilt[0].orders[k],
            block_y_mrad: tilt[0].amplitude[k],
            block_z_mrad: tilt[1].amplitude[k],
            shaft_frame_mrad: tilt[2].amplitude[k],
        })
        .collect();
    let fixed_tilt = engine_models::runs::whirl::shaft_fixed_tilt(s, &st);
    // Seed eqs 1-5 from the applied traces against the simulated gas torque and twist.
    let gj = spec.shaft.shear_modulus * PI * spec.shaft.pin_diameter.powi(4) / 32.0;
    let (torque_a, twist_a) = engine_models::runs::whirl::analytic_orders(&spec, &combustion, gj)?;
    let torque_s = orders_of(s, &s.gas_torque, &st)?;
    let table: Vec<OrderRow> = torque_a
        .iter()
        .zip(&twist_a)
        .map(|(t, w)| OrderRow {
            order: t.order,
            torque_analytic_nm: t.amplitude,
            torque_simulated_nm: torque_s.amplitude_at(t.order).unwrap_or(f64::NAN),
            twist_analytic_rad: w.amplitude,
            twist_simulated_rad: twist.amplitude_at(t.order).unwrap_or(f64::NAN),
        })
        .collect();
    let (peak_p, peak_deg) = (0..7200)
        .map(|m| {
            let deg = -360.0 + 0.1 * m as f64;
            (combustion.fired.pressure(deg.to_radians()), deg)
        })
        .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let scale_max = combustion.scale.iter().copied().fold(f64::MIN, f64::max);
    let bars = |sp: &OrderSpectrum| {
        sp.orders
            .iter()
            .copied()
            .zip(sp.amplitude.iter().copied())
            .collect::<Vec<_>>()
    };
    // Whole cycles, no window: true line amplitudes. Four decades show the minor orders.
    let log = SpectrumOptions {
        log_y: true,
        log_floor_ratio: 1e-4,
        ..Default::default()
    };
    spectrum_plot_with(
        &args.out.join("torsional_spectrum.png"),
        "Flywheel speed orders (seed Fig. 5)",
        "engine order",
        "line amplitude, half peak to peak (rpm)",
        &bars(&torsion),
        &[],
        &log,
    )?;
    if rigid_nodding {
        note_plot(
            &args.out.join("nodding_spectrum.png"),
            "Flywheel nodding orders (seed Fig. 12)",
            &[no_nodding.as_str()],
        )?;
    } else {
        spectrum_plot_with(
            &args.out.join("nodding_spectrum.png"),
            "Flywheel nodding orders at the probe (seed Fig. 12)",
            "engine order",
            "line amplitude, half peak to peak (mm)",
            &bars(&nodding),
            &[],
            &log,
        )?;
    }
    if rigid_nodding {
        note_plot(
            &args.out.join("tilt_spectrum.png"),
            "Flywheel tilt orders in the block frame (seed Fig. 7)",
            &["rigid: no flywheel tilt"],
        )?;
    } else {
        spectrum_plot_with(
            &args.out.join("tilt_spectrum.png"),
            "Flywheel tilt orders in the block frame (what the probes see)",
            "engine order",
            "tilt line amplitude |(s_y, s_z)|, half peak to peak (mrad)",
            &tilt_orders
                .iter()
                .map(|t| (t.order, t.block_y_mrad.hypot(t.block_z_mrad)))
                .collect::<Vec<_>>(),
            &[],
            &log,
        )?;
    }
    let mut modes_error = None;
    let em = if args.rigid {
        None
    } else {
        // A failed modal analysis is reported in the summary; the run's results stand.
        match engine_models::runs::whirl::modes_of_run(&spec, &run, &st) {
            Ok(m) => Some(m),
            Err(e) => {
                modes_error = Some(format!("{e:#}"));
                eprintln!("warning: the modal analysis failed: {e:#}");
                None
            }
        }
    };
    let modes = em.as_ref().map_or(vec![], |m| m.modes.clone());
    let shown: Vec<engine_models::runs::whirl::EngineMode> = modes
        .iter()
        .filter(|m| {
            (m.kind == "torsion" || m.kind == "bending")
                && m.damping_ratio < engine_models::runs::whirl::RESONANT_DAMPING_RATIO
        })
        .cloned()
        .collect();
    let range = (1000.0, 5000.0);
    let crossings = engine_models::runs::whirl::campbell_crossings(&shown, 12.0, range);
    if let Some(em) = &em {
        campbell(
            &args.out.join("campbell.png"),
            &shown,
            range,
            &em.state,
            em.speed_rpm,
        )?;
    }
    let stats = run.statistics;
    let summary = Summary {
        engine: spec.name.clone(),
        crankshaft: if args.rigid { "rigid" } else { "elastic" },
        t_end_s: *s.t.last().unwrap_or(&0.0),
        operating_point: OperatingPoint {
            pressure_trace: "engine-models/data/seed_fig3_pressure.csv: a stand-in for the seed's measured Fig 3 (a single-zone model fitted to its 3.35 MPa peak 13 deg after TDC), not the measurement",
            ignition_time_s: spec.ignition_time,
            load: spec.load,
            balance: spec.torque_balance(&combustion, spec.load.speed_rpm),
            governor: spec.governor,
        },
        mean_speed_rpm: st.mean_speed_rpm,
        speed_fluctuation_rpm: st.speed_fluctuation_rpm,
        speed_fluctuation_p2p_rpm: st.speed_fluctuation_p2p_rpm,
        time_to_steady_state_s: st.time_to_steady_state_s,
        steady_cycles: st.cycles,
        peak_cylinder_pressure_mpa: peak_p * scale_max * 1e-6,
        peak_cylinder_pressure_angle_deg: peak_deg,
        dominant_torsional_order: dominant(&torsion),
        torsional_order_amplitudes: orders(&torsion),
        twist_order_amplitudes_rad: orders(&twist),
        analytic_order_table: table,
        analytic_twist_rigidity_nm2: gj,
        flywheel_nodding_amplitude_mm: nod.amplitude_mm,
        flywheel_nodding_p2p_mm: nod.p2p_mm,
        nodding: nod,
        dominant_nodding_order: dominant(&nodding),
        nodding_order_amplitudes: orders(&nodding),
        tilt_order_amplitudes: tilt_orders,
        shaft_fixed_tilt_mrad: fixed_tilt.map(|v| v * 1e3),
        shaft_fixed_tilt_order1_at_probe_mm: fixed_tilt[0].hypot(fixed_tilt[1])
            * spec.shaft.probe_radius
            * 1e3,
        modes,
        modes_state: em.as_ref().map(|m| m.state.clone()),
        modes_error,
        modes_bearing_eccentricity: em
            .as_ref()
            .map_or(vec![], |m| m.bearing_eccentricity.clone()),
        mean_bearing_force_n: engine_models::runs::whirl::mean_bearing_forces(s, &st)
            .iter()
            .map(|f| [f.x, f.y])
            .collect(),
        mean_bearing_friction_nm: engine_models::runs::whirl::mean_bearing_friction(s, &st),
        first_torsional_mode_hz: em.as_ref().and_then(|m| m.first_torsional_mode_hz),
        first_torsion_deflection_mode_hz: em
            .as_ref()
            .and_then(|m| m.first_torsion_deflection_mode_hz),
        campbell_crossings: crossings,
        seed: SeedFigures {
            mean_speed_rpm: 3660.0,
            peak_cylinder_pressure_mpa: 3.35,
            speed_fluctuation_rpm: 127.0,
            time_to_steady_state_s: 0.4,
            flywheel_nodding_amplitude_mm_simulated: 0.14,
            flywheel_nodding_amplitude_mm_measured: 0.12,
        },
        solver: SolverReport::new(&stats, run.wall_time_s),
        order_one_restarts: run.order_one_restarts,
        order_one_caps: run.order_one_caps,
    };
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    println!(
        "{}: mean {:.0} rpm, fluctuation ±{:.1} rpm, steady after {:.3} s, dominant order {}, nodding ±{:.4} mm (three rim probes); {:.2} s wall, {} steps, {} step caps and {} restarts out of the order-1 lock; plots and CSV in {}",
        summary.crankshaft,
        summary.mean_speed_rpm,
        summary.speed_fluctuation_rpm,
        summary.time_to_steady_state_s,
        summary.dominant_torsional_order,
        summary.flywheel_nodding_amplitude_mm,
        summary.solver.wall_time_s,
        summary.solver.steps,
        summary.order_one_caps,
        summary.order_one_restarts,
        args.out.display()
    );
    Ok(())
}
