// Stages 2+3 merged: stack traversal to the closest hit, one ray per thread; `occlusion` is the
// any-hit twin. Separate entry points with a constant `any_hit`, so each is compiled for its
// case (a runtime flag cost up to 3.4x on the H100: bench-results/h100-session2).

@compute @workgroup_size(WG)
fn traverse_intersect(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    hits[i] = kd_trace(rays[i], false);
}

@compute @workgroup_size(WG)
fn occlusion(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    hits[i] = kd_trace(rays[i], true);
}
