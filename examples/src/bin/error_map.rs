//! Where in the image does the error against a reference come from? Splits an EXR render's
//! relMSE (the repo's own: mean over pixels and channels of (x − r)² / (r² + 0.01),
//! [`metrics::compare`]) by pixel and by block, so a convergence or bias problem can be traced to
//! a region of the scene instead of one number.
//!
//! ```text
//! error_map IMAGE.exr REFERENCE.exr [--second IMAGE2.exr] [--block 32] [--png OUT.png]
//!           [--csv OUT.csv]
//! ```
//! `cargo run --release -p candela-examples --bin error_map -- IMAGE.exr REFERENCE.exr ...`
//!
//! A reference larger than the image by a whole factor n (the same in x and y) is box-averaged
//! down first ([`metrics::downsample_box`], as `candela bench` does). Printed:
//!
//! * the total relMSE and the share of it from the worst 0.1 %, 1 % and 10 % of pixels (a few
//!   fireflies, or error spread everywhere?);
//! * the signed relative error Σ(x − r) / Σr per channel (too dark or too bright overall?);
//! * the worst 16 blocks of `--block` × `--block` pixels: their share of the total, their
//!   signed relative error (over all three channels) and their mean reference luminance.
//!
//! `--second IMAGE2.exr` is another render of the same setup with independent seeds. Then the
//! relMSE of image2 and of the difference image − image2 (normalised by the reference, as relMSE
//! is) are printed too: with independent renders E(diff) = 2 · noise, so noise ≈ diff / 2 and
//! what is left of relMSE is squared bias. (This needs a reference independent of both
//! renders: if the reference was made from them, the split is meaningless.)
//!
//! `--png` writes a false-colour map of the per-pixel relMSE, log scale 1e-5 (black) through red
//! and yellow to 1e-1 (white), one pixel per image pixel. `--csv` writes one row per block:
//! `bx,by,share,signed_rel,ref_lum` (block indices; the block covers pixels
//! `[bx·block, bx·block + block) × [by·block, by·block + block)`).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use candela_core::metrics;
use candela_core::scene::lights::luminance;
use candela_core::Vec3;

/// ε of [`metrics::compare`]'s relMSE (DESIGN.md: ε = 1e-2); the test below checks they agree.
const EPS: f64 = 0.01;
/// Rows of the worst-block table.
const WORST_BLOCKS: usize = 16;
/// The false-colour map's range of per-pixel relMSE, as log10.
const LOG_RANGE: (f64, f64) = (-5.0, -1.0);

/// `writeln!` into the report string (which cannot fail).
macro_rules! say {
    ($o:expr, $($t:tt)*) => {
        let _ = writeln!($o, $($t)*);
    };
}

const USAGE: &str = "usage: error_map IMAGE.exr REFERENCE.exr [--second IMAGE2.exr] \
                     [--block 32] [--png OUT.png] [--csv OUT.csv]";

struct Args {
    image: PathBuf,
    reference: PathBuf,
    second: Option<PathBuf>,
    block: u32,
    png: Option<PathBuf>,
    csv: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut files = Vec::new();
    let (mut second, mut png, mut csv, mut block) = (None, None, None, 32);
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut val = || it.next().ok_or(format!("{arg} needs a value\n{USAGE}"));
        match arg.as_str() {
            "--second" => second = Some(PathBuf::from(val()?)),
            "--png" => png = Some(PathBuf::from(val()?)),
            "--csv" => csv = Some(PathBuf::from(val()?)),
            "--block" => {
                let v = val()?;
                block = match v.parse::<u32>() {
                    Ok(b) if b > 0 => b,
                    _ => return Err(format!("--block {v}: needs a positive whole number")),
                };
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            f if f.starts_with("--") => return Err(format!("unknown flag {f}\n{USAGE}")),
            _ => files.push(PathBuf::from(arg)),
        }
    }
    let [image, reference]: [PathBuf; 2] = files
        .try_into()
        .map_err(|f: Vec<PathBuf>| format!("expected 2 EXR files, got {}\n{USAGE}", f.len()))?;
    Ok(Args {
        image,
        reference,
        second,
        block,
        png,
        csv,
    })
}

/// A linear RGB image, row-major, top row first.
struct Image {
    w: u32,
    h: u32,
    px: Vec<[f32; 3]>,
}

fn load(path: &std::path::Path) -> Result<Image, String> {
    // `ImageError`'s message starts with the file name.
    let (w, h, px) = candela_io::read_exr(path).map_err(|e| e.to_string())?;
    Ok(Image { w, h, px })
}

