//! Traversal work per ray (CPU counters) and the SIMT efficiency it implies for the GPU's
//! merged kernel: traces the GPU benchmark's ray sets ([`candela_examples::ray_sets`]) with the
//! counted stack walk ([`KdTree::intersect_counted`]'s hooks) and prints, per ray kind, the
//! mean / p50 / p99 / max of every count, the efficiency of 32-wide warps running 32
//! consecutive rays (dispatch order, and shuffled), the warp cost tail, and for primary rays
//! where they end and which rays cost most.
//!
//! ```text
//! profile_traversal [--scenes DIR] [--scene NAME]... [--width W --height H] [--csv FILE]
//!                   [--images DIR] [--per-ray DIR] [--top N] [--kt K_T] [--ki K_I]
//!                   [--max-depth D]
//! ```
//! Defaults: `/work/shared/scenes`, scenes `conference` and `cornell-teapot`, 1024×768,
//! `profile_traversal.csv`, no images, top 10. `--images DIR` writes per-pixel work maps of the
//! primary rays (`SCENE-primary-work.exr`: R inner steps, G triangle tests, B leaves;
//! `SCENE-primary-work.png`: the SAH-weighted cost, white at the 99.9th percentile).
//! `--kt`, `--ki`, `--max-depth` change the tree build (not the model's work weights).
//! `--per-ray DIR` writes every ray's counts and hit (`SCENE-KIND.rays.csv`, dispatch order),
//! for comparison with counts taken elsewhere (a GPU counter pass).
//!
//! # The warp model
//!
//! `kd_walk` (shaders/wgsl/kdtree.wgsl) is an outer loop whose iteration is "inner-node `while`
//! down to a leaf, then one leaf test" (plus the `kd_trace` loop of side-mask walks around it;
//! the walks of a ray are concatenated here). A warp runs iteration `k` for all its lanes
//! together: it takes `max_lanes(steps_k)` inner steps and `max_lanes(tris_k)` triangle tests,
//! and it runs `max_lanes(iterations)` iterations. Two efficiencies are printed:
//!
//! * `totals`: `Σ work / (32 · Σ_warps max_lanes(total work))` — the best a warp could do if
//!   lanes could run any part of their work at any time;
//! * `lockstep`: `Σ work / (32 · Σ_warps Σ_k max_lanes(work_k))` — the loop structure above.
//!
//! Orders: `dispatch` (the ray set's own order), `shuffled` (a fixed random permutation) and
//! `costly-1st` (blocks of 256 consecutive rays, most work first: the same warps, scheduled
//! longest first). The dispatch tail is modelled by list scheduling the warps' lockstep costs,
//! in order, on 4096 warp slots.
//!
//! Work is counted as inner steps, triangle tests, and the SAH-weighted sum
//! `K_T · steps + K_I · tests` (the default build costs, 15 and 20). The mailbox column counts
//! the triangle references the GPU's 8-entry per-walk mailbox would skip (the CPU walk has
//! none).
//!
//! Memory traffic is modelled the same way: at each lockstep load (the `j`-th node load of
//! iteration `k`, the `m`-th reference and triangle of its leaf), the warp touches the distinct
//! 32-byte sectors its active lanes address (8-byte nodes, 4-byte references, 48-byte
//! triangles; mailboxed triangles load no vertices). The traversal stack (local memory) is not
//! counted.

use std::fmt::Write as _;
use std::path::PathBuf;

use candela_core::accel::traverse::{Step, TravRay};
use candela_core::accel::{KdNode, KdParams, KdTree, TraceCounter, TraceCounts};
use candela_core::geometry::{Hit, Ray, TriVerts};
use candela_core::scene::PreparedScene;
use candela_examples::ray_sets;

/// SIMT width of the model.
const WARP: usize = 32;

