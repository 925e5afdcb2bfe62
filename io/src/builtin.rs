//! The built-in scene: the Cornell box with the Utah teapot (`io/data/cornell-teapot/`, public
//! domain, see `SOURCE.md` there), embedded in the binary and parsed by the same loader as files.

use crate::camera_json::parse_camera_json;
use crate::obj::load_obj_from_memory;
use crate::Loaded;

const OBJ: &str = include_str!("../data/cornell-teapot/cornell-teapot.obj");
const MTL: &str = include_str!("../data/cornell-teapot/cornell-teapot.mtl");
const CAMERA: &str = include_str!("../data/cornell-teapot/camera.json");

/// Image size of the built-in scene: that of the Mitsuba references
/// (`shared/references/cornell-teapot/512x384`), which use this camera at 4:3 (the camera file
/// itself suggests a square image).
pub const BUILTIN_SIZE: (u32, u32) = (512, 384);

/// The Cornell box with the Utah teapot: 16,268 triangles (12 box + 16,256 teapot, with vertex
/// normals on the teapot), one area light (`Ke 17 12 4`), Lambert materials; camera at
/// (0, 1, 3.9) looking at (0, 1, 0), up +y, vertical field of view 39.3077°; 512×384.
///
/// This is exactly the scene of the references and of the Embree hit files: triangle `i` is the
/// `i`-th triangle of `cornell-teapot.obj`.
pub fn builtin_scene() -> Loaded {
    // The embedded files are fixed at compile time and covered by tests, so failure here is a
    // build defect, not a user error.
    let mut loaded = load_obj_from_memory("cornell-teapot.obj", OBJ, Some(MTL))
        .expect("the embedded cornell-teapot.obj loads");
    let (camera, _) =
        parse_camera_json("camera.json", CAMERA).expect("the embedded camera.json loads");
    loaded.scene.camera = camera;
    loaded.width = Some(BUILTIN_SIZE.0);
    loaded.height = Some(BUILTIN_SIZE.1);
    loaded
}
