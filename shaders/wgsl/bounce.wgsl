// Stages 4–6 fused for the indirect bounce loop (pt mode, the GPU twin of the CPU device's
// fused `run_bounces`): shadow, shade and materials of one lane in one thread from one surface
// point (the steps of vertex_steps.wgsl), then the surviving lanes are appended to the other
// half of the ping-pong buffers (vertex_steps.wgsl's append_tail_lane).
// Workgroups land in the order they finish; no result depends on it, since every path writes
// its radiance by path id. The arithmetic is `shadow`, `shade` and `materials`' own, so the
// image is bit for bit that of the stage-by-stage loop.

// Shadow, shade and materials of one live lane; `keep` says whether the path continues with
// `ray`, otherwise `path.radiance` is final.
fn bounce_lane(path_in: PathState, ray: Ray, hit: Hit) -> TailOut {
    var path = path_in;
    var out = TailOut(false, path, ray, 0u);
    if hit.triangle == NO_HIT {
        return out;
    }
    let v = make_vertex(ray, hit);
    // Stage 4: the light samples, traced for occlusion.
    let sm = shadow_mask(path, v);
    out.traced = sm.traced;
    // Stage 5: emission and direct light.
    let l = add_emission(path.radiance, path, ray, hit, v);
    path.radiance = add_direct(l, path, v, sm.mask, false);
    out.path = path;
    // Stage 6: the continuation ray, or termination.
    let c = continue_path(path, v);
    if c.ok {
        out.keep = true;
        out.path = c.path;
        out.ray = c.ray;
    }
    return out;
}

// CTRL_NEXT must be 0 before the first workgroup runs; `compact_finish` publishes it.
@compute @workgroup_size(WG)
fn bounce_tail(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let i = lane_index(gid, nwg, WG);
    begin_tail_group(lid);
    var out: TailOut;
    out.keep = false;
    out.traced = 0u;
    let live = i < lane_count();
    if live {
        let path = paths[i];
        out.path = path;
        if (path.flags & PATH_ALIVE) != 0u {
            out = bounce_lane(path, rays[i], hits[i]);
        }
    }
    append_tail_lane(lid, live, out);
}

// The tail of the indirect bounce loop: once few paths are left, each live lane runs its path to
// the end in one thread (trace, then bounce_lane, until it stops), so the last bounces do not
// each pay the launch and barrier latency of a bounce's dispatches. The lanes stay where they
// are (no compaction); every path writes its radiance by path id when it ends, and the rays are
// counted as compact_finish and bounce_tail count them (continuations, shadow rays). The
// arithmetic is bounce_tail's and the traversal traverse_intersect's, so the image is bit for
// bit that of the bounce-by-bounce loop. Afterwards the lane count must be set to 0
// (compact_finish with CTRL_NEXT cleared).
@compute @workgroup_size(WG)
fn bounce_finish(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = lane_index(gid, nwg, WG);
    if i >= lane_count() {
        return;
    }
    var path = paths[i];
    if (path.flags & PATH_ALIVE) == 0u {
        return;
    }
    var ray = rays[i];
    var continued = 0u;
    var shadow = 0u;
    // continue_path ends every path by max_depth; the bound only makes that visible.
    for (var b = 0u; b <= frame.max_depth; b++) {
        let out = bounce_lane(path, ray, kd_trace(ray, false));
        shadow += out.traced;
        path = out.path;
        if !out.keep {
            break;
        }
        ray = out.ray;
        continued += 1u;
    }
    end_tail_lane(path, continued, shadow);
}
