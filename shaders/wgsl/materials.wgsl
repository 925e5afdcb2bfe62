// Stage 6, materials (integrator::materials): BSDF sampling of the continuation ray, Russian
// roulette (from rr_depth, q = min(max(β)·η², 0.95)) and termination. Compaction follows.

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
    var path = paths[i];
    if (path.flags & PATH_ALIVE) == 0u {
        return;
    }
    let hit = hits[i];
    if hit.triangle == NO_HIT || path.bounce + 1u >= frame.max_depth || (path.flags & PATH_CACHED) != 0u {
        kill(i, path);
        return;
    }
    let v = make_vertex(rays[i], hit);
    let key = path.rng_key;
    let b = path.bounce;
    let u = vec3<f32>(rng_get(key, b, DIM_BSDF0), rng_get(key, b, DIM_BSDF1), rng_get(key, b, DIM_BSDF2));
    let bs = bsdf_sample(v.material, v.wo, u);
    if !bs.ok {
        kill(i, path);
        return;
    }
    let wi = normalize3(to_world(v.frame, bs.wi));
    var beta = path.throughput * bs.weight;
    let eta = path.eta * bs.eta;
    if path.bounce + 1u >= frame.rr_depth {
        let q = fmin(max_element(beta) * eta * eta, 0.95);
        if !(q > 0.0) || rng_get(key, b, DIM_ROULETTE) >= q {
            kill(i, path);
            return;
        }
        beta = beta / q;
    }
    if !(max_element(beta) > 0.0) || !is_finite3(beta) {
        kill(i, path);
        return;
    }
    let side = select(-v.sp.ng, v.sp.ng, dot3(wi, v.sp.ng) >= 0.0);
    rays[i] = Ray(offset_ray_origin(v.sp.p, side), 0.0, wi, f_inf());
    path.throughput = beta;
    path.eta = eta;
    path.bsdf_pdf = bs.pdf;
    // A gather path stays one (PATH_GATHER); every other flag is per vertex.
    path.flags = (path.flags & PATH_GATHER) | select(PATH_ALIVE, PATH_ALIVE | PATH_SPECULAR, bs.delta);
    path.bounce += 1u;
    paths[i] = path;
}
