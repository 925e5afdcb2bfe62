//! The stage functions, one path (or one tile, for save) at a time. Backends call them in loops
//! (CPU) or mirror them line by line (WGSL).

use glam::Vec3;

use super::path::{
    path_shadow_rays, FrameParams, PathState, MODE_HYBRID, PATH_ALIVE, PATH_CACHED, PATH_GATHER,
    PATH_GATHER_FIRST, PATH_SPECULAR,
};
use crate::bsdf;
use crate::convergence::{pixel_error, FilmPixel, TileRecord};
use crate::geometry::{offset_ray_origin_bounded, Hit, Ray};
use crate::irradiance::IrradianceCache;
use crate::math;
use crate::sampling::{Dim, Frame, PathRng};
use crate::scene::lights::luminance;
use crate::scene::MaterialKind;
use crate::scene::{CameraFrame, Material, PreparedScene, SurfacePoint};

/// Stage 1, ray generation: the path and camera ray of slot `id` of a pass over `tiles` at
/// `frame.rays_per_pixel` samples per pixel. Slot layout: `id = (k·rpp + s)·T² + m` for the
/// `k`-th tile, sample `s` and Morton pixel `m`. `None` for padding pixels outside the image and
/// for samples beyond a tile's `samples`.
pub fn generate(
    frame: &FrameParams,
    cam: &CameraFrame,
    tiles: &[TileRecord],
    id: u32,
) -> Option<(PathState, Ray)> {
    let t2 = frame.tile_edge * frame.tile_edge;
    let rpp = frame.rays_per_pixel.max(1);
    let k = id / (rpp * t2);
    let s = (id / t2) % rpp;
    let m = id % t2;
    let tile = tiles.get(k as usize)?;
    if s >= tile.samples {
        return None;
    }
    let (lx, ly) = crate::tiles::morton_decode(m);
    let x = (tile.index % frame.tiles_x) * frame.tile_edge + lx;
    let y = (tile.index / frame.tiles_x) * frame.tile_edge + ly;
    if x >= frame.width || y >= frame.height {
        return None;
    }
    let pixel = y * frame.width + x;
    let sample = tile.counter + s;
    let rng = PathRng::new(frame.seed, pixel, sample);
    let (jx, jy) = crate::sampling::pixel_jitter(frame.seed, pixel, sample);
    let (fx, fy) = (x as f32 + jx, y as f32 + jy);
    let lens = [rng.at(0, Dim::LensU), rng.at(0, Dim::LensV)];
    let (origin, dir, time) = cam.generate(fx, fy, lens, rng.at(0, Dim::Time));
    let path = PathState {
        throughput: [1.0; 3],
        rng_key: rng.key(),
        radiance: [0.0; 3],
        slot: tile.index * t2 + m,
        bounce: 0,
        flags: PATH_ALIVE | PATH_SPECULAR,
        bsdf_pdf: 0.0,
        eta: 1.0,
        time,
        id,
        sample,
        pixel,
    };
    Some((path, Ray::new(origin, dir, 0.0, f32::INFINITY)))
}

/// The local view of a path vertex: the hit's surface point, its shading frame and the
/// direction back along the ray in that frame. Shadow, shade and materials all need it; a
/// backend may build it once per bounce ([`path_vertex`]) and pass it to the `*_at` stage
/// variants, which then compute exactly what the plain stages compute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    /// Position, normals and material of the hit.
    pub sp: SurfacePoint,
    /// Shading frame around `sp.ns`.
    pub frame: Frame,
    /// Unit direction toward the ray's origin, in `frame`.
    pub wo: Vec3,
}

impl Vertex {
    /// The vertex's material.
    #[inline]
    fn material<'a>(&self, scene: &'a PreparedScene) -> &'a Material {
        &scene.materials[self.sp.material as usize]
    }
}

/// The vertex at `hit` of `ray` (a hit of the scene).
#[inline]
pub fn vertex(scene: &PreparedScene, ray: &Ray, hit: &Hit) -> Vertex {
    let sp = scene.surface(hit.triangle, hit.u, hit.v);
    let frame = Frame::new(sp.ns);
    let wo_world = -ray.d().normalize();
    Vertex {
        sp,
        frame,
        wo: frame.to_local(wo_world),
    }
}

/// The vertex the shadow, shade and materials stages of this bounce work on: `None` for a
/// dead path or a missed ray (those stages then do nothing but end the path).
#[inline]
pub fn path_vertex(
    scene: &PreparedScene,
    path: &PathState,
    ray: &Ray,
    hit: &Hit,
) -> Option<Vertex> {
    (path.alive() && hit.is_hit()).then(|| vertex(scene, ray, hit))
}

