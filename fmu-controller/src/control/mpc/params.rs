//! The MPC's tuning and limits ([`MpcParams`]), their defaults and their validation, and
//! the two choices they carry ([`InputPenalty`], [`QpSolver`]).

use std::fmt;

use crate::codes::qp_solver;

/// Default prediction horizon H_p, samples (SPEC §3).
pub const DEFAULT_PREDICTION_HORIZON: usize = 30;

/// Default control horizon H_c, samples (SPEC §3).
pub const DEFAULT_CONTROL_HORIZON: usize = 5;

/// Default L1 weight of the band slack, per bar (module docs, "Soft output bounds").
pub const DEFAULT_BAND_L1: f64 = 100.0;

/// Default L1 weight of the hard-bound slack, per bar (module docs, "Soft output bounds").
pub const DEFAULT_HARD_L1: f64 = 1e7;

/// Longest prediction horizon accepted, samples.
const MAX_PREDICTION_HORIZON: usize = 10_000;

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
            prediction_horizon: DEFAULT_PREDICTION_HORIZON,
            control_horizon: DEFAULT_CONTROL_HORIZON,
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

/// Why [`MpcParams::validate`] refused a parameter set; the message names the field and
/// its value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    /// A horizon is zero.
    ZeroHorizon { prediction: usize, control: usize },
    /// The control horizon is longer than the prediction horizon.
    ControlHorizonTooLong { prediction: usize, control: usize },
    /// The prediction horizon is longer than the longest accepted.
    PredictionHorizonTooLong(usize),
    /// A weight (named by its field) is negative or not finite.
    Weight { name: &'static str, value: f64 },
    /// The speed limits are not finite or not ordered.
    SpeedLimits { min: f64, max: f64 },
    /// The rate limit is not finite and positive.
    RateLimit(f64),
    /// The pressure bounds `[hard_lower, band_lower, band_upper, hard_upper]` are not
    /// finite, nonnegative and ordered.
    PressureBounds([f64; 4]),
    /// The interior-point iteration limit is zero.
    ZeroIterations,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ZeroHorizon { prediction, control } => write!(
                f,
                "horizons must be >= 1, got prediction_horizon = {prediction}, control_horizon = {control}"
            ),
            Self::ControlHorizonTooLong { prediction, control } => {
                write!(f, "control_horizon ({control}) must not exceed prediction_horizon ({prediction})")
            }
            Self::PredictionHorizonTooLong(hp) => {
                write!(f, "prediction_horizon must be <= {MAX_PREDICTION_HORIZON}, got {hp}")
            }
            Self::Weight { name, value } => write!(f, "{name} must be finite and >= 0, got {value}"),
            Self::SpeedLimits { min, max } => {
                write!(f, "speed limits must be finite with speed_min < speed_max, got [{min}, {max}]")
            }
            Self::RateLimit(r) => write!(f, "rate_limit must be finite and > 0, got {r}"),
            Self::PressureBounds(bounds) => write!(
                f,
                "pressure bounds must be finite, >= 0 and ordered \
                 hard_lower <= band_lower < band_upper <= hard_upper, got {bounds:?}"
            ),
            Self::ZeroIterations => write!(f, "max_iterations must be >= 1, got 0"),
        }
    }
}

impl std::error::Error for ParamError {}

impl From<ParamError> for String {
    fn from(e: ParamError) -> Self {
        e.to_string()
    }
}

impl MpcParams {
    /// Checks horizons, limits, bound ordering and weights; the error names the value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let (prediction, control) = (self.prediction_horizon, self.control_horizon);
        if control == 0 || prediction == 0 {
            return Err(ParamError::ZeroHorizon { prediction, control });
        }
        if control > prediction {
            return Err(ParamError::ControlHorizonTooLong { prediction, control });
        }
        if prediction > MAX_PREDICTION_HORIZON {
            return Err(ParamError::PredictionHorizonTooLong(prediction));
        }
        for (name, value) in [
            ("weight_q", self.weight_q),
            ("weight_r", self.weight_r),
            ("weight_s", self.weight_s),
            ("weight_rho", self.weight_rho),
            ("weight_band_l1", self.weight_band_l1),
            ("weight_hard", self.weight_hard),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError::Weight { name, value });
            }
        }
        let (min, max) = (self.speed_min, self.speed_max);
        if !(min.is_finite() && max.is_finite() && min < max) {
            return Err(ParamError::SpeedLimits { min, max });
        }
        let r = self.rate_limit;
        if !(r.is_finite() && r > 0.0) {
            return Err(ParamError::RateLimit(r));
        }
        let bounds = [self.hard_lower, self.band_lower, self.band_upper, self.hard_upper];
        let ordered = bounds.iter().all(|b| b.is_finite() && *b >= 0.0)
            && bounds.windows(2).all(|w| w[0] <= w[1])
            && self.band_lower < self.band_upper;
        if !ordered {
            return Err(ParamError::PressureBounds(bounds));
        }
        if self.max_iterations == 0 {
            return Err(ParamError::ZeroIterations);
        }
        Ok(())
    }

    /// The speed limits as `(u_min, u_max, Δu_max)`, rpm, rpm, rpm per sample.
    pub fn limits(&self) -> (f64, f64, f64) {
        (self.speed_min, self.speed_max, self.rate_limit)
    }
}
