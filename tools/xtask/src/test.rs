//! Every test of the project, in the order that fails fastest: the Rust tests,
//! then the packaged FMUs under real importers (fmpy, libcosim) from a pinned venv.

use std::process::Command;

use anyhow::Result;

use crate::{cargo, dist, python, root, exec};

pub fn run() -> Result<()> {
    exec(cargo().args(["test", "--workspace", "--all-targets"]))?;
    dist::run()?;
    let python = python::ensure_venv()?;
    exec(Command::new(python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("tests").join("python"))
        .env("FMU_DIR", dist::fmu_dir()))
}