struct Args {
    scenes: PathBuf,
    names: Vec<String>,
    width: u32,
    height: u32,
    csv: PathBuf,
    images: Option<PathBuf>,
    per_ray: Option<PathBuf>,
    top: usize,
    params: KdParams,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scenes: "/work/shared/scenes".into(),
        names: Vec::new(),
        width: 1024,
        height: 768,
        csv: "profile_traversal.csv".into(),
        images: None,
        per_ray: None,
        top: 10,
        params: KdParams::default(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut val = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |s: String| s.parse::<u32>().map_err(|e| format!("{flag} {s}: {e}"));
        let fnum = |s: String| match s.parse::<f32>() {
            Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
            _ => Err(format!("{flag} {s}: needs a positive number")),
        };
        match flag.as_str() {
            "--scenes" => a.scenes = val()?.into(),
            "--scene" => a.names.push(val()?),
            "--width" => a.width = num(val()?)?.max(1),
            "--height" => a.height = num(val()?)?.max(1),
            "--csv" => a.csv = val()?.into(),
            "--images" => a.images = Some(val()?.into()),
            "--per-ray" => a.per_ray = Some(val()?.into()),
            "--top" => a.top = num(val()?)? as usize,
            "--kt" => a.params.traversal_cost = fnum(val()?)?,
            "--ki" => a.params.intersection_cost = fnum(val()?)?,
            "--max-depth" => a.params.max_depth = Some(num(val()?)?),
            "-h" | "--help" => {
                println!("profile_traversal [--scenes DIR] [--scene NAME]... [--width W --height H] [--csv FILE] [--images DIR] [--per-ray DIR] [--top N] [--kt K_T] [--ki K_I] [--max-depth D]");
                std::process::exit(0);
            }
            _ => return Err(format!("unknown flag {flag}")),
        }
    }
    if a.names.is_empty() {
        a.names = vec!["conference".into(), "cornell-teapot".into()];
    }
    Ok(a)
}

/// One outer-loop iteration of a ray: its inner steps, then one leaf.
#[derive(Clone, Copy, Default)]
struct Iteration {
    /// Inner-node decisions before the leaf.
    steps: u32,
    /// Nodes loaded (the inner nodes and the leaf), as a range of [`Lane::nodes`].
    nodes: (u32, u32),
    /// Triangle references tested, as a range of [`Lane::tris`].
    tris: (u32, u32),
    /// The leaf's first index into the reference list.
    first: u32,
}

/// What one ray did, step by step: enough to replay it in a warp.
#[derive(Clone, Default)]
struct Lane {
    /// Node indices in load order.
    nodes: Vec<u32>,
    /// Triangle ids in test order; [`MAILBOXED`] set where the GPU's mailbox skips the test.
    tris: Vec<u32>,
    /// Outer-loop iterations.
    iters: Vec<Iteration>,
}

/// Flag on [`Lane::tris`]: the GPU's 8-entry mailbox has this triangle, so its vertices are
/// not loaded.
const MAILBOXED: u32 = 1 << 31;

/// The [`TraceCounter`] of this program: the per-ray [`TraceCounts`], the step-by-step
/// [`Lane`] and the GPU mailbox's skips.
#[derive(Default)]
struct Recorder {
    counts: TraceCounts,
    lane: Lane,
    iter_start: u32,
    pending_steps: u32,
    mailbox: [u32; 8],
    mailbox_next: usize,
    mailbox_skips: u32,
}

impl Recorder {
    /// Traces `ray` from a clean state; returns the hit.
    fn trace(&mut self, tree: &KdTree, tris: &[TriVerts], ray: &Ray, any_hit: bool) -> Hit {
        self.counts = TraceCounts::default();
        self.lane.nodes.clear();
        self.lane.tris.clear();
        self.lane.iters.clear();
        self.iter_start = 0;
        self.pending_steps = 0;
        self.mailbox_skips = 0;
        let h = candela_core::accel::traverse::trace_counted(tree, tris, ray, any_hit, self);
        let n = self.lane.nodes.len() as u32;
        if n > self.iter_start {
            // A walk that ended at an invalid child index (never for built trees).
            let t = self.lane.tris.len() as u32;
            self.lane.iters.push(Iteration {
                steps: self.pending_steps,
                nodes: (self.iter_start, n),
                tris: (t, t),
                first: 0,
            });
        }
        h
    }
}

impl TraceCounter for Recorder {
    fn walk(&mut self) {
        self.counts.walk();
        // kd_walk starts each walk with an empty mailbox.
        self.mailbox = [u32::MAX; 8];
        self.mailbox_next = 0;
    }
    fn inner_step(&mut self, index: u32, node: KdNode, r: &TravRay, step: &Step) {
        self.counts.inner_step(index, node, r, step);
        self.lane.nodes.push(index);
        self.pending_steps += 1;
    }
    fn push(&mut self, depth: usize) {
        self.counts.push(depth);
    }
    fn leaf(&mut self, index: u32, node: KdNode) {
        self.counts.leaf(index, node);
        self.lane.nodes.push(index);
        let (n, t) = (self.lane.nodes.len() as u32, self.lane.tris.len() as u32);
        self.lane.iters.push(Iteration {
            steps: self.pending_steps,
            nodes: (self.iter_start, n),
            tris: (t, t),
            first: node.first(),
        });
        self.iter_start = n;
        self.pending_steps = 0;
    }
    fn triangle(&mut self, id: u32) {
        self.counts.triangle(id);
        let skipped = self.mailbox.contains(&id);
        if skipped {
            self.mailbox_skips += 1;
        } else {
            self.mailbox[self.mailbox_next & 7] = id;
            self.mailbox_next += 1;
        }
        self.lane
            .tris
            .push(if skipped { id | MAILBOXED } else { id });
        if let Some(last) = self.lane.iters.last_mut() {
            last.tris.1 += 1;
        }
    }
    fn overflow_restart(&mut self) {
        self.counts.overflow_restart();
    }
}

