//! The FMI 3.0 modelDescription.xml, terminalsAndIcons.xml and documentation,
//! generated from the variable table and the shell's [`Export`] declarations. The
//! output is deterministic (the fmi2 layer's release date, not the clock), so it can
//! be committed and compared.

use std::io::Cursor;

use fmi2::logger::LOG_CATEGORIES;
use fmi2::model_description::{DEFAULT_TOLERANCE, RELEASE, initial_dependencies};
use fmi2::units::{BASE_UNIT_NAMES, Unit};
use fmi2::variable::{Access, Causality, Initial};
use fmi2::{Model, Variable};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::layout::{Kind, Layout, Type};
use crate::{Export, instantiation_token};

/// The name of the tool written into `generationTool`, followed by the release.
pub const GENERATION_TOOL: &str = "die-cushion fmi3 export layer";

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
    fn new() -> Self {
        let mut x = Xml(Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2));
        x.0.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).expect("writing to memory");
        x
    }
    fn empty(&mut self, name: &str, attributes: &[(&str, String)]) {
        self.0.write_event(Event::Empty(element(name, attributes))).expect("writing to memory");
    }
    fn open(&mut self, name: &str, attributes: &[(&str, String)]) {
        self.0.write_event(Event::Start(element(name, attributes))).expect("writing to memory");
    }
    fn close(&mut self, name: &str) {
        self.0.write_event(Event::End(BytesEnd::new(name))).expect("writing to memory");
    }
    fn finish(self) -> String {
        let mut text = String::from_utf8(self.0.into_inner().into_inner()).expect("UTF-8 XML");
        text.push('\n');
        text
    }
}

fn layout<E: Export>() -> Layout {
    Layout::of::<E>().unwrap_or_else(|e| panic!("the array declarations of {} are invalid: {e}", model_identifier::<E>()))
}

fn model_identifier<E: Export>() -> &'static str {
    <E::Model as Model>::INFO.model_identifier
}

/// The units of the table, and `s` for `time`, which FMI 3.0 adds.
fn units_used<M: Model>() -> Vec<&'static Unit> {
    let mut seen = std::collections::BTreeSet::new();
    let mut units: Vec<&'static Unit> =
        M::variables().iter().map(|v| v.unit()).filter(|u| u.name != "1" && seen.insert(u.name)).collect();
    if seen.insert(fmi2::units::S.name) {
        units.push(&fmi2::units::S);
    }
    units
}

/// The description attribute: for an enumeration, the meaning of each value follows.
fn description<M>(v: &Variable<M>) -> String {
    match &v.access {
        Access::Enumeration { ty, .. } => format!("{} ({})", v.description, ty.listing()),
        _ => v.description.to_owned(),
    }
}

/// The type attributes of a scalar: as in the FMI 2.0 XML, an enumeration is a ranged
/// integer (Int32 here) with its items in the description.
fn scalar_attributes<M>(v: &Variable<M>) -> Vec<(&'static str, String)> {
    let mut a = Vec::new();
    match &v.access {
        Access::Real { unit, start, min, max, .. } => {
            if unit.name != "1" {
                a.push(("unit", unit.name.to_owned()));
            }
            a.extend(min.map(|m| ("min", number(m))));
            a.extend(max.map(|m| ("max", number(m))));
            a.extend(start.map(|s| ("start", number(s))));
        }
        Access::Integer { start, min, max, .. } => {
            a.extend(min.map(|m| ("min", m.to_string())));
            a.extend(max.map(|m| ("max", m.to_string())));
            a.extend(start.map(|s| ("start", s.to_string())));
        }
        Access::Boolean { start, .. } => a.extend(start.map(|s| ("start", s.to_string()))),
        Access::Enumeration { ty, start, .. } => {
            a.push(("min", "1".to_owned()));
            a.push(("max", ty.items.len().to_string()));
            a.extend(start.map(|s| ("start", s.to_string())));
        }
    }
    a
}

