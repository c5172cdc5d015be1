//! The stroke metrics of SPEC §6: a run of whole press strokes is split into strokes,
//! each stroke is measured from the true signals, and a run's [`StrokeMetrics`] (the
//! worst stroke of each metric, and the repeatability across them) become columns of the
//! batch's result lines through [`crate::protocol::Record`].
//!
//! **Splitting.** With the controller's `cycle_phase` (stroke mode on), a stroke runs from
//! the end of the previous stroke (or the start of the run) to the controller's next
//! return to standby (phase 1 after phase 5): contact is the first sample of that window
//! with a contact force; BDC is the entry into the lock (phase 4), the lock ends at the
//! entry into the return (phase 5). Without it (stroke mode off, or a controller without
//! the output), a stroke is one contact: from contact made (a contact force after a
//! sample without one: a run that starts in contact, like E1, has no stroke) to contact
//! lost; BDC is then the lowest point of the slide within the contact, when the slide
//! position is recorded and turns back before contact is lost; there is no lock and no
//! return.

use serde::Serialize;

use crate::metrics::{SIGMA, STROKE_SCALE_MM, Trace};

/// Half-width of the band around the profile that ends the build, fraction of p_ref.
pub const PROFILE_BAND: f64 = 0.025;
/// The hit is the steepest rise of the contact force within this time after contact, s.
pub const HIT_WINDOW: f64 = 0.020;
/// The impact peak is the highest pressure within this time after contact, s.
pub const IMPACT_WINDOW: f64 = 0.100;
/// The motor's rated torque, N·m (issue 17's limit).
pub const RATED_TORQUE: f64 = 21.0;
/// The motor's peak torque, N·m: the limit the peak torque of a stroke is judged against.
pub const PEAK_TORQUE_LIMIT: f64 = 63.0;
/// The drive's current limit, A (the plant's `current_limit`).
pub const CURRENT_LIMIT: f64 = 42.0;
/// `cycle_phase` values of the controller (SPEC §6).
pub mod phase {
    /// Stroke mode off.
    pub const OFF: i32 = 0;
    /// Waiting at the standby position.
    pub const STANDBY: i32 = 1;
    /// Moving down ahead of the slide.
    pub const PREACCELERATION: i32 = 2;
    /// Tracking the pressure profile.
    pub const DRAW: i32 = 3;
    /// Held at bottom dead centre.
    pub const LOCK: i32 = 4;
    /// Rising to the standby position.
    pub const RETURN: i32 = 5;
}

/// The plant's end stop, for the top end stop's force (`end_stop_stiffness`,
/// `end_stop_damping` of the plant: SPEC §2's values unless a scenario changes them,
/// and none does).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndStop {
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
}

impl Default for EndStop {
    fn default() -> Self {
        let p = fmu_plant::physics::params::PlantParams::default();
        EndStop { stiffness: p.end_stop_stiffness, damping: p.end_stop_damping }
    }
}

/// The sample indices that delimit one stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// First sample of the stroke's window (the previous stroke's end, or 0).
    pub start: usize,
    /// First sample with a contact force.
    pub contact: usize,
    /// Bottom dead centre: the lock's first sample (or the slide's lowest point).
    pub bdc: Option<usize>,
    /// The return's first sample.
    pub return_start: Option<usize>,
    /// The stroke's last sample: back at standby, contact lost, or the run's end.
    pub end: usize,
    /// Whether the stroke ended (back at standby with phases, contact lost without)
    /// before the run did.
    pub complete: bool,
}

