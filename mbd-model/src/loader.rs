//! Reading a model file: RON text → [`ModelSpec`] → [`LoadedModel`], with located errors.

use crate::compile::{self, channel_matches};
use crate::error::LoadError;
use crate::locate;
use crate::overrides::{Override, apply_overrides_as};
use crate::registry::Registry;
use crate::spec::ModelSpec;
use mbd_core::{Model, SimulationOptions};
use std::path::{Path, PathBuf};

/// Output settings of a loaded model.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutputSettings {
    /// CSV file from the model (relative paths are relative to the working directory).
    pub csv: Option<PathBuf>,
    /// Channel selection (exact names or prefixes ending in `*`); `None` = every channel.
    pub channels: Option<Vec<String>>,
}

impl OutputSettings {
    /// Indices into `all` (the simulation's channel names) of the selected channels, `time`
    /// (index 0) always first.
    pub fn select(&self, all: &[String]) -> Vec<usize> {
        match &self.channels {
            None => (0..all.len()).collect(),
            Some(patterns) => std::iter::once(0)
                .chain(
                    (1..all.len())
                        .filter(|&k| patterns.iter().any(|p| channel_matches(p, &all[k]))),
                )
                .collect(),
        }
    }
}

/// A model ready to run.
pub struct LoadedModel {
    /// The validated model.
    pub model: Model,
    /// Integrator settings from `solver`.
    pub options: SimulationOptions,
    /// Simulated time, s.
    pub end_time: f64,
    /// Interval between output rows, s.
    pub output_step: f64,
    /// What to write.
    pub output: OutputSettings,
    /// The parsed file, by name.
    pub spec: ModelSpec,
}

/// The ron options every model file is read with: `Some(..)` may be left out
/// (`implicit_some`), and `Revolute(name: ..)` needs no inner parentheses
/// (`unwrap_variant_newtypes`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

/// Parse model text into its spec (no semantic checks); `file_name` is used in errors.
pub fn parse_str(source: &str, file_name: &str) -> Result<ModelSpec, LoadError> {
    ron_options()
        .from_str::<ModelSpec>(source)
        .map_err(|e| LoadError::syntax(source, file_name, &e))
}

/// Parse any serde type from RON text with the model files' options and located errors
/// (for descriptions other crates define, such as an engine); `file_name` is used in errors.
pub fn parse_ron<T: serde::de::DeserializeOwned>(
    source: &str,
    file_name: &str,
) -> Result<T, LoadError> {
    ron_options()
        .from_str::<T>(source)
        .map_err(|e| LoadError::syntax(source, file_name, &e))
}

/// Load a model from RON text; `file_name` is used in errors, `registry` resolves `User`
/// constraints. Never panics.
pub fn load_str(
    source: &str,
    file_name: &str,
    registry: &Registry,
) -> Result<LoadedModel, LoadError> {
    let spec = parse_str(source, file_name)?;
    match compile::compile(&spec, registry) {
        Ok(c) => Ok(LoadedModel {
            model: c.model,
            options: c.options,
            end_time: c.end_time,
            output_step: c.output_step,
            output: OutputSettings {
                csv: spec
                    .output
                    .as_ref()
                    .and_then(|o| o.csv.as_ref())
                    .map(PathBuf::from),
                channels: spec.output.as_ref().and_then(|o| o.channels.clone()),
            },
            spec,
        }),
        Err(problem) => {
            let tree = locate::parse(source);
            Err(LoadError::from_problem(
                source,
                file_name,
                tree.as_ref(),
                *problem,
            ))
        }
    }
}

/// The largest model file read, bytes (256 MiB): a larger one, or a stream (a pipe,
/// `/dev/zero`) that goes on beyond it, is refused before more than this plus one byte is
/// read. The largest model tested, 20 000 bodies, is 3.4 MB; a 50 MB file loads.
pub const MAX_MODEL_BYTES: u64 = 256 * 1024 * 1024;

/// The smallest relative tolerance accepted (`solver.rtol`, `mbd run --rtol`): 1e-13 is about
/// 450 times the double-precision unit roundoff 2.2e-16, below which IDA's error test
/// compares differences of rounded numbers.
pub const MIN_RTOL: f64 = 1e-13;

/// The relative tolerances accepted are below this (a 10 % local error bounds nothing).
pub const MAX_RTOL: f64 = 0.1;

/// The smallest output or largest-step interval accepted, s (`solver.output_step`,
/// `solver.max_step`, `--max-step`, the examples' `--output-step`): 1 ns, a thousand times
/// shorter than the period of a 1 MHz mode; below it a run of even a second needs 1e9 rows
/// or steps.
pub const MIN_TIME_STEP: f64 = 1e-9;

/// The largest magnitude accepted for any number in a model (gravity, forces, torques,
/// stiffness, times, ...), in its SI unit: 1e150, so that its square (1e300) and products of
/// two such values stay below the largest double, 1.8e308.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Load a model file (see [`load_str`]): at most [`MAX_MODEL_BYTES`] bytes of UTF-8.
pub fn load_file(path: impl AsRef<Path>, registry: &Registry) -> Result<LoadedModel, LoadError> {
    load_file_with(path, registry, &[])
}

/// [`load_file`] with parameter overrides applied to the text first
/// ([`crate::overrides`]); errors in an overridden value are located in the overridden text.
pub fn load_file_with(
    path: impl AsRef<Path>,
    registry: &Registry,
    overrides: &[Override],
) -> Result<LoadedModel, LoadError> {
    let path = path.as_ref();
    let source = read_model(path)?;
    load_str_with(&source, &path.display().to_string(), registry, overrides)
}

/// [`load_str`] with parameter overrides applied to the text first ([`crate::overrides`]).
pub fn load_str_with(
    source: &str,
    file_name: &str,
    registry: &Registry,
    overrides: &[Override],
) -> Result<LoadedModel, LoadError> {
    if overrides.is_empty() {
        return load_str(source, file_name, registry);
    }
    let text = apply_overrides_as::<ModelSpec>(source, file_name, overrides)?;
    load_str(&text, file_name, registry)
}

/// The text of the model file `path`: refused if its length (or, for a stream, what it
/// delivers) exceeds [`MAX_MODEL_BYTES`], and with the line and column of the first byte that
/// is not UTF-8.
pub fn read_model(path: &Path) -> Result<String, LoadError> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| LoadError::io(path, e))?;
    let length = file.metadata().map_err(|e| LoadError::io(path, e))?.len();
    if length > MAX_MODEL_BYTES {
        return Err(LoadError::too_large(path, Some(length), MAX_MODEL_BYTES));
    }
    let mut bytes = Vec::with_capacity(length as usize + 1);
    file.take(MAX_MODEL_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| LoadError::io(path, e))?;
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return Err(LoadError::too_large(path, None, MAX_MODEL_BYTES));
    }
    String::from_utf8(bytes).map_err(|e| LoadError::encoding(path, e.as_bytes(), e.utf8_error()))
}
