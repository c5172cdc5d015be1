//! Batch mode of the evaluator (issue 12): one closed-loop run per JSON line in, one
//! JSON line of metrics out, so that programs outside Rust (the `tools/sweep` package on
//! Dask) can use the evaluator as their unit of work.
//!
//! `cargo run --release -p experiments --bin batch -- [--input runs.jsonl] [--output out.jsonl] [--fmu-dir DIR]`
//!
//! An input line is an object with
//!
//! - `id`: anything JSON, echoed back unchanged (the caller's run id);
//! - `scenario`: a name of the suite (`E1`, `crank`, …, built into this binary) or the
//!   path of an SSP system (`.ssd` file, `.ssp` archive or folder) composed of a
//!   `plant` and a `controller` component, as every system of `experiments/` is;
//! - `strategy` (default `ga_eso_mpc`): a contender of the experiments (`pid`, `mpc`,
//!   `eso_mpc`, `ga_eso_mpc`, `pid_frozen`);
//! - `seed` (default 1): the plant's noise seed;
//! - `parameters` (default none): `component.variable` values, either an object
//!   (`{"plant.bulk_modulus": 5.6e8}`) or a list of `"component.variable=value"` texts.
//!
//! An output line holds the `id`, the input's scenario, strategy and seed, a `status`
//! (`ok`; `non_finite` when the run finished with a NaN or infinity in a recorded
//! signal; `error` when it could not run at all) with the `error` text, and, after a
//! finished run, the `metrics` (the suite's, SPEC §4's peak torque and regenerated
//! energy, and SPEC §4's step metrics prefixed `step_`) and the `checks` of the Monte
//! Carlo robustness study. Every input line gets exactly one output line, in order; a
//! line that fails does not stop the batch. NaN metrics (a run that never settles) are
//! written as `null`.
//!
//! Each scenario is loaded once per process and reused: a run resets the instances and
//! sets its own parameters, and a parameter that an earlier line set but this line does
//! not is put back to the scenario's value (the SSD's, else the FMU's start value), so a
//! line's result does not depend on the lines before it.
//!
//! The lines' types and the runner are `eval`'s (`eval::protocol`, `eval::Runner`);
//! `--schema` prints the names and JSON types of the `metrics` and `checks` fields in
//! the order a line writes them, which the Python side reads for its columns, with the
//! summary's metrics and the Monte Carlo study's design columns and plot.
//!
//! Subcommands serve the Python side: `describe SCENARIO` lists what can be set,
//! `montecarlo-design` writes the robustness study's runs as input lines, and
//! `montecarlo-report` turns their output back into the study's markdown report.

use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use serde_json::{Map, Value as Json, json};

use eval::montecarlo::{self, Check, Design, Nominal};
use serde::{Deserialize, Serialize};
use eval::protocol::{Request, Response, schema};
use eval::{EXPERIMENTS, Runner, contender};
use experiments::montecarlo::{Outcome, markdown, summarize};

#[derive(Parser)]
#[command(about = "Closed-loop runs from JSON lines: one line of metrics per line of input")]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    /// The JSON lines to run (`-`: standard input).
    #[arg(long, default_value = "-")]
    input: PathBuf,
    /// Where to write the result lines (`-`: standard output).
    #[arg(long, default_value = "-")]
    output: PathBuf,
    /// Folder with the packaged FMUs (default: `$FMU_DIR`, else the workspace's target/fmu).
    #[arg(long, global = true)]
    fmu_dir: Option<PathBuf>,
    /// Print the schema of the result lines' `metrics` and `checks` (names and JSON
    /// types, in the order a line writes them), the summary's metrics and the Monte
    /// Carlo study's design columns and plot, and exit.
    #[arg(long)]
    schema: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Print, as one JSON object, the components of a scenario and the variables that
    /// can be set (parameters and inputs), with kind, start value, range and unit.
    Describe {
        /// A suite scenario name or the path of an SSP system.
        scenario: String,
    },
    /// Write the Monte Carlo robustness study's runs (`--bin montecarlo`) as input
    /// lines, in the study's order, each with its variation under `design`.
    MontecarloDesign {
        #[command(flatten)]
        study: Study,
    },
    /// Read the result rows of that design (`sample`, `scenario`, `strategy`, `checks`)
    /// and write the study's markdown report, as `--bin montecarlo` writes it.
    MontecarloReport {
        #[command(flatten)]
        study: Study,
        /// The command line the report names as its producer.
        #[arg(long)]
        command: String,
        /// The result rows (`-`: standard input).
        #[arg(long, default_value = "-")]
        input: PathBuf,
        /// The markdown file (`-`: standard output).
        #[arg(long, default_value = "-")]
        out: PathBuf,
    },
}

