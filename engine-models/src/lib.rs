//! Engine models: crank-train builders, cylinder pressure and gas forces, load torques and
//! order analysis (seed 002); later friction, the clutch, engine mounts, torsional (Holzer)
//! analysis and misfire detection (seeds 002, 000 and 001).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod crank_train;
pub mod drive;
pub mod gas;
pub mod orders;
