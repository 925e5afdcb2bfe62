// The hybrid mode's kernels (PAPER §5.2, ALGORITHMS §9): the G-buffer
// (integrator::gbuffer_texel), the start and the two ends of the gather paths
// (integrator::generate_gather; the paths in between run through the ordinary pt stages), the
// shade stage with irradiance-cache lookups (integrator::shade with a cache), and a probe that
// answers lookups for the host (tests). Only hybrid renders build these pipelines.

// integrator::cache_stages::GATHER_SEED_SALT.
const GATHER_SEED_SALT: u32 = 0x5BD1E995u;
// integrator::cache_stages::GATHER_STREAM_MIX.
const GATHER_STREAM_MIX: u32 = 0x9E3779B9u;

// ---- G-buffer ----

// integrator::texel_from_hit: the texel of a camera ray's closest hit, if that is a Lambertian
// surface (a place for a cache record).
fn texel_from_hit(ray: Ray, hit: Hit) -> GBufferTexel {
    let miss = GBufferTexel(vec4<f32>(0.0), vec4<f32>(0.0));
    if hit.triangle == NO_HIT {
        return miss;
    }
    let sp = surface(hit.triangle, hit.u, hit.v);
    if load_material(sp.material).kind != KIND_LAMBERT {
        return miss;
    }
    let d = ray.dir;
    let n = select(sp.ns, -sp.ns, dot3(sp.ns, d) > 0.0);
    // Depth along the view axis: the camera looks down -w.
    let depth = fmax(dot3(d * hit.t, -camera.w0.xyz), 0.0);
    let fov_y = 2.0 * atan2(camera.eye0.w, 1.0);
    // irradiance::footprint.
    let fp = 2.0 * depth * tan(0.5 * fov_y) / f32(camera.size.y);
    return GBufferTexel(vec4<f32>(sp.p, 1.0), vec4<f32>(n, fp));
}

// One texel per pixel of the batch: the pinhole ray through the pixel centre at shutter open
// (integrator::gbuffer_ray), traced to its closest hit.
@compute @workgroup_size(WG)
fn gbuffer(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let p = hybrid.base + i;
    let x = p % frame.width;
    let y = p / frame.width;
    let cs = camera_generate(camera, f32(x) + 0.5, f32(y) + 0.5, vec2<f32>(0.5, 0.5), 0.0);
    let ray = Ray(cs.origin, 0.0, cs.dir, f_inf());
    gbuf_out[i] = texel_from_hit(ray, kd_trace(ray, false));
}

// ---- gather ----

// Stratification::stratum: the (j, k) stratum of ray index `ray` (warps cover compact
// block_j × block_k blocks, serpentine inside).
fn strat_stratum(ray: u32) -> vec2<u32> {
    let bj = hybrid.block_j;
    let bk = hybrid.block_k;
    let lanes = bj * bk;
    let g = ray / lanes;
    let l = ray % lanes;
    let blocks_k = hybrid.strat_n / bk;
    let gj = g / blocks_k;
    let gk = g % blocks_k;
    let dj = l / bk;
    let r = l % bk;
    let dk = select(r, bk - 1u - r, dj % 2u == 1u);
    return vec2<u32>(gj * bj + dj, gk * bk + dk);
}

// Stratification::direction: cosine-weighted, jittered inside the ray's stratum (local frame).
fn strat_direction(ray: u32, u1: f32, u2: f32) -> vec3<f32> {
    let jk = strat_stratum(ray);
    let s2 = fmin((f32(jk.x) + u1) / f32(hybrid.strat_m), 1.0);
    let sin_t = sqrt(s2);
    let cos_t = sqrt(fmax(1.0 - s2, 0.0));
    let phi = TAU * (f32(jk.y) + u2) / f32(hybrid.strat_n);
    return vec3<f32>(sin_t * cos(phi), sin_t * sin(phi), cos_t);
}

