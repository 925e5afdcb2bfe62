//! Building small scenes in code: a [`SceneBuilder`] over [`Scene`], and render settings for
//! fixed-sample-count test renders.

use candela_core::accel::KdParams;
use candela_core::driver::RenderSettings;
use candela_core::scene::{Camera, Material, PreparedScene, Scene, Triangle};
use candela_core::Vec3;

use crate::meshes::Mesh;

/// Accumulates triangles and materials; triangle indices are handed out in insertion order.
#[derive(Clone, Debug, Default)]
pub struct SceneBuilder {
    scene: Scene,
}

impl SceneBuilder {
    /// An empty scene with the default camera.
    pub fn new() -> SceneBuilder {
        SceneBuilder::default()
    }

    /// Adds a material and returns its index.
    pub fn material(&mut self, m: Material) -> u32 {
        self.scene.materials.push(m);
        self.scene.materials.len() as u32 - 1
    }

    /// Adds triangle `(a, b, c)` (counter-clockwise = front) and returns its index.
    pub fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, material: u32) -> u32 {
        let base = self.scene.positions.len() as u32;
        self.scene.positions.extend([a, b, c]);
        self.scene
            .triangles
            .push(Triangle::flat([base, base + 1, base + 2], material));
        self.scene.triangles.len() as u32 - 1
    }

    /// Adds the quad `(a, b, c, d)` as triangles `(a, b, c)` and `(a, c, d)` sharing vertices;
    /// returns the first triangle's index.
    pub fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, material: u32) -> u32 {
        let m = Mesh {
            positions: vec![a, b, c, d],
            tris: vec![[0, 1, 2], [0, 2, 3]],
        };
        self.mesh(&m, material)
    }

    /// Adds an indexed mesh (vertices shared as given) and returns its first triangle's index.
    pub fn mesh(&mut self, mesh: &Mesh, material: u32) -> u32 {
        let base = self.scene.positions.len() as u32;
        let first = self.scene.triangles.len() as u32;
        self.scene.positions.extend_from_slice(&mesh.positions);
        for t in &mesh.tris {
            self.scene
                .triangles
                .push(Triangle::flat(t.map(|v| v + base), material));
        }
        first
    }

    /// Triangles so far.
    pub fn triangle_count(&self) -> u32 {
        self.scene.triangles.len() as u32
    }

    /// Sets a pinhole camera.
    pub fn camera(&mut self, eye: Vec3, look_at: Vec3, up: Vec3, vfov_deg: f32) -> &mut Self {
        self.scene.camera = Camera {
            eye,
            look_at,
            up,
            vfov_deg,
            ..Camera::default()
        };
        self
    }

    /// The scene as built.
    pub fn scene(&self) -> Scene {
        self.scene.clone()
    }

    /// Validates, builds the kd-tree (default parameters) and packs the scene; panics with the
    /// validation error if the scene is rejected.
    pub fn prepare(&self) -> PreparedScene {
        PreparedScene::new(&self.scene, &KdParams::default())
            .unwrap_or_else(|e| panic!("scene rejected: {e}"))
    }
}

/// Settings for a non-adaptive test render: exactly `spp` samples in every pixel.
pub fn fixed_spp(width: u32, height: u32, spp: u32, seed: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        seed,
        min_spp: spp,
        max_spp: spp,
        error: 0.0,
        ..RenderSettings::default()
    }
}

/// A closed room 2 units across (walls of material `wall`) with a red Lambert sphere, lit by a
/// downward-facing ceiling quad of radiance `emission`; the camera stands near the front wall
/// and looks at `look_at` with a vertical field of view of `vfov_deg`.
pub fn lit_room(wall: Material, emission: f32, look_at: Vec3, vfov_deg: f32) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let wall = b.material(wall);
    let red = b.material(Material::lambert(Vec3::new(0.7, 0.2, 0.2)));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(emission)));
    b.mesh(
        &Mesh::cube(Vec3::splat(-1.0), Vec3::splat(1.0)).flipped(),
        wall,
    );
    b.mesh(
        &Mesh::icosphere(2).transformed(0.4, Vec3::new(0.3, -0.6, 0.1)),
        red,
    );
    let l = |x: f32, z: f32| Vec3::new(x, 0.999, z);
    // Counter-clockwise seen from below: the light faces down into the room.
    b.quad(
        l(-0.3, -0.3),
        l(0.3, -0.3),
        l(0.3, 0.3),
        l(-0.3, 0.3),
        light,
    );
    b.camera(Vec3::new(0.1, 0.2, 0.95), look_at, Vec3::Y, vfov_deg);
    b.prepare()
}

/// The furnace: an inward-facing icosphere of Lambert albedo `rho` emitting `le` (facing in),
/// seen from near its centre, and the radiance `L_e·(1 − ρ^D)/(1 − ρ)` it has everywhere for
/// maximum depth `max_depth` (`L_e·D` for ρ = 1).
pub fn furnace(rho: f32, le: f32, max_depth: u32) -> (PreparedScene, f64) {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::lambert(Vec3::splat(rho)).with_emission(Vec3::splat(le)));
    b.mesh(&Mesh::icosphere(2).flipped(), m);
    b.camera(
        Vec3::new(0.05, -0.1, 0.02),
        Vec3::new(0.7, 0.2, -0.3),
        Vec3::Y,
        70.0,
    );
    let want = if rho == 1.0 {
        le as f64 * max_depth as f64
    } else {
        le as f64 * (1.0 - (rho as f64).powi(max_depth as i32)) / (1.0 - rho as f64)
    };
    (b.prepare(), want)
}
