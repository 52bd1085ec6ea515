//! The engine example runs and their analysis, shared by the example programs, the tests, the
//! sweeps and the Python package: the seed engine's run from rest and what is derived from it
//! ([`whirl`]), the clutch whoop with its whoop fit and summary ([`whoop`]), the engine-mounts
//! analysis ([`mounts`]), the genset as a multibody crank train ([`genset`]), the solver's
//! part of a summary ([`report`]) and continuous angles from wrapped samples ([`unwrap`]).

pub mod genset;
pub mod mounts;
pub mod report;
pub mod unwrap;
pub mod whirl;
pub mod whoop;
