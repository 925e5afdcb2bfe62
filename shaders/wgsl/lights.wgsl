// Emitter sampling (scene::lights::LightTable) and the integrator's next-event sample.

fn emitter(i: u32) -> EmitterEntry {
    let b = scene_info.emitter_base + 2u * i;
    return EmitterEntry(scene_u[b], bitcast<f32>(scene_u[b + 1u]));
}

// LightTable::select: the first entry with cdf > u (bisection).
fn light_select(u: f32) -> u32 {
    var lo = 0u;
    var hi = scene_info.emitter_count - 1u;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if emitter(mid).cdf > u {
            hi = mid;
        } else {
            lo = mid + 1u;
        }
    }
    return lo;
}

fn light_pdf_area(emission: vec3<f32>) -> f32 {
    return luminance(emission) * scene_info.bounds_min.w;
}

struct NeeSample {
    ok: bool,
    ray: Ray,
    wi: vec3<f32>,
    le_over_p: vec3<f32>,
    pdf: f32,
}

fn no_nee() -> NeeSample {
    return NeeSample(false, Ray(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0), vec3<f32>(0.0), vec3<f32>(0.0), 0.0);
}

// integrator::stages::shadow_target: the light end lifted past the point's error and 64ε of the
// ray's length (the triangle test's t error there).
fn shadow_target(point: vec3<f32>, err: f32, normal: vec3<f32>, dist: f32) -> vec3<f32> {
    return offset_ray_origin_bounded(point, fmax(err, 7.6293945e-6 * dist), normal);
}

// integrator::stages::nee_sample: light sample k of the vertex at `bounce`.
fn nee_sample(key: u32, bounce: u32, k: u32, v: Vertex) -> NeeSample {
    if scene_info.emitter_count == 0u {
        return no_nee();
    }
    let d = DIM_LIGHT + 3u * k;
    let u0 = rng_get(key, bounce, d);
    let u1 = rng_get(key, bounce, d + 1u);
    let u2 = rng_get(key, bounce, d + 2u);
    let e = emitter(light_select(u0));
    let t = tris[e.triangle];
    let a = t.p0.xyz;
    let b = t.p1.xyz;
    let c = t.p2.xyz;
    let bary = uniform_triangle(u1, u2);
    let point = (a * bary.x + b * bary.y) + c * bary.z;
    let normal = normalize_or(cross3(b - a, c - a), vec3<f32>(0.0));
    let le = load_material(tri_material(e.triangle)).emission.xyz;
    let pdf_area = light_pdf_area(le);
    let to = point - v.sp.p;
    let dist2 = dot3(to, to);
    if !(dist2 > 0.0) || !is_finite_f(dist2) {
        return no_nee();
    }
    let dist = sqrt(dist2);
    let wi = to / dist;
    let cos_y = -dot3(normal, wi);
    if cos_y <= 0.0 {
        return no_nee();
    }
    let side = select(-v.sp.ng, v.sp.ng, dot3(wi, v.sp.ng) >= 0.0);
    let origin = offset_ray_origin_bounded(v.sp.p, v.sp.p_err, side);
    let target_p = shadow_target(point, point_error_bound(a, b, c), normal, dist);
    let ray = Ray(origin, 0.0, target_p - origin, next_down(1.0));
    return NeeSample(true, ray, wi, le * (cos_y / (dist2 * pdf_area)), pdf_area * dist2 / cos_y);
}

// integrator::path::path_shadow_rays.
fn path_shadow_rays(path: PathState) -> u32 {
    return select(frame.shadow_rays, GATHER_SHADOW_RAYS, (path.flags & PATH_GATHER) != 0u);
}

fn does_nee(path: PathState, m: Material) -> bool {
    return path.bounce + 1u < frame.max_depth && !kind_is_delta(m.kind) && scene_info.emitter_count > 0u;
}

fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if a2 + b2 > 0.0 {
        return a2 / (a2 + b2);
    }
    return 0.0;
}

// integrator::shade, emission: `l` plus the emission seen at the hit (one-sided, from the front
// face), MIS-weighted against light sampling unless the ray came from a delta lobe; a gather
// ray's first hit skips it (direct light is NEE's).
fn add_emission(l_in: vec3<f32>, path: PathState, ray: Ray, hit: Hit, v: Vertex) -> vec3<f32> {
    var l = l_in;
    if is_emissive(v.material) && (path.flags & PATH_GATHER_FIRST) == 0u {
        let d = ray.dir;
        let cos_y = -dot3(v.sp.ng, d) / length3(d);
        if cos_y > 0.0 {
            let le = v.material.emission.xyz;
            var w = 1.0;
            if (path.flags & PATH_SPECULAR) == 0u {
                let dist2 = hit.t * hit.t * dot3(d, d);
                let p_light = light_pdf_area(le) * dist2 / cos_y;
                w = power_heuristic(path.bsdf_pdf, f32(path_shadow_rays(path)) * p_light);
            }
            l += path.throughput * le * w;
        }
    }
    return l;
}

// integrator::shade, direct light: `l` plus the unoccluded light samples of `mask`, MIS-weighted
// against BSDF sampling, or at full weight at a vertex the cache answered (`full_weight`: its
// diffuse lobe is never BSDF-sampled).
fn add_direct(l_in: vec3<f32>, path: PathState, v: Vertex, mask: u32, full_weight: bool) -> vec3<f32> {
    var l = l_in;
    if mask != 0u && does_nee(path, v.material) {
        let n = f32(path_shadow_rays(path));
        let count = min(path_shadow_rays(path), 32u);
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
            var w = 1.0;
            if !full_weight {
                w = power_heuristic(n * s.pdf, e.pdf);
            }
            l += path.throughput * e.value * s.le_over_p * (w / n);
        }
    }
    return l;
}
