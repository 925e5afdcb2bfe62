//! The OBJ loader on small hand-made inputs: numbering and fan order with interleaved material
//! groups, shading normals, material assignment and its warnings.

mod common;

use candela_core::scene::{Material, MaterialKind, Scene, NO_NORMAL};
use candela_core::Vec3;
use candela_io::{load_obj, load_obj_from_memory};
use common::Scratch;

const MTL: &str = "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\nnewmtl blue\nKd 0 0 1\n";

/// Four squares' worth of vertices, then faces in groups that switch material back and forth,
/// with `g` lines in between, quads and a pentagon.
const INTERLEAVED: &str = "mtllib m.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0.5 1.5 0
usemtl red
f 1 2 3
usemtl green
f 1 3 4
usemtl red
f 2 3 4
g second
usemtl blue
f 1 2 3 4
usemtl green
g third
f 1 2 3 5 4
usemtl red
f 4 3 2
";

fn colour(scene: &Scene, triangle: usize) -> Vec3 {
    scene.materials[scene.triangles[triangle].material as usize].albedo()
}

fn vertices(scene: &Scene, triangle: usize) -> [Vec3; 3] {
    scene.triangle_positions(triangle)
}

const RED: Vec3 = Vec3::new(1.0, 0.0, 0.0);
const GREEN: Vec3 = Vec3::new(0.0, 1.0, 0.0);
const BLUE: Vec3 = Vec3::new(0.0, 0.0, 1.0);

fn check_interleaved(scene: &Scene) {
    let p = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.5, 1.5, 0.0),
    ];
    // (triangle's OBJ vertices, 1-based; colour), in file order after fanning.
    let expect = [
        ([1, 2, 3], RED),
        ([1, 3, 4], GREEN),
        ([2, 3, 4], RED),
        ([1, 2, 3], BLUE),
        ([1, 3, 4], BLUE),
        ([1, 2, 3], GREEN),
        ([1, 3, 5], GREEN),
        ([1, 5, 4], GREEN),
        ([4, 3, 2], RED),
    ];
    assert_eq!(scene.triangles.len(), expect.len());
    for (i, (v, c)) in expect.iter().enumerate() {
        assert_eq!(vertices(scene, i), v.map(|k| p[k - 1]), "triangle {i}");
        assert_eq!(colour(scene, i), *c, "triangle {i}");
    }
    // One material per name, in order of first use.
    assert_eq!(scene.materials.len(), 3);
}

#[test]
fn interleaved_material_groups_keep_file_order() {
    let loaded = load_obj_from_memory("i.obj", INTERLEAVED, Some(MTL)).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    check_interleaved(&loaded.scene);

    let dir = Scratch::new("interleaved");
    dir.write("m.mtl", MTL);
    let loaded = load_obj(&dir.write("i.obj", INTERLEAVED)).unwrap();
    check_interleaved(&loaded.scene);
    // No camera.json: a warning, and a camera that sees the scene.
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(loaded.warnings[0].contains("camera.json"));
    assert_eq!(loaded.scene.camera.look_at, Vec3::new(0.5, 0.75, 0.0));
    assert_eq!((loaded.width, loaded.height), (None, None));
}

/// What tobj itself does with interleaved `usemtl` groups when it resolves the materials (we
/// assign materials from our own pass, but this pins down the behaviour we rely on: models come
/// back in file order, one per run of faces, never merged per material).
#[test]
fn tobj_models_come_back_in_file_order() {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, materials) = tobj::load_obj_buf(&mut INTERLEAVED.as_bytes(), &options, |_| {
        tobj::load_mtl_buf(&mut MTL.as_bytes())
    })
    .unwrap();
    let materials = materials.unwrap();
    let runs: Vec<(String, &str, usize)> = models
        .iter()
        .filter(|m| !m.mesh.indices.is_empty())
        .map(|m| {
            let faces = if m.mesh.face_arities.is_empty() {
                m.mesh.indices.len() / 3
            } else {
                m.mesh.face_arities.len()
            };
            (
                m.name.clone(),
                materials[m.mesh.material_id.unwrap()].name.as_str(),
                faces,
            )
        })
        .collect();
    let expect = [
        ("unnamed_object", "red", 1),
        ("unnamed_object", "green", 1),
        ("unnamed_object", "red", 1),
        ("second", "blue", 1),
        ("third", "green", 1),
        ("third", "red", 1),
    ];
    let expect: Vec<(String, &str, usize)> = expect
        .iter()
        .map(|(a, b, c)| (a.to_string(), *b, *c))
        .collect();
    assert_eq!(runs, expect);
}

#[test]
fn shading_normals_follow_vn_and_fall_back_to_flat() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
               vn 0 0 1\nvn 0 0.6 0.8\nvn 0 0 0\nvt 0 0\n\
               f 1 2 3\n\
               f 1//1 2//2 3//1\n\
               f 2/1/2 4/1/1 3/1/2\n\
               f 1//1 2//3 3//1\n\
               f 1//1 2 3\n";
    let loaded = load_obj_from_memory("n.obj", obj, None).unwrap();
    let s = &loaded.scene;
    let normals = |i: usize| -> Option<[Vec3; 3]> {
        let t = s.triangles[i];
        (t.normals[0] != NO_NORMAL).then(|| t.normals.map(|n| s.normals[n as usize]))
    };
    let (z, tilted) = (Vec3::Z, Vec3::new(0.0, 0.6, 0.8));
    // Without vn: flat, even though the file has normals (tobj would invent some).
    assert_eq!(normals(0), None);
    assert_eq!(normals(1), Some([z, tilted, z]));
    assert_eq!(normals(2), Some([tilted, z, tilted]));
    // A zero-length vn: flat, counted.
    assert_eq!(normals(3), None);
    // vn on only some vertices: flat.
    assert_eq!(normals(4), None);
    let w = &loaded.warnings;
    assert!(
        w.iter()
            .any(|w| w.starts_with("n.obj:12: 1 triangle with a zero-length `vn`")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.starts_with("n.obj:13: 1 face with `vn` on only some")),
        "{w:?}"
    );
    candela_core::scene::validate::validate(s).unwrap();
}

