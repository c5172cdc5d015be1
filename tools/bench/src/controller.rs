//! (a) One controller sample per strategy, on the measurements of a full E1 run.
//!
//! The measurements come from an in-process closed loop of the controller against the
//! plant's physics (the closed-loop test's `plant_loop`: E1, noise seed 1), recorded
//! once per strategy; each repetition then replays them into a fresh controller and
//! times every `sample` call. The controller is deterministic, so a replay poses the
//! run's own problems (QPs) again. Strategies are configured exactly as the FMU would
//! run them: the parameters come from the FMU's variable table with its shipped start
//! values (GA-tuned PID gains and ga_eso_mpc weights included). One more contender,
//! eso_mpc with Clarabel alone (`qp_solver = clarabel`), replays eso_mpc's run, so the
//! QP solvers are compared on the same problems.
//!
//! Besides the maximum of each replay, which includes whatever the operating system did
//! meanwhile, the worst sample is also given as the largest over the samples of each
//! sample's fastest time over the replays: a sample that is slow in every replay is
//! slow because of its problem, not because of an interruption.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{Result, anyhow};
use closed_loop::plant_loop;
use fmi2::Model;
use fmu_controller::DieCushionController;
use fmu_controller::control::{Controller, ControllerParams, Measurements, QpSolver, Strategy};

use crate::alloc::allocations;
use crate::stats::{Repeat, median, percentile};

/// E1's `initial_command`, rpm: the command in force before the first sample.
const INITIAL_COMMAND: f64 = 649.714;

/// One strategy's row: each statistic is the median over the repetitions of its value
/// within one full replay.
#[derive(Clone, Debug)]
pub struct Row {
    pub strategy: String,
    pub samples: usize,
    pub repetitions: usize,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    /// Max over samples of the sample's fastest time over the replays.
    pub worst_sample_us: f64,
    pub allocations_mean: f64,
    pub allocations_max: f64,
}

/// One replay's statistics.
struct Replay {
    times_us: Vec<f64>,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
    allocations_mean: f64,
    allocations_max: f64,
}

/// The parameters the FMU runs `strategy` with, from its start values.
fn fmu_params(strategy: Strategy) -> Result<ControllerParams> {
    let value = strategy.code();
    let vr = DieCushionController::variables()
        .iter()
        .position(|v| v.name == "strategy")
        .ok_or_else(|| anyhow!("the controller has no `strategy` variable"))? as u32;
    let sink: fmi2::instance::LogSink = Box::new(|_, _, _| {});
    let mut instance = fmi2::Instance::<DieCushionController>::new("bench", false, sink, fmi2::Context::default())?;
    instance.set_integer(&[vr], &[value])?;
    Ok(instance.model().params())
}

fn replay(params: &ControllerParams, run: &[Measurements]) -> Result<Replay> {
    let mut c = Controller::new(params.clone()).map_err(|e| anyhow!(e))?;
    c.reset(&run[0], INITIAL_COMMAND);
    let mut times = Vec::with_capacity(run.len());
    let mut allocs = Vec::with_capacity(run.len());
    for m in run {
        let a = allocations();
        let start = Instant::now();
        black_box(c.sample(black_box(m)));
        let elapsed = start.elapsed();
        allocs.push((allocations() - a) as f64);
        times.push(elapsed.as_secs_f64() * 1e6);
    }
    Ok(Replay {
        median_us: median(&times),
        p99_us: percentile(&times, 99.0),
        max_us: percentile(&times, 100.0),
        times_us: times,
        allocations_mean: allocs.iter().sum::<f64>() / allocs.len() as f64,
        allocations_max: percentile(&allocs, 100.0),
    })
}

/// Every strategy, interleaved: each repetition replays all of them once.
pub fn measure(repeat: Repeat) -> Result<Vec<Row>> {
    let mut cases = Vec::new();
    for strategy in Strategy::ALL {
        let params = fmu_params(strategy)?;
        let run: Vec<Measurements> =
            plant_loop::run(&params, &plant_loop::E1, Some(1)).iter().map(|s| s.measurements).collect();
        if strategy == Strategy::EsoMpc {
            let mut clarabel = params.clone();
            clarabel.mpc.qp_solver = QpSolver::Clarabel;
            cases.push((format!("{} (Clarabel alone)", strategy.name()), clarabel, run.clone(), Vec::new()));
        }
        cases.push((strategy.name().to_owned(), params, run, Vec::new()));
    }
    for (_, params, run, _) in &cases {
        // Warm-up: caches, branch predictors, lazily set-up solver state.
        replay(params, run)?;
    }
    // Keep the listing order: the strategies, then the extra contender.
    cases.sort_by_key(|(name, ..)| name.contains("Clarabel"));
    repeat.rotate(cases.len(), |i| {
        let (_, params, run, replays) = &mut cases[i];
        replays.push(replay(params, run)?);
        anyhow::Ok(())
    })?;
    Ok(cases
        .into_iter()
        .map(|(strategy, _, run, replays)| {
            let stat = |f: fn(&Replay) -> f64| median(&replays.iter().map(f).collect::<Vec<_>>());
            let worst_sample_us = (0..run.len())
                .map(|k| replays.iter().map(|r| r.times_us[k]).fold(f64::INFINITY, f64::min))
                .fold(0.0, f64::max);
            Row {
                strategy,
                worst_sample_us,
                samples: run.len(),
                repetitions: replays.len(),
                median_us: stat(|r| r.median_us),
                p99_us: stat(|r| r.p99_us),
                max_us: stat(|r| r.max_us),
                allocations_mean: stat(|r| r.allocations_mean),
                allocations_max: stat(|r| r.allocations_max),
            }
        })
        .collect())
}

/// The median cost of reading the clock around a sample, µs (included in every time).
pub fn clock_overhead_us() -> f64 {
    let times: Vec<f64> = (0..10_001)
        .map(|_| {
            let start = Instant::now();
            black_box(start.elapsed().as_secs_f64() * 1e6)
        })
        .collect();
    median(&times)
}
