//! The control algorithms of the die-cushion pressure controller (SPEC §3): physics and
//! numerics only, no FMI, no I/O.
//!
//! * [`model`](mod@model): the prediction model and its exact discretization;
//! * [`eso`](mod@eso): the extended state observer (position, velocity, pressure, disturbance);
//! * [`mpc`](mod@mpc): the incremental constrained MPC, a QP solved by the active-set
//!   solver or Clarabel;
//! * [`qp`](mod@qp): the dense dual active-set solver for the MPC's small QP;
//! * [`pid`](mod@pid): the PID baseline;
//! * [`controller`](mod@controller): one sample of any strategy, with the timing of the
//!   computation delay;
//! * [`reference`](mod@reference): the built-in pressure references and their preview;
//! * [`stroke`](mod@stroke): the stroke sequencer of SPEC §6 (standby, pre-acceleration,
//!   draw, lock, return) and its position loop;
//! * [`capacity`](mod@capacity): the warning when the pump at full speed loses the pressure.
//!
//! Units: SI inside, except pump speeds in rpm and, inside the MPC's cost, pressures in
//! bar (so that the weight ranges of SPEC §5 mean something).

pub mod capacity;
pub mod controller;
pub mod eso;
pub mod model;
pub mod mpc;
pub mod pid;
pub mod qp;
pub mod reference;
pub mod stroke;
#[cfg(test)]
mod test_rng;

pub use capacity::CapacityWatch;
pub use controller::{Command, Controller, ControllerParams, Estimates, Measurements, Strategy, TunedWeights};
pub use eso::{Eso, EsoParams};
pub use model::{Discrete, ModelParams, PA_PER_BAR, PressureCoefficients, discretize};
pub use mpc::{InputPenalty, Mpc, MpcInput, MpcOutput, MpcParams, QpSolver, SolverStatus};
pub use mpc::{ClarabelError, MpcError, ParamError};
pub use pid::{Pid, PidParams};
pub use reference::{ReferenceParams, ReferenceProfile};
pub use stroke::{Phase, Sequencer, StrokeParams};
