//! Every test of the project: package the FMUs, run the Rust tests (the end-to-end
//! ones load the packaged FMUs), then the FMUs under real importers (fmpy, libcosim)
//! from a pinned venv.

use std::process::Command;

use anyhow::Result;

use crate::{cargo, dist, python, root, exec};

pub fn run() -> Result<()> {
    // The end-to-end Rust tests (cosim, experiments) load the packaged FMUs: package first.
    dist::run()?;
    exec(cargo().args(["test", "--workspace", "--all-targets"]).env("FMU_DIR", dist::fmu_dir()))?;
    // The importer tests compare against our master's command line.
    exec(cargo().args(["build", "--release", "--quiet", "--package", "cosim"]))?;
    let python = python::ensure_venv()?;
    exec(Command::new(python)
        .env("COSIM_BIN", root().join("target").join("release").join("cosim"))
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("tests").join("python"))
        .env("FMU_DIR", dist::fmu_dir()))
}
