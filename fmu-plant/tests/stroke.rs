//! SPEC §6 on the plant: the slide from a gap, the damped contact and its located
//! crossings, external press positions, the pump turning backwards, the energy outputs.

use fmi2::{Context, Instance, Model, Status};
use fmu_plant::DieCushionPlant;
use fmu_plant::interface::{profile, slide_input};
use fmu_plant::physics::{PlantParams, SlideProfile, at_rest, integrate_profile_refined, outputs, Drive};

type Plant = Instance<DieCushionPlant>;

const BAR: f64 = 1e5;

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

fn set_int(p: &mut Plant, name: &str, value: i32) {
    p.set_integer(&[vr(name)], &[value]).unwrap();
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

/// The impact scenario of SPEC §6: the cushion at rest at 50 mm and 10 bar, the slide
/// 10 mm above it at 40 mm/s, the pump held still; contact at t = 0.25 s.
fn impact(p: &mut Plant) {
    set(p, "slide_speed", 0.04);
    set(p, "initial_gap", 0.01);
    set(p, "initial_position", 0.05);
    set(p, "pump_speed_cmd", 0.0);
}

/// One communication point: time, contact force (N), pressure (bar), piston position (m).
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    force: f64,
    pressure: f64,
    position: f64,
}

/// The impact run through the FMU's interface at communication step `h` up to `until`.
fn impact_run(h: f64, until: f64) -> Vec<Sample> {
    let mut p = initialized(impact);
    let n = (until / h).round() as usize;
    (1..=n)
        .map(|k| {
            p.do_step((k - 1) as f64 * h, h).unwrap();
            Sample {
                t: k as f64 * h,
                force: get(&mut p, "contact_force"),
                pressure: get(&mut p, "pressure"),
                position: get(&mut p, "position"),
            }
        })
        .collect()
}

/// The same run on the physics alone with plain RK4 at 5 µs (no mode refinement, no
/// event location: the reference owes nothing to the code under test), sampled every 1 ms.
fn impact_reference(until: f64) -> Vec<Sample> {
    impact_physics(until, 5e-6, 1, 1e-3)
}

fn impact_physics(until: f64, step: f64, refinement: u32, comm: f64) -> Vec<Sample> {
    let p = PlantParams::default();
    let mut s = at_rest(&p, 10.0 * BAR, 0.05, 0.01);
    let slide = SlideProfile::Constant { speed: 0.04 };
    let n = (until / comm).round() as usize;
    (1..=n)
        .map(|k| {
            let t = (k - 1) as f64 * comm;
            integrate_profile_refined(&p, &mut s, 0.0, &slide, 0.0, t, comm, step, refinement);
            let d = Drive { shaft_speed_ref: 0.0, slide_velocity: 0.04 };
            let y = outputs(&p, &s, &d);
            Sample { t: t + comm, force: y.contact_force, pressure: y.load_pressure / BAR, position: y.piston_position }
        })
        .collect()
}

/// The largest contact force in the first 5 ms after contact (the impact's spike) and the
/// largest pressure in the first 100 ms (SPEC §6's impact-peak window), over `samples`.
fn peaks(samples: &[Sample], contact: f64) -> (f64, f64) {
    let max_in = |window: f64, f: fn(&Sample) -> f64| {
        samples.iter().filter(|s| s.t >= contact && s.t <= contact + window).map(f).fold(f64::NEG_INFINITY, f64::max)
    };
    (max_in(5e-3, |s| s.force), max_in(0.1, |s| s.pressure))
}

