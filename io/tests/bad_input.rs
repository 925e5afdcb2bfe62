//! Bad input never panics: every class of malformed OBJ, MTL and camera file gives a `LoadError`
//! that names the file and the line, and random corruption of a valid scene never gets past the
//! validation into tobj (no panic, no internal error).

mod common;

use candela_io::{load_camera_json, load_obj, load_obj_from_memory, LoadError};
use common::Scratch;

const HEAD: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
const MTL: &str = "newmtl a\nKd 0.5 0.5 0.5\nnewmtl b\nKe 1 1 1\n";

/// Loads `obj` from a file `bad.obj` beside `m.mtl` and returns the error's text.
fn file_error(dir: &Scratch, obj: &[u8]) -> String {
    let path = dir.write("bad.obj", obj);
    match load_obj(&path) {
        Ok(_) => panic!("accepted: {:?}", String::from_utf8_lossy(obj)),
        Err(e @ LoadError::Internal { .. }) => panic!("internal error: {e}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_bad_obj_class_names_file_and_line() {
    let dir = Scratch::new("bad-obj");
    dir.write("m.mtl", MTL);
    let cases: &[(&str, &str)] = &[
        // malformed numbers
        ("v 1 2 3x\n", "not a number"),
        ("v 1,5 2 3\n", "not a number"),
        ("v 1 2\n", "found 2 values"),
        ("vn 0 0\n", "needs 3 values"),
        ("vt 0.5 zz\n", "not a number"),
        // NaN / Inf coordinates
        ("v nan 0 0\n", "not a finite number"),
        ("v 0 inf 0\n", "not a finite number"),
        ("v 0 0 -infinity\n", "not a finite number"),
        ("v 0 0 1e39\n", "not a finite number"),
        ("vn NaN 0 1\n", "not a finite number"),
        ("v 1 1 1 0\n", "w is 0"),
        // face indices
        ("f 1 2 9\n", "out of range"),
        ("f 1 2 0\n", "index 0"),
        ("f 1 2 -9\n", "before the first"),
        ("f 1 2 99999999999999999999999999\n", "not an integer"),
        ("f 1 2 4294967297\n", "out of range"),
        ("f 1 2 -9223372036854775808\n", "before the first"),
        ("f 1//1 2//1 3//2\n", "normal index 2 is out of range"),
        (
            "f 1/1 2/1 3/1\n",
            "texture coordinate index 1 is out of range",
        ),
        ("f 1/1/1/1 2 3\n", "more than 3 indices"),
        ("f 1 2\n", "at least 3"),
        ("f\n", "at least 3"),
        ("f 1 2 3.0\n", "not an integer"),
        // other statements
        ("usemtl\n", "without a material name"),
        ("vertex 1 2 3\n", "unknown statement"),
        ("V 1 2 3\n", "unknown statement"),
    ];
    for (bad, what) in cases {
        let obj = format!("{HEAD}{bad}f 1 2 3\n");
        let e = file_error(&dir, obj.as_bytes());
        assert!(e.contains("bad.obj:6: "), "{bad:?}: {e}");
        assert!(e.contains(what), "{bad:?}: {e}");
        // The in-memory loader says the same, with the given name.
        let e = load_obj_from_memory("mem.obj", &obj, Some(MTL))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("mem.obj:6: "), "{bad:?}: {e}");
    }
}

#[test]
fn truncated_empty_and_binary_files() {
    let dir = Scratch::new("bad-bytes");
    dir.write("m.mtl", MTL);
    let good = format!("{HEAD}usemtl a\nf 1//1 2//1 3//1\n");

    // Empty, blank and face-less files.
    for (text, line) in [("", 1), ("\n\n", 2), ("# just a comment", 1), (HEAD, 5)] {
        let e = file_error(&dir, text.as_bytes());
        assert!(e.contains(&format!("bad.obj:{line}: ")), "{text:?}: {e}");
        assert!(e.contains("without a single face"), "{text:?}: {e}");
    }
    // Cut anywhere: either still a valid scene prefix, or an error naming a line; never a panic.
    for cut in 0..good.len() {
        let path = dir.write("cut.obj", &good.as_bytes()[..cut]);
        match load_obj(&path) {
            Ok(l) => assert_eq!(l.scene.triangles.len(), 1),
            Err(LoadError::Internal { .. }) => panic!("internal error at cut {cut}"),
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("cut.obj:"), "cut {cut}: {e}");
                assert!(
                    e.split(':').nth(1).unwrap().trim().parse::<u32>().is_ok(),
                    "{e}"
                );
            }
        }
    }
    // Binary garbage: control bytes, invalid UTF-8, a PNG header, bare carriage returns.
    for (bytes, line) in [
        (b"v 0 0 0\nv 1\x00 0 0\n".to_vec(), 2),
        (b"v 0 0 0\n\xff\xfe\xfd\n".to_vec(), 2),
        (b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec(), 1),
        (b"v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r".to_vec(), 1),
    ] {
        let e = file_error(&dir, &bytes);
        assert!(e.contains(&format!("bad.obj:{line}: ")), "{bytes:?}: {e}");
    }
    // A missing file names the file.
    let e = load_obj(&dir.path("nope.obj")).unwrap_err();
    assert!(matches!(e, LoadError::Io { .. }));
    assert!(e.to_string().contains("nope.obj"), "{e}");
}

