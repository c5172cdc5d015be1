//! Incremental constrained model predictive control of the cushion pressure (SPEC §3,
//! the paper's eqs. 27–41), solved as a quadratic program by a dense active-set solver,
//! with Clarabel as its fallback and reference.
//!
//! **Prediction.** The state `ξ = [x_p, v_p, p_L, u_{−1}]` extends the model's state by
//! the previous command; the decision vector is `z = [Δu_0 … Δu_{Hc−1}, ε]`, the speed
//! increments over the control horizon and one slack. The speed over the horizon is
//! `u_i = u_{−1} + Σ_{j≤min(i,Hc−1)} Δu_j` (held after H_c). With the model discretized
//! exactly at the current chamber volume ([`discretize`]) and the disturbance estimate
//! `d̂` held, the predicted pressures are affine in the increments:
//!
//! ```text
//! p_i = f_i + Σ_{j<min(i,Hc)} Θ_{ij} Δu_j,     i = 1 … H_p,      Θ_{ij} = s_{i−j}
//! ```
//!
//! where `f_i` is the free response (all `Δu = 0`, i.e. `u` held at `u_{−1}`, `d̂` held)
//! and `s_n = Σ_{m<n} C A_d^m B_d` the model's step response to one rpm (negative:
//! a faster pump lowers the pressure). Everything in the QP is in bar and rpm.
//!
//! **Cost** (pressures in bar, speeds in rpm):
//!
//! ```text
//! J = Σ_{i=1}^{Hp} Q (p_i − r_i)² + Σ_{i=0}^{Hc−1} [R Δu_i² + S (u_i − u_t)²]
//!     + ρ (ε_b² + ε_h²) + λ_b ε_b + λ_h ε_h
//! ```
//!
//! with the speed target `u_t` = the holding speed `u_ss + d̂/g` ([`InputPenalty::Deviation`],
//! default; it reduces to SPEC's `u_ss = 60 (A_p v̂ − C_t p_ref)/D_p` when `d̂ = 0`) or
//! `u_t = 0` ([`InputPenalty::Absolute`], the paper's `S‖u‖²`, which leaves an offset).
//! Written as `½ zᵀ P z + qᵀ z` (the constant dropped, everything halved):
//!
//! ```text
//! P_{jl} = Q Σ_i Θ_{ij} Θ_{il} + R δ_{jl} + S (H_c − max(j, l)),     P_εε = ρ (both slacks)
//! q_j    = Q Σ_i Θ_{ij} (f_i − r_i) + S (H_c − j)(u_{−1} − u_t),    q_ε = λ/2 (λ_b, λ_h)
//! ```
//!
//! **Constraints**, all rows of `A z ≤ b` (Clarabel's nonnegative cone on `b − A z`),
//! with `r_i` the reference at predicted point i (previewed or extrapolated, see below):
//!
//! | rows | constraint |
//! |---|---|
//! | H_c, H_c | `−Δu_max ≤ Δu_j ≤ Δu_max` (hard) |
//! | H_c, H_c | `u_min ≤ u_j ≤ u_max` (hard) |
//! | H_p | `p_i ≤ c_hard⁺ r_i + ε_h` (hard upper, softened exactly) |
//! | H_p, H_p | `c_band⁻ r_i − ε_b ≤ p_i ≤ c_band⁺ r_i + ε_b` (soft band) |
//! | H_p | `p_i ≥ c_hard⁻ r_i − ε_h` where `in_band` and r_i is the current level, else `p_i ≥ f_i − (2 ρ_i + 1 bar)` (inactive) |
//! | 2 | `ε_b ≥ 0`, `ε_h ≥ 0` |
//!
//! **Soft output bounds.** A hard bound on a noisy pressure that the computation delay
//! and the rate limit leave nearly uncontrollable for the first few points makes the QP
//! infeasible exactly when control matters most. So every output bound is soft, and
//! only the input and rate bounds are hard; with `u_{−1}` inside the speed limits,
//! `Δu = 0` is always feasible and the QP always has a solution. The decision vector is
//! `z = [Δu_0 … Δu_{Hc−1}, ε_b, ε_h]`, one slack for the band and one shared by both hard
//! bounds, each priced `λ ε + ρ ε²` in the cost. For the hard bounds this is an exact
//! penalty: if `λ_h` exceeds the sum of the multipliers the hard-constrained QP would
//! have, its solution is the penalized QP's solution with `ε_h = 0` whenever it exists.
//! Those multipliers are marginal costs per bar of relaxation, bounded by the tracking
//! term (`Σ 2Q|p_i − r_i|` ≤ 2·400·30·30 bar ≈ 7e5) and the increment term (a bar at
//! p_1 is ≈ 850 rpm of Δu_0, `2 R Δu_max · 850` ≈ 2e5 R), so `λ_h = 1e7` per bar is
//! exact for every weight in the tuner's ranges (the test
//! `mpc_honours_limits_and_holds_the_hard_bound_exactly_where_it_can` checks it). When
//! a hard bound cannot be met, the solution keeps the worst violation as small as the
//! limits allow, which is what the bound is for (a release at the rate limit). The band
//! gets a moderate `λ_b` (100 per bar) with the quadratic ρ: it is a preference, not a
//! limit. The ε ≥ 0 rows are needed with an L1 price (a negative ε would earn the
//! linear term); unlike a zero-priced slack they are not degenerate, since at ε = 0
//! their multiplier is λ > 0.
//!
//! An inactive bound is a finite number, not infinity: `ρ_i = Σ_j |Θ_ij| Δu_max` bounds
//! how far the increments can move `p_i` at all, so `p_i ≥ f_i − (2 ρ_i + 1 bar)` can
//! never bind, and being only a few bar wide it does not spoil the solver's residual
//! norms the way a huge number would. The sparsity pattern never changes, so the solver
//! built once can be updated in place.
//!
//! **Computation delay.** The command computed from the measurements at `t` acts from
//! `t + T`. The caller ([`Controller`](super::Controller)) therefore passes the state
//! *at `t + T`* (the ESO's one-step prediction, or the measured state propagated one
//! sample with the command already applied), so the pressure that the delay makes
//! uncontrollable is the prediction's starting point; `p_1` already depends on `Δu_0`.
//!
//! **Moving slides and references.** The free response holds the acceleration `a` the
//! caller passes (the observer's, when it is significant) rather than the velocity: a
//! constant `a` adds `[T²/2, T, k T²/2]` per sample to `[x_p, v_p, p_L]`. The reference
//! is not held over the horizon either: [`Mpc::solve_previewed`] takes it point by
//! point (a built-in profile is known ahead), and [`Mpc::solve`] extrapolates it at the
//! caller's `reference_rate` (an external reference that is ramping).
//!
//! **Solvers.** By default ([`QpSolver::ActiveSet`]) the QP goes to the dense dual
//! active-set solver of [`qp`](super::qp): with 6 variables and at most a few active
//! rows it solves an E1 sample in a few steps, about 50× faster than Clarabel, whose
//! interior-point iterations each pay for all 142 rows. It starts every sample from the
//! unconstrained minimum, so it carries nothing between samples. When it fails (step
//! limit, rounding; with soft output bounds an infeasibility can only be rounding)
//! Clarabel solves the same QP. [`QpSolver::Clarabel`] uses Clarabel alone.
//! The tests check the two against each other on every sample of E1 and E2.
//!
//! **Failure.** If no solver returns a solution (numerical failure, the iteration
//! limit, a non-finite input) the MPC holds the previous command and reports
//! [`SolverStatus::Fallback`]; the [`Controller`](super::Controller) then applies its
//! PID law, which tracks every MPC command so that it takes over without a bump. Every
//! returned command is finite and within the speed and rate limits.
//!
//! **Scaling.** Clarabel's own (Ruiz) equilibration is switched off: it is computed once
//! when the solver is built and then frozen, and with it the solver stalled
//! (`InsufficientProgress`) on some samples whose data had drifted from the one it was
//! built on. Instead the QP is scaled by fixed factors that do not depend on the sample:
//! the increments are in units of σ_u = Δu_max (so the box rows read `|z_j| ≤ 1`), the
//! speed rows are divided by σ_u, the pressure rows stay in bar, and the cost is divided
//! by c_J, the mean diagonal of the increments' block of P on a nominal sample computed
//! at construction (so P is of order one). Because nothing depends on the history, a
//! solver updated in place and one built fresh for the same sample take the same
//! iterates.
//!
//! **Default weights**, from closed-loop runs on the plant model of SPEC §2 (E1, 0.3 bar
//! noise, ESO defaults):
//!
//! * `R = 1 /rpm²` damps the reaction to sensor noise: mean steady error 0.075 bar
//!   against 0.133 bar at R = 0.01 (Q = 400). It also keeps margin against the
//!   cushion's lightly damped mechanical mode at ≈ 73 Hz (see the ESO docs): with a
//!   faster ESO (ω_p = 200 rad/s) R = 0.01 locked the loop into a limit cycle on it.
//!   R ∈ [0.3, 3] works for every Q in [10, 400] (overshoot 0.8–3.2 %).
//! * `S = 0.01 /rpm²`. Speeds are in rpm, so during the build `u − u_t` is several hundred
//!   rpm and S competes with Q: E1 build time 0.157 s at S = 0.01, 0.172 s at S = 0.1,
//!   0.71 s at S = 1 (Q = 100); at S = 20, Q = 400 the pressure has not reached the band
//!   2 s after the step. In these units the useful range is `S ≲ 10⁻³ Q`; most of
//!   SPEC §5's S ∈ [0, 20] gives a sluggish build.
//! * `Q = 100 /bar²`: Q ∈ [10, 400] all build in 0.156–0.158 s with 1.5–2.0 % overshoot.
//! * `ρ = 1000 /bar²`: ρ ∈ [100, 10 000] changes the overshoot only between 1.4 and 1.8 %.
//!
//! **No allocation per sample.** The QP's vectors, its dense copy, the CSC values of
//! P and A and the active-set workspace are allocated once; each sample overwrites
//! them. Clarabel gets them through `update_P/A/q/b` (presolve off, structural zeros
//! kept), which copy in place, but its `solve` allocates once (it resets its internal
//! timer tree), so a sample allocates nothing unless Clarabel is called (measured by
//! the test `controller_sample_does_not_allocate`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as QpStatus,
    SupportedConeT,
};

