//! `mbd`: check, run and analyse RON multibody models (see `mbd_model::cli`).

use std::process::ExitCode;

fn main() -> ExitCode {
    mbd_model::cli::main_with(mbd_model::Registry::new())
}
