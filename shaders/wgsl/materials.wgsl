// Stage 6, materials (integrator::materials): the continuation ray or termination
// (`continue_path`, vertex_steps.wgsl). Compaction follows.

fn kill(i: u32, path: PathState) {
    var p = path;
    p.flags = p.flags & ~PATH_ALIVE;
    paths[i] = p;
}

@compute @workgroup_size(WG)
fn materials(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    let path = paths[i];
    if (path.flags & PATH_ALIVE) == 0u {
        return;
    }
    let hit = hits[i];
    if hit.triangle == NO_HIT {
        kill(i, path);
        return;
    }
    let c = continue_path(path, make_vertex(rays[i], hit));
    if !c.ok {
        kill(i, path);
        return;
    }
    rays[i] = c.ray;
    paths[i] = c.path;
}
