//! The Monte Carlo robustness study (issue 5, item 5): random plant variations with
//! the shipped `ga_eso_mpc` and `pid` defaults on E1 and E2; writes the table.
//!
//! `cargo run --release -p experiments --bin montecarlo -- --samples N --seed S --out results/montecarlo.md`

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Parser;

use experiments::EXPERIMENTS;
use experiments::montecarlo::{Nominal, markdown, run_study, sample, summarize};

#[derive(Parser)]
#[command(about = "Monte Carlo study of the closed loop under plant variations")]
struct Args {
    /// Plant variations to draw; each runs on E1 and E2 with every strategy.
    #[arg(long, default_value_t = 40)]
    samples: usize,
    /// Seed of the variation generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Strategies, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "ga_eso_mpc,pid")]
    strategies: Vec<String>,
    /// Folder with the packaged FMUs.
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Where to write the markdown table.
    #[arg(long, default_value = "results/montecarlo.md")]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.samples == 0 {
        bail!("--samples must be at least 1");
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let started = std::time::Instant::now();
    let variations = sample(args.seed, args.samples);
    let outcomes = run_study(&args.fmu_dir, &variations, &EXPERIMENTS, &args.strategies, threads)?;
    let summaries = summarize(&outcomes);
    let command = format!(
        "cargo run --release -p experiments --bin montecarlo -- --samples {} --seed {} --strategies {} --out {}",
        args.samples,
        args.seed,
        args.strategies.join(","),
        args.out.display()
    );
    let nominal = Nominal::from_fmu(&args.fmu_dir)?;
    let md = markdown(&summaries, &outcomes, &nominal, &command, args.seed);
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.out, &md)?;
    println!("{md}");
    let violations: usize = outcomes.iter().map(|o| o.check.violations()).sum();
    println!(
        "{} runs in {:.1} s on {threads} threads, {violations} violations; wrote {}",
        outcomes.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
