//! Closed loops of the controller and the plant's physics in one process, linked as the
//! ordinary libraries `fmu-controller` and `fmu-plant` are, with no FMI layer between:
//! faster to iterate on than the packaged FMUs, and a check of the algorithms alone.
//!
//! - [`plant_loop`]: E1 and E2 with the co-simulation timing (one sample of delay);
//! - [`scenarios`]: the press situations of the scenario suite;
//! - [`stroke`]: whole press strokes (SPEC §6) of the two FMI models, set by name;
//! - [`tuned`]: the controller configurations the FMU ships.
//!
//! The tests of this crate run them; the controller bench (here and in `tools/bench`)
//! replays their measurements.

pub mod plant_loop;
pub mod scenarios;
pub mod stroke;
pub mod tuned;
