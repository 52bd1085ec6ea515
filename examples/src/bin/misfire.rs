//! Weak-cylinder (misfire) detection from crankshaft tooth timing (seed 001 §4.3; issue 19
//! item 7b), and the synthesized development data it was tried on.
//!
//! ```text
//! misfire TEETH.csv --teeth 36 --model engine-models/models/genset_6cyl.ron --json OUT.json [--plots DIR]
//! misfire --synthesize OUT.csv --teeth 36 --model M.ron [--weak K:R] [--seed N] [--cycles 20] [--pressure alternative]
//! misfire --confusion DIR --model M.ron [--pressure alternative]
//! ```
//!
//! The first form reads a tooth-timing file (`../shared/genset.md`) and writes `weak_cylinder`
//! (0 healthy, k for cylinder k, null when the noise does not allow a decision),
//! `confidence`, the three orders' amplitudes and phases with the per-order readings, to
//! OUT.json; `--plots` adds `phase_diagrams.png`. The second synthesizes a file from the
//! time-domain genset with genset.md's noise. The third runs the confusion study: 36 weak
//! cases (every cylinder at reductions 0.05, 0.1, 0.2, 0.3, 0.5 and 1) and 12 healthy engines
//! (independent seeds) per wheel (36 and 60 teeth), `confusion.json` and `confusion.md`;
//! `--pressure alternative` makes the data with another burn law than the detector's (the
//! sensitivity to the pressure model).

use anyhow::{Context, bail};
use clap::Parser;
use engine_models::combustion::SingleZoneParameters;
use engine_models::misfire::Genset;
use engine_models::misfire::detect::Verdict;
use engine_models::misfire::synth::{
    SynthCase, SynthSettings, ToothNoise, case_rng, edges_from_history, record_start,
};
use engine_models::misfire::teeth::ToothRecord;
use engine_models::torsion::TorsionSpec;
use engine_models::torsion::excitation::{
    alternative_combustion_parameters, genset_combustion_parameters,
};
use examples::flags::{Allowed, CYCLES, count};
use mbd_plot::genset::{PhaseMark, PhasePanel, phase_diagrams};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Teeth on the wheel: 8 (a coarse trigger wheel) to 720 (a 0.5° encoder).
const TEETH: std::ops::RangeInclusive<i64> = 8..=720;
/// Reduction of a weak cylinder: 0 (healthy) to 1 (no gauge pressure at all).
const REDUCTION: Allowed = Allowed::closed(0.0, 1.0, "");

