//! The scenario suite (SPEC §4, issue 10): every scenario × contender × noise seed
//! through the master, the table of the suite metrics (mean ± standard deviation over
//! the seeds), the targets of the proposed controller against the frozen PID, and the
//! plots of the crank and cold-start runs.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use cosim::plot::{Panel, PlotOutcome, Series, plot_panels};

use crate::metrics::{HOLD_FROM, LIMIT_CYCLE_REVERSALS, REVERSAL_SWING, SuiteMetrics};
use crate::report::Stat;
use eval::{Request, Run};

/// The contender the targets are for, and the baseline they are measured against.
pub const PROPOSED: &str = "ga_eso_mpc";
/// See [`PROPOSED`].
pub const BASELINE: &str = "pid_frozen";

/// The targets of issue 10 for [`PROPOSED`], in every scenario and seed.
pub mod target {
    /// Largest overshoot, %.
    pub const OVERSHOOT: f64 = 2.0;
    /// Largest build time above the baseline's, s.
    pub const BUILD_MARGIN: f64 = 0.010;
    /// Largest IAE after the step, as a fraction of the baseline's.
    pub const IAE_RATIO: f64 = 1.0;
    /// Largest command total variation after the step, as a fraction of the baseline's.
    pub const TV_RATIO: f64 = 0.2;
    /// The cold start's hold: |p − 10 bar| at most this from 0.3 s to the step, bar.
    pub const HOLD: f64 = 2.0;
    /// The scenario the hold target applies to.
    pub const HOLD_SCENARIO: &str = "cold_start";
}

/// Run every (scenario, contender, seed) on `threads` threads. The result is in input
/// order (scenario, then contender, then seed) and does not depend on `threads`.
/// `overrides` (`component.variable`, value) apply to every run, after the contender's.
pub fn run_suite(
    fmu_dir: &Path,
    scenarios: &[&str],
    strategies: &[String],
    seeds: &[u32],
    overrides: &[(String, String)],
    threads: usize,
) -> Result<Vec<Run>> {
    let requests: Vec<Request> = scenarios
        .iter()
        .flat_map(|&sc| strategies.iter().flat_map(move |st| seeds.iter().map(move |&seed| Request::new(sc, st, seed.into(), overrides))))
        .collect();
    eval::pool::run_all(fmu_dir, &requests, threads)
}

/// The statistics of one (scenario, contender) over its seeds.
#[derive(Clone, Debug)]
pub struct Summary {
    pub scenario: String,
    pub strategy: String,
    pub seeds: usize,
    pub overshoot: Stat,
    pub build_time: Stat,
    pub settling_time: Stat,
    pub steady_error_mean: Stat,
    pub hold_error: Stat,
    pub iae: Stat,
    pub command_tv: Stat,
    pub command_tv_total: Stat,
    pub oscillation: Stat,
    pub fitness: Stat,
    /// The most reversals of any seed.
    pub reversals: usize,
    /// Runs with a limit cycle.
    pub limit_cycles: usize,
    /// Fallback samples over all seeds.
    pub fallbacks: usize,
    /// The smallest contact force of any seed, N.
    pub min_contact: f64,
}

/// Group the runs by (scenario, contender), in order of first appearance.
pub fn summarize(runs: &[Run]) -> Vec<Summary> {
    crate::report::groups(runs)
        .into_iter()
        .map(|(scenario, strategy, runs)| {
            let group: Vec<&SuiteMetrics> = runs.iter().map(|r| &r.metrics).collect();
            let stat = |f: fn(&SuiteMetrics) -> f64| Stat::of(&group.iter().map(|m| f(m)).collect::<Vec<_>>());
            let fitness: Vec<f64> = runs.iter().map(|r| r.fitness).collect();
            Summary {
                scenario: scenario.to_owned(),
                strategy: strategy.to_owned(),
                seeds: group.len(),
                overshoot: stat(|m| m.overshoot),
                build_time: stat(|m| m.build_time),
                settling_time: stat(|m| m.settling_time),
                steady_error_mean: stat(|m| m.steady_error_mean),
                hold_error: stat(|m| m.hold_error),
                iae: stat(|m| m.iae),
                command_tv: stat(|m| m.command_tv),
                command_tv_total: stat(|m| m.command_tv_total),
                oscillation: stat(|m| m.oscillation),
                fitness: Stat::of(&fitness),
                reversals: group.iter().map(|m| m.reversals).max().unwrap_or(0),
                limit_cycles: group.iter().filter(|m| m.limit_cycle).count(),
                fallbacks: group.iter().map(|m| m.fallbacks).sum(),
                min_contact: group.iter().map(|m| m.min_contact).fold(f64::INFINITY, f64::min),
            }
        })
        .collect()
}

