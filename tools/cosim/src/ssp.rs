//! Reading (a subset of) SSP 1.0 system descriptions, and packing `.ssp` archives.
//!
//! Supported:
//! - a `.ssp` archive (zip with `SystemStructure.ssd` and the FMUs under `resources/`),
//!   a bare `.ssd` file, or a directory holding `SystemStructure.ssd`; component
//!   sources are resolved relative to the `.ssd` (or the archive's root);
//! - one flat `ssd:System` of FMU components (`ssd:Component`, type
//!   `application/x-fmu-sharedlibrary`) with their `ssd:Connectors`;
//! - `ssd:Connections` between components, optionally with an
//!   `ssc:LinearTransformation`; an empty `startElement`/`endElement` names a
//!   connector of the system itself;
//! - `ssd:ParameterBindings` on components and on the system, with an inline
//!   `ssd:ParameterValues/ssv:ParameterSet` or a `source` `.ssv` file, and `prefix`;
//!   values `ssv:Real`, `ssv:Integer`, `ssv:Boolean`, `ssv:Enumeration` (item name),
//!   `ssv:String`;
//! - `ssd:DefaultExperiment` `startTime`/`stopTime`, and the communication step from
//!   the annotation [`ANNOTATION_TYPE`] (see [`Experiment`]), libcosim's
//!   [`OSP_ANNOTATION_TYPE`] or OMSimulator's [`OMS_ANNOTATION_TYPE`]; where several
//!   are given they must agree.
//!
//! Anything else that changes the meaning of a system (nested systems, parameter
//! mappings, signal dictionaries, other transformations) is refused with an error
//! rather than ignored. Elements are matched by namespace, not by prefix; but note that
//! libcosim's reader is prefix-based, so files meant for it must use the prefixes
//! `ssd`, `ssc`, `ssv` (and `osp`) and declare every namespace on the root element.

use std::fmt;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};

use crate::xml::{self, Element};

/// Namespace of SSP 1.0 system structure descriptions (`ssd`).
pub const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// Namespace of SSP 1.0 common elements (`ssc`).
pub const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// Namespace of SSP 1.0 parameter values (`ssv`).
pub const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// `ssc:Annotation` type of this master's settings: its one child element carries a
/// `stepSize` attribute (the communication step in s), e.g.
/// `<cosim:FixedStepMaster xmlns:cosim="urn:diecushion:cosim" stepSize="0.001"/>`.
pub const ANNOTATION_TYPE: &str = "org.diecushion.cosim";
/// Namespace of the child element of [`ANNOTATION_TYPE`] in the files this project ships.
pub const ANNOTATION_NAMESPACE: &str = "urn:diecushion:cosim";
/// libcosim's annotation type (`osp:Algorithm/osp:FixedStepAlgorithm baseStepSize`), read
/// for the communication step too.
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
/// OMSimulator's annotation type (`oms:SimulationInformation/oms:FixedStepMaster stepSize`
/// on the system), read for the communication step too.
pub const OMS_ANNOTATION_TYPE: &str = "org.openmodelica";
/// The file name of the system description inside an `.ssp` archive.
pub const SSD_FILE_NAME: &str = "SystemStructure.ssd";

/// A system description as read from an SSD.
#[derive(Clone, Debug)]
pub struct SystemDescription {
    /// `name` of `ssd:SystemStructureDescription`.
    pub name: String,
    /// `name` of the `ssd:System`.
    pub system_name: String,
    /// The system's own connectors.
    pub system_connectors: Vec<Connector>,
    /// FMU components, in document order.
    pub components: Vec<Component>,
    /// Connections, in document order.
    pub connections: Vec<Connection>,
    /// Start, stop and communication step.
    pub experiment: Experiment,
    /// Directory that component sources are relative to.
    base_dir: PathBuf,
    /// Keeps an unpacked `.ssp` on disk while the description is in use.
    _unpacked: Option<Arc<tempfile::TempDir>>,
}

/// Experiment settings: `ssd:DefaultExperiment` plus the step from the annotation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Experiment {
    /// `startTime` (default 0).
    pub start_time: f64,
    /// `stopTime`.
    pub stop_time: Option<f64>,
    /// Communication step, from the [`ANNOTATION_TYPE`], libcosim or OMSimulator annotation.
    pub step_size: Option<f64>,
}

