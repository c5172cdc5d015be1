//! Closed-loop runs of the controller against the real plant physics (`fmu-plant`'s
//! `physics` module, see below), with the plant integrated by its own RK4 and sensor
//! noise from its own generator.
//!
//! The loop reproduces the co-simulation timing: at each 1 ms sample the controller
//! reads the sensors at `t_k`; its command is applied to the plant from `t_{k+1}` (one
//! sample of computation delay), the plant running `[t_k, t_{k+1}]` on the previous one.

use fmu_controller::control::{
    Command, Controller, ControllerParams, Measurements, PA_PER_BAR, Strategy,
};
// The plant's physics, compiled into this test from its source. Linking the `fmu-plant`
// crate itself is impossible: both FMU crates export the same `fmi2*` C symbols. Its
// `physics` module is plain Rust with no FMI and no dependency, so it can be included
// by path; the test then runs exactly the equations the plant FMU runs.
#[allow(dead_code, unused_imports, clippy::all)]
#[path = "../../fmu-plant/src/physics/mod.rs"]
mod physics;

use physics::{PlantParams, SlideProfile, gaussian_noise, rad_per_s_to_rpm, rpm_to_rad_per_s};

/// Sensor noise channels, as in the plant FMU.
const PRESSURE_CHANNEL: u32 = 0;
const POSITION_CHANNEL: u32 = 1;

/// One experiment.
#[derive(Clone, Copy, Debug)]
pub struct Experiment {
    /// The press slide's motion.
    pub slide: SlideProfile,
    /// Reference before the step, bar.
    pub ref_initial: f64,
    /// Reference after the step, bar.
    pub ref_final: f64,
    /// Step time, s.
    pub step_time: f64,
    /// End of run, s.
    pub end: f64,
}

/// E1: constant 20 mm/s, 10 → 100 bar at 1 s, 0–3 s.
pub const E1: Experiment = Experiment {
    slide: SlideProfile::Constant { speed: 0.02 },
    ref_initial: 10.0,
    ref_final: 100.0,
    step_time: 1.0,
    end: 3.0,
};

/// E2: 30 mm/s · sin(2π·0.2·t), 10 → 200 bar at 1 s, 0–2.5 s.
pub const E2: Experiment = Experiment {
    slide: SlideProfile::Sine {
        amplitude: 0.03,
        frequency: 0.2,
    },
    ref_initial: 10.0,
    ref_final: 200.0,
    step_time: 1.0,
    end: 2.5,
};

/// SPEC §4 metrics of one run, on the true pressure.
#[derive(Clone, Copy, Debug, Default)]
pub struct Metrics {
    /// Overshoot after the step, %.
    pub overshoot: f64,
    /// Time from the step to 97.5 % of the reference, s (NaN if never).
    pub build_time: f64,
    /// Piston travel over the build, mm.
    pub build_stroke: f64,
    /// Time after the step after which the pressure stays within ±2.5 %, s.
    pub settling_time: f64,
    /// Mean |p − p_ref| over the last 0.5 s, bar.
    pub steady_mean: f64,
    /// Max |p − p_ref| over the last 0.5 s, bar.
    pub steady_max: f64,
    /// Number of fallback samples.
    pub fallbacks: usize,
    /// Largest solver iteration count.
    pub max_iterations: u32,
}

