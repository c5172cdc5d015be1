//! Whole press strokes (SPEC §6) of the controller's and the plant's models, linked in
//! one process (see `closed_loop::stroke`): the stroke metrics of `ga_eso_mpc`, with and
//! without pre-acceleration, and saved states restored mid-stroke.

use closed_loop::stroke::{
    Setup, StrokeMetrics, Value, constant, controller_outputs, crank, judge, plant, run, run_zero_start, servo_stroke, step_controller,
};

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

/// A crank stroke at `per_minute` strokes per minute (from 120°, a 20 mm gap).
fn crank_at(per_minute: f64, extra: &[(&'static str, Value)]) -> Setup {
    let mut setup = crank_stroke(extra);
    setup.plant.push(("crank_speed", Value::Real(per_minute)));
    setup
}

/// `setup` run until `end` (s), for a second stroke.
fn strokes(mut setup: Setup, end: f64) -> Setup {
    setup.end = end;
    setup
}

/// `setup` with the plant's noise seed `seed`.
fn with_seed(mut setup: Setup, seed: i32) -> Setup {
    setup.plant.push(("noise_seed", Value::Integer(seed)));
    setup
}

fn print(name: &str, m: &StrokeMetrics) {
    eprintln!(
        "{name:28} contact {:.3} s (draw {:.3} s) impact speed {:5.1} mm/s hit {:5.2} kN/ms peak {:+6.2} % build {:5.1} mm (floor {:.1} mm, x{:.2}) \
         profile err mean {:.2} % max {:.2} % (at {:.1} mm, {:.3} s after the build; {:.2} % from 20 ms on) lock drift {:.3} mm lock force {:6.0} N lift {:6.0} N ({:.1} %) return gap {:6.1} mm \
         top {:5.2} mm return {:.2} s fallbacks {} step {:.1} rpm u [{:.0}, {:.0}]",
        m.contact_time, m.draw_time, m.impact_speed * 1e3, m.hit, m.impact_peak, m.build_stroke, m.build_floor, m.build_stroke / m.build_floor, m.profile_error_mean,
        m.profile_error_max, m.profile_error_at, m.profile_error_after, m.profile_error_max_settled, m.lock_drift, m.lock_force, m.lift_force, m.lift_share, m.return_gap, m.return_top, m.return_time,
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
        ("crank, no slide, lock 1 s", crank_stroke(&[("lock_time", Value::Real(1.0))])),
        ("crank, slide, pid", crank_stroke(&[SLIDE, ("strategy", Value::Integer(1))])),
        ("crank, slide, mpc", crank_stroke(&[SLIDE, ("strategy", Value::Integer(2))])),
        ("crank, slide, eso_mpc", crank_stroke(&[SLIDE, ("strategy", Value::Integer(3))])),
        ("crank, slide, seed 2", with_seed(crank_stroke(&[SLIDE]), 2)),
        ("crank, slide, seed 3", with_seed(crank_stroke(&[SLIDE]), 3)),
        ("crank, no slide, seed 2", with_seed(crank_stroke(&[]), 2)),
        ("crank, no slide, seed 3", with_seed(crank_stroke(&[]), 3)),
        ("servo, slide, pre-acc", servo(&[SLIDE])),
        ("servo, slide, r=0", servo(&[SLIDE, NO_PREACCELERATION])),
        ("servo, no slide input", servo(&[])),
        ("2 servo strokes, no slide", strokes(servo(&[]), 10.0)),
        ("2 servo strokes, slide", strokes(servo(&[SLIDE]), 10.0)),
        ("crank 3/min x2, no slide", strokes(crank_at(3.0, &[]), 30.0)),
        ("crank 6/min x2, no slide", strokes(crank_at(6.0, &[]), 15.0)),
        ("crank 10/min x2, no slide", strokes(crank_at(10.0, &[]), 9.0)),
        ("crank 10/min x2, slide", strokes(crank_at(10.0, &[SLIDE]), 9.0)),
    ] {
        if only.as_deref().is_some_and(|o| !name.contains(o)) {
            continue;
        }
        // ZERO=1: every input 0 in the first step, as fmpy.ssp does.
        let samples = if std::env::var("ZERO").is_ok() { run_zero_start(&setup) } else { run(&setup, &[]).0 };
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
        if let Some(phase) = next_stroke_phase(&samples) {
            eprintln!("{:28} next stroke met in phase {phase}", "");
        }
    }
}

/// The phase the controller is in when the slide meets the cushion again after the first
/// stroke's return began (`None`: no second contact in the run).
fn next_stroke_phase(samples: &[closed_loop::stroke::StrokeSample]) -> Option<i32> {
    let ret = samples.iter().position(|s| s.phase == 5)?;
    // The first sample after the return began where the contact force rises from 0
    // after at least 100 ms without contact.
    let mut free = 0;
    for w in samples[ret..].windows(2) {
        if w[0].contact_force == 0.0 {
            free += 1;
        } else {
            free = 0;
        }
        if free >= 100 && w[1].contact_force > 0.0 {
            return Some(w[0].phase);
        }
    }
    None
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
    assert_stroke_targets_within(name, samples, m, 2.5);
}

/// [`assert_stroke_targets`] with the largest profile error `max_error` (%).
fn assert_stroke_targets_within(name: &str, samples: &[closed_loop::stroke::StrokeSample], m: &StrokeMetrics, max_error: f64) {
    let what = format!("{name}: {m:?}");
    assert!(m.profile_error_mean <= 1.0 && m.profile_error_max <= max_error, "profile error, {what}");
    // The build: from contact into the band within 1.5 times its physical floor.
    assert!(m.build_stroke <= 1.5 * m.build_floor, "build stroke {} mm against a floor of {} mm, {what}", m.build_stroke, m.build_floor);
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
    // The build against its floor, within 1.5 times it: pre-accelerated, and met at rest
    // with and without the slide input (measured 0.8 times it each; with the tuning before
    // the stroke scenarios joined the GA, met at rest without the slide input it took 1.75
    // times it: the slow ESO's velocity overshot the impact and the MPC backed off).
    for m in [&with, &at_rest, &blind] {
        assert!(m.build_stroke <= 1.5 * m.build_floor, "{m:?}");
    }
}

/// One stroke of the plant's servo press over a cushion at standby (10 mm): the slide
/// comes at 0.3 m/s and slows to its 30 mm/s draw speed 30 mm above the cushion.
fn servo(extra: &[(&'static str, Value)]) -> Setup {
    Setup { plant: servo_stroke(0.01), controller: stroke_controller(extra), end: 6.5 }
}

/// A slide that slows down before it arrives is still met (finding: the pre-acceleration
/// sized from the 0.3 m/s approach started 36 mm above and ran away from a slide that
/// slowed to 30 mm/s, which never reached it): with the default pre-acceleration the servo
/// stroke goes through every phase, the cushion meets the slide at 0.6–0.8 of its speed,
/// travels at most 15 mm in the pre-acceleration, and the stroke meets the targets.
#[test]
fn preacceleration_meets_a_slide_that_slows_before_contact() {
    let (samples, _) = run(&servo(&[SLIDE]), &[]);
    let m = judge(&samples);
    assert_eq!(phase_sequence(&samples), [1, 2, 3, 4, 5, 1], "{m:?}");
    let c = samples.iter().position(|s| s.contact_force > 0.0).expect("contact");
    let slide_speed = (samples[c].slide_position - samples[c - 1].slide_position) / closed_loop::stroke::STEP;
    let ratio = samples[c - 1].velocity / slide_speed;
    assert!((0.6..=0.8).contains(&ratio), "the cushion meets the slide at {ratio:.2} of its speed ({slide_speed} m/s)");
    let start = samples.iter().position(|s| s.phase == 2).unwrap();
    let travel = samples[c].position - samples[start].position;
    assert!(travel <= 0.015, "the pre-acceleration travelled {travel} m");
    // The servo's slide stops at BDC at 2 m/s² from its draw speed, in 15 ms: the pump,
    // rate-limited, leaves the pressure 4.1 % below the profile there even with the
    // slide's deceleration in the MPC's prediction (a known gap; everywhere else within
    // 2.5 %).
    assert_stroke_targets_within("servo stroke with pre-acceleration", &samples, &m, SERVO_BDC_DIP_SLIDE);
}

/// A pre-acceleration whose slide stops before it arrives goes back to standby: the
/// servo's slide at rest 0.5 mm above the waiting cushion (its BDC) is not met; the
/// cushion, started toward it, brakes within its travel bound, returns to standby and
/// waits there, the contact force stays 0.
#[test]
fn preacceleration_gives_up_when_the_slide_stops() {
    let mut setup = servo(&[SLIDE]);
    setup.plant.push(("servo_bdc_position", Value::Real(0.0095)));
    let (samples, _) = run(&setup, &[]);
    let seq = phase_sequence(&samples);
    assert_eq!(seq, [1, 2, 1], "{seq:?}");
    let force = samples.iter().map(|s| s.contact_force).fold(0.0, f64::max);
    assert!(force == 0.0, "contact force {force} N");
    let end = samples.last().unwrap().position;
    assert!((end - 0.01).abs() <= 5e-4, "ends at {end} m");
}

/// A master that hands every input 0 in its first step (fmpy.ssp) does not start the
/// stroke (finding: the slide at 0 read as contact at t = 0, its jump to the true
/// position as BDC, and the cushion stayed in the return): with and without the slide
/// input, the zero start gives the phases of the normal start, a draw that begins within
/// 5 ms of the true contact, and the stroke's targets.
#[test]
fn a_zero_first_sample_does_not_start_the_stroke() {
    for (name, setup, phases) in [
        ("crank, slide input", crank_stroke(&[SLIDE]), vec![1, 2, 3, 4, 5, 1]),
        ("crank, no slide input", crank_stroke(&[]), vec![1, 3, 4, 5, 1]),
        ("servo, slide input, r = 0", servo(&[SLIDE, NO_PREACCELERATION]), vec![1, 3, 4, 5, 1]),
    ] {
        let samples = run_zero_start(&setup);
        let m = judge(&samples);
        let normal = judge(&run(&setup, &[]).0);
        assert_eq!(phase_sequence(&samples), phases, "{name}: {m:?}");
        assert!(m.draw_time >= m.contact_time - 2e-3, "{name}: draw at {} s, contact at {} s", m.draw_time, m.contact_time);
        assert!((m.draw_time - normal.draw_time).abs() <= 2e-3, "{name}: draw at {} s, {} s from a normal start", m.draw_time, normal.draw_time);
        let max_error = if name.starts_with("servo") { SERVO_BDC_DIP_SLIDE } else { 2.5 };
        assert_stroke_targets_within(name, &samples, &m, max_error);
    }
}

/// The largest profile error of a servo stroke with the slide input, %: its dip where the
/// slide stops at BDC (`preacceleration_meets_a_slide_that_slows_before_contact`,
/// measured 4.1 %, 6.2 % without the slide input; 11.1 % before the draw worked from the
/// slide's velocity and deceleration and the GA tuned on the strokes).
const SERVO_BDC_DIP_SLIDE: f64 = 5.0;

/// Without the slide input the return cannot see the slide; the default stroke mode is
/// safe for cranks at 3, 6 and 10 strokes/min and the servo press at 12 (two strokes
/// each): the return keeps off the top end stop and the next stroke finds the cushion in
/// standby; on the cranks the part carries at most 5 % of the draw force while the slide
/// rises. The servo's slide dwells only 0.1 s at BDC: the lock sees the stop from the
/// filtered finite difference of the position (the observer's velocity lagged by ≈ 60 ms
/// and left 6.2 % of the draw force on the part as the slide lifted off) and releases the
/// oil before it lifts off: at most 5 % there too (measured 0).
#[test]
fn the_default_stroke_mode_is_safe_without_the_slide_input() {
    for (name, setup, lift) in [
        ("crank 3/min", strokes(crank_at(3.0, &[]), 30.0), 5.0),
        ("crank 6/min", strokes(crank_at(6.0, &[]), 15.0), 5.0),
        ("crank 10/min", strokes(crank_at(10.0, &[]), 9.0), 5.0),
        ("servo 12/min", strokes(servo(&[]), 10.0), 5.0),
    ] {
        let (samples, _) = run(&setup, &[]);
        let m = judge(&samples);
        assert!(m.lift_share <= lift, "{name}: force on the part while the slide rises, {m:?}");
        assert!(m.return_top > 5.0, "{name}: the return came near the top end stop, {m:?}");
        assert!(samples.iter().all(|s| s.position > 1e-3), "{name}: at the top end stop");
        assert_eq!(next_stroke_phase(&samples), Some(1), "{name}: the next stroke does not find the cushion in standby, {m:?}");
        assert!(m.return_time.is_finite(), "{name}: not back at standby, {m:?}");
    }
}

/// Where the profile error's max sits (`ga_eso_mpc`, crank strokes of seeds 1–3, with and
/// without the slide input): at the build's end itself, the first sample within ±2.5 %
/// (by the metric's definition between 2.5 % and 2.5 % less one sample's rise), not in
/// the draw or near BDC; from 20 ms after the build on the pressure stays within 2.0 %
/// of the profile (measured 0.7–1.2 %).
#[test]
fn the_draw_tracks_the_profile_within_2_percent_after_the_build() {
    for seed in 1..=3 {
        for (name, extra) in [("slide input", &[SLIDE][..]), ("no slide input", &[][..])] {
            let (samples, _) = run(&with_seed(crank_stroke(extra), seed), &[]);
            let m = judge(&samples);
            assert!(m.profile_error_max <= 2.5 && m.profile_error_after <= 2e-3, "seed {seed}, {name}: {m:?}");
            assert!(m.profile_error_max_settled <= 2.0, "seed {seed}, {name}: {m:?}");
        }
    }
}

/// Stops of the cushion in phase `phase` once it moves: samples where its true speed
/// falls below 1 mm/s after it had exceeded 3 mm/s (the hysteresis keeps a slow rise from
/// counting twice). A cushion that sticks and slips stops again and again.
fn stops_in(samples: &[closed_loop::stroke::StrokeSample], phase: i32) -> usize {
    let mut moving = false;
    let mut count = 0;
    for s in samples.iter().filter(|s| s.phase == phase) {
        if !moving && s.velocity.abs() > 3e-3 {
            moving = true;
        } else if moving && s.velocity.abs() < 1e-3 {
            moving = false;
            count += 1;
        }
    }
    count
}

/// The position loop's damping was cut from 100 to 30 rpm/bar outside the
/// pre-acceleration (the command's noise was most of the stroke's copper losses): the
/// return still rises without stick-slip, and so does the pre-acceleration (which keeps
/// 100 rpm/bar), on the crank and the servo stroke, with and without the slide input.
#[test]
fn the_return_and_the_preacceleration_move_without_stick_slip() {
    for (name, setup) in [
        ("crank, slide", crank_stroke(&[SLIDE])),
        ("crank", crank_stroke(&[])),
        ("servo, slide", servo(&[SLIDE])),
        ("servo", servo(&[])),
    ] {
        let (samples, _) = run(&setup, &[]);
        let (ret, pre) = (stops_in(&samples, 5), stops_in(&samples, 2));
        println!("{name}: stops in the return {ret}, in the pre-acceleration {pre}");
        assert!(ret <= 1 && pre <= 1, "{name}: the cushion stopped {ret} times in the return, {pre} in the pre-acceleration");
    }
}
