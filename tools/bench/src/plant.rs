//! (b) The plant FMU alone: simulated seconds per wall second at a 1 ms communication
//! step with the pump flow ripple on, in three cases measured side by side.
//!
//! It runs through its packaged `.so` (fmi2DoStep and fmi2GetReal of outputs each step,
//! as a master makes them): this is the path every importer takes. Each repetition is a
//! fresh instance of every case in turn (rotated); only the stepping loop is timed.
//!
//! * **E1** (the figure the earlier reports give): plant defaults (constant 20 mm/s slide,
//!   start in equilibrium at 10 bar) with the command held at E1's 649.714 rpm; it reads
//!   the two sensor outputs each step.
//! * **Crank stroke**: the slider-crank at its defaults (3 strokes per minute, r = 0.15 m,
//!   from 130°), the slide 20 mm above a cushion at rest at 20 mm, from the start down to
//!   bottom dead centre and back up to top dead centre (12.8 s, just past it): contact made at
//!   ≈ 30 mm/s, the draw, contact lost on the way up.
//! * **Servo stroke**: `slide_profile = servo_stroke` at its defaults (one 5 s period from
//!   the top, contact at the 30 mm/s draw speed), the cushion at rest at 10 mm.
//!
//! In both strokes the pump is driven by a simple command from the true pressure, a
//! pressure limiter: `max(0, 40 rpm/bar · (p − 100 bar))`, so the pump stands until the
//! slide has built 100 bar and then lets oil out to hold about that; the slide lets go
//! after BDC. Each stroke run is checked to make and lose contact, so a change that
//! left the cushion untouched would not pass for a fast plant. Not the measured
//! pressure: its 0.3 bar of noise times 40 rpm/bar kicks the current loop into its
//! voltage limit at every step near the set point, and the steps redone across those
//! limits (34 and 95 per simulated second in the two strokes, 8 and 24 % more
//! evaluations) would measure the command law's noise rather than the plant. The two
//! sensor outputs are still read each step, as in E1.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use cosim::Fmu;

use crate::stats::{Repeat, median};

/// Communication step, s.
pub const STEP: f64 = 1e-3;

/// The target: simulated seconds per wall second through a stroke.
pub const TARGET: f64 = 500.0;

/// Set point (bar) and gain (rpm/bar) of the strokes' pressure-limiting pump command.
const LIMIT_BAR: f64 = 100.0;
const LIMIT_GAIN: f64 = 40.0;

/// One of the plant's cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    E1,
    Crank,
    Servo,
}

impl Case {
    pub const ALL: [Case; 3] = [Case::E1, Case::Crank, Case::Servo];

    /// The row's label in the report.
    pub fn label(self) -> &'static str {
        match self {
            Case::E1 => "E1: constant 20 mm/s, 649.714 rpm held",
            Case::Crank => "crank stroke: 20 mm gap, 130° → BDC → TDC",
            Case::Servo => "servo stroke: one 5 s period from the top",
        }
    }

    /// Simulated time of one run, s.
    pub fn stop(self) -> f64 {
        match self {
            Case::E1 => 3.0,
            // From 130° to top dead centre (360°) at 3 strokes per minute (18°/s) is
            // 12.78 s; a whole number of steps just past it.
            Case::Crank => 12.8,
            Case::Servo => 5.0,
        }
    }

    /// Whether the run is a stroke, driven by the pressure limiter and checked for contact.
    fn is_stroke(self) -> bool {
        self != Case::E1
    }

    fn configure(self, p: &mut cosim::Instance) -> Result<()> {
        p.set_boolean_by_name("ripple", true)?;
        match self {
            Case::E1 => p.set_real_by_name("pump_speed_cmd", 649.714)?,
            Case::Crank => {
                p.set_integer_by_name("slide_profile", fmu_plant::codes::slide_profile::CRANK)?;
                p.set_real_by_name("initial_gap", 0.02)?;
                p.set_real_by_name("initial_position", 0.02)?;
                p.set_real_by_name("pump_speed_cmd", 0.0)?;
            }
            Case::Servo => {
                p.set_integer_by_name("slide_profile", fmu_plant::codes::slide_profile::SERVO_STROKE)?;
                p.set_real_by_name("initial_position", 0.01)?;
                p.set_real_by_name("pump_speed_cmd", 0.0)?;
            }
        }
        Ok(())
    }
}

