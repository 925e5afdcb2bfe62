//! Shared helpers of Candela's integration tests: image metrics and test-data paths.

use std::path::PathBuf;

pub use candela_core::metrics::{compare, mean_rgb};

/// `tests/data/<rel>`.
pub fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

/// DESIGN.md's relMSE: mean over pixels and channels of (x − r)² / (r² + 0.01).
pub fn relmse(x: &[[f32; 3]], r: &[[f32; 3]]) -> f64 {
    assert_eq!(x.len(), r.len());
    compare(x, r).relmse
}
