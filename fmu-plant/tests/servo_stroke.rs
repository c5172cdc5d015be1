//! The `servo_stroke` slide profile: a servo press's whole stroke, repeated, its position
//! in closed form. Hand-computed points, continuity, periodicity over ten strokes (the
//! plant's slide position included), the refusals, and a whole stroke through the FMU's
//! interface with the pump held still, making and losing contact.

use fmi2::{Context, Instance, Model, Status};
use fmu_plant::DieCushionPlant;
use fmu_plant::interface::profile;
use fmu_plant::physics::{SERVO_SEGMENTS, ServoPlan, ServoStroke};

type Plant = Instance<DieCushionPlant>;

/// The interface's defaults, in SI: 12 strokes per minute, top 200 mm above the cushion's
/// top, approach 0.3 m/s, ramps of 2 m/s², draw at 0.03 m/s from 20 mm above the cushion's
/// top to a bottom dead centre 60 mm below it, 0.1 s dwell, return at 0.3 m/s.
fn defaults() -> ServoStroke {
    ServoStroke {
        stroke_rate: 12.0 / 60.0,
        top_position: -0.2,
        approach_speed: 0.3,
        acceleration: 2.0,
        draw_start: -0.02,
        draw_speed: 0.03,
        bdc_position: 0.06,
        dwell_time: 0.1,
        return_speed: 0.3,
    }
}

fn plan() -> ServoPlan {
    let s = defaults();
    s.validate().expect("the defaults describe a stroke");
    s.plan_unchecked()
}

/// The stroke's instants by hand (s from the period's start): the approach is 0.15 s of
/// ramp (22.5 mm), 0.135 s of slowing from 0.3 to 0.03 m/s (22.275 mm), and the
/// 135.225 mm between at 0.3 m/s (0.45075 s), so the draw starts at 0.73575 s; the draw
/// runs 80 mm less the 0.225 mm of its 15 ms stop at 0.03 m/s (2.659167 s): BDC at
/// 3.409917 s; the return's 260 mm are two ramps of 22.5 mm and 215 mm at 0.3 m/s.
const DRAW_START: f64 = 0.15 + 0.45075 + 0.135;
const BDC: f64 = DRAW_START + 0.079775 / 0.03 + 0.015;
const TOP: f64 = BDC + 0.1 + 0.15 + 0.215 / 0.3 + 0.15;

#[test]
fn the_stroke_passes_through_hand_computed_points() {
    let plan = plan();
    assert_eq!(plan.period, 5.0);
    let points = [
        // (t, x, v)
        (0.0, -0.2, 0.0),
        (0.1, -0.2 + 0.5 * 2.0 * 0.01, 0.2),
        (0.15, -0.1775, 0.3),
        (0.3, -0.1775 + 0.3 * 0.15, 0.3),
        (0.15 + 0.45075 + 0.1, -0.1775 + 0.135225 + 0.3 * 0.1 - 0.5 * 2.0 * 0.01, 0.1),
        (DRAW_START, -0.02, 0.03),
        (1.0, -0.02 + 0.03 * (1.0 - DRAW_START), 0.03),
        (BDC - 0.005, 0.06 - 0.5 * 2.0 * 0.005 * 0.005, 0.01),
        (BDC, 0.06, 0.0),
        (BDC + 0.05, 0.06, 0.0),
        (BDC + 0.1 + 0.1, 0.06 - 0.01, -0.2),
        (BDC + 0.1 + 0.15 + 0.5, 0.06 - 0.0225 - 0.15, -0.3),
        (TOP - 0.05, -0.2 + 0.5 * 2.0 * 0.05 * 0.05, -0.1),
        (TOP, -0.2, 0.0),
        (4.9, -0.2, 0.0),
        (5.1, -0.19, 0.2),
    ];
    for (t, x, v) in points {
        let (xs, vs) = plan.sample(t);
        assert!((xs - x).abs() < 1e-12 && (vs - v).abs() < 1e-12, "t = {t}: ({xs}, {vs}) against ({x}, {v})");
    }
    // The slide meets a cushion waiting at its top (0) during the draw, at the draw speed.
    let touch = plan.time_at_position_down(0.0).unwrap();
    assert!((touch - (DRAW_START + 0.02 / 0.03)).abs() < 1e-12, "{touch}");
    assert_eq!(plan.sample(touch).1, 0.03);
    assert!((plan.time_at_position_down(-0.19).unwrap() - 0.1).abs() < 1e-12);
    assert_eq!(plan.time_at_position_down(0.07), None);
}

