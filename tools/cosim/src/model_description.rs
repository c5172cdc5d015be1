//! The parts of an FMI 2.0 or FMI 3.0 modelDescription.xml that a co-simulation
//! master needs: identity, the Co-Simulation capabilities, type definitions (for
//! enumeration item names and inherited units), the default experiment, and the
//! variable table.
//!
//! Both versions read into the same table, in FMI 2.0's vocabulary: an FMI 3.0
//! `<Float64>` is a Real, `<Int32>` an Integer, `<Boolean>`, `<String>` and
//! `<Enumeration>` keep their names (the instance reads and writes enumerations
//! with `fmi3GetInt64`/`fmi3SetInt64`), `instantiationToken` is kept as the GUID, and
//! `structuralParameter` counts as a parameter. FMI 3.0 variables of other types
//! (Float32, the other integer widths, Binary, Clock) and arrays are listed in
//! [`ModelDescription::unsupported`] with the reason, so that naming one fails with
//! that reason rather than with "no such variable".

use std::fmt;

use anyhow::{Context, Result, anyhow, bail};

// The standard's enumerations are fmi2's, the ones the FMUs write their XML from.
pub use fmi2::types::{BaseType as VariableKind, Causality, Initial, Variability};

use crate::xml::{self, Element};

/// A parsed modelDescription.xml.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion`, e.g. "2.0".
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (FMI 3.0), passed back when instantiating.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// The `<CoSimulation>` element.
    pub co_simulation: CoSimulation,
    /// `<DefaultExperiment>`, if present.
    pub default_experiment: Option<DefaultExperiment>,
    /// Enumeration types from `<TypeDefinitions>`.
    pub enumerations: Vec<EnumerationType>,
    /// `<ModelVariables>`, in document order (index + 1 is the XML's variable index
    /// in FMI 2.0), without those of [`Self::unsupported`].
    pub variables: Vec<ScalarVariable>,
    /// FMI 3.0 variables this master cannot read or write: (name, why).
    pub unsupported: Vec<(String, String)>,
}

/// The Co-Simulation capabilities of an FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct CoSimulation {
    /// Name of the shared library and prefix-free symbol set.
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
}

/// `<DefaultExperiment>`: every attribute is optional.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    /// `startTime` in s.
    pub start_time: Option<f64>,
    /// `stopTime` in s.
    pub stop_time: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `stepSize` in s.
    pub step_size: Option<f64>,
}

/// An enumeration `<SimpleType>`: item names and their integer values.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumerationType {
    /// Type name, as referenced by `declaredType`.
    pub name: String,
    /// (item name, value) in document order.
    pub items: Vec<(String, i32)>,
}

