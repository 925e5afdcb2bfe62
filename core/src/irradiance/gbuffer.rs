//! The G-buffer the device renders for placement (PAPER §5.2 step 1), and the per-pixel
//! discontinuity map the quadtree reads.

use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::math;
use crate::parallel::{for_each_piece_mut, Join, Serial};

/// One G-buffer texel (row-major `y·W + x`): the first camera-ray hit through the pixel centre.
/// 32 bytes; WGSL: `struct GBufferTexel { position: vec4<f32>, normal: vec4<f32> }`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GBufferTexel {
    /// xyz: world-space hit point, moved off the surface past its rounding error so that rays
    /// can start there (`integrator::cache_stages::texel_from_hit`). w: 1 = valid hit on a
    /// Lambertian surface (a place for a cache record), 0 = miss or non-diffuse surface (no
    /// record there).
    pub position: [f32; 4],
    /// xyz: unit shading normal, turned toward the camera. w: the pixel footprint, the
    /// world-space size of one pixel at the hit's depth ([`footprint`]; not slant-corrected).
    pub normal: [f32; 4],
}

impl GBufferTexel {
    /// A valid Lambertian hit.
    pub fn hit(p: Vec3, n: Vec3, footprint: f32) -> GBufferTexel {
        GBufferTexel {
            position: [p.x, p.y, p.z, 1.0],
            normal: [n.x, n.y, n.z, footprint],
        }
    }
    /// A miss (or a non-diffuse surface): all zero.
    pub const MISS: GBufferTexel = GBufferTexel {
        position: [0.0; 4],
        normal: [0.0; 4],
    };
    /// True for a valid hit on a Lambertian surface.
    #[inline]
    pub fn valid(&self) -> bool {
        self.position[3] > 0.5
    }
    /// The hit point.
    #[inline]
    pub fn p(&self) -> Vec3 {
        Vec3::new(self.position[0], self.position[1], self.position[2])
    }
    /// The shading normal.
    #[inline]
    pub fn n(&self) -> Vec3 {
        Vec3::new(self.normal[0], self.normal[1], self.normal[2])
    }
    /// The pixel footprint (world units).
    #[inline]
    pub fn footprint(&self) -> f32 {
        self.normal[3]
    }
}

/// The world-space size of one pixel at view depth `depth` (distance along the view axis) for a
/// pinhole camera with vertical field of view `fov_y` (radians) and `height` pixels:
/// `2·depth·tan(fov_y/2)/height`.
pub fn footprint(depth: f32, fov_y: f32, height: u32) -> f32 {
    2.0 * depth * math::tan(0.5 * fov_y) / height as f32
}

/// Frame pixels at or below which the cache is placed at full resolution; [`GBufferGrid::auto`]
/// gives larger frames a coarser G-buffer of about this many texels (512×384).
pub const CACHE_GBUFFER_TEXELS: u32 = 512 * 384;

/// The texel grid of a G-buffer rendered at `1/scale` of the frame's resolution along each axis
/// (the cache's "rate", as V-Ray's irradiance map has one): texel `(x, y)` is the camera ray
/// through the centre of the frame's `scale`×`scale` pixel block `(x, y)` (clipped at the frame's
/// right and bottom edges), and its footprint is the block's size. Placement, its pixel-sized
/// parameters and the coverage passes then work on the coarse grid as on a frame of that size,
/// so the records are those of a frame `scale` times smaller: a record's validity radius is a
/// world-space size (the harmonic mean distance, clamped in footprints), which the frame's
/// pixel count does not change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GBufferGrid {
    /// The frame's width in pixels.
    pub frame_width: u32,
    /// The frame's height in pixels.
    pub frame_height: u32,
    /// Frame pixels per texel along each axis (at least 1).
    pub scale: u32,
}

