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
//! PID) on the pressure profile `p_ref(s)`, `s = x_p − x_contact`, previewed over the
//! MPC's horizon with `s` advancing at the estimated velocity. Every other phase is a
//! position loop through the pump: with the chamber's pressure nearly steady, the
//! cushion moves at the pump's flow over the piston area, so
//!
//! ```text
//! u = 60/D_p · (A_p (v_ref + k_x (x_ref − x_p)) − C_t p_L) + k_d (p_L − p̄_L) − k_g max(0, p_min − p_L)   (rpm)
//! ```
//!
//! with the velocity feed-forward `v_ref` of a rate- and acceleration-limited position
//! reference `x_ref`; a proportional correction `k_x = 20 1/s` (818 rpm per mm: 5 µm of
//! position noise moves the command by 4 rpm; 20 rad/s sits a decade below the cushion's
//! oil–mass mode at ≈ 200 rad/s); the pump flow that replaces the leakage, `C_t p_L`
//! (SPEC §3's `u_ss`); a high-pass of the pressure (`k_d = 30 rpm/bar`, 100 rpm/bar in the
//! pre-acceleration, p̄ a 50 ms low-pass), which acts like a leak across the cylinder and damps the oil–mass mode:
//! without it the cushion stick-slips between 0 and 56 mm/s when it starts to move
//! (static friction 1500 N above the kinetic 1200 N, ζ ≈ 0.02 of the mode alone); and a
//! minimum-pressure guard (`p_min = 2 bar`, `k_g = 30 rpm/bar`) that slows the pump
//! before the oil cavitates. No integral: the leakage is fed forward and a resting
//! cushion's friction needs no flow, so the steady error is a few µm.
//!
//! | phase | reference | ends when (condition) |
//! |---|---|---|
//! | standby | toward `standby_position` at ≤ `return_speed`, ≤ 0.5 m/s² | contact, or pre-acceleration due |
//! | pre-acceleration | velocity planned toward `preacceleration_ratio` × the slide's speed at contact, ≤ `preacceleration_limit` | contact; the slide stops approaching (standby) |
//! | draw | pressure profile (the strategy's law) | BDC |
//! | lock | holds the BDC position and releases the oil | `lock_time` over (or the slide gone, with its input) |
//! | return | toward `standby_position` at ≤ `return_speed`, ≤ 0.5 m/s², ≥ 5 mm below a rising slide | at standby; the next slide (pre-acceleration, draw) |
//!
//! *Standby* holds the position; the pressure there is what carries the cushion's
//! weight (`m_t g / A_p` = 8.6 bar, the preload a cushion without contact can have), so
//! the loop does not command it.
//! *Pre-acceleration* is re-planned every sample from the gap g, the slide's speed v_s
//! and its deceleration a_s (a 10 ms low-pass of the slide velocity's difference): the
//! slide's speed at contact if it goes on slowing, `v_m = √(v_s² + 2 a_s g)`, gives the
//! cushion's speed wanted then, `v_c* = min(r v_m, 0.8 × the pump's speed at speed_max)`,
//! and the acceleration that reaches it at contact, `(v_c* − v_c) / t_c`, `t_c` the gap
//! (less the lags' 30 ms of slide travel) over the mean closing speed. The cushion is
//! never faster than r × the slide's speed now, so the gap closes at (1 − r) v_s at least
//! (a slide that slows to its draw speed is met, not run away from); it travels at most
//! 15 mm (braking within the limit), and a slide that stops approaching (below 1 mm/s)
//! sends it back to standby. The position reference may lead the cushion by at most
//! 0.2 mm, so that while the cushion breaks away (friction, and the oil decompressing to
//! the pressure that lets it move) the reference waits instead of running ahead. *Lock.* At
//! BDC the oil under the part still carries the draw force; as the slide rises it would
//! push the part up after it. The lock holds `x_bdc` and releases the oil toward the
//! pressure measured before contact plus 1 bar (35 rpm per bar above it, no damping
//! term, which would hold the release back), so the contact unloads while the slide
//! lifts off; the cushion drifts by the contact's elastic relaxation, ≤ `A_p Δp / K`
//! (0.63 mm for 91 bar at K = 5e7 N/m), and by what the slide still pushes after the
//! lock began. *Return.* With the slide input the target stays 5 mm below the slide;
//! without it a pressure 10 bar above the pre-contact pressure (above the 4.4 bar the
//! friction adds when the cushion starts to rise) means the return presses on the slide:
//! the reference stops 0.5 mm below the cushion and goes on at half its speed (at least
//! a quarter of `return_speed`, growing back at 0.02 m/s², as a crank's slide speeds up
//! after BDC). *Standby* restarts its pressure baseline on entry, so a landing's
//! pressure is not taken for contact.
//!
//! **Start and jumps.** A measured position (cushion or slide) that moves farther in one
//! sample than 2 m/s allows has jumped (a master that hands every input 0 in its first
//! step makes the second sample jump to the true values): the slide's estimator, the
//! pressure baseline, the position reference and the controller's own estimators restart
//! from that sample instead of differentiating it, and a stroke not yet begun waits in
//! standby. For 10 samples after the start or a restart the baseline is the measured
//! pressure itself and no contact is detected.
//!
//! **Conditions.** *Contact*: the measured pressure 4 bar above the pressure of the
//! waiting cushion (a 20 ms low-pass in standby, held from then on; 13 σ of the sensor
//! noise; a 40 mm/s impact passes it in ≈ 3 ms), or, with `use_slide_position`, the
//! slide within 10 µm (2 σ of the position noise) of the cushion and not moving away; in
//! the return only a slide coming down (the next stroke met early) makes it a draw.
//! *Pre-acceleration due* (with `use_slide_position`, ratio > 0, also from the return):
//! the slide approaches faster than 2 mm/s and the plan's acceleration reaches 0.7 ×
//! `preacceleration_limit` (1.9 mm before a 40 mm/s slide). *BDC*, after at least 50 ms
//! of draw and for 5 samples in a row, after the velocity had exceeded 5 mm/s in the
//! draw: with the slide input, the slide's velocity (a 5 ms low-pass of its finite
//! difference) below 0.1 mm/s (stopped, as a servo press dwells, or rising); without it,
//! the cushion's velocity (the controller's 10 ms low-pass of the measured position's
//! finite difference, which does not lag a stop as the ESO's estimate does) below
//! 0.2 mm/s. With the slide input the draw's pressure law also works from the slide's
//! velocity and deceleration (`Controller::drive_with_slide`). *Lock over*: `lock_time` spent in the lock, or, with the
//! slide input, the slide 5 mm above the cushion and rising. *At standby*: the reference has
//! arrived and the cushion is within 0.5 mm of it.
//!
//! **Speeds.** The return and the hold need the pump to run backwards, so in stroke
//! mode the lowest speed of the position loops is `speed_min` when it is negative and
//! `−speed_max` otherwise ([`stroke_speed_min`]). The draw keeps SPEC §3's range,
//! extended down to the speed that replaces the leakage at 400 bar
//! ([`draw_speed_min`], −190 rpm): a slide slowing to BDC needs a slightly negative
//! `u_ss` to keep the pressure, while the full backward range lets the pressure law pump
//! oil in at the impact (11 % below the profile after the build, measured) and, after a
//! false contact, into the top end stop. The rate limit and the highest speed are §3's
//! in every phase, and the controller's final clamp applies to every command, so a
//! change of phase never moves the command by more than the rate limit (bumpless: the
//! PID and the incremental MPC follow the command in force in every phase).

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
/// …and the release's gain, rpm per Pa: 35 rpm/bar releases the draw pressure before a
/// servo slide that dwells 100 ms at BDC lifts off (20 rpm/bar left up to 6 % of the draw
/// force on the rising part); 40 rpm/bar lets the crank's cushion drift 0.50 mm in the
/// lock (the target's bound) as the part's compression comes back.
const RELEASE_GAIN: f64 = 35.0 / PA_PER_BAR;
/// Gain of the pressure's high-pass in the position loop, rpm per Pa (module docs,
/// "Damping"), in standby and the return: 30 rpm/bar still damps the breakaway (the
/// return sticks and slips at 20 rpm/bar), while 100 rpm/bar turned the pressure's
/// 0.3 bar noise into 30 rpm of command noise, most of the stroke's copper losses.
const DAMPING_GAIN: f64 = 30.0 / PA_PER_BAR;
/// The damping's gain in the pre-acceleration and a travelling standby, rpm per Pa: there
/// the cushion must follow
/// a planned speed within tens of milliseconds, and 30 rpm/bar let it meet the slide at
/// 0.5–0.9 of the planned speed instead of 0.7; the phase is short, so its noise costs
/// little.
const PREACCELERATION_DAMPING_GAIN: f64 = 100.0 / PA_PER_BAR;
/// Time constant of the low-pass the high-pass subtracts, s.
const DAMPING_FILTER: f64 = 0.05;
/// Pressure rise above the low-passed pressure that means the return presses on the
/// slide, Pa: above the 4.4 bar the friction adds when the cushion starts to rise.
const RETURN_TOUCH: f64 = 10.0 * PA_PER_BAR;
/// A return that pressed on the slide goes on at no less than this share of
/// `return_speed`…
const CAP_FLOOR: f64 = 0.25;
/// …and its speed limit grows back at this rate, m/s² (a 3 strokes/min crank's slide
/// speeds up at 0.019 m/s² after BDC).
const CAP_RECOVERY: f64 = 0.02;
/// A return that presses on the slide (no slide input) backs off this far, m.
const RETURN_BACKOFF: f64 = 5e-4;
/// With the slide input, BDC is the slide slower than this after it had moved faster
/// than `MOVING_SPEED` in the draw (stopped, as a servo press dwells, or rising), m/s:
/// a crank's slide 5 ms before BDC. At 0.5 mm/s the lock starts earlier on a slow crank
/// and the cushion drifts 0.51 mm while the part's compression comes back.
const RESTING_SPEED: f64 = 1e-4;
/// The slide moves away when its velocity falls below minus this, m/s.
const REVERSE_SPEED: f64 = 5e-4;
/// The draw has moved once the velocity (the slide's, or without the slide input the
/// cushion's) exceeded this, m/s…
const MOVING_SPEED: f64 = 5e-3;
/// …and without the slide input it has stopped (BDC) when the cushion's velocity falls
/// below this, m/s. The velocity is the controller's 10 ms low-pass of the measured
/// position's finite difference, not the ESO's estimate: the observer's velocity lags a
/// servo's stop by ≈ 50 ms, while the draw pumps on at its lowest speed.
const STOPPED_SPEED: f64 = 2e-4;
/// A measured position (the cushion's or the slide's) that moves farther than this speed
/// allows in one sample has jumped, m/s: no press moves a slide at 2 m/s, and a master
/// that hands every input 0 in its first step (fmpy.ssp) makes the second sample jump by
/// the whole distance to the true value. A jump restarts the sequencer's estimators
/// instead of being differentiated into a velocity.
const IMPLAUSIBLE_SPEED: f64 = 2.0;
/// After the start or a restart, contact needs this many samples of history: the
/// pressure baseline follows the measurement directly until then, and the slide's
/// velocity has had time to come from real differences, m/s.
const SETTLE_SAMPLES: u64 = 10;
/// Time constant of the slide acceleration's low-pass, s.
const SLIDE_ACCELERATION_FILTER: f64 = 0.01;
/// Slide decelerations below this are taken as noise in the pre-acceleration's plan, m/s².
const SLIDE_ACCELERATION_NOISE: f64 = 0.05;
/// Pre-acceleration is due when the acceleration that brings the cushion to its speed at
/// contact reaches this share of `preacceleration_limit` (the rest is the plan's reserve).
const PREACCELERATION_DUE_SHARE: f64 = 0.7;
/// The cushion's speed in the pre-acceleration stays below this share of what the pump
/// moves it at `speed_max`, so that the position loop keeps room to correct.
const PREACCELERATION_SPEED_SHARE: f64 = 0.8;
/// Farthest the cushion travels down in the pre-acceleration, m: a slide that slows
/// before it arrives must not drive the waiting cushion out of its stroke.
const PREACCELERATION_TRAVEL: f64 = 0.015;
/// The draw lasts at least this long before BDC can be detected, s.
const MIN_DRAW_TIME: f64 = 0.05;
/// BDC needs the reversal (or the stop, without the slide input) this many samples in a row.
const REVERSAL_SAMPLES: u32 = 5;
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
    /// In the pre-acceleration: the slide no longer approaches.
    pub approach_lost: bool,
    /// With the slide input: contact with a slide that comes down (the next stroke met
    /// before the return arrived).
    pub approaching_contact: bool,
}

