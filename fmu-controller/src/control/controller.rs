//! One sample of any control strategy: the timing, the estimates each strategy uses, the
//! band bookkeeping and the final safety clamp.
//!
//! **Timing.** The controller runs once per sample T. At the sample instant `t_k` it
//! reads the measurements `y_k`; the command `u_k` it computes takes effect at
//! `t_{k+1}` and holds until `t_{k+2}` (a zero-order hold with one sample of computation
//! delay, as on real hardware and in a co-simulation master that exchanges values at
//! communication points). Over `[t_k, t_{k+1}]` the pump still follows `u_{k−1}`.
//!
//! The MPC must therefore predict from the state at `t_{k+1}`, and this is where that
//! state comes from:
//!
//! * `eso_mpc`, `ga_eso_mpc`: the ESO is in prediction form; updated with `y_k` and the
//!   command in force `u_{k−1}`, its estimates already refer to `t_{k+1}`;
//! * `mpc`: the measured pressure, the measured position and the finite-difference
//!   velocity at `t_k` are propagated one sample through the discretized model with
//!   `u_{k−1}` applied and no disturbance;
//! * `pid`: classical feedback on the measurement at `t_k`, no propagation.
//!
//! **Estimates per strategy.**
//!
//! | strategy | velocity | pressure | disturbance |
//! |---|---|---|---|
//! | `pid`, `mpc` | finite difference of the measured position through a first-order low-pass of time constant τ_v | measured | 0 |
//! | `eso_mpc`, `ga_eso_mpc` | ESO | ESO | ESO |
//!
//! The low-pass is `v_f ← v_f + (1 − e^{−T/τ_v})·((x_k − x_{k−1})/T − v_f)`.
//!
//! **Band flag.** The hard lower pressure bound applies once the pressure (the one the
//! strategy uses) has entered `[band_lower, band_upper]·p_ref`; the flag clears when the
//! reference moves by more than 1 % from the value it had when the flag was last
//! cleared, so a slow reference ramp also clears it at every 1 % of change.
//!
//! **Start.** The controller starts in equilibrium at its first sample. When the
//! measured pump speed is there (`pump_speed` ≥ 0: every servo drive reports it) that
//! speed is the command in force, and the observer's velocity is the one it passes at
//! the measured pressure, so nothing jumps. The command reported before the first sample
//! comes from the pump speed seen during initialization; the first sample starts again
//! from its own measurements, which a master has made consistent by then. When it is not, the command in force is
//! `initial_command`, which may be far from the truth (0 while the pump turns at
//! 650 rpm); the velocity derived from it is then only a guess, so the position
//! observer runs twice as fast for the first 100 ms ([`Eso::reset_unsure`]).
//!
//! **Fallback.** The MPC strategies keep the PID law tracking their commands
//! ([`Pid::track`]). A sample whose QP no solver solves takes the PID's command,
//! continuing from the MPC's last one without a bump.
//!
//! **Moving slides and references.** The MPC's prediction holds the observer's
//! acceleration when it is significant (above 0.02 m/s², `ACCELERATION_NOISE`, shrunk by it, so
//! noise does not rock a steady slide), rather than assuming a constant velocity. The
//! reference over the horizon is the built-in profile's own future
//! ([`Controller::sample_previewed`]) or, for an external reference, its last rate of
//! change extrapolated when the last two changes agree within 10 % (a ramp; a step is
//! held, not extrapolated).
//!
//! **Safety.** Every command is finite, within `[u_min, u_max]` and within `Δu_max` of the
//! previous one; if a measurement is not finite the previous command is repeated.

use nalgebra::Vector3;

use super::eso::{Eso, EsoParams};
use super::model::{ModelParams, discretize};
use super::mpc::{Mpc, MpcInput, MpcParams, QpSolver, SolverStatus};
use super::pid::{Pid, PidParams};

/// The relative reference change that clears the band flag (the MPC's `SAME_LEVEL`).
const REFERENCE_CHANGE: f64 = super::mpc::SAME_LEVEL;

/// Acceleration estimates below this are taken as noise, m/s² (module docs).
const ACCELERATION_NOISE: f64 = 0.02;