/// Velocity and position are continuous everywhere (at every segment boundary and the
/// period's wrap) and the velocity is the position's derivative: the acceleration is
/// bounded by servo_acceleration.
#[test]
fn position_and_velocity_are_continuous_with_bounded_acceleration() {
    let plan = plan();
    let (a, eps) = (2.0, 1e-9);
    let mut boundaries: Vec<f64> = plan.segments.iter().map(|s| s.start).collect();
    boundaries.push(plan.period);
    for &t in &boundaries[1..] {
        let (x0, v0) = plan.sample(t - eps);
        let (x1, v1) = plan.sample(t + eps);
        assert!((x1 - x0).abs() < 1e-9, "position jumps at {t}: {x0} → {x1}");
        assert!((v1 - v0).abs() <= 2.0 * a * eps + 1e-12, "velocity jumps at {t}: {v0} → {v1}");
    }
    let h = 1e-4;
    let n = (2.0 * plan.period / h) as usize;
    let (mut x_prev, mut v_prev) = plan.sample(0.0);
    for k in 1..=n {
        let t = k as f64 * h;
        let (x, v) = plan.sample(t);
        assert!((v - v_prev).abs() <= a * h * (1.0 + 1e-9), "acceleration above {a} m/s² at {t}");
        // Trapezoidal rule on a piecewise-linear velocity: exact but across a kink.
        let trapezoid = 0.5 * (v + v_prev) * h;
        assert!((x - x_prev - trapezoid).abs() <= 0.25 * a * h * h, "position not the velocity's integral at {t}");
        (x_prev, v_prev) = (x, v);
    }
    // The stroke leaves its segments' table in order, ending in the wait at the top.
    assert!(plan.segments.windows(2).all(|w| w[0].start <= w[1].start));
    assert_eq!(plan.segments[SERVO_SEGMENTS - 1].position, -0.2);
}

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

/// A plant on the servo stroke at its defaults, the pump held still, no noise.
fn servo_plant(configure: impl FnOnce(&mut Plant)) -> Result<Plant, fmi2::Error> {
    let mut p = new_plant();
    p.setup_experiment(0.0, None)?;
    p.set_integer(&[vr("slide_profile")], &[profile::SERVO_STROKE])?;
    p.set_boolean(&[vr("sensor_noise")], &[false])?;
    set(&mut p, "pump_speed_cmd", 0.0);
    configure(&mut p);
    p.enter_initialization_mode()?;
    p.exit_initialization_mode()?;
    Ok(p)
}

