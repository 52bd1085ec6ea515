//! A cheap, always-on fuzz: thousands of deterministic mutations of the example and test
//! models (byte flips, token insertions, deletions, duplications, truncations) fed to
//! `load_str`. None may panic, and every error must render with labels inside the text.

mod common;

use mbd_model::load_str;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "'",
    "//",
    "/*",
    "*/",
    "-",
    "1e999",
    "NaN",
    "inf",
    "-0.0",
    "0",
    "Deg(",
    "Rpm(",
    "Some(",
    "None",
    "r#\"",
    "\"#",
    "#![enable(implicit_some)]",
    "ground",
    "\u{00e9}",
    "\u{6746}",
    "\\",
    "\n",
    " ",
    "name: \"x\",",
    "Revolute",
    "User",
    "Gear(",
    "Displacement(",
    "Beam(",
    "Circular(",
    "table: [(0.0, 0.0)],",
    "Rotation",
    "b\"",
];

fn mutate(rng: &mut Rng, src: &str) -> String {
    let mut b = src.as_bytes().to_vec();
    for _ in 0..1 + rng.below(3) {
        let len = b.len().max(1);
        match rng.below(6) {
            0 => {
                // flip a byte to a random printable or structural one
                let k = rng.below(len);
                if k < b.len() {
                    const BYTES: &[u8] = b" ()[]{},:\"'-.0123456789eEaz_#/*\\\n";
                    b[k] = BYTES[rng.below(BYTES.len())];
                }
            }
            1 => {
                let k = rng.below(len + 1).min(b.len());
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(k..k, t.bytes());
            }
            2 => {
                let k = rng.below(len).min(b.len());
                let n = rng.below(40).min(b.len() - k);
                b.drain(k..k + n);
            }
            3 => {
                let k = rng.below(len).min(b.len());
                let n = rng.below(200).min(b.len() - k);
                let piece = b[k..k + n].to_vec();
                let at = rng.below(len + 1).min(b.len());
                b.splice(at..at, piece);
            }
            4 => {
                let k = rng.below(len + 1).min(b.len());
                b.truncate(k);
            }
            _ => {
                // swap two digits' worth of text: change a number's sign or size
                if let Some(k) = (0..8)
                    .map(|_| rng.below(len).min(b.len().saturating_sub(1)))
                    .find(|&k| b.get(k).is_some_and(u8::is_ascii_digit))
                {
                    b[k] = b"0123456789"[rng.below(10)];
                    b.insert(k, b'-');
                }
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

#[test]
fn mutated_models_never_panic_the_loader() {
    let mut sources: Vec<String> = common::example_models()
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let tests = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/models");
    for e in std::fs::read_dir(tests).unwrap() {
        sources.push(std::fs::read_to_string(e.unwrap().path()).unwrap());
    }
    let registry = common::registry();
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (mut loaded, mut refused, mut located) = (0, 0, 0);
    let n_per_source = 6000 / sources.len();
    for src in &sources {
        for _ in 0..n_per_source {
            let text = mutate(&mut rng, src);
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                match load_str(&text, "mutant.ron", &registry) {
                    Ok(_) => (true, false),
                    Err(e) => {
                        if let Some(span) = e.span() {
                            assert!(span.end <= text.len(), "{e}: span {span:?}");
                            assert!(
                                text.is_char_boundary(span.start)
                                    && text.is_char_boundary(span.end)
                            );
                        }
                        let mut out = String::new();
                        handler.render_report(&mut out, &e).expect("renders");
                        assert!(!e.to_string().is_empty());
                        (false, e.line().is_some())
                    }
                }
            }));
            match outcome {
                Ok((true, _)) => loaded += 1,
                Ok((false, loc)) => {
                    refused += 1;
                    located += loc as usize;
                }
                Err(_) => panic!("the loader panicked on:\n{text}"),
            }
        }
    }
    println!("{loaded} mutants loaded, {refused} refused ({located} with a location)");
    assert!(
        refused > loaded / 10,
        "mutations too weak: {loaded} loaded, {refused} refused"
    );
}
