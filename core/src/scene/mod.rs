//! The scene a host (or the OBJ loader) hands to Candela, its validation, and the packed form a
//! device uploads.
//!
//! A [`Scene`] is an indexed triangle soup with per-triangle materials, optional shading normals,
//! and a camera. [`PreparedScene::new`] validates it, builds the kd-tree and the emitter
//! distribution, and packs everything into flat `Pod` arrays.

pub mod camera;
pub mod features;
pub mod lights;
pub mod material;
pub mod prepared;
pub mod validate;

use alloc::vec::Vec;
use glam::Vec3;

pub use camera::{Camera, CameraFrame};
pub use features::Features;
pub use lights::{LightSample, LightTable};
pub use material::{Material, MaterialKind};
pub use prepared::PreparedScene;
pub use prepared::{SurfacePoint, TriNormals};
pub use validate::{SceneError, SceneReport};

/// "No shading normal" marker in [`Triangle::normals`].
pub const NO_NORMAL: u32 = u32::MAX;

/// One triangle: three vertex indices, optional shading-normal indices and a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Indices into [`Scene::positions`], counter-clockwise = front.
    pub vertices: [u32; 3],
    /// Indices into [`Scene::normals`], or `[NO_NORMAL; 3]` for flat shading.
    pub normals: [u32; 3],
    /// Index into [`Scene::materials`].
    pub material: u32,
}

impl Triangle {
    /// A flat-shaded triangle.
    pub fn flat(vertices: [u32; 3], material: u32) -> Triangle {
        Triangle {
            vertices,
            normals: [NO_NORMAL; 3],
            material,
        }
    }
}

/// A scene as a host describes it. Triangle order is significant: it is the numbering of
/// `candela trace` hits (OBJ file order after fan triangulation when loaded from OBJ).
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Shading normals (need not be unit length; zero-length ones are rejected).
    pub normals: Vec<Vec3>,
    /// Triangles.
    pub triangles: Vec<Triangle>,
    /// Materials, referenced by [`Triangle::material`].
    pub materials: Vec<Material>,
    /// The camera.
    pub camera: Camera,
}

impl Scene {
    /// Triangle `i`'s three vertex positions.
    pub fn triangle_positions(&self, i: usize) -> [Vec3; 3] {
        let t = &self.triangles[i];
        t.vertices.map(|v| self.positions[v as usize])
    }

    /// What this scene needs from a renderer (glass? glossy? lights? depth of field? motion?).
    pub fn features(&self) -> Features {
        Features::of(self)
    }
}