/// How the suite's metrics are defined, for the report.
pub fn definitions() -> String {
    format!(
        "Metrics, all on the true pressure p against the reference r the controller used (its recorded \
         `pressure_reference`, aligned to the sample it belongs to); t_c is the first change of r, r_1 the level \
         where r first stops changing after it (a step's value, a ramp's end, a profile's first level):\n\n\
         - **overshoot**: from t_c on, the largest excess of p beyond r in the direction of the latest change \
         (above r after a rise, below r after a fall), relative to r, %, where beyond r means beyond every value r \
         takes within ±{:.0} ms (the MPC's horizon, over which it previews the built-in profiles: leading a ramp or \
         the next level by less is anticipation, not overshoot); on a step, SPEC §4's overshoot;\n\
         - **build time**: from t_c until p first comes within 2.5 % of r_1; **settling time**: from t_c until p \
         stays within ±2.5 % of r; **steady error**: mean |p − r| over the last 0.5 s;\n\
         - **hold error**: max |p − r| from {HOLD_FROM} s to t_c (the cold start's target: ≤ {} bar);\n\
         - **IAE**: ∫ |r − p| dt from t_c to the end, bar·s;\n\
         - **TV**: the command's total variation Σ |Δu| of `pump_speed_cmd` after t_c (and over the whole run), krpm;\n\
         - **oscillation**: the command's Σ |Δu| over the last 0.5 s minus its net change there, krpm (back-and-forth travel);\n\
         - **limit cycle**: {LIMIT_CYCLE_REVERSALS} or more reversals of the command by at least {REVERSAL_SWING} rpm \
         (three samples at the rate limit) within the hold before t_c or within the last 0.5 s; the column gives the \
         most reversals of any seed and, when any, the runs flagged;\n\
         - **fallbacks**: samples with `solver_status` = 2, summed over the seeds; **min contact**: the smallest \
         slide–cushion contact force of any seed, kN (0 = the blank holder let go: a failure);\n\
         - **fitness**: the suite's GA fitness of a run (SPEC §5 on r, plus the effort term on the total TV and \
         the penalties; `metrics::suite_fitness`).\n",
        crate::metrics::PREVIEW_WINDOW * 1e3,
        target::HOLD
    )
}

/// The suite table.
pub fn markdown(summaries: &[Summary], command: &str) -> String {
    let mut md = String::new();
    let seeds = summaries.first().map_or(0, |s| s.seeds);
    let _ = writeln!(md, "Produced by `{command}`: each row is the mean ± standard deviation over {seeds} noise seeds.\n");
    md.push_str(&definitions());
    md.push('\n');
    let _ = writeln!(
        md,
        "| scenario | strategy | overshoot % | build time s | settling time s | steady error bar | hold error bar | IAE bar·s | TV after krpm | TV total krpm | oscillation krpm | reversals (limit cycles) | fallbacks | min contact kN | fitness |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for s in summaries {
        let cycles = if s.limit_cycles > 0 { format!("{} ({} runs)", s.reversals, s.limit_cycles) } else { s.reversals.to_string() };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {cycles} | {} | {:.2} | {} |",
            s.scenario,
            s.strategy,
            s.overshoot.show(2),
            s.build_time.show(3),
            s.settling_time.show(3),
            s.steady_error_mean.show(2),
            s.hold_error.show(2),
            s.iae.show(2),
            s.command_tv.show(1),
            s.command_tv_total.show(1),
            s.oscillation.show(1),
            s.fallbacks,
            s.min_contact / 1e3,
            s.fitness.show(4),
        );
    }
    md
}

