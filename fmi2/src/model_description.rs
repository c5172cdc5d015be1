//! The modelDescription.xml and the HTML documentation, generated from the
//! variable table. The output is deterministic (the generation date is the release
//! date of this layer, not the clock), so it can be committed and compared.

use std::collections::BTreeSet;
use std::io::Cursor;

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::logger::LOG_CATEGORIES;
use crate::units::{BASE_UNIT_NAMES, Unit};
use crate::variable::{Access, Causality, Initial, Variable};
use crate::{Model, guid};

/// The name of the tool written into `generationTool`, followed by [`RELEASE`]'s version.
pub const GENERATION_TOOL: &str = "die-cushion fmi2 export layer";

/// The version of this layer and the date it was released, written into
/// `generationTool` and `generationDateAndTime`. A fixed date instead of the clock keeps
/// the generated XML the same on every machine and day, so that the committed copies
/// stay fresh; the layer's tests fail when the crate's version moves on without it.
pub const RELEASE: (&str, &str) = ("0.1.0", "2026-12-14T00:00:00Z");

/// `DefaultExperiment/@tolerance`. The FMUs step with fixed-step solvers and ignore the
/// tolerance an importer passes to fmi2SetupExperiment; this is the relative accuracy the
/// plant's default step reaches (fmu-plant/tests/accuracy.rs: 0.05 bar on 100 bar and
/// more), declared because importers and checkers expect a default.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;

fn number(x: f64) -> String {
    // Debug formatting is the shortest text that reads back to the same f64.
    format!("{x:?}")
}

fn element<'a>(name: &'a str, attributes: &[(&str, String)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(name);
    for (k, v) in attributes {
        e.push_attribute((*k, v.as_str()));
    }
    e
}

struct Xml(Writer<Cursor<Vec<u8>>>);

impl Xml {
    fn empty(&mut self, name: &str, attributes: &[(&str, String)]) {
        self.0.write_event(Event::Empty(element(name, attributes))).expect("writing to memory");
    }
    fn open(&mut self, name: &str, attributes: &[(&str, String)]) {
        self.0.write_event(Event::Start(element(name, attributes))).expect("writing to memory");
    }
    fn close(&mut self, name: &str) {
        self.0.write_event(Event::End(BytesEnd::new(name))).expect("writing to memory");
    }
}

fn units_used<M: Model>() -> Vec<&'static Unit> {
    let mut seen = BTreeSet::new();
    M::variables()
        .iter()
        .map(|v| v.unit())
        .filter(|u| u.name != "1" && seen.insert(u.name))
        .collect()
}

fn type_attributes<M>(v: &Variable<M>) -> (&'static str, Vec<(&'static str, String)>) {
    match &v.access {
        Access::Real { unit, start, min, max, .. } => {
            let mut a = Vec::new();
            if unit.name != "1" {
                a.push(("unit", unit.name.to_owned()));
            }
            if let Some(m) = min {
                a.push(("min", number(*m)));
            }
            if let Some(m) = max {
                a.push(("max", number(*m)));
            }
            if let Some(s) = start {
                a.push(("start", number(*s)));
            }
            ("Real", a)
        }
        Access::Integer { start, min, max, .. } => {
            let mut a = Vec::new();
            if let Some(m) = min {
                a.push(("min", m.to_string()));
            }
            if let Some(m) = max {
                a.push(("max", m.to_string()));
            }
            if let Some(s) = start {
                a.push(("start", s.to_string()));
            }
            ("Integer", a)
        }
        Access::Boolean { start, .. } => ("Boolean", start.iter().map(|s| ("start", s.to_string())).collect()),
        Access::Enumeration { ty, start, .. } => {
            // Declared as a ranged Integer: libcosim ignores Enumeration variables,
            // and every importer can set an Integer. The items are in the description.
            let mut a = vec![("min", "1".to_owned()), ("max", ty.items.len().to_string())];
            if let Some(s) = start {
                a.push(("start", s.to_string()));
            }
            ("Integer", a)
        }
    }
}

