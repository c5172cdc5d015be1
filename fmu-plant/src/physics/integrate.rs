//! Classical Runge–Kutta (RK4) integration at a fixed base step, refined across changes of
//! the right-hand side's mode, with the slide velocity of a [`SlideProfile`] at every stage.
//!
//! For `ẏ = f(t, y)` one step of size h is
//!
//! ```text
//! k_1 = f(t, y)
//! k_2 = f(t + h/2, y + h/2 · k_1)
//! k_3 = f(t + h/2, y + h/2 · k_2)
//! k_4 = f(t + h,   y + h · k_3)
//! y(t + h) ≈ y + h/6 · (k_1 + 2k_2 + 2k_3 + k_4)
//! ```
//!
//! The only explicit time dependence of the plant is the slide velocity, so a step needs
//! it at three instants (start, middle, end). A communication interval H is covered by
//! base steps of the solver step h; the last one is shortened to land exactly on t_0 + H,
//! except that a remainder below a millionth of h is merged into the previous base step
//! rather than taken as a vanishing step of pure rounding noise.
//!
//! **Mode-change refinement.** The right-hand side is smooth except where it switches
//! branch: a drive loop saturating or its integrator freezing, the slide's contact, an
//! end stop, a valve opening (the [`Mode`]). Across such a switch RK4 drops to first
//! order, and that, not the ripple, was what limited the plain step to 100 µs. So each
//! base step is checked: if the mode at its end differs from the mode at its start, the
//! step is thrown away and redone from its start as N = [`DEFAULT_REFINEMENT`] (10) RK4
//! sub-steps of h/N. The three intermediate stage states are not checked: that caught
//! nothing more in `tests/accuracy.rs` (same redone steps, same deviations) and made the
//! integration about a quarter slower; a mode left and re-entered within one base step
//! goes unrefined. Everything is a function of the state and the inputs, so the result
//! is deterministic.
//!
//! **Contact events.** The slide's contact is a Kelvin–Voigt spring-damper that cannot
//! pull (SPEC §6): when the slide meets the blank holder its force jumps from 0 to
//! c_c δ̇, a discontinuity that sub-steps alone would only smear over a sub-step, so the
//! impact's peak would depend on where the base-step grid (and so the communication
//! step) happens to fall. When the contact bit of the [`Mode`] changes over a base step,
//! the crossing is located instead: the continuous event function
//! [`contact_indicator`](super::mechanics::contact_indicator) (positive exactly while the
//! contact pushes) is driven to zero by the Illinois variant of regula falsi, each trial a
//! single RK4 step of trial length from the step's start, until it is within
//! [`EVENT_TOLERANCE`] of 0 (a time error of ~10⁻¹¹ s at 40 mm/s). The step is then
//! restarted at the crossing and the rest of the base step taken in the refinement's
//! sub-steps, since the impact that follows switches the drive as well.
//!
//! The default base step is [`DEFAULT_SOLVER_STEP`] (250 µs; why it suffices is in its
//! docs). The parameter-only constants of the right-hand side are prepared once per call
//! ([`Rhs`]), and the slide velocity at a step boundary serves both steps that share it.

use std::f64::consts::TAU;

use super::hydraulics::wrap;
use super::params::PlantParams;
use super::plant::{Mode, Rhs};
use super::slide::SlideProfile;
use super::state::{Drive, PlantState};

/// Default base RK4 step, s (the FMU's `solver_step` start value).
///
/// SPEC §2 starts from 20 µs. 250 µs is inside RK4's stability region for the fastest
/// modes: the current loop (h·(ω_c + R_s/L_q) ≈ 1.6 against 2.78 on the real axis), the
/// friction's tanh near v = 0 (h·F_j/(v_ε m_t) ≈ 1.25) and the end stop
/// (h·√(K_es/m_t) ≈ 0.46 against 2.83 on the imaginary axis). On its own it is not
/// accurate enough where the right-hand side switches branch (`tests/accuracy.rs` shows
/// it failing); with the steps across a mode change redone in [`DEFAULT_REFINEMENT`]
/// sub-steps of 25 µs the trajectories stay within 0.05 bar and 1 µm of an RK4 reference
/// at 5 µs. Few steps cross a mode change: 16.0k–16.5k evaluations per simulated second
/// in those scenarios, against 40k for a plain 100 µs step.
pub const DEFAULT_SOLVER_STEP: f64 = 2.5e-4;

