//! The controller's prediction model of the cushion pressure (SPEC §3, the paper's
//! eqs. 16–18 corrected) and its exact zero-order-hold discretization.
//!
//! **Continuous model.** States `x = [x_p, v_p, p_L]` (piston position in m, velocity in
//! m/s, load pressure in Pa), input `u` = pump speed in rpm, disturbance `d` in Pa/s:
//!
//! ```text
//! ẋ_p = v_p
//! v̇_p = 0                                       (the slide imposes the velocity)
//! ṗ_L = β_e / V_1 · (A_p v_p − D_p u / 60 − C_t p_L) + d,    V_1 = V_d + A_p (L − x_p)
//! ```
//!
//! The press slide is a velocity source far heavier than the cushion, so over a
//! prediction horizon the piston simply keeps the velocity it has; the pressure
//! integrates the difference between the oil the piston displaces (`A_p v_p`) and what
//! the pump lets out (`D_p u / 60`, with `D_p` in m³/rev and `u` in rpm) and what leaks
//! (`C_t p_L`), through the chamber's hydraulic capacitance `V_1 / β_e`. Everything the
//! model leaves out (friction's effect on the velocity, the pump ripple, the contact
//! compliance, the drive's lag) is lumped into `d`, which the ESO estimates.
//!
//! With the chamber volume frozen at the current position the model is linear,
//! `ẋ = A x + B u + E d`, with three coefficients of the pressure row:
//!
//! ```text
//! a = β_e C_t / V_1          (1/s)          leakage pole, ṗ contains −a p_L
//! k = β_e A_p / V_1          (Pa/m)         pressure rise per metre of piston travel
//! g = β_e D_p / (60 V_1)     (Pa/s per rpm) pressure rate per rpm of pump speed
//!
//!     ⎡0 1  0⎤       ⎡ 0⎤       ⎡0⎤
//! A = ⎢0 0  0⎥,  B = ⎢ 0⎥,  E = ⎢0⎥
//!     ⎣0 k −a⎦       ⎣−g⎦       ⎣1⎦
//! ```
//!
//! With the default parameters at x_p = 20 mm, `V_1 = 7.19e-4 m³`, `a = 0.557 1/s`,
//! `g = 1.17e5 Pa/s per rpm` (1.17 bar/s per rpm) and `k·v = 765 bar/s` at 20 mm/s.
//!
//! **Exact discretization.** Over one sample `T` with `u` and `d` held (zero-order
//! hold), `x_{k+1} = A_d x_k + B_d u_k + E_d d_k` with
//!
//! ```text
//!     ⎛  ⎡A B E⎤   ⎞   ⎡A_d B_d E_d⎤
//! exp ⎜T ⎢0 0 0⎥   ⎟ = ⎢ 0   1   0 ⎥
//!     ⎝  ⎣0 0 0⎦   ⎠   ⎣ 0   0   1 ⎦
//! ```
//!
//! the matrix exponential of the augmented 5×5 matrix. For this model it has a closed
//! form, which is what [`discretize`] computes (a general Padé exponential cost 15× as
//! much, a fifth of an MPC sample), with `φ = (1 − e^{−aT}) / a` (→ T as a → 0):
//!
//! ```text
//!       ⎡1  T    0     ⎤         ⎡  0 ⎤         ⎡0⎤
//! A_d = ⎢0  1    0     ⎥,  B_d = ⎢  0 ⎥,  E_d = ⎢0⎥
//!       ⎣0  kφ   e^{−aT}⎦        ⎣ −gφ⎦         ⎣φ⎦
//! ```
//!
//! (the position row does not feed the pressure because V_1 is frozen); the tests check
//! it against nalgebra's Padé exponential of the augmented matrix. The paper's forward Euler step would replace `φ` by `T`
//! and `e^{−aT}` by `1 − aT`.
//!
//! **Holding speed.** Setting ṗ_L = 0 at `p_L = p_ref` gives the speed that holds the
//! reference, `u_ss = 60 (A_p v_p − C_t p_ref) / D_p` (SPEC), and with a disturbance
//! estimate `d̂` the speed that holds it on this model, `u_ss + d̂ / g`.

use nalgebra::{SMatrix, SVector};

