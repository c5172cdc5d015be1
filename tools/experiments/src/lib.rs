//! The paper's closed-loop experiments (SPEC §4) and the scenario suite run through the
//! co-simulation master on the packaged FMUs: the systems ([`scenario`]), the runs,
//! their metrics, the reports and the plots. The GA tuner evaluates its candidates
//! through [`Runner::evaluate_scenarios`].

pub mod metrics;
pub mod montecarlo;
pub mod report;
pub mod scenario;
pub mod suite;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use cosim::{LoadOptions, RunOptions, SimulationResult, System};

use metrics::{Metrics, Step, SuiteMetrics, SuiteTrace, Trace};

/// One experiment of SPEC §4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// `E1` or `E2`.
    pub id: &'static str,
    /// The paper's section.
    pub paper_section: &'static str,
    /// The reference step the metrics are judged against.
    pub step: Step,
}

/// E1: constant 20 mm/s, 10 → 100 bar at 1 s, 0–3 s.
pub const E1: Experiment = Experiment { id: "E1", paper_section: "4.2.1", step: Step { time: 1.0, value: 100.0 } };
/// E2: 30 mm/s · sin(2π·0.2 t), 10 → 200 bar at 1 s, 0–2.5 s.
pub const E2: Experiment = Experiment { id: "E2", paper_section: "4.2.2", step: Step { time: 1.0, value: 200.0 } };
/// Both experiments.
pub const EXPERIMENTS: [Experiment; 2] = [E1, E2];

/// The controller strategies by interface name and `strategy` value.
pub const STRATEGIES: [(&str, i32); 4] = [("pid", 1), ("mpc", 2), ("eso_mpc", 3), ("ga_eso_mpc", 4)];

/// The `strategy` value of a strategy name.
pub fn strategy_value(name: &str) -> Result<i32> {
    STRATEGIES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .ok_or_else(|| anyhow!("unknown strategy `{name}` (known: pid, mpc, eso_mpc, ga_eso_mpc)"))
}

/// A controller the runs compare: a strategy with fixed parameter values on top of
/// the FMU's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contender {
    pub name: &'static str,
    /// The `strategy` it runs.
    pub strategy: &'static str,
    /// `controller.<parameter>` values it sets.
    pub overrides: &'static [(&'static str, &'static str)],
}

/// Every contender: the four strategies at the FMU's defaults, and `pid_frozen`, the PID
/// as the GA tuned it before the scenario suite existed (tuning/pid.json of revision
/// 4586757: K_p = 115.48 rpm/bar, K_i = 0, K_d = 0.1096 rpm·s/bar), kept fixed as the
/// baseline the suite's targets are measured against while the shipped PID is retuned.
pub const CONTENDERS: [Contender; 5] = [
    Contender { name: "pid", strategy: "pid", overrides: &[] },
    Contender { name: "mpc", strategy: "mpc", overrides: &[] },
    Contender { name: "eso_mpc", strategy: "eso_mpc", overrides: &[] },
    Contender { name: "ga_eso_mpc", strategy: "ga_eso_mpc", overrides: &[] },
    Contender {
        name: "pid_frozen",
        strategy: "pid",
        overrides: &[
            ("controller.pid_kp", "115.47850830250664"),
            ("controller.pid_ki", "0.0"),
            ("controller.pid_kd", "0.10964139349461409"),
        ],
    },
];

/// The contender called `name`.
pub fn contender(name: &str) -> Result<&'static Contender> {
    CONTENDERS.iter().find(|c| c.name == name).ok_or_else(|| {
        let known: Vec<&str> = CONTENDERS.iter().map(|c| c.name).collect();
        anyhow!("unknown strategy `{name}` (known: {})", known.join(", "))
    })
}

/// The signals every run records.
pub const RECORDED: [&str; 10] = [
    "plant.pressure",
    "plant.position",
    "plant.velocity",
    "plant.pump_speed",
    "plant.motor_torque",
    "plant.electrical_power",
    "controller.pump_speed_cmd",
    "controller.velocity_estimate",
    "controller.pressure_reference",
    "controller.solver_status",
];

/// What the suite's runs record: [`RECORDED`] and the contact force.
pub const SUITE_RECORDED: [&str; 11] = [
    "plant.pressure",
    "plant.position",
    "plant.velocity",
    "plant.pump_speed",
    "plant.motor_torque",
    "plant.electrical_power",
    "controller.pump_speed_cmd",
    "controller.velocity_estimate",
    "controller.pressure_reference",
    "controller.solver_status",
    "plant.contact_force",
];

