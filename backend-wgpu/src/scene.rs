//! The scene on the GPU: triangle vertices, the packed `scene_u` words (kd nodes, leaf
//! triangle lists, triangle materials, emitters) and `scene_f` vec4s (materials, shading
//! normals), described by a [`SceneInfo`] uniform. Three storage bindings in all.
//!
//! The vertex buffer holds every triangle by id (`tri_count` entries, for shading and light
//! sampling), then a copy of the vertices of every leaf reference in leaf order, the triangle id
//! in `p0.w` ([`leaf_vertices`]): traversal reads a leaf's triangles straight from there instead
//! of first loading their ids, one dependent load fewer per triangle test.

use candela_core::geometry::TriVerts;
use candela_core::scene::PreparedScene;
use candela_shaders::SceneInfo;

use crate::error::WgpuError;
use crate::gpu::Gpu;

/// The uploaded scene.
pub struct SceneBuffers {
    /// `array<TriVerts>`: by id, then in leaf order ([`leaf_vertices`]).
    pub tris: wgpu::Buffer,
    /// `array<u32>`.
    pub scene_u: wgpu::Buffer,
    /// `array<vec4<f32>>`.
    pub scene_f: wgpu::Buffer,
    /// The `SceneInfo` uniform.
    pub info_buf: wgpu::Buffer,
    /// Its contents.
    pub info: SceneInfo,
    /// Traversal stack entries the tree needs.
    pub stack: u32,
    /// Feature bits.
    pub features: u32,
}

/// Packs `scene` (see the module docs). Pure: the layout is testable without a GPU.
pub fn pack(scene: &PreparedScene) -> (SceneInfo, Vec<u32>, Vec<[f32; 4]>) {
    let tree = &scene.tree;
    let mut u: Vec<u32> = Vec::with_capacity(
        tree.nodes.len() * 2
            + tree.leaf_tris.len()
            + scene.tris.len()
            + scene.lights.entries.len() * 2,
    );
    for n in &tree.nodes {
        u.push(n.word0);
        u.push(n.word1);
    }
    let leaf_base = u.len() as u32;
    u.extend_from_slice(&tree.leaf_tris);
    let tri_material_base = u.len() as u32;
    u.extend_from_slice(&scene.tri_material);
    let emitter_base = u.len() as u32;
    for e in &scene.lights.entries {
        u.push(e.triangle);
        u.push(e.cdf.to_bits());
    }
    let mut f: Vec<[f32; 4]> =
        Vec::with_capacity(scene.materials.len() * 3 + scene.tri_normals.len() * 3);
    for m in &scene.materials {
        f.push([f32::from_bits(m.kind), m.alpha, m.ior, 0.0]);
        f.push(m.albedo);
        f.push(m.emission);
    }
    let normals_base = if scene.tri_normals.len() == scene.tris.len() && !scene.tris.is_empty() {
        let base = f.len() as u32;
        for n in &scene.tri_normals {
            f.push(n.n0);
            f.push(n.n1);
            f.push(n.n2);
        }
        base
    } else {
        u32::MAX
    };
    let b = tree.bounds;
    let info = SceneInfo {
        bounds_min: [b.min.x, b.min.y, b.min.z, scene.lights.inv_total_power],
        bounds_max: [b.max.x, b.max.y, b.max.z, 0.0],
        node_count: tree.nodes.len() as u32,
        leaf_base,
        leaf_count: tree.leaf_tris.len() as u32,
        tri_material_base,
        emitter_base,
        emitter_count: scene.lights.entries.len() as u32,
        normals_base,
        tri_count: scene.tris.len() as u32,
    };
    (info, u, f)
}

/// The vertex buffer's contents: `scene.tris` by id, then one copy per leaf reference in leaf
/// order with the triangle id's bits in `p0.w` (out-of-range ids are copied as a degenerate
/// triangle with the id kept, so traversal's range check still skips them).
pub fn leaf_vertices(scene: &PreparedScene) -> Vec<TriVerts> {
    let leaf_tris = &scene.tree.leaf_tris;
    let mut v = Vec::with_capacity(scene.tris.len() + leaf_tris.len());
    v.extend_from_slice(&scene.tris);
    for &id in leaf_tris {
        let mut t = scene.tris.get(id as usize).copied().unwrap_or(TriVerts {
            p0: [0.0; 4],
            p1: [0.0; 4],
            p2: [0.0; 4],
        });
        t.p0[3] = f32::from_bits(id);
        v.push(t);
    }
    v
}

impl SceneBuffers {
    /// Uploads `scene`, refusing it with [`WgpuError::Limit`] when a packed array exceeds the
    /// adapter's binding or buffer size.
    pub fn upload(gpu: &Gpu, scene: &PreparedScene) -> Result<SceneBuffers, WgpuError> {
        // Every kernel loop's end rests on this (see `WgpuDevice::disable_loop_bounding`).
        scene
            .tree
            .check_structure(scene.tris.len() as u32)
            .map_err(WgpuError::BadTree)?;
        let (info, u, f) = pack(scene);
        let verts = leaf_vertices(scene);
        gpu.check_binding("triangle buffer", (verts.len() * 48) as u64)?;
        gpu.check_binding("kd-tree/material-index buffer", (u.len() * 4) as u64)?;
        gpu.check_binding("material/normal buffer", (f.len() * 16) as u64)?;
        gpu.scoped(|| {
            let tris = gpu.storage_init("tris", bytemuck::cast_slice(&verts))?;
            let scene_u = gpu.storage_init("scene_u", bytemuck::cast_slice(&u))?;
            let scene_f = gpu.storage_init("scene_f", bytemuck::cast_slice(&f))?;
            let info_buf = gpu.uniform("scene_info", std::mem::size_of::<SceneInfo>() as u64);
            gpu.queue
                .write_buffer(&info_buf, 0, bytemuck::bytes_of(&info));
            // The stack holds at most one entry per level; one spare keeps overflow impossible.
            let stack = (scene.tree.depth_bound + 1).clamp(1, 64);
            Ok(SceneBuffers {
                tris,
                scene_u,
                scene_f,
                info_buf,
                info,
                stack,
                features: scene.features.bits(),
            })
        })
    }
}
