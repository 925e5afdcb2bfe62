//! The validation pass over an OBJ file, run before tobj sees it.
//!
//! tobj reports errors without line numbers, silently ignores some malformed input, and can
//! misread some legal input (a trailing `# comment` on a face, `l` polylines of three points,
//! which it turns into triangles, vertex colours on only some vertices). So one fast pass over
//! the lines checks everything tobj will rely on and reports `file:line: what` for the first
//! problem; lines tobj would misread are rewritten (the line count never changes). Everything
//! this pass accepts is safe to hand to tobj.
//!
//! The pass also records, per face in file order, what tobj does not give back: the source line,
//! the `usemtl` name in force, the vertex count and whether every vertex has a `vn`.

use std::borrow::Cow;
use std::collections::HashMap;

use crate::error::LoadError;
use crate::text::{finite_f32, line_no, quote, strip_comment, Rewrites};

/// [`FaceInfo::material`] of a face that comes before any `usemtl`.
pub(crate) const NO_MATERIAL: u32 = u32::MAX;

/// The most triangles a scene may hold (core numbers them with `u32`, `u32::MAX` = miss).
const MAX_TRIANGLES: usize = u32::MAX as usize - 2;

/// What the pass learnt about one face (`f` line).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FaceInfo {
    /// 1-based source line.
    pub line: u32,
    /// Index into [`ObjScan::material_names`], or [`NO_MATERIAL`].
    pub material: u32,
    /// Number of vertices (≥ 3).
    pub arity: u32,
    /// Every vertex of the face has a `vn` index.
    pub normals: bool,
}

