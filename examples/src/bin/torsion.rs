//! Torsional natural frequencies of a lumped model (seed 001): the eigen solution and the
//! Holzer tabulation, for the model as given (with its springs to ground, e.g. the grid) and
//! as an island (without them); `summary.json` and the Holzer tables as Markdown.
//!
//! `cargo run --release --bin torsion -- engine-models/models/genset_6cyl.ron --out DIR
//! [--rpm-range 750:2200]`
//!
//! With an `engine` section in the model (cylinders, firing, pickup) it adds the critical
//! speeds at orders 0.5-12 in the speed range with their phase-vector sums (major/minor), the
//! thesis's equilibrium-amplitude estimate at each critical, and the damped harmonic forced
//! response of every order over the range with the nominal shaft stresses; the excitation is
//! the genset's calibrated cylinder (`engine_models::torsion::excitation`, 130 kW brake at
//! 1500 rpm). Plots: `mode_shapes.png`, `campbell.png`, `forced_response.png` (largest shaft
//! stress, log axis) and `forced_response_free_end.png` (free-end amplitude, log axis).

use anyhow::Context;
use clap::Parser;
use engine_models::torsion::excitation::{
    CylinderTorque, GensetRating, calibrate_genset, genset_slider_crank,
};
use engine_models::torsion::forced::{
    CriticalSpeed, EquilibriumAmplitude, critical_speeds, damping_with_crank_modes,
    equilibrium_amplitude, modal_damping_ratios, order_sweep,
};
use engine_models::torsion::{EngineLayout, HolzerMode, Mode, TorsionModel, TorsionSpec};
use examples::flags::RPM;
use mbd_plot::genset::{Legend, Mark, XySeries, xy_chart, xy_chart_with};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Highest order analysed (issue 19: orders 0.5-12).
const MAX_ORDER: f64 = 12.0;
/// Speed step of the forced-response sweep, rpm.
const SWEEP_STEP_RPM: f64 = 2.0;

/// `FROM:TO` in rpm, both in [`RPM`], FROM < TO.
fn rpm_range(s: &str) -> Result<(f64, f64), String> {
    let Some((a, b)) = s.split_once(':') else {
        return Err("expected FROM:TO in rpm, e.g. 750:2200".into());
    };
    let a = RPM.parse(a).map_err(|e| format!("FROM: {e}"))?;
    let b = RPM.parse(b).map_err(|e| format!("TO: {e}"))?;
    if b <= a {
        return Err(format!("TO ({b} rpm) must exceed FROM ({a} rpm)"));
    }
    Ok((a, b))
}

#[derive(Parser)]
#[command(
    about = "Torsional natural frequencies (eigen and Holzer) of a lumped model: summary.json"
)]
struct Args {
    /// Torsional model (RON), e.g. engine-models/models/genset_6cyl.ron.
    model: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "out/torsion")]
    out: PathBuf,
    /// Speed range FROM:TO, rpm (each in [300, 8000]) for the critical speeds and the forced
    /// response.
    #[arg(long, default_value = "750:2200", value_parser = rpm_range)]
    rpm_range: (f64, f64),
}

/// One model's frequencies both ways; rad/s and Hz as labelled.
#[derive(Serialize)]
struct Frequencies {
    eigen_rad_s: Vec<f64>,
    eigen_hz: Vec<f64>,
    holzer_rad_s: Vec<f64>,
    holzer_hz: Vec<f64>,
    /// Largest |ω_Holzer − ω_eigen| / ω_eigen over the elastic modes.
    max_relative_difference: f64,
    rigid_body_modes: usize,
    /// Holzer tables, one Markdown string per mode.
    holzer_tables_markdown: Vec<String>,
}

