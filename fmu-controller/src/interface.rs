//! The controller as an FMI model: its variable table and the sampled glue. The
//! controller computes once per `sample_time` from the inputs present at the start of
//! the step; its outputs hold until the next sample (zero-order hold, one sample of
//! computation delay). No control algorithm here.

use fmi2::state::{StateReader, StateWriter};
use fmi2::units::*;
use fmi2::{DefaultExperiment, EnumType, Model, ModelInfo, Variable};

use crate::control::mpc::{DEFAULT_BAND_L1, DEFAULT_HARD_L1};
use crate::control::{
    Command, Controller, ControllerParams, EsoParams, InputPenalty, Measurements, ModelParams, MpcParams, PidParams,
    QpSolver, Strategy,
};

use crate::codes::{input_penalty as penalty, qp_solver, ref_profile as reference, strategy};

/// The die cushion pressure controller with its interface state. The fields hold SI
/// values (rad/s for speeds), as the layer converts at the interface; `params()` turns
/// them into the control code's units (rpm, rpm/bar).
#[derive(Default)]
pub struct DieCushionController {
    strategy: i32,
    sample_time: f64,
    prediction_horizon: i32,
    control_horizon: i32,
    weight_q: f64,
    weight_r: f64,
    weight_s: f64,
    weight_rho: f64,
    weight_band_l1: f64,
    weight_hard: f64,
    tuned_weight_q: f64,
    tuned_weight_s: f64,
    tuned_weight_r: f64,
    tuned_weight_rho: f64,
    tuned_eso_position_bandwidth: f64,
    tuned_eso_pressure_bandwidth: f64,
    input_penalty: i32,
    speed_min: f64,
    speed_max: f64,
    rate_limit: f64,
    band_lower: f64,
    band_upper: f64,
    hard_upper: f64,
    hard_lower: f64,
    max_iterations: i32,
    qp_solver: i32,
    eso_position_bandwidth: f64,
    eso_pressure_bandwidth: f64,
    velocity_filter: f64,
    /// PID gains in SI (rad/s per Pa, …).
    pid: PidParams,
    model: ModelParams,
    ref_profile: i32,
    ref_initial: f64,
    ref_step_time: f64,
    ref_step_value: f64,
    ref_ramp_duration: f64,
    ref_level2_time: f64,
    ref_level2_value: f64,
    ref_level3_time: f64,
    ref_level3_value: f64,
    initial_command: f64,
    // Inputs, SI.
    pressure_ref: f64,
    pressure: f64,
    position: f64,
    pump_speed: f64,
    /// The built-in reference over the MPC's horizon, Pa (sized at initialization).
    preview: Vec<f64>,
    // Run state.
    controller: Option<Controller>,
    start_time: f64,
    samples_done: u64,
    reference_used: f64,
    out: Outputs,
    /// Consecutive samples with the command at `speed_max` and the pressure above the
    /// hard upper bound, and the pressure when they began (see `watch_capacity`); with
    /// the flag and the message below, only for the log, so not part of a saved state.
    saturated_samples: u32,
    saturated_from: f64,
    capacity_warned: bool,
    warning: Option<String>,
}

/// The outputs of the last sample, as the interface reports them (SI, speeds in rad/s).
#[derive(Clone, Copy, Debug, Default)]
struct Outputs {
    pump_speed: f64,
    velocity: f64,
    disturbance: f64,
    pressure: f64,
    status: i32,
    iterations: i32,
    solved_by: i32,
}

impl From<&Command> for Outputs {
    fn from(c: &Command) -> Self {
        Outputs {
            pump_speed: c.pump_speed * RPM.factor,
            velocity: c.velocity_estimate,
            disturbance: c.disturbance_estimate,
            pressure: c.pressure_estimate,
            status: i32::from(c.status.code()),
            iterations: i32::try_from(c.iterations).unwrap_or(i32::MAX),
            solved_by: i32::from(c.solved_by.map_or(0, QpSolver::code)),
        }
    }
}

impl DieCushionController {
    fn strategy(&self) -> Strategy {
        Strategy::ALL.get((self.strategy - 1) as usize).copied().unwrap_or(Strategy::EsoMpc)
    }

