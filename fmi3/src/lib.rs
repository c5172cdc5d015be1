//! The FMI 3.0 Co-Simulation export layer shared by the die cushion FMUs.
//!
//! [`types`] is the FMI 3.0 vocabulary (C aliases, callback and function types),
//! which importers use too.

pub mod types;
