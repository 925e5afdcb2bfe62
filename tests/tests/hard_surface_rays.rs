//! ALGORITHMS.md §13.5, rays starting on surfaces: reflection and shadow rays spawned (with the
//! core's `offset_ray_origin`, from barycentric points) on a flat face tiled by coplanar
//! neighbours, in a concave corner and on a convex edge never hit their own surface at t ≈ 0,
//! contact shadows are kept, and a closed box of zero-thickness walls with the light outside is
//! exactly black inside (no light leaks through thin walls).

use candela_core::geometry::{offset_ray_origin, Ray};
use candela_core::math::next_down;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::brute::brute_f64;
use candela_tests::harness::{all_finite, for_each_backend, TestBackend};
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

/// A point of triangle `t` from barycentrics, as the renderer computes hit points.
fn point_on(scene: &PreparedScene, t: u32, u: f32, v: f32) -> Vec3 {
    let [a, b, c] = scene.tris[t as usize].points();
    a * (1.0 - u - v) + b * u + c * v
}

fn unit_normal(scene: &PreparedScene, t: u32) -> Vec3 {
    scene.tris[t as usize].normal().normalize()
}

/// A ray leaving triangle `t` at `(u, v)` in direction `d`, offset to the side `d` leaves on.
fn spawn(scene: &PreparedScene, t: u32, u: f32, v: f32, d: Vec3) -> Ray {
    let n = unit_normal(scene, t);
    let side = if d.dot(n) >= 0.0 { n } else { -n };
    Ray::new(
        offset_ray_origin(point_on(scene, t, u, v), side),
        d,
        0.0,
        f32::INFINITY,
    )
}

/// Shadow ray between two surface points, both ends offset toward each other, `t` in (0, 1).
fn shadow_ray(x: Vec3, nx: Vec3, y: Vec3, ny: Vec3) -> Ray {
    let toward = |n: Vec3, d: Vec3| if n.dot(d) >= 0.0 { n } else { -n };
    let xo = offset_ray_origin(x, toward(nx, y - x));
    let yo = offset_ray_origin(y, toward(ny, x - y));
    Ray::new(xo, yo - xo, 0.0, next_down(1.0))
}

#[test]
fn rays_leaving_a_tiled_plane_never_hit_it() {
    // A 1-unit floor tiled by 2·16² coplanar triangles, at three distances from the origin.
    for offset in [
        Vec3::ZERO,
        Vec3::new(1e3, 1e3, -1e3),
        Vec3::new(-3e5, 2e5, 1e5),
    ] {
        let mut b = SceneBuilder::new();
        let m = b.material(Material::default_grey());
        let n = 16;
        for i in 0..n {
            for j in 0..n {
                let at = |x: u32, y: u32| {
                    Vec3::new(x as f32 / n as f32, 0.0, y as f32 / n as f32) * 10.0 + offset
                };
                b.quad(at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j), m);
            }
        }
        let scene = b.prepare();
        let mut rng = TestRng::new(21);
        let mut rays = Vec::new();
        for k in 0..4000 {
            let t = (rng.unit() * scene.tris.len() as f64) as u32;
            // Interior points, and points on edges and vertices (shared with neighbours).
            let (u, v) = match k % 4 {
                0 => (0.0, 0.0),
                1 => (rng.unit() as f32, 0.0),
                _ => {
                    let u = rng.unit() as f32;
                    (u, (1.0 - u) * rng.unit() as f32)
                }
            };
            let up = rng.hemisphere(Vec3::Y);
            rays.push(spawn(&scene, t, u, v, if k % 2 == 0 { up } else { -up }));
        }
        for_each_backend(|be| {
            for (r, h) in rays.iter().zip(be.trace(&scene, &rays)) {
                assert!(
                    !h.is_hit(),
                    "{} at {offset}: {r:?} hit its own plane: {h:?}",
                    be.name()
                );
            }
        });
    }
}

