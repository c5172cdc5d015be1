//! The metrics of SPEC §4, computed from a run's time series on the true pressure,
//! and the GA fitness of SPEC §5.

/// The signals a metric needs, sampled at the communication points.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Time, s.
    pub time: Vec<f64>,
    /// True cushion pressure, bar.
    pub pressure: Vec<f64>,
    /// Piston position, m.
    pub position: Vec<f64>,
    /// Motor torque, N·m.
    pub torque: Vec<f64>,
    /// Electrical power, W (negative = regenerating).
    pub power: Vec<f64>,
}

/// The reference step a run is judged against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Time of the step, s.
    pub time: f64,
    /// Reference after the step, bar.
    pub value: f64,
}

/// The metrics of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Largest |motor torque| over the run, N·m.
    pub peak_torque: f64,
    /// Energy fed back by the motor, ∫ max(0, −P_el) dt over the run, J.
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
/// counts its stroke as the whole travel after the step.
pub fn fitness(trace: &Trace, step: Step) -> f64 {
    let t = &trace.time;
    let p = &trace.pressure;
    let r = step.value;
    let first = t.partition_point(|&ti| ti < step.time - 1e-9);
    let tracking: f64 = (first..t.len().saturating_sub(1))
        .map(|i| 0.5 * (t[i + 1] - t[i]) * ((r - p[i]).abs() + (r - p[i + 1]).abs()) / r)
        .sum();
    let m = metrics(trace, step);
    let stroke = if m.build_stroke.is_finite() {
        m.build_stroke
    } else {
        (trace.position.last().copied().unwrap_or(0.0) - trace.position[first]) * 1e3
    };
    let exceeded = p[first..].iter().any(|&pi| pi > HARD_UPPER * r);
    SIGMA * tracking + (1.0 - SIGMA) * stroke / STROKE_SCALE_MM + if exceeded { HARD_BOUND_PENALTY } else { 0.0 }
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
        let j = fitness(&tr, step);
        let expected_min = SIGMA * 0.045 + (1.0 - SIGMA) * 0.186;
        assert!(j > expected_min && j < expected_min + 0.01, "{j}");
        // 105 bar is below 1.075 · 100; at a 97 bar reference it is above.
        assert!(fitness(&tr, Step { time: 1.0, value: 97.0 }) > HARD_BOUND_PENALTY);
    }

    #[test]
    fn a_run_that_never_builds_has_nan_build_time_and_a_full_stroke_in_the_fitness() {
        let mut tr = synthetic();
        tr.pressure.iter_mut().for_each(|p| *p = 10.0);
        let m = metrics(&tr, Step { time: 1.0, value: 100.0 });
        assert!(m.build_time.is_nan() && m.settling_time.is_nan());
        assert!(fitness(&tr, Step { time: 1.0, value: 100.0 }) > (1.0 - SIGMA) * 20.0 / STROKE_SCALE_MM);
    }
}
