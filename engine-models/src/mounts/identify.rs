//! Identification of the mount positions from the measured quiescent modal frequencies
//! (seed 000 §3: the paper fitted inertia, centre of mass and mount properties to its modal
//! test with MATLAB's goal attainment; here the positions, which the paper does not give).
//!
//! The fit is [`mbd_core::linear::fit_frequencies`] (bounded Levenberg-Marquardt) over the
//! mount coordinates, each within the bounds a real installation allows
//! ([`PositionBounds::heavy_duty_inline_six`]), optionally with the rear pair mirrored
//! about the engine's vertical mid-plane (`y_rl = −y_rr`, same x and z). Nine coordinates
//! against six frequencies are underdetermined, six (mirrored) just determined with no
//! redundancy to check them, so the result is *a* set of positions that reproduces the
//! frequencies, reported with the coordinates that sit on a bound; the damping it then gives is a prediction, not a fit. Several starting
//! points are tried ([`START_OFFSETS`]) and the best fit kept, since the frequencies are
//! paired by order and a start on the wrong side of a mode crossing converges elsewhere.

use super::modal::MountedMode;
use crate::block::MountSpec;
use mbd_core::linear::{FitError, FitParameter, FrequencyFit, fit_frequencies};
use mbd_core::math::Vec3;

/// The box each mount's elastic centre may lie in, reference frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionBounds {
    /// Per mount: (lower corner, upper corner).
    pub boxes: Vec<(Vec3, Vec3)>,
}

impl PositionBounds {
    /// Bounds for the seed's three mounts, in this order: rear left (−y), rear right, front
    /// ([`crate::mounts::report::modal_report`] checks the names), on a 12.7 L
    /// heavy-duty inline six: rear mounts on the flywheel housing, x 0.9-1.3 m, |y| 0.2-0.6 m;
    /// the single front mount under the front cover, x −0.5 to −0.05 m, within 0.1 m of the
    /// centreline (it carries the crank nose: a real one sits on it); every z from
    /// 0.35 m below the crank axis (the bottom of an SAE 1 flywheel housing, 0.26 m flywheel
    /// radius plus its wall and feet) to 0.45 m above it (the block's deck; the head is not a
    /// mount face).
    pub fn heavy_duty_inline_six() -> Self {
        let z = (-0.35, 0.45);
        PositionBounds {
            boxes: vec![
                (Vec3::new(0.9, -0.6, z.0), Vec3::new(1.3, -0.2, z.1)),
                (Vec3::new(0.9, 0.2, z.0), Vec3::new(1.3, 0.6, z.1)),
                (Vec3::new(-0.5, -0.1, z.0), Vec3::new(-0.05, 0.1, z.1)),
            ],
        }
    }
}

/// The identified positions.
#[derive(Debug, Clone, PartialEq)]
pub struct MountFit {
    /// Identified position of each mount, m.
    pub positions: Vec<[f64; 3]>,
    /// Per mount and axis: whether the coordinate sits on its bound.
    pub on_bound: Vec<[bool; 3]>,
    /// The frequency fit (values in the order of [`MountFit::parameter_names`]).
    pub fit: FrequencyFit,
    /// Names of the fitted coordinates.
    pub parameter_names: Vec<String>,
    /// The modes at the identified positions.
    pub modes: Vec<MountedMode>,
}

/// Starting points tried, as fractions of each coordinate's range added to the given start
/// (clamped into the box): the start itself, then the four corners of a ±25 % square in
/// the two coordinates the frequencies move most (the rear and front mounts' heights).
pub const START_OFFSETS: [(f64, f64); 5] = [
    (0.0, 0.0),
    (0.25, 0.25),
    (0.25, -0.25),
    (-0.25, 0.25),
    (-0.25, -0.25),
];

/// Fit the mount positions of `mounts` (their `position` is the start) so that `modes_of`
/// (the model's quiescent modes for given mounts, lowest first) has `measured_hz` (module
/// docs). With `mirrored`, mounts 0 and 1 are a left/right pair (0 at −y).
pub fn identify_mount_positions<F>(
    modes_of: F,
    mounts: &[MountSpec],
    bounds: &PositionBounds,
    mirrored: bool,
    measured_hz: &[f64],
    weights: &[f64],
) -> Result<MountFit, FitError>
where
    F: Fn(&[MountSpec]) -> Result<Vec<MountedMode>, String>,
{
    let frequencies_of = |m: &[MountSpec]| -> Result<Vec<f64>, String> {
        Ok(modes_of(m)?.iter().map(|m| m.frequency_hz).collect())
    };
    identify_mount_positions_with(
        frequencies_of,
        &modes_of,
        mounts,
        bounds,
        mirrored,
        measured_hz,
        weights,
    )
}

