//! The results table beside the paper's numbers, the relative improvements computed
//! the way the paper computes them, and the plots.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use cosim::plot::{Panel, PlotOutcome, Series, plot_panels};

use crate::metrics::Metrics;
use crate::{EXPERIMENTS, Experiment, Run};

/// The paper's reported numbers for one strategy (Dong et al. 2025, §4.2).
#[derive(Clone, Copy, Debug)]
pub struct PaperRow {
    pub overshoot: f64,
    pub build_time: f64,
    pub build_stroke: f64,
    /// As the paper states it (a value or a range).
    pub steady_error: &'static str,
}

/// The paper's PID, MPC and GA-ESO-MPC numbers for an experiment.
pub fn paper(experiment: &str) -> [(&'static str, PaperRow); 3] {
    match experiment {
        "E1" => [
            ("pid", PaperRow { overshoot: 8.3, build_time: 0.54, build_stroke: 25.0, steady_error: "4" }),
            ("mpc", PaperRow { overshoot: 7.37, build_time: 0.43, build_stroke: 19.0, steady_error: "2.5" }),
            ("ga_eso_mpc", PaperRow { overshoot: 6.5, build_time: 0.37, build_stroke: 17.0, steady_error: "2.5" }),
        ],
        _ => [
            ("pid", PaperRow { overshoot: 11.7, build_time: 0.78, build_stroke: 32.0, steady_error: "5" }),
            ("mpc", PaperRow { overshoot: 9.1, build_time: 0.74, build_stroke: 26.0, steady_error: "−2…5" }),
            ("ga_eso_mpc", PaperRow { overshoot: 5.8, build_time: 0.69, build_stroke: 23.0, steady_error: "−1…3" }),
        ],
    }
}

/// The runs grouped by (scenario, strategy), in order of first appearance: the rows of the
/// suite's and the strokes' tables.
pub fn groups(runs: &[Run]) -> Vec<(&str, &str, Vec<&Run>)> {
    let mut groups: Vec<(&str, &str, Vec<&Run>)> = Vec::new();
    for r in runs {
        match groups.iter_mut().find(|(scenario, strategy, _)| *scenario == r.scenario && *strategy == r.strategy) {
            Some((_, _, group)) => group.push(r),
            None => groups.push((&r.scenario, &r.strategy, vec![r])),
        }
    }
    groups
}

/// Mean and sample standard deviation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    pub mean: f64,
    pub std: f64,
}

impl Stat {
    /// Of the values (NaN where any value is NaN: a run that never built).
    pub fn of(values: &[f64]) -> Stat {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        Stat { mean, std: var.sqrt() }
    }

    /// "mean ± std" with `decimals` decimals, or "never" when the mean is NaN.
    pub fn show(&self, decimals: usize) -> String {
        if self.mean.is_nan() { "never".into() } else { format!("{:.*} ± {:.*}", decimals, self.mean, decimals, self.std) }
    }
}

/// The statistics of one (experiment, strategy) over its seeds.
#[derive(Clone, Debug)]
pub struct Summary {
    pub experiment: Experiment,
    pub strategy: String,
    pub seeds: usize,
    pub overshoot: Stat,
    pub build_time: Stat,
    pub build_stroke: Stat,
    pub settling_time: Stat,
    pub steady_error_mean: Stat,
    pub steady_error_max: Stat,
    pub peak_torque: Stat,
    pub regenerated_energy: Stat,
    pub fitness: Stat,
    pub fallbacks: usize,
}

