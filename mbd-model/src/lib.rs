//! The RON model format, its loader with diagnostics, and the `mbd` command line.
//!
//! A model file (format described in `docs/model-format.md`) is read in three steps, after
//! MuJoCo's MJCF → mjSpec → mjModel:
//!
//! 1. RON text → [`ModelSpec`] (serde; names, typed angles, SI units);
//! 2. [`ModelSpec`] → [`mbd_core::Model`]: names resolved, values checked, joints, motions
//!    and couplers built from `mbd-joints`, elastic and contact elements from `mbd-beams`,
//!    user constraints from a [`Registry`];
//! 3. errors at either step become a [`LoadError`], a [`miette::Diagnostic`] that names the
//!    file, line and column and points at the offending text.
//!
//! ```
//! use mbd_model::{Registry, load_str};
//! let src = r#"(
//!     format: 1,
//!     gravity: (0.0, -9.81, 0.0),
//!     bodies: [(name: "bob", mass: 1.0, inertia: Diagonal(1e-3, 1e-3, 1e-3),
//!               position: (0.0, -0.5, 0.0), orientation: Global)],
//!     markers: [(name: "ground.pivot", body: "ground", origin: (0.0, 0.0, 0.0)),
//!               (name: "bob.pivot", body: "bob", origin: (0.0, 0.5, 0.0))],
//!     joints: [Revolute(name: "pivot", i: "ground.pivot", j: "bob.pivot")],
//!     solver: (end_time: 1.0),
//! )"#;
//! let loaded = load_str(src, "pendulum.ron", &Registry::new()).unwrap();
//! assert_eq!(loaded.model.bodies().len(), 1);
//! assert_eq!(loaded.output_step, 1e-3); // end_time / 1000
//!
//! let err = load_str(&src.replace("\"bob.pivot\")]", "\"bob.pivt\")]"), "pendulum.ron", &Registry::new())
//!     .err().unwrap();
//! assert_eq!(err.to_string(),
//!     "pendulum.ron:8:60: joint \"pivot\" refers to unknown marker \"bob.pivt\"");
//! assert_eq!(err.help_text(), Some("did you mean \"bob.pivot\"?"));
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![warn(rustdoc::broken_intra_doc_links)]

pub mod accuracy;
pub mod check;
pub mod cli;
mod compile;
pub mod error;
mod loader;
pub mod locate;
pub mod modes;
pub mod overrides;
pub mod registry;
pub mod run;
pub mod spec;

pub use check::CheckReport;
pub use compile::FORMAT_VERSION;
pub use error::{ErrorKind, LoadError};
pub use loader::{
    LoadedModel, OutputSettings, load_file, load_file_with, load_str, load_str_with, parse_ron,
    parse_str, ron_options,
};
pub use loader::{MAX_MAGNITUDE, MAX_MODEL_BYTES, MAX_RTOL, MIN_RTOL, MIN_TIME_STEP, read_model};
pub use overrides::{Override, apply_overrides, apply_overrides_as};
pub use registry::{Registry, UserConstraintArgs, UserConstructor};
pub use spec::ModelSpec;