/// Ten strokes through the FMU: at every communication point the plant's slide is the
/// closed form's, to rounding, so at the end of the tenth period it is back at its top
/// exactly as at the first (no drift), whatever the contact did on the way.
#[test]
fn ten_strokes_do_not_drift() {
    let plan = plan();
    for t in [0.0, 0.3, 1.0, 3.4, 4.0, 4.7] {
        let (x0, v0) = plan.sample(t);
        let (x10, v10) = plan.sample(t + 10.0 * plan.period);
        assert!((x10 - x0).abs() < 1e-12 && (v10 - v0).abs() < 1e-12, "t = {t}");
    }
    let mut p = servo_plant(|_| {}).unwrap();
    assert_eq!(get(&mut p, "slide_position"), -0.2);
    let h = 2e-3;
    let steps = (10.0 * plan.period / h).round() as usize;
    let mut worst = 0.0f64;
    let mut touches = 0;
    let mut touching = false;
    for k in 0..steps {
        p.do_step(k as f64 * h, h).unwrap();
        let t = (k + 1) as f64 * h;
        let xs = get(&mut p, "slide_position");
        worst = worst.max((xs - plan.sample(t).0).abs());
        let now = get(&mut p, "contact_force") > 0.0;
        if now && !touching {
            touches += 1;
        }
        touching = now;
    }
    eprintln!("ten strokes: slide off its closed form by at most {worst:.2e} m, {touches} contacts made");
    assert!(worst < 1e-12, "{worst}");
    assert!((get(&mut p, "slide_position") + 0.2).abs() < 1e-12);
    // With the pump held the cushion, left near BDC, sinks as the leakage drains it, so
    // only the first strokes find it; the slide's track must not care.
    assert!(touches >= 2, "{touches}");
}

/// One whole stroke and the start of the next with the pump held still: the slide meets
/// the cushion waiting at its top during the draw (1.4024 s by hand for a cushion at 0;
/// the leakage lets it sink a little before), pushes it through the relief valve to near
/// BDC, stops, and on the way up lets go after some 6 mm (the oil decompressing from
/// 250 bar is 5 mm of cushion travel, the contact's spring 1.7 mm); the slide is back at
/// the top at rest, and the cushion, left near BDC, is met again there on the next
/// stroke's draw.
#[test]
fn a_whole_stroke_with_the_pump_held_makes_and_loses_contact() {
    let plan = plan();
    let mut p = servo_plant(|_| {}).unwrap();
    let h = 1e-3;
    let (mut touched, mut let_go, mut again) = (None, None, None);
    let (mut x_at_touch, mut x_at_let_go) = (f64::NAN, f64::NAN);
    let mut peak_pressure = 0.0f64;
    for k in 0..9000 {
        p.do_step(k as f64 * h, h).unwrap();
        let t = (k + 1) as f64 * h;
        let f = get(&mut p, "contact_force");
        assert!(f >= 0.0 && f.is_finite());
        peak_pressure = peak_pressure.max(get(&mut p, "pressure"));
        match (touched, let_go, again) {
            (None, _, _) if f > 0.0 => {
                touched = Some(t);
                x_at_touch = get(&mut p, "position");
            }
            (Some(_), None, _) if f == 0.0 => {
                let_go = Some(t);
                x_at_let_go = get(&mut p, "position");
            }
            (Some(_), Some(_), None) if f > 0.0 => again = Some(t),
            _ => {}
        }
        if (t - 5.0).abs() < 1e-9 {
            assert!((get(&mut p, "slide_position") + 0.2).abs() < 1e-12);
            assert_eq!(get(&mut p, "contact_force"), 0.0);
        }
    }
    let (touched, let_go, again) = (touched.expect("no contact"), let_go.expect("never let go"), again.expect("no second contact"));
    eprintln!(
        "servo stroke, pump held: contact at {touched:.3} s, let go at {let_go:.3} s at x_p = {x_at_let_go:.4} m, \
         again at {again:.3} s, peak {peak_pressure:.1} bar"
    );
    assert!((0.0..1e-3).contains(&x_at_touch), "{x_at_touch}");
    let first = plan.time_at_position_down(x_at_touch).unwrap();
    assert!((touched - first).abs() < 2e-3, "{touched} against {first}");
    assert_eq!(plan.sample(touched).1, 0.03, "not met at the draw speed");
    // 6 mm of rise take √(2 · 6 mm / 2 m/s²) = 77 ms of the return's first ramp.
    assert!(let_go > BDC + 0.1 + 0.04 && let_go < BDC + 0.1 + 0.12, "{let_go}");
    assert!((x_at_let_go - 0.054).abs() < 2e-3, "{x_at_let_go}");
    // Held still, the pump lets oil go through the relief valve only: near 250 bar.
    assert!(peak_pressure > 240.0 && peak_pressure < 270.0, "{peak_pressure}");
    let second = 5.0 + plan.time_at_position_down(x_at_let_go).unwrap();
    assert!((again - second).abs() < 0.05, "{again} against {second}");
    assert!(get(&mut p, "mechanical_work") > 0.0);
}

