//! The variable table: one declaration per variable drives both the get/set dispatch
//! and the generated modelDescription.xml.
//!
//! A variable's value reference is its index in the table. Real accessors read and
//! write SI values; the layer converts with the declared unit's factor, so a table
//! entry's `start`, `min` and `max` are in the interface unit (bar, rpm, …).

pub use crate::types::{BaseType, Causality, Initial, Variability};
use crate::units::{self, Unit};

/// An enumeration type: item `i` of `items` has the FMI value `i + 1`.
#[derive(Debug)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// (name, description) of each item.
    pub items: &'static [(&'static str, &'static str)],
}

impl EnumType {
    /// Whether `value` names an item.
    pub fn contains(&self, value: i32) -> bool {
        value >= 1 && (value as usize) <= self.items.len()
    }

    /// The values and their names, `1 = off, 2 = on`, for descriptions and messages.
    pub fn listing(&self) -> String {
        let items: Vec<String> = self.items.iter().enumerate().map(|(i, (n, _))| format!("{} = {n}", i + 1)).collect();
        items.join(", ")
    }

    /// The item's name, or `"?"`.
    pub fn item_name(&self, value: i32) -> &'static str {
        if self.contains(value) { self.items[value as usize - 1].0 } else { "?" }
    }
}

/// How to read and write a variable of a given FMI type.
pub enum Access<M> {
    Real {
        unit: &'static Unit,
        start: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64)>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
    },
    Boolean {
        start: Option<bool>,
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool)>,
    },
    /// Read and written through fmi2GetInteger/fmi2SetInteger.
    Enumeration {
        ty: &'static EnumType,
        start: Option<i32>,
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
    },
}

/// One row of a model's variable table.
pub struct Variable<M> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub access: Access<M>,
}

impl<M> Variable<M> {
    /// A fixed Real parameter with a start value in `unit`.
    pub const fn parameter(
        name: &'static str,
        unit: &'static Unit,
        start: f64,
        description: &'static str,
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            access: Access::Real { unit, start: Some(start), min: None, max: None, get, set: Some(set) },
        }
    }

    /// A continuous Real input with a start value (used until a master sets it).
    pub const fn input(
        name: &'static str,
        unit: &'static Unit,
        start: f64,
        description: &'static str,
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Input,
            variability: Variability::Continuous,
            access: Access::Real { unit, start: Some(start), min: None, max: None, get, set: Some(set) },
        }
    }

    /// A continuous Real output, calculated by the model.
    pub const fn output(
        name: &'static str,
        unit: &'static Unit,
        description: &'static str,
        get: fn(&M) -> f64,
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Output,
            variability: Variability::Continuous,
            access: Access::Real { unit, start: None, min: None, max: None, get, set: None },
        }
    }

    /// A fixed Integer parameter.
    pub const fn integer_parameter(
        name: &'static str,
        start: i32,
        description: &'static str,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            access: Access::Integer { start: Some(start), min: None, max: None, get, set: Some(set) },
        }
    }

    /// A discrete Integer output.
    pub const fn integer_output(name: &'static str, description: &'static str, get: fn(&M) -> i32) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Output,
            variability: Variability::Discrete,
            access: Access::Integer { start: None, min: None, max: None, get, set: None },
        }
    }

    /// A fixed Boolean parameter.
    pub const fn boolean_parameter(
        name: &'static str,
        start: bool,
        description: &'static str,
        get: fn(&M) -> bool,
        set: fn(&mut M, bool),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            access: Access::Boolean { start: Some(start), get, set: Some(set) },
        }
    }

    /// A fixed enumeration parameter.
    pub const fn enum_parameter(
        name: &'static str,
        ty: &'static EnumType,
        start: i32,
        description: &'static str,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            access: Access::Enumeration { ty, start: Some(start), get, set: Some(set) },
        }
    }

    /// The same variable, settable while the simulation runs (parameters only).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// The same variable, changing only at communication points.
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// The same Real variable with an admissible range, in its interface unit.
    pub const fn range(mut self, lo: f64, hi: f64) -> Self {
        if let Access::Real { min, max, .. } = &mut self.access {
            *min = Some(lo);
            *max = Some(hi);
        }
        self
    }

    /// The same Real variable with a lower bound only.
    pub const fn min(mut self, lo: f64) -> Self {
        if let Access::Real { min, .. } = &mut self.access {
            *min = Some(lo);
        }
        self
    }

    /// The same Integer variable with an admissible range.
    pub const fn integer_range(mut self, lo: i32, hi: i32) -> Self {
        if let Access::Integer { min, max, .. } = &mut self.access {
            *min = Some(lo);
            *max = Some(hi);
        }
        self
    }

    /// The FMI base type.
    pub fn base_type(&self) -> BaseType {
        match self.access {
            Access::Real { .. } => BaseType::Real,
            Access::Integer { .. } => BaseType::Integer,
            Access::Boolean { .. } => BaseType::Boolean,
            Access::Enumeration { .. } => BaseType::Enumeration,
        }
    }

    /// The interface unit of a Real variable (`1` for the dimensionless and non-Real).
    pub fn unit(&self) -> &'static Unit {
        match self.access {
            Access::Real { unit, .. } => unit,
            _ => &units::ONE,
        }
    }

    /// The `initial` attribute the standard implies for this causality/variability.
    pub fn initial(&self) -> Option<Initial> {
        match (self.causality, self.variability) {
            (Causality::Input, _) | (_, Variability::Constant) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }

    /// Whether the standard allows setting this variable in the given phase.
    pub fn settable(&self, running: bool) -> bool {
        let has_setter = match &self.access {
            Access::Real { set, .. } => set.is_some(),
            Access::Integer { set, .. } => set.is_some(),
            Access::Boolean { set, .. } => set.is_some(),
            Access::Enumeration { set, .. } => set.is_some(),
        };
        let by_causality = match self.causality {
            Causality::Input => true,
            Causality::Parameter => !running || self.variability == Variability::Tunable,
            _ => false,
        };
        has_setter && by_causality
    }

    /// `"name (vr N)"`, for messages.
    pub fn label(&self, vr: u32) -> String {
        format!("`{}` (value reference {vr})", self.name)
    }
}

