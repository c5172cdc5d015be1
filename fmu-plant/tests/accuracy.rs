//! The default solver step against a fine RK4 reference (SPEC §2, "Integration": a faster
//! scheme must show the same trajectories within a stated tolerance).
//!
//! Each scenario runs as a co-simulation master would drive the FMU: 1 ms communication
//! steps through `integrate_profile` (the code path of `fmi2DoStep`), inputs held over a
//! step. The reference is the same RK4 at 5 µs, a quarter of the SPEC's original 20 µs.
//! At every communication point the default step must agree with it within
//!
//! | signal | tolerance | why this size |
//! |---|---|---|
//! | p_L | 0.05 bar | 1/6 of the 0.3 bar pressure-sensor noise σ |
//! | x_p | 1 µm | 1/5 of the 5 µm position-sensor noise σ |
//! | v_p | 1 mm/s | 5 % of the 20 mm/s slide speed |
//! | ω | 0.5 rad/s | ≈ 5 rpm, < 1 % of the 650 rpm operating speed |
//! | i_q | 1 A | 2.4 % of the 42 A current limit |
//!
//! Most of the error comes where the drive saturates or its integrators switch between
//! running and frozen, or a contact, stop or valve switches (a non-smooth right-hand side,
//! where RK4 drops to first order); the 450 Hz pump ripple contributes almost nothing.
//! That is why the default integrator redoes a base step across a change of mode in
//! sub-steps. The SPEC's own 20 µs step and the plain (never refined) default step are
//! printed for comparison, with the right-hand side evaluations per simulated second. The
//! plain default step is shown to fail the tolerances, so the check is not vacuous and the
//! refinement is what passes it.

use std::f64::consts::TAU;

use fmu_plant::physics::{
    DEFAULT_REFINEMENT, DEFAULT_SOLVER_STEP, PlantParams, PlantState, SlideProfile, StepStats,
    at_rest, equilibrium, integrate_profile, integrate_profile_refined, rpm_to_rad_per_s,
};

const BAR: f64 = 1e5;
const COMMUNICATION_STEP: f64 = 1e-3;
/// SPEC §6's default contact damping, N·s/m.
const CONTACT_DAMPING: f64 = 5e4;
const REFERENCE_STEP: f64 = 5e-6;

/// Tolerances of the table in the module docs, SI: p_L, x_p, v_p, ω, i_q.
const TOLERANCE: Deviation = Deviation {
    pressure: 0.05 * BAR,
    position: 1e-6,
    velocity: 1e-3,
    speed: 0.5,
    current: 1.0,
};

/// One run: slide motion, start, pump command and length.
struct Scenario {
    name: &'static str,
    ripple: bool,
    slide: SlideProfile,
    initial_position: f64,
    initial_pressure: f64,
    /// Slide start above the blank holder, m (0: the moving-contact equilibrium).
    initial_gap: f64,
    /// Contact damping c_c, N·s/m (SPEC §6's default, or 0: §2's undamped contact).
    contact_damping: f64,
    /// Pump speed command (rad/s) for the communication step starting at t, given the
    /// equilibrium speed of the start.
    command: fn(t: f64, equilibrium_speed: f64) -> f64,
    duration: f64,
}

/// Largest absolute differences over a run, SI.
#[derive(Clone, Copy, Debug, Default)]
struct Deviation {
    pressure: f64,
    position: f64,
    velocity: f64,
    speed: f64,
    current: f64,
}

impl Deviation {
    fn within(&self, limit: &Deviation) -> bool {
        self.pressure <= limit.pressure
            && self.position <= limit.position
            && self.velocity <= limit.velocity
            && self.speed <= limit.speed
            && self.current <= limit.current
    }
}

/// Slide speed at which the pump turns at 1500 rpm, its top speed, at 150 bar (the
/// ripple then runs at 9 · 2 · 25 Hz = 450 Hz).
const FULL_FLOW_SLIDE_SPEED: f64 = 0.0458;