// integrator::generate_gather for gather ray `base + i` (point-major): lane i, result slot i.
// No path is dead at birth, so no compaction follows.
@compute @workgroup_size(WG)
fn gather_generate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let g = hybrid.base + i;
    let pi = g / hybrid.rays_per_point;
    let ri = g % hybrid.rays_per_point;
    let point = gather_points[pi - hybrid.point_base];
    // integrator::cache_stages::gather_seed, with the point's gather stream (normal.w bits).
    let stream = bitcast<u32>(point.normal.w);
    let key = rng_key(frame.seed ^ GATHER_SEED_SALT ^ (stream * GATHER_STREAM_MIX), pi, ri);
    let n = normalize_or(point.normal.xyz, vec3<f32>(0.0, 0.0, 1.0));
    let dir = to_world(frame_new(n), strat_direction(ri, rng_get(key, 0u, 0u), rng_get(key, 0u, 1u)));
    let origin = offset_ray_origin(point.position.xyz, n);
    paths[i] = PathState(vec3<f32>(1.0), key, vec3<f32>(0.0), pi, 1u, PATH_ALIVE | PATH_GATHER_FIRST | PATH_GATHER,
        fmax(dot3(dir, n), 0.0) * FRAC_1_PI, 1.0, 0.0, i, ri, pi);
    rays[i] = Ray(origin, 0.0, dir, f_inf());
}

// After the first traversal of a gather batch (lanes still in slot order): the first-hit
// distance r_jk of every ray, +inf for a miss.
@compute @workgroup_size(WG)
fn gather_first_hit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    let h = hits[i];
    gather_out[paths[i].id] = vec4<f32>(0.0, 0.0, 0.0, select(f_inf(), h.t, h.triangle != NO_HIT));
}

// After the last bounce (every path has left its radiance in `results`): the batch's
// GatherSamples, radiance and first-hit distance.
@compute @workgroup_size(WG)
fn gather_finish(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    gather_out[i] = vec4<f32>(results[i].xyz, gather_out[i].w);
}

// ---- shading with the cache ----

var<workgroup> wg_cache_hits: atomic<u32>;
var<workgroup> wg_cache_misses: atomic<u32>;

// integrator::shade with a cache, lane i: emission, then at a Lambertian vertex (ρ/π)·E from
// the cache (the path ends there: PATH_CACHED) or, on a miss, path tracing at that vertex; then
// the direct light, at full weight where the cache answered.
fn shade_hybrid_lane(i: u32) {
    var path = paths[i];
    let hit = hits[i];
    if (path.flags & PATH_ALIVE) == 0u || hit.triangle == NO_HIT {
        return;
    }
    let ray = rays[i];
    let v = make_vertex(ray, hit);
    var l = add_emission(path.radiance, path, ray, hit, v);
    if frame.mode == MODE_HYBRID && v.material.kind == KIND_LAMBERT {
        let n = select(v.sp.ns, -v.sp.ns, v.wo.z < 0.0);
        let c = cache_lookup(v.sp.p, n);
        if c.hit {
            l += path.throughput * v.material.albedo.xyz * FRAC_1_PI * c.e;
            path.flags = path.flags | PATH_CACHED;
            atomicAdd(&wg_cache_hits, 1u);
        } else {
            atomicAdd(&wg_cache_misses, 1u);
        }
    }
    path.radiance = add_direct(l, path, v, masks[i], (path.flags & PATH_CACHED) != 0u);
    paths[i] = path;
}

// Stage 5 in hybrid mode; lookups that hit and missed are counted per workgroup, then once into
// ctrl.
@compute @workgroup_size(WG)
fn shade_hybrid(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let i = lane_index(gid, nwg, WG);
    if lid == 0u {
        atomicStore(&wg_cache_hits, 0u);
        atomicStore(&wg_cache_misses, 0u);
    }
    workgroupBarrier();
    if i < lane_count() {
        shade_hybrid_lane(i);
    }
    workgroupBarrier();
    if lid == 0u {
        let h = atomicLoad(&wg_cache_hits);
        let m = atomicLoad(&wg_cache_misses);
        if h > 0u {
            atomicAdd(&ctrl[CTRL_CACHE_HITS], h);
        }
        if m > 0u {
            atomicAdd(&ctrl[CTRL_CACHE_MISSES], m);
        }
    }
}

// ---- probe (tests, debugging) ----

// Query i of the batch is (gather_points[i].position.xyz, gather_points[i].normal.xyz); the
// answer is gather_out[2i] = (E, Σw) and gather_out[2i + 1].x = 1 for a hit, 0 for a miss.
@compute @workgroup_size(WG)
fn cache_probe(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let q = gather_points[i];
    let c = cache_lookup(q.position.xyz, q.normal.xyz);
    gather_out[2u * i] = vec4<f32>(c.e, c.weight_sum);
    gather_out[2u * i + 1u] = vec4<f32>(select(0.0, 1.0, c.hit), 0.0, 0.0, 0.0);
}