impl GBufferGrid {
    /// The grid of a `width`×`height` frame at `scale` (0 and 1 both mean full resolution).
    pub fn new(width: u32, height: u32, scale: u32) -> GBufferGrid {
        GBufferGrid {
            frame_width: width,
            frame_height: height,
            scale: scale.max(1),
        }
    }

    /// The default grid of a `width`×`height` frame: full resolution up to
    /// [`CACHE_GBUFFER_TEXELS`] pixels, else the largest integer scale that keeps at least
    /// that many texels (2 at 1024×768, 3 at 1920×1080, 6 at 3840×2160).
    pub fn auto(width: u32, height: u32) -> GBufferGrid {
        let ratio = width as f64 * height as f64 / CACHE_GBUFFER_TEXELS as f64;
        let mut s = (libm::sqrt(ratio) as u32).max(1);
        // Exact integer check against rounding in the square root.
        while s > 1
            && (s as u64 * s as u64) * CACHE_GBUFFER_TEXELS as u64 > width as u64 * height as u64
        {
            s -= 1;
        }
        while ((s + 1) as u64 * (s + 1) as u64) * CACHE_GBUFFER_TEXELS as u64
            <= width as u64 * height as u64
        {
            s += 1;
        }
        GBufferGrid::new(width, height, s)
    }

    /// Texels along x.
    pub fn width(&self) -> u32 {
        self.frame_width.div_ceil(self.scale)
    }

    /// Texels along y.
    pub fn height(&self) -> u32 {
        self.frame_height.div_ceil(self.scale)
    }

    /// Texels in all.
    pub fn texels(&self) -> usize {
        self.width() as usize * self.height() as usize
    }

    /// The frame-pixel coordinates (film space, pixel `(x, y)` spanning `[x, x+1)`) of texel
    /// `(x, y)`'s camera ray: its block's centre. At scale 1, the pixel's centre.
    pub fn sample_point(&self, x: u32, y: u32) -> (f32, f32) {
        let centre = |i: u32, extent: u32| {
            let lo = i * self.scale;
            let hi = (lo + self.scale).min(extent);
            0.5 * (lo + hi) as f32
        };
        (centre(x, self.frame_width), centre(y, self.frame_height))
    }
}

/// [`EdgeMap`] flag: no discontinuity at this pixel.
pub const EDGE_NONE: u8 = 0;
/// The pixel is invalid (miss or non-diffuse).
pub const EDGE_INVALID: u8 = 1;
/// A 4-neighbour is invalid while this pixel is valid.
pub const EDGE_BORDER: u8 = 2;
/// A depth silhouette separates this pixel from a 4-neighbour.
pub const EDGE_SILHOUETTE: u8 = 4;
/// The normal turns by more than the threshold toward a 4-neighbour (a crease).
pub const EDGE_CREASE: u8 = 8;

/// Per-pixel discontinuity flags of a G-buffer, with summed-area tables so that "does this
/// rectangle hold a discontinuity / how many valid pixels does it hold" costs O(1).
///
/// Two valid 4-neighbours `a`, `b` with `Δ = p_b − p_a` are separated by a **silhouette** when
/// `min(|Δ·n_a|, |Δ·n_b|) > depth_tol · max(f_a, f_b)` (`f` = footprint): the step leaves *both*
/// tangent planes, which a grazing but continuous surface never does. They form a **crease** when
/// `n_a·n_b < crease_cos`.
#[derive(Clone, Debug)]
pub struct EdgeMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `EDGE_*` bits per pixel, row-major.
    pub flags: Vec<u8>,
    /// Summed-area tables, `(W+1)·(H+1)`: of `flags != 0` (`[0]`) and of valid pixels (`[1]`).
    sat: Vec<[u32; 2]>,
}

impl EdgeMap {
    /// Classifies every pixel of `gbuf` (`width × height`, row-major).
    pub fn new(
        gbuf: &[GBufferTexel],
        width: u32,
        height: u32,
        depth_tol: f32,
        crease_cos: f32,
    ) -> EdgeMap {
        EdgeMap::new_with(gbuf, width, height, depth_tol, crease_cos, &Serial)
    }