/// SPEC §6: the impact's peaks do not depend on the communication step. The slide hits
/// the cushion at rest from a 10 mm gap at 40 mm/s (the damped contact's force jumps to
/// c_c · 40 mm/s = 2 kN at the touch, then rings up to ≈ 5 kN). Runs at 1 ms and 0.1 ms
/// communication steps, compared at the shared 1 ms points, agree in the peak contact
/// force and the peak pressure within 1e-5 relative (measured: 2.6e-6 and 1e-8), and
/// both agree with a plain RK4 reference at 5 µs within the accuracy test's 0.05 bar and
/// 1 µm at every point, and in the force peak within 1e-4 (measured 2.6e-5; most of it
/// the reference's own first-order error at the touch, which it does not locate).
#[test]
fn the_impact_peaks_do_not_depend_on_the_communication_step() {
    let until = 0.40;
    let coarse = impact_run(1e-3, until);
    let fine = impact_run(1e-4, until);
    let shared: Vec<Sample> = fine.iter().copied().skip(9).step_by(10).collect();
    assert_eq!(shared.len(), coarse.len());
    for (a, b) in coarse.iter().zip(&shared) {
        assert!((a.t - b.t).abs() < 1e-9, "{} vs {}", a.t, b.t);
    }
    // The touch, from the fine run: before it the contact force is exactly 0.
    let touch = fine.iter().find(|s| s.force > 0.0).expect("the slide never arrived").t;
    assert!((touch - 0.2497).abs() < 1e-3, "contact at {touch} s");
    assert!(fine.iter().filter(|s| s.t < touch).all(|s| s.force == 0.0));
    let contact = touch - 1e-3;
    let (f_1ms, p_1ms) = peaks(&coarse, contact);
    let (f_01ms, p_01ms) = peaks(&shared, contact);
    let (f_fine, _) = peaks(&fine, contact);
    let reference = impact_reference(until);
    let (f_ref, p_ref) = peaks(&reference, contact);
    eprintln!(
        "impact peaks on the 1 ms points: F_c {f_1ms:.3} N (1 ms step), {f_01ms:.3} N (0.1 ms step), {f_ref:.3} N (RK4 5 µs); \
         p_L {p_1ms:.5} / {p_01ms:.5} / {p_ref:.5} bar; F_c peak on the 0.1 ms points {f_fine:.3} N"
    );
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    eprintln!("relative: F_c {:.2e}, p_L {:.2e}", rel(f_1ms, f_01ms), rel(p_1ms, p_01ms));
    assert!(f_1ms > 4500.0 && f_1ms < 5500.0, "impact peak {f_1ms} N");
    assert!(rel(f_1ms, f_01ms) < 1e-5, "F_c peak {f_1ms} vs {f_01ms} N");
    assert!(rel(p_1ms, p_01ms) < 1e-5, "p_L peak {p_1ms} vs {p_01ms} bar");
    for run in [&coarse, &shared] {
        let (dp, dx) = run.iter().zip(&reference).fold((0.0f64, 0.0f64), |(dp, dx), (a, r)| {
            (dp.max((a.pressure - r.pressure).abs()), dx.max((a.position - r.position).abs()))
        });
        eprintln!("against RK4 at 5 µs: Δp {dp:.2e} bar, Δx {dx:.2e} m");
        assert!(dp < 0.05 && dx < 1e-6, "Δp {dp} bar, Δx {dx} m");
    }
    assert!(rel(f_1ms, f_ref) < 1e-4, "F_c peak {f_1ms} vs the reference's {f_ref} N");
}


