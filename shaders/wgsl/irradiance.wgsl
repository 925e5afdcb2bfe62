// The irradiance-cache lookup of the hybrid mode: the WGSL twin of
// candela_core::irradiance::{hash_grid, interpolate} (HashGrid::select, weight, contribution,
// Selection, CacheLookup::lookup). The hashed multi-level grid offers the records around a
// query, the Tabellion–Lamorlette weights keep at most `max_records` of them (largest weight,
// ties to the lower index) and they are summed in index order, so the GPU answers what
// `IrradianceCache::lookup` answers. The grid's cell coordinates are a subtraction and a
// multiplication (correctly rounded on both sides), so the candidate records are exactly the
// CPU's; only the weights' square roots and divisions may round differently.

// interpolate::MAX_RECORDS_CAP.
const SEL_CAP: u32 = 64u;
// hash_grid::REF_LEVEL_SHIFT.
const REF_LEVEL_SHIFT: u32 = 27u;
const REF_INDEX_MASK: u32 = 0x07ffffffu;

// The kept records of one lookup (interpolate::Selection): appended until full, then a binary
// min-heap on (w, -index) whose root is the worst kept record.
var<private> sel_w: array<f32, SEL_CAP>;
var<private> sel_i: array<u32, SEL_CAP>;
var<private> sel_len: u32;
var<private> sel_cap: u32;

// interpolate::weight: the Tabellion–Lamorlette weight of `rec` at (x, n), 0 = unused, with the
// square-root-free pre-tests and the plane test (a two-sided "in front" rejection).
fn cache_weight(rec: CacheRecord, x: vec3<f32>, n: vec3<f32>) -> f32 {
    let r = rec.position.w;
    if !(r > 0.0) {
        return 0.0;
    }
    let d = x - rec.position.xyz;
    let ni = rec.normal.xyz;
    let kappa = cache_info.kappa;
    let reach = 0.5 * r / kappa;
    if dot3(d, d) > reach * reach * 1.0001 || dot3(n, ni) < cache_info.cos_lim - 1e-4 {
        return 0.0;
    }
    let dist = length3(d);
    // sqrt(1 - n.n_i) = sqrt(2)·sin(theta_i/2): the normal term's and the plane test's angle.
    let turn = sqrt(fmax(1.0 - dot3(n, ni), 0.0));
    let off_plane = abs(0.5 * dot3(d, n + ni));
    // interpolate::PLANE_ROUNDING = 2^-18 of the largest coordinate of the two points.
    let ax = abs(x);
    let ap = abs(rec.position.xyz);
    let rounding = 3.8146973e-6 * fmax(fmax(fmax(ax.x, ax.y), ax.z), fmax(fmax(ap.x, ap.y), ap.z));
    if off_plane > dist * (cache_info.plane_slope + turn * 0.70710677) + cache_info.plane_floor * r + rounding {
        return 0.0;
    }
    let e_pos = dist * 2.0 / r;
    let e_nrm = turn * cache_info.normal_scale;
    return fmax(1.0 - kappa * fmax(e_pos, e_nrm), 0.0);
}

// interpolate::contribution: max(0, E_i + (n_i × n)·∇_r E_i + (x − p_i)·∇_t E_i) per channel.
fn cache_contribution(rec: CacheRecord, x: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let rot = cross3(rec.normal.xyz, n);
    let d = x - rec.position.xyz;
    let e = rec.irradiance.xyz;
    return vec3<f32>(
        fmax(e.x + dot3(rot, rec.rot_grad[0].xyz) + dot3(d, rec.trans_grad[0].xyz), 0.0),
        fmax(e.y + dot3(rot, rec.rot_grad[1].xyz) + dot3(d, rec.trans_grad[1].xyz), 0.0),
        fmax(e.z + dot3(rot, rec.rot_grad[2].xyz) + dot3(d, rec.trans_grad[2].xyz), 0.0),
    );
}

// Selection::better: larger weight, ties to the lower index.
fn sel_better(wa: f32, ia: u32, wb: f32, ib: u32) -> bool {
    return wa > wb || (wa == wb && ia < ib);
}

fn sel_sift_down(start: u32) {
    var s = start;
    loop {
        let l = 2u * s + 1u;
        let r = 2u * s + 2u;
        var worst = s;
        if l < sel_len && sel_better(sel_w[worst], sel_i[worst], sel_w[l], sel_i[l]) {
            worst = l;
        }
        if r < sel_len && sel_better(sel_w[worst], sel_i[worst], sel_w[r], sel_i[r]) {
            worst = r;
        }
        if worst == s {
            return;
        }
        let tw = sel_w[s];
        let ti = sel_i[s];
        sel_w[s] = sel_w[worst];
        sel_i[s] = sel_i[worst];
        sel_w[worst] = tw;
        sel_i[worst] = ti;
        s = worst;
    }
}

