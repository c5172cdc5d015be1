//! Plant physics against hand-computed numbers (SPEC §2).
//!
//! Every test states how its reference value was computed and why its tolerance is what
//! it is. Simulations use the SPEC's solver step of 20 µs and the default parameters
//! unless a test says otherwise (the FMU's default is a 250 µs base step refined across
//! mode changes; `tests/accuracy.rs` bounds the difference).

use std::f64::consts::{PI, TAU};

use fmu_plant::physics::drive::drive_signals;
use fmu_plant::physics::{
    Crank, Drive, PlantParams, PlantState, SlideProfile, SpeedChange, derivatives, equilibrium, friction,
    gaussian_noise, integrate, integrate_profile, integrate_profile_refined, outputs,
    ripple_factor, rk4_step,
};

const BAR: f64 = 1e5;
const SOLVER_STEP: f64 = 20e-6;
const RPM: f64 = PI / 30.0;

fn no_ripple() -> PlantParams {
    PlantParams {
        ripple: false,
        ..PlantParams::default()
    }
}

/// Runs `duration` seconds of fixed-step RK4 and calls `observe(t, state)` after each step.
fn simulate(
    p: &PlantParams,
    s: &mut PlantState,
    d: &Drive,
    duration: f64,
    mut observe: impl FnMut(f64, &PlantState),
) {
    let steps = (duration / SOLVER_STEP).round() as usize;
    for k in 1..=steps {
        *s = rk4_step(p, s, d, SOLVER_STEP);
        observe(k as f64 * SOLVER_STEP, s);
    }
}

/// The direct N-sine definition of the ripple factor.
fn ripple_direct(theta: f64, n: u32) -> f64 {
    let sum: f64 = (0..n)
        .map(|i| (theta + TAU * f64::from(i) / f64::from(n)).sin().max(0.0))
        .sum();
    PI / f64::from(n) * sum
}

/// Mean of the ripple over one revolution is 1 for N = 9 (and every other N).
///
/// Midpoint rule with 36 000 samples over one period of a continuous, piecewise smooth
/// periodic function: the error is O(Δθ²) ≈ 1e-8, so 1e-6 is a safe bound.
#[test]
fn ripple_mean_is_one() {
    let samples = 36_000;
    for n in 1..=12 {
        let mean: f64 = (0..samples)
            .map(|k| ripple_factor(TAU * (k as f64 + 0.5) / samples as f64, n))
            .sum::<f64>()
            / samples as f64;
        assert!((mean - 1.0).abs() < 1e-6, "N = {n}: mean {mean}");
    }
}

/// Peak-to-peak ripple for N = 9 is 1.527 %.
///
/// Hand: for odd N, r_max = π / (2N sin(π/2N)) = 1.005 095 and
/// r_min = r_max cos(π/2N) = 0.989 825, so r_max − r_min = 0.015 270. Sampled on a grid
/// of 90 000 points per revolution (Δθ = 7e-5 rad), the grid misses a smooth extremum by
/// O(Δθ²) ≈ 5e-9 and a kink by O(Δθ) ≈ 1e-5 · slope ≈ 4e-6 (the minimum is a kink,
/// where one piston's sine leaves the sum), hence 1e-5.
#[test]
fn ripple_peak_to_peak_nine_pistons() {
    let n = 9;
    let half = PI / (2.0 * f64::from(n));
    let r_max = PI / (2.0 * f64::from(n) * half.sin());
    let r_min = r_max * half.cos();
    let samples = 90_000;
    let (lo, hi) = (0..samples)
        .map(|k| ripple_factor(TAU * k as f64 / samples as f64, n))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
    assert!((hi - r_max).abs() < 1e-5, "max {hi} vs {r_max}");
    assert!((lo - r_min).abs() < 1e-5, "min {lo} vs {r_min}");
    assert!(
        ((hi - lo) - 0.015_270).abs() < 1e-5,
        "peak-to-peak {}",
        hi - lo
    );
}

/// The O(1) closed form equals the direct N-sine sum for N = 1..12.
///
/// Angles: 5 000 quasi-random ones over [−4π, 8π), plus every multiple of π/(2N) (the
/// phase boundaries where a piston enters or leaves delivery, where a rounding-prone
/// count m could go wrong). Both sides are sums of ≤ 12 sines of order one, so they
/// agree to a few ulps; 1e-12 leaves room for the argument reduction of large angles.
#[test]
fn ripple_closed_form_matches_direct_sum() {
    // Golden-ratio (Weyl) sequence: evenly spread, deterministic.
    let mut angles: Vec<f64> = (0..5_000u32)
        .map(|k| -2.0 * TAU + 6.0 * TAU * (f64::from(k) * 0.618_033_988_749_895).fract())
        .collect();
    for n in 1..=12u32 {
        for j in -48..=96 {
            angles.push(f64::from(j) * PI / (2.0 * f64::from(n)));
        }
    }
    for n in 1..=12 {
        for &theta in &angles {
            let (fast, slow) = (ripple_factor(theta, n), ripple_direct(theta, n));
            assert!(
                (fast - slow).abs() < 1e-12,
                "N = {n}, θ = {theta}: {fast} vs {slow}"
            );
        }
    }
}

/// Pump speed at the E1 initial state (20 mm/s, 10 bar) is ≈ 650 rpm.
///
/// Hand: (A_p v − C_t p_L) / D_p · 60 = (6.872e-5 − 5e-7) m³/s / 6.3e-6 m³ · 60 s/min
/// = 649.71 rpm. The equilibrium uses the same balance, so a 0.01 rpm bound only allows
/// for rounding of the hand number.
#[test]
fn equilibrium_pump_speed() {
    let s = equilibrium(&PlantParams::default(), 0.02, 10.0 * BAR, 0.02);
    let rpm = s.shaft_speed / RPM;
    assert!((rpm - 649.71).abs() < 0.01, "pump speed {rpm} rpm");
}

