//! The hybrid kernels' storage-buffer needs are checked against the device's limits: on a device
//! created with WebGPU's default of 8 storage buffers per shader stage (a host's own device,
//! `WgpuDevice::from_device`), a hybrid render fails up front with an error naming the kernel
//! and the limit, while pt renders are unaffected.

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, RenderMode, RenderSettings, SilentHost};
use candela_core::scene::{Camera, Material, PreparedScene, Scene, Triangle};
use candela_core::Vec3;
use candela_wgpu::{WgpuDevice, WgpuError};

/// A floor under a small area light.
fn scene() -> PreparedScene {
    let s = Scene {
        positions: vec![
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(-0.2, 1.5, -0.2),
            Vec3::new(-0.2, 1.5, 0.2),
            Vec3::new(0.2, 1.5, 0.0),
        ],
        materials: vec![
            Material::lambert(Vec3::splat(0.7)),
            Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(10.0)),
        ],
        triangles: vec![
            Triangle::flat([0, 2, 1], 0),
            Triangle::flat([0, 3, 2], 0),
            Triangle::flat([4, 6, 5], 1),
        ],
        camera: Camera {
            eye: Vec3::new(0.0, 1.0, 3.0),
            look_at: Vec3::new(0.0, 0.0, 0.0),
            ..Camera::default()
        },
        ..Scene::default()
    };
    PreparedScene::new(&s, &KdParams::default()).expect("valid scene")
}

/// A device with the adapter's limits except 8 storage buffers per stage, or `None` without
/// an adapter (outside CI).
fn eight_storage_buffers() -> Option<WgpuDevice> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = match pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    })) {
        Ok(a) => a,
        Err(e) => {
            assert!(
                !std::env::var("CI").is_ok_and(|v| v == "true"),
                "CI=true but no wgpu adapter: {e}"
            );
            eprintln!("SKIPPED: no wgpu adapter ({e})");
            return None;
        }
    };
    let info = adapter.get_info();
    let limits = wgpu::Limits {
        max_storage_buffers_per_shader_stage: 8,
        ..adapter.limits()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("eight storage buffers"),
        required_features: wgpu::Features::empty(),
        required_limits: limits,
        experimental_features: wgpu::ExperimentalFeatures::default(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .expect("device");
    Some(WgpuDevice::from_device(device, queue, info))
}

#[test]
fn hybrid_mode_reports_a_device_with_too_few_storage_buffers() {
    let Some(mut dev) = eight_storage_buffers() else {
        return;
    };
    let scene = scene();
    dev.load_scene(&scene).unwrap();
    let pt = RenderSettings {
        width: 32,
        height: 24,
        min_spp: 2,
        max_spp: 2,
        ..RenderSettings::default()
    };
    let (img, _) = driver::render(&mut dev, &scene, &pt, &mut SilentHost).expect("pt renders");
    assert!(img.pixels.iter().flatten().any(|&c| c > 0.0));
    let hybrid = RenderSettings {
        mode: RenderMode::Hybrid,
        ..pt
    };
    let err = driver::render(&mut dev, &scene, &hybrid, &mut SilentHost).unwrap_err();
    assert_eq!(
        err,
        WgpuError::TooManyStorageBuffers {
            kernel: "shade_hybrid",
            needed: 10,
            allowed: 8
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("max_storage_buffers_per_shader_stage"),
        "{msg}"
    );
    // The device still renders pt afterwards.
    driver::render(&mut dev, &scene, &pt, &mut SilentHost).expect("pt renders after the refusal");
}
