//! Extended state observer (ESO) from both measured signals: piston position and
//! cushion pressure.
//!
//! It estimates the paper's four quantities, position, velocity, pressure and the total
//! disturbance `d` on the pressure equation, with two observers in cascade.
//!
//! **Position observer** on `[x_p, v_p, a_p]`: the piston is modelled as a triple
//! integrator whose acceleration is an extended state (`ẋ = v, v̇ = a, ȧ = 0`), observed
//! from the position measurement. In continuous time the gains `3ω_x, 3ω_x², ω_x³` put
//! all three poles of the error dynamics at `−ω_x`.
//!
//! **Pressure ESO** on `[p_L, d]`, driven by the velocity estimate v̂ and the applied pump
//! speed u (rpm):
//!
//! ```text
//! ṗ_L = −a p_L + k v̂ − g u + d,    ḋ = 0       (a, k, g of the prediction model at V_1(x̂_p))
//! ```
//!
//! With gains `l_1, l_2` on the pressure error the error dynamics have the characteristic
//! polynomial `s² + (a + l_1) s + l_2`; both poles at `−ω_p` need `l_1 = 2ω_p − a`,
//! `l_2 = ω_p²` (placed on the actual pair, with the leakage pole, not the binomial
//! `2ω_p`). The extended state's derivative is the correction term alone.
//!
//! **Discrete design used here.** Rather than holding the measurement over a sample and
//! integrating the continuous observer, both observers are designed directly on the
//! exact sampled model, in *prediction* form, with every pole at `λ = e^{−ωT}` (the image
//! of `−ω` under sampling):
//!
//! ```text
//! x̂_{k+1|k} = A_d x̂_{k|k−1} + B_d u_k + L (y_k − C x̂_{k|k−1}),    eig(A_d − L C) = {λ, …}
//! ```
//!
//! The state after an update is the estimate for the *next* sample instant. That is the
//! instant at which the command being computed starts to act (one sample of computation
//! delay), so the MPC can start its prediction from it with no extra propagation.
//!
//! *Position part.* `A_d = [[1, T, T²/2], [0, 1, T], [0, 0, 1]]`, `C = [1, 0, 0]`. With
//! `c = 1 − λ_x` the characteristic polynomial of `A_d − L C`, written in `w = z − 1`,
//! is `w³ + l_1 w² + (T l_2 + T² l_3 / 2) w + T² l_3`; matching `(w + c)³` gives
//!
//! ```text
//! l_1 = 3c,    l_2 = (3c² − c³/2) / T,    l_3 = c³ / T²        (→ 3ω T, 3ω² T, ω³ T as T → 0)
//! ```
//!
//! *Pressure part.* With `α = e^{−aT}`, `φ = (1 − α)/a` the sampled model is
//! `p_{k+1} = α p_k + φ (k v̂ − g u + d_k)`, `d_{k+1} = d_k`; the characteristic polynomial
//! of `A_d − L C` is `z² − (α − l_1 + 1) z + (α − l_1) + l_2 φ`, and `(z − λ_p)²` needs
//!
//! ```text
//! l_1 = α + 1 − 2λ_p,    l_2 = (1 − λ_p)² / φ                (→ (2ω_p − a) T, ω_p² T)
//! ```
//!
//! `α`, `φ`, `k`, `g` are recomputed every sample at the current position estimate, so
//! the pole placement follows V_1. The velocity fed to the pressure ESO over a sample is
//! the mean of the position observer's velocity at its start and end (exact for a
//! velocity changing linearly over the sample).
//!
//! A consequence worth knowing: any slow error of v̂ shows up as `k (v − v̂)` in `d̂`, so
//! `k v̂ + d̂` (the total inflow the MPC predicts with) is right even when v̂ is not: the
//! pressure ESO absorbs a velocity bias with its own bandwidth.
//!
//! **Ramp disturbance.** For `d` rising with slope `r` the error recursion
//! `e_{k+1} = (A_d − L C) e_k − [0, rT]ᵀ` settles at `(I − A_d + L C) e = −[0, rT]ᵀ`, i.e.
//! `e_p = −rT/l_2 = −rTφ/(1 − λ_p)²` and `e_d = −(1 − α + l_1) e_p/φ = −2rT/(1 − λ_p)`,
//! which tends to the continuous `−2r/ω_p` (a lag of 2/ω_p seconds) as T → 0.
//!
//! **Default bandwidths** (σ_p = 0.3 bar, σ_x = 5 µm, T = 1 ms): ω_x = 30 rad/s,
//! ω_p = 50 rad/s. Noise: standard deviations of the estimates under white measurement
//! noise alone, from 200 000 seeded samples (test `print_eso_noise_table`; the σ(p̂),
//! σ(d̂) columns agree with the continuous formulas `σ_p √(5ω_pT/4)`, `σ_p √(ω_p³T/4)`).
//! Lag: the 5 % settling time of a step, `6.3/ω` for the triple pole
//! (`(1 + x + x²/2) e^{−x} = 0.05`), `4.7/ω` for the double pole, and `2/ω_p` for the
//! steady lag behind a ramp.
//!
//! | ω_x (rad/s) | σ(v̂) | velocity-step settling |
//! |---|---|---|
//! | 15 | 0.012 mm/s | 420 ms |
//! | **30** | **0.034 mm/s** | **210 ms** |
//! | 60 | 0.097 mm/s | 105 ms |
//! | 150 | 0.39 mm/s | 42 ms |
//!
//! | ω_p (rad/s) | σ(p̂) | σ(d̂) | ramp lag 2/ω_p | step settling |
//! |---|---|---|---|---|
//! | 25 | 0.056 bar | 0.7 bar/s | 80 ms | 190 ms |
//! | **50** | **0.076 bar** | **1.7 bar/s** | **40 ms** | **95 ms** |
//! | 100 | 0.11 bar | 4.8 bar/s | 20 ms | 47 ms |
//! | 200 | 0.16 bar | 13 bar/s | 10 ms | 24 ms |
//!
//! For comparison, finite differences of the raw position have `√2 σ_x / T = 7 mm/s` of
//! noise. A velocity error of 1 mm/s is a pressure-rate error `k · 1 mm/s = 38 bar/s`
//! and a holding-speed error of 33 rpm; σ(d̂) converts to speed at `1/g = 0.86 rpm per
//! bar/s`. Sensor noise is therefore not what limits the bandwidths: even ω_p = 200 rad/s
//! gives only 11 rpm of speed noise.
//!
//! What limits them is the cushion itself. The 300 kg moving mass sits between the
//! stiff slide contact (5e7 N/m) and the oil column (`β_e A_p²/V_1 ≈ 1.3e7 N/m`): a mode
//! at `√(6.3e7/300) ≈ 460 rad/s` (73 Hz) with `ζ ≈ B_p / (2√(K m)) ≈ 0.01`, excited by
//! every fast pressure change (in E1 the piston velocity swings by ±3.5 mm/s at
//! 45–73 Hz through the build). Its pressure ripple reaches the MPC through d̂ and p̂ with the
//! observer's phase lag, and the loop's one-sample delay and 2 ms drive lag add more.
//! On the plant model of SPEC §2 (MPC with R = 1, S ≤ 0.01), E1 with 0.3 bar noise:
//! ω_p = 200 rad/s sustains a
//! 75 Hz limit cycle (1.4 bar mean steady error, velocity swinging 0–42 mm/s); 100 rad/s
//! is stable in E1 but rings in E2 (206 solver fallbacks); 50 rad/s is clean (E1: 1.5 %
//! overshoot, 0.157 s build, 0.075 bar mean steady error; E2: 14 fallbacks, all in the
//! low-pressure phase before the step) and still follows the disturbance of a 150 ms
//! build within 40 ms. The gain at the mode, `(ω_p/460)² ≈ 1/85`, is what keeps it out.
//! The position observer is slow for the same reason (at ω_p = 60 rad/s, ω_x = 60 gave
//! 100 E2 fallbacks against 53 with ω_x = 30) and because its lag does not matter much: a slow velocity error
//! shows up in d̂ and is corrected there with the pressure ESO's 40 ms lag.

