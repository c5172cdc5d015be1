//! The paper's closed-loop experiments (SPEC §4), the scenario suite and the Monte
//! Carlo study as reports: tables and plots over the runs of the evaluator (`eval`),
//! which holds the runner, the metrics, the scenarios and the worker pool.

pub mod montecarlo;
pub mod report;
pub mod strokes;
pub mod suite;

use std::path::Path;

use anyhow::Result;

pub use eval::{
    CONTENDERS, Contender, E1, E2, EXPERIMENTS, Experiment, PAPER_SIGNALS as RECORDED, Request, Run, Runner, contender, experiments_dir,
    metrics, packaged_fmu_dir, scenario, write_ssp_files,
};

/// Run every (experiment, strategy, seed) on `threads` threads; the result is in input
/// order.
pub fn run_matrix(fmu_dir: &Path, strategies: &[String], seeds: &[u32], threads: usize) -> Result<Vec<Run>> {
    let requests: Vec<Request> = EXPERIMENTS
        .iter()
        .flat_map(|e| strategies.iter().flat_map(move |s| seeds.iter().map(move |&seed| Request::new(e.id, s, seed.into(), &[]))))
        .collect();
    eval::pool::run_all(fmu_dir, &requests, threads)
}
