//! Tests of the control algorithms: discretization, ESO, MPC, PID, the controller, and a
//! closed loop on a reduced plant. Each test says how its expected number was obtained.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmu_controller::control::{
    Controller, ControllerParams, Eso, EsoParams, InputPenalty, Measurements, ModelParams, Mpc,
    MpcInput, MpcParams, PA_PER_BAR, Pid, PidParams, QpSolver, SolverStatus, Strategy, discretize,
};
use nalgebra::{Matrix2, Matrix3, Vector3};

// ---------------------------------------------------------------------------------------
// Helpers: a counting allocator (per thread), a seeded generator, the default numbers.
// ---------------------------------------------------------------------------------------

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting allocations made by the current thread.
struct Counting;

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

/// SplitMix64: a small seeded generator, so every "random" test is reproducible.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit();
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

const TS: f64 = 1e-3;
const BAR: f64 = PA_PER_BAR;

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
}

// ---------------------------------------------------------------------------------------
// Discretization
// ---------------------------------------------------------------------------------------

/// The ZOH matrices against the closed form. With `a = βC_t/V_1`, `k = βA_p/V_1`,
/// `g = βD_p/(60 V_1)` and `φ = (1 − e^{−aT})/a`, the exact ZOH of the pressure row is
/// `p⁺ = e^{−aT} p + kφ v − gφ u + φ d`, and the position row `x⁺ = x + T v`. At
/// x_p = 20 mm: V_1 = 1e-4 + 3.436e-3·0.18 = 7.1848e-4 m³, a = 0.55673 1/s,
/// k = 3.8259e9 Pa/m, g = 1.16913e5 Pa/s per rpm, φ = 0.99972e-3 s.
#[test]
fn zoh_matches_the_closed_form() {
    // A rigid contact gives the hand-computed coefficients; the default contact
    // (5e7 N/m) scales all three by c = 1/(1 + β A_p²/(V_1 K)) = 1/(1 + 9444.9/35924)
    // = 0.79182 at 20 mm.
    let compliant = ModelParams::default();
    let m = ModelParams { contact_stiffness: 0.0, ..ModelParams::default() };
    let (rigid, soft) = (m.coefficients(0.02), compliant.coefficients(0.02));
    assert!(rel_close(compliant.compliance_factor(0.02), 0.79182, 1e-5));
    for (r, s) in [(rigid.leak_pole, soft.leak_pole), (rigid.velocity_gain, soft.velocity_gain), (rigid.speed_gain, soft.speed_gain)] {
        assert!(rel_close(s, r * compliant.compliance_factor(0.02), 1e-12), "{s} vs {r}");
    }
    let x_p = 0.02;
    let v1 = m.dead_volume + m.piston_area * (m.stroke - x_p);
    assert!(rel_close(v1, 7.1848e-4, 1e-12));
    let a = m.bulk_modulus * m.leakage_coefficient / v1;
    let k = m.bulk_modulus * m.piston_area / v1;
    let g = m.bulk_modulus * m.pump_displacement / (60.0 * v1);
    assert!(rel_close(a, 0.55673, 1e-4) && rel_close(g, 1.16913e5, 1e-5));
    let phi = (1.0 - (-a * TS).exp()) / a;
    let d = discretize(&m, x_p, TS);
    let a_expected = Matrix3::new(1.0, TS, 0.0, 0.0, 1.0, 0.0, 0.0, k * phi, (-a * TS).exp());
    for (got, want) in d.a.iter().zip(a_expected.iter()) {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "A_d {got} vs {want}"
        );
    }
    assert!(d.b[0].abs() < 1e-20);
    assert!(d.b[1].abs() < 1e-20);
    assert!(
        rel_close(d.b[2], -g * phi, 1e-12),
        "B_d {} vs {}",
        d.b[2],
        -g * phi
    );
    assert!(d.e[0].abs() < 1e-20 && d.e[1].abs() < 1e-20);
    assert!(rel_close(d.e[2], phi, 1e-12), "E_d {} vs {phi}", d.e[2]);

    // The definition: the exponential of the augmented matrix (nalgebra's Padé).
    let c = m.coefficients(x_p);
    let mut aug = nalgebra::SMatrix::<f64, 5, 5>::zeros();
    aug[(0, 1)] = 1.0;
    aug[(2, 1)] = c.velocity_gain;
    aug[(2, 2)] = -c.leak_pole;
    aug[(2, 3)] = -c.speed_gain;
    aug[(2, 4)] = 1.0;
    let padé = (aug * TS).exp();
    for i in 0..3 {
        for (j, got) in [d.a[(i, 0)], d.a[(i, 1)], d.a[(i, 2)], d.b[i], d.e[i]].into_iter().enumerate() {
            let want = padé[(i, j)];
            // Padé leaves rounding residue (≈ 1e-20) where the closed form has exact zeros.
            assert!((got - want).abs() <= 1e-12 * want.abs() + 1e-18, "({i},{j}): {got} vs Padé {want}");
        }
    }

    // Without leakage the pole is at 0 and φ = T exactly.
    let no_leak = ModelParams {
        leakage_coefficient: 0.0,
        ..ModelParams::default()
    };
    let d0 = discretize(&no_leak, x_p, TS);
    assert!(rel_close(d0.e[2], TS, 1e-12));
    assert!(rel_close(d0.a[(2, 2)], 1.0, 1e-15));
}

