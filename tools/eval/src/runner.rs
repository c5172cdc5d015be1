//! The runner: the one place that loads and caches a system per scenario, sets a run's
//! contender, seed and overrides (checked against the model description) on a clean
//! system, runs it and computes every metric.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use cosim::ssp::ParameterValue;
use cosim::{Causality, LoadOptions, RunOptions, SimulationResult, System, SystemDescription, Value};
use serde_json::{Value as Json, json};

use crate::metrics::{self, Metrics, Step, SuiteMetrics, Trace};
use crate::montecarlo::{self, Check, Nominal};
use crate::protocol::Request;
use crate::stroke::{self, EndStop, StrokeMetrics};
use crate::{CONTENDERS, Experiment, RECORDED, RECORDED_IF_PRESENT, contender, scenario};

/// The FMUs a runner needs in its folder.
pub const MODELS: [&str; 2] = ["DieCushionPlant", "DieCushionController"];

/// One finished run and everything measured on it.
#[derive(Clone, Debug)]
pub struct Run {
    /// The scenario as the request named it.
    pub scenario: String,
    /// The contender's name.
    pub strategy: String,
    /// The plant's noise seed.
    pub seed: i64,
    /// The suite's metrics.
    pub metrics: SuiteMetrics,
    /// The stroke metrics of SPEC §6 (`strokes` = 0 for a run without strokes).
    pub stroke: StrokeMetrics,
    /// The GA fitness: [`metrics::suite_fitness`], or for a run with strokes
    /// [`stroke::stroke_fitness`] plus the suite's effort and fallback terms.
    pub fitness: f64,
    /// The step SPEC §4's metrics are against: the one the run's reference made, else
    /// its experiment's.
    pub step: Step,
    /// SPEC §4's metrics against [`Run::step`].
    pub step_metrics: Metrics,
    /// SPEC §5's fitness against [`Run::step`].
    pub step_fitness: f64,
    /// The Monte Carlo study's checks.
    pub check: Check,
    /// The recorded signals ([`RECORDED`]).
    pub result: SimulationResult,
}

/// A loaded system, keyed by the scenario as lines name it.
struct Loaded {
    /// A suite name, or the canonical path of the file.
    key: String,
    /// The suite scenario's experiment (E1, E2), whose step the SPEC §4 metrics fall
    /// back to.
    experiment: Option<Experiment>,
    system: System,
}

/// Loaded systems, one per scenario, loaded at first use and reused across runs (each
/// run resets them and sets all its own parameters, so a run does not depend on the
/// runs before it), and the nominal plant the checks compare with.
pub struct Runner {
    fmu_dir: PathBuf,
    systems: Vec<Loaded>,
    nominal: Option<Nominal>,
}

impl Runner {
    /// A runner for the FMUs in `fmu_dir`; checks that they are there.
    pub fn new(fmu_dir: &Path) -> Result<Self> {
        for model in MODELS {
            let fmu = fmu_dir.join(format!("{model}.fmu"));
            if !fmu.is_file() {
                bail!("no {} (run `cargo xtask dist`, or pass --fmu-dir)", fmu.display());
            }
        }
        Ok(Runner { fmu_dir: fmu_dir.to_path_buf(), systems: Vec::new(), nominal: None })
    }

    /// The index of the loaded system of a scenario, loading it at first use. A suite
    /// name is built from its definition, so no checkout of `experiments/` is needed
    /// (a worker of a cluster has only the FMUs); anything else is an SSP file.
    fn load(&mut self, scenario: &str) -> Result<usize> {
        let suite = scenario::names().find(|s| *s == scenario);
        let key = match suite {
            Some(name) => (*name).to_owned(),
            None => {
                let path = Path::new(scenario);
                if !path.exists() {
                    let known: Vec<&str> = scenario::names().collect();
                    bail!("`{scenario}` is neither a suite scenario ({}) nor an existing SSP file", known.join(", "));
                }
                path.canonicalize()?.display().to_string()
            }
        };
        if let Some(i) = self.systems.iter().position(|l| l.key == key) {
            return Ok(i);
        }
        let options = LoadOptions { fmu_dirs: vec![self.fmu_dir.clone()], ..Default::default() };
        let (system, experiment) = match suite {
            Some(name) => {
                let s = scenario::by_name(name).expect("every suite name has a scenario");
                let description = SystemDescription::parse(&scenario::ssd(&s), &self.fmu_dir)?;
                let system = System::from_description(description, &options).with_context(|| format!("scenario {name}"))?;
                (system, crate::experiment(name))
            }
            None => (System::from_ssp_with(&key, &options)?, None),
        };
        // Every run sets `plant.noise_seed` and `controller.strategy`, and the metrics
        // read both components' outputs.
        if ["plant", "controller"].iter().any(|c| system.description().component(c).is_none()) {
            bail!(
                "{scenario}: the evaluator runs a plant–controller loop with components `plant` and `controller` (this system has {})",
                system.component_names().join(", ")
            );
        }
        self.systems.push(Loaded { key, experiment, system });
        Ok(self.systems.len() - 1)
    }