/// `K:R`, cylinder K (1-based; checked against the model later) weak by the fraction R.
fn weak(s: &str) -> Result<(usize, f64), String> {
    let Some((k, r)) = s.split_once(':') else {
        return Err("expected K:R, e.g. 5:0.3 (cylinder 5, gauge pressure times 0.7)".into());
    };
    let k: usize = k
        .parse()
        .map_err(|_| format!("K: \"{k}\" is not a cylinder number (1, 2, ...)"))?;
    if k == 0 {
        return Err("K: cylinders are numbered from 1".into());
    }
    let r = REDUCTION.parse(r).map_err(|e| format!("R: {e}"))?;
    Ok((k, r))
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Pressure {
    /// The detector's own cylinder model (Wiebe m = 2, 60° from 4° before TDC).
    Nominal,
    /// Another burn (Wiebe m = 1, 45° from 10° before TDC), calibrated to the same power.
    Alternative,
}

#[derive(Parser)]
#[command(about = "Weak-cylinder detection from crankshaft tooth timing (orders 1/2, 1, 3/2)")]
struct Args {
    /// Tooth-timing file (CSV `tooth,t_us`).
    teeth_file: Option<PathBuf>,
    /// Teeth on the wheel, 8 to 720.
    #[arg(long, default_value_t = 36, value_parser = count(TEETH))]
    teeth: usize,
    /// Torsional model with an engine section.
    #[arg(long, default_value = "engine-models/models/genset_6cyl.ron")]
    model: PathBuf,
    /// Output JSON of the detection.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Directory for the phase-angle diagrams.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Write a synthesized tooth-timing file here instead of reading one.
    #[arg(long)]
    synthesize: Option<PathBuf>,
    /// The weak cylinder of --synthesize, K:R (R in [0, 1]); healthy without.
    #[arg(long, value_parser = weak)]
    weak: Option<(usize, f64)>,
    /// RNG seed of --synthesize.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Whole 720° cycles of --synthesize, 1 to 1000.
    #[arg(long, default_value_t = 20, value_parser = count(CYCLES))]
    cycles: usize,
    /// Run the confusion study into this directory.
    #[arg(long)]
    confusion: Option<PathBuf>,
    /// Pressure model of the synthesized data (--synthesize, --confusion).
    #[arg(long, value_enum, default_value_t = Pressure::Nominal)]
    pressure: Pressure,
    /// --synthesize from the framework's multibody crank train (engine_models::runs::genset:
    /// a rigid crank, no cycle-to-cycle variation) instead of the lumped chain.
    #[arg(long)]
    multibody: bool,
    /// Time simulated before the record, s (1 to 10).
    #[arg(long, default_value_t = 2.0, value_parser = settle)]
    settle: f64,
}

/// Settling time ([1, 10] s: the grid mode decays by e^−3.9 per second).
fn settle(s: &str) -> Result<f64, String> {
    Allowed::closed(1.0, 10.0, "s").parse(s)
}

fn params(p: Pressure) -> fn(f64, f64) -> SingleZoneParameters {
    match p {
        Pressure::Nominal => genset_combustion_parameters,
        Pressure::Alternative => alternative_combustion_parameters,
    }
}

#[derive(Serialize)]
struct Output<'a> {
    file: String,
    teeth: usize,
    model: String,
    #[serde(flatten)]
    verdict: &'a Verdict,
    wall_time_s: f64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let modes = [
        args.teeth_file.is_some(),
        args.synthesize.is_some(),
        args.confusion.is_some(),
    ];
    if modes.iter().filter(|&&m| m).count() != 1 {
        bail!("give exactly one of TEETH.csv, --synthesize FILE or --confusion DIR");
    }
    let start = Instant::now();
    let spec = TorsionSpec::from_file(&args.model)?;
    let layout = spec
        .engine_layout()
        .with_context(|| format!("{}: no engine section", args.model.display()))?;
    if let Some((k, _)) = args.weak
        && k > layout.firing.len()
    {
        bail!(
            "--weak {k}:...: the model has {} cylinders",
            layout.firing.len()
        );
    }
    if let Some(out) = &args.synthesize {
        let g = Genset::with_pressure(&spec, params(args.pressure)).map_err(anyhow::Error::msg)?;
        let case = SynthCase {
            weak: args.weak,
            teeth: args.teeth,
            cycles: args.cycles,
            seed: args.seed,
            noise: ToothNoise::genset(),
        };
        let settings = SynthSettings {
            settle: args.settle,
            ..SynthSettings::default()
        };
        let rec = if args.multibody {
            multibody_record(&g, &case, &settings)?
        } else {
            g.synthesize(&case, &settings)
        };
        std::fs::write(out, rec.to_csv())
            .with_context(|| format!("cannot write {}", out.display()))?;
        println!("wrote {} ({} edges)", out.display(), rec.times.len());
        return Ok(());
    }
    if let Some(dir) = &args.confusion {
        return confusion(&spec, dir, args.pressure);
    }
    let path = args.teeth_file.as_ref().expect("checked");
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let rec = ToothRecord::parse(&text, &path.display().to_string(), args.teeth)?;
    // A wrong --teeth scales the speed: refuse a mean speed more than 10 % from the model's.
    let (_, speed) = rec.speed();
    let mean = speed.iter().sum::<f64>() / speed.len() as f64;
    if (mean / layout.speed - 1.0).abs() > 0.10 {
        bail!(
            "{}: the mean speed with --teeth {} is {:.0} rpm, more than 10 % from the model's {:.0} rpm: is the tooth count right?",
            path.display(),
            args.teeth,
            mean * 30.0 / std::f64::consts::PI,
            layout.speed * 30.0 / std::f64::consts::PI
        );
    }
    let g = Genset::new(&spec).map_err(anyhow::Error::msg)?;
    let det = g
        .detector(ToothNoise::genset())
        .map_err(anyhow::Error::msg)?;
    let v = det.detect(&rec);
    let wall = start.elapsed().as_secs_f64();
    let out = Output {
        file: path.display().to_string(),
        teeth: args.teeth,
        model: args.model.display().to_string(),
        verdict: &v,
        wall_time_s: wall,
    };
    let json = serde_json::to_string_pretty(&out)?;
    match &args.json {
        Some(p) => {
            std::fs::write(p, &json).with_context(|| format!("cannot write {}", p.display()))?
        }
        None => println!("{json}"),
    }
    println!(
        "weak_cylinder: {}  confidence {:.4}  (most probable {}, reduction {:.3} ± {:.3}, load scale {:.3}, {} cycles, {:.3} s)",
        v.weak_cylinder.map_or("null".into(), |k| k.to_string()),
        v.confidence,
        v.most_probable,
        if v.most_probable > 0 {
            v.reduction_estimate[v.most_probable - 1]
        } else {
            0.0
        },
        if v.most_probable > 0 {
            v.reduction_sigma[v.most_probable - 1]
        } else {
            0.0
        },
        v.load_scale,
        v.cycles,
        wall
    );
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        plot(&dir.join("phase_diagrams.png"), &v)?;
    }
    Ok(())
}

