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
//! Subcommands serve the Python side: `describe SCENARIO` lists what can be set,
//! `montecarlo-design` writes the robustness study's runs as input lines, and
//! `montecarlo-report` turns their output back into the study's markdown report.

use std::io::{BufRead, BufReader, BufWriter, Write};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use cosim::ssp::ParameterValue;
use cosim::{Causality, LoadOptions, RunOptions, System, SystemDescription, Value};
use serde_json::{Map, Value as Json, json};

use experiments::metrics::{self, Step};
use experiments::montecarlo::{self, Check, Nominal, Outcome};
use experiments::{CONTENDERS, E1, E2, EXPERIMENTS, Experiment, Run, SUITE_RECORDED, contender, scenario, strategy_value};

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
    let fmu_dir = match args.fmu_dir {
        Some(d) => d,
        None => experiments::packaged_fmu_dir()?,
    };
    match args.command {
        None => {
            let input = open_input(&args.input)?;
            let output = open_output(&args.output)?;
            Evaluator::new(&fmu_dir)?.run_lines(input, output)
        }
        Some(Command::Describe { scenario }) => {
            let evaluator = Evaluator::new(&fmu_dir)?;
            let text = serde_json::to_string(&evaluator.describe(&scenario)?)?;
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

/// The strategy of a line that names none.
const DEFAULT_STRATEGY: &str = "ga_eso_mpc";

/// One input line, parsed.
#[derive(Debug)]
struct Request {
    scenario: String,
    strategy: String,
    seed: i64,
    /// `component.variable` and the value as text, in the order given.
    parameters: Vec<(String, String)>,
}

/// The parts of a line that are echoed back, taken before anything can fail.
#[derive(Debug, Default)]
struct Echo {
    id: Json,
    scenario: Json,
    strategy: Json,
    seed: Json,
}

/// The text a JSON parameter value stands for (numbers as they round-trip, so the FMU
/// gets the caller's double exactly).
fn value_text(path: &str, v: &Json) -> Result<String> {
    Ok(match v {
        Json::Number(n) if n.is_i64() || n.is_u64() => n.to_string(),
        Json::Number(n) => {
            let x = n.as_f64().ok_or_else(|| anyhow!("parameter {path}: {n} is not a number"))?;
            format!("{x:?}")
        }
        Json::Bool(b) => b.to_string(),
        Json::String(s) => s.clone(),
        other => bail!("parameter {path}: the value {other} is neither a number, a boolean nor a string"),
    })
}

/// Parse one input line into what to echo and what to run.
fn parse_line(text: &str) -> (Echo, Result<Request>) {
    let value: Json = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => return (Echo::default(), Err(anyhow!("the line is not JSON: {e}"))),
    };
    let Json::Object(map) = value else {
        return (Echo::default(), Err(anyhow!("the line is not a JSON object")));
    };
    let field = |k: &str| map.get(k).cloned().unwrap_or(Json::Null);
    let echo = Echo { id: field("id"), scenario: field("scenario"), strategy: field("strategy"), seed: field("seed") };
    let request = (|| -> Result<Request> {
        const KNOWN: [&str; 5] = ["id", "scenario", "strategy", "seed", "parameters"];
        if let Some(k) = map.keys().find(|k| !KNOWN.contains(&k.as_str())) {
            bail!("unknown field `{k}` (known: {})", KNOWN.join(", "));
        }
        let scenario = match map.get("scenario") {
            Some(Json::String(s)) if !s.is_empty() => s.clone(),
            Some(other) => bail!("`scenario` must be a non-empty string, got {other}"),
            None => bail!("the line has no `scenario`"),
        };
        let strategy = match map.get("strategy") {
            None | Some(Json::Null) => DEFAULT_STRATEGY.to_owned(),
            Some(Json::String(s)) => s.clone(),
            Some(other) => bail!("`strategy` must be a string, got {other}"),
        };
        let seed = match map.get("seed") {
            None | Some(Json::Null) => 1,
            Some(v) => v.as_i64().ok_or_else(|| anyhow!("`seed` must be an integer, got {v}"))?,
        };
        let parameters = match map.get("parameters") {
            None | Some(Json::Null) => Vec::new(),
            Some(Json::Object(p)) => p.iter().map(|(k, v)| Ok((k.clone(), value_text(k, v)?))).collect::<Result<_>>()?,
            Some(Json::Array(list)) => list
                .iter()
                .map(|item| {
                    let s = item.as_str().ok_or_else(|| anyhow!("a parameter must be a \"component.variable=value\" text, got {item}"))?;
                    let (k, v) = s.split_once('=').ok_or_else(|| anyhow!("parameter \"{s}\" has no `=`"))?;
                    Ok((k.trim().to_owned(), v.trim().to_owned()))
                })
                .collect::<Result<_>>()?,
            Some(other) => bail!("`parameters` must be an object or a list of \"component.variable=value\", got {other}"),
        };
        Ok(Request { scenario, strategy, seed, parameters })
    })();
    (echo, request)
}

/// A loaded system and what the lines run on it have changed.
struct Loaded {
    /// The scenario as lines name it: a suite name, or the canonical path of the file.
    key: String,
    /// The suite scenario's experiment (E1, E2), whose fixed step the SPEC §4 metrics use.
    experiment: Option<Experiment>,
    system: System,
}

/// What a finished run gives.
struct Finished {
    metrics: Map<String, Json>,
    checks: Map<String, Json>,
    non_finite: Vec<String>,
}

/// The evaluator: the FMUs, the loaded systems, and the nominal plant for the checks.
struct Evaluator {
    fmu_dir: PathBuf,
    systems: Vec<Loaded>,
    nominal: Option<Nominal>,
}

impl Evaluator {
    fn new(fmu_dir: &Path) -> Result<Self> {
        for model in ["DieCushionPlant", "DieCushionController"] {
            let fmu = fmu_dir.join(format!("{model}.fmu"));
            if !fmu.is_file() {
                bail!("no {} (run `cargo xtask dist`, or pass --fmu-dir)", fmu.display());
            }
        }
        Ok(Evaluator { fmu_dir: fmu_dir.to_path_buf(), systems: Vec::new(), nominal: None })
    }

    /// Run every line of `input`, writing one line per line to `output`.
    fn run_lines(&mut self, input: Box<dyn BufRead>, mut output: Box<dyn Write>) -> Result<()> {
        for (k, line) in input.split(b'\n').enumerate() {
            let line = line.context("reading the input")?;
            let text = String::from_utf8_lossy(&line);
            if text.trim().is_empty() {
                continue;
            }
            let (echo, request) = parse_line(&text);
            let outcome = request.and_then(|r| self.run_request(&r));
            let out = result_line(echo, outcome.map_err(|e| anyhow!("line {}: {e:#}", k + 1)));
            // One flushed line per run: a reader sees each result as soon as it exists,
            // and a batch killed half-way leaves only whole lines behind.
            writeln!(output, "{out}")?;
            output.flush()?;
        }
        Ok(())
    }

    /// The loaded system of a scenario, loading it at first use.
    fn load(&mut self, scenario: &str) -> Result<usize> {
        let suite = scenario::SUITE.iter().find(|s| **s == scenario);
        let key = match suite {
            Some(name) => (*name).to_owned(),
            None => {
                let path = Path::new(scenario);
                if !path.exists() {
                    bail!("`{scenario}` is neither a suite scenario ({}) nor an existing SSP file", scenario::SUITE.join(", "));
                }
                path.canonicalize()?.display().to_string()
            }
        };
        if let Some(i) = self.systems.iter().position(|l| l.key == key) {
            return Ok(i);
        }
        let options = LoadOptions { fmu_dirs: vec![self.fmu_dir.clone()], ..Default::default() };
        let (system, experiment) = match suite {
            // The suite's systems are built from their definitions, so this binary needs
            // no checkout of experiments/: only the FMUs (a worker of a cluster has no more).
            Some(name) => {
                let s = scenario::by_name(name).expect("every suite name has a scenario");
                let description = SystemDescription::parse(&scenario::ssd(&s), &self.fmu_dir)?;
                let system = System::from_description(description, &options).with_context(|| format!("scenario {name}"))?;
                (system, EXPERIMENTS.iter().find(|e| e.id == *name).copied())
            }
            None => (System::from_ssp_with(&key, &options)?, None),
        };
        // Every run sets `plant.noise_seed` and `controller.strategy`, and the metrics
        // read both components' outputs.
        if ["plant", "controller"].iter().any(|c| system.description().component(c).is_none()) {
            bail!(
                "{scenario}: batch mode runs a plant–controller loop with components `plant` and `controller` (this system has {})",
                system.component_names().join(", ")
            );
        }
        self.systems.push(Loaded { key, experiment, system });
        Ok(self.systems.len() - 1)
    }

    /// Run one request; a failed run drops its system, so the next line starts from a
    /// freshly loaded one rather than from instances left in an error state.
    fn run_request(&mut self, r: &Request) -> Result<Finished> {
        let i = self.load(&r.scenario)?;
        if self.nominal.is_none() {
            self.nominal = Some(Nominal::from_fmu(&self.fmu_dir)?);
        }
        let nominal = self.nominal.as_ref().expect("just set");
        let loaded = &mut self.systems[i];
        let outcome = catch_unwind(AssertUnwindSafe(|| run_on(loaded, r, nominal)))
            .unwrap_or_else(|panic| Err(anyhow!("the run panicked: {}", panic_text(&panic))));
        if outcome.is_err() {
            self.systems.remove(i);
        }
        outcome
    }

    /// The `describe` document of a scenario.
    fn describe(mut self, scenario: &str) -> Result<Json> {
        let i = self.load(scenario)?;
        let loaded = &mut self.systems[i];
        let description = loaded.system.description().clone();
        let mut components = Vec::new();
        for c in &description.components {
            let instance = loaded.system.instance_mut(&c.name).expect("every component has an instance");
            let model = instance.model();
            let variables: Vec<Json> = model
                .variables
                .iter()
                .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
                .map(|v| {
                    let bound = c.parameters.iter().find(|p| p.name == v.name);
                    json!({
                        "name": v.name,
                        "kind": format!("{:?}", v.kind),
                        "causality": v.causality.to_string(),
                        "variability": v.variability.to_string(),
                        "start": v.start.as_ref().map(value_json),
                        "scenario_value": bound.map(|p| parameter_json(&p.value)),
                        "min": v.min,
                        "max": v.max,
                        "unit": v.unit,
                        "description": v.description,
                    })
                })
                .collect();
            components.push(json!({ "name": c.name, "model": model.model_name, "variables": variables }));
        }
        Ok(json!({
            "scenario": scenario,
            "suite": scenario::SUITE.contains(&scenario),
            "strategies": CONTENDERS.iter().map(|c| c.name).collect::<Vec<_>>(),
            "start_time": description.experiment.start_time,
            "stop_time": description.experiment.stop_time,
            "step_size": description.experiment.step_size,
            "components": components,
        }))
    }
}

fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
        .unwrap_or_else(|| "(no message)".into())
}