/// The description attribute: for an enumeration, the meaning of each value follows.
fn description<M>(v: &Variable<M>) -> String {
    match &v.access {
        Access::Enumeration { ty, .. } => format!("{} ({})", v.description, ty.listing()),
        _ => v.description.to_owned(),
    }
}

/// The complete modelDescription.xml of a model.
pub fn model_description<M: Model>() -> String {
    let info = &M::INFO;
    let mut x = Xml(Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2));
    x.0.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).expect("writing to memory");
    x.open(
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0".into()),
            ("modelName", info.model_name.into()),
            ("guid", guid::<M>()),
            ("description", info.description.into()),
            ("author", info.author.into()),
            ("version", info.version.into()),
            ("generationTool", format!("{GENERATION_TOOL} {}", RELEASE.0)),
            ("generationDateAndTime", RELEASE.1.into()),
            ("variableNamingConvention", "flat".into()),
            ("numberOfEventIndicators", "0".into()),
        ],
    );
    x.empty(
        "CoSimulation",
        &[
            ("modelIdentifier", info.model_identifier.into()),
            ("needsExecutionTool", "false".into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("canInterpolateInputs", "false".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("canRunAsynchronuously", "false".into()),
            ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
            ("canNotUseMemoryManagementFunctions", "true".into()),
            ("canGetAndSetFMUstate", "true".into()),
            ("canSerializeFMUstate", "true".into()),
            ("providesDirectionalDerivative", "false".into()),
        ],
    );

    x.open("UnitDefinitions", &[]);
    for u in units_used::<M>() {
        x.open("Unit", &[("name", u.name.into())]);
        let mut base: Vec<(&str, String)> =
            BASE_UNIT_NAMES.iter().zip(u.base).filter(|(_, e)| *e != 0).map(|(n, e)| (*n, e.to_string())).collect();
        if u.factor != 1.0 {
            base.push(("factor", number(u.factor)));
        }
        x.empty("BaseUnit", &base);
        x.close("Unit");
    }
    x.close("UnitDefinitions");

    x.open("LogCategories", &[]);
    for (name, description) in LOG_CATEGORIES {
        x.empty("Category", &[("name", name.into()), ("description", description.into())]);
    }
    x.close("LogCategories");

    let e = &info.default_experiment;
    x.empty(
        "DefaultExperiment",
        &[
            ("startTime", number(e.start_time)),
            ("stopTime", number(e.stop_time)),
            ("tolerance", number(DEFAULT_TOLERANCE)),
            ("stepSize", number(e.step_size)),
        ],
    );

    x.open("ModelVariables", &[]);
    for (vr, v) in M::variables().iter().enumerate() {
        let mut attributes = vec![
            ("name", v.name.to_owned()),
            ("valueReference", vr.to_string()),
            ("description", description(v)),
            ("causality", v.causality.as_str().to_owned()),
            ("variability", v.variability.as_str().to_owned()),
        ];
        if let Some(initial) = v.initial() {
            attributes.push(("initial", initial.as_str().to_owned()));
        }
        x.open("ScalarVariable", &attributes);
        let (ty, type_attributes) = type_attributes(v);
        x.empty(ty, &type_attributes);
        x.close("ScalarVariable");
    }
    x.close("ModelVariables");

    // Indices are 1-based positions in ModelVariables. No output feeds through
    // from an input within a step (outputs are refreshed into a cache at the end of
    // each step), hence dependencies="" on every output. In Initialization Mode the
    // unknowns are recomputed from the knowns after every set: see
    // `initial_dependencies` for what each of them lists.
    let variables = M::variables();
    let outputs: Vec<usize> =
        variables.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i).collect();
    x.open("ModelStructure", &[]);
    if !outputs.is_empty() {
        x.open("Outputs", &[]);
        for i in &outputs {
            x.empty(
                "Unknown",
                &[("index", (i + 1).to_string()), ("dependencies", String::new()), ("dependenciesKind", String::new())],
            );
        }
        x.close("Outputs");
    }
    let initial = initial_dependencies::<M>();
    if !initial.is_empty() {
        x.open("InitialUnknowns", &[]);
        for (unknown, knowns) in &initial {
            let indices: Vec<String> = knowns.iter().map(|k| (k + 1).to_string()).collect();
            let kinds = vec!["dependent"; knowns.len()];
            x.empty(
                "Unknown",
                &[
                    ("index", (unknown + 1).to_string()),
                    ("dependencies", indices.join(" ")),
                    ("dependenciesKind", kinds.join(" ")),
                ],
            );
        }
        x.close("InitialUnknowns");
    }
    x.close("ModelStructure");
    x.close("fmiModelDescription");

    let mut text = String::from_utf8(x.0.into_inner().into_inner()).expect("UTF-8 XML");
    text.push('\n');
    text
}