/// The Monte Carlo study the two `montecarlo-*` commands share, as `--bin montecarlo`
/// takes it.
#[derive(clap::Args)]
struct Study {
    #[arg(long)]
    samples: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, value_delimiter = ',', default_value = "ga_eso_mpc,pid")]
    strategies: Vec<String>,
}

impl Study {
    /// The nominal plant the study's checks compare with, once its strategies are known.
    fn nominal(&self, fmu_dir: &Path) -> Result<Nominal> {
        check_strategies(&self.strategies)?;
        Nominal::from_fmu(fmu_dir)
    }
}

fn main() {
    // The error chain on one line, without a backtrace: callers show it to their user.
    if let Err(e) = run(Args::parse()) {
        eprintln!("batch: {e:#}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> Result<()> {
    if args.schema {
        println!("{}", serde_json::to_string(&schema()?)?);
        return Ok(());
    }
    let fmu_dir = match args.fmu_dir {
        Some(d) => d,
        None => experiments::packaged_fmu_dir()?,
    };
    match args.command {
        None => {
            let input = open_input(&args.input)?;
            let output = open_output(&args.output)?;
            run_lines(&mut Runner::new(&fmu_dir)?, input, output)
        }
        Some(Command::Describe { scenario }) => {
            let text = serde_json::to_string(&Runner::new(&fmu_dir)?.describe(&scenario)?)?;
            println!("{text}");
            Ok(())
        }
        Some(Command::MontecarloDesign { study }) => {
            let nominal = study.nominal(&fmu_dir)?;
            let mut out = BufWriter::new(std::io::stdout().lock());
            for line in montecarlo_design(&nominal, study.samples, study.seed, &study.strategies)? {
                writeln!(out, "{line}")?;
            }
            out.flush()?;
            Ok(())
        }
        Some(Command::MontecarloReport { study, command, input, out }) => {
            let nominal = study.nominal(&fmu_dir)?;
            let md = montecarlo_report(open_input(&input)?, &nominal, study.samples, study.seed, &study.strategies, &command)?;
            if out == Path::new("-") {
                print!("{md}");
            } else {
                std::fs::write(&out, md).with_context(|| format!("writing {}", out.display()))?;
            }
            Ok(())
        }
    }
}

fn open_input(path: &Path) -> Result<Box<dyn BufRead>> {
    Ok(if path == Path::new("-") {
        Box::new(BufReader::new(std::io::stdin()))
    } else {
        Box::new(BufReader::new(std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?))
    })
}

fn open_output(path: &Path) -> Result<Box<dyn Write>> {
    Ok(if path == Path::new("-") {
        Box::new(BufWriter::new(std::io::stdout()))
    } else {
        Box::new(BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?))
    })
}

fn check_strategies(strategies: &[String]) -> Result<()> {
    for s in strategies {
        contender(s)?;
    }
    Ok(())
}

/// Run every line of `input`, writing one line per line to `output`.
fn run_lines(runner: &mut Runner, input: Box<dyn BufRead>, mut output: Box<dyn Write>) -> Result<()> {
    for (k, line) in input.split(b'\n').enumerate() {
        let line = line.context("reading the input")?;
        let text = String::from_utf8_lossy(&line);
        if text.trim().is_empty() {
            continue;
        }
        let outcome = Request::parse(&text).and_then(|r| runner.run(&r)).map_err(|e| anyhow!("line {}: {e:#}", k + 1));
        // One flushed line per run: a reader sees each result as soon as it exists,
        // and a batch killed half-way leaves only whole lines behind.
        writeln!(output, "{}", serde_json::to_string(&Response::new(&text, outcome))?)?;
        output.flush()?;
    }
    Ok(())
}

/// One input line of the Monte Carlo study. Its keys are in sorted order, as the lines
/// were written when they were JSON maps.
#[derive(Serialize)]
struct DesignLine<'a> {
    /// The study's design columns of the run, for the caller's table.
    design: Design,
    /// The line's index in the study.
    id: usize,
    /// The variation's `plant.*` overrides.
    parameters: &'a Map<String, Json>,
    /// The experiment.
    scenario: &'a str,
    /// The variation's noise seed.
    seed: u32,
    /// The contender.
    strategy: &'a str,
}

