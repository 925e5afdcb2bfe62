//! ALGORITHMS.md §13.3, degenerate triangles: zero area, collinear, repeated vertices, needles
//! 1e-7 wide, and 10⁴ coincident copies of one triangle. The build terminates within its depth
//! bound (≤ 64, the traversal stack), validation counts the zero-area ones, no zero-area triangle
//! is ever hit, needles are hit exactly where the brute force hits them, and the coincident
//! stack resolves to its lowest index.

use std::time::Instant;

use candela_core::accel::MAX_DEPTH;
use candela_core::geometry::Ray;
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::brute::{check_against_brute, is_degenerate};
use candela_tests::harness::for_each_backend;
use candela_tests::rng::TestRng;
use candela_tests::scenes::SceneBuilder;

#[test]
fn degenerate_triangles_are_never_hit() {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    // A floor to hit behind everything.
    b.quad(
        p(-2., -2., -1.),
        p(2., -2., -1.),
        p(2., 2., -1.),
        p(-2., 2., -1.),
        m,
    );
    let mut made_degenerate = Vec::new();
    let mut rng = TestRng::new(3);
    for _ in 0..200 {
        let a = Vec3::new(
            rng.range(-1.0, 1.0) as f32,
            rng.range(-1.0, 1.0) as f32,
            rng.range(-0.5, 0.5) as f32,
        );
        let e = rng.unit_vector() * 0.3;
        // A point, repeated vertices, three vertices collinear along an axis (exactly zero
        // area in f32), and three nearly collinear ones (tiny but non-zero area in f32).
        made_degenerate.push(b.tri(a, a, a, m));
        made_degenerate.push(b.tri(a, a, a + e, m));
        made_degenerate.push(b.tri(a + e, a, a + e, m));
        made_degenerate.push(b.tri(a, a + Vec3::X * 0.25, a + Vec3::X * 0.5, m));
        made_degenerate.push(b.tri(a + Vec3::Y * 0.5, a, a + Vec3::Y * 0.125, m));
        b.tri(a, a + e * 0.5, a + e, m);
        b.tri(a + e, a, a + e * 0.25, m);
    }
    // Needles: 1 long, 1e-7 wide (about one f32 ULP at 1).
    let mut needles = Vec::new();
    for i in 0..20 {
        let y = -0.9 + 0.09 * i as f32;
        needles.push(b.tri(p(-1., y, 0.), p(1., y, 0.), p(0., y + 1e-7, 0.), m));
    }
    let before = Instant::now();
    let scene = b.prepare();
    let build_s = before.elapsed().as_secs_f64();
    // Validation counts zero area in f32; the build drops (and the brute force skips) exactly
    // collinear triangles, decided in f64. Some nearly collinear triangles are either.
    let zero_area: Vec<u32> = (0..scene.tris.len() as u32)
        .filter(|&t| is_degenerate(&scene.tris[t as usize]))
        .collect();
    assert!(made_degenerate.iter().all(|t| zero_area.contains(t)));
    assert_eq!(scene.tree.stats.degenerate as usize, zero_area.len());
    let f32_zero = (0..scene.tris.len())
        .filter(|&t| scene.tris[t].normal().length_squared() == 0.0)
        .count();
    assert_eq!(scene.report.degenerate_triangles, f32_zero);
    assert!(
        scene.tree.depth_bound <= MAX_DEPTH && scene.tree.stats.depth <= scene.tree.depth_bound
    );
    assert!(build_s < 10.0, "build took {build_s:.1} s");

    let mut rays = Vec::new();
    let mut rng = TestRng::new(4);
    let tri_points = |t: u32| scene.tris[t as usize].points();
    for &t in zero_area.iter().chain(&needles) {
        let [a, b, c] = tri_points(t);
        // Through each vertex, through the centroid, and through points along the "edges".
        for target in [
            a,
            b,
            c,
            (a + b + c) / 3.0,
            a + (b - a) * 0.37,
            b + (c - b) * 0.61,
        ] {
            let o = target + rng.unit_vector() * 2.0;
            rays.push(Ray::new(o, target - o, 0.0, f32::INFINITY));
            // Straight down the z axis (the needles lie in z = 0).
            rays.push(Ray::new(target + Vec3::Z, -Vec3::Z, 0.0, f32::INFINITY));
        }
    }
    for_each_backend(|be| {
        let hits = be.trace(&scene, &rays);
        let mut needle_hits = 0;
        for (r, h) in rays.iter().zip(&hits) {
            assert!(
                !zero_area.contains(&h.triangle),
                "{}: zero-area triangle {} hit by {r:?}",
                be.name(),
                h.triangle
            );
            if let Err(e) = check_against_brute(&scene, r, h) {
                panic!("{}: {e}", be.name());
            }
            needle_hits += needles.contains(&h.triangle) as u32;
        }
        // Rays straight down the needles' centre lines do find them.
        assert!(needle_hits > 0, "{}: no needle was ever hit", be.name());
    });
}

#[test]
fn ten_thousand_coincident_triangles_resolve_to_the_lowest_index() {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    // Some unrelated geometry first, so the stack does not start at index 0.
    b.quad(
        p(-2., -2., -1.),
        p(2., -2., -1.),
        p(2., 2., -1.),
        p(-2., 2., -1.),
        m,
    );
    let first = b.triangle_count();
    for _ in 0..10_000 {
        b.tri(p(-0.5, -0.5, 0.), p(0.5, -0.5, 0.), p(0., 0.5, 0.), m);
    }
    let before = Instant::now();
    let scene = b.prepare();
    let build_s = before.elapsed().as_secs_f64();
    assert!(
        build_s < 20.0,
        "build of 10^4 coincident triangles took {build_s:.1} s"
    );
    assert!(
        scene.tree.stats.depth <= scene.tree.depth_bound && scene.tree.depth_bound <= MAX_DEPTH
    );
    let mut rng = TestRng::new(6);
    let rays: Vec<Ray> = (0..500)
        .map(|_| {
            let target = p(
                rng.range(-0.2, 0.2) as f32,
                rng.range(-0.4, 0.0) as f32,
                0.0,
            );
            let o = target + rng.hemisphere(Vec3::Z) * 3.0;
            Ray::new(o, target - o, 0.0, f32::INFINITY)
        })
        .collect();
    for_each_backend(|be| {
        let start = Instant::now();
        let hits = be.trace(&scene, &rays);
        for (r, h) in rays.iter().zip(&hits) {
            assert_eq!(
                h.triangle,
                first,
                "{}: {r:?} hit copy {} of the stack, not the first",
                be.name(),
                h.triangle
            );
        }
        eprintln!(
            "{}: build {build_s:.2} s, {} rays through the stack in {:.2} s",
            be.name(),
            rays.len(),
            start.elapsed().as_secs_f64()
        );
    });
}
