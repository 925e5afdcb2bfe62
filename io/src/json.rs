//! A small JSON reader (RFC 8259) for `camera.json`, keeping the line of every value so that
//! errors can point at it. Nesting is limited, so no input can exhaust the stack.

use crate::error::LoadError;
use crate::text::quote;

/// Deepest nesting of arrays and objects accepted.
const MAX_DEPTH: usize = 64;

/// A JSON value.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Json {
    /// `null`.
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// A number.
    Number(f64),
    /// A string.
    String(String),
    /// An array.
    Array(Vec<Value>),
    /// An object, members in file order (duplicates kept; readers decide).
    Object(Vec<(String, Value)>),
}

/// A JSON value and the 1-based line it starts on.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Value {
    /// The value.
    pub json: Json,
    /// Where it starts.
    pub line: u32,
}

/// Parses one JSON document (`file` names it in errors).
pub(crate) fn parse(file: &str, text: &str) -> Result<Value, LoadError> {
    let mut p = Parser {
        file,
        s: text.as_bytes(),
        pos: 0,
        line: 1,
    };
    p.skip_space();
    let v = p.value(0)?;
    p.skip_space();
    if p.pos < p.s.len() {
        return Err(p.error("unexpected text after the JSON value"));
    }
    Ok(v)
}

struct Parser<'a> {
    file: &'a str,
    s: &'a [u8],
    pos: usize,
    line: u32,
}

