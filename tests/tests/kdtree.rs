//! The kd-tree against brute force (every triangle, the same watertight test) and against
//! Embree's hits on the cornell-teapot fixed ray sets.
//!
//! Agreement rules, for every ray:
//! - the same hit/miss answer;
//! - the same triangle (equal `t` goes to the lower index in both); a different triangle would
//!   be accepted only at a near-tie (`t` within 1e-6 relative), and such cases are counted and
//!   must stay (almost) absent;
//! - `t` within 1e-5 relative of the exact (f64) ray–plane distance of the reported triangle,
//!   or within the f32 rounding of the coordinates (1e-6 of their magnitude, for hits very close
//!   to the origin), widened by 1/|cos θ| for grazing hits whose f32 `t` is ill-conditioned;
//!   needle soups and hits at t < 1e-6 from rays starting on a surface are not checked in f64;
//! - `intersect_restart` (the paper's leaf-list kernels) returns exactly what `intersect` does,
//!   and `occluded` / `occluded_restart` agree with them.

use std::path::{Path, PathBuf};

use candela_core::accel::{KdParams, KdTree};
use candela_core::geometry::{intersect_triangle, Hit, Ray, RayPrecomp, TriVerts};
use candela_core::Vec3;

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn rays_dir() -> PathBuf {
    manifest().join("data/cornell-teapot-rays")
}

/// The cornell-teapot mesh, triangles in OBJ file order.
fn cornell_teapot() -> Vec<TriVerts> {
    let path = manifest().join("../io/data/cornell-teapot/cornell-teapot.obj");
    let loaded = candela_io::load_obj(&path).unwrap_or_else(|e| panic!("{e}"));
    let scene = loaded.scene;
    (0..scene.triangles.len())
        .map(|i| {
            let [a, b, c] = scene.triangle_positions(i);
            TriVerts::new(a, b, c)
        })
        .collect()
}

fn read_words<const N: usize>(path: &Path) -> Vec<[u32; N]> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes.len() % (4 * N), 0, "{}", path.display());
    bytes
        .chunks_exact(4 * N)
        .map(|c| {
            std::array::from_fn(|i| u32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap()))
        })
        .collect()
}

fn read_rays(path: &Path) -> Vec<Ray> {
    read_words::<8>(path)
        .into_iter()
        .map(|r| Ray::from_record(r.map(f32::from_bits)))
        .collect()
}

fn read_hits(path: &Path) -> Vec<Hit> {
    read_words::<4>(path)
        .into_iter()
        .map(|h| Hit {
            t: f32::from_bits(h[0]),
            triangle: h[1],
            u: f32::from_bits(h[2]),
            v: f32::from_bits(h[3]),
        })
        .collect()
}

fn degenerate(t: &TriVerts) -> bool {
    let [a, b, c] = [t.p0, t.p1, t.p2].map(|p| p.map(|x| x as f64));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    e1[1] * e2[2] - e1[2] * e2[1] == 0.0
        && e1[2] * e2[0] - e1[0] * e2[2] == 0.0
        && e1[0] * e2[1] - e1[1] * e2[0] == 0.0
}

