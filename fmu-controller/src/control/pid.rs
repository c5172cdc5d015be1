//! Discrete PID pressure controller with the MPC's feedforward, limits and rate limit.
//!
//! With the pressure error `e = p_ref − p` in bar, the pump speed is
//!
//! ```text
//! u = u_ss − (K_p e + K_i ∫e dt + K_d ė_f)
//! ```
//!
//! The minus sign is the plant's: building pressure needs the pump *slower*. `u_ss` is
//! the feedforward speed that holds the reference at the current velocity. The output is
//! clamped to `[u_min, u_max]` and to `u_prev ± Δu_max` per sample.
//!
//! **Derivative.** `ė_f` is the derivative through a first-order low-pass of time
//! constant `T_f`, taken on the measurement (`ė = −ṗ` while the reference is constant),
//! so that a reference step gives no derivative kick. Discretized by backward Euler:
//! `ė_f,k = ė_f,k−1 + T/(T_f + T) · (−(p_k − p_k−1)/T − ė_f,k−1)`.
//!
//! **Anti-windup** by conditional integration: the integral `∫e` is not advanced in a
//! sample where the output is clamped (by a speed limit or the rate limit) and the error
//! pushes it further into that clamp (e > 0 pushes u down, e < 0 pushes it up).
//!
//! **Default gains.** The plant integrates the speed error: `ṗ ≈ G (u_ss − u)` with
//! `G = β_e D_p / (60 V_1) ≈ 1.17 bar/s per rpm` at x_p = 20 mm. A proportional gain
//! K_p therefore closes a first-order loop of bandwidth `G K_p`; the loop also has one
//! sample of computation delay and the drive's speed loop (about 2 ms of lag), about
//! 3 ms in all, which costs `ω_c · 3 ms` of phase. `K_p = 40 rpm/bar` gives
//! `ω_c ≈ 47 rad/s`, 8° of delay phase, 12 rpm of output noise from the 0.3 bar sensor
//! noise, and still saturates the pump at 0 rpm until the error is below
//! `u_ss / K_p ≈ 16 bar`. The integral only has to remove slow feedforward errors; its
//! zero at `K_i / K_p = 10 rad/s`, a fifth of ω_c, keeps the loop's phase margin near
//! 80°: `K_i = 400 rpm/(bar·s)`. The derivative adds little to an integrating plant
//! (on the ideal plant it only divides the loop gain by `1 + K_d G`); a small
//! `K_d = 0.05 rpm·s/bar` with `T_f = 5 ms` gives some lead against the delay at a cost
//! of about 6 rpm of noise (the raw rate `√2·0.3 bar / 1 ms = 424 bar/s` through the
//! filter, `β = T/(T_f + T) = 1/6`, keeps `√(β/(2 − β)) = 0.30` of it). The GA tunes
//! them later.

/// PID gains (pressure error in bar, output in rpm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidParams {
    /// Proportional gain K_p, rpm/bar.
    pub kp: f64,
    /// Integral gain K_i, rpm/(bar·s).
    pub ki: f64,
    /// Derivative gain K_d, rpm·s/bar.
    pub kd: f64,
    /// Time constant T_f of the derivative's low-pass filter, s.
    pub derivative_filter: f64,
}

impl Default for PidParams {
    /// K_p = 40 rpm/bar, K_i = 400 rpm/(bar·s), K_d = 0.05 rpm·s/bar, T_f = 5 ms (module docs).
    fn default() -> Self {
        Self {
            kp: 40.0,
            ki: 400.0,
            kd: 0.05,
            derivative_filter: 0.005,
        }
    }
}

impl PidParams {
    /// Checks that every gain is finite and non-negative and the filter constant too.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("kp", self.kp),
            ("ki", self.ki),
            ("kd", self.kd),
            ("derivative_filter", self.derivative_filter),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("PID {name} must be finite and >= 0, got {v}"));
            }
        }
        Ok(())
    }
}

/// The PID state. Allocation-free.
#[derive(Clone, Debug)]
pub struct Pid {
    /// Gains.
    params: PidParams,
    /// Sample time T, s.
    ts: f64,
    /// Integral of the error, bar·s.
    integral: f64,
    /// Filtered error derivative ė_f, bar/s.
    derivative: f64,
    /// Previous pressure measurement, bar (`None` before the first sample).
    last_pressure: Option<f64>,
}

impl Pid {
    /// A PID with zero integral for the sample time `ts` (s).
    pub fn new(p: PidParams, ts: f64) -> Self {
        Self {
            params: p,
            ts,
            integral: 0.0,
            derivative: 0.0,
            last_pressure: None,
        }
    }

