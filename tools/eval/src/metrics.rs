//! The metrics of SPEC §4, computed from a run's time series on the true pressure,
//! and the GA fitness of SPEC §5.

use anyhow::{Result, anyhow};
use serde::Serialize;

/// The signals every metric needs, one value per communication point: SPEC §4's step
/// metrics read the time, pressure, position, torque and power; the suite's the time,
/// pressure, reference, position, command, status and contact force.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Time, s.
    pub time: Vec<f64>,
    /// True cushion pressure, bar.
    pub pressure: Vec<f64>,
    /// The reference each instant's controller sample used, bar: the recorded
    /// `controller.pressure_reference` aligned by [`align_reference`].
    pub reference: Vec<f64>,
    /// Piston position, m.
    pub position: Vec<f64>,
    /// The controller's command `pump_speed_cmd`, rpm.
    pub command: Vec<f64>,
    /// `solver_status` ([`FALLBACK_STATUS`] = fallback after a solver failure).
    pub status: Vec<f64>,
    /// Slide–cushion contact force, N.
    pub contact: Vec<f64>,
    /// Motor torque, N·m.
    pub torque: Vec<f64>,
    /// Electrical power, W (negative = regenerating).
    pub power: Vec<f64>,
    /// Piston velocity, m/s (empty when not recorded).
    pub velocity: Vec<f64>,
    /// Motor current, A (empty when not recorded).
    pub current: Vec<f64>,
    /// The slide's position in the cushion's frame, m (SPEC §6; empty for a plant without it).
    pub slide_position: Vec<f64>,
    /// The controller's `cycle_phase` (SPEC §6; empty for a controller without it).
    pub cycle_phase: Vec<f64>,
    /// The slide's work on the cushion so far, J (empty for a plant without it).
    pub mechanical_work: Vec<f64>,
    /// The electrical energy so far, J (empty for a plant without it).
    pub electrical_energy: Vec<f64>,
}

impl Trace {
    /// The metrics' view of a result recorded with [`crate::RECORDED`].
    pub fn of(result: &cosim::SimulationResult) -> Result<Trace> {
        let column = |name: &str| result.column(name).ok_or_else(|| anyhow!("the result has no column {name}"));
        // The signals of SPEC §6, which older FMUs do not have: empty when not recorded.
        let optional = |name: &str| result.column(name).unwrap_or_default();
        Ok(Trace {
            time: result.time(),
            pressure: column("plant.pressure")?,
            reference: align_reference(&column("controller.pressure_reference")?),
            position: column("plant.position")?,
            command: column("controller.pump_speed_cmd")?,
            status: column("controller.solver_status")?,
            contact: column("plant.contact_force")?,
            torque: column("plant.motor_torque")?,
            power: column("plant.electrical_power")?,
            velocity: optional("plant.velocity"),
            current: optional("plant.motor_current"),
            slide_position: optional("plant.slide_position"),
            cycle_phase: optional("controller.cycle_phase"),
            mechanical_work: optional("plant.mechanical_work"),
            electrical_energy: optional("plant.electrical_energy"),
        })
    }
}

/// The reference step a run is judged against.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Step {
    /// Time of the step, s.
    pub time: f64,
    /// Reference after the step, bar.
    pub value: f64,
}

/// The metrics of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// (max p after the step − p_ref)/p_ref, %.
    pub overshoot: f64,
    /// From the step until p first reaches 0.975 p_ref, s (NaN if never).
    pub build_time: f64,
    /// Piston travel over the build time, mm (NaN if never built).
    pub build_stroke: f64,
    /// From the step until p stays within ±2.5 % of p_ref, s (NaN if it never stays).
    pub settling_time: f64,
    /// Mean |p − p_ref| over the last 0.5 s, bar.
    pub steady_error_mean: f64,
    /// Max |p − p_ref| over the last 0.5 s, bar.
    pub steady_error_max: f64,
    /// Largest |motor torque| over the run, N·m. Of the whole run, not of the step:
    /// `protocol::Record` writes it unprefixed, before the step, so it is not serialized here.
    #[serde(skip)]
    pub peak_torque: f64,
    /// Energy fed back by the motor, ∫ max(0, −P_el) dt over the run, J. Not serialized
    /// here, as [`Metrics::peak_torque`].
    #[serde(skip)]
    pub regenerated_energy: f64,
}