/// One next-event light sample at a vertex.
struct NeeSample {
    /// Shadow ray to the light point.
    ray: Ray,
    /// Unit direction to the light (world).
    wi: Vec3,
    /// `L_e · cosθ_y / (|x−y|² · p_A)`.
    le_over_p: Vec3,
    /// Solid-angle pdf of the light sample.
    pdf: f32,
}

/// How far a shadow ray's end is lifted off the light, relative to the ray's length: the
/// triangle test's own `t` error there is up to ≈ 15 ε of the length (PBRT-v3 §3.9.6), so the
/// light's triangle stays past `t = 1`.
pub const SHADOW_END_RELATIVE: f32 = 64.0 * f32::EPSILON;

/// The end of a shadow ray toward a light sample at `point` (coordinates within `err`, front
/// normal `normal` facing the vertex, `dist` away): lifted toward the vertex past both the
/// point's error and the triangle test's error at that distance.
#[inline]
pub fn shadow_target(point: Vec3, err: f32, normal: Vec3, dist: f32) -> Vec3 {
    offset_ray_origin_bounded(point, err.max(SHADOW_END_RELATIVE * dist), normal)
}

/// Light sample `k` of the vertex at `bounce`; `None` when it cannot contribute (no lights, the
/// light faces away, a degenerate distance).
#[inline]
fn nee_sample(
    scene: &PreparedScene,
    rng: &PathRng,
    bounce: u32,
    k: u32,
    v: &Vertex,
) -> Option<NeeSample> {
    let d = Dim::Light as u32 + 3 * k;
    let u = [
        rng.get(bounce, d),
        rng.get(bounce, d + 1),
        rng.get(bounce, d + 2),
    ];
    let ls = scene
        .lights
        .sample(&scene.tris, &scene.tri_material, &scene.materials, u)?;
    let to = ls.point - v.sp.p;
    let dist2 = to.length_squared();
    if !(dist2 > 0.0) || !dist2.is_finite() {
        return None;
    }
    let dist = math::sqrt(dist2);
    let wi = to / dist;
    let cos_y = -ls.normal.dot(wi);
    if cos_y <= 0.0 {
        return None; // one-sided emitter seen from behind
    }
    let le = scene.materials[scene.tri_material[ls.triangle as usize] as usize].emission();
    let side = if wi.dot(v.sp.ng) >= 0.0 {
        v.sp.ng
    } else {
        -v.sp.ng
    };
    let origin = offset_ray_origin_bounded(v.sp.p, v.sp.p_err, side);
    let target = shadow_target(ls.point, ls.point_err, ls.normal, dist);
    let ray = Ray::new(origin, target - origin, 0.0, math::next_down(1.0));
    Some(NeeSample {
        ray,
        wi,
        le_over_p: le * (cos_y / (dist2 * ls.pdf_area)),
        pdf: ls.pdf_area * dist2 / cos_y,
    })
}

#[inline]
fn does_nee(frame: &FrameParams, scene: &PreparedScene, path: &PathState, m: &Material) -> bool {
    path.bounce + 1 < frame.max_depth && !m.kind().is_delta() && !scene.lights.is_empty()
}

/// Stage 4, shadow: traces the `frame.shadow_rays` light samples of a path's vertex and returns
/// the bit mask of the unoccluded ones, plus the number of shadow rays traced.
pub fn shadow(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &PathState,
    ray: &Ray,
    hit: &Hit,
    occluded: impl Fn(&Ray) -> bool,
) -> (u32, u32) {
    let v = path_vertex(scene, path, ray, hit);
    shadow_at(scene, frame, path, v.as_ref(), occluded)
}

/// [`shadow`] at the bounce's vertex `v` (from [`path_vertex`] for the same path, ray and hit).
pub fn shadow_at(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &PathState,
    v: Option<&Vertex>,
    occluded: impl Fn(&Ray) -> bool,
) -> (u32, u32) {
    let Some(v) = v.filter(|_| path.alive()) else {
        return (0, 0);
    };
    if !does_nee(frame, scene, path, v.material(scene)) {
        return (0, 0);
    }
    let rng = PathRng::from_key(path.rng_key);
    let (mut mask, mut traced) = (0u32, 0u32);
    for k in 0..path_shadow_rays(frame, path).min(32) {
        if let Some(s) = nee_sample(scene, &rng, path.bounce, k, v) {
            traced += 1;
            if !occluded(&s.ray) {
                mask |= 1 << k;
            }
        }
    }
    (mask, traced)
}

#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 {
        a2 / (a2 + b2)
    } else {
        0.0
    }
}

/// [`shade`]'s report on the irradiance cache.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CacheUse {
    /// No lookup (pt mode, a non-Lambertian vertex, or a miss of the scene).
    None,
    /// The cache answered; the path ends here.
    Hit,
    /// The cache had no valid record: the vertex falls back to path tracing.
    Miss,
}

