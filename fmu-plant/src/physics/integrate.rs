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

use std::f64::consts::TAU;

use super::hydraulics::wrap;
use super::params::PlantParams;
use super::plant::derivatives;
use super::state::{Drive, PlantState};

/// Remainders of a communication step shorter than this fraction of the solver step are
/// merged into the preceding sub-step (they arise from rounding, e.g. 1 ms / 20 µs).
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
            SlideProfile::Sine { amplitude, frequency } => amplitude * (TAU * frequency * t).sin(),
        }
    }
}

/// `s + h·k`, field by field.
fn axpy(s: &PlantState, h: f64, k: &PlantState) -> PlantState {
    PlantState {
        slide_position: s.slide_position + h * k.slide_position,
        piston_position: s.piston_position + h * k.piston_position,
        piston_velocity: s.piston_velocity + h * k.piston_velocity,
        high_pressure: s.high_pressure + h * k.high_pressure,
        shaft_speed: s.shaft_speed + h * k.shaft_speed,
        q_current: s.q_current + h * k.q_current,
        shaft_angle: s.shaft_angle + h * k.shaft_angle,
        speed_integral: s.speed_integral + h * k.speed_integral,
        current_integral: s.current_integral + h * k.current_integral,
    }
}

/// The RK4 slope average (k_1 + 2k_2 + 2k_3 + k_4) / 6.
fn rk4_slope(k1: &PlantState, k2: &PlantState, k3: &PlantState, k4: &PlantState) -> PlantState {
    let avg = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * (b + c) + d) / 6.0;
    PlantState {
        slide_position: avg(k1.slide_position, k2.slide_position, k3.slide_position, k4.slide_position),
        piston_position: avg(k1.piston_position, k2.piston_position, k3.piston_position, k4.piston_position),
        piston_velocity: avg(k1.piston_velocity, k2.piston_velocity, k3.piston_velocity, k4.piston_velocity),
        high_pressure: avg(k1.high_pressure, k2.high_pressure, k3.high_pressure, k4.high_pressure),
        shaft_speed: avg(k1.shaft_speed, k2.shaft_speed, k3.shaft_speed, k4.shaft_speed),
        q_current: avg(k1.q_current, k2.q_current, k3.q_current, k4.q_current),
        shaft_angle: avg(k1.shaft_angle, k2.shaft_angle, k3.shaft_angle, k4.shaft_angle),
        speed_integral: avg(k1.speed_integral, k2.speed_integral, k3.speed_integral, k4.speed_integral),
        current_integral: avg(
            k1.current_integral,
            k2.current_integral,
            k3.current_integral,
            k4.current_integral,
        ),
    }
}

/// One RK4 step with the slide velocity given at the step's start, middle and end.
fn rk4_step_staged(
    p: &PlantParams,
    s: &PlantState,
    omega_ref: f64,
    slide_velocity: [f64; 3],
    h: f64,
) -> PlantState {
    let drive = |v: f64| Drive { shaft_speed_ref: omega_ref, slide_velocity: v };
    let k1 = derivatives(p, s, &drive(slide_velocity[0]));
    let k2 = derivatives(p, &axpy(s, 0.5 * h, &k1), &drive(slide_velocity[1]));
    let k3 = derivatives(p, &axpy(s, 0.5 * h, &k2), &drive(slide_velocity[1]));
    let k4 = derivatives(p, &axpy(s, h, &k3), &drive(slide_velocity[2]));
    let mut next = axpy(s, h, &rk4_slope(&k1, &k2, &k3, &k4));
    next.shaft_angle = wrap(next.shaft_angle, TAU);
    next
}

/// One RK4 step of size `h` (s) under inputs held constant; the shaft angle is wrapped
/// into [0, 2π) afterwards.
pub fn rk4_step(p: &PlantParams, s: &PlantState, d: &Drive, h: f64) -> PlantState {
    let v = d.slide_velocity;
    rk4_step_staged(p, s, d.shaft_speed_ref, [v, v, v], h)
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
    let step = if solver_step.is_finite() && solver_step > 0.0 { solver_step.min(h) } else { h };
    // Number of sub-steps: the ceiling of h/step, but a fractional part below
    // MERGE_FRACTION is rounding noise and does not earn a sub-step of its own.
    let count = (h / step - MERGE_FRACTION).ceil().max(1.0);
    let count = count as u64;
    for k in 0..count {
        // Sub-step start from the index, not by accumulation, so rounding does not drift.
        let t = k as f64 * step;
        let dt = if k + 1 == count { h - t } else { step };
        let ts = t0 + t;
        let v = [slide_velocity(ts), slide_velocity(ts + 0.5 * dt), slide_velocity(ts + dt)];
        *s = rk4_step_staged(p, s, omega_ref, v, dt);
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
