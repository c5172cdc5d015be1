//! (e) The sweep on Dask (`tools/sweep`) against the in-process loop: one design of E1
//! runs (ga_eso_mpc, noise seed 1, the plant's bulk modulus and the weight Q on a grid),
//! run by `eval::Runner` in this process on one thread, and by `python -m sweep
//! run --design-file` on a LocalCluster of 1 and of 2 worker processes, each of its
//! chunks one process of the batch evaluator (`--bin batch`).
//!
//! The sweep's time is its compute window, from the first chunk submitted to the last
//! chunk's rows written as Parquet: it includes every chunk's evaluator process and
//! system load, Dask's scheduling and the JSON and Parquet work, and leaves out what a
//! sweep pays once (Python's start, the cluster's start, the design's checks, the final
//! assembly), which the last column shows. The in-process time includes loading the
//! system, as the runner does at its first run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use eval::{Request, Runner};

use crate::stats::{Repeat, median};

/// The scenario and strategy of every run of the design.
pub const SCENARIO: &str = "E1";
pub const STRATEGY: &str = "ga_eso_mpc";

/// The contenders, in table order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contender {
    InProcess,
    Workers(usize),
}

impl Contender {
    pub fn label(self) -> String {
        match self {
            Contender::InProcess => "in process (eval::Runner, 1 thread)".into(),
            Contender::Workers(1) => "sweep, LocalCluster of 1 worker".into(),
            Contender::Workers(n) => format!("sweep, LocalCluster of {n} workers"),
        }
    }
}

/// One contender's row: the compute times of the repetitions and the whole command's
/// wall times, or why it was not measured.
#[derive(Clone, Debug)]
pub struct Row {
    pub contender: Contender,
    pub runs: usize,
    pub outcome: Result<(Vec<f64>, Vec<f64>), String>,
}

impl Row {
    pub fn median_s(&self) -> f64 {
        self.outcome.as_ref().map_or(f64::NAN, |(w, _)| median(w))
    }

    pub fn median_total_s(&self) -> f64 {
        self.outcome.as_ref().map_or(f64::NAN, |(_, t)| median(t))
    }
}

/// The design: `runs` points of a grid over β_e ∈ [5.6e8, 1.12e9] Pa and Q ∈ [100, 400],
/// as (`component.variable`, value) overrides.
pub fn design(runs: usize) -> Vec<Vec<(String, f64)>> {
    let side = (runs as f64).sqrt().ceil() as usize;
    (0..runs)
        .map(|k| {
            let (i, j) = (k / side, k % side);
            let at = |lo: f64, hi: f64, u: usize| lo + (hi - lo) * u as f64 / (side.max(2) - 1) as f64;
            vec![
                ("plant.bulk_modulus".to_owned(), at(5.6e8, 1.12e9, i)),
                ("controller.tuned_weight_q".to_owned(), at(100.0, 400.0, j)),
            ]
        })
        .collect()
}

/// The design as the batch evaluator's input lines.
fn design_lines(design: &[Vec<(String, f64)>]) -> String {
    let mut text = String::new();
    for (k, point) in design.iter().enumerate() {
        let params: Vec<String> = point.iter().map(|(p, x)| format!("\"{p}\": {x:?}")).collect();
        text.push_str(&format!(
            "{{\"id\": {k}, \"scenario\": \"{SCENARIO}\", \"strategy\": \"{STRATEGY}\", \"seed\": 1, \"parameters\": {{{}}}}}\n",
            params.join(", ")
        ));
    }
    text
}

/// The whole design in this process, one runner, one thread; returns the wall time.
fn in_process(fmu_dir: &Path, design: &[Vec<(String, f64)>]) -> Result<f64> {
    let t = Instant::now();
    let mut runner = Runner::new(fmu_dir)?;
    for point in design {
        let overrides: Vec<(String, String)> = point.iter().map(|(p, x)| (p.clone(), format!("{x:?}"))).collect();
        let run = runner.run(&Request::new(SCENARIO, STRATEGY, 1, &overrides))?;
        if !run.fitness.is_finite() {
            bail!("an in-process run failed: fitness {}", run.fitness);
        }
    }
    Ok(t.elapsed().as_secs_f64())
}

