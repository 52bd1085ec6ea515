//! Runnable example programs (`src/bin`) and the model builders they and the validation
//! tests share. The flywheel-whirl and clutch-whoop examples will live here too.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod chain;
pub mod fixed_distance;
pub mod flags;
pub mod genset_multibody;
pub mod genset_plot;
pub mod mounts;
pub mod parallelogram;
pub mod plot;
pub mod report;
pub mod slider_crank;
pub mod tolerance;
pub mod unwrap;
pub mod whirl;
pub mod whoop;
