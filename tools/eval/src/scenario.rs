//! The systems the experiments run, as data: SPEC §4's E1 and E2 and the scenario suite,
//! each a [`Scenario`] from which [`ssd`] writes `experiments/<name>/SystemStructure.ssd`.
//!
//! Every SSP file this project ships for a plant–controller loop comes from [`ssd`], so
//! the conventions of those files (namespaces, the step annotations, which connectors
//! are declared, how enumerations are written: `experiments/README.md`) live in one
//! function. `tools/experiments/tests/ssp_files.rs` fails while a committed file differs from what [`ssd`]
//! makes of its scenario; `cargo run -p experiments -- --write-ssp` rewrites them.
//!
//! The suite (SPEC §4, issue 10): E1 and E2 as the paper runs them, and eight scenarios
//! of what a press meets; every one runs 0 → `stop_time` at a 1 ms communication step
//! with sensor noise on, and is repeated for noise seeds 1, 2, 3. Every scenario but
//! `cold_start` connects the measured pump speed to the controller
//! (`plant.pump_speed → controller.pump_speed`), so the controller starts bumpless from
//! it and none needs a hand-computed `initial_command`; `cold_start` leaves it
//! unconnected and starts from `initial_command` = 0 ([`Scenario::pump_speed_feedback`]
//! is the switch).

use std::fmt::Write as _;

/// A parameter value as an SSD writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One `ssv:Parameter` of a component, with an optional comment written above it.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    pub name: &'static str,
    pub value: Value,
    pub comment: Option<&'static str>,
}

fn real(name: &'static str, x: f64) -> Parameter {
    Parameter { name, value: Value::Real(x), comment: None }
}

fn integer(name: &'static str, i: i32) -> Parameter {
    Parameter { name, value: Value::Integer(i), comment: None }
}

fn boolean(name: &'static str, b: bool) -> Parameter {
    Parameter { name, value: Value::Boolean(b), comment: None }
}

/// A plant–controller system of the experiments.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Folder name under `experiments/` and the SSD's `name`.
    pub name: &'static str,
    /// One line: the `ssd:System`'s `description`.
    pub summary: &'static str,
    /// What the scenario is and why, as the file's header comment (lines of at most
    /// about 85 characters, without indentation).
    pub notes: &'static str,
    /// End of the run, s (the start is 0, the step [`STEP`]).
    pub stop_time: f64,
    /// The plant's parameter values, in the order written.
    pub plant: Vec<Parameter>,
    /// The controller's parameter values, in the order written.
    pub controller: Vec<Parameter>,
    /// Whether `plant.pump_speed` feeds `controller.pump_speed` (else that input is
    /// not even declared: fmpy drives every declared input, with 0 until connected,
    /// and 0 would count as a measured speed).
    pub pump_speed_feedback: bool,
    /// Whether `plant.slide_position` feeds `controller.slide_position` (SPEC §6: the
    /// controller's pre-acceleration needs it; the scenario then sets
    /// `use_slide_position` = true, else that input is not declared).
    pub slide_position_feedback: bool,
    /// Whether the file declares the stroke signals of SPEC §6 (the plant's slide
    /// position and energies, the controller's `cycle_phase`) as connectors worth
    /// recording: the stroke scenarios do, the §4 files keep their connectors.
    pub stroke: bool,
}

impl Scenario {
    /// Set (or add, at the end) a parameter of `component` ("plant" or "controller").
    fn with(mut self, component: &str, p: Parameter) -> Self {
        let list = if component == "plant" { &mut self.plant } else { &mut self.controller };
        match list.iter_mut().find(|q| q.name == p.name) {
            Some(q) => *q = p,
            None => list.push(p),
        }
        self
    }

    /// Remove a parameter of `component`, if it is set.
    fn without(mut self, component: &str, name: &str) -> Self {
        let list = if component == "plant" { &mut self.plant } else { &mut self.controller };
        list.retain(|q| q.name != name);
        self
    }

    /// The value of a parameter of `component`, if the scenario sets it.
    pub fn parameter(&self, component: &str, name: &str) -> Option<Value> {
        let list = if component == "plant" { &self.plant } else { &self.controller };
        list.iter().find(|q| q.name == name).map(|q| q.value)
    }
}

/// The communication step of every scenario, s.
pub const STEP: f64 = 1e-3;

/// `slide_profile` values of the plant.
pub use fmu_plant::codes::slide_profile;

/// The items of the enumeration `variable` of model `M` as the SSD header writes them,
/// `pid = 1, mpc = 2`, from the model's own variable table.
fn enumeration<M: fmi2::Model>(variable: &str) -> String {
    let ty = fmi2::variable::enumeration::<M>(variable).unwrap_or_else(|| panic!("{variable} is an enumeration of the model"));
    let items: Vec<String> = ty.items.iter().enumerate().map(|(i, (name, _))| format!("{name} = {}", i + 1)).collect();
    items.join(", ")
}

/// `ref_profile` values of the controller.
pub use fmu_controller::codes::ref_profile;

/// The scenarios of the suite, in report order: every system under `experiments/`
/// with a plant and a controller.
pub const SUITE: [&str; 10] = ["E1", "E2", "cold_start", "E1_50bar", "E1_200bar", "crank", "servo", "ramp", "levels", "mismatch"];

/// The whole-stroke scenarios of SPEC §6, in report order: run with stroke mode on and
/// measured by the stroke metrics ([`crate::stroke`]).
pub const STROKES: [&str; 6] = ["stroke_crank", "stroke_servo", "impact_40", "impact_40_pre", "strokes_10", "stroke_mismatch"];