    /// Clears the integral and the derivative filter.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.last_pressure = None;
    }

    /// The PID's memory: integral, filtered derivative and previous measurement
    /// (NaN before the first sample), for saved FMU states.
    pub fn memory(&self) -> [f64; 3] {
        [self.integral, self.derivative, self.last_pressure.unwrap_or(f64::NAN)]
    }

    /// Restores what [`Pid::memory`] returned.
    pub fn set_memory(&mut self, m: [f64; 3]) {
        self.integral = m[0];
        self.derivative = m[1];
        self.last_pressure = if m[2].is_nan() { None } else { Some(m[2]) };
    }

    /// The integral of the error, bar·s.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Follows a command computed elsewhere (another strategy's), so that the PID can
    /// take over at any sample without a bump: after [`observe`](Self::observe) has fed
    /// the derivative filter this sample's measurement, the integral is set to the
    /// value at which the PID law gives `u_applied_rpm` (with no integral gain there is
    /// nothing to set). Arguments as in [`update`](Self::update); non-finite values
    /// leave the state unchanged.
    pub fn track(&mut self, p_ref_pa: f64, p_meas_pa: f64, u_ss_rpm: f64, u_applied_rpm: f64) {
        if !(p_ref_pa.is_finite() && p_meas_pa.is_finite() && u_ss_rpm.is_finite() && u_applied_rpm.is_finite()) {
            return;
        }
        let pressure = p_meas_pa / super::model::PA_PER_BAR;
        let e = p_ref_pa / super::model::PA_PER_BAR - pressure;
        let p = &self.params;
        if p.ki > 0.0 {
            let integral = (u_ss_rpm - u_applied_rpm - p.kp * e - p.kd * self.derivative) / p.ki;
            if integral.is_finite() {
                self.integral = integral;
            }
        }
    }

    /// Feeds the derivative filter one sample's measured pressure (Pa), when another
    /// strategy computes the command ([`track`](Self::track),
    /// [`update_observed`](Self::update_observed)); a non-finite value is skipped.
    pub fn observe(&mut self, p_meas_pa: f64) {
        if p_meas_pa.is_finite() {
            self.filter_derivative(p_meas_pa / super::model::PA_PER_BAR);
        }
    }

    /// Advances the derivative filter with a new pressure measurement (bar).
    fn filter_derivative(&mut self, pressure: f64) {
        let raw_rate = match self.last_pressure {
            Some(last) => -(pressure - last) / self.ts,
            None => 0.0,
        };
        self.last_pressure = Some(pressure);
        let beta = self.ts / (self.params.derivative_filter + self.ts);
        self.derivative += beta * (raw_rate - self.derivative);
    }

    /// One sample: reference and measured pressure (Pa), feedforward speed and the
    /// previous command (rpm), limits `(u_min, u_max, Δu_max)` in rpm, rpm, rpm per
    /// sample. Returns the command in rpm, within the limits.
    ///
    /// Non-finite pressures or feedforward leave the state unchanged and return the
    /// previous command clamped into the limits.
    pub fn update(
        &mut self,
        p_ref_pa: f64,
        p_meas_pa: f64,
        u_ss_rpm: f64,
        u_prev_rpm: f64,
        limits: (f64, f64, f64),
    ) -> f64 {
        self.observe(p_meas_pa);
        self.update_observed(p_ref_pa, p_meas_pa, u_ss_rpm, u_prev_rpm, limits)
    }

    /// [`update`](Self::update) once [`observe`](Self::observe) has seen this sample.
    pub fn update_observed(
        &mut self,
        p_ref_pa: f64,
        p_meas_pa: f64,
        u_ss_rpm: f64,
        u_prev_rpm: f64,
        limits: (f64, f64, f64),
    ) -> f64 {
        let (u_min, u_max, rate) = limits;
        let u_prev = if u_prev_rpm.is_finite() {
            u_prev_rpm.clamp(u_min, u_max)
        } else {
            u_min
        };
        let lo = u_min.max(u_prev - rate);
        let hi = u_max.min(u_prev + rate);
        if !(p_ref_pa.is_finite() && p_meas_pa.is_finite() && u_ss_rpm.is_finite()) {
            return u_prev.clamp(lo, hi);
        }
        let pressure = p_meas_pa / super::model::PA_PER_BAR;
        let e = p_ref_pa / super::model::PA_PER_BAR - pressure;
        let p = &self.params;
        let candidate = self.integral + e * self.ts;
        let unclamped = u_ss_rpm - (p.kp * e + p.ki * candidate + p.kd * self.derivative);
        // Conditional integration: freeze while clamped and the error pushes further in.
        let pushing_down = unclamped < lo && e > 0.0;
        let pushing_up = unclamped > hi && e < 0.0;
        if !(pushing_down || pushing_up) {
            self.integral = candidate;
        }
        let u = u_ss_rpm - (p.kp * e + p.ki * self.integral + p.kd * self.derivative);
        if u.is_finite() {
            u.clamp(lo, hi)
        } else {
            u_prev.clamp(lo, hi)
        }
    }
}