#[derive(Serialize)]
struct Summary {
    model: String,
    stations: Vec<String>,
    /// Undamped, ascending, of the model as given (with its springs to ground), Hz.
    natural_frequencies_hz: Vec<f64>,
    /// The same without springs to ground (the rigid-body mode at 0 included), Hz.
    natural_frequencies_island_hz: Vec<f64>,
    /// The Holzer scan's frequencies of the model as given, Hz.
    holzer_frequencies_hz: Vec<f64>,
    /// The Holzer scan's frequencies of the island, Hz.
    holzer_frequencies_island_hz: Vec<f64>,
    as_given: Frequencies,
    island: Frequencies,
    /// Critical speeds in the range, by rpm (needs the model's `engine` section).
    critical_speeds: Vec<CriticalSpeed>,
    /// The equilibrium-amplitude estimate at each critical speed.
    equilibrium_amplitudes: Vec<EquilibriumSummary>,
    /// The damped harmonic response per order over the range.
    forced_response: Vec<OrderSummary>,
    /// How the cylinder torque was calibrated.
    excitation: Option<ExcitationSummary>,
}

#[derive(Serialize)]
struct ExcitationSummary {
    brake_power_kw: f64,
    speed_rpm: f64,
    fuel_mg_per_cycle: f64,
    indicated_work_j: f64,
    peak_pressure_bar: f64,
    peak_angle_deg: f64,
    mean_indicated_torque_per_cylinder_nm: f64,
    /// |c_q| of one cylinder at the operating speed, N m, orders 0.5..12.
    harmonic_amplitudes_nm: Vec<f64>,
    calibration: &'static str,
}

#[derive(Serialize)]
struct EquilibriumSummary {
    #[serde(flatten)]
    estimate: EquilibriumAmplitude,
    max_stress_mpa: f64,
    max_stress_shaft: String,
}

#[derive(Serialize)]
struct OrderSummary {
    order: f64,
    kind: &'static str,
    peak_rpm: f64,
    peak_max_stress_mpa: f64,
    peak_shaft: String,
    peak_free_end_rad: f64,
    peak_pickup_rad: f64,
    at_operating_speed_max_stress_mpa: f64,
    at_operating_speed_pickup_rad: f64,
    rpm: Vec<f64>,
    free_end_rad: Vec<f64>,
    pickup_rad: Vec<f64>,
    max_stress_mpa: Vec<f64>,
}