/// Floor (y = 0, triangles 0–1), wall (x = 0, triangles 2–3), and a 0.2-unit cube standing on
/// the floor (triangles 4–15).
fn corner_scene() -> PreparedScene {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    b.quad(
        p(0., 0., -1.),
        p(0., 0., 1.),
        p(2., 0., 1.),
        p(2., 0., -1.),
        m,
    );
    b.quad(
        p(0., 0., -1.),
        p(0., 2., -1.),
        p(0., 2., 1.),
        p(0., 0., 1.),
        m,
    );
    b.mesh(&Mesh::cube(p(1.0, 0.0, -0.1), p(1.2, 0.2, 0.1)), m);
    b.prepare()
}

fn check_against_f64(be: &mut dyn TestBackend, scene: &PreparedScene, rays: &[Ray], what: &str) {
    for (r, h) in rays.iter().zip(be.trace(scene, rays)) {
        let want = brute_f64(scene, r);
        match want {
            None => assert!(!h.is_hit(), "{} {what}: {r:?} hit {h:?}", be.name()),
            Some(w) => {
                assert!(
                    h.is_hit(),
                    "{} {what}: {r:?} missed, exact hit {w:?}",
                    be.name()
                );
                let close = (h.t as f64 - w.t).abs() <= 1e-4 * w.t + 1e-6;
                // Edges shared by two triangles of one face may go to either.
                let same_face = h.triangle / 2 == w.triangle / 2;
                assert!(
                    close && same_face,
                    "{} {what}: {r:?} gave {h:?}, exact {w:?}",
                    be.name()
                );
            }
        }
    }
}

#[test]
fn concave_corner_keeps_contact_and_never_self_hits() {
    let scene = corner_scene();
    let mut rng = TestRng::new(22);
    let mut rays = Vec::new();
    // From the floor, ever closer to the wall, toward the wall (must hit it, at the exact
    // distance) and away from it (must miss, except for the cube).
    for k in 0..3000 {
        let x = 10f32.powf(-(1.0 + 4.0 * rng.unit() as f32)); // 1e-1 … 1e-5 from the corner
        let z = rng.range(-0.9, 0.9) as f32;
        let p = Vec3::new(x, 0.0, z);
        let mut d = rng.hemisphere(Vec3::Y);
        d.x = if k % 2 == 0 { -d.x.abs() } else { d.x.abs() };
        let n = Vec3::Y;
        rays.push(Ray::new(offset_ray_origin(p, n), d, 0.0, f32::INFINITY));
        // And the same from the wall.
        let p = Vec3::new(0.0, x, z);
        let mut d = rng.hemisphere(Vec3::X);
        d.y = if k % 2 == 0 { -d.y.abs() } else { d.y.abs() };
        rays.push(Ray::new(
            offset_ray_origin(p, Vec3::X),
            d,
            0.0,
            f32::INFINITY,
        ));
    }
    for_each_backend(|be| check_against_f64(be, &scene, &rays, "corner"));
}

#[test]
fn convex_edges_and_vertices_never_self_hit() {
    // Rays leaving the cube's faces outward, from points at and next to its edges and
    // vertices, cannot meet the (convex) cube again. The bottom face (triangles 8–9) lies on
    // the floor and is skipped, and rays from the bottom edges head up: a ray that starts on
    // the floor plane and heads down meets the floor at t ≈ 0, rightly.
    let scene = corner_scene();
    let mut rng = TestRng::new(23);
    let mut rays = Vec::new();
    for k in 0..6000 {
        let t = [4, 5, 6, 7, 10, 11, 12, 13, 14, 15][k % 10];
        let (u, v) = match k % 3 {
            0 => (0.0, 0.0),
            1 => (1.0, 0.0),
            _ => (rng.unit() as f32, 0.0),
        };
        let n = unit_normal(&scene, t);
        let mut d = rng.hemisphere(n);
        d.y = d.y.abs();
        let r = spawn(&scene, t, u, v, d);
        // A point on the cube's bottom edge lies on the floor too (a concave contact line);
        // the offset moves it off the cube only, so the floor may be met at t ≈ 1e-8 by
        // rounding. Those are left out here (see `concave_corner_…` for points near it).
        if r.origin[1] > 0.0 {
            rays.push(r);
        }
    }
    for_each_backend(|be| {
        for (r, h) in rays.iter().zip(be.trace(&scene, &rays)) {
            assert!(
                !(4..16).contains(&h.triangle),
                "{}: {r:?} left the cube and hit it again: {h:?}",
                be.name()
            );
        }
        check_against_f64(be, &scene, &rays, "convex edge");
    });
}