fn common_attributes<M>(name: &str, vr: u32, description: String, v: &Variable<M>) -> Vec<(&'static str, String)> {
    let mut a = vec![
        ("name", name.to_owned()),
        ("valueReference", vr.to_string()),
        ("description", description),
        ("causality", v.causality.as_str().to_owned()),
        ("variability", v.variability.as_str().to_owned()),
    ];
    a.extend(v.initial().map(|i| ("initial", i.as_str().to_owned())));
    a
}

/// The start value of a table entry in its interface unit, as text.
fn start_text<M>(v: &Variable<M>) -> Option<String> {
    match &v.access {
        Access::Real { start, .. } => start.map(number),
        Access::Integer { start, .. } => start.map(|s| s.to_string()),
        _ => None,
    }
}

/// The complete FMI 3.0 modelDescription.xml of an export.
pub fn model_description<E: Export>() -> String {
    let info = &<E::Model as Model>::INFO;
    let table = E::Model::variables();
    let layout = layout::<E>();
    let mut x = Xml::new();
    x.open(
        "fmiModelDescription",
        &[
            ("fmiVersion", "3.0".into()),
            ("modelName", info.model_name.into()),
            ("instantiationToken", instantiation_token::<E>()),
            ("description", info.description.into()),
            ("author", info.author.into()),
            ("version", info.version.into()),
            ("generationTool", format!("{GENERATION_TOOL} {}", RELEASE.0)),
            ("generationDateAndTime", RELEASE.1.into()),
            ("variableNamingConvention", "flat".into()),
        ],
    );
    x.empty(
        "CoSimulation",
        &[
            ("modelIdentifier", info.model_identifier.into()),
            ("needsExecutionTool", "false".into()),
            ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
            ("canGetAndSetFMUState", "true".into()),
            ("canSerializeFMUState", "true".into()),
            ("providesDirectionalDerivatives", "false".into()),
            ("providesAdjointDerivatives", "false".into()),
            ("providesPerElementDependencies", "false".into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("providesIntermediateUpdate", "false".into()),
            ("mightReturnEarlyFromDoStep", "false".into()),
            ("canReturnEarlyAfterIntermediateUpdate", "false".into()),
            ("hasEventMode", "false".into()),
            ("providesEvaluateDiscreteStates", "false".into()),
        ],
    );

    x.open("UnitDefinitions", &[]);
    {
        for u in units_used::<E::Model>() {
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
    }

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
    x.empty(
        "Float64",
        &[
            ("name", "time".into()),
            ("valueReference", layout.time_vr().to_string()),
            ("description", "Simulation time".into()),
            ("causality", "independent".into()),
            ("variability", "continuous".into()),
            ("unit", "s".into()),
        ],
    );
    for (vr, kind) in layout.variables() {
        match kind {
            Kind::Time | Kind::Hidden => {}
            Kind::Scalar => {
                let v = &table[vr as usize];
                let mut a = common_attributes(v.name, vr, description(v), v);
                a.extend(scalar_attributes(v));
                x.empty(Layout::type_of(table, vr, kind).as_str(), &a);
            }
            Kind::Size { max } => {
                let v = &table[vr as usize];
                let mut a = vec![
                    ("name", v.name.to_owned()),
                    ("valueReference", vr.to_string()),
                    ("description", description(v)),
                    ("causality", "structuralParameter".to_owned()),
                    ("variability", "fixed".to_owned()),
                    ("initial", Initial::Exact.as_str().to_owned()),
                    ("min", "0".to_owned()),
                    ("max", max.to_string()),
                ];
                a.extend(start_text(v).map(|s| ("start", s)));
                x.empty(Type::UInt64.as_str(), &a);
            }
            Kind::Array { group, array, size, max } => {
                let decl = &E::ARRAYS[group].arrays[array];
                let head = &table[vr as usize];
                let mut a = common_attributes(decl.name, vr, decl.description.to_owned(), head);
                // The elements share unit and range; the start lists the elements of
                // the size parameter's start value.
                a.extend(scalar_attributes(head).into_iter().filter(|(k, _)| *k != "start"));
                let n = match &table[size].access {
                    Access::Integer { start: Some(s), .. } => (*s).clamp(0, max as i32) as usize,
                    _ => 0,
                };
                let starts: Vec<String> =
                    table[vr as usize..vr as usize + n].iter().filter_map(start_text).collect();
                a.push(("start", starts.join(" ")));
                x.open(Type::Float64.as_str(), &a);
                x.empty("Dimension", &[("valueReference", size.to_string())]);
                x.close(Type::Float64.as_str());
            }
        }
    }
    x.close("ModelVariables");

    // No output feeds through from an input within a step (outputs are refreshed
    // into a cache at the end of each step), hence dependencies="" on every output.
    // In Initialization Mode the unknowns are recomputed from the knowns after every
    // set; the fmi2 layer's probe finds which knowns each depends on, and a hidden
    // array element stands for its array.
    x.open("ModelStructure", &[]);
    for (vr, v) in table.iter().enumerate() {
        if v.causality == Causality::Output {
            x.empty("Output", &[("valueReference", vr.to_string()), ("dependencies", String::new())]);
        }
    }
    for (unknown, knowns) in initial_dependencies::<E::Model>() {
        let mut vrs: Vec<u32> = knowns.iter().map(|&k| layout.exposed_vr(k)).collect();
        vrs.dedup();
        let list: Vec<String> = vrs.iter().map(u32::to_string).collect();
        let kinds = vec!["dependent"; vrs.len()];
        x.empty(
            "InitialUnknown",
            &[
                ("valueReference", layout.exposed_vr(unknown).to_string()),
                ("dependencies", list.join(" ")),
                ("dependenciesKind", kinds.join(" ")),
            ],
        );
    }
    x.close("ModelStructure");
    x.close("fmiModelDescription");
    x.finish()
}

/// The FMI 3.0 names of an export's variables.
fn variable_names<E: Export>() -> Vec<&'static str> {
    let table = E::Model::variables();
    let layout = layout::<E>();
    layout
        .variables()
        .map(|(vr, kind)| match kind {
            Kind::Array { group, array, .. } => E::ARRAYS[group].arrays[array].name,
            Kind::Time => "time",
            _ => table[vr as usize].name,
        })
        .collect()
}

/// The terminals of an export whose variables exist.
pub fn terminals<E: Export>() -> Vec<&'static crate::Terminal> {
    let names = variable_names::<E>();
    E::TERMINALS.iter().filter(|t| names.contains(&t.variable)).collect()
}