/// Group the runs by (experiment, strategy), in order of first appearance.
pub fn summarize(runs: &[Run]) -> Vec<Summary> {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in runs {
        let k = (r.scenario.as_str(), r.strategy.as_str());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(e, s)| {
            let group: Vec<&Run> = runs.iter().filter(|r| r.scenario == e && r.strategy == s).collect();
            let stat = |f: fn(&Metrics) -> f64| Stat::of(&group.iter().map(|r| f(&r.step_metrics)).collect::<Vec<_>>());
            Summary {
                experiment: eval::experiment(&group[0].scenario).expect("the matrix runs SPEC §4's experiments"),
                strategy: s.to_string(),
                seeds: group.len(),
                overshoot: stat(|m| m.overshoot),
                build_time: stat(|m| m.build_time),
                build_stroke: stat(|m| m.build_stroke),
                settling_time: stat(|m| m.settling_time),
                steady_error_mean: stat(|m| m.steady_error_mean),
                steady_error_max: stat(|m| m.steady_error_max),
                peak_torque: stat(|m| m.peak_torque),
                regenerated_energy: stat(|m| m.regenerated_energy),
                fitness: Stat::of(&group.iter().map(|r| r.step_fitness).collect::<Vec<_>>()),
                fallbacks: group.iter().map(|r| r.metrics.fallbacks).sum(),
            }
        })
        .collect()
}

/// The strategy of ours that stands for the paper's GA-ESO-MPC column.
fn proposed<'a>(summaries: &'a [Summary], experiment: &str) -> Option<&'a Summary> {
    let of = |s: &str| summaries.iter().find(|x| x.experiment.id == experiment && x.strategy == s);
    of("ga_eso_mpc").or_else(|| of("eso_mpc"))
}

/// The paper's improvement figures of `x` over `base`: overshoot in percentage points,
/// build time and stroke as relative reductions in %.
pub fn improvement(base: (f64, f64, f64), x: (f64, f64, f64)) -> (f64, f64, f64) {
    (base.0 - x.0, (base.1 - x.1) / base.1 * 100.0, (base.2 - x.2) / base.2 * 100.0)
}

/// The markdown report: our full table, the comparison with the paper, the rankings.
pub fn markdown(summaries: &[Summary], command: &str) -> String {
    let mut md = String::new();
    let seeds = summaries.first().map_or(0, |s| s.seeds);
    let _ = writeln!(md, "Produced by `{command}`: each row is the mean ± standard deviation over {seeds} noise seeds.\n");
    let _ = writeln!(
        md,
        "| experiment | strategy | overshoot % | build time s | build stroke mm | settling time s | steady error mean bar | steady error max bar | peak torque N·m | regenerated energy J | fitness | solver fallbacks |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for s in summaries {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.experiment.id,
            s.strategy,
            s.overshoot.show(2),
            s.build_time.show(3),
            s.build_stroke.show(1),
            s.settling_time.show(3),
            s.steady_error_mean.show(2),
            s.steady_error_max.show(2),
            s.peak_torque.show(1),
            s.regenerated_energy.show(0),
            s.fitness.show(4),
            s.fallbacks
        );
    }
    let _ = writeln!(md, "\n### Beside the paper (their plant, not ours: compare rankings and relative changes)\n");
    let _ = writeln!(md, "| experiment | strategy | overshoot % paper / ours | build time s paper / ours | build stroke mm paper / ours | steady error bar paper / ours (mean, max) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for e in EXPERIMENTS {
        for (name, p) in paper(e.id) {
            let ours = if name == "ga_eso_mpc" {
                proposed(summaries, e.id)
            } else {
                summaries.iter().find(|s| s.experiment.id == e.id && s.strategy == name)
            };
            let Some(o) = ours else { continue };
            let label = if name == o.strategy { name.to_string() } else { format!("{name} (ours: {})", o.strategy) };
            let _ = writeln!(
                md,
                "| {} | {label} | {} / {:.2} | {} / {:.3} | {} / {:.1} | {} / {:.2}, {:.2} |",
                e.id,
                p.overshoot,
                o.overshoot.mean,
                p.build_time,
                o.build_time.mean,
                p.build_stroke,
                o.build_stroke.mean,
                p.steady_error,
                o.steady_error_mean.mean,
                o.steady_error_max.mean
            );
        }
    }
    let _ = writeln!(md, "\n### Improvements of the proposed controller, computed as the paper does\n");
    let _ = writeln!(md, "Overshoot: difference in percentage points; build time and stroke: relative reduction.\n");
    let _ = writeln!(md, "| experiment | over | overshoot pp paper / ours | build time % paper / ours | build stroke % paper / ours |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for e in EXPERIMENTS {
        let rows = paper(e.id);
        let Some(best) = proposed(summaries, e.id) else { continue };
        let p_best = rows[2].1;
        for (name, p) in &rows[..2] {
            let Some(base) = summaries.iter().find(|s| s.experiment.id == e.id && s.strategy == *name) else { continue };
            let paper_imp = improvement((p.overshoot, p.build_time, p.build_stroke), (p_best.overshoot, p_best.build_time, p_best.build_stroke));
            let ours = improvement(
                (base.overshoot.mean, base.build_time.mean, base.build_stroke.mean),
                (best.overshoot.mean, best.build_time.mean, best.build_stroke.mean),
            );
            let _ = writeln!(
                md,
                "| {} | {name} | {:.2} / {:.2} | {:.1} / {:.1} | {:.1} / {:.1} |",
                e.id, paper_imp.0, ours.0, paper_imp.1, ours.1, paper_imp.2, ours.2
            );
        }
    }
    let _ = writeln!(md, "\n### Tuned against untuned weights (SPEC §5 fitness, lower is better)\n");
    for e in EXPERIMENTS {
        let of = |s: &str| summaries.iter().find(|x| x.experiment.id == e.id && x.strategy == s);
        if let (Some(tuned), Some(untuned)) = (of("ga_eso_mpc"), of("eso_mpc")) {
            let (a, b) = (tuned.fitness.mean, untuned.fitness.mean);
            let verdict = if a < b { "better" } else { "not better" };
            let _ = writeln!(md, "- {}: ga_eso_mpc {a:.5} against eso_mpc {b:.5}: {verdict} by {:.2} %", e.id, (b - a) / b * 100.0);
        }
    }
    let _ = writeln!(md, "\n### Rankings (best first)\n");
    type Metric = (&'static str, fn(&Summary) -> f64);
    let metrics: [Metric; 4] = [
        ("overshoot", |s| s.overshoot.mean),
        ("build time", |s| s.build_time.mean),
        ("build stroke", |s| s.build_stroke.mean),
        ("steady error (mean)", |s| s.steady_error_mean.mean),
    ];
    for e in EXPERIMENTS {
        let of_experiment: Vec<&Summary> = summaries.iter().filter(|s| s.experiment.id == e.id).collect();
        for (metric, f) in metrics {
            let mut order = of_experiment.clone();
            order.sort_by(|a, b| f(a).partial_cmp(&f(b)).unwrap_or(std::cmp::Ordering::Equal));
            let ours: Vec<&str> = order.iter().map(|s| s.strategy.as_str()).collect();
            let _ = writeln!(md, "- {} {metric}: ours {} (paper: ga_eso_mpc, mpc, pid)", e.id, ours.join(" < "));
        }
    }
    md
}

