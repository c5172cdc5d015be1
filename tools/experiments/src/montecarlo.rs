//! The Monte Carlo robustness study as a report: its runs on the evaluator's pool, the
//! worst cases per experiment and strategy, and the markdown. The variations, the
//! nominal plant and the checks of each run are `eval::montecarlo`'s (re-exported here).

use std::path::Path;

use anyhow::{Context, Result};

pub use eval::montecarlo::*;
use eval::{Experiment, Request};

/// One run of the study.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub experiment: Experiment,
    pub strategy: String,
    pub sample: usize,
    pub variation: Variation,
    pub check: Check,
}

/// Run every (sample, experiment, strategy) on the evaluator's pool of `threads`
/// threads. The result is in input order, and each run sets all its parameters, so it
/// does not depend on `threads`.
pub fn run_study(
    fmu_dir: &Path,
    variations: &[Variation],
    experiments: &[Experiment],
    strategies: &[String],
    threads: usize,
) -> Result<Vec<Outcome>> {
    let nominal = Nominal::from_fmu(fmu_dir)?;
    let jobs: Vec<(usize, Experiment, &str)> = (0..variations.len())
        .flat_map(|i| experiments.iter().flat_map(move |e| strategies.iter().map(move |s| (i, *e, s.as_str()))))
        .collect();
    let pool = eval::Pool::new(fmu_dir, threads.clamp(1, jobs.len().max(1)))?;
    pool.map(&jobs, |runner, &(i, experiment, strategy)| {
        let v = variations[i];
        let run = runner
            .run(&Request::new(experiment.id, strategy, v.noise_seed.into(), &v.overrides(&nominal)))
            .with_context(|| format!("sample {i}: {v:?}"))?;
        Ok(Outcome { experiment, strategy: strategy.to_owned(), sample: i, variation: v, check: run.check })
    })
    .into_iter()
    .collect()
}

/// The worst cases of one strategy on one experiment.
#[derive(Clone, Debug)]
pub struct Summary {
    pub experiment: &'static str,
    pub strategy: String,
    pub runs: usize,
    /// Worst overshoot, % (and its sample).
    pub worst_overshoot: (f64, usize),
    /// Worst build time, s (and its sample); NaN if some run never built.
    pub worst_build_time: (f64, usize),
    /// Highest true pressure of all runs, bar, and the lowest relief bound.
    pub max_pressure: f64,
    pub min_bound: f64,
    /// Largest command change per sample, rpm.
    pub max_rate: f64,
    /// Runs with a NaN, a command out of range, a rate above the limit, a pressure
    /// above the relief bound, or no build at all.
    pub nan_runs: usize,
    pub command_runs: usize,
    pub rate_runs: usize,
    pub pressure_runs: usize,
    pub unbuilt_runs: usize,
}

