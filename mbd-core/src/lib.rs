//! Core of the multibody framework: rigid bodies in 3-1-3 Euler coordinates, markers, the
//! constraint and force-element traits, the stabilized index-2 constrained Lagrangian DAE,
//! consistent initial conditions, and the safe SUNDIALS IDA wrapper that integrates it.
//!
//! `mbd-core` knows no joint or element by name: joints live in `mbd-joints`, elastic
//! elements in `mbd-beams`, and a user's crate adds its own the same way.
#![deny(unsafe_code)]
#![warn(missing_docs)]
#![warn(rustdoc::broken_intra_doc_links)]

pub mod assembly;
pub mod body;
pub mod constraint;
pub mod dae;
pub mod force;
pub mod function;
pub mod ida;
pub mod jacobian;
pub mod kinematics;
pub mod layout;
pub mod linear;
pub mod math;
pub mod model;
pub mod results;
pub mod round_off;
pub mod simulation;
pub mod sparse_lu;

pub use body::{Body, BodyId, BodyRef, Marker, MarkerId};
pub use model::{Model, ModelBuilder, ModelError};
pub use simulation::{
    MAX_ROTATION_FACTOR, RIGID_MOVE_RESIDUAL, RigidMove, RotationTolerance, Simulation,
    SimulationError, SimulationOptions, Tolerances,
};
