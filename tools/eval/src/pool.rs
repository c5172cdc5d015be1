//! The one worker pool: a rayon pool of `threads` threads, each with its own [`Runner`]
//! (its own loaded systems), kept across calls so that the tuner's generations reuse
//! the systems. Jobs are taken one at a time by whichever thread is free (an MPC run
//! costs ten PID runs, so a fixed split would leave threads idle); results come back in
//! input order, and since every run sets all its parameters on a reset system, they do
//! not depend on the number of threads or on which thread ran what.

use std::path::Path;
use std::sync::Mutex;

use anyhow::{Context, Result};
use rayon::prelude::*;

use crate::protocol::Request;
use crate::runner::{Run, Runner};

/// Worker threads, each owning a runner.
pub struct Pool {
    pool: rayon::ThreadPool,
    /// One runner per pool thread, by its index; only that thread locks it, so the lock
    /// never waits.
    runners: Vec<Mutex<Runner>>,
}

/// All cores, the default number of threads.
pub fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Pool {
    /// A pool of `threads` threads (at least one) for the FMUs in `fmu_dir`.
    pub fn new(fmu_dir: &Path, threads: usize) -> Result<Pool> {
        let threads = threads.max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("eval-{i}"))
            .build()
            .with_context(|| format!("starting {threads} worker threads"))?;
        let runners = (0..threads).map(|_| Runner::new(fmu_dir).map(Mutex::new)).collect::<Result<_>>()?;
        Ok(Pool { pool, runners })
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.runners.len()
    }

    /// `f(runner, job)` for every job on the pool's threads, in input order.
    pub fn map<T: Sync, R: Send>(&self, jobs: &[T], f: impl Fn(&mut Runner, &T) -> R + Sync) -> Vec<R> {
        self.pool.install(|| {
            jobs.par_iter()
                .with_max_len(1)
                .map(|job| {
                    let i = rayon::current_thread_index().expect("pool jobs run on pool threads");
                    // A panic inside `f` poisons only this runner's lock; the runner
                    // itself catches a run's panics, so its state is still sound.
                    let mut runner = self.runners[i].lock().unwrap_or_else(|p| p.into_inner());
                    f(&mut runner, job)
                })
                .collect()
        })
    }

    /// Every request run, in input order; the first failure (in input order) is the error.
    pub fn run_all(&self, requests: &[Request]) -> Result<Vec<Run>> {
        self.map(requests, |runner, r| runner.run(r)).into_iter().collect()
    }
}

/// Run `requests` on a fresh pool of `threads` threads.
pub fn run_all(fmu_dir: &Path, requests: &[Request], threads: usize) -> Result<Vec<Run>> {
    if requests.is_empty() {
        return Ok(Vec::new());
    }
    Pool::new(fmu_dir, threads.clamp(1, requests.len()))?.run_all(requests)
}
