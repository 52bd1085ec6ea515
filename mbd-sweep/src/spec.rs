//! The sweep file (RON): what is run (`base` with its fixed overrides `set`), the points
//! (`parameters`) and what is kept of each run (`outputs`). `docs/sweeps.md` describes the
//! format with an example.
//!
//! ```ron
//! (
//!     base: Model(file: "../models/spring_mass.ron"),   // relative to the sweep file
//!     set: ["solver.end_time=2.0"],
//!     parameters: Grid([
//!         (path: "bodies[block].mass", values: [0.5, 1.0, 2.0]),
//!         (path: "elements[spring].stiffness", range: (100.0, 400.0, 2)),
//!     ]),
//!     outputs: [
//!         Summary(key: "final_state.block.x"),
//!         Channel(channel: "block.x", stat: Max),
//!     ],
//! )
//! ```
//!
//! A spec is *resolved* ([`SweepSpec::resolve`]) before it runs: the base's files are read
//! and their text embedded in the spec, so that a point runs where the files are not (a
//! worker of a cluster gets the resolved spec's text and a point, not paths on a shared
//! disk). The resolved spec's text ([`SweepSpec::to_ron_string`]) is what a results folder
//! records, and what a rerun is compared with.

use mbd_model::locate::SpecPath;
use mbd_model::{LoadError, Override};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The most points a sweep may have (a point is at least one simulation; more is a mistake in
/// a grid, not a sweep anyone runs on one machine).
pub const MAX_POINTS: usize = 100_000;

/// A sweep: a base, its points and the outputs kept per point (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// What each point runs.
    pub base: Base,
    /// Overrides applied to every point, `PATH=VALUE` (the paths of
    /// `mbd_model::overrides`, or of the engine example: [`Base`]).
    #[serde(default)]
    pub set: Vec<String>,
    /// The points.
    pub parameters: Parameters,
    /// What each run's row keeps besides its parameters.
    #[serde(default)]
    pub outputs: Vec<OutputSpec>,
}

/// What a point runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Base {
    /// A model file of the RON format (`docs/model-format.md`), run from 0 to its
    /// `solver.end_time` as `mbd run` does; parameter paths are the model's
    /// (`bodies[crank].mass`, `solver.rtol`). `file` is relative to the sweep file; `text`
    /// is filled by [`SweepSpec::resolve`] (give it instead of `file` to embed the model).
    Model {
        /// The model file, relative to the sweep file.
        #[serde(default)]
        file: Option<String>,
        /// The model's text (the resolved spec carries it).
        #[serde(default)]
        text: Option<String>,
    },
    /// The clutch whoop of the seed engine (`clutch-whoop`): parameter paths
    /// `case.rpm` (rpm, 300 to 8000), `case.cycles` (whole cycles held, 1 to 1000),
    /// `case.fix` (0 or 1: the seed's palliative), `run.output_step` (s), `run.rtol`,
    /// `engine.PATH` and `clutch.PATH` (numbers of the engine and clutch descriptions).
    /// The run's summary is `clutch-whoop`'s `summary.json`.
    ClutchWhoop {
        /// The engine description; the bundled seed engine when `None`.
        #[serde(default)]
        engine: Option<Description>,
        /// The clutch description; the bundled `clutch_220mm.ron` when `None`.
        #[serde(default)]
        clutch: Option<Description>,
    },
}

/// A description file of an engine example: its path (relative to the sweep file) or, once
/// resolved, its text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Description {
    /// The file, relative to the sweep file.
    #[serde(default)]
    pub file: Option<String>,
    /// Its text (the resolved spec carries it).
    #[serde(default)]
    pub text: Option<String>,
}

