// The hybrid mode's kernels (PAPER §5.2, ALGORITHMS §9): the G-buffer
// (integrator::gbuffer_texel), the start and the two ends of the gather paths
// (integrator::generate_gather; the paths in between run through the ordinary pt stages), the
// shade stage with irradiance-cache lookups (integrator::shade with a cache), and a probe that
// answers lookups for the host (tests). The merged gather (irradiance::GatherRounds on the
// host) keeps its rounds' sums on the device and builds the records here
// (irradiance::build_record_in), so only statistics and records are read back. Only hybrid
// renders build these pipelines.

// integrator::cache_stages::GATHER_SEED_SALT.
const GATHER_SEED_SALT: u32 = 0x5BD1E995u;
// integrator::cache_stages::GATHER_STREAM_MIX.
const GATHER_STREAM_MIX: u32 = 0x9E3779B9u;

// ---- G-buffer ----

// integrator::texel_from_hit: the texel of a camera ray's closest hit, if that is a Lambertian
// surface (a place for a cache record), in a G-buffer of `scale` frame pixels a texel.
fn texel_from_hit(ray: Ray, hit: Hit, scale: u32) -> GBufferTexel {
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
    // irradiance::footprint, times the texel's size in pixels.
    let fp = 2.0 * depth * tan(0.5 * fov_y) / f32(camera.size.y) * f32(scale);
    // Off the surface past the point's error, toward the side n faces: the gather's origin.
    let side = select(sp.ng, -sp.ng, dot3(sp.ng, n) < 0.0);
    let p = offset_ray_origin_bounded(sp.p, sp.p_err, side);
    return GBufferTexel(vec4<f32>(p, 1.0), vec4<f32>(n, fp));
}

// GBufferGrid::sample_point along one axis: the centre of block i of `scale` pixels, clipped
// at `extent`.
fn gbuf_block_centre(i: u32, scale: u32, extent: u32) -> f32 {
    let lo = i * scale;
    let hi = min(lo + scale, extent);
    return 0.5 * f32(lo + hi);
}