/// Every scenario with a file under `experiments/`: [`SUITE`], then [`STROKES`].
pub fn names() -> impl Iterator<Item = &'static str> {
    SUITE.iter().chain(STROKES.iter()).copied()
}

/// The scenarios of [`SUITE`] and [`STROKES`].
pub fn all() -> Vec<Scenario> {
    names().map(|name| by_name(name).expect("every name of SUITE and STROKES has a scenario")).collect()
}

/// The scenario called `name`.
pub fn by_name(name: &str) -> Option<Scenario> {
    Some(match name {
        "E1" => e1(),
        "E2" => e2(),
        "cold_start" => cold_start(),
        "E1_50bar" => e1_at("E1_50bar", 50.0),
        "E1_200bar" => e1_at("E1_200bar", 200.0),
        "crank" => crank(),
        "servo" => servo(),
        "ramp" => ramp(),
        "levels" => levels(),
        "mismatch" => mismatch(),
        "stroke_crank" => stroke_crank(),
        "stroke_servo" => stroke_servo(),
        "impact_40" => impact_40(false),
        "impact_40_pre" => impact_40(true),
        "strokes_10" => strokes_10(),
        "stroke_mismatch" => stroke_mismatch(),
        _ => return None,
    })
}

/// The plant's parameters shared by the scenarios: noise on (seed 1; the runs set
/// the seed), ripple on, 10 bar at the start.
fn common_plant(profile: Vec<Parameter>) -> Vec<Parameter> {
    let mut v = profile;
    v.extend([boolean("sensor_noise", true), integer("noise_seed", 1), boolean("ripple", true), real("initial_pressure", 10.0)]);
    v
}

/// The controller's built-in reference: 10 bar, a step to `value` at 1 s.
fn step_reference(value: f64) -> Vec<Parameter> {
    vec![
        integer("strategy", fmu_controller::codes::strategy::GA_ESO_MPC),
        integer("ref_profile", ref_profile::STEP),
        real("ref_initial", 10.0),
        real("ref_step_time", 1.0),
        real("ref_step_value", value),
    ]
}

/// SPEC §4's E1 (paper 4.2.1), as the paper's comparison runs it.
pub fn e1() -> Scenario {
    Scenario {
        name: "E1",
        summary: "Die cushion, constant slide speed, step to 100 bar",
        notes: "SPEC section 4, experiment E1 (paper 4.2.1): the press slide at a constant 20 mm/s,\n\
                pressure reference 10 bar stepping to 100 bar at t = 1 s; 0 to 3 s with a 1 ms\n\
                communication step; sensor noise on (seed 1: vary noise_seed for the repeats).",
        stop_time: 3.0,
        plant: common_plant(vec![integer("slide_profile", slide_profile::CONSTANT), real("slide_speed", 0.02)]),
        controller: step_reference(100.0),
        pump_speed_feedback: true,
        slide_position_feedback: false,
        stroke: false,
    }
}

/// SPEC §4's E2 (paper 4.2.2).
pub fn e2() -> Scenario {
    Scenario {
        name: "E2",
        summary: "Die cushion, sinusoidal slide speed, step to 200 bar",
        notes: "SPEC section 4, experiment E2 (paper 4.2.2): the press slide at 30 mm/s sin(2 pi 0.2 t),\n\
                pressure reference 10 bar stepping to 200 bar at t = 1 s; 0 to 2.5 s with a 1 ms\n\
                communication step; sensor noise on (seed 1: vary noise_seed for the repeats).",
        stop_time: 2.5,
        plant: common_plant(vec![
            integer("slide_profile", slide_profile::SINE),
            real("slide_amplitude", 0.03),
            real("slide_frequency", 0.2),
        ]),
        controller: step_reference(200.0),
        pump_speed_feedback: true,
        slide_position_feedback: false,
        stroke: false,
    }
}

/// E1's system with the pump speed fed back and no `initial_command`: the base of the
/// E1-like scenarios of the suite.
fn e1_base(name: &'static str, summary: &'static str, notes: &'static str) -> Scenario {
    Scenario { name, summary, notes, ..e1() }
}

fn cold_start() -> Scenario {
    Scenario {
        pump_speed_feedback: false,
        ..e1_base(
            "cold_start",
            "Die cushion, E1 from a pump command of 0 without speed feedback",
            "Scenario suite, cold start: E1 (20 mm/s, 10 -> 100 bar at t = 1 s, 0 to 3 s) with the\n\
             controller starting from initial_command = 0 rpm while the plant starts in\n\
             equilibrium at 650 rpm, and the measured pump speed NOT connected: the controller\n\
             must find the holding speed itself. Target: 10 +- 2 bar from 0.3 s on.",
        )
    }
    .with("controller", real("initial_command", 0.0))
}

fn e1_at(name: &'static str, value: f64) -> Scenario {
    let (summary, notes) = if value < 100.0 {
        (
            "Die cushion, constant slide speed, step to 50 bar",
            "Scenario suite: E1 (20 mm/s, 10 bar, step at t = 1 s, 0 to 3 s) with the step to\n\
             50 bar instead of 100; the measured pump speed is fed back to the controller.",
        )
    } else {
        (
            "Die cushion, constant slide speed, step to 200 bar",
            "Scenario suite: E1 (20 mm/s, 10 bar, step at t = 1 s, 0 to 3 s) with the step to\n\
             200 bar instead of 100; the measured pump speed is fed back to the controller.",
        )
    };
    e1_base(name, summary, notes).with("controller", real("ref_step_value", value))
}