/// The points of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Parameters {
    /// Every combination of the axes' values (the last axis varies fastest).
    Grid(Vec<Axis>),
    /// Explicit points: `points[k][j]` is the value of `paths[j]` at point `k`.
    List {
        /// The parameter paths.
        paths: Vec<String>,
        /// One value per path, per point.
        points: Vec<Vec<f64>>,
    },
    /// `n` points drawn uniformly and independently within the bounds.
    Random {
        /// Number of points.
        n: usize,
        /// Seed of the generator (ChaCha8): the same seed gives the same points.
        seed: u64,
        /// One range per parameter.
        bounds: Vec<Bound>,
    },
    /// `n` points of a Latin hypercube within the bounds: each parameter's range cut into
    /// `n` equal strata, one point in each stratum of each parameter (`crate::points`).
    LatinHypercube {
        /// Number of points (and strata).
        n: usize,
        /// Seed of the generator (ChaCha8): the same seed gives the same points.
        seed: u64,
        /// One range per parameter.
        bounds: Vec<Bound>,
    },
}

/// One axis of a grid: its values listed, or `range: (start, stop, n)`, `n` evenly spaced
/// values from `start` to `stop` inclusive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The parameter path.
    pub path: String,
    /// The values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// `(start, stop, n)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f64, f64, usize)>,
}

/// The range of a sampled parameter, `low` ≤ value < `high`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// The parameter path.
    pub path: String,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// One output column of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum OutputSpec {
    /// A number of the run's summary: `key` is a dotted path (`whoop_frequency_hz`,
    /// `contact.separations`, `statistics.steps`) or a JSON pointer (`/final_state/block.x`,
    /// for keys with dots). The column is `name`, or `key`.
    Summary {
        /// Where the number is in the summary.
        key: String,
        /// The column name (default: `key`).
        #[serde(default)]
        name: Option<String>,
    },
    /// A statistic of an output channel of a [`Base::Model`] run over its samples at or
    /// after `after` (s; all by default). The column is `name`, or `CHANNEL:STAT`.
    Channel {
        /// The channel (one of the model's output channels, `mbd run`'s CSV columns).
        channel: String,
        /// The statistic.
        stat: Stat,
        /// Start of the samples used, s.
        #[serde(default)]
        after: Option<f64>,
        /// The column name.
        #[serde(default)]
        name: Option<String>,
    },
}

/// A statistic of a channel's samples `x_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Stat {
    /// `max x_i`.
    Max,
    /// `min x_i`.
    Min,
    /// The time mean `∫x dt / T` (trapezoidal).
    Mean,
    /// The root mean square `sqrt(∫x² dt / T)` (trapezoidal).
    Rms,
    /// `max x_i − min x_i`.
    PeakToPeak,
    /// The amplitude (half peak to peak of that harmonic, the channel's unit) of order
    /// `order` of the channel against the angle channel `angle` (rad), over the whole
    /// `cycle`s (rad; 2π for orders per revolution) at the end of the samples
    /// (`engine_models::orders::order_spectrum`).
    Order {
        /// The angle channel, rad (a crank angle, unwrapped).
        angle: String,
        /// The order (harmonics per `cycle`).
        order: f64,
        /// The cycle, rad (default 2π).
        #[serde(default)]
        cycle: Option<f64>,
    },
}

impl Stat {
    /// Short name for a column: `max`, `min`, `mean`, `rms`, `p2p`, `order2`.
    pub fn label(&self) -> String {
        match self {
            Stat::Max => "max".into(),
            Stat::Min => "min".into(),
            Stat::Mean => "mean".into(),
            Stat::Rms => "rms".into(),
            Stat::PeakToPeak => "p2p".into(),
            Stat::Order { order, .. } => format!("order{order}"),
        }
    }
}

impl OutputSpec {
    /// The column name.
    pub fn name(&self) -> String {
        match self {
            OutputSpec::Summary { key, name } => name.clone().unwrap_or_else(|| key.clone()),
            OutputSpec::Channel {
                channel,
                stat,
                name,
                ..
            } => name
                .clone()
                .unwrap_or_else(|| format!("{channel}:{}", stat.label())),
        }
    }
}