/// Compares a generated file with its committed copy and, when they differ, rewrites the
/// copy and returns why, so that a test fails until the new file is reviewed and committed
/// (the freshness check of every committed modelDescription and terminals file).
pub fn ensure_committed(path: &std::path::Path, generated: &str) -> Result<(), String> {
    if std::fs::read_to_string(path).is_ok_and(|committed| committed == generated) {
        return Ok(());
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, generated).map_err(|e| format!("{}: {e}", path.display()))?;
    Err(format!("{} was stale and has been rewritten; review and commit it (or run `cargo xtask codegen`)", path.display()))
}

/// Whether `v` is a known of Initialization Mode (FMI 2.0 §2.2.8): an input, or a
/// variable with `initial="exact"` (the parameters).
pub fn is_initial_known<M>(v: &Variable<M>) -> bool {
    v.causality == Causality::Input || v.initial() == Some(Initial::Exact)
}

/// Whether `v` is an unknown of Initialization Mode in a Co-Simulation FMU (FMI 2.0
/// §2.2.8): an output or a calculated parameter computed by the model.
pub fn is_initial_unknown<M>(v: &Variable<M>) -> bool {
    matches!(v.causality, Causality::Output | Causality::CalculatedParameter)
        && matches!(v.initial(), Some(Initial::Calculated | Initial::Approx))
}

/// `ModelStructure/InitialUnknowns`: every unknown of Initialization Mode with the
/// knowns it depends on, as 0-based table indices in ascending order.
///
/// Parameters: every one is listed for every unknown. The model computes its initial
/// state from the parameter set as a whole (`Model::initialize`), and an importer gains
/// nothing from a shorter list, so the safe statement is made.
///
/// Inputs, which is where an importer looks for algebraic loops between FMUs: an
/// unknown lists an input only if it was seen to depend on it. The layer initializes
/// the model through its own table (start values, validate, initialize, as
/// fmi2EnterInitializationMode does), then again with the input set to each of a few
/// other values, and compares every unknown bit for bit. Because a model may read an
/// input only in some modes (the plant's slide velocity with the external slide
/// profile), this is repeated from every value of every parameter with a small
/// discrete range (Boolean, enumeration, Integer with at most 16 values), one at a time.
/// A trial that the model refuses counts as a dependence. What a probe cannot see is a
/// dependence that appears only beyond a threshold of a Real parameter; the models
/// here have none at initialization.
pub fn initial_dependencies<M: Model>() -> Vec<(usize, Vec<usize>)> {
    let variables = M::variables();
    let unknowns: Vec<usize> = (0..variables.len()).filter(|&i| is_initial_unknown(&variables[i])).collect();
    let is_input = |i: &usize| variables[*i].causality == Causality::Input;
    let parameters: Vec<usize> =
        (0..variables.len()).filter(|i| is_initial_known(&variables[*i]) && !is_input(i)).collect();
    let inputs: Vec<usize> = (0..variables.len()).filter(is_input).collect();

    let mut bases: Vec<Vec<(usize, Probe)>> = vec![Vec::new()];
    for &p in &parameters {
        if has_small_domain(&variables[p]) {
            bases.extend(alternatives(&variables[p]).into_iter().map(|value| vec![(p, value)]));
        }
    }
    let mut depends = vec![vec![false; inputs.len()]; unknowns.len()];
    for base in &bases {
        let Some(reference) = initial_unknowns::<M>(base, &unknowns) else {
            continue; // a parameter value the model refuses: no initial state to compare with
        };
        for (j, &input) in inputs.iter().enumerate() {
            for value in alternatives(&variables[input]) {
                let mut settings = base.clone();
                settings.push((input, value));
                match initial_unknowns::<M>(&settings, &unknowns) {
                    Some(values) => {
                        for (u, (a, b)) in values.iter().zip(&reference).enumerate() {
                            depends[u][j] |= !a.same(b);
                        }
                    }
                    None => depends.iter_mut().for_each(|d| d[j] = true),
                }
            }
        }
    }
    unknowns
        .iter()
        .zip(depends)
        .map(|(&u, on)| {
            let mut knowns: Vec<usize> = parameters.clone();
            knowns.extend(inputs.iter().zip(on).filter(|(_, d)| *d).map(|(&i, _)| i));
            knowns.sort_unstable();
            (u, knowns)
        })
        .collect()
}