/// An FMU component.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Element name, unique in the system.
    pub name: String,
    /// `source` as written (a path relative to the SSD).
    pub source: String,
    /// Declared connectors.
    pub connectors: Vec<Connector>,
    /// Parameter values from the component's and the system's bindings, in order.
    pub parameters: Vec<Parameter>,
}

impl Component {
    /// The connector called `name`.
    pub fn connector(&self, name: &str) -> Option<&Connector> {
        self.connectors.iter().find(|c| c.name == name)
    }
}

/// An `ssd:Connector`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connector {
    /// Name: the FMU variable name for a component connector.
    pub name: String,
    /// `kind`: input, output, parameter, calculatedParameter, inout.
    pub kind: String,
}

/// One parameter value for a component variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Variable name within the component.
    pub name: String,
    /// The value.
    pub value: ParameterValue,
    /// `unit` of an `ssv:Real`, if given.
    pub unit: Option<String>,
}

/// A typed parameter value as SSV writes it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterValue {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i32),
    /// `ssv:Boolean`.
    Boolean(bool),
    /// `ssv:Enumeration`: the item name.
    Enumeration(String),
    /// `ssv:String`.
    String(String),
}

/// One end of a connection.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Endpoint {
    /// Component name, or `None` for a connector of the system itself.
    pub element: Option<String>,
    /// Connector name.
    pub connector: String,
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.element {
            Some(e) => write!(f, "{e}.{}", self.connector),
            None => write!(f, "{}", self.connector),
        }
    }
}

/// An `ssd:Connection`.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Where the value comes from.
    pub start: Endpoint,
    /// Where it goes.
    pub end: Endpoint,
    /// `ssc:LinearTransformation` as (factor, offset): end = factor · start + offset.
    pub linear: Option<(f64, f64)>,
}

