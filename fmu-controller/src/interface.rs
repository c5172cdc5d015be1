//! The controller as an FMI model: its variable table and the sampled glue. The
//! controller computes once per `sample_time` from the inputs present at the start of
//! the step; its outputs hold until the next sample (zero-order hold, one sample of
//! computation delay). No control algorithm here: the reference profiles are in
//! [`control::reference`](crate::control::reference), the capacity warning in
//! [`control::capacity`](crate::control::capacity).

use fmi2::state::{StateReader, StateWriter};
use fmi2::units::*;
use fmi2::{DefaultExperiment, EnumType, Model, ModelInfo, Variable};

use crate::control::mpc::{DEFAULT_BAND_L1, DEFAULT_HARD_L1};
use crate::control::stroke::{self, MEMORY_LEN, Source};
use crate::control::{
    CapacityWatch, Command, Controller, ControllerParams, InputPenalty, Measurements, QpSolver, ReferenceParams,
    ReferenceProfile, Sequencer, Strategy, StrokeParams, TunedWeights,
};

use crate::codes::{input_penalty as penalty, qp_solver, ref_profile as reference, strategy};

/// The die cushion pressure controller with its interface state. The variable table
/// reads and writes the configuration in place; only the values the interface gives in
/// other units than the control code (rpm) are also kept as set, in `AsSet`.
#[derive(Default)]
pub struct DieCushionController {
    /// The hand-set configuration the control code runs with (rpm for speeds).
    params: ControllerParams,
    /// What `ga_eso_mpc` runs with in place of the hand-set weights and bandwidths.
    tuned: TunedWeights,
    reference: ReferenceParams,
    /// The stroke sequencer's configuration (SPEC §6).
    stroke: StrokeParams,
    as_set: AsSet,
    // Inputs, SI.
    pressure_ref: f64,
    pressure: f64,
    position: f64,
    pump_speed: f64,
    /// Slide position, m (cushion frame), read with `use_slide_position`.
    slide_position: f64,
    /// The built-in reference over the MPC's horizon, Pa (sized at initialization).
    preview: Vec<f64>,
    // Run state.
    controller: Option<Controller>,
    /// The stroke sequencer (stroke_mode = 1 only).
    sequencer: Option<Sequencer>,
    start_time: f64,
    samples_done: u64,
    reference_used: f64,
    out: Outputs,
    /// Only for the log, so not part of a saved state.
    capacity: CapacityWatch,
    warning: Option<String>,
}

/// The values set in SI (rad/s, rad/s per Pa, …) whose control-code counterpart is in
/// rpm. A get must return exactly what was set, and `x · f / f · f` is not always
/// `x · f`, so the getters read these; each setter writes both.
#[derive(Default)]
struct AsSet {
    speed_min: f64,
    speed_max: f64,
    rate_limit: f64,
    pid_kp: f64,
    pid_ki: f64,
    pid_kd: f64,
    /// The command before the first sample; the control code takes it in rpm at reset.
    initial_command: f64,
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
    /// The stroke's phase (0: stroke mode off).
    cycle_phase: i32,
    /// The stroke's position reference, m (the position itself in the draw and off).
    position_reference: f64,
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
            cycle_phase: 0,
            position_reference: 0.0,
        }
    }
}

impl DieCushionController {
    /// The configuration the interface values describe.
    pub fn params(&self) -> ControllerParams {
        self.params_with(self.params.strategy == Strategy::GaEsoMpc)
    }

    /// The configuration with the tuned weights and bandwidths (`tuned`) or the hand-set ones.
    fn params_with(&self, tuned: bool) -> ControllerParams {
        let mut p = if tuned { self.tuned.applied_to(&self.params) } else { self.params.clone() };
        if self.stroke.enabled {
            // The return and the hold need the pump to run backwards (stroke module docs).
            p.mpc.speed_min = stroke::stroke_speed_min(p.mpc.speed_min, p.mpc.speed_max);
        }
        p
    }

    /// The stroke sequencer's configuration.
    pub fn stroke(&self) -> &StrokeParams {
        &self.stroke
    }

