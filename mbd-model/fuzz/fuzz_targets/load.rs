//! Arbitrary UTF-8 into the model loader: it must return a model or a located error, never
//! panic. Run from `mbd-model/`: `cargo +nightly fuzz run load -- -max_total_time=600`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mbd_model::{Registry, load_str};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let registry = Registry::new();
        if let Err(e) = load_str(text, "fuzz.ron", &registry) {
            // The error must also render: labels inside the text, on char boundaries.
            let mut out = String::new();
            let _ = miette::GraphicalReportHandler::new().render_report(&mut out, &e);
        }
    }
});
