//! The seven stages as loops over the live lanes.

use candela_core::accel::{intersect_leaves, traverse_leaves};
use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::device::TraversalMode;
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::{self, CacheUse, FrameParams, MODE_PT};
use candela_core::irradiance::{
    CachePoint, GBufferGrid, GBufferTexel, GatherSample, IrradianceCache, Stratification,
};
use candela_core::scene::{CameraFrame, PreparedScene};
use candela_core::Vec3;

use crate::parallel::{for_chunks, for_chunks2};
use crate::wavefront::{Lane, SplitState, Wavefront};

/// Stage 1: one camera ray per (tile, sample, pixel) slot. Returns the rays made.
pub fn generate(
    threads: usize,
    frame: &FrameParams,
    cam: &CameraFrame,
    tiles: &[TileRecord],
    wave: &mut Wavefront,
) -> u64 {
    let t2 = frame.tile_edge * frame.tile_edge;
    let total = tiles.len() * (frame.rays_per_pixel.max(1) * t2) as usize;
    wave.results.clear();
    wave.results.resize(total, [0.0; 4]);
    let mut slots: Vec<Option<Lane>> = vec![None; total];
    for_chunks(threads, &mut slots, |off, chunk| {
        for (i, s) in chunk.iter_mut().enumerate() {
            *s = integrator::generate(frame, cam, tiles, (off + i) as u32)
                .map(|(path, ray)| Lane::new(path, ray));
        }
        0
    });
    wave.lanes.clear();
    wave.lanes.extend(slots.into_iter().flatten());
    wave.split_fresh = true;
    wave.lanes.len() as u64
}

/// Stages 2+3 merged: stack traversal to the closest hit.
pub fn traverse_intersect(threads: usize, scene: &PreparedScene, wave: &mut Wavefront) {
    for_chunks(threads, &mut wave.lanes, |_, chunk| {
        for l in chunk {
            l.hit = scene.tree.intersect(&scene.tris, &l.ray);
        }
        0
    });
}

/// Stage 2 (split): collect each unresolved ray's next non-empty leaves.
pub fn traverse(threads: usize, scene: &PreparedScene, wave: &mut Wavefront) {
    if wave.split_fresh || wave.split.len() != wave.lanes.len() {
        wave.split.clear();
        wave.split
            .extend(wave.lanes.iter().map(|l| SplitState::new(&l.ray)));
        wave.split_fresh = false;
    }
    let lanes = &wave.lanes;
    for_chunks(threads, &mut wave.split, |off, chunk| {
        for (i, st) in chunk.iter_mut().enumerate() {
            if !st.resolved {
                traverse_leaves(
                    &scene.tree,
                    &lanes[off + i].ray,
                    &mut st.trace,
                    &mut st.leaves,
                );
            }
        }
        0
    });
}

/// Stage 3 (split): test the collected leaves; returns the rays still unresolved (they go back to
/// traversal, restarting past the last tested leaf).
pub fn intersect(threads: usize, scene: &PreparedScene, wave: &mut Wavefront) -> u32 {
    let split = &mut wave.split;
    for_chunks2(threads, &mut wave.lanes, split, |l, st| {
        if st.resolved {
            return 0;
        }
        if intersect_leaves(&scene.tree, &scene.tris, &l.ray, &mut st.trace, &st.leaves) {
            st.resolved = true;
            l.hit = st.trace.hit();
            0
        } else {
            1
        }
    }) as u32
}

/// What [`bounce`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BounceCounts {
    /// Shadow rays traced plus continuation rays made.
    pub rays: u64,
    /// Irradiance-cache lookups that hit.
    pub cache_hits: u64,
    /// Irradiance-cache lookups that missed.
    pub cache_misses: u64,
}

/// Stages 4–6 of one bounce (after the traversal), lane by lane: each lane's vertex
/// ([`integrator::path_vertex`]) is built once and shared by its shadow, shade and materials
/// steps (the separate stages [`shadow`], [`shade`], [`materials`] each rebuild it), and the
/// lane stays in cache through all three. Per lane these are the functions the separate stages
/// call, in the same order, so the results are the same bit for bit. Ends with the compaction
/// of [`materials`]. (Traversal stays a pass of its own: consecutive rays share tree nodes.)
pub fn bounce(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    cache: Option<&IrradianceCache>,
    wave: &mut Wavefront,
) -> BounceCounts {
    use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
    let (hits, misses) = (AtomicU64::new(0), AtomicU64::new(0));
    let rays = for_chunks(threads, &mut wave.lanes, |_, chunk| {
        let (mut rays, mut h, mut m) = (0u64, 0u64, 0u64);
        for l in chunk {
            let v = integrator::path_vertex(scene, &l.path, &l.ray, &l.hit);
            let (mask, n) = integrator::shadow_at(scene, frame, &l.path, v.as_ref(), |r| {
                scene.tree.occluded(&scene.tris, r)
            });
            l.shadow_mask = mask;
            rays += n as u64;
            let used = integrator::shade_at(
                scene,
                frame,
                &mut l.path,
                &l.ray,
                &l.hit,
                v.as_ref(),
                mask,
                cache,
            );
            match used {
                CacheUse::Hit => h += 1,
                CacheUse::Miss => m += 1,
                CacheUse::None => {}
            }
            if integrator::materials_at(scene, frame, &mut l.path, &mut l.ray, &l.hit, v.as_ref()) {
                rays += 1;
            }
        }
        hits.fetch_add(h, Relaxed);
        misses.fetch_add(m, Relaxed);
        rays
    });
    wave.compact();
    BounceCounts {
        rays,
        cache_hits: hits.into_inner(),
        cache_misses: misses.into_inner(),
    }
}

