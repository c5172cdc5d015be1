//! The whole-stroke report (SPEC §6, issue 17): every stroke scenario × strategy × noise
//! seed through the evaluator, the table of the stroke metrics (mean ± standard
//! deviation over the seeds) with the targets beside, the targets met per
//! strategy, and the stroke plot a press engineer reads (pressure against the profile,
//! slide and cushion, the phase, the motor's torque and the energies).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use cosim::plot::{Panel, PlotOutcome, Series, plot_panels};

use crate::report::Stat;
use eval::scenario::{PROFILE_FIRST_PRESSURE, STANDBY_POSITION, STANDBY_PRESSURE};
use eval::stroke::{CURRENT_LIMIT, PEAK_TORQUE_LIMIT, StrokeMetrics, build_floor};
use eval::{Run, metrics::FALLBACK_STATUS};

/// The strategies the stroke report compares (the frozen PID is the suite's baseline only).
pub const STRATEGIES: [&str; 4] = ["pid", "mpc", "eso_mpc", "ga_eso_mpc"];

/// The targets of issue 17 for a whole stroke.
pub mod target {
    /// Impact peak, %.
    pub const IMPACT_PEAK: f64 = 3.0;
    /// The hit with pre-acceleration over the hit without, at most.
    pub const HIT_RATIO: f64 = 0.5;
    /// Mean profile error, %.
    pub const PROFILE_MEAN: f64 = 1.0;
    /// Largest profile error, %.
    pub const PROFILE_MAX: f64 = 2.5;
    /// Build stroke over the physical floor, at most.
    pub const BUILD_RATIO: f64 = 1.5;
    /// Lock drift, mm.
    pub const LOCK_DRIFT: f64 = 0.5;
    /// Contact force while the slide rises, % of the draw force.
    pub const RISING_FORCE: f64 = 5.0;
    /// Repeatability of the build-complete stroke, mm.
    pub const REPEATABILITY: f64 = 0.1;
    /// Energy returned over a stroke, % of the slide's work, at least.
    pub const ENERGY: f64 = 70.0;
    /// The scenarios whose hits are compared (without, with pre-acceleration).
    pub const HIT_PAIR: (&str, &str) = ("impact_40", "impact_40_pre");
}

/// The physical floor of the build stroke of every stroke scenario, mm: a stopped pump
/// building from the standby pressure to the profile's first pressure with the cushion at
/// its standby position ([`build_floor`]).
pub fn floor() -> f64 {
    build_floor(STANDBY_PRESSURE, PROFILE_FIRST_PRESSURE, STANDBY_POSITION)
}

/// The statistics of one (scenario, strategy) over its seeds.
#[derive(Clone, Debug)]
pub struct Summary {
    pub scenario: String,
    pub strategy: String,
    pub seeds: usize,
    /// Strokes per run (the smallest over the seeds) and complete strokes (the smallest).
    pub strokes: usize,
    pub complete: usize,
    pub hit: Stat,
    pub impact_peak: Stat,
    pub build_stroke: Stat,
    pub profile_error_mean: Stat,
    pub profile_error_max: Stat,
    pub lock_drift: Stat,
    pub rising_force_share: Stat,
    pub return_time: Stat,
    pub top_stop_force: Stat,
    pub energy_share: Stat,
    pub peak_torque: Stat,
    pub peak_current: Stat,
    pub repeatability: Stat,
    /// Runs whose cushion caught up with the slide, or lost contact before BDC.
    pub failures: usize,
    /// Fallback samples over all seeds.
    pub fallbacks: usize,
}

/// Group the runs by (scenario, strategy), in order of first appearance.
pub fn summarize(runs: &[Run]) -> Vec<Summary> {
    crate::report::groups(runs)
        .into_iter()
        .map(|(scenario, strategy, group)| {
            let stat = |f: fn(&StrokeMetrics) -> f64| Stat::of(&group.iter().map(|r| f(&r.stroke)).collect::<Vec<_>>());
            Summary {
                scenario: scenario.to_owned(),
                strategy: strategy.to_owned(),
                seeds: group.len(),
                strokes: group.iter().map(|r| r.stroke.strokes).min().unwrap_or(0),
                complete: group.iter().map(|r| r.stroke.complete).min().unwrap_or(0),
                hit: stat(|m| m.hit),
                impact_peak: stat(|m| m.impact_peak),
                build_stroke: stat(|m| m.build_stroke),
                profile_error_mean: stat(|m| m.profile_error_mean),
                profile_error_max: stat(|m| m.profile_error_max),
                lock_drift: stat(|m| m.lock_drift),
                rising_force_share: stat(|m| m.rising_force_share),
                return_time: stat(|m| m.return_time),
                top_stop_force: stat(|m| m.top_stop_force),
                energy_share: stat(|m| m.energy_share),
                peak_torque: stat(|m| m.peak_torque),
                peak_current: stat(|m| m.peak_current),
                repeatability: stat(|m| m.repeatability),
                failures: group.iter().filter(|r| r.stroke.caught_up || r.stroke.lost_contact).count(),
                fallbacks: group.iter().map(|r| r.metrics.fallbacks).sum(),
            }
        })
        .collect()
}