/// The ZOH matrices against a fine forward-Euler integration of the continuous model
/// over one sample (10⁵ sub-steps, error O(h) ≈ 1e-8 relative), from a state with every
/// term active: x_p = 50 mm, v = 30 mm/s, p = 120 bar, u = 400 rpm, d = 200 bar/s.
#[test]
fn zoh_matches_a_fine_euler_integration() {
    let m = ModelParams::default();
    let (x0, v0, p0, u, dist) = (0.05, 0.03, 120.0 * BAR, 400.0, 200.0 * BAR);
    let c = m.coefficients(x0);
    let n = 100_000;
    let h = TS / n as f64;
    let (mut x, mut p) = (x0, p0);
    for _ in 0..n {
        let pdot = c.velocity_gain * v0 - c.speed_gain * u - c.leak_pole * p + dist;
        x += h * v0;
        p += h * pdot;
    }
    let d = discretize(&m, x0, TS);
    let next = d.a * Vector3::new(x0, v0, p0) + d.b * u + d.e * dist;
    // (10⁵ additions of h·v leave a rounding error of order 1e-11 in x.)
    assert!(rel_close(next[0], x, 1e-9), "x {} vs {x}", next[0]);
    assert!(rel_close(next[1], v0, 1e-12));
    assert!(rel_close(next[2], p, 1e-8), "p {} vs {p}", next[2]);
}

/// `steady_speed` is SPEC's u_ss = 60 (A_p v − C_t p)/D_p: at 20 mm/s and 100 bar,
/// 60·(6.872e-5 − 5e-6)/6.3e-6 = 606.8 rpm (the plant's 650 rpm at 10 bar is
/// 60·(6.872e-5 − 5e-7)/6.3e-6 = 649.7 rpm). The holding speed adds d/g.
#[test]
fn steady_speed_matches_spec() {
    let m = ModelParams::default();
    assert!(rel_close(m.steady_speed(0.02, 100.0 * BAR), 606.857, 1e-5));
    assert!(rel_close(m.steady_speed(0.02, 10.0 * BAR), 649.714, 1e-5));
    let g = m.coefficients(0.02).speed_gain;
    let hold = m.holding_speed(0.02, 0.02, 100.0 * BAR, 50.0 * BAR);
    assert!(rel_close(hold, 606.857 + 50.0 * BAR / g, 1e-5));
}

#[test]
fn model_validation_names_the_field() {
    let bad = ModelParams {
        bulk_modulus: -1.0,
        ..ModelParams::default()
    };
    let err = bad.validate().unwrap_err();
    assert!(err.contains("bulk_modulus") && err.contains("-1"), "{err}");
    assert!(ModelParams::default().validate().is_ok());
}

// ---------------------------------------------------------------------------------------
// ESO
// ---------------------------------------------------------------------------------------

/// The exact sampled pressure model the ESO is designed on (V_1 at the true position).
fn true_pressure_step(m: &ModelParams, x: f64, v: f64, p: f64, u: f64, d: f64) -> f64 {
    let dm = discretize(m, x, TS);
    (dm.a * Vector3::new(x, v, p) + dm.b * u + dm.e * d)[2]
}

/// The documented gains place the poles: for the position observer the error matrix
/// `A_d − L C` must have trace 3λ, sum of principal 2×2 minors 3λ² and determinant λ³
/// (the coefficients of (z − λ)³); for the pressure ESO trace 2λ and determinant λ².
/// Computed here from the formulas in the module docs, independently of the code.
#[test]
fn eso_gain_formulas_place_every_pole_at_exp_minus_omega_t() {
    let t = TS;
    for w in [10.0, 30.0, 300.0] {
        let lam = (-w * t).exp();
        let c = 1.0 - lam;
        let (l1, l2, l3) = (
            3.0 * c,
            (3.0 * c * c - 0.5 * c * c * c) / t,
            c * c * c / (t * t),
        );
        let m = Matrix3::new(1.0 - l1, t, 0.5 * t * t, -l2, 1.0, t, -l3, 0.0, 1.0);
        let minors = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] + m[(0, 0)] * m[(2, 2)]
            - m[(0, 2)] * m[(2, 0)]
            + m[(1, 1)] * m[(2, 2)]
            - m[(1, 2)] * m[(2, 1)];
        assert!(rel_close(m.trace(), 3.0 * lam, 1e-12));
        assert!(rel_close(minors, 3.0 * lam * lam, 1e-9));
        assert!(rel_close(m.determinant(), lam.powi(3), 1e-9));
    }
    let md = ModelParams::default();
    let dm = discretize(&md, 0.02, t);
    let (alpha, phi) = (dm.a[(2, 2)], dm.e[2]);
    for w in [20.0, 50.0, 400.0] {
        let lam = (-w * t).exp();
        let (l1, l2) = (alpha + 1.0 - 2.0 * lam, (1.0 - lam).powi(2) / phi);
        let m = Matrix2::new(alpha - l1, phi, -l2, 1.0);
        assert!(rel_close(m.trace(), 2.0 * lam, 1e-12));
        assert!(rel_close(m.determinant(), lam * lam, 1e-9));
    }
}

/// Constant disturbance step D = 50 bar/s, piston at rest (so V_1 and the gains are
/// constant), estimates exact except d̂ = 0. The error matrix is M = λI + N with N² = 0,
/// so `e_k = λ^{k−1}(λ e_0 + k N e_0)` exactly: with e_0 = [0, −D],
/// `e_d(k) = −D λ^{k−1}(λ + k(1 − λ))` and `e_p(k) = −D k λ^{k−1} φ`.
/// After 5 time constants (k = 5/(ω_p T) = 100 at ω_p = 50 rad/s) that is
/// e_d = −0.0413 D, the continuous (1 + ωt)e^{−ωt} = 6e^{−5} = 0.040.
#[test]
fn eso_converges_on_a_constant_disturbance_at_the_designed_rate() {
    let m = ModelParams::default();
    let params = EsoParams::default();
    let (x, v, u, big_d) = (0.02, 0.0, 300.0, 50.0 * BAR);
    let mut eso = Eso::new(params, &m, TS);
    let mut p = 100.0 * BAR;
    eso.reset(x, v, p);
    let lam = (-params.pressure_bandwidth * TS).exp();
    let phi = discretize(&m, x, TS).e[2];
    let k_5tau = (5.0 / (params.pressure_bandwidth * TS)).round() as i32;
    for k in 1..=200 {
        eso.update(x, p, u);
        p = true_pressure_step(&m, x, v, p, u, big_d);
        let e_d = eso.disturbance() - big_d;
        let e_p = eso.pressure() - p;
        let kf = f64::from(k);
        let want_d = -big_d * lam.powi(k - 1) * (lam + kf * (1.0 - lam));
        let want_p = -big_d * kf * lam.powi(k - 1) * phi;
        assert!(
            (e_d - want_d).abs() < 1e-6 * big_d,
            "k {k}: e_d {e_d} vs {want_d}"
        );
        assert!(
            (e_p - want_p).abs() < 1e-6 * BAR,
            "k {k}: e_p {e_p} vs {want_p}"
        );
        if k == k_5tau {
            assert!(
                (e_d / big_d + 0.0413).abs() < 5e-4,
                "after 5τ: {}",
                e_d / big_d
            );
        }
    }
}

