//! The plant as an FMI model: its variable table (names, units, start values) and
//! the glue from FMI calls to the physics. No physics here.

use fmi2::state::{StateReader, StateWriter};
use fmi2::units::*;
use fmi2::{DefaultExperiment, EnumType, Model, ModelInfo, Variable};

use crate::physics::{self, Crank, Drive, PlantOutputs, PlantParams, PlantState, ServoStroke, SlideProfile, SpeedChange};

/// Values of the `slide_profile` enumeration ([`crate::codes::slide_profile`]).
pub use crate::codes::slide_profile as profile;
/// Values of the `slide_input` parameter ([`crate::codes::slide_input`]).
pub use crate::codes::slide_input;

/// Layout of what [`Model::save_state`] writes for this model; raised whenever that
/// layout changes (2: the two energy states and the three new outputs of SPEC §6).
const STATE_LAYOUT: u64 = 2;

/// Degrees at the interface, radians inside (the crank angle).
static DEG: Unit = Unit { name: "deg", factor: std::f64::consts::PI / 180.0, base: [0, 0, 0, 0, 0, 0, 0, 1] };

/// Strokes per minute at the interface, per second inside (the servo stroke's rate).
static PER_MIN: Unit = Unit { name: "1/min", factor: 1.0 / 60.0, base: [0, 0, -1, 0, 0, 0, 0, 0] };

/// Noise channels of the two sensors.
const PRESSURE_CHANNEL: u32 = 0;
const POSITION_CHANNEL: u32 = 1;

/// The die cushion plant with its interface state. SI units throughout.
#[derive(Default)]
pub struct DieCushionPlant {
    params: PlantParams,
    slide_profile: i32,
    slide_speed: f64,
    slide_amplitude: f64,
    /// Angular frequency of the sine profile, rad/s.
    slide_frequency: f64,
    /// The crank profile's parameters (angles in rad, speed in rad/s).
    crank: Crank,
    /// The servo profile's velocity after the change, m/s, its start and duration, s.
    slide_speed_2: f64,
    slide_change_time: f64,
    slide_change_duration: f64,
    /// The servo stroke's parameters (SI, the cushion's frame).
    servo: ServoStroke,
    sensor_noise: bool,
    noise_seed: i32,
    pressure_noise: f64,
    position_noise: f64,
    noise_sample_time: f64,
    initial_pressure: f64,
    initial_position: f64,
    /// How far the slide starts above the blank holder, m (0: in contact, moving).
    initial_gap: f64,
    /// What the external profile reads ([`slide_input`]).
    slide_input: i32,
    solver_step: f64,
    /// Input: shaft speed command, rad/s.
    pump_speed_cmd: f64,
    /// Input: slide velocity for the external profile, m/s.
    slide_velocity: f64,
    /// Input: slide position for the external profile with slide_input = 1, m.
    press_position: f64,
    state: PlantState,
    time: f64,
    out: PlantOutputs,
    pressure_sensor: f64,
    position_sensor: f64,
}

impl DieCushionPlant {
    /// The physical parameters in SI, as set through the interface.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The current plant state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    fn profile(&self) -> SlideProfile {
        match self.slide_profile {
            profile::EXTERNAL => SlideProfile::External,
            profile::SINE => SlideProfile::Sine {
                amplitude: self.slide_amplitude,
                frequency: self.slide_frequency / std::f64::consts::TAU,
            },
            profile::CRANK => SlideProfile::Crank(self.crank),
            profile::SERVO => SlideProfile::Servo(SpeedChange {
                speed: self.slide_speed,
                speed_2: self.slide_speed_2,
                change_time: self.slide_change_time,
                change_duration: self.slide_change_duration,
            }),
            profile::SERVO_STROKE => SlideProfile::ServoStroke(self.servo.plan_unchecked()),
            _ => SlideProfile::Constant { speed: self.slide_speed },
        }
    }

    /// Whether the slide's position comes from `press_position` (the external profile with
    /// slide_input = position_and_velocity).
    fn slide_from_press(&self) -> bool {
        self.slide_profile == profile::EXTERNAL && self.slide_input == slide_input::POSITION_AND_VELOCITY
    }

    fn drive(&self) -> Drive {
        Drive {
            shaft_speed_ref: self.pump_speed_cmd,
            slide_velocity: self.profile().velocity(self.time, self.slide_velocity),
        }
    }

    /// Refresh the outputs and sensor readings from the state at `self.time`.
    fn update_outputs(&mut self) {
        self.out = physics::outputs(&self.params, &self.state, &self.drive());
        let (p, x) = (self.out.load_pressure, self.out.piston_position);
        if self.sensor_noise {
            // The sensors sample every noise_sample_time; the noise sample is held in between.
            // A time within a thousandth of a sample period below a sample instant counts as
            // on it: masters that add up `t += h` arrive there a little early.
            let k = (self.time / self.noise_sample_time + 1e-3).floor().max(0.0) as u64;
            let seed = self.noise_seed as u32 as u64;
            self.pressure_sensor = p + self.pressure_noise * physics::gaussian_noise(seed, PRESSURE_CHANNEL, k);
            self.position_sensor = x + self.position_noise * physics::gaussian_noise(seed, POSITION_CHANNEL, k);
        } else {
            self.pressure_sensor = p;
            self.position_sensor = x;
        }
    }
}

