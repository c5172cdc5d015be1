//! The comparison of two result CSVs of cosim that the cross-platform tests share
//! (win64 under Wine, aarch64-linux under qemu, each against linux64).

/// A result CSV of cosim: the header's column names and the rows of numbers.
#[derive(Debug)]
pub struct Table {
    /// The column names.
    pub columns: Vec<String>,
    /// The rows of numbers.
    pub rows: Vec<Vec<f64>>,
}

pub fn parse(csv: &str) -> Table {
    let mut lines = csv.lines();
    let columns = lines.next().expect("a header").split(',').map(|c| c.trim_matches('"').to_owned()).collect();
    let rows = lines
        .map(|line| line.split(',').map(|v| v.parse().unwrap_or_else(|_| panic!("not a number: {v}"))).collect())
        .collect();
    Table { columns, rows }
}

/// Columns that count solver steps rather than measure anything: with the tuned
/// ga_eso_mpc (R = 0) the QP is nearly flat along late increments, and rounding that
/// differs between the two builds can take the active-set solver to the same
/// solution in a different number of steps (E1: 21 against 23 at one sample, while
/// every signal agrees within 3e-11 of its scale).
const SOLVER_STEP_COUNTS: &[&str] = &["controller.solver_iterations"];

/// The largest difference between two tables, each relative to the largest
/// magnitude its column reaches in either (signals cross zero, so relative to
/// the value itself would make the noise of a zero crossing infinite). Fails when
/// the tables differ in shape.
pub fn worst_relative_difference(a: &Table, b: &Table) -> Result<(f64, String), String> {
    if a.columns != b.columns || a.rows.len() != b.rows.len() {
        return Err(format!(
            "shapes differ: {} × {:?} against {} × {:?}",
            a.rows.len(),
            a.columns,
            b.rows.len(),
            b.columns
        ));
    }
    let mut worst = (0.0, String::new());
    for (c, name) in a.columns.iter().enumerate() {
        if SOLVER_STEP_COUNTS.contains(&name.as_str()) {
            continue;
        }
        let scale = a.rows.iter().chain(&b.rows).map(|r| r[c].abs()).fold(f64::MIN_POSITIVE, f64::max);
        for (i, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
            if ra.len() != a.columns.len() || rb.len() != a.columns.len() {
                return Err(format!(
                    "row {i} has {} and {} values for {} columns",
                    ra.len(),
                    rb.len(),
                    a.columns.len()
                ));
            }
            // A NaN on either side must count as a difference, not vanish in max().
            let d = match (ra[c] - rb[c]).abs() / scale {
                d if d.is_nan() => f64::INFINITY,
                d => d,
            };
            if d > worst.0 {
                worst = (d, format!("{name} at row {i}: {} vs {}", ra[c], rb[c]));
            }
        }
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_comparison_sees_a_difference_of_one_part_in_a_billion() {
        let a = parse("\"time\",\"x\",\"v\"\n0.0,100.0,0.0\n0.001,200.0,-1.0\n");
        let same = parse("\"time\",\"x\",\"v\"\n0.0,100.0,0.0\n0.001,200.0,-1.0\n");
        assert_eq!(worst_relative_difference(&a, &same).unwrap().0, 0.0);
        let off = parse("\"time\",\"x\",\"v\"\n0.0,100.0,0.0\n0.001,200.0000004,-1.0\n");
        let (worst, at) = worst_relative_difference(&a, &off).unwrap();
        assert!((worst - 2e-9).abs() < 1e-12 && at.starts_with("x at row 1"), "{worst} {at}");
        // Near zero, the column's scale counts, not the value's.
        let near_zero = parse("\"time\",\"x\",\"v\"\n0.0,100.0,1e-12\n0.001,200.0,-1.0\n");
        assert!(worst_relative_difference(&a, &near_zero).unwrap().0 <= 1e-12);
        let nan = parse("\"time\",\"x\",\"v\"\n0.0,100.0,NaN\n0.001,200.0,-1.0\n");
        assert_eq!(worst_relative_difference(&a, &nan).unwrap().0, f64::INFINITY);
        let short = parse("\"time\",\"x\",\"v\"\n0.0,100.0,0.0\n");
        assert!(worst_relative_difference(&a, &short).is_err());
    }
}