#[test]
fn bad_libraries_and_cameras_name_their_own_file() {
    let dir = Scratch::new("bad-lib");
    let obj = format!("{HEAD}usemtl a\nf 1 2 3\n");
    for (mtl, line, what) in [
        ("newmtl a\nKd 0.5 0.5\n", 2, "needs r g b"),
        ("newmtl a\nKd 1 1 1\nKe nan 0 0\n", 3, "not a finite"),
        ("newmtl a\nillum 7\nNi 0\n", 3, "must be > 0"),
        ("newmtl a\n\x00\x01\x02", 2, "binary"),
    ] {
        dir.write("m.mtl", mtl);
        let e = file_error(&dir, obj.as_bytes());
        assert!(e.contains(&format!("m.mtl:{line}: ")), "{mtl:?}: {e}");
        assert!(e.contains(what), "{mtl:?}: {e}");
    }

    dir.write("m.mtl", MTL);
    dir.write(
        "camera.json",
        "{\n  \"eye\": [0, 0, 1],\n  \"look_at\": [0, 0, 0]\n  \"vfov_deg\": 40\n}",
    );
    let e = file_error(&dir, obj.as_bytes());
    assert!(e.contains("camera.json:3: "), "{e}");
    let e = load_camera_json(&dir.path("camera.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("camera.json:3: "), "{e}");
    let e = load_camera_json(&dir.path("no-camera.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no-camera.json"), "{e}");
}

/// A tiny deterministic generator (xorshift), so the corruption test is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Corrupts a valid OBJ (and its MTL) thousands of ways: byte flips, inserted tokens from the
/// formats' own vocabulary, deleted and duplicated lines, truncation. Every result must be either
/// a scene that validates or an error naming the file and a line; never a panic, and never tobj
/// rejecting what the validation pass let through.
#[test]
fn random_corruption_never_panics() {
    let obj = "# test\nmtllib m.mtl\nv 0 0 0\nv 1 0 0 1\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\n\
               vn 0 0 1\nvn 0 0 0\ng one\nusemtl a\nf 1/1/1 2/2/1 3/1/1\nf -4 -3 -2 -1\n\
               o two\nusemtl b\nf 1//1 3//2 4//1\ns 1\nl 1 2 3\nf 4 3 2 1\n";
    let tokens = [
        " ", "\n", "/", "//", "-", "0", "1", "-1", "9", "1e40", "nan", "inf", "#", "\t", "v", "vn",
        "vt", "f", "l", "p", "g", "o", "usemtl", "mtllib", "newmtl", "Kd", "Ke", "Pm", "Pr", "Ni",
        "d", "illum", "map_Kd", "\u{feff}", "é", "\r", "\r\n", "\0", "3.5", "+2", "1/", "/1",
    ];
    let mtl = "newmtl a\nKd 0.5 0.5 0.5\nPm 1\nPr 0.2\nnewmtl b\nillum 7\nNi 1.5\nKe 1 0 0\n";
    let seed = std::env::var("CANDELA_FUZZ_SEED")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(0x9e37_79b9_7f4a_7c15u64);
    let mut rng = Rng(seed | 1);
    let (mut accepted, mut rejected) = (0, 0);
    // CANDELA_FUZZ_ROUNDS=1000000 for a longer run.
    let rounds: usize = std::env::var("CANDELA_FUZZ_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(6000);
    for round in 0..rounds {
        let corrupt_mtl = round % 4 == 3;
        let mut text: Vec<u8> = if corrupt_mtl { mtl } else { obj }.as_bytes().to_vec();
        for _ in 0..1 + rng.below(3) {
            let at = rng.below(text.len() + 1);
            match rng.below(6) {
                0 if !text.is_empty() => {
                    let i = rng.below(text.len());
                    text[i] = rng.next() as u8;
                }
                1 | 2 => {
                    let t = tokens[rng.below(tokens.len())];
                    text.splice(at..at, t.bytes());
                }
                3 => {
                    let end = (at + rng.below(12)).min(text.len());
                    text.drain(at..end);
                }
                4 => {
                    let end = (at + rng.below(30)).min(text.len());
                    let copy = text[at..end].to_vec();
                    text.splice(at..at, copy);
                }
                _ => text.truncate(at),
            }
        }
        let (obj_text, mtl_text) = if corrupt_mtl {
            (obj.to_owned(), String::from_utf8_lossy(&text).into_owned())
        } else {
            (String::from_utf8_lossy(&text).into_owned(), mtl.to_owned())
        };
        let name = if corrupt_mtl { "m.mtl" } else { "f.obj" };
        match load_obj_from_memory("f.obj", &obj_text, Some(&mtl_text)) {
            Ok(loaded) => {
                accepted += 1;
                candela_core::scene::validate::validate(&loaded.scene).unwrap_or_else(|e| {
                    panic!("round {round}: invalid scene {e}\n{obj_text}\n{mtl_text}")
                });
            }
            Err(e @ LoadError::Internal { .. }) => {
                panic!("round {round}: {e}\n{obj_text}\n--- mtl\n{mtl_text}")
            }
            Err(e) => {
                rejected += 1;
                let msg = e.to_string();
                assert!(
                    e.line().is_some() && msg.starts_with(&format!("{name}:")),
                    "round {round}: {msg}"
                );
            }
        }
    }
    eprintln!("{accepted} corrupted files accepted, {rejected} rejected");
    assert!(accepted > 100 && rejected > 1000);
}
