//! The press situations of SPEC §4's scenario suite as closed loops of the controller
//! and the real plant physics, with the co-simulation timing of `plant_loop.rs` and the
//! reference previewed over the horizon as the FMU does for its built-in profiles.
//! Faster to iterate on than the packaged suite, and it checks the algorithms without
//! the FMI layer; the suite in tools/experiments runs the same situations on the FMUs.

use fmu_controller::control::{Controller, ControllerParams, Measurements, PA_PER_BAR};

use crate::plant_loop::physics::{self, PlantParams, SlideProfile, gaussian_noise, rad_per_s_to_rpm, rpm_to_rad_per_s};

/// One situation: slide motion, reference, plant variation and how the controller starts.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    pub name: &'static str,
    /// Slide velocity at time t, m/s (downward positive).
    pub slide: fn(f64) -> f64,
    /// Reference at time t, bar.
    pub reference: fn(f64) -> f64,
    /// Time of the first reference change, s (the metrics start there).
    pub step_time: f64,
    /// End of the run, s.
    pub end: f64,
    /// Changes the plant's parameters (model mismatch); the controller's stay nominal.
    pub plant: fn(&mut PlantParams),
    /// `Some(u)`: the pump speed is not measured and the controller starts from `u` rpm;
    /// `None`: it reads the measured pump speed (bumpless start).
    pub initial_command: Option<f64>,
}

fn nominal(_: &mut PlantParams) {}
fn e1_slide(_: f64) -> f64 {
    0.02
}
fn e1_reference(t: f64) -> f64 {
    if t >= 1.0 - 1e-9 { 100.0 } else { 10.0 }
}

/// A slider-crank press (r = 0.15 m, λ = 0.25, 3 strokes/min) from 130° on: ≈ 30 mm/s
/// at contact, slowing to 0 at bottom dead centre 2.78 s later.
pub fn crank_velocity(t: f64) -> f64 {
    let (r, lambda, omega) = (0.15, 0.25, 3.0 * std::f64::consts::TAU / 60.0);
    let phi = 130f64.to_radians() + omega * t;
    let s = phi.sin();
    r * omega * (s + 0.5 * lambda * (2.0 * phi).sin() / (1.0 - lambda * lambda * s * s).sqrt())
}

/// The scenario suite (SPEC §4).
pub const SUITE: &[Scenario] = &[
    Scenario { name: "E1", slide: e1_slide, reference: e1_reference, step_time: 1.0, end: 3.0, plant: nominal, initial_command: None },
    Scenario {
        name: "E2",
        slide: |t| 0.03 * (std::f64::consts::TAU * 0.2 * t).sin(),
        reference: |t| if t >= 1.0 - 1e-9 { 200.0 } else { 10.0 },
        step_time: 1.0,
        end: 2.5,
        plant: nominal,
        initial_command: None,
    },
    Scenario { name: "cold_start", slide: e1_slide, reference: e1_reference, step_time: 1.0, end: 3.0, plant: nominal, initial_command: Some(0.0) },
    Scenario {
        name: "E1_50bar",
        slide: e1_slide,
        reference: |t| if t >= 1.0 - 1e-9 { 50.0 } else { 10.0 },
        step_time: 1.0,
        end: 3.0,
        plant: nominal,
        initial_command: None,
    },
    Scenario {
        name: "E1_200bar",
        slide: e1_slide,
        reference: |t| if t >= 1.0 - 1e-9 { 200.0 } else { 10.0 },
        step_time: 1.0,
        end: 3.0,
        plant: nominal,
        initial_command: None,
    },
    Scenario { name: "crank", slide: crank_velocity, reference: |t| if t >= 0.5 - 1e-9 { 100.0 } else { 10.0 }, step_time: 0.5, end: 2.7, plant: nominal, initial_command: None },
    Scenario {
        name: "servo",
        // 20 mm/s, then to 35 mm/s over 50 ms at 1.05 s, inside the build.
        slide: |t| {
            let x = ((t - 1.05) / 0.05).clamp(0.0, 1.0);
            0.02 + 0.015 * 0.5 * (1.0 - (std::f64::consts::PI * x).cos())
        },
        reference: e1_reference,
        step_time: 1.0,
        end: 3.0,
        plant: nominal,
        initial_command: None,
    },
    Scenario {
        name: "ramp",
        slide: e1_slide,
        reference: |t| 10.0 + 140.0 * ((t - 1.0) / 0.5).clamp(0.0, 1.0),
        step_time: 1.0,
        end: 3.0,
        plant: nominal,
        initial_command: None,
    },
    Scenario {
        name: "levels",
        slide: e1_slide,
        reference: |t| {
            let ramp = |since: f64| (since / 0.05).clamp(0.0, 1.0);
            let r = 10.0 + 50.0 * ramp(t - 1.0);
            let r = r + (120.0 - 60.0) * ramp(t - 1.6);
            r + (80.0 - 120.0) * ramp(t - 2.2)
        },
        step_time: 1.0,
        end: 3.0,
        plant: nominal,
        initial_command: None,
    },
    Scenario {
        name: "mismatch",
        slide: e1_slide,
        reference: e1_reference,
        step_time: 1.0,
        end: 3.0,
        plant: |p| {
            p.bulk_modulus *= 0.7;
            p.leakage_coefficient *= 3.0;
            p.moving_mass *= 1.3;
            p.coulomb_friction *= 1.5;
            p.static_friction *= 1.5;
        },
        initial_command: None,
    },
];