/// "mean ± sd", or "–" where the metric does not apply (no BDC, no lock, one stroke).
fn show(s: &Stat, decimals: usize) -> String {
    if s.mean.is_nan() { "–".into() } else { s.show(decimals) }
}

/// How the stroke metrics are defined, for the report.
pub fn definitions() -> String {
    format!(
        "Per stroke, from the true signals (`eval::stroke`): a stroke runs from contact (the first contact force) through \
         BDC (the controller's entry into the lock, `cycle_phase` 4) and the lock to the return's arrival at standby \
         (`cycle_phase` 5 → 1). A run's value is its worst stroke; the table gives mean ± sd of that over the seeds.\n\n\
         - **hit**: the largest rate of rise of the contact force in the first 20 ms after contact, kN/ms;\n\
         - **impact**: (max p − p_ref)/p_ref at the highest pressure of the first 100 ms after contact, %;\n\
         - **build**: cushion travel from contact until p is within ±2.5 % of the profile, mm; the physical floor, the \
         stroke over which a stopped pump builds from the standby {STANDBY_PRESSURE} bar to the profile's first \
         {PROFILE_FIRST_PRESSURE} bar by compressing the oil alone (dp/ds = β_e A_p / V_1, V_1 = V_d + A_p (L − x) at \
         the standby position x = {:.0} mm: β_e = 0.8e9 Pa, A_p = 3.436e-3 m², V_d = 1e-4 m³, L = 0.2 m), is **{:.2} mm** \
         (a pump that runs backwards, as stroke mode lets it, pushes oil in and can build in less);\n\
         - **profile mean / max**: |p − p_ref|/p_ref from the end of the build to BDC (to the run's end where there is \
         no BDC), mean over the strokes and largest, %;\n\
         - **lock drift**: the cushion's largest travel from its BDC position during the lock, mm;\n\
         - **rising force**: the largest contact force once the slide has risen above the cushion's BDC position, % \
         of the stroke's largest draw force;\n\
         - **energy**: −E_el / W_mech from contact (or the pre-acceleration's start) to standby, return included, %: \
         the share of the slide's work the drive returns to the DC link (the smallest of the complete strokes);\n\
         - **torque / current**: the largest |motor torque| and |motor current| within a stroke (limits {PEAK_TORQUE_LIMIT} N·m \
         peak, 21 N·m rated, {CURRENT_LIMIT} A);\n\
         - **repeatability**: the standard deviation of the build stroke across the strokes of a run, mm (`strokes_10`);\n\
         - **failures**: runs whose cushion caught up with the rising slide during the return, or lost contact before \
         BDC; **fallbacks**: samples with `solver_status` = {FALLBACK_STATUS}, summed over the seeds.\n",
        STANDBY_POSITION * 1e3,
        floor()
    )
}

