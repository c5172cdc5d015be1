//! The batch evaluator (`--bin batch`) against the in-process runner: the same runs give
//! the same metrics to the last bit, a line's result does not depend on the lines before
//! it, and a failing line is an error line between good ones.

use std::io::Write;
use std::process::{Command, Stdio};

use experiments::{Request, Runner, packaged_fmu_dir};
use serde_json::Value;

/// Run the batch binary on `lines`, returning its output lines.
fn batch(lines: &[String]) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_batch"))
        .arg("--fmu-dir")
        .arg(packaged_fmu_dir().unwrap())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("the batch binary starts");
    let mut stdin = child.stdin.take().unwrap();
    for l in lines {
        writeln!(stdin, "{l}").unwrap();
    }
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "batch exited with {}", out.status);
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// Batch lines and a reused runner give exactly a fresh runner's metrics, whatever the
/// runs before them set (the bulk modulus of line 1 does not leak into line 2, the frozen PID's
/// gains of line 3 not into line 4).
#[test]
fn batch_lines_equal_the_in_process_runs() {
    // (scenario, strategy, seed, overrides)
    type Case = (&'static str, &'static str, u32, &'static [(&'static str, &'static str)]);
    let runs: [Case; 5] = [
        ("E1", "ga_eso_mpc", 2, &[("plant.bulk_modulus", "5.6e8")]),
        ("E1", "ga_eso_mpc", 2, &[]),
        ("crank", "pid_frozen", 1, &[]),
        ("crank", "pid", 3, &[("controller.pid_kp", "60.0")]),
        ("E1", "pid", 1, &[]),
    ];
    let lines: Vec<String> = runs
        .iter()
        .enumerate()
        .map(|(i, (scenario, strategy, seed, params))| {
            let p: serde_json::Map<String, Value> =
                params.iter().map(|(k, v)| ((*k).to_owned(), Value::from(v.parse::<f64>().unwrap()))).collect();
            serde_json::json!({"id": i, "scenario": scenario, "strategy": strategy, "seed": seed, "parameters": p}).to_string()
        })
        .collect();
    let out = batch(&lines);
    assert_eq!(out.len(), runs.len());
    // One runner reused for every run, in order, as the tuner and the matrix use it.
    let mut shared = Runner::new(&packaged_fmu_dir().unwrap()).unwrap();
    for (i, (scenario, strategy, seed, params)) in runs.iter().enumerate() {
        // A fresh runner per run: nothing set before can change it.
        let mut runner = Runner::new(&packaged_fmu_dir().unwrap()).unwrap();
        let overrides: Vec<(String, String)> = params.iter().map(|(k, v)| ((*k).to_owned(), (*v).to_owned())).collect();
        let expected = runner.run(&Request::new(scenario, strategy, (*seed).into(), &overrides)).unwrap();
        let reused = shared.run(&Request::new(scenario, strategy, (*seed).into(), &overrides)).unwrap();
        assert_eq!(reused.fitness.to_bits(), expected.fitness.to_bits(), "run {i} ({scenario}, {strategy}) on a reused runner");
        let line = &out[i];
        assert_eq!(line["id"], i, "{line}");
        assert_eq!(line["status"], "ok", "{line}");
        let m = &line["metrics"];
        let same = |key: &str, x: f64| {
            let got = m[key].as_f64().unwrap_or(f64::NAN);
            assert!(got == x || (got.is_nan() && x.is_nan()), "run {i} ({scenario}, {strategy}): {key} {got} against {x}");
        };
        same("fitness", expected.fitness);
        same("overshoot", expected.metrics.overshoot);
        same("build_time", expected.metrics.build_time);
        same("iae", expected.metrics.iae);
        same("command_tv", expected.metrics.command_tv);
        same("min_contact", expected.metrics.min_contact);
        assert_eq!(m["fallbacks"], expected.metrics.fallbacks, "run {i}");
    }
    // Line 2 repeats line 1 without its bulk modulus, so it must differ from it.
    assert_ne!(out[0]["metrics"]["fitness"], out[1]["metrics"]["fitness"]);
}

/// The SPEC §4 step metrics follow a reference the line moved, not E1's 100 bar.
#[test]
fn step_metrics_are_against_the_runs_own_step() {
    let lines = [
        r#"{"id": 0, "scenario": "E1"}"#,
        r#"{"id": 1, "scenario": "E1", "parameters": {"controller.ref_step_value": 50, "controller.ref_step_time": 0.5}}"#,
        r#"{"id": 2, "scenario": "E1", "parameters": {"controller.ref_step_value": 10}}"#,
    ]
    .map(String::from);
    let out = batch(&lines);
    let m = |i: usize, k: &str| out[i]["metrics"][k].as_f64().unwrap_or(f64::NAN);
    assert_eq!((m(0, "step_time"), m(0, "step_value")), (1.0, 100.0));
    assert_eq!((m(1, "step_time"), m(1, "step_value")), (0.5, 50.0));
    // A reference that never changes has no step of its own: E1's is kept.
    assert_eq!((m(2, "step_time"), m(2, "step_value")), (1.0, 100.0));
    // A plain step: SPEC §4's overshoot and the suite's agree; against 100 bar the
    // 50 bar build would read as −50 %.
    for (i, line) in out.iter().enumerate().take(2) {
        assert!((m(i, "step_overshoot") - m(i, "overshoot")).abs() < 0.05, "{line}");
        assert!(m(i, "step_overshoot").abs() < 2.0, "{line}");
    }
}

/// Bad lines are error lines in place; the good lines around them still run.
#[test]
fn a_bad_line_does_not_stop_the_batch() {
    let lines = [
        r#"{"id": "a", "scenario": "E1", "strategy": "pid"}"#,
        r#"{"id": "b", "scenario": "E1", "parameters": {"plant.no_such_thing": 1}}"#,
        r#"{"id": "c", "scenario": "E1", "parameters": {"plant.bulk_modulus": -1.0}}"#,
        "not json",
        r#"{"id": "e", "scenario": "no/such/file.ssd"}"#,
        r#"{"id": "f", "scenario": "E1", "strategy": "pid"}"#,
    ]
    .map(String::from);
    let out = batch(&lines);
    let status: Vec<&str> = out.iter().map(|l| l["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["ok", "error", "error", "error", "error", "ok"]);
    let error = |i: usize| out[i]["error"].as_str().unwrap().to_owned();
    assert!(error(1).contains("unknown parameter `plant.no_such_thing`"), "{}", error(1));
    assert!(error(2).contains("bulk_modulus"), "the FMU's refusal names the parameter: {}", error(2));
    assert!(error(3).contains("not JSON"), "{}", error(3));
    assert!(error(4).contains("neither a suite scenario"), "{}", error(4));
    assert_eq!(out[0]["metrics"], out[5]["metrics"], "the failures in between change nothing");
    assert_eq!(out[3]["id"], Value::Null);
}

/// The Monte Carlo study's design, run through the batch, gives the in-process study's
/// checks to the last bit, and the report mode writes the in-process study's report.
#[test]
fn the_montecarlo_study_through_the_batch_is_the_in_process_one() {
    use experiments::montecarlo::{Nominal, markdown, run_study, sample, summarize};
    let fmu_dir = packaged_fmu_dir().unwrap();
    let strategies = ["ga_eso_mpc".to_owned(), "pid".to_owned()];
    let outcomes = run_study(&fmu_dir, &sample(5, 2), &experiments::EXPERIMENTS, &strategies, 2).unwrap();
    let design = Command::new(env!("CARGO_BIN_EXE_batch"))
        .args(["--fmu-dir", fmu_dir.to_str().unwrap(), "montecarlo-design", "--samples", "2", "--seed", "5"])
        .output()
        .unwrap();
    assert!(design.status.success());
    let text = String::from_utf8(design.stdout).unwrap();
    // Each line's `design` is the schema's design columns in their order, with the
    // sample and its factors as the in-process study drew them.
    let schema = eval::protocol::schema().unwrap();
    let columns: Vec<String> = schema["design"].as_array().unwrap().iter().map(|f| format!("\"{}\":", f["name"].as_str().unwrap())).collect();
    for (l, o) in text.lines().zip(&outcomes) {
        let at: Vec<usize> = columns.iter().map(|c| l.find(c.as_str()).unwrap_or_else(|| panic!("{c} in {l}"))).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{l}");
        let d = &serde_json::from_str::<Value>(l).unwrap()["design"];
        assert_eq!(d["sample"], o.sample);
        assert_eq!((d["bulk_modulus_factor"].as_f64(), d["leakage_factor"].as_f64()), (Some(o.variation.bulk_modulus), Some(o.variation.leakage)));
        assert_eq!((d["friction_factor"].as_f64(), d["mass_factor"].as_f64()), (Some(o.variation.friction), Some(o.variation.mass)));
        assert_eq!(d["noise_factor"].as_f64(), Some(o.variation.noise));
    }
    let lines: Vec<String> = text.lines().map(|l| {
        // The batch takes the run itself; `design` is for the caller's table.
        let mut v: Value = serde_json::from_str(l).unwrap();
        v.as_object_mut().unwrap().remove("design");
        v.to_string()
    }).collect();
    assert_eq!(lines.len(), outcomes.len(), "one line per run of the study");
    let out = batch(&lines);
    let mut rows = String::new();
    for (o, line) in outcomes.iter().zip(&out) {
        assert_eq!(line["scenario"], o.experiment.id);
        assert_eq!(line["strategy"], o.strategy.as_str());
        assert_eq!(line["seed"], o.variation.noise_seed);
        let c = &line["checks"];
        let f = |k: &str| c[k].as_f64().unwrap_or(f64::NAN);
        assert_eq!(f("overshoot"), o.check.overshoot, "{line}");
        assert_eq!(f("build_time"), o.check.build_time, "{line}");
        assert_eq!(f("max_pressure"), o.check.max_pressure, "{line}");
        assert_eq!(f("pressure_bound"), o.check.pressure_bound, "{line}");
        assert_eq!(f("max_rate"), o.check.max_rate, "{line}");
        assert_eq!(c["rate_violations"], o.check.rate_violations);
        rows.push_str(&serde_json::json!({"sample": o.sample, "scenario": line["scenario"], "strategy": line["strategy"], "checks": c}).to_string());
        rows.push('\n');
    }
    let mut report = Command::new(env!("CARGO_BIN_EXE_batch"))
        .args(["--fmu-dir", fmu_dir.to_str().unwrap(), "montecarlo-report", "--samples", "2", "--seed", "5", "--command", "the command"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    report.stdin.take().unwrap().write_all(rows.as_bytes()).unwrap();
    let report = report.wait_with_output().unwrap();
    assert!(report.status.success());
    let nominal = Nominal::from_fmu(&fmu_dir).unwrap();
    let expected = markdown(&summarize(&outcomes), &outcomes, &nominal, "the command", 5);
    assert_eq!(String::from_utf8(report.stdout).unwrap(), expected);
}

/// `--schema` is the evaluator's schema, and a result line writes exactly its fields,
/// in its order: the columns the Python side takes from it are the line's.
#[test]
fn the_schema_lists_a_lines_fields_in_order() {
    let out = Command::new(env!("CARGO_BIN_EXE_batch")).arg("--schema").output().unwrap();
    assert!(out.status.success());
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed, eval::protocol::schema().unwrap());
    let names = |k: &str| -> Vec<String> { printed[k].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap().to_owned()).collect() };
    let lines = batch(&[r#"{"id": 0, "scenario": "E1", "strategy": "pid"}"#.to_owned()]);
    assert_eq!(lines[0]["status"], "ok", "{}", lines[0]);
    let mut keys: Vec<String> = lines[0]["metrics"].as_object().unwrap().keys().cloned().collect();
    let mut expected = names("metrics");
    // The parsed object sorts its keys: compare as sets here; the order is the unit test's.
    keys.sort();
    expected.sort();
    assert_eq!(keys, expected);
    let mut keys: Vec<String> = lines[0]["checks"].as_object().unwrap().keys().cloned().collect();
    let mut expected = names("checks");
    keys.sort();
    expected.sort();
    assert_eq!(keys, expected);
}