    /// A sequencer for the current parameters, when stroke mode is on.
    fn new_sequencer(&self) -> Option<Sequencer> {
        let p = self.params();
        let draw = stroke::draw_speed_min(self.params.mpc.speed_min, &p.model).max(p.mpc.speed_min);
        let speeds = (draw, p.mpc.speed_min);
        self.stroke.enabled.then(|| Sequencer::new(self.stroke.clone(), p.model.clone(), p.sample_time, p.mpc.prediction_horizon, speeds))
    }

    fn measurements(&self, t: f64) -> Measurements {
        Measurements {
            pressure_ref: self.reference.at(t, self.params.sample_time, self.pressure_ref),
            pressure: self.pressure,
            position: self.position,
            pump_speed: self.pump_speed / RPM.factor,
        }
    }
}

/// The `input_penalty` code of `p`.
fn penalty_code(p: InputPenalty) -> i32 {
    match p {
        InputPenalty::Absolute => penalty::ABSOLUTE,
        InputPenalty::Deviation => penalty::DEVIATION,
    }
}

/// The penalty of an `input_penalty` code (the table admits only the two).
fn penalty_of(code: i32) -> InputPenalty {
    if code == penalty::ABSOLUTE { InputPenalty::Absolute } else { InputPenalty::Deviation }
}