// Selection::offer (w > 0).
fn sel_offer(i: u32, w: f32) {
    if sel_len < sel_cap {
        sel_w[sel_len] = w;
        sel_i[sel_len] = i;
        sel_len += 1u;
        if sel_len == sel_cap {
            for (var s = sel_len / 2u; s > 0u; s--) {
                sel_sift_down(s - 1u);
            }
        }
        return;
    }
    if sel_better(w, i, sel_w[0], sel_i[0]) {
        sel_w[0] = w;
        sel_i[0] = i;
        sel_sift_down(0u);
    }
}

// Selection::sort: insertion sort by record index, carrying the weights.
fn sel_sort() {
    for (var a = 1u; a < sel_len; a++) {
        let wi = sel_w[a];
        let ii = sel_i[a];
        var b = a;
        while b > 0u && sel_i[b - 1u] > ii {
            sel_w[b] = sel_w[b - 1u];
            sel_i[b] = sel_i[b - 1u];
            b -= 1u;
        }
        sel_w[b] = wi;
        sel_i[b] = ii;
    }
}

// hash_grid::bucket.
fn grid_bucket(c: vec3<i32>, level: u32, mask: u32) -> u32 {
    let h = (bitcast<u32>(c.x) * 73856093u) ^ (bitcast<u32>(c.y) * 19349663u)
        ^ (bitcast<u32>(c.z) * 83492791u) ^ (level * 2654435761u);
    return pcg_hash(h) & mask;
}

// hash_grid::level_scale: 2^-level exactly.
fn grid_level_scale(level: u32) -> f32 {
    return bitcast<f32>((127u - min(level, 31u)) << 23u);
}

struct CacheAnswer {
    // Σw over the kept records.
    weight_sum: f32,
    // The interpolated irradiance (0 when Σw = 0).
    e: vec3<f32>,
    // Σw > 0 and Σw ≥ w_min (CacheLookup::lookup).
    hit: bool,
    // The standard deviation of e's luminance from the records' gather noise
    // (CacheLookup::lookup_with_noise; 0 when Σw = 0).
    sd: f32,
}

// CacheLookup::interpolate + lookup through HashGrid::select.
fn cache_lookup(x: vec3<f32>, n: vec3<f32>) -> CacheAnswer {
    sel_len = 0u;
    sel_cap = clamp(cache_info.max_records, 1u, SEL_CAP);
    let o = cache_info.grid_origin.xyz;
    let mask = cache_info.grid_info.x;
    let inv_c0 = bitcast<f32>(cache_info.grid_info.w);
    var levels = cache_info.grid_info.y;
    while levels != 0u {
        let level = countTrailingZeros(levels);
        levels = levels & (levels - 1u);
        let q = (x - o) * (inv_c0 * grid_level_scale(level));
        let c = vec3<i32>(i32(floor(q.x)), i32(floor(q.y)), i32(floor(q.z)));
        let b = grid_bucket(c, level, mask);
        let first = cache_grid[2u * b];
        let count = cache_grid[2u * b + 1u];
        for (var k = 0u; k < count; k++) {
            let r = cache_grid[cache_info.refs_base + first + k];
            if (r >> REF_LEVEL_SHIFT) == level {
                let idx = r & REF_INDEX_MASK;
                let w = cache_weight(cache_records[idx], x, n);
                if w > 0.0 {
                    sel_offer(idx, w);
                }
            }
        }
    }
    // Selection::finish: sums in record-index order.
    sel_sort();
    // Selection::finish_with_noise: also Σ w_i²·(s_i·Y(E_i))² over the finite s_i.
    var sw = 0.0;
    var se = vec3<f32>(0.0);
    var var_sum = 0.0;
    for (var s = 0u; s < sel_len; s++) {
        let rec = cache_records[sel_i[s]];
        var e = rec.irradiance.xyz;
        if cache_info.use_gradients != 0u {
            e = cache_contribution(rec, x, n);
        }
        let w = sel_w[s];
        sw += w;
        se += e * w;
        let sd = rec.trans_grad[0].w * luminance(rec.irradiance.xyz);
        if is_finite_f(sd) {
            var_sum += (w * sd) * (w * sd);
        }
    }
    var e = vec3<f32>(0.0);
    var sd = 0.0;
    if sw > 0.0 {
        e = se / sw;
        sd = sqrt(var_sum) / sw;
    }
    return CacheAnswer(sw, e, sw > 0.0 && sw >= cache_info.w_min, sd);
}
