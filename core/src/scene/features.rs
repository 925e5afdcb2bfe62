//! What a scene needs, so backends compile and run only those code paths.

use super::{MaterialKind, Scene};

/// Capability flags of a scene. A scene without glass runs no glass code.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Features {
    /// Some material is a rough conductor.
    pub glossy: bool,
    /// Some material is a perfect mirror.
    pub mirror: bool,
    /// Some material is a (smooth or rough) dielectric.
    pub glass: bool,
    /// Some triangle emits.
    pub area_lights: bool,
    /// Some triangle has shading normals.
    pub shading_normals: bool,
    /// The camera has a lens (depth of field).
    pub depth_of_field: bool,
    /// The camera moves during the shutter interval.
    pub motion_blur: bool,
}

impl Features {
    /// Scans the scene.
    pub fn of(scene: &Scene) -> Features {
        let mut f = Features {
            depth_of_field: scene.camera.has_depth_of_field(),
            motion_blur: scene.camera.has_motion(),
            ..Features::default()
        };
        let mut used = alloc::vec![false; scene.materials.len()];
        for t in &scene.triangles {
            if let Some(u) = used.get_mut(t.material as usize) {
                *u = true;
            }
            if t.normals[0] != super::NO_NORMAL {
                f.shading_normals = true;
            }
        }
        for (m, _) in scene.materials.iter().zip(&used).filter(|(_, &u)| u) {
            match m.kind() {
                MaterialKind::Conductor => f.glossy = true,
                MaterialKind::Mirror => f.mirror = true,
                MaterialKind::Glass | MaterialKind::RoughGlass => f.glass = true,
                MaterialKind::Lambert => {}
            }
            if m.is_emissive() {
                f.area_lights = true;
            }
        }
        f
    }

    /// Bit mask form (bit 0 glossy, 1 mirror, 2 glass, 3 area lights, 4 shading normals,
    /// 5 depth of field, 6 motion blur), as passed to shaders.
    pub fn bits(&self) -> u32 {
        (self.glossy as u32)
            | (self.mirror as u32) << 1
            | (self.glass as u32) << 2
            | (self.area_lights as u32) << 3
            | (self.shading_normals as u32) << 4
            | (self.depth_of_field as u32) << 5
            | (self.motion_blur as u32) << 6
    }
}
