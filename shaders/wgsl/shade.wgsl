// Stage 5, shading (integrator::shade, pt mode and hybrid mode without a cache): emission seen
// at the hit (MIS-weighted against light sampling) and the direct light of the unoccluded shadow
// samples (`add_emission`, `add_direct` in lights.wgsl). The hybrid mode's variant with cache
// lookups is `shade_hybrid` (hybrid.wgsl).

@compute @workgroup_size(WG)
fn shade(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    var path = paths[i];
    let hit = hits[i];
    if (path.flags & PATH_ALIVE) == 0u || hit.triangle == NO_HIT {
        return;
    }
    let ray = rays[i];
    let v = make_vertex(ray, hit);
    let l = add_emission(path.radiance, path, ray, hit, v);
    path.radiance = add_direct(l, path, v, masks[i], false);
    paths[i] = path;
}
