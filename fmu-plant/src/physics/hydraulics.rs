//! The high-pressure chamber, the pump's flow and the two valves.
//!
//! The oil under the piston is a single lumped volume with the effective bulk modulus
//! β_e. Its pressure p_1 (over tank) changes with the net flow into it:
//!
//! ```text
//! V_1(x_p) = V_d + A_p (L − x_p)
//! ṗ_1      = β_e / V_1 · [A_p v_p − q_pump − C_t p_L − q_relief + q_check],   p_L = p_1 − p_c
//! ```
//!
//! `A_p v_p` is the oil the piston displaces, `q_pump` what the pump lets out to the
//! low side, `C_t p_L` the laminar leakage across the pressure difference to the low
//! side (held at the charge pressure p_c), and the two valves are linearised orifices:
//!
//! ```text
//! q_relief = K_r  · max(0, p_1 − p_relief)
//! q_check  = K_cv · max(0, p_c − p_1)
//! ```
//!
//! The pump's flow is its mean displacement flow times a ripple factor:
//!
//! ```text
//! q_pump = D_p ω / 2π · r(θ),    r(θ) = (π/N) Σ_{i=0}^{N−1} max(0, sin(θ + 2πi/N))
//! ```
//!
//! Each of the N pistons delivers in proportion to `sin` of its phase over the half turn
//! in which it is on the delivery side; the factor π/N normalises the mean over a
//! revolution to one.
//!
//! **Closed form of the ripple.** Taken modulo 2π, the N phases are the arithmetic run
//! `φ_0 + kδ`, k = 0 … N−1, with `δ = 2π/N` and `φ_0 = θ mod δ`. Exactly the first m of
//! them lie in [0, π), where the sine is non-negative, with `m = ⌈(π − φ_0)/δ⌉`; the rest
//! lie in [π, 2π) and contribute nothing. The sum of sines of an arithmetic progression,
//!
//! ```text
//! Σ_{k=0}^{m−1} sin(φ_0 + kδ) = sin(mδ/2) · sin(φ_0 + (m − 1)δ/2) / sin(δ/2),
//! ```
//!
//! then gives r(θ) with two sines instead of N. (N = 1 is the single piston,
//! `r = π max(0, sin θ)`, where `sin(δ/2) = 0` and the formula does not apply.) Over one
//! period the ripple swings between `r_max = π / (2N sin(π/2N))` and
//! `r_min = r_max cos(π/2N)` for odd N.

use std::f64::consts::{PI, TAU};

use super::params::PlantParams;

/// Volume of the high side never goes below this fraction of the dead volume.
///
/// Only reachable when the piston sits far into the bottom end stop (a 26 mm penetration
/// with the default numbers, i.e. tens of MN on the stop); it keeps ṗ_1 finite and of the
/// right sign instead of dividing by a vanishing or negative volume.
pub const VOLUME_FLOOR_FRACTION: f64 = 0.1;

/// Oil volume of the high side V_1 at piston position `x_p`, m³ (floored, see
/// [`VOLUME_FLOOR_FRACTION`]).
pub fn chamber_volume(p: &PlantParams, x_p: f64) -> f64 {
    let v = p.dead_volume + p.piston_area * (p.stroke - x_p);
    v.max(VOLUME_FLOOR_FRACTION * p.dead_volume)
}

/// Relief-valve flow out of the high side at pressure `p_1`, m³/s.
pub fn relief_flow(p: &PlantParams, p_1: f64) -> f64 {
    p.relief_gain * (p_1 - p.relief_pressure).max(0.0)
}

/// Check-valve flow from the charge circuit into the high side at pressure `p_1`, m³/s.
pub fn check_valve_flow(p: &PlantParams, p_1: f64) -> f64 {
    p.check_valve_gain * (p.charge_pressure - p_1).max(0.0)
}

/// Pump flow out of the high side at speed `omega` and shaft angle `theta`, m³/s.
pub fn pump_flow(p: &PlantParams, omega: f64, theta: f64) -> f64 {
    let mean = p.displacement_per_radian() * omega;
    if p.ripple {
        mean * ripple_factor(theta, p.piston_count)
    } else {
        mean
    }
}

/// Net flow into the high side (displaced minus pump, leakage and relief, plus check), m³/s.
pub fn net_inflow(p: &PlantParams, v_p: f64, p_1: f64, q_pump: f64) -> f64 {
    let p_load = p_1 - p.charge_pressure;
    p.piston_area * v_p - q_pump - p.leakage_coefficient * p_load - relief_flow(p, p_1)
        + check_valve_flow(p, p_1)
}

/// Pressure rate ṗ_1 of the high side, Pa/s.
pub fn pressure_rate(p: &PlantParams, x_p: f64, v_p: f64, p_1: f64, q_pump: f64) -> f64 {
    p.bulk_modulus / chamber_volume(p, x_p) * net_inflow(p, v_p, p_1, q_pump)
}

/// Pump flow ripple factor r(θ) for `piston_count` pistons, mean 1 over a revolution.
///
/// Closed form (see the module docs), O(1) in the piston count. A piston count of 0 is
/// not a pump; it returns 1 (no ripple) rather than NaN, and `validate` rejects it.
pub fn ripple_factor(theta: f64, piston_count: u32) -> f64 {
    match piston_count {
        0 => 1.0,
        1 => PI * theta.sin().max(0.0),
        n => {
            let n = f64::from(n);
            let delta = TAU / n;
            let phi0 = wrap(theta, delta);
            // φ_0 < δ ≤ π, so at least one phase is on the delivery side and m ≥ 1; the
            // clamp only guards against rounding at the boundaries, where the term it
            // would add or drop is sin(π) ≈ 0 anyway.
            let m = ((PI - phi0) / delta).ceil().clamp(1.0, n);
            let half = 0.5 * delta;
            let sum = (m * half).sin() * (phi0 + (m - 1.0) * half).sin() / half.sin();
            PI / n * sum
        }
    }
}

/// `x` reduced into [0, period).
///
/// `rem_euclid` can round up to exactly `period` for tiny negative `x`; fold that back to 0.
pub fn wrap(x: f64, period: f64) -> f64 {
    let r = x.rem_euclid(period);
    if r >= period { 0.0 } else { r }
}
