//! The plant's FMI interface through the safe side of the export layer: the
//! variable table, the committed modelDescription, and behaviour that only the
//! interface adds (units, profiles, sensor sampling, end of stroke).

use fmi2::{Context, Instance, Model, Status};
use fmu_plant::DieCushionPlant;
use fmu_plant::physics::PlantParams;

type Plant = Instance<DieCushionPlant>;

fn vr(name: &str) -> u32 {
    DieCushionPlant::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn new_plant() -> Plant {
    let sink: fmi2::instance::LogSink = Box::new(|status: Status, _: &str, message: &str| eprintln!("{status:?}: {message}"));
    Instance::new("plant", false, sink, Context::default()).unwrap()
}

fn set(p: &mut Plant, name: &str, value: f64) {
    p.set_real(&[vr(name)], &[value]).unwrap();
}

fn get(p: &mut Plant, name: &str) -> f64 {
    let mut v = [0.0];
    p.get_real(&[vr(name)], &mut v).unwrap();
    v[0]
}

fn initialized(configure: impl FnOnce(&mut Plant)) -> Plant {
    let mut p = new_plant();
    p.setup_experiment(0.0, None).unwrap();
    configure(&mut p);
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p
}

fn run(p: &mut Plant, until: f64, h: f64, mut each: impl FnMut(&mut Plant)) {
    let n = (until / h).round() as usize;
    for k in 0..n {
        p.do_step(k as f64 * h, h).unwrap();
        each(p);
    }
}

#[test]
fn the_variable_table_is_consistent() {
    fmi2::variable::check_table(DieCushionPlant::variables()).unwrap();
}

#[test]
fn the_committed_model_description_is_fresh() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/DieCushionPlant.xml");
    fmi2::model_description::ensure_committed(&path, &fmu_plant::model_description()).unwrap();
}

#[test]
fn table_start_values_equal_the_spec_parameters() {
    let p = new_plant();
    assert_eq!(p.model().params(), &PlantParams::default(), "the interface starts must be the SPEC table");
}

#[test]
fn interface_units_are_engineering_units_over_si_inside() {
    let mut p = initialized(|p| set(p, "relief_pressure", 200.0));
    assert_eq!(p.model().params().relief_pressure, 200e5);
    assert!((get(&mut p, "pressure") - 10.0).abs() < 1e-9, "initial pressure in bar");
    // Equilibrium at 20 mm/s and 10 bar: (A_p v − C_t p_L)/D_p · 60 = 649.71 rpm.
    let n = get(&mut p, "pump_speed");
    assert!((n - 649.714).abs() < 0.01, "pump speed {n} rpm");
    // Cushion force A_p p_L = 3.436e-3 · 1e6 = 3436 N.
    assert!((get(&mut p, "cushion_force") - 3436.0).abs() < 1e-6);
    // Flow in L/min: A_p v − C_t p_L = 6.822e-5 m³/s = 4.093 L/min (ripple changes it by < 1 %).
    let q = get(&mut p, "pump_flow");
    assert!((q - 4.093).abs() < 0.05, "pump flow {q} L/min");
}

#[test]
fn the_plant_holds_equilibrium_when_the_pump_follows_the_flow() {
    let mut p = initialized(|p| set(p, "pump_speed_cmd", 649.714));
    let mut worst: f64 = 0.0;
    run(&mut p, 0.5, 1e-3, |p| worst = worst.max((get(p, "pressure") - 10.0).abs()));
    // The ripple (±0.75 % of the flow at 450 Hz... 97 Hz here) moves the pressure by
    // a fraction of a bar; no drift.
    assert!(worst < 0.5, "pressure strayed {worst} bar from 10 bar");
}

#[test]
fn sensor_noise_is_seeded_sampled_and_independent_of_the_communication_step() {
    let trace = |h: f64, seed: f64| {
        let mut p = initialized(|p| {
            set(p, "pump_speed_cmd", 649.714);
            p.set_integer(&[vr("noise_seed")], &[seed as i32]).unwrap();
        });
        let mut samples = Vec::new();
        run(&mut p, 0.2, h, |p| {
            let t = p.time();
            // Compare at the common grid of the two step sizes.
            if ((t / 1e-3).round() * 1e-3 - t).abs() < 1e-12 {
                samples.push(get(p, "pressure_sensor") - get(p, "pressure"));
            }
        });
        samples
    };
    let coarse = trace(1e-3, 1.0);
    let fine = trace(0.5e-3, 1.0);
    assert_eq!(coarse.len(), 200);
    for (a, b) in coarse.iter().zip(&fine) {
        assert!((a - b).abs() < 1e-9, "noise differs between step sizes: {a} vs {b}");
    }
    let std = (coarse.iter().map(|e| e * e).sum::<f64>() / coarse.len() as f64).sqrt();
    // σ = 0.3 bar; the sample std of 200 draws is within ±15 % with overwhelming odds.
    assert!((std - 0.3).abs() < 0.045, "noise std {std} bar");
    let other = trace(1e-3, 2.0);
    assert!(coarse.iter().zip(&other).any(|(a, b)| a != b), "another seed gives other noise");
}

