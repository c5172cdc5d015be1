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

use anyhow::{Context, Result, anyhow};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Deserializer, Serialize};

use crate::metrics::Metrics;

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

/// One draw of plant variations: factors on the nominal values, and a noise seed. It
/// serializes as the study's design columns name the factors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Variation {
    /// Factor on the nominal bulk modulus.
    #[serde(rename = "bulk_modulus_factor")]
    pub bulk_modulus: f64,
    /// Factor on the nominal leakage coefficient.
    #[serde(rename = "leakage_factor")]
    pub leakage: f64,
    /// Factor on the nominal Coulomb and static friction.
    #[serde(rename = "friction_factor")]
    pub friction: f64,
    /// Factor on the nominal moving mass.
    #[serde(rename = "mass_factor")]
    pub mass: f64,
    /// Factor on the nominal pressure and position noise.
    #[serde(rename = "noise_factor")]
    pub noise: f64,
    /// The noise seed: a run's `seed`, not a design column.
    #[serde(skip)]
    pub noise_seed: u32,
}

/// A study run's design columns (`batch montecarlo-design`'s `design`): its sample and
/// its variation's factors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Design {
    /// The sample's index in [`sample`]'s list.
    pub sample: usize,
    /// The sample's factors.
    #[serde(flatten)]
    pub variation: Variation,
}

/// The Monte Carlo report's plot: a metric of the result lines over two design columns.
pub const PLOT: (&str, [&str; 2]) = ("step_overshoot", ["bulk_modulus_factor", "leakage_factor"]);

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

/// What one run showed. A NaN is written as `null` and read back as NaN; the list of
/// non-finite signals is read back from a list or from the comma-joined text a table
/// column holds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Recorded signals that hold a NaN (or an infinity).
    #[serde(deserialize_with = "list_or_text")]
    pub non_finite: Vec<String>,
    /// Samples with the command outside [SPEED_MIN, SPEED_MAX].
    pub command_out_of_range: usize,
    /// Samples whose command changed by more than RATE_LIMIT.
    pub rate_violations: usize,
    /// Largest change of the command between two samples, rpm.
    #[serde(deserialize_with = "nan_or_number")]
    pub max_rate: f64,
    /// Highest true load pressure, bar.
    #[serde(deserialize_with = "nan_or_number")]
    pub max_pressure: f64,
    /// The run's relief bound, bar.
    #[serde(deserialize_with = "nan_or_number")]
    pub pressure_bound: f64,
    /// Overshoot over the reference after the step, %.
    #[serde(deserialize_with = "nan_or_number")]
    pub overshoot: f64,
    /// Build time to 97.5 % of the reference, s (NaN if never built).
    #[serde(deserialize_with = "nan_or_number")]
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

/// A float that may be `null` (NaN, as serde_json writes it).
fn nan_or_number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A list of names, or the same names joined by commas (empty: none).
fn list_or_text<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Names {
        List(Vec<String>),
        Text(String),
    }
    Ok(match Names::deserialize(d)? {
        Names::List(l) => l,
        Names::Text(t) if t.is_empty() => Vec::new(),
        Names::Text(t) => t.split(',').map(str::to_owned).collect(),
    })
}

/// Check one finished run (a result recorded at the controller's sample time) whose
/// SPEC §4 step metrics are `step`.
pub fn check(result: &cosim::SimulationResult, step: &Metrics, nominal: &Nominal) -> Result<Check> {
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
    Ok(Check {
        non_finite,
        command_out_of_range,
        rate_violations,
        max_rate,
        max_pressure,
        pressure_bound: relief_bound_bar(nominal, v_max, omega_min),
        overshoot: step.overshoot,
        build_time: step.build_time,
    })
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

    /// Checks read back from a result line: NaN from `null`, the signal list from a list
    /// or from a table's comma-joined text; the `violations` count is ignored.
    #[test]
    fn checks_read_back_from_lines_and_table_rows() {
        let c: Check = serde_json::from_str(
            r#"{"non_finite": "plant.pressure,plant.position", "command_out_of_range": 2, "rate_violations": 0, "max_rate": 99.5,
                "max_pressure": 201.0, "pressure_bound": 250.2, "overshoot": 1.5, "build_time": null, "violations": 4}"#,
        )
        .unwrap();
        assert_eq!(c.non_finite, ["plant.pressure", "plant.position"]);
        assert_eq!((c.command_out_of_range, c.max_rate), (2, 99.5));
        assert!(c.build_time.is_nan());
        let back: Check = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back.non_finite, c.non_finite);
        let none: Check = serde_json::from_str(&serde_json::to_string(&Check::default()).unwrap().replace("[]", "\"\"")).unwrap();
        assert!(none.non_finite.is_empty());
    }

    /// The ripple peak constant is π / (2N sin(π/2N)) for N = 9.
    #[test]
    fn the_ripple_peak_of_nine_pistons() {
        let n = 9.0;
        let exact = std::f64::consts::PI / (2.0 * n * (std::f64::consts::PI / (2.0 * n)).sin());
        assert!((RIPPLE_PEAK - exact).abs() < 1e-7, "{exact}");
    }
}