/// What is kept per ray in dispatch order.
#[derive(Clone, Copy)]
struct RayRecord {
    counts: TraceCounts,
    mailbox_skips: u32,
    hit: Hit,
}

/// Bytes of a node, a triangle reference and a triangle record in the GPU's buffers, and of a
/// memory sector (the unit of an NVIDIA L1/L2 transaction).
const NODE_BYTES: u64 = 8;
const REF_BYTES: u64 = 4;
const TRI_BYTES: u64 = 48;
const SECTOR: u64 = 32;

/// Address-space tags of the sector keys (nodes, references, triangles).
const SPACE_NODES: u64 = 0;
const SPACE_REFS: u64 = 1 << 60;
const SPACE_TRIS: u64 = 2 << 60;

/// Warps resident on the GPU at once in the sharing model: 4096 (32 per SM on an H100's
/// 132 SMs, rounded), i.e. 131,072 rays in flight.
const RESIDENT_WARPS: u64 = 4096;

/// Warp-model sums over a ray set in one order.
#[derive(Default)]
struct WarpStats {
    warps: u64,
    rays: u64,
    sum: [f64; 3],
    totals: [f64; 3],
    lockstep: [f64; 3],
    sum_iters: u64,
    lock_iters: u64,
    /// Distinct 32-byte sectors the warp's loads touch, summed over its lockstep loads:
    /// nodes, triangle references, triangle vertices.
    sectors: [u64; 3],
    /// Lockstep cost of each warp (SAH-weighted), for the tail.
    warp_cost: Vec<f64>,
    /// Sector keys the warps of the current resident window requested.
    window: Vec<u64>,
    /// Over the finished windows: sector requests, and distinct sectors.
    window_requests: u64,
    window_distinct: u64,
}

/// Distinct values of `keys` (sorted and deduplicated in place).
fn distinct(keys: &mut Vec<u64>) -> u64 {
    keys.sort_unstable();
    keys.dedup();
    keys.len() as u64
}