fn crank() -> Scenario {
    Scenario {
        stop_time: 2.7,
        ..e1_base(
            "crank",
            "Die cushion under a slider-crank press, step to 100 bar on the down-stroke",
            "Scenario suite, mechanical press: a slider-crank slide (radius 0.15 m, rod ratio 0.25,\n\
             3 strokes per minute) meets the blank holder at 130 deg from top dead centre, at\n\
             30.2 mm/s, and slows toward bottom dead centre (180 deg, at t = 2.78 s); the reference\n\
             steps 10 -> 100 bar at t = 0.5 s (25.0 mm/s). The run ends at 2.7 s (0.9 mm/s), before\n\
             bottom dead centre, after which the slide goes up and the cushion cannot follow.\n\
             From 2.64 s on (1.5 mm/s) the leakage at 100 bar exceeds the displaced flow: a pump\n\
             that cannot turn backwards can only let the pressure sag there (by about 0.5 bar).",
        )
    }
    .with("controller", real("ref_step_time", 0.5))
    .with("plant", integer("slide_profile", slide_profile::CRANK))
    .without("plant", "slide_speed")
    .with("plant", real("crank_radius", 0.15))
    .with("plant", real("crank_rod_ratio", 0.25))
    .with("plant", real("crank_speed", 3.0))
    .with("plant", real("crank_start_angle", 130.0))
    .with_plant_profile_first()
}

fn servo() -> Scenario {
    e1_base(
        "servo",
        "Die cushion under a servo press speeding up during the build, step to 100 bar",
        "Scenario suite, servo press: the slide at 20 mm/s speeds up to 35 mm/s with a cosine\n\
         speed change from t = 1.05 s over 50 ms, in the middle of the pressure build of the\n\
         step 10 -> 100 bar at t = 1 s; 0 to 3 s.",
    )
    .with("plant", integer("slide_profile", slide_profile::SERVO))
    .with("plant", real("slide_speed_2", 0.035))
    .with("plant", real("slide_change_time", 1.05))
    .with("plant", real("slide_change_duration", 0.05))
    .with_plant_profile_first()
}

fn ramp() -> Scenario {
    e1_base(
        "ramp",
        "Die cushion, constant slide speed, reference ramp 10 -> 150 bar over 0.5 s",
        "Scenario suite, force ramp: E1's slide (20 mm/s) with the reference ramping linearly\n\
         from 10 to 150 bar between t = 1 s and 1.5 s; 0 to 3 s.",
    )
    .with("controller", real("ref_step_value", 150.0))
    .with("controller", real("ref_ramp_duration", 0.5))
}

fn levels() -> Scenario {
    e1_base(
        "levels",
        "Die cushion, constant slide speed, force profile 10 -> 60 -> 120 -> 80 bar",
        "Scenario suite, multi-level force profile: E1's slide (20 mm/s) with the reference\n\
         changing 10 -> 60 bar at t = 1 s, -> 120 bar at 1.6 s and down to 80 bar at 2.2 s,\n\
         each change a 50 ms ramp; 0 to 3 s.",
    )
    .with("controller", integer("ref_profile", ref_profile::LEVELS))
    .with("controller", real("ref_step_value", 60.0))
    .with("controller", real("ref_level2_time", 1.6))
    .with("controller", real("ref_level2_value", 120.0))
    .with("controller", real("ref_level3_time", 2.2))
    .with("controller", real("ref_level3_value", 80.0))
    .with("controller", real("ref_ramp_duration", 0.05))
}

fn mismatch() -> Scenario {
    e1_base(
        "mismatch",
        "Die cushion, E1 on a plant that differs from the controller's model",
        "Scenario suite, model mismatch: E1 (20 mm/s, 10 -> 100 bar at t = 1 s, 0 to 3 s) on a\n\
         plant with the bulk modulus 30 % lower (0.56e9 Pa), three times the leakage\n\
         (1.5e-12 m3/(s Pa)), 30 % more moving mass (390 kg) and 50 % more friction (Coulomb\n\
         1800 N, static 2250 N); the controller's prediction model keeps the nominal values.",
    )
    .with("plant", real("bulk_modulus", 0.56e9))
    .with("plant", real("leakage_coefficient", 1.5e-12))
    .with("plant", real("moving_mass", 390.0))
    .with("plant", real("coulomb_friction", 1800.0))
    .with("plant", real("static_friction", 2250.0))
}

/// The stroke scenarios' standby: 10 mm below the cylinder's top (the controller's
/// default, room above for the return's landing), where the plant's cushion starts at
/// rest at the preload pressure.
pub const STANDBY_POSITION: f64 = 0.01;
/// The preload (standby) pressure of the stroke scenarios, bar.
pub const STANDBY_PRESSURE: f64 = 10.0;
/// The stroke scenarios' profiles start at this pressure at contact, bar: the first
/// pressure the build stroke's floor is computed to ([`crate::stroke::build_floor`]).
pub const PROFILE_FIRST_PRESSURE: f64 = 80.0;
/// The three-point profile of a draw of about `draw` m: 80 bar at contact, 100 bar at
/// 45 % of the draw, 70 bar from 90 % on (a force that rises as the part forms, then is
/// eased off before BDC so that the part's flange does not tear).
fn three_point_profile(draw: f64) -> Vec<Parameter> {
    let points = [(0.0, PROFILE_FIRST_PRESSURE), (0.45 * draw, 100.0), (0.9 * draw, 70.0)];
    let mut v = vec![integer("profile_points", points.len() as i32)];
    for (k, (stroke, pressure)) in points.iter().enumerate() {
        v.push(real(["profile_stroke_1", "profile_stroke_2", "profile_stroke_3"][k], (stroke * 1e4).round() / 1e4));
        v.push(real(["profile_pressure_1", "profile_pressure_2", "profile_pressure_3"][k], *pressure));
    }
    v
}

