//! Fuzz target: the OBJ + MTL loader on arbitrary text (`candela_io::load_obj_from_memory`),
//! then `PreparedScene::new` on whatever it accepts.
//!
//! The body lives in `tests/src/fuzz_targets.rs` (`exercise_obj`), shared with the regression
//! tests in `tests/tests/fuzz_regressions.rs`, so an input found here replays there.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../../tests/src/fuzz_targets.rs"]
#[allow(dead_code)]
mod fuzz_targets;

fuzz_target!(|data: &[u8]| {
    fuzz_targets::exercise_obj(data);
});