impl WarpStats {
    /// Adds one warp replaying `lanes` in lockstep.
    fn add_warp(&mut self, lanes: &[Lane], kt: f64, ki: f64) {
        self.warps += 1;
        self.rays += lanes.len() as u64;
        let cost = |s: f64, t: f64| [s, t, kt * s + ki * t];
        let mut max_tot = [0.0f64; 3];
        let mut max_iters = 0usize;
        for l in lanes {
            let s: u32 = l.iters.iter().map(|i| i.steps).sum();
            let c = cost(s as f64, l.tris.len() as f64);
            for k in 0..3 {
                self.sum[k] += c[k];
                max_tot[k] = max_tot[k].max(c[k]);
            }
            self.sum_iters += l.iters.len() as u64;
            max_iters = max_iters.max(l.iters.len());
        }
        let mut lock = [0.0f64; 3];
        let mut keys = Vec::with_capacity(2 * WARP);
        for k in 0..max_iters {
            let it = |l: &Lane| l.iters.get(k).copied();
            let (mut ms, mut mt, mut mn) = (0u32, 0u32, 0u32);
            for i in lanes.iter().filter_map(it) {
                ms = ms.max(i.steps);
                mt = mt.max(i.tris.1 - i.tris.0);
                mn = mn.max(i.nodes.1 - i.nodes.0);
            }
            let c = cost(ms as f64, mt as f64);
            for j in 0..3 {
                lock[j] += c[j];
            }
            for j in 0..mn {
                keys.clear();
                for (l, i) in lanes.iter().filter_map(|l| it(l).map(|i| (l, i))) {
                    if let Some(&n) = l.nodes.get((i.nodes.0 + j) as usize) {
                        if i.nodes.0 + j < i.nodes.1 {
                            keys.push(n as u64 * NODE_BYTES / SECTOR);
                        }
                    }
                }
                self.sectors[0] += distinct(&mut keys);
                self.window.extend(keys.iter().map(|k| k | SPACE_NODES));
            }
            for m in 0..mt {
                keys.clear();
                let mut tri_keys = Vec::with_capacity(2 * WARP);
                for (l, i) in lanes.iter().filter_map(|l| it(l).map(|i| (l, i))) {
                    if i.tris.0 + m >= i.tris.1 {
                        continue;
                    }
                    keys.push((i.first + m) as u64 * REF_BYTES / SECTOR);
                    let id = l.tris[(i.tris.0 + m) as usize];
                    if id & MAILBOXED == 0 {
                        let b = id as u64 * TRI_BYTES;
                        tri_keys.push(b / SECTOR);
                        tri_keys.push((b + TRI_BYTES - 1) / SECTOR);
                    }
                }
                self.sectors[1] += distinct(&mut keys);
                self.sectors[2] += distinct(&mut tri_keys);
                self.window.extend(keys.iter().map(|k| k | SPACE_REFS));
                self.window.extend(tri_keys.iter().map(|k| k | SPACE_TRIS));
            }
        }
        for k in 0..3 {
            self.totals[k] += max_tot[k];
            self.lockstep[k] += lock[k];
        }
        self.lock_iters += max_iters as u64;
        self.warp_cost.push(lock[2]);
        if self.warps.is_multiple_of(RESIDENT_WARPS) {
            self.close_window();
        }
    }
    /// Ends the current resident window (see [`RESIDENT_WARPS`]).
    fn close_window(&mut self) {
        if self.window.is_empty() {
            return;
        }
        self.window_requests += self.window.len() as u64;
        self.window_distinct += distinct(&mut self.window);
        self.window.clear();
    }
    /// List scheduling of the warps, in order, on `slots` warp slots (each warp takes the first
    /// slot to come free and runs for its lockstep cost): the finishing time over the ideal
    /// `Σ cost / slots`. 1 means a perfectly balanced dispatch; a long warp near the end of the
    /// dispatch, or one costing many times the mean, raises it.
    fn tail_factor(&self, slots: usize) -> f64 {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let total: f64 = self.warp_cost.iter().sum();
        if total <= 0.0 {
            return 1.0;
        }
        // Costs are multiples of 5 (K_T = 15, K_I = 20), so integer keys are exact.
        let mut heap: BinaryHeap<Reverse<u64>> = (0..slots).map(|_| Reverse(0)).collect();
        let mut end = 0u64;
        for &c in &self.warp_cost {
            let Reverse(t) = heap.pop().unwrap_or(Reverse(0));
            let f = t + c.round() as u64;
            end = end.max(f);
            heap.push(Reverse(f));
        }
        end as f64 / (total / slots as f64)
    }
    /// Warp sector requests per distinct sector within a resident window: how many warps
    /// running at the same time share each sector (1 = no sharing).
    fn sharing(&self) -> f64 {
        self.window_requests as f64 / self.window_distinct.max(1) as f64
    }
    /// Efficiency of work kind `k` (0 steps, 1 triangle tests, 2 SAH cost) under the totals
    /// and lockstep models.
    fn efficiency(&self, k: usize) -> (f64, f64) {
        let f = |d: f64| {
            if d > 0.0 {
                self.sum[k] / (WARP as f64 * d)
            } else {
                1.0
            }
        };
        (f(self.totals[k]), f(self.lockstep[k]))
    }
    /// Memory sectors per ray: nodes, references, triangles, all.
    fn sectors_per_ray(&self) -> [f64; 4] {
        let r = self.rays.max(1) as f64;
        let [a, b, c] = self.sectors.map(|x| x as f64 / r);
        [a, b, c, a + b + c]
    }
}

/// Traces `rays` in `order`, warp by warp; `keep` receives every ray's record.
fn run_warps(
    tree: &KdTree,
    tris: &[TriVerts],
    rays: &[Ray],
    order: &[u32],
    any_hit: bool,
    mut keep: impl FnMut(usize, RayRecord),
) -> WarpStats {
    let p = KdParams::default();
    let (kt, ki) = (p.traversal_cost as f64, p.intersection_cost as f64);
    let mut stats = WarpStats::default();
    let mut rec = Recorder::default();
    let mut lanes: Vec<Lane> = vec![Lane::default(); WARP];
    for chunk in order.chunks(WARP) {
        for (lane, &i) in chunk.iter().enumerate() {
            let hit = rec.trace(tree, tris, &rays[i as usize], any_hit);
            std::mem::swap(&mut lanes[lane], &mut rec.lane);
            keep(
                i as usize,
                RayRecord {
                    counts: rec.counts,
                    mailbox_skips: rec.mailbox_skips,
                    hit,
                },
            );
        }
        stats.add_warp(&lanes[..chunk.len()], kt, ki);
    }
    stats.close_window();
    stats
}

/// Rays per block of the `costly-1st` order: one 16×16 tile of primary rays.
const BLOCK: usize = 256;

