//! The main job: build the FMUs, run the paper's experiments E1 and E2 with every
//! strategy and three noise seeds through our co-simulation master (`results/report.md`,
//! the E1/E2 plots, the README's results block), then the scenario suite with the four
//! strategies and the frozen PID baseline (`results/suite.md`, the crank and cold-start
//! plots, the README's suite block).

use anyhow::Result;

use crate::{cargo, dist, exec};

/// `cargo run --release --quiet -p experiments -- <args>`, writing into results/ and the README.
fn experiments(extra: &[&str]) -> Result<()> {
    let mut cmd = cargo();
    cmd.args(["run", "--release", "--quiet", "--package", "experiments", "--", "--fmu-dir", "target/fmu", "--out", "results"]);
    cmd.args(extra);
    cmd.args(["--seeds", "1,2,3", "--readme", "README.md"]);
    exec(&mut cmd)
}

pub fn run(options: dist::Options) -> Result<()> {
    dist::run(options)?;
    experiments(&["--strategies", "pid,mpc,eso_mpc,ga_eso_mpc"])?;
    experiments(&["--suite"])
}
