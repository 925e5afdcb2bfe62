//! Shared helpers of Candela's integration tests: image metrics, test-data paths, and the
//! backend-generic harness of the hard-case suite (`tests/hard_*.rs`).
//!
//! | module | job |
//! |---|---|
//! | [`harness`] | the [`harness::TestBackend`] trait and the list of backends every case runs on |
//! | [`scenes`] | building small scenes in code, fixed-spp render settings |
//! | [`meshes`] | generated meshes: cube, icosphere, double cone |
//! | [`brute`] | brute-force f32 and f64 reference intersectors |
//! | [`rng`] | a deterministic random-number generator for rays |
//! | [`fuzz_targets`] | the bodies of the two fuzz targets (`fuzz/`), for replaying their inputs |

use std::path::PathBuf;

pub mod brute;
pub mod fuzz_targets;
pub mod harness;
pub mod meshes;
pub mod rng;
pub mod scenes;

pub use candela_core::metrics::{compare, mean_rgb};

/// `tests/data/<rel>`.
pub fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(rel)
}

/// Asserts that every channel's image mean of `x` is within `rel` (relative) of the
/// reference's: the check against a global energy bias that the render-vs-reference tests
/// share.
pub fn assert_mean_close(x: &[[f32; 3]], r: &[[f32; 3]], rel: f64) {
    let (m, rm) = (mean_rgb(x), mean_rgb(r));
    for c in 0..3 {
        assert!(
            (m[c] - rm[c]).abs() <= rel * rm[c],
            "channel {c}: mean {} vs reference {} (allowed {:.0} %)",
            m[c],
            rm[c],
            100.0 * rel
        );
    }
}

/// DESIGN.md's relMSE: mean over pixels and channels of (x − r)² / (r² + 0.01).
pub fn relmse(x: &[[f32; 3]], r: &[[f32; 3]]) -> f64 {
    assert_eq!(x.len(), r.len());
    compare(x, r).relmse
}

/// DESIGN.md's relMSE between two renders of the same scene, each pixel normalised by the
/// pair's mean: with independent seeds, the sum of both images' squared errors.
pub fn relmse_between(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut sum = 0.0f64;
    for (p, q) in a.iter().zip(b) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            let m = 0.5 * (x + y);
            sum += (x - y) * (x - y) / (m * m + 0.01);
        }
    }
    sum / (3 * a.len()) as f64
}