    /// The configuration the interface values describe.
    pub fn params(&self) -> ControllerParams {
        self.params_with(self.strategy() == Strategy::GaEsoMpc)
    }

    /// The configuration with the tuned weights and bandwidths (`tuned`) or the hand-set ones.
    fn params_with(&self, tuned: bool) -> ControllerParams {
        let strategy = self.strategy();
        let (q, s, r, rho, eso_x, eso_p) = if tuned {
            (
                self.tuned_weight_q,
                self.tuned_weight_s,
                self.tuned_weight_r,
                self.tuned_weight_rho,
                self.tuned_eso_position_bandwidth,
                self.tuned_eso_pressure_bandwidth,
            )
        } else {
            (self.weight_q, self.weight_s, self.weight_r, self.weight_rho, self.eso_position_bandwidth, self.eso_pressure_bandwidth)
        };
        ControllerParams {
            strategy,
            sample_time: self.sample_time,
            model: self.model.clone(),
            eso: EsoParams { position_bandwidth: eso_x, pressure_bandwidth: eso_p },
            mpc: MpcParams {
                prediction_horizon: self.prediction_horizon.max(0) as usize,
                control_horizon: self.control_horizon.max(0) as usize,
                weight_q: q,
                weight_r: r,
                weight_s: s,
                weight_rho: rho,
                weight_band_l1: self.weight_band_l1,
                weight_hard: self.weight_hard,
                input_penalty: if self.input_penalty == penalty::ABSOLUTE {
                    InputPenalty::Absolute
                } else {
                    InputPenalty::Deviation
                },
                speed_min: self.speed_min / RPM.factor,
                speed_max: self.speed_max / RPM.factor,
                rate_limit: self.rate_limit / RPM.factor,
                band_lower: self.band_lower,
                band_upper: self.band_upper,
                hard_upper: self.hard_upper,
                hard_lower: self.hard_lower,
                max_iterations: self.max_iterations.max(0) as u32,
                qp_solver: if self.qp_solver == qp_solver::CLARABEL { QpSolver::Clarabel } else { QpSolver::ActiveSet },
            },
            pid: PidParams {
                kp: self.pid.kp / RPM_PER_BAR.factor,
                ki: self.pid.ki / RPM_PER_BAR_S.factor,
                kd: self.pid.kd / RPM_S_PER_BAR.factor,
                derivative_filter: self.pid.derivative_filter,
            },
            velocity_filter: self.velocity_filter,
        }
    }

    /// The pressure reference at time `t`, Pa.
    fn reference(&self, t: f64) -> f64 {
        if self.ref_profile == reference::EXTERNAL {
            return self.pressure_ref;
        }
        // A change at exactly its time must not miss its sample by rounding.
        let t = t + 1e-9 * self.sample_time.max(1e-300);
        let mut r = change(self.ref_initial, self.ref_step_value, t - self.ref_step_time, self.ref_ramp_duration);
        if self.ref_profile == reference::LEVELS {
            r = change(r, self.ref_level2_value, t - self.ref_level2_time, self.ref_ramp_duration);
            r = change(r, self.ref_level3_value, t - self.ref_level3_time, self.ref_ramp_duration);
        }
        r
    }

    fn measurements(&self, t: f64) -> Measurements {
        Measurements {
            pressure_ref: self.reference(t),
            pressure: self.pressure,
            position: self.position,
            pump_speed: self.pump_speed / RPM.factor,
        }
    }