/// A tooth record from the multibody genset: the cylinders' gauge scales drawn as the lumped
/// synthesizer draws them (imbalance, times `1 − r` on the weak one), the run recorded every
/// 1° of crank angle, the wheel's errors and the jitter as [`edges_from_history`] adds them.
fn multibody_record(
    g: &Genset,
    case: &SynthCase,
    settings: &SynthSettings,
) -> anyhow::Result<ToothRecord> {
    use rand_distr::Distribution;
    let mut rng = case_rng(case.seed);
    let imb = rand_distr::Normal::new(0.0, case.noise.imbalance)?;
    let n = g.layout.firing.len();
    let gauge: Vec<f64> = (0..n)
        .map(|c| {
            let mut s = 1.0 + imb.sample(&mut rng);
            if let Some((k, r)) = case.weak
                && k == c + 1
            {
                s *= 1.0 - r;
            }
            s
        })
        .collect();
    let mb = engine_models::runs::genset::build(g, &gauge)?;
    let (_, t_start) = record_start(g.layout.speed, settings.settle);
    let t_end = t_start + (case.cycles as f64 + 0.05) * 4.0 * std::f64::consts::PI / g.layout.speed;
    let t0 = Instant::now();
    let h = engine_models::runs::genset::run(
        &mb,
        t_end,
        t_start - 0.01,
        1f64.to_radians() / g.layout.speed,
    )?;
    println!(
        "multibody run: {t_end:.3} s simulated in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    Ok(edges_from_history(
        &h,
        g.layout.speed,
        settings.settle,
        case,
        &mut rng,
    ))
}

/// The three phase-angle diagrams: each cylinder's mark at the phase of its weak signature
/// (the model's transfer function), the measured vector (less the healthy engine's content)
/// scaled so that a fully weak cylinder (r = 1) would reach the circle.
fn plot(path: &Path, v: &Verdict) -> anyhow::Result<()> {
    let panels: Vec<PhasePanel> = v
        .orders
        .iter()
        .map(|o| {
            let unit = o.expected_amplitude_rad_s.iter().sum::<f64>()
                / o.expected_amplitude_rad_s.len() as f64;
            let a = o.residual_phase_deg.to_radians();
            let len = (o.residual_amplitude_rad_s / unit).min(1.3);
            let noise = o.noise_rad_s / unit;
            PhasePanel {
                title: format!("order {}: measured vs cylinder marks", o.order),
                marks: marks(&o.expected_phase_deg, &o.nearest),
                arrows: vec![(
                    format!(
                        "measured, {:.3} rad/s (r-equiv. {:.3}, noise {:.3})",
                        o.residual_amplitude_rad_s, len, noise
                    ),
                    len * a.sin(),
                    len * a.cos(),
                    1,
                )],
                note: format!("nearest: {:?}  (miss {:.0}°)", o.nearest, o.miss_deg),
            }
        })
        .collect();
    phase_diagrams(path, &panels)
}

/// One mark per distinct phase (within 1°), labelled with every cylinder there ("1,6").
fn marks(phases_deg: &[f64], nearest: &[usize]) -> Vec<PhaseMark> {
    let mut out: Vec<(f64, Vec<usize>)> = Vec::new();
    for (k, &p) in phases_deg.iter().enumerate() {
        let near = |q: f64| ((p - q + 540.0).rem_euclid(360.0) - 180.0).abs() < 1.0;
        match out.iter_mut().find(|(q, _)| near(*q)) {
            Some((_, ks)) => ks.push(k + 1),
            None => out.push((p, vec![k + 1])),
        }
    }
    out.into_iter()
        .map(|(p, ks)| PhaseMark {
            colour: if ks.iter().any(|k| nearest.contains(k)) {
                1
            } else {
                0
            },
            label: ks
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(","),
            angle: p.to_radians(),
        })
        .collect()
}

#[derive(Serialize)]
struct CaseResult {
    teeth: usize,
    true_cylinder: usize,
    reduction: f64,
    seed: u64,
    weak_cylinder: Option<usize>,
    confidence: f64,
    most_probable: usize,
    reduction_estimate: f64,
    vote_winner: Option<usize>,
    detect_s: f64,
}

