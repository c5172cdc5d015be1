//! `tuner`: GA tuning of controller parameters by co-simulation of the packaged FMUs.
//!
//! ```text
//! tuner --preset ga_eso_mpc --out tuning/ga_eso_mpc.json     (Q, S, R, ρ, both ESO bandwidths)
//! tuner --preset paper --out tuning/paper.json               (Q and S only, as the paper does)
//! tuner --preset pid --out tuning/pid.json
//! tuner --preset stroke --strokes --out tuning/stroke.json    (ga_eso_mpc's weights and the pre-acceleration, suite + strokes)
//! tuner --strategy eso_mpc --gene controller.eso_pressure_bandwidth=50:400 --scenarios E1,E2 --out my.json
//! ```
//!
//! Every candidate runs each scenario (default: the scenario suite's ten) with each noise
//! seed (default: 1, 2, 3) and scores the sum of the suite fitness. The default of 10
//! generations keeps a full tuning within 5 minutes on two cores: 30 + 9 × 28 = 282
//! candidates × 30 runs ≈ 8 500 closed-loop runs of 2.5–3 s at ≈ 36 ms of CPU each
//! (ga_eso_mpc; the PID's cost a quarter of that).
//!
//! The stroke preset runs SPEC §6's five stroke scenarios besides the suite's ten (15 ×
//! 3 runs per candidate); the shipped ga_eso_mpc tuning came from
//! `--preset stroke --strokes --population 24 --generations 26` (24 + 25 × 22 = 574
//! candidates), ≈ 12 minutes on two cores (`tuning/ga_eso_mpc.json` records the run).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, anyhow, bail};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

use cosim::plot::{Panel, Series, plot_panels};
use tuner::ga::{Gene, Settings};
use tuner::{Evaluator, Problem, tune, tuned};

#[derive(Parser)]
#[command(about = "Tune FMU parameters with a genetic algorithm over the scenario suite")]
struct Args {
    /// A ready problem: `ga_eso_mpc` (Q, S, R, ρ and the two ESO bandwidths), `paper` (Q
    /// and S of ga_eso_mpc only, as the paper tunes) or `pid` (K_p, K_i, K_d).
    #[arg(long)]
    preset: Option<String>,
    /// Strategy the candidates run with (overrides the preset's).
    #[arg(long)]
    strategy: Option<String>,
    /// A gene `component.variable=lo:hi` (repeatable; replaces the preset's genes).
    #[arg(long = "gene")]
    genes: Vec<String>,
    #[arg(long, default_value_t = GENERATIONS)]
    generations: usize,
    #[arg(long, default_value_t = Settings::default().population)]
    population: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Noise seeds each candidate is run with, comma-separated (the fitness is the sum).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    eval_seeds: Vec<u32>,
    /// Scenarios each candidate is run on, comma-separated (default: the scenario suite,
    /// with --strokes also the stroke scenarios of the fitness).
    #[arg(long, value_delimiter = ',')]
    scenarios: Option<Vec<String>>,
    /// Add SPEC §6's stroke scenarios ([`tuner::STROKE_SCENARIOS`]) to the default suite.
    #[arg(long)]
    strokes: bool,
    /// Result file; the checkpoint sits beside it as `<out>.checkpoint.json`.
    #[arg(long)]
    out: PathBuf,
    /// Continue from the checkpoint of an interrupted run.
    #[arg(long)]
    resume: bool,
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// Generations of a default run. SPEC §5 leaves the count open; over the suite's ten
/// scenarios and three noise seeds, 10 generations of 30 keep a tuning within 5 minutes
/// on two cores (the README gives the measured times). In trial runs the ga_eso_mpc
/// preset found its best by generation 6 of 15 and the PID's improved by 0.06 % after
/// generation 5 of 12. Elitism keeps the best, so a longer run can only improve on it
/// (`--generations`, or `--resume` with more).
const GENERATIONS: usize = 10;

/// The genes and shipped defaults of a preset.
fn preset(name: &str) -> Result<(String, Vec<Gene>, Vec<f64>)> {
    let gene = |path: &str, lo, hi| Gene { path: path.into(), lo, hi };
    Ok(match name {
        // The starting point is eso_mpc's hand-set values: Q = 100, S = 0.01, R = 1,
        // ρ = 1000, ω_x = 30 rad/s, ω_p = 50 rad/s. The bandwidths stay below 400 rad/s,
        // where a 1 ms sample still resolves the observer (ω T_s ≤ 0.4).
        "ga_eso_mpc" => (
            "ga_eso_mpc".into(),
            vec![
                gene("controller.tuned_weight_q", 0.0, 400.0),
                gene("controller.tuned_weight_s", 0.0, 20.0),
                gene("controller.tuned_weight_r", 0.0, 20.0),
                gene("controller.tuned_weight_rho", 0.0, 10000.0),
                gene("controller.tuned_eso_position_bandwidth", 5.0, 200.0),
                gene("controller.tuned_eso_pressure_bandwidth", 10.0, 400.0),
            ],
            vec![100.0, 0.01, 1.0, 1000.0, 30.0, 50.0],
        ),
        // The paper's GA: Q ∈ [0, 400] and S ∈ [0, 20] only.
        "paper" => (
            "ga_eso_mpc".into(),
            vec![gene("controller.tuned_weight_q", 0.0, 400.0), gene("controller.tuned_weight_s", 0.0, 20.0)],
            vec![100.0, 0.01], // the untuned eso_mpc weights
        ),
        "pid" => (
            "pid".into(),
            // K_i up to 10 000 rpm/(bar·s): on the suite (a decelerating crank, a servo speed
            // change, model mismatch) a trial run ended at the former bound of 4000.
            vec![gene("controller.pid_kp", 0.0, 200.0), gene("controller.pid_ki", 0.0, 10000.0), gene("controller.pid_kd", 0.0, 1.0)],
            vec![40.0, 400.0, 0.05], // the hand-set gains of PidParams::default()
        ),
        // The whole stroke (SPEC §6): ga_eso_mpc's weights and bandwidths, and the two
        // parameters of the new phases that the stroke fitness sees, the pre-acceleration's
        // speed ratio and acceleration (the impact and the build). Lock time and return
        // speed are left out: the fitness prices neither cycle time nor the force while
        // the slide rises, only a cushion that catches up with the slide, so a GA would
        // drift them to whatever is safe, which is not a tuning. The pre-acceleration's
        // limit stays below 3 m/s²: the rate limit lets the pump's flow change by at most
        // ≈ 3.1 m/s² of cushion acceleration.
        "stroke" => {
            let (strategy, mut genes, mut defaults) = preset("ga_eso_mpc")?;
            genes.extend([gene("controller.preacceleration_ratio", 0.0, 1.0), gene("controller.preacceleration_limit", 0.3, 3.0)]);
            defaults.extend([0.7, 1.5]);
            (strategy, genes, defaults)
        }
        other => bail!("unknown preset `{other}` (known: ga_eso_mpc, paper, pid, stroke)"),
    })
}

fn parse_gene(text: &str) -> Result<Gene> {
    let (path, range) = text.split_once('=').ok_or_else(|| anyhow!("a gene is `component.variable=lo:hi`, got `{text}`"))?;
    let (lo, hi) = range.split_once(':').ok_or_else(|| anyhow!("a gene range is `lo:hi`, got `{range}`"))?;
    let (lo, hi): (f64, f64) = (lo.parse()?, hi.parse()?);
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        bail!("gene {path}: the range {lo}:{hi} is empty");
    }
    Ok(Gene { path: path.into(), lo, hi })
}

