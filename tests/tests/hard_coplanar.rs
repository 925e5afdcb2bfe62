//! ALGORITHMS.md §13.8, coplanar overlapping triangles: at equal `t` the lowest triangle index
//! wins, deterministically, on every backend and whichever kd-tree leaves the copies fall in.
//! Checked on traced rays and on a render where the two overlapping faces differ (black vs
//! emitting), which shows the rule in the image.

use candela_core::geometry::Ray;
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::brute::brute_f32;
use candela_tests::harness::for_each_backend;
use candela_tests::rng::TestRng;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

/// Is `p` (in the plane z = 0) inside triangle `t` by more than `margin`?
fn inside(t: [Vec3; 3], p: Vec3, margin: f64) -> bool {
    let e = |a: Vec3, b: Vec3| {
        let (ax, ay, bx, by) = (a.x as f64, a.y as f64, b.x as f64, b.y as f64);
        let (px, py) = (p.x as f64, p.y as f64);
        let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
        ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) / len
    };
    let s = [e(t[0], t[1]), e(t[1], t[2]), e(t[2], t[0])];
    s.iter().all(|&d| d > margin) || s.iter().all(|&d| d < -margin)
}

/// Rays aimed at random points of the plane z = 0 from random directions above it, with the
/// lowest index among `plane` that covers each point (points within 1e-4 of an edge of any of
/// them are skipped: there rounding may pick a neighbour).
fn aimed_rays(plane: &[(u32, [Vec3; 3])], n: usize, rng: &mut TestRng) -> Vec<(Ray, u32)> {
    let mut out = Vec::new();
    while out.len() < n {
        let target = Vec3::new(
            rng.range(-2.0, 2.0) as f32,
            rng.range(-2.0, 2.0) as f32,
            0.0,
        );
        let mut winner = None;
        let mut near_edge = false;
        for (i, t) in plane {
            if inside(*t, target, 1e-4) {
                winner = winner.or(Some(*i));
            } else if inside(*t, target, -1e-4) {
                near_edge = true;
            }
        }
        let (Some(w), false) = (winner, near_edge) else {
            continue;
        };
        let o = target + rng.hemisphere(Vec3::Z) * 4.0;
        out.push((Ray::new(o, target - o, 0.0, f32::INFINITY), w));
    }
    out
}

/// 300 random triangles below the plane, so the tree splits and copies land in different
/// leaves.
fn clutter(b: &mut SceneBuilder, m: u32, rng: &mut TestRng) {
    for _ in 0..300 {
        let c = Vec3::new(
            rng.range(-3.0, 3.0) as f32,
            rng.range(-3.0, 3.0) as f32,
            rng.range(-3.0, -0.5) as f32,
        );
        b.tri(
            c,
            c + rng.unit_vector() * 0.2,
            c + rng.unit_vector() * 0.2,
            m,
        );
    }
}

fn random_plane_tri(rng: &mut TestRng) -> [Vec3; 3] {
    let c = Vec3::new(
        rng.range(-1.0, 1.0) as f32,
        rng.range(-1.0, 1.0) as f32,
        0.0,
    );
    let mut q = || {
        c + Vec3::new(
            rng.range(-1.5, 1.5) as f32,
            rng.range(-1.5, 1.5) as f32,
            0.0,
        )
    };
    [q(), q(), q()]
}

#[test]
fn lowest_index_wins_among_duplicates() {
    // Exact copies of triangles (same vertices, same order) compute bit-identical `t`, so the
    // tie rule decides: the lowest index, whichever leaf the copies sit in.
    let mut rng = TestRng::new(11);
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    // Eight originals in disjoint cells of the plane, so only copies overlap.
    let originals: Vec<[Vec3; 3]> = (0..8)
        .map(|k| {
            let c = Vec3::new((k % 4) as f32 - 1.5, (k / 4) as f32 - 0.5, 0.0);
            let mut q = || {
                c + Vec3::new(
                    rng.range(-0.45, 0.45) as f32,
                    rng.range(-0.45, 0.45) as f32,
                    0.0,
                )
            };
            [q(), q(), q()]
        })
        .collect();
    let mut plane = Vec::new();
    for round in 0..4 {
        clutter(&mut b, m, &mut rng);
        // Each round adds every original again, in a shuffled order.
        for k in 0..originals.len() {
            let v = originals[(k * 5 + round * 3) % originals.len()];
            plane.push((b.tri(v[0], v[1], v[2], m), v));
        }
    }
    let scene = b.prepare();
    let rays = aimed_rays(&plane, 3000, &mut rng);
    for_each_backend(|be| {
        let hits = be.trace(&scene, &rays.iter().map(|r| r.0).collect::<Vec<_>>());
        for ((r, w), h) in rays.iter().zip(&hits) {
            assert_eq!(h.triangle, *w, "{}: {r:?}", be.name());
        }
    });
}