use nalgebra::{SMatrix, SVector};

use super::model::{ModelParams, discretize};

/// How much faster the position observer runs after a start with an unknown velocity.
pub const STARTUP_BOOST: f64 = 2.0;

/// Samples the faster start-up observer runs for.
pub const STARTUP_SAMPLES: u32 = 100;

/// Bandwidths of the two observers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsoParams {
    /// Position observer bandwidth ω_x (all three poles at −ω_x), rad/s.
    pub position_bandwidth: f64,
    /// Pressure ESO bandwidth ω_p (both poles at −ω_p), rad/s.
    pub pressure_bandwidth: f64,
}

impl Default for EsoParams {
    /// ω_x = 30 rad/s, ω_p = 50 rad/s (justified in the module docs).
    fn default() -> Self {
        Self {
            position_bandwidth: 30.0,
            pressure_bandwidth: 50.0,
        }
    }
}

impl EsoParams {
    /// Checks that both bandwidths are finite and positive and that the sampled poles
    /// `e^{−ωT}` stay inside (0, 1) for the sample time `ts` (s).
    pub fn validate(&self, ts: f64) -> Result<(), String> {
        for (name, w) in [
            ("position_bandwidth", self.position_bandwidth),
            ("pressure_bandwidth", self.pressure_bandwidth),
        ] {
            if !(w.is_finite() && w > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {w}"));
            }
            if !(ts.is_finite() && ts > 0.0) {
                return Err(format!("sample time must be finite and > 0, got {ts}"));
            }
            if (-w * ts).exp() <= 0.0 {
                return Err(format!("{name} = {w} rad/s is too high for T = {ts} s"));
            }
        }
        Ok(())
    }
}

