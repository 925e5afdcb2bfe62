// Stages 2+3 merged, persistent threads (Aila & Laine 2009): only enough workgroups to fill the
// machine are launched; each fetches batches of rays from a global atomic counter until none are
// left. No workgroup ever waits for another. A batch is one ray per thread, so a slow ray holds
// back only its own workgroup's next fetch (256-ray batches over 64 threads ran at half the
// merged kernel's rate on the H100: BENCHMARKS.md §3). 32-wide workgroups lost rays on
// lavapipe (a few lanes of some batches), so the width stays the per-lane kernels' 64.

const PERSISTENT_WG: u32 = 64u;
const PERSISTENT_BATCH: u32 = 64u;

var<workgroup> batch_base: u32;

// The batch loop; the entry points pass a constant `any_hit`.
fn persistent_loop(lid: u32, any_hit: bool) {
    let n = lane_count();
    loop {
        if lid == 0u {
            batch_base = atomicAdd(&ctrl[CTRL_WORK], PERSISTENT_BATCH);
        }
        let base = workgroupUniformLoad(&batch_base);
        if base >= n {
            break;
        }
        for (var j = lid; j < PERSISTENT_BATCH; j += PERSISTENT_WG) {
            let i = base + j;
            if i < n {
                hits[i] = kd_trace(rays[i], any_hit);
            }
        }
        workgroupBarrier();
    }
}

@compute @workgroup_size(PERSISTENT_WG)
fn traverse_intersect_persistent(@builtin(local_invocation_index) lid: u32) {
    persistent_loop(lid, false);
}

@compute @workgroup_size(PERSISTENT_WG)
fn occlusion_persistent(@builtin(local_invocation_index) lid: u32) {
    persistent_loop(lid, true);
}
