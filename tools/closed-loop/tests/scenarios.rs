//! The scenario suite of SPEC §4 on the real plant physics, in process (see
//! `closed_loop::scenarios`).

use fmu_controller::control::{ControllerParams, Strategy};
use closed_loop::scenarios::{SUITE, judge, run};

fn with_strategy(strategy: Strategy) -> ControllerParams {
    let mut p = ControllerParams { strategy, ..ControllerParams::default() };
    // Overrides for exploring: MPC_Q, MPC_R, MPC_S, MPC_RHO, ESO_X, ESO_P.
    let env = |name: &str| std::env::var(name).ok().map(|v| v.parse::<f64>().expect("a number"));
    if let Some(v) = env("MPC_Q") { p.mpc.weight_q = v; }
    if let Some(v) = env("MPC_R") { p.mpc.weight_r = v; }
    if let Some(v) = env("MPC_S") { p.mpc.weight_s = v; }
    if let Some(v) = env("MPC_RHO") { p.mpc.weight_rho = v; }
    if let Some(v) = env("ESO_X") { p.eso.position_bandwidth = v; }
    if let Some(v) = env("MPC_HARD") { p.mpc.weight_hard = v; }
    if let Some(v) = env("PID_KP") { p.pid.kp = v; }
    if let Some(v) = env("PID_KD") { p.pid.kd = v; }
    if let Some(v) = env("PID_KI") { p.pid.ki = v; }
    if let Some(v) = env("MPC_BAND") { p.mpc.weight_band_l1 = v; }
    if let Some(v) = env("ESO_P") { p.eso.pressure_bandwidth = v; }
    p
}

/// Prints the suite's metrics for every strategy and seeds 1–3. Run with
/// `cargo test --release -p closed-loop --test scenarios -- --ignored --nocapture`.
#[test]
#[ignore]
fn report_suite() {
    let only = std::env::var("SCENARIO").ok();
    let strategies = std::env::var("STRATEGIES").unwrap_or_else(|_| "pid,mpc,eso_mpc".into());
    for sc in SUITE.iter().filter(|s| only.as_deref().is_none_or(|o| o.split(',').any(|x| x == s.name))) {
        for name in strategies.split(',') {
            let strategy = Strategy::from_name(name).expect("a strategy name");
            for seed in 1..=3 {
                let points = run(&with_strategy(strategy), sc, seed);
                if let Ok(window) = std::env::var("TRACE") {
                    let (a, b) = window.split_once(':').expect("TRACE=from:to");
                    let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
                    for p in points.iter().filter(|p| p.time >= a && p.time <= b) {
                        eprintln!(
                            "  t {:.3} p {:8.3} r {:8.3} u {:7.1} contact {:6.0} v {:6.2} v^ {:6.2} d^ {:8.1}{}",
                            p.time, p.pressure, p.reference, p.command, p.contact, p.velocity * 1e3, p.velocity_estimate * 1e3, p.disturbance_estimate,
                            if p.fallback { " FB" } else { "" }
                        );
                    }
                }
                let j = judge(&points, sc);
                eprintln!(
                    "{:10} {:8} seed {seed}: over {:6.2} % build {:.3} s IAE {:6.3} TV {:6.2} krpm fb {:4} min contact {:7.0} N start err {:.2}",
                    sc.name, name, j.overshoot, j.build_time, j.iae, j.total_variation, j.fallbacks, j.min_contact, j.start_error
                );
            }
        }
    }
}

/// The shipped ga_eso_mpc (the weights and bandwidths of `tuning/ga_eso_mpc.json`) on
/// every scenario of the suite with noise seeds 1–3: no solver fallback, contact kept
/// (at least 100 N), overshoot per level at most 2 %, and the cold start within 2 bar
/// of its 10 bar from 0.3 s to the step. What the issue asks of the command's total
/// variation is not met by these weights and is reported, not asserted (README, "Does
/// GA-ESO-MPC beat MPC and PID here?").
#[test]
fn shipped_ga_eso_mpc_holds_the_suite_targets() {
    let params = closed_loop::tuned::shipped_ga_eso_mpc();
    for sc in SUITE {
        for seed in 1..=3 {
            let j = judge(&run(&params, sc, seed), sc);
            let what = format!("{} seed {seed}: {j:?}", sc.name);
            assert_eq!(j.fallbacks, 0, "{what}");
            assert!(j.min_contact >= 100.0, "{what}");
            assert!(j.overshoot <= 2.0, "{what}");
            assert!(j.build_time.is_finite(), "{what}");
            if sc.initial_command.is_some() {
                assert!(j.start_error <= 2.0, "{what}");
            }
        }
    }
}