use super::model::{ModelParams, PA_PER_BAR, discretize};
use super::qp::{ActiveSetSolver, DenseQp, dot};
use crate::codes::{qp_solver, solver_status};

/// Margin of an inactive hard lower bound beyond the reachable range, bar (see `fill`).
const INACTIVE_MARGIN_BAR: f64 = 1.0;

/// A predicted point's reference counts as the current level (so the hard lower bound
/// applies there once the pressure is in the band) within this fraction of it; the
/// controller clears the band flag at the same relative change.
pub const SAME_LEVEL: f64 = 0.01;

/// Largest constraint violation (bar on the pressure rows, σ_u on the speed rows) of a
/// point Clarabel reports as (almost) solved that is still used: at reduced accuracy
/// it has been seen to return points 2–17 bar outside the hard bounds of infeasible
/// QPs.
const CLARABEL_VIOLATION_LIMIT: f64 = 1e-3;

/// The first predicted point the hard bounds apply to (see `fill`).
const HARD_BOUND_START: usize = 3;

/// Default L1 weight of the band slack, per bar (module docs, "Soft output bounds").
pub const DEFAULT_BAND_L1: f64 = 100.0;

/// Default L1 weight of the hard-bound slack, per bar (module docs, "Soft output bounds").
pub const DEFAULT_HARD_L1: f64 = 1e7;

/// Smallest slack weight used: ρ = 0 would leave ε without cost and the QP without a
/// unique solution.
const MIN_RHO: f64 = 1e-6;