#[test]
fn the_sine_profile_moves_the_slide_by_its_integral() {
    let mut p = initialized(|p| {
        p.set_integer(&[vr("slide_profile")], &[fmu_plant::interface::profile::SINE]).unwrap();
        set(p, "pump_speed_cmd", 0.0);
    });
    assert_eq!(get(&mut p, "velocity"), 0.0, "sin(0) = 0");
    // Slide travel of 30 mm/s·sin(2π·0.2 t) over 1 s: 0.03/(2π·0.2)·(1 − cos(0.4π)) = 16.485 mm.
    // The piston lags by the contact compression F_c/K, with the quasi-static contact
    // force F_c = A_p p_L + B_p v + F_k − m g (Stribeck part negligible at 28 mm/s); at
    // t = 0 the slide already pressed the contact by (A_p·10 bar − m g)/K = 9.86 µm.
    run(&mut p, 1.0, 1e-3, |_| {});
    let slide = 0.03 / (2.0 * std::f64::consts::PI * 0.2) * (1.0 - (0.4 * std::f64::consts::PI).cos());
    let contact = (get(&mut p, "cushion_force") + 3000.0 * get(&mut p, "velocity") + 1200.0 - 300.0 * 9.81) / 5e7;
    let initial = (3436.0 - 300.0 * 9.81) / 5e7;
    let expected = initial + slide - contact;
    let x = get(&mut p, "position");
    assert!((x - expected).abs() < 1e-6, "position {x} m, expected {expected} m");
}

#[test]
fn the_end_of_stroke_is_a_mechanical_stop_not_a_nan() {
    let mut p = initialized(|p| {
        set(p, "initial_position", 0.195);
        set(p, "pump_speed_cmd", 1500.0);
    });
    run(&mut p, 1.0, 1e-3, |_| {});
    let x = get(&mut p, "position");
    assert!(x.is_finite() && x > 0.2 && x < 0.2 + 2e-3, "piston at {x} m, stroke 0.2 m");
    assert!(get(&mut p, "pressure").is_finite());
}

#[test]
fn a_bad_parameter_set_is_refused_at_exit_of_initialization() {
    let mut p = new_plant();
    // A negative mass is outside the declared min and refused where it is set; 0 is
    // inside it (a strict > 0 is declared as min = 0) and refused on exit.
    let e = p.set_real(&[vr("moving_mass")], &[-1.0]).unwrap_err();
    assert!(e.message.contains("moving_mass") && e.message.contains("-1"), "{}", e.message);
    set(&mut p, "moving_mass", 0.0);
    p.enter_initialization_mode().unwrap();
    let e = p.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("moving_mass"), "{}", e.message);
    set(&mut p, "moving_mass", 300.0);
    set(&mut p, "initial_position", 0.5);
    let e = p.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("initial_position"), "{}", e.message);
}

/// Every output after each of `n` steps from `t0`, with a pump command that varies.
fn trajectory(p: &mut Plant, t0: f64, n: usize) -> Vec<Vec<f64>> {
    let outputs: Vec<u32> = DieCushionPlant::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == fmi2::Causality::Output)
        .map(|(i, _)| i as u32)
        .collect();
    (0..n)
        .map(|k| {
            set(p, "pump_speed_cmd", 300.0 + 200.0 * (k as f64 * 0.05).sin());
            p.do_step(t0 + k as f64 * 1e-3, 1e-3).unwrap();
            let mut y = vec![0.0; outputs.len()];
            p.get_real(&outputs, &mut y).unwrap();
            y
        })
        .collect()
}

#[test]
fn a_saved_state_restores_bit_identically_here_and_in_a_fresh_instance() {
    let mut p = initialized(|_| {});
    trajectory(&mut p, 0.0, 200);
    let saved = p.save_state().unwrap();
    let first = trajectory(&mut p, 0.2, 300);
    p.restore_state(&saved).unwrap();
    assert_eq!(trajectory(&mut p, 0.2, 300), first, "restore in the same instance");
    let mut fresh = new_plant();
    fresh.restore_state(&saved).unwrap();
    assert_eq!(fresh.state(), fmi2::State::StepComplete);
    assert_eq!(trajectory(&mut fresh, 0.2, 300), first, "restore in a fresh instance");
}

