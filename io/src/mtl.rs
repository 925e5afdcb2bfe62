//! MTL material libraries: validation, parsing through tobj, and the mapping of MTL parameters
//! onto Candela's materials (the table in `docs/DESIGN.md`, first matching rule wins):
//!
//! | MTL | material |
//! |---|---|
//! | `Ke` with any component > 0 | emitter of radiance `Ke`, on top of what the rules below give (normally Lambert `Kd`) |
//! | `Pm` ≥ 0.5 | GGX conductor, reflectance `Kd`, α = max(`Pr`², 1e-3) |
//! | `illum 7`, or `Ni` with `d` < 1 | dielectric of IOR `Ni`; rough (α = `Pr`²) if `Pr` > 0 |
//! | `illum 3` with `Ks` > 0 and no `Pr` | perfect mirror, reflectance `Ks` |
//! | anything else | Lambert, reflectance `Kd` |
//!
//! A missing `Kd` reads as 0.8 (the grey of faces without material); a dielectric without `Ni`
//! gets 1.5, with a warning. Textures are not supported: every texture statement gives a warning.

use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use candela_core::scene::{Material, MaterialKind};
use candela_core::Vec3;

use crate::error::LoadError;
use crate::text::{finite_f32, line_no, quote, strip_comment, Rewrites};

/// One material of a library, mapped.
#[derive(Clone, Debug)]
pub(crate) struct MtlMaterial {
    /// Its `newmtl` name.
    pub name: String,
    /// Line of its `newmtl`.
    pub line: u32,
    /// The Candela material.
    pub material: Material,
}

/// Lines of the statements that decide a material, for messages that point at them.
#[derive(Clone, Copy, Debug, Default)]
struct StatementLines {
    newmtl: u32,
    kd: u32,
    ks: u32,
    ke: u32,
    ni: u32,
    pm: u32,
    pr: u32,
}

/// Texture statements: tobj knows some, the rest are vendor extensions; all are ignored.
fn is_texture_statement(key: &str) -> bool {
    key.starts_with("map_") || matches!(key, "bump" | "disp" | "decal" | "refl" | "norm")
}

/// Parses and maps the MTL `text` (the contents of `file`). `dir` is the folder texture paths are
/// relative to, when there is one (not for in-memory libraries). Warnings go to `warnings`.
pub(crate) fn parse_library(
    file: &str,
    text: &str,
    dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Result<Vec<MtlMaterial>, LoadError> {
    let (tobj_text, records) = scan(file, text, dir, warnings)?;
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        tobj::load_mtl_buf(&mut tobj_text.as_bytes())
    }));
    let materials = match parsed {
        Ok(Ok((materials, _))) => materials,
        Ok(Err(e)) => {
            return Err(LoadError::internal(
                file,
                format!("tobj rejected a library that passed validation: {e}"),
            ))
        }
        Err(_) => {
            return Err(LoadError::internal(
                file,
                "tobj panicked on a library that passed validation",
            ))
        }
    };
    if materials.len() != records.len()
        || materials.iter().zip(&records).any(|(m, r)| m.name != r.0)
    {
        return Err(LoadError::internal(
            file,
            format!(
                "tobj found {} materials where validation found {}",
                materials.len(),
                records.len()
            ),
        ));
    }
    materials
        .iter()
        .zip(records)
        .map(|(m, (name, lines))| {
            Ok(MtlMaterial {
                material: map_material(file, m, &lines, warnings)?,
                line: lines.newmtl,
                name,
            })
        })
        .collect()
}

