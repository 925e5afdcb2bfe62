//! Shared helpers for the line-oriented text formats (OBJ, MTL): checking that bytes are text,
//! parsing numbers the way tobj does (but rejecting NaN and infinity), quoting bad tokens in
//! messages, and building the corrected copy of a file that tobj is given when some lines need
//! rewriting.

use std::borrow::Cow;

use crate::error::LoadError;

/// Checks that `bytes` is UTF-8 text without binary control characters and with `\n` or `\r\n`
/// line ends. Returns the text without a leading byte-order mark.
pub(crate) fn check_text<'a>(file: &str, bytes: &'a [u8]) -> Result<&'a str, LoadError> {
    let line_of = |offset: usize| -> u32 {
        let n = bytes[..offset].iter().filter(|&&b| b == b'\n').count();
        u32::try_from(n + 1).unwrap_or(u32::MAX)
    };
    let text = std::str::from_utf8(bytes).map_err(|e| {
        LoadError::parse(
            file,
            line_of(e.valid_up_to()),
            "invalid UTF-8: this is not a text file (binary data?)",
        )
    })?;
    // Tab, vertical tab and form feed are whitespace to `split_whitespace`; every other control
    // character means binary data. A `\r` must start a `\r\n` pair: with bare `\r` line ends
    // (classic Mac) the whole file would read as one line.
    for (i, &b) in bytes.iter().enumerate() {
        let bad = match b {
            b'\t' | b'\n' | 0x0b | 0x0c => false,
            b'\r' => bytes.get(i + 1) != Some(&b'\n'),
            0..=0x1f | 0x7f => true,
            _ => false,
        };
        if bad {
            let message = if b == b'\r' {
                "carriage return without line feed (classic Mac line ends are not supported)"
                    .to_owned()
            } else {
                format!("control character 0x{b:02x}: this is not a text file (binary data?)")
            };
            return Err(LoadError::parse(file, line_of(i), message));
        }
    }
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// The 1-based number of line `index` (0-based), saturated to `u32`.
pub(crate) fn line_no(index: usize) -> u32 {
    u32::try_from(index + 1).unwrap_or(u32::MAX)
}

/// A token as it appears in an error message: escaped and cut to a readable length.
pub(crate) fn quote(token: &str) -> String {
    let mut s: String = token
        .chars()
        .take(40)
        .flat_map(char::escape_debug)
        .collect();
    if token.chars().count() > 40 {
        s.push('…');
    }
    format!("`{s}`")
}

/// Parses a finite `f32` with the same grammar tobj uses (`f32::from_str`).
pub(crate) fn finite_f32(token: &str) -> Result<f32, String> {
    match token.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("{} is not a finite number", quote(token))),
        Err(_) => Err(format!("{} is not a number", quote(token))),
    }
}

/// `line` with everything from the first `#` on removed.
pub(crate) fn strip_comment(line: &str) -> &str {
    line.split_once('#').map_or(line, |(before, _)| before)
}

/// Replacements for some lines of a text, applied in one pass.
#[derive(Default)]
pub(crate) struct Rewrites<'a> {
    /// (0-based line index, new content), in increasing line order.
    edits: Vec<(usize, Cow<'a, str>)>,
}

impl<'a> Rewrites<'a> {
    /// Replaces line `index` (which must come after every line replaced so far).
    pub(crate) fn replace(&mut self, index: usize, with: impl Into<Cow<'a, str>>) {
        debug_assert!(self.edits.last().is_none_or(|(i, _)| *i < index));
        self.edits.push((index, with.into()));
    }

    /// The text with the replacements made; the original when there are none. Line count and
    /// numbering are unchanged.
    pub(crate) fn apply(self, text: &'a str) -> Cow<'a, str> {
        if self.edits.is_empty() {
            return Cow::Borrowed(text);
        }
        let mut out = String::with_capacity(text.len() + 64);
        let mut edits = self.edits.into_iter().peekable();
        for (i, line) in text.lines().enumerate() {
            match edits.next_if(|(j, _)| *j == i) {
                Some((_, new)) => out.push_str(&new),
                None => out.push_str(line),
            }
            out.push('\n');
        }
        Cow::Owned(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_checks_name_the_line() {
        let e = check_text("a.obj", b"v 1 2 3\nv 1 \x00 2\n").unwrap_err();
        assert_eq!(e.line(), Some(2));
        let e = check_text("a.obj", b"v 1 2 3\n\n\xff\xfe").unwrap_err();
        assert_eq!(e.line(), Some(3));
        assert!(e.to_string().starts_with("a.obj:3:"), "{e}");
        let e = check_text("a.obj", b"v 1 2 3\rv 1 2 3\r").unwrap_err();
        assert_eq!(e.line(), Some(1));
        assert_eq!(check_text("a", b"\xef\xbb\xbfv 1\r\n").unwrap(), "v 1\r\n");
    }

    #[test]
    fn numbers_must_be_finite() {
        assert_eq!(finite_f32("1e3"), Ok(1000.0));
        assert!(finite_f32("nan").is_err());
        assert!(finite_f32("inf").is_err());
        assert!(finite_f32("1e39").is_err());
        assert!(finite_f32("1,5").is_err());
    }

    #[test]
    fn rewrites_keep_line_numbers() {
        let mut r = Rewrites::default();
        r.replace(1, "B");
        assert_eq!(r.apply("a\r\nb\nc"), "a\nB\nc\n");
        assert_eq!(Rewrites::default().apply("a\nb"), "a\nb");
    }
}