/// Stage 5, shading: adds the emission seen at the hit (MIS-weighted against light sampling) and
/// the direct light of the unoccluded shadow samples in `mask`. In hybrid mode a Lambertian vertex
/// also adds `(ρ/π)·E_cache` and ends the path (its diffuse lobe is never BSDF-sampled, so its
/// light samples take full weight); a cache miss falls back to path tracing at that vertex.
pub fn shade(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &mut PathState,
    ray: &Ray,
    hit: &Hit,
    mask: u32,
    cache: Option<&IrradianceCache>,
) -> CacheUse {
    let v = path_vertex(scene, path, ray, hit);
    shade_at(scene, frame, path, ray, hit, v.as_ref(), mask, cache)
}

/// [`shade`] at the bounce's vertex `v` (from [`path_vertex`] for the same path, ray and hit).
#[allow(clippy::too_many_arguments)]
pub fn shade_at(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &mut PathState,
    ray: &Ray,
    hit: &Hit,
    v: Option<&Vertex>,
    mask: u32,
    cache: Option<&IrradianceCache>,
) -> CacheUse {
    if !path.alive() || !hit.is_hit() {
        return CacheUse::None;
    }
    let Some(v) = v else {
        return CacheUse::None;
    };
    let material = v.material(scene);
    let beta = path.beta();
    let mut l = path.l();
    // Emission: one-sided, from the front (counter-clockwise) face; a gather ray's first hit
    // skips it (direct light is NEE's).
    if material.is_emissive() && path.flags & PATH_GATHER_FIRST == 0 {
        let d = ray.d();
        let cos_y = -v.sp.ng.dot(d) / d.length();
        if cos_y > 0.0 {
            let le = material.emission();
            let w = if path.flags & PATH_SPECULAR != 0 {
                1.0
            } else {
                let dist2 = hit.t * hit.t * d.length_squared();
                let p_light = scene.lights.pdf_area(le) * dist2 / cos_y;
                power_heuristic(
                    path.bsdf_pdf,
                    path_shadow_rays(frame, path) as f32 * p_light,
                )
            };
            l += beta * le * w;
        }
    }
    // Hybrid mode: the secondary diffuse light of a Lambertian vertex comes from the cache.
    let mut used = CacheUse::None;
    if frame.mode == MODE_HYBRID && material.kind() == MaterialKind::Lambert {
        if let Some(cache) = cache {
            let n = if v.wo.z < 0.0 { -v.sp.ns } else { v.sp.ns };
            match cache.lookup_with_noise(v.sp.p, n) {
                Some((e, sd)) => {
                    let c = beta * material.albedo() * core::f32::consts::FRAC_1_PI * e;
                    l += c;
                    path.flags |= PATH_CACHED;
                    path.bsdf_pdf = cached_noise(c, e, sd);
                    used = CacheUse::Hit;
                }
                None => used = CacheUse::Miss,
            }
        }
    }
    if mask != 0 && does_nee(frame, scene, path, material) {
        let rng = PathRng::from_key(path.rng_key);
        let count = path_shadow_rays(frame, path);
        let n = count as f32;
        let full_weight = path.flags & PATH_CACHED != 0;
        for k in 0..count.min(32) {
            if mask & (1 << k) == 0 {
                continue;
            }
            let Some(s) = nee_sample(scene, &rng, path.bounce, k, v) else {
                continue;
            };
            let e = bsdf::eval(material, v.wo, v.frame.to_local(s.wi));
            if e.value == Vec3::ZERO {
                continue;
            }
            let w = if full_weight {
                1.0
            } else {
                power_heuristic(n * s.pdf, e.pdf)
            };
            l += beta * e.value * s.le_over_p * (w / n);
        }
    }
    path.radiance = l.to_array();
    used
}

/// The standard deviation of the luminance of the cached light `c = β·(ρ/π)·E`, given the
/// standard deviation `sd` of `E`'s luminance: the relative error `sd / Y(E)` carried over to
/// `Y(c)` (0 where `E` is black).
#[inline]
fn cached_noise(c: Vec3, e: Vec3, sd: f32) -> f32 {
    let y = luminance(e);
    if y > 0.0 {
        luminance(c) * (sd / y)
    } else {
        0.0
    }
}

/// Stage 6, materials: samples the continuation ray, applies Russian roulette (Mitsuba's rule:
/// from depth `rr_depth`, `q = min(max(β)·η², 0.95)`), or ends the path. Returns whether the path
/// lives on; `ray` becomes the next ray.
pub fn materials(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &mut PathState,
    ray: &mut Ray,
    hit: &Hit,
) -> bool {
    // Only a path that goes on needs its vertex (the early outs of materials_at).
    let goes_on = path.alive()
        && hit.is_hit()
        && path.bounce + 1 < frame.max_depth
        && path.flags & PATH_CACHED == 0;
    let v = goes_on.then(|| vertex(scene, ray, hit));
    materials_at(scene, frame, path, ray, hit, v.as_ref())
}