impl SystemDescription {
    /// Read a `.ssp` archive, a `.ssd` file, or a directory with `SystemStructure.ssd`.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let (ssd_path, unpacked) = if path.is_dir() {
            (path.join(SSD_FILE_NAME), None)
        } else if is_zip(path)? {
            let file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
            let mut archive = zip::ZipArchive::new(file).with_context(|| format!("{} is not a zip", path.display()))?;
            let dir = tempfile::Builder::new().prefix("cosim-ssp-").tempdir()?;
            archive.extract(dir.path()).with_context(|| format!("cannot unpack {}", path.display()))?;
            (dir.path().join(SSD_FILE_NAME), Some(Arc::new(dir)))
        } else {
            (path.to_path_buf(), None)
        };
        let text = std::fs::read_to_string(&ssd_path).with_context(|| format!("cannot read {}", ssd_path.display()))?;
        let base_dir = ssd_path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let mut description = Self::parse(&text, &base_dir).with_context(|| format!("in {}", path.display()))?;
        description._unpacked = unpacked;
        Ok(description)
    }

    /// Parse SSD text; `base_dir` is where sources (FMUs, `.ssv` files) are looked up.
    pub fn parse(text: &str, base_dir: &Path) -> Result<Self> {
        let root = xml::parse(text)?;
        if !root.is(Some(SSD), "SystemStructureDescription") {
            bail!(
                "the root element is <{}> in namespace {:?}, not ssd:SystemStructureDescription ({SSD})",
                root.name,
                root.namespace.as_deref().unwrap_or("none")
            );
        }
        let version = root.required("version")?;
        if !version.starts_with("1.") {
            bail!("SSD version {version} is not supported (SSP 1.x only)");
        }
        let system = root.child(Some(SSD), "System").ok_or_else(|| anyhow!("the SSD has no <ssd:System>"))?;
        let system_name = system.required("name")?.to_string();

        let mut components = Vec::new();
        if let Some(elements) = system.child(Some(SSD), "Elements") {
            for element in &elements.children {
                match element.name.as_str() {
                    "Component" => components.push(
                        read_component(element, base_dir)
                            .with_context(|| format!("component \"{}\"", element.attr("name").unwrap_or("?")))?,
                    ),
                    "System" => bail!("nested systems are not supported (\"{}\")", element.attr("name").unwrap_or("?")),
                    other => bail!("<ssd:{other}> in ssd:Elements is not supported"),
                }
            }
        }
        for (i, c) in components.iter().enumerate() {
            if components[..i].iter().any(|d| d.name == c.name) {
                bail!("two components are called \"{}\"", c.name);
            }
        }

        // System-level parameter sets address variables as "component.variable".
        for parameter in read_bindings(system, base_dir)? {
            let (component, variable) = parameter
                .name
                .split_once('.')
                .and_then(|(c, v)| Some((components.iter_mut().find(|x| x.name == c)?, v)))
                .ok_or_else(|| {
                    anyhow!("system parameter \"{}\" does not start with the name of a component", parameter.name)
                })?;
            component.parameters.push(Parameter { name: variable.to_string(), ..parameter });
        }

        let connections = system
            .child(Some(SSD), "Connections")
            .map(|c| c.children_named(Some(SSD), "Connection").map(read_connection).collect::<Result<Vec<_>>>())
            .transpose()?
            .unwrap_or_default();
        let system_connectors = read_connectors(system)?;
        for c in &connections {
            for end in [&c.start, &c.end] {
                check_endpoint(end, &components, &system_connectors)?;
            }
        }

        let experiment = read_experiment(&root, system)?;
        Ok(SystemDescription {
            name: root.required("name")?.to_string(),
            system_name,
            system_connectors,
            components,
            connections,
            experiment,
            base_dir: base_dir.to_path_buf(),
            _unpacked: None,
        })
    }

    /// The component called `name`.
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// The directory component sources are relative to.
    pub fn base_dir(&self) -> &Path {
        &self.base_dir
    }

    /// The .fmu file of `component`: its source relative to the SSD, or else a file of
    /// the same name in one of `fmu_dirs` (for running an experiment's bare .ssd against
    /// freshly built FMUs without copying them next to it).
    pub fn resolve_source(&self, component: &Component, fmu_dirs: &[PathBuf]) -> Result<PathBuf> {
        let relative = source_path(&component.source)?;
        let mut tried = vec![self.base_dir.join(&relative)];
        if let Some(file_name) = relative.file_name() {
            tried.extend(fmu_dirs.iter().map(|d| d.join(file_name)));
        }
        if let Some(found) = tried.iter().find(|p| p.is_file()) {
            return Ok(found.clone());
        }
        let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
        bail!(
            "the FMU of component \"{}\" (source \"{}\") was not found; tried {} (build it, or pass --fmu-dir)",
            component.name,
            component.source,
            tried.join(", ")
        )
    }
}

fn is_zip(path: &Path) -> Result<bool> {
    use std::io::Read as _;
    let mut magic = [0u8; 4];
    let mut file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    Ok(file.read_exact(&mut magic).is_ok() && magic == *b"PK\x03\x04")
}