#[test]
fn shadow_rays_keep_contact_shadows() {
    let scene = corner_scene();
    let mut rng = TestRng::new(24);
    let (mut blocked, mut open) = (Vec::new(), Vec::new());
    for _ in 0..500 {
        // Floor points just in front of the cube's -x face (1e-2 … 1e-5 away), to points on the
        // wall behind the cube seen *through* the cube: occluded.
        let gap = 10f32.powf(-(2.0 + 3.0 * rng.unit() as f32));
        let x = Vec3::new(1.2 + gap, 0.0, rng.range(-0.05, 0.05) as f32);
        let target_far = Vec3::new(0.5, 0.05, x.z);
        // Behind the cube as seen from x: the segment crosses the cube (x from 1.0 to 1.2).
        let y = Vec3::new(1.0 - 0.5, 0.0, x.z) + (target_far - Vec3::new(0.5, 0.0, x.z)) * 0.5;
        blocked.push(shadow_ray(
            x,
            Vec3::Y,
            y + Vec3::new(0.0, 0.1, 0.0),
            Vec3::Y,
        ));
        // Floor to wall across the open corner region: unoccluded, however close to the corner.
        let f = Vec3::new(gap, 0.0, rng.range(-0.9, 0.9) as f32);
        let w = Vec3::new(
            0.0,
            gap * rng.range(0.5, 2.0) as f32,
            rng.range(-0.9, 0.9) as f32,
        );
        open.push(shadow_ray(f, Vec3::Y, w, Vec3::X));
    }
    // Check the setup in exact arithmetic: the blocked segments cross the cube.
    for r in &blocked {
        assert!(brute_f64(&scene, r).is_some_and(|h| (4..16).contains(&h.triangle)));
    }
    for_each_backend(|be| {
        for (r, h) in blocked.iter().zip(be.trace(&scene, &blocked)) {
            assert!(h.is_hit(), "{}: contact shadow lost: {r:?}", be.name());
        }
        for (r, h) in open.iter().zip(be.trace(&scene, &open)) {
            assert!(
                !h.is_hit(),
                "{}: corner self-shadowed: {r:?} hit {h:?}",
                be.name()
            );
        }
    });
}

#[test]
fn closed_box_with_the_light_outside_is_black_inside() {
    for open_side in [false, true] {
        let mut b = SceneBuilder::new();
        let white = b.material(Material::lambert(Vec3::splat(0.9)));
        let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(50.0)));
        let mut walls = Mesh::cube(Vec3::splat(-1.0), Vec3::splat(1.0));
        if open_side {
            // Control: without the +y wall the light gets in, so the test can fail.
            walls.tris.drain(6..8);
        }
        b.mesh(&walls, white);
        // A big light right above the box's top wall, facing down onto it.
        let p = |x: f32, z: f32| Vec3::new(x, 1.0 + 1e-4, z);
        b.quad(p(-2., -2.), p(2., -2.), p(2., 2.), p(-2., 2.), light);
        b.camera(
            Vec3::new(0.2, -0.3, 0.5),
            Vec3::new(0.0, 0.5, -1.0),
            Vec3::Y,
            90.0,
        );
        let scene = b.prepare();
        for_each_backend(|be| {
            let (img, stats) = be.render(&scene, &fixed_spp(24, 24, 8, 3));
            assert!(all_finite(&img) && stats.invalid_samples == 0);
            let lit = img.pixels.iter().filter(|p| **p != [0.0; 3]).count();
            if open_side {
                assert!(lit > 100, "{}: control scene is dark", be.name());
            } else {
                assert_eq!(lit, 0, "{}: light leaked into {lit} pixels", be.name());
            }
        });
    }
}