fn scenarios() -> Vec<Scenario> {
    let e1 = SlideProfile::Constant { speed: 0.02 };
    vec![
        // E1-like: 20 mm/s at 10 bar, the pump stops at 0.1 s (10 → 100 bar in ≈ 0.17 s),
        // then runs a little slower than the displaced flow, so the pressure keeps rising.
        Scenario {
            name: "E1 pressure build",
            ripple: true,
            slide: e1,
            initial_position: 0.0,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |t, w| {
                if t < 0.1 {
                    w
                } else if t < 0.35 {
                    0.0
                } else {
                    0.95 * w
                }
            },
            duration: 0.6,
        },
        Scenario {
            name: "E1 pressure build, ripple off",
            ripple: false,
            slide: e1,
            initial_position: 0.0,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |t, w| if (0.1..0.35).contains(&t) { 0.0 } else { w },
            duration: 0.6,
        },
        // E2-like: the sine slide from rest (friction through v = 0), the pump passing
        // 90 % of the displaced flow.
        Scenario {
            name: "sine slide",
            ripple: true,
            slide: SlideProfile::Sine {
                amplitude: 0.03,
                frequency: 0.2,
            },
            initial_position: 0.0,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |t, _| {
                let v = 0.03 * (TAU * 0.2 * t).sin();
                let p = PlantParams::default();
                0.9 * p.piston_area * v / p.displacement_per_radian()
            },
            duration: 2.5,
        },
        // Pump stopped until the relief valve opens at 250 bar and takes the flow.
        Scenario {
            name: "relief valve opening",
            ripple: true,
            slide: e1,
            initial_position: 0.02,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |_, _| 0.0,
            duration: 0.8,
        },
        // A step to 1500 rpm: current limit, voltage limit, frozen integrators; the
        // cushion gives way into the bottom end stop.
        Scenario {
            name: "drive saturation into the end stop",
            ripple: true,
            slide: e1,
            initial_position: 0.19,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |t, w| {
                if t < 0.1 { w } else { rpm_to_rad_per_s(1500.0) }
            },
            duration: 1.0,
        },
        // The same with §2's undamped contact, whose ringing the plain base step misses.
        Scenario {
            name: "drive saturation into the end stop, undamped contact",
            ripple: true,
            slide: e1,
            initial_position: 0.19,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.0,
            contact_damping: 0.0,
            command: |t, w| {
                if t < 0.1 { w } else { rpm_to_rad_per_s(1500.0) }
            },
            duration: 1.0,
        },
        // Holding 150 bar at 1500 rpm: the ripple at its highest frequency.
        Scenario {
            name: "450 Hz ripple",
            ripple: true,
            slide: SlideProfile::Constant {
                speed: FULL_FLOW_SLIDE_SPEED,
            },
            initial_position: 0.0,
            initial_pressure: 150.0 * BAR,
            initial_gap: 0.0,
            contact_damping: CONTACT_DAMPING,
            command: |_, w| w,
            duration: 0.5,
        },
        // SPEC §6: the slide comes down from 10 mm above at 40 mm/s onto the cushion at
        // rest, the pump held still: the damped contact's force jumps at the impact.
        Scenario {
            name: "impact from a 10 mm gap",
            ripple: true,
            slide: SlideProfile::Constant { speed: 0.04 },
            initial_position: 0.05,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.01,
            contact_damping: CONTACT_DAMPING,
            command: |_, _| 0.0,
            duration: 0.5,
        },
        // SPEC §6's return stroke: the slide moves away upward, the pump turns backwards at
        // 600 rpm and pumps the cushion up from 150 mm, then stops.
        Scenario {
            name: "return stroke",
            ripple: true,
            slide: SlideProfile::Constant { speed: -0.05 },
            initial_position: 0.15,
            initial_pressure: 10.0 * BAR,
            initial_gap: 0.01,
            contact_damping: CONTACT_DAMPING,
            command: |t, _| if t < 0.5 { rpm_to_rad_per_s(-600.0) } else { 0.0 },
            duration: 0.8,
        },
    ]
}

