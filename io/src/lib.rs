//! # candela-io
//!
//! Loaders and writers for Candela, kept outside the `no_std` core:
//!
//! | item | job | file |
//! |---|---|---|
//! | [`load_obj`], [`load_obj_from_memory`] | Wavefront OBJ + MTL (through `tobj`) into a [`Scene`] | `obj.rs`, `obj_scan.rs`, `mtl.rs` |
//! | [`load_camera_json`] | the `camera.json` beside every shared scene | `camera_json.rs`, `json.rs` |
//! | [`builtin_scene`] | the embedded Cornell box + Utah teapot | `builtin.rs` |
//! | [`write_image`], [`read_exr`] | EXR (linear float) and PNG (sRGB) images (`downsample_box` is re-exported from `candela_core::metrics`) | `image_io.rs` |
//!
//! ## OBJ conventions
//! - Triangles are numbered in file order after fan triangulation from each face's first vertex
//!   ((a, b, c, d) → (a, b, c), (a, c, d)); `candela trace` and the Embree hit files in
//!   `shared/references/*/rays/` use this numbering.
//! - `vn` indices become shading normals; a face without them (or with a zero-length one) is flat.
//!   Texture coordinates are read and ignored.
//! - Materials follow `docs/DESIGN.md` (see [`mtl`'s table](crate#materials)). Faces without a
//!   material, or with one missing from the libraries, are grey Lambert (Kd 0.8).
//! - Bad input never panics: every problem is a [`LoadError`] naming the file and line, or a
//!   warning in [`Loaded::warnings`] for what can be carried on with.
//!
//! ## Materials
//! | MTL | material |
//! |---|---|
//! | `Ke` with any component > 0 | emitter of radiance `Ke`, reflecting as the rules below say (normally Lambert `Kd`) |
//! | `Pm` ≥ 0.5 | GGX conductor, reflectance `Kd`, α = max(`Pr`², 1e-3) |
//! | `illum 7`, or `Ni` with `d` < 1 | dielectric of IOR `Ni`; rough (α = `Pr`²) if `Pr` > 0 |
//! | `illum 3` with `Ks` > 0 and no `Pr` | perfect mirror, reflectance `Ks` |
//! | anything else | Lambert, reflectance `Kd` (0.8 when missing) |

mod builtin;
mod camera_json;
mod error;
mod image_io;
mod json;
mod mtl;
mod obj;
mod obj_scan;
mod text;

use candela_core::scene::Scene;

pub use builtin::{builtin_scene, BUILTIN_SIZE};
pub use camera_json::load_camera_json;
pub use candela_core::metrics::downsample_box;
pub use error::{ImageError, LoadError};
pub use image_io::{read_exr, write_image};
pub use obj::{load_obj, load_obj_from_memory};

/// A loaded scene with what the loader noticed.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scene, triangles in OBJ file order after fan triangulation.
    pub scene: Scene,
    /// Things that were carried on with (ignored statements, missing materials or textures,
    /// flat-shading fallbacks), each naming the file and line.
    pub warnings: Vec<String>,
    /// Image width from `camera.json`, if it gave one.
    pub width: Option<u32>,
    /// Image height from `camera.json`, if it gave one.
    pub height: Option<u32>,
}
