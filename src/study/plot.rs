//! The study's figure: stepping wall time (log x) against |relative error| of the main
//! metric (log y, %), one labelled marker per rung, the Pareto front joined by a line and
//! drawn in red. The reference rung (error 0 by definition) and noise rungs are left off;
//! the noise floor, when known, is a dashed horizontal line.

use super::report::{plot_point, StudyTable};
use crate::plot::{ensure_font, SIM_COLOR};
use crate::sweep::table::fmt_number;
use plotters::prelude::*;

/// Width and height in pixels.
pub const SIZE: (u32, u32) = (900, 640);

const FRONT: RGBColor = RGBColor(200, 30, 30);

/// Renders the figure as PNG bytes.
pub fn render(t: &StudyTable, name: &str) -> anyhow::Result<Vec<u8>> {
    use image::ImageEncoder;
    ensure_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let backend =
            BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(&mut rgb, (w, h))
                .map_err(|e| anyhow::anyhow!("study plot: {e}"))?;
        draw(backend.into_drawing_area(), t, name)
            .map_err(|e| anyhow::anyhow!("study plot: {e}"))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow::anyhow!("study plot: PNG encoding failed: {e}"))?;
    Ok(png)
}

/// A log axis range around the values (a decade when there are none or one).
fn log_range(v: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    let (lo, hi) = if hi / lo < 10.0 {
        (lo / 3.0, hi * 3.0)
    } else {
        (lo / 1.5, hi * 1.5)
    };
    lo..hi
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    t: &StudyTable,
    name: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    // errors in %; a point with error exactly 0 has no place on a log axis: left off
    let pts: Vec<(usize, f64, f64)> = t
        .rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| plot_point(r).map(|(x, e)| (i, x, 100.0 * e)))
        .filter(|(_, x, e)| *x > 0.0 && *e > 0.0)
        .collect();
    let noise = t
        .noise
        .first()
        .filter(|n| n.metric == t.metrics[0] && n.mean != 0.0)
        .map(|n| 100.0 * n.sd / n.mean.abs());
    let xr = log_range(pts.iter().map(|p| p.1));
    let yr = log_range(pts.iter().map(|p| p.2).chain(noise));
    let caption = format!(
        "{name}: wall time against error of {} (reference rung left off: error 0)",
        t.metrics[0]
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.clone().log_scale(), yr.log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("stepping wall time (s)")
        .y_desc(format!("|relative error of {}| (%)", t.metrics[0]))
        .label_style(("sans-serif", 14))
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|x| fmt_number(*x))
        .y_label_formatter(&|y| fmt_number(*y))
        .draw()
        .map_err(err)?;
    if let Some(n) = noise {
        chart
            .draw_series(DashedLineSeries::new(
                [(xr.start, n), (xr.end, n)],
                8,
                6,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(err)?
            .label(format!("noise floor (sd {n:.2} %)"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| t.rows[p.0].pareto)
        .map(|p| (p.1, p.2))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), FRONT.stroke_width(2)))
        .map_err(err)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FRONT.stroke_width(2)));
    chart
        .draw_series(pts.iter().map(|&(i, x, y)| {
            let on = t.rows[i].pareto;
            let color = if on { FRONT } else { SIM_COLOR };
            EmptyElement::at((x, y))
                + Circle::new((0, 0), if on { 6 } else { 4 }, color.filled())
                + Text::new(
                    t.rows[i].name.clone(),
                    (6, -14),
                    ("sans-serif", 13).into_font().color(&color),
                )
        }))
        .map_err(err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}