fn value_json(v: &Value) -> Json {
    match v {
        Value::Real(x) => json!(x),
        Value::Integer(i) => json!(i),
        Value::Boolean(b) => json!(b),
        Value::String(s) => json!(s),
    }
}

fn parameter_json(v: &ParameterValue) -> Json {
    match v {
        ParameterValue::Real(x) => json!(x),
        ParameterValue::Integer(i) => json!(i),
        ParameterValue::Boolean(b) => json!(b),
        ParameterValue::Enumeration(s) | ParameterValue::String(s) => json!(s),
    }
}

/// Split `component.variable` at the longest component name of `system`.
fn split<'p>(system: &System, path: &'p str) -> Result<(String, &'p str)> {
    system
        .component_names()
        .into_iter()
        .filter_map(|c| Some((c, path.strip_prefix(c)?.strip_prefix('.')?)))
        .max_by_key(|(c, _)| c.len())
        .map(|(c, v)| (c.to_owned(), v))
        .ok_or_else(|| anyhow!("\"{path}\" does not start with a component name and a dot ({})", system.component_names().join(", ")))
}

/// Check a value against its variable before the FMU sees it, for an error that names
/// the parameter, the value and the range.
fn check_value(system: &mut System, path: &str, text: &str) -> Result<()> {
    let (component, name) = split(system, path)?;
    let model = system.instance_mut(&component).expect("split found the component").model();
    let v = model.variable(name).ok_or_else(|| anyhow!("unknown parameter `{path}`: {component} has no variable `{name}`"))?;
    if !matches!(v.causality, Causality::Parameter | Causality::Input) {
        bail!("`{path}` is {}, not a parameter or an input", v.causality);
    }
    let x = match model.parse_value(v, text)? {
        Value::Real(x) => x,
        Value::Integer(i) => f64::from(i),
        _ => return Ok(()),
    };
    if !x.is_finite() {
        bail!("{path} = {text} is not finite");
    }
    if let Some(min) = v.min.filter(|&m| x < m) {
        bail!("{path} = {text} is below its minimum {min}");
    }
    if let Some(max) = v.max.filter(|&m| x > m) {
        bail!("{path} = {text} is above its maximum {max}");
    }
    Ok(())
}

