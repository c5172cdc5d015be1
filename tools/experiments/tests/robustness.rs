//! The Monte Carlo robustness study of `results/montecarlo.md` as a test: the shipped
//! `ga_eso_mpc` and PID defaults on E1 and E2 against 200 plant variations (seed 1), on
//! the packaged FMUs. Every run must be free of NaN, keep its command within the speed
//! and rate limits, keep the pressure below the relief bound and build; the MPC must
//! stay within its hard upper bound (7.5 % overshoot) in every run.

use experiments::montecarlo::{run_study, sample, summarize};
use experiments::{EXPERIMENTS, packaged_fmu_dir};

#[test]
fn shipped_controllers_survive_200_plant_variations() {
    let strategies = ["ga_eso_mpc".to_owned(), "pid".to_owned()];
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let outcomes = run_study(&packaged_fmu_dir().unwrap(), &sample(1, 200), &EXPERIMENTS, &strategies, threads).unwrap();
    assert_eq!(outcomes.len(), 200 * 2 * 2);
    for s in summarize(&outcomes) {
        let violations = s.nan_runs + s.command_runs + s.rate_runs + s.pressure_runs + s.unbuilt_runs;
        assert_eq!(violations, 0, "{} {}: {s:?}", s.experiment, s.strategy);
        assert!(s.max_rate <= 100.0 + 1e-9, "{s:?}");
        if s.strategy == "ga_eso_mpc" {
            assert!(s.worst_overshoot.0 < 7.5, "{} ga_eso_mpc: {:?}", s.experiment, s.worst_overshoot);
        }
    }
}
