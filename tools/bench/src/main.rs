//! `cargo xtask bench`: the controller sample (on E1, and through whole strokes in stroke
//! mode), the plant (E1 and two whole strokes), one closed-loop E1 run under
//! three masters, one GA generation and a sweep on Dask, measured side by side in one
//! run; prints a markdown report of medians and ratios and writes it to
//! `results/performance.md`. `--parts` measures some parts and keeps the others' sections.
//!
//! Run it through `cargo xtask bench [--quick]`, which packages the FMUs first and
//! passes the venv interpreter for the fmpy and libcosim rows. Directly:
//! `cargo run --release -p bench -- --fmu-dir target/fmu --python .venv/bin/python`.

mod alloc;
mod controller;
mod ga;
mod masters;
mod plant;
mod report;
mod stats;
mod stroke;
mod sweep;
mod table;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;

use report::Section;
use stats::Repeat;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

#[derive(Parser)]
#[command(about = "Controller, plant, masters and GA performance, side by side, as a markdown report")]
struct Args {
    /// Fewer repetitions (the GA generation still runs once per pool).
    #[arg(long)]
    quick: bool,
    /// Where the packaged FMUs are.
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// A Python with fmpy and libcosimpy (the test venv); without it the fmpy and
    /// libcosim rows say that they were not measured.
    #[arg(long)]
    python: Option<PathBuf>,
    /// The batch evaluator for the sweep part (default: the release build next to this bench).
    #[arg(long)]
    batch: Option<PathBuf>,
    /// The report file, written besides printing it.
    #[arg(long, default_value = "results/performance.md")]
    out: PathBuf,
    /// The parts to run.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "controller,plant,masters,ga,sweep")]
    parts: Vec<Section>,
}

/// Repetitions per part: (controller, plant, masters, GA, sweep).
fn repeats(quick: bool) -> [Repeat; 5] {
    if quick {
        [Repeat::new(1, 5, 3), Repeat::new(3, 21, 1), Repeat::new(1, 3, 8), Repeat::new(1, 1, 0), Repeat::new(1, 1, 0)]
    } else {
        [Repeat::new(3, 21, 20), Repeat::new(5, 101, 3), Repeat::new(3, 15, 40), Repeat::new(1, 5, 100), Repeat::new(3, 5, 150)]
    }
}

/// Runs of the sweep part's design: enough that a chunk of the sweep (100 runs) is
/// long against the start of its evaluator process, as in a real sweep.
fn sweep_runs(quick: bool) -> usize {
    if quick { 200 } else { 800 }
}

fn main() -> Result<()> {
    let args = Args::parse();
    let [r_controller, r_plant, r_masters, r_ga, r_sweep] = repeats(args.quick);
    let machine = report::Machine::detect();
    let fmu_dir = &args.fmu_dir;
    let mut measured = Vec::new();
    for part in &args.parts {
        let stamp = report::stamp(args.quick, &machine);
        let text = match part {
            Section::Controller => {
                eprintln!("bench: controller samples (E1 replay per strategy) ...");
                let rows = controller::measure(r_controller)?;
                eprintln!("bench: controller samples through whole strokes (stroke mode replays) ...");
                let strokes = stroke::measure(r_controller)?;
                report::controller_section(&rows, controller::clock_overhead_us(), &strokes)
            }
            Section::Plant => {
                eprintln!("bench: plant FMU, E1 and two whole strokes at 1 ms ...");
                report::plant_section(&plant::measure(fmu_dir, r_plant)?)
            }
            Section::Masters => {
                eprintln!("bench: E1 under ours, fmpy and libcosim ...");
                report::masters_section(&masters::measure(fmu_dir, args.python.as_deref(), r_masters)?)
            }
            Section::Ga => {
                eprintln!("bench: one GA generation on 1, 2{} threads ...", if machine.available > 2 { " and all" } else { "" });
                report::ga_section(&ga::measure(fmu_dir, machine.available, r_ga)?)
            }
            Section::Sweep => {
                let runs = sweep_runs(args.quick);
                eprintln!("bench: {runs} E1 runs in process and through the sweep on 1 and 2 workers ...");
                let batch = args.batch.clone().unwrap_or_else(|| std::env::current_exe().map(|e| e.with_file_name("batch")).unwrap_or_default());
                let dir = tempfile::Builder::new().prefix("bench-sweep-").tempdir()?;
                let package = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../sweep");
                let setup = args.python.as_deref().map(|python| sweep::Sweep { python, batch: &batch, fmu_dir, package, dir: dir.path() });
                report::sweep_section(&sweep::measure(fmu_dir, setup.as_ref(), runs, r_sweep)?)
            }
        };
        measured.push((*part, report::stamped(&text, &stamp)));
    }
    // The parts not run now keep their sections of the report being replaced.
    let earlier = std::fs::read_to_string(&args.out).unwrap_or_default();
    let text = report::document(&machine, &measured, &earlier);
    print!("{text}");
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.out, &text).with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!("bench: wrote {}", args.out.display());
    Ok(())
}
