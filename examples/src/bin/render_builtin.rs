//! Renders the built-in scene (Cornell box with the Utah teapot, carried inside the binary) on
//! the CPU and writes `builtin.png` — no files needed.
//!
//! `cargo run --release -p candela-examples --bin render_builtin [OUT.png|OUT.exr]`

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, ClockHost, RenderSettings};
use candela_core::scene::PreparedScene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "builtin.png".into());
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default())?;
    let mut device = candela_cpu::CpuDevice::new(0);
    device.load_scene(&scene)?;
    let settings = RenderSettings {
        width: loaded.width.unwrap_or(512),
        height: loaded.height.unwrap_or(384),
        ..RenderSettings::default()
    };
    let (image, stats) = driver::render(&mut device, &scene, &settings, &mut ClockHost::new())?;
    candela_io::write_image(out.as_ref(), image.width, image.height, &image.pixels)?;
    println!(
        "wrote {out}: {:.1} spp mean, {} rays",
        stats.spp_mean, stats.rays
    );
    Ok(())
}
