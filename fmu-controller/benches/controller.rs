//! One controller sample per strategy (ESO + MPC solve; PID), on the measurements of a
//! full closed-loop E1 run against the real plant physics. The controller is
//! deterministic, so replaying a run's measurements poses exactly the run's QPs.
//!
//! Criterion reports the median per sample; the worst case over the whole run is
//! printed by a timed replay before the criterion groups (per-sample wall times,
//! median, 99th percentile, max).

#[path = "../tests/support/plant_loop.rs"]
mod plant_loop;

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu_controller::control::{Controller, ControllerParams, Measurements, Strategy};

const STRATEGIES: [Strategy; 3] = [Strategy::Pid, Strategy::Mpc, Strategy::EsoMpc];

fn params(strategy: Strategy) -> ControllerParams {
    ControllerParams { strategy, ..ControllerParams::default() }
}

fn measurements(strategy: Strategy) -> Vec<Measurements> {
    plant_loop::run(&params(strategy), &plant_loop::E1, Some(1)).iter().map(|s| s.measurements).collect()
}

fn fresh(strategy: Strategy, first: &Measurements) -> Controller {
    let mut c = Controller::new(params(strategy)).expect("defaults are valid");
    c.reset(first, 649.714);
    c
}

/// Per-sample times of one full replay, sorted, in µs.
fn timed_replay(strategy: Strategy, run: &[Measurements]) -> Vec<f64> {
    let mut c = fresh(strategy, &run[0]);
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
    let runs: Vec<(Strategy, Vec<Measurements>)> = STRATEGIES.iter().map(|&s| (s, measurements(s))).collect();
    println!("\nper-sample wall time over a full E1 run (3000 samples), µs:");
    println!("{:<10} {:>10} {:>10} {:>10}", "strategy", "median", "p99", "max");
    for (s, run) in &runs {
        let t = timed_replay(*s, run);
        println!("{:<10} {:>10.1} {:>10.1} {:>10.1}", s.name(), t[t.len() / 2], t[t.len() * 99 / 100], t[t.len() - 1]);
    }
    let mut group = c.benchmark_group("controller_sample_e1");
    for (s, run) in &runs {
        group.bench_function(s.name(), |b| {
            let mut ctl = fresh(*s, &run[0]);
            let mut k = 0;
            b.iter(|| {
                let cmd = ctl.sample(&run[k]);
                k = (k + 1) % run.len();
                if k == 0 {
                    ctl = fresh(*s, &run[0]);
                }
                cmd
            });
        });
    }
    group.finish();
}

criterion_group!(benches, controller);
criterion_main!(benches);