/// What the `S` term of the cost pulls the speed toward.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputPenalty {
    /// `S (u − u_t)²` with `u_t` the speed that holds the reference (default).
    Deviation,
    /// `S u²`, the paper's form; pulls the speed toward 0 and leaves an offset.
    Absolute,
}

/// Which solver solves the QP (module docs, "Solvers").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpSolver {
    /// The dense dual active-set solver, with Clarabel when it fails (default).
    ActiveSet,
    /// Clarabel's interior-point method alone (the reference).
    Clarabel,
}

impl QpSolver {
    /// The code used at the interface ([`crate::codes::qp_solver`]; 0 stands for none).
    pub fn code(self) -> u8 {
        match self {
            QpSolver::ActiveSet => qp_solver::ACTIVE_SET as u8,
            QpSolver::Clarabel => qp_solver::CLARABEL as u8,
        }
    }

    /// The solver with [`code`](Self::code) `c`, `None` for any other value.
    pub fn from_code(c: u8) -> Option<Self> {
        [QpSolver::ActiveSet, QpSolver::Clarabel].into_iter().find(|s| s.code() == c)
    }
}

/// Add and drop steps the active-set solver may take per variable before it gives up
/// and Clarabel takes over; a solve takes about one step per active row.
const ACTIVE_SET_STEPS_PER_VARIABLE: usize = 20;

/// Tuning and limits of the MPC.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcParams {
    /// Prediction horizon H_p, samples.
    pub prediction_horizon: usize,
    /// Control horizon H_c (≤ H_p), samples; increments beyond it are zero.
    pub control_horizon: usize,
    /// Pressure tracking weight Q, 1/bar² (SPEC §5 tunes it in [0, 400]).
    pub weight_q: f64,
    /// Speed increment weight R, 1/rpm².
    pub weight_r: f64,
    /// Speed weight S, 1/rpm² (SPEC §5 tunes it in [0, 20]).
    pub weight_s: f64,
    /// Quadratic weight ρ of both slacks, 1/bar².
    pub weight_rho: f64,
    /// L1 weight of the band's slack, per bar.
    pub weight_band_l1: f64,
    /// L1 weight of the hard bounds' slack, per bar: large enough that the hard bounds
    /// hold exactly whenever they can (module docs, "Soft output bounds").
    pub weight_hard: f64,
    /// What the S term penalizes.
    pub input_penalty: InputPenalty,
    /// Lowest pump speed u_min, rpm.
    pub speed_min: f64,
    /// Highest pump speed u_max, rpm.
    pub speed_max: f64,
    /// Largest speed change per sample Δu_max, rpm per sample.
    pub rate_limit: f64,
    /// Lower edge of the soft band, fraction of p_ref.
    pub band_lower: f64,
    /// Upper edge of the soft band, fraction of p_ref.
    pub band_upper: f64,
    /// Hard upper pressure bound, fraction of p_ref.
    pub hard_upper: f64,
    /// Hard lower pressure bound (only once in the band), fraction of p_ref.
    pub hard_lower: f64,
    /// Iteration limit of the interior-point solver.
    pub max_iterations: u32,
    /// Which solver solves the QP.
    pub qp_solver: QpSolver,
}

impl Default for MpcParams {
    /// SPEC §3 horizons and limits; Q = 100 /bar², R = 1 /rpm², S = 0.01 /rpm²,
    /// ρ = 1000 /bar² (module docs, "Default weights").
    fn default() -> Self {
        Self {
            prediction_horizon: 30,
            control_horizon: 5,
            weight_q: 100.0,
            weight_r: 1.0,
            weight_s: 0.01,
            weight_rho: 1000.0,
            weight_band_l1: DEFAULT_BAND_L1,
            weight_hard: DEFAULT_HARD_L1,
            input_penalty: InputPenalty::Deviation,
            speed_min: 0.0,
            speed_max: 1500.0,
            rate_limit: 100.0,
            band_lower: 0.975,
            band_upper: 1.025,
            hard_upper: 1.075,
            hard_lower: 0.95,
            max_iterations: 50,
            qp_solver: QpSolver::ActiveSet,
        }
    }
}

impl MpcParams {
    /// Checks horizons, limits, bound ordering and weights; the message names the value.
    pub fn validate(&self) -> Result<(), String> {
        let (hp, hc) = (self.prediction_horizon, self.control_horizon);
        if hc == 0 || hp == 0 {
            return Err(format!(
                "horizons must be >= 1, got prediction_horizon = {hp}, control_horizon = {hc}"
            ));
        }
        if hc > hp {
            return Err(format!(
                "control_horizon ({hc}) must not exceed prediction_horizon ({hp})"
            ));
        }
        if hp > 10_000 {
            return Err(format!("prediction_horizon must be <= 10000, got {hp}"));
        }
        for (name, w) in [
            ("weight_q", self.weight_q),
            ("weight_r", self.weight_r),
            ("weight_s", self.weight_s),
            ("weight_rho", self.weight_rho),
            ("weight_band_l1", self.weight_band_l1),
            ("weight_hard", self.weight_hard),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(format!("{name} must be finite and >= 0, got {w}"));
            }
        }
        let (lo, hi) = (self.speed_min, self.speed_max);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "speed limits must be finite with speed_min < speed_max, got [{lo}, {hi}]"
            ));
        }
        let r = self.rate_limit;
        if !(r.is_finite() && r > 0.0) {
            return Err(format!("rate_limit must be finite and > 0, got {r}"));
        }
        let bounds = [
            self.hard_lower,
            self.band_lower,
            self.band_upper,
            self.hard_upper,
        ];
        let ordered = bounds.iter().all(|b| b.is_finite() && *b >= 0.0)
            && bounds.windows(2).all(|w| w[0] <= w[1])
            && self.band_lower < self.band_upper;
        if !ordered {
            return Err(format!(
                "pressure bounds must be finite, >= 0 and ordered \
                 hard_lower <= band_lower < band_upper <= hard_upper, got {bounds:?}"
            ));
        }
        if self.max_iterations == 0 {
            return Err("max_iterations must be >= 1, got 0".to_owned());
        }
        Ok(())
    }

    /// The speed limits as `(u_min, u_max, Δu_max)`, rpm, rpm, rpm per sample.
    pub fn limits(&self) -> (f64, f64, f64) {
        (self.speed_min, self.speed_max, self.rate_limit)
    }
}

