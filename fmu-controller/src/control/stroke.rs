//! The stroke sequencer (SPEC §6): standby, pre-acceleration, draw, lock at bottom dead
//! centre (BDC) and return, one press stroke after the other.
//!
//! **A sequencer is data.** The phases are [`Phase`]; what ends a phase is a set of
//! Boolean [`Conditions`] computed once per sample from the measurements; the moves
//! between phases are the one function [`transition`], a table of
//! (phase, condition, next phase). Everything the sequencer remembers is in
//! [`Sequencer::memory`], part of the saved FMU state.
//!
//! **Phase controllers.** The draw runs the strategy's pressure law (ESO-MPC, MPC or
//! PID) on the pressure profile `p_ref(s)`, `s = x_p − x_contact`. Every other phase is
//! a position loop through the pump: with the chamber's pressure nearly steady, the
//! cushion moves at the pump's flow over the piston area, so
//!
//! ```text
//! u = 60/D_p · (A_p (v_ref + k_x (x_ref − x_p)) + C_t p_L) − k_g · max(0, p_min − p_L)      (rpm)
//! ```
//!
//! with the velocity feed-forward `v_ref` of a rate- and acceleration-limited position
//! reference `x_ref`, a proportional correction `k_x = 20 1/s` (818 rpm per mm: a 5 µm
//! position noise moves the command by 4 rpm; 20 rad/s sits a decade below the cushion's
//! oil–mass mode at ≈ 200 rad/s and, in contact, the contact's compliance leaves a fifth
//! of it, still a loop that holds a slow slide), the leakage's flow `C_t p_L`, and a
//! minimum-pressure guard (`p_min = 2 bar`, `k_g = 30 rpm/bar`) that slows the pump
//! before the oil cavitates. No integral: the leakage is fed forward and a resting
//! cushion's friction needs no flow, so the steady error is a few µm.
//!
//! | phase | reference | ends when (condition) |
//! |---|---|---|
//! | standby | toward `standby_position` at ≤ `return_speed`, ≤ 0.5 m/s² | contact, or pre-acceleration due |
//! | pre-acceleration | velocity ramps at ≤ `preacceleration_limit` to `preacceleration_ratio` × the slide's speed | contact |
//! | draw | pressure profile (the strategy's law) | BDC |
//! | lock | holds the BDC position (the contact relaxes as the slide rises; no lift) | `lock_time` over |
//! | return | toward `standby_position` at ≤ `return_speed`, ≤ 0.5 m/s², ≥ 5 mm below the slide | at standby |
//!
//! **Conditions.** *Contact*: the measured pressure rises 4 bar above its low-passed
//! value outside the draw (13 σ of the sensor noise; a 40 mm/s impact passes it in
//! ≈ 3 ms), or, with `use_slide_position`, the slide is within 10 µm (2 σ of the
//! position noise) of the cushion. *Pre-acceleration due* (with `use_slide_position`,
//! ratio > 0): the slide approaches faster than 2 mm/s and the gap is at most what the
//! ramp closes, `v_s T_a (1 − r/2)` with `T_a = r v_s / a_max`, plus 15 ms of the
//! slide's travel (the sample delay, the drive's lag and the velocity filter): starting
//! early is safe, the slide then catches a cushion moving at r v_s. *BDC*: with the
//! slide input, the slide's velocity (a 5 ms low-pass of its finite difference) below
//! −1 mm/s; without it, the cushion's estimated velocity below 1 mm/s after it had
//! exceeded 5 mm/s in the draw. *Lock over*: `lock_time` spent in the lock. *At
//! standby*: the reference has arrived and the cushion is within 0.5 mm of it.
//!
//! **Speeds.** The return needs the pump to run backwards, so in stroke mode the lowest
//! speed is `speed_min` when it is negative and `−speed_max` otherwise
//! ([`stroke_speed_min`]); the rate limit and the highest speed are §3's, in every
//! phase, and the controller's final clamp applies to every command, so a change of
//! phase never moves the command by more than the rate limit.

use super::controller::{Command, Controller, Estimates, Measurements};
use super::model::{ModelParams, PA_PER_BAR};

/// Largest number of profile points.
pub const MAX_PROFILE_POINTS: usize = 8;