/// One cell of the target table: the text and whether it passes.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub text: String,
    pub pass: bool,
}

impl Cell {
    fn show(&self) -> String {
        format!("{} {}", self.text, if self.pass { "✓" } else { "✗" })
    }
}

/// The target checks of [`PROPOSED`] in one scenario, against [`BASELINE`] seed by seed.
#[derive(Clone, Debug)]
pub struct TargetRow {
    pub scenario: String,
    pub fallbacks: Cell,
    pub limit_cycle: Cell,
    pub contact: Cell,
    /// Only for [`target::HOLD_SCENARIO`].
    pub hold: Option<Cell>,
    pub overshoot: Cell,
    pub build_time: Cell,
    pub iae: Cell,
    pub command_tv: Cell,
}

impl TargetRow {
    /// The cells, in table order.
    pub fn cells(&self) -> Vec<&Cell> {
        let mut v = vec![&self.fallbacks, &self.limit_cycle, &self.contact];
        v.extend(self.hold.as_ref());
        v.extend([&self.overshoot, &self.build_time, &self.iae, &self.command_tv]);
        v
    }
}

/// The target rows of every scenario that has runs of both [`PROPOSED`] and [`BASELINE`]
/// with the same seeds. Each check takes the worst seed: a target holds only if it holds
/// in every seed.
pub fn targets(runs: &[Run]) -> Vec<TargetRow> {
    let mut scenarios: Vec<&str> = Vec::new();
    for r in runs {
        if !scenarios.contains(&r.scenario.as_str()) {
            scenarios.push(r.scenario.as_str());
        }
    }
    scenarios
        .into_iter()
        .filter_map(|scenario| {
            let of = |s: &str| -> Vec<&Run> { runs.iter().filter(|r| r.scenario == scenario && r.strategy == s).collect() };
            let (ours, base) = (of(PROPOSED), of(BASELINE));
            let pairs: Vec<(&SuiteMetrics, &SuiteMetrics)> = ours
                .iter()
                .filter_map(|o| base.iter().find(|b| b.seed == o.seed).map(|b| (&o.metrics, &b.metrics)))
                .collect();
            if pairs.is_empty() {
                return None;
            }
            let worst = |f: &dyn Fn(&SuiteMetrics, &SuiteMetrics) -> f64| {
                // NaN (never built, no baseline) is the worst of all.
                pairs.iter().map(|(o, b)| f(o, b)).fold(f64::NEG_INFINITY, |w, x| if x.is_nan() || w.is_nan() { f64::NAN } else { w.max(x) })
            };
            let fallbacks: usize = pairs.iter().map(|(o, _)| o.fallbacks).sum();
            let cycles = pairs.iter().filter(|(o, _)| o.limit_cycle).count();
            let contact = pairs.iter().map(|(o, _)| o.min_contact).fold(f64::INFINITY, f64::min);
            let overshoot = worst(&|o, _| o.overshoot);
            let build = worst(&|o, b| o.build_time - b.build_time);
            let iae = worst(&|o, b| o.iae / b.iae);
            let tv = worst(&|o, b| o.command_tv / b.command_tv);
            let hold = (scenario == target::HOLD_SCENARIO).then(|| {
                let h = worst(&|o, _| o.hold_error);
                Cell { text: format!("{h:.2} bar"), pass: h <= target::HOLD }
            });
            Some(TargetRow {
                scenario: scenario.to_owned(),
                fallbacks: Cell { text: fallbacks.to_string(), pass: fallbacks == 0 },
                limit_cycle: Cell { text: if cycles == 0 { "none".into() } else { format!("{cycles} runs") }, pass: cycles == 0 },
                contact: Cell { text: format!("{:.2} kN", contact / 1e3), pass: contact > 0.0 },
                hold,
                overshoot: Cell { text: format!("{overshoot:.2} %"), pass: overshoot <= target::OVERSHOOT },
                build_time: Cell { text: format!("{:+.1} ms", build * 1e3), pass: build <= target::BUILD_MARGIN },
                iae: Cell { text: format!("{:.0} %", iae * 100.0), pass: iae <= target::IAE_RATIO },
                command_tv: Cell { text: format!("{:.0} %", tv * 100.0), pass: tv <= target::TV_RATIO },
            })
        })
        .collect()
}

