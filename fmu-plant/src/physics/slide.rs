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
//!
//! **Servo stroke** (a servo press's whole stroke, repeated): the slide's position is given
//! in the cushion's frame (downward positive, 0 at the cushion's top), so it needs no
//! reference to where the cushion starts. Each period T = 1/n (n strokes per second)
//! starts at the top x_T at rest and runs through ten segments of constant acceleration
//! (0 or ±a), so the velocity is continuous (a trapezoid) and the position is exact:
//!
//! ```text
//! 1 accelerate down     0 → v_a at +a        (v_a: approach speed)
//! 2 approach            v_a                  (left out, with a lower peak, when too short)
//! 3 slow down           v_a → v_d at −a      reaching the draw speed v_d at x_D (draw start)
//! 4 draw                v_d                  from x_D
//! 5 stop                v_d → 0 at −a        at rest exactly at x_B (bottom dead centre)
//! 6 dwell               0 at x_B for t_dwell
//! 7 accelerate up       0 → −v_r at −a       (v_r: return speed)
//! 8 return              −v_r                 (left out, with a lower peak, when too short)
//! 9 slow down           −v_r → 0 at +a       at rest exactly at x_T
//! 10 wait               0 at x_T until the period ends
//! ```
//!
//! Within a segment starting at τ_k at x_k, v_k: x = x_k + v_k (τ − τ_k) + a_k (τ − τ_k)²/2
//! with τ = t mod T, so the position is a closed form of t and strokes cannot drift. When
//! the approach is too short for v_a, its peak is v_p = √(a (x_D − x_T) + v_d²/2) (the two
//! ramps meet); the return's is √(a (x_B − x_T)).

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

/// A servo press's whole stroke, repeated (see the module docs): the parameters, in SI,
/// positions in the cushion's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoStroke {
    /// Strokes per second n (the period is 1/n), 1/s.
    pub stroke_rate: f64,
    /// Top position x_T, where each stroke starts and ends at rest, m.
    pub top_position: f64,
    /// Approach speed v_a, m/s.
    pub approach_speed: f64,
    /// Acceleration a of every ramp, m/s².
    pub acceleration: f64,
    /// Draw start x_D, where the slide has slowed to the draw speed, m.
    pub draw_start: f64,
    /// Draw speed v_d, m/s.
    pub draw_speed: f64,
    /// Bottom dead centre x_B, where the slide comes to rest, m.
    pub bdc_position: f64,
    /// Dwell at bottom dead centre, s.
    pub dwell_time: f64,
    /// Return speed v_r (upward), m/s.
    pub return_speed: f64,
}

/// One segment of constant acceleration of a [`ServoStroke`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Segment {
    /// Start, s from the start of the period.
    pub start: f64,
    /// Position at the start, m.
    pub position: f64,
    /// Velocity at the start, m/s.
    pub velocity: f64,
    /// Acceleration throughout, m/s².
    pub acceleration: f64,
}

/// Number of segments of a servo stroke (the module docs' table).
pub const SERVO_SEGMENTS: usize = 10;

/// A [`ServoStroke`] resolved into its segments, ready to be sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoPlan {
    /// The period T, s.
    pub period: f64,
    /// The segments in order; zero-length ones are kept so that each has its fixed index.
    pub segments: [Segment; SERVO_SEGMENTS],
}

