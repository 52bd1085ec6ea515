//! Runnable example programs (`src/bin`: thin command lines over `engine_models::runs` and
//! `mbd_plot`) and the small demonstration models they and the validation tests share.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod chain;
pub mod fixed_distance;
pub mod flags;
pub mod parallelogram;
pub mod slider_crank;
pub mod tolerance;