#[test]
fn relative_indices_and_w() {
    let obj = "v 0 0 0\nv 2 0 0 2\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -4 2 -1\n";
    let s = load_obj_from_memory("r.obj", obj, None).unwrap().scene;
    assert_eq!(
        s.triangle_positions(0),
        [Vec3::ZERO, Vec3::X, Vec3::Y],
        "w divides"
    );
    assert_eq!(
        s.triangle_positions(1),
        [Vec3::ZERO, Vec3::X, Vec3::splat(5.0)]
    );
}

#[test]
fn missing_library_makes_every_face_grey_with_one_warning() {
    let dir = Scratch::new("no-mtl");
    let loaded = load_obj(&dir.write("i.obj", INTERLEAVED)).unwrap();
    let s = &loaded.scene;
    assert!(s.materials.iter().all(|m| *m == Material::default_grey()));
    assert_eq!(s.triangles.len(), 9);
    let w: Vec<_> = loaded
        .warnings
        .iter()
        .filter(|w| !w.contains("camera.json"))
        .collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("i.obj:1: material library"), "{w:?}");
    assert!(w[0].contains("m.mtl"), "{w:?}");

    // In memory, no library supplied: the same.
    let loaded = load_obj_from_memory("i.obj", INTERLEAVED, None).unwrap();
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(loaded.warnings[0].starts_with("i.obj:1: material library `m.mtl`"));
}

#[test]
fn unknown_material_and_faces_without_one_are_grey() {
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl red\nf 1 2 3\n\
               usemtl violet\nf 1 2 3\n";
    let loaded = load_obj_from_memory("u.obj", obj, Some(MTL)).unwrap();
    let s = &loaded.scene;
    assert_eq!(colour(s, 0), Vec3::splat(0.8));
    assert_eq!(colour(s, 1), RED);
    assert_eq!(colour(s, 2), Vec3::splat(0.8));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].starts_with("u.obj:8: material `violet` is not in"),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn library_from_folder_with_textures_and_camera() {
    let dir = Scratch::new("folder");
    dir.write(
        "m.mtl",
        "newmtl red\nKd 1 0 0\nmap_Kd red.png\nnewmtl lamp\nKd 0 0 0\nKe 5 5 5\n\
         newmtl glass\nillum 7\nNi 1.33\nPr 0.5\n",
    );
    dir.write("red.png", b"not really");
    dir.write(
        "camera.json",
        r#"{"eye": [0, 0, 3], "look_at": [0, 0, 0], "vfov_deg": 30, "width": 64, "height": 48}"#,
    );
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\nusemtl lamp\n\
               f 1 2 3\nusemtl glass\nf 1 2 3\n";
    let loaded = load_obj(&dir.write("s.obj", obj)).unwrap();
    let s = &loaded.scene;
    assert_eq!((loaded.width, loaded.height), (Some(64), Some(48)));
    assert_eq!(s.camera.eye, Vec3::new(0.0, 0.0, 3.0));
    assert_eq!(s.camera.vfov_deg, 30.0);
    assert_eq!(colour(s, 0), RED);
    let lamp = s.materials[s.triangles[1].material as usize];
    assert_eq!(lamp.emission(), Vec3::splat(5.0));
    assert_eq!(lamp.kind(), MaterialKind::Lambert);
    let glass = s.materials[s.triangles[2].material as usize];
    assert_eq!((glass.kind(), glass.ior), (MaterialKind::RoughGlass, 1.33));
    assert!((glass.alpha - 0.25).abs() < 1e-6);
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(loaded.warnings[0].contains("m.mtl:3: `map_Kd` ignored in material `red`"));
    assert!(!loaded.warnings[0].contains("missing"));

    std::fs::remove_file(dir.path("red.png")).unwrap();
    let loaded = load_obj(&dir.path("s.obj")).unwrap();
    assert!(
        loaded.warnings[0].contains("`red.png` is missing"),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn large_polygons_fan_out() {
    let n = 100_000;
    let mut obj = String::new();
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        obj.push_str(&format!("v {} {} 0\n", a.cos(), a.sin()));
    }
    obj.push('f');
    for i in 1..=n {
        obj.push_str(&format!(" {i}"));
    }
    obj.push('\n');
    let s = load_obj_from_memory("big.obj", &obj, None).unwrap().scene;
    assert_eq!(s.triangles.len(), n - 2);
    let last = s.triangles[n - 3].vertices.map(|v| s.positions[v as usize]);
    assert_eq!(last[0], Vec3::new(1.0, 0.0, 0.0));
}

#[test]
fn several_libraries_on_one_line_and_repeated() {
    let dir = Scratch::new("libs");
    dir.write("a.mtl", "newmtl red\nKd 1 0 0\n");
    dir.write("b.mtl", "newmtl blue\nKd 0 0 1\n");
    let obj = "mtllib a.mtl b.mtl\nmtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\
               usemtl blue\nf 1 2 3\nusemtl red\nf 1 2 3\n";
    let loaded = load_obj(&dir.write("s.obj", obj)).unwrap();
    let w: Vec<_> = loaded
        .warnings
        .iter()
        .filter(|w| !w.contains("camera.json"))
        .collect();
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(colour(&loaded.scene, 0), BLUE);
    assert_eq!(colour(&loaded.scene, 1), RED);
}
