//! `--min-spp` and `--max-spp` on the real `candela` binary: a `--max-spp` below the default
//! minimum (16) lowers that minimum instead of failing, and an explicit minimum still applies
//! (a `--min-spp` above `--max-spp` is an error naming the flag: `cli_errors.rs`).

mod common;

use common::{render_stats, stat, Scratch};

#[test]
fn max_spp_below_the_default_minimum_lowers_it() {
    let dir = Scratch::new("spp");
    // A threshold no tile reaches: every tile runs to the cap.
    let s = render_stats(&dir, 32, 24, &["--max-spp", "2", "--error", "1e-9"]);
    assert_eq!(stat(&s, "spp_max"), 2.0, "{s}");
    assert_eq!(stat(&s, "spp_mean"), 2.0, "{s}");
}

#[test]
fn the_default_minimum_still_holds_below_a_large_cap() {
    let dir = Scratch::new("spp-min");
    // A threshold every tile meets at once: tiles stop at the minimum, 16 by default, or the
    // one given.
    let s = render_stats(&dir, 32, 24, &["--max-spp", "64", "--error", "1e3"]);
    assert_eq!(stat(&s, "spp_max"), 16.0, "{s}");
    let flags = ["--min-spp", "4", "--max-spp", "64", "--error", "1e3"];
    let s = render_stats(&dir, 32, 24, &flags);
    assert_eq!(stat(&s, "spp_max"), 4.0, "{s}");
}
