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

/// The scenarios of [`SUITE`].
pub fn all() -> Vec<Scenario> {
    SUITE.iter().map(|name| by_name(name).expect("every name of SUITE has a scenario")).collect()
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
    let plant_connectors: Vec<(&str, &str)> =
        std::iter::once(("pump_speed_cmd", "input")).chain(PLANT_OUTPUTS.iter().map(|n| (*n, "output"))).collect();
    let mut controller_connectors = vec![("pressure", "input"), ("position", "input")];
    if s.pump_speed_feedback {
        controller_connectors.push(("pump_speed", "input"));
    }
    controller_connectors.extend(CONTROLLER_OUTPUTS.iter().map(|n| (*n, "output")));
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
fn component(out: &mut String, name: &str, model: &str, connectors: &[(&str, &str)], set: &str, parameters: &[Parameter]) {
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{model}.fmu\">"
    );
    out.push_str("        <ssd:Connectors>\n");
    for (c, kind) in connectors {
        let _ = writeln!(out, "          <ssd:Connector name=\"{c}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>");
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
