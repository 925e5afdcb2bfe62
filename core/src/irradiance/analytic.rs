//! An analytic scene to test and benchmark the cache without a renderer: shapes ray-cast in
//! closed form, each with a constant outgoing radiance that stands in for the indirect field.

use alloc::vec::Vec;

use glam::Vec3;

use super::gbuffer::{raycast, raycast_gbuffer, AnalyticCamera, AnalyticShape, GBufferTexel};
use super::placement::CachePoint;
use super::record::GatherSample;
use super::stratify::{jitter, Stratification};
use crate::math;

/// Shapes, the radiance each one sends toward any gather ray, and a camera.
#[derive(Clone, Debug)]
pub struct AnalyticScene {
    /// The shapes.
    pub shapes: Vec<AnalyticShape>,
    /// Outgoing radiance of each shape (same order).
    pub radiance: Vec<Vec3>,
    /// Radiance of a miss.
    pub background: Vec3,
    /// The camera of [`AnalyticScene::gbuffer`].
    pub camera: AnalyticCamera,
}

impl AnalyticScene {
    /// A Cornell-box-like room `[0,1]³` (y up, open toward +z) with a red left and a green right
    /// wall, a rotated tall box, a sphere, and a small mirror (non-diffuse: invalid in the
    /// G-buffer) on the back wall, seen through the opening.
    pub fn cornell() -> AnalyticScene {
        let mut shapes = Vec::new();
        let mut radiance = Vec::new();
        let mut quad = |o: Vec3, u: Vec3, v: Vec3, l: Vec3, diffuse: bool| {
            shapes.push(AnalyticShape::Quad {
                origin: o,
                u,
                v,
                diffuse,
            });
            radiance.push(l);
        };
        let grey = Vec3::splat(0.4);
        quad(Vec3::ZERO, Vec3::X, Vec3::Z, grey, true); // floor
        quad(Vec3::Y, Vec3::X, Vec3::Z, Vec3::splat(0.9), true); // ceiling (lit)
        quad(Vec3::ZERO, Vec3::X, Vec3::Y, grey, true); // back
        quad(
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(0.5, 0.08, 0.08),
            true,
        ); // left
        quad(Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.08, 0.5, 0.08), true); // right
        quad(
            Vec3::new(0.6, 0.55, 0.001),
            Vec3::new(0.25, 0.0, 0.0),
            Vec3::new(0.0, 0.3, 0.0),
            Vec3::splat(0.2),
            false,
        ); // mirror
           // Tall box: 0.3 × 0.6 × 0.3, rotated by 20° about y, on the floor.
        let (s, c) = (math::sin(0.35), math::cos(0.35));
        let ex = Vec3::new(c, 0.0, -s) * 0.3;
        let ez = Vec3::new(s, 0.0, c) * 0.3;
        let ey = Vec3::new(0.0, 0.6, 0.0);
        let o = Vec3::new(0.2, 0.0, 0.35);
        let boxl = Vec3::splat(0.35);
        quad(o, ex, ey, boxl, true);
        quad(o, ez, ey, boxl, true);
        quad(o + ex, ez, ey, boxl, true);
        quad(o + ez, ex, ey, boxl, true);
        quad(o + ey, ex, ez, boxl, true);
        shapes.push(AnalyticShape::Sphere {
            center: Vec3::new(0.7, 0.18, 0.6),
            radius: 0.18,
            diffuse: true,
        });
        radiance.push(Vec3::new(0.3, 0.3, 0.45));
        AnalyticScene {
            shapes,
            radiance,
            background: Vec3::ZERO,
            camera: AnalyticCamera {
                eye: Vec3::new(0.5, 0.5, 2.1),
                look_at: Vec3::new(0.5, 0.5, 0.0),
                up: Vec3::Y,
                fov_y_deg: 30.0,
            },
        }
    }

    /// The G-buffer of the scene's camera.
    pub fn gbuffer(&self, width: u32, height: u32) -> Vec<GBufferTexel> {
        raycast_gbuffer(&self.shapes, &self.camera, width, height)
    }

    /// The gather of `point` (index `index`, jittered with [`jitter`] for `seed`): the radiance
    /// of the shape each ray hits, or the background at `+inf`.
    pub fn gather(
        &self,
        point: &CachePoint,
        strat: &Stratification,
        seed: u32,
        index: u32,
    ) -> Vec<GatherSample> {
        let n = point.n();
        let o = point.p() + n * (1e-4 * point.footprint().max(1e-3));
        (0..strat.rays())
            .map(|ray| {
                let (u1, u2) = jitter(seed, index, ray);
                let d = strat.world_direction(n, ray, u1, u2);
                match raycast(&self.shapes, o, d, 1e-6) {
                    Some((t, _, i)) => GatherSample::new(self.radiance[i], t),
                    None => GatherSample::new(self.background, f32::INFINITY),
                }
            })
            .collect()
    }
}
