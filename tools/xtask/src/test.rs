//! Every test of the project: package the FMUs for every platform (FMI 2.0 and FMI
//! 3.0 archives), set up Wine for the win64 binaries and qemu-user for the
//! aarch64-linux ones, run the Rust tests (the end-to-end ones load the packaged FMUs,
//! those of `binaries.rs`, `wine.rs` and `qemu.rs` check the shipped binaries), then
//! the FMUs under real importers (fmpy, libcosim) from a pinned venv.
//!
//! Unlike `dist` alone, a platform that cannot be built here is a failure: this
//! command installs every tool it needs.

use std::process::Command;

use anyhow::Result;

use crate::cross::{Aarch64Linux, Windows};
use crate::{cargo, dist, exec, python, qemu, root, wine};

pub fn run() -> Result<()> {
    // The end-to-end Rust tests (cosim, experiments) load the packaged FMUs: package first.
    dist::run(dist::Options { host_only: false, every_platform: true })?;
    // The Wine tests and the importer tests compare against our master's command line.
    exec(cargo().args(["build", "--release", "--quiet", "--package", "cosim"]))?;
    wine::prepare(&Windows::ensure()?)?;
    qemu::prepare(&Aarch64Linux::ensure()?)?;
    exec(cargo().args(["test", "--workspace", "--all-targets"]).env("FMU_DIR", dist::fmu_dir()))?;
    let python = python::ensure_venv()?;
    exec(Command::new(python)
        .env("COSIM_BIN", root().join("target").join("release").join("cosim"))
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("tests").join("python"))
        .env("FMU_DIR", dist::fmu_dir())
        .env("FMU3_DIR", dist::fmu3_dir()))
}