/// What is needed to run the sweep.
pub struct Sweep<'a> {
    pub python: &'a Path,
    pub batch: &'a Path,
    pub fmu_dir: &'a Path,
    pub package: PathBuf,
    pub dir: &'a Path,
}

impl Sweep<'_> {
    /// One sweep of the design file on `workers` workers into a fresh folder; returns
    /// (compute window, whole command) in s.
    fn run(&self, design_file: &Path, workers: usize, round: usize) -> Result<(f64, f64)> {
        let out = self.dir.join(format!("out-{workers}-{round}"));
        let timings = self.dir.join(format!("timings-{workers}-{round}.json"));
        let t = Instant::now();
        let output = Command::new(self.python)
            .args(["-m", "sweep", "run", "--no-progress", "--design-file"])
            .arg(design_file)
            .arg("--out")
            .arg(&out)
            .args(["--workers", &workers.to_string()])
            .arg("--batch")
            .arg(self.batch)
            .arg("--fmu-dir")
            .arg(self.fmu_dir)
            .arg("--timings")
            .arg(&timings)
            .env("PYTHONPATH", &self.package)
            .output()
            .with_context(|| format!("starting {}", self.python.display()))?;
        let total = t.elapsed().as_secs_f64();
        if !output.status.success() {
            bail!("python -m sweep exited with {}: {}", output.status, String::from_utf8_lossy(&output.stderr).trim());
        }
        let timings: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&timings)?)?;
        if timings["failed"] != 0 {
            bail!("{} runs of the sweep failed", timings["failed"]);
        }
        let _ = std::fs::remove_dir_all(&out);
        timings["compute_s"].as_f64().map(|c| (c, total)).context("the timings have no compute_s")
    }
}

/// Measure the in-process loop and the sweep on 1 and 2 workers, side by side; without
/// a Python the sweep rows say why they were not measured.
pub fn measure(fmu_dir: &Path, sweep: Option<&Sweep>, runs: usize, repeat: Repeat) -> Result<Vec<Row>> {
    let design = design(runs);
    let contenders = [Contender::InProcess, Contender::Workers(1), Contender::Workers(2)];
    let mut rows: Vec<Row> = contenders.iter().map(|&c| Row { contender: c, runs, outcome: Ok((Vec::new(), Vec::new())) }).collect();
    let Some(sweep) = sweep else {
        for r in &mut rows[1..] {
            r.outcome = Err("not measured: no Python venv (run through `cargo xtask bench`)".into());
        }
        let mut walls = Vec::new();
        repeat.rotate(1, |_| -> Result<()> {
            walls.push(in_process(fmu_dir, &design)?);
            Ok(())
        })?;
        rows[0].outcome = Ok((walls.clone(), walls));
        return Ok(rows);
    };
    let design_file = sweep.dir.join("design.jsonl");
    std::fs::write(&design_file, design_lines(&design))?;
    let mut round = 0;
    repeat.rotate(rows.len(), |i| -> Result<()> {
        let (compute, total) = match rows[i].contender {
            Contender::InProcess => {
                let w = in_process(fmu_dir, &design)?;
                (w, w)
            }
            Contender::Workers(n) => {
                round += 1;
                sweep.run(&design_file, n, round)?
            }
        };
        if let Ok((c, t)) = &mut rows[i].outcome {
            c.push(compute);
            t.push(total);
        }
        Ok(())
    })?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid covers both ranges end to end and every point is distinct.
    #[test]
    fn the_design_spans_both_ranges() {
        let d = design(16);
        assert_eq!(d.len(), 16);
        let b: Vec<f64> = d.iter().map(|p| p[0].1).collect();
        let q: Vec<f64> = d.iter().map(|p| p[1].1).collect();
        assert_eq!((b[0], b[15]), (5.6e8, 1.12e9));
        assert_eq!((q[0], q[3], q[4]), (100.0, 400.0, 100.0));
        let lines = design_lines(&d);
        assert_eq!(lines.lines().count(), 16);
        assert!(lines.starts_with(r#"{"id": 0, "scenario": "E1", "strategy": "ga_eso_mpc", "seed": 1, "parameters": {"plant.bulk_modulus": 560000000.0, "controller.tuned_weight_q": 100.0}}"#));
    }
}