/// The cascaded position observer and pressure ESO (module docs). Allocation-free.
#[derive(Clone, Debug)]
pub struct Eso {
    /// Prediction-model parameters (for V_1, a, k, g).
    model: ModelParams,
    /// Sample time T, s.
    ts: f64,
    /// Position observer transition A_d (triple integrator over one sample).
    a_x: SMatrix<f64, 3, 3>,
    /// Position observer gains `[l_1 (–), l_2 (1/s), l_3 (1/s²)]`.
    l_x: SVector<f64, 3>,
    /// Gains of a [`STARTUP_BOOST`]-times faster position observer, used for the first
    /// [`STARTUP_SAMPLES`] samples after a start with an unknown velocity.
    l_x_startup: SVector<f64, 3>,
    /// Samples left with the start-up gains.
    startup_left: u32,
    /// Sampled pressure-ESO pole λ_p = e^{−ω_p T}.
    lambda_p: f64,
    /// Position observer state `[x_p (m), v_p (m/s), a_p (m/s²)]`, for the next sample.
    x_hat: SVector<f64, 3>,
    /// Pressure estimate for the next sample, Pa.
    p_hat: f64,
    /// Disturbance estimate, Pa/s.
    d_hat: f64,
}

impl Eso {
    /// Builds the observer for the sample time `ts` (s); estimates start at zero.
    ///
    /// The parameters are assumed valid ([`EsoParams::validate`]); the controller checks.
    pub fn new(params: EsoParams, model: &ModelParams, ts: f64) -> Self {
        let t = ts;
        let a_x = SMatrix::<f64, 3, 3>::new(1.0, t, 0.5 * t * t, 0.0, 1.0, t, 0.0, 0.0, 1.0);
        let gains = |omega: f64| {
            let c = 1.0 - (-omega * t).exp();
            SVector::<f64, 3>::new(3.0 * c, (3.0 * c * c - 0.5 * c * c * c) / t, c * c * c / (t * t))
        };
        let l_x = gains(params.position_bandwidth);
        let l_x_startup = gains(params.position_bandwidth * STARTUP_BOOST);
        Self {
            model: model.clone(),
            ts,
            a_x,
            l_x,
            l_x_startup,
            startup_left: 0,
            lambda_p: (-params.pressure_bandwidth * t).exp(),
            x_hat: SVector::zeros(),
            p_hat: 0.0,
            d_hat: 0.0,
        }
    }

    /// Sets the estimates to position `x_p` (m), velocity `v_p` (m/s), pressure `p_l`
    /// (Pa), with zero acceleration and zero disturbance.
    pub fn reset(&mut self, x_p: f64, v_p: f64, p_l: f64) {
        self.startup_left = 0;
        self.x_hat = SVector::<f64, 3>::new(x_p, v_p, 0.0);
        self.p_hat = p_l;
        self.d_hat = 0.0;
    }

    /// One sample: the measurements taken now, `y_position` (m) and `y_pressure_pa`
    /// (Pa), and the pump speed `u_applied_rpm` acting from now to the next sample.
    ///
    /// Afterwards the estimates refer to the next sample instant. A non-finite input
    /// leaves the estimates unchanged; should they ever become non-finite, the observer
    /// restarts from the measurements.
    pub fn update(&mut self, y_position: f64, y_pressure_pa: f64, u_applied_rpm: f64) {
        self.update_driven(y_position, y_pressure_pa, u_applied_rpm, None);
    }

