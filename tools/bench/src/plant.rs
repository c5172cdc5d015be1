//! (b) The plant FMU alone: simulated seconds per wall second at a 1 ms communication
//! step with the pump flow ripple on.
//!
//! It runs through its packaged `.so` (fmi2DoStep and fmi2GetReal of the two sensor
//! outputs each step, as a master makes them): the plant crate cannot be linked into a
//! binary that also links the controller, and this is the path every importer takes.
//! Plant defaults otherwise (constant 20 mm/s slide, start in equilibrium at 10 bar),
//! with the command held at E1's 649.714 rpm. Each repetition is a fresh instance;
//! only the stepping loop is timed.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use cosim::Fmu;

use crate::stats::{Repeat, median};

/// Simulated time per repetition, s (E1's length), and the communication step, s.
pub const STOP: f64 = 3.0;
pub const STEP: f64 = 1e-3;

#[derive(Clone, Debug)]
pub struct Row {
    pub repetitions: usize,
    /// Median wall time of one run of `STOP` simulated seconds, s.
    pub wall_s: f64,
}

impl Row {
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        STOP / self.wall_s
    }
}

fn one_run(fmu: &Fmu) -> Result<f64> {
    let mut p = fmu.instantiate("plant")?;
    p.set_boolean_by_name("ripple", true)?;
    p.set_real_by_name("pump_speed_cmd", 649.714)?;
    p.setup_experiment(None, 0.0, Some(STOP))?;
    p.enter_initialization_mode()?;
    p.exit_initialization_mode()?;
    let vr = |name: &str| fmu.model().require_variable(name).map(|v| v.value_reference);
    let outputs = [vr("pressure_sensor")?, vr("position_sensor")?];
    let mut y = [0.0; 2];
    let steps = (STOP / STEP).round() as u64;
    let start = Instant::now();
    for k in 0..steps {
        p.do_step(k as f64 * STEP, STEP)?;
        p.get_real(&outputs, &mut y)?;
    }
    let wall = start.elapsed().as_secs_f64();
    if !y.iter().all(|v| v.is_finite()) {
        bail!("the plant's outputs are not finite after {STOP} s: {y:?}");
    }
    p.terminate()?;
    Ok(wall)
}

pub fn measure(fmu_dir: &Path, repeat: Repeat) -> Result<Row> {
    let fmu = Fmu::load(fmu_dir.join("DieCushionPlant.fmu"))?;
    one_run(&fmu)?; // warm-up
    let mut walls = Vec::new();
    let start = Instant::now();
    while repeat.again(walls.len(), start.elapsed()) {
        walls.push(one_run(&fmu)?);
    }
    Ok(Row { repetitions: walls.len(), wall_s: median(&walls) })
}