static SLIDE_PROFILE: EnumType = EnumType {
    name: "SlideProfile",
    description: "Source of the press slide velocity",
    items: &[
        ("external", "the slide_velocity input"),
        ("constant", "slide_speed for the whole run"),
        ("sine", "slide_amplitude * sin(2 pi slide_frequency t)"),
        ("crank", "slider-crank kinematics from crank_radius, crank_rod_ratio, crank_speed, crank_start_angle: the whole stroke, down to bottom dead centre and back up (the contact lets go, it cannot pull)"),
        ("servo", "slide_speed, then a cosine change to slide_speed_2 from slide_change_time over slide_change_duration"),
        ("servo_stroke", "a servo press's whole stroke every 60/servo_strokes_per_minute s from t = 0, positions in the cushion's frame (initial_gap is ignored): at rest at servo_top_position, down at servo_approach_speed, slowing to servo_draw_speed by servo_draw_start, drawing to rest at servo_bdc_position, a dwell of servo_dwell_time, back up at servo_return_speed to rest at the top, a wait; every ramp at servo_acceleration, the position in closed form"),
    ],
};

type V = Variable<DieCushionPlant>;

static VARIABLES: &[V] = &[
    // Inputs.
    V::input("pump_speed_cmd", &RPM, 0.0, "Speed command to the servo drive", |m| m.pump_speed_cmd, |m, v| m.pump_speed_cmd = v),
    V::input("slide_velocity", &M_PER_S, 0.0, "Press slide velocity, downward positive (used when slide_profile = external): with slide_input = 0 the plant integrates it into the slide position, with slide_input = 1 it moves the slide on from press_position within the step", |m| m.slide_velocity, |m, v| m.slide_velocity = v),
    V::input("press_position", &M, 0.0, "Press slide position in the cushion's frame (downward positive, 0 at the cushion's top), read at each communication point when slide_profile = external and slide_input = 1: x_s = press_position + slide_velocity * (t - t_k) within the step", |m| m.press_position, |m, v| m.press_position = v),
    // Outputs.
    V::output("pressure", &BAR, "Cushion pressure p_L = p_1 - p_c (true value)", |m| m.out.load_pressure),
    V::output("pressure_sensor", &BAR, "Cushion pressure as measured (with sensor noise)", |m| m.pressure_sensor),
    V::output("position", &M, "Piston position from the top, downward positive (true value)", |m| m.out.piston_position),
    V::output("position_sensor", &M, "Piston position as measured (with sensor noise)", |m| m.position_sensor),
    V::output("velocity", &M_PER_S, "Piston velocity, downward positive", |m| m.out.piston_velocity),
    V::output("cushion_force", &N, "Blank-holder force A_p * p_L", |m| m.out.cushion_force),
    V::output("contact_force", &N, "Slide-to-cushion contact force max(0, K delta + c_c d(delta)/dt) for delta = x_s - x_p > 0, else 0 (no tension); 0 = contact lost", |m| m.out.contact_force),
    V::output("pump_speed", &RPM, "Actual pump shaft speed", |m| m.out.shaft_speed),
    V::output("motor_torque", &N_M, "Servo motor torque K_t * i_q (negative = braking the pump)", |m| m.out.motor_torque),
    V::output("motor_current", &A, "Motor q-axis current", |m| m.out.motor_current),
    V::output("pump_flow", &L_PER_MIN, "Pump flow including ripple", |m| m.out.pump_flow),
    V::output("electrical_power", &W, "Electrical power 1.5 U_q i_q (negative = regenerating)", |m| m.out.electrical_power),
    V::output("slide_position", &M, "Slide position x_s the plant uses, cushion frame (downward positive, 0 at the cushion's top)", |m| m.out.slide_position),
    V::output("mechanical_work", &J, "Work the slide did on the cushion since the start, integral of F_c v_s dt", |m| m.out.mechanical_work),
    V::output("electrical_energy", &J, "Electrical energy into the motor since the start, integral of P_el dt (negative = returned to the DC link)", |m| m.out.electrical_energy),
    // Slide and run set-up.
    V::enum_parameter("slide_profile", &SLIDE_PROFILE, profile::CONSTANT, "Source of the slide velocity", |m| m.slide_profile, |m, v| m.slide_profile = v),
    V::parameter("slide_speed", &M_PER_S, 0.02, "Slide velocity of the constant profile", |m| m.slide_speed, |m, v| m.slide_speed = v).tunable(),
    V::parameter("slide_amplitude", &M_PER_S, 0.03, "Velocity amplitude of the sine profile", |m| m.slide_amplitude, |m, v| m.slide_amplitude = v).tunable(),
    V::parameter("slide_frequency", &HZ, 0.2, "Frequency of the sine profile", |m| m.slide_frequency, |m, v| m.slide_frequency = v).tunable().min(0.0),
    V::parameter("crank_radius", &M, 0.15, "Crank radius r of the crank profile (slide stroke 2r)", |m| m.crank.radius, |m, v| m.crank.radius = v).min(0.0),
    V::parameter("crank_rod_ratio", &ONE, 0.25, "Crank radius over connecting-rod length, lambda = r/l, in (0, 1)", |m| m.crank.rod_ratio, |m, v| m.crank.rod_ratio = v).range(0.0, 1.0),
    V::parameter("crank_speed", &RPM, 3.0, "Crank speed of the crank profile, strokes per minute", |m| m.crank.speed, |m, v| m.crank.speed = v).min(0.0),
    V::parameter("crank_start_angle", &DEG, 130.0, "Crank angle at t = 0 from top dead centre (180 = bottom dead centre); the slide starts initial_gap above the blank holder", |m| m.crank.start_angle, |m, v| m.crank.start_angle = v),
    V::parameter("slide_speed_2", &M_PER_S, 0.035, "Slide velocity of the servo profile after its speed change", |m| m.slide_speed_2, |m, v| m.slide_speed_2 = v),
    V::parameter("slide_change_time", &S, 1.05, "Start of the servo profile's speed change", |m| m.slide_change_time, |m, v| m.slide_change_time = v),
    V::parameter("slide_change_duration", &S, 0.05, "Duration of the servo profile's cosine speed change (0: a jump)", |m| m.slide_change_duration, |m, v| m.slide_change_duration = v).min(0.0),
    V::parameter("initial_pressure", &BAR, 10.0, "Cushion pressure p_L at the start (moving-contact equilibrium when initial_gap = 0, at rest otherwise)", |m| m.initial_pressure, |m, v| m.initial_pressure = v).range(0.0, 400.0),
    V::parameter("initial_position", &M, 0.0, "Piston position at the start", |m| m.initial_position, |m, v| m.initial_position = v).min(0.0),
    V::parameter("initial_gap", &M, 0.0, "Slide start above the blank holder, x_s(0) = x_p(0) - initial_gap; 0: in contact and moving in equilibrium, > 0: the cushion at rest at initial_position with p_L = initial_pressure until the slide arrives (ignored by slide_profile = servo_stroke, which places the slide itself)", |m| m.initial_gap, |m, v| m.initial_gap = v).range(0.0, 2.0),
    V::integer_parameter("slide_input", slide_input::VELOCITY, "With slide_profile = external: 0 = velocity (slide_velocity integrated into the position), 1 = position_and_velocity (press_position at each communication point, moved on by slide_velocity within the step, so the slide is where the press says, without drift)", |m| m.slide_input, |m, v| m.slide_input = v).integer_range(0, 1),
    V::parameter("solver_step", &S, physics::DEFAULT_SOLVER_STEP, "Base RK4 step inside fmi2DoStep; a step across which a drive limit, an end stop or a valve switches is redone in 10 sub-steps, and one across which the contact is made or lost restarts at the located crossing (lower it when raising the drive bandwidths far above their defaults)", |m| m.solver_step, |m, v| m.solver_step = v).range(1e-7, 1e-3),
    V::boolean_parameter("ripple", true, "Model the 9-piston flow ripple (false: ideal flow)", |m| m.params.ripple, |m, v| m.params.ripple = v),
    V::boolean_parameter("sensor_noise", true, "Add Gaussian noise to the sensor outputs", |m| m.sensor_noise, |m, v| m.sensor_noise = v),
    V::integer_parameter("noise_seed", 1, "Seed of the sensor noise", |m| m.noise_seed, |m, v| m.noise_seed = v),
    V::parameter("pressure_noise", &BAR, 0.3, "Standard deviation of the pressure sensor noise", |m| m.pressure_noise, |m, v| m.pressure_noise = v).tunable().min(0.0),
    V::parameter("position_noise", &M, 5e-6, "Standard deviation of the position sensor noise", |m| m.position_noise, |m, v| m.position_noise = v).tunable().min(0.0),
    V::parameter("noise_sample_time", &S, 1e-3, "Sensor sample period: each noise sample is held this long", |m| m.noise_sample_time, |m, v| m.noise_sample_time = v).range(1e-6, 1.0),
    // Cylinder and circuit.
    V::parameter("piston_area", &M2, 3.436e-3, "Effective piston area A_p (bore 80 mm, rods 45 mm)", |m| m.params.piston_area, |m, v| m.params.piston_area = v).min(0.0),
    V::parameter("stroke", &M, 0.2, "Cylinder stroke L", |m| m.params.stroke, |m, v| m.params.stroke = v).min(0.0),
    V::parameter("dead_volume", &M3, 1e-4, "Dead volume V_d of the pressurized side", |m| m.params.dead_volume, |m, v| m.params.dead_volume = v).min(0.0),
    V::parameter("bulk_modulus", &PA, 0.8e9, "Effective bulk modulus of the oil", |m| m.params.bulk_modulus, |m, v| m.params.bulk_modulus = v).min(0.0),
    V::parameter("charge_pressure", &BAR, 5.0, "Low-side charge pressure p_c", |m| m.params.charge_pressure, |m, v| m.params.charge_pressure = v).min(0.0),
    V::parameter("relief_pressure", &BAR, 250.0, "Relief valve cracking pressure (on p_1)", |m| m.params.relief_pressure, |m, v| m.params.relief_pressure = v).min(0.0),
    V::parameter("relief_gain", &M3_PER_S_PA, 2e-10, "Relief valve flow gain K_r", |m| m.params.relief_gain, |m, v| m.params.relief_gain = v).min(0.0),
    V::parameter("check_valve_gain", &M3_PER_S_PA, 2e-10, "Anti-cavitation check valve flow gain K_cv", |m| m.params.check_valve_gain, |m, v| m.params.check_valve_gain = v).min(0.0),
    // Pump.
    V::integer_parameter("piston_count", 9, "Number of pump pistons N", |m| m.params.piston_count as i32, |m, v| m.params.piston_count = v as u32).integer_range(1, 99),
    V::parameter("pump_displacement", &CM3, 6.3, "Pump displacement D_p per revolution", |m| m.params.pump_displacement, |m, v| m.params.pump_displacement = v).min(0.0),
    V::parameter("leakage_coefficient", &M3_PER_S_PA, 5e-13, "Total leakage coefficient C_t", |m| m.params.leakage_coefficient, |m, v| m.params.leakage_coefficient = v).min(0.0),
    // Motor.
    V::integer_parameter("pole_pairs", 4, "Motor pole pairs p_n", |m| m.params.pole_pairs as i32, |m, v| m.params.pole_pairs = v as u32).integer_range(1, 64),
    V::parameter("flux_linkage", &WB, 0.25, "Permanent-magnet flux linkage psi_f", |m| m.params.flux_linkage, |m, v| m.params.flux_linkage = v).min(0.0),
    V::parameter("stator_resistance", &OHM, 0.6, "Stator resistance R_s", |m| m.params.stator_resistance, |m, v| m.params.stator_resistance = v).min(0.0),
    V::parameter("q_inductance", &H, 8e-3, "q-axis inductance L_q (= L_d)", |m| m.params.q_inductance, |m, v| m.params.q_inductance = v).min(0.0),
    V::parameter("inertia", &KG_M2, 4e-3, "Inertia J of motor and pump", |m| m.params.inertia, |m, v| m.params.inertia = v).min(0.0),
    V::parameter("shaft_damping", &N_M_S_PER_RAD, 2e-3, "Shaft viscous damping D", |m| m.params.shaft_damping, |m, v| m.params.shaft_damping = v).min(0.0),
    V::parameter("current_limit", &A, 42.0, "Drive current limit i_max (63 N.m peak)", |m| m.params.current_limit, |m, v| m.params.current_limit = v).min(0.0),
    V::parameter("voltage_limit", &V, 311.0, "Drive voltage limit U_max", |m| m.params.voltage_limit, |m, v| m.params.voltage_limit = v).min(0.0),
    // Drive.
    V::parameter("speed_loop_bandwidth", &HZ, 120.0, "Speed loop natural frequency omega_n", |m| m.params.speed_loop_bandwidth, |m, v| m.params.speed_loop_bandwidth = v).min(0.0),
    V::parameter("speed_loop_damping", &ONE, 0.7, "Speed loop damping ratio zeta", |m| m.params.speed_loop_damping, |m, v| m.params.speed_loop_damping = v).min(0.0),
    V::parameter("current_loop_bandwidth", &HZ, 1000.0, "Current loop bandwidth omega_c", |m| m.params.current_loop_bandwidth, |m, v| m.params.current_loop_bandwidth = v).min(0.0),
    // Mechanics.
    V::parameter("moving_mass", &KG, 300.0, "Moving mass m_t of piston and blank holder", |m| m.params.moving_mass, |m, v| m.params.moving_mass = v).min(0.0),
    V::parameter("gravity", &M_PER_S2, 9.81, "Gravitational acceleration g", |m| m.params.gravity, |m, v| m.params.gravity = v),
    V::parameter("contact_stiffness", &N_PER_M, 5e7, "Slide-to-cushion contact stiffness K", |m| m.params.contact_stiffness, |m, v| m.params.contact_stiffness = v).min(0.0),
    V::parameter("contact_damping", &N_S_PER_M, 5e4, "Slide-to-cushion contact damping c_c (Kelvin-Voigt, no tension); at most 1e7, far above critical (2.4e5), where the explicit solver would need a far smaller solver_step", |m| m.params.contact_damping, |m, v| m.params.contact_damping = v).range(0.0, 1e7),
    V::parameter("viscous_damping", &N_S_PER_M, 3000.0, "Viscous damping B_p of the piston", |m| m.params.viscous_damping, |m, v| m.params.viscous_damping = v).min(0.0),
    V::parameter("end_stop_stiffness", &N_PER_M, 1e9, "Stiffness K_es of the mechanical end stops", |m| m.params.end_stop_stiffness, |m, v| m.params.end_stop_stiffness = v).min(0.0),
    V::parameter("end_stop_damping", &N_S_PER_M, 1e5, "Damping c_es of the mechanical end stops", |m| m.params.end_stop_damping, |m, v| m.params.end_stop_damping = v).min(0.0),
    // Friction.
    V::parameter("coulomb_friction", &N, 1200.0, "Coulomb friction F_k", |m| m.params.coulomb_friction, |m, v| m.params.coulomb_friction = v).min(0.0),
    V::parameter("static_friction", &N, 1500.0, "Maximum static friction F_j", |m| m.params.static_friction, |m, v| m.params.static_friction = v).min(0.0),
    V::parameter("stribeck_velocity", &M_PER_S, 0.008, "Stribeck velocity v_s", |m| m.params.stribeck_velocity, |m, v| m.params.stribeck_velocity = v).min(0.0),
    V::parameter("stribeck_exponent", &ONE, 2.0, "Stribeck exponent tau", |m| m.params.stribeck_exponent, |m, v| m.params.stribeck_exponent = v).min(0.0),
    V::parameter("friction_smoothing_velocity", &M_PER_S, 1e-3, "Velocity v_eps of the tanh smoothing at v = 0", |m| m.params.friction_smoothing_velocity, |m, v| m.params.friction_smoothing_velocity = v).min(0.0),
    // The servo stroke's profile (slide_profile = servo_stroke), last so that the value
    // references of the variables before it stay as they were.
    V::parameter("servo_strokes_per_minute", &PER_MIN, 12.0, "Strokes per minute of the servo_stroke profile (period 60/n s, the first starting at t = 0)", |m| m.servo.stroke_rate, |m, v| m.servo.stroke_rate = v).range(0.1, 600.0),
    V::parameter("servo_top_position", &M, -0.2, "Top of the servo_stroke profile in the cushion's frame (negative = above the cushion's top): the slide starts each stroke there at rest, and at t = 0 the plant starts there with the cushion at rest at initial_position (initial_gap is ignored); must lie above initial_position", |m| m.servo.top_position, |m, v| m.servo.top_position = v).range(-2.0, 2.0),
    V::parameter("servo_approach_speed", &M_PER_S, 0.3, "Fast approach speed of the servo_stroke profile (a lower peak when the approach is too short to reach it)", |m| m.servo.approach_speed, |m, v| m.servo.approach_speed = v).range(0.0, 5.0),
    V::parameter("servo_acceleration", &M_PER_S2, 2.0, "Acceleration of every ramp of the servo_stroke profile (the velocity is a continuous trapezoid)", |m| m.servo.acceleration, |m, v| m.servo.acceleration = v).range(0.0, 100.0),
    V::parameter("servo_draw_start", &M, -0.02, "Slide position (cushion frame) where the servo_stroke profile has slowed to servo_draw_speed; with the cushion waiting below it (initial_position or standby_position >= 0 with the default -0.02 m) the slide meets it at the draw speed", |m| m.servo.draw_start, |m, v| m.servo.draw_start = v).range(-2.0, 2.0),
    V::parameter("servo_draw_speed", &M_PER_S, 0.03, "Draw speed of the servo_stroke profile, from servo_draw_start until it slows to rest at servo_bdc_position", |m| m.servo.draw_speed, |m, v| m.servo.draw_speed = v).range(0.0, 5.0),
    V::parameter("servo_bdc_position", &M, 0.06, "Bottom dead centre of the servo_stroke profile (cushion frame), where the slide comes to rest; below servo_draw_start, and within the cushion's stroke", |m| m.servo.bdc_position, |m, v| m.servo.bdc_position = v).range(-2.0, 2.0),
    V::parameter("servo_dwell_time", &S, 0.1, "Dwell of the servo_stroke profile at bottom dead centre", |m| m.servo.dwell_time, |m, v| m.servo.dwell_time = v).range(0.0, 600.0),
    V::parameter("servo_return_speed", &M_PER_S, 0.3, "Return speed (upward) of the servo_stroke profile from bottom dead centre to its top", |m| m.servo.return_speed, |m, v| m.servo.return_speed = v).range(0.0, 5.0),
];