/// Ramp disturbance d = r t with r = 2000 bar/s², piston moving at 20 mm/s (so the gains
/// follow V_1). Steady state of `e_{k+1} = (A − LC) e_k − [0, rT]`:
/// `e_d = −2rT/(1 − λ)`, `e_p = −rTφ/(1 − λ)²`. For ω_p = 50 rad/s:
/// 2T/(1 − e^{−0.05}) = 0.041008 s, so e_d = −82.0 bar/s (continuous theory: 2r/ω_p =
/// 80 bar/s). The position observer tracks the constant velocity exactly.
#[test]
fn eso_lags_a_ramp_disturbance_by_two_over_omega() {
    let m = ModelParams::default();
    let params = EsoParams::default();
    let (v, u, r) = (0.02, 500.0, 2000.0 * BAR);
    let mut eso = Eso::new(params, &m, TS);
    let (mut x, mut p, mut d) = (0.0, 50.0 * BAR, 0.0);
    eso.reset(x, v, p);
    for _ in 0..1000 {
        eso.update(x, p, u);
        p = true_pressure_step(&m, x, v, p, u, d);
        x += v * TS;
        d += r * TS;
    }
    let lam = (-params.pressure_bandwidth * TS).exp();
    let want = -2.0 * r * TS / (1.0 - lam);
    assert!(rel_close(want, -82.016 * BAR, 1e-4));
    let e_d = eso.disturbance() - d;
    assert!(
        rel_close(e_d, want, 1e-3),
        "e_d {} vs {} bar/s",
        e_d / BAR,
        want / BAR
    );
    let phi = discretize(&m, x, TS).e[2];
    let e_p = eso.pressure() - p;
    let want_p = -r * TS * phi / (1.0 - lam).powi(2);
    assert!(rel_close(e_p, want_p, 2e-3), "e_p {e_p} vs {want_p}");
    assert!((eso.velocity() - v).abs() < 1e-12);
    assert!((eso.position() - x).abs() < 1e-12);
}

/// A velocity step of 5 mm/s seen by the position observer: the error obeys
/// `e_{k+1} = M e_k` with M from the documented gains, so it equals `M^k e_0` to
/// rounding; and after 10 time constants (k = 10/(ω_x T) = 333) the velocity error is
/// below 1 % of the step (continuous: (1 + ωt + (ωt)²/2)·e^{−ωt} ≈ 0.0028 at ωt = 10,
/// with the ωt-polynomial of the triple pole).
#[test]
fn position_observer_converges_with_the_designed_poles() {
    let m = ModelParams::default();
    let params = EsoParams::default();
    let t = TS;
    let lam = (-params.position_bandwidth * t).exp();
    let c = 1.0 - lam;
    let (l1, l2, l3) = (
        3.0 * c,
        (3.0 * c * c - 0.5 * c * c * c) / t,
        c * c * c / (t * t),
    );
    let mm = Matrix3::new(1.0 - l1, t, 0.5 * t * t, -l2, 1.0, t, -l3, 0.0, 1.0);
    let mut eso = Eso::new(params, &m, t);
    let v = 0.005;
    eso.reset(0.0, 0.0, 10.0 * BAR);
    let mut e = Vector3::new(0.0, -v, 0.0);
    let mut x = 0.0;
    let k_end = (10.0 / (params.position_bandwidth * t)).round() as usize;
    for _ in 0..k_end {
        eso.update(x, 10.0 * BAR, 0.0);
        x += v * t;
        e = mm * e;
        let got = Vector3::new(eso.position() - x, eso.velocity() - v, eso.acceleration());
        assert!((got - e).norm() < 1e-9 * (1.0 + e.norm()), "{got} vs {e}");
    }
    assert!(
        (eso.velocity() - v).abs() < 0.01 * v,
        "v error {}",
        eso.velocity() - v
    );
}

/// Standard deviations of v̂ (m/s), p̂ (bar) and d̂ (bar/s) under white measurement noise
/// σ_p = 0.3 bar, σ_x = 5 µm at 1 kHz, cushion at rest at 100 bar, from 200 000 seeded
/// samples (the first 2000 dropped).
fn eso_noise(params: EsoParams) -> (f64, f64, f64) {
    let m = ModelParams::default();
    let mut eso = Eso::new(params, &m, TS);
    let (x, p) = (0.02, 100.0 * BAR);
    let u = m.steady_speed(0.0, p);
    eso.reset(x, 0.0, p);
    let mut rng = Rng(7);
    let total = 200_000;
    let mut samples = Vec::with_capacity(total);
    for k in 0..total {
        eso.update(x + 5e-6 * rng.normal(), p + 0.3 * BAR * rng.normal(), u);
        if k >= 2000 {
            samples.push([eso.velocity(), eso.pressure(), eso.disturbance()]);
        }
    }
    let n = samples.len() as f64;
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mean = samples.iter().map(|s| s[c]).sum::<f64>() / n;
        *o = (samples.iter().map(|s| (s[c] - mean).powi(2)).sum::<f64>() / n).sqrt();
    }
    (out[0], out[1] / BAR, out[2] / BAR)
}