/// Default number of sub-steps a base step across a change of [`Mode`] is redone in.
pub const DEFAULT_REFINEMENT: u32 = 10;

/// Remainders of a communication step shorter than this fraction of the solver step are
/// merged into the preceding base step (they arise from rounding, e.g. 1 ms / 100 µs).
const MERGE_FRACTION: f64 = 1e-6;

/// The contact crossing is accepted once the event function is this close to 0, m.
pub const EVENT_TOLERANCE: f64 = 1e-13;

/// Most trials spent on locating one contact crossing; regula falsi needs 3–6 on the
/// nearly linear event function, the cap only guards against a pathological one.
const EVENT_ITERATIONS: u32 = 60;

/// Number of continuous states.
const STATES: usize = PlantState::LEN;

/// The state as a flat vector, so that the RK4 arithmetic is one loop.
fn to_array(s: &PlantState) -> [f64; STATES] {
    s.to_array()
}

/// Inverse of [`to_array`].
fn from_array(a: [f64; STATES]) -> PlantState {
    PlantState::from_array(a)
}

/// `s + w k`, field by field.
fn add_scaled(s: &[f64; STATES], w: f64, k: &[f64; STATES]) -> PlantState {
    from_array(std::array::from_fn(|i| s[i] + w * k[i]))
}

/// One RK4 step with the slide velocity given at the step's start, middle and end; its
/// four right-hand side evaluations are counted into `evals`.
fn rk4_step_staged(
    rhs: &Rhs,
    s: &PlantState,
    omega_ref: f64,
    slide_velocity: [f64; 3],
    h: f64,
    evals: &mut u64,
) -> PlantState {
    let drive = |v: f64| Drive {
        shaft_speed_ref: omega_ref,
        slide_velocity: v,
    };
    let y = to_array(s);
    let k1 = to_array(&rhs.eval(s, &drive(slide_velocity[0])));
    let k2 = to_array(&rhs.eval(&add_scaled(&y, 0.5 * h, &k1), &drive(slide_velocity[1])));
    let k3 = to_array(&rhs.eval(&add_scaled(&y, 0.5 * h, &k2), &drive(slide_velocity[1])));
    let k4 = to_array(&rhs.eval(&add_scaled(&y, h, &k3), &drive(slide_velocity[2])));
    *evals += 4;
    let (sixth, third) = (h / 6.0, h / 3.0);
    let mut next = from_array(std::array::from_fn(|i| {
        y[i] + sixth * k1[i] + third * k2[i] + third * k3[i] + sixth * k4[i]
    }));
    next.shaft_angle = wrap(next.shaft_angle, TAU);
    next
}

/// One RK4 step of size `h` (s) under inputs held constant; the shaft angle is wrapped
/// into [0, 2π) afterwards. A plain step: no mode check, no refinement.
pub fn rk4_step(p: &PlantParams, s: &PlantState, d: &Drive, h: f64) -> PlantState {
    let v = d.slide_velocity;
    let mut evals = 0;
    rk4_step_staged(&Rhs::new(p), s, d.shaft_speed_ref, [v, v, v], h, &mut evals)
}

/// What one integration call did: base steps taken, how many of them were redone in
/// sub-steps, and the right-hand side evaluations spent (discarded steps included).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Base steps (the last one possibly shortened).
    pub steps: u64,
    /// Base steps redone in sub-steps after a change of mode (contact events included).
    pub redone: u64,
    /// Contact crossings (made or lost) located inside a base step.
    pub contact_events: u64,
    /// Right-hand side evaluations.
    pub evaluations: u64,
}

impl std::ops::AddAssign for StepStats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.redone += o.redone;
        self.contact_events += o.contact_events;
        self.evaluations += o.evaluations;
    }
}