/// One sample of a scenario run, on the true plant.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    pub time: f64,
    pub pressure: f64,
    pub reference: f64,
    pub command: f64,
    pub fallback: bool,
    /// Slide–cushion contact force, N.
    pub contact: f64,
    /// The controller's velocity (m/s) and disturbance (bar/s) estimates, and the true
    /// piston velocity (m/s).
    pub velocity_estimate: f64,
    pub disturbance_estimate: f64,
    pub velocity: f64,
}

/// Run `scenario` with `params` and noise seed `seed`.
pub fn run(params: &ControllerParams, scenario: &Scenario, seed: u64) -> Vec<Point> {
    let mut pp = PlantParams::default();
    (scenario.plant)(&mut pp);
    let ts = params.sample_time;
    let mut s = physics::equilibrium(&pp, (scenario.slide)(0.0), (scenario.reference)(0.0) * PA_PER_BAR, 0.0);
    let mut ctl = Controller::new(params.clone()).expect("valid parameters");
    let sense = |s: &physics::PlantState, k: u64| {
        let p = s.high_pressure - pp.charge_pressure;
        let noise = if std::env::var("NOISE").is_ok_and(|v| v == "0") { 0.0 } else { 1.0 };
        (p + noise * 0.3 * PA_PER_BAR * gaussian_noise(seed, 0, k), s.piston_position + noise * 5e-6 * gaussian_noise(seed, 1, k))
    };
    let measured_speed = |s: &physics::PlantState| match scenario.initial_command {
        Some(_) => f64::NAN,
        None => rad_per_s_to_rpm(s.shaft_speed),
    };
    let (p0, x0) = sense(&s, 0);
    let m0 = Measurements { pressure_ref: (scenario.reference)(0.0) * PA_PER_BAR, pressure: p0, position: x0, pump_speed: measured_speed(&s) };
    ctl.reset(&m0, scenario.initial_command.unwrap_or(0.0));
    let mut u_applied = ctl.last_command().pump_speed;
    let hp = params.mpc.prediction_horizon;
    let mut preview = vec![0.0; hp];
    let steps = (scenario.end / ts).round() as u64;
    let mut out = Vec::with_capacity(steps as usize);
    for k in 0..steps {
        let t = k as f64 * ts;
        let (pressure, position) = sense(&s, k);
        let m = Measurements { pressure_ref: (scenario.reference)(t) * PA_PER_BAR, pressure, position, pump_speed: measured_speed(&s) };
        for (i, r) in preview.iter_mut().enumerate() {
            *r = (scenario.reference)(t + (i + 2) as f64 * ts) * PA_PER_BAR;
        }
        let command = ctl.sample_previewed(&m, &preview);
        let v = (scenario.slide)(t + 0.5 * ts);
        physics::integrate_profile(&pp, &mut s, rpm_to_rad_per_s(u_applied), &SlideProfile::External, v, t, ts, physics::DEFAULT_SOLVER_STEP);
        u_applied = command.pump_speed;
        out.push(Point {
            time: t + ts,
            pressure: (s.high_pressure - pp.charge_pressure) / PA_PER_BAR,
            reference: (scenario.reference)(t + ts),
            command: command.pump_speed,
            fallback: command.status == fmu_controller::control::SolverStatus::Fallback,
            contact: pp.contact_stiffness * (s.slide_position - s.piston_position).max(0.0),
            velocity_estimate: command.velocity_estimate,
            disturbance_estimate: command.disturbance_estimate / PA_PER_BAR,
            velocity: s.piston_velocity,
        });
    }
    out
}

