//! `--min-spp` and `--max-spp` on the real `candela` binary: a `--max-spp` below the default
//! minimum (16) lowers that minimum instead of failing, and an explicit minimum still applies
//! (a `--min-spp` above `--max-spp` is an error naming the flag: `cli_errors.rs`).

mod common;

use common::{candela, Scratch};

/// Renders the built-in scene at 32×24 with `extra` flags and returns its stats JSON.
fn stats_of(dir: &Scratch, extra: &[&str]) -> String {
    let mut args = vec![
        "render",
        "-o",
        "out.exr",
        "--width",
        "32",
        "--height",
        "24",
        "--backend",
        "cpu",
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
    assert!(!err.contains("panicked"), "{err}");
    std::fs::read_to_string(dir.path("stats.json")).unwrap()
}

#[test]
fn max_spp_below_the_default_minimum_lowers_it() {
    let dir = Scratch::new("spp");
    // A threshold no tile reaches: every tile runs to the cap.
    let s = stats_of(&dir, &["--max-spp", "2", "--error", "1e-9"]);
    assert!(s.contains("\"spp_max\": 2,"), "{s}");
    assert!(s.contains("\"spp_mean\": 2,"), "{s}");
}

#[test]
fn the_default_minimum_still_holds_below_a_large_cap() {
    let dir = Scratch::new("spp-min");
    // A threshold every tile meets at once: tiles stop at the minimum, 16 by default, or the
    // one given.
    let s = stats_of(&dir, &["--max-spp", "64", "--error", "1e3"]);
    assert!(s.contains("\"spp_max\": 16,"), "{s}");
    let s = stats_of(
        &dir,
        &["--min-spp", "4", "--max-spp", "64", "--error", "1e3"],
    );
    assert!(s.contains("\"spp_max\": 4,"), "{s}");
}