/// The common stepping loop: integrates from `t0` over `h` with base steps of at most
/// `solver_step` (see the module docs), the slide velocity given as a function of time;
/// a base step across a change of mode is redone in `refinement` sub-steps (0 or 1:
/// never, plain fixed-step RK4).
///
/// A non-positive or non-finite `h` does nothing; a non-positive or non-finite
/// `solver_step` takes the whole interval as one step (the caller validates it).
#[allow(clippy::too_many_arguments)]
fn integrate_with<V: Fn(f64) -> f64>(
    p: &PlantParams,
    s: &mut PlantState,
    omega_ref: f64,
    slide_velocity: V,
    t0: f64,
    h: f64,
    solver_step: f64,
    refinement: u32,
) -> StepStats {
    let mut stats = StepStats::default();
    if !(h.is_finite() && h > 0.0) {
        return stats;
    }
    let step = if solver_step.is_finite() && solver_step > 0.0 {
        solver_step.min(h)
    } else {
        h
    };
    // Number of base steps: the ceiling of h/step, but a fractional part below
    // MERGE_FRACTION is rounding noise and does not earn a step of its own.
    let count = (h / step - MERGE_FRACTION).ceil().max(1.0);
    let count = count as u64;
    let rhs = Rhs::new(p);
    let refine = refinement > 1;
    // The mode at the current state; an accepted step ends in the same mode, so it is
    // only recomputed after a redo.
    let mut mode = if refine {
        rhs.mode(s, omega_ref, slide_velocity(t0))
    } else {
        Mode::default()
    };
    // Step boundaries from the index, not by accumulation, so rounding does not drift;
    // the velocity at a boundary serves both steps that share it.
    let mut v_start = slide_velocity(t0);
    for k in 0..count {
        let t = k as f64 * step;
        let dt = if k + 1 == count { h - t } else { step };
        let ts = t0 + t;
        let v_end = slide_velocity(if k + 1 == count {
            t0 + h
        } else {
            t0 + (k + 1) as f64 * step
        });
        let v = [v_start, slide_velocity(ts + 0.5 * dt), v_end];
        stats.steps += 1;
        let evals = &mut stats.evaluations;
        let next = rk4_step_staged(&rhs, s, omega_ref, v, dt, evals);
        // Start and end only: checking the three stage states as well changed no result
        // in tests/accuracy.rs and cost a quarter of the integration time.
        let next_mode = if refine {
            rhs.mode(&next, omega_ref, v_end)
        } else {
            mode
        };
        if next_mode != mode {
            stats.redone += 1;
            let (t_redo, v_redo) = if next_mode.contact() != mode.contact() {
                stats.contact_events += 1;
                let tau = locate_contact(
                    &rhs,
                    s,
                    &next,
                    omega_ref,
                    &slide_velocity,
                    ts,
                    dt,
                    [v_start, v_end],
                    evals,
                );
                (tau, slide_velocity(ts + tau))
            } else {
                (0.0, v_start)
            };
            redo(
                &rhs,
                s,
                omega_ref,
                &slide_velocity,
                ts + t_redo,
                dt - t_redo,
                [v_redo, v_end],
                refinement,
                evals,
            );
            mode = rhs.mode(s, omega_ref, v_end);
        } else {
            *s = next;
        }
        v_start = v_end;
    }
    stats
}

