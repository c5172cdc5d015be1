//! Markdown tables padded for the terminal, and the number formats they use.

/// A markdown table: the first column left-aligned (names), the others right-aligned
/// (numbers). Cells are padded so that the columns line up in a terminal too.
#[derive(Debug)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new(header: &[&str]) -> Self {
        Table { header: header.iter().map(|s| s.to_string()).collect(), rows: Vec::new() }
    }

    /// Append a row; it must have one cell per column.
    pub fn row(&mut self, cells: Vec<String>) {
        assert_eq!(cells.len(), self.header.len(), "a row of {} cells in a table of {} columns", cells.len(), self.header.len());
        self.rows.push(cells);
    }

    pub fn render(&self) -> String {
        let width = |j: usize| {
            std::iter::once(&self.header[j]).chain(self.rows.iter().map(|r| &r[j])).map(|c| c.chars().count()).max().unwrap_or(0).max(3)
        };
        let widths: Vec<usize> = (0..self.header.len()).map(width).collect();
        let line = |cells: &[String]| {
            let padded: Vec<String> = cells
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(j, (c, &w))| if j == 0 { format!("{c:<w$}") } else { format!("{c:>w$}") })
                .collect();
            format!("| {} |\n", padded.join(" | "))
        };
        let rule: Vec<String> =
            widths.iter().enumerate().map(|(j, &w)| if j == 0 { "-".repeat(w) } else { format!("{}:", "-".repeat(w - 1)) }).collect();
        let mut out = line(&self.header);
        out.push_str(&format!("| {} |\n", rule.join(" | ")));
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

/// About three significant digits, never fewer than the integer part: 245, 24.5,
/// 2.45, 0.245, 0.0245. Not finite: "–".
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    let a = x.abs();
    let decimals = if a >= 100.0 || a == 0.0 { 0 } else { (2 - a.log10().floor() as i32).max(0) as usize };
    format!("{x:.decimals$}")
}

/// A ratio: "1.85×".
pub fn ratio(x: f64) -> String {
    if x.is_finite() { format!("{}×", num(x)) } else { "–".into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_about_three_significant_digits() {
        assert_eq!(num(245.31), "245");
        assert_eq!(num(1523.7), "1524");
        assert_eq!(num(24.531), "24.5");
        assert_eq!(num(2.4531), "2.45");
        assert_eq!(num(0.24531), "0.245");
        assert_eq!(num(0.0024531), "0.00245");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-4.5678), "-4.57");
        assert_eq!(num(f64::NAN), "–");
        assert_eq!(ratio(1.849), "1.85×");
        assert_eq!(ratio(f64::INFINITY), "–");
    }

    #[test]
    fn renders_aligned_markdown() {
        let mut t = Table::new(&["name", "value"]);
        t.row(vec!["a".into(), "1.5".into()]);
        t.row(vec!["longer".into(), "12".into()]);
        assert_eq!(
            t.render(),
            "| name   | value |\n\
             | ------ | ----: |\n\
             | a      |   1.5 |\n\
             | longer |    12 |\n"
        );
    }

    #[test]
    #[should_panic(expected = "a row of 1 cells")]
    fn a_short_row_is_refused() {
        Table::new(&["a", "b"]).row(vec!["x".into()]);
    }
}