impl Model for DieCushionPlant {
    const INFO: ModelInfo = ModelInfo {
        model_name: "DieCushionPlant",
        model_identifier: "DieCushionPlant",
        description: "Pump-controlled hydraulic die cushion: servo motor and drive, 9-piston pump with ripple and leakage, cylinder with Stribeck friction, relief and check valves, sensor noise",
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

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.time = start_time;
        let v0 = self.profile().velocity(start_time, self.slide_velocity);
        // A gap of 0 keeps the §2 start (in contact, moving in balance) exactly; a gap
        // starts the cushion at rest, since nothing pushes it yet (SPEC §6). The servo
        // stroke places the slide itself, in the cushion's frame.
        self.state = if let SlideProfile::ServoStroke(plan) = self.profile() {
            let (x_s, _) = plan.sample(start_time);
            if x_s > self.initial_position {
                return Err(format!(
                    "with slide_profile = servo_stroke the slide must start above the cushion: at the start time {start_time} s \
                     it is at {x_s} m, below initial_position = {} m (servo_top_position is where it is at t = 0)",
                    self.initial_position
                ));
            }
            physics::at_rest(&self.params, self.initial_pressure, self.initial_position, self.initial_position - x_s)
        } else if self.initial_gap > 0.0 {
            physics::at_rest(&self.params, self.initial_pressure, self.initial_position, self.initial_gap)
        } else {
            physics::equilibrium(&self.params, v0, self.initial_pressure, self.initial_position)
        };
        if self.slide_from_press() {
            self.state.slide_position = self.press_position;
        }
        self.update_outputs();
        Ok(())
    }