/// Position loop gain k_x, 1/s (module docs).
const POSITION_GAIN: f64 = 20.0;
/// Minimum-pressure guard: below this the pump is slowed, Pa.
const GUARD_PRESSURE: f64 = 2.0 * PA_PER_BAR;
/// Minimum-pressure guard gain, rpm per Pa.
const GUARD_GAIN: f64 = 30.0 / PA_PER_BAR;
/// Acceleration of the standby and return references, m/s².
const TRAVEL_ACCELERATION: f64 = 0.5;
/// Pressure rise above the low-passed pressure that means contact, Pa.
const CONTACT_RISE: f64 = 4.0 * PA_PER_BAR;
/// Time constant of the low-passed pressure outside the draw, s.
const BASELINE_FILTER: f64 = 0.02;
/// Slide within this distance of the cushion: contact, m.
const SLIDE_CONTACT_TOLERANCE: f64 = 1e-5;
/// Time constant of the slide velocity's low-pass, s.
const SLIDE_FILTER: f64 = 0.005;
/// The slide approaches when it moves down faster than this, m/s.
const APPROACH_SPEED: f64 = 2e-3;
/// Lags between deciding to pre-accelerate and the cushion moving, s.
const PREACCELERATION_LAG: f64 = 0.03;
/// Largest position error the pre-acceleration's reference keeps, m: while the cushion
/// breaks away (friction, the oil's decompression) the reference waits for it instead of
/// running ahead and making the loop catch up with a surge.
const PREACCELERATION_ERROR: f64 = 2e-4;
/// Pressure above the pre-contact pressure at which the lock releases the oil, Pa…
const RELEASE_MARGIN: f64 = 1.0 * PA_PER_BAR;
/// …and the release's gain, rpm per Pa.
const RELEASE_GAIN: f64 = 20.0 / PA_PER_BAR;
/// Gain of the pressure's high-pass in the position loop, rpm per Pa (module docs,
/// "Damping").
const DAMPING_GAIN: f64 = 100.0 / PA_PER_BAR;
/// Time constant of the low-pass the high-pass subtracts, s.
const DAMPING_FILTER: f64 = 0.05;
/// Pressure rise above the low-passed pressure that means the return presses on the
/// slide, Pa: above the 4.4 bar the friction adds when the cushion starts to rise.
const RETURN_TOUCH: f64 = 10.0 * PA_PER_BAR;
/// A return that presses on the slide (no slide input) backs off this far, m.
const RETURN_BACKOFF: f64 = 5e-4;
/// The slide reverses when its velocity falls below minus this, m/s.
const REVERSE_SPEED: f64 = 5e-4;
/// Without the slide input: the draw has moved once the velocity exceeded this, m/s…
const MOVING_SPEED: f64 = 5e-3;
/// …and it has stopped (BDC) when the velocity falls below this, m/s.
const STOPPED_SPEED: f64 = 1e-3;
/// The return stays this far below the slide (with the slide input), m.
const RETURN_MARGIN: f64 = 5e-3;
/// At standby when the cushion is this close to it, m.
const STANDBY_TOLERANCE: f64 = 5e-4;

/// Where the stroke is: the `cycle_phase` output's values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    /// Stroke mode off (SPEC §3 alone).
    #[default]
    Off,
    /// Holding `standby_position`, waiting for the slide.
    Standby,
    /// Moving down to meet the slide softly.
    PreAcceleration,
    /// Tracking the pressure profile over the stroke.
    Draw,
    /// Holding the BDC position while the slide leaves.
    Lock,
    /// Rising to `standby_position`.
    Return,
}

impl Phase {
    /// All phases in code order.
    pub const ALL: [Phase; 6] = [Phase::Off, Phase::Standby, Phase::PreAcceleration, Phase::Draw, Phase::Lock, Phase::Return];

    /// The `cycle_phase` value: 0 off, 1 standby, 2 pre-acceleration, 3 draw, 4 lock, 5 return.
    pub fn code(self) -> i32 {
        match self {
            Phase::Off => 0,
            Phase::Standby => 1,
            Phase::PreAcceleration => 2,
            Phase::Draw => 3,
            Phase::Lock => 4,
            Phase::Return => 5,
        }
    }

    /// The phase whose [`code`](Self::code) is `code`.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.code() == code)
    }
}

/// What ends a phase, evaluated once per sample (module docs, "Conditions").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Conditions {
    /// The slide has met the cushion.
    pub contact: bool,
    /// The approaching slide is within the distance pre-acceleration needs.
    pub preacceleration_due: bool,
    /// The slide has reversed after the draw.
    pub bottom_dead_centre: bool,
    /// The lock has lasted `lock_time`.
    pub lock_over: bool,
    /// The cushion has arrived at `standby_position`.
    pub at_standby: bool,
}

