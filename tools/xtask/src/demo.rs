//! The main job: build the FMUs and run the paper's experiments E1 and E2 with every
//! strategy and three noise seeds through our co-simulation master, printing the
//! results table and writing `results/report.md`, the plots, and the README's
//! results section.

use anyhow::Result;

use crate::{cargo, dist, exec};

pub fn run(options: dist::Options) -> Result<()> {
    dist::run(options)?;
    exec(cargo().args([
        "run",
        "--release",
        "--quiet",
        "--package",
        "experiments",
        "--",
        "--fmu-dir",
        "target/fmu",
        "--out",
        "results",
        "--strategies",
        "pid,mpc,eso_mpc,ga_eso_mpc",
        "--seeds",
        "1,2,3",
        "--readme",
        "README.md",
    ]))
}
