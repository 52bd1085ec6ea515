//! Identification of the mount positions from the measured quiescent modal frequencies
//! (seed 000 §3: the paper fitted inertia, centre of mass and mount properties to its modal
//! test with MATLAB's goal attainment; here the positions, which the paper does not give).
//!
//! The fit is [`mbd_core::linear::fit_frequencies`] (bounded Levenberg-Marquardt) over the
//! mount coordinates, each within the bounds a real installation allows
//! ([`PositionBounds`], from the description's modal test), optionally with the rear pair mirrored
//! about the engine's vertical mid-plane (`y_rl = −y_rr`, same x and z). Nine coordinates
//! against six frequencies are underdetermined, six (mirrored) just determined with no
//! redundancy to check them, so the result is *a* set of positions that reproduces the
//! frequencies, reported with the coordinates that sit on a bound; the damping it then gives is a prediction, not a fit. Several starting
//! points are tried ([`START_OFFSETS`]) and the best fit kept, since the frequencies are
//! paired by order and a start on the wrong side of a mode crossing converges elsewhere.
//!
//! **Inertia, optionally** ([`identify_mounts_and_inertia_with`]; the seed fitted Table 1 as
//! well): three more parameters, factors on Table 1's moments `Ixx`, `Iyy`, `Izz` (the
//! products kept), within [`InertiaBounds`]. Nine parameters for six frequencies: the fit can
//! then meet them closely, and what it shows is how far the inertia must move for the
//! positions to leave their bounds, not a measurement of either.

use super::modal::MountedMode;
use crate::block::MountSpec;
use mbd_core::linear::{FitError, FitParameter, FrequencyFit, fit_frequencies};
use mbd_core::math::Vec3;

/// The box each mount's elastic centre may lie in, reference frame, m: a description's
/// modal test gives them ([`crate::mounted::ModalTest::bounds_for`]; the bundled engine's,
/// with their reasons, are in `models/six_cylinder_12_7l.ron`).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionBounds {
    /// Per mount: (lower corner, upper corner).
    pub boxes: Vec<(Vec3, Vec3)>,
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
    /// Factors on Table 1's `Ixx`, `Iyy`, `Izz` (all 1 unless the inertia was fitted).
    pub inertia_scale: [f64; 3],
    /// Whether each factor sits on its bound (all false unless the inertia was fitted).
    pub inertia_on_bound: [bool; 3],
}

/// The range of the factors on Table 1's moments `Ixx`, `Iyy`, `Izz` an inertia fit may use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaBounds {
    /// Least factor.
    pub lower: f64,
    /// Largest factor.
    pub upper: f64,
}

impl InertiaBounds {
    /// 0.8 to 1.2: within the spread of Table 1's own two sets (the optimized set's moments
    /// are 20 %, 39 % and 58 % above the original's), so that the fit can move the inertia as
    /// far as the seed's own optimization did for the smallest of them, but not further.
    pub fn table_1_spread() -> Self {
        InertiaBounds {
            lower: 0.8,
            upper: 1.2,
        }
    }
}

/// Starting points tried, as fractions of each coordinate's range added to the given start
/// (clamped into the box): the start itself, then the four corners of a ±25 % square in
/// the heights of the last mount and of all the others together (for the seed's three, the
/// two coordinates the frequencies move most: the front mount's height and the rear
/// pair's).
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
    identify_mounts_and_inertia_with(
        |m, _| frequencies_of(m),
        |m, _| modes_of(m),
        mounts,
        bounds,
        mirrored,
        None,
        measured_hz,
        weights,
    )
}

