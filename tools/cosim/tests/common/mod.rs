//! Where the tests find the packaged FMUs and the shipped experiments.

#![allow(dead_code)] // each test binary uses a different part of this module

use std::path::PathBuf;

/// The folder with the packaged FMUs: `$FMU_DIR`, or the workspace's `target/fmu`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"))
}

/// The packaged plant FMU; panics with what to do when it has not been built.
pub fn plant_fmu() -> PathBuf {
    let path = fmu_dir().join("DieCushionPlant.fmu");
    assert!(
        path.is_file(),
        "{} not found: build the FMUs with `cargo xtask dist` (or point FMU_DIR at a folder holding them)",
        path.display()
    );
    path
}

/// `experiments/<name>/SystemStructure.ssd` of the workspace.
pub fn experiment(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../experiments").join(name).join("SystemStructure.ssd")
}

/// Index of the first value at or above `level`.
pub fn first_reaching(values: &[f64], level: f64) -> Option<usize> {
    values.iter().position(|&v| v >= level)
}