/// The states at every communication point of `scenario` run with `solver_step` through
/// `integrate_profile`, the FMU's code path (the default refinement).
fn run(scenario: &Scenario, solver_step: f64) -> Vec<PlantState> {
    let mut states = Vec::new();
    let mut s = start(scenario);
    let w0 = s.shaft_speed;
    for t in communication_points(scenario) {
        let command = (scenario.command)(t, w0);
        let (p, slide) = (params(scenario), &scenario.slide);
        integrate_profile(
            &p,
            &mut s,
            command,
            slide,
            0.0,
            t,
            COMMUNICATION_STEP,
            solver_step,
        );
        states.push(s);
    }
    states
}

/// Like [`run`] with `refinement` sub-steps for a base step across a change of mode (1:
/// plain RK4), also returning the stepping statistics.
fn run_refined(
    scenario: &Scenario,
    solver_step: f64,
    refinement: u32,
) -> (Vec<PlantState>, StepStats) {
    let (mut states, mut stats) = (Vec::new(), StepStats::default());
    let mut s = start(scenario);
    let w0 = s.shaft_speed;
    for t in communication_points(scenario) {
        let command = (scenario.command)(t, w0);
        let (p, slide) = (params(scenario), &scenario.slide);
        stats += integrate_profile_refined(
            &p,
            &mut s,
            command,
            slide,
            0.0,
            t,
            COMMUNICATION_STEP,
            solver_step,
            refinement,
        );
        states.push(s);
    }
    (states, stats)
}

fn params(scenario: &Scenario) -> PlantParams {
    PlantParams {
        ripple: scenario.ripple,
        contact_damping: scenario.contact_damping,
        ..PlantParams::default()
    }
}

fn start(scenario: &Scenario) -> PlantState {
    let v0 = scenario.slide.velocity(0.0, 0.0);
    if scenario.initial_gap > 0.0 {
        return at_rest(
            &params(scenario),
            scenario.initial_pressure,
            scenario.initial_position,
            scenario.initial_gap,
        );
    }
    equilibrium(
        &params(scenario),
        v0,
        scenario.initial_pressure,
        scenario.initial_position,
    )
}

/// Start times of the communication steps.
fn communication_points(scenario: &Scenario) -> impl Iterator<Item = f64> {
    let steps = (scenario.duration / COMMUNICATION_STEP).round() as u64;
    (0..steps).map(|k| k as f64 * COMMUNICATION_STEP)
}

fn deviation(a: &[PlantState], b: &[PlantState]) -> Deviation {
    a.iter()
        .zip(b)
        .fold(Deviation::default(), |d, (a, b)| Deviation {
            pressure: d.pressure.max((a.high_pressure - b.high_pressure).abs()),
            position: d
                .position
                .max((a.piston_position - b.piston_position).abs()),
            velocity: d
                .velocity
                .max((a.piston_velocity - b.piston_velocity).abs()),
            speed: d.speed.max((a.shaft_speed - b.shaft_speed).abs()),
            current: d.current.max((a.q_current - b.q_current).abs()),
        })
}

fn describe(d: &Deviation) -> String {
    format!(
        "Δp {:.2e} bar, Δx {:.2e} m, Δv {:.2e} m/s, Δω {:.2e} rad/s, Δi {:.2e} A",
        d.pressure / BAR,
        d.position,
        d.velocity,
        d.speed,
        d.current
    )
}

