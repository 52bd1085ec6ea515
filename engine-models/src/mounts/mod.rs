//! Engine mounts and the quiescent modal analysis of a mounted engine (seed 000, Hoffman and
//! Dowling 2001, Part II: Tables 1-4, eq 1).
//!
//! Frame: the seed's reference frame, origin at the intersection of the crank axis and the
//! axis of cylinder 1 (the front cylinder), x from the front to the rear of the engine, y out
//! of its right side seen from behind, z up (against gravity). SI units throughout.

pub mod identify;
pub mod modal;
pub mod report;