/// The reference at the image's size: as it is, or box-averaged down by a whole factor.
fn fit_reference(img: &Image, reference: Image, path: &std::path::Path) -> Result<Image, String> {
    let (w, h, rw, rh) = (img.w, img.h, reference.w, reference.h);
    if (rw, rh) == (w, h) {
        return Ok(reference);
    }
    if w > 0 && h > 0 && rw % w == 0 && rh % h == 0 && rw / w == rh / h {
        let (w, h, px) = metrics::downsample_box(rw, rh, &reference.px, rw / w);
        return Ok(Image { w, h, px });
    }
    Err(format!(
        "{}: reference is {rw}x{rh}, not the image's {w}x{h} or a whole multiple of it",
        path.display()
    ))
}

/// Per-pixel relMSE of `a − b` against reference `r`: mean over channels of
/// (a − b)² / (r² + ε). With `b = r` this is the pixel's term of [`metrics::compare`].
fn pixel_errors(a: &[[f32; 3]], b: &[[f32; 3]], r: &[[f32; 3]]) -> Vec<f64> {
    let px = |((a, b), r): ((&[f32; 3], &[f32; 3]), &[f32; 3])| {
        (0..3)
            .map(|c| {
                let (d, r) = (f64::from(a[c]) - f64::from(b[c]), f64::from(r[c]));
                d * d / (r * r + EPS)
            })
            .sum::<f64>()
            / 3.0
    };
    a.iter().zip(b).zip(r).map(px).collect()
}

/// Mean of the finite values (non-finite pixels are reported separately).
fn mean_finite(e: &[f64]) -> f64 {
    e.iter().filter(|v| v.is_finite()).sum::<f64>() / e.len().max(1) as f64
}

/// Share of Σe from the worst `fraction` of pixels (at least one), with that pixel count.
fn worst_share(e: &[f64], fraction: f64) -> (f64, usize) {
    let mut sorted: Vec<f64> = e.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_unstable_by(|a, b| b.total_cmp(a));
    let k = ((e.len() as f64 * fraction).ceil() as usize).clamp(1, sorted.len().max(1));
    let total: f64 = sorted.iter().sum();
    let worst: f64 = sorted.iter().take(k).sum();
    (if total > 0.0 { worst / total } else { 0.0 }, k)
}

/// Σ(x − r) / Σr per channel, over pixels where `x` is finite.
fn signed_rel(x: &[[f32; 3]], r: &[[f32; 3]]) -> [f64; 3] {
    let (mut d, mut s) = ([0.0f64; 3], [0.0f64; 3]);
    for (x, r) in x
        .iter()
        .zip(r)
        .filter(|(x, _)| x.iter().all(|v| v.is_finite()))
    {
        for c in 0..3 {
            d[c] += f64::from(x[c]) - f64::from(r[c]);
            s[c] += f64::from(r[c]);
        }
    }
    [0, 1, 2].map(|c| d[c] / s[c])
}

/// One block's summary.
#[derive(Clone, Copy, Debug)]
struct Block {
    bx: u32,
    by: u32,
    /// Its share of the image's Σ per-pixel relMSE (finite pixels).
    share: f64,
    /// Σ(x − r) / Σr over its pixels and all three channels.
    signed_rel: f64,
    /// Mean Rec. 709 luminance of the reference.
    ref_lum: f64,
}

/// Blocks of `block × block` pixels (partial at the right and bottom edges), row-major.
fn blocks(img: &Image, r: &[[f32; 3]], e: &[f64], block: u32) -> Vec<Block> {
    let (bw, bh) = (img.w.div_ceil(block), img.h.div_ceil(block));
    let total: f64 = e.iter().filter(|v| v.is_finite()).sum();
    let mut out = Vec::with_capacity((bw * bh) as usize);
    for by in 0..bh {
        for bx in 0..bw {
            let (mut err, mut d, mut s, mut lum, mut n) = (0.0, 0.0, 0.0, 0.0, 0u32);
            for y in by * block..((by + 1) * block).min(img.h) {
                for x in bx * block..((bx + 1) * block).min(img.w) {
                    let i = (y * img.w + x) as usize;
                    let (p, q) = (img.px[i], r[i]);
                    if e[i].is_finite() {
                        err += e[i];
                        d += (0..3).map(|c| f64::from(p[c] - q[c])).sum::<f64>();
                        s += q.iter().map(|&v| f64::from(v)).sum::<f64>();
                    }
                    lum += f64::from(luminance(Vec3::from_array(q)));
                    n += 1;
                }
            }
            out.push(Block {
                bx,
                by,
                share: if total > 0.0 { err / total } else { 0.0 },
                signed_rel: d / s,
                ref_lum: lum / f64::from(n),
            });
        }
    }
    out
}

