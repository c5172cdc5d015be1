//! Tuning FMU parameters with a genetic algorithm (SPEC §5): every candidate is a set
//! of `component.variable` values, scored by closed-loop co-simulation of the packaged
//! FMUs through the evaluator's pool ([`eval::Pool`]) on a list of scenarios (the scenario suite by
//! default) and noise seeds, with the suite's fitness (`eval::metrics::suite_fitness`:
//! SPEC §5's tracking and stroke terms, an effort term on the command's total variation,
//! and penalties for the hard bound, solver fallbacks and loss of contact; on a run with
//! strokes, SPEC §6's stroke terms in place of the tracking, stroke and contact terms:
//! `eval::stroke::stroke_fitness`, [`SUITE_FITNESS`]). Applying a
//! result needs no code change: it is a list of parameter values.

pub mod ga;

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use eval::{Pool, Request, Runner};
use ga::{Gene, Settings};

/// What is tuned and how it is scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    /// Controller strategy the candidates run with.
    pub strategy: String,
    pub genes: Vec<Gene>,
    /// Noise seeds each candidate is run with (fitness summed over them and the scenarios).
    pub evaluation_seeds: Vec<u32>,
    /// Scenarios (`experiments/<name>/`) each candidate is run on.
    pub scenarios: Vec<String>,
    /// Values of the genes in the shipped FMU, evaluated as a candidate of generation 0.
    pub defaults: Option<Vec<f64>>,
}

/// One generation's record in the convergence history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    pub generation: usize,
    pub best_fitness: f64,
    pub mean_fitness: f64,
    pub best_genes: Vec<f64>,
}

/// The state after a generation: enough to resume, and the final output when done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub problem: Problem,
    pub settings: Settings,
    /// Index of the last evaluated generation.
    pub generation: usize,
    pub population: Vec<Vec<f64>>,
    pub fitness: Vec<f64>,
    pub history: Vec<HistoryEntry>,
    /// Fitness of the shipped defaults, when they were part of generation 0.
    pub defaults_fitness: Option<f64>,
}

/// The file a tuning run leaves behind: the best parameters with their provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuned {
    pub strategy: String,
    /// `component.variable` → value.
    pub parameters: std::collections::BTreeMap<String, f64>,
    pub fitness: f64,
    pub defaults_fitness: Option<f64>,
    pub provenance: Provenance,
    pub history: Vec<HistoryEntry>,
}

/// Where a tuned result came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub seed: u64,
    pub generations: usize,
    pub population: usize,
    pub crossover: f64,
    pub mutation: f64,
    pub elites: usize,
    pub genes: Vec<Gene>,
    pub evaluation_seeds: Vec<u32>,
    /// The scenarios the fitness sums over.
    pub experiments: Vec<String>,
    /// Which fitness scored the runs: [`SUITE_FITNESS`] (empty in files written before
    /// the scenario suite, which were scored by SPEC §5's fitness on E1 and E2 alone).
    #[serde(default)]
    pub fitness: String,
    /// UTC date of the run, YYYY-MM-DD.
    pub date: String,
    pub wall_time_s: f64,
    pub threads: usize,
    pub tool: String,
}

/// The overrides that apply a candidate.
pub fn overrides(genes: &[Gene], values: &[f64]) -> Vec<(String, String)> {
    genes.iter().zip(values).map(|(g, v)| (g.path.clone(), format!("{v:?}"))).collect()
}

/// The name of the fitness the tuner scores with, as its result files record it.
pub const SUITE_FITNESS: &str = "suite: SPEC 5 + effort on the command's total variation + penalties (hard bound, fallbacks, loss of contact); \
     a run with strokes (SPEC 6): per stroke sigma * integral |r - p| / r dt from contact to BDC + (1 - sigma) * build stroke / 10 mm \
     + 0.01 per % of impact peak + penalties (impact above 7.5 %, catching up with the slide, contact lost before BDC), plus the same effort and fallbacks";

/// The stroke scenarios `tuner --strokes` adds to the suite: all of SPEC §6's but
/// `strokes_10`, whose ten strokes cost as much as the rest of the suite together (48 s of
/// simulation against 3 s) and add only the repeatability, which the fitness does not price.
pub const STROKE_SCENARIOS: [&str; 5] = ["stroke_crank", "stroke_servo", "impact_40", "impact_40_pre", "stroke_mismatch"];

/// A failed evaluation (an FMU refused the candidate) scores this.
pub const FAILED: f64 = 1e9;

/// Evaluates candidates on the evaluator's pool: a fixed set of worker threads, each
/// owning loaded systems that it keeps from one generation to the next.
pub struct Evaluator {
    pool: Pool,
}

/// The suite fitness of a parameter set: summed over the scenarios and the seeds.
fn evaluate_scenarios(runner: &mut Runner, problem: &Problem, overrides: &[(String, String)]) -> Result<f64> {
    let mut total = 0.0;
    for s in &problem.scenarios {
        for &seed in &problem.evaluation_seeds {
            total += runner.run(&Request::new(s, &problem.strategy, seed.into(), overrides))?.fitness;
        }
    }
    Ok(total)
}

impl Evaluator {
    /// An evaluator on `threads` threads (at least one) for the FMUs in `fmu_dir`.
    pub fn new(fmu_dir: &Path, threads: usize) -> Result<Self> {
        Ok(Evaluator { pool: Pool::new(fmu_dir, threads)? })
    }

