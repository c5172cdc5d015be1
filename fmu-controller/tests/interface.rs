//! The controller's FMI interface through the safe side of the export layer: the
//! variable table, the committed modelDescription, units, and the sampling rules.

use fmi2::{Context, Instance, Model, Status};
use fmu_controller::DieCushionController;
use fmu_controller::control::{ControllerParams, Strategy};

type Ctrl = Instance<DieCushionController>;

fn vr(name: &str) -> u32 {
    DieCushionController::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}"))
        as u32
}

fn new_controller() -> Ctrl {
    let sink: fmi2::instance::LogSink = Box::new(|s: Status, _: &str, m: &str| eprintln!("{s:?}: {m}"));
    Instance::new("controller", false, sink, Context::default()).unwrap()
}

fn set(c: &mut Ctrl, name: &str, value: f64) {
    c.set_real(&[vr(name)], &[value]).unwrap();
}

fn set_int(c: &mut Ctrl, name: &str, value: i32) {
    c.set_integer(&[vr(name)], &[value]).unwrap();
}

fn get(c: &mut Ctrl, name: &str) -> f64 {
    let mut v = [0.0];
    c.get_real(&[vr(name)], &mut v).unwrap();
    v[0]
}

fn get_int(c: &mut Ctrl, name: &str) -> i32 {
    let mut v = [0];
    c.get_integer(&[vr(name)], &mut v).unwrap();
    v[0]
}

fn initialized(configure: impl FnOnce(&mut Ctrl)) -> Ctrl {
    let mut c = new_controller();
    c.setup_experiment(0.0, None).unwrap();
    configure(&mut c);
    c.enter_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    c
}

#[test]
fn the_variable_table_is_consistent() {
    fmi2::variable::check_table(DieCushionController::variables()).unwrap();
}

#[test]
fn the_committed_model_description_is_fresh() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/DieCushionController.xml");
    fmi2::model_description::ensure_committed(&path, &fmu_controller::model_description()).unwrap();
}

#[test]
fn table_start_values_equal_the_control_defaults() {
    let mut c = new_controller();
    assert_eq!(c.model().params().strategy, Strategy::GaEsoMpc, "the FMU ships with the tuned strategy");
    // The hand-set weights and bandwidths, which ControllerParams::default() holds.
    set_int(&mut c, "strategy", 3);
    // The rpm values pass through rad/s inside; compare them to 1e-12 and the rest exactly.
    let mut params = c.model().params();
    let defaults = ControllerParams::default();
    for (got, want) in [(&mut params.mpc.speed_max, defaults.mpc.speed_max), (&mut params.mpc.rate_limit, defaults.mpc.rate_limit)] {
        assert!((*got - want).abs() < 1e-12 * want, "{got} vs {want}");
        *got = want;
    }
    // The PID gains ship GA-tuned (checked against tuning/pid.json below).
    params.pid = defaults.pid;
    assert_eq!(params, defaults, "interface starts must equal the algorithm defaults");
    c.enter_initialization_mode().unwrap();
    assert_eq!(get(&mut c, "speed_max"), 1500.0, "reads back as set, not 1500.0000000000002");
}

#[test]
fn the_command_holds_until_the_next_sample_and_starts_at_initial_command() {
    let mut c = initialized(|c| {
        set(c, "initial_command", 649.714);
        set_int(c, "strategy", 1); // pid
        set(c, "position", 0.02);
    });
    assert!((get(&mut c, "pump_speed_cmd") - 649.714).abs() < 1e-9);
    // Pressure at the reference: the PID holds near u_ss; a 0.25 ms step samples once
    // at t = 0 and then not again until t = 1 ms.
    c.do_step(0.0, 0.25e-3).unwrap();
    let first = get(&mut c, "pump_speed_cmd");
    set(&mut c, "pressure", 50.0);
    c.do_step(0.25e-3, 0.25e-3).unwrap();
    c.do_step(0.5e-3, 0.5e-3).unwrap();
    assert_eq!(get(&mut c, "pump_speed_cmd"), first, "no new sample before t = 1 ms");
    c.do_step(1e-3, 1e-3).unwrap();
    let second = get(&mut c, "pump_speed_cmd");
    // 40 bar above the reference: the PID speeds the pump up, by at most the rate limit.
    assert!(second > first && second - first <= 100.0 + 1e-9, "{first} -> {second}");
    assert_eq!(get_int(&mut c, "solver_status"), 3, "pid uses no solver");
}

