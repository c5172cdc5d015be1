//! The press slide's motion: the velocity source `ẋ_s = v_slide(t)` (positive downward)
//! that pushes the cushion.
//!
//! The slide is far heavier than the cushion, so its motion is given, not computed. The
//! built-in profiles serve standalone runs and SSP files; a co-simulated press model
//! drives the `external` profile through the `slide_velocity` input instead.
//!
//! **Constant** and **sine** (SPEC §4's E1 and E2): `v = v_0` and `v = A sin(2π f t)`.
//!
//! **Slider-crank** (a mechanical press): crank radius r, connecting rod l, λ = r/l, crank
//! angle φ = φ_0 + ω t with φ = 0 at top dead centre (TDC) and φ = π at bottom dead centre
//! (BDC). The slide's distance below TDC and its velocity are
//!
//! ```text
//! s(φ) = r (1 − cos φ) + l (1 − √(1 − λ² sin² φ))
//! v(t) = ds/dt = r ω [sin φ + (λ/2) sin 2φ / √(1 − λ² sin² φ)]
//! ```
//!
//! (the second term of v is l·λ² sin φ cos φ ω / √(…), with l λ² = r λ). The velocity falls
//! to zero at BDC, `(π − φ_0)/ω` after t = 0, and turns negative after it: the slide goes
//! back up, the whole stroke (SPEC §6). The contact cannot pull, so the slide leaves the
//! blank holder unless the pump, turning backwards, lifts the cushion after it.
//!
//! **Servo** (a servo press changing speed during the stroke): `v_1` until t_c, then a
//! cosine blend to `v_2` over T, which keeps the acceleration finite (peak
//! π |v_2 − v_1| / (2T)):
//!
//! ```text
//! v(t) = v_1 + (v_2 − v_1) · (1 − cos(π σ)) / 2,   σ = clamp((t − t_c) / T, 0, 1)
//! ```
//!
//! A zero duration T is a jump at t_c.

use std::f64::consts::{PI, TAU};

/// A slider-crank drive (see the module docs). Angles in rad, the crank speed in rad/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Crank {
    /// Crank radius r, m (half the slide's stroke).
    pub radius: f64,
    /// Crank radius over connecting-rod length, λ = r/l, in (0, 1).
    pub rod_ratio: f64,
    /// Crank angular speed ω, rad/s (2π × strokes per second).
    pub speed: f64,
    /// Crank angle φ_0 at t = 0, rad from TDC.
    pub start_angle: f64,
}

impl Crank {
    /// Crank angle φ at time `t` (s), rad from TDC.
    pub fn angle(&self, t: f64) -> f64 {
        self.start_angle + self.speed * t
    }

    /// Slide velocity at time `t` (s), m/s, downward positive.
    pub fn velocity(&self, t: f64) -> f64 {
        let (sin, cos) = self.angle(t).sin_cos();
        let lambda = self.rod_ratio;
        let root = (1.0 - lambda * lambda * sin * sin).sqrt();
        // (λ/2) sin 2φ = λ sin φ cos φ.
        self.radius * self.speed * (sin + lambda * sin * cos / root)
    }

    /// Slide position below TDC at time `t` (s), m.
    pub fn position(&self, t: f64) -> f64 {
        let (sin, cos) = self.angle(t).sin_cos();
        let lambda = self.rod_ratio;
        let rod = self.radius / lambda;
        self.radius * (1.0 - cos) + rod * (1.0 - (1.0 - lambda * lambda * sin * sin).sqrt())
    }

    /// Time of the first bottom dead centre at or after t = 0, s (infinite when the
    /// crank stands still).
    pub fn bottom_dead_centre(&self) -> f64 {
        if self.speed > 0.0 {
            (PI - self.start_angle).rem_euclid(TAU) / self.speed
        } else {
            f64::INFINITY
        }
    }

    /// Why the crank cannot run, if it cannot: the rod ratio must lie in (0, 1) (else
    /// the rod cannot reach around the crank), radius and speed must be finite and ≥ 0.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rod_ratio > 0.0 && self.rod_ratio < 1.0) {
            return Err(format!("crank_rod_ratio must lie in (0, 1), got {}", self.rod_ratio));
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!("crank_radius must be finite and > 0, got {} m", self.radius));
        }
        if !(self.speed.is_finite() && self.speed >= 0.0) {
            return Err(format!("crank_speed must be finite and >= 0, got {} rad/s", self.speed));
        }
        if !self.start_angle.is_finite() {
            return Err(format!("crank_start_angle must be finite, got {} rad", self.start_angle));
        }
        Ok(())
    }
}

/// A servo press's speed change (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedChange {
    /// Slide velocity v_1 before the change, m/s.
    pub speed: f64,
    /// Slide velocity v_2 after the change, m/s.
    pub speed_2: f64,
    /// Start t_c of the change, s.
    pub change_time: f64,
    /// Duration T of the change, s (0: a jump).
    pub change_duration: f64,
}

impl SpeedChange {
    /// Slide velocity at time `t` (s), m/s.
    pub fn velocity(&self, t: f64) -> f64 {
        let elapsed = t - self.change_time;
        let sigma = if elapsed < 0.0 {
            0.0
        } else if elapsed >= self.change_duration {
            1.0
        } else {
            elapsed / self.change_duration
        };
        self.speed + (self.speed_2 - self.speed) * 0.5 * (1.0 - (PI * sigma).cos())
    }

    /// Why the change is not well defined, if it is not.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.change_duration.is_finite() && self.change_duration >= 0.0) {
            return Err(format!("slide_change_duration must be finite and >= 0, got {} s", self.change_duration));
        }
        for (name, value) in [("slide_speed", self.speed), ("slide_speed_2", self.speed_2), ("slide_change_time", self.change_time)] {
            if !value.is_finite() {
                return Err(format!("{name} must be finite, got {value}"));
            }
        }
        Ok(())
    }
}

/// The press slide's motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlideProfile {
    /// The velocity comes from the `slide_velocity` input.
    External,
    /// Constant velocity `speed`, m/s.
    Constant {
        /// Slide velocity, m/s (positive downward).
        speed: f64,
    },
    /// `amplitude · sin(2π · frequency · t)`.
    Sine {
        /// Velocity amplitude, m/s.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
    },
    /// A slider-crank press.
    Crank(Crank),
    /// A servo press changing speed.
    Servo(SpeedChange),
}

impl SlideProfile {
    /// Slide velocity at time `t` (s), m/s; `external` is used by [`SlideProfile::External`].
    pub fn velocity(&self, t: f64, external: f64) -> f64 {
        match *self {
            SlideProfile::External => external,
            SlideProfile::Constant { speed } => speed,
            SlideProfile::Sine {
                amplitude,
                frequency,
            } => amplitude * (TAU * frequency * t).sin(),
            SlideProfile::Crank(crank) => crank.velocity(t),
            SlideProfile::Servo(change) => change.velocity(t),
        }
    }

    /// Why the profile's parameters cannot describe a motion, if they cannot.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            SlideProfile::Crank(crank) => crank.validate(),
            SlideProfile::Servo(change) => change.validate(),
            _ => Ok(()),
        }
    }
}