impl EnumerationType {
    /// The value of the item called `name`.
    pub fn value_of(&self, name: &str) -> Option<i32> {
        self.items.iter().find(|(n, _)| n == name).map(|&(_, v)| v)
    }
}

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// Unique name.
    pub name: String,
    /// Value reference, unique per base type.
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality` (default local).
    pub causality: Causality,
    /// `variability` (default continuous).
    pub variability: Variability,
    /// `initial`, when given.
    pub initial: Option<Initial>,
    /// The base type element: Real, Integer, Boolean, String or Enumeration.
    pub kind: VariableKind,
    /// `declaredType`, the name of a `<SimpleType>`.
    pub declared_type: Option<String>,
    /// Unit, from the variable or else from its declared type (Real only).
    pub unit: Option<String>,
    /// `start`, typed; enumerations hold their integer value.
    pub start: Option<Value>,
    /// `min` (Real, Integer, Enumeration).
    pub min: Option<f64>,
    /// `max` (Real, Integer, Enumeration).
    pub max: Option<f64>,
}

/// A variable value, typed by FMI base type (enumerations travel as `Integer`).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Real value.
    Real(f64),
    /// Integer or enumeration value.
    Integer(i32),
    /// Boolean value.
    Boolean(bool),
    /// String value.
    String(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
        }
    }
}

impl ModelDescription {
    /// Parse the text of a modelDescription.xml.
    pub fn parse(text: &str) -> Result<Self> {
        let root = xml::parse(text)?;
        if root.name != "fmiModelDescription" {
            bail!("root element is <{}>, not <fmiModelDescription>", root.name);
        }
        let fmi_version = root.required("fmiVersion")?.to_string();
        if fmi_version.starts_with("3.") {
            return parse_fmi3(&root, fmi_version);
        }
        if !fmi_version.starts_with("2.") {
            bail!("fmiVersion=\"{fmi_version}\": only FMI 2.0 and FMI 3.0 are supported");
        }
        let co_simulation = co_simulation(&root)?;
        let default_experiment = root
            .child(None, "DefaultExperiment")
            .map(|e| -> Result<_> {
                Ok(DefaultExperiment {
                    start_time: e.attr_f64("startTime")?,
                    stop_time: e.attr_f64("stopTime")?,
                    tolerance: e.attr_f64("tolerance")?,
                    step_size: e.attr_f64("stepSize")?,
                })
            })
            .transpose()?;

        let mut enumerations = Vec::new();
        // Units that variables inherit from their declared Real type.
        let mut real_type_units: Vec<(String, String)> = Vec::new();
        for simple_type in
            root.children_named(None, "TypeDefinitions").flat_map(|t| t.children_named(None, "SimpleType"))
        {
            let name = simple_type.required("name")?.to_string();
            if let Some(e) = simple_type.child(None, "Enumeration") {
                let items = e
                    .children_named(None, "Item")
                    .map(|item| -> Result<_> {
                        let value = item.required("value")?;
                        let value =
                            value.trim().parse().with_context(|| format!("enumeration {name}: bad value {value}"))?;
                        Ok((item.required("name")?.to_string(), value))
                    })
                    .collect::<Result<_>>()?;
                enumerations.push(EnumerationType { name, items });
            } else if let Some(unit) = simple_type.child(None, "Real").and_then(|r| r.attr("unit")) {
                real_type_units.push((name, unit.to_string()));
            }
        }

        let variables = root
            .child(None, "ModelVariables")
            .map(|mv| mv.children_named(None, "ScalarVariable").collect::<Vec<_>>())
            .unwrap_or_default()
            .into_iter()
            .map(|sv| {
                parse_variable(sv, &enumerations, &real_type_units)
                    .with_context(|| format!("variable \"{}\"", sv.attr("name").unwrap_or("?")))
            })
            .collect::<Result<Vec<_>>>()?;

        Ok(ModelDescription {
            fmi_version,
            model_name: root.required("modelName")?.to_string(),
            guid: root.required("guid")?.to_string(),
            description: root.attr("description").map(str::to_string),
            generation_tool: root.attr("generationTool").map(str::to_string),
            co_simulation,
            default_experiment,
            enumerations,
            variables,
            unsupported: Vec::new(),
        })
    }

    /// Whether this is an FMI 3.0 model description.
    pub fn is_fmi3(&self) -> bool {
        self.fmi_version.starts_with("3.")
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The variable called `name`, or an error that lists near matches.
    pub fn require_variable(&self, name: &str) -> Result<&ScalarVariable> {
        if let Some((_, why)) = self.unsupported.iter().find(|(n, _)| n == name) {
            bail!("{}'s variable \"{name}\" {why}, which this master does not read or write", self.model_name);
        }
        self.variable(name).ok_or_else(|| {
            let close: Vec<&str> = self
                .variables
                .iter()
                .map(|v| v.name.as_str())
                .filter(|n| n.contains(name) || name.contains(*n))
                .take(5)
                .collect();
            if close.is_empty() {
                anyhow!("{} has no variable \"{name}\"", self.model_name)
            } else {
                anyhow!("{} has no variable \"{name}\" (did you mean {}?)", self.model_name, close.join(", "))
            }
        })
    }

    /// The enumeration type called `name`.
    pub fn enumeration(&self, name: &str) -> Option<&EnumerationType> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// Variables with causality output, in document order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables.iter().filter(|v| v.causality == Causality::Output)
    }

    /// Parse `text` as a value for `variable`: a number, `true`/`false`, or for an
    /// enumeration either its integer value or an item name.
    pub fn parse_value(&self, variable: &ScalarVariable, text: &str) -> Result<Value> {
        let t = text.trim();
        let bad = || anyhow!("\"{text}\" is not a valid {:?} value for {}", variable.kind, variable.name);
        Ok(match variable.kind {
            VariableKind::Real => Value::Real(t.parse().map_err(|_| bad())?),
            VariableKind::Integer => Value::Integer(t.parse().map_err(|_| bad())?),
            VariableKind::Boolean => Value::Boolean(xml::parse_bool(t).ok_or_else(bad)?),
            VariableKind::String => Value::String(text.to_string()),
            VariableKind::Enumeration => match t.parse() {
                Ok(v) => Value::Integer(v),
                Err(_) => Value::Integer(self.enumeration_item(variable, t)?),
            },
        })
    }

    /// The integer value of enumeration item `item` for `variable`'s declared type.
    pub fn enumeration_item(&self, variable: &ScalarVariable, item: &str) -> Result<i32> {
        let ty = variable
            .declared_type
            .as_deref()
            .and_then(|t| self.enumeration(t))
            .ok_or_else(|| anyhow!("{} has no enumeration type to look up \"{item}\" in", variable.name))?;
        ty.value_of(item).ok_or_else(|| {
            let items: Vec<String> = ty.items.iter().map(|(n, v)| format!("{n}={v}")).collect();
            anyhow!("\"{item}\" is not an item of {} ({})", ty.name, items.join(", "))
        })
    }
}

fn parse_variable(
    sv: &Element,
    enumerations: &[EnumerationType],
    real_type_units: &[(String, String)],
) -> Result<ScalarVariable> {
    let name = sv.required("name")?.to_string();
    let value_reference = sv.required("valueReference")?.trim().parse().context("bad valueReference")?;
    let (kind, type_element) = VariableKind::ALL
        .iter()
        .find_map(|&kind| sv.child(None, kind.as_str()).map(|e| (kind, e)))
        .ok_or_else(|| anyhow!("no type element (Real, Integer, Boolean, String, Enumeration)"))?;
    let declared_type = type_element.attr("declaredType").map(str::to_string);
    let unit = type_element.attr("unit").map(str::to_string).or_else(|| {
        let declared = declared_type.as_deref()?;
        real_type_units.iter().find(|(n, _)| n == declared).map(|(_, u)| u.clone())
    });
    let start =
        type_element.attr("start").map(|s| start_value(kind, s, declared_type.as_deref(), enumerations)).transpose()?;
    Ok(ScalarVariable {
        name,
        value_reference,
        description: sv.attr("description").map(str::to_string),
        causality: sv.attr("causality").map_or(Ok(Causality::Local), str::parse)?,
        variability: sv.attr("variability").map_or(Ok(Variability::Continuous), str::parse)?,
        initial: sv.attr("initial").map(str::parse).transpose()?,
        kind,
        declared_type,
        unit,
        start,
        min: type_element.attr_f64("min")?,
        max: type_element.attr_f64("max")?,
    })
}

/// The `<CoSimulation>` element's capabilities (the same attributes in both versions).
fn co_simulation(root: &Element) -> Result<CoSimulation> {
    let cs = root
        .child(None, "CoSimulation")
        .ok_or_else(|| anyhow!("the FMU does not support Co-Simulation (no <CoSimulation> element)"))?;
    Ok(CoSimulation {
        model_identifier: cs.required("modelIdentifier")?.to_string(),
        can_handle_variable_communication_step_size: cs
            .attr_bool("canHandleVariableCommunicationStepSize")?
            .unwrap_or(false),
        can_be_instantiated_only_once_per_process: cs
            .attr_bool("canBeInstantiatedOnlyOncePerProcess")?
            .unwrap_or(false),
        needs_execution_tool: cs.attr_bool("needsExecutionTool")?.unwrap_or(false),
    })
}

/// The FMI 3.0 variable elements this master reads and writes, with the kind each
/// travels as.
const FMI3_KINDS: [(&str, VariableKind); 5] = [
    ("Float64", VariableKind::Real),
    ("Int32", VariableKind::Integer),
    ("Boolean", VariableKind::Boolean),
    ("String", VariableKind::String),
    ("Enumeration", VariableKind::Enumeration),
];

/// The FMI 3.0 variable elements this master does not read or write.
const FMI3_OTHER_TYPES: [&str; 11] =
    ["Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "Binary", "Clock", "Float16"];

fn parse_fmi3(root: &Element, fmi_version: String) -> Result<ModelDescription> {
    let co_simulation = co_simulation(root)?;
    let default_experiment = root
        .child(None, "DefaultExperiment")
        .map(|e| -> Result<_> {
            Ok(DefaultExperiment {
                start_time: e.attr_f64("startTime")?,
                stop_time: e.attr_f64("stopTime")?,
                tolerance: e.attr_f64("tolerance")?,
                step_size: e.attr_f64("stepSize")?,
            })
        })
        .transpose()?;
    let mut enumerations = Vec::new();
    let mut float_type_units: Vec<(String, String)> = Vec::new();
    for ty in root.children_named(None, "TypeDefinitions").flat_map(|t| t.children.iter()) {
        let name = ty.required("name")?.to_string();
        match ty.name.as_str() {
            "EnumerationType" => {
                let items = ty
                    .children_named(None, "Item")
                    .map(|item| -> Result<_> {
                        let value = item.required("value")?;
                        let value =
                            value.trim().parse().with_context(|| format!("enumeration {name}: bad value {value}"))?;
                        Ok((item.required("name")?.to_string(), value))
                    })
                    .collect::<Result<_>>()?;
                enumerations.push(EnumerationType { name, items });
            }
            "Float64Type" | "Float32Type" => {
                if let Some(unit) = ty.attr("unit") {
                    float_type_units.push((name, unit.to_string()));
                }
            }
            _ => {}
        }
    }
    let mut variables = Vec::new();
    let mut unsupported = Vec::new();
    for v in root.child(None, "ModelVariables").map(|mv| mv.children.as_slice()).unwrap_or_default() {
        let name = v.required("name")?.to_string();
        let Some(&(_, kind)) = FMI3_KINDS.iter().find(|(element, _)| v.name == *element) else {
            if FMI3_OTHER_TYPES.contains(&v.name.as_str()) {
                unsupported.push((name, format!("is of the FMI 3.0 type {}", v.name)));
                continue;
            }
            bail!("variable \"{name}\": <{}> is no FMI 3.0 variable type", v.name);
        };
        if v.child(None, "Dimension").is_some() {
            unsupported.push((name, format!("is an FMI 3.0 {} array", v.name)));
            continue;
        }
        let variable = parse_fmi3_variable(v, kind, &enumerations, &float_type_units)
            .with_context(|| format!("variable \"{name}\""))?;
        variables.push(variable);
    }
    Ok(ModelDescription {
        fmi_version,
        model_name: root.required("modelName")?.to_string(),
        guid: root.required("instantiationToken")?.to_string(),
        description: root.attr("description").map(str::to_string),
        generation_tool: root.attr("generationTool").map(str::to_string),
        co_simulation,
        default_experiment,
        enumerations,
        variables,
        unsupported,
    })
}

/// One scalar FMI 3.0 variable: the attributes FMI 2.0 puts on the type element sit
/// on the variable element itself.
fn parse_fmi3_variable(
    v: &Element,
    kind: VariableKind,
    enumerations: &[EnumerationType],
    float_type_units: &[(String, String)],
) -> Result<ScalarVariable> {
    let declared_type = v.attr("declaredType").map(str::to_string);
    let unit = v.attr("unit").map(str::to_string).or_else(|| {
        let declared = declared_type.as_deref()?;
        float_type_units.iter().find(|(n, _)| n == declared).map(|(_, u)| u.clone())
    });
    let start = match kind {
        // A String's start is a child element, `<Start value="…"/>`.
        VariableKind::String => {
            v.child(None, "Start").and_then(|s| s.attr("value")).map(|s| Value::String(s.to_string()))
        }
        _ => v.attr("start").map(|s| start_value(kind, s, declared_type.as_deref(), enumerations)).transpose()?,
    };
    let causality = match v.attr("causality") {
        // Set before initialization, as a fixed or tunable parameter is.
        Some("structuralParameter") => Causality::Parameter,
        Some(c) => c.parse()?,
        None => Causality::Local,
    };
    Ok(ScalarVariable {
        name: v.required("name")?.to_string(),
        value_reference: v.required("valueReference")?.trim().parse().context("bad valueReference")?,
        description: v.attr("description").map(str::to_string),
        causality,
        variability: v.attr("variability").map_or(Ok(Variability::Continuous), str::parse)?,
        initial: v.attr("initial").map(str::parse).transpose()?,
        kind,
        declared_type,
        unit,
        start,
        min: v.attr_f64("min")?,
        max: v.attr_f64("max")?,
    })
}

/// A `start` attribute as a value of `kind`.
fn start_value(
    kind: VariableKind,
    s: &str,
    declared_type: Option<&str>,
    enumerations: &[EnumerationType],
) -> Result<Value> {
    let t = s.trim();
    Ok(match kind {
        VariableKind::Real => Value::Real(t.parse().with_context(|| format!("bad start {s}"))?),
        VariableKind::Integer => Value::Integer(t.parse().with_context(|| format!("bad start {s}"))?),
        VariableKind::Enumeration => Value::Integer(match t.parse() {
            Ok(v) => v,
            // Not allowed by the schema, but some tools write the item name.
            Err(_) => declared_type
                .and_then(|d| enumerations.iter().find(|e| e.name == d))
                .and_then(|e| e.value_of(t))
                .ok_or_else(|| anyhow!("bad start {s}"))?,
        }),
        VariableKind::Boolean => Value::Boolean(xml::parse_bool(t).ok_or_else(|| anyhow!("bad start {s}"))?),
        VariableKind::String => Value::String(s.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{123}">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="off" value="1"/><Item name="on" value="2"/></Enumeration></SimpleType>
    <SimpleType name="Pressure"><Real unit="bar"/></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment stopTime="2" stepSize="1e-3"/>
  <ModelVariables>
    <ScalarVariable name="p" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real declaredType="Pressure"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="input"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="x"  valueReference="2"><Real start="0.5" min="0" max="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_identity_types_and_variables() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!((md.model_name.as_str(), md.guid.as_str()), ("M", "{123}"));
        assert_eq!(md.co_simulation.model_identifier, "m");
        assert!(md.co_simulation.can_handle_variable_communication_step_size);
        assert_eq!(md.default_experiment.as_ref().unwrap().step_size, Some(1e-3));
        let p = md.variable("p").unwrap();
        assert_eq!((p.causality, p.kind, p.unit.as_deref()), (Causality::Output, VariableKind::Real, Some("bar")));
        let mode = md.variable("mode").unwrap();
        assert_eq!(mode.start, Some(Value::Integer(2)));
        assert_eq!(md.parse_value(mode, "off").unwrap(), Value::Integer(1));
        assert_eq!(md.parse_value(mode, "2").unwrap(), Value::Integer(2));
        assert!(md.parse_value(mode, "dim").unwrap_err().to_string().contains("off=1, on=2"));
        let x = md.variable("x").unwrap();
        assert_eq!(
            (x.causality, x.variability, x.min, x.max),
            (Causality::Local, Variability::Continuous, Some(0.0), Some(1.0))
        );
        assert_eq!(md.variable("on").unwrap().start, Some(Value::Boolean(true)));
        assert_eq!(md.outputs().count(), 1);
    }

    #[test]
    fn refuses_what_it_cannot_run() {
        let me_only =
            XML.replace(r#"<CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true"/>"#, "");
        assert!(ModelDescription::parse(&me_only).unwrap_err().to_string().contains("Co-Simulation"));
        let fmi4 = XML.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="4.0""#);
        assert!(ModelDescription::parse(&fmi4).unwrap_err().to_string().contains("only FMI 2.0 and FMI 3.0"));
        // An FMI 3.0 file is read as one: FMI 2.0's <ScalarVariable> is not among its types.
        let fmi3 =
            XML.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#).replace(r#"guid="#, r#"instantiationToken="#);
        let e = format!("{:#}", ModelDescription::parse(&fmi3).unwrap_err());
        assert!(e.contains("<ScalarVariable> is no FMI 3.0 variable type"), "{e}");
        let no_token = XML3.replace("instantiationToken", "guid");
        assert!(ModelDescription::parse(&no_token).unwrap_err().to_string().contains("instantiationToken"));
    }

    const XML3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{abc}">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <Float64Type name="Pressure" unit="bar"/>
    <EnumerationType name="Mode"><Item name="off" value="1"/><Item name="on" value="2"/></EnumerationType>
  </TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="p" valueReference="1" causality="output" declaredType="Pressure"/>
    <Enumeration name="mode" valueReference="2" causality="parameter" variability="fixed" declaredType="Mode" start="2"/>
    <Int32 name="n" valueReference="3" causality="input" start="-4"/>
    <Boolean name="on" valueReference="4" causality="input" start="true"/>
    <String name="label" valueReference="5" causality="parameter" variability="fixed"><Start value="a b"/></String>
    <UInt64 name="points" valueReference="6" causality="structuralParameter" variability="fixed" start="2"/>
    <Float64 name="profile" valueReference="7" causality="parameter" variability="tunable" start="0 1"><Dimension valueReference="6"/></Float64>
    <Float64 name="x" valueReference="8" start="0.5" min="0" max="1"/>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_an_fmi3_model_description_into_the_same_table() {
        let md = ModelDescription::parse(XML3).unwrap();
        assert!(md.is_fmi3());
        assert_eq!((md.guid.as_str(), md.co_simulation.model_identifier.as_str()), ("{abc}", "m"));
        let p = md.variable("p").unwrap();
        assert_eq!((p.causality, p.kind, p.unit.as_deref()), (Causality::Output, VariableKind::Real, Some("bar")));
        let mode = md.variable("mode").unwrap();
        assert_eq!((mode.kind, mode.start.clone()), (VariableKind::Enumeration, Some(Value::Integer(2))));
        assert_eq!(md.parse_value(mode, "off").unwrap(), Value::Integer(1));
        assert_eq!(md.variable("n").unwrap().start, Some(Value::Integer(-4)));
        assert_eq!(md.variable("on").unwrap().start, Some(Value::Boolean(true)));
        assert_eq!(md.variable("label").unwrap().start, Some(Value::String("a b".into())));
        let x = md.variable("x").unwrap();
        assert_eq!(
            (x.value_reference, x.min, x.max, x.start.clone()),
            (8, Some(0.0), Some(1.0), Some(Value::Real(0.5)))
        );
        // What the master cannot carry is named with the reason, not "no such variable".
        let e = md.require_variable("profile").unwrap_err().to_string();
        assert!(e.contains("is an FMI 3.0 Float64 array"), "{e}");
        let e = md.require_variable("points").unwrap_err().to_string();
        assert!(e.contains("FMI 3.0 type UInt64"), "{e}");
        assert_eq!(md.outputs().count(), 1);
        let bad = XML3.replace("<Int32 name=\"n\"", "<Integer name=\"n\"").replace("</Int32>", "");
        assert!(ModelDescription::parse(&bad).unwrap_err().to_string().contains("no FMI 3.0 variable type"));
    }
}