#[test]
fn the_built_in_reference_steps_at_its_time() {
    let mut c = initialized(|c| set(c, "ref_step_time", 0.002));
    assert_eq!(get(&mut c, "pressure_reference"), 10.0);
    for k in 0..3 {
        c.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    // Samples at 0, 1, 2 ms: the one at 2 ms sees the step to 100 bar.
    assert_eq!(get(&mut c, "pressure_reference"), 100.0);
    assert_eq!(get_int(&mut c, "solver_status"), 0, "eso_mpc solved");
    assert!(get_int(&mut c, "solver_iterations") > 0);
    assert_eq!(get_int(&mut c, "qp_solver_used"), 1, "the active-set solver");
    // Far below the new reference the pump slows down to build pressure.
    assert!(get(&mut c, "pump_speed_cmd") <= 0.0 + 1e-9 || get(&mut c, "pump_speed_cmd") < 100.0);
}

#[test]
fn bad_parameters_are_refused_at_exit_of_initialization_with_their_name() {
    let mut c = new_controller();
    set_int(&mut c, "control_horizon", 40);
    c.enter_initialization_mode().unwrap();
    let e = c.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("40") && e.message.to_lowercase().contains("horizon"), "{}", e.message);
    set_int(&mut c, "control_horizon", 5);
    set(&mut c, "speed_min", 2000.0);
    let e = c.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("speed"), "{}", e.message);
    set(&mut c, "speed_min", 0.0);
    c.exit_initialization_mode().unwrap();
}

#[test]
fn rpm_parameters_reach_the_algorithms_in_rpm() {
    let mut c = new_controller();
    set(&mut c, "speed_max", 1200.0);
    set(&mut c, "pid_kp", 25.0);
    let p = c.model().params();
    assert!((p.mpc.speed_max - 1200.0).abs() < 1e-9, "{}", p.mpc.speed_max);
    assert!((p.pid.kp - 25.0).abs() < 1e-9, "{}", p.pid.kp);
}

/// The shipped defaults of the tuned parameters are the committed GA results: the
/// `parameters` of `tuning/<strategy>.json`, keyed `controller.<variable>`.
#[test]
fn tuned_start_values_are_the_committed_tuning_results() {
    for file in ["ga_eso_mpc.json", "pid.json"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tuning").join(file);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let tuned: serde_json::Value = serde_json::from_str(&text).unwrap();
        let parameters = tuned["parameters"].as_object().expect("a parameters object");
        assert!(!parameters.is_empty());
        for (key, value) in parameters {
            let name = key.strip_prefix("controller.").expect("controller parameters");
            let v = DieCushionController::variables().iter().find(|v| v.name == name).expect("a controller variable");
            let fmi2::Access::Real { start: Some(start), .. } = v.access else { panic!("{name} is not a Real with a start") };
            assert_eq!(start, value.as_f64().unwrap(), "{name}: table start vs {}", path.display());
        }
    }
}

/// The outputs after each of `n` samples from `t0`, fed a pressure build and a moving piston.
fn trajectory(c: &mut Ctrl, t0: f64, n: usize) -> Vec<(f64, f64, f64, i32, i32)> {
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * 1e-3;
            set(c, "pressure", (10.0 + 600.0 * (t - 0.01).max(0.0)).min(100.0) + 0.3 * (k as f64 * 1.7).sin());
            set(c, "position", 0.02 * t + 5e-6 * (k as f64 * 2.3).cos());
            c.do_step(t, 1e-3).unwrap();
            let solver = (get_int(c, "solver_iterations"), get_int(c, "qp_solver_used"));
            (get(c, "pump_speed_cmd"), get(c, "velocity_estimate"), get(c, "disturbance_estimate"), solver.0, solver.1)
        })
        .collect()
}

#[test]
fn a_saved_state_restores_bit_identically_here_and_in_a_fresh_instance() {
    for strategy in 1..=4 {
        let mut c = initialized(|c| {
            set_int(c, "strategy", strategy);
            set(c, "ref_step_time", 0.01);
            set(c, "initial_command", 649.714);
        });
        trajectory(&mut c, 0.0, 50);
        let saved = c.save_state().unwrap();
        let first = trajectory(&mut c, 0.05, 150);
        c.restore_state(&saved).unwrap();
        assert_eq!(trajectory(&mut c, 0.05, 150), first, "strategy {strategy}: restore in the same instance");
        let mut fresh = new_controller();
        fresh.restore_state(&saved).unwrap();
        assert_eq!(trajectory(&mut fresh, 0.05, 150), first, "strategy {strategy}: restore in a fresh instance");
    }
}

