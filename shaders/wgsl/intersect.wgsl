// Stage 3 (split): test the collected leaves (leaf_list::intersect_leaves); unresolved rays are
// counted in CTRL_PENDING and go back to traversal.

@compute @workgroup_size(WG)
fn intersect(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    var st = trace_states[i];
    if st.done != 0u {
        return;
    }
    if intersect_leaves(rays[i], &st, leaf_lists[i]) {
        hits[i] = trace_state_hit(st);
    } else {
        atomicAdd(&ctrl[CTRL_PENDING], 1u);
    }
    trace_states[i] = st;
}
