//! The report: the machine, then one table per part.

use std::fmt::Write;
use std::path::Path;
use std::process::Command;

use crate::table::{Table, num, ratio};
use crate::{controller, ga, masters, plant, stroke, sweep};

/// What the numbers were measured on.
#[derive(Clone, Debug)]
pub struct Machine {
    pub cpu: String,
    /// Logical CPUs of the machine.
    pub logical: usize,
    /// CPUs this process may use (the "all cores" of the GA).
    pub available: usize,
}

/// The 1-minute load average now: other work competing for the cores.
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok().and_then(|t| t.split_whitespace().next()?.parse().ok())
}

/// The CPU model and the number of logical CPUs in a /proc/cpuinfo text.
pub fn parse_cpuinfo(text: &str) -> (Option<String>, usize) {
    let field = |line: &str, key: &str| {
        let (k, v) = line.split_once(':')?;
        (k.trim() == key).then(|| v.trim().to_string())
    };
    let model = text.lines().find_map(|l| field(l, "model name"));
    let count = text.lines().filter(|l| field(l, "processor").is_some()).count();
    (model, count)
}

impl Machine {
    pub fn detect() -> Machine {
        let available = std::thread::available_parallelism().map_or(1, |n| n.get());
        let (model, count) = std::fs::read_to_string("/proc/cpuinfo").map(|t| parse_cpuinfo(&t)).unwrap_or((None, 0));
        Machine {
            cpu: model.unwrap_or_else(|| format!("unknown {} CPU", std::env::consts::ARCH)),
            logical: if count > 0 { count } else { available },
            available,
        }
    }
}

/// The short commit and whether tracked files differ from it; `None` outside git.
pub fn revision() -> Option<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let git = |args: &[&str]| {
        let out = Command::new("git").arg("-C").arg(&root).args(args).output().ok()?;
        out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "--short", "HEAD"])?;
    // The report this run rewrites does not count as a change to what was measured.
    let dirty = git(&["status", "--porcelain", "--untracked-files=no", "--", ".", ":!results/performance.md"])
        .is_some_and(|s| !s.is_empty());
    Some(if dirty { format!("{commit} with uncommitted changes") } else { commit })
}

/// A part of the bench, and its section of the report, headed `## {heading}: …`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Section {
    Controller,
    Plant,
    Masters,
    Ga,
    Sweep,
}

impl Section {
    /// Every section, in the order of the report.
    pub const ALL: [Section; 5] = [Section::Controller, Section::Plant, Section::Masters, Section::Ga, Section::Sweep];

    /// The words before the colon of the section's heading, which find it in an earlier report.
    fn heading(self) -> &'static str {
        match self {
            Section::Controller => "Controller",
            Section::Plant => "Plant",
            Section::Masters => "Closed loop",
            Section::Ga => "GA",
            Section::Sweep => "Sweep",
        }
    }

    /// The section's text in `report`, from its heading to the next one.
    fn find_in(self, report: &str) -> Option<String> {
        let mut sections = report.split("\n## ").skip(1);
        let body = sections.find(|s| s.strip_prefix(self.heading()).is_some_and(|rest| rest.starts_with(':')))?;
        Some(format!("\n## {}\n", body.trim_end()))
    }
}

/// When and under what load a part starts being measured, written under its section's
/// heading, so a report whose parts were measured at different times says so part by part.
pub fn stamp(quick: bool, machine: &Machine) -> String {
    let load = load_average();
    let revision = revision().map_or(String::new(), |r| format!(" at revision {r}"));
    let quick = if quick { " --quick" } else { "" };
    let load = load.map_or(String::new(), |l| format!("; 1-minute load average {l:.2} at its start"));
    format!(
        "*Measured by `cargo xtask bench{quick}` on {}{revision}, on {} ({} CPUs available){load}.*\n\n",
        tuner::today(),
        machine.cpu,
        machine.available
    )
}

/// Put the stamp under the heading of a section's text.
pub fn stamped(text: &str, stamp: &str) -> String {
    match text.trim_start_matches('\n').split_once("\n\n") {
        Some((heading, rest)) => format!("\n{heading}\n\n{stamp}{rest}"),
        None => format!("{text}\n{stamp}"),
    }
}