// One texel per block of the batch: the pinhole ray through the block's centre at shutter open
// (integrator::gbuffer_texel), traced to its closest hit.
@compute @workgroup_size(WG)
fn gbuffer(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let p = hybrid.base + i;
    let scale = max(hybrid.gbuf_scale, 1u);
    let x = p % hybrid.gbuf_width;
    let y = p / hybrid.gbuf_width;
    let px = gbuf_block_centre(x, scale, frame.width);
    let py = gbuf_block_centre(y, scale, frame.height);
    let cs = camera_generate(camera, px, py, vec2<f32>(0.5, 0.5), 0.0);
    let ray = Ray(cs.origin, 0.0, cs.dir, f_inf());
    gbuf_out[i] = texel_from_hit(ray, kd_trace(ray, false), scale);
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

// integrator::generate_gather for gather ray `base + i` (point-major): lane i, result slot i;
// the point's random numbers those of point index_base + (its index in the call).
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
    let point = gather_points[hybrid.points_at + pi];
    // integrator::cache_stages::gather_seed, with the point's gather stream (normal.w bits).
    let stream = bitcast<u32>(point.normal.w);
    let key = rng_key(frame.seed ^ GATHER_SEED_SALT ^ (stream * GATHER_STREAM_MIX), pi + hybrid.index_base, ri);
    let n = normalize_or(point.normal.xyz, vec3<f32>(0.0, 0.0, 1.0));
    let dir = to_world(frame_new(n), strat_direction(ri, rng_get(key, 0u, 0u), rng_get(key, 0u, 1u)));
    // The point already lies just off its surface (texel_from_hit).
    let origin = point.position.xyz;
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

// record::first_round_distance: what one round of the merged gather leaves of a first-hit
// distance (1/(1/d), as gather_merge sums it and merged_sample inverts it), floored as the
// record floors it. `rounds` is 1, but a value the shader reads, so that the division is the
// same operation merged_sample performs (a constant 1/x may compile to another reciprocal).
fn first_round_distance(d: f32, rounds: f32) -> f32 {
    let inv = merge_inv_r(d);
    let r = select(f_inf(), rounds / inv, inv > 0.0);
    return fmax(r, 1e-12);
}

// Device::gather_min_hits, after gather_first_hit of a batch (rays base .. base + count of the
// call, lane i = ray base + i): thread t takes the call's point base / rays_per_point + t and
// keeps in gather_result[p].x the smallest first-round distance of its rays whose ring centre
// lies at least min_elevation above the horizon (cos θ_c ≥ sin_elevation, as gather_records
// takes r_min_hit), carried over from the batch before where the point began there.
@compute @workgroup_size(WG)
fn gather_min_hit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let t = lane_index(gid, nwg, WG);
    let per = hybrid.rays_per_point;
    let b0 = hybrid.base;
    let b1 = hybrid.base + hybrid.count;
    let p = b0 / per + t;
    let lo = p * per;
    if lo >= b1 {
        return;
    }
    var m = f_inf();
    if lo < b0 {
        m = gather_result[p].x;
    }
    let mf = f32(hybrid.strat_m);
    let one = select(0.0, 1.0, per > 0u);
    for (var ri = 0u; ri < per; ri++) {
        let g = lo + ri;
        if g < b0 || g >= b1 {
            continue;
        }
        let j = f32(strat_stratum(ri).x);
        let cos_c = sqrt(1.0 - (j + 0.5) / mf);
        if cos_c >= hybrid.sin_elevation {
            m = fmin(m, first_round_distance(gather_out[g - b0].w, one));
        }
    }
    gather_result[p] = vec4<f32>(m, 0.0, 0.0, 0.0);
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

// ---- merged gather (irradiance::GatherRounds) ----

// HybridParams::record_flags bits.
const RECORD_HARMONIC_MEAN: u32 = 1u;
const RECORD_GRADIENT_LIMIT: u32 = 2u;
const RECORD_DAMP_TRANSLATION: u32 = 4u;
// HybridParams::owners_at of round 0.
const NO_OWNERS: u32 = 0xffffffffu;

// 1/r as RoundMerge::add sums it: a NaN or negative distance (a miss is +inf) adds nothing.
fn merge_inv_r(d: f32) -> f32 {
    return select(0.0, 1.0 / fmax(d, 1e-12), d >= 0.0);
}

// After gather_finish: the batch's samples folded into the per-ray sums of their owners
// (RoundMerge::add: rgb Σ L, w Σ 1/r), and the owners' round counts. Round 0
// (owners_at = NO_OWNERS) starts the sums of its points. Later calls list each owner's rounds
// consecutively: the lane of a run's first round in the batch adds the run's samples in order
// (the host's order of additions), the others return, so no two lanes write one slot.
@compute @workgroup_size(WG)
fn gather_merge(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let per = hybrid.rays_per_point;
    let g = hybrid.base + i;
    let p = g / per;
    let ray = g % per;
    if hybrid.owners_at == NO_OWNERS {
        let s = gather_out[i];
        gather_sums[p * per + ray] = vec4<f32>(s.xyz, merge_inv_r(s.w));
        if ray == 0u {
            gather_meta[p] = 1u;
        }
        return;
    }
    let owner = gather_meta[hybrid.owners_at + p];
    // The previous round of the same ray belongs to the same owner and to this batch: its lane
    // adds this one.
    if p > 0u && g >= hybrid.base + per && gather_meta[hybrid.owners_at + p - 1u] == owner {
        return;
    }
    let end = hybrid.base + hybrid.count;
    let slot = owner * per + ray;
    var acc = gather_sums[slot];
    var q = p;
    var added = 0u;
    loop {
        let s = gather_out[q * per + ray - hybrid.base];
        acc = vec4<f32>(acc.xyz + s.xyz, acc.w + merge_inv_r(s.w));
        added += 1u;
        q += 1u;
        if q * per + ray >= end || gather_meta[hybrid.owners_at + q] != owner {
            break;
        }
    }
    gather_sums[slot] = acc;
    if ray == 0u {
        gather_meta[owner] = gather_meta[owner] + added;
    }
}

// Stratification::stratum's inverse: the ray index whose sample lands in stratum (j, k)
// (RecordBasis::ray_of; the serpentine order inside a block is its own inverse).
fn strat_ray(j: u32, k: u32) -> u32 {
    let bj = hybrid.block_j;
    let bk = hybrid.block_k;
    let dj = j % bj;
    let r = k % bk;
    let dk = select(r, bk - 1u - r, dj % 2u == 1u);
    let g = (j / bj) * (hybrid.strat_n / bk) + k / bk;
    return g * (bj * bk) + dj * bk + dk;
}

// Point p's merged sample of stratum (j, k) after `rounds` rounds (RoundMerge::finish: mean
// radiance, harmonic-mean distance), its distance as the record uses it (hit_distance).
struct MergedSample {
    l: vec3<f32>,
    r: f32,
}

fn merged_sample(p: u32, j: u32, k: u32, rounds: f32) -> MergedSample {
    let s = gather_sums[p * hybrid.rays_per_point + strat_ray(j, k)];
    let r = select(f_inf(), rounds / s.w, s.w > 0.0);
    return MergedSample(s.xyz / rounds, fmax(r, 1e-12));
}

// refine::paired_relative_error of point p's gather after `rounds` merged rounds, in f32: the
// collapsed-strata estimate over the azimuthal neighbour pairs (j, 2k), (j, 2k + 1) of the
// luminance (+inf unless M·N ≥ 2 and N is even). The first round's error (gather_round_stats,
// rounds = 1) and the record's (gather_records, every round).
fn gather_rel_error(p: u32, rounds: f32) -> f32 {
    let m = hybrid.strat_m;
    let n = hybrid.strat_n;
    if m * n < 2u || n % 2u != 0u {
        return f_inf();
    }
    var total = 0.0;
    var var_sum = 0.0;
    for (var j = 0u; j < m; j++) {
        for (var k = 0u; k < n; k += 2u) {
            let a = luminance(merged_sample(p, j, k, rounds).l);
            let b = luminance(merged_sample(p, j, k + 1u, rounds).l);
            total += a + b;
            var_sum += (a - b) * (a - b);
        }
    }
    let nf = f32(m * n);
    let mean = total / nf;
    let variance = var_sum / (nf * nf);
    if variance == 0.0 {
        return 0.0;
    }
    if !(mean > 0.0) {
        return f_inf();
    }
    return sqrt(variance) / mean;
}

// FirstRound::of for point i of a merged batch after round 0: (relative standard error,
// indirect luminance, 0, 0).
@compute @workgroup_size(WG)
fn gather_round_stats(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let per = hybrid.rays_per_point;
    var y_sum = 0.0;
    for (var ray = 0u; ray < per; ray++) {
        y_sum += luminance(gather_sums[i * per + ray].xyz);
    }
    let y_ind = PI * y_sum / f32(max(per, 1u));
    var rse = f_inf();
    if per == hybrid.strat_m * hybrid.strat_n {
        rse = gather_rel_error(i, 1.0);
    }
    gather_result[i] = vec4<f32>(rse, y_ind, 0.0, 0.0);
}

// build_record_in for point i of a merged batch (gather_points[i]), from every round merged:
// irradiance, rotational and translational gradients, the radius estimate and its safeguards.
// The ring and sector constants of RecordBasis are computed on the spot. Writes the record's
// nine vec4 rows to gather_result[9i..].
@compute @workgroup_size(WG)
fn gather_records(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= hybrid.count {
        return;
    }
    let point = gather_points[i];
    let m = hybrid.strat_m;
    let n = hybrid.strat_n;
    let mf = f32(m);
    let rounds = f32(max(gather_meta[i], 1u));
    let normal = normalize3(point.normal.xyz);
    let fr = frame_new(normal);
    let fp = point.position.w;
    let inv_mn = 1.0 / f32(m * n);

    var sum = vec3<f32>(0.0);
    for (var j = 0u; j < m; j++) {
        for (var k = 0u; k < n; k++) {
            sum += merged_sample(i, j, k, rounds).l;
        }
    }
    let e = sum * (PI * inv_mn);

    let tau_n = TAU / f32(n);
    var rot0 = vec3<f32>(0.0);
    var rot1 = vec3<f32>(0.0);
    var rot2 = vec3<f32>(0.0);
    var tr0 = vec3<f32>(0.0);
    var tr1 = vec3<f32>(0.0);
    var tr2 = vec3<f32>(0.0);
    var r_min_hit = f_inf();
    var inv_sum = 0.0;
    for (var k = 0u; k < n; k++) {
        let km1 = (k + n - 1u) % n;
        let phi = tau_n * (f32(k) + 0.5);
        let u = vec3<f32>(cos(phi), sin(phi), 0.0);
        let t = vec3<f32>(-sin(phi), cos(phi), 0.0);
        let phi_b = tau_n * f32(k);
        let v = vec3<f32>(-sin(phi_b), cos(phi_b), 0.0);
        var rot_sum = vec3<f32>(0.0);
        var polar = vec3<f32>(0.0);
        var azim = vec3<f32>(0.0);
        for (var j = 0u; j < m; j++) {
            // RingBasis of ring j (sin² of the polar angle at ring coordinate x is x / M).
            let jf = f32(j);
            let s2c = (jf + 0.5) / mf;
            let sin_c = sqrt(s2c);
            let cos_c = sqrt(1.0 - s2c);
            let cos_lo = sqrt(1.0 - jf / mf);
            let cos_hi = sqrt(fmax(1.0 - (jf + 1.0) / mf, 0.0));
            let tan_mean = mf * (tan_mean_integral((jf + 1.0) / mf) - tan_mean_integral(jf / mf));
            let azim_num = cos_c * (cos_lo - cos_hi);

            let s = merged_sample(i, j, k, rounds);
            rot_sum += s.l * tan_mean;
            if j >= 1u {
                let s2m = jf / mf;
                let polar_coef = tau_n * sqrt(s2m) * (1.0 - s2m);
                let below = merged_sample(i, j - 1u, k, rounds);
                polar += (s.l - below.l) * (polar_coef / fmin(s.r, below.r));
            }
            let prev = merged_sample(i, j, km1, rounds);
            azim += (s.l - prev.l) * (azim_num / (sin_c * fmin(s.r, prev.r)));
            // The radius statistics (the host loops over them separately, in (j, k) order; the
            // minimum does not depend on the order, the sum only in its rounding).
            inv_sum += 1.0 / s.r;
            if cos_c >= hybrid.sin_elevation {
                r_min_hit = fmin(r_min_hit, s.r);
            }
        }
        rot0 += t * rot_sum.x;
        rot1 += t * rot_sum.y;
        rot2 += t * rot_sum.z;
        tr0 += u * polar.x + v * azim.x;
        tr1 += u * polar.y + v * azim.y;
        tr2 += u * polar.z + v * azim.z;
    }
    let rs = PI * inv_mn;
    rot0 = to_world(fr, rot0 * rs);
    rot1 = to_world(fr, rot1 * rs);
    rot2 = to_world(fr, rot2 * rs);
    tr0 = to_world(fr, tr0);
    tr1 = to_world(fr, tr1);
    tr2 = to_world(fr, tr2);

    let r_lo = hybrid.r_min * fp;
    let r_hi = hybrid.r_max * fp;
    var r_est = r_min_hit;
    if (hybrid.record_flags & RECORD_HARMONIC_MEAN) != 0u {
        r_est = f32(m * n) / inv_sum;
    }
    if !(r_est < f_inf()) {
        r_est = r_hi;
    }
    if (hybrid.record_flags & RECORD_DAMP_TRANSLATION) != 0u && r_lo > 0.0 {
        let damp = fmin(r_min_hit / r_lo, 1.0);
        tr0 *= damp;
        tr1 *= damp;
        tr2 *= damp;
    }
    if (hybrid.record_flags & RECORD_GRADIENT_LIMIT) != 0u {
        let g = vec3<f32>(length3(tr0), length3(tr1), length3(tr2));
        for (var c = 0u; c < 3u; c++) {
            if g[c] > 0.0 {
                r_est = fmin(r_est, fmax(e[c], 0.0) / g[c]);
            }
        }
    }
    let radius = clamp_f(r_est, r_lo, fmax(r_hi, r_lo));
    let o = 9u * i;
    gather_result[o] = vec4<f32>(point.position.xyz, radius);
    gather_result[o + 1u] = vec4<f32>(normal, r_est);
    gather_result[o + 2u] = vec4<f32>(e, r_lo);
    gather_result[o + 3u] = vec4<f32>(rot0, r_hi);
    gather_result[o + 4u] = vec4<f32>(rot1, fp);
    gather_result[o + 5u] = vec4<f32>(rot2, r_min_hit);
    gather_result[o + 6u] = vec4<f32>(tr0, gather_rel_error(i, rounds));
    gather_result[o + 7u] = vec4<f32>(tr1, 0.0);
    gather_result[o + 8u] = vec4<f32>(tr2, 0.0);
}

// G(s) = ∫ sqrt(s / (1 − s)) ds = asin √s − sqrt(s (1 − s)): the stratum mean of tan θ under
// the cosine density (RecordBasis::new).
fn tan_mean_integral(s: f32) -> f32 {
    return asin(sqrt(s)) - sqrt(fmax(s * (1.0 - s), 0.0));
}

// Rust's f32::clamp for lo <= hi and a non-NaN x.
fn clamp_f(x: f32, lo: f32, hi: f32) -> f32 {
    return fmin(fmax(x, lo), hi);
}

// ---- shading with the cache ----

var<workgroup> wg_cache_hits: atomic<u32>;
var<workgroup> wg_cache_misses: atomic<u32>;

// What a lookup did at a vertex.
const CACHE_NONE: u32 = 0u;
const CACHE_HIT: u32 = 1u;
const CACHE_MISS: u32 = 2u;

struct CachedLight {
    // The cached secondary light at the vertex, (ρ/π)·E weighed by the path's throughput (only
    // with CACHE_HIT).
    light: vec3<f32>,
    // CACHE_NONE (no lookup: not a Lambertian vertex of a hybrid frame), CACHE_HIT or
    // CACHE_MISS (the path goes on tracing at this vertex).
    cache: u32,
    // With CACHE_HIT: the standard deviation of `light`'s luminance from the records' gather
    // noise (stages::cached_noise), which the path keeps in bsdf_pdf (PathState::cache_noise).
    noise: f32,
}

// The cache lookup of stage 5 at vertex `v` of `path` (shade_hybrid and the fused kernels).
fn cached_light(path: PathState, v: Vertex) -> CachedLight {
    var out = CachedLight(vec3<f32>(0.0), CACHE_NONE, 0.0);
    if frame.mode == MODE_HYBRID && v.material.kind == KIND_LAMBERT {
        let n = select(v.sp.ns, -v.sp.ns, v.wo.z < 0.0);
        let c = cache_lookup(v.sp.p, n);
        if c.hit {
            out.light = path.throughput * v.material.albedo.xyz * FRAC_1_PI * c.e;
            out.cache = CACHE_HIT;
            let y = luminance(c.e);
            if y > 0.0 {
                out.noise = luminance(out.light) * (c.sd / y);
            }
        } else {
            out.cache = CACHE_MISS;
        }
    }
    return out;
}

// Counts one lane's lookup in its workgroup's totals (flushed by flush_cache_counts).
fn count_cache_answer(cache: u32) {
    if cache == CACHE_HIT {
        atomicAdd(&wg_cache_hits, 1u);
    } else if cache == CACHE_MISS {
        atomicAdd(&wg_cache_misses, 1u);
    }
}

// Adds lookups that hit and missed to the frame's counters.
fn add_cache_counts(hits: u32, misses: u32) {
    if hits > 0u {
        atomicAdd(&ctrl[CTRL_CACHE_HITS], hits);
    }
    if misses > 0u {
        atomicAdd(&ctrl[CTRL_CACHE_MISSES], misses);
    }
}

// Zeroes the workgroup's lookup totals (lane 0; a barrier must follow before lanes count).
fn begin_cache_counts(lid: u32) {
    if lid == 0u {
        atomicStore(&wg_cache_hits, 0u);
        atomicStore(&wg_cache_misses, 0u);
    }
}

// Lane 0 adds the workgroup's lookup totals to the frame's (after a barrier that follows every
// lane's count).
fn flush_cache_counts(lid: u32) {
    if lid == 0u {
        add_cache_counts(atomicLoad(&wg_cache_hits), atomicLoad(&wg_cache_misses));
    }
}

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
    let c = cached_light(path, v);
    count_cache_answer(c.cache);
    if c.cache == CACHE_HIT {
        l += c.light;
        path.flags = path.flags | PATH_CACHED;
    }
    path.radiance = add_direct(l, path, v, masks[i], c.cache == CACHE_HIT);
    if c.cache == CACHE_HIT {
        path.bsdf_pdf = c.noise;
    }
    paths[i] = path;
}

