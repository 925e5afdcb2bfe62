//! ALGORITHMS.md §13.2, flat triangles on kd split planes: Cornell-box walls and axis-aligned
//! boxes, plus extra quads placed exactly on the split positions the SAH build chose. Rays lie
//! in those planes, run parallel to them 1 ULP off on either side, start exactly on them, and
//! point straight along the axes with every combination of `±0.0` components. Every answer must
//! match the f32 brute force over the same triangle test.

use candela_core::geometry::Ray;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::brute::{brute_f32, check_against_brute};
use candela_tests::harness::for_each_backend;
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::SceneBuilder;

fn axis(i: usize) -> Vec3 {
    Vec3::AXES[i]
}

/// A unit Cornell box (floor, ceiling, back, left, right walls) with two axis-aligned boxes.
fn cornell(b: &mut SceneBuilder) {
    let m = b.material(Material::default_grey());
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    b.quad(
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 0., 1.),
        p(0., 0., 1.),
        m,
    ); // floor
    b.quad(
        p(0., 1., 0.),
        p(0., 1., 1.),
        p(1., 1., 1.),
        p(1., 1., 0.),
        m,
    ); // ceiling
    b.quad(
        p(0., 0., 0.),
        p(0., 1., 0.),
        p(1., 1., 0.),
        p(1., 0., 0.),
        m,
    ); // back
    b.quad(
        p(0., 0., 0.),
        p(0., 0., 1.),
        p(0., 1., 1.),
        p(0., 1., 0.),
        m,
    ); // left
    b.quad(
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(1., 1., 1.),
        p(1., 0., 1.),
        m,
    ); // right
    b.mesh(&Mesh::cube(p(0.125, 0., 0.25), p(0.375, 0.5, 0.5)), m);
    b.mesh(&Mesh::cube(p(0.625, 0., 0.5), p(0.875, 0.25, 0.75)), m);
}