/// The enumeration type of model `M`'s variable `name`, if it is an enumeration.
pub fn enumeration<M: crate::Model>(name: &str) -> Option<&'static EnumType> {
    M::variables().iter().find_map(|v| match v.access {
        Access::Enumeration { ty, .. } if v.name == name => Some(ty),
        _ => None,
    })
}

/// Consistency checks of a variable table that every model's tests run: unique
/// names, starts inside their ranges, a start value on every parameter and input,
/// no setter on outputs, and every setter/getter pair reading back what it wrote.
pub fn check_table<M: Default>(table: &[Variable<M>]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    for (vr, v) in table.iter().enumerate() {
        let label = v.label(vr as u32);
        if !names.insert(v.name) {
            return Err(format!("{label}: duplicate name"));
        }
        let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        let mut model = M::default();
        let (has_start, has_setter, reads_back) = match &v.access {
            Access::Real { unit, start, min, max, get, set } => {
                if let (Some(s), Some(lo)) = (start, min)
                    && s < lo
                {
                    return Err(format!("{label}: start {s} below min {lo}"));
                }
                if let (Some(s), Some(hi)) = (start, max)
                    && s > hi
                {
                    return Err(format!("{label}: start {s} above max {hi}"));
                }
                let back = match (start, set) {
                    (Some(s), Some(set)) => {
                        set(&mut model, s * unit.factor);
                        let got = get(&model) / unit.factor;
                        (got - s).abs() <= 1e-12 * s.abs().max(1e-300)
                    }
                    _ => true,
                };
                (start.is_some(), set.is_some(), back)
            }
            Access::Integer { start, get, set, .. } | Access::Enumeration { start, get, set, .. } => {
                (start.is_some(), set.is_some(), reads_back(&mut model, *start, *set, *get))
            }
            Access::Boolean { start, get, set } => (start.is_some(), set.is_some(), reads_back(&mut model, *start, *set, *get)),
        };
        if needs_start && !has_start {
            return Err(format!("{label}: a {} needs a start value", v.causality.as_str()));
        }
        if v.causality == Causality::Output && has_setter {
            return Err(format!("{label}: outputs are calculated, not set"));
        }
        if !reads_back {
            return Err(format!("{label}: the getter does not read back what the setter wrote"));
        }
    }
    Ok(())
}