/// The sequencer's table: the phase that follows `phase` under `c` (itself when no
/// row applies). Rows are tried in order.
pub fn transition(phase: Phase, c: &Conditions) -> Phase {
    use Phase::*;
    match (phase, c) {
        (Standby, Conditions { contact: true, .. }) => Draw,
        (Standby, Conditions { preacceleration_due: true, .. }) => PreAcceleration,
        (PreAcceleration, Conditions { contact: true, .. }) => Draw,
        (Draw, Conditions { bottom_dead_centre: true, .. }) => Lock,
        (Lock, Conditions { lock_over: true, .. }) => Return,
        (Return, Conditions { at_standby: true, .. }) => Standby,
        (phase, _) => phase,
    }
}

/// The stroke's parameters (SI: m, m/s, m/s², s, Pa).
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeParams {
    /// Whether the sequencer runs (`stroke_mode` = 1).
    pub enabled: bool,
    /// Position held in standby, m below the top.
    pub standby_position: f64,
    /// Cushion speed at contact over the slide's, 0–1.
    pub preacceleration_ratio: f64,
    /// Largest acceleration of the pre-acceleration, m/s².
    pub preacceleration_limit: f64,
    /// Number of profile points used, 0–8 (0: the §3 reference sources).
    pub profile_points: i32,
    /// Stroke from contact of each profile point, m.
    pub profile_stroke: [f64; MAX_PROFILE_POINTS],
    /// Pressure of each profile point, Pa.
    pub profile_pressure: [f64; MAX_PROFILE_POINTS],
    /// Time held at BDC, s.
    pub lock_time: f64,
    /// Highest speed of the return (and of the way to standby), m/s.
    pub return_speed: f64,
    /// Whether the `slide_position` input is connected and used.
    pub use_slide_position: bool,
}

impl Default for StrokeParams {
    /// Off; standby 10 mm below the top; r = 0.7 at ≤ 1.5 m/s²; one point, 100 bar from
    /// contact on (the unused points 10 mm apart at 100 bar, so raising
    /// `profile_points` alone gives a valid flat profile); 1 s lock; 30 mm/s return.
    ///
    /// Why: 10 mm leaves room above for the return's landing (its braking distance at
    /// 0.5 m/s² is 0.9 mm) and stays clear of the top end stop. 1.5 m/s² is half of what
    /// the rate limit lets the pump's flow change (100 rpm/ms ≙ 3.1 m/s²), so the loop has
    /// headroom, and costs 1.3 bar of pressure while accelerating. 100 bar from contact is
    /// SPEC §4's E1 build started by the impact itself, a sensible first stroke. 30 mm/s
    /// is two thirds of the pump's 46 mm/s at 1500 rpm, leaving the position loop
    /// 500 rpm to correct with. 1 s: without the slide input the return cannot see the
    /// slide, and a 3 strokes/min crank (r = 0.15 m) rising from BDC needs 0.8 s before a
    /// cushion returning at 30 mm/s can no longer catch it.
    fn default() -> Self {
        let mut profile_stroke = [0.0; MAX_PROFILE_POINTS];
        for (k, s) in profile_stroke.iter_mut().enumerate() {
            *s = 0.01 * k as f64;
        }
        Self {
            enabled: false,
            standby_position: 0.01,
            preacceleration_ratio: 0.7,
            preacceleration_limit: 1.5,
            profile_points: 1,
            profile_stroke,
            profile_pressure: [100.0 * PA_PER_BAR; MAX_PROFILE_POINTS],
            lock_time: 1.0,
            return_speed: 0.03,
            use_slide_position: false,
        }
    }
}