/// At the equilibrium (ripple off) every rate is zero except the kinematic ones.
///
/// Rates are compared with the natural scale of each state: acceleration with g, the
/// pressure rate with the build rate β_e A_p v / V_1 ≈ 7.6e7 Pa/s, the shaft acceleration
/// with the peak K_t i_max / J = 1.6e4 rad/s², the current rate with U_max / L_q, the
/// integrator rates with their gains times a unit error. What is left is floating-point
/// cancellation of terms of that size, far below 1e-9 of the scale.
#[test]
fn derivatives_vanish_at_equilibrium() {
    let p = no_ripple();
    let v = 0.02;
    let s = equilibrium(&p, v, 10.0 * BAR, 0.02);
    let d = Drive {
        shaft_speed_ref: s.shaft_speed,
        slide_velocity: v,
    };
    let r = derivatives(&p, &s, &d);
    let v1 = p.dead_volume + p.piston_area * (p.stroke - 0.02);
    let g = p.drive_gains();
    let checks = [
        ("piston acceleration", r.piston_velocity, p.gravity),
        (
            "pressure rate",
            r.high_pressure,
            p.bulk_modulus * p.piston_area * v / v1,
        ),
        (
            "shaft acceleration",
            r.shaft_speed,
            p.torque_constant() * p.current_limit / p.inertia,
        ),
        (
            "current rate",
            r.q_current,
            p.voltage_limit / p.q_inductance,
        ),
        ("speed integrator", r.speed_integral, g.speed_ki),
        ("current integrator", r.current_integral, g.current_ki),
    ];
    for (name, rate, scale) in checks {
        assert!(
            (rate / scale).abs() < 1e-9,
            "{name}: {rate} (scale {scale})"
        );
    }
    assert_eq!(r.slide_position, v);
    assert_eq!(r.piston_position, v);
    assert_eq!(r.shaft_angle, s.shaft_speed);
}

/// Closed-form build time from `p0` to `p1` (Pa) with the pump stopped, slide at `v`,
/// starting at piston position `x0`.
///
/// Quasi-static contact: F_c = K (x_s − x_p) ≈ A_p p_L, so the piston lags the slide by
/// the contact's compression rate, v_p = v − A_p ṗ / K. In the pressure equation,
/// ṗ (1 + β_e A_p² / (V_1 K)) = β_e / V_1 (A_p v − C_t p), which is linear in p:
/// p(t) = p_∞ − (p_∞ − p0) e^{−c C_t t} with p_∞ = A_p v / C_t, c = β_e / (V_1 (1 + κ)).
/// V_1 is taken at the mean position over the build, x0 + (v t − A_p (p1 − p0) / K) / 2,
/// which depends on t; three fixed-point passes converge to 1e-9.
fn hand_build_time(p: &PlantParams, v: f64, x0: f64, p0: f64, p1: f64) -> f64 {
    let p_inf = p.piston_area * v / p.leakage_coefficient;
    let mut t = 0.0;
    for _ in 0..3 {
        let travel = v * t - p.piston_area * (p1 - p0) / p.contact_stiffness;
        let x_mean = x0 + 0.5 * travel.max(0.0);
        let v1 = p.dead_volume + p.piston_area * (p.stroke - x_mean);
        let kappa = p.bulk_modulus * p.piston_area.powi(2) / (v1 * p.contact_stiffness);
        let c = p.bulk_modulus / (v1 * (1.0 + kappa));
        t = ((p_inf - p0) / (p_inf - p1)).ln() / (c * p.leakage_coefficient);
    }
    t
}

/// Simulated time for p_L to rise from `p0` to `p1` with the pump commanded to 0 rpm.
fn simulated_build_time(p: &PlantParams, v: f64, x0: f64, p0: f64, p1: f64) -> f64 {
    let mut s = equilibrium(p, v, p0, x0);
    let d = Drive {
        shaft_speed_ref: 0.0,
        slide_velocity: v,
    };
    let mut previous = (0.0, p0);
    let mut crossing = f64::NAN;
    simulate(p, &mut s, &d, 0.3, |t, s| {
        let p_load = s.high_pressure - p.charge_pressure;
        if crossing.is_nan() && p_load >= p1 {
            // Linear interpolation inside the 20 µs step.
            let (t0, q0) = previous;
            crossing = t0 + (t - t0) * (p1 - q0) / (p_load - q0);
        }
        previous = (t, p_load);
    });
    crossing
}

/// Pump stopped at the E1 step (x_p = 0.02 m, 20 mm/s): 10 → 100 bar in ≈ 0.154 s.
///
/// Hand: [`hand_build_time`] gives 0.1541 s (V_1 = 7.13e-4 m³, κ = 0.265; without the
/// contact compliance it would be 0.122 s). Tolerance 4 %: the hand value assumes the
/// pump stops at once, but the drive needs ≈ 1 ms to reverse the current at the voltage
/// limit and ≈ 4 ms to brake 68 rad/s at 42 A, passing ≈ 3 ms worth of displaced flow
/// (≈ 2 %); the cushion mass rings at ≈ 73 Hz around the quasi-static lag, and V_1 is
/// only approximated by its mean (< 0.2 %).
#[test]
fn pressure_build_with_pump_stopped() {
    let p = no_ripple();
    let hand = hand_build_time(&p, 0.02, 0.02, 10.0 * BAR, 100.0 * BAR);
    let sim = simulated_build_time(&p, 0.02, 0.02, 10.0 * BAR, 100.0 * BAR);
    eprintln!("build time at x_p = 0.02 m: hand {hand:.4} s, simulated {sim:.4} s");
    assert!((hand - 0.1541).abs() < 1e-4, "hand value {hand}");
    assert!(
        (sim / hand - 1.0).abs() < 0.04,
        "simulated {sim} s vs hand {hand} s"
    );
}

