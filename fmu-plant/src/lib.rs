//! Pump-controlled hydraulic die cushion plant, exported as the FMI 2.0
//! Co-Simulation FMU `DieCushionPlant`.
//!
//! - [`physics`]: the equations of SPEC §2, nothing else.
//! - [`interface`]: the variable table and the glue from FMI calls to the physics.
//!
//! The FMI functions themselves come from the shared `fmi2` layer.

pub mod interface;
pub mod physics;

pub use interface::DieCushionPlant;

fmi2::export_fmi2!(DieCushionPlant);

/// The modelDescription.xml of this FMU.
pub fn model_description() -> String {
    fmi2::model_description::model_description::<DieCushionPlant>()
}

/// The documentation/index.html of this FMU.
pub fn documentation() -> String {
    fmi2::model_description::documentation::<DieCushionPlant>()
}
