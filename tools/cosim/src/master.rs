//! The fixed-step master: a [`System`] of FMU instances built from an SSP system
//! description, initialized together and stepped Jacobi-style.
//!
//! One run:
//! 1. (on every run after the first) `fmi2Reset` every instance;
//! 2. apply the SSP parameter values, then the user's overrides (after instantiation,
//!    before initialization, so they act as start values);
//! 3. `fmi2SetupExperiment(start, stop)`, enter initialization mode, propagate every
//!    connection until the values settle (at least twice, at most once per component
//!    plus one), exit initialization mode;
//! 4. at each communication point t_k = start + k·h (computed, never accumulated, so
//!    the grid does not drift): read every connected output, then set every connected
//!    input, record, then `fmi2DoStep(t_k, h)` on every instance. Every instance sees
//!    only values from t_k, so the order of components does not matter (Jacobi);
//! 5. terminate every instance.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

use crate::fmu::Fmu;
use crate::instance::{FmiError, Instance, InstanceOptions};
use crate::logger::LogMessage;
use crate::model_description::{Causality, ModelDescription, ScalarVariable, Value, VariableKind};
use crate::result::{Column, ColumnKind, SimulationResult};
use crate::ssp::{self, ParameterValue, SystemDescription};

/// How to build a [`System`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Folders searched, by file name, for FMUs whose SSD source does not exist.
    pub fmu_dirs: Vec<PathBuf>,
    /// Options for every instance.
    pub instance: InstanceOptions,
}

/// How to run a [`System`]; `None` takes the value from the system description.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Stop time in s.
    pub stop_time: Option<f64>,
    /// Communication step in s.
    pub step_size: Option<f64>,
    /// Columns to record, as `component.variable` (or a system connector's name);
    /// `None` records every output of every component.
    pub record: Option<Vec<String>>,
}

/// A variable of one component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct VarRef {
    component: usize,
    vr: u32,
    kind: VariableKind,
}

/// A resolved connection from an output to an input.
#[derive(Clone, Debug)]
struct Link {
    from: VarRef,
    to: VarRef,
    linear: Option<(f64, f64)>,
}

/// A component of a running system.
#[derive(Debug)]
struct Member {
    name: String,
    instance: Instance,
}

/// A composed system of FMU instances, ready to run.
#[derive(Debug)]
pub struct System {
    description: SystemDescription,
    members: Vec<Member>,
    links: Vec<Link>,
    /// System output connectors fed by a component output: extra recordable names.
    aliases: Vec<(String, VarRef)>,
    /// Parameter values from the SSD, then from [`System::set_parameter`], in order.
    parameters: Vec<(usize, String, Value)>,
    /// The SSD's parameter values alone, which [`System::clear_overrides`] returns to.
    described: Vec<(usize, String, Value)>,
    /// Whether the instances are fresh from fmi2Instantiate (else they need a reset).
    fresh: bool,
}

impl System {
    /// Load the system in an `.ssp` archive, `.ssd` file, or folder with `SystemStructure.ssd`.
    pub fn from_ssp(path: impl AsRef<Path>) -> Result<System> {
        Self::from_ssp_with(path, &LoadOptions::default())
    }

    /// [`System::from_ssp`] with options.
    pub fn from_ssp_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<System> {
        let path = path.as_ref();
        let description = SystemDescription::read(path)?;
        Self::from_description(description, options).with_context(|| format!("system {}", path.display()))
    }

