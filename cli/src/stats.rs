//! `--stats` JSON (DESIGN.md's fields).

use std::fmt::Write;

/// One JSON value.
pub enum Value {
    /// A string.
    Str(String),
    /// A number (non-finite numbers are written as null).
    Num(f64),
}

/// Formats `fields` as a flat JSON object.
pub fn to_json(fields: &[(&str, Value)]) -> String {
    let mut s = String::from("{\n");
    for (i, (k, v)) in fields.iter().enumerate() {
        let _ = write!(s, "  \"{}\": ", escape(k));
        match v {
            Value::Str(t) => {
                let _ = write!(s, "\"{}\"", escape(t));
            }
            Value::Num(n) if n.is_finite() => {
                if n.fract() == 0.0 && n.abs() < 1e15 {
                    let _ = write!(s, "{}", *n as i64);
                } else {
                    let _ = write!(s, "{n}");
                }
            }
            Value::Num(_) => s.push_str("null"),
        }
        s.push_str(if i + 1 < fields.len() { ",\n" } else { "\n" });
    }
    s.push_str("}\n");
    s
}

fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o
}
