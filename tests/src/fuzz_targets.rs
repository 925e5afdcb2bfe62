//! The bodies of the two cargo-fuzz targets in `fuzz/`, kept here so the regression tests
//! (`tests/fuzz_regressions.rs`) replay crash inputs and the committed corpus without the
//! fuzzer:
//!
//! * [`exercise_obj`] (`obj_loader`): the OBJ + MTL loader on arbitrary text;
//! * [`exercise_scene`] (`scene_prepare`): a [`Scene`] decoded from arbitrary bytes through
//!   validation, the kd-tree and a tiny render.
//!
//! The decoder is total: every byte string gives a scene (missing bytes read as zero). Numbers
//! are drawn from a mix of small grid values, raw f32 bit patterns and special values (NaN,
//! ±inf, ±0, denormals, huge), and indices may point one or two past the end, so validation
//! sees every kind of bad input.

use candela_core::accel::KdParams;
use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, RenderSettings, SilentHost};
use candela_core::geometry::{Hit, Ray};
use candela_core::scene::{Camera, Material, PreparedScene, Scene, Triangle, NO_NORMAL};
use candela_core::Vec3;

/// Reads bytes front to back; past the end every read is zero.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// A number: a tag byte picks the kind.
    fn f32(&mut self) -> f32 {
        match self.u8() % 8 {
            0..=3 => (self.u8() as i8) as f32 * 0.125,
            4 => f32::from_bits(self.u32()),
            5 => [
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                -0.0,
                f32::MIN_POSITIVE,
                1e-40,
                f32::MAX,
                1e30,
            ][(self.u8() % 8) as usize],
            6 => (self.u8() as i8) as f32 * 1e5,
            _ => (self.u8() as i8) as f32 * 1e-5,
        }
    }
    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32())
    }
    fn exhausted(&self) -> bool {
        self.pos >= self.data.len()
    }
}

/// The scene `data` decodes to (at most 31 vertices, 47 triangles).
pub fn scene_from_bytes(data: &[u8]) -> Scene {
    let mut r = Reader { data, pos: 0 };
    let (np, nn, nm, nt) = (r.u8() % 32, r.u8() % 8, r.u8() % 5, r.u8() % 48);
    let positions = (0..np).map(|_| r.vec3()).collect();
    let normals = (0..nn).map(|_| r.vec3()).collect();
    let materials = (0..nm)
        .map(|_| Material {
            kind: (r.u8() % 6) as u32,
            alpha: r.f32(),
            ior: r.f32(),
            _pad: 0,
            albedo: [r.f32(), r.f32(), r.f32(), 0.0],
            emission: [r.f32(), r.f32(), r.f32(), 0.0],
        })
        .collect();
    let idx = |r: &mut Reader, n: u8| (r.u8() % (n + 2)) as u32;
    let triangles = (0..nt)
        .map(|_| Triangle {
            vertices: [idx(&mut r, np), idx(&mut r, np), idx(&mut r, np)],
            normals: if r.u8().is_multiple_of(2) {
                [NO_NORMAL; 3]
            } else {
                [idx(&mut r, nn), idx(&mut r, nn), idx(&mut r, nn)]
            },
            material: idx(&mut r, nm),
        })
        .collect();
    let mut camera = Camera::default();
    if !r.exhausted() {
        camera = Camera {
            eye: r.vec3(),
            look_at: r.vec3(),
            up: r.vec3(),
            vfov_deg: r.f32() * 100.0,
            aperture_radius: r.f32(),
            focus_distance: r.f32(),
            shutter: [r.f32(), r.f32()],
            motion: if r.u8().is_multiple_of(4) {
                Some((r.vec3(), r.vec3()))
            } else {
                None
            },
        };
    }
    Scene {
        positions,
        normals,
        triangles,
        materials,
        camera,
    }
}

/// Splits `data` at its first NUL byte into OBJ text and MTL library (no NUL: no library; invalid
/// UTF-8 passed on lossily) and loads it; the loader must return `Ok` or a `LoadError`, never
/// panic, and an `Ok` scene must be accepted or rejected cleanly by `PreparedScene::new`.
pub fn exercise_obj(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let (obj, mtl) = match text.split_once('\0') {
        Some((o, m)) => (o, Some(m)),
        None => (&*text, None),
    };
    if let Ok(loaded) = candela_io::load_obj_from_memory("fuzz.obj", obj, mtl) {
        let _ = PreparedScene::new(&loaded.scene, &KdParams::default());
    }
}

/// Decodes `data`, validates and prepares the scene; when that succeeds, traces rays from the
/// rest of the bytes through both traversals (which must agree) and renders 4×4 pixels at 1 spp
/// (which must be finite). Panics on any violated property.
pub fn exercise_scene(data: &[u8]) {
    let scene = scene_from_bytes(data);
    let Ok(prepared) = PreparedScene::new(&scene, &KdParams::default()) else {
        return;
    };
    let mut r = Reader {
        data,
        pos: data.len().saturating_sub(64),
    };
    for _ in 0..4 {
        let ray = Ray::new(r.vec3(), r.vec3(), 0.0, f32::INFINITY);
        let a = prepared.tree.intersect(&prepared.tris, &ray);
        let b = prepared.tree.intersect_restart(&prepared.tris, &ray);
        assert_eq!(
            a.is_hit(),
            b.is_hit(),
            "stack and restart traversal disagree on {ray:?}"
        );
        if a.is_hit() {
            assert!(a.t.is_finite() && a.t > 0.0, "bad hit {a:?} for {ray:?}");
            assert!((a.triangle as usize) < prepared.tris.len());
            assert_eq!(a.t, b.t, "stack and restart traversal disagree on {ray:?}");
        }
        let occluded = prepared.tree.occluded(&prepared.tris, &ray);
        assert_eq!(
            occluded,
            a.is_hit(),
            "occlusion disagrees with the closest hit on {ray:?}"
        );
        if !ray.is_valid() {
            assert_eq!(a, Hit::MISS, "invalid ray {ray:?} hit");
        }
    }
    let mut device = candela_cpu::CpuDevice::new(1);
    device.load_scene(&prepared).expect("load_scene");
    let settings = RenderSettings {
        width: 4,
        height: 4,
        min_spp: 1,
        max_spp: 1,
        max_depth: 6,
        traversal: if data.len().is_multiple_of(2) {
            TraversalMode::Merged
        } else {
            TraversalMode::Split
        },
        ..RenderSettings::default()
    };
    let (img, _) =
        driver::render(&mut device, &prepared, &settings, &mut SilentHost).expect("render");
    assert!(
        img.pixels
            .iter()
            .flatten()
            .all(|c| c.is_finite() && *c >= 0.0),
        "non-finite or negative pixel"
    );
}