/// SPEC's "10 → 100 bar in ≈ 0.17 s" holds for the cushion at the top of its stroke.
///
/// Hand: [`hand_build_time`] from x_p = 0 gives 0.1657 s (the larger V_1 = 7.8e-4 m³ is
/// softer). Same 4 % tolerance and reasons as the x_p = 0.02 m test.
#[test]
fn pressure_build_from_top_of_stroke() {
    let p = no_ripple();
    let hand = hand_build_time(&p, 0.02, 0.0, 10.0 * BAR, 100.0 * BAR);
    let sim = simulated_build_time(&p, 0.02, 0.0, 10.0 * BAR, 100.0 * BAR);
    eprintln!("build time at x_p = 0: hand {hand:.4} s, simulated {sim:.4} s");
    assert!((hand - 0.1657).abs() < 1e-4, "hand value {hand}");
    assert!(
        (sim / hand - 1.0).abs() < 0.04,
        "simulated {sim} s vs hand {hand} s"
    );
}

/// Pump stopped, slide pushing at 20 mm/s for 0.8 s: the relief valve takes the flow.
///
/// Hand: at steady state the displaced flow leaves through the relief valve and the
/// leakage, A_p v = K_r (p_1 − p_relief) + C_t (p_1 − p_c), so
/// p_1 = (A_p v + K_r p_relief + C_t p_c) / (K_r + C_t) = 252.82 bar (ignoring the
/// 0.6 bar leakage share: p_relief + A_p v / K_r = 253.44 bar); the relief then passes
/// K_r (p_1 − p_relief) = 5.63e-5 m³/s, the leakage at 248 bar the remaining 18 % of
/// A_p v. The build takes ≈ 0.45 s
/// and the relief settles with τ = V_1 (1 + κ) / (β_e K_r) ≈ 6 ms, so after 0.8 s the
/// residual is the ring-down of the lightly damped mass, well below 0.5 bar. The
/// pressure must never exceed 255 bar (the relief opening may overshoot only by the
/// lag of that first-order response). The relief flow must match its hand value within
/// the same 0.5 bar, i.e. 1 %.
#[test]
fn relief_valve_limits_pressure() {
    let p = no_ripple();
    let v = 0.02;
    let mut s = equilibrium(&p, v, 10.0 * BAR, 0.02);
    let d = Drive {
        shaft_speed_ref: 0.0,
        slide_velocity: v,
    };
    let mut peak = 0.0_f64;
    simulate(&p, &mut s, &d, 0.8, |_, s| peak = peak.max(s.high_pressure));
    let hand = (p.piston_area * v
        + p.relief_gain * p.relief_pressure
        + p.leakage_coefficient * p.charge_pressure)
        / (p.relief_gain + p.leakage_coefficient);
    let out = outputs(&p, &s, &d);
    eprintln!(
        "relief: p_1 {:.3} bar (hand {:.3}), peak {:.3} bar, relief flow {:.3e} m³/s",
        s.high_pressure / BAR,
        hand / BAR,
        peak / BAR,
        out.relief_flow
    );
    assert!((hand / BAR - 252.82).abs() < 0.01, "hand {hand}");
    assert!(
        (s.high_pressure - hand).abs() < 0.5 * BAR,
        "p_1 {} bar",
        s.high_pressure / BAR
    );
    assert!(peak < 255.0 * BAR, "peak {} bar", peak / BAR);
    let hand_flow = p.relief_gain * (hand - p.relief_pressure);
    assert!(
        (out.relief_flow / hand_flow - 1.0).abs() < 0.01,
        "relief flow {}",
        out.relief_flow
    );
}

/// Holding 100 bar with the slide moving at 20 mm/s regenerates (ripple on).
///
/// Hand, from the equilibrium balances: ω = 2π (A_p v − C_t p_L) / D_p = 63.55 rad/s,
/// i_q = (D ω − D_p p_L / 2π) / K_t = −6.600 A, torque K_t i_q = −9.90 N·m,
/// U_q = R_s i_q + p_n ω ψ_f = 59.59 V, power 1.5 U_q i_q = −590 W. Every sample over
/// 0.2 s must regenerate; the run means must match the hand values within 1 %, the
/// ripple (±0.8 % of the flow at 164 Hz) averaging out over the 33 ripple periods.
#[test]
fn holding_pressure_regenerates() {
    let p = PlantParams::default();
    let v = 0.02;
    let mut s = equilibrium(&p, v, 100.0 * BAR, 0.02);
    let d = Drive {
        shaft_speed_ref: s.shaft_speed,
        slide_velocity: v,
    };
    let (mut power_sum, mut torque_sum, mut n) = (0.0, 0.0, 0.0);
    simulate(&p, &mut s, &d, 0.2, |_, s| {
        let out = outputs(&p, s, &d);
        assert!(out.electrical_power < 0.0, "power {}", out.electrical_power);
        assert!(out.motor_torque < 0.0, "torque {}", out.motor_torque);
        power_sum += out.electrical_power;
        torque_sum += out.motor_torque;
        n += 1.0;
    });
    let (power, torque) = (power_sum / n, torque_sum / n);
    eprintln!("regeneration: mean power {power:.2} W, mean torque {torque:.4} N·m");
    assert!((power / -590.0 - 1.0).abs() < 0.01, "power {power}");
    assert!((torque / -9.90 - 1.0).abs() < 0.01, "torque {torque}");
}

