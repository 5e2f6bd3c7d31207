//! Figures of raw samples with a LOWESS curve, rendered to PNG and SVG with plotters.
//!
//! A [`Figure`] is plain data (panels of series in report units); [`render_png`] and
//! [`render_svg`] draw it in memory, so the caller writes the bytes atomically. Text
//! is drawn with the DejaVu Sans embedded in the binary (assets/fonts), so no system
//! fonts are needed; the SVG keeps every label as text.

use crate::lowess::lowess;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::OnceLock;

/// The embedded font (DejaVu Sans, licence in assets/fonts/LICENSE-DejaVu.txt).
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Size of one panel in pixels (width, height).
pub const PANEL_SIZE: (u32, u32) = (800, 560);

/// Blue of the simulation's series.
pub const SIM_COLOR: RGBColor = RGBColor(31, 97, 171);

/// Orange-red of the experiment's series.
pub const EXP_COLOR: RGBColor = RGBColor(214, 85, 27);

/// One data set: raw points and the smoothed curve through them (report units).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend prefix ("simulation", "experiment"); empty for a lone series.
    pub label: String,
    /// Colour of the points and the curve.
    pub color: RGBColor,
    /// Raw samples (x, y).
    pub points: Vec<(f64, f64)>,
    /// LOWESS curve (x, y), sorted by x (or any line through the points).
    pub smooth: Vec<(f64, f64)>,
    /// The line's name in the legend ("LOWESS").
    pub line_name: String,
}

impl Series {
    /// A series with its LOWESS curve: `frac` of the points in each local fit (at least 5 points), no robustifying.
    pub fn with_lowess(
        label: &str,
        color: RGBColor,
        points: Vec<(f64, f64)>,
        frac: f64,
    ) -> anyhow::Result<Series> {
        let (x, y): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
        let frac = if points.is_empty() {
            frac
        } else {
            frac.max(5.0 / points.len() as f64).min(1.0)
        };
        let fit = lowess(&x, &y, frac, 0)?;
        let mut smooth: Vec<(f64, f64)> = x.into_iter().zip(fit).collect();
        smooth.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Series {
            label: label.to_owned(),
            color,
            points,
            smooth,
            line_name: "LOWESS".into(),
        })
    }

    /// The legend entry of the points: the label alone when there is no line, else
    /// "LABEL samples" ("samples" for a lone series).
    pub fn points_legend(&self) -> String {
        if self.smooth.is_empty() && !self.label.is_empty() {
            self.label.clone()
        } else {
            self.legend_with("samples")
        }
    }

    /// The legend entry of the line: "LABEL LINE_NAME", either part alone if the other
    /// is empty.
    pub fn line_legend(&self) -> String {
        self.legend_with(&self.line_name)
    }

    fn legend_with(&self, what: &str) -> String {
        match (self.label.is_empty(), what.is_empty()) {
            (true, _) => what.to_string(),
            (false, true) => self.label.clone(),
            (false, false) => format!("{} {what}", self.label),
        }
    }
}

/// One chart: a title, axis labels with units, and its series.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// x-axis label with its unit, e.g. "penetration depth (mm)".
    pub x_label: String,
    /// y-axis label with its unit.
    pub y_label: String,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
    /// The data.
    pub series: Vec<Series>,
}

/// A figure: panels side by side, saved as `name.png` and `name.svg`.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem.
    pub name: String,
    /// Panels, left to right.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// Size in pixels: one [`PANEL_SIZE`] per panel, side by side.
    pub fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        (PANEL_SIZE.0 * n, PANEL_SIZE.1)
    }
}

/// Registers the embedded font as "sans-serif" once; the error says what failed.
pub fn ensure_font() -> anyhow::Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
    })
    .clone()
    .map_err(|e| anyhow::anyhow!(e))
}

/// Writes `fig` as OUT/plots/NAME.png and NAME.svg (NAME the figure's `name`), each
/// atomically; returns the folder as "OUT/plots/".
pub fn write_figure(out: &std::path::Path, fig: &Figure) -> anyhow::Result<String> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the plots folder: {e}", dir.display()))?;
    crate::io::write_atomic(&dir.join(format!("{}.png", fig.name)), &render_png(fig)?)?;
    crate::io::write_atomic(
        &dir.join(format!("{}.svg", fig.name)),
        render_svg(fig)?.as_bytes(),
    )?;
    Ok(format!("{}/", dir.display()))
}

