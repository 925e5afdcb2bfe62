//! The irradiance cache's placement flags on the real `candela` binary take effect: a smaller
//! `--coverage-block` lets a coverage pass add more records.

mod common;

use common::{render_stats, stat, Scratch};

/// `cache_points` of a 2-spp hybrid render of the built-in scene at 64×48 with `extra` flags.
fn cache_points(dir: &Scratch, extra: &[&str]) -> f64 {
    let mut flags = vec!["--mode", "hybrid", "--min-spp", "2", "--max-spp", "2"];
    flags.extend(extra);
    stat(&render_stats(dir, 64, 48, &flags), "cache_points")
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