/// Slide pushing the piston into the bottom end stop with the pump running at 1500 rpm.
///
/// Start at x_p = 0.19 m: the pump outruns the displaced flow, so the cushion gives way
/// and reaches the stop at L = 0.2 m within 0.5 s; the slide then keeps compressing the
/// contact at 20 mm/s for the rest of the 1 s. Hand: statically the stop carries the
/// contact force plus weight minus the pressure force, so the penetration is
/// (F_c + m_t g − A_p p_L) / K_es (≈ 0.5 mm here); the terms left out, friction (≤ F_j),
/// viscous B_p v_p and the stop damper c_es v_p with v_p ≤ v, add at most
/// (1500 + 60 + 2000) N / K_es = 3.6 µm. Everything must stay finite.
#[test]
fn end_stop_holds_the_piston() {
    let p = PlantParams::default();
    let v = 0.02;
    let mut s = equilibrium(&p, v, 10.0 * BAR, 0.19);
    let d = Drive {
        shaft_speed_ref: 1500.0 * RPM,
        slide_velocity: v,
    };
    let mut max_penetration = 0.0_f64;
    simulate(&p, &mut s, &d, 1.0, |_, s| {
        let finite = [
            s.piston_position,
            s.piston_velocity,
            s.high_pressure,
            s.shaft_speed,
        ];
        assert!(
            finite.iter().all(|x| x.is_finite()),
            "non-finite state {s:?}"
        );
        max_penetration = max_penetration.max(s.piston_position - p.stroke);
    });
    let out = outputs(&p, &s, &d);
    let contact = p.contact_stiffness * (s.slide_position - s.piston_position);
    let expected = (contact + p.moving_mass * p.gravity - out.cushion_force) / p.end_stop_stiffness;
    let penetration = s.piston_position - p.stroke;
    let slack =
        (p.static_friction + p.viscous_damping * v + p.end_stop_damping * v) / p.end_stop_stiffness;
    eprintln!(
        "end stop: penetration {penetration:.4e} m (static {expected:.4e}), max {max_penetration:.4e}, \
         p_1 {:.3} bar",
        s.high_pressure / BAR
    );
    assert!(
        penetration > 0.0,
        "piston never reached the stop: x_p = {}",
        s.piston_position
    );
    assert!(
        (penetration - expected).abs() <= slack,
        "penetration {penetration} vs {expected}"
    );
    assert!(
        max_penetration <= expected + slack,
        "max penetration {max_penetration}"
    );
    assert!(
        s.high_pressure.abs() < 300.0 * BAR,
        "p_1 {}",
        s.high_pressure
    );
}

/// A 650 → 1500 rpm step saturates the current at i_max without winding up the integrator.
///
/// Hand: the initial current demand k_pω Δω = 2.81 A/(rad/s) · 89 rad/s = 251 A is six
/// times the limit, so the reference sits at i_max and the drive accelerates at
/// ≈ K_t i_max / J ≈ 1.6e4 rad/s² for ≈ 5 ms. Conditional integration freezes the speed
/// integrator meanwhile; once the error falls below i_max / k_pω ≈ 15 rad/s the loop is
/// linear again and overshoots at most like the unsaturated PI (21 % of the remaining
/// 15 rad/s ≈ 3 rad/s). An integrator that ran on through the saturation would have
/// collected k_iω ∫e dt ≈ 400 A and overshoot by tens of rad/s.
///
/// Bounds: reference at the limit for 3–7 ms; the actual current never above i_max
/// (+2 % for the current loop's tracking) and above 0.9 i_max for most of that time (the
/// rising back-EMF is a ramp disturbance to the current PI, which lags it by
/// ≈ (dU/dt) t / (L_q ω_c) ≈ 1.5 A after 5 ms); overshoot < 4 rad/s; the integrator state
/// within ±i_max; settled within 0.1 rad/s after 50 ms.
#[test]
fn anti_windup_bounds_overshoot() {
    let p = PlantParams::default();
    let v = 0.02;
    let mut s = equilibrium(&p, v, 10.0 * BAR, 0.02);
    let target = 1500.0 * RPM;
    let d = Drive {
        shaft_speed_ref: target,
        slide_velocity: v,
    };
    let (mut peak_speed, mut peak_current, mut peak_integral) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut limited_time, mut high_current_time) = (0.0, 0.0);
    simulate(&p, &mut s, &d, 0.05, |_, s| {
        peak_speed = peak_speed.max(s.shaft_speed);
        peak_current = peak_current.max(s.q_current.abs());
        peak_integral = peak_integral.max(s.speed_integral.abs());
        if drive_signals(&p, s, target).current_ref >= p.current_limit {
            limited_time += SOLVER_STEP;
        }
        if s.q_current > 0.9 * p.current_limit {
            high_current_time += SOLVER_STEP;
        }
    });
    eprintln!(
        "anti-windup: overshoot {:.3} rad/s, peak current {peak_current:.3} A, \
         peak integrator {peak_integral:.3} A, reference limited {:.2} ms, current > 0.9 i_max \
         {:.2} ms, final {:.3} rpm",
        peak_speed - target,
        limited_time * 1e3,
        high_current_time * 1e3,
        s.shaft_speed / RPM
    );
    assert!(
        (3e-3..7e-3).contains(&limited_time),
        "reference limited for {limited_time} s"
    );
    assert!(
        high_current_time > 0.7 * limited_time,
        "current high for {high_current_time} s"
    );
    assert!(
        peak_current < 1.02 * p.current_limit,
        "peak current {peak_current}"
    );
    assert!(
        peak_speed - target < 4.0,
        "overshoot {}",
        peak_speed - target
    );
    assert!(
        peak_integral <= p.current_limit,
        "integrator {peak_integral}"
    );
    assert!(
        (s.shaft_speed - target).abs() < 0.1,
        "final {} rad/s",
        s.shaft_speed
    );
}

