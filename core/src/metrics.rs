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

/// `n`×`n` box downsampling (`w`, `h` divisible by `n`; extra rows/columns are dropped).
pub fn downsample_box(
    w: u32,
    h: u32,
    rgb: &[[f32; 3]],
    n: u32,
) -> (u32, u32, alloc::vec::Vec<[f32; 3]>) {
    let n = n.max(1);
    let (ow, oh) = (w / n, h / n);
    let mut out = alloc::vec![[0.0f32; 3]; (ow * oh) as usize];
    let inv = 1.0 / (n * n) as f64;
    for oy in 0..oh {
        for ox in 0..ow {
            let mut s = [0.0f64; 3];
            for dy in 0..n {
                for dx in 0..n {
                    let p = rgb[((oy * n + dy) * w + ox * n + dx) as usize];
                    for c in 0..3 {
                        s[c] += p[c] as f64;
                    }
                }
            }
            out[(oy * ow + ox) as usize] = s.map(|v| (v * inv) as f32);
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
    fn downsampling_averages_blocks() {
        let img: alloc::vec::Vec<[f32; 3]> = (0..16).map(|i| [i as f32; 3]).collect();
        let (w, h, d) = downsample_box(4, 4, &img, 2);
        assert_eq!((w, h), (2, 2));
        assert_eq!(d[0][0], (0.0 + 1.0 + 4.0 + 5.0) / 4.0);
    }
}