/// Fraction of the reference that counts as built (SPEC §4).
pub const BUILT: f64 = 0.975;
/// Half-width of the settling band, fraction of the reference.
pub const SETTLING_BAND: f64 = 0.025;
/// Length of the steady-state window at the end of a run, s.
pub const STEADY_WINDOW: f64 = 0.5;

/// The metrics of `trace` against `step`.
pub fn metrics(trace: &Trace, step: Step) -> Metrics {
    let t = &trace.time;
    let p = &trace.pressure;
    let r = step.value;
    let first = t.partition_point(|&ti| ti < step.time - 1e-9);
    let max_after = p[first..].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let built = (first..t.len()).find(|&i| p[i] >= BUILT * r);
    let (build_time, build_stroke) = match built {
        Some(i) => (t[i] - step.time, (trace.position[i] - trace.position[first]) * 1e3),
        None => (f64::NAN, f64::NAN),
    };
    let outside = (first..t.len()).rev().find(|&i| (p[i] - r).abs() > SETTLING_BAND * r);
    let settling_time = match outside {
        None => 0.0,
        Some(i) if i + 1 < t.len() => t[i + 1] - step.time,
        Some(_) => f64::NAN,
    };
    let end = t.last().copied().unwrap_or(0.0);
    let window: Vec<f64> = (0..t.len()).filter(|&i| t[i] >= end - STEADY_WINDOW - 1e-9).map(|i| (p[i] - r).abs()).collect();
    let regenerated_energy = t
        .windows(2)
        .zip(trace.power.windows(2))
        .map(|(tt, pp)| 0.5 * (tt[1] - tt[0]) * ((-pp[0]).max(0.0) + (-pp[1]).max(0.0)))
        .sum();
    Metrics {
        overshoot: (max_after - r) / r * 100.0,
        build_time,
        build_stroke,
        settling_time,
        steady_error_mean: window.iter().sum::<f64>() / window.len().max(1) as f64,
        steady_error_max: window.iter().copied().fold(0.0, f64::max),
        peak_torque: trace.torque.iter().fold(0.0, |m: f64, x| m.max(x.abs())),
        regenerated_energy,
    }
}

/// Weight σ of the tracking term in the fitness (SPEC §5).
pub const SIGMA: f64 = 0.8;
/// Stroke that counts as one unit in the fitness, mm.
pub const STROKE_SCALE_MM: f64 = 10.0;
/// Penalty added when the pressure exceeds the hard bound.
pub const HARD_BOUND_PENALTY: f64 = 100.0;
/// The hard upper bound on the pressure, fraction of the reference.
pub const HARD_UPPER: f64 = 1.075;

/// The GA fitness of one run (SPEC §5, lower is better):
/// σ·∫|p_ref − p|/p_ref dt from the step to the end + (1 − σ)·(build stroke / 10 mm),
/// plus a large penalty when p exceeds 1.075 p_ref. A run that never builds
/// counts its stroke as the whole travel after the step. `m` is [`metrics`] of the same
/// trace and step, which the caller has computed already.
pub fn fitness(trace: &Trace, step: Step, m: &Metrics) -> f64 {
    let t = &trace.time;
    let p = &trace.pressure;
    let r = step.value;
    let first = t.partition_point(|&ti| ti < step.time - 1e-9);
    let tracking: f64 = (first..t.len().saturating_sub(1))
        .map(|i| 0.5 * (t[i + 1] - t[i]) * ((r - p[i]).abs() + (r - p[i + 1]).abs()) / r)
        .sum();
    let stroke = if m.build_stroke.is_finite() {
        m.build_stroke
    } else {
        (trace.position.last().copied().unwrap_or(0.0) - trace.position[first]) * 1e3
    };
    let exceeded = p[first..].iter().any(|&pi| pi > HARD_UPPER * r);
    SIGMA * tracking + (1.0 - SIGMA) * stroke / STROKE_SCALE_MM + if exceeded { HARD_BOUND_PENALTY } else { 0.0 }
}

/// The reference in force at each communication point, from the recorded
/// `controller.pressure_reference`.
///
/// The controller reports the reference of its last sample. A master records at
/// t_{k+1} what the step from t_k left, so row k + 1 holds the reference of the sample
/// at t_k (row 0, recorded after initialization, holds the reference at t_0). Shifting
/// back by one row puts each value at the instant it applies to; the last row keeps
/// its own. This holds for a controller sample time equal to the communication step,
/// as in every scenario.
pub fn align_reference(recorded: &[f64]) -> Vec<f64> {
    (0..recorded.len()).map(|k| recorded[(k + 1).min(recorded.len() - 1)]).collect()
}

