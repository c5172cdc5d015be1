//! Project chores, in Rust so that they run the same everywhere: `dist`, `codegen`,
//! `demo` (the main job), `test` and `bench`; `cargo xtask --help` lists them with what
//! each does, from the doc comments of [`Task`].
//!
//! This file only parses the command line and dispatches; one module per task.

mod bench;
mod binaries;
mod codegen;
#[cfg(test)]
mod compare;
mod cross;
mod demo;
mod dist;
mod macho;
mod python;
mod qemu;
mod test;
mod wine;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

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

/// The FMI 3.0 shells of the same models (archives in `target/fmu/fmi3/`).
pub const FMUS3: &[Fmu] = &[
    Fmu {
        package: "fmu-plant-fmi3",
        lib: "fmu_plant_fmi3",
        describe_bin: "fmu-plant-fmi3-describe",
        model_identifier: "DieCushionPlant",
    },
    Fmu {
        package: "fmu-controller-fmi3",
        lib: "fmu_controller_fmi3",
        describe_bin: "fmu-controller-fmi3-describe",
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

/// Project chores: build and package the FMUs, run the demo and the tests.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

/// The chores, one module each.
#[derive(Debug, Subcommand)]
enum Task {
    /// Build and package the FMUs for every platform into target/fmu/ (FMI 2.0) and target/fmu/fmi3/
    ///
    /// Each FMI 2.0 archive gets linux64 (glibc ≥ 2.17), win64 and darwin64 binaries;
    /// each FMI 3.0 archive x86_64-linux, aarch64-linux (both glibc ≥ 2.17),
    /// x86_64-windows, x86_64-darwin and aarch64-darwin. The cross tools are installed
    /// when missing; when one cannot be, a note says so and the archives ship what could
    /// be built.
    Dist(HostOnly),
    /// Rewrite the committed modelDescription/*.xml from the variable tables
    Codegen,
    /// The main job: package the FMUs for this machine, then run the paper's experiments
    ///
    /// Packages into target/fmu/ as `dist --host-only` does, runs E1 and E2 with every
    /// strategy and seeds 1–3 (results/report.md, the plots, the README's table), then the
    /// scenario suite (results/suite.md). `cargo xtask dist` builds the archives for
    /// every platform.
    Demo,
    /// Every test: Rust (win64 under Wine, aarch64-linux under qemu), then fmpy and libcosim against the FMUs
    ///
    /// Packages for every platform first (failing when one cannot be built), and creates
    /// the Python venv of the importer tests.
    Test,
    /// Performance side by side; writes results/performance.md
    ///
    /// A controller sample per strategy, the plant, E1 under our master, fmpy and
    /// libcosim, a GA generation, and a sweep on Dask.
    Bench(Bench),
}

/// How `dist` and `bench` package the FMUs.
#[derive(Debug, Args)]
struct HostOnly {
    /// Build for this machine alone (its own glibc, no cross builds), both archive
    /// versions, for quick iterations.
    #[arg(long)]
    host_only: bool,
}

impl HostOnly {
    fn options(&self) -> dist::Options {
        dist::Options { host_only: self.host_only, every_platform: false }
    }
}

/// What `bench` measures.
#[derive(Debug, Args)]
struct Bench {
    #[command(flatten)]
    packaging: HostOnly,
    /// Fewer repetitions (the GA generation still runs once per pool).
    #[arg(long)]
    quick: bool,
    /// Measure only these parts (comma-separated: controller, plant, masters, ga,
    /// sweep) and keep the other sections of the report.
    #[arg(long, value_name = "PARTS")]
    parts: Option<String>,
    /// Further arguments for the bench program, after `--`.
    #[arg(last = true, value_name = "BENCH ARGS")]
    rest: Vec<String>,
}

impl Bench {
    /// The bench program's arguments.
    fn args(&self) -> Vec<String> {
        let mut args = Vec::new();
        if self.quick {
            args.push("--quick".to_owned());
        }
        if let Some(parts) = &self.parts {
            args.extend(["--parts".to_owned(), parts.clone()]);
        }
        args.extend(self.rest.iter().cloned());
        args
    }
}

fn main() -> Result<()> {
    match Cli::parse().task {
        Task::Dist(packaging) => dist::run(packaging.options()).map(|_| ()),
        Task::Codegen => codegen::run(),
        Task::Demo => demo::run(),
        Task::Test => test::run(),
        Task::Bench(bench) => bench::run(bench.packaging.options(), &bench.args()),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    use super::*;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn each_task_takes_the_flags_it_took_before() {
        let parse = |line: &[&str]| Cli::try_parse_from([&["cargo xtask"], line].concat()).map(|c| c.task);
        assert!(matches!(parse(&["dist"]), Ok(Task::Dist(HostOnly { host_only: false }))));
        assert!(matches!(parse(&["dist", "--host-only"]), Ok(Task::Dist(HostOnly { host_only: true }))));
        assert!(matches!(parse(&["test"]), Ok(Task::Test)));
        assert!(matches!(parse(&["demo"]), Ok(Task::Demo)));
        assert!(matches!(parse(&["codegen"]), Ok(Task::Codegen)));
        // Flags that a task does not take are refused, as the hand-written parser did.
        assert!(parse(&["test", "--host-only"]).is_err());
        assert!(parse(&["codegen", "--host-only"]).is_err());
        assert!(parse(&["dist", "--quick"]).is_err());
        assert!(parse(&[]).is_err());
        let Ok(Task::Bench(bench)) =
            parse(&["bench", "--host-only", "--quick", "--parts", "sweep,plant", "--", "--out", "x.md"])
        else {
            panic!("bench's flags are refused");
        };
        assert!(bench.packaging.host_only);
        assert_eq!(bench.args(), ["--quick", "--parts", "sweep,plant", "--out", "x.md"]);
        let Ok(Task::Bench(bench)) = parse(&["bench"]) else { panic!("bench alone is refused") };
        assert!(!bench.packaging.host_only && bench.args().is_empty());
    }
}
