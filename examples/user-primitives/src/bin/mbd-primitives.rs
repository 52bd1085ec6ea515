//! `mbd` with this crate's user constraints: `mbd-primitives run models/rack_on_spring.ron`.

use std::process::ExitCode;

fn main() -> ExitCode {
    mbd_model::cli::main_with(user_primitives::registry())
}