impl SweepSpec {
    /// Read and check a sweep file (located errors: file, line, column). Not resolved: see
    /// [`SweepSpec::resolve`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<SweepSpec, LoadError> {
        let path = path.as_ref();
        let text = mbd_model::read_model(path)?;
        SweepSpec::from_str(&text, &path.display().to_string())
    }

    /// Parse and check sweep text; `origin` names it in errors.
    pub fn from_str(text: &str, origin: &str) -> Result<SweepSpec, LoadError> {
        let spec: SweepSpec = mbd_model::parse_ron(text, origin)?;
        spec.validate().map_err(|(path, message)| {
            LoadError::invalid_value(text, origin, path, message, "here")
        })?;
        Ok(spec)
    }

    /// Read the base's files (relative to `dir`, the sweep file's folder) into the spec, so
    /// that it runs without them. A spec already resolved is returned unchanged.
    pub fn resolve(&self, dir: &Path) -> anyhow::Result<SweepSpec> {
        let read = |file: &str| -> anyhow::Result<String> {
            let p = dir.join(file);
            mbd_model::read_model(&p).map_err(|e| anyhow::anyhow!("{e}"))
        };
        let mut spec = self.clone();
        match &mut spec.base {
            Base::Model { file, text } => {
                if text.is_none() {
                    let f = file.as_deref().ok_or_else(|| {
                        anyhow::anyhow!("base Model: give `file` (or the model's `text`)")
                    })?;
                    *text = Some(read(f)?);
                }
            }
            Base::ClutchWhoop { engine, clutch } => {
                for d in [engine, clutch].into_iter().flatten() {
                    if d.text.is_none() {
                        let f = d.file.as_deref().ok_or_else(|| {
                            anyhow::anyhow!("a description: give `file` (or its `text`)")
                        })?;
                        d.text = Some(read(f)?);
                    }
                }
            }
        }
        Ok(spec)
    }

    /// Whether every file of the base is embedded ([`SweepSpec::resolve`]).
    pub fn is_resolved(&self) -> bool {
        match &self.base {
            Base::Model { text, .. } => text.is_some(),
            Base::ClutchWhoop { engine, clutch } => [engine, clutch]
                .into_iter()
                .flatten()
                .all(|d| d.text.is_some()),
        }
    }

    /// The spec as RON text (pretty, deterministic): what a results folder records.
    pub fn to_ron_string(&self) -> anyhow::Result<String> {
        // Implicit `Some`: an embedded description written as `Some((..))` does not read back
        // with the loader's options.
        let config = ron::ser::PrettyConfig::default()
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        Ok(ron::ser::to_string_pretty(self, config)?)
    }

    /// The FNV-1a 64-bit hash of [`SweepSpec::to_ron_string`], as 16 hex digits (names the
    /// spec in messages; the results folder compares the text itself).
    pub fn hash(&self) -> anyhow::Result<String> {
        Ok(format!(
            "{:016x}",
            fnv1a64(self.to_ron_string()?.as_bytes())
        ))
    }

    /// The overrides of `set`, parsed.
    pub fn fixed_overrides(&self) -> Result<Vec<Override>, String> {
        self.set.iter().map(|s| s.parse::<Override>()).collect()
    }

    /// The checks a parse does not make: paths that parse, finite values, counts within
    /// [`MAX_POINTS`], bounds in order, a column name used once. The error carries the
    /// spec path of the offending value.
    fn validate(&self) -> Result<(), (SpecPath, String)> {
        let root = SpecPath::root();
        let path_ok = |p: &str, at: SpecPath| -> Result<(), (SpecPath, String)> {
            Override::new(p, 0.0).map(|_| ()).map_err(|e| (at, e))
        };
        for (k, s) in self.set.iter().enumerate() {
            s.parse::<Override>()
                .map_err(|e| (root.field("set").index(k), e))?;
        }
        let params = root.field("parameters");
        match &self.parameters {
            Parameters::Grid(axes) => {
                if axes.is_empty() {
                    return Err((params, "a grid needs at least one axis".into()));
                }
                let mut count = 1usize;
                for (k, a) in axes.iter().enumerate() {
                    // The newtype variant's list is the wrapper's item 0.
                    let at = params.index(0).index(k);
                    path_ok(&a.path, at.field("path"))?;
                    let n = match (&a.values, &a.range) {
                        (Some(v), None) => {
                            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                                return Err((at.field("values").index(j), "not finite".into()));
                            }
                            v.len()
                        }
                        (None, Some((start, stop, n))) => {
                            if !start.is_finite() || !stop.is_finite() {
                                return Err((
                                    at.field("range"),
                                    "start and stop must be finite".into(),
                                ));
                            }
                            *n
                        }
                        _ => {
                            return Err((
                                at,
                                format!(
                                    "axis `{}`: give exactly one of `values: [..]` and `range: (start, stop, n)`",
                                    a.path
                                ),
                            ));
                        }
                    };
                    if n == 0 {
                        return Err((at, format!("axis `{}` has no values", a.path)));
                    }
                    count = count.saturating_mul(n);
                }
                if count > MAX_POINTS {
                    return Err((
                        params,
                        format!("the grid has {count} points, more than {MAX_POINTS}"),
                    ));
                }
            }
            Parameters::List { paths, points } => {
                for (k, p) in paths.iter().enumerate() {
                    path_ok(p, params.field("paths").index(k))?;
                }
                if points.is_empty() || points.len() > MAX_POINTS {
                    return Err((
                        params.field("points"),
                        format!("a list needs 1 to {MAX_POINTS} points"),
                    ));
                }
                for (k, v) in points.iter().enumerate() {
                    let at = params.field("points").index(k);
                    if v.len() != paths.len() {
                        return Err((
                            at,
                            format!("point {k} has {} values for {} paths", v.len(), paths.len()),
                        ));
                    }
                    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                        return Err((at.index(j), "not finite".into()));
                    }
                }
            }
            Parameters::Random { n, bounds, .. } | Parameters::LatinHypercube { n, bounds, .. } => {
                if *n == 0 || *n > MAX_POINTS {
                    return Err((params.field("n"), format!("n must be 1 to {MAX_POINTS}")));
                }
                if bounds.is_empty() {
                    return Err((params.field("bounds"), "no bounds".into()));
                }
                for (k, b) in bounds.iter().enumerate() {
                    let at = params.field("bounds").index(k);
                    path_ok(&b.path, at.field("path"))?;
                    if !(b.low.is_finite() && b.high.is_finite() && b.low < b.high) {
                        return Err((
                            at,
                            format!(
                                "`{}`: low {} and high {} must be finite with low < high",
                                b.path, b.low, b.high
                            ),
                        ));
                    }
                }
            }
        }
        let swept: Vec<&str> = match &self.parameters {
            Parameters::Grid(axes) => axes.iter().map(|a| a.path.as_str()).collect(),
            Parameters::List { paths, .. } => paths.iter().map(String::as_str).collect(),
            Parameters::Random { bounds, .. } | Parameters::LatinHypercube { bounds, .. } => {
                bounds.iter().map(|b| b.path.as_str()).collect()
            }
        };
        for (k, p) in swept.iter().enumerate() {
            if swept[..k].contains(p) {
                return Err((params, format!("the parameter `{p}` is swept twice")));
            }
        }
        for (k, s) in self.set.iter().enumerate() {
            let path = s.split_once('=').map_or(s.as_str(), |(p, _)| p.trim());
            if swept.contains(&path) {
                return Err((
                    root.field("set").index(k),
                    format!("`{path}` is both set here and swept in `parameters`"),
                ));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (k, o) in self.outputs.iter().enumerate() {
            let at = root.field("outputs").index(k);
            if let OutputSpec::Channel { after, stat, .. } = o {
                if after.is_some_and(|a| !a.is_finite()) {
                    return Err((at.field("after"), "not finite".into()));
                }
                if let Stat::Order { order, cycle, .. } = stat
                    && (!(order.is_finite() && *order > 0.0)
                        || cycle.is_some_and(|c| !(c.is_finite() && c > 0.0)))
                {
                    return Err((
                        at.field("stat"),
                        "the order and the cycle must be positive and finite".into(),
                    ));
                }
            }
            if !names.insert(o.name()) {
                return Err((at, format!("the column `{}` is named twice", o.name())));
            }
        }
        Ok(())
    }
}

/// FNV-1a, 64 bits (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // From the FNV reference (draft-eastlake-fnv): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    }
}