/// The control strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// PID with feedforward.
    Pid,
    /// MPC with finite-difference velocity and no disturbance estimate (the paper's baseline).
    Mpc,
    /// MPC fed by the ESO's velocity, pressure and disturbance.
    EsoMpc,
    /// Same algorithm as `EsoMpc`; the FMI layer gives it the GA-tuned weights.
    GaEsoMpc,
}

impl Strategy {
    /// All strategies, in the order of their index.
    pub const ALL: [Strategy; 4] = [
        Strategy::Pid,
        Strategy::Mpc,
        Strategy::EsoMpc,
        Strategy::GaEsoMpc,
    ];

    /// The name used in SPEC and at the interface: `pid`, `mpc`, `eso_mpc`, `ga_eso_mpc`.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Pid => "pid",
            Strategy::Mpc => "mpc",
            Strategy::EsoMpc => "eso_mpc",
            Strategy::GaEsoMpc => "ga_eso_mpc",
        }
    }

    /// The strategy called `name` (see [`Strategy::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The `strategy` parameter's value of this strategy ([`crate::codes::strategy`]).
    pub fn code(self) -> i32 {
        use crate::codes::strategy;
        match self {
            Strategy::Pid => strategy::PID,
            Strategy::Mpc => strategy::MPC,
            Strategy::EsoMpc => strategy::ESO_MPC,
            Strategy::GaEsoMpc => strategy::GA_ESO_MPC,
        }
    }

    /// The strategy whose [`code`](Self::code) is `code`.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.code() == code)
    }

    /// Whether the strategy uses the ESO's estimates.
    pub fn uses_eso(self) -> bool {
        matches!(self, Strategy::EsoMpc | Strategy::GaEsoMpc)
    }
}

/// Everything the controller is configured with.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerParams {
    /// Which algorithm computes the command.
    pub strategy: Strategy,
    /// Sample time T, s.
    pub sample_time: f64,
    /// Prediction model (also the feedforward's parameters).
    pub model: ModelParams,
    /// ESO bandwidths.
    pub eso: EsoParams,
    /// MPC tuning and the speed limits shared by all strategies.
    pub mpc: MpcParams,
    /// PID gains.
    pub pid: PidParams,
    /// Time constant τ_v of the low-pass on the finite-difference velocity (`mpc`, `pid`), s.
    pub velocity_filter: f64,
}

impl Default for ControllerParams {
    /// `eso_mpc`, T = 1 ms, the component defaults, τ_v = 10 ms.
    ///
    /// τ_v = 10 ms: the finite difference of 5 µm position noise at 1 kHz has a standard
    /// deviation of √2·5 µm / 1 ms = 7 mm/s; the low-pass (`β = 1 − e^{−T/τ_v} = 0.095`)
    /// brings it to `σ_x β/T · √(2/(2 − β)) = 0.49 mm/s` at a lag of 10 ms.
    fn default() -> Self {
        Self {
            strategy: Strategy::EsoMpc,
            sample_time: 1e-3,
            model: ModelParams::default(),
            eso: EsoParams::default(),
            mpc: MpcParams::default(),
            pid: PidParams::default(),
            velocity_filter: 0.01,
        }
    }
}

/// The weights and bandwidths `ga_eso_mpc` runs with in place of the hand-set ones of
/// [`ControllerParams`] (the GA's results; the FMU ships them as the `tuned_*` start values).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TunedWeights {
    /// Q, per bar².
    pub weight_q: f64,
    /// S, per rpm².
    pub weight_s: f64,
    /// R, per rpm².
    pub weight_r: f64,
    /// ρ, per bar².
    pub weight_rho: f64,
    /// The ESO's bandwidths.
    pub eso: EsoParams,
}

impl TunedWeights {
    /// `params` with these weights and bandwidths in place of its own.
    pub fn applied_to(&self, params: &ControllerParams) -> ControllerParams {
        let mut p = params.clone();
        p.mpc.weight_q = self.weight_q;
        p.mpc.weight_s = self.weight_s;
        p.mpc.weight_r = self.weight_r;
        p.mpc.weight_rho = self.weight_rho;
        p.eso = self.eso;
        p
    }
}

