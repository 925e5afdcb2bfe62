//! Regression tests from fuzzing (`fuzz/README.md`): every crash input the fuzzers found, and a
//! replay of the committed corpora, through the targets' own bodies
//! (`candela_tests::fuzz_targets`) — plain tests, no fuzzer needed.

use std::path::PathBuf;

use candela_tests::fuzz_targets::{exercise_obj, exercise_scene};

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect()
}

#[test]
fn obj_loader_corpus_replays_cleanly() {
    let inputs = corpus("obj_loader");
    assert!(inputs.len() > 100);
    for (path, bytes) in &inputs {
        let r = std::panic::catch_unwind(|| exercise_obj(bytes));
        assert!(r.is_ok(), "{} panics", path.display());
    }
}

#[test]
fn scene_prepare_corpus_replays_cleanly() {
    let inputs = corpus("scene_prepare");
    assert!(inputs.len() > 100);
    for (path, bytes) in &inputs {
        let r = std::panic::catch_unwind(|| exercise_scene(bytes));
        assert!(r.is_ok(), "{} panics", path.display());
    }
}

/// Found by `scene_prepare` after ~29,000 runs: a material with emission (9, 0, 3.4e38) — finite,
/// so validation accepts it — gives pixels of +inf: each sample is finite, but the film's
/// per-pixel sums overflow. Fixed: validation bounds emission at 1e18 (`MAX_EMISSION`), so the
/// scene is rejected with an error naming the parameter.
#[test]
fn huge_finite_emission_gives_finite_pixels() {
    exercise_scene(include_bytes!(
        "../data/fuzz/scene_prepare-huge-emission.bin"
    ));
}
