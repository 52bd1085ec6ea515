//! Joint primitives, the joints built from them, and motions.
//!
//! Every primitive and joint implements `mbd_core::constraint::Constraint` the way a user's
//! own crate would: `mbd-core` knows none of them by name. [`check`] holds the
//! finite-difference checks every built-in passes and a user's constraint should pass too.
//!
//! The building blocks of the built-ins are public, for a user's own primitive:
//! [`Primitive`] (position, gradient, `γ` and [`Primitive::hessian`] of the standard
//! equations between two markers), the joint coordinates of [`measure`] ([`RotationAngle`]
//! and [`Translation`], with value, rate, gradient and second derivatives) and the
//! product-rule helpers of [`curvature`] for second derivatives of products of marker
//! vectors. `docs/extending.md` shows both kinds of user constraint built from them.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![warn(rustdoc::broken_intra_doc_links)]

pub mod check;
pub mod coupler;
pub mod curvature;
pub mod distance;
pub mod joint;
pub mod measure;
pub mod motion;
pub mod primitive;

pub use coupler::{Coupler, CouplerTerm, JointCoordinate};
pub use distance::Distance;
pub use joint::{Joint, JointKind};
pub use measure::{RotationAngle, Translation};
pub use motion::{AngleMotion, DisplacementMotion};
pub use primitive::{Axis, Primitive};

#[cfg(test)]
mod tests;
