//! The FMI 2.0 Co-Simulation shell of `DieCushionPlant`: the C exports of the shared
//! `fmi2` layer over the model of the `fmu-plant` crate. It holds no model code, so the
//! model crate links into tools and tests like any library (two FMU shells could not
//! share one binary: both define `fmi2GetVersion` and the rest).

fmi2::export_fmi2!(fmu_plant::DieCushionPlant);