/// Noise on the estimates with the default bandwidths (ω_x = 30, ω_p = 50 rad/s), the
/// numbers of the ESO module docs. Expected, analytically (continuous approximation of
/// the pressure ESO driven by white noise of density σ_p² T):
/// σ(p̂) = σ_p √(5ω_pT/4) = 0.3·√0.0625 = 0.075 bar and
/// σ(d̂) = σ_p √(ω_p³T/4) = 0.3·√31.25 = 1.68 bar/s (the velocity noise adds little);
/// σ(v̂) = 0.034 mm/s is the discrete observer's own (Σ h_k² of its impulse response;
/// the continuous formula does not apply: the prediction-form observer has no direct
/// feedthrough from y to v̂). Tolerance 10 %.
#[test]
fn eso_noise_matches_the_documented_values() {
    let (sv, sp, sd) = eso_noise(EsoParams::default());
    eprintln!(
        "σ(v̂) = {:.4} mm/s, σ(p̂) = {sp:.4} bar, σ(d̂) = {sd:.3} bar/s",
        sv * 1e3
    );
    assert!((sp - 0.075).abs() < 0.1 * 0.075, "σ(p̂) {sp}");
    assert!((sd - 1.68).abs() < 0.1 * 1.68, "σ(d̂) {sd}");
    assert!((sv * 1e3 - 0.034).abs() < 0.1 * 0.034, "σ(v̂) {}", sv * 1e3);
}

/// Prints the noise table of the ESO module docs (`--ignored --nocapture`).
#[test]
#[ignore]
fn print_eso_noise_table() {
    for wx in [15.0, 30.0, 60.0, 150.0] {
        let (sv, _, _) = eso_noise(EsoParams {
            position_bandwidth: wx,
            pressure_bandwidth: 50.0,
        });
        eprintln!("ω_x {wx:5}: σ(v̂) {:.4} mm/s", sv * 1e3);
    }
    for wp in [25.0, 50.0, 100.0, 200.0] {
        let (_, sp, sd) = eso_noise(EsoParams {
            position_bandwidth: 30.0,
            pressure_bandwidth: wp,
        });
        eprintln!("ω_p {wp:5}: σ(p̂) {sp:.4} bar, σ(d̂) {sd:.3} bar/s");
    }
}

// ---------------------------------------------------------------------------------------
// MPC
// ---------------------------------------------------------------------------------------

fn random_input(rng: &mut Rng) -> MpcInput {
    MpcInput {
        x_p: rng.range(0.0, 0.2),
        v_p: rng.range(-0.01, 0.05),
        p_l: rng.range(0.0, 250.0) * BAR,
        disturbance: rng.range(-500.0, 500.0) * BAR,
        acceleration: 0.0,
        reference_rate: 0.0,
        u_prev: rng.range(-100.0, 1600.0),
        p_ref: rng.range(10.0, 200.0) * BAR,
        in_band: rng.unit() < 0.3,
    }
}

/// Predicted pressures (bar) of the prediction model for the plan `du` (rpm), from the
/// input's state, with the speed held after the control horizon.
fn simulate_plan(
    m: &ModelParams,
    input: &MpcInput,
    u_prev: f64,
    du: &[f64],
    hp: usize,
) -> Vec<f64> {
    let dm = discretize(m, input.x_p, TS);
    let mut x = Vector3::new(input.x_p, input.v_p, input.p_l);
    let mut u = u_prev;
    let mut out = Vec::with_capacity(hp);
    for i in 0..hp {
        if i < du.len() {
            u += du[i];
        }
        x = dm.a * x + dm.b * u + dm.e * input.disturbance;
        out.push(x[2] / BAR);
    }
    out
}

/// 400 seeded random inputs (positions over the stroke, velocities −10…50 mm/s,
/// pressures 0–250 bar, disturbances ±500 bar/s, previous speeds even outside the
/// limits, references 10–200 bar): every QP is solved (the output bounds are soft, so
/// none is infeasible); the command is finite, in [0, 1500] rpm and within 100 rpm of
/// the (clamped) previous one; every planned speed and increment is within the limits;
/// and the exact penalty holds the hard upper bound exactly wherever it can be met:
/// where the fastest release (speed ramped up at the rate limit, computed here
/// independently) keeps every bounded point (from the third) below 1.075 p_ref, the hard slack is zero and the
/// prediction of the returned plan, simulated here, stays under the bound. Where it
/// cannot be met, the slack is at least what the fastest release leaves over.
#[test]
fn mpc_honours_limits_and_holds_the_hard_bound_exactly_where_it_can() {
    let m = ModelParams::default();
    let prm = MpcParams::default();
    let mut mpc = Mpc::new(prm.clone(), m.clone(), TS).unwrap();
    let mut rng = Rng(2025);
    let (mut exact, mut softened) = (0, 0);
    for _ in 0..400 {
        let input = MpcInput { in_band: false, ..random_input(&mut rng) };
        let out = mpc.solve(&input);
        let u_prev = input.u_prev.clamp(prm.speed_min, prm.speed_max);
        assert!(out.u.is_finite());
        assert!(out.u >= prm.speed_min && out.u <= prm.speed_max, "u {}", out.u);
        assert!((out.u - u_prev).abs() <= prm.rate_limit + 1e-9, "Δu {}", out.u - u_prev);
        assert_ne!(out.status, SolverStatus::Fallback, "{:?} on {input:?}", mpc.qp_status());
        let plan = mpc.plan();
        let mut u = u_prev;
        for &du in plan {
            assert!(du.abs() <= prm.rate_limit * (1.0 + 1e-6) + 1e-6, "planned Δu {du}");
            u += du;
            assert!(u >= prm.speed_min - 1e-4 && u <= prm.speed_max + 1e-4, "planned u {u}");
        }
        let r = input.p_ref / BAR;
        let predicted = simulate_plan(&m, &input, u_prev, plan, prm.prediction_horizon);
        let mut ramp = Vec::new();
        let mut room = prm.speed_max - u_prev;
        for _ in 0..prm.control_horizon {
            let d = prm.rate_limit.min(room).max(0.0);
            room -= d;
            ramp.push(d);
        }
        let fastest = simulate_plan(&m, &input, u_prev, &ramp, prm.prediction_horizon);
        let bound = prm.hard_upper * r;
        // The hard bounds start at the third predicted point (the first two cannot be moved).
        let bounded = 2;
        let least_excess = fastest[bounded..].iter().map(|p| p - bound).fold(0.0, f64::max);
        let (_, hard_slack) = mpc.slacks();
        if least_excess == 0.0 && fastest[bounded..].iter().all(|p| *p < bound - 0.05) {
            exact += 1;
            assert!(hard_slack < 1e-6, "hard slack {hard_slack} bar where the bound can be met");
            for (i, p) in predicted.iter().enumerate().skip(bounded) {
                assert!(*p <= bound + 1e-4, "point {}: {p} bar above the bound {bound}", i + 1);
            }
        } else if least_excess > 0.0 {
            softened += 1;
            assert!(hard_slack >= least_excess - 1e-3, "slack {hard_slack} below the unavoidable {least_excess}");
        }
    }
    eprintln!("{exact} held exactly, {softened} softened");
    assert!(exact > 100 && softened > 10, "{exact} exact, {softened} softened");
}