/// The inputs of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements {
    /// Pressure reference, Pa.
    pub pressure_ref: f64,
    /// Measured load pressure, Pa.
    pub pressure: f64,
    /// Measured piston position, m.
    pub position: f64,
    /// Measured pump speed, rpm, from the servo drive; NaN or negative when it is not
    /// measured (module docs, "Start").
    pub pump_speed: f64,
}

impl Measurements {
    /// The measured pump speed, if there is one.
    pub fn measured_pump_speed(&self) -> Option<f64> {
        (self.pump_speed.is_finite() && self.pump_speed >= 0.0).then_some(self.pump_speed)
    }
}

/// The estimates a sample works from, handed to a command law of
/// [`Controller::sample_commanded`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates {
    /// Position, m (the ESO's slide position estimate, or the measurement without ESO).
    pub position: f64,
    /// Velocity, m/s.
    pub velocity: f64,
    /// Pressure, Pa.
    pub pressure: f64,
    /// Disturbance on the pressure equation, Pa/s (0 without ESO).
    pub disturbance: f64,
    /// The command in force u_{k−1}, rpm.
    pub command: f64,
}

/// The outputs of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Pump speed command, rpm.
    pub pump_speed: f64,
    /// Velocity estimate the strategy used, m/s.
    pub velocity_estimate: f64,
    /// Disturbance estimate on the pressure equation, Pa/s (0 without ESO).
    pub disturbance_estimate: f64,
    /// Pressure estimate the strategy used, Pa (measured without ESO; the ESO's for the
    /// next sample instant with it).
    pub pressure_estimate: f64,
    /// How the command was obtained.
    pub status: SolverStatus,
    /// Solver iterations (0 for the PID).
    pub iterations: u32,
    /// The QP solver whose solution gave the command (`None`: PID or fallback).
    pub solved_by: Option<QpSolver>,
}

/// The controller: one strategy with its estimators and memory. Allocation-free per sample.
#[derive(Debug)]
pub struct Controller {
    /// Configuration.
    params: ControllerParams,
    /// The MPC (built for every strategy so that all share the limits' validation).
    mpc: Mpc,
    /// The ESO.
    eso: Eso,
    /// The PID.
    pid: Pid,
    /// Gain `1 − e^{−T/τ_v}` of the velocity low-pass.
    velocity_gain: f64,
    /// The command in force (u_{k−1}), rpm.
    u_prev: f64,
    /// Previous measured position, m.
    last_position: f64,
    /// Filtered finite-difference velocity, m/s.
    velocity: f64,
    /// Reference at the last band-flag reset, Pa.
    anchor_ref: f64,
    /// Reference of the previous sample, Pa (NaN before the first).
    last_ref: f64,
    /// The previous sample's reference change, Pa (NaN before there is one).
    last_ref_change: f64,
    /// Whether the last reset took the pump speed from a measurement.
    seeded: bool,
    /// Whether no sample has run since the last reset.
    fresh: bool,
    /// Whether the pressure has entered the band since then.
    in_band: bool,
    /// The last command (repeated when a measurement is not finite).
    last: Command,
    /// Whether `reset` has run.
    started: bool,
    /// The slide's velocity (m/s) and acceleration (m/s²) for the next sample only
    /// ([`Controller::drive_with_slide`]).
    slide: Option<(f64, f64)>,
}

