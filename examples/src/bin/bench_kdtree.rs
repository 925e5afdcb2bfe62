//! kd-tree benchmark: build time and quality, and ray throughput with 1 and 2 threads.
//!
//! ```text
//! cargo run --release -p candela-examples --bin bench_kdtree -- [SCENES_DIR] [--out FILE.csv]
//!     [--only NAME] [--build-only] [--kt K_T] [--ki K_I] [--bonus LAMBDA]
//! ```
//!
//! `SCENES_DIR` defaults to `/work/shared/scenes`; the fixed Embree ray sets are read from
//! `SCENES_DIR/../references/cornell-teapot/rays/` when present. For every scene it prints (and
//! writes to `bench_kdtree.csv`) the triangle and degenerate counts, the build time (best of a
//! few builds; OBJ parsing excluded) single-threaded ([`KdTree::build`]) and with 2 threads
//! ([`KdTree::build_with`], the same tree), the SAH cost, node count and depth, and Mrays/s for:
//!
//! * `generated` rays, made the way the Embree reference sets were: primary rays through the
//!   pixel centres of a 1024×768 image of the scene camera; bounce rays from the primary hits,
//!   cosine-weighted about the geometric normal turned toward the camera, origin offset by
//!   1e-4 × the bounding-box diagonal along it; shadow rays from the same points to area-uniform
//!   points on emitter triangles with `t_max = (1 − 1e-4)·distance` (closest hit for primary and
//!   bounce, `occluded` for shadow);
//! * for cornell-teapot also the `fixed` Embree sets, with the agreement of our hits with
//!   Embree's.
//!
//! Threads share the rays through an atomic block counter (`std::thread::scope`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use candela_core::accel::{KdParams, KdTree};
use candela_core::geometry::{Hit, Ray, TriVerts};
use candela_core::scene::Scene;
use candela_cpu::ThreadJoin;

/// Scene folders, in report order.
const SCENES: [&str; 6] = [
    "cornell-box",
    "teapot",
    "cornell-teapot",
    "conference",
    "cornell-materials",
    "bunny",
];

/// Embree 4 (2 threads, this machine) primary / bounce / shadow Mrays/s from
/// `shared/references/README.md`.
fn embree_mrays(scene: &str, kind: Kind) -> Option<f64> {
    let v = match scene {
        "cornell-teapot" => [18.2, 12.9, 20.5],
        "conference" => [7.3, 4.6, 8.7],
        _ => return None,
    };
    Some(v[kind as usize])
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Primary = 0,
    Bounce = 1,
    Shadow = 2,
}

impl Kind {
    fn name(self) -> &'static str {
        ["primary", "bounce", "shadow"][self as usize]
    }
}

/// Best time of a few runs of `f` (at least two, and about a second in all); returns the
/// last result.
fn best_of<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let all = Instant::now();
    let mut i = 0;
    loop {
        let t = Instant::now();
        let out = f();
        best = best.min(t.elapsed().as_secs_f64());
        i += 1;
        if i >= 5 || (i >= 2 && all.elapsed().as_secs_f64() > 1.0) {
            return (best, out);
        }
    }
}

/// A named group of primary / bounce / shadow rays, with Embree's hits when known.
type RaySets = (&'static str, [Vec<Ray>; 3], Option<[Vec<Hit>; 3]>);

/// A small deterministic generator (PCG-style LCG with an xorshift output).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = ((self.0 >> 18) ^ self.0) >> 27;
        (x as u32 >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

struct Args {
    scenes: PathBuf,
    out: PathBuf,
    only: Option<String>,
    build_only: bool,
    params: KdParams,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        scenes: PathBuf::from("/work/shared/scenes"),
        out: PathBuf::from("bench_kdtree.csv"),
        only: None,
        build_only: false,
        params: KdParams::default(),
    };
    let num = |v: Option<String>, flag: &str| -> Result<f32, String> {
        v.and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{flag} needs a number"))
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => args.out = it.next().ok_or("--out needs a file")?.into(),
            "--build-only" => args.build_only = true,
            "--kt" => args.params.traversal_cost = num(it.next(), "--kt")?,
            "--ki" => args.params.intersection_cost = num(it.next(), "--ki")?,
            "--bonus" => args.params.empty_bonus = num(it.next(), "--bonus")?,
            "--only" => args.only = Some(it.next().ok_or("--only needs a scene name")?),
            "-h" | "--help" => {
                return Err("usage: bench_kdtree [SCENES_DIR] [--out FILE.csv] [--only NAME] [--build-only] [--kt K] [--ki K] [--bonus L]".into())
            }
            _ if a.starts_with("--") => return Err(format!("unknown flag {a}")),
            _ => args.scenes = a.into(),
        }
    }
    Ok(args)
}

