//! Bad input to the real `candela` binary: malformed, truncated, binary and enormous OBJ/MTL
//! files, missing files, absurd flags. Each must end with a non-zero exit and an error on stderr
//! that names the cause (the flag, or `file:line`), never a panic, and must leave no image and
//! no temporary file behind. A render stopped by `--time-limit` still writes its image.

mod common;

use common::{candela, Scratch};

/// Runs `args` in `dir` and checks: non-zero exit, no panic, every `needles` string in stderr,
/// and the folder's contents unchanged (no image, no temporary file). Returns stderr.
fn fails(dir: &Scratch, args: &[&str], needles: &[&str]) -> String {
    let before = dir.listing();
    let out = candela(&dir.0, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} succeeded; stderr:\n{err}");
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
    for n in needles {
        assert!(
            err.contains(n),
            "{args:?}: stderr does not mention `{n}`:\n{err}"
        );
    }
    assert_eq!(dir.listing(), before, "{args:?} left files behind");
    err
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn malformed_and_truncated_obj_name_file_and_line() {
    let dir = Scratch::new("obj");
    let cases: &[(&str, &str, &str)] = &[
        (
            "num.obj",
            "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n",
            "num.obj:2",
        ),
        ("idx.obj", &format!("{TRI}f 1 2 7\n"), "idx.obj:4"),
        // Cut off in the middle of a face and in the middle of a vertex.
        ("cut_face.obj", &format!("{TRI}f 1 2"), "cut_face.obj:4"),
        (
            "cut_vertex.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1",
            "cut_vertex.obj:3",
        ),
        (
            "nan.obj",
            &format!("{TRI}v nan 0 0\nf 1 2 3\n"),
            "nan.obj:4",
        ),
        (
            "inf.obj",
            &format!("v 0 0 1e39\n{TRI}f 1 2 3\n"),
            "inf.obj:1",
        ),
        ("empty.obj", "", "empty.obj"),
        ("no_faces.obj", TRI, "no_faces.obj"),
        (
            "junk.obj",
            &format!("{TRI}hello world\nf 1 2 3\n"),
            "junk.obj:4",
        ),
    ];
    for (name, text, needle) in cases {
        dir.write(name, text);
        fails(&dir, &["render", name, "-o", "out.png", "-q"], &[needle]);
    }
}

#[test]
fn binary_obj_and_mtl_are_refused_as_not_text() {
    let dir = Scratch::new("binary");
    let mut bytes = TRI.as_bytes().to_vec();
    bytes.extend((0..4096u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8));
    dir.write("bin.obj", &bytes);
    fails(
        &dir,
        &["render", "bin.obj", "-o", "o.png"],
        &["bin.obj:", "not a text file"],
    );
    // Invalid UTF-8 without control characters.
    dir.write(
        "latin1.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\n# caf\xe9\nf 1 2 3\n",
    );
    fails(
        &dir,
        &["render", "latin1.obj", "-o", "o.png"],
        &["latin1.obj:4", "UTF-8"],
    );
    // A binary material library.
    dir.write("m.mtl", [0u8, 159, 146, 150, 7, 0, 0, 1]);
    dir.write(
        "withmtl.obj",
        format!("mtllib m.mtl\n{TRI}usemtl a\nf 1 2 3\n"),
    );
    fails(
        &dir,
        &["render", "withmtl.obj", "-o", "o.png"],
        &["m.mtl:1"],
    );
}

#[test]
fn malformed_mtl_names_the_library_and_line() {
    let dir = Scratch::new("mtl");
    let obj = format!("mtllib m.mtl\n{TRI}usemtl a\nf 1 2 3\n");
    dir.write("s.obj", &obj);
    for (mtl, needle) in [
        ("newmtl a\nKd 0.5 x 0.5\n", "m.mtl:2"),
        ("newmtl a\nKd 0.5 0.5 nan\n", "m.mtl:2"),
        ("newmtl a\nKe 1 1 1\nKd -1 0 0\n", "m.mtl:3"),
        ("newmtl a\nNi\n", "m.mtl:2"),
    ] {
        dir.write("m.mtl", mtl);
        fails(&dir, &["render", "s.obj", "-o", "o.png"], &[needle]);
    }
}

#[test]
fn enormous_inputs_fail_fast_and_name_the_line() {
    let dir = Scratch::new("huge");
    // One 8-million-value vertex line, and a face with a million corners pointing nowhere.
    let mut v = String::from("v");
    for _ in 0..8_000_000 {
        v.push_str(" 1");
    }
    dir.write("wide.obj", format!("{TRI}{v}\nf 1 2 3\n"));
    let t = std::time::Instant::now();
    fails(
        &dir,
        &["render", "wide.obj", "-o", "o.png"],
        &["wide.obj:4"],
    );
    let mut f = String::from("f");
    for i in 0..1_000_000 {
        f.push_str(&format!(" {}", i + 1));
    }
    dir.write("fan.obj", format!("{TRI}{f}\n"));
    fails(
        &dir,
        &["render", "fan.obj", "-o", "o.png"],
        &["fan.obj:4", "out of range"],
    );
    assert!(
        t.elapsed().as_secs() < 60,
        "enormous inputs took {:?}",
        t.elapsed()
    );
}

#[test]
fn missing_files_are_named() {
    let dir = Scratch::new("missing");
    fails(
        &dir,
        &["render", "nope.obj", "-o", "o.png"],
        &["nope.obj", "cannot read"],
    );
    std::fs::create_dir(dir.path("adir.obj")).unwrap();
    fails(&dir, &["render", "adir.obj", "-o", "o.png"], &["adir.obj"]);
    dir.write("s.obj", format!("{TRI}f 1 2 3\n"));
    fails(
        &dir,
        &["trace", "s.obj", "--rays", "none.bin", "--hits", "h.bin"],
        &["--rays", "none.bin"],
    );
    fails(
        &dir,
        &["bench", "s.obj", "--reference", "none.exr", "-o", "b"],
        &["--reference", "none.exr"],
    );
}

#[test]
fn bench_names_a_missing_reference_once() {
    let dir = Scratch::new("bench-ref");
    let err = fails(&dir, &["bench", "--reference", "gone.exr"], &["gone.exr"]);
    assert_eq!(err.matches("gone.exr").count(), 1, "path repeated:\n{err}");
}

#[test]
fn missing_mtl_and_textures_are_warnings_naming_them() {
    // DESIGN.md: a material missing from the libraries is grey Lambert, and textures are not
    // supported; both are warnings that name the file and line, and the render goes on.
    let dir = Scratch::new("warn");
    dir.write(
        "s.obj",
        format!("mtllib gone.mtl\nmtllib t.mtl\n{TRI}usemtl a\nf 1 2 3\n"),
    );
    dir.write("t.mtl", "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd missing.png\n");
    let out = candela(
        &dir.0,
        &[
            "render",
            "s.obj",
            "-o",
            "o.png",
            "--width",
            "8",
            "--height",
            "8",
            "--max-spp",
            "1",
            "--min-spp",
            "1",
            "-q",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("s.obj:1") && err.contains("gone.mtl"), "{err}");
    assert!(
        err.contains("t.mtl:3") && err.contains("missing.png"),
        "{err}"
    );
    assert!(dir.path("o.png").is_file());
}

#[test]
fn absurd_flags_name_the_flag() {
    let dir = Scratch::new("flags");
    let base = ["render", "-o", "o.png", "-q"];
    let cases: &[(&[&str], &str)] = &[
        (&["--width", "0"], "--width"),
        (&["--width", "100000"], "--width"),
        (&["--height", "-5"], "--height"),
        (&["--width", "nan"], "--width"),
        (&["--min-spp", "-1"], "--min-spp"),
        (&["--max-spp", "0"], "--max-spp"),
        (&["--max-spp", "nan"], "--max-spp"),
        (&["--min-spp", "64", "--max-spp", "8"], "--min-spp"),
        (&["--fov", "0"], "--fov"),
        (&["--fov", "180"], "--fov"),
        (&["--fov", "-30"], "--fov"),
        (&["--fov", "NaN"], "--fov"),
        (&["--error", "nan"], "--error"),
        (&["--error", "-1"], "--error"),
        (&["--time-limit", "nan"], "--time-limit"),
        (&["--time-limit", "0"], "--time-limit"),
        (&["--eye", "nan,0,0"], "--eye"),
        (&["--eye", "1,2"], "--eye"),
        (&["--look-at", "inf,0,0"], "--look-at"),
        (&["--up", "0,0,0"], "up"),
        (&["--eye", "1,1,1", "--look-at", "1,1,1"], "look-at"),
        (&["--aperture", "inf"], "--aperture"),
        (&["--aperture", "-1"], "--aperture"),
        (&["--focus-distance", "0"], "--focus-distance"),
        (&["--shutter", "1,0"], "--shutter"),
        (&["--shutter", "0,nan"], "--shutter"),
        (&["--seed", "nan"], "--seed"),
        (&["--seed", "-1"], "--seed"),
        (&["--threads", "nan"], "--threads"),
        (&["--threads", "100000"], "--threads"),
        (&["--max-depth", "0"], "--max-depth"),
        (&["--shadow-rays", "0"], "--shadow-rays"),
        (&["--tile-size", "7"], "--tile-size"),
        (&["--mode", "nope"], "--mode"),
        (&["--backend", "nope"], "--backend"),
        (&["--lookup", "nope"], "--lookup"),
        // The GPU kernels walk the hashed grid only; refused before any device is opened.
        (
            &["--backend", "wgpu", "--lookup", "octree"],
            "--lookup octree",
        ),
    ];
    for (flags, needle) in cases {
        let args: Vec<&str> = base.iter().chain(flags.iter()).copied().collect();
        fails(&dir, &args, &[needle]);
    }
    for out in ["o.jpg", "o", "o.exr.bak", ".png"] {
        fails(&dir, &["render", "-o", out, "-q"], &["-o", "exr", "png"]);
    }
    fails(
        &dir,
        &[
            "render",
            "-o",
            "no/such/dir/o.png",
            "-q",
            "--width",
            "4",
            "--height",
            "4",
        ],
        &["-o", "no/such/dir/o.png"],
    );
    // An output path that is a folder: the render runs, the write fails, and the temporary
    // file it wrote is removed.
    std::fs::create_dir(dir.path("taken.exr")).unwrap();
    fails(
        &dir,
        &[
            "render",
            "-o",
            "taken.exr",
            "-q",
            "--width",
            "8",
            "--height",
            "8",
            "--min-spp",
            "1",
            "--max-spp",
            "1",
        ],
        &["-o", "taken.exr"],
    );
}

#[test]
fn absurd_bench_and_trace_flags_name_the_flag() {
    let dir = Scratch::new("bench-flags");
    dir.write("s.obj", format!("{TRI}f 1 2 3\n"));
    dir.write("rays.bin", [0u8; 33]);
    fails(
        &dir,
        &["trace", "s.obj", "--rays", "rays.bin", "--hits", "h.bin"],
        &["--rays", "32-byte"],
    );
    // Hits to a folder: nothing (no temporary file) may stay behind.
    dir.write("ok.bin", [0u8; 32]);
    std::fs::create_dir(dir.path("hits")).unwrap();
    fails(
        &dir,
        &["trace", "s.obj", "--rays", "ok.bin", "--hits", "hits"],
        &["--hits"],
    );
    // A tiny reference so bench gets as far as checking its ladders.
    let r = ["bench", "s.obj", "--reference", "none.exr"];
    for (flags, needle) in [
        (&["--thresholds", "nan"][..], "--thresholds"),
        (&["--thresholds", "-0.1"][..], "--thresholds"),
        (&["--spp", "0"][..], "--spp"),
        (&["--seeds", "0"][..], "--seeds"),
        (&["--min-spp", "64", "--max-spp", "8"][..], "--min-spp"),
        (&["--gather-strata", "5x5"][..], "--gather-strata"),
        (&["--gather-strata", "16"][..], "--gather-strata"),
        (&["--coverage-passes", "3"][..], "--coverage-passes"),
        (&["--coverage-passes", "-1"][..], "--coverage-passes"),
        (&["--coverage-block", "0"][..], "--coverage-block"),
        (&["--coverage-block", "17"][..], "--coverage-block"),
    ] {
        let args: Vec<&str> = r.iter().chain(flags.iter()).copied().collect();
        fails(&dir, &args, &[needle]);
    }
}

#[test]
fn time_limit_still_writes_the_image() {
    let dir = Scratch::new("time-limit");
    let out = candela(
        &dir.0,
        &[
            "render",
            "-o",
            "out.exr",
            "--width",
            "64",
            "--height",
            "48",
            "--min-spp",
            "1",
            "--max-spp",
            "1048576",
            "--error",
            "1e-9",
            "--time-limit",
            "0.5",
            "--stats",
            "stats.json",
            "-q",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.path("out.exr").is_file(), "no image written");
    let stats = std::fs::read_to_string(dir.path("stats.json")).unwrap();
    assert!(stats.contains("\"stop\": \"time limit\""), "{stats}");
    // No --mode given: hybrid is the default.
    assert!(stats.contains("\"mode\": \"hybrid\""), "{stats}");
    // Nothing else: no temporary file.
    let names: Vec<String> = dir.listing().into_iter().collect();
    assert_eq!(names, ["out.exr", "stats.json"]);
}