/// Every scenario does what it is meant to exercise (in the reference run), and the
/// default step stays within the tolerances of the module docs.
#[test]
fn default_step_matches_fine_reference() {
    let p = PlantParams::default();
    let mut failures = Vec::new();
    for scenario in scenarios() {
        let reference = run(&scenario, REFERENCE_STEP);
        let peak = reference
            .iter()
            .map(|s| s.high_pressure - p.charge_pressure)
            .fold(f64::NEG_INFINITY, f64::max);
        let deepest = reference
            .iter()
            .map(|s| s.piston_position)
            .fold(f64::NEG_INFINITY, f64::max);
        match scenario.name {
            "E1 pressure build" | "E1 pressure build, ripple off" => {
                assert!(peak > 100.0 * BAR, "{}: peak {peak}", scenario.name)
            }
            // The relief cracks on p_1 = p_L + p_c.
            "relief valve opening" => assert!(
                peak + p.charge_pressure > p.relief_pressure,
                "relief never opened"
            ),
            "drive saturation into the end stop"
            | "drive saturation into the end stop, undamped contact" => {
                assert!(deepest > p.stroke, "never reached the end stop")
            }
            _ => {}
        }

        let default_run = run(&scenario, DEFAULT_SOLVER_STEP);
        let (refined, stats) = run_refined(&scenario, DEFAULT_SOLVER_STEP, DEFAULT_REFINEMENT);
        // The FMU's path is the refined one with the default refinement, bit for bit.
        assert_eq!(default_run, refined, "{}", scenario.name);
        let candidate = deviation(&default_run, &reference);
        let (plain, plain_stats) = run_refined(&scenario, DEFAULT_SOLVER_STEP, 1);
        let plain = deviation(&plain, &reference);
        let spec = deviation(&run(&scenario, 20e-6), &reference);
        let per_second = |n: u64| n as f64 / scenario.duration;
        eprintln!(
            "{:36} default {:.0} µs ×{DEFAULT_REFINEMENT}: {}\n{:36}   {} of {} steps redone, \
             {:.0} evaluations/s (plain {:.0})\n{:36} plain {:.0} µs:  {}\n{:36} SPEC 20 µs:    {}",
            scenario.name,
            DEFAULT_SOLVER_STEP * 1e6,
            describe(&candidate),
            "",
            stats.redone,
            stats.steps,
            per_second(stats.evaluations),
            per_second(plain_stats.evaluations),
            "",
            DEFAULT_SOLVER_STEP * 1e6,
            describe(&plain),
            "",
            describe(&spec)
        );
        if !candidate.within(&TOLERANCE) {
            failures.push(format!("{}: {}", scenario.name, describe(&candidate)));
        }
    }
    assert!(
        failures.is_empty(),
        "outside the tolerance:\n{}",
        failures.join("\n")
    );
}

/// The comparison can fail: the default base step without its refinement (plain RK4 at
/// 250 µs) leaves the pressure tolerance in the saturation scenario with §2's undamped
/// contact, where the drive's limits and frozen integrators switch within steps and the
/// contact rings. The refinement is what passes it. (With SPEC §6's contact damping the
/// ringing dies within a few steps and the plain step stays inside, 0.013 bar.)
#[test]
fn plain_base_step_fails_the_tolerance() {
    let scenario = scenarios()
        .into_iter()
        .find(|s| s.name == "drive saturation into the end stop, undamped contact")
        .unwrap();
    let reference = run(&scenario, REFERENCE_STEP);
    let (plain, stats) = run_refined(&scenario, DEFAULT_SOLVER_STEP, 1);
    let plain = deviation(&plain, &reference);
    eprintln!(
        "plain {:.0} µs: {}",
        DEFAULT_SOLVER_STEP * 1e6,
        describe(&plain)
    );
    assert_eq!(stats.redone, 0);
    assert!(!plain.within(&TOLERANCE), "{}", describe(&plain));
}

/// The refinement is triggered where the modes switch and nowhere else: the saturation
/// scenario redoes steps, the steady 450 Hz ripple scenario (drive unsaturated, contact
/// held, valves shut) redoes none, so its cost is the plain base step's.
#[test]
fn refinement_only_where_the_mode_changes() {
    let all = scenarios();
    let find = |name: &str| all.iter().find(|s| s.name == name).unwrap();
    let (_, saturation) = run_refined(
        find("drive saturation into the end stop"),
        DEFAULT_SOLVER_STEP,
        DEFAULT_REFINEMENT,
    );
    assert!(saturation.redone > 0, "{saturation:?}");
    let (_, ripple) = run_refined(
        find("450 Hz ripple"),
        DEFAULT_SOLVER_STEP,
        DEFAULT_REFINEMENT,
    );
    assert_eq!(ripple.redone, 0, "{ripple:?}");
    assert_eq!(ripple.evaluations, 4 * ripple.steps);
}
