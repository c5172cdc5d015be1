//! How the fmi2 variable table appears in FMI 3.0: which value reference is a scalar,
//! an array, an array's size (a structural parameter) or the independent variable.
//!
//! Value references are the fmi2 ones (a table entry's index), so the two interfaces of
//! one model name a scalar by the same number. An array takes the value reference of
//! its first element; its other elements have none. `time`, which FMI 3.0 requires and
//! the table does not hold, takes the first value reference after the table.

use fmi2::variable::{Access, BaseType, Causality};
use fmi2::{Model, Variable};

use crate::Export;

/// What an FMI 3.0 value reference is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A table entry shown as one scalar: Real as Float64, Integer and enumeration as
    /// Int32, Boolean as Boolean.
    Scalar,
    /// The size of an array group: the table's Integer as a UInt64 structural parameter.
    Size {
        /// Its declared maximum, the arrays' capacity.
        max: usize,
    },
    /// The first element of an array, which stands for the whole array.
    Array {
        /// Index of its group in [`Export::ARRAYS`].
        group: usize,
        /// Index of the array in its group.
        array: usize,
        /// Table index of the group's size parameter.
        size: usize,
        /// Capacity: the table holds this many elements from here on.
        max: usize,
    },
    /// An array element after the first: no FMI 3.0 variable of its own.
    Hidden,
    /// The independent variable `time`.
    Time,
}

/// The FMI 3.0 type a value reference is read and written with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    /// fmi3Get/SetFloat64.
    Float64,
    /// fmi3Get/SetInt32.
    Int32,
    /// fmi3Get/SetUInt64.
    UInt64,
    /// fmi3Get/SetBoolean.
    Boolean,
}

impl Type {
    /// The element name in modelDescription.xml, also the `fmi3Get…` suffix.
    pub fn as_str(self) -> &'static str {
        match self {
            Type::Float64 => "Float64",
            Type::Int32 => "Int32",
            Type::UInt64 => "UInt64",
            Type::Boolean => "Boolean",
        }
    }
}

/// The FMI 3.0 view of a model's table, checked once per instance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    kinds: Vec<Kind>,
}

impl Layout {
    /// The layout of `E`, or why its array declarations do not fit its table.
    pub fn of<E: Export>() -> Result<Layout, String> {
        let table = E::Model::variables();
        let index = |name: &str| table.iter().position(|v| v.name == name);
        let mut kinds = vec![Kind::Scalar; table.len()];
        for (g, group) in E::ARRAYS.iter().enumerate() {
            // A group whose size parameter the table does not have (yet) is left out,
            // as terminals are: a shell declares it once, and it appears with the
            // model's parameter. A group whose size exists must fit exactly.
            let Some(size) = index(group.size) else { continue };
            let max = match &table[size].access {
                Access::Integer { min: Some(lo), max: Some(hi), set: Some(_), .. }
                    if *lo >= 0 && *hi >= 1 && table[size].causality == Causality::Parameter =>
                {
                    *hi as usize
                }
                _ => {
                    return Err(format!(
                        "array size `{}` must be an Integer parameter with a declared range 0..=max, max >= 1",
                        group.size
                    ));
                }
            };
            if kinds[size] != Kind::Scalar {
                return Err(format!("`{}` is already part of an array group", group.size));
            }
            kinds[size] = Kind::Size { max };
            for (a, array) in group.arrays.iter().enumerate() {
                if table.iter().any(|v| v.name == array.name) {
                    return Err(format!("array `{}` has the name of a table entry", array.name));
                }
                let first =
                    index(array.first).ok_or_else(|| format!("`{}` (first of `{}`) is not in the table", array.first, array.name))?;
                let elements = table.get(first..first + max).ok_or_else(|| {
                    format!("`{}` needs {max} entries from `{}`, the table ends before", array.name, array.first)
                })?;
                let head = &table[first];
                for (k, v) in elements.iter().enumerate() {
                    let same = v.base_type() == BaseType::Real
                        && v.causality == head.causality
                        && v.variability == head.variability
                        && v.unit().name == head.unit().name
                        && range(v) == range(head);
                    if !same {
                        return Err(format!(
                            "element {} of `{}` (`{}`) is not a Real of the first element's causality, variability, unit and range",
                            k + 1,
                            array.name,
                            v.name
                        ));
                    }
                    if kinds[first + k] != Kind::Scalar {
                        return Err(format!("`{}` belongs to two arrays, or is an array size", v.name));
                    }
                    kinds[first + k] = if k == 0 { Kind::Array { group: g, array: a, size, max } } else { Kind::Hidden };
                }
            }
        }
        kinds.push(Kind::Time);
        Ok(Layout { kinds })
    }

    /// What `vr` is; `None` when no FMI 3.0 variable has it.
    pub fn kind(&self, vr: u32) -> Option<Kind> {
        self.kinds.get(vr as usize).copied().filter(|k| *k != Kind::Hidden)
    }

    /// The value reference of `time`.
    pub fn time_vr(&self) -> u32 {
        (self.kinds.len() - 1) as u32
    }

    /// Every FMI 3.0 variable as (value reference, kind), in table order, `time` last.
    pub fn variables(&self) -> impl Iterator<Item = (u32, Kind)> + '_ {
        self.kinds.iter().enumerate().filter(|(_, k)| **k != Kind::Hidden).map(|(i, k)| (i as u32, *k))
    }

    /// The value reference that stands for table entry `index` in FMI 3.0: its own, or
    /// its array's for a hidden element.
    pub fn exposed_vr(&self, index: usize) -> u32 {
        let mut i = index;
        while self.kinds[i] == Kind::Hidden {
            i -= 1;
        }
        i as u32
    }

    /// The FMI 3.0 type of a variable of kind `kind` at table entry `vr`.
    pub fn type_of<M>(table: &[Variable<M>], vr: u32, kind: Kind) -> Type {
        match kind {
            Kind::Size { .. } => Type::UInt64,
            Kind::Array { .. } | Kind::Time | Kind::Hidden => Type::Float64,
            Kind::Scalar => match table[vr as usize].base_type() {
                BaseType::Real => Type::Float64,
                BaseType::Boolean => Type::Boolean,
                _ => Type::Int32,
            },
        }
    }

    /// The current length of an array whose size parameter is table entry `size`.
    pub fn length<M>(table: &[Variable<M>], model: &M, size: usize, max: usize) -> usize {
        match &table[size].access {
            Access::Integer { get, .. } => (get(model).max(0) as usize).min(max),
            _ => 0,
        }
    }
}

fn range<M>(v: &Variable<M>) -> (Option<u64>, Option<u64>) {
    match &v.access {
        Access::Real { min, max, .. } => (min.map(f64::to_bits), max.map(f64::to_bits)),
        _ => (None, None),
    }
}