/// A slider-crank press for the stroke scenarios: radius, rod ratio 0.25, strokes per
/// minute, the crank angle at t = 0 and at contact (degrees from top dead centre).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeCrank {
    pub radius: f64,
    pub strokes_per_minute: f64,
    pub start_angle: f64,
    pub contact_angle: f64,
}

impl StrokeCrank {
    /// The plant's crank at `angle` degrees at t = 0.
    fn crank(&self, angle: f64) -> fmu_plant::physics::Crank {
        fmu_plant::physics::Crank {
            radius: self.radius,
            rod_ratio: 0.25,
            speed: std::f64::consts::TAU * self.strokes_per_minute / 60.0,
            start_angle: angle.to_radians(),
        }
    }

    /// The gap at t = 0 that makes the slide meet the cushion at the contact angle, m.
    pub fn gap(&self) -> f64 {
        self.crank(self.contact_angle).position(0.0) - self.crank(self.start_angle).position(0.0)
    }

    /// The slide's speed at contact, m/s.
    pub fn contact_speed(&self) -> f64 {
        self.crank(self.contact_angle).velocity(0.0)
    }

    /// The slide's travel from contact to BDC, m.
    pub fn draw(&self) -> f64 {
        self.crank(180.0).position(0.0) - self.crank(self.contact_angle).position(0.0)
    }

    /// Time from t = 0 to contact and to the first BDC, s.
    pub fn times(&self) -> (f64, f64) {
        let per_degree = 60.0 / (360.0 * self.strokes_per_minute);
        ((self.contact_angle - self.start_angle) * per_degree, (180.0 - self.start_angle) * per_degree)
    }

    /// The plant's parameters of this crank.
    fn plant(&self) -> Vec<Parameter> {
        vec![
            integer("slide_profile", slide_profile::CRANK),
            real("crank_radius", self.radius),
            real("crank_rod_ratio", 0.25),
            real("crank_speed", self.strokes_per_minute),
            real("crank_start_angle", self.start_angle),
            real("initial_gap", self.gap()),
        ]
    }
}

/// The 6 strokes/min crank of `stroke_crank`: r = 0.1 m (a 200 mm stroke) from 120° with
/// contact at 140°, 32.6 mm/s, 18.2 mm above BDC.
pub const CRANK_6: StrokeCrank = StrokeCrank { radius: 0.1, strokes_per_minute: 6.0, start_angle: 120.0, contact_angle: 140.0 };

/// A servo press's whole stroke, the plant's `servo_stroke` profile: from rest at `top`
/// (cushion frame, m; negative = above the cushion's top) a fast approach at up to
/// `approach_speed`, slowing at `acceleration` to `draw_speed` by `draw_start`, the draw to
/// rest at `bdc`, a dwell, a fast return to the top; one stroke every 60/`strokes_per_minute` s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoStroke {
    pub strokes_per_minute: f64,
    pub top: f64,
    pub approach_speed: f64,
    pub acceleration: f64,
    pub draw_start: f64,
    pub draw_speed: f64,
    pub bdc: f64,
    pub dwell: f64,
    pub return_speed: f64,
}

impl ServoStroke {
    /// Time from the stroke's start to contact with a cushion waiting at `cushion` (m), s:
    /// the approach's trapezoid (accelerate, cruise, slow to the draw speed), then the
    /// draw speed down to the cushion.
    pub fn contact_time(&self, cushion: f64) -> f64 {
        let (a, va, vd) = (self.acceleration, self.approach_speed, self.draw_speed);
        let (speed_up, slow_down) = (va * va / (2.0 * a), (va * va - vd * vd) / (2.0 * a));
        let cruise = (self.draw_start - self.top) - speed_up - slow_down;
        assert!(cruise >= 0.0, "the approach reaches its speed");
        va / a + (va - vd) / a + cruise / va + (cushion - self.draw_start) / vd
    }

    /// The plant's parameters of this press.
    fn plant(&self) -> Vec<Parameter> {
        vec![
            integer("slide_profile", slide_profile::SERVO_STROKE),
            real("servo_strokes_per_minute", self.strokes_per_minute),
            real("servo_top_position", self.top),
            real("servo_approach_speed", self.approach_speed),
            real("servo_acceleration", self.acceleration),
            real("servo_draw_start", self.draw_start),
            real("servo_draw_speed", self.draw_speed),
            real("servo_bdc_position", self.bdc),
            real("servo_dwell_time", self.dwell),
            real("servo_return_speed", self.return_speed),
        ]
    }
}

/// The servo press of `stroke_servo` and `strokes_10`: 12 strokes/min, from 200 mm above
/// the cushion's top at up to 0.3 m/s (2 m/s² ramps), slowed to a 30 mm/s draw 20 mm above
/// the waiting cushion, 30 mm of draw to BDC at 40 mm, 0.1 s dwell, back up at 0.3 m/s.
pub const SERVO_12: ServoStroke = ServoStroke {
    strokes_per_minute: 12.0,
    top: -0.2,
    approach_speed: 0.3,
    acceleration: 2.0,
    draw_start: -0.01,
    draw_speed: 0.03,
    bdc: 0.04,
    dwell: 0.1,
    return_speed: 0.3,
};

