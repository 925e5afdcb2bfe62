// Materials (candela_core::bsdf): Lambert, GGX conductor, mirror, smooth and rough dielectric,
// in the local frame (normal = +z). Kinds a scene does not use are compiled out through the
// HAS_* pipeline constants.

const KIND_LAMBERT: u32 = 0u;
const KIND_CONDUCTOR: u32 = 1u;
const KIND_MIRROR: u32 = 2u;
const KIND_GLASS: u32 = 3u;
const KIND_ROUGH_GLASS: u32 = 4u;
const F32_MIN_POSITIVE: f32 = 1.17549435e-38;

struct BsdfEval {
    value: vec3<f32>,
    pdf: f32,
}

struct BsdfSample {
    ok: bool,
    wi: vec3<f32>,
    weight: vec3<f32>,
    pdf: f32,
    delta: bool,
    eta: f32,
}

fn bsdf_zero() -> BsdfEval {
    return BsdfEval(vec3<f32>(0.0), 0.0);
}

fn no_sample() -> BsdfSample {
    return BsdfSample(false, vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, 1.0);
}

// MaterialKind::from_u32(k).is_delta().
fn kind_is_delta(k: u32) -> bool {
    return k == KIND_MIRROR || k == KIND_GLASS;
}

// ---- GGX (bsdf::ggx) ----

fn ggx_d(m: vec3<f32>, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let t = (m.x * m.x + m.y * m.y) + a2 * m.z * m.z;
    let value = a2 / (PI * t * t);
    return select(0.0, value, m.z > 0.0);
}

fn ggx_root(v: vec3<f32>, alpha: f32) -> f32 {
    return sqrt(v.z * v.z + alpha * alpha * (v.x * v.x + v.y * v.y));
}

fn ggx_g1_over_cos(v: vec3<f32>, alpha: f32) -> f32 {
    return 2.0 / (abs(v.z) + ggx_root(v, alpha));
}

fn ggx_g1(v: vec3<f32>, m: vec3<f32>, alpha: f32) -> f32 {
    let value = abs(v.z) * ggx_g1_over_cos(v, alpha);
    return select(0.0, value, dot3(v, m) * v.z > 0.0);
}

fn ggx_sample_vndf(wo: vec3<f32>, alpha: f32, u1: f32, u2: f32) -> vec3<f32> {
    let vh = normalize3(vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z));
    let l2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if l2 > 0.0 {
        t1 = vec3<f32>(-vh.y, vh.x, 0.0) * (1.0 / sqrt(l2));
    }
    let t2 = cross3(vh, t1);
    let r = sqrt(u1);
    let phi = TAU * u2;
    let p1 = r * cos(phi);
    let p2a = r * sin(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(fmax(1.0 - p1 * p1, 0.0)) + s * p2a;
    let nh = (t1 * p1 + t2 * p2) + vh * sqrt(fmax(1.0 - p1 * p1 - p2 * p2, 0.0));
    return normalize3(vec3<f32>(alpha * nh.x, alpha * nh.y, fmax(nh.z, 0.0)));
}

fn ggx_vndf_pdf(wo: vec3<f32>, m: vec3<f32>, alpha: f32) -> f32 {
    return ggx_g1_over_cos(wo, alpha) * fmax(dot3(wo, m), 0.0) * ggx_d(m, alpha);
}

fn ggx_reflect(v: vec3<f32>, m: vec3<f32>) -> vec3<f32> {
    return m * (2.0 * dot3(v, m)) - v;
}

// ---- Lambert ----