// Stage 5 in hybrid mode; lookups that hit and missed are counted per workgroup, then once into
// ctrl.
@compute @workgroup_size(WG)
fn shade_hybrid(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let i = lane_index(gid, nwg, WG);
    begin_cache_counts(lid);
    workgroupBarrier();
    if i < lane_count() {
        shade_hybrid_lane(i);
    }
    workgroupBarrier();
    flush_cache_counts(lid);
}

// A hybrid bounce at one lane: bounce_lane's result and what the lookup did.
struct HybridLaneOut {
    lane: TailOut,
    // CACHE_NONE (no lookup), CACHE_HIT or CACHE_MISS.
    cache: u32,
}

// bounce.wgsl's bounce_lane with this file's stage 5: the light samples (shadow_mask),
// emission, at a Lambertian vertex the cache lookup (on a hit the path ends there:
// PATH_CACHED), the direct light, the continuation — the arithmetic of the shadow,
// shade_hybrid and materials kernels.
fn bounce_lane_hybrid(path_in: PathState, ray: Ray, hit: Hit) -> HybridLaneOut {
    if hit.triangle == NO_HIT {
        return HybridLaneOut(TailOut(false, path_in, ray, 0u), CACHE_NONE);
    }
    let v = make_vertex(ray, hit);
    return bounce_lane_hybrid_lit(path_in, ray, hit, v, shadow_mask(path_in, v));
}

