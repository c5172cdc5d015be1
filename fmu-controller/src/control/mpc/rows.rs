//! The constraint rows `A z ≤ b` of the QP (module docs, "Constraints"): which rows
//! exist and in what order ([`Rows`]), the one walk that emits every entry of A exactly
//! once ([`Rows::walk`]), and the right-hand sides ([`Rows::fill_rhs`]).
//!
//! Both copies of A are sinks of that walk ([`ConstraintSink`]): the dense one the
//! active-set solver works on ([`DenseQp`]) and the CSC one Clarabel gets (built and
//! refreshed in [`clarabel`](super::clarabel)). So the two cannot disagree; the test
//! `dense_and_sparse_qps_are_equal_entry_by_entry` checks them, bit for bit, on the QPs
//! of short closed loops and hand-made states anyway.

use std::iter::repeat_n;

use super::params::{DEFAULT_CONTROL_HORIZON, DEFAULT_PREDICTION_HORIZON, MpcParams};
use super::super::qp::DenseQp;

/// Slack variables of the QP: ε_b of the band and ε_h of the hard bounds.
pub const SLACKS: usize = 2;

/// Decision variables of the QP for the control horizon H_c: the H_c speed increments
/// and the [`SLACKS`].
pub const fn variable_count(control_horizon: usize) -> usize {
    control_horizon + SLACKS
}

/// Constraint rows of the QP for the horizons H_p and H_c: 4 H_c rate and speed rows,
/// 4 H_p pressure rows and one sign row per slack.
pub const fn row_count(prediction_horizon: usize, control_horizon: usize) -> usize {
    4 * control_horizon + 4 * prediction_horizon + SLACKS
}

/// Decision variables of the QP at the default horizons: 7 (5 increments and 2 slacks).
pub const QP_VARIABLES: usize = variable_count(DEFAULT_CONTROL_HORIZON);

/// Constraint rows of the QP at the default horizons: 142.
pub const QP_ROWS: usize = row_count(DEFAULT_PREDICTION_HORIZON, DEFAULT_CONTROL_HORIZON);

/// The first predicted point the hard output bounds apply to: the first points move by a
/// few tenths of a bar at most whatever the plan (one sample of flow at the rate limit),
/// so bounding them would only make the exact penalty chase sensor noise there.
pub const HARD_BOUND_START: usize = 3;

/// Margin of an inactive pressure bound beyond the reachable range, bar (module docs).
const INACTIVE_MARGIN_BAR: f64 = 1.0;

/// A predicted point's reference counts as the current level (so the hard lower bound
/// applies there once the pressure is in the band) within this fraction of it; the
/// controller clears the band flag at the same relative change.
pub const SAME_LEVEL: f64 = 0.01;

/// Receives the entries of A from [`Rows::walk`].
pub(super) trait ConstraintSink {
    /// `A[row][col] = value`, once per structural entry, in CSC order (column by column,
    /// rows ascending within a column).
    fn entry(&mut self, row: usize, col: usize, value: f64);

    /// The entries `A[first_row + k][col] = values[k]`: consecutive rows of one column,
    /// as [`entry`](Self::entry) would receive them one by one.
    fn run(&mut self, first_row: usize, col: usize, values: impl ExactSizeIterator<Item = f64>) {
        for (k, v) in values.enumerate() {
            self.entry(first_row + k, col, v);
        }
    }
}

/// The dense copy: every entry lands in its place; the entries outside the pattern
/// stay zero.
impl ConstraintSink for DenseQp {
    fn entry(&mut self, row: usize, col: usize, value: f64) {
        self.set_a(row, col, value);
    }

    fn run(&mut self, first_row: usize, col: usize, values: impl ExactSizeIterator<Item = f64>) {
        let column = &mut self.a[col * self.m..(col + 1) * self.m];
        for (a, v) in column[first_row..first_row + values.len()].iter_mut().zip(values) {
            *a = v;
        }
    }
}

/// What the right-hand sides of one sample depend on besides the parameters.
pub(super) struct Rhs<'a> {
    /// Step response s_n, bar per rpm, n = 0 … H_p.
    pub step: &'a [f64],
    /// Free response f_i, bar, i = 0 … H_p.
    pub free: &'a [f64],
    /// Reference at predicted point i, bar (index i − 1).
    pub reference: &'a [f64],
    /// Speed scale σ_u, rpm per unit.
    pub speed_scale: f64,
    /// The command in force, clamped to the speed limits, rpm.
    pub u_prev: f64,
    /// The reference at the start of the prediction, bar (the level of the band flag).
    pub p_now: f64,
    /// Whether the pressure has entered the band (the hard lower bound applies).
    pub in_band: bool,
}

/// Row offsets of the constraint blocks in `A z ≤ b`, in this order (module docs,
/// "Constraints").
#[derive(Clone, Copy, Debug)]
pub(super) struct Rows {
    /// Prediction horizon H_p.
    pub hp: usize,
    /// Control horizon H_c.
    pub hc: usize,
    /// `Δu_j ≤ Δu_max` (H_c rows).
    rate_up: usize,
    /// `−Δu_j ≤ Δu_max` (H_c rows).
    rate_down: usize,
    /// `u_j ≤ u_max` (H_c rows).
    speed_max: usize,
    /// `−u_j ≤ −u_min` (H_c rows).
    speed_min: usize,
    /// `p_i − ε_h ≤ c_hard⁺ r_i` (H_p rows).
    hard_upper: usize,
    /// `p_i − ε_b ≤ c_band⁺ r_i` (H_p rows).
    soft_upper: usize,
    /// `−p_i − ε_b ≤ −c_band⁻ r_i` (H_p rows).
    soft_lower: usize,
    /// `−p_i − ε_h ≤ −c_hard⁻ r_i` (H_p rows).
    hard_lower: usize,
    /// `−ε_b ≤ 0` and `−ε_h ≤ 0`.
    slack_sign: usize,
    /// All rows, [`row_count`].
    pub total: usize,
}