/// Closest hit over every non-degenerate triangle, lower index on equal `t`.
fn brute(tris: &[TriVerts], ray: &Ray) -> Hit {
    if !ray.is_valid() {
        return Hit::MISS;
    }
    let pre = RayPrecomp::new(ray);
    let (mut best, mut t_best) = (Hit::MISS, ray.t_max);
    for (i, tri) in tris.iter().enumerate() {
        if degenerate(tri) {
            continue;
        }
        if let Some((t, u, v)) = intersect_triangle(&pre, tri, ray.t_min, t_best) {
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

/// The exact distance along the ray to the plane of `tri`, in f64, and |cos| of the angle
/// between the ray and the plane's normal.
fn plane_t(tri: &TriVerts, ray: &Ray) -> (f64, f64) {
    let d = |p: [f32; 4]| [p[0] as f64, p[1] as f64, p[2] as f64];
    let (a, b, c) = (d(tri.p0), d(tri.p1), d(tri.p2));
    let (o, dir) = (ray.origin.map(|x| x as f64), ray.dir.map(|x| x as f64));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let nd = dot(n, dir);
    let cos = nd.abs() / (dot(n, n) * dot(dir, dir)).sqrt();
    (dot(n, [a[0] - o[0], a[1] - o[1], a[2] - o[2]]) / nd, cos)
}

/// Counts of the ways the tree matched its reference.
#[derive(Debug, Default)]
struct Tally {
    rays: usize,
    hits: usize,
    near_ties: usize,
    on_surface: usize,
}

/// Checks one ray against brute force (see the module docs); `exact` also checks `t` against
/// the f64 ray–plane distance.
fn check_brute(tree: &KdTree, tris: &[TriVerts], ray: &Ray, exact: bool, tally: &mut Tally) {
    let k = tree.intersect(tris, ray);
    assert_eq!(
        tree.intersect_restart(tris, ray),
        k,
        "restart differs: {ray:?}"
    );
    let occ = tree.occluded(tris, ray);
    assert_eq!(tree.occluded_restart(tris, ray), occ, "{ray:?}");
    let mut b = brute(tris, ray);
    // A ray that starts exactly on a surface sees it at t ≈ ±1e-9 through rounding; whether
    // such a hit is found depends on which side of a split plane the walk goes, so it is
    // skipped in the comparison (and counted).
    let mut on_surface = false;
    while b.is_hit() && b.t < 1e-6 && b != k {
        on_surface = true;
        b = brute(tris, &Ray { t_min: b.t, ..*ray });
    }
    tally.rays += 1;
    tally.on_surface += on_surface as usize;
    assert_eq!(
        k.is_hit(),
        b.is_hit(),
        "hit/miss: kd {k:?} brute {b:?} {ray:?}"
    );
    if on_surface {
        assert!(occ || !k.is_hit());
    } else {
        assert_eq!(occ, k.is_hit(), "occluded: {ray:?}");
    }
    if !k.is_hit() {
        return;
    }
    tally.hits += 1;
    if k.triangle != b.triangle {
        let rel = ((k.t - b.t) / b.t).abs();
        assert!(
            rel <= 1e-6,
            "triangle {} at {} vs brute {} at {}: {ray:?}",
            k.triangle,
            k.t,
            b.triangle,
            b.t
        );
        tally.near_ties += 1;
    } else {
        assert_eq!(k, b, "{ray:?}");
    }
    if k.t < 1e-6 {
        // The ray starts on this surface (exact t = 0): nothing to compare against.
        tally.on_surface += !on_surface as usize;
        return;
    }
    if exact {
        let (t64, cos) = plane_t(&tris[k.triangle as usize], ray);
        let d = Vec3::from_array(ray.dir).length() as f64;
        let scale = Vec3::from_array(ray.origin).abs().max_element() as f64 + t64 * d;
        let tol = (1e-5 * t64).max(1e-6 * scale / d) / cos.max(1e-3);
        assert!(
            (k.t as f64 - t64).abs() <= tol,
            "t {} vs exact {t64} (cos {cos}): {ray:?}",
            k.t
        );
    }
}

/// A small xorshift generator.
struct Rng(u32);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next()) * (hi - lo) + Vec3::splat(lo)
    }
}

/// Soups of random triangles (small, large, long and thin) with random rays and rays aimed at
/// triangle interiors, vertices and edges.
#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng(0x1234_5679);
    for (n, size, needle) in [
        (500usize, 0.3f32, false),
        (5000, 0.05, false),
        (3000, 0.4, true),
    ] {
        let tris: Vec<TriVerts> = (0..n)
            .map(|_| {
                let c = rng.vec(-1.0, 1.0);
                let s = size * (0.05 + rng.next());
                let a = c + rng.vec(-s, s);
                let b = c + rng.vec(-s, s);
                let c2 = if needle {
                    a + (b - a) * rng.next() + rng.vec(-1e-3, 1e-3) * s
                } else {
                    c + rng.vec(-s, s)
                };
                TriVerts::new(a, b, c2)
            })
            .collect();
        let tree = KdTree::build(&tris, &KdParams::default());
        assert!(tree.stats.depth <= tree.depth_bound);
        let mut tally = Tally::default();
        for i in 0..6000 {
            let o = rng.vec(-1.6, 1.6);
            let tri = &tris[(rng.next() * n as f32) as usize % n];
            let [a, b, c] = tri.points();
            let target = match i % 4 {
                0 => a,
                1 => a + (b - a) * rng.next(),
                2 => {
                    let (u, v) = (rng.next(), rng.next());
                    let (u, v) = if u + v > 1.0 {
                        (1.0 - u, 1.0 - v)
                    } else {
                        (u, v)
                    };
                    a + (b - a) * u + (c - a) * v
                }
                _ => o + rng.vec(-1.0, 1.0),
            };
            let t_max = if i % 5 == 0 {
                0.5 + rng.next()
            } else {
                f32::INFINITY
            };
            check_brute(
                &tree,
                &tris,
                &Ray::new(o, target - o, 0.0, t_max),
                !needle,
                &mut tally,
            );
        }
        eprintln!("soup {n} (needles {needle}): {tally:?}");
        assert!(tally.hits > 1000 && tally.near_ties == 0, "{tally:?}");
    }
}