/// Parameters that describe no stroke are refused at initialization with a message
/// naming the variable at fault.
#[test]
fn impossible_strokes_are_refused_by_name() {
    let cases: [(&str, f64, &str); 6] = [
        ("servo_strokes_per_minute", 20.0, "servo_strokes_per_minute"),
        ("servo_bdc_position", -0.03, "servo_bdc_position"),
        ("servo_bdc_position", 0.25, "servo_bdc_position"),
        ("servo_top_position", 0.05, "servo_top_position"),
        ("servo_approach_speed", 0.02, "servo_approach_speed"),
        ("servo_draw_start", -0.19995, "servo_draw_start"),
    ];
    for (name, value, named) in cases {
        let e = servo_plant(|p| {
            set(p, "initial_position", 0.01);
            set(p, name, value);
        })
        .err()
        .unwrap_or_else(|| panic!("{name} = {value} accepted"));
        assert!(e.message.contains(named), "{name} = {value}: {}", e.message);
        assert_eq!(e.status, Status::Error);
    }
    assert!(servo_plant(|p| set(p, "servo_draw_speed", 0.0)).err().unwrap().message.contains("servo_draw_speed"));
    // Out of the declared range: refused when set.
    let mut p = new_plant();
    let e = p.set_real(&[vr("servo_acceleration")], &[-1.0]).unwrap_err();
    assert!(e.message.contains("servo_acceleration"), "{}", e.message);
    // The same values are harmless while another profile runs.
    let mut p = new_plant();
    p.setup_experiment(0.0, None).unwrap();
    set(&mut p, "servo_bdc_position", -0.03);
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
}

/// An approach and a return too short for their speeds: the ramps meet at the lower peaks
/// of the module docs, √(a (x_D − x_T) + v_d²/2) down and √(a (x_B − x_T)) up, and the
/// stroke still reaches the draw speed exactly at the draw start and rest exactly at BDC
/// and at the top.
#[test]
fn short_approaches_and_returns_peak_lower_and_still_arrive_exactly() {
    let stroke = ServoStroke { top_position: -0.05, return_speed: 1.0, ..defaults() };
    stroke.validate().unwrap();
    let plan = stroke.plan_unchecked();
    let (a, v_d) = (2.0f64, 0.03f64);
    let peak_down = (a * 0.03 + 0.5 * v_d * v_d).sqrt();
    let peak_up = (a * 0.11).sqrt();
    let h = 1e-5;
    let n = (plan.period / h) as usize;
    let (mut fastest_down, mut fastest_up) = (0.0f64, 0.0f64);
    for k in 0..=n {
        let v = plan.sample(k as f64 * h).1;
        fastest_down = fastest_down.max(v);
        fastest_up = fastest_up.max(-v);
    }
    assert!((fastest_down - peak_down).abs() < a * h, "{fastest_down} against {peak_down}");
    assert!((fastest_up - peak_up).abs() < a * h, "{fastest_up} against {peak_up}");
    let draw = plan.time_at_position_down(-0.02).unwrap();
    assert!((plan.sample(draw).1 - v_d).abs() < 1e-12);
    assert!((draw - (peak_down / a + (peak_down - v_d) / a)).abs() < 1e-12, "{draw}");
    let end = plan.segments[SERVO_SEGMENTS - 1].start;
    assert!((plan.sample(end - 1e-12).0 + 0.05).abs() < 1e-12);
    let bdc = plan.segments[5].start;
    assert_eq!(plan.sample(bdc), (0.06, 0.0));
}