/// Bad values that only the whole parameter set can judge are refused at
/// fmi2ExitInitializationMode with the interface name of the variable and its value.
#[test]
fn refusals_at_exit_of_initialization_name_the_interface_variable() {
    // With the default strategy, ga_eso_mpc, the hand-set weights and bandwidths are
    // unused and still checked.
    let cases: [(&str, f64, &str); 8] = [
        ("model_bulk_modulus", 0.0, "model_bulk_modulus"),
        ("model_dead_volume", 0.0, "model_dead_volume"),
        ("eso_pressure_bandwidth", 0.0, "eso_pressure_bandwidth"),
        ("tuned_eso_pressure_bandwidth", 0.0, "tuned_eso_pressure_bandwidth"),
        ("tuned_eso_position_bandwidth", 1e6, "tuned_eso_position_bandwidth"),
        ("eso_position_bandwidth", 1e6, "eso_position_bandwidth"),
        ("hard_upper", 1.0, "hard_upper"),
        ("band_lower", 1.1, "band_lower"),
    ];
    for (name, value, expected) in cases {
        let mut c = new_controller();
        set(&mut c, name, value);
        c.enter_initialization_mode().unwrap();
        let e = c.exit_initialization_mode().unwrap_err();
        assert!(e.message.contains(expected), "{name} = {value}: {}", e.message);
        assert_eq!(c.state(), fmi2::State::InitializationMode, "the instance stays usable");
    }
    // Below a declared min (a strict > 0 is declared as min = 0) the set itself is refused.
    let mut c = new_controller();
    let e = c.set_real(&[vr("model_bulk_modulus")], &[-1.0]).unwrap_err();
    assert!(e.message.contains("model_bulk_modulus") && e.message.contains("-1"), "{}", e.message);
}

/// The messages a controller logged, with their status.
type Log = std::sync::Arc<std::sync::Mutex<Vec<(Status, String)>>>;

/// A controller whose log lands in the returned list.
fn logging_controller() -> (Ctrl, Log) {
    let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink_log = log.clone();
    let sink: fmi2::instance::LogSink =
        Box::new(move |s: Status, _: &str, m: &str| sink_log.lock().unwrap().push((s, m.to_owned())));
    // Debug logging off, as importers start by default: warnings still reach the user.
    (Instance::new("controller", false, sink, Context::default()).unwrap(), log)
}

/// Starts a run of `c` with the slide at `speed` m/s at the built-in 10 bar reference.
fn start_run(c: &mut Ctrl, speed: f64) {
    c.setup_experiment(0.0, None).unwrap();
    set(c, "pump_speed", (speed * 3.436e-3 / 6.3e-6 * 60.0).min(1500.0));
    c.enter_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
}

/// Steps `c` at 1 ms from `from` to `to` s with the slide at `speed` m/s and the pressure
/// at 10 bar until 0.15 s, then starting at `bar` and changing by `rate` bar/s.
fn run_span(c: &mut Ctrl, speed: f64, bar: f64, rate: f64, from: f64, to: f64) {
    let (k0, k1) = ((from * 1e3).round() as usize, (to * 1e3).round() as usize);
    for k in k0..k1 {
        let t = k as f64 * 1e-3;
        set(c, "position", speed * t);
        set(c, "pressure", if t < 0.15 { 10.0 } else { bar + rate * (t - 0.15) });
        c.do_step(t, 1e-3).unwrap();
    }
}

fn warnings(log: &std::sync::Mutex<Vec<(Status, String)>>) -> Vec<String> {
    log.lock().unwrap().iter().filter(|(s, _)| *s == Status::Warning).map(|(_, m)| m.clone()).collect()
}

/// One run of 0.4 s (see `run_span`); the warnings logged so far.
fn warnings_at(c: &mut Ctrl, log: &std::sync::Mutex<Vec<(Status, String)>>, speed: f64, bar: f64, rate: f64) -> Vec<String> {
    start_run(c, speed);
    run_span(c, speed, bar, rate, 0.0, 0.4);
    warnings(log)
}

#[test]
fn a_slide_faster_than_the_pump_can_follow_is_warned_of_once_per_run() {
    let (mut c, log) = logging_controller();
    // 200 bar against a 10 bar reference at 80 mm/s: the pump stays at speed_max.
    let w = warnings_at(&mut c, &log, 0.08, 200.0, 0.0);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("speed_max = 1500 rpm for 50 ms") && w[0].contains("slow the slide"), "{}", w[0]);
    // Each run warns again, once.
    c.reset().unwrap();
    assert_eq!(warnings_at(&mut c, &log, 0.08, 200.0, 0.0).len(), 2);

    // A slow slide with the pressure held high: not the slide's fault, and said so.
    let (mut c, log) = logging_controller();
    let w = warnings_at(&mut c, &log, 0.005, 200.0, 0.0);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("less oil than the model expects") && !w[0].contains("slow the slide"), "{}", w[0]);

    // At the reference, at 20 mm/s, nothing to warn of; nor in a release from 200 bar
    // that the pump at full speed is winning (600 bar/s down).
    let (mut c, log) = logging_controller();
    assert!(warnings_at(&mut c, &log, 0.02, 10.0, 0.0).is_empty());
    let (mut c, log) = logging_controller();
    assert!(warnings_at(&mut c, &log, 0.02, 200.0, -600.0).is_empty());
}