/// The real mesh: Embree's rays (including the 22 that start on a surface), rays from inside
/// the box in random directions, and rays aimed exactly at mesh vertices (where several
/// triangles tie up to rounding, so a different but equally close triangle is expected there).
#[test]
fn cornell_teapot_matches_brute_force() {
    let tris = cornell_teapot();
    assert_eq!(tris.len(), 16_268);
    let tree = KdTree::build(&tris, &KdParams::default());
    assert_eq!(tree.stats.degenerate, 0);
    assert!(tree.stats.depth <= tree.depth_bound && tree.depth_bound == 26);
    let mut rays: Vec<Ray> = ["primary", "bounce", "shadow"]
        .iter()
        .flat_map(|k| read_rays(&rays_dir().join(format!("{k}.rays.bin"))))
        .collect();
    rays.extend(read_rays(&rays_dir().join("surface-origin.rays.bin")));
    let mut rng = Rng(77);
    let mut inside = || {
        Vec3::new(
            rng.next() * 1.9 - 0.95,
            rng.next() * 1.9 + 0.02,
            rng.next() * 1.9 - 0.98,
        )
    };
    let mut dirs = Rng(78);
    for _ in 0..3000 {
        rays.push(Ray::new(inside(), dirs.vec(-1.0, 1.0), 0.0, f32::INFINITY));
    }
    let mut tally = Tally::default();
    for r in &rays {
        check_brute(&tree, &tris, r, true, &mut tally);
    }
    eprintln!("cornell-teapot vs brute force: {tally:?}");
    assert!(tally.hits > 6000 && tally.near_ties == 0, "{tally:?}");
    let mut at_vertices = Tally::default();
    let mut pick = Rng(79);
    for _ in 0..3000 {
        let [a, _, _] = tris[(pick.next() * tris.len() as f32) as usize % tris.len()].points();
        let o = inside();
        check_brute(
            &tree,
            &tris,
            &Ray::new(o, a - o, 0.0, f32::INFINITY),
            true,
            &mut at_vertices,
        );
    }
    eprintln!("cornell-teapot rays aimed at vertices: {at_vertices:?}");
    assert!(
        at_vertices.hits > 2900 && at_vertices.near_ties <= 3,
        "{at_vertices:?}"
    );
}

/// Our hits against Embree's on the first 4096 rays of each fixed set.
#[test]
fn cornell_teapot_matches_embree() {
    let tris = cornell_teapot();
    let tree = KdTree::build(&tris, &KdParams::default());
    for kind in ["primary", "bounce", "shadow"] {
        let rays = read_rays(&rays_dir().join(format!("{kind}.rays.bin")));
        let hits = read_hits(&rays_dir().join(format!("{kind}.hits.bin")));
        assert_eq!((rays.len(), hits.len()), (4096, 4096));
        let (mut common, mut same_tri, mut other_tri) = (0, 0, 0);
        for (i, (r, e)) in rays.iter().zip(&hits).enumerate() {
            let k = tree.intersect(&tris, r);
            assert_eq!(
                tree.occluded(&tris, r),
                e.is_hit(),
                "{kind} ray {i}: occluded vs Embree {e:?}"
            );
            assert_eq!(
                k.is_hit(),
                e.is_hit(),
                "{kind} ray {i}: kd {k:?} Embree {e:?}"
            );
            if !k.is_hit() {
                continue;
            }
            common += 1;
            let rel = ((k.t - e.t) / e.t).abs();
            assert!(rel <= 1e-5, "{kind} ray {i}: t {} vs Embree {}", k.t, e.t);
            if k.triangle == e.triangle {
                same_tri += 1;
                // The same hit point (barycentrics amplify a small t difference on small
                // triangles hit at grazing angles, so compare positions).
                let [a, b, c] = tris[k.triangle as usize].points();
                let p = |h: &Hit| a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
                let dp = (p(&k) - p(e)).length();
                assert!(
                    dp <= 2e-5 * k.t.max(1.0),
                    "{kind} ray {i}: {k:?} vs {e:?} ({dp})"
                );
            } else {
                // Two triangles meeting where the ray passes: both are hit at this t.
                other_tri += 1;
                let pre = RayPrecomp::new(r);
                let theirs =
                    intersect_triangle(&pre, &tris[e.triangle as usize], 0.0, f32::INFINITY);
                assert!(
                    theirs.is_some_and(|h| ((h.0 - k.t) / k.t).abs() <= 1e-5),
                    "{kind} ray {i}: Embree's triangle {} is not hit where ours ({}) is",
                    e.triangle,
                    k.triangle
                );
            }
        }
        eprintln!("{kind}: {common} common hits, {same_tri} on the same triangle, {other_tri} on a neighbour at the same t");
        assert!(
            other_tri * 500 <= common.max(1),
            "{kind}: {other_tri} of {common} on other triangles"
        );
    }
}

