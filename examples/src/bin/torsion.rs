//! Torsional natural frequencies of a lumped model (seed 001): the eigen solution and the
//! Holzer tabulation, for the model as given (with its springs to ground, e.g. the grid) and
//! as an island (without them); `summary.json` and the Holzer tables as Markdown.
//!
//! `cargo run --release --bin torsion -- engine-models/models/genset_6cyl.ron --out DIR`
//!
//! Critical speeds, phase-vector sums, forced response and plots (issue 19 items 3 and 7)
//! are not written yet.

use anyhow::Context;
use clap::Parser;
use engine_models::torsion::{HolzerMode, Mode, TorsionModel, TorsionSpec};
use serde::Serialize;
use std::path::PathBuf;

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
    let summary = Summary {
        model: model.name.clone(),
        stations: model.station_names.clone(),
        natural_frequencies_hz: as_given.eigen_hz.clone(),
        natural_frequencies_island_hz: island.eigen_hz.clone(),
        holzer_frequencies_hz: as_given.holzer_hz.clone(),
        holzer_frequencies_island_hz: island.holzer_hz.clone(),
        as_given,
        island,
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
    println!("wrote {} and {}", path.display(), tables.display());
    Ok(())
}