/// Plots of one experiment, seed `seed`: pressure with its reference, pump speed,
/// piston travel, and velocity estimates against the true velocity.
pub fn plot_experiment(runs: &[Run], experiment: &Experiment, seed: u32, path: &Path) -> Result<PlotOutcome> {
    let chosen: Vec<&Run> = runs.iter().filter(|r| r.scenario == experiment.id && r.seed == i64::from(seed)).collect();
    let series = |run: &Run, column: &str, scale: f64| -> Series {
        let t = run.result.time();
        let y = run.result.column(column).unwrap_or_default();
        Series { label: run.strategy.clone(), points: t.into_iter().zip(y.into_iter().map(|v| v * scale)).collect() }
    };
    let mut pressure: Vec<Series> = chosen.iter().map(|r| series(r, "plant.pressure", 1.0)).collect();
    if let Some(first) = chosen.first() {
        pressure.push(Series { label: "reference".into(), ..series(first, "controller.pressure_reference", 1.0) });
    }
    let mut velocity: Vec<Series> = Vec::new();
    if let Some(first) = chosen.first() {
        velocity.push(Series { label: "true".into(), ..series(first, "plant.velocity", 1e3) });
    }
    for r in chosen.iter().filter(|r| r.strategy != "pid") {
        velocity.push(Series { label: format!("{} estimate", r.strategy), ..series(r, "controller.velocity_estimate", 1e3) });
    }
    let panels = vec![
        Panel { title: format!("{}: cushion pressure [bar]", experiment.id), series: pressure },
        Panel { title: "pump speed [rpm]".into(), series: chosen.iter().map(|r| series(r, "plant.pump_speed", 1.0)).collect() },
        Panel { title: "piston position (stroke) [mm]".into(), series: chosen.iter().map(|r| series(r, "plant.position", 1e3)).collect() },
        Panel { title: "piston velocity and its estimates [mm/s]".into(), series: velocity },
    ];
    plot_panels(path, &panels, "time [s]")
}

