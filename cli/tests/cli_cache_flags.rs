//! The irradiance cache's placement flags on the real `candela` binary take effect: a smaller
//! `--coverage-block` lets a coverage pass add more records.

mod common;

use common::{candela, Scratch};

/// `cache_points` of a 2-spp hybrid render of the built-in scene at 64×48 with `extra` flags.
fn cache_points(dir: &Scratch, extra: &[&str]) -> u64 {
    let mut args = vec![
        "render",
        "-o",
        "out.exr",
        "--width",
        "64",
        "--height",
        "48",
        "--backend",
        "cpu",
        "--mode",
        "hybrid",
        "--min-spp",
        "2",
        "--max-spp",
        "2",
        "--threads",
        "2",
        "--stats",
        "stats.json",
        "-q",
    ];
    args.extend(extra);
    let out = candela(&dir.0, &args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {err}");
    let stats = std::fs::read_to_string(dir.path("stats.json")).unwrap();
    let line = stats
        .lines()
        .find(|l| l.contains("\"cache_points\""))
        .unwrap_or_else(|| panic!("no cache_points in {stats}"));
    let value = line.split(':').nth(1).unwrap().trim().trim_end_matches(',');
    value.parse().unwrap()
}

#[test]
fn a_smaller_coverage_block_adds_more_records() {
    let dir = Scratch::new("coverage-block");
    let none = cache_points(&dir, &["--coverage-passes", "0"]);
    let coarse = cache_points(&dir, &["--coverage-passes", "1", "--coverage-block", "16"]);
    let fine = cache_points(&dir, &["--coverage-passes", "1", "--coverage-block", "1"]);
    assert!(
        none < coarse,
        "a coverage pass adds records: {none} then {coarse}"
    );
    assert!(
        coarse < fine,
        "block 16 gives {coarse} records, block 1 {fine}"
    );
}