/// The workspace's `experiments/` folder.
pub fn experiments_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments")
}

/// The packaged FMUs the end-to-end tests use: `$FMU_DIR` (set by `cargo xtask test`),
/// else the workspace's `target/fmu`; an error says how to build them when missing.
pub fn packaged_fmu_dir() -> Result<PathBuf> {
    let dir = std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"));
    if !dir.join("DieCushionController.fmu").exists() {
        return Err(anyhow!("no FMUs in {}: run `cargo xtask dist`", dir.display()));
    }
    Ok(dir)
}

/// One finished run.
#[derive(Clone, Debug)]
pub struct Run {
    pub experiment: Experiment,
    pub strategy: String,
    pub seed: u32,
    pub metrics: Metrics,
    /// SPEC §5 fitness of this run.
    pub fitness: f64,
    /// Samples where the MPC fell back after a solver failure.
    pub fallbacks: usize,
    pub result: SimulationResult,
}

/// The metrics' view of a result.
pub fn trace(result: &SimulationResult) -> Result<Trace> {
    let column = |name: &str| result.column(name).ok_or_else(|| anyhow!("the result has no column {name}"));
    Ok(Trace {
        time: result.time(),
        pressure: column("plant.pressure")?,
        position: column("plant.position")?,
        torque: column("plant.motor_torque")?,
        power: column("plant.electrical_power")?,
    })
}

/// One finished run of a scenario of the suite.
#[derive(Clone, Debug)]
pub struct SuiteRun {
    pub scenario: &'static str,
    /// The contender's name.
    pub strategy: String,
    pub seed: u32,
    pub metrics: SuiteMetrics,
    /// The suite's GA fitness of this run ([`metrics::suite_fitness`]).
    pub fitness: f64,
    pub result: SimulationResult,
}

/// The suite metrics' view of a result.
pub fn suite_trace(result: &SimulationResult) -> Result<SuiteTrace> {
    let column = |name: &str| result.column(name).ok_or_else(|| anyhow!("the result has no column {name}"));
    Ok(SuiteTrace {
        time: result.time(),
        pressure: column("plant.pressure")?,
        reference: metrics::align_reference(&column("controller.pressure_reference")?),
        position: column("plant.position")?,
        command: column("controller.pump_speed_cmd")?,
        status: column("controller.solver_status")?,
        contact: column("plant.contact_force")?,
    })
}

/// Write every scenario's `experiments/<name>/SystemStructure.ssd` under `dir`; returns
/// the files that changed.
pub fn write_ssp_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut changed = Vec::new();
    for s in scenario::all() {
        let path = dir.join(s.name).join(cosim::ssp::SSD_FILE_NAME);
        let text = scenario::ssd(&s);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            std::fs::create_dir_all(dir.join(s.name))?;
            std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
            changed.push(path);
        }
    }
    Ok(changed)
}

/// Loaded systems, one per scenario, loaded at first use and reused across runs (each
/// run resets them).
pub struct Runner {
    fmu_dir: PathBuf,
    systems: Vec<(String, System)>,
}

impl Runner {
    /// A runner for the systems of `experiments/` with the FMUs found in `fmu_dir`;
    /// checks that the FMUs are there.
    pub fn new(fmu_dir: &Path) -> Result<Self> {
        for model in ["DieCushionPlant", "DieCushionController"] {
            let fmu = fmu_dir.join(format!("{model}.fmu"));
            if !fmu.exists() {
                return Err(anyhow!("no {} (run `cargo xtask dist`)", fmu.display()));
            }
        }
        Ok(Runner { fmu_dir: fmu_dir.to_path_buf(), systems: Vec::new() })
    }

    /// The loaded system of `experiments/<name>/`.
    fn system(&mut self, name: &str) -> Result<&mut System> {
        if let Some(i) = self.systems.iter().position(|(n, _)| n == name) {
            return Ok(&mut self.systems[i].1);
        }
        let options = LoadOptions { fmu_dirs: vec![self.fmu_dir.clone()], ..Default::default() };
        let ssd = experiments_dir().join(name).join(cosim::ssp::SSD_FILE_NAME);
        let system = System::from_ssp_with(&ssd, &options).with_context(|| format!("loading {}", ssd.display()))?;
        self.systems.push((name.to_owned(), system));
        Ok(&mut self.systems.last_mut().expect("just pushed").1)
    }

