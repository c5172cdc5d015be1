//! The JSON-lines protocol of the batch evaluator: a [`Request`] per input line, a
//! [`Response`] per output line, and the [`schema`] of the response's metrics and
//! checks, derived from the types themselves so that a reader (the Python sweep) takes
//! its column names and order from here instead of listing them.

use anyhow::{Result, anyhow, bail};
use serde::de::{Deserializer, Error as _, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value as Json, json};

use crate::metrics::{Metrics, Step, SuiteMetrics};
use crate::montecarlo::{Check, Design, PLOT};
use crate::runner::Run;
use crate::stroke::StrokeMetrics;

/// The strategy of a line that names none.
pub const DEFAULT_STRATEGY: &str = "ga_eso_mpc";
/// The noise seed of a line that names none.
pub const DEFAULT_SEED: i64 = 1;

/// One run to make: an input line of the batch, or a job of the in-process pool.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    /// Anything JSON, echoed back unchanged (the caller's run id).
    #[serde(default)]
    pub id: Json,
    /// A suite scenario name (`E1`, `crank`, …) or the path of an SSP system.
    pub scenario: String,
    /// A contender (default [`DEFAULT_STRATEGY`]).
    #[serde(default)]
    pub strategy: Option<String>,
    /// The plant's noise seed (default [`DEFAULT_SEED`]).
    #[serde(default, deserialize_with = "integer_seed")]
    pub seed: Option<i64>,
    /// `component.variable` values, applied after the contender's.
    #[serde(default)]
    pub parameters: Option<Parameters>,
}

/// A request's parameters in either spelling.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Parameters {
    /// `{"plant.bulk_modulus": 5.6e8}`.
    Values(Map<String, Json>),
    /// `["plant.bulk_modulus=5.6e8"]`.
    Texts(Vec<String>),
}

/// The seed as an integer, with an error that names the field.
fn integer_seed<'de, D: Deserializer<'de>>(d: D) -> Result<Option<i64>, D::Error> {
    match Option::<Json>::deserialize(d)? {
        None | Some(Json::Null) => Ok(None),
        Some(v) => v.as_i64().map(Some).ok_or_else(|| D::Error::custom(format!("`seed` must be an integer, got {v}"))),
    }
}

/// The text a JSON parameter value stands for (numbers as they round-trip, so the FMU
/// gets the caller's double exactly).
fn value_text(path: &str, v: &Json) -> Result<String> {
    Ok(match v {
        Json::Number(n) if n.is_i64() || n.is_u64() => n.to_string(),
        Json::Number(n) => {
            let x = n.as_f64().ok_or_else(|| anyhow!("parameter {path}: {n} is not a number"))?;
            format!("{x:?}")
        }
        Json::Bool(b) => b.to_string(),
        Json::String(s) => s.clone(),
        other => bail!("parameter {path}: the value {other} is neither a number, a boolean nor a string"),
    })
}

impl Request {
    /// A request for an in-process run with `component.variable` overrides as texts.
    pub fn new(scenario: &str, strategy: &str, seed: i64, overrides: &[(String, String)]) -> Request {
        let texts = overrides.iter().map(|(p, v)| format!("{p}={v}")).collect();
        Request {
            id: Json::Null,
            scenario: scenario.to_owned(),
            strategy: Some(strategy.to_owned()),
            seed: Some(seed),
            parameters: Some(Parameters::Texts(texts)),
        }
    }

    /// Parse one input line; the scenario must be a non-empty text.
    pub fn parse(line: &str) -> Result<Request> {
        let value: Json = serde_json::from_str(line).map_err(|e| anyhow!("the line is not JSON: {e}"))?;
        if !value.is_object() {
            bail!("the line is not a JSON object");
        }
        let r: Request = serde_json::from_value(value)?;
        if r.scenario.is_empty() {
            bail!("`scenario` must be a non-empty string");
        }
        Ok(r)
    }

    /// The contender's name.
    pub fn strategy(&self) -> &str {
        self.strategy.as_deref().unwrap_or(DEFAULT_STRATEGY)
    }

    /// The noise seed.
    pub fn seed(&self) -> i64 {
        self.seed.unwrap_or(DEFAULT_SEED)
    }

