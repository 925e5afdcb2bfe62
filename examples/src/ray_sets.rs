//! The GPU benchmark's ray sets, shared by the programs that trace them: camera rays through
//! every pixel of a `width × height` image, tile by tile (16×16 tiles in Morton order, the
//! renderer's dispatch order), and from their hits one cosine-distributed diffuse bounce and one
//! shadow ray toward a light sample each.
//!
//! Every random number is a [`PathRng`] draw keyed by the pixel (primary jitter) or the primary
//! ray's index (bounce direction, light sample), so the sets are the same on every run and
//! every backend.

use candela_core::geometry::{offset_ray_origin, Hit, Ray};
use candela_core::math::next_down;
use candela_core::sampling::{cosine_hemisphere, Frame, PathRng};
use candela_core::scene::PreparedScene;
use candela_core::tiles::morton_decode;

/// Tile side of the dispatch order.
pub const TILE: u32 = 16;

/// The pixels of a `width × height` image in dispatch order: 16×16 tiles row by row, Morton
/// order inside a tile, pixels outside the image skipped.
pub fn primary_pixels(width: u32, height: u32) -> Vec<[u32; 2]> {
    let mut px = Vec::with_capacity(width as usize * height as usize);
    for ty in 0..height.div_ceil(TILE) {
        for tx in 0..width.div_ceil(TILE) {
            for m in 0..TILE * TILE {
                let (lx, ly) = morton_decode(m);
                let (x, y) = (tx * TILE + lx, ty * TILE + ly);
                if x < width && y < height {
                    px.push([x, y]);
                }
            }
        }
    }
    px
}

/// Camera rays through every pixel in [`primary_pixels`] order, jittered inside the pixel
/// (`PathRng::new(1, y·width + x, 0)`, bounce 0, dimensions 0 and 1), pinhole lens sample,
/// shutter open, `t` in `[0, ∞)`.
pub fn primary_rays(scene: &PreparedScene, width: u32, height: u32) -> Vec<Ray> {
    primary_rays_per_pixel(scene, width, height, 1)
}

/// `rpp` camera rays per pixel in the renderer's lane order (`integrator::stages`: tile by
/// tile, then sample `s`, then the tile's pixels in Morton order), sample `s` jittered with
/// `PathRng::new(1, y·width + x, s)`; `rpp = 1` is [`primary_rays`]. These are the rays of one
/// primary pass of a render at `rpp` samples per pixel.
pub fn primary_rays_per_pixel(
    scene: &PreparedScene,
    width: u32,
    height: u32,
    rpp: u32,
) -> Vec<Ray> {
    let cam = scene.camera.frame(width, height);
    let pixels = primary_pixels(width, height);
    let mut rays = Vec::with_capacity(pixels.len() * rpp as usize);
    // primary_pixels lists whole tiles (edge tiles clipped) in order; group them back.
    let mut start = 0;
    while start < pixels.len() {
        let tile = [pixels[start][0] / TILE, pixels[start][1] / TILE];
        let end = start
            + pixels[start..]
                .iter()
                .take_while(|p| [p[0] / TILE, p[1] / TILE] == tile)
                .count();
        for s in 0..rpp {
            for &[x, y] in &pixels[start..end] {
                let r = PathRng::new(1, y * width + x, s);
                let (o, d, _) = cam.generate(
                    x as f32 + r.get(0, 0),
                    y as f32 + r.get(0, 1),
                    [0.5, 0.5],
                    0.0,
                );
                rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
            }
        }
        start = end;
    }
    rays
}

/// Bounce and shadow rays made from the primary hits, each with the index of the primary ray it
/// starts from.
#[derive(Clone, Debug, Default)]
pub struct SecondaryRays {
    /// Cosine-distributed diffuse bounces about the geometric normal turned toward the viewer.
    pub bounce: Vec<Ray>,
    /// For each bounce ray, the index of its primary ray.
    pub bounce_from: Vec<u32>,
    /// Rays from the same offset origins to a light sample, `t` in `[0, next_down(1)]`.
    pub shadow: Vec<Ray>,
    /// For each shadow ray, the index of its primary ray.
    pub shadow_from: Vec<u32>,
}

/// The bounce and shadow rays from the hits `hits[i]` of `primary[i]` (misses make none; a
/// shadow ray is made only where the light table gives a sample). Random numbers:
/// `PathRng::new(2, i, 0)` at bounce 1, dimensions 5–6 (direction) and 16–18 (light sample).
pub fn secondary_rays(scene: &PreparedScene, primary: &[Ray], hits: &[Hit]) -> SecondaryRays {
    let mut out = SecondaryRays::default();
    for (i, (r, h)) in primary.iter().zip(hits).enumerate() {
        if !h.is_hit() {
            continue;
        }
        let sp = scene.surface(h.triangle, h.u, h.v);
        let ng = if sp.ng.dot(r.d()) < 0.0 {
            sp.ng
        } else {
            -sp.ng
        };
        let rng = PathRng::new(2, i as u32, 0);
        let local = cosine_hemisphere(rng.get(1, 5), rng.get(1, 6));
        let d = Frame::new(ng).to_world(local);
        let o = offset_ray_origin(sp.p, ng);
        out.bounce.push(Ray::new(o, d, 0.0, f32::INFINITY));
        out.bounce_from.push(i as u32);
        let u = [rng.get(1, 16), rng.get(1, 17), rng.get(1, 18)];
        if let Some(ls) = scene
            .lights
            .sample(&scene.tris, &scene.tri_material, &scene.materials, u)
        {
            let target = offset_ray_origin(ls.point, ls.normal);
            out.shadow
                .push(Ray::new(o, target - o, 0.0, next_down(1.0)));
            out.shadow_from.push(i as u32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use candela_core::accel::KdParams;

    #[test]
    fn rays_per_pixel_follow_the_renderers_lane_order() {
        let loaded = candela_io::builtin_scene();
        let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
        // 40×20: a clipped column of tiles and a clipped row.
        let (w, h) = (40, 20);
        let one = primary_rays(&scene, w, h);
        let three = primary_rays_per_pixel(&scene, w, h, 3);
        assert_eq!(one.len(), (w * h) as usize);
        assert_eq!(three.len(), 3 * one.len());
        // Tile by tile: the tile's pixels for sample 0 (the 1-rpp rays), then samples 1 and 2
        // of the same pixels with other jitter.
        let pixels = primary_pixels(w, h);
        let mut at = 0;
        let mut start = 0;
        while start < pixels.len() {
            let tile = [pixels[start][0] / TILE, pixels[start][1] / TILE];
            let len = pixels[start..]
                .iter()
                .take_while(|p| [p[0] / TILE, p[1] / TILE] == tile)
                .count();
            assert_eq!(three[at..at + len], one[start..start + len]);
            for s in 1..3 {
                let block = &three[at + s * len..at + (s + 1) * len];
                assert!(block
                    .iter()
                    .zip(&one[start..start + len])
                    .all(|(a, b)| a.origin == b.origin && a.dir != b.dir));
            }
            at += 3 * len;
            start += len;
        }
        assert_eq!(at, three.len());
    }
}