    /// Warns once per run when the pump has run at `speed_max` for 50 ms (two samples at
    /// least) while the pressure stayed above the hard upper bound and did not fall: the
    /// pressure is then out of the controller's reach whatever the strategy, and the user
    /// should hear why rather than read it as overshoot. A pressure falling at full pump
    /// speed is a release the pump is winning.
    fn watch_capacity(&mut self, t: f64, m: &Measurements, c: &Command) {
        const WINDOW: f64 = 0.05;
        // More than the sensor noise (0.3 bar) can fake over the window.
        const FALL: f64 = 1e5;
        let speed_max = self.speed_max / RPM.factor;
        let saturated = c.pump_speed >= speed_max - 1e-6 * speed_max.abs().max(1.0);
        let above = m.pressure > self.hard_upper * m.pressure_ref;
        if !(saturated && above) {
            self.saturated_samples = 0;
            return;
        }
        if self.saturated_samples == 0 {
            self.saturated_from = m.pressure;
        }
        self.saturated_samples = self.saturated_samples.saturating_add(1);
        let lasted = f64::from(self.saturated_samples - 1) * self.sample_time;
        if self.capacity_warned || self.saturated_samples < 2 || lasted < WINDOW {
            return;
        }
        if m.pressure < self.saturated_from - FALL {
            // Falling: start a new window from here.
            self.saturated_samples = 0;
            return;
        }
        self.capacity_warned = true;
        let Some(controller) = &self.controller else { return };
        let needed = controller.params().model.steady_speed(c.velocity_estimate, m.pressure_ref);
        let bar = crate::control::model::PA_PER_BAR;
        let what = format!(
            "at t = {t:.3} s the pump has run at speed_max = {speed_max:.0} rpm for {:.0} ms while the pressure, \
             {:.1} bar, stayed above {:.1} % of the reference, {:.1} bar, without falling",
            lasted * 1e3,
            m.pressure / bar,
            self.hard_upper * 100.0,
            m.pressure_ref / bar,
        );
        let why = if needed > speed_max {
            format!(
                "the slide (≈ {:.1} mm/s) displaces more oil than the pump takes at speed_max (holding the \
                 reference needs ≈ {needed:.0} rpm), which no strategy can hold. Raise speed_max if the drive \
                 allows it, or slow the slide.",
                c.velocity_estimate * 1e3
            )
        } else {
            format!(
                "the model says ≈ {needed:.0} rpm would hold the reference at the estimated slide speed \
                 (≈ {:.1} mm/s), so the pump takes less oil than the model expects: check the pump_speed the \
                 drive reaches and the model_* parameters against the plant.",
                c.velocity_estimate * 1e3
            )
        };
        self.warning = Some(format!("{what}: {why}"));
    }
}

/// A reference that moves from `from` to `to` starting `since` seconds ago, linearly
/// over `duration` (a step when `duration` is 0).
fn change(from: f64, to: f64, since: f64, duration: f64) -> f64 {
    if since < 0.0 {
        from
    } else if since >= duration {
        to
    } else {
        from + (to - from) * since / duration
    }
}

static STRATEGY: EnumType = EnumType {
    name: "Strategy",
    description: "Control strategy",
    items: &[
        ("pid", "PID with feedforward"),
        ("mpc", "MPC with finite-difference velocity"),
        ("eso_mpc", "MPC fed by the ESO"),
        ("ga_eso_mpc", "eso_mpc with the tuned weights"),
    ],
};

static REF_PROFILE: EnumType = EnumType {
    name: "ReferenceProfile",
    description: "Source of the pressure reference",
    items: &[
        ("external", "the pressure_ref input"),
        ("step", "ref_initial, then ref_step_value from ref_step_time (ramped over ref_ramp_duration)"),
        ("levels", "the step, then ref_level2_value from ref_level2_time and ref_level3_value from ref_level3_time (each ramped)"),
    ],
};

static INPUT_PENALTY: EnumType = EnumType {
    name: "InputPenalty",
    description: "What the S term of the MPC cost penalizes",
    items: &[("deviation", "S (u - u_ss)^2, u_ss holds the reference"), ("absolute", "S u^2, the paper's form")],
};

static QP_SOLVER: EnumType = EnumType {
    name: "QpSolver",
    description: "Solver of the MPC's quadratic program",
    items: &[
        ("active_set", "dense dual active-set solver, Clarabel when it fails"),
        ("clarabel", "Clarabel's interior-point method alone"),
    ],
};

type V = Variable<DieCushionController>;