/// Pascal per bar.
pub const PA_PER_BAR: f64 = 1e5;

/// Seconds per minute: converts a flow per revolution times rpm into a flow per second.
const SECONDS_PER_MINUTE: f64 = 60.0;

/// The chamber volume never drops below this fraction of the dead volume, so that a
/// position estimate far past the bottom of the stroke cannot produce a vanishing or
/// negative capacitance (the plant uses the same floor).
const VOLUME_FLOOR_FRACTION: f64 = 0.1;

/// The physical parameters the prediction model needs, SI except where noted.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelParams {
    /// Effective piston area A_p, m².
    pub piston_area: f64,
    /// Cylinder stroke L, m.
    pub stroke: f64,
    /// Dead volume V_d of the high-pressure side, m³.
    pub dead_volume: f64,
    /// Effective bulk modulus β_e, Pa.
    pub bulk_modulus: f64,
    /// Pump displacement D_p, m³ per revolution.
    pub pump_displacement: f64,
    /// Total laminar leakage coefficient C_t, m³/(s·Pa).
    pub leakage_coefficient: f64,
    /// Stiffness K of the slide–cushion contact, N/m (0: rigid), in series with the oil
    /// column (see [`ModelParams::compliance_factor`]).
    pub contact_stiffness: f64,
}

impl Default for ModelParams {
    /// The values of the plant table in SPEC §2.
    fn default() -> Self {
        Self {
            piston_area: 3.436e-3,
            stroke: 0.20,
            dead_volume: 1.0e-4,
            bulk_modulus: 0.8e9,
            pump_displacement: 6.3e-6,
            leakage_coefficient: 5e-13,
            contact_stiffness: 5e7,
        }
    }
}

/// The three coefficients of the pressure equation at one chamber volume (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureCoefficients {
    /// Leakage pole a = β_e C_t / V_1, 1/s.
    pub leak_pole: f64,
    /// Displacement gain k = β_e A_p / V_1, Pa/m (Pa/s per m/s of piston velocity).
    pub velocity_gain: f64,
    /// Pump gain g = β_e D_p / (60 V_1), Pa/s per rpm.
    pub speed_gain: f64,
}

impl ModelParams {
    /// Oil volume V_1 of the high side at piston position `x_p` (m), m³, floored at a
    /// tenth of the dead volume.
    pub fn chamber_volume(&self, x_p: f64) -> f64 {
        let v = self.dead_volume + self.piston_area * (self.stroke - x_p);
        // f64::max returns the other operand for NaN, so a NaN position also lands here.
        v.max(VOLUME_FLOOR_FRACTION * self.dead_volume)
    }

    /// The pressure-row coefficients at piston position `x_p` (m).
    /// They include the contact's compliance ([`ModelParams::compliance_factor`]): the
    /// velocity they multiply is the slide's, which the contact passes to the oil.
    pub fn coefficients(&self, x_p: f64) -> PressureCoefficients {
        let stiffness = self.compliance_factor(x_p) * self.bulk_modulus / self.chamber_volume(x_p);
        PressureCoefficients {
            leak_pole: stiffness * self.leakage_coefficient,
            velocity_gain: stiffness * self.piston_area,
            speed_gain: stiffness * self.pump_displacement / SECONDS_PER_MINUTE,
        }
    }

    /// The factor `c = 1 / (1 + β_e A_p² / (V_1 K))` by which the contact's compliance
    /// slows the pressure, at piston position `x_p` (m).
    ///
    /// Why: the slide imposes its velocity on the contact, not on the piston. When the
    /// pressure rises, the contact compresses by `A_p Δp / K` and the piston falls behind
    /// the slide, displacing less oil than the slide's speed would: quasi-statically
    /// `ṗ (1 + β_e A_p²/(V_1 K)) = β_e/V_1 (A_p v_slide − q_pump − C_t p_L)`. The oil
    /// column's stiffness `β_e A_p²/V_1` is ≈ 1.3e7 N/m against the contact's 5e7 N/m,
    /// so c ≈ 0.79. A rigid model driven by the piston's velocity sees the piston slow by
    /// a fifth during a fast build and speed up again when the pump brakes, and brakes
    /// too late (6.5 % overshoot on a 50 bar build, against 2.6 % with this model). The
    /// 300 kg mass between the two springs rings at ≈ 73 Hz around this quasi-static
    /// response; the observers filter that.
    pub fn compliance_factor(&self, x_p: f64) -> f64 {
        if self.contact_stiffness > 0.0 {
            let oil = self.bulk_modulus * self.piston_area * self.piston_area / self.chamber_volume(x_p);
            1.0 / (1.0 + oil / self.contact_stiffness)
        } else {
            1.0
        }
    }