/// Stage 4: shadow rays. Returns the shadow rays traced.
pub fn shadow(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    wave: &mut Wavefront,
) -> u64 {
    for_chunks(threads, &mut wave.lanes, |_, chunk| {
        let mut traced = 0u64;
        for l in chunk {
            let (mask, n) = integrator::shadow(scene, frame, &l.path, &l.ray, &l.hit, |r| {
                scene.tree.occluded(&scene.tris, r)
            });
            l.shadow_mask = mask;
            traced += n as u64;
        }
        traced
    })
}

/// Stage 5: emission, direct light and (hybrid mode) cache lookups. Returns the lookups that
/// hit and missed.
pub fn shade(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    cache: Option<&IrradianceCache>,
    wave: &mut Wavefront,
) -> (u64, u64) {
    // Hits in the low 32 bits, misses in the high ones.
    let packed = for_chunks(threads, &mut wave.lanes, |_, chunk| {
        let mut counts = 0u64;
        for l in chunk {
            match integrator::shade(
                scene,
                frame,
                &mut l.path,
                &l.ray,
                &l.hit,
                l.shadow_mask,
                cache,
            ) {
                CacheUse::Hit => counts += 1,
                CacheUse::Miss => counts += 1 << 32,
                CacheUse::None => {}
            }
        }
        counts
    });
    (packed & 0xFFFF_FFFF, packed >> 32)
}

/// Stage 6: continuation rays, roulette, compaction. Returns the continuation rays made.
pub fn materials(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    wave: &mut Wavefront,
) -> u64 {
    let n = for_chunks(threads, &mut wave.lanes, |_, chunk| {
        let mut alive = 0;
        for l in chunk {
            if integrator::materials(scene, frame, &mut l.path, &mut l.ray, &l.hit) {
                alive += 1;
            }
        }
        alive
    });
    wave.compact();
    n
}

/// Stage 7: accumulate each tile's results; measure `max_diff`. Returns non-finite samples.
pub fn save(
    threads: usize,
    frame: &FrameParams,
    tiles: &mut [TileRecord],
    film: &mut [FilmPixel],
    wave: &mut Wavefront,
) -> u64 {
    // Paths still alive at the end of the pass (none, unless the bounce loop was cut) end here.
    for l in wave.lanes.iter_mut() {
        l.path.flags = 0;
    }
    wave.compact();
    let t2 = (frame.tile_edge * frame.tile_edge) as usize;
    let results = &wave.results;
    // Pair each batch tile with its film slice; tiles in a batch are distinct.
    let mut order: Vec<(usize, TileRecord)> = tiles.iter().copied().enumerate().collect();
    order.sort_by_key(|(_, t)| t.index);
    let mut work: Vec<(usize, TileRecord, &mut [FilmPixel])> = Vec::with_capacity(order.len());
    let mut rest = film;
    let mut base = 0usize;
    for (k, t) in order {
        let start = t.index as usize * t2;
        let (_, tail) = rest.split_at_mut(start - base);
        let (mine, tail) = tail.split_at_mut(t2);
        work.push((k, t, mine));
        rest = tail;
        base = start + t2;
    }
    let invalid = for_chunks(threads, &mut work, |_, chunk| {
        let mut invalid = 0u64;
        for (k, t, px) in chunk.iter_mut() {
            let (out, bad) =
                integrator::save_tile(frame, *k as u32, t, px, |id| results[id as usize]);
            *t = out;
            invalid += bad as u64;
        }
        invalid
    });
    for (k, t, _) in work {
        tiles[k] = t;
    }
    invalid
}