static VARIABLES: &[V] = &[
    // Inputs.
    V::input("pressure_ref", &BAR, 10.0, "Pressure reference (used when ref_profile = external)", |m| m.pressure_ref, |m, v| m.pressure_ref = v),
    V::input("pressure", &BAR, 10.0, "Measured cushion pressure", |m| m.pressure, |m, v| m.pressure = v),
    V::input("position", &M, 0.0, "Measured piston position", |m| m.position, |m, v| m.position = v),
    V::input("pump_speed", &RPM, -1.0, "Measured pump speed from the servo drive (optional: negative = not connected; then the controller starts from initial_command)", |m| m.pump_speed, |m, v| m.pump_speed = v),
    // Outputs.
    V::output("pump_speed_cmd", &RPM, "Pump speed command to the servo drive", |m| m.out.pump_speed).discrete(),
    V::output("velocity_estimate", &M_PER_S, "Piston velocity estimate used by the strategy", |m| m.out.velocity).discrete(),
    V::output("disturbance_estimate", &BAR_PER_S, "Total disturbance on the pressure equation (ESO; 0 otherwise)", |m| m.out.disturbance).discrete(),
    V::output("pressure_estimate", &BAR, "Pressure the strategy works from (ESO estimate or measurement)", |m| m.out.pressure).discrete(),
    V::output("pressure_reference", &BAR, "Pressure reference of the last sample", |m| m.reference_used).discrete(),
    V::integer_output("solver_status", "0 solved, 1 almost solved, 2 fallback after a solver failure, 3 no solver (pid)", |m| m.out.status),
    V::integer_output("solver_iterations", "Iterations of the QP solver that gave the last command (active-set steps or interior-point iterations)", |m| m.out.iterations),
    V::integer_output("qp_solver_used", "QP solver that gave the last command: 0 none (pid or fallback), 1 active set, 2 Clarabel", |m| m.out.solved_by),
    // Strategy and timing.
    V::enum_parameter("strategy", &STRATEGY, strategy::GA_ESO_MPC, "Control strategy", |m| m.strategy, |m, v| m.strategy = v),
    V::parameter("sample_time", &S, 1e-3, "Controller sample time T_s", |m| m.sample_time, |m, v| m.sample_time = v).range(1e-5, 0.1),
    V::parameter("initial_command", &RPM, 0.0, "Pump speed command before the first sample when pump_speed is not connected", |m| m.initial_command, |m, v| m.initial_command = v),
    // Reference.
    V::enum_parameter("ref_profile", &REF_PROFILE, reference::STEP, "Source of the pressure reference", |m| m.ref_profile, |m, v| m.ref_profile = v),
    V::parameter("ref_initial", &BAR, 10.0, "Reference before the step", |m| m.ref_initial, |m, v| m.ref_initial = v).range(0.0, 400.0),
    V::parameter("ref_step_time", &S, 1.0, "Time of the reference step", |m| m.ref_step_time, |m, v| m.ref_step_time = v),
    V::parameter("ref_step_value", &BAR, 100.0, "Reference after the step", |m| m.ref_step_value, |m, v| m.ref_step_value = v).range(0.0, 400.0),
    V::parameter("ref_ramp_duration", &S, 0.0, "Duration of each reference change (0: a step)", |m| m.ref_ramp_duration, |m, v| m.ref_ramp_duration = v).range(0.0, 100.0),
    V::parameter("ref_level2_time", &S, 1.6, "Time of the second level (ref_profile = levels)", |m| m.ref_level2_time, |m, v| m.ref_level2_time = v),
    V::parameter("ref_level2_value", &BAR, 150.0, "Second level (ref_profile = levels)", |m| m.ref_level2_value, |m, v| m.ref_level2_value = v).range(0.0, 400.0),
    V::parameter("ref_level3_time", &S, 2.2, "Time of the third level (ref_profile = levels)", |m| m.ref_level3_time, |m, v| m.ref_level3_time = v),
    V::parameter("ref_level3_value", &BAR, 80.0, "Third level (ref_profile = levels)", |m| m.ref_level3_value, |m, v| m.ref_level3_value = v).range(0.0, 400.0),
    // MPC.
    V::integer_parameter("prediction_horizon", 30, "Prediction horizon H_p, samples", |m| m.prediction_horizon, |m, v| m.prediction_horizon = v).integer_range(1, 200),
    V::integer_parameter("control_horizon", 5, "Control horizon H_c, samples (<= H_p)", |m| m.control_horizon, |m, v| m.control_horizon = v).integer_range(1, 50),
    V::parameter("weight_q", &ONE, 100.0, "Pressure tracking weight Q, per bar^2 (mpc, eso_mpc)", |m| m.weight_q, |m, v| m.weight_q = v).min(0.0),
    V::parameter("weight_r", &ONE, 1.0, "Speed increment weight R, per rpm^2", |m| m.weight_r, |m, v| m.weight_r = v).min(0.0),
    V::parameter("weight_s", &ONE, 0.01, "Speed weight S, per rpm^2 (mpc, eso_mpc)", |m| m.weight_s, |m, v| m.weight_s = v).min(0.0),
    V::parameter("weight_rho", &ONE, 1000.0, "Quadratic weight rho of the pressure bounds' slacks, per bar^2", |m| m.weight_rho, |m, v| m.weight_rho = v).min(0.0),
    V::parameter("weight_band_l1", &ONE, DEFAULT_BAND_L1, "L1 weight of the soft band's slack, per bar", |m| m.weight_band_l1, |m, v| m.weight_band_l1 = v).min(0.0),
    V::parameter("weight_hard", &ONE, DEFAULT_HARD_L1, "L1 (exact) weight of the hard pressure bounds' slack, per bar", |m| m.weight_hard, |m, v| m.weight_hard = v).min(0.0),
    V::parameter("tuned_weight_q", &ONE, 107.87723666192711, "Q of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_weight_q, |m, v| m.tuned_weight_q = v).min(0.0),
    V::parameter("tuned_weight_s", &ONE, 0.0, "S of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_weight_s, |m, v| m.tuned_weight_s = v).min(0.0),
    V::parameter("tuned_weight_r", &ONE, 0.0, "R of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_weight_r, |m, v| m.tuned_weight_r = v).min(0.0),
    V::parameter("tuned_weight_rho", &ONE, 6667.157879027796, "rho of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_weight_rho, |m, v| m.tuned_weight_rho = v).min(0.0),
    V::parameter("tuned_eso_position_bandwidth", &RAD_PER_S, 26.971227253720283, "omega_x of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_eso_position_bandwidth, |m, v| m.tuned_eso_position_bandwidth = v),
    V::parameter("tuned_eso_pressure_bandwidth", &RAD_PER_S, 38.31402348827603, "omega_p of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned_eso_pressure_bandwidth, |m, v| m.tuned_eso_pressure_bandwidth = v),
    V::enum_parameter("input_penalty", &INPUT_PENALTY, penalty::DEVIATION, "What the S term penalizes", |m| m.input_penalty, |m, v| m.input_penalty = v),
    V::enum_parameter("qp_solver", &QP_SOLVER, qp_solver::ACTIVE_SET, "Solver of the MPC's QP", |m| m.qp_solver, |m, v| m.qp_solver = v),
    V::integer_parameter("max_iterations", 50, "Iteration limit of Clarabel's interior-point method", |m| m.max_iterations, |m, v| m.max_iterations = v).integer_range(1, 1000),
    // Limits (Table 2 of the paper).
    V::parameter("speed_min", &RPM, 0.0, "Lowest pump speed command", |m| m.speed_min, |m, v| m.speed_min = v),
    V::parameter("speed_max", &RPM, 1500.0, "Highest pump speed command", |m| m.speed_max, |m, v| m.speed_max = v),
    V::parameter("rate_limit", &RPM, 100.0, "Largest change of the command per sample", |m| m.rate_limit, |m, v| m.rate_limit = v),
    V::parameter("band_lower", &ONE, 0.975, "Lower edge of the soft band, fraction of the reference", |m| m.band_lower, |m, v| m.band_lower = v),
    V::parameter("band_upper", &ONE, 1.025, "Upper edge of the soft band, fraction of the reference", |m| m.band_upper, |m, v| m.band_upper = v),
    V::parameter("hard_upper", &ONE, 1.075, "Hard upper pressure bound, fraction of the reference", |m| m.hard_upper, |m, v| m.hard_upper = v),
    V::parameter("hard_lower", &ONE, 0.95, "Hard lower pressure bound once in the band, fraction of the reference", |m| m.hard_lower, |m, v| m.hard_lower = v),
    // Observer and velocity.
    V::parameter("eso_position_bandwidth", &RAD_PER_S, 30.0, "Position observer bandwidth omega_x (poles at -omega_x)", |m| m.eso_position_bandwidth, |m, v| m.eso_position_bandwidth = v),
    V::parameter("eso_pressure_bandwidth", &RAD_PER_S, 50.0, "Pressure ESO bandwidth omega_p (poles at -omega_p)", |m| m.eso_pressure_bandwidth, |m, v| m.eso_pressure_bandwidth = v),
    V::parameter("velocity_filter", &S, 0.01, "Low-pass time constant of the finite-difference velocity (mpc, pid)", |m| m.velocity_filter, |m, v| m.velocity_filter = v),
    // PID.
    V::parameter("pid_kp", &RPM_PER_BAR, 63.77507449525153, "PID proportional gain (GA-tuned: tuning/pid.json)", |m| m.pid.kp, |m, v| m.pid.kp = v).min(0.0),
    V::parameter("pid_ki", &RPM_PER_BAR_S, 3370.1636497977815, "PID integral gain (GA-tuned: tuning/pid.json)", |m| m.pid.ki, |m, v| m.pid.ki = v).min(0.0),
    V::parameter("pid_kd", &RPM_S_PER_BAR, 0.0007587931082980381, "PID derivative gain (GA-tuned: tuning/pid.json)", |m| m.pid.kd, |m, v| m.pid.kd = v).min(0.0),
    V::parameter("pid_derivative_filter", &S, 0.005, "PID derivative filter time constant", |m| m.pid.derivative_filter, |m, v| m.pid.derivative_filter = v),
    // Prediction model (may differ from the plant: that is model mismatch).
    V::parameter("model_piston_area", &M2, 3.436e-3, "Prediction model: piston area A_p", |m| m.model.piston_area, |m, v| m.model.piston_area = v),
    V::parameter("model_stroke", &M, 0.2, "Prediction model: stroke L", |m| m.model.stroke, |m, v| m.model.stroke = v),
    V::parameter("model_dead_volume", &M3, 1e-4, "Prediction model: dead volume V_d", |m| m.model.dead_volume, |m, v| m.model.dead_volume = v),
    V::parameter("model_bulk_modulus", &PA, 0.8e9, "Prediction model: bulk modulus beta_e", |m| m.model.bulk_modulus, |m, v| m.model.bulk_modulus = v),
    V::parameter("model_pump_displacement", &CM3, 6.3, "Prediction model: pump displacement D_p per revolution", |m| m.model.pump_displacement, |m, v| m.model.pump_displacement = v),
    V::parameter("model_leakage_coefficient", &M3_PER_S_PA, 5e-13, "Prediction model: leakage coefficient C_t", |m| m.model.leakage_coefficient, |m, v| m.model.leakage_coefficient = v),
    V::parameter("model_contact_stiffness", &N_PER_M, 5e7, "Prediction model: slide-cushion contact stiffness K, in series with the oil (0: rigid)", |m| m.model.contact_stiffness, |m, v| m.model.contact_stiffness = v).min(0.0),
];

impl Model for DieCushionController {
    const INFO: ModelInfo = ModelInfo {
        model_name: "DieCushionController",
        model_identifier: "DieCushionController",
        description: "Die cushion pressure controller: ESO + constrained MPC (active-set QP solver, Clarabel fallback), plain MPC and PID baselines",
        version: env!("CARGO_PKG_VERSION"),
        author: "die-cushion-fmu developers",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 3.0, step_size: 1e-3 },
    };

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn documentation() -> &'static str {
        include_str!("documentation.html")
    }

    fn validate(&self) -> Result<(), String> {
        // The control code names its fields; the messages here name the interface
        // variables, which carry a prefix per component.
        let p = self.params();
        p.model.validate().map_err(|e| format!("model_{e}"))?;
        p.pid.validate().map_err(|e| e.replacen("PID ", "pid_", 1))?;
        // Both weight sets, the one the strategy leaves unused too: a bad value is refused
        // where it is set, not in a later run that switches strategy.
        for tuned in [false, true] {
            let set = self.params_with(tuned);
            let prefix = if tuned { "tuned_" } else { "" };
            set.eso.validate(set.sample_time).map_err(|e| format!("{prefix}eso_{e}"))?;
            set.mpc.validate().map_err(|e| {
                ["q", "s", "r", "rho"].iter().fold(e.to_string(), |e, w| {
                    let name = format!("weight_{w} ");
                    e.replacen(&name, &format!("{prefix}{name}"), 1)
                })
            })?;
        }
        Controller::new(p).map(|_| ())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let mut controller = Controller::new(self.params())?;
        let m = self.measurements(start_time);
        controller.reset(&m, self.initial_command / RPM.factor);
        self.preview = vec![0.0; controller.params().mpc.prediction_horizon];
        self.out = Outputs::from(controller.last_command());
        self.controller = Some(controller);
        self.start_time = start_time;
        self.samples_done = 0;
        self.reference_used = m.pressure_ref;
        self.saturated_samples = 0;
        self.capacity_warned = false;
        self.warning = None;
        Ok(())
    }

    fn save_state(&self, out: &mut StateWriter) {
        out.u64(self.samples_done);
        out.f64(self.start_time);
        out.f64(self.reference_used);
        let o = &self.out;
        out.f64s(&[o.pump_speed, o.velocity, o.disturbance, o.pressure]);
        out.i32(o.status);
        out.i32(o.iterations);
        out.i32(o.solved_by);
        out.bool(self.controller.is_some());
        if let Some(c) = &self.controller {
            let memory = c.memory();
            out.u64(memory.len() as u64);
            out.f64s(&memory);
        }
    }

    fn restore_state(&mut self, input: &mut StateReader) -> Result<(), String> {
        self.samples_done = input.u64()?;
        self.start_time = input.f64()?;
        self.reference_used = input.f64()?;
        let o = input.f64s(4)?;
        self.out = Outputs {
            pump_speed: o[0],
            velocity: o[1],
            disturbance: o[2],
            pressure: o[3],
            status: input.i32()?,
            iterations: input.i32()?,
            solved_by: input.i32()?,
        };
        self.controller = if input.bool()? {
            // The parameters are restored already: rebuild the solver for them (it keeps
            // nothing between samples) and put the controller's memory back. Parameters
            // changed to invalid ones during initialization leave no controller, as
            // initialize() would: exiting initialization builds it or says why not.
            let n = input.u64()? as usize;
            let memory = input.f64s(n)?;
            match Controller::new(self.params()) {
                Ok(mut c) => {
                    c.set_memory(&memory)?;
                    Some(c)
                }
                Err(_) => None,
            }
        } else {
            None
        };
        // A restored state starts a new window: the saturation before it may have been
        // in a discarded attempt.
        self.saturated_samples = 0;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        let end = time + step;
        let ts = self.sample_time;
        loop {
            // Sample instants are counted, not accumulated, so they never drift.
            let t_k = self.start_time + self.samples_done as f64 * ts;
            if t_k >= end - 1e-9 * ts {
                break;
            }
            let m = self.measurements(t_k);
            let command = if self.ref_profile == reference::EXTERNAL {
                let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
                controller.sample(&m)
            } else {
                // The built-in profile is known ahead: the MPC's point i lies i + 1
                // samples after this one.
                let mut preview = std::mem::take(&mut self.preview);
                // Sized once (at initialization, or here after a restored state).
                preview.resize(self.prediction_horizon.max(1) as usize, 0.0);
                for (i, r) in preview.iter_mut().enumerate() {
                    *r = self.reference(t_k + (i + 2) as f64 * ts);
                }
                let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
                let command = controller.sample_previewed(&m, &preview);
                self.preview = preview;
                command
            };
            self.out = Outputs::from(&command);
            self.reference_used = m.pressure_ref;
            self.samples_done += 1;
            self.watch_capacity(t_k, &m, &command);
        }
        Ok(())
    }

    fn take_warning(&mut self) -> Option<String> {
        self.warning.take()
    }
}
