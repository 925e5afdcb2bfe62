//! Image writing and reading: EXR and PNG round trips, atomic replacement, the Mitsuba
//! references, box downsampling.

mod common;

use candela_io::{downsample_box, read_exr, write_image, ImageError};
use common::Scratch;

fn test_image(w: u32, h: u32) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            [
                x / w as f32,
                y / h as f32,
                (x * 0.37 + y * 1.3).sin().abs() * 4.0,
            ]
        })
        .collect()
}

#[test]
fn exr_round_trip_is_exact() {
    let dir = Scratch::new("exr");
    let mut img = test_image(37, 21);
    img[5] = [1e-30, 65504.0 * 3.0, -2.5]; // floats beyond half range survive
    let path = dir.path("a.exr");
    write_image(&path, 37, 21, &img).unwrap();
    let (w, h, back) = read_exr(&path).unwrap();
    assert_eq!((w, h), (37, 21));
    assert_eq!(back, img);
    // Upper-case extensions work too.
    write_image(&dir.path("b.EXR"), 37, 21, &img).unwrap();
    assert_eq!(read_exr(&dir.path("b.EXR")).unwrap().2, img);
}

#[test]
fn png_is_clamped_srgb() {
    let dir = Scratch::new("png");
    let img = vec![
        [0.0, 0.18, 1.0],
        [2.0, -1.0, 0.5],
        [f32::NAN, f32::INFINITY, 0.001],
        [0.0031308, 0.04, 0.9],
    ];
    let path = dir.path("a.png");
    write_image(&path, 2, 2, &img).unwrap();
    let png = image::open(&path).unwrap();
    assert_eq!(png.color(), image::ColorType::Rgb8);
    let px: Vec<[u8; 3]> = png.to_rgb8().pixels().map(|p| p.0).collect();
    let srgb = |c: f32| -> u8 {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    assert_eq!(px[0], [0, 118, 255]);
    assert_eq!(px[1], [255, 0, 188]);
    assert_eq!(px[2], [0, 255, 3], "NaN is 0, +inf clamps to 255");
    assert_eq!(px[3], [srgb(0.0031308), srgb(0.04), srgb(0.9)]);
}

#[test]
fn writes_are_atomic_and_leave_no_temporary_files() {
    let dir = Scratch::new("atomic");
    let img = test_image(8, 4);
    for name in ["a.png", "a.exr"] {
        let path = dir.path(name);
        write_image(&path, 8, 4, &img).unwrap();
        // Overwrite in place with another image.
        write_image(&path, 4, 8, &test_image(4, 8)).unwrap();
    }
    assert_eq!(dir.files(), ["a.exr", "a.png"]);
    assert_eq!(read_exr(&dir.path("a.exr")).unwrap().0, 4);

    // Failures create nothing and leave the old file alone.
    let before = std::fs::read(dir.path("a.png")).unwrap();
    let e = write_image(&dir.path("a.png"), 8, 5, &img).unwrap_err();
    assert!(matches!(e, ImageError::BadSize { .. }), "{e}");
    assert!(e.to_string().contains("a.png"), "{e}");
    let e = write_image(&dir.path("a.png"), 0, 0, &[]).unwrap_err();
    assert!(matches!(e, ImageError::BadSize { .. }), "{e}");
    let e = write_image(&dir.path("a.jpg"), 8, 4, &img).unwrap_err();
    assert!(matches!(e, ImageError::UnsupportedFormat { .. }), "{e}");
    assert!(e.to_string().contains("a.jpg"), "{e}");
    let e = write_image(&dir.path("no/such/dir/a.png"), 8, 4, &img).unwrap_err();
    assert!(matches!(e, ImageError::Io { .. }), "{e}");
    assert_eq!(std::fs::read(dir.path("a.png")).unwrap(), before);
    // A folder in the way of the rename: the write fails, its temporary file is removed.
    std::fs::create_dir(dir.path("d.png")).unwrap();
    std::fs::write(dir.path("d.png/x"), b"x").unwrap();
    assert!(write_image(&dir.path("d.png"), 8, 4, &img).is_err());
    assert_eq!(dir.files(), ["a.exr", "a.png", "d.png"]);
}

#[test]
fn reading_bad_exr_files_is_an_error() {
    let dir = Scratch::new("bad-exr");
    let e = read_exr(&dir.path("missing.exr")).unwrap_err();
    assert!(e.to_string().contains("missing.exr"), "{e}");
    dir.write("junk.exr", b"v/\x31\x01 not an exr file at all");
    let e = read_exr(&dir.path("junk.exr")).unwrap_err();
    assert!(matches!(e, ImageError::Codec { .. }), "{e}");
    // A truncated real file.
    write_image(&dir.path("t.exr"), 64, 64, &test_image(64, 64)).unwrap();
    let bytes = std::fs::read(dir.path("t.exr")).unwrap();
    for cut in [10, 100, bytes.len() / 2, bytes.len() - 1] {
        dir.write("cut.exr", &bytes[..cut]);
        assert!(read_exr(&dir.path("cut.exr")).is_err(), "cut at {cut}");
    }
}

#[test]
fn reads_the_mitsuba_references() {
    let Some(shared) = common::shared() else {
        return;
    };
    let dir = shared.join("references/cornell-teapot/512x384");
    let (w, h, px) = read_exr(&dir.join("reference.exr")).unwrap();
    assert_eq!((w, h), (512, 384));
    let mean = |px: &[[f32; 3]]| -> [f64; 3] {
        let mut m = [0f64; 3];
        for p in px {
            for c in 0..3 {
                m[c] += f64::from(p[c]) / px.len() as f64;
            }
        }
        m
    };
    // reference.json: "mean_rgb": [0.16310203, 0.10341482, 0.02967793]
    let m = mean(&px);
    for (got, want) in m.iter().zip([0.163_102_03, 0.103_414_82, 0.029_677_93]) {
        assert!((got - want).abs() < 1e-6, "{m:?}");
    }
    // Box downsampling keeps the mean and gives the 256x192 and 128x96 references.
    for n in [2, 4] {
        let (dw, dh, d) = downsample_box(w, h, &px, n);
        assert_eq!((dw, dh), (512 / n, 384 / n));
        let md = mean(&d);
        for c in 0..3 {
            assert!((md[c] - m[c]).abs() < 1e-6);
        }
    }
    for scene in ["conference", "cornell-materials"] {
        let path = shared.join(format!("references/{scene}/512x384/reference.exr"));
        assert_eq!(read_exr(&path).unwrap().0, 512, "{scene}");
    }
}
