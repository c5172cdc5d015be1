//! The FMI 3.0 Co-Simulation export layer of the die cushion FMUs, beside `fmi2`.
//!
//! It exports the same models: a shell crate declares an [`Export`] (the `fmi2::Model`
//! it wraps, the array groups and the terminals) and invokes [`export_fmi3!`], which
//! emits every FMI 3.0 function. The model side is the fmi2 crate's: the variable table,
//! get/set with unit conversion and range checks, validation and the sealed state
//! buffers all run through an inner [`fmi2::Instance`]; this crate adds the FMI 3.0
//! state machine ([`instance::CALL_SEQUENCE`]), the FMI 3.0 types, arrays over
//! consecutive table entries ([`layout`]) and the FMI 3.0 XML ([`model_description`]).
//!
//! `ffi.rs` is the only file with `unsafe` code and `extern "C"` functions; the
//! FMI 3.0 types it uses are in [`types`], which importers use too.

pub mod ffi;
pub mod instance;
pub mod layout;
pub mod model_description;
pub mod types;

pub use instance::{Call, Instance, State};
pub use layout::{Kind, Layout};

/// What a shell crate declares to export an `fmi2::Model` as an FMI 3.0 FMU. It is a
/// trait on a marker type of the shell, so that a shell can declare it for a model of
/// another crate.
pub trait Export: 'static {
    /// The model, with its variable table.
    type Model: fmi2::Model;

    /// Groups of consecutive Real table entries that FMI 3.0 shows as Float64 arrays;
    /// a group whose size parameter the table lacks is left out.
    const ARRAYS: &'static [ArrayGroup] = &[];

    /// Candidate terminals; the ones whose variable the model has go into
    /// `terminalsAndIcons.xml`, so a terminal appears once its variable exists.
    const TERMINALS: &'static [Terminal] = &[];
}

/// Arrays that share one size: a structural parameter of the model.
///
/// `size` names an Integer parameter of the table with a declared range `0..=max`;
/// FMI 3.0 shows it as a UInt64 with `causality="structuralParameter"` and
/// `variability="fixed"`, settable only in Configuration Mode. Each array covers `max`
/// consecutive Real entries of the table starting at its `first`; FMI 3.0 shows the
/// array under the value reference of `first` and hides the other entries. An array's
/// current length is the size parameter's value: get and set transfer that many
/// elements (the first ones), and the others keep their values.
#[derive(Debug)]
pub struct ArrayGroup {
    /// The Integer parameter that holds the arrays' length.
    pub size: &'static str,
    /// The arrays whose length it is.
    pub arrays: &'static [Array],
}

/// One Float64 array of an [`ArrayGroup`].
#[derive(Debug)]
pub struct Array {
    /// The array's FMI 3.0 name.
    pub name: &'static str,
    /// Its description.
    pub description: &'static str,
    /// The table entry of its first element; the others follow it.
    pub first: &'static str,
}

/// A terminal of `terminalsAndIcons.xml`: one signal, matched by its member name
/// between FMUs (`matchingRule="bus"`), so that a plant output and the controller
/// input of the same name connect.
#[derive(Debug)]
pub struct Terminal {
    /// The terminal's name, also the member name.
    pub name: &'static str,
    /// The FMI 3.0 name of the variable it carries.
    pub variable: &'static str,
    /// What the signal is.
    pub description: &'static str,
}

/// The `instantiationToken`: the fmi2 GUID of the model's table, mixed with the array
/// declarations, so that an FMI 3.0 modelDescription written before an array was
/// declared or renamed is refused at instantiation.
pub fn instantiation_token<E: Export>() -> String {
    let base = fmi2::guid::<E::Model>();
    if E::ARRAYS.is_empty() {
        return base;
    }
    let mut text = base.clone();
    for g in E::ARRAYS {
        text.push_str(g.size);
        for a in g.arrays {
            text.push_str(&format!("|{}:{}", a.name, a.first));
        }
    }
    let h = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3));
    // Keep the GUID's shape: replace its last 12 hex digits.
    format!("{}{:012x}}}", &base[..base.len() - 13], h & 0xffff_ffff_ffff)
}
