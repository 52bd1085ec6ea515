//! Engine models: crank-train builders, cylinder pressure and gas forces, combustion, friction,
//! load torques, the clutch and order analysis (seed 002); later engine mounts, torsional
//! (Holzer) analysis and misfire detection (seeds 000 and 001).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bearing;
pub mod block;
pub mod clutch;
pub mod combustion;
pub mod correlation;
pub mod crank_train;
pub mod drive;
pub mod engine;
pub mod friction;
pub mod gas;
pub mod misfire;
pub mod mounted;
pub mod mounts;
pub mod orders;
pub mod runs;
pub mod torsion;