    /// [`EdgeMap::new`], the pixels classified in bands of rows on `join`'s threads (the same
    /// map whatever the threads).
    pub fn new_with(
        gbuf: &[GBufferTexel],
        width: u32,
        height: u32,
        depth_tol: f32,
        crease_cos: f32,
        join: &dyn Join,
    ) -> EdgeMap {
        let (w, h) = (width as usize, height as usize);
        assert_eq!(
            gbuf.len(),
            w * h,
            "G-buffer size does not match width × height"
        );
        let mut flags = vec![EDGE_NONE; w * h];
        let pair = |a: &GBufferTexel, b: &GBufferTexel| -> u8 {
            match (a.valid(), b.valid()) {
                (false, _) => EDGE_INVALID,
                (true, false) => EDGE_BORDER,
                (true, true) => {
                    let d = b.p() - a.p();
                    let f = a.footprint().max(b.footprint());
                    let mut bits = 0;
                    if d.dot(a.n()).abs().min(d.dot(b.n()).abs()) > depth_tol * f {
                        bits |= EDGE_SILHOUETTE;
                    }
                    if a.n().dot(b.n()) < crease_cos {
                        bits |= EDGE_CREASE;
                    }
                    bits
                }
            }
        };
        let classify = |i: usize, x: usize, y: usize| -> u8 {
            let a = &gbuf[i];
            let mut f = if a.valid() { EDGE_NONE } else { EDGE_INVALID };
            if a.valid() {
                if x > 0 {
                    f |= pair(a, &gbuf[i - 1]);
                }
                if x + 1 < w {
                    f |= pair(a, &gbuf[i + 1]);
                }
                if y > 0 {
                    f |= pair(a, &gbuf[i - w]);
                }
                if y + 1 < h {
                    f |= pair(a, &gbuf[i + w]);
                }
            }
            f
        };
        // Bands of at least 16 rows per piece; the pixel's (x, y) stepped along, not divided out.
        for_each_piece_mut(join, &mut flags, (16 * w).max(1), &|off, band| {
            let (mut x, mut y) = (off % w, off / w);
            for (k, f) in band.iter_mut().enumerate() {
                *f = classify(off + k, x, y);
                x += 1;
                if x == w {
                    (x, y) = (0, y + 1);
                }
            }
        });
        let sat = summed_area_tables(w, h, join, |i| {
            [(flags[i] != EDGE_NONE) as u32, gbuf[i].valid() as u32]
        });
        EdgeMap {
            width,
            height,
            flags,
            sat,
        }
    }

    fn rect_sum(&self, c: usize, x0: u32, y0: u32, x1: u32, y1: u32) -> u32 {
        let (s, w1) = (&self.sat, self.width as usize + 1);
        let (x0, y0, x1, y1) = (x0 as usize, y0 as usize, x1 as usize, y1 as usize);
        s[y1 * w1 + x1][c] + s[y0 * w1 + x0][c] - s[y0 * w1 + x1][c] - s[y1 * w1 + x0][c]
    }

