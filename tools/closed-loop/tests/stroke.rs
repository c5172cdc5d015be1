//! Whole press strokes (SPEC §6) of the controller's and the plant's models, linked in
//! one process (see `closed_loop::stroke`): the stroke metrics of `ga_eso_mpc`, with and
//! without pre-acceleration, and saved states restored mid-stroke.

use closed_loop::stroke::{Setup, StrokeMetrics, Value, constant, crank, judge, new_controller, plant, run, step_controller, controller_outputs};

/// Stroke mode with everything else at its default, plus `extra`.
fn stroke_controller(extra: &[(&'static str, Value)]) -> Vec<(&'static str, Value)> {
    let mut c = vec![("stroke_mode", Value::Integer(1))];
    c.extend_from_slice(extra);
    c
}

/// A crank stroke from 120° with a 20 mm gap above a cushion at standby (10 mm).
fn crank_stroke(extra: &[(&'static str, Value)]) -> Setup {
    Setup { plant: plant(&crank(120.0), 0.02, 0.01), controller: stroke_controller(extra), end: 9.0 }
}

/// A 40 mm/s slide meeting the cushion at standby after a 20 mm gap (contact at 0.5 s).
fn impact(extra: &[(&'static str, Value)]) -> Setup {
    Setup { plant: plant(&constant(0.04), 0.02, 0.01), controller: stroke_controller(extra), end: 1.2 }
}

fn print(name: &str, m: &StrokeMetrics) {
    eprintln!(
        "{name:28} contact {:.3} s (draw {:.3} s) impact speed {:5.1} mm/s hit {:5.2} kN/ms peak {:+6.2} % build {:5.1} mm \
         profile err mean {:.2} % max {:.2} % lock drift {:.3} mm lock force {:6.0} N lift {:6.0} N ({:.1} %) return gap {:6.1} mm \
         top {:5.2} mm return {:.2} s fallbacks {} step {:.1} rpm u [{:.0}, {:.0}]",
        m.contact_time, m.draw_time, m.impact_speed * 1e3, m.hit, m.impact_peak, m.build_stroke, m.profile_error_mean,
        m.profile_error_max, m.lock_drift, m.lock_force, m.lift_force, m.lift_share, m.return_gap, m.return_top, m.return_time,
        m.fallbacks, m.largest_step, m.command_min, m.command_max
    );
}

const SLIDE: (&str, Value) = ("use_slide_position", Value::Boolean(true));
const NO_PREACCELERATION: (&str, Value) = ("preacceleration_ratio", Value::Real(0.0));

#[test]
fn report_strokes() {
    let only = std::env::var("ONLY").ok();
    for (name, setup) in [
        ("impact 40 mm/s, pre-acc", impact(&[SLIDE])),
        ("impact 40 mm/s, slide, r=0", impact(&[SLIDE, NO_PREACCELERATION])),
        ("impact 40 mm/s, no slide", impact(&[])),
        ("crank, slide, pre-acc", crank_stroke(&[SLIDE])),
        ("crank, no slide input", crank_stroke(&[])),
    ] {
        if only.as_deref().is_some_and(|o| !name.contains(o)) {
            continue;
        }
        let (samples, _) = run(&setup, &[]);
        if let Ok(window) = std::env::var("TRACE") {
            let (a, b) = window.split_once(':').expect("TRACE=from:to");
            let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
            for s in samples.iter().filter(|s| s.time >= a && s.time <= b) {
                eprintln!(
                    "  t {:.3} ph {} p {:7.2} r {:7.2} x {:8.3} xs {:8.3} v {:6.2} F {:7.0} u {:7.1} st {}",
                    s.time, s.phase, s.pressure, s.reference, s.position * 1e3, s.slide_position * 1e3, s.velocity * 1e3, s.contact_force, s.command, s.status
                );
            }
        }
        print(name, &judge(&samples));
    }
}

/// A saved controller state restored into a fresh instance continues the stroke bit for
/// bit: saved in every phase of a crank stroke with the slide input (standby,
/// pre-acceleration, draw, lock, return, the next standby), restored into a new instance
/// and fed the recorded inputs, it gives every output the uninterrupted run gave.
#[test]
fn a_stroke_restored_mid_way_continues_bit_identically() {
    let setup = crank_stroke(&[SLIDE]);
    let (first, _) = run(&setup, &[]);
    let mut points = Vec::new();
    for phase in [1, 2, 3, 4, 5] {
        let k = first.iter().position(|s| s.phase == phase).unwrap_or_else(|| panic!("no phase {phase}"));
        // A few samples into the phase, and the sample where it began.
        points.extend([k, k + 7]);
    }
    let back = first.iter().rposition(|s| s.phase == 1).expect("back in standby");
    points.push(back);
    let (samples, saved) = run(&setup, &points);
    assert_eq!(saved.len(), points.len());
    for (a, b) in first.iter().zip(&samples) {
        assert_eq!(a.controller_outputs, b.controller_outputs, "two runs differ at {} s", a.time);
    }
    for (k, state) in &saved {
        let mut fresh = closed_loop::stroke::fresh_controller();
        fresh.restore_state(state).unwrap_or_else(|e| panic!("restore at sample {k}: {}", e.message));
        for s in &samples[*k..(*k + 1500).min(samples.len())] {
            step_controller(&mut fresh, &s.controller_inputs, s.time);
            assert_eq!(controller_outputs(&mut fresh), s.controller_outputs, "restored at sample {k} (phase {}): differs at {} s", samples[*k].phase, s.time);
        }
    }
    let _ = new_controller;
}
