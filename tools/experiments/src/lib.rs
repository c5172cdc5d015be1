//! The paper's closed-loop experiments (SPEC §4) run through the co-simulation
//! master on the packaged FMUs: the runs, their metrics, the report and the plots.
//! The GA tuner evaluates its candidates through [`Runner::evaluate`].

pub mod metrics;
pub mod montecarlo;
pub mod report;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use cosim::{LoadOptions, RunOptions, SimulationResult, System};

use metrics::{Metrics, Step, Trace};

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

/// Loaded systems of both experiments, reused across runs (each run resets them).
pub struct Runner {
    systems: Vec<(Experiment, System)>,
}

impl Runner {
    /// Load E1 and E2 from `experiments/` with the FMUs found in `fmu_dir`.
    pub fn new(fmu_dir: &Path) -> Result<Self> {
        let options = LoadOptions { fmu_dirs: vec![fmu_dir.to_path_buf()], ..Default::default() };
        let systems = EXPERIMENTS
            .iter()
            .map(|e| {
                let ssd = experiments_dir().join(e.id).join("SystemStructure.ssd");
                let system = System::from_ssp_with(&ssd, &options).with_context(|| format!("loading {}", ssd.display()))?;
                Ok((*e, system))
            })
            .collect::<Result<_>>()?;
        Ok(Runner { systems })
    }

    fn system(&mut self, experiment: &Experiment) -> &mut System {
        &mut self.systems.iter_mut().find(|(e, _)| e.id == experiment.id).expect("both experiments are loaded").1
    }

    /// Run one experiment with a strategy, a noise seed and extra `component.variable`
    /// overrides (e.g. tuned weights).
    pub fn run(&mut self, experiment: &Experiment, strategy: &str, seed: u32, overrides: &[(String, String)]) -> Result<Run> {
        let system = self.system(experiment);
        system.set_parameter("controller.strategy", &strategy_value(strategy)?.to_string())?;
        system.set_parameter("plant.noise_seed", &seed.to_string())?;
        for (path, value) in overrides {
            system.set_parameter(path, value)?;
        }
        let record = Some(RECORDED.iter().map(|s| s.to_string()).collect());
        let result = system
            .run(&RunOptions { record, ..Default::default() })
            .with_context(|| format!("{} with {strategy}, seed {seed}", experiment.id))?;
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

    /// The SPEC §5 fitness of a parameter set: summed over E1 and E2 and the seeds.
    pub fn evaluate(&mut self, strategy: &str, seeds: &[u32], overrides: &[(String, String)]) -> Result<f64> {
        let mut total = 0.0;
        for e in EXPERIMENTS {
            for &seed in seeds {
                total += self.run(&e, strategy, seed, overrides)?.fitness;
            }
        }
        Ok(total)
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