/// [`identify_mount_positions`] with the fit evaluating `frequencies_of` (the quiescent
/// natural frequencies for given mounts, Hz, lowest first: a faster evaluation of the same
/// model, such as [`super::modal::rigid_engine_frequencies`]) and `modes_of` giving the modes
/// at the identified positions.
pub fn identify_mount_positions_with<G, F>(
    frequencies_of: G,
    modes_of: F,
    mounts: &[MountSpec],
    bounds: &PositionBounds,
    mirrored: bool,
    measured_hz: &[f64],
    weights: &[f64],
) -> Result<MountFit, FitError>
where
    G: Fn(&[MountSpec]) -> Result<Vec<f64>, String>,
    F: Fn(&[MountSpec]) -> Result<Vec<MountedMode>, String>,
{
    if bounds.boxes.len() != mounts.len() || (mirrored && mounts.len() < 2) {
        return Err(FitError::Input(format!(
            "{} position boxes for {} mounts{}",
            bounds.boxes.len(),
            mounts.len(),
            if mirrored {
                " (a mirrored pair needs two)"
            } else {
                ""
            }
        )));
    }
    let layout = Layout::new(mounts, bounds, mirrored);
    let place = |p: &[f64]| layout.mounts(mounts, p);
    let evaluate = |p: &[f64]| {
        let f = frequencies_of(&place(p))?;
        Ok(f.into_iter().take(measured_hz.len()).collect())
    };
    let mut best: Option<FrequencyFit> = None;
    for &(dz_rear, dz_front) in &START_OFFSETS {
        let params = layout.parameters(dz_rear, dz_front);
        let fit = match fit_frequencies(evaluate, &params, measured_hz, weights) {
            Ok(f) => f,
            Err(e) if best.is_none() && dz_rear == 0.0 && dz_front == 0.0 => return Err(e),
            Err(_) => continue,
        };
        if best
            .as_ref()
            .is_none_or(|b| fit.rms_fractional_error < b.rms_fractional_error)
        {
            best = Some(fit);
        }
    }
    let fit = best.ok_or_else(|| FitError::Start("no starting point could be analysed".into()))?;
    let placed = place(&fit.values);
    let modes = modes_of(&placed).map_err(FitError::Start)?;
    let mut on_bound = vec![[false; 3]; mounts.len()];
    for (k, &(m, a)) in layout.coords.iter().enumerate() {
        on_bound[m][a] |= fit.on_bound[k];
        if mirrored && m == 1 {
            on_bound[0][a] |= fit.on_bound[k];
        }
    }
    Ok(MountFit {
        positions: placed.iter().map(|m| m.position).collect(),
        on_bound,
        parameter_names: layout.names.clone(),
        fit,
        modes,
    })
}

/// Which coordinates are free: `(mount, axis)`, with mount 0 following mount 1 when mirrored.
struct Layout {
    coords: Vec<(usize, usize)>,
    names: Vec<String>,
    start: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    mirrored: bool,
}

impl Layout {
    fn new(mounts: &[MountSpec], b: &PositionBounds, mirrored: bool) -> Self {
        let mut l = Layout {
            coords: vec![],
            names: vec![],
            start: vec![],
            bounds: vec![],
            mirrored,
        };
        for (m, mount) in mounts.iter().enumerate() {
            if mirrored && m == 0 {
                continue;
            }
            for a in 0..3 {
                l.coords.push((m, a));
                l.names
                    .push(format!("{}.{}", mount.name, ["x", "y", "z"][a]));
                l.start.push(mount.position[a]);
                l.bounds.push((b.boxes[m].0[a], b.boxes[m].1[a]));
            }
        }
        l
    }

    /// The fit's parameters, the heights of the rear mounts (all but the last) moved by
    /// `dz_rear` and the last mount's by `dz_front` of their ranges.
    fn parameters(&self, dz_rear: f64, dz_front: f64) -> Vec<FitParameter> {
        let last = self.coords.last().map_or(0, |c| c.0);
        self.coords
            .iter()
            .enumerate()
            .map(|(k, &(m, a))| {
                let (lo, hi) = self.bounds[k];
                let shift = match (a, m == last) {
                    (2, false) => dz_rear,
                    (2, true) => dz_front,
                    _ => 0.0,
                };
                // 1 % inside the bounds: on a bound the sine transformation has no slope.
                let margin = 0.01 * (hi - lo);
                let x = (self.start[k] + shift * (hi - lo)).clamp(lo + margin, hi - margin);
                FitParameter::new(self.names[k].clone(), x, lo, hi)
            })
            .collect()
    }

    fn mounts(&self, base: &[MountSpec], p: &[f64]) -> Vec<MountSpec> {
        let mut out = base.to_vec();
        for (k, &(m, a)) in self.coords.iter().enumerate() {
            out[m].position[a] = p[k];
        }
        if self.mirrored {
            let [x, y, z] = out[1].position;
            out[0].position = [x, -y, z];
        }
        out
    }
}