/// One sample's data for the MPC: the state at the instant the command starts to act.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcInput {
    /// Piston position, m.
    pub x_p: f64,
    /// Piston velocity, m/s.
    pub v_p: f64,
    /// Load pressure, Pa.
    pub p_l: f64,
    /// Disturbance on the pressure equation, held over the horizon, Pa/s.
    pub disturbance: f64,
    /// Piston acceleration, held over the horizon, m/s² (0: the velocity is held).
    pub acceleration: f64,
    /// The command in force until this one takes over (u_{−1}), rpm.
    pub u_prev: f64,
    /// Pressure reference at the start of the prediction, Pa.
    pub p_ref: f64,
    /// Rate at which the reference is extrapolated over the horizon, Pa/s, when no
    /// preview is given ([`Mpc::solve_previewed`]).
    pub reference_rate: f64,
    /// Whether the hard lower bound applies (the pressure has entered the band).
    pub in_band: bool,
}

/// The solver's outcome, as reported in the `solver_status` output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum SolverStatus {
    /// Solved to full accuracy.
    Solved = solver_status::SOLVED as u8,
    /// Solved to reduced accuracy.
    AlmostSolved = solver_status::ALMOST_SOLVED as u8,
    /// The solver failed (infeasible, iteration limit, numerical): fallback command.
    Fallback = solver_status::FALLBACK as u8,
    /// No QP in this strategy (PID).
    NotUsed = solver_status::NOT_USED as u8,
}

impl SolverStatus {
    /// The numeric code of the status (0 … 3).
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// One sample's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcOutput {
    /// Pump speed command, rpm (within the limits).
    pub u: f64,
    /// How it was obtained.
    pub status: SolverStatus,
    /// Iterations of the solver that produced the command: active-set steps or
    /// interior-point iterations (those of the last solver tried after a fallback).
    pub iterations: u32,
    /// The solver whose solution gave the command (`None`: the fallback command).
    pub solved_by: Option<QpSolver>,
}

/// Row offsets of the constraint blocks in `A z ≤ b`.
#[derive(Clone, Copy, Debug)]
struct Rows {
    rate_up: usize,
    rate_down: usize,
    speed_max: usize,
    speed_min: usize,
    hard_upper: usize,
    soft_upper: usize,
    soft_lower: usize,
    hard_lower: usize,
    /// `−ε_b ≤ 0` and `−ε_h ≤ 0`.
    slack_sign: usize,
    total: usize,
}

impl Rows {
    fn new(hp: usize, hc: usize) -> Self {
        Self {
            rate_up: 0,
            rate_down: hc,
            speed_max: 2 * hc,
            speed_min: 3 * hc,
            hard_upper: 4 * hc,
            soft_upper: 4 * hc + hp,
            soft_lower: 4 * hc + 2 * hp,
            hard_lower: 4 * hc + 3 * hp,
            slack_sign: 4 * hc + 4 * hp,
            total: 4 * hc + 4 * hp + 2,
        }
    }
}

/// Visits every structural entry of the constraint matrix A in CSC order (column by
/// column, rows ascending), with its value for the step response `step` (bar/rpm,
/// `step[n]` for n = 0 … H_p). The same walk builds the pattern and fills the values,
/// so the two cannot disagree.
fn visit_a(step: &[f64], hp: usize, hc: usize, rows: &Rows, mut f: impl FnMut(usize, usize, f64)) {
    for j in 0..hc {
        f(rows.rate_up + j, j, 1.0);
        f(rows.rate_down + j, j, -1.0);
        for i in j..hc {
            f(rows.speed_max + i, j, 1.0);
        }
        for i in j..hc {
            f(rows.speed_min + i, j, -1.0);
        }
        // Predicted point i (1-based) depends on Δu_j for i > j; row index i − 1.
        for i in (j + 1)..=hp {
            f(rows.hard_upper + i - 1, j, step[i - j]);
        }
        for i in (j + 1)..=hp {
            f(rows.soft_upper + i - 1, j, step[i - j]);
        }
        for i in (j + 1)..=hp {
            f(rows.soft_lower + i - 1, j, -step[i - j]);
        }
        for i in (j + 1)..=hp {
            f(rows.hard_lower + i - 1, j, -step[i - j]);
        }
    }
    // Band slack ε_b (column H_c), then hard-bound slack ε_h (column H_c + 1); rows
    // ascend within each column, as CSC needs.
    for i in 0..hp {
        f(rows.soft_upper + i, hc, -1.0);
    }
    for i in 0..hp {
        f(rows.soft_lower + i, hc, -1.0);
    }
    f(rows.slack_sign, hc, -1.0);
    for i in 0..hp {
        f(rows.hard_upper + i, hc + 1, -1.0);
    }
    for i in 0..hp {
        f(rows.hard_lower + i, hc + 1, -1.0);
    }
    f(rows.slack_sign + 1, hc + 1, -1.0);
}

/// [`visit_a`] with each entry scaled as the solvers see it: increment columns in units
/// of σ_u = `speed_scale`, speed rows in units of σ_u.
fn scaled_a_entries(step: &[f64], hp: usize, hc: usize, rows: &Rows, speed_scale: f64, mut f: impl FnMut(usize, usize, f64)) {
    visit_a(step, hp, hc, rows, |row, col, v| {
        let col_scale = if col < hc { speed_scale } else { 1.0 };
        let row_scale = if row < rows.hard_upper { 1.0 / speed_scale } else { 1.0 };
        f(row, col, v * col_scale * row_scale);
    });
}

