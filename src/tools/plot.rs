//! Convergence plots (`plotters`): relMSE against render time and against samples per pixel,
//! log-log, one line per strategy (the mean over seeds) with ±1σ over seeds shaded.
//!
//! Text uses the Ubuntu Light font shipped in the `epaint_default_fonts` crate, so plotting
//! needs no system fonts.

use std::path::Path;
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::tools::converge::{Axis, Checkpoint, Curve, curves};

const FONT: &str = "sans-serif";
const SIZE: (u32, u32) = (1100, 440);
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .map_err(|_| anyhow!("the embedded font does not parse"));
    });
    result
}

/// What to draw besides the curves.
#[derive(Clone, Debug, Default)]
pub struct PlotInfo {
    pub title: String,
    pub seeds: u32,
    /// The reference's own relMSE floor, drawn as a dashed line.
    pub noise_floor: Option<f64>,
}

/// Writes the two-panel plot as PNG and SVG.
pub fn plot(rows: &[Checkpoint], info: &PlotInfo, png: &Path, svg: &Path) -> Result<()> {
    register_font()?;
    let by_time = curves(rows, Axis::Seconds, 48);
    let by_spp = curves(rows, Axis::Spp, 48);
    let (w, h) = SIZE;
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw(&root, &by_time, &by_spp, info)?;
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow!("plot buffer"))?;
    if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    img.save_with_format(png, image::ImageFormat::Png)
        .map_err(|e| anyhow!("writing {}: {e}", png.display()))?;
    let root = SVGBackend::new(svg, SIZE).into_drawing_area();
    draw(&root, &by_time, &by_spp, info)?;
    root.present().map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    by_time: &[Curve],
    by_spp: &[Curve],
    info: &PlotInfo,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plot: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&info.title, (FONT, 20)).map_err(err)?;
    let (left, right) = root.split_horizontally(SIZE.0 / 2);
    let legend = format!("mean ± 1σ over {} seeds (Celarek et al. 2019)", info.seeds);
    panel(&left, by_time, "render time (s)", &legend, info.noise_floor)?;
    panel(
        &right,
        by_spp,
        "samples per pixel",
        &legend,
        info.noise_floor,
    )?;
    Ok(())
}

/// A tick label with at most three significant digits and no trailing zeros.
fn short(v: f64) -> String {
    if v >= 100.0 {
        return format!("{v:.0}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (1e-3, 1.0);
    }
    if hi / lo < 1.0001 {
        return (lo / 2.0, hi * 2.0);
    }
    (lo, hi)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    x_desc: &str,
    legend: &str,
    floor: Option<f64>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plot: {e:?}");
    let (x0, x1) = range(curves.iter().flat_map(|c| c.x.iter().copied()));
    let (y0, y1) = range(curves.iter().flat_map(|c| {
        c.mean
            .iter()
            .zip(&c.std)
            .flat_map(|(m, s)| [(m - s).max(m * 0.2), m + s])
            .collect::<Vec<_>>()
    }));
    let (y0, y1) = (y0.min(floor.unwrap_or(y0).max(y0 * 0.1)) * 0.9, y1 * 1.1);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("relMSE")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .x_labels(8)
        .y_labels(8)
        .max_light_lines(2)
        .light_line_style(RGBColor(238, 238, 238))
        .x_label_formatter(&|v| short(*v))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(err)?;
    for (i, c) in curves.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        if c.x.len() > 1 {
            // ±1σ band; the lower edge is kept positive for the log axis.
            let mut band: Vec<(f64, f64)> =
                c.x.iter()
                    .zip(c.mean.iter().zip(&c.std))
                    .map(|(&x, (&m, &s))| (x, (m + s).min(y1)))
                    .collect();
            band.extend(
                c.x.iter()
                    .zip(c.mean.iter().zip(&c.std))
                    .rev()
                    .map(|(&x, (&m, &s))| (x, (m - s).max(m * 0.2).max(y0))),
            );
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    color.mix(0.18).filled(),
                )))
                .map_err(err)?;
        }
        let pts: Vec<(f64, f64)> = c.x.iter().copied().zip(c.mean.iter().copied()).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(err)?
            .label(c.strategy.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if pts.len() == 1 {
            chart
                .draw_series(std::iter::once(Circle::new(pts[0], 4, color.filled())))
                .map_err(err)?;
        }
    }
    if let Some(f) = floor.filter(|f| *f > y0 && *f < y1) {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, f), (x1, f)],
                6,
                4,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(err)?
            .label("reference noise floor")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    // An invisible series carries the legend's statement of what the lines are.
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(err)?
        .label(legend.to_string())
        .legend(|(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], COLORS[0].mix(0.18).filled())
        });
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(err)?;
    Ok(())
}
