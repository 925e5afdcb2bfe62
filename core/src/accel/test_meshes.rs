//! Closed meshes and targeting helpers for the watertightness and kd-tree unit tests.

use alloc::vec::Vec;
use glam::Vec3;

use crate::geometry::TriVerts;
use crate::math::sqrt;

/// An indexed triangle mesh with its triangles, a point inside it and its radius.
pub struct Mesh {
    /// Vertex positions.
    pub verts: Vec<Vec3>,
    /// Faces (counter-clockwise seen from outside).
    pub faces: Vec<[u32; 3]>,
    /// Triangles in face order.
    pub tris: Vec<TriVerts>,
    /// A point strictly inside.
    pub centre: Vec3,
    /// Bounding radius about `centre`.
    pub radius: f32,
}

impl Mesh {
    fn new(verts: Vec<Vec3>, faces: Vec<[u32; 3]>, centre: Vec3) -> Mesh {
        let tris = faces
            .iter()
            .map(|f| {
                TriVerts::new(
                    verts[f[0] as usize],
                    verts[f[1] as usize],
                    verts[f[2] as usize],
                )
            })
            .collect();
        let radius = verts
            .iter()
            .map(|v| (*v - centre).length())
            .fold(0.0, f32::max);
        Mesh {
            verts,
            faces,
            tris,
            centre,
            radius,
        }
    }

    /// The mesh with every vertex moved by `offset` (rounded to f32 once, so shared vertices
    /// stay shared).
    pub fn translated(&self, offset: Vec3) -> Mesh {
        let verts = self.verts.iter().map(|v| *v + offset).collect();
        Mesh::new(verts, self.faces.clone(), self.centre + offset)
    }

    /// Points to aim at: every vertex, every edge midpoint, and points a third and a
    /// ten-thousandth of the way along each edge (computed in f32, so they land on or next to
    /// the edge).
    pub fn targets(&self) -> Vec<Vec3> {
        let mut out: Vec<Vec3> = self.verts.clone();
        for f in &self.faces {
            for e in 0..3 {
                let (a, b) = (
                    self.verts[f[e] as usize],
                    self.verts[f[(e + 1) % 3] as usize],
                );
                out.push((a + b) * 0.5);
                out.push(a + (b - a) * (1.0 / 3.0));
                out.push(a + (b - a) * 1e-4);
            }
        }
        out
    }
}

/// The `k`-th direction of a ray from outside through `target`, pointing roughly at `centre`.
pub fn dir_through(target: Vec3, centre: Vec3, k: u32) -> Vec3 {
    let inward = (centre - target).normalize();
    let tilt = [
        Vec3::ZERO,
        Vec3::new(0.31, -0.17, 0.05),
        Vec3::new(-0.13, 0.29, -0.23),
        Vec3::new(0.07, 0.11, 0.37),
    ][k as usize % 4];
    (inward + tilt).normalize()
}

/// A 12-triangle cube `[-1, 1]^3` shifted off the origin a little.
pub fn cube() -> Mesh {
    let c = Vec3::new(0.25, -0.5, 0.125);
    let verts: Vec<Vec3> = (0..8)
        .map(|i| {
            c + Vec3::new(
                if i & 1 != 0 { 1.0 } else { -1.0 },
                if i & 2 != 0 { 1.0 } else { -1.0 },
                if i & 4 != 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    // Quads (outward, counter-clockwise), split along their first diagonal.
    let quads = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    let mut faces = Vec::new();
    for q in quads {
        faces.push([q[0], q[1], q[2]]);
        faces.push([q[0], q[2], q[3]]);
    }
    Mesh::new(verts, faces, c)
}

/// An icosphere of radius 1.3 (icosahedron subdivided `levels` times), centred off the origin.
pub fn icosphere(levels: u32) -> Mesh {
    let c = Vec3::new(0.1, 0.2, -0.3);
    let g = (1.0 + sqrt(5.0)) * 0.5;
    let mut verts: Vec<Vec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = alloc::vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mids: Vec<((u32, u32), u32)> = Vec::new();
        let mut mid = |a: u32, b: u32, verts: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            if let Some(&(_, i)) = mids.iter().find(|(k, _)| *k == key) {
                return i;
            }
            verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
            let i = verts.len() as u32 - 1;
            mids.push((key, i));
            i
        };
        let mut next = Vec::new();
        for f in &faces {
            let ab = mid(f[0], f[1], &mut verts);
            let bc = mid(f[1], f[2], &mut verts);
            let ca = mid(f[2], f[0], &mut verts);
            next.extend_from_slice(&[[f[0], ab, ca], [f[1], bc, ab], [f[2], ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = verts.iter().map(|v| c + *v * 1.3).collect();
    Mesh::new(verts, faces, c)
}

/// A closed bipyramid: two fans of `n` triangles around an apex above and one below a regular
/// `n`-gon (so every apex is a vertex shared by `n` triangles).
pub fn fan_pyramid(n: u32) -> Mesh {
    let c = Vec3::new(-0.4, 0.3, 0.9);
    let mut verts = alloc::vec![c + Vec3::new(0.0, 1.1, 0.0), c - Vec3::new(0.0, 0.9, 0.0)];
    for i in 0..n {
        let a = i as f32 / n as f32 * core::f32::consts::TAU;
        verts.push(
            c + Vec3::new(
                crate::math::cos(a),
                0.05 * (i % 2) as f32,
                crate::math::sin(a),
            ),
        );
    }
    let mut faces = Vec::new();
    for i in 0..n {
        let (a, b) = (2 + i, 2 + (i + 1) % n);
        faces.push([0, b, a]);
        faces.push([1, a, b]);
    }
    Mesh::new(verts, faces, c)
}

/// Two triangles covering `[x0, x1] × [y0, y1]` in the plane `z`, split along the diagonal from
/// `(x0, y0)` to `(x1, y1)`.
pub fn quad_z(z: f32, x0: f32, y0: f32, x1: f32, y1: f32) -> [TriVerts; 2] {
    let (a, b, c, d) = (
        Vec3::new(x0, y0, z),
        Vec3::new(x1, y0, z),
        Vec3::new(x1, y1, z),
        Vec3::new(x0, y1, z),
    );
    [TriVerts::new(a, b, c), TriVerts::new(a, c, d)]
}

/// A small xorshift generator for reproducible test data.
pub struct Rng(pub u32);

impl Rng {
    /// Uniform in `[0, 1)`.
    pub fn next(&mut self) -> f32 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        self.0 = s;
        (s >> 8) as f32 * (1.0 / 16_777_216.0)
    }
    /// Uniform in `[lo, hi)` per component.
    pub fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next()) * (hi - lo) + Vec3::splat(lo)
    }
}
