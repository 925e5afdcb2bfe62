// The perspective camera (candela_core::scene::camera::CameraFrame::generate).

struct CameraSample {
    origin: vec3<f32>,
    dir: vec3<f32>,
    time: f32,
}

fn lerp3(a: vec3<f32>, b: vec3<f32>, s: f32) -> vec3<f32> {
    return a * (1.0 - s) + b * s;
}

fn camera_generate(cam: CameraFrame, fx: f32, fy: f32, lens: vec2<f32>, time_u: f32) -> CameraSample {
    let w = f32(cam.size.x);
    let h = f32(cam.size.y);
    let tan_half = cam.eye0.w;
    let aspect = cam.u0.w;
    let x = (2.0 * fx / w - 1.0) * tan_half * aspect;
    let y = (1.0 - 2.0 * fy / h) * tan_half;
    let d_cam = vec3<f32>(x, y, -1.0);
    let time = cam.eye1.w + (cam.u1.w - cam.eye1.w) * time_u;
    var eye = cam.eye0.xyz;
    var u = cam.u0.xyz;
    var v = cam.v0.xyz;
    var wv = cam.w0.xyz;
    if HAS_MOTION && cam.v1.w > 0.0 {
        var s = 0.0;
        if cam.u1.w > cam.eye1.w {
            s = (time - cam.eye1.w) / (cam.u1.w - cam.eye1.w);
        }
        u = normalize3(lerp3(cam.u0.xyz, cam.u1.xyz, s));
        wv = normalize3(lerp3(cam.w0.xyz, cam.w1.xyz, s));
        eye = lerp3(cam.eye0.xyz, cam.eye1.xyz, s);
        v = cross3(wv, u);
    }
    let radius = cam.v0.w;
    var o_cam = vec3<f32>(0.0);
    var dir_cam: vec3<f32>;
    if HAS_DOF && radius > 0.0 {
        let p = concentric_disk(lens.x, lens.y) * radius;
        let focus = d_cam * cam.w0.w;
        o_cam = vec3<f32>(p.x, p.y, 0.0);
        dir_cam = normalize3(focus - o_cam);
    } else {
        dir_cam = normalize3(d_cam);
    }
    let origin = ((eye + u * o_cam.x) + v * o_cam.y) + wv * o_cam.z;
    let dir = normalize3((u * dir_cam.x + v * dir_cam.y) + wv * dir_cam.z);
    return CameraSample(origin, dir, time);
}
