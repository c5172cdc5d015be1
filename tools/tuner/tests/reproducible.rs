//! The GA on the real packaged FMUs: the same seed gives the same result bit for bit,
//! a resumed run equals an uninterrupted one, and another seed searches elsewhere.
//! Small populations keep it to a few dozen closed-loop runs.

use std::path::PathBuf;

use tuner::ga::{Gene, Settings};
use tuner::{Checkpoint, Evaluator, Problem, tune};

fn fmu_dir() -> PathBuf {
    eval::packaged_fmu_dir().unwrap()
}

fn problem() -> Problem {
    Problem {
        strategy: "ga_eso_mpc".into(),
        genes: vec![
            Gene { path: "controller.tuned_weight_q".into(), lo: 0.0, hi: 400.0 },
            Gene { path: "controller.tuned_weight_s".into(), lo: 0.0, hi: 20.0 },
        ],
        evaluation_seeds: vec![1],
        scenarios: vec!["E1".into(), "E2".into()],
        defaults: None,
    }
}

fn run(seed: u64, generations: usize, checkpoint: &std::path::Path, resume: bool) -> Checkpoint {
    let settings = Settings { population: 4, generations, seed, elites: 1, ..Settings::default() };
    let evaluator = Evaluator::new(&fmu_dir(), 2).unwrap();
    tune(&evaluator, problem(), settings, checkpoint, resume, &|_| {}, &|_| {}).unwrap()
}

#[test]
fn same_seed_same_result_resume_equals_uninterrupted_other_seed_differs() {
    let dir = tempfile_dir();
    let a = run(7, 3, &dir.join("a.json"), false);
    let b = run(7, 3, &dir.join("b.json"), false);
    assert_eq!(a.population, b.population, "same seed, same populations");
    assert_eq!(a.fitness, b.fitness, "same seed, same fitness to the bit");
    assert_eq!(a.history, b.history);

    // Interrupted after generation 1 (2 generations), then resumed to 3.
    let c_path = dir.join("c.json");
    let partial = run(7, 2, &c_path, false);
    assert_eq!(partial.generation, 1);
    let resumed = run(7, 3, &c_path, true);
    assert_eq!(resumed.population, a.population, "resumed run continues exactly");
    assert_eq!(resumed.fitness, a.fitness);

    let other = run(8, 3, &dir.join("d.json"), false);
    assert_ne!(other.history[0].best_genes, a.history[0].best_genes, "another seed starts elsewhere");
    // Elitism: the best never gets worse.
    for w in a.history.windows(2) {
        assert!(w[1].best_fitness <= w[0].best_fitness, "{:?}", a.history);
    }
}

/// A fresh scratch folder under the target directory (no extra dependency).
fn tempfile_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/tuner-test")
        .join(format!("{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