/// Set the request's parameters on a loaded system, run it, and compute the metrics.
fn run_on(loaded: &mut Loaded, r: &Request, nominal: &Nominal) -> Result<Finished> {
    let c = contender(&r.strategy)?;
    let mut sets: Vec<(String, String)> = vec![
        ("controller.strategy".into(), strategy_value(c.strategy)?.to_string()),
        ("plant.noise_seed".into(), r.seed.to_string()),
    ];
    sets.extend(c.overrides.iter().map(|(p, v)| ((*p).to_owned(), (*v).to_owned())));
    sets.extend(r.parameters.iter().cloned());
    let system = &mut loaded.system;
    // What an earlier line set does not carry over to this one.
    system.clear_overrides();
    for (path, text) in &sets {
        check_value(system, path, text)?;
        system.set_parameter(path, text)?;
    }
    let record = Some(SUITE_RECORDED.iter().map(|s| (*s).to_owned()).collect());
    // A refusal by the FMU carries its own message (cosim's FmiError has the log line).
    let result = system.run(&RunOptions { record, ..Default::default() })?;

    let non_finite: Vec<String> = result
        .names()
        .into_iter()
        .filter(|n| result.column(n).is_some_and(|c| c.iter().any(|x| !x.is_finite())))
        .map(str::to_owned)
        .collect();
    let tr = experiments::suite_trace(&result)?;
    let m = metrics::suite_metrics(&tr);
    let fitness = metrics::suite_fitness(&tr, &m);
    // SPEC §4's metrics against the step this run's reference made, its first change and
    // first target as the suite metrics found them: E1's and E2's own step unless the
    // line moved it (`controller.ref_step_value`, `controller.ref_step_time`). A
    // reference that never changes has no step of its own: E1's or E2's then.
    let made = Step { time: m.first_change, value: m.first_target };
    let experiment = match loaded.experiment {
        Some(e) if !(made.time.is_finite() && made.value.is_finite()) => e,
        Some(e) => Experiment { step: made, ..e },
        None => Experiment { id: "", paper_section: "", step: made },
    };
    let trace = experiments::trace(&result)?;
    let spec = metrics::metrics(&trace, experiment.step);
    let step_fitness = metrics::fitness(&trace, experiment.step);
    let run = Run {
        experiment,
        strategy: r.strategy.clone(),
        seed: u32::try_from(r.seed).unwrap_or(0),
        metrics: spec,
        fitness: step_fitness,
        fallbacks: m.fallbacks,
        result,
    };
    let check = montecarlo::check(&run, nominal)?;

    let mut metrics = Map::new();
    let mut put = |k: &str, v: Json| {
        metrics.insert(k.to_owned(), v);
    };
    put("overshoot", json!(m.overshoot));
    put("build_time", json!(m.build_time));
    put("build_stroke", json!(m.build_stroke));
    put("settling_time", json!(m.settling_time));
    put("steady_error_mean", json!(m.steady_error_mean));
    put("steady_error_max", json!(m.steady_error_max));
    put("hold_error", json!(m.hold_error));
    put("iae", json!(m.iae));
    put("command_tv", json!(m.command_tv));
    put("command_tv_total", json!(m.command_tv_total));
    put("oscillation", json!(m.oscillation));
    put("reversals", json!(m.reversals));
    put("limit_cycle", json!(m.limit_cycle()));
    put("fallbacks", json!(m.fallbacks));
    put("min_contact", json!(m.min_contact));
    put("lost_contact", json!(m.lost_contact()));
    put("first_change", json!(m.first_change));
    put("first_target", json!(m.first_target));
    put("fitness", json!(fitness));
    put("peak_torque", json!(spec.peak_torque));
    put("regenerated_energy", json!(spec.regenerated_energy));
    put("step_time", json!(experiment.step.time));
    put("step_value", json!(experiment.step.value));
    put("step_overshoot", json!(spec.overshoot));
    put("step_build_time", json!(spec.build_time));
    put("step_build_stroke", json!(spec.build_stroke));
    put("step_settling_time", json!(spec.settling_time));
    put("step_steady_error_mean", json!(spec.steady_error_mean));
    put("step_steady_error_max", json!(spec.steady_error_max));
    put("step_fitness", json!(step_fitness));
    Ok(Finished { metrics, checks: checks_json(&check), non_finite })
}