    /// Checks that the parameters describe a usable model; the message names the first
    /// offending field and its value.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("piston_area", self.piston_area),
            ("stroke", self.stroke),
            ("dead_volume", self.dead_volume),
            ("bulk_modulus", self.bulk_modulus),
            ("pump_displacement", self.pump_displacement),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {value}"));
            }
        }
        for (name, value) in [("leakage_coefficient", self.leakage_coefficient), ("contact_stiffness", self.contact_stiffness)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} must be finite and >= 0, got {value}"));
            }
        }
        Ok(())
    }

    /// Where the slide is, from the measured piston position `x_p` (m) and load
    /// pressure `p_l` (Pa): `x_p + A_p p_L / K`, the piston position plus the contact's
    /// compression under the oil force (up to a constant offset from gravity and
    /// friction, which a velocity does not see). The prediction model is driven by the
    /// slide's velocity ([`ModelParams::compliance_factor`]); the piston's swings
    /// against the contact during a build are not the slide's. With a rigid contact
    /// (K = 0) it is the piston position.
    pub fn slide_position(&self, x_p: f64, p_l: f64) -> f64 {
        if self.contact_stiffness > 0.0 { x_p + self.piston_area * p_l / self.contact_stiffness } else { x_p }
    }

    /// Pump speed that holds `p_ref_pa` (Pa) at piston velocity `v` (m/s), in rpm:
    /// `u_ss = 60 (A_p v − C_t p_ref) / D_p`.
    pub fn steady_speed(&self, v: f64, p_ref_pa: f64) -> f64 {
        SECONDS_PER_MINUTE * (self.piston_area * v - self.leakage_coefficient * p_ref_pa)
            / self.pump_displacement
    }

    /// Pump speed that holds `p_ref_pa` (Pa) on the model with the disturbance
    /// `disturbance` (Pa/s) at position `x_p` (m) and velocity `v` (m/s), in rpm:
    /// `u_ss + d / g`. Equals [`steady_speed`](Self::steady_speed) for `d = 0`.
    pub fn holding_speed(&self, x_p: f64, v: f64, p_ref_pa: f64, disturbance: f64) -> f64 {
        self.steady_speed(v, p_ref_pa) + disturbance / self.coefficients(x_p).speed_gain
    }
}

/// The model discretized over one sample: `x_{k+1} = a x_k + b u_k + e d_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discrete {
    /// State transition A_d over one sample, states `[x_p (m), v_p (m/s), p_L (Pa)]`.
    pub a: SMatrix<f64, 3, 3>,
    /// Input column B_d, state change per rpm of pump speed held over the sample.
    pub b: SVector<f64, 3>,
    /// Disturbance column E_d, state change per Pa/s of disturbance held over the sample.
    pub e: SVector<f64, 3>,
}

/// Exact zero-order-hold discretization of the model at piston position `x_p` (m) for
/// the sample time `ts` (s): the closed form of the augmented matrix's exponential
/// (module docs). `φ` comes from `exp_m1`, exact to rounding even when `aT` is tiny.
///
/// Allocation-free (fixed-size matrices on the stack).
pub fn discretize(m: &ModelParams, x_p: f64, ts: f64) -> Discrete {
    let c = m.coefficients(x_p);
    let at = c.leak_pole * ts;
    let phi = if at == 0.0 { ts } else { -(-at).exp_m1() / c.leak_pole };
    let mut a = SMatrix::<f64, 3, 3>::identity();
    a[(0, 1)] = ts;
    a[(2, 1)] = c.velocity_gain * phi;
    a[(2, 2)] = (-at).exp();
    Discrete {
        a,
        b: SVector::<f64, 3>::new(0.0, 0.0, -c.speed_gain * phi),
        e: SVector::<f64, 3>::new(0.0, 0.0, phi),
    }
}
