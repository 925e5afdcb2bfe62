// Order-preserving stream compaction of the live lanes by prefix sum (Blelloch 1990): a
// workgroup scan of the alive flags, a single-workgroup scan of the block totals, then a
// scatter into the other half of the ping-pong buffers. Dead paths leave their radiance in
// `results` on the way out. Keeping the order keeps the Morton coherence of the rays.

const SCAN_WG: u32 = 256u;
const SCAN_FLAG: u32 = 0x80000000u;

var<workgroup> scan_tmp: array<u32, SCAN_WG>;

// Inclusive Hillis–Steele scan of `v` over the workgroup; returns this thread's inclusive sum.
fn workgroup_inclusive_scan(lid: u32, v: u32) -> u32 {
    scan_tmp[lid] = v;
    workgroupBarrier();
    for (var off = 1u; off < SCAN_WG; off = off * 2u) {
        var add = 0u;
        if lid >= off {
            add = scan_tmp[lid - off];
        }
        workgroupBarrier();
        scan_tmp[lid] = scan_tmp[lid] + add;
        workgroupBarrier();
    }
    return scan_tmp[lid];
}

@compute @workgroup_size(SCAN_WG)
fn compact_scan(@builtin(local_invocation_index) lid: u32, @builtin(workgroup_id) wid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let block = wid.y * nwg.x + wid.x;
    let i = block * SCAN_WG + lid;
    let n = lane_count();
    var flag = 0u;
    if i < n {
        flag = select(0u, 1u, (paths[i].flags & PATH_ALIVE) != 0u);
    }
    let inclusive = workgroup_inclusive_scan(lid, flag);
    // Guarded writes: a 2-D dispatch may overshoot the buffers.
    if i < n {
        scan[i] = (inclusive - flag) | select(0u, SCAN_FLAG, flag != 0u);
    }
    if lid == SCAN_WG - 1u && block * SCAN_WG < n {
        block_sums[block] = inclusive;
    }
}

// One workgroup: each thread scans a contiguous run of block totals.
@compute @workgroup_size(SCAN_WG)
fn compact_sums(@builtin(local_invocation_index) lid: u32) {
    let n = lane_count();
    let blocks = (n + SCAN_WG - 1u) / SCAN_WG;
    let per = (blocks + SCAN_WG - 1u) / SCAN_WG;
    let start = min(lid * per, blocks);
    let end = min(start + per, blocks);
    var sum = 0u;
    for (var b = start; b < end; b++) {
        sum += block_sums[b];
    }
    let inclusive = workgroup_inclusive_scan(lid, sum);
    var run = inclusive - sum;
    for (var b = start; b < end; b++) {
        let v = block_sums[b];
        block_sums[b] = run;
        run += v;
    }
    if lid == SCAN_WG - 1u {
        atomicStore(&ctrl[CTRL_NEXT], inclusive);
    }
}

@compute @workgroup_size(SCAN_WG)
fn compact_scatter(@builtin(local_invocation_index) lid: u32, @builtin(workgroup_id) wid: vec3<u32>,
                   @builtin(num_workgroups) nwg: vec3<u32>) {
    let block = wid.y * nwg.x + wid.x;
    let i = block * SCAN_WG + lid;
    if i >= lane_count() {
        return;
    }
    let s = scan[i];
    let p = paths[i];
    if (s & SCAN_FLAG) != 0u {
        let dst = block_sums[block] + (s & ~SCAN_FLAG);
        paths_out[dst] = p;
        rays_out[dst] = rays[i];
    } else if p.id < arrayLength(&results) {
        results[p.id] = path_result(p);
    }
}

// Indirect arguments (x, y, 1) covering `items` items with `wg`-wide workgroups, spilling into
// y past 65535 groups (the guaranteed per-dimension minimum), as `Gpu::groups` does.
fn write_dispatch(at: u32, items: u32, wg: u32) {
    let g = max((items + wg - 1u) / wg, 1u);
    var x = g;
    var y = 1u;
    if g > DISPATCH_MAX_DIM {
        x = DISPATCH_MAX_DIM;
        y = (g + DISPATCH_MAX_DIM - 1u) / DISPATCH_MAX_DIM;
    }
    // No live lane: dispatch nothing.
    if items == 0u {
        x = 0u;
    }
    dispatch_args[at] = x;
    dispatch_args[at + 1u] = y;
    dispatch_args[at + 2u] = 1u;
}

// One thread: the compacted count becomes the lane count, and the indirect arguments of the
// next bounce's kernels cover exactly it.
@compute @workgroup_size(1)
fn compact_finish() {
    let next = atomicLoad(&ctrl[CTRL_NEXT]);
    atomicStore(&ctrl[CTRL_ALIVE], next);
    atomicAdd(&ctrl[CTRL_RAYS], next);
    write_dispatch(DISPATCH_LANES, next, WG);
    write_dispatch(DISPATCH_SCAN, next, SCAN_WG);
    write_dispatch(DISPATCH_LANES_QUAD, next * QUAD, WG);
}
