//! The two extra per-ray stages of the hybrid mode: the G-buffer ray and the gather-path start.

use glam::Vec3;

use super::path::{PathState, PATH_ALIVE, PATH_GATHER, PATH_GATHER_FIRST};
use super::stages::shadow_target;
use crate::geometry::{offset_ray_origin_bounded, Ray};
use crate::irradiance::{footprint, CachePoint, GBufferGrid, GBufferTexel, Stratification};
use crate::sampling::PathRng;
use crate::scene::{CameraFrame, MaterialKind, PreparedScene};

/// Salt that keeps gather-ray random streams apart from camera paths.
pub const GATHER_SEED_SALT: u32 = 0x5BD1_E995;
/// Multiplier that spreads gather streams ([`CachePoint::gather_stream`]) over the seed
/// (stream 0 keeps the plain salted seed).
pub const GATHER_STREAM_MIX: u32 = 0x9E37_79B9;

/// The random seed of gather stream `stream` in a frame of seed `seed`.
#[inline]
pub fn gather_seed(seed: u32, stream: u32) -> u32 {
    seed ^ GATHER_SEED_SALT ^ stream.wrapping_mul(GATHER_STREAM_MIX)
}

/// Salt of the direct-light probe's random streams ([`direct_probe`]).
pub const DIRECT_PROBE_SALT: u32 = 0x27D4_EB2F;

/// Light sample `k` of the direct-light probe at cache point `point` (index `point_index` of
/// its batch, gather stream `point.gather_stream()`): the shadow ray toward the sample and the
/// irradiance it adds at the point if unoccluded, `L_e · cosθ_y · cosθ_x / (|x−y|² · p_A)`.
/// `None` when the sample cannot contribute (no lights, either side facing away, a degenerate
/// distance). The cache phase uses the probe's mean only to judge how much a record's
/// indirect noise matters against the point's whole irradiance.
pub fn direct_probe(
    scene: &PreparedScene,
    seed: u32,
    point: &CachePoint,
    point_index: u32,
    k: u32,
) -> Option<(Ray, Vec3)> {
    let rng = PathRng::new(
        gather_seed(seed, point.gather_stream()) ^ DIRECT_PROBE_SALT,
        point_index,
        0,
    );
    let u = [
        rng.get(0, 3 * k),
        rng.get(0, 3 * k + 1),
        rng.get(0, 3 * k + 2),
    ];
    let ls = scene
        .lights
        .sample(&scene.tris, &scene.tri_material, &scene.materials, u)?;
    let n = point.n().normalize_or(Vec3::Z);
    let to = ls.point - point.p();
    let dist2 = to.length_squared();
    if !(dist2 > 0.0) || !dist2.is_finite() {
        return None;
    }
    let dist = crate::math::sqrt(dist2);
    let wi = to / dist;
    let (cos_x, cos_y) = (wi.dot(n), -ls.normal.dot(wi));
    if cos_x <= 0.0 || cos_y <= 0.0 || !(ls.pdf_area > 0.0) {
        return None;
    }
    let le = scene.materials[scene.tri_material[ls.triangle as usize] as usize].emission();
    // The point already lies just off its surface (texel_from_hit), so it is the origin.
    let origin = point.p();
    let target = shadow_target(ls.point, ls.point_err, ls.normal, dist);
    let ray = Ray::new(origin, target - origin, 0.0, crate::math::next_down(1.0));
    Some((ray, le * (cos_x * cos_y / (dist2 * ls.pdf_area))))
}

/// The pinhole ray through film point `(px, py)` (frame pixels) at shutter open (lens centre).
pub fn gbuffer_ray(cam: &CameraFrame, px: f32, py: f32) -> Ray {
    let (o, d, _) = cam.generate(px, py, [0.5, 0.5], 0.0);
    Ray::new(o, d, 0.0, f32::INFINITY)
}

