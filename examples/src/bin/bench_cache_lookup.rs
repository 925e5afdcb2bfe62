//! Irradiance-cache lookup cost: the paper's multiple-reference octree vs the hashed grid vs
//! brute force, on a realistic record set (an analytic Cornell-like room, placed with the
//! screen-space quadtree plus one coverage pass, gathered analytically).
//!
//! `cargo run --release -p candela-examples --bin bench_cache_lookup [-- WIDTH HEIGHT QUERIES]`
//!
//! Prints ns per lookup, records evaluated per lookup, references (and per record), and memory.
//! Compare ns/lookup with the cost of one kd-tree ray cast (`bench_kdtree`): the paper measured
//! an octree lookup at about one ray cast (PAPER §5.2).

use std::hint::black_box;
use std::time::Instant;

use candela_core::irradiance::{
    build_record, clamp_neighbours, coverage_pass, place_points, AnalyticScene, BruteForce,
    CacheLookup, CachePoint, CacheRecord, GBufferTexel, HashGrid, HashGridParams, InterpParams,
    IrradianceCache, PlacementParams, Selection, Stratification,
};
use candela_core::sampling::rng::{pcg_hash, to_unit_float};
use candela_core::Vec3;

fn gather_all(
    scene: &AnalyticScene,
    pts: &[CachePoint],
    first: u32,
    strat: &Stratification,
    r_min: f32,
    r_max: f32,
) -> Vec<CacheRecord> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = pts.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let hs: Vec<_> = pts
            .chunks(chunk)
            .enumerate()
            .map(|(c, part)| {
                s.spawn(move || {
                    part.iter()
                        .enumerate()
                        .map(|(i, pt)| {
                            let idx = first + (c * chunk + i) as u32;
                            let smp = scene.gather(pt, strat, 1, idx);
                            build_record(pt, strat, &smp, r_min, r_max)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    })
}

struct Row {
    name: String,
    ns: f64,
    visited: f64,
    refs: usize,
    bytes: usize,
}

fn time_structure(
    name: &str,
    s: &dyn CacheLookup,
    records: &[CacheRecord],
    queries: &[(Vec3, Vec3)],
    p: &InterpParams,
    refs: usize,
    bytes: usize,
) -> (Row, Vec<(f32, Vec3)>) {
    // Warm-up and the per-query values (for the agreement check).
    let values: Vec<(f32, Vec3)> = queries
        .iter()
        .map(|&(x, n)| s.interpolate(records, x, n, p))
        .collect();
    let mut visited = 0u64;
    for &(x, n) in queries.iter().take(10_000) {
        let mut sel = Selection::new(p.max_records);
        s.select(records, x, n, p, &mut sel);
        visited += sel.visited as u64;
    }
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        let mut acc = Vec3::ZERO;
        for &(x, n) in queries {
            if let Some(e) = s.lookup(records, x, n, p) {
                acc += e;
            }
        }
        black_box(acc);
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / queries.len() as f64);
    }
    (
        Row {
            name: name.into(),
            ns: best,
            visited: visited as f64 / queries.len().min(10_000) as f64,
            refs,
            bytes,
        },
        values,
    )
}

fn main() {
    let args: Vec<u32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (w, h) = (
        args.first().copied().unwrap_or(1280),
        args.get(1).copied().unwrap_or(960),
    );
    let nq = args.get(2).copied().unwrap_or(200_000) as usize;

    let scene = AnalyticScene::cornell();
    let t = Instant::now();
    let gbuf: Vec<GBufferTexel> = scene.gbuffer(w, h);
    let pp = PlacementParams::default();
    let ip = InterpParams::default();
    let (r_min, r_max) = ip.radius_bounds(3.0, 20.0);
    let strat = Stratification::default();
    let pts = place_points(&gbuf, w, h, &pp, 1);
    let t_place = t.elapsed().as_secs_f64();
    let mut recs = gather_all(&scene, &pts, 0, &strat, r_min, r_max);
    clamp_neighbours(&mut recs);
    let cache = IrradianceCache::new(recs, ip);
    let t = Instant::now();
    let more = coverage_pass(&cache, &gbuf, w, h, &pp);
    let t_cov = t.elapsed().as_secs_f64();
    let mut recs = cache.records.clone();
    recs.extend(gather_all(
        &scene,
        &more,
        pts.len() as u32,
        &strat,
        r_min,
        r_max,
    ));
    clamp_neighbours(&mut recs);
    let t = Instant::now();
    let cache = IrradianceCache::new(recs, ip);
    let t_build = t.elapsed().as_secs_f64();
    let records = &cache.records;

    // Queries: random valid pixels' hits, moved off the pixel centre by up to a footprint
    // (what secondary vertices near visible surfaces look like).
    let valid: Vec<&GBufferTexel> = gbuf.iter().filter(|t| t.valid()).collect();
    let mut s = 12345u32;
    let mut rnd = || {
        s = pcg_hash(s);
        to_unit_float(s)
    };
    let queries: Vec<(Vec3, Vec3)> = (0..nq)
        .map(|_| {
            let t = valid[(rnd() * valid.len() as f32) as usize % valid.len()];
            let jitter = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * t.footprint();
            let n = t.n();
            let jitter = jitter - n * jitter.dot(n);
            (t.p() + jitter, n)
        })
        .collect();

    println!(
        "scene: analytic Cornell room {w}×{h}, {} valid pixels; {} quadtree/extra points + {} coverage = {} records",
        valid.len(),
        pts.len(),
        more.len(),
        records.len()
    );
    println!(
        "placement {:.1} ms, coverage pass {:.1} ms, octree + grid build {:.1} ms; κ = {}, max_records = {}",
        t_place * 1e3,
        t_cov * 1e3,
        t_build * 1e3,
        ip.kappa,
        ip.max_records
    );

    let grid1 = HashGrid::build_with(
        records,
        ip.kappa,
        &HashGridParams {
            cell_scale: 1.0,
            load: 2.0,
        },
    );
    let grid4 = HashGrid::build_with(
        records,
        ip.kappa,
        &HashGridParams {
            cell_scale: 4.0,
            load: 2.0,
        },
    );
    let mut rows = Vec::new();
    let (o, vo) = time_structure(
        "multiple-reference octree",
        &cache.octree,
        records,
        &queries,
        &ip,
        cache.octree.references(),
        cache.octree.bytes(),
    );
    rows.push(o);
    let (g, vg) = time_structure(
        "hash grid (cell ≥ 2 r)",
        &cache.grid,
        records,
        &queries,
        &ip,
        cache.grid.references(),
        cache.grid.bytes(),
    );
    rows.push(g);
    let (g1, _) = time_structure(
        "hash grid (cell ≥ 1 r)",
        &grid1,
        records,
        &queries,
        &ip,
        grid1.references(),
        grid1.bytes(),
    );
    rows.push(g1);
    let (g4, _) = time_structure(
        "hash grid (cell ≥ 4 r)",
        &grid4,
        records,
        &queries,
        &ip,
        grid4.references(),
        grid4.bytes(),
    );
    rows.push(g4);
    let bq = &queries[..nq.min(2000)];
    let (b, vb) = time_structure("brute force", &BruteForce, records, bq, &ip, 0, 0);
    rows.push(b);

    let agree = vb
        .iter()
        .zip(&vo)
        .zip(&vg)
        .filter(|((b, o), g)| b == o && b == g)
        .count();
    let hits = vo.iter().filter(|v| v.0 >= ip.w_min).count();
    println!(
        "agreement with brute force: {agree}/{} queries identical; hit rate (Σw ≥ w_min) {:.1} %",
        vb.len(),
        100.0 * hits as f64 / vo.len() as f64
    );
    println!();
    println!(
        "| structure | ns/lookup | records evaluated | references | refs/record | memory (KiB) |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    let rec_bytes = std::mem::size_of_val(records.as_slice());
    for r in &rows {
        println!(
            "| {} | {:.0} | {:.1} | {} | {:.2} | {:.0} |",
            r.name,
            r.ns,
            r.visited,
            r.refs,
            r.refs as f64 / records.len() as f64,
            r.bytes as f64 / 1024.0
        );
    }
    println!(
        "(records themselves: {} × {} B = {:.0} KiB, shared by all structures; octree: {} nodes, depth {})",
        records.len(),
        std::mem::size_of::<CacheRecord>(),
        rec_bytes as f64 / 1024.0,
        cache.octree.nodes.len(),
        cache.octree.depth()
    );
}