fn confusion(spec: &TorsionSpec, dir: &Path, pressure: Pressure) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let data = Genset::with_pressure(spec, params(pressure)).map_err(anyhow::Error::msg)?;
    let nominal = Genset::new(spec).map_err(anyhow::Error::msg)?;
    let det = nominal
        .detector(ToothNoise::genset())
        .map_err(anyhow::Error::msg)?;
    let mut md = String::new();
    for (what, g) in [("detector", &nominal), ("data", &data)] {
        let c = &g.cylinder;
        md.push_str(&format!(
            "- {what}'s cylinder: {:.2} mg fuel per cycle, {:.2} kW brake, peak {:.1} bar at {:.1}°; gas-torque harmonics of one cylinder at orders 0.5, 1, 1.5: {}\n",
            c.fuel_mass * 1e6,
            c.brake_power / 1e3,
            c.peak_pressure / 1e5,
            c.peak_angle.to_degrees(),
            [0usize, 1, 2]
                .map(|k| {
                    let h = g.torque.gas_harmonics[k];
                    format!("{:.1} N m at {:.1}°", h.amplitude(), h.phase().to_degrees())
                })
                .join(", ")
        ));
    }
    md.push('\n');
    let n = det.layout.firing.len();
    let reductions = [0.05, 0.1, 0.2, 0.3, 0.5, 1.0];
    let mut results = Vec::new();
    for (w, teeth) in [36usize, 60].into_iter().enumerate() {
        let mut cases: Vec<(usize, f64)> = Vec::new();
        // Every cylinder meets every reduction once.
        for &r in &reductions {
            for k in 1..=n {
                cases.push((k, r));
            }
        }
        cases.extend((0..12).map(|_| (0, 0.0)));
        // matrix[true][detected], detected n + 1 = refused.
        let mut matrix = vec![vec![0usize; n + 2]; n + 1];
        for (c, &(k, r)) in cases.iter().enumerate() {
            let seed = 10_000 * (w as u64 + 1)
                + c as u64
                + if pressure == Pressure::Alternative {
                    500
                } else {
                    0
                };
            let case = SynthCase {
                weak: (k > 0).then_some((k, r)),
                teeth,
                cycles: 20,
                seed,
                noise: ToothNoise::genset(),
            };
            let rec = data.synthesize(&case, &SynthSettings::default());
            let t = Instant::now();
            let v = det.detect(&rec);
            let dt = t.elapsed().as_secs_f64();
            matrix[k][v.weak_cylinder.unwrap_or(n + 1)] += 1;
            results.push(CaseResult {
                teeth,
                true_cylinder: k,
                reduction: r,
                seed,
                weak_cylinder: v.weak_cylinder,
                confidence: v.confidence,
                most_probable: v.most_probable,
                reduction_estimate: if v.most_probable > 0 {
                    v.reduction_estimate[v.most_probable - 1]
                } else {
                    0.0
                },
                vote_winner: v.vote_winner,
                detect_s: dt,
            });
        }
        md.push_str(&format!(
            "## {teeth} teeth ({} cases, pressure model of the data: {})\n\nRows: truth (0 healthy); columns: detected (null = refused).\n\n| truth \\ detected | 0 |",
            cases.len(),
            if pressure == Pressure::Nominal { "nominal" } else { "alternative" }
        ));
        for k in 1..=n {
            md.push_str(&format!(" {k} |"));
        }
        md.push_str(" null |\n|---|");
        md.push_str(&"---:|".repeat(n + 2));
        md.push('\n');
        for (k, row) in matrix.iter().enumerate() {
            md.push_str(&format!("| {k} |"));
            for c in row {
                md.push_str(&format!(" {c} |"));
            }
            md.push('\n');
        }
        md.push_str("\n| reduction | right | wrong cylinder (false alarm if 0) | called healthy | refused |\n|---:|---:|---:|---:|---:|\n");
        let mut rs: Vec<f64> = vec![0.0];
        rs.extend(reductions);
        for r in rs {
            let sel: Vec<&CaseResult> = results
                .iter()
                .filter(|c| c.teeth == teeth && c.reduction == r)
                .collect();
            let count = |f: &dyn Fn(&CaseResult) -> bool| sel.iter().filter(|c| f(c)).count();
            let right = count(&|c| c.weak_cylinder == Some(c.true_cylinder));
            let refused = count(&|c| c.weak_cylinder.is_none());
            let wrong =
                count(&|c| matches!(c.weak_cylinder, Some(d) if d != c.true_cylinder && d != 0));
            let missed = count(&|c| c.true_cylinder != 0 && c.weak_cylinder == Some(0));
            md.push_str(&format!(
                "| {r} | {right}/{} | {wrong} | {missed} | {refused} |\n",
                sel.len()
            ));
        }
        md.push('\n');
    }
    let worst = results.iter().map(|c| c.detect_s).fold(0.0, f64::max);
    md.push_str(&format!(
        "Slowest detection (the detector alone, release): {worst:.4} s.\n"
    ));
    std::fs::write(dir.join("confusion.md"), &md)?;
    std::fs::write(
        dir.join("confusion.json"),
        serde_json::to_string_pretty(&results)?,
    )?;
    print!("{md}");
    Ok(())
}
