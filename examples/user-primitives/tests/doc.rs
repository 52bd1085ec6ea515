//! `docs/extending.md` shows this crate's files in full: every block headed by a file name
//! in bold (`**`src/rack.rs`**`) is that file, so the page a user copies from compiles.

#[test]
fn the_extending_page_shows_this_crates_files() {
    let root = env!("CARGO_MANIFEST_DIR");
    let doc = std::fs::read_to_string(format!("{root}/../../docs/extending.md")).unwrap();
    let mut lines = doc.lines();
    let mut shown = Vec::new();
    while let Some(line) = lines.next() {
        let Some(path) = line.strip_prefix("**`").and_then(|l| l.strip_suffix("`**")) else {
            continue;
        };
        assert_eq!(
            lines.next(),
            Some(""),
            "{path}: a blank line, then the block"
        );
        let fence = lines.next().unwrap_or_default();
        assert!(fence.starts_with("```"), "{path}: no code block");
        let block: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        let file = std::fs::read_to_string(format!("{root}/{path}")).unwrap();
        assert_eq!(
            block.join("\n"),
            file.trim_end(),
            "{path} differs from the page"
        );
        shown.push(path.to_string());
    }
    shown.sort();
    assert_eq!(
        shown,
        [
            "models/bead_on_tilted_circle.ron",
            "models/rack_on_spring.ron",
            "src/bin/mbd-primitives.rs",
            "src/lib.rs",
            "src/on_circle.rs",
            "src/rack.rs",
            "tests/check.rs",
        ]
    );
}
