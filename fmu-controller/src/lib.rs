//! Die cushion pressure controller — PID, MPC and ESO-MPC (SPEC §3) — exported as the
//! FMI 2.0 Co-Simulation FMU `DieCushionController`.
//!
//! - [`control`]: the algorithms (prediction model, ESO, MPC with Clarabel, PID), nothing else.
//! - [`interface`]: the variable table and the sampled glue from FMI calls to the algorithms.

pub mod control;
pub mod interface;

pub use interface::DieCushionController;

fmi2::export_fmi2!(DieCushionController);

/// The modelDescription.xml of this FMU.
pub fn model_description() -> String {
    fmi2::model_description::model_description::<DieCushionController>()
}

/// The documentation/index.html of this FMU.
pub fn documentation() -> String {
    fmi2::model_description::documentation::<DieCushionController>()
}
