//! Images: OpenEXR (linear float RGB) and PNG (8-bit sRGB) through the `image` crate, written
//! atomically, plus box downsampling for comparing against references at lower resolution.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use image::codecs::openexr::OpenExrEncoder;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, ImageFormat, ImageReader};

use crate::error::ImageError;

/// The two output formats, chosen by extension.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Format {
    Exr,
    Png,
}

fn format_of(path: &Path) -> Option<Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "exr" => Some(Format::Exr),
        "png" => Some(Format::Png),
        _ => None,
    }
}

/// Writes an image of `width × height` pixels (row-major, top row first) to `path`: `.exr` as
/// linear 32-bit float RGB, `.png` as 8-bit sRGB (the sRGB transfer curve, clamped to [0, 1],
/// NaN written as 0). The extension decides, case-insensitively.
///
/// The image goes to a temporary file in the same folder, which is flushed to disk and then
/// renamed over `path`: readers see the old file or the complete new one, never half an image,
/// and no temporary file is left behind on failure.
pub fn write_image(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[[f32; 3]],
) -> Result<(), ImageError> {
    let file = path.display().to_string();
    let format =
        format_of(path).ok_or_else(|| ImageError::UnsupportedFormat { file: file.clone() })?;
    let pixels = u64::from(width) * u64::from(height);
    if width == 0 || height == 0 || pixels != rgb.len() as u64 {
        return Err(ImageError::BadSize {
            file,
            width,
            height,
            pixels: rgb.len(),
        });
    }
    let bytes: Vec<u8> = match format {
        Format::Exr => rgb.iter().flatten().flat_map(|c| c.to_ne_bytes()).collect(),
        Format::Png => rgb.iter().flatten().map(|&c| srgb_u8(c)).collect(),
    };
    let io_error = |source| ImageError::Io {
        file: file.clone(),
        source,
    };
    let tmp = temp_path(path);
    let result = (|| {
        let out = File::create_new(&tmp).map_err(io_error)?;
        let mut writer = BufWriter::new(out);
        let encoded = catch_unwind(AssertUnwindSafe(|| match format {
            Format::Exr => OpenExrEncoder::new(&mut writer).write_image(
                &bytes,
                width,
                height,
                ExtendedColorType::Rgb32F,
            ),
            Format::Png => PngEncoder::new(&mut writer).write_image(
                &bytes,
                width,
                height,
                ExtendedColorType::Rgb8,
            ),
        }));
        match encoded {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(ImageError::Codec {
                    file: file.clone(),
                    message: e.to_string(),
                })
            }
            Err(_) => {
                return Err(ImageError::Codec {
                    file: file.clone(),
                    message: "the encoder panicked".into(),
                })
            }
        }
        writer.flush().map_err(io_error)?;
        let out = writer.into_inner().map_err(|e| io_error(e.into_error()))?;
        out.sync_all().map_err(io_error)?;
        drop(out);
        std::fs::rename(&tmp, path).map_err(io_error)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A fresh temporary name beside `path`: `.<name>.<pid>.<n>.tmp`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map_or_else(|| "image".into(), |n| n.to_string_lossy());
    let tmp = format!(".{name}.{}.{n}.tmp", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Linear to 8-bit sRGB: the IEC 61966-2-1 curve, clamped, rounded to nearest; NaN → 0.
pub(crate) fn srgb_u8(linear: f32) -> u8 {
    if linear.is_nan() {
        return 0;
    }
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Reads an OpenEXR image as linear RGB (alpha, if any, is dropped): (width, height, pixels,
/// row-major, top row first).
pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>), ImageError> {
    let file = path.display().to_string();
    let input = File::open(path).map_err(|source| ImageError::Io {
        file: file.clone(),
        source,
    })?;
    let mut reader = ImageReader::new(BufReader::new(input));
    reader.set_format(ImageFormat::OpenExr);
    let codec = |message: String| ImageError::Codec {
        file: file.clone(),
        message,
    };
    let image = match catch_unwind(AssertUnwindSafe(|| reader.decode())) {
        Ok(Ok(image)) => image.into_rgb32f(),
        Ok(Err(e)) => return Err(codec(e.to_string())),
        Err(_) => return Err(codec("the OpenEXR decoder panicked (corrupt file?)".into())),
    };
    let (w, h) = image.dimensions();
    let pixels = image.pixels().map(|p| p.0).collect();
    Ok((w, h, pixels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve() {
        assert_eq!(srgb_u8(0.0), 0);
        assert_eq!(srgb_u8(1.0), 255);
        assert_eq!(srgb_u8(2.0), 255);
        assert_eq!(srgb_u8(-1.0), 0);
        assert_eq!(srgb_u8(f32::NAN), 0);
        assert_eq!(srgb_u8(f32::INFINITY), 255);
        // 18% grey is sRGB 118; the linear segment: 0.001 → 0.01292 → 3.
        assert_eq!(srgb_u8(0.18), 118);
        assert_eq!(srgb_u8(0.001), 3);
        assert_eq!(srgb_u8(0.5), 188);
    }

    #[test]
    fn temp_names_are_hidden_siblings() {
        let t = temp_path(Path::new("out/a.png"));
        assert_eq!(t.parent(), Some(Path::new("out")));
        assert!(t
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with(".a.png."));
        assert_ne!(temp_path(Path::new("a.png")), temp_path(Path::new("a.png")));
    }
}
