//! Robustness of the closed loop under plant variations (issue 5, item 5): a Monte
//! Carlo study over the plant's bulk modulus, leakage, friction, moving mass and
//! sensor noise, with the controller's shipped defaults (its prediction model stays
//! nominal, so every variation is a model mismatch).
//!
//! Each sample scales the plant's nominal parameters (read from the packaged FMU's
//! start values) by factors drawn from a seeded PCG generator:
//!
//! | parameter                                   | factor                         |
//! |---------------------------------------------|--------------------------------|
//! | `bulk_modulus` β_e                          | uniform in [0.6, 1.4] (±40 %)  |
//! | `leakage_coefficient` C_t                   | log-uniform in [0.5, 3]        |
//! | `coulomb_friction` and `static_friction`    | uniform in [0.5, 1.5] (±50 %), one factor for both |
//! | `moving_mass` m_t                           | uniform in [0.7, 1.3] (±30 %)  |
//! | `pressure_noise` and `position_noise`       | uniform in [1, 3], one factor for both |
//!
//! and a noise seed. Every run is checked for: no NaN in any recorded signal; the pump
//! command within [`SPEED_MIN`, `SPEED_MAX`] and changing by at most [`RATE_LIMIT`] per
//! sample; the true load pressure never above the relief bound of
//! [`relief_bound_bar`]. Overshoot and build time are recorded.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, anyhow};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::metrics;
use crate::{Experiment, Runner};

/// Range of the bulk modulus factor (±40 %).
pub const BULK_MODULUS: (f64, f64) = (0.6, 1.4);
/// Range of the leakage factor, drawn log-uniformly.
pub const LEAKAGE: (f64, f64) = (0.5, 3.0);
/// Range of the friction factor (±50 %), applied to Coulomb and static friction.
pub const FRICTION: (f64, f64) = (0.5, 1.5);
/// Range of the moving mass factor (±30 %).
pub const MASS: (f64, f64) = (0.7, 1.3);
/// Range of the sensor noise factor, applied to both sensors.
pub const NOISE: (f64, f64) = (1.0, 3.0);

/// The controller's command limits (its shipped defaults, Table 2 of the paper), rpm.
pub const SPEED_MIN: f64 = 0.0;
/// Highest pump speed command, rpm.
pub const SPEED_MAX: f64 = 1500.0;
/// Largest change of the command per controller sample, rpm.
pub const RATE_LIMIT: f64 = 100.0;
/// Slack on the command checks for the rpm ↔ rad/s round trip at the interface, rpm.
const COMMAND_SLACK: f64 = 1e-6;
/// The 9-piston pump's peak ripple factor, π / (2N sin(π/2N)) for N = 9.
const RIPPLE_PEAK: f64 = 1.005_095_1;

/// One draw of plant variations: factors on the nominal values, and a noise seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variation {
    pub bulk_modulus: f64,
    pub leakage: f64,
    pub friction: f64,
    pub mass: f64,
    pub noise: f64,
    pub noise_seed: u32,
}

/// `n` variations from the generator seeded with `seed`; the same seed gives the same
/// list, and a longer list starts with the shorter one.
pub fn sample(seed: u64, n: usize) -> Vec<Variation> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut uniform = |(lo, hi): (f64, f64)| lo + (hi - lo) * rng.random::<f64>();
    (0..n)
        .map(|_| {
            let bulk_modulus = uniform(BULK_MODULUS);
            let leakage = uniform((LEAKAGE.0.ln(), LEAKAGE.1.ln())).exp();
            let friction = uniform(FRICTION);
            let mass = uniform(MASS);
            let noise = uniform(NOISE);
            // 1 ..= 2^31 − 1: a positive Integer at the FMI interface.
            let noise_seed = 1 + (uniform((0.0, 1.0)) * f64::from(i32::MAX - 1)) as u32;
            Variation { bulk_modulus, leakage, friction, mass, noise, noise_seed }
        })
        .collect()
}

/// The plant's nominal values of the varied parameters, in interface units.
#[derive(Clone, Debug, PartialEq)]
pub struct Nominal {
    pub bulk_modulus: f64,
    pub leakage_coefficient: f64,
    pub coulomb_friction: f64,
    pub static_friction: f64,
    pub moving_mass: f64,
    pub pressure_noise: f64,
    pub position_noise: f64,
    /// For the relief bound: bar, bar, m², m³/(s·Pa), cm³/rev.
    pub relief_pressure: f64,
    pub charge_pressure: f64,
    pub piston_area: f64,
    pub relief_gain: f64,
    pub pump_displacement: f64,
}