/// The QP's numbers for one sample, in the solver's layout, plus the scratch they are
/// computed from. Allocated once.
#[derive(Clone, Debug)]
struct QpData {
    /// Prediction horizon H_p.
    hp: usize,
    /// Control horizon H_c.
    hc: usize,
    /// Constraint row layout.
    rows: Rows,
    /// Upper-triangular CSC values of P.
    p_vals: Vec<f64>,
    /// CSC values of A (copied from `dense` only when Clarabel is called).
    a_vals: Vec<f64>,
    /// Step response s_n, bar per rpm, n = 0 … H_p (s_0 = 0).
    step: Vec<f64>,
    /// Free response f_i, bar, i = 0 … H_p (f_0 = the starting pressure).
    free: Vec<f64>,
    /// Reference at each predicted point, bar (index i − 1 for point i), written by
    /// the caller through [`Mpc::reference_mut`] in Pa and converted in `fill`.
    reference: Vec<f64>,
    /// Speed scale σ_u of the increments in the QP, rpm per unit (the rate limit).
    speed_scale: f64,
    /// Cost scale c_J: the QP's cost is J / c_J.
    cost_scale: f64,
    /// The same QP, dense, for the active-set solver.
    dense: DenseQp,
}

/// An input that has passed the finiteness checks, with the previous command clamped.
#[derive(Clone, Copy, Debug)]
struct Checked {
    x_p: f64,
    v_p: f64,
    p_l: f64,
    disturbance: f64,
    u_prev: f64,
    acceleration: f64,
    p_ref: f64,
    in_band: bool,
    /// What the S term pulls toward, rpm.
    target: f64,
}

impl QpData {
    fn new(hp: usize, hc: usize, speed_scale: f64) -> Self {
        let rows = Rows::new(hp, hc);
        let mut a_count = 0;
        visit_a(&vec![0.0; hp + 1], hp, hc, &rows, |_, _, _| a_count += 1);
        let p_count = hc * (hc + 1) / 2 + 2;
        let mut data = Self {
            hp,
            hc,
            rows,
            p_vals: Vec::with_capacity(p_count),
            a_vals: Vec::with_capacity(a_count),
            step: vec![0.0; hp + 1],
            free: vec![0.0; hp + 1],
            reference: vec![0.0; hp],
            speed_scale,
            cost_scale: 1.0,
            dense: DenseQp::zeros(hc + 2, rows.total),
        };
        // The rows and entries that do not depend on the sample (rate, speed and slack)
        // go into the dense copy once; `fill` writes the pressure rows' increments.
        let zeros = vec![0.0; hp + 1];
        let dense = &mut data.dense;
        scaled_a_entries(&zeros, hp, hc, &rows, speed_scale, |row, col, v| dense.set_a(row, col, v));
        data
    }

    /// The upper triangle of P as a CSC matrix with the current values.
    fn p_matrix(&self) -> CscMatrix<f64> {
        let n = self.hc + 2;
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(self.p_vals.len());
        colptr.push(0);
        for l in 0..self.hc {
            rowval.extend(0..=l);
            colptr.push(rowval.len());
        }
        // The two slacks have diagonal weights only.
        for l in self.hc..n {
            rowval.push(l);
            colptr.push(rowval.len());
        }
        CscMatrix::new(n, n, colptr, rowval, self.p_vals.clone())
    }

    /// A as a CSC matrix with the current values, computed from the step response by
    /// the CSC walk and not from the dense copy, so that the reference solution checks
    /// the dense copy too.
    fn a_matrix(&self) -> CscMatrix<f64> {
        let n = self.hc + 2;
        let mut colptr = vec![0; n + 1];
        let mut rowval = Vec::with_capacity(self.a_vals.capacity());
        let mut values = Vec::with_capacity(self.a_vals.capacity());
        scaled_a_entries(&self.step, self.hp, self.hc, &self.rows, self.speed_scale, |row, col, v| {
            rowval.push(row);
            values.push(v);
            colptr[col + 1] += 1;
        });
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        CscMatrix::new(self.rows.total, n, colptr, rowval, values)
    }

    /// A's CSC values for Clarabel (only when it is called: the active-set solver
    /// needs only the dense copy).
    fn refresh_csc_a(&mut self) {
        let a_vals = &mut self.a_vals;
        a_vals.clear();
        scaled_a_entries(&self.step, self.hp, self.hc, &self.rows, self.speed_scale, |_, _, v| a_vals.push(v));
    }