    /// `component.variable` and the value as text, in the order given.
    pub fn overrides(&self) -> Result<Vec<(String, String)>> {
        match &self.parameters {
            None => Ok(Vec::new()),
            Some(Parameters::Values(p)) => p.iter().map(|(k, v)| Ok((k.clone(), value_text(k, v)?))).collect(),
            Some(Parameters::Texts(list)) => list
                .iter()
                .map(|s| {
                    let (k, v) = s.split_once('=').ok_or_else(|| anyhow!("parameter \"{s}\" has no `=`"))?;
                    Ok((k.trim().to_owned(), v.trim().to_owned()))
                })
                .collect(),
        }
    }
}

/// A result line's `status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The run finished with finite signals.
    Ok,
    /// The run finished with a NaN or an infinity in a recorded signal.
    NonFinite,
    /// The run could not run at all.
    Error,
}

// SPEC §4's step metrics are written under `step_`, with the step they are against.
serde_with::with_prefix!(prefix_step "step_");
// SPEC §6's stroke metrics are written under `stroke_`.
serde_with::with_prefix!(prefix_stroke "stroke_");

/// The metrics of a result line: the suite's (SPEC §4 on the recorded reference), the
/// suite fitness, SPEC §4's peak torque and regenerated energy, and SPEC §4's step
/// metrics against the run's own step, prefixed `step_`. A new metric is one field of
/// [`SuiteMetrics`] or of [`Metrics`] (both flattened here), or of this struct.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Record {
    /// The suite's metrics.
    #[serde(flatten)]
    pub suite: SuiteMetrics,
    /// The suite's GA fitness.
    pub fitness: f64,
    /// Largest |motor torque|, N·m: of the whole run, so not prefixed.
    pub peak_torque: f64,
    /// Energy fed back by the motor, J: of the whole run, so not prefixed.
    pub regenerated_energy: f64,
    /// The step SPEC §4's metrics are against, as `step_time` (s) and `step_value` (bar).
    #[serde(flatten, with = "prefix_step")]
    pub step: Step,
    /// SPEC §4's step metrics, as `step_overshoot` and so on; [`Metrics`] leaves its
    /// whole-run fields out of its serialization, they are the two above.
    #[serde(flatten, with = "prefix_step")]
    pub step_metrics: Metrics,
    /// SPEC §5's fitness against the step.
    pub step_fitness: f64,
    /// SPEC §6's stroke metrics, as `stroke_strokes`, `stroke_hit` and so on (`stroke_strokes`
    /// = 0 and the others null for a run without strokes).
    #[serde(flatten, with = "prefix_stroke")]
    pub stroke: StrokeMetrics,
}

impl Record {
    /// The metrics of a finished run.
    pub fn of(run: &Run) -> Record {
        Record {
            suite: run.metrics,
            fitness: run.fitness,
            peak_torque: run.step_metrics.peak_torque,
            regenerated_energy: run.step_metrics.regenerated_energy,
            step: run.step,
            step_metrics: run.step_metrics,
            step_fitness: run.step_fitness,
            stroke: run.stroke,
        }
    }
}

/// The robustness checks of a result line, with their count of violations.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Checks {
    /// The Monte Carlo study's checks.
    #[serde(flatten)]
    pub check: Check,
    /// How many checks failed ([`Check::violations`]).
    pub violations: usize,
}

/// One output line: the request's id, scenario, strategy and seed as given (the
/// defaults when absent), the status and error, and after a finished run its metrics
/// and checks. NaN metrics are written as `null`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Response {
    /// The request's `id`.
    pub id: Json,
    /// The request's `scenario`.
    pub scenario: Json,
    /// The request's `strategy`.
    pub strategy: Json,
    /// The request's `seed`.
    pub seed: Json,
    /// How the run ended.
    pub status: Status,
    /// What went wrong, unless the status is `ok`.
    pub error: Option<String>,
    /// The metrics of a finished run.
    pub metrics: Option<Record>,
    /// The checks of a finished run.
    pub checks: Option<Checks>,
}