/// [`materials`] at the bounce's vertex `v` (from [`path_vertex`] for the same path, ray and
/// hit, taken before this call replaces `ray`).
pub fn materials_at(
    scene: &PreparedScene,
    frame: &FrameParams,
    path: &mut PathState,
    ray: &mut Ray,
    hit: &Hit,
    v: Option<&Vertex>,
) -> bool {
    if !path.alive() {
        return false;
    }
    let kill = |path: &mut PathState| {
        path.flags &= !PATH_ALIVE;
        false
    };
    if !hit.is_hit() || path.bounce + 1 >= frame.max_depth || path.flags & PATH_CACHED != 0 {
        return kill(path);
    }
    let Some(v) = v else {
        return kill(path);
    };
    let rng = PathRng::from_key(path.rng_key);
    let b = path.bounce;
    let u = [
        rng.at(b, Dim::Bsdf0),
        rng.at(b, Dim::Bsdf1),
        rng.at(b, Dim::Bsdf2),
    ];
    let Some(bs) = bsdf::sample(v.material(scene), v.wo, u) else {
        return kill(path);
    };
    let wi = v.frame.to_world(bs.wi).normalize();
    let mut beta = path.beta() * bs.weight;
    let eta = path.eta * bs.eta;
    // Mitsuba increments depth before its roulette test: roulette applies once bounce + 1 >= rr_depth.
    if path.bounce + 1 >= frame.rr_depth {
        let q = (beta.max_element() * eta * eta).min(0.95);
        if !(q > 0.0) || rng.at(b, Dim::Roulette) >= q {
            return kill(path);
        }
        beta /= q;
    }
    if !(beta.max_element() > 0.0) || !beta.is_finite() {
        return kill(path);
    }
    let side = if wi.dot(v.sp.ng) >= 0.0 {
        v.sp.ng
    } else {
        -v.sp.ng
    };
    *ray = Ray::new(
        offset_ray_origin_bounded(v.sp.p, v.sp.p_err, side),
        wi,
        0.0,
        f32::INFINITY,
    );
    path.throughput = beta.to_array();
    path.eta = eta;
    path.bsdf_pdf = bs.pdf;
    // A gather path stays one (PATH_GATHER); every other flag is per vertex.
    path.flags = (path.flags & PATH_GATHER)
        | if bs.delta {
            PATH_ALIVE | PATH_SPECULAR
        } else {
            PATH_ALIVE
        };
    path.bounce += 1;
    true
}

/// Stage 7, save, for the `k`-th tile of the pass: adds each pixel's `tile.samples` results
/// (`result(id)` gives a path's [`PathState::result`] by slot id) into its odd/even sums (by
/// sample-index parity; the cache noise into `w`) and returns the tile with `counter` advanced
/// and `max_diff` measured, plus the number of non-finite samples replaced by zero.
pub fn save_tile(
    frame: &FrameParams,
    k: u32,
    tile: &TileRecord,
    film: &mut [FilmPixel],
    result: impl Fn(u32) -> [f32; 4],
) -> (TileRecord, u32) {
    let t2 = frame.tile_edge * frame.tile_edge;
    let rpp = frame.rays_per_pixel.max(1);
    let counter = tile.counter + tile.samples;
    let mut max_diff = 0.0f32;
    let mut invalid = 0;
    for m in 0..t2 {
        let (lx, ly) = crate::tiles::morton_decode(m);
        let x = (tile.index % frame.tiles_x) * frame.tile_edge + lx;
        let y = (tile.index / frame.tiles_x) * frame.tile_edge + ly;
        if x >= frame.width || y >= frame.height {
            continue;
        }
        let px = &mut film[m as usize];
        for s in 0..tile.samples {
            let r = result((k * rpp + s) * t2 + m);
            let (mut l, mut noise) = (Vec3::new(r[0], r[1], r[2]), r[3]);
            if !l.is_finite() {
                (l, noise) = (Vec3::ZERO, 0.0);
                invalid += 1;
            }
            if !noise.is_finite() {
                noise = 0.0;
            }
            let sums = if (tile.counter + s) % 2 == 1 {
                &mut px.odd
            } else {
                &mut px.even
            };
            sums[0] += l.x;
            sums[1] += l.y;
            sums[2] += l.z;
            sums[3] += noise;
        }
        max_diff = max_diff.max(pixel_error(px, counter));
    }
    let out = TileRecord {
        index: tile.index,
        counter,
        max_diff,
        samples: tile.samples,
    };
    (out, invalid)
}