/// The validation pass: checks every statement tobj parses (tobj panics on a colour with fewer
/// than three numbers and reports errors without line numbers), rewrites what it would misread,
/// and records the material names with the lines of their statements.
#[allow(clippy::type_complexity)]
fn scan<'a>(
    file: &str,
    text: &'a str,
    dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Result<(Cow<'a, str>, Vec<(String, StatementLines)>), LoadError> {
    let mut rewrites = Rewrites::default();
    let mut records: Vec<(String, StatementLines)> = Vec::new();
    let mut orphan: Option<u32> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = line_no(i);
        let err = |message: String| LoadError::parse(file, line, message);
        let mut words = raw.split_whitespace();
        let Some(key) = words.next() else { continue };
        if key.starts_with('#') {
            continue;
        }
        if key == "newmtl" {
            let name = raw.trim()["newmtl".len()..].trim();
            if name.is_empty() {
                return Err(err("`newmtl` without a material name".into()));
            }
            records.push((
                name.to_owned(),
                StatementLines {
                    newmtl: line,
                    ..StatementLines::default()
                },
            ));
            continue;
        }
        let Some((_, lines)) = records.last_mut() else {
            // tobj parses these into a nameless material it then drops, failing (or, for a
            // short colour, panicking) on bad numbers first; it never sees them.
            orphan.get_or_insert(line);
            rewrites.replace(i, "");
            continue;
        };
        let body = strip_comment(raw);
        let mut values = body.split_whitespace();
        values.next();
        // tobj reads numbers from the raw line, where `1.5#note` is not a number: give it the
        // line without its comment.
        let mut rewritten = false;
        match key {
            "Ka" | "Kd" | "Ks" | "Ke" => {
                let mut n = 0;
                let mut first = "";
                for t in values {
                    if n == 0 {
                        first = t;
                        if matches!(t, "spectral" | "xyz") {
                            return Err(err(format!(
                                "`{key} {t}` colours are not supported; give r g b"
                            )));
                        }
                    }
                    finite_f32(t).map_err(|m| err(format!("{key}: {m}")))?;
                    n += 1;
                }
                match n {
                    // `Kd r` means grey r; tobj would panic on it.
                    1 => {
                        rewrites.replace(i, format!("{key} {first} {first} {first}"));
                        rewritten = true;
                    }
                    3 => {}
                    _ => return Err(err(format!("`{key}` needs r g b, found {n} values"))),
                }
                match key {
                    "Kd" => lines.kd = line,
                    "Ks" => lines.ks = line,
                    "Ke" => lines.ke = line,
                    _ => {}
                }
            }
            "Ns" | "Ni" | "d" | "Tr" | "Pm" | "Pr" => {
                let vals: Vec<&str> = values.collect();
                if vals.len() != 1 {
                    return Err(err(format!(
                        "`{key}` needs one number, found {} values",
                        vals.len()
                    )));
                }
                finite_f32(vals[0]).map_err(|m| err(format!("{key}: {m}")))?;
                match key {
                    "Ni" => lines.ni = line,
                    "Pm" => lines.pm = line,
                    "Pr" => lines.pr = line,
                    _ => {}
                }
            }
            "illum" => {
                let vals: Vec<&str> = values.collect();
                if vals.len() != 1 || vals[0].parse::<u8>().is_err() {
                    return Err(err(format!(
                        "`illum` needs one illumination model number 0..10, found {}",
                        quote(strip_comment(raw).trim())
                    )));
                }
            }
            _ if is_texture_statement(key) => {
                let target = values.last().unwrap_or("");
                let mut w = format!(
                    "{file}:{line}: `{key}` ignored in material `{}`: textures are not supported",
                    records.last().map_or("", |r| r.0.as_str())
                );
                if target.is_empty() {
                    w.push_str(" (and it names no file)");
                } else if let Some(dir) = dir {
                    if !dir.join(target).is_file() {
                        w.push_str(&format!(
                            "; the texture file {} is missing too",
                            quote(target)
                        ));
                    }
                }
                warnings.push(w);
                // tobj fails on a texture statement without a file name; it needs none of them.
                rewrites.replace(i, "");
                rewritten = true;
            }
            // Other statements land in tobj's `unknown_param` verbatim; nothing to fix.
            _ => rewritten = true,
        }
        if !rewritten && body.len() != raw.len() {
            rewrites.replace(i, body);
        }
    }
    if let Some(line) = orphan {
        warnings.push(format!(
            "{file}:{line}: statements before the first `newmtl` ignored"
        ));
    }
    Ok((rewrites.apply(text), records))
}