    /// Load every FMU of `description` (each file once), instantiate every component,
    /// and check parameters and connections against the model descriptions.
    pub fn from_description(description: SystemDescription, options: &LoadOptions) -> Result<System> {
        if description.components.is_empty() {
            bail!("the system has no components");
        }
        let mut loaded: HashMap<PathBuf, Fmu> = HashMap::new();
        let mut members = Vec::new();
        for component in &description.components {
            let path = description.resolve_source(component, &options.fmu_dirs)?;
            let key = path.canonicalize().unwrap_or_else(|_| path.clone());
            // One load per file, shared by its instances; except for FMUs that allow
            // one instance per process: each of those gets its own unpacked copy,
            // which the dynamic loader treats as a separate library.
            let fmu = match loaded.get(&key) {
                Some(fmu) if !fmu.model().co_simulation.can_be_instantiated_only_once_per_process => fmu.clone(),
                _ => {
                    let fmu = Fmu::load(&path).with_context(|| format!("component \"{}\"", component.name))?;
                    loaded.insert(key, fmu.clone());
                    fmu
                }
            };
            let instance = fmu.instantiate_with(&component.name, &options.instance)?;
            members.push(Member { name: component.name.clone(), instance });
        }

        // Declared connectors must name variables of the right causality: other SSP
        // tools (fmpy.ssp) get and set every declared connector, whether connected or not.
        for (component, member) in description.components.iter().zip(&members) {
            for connector in &component.connectors {
                let v = member.instance.model().require_variable(&connector.name).with_context(|| {
                    format!("connector {}.{} of the system description", component.name, connector.name)
                })?;
                let expected = match connector.kind.as_str() {
                    "input" => Some(Causality::Input),
                    "output" => Some(Causality::Output),
                    _ => None,
                };
                if expected.is_some_and(|c| c != v.causality) {
                    bail!(
                        "connector {}.{} is declared as {} but the variable is {}",
                        component.name,
                        connector.name,
                        connector.kind,
                        v.causality
                    );
                }
            }
        }

        let mut parameters = Vec::new();
        for (i, component) in description.components.iter().enumerate() {
            let model = members[i].instance.model();
            for p in &component.parameters {
                let value = parameter_value(model, p)
                    .with_context(|| format!("parameter {}.{} of the system description", component.name, p.name))?;
                parameters.push((i, p.name.clone(), value));
            }
        }

        let mut links = Vec::new();
        let mut aliases = Vec::new();
        for c in &description.connections {
            let context = || format!("connection {} -> {}", c.start, c.end);
            let Some(start) = &c.start.element else {
                bail!("{}: inputs of the system itself have no source in a standalone run", context());
            };
            let from = resolve(&members, start, &c.start.connector).with_context(context)?;
            let from_var = variable(&members, start, &c.start.connector)?;
            if from_var.causality != Causality::Output {
                bail!("{}: {start}.{} is {}, not an output", context(), c.start.connector, from_var.causality);
            }
            let Some(end) = &c.end.element else {
                aliases.push((c.end.connector.clone(), from));
                continue;
            };
            let to = resolve(&members, end, &c.end.connector).with_context(context)?;
            let to_var = variable(&members, end, &c.end.connector)?;
            if to_var.causality != Causality::Input {
                bail!("{}: {end}.{} is {}, not an input", context(), c.end.connector, to_var.causality);
            }
            check_types(from.kind, to.kind, c.linear.is_some()).with_context(context)?;
            if links.iter().any(|l: &Link| l.to == to) {
                bail!("{}: {end}.{} is already connected", context(), c.end.connector);
            }
            links.push(Link { from, to, linear: c.linear });
        }

        Ok(System { description, members, links, aliases, described: parameters.clone(), parameters, fresh: true })
    }

    /// The system description this was built from.
    pub fn description(&self) -> &SystemDescription {
        &self.description
    }

    /// Component names, in order.
    pub fn component_names(&self) -> Vec<&str> {
        self.members.iter().map(|m| m.name.as_str()).collect()
    }

    /// The instance of component `name`, e.g. to read a variable after a run.
    pub fn instance_mut(&mut self, name: &str) -> Option<&mut Instance> {
        self.members.iter_mut().find(|m| m.name == name).map(|m| &mut m.instance)
    }

    /// Every message logged by every instance (most recent ones per instance).
    pub fn log(&self) -> Vec<LogMessage> {
        self.members.iter().flat_map(|m| m.instance.log()).collect()
    }

