//! Screen-space placement of cache points (PAPER §5.2 steps 2–4, after Wang, Wang, Zhou, Pan &
//! Bao 2009, *An efficient GPU-based approach for interactive global illumination*; the split
//! rules are ALGORITHMS §9 "Placement").
//!
//! The image is tiled by `root_px` quadtree roots. A node splits (down to `min_node_px`) while
//!
//! 1. the largest distance between its corner samples exceeds `α·R̂`, with the expected radius
//!    `R̂ = expected_radius_px × footprint` at the node centre (scale-free: a slanted plane, whose
//!    pixels are stretched in world space, splits further than a fronto-parallel one);
//! 2. two corner normals differ by more than `normal_deg`;
//! 3. a depth silhouette, a crease, or an invalid pixel lies inside it ([`EdgeMap`]);
//! 4. it is larger than `max_leaf_px`.
//!
//! Every final node gets one point, at its centre pixel ("each node" read as "each leaf", which
//! avoids the duplicate corners of the literal reading). A point never sits on a pixel that an
//! [`EdgeMap`] flags (an invalid pixel or one next to a discontinuity): if the centre is flagged,
//! the nearest unflagged pixel of the node is taken, and a node with none gets no point (the
//! coverage pass handles it). Minimum-size nodes that still hold a discontinuity ("stopped by the
//! size limit") get `extra_per_leaf` jittered extra points on average, drawn from the node grown
//! by `extra_margin_px`, deterministically from the seed.

use crate::parallel::{Join, Serial};
use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::gbuffer::{EdgeMap, GBufferTexel, EDGE_NONE};
use crate::math;
use crate::sampling::rng::{pcg_hash, to_unit_float};

/// [`CachePoint::pixel`]`[3]`: a quadtree leaf.
pub const POINT_QUADTREE: u32 = 0;
/// [`CachePoint::pixel`]`[3]`: a jittered extra near a discontinuity.
pub const POINT_EXTRA: u32 = 1;
/// [`CachePoint::pixel`]`[3]`: added by the coverage pass.
pub const POINT_COVERAGE: u32 = 2;

/// A place for one cache record: a G-buffer texel that placement chose. 48 bytes; WGSL:
/// `struct CachePoint { position: vec4<f32>, normal: vec4<f32>, pixel: vec4<u32> }`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CachePoint {
    /// xyz: world position (the texel's). w: pixel footprint (world units).
    pub position: [f32; 4],
    /// xyz: unit normal (the texel's, facing the camera). w: the bits of the gather's random
    /// stream ([`CachePoint::gather_stream`]; 0 unless set).
    pub normal: [f32; 4],
    /// `[x, y, y·W + x, kind]` with kind one of `POINT_QUADTREE`, `POINT_EXTRA`,
    /// `POINT_COVERAGE`.
    pub pixel: [u32; 4],
}

impl CachePoint {
    /// The point at pixel `(x, y)` of a G-buffer `width` wide.
    pub fn from_texel(t: &GBufferTexel, x: u32, y: u32, width: u32, kind: u32) -> CachePoint {
        CachePoint {
            position: [t.position[0], t.position[1], t.position[2], t.footprint()],
            normal: [t.normal[0], t.normal[1], t.normal[2], 0.0],
            pixel: [x, y, y * width + x, kind],
        }
    }
    /// Position.
    #[inline]
    pub fn p(&self) -> Vec3 {
        Vec3::new(self.position[0], self.position[1], self.position[2])
    }
    /// Normal.
    #[inline]
    pub fn n(&self) -> Vec3 {
        Vec3::new(self.normal[0], self.normal[1], self.normal[2])
    }
    /// The random stream of this point's gather (0 unless set): the cache phase numbers every
    /// (point, round) pair of a frame uniquely, so repeated rounds of one point and gathers of
    /// different points never share random numbers
    /// ([`crate::integrator::cache_stages::gather_seed`]).
    #[inline]
    pub fn gather_stream(&self) -> u32 {
        self.normal[3].to_bits()
    }
    /// The same point, gathered with random stream `s`.
    #[inline]
    pub fn with_gather_stream(mut self, s: u32) -> CachePoint {
        self.normal[3] = f32::from_bits(s);
        self
    }
    /// Pixel footprint.
    #[inline]
    pub fn footprint(&self) -> f32 {
        self.position[3]
    }
}