// bounce_lane_hybrid at a vertex `v` that `hit` made, with its light samples already traced
// (`sm`): everything after stage 4.
fn bounce_lane_hybrid_lit(path_in: PathState, ray: Ray, hit: Hit, v: Vertex, sm: ShadowMask) -> HybridLaneOut {
    var path = path_in;
    var out = HybridLaneOut(TailOut(false, path, ray, sm.traced), CACHE_NONE);
    var l = add_emission(path.radiance, path, ray, hit, v);
    let cached = cached_light(path, v);
    out.cache = cached.cache;
    if cached.cache == CACHE_HIT {
        l += cached.light;
        path.flags = path.flags | PATH_CACHED;
    }
    path.radiance = add_direct(l, path, v, sm.mask, cached.cache == CACHE_HIT);
    if cached.cache == CACHE_HIT {
        path.bsdf_pdf = cached.noise;
    }
    out.lane.path = path;
    let c = continue_path(path, v);
    if c.ok {
        out.lane.keep = true;
        out.lane.path = c.path;
        out.lane.ray = c.ray;
    }
    return out;
}

// Stages 4–6 fused in a hybrid frame (bounce.wgsl's bounce_tail with bounce_lane_hybrid): one
// kernel a bounce instead of shadow, shade_hybrid, materials and the compaction, with the same
// image, rays and cache counts bit for bit. CTRL_NEXT must be 0 before the first workgroup
// runs; compact_finish publishes it.
@compute @workgroup_size(WG)
fn bounce_tail_hybrid(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                      @builtin(local_invocation_index) lid: u32) {
    let i = lane_index(gid, nwg, WG);
    begin_tail_group(lid);
    begin_cache_counts(lid);
    workgroupBarrier();
    var out: HybridLaneOut;
    out.lane.keep = false;
    out.lane.traced = 0u;
    out.cache = CACHE_NONE;
    let live = i < lane_count();
    if live {
        let path = paths[i];
        out.lane.path = path;
        if (path.flags & PATH_ALIVE) != 0u {
            out = bounce_lane_hybrid(path, rays[i], hits[i]);
        }
    }
    count_cache_answer(out.cache);
    // Its barriers order the counts above before lane 0 reads them below.
    append_tail_lane(lid, live, out.lane);
    flush_cache_counts(lid);
}

