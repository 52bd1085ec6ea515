//! The `--rotation-tolerance` argument of the example programs.

use mbd_core::RotationTolerance;

/// How the bodies' angle and Euler-rate tolerances are set (see [`RotationTolerance`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RotationArg {
    /// The same for every body.
    Model,
    /// Scaled per body by the model's size over the body's.
    BodySize,
}

impl From<RotationArg> for RotationTolerance {
    fn from(arg: RotationArg) -> Self {
        match arg {
            RotationArg::Model => RotationTolerance::Model,
            RotationArg::BodySize => RotationTolerance::BodySize,
        }
    }
}
