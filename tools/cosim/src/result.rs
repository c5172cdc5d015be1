//! Simulation results: named columns over time, written as CSV in fmpy's layout and
//! plotted to PNG.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::prelude::*;

/// What a column holds, for formatting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// Real numbers.
    Real,
    /// Integers and enumerations.
    Integer,
    /// Booleans, stored as 0 and 1.
    Boolean,
}

/// One recorded signal.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// `component.variable` (or `time`).
    pub name: String,
    /// Unit from the model description, if any.
    pub unit: Option<String>,
    /// Value type.
    pub kind: ColumnKind,
}

/// Recorded signals at each communication point. Column 0 is `time`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationResult {
    /// Column descriptions; `columns[0]` is time.
    pub columns: Vec<Column>,
    /// One row per communication point, `rows[k][0]` being its time.
    pub rows: Vec<Vec<f64>>,
}

impl SimulationResult {
    /// An empty result with a `time` column followed by `columns`.
    pub fn new(columns: Vec<Column>) -> Self {
        let mut all = vec![Column { name: "time".into(), unit: Some("s".into()), kind: ColumnKind::Real }];
        all.extend(columns);
        SimulationResult { columns: all, rows: Vec::new() }
    }

    /// Column names, `time` first.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// Index of column `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// The values of column `name` over time.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The time column.
    pub fn time(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r[0]).collect()
    }

    /// The CSV text: a header of double-quoted names beginning with "time", then one
    /// line of comma-separated numbers per row — the layout of fmpy's `write_csv`, so
    /// `fmpy.util.read_csv` reads it. Reals are written with the shortest text that
    /// reads back to the same f64 (fmpy itself writes `%g`, which keeps 6 digits).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let header: Vec<String> = self.columns.iter().map(|c| format!("\"{}\"", c.name)).collect();
        out.push_str(&header.join(","));
        out.push('\n');
        for row in &self.rows {
            for (i, (value, column)) in row.iter().zip(&self.columns).enumerate() {
                if i > 0 {
                    out.push(',');
                }
                match column.kind {
                    ColumnKind::Integer | ColumnKind::Boolean => {
                        let _ = write!(out, "{}", *value as i64);
                    }
                    ColumnKind::Real => {
                        let _ = write!(out, "{}", format_real(*value));
                    }
                }
            }
            out.push('\n');
        }
        out
    }

    /// Write [`SimulationResult::to_csv`] to `path`.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_csv()).with_context(|| format!("cannot write {}", path.display()))
    }

    /// Plot `columns` over time, one panel each, into a PNG at `path`. Text needs a
    /// TrueType font from the system; without one the plot is drawn without text and
    /// a warning is returned.
    pub fn plot_png(&self, path: impl AsRef<Path>, columns: &[&str]) -> Result<PlotOutcome> {
        let path = path.as_ref();
        if columns.is_empty() {
            bail!("no columns to plot");
        }
        let indices: Vec<usize> = columns
            .iter()
            .map(|c| {
                self.index(c).ok_or_else(|| anyhow!("no column \"{c}\" to plot (have {})", self.names().join(", ")))
            })
            .collect::<Result<_>>()?;
        if self.rows.len() < 2 {
            bail!("cannot plot fewer than two points");
        }
        let font = system_font();
        let text = font.is_some();
        let panel_height = 240u32;
        let size = (1200u32, panel_height * columns.len() as u32 + if text { 40 } else { 10 });
        let time = self.time();
        let (t0, t1) = (time[0], time[time.len() - 1]);
        {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(plot_error)?;
            let panels = root.split_evenly((columns.len(), 1));
            for (n, (panel, &i)) in panels.iter().zip(&indices).enumerate() {
                let values: Vec<f64> = self.rows.iter().map(|r| r[i]).collect();
                let (lo, hi) = range(&values);
                let mut builder = ChartBuilder::on(panel);
                builder.margin(8);
                if text {
                    builder.x_label_area_size(if n + 1 == columns.len() { 40 } else { 25 }).y_label_area_size(80);
                    let column = &self.columns[i];
                    let title = match &column.unit {
                        Some(u) => format!("{} [{u}]", column.name),
                        None => column.name.clone(),
                    };
                    builder.caption(title, ("sans-serif", 18));
                }
                let mut chart = builder.build_cartesian_2d(t0..t1, lo..hi).map_err(plot_error)?;
                if text {
                    chart
                        .configure_mesh()
                        .light_line_style(RGBColor(235, 235, 235))
                        .x_desc(if n + 1 == columns.len() { "time [s]" } else { "" })
                        .label_style(("sans-serif", 14))
                        .draw()
                        .map_err(plot_error)?;
                } else {
                    // plotters' mesh draws its grid lines where it draws labels, and
                    // labels need a font: draw a plain grid and frame instead.
                    let grey = RGBColor(225, 225, 225);
                    let lines = (0..=10)
                        .map(|i| t0 + (t1 - t0) * f64::from(i) / 10.0)
                        .map(|t| vec![(t, lo), (t, hi)])
                        .chain((0..=4).map(|i| lo + (hi - lo) * f64::from(i) / 4.0).map(|y| vec![(t0, y), (t1, y)]));
                    chart.draw_series(lines.map(|l| PathElement::new(l, grey))).map_err(plot_error)?;
                    let frame = vec![(t0, lo), (t1, lo), (t1, hi), (t0, hi), (t0, lo)];
                    chart.draw_series(std::iter::once(PathElement::new(frame, BLACK))).map_err(plot_error)?;
                }
                chart
                    .draw_series(LineSeries::new(time.iter().copied().zip(values), BLUE.stroke_width(2)))
                    .map_err(plot_error)?;
            }
            root.present().map_err(plot_error)?;
        }
        Ok(if text {
            PlotOutcome::WithText
        } else {
            PlotOutcome::WithoutText(format!(
                "no TrueType font found (looked for {}); plot has no text",
                FONTS.join(", ")
            ))
        })
    }
}