/// Update-then-solve equals a fresh solve: one MPC is updated in place over 300 samples
/// of a seeded random walk, a second one is built fresh for the last input; the command
/// must agree to 1e-6 rpm (both solve the same QP with the same fixed scaling, so they
/// take the same iterates and agree to rounding).
#[test]
fn update_then_solve_equals_a_fresh_solve() {
    let m = ModelParams::default();
    let prm = MpcParams::default();
    let mut reused = Mpc::new(prm.clone(), m.clone(), TS).unwrap();
    let mut rng = Rng(11);
    let mut input = MpcInput {
        x_p: 0.02,
        v_p: 0.02,
        p_l: 10.0 * BAR,
        disturbance: 0.0,
        acceleration: 0.0,
        reference_rate: 0.0,
        u_prev: 650.0,
        p_ref: 100.0 * BAR,
        in_band: false,
    };
    let mut last = reused.solve(&input);
    for _ in 0..300 {
        input.x_p = (input.x_p + 2e-5).min(0.2);
        input.p_l = (input.p_l + rng.range(-2.0, 4.0) * BAR).max(0.0);
        input.disturbance = rng.range(-100.0, 100.0) * BAR;
        input.u_prev = last.u;
        input.in_band = input.p_l > 0.975 * input.p_ref;
        last = reused.solve(&input);
    }
    let mut fresh = Mpc::new(prm, m, TS).unwrap();
    let once = fresh.solve(&input);
    assert_eq!(last.status, once.status);
    assert!(
        (last.u - once.u).abs() < 1e-6,
        "reused {} vs fresh {}",
        last.u,
        once.u
    );
    for (a, b) in reused.plan().iter().zip(fresh.plan()) {
        assert!((a - b).abs() < 1e-6, "plans differ: {a} vs {b}");
    }
}

/// A forced failure gives the fallback status with the previous command held (the
/// controller then applies its PID law): (1) Clarabel alone with max_iterations = 1;
/// (2) a NaN input. What used to be infeasible, the hard lower bound out of reach (in
/// band at 50 bar with p_ref = 100 bar: p ≥ 95 bar cannot be reached in 30 ms), is now
/// solved, with a positive hard slack and the pump slowed at the rate limit to build
/// as fast as it can.
#[test]
fn forced_failures_hold_the_command_and_unreachable_bounds_are_softened() {
    let m = ModelParams::default();
    let base = MpcInput {
        x_p: 0.02,
        v_p: 0.02,
        p_l: 10.0 * BAR,
        disturbance: 0.0,
        acceleration: 0.0,
        reference_rate: 0.0,
        u_prev: 300.0,
        p_ref: 100.0 * BAR,
        in_band: false,
    };
    let mut one_iter =
        Mpc::new(MpcParams { max_iterations: 1, qp_solver: QpSolver::Clarabel, ..MpcParams::default() }, m.clone(), TS)
            .unwrap();
    let out = one_iter.solve(&base);
    assert_eq!(out.status, SolverStatus::Fallback);
    assert_eq!(out.u, 300.0);

    let mut mpc = Mpc::new(MpcParams::default(), m, TS).unwrap();
    let out = mpc.solve(&MpcInput { p_l: 50.0 * BAR, u_prev: 900.0, in_band: true, ..base });
    assert_eq!(out.status, SolverStatus::Solved, "{:?}", mpc.qp_status());
    assert!((out.u - 800.0).abs() < 1e-6, "u {}", out.u);
    assert!(mpc.slacks().1 > 10.0, "hard slack {:?}", mpc.slacks());

    let out = mpc.solve(&MpcInput { p_l: f64::NAN, ..base });
    assert_eq!(out.status, SolverStatus::Fallback);
    assert_eq!(out.u, 300.0);
    let out = mpc.solve(&MpcInput { u_prev: f64::NAN, p_ref: f64::INFINITY, ..base });
    assert!(out.u.is_finite() && (0.0..=1500.0).contains(&out.u));
}

/// The paper's absolute penalty S‖u‖² pulls the speed toward 0: at the holding state
/// (100 bar, 20 mm/s, holding speed 606.9 rpm) with a large S the Absolute command
/// is below the Deviation command, which stays at the holding speed (no offset).
#[test]
fn absolute_input_penalty_pulls_toward_zero() {
    let m = ModelParams::default();
    let hold = m.steady_speed(0.02, 100.0 * BAR);
    let input = MpcInput {
        x_p: 0.02,
        v_p: 0.02,
        p_l: 100.0 * BAR,
        disturbance: 0.0,
        acceleration: 0.0,
        reference_rate: 0.0,
        u_prev: hold,
        p_ref: 100.0 * BAR,
        in_band: true,
    };
    let make = |pen| {
        Mpc::new(
            MpcParams {
                weight_s: 1.0,
                input_penalty: pen,
                ..MpcParams::default()
            },
            m.clone(),
            TS,
        )
        .unwrap()
    };
    let dev = make(InputPenalty::Deviation).solve(&input);
    let abs = make(InputPenalty::Absolute).solve(&input);
    assert!((dev.u - hold).abs() < 1e-3, "deviation {}", dev.u);
    assert!(abs.u < hold - 1.0, "absolute {}", abs.u);
}

