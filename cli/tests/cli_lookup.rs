//! `--lookup` on the real `candela` binary: it changes how the CPU backend finds cache records,
//! never which records it finds.

mod common;

use common::{candela, Scratch};

/// A hybrid render of the built-in scene is the same image, byte for byte, with either
/// structure and with the CPU backend's default (the octree).
#[test]
fn cpu_lookup_structures_give_the_same_image() {
    let dir = Scratch::new("lookup");
    let mut images = Vec::new();
    for (name, lookup) in [
        ("grid.exr", Some("grid")),
        ("octree.exr", Some("octree")),
        ("default.exr", None),
    ] {
        let mut args = vec![
            "render",
            "-o",
            name,
            "--width",
            "48",
            "--height",
            "36",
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
            "-q",
        ];
        if let Some(l) = lookup {
            args.extend(["--lookup", l]);
        }
        let out = candela(&dir.0, &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {err}");
        images.push(std::fs::read(dir.path(name)).unwrap());
    }
    assert!(images[0] == images[1], "grid and octree images differ");
    assert!(images[0] == images[2], "the default's image differs");
}