// The bounce loop's tail in a hybrid frame (bounce.wgsl's bounce_finish with
// bounce_lane_hybrid): each live lane runs its path to the end in one thread, so the image and
// the counts are bit for bit those of the bounce-by-bounce loop. Afterwards the lane count must
// be set to 0.
@compute @workgroup_size(WG)
fn bounce_finish_hybrid(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    var path = paths[i];
    if (path.flags & PATH_ALIVE) == 0u {
        return;
    }
    var ray = rays[i];
    var continued = 0u;
    var shadow = 0u;
    var cache_hits = 0u;
    var cache_misses = 0u;
    // continue_path ends every path by max_depth; the bound only makes that visible.
    for (var b = 0u; b <= frame.max_depth; b++) {
        let out = bounce_lane_hybrid(path, ray, kd_trace(ray, false));
        shadow += out.lane.traced;
        cache_hits += select(0u, 1u, out.cache == CACHE_HIT);
        cache_misses += select(0u, 1u, out.cache == CACHE_MISS);
        path = out.lane.path;
        if !out.lane.keep {
            break;
        }
        ray = out.lane.ray;
        continued += 1u;
    }
    end_tail_lane(path, continued, shadow);
    add_cache_counts(cache_hits, cache_misses);
}

// Paths a workgroup of bounce_finish_hybrid_quad runs.
const QUADS: u32 = WG / QUAD;