/// The 22 rays on which Embree and Mitsuba disagree: all start exactly in the plane of the
/// right wall (triangle 6). Embree reports that wall at t = 0; Mitsuba does not. Candela never
/// reports t = 0 (hits need t > t_min = 0), so each ray must either match Mitsuba or hit the
/// wall it starts on at a rounding-level t.
#[test]
fn surface_origin_rays_are_the_documented_cases() {
    let tris = cornell_teapot();
    let tree = KdTree::build(&tris, &KdParams::default());
    let rays = read_rays(&rays_dir().join("surface-origin.rays.bin"));
    let embree = read_hits(&rays_dir().join("surface-origin.embree.hits.bin"));
    let mitsuba = read_hits(&rays_dir().join("surface-origin.mitsuba.hits.bin"));
    let list = std::fs::read_to_string(rays_dir().join("surface-origin.txt")).unwrap();
    let cases: Vec<(String, usize)> = list
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace();
            (
                it.next().unwrap().to_string(),
                it.next().unwrap().parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        (rays.len(), embree.len(), mitsuba.len(), cases.len()),
        (22, 22, 22, 22)
    );
    // None of them is among the first 4096 rays the Embree comparison uses.
    assert!(cases.iter().all(|(_, i)| *i >= 4096));
    let (mut like_mitsuba, mut own_wall) = (0, 0);
    for (j, r) in rays.iter().enumerate() {
        let (kind, index) = &cases[j];
        // The data: Embree hit the right wall (triangle 6, plane x = 1) at t = 0.
        assert_eq!(
            (embree[j].t, embree[j].triangle, r.origin[0]),
            (0.0, 6, 1.0)
        );
        let shadow = kind == "shadow";
        let k = tree.intersect(&tris, r);
        assert!(!k.is_hit() || k.t > 0.0);
        let m = mitsuba[j];
        let same_as_mitsuba = if shadow {
            tree.occluded(&tris, r) == m.is_hit()
        } else {
            k.is_hit() == m.is_hit()
                && (!k.is_hit() || (k.triangle == m.triangle && ((k.t - m.t) / m.t).abs() <= 1e-5))
        };
        if same_as_mitsuba {
            like_mitsuba += 1;
        } else {
            assert!(
                k.triangle == 6 && k.t < 1e-6,
                "{kind} ray {index}: kd {k:?}, Mitsuba {m:?}, Embree {:?}",
                embree[j]
            );
            own_wall += 1;
        }
    }
    eprintln!("origin-on-surface rays: {like_mitsuba} match Mitsuba, {own_wall} hit their own wall at t < 1e-6 (Embree: t = 0)");
    assert_eq!(like_mitsuba + own_wall, 22);
}

/// Three bounce rays of the fixed set start within 1e-7 of a wall (at the floor/wall corner,
/// not in its plane) and head into it: Embree hits that wall at t ≈ 1.2–2.1e-7, and so must we.
/// The hit lies within the watertight test's own `t` error bound, so only the plane-distance
/// proof keeps it (`geometry::triangle`); without it the ray would pass through the wall.
#[test]
fn rays_starting_next_to_a_wall_hit_it() {
    let tris = cornell_teapot();
    let tree = KdTree::build(&tris, &KdParams::default());
    let rays = read_rays(&rays_dir().join("near-wall.rays.bin"));
    let embree = read_hits(&rays_dir().join("near-wall.embree.hits.bin"));
    assert_eq!((rays.len(), embree.len()), (3, 3));
    for (i, (r, e)) in rays.iter().zip(&embree).enumerate() {
        assert!(e.is_hit() && e.t < 3e-7, "ray {i}: the data changed");
        let k = tree.intersect(&tris, r);
        assert_eq!(
            k.triangle, e.triangle,
            "near-wall ray {i}: {k:?} vs Embree {e:?}"
        );
        // A t this small next to coordinates of 1 carries a few per cent of rounding.
        assert!(
            ((k.t - e.t) / e.t).abs() < 0.05,
            "near-wall ray {i}: {k:?} vs {e:?}"
        );
        assert!(tree.occluded(&tris, r), "near-wall ray {i} is not occluded");
    }
}

/// `PreparedScene::new_with` on host threads (what the CLI does) builds the serial tree, node
/// for node.
#[test]
fn prepared_scene_on_threads_has_the_serial_tree() {
    use candela_core::scene::PreparedScene;
    let loaded = candela_io::builtin_scene();
    let kd = KdParams::default();
    let serial = PreparedScene::new(&loaded.scene, &kd).unwrap();
    let threaded =
        PreparedScene::new_with(&loaded.scene, &kd, &candela_cpu::ThreadJoin::new(4)).unwrap();
    assert!(serial.tree.nodes.len() > 100);
    assert_eq!(serial.tree.nodes, threaded.tree.nodes);
    assert_eq!(serial.tree.leaf_tris, threaded.tree.leaf_tris);
}