/// Whether `get` returns the `start` that `set` wrote (true where either is missing).
fn reads_back<M, T: PartialEq + Copy>(model: &mut M, start: Option<T>, set: Option<fn(&mut M, T)>, get: fn(&M) -> T) -> bool {
    match (start, set) {
        (Some(s), Some(set)) => {
            set(model, s);
            get(model) == s
        }
        _ => true,
    }
}

/// Checks that every bound a model enforces on a Real or Integer parameter is declared
/// in its table, so that a tool reading the modelDescription can refuse a bad value
/// before a run. Each probe starts from the table's start values and sets one parameter:
///
/// * a value just outside a declared `min` or `max` must be refused by fmi2SetReal or
///   fmi2SetInteger;
/// * without a declared `min`, 0 and a large negative value (both in interface units)
///   must pass the model's validation and initialization (what
///   fmi2ExitInitializationMode runs), with the setter called directly. A strict `> 0`
///   is declared as `min = 0`, so 0 itself may still be refused where a `min` exists.
///
/// `relational` names the parameters whose only lower bound depends on another
/// parameter (e.g. `speed_max > speed_min`), which a static `min` cannot declare.
/// Returns every parameter that fails, one per line, with the value probed.
pub fn check_declared_bounds<M: crate::Model>(relational: &[&str]) -> Result<(), String> {
    let table = M::variables();
    let fresh = || {
        let sink: crate::instance::LogSink = Box::new(|_, _, _| {});
        crate::Instance::<M>::new("bounds", false, sink, crate::Context::default()).map_err(|e| e.message)
    };
    let mut problems = Vec::new();
    for (vr, v) in table.iter().enumerate() {
        if v.causality != Causality::Parameter || relational.contains(&v.name) {
            continue;
        }
        let vr = vr as u32;
        let (min, max, start) = match &v.access {
            Access::Real { min, max, start, set: Some(_), .. } => (*min, *max, start.unwrap_or(1.0)),
            Access::Integer { min, max, start, set: Some(_), .. } => {
                (min.map(f64::from), max.map(f64::from), f64::from(start.unwrap_or(1)))
            }
            _ => continue,
        };
        let is_real = v.base_type() == BaseType::Real;
        // Just outside a bound: a relative step for Reals, one for Integers.
        let nudge = |x: f64| if is_real { 1e-6 * x.abs().max(1e-200) } else { 1.0 };
        let outside = min.map(|lo| lo - nudge(lo)).into_iter().chain(max.map(|hi| hi + nudge(hi)));
        for x in outside {
            let mut instance = fresh()?;
            let refused =
                if is_real { instance.set_real(&[vr], &[x]).is_err() } else { instance.set_integer(&[vr], &[x as i32]).is_err() };
            if !refused {
                problems.push(format!("{} = {x}: outside its declared bounds, yet fmi2Set accepts it", v.name));
            }
        }
        if min.is_some() {
            continue;
        }
        for x in [0.0, -1e6 * start.abs().max(1.0)] {
            let mut instance = fresh()?;
            let model = instance.model_mut();
            match &v.access {
                Access::Real { unit, set: Some(set), .. } => set(model, x * unit.factor),
                Access::Integer { set: Some(set), .. } => set(model, x as i32),
                _ => unreachable!(),
            }
            if let Err(e) = model.validate().and_then(|()| model.initialize(0.0)) {
                problems.push(format!("{} = {x}: refused ({e}) but no min is declared", v.name));
            }
        }
    }
    if problems.is_empty() { Ok(()) } else { Err(problems.join("\n")) }
}