/// Runs `exp` with `params` and noise seed `seed` (`None`: noise off).
pub fn run(params: &ControllerParams, exp: &Experiment, seed: Option<u64>) -> Metrics {
    let pp = PlantParams::default();
    let ts = params.sample_time;
    let v0 = exp.slide.velocity(0.0, 0.0);
    let mut s = physics::equilibrium(&pp, v0, exp.ref_initial * PA_PER_BAR, 0.0);
    let mut ctl = Controller::new(params.clone()).expect("valid parameters");
    let sense = |s: &physics::PlantState, k: u64| {
        let p = s.high_pressure - pp.charge_pressure;
        let x = s.piston_position;
        match seed {
            Some(seed) => (
                p + 0.3 * PA_PER_BAR * gaussian_noise(seed, PRESSURE_CHANNEL, k),
                x + 5e-6 * gaussian_noise(seed, POSITION_CHANNEL, k),
            ),
            None => (p, x),
        }
    };
    let (p0, x0) = sense(&s, 0);
    let u0 = rad_per_s_to_rpm(s.shaft_speed);
    ctl.reset(
        &Measurements {
            pressure_ref: exp.ref_initial * PA_PER_BAR,
            pressure: p0,
            position: x0,
        },
        u0,
    );
    let steps = (exp.end / ts).round() as u64;
    let mut u_applied = u0;
    let mut m = Metrics {
        build_time: f64::NAN,
        ..Metrics::default()
    };
    let mut peak: f64 = 0.0;
    let mut x_step = f64::NAN;
    let mut last_outside = exp.step_time;
    let (mut sum, mut count, mut max_err) = (0.0, 0usize, 0.0f64);
    let r = exp.ref_final;
    for k in 0..steps {
        let t = k as f64 * ts;
        let p_ref = if t >= exp.step_time - 1e-9 {
            exp.ref_final
        } else {
            exp.ref_initial
        };
        let (p_meas, x_meas) = sense(&s, k);
        let cmd: Command = ctl.sample(&Measurements {
            pressure_ref: p_ref * PA_PER_BAR,
            pressure: p_meas,
            position: x_meas,
        });
        assert!(cmd.pump_speed.is_finite());
        if cmd.status == fmu_controller::control::SolverStatus::Fallback {
            m.fallbacks += 1;
        }
        m.max_iterations = m.max_iterations.max(cmd.iterations);
        if (t - exp.step_time).abs() < 0.5 * ts {
            x_step = s.piston_position;
        }
        physics::integrate_profile(
            &pp,
            &mut s,
            rpm_to_rad_per_s(u_applied),
            &exp.slide,
            0.0,
            t,
            ts,
            20e-6,
        );
        u_applied = cmd.pump_speed;
        let t1 = t + ts;
        let p = (s.high_pressure - pp.charge_pressure) / PA_PER_BAR;
        if t1 > exp.step_time + 1e-9 {
            peak = peak.max(p);
            if m.build_time.is_nan() && p >= 0.975 * r {
                m.build_time = t1 - exp.step_time;
                m.build_stroke = (s.piston_position - x_step) * 1e3;
            }
            if (p - r).abs() > 0.025 * r {
                last_outside = t1;
            }
            if t1 > exp.end - 0.5 {
                let e = (p - r).abs();
                sum += e;
                count += 1;
                max_err = max_err.max(e);
            }
        }
    }
    m.overshoot = (peak - r) / r * 100.0;
    m.settling_time = last_outside - exp.step_time;
    m.steady_mean = sum / count.max(1) as f64;
    m.steady_max = max_err;
    m
}

/// The default parameters with strategy `s`.
pub fn with_strategy(s: Strategy) -> ControllerParams {
    ControllerParams {
        strategy: s,
        ..ControllerParams::default()
    }
}

/// E1 on the real plant with sensor noise (seed 1): `eso_mpc` with the default weights
/// must build 10 → 100 bar in under 0.35 s (the pump-stopped floor is ≈ 0.17 s, SPEC §2)
/// with less than 7.5 % overshoot (the hard bound).
#[test]
fn eso_mpc_e1_on_the_real_plant() {
    let m = run(&with_strategy(Strategy::EsoMpc), &E1, Some(1));
    eprintln!("eso_mpc E1: {m:?}");
    assert!(m.build_time < 0.35, "build time {} s", m.build_time);
    assert!(m.overshoot < 7.5, "overshoot {} %", m.overshoot);
}

/// Prints the SPEC §4 metrics of every strategy on E1 and E2 (seeds 1, 2, 3, and no
/// noise). Run with `--ignored --nocapture` in release mode.
#[test]
#[ignore]
fn report_all_strategies() {
    for (name, exp) in [("E1", E1), ("E2", E2)] {
        for s in [Strategy::Pid, Strategy::Mpc, Strategy::EsoMpc] {
            for seed in [None, Some(1), Some(2), Some(3)] {
                let m = run(&with_strategy(s), &exp, seed);
                eprintln!(
                    "{name} {:8} seed {:?}: overshoot {:6.2} %  build {:.3} s  stroke {:5.2} mm  \
                     settle {:.3} s  steady mean {:.3} max {:.3} bar  fallbacks {}  max iter {}",
                    s.name(),
                    seed,
                    m.overshoot,
                    m.build_time,
                    m.build_stroke,
                    m.settling_time,
                    m.steady_mean,
                    m.steady_max,
                    m.fallbacks,
                    m.max_iterations
                );
            }
        }
    }
}