/// A 1 rad/s speed step is tracked with the designed speed-loop dynamics.
///
/// Hand: with an ideal current loop the speed loop is
/// T(s) = (2ζω_n s + ω_n²) / (s² + 2ζω_n s + ω_n²), step response
/// y(t) = 1 − e^{−σt} (cos ω_d t − (σ/ω_d) sin ω_d t), σ = ζω_n, ω_d = ω_n √(1 − ζ²).
/// It reaches 63.2 % at t63 = 0.738 ms (solved numerically below) and overshoots by
/// 21.0 %. The real current loop is a first-order lag of 1/ω_c = 0.16 ms, which delays
/// the response by about that much and adds some overshoot; the step is small enough
/// (2.8 A, 141 V) to stay clear of both limits, and the pressure coupling is negligible
/// (10⁻³ N·m in a millisecond). Accepted: t63 within [t63, t63 + 2/ω_c], overshoot
/// within 15–35 %.
#[test]
fn speed_loop_bandwidth() {
    let p = no_ripple();
    let v = 0.02;
    let mut s = equilibrium(&p, v, 10.0 * BAR, 0.02);
    let w0 = s.shaft_speed;
    let d = Drive {
        shaft_speed_ref: w0 + 1.0,
        slide_velocity: v,
    };

    let sigma = p.speed_loop_damping * p.speed_loop_bandwidth;
    let wd = p.speed_loop_bandwidth * (1.0 - p.speed_loop_damping.powi(2)).sqrt();
    let ideal = |t: f64| 1.0 - (-sigma * t).exp() * ((wd * t).cos() - sigma / wd * (wd * t).sin());
    let level = 1.0 - (-1.0_f64).exp();
    let hand_t63 = (0..100_000)
        .map(|k| k as f64 * 1e-8)
        .find(|&t| ideal(t) >= level)
        .unwrap();

    let mut t63 = f64::NAN;
    let mut peak = 0.0_f64;
    simulate(&p, &mut s, &d, 0.02, |t, s| {
        let y = s.shaft_speed - w0;
        if t63.is_nan() && y >= level {
            t63 = t;
        }
        peak = peak.max(y);
    });
    let lag = 1.0 / p.current_loop_bandwidth;
    eprintln!(
        "speed step: t63 {:.4} ms (ideal {:.4} ms), overshoot {:.1} %",
        t63 * 1e3,
        hand_t63 * 1e3,
        (peak - 1.0) * 100.0
    );
    assert!((hand_t63 - 0.738e-3).abs() < 2e-6, "hand t63 {hand_t63}");
    assert!(t63 >= hand_t63 && t63 <= hand_t63 + 2.0 * lag, "t63 {t63}");
    assert!(
        (0.15..0.35).contains(&(peak - 1.0)),
        "overshoot {}",
        peak - 1.0
    );
}

/// validate() accepts the defaults and names the field and value it rejects.
#[test]
fn validate_names_the_field() {
    assert_eq!(PlantParams::default().validate(), Ok(()));

    let negative_mass = PlantParams {
        moving_mass: -1.0,
        ..PlantParams::default()
    };
    let err = negative_mass.validate().unwrap_err();
    assert!(err.contains("moving_mass") && err.contains("-1"), "{err}");

    let nan = PlantParams {
        bulk_modulus: f64::NAN,
        ..PlantParams::default()
    };
    let err = nan.validate().unwrap_err();
    assert!(err.contains("bulk_modulus") && err.contains("NaN"), "{err}");

    let friction_order = PlantParams {
        static_friction: 1000.0,
        ..PlantParams::default()
    };
    let err = friction_order.validate().unwrap_err();
    assert!(
        err.contains("static_friction") && err.contains("coulomb_friction"),
        "{err}"
    );

    let no_pistons = PlantParams {
        piston_count: 0,
        ..PlantParams::default()
    };
    assert!(no_pistons.validate().unwrap_err().contains("piston_count"));
}

/// Counter-based noise: a pure function of its arguments, standard normal in bulk.
///
/// Over n = 20 000 samples the sample mean has standard error 1/√n = 0.0071 and the
/// sample standard deviation 1/√(2n) = 0.005; the bounds are about 4 standard errors
/// (0.03 and 0.02), so a correct generator fails with probability < 1e-4, and the run is
/// deterministic anyway.
#[test]
fn gaussian_noise_statistics() {
    assert_eq!(gaussian_noise(1, 0, 42), gaussian_noise(1, 0, 42));
    assert_ne!(gaussian_noise(1, 0, 42), gaussian_noise(2, 0, 42));
    assert_ne!(gaussian_noise(1, 0, 42), gaussian_noise(1, 1, 42));
    let n = 20_000u64;
    for (seed, channel) in [(1, 0), (2, 0), (3, 1)] {
        let xs: Vec<f64> = (0..n).map(|k| gaussian_noise(seed, channel, k)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 0.03, "seed {seed}: mean {mean}");
        assert!(
            (var.sqrt() - 1.0).abs() < 0.02,
            "seed {seed}: std {}",
            var.sqrt()
        );
        assert!(xs.iter().all(|x| x.is_finite()));
    }
    // Different seeds are uncorrelated: |ρ| ~ 1/√n.
    let corr = (0..n)
        .map(|k| gaussian_noise(1, 0, k) * gaussian_noise(2, 0, k))
        .sum::<f64>()
        / n as f64;
    assert!(corr.abs() < 0.03, "correlation {corr}");
}

/// The smoothed Stribeck friction: odd, breakaway near F_j, Coulomb at speed.
///
/// Hand: at v = 5 v_ε = 5 mm/s, tanh(5) = 0.99991 and exp(−(5/8)²) = 0.67663, so
/// F = (1200 + 300 · 0.67663) · 0.99991 = 1402.86 N; at 0.1 m/s the Stribeck term is
/// e^{−156} and F = 1200 N. Same formula, so 0.01 N only covers the rounded hand digits.
#[test]
fn friction_curve() {
    let p = PlantParams::default();
    assert_eq!(friction(&p, 0.0), 0.0);
    assert!(
        (friction(&p, 0.005) - 1402.86).abs() < 0.01,
        "{}",
        friction(&p, 0.005)
    );
    assert_eq!(friction(&p, -0.005), -friction(&p, 0.005));
    assert!((friction(&p, 0.1) - 1200.0).abs() < 1e-6);
    // The general exponent path agrees with the squared fast path.
    let general = PlantParams {
        stribeck_exponent: 2.000_000_000_1,
        ..PlantParams::default()
    };
    assert!((friction(&general, 0.005) - friction(&p, 0.005)).abs() < 1e-6);
}