/// The metrics of one stroke (NaN where the stroke did not get that far).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Stroke {
    /// Time of contact, s.
    pub contact_time: f64,
    /// Largest rate of rise of the contact force within [`HIT_WINDOW`] after contact, kN/ms.
    pub hit: f64,
    /// (max p − p_ref) / p_ref at the highest pressure within [`IMPACT_WINDOW`] after contact, %.
    pub impact_peak: f64,
    /// Cushion travel from contact until p is first within ±[`PROFILE_BAND`] of p_ref, mm.
    pub build_stroke: f64,
    /// Mean of |p − p_ref| / p_ref from the end of the build to BDC, %.
    pub profile_error_mean: f64,
    /// Max of |p − p_ref| / p_ref from the end of the build to BDC, %.
    pub profile_error_max: f64,
    /// Largest contact force from contact to BDC, N (the draw force).
    pub draw_force: f64,
    /// Largest cushion travel away from its BDC position during the lock, mm.
    pub lock_drift: f64,
    /// Largest contact force once the slide has risen above the cushion's BDC position, N.
    pub rising_force: f64,
    /// [`Stroke::rising_force`] as a share of [`Stroke::draw_force`], %.
    pub rising_force_share: f64,
    /// Duration of the return, s.
    pub return_time: f64,
    /// Largest force of the top end stop (cushion position < 0) within the stroke, N.
    pub top_stop_force: f64,
    /// The cushion caught up with the rising slide during the return (a failure).
    pub caught_up: bool,
    /// The slide's work on the cushion over the stroke, J.
    pub mechanical_work: f64,
    /// The electrical energy over the stroke, J (negative = returned).
    pub electrical_energy: f64,
    /// −E_el / W_mech over the stroke, %.
    pub energy_share: f64,
    /// Largest |motor torque| within the stroke, N·m.
    pub peak_torque: f64,
    /// Largest |motor current| within the stroke, A (NaN when not recorded).
    pub peak_current: f64,
    /// Contact was lost between contact and BDC (the blank holder let go).
    pub lost_contact: bool,
    /// σ·∫|p_ref − p| / p_ref dt from contact to BDC, s (the fitness's tracking term).
    pub tracking: f64,
}

/// A run's stroke metrics: the worst stroke of each (the largest, the smallest energy
/// share), the mean profile error over the strokes, and the repeatability across them.
/// A run without strokes has `strokes` = 0 and NaN elsewhere ([`StrokeMetrics::none`]);
/// `Default` is all zeros, so that the schema reads each field's type from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StrokeMetrics {
    /// Strokes that made contact.
    pub strokes: usize,
    /// Strokes that ended before the run did.
    pub complete: usize,
    /// Largest hit, kN/ms.
    pub hit: f64,
    /// Largest impact peak, %.
    pub impact_peak: f64,
    /// Largest build stroke, mm.
    pub build_stroke: f64,
    /// Mean over the strokes of each stroke's mean profile error, %.
    pub profile_error_mean: f64,
    /// Largest profile error, %.
    pub profile_error_max: f64,
    /// Largest lock drift, mm.
    pub lock_drift: f64,
    /// Largest contact force while the slide rises, N.
    pub rising_force: f64,
    /// Largest share of the draw force while the slide rises, %.
    pub rising_force_share: f64,
    /// Longest return, s.
    pub return_time: f64,
    /// Largest top end stop force, N.
    pub top_stop_force: f64,
    /// Any stroke's cushion caught up with the slide during the return.
    pub caught_up: bool,
    /// Any stroke lost contact before BDC.
    pub lost_contact: bool,
    /// Smallest energy share of the complete strokes (of all strokes when none is), %.
    pub energy_share: f64,
    /// Largest |motor torque| within a stroke, N·m.
    pub peak_torque: f64,
    /// Largest |motor current| within a stroke, A.
    pub peak_current: f64,
    /// Sample standard deviation of the build stroke across the strokes, mm (NaN for
    /// fewer than two built strokes).
    pub repeatability: f64,
    /// Sum of the strokes' tracking terms, s.
    pub tracking: f64,
}

impl StrokeMetrics {
    /// The metrics of a run without strokes.
    pub fn none() -> Self {
        StrokeMetrics {
            strokes: 0,
            complete: 0,
            hit: f64::NAN,
            impact_peak: f64::NAN,
            build_stroke: f64::NAN,
            profile_error_mean: f64::NAN,
            profile_error_max: f64::NAN,
            lock_drift: f64::NAN,
            rising_force: f64::NAN,
            rising_force_share: f64::NAN,
            return_time: f64::NAN,
            top_stop_force: f64::NAN,
            caught_up: false,
            lost_contact: false,
            energy_share: f64::NAN,
            peak_torque: f64::NAN,
            peak_current: f64::NAN,
            repeatability: f64::NAN,
            tracking: f64::NAN,
        }
    }
}