    /// Make one run. A failed run drops its system, so the next run starts from a
    /// freshly loaded one rather than from instances left in an error state.
    pub fn run(&mut self, r: &Request) -> Result<Run> {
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
        outcome.with_context(|| format!("{} with {}, seed {}", r.scenario, r.strategy(), r.seed()))
    }

    /// The `describe` document of a scenario: its components and the variables that can
    /// be set (parameters and inputs), with kind, start value, range and unit.
    pub fn describe(&mut self, scenario: &str) -> Result<Json> {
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
            "suite": scenario::names().any(|s| s == scenario),
            "strategies": CONTENDERS.iter().map(|c| c.name).collect::<Vec<_>>(),
            "start_time": description.experiment.start_time,
            "stop_time": description.experiment.stop_time,
            "step_size": description.experiment.step_size,
            "components": components,
        }))
    }
}

/// Set the request's contender, seed and parameters on a clean system (each checked
/// against its variable first), run it, and compute the metrics.
fn run_on(loaded: &mut Loaded, r: &Request, nominal: &Nominal) -> Result<Run> {
    let c = contender(r.strategy())?;
    let mut sets: Vec<(String, String)> =
        vec![("controller.strategy".into(), c.code()?.to_string()), ("plant.noise_seed".into(), r.seed().to_string())];
    sets.extend(c.overrides.iter().map(|(p, v)| ((*p).to_owned(), (*v).to_owned())));
    sets.extend(r.overrides()?);
    let system = &mut loaded.system;
    // What an earlier run set does not carry over to this one.
    system.clear_overrides();
    for (path, text) in &sets {
        check_value(system, path, text)?;
        system.set_parameter(path, text)?;
    }
    let mut record: Vec<String> = RECORDED.iter().map(|s| (*s).to_owned()).collect();
    for name in RECORDED_IF_PRESENT {
        let (component, variable) = split(system, name)?;
        if system.instance_mut(&component).is_some_and(|i| i.model().variable(variable).is_some()) {
            record.push(name.to_owned());
        }
    }
    let record = Some(record);
    // A refusal by the FMU carries its own message (cosim's FmiError has the log line).
    let result = system.run(&RunOptions { record, ..Default::default() })?;

    let trace = Trace::of(&result)?;
    let m = metrics::suite_metrics(&trace);
    let stroke_metrics = stroke::stroke_metrics(&trace, EndStop::default());
    // A run with strokes loses contact between them by design, and its reference means
    // nothing outside the draw: the stroke terms replace the suite's tracking, stroke and
    // contact terms; the effort on the command and the fallbacks count as in the suite.
    let fitness = if stroke_metrics.strokes > 0 {
        stroke::stroke_fitness(&trace, EndStop::default())
            + metrics::EFFORT_WEIGHT * m.command_tv_total
            + metrics::FALLBACK_PENALTY * m.fallbacks as f64
    } else {
        metrics::suite_fitness(&trace, &m)
    };
    // SPEC §4's metrics against the step this run's reference made, its first change and
    // first target as the suite metrics found them: E1's and E2's own step unless the
    // run moved it (`controller.ref_step_value`, `controller.ref_step_time`). A
    // reference that never changes has no step of its own: E1's or E2's then.
    let made = Step { time: m.first_change, value: m.first_target };
    let step = match loaded.experiment {
        Some(e) if !(made.time.is_finite() && made.value.is_finite()) => e.step,
        _ => made,
    };
    let step_metrics = metrics::metrics(&trace, step);
    let check = montecarlo::check(&result, &step_metrics, nominal)?;
    Ok(Run {
        scenario: r.scenario.clone(),
        strategy: r.strategy().to_owned(),
        seed: r.seed(),
        metrics: m,
        stroke: stroke_metrics,
        fitness,
        step,
        step_metrics,
        step_fitness: metrics::fitness(&trace, step, &step_metrics),
        check,
        result,
    })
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
