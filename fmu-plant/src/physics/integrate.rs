//! Fixed-step classical Runge–Kutta (RK4) integration, and the built-in slide motions.
//!
//! For `ẏ = f(t, y)` one step of size h is
//!
//! ```text
//! k_1 = f(t, y)
//! k_2 = f(t + h/2, y + h/2 · k_1)
//! k_3 = f(t + h/2, y + h/2 · k_2)
//! k_4 = f(t + h,   y + h · k_3)
//! y(t + h) ≈ y + h/6 · (k_1 + 2k_2 + 2k_3 + k_4)
//! ```
//!
//! The only explicit time dependence of the plant is the slide velocity, so a step needs
//! it at three instants (start, middle, end). A communication interval H is covered by
//! sub-steps of the solver step h; the last one is shortened to land exactly on t_0 + H,
//! except that a remainder below a millionth of h is merged into the previous sub-step
//! rather than taken as a vanishing step of pure rounding noise.
//!
//! The default step is [`DEFAULT_SOLVER_STEP`] (100 µs; why it suffices is in its docs).
//! The parameter-only constants of the right-hand side are prepared once per call
//! ([`Rhs`]), and the slide velocity at a sub-step boundary serves both sub-steps.

use std::f64::consts::TAU;

use super::hydraulics::wrap;
use super::params::PlantParams;
use super::plant::Rhs;
use super::state::{Drive, PlantState};

/// Default RK4 step, s (the FMU's `solver_step` start value).
///
/// SPEC §2 starts from 20 µs. 100 µs is five times cheaper and well inside RK4's
/// stability region for the fastest mode, the current loop (h·(ω_c + R_s/L_q) ≈ 0.64
/// against a limit of 2.78), and for the end stop (h·√(K_es/m_t) ≈ 0.18 against 2.83).
/// The trajectories stay within 0.05 bar and 1 µm of an RK4 reference at 5 µs
/// (`tests/accuracy.rs`); what error there is comes from the drive's saturations and
/// conditional integration, which make the right-hand side non-smooth, not from the
/// 450 Hz ripple.
pub const DEFAULT_SOLVER_STEP: f64 = 1e-4;

/// Remainders of a communication step shorter than this fraction of the solver step are
/// merged into the preceding sub-step (they arise from rounding, e.g. 1 ms / 100 µs).
const MERGE_FRACTION: f64 = 1e-6;

/// The press slide's motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlideProfile {
    /// The velocity comes from the `slide_velocity` input.
    External,
    /// Constant velocity `speed`, m/s.
    Constant {
        /// Slide velocity, m/s (positive downward).
        speed: f64,
    },
    /// `amplitude · sin(2π · frequency · t)`.
    Sine {
        /// Velocity amplitude, m/s.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
    },
}

impl SlideProfile {
    /// Slide velocity at time `t` (s), m/s; `external` is used by [`SlideProfile::External`].
    pub fn velocity(&self, t: f64, external: f64) -> f64 {
        match *self {
            SlideProfile::External => external,
            SlideProfile::Constant { speed } => speed,
            SlideProfile::Sine {
                amplitude,
                frequency,
            } => amplitude * (TAU * frequency * t).sin(),
        }
    }
}

/// Number of continuous states.
const STATES: usize = 9;

/// The state as a flat vector, so that the RK4 arithmetic is one loop.
fn to_array(s: &PlantState) -> [f64; STATES] {
    [
        s.slide_position,
        s.piston_position,
        s.piston_velocity,
        s.high_pressure,
        s.shaft_speed,
        s.q_current,
        s.shaft_angle,
        s.speed_integral,
        s.current_integral,
    ]
}

/// Inverse of [`to_array`].
fn from_array(a: [f64; STATES]) -> PlantState {
    let [
        slide_position,
        piston_position,
        piston_velocity,
        high_pressure,
        shaft_speed,
        q_current,
        shaft_angle,
        speed_integral,
        current_integral,
    ] = a;
    PlantState {
        slide_position,
        piston_position,
        piston_velocity,
        high_pressure,
        shaft_speed,
        q_current,
        shaft_angle,
        speed_integral,
        current_integral,
    }
}

/// `s + w k`, field by field.
fn add_scaled(s: &[f64; STATES], w: f64, k: &[f64; STATES]) -> PlantState {
    from_array(std::array::from_fn(|i| s[i] + w * k[i]))
}

