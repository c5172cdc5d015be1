//! The capacity watch: whether the pump, at its highest speed, can still bring the
//! pressure down. When the command has sat at `speed_max` for 50 ms (two samples at
//! least) while the pressure stayed above the hard upper bound and did not fall, the
//! pressure is out of the controller's reach whatever the strategy, and the user should
//! hear why rather than read it as overshoot. A pressure falling at full pump speed is a
//! release the pump is winning.

use super::controller::{Command, ControllerParams, Measurements};
use super::model::PA_PER_BAR;

/// How long the pump must sit at `speed_max` above the bound before the warning, s.
const WINDOW: f64 = 0.05;

/// A fall over the window that counts as the pump winning, Pa: more than the sensor
/// noise (0.3 bar) can fake.
const FALL: f64 = 1e5;

/// The watch's memory over one run. It only feeds the log, so it is not part of a saved
/// state: a restored state starts a new window ([`restart_window`](Self::restart_window)).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CapacityWatch {
    /// Consecutive samples at `speed_max` above the hard upper bound.
    samples: u32,
    /// The pressure when they began, Pa.
    from: f64,
    /// Whether this run has warned already (once per run).
    warned: bool,
}

impl CapacityWatch {
    /// Forgets everything, for a new run.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Starts a new window, keeping whether this run has warned: the saturation before a
    /// restored state may have been in a discarded attempt.
    pub fn restart_window(&mut self) {
        self.samples = 0;
    }

