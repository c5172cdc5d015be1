//! The closed-loop evaluator shared by every tool that runs the packaged FMUs: the
//! scenarios ([`scenario`]), the [`Runner`] (load and cache the systems, clear and set
//! the overrides, range-check them, run, compute the metrics), the metrics
//! ([`metrics`], [`montecarlo`]'s checks), the JSON-lines protocol of the batch with its
//! schema ([`protocol`]), and the one worker pool ([`pool`]) that the paper matrix, the
//! suite, the Monte Carlo study and the tuner run on.

pub mod metrics;
pub mod montecarlo;
pub mod pool;
pub mod protocol;
pub mod runner;
pub mod scenario;
pub mod stroke;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use fmu_controller::control::Strategy;

pub use metrics::Step;
pub use pool::Pool;
pub use protocol::Request;
pub use runner::{Run, Runner};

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

/// The experiment called `id`, if it is one of SPEC §4's.
pub fn experiment(id: &str) -> Option<Experiment> {
    EXPERIMENTS.iter().find(|e| e.id == id).copied()
}

/// A controller the runs compare: a strategy with fixed parameter values on top of
/// the FMU's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contender {
    /// The name runs and reports use.
    pub name: &'static str,
    /// The `strategy` it runs.
    pub strategy: &'static str,
    /// `controller.<parameter>` values it sets.
    pub overrides: &'static [(&'static str, &'static str)],
}

impl Contender {
    /// The controller's `strategy` code of this contender.
    pub fn code(&self) -> Result<i32> {
        Strategy::from_name(self.strategy)
            .map(Strategy::code)
            .ok_or_else(|| anyhow!("contender {}: the controller has no strategy `{}`", self.name, self.strategy))
    }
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

/// The signals every run records: what the metrics and the checks read.
pub const RECORDED: [&str; 11] = [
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

/// The signals of SPEC §6 a run records when its FMUs have them (older FMUs do not):
/// what the stroke metrics and the stroke plot read.
pub const RECORDED_IF_PRESENT: [&str; 6] = [
    "plant.motor_current",
    "plant.slide_position",
    "plant.mechanical_work",
    "plant.electrical_energy",
    "controller.cycle_phase",
    "plant.cushion_force",
];

/// The signals of the paper's figures (the co-simulation bench records these): all of
/// [`RECORDED`] but the contact force.
pub const PAPER_SIGNALS: &[&str] = RECORDED.split_at(10).0;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every contender's strategy is one the controller knows, with the controller's
    /// own code (pid 1 … ga_eso_mpc 4, the frozen PID a PID).
    #[test]
    fn contenders_take_the_controllers_codes() {
        let codes: Vec<i32> = CONTENDERS.iter().map(|c| c.code().unwrap()).collect();
        assert_eq!(codes, [1, 2, 3, 4, 1]);
        assert!(Contender { name: "x", strategy: "lqr", overrides: &[] }.code().unwrap_err().to_string().contains("`lqr`"));
        assert!(contender("nope").unwrap_err().to_string().contains("pid_frozen"));
    }
}
