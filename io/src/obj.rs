//! Wavefront OBJ scenes: validation ([`crate::obj_scan`]), geometry through tobj, materials
//! through [`crate::mtl`], and assembly into a [`Scene`] whose triangles are numbered in file
//! order after fan triangulation.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use candela_core::scene::{Material, Scene, Triangle, NO_NORMAL};
use candela_core::Vec3;

use crate::camera_json::{frame_bounds, load_camera_json};
use crate::error::LoadError;
use crate::mtl::parse_library;
use crate::obj_scan::{scan, ObjScan, NO_MATERIAL};
use crate::text::check_text;
use crate::Loaded;

/// Where `mtllib` libraries come from.
enum Libraries<'a> {
    /// Files, relative to this folder.
    Folder(&'a Path),
    /// One in-memory library stands for every `mtllib` (and is used even without one).
    Memory(Option<&'a str>),
}

/// Loads an OBJ file, its MTL libraries, and `camera.json` from the same folder if there is one
/// (which sets the camera and the image size).
///
/// Without `camera.json` the camera looks at the centre of the scene's bounding box from +z,
/// with a 45° vertical field of view and the whole bounding sphere in view, and a warning says
/// so; width and height are then `None`.
pub fn load_obj(path: &Path) -> Result<Loaded, LoadError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        file: file.clone(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let text = check_text(&file, &bytes)?;
    let mut loaded = load_text(&file, text, Libraries::Folder(dir))?;
    let camera_path = dir.join("camera.json");
    if camera_path.is_file() {
        let (camera, size) = load_camera_json(&camera_path)?;
        loaded.scene.camera = camera;
        if let Some((w, h)) = size {
            loaded.width = Some(w);
            loaded.height = Some(h);
        }
    } else {
        loaded.warnings.push(format!(
            "{file}: no camera.json beside it; the camera looks at the whole scene from +z"
        ));
    }
    Ok(loaded)
}

/// Loads an OBJ held in memory; `name` stands for the file in messages. `mtl`, when given, is
/// the material library for every `mtllib` line (and is used even if the OBJ has none). The
/// camera frames the scene's bounding box; width and height are `None`.
pub fn load_obj_from_memory(name: &str, obj: &str, mtl: Option<&str>) -> Result<Loaded, LoadError> {
    let text = check_text(name, obj.as_bytes())?;
    load_text(name, text, Libraries::Memory(mtl))
}

fn load_text(file: &str, text: &str, libraries: Libraries<'_>) -> Result<Loaded, LoadError> {
    let scan = scan(file, text)?;
    let mut warnings = scan.warnings.clone();
    let library = load_libraries(file, &scan, &libraries, &mut warnings)?;
    let materials = assign_materials(file, &scan, library, &mut warnings);
    let (positions, normals, triangles) = geometry(file, &scan, &mut warnings)?;
    let camera = frame_bounds(&positions);
    Ok(Loaded {
        scene: Scene {
            positions,
            normals,
            triangles,
            materials,
            camera,
        },
        warnings,
        width: None,
        height: None,
    })
}

/// The materials of every library, by name, and whether every library was found (if not, that is
/// reported once, rather than every material it would have held).
fn load_libraries(
    file: &str,
    scan: &ObjScan<'_>,
    libraries: &Libraries<'_>,
    warnings: &mut Vec<String>,
) -> Result<(HashMap<String, Material>, bool), LoadError> {
    let mut by_name = HashMap::new();
    let mut complete = true;
    let mut add = |lib_file: &str, text: &str, dir: Option<&Path>, warnings: &mut Vec<String>| {
        for m in parse_library(lib_file, text, dir, warnings)? {
            if by_name.insert(m.name.clone(), m.material).is_some() {
                warnings.push(format!(
                    "{lib_file}:{}: material `{}` defined again; the later definition is used",
                    m.line, m.name
                ));
            }
        }
        Ok::<(), LoadError>(())
    };
    match libraries {
        Libraries::Memory(Some(mtl)) => {
            let lib_file = scan.mtllibs.first().map_or("(mtl)", |l| l.0);
            let text = check_text(lib_file, mtl.as_bytes())?;
            add(lib_file, text, None, warnings)?;
        }
        Libraries::Memory(None) => {
            if let Some(&(name, line)) = scan.mtllibs.first() {
                warnings.push(format!(
                    "{file}:{line}: material library `{name}` not supplied; every face is grey (Kd 0.8)"
                ));
                complete = false;
            }
        }
        Libraries::Folder(dir) => {
            let mut seen = std::collections::HashSet::new();
            for &(name, line) in &scan.mtllibs {
                // `mtllib a.mtl b.mtl` names several files; a name with spaces names one.
                let whole = dir.join(name);
                let files: Vec<_> = if whole.is_file() || !name.contains(char::is_whitespace) {
                    vec![whole]
                } else {
                    name.split_whitespace().map(|n| dir.join(n)).collect()
                };
                for path in files {
                    if !seen.insert(path.clone()) {
                        continue;
                    }
                    let lib_file = path.display().to_string();
                    match std::fs::read(&path) {
                        Ok(bytes) => {
                            let text = check_text(&lib_file, &bytes)?;
                            let lib_dir = path.parent().unwrap_or(dir);
                            add(&lib_file, text, Some(lib_dir), warnings)?;
                        }
                        Err(e) => {
                            warnings.push(format!(
                                "{file}:{line}: material library {lib_file} cannot be read ({e}); \
                                 its materials are grey (Kd 0.8)"
                            ));
                            complete = false;
                        }
                    }
                }
            }
        }
    }
    Ok((by_name, complete))
}

/// One scene material per `usemtl` name (in order of first use), plus grey for faces without
/// one. Names missing from the libraries are grey with a warning.
fn assign_materials(
    file: &str,
    scan: &ObjScan<'_>,
    (library, complete): (HashMap<String, Material>, bool),
    warnings: &mut Vec<String>,
) -> Vec<Material> {
    let mut materials: Vec<Material> = scan
        .material_names
        .iter()
        .map(|&(name, line)| match library.get(name) {
            Some(m) => *m,
            None => {
                // With a library missing, that one warning has been given.
                if complete {
                    warnings.push(format!(
                        "{file}:{line}: material `{name}` is not in the material library; \
                         grey (Kd 0.8)"
                    ));
                }
                Material::default_grey()
            }
        })
        .collect();
    if scan.faces.iter().any(|f| f.material == NO_MATERIAL) {
        materials.push(Material::default_grey());
    }
    materials
}

type Geometry = (Vec<Vec3>, Vec<Vec3>, Vec<Triangle>);

/// Runs tobj on the validated text and fan-triangulates its faces in file order.
fn geometry(
    file: &str,
    scan: &ObjScan<'_>,
    warnings: &mut Vec<String>,
) -> Result<Geometry, LoadError> {
    let options = tobj::LoadOptions {
        // Positions and normals keep separate indices.
        single_index: false,
        // We fan ourselves, from the face arities, so the numbering is ours to guarantee.
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are assigned from our own pass; tobj gets no libraries, so its models split only
    // at `g`/`o` lines, which it keeps in file order.
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut scan.text.as_bytes(), &options, |_| {
            Ok(Default::default())
        })
    }));
    let models = match parsed {
        Ok(Ok((models, _))) => models,
        Ok(Err(e)) => {
            return Err(LoadError::internal(
                file,
                format!("tobj rejected a file that passed validation: {e}"),
            ))
        }
        Err(_) => {
            return Err(LoadError::internal(
                file,
                "tobj panicked on a file that passed validation",
            ))
        }
    };

    let grey = scan.material_names.len() as u32;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut triangles = Vec::with_capacity(scan.triangles);
    let mut faces = scan.faces.iter();
    let mut flat_fallback = (0usize, 0u32);
    let mismatch = |what: &str| LoadError::internal(file, format!("tobj's faces disagree: {what}"));

    for model in &models {
        let mesh = &model.mesh;
        if mesh.positions.len() % 3 != 0 || mesh.normals.len() % 3 != 0 {
            return Err(mismatch("coordinate arrays are not xyz triples"));
        }
        let with_normals = !mesh.normal_indices.is_empty();
        if with_normals && mesh.normal_indices.len() != mesh.indices.len() {
            return Err(mismatch("normal and position index counts differ"));
        }
        let pbase = positions.len();
        let nbase = normals.len();
        let np = (mesh.positions.len() / 3) as u32;
        let nn = (mesh.normals.len() / 3) as u32;
        if pbase + np as usize >= u32::MAX as usize || nbase + nn as usize >= u32::MAX as usize {
            return Err(LoadError::internal(file, "more than 2^32 - 1 vertices"));
        }
        positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        normals.extend(
            mesh.normals
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        let (pbase, nbase) = (pbase as u32, nbase as u32);

        let all_triangles = mesh.face_arities.is_empty();
        let face_count = if all_triangles {
            mesh.indices.len() / 3
        } else {
            mesh.face_arities.len()
        };
        let mut k = 0usize;
        for f in 0..face_count {
            let arity = if all_triangles {
                3
            } else {
                mesh.face_arities[f] as usize
            };
            let info = faces
                .next()
                .ok_or_else(|| mismatch("more faces than validated"))?;
            if info.arity as usize != arity {
                return Err(mismatch(&format!(
                    "face at line {} has another size",
                    info.line
                )));
            }
            let idx = mesh
                .indices
                .get(k..k + arity)
                .ok_or_else(|| mismatch("index array too short"))?;
            if idx.iter().any(|&i| i >= np) {
                return Err(mismatch(&format!(
                    "face at line {} indexes past its vertices",
                    info.line
                )));
            }
            let nidx = if info.normals && with_normals {
                let n = &mesh.normal_indices[k..k + arity];
                if n.iter().any(|&i| i >= nn) {
                    return Err(mismatch(&format!(
                        "face at line {} indexes past its normals",
                        info.line
                    )));
                }
                Some(n)
            } else {
                None
            };
            let material = if info.material == NO_MATERIAL {
                grey
            } else {
                info.material
            };
            // Fan from the first vertex: (a, b, c), (a, c, d), ...
            for j in 1..arity - 1 {
                let vertices = [pbase + idx[0], pbase + idx[j], pbase + idx[j + 1]];
                let mut shading = [NO_NORMAL; 3];
                if let Some(n) = nidx {
                    let candidate = [nbase + n[0], nbase + n[j], nbase + n[j + 1]];
                    if candidate
                        .iter()
                        .all(|&c| normals[c as usize].length_squared() > 0.0)
                    {
                        shading = candidate;
                    } else {
                        if flat_fallback.0 == 0 {
                            flat_fallback.1 = info.line;
                        }
                        flat_fallback.0 += 1;
                    }
                }
                triangles.push(Triangle {
                    vertices,
                    normals: shading,
                    material,
                });
            }
            k += arity;
        }
        if k != mesh.indices.len() {
            return Err(mismatch("index array too long"));
        }
    }
    if faces.next().is_some() {
        return Err(mismatch("fewer faces than validated"));
    }
    if flat_fallback.0 > 0 {
        warnings.push(format!(
            "{file}:{}: {} triangle{} with a zero-length `vn` shaded flat",
            flat_fallback.1,
            flat_fallback.0,
            if flat_fallback.0 == 1 { "" } else { "s" }
        ));
    }
    Ok((positions, normals, triangles))
}
