//! (a′) One controller sample through whole strokes, in stroke mode (SPEC §6).
//!
//! The stroke sequencer lives in the controller's FMI model, not in `Controller`, so a
//! stroke's sample is the model's `fmi2DoStep` of one 1 ms sample period, on the export
//! layer's safe [`fmi2::Instance`] linked in process (no C boundary, no dlopen). Each
//! stroke is recorded once as a closed loop of both models (`closed_loop::stroke::run`:
//! ga_eso_mpc, the shipped defaults, `stroke_mode` = 1 with the slide position input),
//! then every repetition replays its recorded controller inputs into a fresh controller
//! instance: the inputs are set outside the timed part, the `do_step` call is timed and
//! its allocations counted, as for the E1 replay. The controller is deterministic (its
//! saved-state test holds it to bit identity), so a replay poses the run's problems again.
//!
//! * **crank**: the slider-crank at 3 strokes per minute from 120°, the slide 20 mm above
//!   the cushion at standby (10 mm); 9 s: standby, pre-acceleration, draw, lock, return
//!   and the next standby (the controller's own stroke test).
//! * **servo**: `slide_profile = servo_stroke` at its defaults (12 strokes per minute),
//!   the cushion at 10 mm; two strokes, 10 s.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{Result, anyhow};
use closed_loop::stroke::{CONTROLLER_INPUTS, STEP, Setup, Value, crank, new_controller, plant};
use fmi2::Model;
use fmu_controller::DieCushionController;

use crate::alloc::allocations;
use crate::stats::{Repeat, median, percentile};

/// The target for a sample through a stroke: median, µs (and no allocation).
pub const TARGET_US: f64 = 20.0;

/// One stroke's row: each statistic the median over the repetitions of its value within
/// one replay (the worst sample as in the E1 table).
#[derive(Clone, Debug)]
pub struct Row {
    pub stroke: &'static str,
    pub samples: usize,
    /// Samples in each phase 1–5 of the recorded run (standby … return).
    pub phases: [usize; 5],
    pub repetitions: usize,
    pub median_us: f64,
    /// Median over the draw's samples alone (phase 3, where the ESO-MPC runs).
    pub draw_median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub worst_sample_us: f64,
    pub allocations_mean: f64,
    pub allocations_max: f64,
}

struct Replay {
    times_us: Vec<f64>,
    median_us: f64,
    draw_median_us: f64,
    p99_us: f64,
    max_us: f64,
    allocations_mean: f64,
    allocations_max: f64,
}

fn controller() -> Vec<(&'static str, Value)> {
    vec![("stroke_mode", Value::Integer(1)), ("use_slide_position", Value::Boolean(true))]
}

/// The two strokes of the module docs.
fn setups() -> [(&'static str, Setup); 2] {
    let servo = vec![
        ("slide_profile", Value::Integer(fmu_plant::codes::slide_profile::SERVO_STROKE)),
        ("initial_position", Value::Real(0.01)),
        ("noise_seed", Value::Integer(1)),
    ];
    [
        ("crank, 20 mm gap, 9 s", Setup { plant: plant(&crank(120.0), 0.02, 0.01), controller: controller(), end: 9.0 }),
        ("servo_stroke, two strokes, 10 s", Setup { plant: servo, controller: controller(), end: 10.0 }),
    ]
}

/// The recorded run: (time, controller inputs, phase the sample ended in) per sample.
type Recording = Vec<(f64, Vec<f64>, i32)>;

/// Phase code of the draw.
const DRAW: i32 = 3;

fn replay(setup: &Setup, run: &Recording) -> Result<Replay> {
    let mut c = new_controller(&setup.controller);
    let vrs: Vec<u32> = CONTROLLER_INPUTS
        .iter()
        .map(|name| {
            DieCushionController::variables()
                .iter()
                .position(|v| v.name == *name)
                .map(|k| k as u32)
                .ok_or_else(|| anyhow!("the controller has no input {name}"))
        })
        .collect::<Result<_>>()?;
    let mut times = Vec::with_capacity(run.len());
    let mut allocs = Vec::with_capacity(run.len());
    for (t, inputs, _) in run {
        c.set_real(&vrs, inputs).map_err(|e| anyhow!("{}", e.message))?;
        let a = allocations();
        let start = Instant::now();
        let result = black_box(c.do_step(*t, STEP));
        let elapsed = start.elapsed();
        allocs.push((allocations() - a) as f64);
        result.map_err(|e| anyhow!("the controller at {t} s: {}", e.message))?;
        times.push(elapsed.as_secs_f64() * 1e6);
    }
    let draw: Vec<f64> = run.iter().zip(&times).filter(|((.., phase), _)| *phase == DRAW).map(|(_, &t)| t).collect();
    Ok(Replay {
        median_us: median(&times),
        draw_median_us: median(&draw),
        p99_us: percentile(&times, 99.0),
        max_us: percentile(&times, 100.0),
        times_us: times,
        allocations_mean: allocs.iter().sum::<f64>() / allocs.len() as f64,
        allocations_max: percentile(&allocs, 100.0),
    })
}

/// Both strokes, interleaved: each repetition replays each once.
pub fn measure(repeat: Repeat) -> Result<Vec<Row>> {
    let mut cases = Vec::new();
    for (name, setup) in setups() {
        let (samples, _) = closed_loop::stroke::run(&setup, &[]);
        let mut phases = [0; 5];
        for s in &samples {
            if (1..=5).contains(&s.phase) {
                phases[(s.phase - 1) as usize] += 1;
            }
        }
        let run: Recording = samples.iter().map(|s| (s.time, s.controller_inputs.clone(), s.phase)).collect();
        cases.push((name, setup, run, phases, Vec::new()));
    }
    for (_, setup, run, ..) in &cases {
        replay(setup, run)?; // warm-up
    }
    repeat.rotate(cases.len(), |i| {
        let (_, setup, run, _, replays) = &mut cases[i];
        replays.push(replay(setup, run)?);
        anyhow::Ok(())
    })?;
    Ok(cases
        .into_iter()
        .map(|(stroke, _, run, phases, replays)| {
            let stat = |f: fn(&Replay) -> f64| median(&replays.iter().map(f).collect::<Vec<_>>());
            let worst_sample_us = (0..run.len())
                .map(|k| replays.iter().map(|r| r.times_us[k]).fold(f64::INFINITY, f64::min))
                .fold(0.0, f64::max);
            Row {
                stroke,
                samples: run.len(),
                phases,
                repetitions: replays.len(),
                median_us: stat(|r| r.median_us),
                draw_median_us: stat(|r| r.draw_median_us),
                p99_us: stat(|r| r.p99_us),
                max_us: stat(|r| r.max_us),
                worst_sample_us,
                allocations_mean: stat(|r| r.allocations_mean),
                allocations_max: stat(|r| r.allocations_max),
            }
        })
        .collect())
}