/// Placement tolerances. The defaults assume the default radius bounds (influence radius
/// `R/(2κ)` of 3–20 px): `max_leaf_px` no larger than the largest influence radius keeps even a
/// fronto-parallel wall covered by the four records around every leaf corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacementParams {
    /// Quadtree root size in pixels (a power of two). Default 64 (ALGORITHMS §9).
    pub root_px: u32,
    /// Smallest node in pixels (2–4). Default 4: one record per 16 px at discontinuities, which
    /// with the extras keeps a 1024×768 frame near 10–20 k records.
    pub min_node_px: u32,
    /// Largest leaf in pixels (split rule 4). Default 16.
    pub max_leaf_px: u32,
    /// Position threshold `α` of split rule 1. Default 1.
    pub alpha: f32,
    /// Expected radius `R̂` of split rule 1, in pixel footprints. Default 24: a fronto-parallel
    /// 16 px leaf (diagonal 22.6 px) stays whole, one slanted by more than ~20° splits.
    pub expected_radius_px: f32,
    /// Corner-normal threshold of split rule 2, degrees. Default 15 (ALGORITHMS: 10–20°).
    pub normal_deg: f32,
    /// Crease threshold between 4-neighbour pixels, degrees. Default 15.
    pub crease_deg: f32,
    /// Silhouette threshold: the step between neighbours must leave both tangent planes by more
    /// than this many footprints. Default 2. (A step below it, such as the 1.4 footprints from
    /// cornell-teapot's emitter to the ceiling 1 cm above it at 512×384, goes unseen here; the
    /// coverage pass gives the thin gap its records once the plane test stops the records
    /// around it from covering it. At 1 the gap came out no better and the cache phase traced
    /// 20 % more rays.)
    pub depth_tol: f32,
    /// Expected number of jittered extra points per minimum-size node that still holds a
    /// discontinuity. Default 0.5.
    pub extra_per_leaf: f32,
    /// How far (pixels) around such a node its extras may land. Default 4.
    pub extra_margin_px: u32,
    /// Coverage pass: at most one new point per `coverage_block_px²` block. Default 2: one pass
    /// of 2×2 blocks leaves fewer lookups missing than two of 4×4 and saves the second pass's
    /// gather (BENCHMARKS §6, sessions 20–21).
    pub coverage_block_px: u32,
}

impl Default for PlacementParams {
    fn default() -> Self {
        PlacementParams {
            root_px: 64,
            min_node_px: 4,
            max_leaf_px: 16,
            alpha: 1.0,
            expected_radius_px: 24.0,
            normal_deg: 15.0,
            crease_deg: 15.0,
            depth_tol: 2.0,
            extra_per_leaf: 0.5,
            extra_margin_px: 4,
            coverage_block_px: 2,
        }
    }
}

impl PlacementParams {
    /// The discontinuity map these parameters define for `gbuf`.
    pub fn edge_map(&self, gbuf: &[GBufferTexel], width: u32, height: u32) -> EdgeMap {
        self.edge_map_with(gbuf, width, height, &Serial)
    }

    /// [`PlacementParams::edge_map`] on `join`'s threads (the same map).
    pub fn edge_map_with(
        &self,
        gbuf: &[GBufferTexel],
        width: u32,
        height: u32,
        join: &dyn Join,
    ) -> EdgeMap {
        EdgeMap::new_with(
            gbuf,
            width,
            height,
            self.depth_tol,
            math::cos(self.crease_deg.to_radians()),
            join,
        )
    }
}

/// Half-open pixel rectangle and the node's nominal size.
#[derive(Clone, Copy, Debug)]
struct Node {
    x0: u32,
    y0: u32,
    size: u32,
}

/// Places cache points on a `width × height` G-buffer (row-major). The output is deterministic
/// for a seed: quadtree leaves in root-major, depth-first (TL, TR, BL, BR) order, then the
/// extras. Only the extras depend on `seed`.
pub fn place_points(
    gbuf: &[GBufferTexel],
    width: u32,
    height: u32,
    p: &PlacementParams,
    seed: u32,
) -> Vec<CachePoint> {
    place_points_with(gbuf, &p.edge_map(gbuf, width, height), p, seed)
}