/// The (axis, position) of every inner node of the scene's kd-tree.
fn split_planes(scene: &PreparedScene) -> Vec<(usize, f32)> {
    let mut v: Vec<(usize, f32)> = scene
        .tree
        .nodes
        .iter()
        .filter(|n| !n.is_leaf())
        .map(|n| (n.axis() as usize, n.split()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v.dedup();
    v
}

/// The box scene plus, on each split plane the first build chose, a quad across the box.
fn scene_with_quads_on_splits() -> PreparedScene {
    let mut b = SceneBuilder::new();
    cornell(&mut b);
    let first = split_planes(&b.prepare());
    assert!(!first.is_empty(), "the build made no split at all");
    let m = b.material(Material::default_grey());
    for &(a, s) in first.iter().take(12) {
        let (u, v) = (axis((a + 1) % 3), axis((a + 2) % 3));
        let c = axis(a) * s;
        let at = |x: f32, y: f32| c + u * x + v * y;
        b.quad(at(0.2, 0.2), at(0.8, 0.2), at(0.8, 0.8), at(0.2, 0.8), m);
    }
    b.prepare()
}

fn next_up(x: f32) -> f32 {
    candela_core::math::next_up(x)
}
fn next_down(x: f32) -> f32 {
    candela_core::math::next_down(x)
}

/// The hard rays for a scene: per split plane, rays in the plane, 1 ULP either side of it,
/// and starting on it; plus axis-aligned rays with signed zeros.
fn hard_rays(scene: &PreparedScene, rng: &mut TestRng) -> Vec<Ray> {
    let mut rays = Vec::new();
    let inside = |rng: &mut TestRng| {
        Vec3::new(
            rng.range(0.01, 0.99) as f32,
            rng.range(0.01, 0.99) as f32,
            rng.range(0.01, 0.99) as f32,
        )
    };
    let mut planes = split_planes(scene);
    // The walls are planes too (and the root box's faces).
    for a in 0..3 {
        planes.push((a, 0.0));
        planes.push((a, 1.0));
    }
    for &(a, s) in &planes {
        for pos in [s, next_up(s), next_down(s)] {
            for _ in 0..24 {
                let mut o = inside(rng);
                o[a] = pos;
                // In (or parallel to) the plane, with the normal component exactly +0 or -0.
                let mut d = rng.unit_vector();
                d[a] = if rng.unit() < 0.5 { 0.0 } else { -0.0 };
                rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
                // Starting on the plane, any direction.
                rays.push(Ray::new(o, rng.unit_vector(), 0.0, f32::INFINITY));
                // Crossing the plane exactly at `o` from elsewhere.
                let from = inside(rng);
                rays.push(Ray::new(from, o - from, 0.0, f32::INFINITY));
            }
        }
    }
    // Straight along each axis, the other components ±0.0, from random points and from points
    // on split planes.
    for _ in 0..64 {
        let mut o = inside(rng);
        if let Some(&(a, s)) = planes.get((rng.unit() * planes.len() as f64) as usize) {
            o[a] = s;
        }
        for a in 0..3 {
            for sign in [1.0f32, -1.0] {
                let mut d = Vec3::ZERO;
                for k in 0..3 {
                    d[k] = if rng.unit() < 0.5 { 0.0 } else { -0.0 };
                }
                d[a] = sign;
                rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
            }
        }
    }
    rays
}

#[test]
fn quads_on_split_planes_match_brute_force() {
    let scene = scene_with_quads_on_splits();
    let rays = hard_rays(&scene, &mut TestRng::new(5));
    let hits_expected = rays
        .iter()
        .filter(|r| brute_f32(&scene, r).is_hit())
        .count();
    // Most rays start inside the closed box, so nearly all of them hit something.
    assert!(
        hits_expected > rays.len() / 2,
        "degenerate test: {hits_expected} hits"
    );
    for_each_backend(|be| {
        let hits = be.trace(&scene, &rays);
        let bad: Vec<String> = rays
            .iter()
            .zip(&hits)
            .filter_map(|(r, h)| check_against_brute(&scene, r, h).err())
            .collect();
        assert!(
            bad.is_empty(),
            "{}: {} of {} rays disagree with brute force:\n{}",
            be.name(),
            bad.len(),
            rays.len(),
            bad.join("\n")
        );
    });
}

#[test]
fn axis_rays_from_inside_the_box_always_hit_a_wall() {
    // Starting strictly inside the closed box, a ray along ±x, ±y, ±z with ±0.0 elsewhere must
    // hit something, at most at the wall.
    let mut b = SceneBuilder::new();
    cornell(&mut b);
    let m = b.material(Material::default_grey());
    // Close the box's front so every direction is blocked.
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    b.quad(
        p(0., 0., 1.),
        p(1., 0., 1.),
        p(1., 1., 1.),
        p(0., 1., 1.),
        m,
    );
    let scene = b.prepare();
    let mut rng = TestRng::new(8);
    let mut rays = Vec::new();
    for _ in 0..200 {
        let o = Vec3::new(
            rng.range(0.0, 1.0) as f32,
            rng.range(0.0, 1.0) as f32,
            rng.range(0.0, 1.0) as f32,
        );
        for a in 0..3 {
            for d in [axis(a), -axis(a)] {
                rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
                rays.push(Ray::new(o, d * 1e-3, 0.0, f32::INFINITY));
            }
        }
    }
    for_each_backend(|be| {
        for (r, h) in rays.iter().zip(be.trace(&scene, &rays)) {
            assert!(h.is_hit(), "{}: {r:?} escaped the closed box", be.name());
            assert!(
                h.t * r.d().length() <= 1.0 + 1e-6,
                "{}: {r:?} hit at {}",
                be.name(),
                h.t
            );
        }
    });
}

#[test]
fn builtin_cornell_teapot_split_planes_match_brute_force() {
    let scene = PreparedScene::new(
        &candela_io::builtin_scene().scene,
        &candela_core::accel::KdParams::default(),
    )
    .unwrap();
    let mut rng = TestRng::new(9);
    let lo = scene.bounds.min;
    let hi = scene.bounds.max;
    let planes = split_planes(&scene);
    let mut rays = Vec::new();
    for i in 0..1500 {
        let (a, s) = planes[i * 7919 % planes.len()];
        let mut o = Vec3::new(
            rng.range(lo.x as f64, hi.x as f64) as f32,
            rng.range(lo.y as f64, hi.y as f64) as f32,
            rng.range(lo.z as f64, hi.z as f64) as f32,
        );
        o[a] = [s, next_up(s), next_down(s)][i % 3];
        let mut d = rng.unit_vector();
        if i % 2 == 0 {
            d[a] = 0.0;
        }
        rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
    }
    for_each_backend(|be| {
        let hits = be.trace(&scene, &rays);
        for (r, h) in rays.iter().zip(&hits) {
            if let Err(e) = check_against_brute(&scene, r, h) {
                panic!("{}: {e}", be.name());
            }
        }
    });
}
