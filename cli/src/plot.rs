//! The `candela bench` plot: relMSE against time on log–log axes, one curve per measured
//! series (backend/mode/ladder kind) plus optional reference curves (e.g. Mitsuba's, one per
//! `variant` of a `--compare` CSV), drawn by `plotters`' bitmap backend into an RGB buffer and
//! encoded as PNG by the `image` crate the workspace already uses.
//!
//! Text needs a font: the plot registers the first system TrueType font it finds (DejaVu
//! Sans, Liberation Sans, …) for its axis labels and legend; without one it draws the curves
//! and the decade grid only, and the legend goes to stderr instead.

use std::path::Path;

use plotters::prelude::*;

/// One curve: (time in seconds, relMSE) points and a legend label.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// `(time_s, relmse)`; points with a non-positive or non-finite value are not drawn.
    pub points: Vec<(f64, f64)>,
}

/// Reads the reference curves of a Mitsuba baseline CSV (header with at least `variant`,
/// `time_s` and `relmse`): one curve per variant, labelled `mitsuba <variant>`.
pub fn read_compare_csv(path: &Path) -> Result<Vec<Curve>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("--compare {}: {e}", path.display()))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines
        .next()
        .map(|(_, h)| h.split(',').map(str::trim).collect())
        .unwrap_or_default();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            format!(
                "--compare {}:1: no `{name}` column (need variant, time_s, relmse)",
                path.display()
            )
        })
    };
    let (cv, ct, ce) = (col("variant")?, col("time_s")?, col("relmse")?);
    let mut curves: Vec<Curve> = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = || format!("--compare {}:{}: malformed row", path.display(), i + 1);
        let num = |c: usize| -> Result<f64, String> {
            f.get(c).and_then(|s| s.parse::<f64>().ok()).ok_or_else(bad)
        };
        let label = format!("mitsuba {}", f.get(cv).ok_or_else(bad)?);
        let p = (num(ct)?, num(ce)?);
        match curves.iter_mut().find(|c| c.label == label) {
            Some(c) => c.points.push(p),
            None => curves.push(Curve {
                label,
                points: vec![p],
            }),
        }
    }
    Ok(curves)
}

const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Registers a system font as plotters' "sans-serif" once; true when one is available.
fn font_available() -> bool {
    static FONT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FONT.get_or_init(|| {
        FONT_PATHS.iter().any(|p| {
            std::fs::read(p).is_ok_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    })
}

/// Decade bounds `[10^⌊log lo⌋, 10^⌈log hi⌉]` around the positive values, widened to at least
/// one decade.
fn decade_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi == 0.0 {
        return None;
    }
    let lo = 10f64.powf(lo.log10().floor());
    let mut hi = 10f64.powf(hi.log10().ceil());
    if hi <= lo {
        hi = lo * 10.0;
    }
    Some((lo, hi))
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(0, 92, 230),
    RGBColor(230, 60, 20),
    RGBColor(20, 150, 60),
    RGBColor(150, 40, 190),
    RGBColor(200, 140, 0),
    RGBColor(0, 160, 170),
];

const SIZE: (u32, u32) = (800, 600);

/// Writes `curves` (solid, with markers) and `references` (thin, grey shades) to `path` as an
/// 800×600 PNG, relMSE against time, both axes logarithmic. Returns the legend as text lines
/// (`colour: label`) so a caller can print it when the image has no text.
pub fn write_png(
    path: &Path,
    curves: &[Curve],
    references: &[Curve],
) -> Result<Vec<String>, String> {
    let all = || {
        curves
            .iter()
            .chain(references)
            .flat_map(|c| c.points.iter())
    };
    let (x0, x1) = decade_range(all().map(|p| p.0)).ok_or("no point with a positive time")?;
    let (y0, y1) = decade_range(all().map(|p| p.1)).ok_or("no point with a positive relMSE")?;
    let text = font_available();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut legend = Vec::new();
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut builder = ChartBuilder::on(&root);
        builder.margin(20);
        if text {
            builder
                .caption("relMSE against time", ("sans-serif", 24))
                .x_label_area_size(45)
                .y_label_area_size(70);
        }
        let mut chart = builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("time (s)")
                .y_desc("relMSE")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| err(&e))?;
        let sorted = |c: &Curve| {
            let mut p: Vec<(f64, f64)> = c
                .points
                .iter()
                .copied()
                .filter(|(t, e)| t.is_finite() && e.is_finite() && *t > 0.0 && *e > 0.0)
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            p
        };
        for (i, c) in curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let pts = sorted(c);
            let series = chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(|e| err(&e))?;
            if text {
                series.label(c.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| err(&e))?;
            legend.push(format!(
                "rgb{:?}: {}",
                (colour.0, colour.1, colour.2),
                c.label
            ));
        }
        for (i, c) in references.iter().enumerate() {
            let g = 60 + (i as u8 % 4) * 40;
            let colour = RGBColor(g, g, g);
            let series = chart
                .draw_series(LineSeries::new(sorted(c), colour.stroke_width(1)))
                .map_err(|e| err(&e))?;
            if text {
                series.label(c.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1))
                });
            }
            legend.push(format!("rgb{:?}: {}", (g, g, g), c.label));
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    image::save_buffer_with_format(
        path,
        &rgb,
        SIZE.0,
        SIZE.1,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| err(&e))?;
    Ok(legend)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decades_enclose_the_values() {
        assert_eq!(decade_range([0.3, 20.0].into_iter()), Some((0.1, 100.0)));
        assert_eq!(decade_range([1.0].into_iter()), Some((1.0, 10.0)));
        assert_eq!(decade_range([0.0, -1.0, f64::NAN].into_iter()), None);
    }

    #[test]
    fn reads_a_mitsuba_csv_and_writes_a_png() {
        let dir = std::env::temp_dir().join(format!("candela-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("m.csv");
        std::fs::write(
            &csv,
            "scene,variant,time_s,relmse\ns,scalar_rgb,0.1,0.06\ns,scalar_rgb,0.3,0.03\ns,llvm,0.05,0.06\n",
        )
        .unwrap();
        let refs = read_compare_csv(&csv).unwrap();
        assert_eq!(refs.len(), 2);
        assert_eq!(refs[0].label, "mitsuba scalar_rgb");
        assert_eq!(refs[0].points, vec![(0.1, 0.06), (0.3, 0.03)]);
        let ours = Curve {
            label: "cpu pt threshold".into(),
            points: vec![(0.2, 0.05), (0.8, 0.01), (3.0, 0.002)],
        };
        let png = dir.join("p.png");
        let legend = write_png(&png, &[ours], &refs).unwrap();
        assert_eq!(legend.len(), 3);
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::write(&csv, "variant,time\nx,1\n").unwrap();
        assert!(read_compare_csv(&csv).unwrap_err().contains("relmse"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