    /// Override a start value, `path` being `component.variable` and `text` a number,
    /// `true`/`false`, or an enumeration item name. Applied on every later run, after
    /// the SSD's parameter values; a later override of the same variable replaces it.
    pub fn set_parameter(&mut self, path: &str, text: &str) -> Result<()> {
        let (component, name) = self.split(path)?;
        let model = self.members[component].instance.model();
        let variable = model.require_variable(name)?;
        let value = model.parse_value(variable, text)?;
        self.override_value(component, name, value);
        Ok(())
    }

    /// Override a start value with a typed value (see [`System::set_parameter`]).
    pub fn set_value(&mut self, path: &str, value: Value) -> Result<()> {
        let (component, name) = self.split(path)?;
        self.members[component].instance.model().require_variable(name)?;
        self.override_value(component, name, value);
        Ok(())
    }

    /// Drop every override, so that the next run has the SSD's parameter values and the
    /// FMUs' start values again: a system reused for runs that set different variables
    /// would otherwise carry one run's settings into the next.
    pub fn clear_overrides(&mut self) {
        self.parameters.clone_from(&self.described);
    }

    /// Record an override, replacing an earlier one of the same variable, so that a
    /// system reused for many runs (a tuner) does not accumulate them.
    fn override_value(&mut self, component: usize, name: &str, value: Value) {
        match self.parameters.iter_mut().find(|(c, n, _)| *c == component && n == name) {
            Some(entry) => entry.2 = value,
            None => self.parameters.push((component, name.to_string(), value)),
        }
    }