/// `integrate` over a 1 ms communication step equals fifty 20 µs RK4 steps; a 30 µs
/// step is one full and one half sub-step; `integrate_profile` with a constant profile
/// equals `integrate`. The pump is commanded its equilibrium speed, so the mode never
/// changes and no step is refined (`mode_change_redoes_the_step` covers that).
///
/// Sub-step times are computed from the index (k · h), so the last of the fifty differs
/// from 20 µs by at most an ulp; agreement to 1e-12 relative is expected.
#[test]
fn integrate_sub_steps() {
    let p = PlantParams::default();
    let s0 = equilibrium(&p, 0.02, 10.0 * BAR, 0.02);
    let d = Drive {
        shaft_speed_ref: s0.shaft_speed,
        slide_velocity: 0.02,
    };

    let mut a = s0;
    integrate(&p, &mut a, &d, 1e-3, SOLVER_STEP);
    let mut b = s0;
    for _ in 0..50 {
        b = rk4_step(&p, &b, &d, SOLVER_STEP);
    }
    assert!(
        (a.high_pressure / b.high_pressure - 1.0).abs() < 1e-12,
        "{a:?} vs {b:?}"
    );
    assert!((a.shaft_speed - b.shaft_speed).abs() < 1e-9);

    let mut c = s0;
    integrate(&p, &mut c, &d, 30e-6, SOLVER_STEP);
    let e = rk4_step(&p, &rk4_step(&p, &s0, &d, SOLVER_STEP), &d, 10e-6);
    assert!(
        (c.high_pressure - e.high_pressure).abs() < 1e-6,
        "{c:?} vs {e:?}"
    );

    let mut f = s0;
    integrate_profile(
        &p,
        &mut f,
        s0.shaft_speed,
        &SlideProfile::Constant { speed: 0.02 },
        0.0,
        3.0,
        1e-3,
        SOLVER_STEP,
    );
    assert_eq!(f, a);
    assert!((0.0..TAU).contains(&a.shaft_angle));
}

/// The sine profile is integrated at the RK4 stage times, not held per call.
///
/// Hand: x_s(t) = x_s(0) + A / (2πf) · (1 − cos 2πf t). Over 1 s in 1 ms calls with
/// A = 30 mm/s, f = 0.2 Hz, RK4's error on a sine is O((2πf h)⁴) per unit time, i.e.
/// ~1e-19 m; 1e-12 m bounds the rounding of 50 000 additions. A velocity held over each
/// 1 ms call would be off by ≈ A h / 2 ≈ 1.5e-5 m.
#[test]
fn sine_profile_is_integrated_accurately() {
    let p = PlantParams::default();
    let profile = SlideProfile::Sine {
        amplitude: 0.03,
        frequency: 0.2,
    };
    let mut s = equilibrium(&p, 0.0, 10.0 * BAR, 0.02);
    let x0 = s.slide_position;
    for k in 0..1000 {
        integrate_profile(
            &p,
            &mut s,
            0.0,
            &profile,
            0.0,
            k as f64 * 1e-3,
            1e-3,
            SOLVER_STEP,
        );
    }
    let w = TAU * 0.2;
    let hand = x0 + 0.03 / w * (1.0 - w.cos());
    assert!(
        (s.slide_position - hand).abs() < 1e-12,
        "{} vs {hand}",
        s.slide_position
    );
    assert!((profile.velocity(1.25, 9.0) - 0.03).abs() < 1e-15);
    assert_eq!(SlideProfile::External.velocity(1.0, 0.5), 0.5);
}

/// A base step across which the mode changes is redone as ten plain sub-steps of a tenth;
/// the others are one plain RK4 step. Stepping 250 µs at a time from the equilibrium at
/// 20 mm/s under a 1500 rpm command (the drive saturates and later leaves the limits),
/// each call must equal the one or the other exactly: both are the same arithmetic. A
/// step in which the contact lets go (the cushion yields faster than the slide follows) is
/// the third kind: the crossing is located first (`contact_events`), checked elsewhere.
#[test]
fn mode_change_redoes_the_step() {
    let p = PlantParams::default();
    let h = 250e-6;
    let d = Drive {
        shaft_speed_ref: 1500.0 * RPM,
        slide_velocity: 0.02,
    };
    let profile = SlideProfile::Constant { speed: 0.02 };
    let mut s = equilibrium(&p, 0.02, 10.0 * BAR, 0.02);
    let (mut redone, mut plain, mut events) = (0, 0, 0);
    for k in 0..400 {
        let before = s;
        let t = k as f64 * h;
        let stats =
            integrate_profile_refined(&p, &mut s, d.shaft_speed_ref, &profile, 0.0, t, h, h, 10);
        assert_eq!(stats.steps, 1);
        if stats.contact_events == 1 {
            assert_eq!(stats.redone, 1, "{stats:?}");
            events += 1;
        } else if stats.redone == 1 {
            redone += 1;
            let mut r = before;
            for _ in 0..10 {
                r = rk4_step(&p, &r, &d, h / 10.0);
            }
            assert_eq!(s, r, "step {k}");
            // The discarded base step's four evaluations, then ten sub-steps'.
            assert_eq!(stats.evaluations, 4 + 40, "{stats:?}");
        } else {
            plain += 1;
            assert_eq!(s, rk4_step(&p, &before, &d, h), "step {k}");
            assert_eq!(stats.evaluations, 4);
        }
    }
    assert!(redone > 0 && plain > 0, "{redone} redone, {plain} plain");
    assert!(events > 0, "the contact never let go");
}