    /// Computes prediction, cost and constraints for one sample (module docs).
    fn fill(&mut self, prm: &MpcParams, model: &ModelParams, ts: f64, s: &Checked) {
        let (hp, hc) = (self.hp, self.hc);
        let dm = discretize(model, s.x_p, ts);

        // Step response to one rpm, and free response with u held at u_{−1}.
        let mut w = dm.b / PA_PER_BAR;
        self.step[0] = 0.0;
        for n in 1..=hp {
            self.step[n] = self.step[n - 1] + w[2];
            w = dm.a * w;
        }
        // A constant acceleration a adds [T²/2, T, k T²/2] per sample (the pressure term
        // to first order in the leakage pole, whose a_l T is below 1e-3).
        let half_t2 = 0.5 * ts * ts;
        let accel = nalgebra::Vector3::new(half_t2, ts, dm.a[(2, 1)] / ts * half_t2) * s.acceleration;
        let mut x = nalgebra::Vector3::new(s.x_p, s.v_p, s.p_l);
        self.free[0] = s.p_l / PA_PER_BAR;
        for i in 1..=hp {
            x = dm.a * x + dm.b * s.u_prev + dm.e * s.disturbance + accel;
            self.free[i] = x[2] / PA_PER_BAR;
        }
        let p_now = s.p_ref / PA_PER_BAR;
        let reference = &self.reference;
        let step = &self.step;
        let free = &self.free;

        // Cost: P (upper triangle, column by column) and q, scaled (module docs).
        let (wq, wr, ws) = (prm.weight_q, prm.weight_r, prm.weight_s);
        let su = self.speed_scale;
        let cj = self.cost_scale;
        self.p_vals.clear();
        for l in 0..hc {
            for j in 0..=l {
                // Σ_{i=l+1}^{Hp} s_{i−j} s_{i−l}, over slices (no index checks in the loop).
                let acc = dot(&step[l + 1 - j..=hp - j], &step[1..=hp - l]);
                let mut v = wq * acc + ws * (hc - l) as f64;
                if j == l {
                    v += wr;
                }
                self.p_vals.push(v * su * su / cj);
            }
        }
        // Both slacks: the quadratic ρ (at least MIN_RHO, for a unique solution) and the
        // exact L1 weights on the linear term (module docs, "Soft output bounds").
        let rho = prm.weight_rho.max(MIN_RHO);
        self.p_vals.push(rho / cj);
        self.p_vals.push(rho / cj);
        for j in 0..hc {
            // Σ_{i=j+1}^{Hp} s_{i−j} (f_i − r_i).
            let acc: f64 = step[1..=hp - j]
                .iter()
                .zip(&free[j + 1..=hp])
                .zip(&reference[j..hp])
                .map(|((a, f), r)| a * (f - r))
                .sum();
            self.dense.c[j] = (wq * acc + ws * (hc - j) as f64 * (s.u_prev - s.target)) * su / cj;
        }
        self.dense.c[hc] = 0.5 * prm.weight_band_l1 / cj;
        self.dense.c[hc + 1] = 0.5 * prm.weight_hard / cj;

        // The dense copy of P (both triangles).
        let n = hc + 2;
        let dense = &mut self.dense;
        let mut at = 0;
        for l in 0..hc {
            for j in 0..=l {
                dense.h[j * n + l] = self.p_vals[at];
                dense.h[l * n + j] = self.p_vals[at];
                at += 1;
            }
        }
        dense.h[hc * n + hc] = self.p_vals[at];
        dense.h[(hc + 1) * n + hc + 1] = self.p_vals[at + 1];

        // The pressure rows of A (the rest never changes, see `new`): row i − 1 of each
        // block holds ±s_{i−j} σ_u for the increments j < min(i, H_c).
        let rows = self.rows;
        for i in 1..=hp {
            for j in 0..i.min(hc) {
                let v = step[i - j] * su;
                let column = &mut dense.a[j * rows.total..(j + 1) * rows.total];
                column[rows.hard_upper + i - 1] = v;
                column[rows.soft_upper + i - 1] = v;
                column[rows.soft_lower + i - 1] = -v;
                column[rows.hard_lower + i - 1] = -v;
            }
        }

        // Right-hand sides (speed rows in units of σ_u, pressure rows in bar).
        let b = &mut self.dense.b;
        for j in 0..hc {
            b[rows.rate_up + j] = prm.rate_limit / su;
            b[rows.rate_down + j] = prm.rate_limit / su;
            b[rows.speed_max + j] = (prm.speed_max - s.u_prev) / su;
            b[rows.speed_min + j] = (s.u_prev - prm.speed_min) / su;
        }
        for i in 1..=hp {
            let r = self.reference[i - 1];
            let reach: f64 = (0..i.min(hc)).map(|j| step[i - j].abs() * prm.rate_limit).sum();
            // The first points move by a few tenths of a bar at most whatever the plan
            // (one sample of flow at the rate limit); bounding them would only make the
            // exact penalty chase sensor noise there, so the hard bounds start later.
            let inactive = 2.0 * reach + INACTIVE_MARGIN_BAR;
            let bounded = i >= HARD_BOUND_START;
            b[rows.hard_upper + i - 1] = if bounded { prm.hard_upper * r - free[i] } else { inactive };
            b[rows.soft_upper + i - 1] = prm.band_upper * r - free[i];
            b[rows.soft_lower + i - 1] = free[i] - prm.band_lower * r;
            // The hard lower bound holds at the points whose reference is the level the
            // pressure has entered the band of. Elsewhere the row is inactive:
            // p_i ≥ f_i − (2·reach + 1 bar), where `reach` bounds how far the increments
            // can move p_i at all, so it can never bind.
            let same_level = (r - p_now).abs() <= SAME_LEVEL * p_now;
            b[rows.hard_lower + i - 1] = if bounded && s.in_band && same_level {
                free[i] - prm.hard_lower * r
            } else {
                inactive
            };
        }
        b[rows.slack_sign] = 0.0;
        b[rows.slack_sign + 1] = 0.0;
    }
}

/// The MPC with its QP solver, built once (module docs).
pub struct Mpc {
    /// Tuning and limits.
    params: MpcParams,
    /// Prediction model.
    model: ModelParams,
    /// Sample time, s.
    ts: f64,
    /// The QP's data and scratch.
    data: QpData,
    /// The interior-point solver, updated in place when it is used.
    solver: DefaultSolver<f64>,
    /// The active-set solver's workspace.
    active_set: ActiveSetSolver,
    /// The increments of the last plan, rpm (a fallback's single step, then zeros).
    plan: Vec<f64>,
    /// The last command returned, rpm (stands in for a non-finite `u_prev`).
    last_u: f64,
    /// The last input given to `solve` (diagnostics).
    last_input: Option<MpcInput>,
    /// Slacks `(ε_band, ε_hard)` of the last solution, bar.
    last_slacks: (f64, f64),
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("params", &self.params)
            .field("ts", &self.ts)
            .field("last_u", &self.last_u)
            .finish_non_exhaustive()
    }
}

/// Clarabel's settings for this QP: quiet, presolve off and structural zeros kept (both
/// needed for in-place updates), the given iteration limit, and its own equilibration
/// off because the QP is scaled by fixed factors instead (module docs).
fn settings(max_iterations: u32) -> Result<DefaultSettings<f64>, String> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(max_iterations)
        .equilibrate_enable(false)
        .build()
        .map_err(|e| format!("solver settings: {e}"))
}

/// [`settings`] with tolerances a thousand times tighter than Clarabel's defaults and
/// room for the extra iterations, for the reference solution of cross-checks.
fn reference_settings() -> Result<DefaultSettings<f64>, String> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .equilibrate_enable(false)
        .max_iter(200)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .tol_ktratio(1e-9)
        .build()
        .map_err(|e| format!("solver settings: {e}"))
}

