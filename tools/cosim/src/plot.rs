//! PNG plots: stacked panels over a shared x axis, each with one or more labelled
//! series. Text needs a TrueType font from the system; without one the plot is drawn
//! without text and the outcome says so.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Result, anyhow, bail};
use plotters::prelude::*;

/// One line of a panel.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend text; empty for a panel with a single unlabelled line.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// One chart of a stacked plot.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Caption, e.g. `plant.pressure [bar]`.
    pub title: String,
    /// Lines drawn on the panel.
    pub series: Vec<Series>,
}

/// How a plot came out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlotOutcome {
    /// With titles and tick labels.
    WithText,
    /// Without any text, for the reason given (a warning to show the user).
    WithoutText(String),
}

/// Line colours, in series order.
const PALETTE: [RGBColor; 5] =
    [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14)];

/// Draw `panels` stacked vertically into a PNG at `path`, sharing the x range.
pub fn plot_panels(path: impl AsRef<Path>, panels: &[Panel], x_label: &str) -> Result<PlotOutcome> {
    let path = path.as_ref();
    if panels.is_empty() {
        bail!("no panels to plot");
    }
    let xs = || panels.iter().flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
    let (x0, x1) = xs().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    // Also refuses NaN bounds, which a plain `x0 >= x1` would let through.
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        bail!("cannot plot fewer than two distinct x values");
    }
    let font = system_font();
    let text = font.is_some();
    let panel_height = 240u32;
    let size = (1200u32, panel_height * panels.len() as u32 + if text { 40 } else { 10 });
    {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (n, (area, panel)) in areas.iter().zip(panels).enumerate() {
            let last = n + 1 == panels.len();
            let ys: Vec<f64> = panel.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)).collect();
            let (lo, hi) = range(&ys);
            let mut builder = ChartBuilder::on(area);
            builder.margin(8);
            if text {
                builder.x_label_area_size(if last { 40 } else { 25 }).y_label_area_size(80);
                builder.caption(&panel.title, ("sans-serif", 18));
            }
            let mut chart = builder.build_cartesian_2d(x0..x1, lo..hi).map_err(plot_error)?;
            if text {
                chart
                    .configure_mesh()
                    .light_line_style(RGBColor(235, 235, 235))
                    .x_desc(if last { x_label } else { "" })
                    .label_style(("sans-serif", 14))
                    .draw()
                    .map_err(plot_error)?;
            } else {
                // plotters' mesh draws its grid lines where it draws labels, and
                // labels need a font: draw a plain grid and frame instead.
                let grey = RGBColor(225, 225, 225);
                let lines = (0..=10)
                    .map(|i| x0 + (x1 - x0) * f64::from(i) / 10.0)
                    .map(|t| vec![(t, lo), (t, hi)])
                    .chain((0..=4).map(|i| lo + (hi - lo) * f64::from(i) / 4.0).map(|y| vec![(x0, y), (x1, y)]));
                chart.draw_series(lines.map(|l| PathElement::new(l, grey))).map_err(plot_error)?;
                let frame = vec![(x0, lo), (x1, lo), (x1, hi), (x0, hi), (x0, lo)];
                chart.draw_series(std::iter::once(PathElement::new(frame, BLACK))).map_err(plot_error)?;
            }
            let labelled = text && panel.series.iter().any(|s| !s.label.is_empty());
            for (k, s) in panel.series.iter().enumerate() {
                let colour = PALETTE[k % PALETTE.len()];
                let drawn = chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), colour.stroke_width(2)))
                    .map_err(plot_error)?;
                if labelled {
                    drawn.label(s.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                }
            }
            if labelled {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .position(SeriesLabelPosition::LowerRight)
                    .draw()
                    .map_err(plot_error)?;
            }
        }
        root.present().map_err(plot_error)?;
    }
    Ok(if text {
        PlotOutcome::WithText
    } else {
        PlotOutcome::WithoutText(format!("no TrueType font found (looked for {}); plot has no text", FONTS.join(", ")))
    })
}

fn plot_error<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e:?}")
}

/// The y range of a panel: the data's range with a margin, never empty.
fn range(values: &[f64]) -> (f64, f64) {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1e-9) };
    (lo - pad, hi + pad)
}

/// Fonts tried for plot text, in order.
const FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
];

/// Register a system font with plotters once per process. plotters keeps fonts in a
/// global table and wants `'static` bytes, so the font file is read once and leaked:
/// one font's worth of memory, for the life of the process.
fn system_font() -> Option<&'static str> {
    static FONT: OnceLock<Option<&'static str>> = OnceLock::new();
    *FONT.get_or_init(|| {
        FONTS.iter().copied().find(|path| {
            let Ok(bytes) = std::fs::read(path) else { return false };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_never_empty() {
        assert_eq!(range(&[2.0, 2.0]), (1.0, 3.0));
        assert_eq!(range(&[f64::NAN]), (-1.0, 1.0));
        let (lo, hi) = range(&[0.0, 10.0]);
        assert!(lo < 0.0 && hi > 10.0);
    }
}
