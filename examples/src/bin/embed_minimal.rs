//! A host that embeds Candela without its loaders: it builds a scene from its own arrays (a
//! floor, a back wall and a small square light), renders it on the CPU backend with a progress
//! callback, and reads back the image — the whole embedding API in one screen.

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, Control, Host, Image, PassReport, RenderSettings};
use candela_core::scene::{Camera, Material, PreparedScene, Scene, Triangle};
use candela_core::Vec3;

/// The host's clock and progress hook.
struct MyHost(std::time::Instant);

impl Host for MyHost {
    fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
    fn on_pass(&mut self, r: &PassReport, _snapshot: &mut dyn FnMut() -> Option<Image>) -> Control {
        println!(
            "pass {}: {} tiles active, {:.1} spp",
            r.pass, r.active_tiles, r.spp_mean
        );
        Control::Continue
    }
}

fn quad(s: &mut Scene, corners: [Vec3; 4], material: u32) {
    let base = s.positions.len() as u32;
    s.positions.extend_from_slice(&corners);
    s.triangles
        .push(Triangle::flat([base, base + 1, base + 2], material));
    s.triangles
        .push(Triangle::flat([base, base + 2, base + 3], material));
}

fn main() {
    let mut scene = Scene {
        materials: vec![
            Material::lambert(Vec3::splat(0.7)),
            Material::lambert(Vec3::splat(0.0)).with_emission(Vec3::splat(20.0)),
        ],
        camera: Camera {
            eye: Vec3::new(0.0, 1.0, 3.0),
            look_at: Vec3::new(0.0, 0.5, 0.0),
            vfov_deg: 45.0,
            ..Camera::default()
        },
        ..Scene::default()
    };
    let v = Vec3::new;
    quad(
        &mut scene,
        [
            v(-2., 0., 2.),
            v(2., 0., 2.),
            v(2., 0., -2.),
            v(-2., 0., -2.),
        ],
        0,
    );
    quad(
        &mut scene,
        [
            v(-2., 0., -1.),
            v(2., 0., -1.),
            v(2., 2., -1.),
            v(-2., 2., -1.),
        ],
        0,
    );
    // The light faces down: counter-clockwise seen from below.
    quad(
        &mut scene,
        [
            v(-0.3, 1.8, -0.3),
            v(0.3, 1.8, -0.3),
            v(0.3, 1.8, 0.3),
            v(-0.3, 1.8, 0.3),
        ],
        1,
    );

    let prepared = PreparedScene::new(&scene, &KdParams::default()).expect("valid scene");
    let mut device = candela_cpu::CpuDevice::new(0);
    device.load_scene(&prepared).expect("upload");
    let settings = RenderSettings {
        width: 160,
        height: 120,
        max_spp: 64,
        ..RenderSettings::default()
    };
    let mut host = MyHost(std::time::Instant::now());
    let (image, stats) =
        driver::render(&mut device, &prepared, &settings, &mut host).expect("render");
    let mean: f32 = image.pixels.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>()
        / (3.0 * image.pixels.len() as f32);
    println!(
        "{}x{}: mean radiance {mean:.4}, {:.1} spp, {} rays",
        image.width, image.height, stats.spp_mean, stats.rays
    );
}