/// The robustness checks of a run, as the report mode reads them back.
fn checks_json(c: &Check) -> Map<String, Json> {
    let mut m = Map::new();
    m.insert("non_finite".into(), json!(c.non_finite));
    m.insert("command_out_of_range".into(), json!(c.command_out_of_range));
    m.insert("rate_violations".into(), json!(c.rate_violations));
    m.insert("max_rate".into(), json!(c.max_rate));
    m.insert("max_pressure".into(), json!(c.max_pressure));
    m.insert("pressure_bound".into(), json!(c.pressure_bound));
    m.insert("overshoot".into(), json!(c.overshoot));
    m.insert("build_time".into(), json!(c.build_time));
    m.insert("violations".into(), json!(c.violations()));
    m
}

/// The output line of one input line.
fn result_line(echo: Echo, outcome: Result<Finished>) -> Json {
    let mut line = Map::new();
    line.insert("id".into(), echo.id);
    line.insert("scenario".into(), echo.scenario);
    line.insert("strategy".into(), if echo.strategy.is_null() { json!(DEFAULT_STRATEGY) } else { echo.strategy });
    line.insert("seed".into(), if echo.seed.is_null() { json!(1) } else { echo.seed });
    match outcome {
        Ok(f) if f.non_finite.is_empty() => {
            line.insert("status".into(), json!("ok"));
            line.insert("error".into(), Json::Null);
            line.insert("metrics".into(), Json::Object(f.metrics));
            line.insert("checks".into(), Json::Object(f.checks));
        }
        Ok(f) => {
            line.insert("status".into(), json!("non_finite"));
            line.insert("error".into(), json!(format!("non-finite values in {}", f.non_finite.join(", "))));
            line.insert("metrics".into(), Json::Object(f.metrics));
            line.insert("checks".into(), Json::Object(f.checks));
        }
        Err(e) => {
            line.insert("status".into(), json!("error"));
            line.insert("error".into(), json!(format!("{e:#}")));
            line.insert("metrics".into(), Json::Null);
            line.insert("checks".into(), Json::Null);
        }
    }
    Json::Object(line)
}

