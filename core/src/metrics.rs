//! Image error metrics against a reference (DESIGN.md, ALGORITHMS §12), linear RGB, per channel.

/// Errors of an image against a reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageError {
    /// mean (x − r)² / (r² + 0.01) — DESIGN.md's relMSE (ε = 1e-2).
    pub relmse: f64,
    /// sqrt(mean (x − r)²).
    pub rmse: f64,
    /// mean |x − r|.
    pub mae: f64,
    /// Largest per-pixel relMSE contribution (outliers stay visible).
    pub max_pixel_relmse: f64,
}

/// Compares `x` with `reference` (same size, row-major RGB). Non-finite pixels count as +inf.
pub fn compare(x: &[[f32; 3]], reference: &[[f32; 3]]) -> ImageError {
    let n = x.len().min(reference.len());
    if n == 0 {
        return ImageError::default();
    }
    let (mut rel, mut sq, mut abs, mut max_px) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (a, b) in x.iter().zip(reference) {
        let mut px = 0.0;
        for c in 0..3 {
            let d = a[c] as f64 - b[c] as f64;
            let r = b[c] as f64;
            let e = d * d / (r * r + 0.01);
            px += e / 3.0;
            sq += d * d;
            abs += d.abs();
        }
        rel += px;
        if !(px <= max_px) {
            max_px = px;
        }
    }
    let m = (3 * n) as f64;
    ImageError {
        relmse: rel / n as f64,
        rmse: libm::sqrt(sq / m),
        mae: abs / m,
        max_pixel_relmse: max_px,
    }
}

/// Mean of each channel.
pub fn mean_rgb(x: &[[f32; 3]]) -> [f64; 3] {
    let mut m = [0.0f64; 3];
    for p in x {
        for c in 0..3 {
            m[c] += p[c] as f64;
        }
    }
    let n = x.len().max(1) as f64;
    m.map(|v| v / n)
}

/// Averages `n × n` blocks: the `(w / n) × (h / n)` image whose pixel (x, y) is the plain mean of
/// the source pixels `[n·x, n·x + n) × [n·y, n·y + n)`. With a box pixel filter this is exactly
/// the image at the lower resolution (in expectation). Rows and columns past the last whole
/// block are dropped; `n` = 0 or 1 returns a copy.
///
/// # Panics
/// If `rgb` does not hold `w × h` pixels.
pub fn downsample_box(
    w: u32,
    h: u32,
    rgb: &[[f32; 3]],
    n: u32,
) -> (u32, u32, alloc::vec::Vec<[f32; 3]>) {
    assert_eq!(
        rgb.len() as u64,
        u64::from(w) * u64::from(h),
        "downsample_box: {w}x{h} image needs {} pixels, got {}",
        u64::from(w) * u64::from(h),
        rgb.len()
    );
    if n <= 1 {
        return (w, h, rgb.to_vec());
    }
    let (ow, oh) = (w / n, h / n);
    let (n_, w_) = (n as usize, w as usize);
    let scale = 1.0 / f64::from(n * n);
    let mut out = alloc::vec::Vec::with_capacity(ow as usize * oh as usize);
    for oy in 0..oh as usize {
        for ox in 0..ow as usize {
            let mut sum = [0f64; 3];
            for y in oy * n_..(oy + 1) * n_ {
                for p in &rgb[y * w_ + ox * n_..y * w_ + (ox + 1) * n_] {
                    for c in 0..3 {
                        sum[c] += f64::from(p[c]);
                    }
                }
            }
            out.push(sum.map(|s| (s * scale) as f32));
        }
    }
    (ow, oh, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_zero_error_and_offsets_are_measured() {
        let a = [[0.5f32, 0.2, 0.1]; 4];
        assert_eq!(compare(&a, &a).relmse, 0.0);
        let b = [[0.6f32, 0.2, 0.1]; 4];
        let e = compare(&b, &a);
        assert!((e.relmse - (0.01 / 0.26) / 3.0).abs() < 1e-6);
        assert!((e.mae - 0.1 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn downsample_averages_blocks() {
        let img: alloc::vec::Vec<[f32; 3]> =
            (0..5 * 4).map(|i| [i as f32, 1.0, -(i as f32)]).collect();
        let (w, h, d) = downsample_box(5, 4, &img, 2);
        assert_eq!((w, h), (2, 2));
        // Block (0,0): pixels 0, 1, 5, 6.
        assert_eq!(d[0], [3.0, 1.0, -3.0]);
        // Block (1,1): pixels 12, 13, 17, 18.
        assert_eq!(d[3], [15.0, 1.0, -15.0]);
        assert_eq!(downsample_box(5, 4, &img, 1).2, img);
        assert_eq!(downsample_box(5, 4, &img, 8).2.len(), 0);
    }

    #[test]
    fn downsampling_averages_blocks() {
        let img: alloc::vec::Vec<[f32; 3]> = (0..16).map(|i| [i as f32; 3]).collect();
        let (w, h, d) = downsample_box(4, 4, &img, 2);
        assert_eq!((w, h), (2, 2));
        assert_eq!(d[0][0], (0.0 + 1.0 + 4.0 + 5.0) / 4.0);
    }
}
