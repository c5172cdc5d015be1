//! One controller sample per strategy (ESO + MPC solve; PID), on the measurements of a
//! full closed-loop E1 run against the real plant physics. The controller is
//! deterministic, so replaying a run's measurements poses exactly the run's QPs.
//!
//! Each MPC strategy runs with both QP solvers: the active-set solver (the default) and
//! Clarabel alone (the reference), on the same measurements, so the two are compared
//! side by side. Criterion reports the median per sample; the worst case over the whole
//! run is printed by a timed replay before the criterion groups (per-sample wall times,
//! median, 99th percentile, max).

use std::hint::black_box;
use std::time::Instant;

use closed_loop::plant_loop;
use criterion::{Criterion, criterion_group, criterion_main};
use fmu_controller::control::{Controller, ControllerParams, Measurements, QpSolver, Strategy};

/// The contenders: each strategy, the MPC ones with either QP solver.
const CASES: [(Strategy, QpSolver); 5] = [
    (Strategy::Pid, QpSolver::ActiveSet),
    (Strategy::Mpc, QpSolver::ActiveSet),
    (Strategy::Mpc, QpSolver::Clarabel),
    (Strategy::EsoMpc, QpSolver::ActiveSet),
    (Strategy::EsoMpc, QpSolver::Clarabel),
];

fn params((strategy, solver): (Strategy, QpSolver)) -> ControllerParams {
    let mut p = ControllerParams { strategy, ..ControllerParams::default() };
    p.mpc.qp_solver = solver;
    p
}

fn name((strategy, solver): (Strategy, QpSolver)) -> String {
    match (strategy, solver) {
        (Strategy::Pid, _) => "pid".to_owned(),
        (s, QpSolver::ActiveSet) => format!("{}/active_set", s.name()),
        (s, QpSolver::Clarabel) => format!("{}/clarabel", s.name()),
    }
}

/// The measurements of a closed-loop E1 run with the default solver.
fn measurements(strategy: Strategy) -> Vec<Measurements> {
    plant_loop::run(&params((strategy, QpSolver::ActiveSet)), &plant_loop::E1, Some(1)).iter().map(|s| s.measurements).collect()
}

fn fresh(case: (Strategy, QpSolver), first: &Measurements) -> Controller {
    let mut c = Controller::new(params(case)).expect("defaults are valid");
    c.reset(first, 649.714);
    c
}

/// Per-sample times of one full replay, sorted, in µs.
fn timed_replay(case: (Strategy, QpSolver), run: &[Measurements]) -> Vec<f64> {
    let mut c = fresh(case, &run[0]);
    let mut times: Vec<f64> = run
        .iter()
        .map(|m| {
            let start = Instant::now();
            black_box(c.sample(black_box(m)));
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times
}

fn controller(c: &mut Criterion) {
    let runs: Vec<((Strategy, QpSolver), Vec<Measurements>)> = CASES.iter().map(|&c| (c, measurements(c.0))).collect();
    println!("\nper-sample wall time over a full E1 run (3000 samples), µs:");
    println!("{:<20} {:>10} {:>10} {:>10}", "strategy/solver", "median", "p99", "max");
    for (case, run) in &runs {
        let t = timed_replay(*case, run);
        println!("{:<20} {:>10.2} {:>10.2} {:>10.2}", name(*case), t[t.len() / 2], t[t.len() * 99 / 100], t[t.len() - 1]);
    }
    let mut group = c.benchmark_group("controller_sample_e1");
    for (case, run) in &runs {
        group.bench_function(name(*case), |b| {
            let mut ctl = fresh(*case, &run[0]);
            let mut k = 0;
            b.iter(|| {
                let cmd = ctl.sample(&run[k]);
                k = (k + 1) % run.len();
                if k == 0 {
                    ctl = fresh(*case, &run[0]);
                }
                cmd
            });
        });
    }
    group.finish();
}

criterion_group!(benches, controller);
criterion_main!(benches);