/// The Monte Carlo study's runs as input lines, in `run_study`'s order (sample, then
/// experiment, then strategy), with the variation's factors under `design`.
fn montecarlo_design(nominal: &Nominal, samples: usize, seed: u64, strategies: &[String]) -> Result<Vec<Json>> {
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
                lines.push(json!({
                    "id": lines.len(),
                    "scenario": e.id,
                    "strategy": s,
                    "seed": v.noise_seed,
                    "parameters": parameters,
                    "design": {
                        "sample": i,
                        "bulk_modulus_factor": v.bulk_modulus,
                        "leakage_factor": v.leakage,
                        "friction_factor": v.friction,
                        "mass_factor": v.mass,
                        "noise_factor": v.noise,
                    },
                }));
            }
        }
    }
    Ok(lines)
}

/// A float of a checks object (`null` is NaN, as the batch writes NaN).
fn float(checks: &Map<String, Json>, key: &str) -> Result<f64> {
    match checks.get(key) {
        Some(Json::Null) => Ok(f64::NAN),
        Some(v) => v.as_f64().ok_or_else(|| anyhow!("checks.{key} is not a number: {v}")),
        None => Err(anyhow!("the checks have no `{key}`")),
    }
}

fn count(checks: &Map<String, Json>, key: &str) -> Result<usize> {
    let v = checks.get(key).ok_or_else(|| anyhow!("the checks have no `{key}`"))?;
    v.as_u64().map(|n| n as usize).ok_or_else(|| anyhow!("checks.{key} is not a count: {v}"))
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
        let row: Json = serde_json::from_str(&line).with_context(|| format!("row {}", k + 1))?;
        let context = || format!("row {}: {line}", k + 1);
        let sample = row["sample"].as_u64().ok_or_else(|| anyhow!("no `sample`")).with_context(context)? as usize;
        let experiment = row["scenario"].as_str().ok_or_else(|| anyhow!("no `scenario`")).with_context(context)?;
        let strategy = row["strategy"].as_str().ok_or_else(|| anyhow!("no `strategy`")).with_context(context)?;
        let checks = row["checks"].as_object().ok_or_else(|| anyhow!("no `checks`: the run failed")).with_context(context)?;
        let slot = position(sample, experiment, strategy)
            .ok_or_else(|| anyhow!("({sample}, {experiment}, {strategy}) is not a run of this study"))
            .with_context(context)?;
        if outcomes[slot].is_some() {
            bail!("({sample}, {experiment}, {strategy}) appears twice");
        }
        let non_finite = match &checks.get("non_finite") {
            Some(Json::Array(a)) => a.iter().map(|s| s.as_str().unwrap_or("?").to_owned()).collect(),
            Some(Json::String(s)) if s.is_empty() => Vec::new(),
            Some(Json::String(s)) => s.split(',').map(str::to_owned).collect(),
            _ => bail!("row {}: checks.non_finite is neither a list nor a text", k + 1),
        };
        let check = Check {
            non_finite,
            command_out_of_range: count(checks, "command_out_of_range")?,
            rate_violations: count(checks, "rate_violations")?,
            max_rate: float(checks, "max_rate")?,
            max_pressure: float(checks, "max_pressure")?,
            pressure_bound: float(checks, "pressure_bound")?,
            overshoot: float(checks, "overshoot")?,
            build_time: float(checks, "build_time")?,
        };
        let experiment = *[E1, E2].iter().find(|e| e.id == experiment).expect("position checked it");
        outcomes[slot] = Some(Outcome { experiment, strategy: strategy.to_owned(), sample, variation: variations[sample], check });
    }
    let missing = outcomes.iter().filter(|o| o.is_none()).count();
    if missing > 0 {
        bail!("{missing} of the study's {} runs have no row", outcomes.len());
    }
    let outcomes: Vec<Outcome> = outcomes.into_iter().map(|o| o.expect("none missing")).collect();
    Ok(montecarlo::markdown(&montecarlo::summarize(&outcomes), &outcomes, nominal, command, seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line's fields are read with their defaults, parameters in both spellings, and
    /// numbers as the text of the same double.
    #[test]
    fn lines_parse_with_defaults_and_both_parameter_forms() {
        let (echo, r) = parse_line(r#"{"id": "a7", "scenario": "E1", "parameters": {"plant.moving_mass": 0.1, "plant.noise_seed": 3}}"#);
        let r = r.unwrap();
        assert_eq!(echo.id, json!("a7"));
        assert_eq!((r.strategy.as_str(), r.seed), ("ga_eso_mpc", 1));
        assert_eq!(r.parameters, [("plant.moving_mass".to_owned(), "0.1".to_owned()), ("plant.noise_seed".to_owned(), "3".to_owned())]);
        let (_, r) = parse_line(r#"{"scenario": "x.ssd", "strategy": "pid", "seed": 9, "parameters": ["controller.pid_kp = 12.5"]}"#);
        let r = r.unwrap();
        assert_eq!((r.scenario.as_str(), r.strategy.as_str(), r.seed), ("x.ssd", "pid", 9));
        assert_eq!(r.parameters, [("controller.pid_kp".to_owned(), "12.5".to_owned())]);
        let x = 0.1 + 0.2;
        let (_, r) = parse_line(&format!(r#"{{"scenario": "E1", "parameters": {{"plant.moving_mass": {x:?}}}}}"#));
        assert_eq!(r.unwrap().parameters[0].1.parse::<f64>().unwrap(), x, "the double survives the trip");
    }

    /// A bad line is an error that says what is wrong, and still echoes its id.
    #[test]
    fn bad_lines_say_what_is_wrong() {
        let error = |text: &str| format!("{:#}", parse_line(text).1.unwrap_err());
        assert!(error("{").contains("not JSON"));
        assert!(error("[1]").contains("not a JSON object"));
        assert!(error(r#"{"id": 1}"#).contains("no `scenario`"));
        assert!(error(r#"{"scenario": "E1", "sede": 2}"#).contains("unknown field `sede`"));
        assert!(error(r#"{"scenario": "E1", "seed": 1.5}"#).contains("`seed` must be an integer"));
        assert!(error(r#"{"scenario": "E1", "parameters": ["plant.x"]}"#).contains("has no `=`"));
        assert!(error(r#"{"scenario": "E1", "parameters": {"plant.x": [1]}}"#).contains("plant.x"));
        assert_eq!(parse_line(r#"{"id": 42, "seed": 1.5, "scenario": "E1"}"#).0.id, json!(42));
    }

    /// A failed run's line has the status, the error and no metrics; a finished run's
    /// NaN metrics are nulls.
    #[test]
    fn result_lines_carry_the_status() {
        let e = result_line(Echo { id: json!(3), ..Default::default() }, Err(anyhow!("refused")));
        assert_eq!(e["status"], "error");
        assert_eq!(e["error"], "refused");
        assert_eq!(e["metrics"], Json::Null);
        assert_eq!((e["strategy"].as_str(), e["seed"].as_i64()), (Some("ga_eso_mpc"), Some(1)));
        let mut metrics = Map::new();
        metrics.insert("settling_time".into(), json!(f64::NAN));
        let f = Finished { metrics, checks: Map::new(), non_finite: vec!["plant.pressure".into()] };
        let line = result_line(Echo::default(), Ok(f));
        assert_eq!(line["status"], "non_finite");
        assert_eq!(line["error"], "non-finite values in plant.pressure");
        assert_eq!(line["metrics"]["settling_time"], Json::Null);
    }
}
