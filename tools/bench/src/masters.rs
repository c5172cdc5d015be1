//! (c) One closed-loop E1 run (3 s, 3000 steps of 1 ms) of the same two packaged FMUs
//! under our master, fmpy's (`fmpy.ssp.simulate_ssp`, its own SSP master) and
//! libcosim's (libcosimpy's `CosimExecution.from_ssp_file`), all from one packed E1
//! archive. Every timed run goes from the .ssp file to a finished run with results in
//! memory and the FMUs freed: unpacking, loading and instantiating included. Ours is
//! also timed on a system loaded once and run again (fmi2Reset), as the experiments
//! and the tuner run it.
//!
//! The Python masters run in one long-lived child process (`masters.py`), asked for
//! one run at a time, so that the three masters alternate within every repetition.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use cosim::{RunOptions, System};

use crate::stats::{Repeat, median};

pub const STOP: f64 = 3.0;
pub const STEP: f64 = 1e-3;
pub const STEPS: usize = 3000;

/// The contenders, in table order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Master {
    /// Our master, from the .ssp file.
    Ours,
    /// Our master, the system loaded once and reset between runs.
    OursReused,
    Fmpy,
    Libcosim,
}

impl Master {
    /// The table's name for it, with the Python package's version where there is one.
    pub fn label(self, version: Option<&str>) -> String {
        let v = version.map_or(String::new(), |v| format!(" {v}"));
        match self {
            Master::Ours => "ours (tools/cosim), load + run".into(),
            Master::OursReused => "ours, run of a loaded system (reset)".into(),
            Master::Fmpy => format!("fmpy{v} (fmpy.ssp.simulate_ssp), load + run"),
            Master::Libcosim => format!("libcosim (libcosimpy{v}), load + run"),
        }
    }
}

/// One master's row: wall times of the repetitions, or why it was not measured.
#[derive(Clone, Debug)]
pub struct Row {
    pub master: Master,
    pub label: String,
    pub outcome: Result<Vec<f64>, String>,
}

impl Row {
    pub fn median_s(&self) -> f64 {
        self.outcome.as_ref().map_or(f64::NAN, |w| median(w))
    }
}

/// One finished run: wall time, steps taken, final plant pressure (bar).
struct Run {
    wall: f64,
    steps: usize,
    pressure: f64,
}

/// Whether a run did E1: every step, and the pressure at the end in E1's soft band
/// around 100 bar (a master that set no parameters, or stopped early, would not be).
fn check(master: Master, run: &Run) -> Result<()> {
    if run.steps != STEPS {
        bail!("{master:?} took {} steps, not {STEPS}", run.steps);
    }
    if !(97.5..=102.5).contains(&run.pressure) {
        bail!("{master:?} ended at {} bar, outside E1's 97.5 .. 102.5 bar", run.pressure);
    }
    Ok(())
}

fn record() -> Vec<String> {
    experiments::RECORDED.iter().map(|s| s.to_string()).collect()
}

fn ours_run(system: &mut System) -> Result<(usize, f64)> {
    let result = system.run(&RunOptions { record: Some(record()), ..Default::default() })?;
    let pressure = result.column("plant.pressure").and_then(|p| p.last().copied()).ok_or_else(|| anyhow!("no plant.pressure"))?;
    Ok((result.rows.len() - 1, pressure))
}

fn ours(ssp: &Path) -> Result<Run> {
    let start = Instant::now();
    let mut system = System::from_ssp(ssp)?;
    let (steps, pressure) = ours_run(&mut system)?;
    drop(system);
    Ok(Run { wall: start.elapsed().as_secs_f64(), steps, pressure })
}

fn ours_reused(system: &mut System) -> Result<Run> {
    let start = Instant::now();
    let (steps, pressure) = ours_run(system)?;
    Ok(Run { wall: start.elapsed().as_secs_f64(), steps, pressure })
}