impl StrokeParams {
    /// Checks every value against its range and the profile's order, for a cylinder of
    /// stroke `model_stroke` (m); the message names the interface variable.
    pub fn validate(&self, model_stroke: f64) -> Result<(), String> {
        let n = self.profile_points;
        if !(0..=MAX_PROFILE_POINTS as i32).contains(&n) {
            return Err(format!("profile_points must lie in 0..{MAX_PROFILE_POINTS}, got {n}"));
        }
        let s = self.standby_position;
        if !(s.is_finite() && (0.0..=model_stroke).contains(&s)) {
            return Err(format!("standby_position must lie in [0, model_stroke = {model_stroke}] m, got {s} m"));
        }
        let r = self.preacceleration_ratio;
        if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
            return Err(format!("preacceleration_ratio must lie in [0, 1], got {r}"));
        }
        for (name, v) in [
            ("preacceleration_limit", self.preacceleration_limit),
            ("lock_time", self.lock_time),
            ("return_speed", self.return_speed),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be finite and >= 0, got {v}"));
            }
        }
        if self.enabled && self.preacceleration_ratio > 0.0 && self.use_slide_position && self.preacceleration_limit <= 0.0 {
            return Err("preacceleration_limit must be > 0 when pre-acceleration is on (preacceleration_ratio > 0 with use_slide_position)".into());
        }
        for k in 0..n as usize {
            let (stroke, pressure) = (self.profile_stroke[k], self.profile_pressure[k]);
            if !(stroke.is_finite() && stroke >= 0.0) {
                return Err(format!("profile_stroke_{} must be finite and >= 0, got {stroke} m", k + 1));
            }
            if k > 0 && stroke <= self.profile_stroke[k - 1] {
                return Err(format!(
                    "profile_stroke_{} = {stroke} m must exceed profile_stroke_{} = {} m (the points must increase)",
                    k + 1,
                    k,
                    self.profile_stroke[k - 1]
                ));
            }
            if !(pressure.is_finite() && (0.0..=MAX_PRESSURE).contains(&pressure)) {
                return Err(format!("profile_pressure_{} must lie in [0, 400] bar, got {} bar", k + 1, pressure / PA_PER_BAR));
            }
        }
        Ok(())
    }

    /// The profile's pressure at stroke `s` from contact (m), Pa: linear between the
    /// points, held before the first and after the last. `None` without points.
    pub fn profile_at(&self, s: f64) -> Option<f64> {
        let n = self.profile_points.clamp(0, MAX_PROFILE_POINTS as i32) as usize;
        let (stroke, pressure) = (&self.profile_stroke[..n], &self.profile_pressure[..n]);
        let last = n.checked_sub(1)?;
        if s <= stroke[0] {
            return Some(pressure[0]);
        }
        if s >= stroke[last] {
            return Some(pressure[last]);
        }
        let k = stroke.partition_point(|&x| x <= s);
        let (s0, s1, p0, p1) = (stroke[k - 1], stroke[k], pressure[k - 1], pressure[k]);
        Some(p0 + (p1 - p0) * (s - s0) / (s1 - s0))
    }
}

/// Highest profile pressure, Pa (the reference parameters' range).
const MAX_PRESSURE: f64 = 400.0 * PA_PER_BAR;

/// The lowest pump speed in stroke mode (module docs, "Speeds"), rpm.
pub fn stroke_speed_min(speed_min: f64, speed_max: f64) -> f64 {
    if speed_min < 0.0 { speed_min } else { -speed_max }
}

/// Where the pressure reference of the draw comes from when `profile_points` = 0.
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    /// The §3 reference at this sample, Pa.
    pub value: f64,
    /// Its preview over the horizon when the FMU knows it (built-in profiles).
    pub preview: Option<&'a [f64]>,
}

/// The sequencer's state. Allocation-free per sample (the preview buffer is sized once).
#[derive(Clone, Debug)]
pub struct Sequencer {
    params: StrokeParams,
    model: ModelParams,
    ts: f64,
    phase: Phase,
    /// Samples spent in the current phase.
    phase_samples: u64,
    /// Position reference, m, and its velocity, m/s.
    x_ref: f64,
    v_ref: f64,
    /// Where the draw began and the lock holds, m.
    x_contact: f64,
    x_bdc: f64,
    /// The last slide position (NaN before the first sample) and the slide velocity.
    slide_last: f64,
    slide_velocity: f64,
    /// Low-passed pressure outside the draw (NaN before the first sample), Pa.
    baseline: f64,
    /// Whether the draw has moved faster than `MOVING_SPEED`.
    moved: bool,
    /// Whether this sample's pressure is above the contact threshold.
    pressed: bool,
    /// The return's speed limit, m/s: `return_speed`, halved at each touch of the slide.
    speed_cap: f64,
    /// Low-passed pressure for the loop's damping (NaN before the first sample), Pa.
    slow_pressure: f64,
    /// The pressure reference of the last sample, Pa.
    reference: f64,
    /// The profile over the MPC's horizon, Pa.
    preview: Vec<f64>,
}

/// Length of [`Sequencer::memory`].
pub const MEMORY_LEN: usize = 14;