/// Dispatch order by blocks of [`BLOCK`] consecutive rays, the blocks sorted by decreasing
/// total work (SAH-weighted, from `records`), rays inside a block in dispatch order: the
/// longest-first schedule that keeps every warp's rays (and so its coherence) as they are.
fn costly_blocks_first(records: &[RayRecord]) -> Vec<u32> {
    let mut blocks: Vec<(f64, usize)> = records
        .chunks(BLOCK)
        .enumerate()
        .map(|(b, c)| (c.iter().map(|r| metric(r, 12)).sum(), b))
        .collect();
    blocks.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    blocks
        .iter()
        .flat_map(|&(_, b)| (b * BLOCK..((b + 1) * BLOCK).min(records.len())).map(|i| i as u32))
        .collect()
}

/// A deterministic shuffle (Fisher–Yates over a 64-bit LCG).
fn shuffled(n: usize, seed: u64) -> Vec<u32> {
    let mut v: Vec<u32> = (0..n as u32).collect();
    let mut s = seed;
    for i in (1..n).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let j = ((s >> 33) % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
    v
}

/// The per-ray metrics reported, by name.
const METRICS: [&str; 13] = [
    "walks",
    "inner_steps",
    "split_steps",
    "in_plane_steps",
    "origin_on_plane_steps",
    "leaves_visited",
    "leaves_nonempty",
    "tris_tested",
    "mailbox_skips",
    "pushes",
    "max_stack",
    "overflow_restarts",
    "sah_cost",
];

fn metric(r: &RayRecord, m: usize) -> f64 {
    let c = &r.counts;
    let p = KdParams::default();
    match m {
        0 => c.walks as f64,
        1 => c.inner_steps as f64,
        2 => c.split_steps as f64,
        3 => c.in_plane_steps as f64,
        4 => c.origin_on_plane_steps as f64,
        5 => c.leaves_visited as f64,
        6 => c.leaves_nonempty as f64,
        7 => c.tris_tested as f64,
        8 => r.mailbox_skips as f64,
        9 => c.pushes as f64,
        10 => c.max_stack as f64,
        11 => c.overflow_restarts as f64,
        _ => {
            p.traversal_cost as f64 * c.inner_steps as f64
                + p.intersection_cost as f64 * c.tris_tested as f64
        }
    }
}

/// Mean, p50, p99, p99.9 and max of `v` (sorted in place).
fn summary(v: &mut [f64]) -> [f64; 5] {
    if v.is_empty() {
        return [0.0; 5];
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    [mean, q(0.5), q(0.99), q(0.999), v[v.len() - 1]]
}

fn main() {
    if let Err(e) = run() {
        eprintln!("profile_traversal: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let a = parse()?;
    let mut csv = String::from("scene,kind,rays,metric,mean,p50,p99,p999,max\n");
    let mut eff_csv = String::from(
        "scene,kind,order,rays,warps,eff_totals_steps,eff_totals_tris,eff_totals_cost,eff_lockstep_steps,eff_lockstep_tris,eff_lockstep_cost,iterations_per_ray,iterations_per_warp,warp_cost_mean,warp_cost_p99,warp_cost_max,sectors_nodes,sectors_refs,sectors_tris,sectors_per_ray,sector_sharing,tail_factor\n",
    );
    let mut table = Vec::new();
    for name in &a.names {
        let obj = a.scenes.join(name).join(format!("{name}.obj"));
        let loaded = candela_io::load_obj(&obj).map_err(|e| format!("{}: {e}", obj.display()))?;
        let scene = PreparedScene::new(&loaded.scene, &a.params).map_err(|e| e.to_string())?;
        let (tree, tris) = (&scene.tree, &scene.tris[..]);
        println!(
            "== {name}: {} triangles, {} nodes, depth {} (bound {}), {}x{}",
            scene.triangle_count(),
            tree.nodes.len(),
            tree.stats.depth,
            tree.depth_bound,
            a.width,
            a.height
        );
        camera_checks(&scene, a.width, a.height);
        let pixels = ray_sets::primary_pixels(a.width, a.height);
        let primary = ray_sets::primary_rays(&scene, a.width, a.height);
        let hits: Vec<Hit> = primary.iter().map(|r| tree.intersect(tris, r)).collect();
        let sec = ray_sets::secondary_rays(&scene, &primary, &hits);
        let kinds: [(&str, &[Ray], bool); 4] = [
            ("primary", &primary, false),
            ("bounce", &sec.bounce, false),
            ("shadow", &sec.shadow, false),
            ("shadow-any", &sec.shadow, true),
        ];
        for (kind, rays, any_hit) in kinds {
            if rays.is_empty() {
                continue;
            }
            let n = rays.len();
            let mut records: Vec<Option<RayRecord>> = vec![None; n];
            let dispatch: Vec<u32> = (0..n as u32).collect();
            let ws = run_warps(tree, tris, rays, &dispatch, any_hit, |i, r| {
                records[i] = Some(r)
            });
            let records: Vec<RayRecord> = records.into_iter().flatten().collect();
            if let Some(dir) = &a.per_ray {
                write_per_ray(dir, name, kind, &records)?;
            }
            for (i, (r, ray)) in records.iter().zip(rays).enumerate() {
                let same = if any_hit {
                    r.hit.is_hit() == tree.occluded(tris, ray)
                } else {
                    r.hit == tree.intersect(tris, ray)
                };
                if !same {
                    return Err(format!(
                        "{name} {kind} ray {i}: the counted walk's hit differs"
                    ));
                }
            }
            let wr = run_warps(tree, tris, rays, &shuffled(n, 0x5eed), any_hit, |_, _| {});
            let costly = costly_blocks_first(&records);
            let wc = run_warps(tree, tris, rays, &costly, any_hit, |_, _| {});
            println!(
                "-- {name} {kind}: {n} rays ({})",
                if any_hit { "any hit" } else { "closest hit" }
            );
            println!(
                "   {:<22} {:>9} {:>7} {:>7} {:>8} {:>8}",
                "count", "mean", "p50", "p99", "p99.9", "max"
            );
            let mut sums = [0.0; METRICS.len()];
            for (m, mname) in METRICS.iter().enumerate() {
                let mut v: Vec<f64> = records.iter().map(|r| metric(r, m)).collect();
                let s = summary(&mut v);
                sums[m] = s[0];
                println!(
                    "   {mname:<22} {:>9.2} {:>7.0} {:>7.0} {:>8.0} {:>8.0}",
                    s[0], s[1], s[2], s[3], s[4]
                );
                let _ = writeln!(
                    csv,
                    "{name},{kind},{n},{mname},{:.4},{},{},{},{}",
                    s[0], s[1], s[2], s[3], s[4]
                );
            }
            let frac = |f: &dyn Fn(&RayRecord) -> bool| {
                records.iter().filter(|r| f(r)).count() as f64 / n as f64 * 100.0
            };
            println!(
                "   rays with side-mask restarts {:.3} %, in-plane steps {:.3} %, origin-on-plane steps {:.3} %, overflow restarts {:.3} %, stack deeper than the depth bound ({}) {:.3} %",
                frac(&|r| r.counts.walks > 1),
                frac(&|r| r.counts.in_plane_steps > 0),
                frac(&|r| r.counts.origin_on_plane_steps > 0),
                frac(&|r| r.counts.overflow_restarts > 0),
                tree.depth_bound,
                frac(&|r| r.counts.max_stack > tree.depth_bound),
            );
            println!(
                "   {:<10} {:<6} {:>14} {:>14} {:>14}   warp cost: {:>8} {:>8} {:>9} {:>8}",
                "order",
                "model",
                "inner steps",
                "tri tests",
                "SAH cost",
                "mean",
                "p99",
                "max",
                "max/mean"
            );
            let mut effs = Vec::new();
            for (order, w) in [("dispatch", &ws), ("shuffled", &wr), ("costly-1st", &wc)] {
                let e: Vec<(f64, f64)> = (0..3).map(|k| w.efficiency(k)).collect();
                let mut wc = w.warp_cost.clone();
                let s = summary(&mut wc);
                let sec = w.sectors_per_ray();
                println!(
                    "   {order:<10} {:<6} {:>13.1}% {:>13.1}% {:>13.1}%   {:>19.0} {:>8.0} {:>9.0} {:>8.1}",
                    "totals",
                    100.0 * e[0].0,
                    100.0 * e[1].0,
                    100.0 * e[2].0,
                    s[0],
                    s[2],
                    s[4],
                    s[4] / s[0].max(1e-9)
                );
                println!(
                    "   {:<10} {:<6} {:>13.1}% {:>13.1}% {:>13.1}%   outer iterations: {:.1} per ray, {:.1} per warp",
                    "",
                    "lockstep",
                    100.0 * e[0].1,
                    100.0 * e[1].1,
                    100.0 * e[2].1,
                    w.sum_iters as f64 / n as f64,
                    w.lock_iters as f64 / w.warps as f64
                );
                println!(
                    "   {:<17} 32-byte sectors per ray: {:.2} nodes + {:.2} references + {:.2} triangles = {:.2}; each requested by {:.1} of {RESIDENT_WARPS} resident warps",
                    "", sec[0], sec[1], sec[2], sec[3], w.sharing()
                );
                let tail = w.tail_factor(RESIDENT_WARPS as usize);
                println!(
                    "   {:<17} dispatch on {RESIDENT_WARPS} warp slots: finishes at {tail:.2}x the balanced time",
                    ""
                );
                let _ = writeln!(
                    eff_csv,
                    "{name},{kind},{order},{n},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.3},{:.3},{:.2},{:.2},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    w.warps,
                    e[0].0,
                    e[1].0,
                    e[2].0,
                    e[0].1,
                    e[1].1,
                    e[2].1,
                    w.sum_iters as f64 / n as f64,
                    w.lock_iters as f64 / w.warps as f64,
                    s[0],
                    s[2],
                    s[4],
                    sec[0],
                    sec[1],
                    sec[2],
                    sec[3],
                    w.sharing(),
                    tail
                );
                effs.push((e, s[0], sec[3], tail));
            }
            // Share of the lockstep cost in the costliest 1 % of warps (dispatch order).
            let mut wc = ws.warp_cost.clone();
            wc.sort_by(|x, y| y.total_cmp(x));
            let total: f64 = wc.iter().sum();
            let top: f64 = wc.iter().take(wc.len().div_ceil(100)).sum();
            println!(
                "   costliest 1 % of warps hold {:.1} % of the lockstep cost",
                100.0 * top / total.max(1e-9)
            );
            table.push((name.clone(), kind, sums, effs));
            if kind == "primary" {
                primary_report(&a, name, &scene, &pixels, rays, &records)?;
            }
        }
    }
    std::fs::write(&a.csv, &csv).map_err(|e| format!("{}: {e}", a.csv.display()))?;
    let eff_path = a.csv.with_extension("warps.csv");
    std::fs::write(&eff_path, &eff_csv).map_err(|e| format!("{}: {e}", eff_path.display()))?;
    println!("== summary: means per ray; lockstep SIMT efficiency and mean warp cost (K_T·steps + K_I·tests per warp), dispatch order / shuffled; memory sectors per ray (dispatch); dispatch tail on 4096 warp slots, dispatch order / costly-1st");
    println!(
        "{:<15} {:<10} {:>6} {:>6} {:>6} {:>6} {:>6} {:>7} {:>13} {:>13} {:>13} {:>8} {:>11}",
        "scene",
        "kind",
        "steps",
        "leaves",
        "nonemp",
        "tris",
        "mailbx",
        "SAHcost",
        "eff steps",
        "eff tris",
        "warp cost",
        "sectors",
        "tail"
    );
    for (name, kind, s, e) in &table {
        println!(
            "{name:<15} {kind:<10} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>6.2} {:>7.0} {:>5.1}%/{:>5.1}% {:>5.1}%/{:>5.1}% {:>6.0}/{:>6.0} {:>8.1} {:>5.2}/{:>4.2}",
            s[1],
            s[5],
            s[6],
            s[7],
            s[8],
            s[12],
            100.0 * e[0].0[0].1,
            100.0 * e[1].0[0].1,
            100.0 * e[0].0[1].1,
            100.0 * e[1].0[1].1,
            e[0].1,
            e[1].1,
            e[0].2,
            e[0].3,
            e[2].3
        );
    }
    println!("csv: {} and {}", a.csv.display(), eff_path.display());
    Ok(())
}

/// Writes `DIR/SCENE-KIND.rays.csv`: one row per ray in dispatch order.
fn write_per_ray(
    dir: &std::path::Path,
    name: &str,
    kind: &str,
    records: &[RayRecord],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = String::from("ray,walks,inner_steps,leaves_visited,leaves_nonempty,tris_tested,mailbox_skips,pushes,max_stack,overflow_restarts,t,triangle\n");
    for (i, r) in records.iter().enumerate() {
        let c = &r.counts;
        let (t, tri) = if r.hit.is_hit() {
            (r.hit.t.to_string(), r.hit.triangle.to_string())
        } else {
            (String::new(), String::new())
        };
        let _ = writeln!(
            out,
            "{i},{},{},{},{},{},{},{},{},{},{t},{tri}",
            c.walks,
            c.inner_steps,
            c.leaves_visited,
            c.leaves_nonempty,
            c.tris_tested,
            r.mailbox_skips,
            c.pushes,
            c.max_stack,
            c.overflow_restarts
        );
    }
    let p = dir.join(format!("{name}-{kind}.rays.csv"));
    std::fs::write(&p, out).map_err(|e| format!("{}: {e}", p.display()))
}

/// Whether the eye lies on split planes, and how many primary directions have zero components.
fn camera_checks(scene: &PreparedScene, w: u32, h: u32) {
    let eye = scene.camera.eye;
    let on_eye = scene
        .tree
        .nodes
        .iter()
        .filter(|n| !n.is_leaf() && n.split() == eye[n.axis() as usize])
        .count();
    let rays = ray_sets::primary_rays(scene, w, h);
    let zero = rays.iter().filter(|r| r.dir.contains(&0.0)).count();
    println!(
        "   eye ({}, {}, {}): {on_eye} split planes through it; primary rays with a zero direction component: {zero}",
        eye.x, eye.y, eye.z
    );
}

/// Where primary rays end (hit distance bins with their mean work), the costliest rays, and
/// optionally the per-pixel work maps.
fn primary_report(
    a: &Args,
    name: &str,
    scene: &PreparedScene,
    pixels: &[[u32; 2]],
    rays: &[Ray],
    records: &[RayRecord],
) -> Result<(), String> {
    let diag = scene.tree.bounds.diagonal();
    println!(
        "   hit distance t (in units of the scene diagonal {diag:.0}) and the work of those rays:"
    );
    println!(
        "   {:<16} {:>7} {:>8} {:>8} {:>8} {:>8}",
        "t / diagonal", "rays %", "steps", "leaves", "tris", "SAHcost"
    );
    let edges = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, f64::INFINITY];
    let n = records.len() as f64;
    for b in 0..edges.len() {
        let sel: Vec<&RayRecord> = records
            .iter()
            .filter(|r| {
                if b == edges.len() - 1 {
                    return !r.hit.is_hit();
                }
                r.hit.is_hit() && {
                    let t = r.hit.t as f64 / diag as f64;
                    t >= edges[b] && t < edges[b + 1]
                }
            })
            .collect();
        if sel.is_empty() {
            continue;
        }
        let mean = |m: usize| sel.iter().map(|r| metric(r, m)).sum::<f64>() / sel.len() as f64;
        let label = if b == edges.len() - 1 {
            "miss".to_string()
        } else {
            format!("[{}, {})", edges[b], edges[b + 1])
        };
        println!(
            "   {label:<16} {:>7.2} {:>8.1} {:>8.1} {:>8.1} {:>8.0}",
            100.0 * sel.len() as f64 / n,
            mean(1),
            mean(5),
            mean(7),
            mean(12)
        );
    }
    let mut idx: Vec<usize> = (0..records.len()).collect();
    idx.sort_by(|&x, &y| metric(&records[y], 12).total_cmp(&metric(&records[x], 12)));
    println!("   costliest primary rays:");
    println!(
        "   {:>10} {:>28} {:>9} {:>8} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "pixel", "direction", "t", "tri", "steps", "leaves", "tris", "walks", "stack"
    );
    for &i in idx.iter().take(a.top) {
        let (r, c) = (&records[i], &records[i].counts);
        let d = rays[i].dir;
        println!(
            "   {:>10} {:>28} {:>9.1} {:>8} {:>6} {:>6} {:>6} {:>6} {:>6}",
            format!("{},{}", pixels[i][0], pixels[i][1]),
            format!("({:.4}, {:.4}, {:.4})", d[0], d[1], d[2]),
            r.hit.t,
            if r.hit.is_hit() {
                r.hit.triangle.to_string()
            } else {
                "miss".into()
            },
            c.inner_steps,
            c.leaves_visited,
            c.tris_tested,
            c.walks,
            c.max_stack
        );
    }
    if let Some(dir) = &a.images {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let (w, h) = (a.width as usize, a.height as usize);
        let mut raw = vec![[0.0f32; 3]; w * h];
        let mut cost = vec![0.0f64; w * h];
        for (i, r) in records.iter().enumerate() {
            let [x, y] = pixels[i];
            let p = y as usize * w + x as usize;
            raw[p] = [
                r.counts.inner_steps as f32,
                r.counts.tris_tested as f32,
                r.counts.leaves_visited as f32,
            ];
            cost[p] = metric(r, 12);
        }
        let mut sorted = cost.clone();
        let white = summary(&mut sorted)[3].max(1.0);
        let png: Vec<[f32; 3]> = cost
            .iter()
            .map(|&c| {
                let v = (c / white).min(1.0) as f32;
                [v, v, v]
            })
            .collect();
        for (file, img) in [
            (format!("{name}-primary-work.exr"), &raw),
            (format!("{name}-primary-work.png"), &png),
        ] {
            let p = dir.join(file);
            candela_io::write_image(&p, a.width, a.height, img).map_err(|e| e.to_string())?;
            println!("   wrote {}", p.display());
        }
    }
    Ok(())
}