fn frequencies(m: &TorsionModel) -> anyhow::Result<Frequencies> {
    let eigen: Vec<Mode> = m.natural_modes()?;
    let holzer: Vec<HolzerMode> = m.holzer()?;
    anyhow::ensure!(
        eigen.len() == holzer.len(),
        "eigen found {} modes, Holzer {}",
        eigen.len(),
        holzer.len()
    );
    let max_relative_difference = eigen
        .iter()
        .zip(&holzer)
        .filter(|(e, _)| !e.rigid)
        .map(|(e, h)| (e.omega_rad_s - h.omega_rad_s).abs() / e.omega_rad_s)
        .fold(0.0, f64::max);
    Ok(Frequencies {
        eigen_rad_s: eigen.iter().map(|e| e.omega_rad_s).collect(),
        eigen_hz: eigen.iter().map(|e| e.frequency_hz).collect(),
        holzer_rad_s: holzer.iter().map(|h| h.omega_rad_s).collect(),
        holzer_hz: holzer.iter().map(|h| h.frequency_hz).collect(),
        max_relative_difference,
        rigid_body_modes: eigen.iter().filter(|e| e.rigid).count(),
        holzer_tables_markdown: holzer.iter().map(HolzerMode::markdown).collect(),
    })
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let spec = TorsionSpec::from_file(&args.model)?;
    let model = spec.model();
    let as_given = frequencies(&model)?;
    let island = frequencies(&model.island())?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut md = String::new();
    for (title, f) in [
        ("As given", &as_given),
        ("Island (no springs to ground)", &island),
    ] {
        md.push_str(&format!("# {} — {title}\n\n", model.name));
        for t in &f.holzer_tables_markdown {
            md.push_str(t);
            md.push('\n');
        }
    }
    let tables = args.out.join("holzer_tables.md");
    std::fs::write(&tables, md).with_context(|| format!("cannot write {}", tables.display()))?;
    let (lo, hi) = args.rpm_range;
    let analysis = match spec.engine_layout() {
        Some(layout) => Some(forced(&model, &layout, lo, hi)?),
        None => {
            println!("no engine section in the model: no critical speeds or forced response");
            None
        }
    };
    let (critical, equilibrium, orders, excitation) = match analysis {
        Some(a) => (a.0, a.1, a.2, Some(a.3)),
        None => (vec![], vec![], vec![], None),
    };
    let summary = Summary {
        model: model.name.clone(),
        stations: model.station_names.clone(),
        natural_frequencies_hz: as_given.eigen_hz.clone(),
        natural_frequencies_island_hz: island.eigen_hz.clone(),
        holzer_frequencies_hz: as_given.holzer_hz.clone(),
        holzer_frequencies_island_hz: island.holzer_hz.clone(),
        as_given,
        island,
        critical_speeds: critical,
        equilibrium_amplitudes: equilibrium,
        forced_response: orders,
        excitation,
    };
    let path = args.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    for (what, f) in [("as given", &summary.as_given), ("island", &summary.island)] {
        println!(
            "{what}: {} modes, Holzer-eigen max relative difference {:.2e}",
            f.eigen_hz.len(),
            f.max_relative_difference
        );
        for (w, hz) in f.eigen_rad_s.iter().zip(&f.eigen_hz) {
            println!("  {w:14.6} rad/s  {hz:12.6} Hz");
        }
    }
    if !summary.critical_speeds.is_empty() {
        println!("critical speeds in {lo}-{hi} rpm (mode, order, rpm, kind, |vector sum|):");
        for c in &summary.critical_speeds {
            println!(
                "  mode {} ({:.2} Hz)  order {:>4}  {:7.1} rpm  {}  {:.4}",
                c.mode, c.frequency_hz, c.order, c.rpm, c.kind, c.vector_sum
            );
        }
        println!(
            "forced response peaks (order, rpm, max stress MPa, shaft; at the operating speed):"
        );
        for o in &summary.forced_response {
            println!(
                "  {:>4}  {:7.1} rpm  {:8.2} MPa  {}  ({:.2} MPa)",
                o.order,
                o.peak_rpm,
                o.peak_max_stress_mpa,
                o.peak_shaft,
                o.at_operating_speed_max_stress_mpa
            );
        }
        plots(&args.out, &model, &summary)?;
    }
    println!("wrote {} and {}", path.display(), tables.display());
    Ok(())
}

type Forced = (
    Vec<CriticalSpeed>,
    Vec<EquilibriumSummary>,
    Vec<OrderSummary>,
    ExcitationSummary,
);

