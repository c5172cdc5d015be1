//! The modelDescription.xml and the HTML documentation, generated from the
//! variable table. The output is deterministic (no timestamp), so it can be
//! committed and compared.

use std::collections::BTreeSet;
use std::io::Cursor;

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::logger::LOG_CATEGORIES;
use crate::units::{BASE_UNIT_NAMES, Unit};
use crate::variable::{Access, Causality, Variable};
use crate::{Model, guid};

/// The name of the tool written into `generationTool`.
pub const GENERATION_TOOL: &str = "die-cushion fmi2 export layer";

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
            ("generationTool", GENERATION_TOOL.into()),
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
        &[("startTime", number(e.start_time)), ("stopTime", number(e.stop_time)), ("stepSize", number(e.step_size))],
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
            attributes.push(("initial", initial.to_owned()));
        }
        x.open("ScalarVariable", &attributes);
        let (ty, type_attributes) = type_attributes(v);
        x.empty(ty, &type_attributes);
        x.close("ScalarVariable");
    }
    x.close("ModelVariables");

    // Indices are 1-based positions in ModelVariables. No output feeds through
    // from an input within a step, hence dependencies="" on every output; at
    // initialization the outputs may depend on every known, hence no list there.
    let outputs: Vec<usize> =
        M::variables().iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    x.open("ModelStructure", &[]);
    if !outputs.is_empty() {
        x.open("Outputs", &[]);
        for i in &outputs {
            x.empty("Unknown", &[("index", i.to_string()), ("dependencies", String::new())]);
        }
        x.close("Outputs");
        x.open("InitialUnknowns", &[]);
        for i in &outputs {
            x.empty("Unknown", &[("index", i.to_string())]);
        }
        x.close("InitialUnknowns");
    }
    x.close("ModelStructure");
    x.close("fmiModelDescription");

    let mut text = String::from_utf8(x.0.into_inner().into_inner()).expect("UTF-8 XML");
    text.push('\n');
    text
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