    /// Flagged pixels in the half-open rectangle `[x0, x1) × [y0, y1)`.
    pub fn edges_in(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> u32 {
        self.rect_sum(0, x0, y0, x1, y1)
    }

    /// Valid pixels in the half-open rectangle `[x0, x1) × [y0, y1)`.
    pub fn valid_in(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> u32 {
        self.rect_sum(1, x0, y0, x1, y1)
    }

    /// The flags of pixel `(x, y)`.
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.flags[(y * self.width + x) as usize]
    }
}

/// Two summed-area tables of a `w × h` image at once, `(w+1)·(h+1)` entries with row 0 and
/// column 0 zero: entry `(y, x)` sums `count(i)` over pixels `i` above and left of it. Built in
/// bands of rows on `join`'s threads: each band's table from zero, then (serially, one row a
/// band) the sum of the bands above it, added to each of its rows. Integer sums, so the tables
/// are the same whatever the threads.
fn summed_area_tables(
    w: usize,
    h: usize,
    join: &dyn Join,
    count: impl Fn(usize) -> [u32; 2] + Sync,
) -> Vec<[u32; 2]> {
    let w1 = w + 1;
    let mut sat = vec![[0u32; 2]; w1 * (h + 1)];
    if w == 0 || h == 0 {
        return sat;
    }
    let band_rows = h.div_ceil(4 * join.threads().max(1)).max(8);
    let mut bands: Vec<&mut [[u32; 2]]> = sat[w1..].chunks_mut(band_rows * w1).collect();
    // Each band's own table (as if the rows above it were empty).
    for_each_piece_mut(join, &mut bands, 1, &|first, part| {
        for (k, band) in part.iter_mut().enumerate() {
            let y0 = (first + k) * band_rows;
            for r in 0..band.len() / w1 {
                let mut run = [0u32; 2];
                for x in 0..w {
                    let c = count((y0 + r) * w + x);
                    run = [run[0] + c[0], run[1] + c[1]];
                    let above = if r > 0 {
                        band[(r - 1) * w1 + x + 1]
                    } else {
                        [0; 2]
                    };
                    band[r * w1 + x + 1] = [above[0] + run[0], above[1] + run[1]];
                }
            }
        }
    });
    // What the rows above each band add to every row of it: the running sum of the bands'
    // last rows.
    let mut carries: Vec<Vec<[u32; 2]>> = Vec::with_capacity(bands.len());
    let mut carry = vec![[0u32; 2]; w1];
    for band in &bands {
        carries.push(carry.clone());
        let last = &band[band.len() - w1..];
        for (c, l) in carry.iter_mut().zip(last) {
            *c = [c[0] + l[0], c[1] + l[1]];
        }
    }
    for_each_piece_mut(join, &mut bands, 1, &|first, part| {
        for (k, band) in part.iter_mut().enumerate() {
            let carry = &carries[first + k];
            for row in band.chunks_mut(w1) {
                for (v, c) in row.iter_mut().zip(carry) {
                    *v = [v[0] + c[0], v[1] + c[1]];
                }
            }
        }
    });
    sat
}

/// A pinhole camera for [`raycast_gbuffer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticCamera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub look_at: Vec3,
    /// Up vector.
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
}

impl AnalyticCamera {
    /// The unit ray direction through the centre of pixel `(x, y)` (row 0 at the top) and the
    /// camera's forward axis.
    pub fn ray(&self, x: u32, y: u32, width: u32, height: u32) -> (Vec3, Vec3) {
        let fwd = (self.look_at - self.eye).normalize();
        let right = fwd.cross(self.up).normalize();
        let up = right.cross(fwd);
        let th = math::tan(0.5 * self.fov_y_deg.to_radians());
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * th * aspect;
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * th;
        ((fwd + right * sx + up * sy).normalize(), fwd)
    }
}

/// An analytic shape for test and benchmark G-buffers (no renderer needed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnalyticShape {
    /// The parallelogram `origin + a·u + b·v`, `a, b ∈ [0, 1]`, seen from both sides.
    Quad {
        /// Corner.
        origin: Vec3,
        /// First edge.
        u: Vec3,
        /// Second edge.
        v: Vec3,
        /// Lambertian (a place for records) or not.
        diffuse: bool,
    },
    /// A sphere, seen from outside.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Lambertian or not.
        diffuse: bool,
    },
}

