//! A host that already owns a `wgpu::Device` and `Queue` (as a game engine or viewer would)
//! hands them to Candela: the built-in Cornell teapot is path traced on the host's device with
//! a progress callback, and the image is written as PNG (`host_wgpu [OUT.png]`).

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, Control, Host, Image, PassReport, RenderSettings};
use candela_core::scene::PreparedScene;
use candela_wgpu::WgpuDevice;

/// The host's clock and progress hook.
struct MyHost(std::time::Instant);

impl Host for MyHost {
    fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
    fn on_pass(&mut self, r: &PassReport, _snapshot: &mut dyn FnMut() -> Option<Image>) -> Control {
        println!(
            "pass {}: {} of {} tiles active, {:.1} spp",
            r.pass, r.active_tiles, r.total_tiles, r.spp_mean
        );
        Control::Continue
    }
}

/// The host's own device set-up (any adapter, default limits).
fn host_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo), String> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| format!("no adapter: {e}"))?;
    let info = adapter.get_info();
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .map_err(|e| format!("no device: {e}"))?;
    Ok((device, queue, info))
}

fn main() {
    if let Err(e) = run() {
        eprintln!("host_wgpu: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "host_wgpu.png".into());
    let (device, queue, info) = host_device()?;
    println!("host adapter: {} ({:?})", info.name, info.backend);
    // The host keeps its own clones; Candela records its work on the same device and queue.
    let mut candela = WgpuDevice::from_device(device.clone(), queue.clone(), info);
    let loaded = candela_io::builtin_scene();
    let scene =
        PreparedScene::new(&loaded.scene, &KdParams::default()).map_err(|e| e.to_string())?;
    candela.load_scene(&scene).map_err(|e| e.to_string())?;
    let settings = RenderSettings {
        width: 256,
        height: 192,
        min_spp: 16,
        max_spp: 64,
        ..RenderSettings::default()
    };
    let mut host = MyHost(std::time::Instant::now());
    let (image, stats) =
        driver::render(&mut candela, &scene, &settings, &mut host).map_err(|e| e.to_string())?;
    candela_io::write_image(
        std::path::Path::new(&out),
        image.width,
        image.height,
        &image.pixels,
    )
    .map_err(|e| format!("{out}: {e}"))?;
    println!(
        "wrote {out}: {}x{}, {:.1} spp, {} rays in {:.2} s",
        image.width, image.height, stats.spp_mean, stats.rays, stats.render_s
    );
    Ok(())
}