/// The sequencer's table: the phase that follows `phase` under `c` (itself when no
/// row applies). Rows are tried in order.
pub fn transition(phase: Phase, c: &Conditions) -> Phase {
    use Phase::*;
    match (phase, c) {
        (Standby, Conditions { contact: true, .. }) => Draw,
        (Standby, Conditions { preacceleration_due: true, .. }) => PreAcceleration,
        (PreAcceleration, Conditions { contact: true, .. }) => Draw,
        (PreAcceleration, Conditions { approach_lost: true, .. }) => Standby,
        (Draw, Conditions { bottom_dead_centre: true, .. }) => Lock,
        (Lock, Conditions { lock_over: true, .. }) => Return,
        (Return, Conditions { at_standby: true, .. }) => Standby,
        (Return, Conditions { approaching_contact: true, .. }) => Draw,
        (Return, Conditions { preacceleration_due: true, .. }) => PreAcceleration,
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
    /// `profile_points` alone gives a valid flat profile); 1.5 s lock; 30 mm/s return.
    ///
    /// Why: 10 mm leaves room above for the return's landing (its braking distance at
    /// 0.5 m/s² is 0.9 mm) and stays clear of the top end stop. 1.5 m/s² is half of what
    /// the rate limit lets the pump's flow change (100 rpm/ms ≙ 3.1 m/s²), so the loop has
    /// headroom, and costs 1.3 bar of pressure while accelerating. 100 bar from contact is
    /// SPEC §4's E1 build started by the impact itself, a sensible first stroke. 30 mm/s
    /// is two thirds of the pump's 46 mm/s at 1500 rpm, leaving the position loop
    /// 500 rpm to correct with. 1.5 s: without the slide input the return cannot see the
    /// slide; a 3 strokes/min crank (r = 0.15 m) rises from BDC at 0.019 m/s², and a
    /// return after a 1 s lock touched it (measured: tools/closed-loop `report_strokes`),
    /// after 1.5 s it stays 4.4 mm below.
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
            lock_time: 1.5,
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

/// The lowest pump speed of the draw, rpm: `speed_min`, or lower, down to the speed
/// that replaces the leakage at 400 bar (`−60 C_t p / D_p`, −190 rpm with the defaults).
/// A slide slowing to BDC needs the pump at `u_ss = 60 (A_p v − C_t p)/D_p < 0` to keep
/// the pressure; allowing the full backward range instead lets the pressure law pump
/// oil in at the impact, which builds faster than SPEC §3's floor but undershoots the
/// profile by 11 % after a 40 mm/s impact without pre-acceleration.
pub fn draw_speed_min(speed_min: f64, model: &ModelParams) -> f64 {
    let leakage = 60.0 * model.leakage_coefficient * MAX_PRESSURE / model.pump_displacement;
    speed_min.min(-leakage)
}

/// What the pre-acceleration aims at (`Sequencer::preacceleration_plan`).
#[derive(Clone, Copy, Debug)]
struct Plan {
    /// The cushion's speed wanted at contact, m/s.
    speed: f64,
    /// The acceleration that reaches it at contact, m/s² (negative: slow down).
    acceleration: f64,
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
    /// Lowest speed of the draw (SPEC §3's `speed_min`) and of the other phases, rpm.
    draw_speed_min: f64,
    stroke_speed_min: f64,
    phase: Phase,
    /// Samples spent in the current phase.
    phase_samples: u64,
    /// Position reference, m, and its velocity, m/s.
    x_ref: f64,
    v_ref: f64,
    /// Where the draw began and the lock holds, m.
    x_contact: f64,
    x_bdc: f64,
    /// The last slide position (NaN before the first sample or after a restart), the
    /// slide velocity and its acceleration.
    slide_last: f64,
    slide_velocity: f64,
    slide_acceleration: f64,
    /// The last measured cushion position (NaN before the first sample), m.
    last_position: f64,
    /// Samples since the start or the last restart (capped at `SETTLE_SAMPLES`).
    settled: u64,
    /// Consecutive samples of the slide reversing (of the draw stopped, without the input).
    reversal: u32,
    /// Where the pre-acceleration began, m.
    x_preacceleration: f64,
    /// Whether this sample restarted the estimators (the controller restarts too).
    restarted: bool,
    /// Highest cushion speed of the pre-acceleration, m/s (from `speed_max`, set each sample).
    preacceleration_speed: f64,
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
pub const MEMORY_LEN: usize = 19;

impl Sequencer {
    /// A sequencer in standby for `params`, the controller's prediction model `model`
    /// (for A_p, D_p, C_t), sample time `ts` (s), MPC horizon `horizon`, and the lowest
    /// speeds (rpm) of the draw (`speed_min` as set) and of the other phases
    /// ([`stroke_speed_min`]).
    pub fn new(params: StrokeParams, model: ModelParams, ts: f64, horizon: usize, speed_min: (f64, f64)) -> Self {
        // SPEC §3's 1500 rpm until the first sample sets it from the controller.
        let preacceleration_speed = PREACCELERATION_SPEED_SHARE * 1500.0 * model.pump_displacement / 60.0 / model.piston_area;
        Self {
            params,
            model,
            ts,
            draw_speed_min: speed_min.0,
            stroke_speed_min: speed_min.1,
            phase: Phase::Standby,
            phase_samples: 0,
            x_ref: f64::NAN,
            v_ref: 0.0,
            x_contact: 0.0,
            x_bdc: 0.0,
            slide_last: f64::NAN,
            slide_velocity: 0.0,
            slide_acceleration: 0.0,
            last_position: f64::NAN,
            settled: 0,
            reversal: 0,
            x_preacceleration: 0.0,
            restarted: false,
            preacceleration_speed,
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
            self.slide_acceleration,
            self.last_position,
            self.settled as f64,
            f64::from(self.reversal),
            self.x_preacceleration,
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
        self.slide_acceleration = m[14];
        self.last_position = m[15];
        self.settled = m[16] as u64;
        self.reversal = m[17] as u32;
        self.x_preacceleration = m[18];
        Ok(())
    }

    /// The conditions of this sample (module docs), from the measured pressure `p` (Pa)
    /// and position `x` (m), the slide position `x_s` (m) and the velocity estimate `v`
    /// (m/s). Advances the slide and pressure filters.
    fn conditions(&mut self, p: f64, x: f64, x_s: f64, v: f64) -> Conditions {
        let use_slide = self.params.use_slide_position && x_s.is_finite();
        // A jump no press or cushion can make (module docs, "Start and jumps"): the
        // estimators start again from this sample instead of differentiating it.
        let jump = IMPLAUSIBLE_SPEED * self.ts;
        let jumped = (self.last_position.is_finite() && (x - self.last_position).abs() > jump)
            || (use_slide && self.slide_last.is_finite() && (x_s - self.slide_last).abs() > jump);
        self.last_position = x;
        self.restarted = jumped;
        if jumped {
            self.settled = 0;
            self.slide_last = f64::NAN;
            self.slide_velocity = 0.0;
            self.slide_acceleration = 0.0;
            self.reversal = 0;
        }
        if use_slide {
            if self.slide_last.is_finite() {
                let raw = (x_s - self.slide_last) / self.ts;
                let last = self.slide_velocity;
                self.slide_velocity += (1.0 - (-self.ts / SLIDE_FILTER).exp()) * (raw - self.slide_velocity);
                if self.settled >= 2 {
                    let a = (self.slide_velocity - last) / self.ts;
                    self.slide_acceleration += (1.0 - (-self.ts / SLIDE_ACCELERATION_FILTER).exp()) * (a - self.slide_acceleration);
                }
            }
            self.slide_last = x_s;
        }
        let settled = self.settled >= SETTLE_SAMPLES;
        self.settled = (self.settled + 1).min(SETTLE_SAMPLES);
        // Until the start has settled the baseline is the measurement itself, so a first
        // sample of 0 bar does not make the true pressure look like contact.
        if !self.baseline.is_finite() || !settled {
            self.baseline = p;
        }
        let sp = &self.params;
        let threshold = if self.phase == Phase::Return { RETURN_TOUCH } else { CONTACT_RISE };
        let pressed = settled && p - self.baseline > threshold;
        self.pressed = pressed;
        // The pressure before contact: followed while the cushion waits, held while it
        // accelerates (the acceleration and the breakaway move the pressure by a few bar,
        // which must not look like contact), in the draw, the lock and the return.
        if self.phase == Phase::Standby {
            self.baseline += (1.0 - (-self.ts / BASELINE_FILTER).exp()) * (p - self.baseline);
        }
        let v_s = self.slide_velocity;
        // The slide at the cushion is contact only when it came there: after settled
        // differences, and not moving away.
        let touching = use_slide && settled && v_s > -REVERSE_SPEED && x_s >= x - SLIDE_CONTACT_TOLERANCE;
        let r = sp.preacceleration_ratio;
        let preacceleration_due = use_slide && settled && r > 0.0 && sp.preacceleration_limit > 0.0 && v_s > APPROACH_SPEED && {
            let plan = self.preacceleration_plan(x - x_s, 0.0);
            plan.acceleration >= PREACCELERATION_DUE_SHARE * sp.preacceleration_limit
        };
        let approach_lost = self.phase == Phase::PreAcceleration && (!use_slide || v_s < 0.5 * APPROACH_SPEED);
        if self.phase == Phase::Draw && (if use_slide { v_s } else { v }) > MOVING_SPEED {
            self.moved = true;
        }
        // With the slide input BDC is the slide stopped or rising after it had moved (a
        // servo press dwells there, and the lock must release the oil before the slide
        // lifts off).
        let reversing = self.moved && if use_slide { v_s < RESTING_SPEED } else { v < STOPPED_SPEED };
        self.reversal = if self.phase == Phase::Draw && reversing { self.reversal.saturating_add(1) } else { 0 };
        let drawn = self.phase_samples as f64 * self.ts >= MIN_DRAW_TIME - 1e-9 * self.ts;
        let bottom_dead_centre = drawn && self.reversal >= REVERSAL_SAMPLES;
        let arrived = self.v_ref == 0.0 && self.x_ref == sp.standby_position;
        Conditions {
            contact: pressed || touching,
            preacceleration_due,
            bottom_dead_centre,
            // With the slide input the lock is over also once the slide has left (above
            // the cushion by the return's margin and rising): nothing is left to hold.
            lock_over: self.phase_samples as f64 * self.ts >= sp.lock_time - 1e-9 * self.ts
                || (use_slide && self.phase == Phase::Lock && x - x_s > RETURN_MARGIN && v_s < -REVERSE_SPEED),
            at_standby: arrived && (x - sp.standby_position).abs() <= STANDBY_TOLERANCE,
            approach_lost,
            approaching_contact: use_slide && touching && v_s > APPROACH_SPEED,
        }
    }

    /// The pre-acceleration's plan for a gap `gap` (m) and a cushion moving at `v_c`
    /// (m/s), re-made every sample (module docs): the cushion's speed wanted at contact
    /// and the acceleration that reaches it then.
    fn preacceleration_plan(&self, gap: f64, v_c: f64) -> Plan {
        let sp = &self.params;
        // The lags (the sample delay, the drive, the breakaway) take this much of the
        // gap before the cushion follows the plan.
        let v_s = self.slide_velocity.max(0.0);
        let gap = (gap - v_s * PREACCELERATION_LAG).max(0.0);
        // The slide's speed when it arrives, if it goes on slowing as it does now (a
        // servo press slowing from its approach to its draw speed).
        let a_s = self.slide_acceleration + SLIDE_ACCELERATION_NOISE;
        let v_meet = if a_s < 0.0 { (v_s * v_s + 2.0 * a_s * gap).max(0.0).sqrt() } else { v_s };
        let speed = (sp.preacceleration_ratio * v_meet).min(self.preacceleration_speed);
        // Time to contact: the gap over the mean of the closing speed now and at contact.
        let closing = (v_s - v_c).max(0.0) + (v_meet - speed).max(0.0);
        let time = if closing > 0.0 { 2.0 * gap / closing } else { f64::INFINITY };
        let acceleration = if time > 0.0 { (speed - v_c) / time } else { f64::INFINITY };
        Plan { speed, acceleration }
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
                self.reversal = 0;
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
                self.x_preacceleration = self.x_ref;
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
        // The pre-acceleration, and a standby that travels (back from a pre-acceleration
        // that gave up), start the cushion within tens of milliseconds: the high gain
        // keeps the pressure's step at the breakaway from looking like contact.
        let gain = match self.phase {
            Phase::Lock => 0.0,
            Phase::PreAcceleration => PREACCELERATION_DAMPING_GAIN,
            Phase::Standby if self.v_ref != 0.0 => PREACCELERATION_DAMPING_GAIN,
            _ => DAMPING_GAIN,
        };
        let damping = gain * (p - self.slow_pressure);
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
        let md = &self.model;
        self.preacceleration_speed = PREACCELERATION_SPEED_SHARE * controller.params().mpc.speed_max * md.pump_displacement / 60.0 / md.piston_area;
        let v = controller.last_command().velocity_estimate;
        let c = self.conditions(p, x, slide_position, controller.filtered_velocity());
        if self.restarted {
            // A jump (module docs, "Start and jumps"): the controller's estimators start
            // again from this sample, and so does the position reference; a stroke that
            // had not begun waits in standby.
            controller.reset(m, controller.last_command().pump_speed);
            self.slow_pressure = f64::NAN;
            if matches!(self.phase, Phase::Standby | Phase::PreAcceleration | Phase::Return) {
                self.x_ref = x;
                self.v_ref = 0.0;
            }
            if self.phase == Phase::PreAcceleration {
                self.enter(Phase::Standby, x, p);
            }
        }
        let next = transition(self.phase, &c);
        if next != self.phase {
            self.enter(next, x, p);
        }
        self.phase_samples += 1;
        // The draw's pressure law keeps SPEC §3's speed range (it is designed and tuned
        // for it, and a false contact then cannot pump the cushion into the top end
        // stop); the position loops may run the pump backwards. Set every sample, so a
        // restored state needs nothing more.
        // A draw that begins with the position loop's command below the draw's lowest
        // speed raises it at the rate limit: the lowest speed follows until the command
        // is in range, so that the MPC's constraints stay feasible.
        let draw_min = self.draw_speed_min.min(controller.last_command().pump_speed + controller.params().mpc.rate_limit);
        controller.set_speed_min(if self.phase == Phase::Draw { draw_min } else { self.stroke_speed_min });
        let sp = &self.params;
        match self.phase {
            Phase::Draw => {
                // The damping's filter restarts from the pressure when the loop resumes.
                self.slow_pressure = f64::NAN;
                if sp.use_slide_position && slide_position.is_finite() && self.slide_last.is_finite() {
                    // The cushion follows the slide: its measured velocity and
                    // deceleration drive the pressure law (the controller's docs).
                    controller.drive_with_slide(self.slide_velocity, self.slide_acceleration);
                }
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
                // Re-planned every sample from the gap, the slide's speed and its
                // deceleration; never faster than r × the slide's speed now, so the gap
                // closes at (1 − r) v_s at least; braking to stay within the travel.
                let a_max = sp.preacceleration_limit;
                let gap = if slide_position.is_finite() { x - slide_position } else { 0.0 };
                let plan = self.preacceleration_plan(gap, self.v_ref);
                let step = a_max * self.ts;
                let room = (self.x_preacceleration + PREACCELERATION_TRAVEL - self.x_ref).max(0.0);
                let ceiling = (sp.preacceleration_ratio * self.slide_velocity).min(plan.speed).min((2.0 * a_max * room).sqrt());
                let wanted = self.v_ref + plan.acceleration.clamp(-a_max, a_max) * self.ts;
                // Above the ceiling: down to it, braking at most at the limit.
                let wanted = if wanted > ceiling { ceiling.max(self.v_ref - step) } else { wanted };
                self.v_ref = wanted.max(0.0);
                self.x_ref = x + (self.x_ref + self.v_ref * self.ts - x).clamp(-PREACCELERATION_ERROR, PREACCELERATION_ERROR);
            }
            Phase::Lock => {
                self.x_ref = self.x_bdc;
                self.v_ref = 0.0;
            }
            Phase::Return => {
                let mut target = sp.standby_position;
                // Below a rising slide; a slide coming down again (the next stroke) is
                // awaited, not fled from.
                if sp.use_slide_position && slide_position.is_finite() && self.slide_velocity <= APPROACH_SPEED {
                    target = target.max(slide_position + RETURN_MARGIN);
                }
                let speed = self.speed_cap.min(sp.return_speed);
                if self.pressed {
                    // Pressing on the slide: it rises slower than the return, so wait
                    // below it and go on at half the speed (the guard for a return
                    // without the slide input).
                    if self.v_ref != 0.0 {
                        self.speed_cap = (0.5 * self.v_ref.abs()).max(CAP_FLOOR * sp.return_speed);
                    }
                    self.v_ref = 0.0;
                    self.x_ref = self.x_ref.max(x + RETURN_BACKOFF);
                } else {
                    // A slide rising from BDC speeds up: so may the return again.
                    self.speed_cap += CAP_RECOVERY * self.ts;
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
        let rows: [(Phase, Conditions, Phase); 9] = [
            (Standby, only(|c| c.contact = true), Draw),
            (Standby, only(|c| c.preacceleration_due = true), PreAcceleration),
            (PreAcceleration, only(|c| c.contact = true), Draw),
            (PreAcceleration, only(|c| c.approach_lost = true), Standby),
            (Return, only(|c| c.approaching_contact = true), Draw),
            (Return, only(|c| c.preacceleration_due = true), PreAcceleration),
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
        let all = Conditions {
            contact: true,
            bottom_dead_centre: true,
            lock_over: true,
            at_standby: true,
            preacceleration_due: true,
            approach_lost: true,
            approaching_contact: true,
        };
        assert_eq!(transition(Off, &all), Off);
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
        type Change = fn(&mut StrokeParams);
        let cases: [(Change, &str); 8] = [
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
        let mut s = Sequencer::new(StrokeParams::default(), ModelParams::default(), 1e-3, 30, (0.0, -1500.0));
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

    fn sequencer(use_slide: bool) -> Sequencer {
        let params = StrokeParams { enabled: true, use_slide_position: use_slide, ..StrokeParams::default() };
        Sequencer::new(params, ModelParams::default(), 1e-3, 30, (-190.0, -1500.0))
    }

    #[test]
    fn contact_is_a_pressure_rise_or_the_slide_at_the_cushion() {
        let mut s = sequencer(true);
        for _ in 0..100 {
            assert!(!s.conditions(8.6e5, 0.01, 0.0, 0.0).contact);
        }
        // 3 bar of noise or acceleration is no contact, 5 bar is.
        assert!(!s.conditions(11.6e5, 0.01, 0.0, 0.0).contact);
        assert!(s.conditions(13.6e5, 0.01, 0.0, 0.0).contact);
        let mut s = sequencer(true);
        for _ in 0..SETTLE_SAMPLES {
            assert!(!s.conditions(8.6e5, 0.01, 0.0099, 0.0).contact, "0.1 mm away");
        }
        assert!(s.conditions(8.6e5, 0.01, 0.009_995, 0.0).contact, "within 10 µm");
        // Not at the first samples: a master's zero start puts slide and cushion at 0.
        let mut s = sequencer(true);
        assert!(!s.conditions(0.0, 0.0, 0.0, 0.0).contact, "a first sample of zeros");
        assert!(!s.conditions(8.6e5, 0.01, -0.01, 0.0).contact, "the jump to the true values");
        assert!((0..2 * SETTLE_SAMPLES).all(|_| !s.conditions(8.6e5, 0.01, -0.01, 0.0).contact), "settling on the true values");
        // Without the slide input its position means nothing.
        let mut s = sequencer(false);
        assert!(!s.conditions(8.6e5, 0.01, 0.02, 0.0).contact);
    }

    #[test]
    fn preacceleration_is_due_when_the_gap_is_what_the_ramp_closes() {
        // 40 mm/s, r = 0.7, 1.5 m/s².
        // The plan's acceleration v_c (2 v_s − v_c) / (2 (g − v_s T_lag)) with v_c = 0.7 v_s
        // reaches 0.7 × 1.5 m/s² at a gap of 0.69 mm plus the lags' 1.2 mm.
        let due_at = 0.028 * (0.08 - 0.028) / (2.0 * PREACCELERATION_DUE_SHARE * 1.5) + 0.04 * PREACCELERATION_LAG;
        let mut s = sequencer(true);
        let mut x_s = -0.01;
        let mut first = None;
        for k in 0..1000 {
            let c = s.conditions(8.6e5, 0.01, x_s, 0.0);
            if c.preacceleration_due && first.is_none() {
                first = Some((k, 0.01 - x_s));
            }
            x_s += 0.04e-3;
        }
        let (_, gap) = first.expect("due at some point");
        assert!((gap - due_at).abs() < 0.1e-3, "due at a gap of {gap} m, expected {due_at} m");
        // Without the slide input, never.
        let mut s = sequencer(false);
        assert!((0..100).all(|k| !s.conditions(8.6e5, 0.01, 0.0099 + 1e-6 * k as f64, 0.0).preacceleration_due));
    }

    #[test]
    fn bottom_dead_centre_is_the_slide_reversing_or_the_draw_stopping() {
        let mut s = sequencer(true);
        s.phase = Phase::Draw;
        s.phase_samples = 100;
        let mut x_s = 0.05;
        for _ in 0..50 {
            assert!(!s.conditions(100e5, x_s, x_s, 0.02).bottom_dead_centre);
            x_s += 0.02e-3;
        }
        let reversed = (0..50).any(|_| {
            x_s -= 0.002e-3;
            s.conditions(100e5, 0.05, x_s, 0.0).bottom_dead_centre
        });
        assert!(reversed, "a slide rising at 2 mm/s is past BDC");
        // A slide that stops after it had moved is BDC (a servo's dwell), one that rests
        // on the cushion from contact on is not (it has not drawn yet).
        let mut s = sequencer(true);
        s.phase = Phase::Draw;
        s.phase_samples = 100;
        let mut x_s = 0.05;
        for _ in 0..20 {
            x_s += 0.02e-3;
            s.conditions(100e5, x_s, x_s, 0.02);
        }
        assert!((0..60).any(|_| s.conditions(100e5, x_s, x_s, 0.0).bottom_dead_centre), "a stopped slide is at BDC");
        let mut s = sequencer(true);
        s.phase = Phase::Draw;
        s.phase_samples = 100;
        assert!((0..60).all(|_| !s.conditions(100e5, 0.05, 0.05, 0.0).bottom_dead_centre), "a slide that never moved");
        let mut s = sequencer(false);
        s.phase = Phase::Draw;
        s.phase_samples = 100;
        assert!(!s.conditions(100e5, 0.05, 0.0, 0.0).bottom_dead_centre, "not before the draw has moved");
        assert!(!s.conditions(100e5, 0.05, 0.0, 0.03).bottom_dead_centre);
        assert!(!s.conditions(100e5, 0.05, 0.0, 0.001).bottom_dead_centre);
        // A stop lasting REVERSAL_SAMPLES samples, not one.
        for _ in 1..REVERSAL_SAMPLES {
            assert!(!s.conditions(100e5, 0.05, 0.0, 0.0001).bottom_dead_centre, "one sample is no BDC");
        }
        assert!(s.conditions(100e5, 0.05, 0.0, 0.0001).bottom_dead_centre);
        // Nor early in the draw.
        let mut s = sequencer(false);
        s.phase = Phase::Draw;
        s.phase_samples = 10;
        s.moved = true;
        assert!((0..10).all(|_| !s.conditions(100e5, 0.05, 0.0, 0.0).bottom_dead_centre), "BDC 10 ms into the draw");
    }

    #[test]
    fn the_lock_lasts_lock_time() {
        let mut s = sequencer(false);
        s.phase = Phase::Lock;
        s.phase_samples = 1499;
        assert!(!s.conditions(9e5, 0.05, 0.0, 0.0).lock_over);
        s.phase_samples = 1500;
        assert!(s.conditions(9e5, 0.05, 0.0, 0.0).lock_over);
    }

    #[test]
    fn the_lowest_stroke_speed() {
        assert_eq!(stroke_speed_min(0.0, 1500.0), -1500.0);
        assert_eq!(stroke_speed_min(-400.0, 1500.0), -400.0);
        assert_eq!(stroke_speed_min(100.0, 1500.0), -1500.0);
        let leak = draw_speed_min(0.0, &ModelParams::default());
        assert!((leak + 60.0 * 5e-13 * 400e5 / 6.3e-6).abs() < 1e-9, "{leak}");
        assert_eq!(draw_speed_min(-500.0, &ModelParams::default()), -500.0);
    }
}
