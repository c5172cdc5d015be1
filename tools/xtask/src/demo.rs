//! The main job: build the FMUs and run the demo simulation of the plant under
//! fmpy, printing a summary and writing `out/plant_demo.csv`.

use std::process::Command;

use anyhow::Result;

use crate::{dist, python, root, exec};

pub fn run() -> Result<()> {
    dist::run()?;
    let python = python::ensure_venv()?;
    let out = root().join("out");
    std::fs::create_dir_all(&out)?;
    exec(Command::new(python)
        .arg(root().join("tools").join("demo").join("plant_demo.py"))
        .arg(dist::fmu_dir().join("DieCushionPlant.fmu"))
        .arg(out.join("plant_demo.csv")))
}
