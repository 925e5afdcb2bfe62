//! Loading a scene (or the built-in one) and applying the camera flags.

use std::path::Path;

use candela_core::accel::KdParams;
use candela_core::scene::{PreparedScene, Scene};
use candela_core::Vec3;
use candela_cpu::ThreadJoin;

use crate::args::CameraArgs;

/// A scene ready to render, with its image size and how long the kd-tree took.
pub struct Setup {
    /// The prepared scene.
    pub scene: PreparedScene,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// kd-tree build seconds.
    pub build_s: f64,
    /// Loader warnings.
    pub warnings: Vec<String>,
}

/// Loads `path` (or the built-in scene), applies `cam`, validates and builds the kd-tree.
pub fn load(path: Option<&Path>, cam: &CameraArgs, threads: usize) -> Result<Setup, String> {
    let loaded = match path {
        Some(p) => candela_io::load_obj(p).map_err(|e| e.to_string())?,
        None => candela_io::builtin_scene(),
    };
    let mut scene: Scene = loaded.scene;
    let c = &mut scene.camera;
    if let Some(e) = cam.eye {
        c.eye = Vec3::from_array(e);
    }
    if let Some(l) = cam.look_at {
        c.look_at = Vec3::from_array(l);
    }
    if let Some(u) = cam.up {
        c.up = Vec3::from_array(u);
    }
    if let Some(f) = cam.fov {
        c.vfov_deg = f;
    }
    if let Some(a) = cam.aperture {
        c.aperture_radius = a;
    }
    if let Some(d) = cam.focus_distance {
        c.focus_distance = d;
    }
    if let Some(s) = cam.shutter {
        c.shutter = s;
    }
    let width = cam.width.or(loaded.width).unwrap_or(1024);
    let height = cam.height.or(loaded.height).unwrap_or(768);
    if (width as u64) * (height as u64) > (1u64 << 28) {
        return Err(format!(
            "--width {width} --height {height}: more than 2^28 pixels"
        ));
    }
    let name = path.map_or("built-in scene".to_string(), |p| p.display().to_string());
    let t = std::time::Instant::now();
    // The kd-tree's upper subtrees on `threads` threads (0: every core); the same tree.
    let scene = PreparedScene::new_with(&scene, &KdParams::default(), &ThreadJoin::new(threads))
        .map_err(|e| format!("{name}: {e}"))?;
    Ok(Setup {
        scene,
        width,
        height,
        build_s: t.elapsed().as_secs_f64(),
        warnings: loaded.warnings,
    })
}
