//! Whole press strokes (SPEC §6): the controller's and the plant's FMI models linked in
//! one process, each behind the export layer's safe [`fmi2::Instance`] and set by
//! variable name, exchanging values every millisecond with the co-simulation timing of
//! `plant_loop.rs` (the command computed from the outputs at `t_k` drives the plant
//! from `t_{k+1}`). The stroke metrics of SPEC §6 are computed from the plant's true
//! signals.

use fmi2::{Access, Context, Instance, Model, Status};
use fmu_controller::DieCushionController;
use fmu_plant::DieCushionPlant;

/// Communication step, s.
pub const STEP: f64 = 1e-3;

/// A parameter value by name: Real (interface units), Integer or Boolean.
#[derive(Clone, Copy, Debug)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One stroke run: the two models' parameters and the length of the run.
#[derive(Clone, Debug)]
pub struct Setup {
    pub plant: Vec<(&'static str, Value)>,
    pub controller: Vec<(&'static str, Value)>,
    /// End of the run, s.
    pub end: f64,
}

/// What the plant and the controller show after one exchange.
#[derive(Clone, Debug)]
pub struct StrokeSample {
    /// Time of the plant's outputs, s (the controller's sample at this time used them).
    pub time: f64,
    /// True pressure (bar), piston position (m), piston velocity (m/s).
    pub pressure: f64,
    pub position: f64,
    pub velocity: f64,
    /// Slide position (m) and contact force (N).
    pub slide_position: f64,
    pub contact_force: f64,
    /// The controller's command (rpm), phase, solver status and pressure reference (bar).
    pub command: f64,
    pub phase: i32,
    pub status: i32,
    pub reference: f64,
    /// Every input the controller was given and every output it gave, for replays.
    pub controller_inputs: Vec<f64>,
    pub controller_outputs: Outputs,
}

/// All outputs of the controller, Reals then Integers, in table order.
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    pub reals: Vec<u64>,
    pub integers: Vec<i32>,
}

fn silent<M: Model + Default>(name: &str) -> Instance<M> {
    let sink: fmi2::instance::LogSink = Box::new(|s: Status, _: &str, m: &str| {
        if s != Status::Ok {
            eprintln!("{s:?}: {m}");
        }
    });
    Instance::new(name, false, sink, Context::default()).expect("instantiate")
}

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn set<M: Model>(c: &mut Instance<M>, name: &str, value: Value) {
    let r = vr::<M>(name);
    let result = match value {
        Value::Real(v) => c.set_real(&[r], &[v]),
        Value::Integer(v) => c.set_integer(&[r], &[v]),
        Value::Boolean(v) => c.set_boolean(&[r], &[v]),
    };
    result.unwrap_or_else(|e| panic!("{name}: {}", e.message));
}

fn get<M: Model>(c: &mut Instance<M>, name: &str) -> f64 {
    let mut v = [0.0];
    c.get_real(&[vr::<M>(name)], &mut v).unwrap_or_else(|e| panic!("{name}: {}", e.message));
    v[0]
}

fn get_int<M: Model>(c: &mut Instance<M>, name: &str) -> i32 {
    let mut v = [0];
    c.get_integer(&[vr::<M>(name)], &mut v).unwrap_or_else(|e| panic!("{name}: {}", e.message));
    v[0]
}

/// The controller's inputs in the order [`StrokeSample::controller_inputs`] holds them.
pub const CONTROLLER_INPUTS: [&str; 5] = ["pressure", "position", "pump_speed", "slide_position", "pressure_ref"];

/// The controller instance's outputs, every one.
pub fn controller_outputs(c: &mut Instance<DieCushionController>) -> Outputs {
    let mut reals = Vec::new();
    let mut integers = Vec::new();
    for (k, v) in DieCushionController::variables().iter().enumerate() {
        if v.causality != fmi2::Causality::Output {
            continue;
        }
        match v.access {
            Access::Real { .. } => {
                let mut x = [0.0];
                c.get_real(&[k as u32], &mut x).unwrap();
                reals.push(x[0].to_bits());
            }
            _ => {
                let mut x = [0];
                c.get_integer(&[k as u32], &mut x).unwrap();
                integers.push(x[0]);
            }
        }
    }
    Outputs { reals, integers }
}

/// A controller instance just instantiated (to restore a saved state into).
pub fn fresh_controller() -> Instance<DieCushionController> {
    silent::<DieCushionController>("controller")
}

/// A controller instance initialized with `params` at time 0.
pub fn new_controller(params: &[(&'static str, Value)]) -> Instance<DieCushionController> {
    let mut c = silent::<DieCushionController>("controller");
    c.setup_experiment(0.0, None).unwrap();
    for (name, value) in params {
        set(&mut c, name, *value);
    }
    c.enter_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap_or_else(|e| panic!("controller: {}", e.message));
    c
}

/// Feeds the controller one sample's inputs and steps it from `t`.
pub fn step_controller(c: &mut Instance<DieCushionController>, inputs: &[f64], t: f64) {
    for (name, v) in CONTROLLER_INPUTS.iter().zip(inputs) {
        set(c, name, Value::Real(*v));
    }
    c.do_step(t, STEP).unwrap_or_else(|e| panic!("controller at {t}: {}", e.message));
}

/// Runs `setup`, saving the controller's state before the samples listed in `save_at`
/// (sample indices); returns the samples and the saved states.
pub fn run(setup: &Setup, save_at: &[usize]) -> (Vec<StrokeSample>, Vec<(usize, Vec<u8>)>) {
    let mut plant = silent::<DieCushionPlant>("plant");
    plant.setup_experiment(0.0, None).unwrap();
    for (name, value) in &setup.plant {
        set(&mut plant, name, *value);
    }
    plant.enter_initialization_mode().unwrap();
    plant.exit_initialization_mode().unwrap_or_else(|e| panic!("plant: {}", e.message));
    let mut ctl = new_controller(&setup.controller);
    let steps = (setup.end / STEP).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    let mut saved = Vec::new();
    let mut u_applied = get(&mut ctl, "pump_speed_cmd");
    let measured = get(&mut plant, "pump_speed");
    if measured.is_finite() {
        u_applied = measured;
    }
    for k in 0..steps {
        let t = k as f64 * STEP;
        let inputs = [
            get(&mut plant, "pressure_sensor"),
            get(&mut plant, "position_sensor"),
            get(&mut plant, "pump_speed"),
            get(&mut plant, "slide_position"),
            get(&mut ctl, "pressure_ref"),
        ];
        let (pressure, position, velocity) = (get(&mut plant, "pressure"), get(&mut plant, "position"), get(&mut plant, "velocity"));
        let (slide_position, contact_force) = (get(&mut plant, "slide_position"), get(&mut plant, "contact_force"));
        if save_at.contains(&k) {
            saved.push((k, ctl.save_state().unwrap()));
        }
        step_controller(&mut ctl, &inputs, t);
        let outputs = controller_outputs(&mut ctl);
        set(&mut plant, "pump_speed_cmd", Value::Real(u_applied));
        plant.do_step(t, STEP).unwrap_or_else(|e| panic!("plant at {t}: {}", e.message));
        let command = get(&mut ctl, "pump_speed_cmd");
        u_applied = command;
        samples.push(StrokeSample {
            time: t,
            pressure,
            position,
            velocity,
            slide_position,
            contact_force,
            command,
            phase: get_int(&mut ctl, "cycle_phase"),
            status: get_int(&mut ctl, "solver_status"),
            reference: get(&mut ctl, "pressure_reference"),
            controller_inputs: inputs.to_vec(),
            controller_outputs: outputs,
        });
    }
    (samples, saved)
}

/// The stroke metrics of SPEC §6 (module docs), from the plant's true signals.
#[derive(Clone, Copy, Debug, Default)]
pub struct StrokeMetrics {
    /// Time of first contact, s.
    pub contact_time: f64,
    /// Time the controller detected it (entered the draw), s.
    pub draw_time: f64,
    /// Relative speed slide − cushion at contact, m/s.
    pub impact_speed: f64,
    /// Largest rate of rise of the contact force in the first 20 ms, kN/ms.
    pub hit: f64,
    /// Max p_L in the first 100 ms after contact over the profile there, % above.
    pub impact_peak: f64,
    /// Stroke from contact until p_L is within ±2.5 % of the profile, mm.
    pub build_stroke: f64,
    /// Mean and max |p − p_ref| / p_ref from the build's end to the lock, %.
    pub profile_error_mean: f64,
    pub profile_error_max: f64,
    /// Largest distance from the lock's first position during the lock, mm.
    pub lock_drift: f64,
    /// Contact force at the lock's start, N.
    pub lock_force: f64,
    /// Largest contact force once the slide has risen above its BDC by more than the
    /// contact's compression there (where a cushion that stays put has no contact), N,
    /// and as a share of the draw force at BDC, %.
    pub lift_force: f64,
    pub lift_share: f64,
    /// Smallest gap slide–cushion during the return (≥ 0: not caught up), mm.
    pub return_gap: f64,
    /// Smallest piston position during the return and the following standby, mm (> 0:
    /// clear of the top end stop).
    pub return_top: f64,
    /// Time from the lock's end to standby, s (infinite: not arrived).
    pub return_time: f64,
    /// Samples whose QP fell back to the PID.
    pub fallbacks: usize,
    /// Largest |Δu| between samples, rpm, and the command range.
    pub largest_step: f64,
    pub command_min: f64,
    pub command_max: f64,
}

/// The metrics of a stroke run (the first stroke).
pub fn judge(samples: &[StrokeSample]) -> StrokeMetrics {
    let mut m = StrokeMetrics { return_time: f64::INFINITY, ..Default::default() };
    m.fallbacks = samples.iter().filter(|s| s.status == 2).count();
    m.command_min = samples.iter().map(|s| s.command).fold(f64::INFINITY, f64::min);
    m.command_max = samples.iter().map(|s| s.command).fold(f64::NEG_INFINITY, f64::max);
    m.largest_step = samples.windows(2).map(|w| (w[1].command - w[0].command).abs()).fold(0.0, f64::max);
    let Some(c) = samples.iter().position(|s| s.contact_force > 0.0) else { return m };
    let tc = samples[c].time;
    m.contact_time = tc;
    let before = &samples[c.saturating_sub(1)];
    m.impact_speed = (samples[c].slide_position - before.slide_position) / STEP - before.velocity;
    let draw = samples.iter().position(|s| s.phase == 3);
    m.draw_time = draw.map_or(f64::NAN, |k| samples[k].time);
    let x_contact = samples[c].position;
    let within = |dt: f64| samples[c..].iter().take_while(move |s| s.time <= tc + dt + 1e-9);
    m.hit = samples[c.saturating_sub(1)..]
        .windows(2)
        .take_while(|w| w[1].time <= tc + 0.02 + 1e-9)
        .map(|w| (w[1].contact_force - w[0].contact_force) / 1e3 / (STEP * 1e3))
        .fold(0.0, f64::max);
    // The profile the controller reports in the draw (its pressure reference).
    let reference_after = |k: usize| samples[k..].iter().find(|s| s.phase == 3).map_or(f64::NAN, |s| s.reference);
    let peak = within(0.1).map(|s| s.pressure).fold(f64::NEG_INFINITY, f64::max);
    let r = reference_after(c);
    m.impact_peak = (peak - r) / r * 100.0;
    let lock = samples.iter().position(|s| s.phase == 4).unwrap_or(samples.len());
    let built = (c..lock).find(|&k| samples[k].phase == 3 && (samples[k].pressure - samples[k].reference).abs() <= 0.025 * samples[k].reference);
    if let Some(b) = built {
        m.build_stroke = (samples[b].position - x_contact) * 1e3;
        let errors: Vec<f64> = samples[b..lock].iter().map(|s| ((s.pressure - s.reference) / s.reference).abs() * 100.0).collect();
        m.profile_error_mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
        m.profile_error_max = errors.iter().copied().fold(0.0, f64::max);
    } else {
        m.build_stroke = f64::INFINITY;
    }
    if lock < samples.len() {
        let x_lock = samples[lock].position;
        let end = samples[lock..].iter().position(|s| s.phase != 4).map_or(samples.len(), |k| lock + k);
        m.lock_drift = samples[lock..end].iter().map(|s| (s.position - x_lock).abs()).fold(0.0, f64::max) * 1e3;
        m.lock_force = samples[lock].contact_force;
        // The slide's BDC: its lowest position.
        let (bdc, x_bdc) = samples.iter().enumerate().map(|(k, s)| (k, s.slide_position)).fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        let f_bdc = samples[bdc].contact_force;
        let compression = f_bdc / 5e7;
        m.lift_force = samples[bdc..].iter().filter(|s| s.slide_position < x_bdc - compression).map(|s| s.contact_force).fold(0.0, f64::max);
        m.lift_share = m.lift_force / f_bdc.max(1.0) * 100.0;
        if end < samples.len() {
            let standby = samples[end..].iter().position(|s| s.phase == 1).map(|k| end + k);
            let stop = standby.map_or(samples.len(), |k| k + 1);
            m.return_gap = samples[end..stop].iter().map(|s| s.position - s.slide_position).fold(f64::INFINITY, f64::min) * 1e3;
            m.return_top = samples[end..].iter().map(|s| s.position).fold(f64::INFINITY, f64::min) * 1e3;
            if let Some(k) = standby {
                m.return_time = samples[k].time - samples[end].time;
            }
        }
    }
    m
}

/// The plant of a stroke: `slide` profile parameters, the slide `gap` (m) above a
/// cushion at `position` (m), noise seed 1.
pub fn plant(slide: &[(&'static str, Value)], gap: f64, position: f64) -> Vec<(&'static str, Value)> {
    let mut p = vec![("initial_gap", Value::Real(gap)), ("initial_position", Value::Real(position)), ("noise_seed", Value::Integer(1))];
    p.extend_from_slice(slide);
    p
}

/// A slider-crank press, 3 strokes/min, r = 0.15 m, from crank angle `start` (degrees).
pub fn crank(start: f64) -> Vec<(&'static str, Value)> {
    vec![("slide_profile", Value::Integer(fmu_plant::codes::slide_profile::CRANK)), ("crank_start_angle", Value::Real(start))]
}

/// A slide at constant `speed` (m/s).
pub fn constant(speed: f64) -> Vec<(&'static str, Value)> {
    vec![("slide_profile", Value::Integer(fmu_plant::codes::slide_profile::CONSTANT)), ("slide_speed", Value::Real(speed))]
}