impl Controller {
    /// Validates the parameters and builds the components.
    pub fn new(params: ControllerParams) -> Result<Self, String> {
        let ts = params.sample_time;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(format!("sample_time must be finite and > 0, got {ts}"));
        }
        let tau = params.velocity_filter;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(format!(
                "velocity_filter must be finite and >= 0, got {tau}"
            ));
        }
        params.model.validate()?;
        params.eso.validate(ts)?;
        params.pid.validate()?;
        let mpc = Mpc::new(params.mpc.clone(), params.model.clone(), ts)?;
        let eso = Eso::new(params.eso, &params.model, ts);
        let pid = Pid::new(params.pid, ts);
        let velocity_gain = if tau > 0.0 {
            1.0 - (-ts / tau).exp()
        } else {
            1.0
        };
        let u0 = params.mpc.speed_min;
        let status = Self::idle_status(params.strategy);
        Ok(Self {
            mpc,
            eso,
            pid,
            velocity_gain,
            u_prev: u0,
            last_position: 0.0,
            velocity: 0.0,
            anchor_ref: 0.0,
            last_ref: f64::NAN,
            last_ref_change: f64::NAN,
            seeded: false,
            fresh: true,
            in_band: false,
            last: Command {
                pump_speed: u0,
                velocity_estimate: 0.0,
                disturbance_estimate: 0.0,
                pressure_estimate: 0.0,
                status,
                iterations: 0,
                solved_by: None,
            },
            started: false,
            slide: None,
            params,
        })
    }

    /// The status reported before the first solve.
    fn idle_status(strategy: Strategy) -> SolverStatus {
        match strategy {
            Strategy::Pid => SolverStatus::NotUsed,
            _ => SolverStatus::Solved,
        }
    }

    /// The configuration.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Sets the lowest speed u_min (rpm) of every strategy and of the final clamp
    /// ([`Mpc::set_speed_min`]); a value not below `speed_max` is ignored.
    pub fn set_speed_min(&mut self, speed_min: f64) {
        if speed_min.is_finite() && speed_min < self.params.mpc.speed_max {
            self.params.mpc.speed_min = speed_min;
            self.mpc.set_speed_min(speed_min);
        }
    }

    /// The MPC (for diagnostics: its last plan and solver status).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// The ESO (for diagnostics).
    pub fn eso(&self) -> &Eso {
        &self.eso
    }

    /// The last command returned (or the initial one after `reset`).
    pub fn last_command(&self) -> &Command {
        &self.last
    }

    /// Starts in equilibrium: the estimates from the measurements, the command in force
    /// the measured pump speed when there is one, else `initial_speed` (rpm), clamped
    /// to the limits, and the velocity that this speed passes at the measured pressure,
    /// `v = (u D_p/60 + C_t p)/A_p` (≈ 0 for a stopped pump).
    ///
    /// Non-finite measurements are taken as 0.
    pub fn reset(&mut self, m: &Measurements, initial_speed: f64) {
        let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
        let (lo, hi, _) = self.params.mpc.limits();
        let measured = m.measured_pump_speed();
        let u0 = match measured.or(initial_speed.is_finite().then_some(initial_speed)) {
            Some(u) => u.clamp(lo, hi),
            None => lo,
        };
        self.seeded = measured.is_some();
        self.fresh = true;
        self.last_ref = f64::NAN;
        self.last_ref_change = f64::NAN;
        let p = finite_or_zero(m.pressure);
        let x = finite_or_zero(m.position);
        let md = &self.params.model;
        let v0 = (u0 * md.pump_displacement / 60.0 + md.leakage_coefficient * p) / md.piston_area;
        self.u_prev = u0;
        let slide = self.params.model.slide_position(x, p);
        if self.seeded {
            self.eso.reset(slide, v0, p);
        } else {
            self.eso.reset_unsure(slide, v0, p);
        }
        self.pid.reset();
        self.last_position = x;
        self.velocity = v0;
        self.anchor_ref = finite_or_zero(m.pressure_ref).max(0.0);
        self.in_band = false;
        self.last = Command {
            pump_speed: u0,
            velocity_estimate: v0,
            disturbance_estimate: 0.0,
            pressure_estimate: p,
            status: Self::idle_status(self.params.strategy),
            iterations: 0,
            solved_by: None,
        };
        self.started = true;
    }

    /// Everything the controller carries from one sample to the next, as reals (for
    /// saved FMU states): its own memory, then the ESO's, the PID's and the MPC's.
    pub fn memory(&self) -> Vec<f64> {
        let l = &self.last;
        let mut m = vec![
            self.u_prev,
            self.last_position,
            self.velocity,
            self.anchor_ref,
            f64::from(u8::from(self.in_band)),
            f64::from(u8::from(self.started)),
            l.pump_speed,
            l.velocity_estimate,
            l.disturbance_estimate,
            l.pressure_estimate,
            f64::from(l.status.code()),
            f64::from(l.iterations),
            f64::from(l.solved_by.map_or(0, QpSolver::code)),
            self.last_ref,
            self.last_ref_change,
            f64::from(u8::from(self.seeded)),
            f64::from(u8::from(self.fresh)),
        ];
        m.extend(self.eso.memory());
        m.extend(self.pid.memory());
        m.extend(self.mpc.memory());
        m
    }

    /// Restores what [`Controller::memory`] returned, for a controller built with the
    /// same parameters.
    pub fn set_memory(&mut self, m: &[f64]) -> Result<(), String> {
        let own = 17;
        if m.len() < own + 9 {
            return Err(format!("the controller memory has {} values, fewer than {}", m.len(), own + 9));
        }
        let status = match m[10] as u8 {
            0 => SolverStatus::Solved,
            1 => SolverStatus::AlmostSolved,
            2 => SolverStatus::Fallback,
            _ => SolverStatus::NotUsed,
        };
        self.mpc.set_memory(&m[own + 9..])?;
        self.u_prev = m[0];
        self.last_position = m[1];
        self.velocity = m[2];
        self.anchor_ref = m[3];
        self.in_band = m[4] != 0.0;
        self.started = m[5] != 0.0;
        self.last = Command {
            pump_speed: m[6],
            velocity_estimate: m[7],
            disturbance_estimate: m[8],
            pressure_estimate: m[9],
            status,
            iterations: m[11] as u32,
            solved_by: QpSolver::from_code(m[12] as u8),
        };
        self.last_ref = m[13];
        self.last_ref_change = m[14];
        self.seeded = m[15] != 0.0;
        self.fresh = m[16] != 0.0;
        self.eso.set_memory([m[17], m[18], m[19], m[20], m[21], m[22]]);
        self.pid.set_memory([m[23], m[24], m[25]]);
        Ok(())
    }

    /// The filtered finite-difference velocity of the measured position, m/s (τ_v), kept
    /// for every strategy: unlike the ESO's estimate it does not lag a stop by the
    /// observer's bandwidth.
    pub fn filtered_velocity(&self) -> f64 {
        self.velocity
    }

    /// For the next sample only: the cushion follows a slide of velocity `velocity`
    /// (m/s) and acceleration `acceleration` (m/s²), measured. The strategy's velocity
    /// (the MPC's v₀ and the feed-forward u_ss, the ESO's pressure drive) is then the
    /// slide's, and the MPCs predict with its acceleration, so that they anticipate a
    /// slide braking to BDC instead of learning it from the pressure. Non-finite values
    /// are ignored.
    pub fn drive_with_slide(&mut self, velocity: f64, acceleration: f64) {
        self.slide = (velocity.is_finite() && acceleration.is_finite()).then_some((velocity, acceleration));
    }

    /// Whether the pressure has entered the band since the last reference change.
    pub fn in_band(&self) -> bool {
        self.in_band
    }

    /// One sample (module docs) with the reference extrapolated over the horizon at
    /// its observed rate. Allocation-free.
    pub fn sample(&mut self, m: &Measurements) -> Command {
        self.sample_with(m, None)
    }

    /// One sample with the reference known ahead: `preview[i − 1]` is the reference at
    /// the MPC's predicted point i, i.e. `i + 1` samples after this one (Pa).
    /// Allocation-free.
    pub fn sample_previewed(&mut self, m: &Measurements, preview: &[f64]) -> Command {
        self.sample_with(m, Some(preview))
    }

    fn sample_with(&mut self, m: &Measurements, preview: Option<&[f64]>) -> Command {
        if !self.started || (self.fresh && m.measured_pump_speed().is_some()) {
            // Not started, or started before this sample's measurements: a master may pass
            // no values during initialization, or values of a system not yet consistent
            // (a pump speed computed before another component's slide velocity arrived).
            // The first sample starts from what it measures.
            let u = if self.started { self.u_prev } else { self.params.mpc.speed_min };
            self.reset(m, u);
        }
        self.fresh = false;
        if !(m.pressure_ref.is_finite() && m.pressure.is_finite() && m.position.is_finite()) {
            return self.last;
        }
        let ts = self.params.sample_time;
        let strategy = self.params.strategy;
        let p_ref = m.pressure_ref.max(0.0);

        if (p_ref - self.anchor_ref).abs() > REFERENCE_CHANGE * self.anchor_ref.abs() {
            self.in_band = false;
            self.anchor_ref = p_ref;
        }
        let reference_rate = self.reference_rate(p_ref);

        let (x, v, p, d, a) = self.observe(m);

        let mp = &self.params.mpc;
        if !self.in_band && p >= mp.band_lower * p_ref && p <= mp.band_upper * p_ref {
            self.in_band = true;
        }
        let u_ss = self.params.model.steady_speed(v, p_ref);

        let (u, status, iterations, solved_by) = if strategy == Strategy::Pid {
            let u = self.pid.update(p_ref, m.pressure, u_ss, self.u_prev, mp.limits());
            (u, SolverStatus::NotUsed, 0, None)
        } else {
            // The MPC predicts from the state at t_{k+1}: the ESO's estimates already
            // refer to it; the measured state is propagated one sample with the command
            // in force.
            let (x0, v0, p0) = if strategy.uses_eso() {
                (x, v, p)
            } else {
                let dm = discretize(&self.params.model, x, ts);
                let next = dm.a * Vector3::new(x, v, p) + dm.b * self.u_prev;
                (next[0], next[1], next[2])
            };
            let input = MpcInput {
                x_p: x0,
                v_p: v0,
                p_l: p0,
                disturbance: d,
                acceleration: a,
                u_prev: self.u_prev,
                p_ref: match preview {
                    Some(_) => p_ref,
                    None => p_ref + reference_rate * ts,
                },
                reference_rate,
                in_band: self.in_band,
            };
            let out = match preview {
                Some(future) => self.mpc.solve_previewed(&input, future),
                None => self.mpc.solve(&input),
            };
            self.pid.observe(m.pressure);
            if out.status == SolverStatus::Fallback {
                // No QP solution: the PID law, which has tracked every command, takes over.
                let u = self.pid.update_observed(p_ref, m.pressure, u_ss, self.u_prev, mp.limits());
                (u, out.status, out.iterations, None)
            } else {
                (out.u, out.status, out.iterations, out.solved_by)
            }
        };

        let (lo_lim, hi_lim, rate) = mp.limits();
        let (lo, hi) = rate_window(lo_lim, hi_lim, self.u_prev, rate);
        let u = if u.is_finite() { u } else { self.u_prev };
        let u = u.clamp(lo, hi);
        if strategy != Strategy::Pid {
            self.pid.track(p_ref, m.pressure, u_ss, u);
        }
        self.u_prev = u;
        self.last = Command {
            pump_speed: u,
            velocity_estimate: v,
            disturbance_estimate: d,
            pressure_estimate: p,
            status,
            iterations,
            solved_by,
        };
        self.last
    }

    /// Advances the estimators with this sample's measurements and returns the
    /// estimates the strategy works from: position, velocity, pressure, disturbance and
    /// (significant) acceleration (module docs, "Estimates per strategy").
    fn observe(&mut self, m: &Measurements) -> (f64, f64, f64, f64, f64) {
        let ts = self.params.sample_time;
        let raw_velocity = (m.position - self.last_position) / ts;
        self.velocity += self.velocity_gain * (raw_velocity - self.velocity);
        self.last_position = m.position;
        // A measured slide (`drive_with_slide`) holds for this sample only.
        let slide = self.slide.take();

        if self.params.strategy.uses_eso() {
            // The ESO follows the slide, not the piston (`ModelParams::slide_position`);
            // the baselines keep the paper's finite difference of the piston position.
            let position = self.params.model.slide_position(m.position, m.pressure);
            self.eso.update_driven(position, m.pressure, self.u_prev, slide.map(|s| s.0));
        }
        let (x, v, p, d, a) = if self.params.strategy.uses_eso() {
            (
                self.eso.position(),
                self.eso.velocity(),
                self.eso.pressure(),
                self.eso.disturbance(),
                significant_acceleration(self.eso.acceleration()),
            )
        } else {
            (m.position, self.velocity, m.pressure, 0.0, 0.0)
        };
        match slide {
            Some((v_s, a_s)) => (x, v_s, p, d, significant_acceleration(a_s)),
            None => (x, v, p, d, a),
        }
    }

    /// One sample whose command comes from `law` instead of the strategy's pressure
    /// law: the stroke sequencer's position loop outside the draw. Everything else
    /// runs as in [`sample`](Self::sample): the estimators advance, the command is
    /// clamped to the limits and the rate limit, and the PID and the MPC (incremental
    /// from the command in force) follow it, so that the pressure law can take over at
    /// any sample without a bump. `law` gets the estimates and the command in force
    /// (rpm) and returns a speed in rpm; the status is [`SolverStatus::NotUsed`].
    /// Allocation-free.
    pub fn sample_commanded(&mut self, m: &Measurements, law: impl FnOnce(&Estimates) -> f64) -> Command {
        if !self.started || (self.fresh && m.measured_pump_speed().is_some()) {
            let u = if self.started { self.u_prev } else { self.params.mpc.speed_min };
            self.reset(m, u);
        }
        self.fresh = false;
        if !(m.pressure_ref.is_finite() && m.pressure.is_finite() && m.position.is_finite()) {
            return self.last;
        }
        let p_ref = m.pressure_ref.max(0.0);
        if (p_ref - self.anchor_ref).abs() > REFERENCE_CHANGE * self.anchor_ref.abs() {
            self.in_band = false;
            self.anchor_ref = p_ref;
        }
        // Kept current so that the extrapolation starts from this sample's reference.
        self.reference_rate(p_ref);
        let (x, v, p, d, _) = self.observe(m);
        let mp = &self.params.mpc;
        if !self.in_band && p >= mp.band_lower * p_ref && p <= mp.band_upper * p_ref {
            self.in_band = true;
        }
        let u_ss = self.params.model.steady_speed(v, p_ref);
        let u = law(&Estimates { position: x, velocity: v, pressure: p, disturbance: d, command: self.u_prev });
        let (lo_lim, hi_lim, rate) = mp.limits();
        let (lo, hi) = rate_window(lo_lim, hi_lim, self.u_prev, rate);
        let u = if u.is_finite() { u } else { self.u_prev };
        let u = u.clamp(lo, hi);
        self.pid.observe(m.pressure);
        self.pid.track(p_ref, m.pressure, u_ss, u);
        self.u_prev = u;
        self.last = Command {
            pump_speed: u,
            velocity_estimate: v,
            disturbance_estimate: d,
            pressure_estimate: p,
            status: SolverStatus::NotUsed,
            iterations: 0,
            solved_by: None,
        };
        self.last
    }

    /// The rate at which the reference is changing, Pa/s, for extrapolating it over the
    /// horizon when no preview is given: the last change per sample when it repeats the
    /// one before within 10 % (a ramp), else 0 (a hold, or a step, which is not a rate).
    fn reference_rate(&mut self, p_ref: f64) -> f64 {
        let change = p_ref - self.last_ref;
        let previous = self.last_ref_change;
        self.last_ref = p_ref;
        self.last_ref_change = change;
        if change.is_finite() && previous.is_finite() && change != 0.0 && (change - previous).abs() <= 0.1 * change.abs() {
            change / self.params.sample_time
        } else {
            0.0
        }
    }
}

/// The commands allowed after `u_prev` (rpm): within the speed range `[lo, hi]` and
/// within `rate` of `u_prev`, the rate limit first. A command in force outside the range
/// (the stroke sequencer's position loop may run below the draw's lowest speed when the
/// draw begins) is brought into it at the rate limit, never in one jump.
pub fn rate_window(lo: f64, hi: f64, u_prev: f64, rate: f64) -> (f64, f64) {
    let (down, up) = (u_prev - rate, u_prev + rate);
    (lo.clamp(down, up), hi.clamp(down, up))
}

/// The observer's acceleration estimate with its noise taken out (module docs,
/// "Moving slides"): shrunk toward zero by [`ACCELERATION_NOISE`], so that a resting
/// or steadily moving slide is predicted at constant velocity.
fn significant_acceleration(a: f64) -> f64 {
    a.signum() * (a.abs() - ACCELERATION_NOISE).max(0.0)
}
