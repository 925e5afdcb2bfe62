//! The loader on the shared scenes: triangle numbering against the files' own face lines and
//! against Embree's hit files, shading normals, materials, counts and load times.

mod common;

use std::path::Path;
use std::time::Instant;

use candela_core::scene::{MaterialKind, Scene, NO_NORMAL};
use candela_core::Vec3;
use candela_io::{builtin_scene, load_obj, Loaded};

/// A deliberately naive OBJ reader for the (clean) shared files: positions, normals, and each
/// fan triangle as ((v0, v1, v2), Option<(n0, n1, n2)>, source line), all 0-based, file order.
struct Naive {
    v: Vec<Vec3>,
    vn: Vec<Vec3>,
    tris: Vec<([usize; 3], Option<[usize; 3]>, usize)>,
}

fn naive(path: &Path) -> Naive {
    let text = std::fs::read_to_string(path).unwrap();
    let mut n = Naive {
        v: vec![],
        vn: vec![],
        tris: vec![],
    };
    for (i, line) in text.lines().enumerate() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| w[k].parse::<f32>().unwrap();
        match w.first() {
            Some(&"v") => n.v.push(Vec3::new(num(1), num(2), num(3))),
            Some(&"vn") => n.vn.push(Vec3::new(num(1), num(2), num(3))),
            Some(&"f") => {
                let index = |s: &str, len: usize| -> usize {
                    let x: isize = s.parse().unwrap();
                    if x < 0 {
                        (len as isize + x) as usize
                    } else {
                        x as usize - 1
                    }
                };
                let idx: Vec<(usize, Option<usize>)> = w[1..]
                    .iter()
                    .map(|t| {
                        let p: Vec<&str> = t.split('/').collect();
                        let v = index(p[0], n.v.len());
                        let vn = p.get(2).map(|s| index(s, n.vn.len()));
                        (v, vn)
                    })
                    .collect();
                for j in 1..idx.len() - 1 {
                    let c = [idx[0], idx[j], idx[j + 1]];
                    let normals = match (c[0].1, c[1].1, c[2].1) {
                        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                        _ => None,
                    };
                    n.tris.push(([c[0].0, c[1].0, c[2].0], normals, i + 1));
                }
            }
            _ => {}
        }
    }
    n
}

/// Every triangle of `scene` has exactly the positions and normals of the file's triangle with the
/// same number.
fn assert_same_triangles(scene: &Scene, file: &Naive) {
    assert_eq!(scene.triangles.len(), file.tris.len());
    for (i, (t, (v, n, line))) in scene.triangles.iter().zip(&file.tris).enumerate() {
        for (k, (&ours, &theirs)) in t.vertices.iter().zip(v).enumerate() {
            assert_eq!(
                scene.positions[ours as usize], file.v[theirs],
                "triangle {i} (line {line}) vertex {k}"
            );
        }
        match n {
            Some(n) => {
                for (&ours, &theirs) in t.normals.iter().zip(n) {
                    assert_ne!(ours, NO_NORMAL, "triangle {i} (line {line})");
                    assert_eq!(scene.normals[ours as usize], file.vn[theirs]);
                }
            }
            None => assert_eq!(t.normals, [NO_NORMAL; 3], "triangle {i} (line {line})"),
        }
    }
}

fn timed_load(path: &Path) -> Loaded {
    let t = Instant::now();
    let loaded = load_obj(path).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "{}: {} triangles in {:.3} s",
        path.display(),
        loaded.scene.triangles.len(),
        t.elapsed().as_secs_f64()
    );
    loaded
}

#[test]
fn cornell_teapot_numbering_matches_the_file() {
    let Some(shared) = common::shared() else {
        return;
    };
    let path = shared.join("scenes/cornell-teapot/cornell-teapot.obj");
    let loaded = timed_load(&path);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let file = naive(&path);
    assert_eq!(loaded.scene.triangles.len(), 16_268);
    assert_same_triangles(&loaded.scene, &file);
    // The first triangle is the floor's `f 1 2 3`-style face (line 16383), the last the teapot's.
    assert_eq!(file.tris[0].2, 16383);
    assert_eq!(loaded.scene.materials.len(), 7);

    // camera.json: the file's square size.
    assert_eq!((loaded.width, loaded.height), (Some(512), Some(512)));
    assert_eq!(loaded.scene.camera.eye, Vec3::new(0.0, 1.0, 3.9));
    assert_eq!(loaded.scene.camera.vfov_deg, 39.3077);
}

