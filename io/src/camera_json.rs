//! `camera.json`, the camera file every shared scene carries, and the fallback camera for scenes
//! without one.
//!
//! ```json
//! { "eye": [0, 1, 3.9], "look_at": [0, 1, 0], "up": [0, 1, 0], "vfov_deg": 39.3077,
//!   "width": 512, "height": 384, "aperture": 0.05, "focus_distance": 4.03, "note": "..." }
//! ```
//! `eye`, `look_at` and `vfov_deg` (vertical, degrees) are required; `up` defaults to +y;
//! `width` and `height` come together or not at all; `aperture` is the lens *radius* (default 0,
//! a pinhole) and `focus_distance` defaults to the eye–look-at distance; `note` is free text.
//! Any other member is an error, so a misspelt name cannot be silently ignored.

use std::path::Path;

use candela_core::scene::Camera;
use candela_core::Vec3;

use crate::error::LoadError;
use crate::json::{parse, Json, Value};
use crate::text::check_text;

/// Largest image side accepted from a camera file.
const MAX_SIDE: f64 = 65536.0;

/// Reads a `camera.json`: the camera, and the image size when the file gives one.
pub fn load_camera_json(path: &Path) -> Result<(Camera, Option<(u32, u32)>), LoadError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        file: file.clone(),
        source,
    })?;
    let text = check_text(&file, &bytes)?;
    parse_camera_json(&file, text)
}

/// [`load_camera_json`] on text in memory; `file` names it in errors.
pub(crate) fn parse_camera_json(
    file: &str,
    text: &str,
) -> Result<(Camera, Option<(u32, u32)>), LoadError> {
    let root = parse(file, text)?;
    let Json::Object(members) = &root.json else {
        return Err(LoadError::parse(
            file,
            root.line,
            "a camera file is a JSON object",
        ));
    };
    let bad = |v: &Value, key: &str, message: &str| {
        LoadError::parse(file, v.line, format!("`{key}`: {message}"))
    };
    let mut eye = None;
    let mut look_at = None;
    let mut up = None;
    let mut vfov = None;
    let mut width = None;
    let mut height = None;
    let mut aperture = None;
    let mut focus = None;
    for (key, v) in members {
        let number = || match v.json {
            Json::Number(x) => Ok(x),
            _ => Err(bad(v, key, "expected a number")),
        };
        let vec3 = || match &v.json {
            Json::Array(a) if a.len() == 3 => {
                let mut out = [0f32; 3];
                for (o, item) in out.iter_mut().zip(a) {
                    match item.json {
                        Json::Number(x) if (x as f32).is_finite() => *o = x as f32,
                        _ => return Err(bad(v, key, "expected three finite numbers")),
                    }
                }
                Ok((Vec3::from_array(out), v.line))
            }
            _ => Err(bad(v, key, "expected an array of three numbers [x, y, z]")),
        };
        let side = || {
            let x = number()?;
            if x.fract() == 0.0 && (1.0..=MAX_SIDE).contains(&x) {
                Ok((x as u32, v.line))
            } else {
                Err(bad(
                    v,
                    key,
                    "expected a whole number of pixels from 1 to 65536",
                ))
            }
        };
        match key.as_str() {
            "eye" => eye = Some(vec3()?),
            "look_at" => look_at = Some(vec3()?),
            "up" => up = Some(vec3()?),
            "vfov_deg" => {
                let x = number()?;
                if !(x > 0.0 && x < 180.0) {
                    return Err(bad(
                        v,
                        key,
                        "the vertical field of view must be in (0, 180) degrees",
                    ));
                }
                vfov = Some(x as f32);
            }
            "width" => width = Some(side()?),
            "height" => height = Some(side()?),
            "aperture" => {
                let x = number()?;
                if !((0.0..1e30).contains(&x)) {
                    return Err(bad(v, key, "the lens radius must be ≥ 0"));
                }
                aperture = Some(x as f32);
            }
            "focus_distance" => {
                let x = number()?;
                if !(x > 0.0 && x < 1e30) {
                    return Err(bad(v, key, "the focus distance must be > 0"));
                }
                focus = Some(x as f32);
            }
            "note" => {}
            _ => {
                return Err(bad(
                    v,
                    key,
                    "unknown member (known: eye, look_at, up, vfov_deg, width, height, \
                     aperture, focus_distance, note)",
                ))
            }
        }
    }
    let missing = |key: &str| LoadError::parse(file, root.line, format!("`{key}` is missing"));
    let (eye, _) = eye.ok_or_else(|| missing("eye"))?;
    let (look_at, look_line) = look_at.ok_or_else(|| missing("look_at"))?;
    let vfov = vfov.ok_or_else(|| missing("vfov_deg"))?;
    let (up, up_line) = up.unwrap_or((Vec3::Y, root.line));
    let view = look_at - eye;
    let distance = view.length();
    if !distance.is_finite() || distance <= 1e-12 * eye.length().max(1.0) {
        return Err(LoadError::parse(
            file,
            look_line,
            "`look_at` equals `eye` (or is too far from it)",
        ));
    }
    if view.normalize().cross(up.normalize_or_zero()).length() <= 1e-6 {
        return Err(LoadError::parse(
            file,
            up_line,
            "`up` is zero or parallel to the view direction",
        ));
    }
    let size = match (width, height) {
        (Some((w, _)), Some((h, _))) => Some((w, h)),
        (None, None) => None,
        (Some((_, line)), None) | (None, Some((_, line))) => {
            return Err(LoadError::parse(
                file,
                line,
                "`width` and `height` must be given together",
            ))
        }
    };
    let camera = Camera {
        eye,
        look_at,
        up,
        vfov_deg: vfov,
        aperture_radius: aperture.unwrap_or(0.0),
        focus_distance: focus.unwrap_or(distance),
        ..Camera::default()
    };
    Ok((camera, size))
}