impl Rows {
    pub fn new(hp: usize, hc: usize) -> Self {
        Self {
            hp,
            hc,
            rate_up: 0,
            rate_down: hc,
            speed_max: 2 * hc,
            speed_min: 3 * hc,
            hard_upper: 4 * hc,
            soft_upper: 4 * hc + hp,
            soft_lower: 4 * hc + 2 * hp,
            hard_lower: 4 * hc + 3 * hp,
            slack_sign: 4 * hc + 4 * hp,
            total: row_count(hp, hc),
        }
    }

    /// Number of decision variables, [`variable_count`].
    pub fn variables(&self) -> usize {
        variable_count(self.hc)
    }

    /// Emits every structural entry of A into `sink`, once, in CSC order, scaled as the
    /// solvers see it (module docs, "Scaling": increment columns in units of
    /// σ_u = `speed_scale`, speed rows in units of σ_u, pressure rows in bar), for the
    /// step response `step` (bar/rpm, `step[n]` for n = 0 … H_p). The pattern does not
    /// depend on the values.
    pub fn walk(&self, step: &[f64], speed_scale: f64, sink: &mut impl ConstraintSink) {
        let (hp, hc) = (self.hp, self.hc);
        // A ±1 rpm per rpm entry of a rate or speed row: σ_u in the column, 1/σ_u in
        // the row (1 to rounding).
        let unit = speed_scale * (1.0 / speed_scale);
        for j in 0..hc {
            sink.entry(self.rate_up + j, j, unit);
            sink.entry(self.rate_down + j, j, -unit);
            // u_i for i ≥ j contains Δu_j.
            sink.run(self.speed_max + j, j, repeat_n(unit, hc - j));
            sink.run(self.speed_min + j, j, repeat_n(-unit, hc - j));
            // Predicted point i (1-based) depends on Δu_j for i > j, by s_{i−j}: rows
            // j … H_p − 1 of each pressure block (row i − 1 for point i), s_1 … s_{Hp−j}.
            let response = &step[1..=hp - j];
            let up = || response.iter().map(|s| s * speed_scale);
            let down = || response.iter().map(|s| -(s * speed_scale));
            sink.run(self.hard_upper + j, j, up());
            sink.run(self.soft_upper + j, j, up());
            sink.run(self.soft_lower + j, j, down());
            sink.run(self.hard_lower + j, j, down());
        }
        // Band slack ε_b (column H_c), then hard-bound slack ε_h (column H_c + 1); rows
        // ascend within each column, as CSC needs.
        sink.run(self.soft_upper, hc, repeat_n(-1.0, hp));
        sink.run(self.soft_lower, hc, repeat_n(-1.0, hp));
        sink.entry(self.slack_sign, hc, -1.0);
        sink.run(self.hard_upper, hc + 1, repeat_n(-1.0, hp));
        sink.run(self.hard_lower, hc + 1, repeat_n(-1.0, hp));
        sink.entry(self.slack_sign + 1, hc + 1, -1.0);
    }

    /// Writes the right-hand side `b` of every row (speed rows in units of σ_u, pressure
    /// rows in bar; module docs, "Constraints").
    pub fn fill_rhs(&self, prm: &MpcParams, s: &Rhs<'_>, b: &mut [f64]) {
        let (hp, hc) = (self.hp, self.hc);
        let su = s.speed_scale;
        for j in 0..hc {
            b[self.rate_up + j] = prm.rate_limit / su;
            b[self.rate_down + j] = prm.rate_limit / su;
            b[self.speed_max + j] = (prm.speed_max - s.u_prev) / su;
            b[self.speed_min + j] = (s.u_prev - prm.speed_min) / su;
        }
        for i in 1..=hp {
            let r = s.reference[i - 1];
            let f = s.free[i];
            // An inactive bound: `reach` bounds how far the increments can move p_i at
            // all, so a bound 2·reach + 1 bar beyond the free response never binds.
            let reach: f64 = (0..i.min(hc)).map(|j| s.step[i - j].abs() * prm.rate_limit).sum();
            let inactive = 2.0 * reach + INACTIVE_MARGIN_BAR;
            let bounded = i >= HARD_BOUND_START;
            b[self.hard_upper + i - 1] = if bounded { prm.hard_upper * r - f } else { inactive };
            b[self.soft_upper + i - 1] = prm.band_upper * r - f;
            b[self.soft_lower + i - 1] = f - prm.band_lower * r;
            // The hard lower bound holds at the points whose reference is the level the
            // pressure has entered the band of. Elsewhere the row is inactive.
            let same_level = (r - s.p_now).abs() <= SAME_LEVEL * s.p_now;
            b[self.hard_lower + i - 1] = if bounded && s.in_band && same_level {
                f - prm.hard_lower * r
            } else {
                inactive
            };
        }
        b[self.slack_sign] = 0.0;
        b[self.slack_sign + 1] = 0.0;
    }
}