    /// Split `component.variable` at the longest matching component name.
    fn split<'p>(&self, path: &'p str) -> Result<(usize, &'p str)> {
        self.members
            .iter()
            .enumerate()
            .filter_map(|(i, m)| Some((i, path.strip_prefix(m.name.as_str())?.strip_prefix('.')?, m.name.len())))
            .max_by_key(|&(_, _, len)| len)
            .map(|(i, rest, _)| (i, rest))
            .ok_or_else(|| {
                anyhow!(
                    "\"{path}\" does not start with a component name and a dot ({})",
                    self.component_names().join(", ")
                )
            })
    }

    /// The stop time, step and step count of a run.
    fn grid(&self, options: &RunOptions) -> Result<(f64, f64, f64, u64)> {
        let experiment = &self.description.experiment;
        let defaults: Vec<_> =
            self.members.iter().filter_map(|m| m.instance.model().default_experiment.clone()).collect();
        let start = experiment.start_time;
        let stop = options
            .stop_time
            .or(experiment.stop_time)
            .or_else(|| defaults.iter().filter_map(|d| d.stop_time).reduce(f64::min))
            .ok_or_else(|| anyhow!("no stop time: give one, or a DefaultExperiment stopTime"))?;
        let step = options
            .step_size
            .or(experiment.step_size)
            .or_else(|| defaults.iter().filter_map(|d| d.step_size).reduce(f64::min))
            .ok_or_else(|| {
                anyhow!("no communication step: give one, or the annotation type=\"{}\"", ssp::ANNOTATION_TYPE)
            })?;
        if !(step.is_finite() && step > 0.0) {
            bail!("the communication step must be positive, got {step}");
        }
        if !(stop.is_finite() && stop > start) {
            bail!("the stop time {stop} must be after the start time {start}");
        }
        let steps = ((stop - start) / step).round();
        if (steps * step - (stop - start)).abs() > 1e-9 * (stop - start).abs().max(1.0) {
            bail!("the run {start}..{stop} s is not a whole number of {step} s steps");
        }
        Ok((start, stop, step, steps as u64))
    }

    /// Initialize and run the system, recording the chosen columns at every
    /// communication point (the start included).
    pub fn run(&mut self, options: &RunOptions) -> Result<SimulationResult> {
        let (start, stop, step, steps) = self.grid(options)?;
        let (columns, recorded) = self.recording(options.record.as_deref())?;

        if !self.fresh {
            for m in &mut self.members {
                m.instance.reset()?;
            }
        }
        self.fresh = false;
        for (component, name, value) in &self.parameters {
            let m = &mut self.members[*component];
            m.instance.set(name, value).with_context(|| format!("setting {}.{name} = {value}", m.name))?;
        }
        for m in &mut self.members {
            m.instance.setup_experiment(None, start, Some(stop))?;
            m.instance.enter_initialization_mode()?;
        }

        let mut sources = Gather::new(self.members.len(), self.links.iter().map(|l| l.from));
        let mut targets = Scatter::new(self.members.len(), self.links.iter().map(|l| l.to));
        let mut records = Gather::new(self.members.len(), recorded.iter().copied());
        let mut link_values = vec![0.0; self.links.len()];
        let mut input_values = vec![0.0; self.links.len()];

        // Outputs computed during initialization feed the other components' inputs
        // before they leave initialization mode. One Jacobi pass hands on outputs that
        // were computed before the inputs they depend on arrived (a plant's initial pump
        // speed before an external slide velocity): pass again while any value changes,
        // at most once per component plus one (a chain without cycles is settled by then).
        let mut settled = link_values.clone();
        for pass in 0..=self.members.len() {
            self.propagate(&mut sources, &mut targets, &mut link_values, &mut input_values)
                .context("propagating connections during initialization")?;
            if pass > 0 && link_values.iter().zip(&settled).all(|(a, b)| a.to_bits() == b.to_bits()) {
                break;
            }
            settled.copy_from_slice(&link_values);
        }
        for m in &mut self.members {
            m.instance.exit_initialization_mode()?;
        }

        let mut result = SimulationResult::new(columns);
        result.rows.reserve(steps as usize + 1);
        for k in 0..=steps {
            let t = start + k as f64 * step;
            self.propagate(&mut sources, &mut targets, &mut link_values, &mut input_values)
                .with_context(|| format!("exchanging values at t = {t} s"))?;
            let mut row = vec![0.0; recorded.len() + 1];
            row[0] = t;
            records.read(&mut self.members, &mut row[1..]).with_context(|| format!("recording at t = {t} s"))?;
            result.rows.push(row);
            if k == steps {
                break;
            }
            for m in &mut self.members {
                m.instance.do_step(t, step).with_context(|| format!("step from t = {t} s, h = {step} s"))?;
            }
        }
        for m in &mut self.members {
            m.instance.terminate()?;
        }
        Ok(result)
    }

    /// Read every connected output, then set every connected input.
    fn propagate(
        &mut self,
        sources: &mut Gather,
        targets: &mut Scatter,
        link_values: &mut [f64],
        input_values: &mut [f64],
    ) -> Result<(), FmiError> {
        sources.read(&mut self.members, link_values)?;
        for ((input, &value), link) in input_values.iter_mut().zip(link_values.iter()).zip(&self.links) {
            *input = match link.linear {
                Some((factor, offset)) => factor * value + offset,
                None => value,
            };
        }
        targets.write(&mut self.members, input_values)
    }

    /// The columns to record and the variable behind each.
    fn recording(&self, record: Option<&[String]>) -> Result<(Vec<Column>, Vec<VarRef>)> {
        let names: Vec<String> = match record {
            Some(names) => names.to_vec(),
            None => self
                .members
                .iter()
                .flat_map(|m| m.instance.model().outputs().map(move |v| format!("{}.{}", m.name, v.name)))
                .chain(self.aliases.iter().map(|(n, _)| n.clone()))
                .collect(),
        };
        let mut columns = Vec::new();
        let mut refs = Vec::new();
        for name in names {
            let (r, unit) = match self.aliases.iter().find(|(n, _)| *n == name) {
                Some((_, r)) => (*r, None),
                None => {
                    let (component, variable) = self.split(&name)?;
                    let v = self.members[component].instance.model().require_variable(variable)?;
                    (VarRef { component, vr: v.value_reference, kind: v.kind }, v.unit.clone())
                }
            };
            let kind = match r.kind {
                VariableKind::Real => ColumnKind::Real,
                VariableKind::Integer | VariableKind::Enumeration => ColumnKind::Integer,
                VariableKind::Boolean => ColumnKind::Boolean,
                VariableKind::String => bail!("{name} is a String variable, which cannot be recorded"),
            };
            columns.push(Column { name, unit, kind });
            refs.push(r);
        }
        Ok((columns, refs))
    }
}