impl AnalyticShape {
    /// Nearest hit `(t, geometric normal)` with `t ∈ (t_min, ∞)`.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32) -> Option<(f32, Vec3)> {
        match *self {
            AnalyticShape::Quad { origin, u, v, .. } => {
                let n = u.cross(v);
                let den = n.dot(d);
                if den.abs() < 1e-12 {
                    return None;
                }
                let t = n.dot(origin - o) / den;
                if !(t > t_min) {
                    return None;
                }
                let q = o + d * t - origin;
                // Coordinates of q in the (u, v) basis through the dual basis.
                let uu = u.dot(u);
                let uv = u.dot(v);
                let vv = v.dot(v);
                let det = uu * vv - uv * uv;
                let qu = q.dot(u);
                let qv = q.dot(v);
                let a = (vv * qu - uv * qv) / det;
                let b = (uu * qv - uv * qu) / det;
                ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then(|| (t, n.normalize()))
            }
            AnalyticShape::Sphere { center, radius, .. } => {
                let oc = o - center;
                let b = oc.dot(d);
                let c = oc.dot(oc) - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = math::sqrt(disc);
                let t = if -b - s > t_min { -b - s } else { -b + s };
                (t > t_min).then(|| (t, (o + d * t - center) / radius))
            }
        }
    }

    /// Lambertian or not.
    pub fn diffuse(&self) -> bool {
        match *self {
            AnalyticShape::Quad { diffuse, .. } | AnalyticShape::Sphere { diffuse, .. } => diffuse,
        }
    }
}

/// The nearest hit `(t, unit normal, shape index)` of a ray among `shapes`.
pub fn raycast(
    shapes: &[AnalyticShape],
    o: Vec3,
    d: Vec3,
    t_min: f32,
) -> Option<(f32, Vec3, usize)> {
    let mut best: Option<(f32, Vec3, usize)> = None;
    for (i, s) in shapes.iter().enumerate() {
        if let Some((t, n)) = s.intersect(o, d, t_min) {
            if best.is_none_or(|b| t < b.0) {
                best = Some((t, n, i));
            }
        }
    }
    best
}

