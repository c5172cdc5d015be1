//! Die cushion pressure controller — PID, MPC and ESO-MPC (SPEC §3): the model of the FMU
//! `DieCushionController`, as a library with no C exports (the shell
//! `fmu-controller/fmi2` exports it).
//!
//! - [`control`]: the algorithms (prediction model, ESO, MPC with Clarabel, PID), nothing else.
//! - [`codes`]: the integer codes of the interface, shared with the tools.
//! - [`interface`]: the variable table and the sampled glue from FMI calls to the algorithms.

pub mod codes;
pub mod control;
pub mod interface;

pub use interface::DieCushionController;

/// The modelDescription.xml of this FMU.
pub fn model_description() -> String {
    fmi2::model_description::model_description::<DieCushionController>()
}

/// The documentation/index.html of this FMU.
pub fn documentation() -> String {
    fmi2::model_description::documentation::<DieCushionController>()
}
