//! (d) One GA generation as the tuner evaluates it: the 30 candidates of generation 0
//! of the `ga_eso_mpc` preset (the shipped untuned weights and 29 random draws, GA
//! seed 1), each scored by E1 + E2 with noise seed 1 through `tuner::Evaluator` on the
//! packaged FMUs. Timed: `Evaluator::evaluate`, which also loads the systems of its
//! worker threads, as every generation of a tuning run does.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use tuner::ga::{Gene, Settings, initial_population};
use tuner::{Evaluator, FAILED, Problem};

use crate::stats::{Repeat, median};

#[derive(Clone, Debug)]
pub struct Row {
    pub threads: usize,
    pub all_cores: bool,
    pub candidates: usize,
    /// Wall time of each repetition, s.
    pub walls: Vec<f64>,
}

impl Row {
    pub fn median_s(&self) -> f64 {
        median(&self.walls)
    }
}

/// The thread counts measured: 1, 2 and, when it is more, every core.
pub fn pools(cores: usize) -> Vec<usize> {
    let mut p = vec![1, 2];
    if cores > 2 {
        p.push(cores);
    }
    p
}

fn problem() -> Problem {
    let gene = |path: &str, lo, hi| Gene { path: path.into(), lo, hi };
    Problem {
        strategy: "ga_eso_mpc".into(),
        genes: vec![gene("controller.tuned_weight_q", 0.0, 400.0), gene("controller.tuned_weight_s", 0.0, 20.0)],
        evaluation_seeds: vec![1],
        scenarios: vec!["E1".into(), "E2".into()],
        defaults: Some(vec![100.0, 0.01]),
    }
}

pub fn measure(fmu_dir: &Path, cores: usize, repeat: Repeat) -> Result<Vec<Row>> {
    let problem = problem();
    let population = initial_population(&problem.genes, &Settings::default(), problem.defaults.clone());
    let mut rows: Vec<Row> = pools(cores)
        .into_iter()
        .map(|threads| Row { threads, all_cores: threads == cores, candidates: population.len(), walls: Vec::new() })
        .collect();
    repeat.rotate(rows.len(), |i| {
        let row = &mut rows[i];
        let evaluator = Evaluator::new(fmu_dir, row.threads)?;
        let t = Instant::now();
        let fitness = evaluator.evaluate(&problem, &population, &|_| {})?;
        row.walls.push(t.elapsed().as_secs_f64());
        if let Some(f) = fitness.iter().find(|f| !(f.is_finite() && **f < FAILED)) {
            bail!("a candidate failed (fitness {f}): the generation did not run as the tuner's would");
        }
        Ok(())
    })?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    #[test]
    fn pools_are_one_two_and_all_cores_when_more() {
        assert_eq!(super::pools(1), [1, 2]);
        assert_eq!(super::pools(2), [1, 2]);
        assert_eq!(super::pools(8), [1, 2, 8]);
    }
}