/// `terminalsAndIcons/terminalsAndIcons.xml`: one terminal per signal of
/// [`Export::TERMINALS`] whose variable the model has.
pub fn terminals_and_icons<E: Export>() -> String {
    let mut x = Xml::new();
    x.open("fmiTerminalsAndIcons", &[("fmiVersion", "3.0".into())]);
    let terminals = terminals::<E>();
    if !terminals.is_empty() {
        x.open("Terminals", &[]);
        for t in terminals {
            x.open(
                "Terminal",
                &[("name", t.name.into()), ("matchingRule", "bus".into()), ("description", t.description.into())],
            );
            x.empty(
                "TerminalMemberVariable",
                &[("variableName", t.variable.into()), ("memberName", t.name.into()), ("variableKind", "signal".into())],
            );
            x.close("Terminal");
        }
        x.close("Terminals");
    }
    x.close("fmiTerminalsAndIcons");
    x.finish()
}

/// Write the files of an FMI 3.0 archive that are not the binary into `dir`:
/// `modelDescription.xml`, `documentation/index.html` (the FMI 2.0 archive's page)
/// and `terminalsAndIcons/terminalsAndIcons.xml`.
pub fn write_package_files<E: Export>(dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir.join("documentation"))?;
    std::fs::create_dir_all(dir.join("terminalsAndIcons"))?;
    std::fs::write(dir.join("modelDescription.xml"), model_description::<E>())?;
    std::fs::write(dir.join("documentation").join("index.html"), fmi2::model_description::documentation::<E::Model>())?;
    std::fs::write(dir.join("terminalsAndIcons").join("terminalsAndIcons.xml"), terminals_and_icons::<E>())
}