/// The scene's OBJ: the only `*.obj` in its folder.
fn find_obj(dir: &Path) -> Option<PathBuf> {
    let mut objs: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "obj"))
        .collect();
    objs.sort();
    objs.into_iter().next()
}

fn triangles(scene: &Scene) -> Vec<TriVerts> {
    (0..scene.triangles.len())
        .map(|i| {
            let [a, b, c] = scene.triangle_positions(i);
            TriVerts::new(a, b, c)
        })
        .collect()
}

fn read_records<const N: usize>(path: &Path) -> Option<Vec<[u32; N]>> {
    let bytes = std::fs::read(path).ok()?;
    Some(
        bytes
            .chunks_exact(4 * N)
            .map(|c| {
                std::array::from_fn(|i| u32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap()))
            })
            .collect(),
    )
}

fn read_rays(path: &Path) -> Option<Vec<Ray>> {
    Some(
        read_records::<8>(path)?
            .into_iter()
            .map(|r| Ray::from_record(r.map(f32::from_bits)))
            .collect(),
    )
}

fn read_hits(path: &Path) -> Option<Vec<Hit>> {
    Some(
        read_records::<4>(path)?
            .into_iter()
            .map(|h| Hit {
                t: f32::from_bits(h[0]),
                triangle: h[1],
                u: f32::from_bits(h[2]),
                v: f32::from_bits(h[3]),
            })
            .collect(),
    )
}