fn forced(m: &TorsionModel, layout: &EngineLayout, lo: f64, hi: f64) -> anyhow::Result<Forced> {
    let modes = m.natural_modes()?;
    let c = damping_with_crank_modes(m, &modes, layout);
    let zeta = modal_damping_ratios(&modes, &c);
    let rating = GensetRating {
        speed: layout.speed,
        ..GensetRating::genset()
    };
    let cyl = calibrate_genset(&rating)?;
    let torque = CylinderTorque::new(&genset_slider_crank(), &cyl.table, layout.speed, MAX_ORDER);
    let critical = critical_speeds(&modes, layout, MAX_ORDER, lo, hi);
    let max_shaft = |s: &[Option<f64>]| {
        s.iter()
            .enumerate()
            .filter_map(|(i, v)| v.map(|v| (i, v)))
            .fold((0, 0.0), |b, (i, v)| if v > b.1 { (i, v) } else { b })
    };
    let equilibrium = critical
        .iter()
        .map(|cs| {
            let cq = torque
                .harmonic_at_speed(cs.order, cs.rpm * std::f64::consts::PI / 30.0)
                .amplitude();
            let e = equilibrium_amplitude(m, &modes, cs.mode, layout, cs.order, cq, zeta[cs.mode]);
            let (i, s) = max_shaft(&e.stress_pa);
            EquilibriumSummary {
                estimate: e,
                max_stress_mpa: s / 1e6,
                max_stress_shaft: m.shaft_names[i].clone(),
            }
        })
        .collect();
    let n = ((hi - lo) / SWEEP_STEP_RPM).round() as usize;
    let rpm: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let op_rpm = layout.speed * 30.0 / std::f64::consts::PI;
    let weights = vec![1.0; layout.firing.len()];
    let k_max = (2.0 * MAX_ORDER).round() as usize;
    let mut orders = Vec::new();
    for k in 1..=k_max {
        let q = k as f64 / 2.0;
        let o = order_sweep(m, layout, &c, &torque, q, &rpm, &weights);
        let p = o.peak();
        let at_op = order_sweep(m, layout, &c, &torque, q, &[op_rpm], &weights);
        orders.push(OrderSummary {
            order: q,
            kind: if engine_models::torsion::forced::is_major_order(q, layout.firing.len()) {
                "major"
            } else {
                "minor"
            },
            peak_rpm: o.rpm[p],
            peak_max_stress_mpa: o.max_stress_pa[p] / 1e6,
            peak_shaft: m.shaft_names[o.max_stress_shaft[p]].clone(),
            peak_free_end_rad: o.amplitude_rad[p][0],
            peak_pickup_rad: o.amplitude_rad[p][layout.pickup],
            at_operating_speed_max_stress_mpa: at_op.max_stress_pa[0] / 1e6,
            at_operating_speed_pickup_rad: at_op.amplitude_rad[0][layout.pickup],
            free_end_rad: o.amplitude_rad.iter().map(|a| a[0]).collect(),
            pickup_rad: o.amplitude_rad.iter().map(|a| a[layout.pickup]).collect(),
            max_stress_mpa: o.max_stress_pa.iter().map(|s| s / 1e6).collect(),
            rpm: o.rpm,
        });
    }
    let excitation = ExcitationSummary {
        brake_power_kw: cyl.brake_power / 1e3,
        speed_rpm: op_rpm,
        fuel_mg_per_cycle: cyl.fuel_mass * 1e6,
        indicated_work_j: cyl.indicated_work,
        peak_pressure_bar: cyl.peak_pressure / 1e5,
        peak_angle_deg: cyl.peak_angle.to_degrees(),
        mean_indicated_torque_per_cylinder_nm: torque.mean,
        harmonic_amplitudes_nm: (1..=k_max)
            .map(|k| torque.harmonic(k as f64 / 2.0).amplitude())
            .collect(),
        calibration: "single-zone model of the genset cylinder (CR 15.5, 2.2 bar gauge boost, \
            Wiebe 60 deg from -4 deg, Woschni); the fuel mass is solved so that 6 cylinders give \
            130 kW brake at 1500 rpm with 1.5 bar FMEP; the peak pressure is an output",
    };
    Ok((critical, equilibrium, orders, excitation))
}