    fn validate(&self) -> Result<(), String> {
        self.params.validate()?;
        self.profile().validate()?;
        if self.slide_profile == profile::SERVO_STROKE {
            // Before the stroke's own checks: a BDC this deep would also make the stroke
            // too long for its period, and that message would hide the real fault.
            if self.servo.bdc_position > self.params.stroke {
                return Err(format!(
                    "servo_bdc_position = {} m lies below the cushion's stroke = {} m: the slide would drive the cushion into its bottom end stop",
                    self.servo.bdc_position, self.params.stroke
                ));
            }
            self.servo.validate()?;
            if self.servo.top_position > self.initial_position {
                return Err(format!(
                    "servo_top_position = {} m must lie above initial_position = {} m (the slide starts at its top, above the cushion)",
                    self.servo.top_position, self.initial_position
                ));
            }
        }
        if !(self.initial_gap.is_finite() && self.initial_gap >= 0.0) {
            return Err(format!("initial_gap = {} m must be finite and >= 0", self.initial_gap));
        }
        if self.initial_gap > 0.0
            && let Some(descent) = self.profile().deepest_descent()
            && descent < self.initial_gap
        {
            return Err(format!(
                "initial_gap = {} m: slide_profile = {} moves the slide down at most {descent:.6} m from its start, so it never reaches the blank holder",
                self.initial_gap,
                SLIDE_PROFILE.item_name(self.slide_profile)
            ));
        }
        if !(self.slide_input == slide_input::VELOCITY || self.slide_input == slide_input::POSITION_AND_VELOCITY) {
            return Err(format!("slide_input = {} must be 0 (velocity) or 1 (position_and_velocity)", self.slide_input));
        }
        if !(0.0..=self.params.stroke).contains(&self.initial_position) {
            return Err(format!(
                "initial_position = {} m must lie within the stroke [0, {}] m",
                self.initial_position, self.params.stroke
            ));
        }
        Ok(())
    }

