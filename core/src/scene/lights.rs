//! Emitters gathered from emissive triangles, and the distribution light samples are drawn from.
//!
//! A triangle is picked with probability ∝ area · luminance(L_e) (a CDF searched by bisection,
//! the same on every backend), then a point on it uniformly. So the area density of a sample on
//! triangle `t` is `p_A = luminance(L_e(t)) / Σ area·luminance` — it does not depend on the
//! triangle's area, and a BSDF-sampled hit on an emitter can compute its MIS pdf from its
//! material alone ([`LightTable::pdf_area`]).

use alloc::vec::Vec;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::geometry::TriVerts;
use crate::sampling::uniform_triangle;
use crate::scene::Material;

/// Rec. 709 luminance.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// One emissive triangle in the sampling table (GPU layout, 8 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct EmitterEntry {
    /// Triangle index.
    pub triangle: u32,
    /// Inclusive cumulative probability up to and including this entry (the last is 1).
    pub cdf: f32,
}

/// The emitter sampling table.
#[derive(Clone, Debug, Default)]
pub struct LightTable {
    /// Emissive triangles with their CDF.
    pub entries: Vec<EmitterEntry>,
    /// `1 / Σ area·luminance(L_e)` (0 when there are no emitters).
    pub inv_total_power: f32,
}

/// A point sampled on an emitter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Emitter triangle.
    pub triangle: u32,
    /// Point on it.
    pub point: Vec3,
    /// Bound on the rounding error of each coordinate of `point`
    /// ([`crate::geometry::point_error_bound`]).
    pub point_err: f32,
    /// Unit geometric normal of its emitting (front) side.
    pub normal: Vec3,
    /// Area density of having sampled `point`.
    pub pdf_area: f32,
}

impl LightTable {
    /// Collects every triangle whose material emits and has non-zero area.
    pub fn build(tris: &[TriVerts], tri_material: &[u32], materials: &[Material]) -> LightTable {
        let mut entries = Vec::new();
        let mut acc = 0.0f64;
        for (i, (t, &m)) in tris.iter().zip(tri_material).enumerate() {
            let Some(mat) = materials.get(m as usize) else {
                continue;
            };
            if !mat.is_emissive() {
                continue;
            }
            let w = t.area() as f64 * luminance(mat.emission()) as f64;
            if !(w > 0.0) || !w.is_finite() {
                continue;
            }
            acc += w;
            entries.push(EmitterEntry {
                triangle: i as u32,
                cdf: acc as f32,
            });
        }
        if entries.is_empty() {
            return LightTable::default();
        }
        let total = acc;
        // Running sums were stored as f32; renormalise them to a CDF.
        for e in entries.iter_mut() {
            e.cdf = (e.cdf as f64 / total) as f32;
        }
        if let Some(last) = entries.last_mut() {
            last.cdf = 1.0;
        }
        LightTable {
            entries,
            inv_total_power: (1.0 / total) as f32,
        }
    }

    /// True when the scene has no (usable) emitter.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Index of the entry that `u` in [0,1) selects (first entry with `cdf > u`).
    pub fn select(&self, u: f32) -> usize {
        let (mut lo, mut hi) = (0usize, self.entries.len() - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.entries[mid].cdf > u {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// Samples a point on an emitter with `u` in [0,1)³.
    pub fn sample(
        &self,
        tris: &[TriVerts],
        tri_material: &[u32],
        materials: &[Material],
        u: [f32; 3],
    ) -> Option<LightSample> {
        if self.entries.is_empty() {
            return None;
        }
        let e = self.entries[self.select(u[0])];
        let t = &tris[e.triangle as usize];
        let [a, b, c] = t.points();
        let bary = uniform_triangle(u[1], u[2]);
        let point = a * bary[0] + b * bary[1] + c * bary[2];
        let normal = t.normal().normalize_or_zero();
        let mat = &materials[tri_material[e.triangle as usize] as usize];
        Some(LightSample {
            triangle: e.triangle,
            point,
            point_err: crate::geometry::point_error_bound(a, b, c),
            normal,
            pdf_area: self.pdf_area(mat.emission()),
        })
    }

    /// Area density of sampling any point of a triangle with emitted radiance `emission`.
    #[inline]
    pub fn pdf_area(&self, emission: Vec3) -> f32 {
        luminance(emission) * self.inv_total_power
    }
}