#[test]
fn a_controller_state_is_refused_by_the_plant() {
    let p = initialized(|_| {});
    let mut bytes = p.save_state().unwrap();
    // Change the GUID's first hex digit inside the header: another model's state.
    let at = bytes.iter().position(|&b| b == b'{').unwrap() + 1;
    bytes[at] = if bytes[at] == b'0' { b'1' } else { b'0' };
    let mut q = new_plant();
    let e = q.restore_state(&bytes).unwrap_err();
    assert!(e.message.contains("GUID"), "{}", e.message);
    assert_eq!(q.state(), fmi2::State::Instantiated, "unchanged");
}

/// The crank profile (4) at its defaults starts in equilibrium at the crank's velocity at
/// t = 0: 30.1886 mm/s (r ω [sin φ + λ sin φ cos φ/√(1 − λ² sin² φ)] at 130°, 3 strokes
/// per minute, r = 0.15 m, λ = 0.25), the pump at (A_p v − C_t p_L)/D_p · 60 =
/// (1.03728e-4 − 5e-7)/6.3e-6 · 60 = 983.12 rpm; the servo profile (5) at its
/// slide_speed, 20 mm/s, speeding up to slide_speed_2, 35 mm/s, from 1.05 s over 50 ms.
#[test]
fn the_crank_and_servo_profiles_start_in_equilibrium_at_their_initial_speed() {
    let mut p = initialized(|p| p.set_integer(&[vr("slide_profile")], &[fmu_plant::interface::profile::CRANK]).unwrap());
    let v = get(&mut p, "velocity");
    assert!((v - 0.0301886).abs() < 1e-7, "{v} m/s");
    let n = get(&mut p, "pump_speed");
    let hand = (3.436e-3 * v - 5e-13 * 1e6) / 6.3e-6 * 60.0;
    assert!((n - hand).abs() < 1e-6 && (n - 983.12).abs() < 0.01, "{n} rpm, hand {hand}");
    assert!((get(&mut p, "pressure") - 10.0).abs() < 1e-12);

    let mut s = initialized(|p| {
        p.set_integer(&[vr("slide_profile")], &[fmu_plant::interface::profile::SERVO]).unwrap();
        set(p, "pump_speed_cmd", 649.714);
    });
    assert_eq!(get(&mut s, "velocity"), 0.02);
    assert!((get(&mut s, "pump_speed") - 649.714).abs() < 0.01);
    // Holding the equilibrium command, the pressure stays put until the change; then the
    // faster slide displaces 15 mm/s more than the pump passes, and the pressure builds at
    // β_e/V_1 · A_p · 15 mm/s / (1 + κ) ≈ 1.016e12 · 5.15e-5 / 1.24 Pa/s ≈ 420 bar/s once the
    // change is done (κ = β_e A_p² / (V_1 K) ≈ 0.24: the contact yields as the force
    // rises). From 1.05 s to 1.15 s that is 0.025 s of the cosine's mean half plus 0.05 s
    // at the full difference: ≈ 31 bar on top of 10 bar.
    let mut before = 0.0f64;
    run(&mut s, 1.05, 1e-3, |p| before = before.max((get(p, "pressure") - 10.0).abs()));
    assert!(before < 0.5, "pressure strayed {before} bar before the change");
    for k in 0..100 {
        s.do_step(1.05 + k as f64 * 1e-3, 1e-3).unwrap();
    }
    let p = get(&mut s, "pressure");
    assert!(p > 38.0 && p < 48.0, "{p} bar at 1.15 s");
}

/// The contact force output: the static balance at 20 mm/s and 10 bar (A_p p_L + B_p v +
/// F_f(v) − m_t g = 1753.58 N); a pump run far faster than the displaced flow lets the
/// cushion fall away from the slide, and the contact force drops to exactly 0.
#[test]
fn the_contact_force_shows_the_loss_of_contact() {
    let mut p = initialized(|p| set(p, "pump_speed_cmd", 649.714));
    let f = get(&mut p, "contact_force");
    assert!((f - 1753.58).abs() < 0.01, "{f} N");
    set(&mut p, "pump_speed_cmd", 1500.0);
    let mut lost = false;
    run(&mut p, 0.3, 1e-3, |p| lost |= get(p, "contact_force") == 0.0);
    assert!(lost, "the contact should open at 1500 rpm with the slide at 20 mm/s");
}

/// A crank whose rod cannot reach around it is refused when initialization ends.
#[test]
fn a_bad_crank_is_refused() {
    let mut p = new_plant();
    p.set_integer(&[vr("slide_profile")], &[fmu_plant::interface::profile::CRANK]).unwrap();
    set(&mut p, "crank_rod_ratio", 1.0);
    p.enter_initialization_mode().unwrap();
    let e = p.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("crank_rod_ratio"), "{}", e.message);
}