    fn save_state(&self, out: &mut StateWriter) {
        out.u64(STATE_LAYOUT);
        out.f64s(&self.state.to_array());
        out.f64(self.time);
        out.f64s(&self.out.to_array());
        out.f64(self.pressure_sensor);
        out.f64(self.position_sensor);
    }

    fn restore_state(&mut self, input: &mut StateReader) -> Result<(), String> {
        let layout = input.u64()?;
        if layout != STATE_LAYOUT {
            return Err(format!("the plant state has layout {layout}, this FMU reads layout {STATE_LAYOUT}"));
        }
        self.state = PlantState::from_array(fixed(input.f64s(PlantState::LEN)?)?);
        self.time = input.f64()?;
        self.out = PlantOutputs::from_array(fixed(input.f64s(PlantOutputs::LEN)?)?);
        self.pressure_sensor = input.f64()?;
        self.position_sensor = input.f64()?;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        // The press says where its slide is at the communication point; within the step
        // the held velocity moves it on, so the slide cannot drift from the press.
        if self.slide_from_press() {
            self.state.slide_position = self.press_position;
        }
        let profile = self.profile();
        physics::integrate_profile(
            &self.params,
            &mut self.state,
            self.pump_speed_cmd,
            &profile,
            self.slide_velocity,
            time,
            step,
            self.solver_step,
        );
        self.time = time + step;
        self.update_outputs();
        let finite = [self.out.load_pressure, self.out.piston_position, self.out.piston_velocity, self.out.shaft_speed]
            .iter()
            .all(|x| x.is_finite());
        if finite { Ok(()) } else { Err(format!("the plant state became non-finite: {:?}", self.state)) }
    }
}

/// The values a reader returned, as the array of `N` they were read for.
fn fixed<const N: usize>(values: Vec<f64>) -> Result<[f64; N], String> {
    values.try_into().map_err(|v: Vec<f64>| format!("the state holds {} values where {N} are expected", v.len()))
}
