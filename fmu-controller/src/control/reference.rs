//! The pressure reference: the external input, or a built-in profile (a step with an
//! optional ramp, or three levels) that is known ahead, so the MPC can preview it over
//! its horizon.

use crate::codes::ref_profile;

/// Where the reference comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReferenceProfile {
    /// The `pressure_ref` input, unknown ahead.
    External,
    /// `initial`, then `step_value` from `step_time`.
    #[default]
    Step,
    /// The step, then `level2_value` from `level2_time` and `level3_value` from `level3_time`.
    Levels,
}

impl ReferenceProfile {
    /// The `ref_profile` parameter's value of this profile ([`crate::codes::ref_profile`]).
    pub fn code(self) -> i32 {
        match self {
            ReferenceProfile::External => ref_profile::EXTERNAL,
            ReferenceProfile::Step => ref_profile::STEP,
            ReferenceProfile::Levels => ref_profile::LEVELS,
        }
    }

    /// The profile whose [`code`](Self::code) is `code`.
    pub fn from_code(code: i32) -> Option<Self> {
        [ReferenceProfile::External, ReferenceProfile::Step, ReferenceProfile::Levels].into_iter().find(|p| p.code() == code)
    }
}

/// The reference profile and its levels (Pa) and times (s). Each change is a ramp over
/// `ramp_duration` (a step when it is 0).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceParams {
    /// Which profile.
    pub profile: ReferenceProfile,
    /// The reference before the step, Pa.
    pub initial: f64,
    /// Time of the step, s.
    pub step_time: f64,
    /// The reference after the step, Pa.
    pub step_value: f64,
    /// Duration of each change, s (0: a step).
    pub ramp_duration: f64,
    /// Time of the second level (`Levels`), s.
    pub level2_time: f64,
    /// The second level (`Levels`), Pa.
    pub level2_value: f64,
    /// Time of the third level (`Levels`), s.
    pub level3_time: f64,
    /// The third level (`Levels`), Pa.
    pub level3_value: f64,
}

impl Default for ReferenceParams {
    /// The step from 10 to 100 bar at 1 s, then 150 bar at 1.6 s and 80 bar at 2.2 s
    /// for `Levels`, as the experiments of SPEC §6 use.
    fn default() -> Self {
        Self {
            profile: ReferenceProfile::Step,
            initial: 10e5,
            step_time: 1.0,
            step_value: 100e5,
            ramp_duration: 0.0,
            level2_time: 1.6,
            level2_value: 150e5,
            level3_time: 2.2,
            level3_value: 80e5,
        }
    }
}

impl ReferenceParams {
    /// Whether the reference is the external input.
    pub fn is_external(&self) -> bool {
        self.profile == ReferenceProfile::External
    }

    /// The reference at time `t` for a controller sampling every `sample_time`, Pa:
    /// `external` for the external profile.
    pub fn at(&self, t: f64, sample_time: f64, external: f64) -> f64 {
        if self.is_external() {
            return external;
        }
        // A change at exactly its time must not miss its sample by rounding.
        let t = t + 1e-9 * sample_time.max(1e-300);
        let mut r = change(self.initial, self.step_value, t - self.step_time, self.ramp_duration);
        if self.profile == ReferenceProfile::Levels {
            r = change(r, self.level2_value, t - self.level2_time, self.ramp_duration);
            r = change(r, self.level3_value, t - self.level3_time, self.ramp_duration);
        }
        r
    }

    /// Fills `preview` with the built-in reference over the MPC's horizon for the sample
    /// at `t_k`: point `i` is the reference `i + 2` samples after `t_k` (this sample's
    /// command takes effect one sample later, and the MPC's first point is one sample
    /// after that). The external profile is not known ahead: NaN.
    pub fn preview(&self, t_k: f64, sample_time: f64, preview: &mut [f64]) {
        for (i, r) in preview.iter_mut().enumerate() {
            *r = self.at(t_k + (i + 2) as f64 * sample_time, sample_time, f64::NAN);
        }
    }
}

/// A reference that moves from `from` to `to` starting `since` seconds ago, linearly
/// over `duration` (a step when `duration` is 0).
fn change(from: f64, to: f64, since: f64, duration: f64) -> f64 {
    if since < 0.0 {
        from
    } else if since >= duration {
        to
    } else {
        from + (to - from) * since / duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 1e-3;

    #[test]
    fn the_step_changes_at_its_time_even_when_the_sample_time_rounds_below_it() {
        let r = ReferenceParams { step_time: 0.003, ..Default::default() };
        assert_eq!(r.at(0.002, TS, 0.0), 10e5);
        // 3 × 1e-3 is 0.0030000000000000005 but 0.001 + 0.002 is 0.003: both see the step.
        assert_eq!(r.at(3.0 * TS, TS, 0.0), 100e5);
        assert_eq!(r.at(0.001 + 0.002, TS, 0.0), 100e5);
    }

    #[test]
    fn a_ramp_is_linear_over_its_duration() {
        let r = ReferenceParams { step_time: 1.0, ramp_duration: 0.1, ..Default::default() };
        // A quarter of the way: 10 + (100 − 10) / 4 = 32.5 bar (to the 1e-9 T shift).
        assert!((r.at(1.025, TS, 0.0) - 32.5e5).abs() < 1e-3, "{}", r.at(1.025, TS, 0.0));
        assert_eq!(r.at(1.1, TS, 0.0), 100e5);
        assert_eq!(r.at(0.999, TS, 0.0), 10e5);
    }

    #[test]
    fn levels_follow_the_step_and_the_step_profile_ignores_them() {
        let levels = ReferenceParams { profile: ReferenceProfile::Levels, ..Default::default() };
        let step = ReferenceParams::default();
        for (t, want) in [(0.5, 10e5), (1.2, 100e5), (1.7, 150e5), (2.5, 80e5)] {
            assert_eq!(levels.at(t, TS, 0.0), want, "levels at {t} s");
        }
        assert_eq!(step.at(2.5, TS, 0.0), 100e5);
    }

    #[test]
    fn the_external_profile_is_the_input_and_unknown_ahead() {
        let r = ReferenceParams { profile: ReferenceProfile::External, ..Default::default() };
        assert_eq!(r.at(1.5, TS, 42e5), 42e5);
        let mut preview = [0.0; 3];
        r.preview(0.0, TS, &mut preview);
        assert!(preview.iter().all(|x| x.is_nan()), "{preview:?}");
    }

    #[test]
    fn the_preview_starts_two_samples_ahead() {
        let r = ReferenceParams { step_time: 0.010, ..Default::default() };
        let mut preview = [0.0; 4];
        // From the sample at 7 ms, point i lies at 9, 10, 11, 12 ms.
        r.preview(0.007, TS, &mut preview);
        assert_eq!(preview, [10e5, 100e5, 100e5, 100e5]);
    }

    #[test]
    fn codes_round_trip() {
        for p in [ReferenceProfile::External, ReferenceProfile::Step, ReferenceProfile::Levels] {
            assert_eq!(ReferenceProfile::from_code(p.code()), Some(p));
        }
        assert_eq!(ReferenceProfile::from_code(0), None);
    }
}