#[test]
fn a_restored_state_starts_a_new_capacity_window() {
    let (mut c, log) = logging_controller();
    start_run(&mut c, 0.08);
    run_span(&mut c, 0.08, 10.0, 0.0, 0.0, 0.2);
    let saved = c.save_state().unwrap();
    // 30 ms saturated above the bound, then the attempt is discarded.
    run_span(&mut c, 0.08, 200.0, 0.0, 0.2, 0.23);
    c.restore_state(&saved).unwrap();
    // 30 ms more is not 50 ms of one attempt; 60 ms is.
    run_span(&mut c, 0.08, 200.0, 0.0, 0.2, 0.23);
    assert!(warnings(&log).is_empty(), "{:?}", warnings(&log));
    run_span(&mut c, 0.08, 200.0, 0.0, 0.23, 0.26);
    assert_eq!(warnings(&log).len(), 1);
}

/// The stroke parameters are refused at the exit of initialization (or, for a declared
/// bound, where they are set) with a message naming the variable.
#[test]
fn bad_stroke_parameters_are_refused_with_their_name() {
    let refused = |configure: &dyn Fn(&mut Ctrl), name: &str| {
        let mut c = new_controller();
        set_int(&mut c, "stroke_mode", 1);
        configure(&mut c);
        c.enter_initialization_mode().unwrap();
        let e = c.exit_initialization_mode().unwrap_err();
        assert!(e.message.contains(name), "{name}: {}", e.message);
    };
    refused(&|c| set(c, "standby_position", 0.25), "standby_position");
    refused(&|c| set(c, "model_stroke", 0.005), "standby_position");
    refused(
        &|c| {
            set_int(c, "profile_points", 3);
            set(c, "profile_stroke_3", 0.005);
        },
        "profile_stroke_3",
    );
    // Declared bounds: refused where they are set, naming the variable.
    let mut c = new_controller();
    for (name, value) in [("preacceleration_ratio", 1.5), ("lock_time", -1.0), ("return_speed", -0.01), ("profile_pressure_2", 450.0), ("standby_position", -0.01)] {
        let e = c.set_real(&[vr(name)], &[value]).unwrap_err();
        assert!(e.message.contains(name), "{name}: {}", e.message);
    }
    for (name, value) in [("profile_points", 9), ("profile_points", -1), ("stroke_mode", 2)] {
        let e = c.set_integer(&[vr(name)], &[value]).unwrap_err();
        assert!(e.message.contains(name), "{name}: {}", e.message);
    }
}

/// With stroke_mode = 1 and every other value at its default the controller starts in
/// standby and holds the cushion there: at standby_position with the pump at rest, the
/// command within the rate limit of the last at every sample.
#[test]
fn stroke_mode_starts_in_standby_and_reports_its_phase() {
    let mut c = initialized(|c| {
        set_int(c, "stroke_mode", 1);
        set(c, "position", 0.01);
        set(c, "pressure", 8.6);
    });
    assert_eq!(get_int(&mut c, "cycle_phase"), 1);
    let mut last = get(&mut c, "pump_speed_cmd");
    for k in 0..50 {
        c.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        let u = get(&mut c, "pump_speed_cmd");
        assert!((u - last).abs() <= 100.0 + 1e-9 && u.is_finite(), "{last} -> {u}");
        last = u;
        assert_eq!(get_int(&mut c, "cycle_phase"), 1);
    }
    assert!(last.abs() < 10.0, "a cushion at standby needs no flow: {last} rpm");
    assert_eq!(get(&mut c, "position_reference"), 0.01);
    // A pressure rise of 20 bar is contact: the draw on the 100 bar profile.
    set(&mut c, "pressure", 28.6);
    c.do_step(0.05, 1e-3).unwrap();
    assert_eq!(get_int(&mut c, "cycle_phase"), 3);
    assert_eq!(get(&mut c, "pressure_reference"), 100.0);
}

/// With profile_points = 0 the draw tracks SPEC §3's reference source (here the
/// pressure_ref input), not a profile.
#[test]
fn a_draw_without_profile_points_tracks_the_reference_input() {
    let mut c = initialized(|c| {
        set_int(c, "stroke_mode", 1);
        set_int(c, "profile_points", 0);
        set_int(c, "ref_profile", 1);
        set(c, "pressure_ref", 55.0);
        set(c, "position", 0.01);
        set(c, "pressure", 8.6);
    });
    for k in 0..30 {
        c.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(get_int(&mut c, "cycle_phase"), 1);
    set(&mut c, "pressure", 20.0);
    c.do_step(0.03, 1e-3).unwrap();
    assert_eq!(get_int(&mut c, "cycle_phase"), 3);
    assert_eq!(get(&mut c, "pressure_reference"), 55.0);
}