/// The target table in markdown.
pub fn targets_markdown(rows: &[TargetRow]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "### Targets of {PROPOSED} (issue 10), per scenario, worst seed against {BASELINE} of the same seed\n\n\
         Zero fallbacks, no limit cycle, no loss of contact; the cold start within {} bar of 10 bar from {HOLD_FROM} s \
         to the step; overshoot ≤ {} %; build time ≤ {BASELINE}'s + {:.0} ms; IAE after the step ≤ {BASELINE}'s; \
         command TV after the step ≤ {:.0} % of {BASELINE}'s. ✓ = met in every seed.\n",
        target::HOLD,
        target::OVERSHOOT,
        target::BUILD_MARGIN * 1e3,
        target::TV_RATIO * 100.0
    );
    let _ = writeln!(
        md,
        "| scenario | fallbacks | limit cycle | min contact | hold 10 ± 2 bar | overshoot | build time − {BASELINE} | IAE / {BASELINE} | TV / {BASELINE} | met |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let hold = r.hold.as_ref().map_or("–".to_owned(), Cell::show);
        let cells = r.cells();
        let met = cells.iter().filter(|c| c.pass).count();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {hold} | {} | {} | {} | {} | {met} of {} |",
            r.scenario,
            r.fallbacks.show(),
            r.limit_cycle.show(),
            r.contact.show(),
            r.overshoot.show(),
            r.build_time.show(),
            r.iae.show(),
            r.command_tv.show(),
            cells.len()
        );
    }
    md
}

/// The contenders the plots show (the plot palette has five colours, one is the
/// reference's): eso_mpc is left out, ga_eso_mpc is its tuned form.
const PLOTTED: [&str; 4] = ["pid", "mpc", "ga_eso_mpc", "pid_frozen"];

/// The plots of one scenario, noise seed `seed`: pressure with its reference, pump
/// speed, and the contact force, for the contenders of [`PLOTTED`] that ran.
pub fn plot_scenario(runs: &[Run], scenario: &str, seed: u32, path: &Path) -> Result<PlotOutcome> {
    let chosen: Vec<&Run> =
        runs.iter().filter(|r| r.scenario == scenario && r.seed == i64::from(seed) && PLOTTED.contains(&r.strategy.as_str())).collect();
    let series = |run: &Run, column: &str, scale: f64| -> Series {
        let t = run.result.time();
        let y = run.result.column(column).unwrap_or_default();
        Series { label: run.strategy.clone(), points: t.into_iter().zip(y.into_iter().map(|v| v * scale)).collect() }
    };
    // The reference last, so that each contender has the same colour in every panel and
    // the reference the fifth.
    let mut pressure: Vec<Series> = chosen.iter().map(|r| series(r, "plant.pressure", 1.0)).collect();
    if let Some(first) = chosen.first() {
        let t = first.result.time();
        let r = crate::metrics::align_reference(&first.result.column("controller.pressure_reference").unwrap_or_default());
        pressure.push(Series { label: "reference".into(), points: t.into_iter().zip(r).collect() });
    }
    let panels = vec![
        Panel { title: format!("{scenario} (seed {seed}): cushion pressure [bar]"), series: pressure },
        Panel { title: "pump speed [rpm]".into(), series: chosen.iter().map(|r| series(r, "plant.pump_speed", 1.0)).collect() },
        Panel {
            title: "slide-cushion contact force [kN] (0 = contact lost)".into(),
            series: chosen.iter().map(|r| series(r, "plant.contact_force", 1e-3)).collect(),
        },
    ];
    plot_panels(path, &panels, "time [s]")
}

#[cfg(test)]
mod tests {
    use super::*;
    use eval::Step;
    use eval::metrics::{Trace, suite_metrics};