fn lambert_eval(albedo: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> BsdfEval {
    let s = select(1.0, -1.0, wo.z < 0.0);
    let cos_o = wo.z * s;
    let cos_i = wi.z * s;
    if cos_o <= 0.0 || cos_i <= 0.0 {
        return bsdf_zero();
    }
    let pdf = cos_i * FRAC_1_PI;
    return BsdfEval(albedo * pdf, pdf);
}

fn lambert_sample(albedo: vec3<f32>, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    if wo.z == 0.0 {
        return no_sample();
    }
    let s = select(1.0, -1.0, wo.z < 0.0);
    let local = cosine_hemisphere(u.x, u.y);
    return BsdfSample(true, vec3<f32>(local.x, local.y, local.z * s), albedo, local.z * FRAC_1_PI, false, 1.0);
}

// ---- Conductor ----

fn conductor_eval(albedo: vec3<f32>, alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> BsdfEval {
    let s = select(1.0, -1.0, wo.z < 0.0);
    let o = vec3<f32>(wo.x, wo.y, wo.z * s);
    let i = vec3<f32>(wi.x, wi.y, wi.z * s);
    if o.z <= 0.0 || i.z <= 0.0 {
        return bsdf_zero();
    }
    let h = normalize3(o + i);
    let pdf = ggx_g1_over_cos(o, alpha) * ggx_d(h, alpha) * 0.25;
    let g1_i = ggx_g1(i, h, alpha);
    let value = albedo * (pdf * g1_i);
    if pdf > 0.0 && g1_i > 0.0 && dot3(o, h) > 0.0 {
        return BsdfEval(value, pdf);
    }
    return bsdf_zero();
}

fn conductor_sample(albedo: vec3<f32>, alpha: f32, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    let s = select(1.0, -1.0, wo.z < 0.0);
    let o = vec3<f32>(wo.x, wo.y, wo.z * s);
    if o.z <= 0.0 {
        return no_sample();
    }
    let m = ggx_sample_vndf(o, alpha, u.x, u.y);
    let i = ggx_reflect(o, m);
    let pdf = ggx_g1_over_cos(o, alpha) * ggx_d(m, alpha) * 0.25;
    let g1_i = ggx_g1(i, m, alpha);
    if pdf <= 0.0 || g1_i <= 0.0 || dot3(o, m) <= 0.0 {
        return no_sample();
    }
    return BsdfSample(true, vec3<f32>(i.x, i.y, i.z * s), albedo * g1_i, pdf, false, 1.0);
}

// ---- Mirror ----

fn mirror_sample(albedo: vec3<f32>, wo: vec3<f32>) -> BsdfSample {
    if wo.z == 0.0 {
        return no_sample();
    }
    return BsdfSample(true, vec3<f32>(-wo.x, -wo.y, wo.z), albedo, 1.0, true, 1.0);
}

// ---- Dielectrics ----

// bsdf::fresnel: (F, cos θ_t).
fn fresnel(cos_o: f32, eta: f32) -> vec2<f32> {
    let inv = 1.0 / eta;
    let inv2 = inv * inv;
    let cos_t2 = inv2 * (cos_o * cos_o) + (1.0 - inv2);
    let cos_t = sqrt(fmax(cos_t2, 0.0));
    let rs = (cos_o - eta * cos_t) / fmax(cos_o + eta * cos_t, F32_MIN_POSITIVE);
    let rp = (eta * cos_o - cos_t) / fmax(eta * cos_o + cos_t, F32_MIN_POSITIVE);
    let f = fmin(0.5 * (rs * rs + rp * rp), 1.0);
    if cos_t2 < 0.0 {
        return vec2<f32>(1.0, 0.0);
    }
    return vec2<f32>(f, cos_t);
}

fn relative_eta(ior: f32, wo: vec3<f32>) -> f32 {
    return select(ior, 1.0 / ior, wo.z < 0.0);
}

fn smooth_glass_sample(ior: f32, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    let s = select(1.0, -1.0, wo.z < 0.0);
    let eta = relative_eta(ior, wo);
    let fc = fresnel(wo.z * s, eta);
    let reflect = u.z < fc.x;
    let inv = 1.0 / eta;
    var wi = vec3<f32>(-inv * wo.x, -inv * wo.y, -s * fc.y);
    if reflect {
        wi = vec3<f32>(-wo.x, -wo.y, wo.z);
    }
    let w = select(inv * inv, 1.0, reflect);
    return BsdfSample(true, wi, vec3<f32>(w), 1.0, true, select(eta, 1.0, reflect));
}

// (P(lobe), Jacobian, radiance scale) of a rough-dielectric configuration.
fn dielectric_lobe(reflect: bool, f: f32, eta: f32, om: f32, im: f32) -> vec3<f32> {
    let denom = om + eta * im;
    if reflect {
        return vec3<f32>(f, 0.25 / om, 1.0);
    }
    return vec3<f32>(1.0 - f, eta * eta * abs(im) / (denom * denom), 1.0 / (eta * eta));
}

fn rough_glass_eval(ior: f32, alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> BsdfEval {
    if ior == 1.0 {
        return bsdf_zero();
    }
    let s = select(1.0, -1.0, wo.z < 0.0);
    let o = wo * s;
    let i = wi * s;
    if o.z <= 0.0 || i.z == 0.0 {
        return bsdf_zero();
    }
    let eta = relative_eta(ior, wo);
    let reflect = i.z > 0.0;
    let h = o + i * select(eta, 1.0, reflect);
    let m = normalize3(h) * select(1.0, -1.0, h.z < 0.0);
    let om = dot3(o, m);
    let im = dot3(i, m);
    if om <= 0.0 || im * i.z <= 0.0 {
        return bsdf_zero();
    }
    let fc = fresnel(om, eta);
    let lobe = dielectric_lobe(reflect, fc.x, eta, om, im);
    let pdf = lobe.x * ggx_vndf_pdf(o, m, alpha) * lobe.y;
    let g1_i = abs(i.z) * ggx_g1_over_cos(i, alpha);
    let value = pdf * g1_i * lobe.z;
    if pdf > 0.0 && value > 0.0 {
        return BsdfEval(vec3<f32>(value), pdf);
    }
    return bsdf_zero();
}

fn rough_glass_sample(ior: f32, alpha: f32, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    if ior == 1.0 {
        return BsdfSample(true, -wo, vec3<f32>(1.0), 1.0, true, 1.0);
    }
    let s = select(1.0, -1.0, wo.z < 0.0);
    let o = wo * s;
    if o.z <= 0.0 {
        return no_sample();
    }
    let eta = relative_eta(ior, wo);
    let m = ggx_sample_vndf(o, alpha, u.x, u.y);
    let om = dot3(o, m);
    if om <= 0.0 {
        return no_sample();
    }
    let fc = fresnel(om, eta);
    let reflect = u.z < fc.x;
    let inv = 1.0 / eta;
    var i = m * (om * inv - fc.y) - o * inv;
    if reflect {
        i = ggx_reflect(o, m);
    }
    let im = dot3(i, m);
    let lobe = dielectric_lobe(reflect, fc.x, eta, om, im);
    let pdf = lobe.x * ggx_vndf_pdf(o, m, alpha) * lobe.y;
    let g1_i = ggx_g1(i, m, alpha);
    if is_nan_f(pdf) || pdf <= 0.0 || g1_i <= 0.0 {
        return no_sample();
    }
    return BsdfSample(true, i * s, vec3<f32>(g1_i * lobe.z), pdf, false, select(eta, 1.0, reflect));
}

// ---- Dispatch (bsdf::eval / bsdf::sample) ----

fn bsdf_eval(m: Material, wo: vec3<f32>, wi: vec3<f32>) -> BsdfEval {
    let k = m.kind;
    if HAS_GLOSSY && k == KIND_CONDUCTOR {
        return conductor_eval(m.albedo.xyz, m.alpha, wo, wi);
    }
    if k == KIND_MIRROR || k == KIND_GLASS {
        return bsdf_zero();
    }
    if HAS_GLASS && k == KIND_ROUGH_GLASS {
        return rough_glass_eval(m.ior, m.alpha, wo, wi);
    }
    return lambert_eval(m.albedo.xyz, wo, wi);
}

fn bsdf_sample(m: Material, wo: vec3<f32>, u: vec3<f32>) -> BsdfSample {
    let k = m.kind;
    if HAS_GLOSSY && k == KIND_CONDUCTOR {
        return conductor_sample(m.albedo.xyz, m.alpha, wo, u);
    }
    if HAS_MIRROR && k == KIND_MIRROR {
        return mirror_sample(m.albedo.xyz, wo);
    }
    if HAS_GLASS && k == KIND_GLASS {
        return smooth_glass_sample(m.ior, wo, u);
    }
    if HAS_GLASS && k == KIND_ROUGH_GLASS {
        return rough_glass_sample(m.ior, m.alpha, wo, u);
    }
    return lambert_sample(m.albedo.xyz, wo, u);
}