/// The Monte Carlo study's runs as input lines, in `run_study`'s order (sample, then
/// experiment, then strategy), with the variation's factors under `design`.
fn montecarlo_design(nominal: &Nominal, samples: usize, seed: u64, strategies: &[String]) -> Result<Vec<String>> {
    if samples == 0 {
        bail!("--samples must be at least 1");
    }
    let mut lines = Vec::new();
    for (i, v) in montecarlo::sample(seed, samples).iter().enumerate() {
        let mut parameters = Map::new();
        for (path, text) in v.overrides(nominal) {
            let x: f64 = text.parse().with_context(|| format!("{path} = {text}"))?;
            parameters.insert(path, json!(x));
        }
        for e in EXPERIMENTS {
            for s in strategies {
                let line = DesignLine {
                    design: Design { sample: i, variation: *v },
                    id: lines.len(),
                    parameters: &parameters,
                    scenario: e.id,
                    seed: v.noise_seed,
                    strategy: s,
                };
                lines.push(serde_json::to_string(&line)?);
            }
        }
    }
    Ok(lines)
}

/// A result row of the study as `montecarlo-report` reads it: the run and its checks,
/// absent when the run failed.
#[derive(Deserialize)]
struct Row {
    /// The sample's index.
    sample: usize,
    /// The experiment.
    scenario: String,
    /// The contender.
    strategy: String,
    /// The run's checks.
    checks: Option<Check>,
}

/// The study's report from the result rows of [`montecarlo_design`]: every (sample,
/// experiment, strategy) exactly once, each with its checks.
fn montecarlo_report(
    input: Box<dyn BufRead>,
    nominal: &Nominal,
    samples: usize,
    seed: u64,
    strategies: &[String],
    command: &str,
) -> Result<String> {
    let variations = montecarlo::sample(seed, samples);
    let position = |sample: usize, experiment: &str, strategy: &str| -> Option<usize> {
        let e = EXPERIMENTS.iter().position(|e| e.id == experiment)?;
        let s = strategies.iter().position(|s| s == strategy)?;
        (sample < samples).then_some((sample * EXPERIMENTS.len() + e) * strategies.len() + s)
    };
    let mut outcomes: Vec<Option<Outcome>> = (0..samples * EXPERIMENTS.len() * strategies.len()).map(|_| None).collect();
    for (k, line) in input.lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let context = || format!("row {}: {line}", k + 1);
        let row: Row = serde_json::from_str(&line).with_context(context)?;
        let (sample, experiment, strategy) = (row.sample, row.scenario.as_str(), row.strategy.as_str());
        let check = row.checks.ok_or_else(|| anyhow!("no `checks`: the run failed")).with_context(context)?;
        let slot = position(sample, experiment, strategy)
            .ok_or_else(|| anyhow!("({sample}, {experiment}, {strategy}) is not a run of this study"))
            .with_context(context)?;
        if outcomes[slot].is_some() {
            bail!("({sample}, {experiment}, {strategy}) appears twice");
        }
        let experiment = eval::experiment(experiment).expect("position checked it");
        outcomes[slot] = Some(Outcome { experiment, strategy: strategy.to_owned(), sample, variation: variations[sample], check });
    }
    let missing = outcomes.iter().filter(|o| o.is_none()).count();
    if missing > 0 {
        bail!("{missing} of the study's {} runs have no row", outcomes.len());
    }
    let outcomes: Vec<Outcome> = outcomes.into_iter().map(|o| o.expect("none missing")).collect();
    Ok(markdown(&summarize(&outcomes), &outcomes, nominal, command, seed))
}