/// Summaries per (experiment, strategy), in the order they first appear.
pub fn summarize(outcomes: &[Outcome]) -> Vec<Summary> {
    let mut keys: Vec<(&'static str, String)> = Vec::new();
    for o in outcomes {
        let key = (o.experiment.id, o.strategy.clone());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.into_iter()
        .map(|(experiment, strategy)| {
            let runs: Vec<&Outcome> =
                outcomes.iter().filter(|o| o.experiment.id == experiment && o.strategy == strategy).collect();
            let worst = |f: &dyn Fn(&Check) -> f64| {
                runs.iter().fold((f64::NEG_INFINITY, 0), |(w, i), o| {
                    let x = f(&o.check);
                    // A NaN (never built) is the worst build time of all.
                    if x.is_nan() || w.is_nan() {
                        if w.is_nan() { (w, i) } else { (x, o.sample) }
                    } else if x > w {
                        (x, o.sample)
                    } else {
                        (w, i)
                    }
                })
            };
            Summary {
                experiment,
                runs: runs.len(),
                worst_overshoot: worst(&|c| c.overshoot),
                worst_build_time: worst(&|c| c.build_time),
                max_pressure: runs.iter().map(|o| o.check.max_pressure).fold(f64::NEG_INFINITY, f64::max),
                min_bound: runs.iter().map(|o| o.check.pressure_bound).fold(f64::INFINITY, f64::min),
                max_rate: runs.iter().map(|o| o.check.max_rate).fold(0.0, f64::max),
                nan_runs: runs.iter().filter(|o| !o.check.non_finite.is_empty()).count(),
                command_runs: runs.iter().filter(|o| o.check.command_out_of_range > 0).count(),
                rate_runs: runs.iter().filter(|o| o.check.rate_violations > 0).count(),
                pressure_runs: runs.iter().filter(|o| o.check.max_pressure > o.check.pressure_bound).count(),
                unbuilt_runs: runs.iter().filter(|o| !o.check.build_time.is_finite()).count(),
                strategy,
            }
        })
        .collect()
}

/// The report: the ranges, the table, the worst samples, and the command.
pub fn markdown(summaries: &[Summary], outcomes: &[Outcome], nominal: &Nominal, command: &str, seed: u64) -> String {
    let samples = outcomes.iter().map(|o| o.sample).max().map_or(0, |m| m + 1);
    let mut md = String::new();
    md.push_str("# Monte Carlo robustness study\n\n");
    md.push_str(&format!("Produced by `{command}`.\n\n"));
    md.push_str(&format!(
        "{samples} plant variations drawn from a PCG64 generator seeded with {seed}, each run on E1 and E2 with \
         the controller's shipped `ga_eso_mpc` and `pid` defaults (its prediction model stays nominal, so every \
         variation is a model mismatch). Each sample scales the plant's nominal values:\n\n"
    ));
    md.push_str("| parameter | nominal | factor |\n|---|---|---|\n");
    md.push_str(&format!("| `bulk_modulus` β_e | {:e} Pa | uniform {}–{} (±40 %) |\n", nominal.bulk_modulus, BULK_MODULUS.0, BULK_MODULUS.1));
    md.push_str(&format!(
        "| `leakage_coefficient` C_t | {:e} m³/(s·Pa) | log-uniform ×{}–×{} |\n",
        nominal.leakage_coefficient, LEAKAGE.0, LEAKAGE.1
    ));
    md.push_str(&format!(
        "| `coulomb_friction`, `static_friction` | {} N, {} N | uniform {}–{} (±50 %), one factor for both |\n",
        nominal.coulomb_friction, nominal.static_friction, FRICTION.0, FRICTION.1
    ));
    md.push_str(&format!("| `moving_mass` m_t | {} kg | uniform {}–{} (±30 %) |\n", nominal.moving_mass, MASS.0, MASS.1));
    md.push_str(&format!(
        "| `pressure_noise`, `position_noise` | {} bar, {:e} m | uniform ×{}–×{}, one factor for both |\n",
        nominal.pressure_noise, nominal.position_noise, NOISE.0, NOISE.1
    ));
    md.push_str("| `noise_seed` | | drawn per sample |\n\n");
    md.push_str(
        "Checked in every run, at every 1 ms sample: no NaN or infinity in any recorded signal; the pump command \
         within [0, 1500] rpm and changing by at most 100 rpm per sample; the true load pressure p_L below the \
         relief bound (below). A run that never reaches 97.5 % of the reference also counts as a violation.\n\n",
    );
    md.push_str(&format!(
        "**Relief bound.** The relief valve cracks at p_1 = {} bar over tank, i.e. p_L = {} − {} = {} bar, \
         and then passes K_r·(p_1 − p_relief) with K_r = {:e} m³/(s·Pa). Above p_L = {} bar + Q/K_r the net \
         flow into the chamber is negative (Q, the largest inflow besides the relief, is the displaced flow A_p·v_max \
         plus any backward pump flow; leakage only removes oil), so the pressure can only fall there, for any bulk \
         modulus and volume. Each run's bound uses its own largest recorded piston velocity and lowest pump speed: \
         {} bar + {:.2} bar at E1's 20 mm/s, + {:.2} bar at E2's 30 mm/s peak.\n\n",
        nominal.relief_pressure,
        nominal.relief_pressure,
        nominal.charge_pressure,
        nominal.relief_pressure - nominal.charge_pressure,
        nominal.relief_gain,
        nominal.relief_pressure - nominal.charge_pressure,
        nominal.relief_pressure - nominal.charge_pressure,
        relief_bound_bar(nominal, 0.02, 0.0) - (nominal.relief_pressure - nominal.charge_pressure),
        relief_bound_bar(nominal, 0.03, 0.0) - (nominal.relief_pressure - nominal.charge_pressure),
    ));
    md.push_str(
        "| experiment | strategy | runs | worst overshoot | worst build time | max p_L / lowest bound | max Δu per sample | \
         NaN | command out of range | rate > 100 rpm | p_L > bound | never built |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        md.push_str(&format!(
            "| {} | {} | {} | {:.2} % (sample {}) | {} (sample {}) | {:.1} / {:.1} bar | {:.1} rpm | {} | {} | {} | {} | {} |\n",
            s.experiment,
            s.strategy,
            s.runs,
            s.worst_overshoot.0,
            s.worst_overshoot.1,
            if s.worst_build_time.0.is_finite() { format!("{:.0} ms", s.worst_build_time.0 * 1e3) } else { "never".into() },
            s.worst_build_time.1,
            s.max_pressure,
            s.min_bound,
            s.max_rate,
            s.nan_runs,
            s.command_runs,
            s.rate_runs,
            s.pressure_runs,
            s.unbuilt_runs,
        ));
    }
    md.push_str("\nThe violation columns count runs. The worst samples:\n\n");
    md.push_str("| sample | β_e × | leakage × | friction × | mass × | noise × | noise seed |\n|---|---|---|---|---|---|---|\n");
    let mut worst: Vec<usize> = summaries.iter().flat_map(|s| [s.worst_overshoot.1, s.worst_build_time.1]).collect();
    worst.sort_unstable();
    worst.dedup();
    for i in worst {
        if let Some(o) = outcomes.iter().find(|o| o.sample == i) {
            let v = o.variation;
            md.push_str(&format!(
                "| {i} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |\n",
                v.bulk_modulus, v.leakage, v.friction, v.mass, v.noise, v.noise_seed
            ));
        }
    }
    md
}

