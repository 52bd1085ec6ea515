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
    /// Whether the first two mounts are a left/right pair (the first at −y), identified as
    /// one position mirrored in y.
    pub mirrored: bool,
    /// The box each mount's elastic centre may be identified in, one per mount by name.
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
    /// The mount's name (as in the parameter sets).
    pub mount: String,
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
                    .find(|b| b.mount == m.name)
                    .map(|b| (Vec3::from(b.lower), Vec3::from(b.upper)))
                    .ok_or_else(|| format!("modal_test.bounds has no box for mount {}", m.name))
            })
            .collect::<Result<_, _>>()?;
        Ok(PositionBounds { boxes })
    }

    /// Checks against the parameter sets (`(name, set)`), located at `at`.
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
            let ok = (0..3).all(|a| {
                b.lower[a].is_finite() && b.upper[a].is_finite() && b.lower[a] < b.upper[a]
            });
            if !ok {
                return Err((
                    at.field("bounds").index(k),
                    format!(
                        "mount {}: every lower bound must be below its upper bound",
                        b.mount
                    ),
                ));
            }
        }
        for (name, set) in sets {
            if let Err(e) = self.bounds_for(set) {
                return Err((at.field("bounds"), format!("{e} (parameter set {name})")));
            }
            if self.mirrored && set.mounts.len() < 2 {
                return Err((
                    at.field("mirrored"),
                    "a mirrored pair needs two mounts".into(),
                ));
            }
        }
        Ok(())
    }
}
