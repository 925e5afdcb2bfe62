//! Fuzz target: scene validation, kd-tree build and packing (`PreparedScene::new`) on a scene
//! decoded from arbitrary bytes, then a few traced rays (stack and restart traversal must
//! agree) and a 4×4, 1-spp render of any scene that validation accepts (pixels must be finite).
//!
//! The body lives in `tests/src/fuzz_targets.rs` (`exercise_scene`), shared with the
//! regression tests in `tests/tests/fuzz_regressions.rs`, so an input found here replays there.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../../tests/src/fuzz_targets.rs"]
#[allow(dead_code)]
mod fuzz_targets;

fuzz_target!(|data: &[u8]| {
    fuzz_targets::exercise_scene(data);
});