impl ServoStroke {
    /// Why these parameters describe no stroke, if they do not; each message names the
    /// interface variable at fault.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            ("servo_strokes_per_minute", self.stroke_rate),
            ("servo_top_position", self.top_position),
            ("servo_approach_speed", self.approach_speed),
            ("servo_acceleration", self.acceleration),
            ("servo_draw_start", self.draw_start),
            ("servo_draw_speed", self.draw_speed),
            ("servo_bdc_position", self.bdc_position),
            ("servo_dwell_time", self.dwell_time),
            ("servo_return_speed", self.return_speed),
        ];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(format!("{name} must be finite, got {value}"));
            }
        }
        for (name, value) in [
            ("servo_strokes_per_minute", self.stroke_rate * 60.0),
            ("servo_approach_speed", self.approach_speed),
            ("servo_acceleration", self.acceleration),
            ("servo_draw_speed", self.draw_speed),
            ("servo_return_speed", self.return_speed),
        ] {
            if value <= 0.0 {
                return Err(format!("{name} must be > 0, got {value}"));
            }
        }
        if self.dwell_time < 0.0 {
            return Err(format!("servo_dwell_time must be >= 0, got {} s", self.dwell_time));
        }
        if self.approach_speed < self.draw_speed {
            return Err(format!(
                "servo_approach_speed = {} m/s must be >= servo_draw_speed = {} m/s (the slide slows down to draw)",
                self.approach_speed, self.draw_speed
            ));
        }
        // Reaching v_d from rest at a takes v_d²/(2a) of travel.
        let reach = self.draw_speed * self.draw_speed / (2.0 * self.acceleration);
        if self.draw_start - self.top_position < reach {
            return Err(format!(
                "servo_draw_start = {} m must lie at least {reach:.3e} m below servo_top_position = {} m \
                 (the travel servo_acceleration needs to reach servo_draw_speed)",
                self.draw_start, self.top_position
            ));
        }
        if self.bdc_position - self.draw_start < reach {
            return Err(format!(
                "servo_bdc_position = {} m must lie at least {reach:.3e} m below servo_draw_start = {} m \
                 (the travel servo_acceleration needs to stop from servo_draw_speed)",
                self.bdc_position, self.draw_start
            ));
        }
        let plan = self.plan_unchecked();
        let busy = plan.segments[SERVO_SEGMENTS - 1].start;
        if busy > plan.period {
            return Err(format!(
                "the servo stroke takes {busy:.4} s, longer than its period 60 / servo_strokes_per_minute = {:.4} s \
                 (fewer strokes per minute, or faster servo_approach_speed, servo_draw_speed, servo_return_speed, \
                 servo_acceleration, or a shorter servo_dwell_time)",
                plan.period
            ));
        }
        Ok(())
    }

    /// The stroke's segments (see the module docs); the parameters must have passed
    /// [`validate`](Self::validate), else the plan is meaningless (but finite or NaN, never
    /// a panic).
    pub fn plan_unchecked(&self) -> ServoPlan {
        let a = self.acceleration;
        let (v_d, x_t) = (self.draw_speed, self.top_position);
        // Peak of the approach: v_a, or lower where the two ramps would overlap.
        let v_p = self.approach_speed.min((a * (self.draw_start - x_t) + 0.5 * v_d * v_d).sqrt());
        let approach = (self.draw_start - x_t) - v_p * v_p / (2.0 * a) - (v_p * v_p - v_d * v_d) / (2.0 * a);
        let draw = (self.bdc_position - self.draw_start) - v_d * v_d / (2.0 * a);
        let v_q = self.return_speed.min((a * (self.bdc_position - x_t)).sqrt());
        let back = (self.bdc_position - x_t) - v_q * v_q / a;
        // (duration, acceleration) of segments 1–9; velocities follow from them.
        let pieces = [
            (v_p / a, a),
            (approach.max(0.0) / v_p, 0.0),
            ((v_p - v_d) / a, -a),
            (draw.max(0.0) / v_d, 0.0),
            (v_d / a, -a),
            (self.dwell_time, 0.0),
            (v_q / a, -a),
            (back.max(0.0) / v_q, 0.0),
            (v_q / a, a),
        ];
        let mut segments = [Segment::default(); SERVO_SEGMENTS];
        let (mut t, mut x, mut v) = (0.0, x_t, 0.0);
        for (k, &(duration, acceleration)) in pieces.iter().enumerate() {
            segments[k] = Segment { start: t, position: x, velocity: v, acceleration };
            x += v * duration + 0.5 * acceleration * duration * duration;
            v += acceleration * duration;
            t += duration;
        }
        // The wait at the top: at rest at x_T itself, not at the sum's rounding of it.
        segments[SERVO_SEGMENTS - 1] = Segment { start: t, position: x_t, velocity: 0.0, acceleration: 0.0 };
        // Segments 3 and 5 end at v_d and 0 by construction; pin them against rounding so
        // that the draw runs at exactly v_d and the dwell sits exactly at x_B.
        segments[3].velocity = v_d;
        segments[3].position = self.draw_start;
        segments[5] = Segment { velocity: 0.0, position: self.bdc_position, ..segments[5] };
        segments[6].position = self.bdc_position;
        ServoPlan { period: 1.0 / self.stroke_rate, segments }
    }
}