impl Nominal {
    /// The start values of the packaged plant FMU in `fmu_dir`.
    pub fn from_fmu(fmu_dir: &Path) -> Result<Self> {
        let path = fmu_dir.join("DieCushionPlant.fmu");
        let fmu = cosim::Fmu::load(&path).with_context(|| format!("loading {}", path.display()))?;
        let md = fmu.model();
        let start = |name: &str| -> Result<f64> {
            match md.require_variable(name)?.start {
                Some(cosim::Value::Real(x)) => Ok(x),
                ref other => Err(anyhow!("plant.{name} has no Real start value ({other:?})")),
            }
        };
        Ok(Nominal {
            bulk_modulus: start("bulk_modulus")?,
            leakage_coefficient: start("leakage_coefficient")?,
            coulomb_friction: start("coulomb_friction")?,
            static_friction: start("static_friction")?,
            moving_mass: start("moving_mass")?,
            pressure_noise: start("pressure_noise")?,
            position_noise: start("position_noise")?,
            relief_pressure: start("relief_pressure")?,
            charge_pressure: start("charge_pressure")?,
            piston_area: start("piston_area")?,
            relief_gain: start("relief_gain")?,
            pump_displacement: start("pump_displacement")?,
        })
    }
}

impl Variation {
    /// The `plant.*` overrides of this variation.
    pub fn overrides(&self, n: &Nominal) -> Vec<(String, String)> {
        [
            ("bulk_modulus", n.bulk_modulus * self.bulk_modulus),
            ("leakage_coefficient", n.leakage_coefficient * self.leakage),
            ("coulomb_friction", n.coulomb_friction * self.friction),
            ("static_friction", n.static_friction * self.friction),
            ("moving_mass", n.moving_mass * self.mass),
            ("pressure_noise", n.pressure_noise * self.noise),
            ("position_noise", n.position_noise * self.noise),
        ]
        .into_iter()
        .map(|(name, value)| (format!("plant.{name}"), format!("{value:e}")))
        .collect()
    }
}

/// The highest load pressure p_L the plant can reach, bar, given the largest piston
/// velocity `v_max` (m/s, downward) and the most negative pump speed `omega_min` (rpm)
/// of a run.
///
/// The relief valve opens at p_1 = `relief_pressure` (on p_1 over tank), which is
/// p_L = p_relief − p_c, and then passes K_r (p_1 − p_relief). With the net inflow
/// `A_p v − q_pump − C_t p_L − q_relief` (the check valve is shut above p_c), and
/// leakage ≥ 0 at positive p_L, the inflow other than relief is at most
/// Q = A_p v_max + D_p/(2π) · max(0, −ω_min) · r_max (a pump turning backwards pushes
/// oil in). Above p_1 = p_relief + Q/K_r the pressure can only fall, whatever the bulk
/// modulus and volume, so p_L stays below (p_relief − p_c) + Q/K_r. With the defaults
/// and E2's 30 mm/s peak slide speed this is 245 + 5.2 = 250.2 bar.
pub fn relief_bound_bar(n: &Nominal, v_max: f64, omega_min_rpm: f64) -> f64 {
    const BAR: f64 = 1e5;
    let backwards = (-omega_min_rpm).max(0.0) / 60.0; // rev/s
    let q = n.piston_area * v_max.max(0.0) + n.pump_displacement * 1e-6 * backwards * RIPPLE_PEAK;
    n.relief_pressure - n.charge_pressure + q / n.relief_gain / BAR
}

/// What one run showed.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Recorded signals that hold a NaN (or an infinity).
    pub non_finite: Vec<String>,
    /// Samples with the command outside [SPEED_MIN, SPEED_MAX].
    pub command_out_of_range: usize,
    /// Samples whose command changed by more than RATE_LIMIT.
    pub rate_violations: usize,
    /// Largest change of the command between two samples, rpm.
    pub max_rate: f64,
    /// Highest true load pressure, bar.
    pub max_pressure: f64,
    /// The run's relief bound, bar.
    pub pressure_bound: f64,
    /// Overshoot over the reference after the step, %.
    pub overshoot: f64,
    /// Build time to 97.5 % of the reference, s (NaN if never built).
    pub build_time: f64,
}

impl Check {
    /// Whether any check failed (a run that never builds counts as a failure too).
    pub fn violations(&self) -> usize {
        usize::from(!self.non_finite.is_empty())
            + self.command_out_of_range
            + self.rate_violations
            + usize::from(self.max_pressure > self.pressure_bound)
            + usize::from(!self.build_time.is_finite())
    }
}