impl Response {
    /// The response to `line` (its raw text, for the echo) given what running it gave.
    pub fn new(line: &str, outcome: Result<Run>) -> Response {
        let raw: Json = serde_json::from_str(line).unwrap_or(Json::Null);
        let field = |k: &str| raw.get(k).cloned().unwrap_or(Json::Null);
        let or = |v: Json, default: Json| if v.is_null() { default } else { v };
        let mut r = Response {
            id: field("id"),
            scenario: field("scenario"),
            strategy: or(field("strategy"), json!(DEFAULT_STRATEGY)),
            seed: or(field("seed"), json!(DEFAULT_SEED)),
            status: Status::Error,
            error: None,
            metrics: None,
            checks: None,
        };
        match outcome {
            Ok(run) => {
                if !run.check.non_finite.is_empty() {
                    r.status = Status::NonFinite;
                    r.error = Some(format!("non-finite values in {}", run.check.non_finite.join(", ")));
                } else {
                    r.status = Status::Ok;
                }
                r.metrics = Some(Record::of(&run));
                r.checks = Some(Checks { violations: run.check.violations(), check: run.check });
            }
            Err(e) => r.error = Some(format!("{e:#}")),
        }
        r
    }
}

/// The JSON type of a schema field, from the value a default serializes to.
fn json_type(v: &Json) -> &'static str {
    match v {
        Json::Bool(_) => "boolean",
        Json::Number(n) if n.is_u64() || n.is_i64() => "integer",
        Json::Number(_) => "number",
        Json::String(_) => "string",
        Json::Array(_) => "list",
        Json::Object(_) => "object",
        Json::Null => "null",
    }
}

/// The fields of a serialized struct, in the order it writes them (a `serde_json`
/// map would sort them), each with its JSON type.
fn fields<T: Serialize>(value: &T) -> Result<Vec<Json>> {
    struct InOrder;
    impl<'de> Visitor<'de> for InOrder {
        type Value = Vec<(String, Json)>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut out = Vec::new();
            while let Some(entry) = map.next_entry::<String, Json>()? {
                out.push(entry);
            }
            Ok(out)
        }
    }
    let text = serde_json::to_string(value)?;
    let pairs = serde_json::Deserializer::from_str(&text).deserialize_map(InOrder)?;
    Ok(pairs.into_iter().map(|(name, v)| json!({ "name": name, "type": json_type(&v) })).collect())
}

/// The metrics the sweep's summary table reports, in its order: names of [`Record`]'s
/// fields (a test checks each is one).
pub const SUMMARY: [&str; 8] = ["overshoot", "build_time", "settling_time", "iae", "command_tv", "fallbacks", "min_contact", "fitness"];