/// A pinhole camera on the +z side of the scene's bounding box, looking at its centre, with a
/// 45° vertical field of view and far enough back that the bounding sphere fits in the view.
pub(crate) fn frame_bounds(positions: &[Vec3]) -> Camera {
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let (centre, radius) = if positions.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        let r = 0.5 * (hi - lo).length();
        (
            (lo + hi) * 0.5,
            if r > 0.0 && r.is_finite() { r } else { 1.0 },
        )
    };
    let vfov = 45.0f32;
    let distance = radius / (0.5 * vfov).to_radians().sin();
    Camera {
        eye: centre + Vec3::Z * distance,
        look_at: centre,
        up: Vec3::Y,
        vfov_deg: vfov,
        focus_distance: distance,
        ..Camera::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_shared_camera_files() {
        let text = r#"{
  "eye": [0.0, 1.0, 3.9],
  "look_at": [0.0, 1.0, 0.0],
  "up": [0.0, 1.0, 0.0],
  "vfov_deg": 39.3077,
  "width": 512,
  "height": 384,
  "aperture": 0.05,
  "focus_distance": 4.0327,
  "note": "camera.json + thin lens"
}"#;
        let (c, size) = parse_camera_json("camera-dof.json", text).unwrap();
        assert_eq!(size, Some((512, 384)));
        assert_eq!(c.eye, Vec3::new(0.0, 1.0, 3.9));
        assert_eq!(c.look_at, Vec3::new(0.0, 1.0, 0.0));
        assert_eq!(c.up, Vec3::Y);
        assert_eq!(c.vfov_deg, 39.3077);
        assert_eq!(c.aperture_radius, 0.05);
        assert_eq!(c.focus_distance, 4.0327);
        assert!(!c.has_motion());

        let (c, size) = parse_camera_json(
            "c.json",
            r#"{"eye":[0,0,5],"look_at":[0,0,0],"vfov_deg":30}"#,
        )
        .unwrap();
        assert_eq!(size, None);
        assert_eq!(
            (c.up, c.aperture_radius, c.focus_distance),
            (Vec3::Y, 0.0, 5.0)
        );
    }

    #[test]
    fn bad_cameras_name_the_line() {
        let ok = "\"look_at\": [0, 0, 0],\n\"vfov_deg\": 40";
        for (text, line, what) in [
            (format!("{{\n\"eye\": [0, 0],\n{ok}}}"), 2, "three numbers"),
            (
                format!("{{\n\"eye\": [0, 0, 1],\n{ok},\n\"fov\": 3}}"),
                5,
                "unknown member",
            ),
            (format!("{{\n\"eye\": [0, 0, 0],\n{ok}}}"), 3, "equals"),
            (
                format!("{{\n\"eye\": [0, 0, 1],\n{ok},\n\"width\": 640}}"),
                5,
                "together",
            ),
            (
                format!("{{\n\"eye\": [0, 0, 1],\n{ok},\n\"width\": 6.5, \"height\": 2}}"),
                5,
                "whole",
            ),
            (
                format!("{{\n\"eye\": [0, 0, 1],\n{ok},\n\"up\": [0, 0, 2]}}"),
                5,
                "parallel",
            ),
            (
                "{\"eye\": [0, 0, 1], \"look_at\": [0, 0, 0],\n \"vfov_deg\": 180}".into(),
                2,
                "(0, 180)",
            ),
            (
                "{\"eye\": [0, 0, 1], \"look_at\": [0, 0, 0]}".into(),
                1,
                "`vfov_deg` is missing",
            ),
            ("[1, 2]".into(), 1, "JSON object"),
        ] {
            let e = parse_camera_json("c.json", &text).unwrap_err().to_string();
            assert!(e.starts_with(&format!("c.json:{line}: ")), "{text}: {e}");
            assert!(e.contains(what), "{text}: {e}");
        }
    }

    #[test]
    fn fallback_camera_sees_the_bounds() {
        let c = frame_bounds(&[Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 0.0)]);
        assert_eq!(c.look_at, Vec3::new(0.0, 1.0, 0.0));
        assert!(c.eye.z > 2.0 && c.eye.x == 0.0 && c.eye.y == 1.0);
        let c = frame_bounds(&[]);
        assert!(c.eye.z > 0.0);
    }
}
