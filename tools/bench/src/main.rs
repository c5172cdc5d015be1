//! `cargo xtask bench`: the controller sample, the plant, one closed-loop E1 run under
//! three masters and one GA generation, measured side by side in one run; prints a
//! markdown report of medians and ratios and writes it to `results/performance.md`.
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
mod table;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};

use stats::Repeat;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Part {
    Controller,
    Plant,
    Masters,
    Ga,
}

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
    /// The report file, written besides printing it.
    #[arg(long, default_value = "results/performance.md")]
    out: PathBuf,
    /// The parts to run.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "controller,plant,masters,ga")]
    parts: Vec<Part>,
}

/// Repetitions per part: (controller, plant, masters, GA).
fn repeats(quick: bool) -> [Repeat; 4] {
    if quick {
        [Repeat::new(1, 5, 3), Repeat::new(3, 21, 1), Repeat::new(1, 3, 8), Repeat::new(1, 1, 0)]
    } else {
        [Repeat::new(3, 21, 20), Repeat::new(5, 101, 3), Repeat::new(3, 15, 40), Repeat::new(1, 5, 100)]
    }
}

fn main() -> Result<()> {
    let args = Args::parse();
    let [r_controller, r_plant, r_masters, r_ga] = repeats(args.quick);
    let machine = report::Machine::detect();
    let mut r = report::Report::new(machine.clone(), args.quick);
    let fmu_dir = &args.fmu_dir;
    for part in &args.parts {
        match part {
            Part::Controller => {
                eprintln!("bench: controller samples (E1 replay per strategy) ...");
                r.controller = Some((controller::measure(r_controller)?, controller::clock_overhead_us()));
            }
            Part::Plant => {
                eprintln!("bench: plant FMU, 3 s at 1 ms ...");
                r.plant = Some(plant::measure(fmu_dir, r_plant)?);
            }
            Part::Masters => {
                eprintln!("bench: E1 under ours, fmpy and libcosim ...");
                r.masters = Some(masters::measure(fmu_dir, args.python.as_deref(), r_masters)?);
            }
            Part::Ga => {
                eprintln!("bench: one GA generation on 1, 2{} threads ...", if machine.available > 2 { " and all" } else { "" });
                r.ga = Some(ga::measure(fmu_dir, machine.available, r_ga)?);
            }
        }
    }
    let text = r.render();
    print!("{text}");
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.out, &text).with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!("bench: wrote {}", args.out.display());
    Ok(())
}