    /// The fitness of every candidate, in order; `tick` is called after each. A candidate
    /// an FMU refuses scores [`FAILED`]; when every candidate fails, the first failure is
    /// returned as the error (a misspelt gene, a missing scenario), since no generation
    /// can be ranked then.
    pub fn evaluate(&self, problem: &Problem, candidates: &[Vec<f64>], tick: &(dyn Fn(f64) + Sync)) -> Result<Vec<f64>> {
        let outcomes = self.pool.map(candidates, |runner, candidate| {
            let outcome = evaluate_scenarios(runner, problem, &overrides(&problem.genes, candidate));
            tick(outcome.as_ref().map_or(FAILED, |&f| f));
            outcome
        });
        let fitness: Vec<f64> = outcomes.iter().map(|o| o.as_ref().map_or(FAILED, |&f| f)).collect();
        if !fitness.is_empty() && fitness.iter().all(|&f| f == FAILED) {
            // Every outcome is an error here (a real fitness never reaches FAILED), and the
            // first in input order is the one to show.
            if let Some((i, Err(e))) = outcomes.into_iter().enumerate().find(|(_, o)| o.is_err()) {
                return Err(e.context(format!("every candidate failed; candidate {i}, {:?}", candidates[i])));
            }
        }
        Ok(fitness)
    }
}

fn record(generation: usize, population: &[Vec<f64>], fitness: &[f64]) -> HistoryEntry {
    let best = ga::ranking(fitness)[0];
    let finite: Vec<f64> = fitness.iter().copied().filter(|f| f.is_finite() && *f < FAILED).collect();
    HistoryEntry {
        generation,
        best_fitness: fitness[best],
        mean_fitness: finite.iter().sum::<f64>() / finite.len().max(1) as f64,
        best_genes: population[best].clone(),
    }
}

/// Run (or resume) the GA, writing `checkpoint` after every generation. `progress` gets
/// each evaluated fitness and, after each generation, the history entry.
pub fn tune(
    evaluator: &Evaluator,
    problem: Problem,
    settings: Settings,
    checkpoint: &Path,
    resume: bool,
    tick: &(dyn Fn(f64) + Sync),
    generation_done: &dyn Fn(&HistoryEntry),
) -> Result<Checkpoint> {
    let mut state = if resume && checkpoint.exists() {
        let text = std::fs::read_to_string(checkpoint)?;
        let mut state: Checkpoint = serde_json::from_str(&text).with_context(|| format!("reading {}", checkpoint.display()))?;
        let same_settings = Settings { generations: settings.generations, ..state.settings.clone() } == settings;
        if state.problem != problem || !same_settings {
            bail!("{} was written for another problem or other settings; remove it or drop --resume", checkpoint.display());
        }
        state.settings.generations = settings.generations;
        state
    } else {
        let defaults = problem.defaults.clone().filter(|d| d.iter().zip(&problem.genes).all(|(v, g)| (g.lo..=g.hi).contains(v)));
        let population = ga::initial_population(&problem.genes, &settings, defaults.clone());
        let fitness = evaluator.evaluate(&problem, &population, tick)?;
        let defaults_fitness = defaults.map(|_| fitness[0]);
        let history = vec![record(0, &population, &fitness)];
        generation_done(&history[0]);
        let state = Checkpoint { problem: problem.clone(), settings: settings.clone(), generation: 0, population, fitness, history, defaults_fitness };
        save(checkpoint, &state)?;
        state
    };
    while state.generation + 1 < state.settings.generations {
        let g = state.generation;
        let next = ga::next_generation(&problem.genes, &state.settings, g, &state.population, &state.fitness);
        // Elites keep their (deterministic) fitness; only the new children are run.
        let order = ga::ranking(&state.fitness);
        let elites = state.settings.elites.min(next.len());
        let mut fitness: Vec<f64> = order.iter().take(elites).map(|&i| state.fitness[i]).collect();
        fitness.extend(evaluator.evaluate(&problem, &next[elites..], tick)?);
        state.generation = g + 1;
        state.population = next;
        state.fitness = fitness;
        let entry = record(state.generation, &state.population, &state.fitness);
        generation_done(&entry);
        state.history.push(entry);
        save(checkpoint, &state)?;
    }
    Ok(state)
}

fn save(path: &Path, state: &Checkpoint) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    // Write then rename, so an interruption never leaves half a checkpoint.
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(state)?)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Today's UTC date as YYYY-MM-DD (civil-from-days, proleptic Gregorian).
pub fn today() -> String {
    let days = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() / 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The output of a finished run.
pub fn tuned(state: &Checkpoint, wall_time_s: f64, threads: usize) -> Tuned {
    let best = ga::ranking(&state.fitness)[0];
    Tuned {
        strategy: state.problem.strategy.clone(),
        parameters: state.problem.genes.iter().map(|g| g.path.clone()).zip(state.population[best].iter().copied()).collect(),
        fitness: state.fitness[best],
        defaults_fitness: state.defaults_fitness,
        provenance: Provenance {
            seed: state.settings.seed,
            generations: state.settings.generations,
            population: state.settings.population,
            crossover: state.settings.crossover,
            mutation: state.settings.mutation,
            elites: state.settings.elites,
            genes: state.problem.genes.clone(),
            evaluation_seeds: state.problem.evaluation_seeds.clone(),
            experiments: state.problem.scenarios.clone(),
            fitness: SUITE_FITNESS.into(),
            date: today(),
            wall_time_s,
            threads,
            tool: format!("tuner {}", env!("CARGO_PKG_VERSION")),
        },
        history: state.history.clone(),
    }
}
