//! Project chores, in Rust so that they run the same everywhere:
//!
//! - `cargo xtask dist`    build the FMUs in release and package them into `target/fmu/`,
//!   with linux64 (glibc ≥ 2.17) and win64 binaries; `--host-only` builds linux64 for
//!   this machine alone, for quick iterations (also for `demo` and `bench`)
//! - `cargo xtask codegen` rewrite the committed `modelDescription/*.xml`
//! - `cargo xtask demo`    build the FMUs and run the paper's experiments (the main job)
//! - `cargo xtask test`    every test: Rust unit/integration tests (with the win64
//!   binaries under Wine), then the Python importer tests against the packaged FMUs in
//!   a venv this command creates
//! - `cargo xtask bench [--quick]`  performance side by side: controller sample, plant,
//!   E1 under our master, fmpy and libcosim, one GA generation; writes
//!   `results/performance.md`
//!
//! This file only dispatches; one module per task.

mod bench;
mod binaries;
mod codegen;
mod cross;
mod demo;
mod dist;
mod macho;
mod python;
mod test;
mod wine;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

/// One FMU of the workspace.
pub struct Fmu {
    /// Cargo package.
    pub package: &'static str,
    /// Library target name, as in `lib<name>.so` and `<name>.dll`.
    pub lib: &'static str,
    /// The binary that writes the modelDescription and documentation.
    pub describe_bin: &'static str,
    /// FMI modelIdentifier and archive name.
    pub model_identifier: &'static str,
}

/// The FMUs this workspace builds.
pub const FMUS: &[Fmu] = &[
    Fmu {
        package: "fmu-plant-fmi2",
        lib: "fmu_plant_fmi2",
        describe_bin: "fmu-plant-describe",
        model_identifier: "DieCushionPlant",
    },
    Fmu {
        package: "fmu-controller-fmi2",
        lib: "fmu_controller_fmi2",
        describe_bin: "fmu-controller-describe",
        model_identifier: "DieCushionController",
    },
];

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).ancestors().nth(2).expect("tools/xtask sits two levels down").to_path_buf()
}

/// The cargo that runs us, so the same toolchain builds everything.
pub fn cargo() -> Command {
    let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    c.current_dir(root());
    c
}

/// Run a command, failing with its command line when it fails.
pub fn exec(cmd: &mut Command) -> Result<()> {
    let shown = format!("{cmd:?}");
    let status = cmd.status().with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed with {status}");
    }
    Ok(())
}

/// `--host-only` (see `dist`) taken out of `args`; the rest is returned.
fn dist_options(args: &[String]) -> (dist::Options, Vec<String>) {
    let host_only = args.iter().any(|a| a == "--host-only");
    let rest = args.iter().filter(|a| *a != "--host-only").cloned().collect();
    (dist::Options { host_only, every_platform: false }, rest)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (options, rest) = dist_options(args.get(1..).unwrap_or_default());
    match (args.first().map(String::as_str), rest.as_slice()) {
        (Some("dist"), []) => dist::run(options).map(|_| ()),
        (Some("codegen"), []) if !options.host_only => codegen::run(),
        (Some("demo"), []) => demo::run(options),
        (Some("test"), []) if !options.host_only => test::run(),
        (Some("bench"), rest) => bench::run(options, rest),
        _ => {
            eprintln!("usage: cargo xtask <dist [--host-only]|codegen|demo [--host-only]|test|bench [--host-only] [--quick]>");
            std::process::exit(2);
        }
    }
}