/// Whether a Clarabel result may be used: (almost) solved, and a point that does not
/// break the constraints (module docs, `CLARABEL_VIOLATION_LIMIT`); why not, otherwise.
fn accepted(status: QpStatus, x: &[f64], qp: &DenseQp) -> Result<SolverStatus, String> {
    let ours = match status {
        QpStatus::Solved => SolverStatus::Solved,
        QpStatus::AlmostSolved => SolverStatus::AlmostSolved,
        other => return Err(format!("Clarabel: {other:?}")),
    };
    // A point that says solved but breaks the constraints is not used.
    let violation = qp.max_violation(x);
    if violation > CLARABEL_VIOLATION_LIMIT {
        return Err(format!("Clarabel: {status:?}, but a row is violated by {violation}"));
    }
    Ok(ours)
}

impl Mpc {
    /// Validates the parameters, builds the QP's structure and the solver.
    ///
    /// The solver's equilibration is computed once here, on a representative sample
    /// (mid-stroke, at rest, 50 bar toward 100 bar).
    pub fn new(params: MpcParams, model: ModelParams, ts: f64) -> Result<Self, String> {
        params.validate()?;
        model.validate()?;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(format!("sample time must be finite and > 0, got {ts}"));
        }
        let (hp, hc) = (params.prediction_horizon, params.control_horizon);
        let mut data = QpData::new(hp, hc, params.rate_limit);
        let mid = 0.5 * (params.speed_min + params.speed_max);
        let nominal = Checked {
            x_p: 0.5 * model.stroke,
            v_p: 0.0,
            p_l: 50.0 * PA_PER_BAR,
            disturbance: 0.0,
            acceleration: 0.0,
            u_prev: mid,
            p_ref: 100.0 * PA_PER_BAR,
            in_band: false,
            target: mid,
        };
        data.reference.fill(100.0);
        data.fill(&params, &model, ts, &nominal);
        // Fix the cost scale from this sample: the mean diagonal of the increments' block.
        let diag_mean = (0..hc)
            .map(|l| data.p_vals[l * (l + 1) / 2 + l])
            .sum::<f64>()
            / hc as f64;
        if diag_mean.is_finite() && diag_mean > 0.0 {
            data.cost_scale = diag_mean;
            data.fill(&params, &model, ts, &nominal);
        }
        let p = data.p_matrix();
        let a = data.a_matrix();
        let cones = [SupportedConeT::NonnegativeConeT(data.rows.total)];
        let solver = DefaultSolver::new(
            &p,
            &data.dense.c,
            &a,
            &data.dense.b,
            &cones,
            settings(params.max_iterations)?,
        )
        .map_err(|e| format!("building the QP solver: {e}"))?;
        let n = hc + 2;
        let active_set = ActiveSetSolver::new(n, data.rows.total, ACTIVE_SET_STEPS_PER_VARIABLE * n);
        Ok(Self {
            active_set,
            plan: vec![0.0; hc],
            last_u: mid,
            last_input: None,
            last_slacks: (0.0, 0.0),
            params,
            model,
            ts,
            data,
            solver,
        })
    }

    /// Number of constraint rows of the QP (4 H_c + 4 H_p + 2).
    pub fn constraint_count(&self) -> usize {
        self.data.rows.total
    }

    /// Number of decision variables (H_c increments and two slacks).
    pub fn variable_count(&self) -> usize {
        self.data.hc + 2
    }

    /// The tuning and limits.
    pub fn params(&self) -> &MpcParams {
        &self.params
    }

    /// The speed increments of the last plan, rpm, over the control horizon.
    pub fn plan(&self) -> &[f64] {
        &self.plan
    }

    /// What the MPC carries from one sample to the next: the last command and plan
    /// (Clarabel itself starts every solve afresh), for saved FMU states.
    pub fn memory(&self) -> Vec<f64> {
        std::iter::once(self.last_u).chain(self.plan.iter().copied()).collect()
    }

    /// Restores what [`Mpc::memory`] returned.
    pub fn set_memory(&mut self, m: &[f64]) -> Result<(), String> {
        if m.len() != self.plan.len() + 1 {
            return Err(format!("the MPC memory has {} values where {} are expected", m.len(), self.plan.len() + 1));
        }
        self.last_u = m[0];
        self.plan.copy_from_slice(&m[1..]);
        Ok(())
    }

    /// The input of the last call to [`solve`](Self::solve), for diagnostics.
    pub fn last_input(&self) -> Option<&MpcInput> {
        self.last_input.as_ref()
    }

    /// Clarabel's own status of the last solve (for logging why a fallback happened).
    pub fn qp_status(&self) -> QpStatus {
        self.solver.solution.status
    }

    /// The reference at predicted point `i` (1 … H_p) of the last solve, Pa.
    pub fn reference(&self, i: usize) -> f64 {
        self.data.reference[i - 1] * PA_PER_BAR
    }

    /// The slacks of the last solution, bar: `(ε_band, ε_hard)` (module docs, "Soft
    /// output bounds"); zeros after a fallback.
    pub fn slacks(&self) -> (f64, f64) {
        self.last_slacks
    }

    /// Computes the command for one sample (module docs) with the reference extrapolated
    /// over the horizon from `p_ref` at `reference_rate`. Never NaN, always within the
    /// speed limits and within the rate limit of `u_prev`.
    pub fn solve(&mut self, input: &MpcInput) -> MpcOutput {
        let ts = self.ts;
        for (i, r) in self.data.reference.iter_mut().enumerate() {
            *r = (input.p_ref + input.reference_rate * ts * (i + 1) as f64) / PA_PER_BAR;
        }
        self.solve_prepared(input)
    }

    /// [`solve`](Self::solve) with the reference known over the horizon: `preview[i − 1]`
    /// is the reference at predicted point i (Pa), one sample apart from `p_ref`;
    /// a shorter preview is extended with its last value.
    pub fn solve_previewed(&mut self, input: &MpcInput, preview: &[f64]) -> MpcOutput {
        let last = preview.last().copied().unwrap_or(input.p_ref);
        for (i, r) in self.data.reference.iter_mut().enumerate() {
            *r = preview.get(i).copied().unwrap_or(last) / PA_PER_BAR;
        }
        self.solve_prepared(input)
    }

    /// The solve once the horizon's reference is in place.
    fn solve_prepared(&mut self, input: &MpcInput) -> MpcOutput {
        self.last_input = Some(*input);
        let prm = &self.params;
        let raw_prev = if input.u_prev.is_finite() {
            input.u_prev
        } else {
            self.last_u
        };
        let u_prev = raw_prev.clamp(prm.speed_min, prm.speed_max);
        let finite = [
            input.x_p,
            input.v_p,
            input.p_l,
            input.disturbance,
            input.acceleration,
            input.p_ref,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.data.reference.iter().all(|r| r.is_finite());
        let hold = if finite {
            self.model
                .holding_speed(input.x_p, input.v_p, input.p_ref, input.disturbance)
        } else {
            f64::NAN
        };
        if !hold.is_finite() {
            return self.fallback(u_prev, 0);
        }
        let target = match prm.input_penalty {
            InputPenalty::Deviation => hold,
            InputPenalty::Absolute => 0.0,
        };
        let checked = Checked {
            x_p: input.x_p,
            v_p: input.v_p,
            p_l: input.p_l,
            disturbance: input.disturbance,
            acceleration: input.acceleration,
            u_prev,
            p_ref: input.p_ref,
            in_band: input.in_band,
            target,
        };
        self.data.fill(&self.params, &self.model, self.ts, &checked);
        let active_set = match self.params.qp_solver {
            QpSolver::ActiveSet => Some(self.active_set.solve(&self.data.dense)),
            QpSolver::Clarabel => None,
        };
        // The output bounds are soft and u_prev is inside the speed limits, so Δu = 0 is
        // always feasible: any failure, even a reported infeasibility, is numerical and
        // gets a second opinion from Clarabel.
        let (status, iterations, solved_by) = match active_set {
            Some(Ok(())) => (SolverStatus::Solved, self.active_set.steps() as u32, QpSolver::ActiveSet),
            Some(Err(_)) | None => match self.solve_with_clarabel() {
                Ok((status, iterations)) => (status, iterations, QpSolver::Clarabel),
                Err(iterations) => return self.fallback(u_prev, iterations),
            },
        };
        let z = match solved_by {
            QpSolver::ActiveSet => self.active_set.solution(),
            QpSolver::Clarabel => &self.solver.solution.x[..],
        };
        let hc = self.data.hc;
        if !z.iter().all(|v| v.is_finite()) {
            return self.fallback(u_prev, iterations);
        }
        self.last_slacks = (z[hc], z[hc + 1]);
        let su = self.data.speed_scale;
        for (p, x) in self.plan.iter_mut().zip(&z[..hc]) {
            *p = su * x;
        }
        let (lo, hi) = self.step_limits(u_prev);
        let u = (u_prev + self.plan[0]).clamp(lo, hi);
        self.last_u = u;
        MpcOutput {
            u,
            status,
            iterations,
            solved_by: Some(solved_by),
        }
    }

    /// Hands the current QP to Clarabel and solves it: its status and iterations, or
    /// the iterations when it failed.
    fn solve_with_clarabel(&mut self) -> Result<(SolverStatus, u32), u32> {
        self.data.refresh_csc_a();
        let updated = self.solver.update_P(&self.data.p_vals).is_ok()
            && self.solver.update_A(&self.data.a_vals).is_ok()
            && self.solver.update_q(&self.data.dense.c).is_ok()
            && self.solver.update_b(&self.data.dense.b).is_ok();
        if !updated {
            return Err(0);
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        accepted(sol.status, &sol.x, &self.data.dense).map(|status| (status, sol.iterations)).map_err(|_| sol.iterations)
    }

    /// The last sample's QP in dense form, scaled as the solvers see it (module docs,
    /// "Scaling"): for cross-checks of the two solvers.
    pub fn qp(&self) -> &DenseQp {
        &self.data.dense
    }

    /// The active-set solver's solution of the last sample's QP (scaled; module docs).
    pub fn active_set_solution(&self) -> &[f64] {
        self.active_set.solution()
    }

    /// Solves the last sample's QP with a Clarabel solver built afresh for it, leaving
    /// the MPC as it is: the reference the active-set solver is checked against.
    /// Allocates; for tests and diagnostics only.
    pub fn reference_solution(&self) -> Result<Vec<f64>, String> {
        let cones = [SupportedConeT::NonnegativeConeT(self.data.rows.total)];
        let mut solver = DefaultSolver::new(
            &self.data.p_matrix(),
            &self.data.dense.c,
            &self.data.a_matrix(),
            &self.data.dense.b,
            &cones,
            reference_settings()?,
        )
        .map_err(|e| format!("building the QP solver: {e}"))?;
        solver.solve();
        let sol = &solver.solution;
        accepted(sol.status, &sol.x, &self.data.dense).map(|_| sol.x.clone())
    }

    /// The interval a command may take after `u_prev`: speed limits and rate limit.
    fn step_limits(&self, u_prev: f64) -> (f64, f64) {
        let p = &self.params;
        (
            p.speed_min.max(u_prev - p.rate_limit),
            p.speed_max.min(u_prev + p.rate_limit),
        )
    }

    /// No solution: the previous command is held and the status says so; the
    /// [`Controller`](super::Controller) then takes the command from its PID law, which
    /// it keeps tracking for exactly this (module docs, "Failure").
    fn fallback(&mut self, u_prev: f64, iterations: u32) -> MpcOutput {
        let u = u_prev;
        self.plan.fill(0.0);
        self.last_slacks = (0.0, 0.0);
        self.last_u = u;
        MpcOutput {
            u,
            status: SolverStatus::Fallback,
            iterations,
            solved_by: None,
        }
    }
}
