// Stage 7, save (integrator::save_tile): paths still alive end here; then one workgroup per
// tile adds each pixel's samples into its odd/even sums (by sample-index parity; the cache
// noise into w) and reduces the tile's max_diff.

const SAVE_WG: u32 = 256u;

var<workgroup> tile_max: array<f32, SAVE_WG>;
var<workgroup> tile_invalid: atomic<u32>;

// Paths alive at the end of the pass leave their radiance in `results`.
@compute @workgroup_size(WG)
fn save_flush(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    let p = paths[i];
    if p.id < arrayLength(&results) {
        results[p.id] = path_result(p);
    }
}

// FilmPixel::half_means: the odd and the even samples' means after n samples.
struct HalfMeans {
    odd: vec3<f32>,
    even: vec3<f32>,
}

fn half_means(px: FilmPixel, n: u32) -> HalfMeans {
    let n_even = (n + 1u) / 2u;
    let n_odd = n / 2u;
    var h = HalfMeans(vec3<f32>(0.0), vec3<f32>(0.0));
    if n_odd > 0u {
        h.odd = px.odd.xyz / f32(n_odd);
    }
    if n_even > 0u {
        h.even = px.even.xyz / f32(n_even);
    }
    return h;
}

// convergence::error::pixel_error.
fn pixel_error(px: FilmPixel, n: u32) -> f32 {
    if n < 2u {
        return f_inf();
    }
    let h = half_means(px, n);
    let mo = h.odd;
    let me = h.even;
    let d = abs(mo - me);
    let m = (mo + me) * 0.5;
    let rel = d / sqrt(m * m + vec3<f32>(0.01));
    let e = (rel.x + rel.y + rel.z) / 3.0;
    if is_nan_f(e) {
        return f_inf();
    }
    return e;
}

// One workgroup per tile of the pass (dispatched exactly once per tile).
@compute @workgroup_size(SAVE_WG)
fn save(@builtin(local_invocation_index) m: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    let k = wid.x;
    let tile = tiles[k];
    let t2 = frame.tile_edge * frame.tile_edge;
    let rpp = max(frame.rays_per_pixel, 1u);
    let counter = tile.counter + tile.samples;
    if m == 0u {
        atomicStore(&tile_invalid, 0u);
    }
    var err = 0.0;
    if m < t2 {
        let l = morton_decode(m);
        let x = (tile.index % frame.tiles_x) * frame.tile_edge + l.x;
        let y = (tile.index / frame.tiles_x) * frame.tile_edge + l.y;
        if x < frame.width && y < frame.height {
            let slot = tile.index * t2 + m;
            var px = film[slot];
            var bad = 0u;
            for (var s = 0u; s < tile.samples; s++) {
                let res = results[(k * rpp + s) * t2 + m];
                var r = res.xyz;
                // The cache noise (w) goes into w, as save_tile sums it.
                var noise = res.w;
                if !is_finite3(r) {
                    r = vec3<f32>(0.0);
                    noise = 0.0;
                    bad += 1u;
                }
                if !is_finite_f(noise) {
                    noise = 0.0;
                }
                let add = vec4<f32>(r, noise);
                if (tile.counter + s) % 2u == 1u {
                    px.odd = px.odd + add;
                } else {
                    px.even = px.even + add;
                }
            }
            film[slot] = px;
            err = pixel_error(px, counter);
            if bad > 0u {
                atomicAdd(&tile_invalid, bad);
            }
        }
    }
    // f32::max ignores NaN; pixel_error never returns NaN.
    tile_max[m] = err;
    workgroupBarrier();
    for (var off = SAVE_WG / 2u; off > 0u; off = off / 2u) {
        if m < off {
            tile_max[m] = fmax(tile_max[m], tile_max[m + off]);
        }
        workgroupBarrier();
    }
    if m == 0u {
        tiles[k] = TileRecord(tile.index, counter, tile_max[0], tile.samples);
        let bad = atomicLoad(&tile_invalid);
        if bad > 0u {
            atomicAdd(&ctrl[CTRL_INVALID], bad);
        }
    }
}