impl Sequencer {
    /// A sequencer in standby for `params`, the controller's prediction model `model`
    /// (for A_p, D_p, C_t), sample time `ts` (s) and MPC horizon `horizon`.
    pub fn new(params: StrokeParams, model: ModelParams, ts: f64, horizon: usize) -> Self {
        Self {
            params,
            model,
            ts,
            phase: Phase::Standby,
            phase_samples: 0,
            x_ref: f64::NAN,
            v_ref: 0.0,
            x_contact: 0.0,
            x_bdc: 0.0,
            slide_last: f64::NAN,
            slide_velocity: 0.0,
            baseline: f64::NAN,
            moved: false,
            pressed: false,
            slow_pressure: f64::NAN,
            speed_cap: 0.0,
            reference: 0.0,
            preview: vec![0.0; horizon.max(1)],
        }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The pressure reference of the last sample, Pa (in the position phases: the
    /// measured pressure, since no pressure is commanded there).
    pub fn reference(&self) -> f64 {
        self.reference
    }

    /// The position reference of the last sample, m (NaN in the draw).
    pub fn position_reference(&self) -> f64 {
        if self.phase == Phase::Draw { f64::NAN } else { self.x_ref }
    }

    /// The slide's velocity estimate, m/s (0 without the slide input).
    pub fn slide_velocity(&self) -> f64 {
        self.slide_velocity
    }

    /// Everything the sequencer carries from one sample to the next, for saved states.
    pub fn memory(&self) -> [f64; MEMORY_LEN] {
        [
            f64::from(self.phase.code()),
            self.phase_samples as f64,
            self.x_ref,
            self.v_ref,
            self.x_contact,
            self.x_bdc,
            self.slide_last,
            self.slide_velocity,
            self.baseline,
            f64::from(u8::from(self.moved)),
            self.reference,
            f64::from(u8::from(self.pressed)),
            self.slow_pressure,
            self.speed_cap,
        ]
    }

    /// Restores what [`memory`](Self::memory) returned.
    pub fn set_memory(&mut self, m: &[f64]) -> Result<(), String> {
        if m.len() != MEMORY_LEN {
            return Err(format!("the sequencer memory has {} values, not {MEMORY_LEN}", m.len()));
        }
        self.phase = Phase::from_code(m[0] as i32).ok_or_else(|| format!("no cycle phase {}", m[0]))?;
        self.phase_samples = m[1] as u64;
        self.x_ref = m[2];
        self.v_ref = m[3];
        self.x_contact = m[4];
        self.x_bdc = m[5];
        self.slide_last = m[6];
        self.slide_velocity = m[7];
        self.baseline = m[8];
        self.moved = m[9] != 0.0;
        self.reference = m[10];
        self.pressed = m[11] != 0.0;
        self.slow_pressure = m[12];
        self.speed_cap = m[13];
        Ok(())
    }

    /// The conditions of this sample (module docs), from the measured pressure `p` (Pa)
    /// and position `x` (m), the slide position `x_s` (m) and the velocity estimate `v`
    /// (m/s). Advances the slide and pressure filters.
    fn conditions(&mut self, p: f64, x: f64, x_s: f64, v: f64) -> Conditions {
        let sp = &self.params;
        let use_slide = sp.use_slide_position && x_s.is_finite();
        if use_slide {
            if self.slide_last.is_finite() {
                let raw = (x_s - self.slide_last) / self.ts;
                self.slide_velocity += (1.0 - (-self.ts / SLIDE_FILTER).exp()) * (raw - self.slide_velocity);
            }
            self.slide_last = x_s;
        }
        if !self.baseline.is_finite() {
            self.baseline = p;
        }
        let threshold = if self.phase == Phase::Return { RETURN_TOUCH } else { CONTACT_RISE };
        let pressed = p - self.baseline > threshold;
        self.pressed = pressed;
        // The pressure before contact: followed while the cushion waits, held while it
        // accelerates (the acceleration and the breakaway move the pressure by a few bar,
        // which must not look like contact), in the draw, the lock and the return.
        if self.phase == Phase::Standby {
            self.baseline += (1.0 - (-self.ts / BASELINE_FILTER).exp()) * (p - self.baseline);
        }
        let touching = use_slide && x_s >= x - SLIDE_CONTACT_TOLERANCE;
        let v_s = self.slide_velocity;
        let r = sp.preacceleration_ratio;
        let preacceleration_due = use_slide && r > 0.0 && sp.preacceleration_limit > 0.0 && v_s > APPROACH_SPEED && {
            let ramp = r * v_s / sp.preacceleration_limit;
            x - x_s <= v_s * ramp * (1.0 - 0.5 * r) + v_s * PREACCELERATION_LAG
        };
        if self.phase == Phase::Draw && v > MOVING_SPEED {
            self.moved = true;
        }
        let bottom_dead_centre = if use_slide { v_s < -REVERSE_SPEED } else { self.moved && v < STOPPED_SPEED };
        let arrived = self.v_ref == 0.0 && self.x_ref == sp.standby_position;
        Conditions {
            contact: pressed || touching,
            preacceleration_due,
            bottom_dead_centre,
            lock_over: self.phase_samples as f64 * self.ts >= sp.lock_time - 1e-9 * self.ts,
            at_standby: arrived && (x - sp.standby_position).abs() <= STANDBY_TOLERANCE,
        }
    }

    /// Moves to `next` (a phase other than the current one) at the measured position
    /// `x` (m) and pressure `p` (Pa).
    fn enter(&mut self, next: Phase, x: f64, p: f64) {
        match next {
            Phase::Standby => {
                // The waiting cushion's pressure, not the landing's or the last stroke's.
                self.baseline = p;
                if !self.x_ref.is_finite() {
                    self.x_ref = x;
                    self.v_ref = 0.0;
                }
            }
            Phase::Draw => {
                self.x_contact = x;
                self.moved = false;
            }
            Phase::Return => {
                self.speed_cap = self.params.return_speed;
            }
            Phase::Lock => {
                self.x_bdc = x;
                self.x_ref = x;
                self.v_ref = 0.0;
            }
            Phase::PreAcceleration | Phase::Off => {
                if !self.x_ref.is_finite() || self.phase == Phase::Draw {
                    self.x_ref = x;
                    self.v_ref = 0.0;
                }
            }
        }
        self.phase = next;
        self.phase_samples = 0;
    }

    /// Moves the position reference one sample toward `target` (m) at no more than
    /// `speed` (m/s) and `TRAVEL_ACCELERATION`, braking to arrive at rest.
    fn travel(&mut self, target: f64, speed: f64) {
        let (a, ts) = (TRAVEL_ACCELERATION, self.ts);
        let d = target - self.x_ref;
        // The speed from which braking by `a T` per sample stops at the target: the
        // distance braked from v is `T (v + (v − aT) + …) ≈ v²/(2a) + vT/2`.
        let at = a * ts;
        let braking = at * ((0.25 + 2.0 * d.abs() / (at * ts)).sqrt() - 0.5);
        let wanted = d.signum() * speed.min(braking);
        self.v_ref += (wanted - self.v_ref).clamp(-a * ts, a * ts);
        // Arrival: this sample's travel reaches the target (the braking speed there is
        // below 2 a T, so the snap to rest stays within twice the acceleration limit).
        if self.v_ref * d >= 0.0 && d.abs() <= self.v_ref.abs() * ts {
            self.x_ref = target;
            self.v_ref = 0.0;
        } else {
            self.x_ref += self.v_ref * ts;
        }
    }

    /// The position loop's command (module docs), rpm.
    fn position_law(&mut self, x: f64, p: f64) -> f64 {
        if !self.slow_pressure.is_finite() {
            self.slow_pressure = p;
        }
        self.slow_pressure += (1.0 - (-self.ts / DAMPING_FILTER).exp()) * (p - self.slow_pressure);
        // Not in the lock: there the pressure is meant to fall, and the damping would
        // hold the release back.
        let damping = if self.phase == Phase::Lock { 0.0 } else { DAMPING_GAIN * (p - self.slow_pressure) };
        let md = &self.model;
        // The pump passes the piston's flow less what leaks (SPEC §3's u_ss).
        let flow = md.piston_area * (self.v_ref + POSITION_GAIN * (self.x_ref - x)) - md.leakage_coefficient * p;
        60.0 * flow / md.pump_displacement + damping - GUARD_GAIN * (GUARD_PRESSURE - p).max(0.0)
    }

    /// One sample: the conditions, the transition, the phase's law. `m` holds the
    /// measurements (its `pressure_ref` is replaced by the phase's), `slide_position` the
    /// input (m, ignored without `use_slide_position`), `source` the §3 reference for a
    /// draw without profile points.
    pub fn sample(&mut self, controller: &mut Controller, m: &Measurements, slide_position: f64, source: Source<'_>) -> Command {
        if !(m.pressure.is_finite() && m.position.is_finite()) {
            // The controller repeats its last command for unusable measurements.
            return controller.sample_commanded(m, |e| e.command);
        }
        let (p, x) = (m.pressure, m.position);
        if !self.x_ref.is_finite() {
            // The first sample: the position reference starts where the cushion is.
            self.x_ref = x;
            self.v_ref = 0.0;
        }
        let v = controller.last_command().velocity_estimate;
        let c = self.conditions(p, x, slide_position, v);
        let next = transition(self.phase, &c);
        if next != self.phase {
            self.enter(next, x, p);
        }
        self.phase_samples += 1;
        let sp = &self.params;
        match self.phase {
            Phase::Draw => {
                // The damping's filter restarts from the pressure when the loop resumes.
                self.slow_pressure = f64::NAN;
                let s = x - self.x_contact;
                let command = if let Some(p_ref) = sp.profile_at(s) {
                    let ts = self.ts;
                    for (i, r) in self.preview.iter_mut().enumerate() {
                        *r = sp.profile_at(s + v * (i + 2) as f64 * ts).unwrap_or(p_ref);
                    }
                    self.reference = p_ref;
                    controller.sample_previewed(&Measurements { pressure_ref: p_ref, ..*m }, &self.preview)
                } else {
                    self.reference = source.value;
                    let m = Measurements { pressure_ref: source.value, ..*m };
                    match source.preview {
                        Some(preview) => controller.sample_previewed(&m, preview),
                        None => controller.sample(&m),
                    }
                };
                return command;
            }
            Phase::Standby => {
                let (target, speed) = (sp.standby_position, sp.return_speed);
                self.travel(target, speed);
            }
            Phase::PreAcceleration => {
                let wanted = sp.preacceleration_ratio * self.slide_velocity.max(0.0);
                let step = sp.preacceleration_limit * self.ts;
                self.v_ref += (wanted - self.v_ref).clamp(-step, step);
                self.x_ref = x + (self.x_ref + self.v_ref * self.ts - x).clamp(-PREACCELERATION_ERROR, PREACCELERATION_ERROR);
            }
            Phase::Lock => {
                self.x_ref = self.x_bdc;
                self.v_ref = 0.0;
            }
            Phase::Return => {
                let mut target = sp.standby_position;
                if sp.use_slide_position && slide_position.is_finite() {
                    target = target.max(slide_position + RETURN_MARGIN);
                }
                let speed = self.speed_cap.min(sp.return_speed);
                if self.pressed {
                    // Pressing on the slide: it rises slower than the return, so wait
                    // below it and go on at half the speed (the guard for a return
                    // without the slide input).
                    if self.v_ref != 0.0 {
                        self.speed_cap = 0.5 * self.v_ref.abs();
                    }
                    self.v_ref = 0.0;
                    self.x_ref = self.x_ref.max(x + RETURN_BACKOFF);
                } else {
                    self.travel(target, speed);
                }
            }
            Phase::Off => {}
        }
        self.reference = p;
        let mut u = self.position_law(x, p);
        if self.phase == Phase::Lock {
            // Release the oil down to the pressure that held the cushion before contact,
            // so that the part is not lifted into the rising slide.
            u += RELEASE_GAIN * (p - self.baseline - RELEASE_MARGIN).max(0.0);
        }
        controller.sample_commanded(&Measurements { pressure_ref: p, ..*m }, |_: &Estimates| u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn only(set: impl FnOnce(&mut Conditions)) -> Conditions {
        let mut c = Conditions::default();
        set(&mut c);
        c
    }

    #[test]
    fn each_transition_alone() {
        use Phase::*;
        let rows: [(Phase, Conditions, Phase); 6] = [
            (Standby, only(|c| c.contact = true), Draw),
            (Standby, only(|c| c.preacceleration_due = true), PreAcceleration),
            (PreAcceleration, only(|c| c.contact = true), Draw),
            (Draw, only(|c| c.bottom_dead_centre = true), Lock),
            (Lock, only(|c| c.lock_over = true), Return),
            (Return, only(|c| c.at_standby = true), Standby),
        ];
        for (from, c, to) in rows {
            assert_eq!(transition(from, &c), to, "{from:?} under {c:?}");
            // No other phase moves on this condition alone, unless a row says so.
            for other in Phase::ALL {
                if !rows.iter().any(|(f, rc, _)| *f == other && *rc == c) {
                    assert_eq!(transition(other, &c), other, "{other:?} under {c:?}");
                }
            }
        }
        for phase in Phase::ALL {
            assert_eq!(transition(phase, &Conditions::default()), phase, "{phase:?} with nothing true");
        }
        // Contact wins over pre-acceleration in standby: a slide already there is met.
        let both = Conditions { contact: true, preacceleration_due: true, ..Default::default() };
        assert_eq!(transition(Standby, &both), Draw);
        assert_eq!(transition(Off, &Conditions { contact: true, bottom_dead_centre: true, lock_over: true, at_standby: true, preacceleration_due: true }), Off);
    }

    #[test]
    fn phase_codes_round_trip() {
        for (k, p) in Phase::ALL.into_iter().enumerate() {
            assert_eq!(p.code(), k as i32);
            assert_eq!(Phase::from_code(k as i32), Some(p));
        }
        assert_eq!(Phase::from_code(6), None);
    }

    #[test]
    fn the_profile_interpolates_and_holds_its_ends() {
        let mut p = StrokeParams { profile_points: 3, ..StrokeParams::default() };
        p.profile_stroke[..3].copy_from_slice(&[0.01, 0.03, 0.05]);
        p.profile_pressure[..3].copy_from_slice(&[50e5, 150e5, 100e5]);
        assert_eq!(p.profile_at(0.0), Some(50e5));
        assert_eq!(p.profile_at(0.01), Some(50e5));
        assert!((p.profile_at(0.02).unwrap() - 100e5).abs() < 1e-6);
        assert!((p.profile_at(0.04).unwrap() - 125e5).abs() < 1e-6);
        assert_eq!(p.profile_at(0.2), Some(100e5));
        p.profile_points = 0;
        assert_eq!(p.profile_at(0.02), None);
        p.profile_points = 1;
        assert_eq!(p.profile_at(0.5), Some(50e5));
    }

    #[test]
    fn validation_names_the_variable() {
        let ok = StrokeParams::default();
        ok.validate(0.2).unwrap();
        let cases: [(fn(&mut StrokeParams), &str); 8] = [
            (|p| p.profile_points = 9, "profile_points"),
            (|p| p.profile_points = -1, "profile_points"),
            (|p| p.standby_position = 0.3, "standby_position"),
            (|p| p.preacceleration_ratio = 1.2, "preacceleration_ratio"),
            (|p| p.lock_time = -1.0, "lock_time"),
            (|p| p.return_speed = -0.1, "return_speed"),
            (
                |p| {
                    p.profile_points = 3;
                    p.profile_stroke[2] = p.profile_stroke[1];
                },
                "profile_stroke_3",
            ),
            (|p| p.profile_pressure[0] = 500e5, "profile_pressure_1"),
        ];
        for (change, name) in cases {
            let mut p = ok.clone();
            change(&mut p);
            let e = p.validate(0.2).unwrap_err();
            assert!(e.starts_with(name), "{name}: {e}");
        }
    }

    #[test]
    fn the_travel_reference_arrives_at_rest_within_its_limits() {
        let mut s = Sequencer::new(StrokeParams::default(), ModelParams::default(), 1e-3, 30);
        s.x_ref = 0.15;
        s.v_ref = 0.0;
        let mut last_v = 0.0;
        for _ in 0..20_000 {
            s.travel(0.01, 0.03);
            assert!(s.v_ref >= -0.03 - 1e-12 && s.v_ref <= 1e-12, "{}", s.v_ref);
            // The acceleration limit, except the arrival's snap to rest (at most twice it).
            let limit = if s.v_ref == 0.0 { 2.0 } else { 1.0 } * TRAVEL_ACCELERATION * 1e-3;
            assert!((s.v_ref - last_v).abs() <= limit + 1e-12, "{} -> {}", last_v, s.v_ref);
            assert!(s.x_ref >= 0.01, "passes the target: {}", s.x_ref);
            last_v = s.v_ref;
            if s.x_ref == 0.01 && s.v_ref == 0.0 {
                return;
            }
        }
        panic!("not arrived: {} at {}", s.x_ref, s.v_ref);
    }

    #[test]
    fn the_lowest_stroke_speed() {
        assert_eq!(stroke_speed_min(0.0, 1500.0), -1500.0);
        assert_eq!(stroke_speed_min(-400.0, 1500.0), -400.0);
        assert_eq!(stroke_speed_min(100.0, 1500.0), -1500.0);
    }
}