fn plots(out: &Path, m: &TorsionModel, summary: &Summary) -> anyhow::Result<()> {
    let modes = m.natural_modes()?;
    // Mode shapes against the station, each scaled to its largest amplitude (the hub mode's
    // free end is 300 times smaller than its hub's), the first six.
    let shapes: Vec<XySeries> = modes
        .iter()
        .take(6)
        .enumerate()
        .map(|(k, md)| XySeries {
            label: format!(
                "mode {k}: {:.2} Hz ({:.1} rad/s)",
                md.frequency_hz, md.omega_rad_s
            ),
            points: {
                let big = md.shape.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let sign = md.shape[0].signum();
                md.shape
                    .iter()
                    .enumerate()
                    .map(|(i, v)| ((i + 1) as f64, sign * v / big))
                    .collect()
            },
            mark: Mark::LinePoints,
            colour: k,
        })
        .collect();
    let p = out.join("mode_shapes.png");
    xy_chart(
        &p,
        &format!(
            "{}: mode shapes (largest amplitude 1), station 1 = {}, {} = {}",
            m.name,
            m.station_names[0],
            m.len(),
            m.station_names[m.len() - 1]
        ),
        "station (Mass No.)",
        "amplitude (free end positive)",
        &shapes,
        false,
    )?;
    // Campbell diagram: the natural frequencies (Hz) against speed, the order lines
    // f = q n / 60 and the critical speeds.
    let first = summary.forced_response.first().map_or(750.0, |o| o.rpm[0]);
    let last = summary
        .forced_response
        .first()
        .map_or(2200.0, |o| o.rpm[o.rpm.len() - 1]);
    let f_top = MAX_ORDER * last / 60.0 * 1.05;
    let mut camp = Vec::new();
    for (k, md) in modes
        .iter()
        .enumerate()
        .filter(|(_, md)| md.frequency_hz <= f_top)
    {
        camp.push(XySeries {
            label: format!("mode {k} {:.1} Hz", md.frequency_hz),
            points: vec![(first, md.frequency_hz), (last, md.frequency_hz)],
            mark: Mark::Line,
            colour: k,
        });
    }
    for k in 1..=(2.0 * MAX_ORDER) as usize {
        let q = k as f64 / 2.0;
        let major = k % 6 == 0;
        camp.push(XySeries {
            // One legend entry per kind (the lines are labelled by the axes' slopes).
            label: match (major, k) {
                (true, 6) => "orders 3, 6, 9, 12 (major)".into(),
                (false, 1) => "orders 0.5, 1, 1.5, ... (minor)".into(),
                _ => String::new(),
            },
            points: vec![(first, q * first / 60.0), (last, q * last / 60.0)],
            mark: if major { Mark::Line } else { Mark::Thin },
            colour: if major { 7 } else { 9 },
        });
    }
    camp.push(XySeries {
        label: "critical speeds in range".into(),
        points: summary
            .critical_speeds
            .iter()
            .map(|c| (c.rpm, c.frequency_hz))
            .collect(),
        mark: Mark::Points,
        // Not a mode's colour (modes take 0, 1, 2, ...).
        colour: 8,
    });
    xy_chart_with(
        &out.join("campbell.png"),
        &format!(
            "{}: Campbell diagram, natural frequencies and orders 0.5-12",
            m.name
        ),
        "engine speed, rpm",
        "frequency, Hz",
        &camp,
        false,
        Legend::UpperLeft,
    )?;
    // Forced response: the largest shaft stress per order against speed, log axis.
    let shown =
        |o: &&OrderSummary| o.kind == "major" || [0.5, 1.0, 1.5, 4.5, 7.5].contains(&o.order);
    let stress: Vec<XySeries> = summary
        .forced_response
        .iter()
        .filter(shown)
        .enumerate()
        .map(|(k, o)| XySeries {
            label: format!(
                "order {} (peak {:.1} MPa at {:.0} rpm)",
                o.order, o.peak_max_stress_mpa, o.peak_rpm
            ),
            points: o
                .rpm
                .iter()
                .copied()
                .zip(o.max_stress_mpa.iter().copied())
                .collect(),
            mark: Mark::Line,
            colour: k,
        })
        .collect();
    xy_chart(
        &out.join("forced_response.png"),
        &format!(
            "{}: damped forced response, largest nominal shaft stress 16T/(πd³)",
            m.name
        ),
        "engine speed, rpm",
        "stress amplitude, MPa (log)",
        &stress,
        true,
    )?;
    let free: Vec<XySeries> = summary
        .forced_response
        .iter()
        .filter(shown)
        .enumerate()
        .map(|(k, o)| XySeries {
            label: format!("order {}", o.order),
            points: o
                .rpm
                .iter()
                .copied()
                .zip(o.free_end_rad.iter().map(|a| a.to_degrees()))
                .collect(),
            mark: Mark::Line,
            colour: k,
        })
        .collect();
    xy_chart(
        &out.join("forced_response_free_end.png"),
        &format!(
            "{}: damped forced response, free-end (pulley) amplitude",
            m.name
        ),
        "engine speed, rpm",
        "amplitude, degrees (log)",
        &free,
        true,
    )?;
    Ok(())
}
