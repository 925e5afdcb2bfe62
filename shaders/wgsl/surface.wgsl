// Scene access: materials, triangle materials and the local geometry at a hit
// (PreparedScene::surface and the integrator's vertex).

fn load_material(i: u32) -> Material {
    let a = scene_f[3u * i];
    return Material(bitcast<u32>(a.x), a.y, a.z, 0u, scene_f[3u * i + 1u], scene_f[3u * i + 2u]);
}

fn tri_material(t: u32) -> u32 {
    return scene_u[scene_info.tri_material_base + t];
}

fn is_emissive(m: Material) -> bool {
    return m.emission.x > 0.0 || m.emission.y > 0.0 || m.emission.z > 0.0;
}

struct SurfacePoint {
    p: vec3<f32>,
    // Bound on each coordinate's rounding error (geometry::point_error_bound).
    p_err: f32,
    ng: vec3<f32>,
    ns: vec3<f32>,
    material: u32,
}

fn surface(tri: u32, u: f32, v: f32) -> SurfacePoint {
    let t = tris[tri];
    let a = t.p0.xyz;
    let b = t.p1.xyz;
    let c = t.p2.xyz;
    let w = 1.0 - u - v;
    let p = (a * w + b * u) + c * v;
    let ng = normalize_or(cross3(b - a, c - a), vec3<f32>(0.0, 0.0, 1.0));
    var ns = ng;
    if HAS_NORMALS && scene_info.normals_base != NO_HIT {
        let base = scene_info.normals_base + 3u * tri;
        let n0 = scene_f[base];
        if n0.w > 0.0 {
            let s = (n0.xyz * w + scene_f[base + 1u].xyz * u) + scene_f[base + 2u].xyz * v;
            ns = normalize_or(s, ng);
        }
    }
    return SurfacePoint(p, point_error_bound(a, b, c), ng, ns, tri_material(tri));
}

struct Vertex {
    sp: SurfacePoint,
    frame: Frame,
    wo: vec3<f32>,
    material: Material,
}

fn make_vertex(ray: Ray, hit: Hit) -> Vertex {
    let sp = surface(hit.triangle, hit.u, hit.v);
    let fr = frame_new(sp.ns);
    let wo_world = -normalize3(ray.dir);
    return Vertex(sp, fr, to_local(fr, wo_world), load_material(sp.material));
}
