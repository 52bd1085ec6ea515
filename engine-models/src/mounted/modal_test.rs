//! The modal test of a mounted-engine description (seed 000's Tables 3 and 4 for the bundled
//! engine): the measured natural frequencies and damping of the assembled engine on its
//! mounts, and the boxes the mount positions may be identified in
//! ([`crate::mounts::report::modal_report`]). Optional: a description without one runs at its
//! chosen mount positions, and its summary has no eq 1 figures.

use super::ParameterSet;
use crate::mounts::identify::PositionBounds;
use mbd_core::math::Vec3;
use mbd_model::locate::SpecPath;
use serde::{Deserialize, Serialize};

/// Measured modes and the identification's bounds (module docs).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModalTest {
    /// Where the figures come from.
    pub source: String,
    /// The measured natural frequencies, Hz, lowest first: the fit's targets (as many as
    /// the fit matches, at most six).
    pub frequencies_hz: Vec<f64>,
    /// The measured damping of the same modes as `ζ f`, Hz (Table 4's "damping (Hz)"): the
    /// prediction's reference.
    pub damping_hz: Vec<f64>,
    /// A published model's frequencies and damping (Tables 3 and 4's model columns), for
    /// comparison only.
    #[serde(default)]
    pub model: Option<ModalFigures>,
    /// Whether the first two mounts of the parameter sets are a left/right pair, identified
    /// as one position mirrored in y (the second's; the first at its mirror image): their
    /// boxes must then be mirror images, the first at −y.
    pub mirrored: bool,
    /// The box each mount's elastic centre may be identified in, one per mount of the
    /// parameter sets, by name.
    pub bounds: Vec<MountBox>,
}

/// Natural frequencies and damping (`ζ f`), Hz, mode by mode.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModalFigures {
    /// Natural frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Damping `ζ f`, Hz.
    pub damping_hz: Vec<f64>,
}

/// The box a mount's elastic centre may be identified in, reference frame, m.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MountBox {
    /// The mount's name, as in the parameter sets (`--set
    /// 'modal_test.bounds[NAME].lower[2]=-0.3'` selects the box by it).
    pub name: String,
    /// Lower corner, m.
    pub lower: [f64; 3],
    /// Upper corner, m.
    pub upper: [f64; 3],
}

impl ModalTest {
    /// The boxes in the order of `set`'s mounts; an error names a mount without a box.
    pub fn bounds_for(&self, set: &ParameterSet) -> Result<PositionBounds, String> {
        let boxes = set
            .mounts
            .iter()
            .map(|m| {
                self.bounds
                    .iter()
                    .find(|b| b.name == m.name)
                    .map(|b| (Vec3::from(b.lower), Vec3::from(b.upper)))
                    .ok_or_else(|| format!("modal_test.bounds has no box for mount {}", m.name))
            })
            .collect::<Result<_, _>>()?;
        Ok(PositionBounds { boxes })
    }

    /// Checks against the parameter sets (`(name, set)`), located at `at`: the figures one
    /// per mode, positive, the frequencies lowest first; one box per mount of every set, none
    /// for a mount no set has, each the right way up; a mirrored pair's boxes mirror images.
    pub(super) fn check(
        &self,
        at: &SpecPath,
        sets: &[(&str, &ParameterSet)],
    ) -> Result<(), (SpecPath, String)> {
        let n = self.frequencies_hz.len();
        if n == 0 || n > 6 {
            return Err((
                at.field("frequencies_hz"),
                format!("between one and six measured frequencies are fitted, got {n}"),
            ));
        }
        let positive = |v: &[f64]| v.iter().all(|f| f.is_finite() && *f > 0.0);
        if !positive(&self.frequencies_hz) || self.frequencies_hz.windows(2).any(|w| w[1] < w[0]) {
            return Err((
                at.field("frequencies_hz"),
                "the frequencies must be positive, lowest first".into(),
            ));
        }
        if self.damping_hz.len() != n || !positive(&self.damping_hz) {
            return Err((
                at.field("damping_hz"),
                format!("{n} positive damping values (ζ f, Hz) are needed, one per frequency"),
            ));
        }
        if let Some(m) = &self.model
            && (m.frequencies_hz.len() != n
                || m.damping_hz.len() != n
                || !positive(&m.frequencies_hz)
                || !positive(&m.damping_hz))
        {
            return Err((
                at.field("model"),
                format!("the model's figures need {n} positive frequencies and damping values"),
            ));
        }
        for (k, b) in self.bounds.iter().enumerate() {
            let here = at.field("bounds").index(k);
            let upright = (0..3).all(|a| {
                b.lower[a].is_finite() && b.upper[a].is_finite() && b.lower[a] < b.upper[a]
            });
            if !upright {
                let message = format!(
                    "mount {}: every lower bound must be below its upper bound",
                    b.name
                );
                return Err((here, message));
            }
            if self.bounds[..k].iter().any(|o| o.name == b.name) {
                return Err((here, format!("a second box for mount {}", b.name)));
            }
            if let Some((set_name, _)) = sets
                .iter()
                .find(|(_, set)| !set.mounts.iter().any(|m| m.name == b.name))
            {
                let message = format!(
                    "a box for mount {}, which parameter set {set_name} does not have",
                    b.name
                );
                return Err((here, message));
            }
        }
        for (name, set) in sets {
            let bounds = self
                .bounds_for(set)
                .map_err(|e| (at.field("bounds"), format!("{e} (parameter set {name})")))?;
            if self.mirrored {
                let [(lo0, hi0), (lo1, hi1), ..] = bounds.boxes[..] else {
                    return Err((
                        at.field("mirrored"),
                        "a mirrored pair needs two mounts".into(),
                    ));
                };
                // The first box the second's mirror image (lower and upper swap in y), at −y.
                let images = lo0 == Vec3::new(lo1.x, -hi1.y, lo1.z)
                    && hi0 == Vec3::new(hi1.x, -lo1.y, hi1.z);
                if !images || hi0.y > 0.0 {
                    let message = format!(
                        "a mirrored pair is the first two mounts of parameter set {name}, {} and \
                         {}: their boxes must be mirror images in y, the first at −y",
                        set.mounts[0].name, set.mounts[1].name
                    );
                    return Err((at.field("mirrored"), message));
                }
            }
        }
        Ok(())
    }
}