/// The committed GA results (`fmu-controller/tuning/<strategy>.json`) that exist.
pub fn tuning_results() -> Vec<(String, serde_json::Value)> {
    let dir = crate::experiments_dir().join("../fmu-controller/tuning");
    ["ga_eso_mpc", "pid"]
        .iter()
        .filter_map(|s| {
            let text = std::fs::read_to_string(dir.join(format!("{s}.json"))).ok()?;
            Some((s.to_string(), serde_json::from_str(&text).ok()?))
        })
        .collect()
}

/// A markdown section on the tuning results: what was tuned, by how much it helped.
pub fn tuning_markdown(results: &[(String, serde_json::Value)]) -> String {
    let mut md = String::from("\n### GA tuning (SPEC §5), the shipped defaults\n\n");
    let _ = writeln!(
        md,
        "Fitness: summed over the noise seeds and the scenarios of each row, SPEC §5's on E1 + E2 for a file tuned before the scenario suite, \
         else the suite fitness (SPEC §5 on the recorded reference, plus the effort term and the penalties of `metrics::suite_fitness`); \
         before = the hand-set values the run starts from (eso_mpc's weights, `PidParams::default()`).\n"
    );
    let _ = writeln!(md, "| strategy | tuned parameters | fitness tuned / before | improvement | generations × population | GA seed | noise seeds | scenarios | fitness | wall time | date |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (strategy, v) in results {
        let params: Vec<String> = v["parameters"]
            .as_object()
            .map(|m| m.iter().map(|(k, x)| format!("{} = {:.4}", k.trim_start_matches("controller."), x.as_f64().unwrap_or(f64::NAN))).collect())
            .unwrap_or_default();
        let (tuned, before) = (v["fitness"].as_f64().unwrap_or(f64::NAN), v["defaults_fitness"].as_f64().unwrap_or(f64::NAN));
        let p = &v["provenance"];
        let _ = writeln!(
            md,
            "| {strategy} | {} | {tuned:.5} / {before:.5} | {:.2} % | {} × {} | {} | {} | {} | {} | {:.0} s on {} threads | {} |",
            params.join(", "),
            (before - tuned) / before * 100.0,
            p["generations"],
            p["population"],
            p["seed"],
            p["evaluation_seeds"].as_array().map_or("?".to_owned(), |a| a.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
            p["experiments"].as_array().map_or("?".to_owned(), |a| a.iter().filter_map(|x| x.as_str()).collect::<Vec<_>>().join(", ")),
            if p["fitness"].as_str().is_some_and(|f| f.starts_with("suite")) { "suite" } else { "SPEC §5" },
            p["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            p["threads"],
            p["date"].as_str().unwrap_or("?")
        );
    }
    md
}

/// The GA convergence curves (best fitness per generation) of the tuning results.
pub fn plot_convergence(results: &[(String, serde_json::Value)], path: &Path) -> Result<PlotOutcome> {
    let curve = |v: &serde_json::Value, key: &str| -> Vec<(f64, f64)> {
        v["history"]
            .as_array()
            .map(|h| h.iter().filter_map(|e| Some((e["generation"].as_f64()?, e[key].as_f64()?))).collect())
            .unwrap_or_default()
    };
    let panels = results
        .iter()
        .map(|(s, v)| Panel {
            // The best only: the population mean is dominated by the penalty of
            // candidates that break the hard bound and would flatten the curve.
            title: format!("GA convergence, {s}: best fitness per generation (lower is better)"),
            series: vec![Series { label: String::new(), points: curve(v, "best_fitness") }],
        })
        .collect::<Vec<_>>();
    plot_panels(path, &panels, "generation")
}
