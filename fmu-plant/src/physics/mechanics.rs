//! The slide contact, the moving mass of the cushion, its friction and end stops.
//!
//! The press slide is a velocity source (`ẋ_s = v_slide`), far heavier than the cushion.
//! It meets the blank holder through a stiff, damped (Kelvin–Voigt) contact that can push
//! but never pull (SPEC §6):
//!
//! ```text
//! F_c = max(0, K δ + c_c δ̇)   for δ = x_s − x_p > 0,   F_c = 0 otherwise
//! ```
//!
//! The force jumps from 0 to c_c δ̇ when the slide meets the blank holder (δ̇ > 0 at
//! δ = 0), and it falls continuously to 0 when the two separate: the clamp at 0 is reached
//! where K δ + c_c δ̇ = 0, before δ itself is back at 0. Both switches are one surface of
//! the continuous function [`contact_indicator`] = min(δ, δ + (c_c/K) δ̇), positive exactly
//! while the contact pushes, on which the integrator locates them.
//!
//! Newton's law for the piston, rods and blank holder (mass m_t, positive downward):
//!
//! ```text
//! m_t v̇_p = F_c − A_p p_L − B_p v_p − F_f(v_p) + m_t g − F_es
//! ```
//!
//! **Friction** is a Stribeck curve whose sign function is smoothed by a tanh, so that the
//! right-hand side stays continuous through v = 0 (a discontinuous sign would chatter
//! under a fixed-step integrator):
//!
//! ```text
//! F_f(v) = [F_k + (F_j − F_k) · exp(−(|v| / v_s)^τ)] · tanh(v / v_ε)
//! ```
//!
//! **End stops** at x_p < 0 (top) and x_p > L (bottom) are a stiff spring with a damper.
//! The damper acts only while the stop is penetrated, and the total stop force is clamped
//! so that it only ever pushes the piston back into the stroke: a damper on a piston that
//! is leaving the stop would otherwise glue it to the stop.
//!
//! ```text
//! x_p > L:  F_es = max(0, K_es (x_p − L) + c_es v_p)
//! x_p < 0:  F_es = min(0, K_es x_p + c_es v_p)
//! ```

use super::params::PlantParams;

/// Contact force the slide (position `x_s`, velocity `v_s`) exerts on the blank holder
/// (piston at `x_p`, `v_p`), N (≥ 0).
pub fn contact_force(p: &PlantParams, x_s: f64, x_p: f64, v_s: f64, v_p: f64) -> f64 {
    let delta = x_s - x_p;
    if delta > 0.0 {
        (p.contact_stiffness * delta + p.contact_damping * (v_s - v_p)).max(0.0)
    } else {
        0.0
    }
}

/// A continuous function of the state that is positive exactly while the contact pushes
/// (F_c > 0), m: min(δ, δ + (c_c/K) δ̇). Its zero crossings are contact made (δ = 0 with
/// δ̇ > 0) and contact lost (K δ + c_c δ̇ = 0 with δ > 0); the integrator locates them on it.
pub fn contact_indicator(p: &PlantParams, x_s: f64, x_p: f64, v_s: f64, v_p: f64) -> f64 {
    let delta = x_s - x_p;
    delta.min(delta + p.contact_damping / p.contact_stiffness * (v_s - v_p))
}

/// Smoothed Stribeck friction force at piston velocity `v`, N (same sign as `v`).
pub fn friction(p: &PlantParams, v: f64) -> f64 {
    let ratio = v.abs() / p.stribeck_velocity;
    // The default exponent is 2; squaring is exact and far cheaper than powf, and this
    // runs four times per RK4 step.
    let shape = if p.stribeck_exponent == 2.0 {
        ratio * ratio
    } else if p.stribeck_exponent == 1.0 {
        ratio
    } else {
        ratio.powf(p.stribeck_exponent)
    };
    let magnitude = p.coulomb_friction + (p.static_friction - p.coulomb_friction) * (-shape).exp();
    magnitude * smooth_sign(v / p.friction_smoothing_velocity)
}

/// tanh(x) through one `exp`, equal to `f64::tanh` within a few ulps.
///
/// Profiling showed libm's tanh (it goes through expm1) as the single largest cost of
/// the right-hand side. `(1 − e)/(1 + e)` with `e = exp(−2|x|)` loses relative precision
/// only for |x| ≪ 1, where the absolute error stays below 2e-16 (1500 N · 2e-16 of
/// friction). Beyond |x| = 19.1 tanh rounds to ±1 in f64, so the exp is skipped; the sign
/// is applied last so that the result is exactly odd.
pub fn smooth_sign(x: f64) -> f64 {
    let a = x.abs();
    if a >= 19.1 {
        return 1.0_f64.copysign(x);
    }
    let e = (-2.0 * a).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// End-stop force on the piston, N: positive pushes it up out of the bottom stop,
/// negative pushes it down out of the top stop, zero inside the stroke.
pub fn end_stop_force(p: &PlantParams, x_p: f64, v_p: f64) -> f64 {
    if x_p > p.stroke {
        (p.end_stop_stiffness * (x_p - p.stroke) + p.end_stop_damping * v_p).max(0.0)
    } else if x_p < 0.0 {
        (p.end_stop_stiffness * x_p + p.end_stop_damping * v_p).min(0.0)
    } else {
        0.0
    }
}

/// Sum of the forces on the moving mass except the contact force, N (positive downward).
///
/// Split out so that the initialization can solve the static balance for F_c.
pub fn passive_force(p: &PlantParams, x_p: f64, v_p: f64, p_load: f64) -> f64 {
    -p.piston_area * p_load - p.viscous_damping * v_p - friction(p, v_p) + p.moving_mass * p.gravity
        - end_stop_force(p, x_p, v_p)
}

/// Piston acceleration v̇_p under the contact force `f_c` (N), m/s².
pub fn piston_acceleration(p: &PlantParams, f_c: f64, x_p: f64, v_p: f64, p_load: f64) -> f64 {
    (f_c + passive_force(p, x_p, v_p, p_load)) / p.moving_mass
}

/// Branch bit of [`mechanics_branches`]: the slide is in contact and pushes (F_c > 0,
/// i.e. [`contact_indicator`] > 0).
pub const CONTACT: u8 = 1;
/// Branch bit: the piston is in the bottom end stop (x_p > L).
pub const BOTTOM_STOP: u8 = 2;
/// Branch bit: the piston is in the top end stop (x_p < 0).
pub const TOP_STOP: u8 = 4;
/// Branch bit: the stop's spring + damper force is clamped to zero (piston leaving fast).
pub const STOP_CLAMPED: u8 = 8;

/// Which branches [`contact_force`] and [`end_stop_force`] take at (x_s, x_p, v_p) with
/// the slide moving at `v_s`: the places where the piston's acceleration is not smooth in
/// the state.
pub fn mechanics_branches(p: &PlantParams, x_s: f64, x_p: f64, v_s: f64, v_p: f64) -> u8 {
    let contact = contact_indicator(p, x_s, x_p, v_s, v_p) > 0.0;
    let (bottom, top) = (x_p > p.stroke, x_p < 0.0);
    let clamped = if bottom {
        p.end_stop_stiffness * (x_p - p.stroke) + p.end_stop_damping * v_p < 0.0
    } else if top {
        p.end_stop_stiffness * x_p + p.end_stop_damping * v_p > 0.0
    } else {
        false
    };
    (u8::from(contact) * CONTACT)
        | (u8::from(bottom) * BOTTOM_STOP)
        | (u8::from(top) * TOP_STOP)
        | (u8::from(clamped) * STOP_CLAMPED)
}