/// The stroke table, with a header row of the targets.
pub fn markdown(summaries: &[Summary], command: &str) -> String {
    let mut md = String::new();
    let seeds = summaries.first().map_or(0, |s| s.seeds);
    let _ = writeln!(md, "Produced by `{command}`: each row is the mean ± standard deviation over {seeds} noise seeds.\n");
    md.push_str(&definitions());
    md.push('\n');
    let _ = writeln!(
        md,
        "| scenario | strategy | strokes | hit kN/ms | impact % | build mm | profile mean % | profile max % | lock drift mm | rising force % | return s | energy % | torque N·m | current A | repeatability mm | failures | fallbacks |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let _ = writeln!(
        md,
        "| *target* | | | pre ≤ {}× without | ≤ {} | ≤ {:.2} ({}× floor) | ≤ {} | ≤ {} | ≤ {} | ≤ {} | | ≥ {} | ≤ {PEAK_TORQUE_LIMIT} | ≤ {CURRENT_LIMIT} | ≤ {} | 0 | 0 |",
        target::HIT_RATIO,
        target::IMPACT_PEAK,
        target::BUILD_RATIO * floor(),
        target::BUILD_RATIO,
        target::PROFILE_MEAN,
        target::PROFILE_MAX,
        target::LOCK_DRIFT,
        target::RISING_FORCE,
        target::ENERGY,
        target::REPEATABILITY,
    );
    for s in summaries {
        let strokes = if s.complete == s.strokes { s.strokes.to_string() } else { format!("{} ({} complete)", s.strokes, s.complete) };
        let _ = writeln!(
            md,
            "| {} | {} | {strokes} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.scenario,
            s.strategy,
            show(&s.hit, 2),
            show(&s.impact_peak, 2),
            show(&s.build_stroke, 2),
            show(&s.profile_error_mean, 2),
            show(&s.profile_error_max, 2),
            show(&s.lock_drift, 3),
            show(&s.rising_force_share, 1),
            show(&s.return_time, 2),
            show(&s.energy_share, 0),
            show(&s.peak_torque, 1),
            show(&s.peak_current, 1),
            show(&s.repeatability, 3),
            s.failures,
            s.fallbacks,
        );
    }
    md
}

/// One target of one strategy: the worst value over the scenarios and seeds it applies
/// to, and whether it is met.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub text: String,
    pub pass: bool,
}

