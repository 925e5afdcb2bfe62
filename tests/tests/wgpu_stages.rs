//! Each GPU stage, run on the same input as the CPU's per-path stage function (the CPU backend's
//! stages are loops over exactly these functions), gives the CPU's output:
//!
//! | stage | compared | tolerance |
//! |---|---|---|
//! | generate | paths (keys, slots, ids, pixels, flags) | exact |
//! | generate | ray origins and directions | 1e-6 absolute (unit directions; `sin`/`cos`/`sqrt` may round differently) |
//! | traverse+intersect | hits of the GPU's rays | exact |
//! | shadow | masks | ≤ 0.5 % of lanes (a shadow ray grazing an edge may flip on a rounding difference) |
//! | shade | radiance | 1e-4 relative (+1e-6 absolute) on ≥ 99.5 % of lanes |
//! | materials | survivors, rays, throughput | same survivors on ≥ 99 % (roulette and lobe choices may flip), then rays 1e-5 and throughput 1e-4 relative |
//! | save | film sums and tile `max_diff` | 1e-6 relative (the sums add the same numbers in the same order) |

mod wgpu_common;

use std::collections::HashMap;

use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::device::Device;
use candela_core::driver::{frame_params, RenderSettings};
use candela_core::integrator::{self, PathState};
use candela_core::tiles::{TileGrid, TileSize};
use candela_wgpu::LaneData;
use wgpu_common::{builtin, device};

