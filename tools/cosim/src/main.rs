//! `cosim`: run SSP systems of FMI 2.0 Co-Simulation FMUs with a fixed step.
//!
//! ```text
//! cosim run experiments/E1/SystemStructure.ssd --fmu-dir target/fmu \
//!     --set controller.strategy=pid --output e1.csv \
//!     --plot e1.png --columns plant.pressure,plant.pump_speed
//! cosim pack experiments/E1/SystemStructure.ssd --fmu target/fmu/DieCushionPlant.fmu \
//!     --fmu target/fmu/DieCushionController.fmu --output E1.ssp
//! cosim info target/fmu/DieCushionPlant.fmu
//! ```

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use cosim::result::PlotOutcome;
use cosim::{Fmu, InstanceOptions, LoadOptions, RunOptions, Status, System};

#[derive(Parser, Debug)]
#[command(name = "cosim", version, about = "Fixed-step FMI 2.0 co-simulation of SSP systems")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a system (.ssp archive, .ssd file, or folder with SystemStructure.ssd).
    Run {
        /// The system to run.
        system: PathBuf,
        /// Communication step in s (default: the SSD's annotation).
        #[arg(long)]
        step: Option<f64>,
        /// Stop time in s (default: the SSD's DefaultExperiment).
        #[arg(long)]
        stop: Option<f64>,
        /// Write the result as CSV (fmpy's layout).
        #[arg(long, short)]
        output: Option<PathBuf>,
        /// Write a PNG plot of --columns.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Columns to plot, comma-separated `component.variable`.
        #[arg(long, value_delimiter = ',')]
        columns: Vec<String>,
        /// Columns to record (default: every output of every component).
        #[arg(long, value_delimiter = ',')]
        record: Vec<String>,
        /// Override a start value: `component.variable=value` (numbers, true/false,
        /// or enumeration item names). Repeatable.
        #[arg(long = "set", value_name = "COMP.VAR=VALUE")]
        sets: Vec<String>,
        /// Folder to look in, by file name, for FMUs the SSD's sources do not reach.
        /// Repeatable.
        #[arg(long = "fmu-dir")]
        fmu_dirs: Vec<PathBuf>,
        /// Switch on the FMUs' debug logging and print every message as it arrives.
        #[arg(long)]
        log: bool,
    },
    /// Pack an .ssd and its FMUs into one .ssp archive.
    Pack {
        /// The system description.
        ssd: PathBuf,
        /// An FMU to put under resources/ (repeatable).
        #[arg(long = "fmu", required = true)]
        fmus: Vec<PathBuf>,
        /// The archive to write.
        #[arg(long, short)]
        output: PathBuf,
    },
    /// Show an FMU's identity and variables.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run { system, step, stop, output, plot, columns, record, sets, fmu_dirs, log } => {
            let options =
                LoadOptions { fmu_dirs, instance: InstanceOptions { logging_on: log, echo_log: log, visible: false } };
            let mut sim = System::from_ssp_with(&system, &options)?;
            for set in &sets {
                let (path, value) =
                    set.split_once('=').with_context(|| format!("--set {set}: expected COMP.VAR=VALUE"))?;
                sim.set_parameter(path.trim(), value.trim()).with_context(|| format!("--set {set}"))?;
            }
            let mut record_list = record.clone();
            for c in &columns {
                if !record_list.contains(c) {
                    record_list.push(c.clone());
                }
            }
            let run_options = RunOptions {
                stop_time: stop,
                step_size: step,
                record: if record.is_empty() { None } else { Some(record_list) },
            };
            let started = Instant::now();
            let result = sim.run(&run_options);
            let wall = started.elapsed().as_secs_f64();
            print_problems(&sim);
            let result = result?;

            let d = sim.description();
            let time = result.time();
            let (t0, t1) = (time[0], time[time.len() - 1]);
            println!(
                "system {} ({} components, {} connections): {}",
                d.name,
                d.components.len(),
                d.connections.len(),
                d.components.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
            );
            println!(
                "ran {t0} -> {t1} s in {} steps of {} s: {wall:.2} s wall time ({:.1}x real time)",
                time.len() - 1,
                if time.len() > 1 { time[1] - time[0] } else { 0.0 },
                (t1 - t0) / wall.max(1e-9)
            );
            let shown: Vec<&str> = if columns.is_empty() {
                result.names().into_iter().skip(1).take(4).collect()
            } else {
                columns.iter().map(String::as_str).collect()
            };
            let last = result.rows.last().expect("a run records at least its start");
            for name in &shown {
                if let Some(i) = result.index(name) {
                    let unit = result.columns[i].unit.as_deref().map(|u| format!(" {u}")).unwrap_or_default();
                    println!("  {name} = {}{unit} at t = {t1} s", last[i]);
                }
            }
            if let Some(path) = output {
                result.write_csv(&path)?;
                println!("wrote {} ({} rows x {} columns)", path.display(), result.rows.len(), result.columns.len());
            }
            if let Some(path) = plot {
                if shown.is_empty() {
                    bail!("nothing to plot: pass --columns");
                }
                match result.plot_png(&path, &shown)? {
                    PlotOutcome::WithText => {}
                    PlotOutcome::WithoutText(why) => eprintln!("warning: {why}"),
                }
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        Command::Pack { ssd, fmus, output } => {
            cosim::pack_ssp(&ssd, &fmus, &output)?;
            println!("wrote {} ({} FMUs)", output.display(), fmus.len());
            Ok(())
        }
        Command::Info { fmu } => {
            let fmu = Fmu::load(&fmu)?;
            let md = fmu.model();
            println!("{} (modelIdentifier {}, guid {})", md.model_name, md.co_simulation.model_identifier, md.guid);
            if let Some(d) = &md.description {
                println!("{d}");
            }
            if let Some(e) = &md.default_experiment {
                println!(
                    "default experiment: start {:?}, stop {:?}, step {:?}",
                    e.start_time, e.stop_time, e.step_size
                );
            }
            for v in &md.variables {
                let start = v.start.as_ref().map(|s| format!(" = {s}")).unwrap_or_default();
                let unit = v.unit.as_deref().map(|u| format!(" [{u}]")).unwrap_or_default();
                println!("  {:<28} {:<10} {:<11} {:?}{start}{unit}", v.name, v.causality, v.variability, v.kind);
            }
            Ok(())
        }
    }
}

/// Print the warnings and errors the FMUs logged (unless they were echoed already).
fn print_problems(sim: &System) {
    let problems: Vec<_> = sim.log().into_iter().filter(|m| m.status >= Status::Warning).collect();
    if problems.is_empty() {
        return;
    }
    eprintln!("{} warning/error message(s) from the FMUs; the last ones:", problems.len());
    for m in problems.iter().rev().take(5).rev() {
        eprintln!("  {m}");
    }
}