/// The result of [`scan`].
pub(crate) struct ObjScan<'a> {
    /// Every face, in file order.
    pub faces: Vec<FaceInfo>,
    /// `usemtl` names in order of first use, with the line of first use.
    pub material_names: Vec<(&'a str, u32)>,
    /// `mtllib` arguments with their lines.
    pub mtllibs: Vec<(&'a str, u32)>,
    /// The text tobj should parse (the input, or a copy with some lines rewritten).
    pub text: Cow<'a, str>,
    /// Warnings (ignored statements and the like), each naming file and line.
    pub warnings: Vec<String>,
    /// Triangles after fan triangulation.
    pub triangles: usize,
}

/// Statements that are legal OBJ but that Candela ignores: (keyword, what it is).
const IGNORED: &[(&str, &str)] = &[
    ("p", "point"),
    ("vp", "free-form geometry"),
    ("cstype", "free-form geometry"),
    ("deg", "free-form geometry"),
    ("bmat", "free-form geometry"),
    ("step", "free-form geometry"),
    ("curv", "free-form geometry"),
    ("curv2", "free-form geometry"),
    ("surf", "free-form geometry"),
    ("parm", "free-form geometry"),
    ("trim", "free-form geometry"),
    ("hole", "free-form geometry"),
    ("scrv", "free-form geometry"),
    ("sp", "free-form geometry"),
    ("end", "free-form geometry"),
    ("con", "free-form geometry"),
    ("call", "file inclusion"),
    ("csh", "shell command"),
    ("usemap", "texture map"),
    ("maplib", "texture map library"),
];

/// Statements that carry nothing Candela needs and are skipped without a word.
const SILENT: &[&str] = &[
    "g",
    "o",
    "s",
    "mg",
    "lod",
    "bevel",
    "c_interp",
    "d_interp",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "res",
];

/// Validates `text` (the contents of `file`) and collects per-face information.
pub(crate) fn scan<'a>(file: &str, text: &'a str) -> Result<ObjScan<'a>, LoadError> {
    let mut faces = Vec::new();
    let mut material_names: Vec<(&'a str, u32)> = Vec::new();
    let mut material_index: HashMap<&'a str, u32> = HashMap::new();
    let mut mtllibs = Vec::new();
    let mut rewrites = Rewrites::default();
    let mut warnings = Vec::new();
    // Statements skipped with a warning: (keyword, what, first line, count).
    let mut skipped: Vec<(&str, &str, u32, usize)> = Vec::new();
    let mut partial_normals = (0usize, 0u32);
    // Numbers of `v`, `vt`, `vn` lines so far: relative indices count back from these.
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    let mut triangles = 0usize;
    let mut material = NO_MATERIAL;
    let mut lines = 0u32;

    for (i, raw) in text.lines().enumerate() {
        let line = line_no(i);
        lines = line;
        let err = |message: String| LoadError::parse(file, line, message);
        let mut words = raw.split_whitespace();
        let Some(key) = words.next() else { continue };
        if key.starts_with('#') {
            continue;
        }
        match key {
            "v" | "vn" | "vt" | "f" | "l" => {
                let body = strip_comment(raw);
                let mut values = body.split_whitespace();
                values.next();
                let mut rewritten = false;
                match key {
                    "v" => {
                        let mut tok = [""; 7];
                        let mut x = [0f32; 7];
                        let mut n = 0;
                        for t in values {
                            if n == 7 {
                                return Err(err("`v` has more than 7 values; expected x y z, x y z w or x y z r g b".into()));
                            }
                            x[n] = finite_f32(t).map_err(|m| err(format!("vertex: {m}")))?;
                            tok[n] = t;
                            n += 1;
                        }
                        let divide = |w: f32| -> Result<(), LoadError> {
                            if w == 0.0 {
                                return Err(err("vertex weight w is 0".into()));
                            }
                            if x[..3].iter().any(|c| !(c / w).is_finite()) {
                                return Err(err(format!(
                                    "vertex x/w, y/w or z/w is not finite (w = {w})"
                                )));
                            }
                            Ok(())
                        };
                        match n {
                            3 => {}
                            4 => divide(x[3])?,
                            6 | 7 => {
                                // Vertex colours: tobj keeps them, and fails if only some
                                // vertices have them. Candela does not use them: drop them.
                                if n == 7 {
                                    divide(x[3])?;
                                }
                                let keep = if n == 7 { 4 } else { 3 };
                                rewrites.replace(i, format!("v {}", tok[..keep].join(" ")));
                                rewritten = true;
                            }
                            _ => {
                                return Err(err(format!(
                                    "`v` needs x y z (optionally w, or r g b), found {n} value{}",
                                    if n == 1 { "" } else { "s" }
                                )))
                            }
                        }
                        nv += 1;
                        if nv >= u32::MAX as usize {
                            return Err(err("more than 2^32 - 1 vertices".into()));
                        }
                    }
                    "vn" => {
                        let mut n = 0;
                        for t in values {
                            finite_f32(t).map_err(|m| err(format!("normal: {m}")))?;
                            n += 1;
                        }
                        if n != 3 {
                            return Err(err(format!("`vn` needs 3 values, found {n}")));
                        }
                        nvn += 1;
                    }
                    "vt" => {
                        let mut n = 0;
                        let mut first = "";
                        for t in values {
                            finite_f32(t).map_err(|m| err(format!("texture coordinate: {m}")))?;
                            if n == 0 {
                                first = t;
                            }
                            n += 1;
                        }
                        match n {
                            1 => {
                                // `vt u` is legal (v defaults to 0); tobj wants two numbers.
                                rewrites.replace(i, format!("vt {first} 0"));
                                rewritten = true;
                            }
                            2 | 3 => {}
                            _ => {
                                return Err(err(format!(
                                    "`vt` needs 1 to 3 values (u [v [w]]), found {n}"
                                )))
                            }
                        }
                        nvt += 1;
                    }
                    "f" => {
                        let mut arity = 0u32;
                        let mut with_normal = 0u32;
                        for t in values {
                            let has_vn = face_vertex(t, nv, nvt, nvn).map_err(|m| {
                                err(format!("face vertex {}: {m}", arity as usize + 1))
                            })?;
                            arity = arity.saturating_add(1);
                            with_normal += u32::from(has_vn);
                        }
                        if arity < 3 {
                            return Err(err(format!(
                                "face has {arity} vertex index{}; a face needs at least 3",
                                if arity == 1 { "" } else { "es" }
                            )));
                        }
                        triangles += arity as usize - 2;
                        if triangles > MAX_TRIANGLES {
                            return Err(err("more than 2^32 - 2 triangles".into()));
                        }
                        if with_normal != 0 && with_normal != arity {
                            if partial_normals.0 == 0 {
                                partial_normals.1 = line;
                            }
                            partial_normals.0 += 1;
                        }
                        faces.push(FaceInfo {
                            line,
                            material,
                            arity,
                            normals: with_normal == arity,
                        });
                    }
                    _ => {
                        // `l`: polylines are not surfaces. tobj would turn a three-point
                        // polyline into a triangle, so it never sees them.
                        note_skipped(&mut skipped, "l", "polyline", line);
                        rewrites.replace(i, "");
                        rewritten = true;
                    }
                }
                if !rewritten && body.len() != raw.len() {
                    rewrites.replace(i, body);
                }
            }
            "usemtl" => {
                let name = raw.trim_start()["usemtl".len()..].trim();
                if name.is_empty() {
                    return Err(err("`usemtl` without a material name".into()));
                }
                material = *material_index.entry(name).or_insert_with(|| {
                    material_names.push((name, line));
                    (material_names.len() - 1) as u32
                });
                // tobj splits the name off at the first space; with only tabs it would fail.
                // It needs no material names (we assign materials ourselves).
                if raw
                    .split_once(' ')
                    .is_none_or(|(_, rest)| rest.trim().is_empty())
                {
                    rewrites.replace(i, "");
                }
            }
            "mtllib" => {
                let name = raw.trim_start()["mtllib".len()..].trim();
                if name.is_empty() {
                    warnings.push(format!(
                        "{file}:{line}: `mtllib` without a file name ignored"
                    ));
                } else {
                    mtllibs.push((name, line));
                }
            }
            _ if SILENT.contains(&key) => {}
            _ => match IGNORED.iter().find(|(k, _)| *k == key) {
                Some(&(k, what)) => note_skipped(&mut skipped, k, what, line),
                None => {
                    return Err(err(format!(
                        "unknown statement {} (not OBJ, or a corrupt file)",
                        quote(key)
                    )))
                }
            },
        }
    }

    if faces.is_empty() {
        return Err(LoadError::NoGeometry {
            file: file.to_owned(),
            lines: lines.max(1),
        });
    }
    for (key, what, first, count) in skipped {
        warnings.push(format!(
            "{file}:{first}: {count} `{key}` ({what}) statement{} ignored",
            if count == 1 { "" } else { "s" }
        ));
    }
    if partial_normals.0 > 0 {
        warnings.push(format!(
            "{file}:{}: {} face{} with `vn` on only some vertices shaded flat",
            partial_normals.1,
            partial_normals.0,
            if partial_normals.0 == 1 { "" } else { "s" }
        ));
    }
    Ok(ObjScan {
        faces,
        material_names,
        mtllibs,
        text: rewrites.apply(text),
        warnings,
        triangles,
    })
}