/// The solver of a `qp_solver` code (the table admits only the two).
fn solver_of(code: i32) -> QpSolver {
    if code == qp_solver::CLARABEL { QpSolver::Clarabel } else { QpSolver::ActiveSet }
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
    V::input("slide_position", &M, 0.0, "Press slide position in the cushion's frame (downward positive, 0 at the cushion's top), read when use_slide_position = true", |m| m.slide_position, |m, v| m.slide_position = v),
    // Outputs.
    V::output("pump_speed_cmd", &RPM, "Pump speed command to the servo drive", |m| m.out.pump_speed).discrete(),
    V::output("velocity_estimate", &M_PER_S, "Piston velocity estimate used by the strategy", |m| m.out.velocity).discrete(),
    V::output("disturbance_estimate", &BAR_PER_S, "Total disturbance on the pressure equation (ESO; 0 otherwise)", |m| m.out.disturbance).discrete(),
    V::output("pressure_estimate", &BAR, "Pressure the strategy works from (ESO estimate or measurement)", |m| m.out.pressure).discrete(),
    V::output("pressure_reference", &BAR, "Pressure reference of the last sample", |m| m.reference_used).discrete(),
    V::integer_output("solver_status", "0 solved, 1 almost solved, 2 fallback after a solver failure, 3 no solver (pid)", |m| m.out.status),
    V::integer_output("solver_iterations", "Iterations of the QP solver that gave the last command (active-set steps or interior-point iterations)", |m| m.out.iterations),
    V::integer_output("qp_solver_used", "QP solver that gave the last command: 0 none (pid or fallback), 1 active set, 2 Clarabel", |m| m.out.solved_by),
    V::integer_output("cycle_phase", "Stroke phase: 0 stroke mode off, 1 standby, 2 pre-acceleration, 3 draw, 4 lock, 5 return", |m| m.out.cycle_phase),
    V::output("position_reference", &M, "Position reference of the stroke's position loop (the measured position in the draw and with stroke_mode = 0)", |m| m.out.position_reference).discrete(),
    // Strategy and timing.
    V::enum_parameter("strategy", &STRATEGY, strategy::GA_ESO_MPC, "Control strategy", |m| m.params.strategy.code(), |m, v| m.params.strategy = Strategy::from_code(v).unwrap_or(Strategy::EsoMpc)),
    V::parameter("sample_time", &S, 1e-3, "Controller sample time T_s", |m| m.params.sample_time, |m, v| m.params.sample_time = v).range(1e-5, 0.1),
    V::parameter("initial_command", &RPM, 0.0, "Pump speed command before the first sample when pump_speed is not connected", |m| m.as_set.initial_command, |m, v| m.as_set.initial_command = v),
    // Reference.
    V::enum_parameter("ref_profile", &REF_PROFILE, reference::STEP, "Source of the pressure reference", |m| m.reference.profile.code(), |m, v| m.reference.profile = ReferenceProfile::from_code(v).unwrap_or_default()),
    V::parameter("ref_initial", &BAR, 10.0, "Reference before the step", |m| m.reference.initial, |m, v| m.reference.initial = v).range(0.0, 400.0),
    V::parameter("ref_step_time", &S, 1.0, "Time of the reference step", |m| m.reference.step_time, |m, v| m.reference.step_time = v),
    V::parameter("ref_step_value", &BAR, 100.0, "Reference after the step", |m| m.reference.step_value, |m, v| m.reference.step_value = v).range(0.0, 400.0),
    V::parameter("ref_ramp_duration", &S, 0.0, "Duration of each reference change (0: a step)", |m| m.reference.ramp_duration, |m, v| m.reference.ramp_duration = v).range(0.0, 100.0),
    V::parameter("ref_level2_time", &S, 1.6, "Time of the second level (ref_profile = levels)", |m| m.reference.level2_time, |m, v| m.reference.level2_time = v),
    V::parameter("ref_level2_value", &BAR, 150.0, "Second level (ref_profile = levels)", |m| m.reference.level2_value, |m, v| m.reference.level2_value = v).range(0.0, 400.0),
    V::parameter("ref_level3_time", &S, 2.2, "Time of the third level (ref_profile = levels)", |m| m.reference.level3_time, |m, v| m.reference.level3_time = v),
    V::parameter("ref_level3_value", &BAR, 80.0, "Third level (ref_profile = levels)", |m| m.reference.level3_value, |m, v| m.reference.level3_value = v).range(0.0, 400.0),
    // MPC.
    V::integer_parameter("prediction_horizon", 30, "Prediction horizon H_p, samples", |m| m.params.mpc.prediction_horizon as i32, |m, v| m.params.mpc.prediction_horizon = v.max(0) as usize).integer_range(1, 200),
    V::integer_parameter("control_horizon", 5, "Control horizon H_c, samples (<= H_p)", |m| m.params.mpc.control_horizon as i32, |m, v| m.params.mpc.control_horizon = v.max(0) as usize).integer_range(1, 50),
    V::parameter("weight_q", &ONE, 100.0, "Pressure tracking weight Q, per bar^2 (mpc, eso_mpc)", |m| m.params.mpc.weight_q, |m, v| m.params.mpc.weight_q = v).min(0.0),
    V::parameter("weight_r", &ONE, 1.0, "Speed increment weight R, per rpm^2", |m| m.params.mpc.weight_r, |m, v| m.params.mpc.weight_r = v).min(0.0),
    V::parameter("weight_s", &ONE, 0.01, "Speed weight S, per rpm^2 (mpc, eso_mpc)", |m| m.params.mpc.weight_s, |m, v| m.params.mpc.weight_s = v).min(0.0),
    V::parameter("weight_rho", &ONE, 1000.0, "Quadratic weight rho of the pressure bounds' slacks, per bar^2", |m| m.params.mpc.weight_rho, |m, v| m.params.mpc.weight_rho = v).min(0.0),
    V::parameter("weight_band_l1", &ONE, DEFAULT_BAND_L1, "L1 weight of the soft band's slack, per bar", |m| m.params.mpc.weight_band_l1, |m, v| m.params.mpc.weight_band_l1 = v).min(0.0),
    V::parameter("weight_hard", &ONE, DEFAULT_HARD_L1, "L1 (exact) weight of the hard pressure bounds' slack, per bar", |m| m.params.mpc.weight_hard, |m, v| m.params.mpc.weight_hard = v).min(0.0),
    V::parameter("tuned_weight_q", &ONE, 362.81548691918215, "Q of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.weight_q, |m, v| m.tuned.weight_q = v).min(0.0),
    V::parameter("tuned_weight_s", &ONE, 0.0, "S of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.weight_s, |m, v| m.tuned.weight_s = v).min(0.0),
    V::parameter("tuned_weight_r", &ONE, 0.4912331476820171, "R of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.weight_r, |m, v| m.tuned.weight_r = v).min(0.0),
    V::parameter("tuned_weight_rho", &ONE, 8301.625225608062, "rho of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.weight_rho, |m, v| m.tuned.weight_rho = v).min(0.0),
    V::parameter("tuned_eso_position_bandwidth", &RAD_PER_S, 148.988777790891, "omega_x of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.eso.position_bandwidth, |m, v| m.tuned.eso.position_bandwidth = v).min(0.0),
    V::parameter("tuned_eso_pressure_bandwidth", &RAD_PER_S, 100.03578174508785, "omega_p of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)", |m| m.tuned.eso.pressure_bandwidth, |m, v| m.tuned.eso.pressure_bandwidth = v).min(0.0),
    V::enum_parameter("input_penalty", &INPUT_PENALTY, penalty::DEVIATION, "What the S term penalizes", |m| penalty_code(m.params.mpc.input_penalty), |m, v| m.params.mpc.input_penalty = penalty_of(v)),
    V::enum_parameter("qp_solver", &QP_SOLVER, qp_solver::ACTIVE_SET, "Solver of the MPC's QP", |m| i32::from(m.params.mpc.qp_solver.code()), |m, v| m.params.mpc.qp_solver = solver_of(v)),
    V::integer_parameter("max_iterations", 50, "Iteration limit of Clarabel's interior-point method", |m| m.params.mpc.max_iterations as i32, |m, v| m.params.mpc.max_iterations = v.max(0) as u32).integer_range(1, 1000),
    // Limits (Table 2 of the paper).
    V::parameter("speed_min", &RPM, 0.0, "Lowest pump speed command", |m| m.as_set.speed_min, |m, v| { m.as_set.speed_min = v; m.params.mpc.speed_min = v / RPM.factor }),
    V::parameter("speed_max", &RPM, 1500.0, "Highest pump speed command (above speed_min)", |m| m.as_set.speed_max, |m, v| { m.as_set.speed_max = v; m.params.mpc.speed_max = v / RPM.factor }),
    V::parameter("rate_limit", &RPM, 100.0, "Largest change of the command per sample", |m| m.as_set.rate_limit, |m, v| { m.as_set.rate_limit = v; m.params.mpc.rate_limit = v / RPM.factor }).min(0.0),
    V::parameter("band_lower", &ONE, 0.975, "Lower edge of the soft band, fraction of the reference", |m| m.params.mpc.band_lower, |m, v| m.params.mpc.band_lower = v).min(0.0),
    V::parameter("band_upper", &ONE, 1.025, "Upper edge of the soft band, fraction of the reference", |m| m.params.mpc.band_upper, |m, v| m.params.mpc.band_upper = v).min(0.0),
    V::parameter("hard_upper", &ONE, 1.075, "Hard upper pressure bound, fraction of the reference", |m| m.params.mpc.hard_upper, |m, v| m.params.mpc.hard_upper = v).min(0.0),
    V::parameter("hard_lower", &ONE, 0.95, "Hard lower pressure bound once in the band, fraction of the reference", |m| m.params.mpc.hard_lower, |m, v| m.params.mpc.hard_lower = v).min(0.0),
    // Observer and velocity.
    V::parameter("eso_position_bandwidth", &RAD_PER_S, 30.0, "Position observer bandwidth omega_x (poles at -omega_x)", |m| m.params.eso.position_bandwidth, |m, v| m.params.eso.position_bandwidth = v).min(0.0),
    V::parameter("eso_pressure_bandwidth", &RAD_PER_S, 50.0, "Pressure ESO bandwidth omega_p (poles at -omega_p)", |m| m.params.eso.pressure_bandwidth, |m, v| m.params.eso.pressure_bandwidth = v).min(0.0),
    V::parameter("velocity_filter", &S, 0.01, "Low-pass time constant of the finite-difference velocity (mpc, pid)", |m| m.params.velocity_filter, |m, v| m.params.velocity_filter = v).min(0.0),
    // PID.
    V::parameter("pid_kp", &RPM_PER_BAR, 63.77507449525153, "PID proportional gain (GA-tuned: tuning/pid.json)", |m| m.as_set.pid_kp, |m, v| { m.as_set.pid_kp = v; m.params.pid.kp = v / RPM_PER_BAR.factor }).min(0.0),
    V::parameter("pid_ki", &RPM_PER_BAR_S, 3370.1636497977815, "PID integral gain (GA-tuned: tuning/pid.json)", |m| m.as_set.pid_ki, |m, v| { m.as_set.pid_ki = v; m.params.pid.ki = v / RPM_PER_BAR_S.factor }).min(0.0),
    V::parameter("pid_kd", &RPM_S_PER_BAR, 0.0007587931082980381, "PID derivative gain (GA-tuned: tuning/pid.json)", |m| m.as_set.pid_kd, |m, v| { m.as_set.pid_kd = v; m.params.pid.kd = v / RPM_S_PER_BAR.factor }).min(0.0),
    V::parameter("pid_derivative_filter", &S, 0.005, "PID derivative filter time constant", |m| m.params.pid.derivative_filter, |m, v| m.params.pid.derivative_filter = v).min(0.0),
    // Stroke sequencer (SPEC §6).
    V::integer_parameter("stroke_mode", 0, "1: run whole press strokes (standby, pre-acceleration, draw, lock, return); 0: pressure control alone (SPEC §3)", |m| i32::from(m.stroke.enabled), |m, v| m.stroke.enabled = v == 1).integer_range(0, 1),
    V::parameter("standby_position", &M, 0.01, "Position held in standby, waiting for the slide (<= model_stroke)", |m| m.stroke.standby_position, |m, v| m.stroke.standby_position = v).min(0.0),
    V::parameter("preacceleration_ratio", &ONE, 0.7, "Cushion speed at contact over the slide's (pre-acceleration, with use_slide_position)", |m| m.stroke.preacceleration_ratio, |m, v| m.stroke.preacceleration_ratio = v).range(0.0, 1.0),
    V::parameter("preacceleration_limit", &M_PER_S2, 1.5, "Largest acceleration of the pre-acceleration", |m| m.stroke.preacceleration_limit, |m, v| m.stroke.preacceleration_limit = v).min(0.0),
    V::integer_parameter("profile_points", 1, "Number of pressure profile points used in the draw (0: the pressure reference of ref_profile)", |m| m.stroke.profile_points, |m, v| m.stroke.profile_points = v).integer_range(0, 8),
    V::parameter("profile_stroke_1", &M, 0.00, "Stroke from contact of profile point 1 (increasing over the points used)", |m| m.stroke.profile_stroke[0], |m, v| m.stroke.profile_stroke[0] = v).min(0.0),
    V::parameter("profile_stroke_2", &M, 0.01, "Stroke from contact of profile point 2 (increasing over the points used)", |m| m.stroke.profile_stroke[1], |m, v| m.stroke.profile_stroke[1] = v).min(0.0),
    V::parameter("profile_stroke_3", &M, 0.02, "Stroke from contact of profile point 3 (increasing over the points used)", |m| m.stroke.profile_stroke[2], |m, v| m.stroke.profile_stroke[2] = v).min(0.0),
    V::parameter("profile_stroke_4", &M, 0.03, "Stroke from contact of profile point 4 (increasing over the points used)", |m| m.stroke.profile_stroke[3], |m, v| m.stroke.profile_stroke[3] = v).min(0.0),
    V::parameter("profile_stroke_5", &M, 0.04, "Stroke from contact of profile point 5 (increasing over the points used)", |m| m.stroke.profile_stroke[4], |m, v| m.stroke.profile_stroke[4] = v).min(0.0),
    V::parameter("profile_stroke_6", &M, 0.05, "Stroke from contact of profile point 6 (increasing over the points used)", |m| m.stroke.profile_stroke[5], |m, v| m.stroke.profile_stroke[5] = v).min(0.0),
    V::parameter("profile_stroke_7", &M, 0.06, "Stroke from contact of profile point 7 (increasing over the points used)", |m| m.stroke.profile_stroke[6], |m, v| m.stroke.profile_stroke[6] = v).min(0.0),
    V::parameter("profile_stroke_8", &M, 0.07, "Stroke from contact of profile point 8 (increasing over the points used)", |m| m.stroke.profile_stroke[7], |m, v| m.stroke.profile_stroke[7] = v).min(0.0),
    V::parameter("profile_pressure_1", &BAR, 100.0, "Pressure of profile point 1", |m| m.stroke.profile_pressure[0], |m, v| m.stroke.profile_pressure[0] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_2", &BAR, 100.0, "Pressure of profile point 2", |m| m.stroke.profile_pressure[1], |m, v| m.stroke.profile_pressure[1] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_3", &BAR, 100.0, "Pressure of profile point 3", |m| m.stroke.profile_pressure[2], |m, v| m.stroke.profile_pressure[2] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_4", &BAR, 100.0, "Pressure of profile point 4", |m| m.stroke.profile_pressure[3], |m, v| m.stroke.profile_pressure[3] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_5", &BAR, 100.0, "Pressure of profile point 5", |m| m.stroke.profile_pressure[4], |m, v| m.stroke.profile_pressure[4] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_6", &BAR, 100.0, "Pressure of profile point 6", |m| m.stroke.profile_pressure[5], |m, v| m.stroke.profile_pressure[5] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_7", &BAR, 100.0, "Pressure of profile point 7", |m| m.stroke.profile_pressure[6], |m, v| m.stroke.profile_pressure[6] = v).range(0.0, 400.0),
    V::parameter("profile_pressure_8", &BAR, 100.0, "Pressure of profile point 8", |m| m.stroke.profile_pressure[7], |m, v| m.stroke.profile_pressure[7] = v).range(0.0, 400.0),
    V::parameter("lock_time", &S, 1.5, "Time the cushion holds its bottom-dead-centre position", |m| m.stroke.lock_time, |m, v| m.stroke.lock_time = v).min(0.0),
    V::parameter("return_speed", &M_PER_S, 0.03, "Highest speed of the return to standby_position", |m| m.stroke.return_speed, |m, v| m.stroke.return_speed = v).min(0.0),
    V::boolean_parameter("use_slide_position", false, "Read the slide_position input (contact, bottom dead centre, pre-acceleration, return margin); false: from the pressure and the cushion's motion", |m| m.stroke.use_slide_position, |m, v| m.stroke.use_slide_position = v),
    // Prediction model (may differ from the plant: that is model mismatch).
    V::parameter("model_piston_area", &M2, 3.436e-3, "Prediction model: piston area A_p", |m| m.params.model.piston_area, |m, v| m.params.model.piston_area = v).min(0.0),
    V::parameter("model_stroke", &M, 0.2, "Prediction model: stroke L", |m| m.params.model.stroke, |m, v| m.params.model.stroke = v).min(0.0),
    V::parameter("model_dead_volume", &M3, 1e-4, "Prediction model: dead volume V_d", |m| m.params.model.dead_volume, |m, v| m.params.model.dead_volume = v).min(0.0),
    V::parameter("model_bulk_modulus", &PA, 0.8e9, "Prediction model: bulk modulus beta_e", |m| m.params.model.bulk_modulus, |m, v| m.params.model.bulk_modulus = v).min(0.0),
    V::parameter("model_pump_displacement", &CM3, 6.3, "Prediction model: pump displacement D_p per revolution", |m| m.params.model.pump_displacement, |m, v| m.params.model.pump_displacement = v).min(0.0),
    V::parameter("model_leakage_coefficient", &M3_PER_S_PA, 5e-13, "Prediction model: leakage coefficient C_t", |m| m.params.model.leakage_coefficient, |m, v| m.params.model.leakage_coefficient = v).min(0.0),
    V::parameter("model_contact_stiffness", &N_PER_M, 5e7, "Prediction model: slide-cushion contact stiffness K, in series with the oil (0: rigid)", |m| m.params.model.contact_stiffness, |m, v| m.params.model.contact_stiffness = v).min(0.0),
];

/// Version of the controller's part of a saved state: 2 added the stroke sequencer, 3 its
/// jump detection, the slide's acceleration and the BDC count.
const STATE_VERSION: u64 = 3;

impl DieCushionController {
    /// One sample of the stroke sequencer at `t_k`, with the §3 reference (and its
    /// preview, for the built-in profiles) as the draw's source when no profile is set.
    fn stroke_sample(&mut self, t_k: f64, m: &Measurements) -> Result<Command, String> {
        let ts = self.params.sample_time;
        let mut preview = std::mem::take(&mut self.preview);
        let known = !self.reference.is_external();
        if known {
            preview.resize(self.params.mpc.prediction_horizon.max(1), 0.0);
            self.reference.preview(t_k, ts, &mut preview);
        }
        let source = Source { value: m.pressure_ref, preview: known.then_some(preview.as_slice()) };
        let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
        let sequencer = self.sequencer.as_mut().ok_or("the stroke sequencer was not initialized")?;
        let command = sequencer.sample(controller, m, self.slide_position, source);
        self.preview = preview;
        Ok(command)
    }
}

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
        self.stroke.validate(p.model.stroke)?;
        Controller::new(p).map(|_| ())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let mut controller = Controller::new(self.params())?;
        let m = self.measurements(start_time);
        controller.reset(&m, self.as_set.initial_command / RPM.factor);
        self.preview = vec![0.0; controller.params().mpc.prediction_horizon];
        self.out = Outputs::from(controller.last_command());
        self.sequencer = self.new_sequencer();
        self.out.cycle_phase = self.sequencer.as_ref().map_or(0, |s| s.phase().code());
        self.out.position_reference = m.position;
        self.controller = Some(controller);
        self.start_time = start_time;
        self.samples_done = 0;
        self.reference_used = m.pressure_ref;
        self.capacity.reset();
        self.warning = None;
        Ok(())
    }

    fn save_state(&self, out: &mut StateWriter) {
        out.u64(STATE_VERSION);
        out.u64(self.samples_done);
        out.f64(self.start_time);
        out.f64(self.reference_used);
        let o = &self.out;
        out.f64s(&[o.pump_speed, o.velocity, o.disturbance, o.pressure]);
        out.i32(o.status);
        out.i32(o.iterations);
        out.i32(o.solved_by);
        out.i32(o.cycle_phase);
        out.f64(o.position_reference);
        out.bool(self.controller.is_some());
        if let Some(c) = &self.controller {
            let memory = c.memory();
            out.u64(memory.len() as u64);
            out.f64s(&memory);
        }
        out.bool(self.sequencer.is_some());
        if let Some(s) = &self.sequencer {
            out.f64s(&s.memory());
        }
    }

    fn restore_state(&mut self, input: &mut StateReader) -> Result<(), String> {
        let version = input.u64()?;
        if version != STATE_VERSION {
            return Err(format!("the controller's state has version {version}, this FMU reads version {STATE_VERSION}"));
        }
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
            cycle_phase: input.i32()?,
            position_reference: input.f64()?,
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
        self.sequencer = if input.bool()? {
            let memory = input.f64s(MEMORY_LEN)?;
            match self.new_sequencer() {
                Some(mut s) => {
                    s.set_memory(&memory)?;
                    Some(s)
                }
                None => None,
            }
        } else {
            None
        };
        // A restored state starts a new window: the saturation before it may have been
        // in a discarded attempt.
        self.capacity.restart_window();
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        let end = time + step;
        let ts = self.params.sample_time;
        loop {
            // Sample instants are counted, not accumulated, so they never drift. Masters
            // that add up `t += h` drift from k·h (2.6e-11 s after 50 s at 1 ms): a sample
            // within a thousandth of the step (or sample time) of the step's end belongs to
            // the next step, or the controller would sample twice in one step and skip one later.
            let t_k = self.start_time + self.samples_done as f64 * ts;
            if t_k >= end - 1e-3 * ts.min(step) {
                break;
            }
            let m = self.measurements(t_k);
            let command = if self.sequencer.is_some() {
                self.stroke_sample(t_k, &m)?
            } else if self.reference.is_external() {
                let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
                controller.sample(&m)
            } else {
                // The built-in profile is known ahead, so the MPC sees it over its horizon.
                let mut preview = std::mem::take(&mut self.preview);
                // Sized once (at initialization, or here after a restored state).
                preview.resize(self.params.mpc.prediction_horizon.max(1), 0.0);
                self.reference.preview(t_k, ts, &mut preview);
                let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
                let command = controller.sample_previewed(&m, &preview);
                self.preview = preview;
                command
            };
            self.out = Outputs::from(&command);
            self.reference_used = m.pressure_ref;
            self.out.position_reference = m.position;
            if let Some(s) = &self.sequencer {
                self.out.cycle_phase = s.phase().code();
                self.reference_used = s.reference();
                let x_ref = s.position_reference();
                if x_ref.is_finite() {
                    self.out.position_reference = x_ref;
                }
            }
            self.samples_done += 1;
            if let Some(controller) = &self.controller
                && let Some(warning) = self.capacity.observe(t_k, &m, &command, controller.params())
            {
                self.warning = Some(warning);
            }
        }
        Ok(())
    }

    fn take_warning(&mut self) -> Option<String> {
        self.warning.take()
    }
}
