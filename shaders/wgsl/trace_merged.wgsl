// Stages 2+3 merged: stack traversal to the closest hit (or any hit, `trace_any_hit`), one ray
// per thread.

@compute @workgroup_size(WG)
fn traverse_intersect(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    hits[i] = kd_trace(rays[i], trace_any_hit());
}