/// A command reversal counts toward a limit cycle when the command swings back by at
/// least this much, rpm: three samples at the rate limit, well above the sample-to-sample
/// jitter that sensor noise causes.
pub const REVERSAL_SWING: f64 = 300.0;
/// Reversals within one window from which on a run counts as a limit cycle: two full
/// periods of an oscillation of at least [`REVERSAL_SWING`] peak to peak.
pub const LIMIT_CYCLE_REVERSALS: usize = 4;
/// The hold before the first change is judged from this time on, s (the cold start's
/// target: 10 ± 2 bar from 0.3 s on).
pub const HOLD_FROM: f64 = 0.3;
/// How far ahead of (or behind) its reference a pressure may be without counting as
/// overshoot, s: the MPC's prediction horizon, 30 samples of 1 ms, over which it sees
/// the built-in reference profiles coming.
pub const PREVIEW_WINDOW: f64 = 0.03;
/// Solver status of a fallback sample, as the recorded signal holds it.
pub const FALLBACK_STATUS: f64 = fmu_controller::codes::solver_status::FALLBACK as f64;

/// The metrics of one suite run (definitions in the field docs; "the change" is the
/// first change of the reference, at t_c), in the order of the batch's result lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SuiteMetrics {
    /// From t_c on, the largest excess of the true pressure beyond the reference in the
    /// direction of the latest change (above it after a rise, below it after a fall),
    /// relative to the reference, %. "Beyond the reference" means beyond every value it
    /// takes within ±[`PREVIEW_WINDOW`]: a controller that previews its reference may
    /// start a change that early, and a pressure leading a ramp or the next level by less
    /// than that is anticipation, not overshoot. On a step this is SPEC §4's overshoot.
    pub overshoot: f64,
    /// From t_c until p first comes within 2.5 % of r_1 (from below after a rise), s.
    pub build_time: f64,
    /// Piston travel over the build time, mm.
    pub build_stroke: f64,
    /// From t_c until p stays within ±2.5 % of the reference at each instant, s (NaN if
    /// it does not stay by the end).
    pub settling_time: f64,
    /// Mean and max |p − r| over the last 0.5 s, bar.
    pub steady_error_mean: f64,
    pub steady_error_max: f64,
    /// Max |p − r| from [`HOLD_FROM`] until t_c, bar (NaN if that window is empty).
    pub hold_error: f64,
    /// ∫ |r − p| dt from t_c to the end, bar·s.
    pub iae: f64,
    /// Σ |Δu| of the command after t_c, krpm.
    pub command_tv: f64,
    /// Σ |Δu| of the command over the whole run, krpm.
    pub command_tv_total: f64,
    /// Back-and-forth travel of the command over the last 0.5 s: its Σ |Δu| there minus
    /// |u_end − u_start|, krpm (0 for a command that moves one way only).
    pub oscillation: f64,
    /// The most reversals of the command by at least [`REVERSAL_SWING`] in one of two
    /// windows: the hold from [`HOLD_FROM`] to t_c, and the last 0.5 s.
    pub reversals: usize,
    /// A limit cycle: at least [`LIMIT_CYCLE_REVERSALS`] large reversals in one window.
    pub limit_cycle: bool,
    /// Samples the controller answered with its fallback (`solver_status` = [`FALLBACK_STATUS`]).
    pub fallbacks: usize,
    /// Smallest slide–cushion contact force of the run, N (0: contact lost).
    pub min_contact: f64,
    /// The slide lost contact with the blank holder at some point (a NaN contact force,
    /// no contact signal, counts as lost too).
    pub lost_contact: bool,
    /// Time of the first change of the reference t_c, s (NaN if it never changes).
    pub first_change: f64,
    /// The first target level r_1: the reference where it first stops changing after
    /// t_c (a step's value, a ramp's end, a profile's first level), bar.
    pub first_target: f64,
}

/// Two references are the same value when they differ by less than this, bar: a
/// microbar, above the rounding of a ramp's first sample (the sample instant k·T_s is a
/// rounded product, and 1e-13 s of it on a 1000 bar/s ramp is 1e-10 bar) and far below
/// any real change in one sample.
const SAME: f64 = 1e-6;