fn main() -> Result<()> {
    let args = Args::parse();
    let (mut strategy, mut genes, mut defaults) = match &args.preset {
        Some(p) => {
            let (s, g, d) = preset(p)?;
            (s, g, Some(d))
        }
        None => ("ga_eso_mpc".to_string(), Vec::new(), None),
    };
    if let Some(s) = &args.strategy {
        strategy = s.clone();
    }
    if !args.genes.is_empty() {
        genes = args.genes.iter().map(|g| parse_gene(g)).collect::<Result<_>>()?;
        defaults = None;
    }
    if genes.is_empty() {
        bail!("nothing to tune: give --preset or --gene");
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let settings = Settings { generations: args.generations, population: args.population, seed: args.seed, ..Settings::default() };
    let scenarios = args.scenarios.clone().unwrap_or_else(|| {
        let mut v: Vec<String> = eval::scenario::SUITE.map(String::from).to_vec();
        if args.strokes {
            v.extend(tuner::STROKE_SCENARIOS.map(String::from));
        }
        v
    });
    for s in &scenarios {
        if !eval::scenario::names().any(|n| n == s) {
            let known: Vec<&str> = eval::scenario::names().collect();
            bail!("unknown scenario `{s}` (known: {})", known.join(", "));
        }
    }
    if args.eval_seeds.is_empty() {
        bail!("--eval-seeds needs at least one seed");
    }
    let problem = Problem { strategy, genes, evaluation_seeds: args.eval_seeds.clone(), scenarios, defaults };
    let checkpoint = args.out.with_extension("checkpoint.json");

    let bar = ProgressBar::new((settings.population * settings.generations) as u64);
    bar.set_style(ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} evaluations, {msg}")?.progress_chars("=> "));
    let best = std::sync::Mutex::new(f64::INFINITY);
    let tick = |f: f64| {
        let mut b = best.lock().expect("progress lock");
        if f < *b {
            *b = f;
        }
        bar.set_message(format!("best fitness {:.4}", *b));
        bar.inc(1);
    };
    let started = Instant::now();
    let evaluator = Evaluator::new(&args.fmu_dir, threads)?;
    let population = settings.population;
    let done = |h: &tuner::HistoryEntry| {
        bar.set_position(((h.generation + 1) * population) as u64);
        let line = format!("generation {:>3}: best {:.5} mean {:.5} at {:?}", h.generation, h.best_fitness, h.mean_fitness, h.best_genes);
        // Without a terminal the bar is hidden and so would be its println.
        if bar.is_hidden() { eprintln!("{line}") } else { bar.println(line) }
    };
    let state = tune(&evaluator, problem, settings, &checkpoint, args.resume, &tick, &done)?;
    bar.finish_and_clear();
    let result = tuned(&state, started.elapsed().as_secs_f64(), threads);
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.out, serde_json::to_string_pretty(&result)? + "\n")?;
    let plot = args.out.with_extension("png");
    let curve = |f: fn(&tuner::HistoryEntry) -> f64, label: &str| Series {
        label: label.into(),
        points: result.history.iter().map(|h| (h.generation as f64, f(h))).collect(),
    };
    let panel = Panel {
        title: format!("GA convergence: {} fitness (lower is better)", result.strategy),
        series: vec![curve(|h| h.best_fitness, "best"), curve(|h| h.mean_fitness, "population mean")],
    };
    if result.history.len() > 1 {
        plot_panels(&plot, &[panel], "generation")?;
    }
    println!("best fitness {:.5} (defaults: {:?}) with", result.fitness, result.defaults_fitness);
    for (p, v) in &result.parameters {
        println!("  {p} = {v}");
    }
    println!("wrote {} in {:.1} s on {threads} threads", args.out.display(), result.provenance.wall_time_s);
    Ok(())
}