/// [`place_points`] on an edge map already computed for `gbuf` with `p`
/// ([`PlacementParams::edge_map`]; its size is the G-buffer's), so that the cache phase computes
/// it once for the placement and the coverage passes.
pub fn place_points_with(
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    p: &PlacementParams,
    seed: u32,
) -> Vec<CachePoint> {
    let (width, height) = (edges.width, edges.height);
    assert_eq!(
        gbuf.len(),
        (width * height) as usize,
        "G-buffer size does not match the edge map"
    );
    let min = p.min_node_px.max(1);
    let root = p.root_px.max(min);
    let one_minus_cos = 1.0 - math::cos(p.normal_deg.to_radians());
    let mut used = vec![false; (width * height) as usize];
    let mut out = Vec::new();
    let mut hard: Vec<(u32, u32, u32, u32)> = Vec::new();
    let mut stack: Vec<Node> = Vec::new();

    let split = |x0: u32, y0: u32, x1: u32, y1: u32, size: u32| -> bool {
        if size > p.max_leaf_px || edges.edges_in(x0, y0, x1, y1) > 0 {
            return true; // rules 4 and 3
        }
        // All pixels are valid here (an invalid one is flagged). Corner samples, rules 1 and 2.
        let corners = [(x0, y0), (x1 - 1, y0), (x0, y1 - 1), (x1 - 1, y1 - 1)]
            .map(|(x, y)| gbuf[(y * width + x) as usize]);
        let c = gbuf[((y0 + (y1 - y0) / 2) * width + x0 + (x1 - x0) / 2) as usize];
        let r_hat = p.alpha * p.expected_radius_px * c.footprint();
        for a in 0..4 {
            for b in a + 1..4 {
                let (ta, tb) = (&corners[a], &corners[b]);
                if ta.p().distance_squared(tb.p()) > r_hat * r_hat
                    || 1.0 - ta.n().dot(tb.n()) > one_minus_cos
                {
                    return true;
                }
            }
        }
        false
    };

    for ry in (0..height).step_by(root as usize) {
        for rx in (0..width).step_by(root as usize) {
            stack.push(Node {
                x0: rx,
                y0: ry,
                size: root,
            });
            while let Some(nd) = stack.pop() {
                let x1 = (nd.x0 + nd.size).min(width);
                let y1 = (nd.y0 + nd.size).min(height);
                if edges.valid_in(nd.x0, nd.y0, x1, y1) == 0 {
                    continue;
                }
                if nd.size > min && split(nd.x0, nd.y0, x1, y1, nd.size) {
                    let h = nd.size / 2;
                    // Pushed in reverse so that TL is processed first.
                    for (dx, dy) in [(h, h), (0, h), (h, 0), (0, 0)] {
                        if nd.x0 + dx < width && nd.y0 + dy < height {
                            stack.push(Node {
                                x0: nd.x0 + dx,
                                y0: nd.y0 + dy,
                                size: h,
                            });
                        }
                    }
                    continue;
                }
                let cx = nd.x0 + (x1 - nd.x0) / 2;
                let cy = nd.y0 + (y1 - nd.y0) / 2;
                if let Some((x, y)) = nearest_clean(edges, nd.x0, nd.y0, x1, y1, cx, cy) {
                    used[(y * width + x) as usize] = true;
                    out.push(CachePoint::from_texel(
                        &gbuf[(y * width + x) as usize],
                        x,
                        y,
                        width,
                        POINT_QUADTREE,
                    ));
                }
                if edges.edges_in(nd.x0, nd.y0, x1, y1) > 0 {
                    hard.push((nd.x0, nd.y0, x1, y1));
                }
            }
        }
    }

    // Jittered extras near the discontinuities (PAPER §5.2 step 4).
    let key = pcg_hash(seed ^ 0x51AC_E0F5);
    let m = p.extra_margin_px;
    for (i, &(x0, y0, x1, y1)) in hard.iter().enumerate() {
        let h = pcg_hash(key ^ pcg_hash(i as u32));
        let count = (p.extra_per_leaf + to_unit_float(h)) as u32;
        let (wx0, wy0) = (x0.saturating_sub(m), y0.saturating_sub(m));
        let (wx1, wy1) = ((x1 + m).min(width), (y1 + m).min(height));
        for e in 0..count {
            for attempt in 0..4u32 {
                let r = pcg_hash(h ^ pcg_hash((e << 2) | attempt));
                let x = wx0 + (to_unit_float(r) * (wx1 - wx0) as f32) as u32;
                let y = wy0 + (to_unit_float(pcg_hash(r)) * (wy1 - wy0) as f32) as u32;
                let (x, y) = (x.min(wx1 - 1), y.min(wy1 - 1));
                let i = (y * width + x) as usize;
                if edges.at(x, y) == EDGE_NONE && !used[i] {
                    used[i] = true;
                    out.push(CachePoint::from_texel(&gbuf[i], x, y, width, POINT_EXTRA));
                    break;
                }
            }
        }
    }
    out
}