/// One RK4 step with the slide velocity given at the step's start, middle and end.
fn rk4_step_staged(
    rhs: &Rhs,
    s: &PlantState,
    omega_ref: f64,
    slide_velocity: [f64; 3],
    h: f64,
) -> PlantState {
    let drive = |v: f64| Drive {
        shaft_speed_ref: omega_ref,
        slide_velocity: v,
    };
    let y = to_array(s);
    let k1 = to_array(&rhs.eval(s, &drive(slide_velocity[0])));
    let k2 = to_array(&rhs.eval(&add_scaled(&y, 0.5 * h, &k1), &drive(slide_velocity[1])));
    let k3 = to_array(&rhs.eval(&add_scaled(&y, 0.5 * h, &k2), &drive(slide_velocity[1])));
    let k4 = to_array(&rhs.eval(&add_scaled(&y, h, &k3), &drive(slide_velocity[2])));
    let (sixth, third) = (h / 6.0, h / 3.0);
    let mut next = from_array(std::array::from_fn(|i| {
        y[i] + sixth * k1[i] + third * k2[i] + third * k3[i] + sixth * k4[i]
    }));
    next.shaft_angle = wrap(next.shaft_angle, TAU);
    next
}

/// One RK4 step of size `h` (s) under inputs held constant; the shaft angle is wrapped
/// into [0, 2π) afterwards.
pub fn rk4_step(p: &PlantParams, s: &PlantState, d: &Drive, h: f64) -> PlantState {
    let v = d.slide_velocity;
    rk4_step_staged(&Rhs::new(p), s, d.shaft_speed_ref, [v, v, v], h)
}

/// The common stepping loop: integrates from `t0` over `h` with sub-steps of at most
/// `solver_step` (see the module docs), the slide velocity given as a function of time.
///
/// A non-positive or non-finite `h` does nothing; a non-positive or non-finite
/// `solver_step` takes the whole interval as one step (the caller validates it).
fn integrate_with<V: Fn(f64) -> f64>(
    p: &PlantParams,
    s: &mut PlantState,
    omega_ref: f64,
    slide_velocity: V,
    t0: f64,
    h: f64,
    solver_step: f64,
) {
    if !(h.is_finite() && h > 0.0) {
        return;
    }
    let step = if solver_step.is_finite() && solver_step > 0.0 {
        solver_step.min(h)
    } else {
        h
    };
    // Number of sub-steps: the ceiling of h/step, but a fractional part below
    // MERGE_FRACTION is rounding noise and does not earn a sub-step of its own.
    let count = (h / step - MERGE_FRACTION).ceil().max(1.0);
    let count = count as u64;
    let rhs = Rhs::new(p);
    // Sub-step boundaries from the index, not by accumulation, so rounding does not
    // drift; the velocity at a boundary serves both steps that share it.
    let mut v_start = slide_velocity(t0);
    for k in 0..count {
        let t = k as f64 * step;
        let dt = if k + 1 == count { h - t } else { step };
        let ts = t0 + t;
        let v_end = slide_velocity(if k + 1 == count {
            t0 + h
        } else {
            t0 + (k + 1) as f64 * step
        });
        let v = [v_start, slide_velocity(ts + 0.5 * dt), v_end];
        *s = rk4_step_staged(&rhs, s, omega_ref, v, dt);
        v_start = v_end;
    }
}

/// Integrates the plant over `h` (s) under inputs held constant, with fixed RK4 sub-steps
/// of `solver_step` (s), the last one shortened.
pub fn integrate(p: &PlantParams, s: &mut PlantState, d: &Drive, h: f64, solver_step: f64) {
    let v = d.slide_velocity;
    integrate_with(p, s, d.shaft_speed_ref, |_| v, 0.0, h, solver_step);
}

/// Like [`integrate`], from time `t0` (s), with the slide velocity taken from `profile`
/// at every RK4 stage time (`external_velocity` held for [`SlideProfile::External`]).
#[allow(clippy::too_many_arguments)]
pub fn integrate_profile(
    p: &PlantParams,
    s: &mut PlantState,
    omega_ref: f64,
    profile: &SlideProfile,
    external_velocity: f64,
    t0: f64,
    h: f64,
    solver_step: f64,
) {
    let v = |t: f64| profile.velocity(t, external_velocity);
    integrate_with(p, s, omega_ref, v, t0, h, solver_step);
}