/// Rays generated the way the Embree reference sets were (see the module docs).
fn generate_rays(scene: &Scene, tree: &KdTree, tris: &[TriVerts], seed: u64) -> [Vec<Ray>; 3] {
    let (w, h) = (1024u32, 768u32);
    let frame = scene.camera.frame(w, h);
    let mut primary = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (o, d, _) = frame.generate(x as f32 + 0.5, y as f32 + 0.5, [0.5, 0.5], 0.0);
            primary.push(Ray::new(o, d, 0.0, f32::INFINITY));
        }
    }
    let eps = 1e-4 * tree.bounds.diagonal();
    // Emitter triangles with their cumulative areas.
    let mut emitters = Vec::new();
    let mut total = 0.0f64;
    for (i, t) in scene.triangles.iter().enumerate() {
        let m = scene.materials.get(t.material as usize);
        if m.is_some_and(|m| m.is_emissive()) && tris[i].area() > 0.0 {
            total += tris[i].area() as f64;
            emitters.push((i, total));
        }
    }
    let mut rng = Rng(seed);
    let (mut bounce, mut shadow) = (Vec::new(), Vec::new());
    for r in &primary {
        let hit = tree.intersect(tris, r);
        if !hit.is_hit() {
            continue;
        }
        let tri = &tris[hit.triangle as usize];
        let [a, b, c] = tri.points();
        let p = a * (1.0 - hit.u - hit.v) + b * hit.u + c * hit.v;
        let mut n = tri.normal().normalize();
        if n.dot(r.d()) > 0.0 {
            n = -n;
        }
        let o = p + n * eps;
        // Cosine-weighted direction about n.
        let (u1, u2) = (rng.next(), rng.next());
        let (rad, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
        let (tx, ty) = n.any_orthonormal_pair();
        let d = tx * (rad * phi.cos()) + ty * (rad * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt();
        bounce.push(Ray::new(o, d.normalize(), 0.0, f32::INFINITY));
        let mat = scene
            .materials
            .get(scene.triangles[hit.triangle as usize].material as usize);
        if emitters.is_empty() || mat.is_some_and(|m| m.is_emissive()) {
            continue;
        }
        let pick = rng.next() as f64 * total;
        let k = emitters
            .partition_point(|e| e.1 < pick)
            .min(emitters.len() - 1);
        let [ea, eb, ec] = tris[emitters[k].0].points();
        let (s1, s2) = (rng.next().sqrt(), rng.next());
        let q = ea * (1.0 - s1) + eb * (s1 * (1.0 - s2)) + ec * (s1 * s2);
        let to = q - o;
        let dist = to.length();
        if dist > 0.0 {
            shadow.push(Ray::new(o, to / dist, 0.0, (1.0 - 1e-4) * dist));
        }
    }
    [primary, bounce, shadow]
}

/// Traces `rays` on `threads` threads, repeating the whole set until at least `min_s` seconds
/// passed; returns (Mrays/s, hits counted in the last repetition).
fn throughput(
    tree: &KdTree,
    tris: &[TriVerts],
    rays: &[Ray],
    shadow: bool,
    threads: usize,
    min_s: f64,
) -> (f64, usize) {
    const BLOCK: usize = 1024;
    let mut reps = 0usize;
    let mut hits = 0usize;
    let start = Instant::now();
    while reps == 0 || start.elapsed().as_secs_f64() < min_s {
        let next = AtomicUsize::new(0);
        let total = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| {
                    let mut n = 0;
                    loop {
                        let b = next.fetch_add(1, Ordering::Relaxed) * BLOCK;
                        if b >= rays.len() {
                            break;
                        }
                        for r in &rays[b..(b + BLOCK).min(rays.len())] {
                            let h = if shadow {
                                tree.occluded(tris, r)
                            } else {
                                tree.intersect(tris, r).is_hit()
                            };
                            n += h as usize;
                        }
                    }
                    total.fetch_add(n, Ordering::Relaxed);
                });
            }
        });
        hits = total.into_inner();
        reps += 1;
    }
    let secs = start.elapsed().as_secs_f64();
    ((rays.len() * reps) as f64 / secs / 1e6, hits)
}