impl Parser<'_> {
    fn error(&self, message: impl Into<String>) -> LoadError {
        LoadError::parse(self.file, self.line, message)
    }

    fn error_at(&self, line: u32, message: &str) -> LoadError {
        LoadError::parse(self.file, line, message)
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    fn skip_space(&mut self) {
        while let Some(c) = self.peek() {
            match c {
                b'\n' => self.line = self.line.saturating_add(1),
                b' ' | b'\t' | b'\r' => {}
                _ => return,
            }
            self.pos += 1;
        }
    }

    fn expect(&mut self, c: u8) -> Result<(), LoadError> {
        self.skip_space();
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected `{}`", c as char)))
        }
    }

    fn value(&mut self, depth: usize) -> Result<Value, LoadError> {
        self.skip_space();
        let line = self.line;
        let json = match self.peek() {
            None => return Err(self.error("unexpected end of file (truncated JSON?)")),
            Some(b'{') => {
                self.nest(depth)?;
                let mut members = Vec::new();
                self.pos += 1;
                self.skip_space();
                if self.peek() == Some(b'}') {
                    self.pos += 1;
                } else {
                    loop {
                        self.skip_space();
                        if self.peek() != Some(b'"') {
                            return Err(self.error("expected a member name in double quotes"));
                        }
                        let key = self.string()?;
                        self.expect(b':')?;
                        members.push((key, self.value(depth + 1)?));
                        let end = self.line;
                        self.skip_space();
                        match self.peek() {
                            Some(b',') => self.pos += 1,
                            Some(b'}') => {
                                self.pos += 1;
                                break;
                            }
                            _ => {
                                return Err(
                                    self.error_at(end, "expected `,` or `}` after this value")
                                )
                            }
                        }
                    }
                }
                Json::Object(members)
            }
            Some(b'[') => {
                self.nest(depth)?;
                let mut items = Vec::new();
                self.pos += 1;
                self.skip_space();
                if self.peek() == Some(b']') {
                    self.pos += 1;
                } else {
                    loop {
                        items.push(self.value(depth + 1)?);
                        let end = self.line;
                        self.skip_space();
                        match self.peek() {
                            Some(b',') => self.pos += 1,
                            Some(b']') => {
                                self.pos += 1;
                                break;
                            }
                            _ => {
                                return Err(
                                    self.error_at(end, "expected `,` or `]` after this value")
                                )
                            }
                        }
                    }
                }
                Json::Array(items)
            }
            Some(b'"') => Json::String(self.string()?),
            Some(b't') => self.word("true", Json::Bool(true))?,
            Some(b'f') => self.word("false", Json::Bool(false))?,
            Some(b'n') => self.word("null", Json::Null)?,
            Some(b'-' | b'0'..=b'9') => Json::Number(self.number()?),
            Some(_) => {
                let rest = std::str::from_utf8(&self.s[self.pos..]).unwrap_or("");
                let token = rest.split(|c: char| c.is_whitespace()).next().unwrap_or("");
                return Err(self.error(format!("unexpected {}", quote(token))));
            }
        };
        Ok(Value { json, line })
    }

    fn nest(&self, depth: usize) -> Result<(), LoadError> {
        if depth >= MAX_DEPTH {
            Err(self.error(format!("nested deeper than {MAX_DEPTH} levels")))
        } else {
            Ok(())
        }
    }

    fn word(&mut self, word: &str, json: Json) -> Result<Json, LoadError> {
        if self.s[self.pos..].starts_with(word.as_bytes()) {
            self.pos += word.len();
            Ok(json)
        } else {
            Err(self.error(format!("expected `{word}`")))
        }
    }

    fn number(&mut self) -> Result<f64, LoadError> {
        let start = self.pos;
        let digits = |p: &mut Self| {
            let from = p.pos;
            while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                p.pos += 1;
            }
            p.pos > from
        };
        if self.peek() == Some(b'-') {
            self.pos += 1;
        }
        let int_start = self.pos;
        if !digits(self) {
            return Err(self.error("a number needs digits"));
        }
        if self.s[int_start] == b'0' && self.pos - int_start > 1 {
            return Err(self.error("numbers must not have leading zeros"));
        }
        if self.peek() == Some(b'.') {
            self.pos += 1;
            if !digits(self) {
                return Err(self.error("a decimal point needs digits after it"));
            }
        }
        if matches!(self.peek(), Some(b'e' | b'E')) {
            self.pos += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.pos += 1;
            }
            if !digits(self) {
                return Err(self.error("an exponent needs digits"));
            }
        }
        let text = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("");
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(format!("number {} is out of range", quote(text)))),
        }
    }

    fn string(&mut self) -> Result<String, LoadError> {
        self.pos += 1; // opening quote
        let mut out = String::new();
        loop {
            let rest = &self.s[self.pos..];
            let Some(i) = rest
                .iter()
                .position(|&c| c == b'"' || c == b'\\' || c < 0x20)
            else {
                return Err(self.error("unterminated string"));
            };
            out.push_str(std::str::from_utf8(&rest[..i]).map_err(|_| self.error("invalid UTF-8"))?);
            self.pos += i;
            match self.s[self.pos] {
                b'"' => {
                    self.pos += 1;
                    return Ok(out);
                }
                b'\\' => {
                    let esc = self.s.get(self.pos + 1).copied();
                    self.pos += 2;
                    match esc {
                        Some(b'"') => out.push('"'),
                        Some(b'\\') => out.push('\\'),
                        Some(b'/') => out.push('/'),
                        Some(b'b') => out.push('\u{8}'),
                        Some(b'f') => out.push('\u{c}'),
                        Some(b'n') => out.push('\n'),
                        Some(b'r') => out.push('\r'),
                        Some(b't') => out.push('\t'),
                        Some(b'u') => {
                            let hi = self.hex4()?;
                            let c = if (0xd800..0xdc00).contains(&hi)
                                && self.s[self.pos..].starts_with(b"\\u")
                            {
                                self.pos += 2;
                                let lo = self.hex4()?;
                                if (0xdc00..0xe000).contains(&lo) {
                                    char::from_u32(0x10000 + ((hi - 0xd800) << 10) + (lo - 0xdc00))
                                } else {
                                    None
                                }
                            } else {
                                char::from_u32(hi)
                            };
                            out.push(c.unwrap_or(char::REPLACEMENT_CHARACTER));
                        }
                        _ => return Err(self.error("invalid escape in string")),
                    }
                }
                _ => return Err(self.error("control character in string (unterminated?)")),
            }
        }
    }

    fn hex4(&mut self) -> Result<u32, LoadError> {
        let h = self
            .s
            .get(self.pos..self.pos + 4)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or_else(|| self.error("`\\u` needs 4 hex digits"))?;
        self.pos += 4;
        Ok(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_values_with_lines() {
        let v = parse(
            "c.json",
            "{\n \"a\": [1, -2.5e1],\n \"b\": \"x\\u00e9\\n\",\n \"c\": null}",
        )
        .unwrap();
        let Json::Object(m) = v.json else { panic!() };
        assert_eq!(m[0].0, "a");
        assert_eq!(m[0].1.line, 2);
        let Json::Array(a) = &m[0].1.json else {
            panic!()
        };
        assert_eq!(a[1].json, Json::Number(-25.0));
        assert_eq!(m[1].1.json, Json::String("xé\n".into()));
        assert_eq!(m[2].1.line, 4);
    }

    #[test]
    fn errors_name_the_line() {
        for (text, line) in [
            ("{\n\"a\": 1,\n}", 3),
            ("{\"a\": [1, 2", 1),
            ("\n\n[01]", 3),
            ("{\"a\": tru}", 1),
            ("[1e999]", 1),
            ("{\"a\" 1}", 1),
            ("\"abc", 1),
            ("[1] x", 1),
            ("", 1),
        ] {
            let e = parse("c.json", text).unwrap_err();
            assert_eq!(e.line(), Some(line), "{text:?}: {e}");
        }
        let deep = "[".repeat(100_000);
        assert!(parse("c.json", &deep).is_err());
    }

    #[test]
    fn escapes() {
        let v = parse("c.json", r#""\ud83d\ude00 \ud83d \u0041\/\t""#).unwrap();
        assert_eq!(v.json, Json::String("😀 \u{fffd} A/\t".into()));
        assert!(parse("c.json", r#""\x""#).is_err());
        assert!(parse("c.json", r#""\u12""#).is_err());
        assert!(parse("c.json", "\"\\").is_err());
    }

    /// Every prefix and many single-byte corruptions of a camera file parse or fail cleanly.
    #[test]
    fn corruption_never_panics() {
        let text = r#"{"eye": [0.0, 1.0, 3.9], "look_at": [0, 1e0, -0.5], "note": "a\"b\u00e9", "x": [true, false, null, {}]}"#;
        for cut in 0..text.len() {
            let _ = parse("c.json", &text[..cut]);
        }
        let bytes = text.as_bytes();
        for i in 0..bytes.len() {
            for b in *b"\"\\[]{},:-e.0 u" {
                let mut m = bytes.to_vec();
                m[i] = b;
                if let Ok(t) = std::str::from_utf8(&m) {
                    let _ = parse("c.json", t);
                    let _ = crate::camera_json::parse_camera_json("c.json", t);
                }
            }
        }
    }
}
