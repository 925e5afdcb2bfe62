// Stage 5, shading (integrator::shade): emission seen at the hit (MIS-weighted against light
// sampling) and the direct light of the unoccluded shadow samples.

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
    let mask = masks[i];
    let v = make_vertex(ray, hit);
    let beta = path.throughput;
    var l = path.radiance;
    if is_emissive(v.material) && (path.flags & PATH_GATHER_FIRST) == 0u {
        let d = ray.dir;
        let cos_y = -dot3(v.sp.ng, d) / length3(d);
        if cos_y > 0.0 {
            let le = v.material.emission.xyz;
            var w = 1.0;
            if (path.flags & PATH_SPECULAR) == 0u {
                let dist2 = hit.t * hit.t * dot3(d, d);
                let p_light = light_pdf_area(le) * dist2 / cos_y;
                w = power_heuristic(path.bsdf_pdf, f32(frame.shadow_rays) * p_light);
            }
            l += beta * le * w;
        }
    }
    if mask != 0u && does_nee(path, v.material) {
        let n = f32(frame.shadow_rays);
        let count = min(frame.shadow_rays, 32u);
        for (var k = 0u; k < count; k++) {
            if (mask & (1u << k)) == 0u {
                continue;
            }
            let s = nee_sample(path.rng_key, path.bounce, k, v);
            if !s.ok {
                continue;
            }
            let e = bsdf_eval(v.material, v.wo, to_local(v.frame, s.wi));
            if e.value.x == 0.0 && e.value.y == 0.0 && e.value.z == 0.0 {
                continue;
            }
            let w = power_heuristic(n * s.pdf, e.pdf);
            l += beta * e.value * s.le_over_p * (w / n);
        }
    }
    path.radiance = l;
    paths[i] = path;
}