/// An `unknown_param` number of tobj's material (`Pm`, `Pr`; `Ke` in tobj versions without it).
fn extra(m: &tobj::Material, key: &str) -> Option<Vec<f32>> {
    let v = m.unknown_param.get(key)?;
    strip_comment(v)
        .split_whitespace()
        .map(|t| t.parse::<f32>().ok())
        .collect()
}

fn rgb(c: [f32; 3]) -> Vec3 {
    Vec3::from_array(c)
}

/// Applies the material convention to one parsed material.
fn map_material(
    file: &str,
    m: &tobj::Material,
    lines: &StatementLines,
    warnings: &mut Vec<String>,
) -> Result<Material, LoadError> {
    let name = &m.name;
    let at = |line: u32| if line == 0 { lines.newmtl } else { line };
    let bad = |line: u32, message: String| {
        LoadError::parse(file, at(line), format!("material `{name}`: {message}"))
    };
    let non_negative = |c: Vec3, key: &str, line: u32| {
        if c.min_element() < 0.0 {
            Err(bad(line, format!("{key} has a negative component ({c})")))
        } else {
            Ok(c)
        }
    };
    let kd = || -> Result<Vec3, LoadError> {
        let kd = non_negative(m.diffuse.map_or(Vec3::splat(0.8), rgb), "Kd", lines.kd)?;
        Ok(kd)
    };
    let pm = extra(m, "Pm").and_then(|v| v.first().copied());
    let pr = extra(m, "Pr").and_then(|v| v.first().copied());
    if let Some(pr) = pr.filter(|&p| p < 0.0) {
        return Err(bad(lines.pr, format!("roughness Pr = {pr} is negative")));
    }
    let illum = m.illumination_model;

    let surface = if pm.is_some_and(|p| p >= 0.5) {
        let pr = pr.unwrap_or(0.0);
        Material::conductor(kd()?, (pr * pr).max(1e-3))
    } else if illum == Some(7)
        || (m.optical_density.is_some() && m.dissolve.is_some_and(|d| d < 1.0))
    {
        let ior = match m.optical_density {
            Some(ni) if ni > 0.0 => ni,
            Some(ni) => {
                return Err(bad(
                    lines.ni,
                    format!("index of refraction Ni = {ni} must be > 0"),
                ))
            }
            None => {
                warnings.push(format!(
                    "{file}:{}: dielectric material `{name}` has no Ni; using 1.5",
                    lines.newmtl
                ));
                1.5
            }
        };
        let pr = pr.unwrap_or(0.0);
        Material::glass(ior, if pr > 0.0 { pr * pr } else { 0.0 })
    } else if illum == Some(3)
        && pr.is_none()
        && m.specular.is_some_and(|ks| ks.iter().any(|&c| c > 0.0))
    {
        let ks = non_negative(m.specular.map_or(Vec3::ZERO, rgb), "Ks", lines.ks)?;
        Material::mirror(ks)
    } else {
        Material::lambert(kd()?)
    };
    if surface.albedo().max_element() > 1.0 {
        warnings.push(format!(
            "{file}:{}: material `{name}` reflects more than it receives (reflectance {})",
            at(if surface.kind() == MaterialKind::Mirror {
                lines.ks
            } else {
                lines.kd
            }),
            surface.albedo()
        ));
    }

    let ke = match m.emissive {
        Some(ke) => Some(rgb(ke)),
        None => extra(m, "Ke").and_then(|v| (v.len() == 3).then(|| Vec3::new(v[0], v[1], v[2]))),
    };
    match ke {
        Some(ke) if ke.max_element() > 0.0 => {
            let ke = non_negative(ke, "Ke", lines.ke)?;
            Ok(surface.with_emission(ke))
        }
        _ => Ok(surface),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The object materials of `shared/scenes/cornell-materials/cornell-materials.mtl` plus the
    /// box's light and a wall, verbatim (comments included).
    const CORNELL_MATERIALS: &str = "\
newmtl rightWall
  Ns 10.0000
  Ni 1.5000
  illum 2
  Ka 0.14 0.45 0.091 # Green
  Kd 0.14 0.45 0.091
  Ks 0 0 0
  Ke 0 0 0

newmtl light
  Ns 10.0000
  Ni 1.0000
  illum 2
  Ka 0.78 0.78 0.78 # White
  Kd 0.78 0.78 0.78
  Ks 0 0 0
  Ke 17 12 4

# GGX rough conductor (Pm >= 0.5): reflectance Kd, Fresnel 1, alpha = Pr^2 = 0.1225
newmtl gold
  Kd 0.95 0.64 0.34
  Pm 1
  Pr 0.35

# smooth dielectric (illum 7): IOR Ni 1.5 inside, 1.0 outside; d 0 = fully transmissive
newmtl glass
  Kd 1 1 1
  Ni 1.5
  illum 7
  d 0.0

# perfect mirror (illum 3, Ks > 0, no Pr): reflectance Ks
newmtl mirror
  Ks 0.95 0.95 0.95
  illum 3

# rough GGX dielectric (illum 7 with Pr > 0): IOR 1.5, alpha = Pr^2 = 0.16
newmtl frosted
  Kd 1 1 1
  Ni 1.5
  illum 7
  d 0.0
  Pr 0.4
";

    fn parse(text: &str) -> (Vec<MtlMaterial>, Vec<String>) {
        let mut w = Vec::new();
        let m = parse_library("t.mtl", text, None, &mut w).unwrap();
        (m, w)
    }

    fn one(text: &str) -> Material {
        parse(text).0.remove(0).material
    }

    fn err(text: &str) -> String {
        parse_library("t.mtl", text, None, &mut Vec::new())
            .unwrap_err()
            .to_string()
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn cornell_materials_map_as_the_readme_says() {
        let (m, w) = parse(CORNELL_MATERIALS);
        assert!(w.is_empty(), "{w:?}");
        let names: Vec<_> = m.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            ["rightWall", "light", "gold", "glass", "mirror", "frosted"]
        );
        assert_eq!(m[2].line, 20);

        // Ni 1.5 without d < 1 is not glass.
        let wall = m[0].material;
        assert_eq!(wall.kind(), MaterialKind::Lambert);
        assert_eq!(wall.albedo(), Vec3::new(0.14, 0.45, 0.091));
        assert!(!wall.is_emissive());

        let light = m[1].material;
        assert_eq!(light.kind(), MaterialKind::Lambert);
        assert_eq!(light.albedo(), Vec3::splat(0.78));
        assert_eq!(light.emission(), Vec3::new(17.0, 12.0, 4.0));

        let gold = m[2].material;
        assert_eq!(gold.kind(), MaterialKind::Conductor);
        assert_eq!(gold.albedo(), Vec3::new(0.95, 0.64, 0.34));
        assert!(close(gold.alpha, 0.1225), "{}", gold.alpha);

        let glass = m[3].material;
        assert_eq!(glass.kind(), MaterialKind::Glass);
        assert_eq!(glass.ior, 1.5);
        assert_eq!(glass.alpha, 0.0);

        let mirror = m[4].material;
        assert_eq!(mirror.kind(), MaterialKind::Mirror);
        assert_eq!(mirror.albedo(), Vec3::splat(0.95));

        let frosted = m[5].material;
        assert_eq!(frosted.kind(), MaterialKind::RoughGlass);
        assert_eq!(frosted.ior, 1.5);
        assert!(close(frosted.alpha, 0.16), "{}", frosted.alpha);
    }

    #[test]
    fn rule_priority() {
        // Ke on top of a conductor: both.
        let m = one("newmtl a\nKd 0.5 0.5 0.5\nPm 1\nKe 1 2 3\n");
        assert_eq!(m.kind(), MaterialKind::Conductor);
        assert_eq!(m.emission(), Vec3::new(1.0, 2.0, 3.0));
        assert!(close(m.alpha, 1e-3), "no Pr: alpha clamps to 1e-3");
        // Pm beats illum 7; Pm < 0.5 does not count.
        assert_eq!(
            one("newmtl a\nPm 0.5\nillum 7\nNi 1.3\n").kind(),
            MaterialKind::Conductor
        );
        assert_eq!(
            one("newmtl a\nPm 0.49\nillum 7\nNi 1.3\n").kind(),
            MaterialKind::Glass
        );
        // Ni with d < 1 is glass without illum 7; d < 1 alone is not.
        let g = one("newmtl a\nNi 1.33\nd 0.5\n");
        assert_eq!((g.kind(), g.ior), (MaterialKind::Glass, 1.33));
        assert_eq!(
            one("newmtl a\nd 0.5\nKd 0.1 0.2 0.3\n").kind(),
            MaterialKind::Lambert
        );
        // Glass beats mirror.
        assert_eq!(
            one("newmtl a\nillum 7\nNi 1.5\nKs 1 1 1\n").kind(),
            MaterialKind::Glass
        );
        // Mirror needs illum 3, Ks > 0 and no Pr.
        assert_eq!(
            one("newmtl a\nillum 3\nKs 0 0.1 0\n").kind(),
            MaterialKind::Mirror
        );
        assert_eq!(
            one("newmtl a\nillum 3\nKs 0 0 0\n").kind(),
            MaterialKind::Lambert
        );
        assert_eq!(
            one("newmtl a\nillum 3\nKs 1 1 1\nPr 0\n").kind(),
            MaterialKind::Lambert
        );
        assert_eq!(
            one("newmtl a\nillum 2\nKs 1 1 1\n").kind(),
            MaterialKind::Lambert
        );
        // Ke = 0 is no emitter; Kd missing is 0.8 grey.
        let m = one("newmtl a\nKe 0 0 0\n");
        assert!(!m.is_emissive());
        assert_eq!(m.albedo(), Vec3::splat(0.8));
        // Kd r = grey r.
        assert_eq!(one("newmtl a\nKd 0.25\n").albedo(), Vec3::splat(0.25));
    }

    #[test]
    fn bad_libraries_name_file_and_line() {
        for (text, line, what) in [
            ("newmtl a\nKd 0.5 0.5\n", 2, "needs r g b"),
            ("newmtl a\nKd\n", 2, "needs r g b"),
            ("newmtl a\nKe 1 x 1\n", 2, "not a number"),
            ("newmtl a\nKd nan 1 1\n", 2, "not a finite"),
            ("newmtl a\nNi\n", 2, "needs one number"),
            ("newmtl a\nPr 1e99\n", 2, "not a finite"),
            ("newmtl a\nillum seven\n", 2, "illum"),
            ("newmtl a\nKd spectral x.rfl\n", 2, "not supported"),
            ("newmtl\n", 1, "without a material name"),
            ("newmtl a\n\nKd -1 0 0\n", 3, "negative"),
            ("newmtl a\nillum 7\nNi -1\n", 3, "must be > 0"),
            ("newmtl a\nPm 1\nPr -0.1\n", 3, "negative"),
        ] {
            let e = err(text);
            assert!(e.starts_with(&format!("t.mtl:{line}: ")), "{text:?}: {e}");
            assert!(e.contains(what), "{text:?}: {e}");
        }
    }

    #[test]
    fn textures_warn_and_are_ignored() {
        let (m, w) =
            parse("map_Kd early.png\nnewmtl a\nKd 0.5 0.5 0.5\nmap_Kd\nmap_Ks -bm 1 s.png\n");
        assert_eq!(m[0].material.albedo(), Vec3::splat(0.5));
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].starts_with("t.mtl:4: `map_Kd`"), "{w:?}");
        assert!(w[1].starts_with("t.mtl:5: `map_Ks`"), "{w:?}");
        assert!(w[2].starts_with("t.mtl:1: statements before"), "{w:?}");
        // With a folder, a missing texture file is named too.
        let mut w = Vec::new();
        parse_library(
            "t.mtl",
            "newmtl a\nmap_Kd no-such.png\n",
            Some(Path::new(".")),
            &mut w,
        )
        .unwrap();
        assert!(w[0].contains("`no-such.png` is missing"), "{w:?}");
    }
}