// ---- the film resolved on the device (Device::resolve_film) ----
// One workgroup per tile of the frame: each image pixel's mean into `results` (row-major
// y·W + x, rgb), and the tile's sums of the two per-pixel error estimates (TileEstimateSums)
// into scan[4·tile ..]: relMSE estimate sum (f32 bits), its pixel count, cache relMSE sum (f32
// bits), its pixel count. `masks[tile]` holds the tile's samples per pixel. The buffers are the
// pass's scratch (results, masks, scan), free once the pass has been saved.

const RESOLVE_WG: u32 = 256u;

var<workgroup> resolve_sums: array<vec4<f32>, RESOLVE_WG>;

// FilmPixel::mean.
fn film_mean(px: FilmPixel, n: u32) -> vec3<f32> {
    if n == 0u {
        return vec3<f32>(0.0);
    }
    return (px.odd.xyz + px.even.xyz) / f32(n);
}

// convergence::error::pixel_relmse_estimate.
fn pixel_relmse_estimate(px: FilmPixel, n: u32) -> f32 {
    if n < 2u {
        return f_inf();
    }
    let h = half_means(px, n);
    let m = film_mean(px, n);
    let d = h.odd - h.even;
    let v = d * d * 0.25;
    return (v.x / (m.x * m.x + 0.01) + v.y / (m.y * m.y + 0.01) + v.z / (m.z * m.z + 0.01)) / 3.0;
}

// convergence::error::pixel_cache_relmse.
fn pixel_cache_relmse(px: FilmPixel, n: u32) -> f32 {
    if n == 0u {
        return 0.0;
    }
    let sd = (px.odd.w + px.even.w) / f32(n);
    if !(sd > 0.0) {
        return 0.0;
    }
    let m = film_mean(px, n);
    let y = luminance(m);
    if !(y > 0.0) {
        return 0.0;
    }
    let s = m * (sd / y);
    let v = s * s;
    let r = (v.x / (m.x * m.x + 0.01) + v.y / (m.y * m.y + 0.01) + v.z / (m.z * m.z + 0.01)) / 3.0;
    if is_finite_f(r) {
        return r;
    }
    return 0.0;
}

@compute @workgroup_size(RESOLVE_WG)
fn film_resolve(@builtin(local_invocation_index) lid: u32, @builtin(workgroup_id) wid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    // Workgroup-uniform: the whole group returns together.
    let tile = wid.y * nwg.x + wid.x;
    let tiles_y = (frame.height + frame.tile_edge - 1u) / frame.tile_edge;
    if tile >= frame.tiles_x * tiles_y {
        return;
    }
    let n = masks[tile];
    let t2 = frame.tile_edge * frame.tile_edge;
    var acc = vec4<f32>(0.0);
    for (var m = lid; m < t2; m += RESOLVE_WG) {
        let l = morton_decode(m);
        let x = (tile % frame.tiles_x) * frame.tile_edge + l.x;
        let y = (tile / frame.tiles_x) * frame.tile_edge + l.y;
        if x < frame.width && y < frame.height {
            let px = film[tile * t2 + m];
            results[y * frame.width + x] = vec4<f32>(film_mean(px, n), 0.0);
            let e = pixel_relmse_estimate(px, n);
            if is_finite_f(e) {
                acc.x += e;
                acc.y += 1.0;
            }
            acc.z += pixel_cache_relmse(px, n);
            acc.w += 1.0;
        }
    }
    resolve_sums[lid] = acc;
    workgroupBarrier();
    for (var off = RESOLVE_WG / 2u; off > 0u; off = off / 2u) {
        if lid < off {
            resolve_sums[lid] = resolve_sums[lid] + resolve_sums[lid + off];
        }
        workgroupBarrier();
    }
    if lid == 0u {
        let s = resolve_sums[0];
        scan[4u * tile] = bitcast<u32>(s.x);
        scan[4u * tile + 1u] = u32(s.y);
        scan[4u * tile + 2u] = bitcast<u32>(s.z);
        scan[4u * tile + 3u] = u32(s.w);
    }
}