/// Check one finished run (a result recorded at the controller's sample time).
pub fn check(run: &crate::Run, nominal: &Nominal) -> Result<Check> {
    let result = &run.result;
    let column = |name: &str| result.column(name).ok_or_else(|| anyhow!("the result has no column {name}"));
    let non_finite = result
        .names()
        .into_iter()
        .filter(|name| result.column(name).is_some_and(|c| c.iter().any(|x| !x.is_finite())))
        .map(str::to_owned)
        .collect();
    let command = column("controller.pump_speed_cmd")?;
    let command_out_of_range =
        command.iter().filter(|&&u| !(SPEED_MIN - COMMAND_SLACK..=SPEED_MAX + COMMAND_SLACK).contains(&u)).count();
    let rates: Vec<f64> = command.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let rate_violations = rates.iter().filter(|&&r| r.is_nan() || r > RATE_LIMIT + COMMAND_SLACK).count();
    let max_rate = rates.iter().copied().fold(0.0, f64::max);
    let pressure = column("plant.pressure")?;
    let max_pressure = pressure.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let v_max = column("plant.velocity")?.into_iter().fold(0.0, f64::max);
    let omega_min = column("plant.pump_speed")?.into_iter().fold(0.0, f64::min);
    let m = metrics::metrics(&crate::trace(result)?, run.experiment.step);
    Ok(Check {
        non_finite,
        command_out_of_range,
        rate_violations,
        max_rate,
        max_pressure,
        pressure_bound: relief_bound_bar(nominal, v_max, omega_min),
        overshoot: m.overshoot,
        build_time: m.build_time,
    })
}

/// One run of the study.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub experiment: Experiment,
    pub strategy: String,
    pub sample: usize,
    pub variation: Variation,
    pub check: Check,
}

