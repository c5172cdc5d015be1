//! Runs the paper's experiments E1 and E2 for each strategy and seed through the
//! co-simulation master and writes the results table and plots.
//!
//! `experiments [--fmu-dir target/fmu] [--out results] [--strategies pid,mpc,eso_mpc] [--seeds 1,2,3]`

use std::path::PathBuf;

use anyhow::Result;
use clap::Parser;

use experiments::report::{markdown, plot_convergence, plot_experiment, summarize, tuning_markdown, tuning_results};
use experiments::{EXPERIMENTS, run_matrix};

#[derive(Parser)]
#[command(about = "Run E1 and E2 × strategies × seeds and write the report")]
struct Args {
    /// Folder with the packaged FMUs.
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Folder for report.md and the plots.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Strategies, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pid,mpc,eso_mpc,ga_eso_mpc")]
    strategies: Vec<String>,
    /// Noise seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    seeds: Vec<u32>,
    /// A markdown file whose `<!-- results:begin -->` … `<!-- results:end -->` block is
    /// replaced by the report (the README).
    #[arg(long)]
    readme: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let started = std::time::Instant::now();
    let runs = run_matrix(&args.fmu_dir, &args.strategies, &args.seeds, threads)?;
    let summaries = summarize(&runs);
    let command = format!(
        "cargo run --release -p experiments -- --strategies {} --seeds {}",
        args.strategies.join(","),
        args.seeds.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
    );
    let tuning = tuning_results();
    let mut md = markdown(&summaries, &command);
    if !tuning.is_empty() {
        md.push_str(&tuning_markdown(&tuning));
    }
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("report.md"), &md)?;
    for e in EXPERIMENTS {
        let path = args.out.join(format!("{}.png", e.id));
        if let cosim::plot::PlotOutcome::WithoutText(why) = plot_experiment(&runs, &e, args.seeds[0], &path)? {
            eprintln!("warning: {why}");
        }
    }
    if !tuning.is_empty() {
        plot_convergence(&tuning, &args.out.join("ga_convergence.png"))?;
    }
    if let Some(readme) = &args.readme {
        replace_block(readme, &md)?;
    }
    println!("{md}");
    println!("{} runs in {:.1} s on {threads} threads; wrote {}/report.md and the plots", runs.len(), started.elapsed().as_secs_f64(), args.out.display());
    Ok(())
}

/// Replace the text between the results markers of `path` with `body`.
fn replace_block(path: &std::path::Path, body: &str) -> Result<()> {
    const BEGIN: &str = "<!-- results:begin -->";
    const END: &str = "<!-- results:end -->";
    let text = std::fs::read_to_string(path)?;
    let (Some(b), Some(e)) = (text.find(BEGIN), text.find(END)) else {
        anyhow::bail!("{} has no {BEGIN} … {END} block", path.display());
    };
    let updated = format!("{}{BEGIN}\n{body}\n{}", &text[..b], &text[e..]);
    std::fs::write(path, updated)?;
    Ok(())
}