/// The strokes of a trace (see the module docs).
pub fn split(tr: &Trace) -> Vec<Span> {
    let n = tr.time.len().min(tr.contact.len());
    let in_contact = |k: usize| tr.contact[k] > 0.0;
    let phases = tr.cycle_phase.len() == n && tr.cycle_phase.iter().any(|&p| p.round() as i32 != phase::OFF);
    let mut spans = Vec::new();
    if phases {
        let ph = |k: usize| tr.cycle_phase[k].round() as i32;
        let mut start = 0;
        while start < n {
            let Some(contact) = (start..n).find(|&k| in_contact(k)) else { break };
            // Back at standby after a return; the run's end otherwise.
            let back = (contact + 1..n).find(|&k| ph(k) == phase::STANDBY && ph(k - 1) == phase::RETURN);
            let end = back.unwrap_or(n - 1);
            let bdc = (contact..=end).find(|&k| ph(k) == phase::LOCK);
            let return_start = bdc.and_then(|b| (b..=end).find(|&k| ph(k) == phase::RETURN));
            spans.push(Span { start, contact, bdc, return_start, end, complete: back.is_some() });
            start = end + 1;
        }
    } else {
        let mut k = 1;
        while k < n {
            if in_contact(k) && !in_contact(k - 1) {
                let contact = k;
                let lost = (contact + 1..n).find(|&j| !in_contact(j));
                let end = lost.unwrap_or(n - 1);
                let bdc = if tr.slide_position.len() == n {
                    let lowest = (contact..=end).max_by(|&a, &b| tr.slide_position[a].total_cmp(&tr.slide_position[b])).expect("non-empty");
                    (lowest < end).then_some(lowest)
                } else {
                    None
                };
                let start = spans.last().map_or(0, |s: &Span| s.end + 1);
                spans.push(Span { start, contact, bdc, return_start: None, end, complete: lost.is_some() });
                k = end + 1;
            } else {
                k += 1;
            }
        }
    }
    spans
}

/// Largest of the values, NaN when there are none (or all are NaN).
fn nan_max(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().filter(|v| !v.is_nan()).fold(f64::NAN, |m, v| if m.is_nan() || v > m { v } else { m })
}

/// Smallest of the values, NaN when there are none.
fn nan_min(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().filter(|v| !v.is_nan()).fold(f64::NAN, |m, v| if m.is_nan() || v < m { v } else { m })
}

