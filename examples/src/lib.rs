//! Example programs for Candela (see `src/bin/`), and what they share: the ray sets
//! ([`ray_sets`]) and a best-of-runs timer ([`best_seconds`]).
//!
//! | binary | shows |
//! |---|---|
//! | `embed_minimal` | a host building its own scene from arrays: `candela-core` + `candela-cpu`, no loader |
//! | `render_builtin` | rendering the built-in Cornell box with the Utah teapot, no files needed |
//! | `render_obj` | loading an OBJ+MTL scene and writing an EXR |
//! | `bench_kdtree` | kd-tree build and ray throughput on the shared scenes (benchmark) |
//! | `profile_traversal` | kd-tree traversal work per ray and the SIMT efficiency it implies (analysis) |
//! | `bench_wgpu` | GPU ray-kernel Mrays/s, pt samples/s and time to error (benchmark) |
//! | `bench_cache_lookup` | irradiance-cache lookup cost per structure (benchmark) |
//! | `profile_cache` | where the hybrid mode's cache phase spends its time on the GPU (analysis) |
//! | `bench_cache_host` | the cache phase's host-side steps, serial against threaded (benchmark) |
//! | `lane_census` | live paths after each bounce of a pass, pt against hybrid (analysis) |
//! | `error_map` | where an image's error against a reference comes from (analysis) |
//! | `host_wgpu` | a host that already owns a `wgpu::Device` and `Queue` |
//! | `downsample_exr` | box-downsampling an EXR by an integer factor (a reference at a smaller size) |

pub mod ray_sets;

/// The shortest wall time of `runs` calls of `f` (at least one), in seconds.
pub fn best_seconds(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs.max(1))
        .map(|_| {
            let t = std::time::Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}