/// A stroke scenario: the plant at rest at standby below `slide` (noise on, the preload
/// pressure), the controller in stroke mode with the ga_eso_mpc strategy, its standby,
/// the profile, `lock_time` and a 30 mm/s return; pre-acceleration only with the slide
/// position fed back.
fn stroke_base(
    (name, summary, notes): (&'static str, &'static str, &'static str),
    stop_time: f64,
    slide: Vec<Parameter>,
    profile: Vec<Parameter>,
    lock_time: f64,
    slide_position_feedback: bool,
) -> Scenario {
    let mut plant = slide;
    plant.extend([
        boolean("sensor_noise", true),
        integer("noise_seed", 1),
        boolean("ripple", true),
        real("initial_pressure", STANDBY_PRESSURE),
        real("initial_position", STANDBY_POSITION),
    ]);
    let mut controller = vec![
        integer("strategy", fmu_controller::codes::strategy::GA_ESO_MPC),
        integer("stroke_mode", 1),
        real("standby_position", STANDBY_POSITION),
    ];
    controller.extend(profile);
    controller.extend([real("lock_time", lock_time), real("return_speed", 0.03), boolean("use_slide_position", slide_position_feedback)]);
    Scenario { name, summary, notes, stop_time, plant, controller, pump_speed_feedback: true, slide_position_feedback, stroke: true }
}

fn stroke_crank() -> Scenario {
    stroke_base(
        ("stroke_crank",
        "Die cushion, one whole stroke of a 6 strokes/min crank press, three-point profile",
        "SPEC section 6, a whole stroke of a mechanical press: a slider-crank slide (radius 0.1 m,\n\
         rod ratio 0.25, 6 strokes per minute) starts at 120 deg from top dead centre, 22.3 mm above\n\
         the blank holder, meets it at 140 deg (t = 0.56 s) at 32.6 mm/s and goes on 18.2 mm to\n\
         bottom dead centre (t = 1.67 s), then back up. The cushion waits at 10 mm at 10 bar,\n\
         tracks the profile 80 bar at contact, 100 bar at 8.2 mm, 70 bar from 16.4 mm, holds BDC\n\
         for 1 s (lock_time: without the slide position it cannot see the rising slide) and\n\
         returns at up to 30 mm/s to standby. No slide position input: no pre-acceleration."),
        4.5,
        CRANK_6.plant(),
        three_point_profile(CRANK_6.draw()),
        1.0,
        false,
    )
}

fn stroke_servo() -> Scenario {
    stroke_base(
        ("stroke_servo",
        "Die cushion, one whole stroke of a 12 strokes/min servo press, three-point profile",
        "SPEC section 6, a servo press at 12 strokes per minute (the plant's servo_stroke profile):\n\
         fast approach from 200 mm above the cushion's top at up to 0.3 m/s, slowed with 2 m/s2 to\n\
         a 30 mm/s draw 20 mm above the cushion waiting at 10 mm, contact at 1.44 s, 30 mm of draw\n\
         to rest at BDC (40 mm), 0.1 s dwell, return at 0.3 m/s. Profile 80 bar at contact, 100 bar\n\
         at 13.5 mm, 70 bar from 27 mm; lock 0.5 s; the cushion returns at up to 30 mm/s."),
        4.5,
        SERVO_12.plant(),
        three_point_profile(SERVO_12.bdc - STANDBY_POSITION),
        0.5,
        false,
    )
}

/// The impact speed of `impact_40` and `impact_40_pre`, m/s: near the pump's 46 mm/s.
pub const IMPACT_SPEED: f64 = 0.04;
/// The gap above the blank holder at the start of the impact scenarios, m.
pub const IMPACT_GAP: f64 = 0.01;

fn impact_40(pre: bool) -> Scenario {
    let (name, summary, notes) = if pre {
        (
            "impact_40_pre",
            "Die cushion, impact at 40 mm/s with pre-acceleration (slide position fed back)",
            "SPEC section 6, the impact with pre-acceleration: impact_40 with the plant's\n\
             slide_position connected to the controller's slide_position (use_slide_position =\n\
             true), so that the cushion moves down ahead of the slide and meets it at 0.7 of its\n\
             speed (preacceleration_ratio, at most 1.5 m/s2): the hit is what it softens.",
        )
    } else {
        (
            "impact_40",
            "Die cushion, impact at 40 mm/s from standby, no pre-acceleration",
            "SPEC section 6, the impact: the slide at a constant 40 mm/s (near the 46 mm/s the pump\n\
             passes at full speed) starts 10 mm above the blank holder and meets the cushion, waiting\n\
             at 10 mm at 10 bar, at t = 0.25 s; the profile is 80 bar at contact, 100 bar at 8 mm,\n\
             70 bar from 16 mm; 0 to 1.2 s (38 mm of draw, no bottom dead centre). Without the slide\n\
             position the controller detects contact from the pressure: no pre-acceleration.",
        )
    };
    stroke_base(
        (name, summary, notes),
        // 1.2 s, not 0.8: a master that accumulates t += 1 ms (Ecos) passes 0.8 s one step
        // early and ends a step short.
        1.2,
        vec![integer("slide_profile", slide_profile::CONSTANT), real("slide_speed", IMPACT_SPEED), real("initial_gap", IMPACT_GAP)],
        three_point_profile(0.018),
        0.5,
        pre,
    )
}

fn strokes_10() -> Scenario {
    stroke_base(
        ("strokes_10",
        "Die cushion, ten strokes in a row of a 12 strokes/min servo press",
        "SPEC section 6, consecutive strokes: stroke_servo's press (12 strokes per minute, contact\n\
         at 30 mm/s 1.44 s into each stroke, 30 mm of draw) for ten strokes, 0 to 50 s: contact at\n\
         1.44 s + 5 s k. The repeatability is the spread of the stroke at which the build completes."),
        50.0,
        SERVO_12.plant(),
        three_point_profile(SERVO_12.bdc - STANDBY_POSITION),
        0.5,
        false,
    )
}

fn stroke_mismatch() -> Scenario {
    let mut s = stroke_base(
        ("stroke_mismatch",
        "Die cushion, stroke_crank's whole stroke on a plant that differs from the controller's model",
        "SPEC section 6 with the suite's model mismatch: stroke_crank (6 strokes/min crank, contact\n\
         at 32.6 mm/s, three-point profile) on a plant with the bulk modulus 30 % lower (0.56e9 Pa),\n\
         three times the leakage (1.5e-12 m3/(s Pa)), 30 % more moving mass (390 kg) and 50 % more\n\
         friction (Coulomb 1800 N, static 2250 N); the controller's model keeps the nominal values."),
        4.5,
        CRANK_6.plant(),
        three_point_profile(CRANK_6.draw()),
        1.0,
        false,
    );
    for p in mismatch().plant.into_iter().filter(|p| MISMATCH.contains(&p.name)) {
        s = s.with("plant", p);
    }
    s
}

/// The plant parameters the suite's mismatch changes.
const MISMATCH: [&str; 5] = ["bulk_modulus", "leakage_coefficient", "moving_mass", "coulomb_friction", "static_friction"];

impl Scenario {
    /// Move the slide profile's parameters (`slide_*`, `crank_*`) before the other plant
    /// parameters, so that a file reads as "which motion, then the rest".
    fn with_plant_profile_first(mut self) -> Self {
        let is_profile = |p: &Parameter| p.name.starts_with("slide_") || p.name.starts_with("crank_");
        let (mut first, rest): (Vec<_>, Vec<_>) = self.plant.into_iter().partition(is_profile);
        first.extend(rest);
        self.plant = first;
        self
    }
}

/// The plant outputs every file declares (connected or worth recording).
const PLANT_OUTPUTS: [&str; 9] = [
    "pressure",
    "pressure_sensor",
    "position",
    "position_sensor",
    "velocity",
    "pump_speed",
    "motor_torque",
    "electrical_power",
    "contact_force",
];

/// The plant outputs of SPEC §6 the stroke files declare too.
const PLANT_STROKE_OUTPUTS: [&str; 4] = ["motor_current", "slide_position", "mechanical_work", "electrical_energy"];

/// The controller outputs every file declares.
const CONTROLLER_OUTPUTS: [&str; 5] =
    ["pump_speed_cmd", "velocity_estimate", "disturbance_estimate", "pressure_estimate", "pressure_reference"];

/// How an SSD writes a Real: Rust's shortest round-trip form, which always has a
/// decimal point or an exponent (`10.0`, `0.02`, `1.5e-12`).
fn real_text(x: f64) -> String {
    format!("{x:?}")
}

/// The `SystemStructure.ssd` of a scenario (see `experiments/README.md` for the
/// conventions it follows).
pub fn ssd(s: &Scenario) -> String {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!--\n");
    for line in s.notes.lines() {
        let _ = writeln!(out, "     {}", line.trim_start());
    }
    out.push_str(
        "\n     Enumeration parameters are written as ssv:Integer holding the FMI value, which fmpy,\n     \
         libcosim and cosim all read (libcosim aborts on ssv:Enumeration).\n",
    );
    for (component, variable, items) in [
        ("controller", "strategy", enumeration::<fmu_controller::DieCushionController>("strategy")),
        ("controller", "ref_profile", enumeration::<fmu_controller::DieCushionController>("ref_profile")),
        ("plant", "slide_profile", enumeration::<fmu_plant::DieCushionPlant>("slide_profile")),
    ] {
        let _ = writeln!(out, "     {component} {variable}: {items}.");
    }
    let _ = write!(
        out,
        "\n     Each component's values are one inline ssv:ParameterSet named after the system (\"{name}\"):\n     \
         Ecos applies the set it is given by name to every component that has one\n     \
         (parameter_set=\"{name}\"), libcosim each component's first set, cosim and OMSimulator\n     \
         all of them. See experiments/README.md, \"Conventions in these files\".\n-->\n",
        name = s.name
    );
    let _ = write!(
        out,
        "<ssd:SystemStructureDescription\n    \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"\n    \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"\n    \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"\n    \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"\n    \
         xmlns:cosim=\"urn:diecushion:cosim\"\n    \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\"\n    \
         version=\"1.0\" name=\"{name}\">\n  \
         <ssd:System name=\"{name}\" description=\"{summary}\">\n    <ssd:Elements>\n",
        name = s.name,
        summary = s.summary
    );
    let mut plant_connectors: Vec<(&str, &str, &str)> =
        std::iter::once(("pump_speed_cmd", "input", "Real")).chain(PLANT_OUTPUTS.iter().map(|n| (*n, "output", "Real"))).collect();
    if s.stroke {
        plant_connectors.extend(PLANT_STROKE_OUTPUTS.iter().map(|n| (*n, "output", "Real")));
    }
    let mut controller_connectors = vec![("pressure", "input", "Real"), ("position", "input", "Real")];
    if s.pump_speed_feedback {
        controller_connectors.push(("pump_speed", "input", "Real"));
    }
    if s.slide_position_feedback {
        controller_connectors.push(("slide_position", "input", "Real"));
    }
    controller_connectors.extend(CONTROLLER_OUTPUTS.iter().map(|n| (*n, "output", "Real")));
    if s.stroke {
        controller_connectors.push(("cycle_phase", "output", "Integer"));
    }
    component(&mut out, "plant", "DieCushionPlant", &plant_connectors, s.name, &s.plant);
    component(&mut out, "controller", "DieCushionController", &controller_connectors, s.name, &s.controller);
    out.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    let mut connections = vec![
        ("plant", "pressure_sensor", "controller", "pressure"),
        ("plant", "position_sensor", "controller", "position"),
        ("controller", "pump_speed_cmd", "plant", "pump_speed_cmd"),
    ];
    if s.pump_speed_feedback {
        connections.push(("plant", "pump_speed", "controller", "pump_speed"));
    }
    if s.slide_position_feedback {
        connections.push(("plant", "slide_position", "controller", "slide_position"));
    }
    for (a, ca, b, cb) in connections {
        let _ = writeln!(
            out,
            "      <ssd:Connection startElement=\"{a}\" startConnector=\"{ca}\" endElement=\"{b}\" endConnector=\"{cb}\"/>"
        );
    }
    let step = real_text(STEP);
    let _ = write!(
        out,
        "    </ssd:Connections>\n    <ssd:Annotations>\n      \
         <!-- OMSimulator decides the kind of system from this: a FixedStepMaster makes it a\n           \
         weakly coupled system stepped at a fixed communication step. -->\n      \
         <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
         <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step}\" relativeTolerance=\"0.0001\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  \
         </ssd:System>\n  \
         <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop}\">\n    <ssd:Annotations>\n      \
         <!-- The communication step, which SSP 1.0 has no attribute for: read by cosim ... -->\n      \
         <ssc:Annotation type=\"org.diecushion.cosim\">\n        \
         <cosim:FixedStepMaster stepSize=\"{step}\"/>\n      </ssc:Annotation>\n      \
         <!-- ... and by libcosim (Open Simulation Platform). -->\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
         <osp:FixedStepAlgorithm baseStepSize=\"{step}\"/>\n        </osp:Algorithm>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n",
        stop = real_text(s.stop_time)
    );
    out
}

