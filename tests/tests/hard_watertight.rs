//! ALGORITHMS.md §13.1, watertight edges and vertices: rays aimed exactly at the vertices, the
//! edge midpoints and at random points of the edges (points that land on an edge after f32
//! rounding) of closed meshes — a 12-triangle cube, an icosphere and a double cone whose apices
//! are 24-triangle vertex fans. From outside no ray may miss; from inside no ray may escape;
//! every answer matches the f32 brute force. Repeated with the meshes translated by 1e5, where
//! f32 spacing is 1/128 and pinholes would show first.

use candela_core::geometry::{Hit, Ray};
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::brute::check_against_brute;
use candela_tests::harness::for_each_backend;
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::SceneBuilder;

/// Vertices, edge midpoints and `per_edge` random points on every edge, all in f32.
fn edge_targets(mesh: &Mesh, per_edge: u32, rng: &mut TestRng) -> Vec<Vec3> {
    let mut out = mesh.positions.clone();
    for (a, b) in mesh.edges() {
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        out.push((pa + pb) * 0.5);
        for _ in 0..per_edge {
            out.push(pa + (pb - pa) * rng.unit() as f32);
        }
    }
    out
}

/// Traces rays at every target of `mesh` (convex, centred at `centre`, inside radius `radius`)
/// from outside and from inside, and checks that none gets through.
fn closed_mesh_case(label: &str, mesh: Mesh, centre: Vec3, radius: f32) {
    assert!(mesh.is_closed(), "{label}: test mesh is not closed");
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    b.mesh(&mesh, m);
    let scene = b.prepare();
    let mut rng = TestRng::new(17);
    let targets = edge_targets(&mesh, 6, &mut rng);
    let mut outside = Vec::new();
    let mut inside = Vec::new();
    for &p in &targets {
        // Each ray runs along a line through an interior point `q` and the target `p`, so it
        // crosses the surface exactly at `p` (a line that only touches a convex mesh at a vertex
        // may rightly miss it after rounding). From outside: the ray starts 3 radii beyond `p`
        // and enters at `p`; from inside: it starts at `q` and leaves at `p`. Both reach `p` at
        // t = 1.
        for _ in 0..2 {
            let q = centre + rng.unit_vector() * (0.3 * radius * rng.unit() as f32);
            let o = p + (p - q).normalize() * (3.0 * radius);
            outside.push(Ray::new(o, p - o, 0.0, f32::INFINITY));
            inside.push(Ray::new(q, p - q, 0.0, f32::INFINITY));
        }
    }
    for_each_backend(|be| {
        for (kind, rays) in [("outside", &outside), ("inside", &inside)] {
            let hits: Vec<Hit> = be.trace(&scene, rays);
            let through = hits.iter().filter(|h| !h.is_hit()).count();
            assert_eq!(
                through,
                0,
                "{label} on {}: {through} of {} rays from {kind} got through",
                be.name(),
                rays.len()
            );
            for (r, h) in rays.iter().zip(&hits) {
                // The ray crosses the surface at its target, t = 1, give or take a few ULPs of
                // the coordinates (1/128 at 1e5).
                let ulp = |x: f32| (f32::from_bits(x.abs().to_bits() + 1) - x.abs()).max(1e-7);
                let tol = 8.0 * ulp(r.o().abs().max_element()) / r.d().length() + 1e-5;
                assert!(
                    (h.t - 1.0).abs() <= tol,
                    "{label} on {}: {kind} ray {r:?} hit at t = {}, not at its target (t = 1)",
                    be.name(),
                    h.t
                );
                if let Err(e) = check_against_brute(&scene, r, h) {
                    panic!("{label} on {}: {e}", be.name());
                }
            }
        }
    });
}

#[test]
fn cube_has_no_pinholes() {
    for offset in [Vec3::ZERO, Vec3::splat(1e5)] {
        let mesh = Mesh::cube(Vec3::splat(-1.0) + offset, Vec3::splat(1.0) + offset);
        closed_mesh_case(&format!("cube at {offset}"), mesh, offset, 3f32.sqrt());
    }
}

#[test]
fn icosphere_has_no_pinholes() {
    for offset in [Vec3::ZERO, Vec3::new(1e5, -1e5, 1e5)] {
        let mesh = Mesh::icosphere(2).transformed(1.0, offset);
        closed_mesh_case(&format!("icosphere at {offset}"), mesh, offset, 1.0);
    }
}

#[test]
fn vertex_fans_have_no_pinholes() {
    for offset in [Vec3::ZERO, Vec3::new(-1e5, 1e5, 1e5)] {
        let mesh = Mesh::spindle(24).transformed(1.0, offset);
        closed_mesh_case(&format!("double cone at {offset}"), mesh, offset, 1.0);
    }
}

#[test]
fn rays_straight_down_the_axis_hit_the_fan_apex() {
    // The apex of a 24-triangle fan, hit head-on and at grazing angles from directly above
    // (every triangle of the fan touches the aimed point).
    let mesh = Mesh::spindle(24);
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    b.mesh(&mesh, m);
    let scene = b.prepare();
    let apex = Vec3::Z;
    let mut rays = vec![Ray::new(
        Vec3::new(0.0, 0.0, 5.0),
        -Vec3::Z,
        0.0,
        f32::INFINITY,
    )];
    for i in 0..64 {
        let a = i as f32 / 64.0 * std::f32::consts::TAU;
        let o = apex + Vec3::new(a.cos(), a.sin(), 0.5 + i as f32 / 16.0) * 2.0;
        rays.push(Ray::new(o, apex - o, 0.0, f32::INFINITY));
    }
    for_each_backend(|be| {
        for (r, h) in rays.iter().zip(be.trace(&scene, &rays)) {
            assert!(h.is_hit(), "{}: ray {r:?} slipped past the apex", be.name());
            let p = r.o() + r.d() * h.t;
            assert!(
                (p - apex).length() < 1e-5,
                "{}: hit at {p}, not at the apex",
                be.name()
            );
        }
    });
}
