//! Unit tests of the kd-tree: brute-force agreement, watertightness through the tree, flat
//! triangles on split planes, degenerate input, ties, and the leaf-list kernels.

use alloc::vec::Vec;
use glam::Vec3;

use super::test_meshes::{self, Rng};
use super::*;
use crate::geometry::{intersect_triangle, RayPrecomp};
use crate::math::{next_down, next_up};

/// f64 zero-area test, as the builder does it.
fn degenerate(t: &TriVerts) -> bool {
    let [a, b, c] = [t.p0, t.p1, t.p2].map(|p| p.map(|x| x as f64));
    let (e1, e2) = (
        [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
        [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
    );
    e1[1] * e2[2] - e1[2] * e2[1] == 0.0
        && e1[2] * e2[0] - e1[0] * e2[2] == 0.0
        && e1[0] * e2[1] - e1[1] * e2[0] == 0.0
}

/// Closest hit over all (valid) triangles, lower index on ties.
fn brute(tris: &[TriVerts], ray: &Ray) -> Hit {
    if !ray.is_valid() {
        return Hit::MISS;
    }
    let pre = RayPrecomp::new(ray);
    let mut best = Hit::MISS;
    let mut t_best = ray.t_max;
    for (i, t) in tris.iter().enumerate() {
        if degenerate(t) {
            continue;
        }
        if let Some((t, u, v)) = intersect_triangle(&pre, t, ray.t_min, t_best) {
            if t < t_best || (i as u32) < best.triangle {
                best = Hit {
                    t,
                    triangle: i as u32,
                    u,
                    v,
                };
                t_best = t;
            }
        }
    }
    best
}

/// Hits closer than this come from rays that start on a surface (rounding puts the surface at
/// `t ≈ ±1e-9`); whether one is found depends on which side of a split plane the walk takes.
const ON_SURFACE_T: f32 = 1e-6;

/// Asserts the tree's answer equals brute force (same triangle, or a tie within 1e-6 relative
/// where both triangles really are hit there) and that all four queries agree; returns the
/// number of such near-ties.
fn check(tree: &KdTree, tris: &[TriVerts], ray: &Ray) -> u32 {
    let k = tree.intersect(tris, ray);
    let r = tree.intersect_restart(tris, ray);
    assert_eq!(r, k, "restart differs: {ray:?}");
    let occ = tree.occluded(tris, ray);
    assert_eq!(tree.occluded_restart(tris, ray), occ, "{ray:?}");
    let mut b = brute(tris, ray);
    // The kd walk tests a subset of the triangles, so brute force can only be closer; skip
    // brute-force hits at t ≈ 0 on the ray's own start surface.
    let mut on_surface = false;
    while b.is_hit() && b.t < ON_SURFACE_T && b != k {
        on_surface = true;
        b = brute(tris, &Ray { t_min: b.t, ..*ray });
    }
    assert_eq!(
        k.is_hit(),
        b.is_hit(),
        "hit/miss differ: kd {k:?} brute {b:?} ray {ray:?}"
    );
    if on_surface {
        assert!(occ || !k.is_hit());
    } else {
        assert_eq!(occ, k.is_hit(), "occluded differs: {ray:?}");
    }
    if !k.is_hit() || k.triangle == b.triangle {
        assert_eq!(k, b, "{ray:?}");
        return 0;
    }
    let rel = ((k.t - b.t) / b.t).abs();
    assert!(
        rel <= 1e-6,
        "different triangle and t: kd {k:?} brute {b:?} ray {ray:?}"
    );
    1
}

fn random_soup(rng: &mut Rng, n: usize, size: f32) -> Vec<TriVerts> {
    (0..n)
        .map(|_| {
            let c = rng.vec(-1.0, 1.0);
            let s = size * (0.05 + rng.next());
            TriVerts::new(c + rng.vec(-s, s), c + rng.vec(-s, s), c + rng.vec(-s, s))
        })
        .collect()
}

fn assert_tree_invariants(tree: &KdTree, n_valid: usize) {
    let s = tree.stats;
    assert_eq!(s.nodes as usize, tree.nodes.len());
    assert_eq!(s.nodes, 2 * s.leaves - 1, "binary tree");
    assert!(s.depth <= tree.depth_bound && tree.depth_bound <= MAX_DEPTH);
    assert_eq!(s.leaf_refs as usize, tree.leaf_tris.len());
    let h = tree.leaf_histogram();
    assert_eq!(h.iter().sum::<u32>(), s.leaves);
    assert_eq!(h[0], s.empty_leaves);
    // Every valid triangle is referenced by at least one leaf.
    let mut seen =
        alloc::vec![false; tree.leaf_tris.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
    for &i in &tree.leaf_tris {
        seen[i as usize] = true;
    }
    assert_eq!(seen.iter().filter(|&&b| b).count(), n_valid);
    // The SAH cost is below that of a single leaf (for non-trivial scenes).
    if n_valid > 64 {
        assert!(
            s.sah_cost > 0.0 && s.sah_cost < 20.0 * n_valid as f32,
            "{s:?}"
        );
    }
}

#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng(0x2545_f491);
    for (n, size) in [(1usize, 0.5f32), (7, 0.5), (300, 0.2), (3000, 0.08)] {
        let tris = random_soup(&mut rng, n, size);
        let tree = KdTree::build(&tris, &KdParams::default());
        assert_tree_invariants(&tree, n);
        let mut ties = 0;
        for i in 0..4000 {
            let o = rng.vec(-1.5, 1.5);
            let ray = if i % 2 == 0 {
                // Aimed at a random point of a random triangle (mostly hits).
                let t = &tris[(rng.next() * n as f32) as usize % n];
                let [a, b, c] = t.points();
                let (u, v) = (rng.next(), rng.next());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let p = a + (b - a) * u + (c - a) * v;
                Ray::new(o, p - o, 0.0, f32::INFINITY)
            } else {
                let t_max = if i % 3 == 0 {
                    rng.next() * 2.0
                } else {
                    f32::INFINITY
                };
                Ray::new(o, rng.vec(-1.0, 1.0), rng.next() * 0.1, t_max)
            };
            ties += check(&tree, &tris, &ray);
        }
        assert!(ties <= 4, "{ties} near-ties");
    }
}

#[test]
fn closed_meshes_do_not_leak_through_the_tree() {
    for offset in [Vec3::ZERO, Vec3::splat(1e5), Vec3::new(-1e5, 3.0e4, 7.0)] {
        for mesh in [
            test_meshes::icosphere(3),
            test_meshes::cube(),
            test_meshes::fan_pyramid(17),
        ] {
            let mesh = mesh.translated(offset);
            let tree = KdTree::build(&mesh.tris, &KdParams::default());
            let (mut leaks, mut tested) = (0, 0);
            for target in mesh.targets() {
                let mut rays = alloc::vec![Ray::new(
                    mesh.centre,
                    target - mesh.centre,
                    0.0,
                    f32::INFINITY
                )];
                for k in 0..4 {
                    let dir = test_meshes::dir_through(target, mesh.centre, k);
                    let o = target - dir * (4.0 * mesh.radius);
                    rays.push(Ray::new(o, target - o, 0.0, f32::INFINITY));
                }
                for r in rays {
                    tested += 1;
                    if !tree.intersect(&mesh.tris, &r).is_hit() {
                        leaks += 1;
                    }
                    check(&tree, &mesh.tris, &r);
                }
            }
            assert_eq!(
                leaks, 0,
                "{leaks} of {tested} rays leaked (offset {offset})"
            );
        }
    }
}

/// The inner split planes of a tree, as (axis, position).
fn split_planes(tree: &KdTree) -> Vec<(usize, f32)> {
    tree.nodes
        .iter()
        .filter(|n| !n.is_leaf())
        .map(|n| (n.axis() as usize, n.split()))
        .collect()
}

/// Cornell-box walls plus axis-aligned quads inside; rays in, on and 1 ULP beside split planes.
#[test]
fn flat_triangles_on_split_planes() {
    let mut tris = Vec::new();
    // Box walls (z = -1, y = 0, y = 2, x = ±1).
    let walls = [
        [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(1.0, 2.0, -1.0),
            Vec3::new(-1.0, 2.0, -1.0),
        ],
        [
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, -1.0),
        ],
        [
            Vec3::new(-1.0, 2.0, 1.0),
            Vec3::new(-1.0, 2.0, -1.0),
            Vec3::new(1.0, 2.0, -1.0),
            Vec3::new(1.0, 2.0, 1.0),
        ],
        [
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 2.0, -1.0),
            Vec3::new(-1.0, 2.0, 1.0),
        ],
        [
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 2.0, 1.0),
            Vec3::new(1.0, 2.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
        ],
    ];
    for w in walls {
        tris.push(TriVerts::new(w[0], w[1], w[2]));
        tris.push(TriVerts::new(w[0], w[2], w[3]));
    }
    // Stacks of quads in z planes, x planes and y planes, touching and overlapping.
    let mut rng = Rng(77);
    for i in 0..40 {
        let z = -0.9 + 0.045 * i as f32;
        let (x0, y0) = (rng.next() * 1.2 - 1.0, rng.next() * 1.5);
        tris.extend(test_meshes::quad_z(z, x0, y0, x0 + 0.4, y0 + 0.3));
        let q = test_meshes::quad_z(0.0, 0.0, 0.0, 0.3, 0.2);
        let x = -0.8 + 0.04 * i as f32;
        let (y1, z1) = (rng.next() * 1.5, rng.next() * 1.2 - 1.0);
        for t in q {
            let [a, b, c] = t.points();
            let m = |p: Vec3| Vec3::new(x, y1 + p.x, z1 + p.y);
            tris.push(TriVerts::new(m(a), m(b), m(c)));
        }
    }
    let tree = KdTree::build(&tris, &KdParams::default());
    let planes = split_planes(&tree);
    // The flat quads must show up as split planes, or the test tests nothing.
    let on_quad = planes
        .iter()
        .filter(|&&(a, s)| {
            tris.iter()
                .any(|t| t.p0[a] == s && t.p1[a] == s && t.p2[a] == s)
        })
        .count();
    assert!(on_quad >= 10, "only {on_quad} split planes on quads");
    let mut ties = 0;
    for &(a, s) in planes.iter().take(200) {
        for off in [s, next_up(s), next_down(s)] {
            for _ in 0..6 {
                // In (or beside) the plane, parallel to it, with ±0.0 in the plane's axis.
                let mut o = rng.vec(-1.2, 1.2) + Vec3::new(0.0, 1.0, 0.0);
                o[a] = off;
                let mut d = rng.vec(-1.0, 1.0);
                d[a] = if rng.next() < 0.5 { 0.0 } else { -0.0 };
                ties += check(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
                // Origin on the plane, crossing it.
                let d = rng.vec(-1.0, 1.0);
                ties += check(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
                // Axis-aligned along the plane's axis, with signed-zero components.
                for sign in [1.0f32, -1.0] {
                    let mut d = Vec3::new(
                        if rng.next() < 0.5 { 0.0 } else { -0.0 },
                        if rng.next() < 0.5 { 0.0 } else { -0.0 },
                        if rng.next() < 0.5 { 0.0 } else { -0.0 },
                    );
                    d[a] = sign;
                    ties += check(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
                    let mut d2 = Vec3::ZERO;
                    d2[(a + 1) % 3] = sign;
                    ties += check(&tree, &tris, &Ray::new(o, d2, 0.0, f32::INFINITY));
                }
            }
        }
    }
    // d = (0, 0, ±1) from a grid of origins (hitting the z-quads head on).
    for i in 0..400 {
        let o = Vec3::new(-1.0 + 0.005 * i as f32, 0.0037 * i as f32, 0.95);
        for d in [
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(-0.0, -0.0, -1.0),
            Vec3::new(0.0, -0.0, 1.0),
        ] {
            ties += check(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
        }
    }
    assert!(ties < 20, "{ties} near-ties");
}

#[test]
fn degenerate_input() {
    let mut tris = Vec::new();
    let p = Vec3::new(0.1, 0.2, 0.3);
    // Zero area: repeated vertices, collinear, all equal.
    tris.push(TriVerts::new(p, p, Vec3::ONE));
    tris.push(TriVerts::new(
        Vec3::ZERO,
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(2.0, 4.0, 6.0),
    ));
    tris.push(TriVerts::new(p, p, p));
    // NaN and infinite coordinates.
    tris.push(TriVerts::new(
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::X,
        Vec3::Y,
    ));
    tris.push(TriVerts::new(
        Vec3::new(f32::INFINITY, 0.0, 0.0),
        Vec3::X,
        Vec3::Y,
    ));
    // Needles 1e-7 wide.
    let mut rng = Rng(5);
    for _ in 0..200 {
        let a = rng.vec(-1.0, 1.0);
        let b = rng.vec(-1.0, 1.0);
        tris.push(TriVerts::new(a, b, a + Vec3::new(1e-7, 0.0, 0.0)));
    }
    // 10^4 coincident triangles at one spot (and a few ordinary ones).
    let (a, b, c) = (
        Vec3::new(0.5, 0.5, 0.5),
        Vec3::new(0.6, 0.5, 0.5),
        Vec3::new(0.5, 0.6, 0.55),
    );
    let first_coincident = tris.len() as u32;
    for _ in 0..10_000 {
        tris.push(TriVerts::new(a, b, c));
    }
    tris.extend(random_soup(&mut rng, 100, 0.1));
    let tree = KdTree::build(&tris, &KdParams::default());
    assert_eq!(tree.stats.degenerate, 3);
    assert_eq!(tree.stats.invalid, 2);
    let n_valid = tris.len() - 5;
    assert_tree_invariants(&tree, n_valid);
    assert!(tree.depth_bound <= MAX_DEPTH && tree.stats.depth <= tree.depth_bound);
    // No degenerate hit ever, and the coincident stack resolves to its lowest index.
    for i in 0..3000 {
        let o = rng.vec(-1.5, 1.5);
        let target = if i % 2 == 0 {
            a + (b - a) * rng.next() * 0.5 + (c - a) * rng.next() * 0.5
        } else {
            rng.vec(-1.0, 1.0)
        };
        let r = Ray::new(o, target - o, 0.0, f32::INFINITY);
        let h = tree.intersect(&tris, &r);
        if h.is_hit() {
            assert!(
                h.triangle >= 5,
                "degenerate or invalid triangle {} hit",
                h.triangle
            );
            if h.triangle >= first_coincident && h.triangle < first_coincident + 10_000 {
                assert_eq!(h.triangle, first_coincident);
            }
        }
        check(&tree, &tris, &r);
    }
    // Only-degenerate and empty input.
    for t in [&tris[..3], &[][..]] {
        let tree = KdTree::build(t, &KdParams::default());
        assert_eq!(tree.nodes.len(), 1);
        assert!(!tree
            .intersect(t, &Ray::new(Vec3::ZERO, Vec3::ONE, 0.0, f32::INFINITY))
            .is_hit());
    }
}

#[test]
fn coplanar_overlaps_go_to_the_lowest_index() {
    // Overlapping squares on a 1/8 grid in z = 0.5: with d = (0,0,-1) and origins on a 1/16
    // grid every edge function and t is exact, so overlapping triangles tie exactly.
    let mut rng = Rng(99);
    let mut tris = Vec::new();
    for _ in 0..300 {
        let x0 = (rng.next() * 16.0).floor() / 8.0 - 1.0;
        let y0 = (rng.next() * 16.0).floor() / 8.0 - 1.0;
        let w = 0.125 * (1.0 + (rng.next() * 6.0).floor());
        tris.extend(test_meshes::quad_z(0.5, x0, y0, x0 + w, y0 + w));
    }
    // Clutter elsewhere so the plane is cut up into many leaves.
    tris.extend(random_soup(&mut rng, 2000, 0.05).into_iter().map(|t| {
        let [a, b, c] = t.points();
        let m = |p: Vec3| Vec3::new(p.x, p.y, p.z * 0.3 - 0.2);
        TriVerts::new(m(a), m(b), m(c))
    }));
    let tree = KdTree::build(&tris, &KdParams::default());
    let (mut hits, mut covered) = (0, 0);
    for i in 0..64 {
        for j in 0..64 {
            let o = Vec3::new(
                -1.0 + i as f32 / 16.0 + 1.0 / 32.0,
                -1.0 + j as f32 / 16.0 + 1.0 / 32.0,
                2.0,
            );
            let r = Ray::new(o, Vec3::new(0.0, 0.0, -1.0), 0.0, f32::INFINITY);
            let h = tree.intersect(&tris, &r);
            // The lowest-indexed square triangle containing (o.x, o.y).
            let lowest = tris[..600].iter().position(|t| {
                let [a, b, c] = t.points();
                let inside =
                    |p: Vec3, q: Vec3| (q.x - p.x) * (o.y - p.y) - (q.y - p.y) * (o.x - p.x) >= 0.0;
                inside(a, b) && inside(b, c) && inside(c, a)
            });
            if let Some(l) = lowest {
                covered += 1;
                assert_eq!(h.triangle, l as u32, "at {o}");
                assert_eq!(h.t, 1.5);
                hits += 1;
            }
            check(&tree, &tris, &r);
        }
    }
    assert!(covered > 500 && hits == covered);
}

#[test]
fn invalid_rays_miss() {
    let tris = [TriVerts::new(Vec3::ZERO, Vec3::X, Vec3::Y)];
    let tree = KdTree::build(&tris, &KdParams::default());
    let o = Vec3::new(0.2, 0.2, 1.0);
    let good = Ray::new(o, -Vec3::Z, 0.0, f32::INFINITY);
    assert!(tree.intersect(&tris, &good).is_hit());
    for r in [
        Ray::new(o, Vec3::new(f32::NAN, 0.0, -1.0), 0.0, f32::INFINITY),
        Ray::new(Vec3::new(f32::NAN, 0.2, 1.0), -Vec3::Z, 0.0, f32::INFINITY),
        Ray::new(o, Vec3::ZERO, 0.0, f32::INFINITY),
        Ray::new(o, -Vec3::Z, f32::NAN, f32::INFINITY),
        Ray::new(o, -Vec3::Z, 0.0, f32::NAN),
        Ray::new(o, -Vec3::Z, 2.0, 1.0),
    ] {
        assert_eq!(tree.intersect(&tris, &r), Hit::MISS);
        assert!(!tree.occluded(&tris, &r));
        assert_eq!(tree.intersect_restart(&tris, &r), Hit::MISS);
    }
    // A shorter triangle slice than the tree was built for: skipped, no panic.
    assert!(!tree.intersect(&[], &good).is_hit());
}

#[test]
fn depth_bound_is_respected() {
    let mut rng = Rng(3);
    let tris = random_soup(&mut rng, 2000, 0.05);
    for d in [0u32, 1, 5, 200] {
        let tree = KdTree::build(
            &tris,
            &KdParams {
                max_depth: Some(d),
                ..KdParams::default()
            },
        );
        assert_eq!(tree.depth_bound, d.min(MAX_DEPTH));
        assert!(tree.stats.depth <= tree.depth_bound);
        for _ in 0..300 {
            let o = rng.vec(-1.5, 1.5);
            check(
                &tree,
                &tris,
                &Ray::new(o, rng.vec(-1.0, 1.0), 0.0, f32::INFINITY),
            );
        }
    }
}

#[test]
fn leaf_list_protocol() {
    let mut rng = Rng(11);
    let tris = random_soup(&mut rng, 3000, 0.1);
    let tree = KdTree::build(&tris, &KdParams::default());
    let mut restarted = 0;
    for _ in 0..2000 {
        let o = rng.vec(-1.5, 1.5);
        let ray = Ray::new(o, rng.vec(-1.0, 1.0), 0.0, f32::INFINITY);
        let mut st = TraceState::new(&ray);
        let mut list = LeafList::zeroed();
        let mut rounds = 0;
        let mut last_t = st.t_cur;
        loop {
            traverse_leaves(&tree, &ray, &mut st, &mut list);
            assert!(list.count as usize <= LEAF_LIST_LEN);
            // Recorded leaves are non-empty leaves in ray order.
            for i in 0..list.count as usize {
                let n = tree.nodes[list.leaves[i] as usize];
                assert!(n.is_leaf() && n.count() > 0);
                if i > 0 {
                    assert!(list.t_exit[i] >= list.t_exit[i - 1]);
                }
            }
            rounds += 1;
            if intersect_leaves(&tree, &tris, &ray, &mut st, &list) {
                break;
            }
            assert!(st.t_cur > last_t, "no progress");
            last_t = st.t_cur;
        }
        assert_eq!(st.flags & leaf_list::TRUNCATED, 0);
        if rounds > 1 {
            restarted += 1;
        }
        assert_eq!(st.hit(), tree.intersect(&tris, &ray));
    }
    assert!(restarted > 50, "only {restarted} rays needed a restart");
    assert_eq!(core::mem::size_of::<LeafList>(), 72);
    assert_eq!(core::mem::size_of::<TraceState>(), 32);
}

use crate::parallel::ReversedJoin;
use bytemuck::Zeroable;

#[test]
fn parallel_build_equals_serial_build() {
    let mut rng = Rng(21);
    let tris = random_soup(&mut rng, 40_000, 0.03);
    let a = KdTree::build(&tris, &KdParams::default());
    let b = KdTree::build_with(&tris, &KdParams::default(), &ReversedJoin(8));
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.leaf_tris, b.leaf_tris);
    assert_eq!(a.bounds, b.bounds);
    let (sa, sb) = (a.stats, b.stats);
    assert_eq!(
        KdStats {
            sah_cost: 0.0,
            ..sa
        },
        KdStats {
            sah_cost: 0.0,
            ..sb
        }
    );
    assert!(((sa.sah_cost - sb.sah_cost) / sa.sah_cost).abs() < 1e-5);
    assert!(a.nodes.len() > 10_000);
}

/// Checks the counted walk against the plain one for `ray` (closest and any hit) and the
/// counts for plausibility; returns the closest-hit counts.
fn check_counted(tree: &KdTree, tris: &[TriVerts], ray: &Ray) -> TraceCounts {
    let (h, c) = tree.intersect_counted(tris, ray, false);
    assert_eq!(h, tree.intersect(tris, ray), "counted hit differs: {ray:?}");
    let (o, co) = tree.intersect_counted(tris, ray, true);
    assert_eq!(o.is_hit(), tree.occluded(tris, ray), "{ray:?}");
    for c in [c, co] {
        assert!(c.walks <= 4, "{c:?}");
        assert!(c.leaves_nonempty <= c.leaves_visited, "{c:?}");
        assert!(c.max_stack <= tree.depth_bound, "{c:?}");
        // Every decision for both children pushes (these trees never overflow the stack).
        assert_eq!(c.pushes, c.split_steps, "{c:?}");
        // Each walk reaches its first leaf without a pop; every later leaf needs a pop.
        assert!(c.leaves_visited <= c.walks + c.pushes, "{c:?}");
        assert!(c.in_plane_steps + c.origin_on_plane_steps <= c.inner_steps);
        if c.walks == 0 {
            assert_eq!(c, TraceCounts::default(), "no walk, no work: {ray:?}");
        }
    }
    // The closest-hit walk schedules another pass exactly when it met a plane containing the
    // ray.
    assert_eq!(c.walks >= 2, c.in_plane_steps > 0, "{c:?} {ray:?}");
    if h.is_hit() {
        assert!(
            c.tris_tested >= 1 && c.leaves_nonempty >= 1 && c.walks >= 1,
            "{c:?}"
        );
        assert!(co.tris_tested <= c.tris_tested, "{co:?} {c:?}");
    }
    c
}

#[test]
fn counted_trace_equals_trace_and_counts_are_plausible() {
    let mut rng = Rng(0x00c0_ffee);
    let tris = random_soup(&mut rng, 3000, 0.08);
    let tree = KdTree::build(&tris, &KdParams::default());
    let mut total = TraceCounts::default();
    for _ in 0..3000 {
        let o = rng.vec(-1.5, 1.5);
        let c = check_counted(
            &tree,
            &tris,
            &Ray::new(o, rng.vec(-1.0, 1.0), 0.0, f32::INFINITY),
        );
        total.accumulate(&c);
    }
    assert!(
        total.inner_steps > 3000 && total.tris_tested > 3000,
        "{total:?}"
    );
    assert_eq!(total.overflow_restarts, 0);
    // Rays missing the scene bounds (and invalid rays) do no work at all.
    for ray in [
        Ray::new(Vec3::new(5.0, 5.0, 5.0), Vec3::ONE, 0.0, f32::INFINITY),
        Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::X, 0.0, f32::INFINITY),
        Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X, 0.0, 1.0),
        Ray::new(Vec3::ZERO, Vec3::ZERO, 0.0, f32::INFINITY),
        Ray::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X, 0.0, f32::INFINITY),
    ] {
        for any_hit in [false, true] {
            let (h, c) = tree.intersect_counted(&tris, &ray, any_hit);
            assert!(!h.is_hit(), "{ray:?}");
            assert_eq!(c, TraceCounts::default(), "{ray:?}");
        }
    }
}