/// Mean of the non-NaN values, NaN when there are none.
fn nan_mean(values: impl IntoIterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.into_iter().filter(|v| !v.is_nan()).collect();
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// ∫ y dt over samples a..=b by the trapezoid rule.
fn integral(t: &[f64], y: impl Fn(usize) -> f64, a: usize, b: usize) -> f64 {
    (a..b).map(|k| 0.5 * (t[k + 1] - t[k]) * (y(k) + y(k + 1))).sum()
}

/// The metrics of one stroke of `tr`.
pub fn stroke(tr: &Trace, s: &Span, stop: EndStop) -> Stroke {
    let (t, p, r, x, f) = (&tr.time, &tr.pressure, &tr.reference, &tr.position, &tr.contact);
    let kc = s.contact;
    let draw_end = s.bdc.unwrap_or(s.end);
    let within = |window: f64| (kc..=s.end).take_while(move |&k| t[k] <= t[kc] + window + 1e-9);
    let hit = nan_max(within(HIT_WINDOW).filter(|&k| k > 0).map(|k| (f[k] - f[k - 1]) / (t[k] - t[k - 1]) / 1e6));
    let peak = within(IMPACT_WINDOW).max_by(|&a, &b| p[a].total_cmp(&p[b])).expect("the window holds the contact");
    let impact_peak = (p[peak] - r[peak]) / r[peak] * 100.0;
    // The build is judged against the profile: with phases from the draw's first sample
    // on (until the controller sees contact, the reference it reports is standby's, which
    // the pressure at contact trivially matches).
    let draw_start = if tr.cycle_phase.len() == t.len() {
        (s.start..=draw_end).find(|&k| tr.cycle_phase[k].round() as i32 == phase::DRAW).unwrap_or(kc).max(kc)
    } else {
        kc
    };
    let built = (draw_start..=draw_end).find(|&k| (p[k] - r[k]).abs() <= PROFILE_BAND * r[k].abs());
    let build_stroke = built.map_or(f64::NAN, |k| (x[k] - x[kc]) * 1e3);
    let errors: Vec<f64> = built.map_or(Vec::new(), |kb| (kb..draw_end.max(kb + 1)).map(|k| (p[k] - r[k]).abs() / r[k].abs() * 100.0).collect());
    let draw_force = f[kc..=draw_end].iter().copied().fold(0.0, f64::max);
    let lock_drift = match (s.bdc, s.return_start) {
        (Some(b), Some(e)) => (b..e).map(|k| (x[k] - x[b]).abs() * 1e3).fold(0.0, f64::max),
        (Some(b), None) if !tr.cycle_phase.is_empty() => (b..=s.end).map(|k| (x[k] - x[b]).abs() * 1e3).fold(0.0, f64::max),
        _ => f64::NAN,
    };
    let slide = (tr.slide_position.len() == t.len()).then_some(&tr.slide_position);
    let rising_force = match (s.bdc, slide) {
        (Some(b), Some(xs)) => match (b..=s.end).find(|&k| xs[k] < x[b]) {
            Some(risen) => f[risen..=s.end].iter().copied().fold(0.0, f64::max),
            // The slide never rose above the cushion's BDC position within the stroke.
            None => f64::NAN,
        },
        _ => f64::NAN,
    };
    let return_time = match s.return_start {
        Some(k) if s.complete => t[s.end] - t[k],
        _ => f64::NAN,
    };
    let velocity = |k: usize| tr.velocity.get(k).copied().unwrap_or(0.0);
    let top_stop_force =
        (s.start..=s.end).filter(|&k| x[k] < 0.0).map(|k| -(stop.stiffness * x[k] + stop.damping * velocity(k)).min(0.0)).fold(0.0, f64::max);
    let caught_up = s.return_start.is_some_and(|k0| {
        (k0..=s.end).any(|k| match slide {
            Some(xs) => xs[k] > x[k],
            None => f[k] > 0.0,
        })
    });
    // The stroke's energy window: its first active sample (pre-acceleration or contact) to its end.
    let first = if tr.cycle_phase.len() == t.len() {
        (s.start..kc).find(|&k| tr.cycle_phase[k].round() as i32 == phase::PREACCELERATION).unwrap_or(kc)
    } else {
        kc
    };
    let (mechanical_work, electrical_energy) = if tr.mechanical_work.len() == t.len() && tr.electrical_energy.len() == t.len() {
        (tr.mechanical_work[s.end] - tr.mechanical_work[first], tr.electrical_energy[s.end] - tr.electrical_energy[first])
    } else {
        let electrical = if tr.power.len() == t.len() { integral(t, |k| tr.power[k], first, s.end) } else { f64::NAN };
        // W = ∫ F_c v_s dt = ∫ F_c dx_s, from the recorded slide position.
        let mechanical = slide.map_or(f64::NAN, |xs| (first..s.end).map(|k| 0.5 * (f[k] + f[k + 1]) * (xs[k + 1] - xs[k])).sum());
        (mechanical, electrical)
    };
    let abs_max = |v: &[f64]| if v.len() == t.len() { v[first..=s.end].iter().fold(0.0, |m: f64, y| m.max(y.abs())) } else { f64::NAN };
    Stroke {
        contact_time: t[kc],
        hit,
        impact_peak,
        build_stroke,
        profile_error_mean: nan_mean(errors.iter().copied()),
        profile_error_max: nan_max(errors.iter().copied()),
        draw_force,
        lock_drift,
        rising_force,
        rising_force_share: rising_force / draw_force * 100.0,
        return_time,
        top_stop_force,
        caught_up,
        mechanical_work,
        electrical_energy,
        energy_share: -electrical_energy / mechanical_work * 100.0,
        peak_torque: abs_max(&tr.torque),
        peak_current: abs_max(&tr.current),
        lost_contact: (kc..draw_end).any(|k| f[k] <= 0.0) && s.bdc.is_some(),
        tracking: SIGMA * integral(t, |k| (r[k] - p[k]).abs() / r[k].abs(), kc, draw_end),
    }
}

/// Every stroke of `tr`, measured.
pub fn strokes(tr: &Trace, stop: EndStop) -> Vec<Stroke> {
    split(tr).iter().map(|s| stroke(tr, s, stop)).collect()
}

/// A run's [`StrokeMetrics`] from its strokes (`complete`: which of them ended).
pub fn summarize(strokes: &[Stroke], complete: &[bool]) -> StrokeMetrics {
    if strokes.is_empty() {
        return StrokeMetrics::none();
    }
    let all = |f: fn(&Stroke) -> f64| strokes.iter().map(f).collect::<Vec<_>>();
    let ended: Vec<f64> = strokes.iter().zip(complete).filter(|(_, c)| **c).map(|(s, _)| s.energy_share).collect();
    let builds: Vec<f64> = all(|s| s.build_stroke).into_iter().filter(|b| !b.is_nan()).collect();
    let repeatability = if builds.len() > 1 {
        let mean = builds.iter().sum::<f64>() / builds.len() as f64;
        (builds.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (builds.len() - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    StrokeMetrics {
        strokes: strokes.len(),
        complete: complete.iter().filter(|c| **c).count(),
        hit: nan_max(all(|s| s.hit)),
        impact_peak: nan_max(all(|s| s.impact_peak)),
        build_stroke: nan_max(all(|s| s.build_stroke)),
        profile_error_mean: nan_mean(all(|s| s.profile_error_mean)),
        profile_error_max: nan_max(all(|s| s.profile_error_max)),
        lock_drift: nan_max(all(|s| s.lock_drift)),
        rising_force: nan_max(all(|s| s.rising_force)),
        rising_force_share: nan_max(all(|s| s.rising_force_share)),
        return_time: nan_max(all(|s| s.return_time)),
        top_stop_force: nan_max(all(|s| s.top_stop_force)),
        caught_up: strokes.iter().any(|s| s.caught_up),
        lost_contact: strokes.iter().any(|s| s.lost_contact),
        energy_share: if ended.is_empty() { nan_min(all(|s| s.energy_share)) } else { nan_min(ended) },
        peak_torque: nan_max(all(|s| s.peak_torque)),
        peak_current: nan_max(all(|s| s.peak_current)),
        repeatability,
        tracking: all(|s| s.tracking).iter().sum(),
    }
}

/// The stroke metrics of a trace.
pub fn stroke_metrics(tr: &Trace, stop: EndStop) -> StrokeMetrics {
    let spans = split(tr);
    let measured: Vec<Stroke> = spans.iter().map(|s| stroke(tr, s, stop)).collect();
    summarize(&measured, &spans.iter().map(|s| s.complete).collect::<Vec<_>>())
}

/// Weight of the impact peak in the stroke fitness, per %: an impact peak at the
/// issue's target, 3 %, costs 0.03, as much as a build stroke 1.5 mm longer
/// ((1 − σ) · 1.5 mm / 10 mm) or a profile error of 2.5 % held over a 1.5 s draw.
pub const IMPACT_WEIGHT: f64 = 0.01;
/// Penalty when a stroke's cushion catches up with the rising slide, or a stroke loses
/// contact before BDC: as the suite's loss of contact.
pub const STROKE_FAILURE_PENALTY: f64 = crate::metrics::HARD_BOUND_PENALTY;

/// The stroke terms of the GA fitness of a run with strokes (lower is better), summed
/// over its strokes: SPEC §5's σ·∫|p_ref − p|/p_ref dt, here from contact to BDC (the
/// profile error, the build and the impact's excursion all count in it), plus
/// (1 − σ)·(build stroke / 10 mm) (the whole draw's travel when it never builds), plus
/// [`IMPACT_WEIGHT`] × the impact peak above the reference (%), plus the hard-bound
/// penalty when the impact peak exceeds 7.5 %, plus [`STROKE_FAILURE_PENALTY`] for a
/// cushion that catches up with the slide or a stroke that loses contact before BDC.
pub fn stroke_fitness(tr: &Trace, stop: EndStop) -> f64 {
    let spans = split(tr);
    let mut total = 0.0;
    for s in &spans {
        let m = stroke(tr, s, stop);
        let draw_end = s.bdc.unwrap_or(s.end);
        let build = if m.build_stroke.is_finite() { m.build_stroke } else { (tr.position[draw_end] - tr.position[s.contact]) * 1e3 };
        let impact = m.impact_peak.max(0.0);
        total += m.tracking
            + (1.0 - SIGMA) * build / STROKE_SCALE_MM
            + IMPACT_WEIGHT * impact
            + if impact > (crate::metrics::HARD_UPPER - 1.0) * 100.0 { crate::metrics::HARD_BOUND_PENALTY } else { 0.0 }
            + if m.caught_up || m.lost_contact { STROKE_FAILURE_PENALTY } else { 0.0 };
    }
    total
}

/// The physical floor of the build stroke (SPEC §6): the stroke over which a stopped
/// pump builds from `from` to `to` (bar) when the chamber's oil is only compressed,
/// dp/ds = β_e A_p / V_1 (the plant's pressure equation with zero pump flow and no
/// leakage), at the piston position `x` (m) where V_1 = V_d + A_p (L − x). In mm.
pub fn build_floor(from: f64, to: f64, x: f64) -> f64 {
    let p = fmu_plant::physics::params::PlantParams::default();
    let volume = p.dead_volume + p.piston_area * (p.stroke - x);
    (to - from) * 1e5 * volume / (p.bulk_modulus * p.piston_area) * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One whole stroke at 1 ms, defined by the sample k (ms): standby to k = 100; the
    /// slide meets the cushion at k = 100 (first force at k = 101) and its force rises by
    /// 2 kN per ms to 20 kN at k = 110, held to BDC at k = 500; the reference is 100 bar from
    /// contact; the pressure rises 10 → 104 bar linearly over `ramp` ms from k = 100 (the
    /// impact peak 4 %), falls back to 101 bar over 50 ms and stays there to BDC; the
    /// cushion moves down at 20 mm/s from k = 100 to BDC (8 mm), drifts 3 mm/s in the lock
    /// to k = 600, returns to −0.1 mm at k = 700 (into the top end stop), stays there to
    /// k = 720, then at 0 to standby at k = 800. The slide comes down at 20 mm/s onto the
    /// cushion, is 0.1 mm into it during the draw, and goes up from BDC at 50 mm/s; the
    /// contact force falls from 20 kN at BDC to 0 at k = 520, with 500 N left at k = 530.
    /// The electrical power is −1 kW from contact to BDC and +100 W from k = 600 on; the
    /// slide's work grows linearly to 160 J at BDC.
    fn stroke_trace(ramp: usize) -> Trace {
        let mut tr = Trace::default();
        for k in 0..=800usize {
            let t = k as f64 * 1e-3;
            let phase = match k {
                0..100 => 1.0,
                100..500 => 3.0,
                500..600 => 4.0,
                600..800 => 5.0,
                _ => 1.0,
            };
            let d = k.saturating_sub(100) as f64;
            let r = ramp as f64;
            let p = if k < 100 {
                10.0
            } else if d < r {
                10.0 + 94.0 * d / r
            } else if d < r + 50.0 {
                104.0 - 3.0 * (d - r) / 50.0
            } else {
                101.0
            };
            let x = match k {
                0..=100 => 0.0,
                101..=500 => 2e-5 * d,
                501..=600 => 0.008 + 3e-6 * (k - 500) as f64,
                601..=700 => 0.0083 - 0.0084 * (k - 600) as f64 / 100.0,
                701..=720 => -1e-4,
                _ => 0.0,
            };
            let f = match k {
                0..=100 => 0.0,
                101..=110 => 2000.0 * d,
                111..=500 => 20e3,
                501..=519 => 20e3 * (520 - k) as f64 / 20.0,
                530 => 500.0,
                _ => 0.0,
            };
            let xs = match k {
                0..100 => 2e-5 * (k as f64 - 100.0),
                100..=500 => x + 1e-4,
                _ => 0.008 - 5e-5 * (k - 500) as f64,
            };
            tr.time.push(t);
            tr.pressure.push(p);
            tr.reference.push(if k < 100 { 10.0 } else { 100.0 });
            tr.position.push(x);
            tr.contact.push(f);
            tr.cycle_phase.push(phase);
            tr.slide_position.push(xs);
            tr.velocity.push(0.0);
            tr.torque.push(if k == 300 { -30.0 } else { 5.0 });
            tr.current.push(if k == 300 { 40.0 } else { 3.0 });
            tr.power.push(match k {
                100..500 => -1000.0,
                600.. => 100.0,
                _ => 0.0,
            });
            tr.mechanical_work.push(160.0 * (d / 400.0).min(1.0));
            tr.electrical_energy.push(-1000.0 * 1e-3 * d.min(400.0) + 100.0 * 1e-3 * k.saturating_sub(600) as f64);
        }
        tr
    }

    fn one_stroke() -> Trace {
        stroke_trace(50)
    }

    #[test]
    fn a_hand_made_stroke_is_split_by_its_phases() {
        let spans = split(&one_stroke());
        assert_eq!(spans, [Span { start: 0, contact: 101, bdc: Some(500), return_start: Some(600), end: 800, complete: true }]);
    }

    #[test]
    fn the_metrics_of_a_hand_made_stroke() {
        let tr = one_stroke();
        let s = stroke(&tr, &split(&tr)[0], EndStop { stiffness: 1e9, damping: 0.0 });
        // 2 kN per ms.
        assert!((s.hit - 2.0).abs() < 1e-9, "{s:?}");
        // 104 bar against 100: 4 %.
        assert!((s.impact_peak - 4.0).abs() < 1e-9, "{s:?}");
        // 97.5 bar at 87.5/94 · 50 ms = 46.5 ms after k = 100: k = 147, 46 ms after contact
        // at 20 mm/s = 0.92 mm.
        assert!((s.build_stroke - 0.92).abs() < 1e-9, "{s:?}");
        // From k = 147 to BDC: the peak's 4 %, then 1 % from k = 200 on.
        assert!((s.profile_error_max - 4.0).abs() < 1e-9, "{s:?}");
        let hand: f64 = (147..500)
            .map(|k| if k < 150 { 10.0 + 94.0 * (k - 100) as f64 / 50.0 } else if k < 200 { 104.0 - 3.0 * (k - 150) as f64 / 50.0 } else { 101.0 } - 100.0)
            .map(|e: f64| e.abs())
            .sum::<f64>()
            / 353.0;
        assert!((s.profile_error_mean - hand).abs() < 1e-9 && s.profile_error_mean > 1.0, "{s:?}");
        assert_eq!(s.draw_force, 20e3);
        // 3 µm per ms for 99 ms (the lock's last sample is k = 599).
        assert!((s.lock_drift - 0.297).abs() < 1e-9, "{s:?}");
        // The slide is above the cushion's BDC position from k = 501 on, where the falling
        // force is still 19 kN.
        assert!((s.rising_force - 19e3).abs() < 1e-9, "{s:?}");
        assert!((s.rising_force_share - 95.0).abs() < 1e-9, "{s:?}");
        assert!((s.return_time - 0.2).abs() < 1e-9 && !s.caught_up, "{s:?}");
        // 0.1 mm into the top end stop of 1e9 N/m.
        assert!((s.top_stop_force - 1e5).abs() < 1e-6, "{s:?}");
        // From contact (k = 101) to standby: 399 J returned, 20 J drawn, of 159.6 J.
        assert!((s.energy_share - 379.0 / 159.6 * 100.0).abs() < 1e-9, "{s:?}");
        assert_eq!((s.peak_torque, s.peak_current), (30.0, 40.0));
        assert!(!s.lost_contact);
        // About the same energies from the power and the slide's travel when the cumulative
        // outputs are missing (the trapezoids blur each jump of the power by half a sample).
        let mut bare = tr.clone();
        bare.electrical_energy.clear();
        let b = stroke(&bare, &split(&bare)[0], EndStop::default());
        assert!((b.electrical_energy + 379.0).abs() < 1.0, "{b:?}");
    }

    /// The slide rising only from k = 520: above the cushion's BDC position from k = 523 on,
    /// where only the 500 N at k = 530 is left: 2.5 % of the draw force.
    #[test]
    fn the_force_while_the_slide_rises_counts_from_where_it_rose() {
        let mut tr = one_stroke();
        for k in 500..=800 {
            tr.slide_position[k] = if k < 520 { 0.0081 } else { 0.0081 - 5e-5 * (k - 520) as f64 };
        }
        let s = stroke(&tr, &split(&tr)[0], EndStop::default());
        assert!((s.rising_force - 500.0).abs() < 1e-9, "{s:?}");
        assert!((s.rising_force_share - 2.5).abs() < 1e-9, "{s:?}");
    }

    /// A controller that sees contact late reports standby's reference until then, which
    /// the pressure at contact matches: the build counts from the draw's first sample.
    #[test]
    fn the_build_is_judged_from_the_draw_on() {
        let mut tr = one_stroke();
        for k in 100..=120 {
            tr.cycle_phase[k] = 1.0;
            tr.reference[k] = tr.pressure[k];
        }
        let s = stroke(&tr, &split(&tr)[0], EndStop::default());
        assert!((s.build_stroke - 0.92).abs() < 1e-9, "{s:?}");
    }

    /// A cushion that returns faster than the slide rises catches up with it.
    #[test]
    fn catching_up_with_the_slide_is_a_failure() {
        let mut tr = one_stroke();
        assert!(stroke_fitness(&tr, EndStop::default()) < 1.0);
        tr.slide_position[700] = tr.position[700] + 1e-4;
        let m = stroke_metrics(&tr, EndStop::default());
        assert!(m.caught_up);
        assert!(stroke_fitness(&tr, EndStop::default()) > STROKE_FAILURE_PENALTY);
    }

    /// Three strokes in a row whose builds complete 38, 46 and 55 ms after contact (ramps
    /// of 40, 50 and 60 ms: 87.5/94 of each, to the next sample, less the first sample in
    /// contact): 0.74, 0.92 and 1.10 mm, whose sample standard deviation is 0.18 mm; without
    /// phases, the same run splits by contact made and lost.
    #[test]
    fn repeatability_across_strokes_and_the_split_without_phases() {
        let mut tr = Trace::default();
        for (i, ramp) in [40, 50, 60].into_iter().enumerate() {
            let one = stroke_trace(ramp);
            let offset = i as f64 * 0.801;
            tr.time.extend(one.time.iter().map(|t| t + offset));
            tr.pressure.extend(&one.pressure);
            tr.reference.extend(&one.reference);
            tr.position.extend(&one.position);
            tr.contact.extend(&one.contact);
            tr.cycle_phase.extend(&one.cycle_phase);
            tr.slide_position.extend(&one.slide_position);
            tr.velocity.extend(&one.velocity);
            tr.torque.extend(&one.torque);
            tr.current.extend(&one.current);
            tr.power.extend(&one.power);
        }
        let m = stroke_metrics(&tr, EndStop::default());
        assert_eq!((m.strokes, m.complete), (3, 3));
        assert!((m.build_stroke - 1.10).abs() < 1e-9, "{m:?}");
        assert!((m.repeatability - 0.18).abs() < 1e-9, "{m:?}");
        let mut bare = tr.clone();
        bare.cycle_phase.clear();
        // Without the 500 N blip at k = 530, which would be a contact (and a stroke) of its own.
        for i in 0..3 {
            bare.contact[i * 801 + 530] = 0.0;
        }
        let spans = split(&bare);
        assert_eq!(spans.len(), 3);
        // Contact made at k = 101, lost at k = 520; BDC at the slide's lowest point, k = 500.
        assert_eq!((spans[0].contact, spans[0].end, spans[0].bdc, spans[0].return_start), (101, 520, Some(500), None));
    }

    /// A run in contact from its first sample (E1) has no stroke and NaN stroke metrics.
    #[test]
    fn a_run_in_contact_from_the_start_has_no_stroke() {
        let n = 100;
        let tr = Trace { time: (0..n).map(|k| k as f64 * 1e-3).collect(), contact: vec![1753.0; n], ..Default::default() };
        let m = stroke_metrics(&tr, EndStop::default());
        assert_eq!(m.strokes, 0);
        assert!(m.hit.is_nan() && m.repeatability.is_nan());
        assert_eq!(stroke_fitness(&tr, EndStop::default()), 0.0);
    }

    /// The floor: 10 → 80 bar at the top of the stroke, V_1 = 1e-4 + 3.436e-3 · 0.2 m³:
    /// 7e6 · 7.872e-4 / (0.8e9 · 3.436e-3) m = 2.005 mm.
    #[test]
    fn the_build_floor_is_the_compression_of_the_oil() {
        let v1 = 1e-4 + 3.436e-3 * 0.2;
        assert!((build_floor(10.0, 80.0, 0.0) - 7e6 * v1 / (0.8e9 * 3.436e-3) * 1e3).abs() < 1e-9);
        assert!((build_floor(10.0, 80.0, 0.0) - 2.005).abs() < 1e-3);
    }
}