/// The typed value of an SSP parameter for the variable it names.
fn parameter_value(model: &ModelDescription, p: &ssp::Parameter) -> Result<Value> {
    let v = model.require_variable(&p.name)?;
    if let (Some(given), Some(declared)) = (&p.unit, &v.unit)
        && given != declared
    {
        bail!("the value is in {given} but the variable is in {declared}; unit conversion is not supported");
    }
    Ok(match (&p.value, v.kind) {
        (ParameterValue::Real(x), VariableKind::Real) => Value::Real(*x),
        (ParameterValue::Integer(i), VariableKind::Real) => Value::Real(f64::from(*i)),
        (ParameterValue::Integer(i), VariableKind::Integer | VariableKind::Enumeration) => Value::Integer(*i),
        (ParameterValue::Boolean(b), VariableKind::Boolean) => Value::Boolean(*b),
        (ParameterValue::Enumeration(item), VariableKind::Enumeration) => model.parse_value(v, item)?,
        (ParameterValue::String(s), VariableKind::String) => Value::String(s.clone()),
        (value, kind) => bail!("a {value:?} cannot be given to the {kind:?} variable {}", v.name),
    })
}

fn variable<'m>(members: &'m [Member], component: &str, name: &str) -> Result<&'m ScalarVariable> {
    let m = members.iter().find(|m| m.name == component).ok_or_else(|| anyhow!("no component \"{component}\""))?;
    m.instance.model().require_variable(name)
}

fn resolve(members: &[Member], component: &str, name: &str) -> Result<VarRef> {
    let index =
        members.iter().position(|m| m.name == component).ok_or_else(|| anyhow!("no component \"{component}\""))?;
    let v = variable(members, component, name)?;
    Ok(VarRef { component: index, vr: v.value_reference, kind: v.kind })
}

/// Which connections this master can carry: same kinds, or integers into reals.
fn check_types(from: VariableKind, to: VariableKind, transformed: bool) -> Result<()> {
    use VariableKind::*;
    let ok = match (from, to) {
        (String, _) | (_, String) => false,
        (Real, Real) | (Integer | Enumeration, Real) => true,
        (Integer | Enumeration, Integer | Enumeration) | (Boolean, Boolean) => !transformed,
        _ => false,
    };
    if !ok {
        bail!(
            "a {from:?} output cannot drive a {to:?} input{}",
            if transformed { " through a linear transformation" } else { "" }
        );
    }
    Ok(())
}

/// Value references of one component grouped by base type, each with the slot of a
/// shared `f64` array it belongs to, so one FMI call per type and component suffices.
#[derive(Debug, Default)]
struct Group {
    real: (Vec<u32>, Vec<usize>, Vec<f64>),
    integer: (Vec<u32>, Vec<usize>, Vec<i32>),
    boolean: (Vec<u32>, Vec<usize>, Vec<bool>),
}

impl Group {
    fn add(&mut self, slot: usize, r: VarRef) {
        match r.kind {
            VariableKind::Real => {
                self.real.0.push(r.vr);
                self.real.1.push(slot);
                self.real.2.push(0.0);
            }
            VariableKind::Integer | VariableKind::Enumeration => {
                self.integer.0.push(r.vr);
                self.integer.1.push(slot);
                self.integer.2.push(0);
            }
            VariableKind::Boolean => {
                self.boolean.0.push(r.vr);
                self.boolean.1.push(slot);
                self.boolean.2.push(false);
            }
            // Connections and recordings refuse String variables before this point.
            VariableKind::String => unreachable!("String variables are never gathered"),
        }
    }
}