/// A component `source` as a relative or absolute path; `file:` URIs are decoded.
fn source_path(source: &str) -> Result<PathBuf> {
    let Some(rest) = source.strip_prefix("file:") else {
        return Ok(PathBuf::from(source));
    };
    let rest = rest.strip_prefix("//localhost").or_else(|| rest.strip_prefix("//")).unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = rest.get(i + 1..i + 3).ok_or_else(|| anyhow!("bad escape in source \"{source}\""))?;
            out.push(u8::from_str_radix(hex, 16).with_context(|| format!("bad escape in source \"{source}\""))?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Ok(PathBuf::from(String::from_utf8(out).with_context(|| format!("source \"{source}\" is not UTF-8"))?))
}

fn read_component(element: &Element, base_dir: &Path) -> Result<Component> {
    let kind = element.attr("type").unwrap_or("application/x-fmu-sharedlibrary");
    if kind != "application/x-fmu-sharedlibrary" {
        bail!("component type {kind} is not supported (FMUs only)");
    }
    let parameters = read_bindings(element, base_dir)?;
    Ok(Component {
        name: element.required("name")?.to_string(),
        source: element.required("source")?.to_string(),
        connectors: read_connectors(element)?,
        parameters,
    })
}

fn read_connectors(element: &Element) -> Result<Vec<Connector>> {
    element
        .children_named(Some(SSD), "Connectors")
        .flat_map(|c| c.children_named(Some(SSD), "Connector"))
        .map(|c| Ok(Connector { name: c.required("name")?.to_string(), kind: c.required("kind")?.to_string() }))
        .collect()
}

/// The parameters of every `ssd:ParameterBinding` of `element`, prefix applied.
fn read_bindings(element: &Element, base_dir: &Path) -> Result<Vec<Parameter>> {
    let mut parameters = Vec::new();
    for binding in element
        .children_named(Some(SSD), "ParameterBindings")
        .flat_map(|b| b.children_named(Some(SSD), "ParameterBinding"))
    {
        let kind = binding.attr("type").unwrap_or("application/x-ssp-parameter-set");
        if kind != "application/x-ssp-parameter-set" {
            bail!("parameter binding type {kind} is not supported");
        }
        if binding.child(Some(SSD), "ParameterMapping").is_some() {
            bail!("parameter mappings are not supported");
        }
        let prefix = binding.attr("prefix").unwrap_or("");
        let set = match binding.attr("source") {
            Some(source) => {
                let path = base_dir.join(source_path(source)?);
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read parameter set {}", path.display()))?;
                let root = xml::parse(&text).with_context(|| format!("in {}", path.display()))?;
                if !root.is(Some(SSV), "ParameterSet") {
                    bail!("{} is not an ssv:ParameterSet", path.display());
                }
                read_parameter_set(&root).with_context(|| format!("in {}", path.display()))?
            }
            None => {
                match binding.child(Some(SSD), "ParameterValues").and_then(|v| v.child(Some(SSV), "ParameterSet")) {
                    Some(set) => read_parameter_set(set)?,
                    None => Vec::new(),
                }
            }
        };
        parameters.extend(set.into_iter().map(|p| Parameter { name: format!("{prefix}{}", p.name), ..p }));
    }
    Ok(parameters)
}

fn read_parameter_set(set: &Element) -> Result<Vec<Parameter>> {
    set.children_named(Some(SSV), "Parameters")
        .flat_map(|p| p.children_named(Some(SSV), "Parameter"))
        .map(|p| {
            let name = p.required("name")?.to_string();
            let typed = p
                .children
                .iter()
                .find(|c| c.namespace.as_deref() == Some(SSV))
                .ok_or_else(|| anyhow!("parameter \"{name}\" has no value element"))?;
            let text = typed.required("value").with_context(|| format!("parameter \"{name}\""))?;
            let bad = || anyhow!("parameter \"{name}\": \"{text}\" is not a valid ssv:{}", typed.name);
            let value = match typed.name.as_str() {
                "Real" => ParameterValue::Real(text.trim().parse().map_err(|_| bad())?),
                "Integer" => ParameterValue::Integer(text.trim().parse().map_err(|_| bad())?),
                "Boolean" => ParameterValue::Boolean(xml::parse_bool(text).ok_or_else(bad)?),
                "Enumeration" => ParameterValue::Enumeration(text.to_string()),
                "String" => ParameterValue::String(text.to_string()),
                other => bail!("parameter \"{name}\": ssv:{other} values are not supported"),
            };
            Ok(Parameter { name, value, unit: typed.attr("unit").map(str::to_string) })
        })
        .collect()
}

fn read_connection(c: &Element) -> Result<Connection> {
    let endpoint = |element: &str, connector: &str| -> Result<Endpoint> {
        Ok(Endpoint {
            element: c.attr(element).filter(|e| !e.is_empty()).map(str::to_string),
            connector: c.required(connector)?.to_string(),
        })
    };
    let mut linear = None;
    for t in &c.children {
        match t.name.as_str() {
            "LinearTransformation" => {
                linear = Some((t.attr_f64("factor")?.unwrap_or(1.0), t.attr_f64("offset")?.unwrap_or(0.0)));
            }
            "Annotations" | "ConnectionGeometry" => {}
            other => bail!("connection transformation <{other}> is not supported"),
        }
    }
    Ok(Connection {
        start: endpoint("startElement", "startConnector")?,
        end: endpoint("endElement", "endConnector")?,
        linear,
    })
}

/// SSP requires a connection's ends to be declared connectors; so do other tools
/// (libcosim), so a file that passes here is portable.
fn check_endpoint(end: &Endpoint, components: &[Component], system: &[Connector]) -> Result<()> {
    let declared = match &end.element {
        Some(name) => {
            let component = components
                .iter()
                .find(|c| &c.name == name)
                .ok_or_else(|| anyhow!("connection endpoint {end}: there is no component \"{name}\""))?;
            component.connector(&end.connector).is_some()
        }
        None => system.iter().any(|c| c.name == end.connector),
    };
    if !declared {
        bail!("connection endpoint {end}: connector \"{}\" is not declared in ssd:Connectors", end.connector);
    }
    Ok(())
}

fn read_experiment(root: &Element, system: &Element) -> Result<Experiment> {
    let default = root.child(Some(SSD), "DefaultExperiment");
    let mut experiment = Experiment {
        start_time: default.map(|d| d.attr_f64("startTime")).transpose()?.flatten().unwrap_or(0.0),
        stop_time: default.map(|d| d.attr_f64("stopTime")).transpose()?.flatten(),
        step_size: None,
    };
    // The step annotations belong in DefaultExperiment (ours, libcosim's) and on the
    // system (OMSimulator's); accept each in any of the three places, where hand-written
    // files sometimes put them.
    let annotations: Vec<&Element> = [default, Some(root), Some(system)]
        .into_iter()
        .flatten()
        .flat_map(|e| e.children_named(Some(SSD), "Annotations"))
        .flat_map(|a| a.children_named(Some(SSC), "Annotation"))
        .collect();
    let of_type = |kind: &'static str| annotations.iter().copied().filter(move |a| a.attr("type") == Some(kind));
    let mut steps: Vec<(&str, f64)> = Vec::new();
    let mut found = |source: &'static str, e: &Element, attribute: &str| -> Result<()> {
        if let Some(h) = e.attr_f64(attribute).with_context(|| format!("the {source} step annotation"))? {
            steps.push((source, h));
        }
        Ok(())
    };
    for e in of_type(ANNOTATION_TYPE).flat_map(|a| a.children.iter()).filter(|e| e.attr("stepSize").is_some()) {
        found(ANNOTATION_TYPE, e, "stepSize")?;
    }
    for e in of_type(OSP_ANNOTATION_TYPE)
        .flat_map(|a| a.children_named(None, "Algorithm"))
        .flat_map(|a| a.children_named(None, "FixedStepAlgorithm"))
    {
        found(OSP_ANNOTATION_TYPE, e, "baseStepSize")?;
    }
    // OMSimulator wraps its settings in oms:Annotations, or (older files) not.
    for e in of_type(OMS_ANNOTATION_TYPE)
        .flat_map(|a| a.children_named(None, "Annotations").chain(std::iter::once(a)))
        .flat_map(|a| a.children_named(None, "SimulationInformation"))
        .flat_map(|s| s.children_named(None, "FixedStepMaster"))
    {
        found(OMS_ANNOTATION_TYPE, e, "stepSize")?;
    }
    // Each tool reads only its own annotation, so annotations that disagree would make
    // the tools run different experiments from one file: refuse rather than pick one.
    if let Some(&(first, h)) = steps.first() {
        if let Some(&(other, g)) = steps.iter().find(|(_, g)| *g != h) {
            bail!("the communication step is {h} s in the {first} annotation but {g} s in the {other} annotation");
        }
        if !(h.is_finite() && h > 0.0) {
            bail!("the communication step {h} s must be positive");
        }
        experiment.step_size = Some(h);
    }
    Ok(experiment)
}