/// Rays in split planes walk once per side choice, and the counters see the planes.
#[test]
fn counted_trace_sees_in_plane_rays() {
    let mut tris = Vec::new();
    let mut rng = Rng(5);
    for i in 0..40 {
        let z = -0.9 + 0.045 * i as f32;
        let (x0, y0) = (rng.next() * 1.2 - 1.0, rng.next() * 1.5);
        tris.extend(test_meshes::quad_z(z, x0, y0, x0 + 0.4, y0 + 0.3));
    }
    let tree = KdTree::build(&tris, &KdParams::default());
    let planes = split_planes(&tree);
    let (lo, hi) = (tree.bounds.min, tree.bounds.max);
    let inside = |rng: &mut Rng| lo + (hi - lo) * rng.vec(0.0, 1.0);
    // Every walk decides at the root, so a ray in (or starting on) the root's plane is seen.
    let (a, s) = planes[0];
    for _ in 0..50 {
        let mut o = inside(&mut rng);
        o[a] = s;
        let mut d = rng.vec(-1.0, 1.0);
        d[a] = 0.0;
        let c = check_counted(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
        assert!(c.in_plane_steps > 0 && c.side_mask_restarts() > 0, "{c:?}");
        d[a] = 0.5;
        let c = check_counted(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
        assert!(
            c.origin_on_plane_steps > 0 && c.side_mask_restarts() == 0,
            "{c:?}"
        );
    }
    // Deeper planes: the counted walk agrees with the plain one and the counts stay plausible.
    for &(a, s) in planes.iter().take(200) {
        let mut o = inside(&mut rng);
        o[a] = s;
        let mut d = rng.vec(-1.0, 1.0);
        d[a] = 0.0;
        check_counted(&tree, &tris, &Ray::new(o, d, 0.0, f32::INFINITY));
        check_counted(
            &tree,
            &tris,
            &Ray::new(o, rng.vec(-1.0, 1.0), 0.0, f32::INFINITY),
        );
    }
}

/// A hand-made chain of 70 nested splits overflows the 64-entry stack: the counted walk reports
/// the kd-restarts and still finds the hit.
#[test]
fn counted_trace_reports_overflow_restarts() {
    const CHAIN: u32 = 70;
    let tri = TriVerts::new(
        Vec3::new(0.8, -0.5, -0.5),
        Vec3::new(0.8, 0.5, -0.5),
        Vec3::new(0.8, 0.0, 0.5),
    );
    // Inner node i splits x at 0.5 − 0.005 i; its below child is node i + 1, its above child a
    // leaf after the chain (the leaf above node 0 holds the triangle).
    let mut nodes = Vec::new();
    for i in 0..CHAIN {
        nodes.push(KdNode::inner(0, 0.5 - 0.005 * i as f32, 2 * CHAIN - i));
    }
    nodes.push(KdNode::leaf(0, 0));
    for i in (0..CHAIN).rev() {
        nodes.push(KdNode::leaf(0, (i == 0) as u32));
    }
    let tree = KdTree {
        nodes,
        leaf_tris: alloc::vec![0],
        bounds: Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        },
        depth_bound: MAX_DEPTH,
        stats: KdStats::default(),
    };
    let tris = [tri];
    let ray = Ray::new(Vec3::new(-0.9, 0.0, 0.0), Vec3::X, 0.0, f32::INFINITY);
    let (h, c) = tree.intersect_counted(&tris, &ray, false);
    assert_eq!(h.triangle, 0);
    assert!((h.t - 1.7).abs() < 1e-5, "{h:?}");
    assert_eq!(h, tree.intersect_restart(&tris, &ray));
    assert!(c.overflow_restarts >= 1, "{c:?}");
    assert_eq!(c.max_stack as usize, traverse::STACK_SIZE);
    assert_eq!(c.tris_tested, 1);
}

#[test]
fn check_structure_accepts_built_trees_and_names_the_broken_node() {
    let mesh = test_meshes::icosphere(2);
    let tree = KdTree::build(&mesh.tris, &KdParams::default());
    let n = mesh.tris.len() as u32;
    assert_eq!(tree.check_structure(n), Ok(()));
    let inner = tree
        .nodes
        .iter()
        .position(|k| !k.is_leaf())
        .expect("an icosphere tree has inner nodes") as u32;
    // A child pointing back at its parent: every walk through it would cycle.
    let mut cyclic = tree.clone();
    let old = cyclic.nodes[inner as usize];
    cyclic.nodes[inner as usize] = KdNode::inner(old.axis(), old.split(), inner);
    assert_eq!(
        cyclic.check_structure(n),
        Err(TreeError::Child { node: inner })
    );
    // A leaf whose range runs past leaf_tris, and one naming a triangle the scene lacks.
    let leaf = tree
        .nodes
        .iter()
        .position(|k| k.is_leaf() && k.count() > 0)
        .expect("a non-empty leaf") as u32;
    let mut long = tree.clone();
    long.nodes[leaf as usize] = KdNode::leaf(tree.leaf_tris.len() as u32 - 1, 2);
    assert_eq!(long.check_structure(n), Err(TreeError::Leaf { node: leaf }));
    let highest = *tree.leaf_tris.iter().max().expect("references");
    assert!(matches!(
        tree.check_structure(highest),
        Err(TreeError::Leaf { .. })
    ));
    assert!(KdTree {
        nodes: Vec::new(),
        ..tree.clone()
    }
    .check_structure(n)
    .is_err());
}
