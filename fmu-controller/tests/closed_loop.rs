//! Closed-loop runs of the controller against the real plant physics (see
//! `support/plant_loop.rs`), judged with the project's SPEC §4 metrics.

mod support;

use experiments::metrics::{Metrics, Step, Trace, metrics};
use fmu_controller::control::{ControllerParams, SolverStatus, Strategy};
use support::plant_loop::{E1, E2, Experiment, Sample, run};

fn judge(samples: &[Sample], exp: &Experiment) -> Metrics {
    let trace = Trace {
        time: samples.iter().map(|s| s.time).collect(),
        pressure: samples.iter().map(|s| s.pressure).collect(),
        position: samples.iter().map(|s| s.position).collect(),
        torque: vec![0.0; samples.len()],
        power: vec![0.0; samples.len()],
    };
    metrics(&trace, Step { time: exp.step_time, value: exp.ref_final })
}

fn with_strategy(strategy: Strategy) -> ControllerParams {
    ControllerParams { strategy, ..ControllerParams::default() }
}

/// E1 on the real plant with sensor noise (seed 1): `eso_mpc` with the default weights
/// builds 10 → 100 bar in under 0.35 s (the pump-stopped floor is ≈ 0.155 s from the
/// 20 mm the piston has travelled at the step, SPEC §2) with less than 7.5 % overshoot
/// (the hard bound), and its commands stay finite and within the limits.
#[test]
fn eso_mpc_e1_on_the_real_plant() {
    let samples = run(&with_strategy(Strategy::EsoMpc), &E1, Some(1));
    let m = judge(&samples, &E1);
    assert!(m.build_time < 0.35, "build time {} s", m.build_time);
    assert!(m.overshoot < 7.5, "overshoot {} %", m.overshoot);
    let mut previous = samples[0].command.pump_speed;
    for s in &samples {
        let u = s.command.pump_speed;
        assert!(u.is_finite() && (0.0..=1500.0).contains(&u), "command {u} rpm at {} s", s.time);
        assert!((u - previous).abs() <= 100.0 + 1e-9, "rate {} rpm at {} s", u - previous, s.time);
        previous = u;
    }
}

/// With model mismatch (the controller's bulk modulus 30 % low and its leakage three
/// times the plant's), eso_mpc still builds within the hard bound: the ESO's
/// disturbance estimate absorbs the error the prediction model makes.
#[test]
fn eso_mpc_tolerates_model_mismatch() {
    let mut params = with_strategy(Strategy::EsoMpc);
    params.model.bulk_modulus *= 0.7;
    params.model.leakage_coefficient *= 3.0;
    let m = judge(&run(&params, &E1, Some(1)), &E1);
    assert!(m.build_time < 0.35 && m.overshoot < 7.5, "{m:?}");
    assert!(m.steady_error_mean < 1.0, "{m:?}");
}

/// Prints the metrics of every strategy on E1 and E2 (seeds 1, 2, 3, and no noise).
/// Run with `--ignored --nocapture` in release mode.
#[test]
#[ignore]
fn report_all_strategies() {
    for (name, exp) in [("E1", E1), ("E2", E2)] {
        for s in [Strategy::Pid, Strategy::Mpc, Strategy::EsoMpc] {
            for seed in [None, Some(1), Some(2), Some(3)] {
                let samples = run(&with_strategy(s), &exp, seed);
                let fallbacks = samples.iter().filter(|x| x.command.status == SolverStatus::Fallback).count();
                eprintln!("{name} {:8} seed {seed:?}: {:?}, fallbacks {fallbacks}", s.name(), judge(&samples, &exp));
            }
        }
    }
}