/// Renders the figure as a PNG file's bytes (RGB, 8 bits).
pub fn render_png(fig: &Figure) -> anyhow::Result<Vec<u8>> {
    use image::ImageEncoder;
    ensure_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let backend =
            BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(&mut rgb, (w, h))
                .map_err(|e| anyhow::anyhow!("plot {}: {e}", fig.name))?;
        draw(backend.into_drawing_area(), fig)
            .map_err(|e| anyhow::anyhow!("plot {}: {e}", fig.name))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow::anyhow!("plot {}: PNG encoding failed: {e}", fig.name))?;
    Ok(png)
}

/// Renders the figure as SVG text.
pub fn render_svg(fig: &Figure) -> anyhow::Result<String> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
        draw(root, fig).map_err(|e| anyhow::anyhow!("plot {}: {e}", fig.name))?;
    }
    Ok(svg)
}

/// Draws every panel of the figure on `root`.
fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let areas = root.split_evenly((1, fig.panels.len().max(1)));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(e)
}

/// The axis range of these values with a 5 % margin; a unit span around a constant.
fn axis_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        return (lo - 0.5).min(0.0)..(hi + 0.5).max(1.0);
    }
    (lo - 0.05 * span)..(hi + 0.05 * span)
}

/// Draws one chart: mesh with labelled axes, points, LOWESS curves, legend.
fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let all = || {
        p.series
            .iter()
            .flat_map(|s| s.points.iter().chain(&s.smooth))
    };
    let xr = axis_range(all().map(|q| q.0));
    let yr = axis_range(all().map(|q| q.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(76)
        .build_cartesian_2d(xr, yr)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(e)?;
    for s in &p.series {
        let c = s.color;
        // sparse series (an FT4 export's rows) get larger markers, visible beside the curve
        let radius = if s.points.len() < 60 { 4 } else { 2 };
        // a series without points (a fitted line alone) or without a line (points alone)
        // gets no legend entry for the missing part
        if !s.points.is_empty() {
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&q| Circle::new(q, radius, c.mix(0.45).filled())),
                )
                .map_err(e)?
                .label(s.points_legend())
                .legend(move |(x, y)| Circle::new((x, y), 3, c.mix(0.6).filled()));
        }
        if !s.smooth.is_empty() {
            chart
                .draw_series(LineSeries::new(s.smooth.iter().copied(), c.stroke_width(2)))
                .map_err(e)?
                .label(s.line_legend())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x - 9, y), (x + 9, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(p.legend.clone())
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()
        .map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_ranges_pad_and_handle_constants() {
        let r = axis_range([0.0, 10.0].into_iter());
        assert!(
            (r.start + 0.5).abs() < 1e-12 && (r.end - 10.5).abs() < 1e-12,
            "{r:?}"
        );
        let r = axis_range([0.0, 0.0].into_iter());
        assert!(r.start < 0.0 && r.end >= 1.0, "{r:?}");
        let r = axis_range(std::iter::empty());
        assert_eq!(r, 0.0..1.0);
    }

    #[test]
    fn legend_entries_name_each_part_once() {
        let series = |label: &str, line_name: &str, smooth: bool| Series {
            label: label.into(),
            color: SIM_COLOR,
            points: vec![(0.0, 0.0)],
            smooth: if smooth { vec![(0.0, 0.0)] } else { Vec::new() },
            line_name: line_name.into(),
        };
        let s = series("simulation", "LOWESS", true);
        assert_eq!(
            (s.points_legend(), s.line_legend()),
            ("simulation samples".into(), "simulation LOWESS".into())
        );
        let s = series("", "dynamic angle", true);
        assert_eq!(
            (s.points_legend(), s.line_legend()),
            ("samples".into(), "dynamic angle".into())
        );
        let s = series("experiment", "", false);
        assert_eq!(s.points_legend(), "experiment");
        let s = series("surface", "", true);
        assert_eq!(s.line_legend(), "surface");
    }

    #[test]
    fn lowess_curve_is_sorted_and_follows_a_line() {
        let pts: Vec<(f64, f64)> = (0..20)
            .rev()
            .map(|k| (k as f64, 2.0 * k as f64 + 1.0))
            .collect();
        let s = Series::with_lowess("", SIM_COLOR, pts, 0.3).unwrap();
        assert!(s.smooth.windows(2).all(|w| w[0].0 <= w[1].0));
        assert!(s
            .smooth
            .iter()
            .all(|&(x, y)| (y - (2.0 * x + 1.0)).abs() < 1e-9));
    }
}