fn note_skipped<'k>(
    skipped: &mut Vec<(&'k str, &'k str, u32, usize)>,
    key: &'k str,
    what: &'k str,
    line: u32,
) {
    match skipped.iter_mut().find(|s| s.0 == key) {
        Some(s) => s.3 += 1,
        None => skipped.push((key, what, line, 1)),
    }
}

/// Checks one face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn` against the numbers of positions,
/// texture coordinates and normals defined so far. Returns whether it has a normal.
fn face_vertex(token: &str, nv: usize, nvt: usize, nvn: usize) -> Result<bool, String> {
    let mut parts = token.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next().unwrap_or("");
    let vn = parts.next().unwrap_or("");
    if parts.next().is_some() {
        return Err(format!(
            "{} has more than 3 indices (v/vt/vn)",
            quote(token)
        ));
    }
    if v.is_empty() {
        return Err(format!("{} has no position index", quote(token)));
    }
    resolve(v, nv, "position")?;
    if !vt.is_empty() {
        resolve(vt, nvt, "texture coordinate")?;
    }
    if !vn.is_empty() {
        resolve(vn, nvn, "normal")?;
    }
    Ok(!vn.is_empty())
}

/// A 1-based (or negative, relative) OBJ index into a list of `count` elements, 0-based.
fn resolve(index: &str, count: usize, what: &str) -> Result<usize, String> {
    // tobj parses indices as `isize`; so do we, so that both accept exactly the same text.
    let x: isize = index
        .parse()
        .map_err(|_| format!("{what} index {} is not an integer", quote(index)))?;
    let plural = if count == 1 { "" } else { "s" };
    if x == 0 {
        Err(format!("{what} index 0 (OBJ indices start at 1)"))
    } else if x > 0 {
        let i = x as usize - 1;
        if i < count {
            Ok(i)
        } else {
            Err(format!(
                "{what} index {x} is out of range: {count} {what}{plural} defined so far"
            ))
        }
    } else {
        let back = x.unsigned_abs();
        if back <= count {
            Ok(count - back)
        } else {
            Err(format!(
                "relative {what} index {x} reaches before the first {what}: {count} defined so far"
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(obj: &str) -> String {
        match scan("t.obj", obj) {
            Ok(_) => panic!("accepted: {obj:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn indices_resolve_like_obj() {
        assert_eq!(resolve("1", 3, "position"), Ok(0));
        assert_eq!(resolve("3", 3, "position"), Ok(2));
        assert_eq!(resolve("-1", 3, "position"), Ok(2));
        assert_eq!(resolve("-3", 3, "position"), Ok(0));
        assert!(resolve("4", 3, "position").is_err());
        assert!(resolve("-4", 3, "position").is_err());
        assert!(resolve("0", 3, "position").is_err());
        assert!(resolve("1.5", 3, "position").is_err());
        assert!(resolve("99999999999999999999999", 3, "position").is_err());
        assert!(resolve("-9223372036854775808", 3, "position").is_err());
    }

    #[test]
    fn errors_name_the_line() {
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (bad, what) in [
            ("f 1 2 4", "out of range"),
            ("f 1 2 0", "index 0"),
            ("f 1 2 -4", "before the first"),
            ("f 1 2", "at least 3"),
            ("f 1 2 x", "not an integer"),
            ("f 1 2 3/1", "texture coordinate index 1 is out of range"),
            ("f 1 2 3//1", "normal index 1 is out of range"),
            ("f 1 2 1/2/3/4", "more than 3 indices"),
            ("f 1 2 /1/", "no position index"),
            ("v 1 2", "found 2 values"),
            ("v 1 2 nan", "not a finite number"),
            ("v 1 2 inf", "not a finite number"),
            ("v 1 2 3 0", "weight w is 0"),
            ("v 1e30 2 3 1e-30", "not finite"),
            ("vn 1 0", "needs 3 values"),
            ("vn 1 0 NaN", "not a finite"),
            ("vt", "1 to 3 values"),
            ("usemtl", "without a material name"),
            ("bogus 1 2 3", "unknown statement"),
        ] {
            let e = error_of(&format!("{v}{bad}\nf 1 2 3\n"));
            assert!(e.starts_with("t.obj:4: "), "{bad}: {e}");
            assert!(e.contains(what), "{bad}: {e}");
        }
    }

    #[test]
    fn records_faces_and_rewrites_what_tobj_misreads() {
        let obj = "v 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\nvn 0 0 1\nvt 0.5\n\
                   usemtl\ta\nf 1 2 3 # comment\nl 1 2 3\nusemtl b\nf 1//1 2//1 3//1 1//1\n\
                   f 1//1 2 3\n";
        let s = scan("t.obj", obj).unwrap();
        assert_eq!(s.triangles, 4);
        assert_eq!(s.material_names, vec![("a", 6), ("b", 9)]);
        let f: Vec<_> = s
            .faces
            .iter()
            .map(|f| (f.line, f.material, f.arity, f.normals))
            .collect();
        assert_eq!(
            f,
            vec![(7, 0, 3, false), (10, 1, 4, true), (11, 1, 3, false)]
        );
        let lines: Vec<_> = s.text.lines().collect();
        assert_eq!(lines[1], "v 1 0 0");
        assert_eq!(lines[4], "vt 0.5 0");
        assert_eq!(lines[5], "");
        assert_eq!(lines[6], "f 1 2 3 ");
        assert_eq!(lines[7], "");
        assert_eq!(lines.len(), obj.lines().count());
        assert!(
            s.warnings.iter().any(|w| w.contains("t.obj:8: 1 `l`")),
            "{:?}",
            s.warnings
        );
        assert!(
            s.warnings.iter().any(|w| w.starts_with("t.obj:11:")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn empty_and_faceless_files_are_errors() {
        assert!(error_of("").starts_with("t.obj:1:"));
        assert!(error_of("# nothing\nv 1 2 3\n").starts_with("t.obj:2:"));
    }
}
