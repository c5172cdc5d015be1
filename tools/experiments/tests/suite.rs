//! Every scenario of the suite on the packaged FMUs: its SSD loads against the real
//! FMUs, the run lasts what the scenario says, the recorded reference, once aligned,
//! changes exactly when and to what the scenario's parameters say (which checks the
//! one-row alignment against the controller's real timing), and the contact force at
//! t = 0 is the plant's static balance for the scenario's slide speed and plant.

use experiments::scenario::{self, Value};
use experiments::{Request, Runner, packaged_fmu_dir};

fn real(s: &scenario::Scenario, component: &str, name: &str) -> Option<f64> {
    match s.parameter(component, name) {
        Some(Value::Real(x)) => Some(x),
        _ => None,
    }
}

/// F_c = A_p p_L + B_p v + F_f(v) − m g at 10 bar, F_f(v) = F_k + (F_j − F_k) e^{−(v/v_s)²}
/// (the tanh is 1 at these speeds).
fn static_contact(v: f64, mass: f64, coulomb: f64, stiction: f64) -> f64 {
    3.436e-3 * 10e5 + 3000.0 * v + coulomb + (stiction - coulomb) * (-(v / 0.008f64).powi(2)).exp() - mass * 9.81
}

#[test]
fn every_scenario_runs_with_the_reference_and_start_it_describes() {
    let mut runner = Runner::new(&packaged_fmu_dir().unwrap()).unwrap();
    for s in scenario::SUITE.map(|name| scenario::by_name(name).unwrap()) {
        let run = runner.run(&Request::new(s.name, "pid_frozen", 1, &[])).unwrap();
        let t = run.result.time();
        assert!((t.last().unwrap() - s.stop_time).abs() < 1e-9, "{}: ends at {:?}", s.name, t.last());
        let m = &run.metrics;
        let step_time = real(&s, "controller", "ref_step_time").unwrap();
        // A ramp's first sample is still at the old value: the change shows one sample later.
        let ramp = real(&s, "controller", "ref_ramp_duration").unwrap_or(0.0);
        let expected = if ramp > 0.0 { step_time + 1e-3 } else { step_time };
        assert!((m.first_change - expected).abs() < 1e-9, "{}: first change at {} s, expected {expected}", s.name, m.first_change);
        let target = real(&s, "controller", "ref_step_value").unwrap();
        assert!((m.first_target - target).abs() < 1e-9, "{}: first target {} bar, expected {target}", s.name, m.first_target);

        let v0 = match s.name {
            "E2" => 0.0,
            // r ω [sin φ + λ sin φ cos φ / √(1 − λ² sin² φ)] at 130°, 3 strokes per minute.
            "crank" => 0.0301886,
            _ => real(&s, "plant", "slide_speed").unwrap(),
        };
        let mass = real(&s, "plant", "moving_mass").unwrap_or(300.0);
        let coulomb = real(&s, "plant", "coulomb_friction").unwrap_or(1200.0);
        let stiction = real(&s, "plant", "static_friction").unwrap_or(1500.0);
        let contact = run.result.column("plant.contact_force").unwrap()[0];
        let hand = if v0 == 0.0 { 3.436e-3 * 10e5 - mass * 9.81 } else { static_contact(v0, mass, coulomb, stiction) };
        assert!((contact - hand).abs() < 0.5, "{}: contact force {contact} N at t = 0, hand {hand} N", s.name);
    }
}

/// Every stroke scenario on the packaged FMUs: the run lasts what the scenario says, the
/// slide meets the cushion when the press's kinematics say (the crank's contact angle, the
/// servo press's approach, the impact's gap over its speed), and the strokes are split as the scenario has them: one
/// whole stroke of each crank, ten of `strokes_10`, an unfinished draw of each impact
/// (no BDC); none of the §4 experiments has a stroke.
#[test]
fn every_stroke_scenario_makes_the_strokes_it_describes() {
    let mut runner = Runner::new(&packaged_fmu_dir().unwrap()).unwrap();
    for name in scenario::STROKES {
        let s = scenario::by_name(name).unwrap();
        let run = runner.run(&Request::new(name, "ga_eso_mpc", 1, &[])).unwrap();
        let t = run.result.time();
        assert!((t.last().unwrap() - s.stop_time).abs() < 1e-9, "{name}: ends at {:?}", t.last());
        let (contact, strokes, complete) = match name {
            "stroke_crank" | "stroke_mismatch" => (scenario::CRANK_6.times().0, 1, 1),
            "stroke_servo" => (scenario::SERVO_12.contact_time(scenario::STANDBY_POSITION), 1, 1),
            "strokes_10" => (scenario::SERVO_12.contact_time(scenario::STANDBY_POSITION), 10, 10),
            _ => (scenario::IMPACT_GAP / scenario::IMPACT_SPEED, 1, 0),
        };
        let m = &run.stroke;
        assert_eq!((m.strokes, m.complete), (strokes, complete), "{name}: {m:?}");
        let strokes = eval::stroke::strokes(&eval::metrics::Trace::of(&run.result).unwrap(), Default::default());
        // Pre-acceleration moves the cushion down ahead of the slide, at most 15 mm (the
        // sequencer's travel bound): contact comes later by at most that over the slide's speed.
        let late = if name == "impact_40_pre" { 0.015 / scenario::IMPACT_SPEED } else { 0.002 };
        assert!((strokes[0].contact_time - contact) > -0.002 && strokes[0].contact_time - contact < late, "{name}: contact at {} s, expected {contact} s", strokes[0].contact_time);
        assert!(m.hit > 0.0 && m.build_stroke.is_finite() && m.peak_torque > 0.0, "{name}: {m:?}");
        assert_eq!(m.lock_drift.is_nan(), complete == 0, "{name}: a lock only with a BDC");
    }
    let e1 = runner.run(&Request::new("E1", "ga_eso_mpc", 1, &[])).unwrap();
    assert_eq!(e1.stroke.strokes, 0);
}
