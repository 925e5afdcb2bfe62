//! Generated closed and open meshes for the hard cases: cube, icosphere, vertex fans, quads.
//! Closed meshes share vertices between neighbours (an indexed mesh), which watertightness
//! relies on.

use candela_core::Vec3;

/// An indexed triangle mesh, counter-clockwise = front.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub tris: Vec<[u32; 3]>,
}

impl Mesh {
    /// The axis-aligned cube `[lo, hi]` from 12 triangles, normals facing out.
    pub fn cube(lo: Vec3, hi: Vec3) -> Mesh {
        let p = |i: u32| {
            Vec3::new(
                if i & 1 != 0 { hi.x } else { lo.x },
                if i & 2 != 0 { hi.y } else { lo.y },
                if i & 4 != 0 { hi.z } else { lo.z },
            )
        };
        // Faces as (a, b, c, d) counter-clockwise seen from outside.
        let faces: [[u32; 4]; 6] = [
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
        ];
        let mut tris = Vec::new();
        for [a, b, c, d] in faces {
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
        Mesh {
            positions: (0..8).map(p).collect(),
            tris,
        }
    }

    /// A unit icosphere (radius 1 at the origin) with `subdivisions` rounds of 4:1 splitting,
    /// normals facing out; neighbouring triangles share vertices exactly.
    pub fn icosphere(subdivisions: u32) -> Mesh {
        let g = (1.0 + 5f32.sqrt()) / 2.0;
        let mut positions: Vec<Vec3> = [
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
        let mut tris: Vec<[u32; 3]> = vec![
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
        for _ in 0..subdivisions {
            let mut mid = std::collections::HashMap::new();
            let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    let p = (positions[a as usize] + positions[b as usize]).normalize();
                    positions.push(p);
                    positions.len() as u32 - 1
                })
            };
            let mut next = Vec::with_capacity(tris.len() * 4);
            for [a, b, c] in tris {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            tris = next;
        }
        Mesh { positions, tris }.outward()
    }

    /// A closed double cone ("spindle") of `n` triangles per side around the z axis: every
    /// triangle touches one of the two apices, so rays at an apex meet an `n`-triangle fan.
    pub fn spindle(n: u32) -> Mesh {
        let mut positions = vec![Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0)];
        for i in 0..n {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            positions.push(Vec3::new(a.cos(), a.sin(), 0.0));
        }
        let mut tris = Vec::new();
        for i in 0..n {
            let (r0, r1) = (2 + i, 2 + (i + 1) % n);
            tris.push([0, r0, r1]);
            tris.push([1, r1, r0]);
        }
        Mesh { positions, tris }.outward()
    }

    /// Winds every triangle so its normal points away from the origin (for meshes star-shaped
    /// about it).
    fn outward(mut self) -> Mesh {
        for t in &mut self.tris {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
                t.swap(1, 2);
            }
        }
        self
    }

    /// The same mesh with every triangle's winding reversed (normals facing in).
    pub fn flipped(mut self) -> Mesh {
        for t in &mut self.tris {
            t.swap(1, 2);
        }
        self
    }

    /// The mesh scaled by `s` about the origin, then moved by `offset`.
    pub fn transformed(mut self, s: f32, offset: Vec3) -> Mesh {
        for p in &mut self.positions {
            *p = *p * s + offset;
        }
        self
    }

    /// Every edge as a pair of vertex indices (lower first), each once.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .tris
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// True when every edge is shared by exactly two triangles (a closed 2-manifold).
    pub fn is_closed(&self) -> bool {
        let mut e: Vec<(u32, u32)> = self
            .tris
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.chunk_by(|a, b| a == b).all(|c| c.len() == 2)
    }
}
