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
//! then gives r(θ) with two sines instead of N, and one cosine once the constants are
//! prepared ([`Ripple`]). (N = 1 is the single piston,
//! `r = π max(0, sin θ)`, where `sin(δ/2) = 0` and the formula does not apply.) Over one
//! period the ripple swings between `r_max = π / (2N sin(π/2N))` and
//! `r_min = r_max cos(π/2N)` for odd N.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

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
    pump_flow_with(p, &Ripple::new(p.piston_count), omega, theta)
}

/// [`pump_flow`] with the ripple's constants prepared once (see [`Ripple`]).
pub fn pump_flow_with(p: &PlantParams, ripple: &Ripple, omega: f64, theta: f64) -> f64 {
    let mean = p.displacement_per_radian() * omega;
    if p.ripple {
        mean * ripple.factor(theta)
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

/// Branch bit of [`hydraulics_branches`]: the relief valve is open (p_1 > p_relief).
pub const RELIEF_OPEN: u8 = 1;
/// Branch bit: the check valve is open (p_1 < p_c).
pub const CHECK_OPEN: u8 = 2;
/// Branch bit: the chamber volume sits on its floor ([`VOLUME_FLOOR_FRACTION`]).
pub const VOLUME_FLOORED: u8 = 4;

/// Which branches [`relief_flow`], [`check_valve_flow`] and [`chamber_volume`] take at
/// (x_p, p_1): the places where ṗ_1 is not smooth in the state. The ripple's kinks
/// (arch boundaries, 2N per revolution) are left out: r(θ) is continuous there and a
/// redo at each would cost more than they err (`tests/accuracy.rs`).
pub fn hydraulics_branches(p: &PlantParams, x_p: f64, p_1: f64) -> u8 {
    let relief = p_1 - p.relief_pressure > 0.0;
    let check = p.charge_pressure - p_1 > 0.0;
    let floored =
        p.dead_volume + p.piston_area * (p.stroke - x_p) < VOLUME_FLOOR_FRACTION * p.dead_volume;
    (u8::from(relief) * RELIEF_OPEN)
        | (u8::from(check) * CHECK_OPEN)
        | (u8::from(floored) * VOLUME_FLOORED)
}

/// Pump flow ripple factor r(θ) for `piston_count` pistons, mean 1 over a revolution.
///
/// Closed form (see the module docs), O(1) in the piston count. A piston count of 0 is
/// not a pump; it returns 1 (no ripple) rather than NaN, and `validate` rejects it.
pub fn ripple_factor(theta: f64, piston_count: u32) -> f64 {
    Ripple::new(piston_count).factor(theta)
}

/// The closed form of the ripple with everything that depends only on N evaluated once,
/// so that one evaluation costs one cosine (the right-hand side needs it four times per
/// RK4 step; the sines of the constants were most of its cost).
///
/// With φ_0 ∈ [0, δ), the count m = ⌈(π − φ_0)/δ⌉ of delivering phases takes at most two
/// values: for odd N, (N + 1)/2 while φ_0 < π − δ(N − 1)/2 (= δ/2) and (N − 1)/2 after;
/// for even N always N/2. So `g_m = (π/N) sin(mδ/2) / sin(δ/2)` and the phase
/// `s_m = π/2 − (m − 1)δ/2` are two pairs of constants, and
/// `r = g_m · sin(φ_0 + (m − 1)δ/2) = g_m · cos(φ_0 − s_m)`, where `|φ_0 − s_m|` is at most
/// π/(2N) (odd N) or π/N (even N): the ripple is a chain of cosine arches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ripple {
    piston_count: u32,
    /// Phase pitch δ = 2π/N and its reciprocal.
    delta: f64,
    inv_delta: f64,
    /// φ_0 below this has the larger count m.
    threshold: f64,
    /// (g_m, s_m) for the larger and the smaller m.
    more: (f64, f64),
    fewer: (f64, f64),
    /// Whether |φ_0 − s_m| ≤ [`COS_SERIES_RANGE`], where [`cos_series`] is exact to rounding.
    series: bool,
}

/// Largest |u| for which [`cos_series`] is used.
const COS_SERIES_RANGE: f64 = 0.32;

/// cos(u) for |u| ≤ [`COS_SERIES_RANGE`] by its Taylor series through u¹²: the first
/// omitted term, u¹⁴/14! < 1.4e-18, is far below an ulp of cos(u) ≈ 1, so this is cos to
/// rounding. libm's sin and cos take several times longer, and after the
/// other fixes they were a quarter of the evaluation's cost. Estrin's scheme keeps the
/// dependency chain short.
fn cos_series(u: f64) -> f64 {
    const C2: f64 = 1.0 / 24.0;
    const C3: f64 = -1.0 / 720.0;
    const C4: f64 = 1.0 / 40_320.0;
    const C5: f64 = -1.0 / 3_628_800.0;
    const C6: f64 = 1.0 / 479_001_600.0;
    let z = u * u;
    let z2 = z * z;
    let z4 = z2 * z2;
    (1.0 - 0.5 * z) + (z2 * (C2 + C3 * z) + z4 * (C4 + C5 * z + C6 * z2))
}

impl Ripple {
    /// The constants for `piston_count` pistons.
    pub fn new(piston_count: u32) -> Self {
        let n = f64::from(piston_count.max(1));
        let delta = TAU / n;
        let half = 0.5 * delta;
        let constants = |m: f64| {
            (
                PI / n * ((m * half).sin() / half.sin()),
                FRAC_PI_2 - (m - 1.0) * half,
            )
        };
        let odd = piston_count % 2 == 1;
        let (m_more, m_fewer) = if odd {
            (0.5 * (n + 1.0), 0.5 * (n - 1.0))
        } else {
            (0.5 * n, 0.5 * n)
        };
        let arch_half_width = if odd { PI / (2.0 * n) } else { PI / n };
        Self {
            piston_count,
            delta,
            inv_delta: 1.0 / delta,
            threshold: PI - m_fewer * delta,
            more: constants(m_more),
            fewer: constants(m_fewer),
            series: arch_half_width <= COS_SERIES_RANGE,
        }
    }

    /// r(θ), equal to [`ripple_factor`]'s definition up to rounding.
    pub fn factor(&self, theta: f64) -> f64 {
        match self.piston_count {
            0 => 1.0,
            1 => PI * theta.sin().max(0.0),
            _ => {
                // θ mod δ as θ − k·δ instead of fmod: θ stays within a few turns, so the
                // product is off by an ulp at most, and fmod cost as much as a sine. k by
                // truncation (one instruction; floor is a library call on baseline x86-64),
                // the sign fixed below; beyond the i64 range fall back to floor.
                let q = theta * self.inv_delta;
                let k = if q.abs() < 1e15 {
                    q as i64 as f64
                } else {
                    q.floor()
                };
                let mut phi0 = theta - k * self.delta;
                if phi0 < 0.0 {
                    phi0 += self.delta;
                }
                if phi0 >= self.delta {
                    phi0 -= self.delta;
                }
                let (gain, shift) = if phi0 < self.threshold {
                    self.more
                } else {
                    self.fewer
                };
                let u = phi0 - shift;
                gain * if self.series { cos_series(u) } else { u.cos() }
            }
        }
    }
}

/// `x` reduced into [0, period).
///
/// `rem_euclid` can round up to exactly `period` for tiny negative `x`; fold that back to 0.
pub fn wrap(x: f64, period: f64) -> f64 {
    // The shaft angle leaves [0, period) by less than a period per step. In that range
    // the result below is exactly what rem_euclid returns (x − period is exact by
    // Sterbenz's lemma; for x < 0 rem_euclid also adds the period), without its fmod.
    let r = if (0.0..period).contains(&x) {
        x
    } else if (period..2.0 * period).contains(&x) {
        x - period
    } else if (-period..0.0).contains(&x) {
        x + period
    } else {
        x.rem_euclid(period)
    };
    if r >= period { 0.0 } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series is cos to rounding over its whole range: within 2 ulps of libm's
    /// cos (which is itself within 1 ulp), on 200 001 points including both ends.
    #[test]
    fn cos_series_is_cos() {
        let n = 100_000;
        let mut worst = 0.0_f64;
        for k in -n..=n {
            let u = COS_SERIES_RANGE * f64::from(k) / f64::from(n);
            worst = worst.max((cos_series(u) - u.cos()).abs());
        }
        assert!(worst <= 2.0 * f64::EPSILON, "worst {worst:e}");
    }

    /// The prepared closed form agrees with the direct N-sine sum where the series is
    /// used and where it is not, to a few ulps of r ≈ 1.
    #[test]
    fn prepared_ripple_matches_direct_sum() {
        for n in 2..=20u32 {
            let r = Ripple::new(n);
            for k in 0..20_000 {
                let theta = TAU * f64::from(k) / 20_000.0 * 1.000_37;
                let direct: f64 = PI / f64::from(n)
                    * (0..n)
                        .map(|i| (theta + TAU * f64::from(i) / f64::from(n)).sin().max(0.0))
                        .sum::<f64>();
                let diff = (r.factor(theta) - direct).abs();
                assert!(diff < 1e-14, "N = {n}, θ = {theta}: {diff:e}");
            }
        }
    }
}