/// Agreement with Embree's hits: (same hit/miss, same triangle among common hits, common hits).
fn agreement(
    tree: &KdTree,
    tris: &[TriVerts],
    rays: &[Ray],
    reference: &[Hit],
    shadow: bool,
) -> (usize, usize, usize) {
    let (mut same_hit, mut same_tri, mut common) = (0, 0, 0);
    for (r, e) in rays.iter().zip(reference) {
        if shadow {
            same_hit += (tree.occluded(tris, r) == e.is_hit()) as usize;
            continue;
        }
        let h = tree.intersect(tris, r);
        same_hit += (h.is_hit() == e.is_hit()) as usize;
        if h.is_hit() && e.is_hit() {
            common += 1;
            same_tri += (h.triangle == e.triangle) as usize;
        }
    }
    (same_hit, same_tri, common)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut csv = String::from(
        "scene,triangles,degenerate,build_s,build_s_2t,sah_cost,nodes,leaves,depth,leaf_refs,ray_set,kind,rays,mrays_1t,mrays_2t,embree_2t\n",
    );
    println!(
        "{:<18} {:>8} {:>6} {:>8} {:>8} {:>7} {:>8} {:>5} | {:<9} {:<7} {:>7} {:>8} {:>8} {:>7}",
        "scene",
        "tris",
        "degen",
        "build_s",
        "build_2t",
        "SAH",
        "nodes",
        "depth",
        "set",
        "kind",
        "rays",
        "Mray/s1",
        "Mray/s2",
        "Embree2"
    );
    for name in SCENES {
        if args.only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let dir = args.scenes.join(name);
        let Some(obj) = find_obj(&dir) else {
            eprintln!("{}: no OBJ found, skipped", dir.display());
            continue;
        };
        let loaded = match candela_io::load_obj(&obj) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("{e}");
                continue;
            }
        };
        let scene = loaded.scene;
        let tris = triangles(&scene);
        let (best, tree) = best_of(|| KdTree::build(&tris, &args.params));
        let (best_2t, tree_2t) =
            best_of(|| KdTree::build_with(&tris, &args.params, &ThreadJoin::new(2)));
        assert!(
            tree.nodes == tree_2t.nodes && tree.leaf_tris == tree_2t.leaf_tris,
            "{name}: the parallel build differs"
        );
        let s = tree.stats;
        let head = format!(
            "{name},{},{},{best:.4},{best_2t:.4},{:.2},{},{},{},{}",
            tris.len(),
            s.degenerate,
            s.sah_cost,
            s.nodes,
            s.leaves,
            s.depth,
            s.leaf_refs
        );
        if args.build_only {
            println!(
                "{name:<18} {:>8} {:>6} {best:>8.4} {best_2t:>8.4} {:>7.2} {:>8} {:>5}",
                tris.len(),
                s.degenerate,
                s.sah_cost,
                s.nodes,
                s.depth
            );
            csv.push_str(&format!("{head},,,,,,\n"));
            continue;
        }
        let mut sets: Vec<RaySets> = Vec::new();
        if name == "cornell-teapot" {
            let rays_dir = args.scenes.join("../references/cornell-teapot/rays");
            let load = |k: &str| read_rays(&rays_dir.join(format!("{k}.rays.bin")));
            let hits = |k: &str| read_hits(&rays_dir.join(format!("{k}.hits.bin")));
            if let (Some(p), Some(b), Some(sh)) = (load("primary"), load("bounce"), load("shadow"))
            {
                let reference = match (hits("primary"), hits("bounce"), hits("shadow")) {
                    (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                    _ => None,
                };
                sets.push(("fixed", [p, b, sh], reference));
            }
        }
        sets.push((
            "generated",
            generate_rays(&scene, &tree, &tris, 0x5eed),
            None,
        ));
        for (set, rays, reference) in &sets {
            for kind in [Kind::Primary, Kind::Bounce, Kind::Shadow] {
                let rs = &rays[kind as usize];
                if rs.is_empty() {
                    continue;
                }
                let shadow = kind == Kind::Shadow;
                let (m1, h1) = throughput(&tree, &tris, rs, shadow, 1, 0.5);
                let (m2, h2) = throughput(&tree, &tris, rs, shadow, 2, 0.5);
                assert_eq!(h1, h2, "thread count changed the answers");
                let embree = embree_mrays(name, kind);
                let e = embree.map_or(String::new(), |e| format!("{e:.1}"));
                println!(
                    "{name:<18} {:>8} {:>6} {best:>8.4} {best_2t:>8.4} {:>7.2} {:>8} {:>5} | {set:<9} {:<7} {:>7} {m1:>8.2} {m2:>8.2} {e:>7}",
                    tris.len(),
                    s.degenerate,
                    s.sah_cost,
                    s.nodes,
                    s.depth,
                    kind.name(),
                    rs.len()
                );
                csv.push_str(&format!(
                    "{head},{set},{},{},{m1:.3},{m2:.3},{e}\n",
                    kind.name(),
                    rs.len()
                ));
                if let Some(refs) = reference {
                    let (same, tri, common) =
                        agreement(&tree, &tris, rs, &refs[kind as usize], shadow);
                    println!(
                        "{:>18}   vs Embree: hit/miss agree on {same} of {}; same triangle on {tri} of {common} common hits",
                        "",
                        rs.len()
                    );
                }
            }
        }
        if sets.iter().all(|s| s.1.iter().all(Vec::is_empty)) {
            csv.push_str(&format!("{head},,,,,,\n"));
        }
    }
    let written = std::fs::File::create(&args.out).and_then(|mut f| f.write_all(csv.as_bytes()));
    match written {
        Ok(()) => println!("wrote {}", args.out.display()),
        Err(e) => {
            eprintln!("{}: {e}", args.out.display());
            std::process::exit(1);
        }
    }
}
