//! The perspective camera: vertical field of view, thin lens, shutter interval, optional linear
//! camera motion (motion blur).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::math;

/// A look-at perspective camera (Mitsuba's `perspective`/`thinlens` semantics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (at shutter open).
    pub eye: Vec3,
    /// Point looked at (at shutter open).
    pub look_at: Vec3,
    /// Up vector.
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub vfov_deg: f32,
    /// Lens radius; 0 is a pinhole.
    pub aperture_radius: f32,
    /// Distance to the plane in focus (used when `aperture_radius > 0`).
    pub focus_distance: f32,
    /// Shutter interval `[open, close]`; each path draws one time in it.
    pub shutter: [f32; 2],
    /// Eye and look-at at shutter close, for a moving camera; `None` for a static one.
    pub motion: Option<(Vec3, Vec3)>,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 1.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            vfov_deg: 45.0,
            aperture_radius: 0.0,
            focus_distance: 1.0,
            shutter: [0.0, 0.0],
            motion: None,
        }
    }
}

impl Camera {
    /// True when the camera needs a lens sample.
    pub fn has_depth_of_field(&self) -> bool {
        self.aperture_radius > 0.0
    }
    /// True when the camera moves while the shutter is open.
    pub fn has_motion(&self) -> bool {
        self.shutter[1] > self.shutter[0]
            && self
                .motion
                .is_some_and(|(e, l)| e != self.eye || l != self.look_at)
    }

    /// The GPU-ready frame for an image of `width`×`height` pixels.
    pub fn frame(&self, width: u32, height: u32) -> CameraFrame {
        let (eye1, look1) = self.motion.unwrap_or((self.eye, self.look_at));
        let basis = |eye: Vec3, look: Vec3| {
            let w = (eye - look).normalize_or(Vec3::Z); // camera looks down -w
            let u = self.up.cross(w).normalize_or(Vec3::X);
            let v = w.cross(u);
            (u, v, w)
        };
        let (u0, v0, w0) = basis(self.eye, self.look_at);
        let (u1, v1, w1) = basis(eye1, look1);
        let tan_half = math::tan(self.vfov_deg.to_radians() * 0.5);
        let moving = self.has_motion();
        CameraFrame {
            eye0: self.eye.extend(tan_half).to_array(),
            u0: u0.extend(width as f32 / height as f32).to_array(),
            v0: v0.extend(self.aperture_radius).to_array(),
            w0: w0.extend(self.focus_distance).to_array(),
            eye1: eye1.extend(self.shutter[0]).to_array(),
            u1: u1.extend(self.shutter[1]).to_array(),
            v1: v1.extend(if moving { 1.0 } else { 0.0 }).to_array(),
            w1: w1.extend(0.0).to_array(),
            size: [width, height, 0, 0],
        }
    }
}

/// The camera as the ray-generation stage sees it (144 bytes, mirrors `CameraFrame` in WGSL).
///
/// `eye0.w` = tan(vfov/2), `u0.w` = aspect, `v0.w` = lens radius, `w0.w` = focus distance,
/// `eye1.w`/`u1.w` = shutter open/close, `v1.w` = 1 when the camera moves. `*1` are the pose at
/// shutter close (equal to `*0` for a static camera).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CameraFrame {
    /// Eye at open; w: tan(vfov/2).
    pub eye0: [f32; 4],
    /// Right axis at open; w: aspect ratio.
    pub u0: [f32; 4],
    /// Up axis at open; w: lens radius.
    pub v0: [f32; 4],
    /// Backward axis at open; w: focus distance.
    pub w0: [f32; 4],
    /// Eye at close; w: shutter open.
    pub eye1: [f32; 4],
    /// Right axis at close; w: shutter close.
    pub u1: [f32; 4],
    /// Up axis at close; w: 1 if moving.
    pub v1: [f32; 4],
    /// Backward axis at close.
    pub w1: [f32; 4],
    /// Image width, height.
    pub size: [u32; 4],
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

impl CameraFrame {
    /// The primary ray through film point `(fx, fy)` (pixels, y down, fractional) with lens
    /// sample `lens` in [0,1)² and shutter sample `time_u` in [0,1). Returns (origin, unit
    /// direction, time).
    pub fn generate(&self, fx: f32, fy: f32, lens: [f32; 2], time_u: f32) -> (Vec3, Vec3, f32) {
        let (w, h) = (self.size[0] as f32, self.size[1] as f32);
        let tan_half = self.eye0[3];
        let aspect = self.u0[3];
        let x = (2.0 * fx / w - 1.0) * tan_half * aspect;
        let y = (1.0 - 2.0 * fy / h) * tan_half;
        let d_cam = Vec3::new(x, y, -1.0);
        let time = self.eye1[3] + (self.u1[3] - self.eye1[3]) * time_u;
        let (eye, u, v, wv) = if self.v1[3] > 0.0 {
            let s = if self.u1[3] > self.eye1[3] {
                (time - self.eye1[3]) / (self.u1[3] - self.eye1[3])
            } else {
                0.0
            };
            let lerp = |a: [f32; 4], b: [f32; 4]| v3(a).lerp(v3(b), s);
            let u = lerp(self.u0, self.u1).normalize();
            let wv = lerp(self.w0, self.w1).normalize();
            (lerp(self.eye0, self.eye1), u, wv.cross(u), wv)
        } else {
            (v3(self.eye0), v3(self.u0), v3(self.v0), v3(self.w0))
        };
        let radius = self.v0[3];
        let (o_cam, dir_cam) = if radius > 0.0 {
            let p = crate::sampling::concentric_disk(lens[0], lens[1]) * radius;
            let focus = d_cam * self.w0[3]; // d_cam.z = -1, so this lies on z = -D
            let o = Vec3::new(p.x, p.y, 0.0);
            (o, (focus - o).normalize())
        } else {
            (Vec3::ZERO, d_cam.normalize())
        };
        let origin = eye + u * o_cam.x + v * o_cam.y + wv * o_cam.z;
        let dir = (u * dir_cam.x + v * dir_cam.y + wv * dir_cam.z).normalize();
        (origin, dir, time)
    }
}
