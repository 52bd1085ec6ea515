//! The engine-mounts run's analysis (seed 000, Figs 1-4): order spectra of the mount forces
//! (three channels per mount, nine for the seed's three mounts) at half and whole orders, the
//! channels rebuilt low-passed at an order, the correlation of two runs (eq 2) and their
//! largest relative difference at an order. The grid plots of these (a row per mount) are
//! `mbd_plot::mounts`.

use crate::mounted::MountedEngineSpec;
use crate::mounted::run::MountHistory;
use crate::orders::{OrderSpectrum, order_spectrum};
use anyhow::Context;
use mbd_model::Override;
use std::f64::consts::PI;
use std::path::Path;

/// The mounted-engine description `path` (the bundled seed-000 six,
/// `models/six_cylinder_12_7l.ron`, by default) with parameter overrides
/// ([`mbd_model::overrides`]: `dynamometer.speed_gain`,
/// `optimized.mounts[mount_front].stiffness[2]`); errors give the file, line and column.
pub fn mounted_spec_with(
    path: Option<&Path>,
    overrides: &[Override],
) -> anyhow::Result<MountedEngineSpec> {
    use super::whirl::{description, located};
    let (src, file) = description(
        path,
        crate::mounted::SIX_CYLINDER_RON,
        "six_cylinder_12_7l.ron",
    )?;
    let src = mbd_model::apply_overrides_as::<MountedEngineSpec>(&src, &file, overrides)
        .map_err(located)?;
    MountedEngineSpec::from_ron(&src, &file).map_err(located)
}

/// Highest order analysed (the seed's model predicts orders up to 6).
pub const MAX_ORDER: f64 = 6.0;

/// Direction labels of the columns.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// The order spectra of a run's mount channels, `[mount][axis]`, over its whole cycles
/// (`cycles` of 720° at the end of the record).
pub fn spectra(h: &MountHistory, cycles: usize) -> anyhow::Result<Vec<[OrderSpectrum; 3]>> {
    // A crank that stalled or turned back has no orders: say so, where it happened.
    if let Some(k) = h.speed_rpm.iter().position(|w| w.is_nan() || *w <= 0.0) {
        anyhow::bail!(
            "the crank speed fell to {:.1} rpm at t = {:.4} s: the engine stalled or turned \
             back (a load it cannot carry, or too little flywheel for its cylinders' pulses), \
             so the mount forces have no engine orders",
            h.speed_rpm[k],
            h.time.get(k).copied().unwrap_or(f64::NAN)
        );
    }
    let n_mounts = h.forces.first().map_or(0, |f| f.len());
    (0..n_mounts)
        .map(|m| {
            let one = |a: usize| -> anyhow::Result<OrderSpectrum> {
                let v: Vec<f64> = h.forces.iter().map(|f| f[m][a]).collect();
                order_spectrum(&h.crank_angle, &v, 4.0 * PI, cycles, MAX_ORDER)
                    .with_context(|| format!("order spectrum of mount {m}, {}", AXES[a]))
            };
            Ok([one(0)?, one(1)?, one(2)?])
        })
        .collect()
}

/// A channel rebuilt from its spectrum up to `max_order` (the mean and the orders at or below
/// it: an ideal low-pass in the order domain, as the seed's Figs 3-4 filter at the third
/// order), at crank angles `angles` (rad).
pub fn low_passed(s: &OrderSpectrum, max_order: f64, angles: &[f64]) -> Vec<f64> {
    angles
        .iter()
        .map(|&a| {
            s.mean
                + s.components()
                    .iter()
                    .filter(|c| c.order <= max_order + 1e-9)
                    .map(|c| c.amplitude * (c.order * a + c.phase).cos())
                    .sum::<f64>()
        })
        .collect()
}

/// The correlation coefficient of eq 2 of seed 000 between two runs' channels (nine for three
/// mounts), each
/// rebuilt from its spectrum with the mean removed and low-passed at `max_order` (the
/// seed's Table 6 compares at "≤ 3rd order" and "≤ 200 Hz"), over one whole 720° cycle
/// sampled at 1440 points (the rebuilt channels repeat every cycle, so this is the
/// whole-cycle average exactly).
pub fn correlation(
    a: &[[OrderSpectrum; 3]],
    b: &[[OrderSpectrum; 3]],
    max_order: f64,
) -> anyhow::Result<f64> {
    let angles: Vec<f64> = (0..1440).map(|k| 4.0 * PI * k as f64 / 1440.0).collect();
    let channels = |s: &[[OrderSpectrum; 3]]| -> Vec<Vec<f64>> {
        s.iter()
            .flatten()
            .map(|sp| {
                low_passed(sp, max_order, &angles)
                    .into_iter()
                    .map(|v| v - sp.mean)
                    .collect()
            })
            .collect()
    };
    Ok(crate::correlation::correlation_coefficient(
        &channels(a),
        &channels(b),
    )?)
}

/// The largest difference of two sets of spectra at `order`, relative to the largest
/// amplitude of the first set at that order: `max_ch |c_a − c_b| / max_ch |c_a|` (complex
/// amplitudes, so phase differences count).
pub fn max_relative_difference(
    a: &[[OrderSpectrum; 3]],
    b: &[[OrderSpectrum; 3]],
    order: f64,
) -> f64 {
    let (mut diff, mut scale) = (0.0f64, 0.0f64);
    for (ma, mb) in a.iter().zip(b) {
        for (sa, sb) in ma.iter().zip(mb) {
            let (pa, pb) = (sa.phasor_at(order), sb.phasor_at(order));
            if let (Some(pa), Some(pb)) = (pa, pb) {
                diff = diff.max((pa + pb * -1.0).amplitude());
                scale = scale.max(pa.amplitude());
            }
        }
    }
    if scale > 0.0 { diff / scale } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record whose crank turned back is refused with when and why, not with the order
    /// analysis's "the crank angle must increase strictly".
    #[test]
    fn a_stalled_crank_is_refused_with_its_time() {
        let n = 200;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        // 1200 rpm falling through zero at sample 150.
        let speed_rpm: Vec<f64> = (0..n)
            .map(|k| 1200.0 * (150.0 - k as f64) / 150.0)
            .collect();
        let mut angle = 0.0;
        let crank_angle: Vec<f64> = speed_rpm
            .iter()
            .map(|w| {
                angle += w * PI / 30.0 * 1e-3;
                angle
            })
            .collect();
        let h = MountHistory {
            time,
            crank_angle,
            speed_rpm,
            forces: vec![vec![[0.0; 3]]; n],
        };
        let e = spectra(&h, 1).unwrap_err().to_string();
        assert!(
            e.contains("the crank speed fell to 0.0 rpm at t = 0.1500 s")
                && e.contains("stalled or turned back"),
            "{e}"
        );
    }
}
