// Stage 2 (split): the next non-empty leaves of every unresolved ray (leaf_list::traverse_leaves).

// Fresh trace state for every lane's new ray; its hit starts as a miss (rays that are invalid
// start resolved and keep it).
@compute @workgroup_size(WG)
fn trace_init(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    trace_states[i] = trace_state_new(rays[i], trace_any_hit());
    hits[i] = miss_hit();
}

@compute @workgroup_size(WG)
fn traverse(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    var st = trace_states[i];
    if st.done != 0u {
        return;
    }
    var list: LeafList;
    traverse_leaves(rays[i], &st, &list);
    trace_states[i] = st;
    leaf_lists[i] = list;
}
