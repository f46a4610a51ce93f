//! The committed paper report is current: [`agrivib_report::paper::generate`] gives the same
//! `docs/paper/report.md` and the same SVG figures, byte for byte, as the repository holds
//! (`timings.txt`, wall-clock, is not compared). On a mismatch, regenerate with `cargo xtask
//! paper` (or `AGRIVIB_BLESS=1 cargo test --release -p agrivib-report --test paper_current`)
//! and commit `docs/paper`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn committed_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper")
}

/// The committed files that must match: `report.md` and every SVG.
fn committed_files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
        .filter(|name| name == "report.md" || name.ends_with(".svg"))
        .collect()
}

/// The first line where two texts differ, for the failure message.
fn first_difference(a: &str, b: &str) -> String {
    for (i, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x != y {
            return format!("line {}:\n  committed: {x}\n  now:       {y}", i + 1);
        }
    }
    format!(
        "lengths differ ({} and {} lines, {} and {} bytes)",
        a.lines().count(),
        b.lines().count(),
        a.len(),
        b.len()
    )
}

#[test]
fn the_committed_paper_report_is_what_generate_gives() {
    let report = agrivib_report::paper::generate().expect("generate the paper report");
    let dir = committed_dir();
    if std::env::var_os("AGRIVIB_BLESS").is_some_and(|v| v == "1") {
        report.write(&dir).expect("write docs/paper");
        return;
    }
    let regenerate = "run `cargo xtask paper` and commit docs/paper";
    let mut fresh: BTreeSet<String> = report.figures.iter().map(|(n, _)| n.clone()).collect();
    assert_eq!(
        fresh.len(),
        report.figures.len(),
        "two figures share a file name"
    );
    fresh.insert("report.md".into());
    assert_eq!(
        committed_files(&dir),
        fresh,
        "docs/paper's files differ from the report's: {regenerate}"
    );
    let texts = std::iter::once(("report.md", report.markdown.as_str())).chain(
        report
            .figures
            .iter()
            .map(|(n, svg)| (n.as_str(), svg.as_str())),
    );
    for (name, now) in texts {
        let committed = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(
            committed == now,
            "docs/paper/{name} is out of date ({}): {regenerate}",
            first_difference(&committed, now)
        );
    }
    let sections: Vec<&str> = report.timings.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(sections.len(), 6, "a timing per section: {sections:?}");
}

#[test]
fn write_replaces_the_report_and_leaves_other_files() {
    let report = agrivib_report::paper::Report {
        markdown: "# r\n".into(),
        figures: vec![("a.svg".into(), "<svg/>".into())],
        timings: vec![("one".into(), 0.5)],
    };
    let dir = std::env::temp_dir().join(format!("agrivib-report-write-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("stale.svg"), "old").unwrap();
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    report.write(&dir).unwrap();
    assert!(!dir.join("stale.svg").exists(), "stale figures are deleted");
    assert_eq!(
        std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("a.svg")).unwrap(),
        "<svg/>"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("report.md")).unwrap(),
        "# r\n"
    );
    let timings = std::fs::read_to_string(dir.join("timings.txt")).unwrap();
    assert!(timings.contains("one") && timings.contains("total"));
    let error = report.write(&dir.join("keep.txt")).unwrap_err();
    assert!(
        matches!(error, agrivib_report::ReportError::Io { .. }),
        "{error}"
    );
    assert!(error.to_string().contains("keep.txt"), "{error}");
    std::fs::remove_dir_all(&dir).ok();
}
