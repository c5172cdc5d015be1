//! Simulation results: named columns over time, written as CSV in fmpy's layout and
//! plotted to PNG (through [`crate::plot`]).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};

pub use crate::plot::{Panel, PlotOutcome, Series, plot_panels};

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
        if columns.is_empty() {
            bail!("no columns to plot");
        }
        let time = self.time();
        let panels = columns
            .iter()
            .map(|c| {
                let i = self.index(c).ok_or_else(|| anyhow!("no column \"{c}\" to plot (have {})", self.names().join(", ")))?;
                let column = &self.columns[i];
                let title = match &column.unit {
                    Some(u) => format!("{} [{u}]", column.name),
                    None => column.name.clone(),
                };
                let values = self.rows.iter().map(|r| r[i]);
                Ok(Panel { title, series: vec![Series { label: String::new(), points: time.iter().copied().zip(values).collect() }] })
            })
            .collect::<Result<Vec<_>>>()?;
        plot_panels(path, &panels, "time [s]")
    }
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

}