    /// Looks at one sample at time `t` (its measurements `m` and command `c`, computed
    /// with `params`) and returns the warning, once per run, when the pump has lost the
    /// pressure.
    pub fn observe(&mut self, t: f64, m: &Measurements, c: &Command, params: &ControllerParams) -> Option<String> {
        let speed_max = params.mpc.speed_max;
        let hard_upper = params.mpc.hard_upper;
        let saturated = c.pump_speed >= speed_max - 1e-6 * speed_max.abs().max(1.0);
        let above = m.pressure > hard_upper * m.pressure_ref;
        if !(saturated && above) {
            self.samples = 0;
            return None;
        }
        if self.samples == 0 {
            self.from = m.pressure;
        }
        self.samples = self.samples.saturating_add(1);
        let lasted = f64::from(self.samples - 1) * params.sample_time;
        if self.warned || self.samples < 2 || lasted < WINDOW {
            return None;
        }
        if m.pressure < self.from - FALL {
            // Falling: start a new window from here.
            self.samples = 0;
            return None;
        }
        self.warned = true;
        let needed = params.model.steady_speed(c.velocity_estimate, m.pressure_ref);
        let what = format!(
            "at t = {t:.3} s the pump has run at speed_max = {speed_max:.0} rpm for {:.0} ms while the pressure, \
             {:.1} bar, stayed above {:.1} % of the reference, {:.1} bar, without falling",
            lasted * 1e3,
            m.pressure / PA_PER_BAR,
            hard_upper * 100.0,
            m.pressure_ref / PA_PER_BAR,
        );
        let why = if needed > speed_max {
            format!(
                "the slide (≈ {:.1} mm/s) displaces more oil than the pump takes at speed_max (holding the \
                 reference needs ≈ {needed:.0} rpm), which no strategy can hold. Raise speed_max if the drive \
                 allows it, or slow the slide.",
                c.velocity_estimate * 1e3
            )
        } else {
            format!(
                "the model says ≈ {needed:.0} rpm would hold the reference at the estimated slide speed \
                 (≈ {:.1} mm/s), so the pump takes less oil than the model expects: check the pump_speed the \
                 drive reaches and the model_* parameters against the plant.",
                c.velocity_estimate * 1e3
            )
        };
        Some(format!("{what}: {why}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::SolverStatus;

    /// The default parameters: T = 1 ms, speed_max = 1500 rpm, hard_upper = 1.075.
    fn params() -> ControllerParams {
        ControllerParams::default()
    }

    fn measured(bar: f64) -> Measurements {
        Measurements { pressure_ref: 10e5, pressure: bar * 1e5, position: 0.0, pump_speed: 1500.0 }
    }

    fn command(rpm: f64, velocity: f64) -> Command {
        Command {
            pump_speed: rpm,
            velocity_estimate: velocity,
            disturbance_estimate: 0.0,
            pressure_estimate: 0.0,
            status: SolverStatus::Solved,
            iterations: 0,
            solved_by: None,
        }
    }

    /// The sample (1-based) at which `n` samples of `bar` at `rpm` first warn, if any.
    fn first_warning(w: &mut CapacityWatch, n: u32, bar: impl Fn(u32) -> f64, rpm: f64, v: f64) -> Option<(u32, String)> {
        (1..=n).find_map(|k| w.observe(f64::from(k) * 1e-3, &measured(bar(k)), &command(rpm, v), &params()).map(|s| (k, s)))
    }

    #[test]
    fn warns_on_the_sample_that_completes_50_ms_and_only_once() {
        let mut w = CapacityWatch::default();
        // Samples 1 … 51 span 50 ms at T = 1 ms; 200 bar is above 1.075 × 10 bar.
        let (k, message) = first_warning(&mut w, 200, |_| 200.0, 1500.0, 0.08).expect("a warning");
        assert_eq!(k, 51);
        // At 80 mm/s holding 10 bar needs 60 (A_p v − C_t p) / D_p
        // = 60 (3.436e-3 · 0.08 − 5e-13 · 1e6) / 6.3e-6 = 2613 rpm > 1500 rpm.
        assert!(message.contains("for 50 ms") && message.contains("≈ 2613 rpm") && message.contains("slow the slide"), "{message}");
        assert_eq!(first_warning(&mut w, 200, |_| 200.0, 1500.0, 0.08), None, "once per run");
        w.reset();
        assert!(first_warning(&mut w, 200, |_| 200.0, 1500.0, 0.08).is_some(), "again after a reset");
    }

    #[test]
    fn a_slow_slide_blames_the_model_not_the_slide() {
        let mut w = CapacityWatch::default();
        // At 5 mm/s: 60 (3.436e-3 · 0.005 − 5e-7) / 6.3e-6 = 159 rpm would hold it.
        let (_, message) = first_warning(&mut w, 100, |_| 200.0, 1500.0, 0.005).expect("a warning");
        assert!(message.contains("≈ 159 rpm") && message.contains("less oil than the model expects"), "{message}");
    }

    #[test]
    fn below_speed_max_or_below_the_bound_is_no_warning() {
        let mut w = CapacityWatch::default();
        // 1 rpm short of speed_max is more than the 1.5e-3 rpm tolerance.
        assert_eq!(first_warning(&mut w, 200, |_| 200.0, 1499.0, 0.08), None);
        // 10.75 bar is the bound itself, not above it.
        assert_eq!(first_warning(&mut w, 200, |_| 10.75, 1500.0, 0.08), None);
    }

    #[test]
    fn a_falling_pressure_restarts_the_window() {
        let mut w = CapacityWatch::default();
        // 2.1 bar down per 50 ms (more than the 1 bar that counts as falling): each window
        // ends falling and starts again, so no warning in 200 ms.
        assert_eq!(first_warning(&mut w, 200, |k| 200.0 - 0.042 * f64::from(k), 1500.0, 0.08), None);
        // A level pressure after that warns 50 ms after the window restarted.
        let mut w = CapacityWatch::default();
        let bar = |k: u32| if k <= 51 { 200.0 - 0.042 * f64::from(k) } else { 197.858 };
        // Sample 51 is 2.1 bar below sample 1: the window restarts there at 0; 52 starts
        // the next window, which completes 50 ms at sample 102.
        assert_eq!(first_warning(&mut w, 200, bar, 1500.0, 0.08).map(|(k, _)| k), Some(102));
    }

    #[test]
    fn a_restarted_window_needs_50_ms_of_its_own() {
        let mut w = CapacityWatch::default();
        assert_eq!(first_warning(&mut w, 30, |_| 200.0, 1500.0, 0.08), None);
        w.restart_window();
        // 30 more samples are not 51 in one window; 51 are.
        assert_eq!(first_warning(&mut w, 30, |_| 200.0, 1500.0, 0.08), None);
        w.restart_window();
        assert_eq!(first_warning(&mut w, 60, |_| 200.0, 1500.0, 0.08).map(|(k, _)| k), Some(51));
    }
}