/// Build a `.ssp` archive at `out`: `ssd` becomes `SystemStructure.ssd`, each of `fmus`
/// goes to `resources/<file name>`, and `.ssv` files the SSD refers to are copied at
/// their relative paths. Every component's source must then resolve inside the archive.
pub fn pack_ssp(ssd: &Path, fmus: &[PathBuf], out: &Path) -> Result<()> {
    let text = std::fs::read_to_string(ssd).with_context(|| format!("cannot read {}", ssd.display()))?;
    let ssd_dir = ssd.parent().unwrap_or(Path::new("."));
    let description = SystemDescription::parse(&text, ssd_dir).with_context(|| format!("in {}", ssd.display()))?;

    let mut entries: Vec<(String, PathBuf)> = Vec::new();
    for fmu in fmus {
        let name = fmu.file_name().and_then(|n| n.to_str()).ok_or_else(|| anyhow!("bad FMU path {}", fmu.display()))?;
        entries.push((format!("resources/{name}"), fmu.clone()));
    }
    for component in &description.components {
        let wanted = source_path(&component.source)?;
        if !entries.iter().any(|(name, _)| Path::new(name) == wanted) {
            bail!(
                "component \"{}\" has source \"{}\", which none of the FMUs given ({}) provides",
                component.name,
                component.source,
                fmus.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
            );
        }
    }
    let root = xml::parse(&text)?;
    for source in binding_sources(&root) {
        entries.push((source.clone(), ssd_dir.join(&source)));
    }

    let file = File::create(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    // A fixed timestamp keeps archives byte-identical across rebuilds.
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    // FMUs are zip archives already: storing them saves time and costs nothing.
    let stored = deflated.compression_method(zip::CompressionMethod::Stored);
    zip.start_file(SSD_FILE_NAME, deflated)?;
    zip.write_all(text.as_bytes())?;
    for (name, path) in entries {
        let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        zip.start_file(name, if path.extension().is_some_and(|e| e == "fmu") { stored } else { deflated })?;
        zip.write_all(&bytes)?;
    }
    zip.finish().with_context(|| format!("cannot write {}", out.display()))?;
    Ok(())
}

/// `source` attributes of every parameter binding in the document.
fn binding_sources(e: &Element) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    if e.is(Some(SSD), "ParameterBinding") {
        out.extend(e.attr("source").map(str::to_string));
    }
    for c in &e.children {
        out.extend(binding_sources(c));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD_TEXT: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"
    xmlns:c="urn:diecushion:cosim" version="1.0" name="T">
  <ssd:System name="S">
    <ssd:Connectors><ssd:Connector name="out" kind="output"/></ssd:Connectors>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="sys"><ssv:Parameters>
        <ssv:Parameter name="b.gain"><ssv:Real value="2.5" unit="1"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="a"><ssv:Parameters>
            <ssv:Parameter name="n"><ssv:Integer value="3"/></ssv:Parameter>
            <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
            <ssv:Parameter name="mode"><ssv:Enumeration value="fast"/></ssv:Parameter>
            <ssv:Parameter name="label"><ssv:String value="x y"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/B.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"/><ssd:Connector name="y" kind="output"/></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">
        <ssc:LinearTransformation factor="2" offset="-1"/>
      </ssd:Connection>
      <ssd:Connection startElement="b" startConnector="y" endConnector="out"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.5" stopTime="3">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.001"/></osp:Algorithm></ssc:Annotation>
      <ssc:Annotation type="org.diecushion.cosim"><c:FixedStepMaster stepSize="1e-3"/></ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;

    #[test]
    fn reads_components_connections_parameters_and_experiment() {
        let d = SystemDescription::parse(SSD_TEXT, Path::new("/base")).unwrap();
        assert_eq!((d.name.as_str(), d.system_name.as_str()), ("T", "S"));
        assert_eq!(d.experiment, Experiment { start_time: 0.5, stop_time: Some(3.0), step_size: Some(1e-3) });
        let a = d.component("a").unwrap();
        assert_eq!(a.source, "resources/A.fmu");
        let values: Vec<_> = a.parameters.iter().map(|p| (p.name.as_str(), p.value.clone())).collect();
        assert_eq!(
            values,
            [
                ("n", ParameterValue::Integer(3)),
                ("on", ParameterValue::Boolean(true)),
                ("mode", ParameterValue::Enumeration("fast".into())),
                ("label", ParameterValue::String("x y".into())),
            ]
        );
        let b = d.component("b").unwrap();
        assert_eq!(
            b.parameters,
            [Parameter { name: "gain".into(), value: ParameterValue::Real(2.5), unit: Some("1".into()) }]
        );
        assert_eq!(d.connections.len(), 2);
        assert_eq!(d.connections[0].start.to_string(), "a.y");
        assert_eq!(d.connections[0].linear, Some((2.0, -1.0)));
        assert_eq!(d.connections[1].end, Endpoint { element: None, connector: "out".into() });
    }

    #[test]
    fn the_osp_step_is_a_fallback() {
        let text = SSD_TEXT
            .replace(r#"<c:FixedStepMaster stepSize="1e-3"/>"#, "")
            .replace(r#"baseStepSize="0.001""#, r#"baseStepSize="0.01""#);
        let d = SystemDescription::parse(&text, Path::new("/")).unwrap();
        assert_eq!(d.experiment.step_size, Some(0.01));
    }

    /// OMSimulator's annotation on the system, as the experiments carry it.
    const OMS_ANNOTATION: &str = r#"<ssd:Annotations><ssc:Annotation type="org.openmodelica">
        <oms:Annotations><oms:SimulationInformation>
          <oms:FixedStepMaster description="oms-ma" stepSize="0.002" relativeTolerance="0.0001"/>
        </oms:SimulationInformation></oms:Annotations>
      </ssc:Annotation></ssd:Annotations>
  </ssd:System>"#;

    fn with_oms_annotation(text: &str) -> String {
        text.replace("  </ssd:System>", OMS_ANNOTATION)
            .replace(r#"xmlns:c="urn:diecushion:cosim""#, r#"xmlns:c="urn:diecushion:cosim" xmlns:oms="urn:oms""#)
    }

    #[test]
    fn the_omsimulator_step_is_read_from_the_system() {
        let text = with_oms_annotation(SSD_TEXT)
            .replace(r#"<c:FixedStepMaster stepSize="1e-3"/>"#, "")
            .replace(r#"<osp:FixedStepAlgorithm baseStepSize="0.001"/>"#, "");
        let d = SystemDescription::parse(&text, Path::new("/")).unwrap();
        assert_eq!(d.experiment.step_size, Some(0.002));
    }

    #[test]
    fn step_annotations_that_disagree_are_an_error() {
        let err = SystemDescription::parse(&with_oms_annotation(SSD_TEXT), Path::new("/")).unwrap_err().to_string();
        assert!(err.contains("0.001 s") && err.contains("0.002 s") && err.contains("org.openmodelica"), "{err}");
        let text = SSD_TEXT.replace(r#"baseStepSize="0.001""#, r#"baseStepSize="0.01""#);
        let err = SystemDescription::parse(&text, Path::new("/")).unwrap_err().to_string();
        assert!(err.contains("com.opensimulationplatform"), "{err}");
    }

    #[test]
    fn one_parameter_set_name_for_every_component_as_the_experiments_write_it() {
        // The experiments' shape: each component carries one inline set, all named after
        // the system (what Ecos applies by name), and OMSimulator's annotation agrees.
        let text = with_oms_annotation(SSD_TEXT)
            .replace(r#"stepSize="0.002""#, r#"stepSize="0.001""#)
            .replace(r#"name="a"><ssv:Parameters>"#, r#"name="S"><ssv:Parameters>"#)
            .replace(
                r#"<ssd:Connector name="u" kind="input"/><ssd:Connector name="y" kind="output"/></ssd:Connectors>"#,
                r#"<ssd:Connector name="u" kind="input"/><ssd:Connector name="y" kind="output"/></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="S"><ssv:Parameters>
            <ssv:Parameter name="k"><ssv:Real value="-4"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#,
            );
        let d = SystemDescription::parse(&text, Path::new("/")).unwrap();
        assert_eq!(d.experiment.step_size, Some(0.001));
        assert_eq!(d.component("a").unwrap().parameters.len(), 4);
        let b = &d.component("b").unwrap().parameters;
        let b: Vec<_> = b.iter().map(|p| (p.name.as_str(), p.value.clone())).collect();
        assert_eq!(b, [("k", ParameterValue::Real(-4.0)), ("gain", ParameterValue::Real(2.5))]);
    }

    #[test]
    fn undeclared_connectors_and_unknown_components_are_errors() {
        let text = SSD_TEXT.replace(r#"endConnector="u""#, r#"endConnector="v""#);
        let err = SystemDescription::parse(&text, Path::new("/")).unwrap_err();
        assert!(err.to_string().contains("b.v"), "{err}");
        let text = SSD_TEXT.replace(r#"name="b.gain""#, r#"name="c.gain""#);
        assert!(SystemDescription::parse(&text, Path::new("/")).is_err());
    }

    #[test]
    fn sources_may_be_file_uris() {
        assert_eq!(source_path("file:///a%20b/c.fmu").unwrap(), PathBuf::from("/a b/c.fmu"));
        assert_eq!(source_path("resources/x.fmu").unwrap(), PathBuf::from("resources/x.fmu"));
    }
}
