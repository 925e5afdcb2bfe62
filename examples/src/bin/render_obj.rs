//! Loads an OBJ+MTL scene (with `camera.json` beside it if present) and renders it to EXR.
//!
//! `cargo run --release -p candela-examples --bin render_obj -- SCENE.obj OUT.exr`

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, ClockHost, RenderSettings};
use candela_core::scene::PreparedScene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (Some(obj), out) = (
        args.next(),
        args.next().unwrap_or_else(|| "render.exr".into()),
    ) else {
        eprintln!("usage: render_obj SCENE.obj [OUT.exr]");
        std::process::exit(2);
    };
    let loaded = candela_io::load_obj(obj.as_ref())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default())?;
    let mut device = candela_cpu::CpuDevice::new(0);
    device.load_scene(&scene)?;
    let settings = RenderSettings {
        width: loaded.width.unwrap_or(640),
        height: loaded.height.unwrap_or(480),
        max_spp: 256,
        ..RenderSettings::default()
    };
    let (image, stats) = driver::render(&mut device, &scene, &settings, &mut ClockHost::new())?;
    candela_io::write_image(out.as_ref(), image.width, image.height, &image.pixels)?;
    println!(
        "wrote {out}: {:.1} spp mean, {:.2} s",
        stats.spp_mean, stats.render_s
    );
    Ok(())
}
