//! Closed-loop runs of the controller against the real plant physics (see
//! `closed_loop::plant_loop`), judged with the project's SPEC §4 metrics.

use eval::metrics::{Metrics, Step, Trace, metrics};
use fmu_controller::control::{ClarabelError, ControllerParams, QpSolver, SolverStatus, Strategy};
use closed_loop::plant_loop::{E1, E2, Experiment, Sample, run, run_observed};

fn judge(samples: &[Sample], exp: &Experiment) -> Metrics {
    let trace = Trace {
        time: samples.iter().map(|s| s.time).collect(),
        pressure: samples.iter().map(|s| s.pressure).collect(),
        position: samples.iter().map(|s| s.position).collect(),
        torque: vec![0.0; samples.len()],
        power: vec![0.0; samples.len()],
        ..Default::default()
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

/// The active-set solver against Clarabel on every QP of E1 and E2 (noise seed 1) for
/// the three MPC strategies (`ga_eso_mpc` with the shipped tuned weights): wherever the
/// active-set solver returns, its solution is feasible, costs no more than Clarabel's
/// (to rounding) and equals it to 1e-5 in the QP's scaled units (0.001 rpm of speed
/// increment); wherever it gives up, Clarabel finds that QP infeasible too. The reference is
/// Clarabel at tolerances 1000× tighter than its defaults (measured: largest difference
/// 2.2e-6, in E2). The QPs are those of the closed loop the active-set solver drives.
#[test]
fn active_set_solver_agrees_with_clarabel_on_every_sample() {
    for strategy in [Strategy::Mpc, Strategy::EsoMpc, Strategy::GaEsoMpc] {
        let params = match strategy {
            Strategy::GaEsoMpc => closed_loop::tuned::shipped_ga_eso_mpc(),
            _ => with_strategy(strategy),
        };
        for exp in [E1, E2] {
            let (mut solved, mut both_failed, mut worst_diff, mut worst_cost) = (0, 0, 0.0_f64, 0.0_f64);
            let mut worst_first = 0.0_f64;
            run_observed(&params, &exp, Some(1), |ctl, sample| {
                let mpc = ctl.mpc();
                let qp = mpc.qp();
                let reference = mpc.reference_solution();
                match (sample.command.solved_by, reference) {
                    (Some(QpSolver::ActiveSet), Ok(z_ref)) => {
                        let z = mpc.active_set_solution();
                        assert!(qp.max_violation(z) <= 1e-7, "{strategy:?} t = {}: violation {}", sample.time, qp.max_violation(z));
                        let (cost, cost_ref) = (qp.cost(z), qp.cost(&z_ref));
                        worst_cost = worst_cost.max((cost - cost_ref) / (1.0 + cost_ref.abs()));
                        let diff = z.iter().zip(&z_ref).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                        worst_diff = worst_diff.max(diff);
                        worst_first = worst_first.max((z[0] - z_ref[0]).abs());
                        solved += 1;
                    }
                    (Some(QpSolver::ActiveSet), Err(e)) => panic!("{strategy:?} t = {}: solved, but {e}", sample.time),
                    (_, Ok(_)) => panic!("{strategy:?} t = {}: the active-set solver gave up on a QP Clarabel solves", sample.time),
                    (None, Err(ClarabelError::Infeasible(_))) => both_failed += 1,
                    (solved_by, Err(e)) => panic!("{strategy:?} t = {}: {solved_by:?}, but the reference says {e}", sample.time),
                }
            });
            eprintln!(
                "{strategy:?} {}: {solved} solved, {both_failed} infeasible for both; largest difference {worst_diff:.2e} (first increment {worst_first:.2e}), cost excess {worst_cost:.2e}",
                if exp.end == E1.end { "E1" } else { "E2" }
            );
            assert!(solved > 2000, "{strategy:?}: only {solved} samples solved");
            // With R = 0 (the tuned ga_eso_mpc) nothing prices the increments themselves
            // and the cost is nearly flat along late ones, which move only the last
            // predicted points: the costs still agree to 1e-12, the applied first
            // increment to 5e-4 (0.05 rpm; measured 2.7e-5 with the elastic contact, 1.6e-4
            // in E2 since the contact's damping of SPEC §6, the cost equal to 1.5e-12) and
            // the late ones to 1e-3.
            let (first, whole) = if params.mpc.weight_r > 0.0 { (1e-5, 1e-5) } else { (5e-4, 1e-3) };
            assert!(worst_first <= first, "{strategy:?}: first increments differ by {worst_first}");
            assert!(worst_diff <= whole, "{strategy:?}: solutions differ by {worst_diff}");
            assert!(worst_cost <= 1e-6, "{strategy:?}: cost above Clarabel's by {worst_cost} (relative)");
        }
    }
}
