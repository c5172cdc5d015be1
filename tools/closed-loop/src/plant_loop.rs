//! A closed loop of the controller and the real plant physics (`fmu-plant`'s `physics`
//! module), without the FMI layer, with the co-simulation timing: at each sample the
//! controller reads the sensors at `t_k`; its command drives the plant from `t_{k+1}`
//! (one sample of computation delay). Shared by the closed-loop tests and the benches.

use fmu_controller::control::{Command, Controller, ControllerParams, Measurements, PA_PER_BAR};

/// The plant FMU's own equations.
pub use fmu_plant::physics;

use physics::{PlantParams, SlideProfile, gaussian_noise, rad_per_s_to_rpm, rpm_to_rad_per_s};

/// One experiment of SPEC §4.
#[derive(Clone, Copy, Debug)]
pub struct Experiment {
    pub slide: SlideProfile,
    /// Reference before and after the step, bar.
    pub ref_initial: f64,
    pub ref_final: f64,
    /// Step time and end of run, s.
    pub step_time: f64,
    pub end: f64,
}

/// E1: constant 20 mm/s, 10 → 100 bar at 1 s, 0–3 s.
pub const E1: Experiment =
    Experiment { slide: SlideProfile::Constant { speed: 0.02 }, ref_initial: 10.0, ref_final: 100.0, step_time: 1.0, end: 3.0 };

/// E2: 30 mm/s · sin(2π·0.2·t), 10 → 200 bar at 1 s, 0–2.5 s.
pub const E2: Experiment = Experiment {
    slide: SlideProfile::Sine { amplitude: 0.03, frequency: 0.2 },
    ref_initial: 10.0,
    ref_final: 200.0,
    step_time: 1.0,
    end: 2.5,
};

/// What one sample saw and did.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Time after the sample's plant step, s.
    pub time: f64,
    /// What the controller was given.
    pub measurements: Measurements,
    pub command: Command,
    /// True pressure (bar) and position (m) at `time`.
    pub pressure: f64,
    pub position: f64,
}

/// Run `exp` with `params` and noise seed `seed` (`None`: noise off).
pub fn run(params: &ControllerParams, exp: &Experiment, seed: Option<u64>) -> Vec<Sample> {
    run_observed(params, exp, seed, |_, _| {})
}

/// [`run`], calling `observe` with the controller and the sample after every sample.
pub fn run_observed(
    params: &ControllerParams,
    exp: &Experiment,
    seed: Option<u64>,
    mut observe: impl FnMut(&Controller, &Sample),
) -> Vec<Sample> {
    let pp = PlantParams::default();
    let ts = params.sample_time;
    let mut s = physics::equilibrium(&pp, exp.slide.velocity(0.0, 0.0), exp.ref_initial * PA_PER_BAR, 0.0);
    let mut ctl = Controller::new(params.clone()).expect("valid parameters");
    let sense = |s: &physics::PlantState, k: u64| {
        let (p, x) = (s.high_pressure - pp.charge_pressure, s.piston_position);
        match seed {
            Some(seed) => {
                (p + 0.3 * PA_PER_BAR * gaussian_noise(seed, 0, k), x + 5e-6 * gaussian_noise(seed, 1, k))
            }
            None => (p, x),
        }
    };
    let (p0, x0) = sense(&s, 0);
    let u0 = rad_per_s_to_rpm(s.shaft_speed);
    ctl.reset(&Measurements { pressure_ref: exp.ref_initial * PA_PER_BAR, pressure: p0, position: x0, pump_speed: u0 }, u0);
    let mut u_applied = u0;
    let steps = (exp.end / ts).round() as u64;
    let mut samples = Vec::with_capacity(steps as usize);
    for k in 0..steps {
        let t = k as f64 * ts;
        let p_ref = if t >= exp.step_time - 1e-9 { exp.ref_final } else { exp.ref_initial };
        let (pressure, position) = sense(&s, k);
        let measurements = Measurements { pressure_ref: p_ref * PA_PER_BAR, pressure, position, pump_speed: rad_per_s_to_rpm(s.shaft_speed) };
        let command = ctl.sample(&measurements);
        physics::integrate_profile(&pp, &mut s, rpm_to_rad_per_s(u_applied), &exp.slide, 0.0, t, ts, physics::DEFAULT_SOLVER_STEP);
        u_applied = command.pump_speed;
        let sample = Sample {
            time: t + ts,
            measurements,
            command,
            pressure: (s.high_pressure - pp.charge_pressure) / PA_PER_BAR,
            position: s.piston_position,
        };
        observe(&ctl, &sample);
        samples.push(sample);
    }
    samples
}
