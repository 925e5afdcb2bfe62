// Stage 4, shadow (integrator::shadow): the light samples of each vertex, traced for occlusion
// (`shadow_mask`, vertex_steps.wgsl); the unoccluded ones form a bit mask.

var<workgroup> shadow_traced: atomic<u32>;

@compute @workgroup_size(WG)
fn shadow(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) lid: u32) {
    let i = lane_index(gid, nwg, WG);
    if lid == 0u {
        atomicStore(&shadow_traced, 0u);
    }
    workgroupBarrier();
    if i < lane_count() {
        let path = paths[i];
        let hit = hits[i];
        var mask = 0u;
        var traced = 0u;
        if (path.flags & PATH_ALIVE) != 0u && hit.triangle != NO_HIT {
            let sm = shadow_mask(path, make_vertex(rays[i], hit));
            mask = sm.mask;
            traced = sm.traced;
        }
        masks[i] = mask;
        if traced > 0u {
            atomicAdd(&shadow_traced, traced);
        }
    }
    workgroupBarrier();
    if lid == 0u {
        let t = atomicLoad(&shadow_traced);
        if t > 0u {
            atomicAdd(&ctrl[CTRL_SHADOW], t);
        }
    }
}
