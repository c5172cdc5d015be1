//! Incremental constrained model predictive control of the cushion pressure (SPEC §3,
//! the paper's eqs. 27–41), solved as a quadratic program by a dense active-set solver,
//! with Clarabel as its fallback and reference.
//!
//! **Prediction.** The state `ξ = [x_p, v_p, p_L, u_{−1}]` extends the model's state by
//! the previous command; the decision vector is `z = [Δu_0 … Δu_{Hc−1}, ε_b, ε_h]`, the
//! speed increments over the control horizon and two slacks (see "Soft output bounds"):
//! [`QP_VARIABLES`] = 7 variables at the default H_c = 5. The speed over the horizon is
//! `u_i = u_{−1} + Σ_{j≤min(i,Hc−1)} Δu_j` (held after H_c). With the model discretized
//! exactly at the current chamber volume ([`discretize`](super::discretize), compliance
//! factor included) and the disturbance estimate `d̂` held, the predicted pressures are
//! affine in the increments:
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
//! with `r_i` the reference at predicted point i (previewed or extrapolated, see below),
//! in this order ([`row_count`]: 4 H_c + 4 H_p + 2, [`QP_ROWS`] = 142 rows at the
//! default horizons):
//!
//! | rows | constraint |
//! |---|---|
//! | H_c, H_c | `−Δu_max ≤ Δu_j ≤ Δu_max` (hard) |
//! | H_c, H_c | `u_min ≤ u_j ≤ u_max` (hard) |
//! | H_p | `p_i ≤ c_hard⁺ r_i + ε_h` for i ≥ 3 ([`HARD_BOUND_START`]), else inactive (softened exactly) |
//! | H_p, H_p | `c_band⁻ r_i − ε_b ≤ p_i ≤ c_band⁺ r_i + ε_b` (soft band) |
//! | H_p | `p_i ≥ c_hard⁻ r_i − ε_h` for i ≥ 3 where `in_band` and r_i is the current level, else inactive (softened exactly) |
//! | 2 | `ε_b ≥ 0`, `ε_h ≥ 0` |
//!
//! **Soft output bounds.** A hard bound on a noisy pressure that the computation delay
//! and the rate limit leave nearly uncontrollable for the first few points makes the QP
//! infeasible exactly when control matters most. So every output bound is soft, and
//! only the input and rate bounds are hard; with `u_{−1}` inside the speed limits,
//! `Δu = 0` is always feasible and the QP always has a solution. There is one slack for
//! the band and one shared by both hard bounds, each priced `λ ε + ρ ε²` in the cost.
//! For the hard bounds this is an exact
//! penalty: if `λ_h` exceeds the sum of the multipliers the hard-constrained QP would
//! have, its solution is the penalized QP's solution with `ε_h = 0` whenever it exists.
//! Those multipliers are marginal costs per bar of relaxation, bounded by the tracking
//! term (`Σ 2Q|p_i − r_i|` ≤ 2·400·30·30 bar ≈ 7e5) and the increment term (a bar at
//! p_1 is ≈ 850 rpm of Δu_0, `2 R Δu_max · 850` ≈ 2e5 R), so `λ_h = 1e7` per bar
//! ([`DEFAULT_HARD_L1`]) is exact for every weight in the tuner's ranges (the test
//! `mpc_honours_limits_and_holds_the_hard_bound_exactly_where_it_can` checks it). When
//! a hard bound cannot be met, the solution keeps the worst violation as small as the
//! limits allow, which is what the bound is for (a release at the rate limit). The band
//! gets a moderate `λ_b` (100 per bar, [`DEFAULT_BAND_L1`]) with the quadratic ρ: it is
//! a preference, not a limit. The ε ≥ 0 rows are needed with an L1 price (a negative ε
//! would earn the linear term); unlike a zero-priced slack they are not degenerate,
//! since at ε = 0 their multiplier is λ > 0.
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
//! active-set solver of [`qp`](super::qp): with 7 variables and at most a few active
//! rows it solves an E1 sample in a few steps, where Clarabel's interior-point
//! iterations each pay for all 142 rows (a controller sample takes ≈ 3 µs with the
//! active-set solver and ≈ 300 µs with Clarabel alone, `results/performance.md`). It
//! starts every sample from the unconstrained minimum, so it carries nothing between
//! samples. When it fails (step limit, rounding; with soft output bounds an
//! infeasibility can only be rounding) Clarabel solves the same QP.
//! [`QpSolver::Clarabel`] uses Clarabel alone. The tests check the two against each
//! other on every sample of E1 and E2.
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
//!
//! **Code.** This file holds the [`Mpc`] and one sample's orchestration (the QP built,
//! the active-set solver first, Clarabel when it fails, the fallback); `params` the
//! tuning, its defaults and validation; `condensed` the prediction and the cost of one
//! sample; `rows` the constraint rows, their order and the one walk that writes A into
//! both the dense copy and Clarabel's CSC matrix; `clarabel` the Clarabel path.