// bounce_finish_hybrid_quad: the unoccluded light samples each quad's threads found this bounce.
var<workgroup> quad_mask: array<atomic<u32>, QUADS>;
// bounce_finish_hybrid_quad: whether any path of the workgroup is still alive.
var<workgroup> quad_alive: atomic<u32>;
var<workgroup> quad_alive_uniform: u32;

// bounce_finish_hybrid with four threads a path (dispatched over DISPATCH_LANES_QUAD): the four
// trace the path's closest hits and lookups alike, but split its light samples (thread k the
// samples k, k + 4, …) and OR their occlusion bits, so that a lone path's bounce waits on one
// shadow ray where it waited on four. Every thread of a quad computes the same path from the
// same mask, so the image and the counts are bit for bit bounce_finish_hybrid's; thread 0 writes
// them. The loop runs while any path of the workgroup is alive (its barriers need uniform
// control flow). Afterwards the lane count must be set to 0.
@compute @workgroup_size(WG)
fn bounce_finish_hybrid_quad(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                             @builtin(local_invocation_index) lid: u32) {
    let t = lane_index(gid, nwg, WG);
    let i = t / QUAD;
    let k = t % QUAD;
    let q = lid / QUAD;
    var path: PathState;
    var ray: Ray;
    var alive = false;
    if i < lane_count() {
        path = paths[i];
        ray = rays[i];
        alive = (path.flags & PATH_ALIVE) != 0u;
    }
    let started = alive;
    var continued = 0u;
    var shadow = 0u;
    var cache_hits = 0u;
    var cache_misses = 0u;
    if lid < QUADS {
        atomicStore(&quad_mask[lid], 0u);
    }
    // continue_path ends every path by max_depth; the bound only makes that visible.
    for (var b = 0u; b <= frame.max_depth; b++) {
        if lid == 0u {
            atomicStore(&quad_alive, 0u);
        }
        workgroupBarrier();
        if alive {
            atomicOr(&quad_alive, 1u);
        }
        workgroupBarrier();
        if lid == 0u {
            quad_alive_uniform = atomicLoad(&quad_alive);
        }
        if workgroupUniformLoad(&quad_alive_uniform) == 0u {
            break;
        }
        var hit: Hit;
        var v: Vertex;
        var part = ShadowMask(0u, 0u);
        if alive {
            hit = kd_trace(ray, false);
            if hit.triangle != NO_HIT {
                v = make_vertex(ray, hit);
                part = shadow_mask_part(path, v, k, QUAD);
                shadow += part.traced;
                atomicOr(&quad_mask[q], part.mask);
            }
        }
        workgroupBarrier();
        if alive {
            var out = HybridLaneOut(TailOut(false, path, ray, 0u), CACHE_NONE);
            if hit.triangle != NO_HIT {
                let sm = ShadowMask(atomicLoad(&quad_mask[q]), 0u);
                out = bounce_lane_hybrid_lit(path, ray, hit, v, sm);
            }
            cache_hits += select(0u, 1u, out.cache == CACHE_HIT);
            cache_misses += select(0u, 1u, out.cache == CACHE_MISS);
            path = out.lane.path;
            if out.lane.keep {
                ray = out.lane.ray;
                continued += 1u;
            } else {
                alive = false;
            }
        }
        workgroupBarrier();
        if lid < QUADS {
            atomicStore(&quad_mask[lid], 0u);
        }
    }
    if started && k == 0u {
        end_tail_lane(path, continued, 0u);
        add_cache_counts(cache_hits, cache_misses);
    }
    if shadow > 0u {
        atomicAdd(&ctrl[CTRL_SHADOW], shadow);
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
    gather_out[2u * i + 1u] = vec4<f32>(select(0.0, 1.0, c.hit), c.sd, 0.0, 0.0);
}

// ---- coverage pass ----

// A workgroup's words of the coverage mask, assembled before they are stored.
var<workgroup> uncovered_words: array<atomic<u32>, WG / 32u>;

// The coverage pass's test at every texel of the G-buffer batch in gbuf_out (the whole frame):
// bit i % 32 of masks[i / 32] is set where texel i is valid and the cache lookup there misses
// (IrradianceCache::covers on the host, the verdict shading gives). Every word of the batch is
// written, so the mask needs no clearing.
@compute @workgroup_size(WG)
fn cache_covers(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let i = lane_index(gid, nwg, WG);
    if lid < WG / 32u {
        atomicStore(&uncovered_words[lid], 0u);
    }
    workgroupBarrier();
    if i < hybrid.count {
        let t = gbuf_out[i];
        if t.position.w > 0.5 && !cache_lookup(t.position.xyz, t.normal.xyz).hit {
            atomicOr(&uncovered_words[lid / 32u], 1u << (lid % 32u));
        }
    }
    workgroupBarrier();
    // i − lid is a multiple of WG, and so of 32: this thread stores word (i − lid)/32 + lid.
    let first = i - lid + 32u * lid;
    if lid < WG / 32u && first < hybrid.count {
        masks[first / 32u] = atomicLoad(&uncovered_words[lid]);
    }
}