/// Closest hits of arbitrary rays.
pub fn trace(
    threads: usize,
    scene: &PreparedScene,
    rays: &[Ray],
    hits: &mut [Hit],
    mode: TraversalMode,
) {
    match mode {
        TraversalMode::Merged => {
            for_chunks(threads, hits, |off, chunk| {
                for (i, h) in chunk.iter_mut().enumerate() {
                    *h = scene.tree.intersect(&scene.tris, &rays[off + i]);
                }
                0
            });
        }
        TraversalMode::Split => {
            // The same rounds the render loop runs: traverse ⇄ intersect until all resolve.
            let mut wave = Wavefront {
                lanes: rays
                    .iter()
                    .map(|r| Lane::new(Default::default(), *r))
                    .collect(),
                split_fresh: true,
                ..Wavefront::default()
            };
            loop {
                traverse(threads, scene, &mut wave);
                if intersect(threads, scene, &mut wave) == 0 {
                    break;
                }
            }
            for (h, l) in hits.iter_mut().zip(&wave.lanes) {
                *h = l.hit;
            }
        }
    }
}

/// Hybrid mode: the G-buffer of `grid`, one ray through each texel's block centre.
pub fn gbuffer(
    threads: usize,
    scene: &PreparedScene,
    grid: &GBufferGrid,
    cam: &CameraFrame,
    out: &mut [GBufferTexel],
) {
    let w = grid.width() as usize;
    for_chunks(threads, out, |off, chunk| {
        for (i, t) in chunk.iter_mut().enumerate() {
            let p = off + i;
            *t = integrator::gbuffer_texel(scene, cam, grid, (p % w) as u32, (p / w) as u32);
        }
        0
    });
}

/// The wavefront's lanes for gather rays `base .. base + len` (point-major), point `i` drawing
/// the numbers of index `first_index + i` in its call; lane `k` is result slot `k`.
fn gather_lanes(
    wave: &mut Wavefront,
    seed: u32,
    points: &[CachePoint],
    first_index: u32,
    strat: &Stratification,
    base: usize,
    len: usize,
) {
    let per_point = strat.rays() as usize;
    wave.lanes.clear();
    wave.lanes.extend((0..len).map(|i| {
        let g = base + i;
        let (pi, ri) = (g / per_point, g % per_point);
        let (path, ray) = integrator::generate_gather(
            seed,
            &points[pi],
            first_index + pi as u32,
            strat,
            ri as u32,
            i as u32,
        );
        Lane::new(path, ray)
    }));
}

/// Hybrid mode, first-hit probe: the first-hit distance of every (point, ray) gather ray, the
/// rays [`gather`] starts with (same generation, same traversal) for point `i` at index
/// `first_index + i` of its call, `+∞` for a miss, in `out` (point-major). Returns the rays
/// traced.
pub fn gather_first_hits(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    points: &[CachePoint],
    first_index: u32,
    strat: &Stratification,
    out: &mut [f32],
) -> u64 {
    const BATCH: usize = 1 << 18;
    let mut wave = Wavefront::default();
    for (b, batch) in out.chunks_mut(BATCH).enumerate() {
        let base = b * BATCH;
        gather_lanes(
            &mut wave,
            frame.seed,
            points,
            first_index,
            strat,
            base,
            batch.len(),
        );
        traverse_intersect(threads, scene, &mut wave);
        for l in &wave.lanes {
            batch[l.path.id as usize] = if l.hit.is_hit() {
                l.hit.t
            } else {
                f32::INFINITY
            };
        }
    }
    out.len() as u64
}

/// Hybrid mode: gather paths for every (point, ray), traced with the pt stages in batches of
/// at most `BATCH` paths. Returns the rays traced.
pub fn gather(
    threads: usize,
    scene: &PreparedScene,
    frame: &FrameParams,
    points: &[CachePoint],
    strat: &Stratification,
    out: &mut [GatherSample],
) -> u64 {
    const BATCH: usize = 1 << 18;
    let pt = FrameParams {
        mode: MODE_PT,
        ..*frame
    };
    let mut rays = 0u64;
    let mut wave = Wavefront::default();
    let mut first_t: Vec<f32> = Vec::new();
    for (b, batch) in out.chunks_mut(BATCH).enumerate() {
        let base = b * BATCH;
        wave.results.clear();
        wave.results.resize(batch.len(), [0.0; 4]);
        gather_lanes(&mut wave, frame.seed, points, 0, strat, base, batch.len());
        rays += wave.lanes.len() as u64;
        first_t.clear();
        first_t.resize(batch.len(), f32::INFINITY);
        for depth in 0..pt.max_depth {
            if wave.lanes.is_empty() {
                break;
            }
            traverse_intersect(threads, scene, &mut wave);
            if depth == 0 {
                for l in &wave.lanes {
                    first_t[l.path.id as usize] = if l.hit.is_hit() {
                        l.hit.t
                    } else {
                        f32::INFINITY
                    };
                }
            }
            rays += bounce(threads, scene, &pt, None, &mut wave).rays;
        }
        for l in wave.lanes.iter_mut() {
            l.path.flags = 0;
        }
        wave.compact();
        for (i, s) in batch.iter_mut().enumerate() {
            let l = wave.results[i];
            *s = GatherSample::new(Vec3::new(l[0], l[1], l[2]), first_t[i]);
        }
    }
    rays
}
