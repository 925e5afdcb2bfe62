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
    let origin = offset_ray_origin(v.sp.p, side);
    let target_p = offset_ray_origin(point, normal);
    let ray = Ray(origin, 0.0, target_p - origin, next_down(1.0));
    return NeeSample(true, ray, wi, le * (cos_y / (dist2 * pdf_area)), pdf_area * dist2 / cos_y);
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