fn groups(components: usize, refs: impl Iterator<Item = VarRef>) -> Vec<Group> {
    let mut groups: Vec<Group> = (0..components).map(|_| Group::default()).collect();
    for (slot, r) in refs.enumerate() {
        groups[r.component].add(slot, r);
    }
    groups
}

/// Reads a fixed set of variables into slots.
#[derive(Debug)]
struct Gather(Vec<Group>);

impl Gather {
    fn new(components: usize, refs: impl Iterator<Item = VarRef>) -> Self {
        Gather(groups(components, refs))
    }

    fn read(&mut self, members: &mut [Member], out: &mut [f64]) -> Result<(), FmiError> {
        for (g, m) in self.0.iter_mut().zip(members.iter_mut()) {
            if !g.real.0.is_empty() {
                m.instance.get_real(&g.real.0, &mut g.real.2)?;
                for (&slot, &v) in g.real.1.iter().zip(&g.real.2) {
                    out[slot] = v;
                }
            }
            if !g.integer.0.is_empty() {
                m.instance.get_integer(&g.integer.0, &mut g.integer.2)?;
                for (&slot, &v) in g.integer.1.iter().zip(&g.integer.2) {
                    out[slot] = f64::from(v);
                }
            }
            if !g.boolean.0.is_empty() {
                m.instance.get_boolean(&g.boolean.0, &mut g.boolean.2)?;
                for (&slot, &v) in g.boolean.1.iter().zip(&g.boolean.2) {
                    out[slot] = if v { 1.0 } else { 0.0 };
                }
            }
        }
        Ok(())
    }
}

/// Writes slots to a fixed set of variables.
#[derive(Debug)]
struct Scatter(Vec<Group>);

impl Scatter {
    fn new(components: usize, refs: impl Iterator<Item = VarRef>) -> Self {
        Scatter(groups(components, refs))
    }

    fn write(&mut self, members: &mut [Member], values: &[f64]) -> Result<(), FmiError> {
        for (g, m) in self.0.iter_mut().zip(members.iter_mut()) {
            if !g.real.0.is_empty() {
                for (&slot, v) in g.real.1.iter().zip(g.real.2.iter_mut()) {
                    *v = values[slot];
                }
                m.instance.set_real(&g.real.0, &g.real.2)?;
            }
            if !g.integer.0.is_empty() {
                for (&slot, v) in g.integer.1.iter().zip(g.integer.2.iter_mut()) {
                    // Integer inputs are fed only by integer outputs, so this is exact.
                    *v = values[slot].round() as i32;
                }
                m.instance.set_integer(&g.integer.0, &g.integer.2)?;
            }
            if !g.boolean.0.is_empty() {
                for (&slot, v) in g.boolean.1.iter().zip(g.boolean.2.iter_mut()) {
                    *v = values[slot] != 0.0;
                }
                m.instance.set_boolean(&g.boolean.0, &g.boolean.2)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connections_carry_matching_types_and_integers_into_reals() {
        use VariableKind::*;
        assert!(check_types(Real, Real, true).is_ok());
        assert!(check_types(Integer, Real, false).is_ok());
        assert!(check_types(Enumeration, Integer, false).is_ok());
        assert!(check_types(Boolean, Boolean, false).is_ok());
        assert!(check_types(Real, Integer, false).is_err());
        assert!(check_types(Boolean, Boolean, true).is_err());
        assert!(check_types(String, String, false).is_err());
    }

    #[test]
    fn the_time_grid_is_computed_not_accumulated() {
        // What accumulating t += h would give after 3000 steps of 1 ms, versus k·h.
        let h = 1e-3;
        let accumulated = (0..3000).fold(0.0, |t: f64, _| t + h);
        let computed = 3000.0 * h;
        assert_ne!(accumulated, 3.0);
        assert_eq!(computed, 3.0);
    }
}
