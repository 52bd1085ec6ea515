//! The `shared/BENCHMARKS.md` slider-crank, free from top dead centre at 100 rad/s.
//!
//! `cargo run --release --bin slider-crank -- --out out/slider-crank` writes `results.csv`
//! (every body and joint channel, plus the unwrapped crank angle and the kinetic energy),
//! `crank.svg` and `summary.json`, and prints the crank angle at 1 s against the benchmark's
//! reference value.

use anyhow::Context;
use clap::Parser;
use examples::slider_crank::{Drive, SliderCrank, crank_angle, kinetic_energy_at_tdc};
use mbd_core::results::{CsvSink, ResultSink};
use mbd_core::{Simulation, SimulationOptions};
use mbd_plot::chart::{Series, line_plot};
use std::f64::consts::PI;
use std::path::PathBuf;

/// Reference unwrapped crank angle at t = 1 s, rad (BENCHMARKS.md).
const REFERENCE_ANGLE_1S: f64 = 80.947491;

#[derive(Parser)]
#[command(about = "Free slider-crank benchmark: simulate, write CSV, SVG plots and a JSON summary")]
struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/slider-crank")]
    out: PathBuf,
    /// Simulated time, s.
    #[arg(long, default_value_t = 1.0)]
    t_end: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = 1e-3)]
    output_step: f64,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value_t = 1e-10)]
    rtol: f64,
}

#[derive(serde::Serialize)]
struct Summary {
    t_end_s: f64,
    crank_angle_rad: f64,
    reference_crank_angle_1s_rad: f64,
    crank_angle_error_rad: Option<f64>,
    kinetic_energy_reference_j: f64,
    max_energy_error_relative: f64,
    max_constraint_violation: f64,
    wall_time_s: f64,
    steps: u64,
    residual_evals: u64,
    jacobian_evals: u64,
    newton_iterations: u64,
    newton_failures: u64,
    error_test_failures: u64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let params = SliderCrank::default();
    let (model, ids) = params.build(Drive::Free)?;
    let options = SimulationOptions {
        rtol: args.rtol,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(&model, &options)?;
    let csv_path = args.out.join("results.csv");
    let mut csv =
        CsvSink::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?;
    let mut names = sim.channel_names();
    names.extend(["crank.angle".to_string(), "kinetic_energy".to_string()]);
    csv.begin(&names)?;
    let e_ref = kinetic_energy_at_tdc(&params);
    let (mut unwrapped, mut last, mut de, mut violation): (f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0);
    let (mut speed, mut piston) = (Vec::new(), Vec::new());
    let mut row = Vec::new();
    let n = (args.t_end / args.output_step).round() as usize;
    let mut failure = None;
    for k in 0..=n {
        if let Err(e) = sim.advance_to(k as f64 * args.output_step) {
            failure = Some(e);
            break;
        }
        let a = crank_angle(&sim.body(ids.crank).orientation);
        let mut d = a - last;
        d -= 2.0 * PI * (d / (2.0 * PI)).round();
        unwrapped += d;
        last = a;
        let energy = sim.kinetic_energy();
        de = de.max((energy - e_ref).abs() / e_ref);
        violation = violation.max(sim.constraint_violation());
        sim.channel_values(&mut row);
        row.extend([unwrapped, energy]);
        csv.record(&row)?;
        speed.push((sim.t(), sim.body(ids.crank).angular_velocity.z));
        piston.push((sim.t(), sim.body(ids.slider).position.x));
    }
    csv.finish()?;
    if let Some(e) = failure {
        anyhow::bail!(
            "{e} (results up to t = {} s are in {})",
            sim.t(),
            csv_path.display()
        );
    }
    let wall = start.elapsed().as_secs_f64();
    let stats = sim.statistics();
    let at_one = (args.t_end == 1.0).then(|| (unwrapped - REFERENCE_ANGLE_1S).abs());
    let summary = Summary {
        t_end_s: sim.t(),
        crank_angle_rad: unwrapped,
        reference_crank_angle_1s_rad: REFERENCE_ANGLE_1S,
        crank_angle_error_rad: at_one,
        kinetic_energy_reference_j: e_ref,
        max_energy_error_relative: de,
        max_constraint_violation: violation,
        wall_time_s: wall,
        steps: stats.steps,
        residual_evals: stats.residual_evals,
        jacobian_evals: stats.jacobian_evals,
        newton_iterations: stats.newton_iterations,
        newton_failures: stats.newton_failures,
        error_test_failures: stats.error_test_failures,
    };
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    line_plot(
        &args.out.join("crank_speed.svg"),
        "Slider-crank: crank speed",
        "time (s)",
        "crank speed (rad/s)",
        &[Series {
            label: "crank",
            points: speed,
        }],
    )?;
    line_plot(
        &args.out.join("piston.svg"),
        "Slider-crank: piston position",
        "time (s)",
        "x (m)",
        &[Series {
            label: "slider",
            points: piston,
        }],
    )?;
    println!(
        "slider-crank, free from TDC at {} rad/s, {} s simulated in {wall:.3} s wall",
        params.crank_speed,
        sim.t()
    );
    println!("  crank angle      {unwrapped:.7} rad (reference at 1 s: {REFERENCE_ANGLE_1S})");
    if let Some(err) = at_one {
        println!("  angle error      {err:.2e} rad");
    }
    println!("  energy error     {de:.2e} (relative to {e_ref} J)");
    println!("  max |Phi|        {violation:.2e}");
    println!(
        "  IDA              {} steps, {} residuals, {} Jacobians, {} Newton failures",
        stats.steps, stats.residual_evals, stats.jacobian_evals, stats.newton_failures
    );
    println!(
        "  wrote            {}/{{results.csv, summary.json, crank_speed.svg, piston.svg}}",
        args.out.display()
    );
    Ok(())
}