/// How a plot came out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlotOutcome {
    /// With titles and tick labels.
    WithText,
    /// Without any text, for the reason given (a warning to show the user).
    WithoutText(String),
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

/// Shortest round-trip text of a real, in a form numpy's parser reads (`1e-7`,
/// `0.001`, `100.0`, `nan`, `inf`).
fn format_real(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SimulationResult {
        let mut r = SimulationResult::new(vec![
            Column { name: "a.x".into(), unit: Some("bar".into()), kind: ColumnKind::Real },
            Column { name: "a.n".into(), unit: None, kind: ColumnKind::Integer },
        ]);
        r.rows.push(vec![0.0, 1e-7, 3.0]);
        r.rows.push(vec![0.001, 100.0, -2.0]);
        r
    }

    #[test]
    fn csv_has_fmpy_layout_and_round_trips() {
        let csv = sample().to_csv();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some(r#""time","a.x","a.n""#));
        assert_eq!(lines.next(), Some("0.0,1e-7,3"));
        assert_eq!(lines.next(), Some("0.001,100.0,-2"));
        assert_eq!(lines.next(), None);
        assert_eq!(format_real(0.1 + 0.2).parse::<f64>().unwrap(), 0.1 + 0.2);
        assert_eq!(format_real(f64::NAN), "nan");
    }

    #[test]
    fn columns_are_found_by_name() {
        let r = sample();
        assert_eq!(r.column("a.x").unwrap(), [1e-7, 100.0]);
        assert_eq!(r.time(), [0.0, 0.001]);
        assert!(r.column("b").is_none());
        assert!(r.plot_png("/tmp/never.png", &["b"]).is_err());
    }

    #[test]
    fn ranges_are_never_empty() {
        assert_eq!(range(&[2.0, 2.0]), (1.0, 3.0));
        assert_eq!(range(&[f64::NAN]), (-1.0, 1.0));
        let (lo, hi) = range(&[0.0, 10.0]);
        assert!(lo < 0.0 && hi > 10.0);
    }
}
