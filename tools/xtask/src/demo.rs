//! The main job: package the FMUs for this machine, run the paper's experiments E1 and
//! E2 with every strategy and three noise seeds through our co-simulation master
//! (`results/report.md`, the E1/E2 plots, the README's results block), then the
//! scenario suite with the four strategies and the frozen PID baseline
//! (`results/suite.md`, the crank and cold-start plots, the README's suite block), then
//! SPEC §6's whole strokes with the four strategies (`results/strokes.md`,
//! `results/stroke.png`, the README's strokes block).
//!
//! The experiments load the linux64 binary alone, so the win64 and darwin64 cross
//! builds (minutes each on a fresh clone) are left to `cargo xtask dist`: the first
//! result comes after the host build.

use anyhow::Result;

use crate::{cargo, dist, exec};

/// One step of the demo, in the order of [`PLAN`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Package the FMUs into `target/fmu` (as `dist`).
    Package(dist::Options),
    /// E1 and E2 with these strategies (comma-separated), seeds 1–3.
    Experiments(&'static str),
    /// The scenario suite.
    Suite,
    /// The whole-stroke scenarios (SPEC §6).
    Strokes,
}

/// What `cargo xtask demo` does: the host build alone, so that results come first.
pub const PLAN: [Step; 4] = [
    Step::Package(dist::Options { host_only: true, every_platform: false }),
    Step::Experiments("pid,mpc,eso_mpc,ga_eso_mpc"),
    Step::Suite,
    Step::Strokes,
];

/// Where the experiments read the FMUs, relative to the workspace root (`dist`'s folder).
const FMU_DIR: &str = "target/fmu";

/// The arguments of `experiments` for a step that runs it; `None` for packaging.
fn experiments_args(step: Step) -> Option<Vec<&'static str>> {
    let what = match step {
        Step::Package(_) => return None,
        Step::Experiments(strategies) => vec!["--strategies", strategies],
        Step::Suite => vec!["--suite"],
        Step::Strokes => vec!["--strokes"],
    };
    Some([vec!["--fmu-dir", FMU_DIR, "--out", "results"], what, vec!["--seeds", "1,2,3", "--readme", "README.md"]].concat())
}

/// Run [`PLAN`], then say how to get the archives for every platform.
pub fn run() -> Result<()> {
    for step in PLAN {
        match step {
            Step::Package(options) => {
                dist::run(options)?;
            }
            _ => {
                let args = experiments_args(step).expect("every step but packaging runs the experiments");
                // `cargo run --release --quiet -p experiments`, writing into results/ and the README.
                exec(cargo().args(["run", "--release", "--quiet", "--package", "experiments", "--"]).args(args))?;
            }
        }
    }
    println!(
        "xtask demo: done; the FMUs in {FMU_DIR} carry linux64 binaries for this machine only; \
         `cargo xtask dist` builds the archives for every platform (linux64 from glibc 2.17, win64, darwin64)"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::root;

    #[test]
    fn no_cross_build_comes_before_the_first_result() {
        let first_result = PLAN.iter().position(|s| matches!(s, Step::Experiments(_))).expect("the demo runs E1 and E2");
        let packaging: Vec<dist::Options> =
            PLAN[..first_result].iter().filter_map(|s| if let Step::Package(o) = s { Some(*o) } else { None }).collect();
        // The FMUs are packaged before they are run, for this machine alone.
        assert_eq!(packaging, [dist::Options { host_only: true, every_platform: false }], "{PLAN:?}");
        assert_eq!(PLAN[first_result + 1..], [Step::Suite, Step::Strokes], "the suite, then the strokes, come after E1 and E2");
    }

    #[test]
    fn the_experiments_read_the_packaged_fmus_and_write_the_results() {
        let args = experiments_args(PLAN[1]).unwrap();
        let after = |flag: &str| args[args.iter().position(|a| *a == flag).unwrap() + 1];
        assert_eq!(root().join(after("--fmu-dir")), dist::fmu_dir());
        assert_eq!((after("--out"), after("--seeds"), after("--readme")), ("results", "1,2,3", "README.md"));
        assert_eq!(after("--strategies"), "pid,mpc,eso_mpc,ga_eso_mpc");
        let suite = experiments_args(Step::Suite).unwrap();
        assert!(suite.contains(&"--suite") && suite.contains(&FMU_DIR), "{suite:?}");
        let strokes = experiments_args(Step::Strokes).unwrap();
        assert!(strokes.contains(&"--strokes") && strokes.contains(&"README.md"), "{strokes:?}");
        assert_eq!(experiments_args(PLAN[0]), None);
    }
}