/// The mode names the branches the right-hand side takes. At the equilibrium only the
/// contact is on; a pressure above the relief setting, a piston past the stroke, a
/// speed command far above the actual speed each set their own bits.
#[test]
fn mode_bits_follow_the_branches() {
    use fmu_plant::physics::drive::{CURRENT_LOOP_SHIFT, PI_FROZEN, PI_HIGH};
    use fmu_plant::physics::hydraulics::{CHECK_OPEN, RELIEF_OPEN};
    use fmu_plant::physics::mechanics::{BOTTOM_STOP, CONTACT};
    use fmu_plant::physics::{Mode, Rhs};

    let p = PlantParams::default();
    let rhs = Rhs::new(&p);
    let s = equilibrium(&p, 0.02, 10.0 * BAR, 0.02);
    let w = s.shaft_speed;
    let m = rhs.mode(&s, w, 0.02);
    assert_eq!((m.drive(), m.mechanics(), m.hydraulics()), (0, CONTACT, 0));
    assert_eq!(m.bits(), u16::from(CONTACT) << Mode::MECHANICS_SHIFT);

    let relief = PlantState {
        high_pressure: p.relief_pressure + 1.0,
        ..s
    };
    assert_eq!(rhs.mode(&relief, w, 0.02).hydraulics(), RELIEF_OPEN);
    let cavitating = PlantState {
        high_pressure: p.charge_pressure - 1.0,
        ..s
    };
    assert_eq!(rhs.mode(&cavitating, w, 0.02).hydraulics(), CHECK_OPEN);
    let bottom = PlantState {
        slide_position: p.stroke + 1e-3,
        piston_position: p.stroke + 1e-4,
        ..s
    };
    assert_eq!(rhs.mode(&bottom, w, 0.02).mechanics(), CONTACT | BOTTOM_STOP);
    let lifted = PlantState {
        slide_position: s.piston_position - 1e-3,
        ..s
    };
    assert_eq!(rhs.mode(&lifted, w, 0.02).mechanics(), 0);

    // 1500 rpm from 650: the speed PI pushes into +i_max and freezes; the current PI,
    // 42 A above the actual current, pushes into +U_max and freezes too.
    let fast = rhs.mode(&s, 1500.0 * RPM, 0.02).drive();
    let both = PI_HIGH | PI_FROZEN;
    assert_eq!(fast, both | (both << CURRENT_LOOP_SHIFT), "{fast:#b}");
}

/// The crank profile's defaults at the interface: r = 0.15 m, λ = 0.25, 3 strokes per
/// minute (ω = 2π·3/60 = π/10 rad/s), 130° from top dead centre at t = 0.
fn default_crank() -> Crank {
    Crank {
        radius: 0.15,
        rod_ratio: 0.25,
        speed: PI / 10.0,
        start_angle: 130f64.to_radians(),
    }
}

/// Slider-crank velocity by hand, v = r ω [sin φ + λ sin φ cos φ / √(1 − λ² sin² φ)]:
///
/// * φ = 130°: sin = 0.766044, cos = −0.642788, √(1 − 0.0625 · 0.586824) = 0.981491, so the
///   bracket is 0.766044 − 0.123100/0.981491 = 0.640623 and v = 0.0471239 · 0.640623
///   = 30.1886 mm/s (the contact speed the cushion must absorb, below the ≈ 46 mm/s the
///   pump can pass at 1500 rpm);
/// * φ = 90° (t = −40°/ω): the rod term vanishes, v = r ω = 47.1239 mm/s;
/// * φ = 180° (t = 50°/18° s⁻¹ = 2.7778 s, bottom dead centre) and φ = 0 (top): v = 0;
/// * φ = 270°: v = −r ω, the slide going up.
///
/// The hand values carry six digits, hence 1e-7 m/s. The velocity is also the
/// derivative of the position s(φ) = r(1 − cos φ) + l(1 − √(1 − λ² sin² φ)) (central
/// difference, error O(h² v''') ≈ 1e-14), and from 130° to bottom dead centre the slide
/// travels s(180°) − s(130°) = 0.3 − (0.246418 + 0.6 · 0.018509) = 42.48 mm, well inside
/// the cushion's 0.2 m stroke.
#[test]
fn crank_velocity_by_hand() {
    let c = default_crank();
    let w = PI / 10.0;
    assert!((c.velocity(0.0) - 0.0301886).abs() < 1e-7, "{}", c.velocity(0.0));
    assert!((c.velocity(-40f64.to_radians() / w) - 0.0471239).abs() < 1e-7);
    let bdc = c.bottom_dead_centre();
    assert!((bdc - 50.0 / 18.0).abs() < 1e-12, "{bdc}");
    assert!(c.velocity(bdc).abs() < 1e-15);
    assert!(c.velocity(-130f64.to_radians() / w).abs() < 1e-15, "top dead centre");
    assert!((c.velocity(140f64.to_radians() / w) + 0.0471239).abs() < 1e-7, "270°: up");
    for t in [0.0, 0.7, 1.9, 2.6] {
        let h = 1e-4;
        let numeric = (c.position(t + h) - c.position(t - h)) / (2.0 * h);
        assert!((numeric - c.velocity(t)).abs() < 1e-10, "t = {t}: {numeric} vs {}", c.velocity(t));
    }
    let travel = c.position(bdc) - c.position(0.0);
    assert!((travel - 0.04248).abs() < 1e-5, "{travel}");
    // Decelerating all the way from 130° to bottom dead centre.
    let v: Vec<f64> = (0..=27).map(|k| c.velocity(k as f64 * 0.1)).collect();
    assert!(v.windows(2).all(|w| w[1] < w[0]), "{v:?}");
    assert_eq!(SlideProfile::Crank(c).velocity(1.0, 9.0), c.velocity(1.0));
}

/// A rod ratio of 1 or more (the rod cannot reach around the crank) and a negative
/// speed are refused with the parameter's name.
#[test]
fn crank_validation_names_the_parameter() {
    let bad = |c: Crank| SlideProfile::Crank(c).validate().unwrap_err();
    assert!(bad(Crank { rod_ratio: 1.0, ..default_crank() }).contains("crank_rod_ratio"));
    assert!(bad(Crank { rod_ratio: 0.0, ..default_crank() }).contains("crank_rod_ratio"));
    assert!(bad(Crank { speed: -1.0, ..default_crank() }).contains("crank_speed"));
    assert!(bad(Crank { radius: 0.0, ..default_crank() }).contains("crank_radius"));
    assert!(SlideProfile::Crank(default_crank()).validate().is_ok());
    let stopped = Crank { speed: 0.0, ..default_crank() };
    assert_eq!(stopped.bottom_dead_centre(), f64::INFINITY);
}