/// Command reversals of at least `swing` within `u`: once the command has moved `swing`
/// one way from where it started, each later swing of at least `swing` back from its
/// latest extreme counts as one reversal.
pub fn reversals(u: &[f64], swing: f64) -> usize {
    let Some(&first) = u.first() else { return 0 };
    let (mut hi, mut lo) = (first, first);
    let mut direction = 0i8;
    let mut count = 0;
    for &x in u {
        match direction {
            0 => {
                hi = hi.max(x);
                lo = lo.min(x);
                if hi - x >= swing {
                    direction = -1;
                    lo = x;
                } else if x - lo >= swing {
                    direction = 1;
                    hi = x;
                }
            }
            1 => {
                if x > hi {
                    hi = x;
                } else if hi - x >= swing {
                    direction = -1;
                    lo = x;
                    count += 1;
                }
            }
            _ => {
                if x < lo {
                    lo = x;
                } else if x - lo >= swing {
                    direction = 1;
                    hi = x;
                    count += 1;
                }
            }
        }
    }
    count
}

/// Σ |Δu| over a slice of commands, krpm.
fn total_variation(u: &[f64]) -> f64 {
    u.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / 1e3
}

/// The suite metrics of `tr` (see [`SuiteMetrics`] for the definitions).
pub fn suite_metrics(tr: &Trace) -> SuiteMetrics {
    let mut m = levels_and_timing(tr);
    m.limit_cycle = m.reversals >= LIMIT_CYCLE_REVERSALS;
    m.lost_contact = m.min_contact.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater);
    m
}

/// [`suite_metrics`] but the flags derived from the others.
fn levels_and_timing(tr: &Trace) -> SuiteMetrics {
    let (t, p, r, u) = (&tr.time, &tr.pressure, &tr.reference, &tr.command);
    let n = t.len();
    let end = t.last().copied().unwrap_or(0.0);
    let r0 = r.first().copied().unwrap_or(0.0);
    let changed = (0..n).find(|&k| (r[k] - r0).abs() > SAME);
    let tail_start = t.partition_point(|&ti| ti < end - STEADY_WINDOW - 1e-9);
    let tail_errors: Vec<f64> = (tail_start..n).map(|k| (p[k] - r[k]).abs()).collect();
    let hold_start = t.partition_point(|&ti| ti < HOLD_FROM - 1e-9);
    let hold_end = changed.unwrap_or(n);
    let hold_error =
        if hold_start < hold_end { (hold_start..hold_end).map(|k| (p[k] - r[k]).abs()).fold(0.0, f64::max) } else { f64::NAN };
    let mut reversal_count = reversals(&u[tail_start..], REVERSAL_SWING);
    if hold_start < hold_end {
        reversal_count = reversal_count.max(reversals(&u[hold_start..hold_end], REVERSAL_SWING));
    }
    let tail = &u[tail_start..];
    let oscillation = total_variation(tail) - tail.last().zip(tail.first()).map_or(0.0, |(b, a)| (b - a).abs()) / 1e3;
    let mut m = SuiteMetrics {
        first_change: f64::NAN,
        first_target: f64::NAN,
        overshoot: f64::NAN,
        build_time: f64::NAN,
        build_stroke: f64::NAN,
        settling_time: f64::NAN,
        steady_error_mean: tail_errors.iter().sum::<f64>() / tail_errors.len().max(1) as f64,
        steady_error_max: tail_errors.iter().copied().fold(0.0, f64::max),
        hold_error,
        iae: 0.0,
        command_tv: 0.0,
        command_tv_total: total_variation(u),
        oscillation,
        reversals: reversal_count,
        fallbacks: tr.status.iter().filter(|&&s| s == FALLBACK_STATUS).count(),
        min_contact: tr.contact.iter().copied().fold(f64::INFINITY, f64::min),
        limit_cycle: false,
        lost_contact: false,
    };
    let Some(kc) = changed else { return m };
    m.first_change = t[kc];
    let settled = (kc + 1..n).find(|&k| (r[k] - r[k - 1]).abs() <= SAME).unwrap_or(n - 1);
    let r1 = r[settled];
    m.first_target = r1;
    // The direction of the latest change at each instant from t_c on, and the reference's
    // envelope over ± PREVIEW_WINDOW in that direction.
    let dt = if n > 1 { (t[n - 1] - t[0]) / (n - 1) as f64 } else { 1.0 };
    let w = (PREVIEW_WINDOW / dt).round() as usize;
    let mut direction = (r[kc] - r0).signum();
    let mut overshoot = f64::NEG_INFINITY;
    for k in kc..n {
        if k > kc && (r[k] - r[k - 1]).abs() > SAME {
            direction = (r[k] - r[k - 1]).signum();
        }
        let window = &r[k.saturating_sub(w)..(k + w + 1).min(n)];
        let bound = if direction > 0.0 {
            window.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        } else {
            window.iter().copied().fold(f64::INFINITY, f64::min)
        };
        overshoot = overshoot.max(direction * (p[k] - bound) / bound.abs());
    }
    m.overshoot = overshoot * 100.0;
    let rise = (r1 - r0).signum();
    if let Some(kb) = (kc..n).find(|&k| rise * (p[k] - r1) >= -(1.0 - BUILT) * r1.abs()) {
        m.build_time = t[kb] - t[kc];
        m.build_stroke = (tr.position[kb] - tr.position[kc]) * 1e3;
    }
    m.settling_time = match (kc..n).rev().find(|&k| (p[k] - r[k]).abs() > SETTLING_BAND * r[k].abs()) {
        None => 0.0,
        Some(k) if k + 1 < n => t[k + 1] - t[kc],
        Some(_) => f64::NAN,
    };
    m.iae = (kc..n - 1).map(|k| 0.5 * (t[k + 1] - t[k]) * ((r[k] - p[k]).abs() + (r[k + 1] - p[k + 1]).abs())).sum();
    m.command_tv = total_variation(&u[kc..]);
    m
}