    /// Run the system `name` with a contender, a noise seed and extra
    /// `component.variable` overrides (applied after the contender's), recording `record`.
    /// Nothing an earlier run set carries over (pid after pid_frozen gets its own gains).
    fn simulate(&mut self, name: &str, strategy: &str, seed: u32, overrides: &[(String, String)], record: &[&str]) -> Result<SimulationResult> {
        let c = contender(strategy)?;
        let system = self.system(name)?;
        system.clear_overrides();
        system.set_parameter("controller.strategy", &strategy_value(c.strategy)?.to_string())?;
        system.set_parameter("plant.noise_seed", &seed.to_string())?;
        for (path, value) in c.overrides {
            system.set_parameter(path, value)?;
        }
        for (path, value) in overrides {
            system.set_parameter(path, value)?;
        }
        let record = Some(record.iter().map(|s| s.to_string()).collect());
        system.run(&RunOptions { record, ..Default::default() }).with_context(|| format!("{name} with {strategy}, seed {seed}"))
    }

    /// Run one scenario of the suite (by name) and compute its suite metrics.
    pub fn run_scenario(&mut self, name: &str, strategy: &str, seed: u32, overrides: &[(String, String)]) -> Result<SuiteRun> {
        let scenario = *scenario::SUITE
            .iter()
            .find(|s| **s == name)
            .ok_or_else(|| anyhow!("unknown scenario `{name}` (known: {})", scenario::SUITE.join(", ")))?;
        let result = self.simulate(name, strategy, seed, overrides, &SUITE_RECORDED)?;
        let tr = suite_trace(&result)?;
        let m = metrics::suite_metrics(&tr);
        Ok(SuiteRun { scenario, strategy: strategy.to_owned(), seed, metrics: m, fitness: metrics::suite_fitness(&tr, &m), result })
    }

    /// The suite fitness of a parameter set: summed over the scenarios and the seeds.
    pub fn evaluate_scenarios(&mut self, strategy: &str, scenarios: &[String], seeds: &[u32], overrides: &[(String, String)]) -> Result<f64> {
        let mut total = 0.0;
        for s in scenarios {
            for &seed in seeds {
                total += self.run_scenario(s, strategy, seed, overrides)?.fitness;
            }
        }
        Ok(total)
    }

    /// Run one experiment with a strategy, a noise seed and extra `component.variable`
    /// overrides (e.g. tuned weights).
    pub fn run(&mut self, experiment: &Experiment, strategy: &str, seed: u32, overrides: &[(String, String)]) -> Result<Run> {
        let result = self.simulate(experiment.id, strategy, seed, overrides, &RECORDED)?;
        let tr = trace(&result)?;
        let fallbacks =
            result.column("controller.solver_status").map_or(0, |s| s.iter().filter(|&&v| v == 2.0).count());
        Ok(Run {
            experiment: *experiment,
            strategy: strategy.to_string(),
            seed,
            metrics: metrics::metrics(&tr, experiment.step),
            fitness: metrics::fitness(&tr, experiment.step),
            fallbacks,
            result,
        })
    }
}

/// Run every (experiment, strategy, seed) on `threads` threads, each with its own
/// systems; the order of the result follows the input order.
pub fn run_matrix(fmu_dir: &Path, strategies: &[String], seeds: &[u32], threads: usize) -> Result<Vec<Run>> {
    let jobs: Vec<(Experiment, String, u32)> = EXPERIMENTS
        .iter()
        .flat_map(|e| strategies.iter().flat_map(move |s| seeds.iter().map(move |&seed| (*e, s.clone(), seed))))
        .collect();
    let threads = threads.clamp(1, jobs.len().max(1));
    type Job = (Experiment, String, u32);
    let chunks: Vec<Vec<(usize, &Job)>> =
        (0..threads).map(|t| jobs.iter().enumerate().skip(t).step_by(threads).collect()).collect();
    let mut runs: Vec<Option<Run>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| -> Result<()> {
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || -> Result<Vec<(usize, Run)>> {
                    let mut runner = Runner::new(fmu_dir)?;
                    chunk.into_iter().map(|(i, (e, s, seed))| Ok((i, runner.run(e, s, *seed, &[])?))).collect()
                })
            })
            .collect();
        for h in handles {
            for (i, run) in h.join().map_err(|_| anyhow!("a worker thread panicked"))?? {
                runs[i] = Some(run);
            }
        }
        Ok(())
    })?;
    Ok(runs.into_iter().map(|r| r.expect("every job ran")).collect())
}
