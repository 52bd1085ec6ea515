//! `mbd` with a user's own joint primitive registered: the worked example of
//! `docs/extending.md`. A crate that adds primitives builds its command line like this.
//!
//! `cargo run --release --bin mbd-user -- run examples/user-models/rod_pendulum.ron`

use mbd_core::constraint::Constraint;
use mbd_model::{Registry, UserConstraintArgs};
use std::process::ExitCode;

fn fixed_distance(args: &UserConstraintArgs) -> Result<Box<dyn Constraint>, String> {
    let length = args.param("length")?;
    let c = examples::fixed_distance::FixedDistance::new(args.name, args.i()?, args.j()?, length)?;
    Ok(Box::new(c))
}

fn main() -> ExitCode {
    mbd_model::cli::main_with(Registry::new().with("fixed_distance", fixed_distance))
}
