//! A fixed-step FMI 2.0 Co-Simulation master.
//!
//! - [`Fmu`] unpacks an .fmu, parses its [`ModelDescription`] and opens its binary
//!   once; [`Instance`]s made from it free themselves on drop.
//! - [`ssp`] reads SSP 1.0 system descriptions (`.ssp` archives or bare `.ssd` files)
//!   and packs `.ssp` archives.
//! - [`System`] composes the instances of a system description and runs them with a
//!   fixed communication step, Jacobi-style, into a [`SimulationResult`] that writes
//!   CSV (fmpy's layout) and PNG plots.
//!
//! The FMI 2.0 types (C aliases, callback struct, function signatures, `Status`,
//! `Causality`, `Variability`) are the `fmi2` crate's, the ones the FMUs export with.
//! The modules build on each other one way: `ffi` and `logger` (over `fmi2::types`)
//! → `fmu` (loading) → `instance` (which adds [`Fmu::instantiate`]) → `master`.
//!
//! The only unsafe code is the FFI: [`ffi`] (symbol table), [`fmu`] (opening the
//! binary), [`instance`] (the calls) and the logger callback (`logger.c` + `logger.rs`).

pub mod ffi;
pub mod fmu;
pub mod instance;
mod logger;
pub mod master;
pub mod model_description;
pub mod plot;
pub mod result;
pub mod ssp;
mod xml;

pub use fmu::{Fmu, Platform};
pub use fmi2::types::Status;
pub use instance::{FmiError, Instance, InstanceOptions};
pub use logger::LogMessage;
pub use master::{LoadOptions, RunOptions, System};
pub use model_description::{Causality, ModelDescription, ScalarVariable, Value, Variability, VariableKind};
pub use result::SimulationResult;
pub use ssp::{SystemDescription, pack_ssp};