    /// A run of `strategy` whose metrics are those of a hand-set trace: hold at 10 bar,
    /// a step to 100 bar at 1 s reached after `build` s, peaking at 100 + `peak` bar, with
    /// `jitter` rpm of command alternation after the step and `fallbacks` fallback samples.
    fn run(strategy: &str, seed: u32, build: f64, peak: f64, jitter: f64, fallbacks: usize) -> Run {
        let time: Vec<f64> = (0..=2000).map(|k| k as f64 * 1e-3).collect();
        let n = time.len();
        let pressure = time
            .iter()
            .map(|&t| if t < 1.0 { 10.0 } else if t < 1.0 + build { 10.0 + 90.0 * (t - 1.0) / build } else if t < 1.2 { 100.0 + peak } else { 100.0 })
            .collect();
        let command = (0..n).map(|k| if k > 1000 && k % 2 == 0 { 650.0 + jitter } else { 650.0 }).collect();
        let mut status = vec![0.0; n];
        status.iter_mut().take(fallbacks).for_each(|s| *s = eval::metrics::FALLBACK_STATUS);
        let tr = Trace {
            reference: time.iter().map(|&t| if t < 1.0 - 1e-9 { 10.0 } else { 100.0 }).collect(),
            pressure,
            position: vec![0.0; n],
            command,
            status,
            contact: vec![1500.0; n],
            time,
            ..Default::default()
        };
        let metrics = suite_metrics(&tr);
        Run {
            scenario: "cold_start".into(),
            strategy: strategy.into(),
            seed: seed.into(),
            metrics,
            stroke: eval::stroke::StrokeMetrics::none(),
            fitness: 0.0,
            step: Step { time: 1.0, value: 100.0 },
            step_metrics: Default::default(),
            step_fitness: 0.0,
            check: Default::default(),
            result: cosim::SimulationResult::new(Vec::new()),
        }
    }

    /// The checks compare seed by seed and take the worst seed: one seed with 3 %
    /// overshoot fails the overshoot target, a build 12 ms slower than the baseline's
    /// fails the build target, a quiet command passes the TV target, one fallback fails.
    #[test]
    fn targets_take_the_worst_seed_against_the_same_seed_of_the_baseline() {
        let runs = vec![
            run(PROPOSED, 1, 0.150, 1.0, 10.0, 0),
            run(PROPOSED, 2, 0.162, 3.0, 10.0, 1),
            run(BASELINE, 1, 0.150, 0.5, 100.0, 0),
            run(BASELINE, 2, 0.150, 0.5, 100.0, 0),
            run("mpc", 1, 0.3, 9.0, 0.0, 50),
        ];
        let rows = targets(&runs);
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.fallbacks.text.as_str(), r.fallbacks.pass), ("1", false));
        assert!(r.limit_cycle.pass && r.contact.pass);
        assert_eq!(r.overshoot, Cell { text: "3.00 %".into(), pass: false });
        assert_eq!(r.build_time, Cell { text: "+12.0 ms".into(), pass: false });
        // The same IAE up to the slower build: seed 2 builds 12 ms longer over 90 bar.
        assert!(!r.iae.pass, "{:?}", r.iae);
        // 10 rpm against 100 rpm of alternation: 10 %.
        assert_eq!(r.command_tv, Cell { text: "10 %".into(), pass: true });
        assert_eq!(r.hold.as_ref().map(|h| h.pass), Some(true));
        assert_eq!(r.cells().len(), 8);
        let md = targets_markdown(&rows);
        assert!(md.contains("| cold_start | 1 ✗ | none ✓ |"), "{md}");
    }

    #[test]
    fn summaries_group_by_scenario_and_strategy_over_the_seeds() {
        let runs = vec![run(PROPOSED, 1, 0.150, 1.0, 10.0, 0), run(PROPOSED, 2, 0.150, 3.0, 10.0, 2), run(BASELINE, 1, 0.15, 0.5, 100.0, 0)];
        let s = summarize(&runs);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].seeds, s[0].fallbacks, s[0].min_contact), (2, 2, 1500.0));
        assert!((s[0].overshoot.mean - 2.0).abs() < 1e-9 && (s[0].overshoot.std - 2f64.sqrt()).abs() < 1e-9, "{:?}", s[0].overshoot);
    }
}
