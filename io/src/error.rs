//! The loader's error type: every variant names the file and the line (or the face, material or
//! parameter) at fault, so a user can go straight to the problem.

use std::fmt;

/// Why a scene, material library or camera file could not be loaded.
///
/// `Display` always starts with the file name; where a line is known it reads
/// `file:line: what went wrong`, the form editors and terminals turn into links.
#[derive(Debug)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read at all.
    Io {
        /// The file.
        file: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line of the file is malformed or describes something impossible.
    Parse {
        /// The file.
        file: String,
        /// 1-based line number.
        line: u32,
        /// What is wrong with the line.
        message: String,
    },
    /// The file parsed but holds no usable geometry (empty, or no `f` lines).
    NoGeometry {
        /// The file.
        file: String,
        /// How many lines it has.
        lines: u32,
    },
    /// The OBJ parser (tobj) failed or disagreed with our own validation of the text. This is a
    /// bug in the loader, reported instead of a panic.
    Internal {
        /// The file.
        file: String,
        /// What happened.
        message: String,
    },
}

impl LoadError {
    /// A [`LoadError::Parse`].
    pub(crate) fn parse(file: &str, line: u32, message: impl Into<String>) -> LoadError {
        LoadError::Parse {
            file: file.to_owned(),
            line,
            message: message.into(),
        }
    }

    /// A [`LoadError::Internal`].
    pub(crate) fn internal(file: &str, message: impl Into<String>) -> LoadError {
        LoadError::Internal {
            file: file.to_owned(),
            message: message.into(),
        }
    }

    /// The file at fault.
    pub fn file(&self) -> &str {
        match self {
            LoadError::Io { file, .. }
            | LoadError::Parse { file, .. }
            | LoadError::NoGeometry { file, .. }
            | LoadError::Internal { file, .. } => file,
        }
    }

    /// The 1-based line at fault, where there is one.
    pub fn line(&self) -> Option<u32> {
        match self {
            LoadError::Parse { line, .. } => Some(*line),
            LoadError::NoGeometry { lines, .. } => Some(*lines),
            _ => None,
        }
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Io { file, source } => write!(f, "{file}: cannot read: {source}"),
            LoadError::Parse {
                file,
                line,
                message,
            } => write!(f, "{file}:{line}: {message}"),
            LoadError::NoGeometry { file, lines } => write!(
                f,
                "{file}:{lines}: end of file without a single face (`f` line); nothing to render"
            ),
            LoadError::Internal { file, message } => {
                write!(f, "{file}: internal loader error: {message}")
            }
        }
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LoadError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Why an image could not be written or read.
#[derive(Debug)]
#[non_exhaustive]
pub enum ImageError {
    /// Reading, writing or renaming the file failed.
    Io {
        /// The file.
        file: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The extension is neither `.exr` nor `.png`.
    UnsupportedFormat {
        /// The file.
        file: String,
    },
    /// The pixel buffer does not hold `width × height` pixels, or a size is zero or too large.
    BadSize {
        /// The file.
        file: String,
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// Pixels supplied.
        pixels: usize,
    },
    /// The `image` crate failed to encode or decode.
    Codec {
        /// The file.
        file: String,
        /// The codec's message.
        message: String,
    },
}

impl fmt::Display for ImageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImageError::Io { file, source } => write!(f, "{file}: {source}"),
            ImageError::UnsupportedFormat { file } => write!(
                f,
                "{file}: unsupported image format (use .exr for linear float or .png for sRGB)"
            ),
            ImageError::BadSize {
                file,
                width,
                height,
                pixels,
            } => write!(
                f,
                "{file}: image of {width}x{height} needs {} pixels, got {pixels}",
                u64::from(*width) * u64::from(*height)
            ),
            ImageError::Codec { file, message } => write!(f, "{file}: {message}"),
        }
    }
}

impl std::error::Error for ImageError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ImageError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
