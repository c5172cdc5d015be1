//! Pump-controlled hydraulic die cushion plant: the model of the FMU `DieCushionPlant`,
//! as a library with no C exports (the shell `fmu-plant/fmi2` exports it).
//!
//! - [`physics`]: the equations of SPEC §2, nothing else.
//! - [`codes`]: the integer codes of the interface, shared with the tools.
//! - [`interface`]: the variable table and the glue from FMI calls to the physics.
//!
//! The FMI functions themselves come from the shared `fmi2` layer, through the shell.

pub mod codes;
pub mod interface;
pub mod physics;

pub use interface::DieCushionPlant;

/// The modelDescription.xml of this FMU.
pub fn model_description() -> String {
    fmi2::model_description::model_description::<DieCushionPlant>()
}

/// The documentation/index.html of this FMU.
pub fn documentation() -> String {
    fmi2::model_description::documentation::<DieCushionPlant>()
}
