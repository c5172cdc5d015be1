//! Whole press strokes (SPEC §6) of the controller's and the plant's models, linked in
//! one process (see `closed_loop::stroke`): the stroke metrics of `ga_eso_mpc`, with and
//! without pre-acceleration, and saved states restored mid-stroke.

use closed_loop::stroke::{Setup, StrokeMetrics, Value, constant, controller_outputs, crank, judge, plant, run, step_controller};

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

/// Prints the stroke metrics of each run (`--nocapture`); `ONLY=<part of a name>` picks
/// runs and `TRACE=from:to` prints their samples in that window.
#[test]
fn report_strokes() {
    let only = std::env::var("ONLY").ok();
    for (name, setup) in [
        ("impact 40 mm/s, pre-acc", impact(&[SLIDE])),
        ("impact 40 mm/s, slide, r=0", impact(&[SLIDE, NO_PREACCELERATION])),
        ("impact 40 mm/s, no slide", impact(&[])),
        ("crank, slide, pre-acc", crank_stroke(&[SLIDE])),
        ("crank, no slide input", crank_stroke(&[])),
        ("crank, no slide, lock 1.5 s", crank_stroke(&[("lock_time", Value::Real(1.5))])),
        ("crank, slide, pid", crank_stroke(&[SLIDE, ("strategy", Value::Integer(1))])),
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
}

/// The phases a run passes through, each once per visit, in order.
fn phase_sequence(samples: &[closed_loop::stroke::StrokeSample]) -> Vec<i32> {
    let mut seq: Vec<i32> = Vec::new();
    for s in samples {
        if seq.last() != Some(&s.phase) {
            seq.push(s.phase);
        }
    }
    seq
}

/// What every whole stroke must do, with `ga_eso_mpc` (the default strategy): the SPEC §6
/// targets of issue 17 that these runs meet (numbers measured: `report_strokes`).
fn assert_stroke_targets(name: &str, samples: &[closed_loop::stroke::StrokeSample], m: &StrokeMetrics) {
    let what = format!("{name}: {m:?}");
    assert!(m.profile_error_mean <= 1.0 && m.profile_error_max <= 2.5, "profile error, {what}");
    assert!(m.lock_drift <= 0.5, "lock drift, {what}");
    assert!(m.lift_share <= 5.0, "force on the part while the slide rises, {what}");
    assert!(m.return_gap > 0.0, "the return caught the slide, {what}");
    assert!(m.return_top > 5.0, "the return came near the top end stop, {what}");
    assert!(m.return_time.is_finite(), "not back at standby, {what}");
    assert_eq!(m.fallbacks, 0, "{what}");
    // SPEC §3's limits in every phase, and bumpless changes of phase.
    assert!(m.largest_step <= 100.0 + 1e-9, "rate limit, {what}");
    assert!(samples.iter().all(|s| s.command.is_finite() && (-1500.0..=1500.0).contains(&s.command)), "speed range, {what}");
    assert_eq!(samples.last().map(|s| s.phase), Some(1), "the next stroke waits in standby, {what}");
}

/// A crank stroke with the slide input (pre-acceleration on) and without it: every phase
/// in order, the targets met, and pre-acceleration at least halves the hit.
#[test]
fn whole_crank_strokes_meet_the_targets() {
    let (with, _) = run(&crank_stroke(&[SLIDE]), &[]);
    let (without, _) = run(&crank_stroke(&[]), &[]);
    assert_eq!(phase_sequence(&with), [1, 2, 3, 4, 5, 1]);
    assert_eq!(phase_sequence(&without), [1, 3, 4, 5, 1]);
    let (m_with, m_without) = (judge(&with), judge(&without));
    assert_stroke_targets("crank with the slide input", &with, &m_with);
    assert_stroke_targets("crank without the slide input", &without, &m_without);
    assert!(m_with.hit <= 0.5 * m_without.hit, "hit {} kN/ms with, {} without pre-acceleration", m_with.hit, m_without.hit);
    // The 100 bar profile holds from contact on: no impact overshoot above the hard bound.
    assert!(m_with.impact_peak <= 7.5 && m_without.impact_peak <= 7.5, "{m_with:?} {m_without:?}");
}

/// A 40 mm/s slide meets the cushion: pre-acceleration to 0.7 of its speed at most halves
/// the hit against meeting it at rest (with the slide input and r = 0, and without it).
#[test]
fn preacceleration_softens_a_40_mm_s_impact() {
    let hit = |setup: Setup| {
        let (samples, _) = run(&setup, &[]);
        let m = judge(&samples);
        assert_eq!(m.fallbacks, 0, "{m:?}");
        assert!(m.profile_error_max <= 2.5, "{m:?}");
        m
    };
    let with = hit(impact(&[SLIDE]));
    let at_rest = hit(impact(&[SLIDE, NO_PREACCELERATION]));
    let blind = hit(impact(&[]));
    assert!((with.impact_speed - 0.3 * 0.04).abs() < 3e-3, "meets the slide at {} m/s relative", with.impact_speed);
    assert!(with.hit <= 0.5 * at_rest.hit && with.hit <= 0.5 * blind.hit, "{} vs {} and {} kN/ms", with.hit, at_rest.hit, blind.hit);
}
