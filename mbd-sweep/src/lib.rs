//! Parameter sweeps of mbd models and of the engine examples, one schema for the command
//! line (`mbd sweep SWEEP.ron --out DIR`) and for Python.
//!
//! A sweep file ([`SweepSpec`], RON, `docs/sweeps.md`) names a base (a model file or the
//! clutch whoop), the overrides every point shares, the points (a grid, a list, or a random or
//! Latin-hypercube sample with a seed) and the outputs kept per point (numbers of the run's
//! summary, statistics of its channels). [`SweepSpec::resolve`] embeds the base's files, so
//! that what travels to a worker is text; [`SweepSpec::points`] gives the points;
//! [`run_point`] runs one (never panicking: a failure is the row's `error`); [`run_sweep`]
//! runs them all in parallel into a results folder, resumable, with one table.
//!
//! ```
//! use mbd_sweep::SweepSpec;
//! let spec = SweepSpec::from_str(r#"(
//!     base: Model(file: "pendulum.ron"),
//!     parameters: LatinHypercube(n: 4, seed: 7, bounds: [
//!         (path: "bodies[rod].mass", low: 1.0, high: 2.0),
//!     ]),
//!     outputs: [Summary(key: "t_end_s")],
//! )"#, "sweep.ron").unwrap();
//! let points = spec.points();
//! assert_eq!(points.len(), 4);
//! assert_eq!(points[3].id, "p3");
//! // One point in each quarter of [1, 2).
//! let mut strata: Vec<usize> = points.iter().map(|p| ((p.values[0].1 - 1.0) * 4.0) as usize).collect();
//! strata.sort();
//! assert_eq!(strata, [0, 1, 2, 3]);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![warn(rustdoc::broken_intra_doc_links)]

pub mod base;
pub mod cli;
pub mod points;
pub mod run;
pub mod spec;
pub mod stats;
pub mod sweep;

pub use points::Point;
pub use run::{Row, run_point};
pub use spec::{Base, OutputSpec, Parameters, Stat, SweepSpec};
pub use sweep::{SweepOptions, SweepReport, run_sweep};