/// The targets of every strategy that ran, each checked on its worst run (a target holds
/// only if it holds in every stroke scenario and seed it applies to); NaN (no value where
/// one was due) fails.
pub fn targets(runs: &[Run]) -> Vec<(String, Vec<(&'static str, Check)>)> {
    let mut strategies: Vec<&str> = Vec::new();
    for r in runs {
        if !strategies.contains(&r.strategy.as_str()) {
            strategies.push(r.strategy.as_str());
        }
    }
    strategies
        .into_iter()
        .map(|strategy| {
            let mine: Vec<&Run> = runs.iter().filter(|r| r.strategy == strategy && r.stroke.strokes > 0).collect();
            let worst = |f: fn(&StrokeMetrics) -> f64, largest: bool| -> f64 {
                let values: Vec<f64> = mine.iter().map(|r| f(&r.stroke)).filter(|v| !v.is_nan()).collect();
                if values.is_empty() {
                    f64::NAN
                } else if largest {
                    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                } else {
                    values.iter().copied().fold(f64::INFINITY, f64::min)
                }
            };
            let at_most = |v: f64, limit: f64, unit: &str, decimals: usize| Check { text: format!("{v:.decimals$} {unit}"), pass: v <= limit };
            let (without, with) = target::HIT_PAIR;
            let hit_of = |scenario: &str| {
                let v: Vec<f64> = mine.iter().filter(|r| r.scenario == scenario).map(|r| r.stroke.hit).collect();
                v.iter().sum::<f64>() / v.len() as f64
            };
            let ratio = hit_of(with) / hit_of(without);
            let fallbacks: usize = mine.iter().map(|r| r.metrics.fallbacks).sum();
            let failures = mine.iter().filter(|r| r.stroke.caught_up || r.stroke.lost_contact).count();
            let torque = worst(|m| m.peak_torque, true);
            let current = worst(|m| m.peak_current, true);
            let build = worst(|m| m.build_stroke, true);
            let energy = worst(|m| m.energy_share, false);
            let checks = vec![
                ("impact peak", at_most(worst(|m| m.impact_peak, true), target::IMPACT_PEAK, "%", 2)),
                ("hit with / without pre-acceleration", at_most(ratio, target::HIT_RATIO, "×", 2)),
                ("profile error mean", at_most(worst(|m| m.profile_error_mean, true), target::PROFILE_MEAN, "%", 2)),
                ("profile error max", at_most(worst(|m| m.profile_error_max, true), target::PROFILE_MAX, "%", 2)),
                ("build stroke / floor", at_most(build / floor(), target::BUILD_RATIO, "×", 2)),
                ("lock drift", at_most(worst(|m| m.lock_drift, true), target::LOCK_DRIFT, "mm", 3)),
                ("force while rising", at_most(worst(|m| m.rising_force_share, true), target::RISING_FORCE, "%", 1)),
                ("repeatability", at_most(worst(|m| m.repeatability, true), target::REPEATABILITY, "mm", 3)),
                ("energy returned", Check { text: format!("{energy:.0} %"), pass: energy >= target::ENERGY }),
                ("peak torque", at_most(torque, PEAK_TORQUE_LIMIT, "N·m", 1)),
                ("peak current", at_most(current, CURRENT_LIMIT, "A", 1)),
                ("failures (caught up, contact lost)", Check { text: failures.to_string(), pass: failures == 0 }),
                ("fallbacks", Check { text: fallbacks.to_string(), pass: fallbacks == 0 }),
            ];
            (strategy.to_owned(), checks)
        })
        .collect()
}

/// The targets table: one row per target, one column per strategy; ✓ met, ✗ not.
pub fn targets_markdown(rows: &[(String, Vec<(&'static str, Check)>)]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "### Targets of issue 17, per strategy: the worst run over the stroke scenarios and seeds\n\n\
         The hit ratio compares the mean hits of `{}` and `{}`; the build stroke is against the floor of {:.2} mm; ✓ = met in \
         every run it applies to.\n",
        target::HIT_PAIR.1,
        target::HIT_PAIR.0,
        floor()
    );
    let _ = write!(md, "| target |");
    for (strategy, _) in rows {
        let _ = write!(md, " {strategy} |");
    }
    let _ = write!(md, "\n|---|");
    for _ in rows {
        md.push_str("---|");
    }
    md.push('\n');
    if let Some((_, first)) = rows.first() {
        for (i, (name, _)) in first.iter().enumerate() {
            let _ = write!(md, "| {name} |");
            for (_, checks) in rows {
                let c = &checks[i].1;
                let _ = write!(md, " {} {} |", c.text, if c.pass { "✓" } else { "✗" });
            }
            md.push('\n');
        }
    }
    md
}

/// The stroke plot of `scenario` (noise seed `seed`): the pressure of every strategy
/// against the profile, the slide's and the cushion's positions, the phase, the motor
/// torque against its peak limit, and the energies, for `strategy` where one line says
/// it best.
pub fn plot_stroke(runs: &[Run], scenario: &str, strategy: &str, seed: u32, path: &Path) -> Result<PlotOutcome> {
    let chosen: Vec<&Run> =
        runs.iter().filter(|r| r.scenario == scenario && r.seed == i64::from(seed) && STRATEGIES.contains(&r.strategy.as_str())).collect();
    let Some(main) = chosen.iter().find(|r| r.strategy == strategy).or(chosen.first()) else {
        anyhow::bail!("no run of {scenario} with seed {seed} to plot");
    };
    let t = main.result.time();
    let line = |run: &Run, column: &str, scale: f64, label: &str| -> Series {
        let y = run.result.column(column).unwrap_or_default();
        Series { label: label.to_owned(), points: run.result.time().into_iter().zip(y.into_iter().map(|v| v * scale)).collect() }
    };
    let mut pressure: Vec<Series> = chosen.iter().map(|r| line(r, "plant.pressure", 1.0, &r.strategy)).collect();
    let reference = eval::metrics::align_reference(&main.result.column("controller.pressure_reference").unwrap_or_default());
    pressure.push(Series { label: format!("profile ({})", main.strategy), points: t.iter().copied().zip(reference).collect() });
    let mut torque: Vec<Series> = chosen.iter().map(|r| line(r, "plant.motor_torque", 1.0, &r.strategy)).collect();
    let (t0, t1) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0));
    // One line round the band (the palette has five colours: four strategies and the limit).
    torque.push(Series {
        label: format!("±{PEAK_TORQUE_LIMIT} N·m peak"),
        points: vec![(t0, PEAK_TORQUE_LIMIT), (t1, PEAK_TORQUE_LIMIT), (t1, -PEAK_TORQUE_LIMIT), (t0, -PEAK_TORQUE_LIMIT)],
    });
    let work = main.result.column("plant.mechanical_work").unwrap_or_default();
    let returned: Vec<f64> = main.result.column("plant.electrical_energy").unwrap_or_default().iter().map(|e| -e / 1e3).collect();
    let panels = vec![
        Panel { title: format!("{scenario} (seed {seed}): cushion pressure and the profile [bar]"), series: pressure },
        Panel {
            title: format!("positions, downward positive [mm] ({})", main.strategy),
            series: vec![
                line(main, "plant.slide_position", 1e3, "slide"),
                line(main, "plant.position", 1e3, "cushion"),
            ],
        },
        Panel {
            title: "cycle_phase (1 standby, 2 pre-acceleration, 3 draw, 4 lock, 5 return)".into(),
            series: chosen.iter().map(|r| line(r, "controller.cycle_phase", 1.0, &r.strategy)).collect(),
        },
        Panel { title: "motor torque [N·m]".into(), series: torque },
        Panel {
            title: format!("energy [kJ] ({}): the slide's work and what the drive returned", main.strategy),
            series: vec![
                Series { label: "slide work W_mech".into(), points: t.iter().copied().zip(work.iter().map(|w| w / 1e3)).collect() },
                Series { label: "returned −E_el".into(), points: t.iter().copied().zip(returned).collect() },
            ],
        },
    ];
    plot_panels(path, &panels, "time [s]")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The floor of the stroke scenarios: 70 bar over β_e A_p / V_1 at 10 mm,
    /// V_1 = 1e-4 + 3.436e-3 · 0.19 m³: 7e6 · 7.528e-4 / 2.749e6 m = 1.917 mm.
    #[test]
    fn the_floor_of_the_stroke_scenarios() {
        assert!((floor() - 1.917).abs() < 1e-3, "{}", floor());
    }

    fn run(scenario: &str, strategy: &str, seed: i64, stroke: StrokeMetrics) -> Run {
        Run {
            scenario: scenario.into(),
            strategy: strategy.into(),
            seed,
            metrics: Default::default(),
            stroke,
            fitness: 0.0,
            step: Default::default(),
            step_metrics: Default::default(),
            step_fitness: 0.0,
            check: Default::default(),
            result: cosim::SimulationResult::new(Vec::new()),
        }
    }

    /// The targets take the worst run; the hit ratio is of the two impact scenarios'
    /// mean hits (1.0 against 3.0 and 2.0 against 3.0: 1.5 / 3 = 0.5, met); a metric no run
    /// has (the repeatability without `strokes_10`) fails; an energy share is the smallest.
    #[test]
    fn the_targets_take_the_worst_run_and_the_hit_ratio_of_the_impacts() {
        let good = StrokeMetrics {
            strokes: 1,
            complete: 1,
            hit: 3.0,
            impact_peak: 1.0,
            build_stroke: 2.0,
            profile_error_mean: 0.5,
            profile_error_max: 2.0,
            lock_drift: 0.1,
            rising_force_share: 1.0,
            energy_share: 80.0,
            peak_torque: 40.0,
            peak_current: 30.0,
            repeatability: f64::NAN,
            ..StrokeMetrics::none()
        };
        let runs = vec![
            run("impact_40", "mpc", 1, good),
            run("impact_40", "mpc", 2, good),
            run("impact_40_pre", "mpc", 1, StrokeMetrics { hit: 1.0, ..good }),
            run("impact_40_pre", "mpc", 2, StrokeMetrics { hit: 2.0, ..good }),
            run("stroke_crank", "mpc", 1, StrokeMetrics { impact_peak: 3.5, energy_share: 65.0, ..good }),
        ];
        let rows = targets(&runs);
        assert_eq!(rows.len(), 1);
        let check = |name: &str| rows[0].1.iter().find(|(n, _)| *n == name).unwrap().1.clone();
        assert_eq!(check("hit with / without pre-acceleration"), Check { text: "0.50 ×".into(), pass: true });
        assert_eq!(check("impact peak"), Check { text: "3.50 %".into(), pass: false });
        assert_eq!(check("energy returned"), Check { text: "65 %".into(), pass: false });
        assert!(!check("repeatability").pass, "no run measured it");
        // 2 mm over the floor of 1.917 mm: 1.04×.
        assert_eq!(check("build stroke / floor"), Check { text: "1.04 ×".into(), pass: true });
        assert!(check("peak torque").pass && check("fallbacks").pass);
        let md = targets_markdown(&rows);
        assert!(md.contains("| impact peak | 3.50 % ✗ |"), "{md}");
    }

    /// A summary of a metric that does not apply shows a dash, not "never".
    #[test]
    fn metrics_that_do_not_apply_show_a_dash() {
        assert_eq!(show(&Stat::of(&[f64::NAN, f64::NAN]), 2), "–");
        assert_eq!(show(&Stat::of(&[1.0, 3.0]), 1), "2.0 ± 1.4");
    }
}