/// G-buffer texel `(x, y)` of `grid` (at scale 1, pixel `(x, y)`): the first hit of the ray
/// through its block's centre ([`GBufferGrid::sample_point`]) if that is a Lambertian surface
/// (a place for a cache record), else a miss texel.
pub fn gbuffer_texel(
    scene: &PreparedScene,
    cam: &CameraFrame,
    grid: &GBufferGrid,
    x: u32,
    y: u32,
) -> GBufferTexel {
    let (px, py) = grid.sample_point(x, y);
    let ray = gbuffer_ray(cam, px, py);
    let hit = scene.tree.intersect(&scene.tris, &ray);
    texel_from_hit(scene, cam, grid.scale, &ray, &hit)
}

/// The texel of a camera ray's closest hit in a G-buffer of `scale` frame pixels a texel (split
/// out so GPU read-backs can reuse it).
///
/// Its position is the hit point moved off the surface past its rounding error, toward the
/// side its normal faces ([`offset_ray_origin_bounded`] along the geometric normal, as the path
/// tracer spawns rays): a cache point starts its gather and probe rays there. The move is a few
/// unit roundoffs of the triangle's coordinates, nothing a record's position or the placement
/// can see, and it scales with the triangle, so a scene 1e-6 across gathers what a unit one does.
/// Its footprint is the texel's: `scale` pixel footprints.
pub fn texel_from_hit(
    scene: &PreparedScene,
    cam: &CameraFrame,
    scale: u32,
    ray: &Ray,
    hit: &crate::geometry::Hit,
) -> GBufferTexel {
    if !hit.is_hit() {
        return GBufferTexel::MISS;
    }
    let sp = scene.surface(hit.triangle, hit.u, hit.v);
    if scene.materials[sp.material as usize].kind() != MaterialKind::Lambert {
        return GBufferTexel::MISS;
    }
    let d = ray.d();
    let n = if sp.ns.dot(d) > 0.0 { -sp.ns } else { sp.ns };
    // Depth along the view axis: the camera looks down -w.
    let w_axis = Vec3::new(cam.w0[0], cam.w0[1], cam.w0[2]);
    let depth = (hit.t * d).dot(-w_axis).max(0.0);
    let fov_y = 2.0 * crate::math::atan2(cam.eye0[3], 1.0);
    let side = if sp.ng.dot(n) < 0.0 { -sp.ng } else { sp.ng };
    let p = offset_ray_origin_bounded(sp.p, sp.p_err, side);
    GBufferTexel::hit(p, n, footprint(depth, fov_y, cam.size[1]) * scale as f32)
}

/// The path of gather ray `ray_index` of cache point `point_index`: a cosine-weighted ray in
/// stratum `ray_index` of `strat` (throughput 1: the cosine/π pdf cancels, so
/// `E = π · mean L`). Its bounce counter starts at 1 (the point itself is a depth-0 vertex) and
/// its first hit does not count emission ([`PATH_GATHER_FIRST`]), and it samples one light per
/// vertex ([`PATH_GATHER`]). `id` is the result slot. The
/// random numbers are keyed by the frame seed and the point's gather stream ([`gather_seed`]),
/// the point's index in the call and the ray index.
pub fn generate_gather(
    seed: u32,
    point: &CachePoint,
    point_index: u32,
    strat: &Stratification,
    ray_index: u32,
    id: u32,
) -> (PathState, Ray) {
    let rng = PathRng::new(
        gather_seed(seed, point.gather_stream()),
        point_index,
        ray_index,
    );
    let n = point.n().normalize_or(Vec3::Z);
    let dir = strat.world_direction(n, ray_index, rng.get(0, 0), rng.get(0, 1));
    // The point already lies just off its surface (texel_from_hit), so it is the origin.
    let origin = point.p();
    let path = PathState {
        throughput: [1.0; 3],
        rng_key: rng.key(),
        radiance: [0.0; 3],
        slot: point_index,
        bounce: 1,
        flags: PATH_ALIVE | PATH_GATHER_FIRST | PATH_GATHER,
        bsdf_pdf: dir.dot(n).max(0.0) * core::f32::consts::FRAC_1_PI,
        eta: 1.0,
        time: 0.0,
        id,
        sample: ray_index,
        pixel: point_index,
    };
    (path, Ray::new(origin, dir, 0.0, f32::INFINITY))
}