mod clarabel;
mod condensed;
mod params;
mod rows;
#[cfg(test)]
mod tests;

pub use self::clarabel::ClarabelError;
pub use params::{
    DEFAULT_BAND_L1, DEFAULT_CONTROL_HORIZON, DEFAULT_HARD_L1, DEFAULT_PREDICTION_HORIZON, InputPenalty, MpcParams,
    ParamError, QpSolver,
};
pub use rows::{HARD_BOUND_START, QP_ROWS, QP_VARIABLES, SAME_LEVEL, SLACKS, row_count, variable_count};

use std::fmt;

use ::clarabel::solver::SolverStatus as QpStatus;

use self::clarabel::Clarabel;
use self::condensed::{Checked, QpData};
use super::model::{ModelParams, PA_PER_BAR};
use super::qp::{ActiveSetSolver, DenseQp};
use crate::codes::solver_status;

/// Add and drop steps the active-set solver may take per variable before it gives up
/// and Clarabel takes over; a solve takes about one step per active row.
const ACTIVE_SET_STEPS_PER_VARIABLE: usize = 20;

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

/// Why an [`Mpc`] could not be built or restored.
#[derive(Clone, Debug, PartialEq)]
pub enum MpcError {
    /// The MPC's parameters were refused.
    Params(ParamError),
    /// The prediction model's parameters were refused (the model's message).
    Model(String),
    /// The sample time is not finite and positive.
    SampleTime(f64),
    /// Clarabel could not be set up.
    Solver(ClarabelError),
    /// A saved memory ([`Mpc::memory`]) of the wrong length.
    MemoryLength { got: usize, expected: usize },
}

impl fmt::Display for MpcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Params(e) => e.fmt(f),
            Self::Model(e) => f.write_str(e),
            Self::SampleTime(ts) => write!(f, "sample time must be finite and > 0, got {ts}"),
            Self::Solver(e) => e.fmt(f),
            Self::MemoryLength { got, expected } => {
                write!(f, "the MPC memory has {got} values where {expected} are expected")
            }
        }
    }
}