/// Per-pixel relMSE to a linear colour whose sRGB encoding runs black → red → yellow → white
/// over [`LOG_RANGE`]; non-finite errors are blue.
fn false_colour(e: f64) -> [f32; 3] {
    if !e.is_finite() {
        return [0.0, 0.0, 1.0];
    }
    let t = ((e.max(1e-30).log10() - LOG_RANGE.0) / (LOG_RANGE.1 - LOG_RANGE.0)).clamp(0.0, 1.0);
    let s = [3.0 * t, 3.0 * t - 1.0, 3.0 * t - 2.0].map(|v| v.clamp(0.0, 1.0) as f32);
    s.map(srgb_to_linear)
}

/// Inverse of the sRGB transfer curve `candela_io::write_image` applies to PNGs.
fn srgb_to_linear(s: f32) -> f32 {
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

fn write_csv(path: &std::path::Path, blocks: &[Block]) -> Result<(), String> {
    let mut text = String::from("bx,by,share,signed_rel,ref_lum\n");
    for b in blocks {
        let _ = writeln!(
            text,
            "{},{},{:.6e},{:.6e},{:.6e}",
            b.bx, b.by, b.share, b.signed_rel, b.ref_lum
        );
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn report_second(
    o: &mut String,
    args: &Args,
    path: &std::path::Path,
    img: &Image,
    r: &Image,
    e1: f64,
) -> Result<(), String> {
    let img2 = load(path)?;
    if (img2.w, img2.h) != (img.w, img.h) {
        return Err(format!(
            "{}: --second image is {}x{}, the first image ({}) is {}x{}",
            path.display(),
            img2.w,
            img2.h,
            args.image.display(),
            img.w,
            img.h
        ));
    }
    let e2 = metrics::compare(&img2.px, &r.px).relmse;
    let diff = mean_finite(&pixel_errors(&img.px, &img2.px, &r.px));
    let ab = metrics::compare(&img.px, &img2.px).relmse;
    let bias2 = 0.5 * (e1 + e2) - 0.5 * diff;
    say!(o, "\nsecond image  {}", path.display());
    let noise = 0.5 * diff;
    for (label, v) in [
        ("relMSE(image2)", e2),
        ("relMSE(image - image2), /(ref^2 + eps)", diff),
        ("relMSE(image vs image2 as reference)", ab),
        ("noise ~ diff / 2", noise),
        ("bias^2 ~ mean relMSE - diff / 2", bias2),
    ] {
        say!(o, "  {label:<40} {v:.4e}");
    }
    // A reference made by averaging the two renders shares their noise: the split fails.
    let mean: Vec<[f32; 3]> = img
        .px
        .iter()
        .zip(&img2.px)
        .map(|(a, b)| [0, 1, 2].map(|c| 0.5 * (a[c] + b[c])))
        .collect();
    let m = metrics::compare(&mean, &r.px).relmse;
    if m < 1e-3 * diff {
        say!(
            o,
            "  the reference is (image + image2) / 2 (relMSE {m:.1e} against it): it is not \
             independent of them, so the noise/bias split does not apply"
        );
    } else if bias2 < 0.0 {
        say!(o, "  (negative: no bias measurable above the noise)");
    }
    Ok(())
}

fn run() -> Result<(), String> {
    let args = parse()?;
    let mut o = String::new();
    let img = load(&args.image)?;
    let r = fit_reference(&img, load(&args.reference)?, &args.reference)?;
    let e = pixel_errors(&img.px, &r.px, &r.px);
    let total = metrics::compare(&img.px, &r.px).relmse;
    say!(
        o,
        "image      {} ({}x{})",
        args.image.display(),
        img.w,
        img.h
    );
    say!(
        o,
        "reference  {} (at {}x{})",
        args.reference.display(),
        r.w,
        r.h
    );
    let bad = e.iter().filter(|v| !v.is_finite()).count();
    if bad > 0 {
        say!(
            o,
            "{bad} pixels are not finite: left out of the shares and signed errors \
             (relMSE of the rest {:.4e})",
            mean_finite(&e)
        );
    }
    say!(o, "relMSE     {total:.4e}");
    for f in [0.001, 0.01, 0.1] {
        let (share, k) = worst_share(&e, f);
        say!(
            o,
            "  worst {:>4} % ({k:>6} px): {:>5.1} % of it",
            f * 100.0,
            share * 100.0
        );
    }
    let s = signed_rel(&img.px, &r.px);
    say!(
        o,
        "signed relative error (x - r)/r   R {:+.3e}  G {:+.3e}  B {:+.3e}",
        s[0],
        s[1],
        s[2]
    );

    let all = blocks(&img, &r.px, &e, args.block);
    let mut worst = all.clone();
    worst.sort_unstable_by(|a, b| b.share.total_cmp(&a.share));
    let b = args.block;
    say!(
        o,
        "\nworst {WORST_BLOCKS} of {} blocks ({b}x{b} px)",
        all.len()
    );
    say!(
        o,
        "  {:>9} {:>9}  {:>7}  {:>10}  {:>9}",
        "x",
        "y",
        "share",
        "signed_rel",
        "ref_lum"
    );
    for k in worst.iter().take(WORST_BLOCKS) {
        let (x0, y0) = (k.bx * b, k.by * b);
        let (x1, y1) = ((x0 + b).min(img.w), (y0 + b).min(img.h));
        say!(
            o,
            "  {:>9} {:>9}  {:>6.2}%  {:>+10.3e}  {:>9.4}",
            format!("{x0}-{x1}"),
            format!("{y0}-{y1}"),
            k.share * 100.0,
            k.signed_rel,
            k.ref_lum
        );
    }
    if let Some(path) = &args.second {
        report_second(&mut o, &args, path, &img, &r, total)?;
    }
    emit(&mut o);
    if let Some(path) = &args.png {
        let map: Vec<[f32; 3]> = e.iter().map(|&v| false_colour(v)).collect();
        candela_io::write_image(path, img.w, img.h, &map).map_err(|e| e.to_string())?;
        say!(
            o,
            "\nwrote {} (log10 relMSE {} .. {})",
            path.display(),
            LOG_RANGE.0,
            LOG_RANGE.1
        );
    }
    if let Some(path) = &args.csv {
        write_csv(path, &all)?;
        say!(o, "wrote {} ({} blocks)", path.display(), all.len());
    }
    emit(&mut o);
    Ok(())
}

/// Prints and clears the report so far, ignoring a closed pipe (`error_map ... | head`).
fn emit(o: &mut String) {
    let _ = std::io::stdout().write_all(o.as_bytes());
    o.clear();
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error_map: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 4×4 reference of ones; the image is off in one pixel of block (1,0) by +1 and in one of
    /// block (0,1) by +0.5, so with 2×2 blocks the shares are 1 : 0.25 of the total.
    fn synthetic() -> (Image, Vec<[f32; 3]>) {
        let r = vec![[1.0f32; 3]; 16];
        let mut px = r.clone();
        px[3] = [2.0; 3]; // (3, 0): block (1, 0)
        px[2 * 4 + 1] = [1.5; 3]; // (1, 2): block (0, 1)
        (Image { w: 4, h: 4, px }, r)
    }

    #[test]
    fn block_shares_of_a_synthetic_image() {
        let (img, r) = synthetic();
        let e = pixel_errors(&img.px, &r, &r);
        let b = blocks(&img, &r, &e, 2);
        assert_eq!(b.len(), 4);
        let shares: Vec<f64> = b.iter().map(|b| b.share).collect();
        let want = [0.0, 0.8, 0.2, 0.0];
        for (got, want) in shares.iter().zip(want) {
            assert!(
                (got - want).abs() < 1e-12,
                "shares {shares:?}, want {want:?}"
            );
        }
        assert_eq!((b[1].bx, b[1].by, b[2].bx, b[2].by), (1, 0, 0, 1));
        // Block (1,0): Σ(x − r) = 3 over Σr = 12.
        assert!((b[1].signed_rel - 0.25).abs() < 1e-12);
        assert!(b[0].signed_rel == 0.0 && (b[1].ref_lum - 1.0).abs() < 1e-6);
        // A block size that does not divide the image: 3 → blocks of 3, 1 columns and rows.
        let b3 = blocks(&img, &r, &e, 3);
        assert_eq!(b3.len(), 4);
        assert!((b3[1].share - 0.8).abs() < 1e-12 && (b3[0].share - 0.2).abs() < 1e-12);
        assert!((b3.iter().map(|b| b.share).sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn per_pixel_terms_add_up_to_the_repos_relmse() {
        let (img, r) = synthetic();
        let e = pixel_errors(&img.px, &r, &r);
        let want = metrics::compare(&img.px, &r).relmse;
        assert!(
            (mean_finite(&e) - want).abs() < 1e-12,
            "{} vs {want}",
            mean_finite(&e)
        );
        let (share, k) = worst_share(&e, 0.001);
        assert!((share - 0.8).abs() < 1e-12 && k == 1, "{share} of {k} px");
    }
}