/// With a gap the cushion starts at rest at `initial_position` with p_L =
/// `initial_pressure`, the slide `initial_gap` above it, no contact force.
#[test]
fn a_gap_starts_the_cushion_at_rest_below_the_slide() {
    let mut p = initialized(|p| {
        set(p, "initial_gap", 0.02);
        set(p, "initial_position", 0.03);
        set(p, "initial_pressure", 12.0);
    });
    assert_eq!(get(&mut p, "position"), 0.03);
    assert_eq!(get(&mut p, "velocity"), 0.0);
    assert!((get(&mut p, "pressure") - 12.0).abs() < 1e-12);
    assert!((get(&mut p, "slide_position") - 0.01).abs() < 1e-15);
    assert_eq!(get(&mut p, "contact_force"), 0.0);
    assert_eq!(get(&mut p, "mechanical_work"), 0.0);
    assert_eq!(get(&mut p, "electrical_energy"), 0.0);
    // The slide at 20 mm/s closes the 20 mm in 1 s; half a second on it is 10 mm nearer.
    for k in 0..500 {
        p.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert!((get(&mut p, "slide_position") - 0.02).abs() < 1e-12);
    assert_eq!(get(&mut p, "contact_force"), 0.0);
}

/// New parameters outside their declared bounds are refused where they are set, with a
/// message naming the variable and the value.
#[test]
fn bad_stroke_parameters_are_refused_by_name() {
    let mut p = new_plant();
    for (name, bad) in [("initial_gap", -0.01), ("contact_damping", -1.0)] {
        let e = p.set_real(&[vr(name)], &[bad]).unwrap_err();
        assert!(e.message.contains(name) && e.message.contains(&bad.to_string()), "{}", e.message);
        assert_eq!(e.status, Status::Error);
    }
    let e = p.set_integer(&[vr("slide_input")], &[2]).unwrap_err();
    assert!(e.message.contains("slide_input") && e.message.contains('2'), "{}", e.message);
}

/// slide_input = position_and_velocity: at each communication point the slide is where
/// `press_position` says, moved on by `slide_velocity` within the step, so a press whose
/// velocity input lags its position (here: the velocity at the step's start of a
/// decelerating press) cannot make the slide drift. With slide_input = velocity the same
/// inputs integrate into a position that drifts from the press: the held velocity's
/// error sums to Δv · h/2 = (0.04 − 0.04 cos 2) m/s · 5 ms ≈ 0.28 mm over the run.
#[test]
fn the_press_position_input_keeps_the_slide_where_the_press_is() {
    // A press slide decelerating on a cosine from 40 mm/s, in the cushion's frame,
    // 5 mm above the blank holder at t = 0.
    let press = |t: f64| -0.005 + 0.04 * (2.0 * t).sin() / 2.0;
    let press_v = |t: f64| 0.04 * (2.0 * t).cos();
    let run = |mode: i32| {
        let mut p = initialized(|p| {
            set_int(p, "slide_profile", profile::EXTERNAL);
            set_int(p, "slide_input", mode);
            set(p, "initial_gap", 0.005);
            set(p, "initial_position", 0.0);
            set(p, "press_position", press(0.0));
            set(p, "slide_velocity", press_v(0.0));
        });
        assert!((get(&mut p, "slide_position") - press(0.0)).abs() < 1e-15);
        let h = 1e-2;
        let mut worst: f64 = 0.0;
        for k in 0..100 {
            let t = k as f64 * h;
            set(&mut p, "press_position", press(t));
            set(&mut p, "slide_velocity", press_v(t));
            p.do_step(t, h).unwrap();
            let x = get(&mut p, "slide_position");
            if mode == slide_input::POSITION_AND_VELOCITY {
                // Exactly the press's position moved on by the held velocity.
                assert!((x - (press(t) + press_v(t) * h)).abs() < 1e-15, "{x} at {t}");
            }
            worst = worst.max((x - press(t + h)).abs());
        }
        worst
    };
    let with_position = run(slide_input::POSITION_AND_VELOCITY);
    let velocity_only = run(slide_input::VELOCITY);
    eprintln!("largest slide offset from the press: {with_position:.2e} m (position and velocity), {velocity_only:.2e} m (velocity)");
    // Within one step the held velocity errs by at most |a| h²/2 = 80 mm/s² · 1e-4 s² / 2.
    assert!(with_position <= 0.08 * 1e-4 / 2.0 + 1e-12, "{with_position}");
    assert!(velocity_only > 2.5e-4, "{velocity_only}");
}

/// The return stroke (SPEC §6): the slide gone upward, the pump turning backwards at
/// −600 rpm pumps oil from the low side into the chamber and lifts the cushion; the motor
/// then drives (P_el > 0) and the electrical energy grows. The mean lift speed is the
/// pump's flow over the area: 600/60 · 6.3 cm³ / 34.36 cm² = 18.3 mm/s, less the leakage
/// (the cushion rings on the oil spring about it: lightly damped, ≈ 50 Hz).
#[test]
fn a_negative_pump_speed_lifts_the_cushion_and_the_motor_drives() {
    // The slide rises away from the cushion: an external press (a built-in profile that
    // never reaches the blank holder is refused, see below).
    let mut p = initialized(|p| {
        set_int(p, "slide_profile", profile::EXTERNAL);
        set(p, "slide_velocity", -0.05);
        set(p, "initial_gap", 0.01);
        set(p, "initial_position", 0.15);
        set(p, "pump_speed_cmd", -600.0);
        set_int_bool(p, "ripple", false);
        set_int_bool(p, "sensor_noise", false);
    });
    let h = 1e-3;
    let (mut power_min, mut x_100ms) = (f64::INFINITY, 0.0);
    for k in 0..500 {
        p.do_step(k as f64 * h, h).unwrap();
        if k + 1 == 100 {
            x_100ms = get(&mut p, "position");
        }
        if k >= 100 {
            power_min = power_min.min(get(&mut p, "electrical_power"));
        }
        assert_eq!(get(&mut p, "contact_force"), 0.0);
    }
    let speed = get(&mut p, "pump_speed");
    let lift = x_100ms - get(&mut p, "position");
    let v = -lift / 0.4;
    let energy = get(&mut p, "electrical_energy");
    eprintln!("return stroke: pump {speed:.1} rpm, cushion {v:.5} m/s, lifted {lift:.4} m from 0.1 to 0.5 s, P_el >= {power_min:.1} W, E_el {energy:.2} J, p_L {:.3} bar", get(&mut p, "pressure"));
    assert!((speed + 600.0).abs() < 1.0, "{speed} rpm");
    assert!((v + 0.0183).abs() < 0.0005, "mean {v} m/s");
    assert!(power_min > 0.0, "{power_min} W");
    assert!(energy > 0.0, "{energy} J");
    assert!(get(&mut p, "mechanical_work") == 0.0);
}

fn set_int_bool(p: &mut Plant, name: &str, value: bool) {
    p.set_boolean(&[vr(name)], &[value]).unwrap();
}

/// The energies are integrals of the power outputs: their change over a run equals the
/// trapezoidal integral of F_c v_s and of P_el over 10 µs samples within a part in a
/// thousand (the drive's current loop moves P_el within a tenth of a millisecond when the
/// pump command steps). E1-like at 20 mm/s with the pump stopped at 0.1 s: the slide does work on
/// the cushion and the motor, braking, returns energy (E_el < 0).
#[test]
fn the_energy_outputs_integrate_the_powers() {
    let mut p = initialized(|p| {
        set(p, "pump_speed_cmd", 649.714);
        set_int_bool(p, "sensor_noise", false);
    });
    let h = 1e-5;
    let (mut work, mut energy) = (0.0, 0.0);
    let mut prev = (get(&mut p, "contact_force") * 0.02, get(&mut p, "electrical_power"));
    for k in 0..30000 {
        let t = k as f64 * h;
        if t >= 0.1 - 1e-12 {
            set(&mut p, "pump_speed_cmd", 0.0);
        }
        p.do_step(t, h).unwrap();
        let now = (get(&mut p, "contact_force") * 0.02, get(&mut p, "electrical_power"));
        work += 0.5 * h * (prev.0 + now.0);
        energy += 0.5 * h * (prev.1 + now.1);
        prev = now;
    }
    let (w, e) = (get(&mut p, "mechanical_work"), get(&mut p, "electrical_energy"));
    eprintln!("E1-like 0.3 s: W_mech {w:.4} J (trapezoid {work:.4}), E_el {e:.4} J (trapezoid {energy:.4})");
    assert!(w > 10.0 && (w - work).abs() < 1e-3 * w, "{w} vs {work}");
    assert!((e - energy).abs() < 1e-3 * e.abs().max(1.0), "{e} vs {energy}");
    assert!(e < 0.0, "{e} J");
}

/// The crank profile gives the whole stroke: from 20 mm above, down onto the cushion,
/// through bottom dead centre and back up; the contact lets go on the way up (never
/// pulls) and the run stays finite. Pump held, so the relief valve takes the flow.
#[test]
fn the_crank_runs_the_whole_stroke_and_lets_go_after_bdc() {
    let mut p = initialized(|p| {
        set_int(p, "slide_profile", profile::CRANK);
        set(p, "crank_speed", 10.0);
        set(p, "crank_start_angle", 120.0);
        set(p, "initial_gap", 0.02);
        set(p, "initial_position", 0.02);
        set(p, "pump_speed_cmd", 0.0);
    });
    // BDC after 60° at 60°/s.
    let (h, bdc) = (1e-3, 1.0);
    let (mut touched, mut let_go, mut deepest) = (None, None, 0.0f64);
    let mut prev_slide = get(&mut p, "slide_position");
    for k in 0..2000 {
        let t = (k + 1) as f64 * h;
        p.do_step(k as f64 * h, h).unwrap();
        let (f, xs) = (get(&mut p, "contact_force"), get(&mut p, "slide_position"));
        assert!(f >= 0.0 && f.is_finite());
        if f > 0.0 && touched.is_none() {
            touched = Some(t);
        }
        if touched.is_some() && f == 0.0 && let_go.is_none() {
            let_go = Some(t);
        }
        if t < bdc - 2e-3 {
            assert!(xs > prev_slide, "slide not descending at {t}");
        } else if t > bdc + 2e-3 {
            assert!(xs < prev_slide, "slide not rising at {t}");
        }
        deepest = deepest.max(xs);
        prev_slide = xs;
    }
    let (touched, let_go) = (touched.expect("never touched"), let_go.expect("never let go"));
    eprintln!("crank: contact at {touched:.3} s, let go at {let_go:.3} s, slide deepest {deepest:.4} m, BDC at {bdc} s");
    assert!(touched < bdc && let_go > bdc, "{touched} {let_go}");
    assert_eq!(get(&mut p, "contact_force"), 0.0);
}

/// A gap the built-in slide profile never closes is refused at the exit of
/// initialization, with a message naming `initial_gap` and the profile.
#[test]
fn a_gap_the_slide_never_closes_is_refused() {
    // The sine's slide comes down at most 2A/ω = 2 · 0.03 / (2π · 0.2) = 47.7 mm. From 170°
    // the crank (r = 0.15 m, λ = 0.25) has s(π) − s(170°) ≈ 1.7 mm left to BDC. The servo
    // change goes down 10 mm at 20 mm/s, then turns back within 0.2 s: ≈ 11 mm at most.
    type Case = (&'static str, i32, &'static [(&'static str, f64)], f64, bool);
    let cases: &[Case] = &[
        ("sine, 50 mm gap", profile::SINE, &[("slide_amplitude", 0.03), ("slide_frequency", 0.2)], 0.05, false),
        ("sine, 40 mm gap", profile::SINE, &[("slide_amplitude", 0.03), ("slide_frequency", 0.2)], 0.04, true),
        ("constant, rising", profile::CONSTANT, &[("slide_speed", -0.02)], 0.01, false),
        ("constant, falling", profile::CONSTANT, &[("slide_speed", 0.02)], 0.15, true),
        ("crank near BDC", profile::CRANK, &[("crank_start_angle", 170.0)], 0.01, false),
        ("crank from TDC", profile::CRANK, &[("crank_start_angle", 0.0)], 0.15, true),
        (
            "servo turning back",
            profile::SERVO,
            &[("slide_speed", 0.02), ("slide_speed_2", -0.02), ("slide_change_time", 0.5), ("slide_change_duration", 0.2)],
            0.02,
            false,
        ),
    ];
    for &(what, code, values, gap, accepted) in cases {
        let mut p = new_plant();
        p.setup_experiment(0.0, None).unwrap();
        set_int(&mut p, "slide_profile", code);
        for &(name, value) in values {
            set(&mut p, name, value);
        }
        set(&mut p, "initial_gap", gap);
        p.enter_initialization_mode().unwrap();
        let result = p.exit_initialization_mode();
        if accepted {
            assert!(result.is_ok(), "{what}: refused: {:?}", result.err().map(|e| e.message));
        } else {
            let e = result.expect_err(what);
            assert!(e.message.contains("initial_gap") && e.message.contains("never reaches"), "{what}: {}", e.message);
            assert_eq!(e.status, Status::Error, "{what}");
        }
    }
}
