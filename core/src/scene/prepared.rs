//! The validated, packed scene a device uploads: flat `Pod` arrays plus the kd-tree and the
//! emitter table.

use alloc::vec::Vec;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::{
    validate, Camera, Features, LightTable, Material, Scene, SceneError, SceneReport, NO_NORMAL,
};
use crate::accel::{KdParams, KdTree};
use crate::geometry::TriVerts;
use crate::math::Aabb;
use crate::parallel::{Join, Serial};

/// Shading normals of one triangle (48 bytes); `n0[3]` is 1 when the triangle has them.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TriNormals {
    /// Normal at vertex 0 (w: 1 = valid).
    pub n0: [f32; 4],
    /// Normal at vertex 1.
    pub n1: [f32; 4],
    /// Normal at vertex 2.
    pub n2: [f32; 4],
}

/// The local geometry at a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Hit position, from the barycentrics.
    pub p: Vec3,
    /// Bound on the rounding error of each coordinate of `p`
    /// ([`crate::geometry::point_error_bound`]): how far a spawned ray's origin moves
    /// ([`crate::geometry::offset_ray_origin_bounded`]).
    pub p_err: f32,
    /// Unit geometric normal (front = counter-clockwise).
    pub ng: Vec3,
    /// Unit shading normal (interpolated `vn`, or `ng`).
    pub ns: Vec3,
    /// Material index.
    pub material: u32,
}

/// A scene ready for rendering.
#[derive(Clone, Debug)]
pub struct PreparedScene {
    /// Triangle vertices, in scene order.
    pub tris: Vec<TriVerts>,
    /// Material of each triangle.
    pub tri_material: Vec<u32>,
    /// Shading normals of each triangle; empty when no triangle has any.
    pub tri_normals: Vec<TriNormals>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Emitter distribution.
    pub lights: LightTable,
    /// The kd-tree.
    pub tree: KdTree,
    /// Camera.
    pub camera: Camera,
    /// What the scene needs.
    pub features: Features,
    /// Scene bounds (finite triangles).
    pub bounds: Aabb,
    /// Validation findings.
    pub report: SceneReport,
}

impl PreparedScene {
    /// Validates `scene`, builds the kd-tree and packs everything.
    pub fn new(scene: &Scene, kd: &KdParams) -> Result<PreparedScene, SceneError> {
        PreparedScene::new_with(scene, kd, &Serial)
    }

    /// [`PreparedScene::new`] with the kd-tree's upper subtrees built in parallel through
    /// `join` ([`KdTree::build_with`]: the same tree, node for node).
    pub fn new_with(
        scene: &Scene,
        kd: &KdParams,
        join: &dyn Join,
    ) -> Result<PreparedScene, SceneError> {
        let report = validate::validate(scene)?;
        let n = scene.triangles.len();
        let mut tris = Vec::with_capacity(n);
        let mut tri_material = Vec::with_capacity(n);
        let mut bounds = Aabb::EMPTY;
        for (i, t) in scene.triangles.iter().enumerate() {
            let [a, b, c] = scene.triangle_positions(i);
            for p in [a, b, c] {
                bounds.grow(p);
            }
            tris.push(TriVerts::new(a, b, c));
            tri_material.push(t.material);
        }
        let features = scene.features();
        let mut tri_normals = Vec::new();
        if features.shading_normals {
            tri_normals.reserve(n);
            for t in &scene.triangles {
                let ns = t.normals.map(|k| {
                    if k == NO_NORMAL {
                        Vec3::ZERO
                    } else {
                        scene.normals[k as usize].normalize_or_zero()
                    }
                });
                let valid = ns.iter().all(|v| v.length_squared() > 0.0);
                let w = if valid { 1.0 } else { 0.0 };
                tri_normals.push(TriNormals {
                    n0: ns[0].extend(w).to_array(),
                    n1: ns[1].extend(0.0).to_array(),
                    n2: ns[2].extend(0.0).to_array(),
                });
            }
        }
        let lights = LightTable::build(&tris, &tri_material, &scene.materials);
        let tree = KdTree::build_with(&tris, kd, join);
        Ok(PreparedScene {
            tris,
            tri_material,
            tri_normals,
            materials: scene.materials.clone(),
            lights,
            tree,
            camera: scene.camera,
            features,
            bounds,
            report,
        })
    }

    /// Geometry at barycentrics `(u, v)` of triangle `tri`.
    #[inline]
    pub fn surface(&self, tri: u32, u: f32, v: f32) -> SurfacePoint {
        let t = &self.tris[tri as usize];
        let [a, b, c] = t.points();
        let w = 1.0 - u - v;
        let (p, p_err) = t.point_with_error(u, v);
        let ng = (b - a).cross(c - a).normalize_or(Vec3::Z);
        let mut ns = ng;
        if let Some(tn) = self.tri_normals.get(tri as usize) {
            if tn.n0[3] > 0.0 {
                let f = |x: [f32; 4]| Vec3::new(x[0], x[1], x[2]);
                let s = f(tn.n0) * w + f(tn.n1) * u + f(tn.n2) * v;
                ns = s.normalize_or(ng);
            }
        }
        SurfacePoint {
            p,
            p_err,
            ng,
            ns,
            material: self.tri_material[tri as usize],
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }
}