/// Moves `s` from time `t` to the contact crossing inside the base step of `dt` that
/// ends in `next` (the slide velocity `v` at its two ends), and returns the crossing's
/// offset from `t`, s. See the module docs: Illinois regula falsi on the contact's
/// event function, each trial one RK4 step from `s`.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn locate_contact<V: Fn(f64) -> f64>(
    rhs: &Rhs,
    s: &mut PlantState,
    next: &PlantState,
    omega_ref: f64,
    slide_velocity: &V,
    t: f64,
    dt: f64,
    v: [f64; 2],
    evals: &mut u64,
) -> f64 {
    let start = *s;
    let (mut a, mut f_a) = (0.0, rhs.contact_indicator(&start, v[0]));
    let (mut b, mut f_b) = (dt, rhs.contact_indicator(next, v[1]));
    let mut at_b = *next;
    // The true event value at b; f_b itself may be scaled down by Illinois.
    let mut true_b = f_b;
    // Which end the last trial replaced: Illinois halves the other end's value when the
    // same end is replaced twice running, so that neither end sticks.
    let mut last = 0i8;
    for _ in 0..EVENT_ITERATIONS {
        if true_b.abs() <= EVENT_TOLERANCE || b - a <= f64::EPSILON * dt.max(t.abs()) {
            break;
        }
        let mut tau = if f_b != f_a { a - f_a * (b - a) / (f_b - f_a) } else { 0.5 * (a + b) };
        if !(tau > a && tau < b) {
            tau = 0.5 * (a + b);
        }
        let u = [v[0], slide_velocity(t + 0.5 * tau), slide_velocity(t + tau)];
        let trial = rk4_step_staged(rhs, &start, omega_ref, u, tau, evals);
        let f = rhs.contact_indicator(&trial, u[2]);
        if (f > 0.0) == (f_b > 0.0) {
            (b, f_b, true_b, at_b) = (tau, f, f, trial);
            if last == 1 {
                f_a *= 0.5;
            }
            last = 1;
        } else {
            (a, f_a) = (tau, f);
            if last == -1 {
                f_b *= 0.5;
            }
            last = -1;
            if f.abs() <= EVENT_TOLERANCE {
                // Close enough on the old side: the sub-steps after it cross the rest,
                // a time error of EVENT_TOLERANCE / δ̇ at most.
                *s = trial;
                return tau;
            }
        }
    }
    *s = at_b;
    b
}

/// Redoes the base step of `dt` from `t` (slide velocity `v` at its two ends) as
/// `refinement` RK4 sub-steps. Out of line and cold: it runs for a few base steps in a
/// thousand, and inlined it slowed the common path.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn redo<V: Fn(f64) -> f64>(
    rhs: &Rhs,
    s: &mut PlantState,
    omega_ref: f64,
    slide_velocity: &V,
    t: f64,
    dt: f64,
    v: [f64; 2],
    refinement: u32,
    evals: &mut u64,
) {
    let n = u64::from(refinement);
    let sub = dt / f64::from(refinement);
    let mut u_start = v[0];
    for j in 0..n {
        let tj = t + j as f64 * sub;
        let u_end = if j + 1 == n {
            v[1]
        } else {
            slide_velocity(tj + sub)
        };
        let u = [u_start, slide_velocity(tj + 0.5 * sub), u_end];
        *s = rk4_step_staged(rhs, s, omega_ref, u, sub, evals);
        u_start = u_end;
    }
}

/// Integrates the plant over `h` (s) under inputs held constant, with RK4 base steps of
/// `solver_step` (s), the last one shortened, and [`DEFAULT_REFINEMENT`] sub-steps for a
/// base step across a change of mode.
pub fn integrate(p: &PlantParams, s: &mut PlantState, d: &Drive, h: f64, solver_step: f64) {
    let v = d.slide_velocity;
    integrate_with(
        p,
        s,
        d.shaft_speed_ref,
        |_| v,
        0.0,
        h,
        solver_step,
        DEFAULT_REFINEMENT,
    );
}

/// Like [`integrate`], from time `t0` (s), with the slide velocity taken from `profile`
/// at every RK4 stage time (`external_velocity` held for [`SlideProfile::External`]).
#[allow(clippy::too_many_arguments)]
pub fn integrate_profile(
    p: &PlantParams,
    s: &mut PlantState,
    omega_ref: f64,
    profile: &SlideProfile,
    external_velocity: f64,
    t0: f64,
    h: f64,
    solver_step: f64,
) {
    integrate_profile_refined(
        p,
        s,
        omega_ref,
        profile,
        external_velocity,
        t0,
        h,
        solver_step,
        DEFAULT_REFINEMENT,
    );
}

/// [`integrate_profile`] with the number of sub-steps for a base step across a change of
/// mode given (`refinement` ≤ 1: plain fixed-step RK4), returning what it did.
#[allow(clippy::too_many_arguments)]
pub fn integrate_profile_refined(
    p: &PlantParams,
    s: &mut PlantState,
    omega_ref: f64,
    profile: &SlideProfile,
    external_velocity: f64,
    t0: f64,
    h: f64,
    solver_step: f64,
    refinement: u32,
) -> StepStats {
    let v = |t: f64| profile.velocity(t, external_velocity);
    integrate_with(p, s, omega_ref, v, t0, h, solver_step, refinement)
}