/// The pump command of the strokes (module docs), rpm, from the measured pressure (bar).
pub fn pressure_limiter(pressure_bar: f64) -> f64 {
    (LIMIT_GAIN * (pressure_bar - LIMIT_BAR)).max(0.0)
}

#[derive(Clone, Debug)]
pub struct Row {
    pub case: Case,
    pub repetitions: usize,
    /// Median wall time of one run, s.
    pub wall_s: f64,
}

impl Row {
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        self.case.stop() / self.wall_s
    }
}

fn one_run(fmu: &Fmu, case: Case) -> Result<f64> {
    let stop = case.stop();
    let mut p = fmu.instantiate("plant")?;
    case.configure(&mut p)?;
    p.setup_experiment(None, 0.0, Some(stop))?;
    p.enter_initialization_mode()?;
    p.exit_initialization_mode()?;
    let vr = |name: &str| fmu.model().require_variable(name).map(|v| v.value_reference);
    let steps = (stop / STEP).round() as u64;
    let mut y = [0.0; 4];
    if case.is_stroke() {
        let outputs = [vr("pressure_sensor")?, vr("position_sensor")?, vr("contact_force")?, vr("pressure")?];
        let command = [vr("pump_speed_cmd")?];
        let (mut made, mut lost) = (false, false);
        let start = Instant::now();
        for k in 0..steps {
            p.do_step(k as f64 * STEP, STEP)?;
            p.get_real(&outputs, &mut y)?;
            p.set_real(&command, &[pressure_limiter(y[3])])?;
            made |= y[2] > 0.0;
            lost |= made && y[2] == 0.0;
        }
        let wall = start.elapsed().as_secs_f64();
        if !(made && lost) {
            bail!("{}: the slide {} contact", case.label(), if made { "never lost" } else { "never made" });
        }
        finish(p, &y, wall, case)
    } else {
        let outputs = [vr("pressure_sensor")?, vr("position_sensor")?];
        let start = Instant::now();
        for k in 0..steps {
            p.do_step(k as f64 * STEP, STEP)?;
            p.get_real(&outputs, &mut y[..2])?;
        }
        let wall = start.elapsed().as_secs_f64();
        finish(p, &y, wall, case)
    }
}

fn finish(mut p: cosim::Instance, y: &[f64], wall: f64, case: Case) -> Result<f64> {
    if !y.iter().all(|v| v.is_finite()) {
        bail!("{}: the plant's outputs are not finite after {} s: {y:?}", case.label(), case.stop());
    }
    p.terminate()?;
    Ok(wall)
}

/// Every case, side by side (module docs).
pub fn measure(fmu_dir: &Path, repeat: Repeat) -> Result<Vec<Row>> {
    let fmu = Fmu::load(fmu_dir.join("DieCushionPlant.fmu"))?;
    for case in Case::ALL {
        one_run(&fmu, case)?; // warm-up, and the check that each case runs
    }
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); Case::ALL.len()];
    repeat.rotate(Case::ALL.len(), |i| {
        walls[i].push(one_run(&fmu, Case::ALL[i])?);
        anyhow::Ok(())
    })?;
    Ok(Case::ALL
        .iter()
        .zip(walls)
        .map(|(&case, w)| Row { case, repetitions: w.len(), wall_s: median(&w) })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limiter_holds_the_pump_below_its_set_point_and_opens_above() {
        assert_eq!(pressure_limiter(10.0), 0.0);
        assert_eq!(pressure_limiter(100.0), 0.0);
        assert_eq!(pressure_limiter(125.0), 1000.0);
    }

    #[test]
    fn every_run_is_a_whole_number_of_steps_and_the_crank_reaches_top_dead_centre() {
        for case in Case::ALL {
            let steps = case.stop() / STEP;
            assert!((steps - steps.round()).abs() < 1e-9, "{case:?}");
        }
        let tdc = 230.0 / 18.0;
        assert!(Case::Crank.stop() >= tdc && Case::Crank.stop() < tdc + 0.1);
    }
}