#[test]
fn builtin_scene_is_the_shared_cornell_teapot() {
    let b = builtin_scene();
    assert_eq!((b.width, b.height), (Some(512), Some(384)));
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    let s = &b.scene;
    assert_eq!(s.triangles.len(), 16_268);
    assert_eq!(s.camera.eye, Vec3::new(0.0, 1.0, 3.9));
    assert_eq!(s.camera.look_at, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(s.camera.up, Vec3::Y);
    assert_eq!(s.camera.vfov_deg, 39.3077);
    assert_eq!(s.camera.aperture_radius, 0.0);
    // Emitters: the two light triangles (10, 11), facing down, Ke 17 12 4 over Kd 0.78.
    let emissive: Vec<usize> = (0..s.triangles.len())
        .filter(|&i| s.materials[s.triangles[i].material as usize].is_emissive())
        .collect();
    assert_eq!(emissive, [10, 11]);
    let light = s.materials[s.triangles[10].material as usize];
    assert_eq!(light.emission(), Vec3::new(17.0, 12.0, 4.0));
    assert_eq!(light.albedo(), Vec3::splat(0.78));
    for i in emissive {
        let [a, b, c] = s.triangle_positions(i);
        assert!((b - a).cross(c - a).y < 0.0, "the light faces down");
    }
    // Box flat, teapot smooth.
    assert!(s.triangles[..12]
        .iter()
        .all(|t| t.normals == [NO_NORMAL; 3]));
    assert!(s.triangles[12..].iter().all(|t| t.normals[0] != NO_NORMAL));
    assert!(s
        .materials
        .iter()
        .all(|m| m.kind() == MaterialKind::Lambert));
    let f = s.features();
    assert!(f.area_lights && f.shading_normals && !f.glass && !f.glossy && !f.mirror);
    candela_core::scene::validate::validate(s).unwrap();

    if let Some(shared) = common::shared() {
        let file = naive(&shared.join("scenes/cornell-teapot/cornell-teapot.obj"));
        assert_same_triangles(s, &file);
    }
}

/// Embree's closest hits on the shared ray sets land on our triangle of the same number:
/// (1 − u − v)·v0 + u·v1 + v·v2 is the ray's hit point.
#[test]
fn embree_hits_use_our_numbering() {
    let Some(shared) = common::shared() else {
        return;
    };
    let scene = builtin_scene().scene;
    let f32s = |p: &Path| -> Vec<f32> {
        std::fs::read(p)
            .unwrap()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    };
    for kind in ["primary", "bounce", "shadow"] {
        let dir = shared.join("references/cornell-teapot/rays");
        let rays = f32s(&dir.join(format!("{kind}.rays.bin")));
        let hits = f32s(&dir.join(format!("{kind}.hits.bin")));
        assert_eq!(rays.len() / 8, hits.len() / 4);
        let (mut checked, mut worst) = (0usize, 0f32);
        for (ray, hit) in rays.chunks_exact(8).zip(hits.chunks_exact(4)) {
            let tri = hit[1].to_bits();
            if tri == u32::MAX {
                continue;
            }
            let (t, u, v) = (hit[0], hit[2], hit[3]);
            let [a, b, c] = scene.triangle_positions(tri as usize);
            let on_triangle = a * (1.0 - u - v) + b * u + c * v;
            let on_ray = Vec3::new(ray[0], ray[1], ray[2]) + Vec3::new(ray[3], ray[4], ray[5]) * t;
            worst = worst.max((on_triangle - on_ray).length());
            checked += 1;
        }
        eprintln!("{kind}: {checked} hits, worst distance {worst:e}");
        assert!(checked > 500, "{kind}");
        assert!(worst < 1e-4, "{kind}: hit points off by {worst}");
    }
}

#[test]
fn cornell_materials_has_every_material_kind() {
    let Some(shared) = common::shared() else {
        return;
    };
    let path = shared.join("scenes/cornell-materials/cornell-materials.obj");
    let loaded = timed_load(&path);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let s = &loaded.scene;
    assert_eq!(s.triangles.len(), 36_772);
    assert_same_triangles(s, &naive(&path));
    let mut per_kind = std::collections::BTreeMap::new();
    for t in &s.triangles {
        *per_kind
            .entry(format!("{:?}", s.materials[t.material as usize].kind()))
            .or_insert(0) += 1;
    }
    let expect: Vec<(String, i32)> = [
        ("Conductor", 16_256),
        ("Glass", 20_480),
        ("Lambert", 12),
        ("Mirror", 12),
        ("RoughGlass", 12),
    ]
    .iter()
    .map(|(k, n)| (k.to_string(), *n))
    .collect();
    assert_eq!(per_kind.into_iter().collect::<Vec<_>>(), expect);
    assert_eq!((loaded.width, loaded.height), (Some(512), Some(384)));
    let f = s.features();
    assert!(f.glass && f.glossy && f.mirror && f.area_lights && f.shading_normals);
    candela_core::scene::validate::validate(s).unwrap();
}

#[test]
fn conference_loads_quickly_with_its_degenerate_triangles() {
    let Some(shared) = common::shared() else {
        return;
    };
    let path = shared.join("scenes/conference/conference.obj");
    let t = Instant::now();
    let loaded = timed_load(&path);
    let seconds = t.elapsed().as_secs_f64();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let s = &loaded.scene;
    assert_eq!(s.triangles.len(), 331_191);
    let degenerate = (0..s.triangles.len())
        .filter(|&i| {
            let [a, b, c] = s.triangle_positions(i);
            (b - a).cross(c - a) == Vec3::ZERO
        })
        .count();
    assert!(degenerate >= 53_627, "{degenerate}");
    let lights = s
        .triangles
        .iter()
        .filter(|t| s.materials[t.material as usize].is_emissive())
        .count();
    assert_eq!(lights, 12);
    assert_eq!((loaded.width, loaded.height), (Some(1024), Some(768)));
    candela_core::scene::validate::validate(s).unwrap();
    // Generous: the test profile is optimised; this catches an accidental quadratic.
    assert!(seconds < 10.0, "{seconds} s");
}

#[test]
fn other_shared_scenes_load() {
    let Some(shared) = common::shared() else {
        return;
    };
    for (scene, triangles) in [
        ("cornell-box/CornellBox-Original.obj", 36),
        ("teapot/teapot.obj", 16_256),
        ("bunny/bunny.obj", 69_451),
    ] {
        let path = shared.join("scenes").join(scene);
        let loaded = timed_load(&path);
        assert!(loaded.warnings.is_empty(), "{scene}: {:?}", loaded.warnings);
        assert_eq!(loaded.scene.triangles.len(), triangles, "{scene}");
        assert_same_triangles(&loaded.scene, &naive(&path));
        candela_core::scene::validate::validate(&loaded.scene).unwrap();
    }
}
