//! Runs the paper's experiments E1 and E2, or the scenario suite, for each strategy and
//! seed through the co-simulation master and writes the results tables and plots.
//!
//! `experiments [--fmu-dir target/fmu] [--out results] [--strategies pid,mpc,eso_mpc] [--seeds 1,2,3]`
//! `experiments --suite [--scenarios crank,ramp] [--readme README.md]`
//! `experiments --strokes [--scenarios stroke_crank,impact_40]` (SPEC §6's whole strokes)
//! `experiments --write-ssp` (rewrite `experiments/*/SystemStructure.ssd` from the scenarios)

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Parser;

use experiments::report::{markdown, plot_convergence, plot_experiment, summarize, tuning_markdown, tuning_results};
use experiments::{EXPERIMENTS, experiments_dir, run_matrix, scenario, suite, write_ssp_files};

#[derive(Parser)]
#[command(about = "Run E1 and E2 (or the scenario suite) × strategies × seeds and write the report")]
struct Args {
    /// Folder with the packaged FMUs.
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Folder for the reports and the plots.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Strategies, comma-separated (default: pid, mpc, eso_mpc, ga_eso_mpc, and with
    /// --suite also pid_frozen).
    #[arg(long, value_delimiter = ',')]
    strategies: Option<Vec<String>>,
    /// Noise seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    seeds: Vec<u32>,
    /// Run the scenario suite instead of E1 and E2: writes suite.md, suite_crank.png
    /// and suite_cold_start.png.
    #[arg(long)]
    suite: bool,
    /// Run SPEC §6's stroke scenarios instead: writes strokes.md and stroke.png.
    #[arg(long, conflicts_with = "suite")]
    strokes: bool,
    /// With --suite or --strokes: the scenarios, comma-separated (default: all of them).
    #[arg(long, value_delimiter = ',')]
    scenarios: Option<Vec<String>>,
    /// With --suite or --strokes: `component.variable=value` for every run (repeatable), e.g. to try
    /// tuned weights before they become defaults.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Rewrite every experiments/<scenario>/SystemStructure.ssd from its scenario and exit.
    #[arg(long)]
    write_ssp: bool,
    /// A markdown file whose `<!-- results:begin -->` … `<!-- results:end -->` block (with
    /// --suite: `<!-- suite:begin -->` … `<!-- suite:end -->`, with --strokes `strokes`) is
    /// replaced by the report.
    #[arg(long)]
    readme: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.write_ssp {
        let changed = write_ssp_files(&experiments_dir())?;
        for path in &changed {
            println!("wrote {}", path.display());
        }
        println!("{} of {} system descriptions changed", changed.len(), scenario::names().count());
        return Ok(());
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if args.seeds.is_empty() {
        bail!("--seeds needs at least one seed");
    }
    if args.strokes {
        run_strokes(&args, threads)
    } else if args.suite {
        run_suite(&args, threads)
    } else {
        run_experiments(&args, threads)
    }
}

fn seeds_text(seeds: &[u32]) -> String {
    seeds.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
}

fn run_experiments(args: &Args, threads: usize) -> Result<()> {
    let strategies =
        args.strategies.clone().unwrap_or_else(|| ["pid", "mpc", "eso_mpc", "ga_eso_mpc"].map(String::from).to_vec());
    let started = std::time::Instant::now();
    let runs = run_matrix(&args.fmu_dir, &strategies, &args.seeds, threads)?;
    let summaries = summarize(&runs);
    let command = format!(
        "cargo run --release -p experiments -- --strategies {} --seeds {}",
        strategies.join(","),
        seeds_text(&args.seeds)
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
        replace_block(readme, "results", &md)?;
    }
    println!("{md}");
    println!("{} runs in {:.1} s on {threads} threads; wrote {}/report.md and the plots", runs.len(), started.elapsed().as_secs_f64(), args.out.display());
    Ok(())
}

/// The scenarios of `--scenarios`, each one of `known`; all of `known` without the flag.
fn chosen_scenarios(args: &Args, known: &[&'static str]) -> Result<Vec<&'static str>> {
    match &args.scenarios {
        Some(list) => list
            .iter()
            .map(|name| {
                known.iter().copied().find(|s| s == name).ok_or_else(|| anyhow::anyhow!("unknown scenario `{name}` (known: {})", known.join(", ")))
            })
            .collect(),
        None => Ok(known.to_vec()),
    }
}

/// The `--set` overrides as (path, value).
fn overrides(args: &Args) -> Result<Vec<(String, String)>> {
    args.set
        .iter()
        .map(|s| {
            s.split_once('=')
                .map(|(p, v)| (p.trim().to_owned(), v.trim().to_owned()))
                .ok_or_else(|| anyhow::anyhow!("--set takes component.variable=value, got `{s}`"))
        })
        .collect()
}

fn run_strokes(args: &Args, threads: usize) -> Result<()> {
    let strategies = args.strategies.clone().unwrap_or_else(|| experiments::strokes::STRATEGIES.map(String::from).to_vec());
    for s in &strategies {
        experiments::contender(s)?;
    }
    let scenarios = chosen_scenarios(args, &scenario::STROKES)?;
    let overrides = overrides(args)?;
    let started = std::time::Instant::now();
    let runs = suite::run_suite(&args.fmu_dir, &scenarios, &strategies, &args.seeds, &overrides, threads)?;
    let elapsed = started.elapsed().as_secs_f64();
    let mut command = String::from("cargo run --release -p experiments -- --strokes");
    if args.scenarios.is_some() {
        command.push_str(&format!(" --scenarios {}", scenarios.join(",")));
    }
    if args.strategies.is_some() {
        command.push_str(&format!(" --strategies {}", strategies.join(",")));
    }
    for s in &args.set {
        command.push_str(&format!(" --set {s}"));
    }
    command.push_str(&format!(" --seeds {}", seeds_text(&args.seeds)));
    use experiments::strokes;
    let mut md = strokes::markdown(&strokes::summarize(&runs), &command);
    md.push('\n');
    md.push_str(&strokes::targets_markdown(&strokes::targets(&runs)));
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("strokes.md"), format!("# Whole press strokes (SPEC §6)\n\n{md}"))?;
    let plotted = "stroke_crank";
    if scenarios.contains(&plotted) {
        let path = args.out.join("stroke.png");
        if let cosim::plot::PlotOutcome::WithoutText(why) = strokes::plot_stroke(&runs, plotted, "ga_eso_mpc", args.seeds[0], &path)? {
            eprintln!("warning: {why}");
        }
    }
    if let Some(readme) = &args.readme {
        replace_block(readme, "strokes", &md)?;
    }
    println!("{md}");
    println!("{} runs in {elapsed:.1} s on {threads} threads; wrote {}/strokes.md and stroke.png", runs.len(), args.out.display());
    Ok(())
}

fn run_suite(args: &Args, threads: usize) -> Result<()> {
    let strategies = args.strategies.clone().unwrap_or_else(|| experiments::CONTENDERS.iter().map(|c| c.name.to_owned()).collect());
    for s in &strategies {
        experiments::contender(s)?;
    }
    let scenarios = chosen_scenarios(args, &scenario::SUITE)?;
    let overrides: Vec<(String, String)> = args
        .set
        .iter()
        .map(|s| {
            s.split_once('=')
                .map(|(p, v)| (p.trim().to_owned(), v.trim().to_owned()))
                .ok_or_else(|| anyhow::anyhow!("--set takes component.variable=value, got `{s}`"))
        })
        .collect::<Result<_>>()?;
    let started = std::time::Instant::now();
    let runs = suite::run_suite(&args.fmu_dir, &scenarios, &strategies, &args.seeds, &overrides, threads)?;
    let elapsed = started.elapsed().as_secs_f64();
    let mut command = String::from("cargo run --release -p experiments -- --suite");
    if args.scenarios.is_some() {
        command.push_str(&format!(" --scenarios {}", scenarios.join(",")));
    }
    if args.strategies.is_some() {
        command.push_str(&format!(" --strategies {}", strategies.join(",")));
    }
    for s in &args.set {
        command.push_str(&format!(" --set {s}"));
    }
    command.push_str(&format!(" --seeds {}", seeds_text(&args.seeds)));
    let mut md = suite::markdown(&suite::summarize(&runs), &command);
    let rows = suite::targets(&runs);
    if !rows.is_empty() {
        md.push('\n');
        md.push_str(&suite::targets_markdown(&rows));
    }
    std::fs::create_dir_all(&args.out)?;
    let mut report = String::from("# Scenario suite\n\n");
    report.push_str(&md);
    std::fs::write(args.out.join("suite.md"), &report)?;
    for name in ["crank", "cold_start"] {
        if scenarios.contains(&name) {
            let path = args.out.join(format!("suite_{name}.png"));
            if let cosim::plot::PlotOutcome::WithoutText(why) = suite::plot_scenario(&runs, name, args.seeds[0], &path)? {
                eprintln!("warning: {why}");
            }
        }
    }
    if let Some(readme) = &args.readme {
        replace_block(readme, "suite", &md)?;
    }
    println!("{md}");
    println!("{} runs in {elapsed:.1} s on {threads} threads; wrote {}/suite.md and the plots", runs.len(), args.out.display());
    Ok(())
}

/// Replace the text between the `<!-- {marker}:begin -->` and `<!-- {marker}:end -->`
/// lines of `path` with `body`.
fn replace_block(path: &std::path::Path, marker: &str, body: &str) -> Result<()> {
    let begin = format!("<!-- {marker}:begin -->");
    let end = format!("<!-- {marker}:end -->");
    let text = std::fs::read_to_string(path)?;
    let (Some(b), Some(e)) = (text.find(&begin), text.find(&end)) else {
        bail!("{} has no {begin} … {end} block", path.display());
    };
    let updated = format!("{}{begin}\n{body}\n{}", &text[..b], &text[e..]);
    std::fs::write(path, updated)?;
    Ok(())
}