/// The whole report: the machine, then every section measured now, and the sections of
/// `earlier` (the report this one replaces) that were not measured now, each with its stamp.
pub fn document(machine: &Machine, measured: &[(Section, String)], earlier: &str) -> String {
    let mut s = String::from("# Performance\n\n");
    let _ = writeln!(
        s,
        "**Machine of this run:** {}, {} logical CPUs ({} available to the bench), {} {}; release build.\n",
        machine.cpu,
        machine.logical,
        machine.available,
        std::env::consts::OS,
        std::env::consts::ARCH
    );
    s.push_str(
        "Each section says when and on what it was measured: `cargo xtask bench --parts …` re-measures some parts and \
         keeps the others. Every number is a median over the repetitions counted in column n. The \
         contenders of a table take turns within each repetition, in an order rotated from one repetition \
         to the next, so they are measured side by side.\n",
    );
    for section in Section::ALL {
        match measured.iter().find(|(m, _)| *m == section) {
            Some((_, text)) => s.push_str(text),
            None => s.extend(section.find_in(earlier)),
        }
    }
    s
}

pub fn controller_section(rows: &[controller::Row], clock_us: f64, strokes: &[stroke::Row]) -> String {
    let samples = rows.first().map_or(0, |r| r.samples);
    let mut s = format!(
        "\n## Controller: one sample per strategy\n\n\
         E1 replay: for each strategy, the measurements of its own closed loop against the plant's physics \
         (in process, E1: slide at 20 mm/s, 10 → 100 bar at 1 s, noise seed 1) are recorded once, then \
         replayed into a fresh controller, timing each of the {samples} `Controller::sample` calls \
         (1 ms sample period). Median, 99th percentile and maximum are taken within one replay, then the \
         median over the replays; the worst sample is the largest over the samples of each sample's \
         fastest time in any replay (so an interruption by the operating system does not count, a hard \
         problem does). The extra row replays eso_mpc's run with `qp_solver = clarabel`, the \
         interior-point solver alone. Parameters as the FMU ships them; allocations counted by the \
         bench's global allocator. Reading the clock adds about {} µs to every time.\n\n",
        num(clock_us)
    );
    let mut t = Table::new(&[
        "strategy",
        "median µs",
        "p99 µs",
        "max µs",
        "worst sample µs",
        "max / period",
        "median / eso_mpc",
        "allocations per sample",
        "most in one sample",
        "n",
    ]);
    let eso_mpc = rows.iter().find(|r| r.strategy == "eso_mpc").map_or(f64::NAN, |r| r.median_us);
    for r in rows {
        t.row(vec![
            r.strategy.to_string(),
            num(r.median_us),
            num(r.p99_us),
            num(r.max_us),
            num(r.worst_sample_us),
            format!("{} %", num(r.max_us / 1e3 * 100.0)),
            ratio(r.median_us / eso_mpc),
            num(r.allocations_mean),
            num(r.allocations_max),
            r.repetitions.to_string(),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(&stroke_table(strokes, eso_mpc));
    s
}

/// The controller through whole strokes, under the E1 table of the same section.
fn stroke_table(rows: &[stroke::Row], eso_mpc_us: f64) -> String {
    let mut s = format!(
        "\nThrough whole strokes (SPEC §6): the controller's FMI model in stroke mode (ga_eso_mpc, shipped \
         defaults, `stroke_mode` = 1, `use_slide_position` = true), linked in process; each stroke recorded \
         once as a closed loop with the plant's model, then its controller inputs replayed into a fresh \
         instance, timing each `do_step` of one 1 ms sample (the sequencer, the phase's command law and \
         the FMI model's bookkeeping; the inputs are set outside the timed part). Crank: 3 strokes/min from \
         120°, 20 mm gap above standby (10 mm), 9 s. Servo: `slide_profile = servo_stroke` at its \
         defaults, the cushion at 10 mm, two strokes. Outside the draw the sequencer runs a position loop, \
         far cheaper than the ESO-MPC of the draw, so the draw's samples also get a median of their own, \
         compared with eso_mpc's `Controller::sample` on E1 above. Target: median at most {} µs with no \
         allocation (judged on the draw's median, the harder one). The max of a replay is where the \
         operating system preempted it (a time slice on a loaded machine); the worst sample is not.\n\n",
        num(stroke::TARGET_US)
    );
    let mut t = Table::new(&[
        "stroke",
        "samples (standby/pre-acc/draw/lock/return)",
        "median µs",
        "draw median µs",
        "p99 µs",
        "max µs",
        "worst sample µs",
        "allocations per sample",
        "most in one sample",
        "draw median / E1 eso_mpc",
        "target",
        "n",
    ]);
    for r in rows {
        let met = r.median_us.max(r.draw_median_us) <= stroke::TARGET_US && r.allocations_max == 0.0;
        let [a, b, c, d, e] = r.phases;
        t.row(vec![
            r.stroke.to_string(),
            format!("{} ({a}/{b}/{c}/{d}/{e})", r.samples),
            num(r.median_us),
            num(r.draw_median_us),
            num(r.p99_us),
            num(r.max_us),
            num(r.worst_sample_us),
            num(r.allocations_mean),
            num(r.allocations_max),
            ratio(r.draw_median_us / eso_mpc_us),
            if met { "met".into() } else { "missed".into() },
            r.repetitions.to_string(),
        ]);
    }
    s.push_str(&t.render());
    s
}

pub fn plant_section(rows: &[plant::Row]) -> String {
    let mut s = format!(
        "\n## Plant: E1 and two whole strokes at a 1 ms communication step, ripple on\n\n\
         The packaged DieCushionPlant.fmu alone, through fmi2DoStep and fmi2GetReal each step, the three \
         cases side by side. E1 (the row earlier reports gave alone): slide at 20 mm/s, command held at \
         649.714 rpm, the two sensor outputs read. The strokes also read the contact force and the true \
         pressure and set the command each step from it, a pressure limiter max(0, 40 rpm/bar · (p − 100 bar)) \
         (from the noisy sensor it would kick the current loop into its voltage limit every step: the command \
         law's cost, not the plant's); each run is checked to make and lose contact. Crank: its defaults (3 strokes/min, r = 0.15 m, \
         from 130°), the slide 20 mm above a cushion at rest at 20 mm, down to BDC and up to TDC. Servo: \
         `slide_profile = servo_stroke` at its defaults (12 strokes/min, contact at the 30 mm/s draw speed), \
         the cushion at 10 mm, one period. Target: at least {}× real time through a stroke.\n\n",
        num(plant::TARGET)
    );
    let e1 = rows.iter().find(|r| r.case == plant::Case::E1).map_or(f64::NAN, |r| r.real_time_factor());
    let mut t = Table::new(&["case", "simulated s", "wall ms per run", "simulated s per wall s", "ratio to E1", "target", "n"]);
    for r in rows {
        let factor = r.real_time_factor();
        t.row(vec![
            r.case.label().into(),
            num(r.case.stop()),
            num(r.wall_s * 1e3),
            ratio(factor),
            ratio(factor / e1),
            if factor >= plant::TARGET { "met".into() } else { "missed".into() },
            r.repetitions.to_string(),
        ]);
    }
    s.push_str(&t.render());
    s
}

pub fn masters_section(rows: &[masters::Row]) -> String {
    let mut s = format!(
        "\n## Closed loop: E1 under three masters\n\n\
         One E1 run ({} s, {} steps of 1 ms, strategy ga_eso_mpc as the SSD sets it) of the same two \
         packaged FMUs, from one packed E1 .ssp: wall time from the archive to a finished run with \
         results in memory and the FMUs freed. Ours and libcosim record the experiments' 10 signals \
         each step, fmpy.ssp its connectors; fmpy.ssp gets the SSD's parameter values as its \
         parameter_set (it does not apply ssd:ParameterBindings). Every run is checked to take all \
         steps and end in E1's band around 100 bar.\n\n",
        masters::STOP,
        masters::STEPS
    );
    let ours = rows.iter().find(|r| r.master == masters::Master::Ours).map_or(f64::NAN, |r| r.median_s());
    let mut t = Table::new(&["master", "wall s", "ratio to ours", "n"]);
    let mut notes = String::new();
    for r in rows {
        match &r.outcome {
            Ok(walls) => t.row(vec![r.label.clone(), num(r.median_s()), ratio(r.median_s() / ours), walls.len().to_string()]),
            Err(why) => {
                t.row(vec![r.label.clone(), "–".into(), "–".into(), "0".into()]);
                let _ = writeln!(notes, "- {}: {why}", r.label);
            }
        }
    }
    s.push_str(&t.render());
    if !notes.is_empty() {
        s.push('\n');
        s.push_str(&notes);
    }
    s
}

pub fn ga_section(rows: &[ga::Row]) -> String {
    let candidates = rows.first().map_or(0, |r| r.candidates);
    let mut s = format!(
        "\n## GA: one generation\n\n\
         {candidates} candidates (generation 0 of the ga_eso_mpc preset, GA seed 1), each scored by E1 + E2 \
         with noise seed 1, through the tuner's Evaluator on the packaged FMUs; the pool's systems are \
         loaded inside the timed call, as in every generation of a tuning run. The speed-up needs idle \
         cores: other work on the machine (see the load average in the line above) takes it away.\n\n"
    );
    let one = rows.iter().find(|r| r.threads == 1).map_or(f64::NAN, |r| r.median_s());
    let mut t = Table::new(&["threads", "wall s", "s per candidate", "speed-up over 1 thread", "efficiency", "n"]);
    for r in rows {
        let speedup = one / r.median_s();
        t.row(vec![
            if r.all_cores { format!("{} (all cores)", r.threads) } else { r.threads.to_string() },
            num(r.median_s()),
            num(r.median_s() / r.candidates as f64),
            ratio(speedup),
            format!("{} %", num(100.0 * speedup / r.threads as f64)),
            r.walls.len().to_string(),
        ]);
    }
    s.push_str(&t.render());
    s
}

pub fn sweep_section(rows: &[sweep::Row]) -> String {
    let runs = rows.first().map_or(0, |r| r.runs);
    let mut s = format!(
        "\n## Sweep: the same runs in process and on Dask\n\n\
         {runs} E1 runs ({}, noise seed 1, a grid over the plant's bulk modulus and the weight Q), run by \
         `eval::Runner` in the bench's process on one thread, and by `python -m sweep run --design-file` \
         on a LocalCluster of 1 and of 2 single-threaded worker processes, in chunks of at most 100 runs, each \
         chunk one process of the batch evaluator. The sweep's time is its compute window, from the first \
         chunk submitted to the last chunk's rows written as Parquet (every chunk's evaluator start and system \
         load, Dask's scheduling, JSON and Parquet included); the last column is the whole command, with \
         Python's and the cluster's start, the design's checks and the final assembly, which a sweep pays once. \
         The in-process time includes loading the system. Targets: at least 1.7× from 1 to 2 workers, at most \
         15 % more time per run on 1 worker than in process (`cargo xtask bench --parts sweep` runs this part \
         alone). The speed-up needs both cores idle but for the sweep.\n\n",
        sweep::STRATEGY
    );
    let base = rows.iter().find(|r| r.contender == sweep::Contender::InProcess).map_or(f64::NAN, |r| r.median_s());
    let one = rows.iter().find(|r| r.contender == sweep::Contender::Workers(1)).map_or(f64::NAN, |r| r.median_s());
    let mut t = Table::new(&[
        "contender",
        "wall s",
        "runs per s",
        "ms per run",
        "per run against in process",
        "speed-up over 1 worker",
        "whole command s",
        "n",
    ]);
    let mut notes = String::new();
    for r in rows {
        match &r.outcome {
            Ok((walls, _)) => {
                let w = r.median_s();
                let speedup = match r.contender {
                    sweep::Contender::InProcess => "–".to_owned(),
                    sweep::Contender::Workers(_) => ratio(one / w),
                };
                t.row(vec![
                    r.contender.label(),
                    num(w),
                    num(r.runs as f64 / w),
                    num(w / r.runs as f64 * 1e3),
                    format!("{:+.1} %", 100.0 * (w / base - 1.0)),
                    speedup,
                    num(r.median_total_s()),
                    walls.len().to_string(),
                ]);
            }
            Err(why) => {
                t.row(vec![r.contender.label(), "–".into(), "–".into(), "–".into(), "–".into(), "–".into(), "–".into(), "0".into()]);
                let _ = writeln!(notes, "- {}: {why}", r.contender.label());
            }
        }
    }
    s.push_str(&t.render());
    if !notes.is_empty() {
        s.push('\n');
        s.push_str(&notes);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use masters::{Master, Row};

    #[test]
    fn cpuinfo_gives_the_model_and_the_processor_count() {
        let text = "processor\t: 0\nmodel name\t: Example CPU @ 2.0GHz\nflags\t: fpu\n\nprocessor\t: 1\nmodel name\t: Example CPU @ 2.0GHz\n";
        assert_eq!(parse_cpuinfo(text), (Some("Example CPU @ 2.0GHz".into()), 2));
        assert_eq!(parse_cpuinfo(""), (None, 0));
    }

    #[test]
    fn masters_are_compared_with_ours_and_a_missing_one_is_explained() {
        let rows = vec![
            Row { master: Master::Ours, label: "ours".into(), outcome: Ok(vec![2.0, 1.0, 3.0]) },
            Row { master: Master::Fmpy, label: "fmpy".into(), outcome: Ok(vec![5.0, 4.0]) },
            Row { master: Master::Libcosim, label: "libcosim".into(), outcome: Err("not measured: no venv".into()) },
        ];
        let text = masters_section(&rows);
        let line = |label: &str| text.lines().find(|l| l.contains(label)).unwrap().to_string();
        let cells = |l: String| l.split('|').map(|c| c.trim().to_string()).filter(|c| !c.is_empty()).collect::<Vec<_>>();
        assert_eq!(cells(line("| ours "))[1..], ["2.00", "1.00×", "3"]);
        assert_eq!(cells(line("| fmpy "))[1..], ["4.50", "2.25×", "2"]);
        assert_eq!(cells(line("| libcosim "))[1..], ["–", "–", "0"]);
        assert!(text.contains("not measured: no venv"));
    }

    #[test]
    fn a_partial_run_replaces_its_sections_and_keeps_the_others() {
        let machine = Machine { cpu: "Example CPU".into(), logical: 2, available: 2 };
        let section = |heading: &str, body: &str| stamped(&format!("\n## {heading}: x\n\nintro\n\n{body}\n"), "*stamp*\n\n");
        let earlier = document(
            &machine,
            &[
                (Section::Controller, section("Controller", "| old controller |")),
                (Section::Ga, section("GA", "| old ga |")),
                (Section::Sweep, section("Sweep", "| old sweep |")),
            ],
            "",
        );
        assert!(earlier.contains("## GA: x\n\n*stamp*\n\nintro"), "{earlier}");
        let now = document(&machine, &[(Section::Sweep, section("Sweep", "| new sweep |"))], &earlier);
        assert!(now.contains("| old controller |") && now.contains("| old ga |"), "{now}");
        assert!(now.contains("| new sweep |") && !now.contains("| old sweep |"), "{now}");
        // In the report's order, each once, whatever order they came in.
        let headings: Vec<&str> = now.lines().filter(|l| l.starts_with("## ")).collect();
        assert_eq!(headings, ["## Controller: x", "## GA: x", "## Sweep: x"]);
        assert_eq!(document(&machine, &[], &now), now, "a run of no part keeps the report as it is");
    }

    #[test]
    fn ga_speedup_and_efficiency_are_against_one_thread() {
        let row = |threads, walls: Vec<f64>| ga::Row { threads, all_cores: threads == 2, candidates: 30, walls };
        let text = ga_section(&[row(1, vec![60.0]), row(2, vec![32.0, 30.0, 31.0])]);
        let two = text.lines().find(|l| l.starts_with("| 2 (all cores)")).unwrap();
        let cells: Vec<&str> = two.split('|').map(str::trim).filter(|c| !c.is_empty()).collect();
        assert_eq!(cells[1..], ["31.0", "1.03", "1.94×", "96.8 %", "3"]);
    }
}