/// [`identify_mount_positions_with`], and with `inertia` the factors on Table 1's moments
/// too (module docs): `frequencies_of` and `modes_of` then take the mounts and the three
/// factors.
#[allow(clippy::too_many_arguments)]
pub fn identify_mounts_and_inertia_with<G, F>(
    frequencies_of: G,
    modes_of: F,
    mounts: &[MountSpec],
    bounds: &PositionBounds,
    mirrored: bool,
    inertia: Option<InertiaBounds>,
    measured_hz: &[f64],
    weights: &[f64],
) -> Result<MountFit, FitError>
where
    G: Fn(&[MountSpec], [f64; 3]) -> Result<Vec<f64>, String>,
    F: Fn(&[MountSpec], [f64; 3]) -> Result<Vec<MountedMode>, String>,
{
    if let Some(b) = inertia
        && !(b.lower.is_finite()
            && b.upper.is_finite()
            && 0.0 < b.lower
            && b.lower < 1.0
            && 1.0 < b.upper)
    {
        return Err(FitError::Input(format!(
            "inertia factor bounds must bracket 1 and be positive ({} to {})",
            b.lower, b.upper
        )));
    }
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
    let layout = Layout::new(mounts, bounds, mirrored, inertia);
    let place = |p: &[f64]| layout.mounts(mounts, p);
    let evaluate = |p: &[f64]| {
        let f = frequencies_of(&place(p), layout.scales(p))?;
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
    let inertia_scale = layout.scales(&fit.values);
    let modes = modes_of(&placed, inertia_scale).map_err(FitError::Start)?;
    let mut on_bound = vec![[false; 3]; mounts.len()];
    for (k, &(m, a)) in layout.coords.iter().enumerate() {
        on_bound[m][a] |= fit.on_bound[k];
        if mirrored && m == 1 {
            on_bound[0][a] |= fit.on_bound[k];
        }
    }
    let mut inertia_on_bound = [false; 3];
    if layout.inertia {
        let n = layout.coords.len();
        inertia_on_bound.copy_from_slice(&fit.on_bound[n..n + 3]);
    }
    Ok(MountFit {
        positions: placed.iter().map(|m| m.position).collect(),
        on_bound,
        parameter_names: layout.names.clone(),
        fit,
        modes,
        inertia_scale,
        inertia_on_bound,
    })
}

/// Which coordinates are free: `(mount, axis)`, with mount 0 following mount 1 when mirrored,
/// then (with `inertia`) the three factors on Table 1's moments.
struct Layout {
    coords: Vec<(usize, usize)>,
    names: Vec<String>,
    start: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    mirrored: bool,
    inertia: bool,
}

impl Layout {
    fn new(
        mounts: &[MountSpec],
        b: &PositionBounds,
        mirrored: bool,
        inertia: Option<InertiaBounds>,
    ) -> Self {
        let mut l = Layout {
            coords: vec![],
            names: vec![],
            start: vec![],
            bounds: vec![],
            mirrored,
            inertia: inertia.is_some(),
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
        if let Some(ib) = inertia {
            for axis in ["xx", "yy", "zz"] {
                l.names.push(format!("inertia.{axis}"));
                l.start.push(1.0);
                l.bounds.push((ib.lower, ib.upper));
            }
        }
        l
    }

    /// The factors on Table 1's moments of the parameters `p` (all 1 without the inertia).
    fn scales(&self, p: &[f64]) -> [f64; 3] {
        if self.inertia {
            let n = self.coords.len();
            [p[n], p[n + 1], p[n + 2]]
        } else {
            [1.0; 3]
        }
    }

    /// The fit's parameters, the heights of all mounts but the last (the seed's rear pair)
    /// moved by `dz_rear` and the last mount's (the seed's front mount) by `dz_front` of
    /// their ranges.
    fn parameters(&self, dz_rear: f64, dz_front: f64) -> Vec<FitParameter> {
        let last = self.coords.last().map_or(0, |c| c.0);
        (0..self.start.len())
            .map(|k| {
                let (lo, hi) = self.bounds[k];
                let shift = match self.coords.get(k) {
                    Some(&(m, 2)) if m == last => dz_front,
                    Some(&(_, 2)) => dz_rear,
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