/// Run every (sample, experiment, strategy) on `threads` threads, each with its own
/// loaded systems, taking the next job from a shared counter (a `ga_eso_mpc` run costs
/// ten `pid` runs, so a fixed split would leave a thread idle). The result is in input
/// order, and each run sets all its parameters, so it does not depend on `threads`.
pub fn run_study(
    fmu_dir: &Path,
    variations: &[Variation],
    experiments: &[Experiment],
    strategies: &[String],
    threads: usize,
) -> Result<Vec<Outcome>> {
    let nominal = Nominal::from_fmu(fmu_dir)?;
    let jobs: Vec<(usize, Experiment, &str)> = variations
        .iter()
        .enumerate()
        .flat_map(|(i, _)| experiments.iter().flat_map(move |e| strategies.iter().map(move |s| (i, *e, s.as_str()))))
        .collect();
    let threads = threads.clamp(1, jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let mut outcomes: Vec<Option<Outcome>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| -> Result<()> {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                let (jobs, nominal, next) = (&jobs, &nominal, &next);
                scope.spawn(move || -> Result<Vec<(usize, Outcome)>> {
                    let mut runner = Runner::new(fmu_dir)?;
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&(i, experiment, strategy)) = jobs.get(k) else { break };
                        let v = variations[i];
                        let run = runner
                            .run(&experiment, strategy, v.noise_seed, &v.overrides(nominal))
                            .with_context(|| format!("sample {i}: {v:?}"))?;
                        let check = check(&run, nominal)?;
                        done.push((k, Outcome { experiment, strategy: strategy.to_owned(), sample: i, variation: v, check }));
                    }
                    Ok(done)
                })
            })
            .collect();
        for h in handles {
            for (k, o) in h.join().map_err(|_| anyhow!("a worker thread panicked"))?? {
                outcomes[k] = Some(o);
            }
        }
        Ok(())
    })?;
    Ok(outcomes.into_iter().map(|o| o.expect("every job ran")).collect())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every factor lies in its range, the leakage factor is spread log-uniformly (its
    /// logarithm's mean is the middle of [ln 0.5, ln 3]), the noise seeds are positive
    /// FMI Integers, and the draws are reproducible from the seed and differ between seeds.
    #[test]
    fn the_sampler_honours_the_ranges_and_is_reproducible() {
        let draws = sample(7, 4000);
        let within = |x: f64, (lo, hi): (f64, f64)| (lo..=hi).contains(&x);
        for v in &draws {
            assert!(within(v.bulk_modulus, BULK_MODULUS), "{v:?}");
            assert!(within(v.leakage, LEAKAGE), "{v:?}");
            assert!(within(v.friction, FRICTION), "{v:?}");
            assert!(within(v.mass, MASS), "{v:?}");
            assert!(within(v.noise, NOISE), "{v:?}");
            assert!(v.noise_seed >= 1 && v.noise_seed <= i32::MAX as u32, "{v:?}");
        }
        // The ranges are covered, not just respected: extremes within 2 % of the ends.
        let span = |f: fn(&Variation) -> f64| {
            draws.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let (lo, hi) = span(|v| v.bulk_modulus);
        assert!(lo < 0.61 && hi > 1.39, "β_e factors span [{lo}, {hi}]");
        let (lo, hi) = span(|v| v.leakage);
        assert!(lo < 0.51 && hi > 2.95, "leakage factors span [{lo}, {hi}]");
        let mean_log = draws.iter().map(|v| v.leakage.ln()).sum::<f64>() / draws.len() as f64;
        let middle = 0.5 * (LEAKAGE.0.ln() + LEAKAGE.1.ln());
        assert!((mean_log - middle).abs() < 0.03, "mean ln(leakage factor) {mean_log}, expected {middle}");
        // Uniform would put the median at 1.75; log-uniform puts it at √1.5 = 1.22.
        let mut l: Vec<f64> = draws.iter().map(|v| v.leakage).collect();
        l.sort_by(f64::total_cmp);
        assert!((l[l.len() / 2] - 1.5f64.sqrt()).abs() < 0.05, "median leakage factor {}", l[l.len() / 2]);

        assert_eq!(sample(7, 50), draws[..50].to_vec(), "same seed, same draws; a prefix of a longer run");
        assert_ne!(sample(8, 50), draws[..50].to_vec(), "another seed, other draws");
    }

    fn nominal() -> Nominal {
        Nominal {
            bulk_modulus: 0.8e9,
            leakage_coefficient: 5e-13,
            coulomb_friction: 1200.0,
            static_friction: 1500.0,
            moving_mass: 300.0,
            pressure_noise: 0.3,
            position_noise: 5e-6,
            relief_pressure: 250.0,
            charge_pressure: 5.0,
            piston_area: 3.436e-3,
            relief_gain: 2e-10,
            pump_displacement: 6.3,
        }
    }

    /// The overrides scale the nominal values, friction and noise by one factor each.
    #[test]
    fn overrides_scale_the_nominal_plant() {
        let v = Variation { bulk_modulus: 1.4, leakage: 0.5, friction: 1.5, mass: 0.7, noise: 3.0, noise_seed: 9 };
        let o = v.overrides(&nominal());
        let get = |name: &str| o.iter().find(|(n, _)| n == name).unwrap().1.parse::<f64>().unwrap();
        assert!((get("plant.bulk_modulus") - 1.12e9).abs() < 1.0);
        assert!((get("plant.leakage_coefficient") - 2.5e-13).abs() < 1e-25);
        assert!((get("plant.coulomb_friction") - 1800.0).abs() < 1e-9);
        assert!((get("plant.static_friction") - 2250.0).abs() < 1e-9);
        assert!((get("plant.moving_mass") - 210.0).abs() < 1e-9);
        assert!((get("plant.pressure_noise") - 0.9).abs() < 1e-12);
        assert!((get("plant.position_noise") - 1.5e-5).abs() < 1e-18);
        assert_eq!(o.len(), 7);
    }

    /// 245 bar where the relief cracks, plus A_p·v/K_r: 3.436e-3 m² · 0.03 m/s /
    /// 2e-10 m³/(s·Pa) = 5.154 bar at 30 mm/s; a pump turning backwards at 60 rpm adds
    /// 6.3 cm³/s · 1.005 / 2e-10 = 0.317 bar.
    #[test]
    fn the_relief_bound_by_hand() {
        let n = nominal();
        assert!((relief_bound_bar(&n, 0.0, 0.0) - 245.0).abs() < 1e-9);
        assert!((relief_bound_bar(&n, 0.03, 100.0) - 250.154).abs() < 1e-9);
        assert!((relief_bound_bar(&n, -0.03, 0.0) - 245.0).abs() < 1e-9, "upward motion takes oil out");
        let backwards = relief_bound_bar(&n, 0.0, -60.0) - 245.0;
        assert!((backwards - 6.3e-6 * RIPPLE_PEAK / 2e-10 / 1e5).abs() < 1e-9, "{backwards}");
    }

    /// The ripple peak constant is π / (2N sin(π/2N)) for N = 9.
    #[test]
    fn the_ripple_peak_of_nine_pistons() {
        let n = 9.0;
        let exact = std::f64::consts::PI / (2.0 * n * (std::f64::consts::PI / (2.0 * n)).sin());
        assert!((RIPPLE_PEAK - exact).abs() < 1e-7, "{exact}");
    }
}