    /// [`update`](Self::update) with the piston's velocity over this sample known from
    /// elsewhere (`velocity`, m/s: a slide the cushion follows in the draw): the pressure
    /// ESO is driven by it instead of the position observer's estimate, which lags a
    /// braking slide by tens of milliseconds and would make the pressure estimate run
    /// ahead of the measurement. `None` is `update`.
    pub fn update_driven(&mut self, y_position: f64, y_pressure_pa: f64, u_applied_rpm: f64, velocity: Option<f64>) {
        if !(y_position.is_finite() && y_pressure_pa.is_finite() && u_applied_rpm.is_finite()) {
            return;
        }
        // Position observer (prediction form).
        let x_now = self.x_hat;
        let e_x = y_position - x_now[0];
        let l_x = if self.startup_left > 0 {
            self.startup_left -= 1;
            self.l_x_startup
        } else {
            self.l_x
        };
        self.x_hat = self.a_x * x_now + l_x * e_x;

        // Pressure ESO on the sampled model at the current chamber volume.
        let dm = discretize(&self.model, x_now[0], self.ts);
        let alpha = dm.a[(2, 2)];
        let phi = dm.e[2];
        // k φ and −g φ straight from the exponential: k v̂ φ + (−g φ) u.
        let v_mean = velocity.filter(|v| v.is_finite()).unwrap_or(0.5 * (x_now[1] + self.x_hat[1]));
        let drive = dm.a[(2, 1)] * v_mean + dm.b[2] * u_applied_rpm;
        let lam = self.lambda_p;
        let l1 = alpha + 1.0 - 2.0 * lam;
        let l2 = (1.0 - lam) * (1.0 - lam) / phi;
        let e_p = y_pressure_pa - self.p_hat;
        let p_next = alpha * self.p_hat + drive + phi * self.d_hat + l1 * e_p;
        let d_next = self.d_hat + l2 * e_p;

        if p_next.is_finite() && d_next.is_finite() && self.x_hat.iter().all(|v| v.is_finite()) {
            self.p_hat = p_next;
            self.d_hat = d_next;
        } else {
            self.reset(y_position, 0.0, y_pressure_pa);
        }
    }

    /// [`reset`](Self::reset) when the velocity is a guess (the pump speed it was derived
    /// from is not measured): the position observer runs [`STARTUP_BOOST`] times faster
    /// for the first [`STARTUP_SAMPLES`] samples, so that a wrong guess is corrected in
    /// tens of milliseconds instead of the nominal observer's 200 ms, during which the
    /// disturbance estimate would absorb the error and then have to give it back.
    pub fn reset_unsure(&mut self, x_p: f64, v_p: f64, p_l: f64) {
        self.reset(x_p, v_p, p_l);
        self.startup_left = STARTUP_SAMPLES;
    }

    /// The observer's memory: position, velocity, acceleration, pressure and
    /// disturbance estimates, and the start-up samples left (for saved FMU states).
    pub fn memory(&self) -> [f64; 6] {
        [self.x_hat[0], self.x_hat[1], self.x_hat[2], self.p_hat, self.d_hat, f64::from(self.startup_left)]
    }

    /// Restores what [`Eso::memory`] returned (for saved FMU states).
    pub fn set_memory(&mut self, m: [f64; 6]) {
        self.x_hat = SVector::<f64, 3>::new(m[0], m[1], m[2]);
        self.p_hat = m[3];
        self.d_hat = m[4];
        self.startup_left = m[5].clamp(0.0, f64::from(STARTUP_SAMPLES)) as u32;
    }

    /// Piston position estimate for the next sample, m.
    pub fn position(&self) -> f64 {
        self.x_hat[0]
    }

    /// Piston velocity estimate, m/s.
    pub fn velocity(&self) -> f64 {
        self.x_hat[1]
    }

    /// Piston acceleration estimate (the position observer's extended state), m/s².
    pub fn acceleration(&self) -> f64 {
        self.x_hat[2]
    }

    /// Pressure estimate for the next sample, Pa.
    pub fn pressure(&self) -> f64 {
        self.p_hat
    }

    /// Total disturbance estimate on the pressure equation, Pa/s.
    pub fn disturbance(&self) -> f64 {
        self.d_hat
    }
}