/// The unflagged pixel of `[x0,x1)×[y0,y1)` nearest `(cx, cy)` (ties: scan order).
pub(crate) fn nearest_clean(
    edges: &EdgeMap,
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    cx: u32,
    cy: u32,
) -> Option<(u32, u32)> {
    if edges.at(cx, cy) == EDGE_NONE {
        return Some((cx, cy));
    }
    let mut best: Option<(u32, (u32, u32))> = None;
    for y in y0..y1 {
        for x in x0..x1 {
            if edges.at(x, y) == EDGE_NONE {
                let d = x.abs_diff(cx).pow(2) + y.abs_diff(cy).pow(2);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, (x, y)));
                }
            }
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::super::gbuffer::{raycast_gbuffer, AnalyticCamera, AnalyticShape};
    use super::*;

    fn cam(eye: Vec3, at: Vec3) -> AnalyticCamera {
        AnalyticCamera {
            eye,
            look_at: at,
            up: Vec3::Y,
            fov_y_deg: 45.0,
        }
    }

    fn quad(o: Vec3, u: Vec3, v: Vec3) -> AnalyticShape {
        AnalyticShape::Quad {
            origin: o,
            u,
            v,
            diffuse: true,
        }
    }

    const W: u32 = 128;
    const H: u32 = 128;

    fn flat() -> Vec<GBufferTexel> {
        let s = [quad(
            Vec3::new(-50.0, -50.0, -3.0),
            Vec3::new(100.0, 0.0, 0.0),
            Vec3::new(0.0, 100.0, 0.0),
        )];
        raycast_gbuffer(&s, &cam(Vec3::ZERO, -Vec3::Z), W, H)
    }

    fn count(gbuf: &[GBufferTexel]) -> usize {
        place_points(gbuf, W, H, &PlacementParams::default(), 1).len()
    }

    fn check_on_clean_texels(pts: &[CachePoint], gbuf: &[GBufferTexel], e: &EdgeMap) {
        for pt in pts {
            let [x, y, i, _] = pt.pixel;
            assert_eq!(i, y * W + x);
            let t = &gbuf[i as usize];
            assert!(t.valid(), "point on an invalid pixel");
            assert_eq!(pt.p(), t.p());
            assert_eq!(pt.n(), t.n());
            assert_eq!(
                e.at(x, y),
                EDGE_NONE,
                "point on a discontinuity at ({x},{y})"
            );
        }
    }

    #[test]
    fn irradiance_placement_flat_plane_is_sparse_and_regular() {
        let g = flat();
        let pts = place_points(&g, W, H, &PlacementParams::default(), 1);
        // 16 px leaves on a fronto-parallel plane: (128/16)² points.
        assert_eq!(pts.len(), 64);
        check_on_clean_texels(&pts, &g, &PlacementParams::default().edge_map(&g, W, H));
    }

    #[test]
    fn irradiance_placement_denser_where_geometry_changes() {
        let flat_n = count(&flat());
        // Looking into a box corner: three walls meeting.
        let corner = [
            quad(
                Vec3::ZERO,
                Vec3::new(5.0, 0.0, 0.0),
                Vec3::new(0.0, 5.0, 0.0),
            ),
            quad(
                Vec3::ZERO,
                Vec3::new(0.0, 0.0, 5.0),
                Vec3::new(0.0, 5.0, 0.0),
            ),
            quad(
                Vec3::ZERO,
                Vec3::new(5.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 5.0),
            ),
        ];
        let g = raycast_gbuffer(&corner, &cam(Vec3::splat(3.0), Vec3::ZERO), W, H);
        assert!(g.iter().all(|t| t.valid()));
        let corner_n = count(&g);
        // A sphere filling most of the view in front of the same plane.
        let mut sphere = vec![quad(
            Vec3::new(-50.0, -50.0, -3.0),
            Vec3::new(100.0, 0.0, 0.0),
            Vec3::new(0.0, 100.0, 0.0),
        )];
        sphere.push(AnalyticShape::Sphere {
            center: Vec3::new(0.0, 0.0, -2.0),
            radius: 0.6,
            diffuse: true,
        });
        let gs = raycast_gbuffer(&sphere, &cam(Vec3::ZERO, -Vec3::Z), W, H);
        let sphere_n = count(&gs);
        assert!(corner_n > 2 * flat_n, "corner {corner_n} vs flat {flat_n}");
        assert!(sphere_n > 2 * flat_n, "sphere {sphere_n} vs flat {flat_n}");
        // The extra points concentrate along the creases of the corner: count points within
        // 6 px of a crease pixel versus elsewhere, per pixel.
        let p = PlacementParams::default();
        let e = p.edge_map(&g, W, H);
        let pts = place_points(&g, W, H, &p, 1);
        check_on_clean_texels(&pts, &g, &e);
        let near = |x: u32, y: u32| {
            (y.saturating_sub(6)..(y + 7).min(H))
                .any(|yy| (x.saturating_sub(6)..(x + 7).min(W)).any(|xx| e.at(xx, yy) != 0))
        };
        let (mut pn, mut an, mut pf, mut af) = (0, 0, 0, 0);
        for y in 0..H {
            for x in 0..W {
                if near(x, y) {
                    an += 1;
                } else {
                    af += 1;
                }
            }
        }
        for pt in &pts {
            if near(pt.pixel[0], pt.pixel[1]) {
                pn += 1;
            } else {
                pf += 1;
            }
        }
        let dn = pn as f32 / an as f32;
        let df = pf as f32 / af as f32;
        assert!(dn > 2.0 * df, "density near creases {dn} vs away {df}");
        assert!(pts.iter().any(|p| p.pixel[3] == POINT_EXTRA));
    }

    #[test]
    fn irradiance_placement_respects_depth_edges_and_invalid_pixels() {
        // Near plane (left half, z = −2), far plane (right, z = −6), and a hole (miss) at the
        // bottom of the near half.
        let s = [
            quad(
                Vec3::new(-10.0, -0.3, -2.0),
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(0.0, 20.0, 0.0),
            ),
            quad(
                Vec3::new(-30.0, -30.0, -6.0),
                Vec3::new(60.0, 0.0, 0.0),
                Vec3::new(0.0, 60.0, 0.0),
            ),
            AnalyticShape::Sphere {
                center: Vec3::new(1.0, -1.0, -4.0),
                radius: 0.5,
                diffuse: false,
            },
        ];
        let mut g = raycast_gbuffer(&s, &cam(Vec3::ZERO, -Vec3::Z), W, H);
        // An invalid stripe (a mirror, say) across the far plane.
        for y in 90..100 {
            for x in 70..128 {
                g[(y * W + x) as usize] = GBufferTexel::MISS;
            }
        }
        let p = PlacementParams::default();
        let e = p.edge_map(&g, W, H);
        let pts = place_points(&g, W, H, &p, 3);
        check_on_clean_texels(&pts, &g, &e);
        assert!(pts.len() > 64);
        // Every point lies on the near or the far plane, never in between, and none in the gap.
        for pt in &pts {
            let z = pt.p().z;
            assert!((z + 2.0).abs() < 1e-4 || (z + 6.0).abs() < 1e-4 || pt.n().z < 0.99);
            assert!(!(90..100).contains(&pt.pixel[1]) || pt.pixel[0] < 70);
        }
        // Points hug the silhouette from both sides (within 4 px of column 63/64).
        let near_edge = pts
            .iter()
            .filter(|pt| (60..68).contains(&pt.pixel[0]) && pt.pixel[1] < 60)
            .count();
        assert!(near_edge >= 12, "{near_edge}");
    }

    #[test]
    fn irradiance_placement_is_deterministic_per_seed() {
        let corner = [
            quad(
                Vec3::ZERO,
                Vec3::new(5.0, 0.0, 0.0),
                Vec3::new(0.0, 5.0, 0.0),
            ),
            quad(
                Vec3::ZERO,
                Vec3::new(0.0, 0.0, 5.0),
                Vec3::new(0.0, 5.0, 0.0),
            ),
            quad(
                Vec3::ZERO,
                Vec3::new(5.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 5.0),
            ),
        ];
        let g = raycast_gbuffer(&corner, &cam(Vec3::splat(3.0), Vec3::ZERO), W, H);
        let p = PlacementParams::default();
        let a = place_points(&g, W, H, &p, 11);
        let b = place_points(&g, W, H, &p, 11);
        let c = place_points(&g, W, H, &p, 12);
        assert_eq!(a, b);
        assert_ne!(a, c);
        // Only the extras move with the seed.
        let qa: Vec<_> = a.iter().filter(|p| p.pixel[3] == POINT_QUADTREE).collect();
        let qc: Vec<_> = c.iter().filter(|p| p.pixel[3] == POINT_QUADTREE).collect();
        assert_eq!(qa, qc);
    }
}