#[test]
fn mpc_validation_rejects_bad_parameters() {
    let m = ModelParams::default();
    let bad = [
        MpcParams {
            control_horizon: 0,
            ..MpcParams::default()
        },
        MpcParams {
            control_horizon: 31,
            ..MpcParams::default()
        },
        MpcParams {
            weight_q: -1.0,
            ..MpcParams::default()
        },
        MpcParams {
            weight_s: f64::NAN,
            ..MpcParams::default()
        },
        MpcParams {
            band_lower: 1.1,
            ..MpcParams::default()
        },
        MpcParams {
            speed_max: -1.0,
            ..MpcParams::default()
        },
        MpcParams {
            rate_limit: 0.0,
            ..MpcParams::default()
        },
    ];
    for p in bad {
        assert!(
            Mpc::new(p.clone(), m.clone(), TS).is_err(),
            "{p:?} accepted"
        );
    }
    let mpc = Mpc::new(MpcParams::default(), m, TS).unwrap();
    assert_eq!(mpc.constraint_count(), 4 * 5 + 4 * 30 + 2);
}

// ---------------------------------------------------------------------------------------
// PID
// ---------------------------------------------------------------------------------------

/// Anti-windup on an ideal integrating plant `ṗ = G (u_ss − u)`, G = 1.1691 bar/s per rpm,
/// with a slow slide (u_ss = 100 rpm), so the step 10 → 100 bar keeps the pump clamped at
/// 0 rpm for 90/(100·G) = 0.77 s. With conditional integration the integral does not grow
/// while clamped (it stays 0, asserted), and the overshoot after the clamp releases is
/// that of the linear loop started at e = u_ss/K_p = 2.5 bar with no integral: a few
/// tenths of a bar (asserted < 1 bar). Integrating through the clamp would have stored
/// ≈ ½·90 bar·0.77 s = 35 bar·s, i.e. K_i·35 = 14 000 rpm of windup.
#[test]
fn pid_anti_windup_prevents_overshoot_after_long_saturation() {
    let g = 1.1691;
    let u_ss = 100.0;
    let mut pid = Pid::new(PidParams::default(), TS);
    let limits = (0.0, 1500.0, 100.0);
    let (mut p, mut u) = (10.0, u_ss);
    let mut peak: f64 = 0.0;
    let mut max_integral_while_clamped: f64 = 0.0;
    for k in 0..5000 {
        let cmd = pid.update(100.0 * BAR, p * BAR, u_ss, u, limits);
        assert!((0.0..=1500.0).contains(&cmd) && (cmd - u).abs() <= 100.0 + 1e-9);
        if cmd == 0.0 {
            max_integral_while_clamped = max_integral_while_clamped.max(pid.integral().abs());
        }
        // One sample of delay: the plant runs on the previous command.
        p += TS * g * (u_ss - u);
        u = cmd;
        if k > 100 {
            peak = peak.max(p);
        }
    }
    eprintln!("PID overshoot after 0.77 s of saturation: {:.3} bar", peak - 100.0);
    assert!(
        max_integral_while_clamped < 1e-12,
        "integral grew to {max_integral_while_clamped}"
    );
    assert!(peak - 100.0 < 1.0, "overshoot {} bar", peak - 100.0);
    assert!((p - 100.0).abs() < 0.01, "final {p}");
}

/// The PID output honours the limits for 2000 seeded random inputs (references,
/// measurements, feedforwards, previous commands including NaN and outside the range).
#[test]
fn pid_output_stays_within_limits() {
    let mut pid = Pid::new(PidParams::default(), TS);
    let mut rng = Rng(5);
    let limits = (0.0, 1500.0, 100.0);
    let mut u_prev = 0.0;
    for k in 0..2000 {
        let p_ref = rng.range(0.0, 300.0) * BAR;
        let p = if k % 97 == 0 {
            f64::NAN
        } else {
            rng.range(0.0, 300.0) * BAR
        };
        let u_ss = rng.range(-500.0, 2000.0);
        let u = pid.update(p_ref, p, u_ss, u_prev, limits);
        let prev = u_prev.clamp(0.0, 1500.0);
        assert!(u.is_finite() && (0.0..=1500.0).contains(&u));
        assert!((u - prev).abs() <= 100.0 + 1e-9);
        u_prev = if k % 50 == 0 { 2000.0 } else { u };
    }
}

// ---------------------------------------------------------------------------------------
// Controller
// ---------------------------------------------------------------------------------------

fn meas(p_ref_bar: f64, p_bar: f64, x: f64) -> Measurements {
    Measurements {
        pressure_ref: p_ref_bar * BAR,
        pressure: p_bar * BAR,
        position: x,
        pump_speed: f64::NAN,
    }
}

/// Every strategy: commands finite, within [0, 1500] rpm and 100 rpm per sample, over
/// 1000 samples of seeded random (and occasionally NaN or absurd) measurements; a NaN
/// measurement repeats the previous command exactly.
#[test]
fn controller_outputs_are_always_safe() {
    for strategy in Strategy::ALL {
        let mut ctl = Controller::new(ControllerParams {
            strategy,
            ..ControllerParams::default()
        })
        .unwrap();
        ctl.reset(&meas(10.0, 10.0, 0.0), 650.0);
        let mut rng = Rng(3);
        let mut prev = 650.0;
        for k in 0..1000 {
            let m = if k % 101 == 50 {
                meas(f64::NAN, 10.0, 0.0)
            } else if k % 211 == 0 {
                meas(1e6, -1e6, 10.0)
            } else {
                meas(
                    rng.range(0.0, 250.0),
                    rng.range(0.0, 250.0),
                    rng.range(0.0, 0.2),
                )
            };
            let c = ctl.sample(&m);
            assert!(c.pump_speed.is_finite() && (0.0..=1500.0).contains(&c.pump_speed));
            assert!(
                (c.pump_speed - prev).abs() <= 100.0 + 1e-9,
                "{strategy:?} Δu"
            );
            if m.pressure_ref.is_nan() {
                assert_eq!(c.pump_speed, prev);
            }
            assert!(c.velocity_estimate.is_finite() && c.pressure_estimate.is_finite());
            prev = c.pump_speed;
        }
    }
}

