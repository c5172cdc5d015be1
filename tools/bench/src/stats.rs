//! The statistics of the tables: medians, percentiles and how often to repeat.

use std::time::Duration;

/// The median of `values` (the mean of the two middle ones for an even count); NaN
/// when empty.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The `p`-th percentile (0 < p ≤ 100) by nearest rank: the smallest value with at
/// least p % of the values at or below it, so p = 100 is the maximum and the result
/// is always one of the values. NaN when empty.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    assert!(p > 0.0 && p <= 100.0, "percentile {p} outside (0, 100]");
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let rank = (p / 100.0 * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// How many times to repeat a measurement: at least `min` times, then more while the
/// part has used less than `budget`, at most `max` times. A slow part gets its
/// minimum, a fast one (after a speed-up) a steadier median in the same time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repeat {
    pub min: usize,
    pub max: usize,
    pub budget: Duration,
}

impl Repeat {
    pub const fn new(min: usize, max: usize, budget_s: u64) -> Self {
        Repeat { min, max, budget: Duration::from_secs(budget_s) }
    }

    /// Whether another round should run after `done` rounds that took `elapsed`.
    pub fn again(&self, done: usize, elapsed: Duration) -> bool {
        done < self.min.max(1) || (done < self.max && elapsed < self.budget)
    }

    /// Rounds over `n` contenders, side by side: each round calls `measure` once for
    /// every contender, starting one later than the round before, so no contender
    /// always runs first (or right after the same other one).
    pub fn rotate<E>(&self, n: usize, mut measure: impl FnMut(usize) -> Result<(), E>) -> Result<(), E> {
        let start = std::time::Instant::now();
        let mut round = 0;
        while self.again(round, start.elapsed()) {
            for i in 0..n {
                measure((i + round) % n)?;
            }
            round += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_starts_each_round_one_later() {
        let mut order = Vec::new();
        let repeat = Repeat::new(3, 3, 0);
        repeat.rotate(3, |i| -> Result<(), ()> {
            order.push(i);
            Ok(())
        }).unwrap();
        assert_eq!(order, [0, 1, 2, 1, 2, 0, 2, 0, 1]);
        // An error stops the rounds at once.
        let mut calls = 0;
        let r = repeat.rotate(3, |i| {
            calls += 1;
            if i == 1 { Err("stop") } else { Ok(()) }
        });
        assert_eq!((r, calls), (Err("stop"), 2));
    }

    #[test]
    fn median_of_odd_and_even_counts_and_unsorted_input() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn percentile_is_nearest_rank() {
        let v: Vec<f64> = (1..=3000).map(f64::from).collect();
        // 99 % of 3000 = 2970 values at or below: the 2970th smallest.
        assert_eq!(percentile(&v, 99.0), 2970.0);
        assert_eq!(percentile(&v, 100.0), 3000.0);
        assert_eq!(percentile(&v, 50.0), 1500.0);
        assert_eq!(percentile(&[5.0, 1.0], 99.0), 5.0);
        assert_eq!(percentile(&[5.0, 1.0], 50.0), 1.0);
        assert_eq!(percentile(&[2.0], 0.1), 2.0);
        assert!(percentile(&[], 99.0).is_nan());
    }

    #[test]
    fn repeat_runs_the_minimum_then_fills_the_budget_up_to_the_maximum() {
        let r = Repeat::new(3, 5, 10);
        let s = Duration::from_secs;
        assert!(r.again(0, s(100)) && r.again(2, s(100)), "the minimum runs whatever the time");
        assert!(!r.again(3, s(10)), "budget used up after the minimum");
        assert!(r.again(3, s(9)) && r.again(4, s(9)));
        assert!(!r.again(5, s(0)), "never beyond the maximum");
        // A minimum of 0 still measures once.
        assert!(Repeat::new(0, 0, 0).again(0, s(1)) && !Repeat::new(0, 0, 0).again(1, s(0)));
    }
}