/// One `ssd:Component` with its connectors and parameter values, in one parameter set
/// named `set` (the system's name: experiments/README.md, rule 5).
fn component(out: &mut String, name: &str, model: &str, connectors: &[(&str, &str, &str)], set: &str, parameters: &[Parameter]) {
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{model}.fmu\">"
    );
    out.push_str("        <ssd:Connectors>\n");
    for (c, kind, ty) in connectors {
        let _ = writeln!(out, "          <ssd:Connector name=\"{c}\" kind=\"{kind}\"><ssc:{ty}/></ssd:Connector>");
    }
    out.push_str("        </ssd:Connectors>\n");
    let _ = writeln!(
        out,
        "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n              \
         <ssv:ParameterSet version=\"1.0\" name=\"{set}\">\n                <ssv:Parameters>"
    );
    for p in parameters {
        if let Some(comment) = p.comment {
            let _ = writeln!(out, "                  <!-- {comment} -->");
        }
        let value = match p.value {
            Value::Real(x) => format!("<ssv:Real value=\"{}\"/>", real_text(x)),
            Value::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
            Value::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
        };
        let _ = writeln!(out, "                  <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>", p.name);
    }
    out.push_str(
        "                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          \
         </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n      </ssd:Component>\n",
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The suite's scenarios differ from E1 exactly where the issue says they do.
    #[test]
    fn the_scenarios_change_what_they_say() {
        for name in &SUITE {
            let s = by_name(name).unwrap();
            assert_eq!(s.name, *name);
            assert_eq!(s.pump_speed_feedback, *name != "cold_start", "{name}");
            let initial = s.parameter("controller", "initial_command");
            assert_eq!(initial, if *name == "cold_start" { Some(Value::Real(0.0)) } else { None }, "{name}");
            assert_eq!(s.parameter("plant", "sensor_noise"), Some(Value::Boolean(true)), "{name}");
        }
        let value = |s: &str, c: &str, p: &str| by_name(s).unwrap().parameter(c, p);
        assert_eq!(value("E1_50bar", "controller", "ref_step_value"), Some(Value::Real(50.0)));
        assert_eq!(value("E1_200bar", "controller", "ref_step_value"), Some(Value::Real(200.0)));
        assert_eq!(value("crank", "plant", "slide_profile"), Some(Value::Integer(slide_profile::CRANK)));
        assert_eq!(value("crank", "plant", "slide_speed"), None);
        assert_eq!(value("servo", "plant", "slide_profile"), Some(Value::Integer(slide_profile::SERVO)));
        assert_eq!(value("ramp", "controller", "ref_ramp_duration"), Some(Value::Real(0.5)));
        assert_eq!(value("levels", "controller", "ref_profile"), Some(Value::Integer(ref_profile::LEVELS)));
        // Mismatch: β_e −30 %, C_t ×3, mass +30 %, friction +50 % on the SPEC's values.
        for (name, nominal, factor) in [
            ("bulk_modulus", 0.8e9, 0.7),
            ("leakage_coefficient", 5e-13, 3.0),
            ("moving_mass", 300.0, 1.3),
            ("coulomb_friction", 1200.0, 1.5),
            ("static_friction", 1500.0, 1.5),
        ] {
            let Some(Value::Real(x)) = value("mismatch", "plant", name) else { panic!("mismatch sets no {name}") };
            assert!((x / (nominal * factor) - 1.0).abs() < 1e-12, "{name} = {x}");
        }
        // The crank run ends before bottom dead centre: (180° − 130°) / (3 · 6°/s) = 2.78 s.
        assert!(by_name("crank").unwrap().stop_time < 50.0 / 18.0);
    }

    /// The suite starts with the paper's experiments; every name has its scenario.
    #[test]
    fn the_suite_starts_with_the_paper_experiments() {
        assert_eq!(SUITE[..2], ["E1", "E2"]);
        assert!(all().iter().zip(SUITE).all(|(s, name)| s.name == name));
        assert!(by_name("E3").is_none());
    }

    /// The stroke scenarios: the crank presses start with the slide above the cushion and
    /// meet it below 40 mm/s (the pump passes at most about 46 mm/s); the impacts at
    /// 40 mm/s; only the pre-acceleration run feeds the slide position back, and declares
    /// that input; every stroke file declares `cycle_phase` as an Integer.
    #[test]
    fn the_stroke_scenarios_meet_the_cushion_from_above_below_the_pumps_speed() {
        for crank in [CRANK_6] {
            assert!(crank.gap() > 0.01, "{crank:?}: gap {}", crank.gap());
            assert!((0.02..0.04).contains(&crank.contact_speed()), "{crank:?}: {}", crank.contact_speed());
            let (contact, bdc) = crank.times();
            assert!(contact > 0.2 && bdc > contact && crank.draw() > 0.005, "{crank:?}");
        }
        // 6 strokes/min at r = 0.1 m: ω r = 62.8 mm/s; at 140°, sin φ + λ sin φ cos φ / √(1 − λ² sin² φ) = 0.518.
        assert!((CRANK_6.contact_speed() - 0.0326).abs() < 1e-4);
        for name in STROKES {
            let s = by_name(name).unwrap();
            let pre = name == "impact_40_pre";
            assert!(s.stroke && s.slide_position_feedback == pre, "{name}");
            assert_eq!(s.parameter("controller", "use_slide_position"), Some(Value::Boolean(pre)), "{name}");
            assert_eq!(s.parameter("controller", "stroke_mode"), Some(Value::Integer(1)), "{name}");
            assert_eq!(s.parameter("controller", "profile_points"), Some(Value::Integer(3)), "{name}");
            // The servo press starts at its top, far above the cushion (initial_gap does not apply).
            let above = match (s.parameter("plant", "initial_gap"), s.parameter("plant", "servo_top_position")) {
                (Some(Value::Real(g)), None) => g > 0.0,
                (None, Some(Value::Real(top))) => top < 0.0,
                _ => false,
            };
            assert!(above, "{name}");
            let text = ssd(&s);
            assert!(text.contains(r#"<ssd:Connector name="cycle_phase" kind="output"><ssc:Integer/></ssd:Connector>"#), "{name}");
            assert_eq!(text.contains(r#"startConnector="slide_position" endElement="controller""#), pre, "{name}");
            assert_eq!(text.contains(r#"<ssd:Connector name="slide_position" kind="input">"#), pre, "{name}");
        }
        assert_eq!(by_name("impact_40").unwrap().parameter("plant", "slide_speed"), Some(Value::Real(0.04)));
        assert_eq!(by_name("strokes_10").unwrap().stop_time, 50.0);
        // The servo press: 0.15 s up to 0.3 m/s over 22.5 mm, 0.135 s down to 30 mm/s over
        // 22.3 mm, 145.2 mm at 0.3 m/s, then 20 mm at 30 mm/s: 1.436 s to contact.
        assert!((SERVO_12.contact_time(STANDBY_POSITION) - 1.4357).abs() < 1e-3, "{}", SERVO_12.contact_time(STANDBY_POSITION));
        assert_eq!(by_name("stroke_servo").unwrap().parameter("plant", "slide_profile"), Some(Value::Integer(slide_profile::SERVO_STROKE)));
        let mismatched = by_name("stroke_mismatch").unwrap();
        for p in MISMATCH {
            assert_eq!(mismatched.parameter("plant", p), mismatch().parameter("plant", p), "{p}");
        }
        // The §4 files declare none of it.
        assert!(!ssd(&e1()).contains("cycle_phase"));
    }

    /// The feedback connection and its connector come and go together.
    #[test]
    fn the_pump_speed_connector_is_declared_only_when_connected() {
        let with = ssd(&by_name("E1_50bar").unwrap());
        assert!(with.contains(r#"<ssd:Connector name="pump_speed" kind="input">"#));
        assert!(with.contains(r#"startElement="plant" startConnector="pump_speed" endElement="controller" endConnector="pump_speed""#));
        let without = ssd(&by_name("cold_start").unwrap());
        assert!(!without.contains(r#"name="pump_speed" kind="input""#));
        assert!(!without.contains(r#"endConnector="pump_speed""#));
    }
}