fn close(a: f32, b: f32, rel: f32, abs: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

#[test]
fn every_stage_matches_the_cpu_stage() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    let settings = RenderSettings {
        width: 96,
        height: 72,
        tile_size: TileSize::Sixteen,
        seed: 5,
        ..RenderSettings::default()
    };
    let grid = TileGrid::new(settings.width, settings.height, settings.tile_size);
    let mut frame = frame_params(&scene, &settings, &grid);
    frame.rays_per_pixel = 2;
    let camera = scene.camera.frame(grid.width, grid.height);
    let tiles: Vec<TileRecord> = (0..grid.tile_count())
        .map(|i| TileRecord {
            index: i,
            counter: 4,
            max_diff: f32::INFINITY,
            samples: 2,
        })
        .collect();
    gpu.begin_frame(&frame, &camera, grid.slot_count()).unwrap();
    gpu.begin_pass(&frame, &tiles).unwrap();

    // Stage 1.
    gpu.generate_rays().unwrap();
    let g = gpu.read_lanes().unwrap();
    let t2 = frame.tile_edge * frame.tile_edge;
    let total = tiles.len() as u32 * 2 * t2;
    let cpu: Vec<_> = (0..total)
        .filter_map(|id| integrator::generate(&frame, &camera, &tiles, id))
        .collect();
    assert_eq!(g.paths.len(), cpu.len(), "generate: lane count");
    let mut exact_rays = 0;
    for (i, ((cp, cr), (gp, gr))) in cpu.iter().zip(g.paths.iter().zip(&g.rays)).enumerate() {
        let mut gp2 = *gp;
        gp2.time = cp.time;
        assert_eq!(&gp2, cp, "generate: path {i}");
        exact_rays += (cr == gr) as usize;
        for k in 0..3 {
            assert!(
                (cr.origin[k] - gr.origin[k]).abs() <= 1e-6,
                "generate: ray {i}"
            );
            assert!(
                (cr.dir[k] - gr.dir[k]).abs() <= 1e-6,
                "generate: ray {i}: {cr:?} {gr:?}"
            );
        }
    }
    eprintln!(
        "generate: {} lanes, {exact_rays} rays bit-identical",
        cpu.len()
    );

    // Stages 2+3.
    gpu.traverse_intersect().unwrap();
    let g = gpu.read_lanes().unwrap();
    for (i, (r, h)) in g.rays.iter().zip(&g.hits).enumerate() {
        assert_eq!(
            *h,
            scene.tree.intersect(&scene.tris, r),
            "traverse_intersect: lane {i}"
        );
    }

    // Stage 4.
    gpu.shadow().unwrap();
    let g = gpu.read_lanes().unwrap();
    let n = g.paths.len();
    let mut mask_diff = 0;
    for i in 0..n {
        let (m, _) = integrator::shadow(&scene, &frame, &g.paths[i], &g.rays[i], &g.hits[i], |r| {
            scene.tree.occluded(&scene.tris, r)
        });
        mask_diff += (m != g.masks[i]) as usize;
    }
    eprintln!("shadow: {mask_diff} of {n} masks differ");
    assert!(
        mask_diff * 200 <= n,
        "shadow: {mask_diff} of {n} masks differ"
    );

    // Stage 5 (CPU on the GPU's masks).
    let before = g.clone();
    gpu.shade().unwrap();
    let g = gpu.read_lanes().unwrap();
    let mut shade_diff = 0;
    for i in 0..n {
        let mut p = before.paths[i];
        integrator::shade(
            &scene,
            &frame,
            &mut p,
            &before.rays[i],
            &before.hits[i],
            before.masks[i],
            None,
        );
        let ok = (0..3).all(|k| close(p.radiance[k], g.paths[i].radiance[k], 1e-4, 1e-6));
        shade_diff += !ok as usize;
    }
    eprintln!("shade: {shade_diff} of {n} radiances differ");
    assert!(
        shade_diff * 200 <= n,
        "shade: {shade_diff} of {n} radiances differ"
    );

    // Stage 6 (CPU on the GPU's shaded lanes), compared by path id after compaction.
    let shaded = g.clone();
    gpu.materials().unwrap();
    let g = gpu.read_lanes().unwrap();
    let mut cpu_alive: HashMap<u32, (PathState, candela_core::geometry::Ray)> = HashMap::new();
    for i in 0..n {
        let mut p = shaded.paths[i];
        let mut r = shaded.rays[i];
        if integrator::materials(&scene, &frame, &mut p, &mut r, &shaded.hits[i]) {
            cpu_alive.insert(p.id, (p, r));
        }
    }
    let mut mat_diff = 0;
    let mut last_id = None;
    for (p, r) in g.paths.iter().zip(&g.rays) {
        // Compaction keeps slot order.
        assert!(
            last_id < Some(p.id),
            "materials: compaction reordered lanes"
        );
        last_id = Some(p.id);
        match cpu_alive.get(&p.id) {
            Some((cp, cr)) => {
                let ok = (0..3).all(|k| {
                    close(cp.throughput[k], p.throughput[k], 1e-4, 1e-7)
                        && close(cr.origin[k], r.origin[k], 1e-5, 1e-6)
                        && close(cr.dir[k], r.dir[k], 1e-5, 1e-6)
                }) && cp.bounce == p.bounce
                    && cp.flags == p.flags;
                mat_diff += !ok as usize;
            }
            None => mat_diff += 1,
        }
    }
    mat_diff += cpu_alive.len().saturating_sub(g.paths.len());
    eprintln!(
        "materials: {} survivors on the GPU, {} on the CPU, {mat_diff} differ",
        g.paths.len(),
        cpu_alive.len()
    );
    assert!(
        mat_diff * 100 <= n,
        "materials: {mat_diff} of {n} lanes differ"
    );

    // Stage 7 (CPU on the GPU's results).
    gpu.save().unwrap();
    let mut gt = vec![TileRecord::new(0); tiles.len()];
    gpu.read_tiles(&mut gt).unwrap();
    let mut gfilm = vec![FilmPixel::default(); grid.slot_count()];
    gpu.read_film(&mut gfilm).unwrap();
    let results = gpu.read_results(total as usize).unwrap();
    for (k, t) in tiles.iter().enumerate() {
        let start = (t.index * t2) as usize;
        let mut film = vec![FilmPixel::default(); t2 as usize];
        let (ct, _) =
            integrator::save_tile(&frame, k as u32, t, &mut film, |id| results[id as usize]);
        assert_eq!(
            (ct.index, ct.counter, ct.samples),
            (gt[k].index, gt[k].counter, gt[k].samples)
        );
        assert!(
            close(ct.max_diff, gt[k].max_diff, 1e-6, 0.0) || ct.max_diff == gt[k].max_diff,
            "save: tile {k} max_diff {} vs {}",
            ct.max_diff,
            gt[k].max_diff
        );
        for (m, (c, g)) in film
            .iter()
            .zip(&gfilm[start..start + t2 as usize])
            .enumerate()
        {
            // rgb and w (the cache noise, 0 in pt mode).
            for c4 in 0..4 {
                assert!(
                    close(c.odd[c4], g.odd[c4], 1e-6, 0.0),
                    "save: tile {k} pixel {m}"
                );
                assert!(
                    close(c.even[c4], g.even[c4], 1e-6, 0.0),
                    "save: tile {k} pixel {m}"
                );
            }
        }
    }
    eprintln!("save: {} tiles agree", tiles.len());
    let _ = LaneData::default();
}