/// Weight of the command's total variation in the suite fitness, per krpm.
///
/// Chosen so that jitter of 100 rpm every sample (|Δu| = 100 rpm for 1 s, 100 krpm)
/// costs as much as a visible tracking loss, an error of 2 % of the reference held for
/// 1 s: σ · 0.02 · 1 s = 0.016, so 0.016 / 100 krpm. Today's tuned PID moves its command
/// by ≈ 86 krpm in the two seconds after E1's step (≈ 0.014 on a run fitness of ≈ 0.11);
/// a quiet MPC command of ≈ 3 krpm costs ≈ 0.0005.
pub const EFFORT_WEIGHT: f64 = SIGMA * 0.02 / 100.0;
/// Penalty per fallback sample: a run's worth of fitness each (a fallback is a
/// numerical failure of the QP, which should not happen at all).
pub const FALLBACK_PENALTY: f64 = 0.1;
/// Penalty when the slide loses contact with the blank holder (the blank holder lets go).
pub const CONTACT_PENALTY: f64 = HARD_BOUND_PENALTY;

/// The suite's GA fitness of one run (lower is better): SPEC §5 on the recorded reference,
/// σ·∫|r − p|/r dt from t_c to the end + (1 − σ)·(build stroke / 10 mm) (the whole travel
/// after t_c when it never builds), plus [`HARD_BOUND_PENALTY`] when the overshoot of
/// [`SuiteMetrics`] exceeds the hard bound (7.5 %), plus [`EFFORT_WEIGHT`] × the whole
/// run's command total variation, plus [`FALLBACK_PENALTY`] per fallback sample, plus
/// [`CONTACT_PENALTY`] when contact is lost. On a single step (E1, E2) the first two
/// terms are [`fitness`].
pub fn suite_fitness(tr: &Trace, m: &SuiteMetrics) -> f64 {
    let (t, p, r) = (&tr.time, &tr.pressure, &tr.reference);
    // No change (NaN): no tracking term.
    let kc = if m.first_change.is_nan() { t.len() } else { t.partition_point(|&ti| ti < m.first_change - 1e-12) };
    let n = t.len();
    let tracking: f64 = (kc..n.saturating_sub(1))
        .map(|k| 0.5 * (t[k + 1] - t[k]) * ((r[k] - p[k]).abs() / r[k] + (r[k + 1] - p[k + 1]).abs() / r[k + 1]))
        .sum();
    let stroke = if m.build_stroke.is_finite() {
        m.build_stroke
    } else if kc < n {
        (tr.position[n - 1] - tr.position[kc]) * 1e3
    } else {
        0.0
    };
    let exceeded = m.overshoot > (HARD_UPPER - 1.0) * 100.0;
    SIGMA * tracking
        + (1.0 - SIGMA) * stroke / STROKE_SCALE_MM
        + if exceeded { HARD_BOUND_PENALTY } else { 0.0 }
        + EFFORT_WEIGHT * m.command_tv_total
        + FALLBACK_PENALTY * m.fallbacks as f64
        + if m.lost_contact { CONTACT_PENALTY } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ramp from 10 bar at t = 1 s to 105 bar at 1.1 s, then an exponential settle to
    /// 100 bar; the piston moves at 20 mm/s; torque −10 N·m; power −500 W for 2 s.
    fn synthetic() -> Trace {
        let mut tr = Trace::default();
        for k in 0..=2000 {
            let t = k as f64 * 1e-3;
            let p = if t < 1.0 {
                10.0
            } else if t < 1.1 {
                10.0 + 950.0 * (t - 1.0)
            } else {
                100.0 + 5.0 * (-(t - 1.1) / 0.05).exp()
            };
            tr.time.push(t);
            tr.pressure.push(p);
            tr.position.push(0.02 * t);
            tr.torque.push(-10.0);
            tr.power.push(-500.0);
        }
        tr
    }

    #[test]
    fn metrics_of_a_hand_made_trace() {
        let m = metrics(&synthetic(), Step { time: 1.0, value: 100.0 });
        // Peak 105 bar at 1.1 s: 5 %.
        assert!((m.overshoot - 5.0).abs() < 1e-9, "{m:?}");
        // 97.5 bar on the ramp at 1 + 87.5/950 s = 1.0921 s, to the next millisecond.
        assert!((m.build_time - 0.093).abs() < 1e-9, "{m:?}");
        // 20 mm/s over 93 ms.
        assert!((m.build_stroke - 1.86).abs() < 1e-6, "{m:?}");
        // Leaves the 2.5 bar band for good when 5 e^{−Δ/0.05} = 2.5: Δ = 0.05 ln 2 = 34.7 ms after 1.1 s.
        assert!((m.settling_time - 0.135).abs() < 1.5e-3, "{m:?}");
        // Last 0.5 s starts 0.4 s after the peak: 5 e^{−8} bar = 1.68 mbar at most.
        assert!((m.steady_error_max - 5.0 * (-8.0f64).exp()).abs() < 1e-9, "{m:?}");
        assert_eq!(m.peak_torque, 10.0);
        // 500 W for 2 s.
        assert!((m.regenerated_energy - 1000.0).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn fitness_adds_tracking_stroke_and_the_hard_bound_penalty() {
        let tr = synthetic();
        let step = Step { time: 1.0, value: 100.0 };
        // Tracking: the ramp triangle 0.1 s · 90 % / 2 ≈ 0.045 s, small tail; stroke 1.86 mm.
        let j = fitness(&tr, step, &metrics(&tr, step));
        let expected_min = SIGMA * 0.045 + (1.0 - SIGMA) * 0.186;
        assert!(j > expected_min && j < expected_min + 0.01, "{j}");
        // 105 bar is below 1.075 · 100; at a 97 bar reference it is above.
        let high = Step { time: 1.0, value: 97.0 };
        assert!(fitness(&tr, high, &metrics(&tr, high)) > HARD_BOUND_PENALTY);
    }

    #[test]
    fn a_run_that_never_builds_has_nan_build_time_and_a_full_stroke_in_the_fitness() {
        let mut tr = synthetic();
        tr.pressure.iter_mut().for_each(|p| *p = 10.0);
        let m = metrics(&tr, Step { time: 1.0, value: 100.0 });
        assert!(m.build_time.is_nan() && m.settling_time.is_nan());
        assert!(fitness(&tr, Step { time: 1.0, value: 100.0 }, &m) > (1.0 - SIGMA) * 20.0 / STROKE_SCALE_MM);
    }

    /// The synthetic trace as a suite trace: reference 10 → 100 bar at 1 s, a command
    /// of 650 rpm that answers the step one row later (as a recorded command does) by
    /// dropping to 0 rpm and then rises by 1 rpm per sample, a status of 2 at three
    /// samples, the contact force of the static balance, 1753 N.
    fn synthetic_suite() -> Trace {
        let mut tr = synthetic();
        tr.reference = tr.time.iter().map(|&t| if t < 1.0 - 1e-9 { 10.0 } else { 100.0 }).collect();
        tr.command = (0..tr.time.len()).map(|k| if k <= 1000 { 650.0 } else { (k - 1001) as f64 }).collect();
        tr.status = vec![0.0; tr.time.len()];
        for k in [10, 1500, 1501] {
            tr.status[k] = FALLBACK_STATUS;
        }
        tr.contact = vec![1753.0; tr.time.len()];
        tr
    }

    /// On a single step the profile metrics are SPEC §4's, and the fitness's first two
    /// terms are SPEC §5's; the new ones by hand.
    #[test]
    fn suite_metrics_of_a_step_are_the_step_metrics() {
        let st = synthetic_suite();
        let m = suite_metrics(&st);
        let old = metrics(&synthetic(), Step { time: 1.0, value: 100.0 });
        assert_eq!((m.first_change, m.first_target), (1.0, 100.0));
        assert!((m.overshoot - old.overshoot).abs() < 1e-12, "{m:?}");
        assert_eq!((m.build_time, m.build_stroke), (old.build_time, old.build_stroke));
        assert_eq!(m.settling_time, old.settling_time);
        assert_eq!((m.steady_error_mean, m.steady_error_max), (old.steady_error_mean, old.steady_error_max));
        // IAE: the ramp reaches 100 bar after 90/950 s, so its triangles are
        // ½ · (90/950 s) · 90 bar + ½ · (5/950 s) · 5 bar = 4.2763 bar·s, plus the exponential
        // tail 5 bar · 0.05 s = 0.25 bar·s: 4.5263 bar·s (the trapezoid rule's error at the
        // kink of |r − p| is below a millisecond times a bar).
        assert!((m.iae - 4.5263).abs() < 1e-3, "{}", m.iae);
        // Command: 650 → 0 one row after the step, then +1 rpm per sample to 999 rpm.
        assert!((m.command_tv - 1.649).abs() < 1e-12, "{}", m.command_tv);
        assert!((m.command_tv_total - 1.649).abs() < 1e-12);
        // The last 0.5 s move one way only: no back-and-forth.
        assert!(m.oscillation.abs() < 1e-9 && m.reversals == 0);
        // 10 bar held exactly from 0.3 s to the step.
        assert_eq!(m.hold_error, 0.0);
        assert_eq!((m.fallbacks, m.min_contact), (3, 1753.0));
        assert!(!m.limit_cycle && !m.lost_contact);
        let f = suite_fitness(&st, &m);
        let step = Step { time: 1.0, value: 100.0 };
        let spec = fitness(&synthetic(), step, &metrics(&synthetic(), step));
        let extra = EFFORT_WEIGHT * 1.649 + 3.0 * FALLBACK_PENALTY;
        assert!((f - spec - extra).abs() < 1e-12, "{f} vs {spec} + {extra}");
    }

    /// A ramp 10 → 150 bar over 0.5 s from 1 s, followed 20 ms late: the first target is
    /// the ramp's end; the build ends when p = 146.25 bar, 20 ms after the reference
    /// passed it at 1 + 0.5 · 136.25/140 s; no overshoot (p never above r); IAE = the lag's
    /// parallelogram 20 ms · 140 bar = 2.8 bar·s.
    #[test]
    fn suite_metrics_of_a_ramp() {
        let ramp = |t: f64| 10.0 + 140.0 * ((t - 1.0) / 0.5).clamp(0.0, 1.0);
        let time: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
        let n = time.len();
        let st = Trace {
            reference: time.iter().map(|&t| ramp(t)).collect(),
            pressure: time.iter().map(|&t| ramp(t - 0.02)).collect(),
            position: time.iter().map(|&t| 0.02 * t).collect(),
            command: vec![650.0; n],
            status: vec![0.0; n],
            contact: vec![1.0; n],
            time,
            ..Default::default()
        };
        let m = suite_metrics(&st);
        assert!((m.first_change - 1.001).abs() < 1e-12, "the first sample where r differs: {}", m.first_change);
        assert!((m.first_target - 150.0).abs() < 1e-9, "{m:?}");
        let hand = 0.5 * 136.25 / 140.0 + 0.02;
        assert!((m.build_time + 0.001 - hand).abs() < 1.01e-3, "{} vs {hand}", m.build_time);
        assert!(m.overshoot <= 0.0, "{m:?}");
        assert!((m.iae - 2.8).abs() < 0.01, "{}", m.iae);
    }

    /// Levels 10 → 60 → 120 → 80 bar at 1, 1.5, 2 s; the pressure follows each change as a
    /// first-order lag of 20 ms. After the fall to 80 bar the pressure above the reference
    /// is lag, not overshoot: a rise's overshoot is p above r, a fall's is p below r, and
    /// this first-order response never crosses: overshoot ≤ 0. An undershoot of 4 bar
    /// added at 2.5 s counts as 4/80 = 5 %.
    #[test]
    fn suite_metrics_of_levels_judge_a_fall_by_undershoot() {
        let level = |t: f64| if t < 1.0 { 10.0 } else if t < 1.5 { 60.0 } else if t < 2.0 { 120.0 } else { 80.0 };
        let time: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
        let mut pressure = vec![10.0];
        for k in 1..time.len() {
            let prev: f64 = pressure[k - 1];
            pressure.push(prev + (level(time[k - 1] + 1e-9) - prev) * (1.0 - (-1e-3f64 / 0.02).exp()));
        }
        let n = time.len();
        let mut st = Trace {
            reference: time.iter().map(|&t| level(t + 1e-9)).collect(),
            pressure,
            position: vec![0.0; n],
            command: vec![0.0; n],
            status: vec![0.0; n],
            contact: vec![1.0; n],
            time,
            ..Default::default()
        };
        let m = suite_metrics(&st);
        assert_eq!(m.first_target, 60.0);
        assert!(m.overshoot <= 1e-9, "{m:?}");
        // 97.5 % of 60 bar from 10 bar with τ = 20 ms: t = τ ln(50/1.5) = 70.1 ms.
        assert!((m.build_time - 0.0701).abs() < 1.5e-3, "{}", m.build_time);
        st.pressure[2500] = 76.0;
        assert!((suite_metrics(&st).overshoot - 5.0).abs() < 1e-9);
    }

    /// A pressure that leads a ramp by 20 ms (within the preview window) has no
    /// overshoot; one that leads it by 50 ms is 20 ms of the ramp's 280 bar/s = 5.6 bar
    /// beyond the window's end, largest relative to the window's end at the ramp's first
    /// sample, 1.001 s: 10 + 280 · 0.031 = 18.68 bar, so 5.6 / 18.68 = 30.0 %.
    #[test]
    fn a_pressure_leading_its_reference_within_the_preview_is_no_overshoot() {
        let ramp = |t: f64| 10.0 + 140.0 * ((t - 1.0) / 0.5).clamp(0.0, 1.0);
        let time: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
        let n = time.len();
        let trace = |lead: f64| Trace {
            reference: time.iter().map(|&t| ramp(t)).collect(),
            pressure: time.iter().map(|&t| ramp(t + lead)).collect(),
            position: vec![0.0; n],
            command: vec![0.0; n],
            status: vec![0.0; n],
            contact: vec![1.0; n],
            time: time.clone(),
            ..Default::default()
        };
        assert!(suite_metrics(&trace(0.02)).overshoot <= 1e-9);
        let o = suite_metrics(&trace(0.05)).overshoot;
        assert!((o - 5.6 / 18.68 * 100.0).abs() < 0.01, "{o}");
    }

    /// Reversals: a 0 ↔ 1500 rpm oscillation of 30-sample half periods reverses at each
    /// move after the first; ±100 rpm jitter never swings 300 rpm; a one-way ramp
    /// does not reverse.
    #[test]
    fn reversals_count_large_swings_only() {
        let square: Vec<f64> = (0..300).map(|k| if (k / 30) % 2 == 0 { 0.0 } else { 1500.0 }).collect();
        // Ten half periods, nine moves: the first sets the direction, each of the eight after it reverses it.
        assert_eq!(reversals(&square, REVERSAL_SWING), 8);
        let jitter: Vec<f64> = (0..500).map(|k| 650.0 + if k % 2 == 0 { 100.0 } else { -100.0 }).collect();
        assert_eq!(reversals(&jitter, REVERSAL_SWING), 0);
        let ramp: Vec<f64> = (0..500).map(|k| k as f64 * 5.0).collect();
        assert_eq!(reversals(&ramp, REVERSAL_SWING), 0);
        assert_eq!(reversals(&[], REVERSAL_SWING), 0);
        // Jitter over the last 0.5 s (rows 1500–2000): Σ|Δu| = 500 · 200 rpm, net 0: 100 krpm back and forth.
        let mut st = synthetic_suite();
        let n = st.command.len();
        for (k, u) in st.command.iter_mut().enumerate().skip(n - 501) {
            *u = 650.0 + if k % 2 == 0 { 100.0 } else { -100.0 };
        }
        let m = suite_metrics(&st);
        assert!((m.oscillation - 100.0).abs() < 1e-9, "{}", m.oscillation);
        assert!(!m.limit_cycle);
    }

    /// The recorded reference is one row late; aligned, row k holds the value of the
    /// sample at t_k, and the last row keeps its own.
    #[test]
    fn the_recorded_reference_is_aligned_one_row_back() {
        assert_eq!(align_reference(&[10.0, 10.0, 100.0, 100.0]), [10.0, 100.0, 100.0, 100.0]);
        assert_eq!(align_reference(&[5.0]), [5.0]);
    }
}