impl ServoPlan {
    /// The slide's position (m) and velocity (m/s) at time `t` (s; the first period starts
    /// at t = 0).
    pub fn sample(&self, t: f64) -> (f64, f64) {
        let tau = t.rem_euclid(self.period);
        // The last segment that has started; ten segments, so a linear walk.
        let mut k = 0;
        while k + 1 < SERVO_SEGMENTS && self.segments[k + 1].start <= tau {
            k += 1;
        }
        let seg = &self.segments[k];
        let e = tau - seg.start;
        (seg.position + seg.velocity * e + 0.5 * seg.acceleration * e * e, seg.velocity + seg.acceleration * e)
    }

    /// Time from the start of a period at which the slide first reaches position `x` (m)
    /// on its way down, s; `None` when it never gets there.
    pub fn time_at_position_down(&self, x: f64) -> Option<f64> {
        for k in 0..5 {
            let seg = &self.segments[k];
            let end = self.segments[k + 1];
            if x >= seg.position && x <= end.position {
                let (v, a, d) = (seg.velocity, seg.acceleration, x - seg.position);
                // Solve d = v e + a e²/2 for the first e ≥ 0.
                let e = if a == 0.0 { d / v } else { (-v + (v * v + 2.0 * a * d).max(0.0).sqrt()) / a };
                return Some(seg.start + e);
            }
        }
        None
    }
}

/// The slide at one instant as a profile gives it: its velocity, and its position where
/// the profile gives that in closed form (the servo stroke), so that the integrator takes
/// the position from there instead of integrating the velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlideSample {
    /// Slide velocity, m/s (positive downward).
    pub velocity: f64,
    /// Slide position in the cushion's frame, m, when the profile prescribes it.
    pub position: Option<f64>,
}

impl SlideSample {
    /// A sample of a velocity-only profile.
    pub fn velocity(velocity: f64) -> Self {
        Self { velocity, position: None }
    }
}

/// The press slide's motion.
// The servo stroke's resolved segments make its variant the large one (a few hundred
// bytes); a profile is built on the stack once per communication step and passed by
// reference, and boxing it would allocate in every step instead.
#[allow(clippy::large_enum_variant)]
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
    /// A servo press's whole stroke, repeated, its position in closed form.
    ServoStroke(ServoPlan),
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
            SlideProfile::ServoStroke(plan) => plan.sample(t).1,
        }
    }

    /// The slide at time `t` (s): its velocity as [`velocity`](Self::velocity), and its
    /// position where the profile prescribes it.
    #[inline]
    pub fn sample(&self, t: f64, external: f64) -> SlideSample {
        match self {
            SlideProfile::ServoStroke(plan) => {
                let (position, velocity) = plan.sample(t);
                SlideSample { velocity, position: Some(position) }
            }
            _ => SlideSample::velocity(self.velocity(t, external)),
        }
    }

    /// The farthest the slide ever moves down from where it starts, m, or `None` where
    /// that is unbounded or not known beforehand (a slide that keeps coming down, an
    /// external press, the servo stroke, whose positions are absolute). A slide starting
    /// `initial_gap` above the blank holder never reaches it when this is smaller.
    pub fn deepest_descent(&self) -> Option<f64> {
        match *self {
            SlideProfile::External | SlideProfile::ServoStroke(_) => None,
            SlideProfile::Constant { speed } => (speed <= 0.0).then_some(0.0),
            // x(t) = A/ω (1 − cos ωt): down to 2A/ω in the first half period, back after it.
            SlideProfile::Sine { amplitude, frequency } => {
                Some(if amplitude > 0.0 && frequency > 0.0 { 2.0 * amplitude / (TAU * frequency) } else { 0.0 })
            }
            // The crank goes on to bottom dead centre, 2r below top dead centre.
            SlideProfile::Crank(crank) => {
                Some(if crank.speed > 0.0 { 2.0 * crank.radius - crank.position(0.0) } else { 0.0 })
            }
            SlideProfile::Servo(change) => {
                if change.speed_2 > 0.0 {
                    return None;
                }
                // After the change the slide rises or stands: the deepest point lies before
                // its end. Integrated finely (this runs once, at initialization).
                let end = change.change_time.max(0.0) + change.change_duration;
                let steps = 10_000;
                let dt = end / steps as f64;
                let (mut x, mut deepest) = (0.0_f64, 0.0_f64);
                for k in 0..steps {
                    let t = k as f64 * dt;
                    x += 0.5 * dt * (change.velocity(t) + change.velocity(t + dt));
                    deepest = deepest.max(x);
                }
                Some(deepest)
            }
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