/// The servo profile: 20 mm/s until 1.05 s, a cosine to 10 mm/s over 0.1 s: exactly
/// halfway (15 mm/s) at 1.10 s, (1 − cos 45°)/2 = 0.146447 of the way at 1.075 s, 10 mm/s
/// from 1.15 s on; a zero duration is a jump at the change time.
#[test]
fn servo_speed_change_by_hand() {
    let s = SpeedChange {
        speed: 0.02,
        speed_2: 0.01,
        change_time: 1.05,
        change_duration: 0.1,
    };
    assert_eq!(s.velocity(0.0), 0.02);
    assert_eq!(s.velocity(1.05), 0.02);
    assert!((s.velocity(1.10) - 0.015).abs() < 1e-15);
    assert!((s.velocity(1.075) - (0.02 - 0.01 * 0.146447)).abs() < 1e-8);
    assert_eq!(s.velocity(1.15), 0.01);
    assert_eq!(s.velocity(3.0), 0.01);
    let jump = SpeedChange { change_duration: 0.0, ..s };
    assert_eq!((jump.velocity(1.0499), jump.velocity(1.05)), (0.02, 0.01));
    let bad = SpeedChange { change_duration: -0.1, ..s };
    assert!(SlideProfile::Servo(bad).validate().unwrap_err().contains("slide_change_duration"));
}

/// The crank profile is integrated at the RK4 stage times: after 2.5 s of 1 ms calls the
/// slide has moved by s(φ(2.5)) − s(φ(0)) of the crank's own position formula. RK4's
/// error on this smooth motion is far below 1e-12 m (the rounding of 125 000 additions).
#[test]
fn crank_profile_is_integrated_accurately() {
    let p = PlantParams::default();
    let c = default_crank();
    let profile = SlideProfile::Crank(c);
    let mut s = equilibrium(&p, c.velocity(0.0), 10.0 * BAR, 0.02);
    let x0 = s.slide_position;
    for k in 0..2500 {
        integrate_profile(&p, &mut s, 0.0, &profile, 0.0, k as f64 * 1e-3, 1e-3, SOLVER_STEP);
    }
    let hand = x0 + c.position(2.5) - c.position(0.0);
    assert!((s.slide_position - hand).abs() < 1e-12, "{} vs {hand}", s.slide_position);
}

/// The equilibrium the plant starts from holds at the velocity every profile has at
/// t = 0: the crank's 30.19 mm/s, the servo's 20 mm/s before its change. Rates as in
/// [`derivatives_vanish_at_equilibrium`]; the piston acceleration is compared with the
/// crank's own deceleration at 130°, r ω² [cos φ + λ cos 2φ / √(…) + …] ≈ −0.0101 m/s²,
/// which the equilibrium, a balance at constant velocity, leaves out: it is m_t a ≈ 3 N on
/// the contact, a thousandth of the contact force.
#[test]
fn every_profile_starts_in_equilibrium() {
    let p = no_ripple();
    let profiles = [
        SlideProfile::Crank(default_crank()),
        SlideProfile::Servo(SpeedChange {
            speed: 0.02,
            speed_2: 0.01,
            change_time: 1.05,
            change_duration: 0.1,
        }),
    ];
    for profile in profiles {
        let v = profile.velocity(0.0, 0.0);
        let s = equilibrium(&p, v, 10.0 * BAR, 0.0);
        let d = Drive {
            shaft_speed_ref: s.shaft_speed,
            slide_velocity: v,
        };
        let r = derivatives(&p, &s, &d);
        let v1 = p.dead_volume + p.piston_area * p.stroke;
        assert!((r.piston_velocity / p.gravity).abs() < 1e-9, "{profile:?}: {r:?}");
        assert!((r.high_pressure / (p.bulk_modulus * p.piston_area * v / v1)).abs() < 1e-9, "{profile:?}: {r:?}");
        assert!(r.shaft_speed.abs() < 1e-9 * p.torque_constant() * p.current_limit / p.inertia);
        // Pump speed (A_p v − C_t p_L) / D_p.
        let q = p.piston_area * v - p.leakage_coefficient * 10.0 * BAR;
        assert!((s.shaft_speed - TAU * q / p.pump_displacement).abs() < 1e-9);
        // One 1 ms call from that state under the equilibrium command: the pressure moves
        // only by what the slide's change of speed over 1 ms displaces (the crank loses
        // 0.010 mm/s in 1 ms: β_e/V_1 · A_p · Δv/2 · 1 ms ≈ 0.18 mbar; the servo profile
        // is constant until 1.05 s).
        let mut after = s;
        integrate_profile(&p, &mut after, s.shaft_speed, &profile, 0.0, 0.0, 1e-3, SOLVER_STEP);
        let dp = (after.high_pressure - s.high_pressure) / BAR;
        assert!(dp.abs() < 3e-4, "{profile:?}: {dp} bar in 1 ms");
    }
}

/// The contact force output is K (x_s − x_p): at the equilibrium at 20 mm/s and 10 bar
/// it carries the static balance A_p p_L + B_p v + F_f(v) − m_t g = 3436 + 60 + 1200.58
/// − 2943 = 1753.58 N (F_f(20 mm/s) = 1200 + 300 e^{−6.25} = 1200.58 N); with the slide
/// lifted off the blank holder it is exactly 0.
#[test]
fn contact_force_output() {
    let p = PlantParams::default();
    let s = equilibrium(&p, 0.02, 10.0 * BAR, 0.02);
    let d = Drive {
        shaft_speed_ref: s.shaft_speed,
        slide_velocity: 0.02,
    };
    let f = outputs(&p, &s, &d).contact_force;
    assert!((f - 1753.58).abs() < 0.01, "{f} N");
    let lifted = PlantState {
        slide_position: s.piston_position - 1e-4,
        ..s
    };
    assert_eq!(outputs(&p, &lifted, &d).contact_force, 0.0);
}
