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

// convergence::error::pixel_error.
fn pixel_error(px: FilmPixel, n: u32) -> f32 {
    if n < 2u {
        return f_inf();
    }
    let n_even = (n + 1u) / 2u;
    let n_odd = n / 2u;
    var mo = vec3<f32>(0.0);
    var me = vec3<f32>(0.0);
    if n_odd > 0u {
        mo = px.odd.xyz / f32(n_odd);
    }
    if n_even > 0u {
        me = px.even.xyz / f32(n_even);
    }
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