impl std::error::Error for MpcError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Params(e) => Some(e),
            Self::Solver(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ParamError> for MpcError {
    fn from(e: ParamError) -> Self {
        Self::Params(e)
    }
}

impl From<ClarabelError> for MpcError {
    fn from(e: ClarabelError) -> Self {
        Self::Solver(e)
    }
}

/// For callers whose errors are messages (the controller, the FMI layer).
impl From<MpcError> for String {
    fn from(e: MpcError) -> Self {
        e.to_string()
    }
}

/// The MPC with its QP solvers, built once (module docs).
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
    clarabel: Clarabel,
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

impl Mpc {
    /// Validates the parameters, builds the QP's structure and the solvers.
    ///
    /// The QP's cost scale is fixed here, on a representative sample (mid-stroke, at
    /// rest, 50 bar toward 100 bar).
    pub fn new(params: MpcParams, model: ModelParams, ts: f64) -> Result<Self, MpcError> {
        params.validate()?;
        model.validate().map_err(MpcError::Model)?;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(MpcError::SampleTime(ts));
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
        let diag_mean = (0..hc).map(|l| data.p_vals[l * (l + 1) / 2 + l]).sum::<f64>() / hc as f64;
        if diag_mean.is_finite() && diag_mean > 0.0 {
            data.cost_scale = diag_mean;
            data.fill(&params, &model, ts, &nominal);
        }
        let clarabel = Clarabel::new(&data, params.max_iterations)?;
        let n = data.rows.variables();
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
            clarabel,
        })
    }

    /// Number of constraint rows of the QP, [`row_count`] (4 H_c + 4 H_p + 2).
    pub fn constraint_count(&self) -> usize {
        self.data.rows.total
    }

    /// Number of decision variables, [`variable_count`] (H_c increments and two slacks).
    pub fn variable_count(&self) -> usize {
        self.data.rows.variables()
    }

    /// Sets the lowest speed u_min (rpm, below `speed_max`): the stroke sequencer's
    /// draw keeps SPEC §3's range while its other phases run the pump backwards. The QP
    /// reads the limit at every solve, so nothing else changes.
    pub fn set_speed_min(&mut self, speed_min: f64) {
        if speed_min.is_finite() && speed_min < self.params.speed_max {
            self.params.speed_min = speed_min;
        }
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
    pub fn set_memory(&mut self, m: &[f64]) -> Result<(), MpcError> {
        let expected = self.plan.len() + 1;
        if m.len() != expected {
            return Err(MpcError::MemoryLength { got: m.len(), expected });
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
        self.clarabel.status()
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

    /// The solve once the horizon's reference is in place: the QP built, the active-set
    /// solver first, Clarabel when it fails, the fallback when both do.
    fn solve_prepared(&mut self, input: &MpcInput) -> MpcOutput {
        self.last_input = Some(*input);
        let prm = &self.params;
        let raw_prev = if input.u_prev.is_finite() { input.u_prev } else { self.last_u };
        let u_prev = raw_prev.clamp(prm.speed_min, prm.speed_max);
        let finite = [input.x_p, input.v_p, input.p_l, input.disturbance, input.acceleration, input.p_ref]
            .iter()
            .all(|v| v.is_finite())
            && self.data.reference.iter().all(|r| r.is_finite());
        let hold = if finite {
            self.model.holding_speed(input.x_p, input.v_p, input.p_ref, input.disturbance)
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
            Some(Err(_)) | None => match self.clarabel.solve(&self.data) {
                Ok((status, iterations)) => (status, iterations, QpSolver::Clarabel),
                Err(iterations) => return self.fallback(u_prev, iterations),
            },
        };
        let z = match solved_by {
            QpSolver::ActiveSet => self.active_set.solution(),
            QpSolver::Clarabel => self.clarabel.solution(),
        };
        let hc = self.data.hc();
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
        MpcOutput { u, status, iterations, solved_by: Some(solved_by) }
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
    /// the MPC as it is: the reference the active-set solver is checked against. Its
    /// CSC matrices come from the same walk as the dense copy (module docs, "Code").
    /// Allocates; for tests and diagnostics only.
    pub fn reference_solution(&self) -> Result<Vec<f64>, ClarabelError> {
        self::clarabel::reference_solution(&self.data)
    }

    /// The interval a command may take after `u_prev`: speed limits and rate limit.
    fn step_limits(&self, u_prev: f64) -> (f64, f64) {
        let p = &self.params;
        super::controller::rate_window(p.speed_min, p.speed_max, u_prev, p.rate_limit)
    }

    /// No solution: the previous command is held and the status says so; the
    /// [`Controller`](super::Controller) then takes the command from its PID law, which
    /// it keeps tracking for exactly this (module docs, "Failure").
    fn fallback(&mut self, u_prev: f64, iterations: u32) -> MpcOutput {
        let u = u_prev;
        self.plan.fill(0.0);
        self.last_slacks = (0.0, 0.0);
        self.last_u = u;
        MpcOutput { u, status: SolverStatus::Fallback, iterations, solved_by: None }
    }
}
