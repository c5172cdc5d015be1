//! Performance, side by side: package the FMUs, build the batch evaluator, then run the
//! bench binary (release) with the venv's Python for the fmpy and libcosim rows and the
//! sweep (tools/sweep). It prints a markdown report and writes `results/performance.md`.
//! Extra arguments (`--quick`, `--parts …`) go to the bench binary.

use anyhow::Result;

use crate::{cargo, dist, exec, python};

pub fn run(options: dist::Options, args: &[String]) -> Result<()> {
    dist::run(options)?;
    // The sweep part runs the batch evaluator as its workers' unit of work.
    exec(cargo().args(["build", "--release", "--quiet", "--package", "experiments", "--bin", "batch"]))?;
    let mut bench = cargo();
    bench.args(["run", "--release", "--quiet", "--package", "bench", "--", "--fmu-dir"]).arg(dist::fmu_dir());
    // Without a venv the Rust parts still run; the report says what was not measured.
    match python::ensure_venv() {
        Ok(python) => {
            bench.arg("--python").arg(python);
        }
        Err(e) => eprintln!("xtask bench: no Python venv ({e:#}); the fmpy and libcosim rows are skipped"),
    }
    exec(bench.args(args))
}