/// The band flag: set once the pressure enters [97.5, 102.5] % of p_ref, kept while the
/// reference moves by less than 1 % (100 → 100.9 bar), cleared by a larger change
/// (→ 102 bar).
#[test]
fn band_flag_follows_the_reference() {
    let mut ctl = Controller::new(ControllerParams {
        strategy: Strategy::Mpc,
        ..ControllerParams::default()
    })
    .unwrap();
    ctl.reset(&meas(100.0, 50.0, 0.02), 600.0);
    ctl.sample(&meas(100.0, 50.0, 0.02));
    assert!(!ctl.in_band());
    ctl.sample(&meas(100.0, 99.0, 0.02));
    assert!(ctl.in_band());
    ctl.sample(&meas(100.9, 96.0, 0.02));
    assert!(ctl.in_band());
    ctl.sample(&meas(102.0, 96.0, 0.02));
    assert!(!ctl.in_band());
}

/// A sample allocates nothing after construction (counted per thread by the test's
/// global allocator, over 200 samples of a pressure build), for every strategy: the
/// prediction, the QP and the active-set solver work in buffers sized once. Every one
/// of these samples is solved by the active-set solver; Clarabel, which allocates in
/// `solve` (it resets its timer tree), is not called. With `qp_solver = clarabel` an
/// MPC sample allocates exactly that once.
#[test]
fn controller_sample_does_not_allocate() {
    for qp_solver in [QpSolver::ActiveSet, QpSolver::Clarabel] {
        for strategy in Strategy::ALL {
            let mut params = ControllerParams { strategy, ..ControllerParams::default() };
            params.mpc.qp_solver = qp_solver;
            let mut ctl = Controller::new(params).unwrap();
            ctl.reset(&meas(10.0, 10.0, 0.0), 650.0);
            ctl.sample(&meas(100.0, 10.0, 0.0));
            let before = allocations();
            for k in 0..200 {
                let kf = f64::from(k);
                let c = ctl.sample(&meas(100.0, 10.0 + 0.5 * kf, 2e-5 * kf));
                let expected = if strategy == Strategy::Pid { None } else { Some(qp_solver) };
                assert_eq!(c.solved_by, expected, "{strategy:?} sample {k}");
            }
            let n = allocations() - before;
            let allowed = if strategy == Strategy::Pid || qp_solver == QpSolver::ActiveSet { 0 } else { 200 };
            assert!(n <= allowed, "{strategy:?} with {qp_solver:?}: {n} allocations in 200 samples");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Closed loop on a reduced plant
// ---------------------------------------------------------------------------------------

/// Reduced plant: the piston moves with the slide (x = x0 + v t), the pressure obeys the
/// model's equation with the true pump speed, `ṗ = β/V_1 (A_p v − D_p n/60 − C_t p)`, the
/// pump speed follows the command through a first-order lag of τ = 2 ms (the drive's
/// speed loop, ω_n = 2π·120 rad/s, ζ = 0.7, has an equivalent lag 2ζ/ω_n = 1.9 ms), no
/// ripple, sensors with σ_p = 0.3 bar and σ_x = 5 µm. RK4 with 20 µs steps.
struct ReducedPlant {
    m: ModelParams,
    v: f64,
    x: f64,
    p: f64,
    n: f64,
}

impl ReducedPlant {
    const TAU: f64 = 0.002;

    fn step(&mut self, cmd: f64, dt: f64) {
        let steps = 50;
        let h = dt / f64::from(steps);
        let f = |x: f64, p: f64, n: f64| {
            let c = self.m.coefficients(x);
            (
                c.velocity_gain * self.v - c.speed_gain * n - c.leak_pole * p,
                (cmd - n) / Self::TAU,
            )
        };
        for _ in 0..steps {
            let (x, p, n) = (self.x, self.p, self.n);
            let (k1p, k1n) = f(x, p, n);
            let (k2p, k2n) = f(x + 0.5 * h * self.v, p + 0.5 * h * k1p, n + 0.5 * h * k1n);
            let (k3p, k3n) = f(x + 0.5 * h * self.v, p + 0.5 * h * k2p, n + 0.5 * h * k2n);
            let (k4p, k4n) = f(x + h * self.v, p + h * k3p, n + h * k3n);
            self.p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
            self.n += h / 6.0 * (k1n + 2.0 * k2n + 2.0 * k3n + k4n);
            self.x += h * self.v;
        }
    }
}

/// E1 on the reduced plant: 20 mm/s, 10 bar, step to 100 bar at 1 s, 3 s. Returns
/// (overshoot %, build time to 97.5 bar in s, mean |error| over the last 0.5 s in bar).
fn reduced_e1(strategy: Strategy, seed: u64) -> (f64, f64, f64) {
    let m = ModelParams::default();
    let v = 0.02;
    let u0 = m.steady_speed(v, 10.0 * BAR);
    let mut plant = ReducedPlant {
        m: m.clone(),
        v,
        x: 0.0,
        p: 10.0 * BAR,
        n: u0,
    };
    let mut ctl = Controller::new(ControllerParams {
        strategy,
        ..ControllerParams::default()
    })
    .unwrap();
    let mut rng = Rng(seed);
    ctl.reset(&meas(10.0, 10.0, 0.0), u0);
    let mut u_applied = u0;
    let (mut peak, mut build, mut err, mut count) = (0.0f64, f64::NAN, 0.0, 0);
    for k in 0..3000 {
        let t = f64::from(k) * TS;
        let r = if k >= 1000 { 100.0 } else { 10.0 };
        let c = ctl.sample(&Measurements {
            pressure_ref: r * BAR,
            pressure: plant.p + 0.3 * BAR * rng.normal(),
            position: plant.x + 5e-6 * rng.normal(),
            pump_speed: f64::NAN,
        });
        plant.step(u_applied, TS);
        u_applied = c.pump_speed;
        let p = plant.p / BAR;
        let t1 = t + TS;
        if k >= 1000 {
            peak = peak.max(p);
            if build.is_nan() && p >= 97.5 {
                build = t1 - 1.0;
            }
            if t1 > 2.5 {
                err += (p - 100.0).abs();
                count += 1;
            }
        }
    }
    (peak - 100.0, build, err / f64::from(count))
}

/// E1 on the reduced plant with the default weights. Hand floor: with the pump stopped
/// the pressure rises at β A_p v / V_1 = 765 bar/s at x_p = 20 mm, so 87.5 bar take
/// 0.114 s, plus ≈ 6.5 ms to bring the pump from 650 rpm to 0 at 100 rpm per sample and
/// the 1 ms delay. eso_mpc must build in < 0.35 s with < 7.5 % overshoot; all three
/// strategies are printed (measured: see the report).
#[test]
fn closed_loop_e1_on_the_reduced_plant() {
    for strategy in [Strategy::Pid, Strategy::Mpc, Strategy::EsoMpc] {
        let (os, bt, ss) = reduced_e1(strategy, 1);
        eprintln!(
            "reduced E1 {:8}: overshoot {os:5.2} %  build {bt:.3} s  steady mean {ss:.3} bar",
            strategy.name()
        );
        assert!(bt.is_finite() && bt > 0.11, "{strategy:?} build {bt}");
        if strategy == Strategy::EsoMpc {
            assert!(bt < 0.35, "build time {bt} s");
            assert!(os < 7.5, "overshoot {os} %");
        }
    }
}

/// Timing of one eso_mpc sample (release build: `cargo test --release -- --ignored
/// timing --nocapture`), over the 400 samples of an E1 build and hold on the reduced
/// plant; prints mean and max time and the Clarabel iteration counts. Not an assertion.
#[test]
#[ignore]
fn timing_of_one_eso_mpc_sample() {
    use std::time::Instant;
    let m = ModelParams::default();
    let v = 0.02;
    let u0 = m.steady_speed(v, 10.0 * BAR);
    let mut plant = ReducedPlant {
        m: m.clone(),
        v,
        x: 0.0,
        p: 10.0 * BAR,
        n: u0,
    };
    let mut ctl = Controller::new(ControllerParams::default()).unwrap();
    ctl.reset(&meas(10.0, 10.0, 0.0), u0);
    let mut rng = Rng(1);
    let mut u_applied = u0;
    let (mut total, mut worst) = (0.0f64, 0.0f64);
    let (mut iters, mut max_iters) = (0u64, 0u32);
    let n = 2000;
    for k in 0..n {
        let r = if k >= 200 { 100.0 } else { 10.0 };
        let mm = Measurements {
            pressure_ref: r * BAR,
            pressure: plant.p + 0.3 * BAR * rng.normal(),
            position: plant.x + 5e-6 * rng.normal(),
            pump_speed: f64::NAN,
        };
        let start = Instant::now();
        let c = ctl.sample(&mm);
        let dt = start.elapsed().as_secs_f64();
        total += dt;
        worst = worst.max(dt);
        iters += u64::from(c.iterations);
        max_iters = max_iters.max(c.iterations);
        plant.step(u_applied, TS);
        u_applied = c.pump_speed;
    }
    eprintln!(
        "eso_mpc sample: mean {:.1} µs, max {:.1} µs; Clarabel iterations mean {:.1}, max {}",
        total / f64::from(n) * 1e6,
        worst * 1e6,
        iters as f64 / f64::from(n),
        max_iters
    );
}

/// The rate limit comes first: a command in force below the speed range (a stroke's draw
/// beginning with the position loop's command under the draw's lowest speed) is raised
/// by the rate limit per sample, never in one jump; inside the range the window is the
/// range cut to ± the rate limit.
#[test]
fn the_command_window_keeps_the_rate_limit_when_the_command_is_outside_the_range() {
    use fmu_controller::control::controller::rate_window;
    assert_eq!(rate_window(-190.0, 1500.0, -346.0, 100.0), (-246.0, -246.0));
    assert_eq!(rate_window(-190.0, 1500.0, 1700.0, 100.0), (1600.0, 1600.0));
    assert_eq!(rate_window(-190.0, 1500.0, 1000.0, 100.0), (900.0, 1100.0));
    assert_eq!(rate_window(-190.0, 1500.0, -150.0, 100.0), (-190.0, -50.0));
}

/// A measured slide drives the next sample only: its velocity is the strategy's (the
/// command reports it as the velocity estimate) for `ga_eso_mpc`, `mpc` and `pid`, and
/// the sample after it is back on the controller's own estimate.
#[test]
fn a_measured_slide_drives_one_sample() {
    for strategy in [Strategy::GaEsoMpc, Strategy::Mpc, Strategy::Pid] {
        let mut ctl = Controller::new(ControllerParams { strategy, ..ControllerParams::default() }).unwrap();
        let m = meas(100.0, 100.0, 0.05);
        ctl.sample(&m);
        ctl.drive_with_slide(0.03, -2.0);
        assert_eq!(ctl.sample(&m).velocity_estimate, 0.03, "{strategy:?}");
        let own = ctl.sample(&m).velocity_estimate;
        assert!(own.abs() < 0.01, "{strategy:?}: {own}");
        // Non-finite values are no slide.
        ctl.drive_with_slide(f64::NAN, 0.0);
        assert!(ctl.sample(&m).velocity_estimate.abs() < 0.01, "{strategy:?}");
    }
}