/// What the suite judges a run by (the definitions of tools/experiments' suite metrics).
#[derive(Clone, Copy, Debug, Default)]
pub struct Judged {
    /// Largest excess of p over the reference after the first change, % of the reference.
    pub overshoot: f64,
    /// From the first change until p first reaches 97.5 % of the first target level, s.
    pub build_time: f64,
    /// ∫|r − p| dt from the first change to the end, bar·s.
    pub iae: f64,
    /// Σ|Δu| after the first change, krpm.
    pub total_variation: f64,
    pub fallbacks: usize,
    /// Smallest contact force over the run, N.
    pub min_contact: f64,
    /// Largest |p − 10 bar| from 0.3 s until the first change, bar (the cold start).
    pub start_error: f64,
}

/// The metrics of a run.
pub fn judge(points: &[Point], scenario: &Scenario) -> Judged {
    let first = points.partition_point(|p| p.time < scenario.step_time + 1e-9);
    let target = points[first..].iter().map(|p| p.reference).find(|r| (r - points[0].reference).abs() > 1e-9).unwrap_or(points[0].reference);
    let target = (scenario.reference)(scenario.step_time + 0.05).max(target.min((scenario.reference)(scenario.step_time + 0.05)));
    let after = &points[first..];
    // Per level: the reference's segments between changes, each judged against the
    // level it moves to, in the direction it moves (a fall is judged by the undershoot).
    let mut overshoot = f64::NEG_INFINITY;
    let mut start = 0;
    let mut previous_level = points[..first.max(1)].last().map_or(after[0].reference, |p| p.reference);
    while start < after.len() {
        // A segment runs until the reference starts to move again after having settled.
        let mut end = start;
        while end + 1 < after.len() && (after[end + 1].reference - after[end].reference).abs() > 1e-9 {
            end += 1;
        }
        while end + 1 < after.len() && (after[end + 1].reference - after[end].reference).abs() <= 1e-9 {
            end += 1;
        }
        let level = after[end].reference;
        let up = level >= previous_level;
        // The last 30 ms before the next change are the next level's: the controller's
        // horizon sees that change coming and may move toward it.
        let seen_until = if end + 1 < after.len() { after[end].time - 0.03 } else { f64::INFINITY };
        for p in after[start..=end].iter().filter(|p| p.time <= seen_until) {
            let excess = if up { p.pressure - level } else { level - p.pressure };
            overshoot = overshoot.max(excess / level * 100.0);
        }
        previous_level = level;
        start = end + 1;
    }
    let build_time = after.iter().find(|p| p.pressure >= 0.975 * target).map_or(f64::NAN, |p| p.time - scenario.step_time);
    let iae = after.iter().map(|p| (p.reference - p.pressure).abs() * 1e-3).sum();
    let total_variation = after.windows(2).map(|w| (w[1].command - w[0].command).abs()).sum::<f64>() / 1e3;
    let before = points.partition_point(|p| p.time < scenario.step_time - 1e-9);
    let start_error =
        points[..before].iter().filter(|p| p.time >= 0.3).map(|p| (p.pressure - p.reference).abs()).fold(0.0, f64::max);
    Judged {
        overshoot,
        build_time,
        iae,
        total_variation,
        fallbacks: points.iter().filter(|p| p.fallback).count(),
        min_contact: points.iter().map(|p| p.contact).fold(f64::INFINITY, f64::min),
        start_error,
    }
}
