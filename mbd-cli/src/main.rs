//! `mbd`: check, run and analyse RON multibody models (`mbd_model::cli`), and run parameter
//! sweeps of them and of the engine examples (`mbd sweep`, `mbd_sweep::cli`).
//!
//! The binary lives in this crate, above both, because `mbd-sweep` needs the engine
//! examples (`engine-models`), which themselves use `mbd-model`: `mbd-model` cannot depend on
//! them, so it takes the `sweep` subcommand as an extra command
//! (`mbd_model::cli::main_with_commands`).

use std::process::ExitCode;

fn main() -> ExitCode {
    mbd_model::cli::main_with_commands(mbd_model::Registry::new(), vec![mbd_sweep::cli::command()])
}
