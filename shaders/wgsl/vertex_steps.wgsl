// The per-vertex work of stages 4 and 6, shared by the separate kernels (`shadow`,
// `materials`), the fused kernels (`bounce_tail`, `bounce_tail_hybrid`) and the tail kernels,
// so all run the same arithmetic (integrator::shadow and integrator::materials); and the fused
// kernels' compacting append.

struct ShadowMask {
    // Bit k: light sample k is unoccluded.
    mask: u32,
    // Shadow rays traced.
    traced: u32,
}

// Stage 4 at vertex `v` of a live path that hit something: its light samples, traced for
// occlusion (any hit).
fn shadow_mask(path: PathState, v: Vertex) -> ShadowMask {
    return shadow_mask_part(path, v, 0u, 1u);
}

// The light samples `first`, `first + stride`, … of `shadow_mask` alone (bits at their sample
// numbers), so that `stride` threads can trace a vertex's samples side by side and OR their
// masks.
fn shadow_mask_part(path: PathState, v: Vertex, first: u32, stride: u32) -> ShadowMask {
    var out = ShadowMask(0u, 0u);
    if does_nee(path, v.material) {
        let n = min(path_shadow_rays(path), 32u);
        for (var k = first; k < n; k += stride) {
            let s = nee_sample(path.rng_key, path.bounce, k, v);
            if s.ok {
                out.traced += 1u;
                if kd_trace(s.ray, true).triangle == NO_HIT {
                    out.mask = out.mask | (1u << k);
                }
            }
        }
    }
    return out;
}

struct Continuation {
    // The path goes on with `ray` (otherwise it ends here with its radiance).
    ok: bool,
    path: PathState,
    ray: Ray,
}

// Stage 6 at vertex `v` of a live path that hit something: BSDF sampling of the continuation
// ray, Russian roulette (from rr_depth, q = min(max(β)·η², 0.95)), termination at max_depth or
// after a cache answer.
fn continue_path(path_in: PathState, v: Vertex) -> Continuation {
    var path = path_in;
    var out = Continuation(false, path, Ray(vec3<f32>(0.0), 0.0, vec3<f32>(0.0, 0.0, 1.0), 0.0));
    if path.bounce + 1u >= frame.max_depth || (path.flags & PATH_CACHED) != 0u {
        return out;
    }
    let key = path.rng_key;
    let b = path.bounce;
    let u = vec3<f32>(rng_get(key, b, DIM_BSDF0), rng_get(key, b, DIM_BSDF1), rng_get(key, b, DIM_BSDF2));
    let bs = bsdf_sample(v.material, v.wo, u);
    if !bs.ok {
        return out;
    }
    let wi = normalize3(to_world(v.frame, bs.wi));
    var beta = path.throughput * bs.weight;
    let eta = path.eta * bs.eta;
    if path.bounce + 1u >= frame.rr_depth {
        let q = fmin(max_element(beta) * eta * eta, 0.95);
        if !(q > 0.0) || rng_get(key, b, DIM_ROULETTE) >= q {
            return out;
        }
        beta = beta / q;
    }
    if !(max_element(beta) > 0.0) || !is_finite3(beta) {
        return out;
    }
    let side = select(-v.sp.ng, v.sp.ng, dot3(wi, v.sp.ng) >= 0.0);
    out.ray = Ray(offset_ray_origin_bounded(v.sp.p, v.sp.p_err, side), 0.0, wi, f_inf());
    path.throughput = beta;
    path.eta = eta;
    path.bsdf_pdf = bs.pdf;
    // A gather path stays one (PATH_GATHER); every other flag is per vertex.
    path.flags = (path.flags & PATH_GATHER) | select(PATH_ALIVE, PATH_ALIVE | PATH_SPECULAR, bs.delta);
    path.bounce += 1u;
    out.path = path;
    out.ok = true;
    return out;
}

// The end of a path that a tail kernel (bounce_finish, bounce_finish_hybrid) ran to its end in
// one thread: its radiance by path id, and the rays it traced counted as the bounce-by-bounce
// loop counts them (`continued` continuation rays as compact_finish adds them, `shadow` shadow
// rays as bounce_tail does).
fn end_tail_lane(path: PathState, continued: u32, shadow: u32) {
    if path.id < arrayLength(&results) {
        results[path.id] = path_result(path);
    }
    if continued > 0u {
        atomicAdd(&ctrl[CTRL_RAYS], continued);
    }
    if shadow > 0u {
        atomicAdd(&ctrl[CTRL_SHADOW], shadow);
    }
}

// ---- the fused kernels' compacting append ----
// A fused bounce kernel (bounce_tail, bounce_tail_hybrid) runs stages 4–6 of one lane, then
// appends the surviving lanes to the other half of the ping-pong buffers, in lane order within
// the workgroup (a WG-wide scan) and one atomic per workgroup for its base.

var<workgroup> tail_scan: array<u32, WG>;
var<workgroup> tail_base: u32;
var<workgroup> tail_shadow: atomic<u32>;

// Inclusive Hillis–Steele scan of `v` over the workgroup.
fn tail_inclusive_scan(lid: u32, v: u32) -> u32 {
    tail_scan[lid] = v;
    workgroupBarrier();
    for (var off = 1u; off < WG; off = off * 2u) {
        var add = 0u;
        if lid >= off {
            add = tail_scan[lid - off];
        }
        workgroupBarrier();
        tail_scan[lid] = tail_scan[lid] + add;
        workgroupBarrier();
    }
    return tail_scan[lid];
}

struct TailOut {
    keep: bool,
    path: PathState,
    ray: Ray,
    traced: u32,
}

// Call first in a fused kernel, from uniform control flow.
fn begin_tail_group(lid: u32) {
    if lid == 0u {
        atomicStore(&tail_shadow, 0u);
    }
}

// The end of a fused kernel, from uniform control flow: lane `lid`'s `out` appended when it
// continues, otherwise its radiance written by path id (when `live`); its shadow rays counted
// once per workgroup. CTRL_NEXT must be 0 before the first workgroup runs; compact_finish
// publishes it.
fn append_tail_lane(lid: u32, live: bool, out: TailOut) {
    let flag = select(0u, 1u, out.keep);
    let inclusive = tail_inclusive_scan(lid, flag);
    if lid == WG - 1u && inclusive > 0u {
        tail_base = atomicAdd(&ctrl[CTRL_NEXT], inclusive);
    }
    if out.traced > 0u {
        atomicAdd(&tail_shadow, out.traced);
    }
    workgroupBarrier();
    if out.keep {
        let dst = tail_base + inclusive - 1u;
        paths_out[dst] = out.path;
        rays_out[dst] = out.ray;
    } else if live && out.path.id < arrayLength(&results) {
        results[out.path.id] = path_result(out.path);
    }
    if lid == 0u {
        let t = atomicLoad(&tail_shadow);
        if t > 0u {
            atomicAdd(&ctrl[CTRL_SHADOW], t);
        }
    }
}
