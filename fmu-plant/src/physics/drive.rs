//! The servo motor, its cascaded PI drive, and the pump shaft.
//!
//! **Shaft.** Motor and pump share one rigid shaft of inertia J. Pressure on the pump
//! pistons drives the shaft in the releasing direction with the torque `(D_p/2π) p_L`,
//! so holding pressure with a pushed cushion means braking (negative motor torque):
//!
//! ```text
//! J ω̇ = K_t i_q + (D_p / 2π) p_L − D ω,      θ̇ = ω
//! ```
//!
//! **Motor.** A surface permanent-magnet synchronous machine under field-oriented control
//! with i_d = 0, so only the q-axis circuit matters:
//!
//! ```text
//! L_q di_q/dt = U_q − R_s i_q − p_n ω ψ_f,    K_t = 1.5 p_n ψ_f
//! ```
//!
//! **Drive.** Two cascaded PI loops, each saturated:
//!
//! ```text
//! i_q,ref = sat_{±i_max}( k_pω e_ω + I_ω ),  e_ω = ω_ref − ω,    İ_ω = k_iω e_ω
//! U_q     = sat_{±U_max}( k_pi e_i + I_i ),  e_i = i_q,ref − i_q, İ_i = k_ii e_i
//! ```
//!
//! (gains in [`PlantParams::drive_gains`]). Anti-windup is conditional integration: an
//! integrator stops while its loop's output is saturated *and* the error would drive it
//! further into the saturation; it resumes as soon as the error reverses or the output
//! leaves the limit. This keeps the integrator at the value it had when the limit was
//! reached, so a large step does not leave a huge integral to unwind afterwards.

use super::params::{DriveGains, PlantParams};
use super::state::PlantState;

/// The drive's commands and its integrators' rates at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveSignals {
    /// Saturated q-current reference i_q,ref, A.
    pub current_ref: f64,
    /// Saturated q-axis voltage U_q, V.
    pub voltage: f64,
    /// Rate of the speed integrator İ_ω, A/s.
    pub speed_integral_rate: f64,
    /// Rate of the current integrator İ_i, V/s.
    pub current_integral_rate: f64,
    /// The branches the two PI laws took: the speed loop's [`PI_HIGH`] | [`PI_LOW`] |
    /// [`PI_FROZEN`] bits, and the current loop's shifted left by [`CURRENT_LOOP_SHIFT`].
    pub branches: u8,
}

/// Branch bit of a PI law: the output is clamped at +limit.
pub const PI_HIGH: u8 = 1;
/// Branch bit of a PI law: the output is clamped at −limit.
pub const PI_LOW: u8 = 2;
/// Branch bit of a PI law: the integrator is frozen (anti-windup).
pub const PI_FROZEN: u8 = 4;
/// The current loop's bits in [`DriveSignals::branches`] sit this far left of the speed loop's.
pub const CURRENT_LOOP_SHIFT: u32 = 3;

/// One saturated PI law with conditional integration.
///
/// Returns the saturated output, the integrator's rate (zero while frozen) and the
/// branch taken ([`PI_HIGH`], [`PI_LOW`], [`PI_FROZEN`]): the integrator uses the same
/// bits, so the step control's notion of a mode change cannot drift from the law.
fn saturated_pi(kp: f64, ki: f64, integral: f64, error: f64, limit: f64) -> (f64, f64, u8) {
    let unsaturated = kp * error + integral;
    let high = unsaturated > limit;
    let low = unsaturated < -limit;
    let frozen = (high && error > 0.0) || (low && error < 0.0);
    let rate = if frozen { 0.0 } else { ki * error };
    let branch =
        (u8::from(high) * PI_HIGH) | (u8::from(low) * PI_LOW) | (u8::from(frozen) * PI_FROZEN);
    (unsaturated.clamp(-limit, limit), rate, branch)
}

/// Evaluates both drive loops for state `s` and speed command `omega_ref` (rad/s).
pub fn drive_signals(p: &PlantParams, s: &PlantState, omega_ref: f64) -> DriveSignals {
    drive_signals_with(p, &p.drive_gains(), s, omega_ref)
}

/// [`drive_signals`] with the gains `g` (= `p.drive_gains()`) computed once by the caller:
/// the right-hand side would otherwise redo their divisions at every evaluation.
pub fn drive_signals_with(
    p: &PlantParams,
    g: &DriveGains,
    s: &PlantState,
    omega_ref: f64,
) -> DriveSignals {
    let (current_ref, speed_integral_rate, speed_branch) = saturated_pi(
        g.speed_kp,
        g.speed_ki,
        s.speed_integral,
        omega_ref - s.shaft_speed,
        p.current_limit,
    );
    let (voltage, current_integral_rate, current_branch) = saturated_pi(
        g.current_kp,
        g.current_ki,
        s.current_integral,
        current_ref - s.q_current,
        p.voltage_limit,
    );
    DriveSignals {
        current_ref,
        voltage,
        speed_integral_rate,
        current_integral_rate,
        branches: speed_branch | (current_branch << CURRENT_LOOP_SHIFT),
    }
}

/// Back-EMF of the motor at shaft speed `omega`, V.
pub fn back_emf(p: &PlantParams, omega: f64) -> f64 {
    f64::from(p.pole_pairs) * omega * p.flux_linkage
}

/// Rate of the q-axis current di_q/dt under the voltage `u_q`, A/s.
pub fn current_rate(p: &PlantParams, u_q: f64, i_q: f64, omega: f64) -> f64 {
    (u_q - p.stator_resistance * i_q - back_emf(p, omega)) / p.q_inductance
}

/// Torque of the pressure on the pump, in the releasing (positive-ω) direction, N·m.
pub fn pump_torque(p: &PlantParams, p_load: f64) -> f64 {
    p.displacement_per_radian() * p_load
}

/// Shaft acceleration ω̇, rad/s².
pub fn shaft_acceleration(p: &PlantParams, i_q: f64, omega: f64, p_load: f64) -> f64 {
    (p.torque_constant() * i_q + pump_torque(p, p_load) - p.shaft_damping * omega) / p.inertia
}