#[test]
fn coplanar_overlaps_resolve_like_the_brute_force() {
    // Different triangles in one plane compute `t` values that differ by an ULP or so: the
    // winner is the smallest f32 `t`, ties to the lowest index — the same on every backend
    // as in the brute force, and always a triangle that covers the point, at the plane.
    let mut rng = TestRng::new(12);
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    clutter(&mut b, m, &mut rng);
    let mut plane: Vec<(u32, [Vec3; 3])> = Vec::new();
    for i in 0..40 {
        let v = if i % 4 == 3 {
            // Copies with the vertices rotated or reflected.
            let [a, bb, c] = plane[(rng.unit() * plane.len() as f64) as usize].1;
            if i % 8 == 3 {
                [bb, c, a]
            } else {
                [c, bb, a]
            }
        } else {
            random_plane_tri(&mut rng)
        };
        plane.push((b.tri(v[0], v[1], v[2], m), v));
    }
    let scene = b.prepare();
    let rays = aimed_rays(&plane, 3000, &mut rng);
    for_each_backend(|be| {
        let hits = be.trace(&scene, &rays.iter().map(|r| r.0).collect::<Vec<_>>());
        let mut not_lowest = 0;
        for ((r, w), h) in rays.iter().zip(&hits) {
            let want = brute_f32(&scene, r);
            assert_eq!(h.triangle, want.triangle, "{}: {r:?}", be.name());
            assert_eq!(h.t, want.t, "{}: {r:?}", be.name());
            let covering = plane
                .iter()
                .any(|(i, t)| *i == h.triangle && inside(*t, r.o() + r.d() * h.t, -1e-4));
            assert!(
                covering,
                "{}: {r:?} hit {} off the overlap",
                be.name(),
                h.triangle
            );
            assert!(
                (h.t - 1.0).abs() <= 4.0 * f32::EPSILON,
                "{}: t = {}",
                be.name(),
                h.t
            );
            not_lowest += (h.triangle != *w) as u32;
        }
        eprintln!(
            "{}: {not_lowest} of {} rays won by a coplanar triangle 1 ULP closer than the lowest index",
            be.name(),
            rays.len()
        );
    });
}

#[test]
fn the_lower_index_decides_what_the_camera_sees() {
    // Two coincident quads facing the camera: one black (albedo 0, no emission), one emitting.
    // Whichever comes first in the triangle order is what every pixel shows, exactly.
    let le = 2.5f32;
    for emitter_first in [false, true] {
        let mut b = SceneBuilder::new();
        let black = b.material(Material::lambert(Vec3::ZERO));
        let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(le)));
        let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
        let order = if emitter_first {
            [light, black]
        } else {
            [black, light]
        };
        for m in order {
            b.quad(p(-10., -10.), p(10., -10.), p(10., 10.), p(-10., 10.), m);
        }
        b.camera(Vec3::new(0.3, 0.2, 3.0), Vec3::ZERO, Vec3::Y, 40.0);
        let scene = b.prepare();
        let want = if emitter_first { le } else { 0.0 };
        for_each_backend(|be| {
            let (img, _) = be.render(&scene, &fixed_spp(16, 16, 4, 1));
            for px in &img.pixels {
                assert_eq!(
                    *px,
                    [want; 3],
                    "{}: emitter first = {emitter_first}",
                    be.name()
                );
            }
        });
    }
}