/// Ray-casts a G-buffer of analytic shapes (tests, benchmarks, and a reference for the devices'
/// G-buffer pass): positions, normals turned toward the camera, footprints by [`footprint`];
/// misses and non-diffuse hits are invalid.
pub fn raycast_gbuffer(
    shapes: &[AnalyticShape],
    camera: &AnalyticCamera,
    width: u32,
    height: u32,
) -> Vec<GBufferTexel> {
    let fov = camera.fov_y_deg.to_radians();
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (d, fwd) = camera.ray(x, y, width, height);
            out.push(match raycast(shapes, camera.eye, d, 0.0) {
                Some((t, n, i)) if shapes[i].diffuse() => {
                    let n = if n.dot(d) > 0.0 { -n } else { n };
                    GBufferTexel::hit(
                        camera.eye + d * t,
                        n,
                        footprint(t * d.dot(fwd), fov, height),
                    )
                }
                _ => GBufferTexel::MISS,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::ReversedJoin;

    #[test]
    fn gbuffer_grid_scales_sizes_and_block_centres() {
        // The automatic scale: full resolution up to 512×384, then the largest integer scale
        // that keeps at least 512×384 texels.
        for (w, h, s) in [
            (1, 1, 1),
            (128, 96, 1),
            (512, 384, 1),
            (1023, 767, 1),
            (1024, 768, 2),
            (1535, 1152, 2),
            (1536, 1152, 3),
            (1920, 1080, 3),
            (3840, 2160, 6),
            (100_000, 1, 1),
        ] {
            let g = GBufferGrid::auto(w, h);
            assert_eq!(g.scale, s, "{w}x{h}");
            let (px, t) = (w as u64 * h as u64, CACHE_GBUFFER_TEXELS as u64);
            let s = s as u64;
            assert!(
                (s == 1 || s * s * t <= px) && px < (s + 1) * (s + 1) * t,
                "{w}x{h}"
            );
        }
        // Scale 0 reads as 1; at 1 a texel is a pixel and its ray goes through the pixel centre,
        // bit for bit `x + 0.5`.
        let g = GBufferGrid::new(7, 5, 0);
        assert_eq!((g.scale, g.width(), g.height(), g.texels()), (1, 7, 5, 35));
        for x in 0..7 {
            assert_eq!(g.sample_point(x, 4), (x as f32 + 0.5, 4.5));
        }
        // Scale 3 on 10×4: 4×2 texels; blocks of 3 pixels, the last ones clipped to the frame.
        let g = GBufferGrid::new(10, 4, 3);
        assert_eq!((g.width(), g.height()), (4, 2));
        assert_eq!(g.sample_point(0, 0), (1.5, 1.5));
        assert_eq!(g.sample_point(2, 0), (7.5, 1.5));
        // Column 3 holds pixel 9 alone, row 1 pixel row 3 alone.
        assert_eq!(g.sample_point(3, 1), (9.5, 3.5));
    }

    #[test]
    fn summed_area_tables_match_direct_sums_in_any_banding() {
        for (w, h) in [
            (1usize, 1usize),
            (7, 3),
            (5, 8),
            (13, 9),
            (33, 100),
            (64, 513),
        ] {
            let count = |i: usize| {
                let v = (i as u32).wrapping_mul(2654435761) >> 7;
                [v & 1, (v >> 3) % 3]
            };
            let naive = {
                let mut t = vec![[0u32; 2]; (w + 1) * (h + 1)];
                for y in 0..h {
                    for x in 0..w {
                        let c = count(y * w + x);
                        for k in 0..2 {
                            t[(y + 1) * (w + 1) + x + 1][k] =
                                c[k] + t[y * (w + 1) + x + 1][k] + t[(y + 1) * (w + 1) + x][k]
                                    - t[y * (w + 1) + x][k];
                        }
                    }
                }
                t
            };
            assert!(
                summed_area_tables(w, h, &Serial, count) == naive,
                "{w}x{h} serial"
            );
            assert!(
                summed_area_tables(w, h, &ReversedJoin(64), count) == naive,
                "{w}x{h} banded"
            );
        }
        assert_eq!(
            summed_area_tables(0, 4, &ReversedJoin(64), |_| [1, 1]).len(),
            5
        );
    }

    #[test]
    fn irradiance_gbuffer_layout_and_edges() {
        assert_eq!(core::mem::size_of::<GBufferTexel>(), 32);
        assert_eq!(core::mem::align_of::<GBufferTexel>(), 4);
        // Near plane on the left half at z = −2, far plane on the right at z = −6.
        let (w, h) = (32u32, 16u32);
        let cam = AnalyticCamera {
            eye: Vec3::ZERO,
            look_at: -Vec3::Z,
            up: Vec3::Y,
            fov_y_deg: 40.0,
        };
        let shapes = [
            AnalyticShape::Quad {
                origin: Vec3::new(-10.0, -10.0, -2.0),
                u: Vec3::new(10.0, 0.0, 0.0),
                v: Vec3::new(0.0, 20.0, 0.0),
                diffuse: true,
            },
            AnalyticShape::Quad {
                origin: Vec3::new(-30.0, -30.0, -6.0),
                u: Vec3::new(60.0, 0.0, 0.0),
                v: Vec3::new(0.0, 60.0, 0.0),
                diffuse: true,
            },
        ];
        let g = raycast_gbuffer(&shapes, &cam, w, h);
        let e = EdgeMap::new(&g, w, h, 2.0, 0.97);
        for y in 0..h {
            for x in 0..w {
                let f = e.at(x, y);
                let expect = if x == 15 || x == 16 {
                    EDGE_SILHOUETTE
                } else {
                    EDGE_NONE
                };
                assert_eq!(f, expect, "({x},{y})");
            }
        }
        assert_eq!(e.edges_in(0, 0, 15, h), 0);
        assert_eq!(e.edges_in(14, 3, 17, 5), 4);
        assert_eq!(e.valid_in(0, 0, w, h), w * h);
        // Footprint grows with depth.
        assert!((g[0].footprint() * 3.0 - g[(w - 1) as usize].footprint()).abs() < 1e-5);
    }
}