/// A value of a variable as the probe sets and compares it; Reals in the interface unit.
#[derive(Clone, Copy, Debug)]
enum Probe {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Probe {
    /// Equal bit for bit (any two NaNs are the same).
    fn same(&self, other: &Probe) -> bool {
        match (self, other) {
            (Probe::Real(a), Probe::Real(b)) => a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            (Probe::Integer(a), Probe::Integer(b)) => a == b,
            (Probe::Boolean(a), Probe::Boolean(b)) => a == b,
            _ => false,
        }
    }
}

fn start_value<M>(v: &Variable<M>) -> Option<Probe> {
    match &v.access {
        Access::Real { start, .. } => start.map(Probe::Real),
        Access::Integer { start, .. } | Access::Enumeration { start, .. } => start.map(Probe::Integer),
        Access::Boolean { start, .. } => start.map(Probe::Boolean),
    }
}

/// Set `value` through the table; false when the variable has no setter of its type.
fn set_value<M>(v: &Variable<M>, model: &mut M, value: Probe) -> bool {
    match (&v.access, value) {
        (Access::Real { unit, set: Some(set), .. }, Probe::Real(x)) => set(model, x * unit.factor),
        (Access::Integer { set: Some(set), .. } | Access::Enumeration { set: Some(set), .. }, Probe::Integer(x)) => {
            set(model, x)
        }
        (Access::Boolean { set: Some(set), .. }, Probe::Boolean(x)) => set(model, x),
        _ => return false,
    }
    true
}

fn get_value<M>(v: &Variable<M>, model: &M) -> Probe {
    match &v.access {
        Access::Real { get, .. } => Probe::Real(get(model)),
        Access::Integer { get, .. } | Access::Enumeration { get, .. } => Probe::Integer(get(model)),
        Access::Boolean { get, .. } => Probe::Boolean(get(model)),
    }
}

/// Enumerations, Booleans and Integers with at most 16 values in their declared range.
fn has_small_domain<M>(v: &Variable<M>) -> bool {
    match &v.access {
        Access::Enumeration { .. } | Access::Boolean { .. } => true,
        Access::Integer { min: Some(lo), max: Some(hi), .. } => i64::from(*hi) - i64::from(*lo) < 16,
        _ => false,
    }
}

/// Values other than the start value to try for `v`, inside its declared range: every
/// value of a small discrete domain, else a few of different sign and size.
fn alternatives<M>(v: &Variable<M>) -> Vec<Probe> {
    let start = start_value(v);
    let mut values: Vec<Probe> = match &v.access {
        Access::Real { start, min, max, .. } => {
            let s = start.unwrap_or(0.0);
            let tried = if s.is_finite() {
                [s + 1.0 + s.abs(), s - 1.0 - 0.5 * s.abs(), 10.0 * (s.abs() + 1.0)]
            } else {
                [0.0, 1.0, -1.0]
            };
            let (lo, hi) = (min.unwrap_or(f64::MIN), max.unwrap_or(f64::MAX));
            tried.iter().map(|x| Probe::Real(x.clamp(lo, hi))).collect()
        }
        Access::Integer { start, min, max, .. } => {
            let (lo, hi) = (min.unwrap_or(i32::MIN), max.unwrap_or(i32::MAX));
            if has_small_domain(v) {
                (lo..=hi).map(Probe::Integer).collect()
            } else {
                let s = start.unwrap_or(0);
                let tried = [s.saturating_add(1), s.saturating_sub(1), s.saturating_add(7)];
                tried.iter().map(|x| Probe::Integer((*x).clamp(lo, hi))).collect()
            }
        }
        Access::Enumeration { ty, .. } => (1..=ty.items.len() as i32).map(Probe::Integer).collect(),
        Access::Boolean { .. } => vec![Probe::Boolean(false), Probe::Boolean(true)],
    };
    let mut distinct: Vec<Probe> = Vec::new();
    for value in values.drain(..) {
        if !start.is_some_and(|s| s.same(&value)) && !distinct.iter().any(|d| d.same(&value)) {
            distinct.push(value);
        }
    }
    distinct
}

/// The unknowns after initializing a fresh model with its start values and then
/// `settings`, as fmi2EnterInitializationMode would (validate, then initialize at the
/// default experiment's start); `None` when the model refuses.
fn initial_unknowns<M: Model>(settings: &[(usize, Probe)], unknowns: &[usize]) -> Option<Vec<Probe>> {
    let variables = M::variables();
    let mut model = M::default();
    for v in variables {
        if let Some(s) = start_value(v) {
            set_value(v, &mut model, s);
        }
    }
    for &(i, value) in settings {
        if !set_value(&variables[i], &mut model, value) {
            return None;
        }
    }
    model.validate().ok()?;
    model.initialize(M::INFO.default_experiment.start_time).ok()?;
    Some(unknowns.iter().map(|&u| get_value(&variables[u], &model)).collect())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `documentation/index.html`: the model's equations and its variable table.
pub fn documentation<M: Model>() -> String {
    let info = &M::INFO;
    let mut rows = String::new();
    for (vr, v) in M::variables().iter().enumerate() {
        let (ty, attributes) = type_attributes(v);
        let start = attributes.iter().find(|(k, _)| *k == "start").map_or(String::new(), |(_, s)| s.clone());
        let ty = match &v.access {
            Access::Enumeration { ty, .. } => format!("Integer ({})", ty.listing()),
            _ => ty.to_owned(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.causality.as_str(),
            v.variability.as_str(),
            html_escape(&ty),
            html_escape(if v.unit().name == "1" { "" } else { v.unit().name }),
            start,
            html_escape(v.description)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{name}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:auto}}td,th{{border-bottom:1px solid #ccc;padding:2px 6px;text-align:left}}table{{border-collapse:collapse}}pre{{background:#f4f4f4;padding:1em}}</style>\n\
         </head>\n<body>\n<h1>{name} {version}</h1>\n<p>{description}</p>\n{equations}\n<h2>Variables</h2>\n\
         <table>\n<tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n{rows}</table>\n</body>\n</html>\n",
        name = html_escape(info.model_name),
        version = html_escape(info.version),
        description = html_escape(info.description),
        equations = M::documentation(),
    )
}

/// Write `modelDescription.xml` and `documentation/index.html` of a model into `dir`,
/// as they go into the `.fmu` archive.
pub fn write_package_files<M: Model>(dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir.join("documentation"))?;
    std::fs::write(dir.join("modelDescription.xml"), model_description::<M>())?;
    std::fs::write(dir.join("documentation").join("index.html"), documentation::<M>())
}