/// The schema of the result lines and of the Monte Carlo study (`batch --schema`):
/// `metrics` and `checks`, each a list of `{name, type}` in the order a line writes
/// them; `summary`, the metrics the sweep's summary reports ([`SUMMARY`]); `design`,
/// the study's design columns as `{name, type}` ([`Design`]); `montecarlo_plot`, the
/// metric and the two design columns of the study's plot ([`PLOT`]); `defaults`, the
/// strategy and seed of a line that names none; and `strategies`, the contenders.
pub fn schema() -> Result<Json> {
    let (metric, axes) = PLOT;
    Ok(json!({
        "metrics": fields(&Record::default())?,
        "checks": fields(&Checks::default())?,
        "summary": SUMMARY,
        "design": fields(&Design::default())?,
        "montecarlo_plot": { "metric": metric, "axes": axes },
        "defaults": { "strategy": DEFAULT_STRATEGY, "seed": DEFAULT_SEED },
        "strategies": crate::CONTENDERS.iter().map(|c| c.name).collect::<Vec<_>>(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line's fields are read with their defaults, parameters in both spellings, and
    /// numbers as the text of the same double.
    #[test]
    fn lines_parse_with_defaults_and_both_parameter_forms() {
        let r = Request::parse(r#"{"id": "a7", "scenario": "E1", "parameters": {"plant.moving_mass": 0.1, "plant.noise_seed": 3}}"#).unwrap();
        assert_eq!(r.id, json!("a7"));
        assert_eq!((r.strategy(), r.seed()), ("ga_eso_mpc", 1));
        let expected = [("plant.moving_mass".to_owned(), "0.1".to_owned()), ("plant.noise_seed".to_owned(), "3".to_owned())];
        assert_eq!(r.overrides().unwrap(), expected);
        let r = Request::parse(r#"{"scenario": "x.ssd", "strategy": "pid", "seed": 9, "parameters": ["controller.pid_kp = 12.5"]}"#).unwrap();
        assert_eq!((r.scenario.as_str(), r.strategy(), r.seed()), ("x.ssd", "pid", 9));
        assert_eq!(r.overrides().unwrap(), [("controller.pid_kp".to_owned(), "12.5".to_owned())]);
        let x = 0.1 + 0.2;
        let r = Request::parse(&format!(r#"{{"scenario": "E1", "parameters": {{"plant.moving_mass": {x:?}}}}}"#)).unwrap();
        assert_eq!(r.overrides().unwrap()[0].1.parse::<f64>().unwrap(), x, "the double survives the trip");
        let own = Request::new("E1", "pid", 4, &[("plant.moving_mass".into(), "310".into())]);
        assert_eq!((own.strategy(), own.seed(), own.overrides().unwrap()[0].1.as_str()), ("pid", 4, "310"));
    }

    /// A bad line is an error that says what is wrong, and its response still echoes its id.
    #[test]
    fn bad_lines_say_what_is_wrong() {
        let error = |text: &str| {
            let e = Request::parse(text).and_then(|r| r.overrides().map(|_| r)).unwrap_err();
            format!("{e:#}")
        };
        assert!(error("{").contains("not JSON"));
        assert!(error("[1]").contains("not a JSON object"));
        assert!(error(r#"{"id": 1}"#).contains("missing field `scenario`"));
        assert!(error(r#"{"scenario": ""}"#).contains("non-empty"));
        assert!(error(r#"{"scenario": "E1", "sede": 2}"#).contains("unknown field `sede`"));
        assert!(error(r#"{"scenario": "E1", "seed": 1.5}"#).contains("`seed` must be an integer, got 1.5"));
        assert!(error(r#"{"scenario": "E1", "parameters": ["plant.x"]}"#).contains("has no `=`"));
        assert!(error(r#"{"scenario": "E1", "parameters": {"plant.x": [1]}}"#).contains("plant.x"));
        let line = r#"{"id": 42, "seed": 1.5, "scenario": "E1"}"#;
        let r = Response::new(line, Request::parse(line).map(|_| unreachable!()));
        assert_eq!((r.id, r.status, r.seed), (json!(42), Status::Error, json!(1.5)));
    }

    /// A failed run's line has the status, the error, no metrics and the defaults for
    /// what it left out.
    #[test]
    fn error_lines_carry_the_status() {
        let e = serde_json::to_value(Response::new(r#"{"id": 3}"#, Err(anyhow!("refused")))).unwrap();
        assert_eq!(e["status"], "error");
        assert_eq!(e["error"], "refused");
        assert_eq!(e["metrics"], Json::Null);
        assert_eq!((e["strategy"].as_str(), e["seed"].as_i64()), (Some("ga_eso_mpc"), Some(1)));
    }

    /// The schema lists every field a line writes, in the order it writes them, with
    /// the types of the values; NaN metrics are written as `null`.
    #[test]
    fn the_schema_is_the_lines_fields_in_order() {
        let s = schema().unwrap();
        let names = |k: &str| -> Vec<String> { s[k].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap().to_owned()).collect() };
        let metrics = names("metrics");
        assert_eq!(&metrics[..3], ["overshoot", "build_time", "build_stroke"]);
        for m in ["iae", "fitness", "peak_torque", "step_time", "step_overshoot"] {
            assert!(metrics.iter().any(|n| n == m), "{m} in {metrics:?}");
        }
        assert_eq!(metrics.last().map(String::as_str), Some("stroke_tracking"));
        let checks = names("checks");
        assert_eq!(checks.first().map(String::as_str), Some("non_finite"));
        assert_eq!(checks.last().map(String::as_str), Some("violations"));
        let ty = |k: &str, name: &str| s[k].as_array().unwrap().iter().find(|f| f["name"] == name).unwrap()["type"].clone();
        assert_eq!((ty("metrics", "reversals"), ty("metrics", "limit_cycle"), ty("metrics", "iae")), (json!("integer"), json!("boolean"), json!("number")));
        assert_eq!(ty("checks", "non_finite"), json!("list"));
        // A line's own keys, in its order, are the schema's.
        let line = serde_json::to_string(&Record { suite: SuiteMetrics { settling_time: f64::NAN, ..Default::default() }, ..Default::default() }).unwrap();
        assert!(line.contains(r#""settling_time":null"#), "{line}");
        let order: Vec<usize> = metrics.iter().map(|m| line.find(&format!("\"{m}\":")).unwrap()).collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]), "the line writes the schema's order");
        // The whole list, as the result lines have always written it: the step fields
        // come from `Step` and `Metrics` under `step_`, the whole-run two unprefixed.
        let tail: Vec<&str> =
            metrics.iter().skip_while(|m| *m != "fitness").take_while(|m| !m.starts_with("stroke_")).map(String::as_str).collect();
        let expected = [
            "fitness", "peak_torque", "regenerated_energy", "step_time", "step_value", "step_overshoot", "step_build_time",
            "step_build_stroke", "step_settling_time", "step_steady_error_mean", "step_steady_error_max", "step_fitness",
        ];
        assert_eq!(tail, expected);
        let step = Metrics { overshoot: 4.5, steady_error_max: 0.25, peak_torque: 310.0, regenerated_energy: 12.0, ..Default::default() };
        let r = Record { step: Step { time: 0.2, value: 150.0 }, step_metrics: step, peak_torque: 310.0, regenerated_energy: 12.0, ..Default::default() };
        let v: Json = serde_json::to_value(Record { stroke: StrokeMetrics::none(), ..r }).unwrap();
        assert_eq!((v["step_time"].clone(), v["step_value"].clone()), (json!(0.2), json!(150.0)));
        assert_eq!((v["step_overshoot"].clone(), v["step_steady_error_max"].clone()), (json!(4.5), json!(0.25)));
        assert_eq!((v["peak_torque"].clone(), v["regenerated_energy"].clone()), (json!(310.0), json!(12.0)));
        assert!(v.get("step_peak_torque").is_none() && v.get("step_regenerated_energy").is_none());
        // The stroke metrics follow under `stroke_`, in StrokeMetrics' order; a run without
        // strokes writes 0 strokes and nulls.
        let strokes: Vec<&str> = metrics.iter().filter_map(|m| m.strip_prefix("stroke_")).collect();
        assert_eq!(&strokes[..4], ["strokes", "complete", "hit", "impact_peak"]);
        assert!(strokes.contains(&"repeatability") && strokes.contains(&"energy_share"), "{strokes:?}");
        assert_eq!((v["stroke_strokes"].clone(), v["stroke_hit"].clone(), v["stroke_caught_up"].clone()), (json!(0), Json::Null, json!(false)));
    }

    /// The summary's metrics and the plot's metric are metrics of the schema, the plot's
    /// axes design columns, and the design the study's sample and factors in its order.
    #[test]
    fn the_summary_and_the_design_are_of_the_schema() {
        let s = schema().unwrap();
        // What a line that names no strategy or seed gets, as the Python side plans it.
        let line = Request::parse(r#"{"scenario": "E1"}"#).unwrap();
        assert_eq!(s["defaults"], json!({"strategy": line.strategy(), "seed": line.seed()}));
        let strategies: Vec<&str> = s["strategies"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert!(strategies.iter().all(|name| crate::contender(name).is_ok()) && strategies.contains(&line.strategy()), "{strategies:?}");
        let names = |k: &str| -> Vec<String> { s[k].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap().to_owned()).collect() };
        let metrics = names("metrics");
        for m in SUMMARY {
            assert!(metrics.iter().any(|n| n == m), "summary metric {m} is not in {metrics:?}");
        }
        assert_eq!(s["summary"], json!(SUMMARY));
        let design = names("design");
        assert_eq!(design, ["sample", "bulk_modulus_factor", "leakage_factor", "friction_factor", "mass_factor", "noise_factor"]);
        assert_eq!(s["design"][0]["type"], json!("integer"));
        assert!(metrics.iter().any(|n| n == s["montecarlo_plot"]["metric"].as_str().unwrap()));
        for axis in s["montecarlo_plot"]["axes"].as_array().unwrap() {
            assert!(design.iter().any(|n| n == axis.as_str().unwrap()), "{axis}");
        }
    }
}