/// The Python side: `masters.py` in the venv's interpreter.
struct Python {
    /// Versions of fmpy and libcosimpy.
    versions: [String; 2],
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Python {
    fn start(python: &Path, ssp: &Path) -> Result<Python> {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("masters.py");
        let mut child = Command::new(python)
            .arg(&script)
            .arg("--ssp")
            .arg(ssp)
            .args(["--stop", &STOP.to_string(), "--step", &STEP.to_string(), "--record", &record().join(",")])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {} {}", python.display(), script.display()))?;
        let stdin = child.stdin.take().expect("piped");
        let mut p = Python { versions: Default::default(), stdout: BufReader::new(child.stdout.take().expect("piped")), stdin, child };
        let line = p.line()?;
        match line.split_whitespace().collect::<Vec<_>>()[..] {
            ["ready", fmpy, libcosimpy] => p.versions = [fmpy.into(), libcosimpy.into()],
            _ => bail!("masters.py said {line:?} instead of \"ready <versions>\""),
        }
        Ok(p)
    }

    fn line(&mut self) -> Result<String> {
        let mut line = String::new();
        if self.stdout.read_line(&mut line)? == 0 {
            bail!("masters.py exited (see its messages above)");
        }
        Ok(line.trim_end().to_string())
    }

    /// One run by `name`; an error line becomes an error. Lines libraries print are skipped.
    fn run(&mut self, name: &str) -> Result<Run> {
        writeln!(self.stdin, "{name}")?;
        self.stdin.flush()?;
        loop {
            let line = self.line()?;
            if let Some(message) = line.strip_prefix(&format!("error {name} ")) {
                bail!("{message}");
            }
            if let Some(rest) = line.strip_prefix(&format!("result {name} ")) {
                return parse_result(rest);
            }
        }
    }
}

impl Drop for Python {
    fn drop(&mut self) {
        // It keeps nothing worth a clean exit.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// "<wall s> <steps> <pressure bar>".
fn parse_result(text: &str) -> Result<Run> {
    let fields: Vec<&str> = text.split_whitespace().collect();
    let [wall, steps, pressure] = fields[..] else { bail!("malformed result {text:?}") };
    Ok(Run { wall: wall.parse()?, steps: steps.parse()?, pressure: pressure.parse()? })
}

/// Pack E1 with the packaged FMUs into `dir`.
fn pack(fmu_dir: &Path, dir: &Path) -> Result<PathBuf> {
    let ssd = experiments::experiments_dir().join("E1").join("SystemStructure.ssd");
    let fmus = ["DieCushionPlant.fmu", "DieCushionController.fmu"].map(|f| fmu_dir.join(f));
    let ssp = dir.join("E1.ssp");
    cosim::pack_ssp(&ssd, &fmus, &ssp)?;
    Ok(ssp)
}

/// Every master, interleaved; without `python`, the Python rows say so.
pub fn measure(fmu_dir: &Path, python: Option<&Path>, repeat: Repeat) -> Result<Vec<Row>> {
    let scratch = tempfile::tempdir()?;
    let ssp = pack(fmu_dir, scratch.path())?;
    let mut reused = System::from_ssp(&ssp)?;
    let mut py = match python {
        Some(p) => Python::start(p, &ssp).map_err(|e| format!("{e:#}")),
        None => Err("not measured: no Python venv (run through `cargo xtask bench`)".to_string()),
    };
    let masters = [Master::Ours, Master::OursReused, Master::Fmpy, Master::Libcosim];
    let mut rows: Vec<Row> = masters
        .iter()
        .map(|&m| Row {
            master: m,
            label: m.label(match (&py, m) {
                (Ok(p), Master::Fmpy) => Some(p.versions[0].as_str()),
                (Ok(p), Master::Libcosim) => Some(p.versions[1].as_str()),
                _ => None,
            }),
            outcome: match (&py, m) {
                (Err(why), Master::Fmpy | Master::Libcosim) => Err(why.clone()),
                _ => Ok(Vec::new()),
            },
        })
        .collect();
    let mut one = |m: Master| -> Result<Run> {
        let run = match m {
            Master::Ours => ours(&ssp)?,
            Master::OursReused => ours_reused(&mut reused)?,
            Master::Fmpy => py.as_mut().map_err(|e| anyhow!("{e}"))?.run("fmpy")?,
            Master::Libcosim => py.as_mut().map_err(|e| anyhow!("{e}"))?.run("libcosim")?,
        };
        check(m, &run)?;
        Ok(run)
    };
    // Warm-up, which also drops a master that fails (ours failing is fatal).
    for row in rows.iter_mut().filter(|r| r.outcome.is_ok()) {
        if let Err(e) = one(row.master) {
            if matches!(row.master, Master::Ours | Master::OursReused) {
                return Err(e);
            }
            row.outcome = Err(format!("failed: {e:#}"));
        }
    }
    repeat.rotate(rows.len(), |i| {
        let row = &mut rows[i];
        let Ok(walls) = &mut row.outcome else { return Ok(()) };
        match one(row.master) {
            Ok(run) => walls.push(run.wall),
            Err(e) if matches!(row.master, Master::Fmpy | Master::Libcosim) => row.outcome = Err(format!("failed: {e:#}")),
            Err(e) => return Err(e),
        }
        Ok(())
    })?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_result_line_and_refuses_a_malformed_one() {
        let r = parse_result("1.25 3000 100.5").unwrap();
        assert_eq!((r.wall, r.steps, r.pressure), (1.25, 3000, 100.5));
        assert!(parse_result("1.25 3000").is_err());
        assert!(parse_result("x 3000 1").is_err());
    }

    #[test]
    fn a_run_must_be_all_of_e1() {
        let run = |steps, pressure| Run { wall: 1.0, steps, pressure };
        assert!(check(Master::Fmpy, &run(3000, 99.9)).is_ok());
        assert!(check(Master::Fmpy, &run(3001, 99.9)).is_err());
        assert!(check(Master::Libcosim, &run(3000, 10.0)).is_err());
        assert!(check(Master::Ours, &run(3000, f64::NAN)).is_err());
    }
}
