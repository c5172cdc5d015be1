//! Physics of the pump-controlled hydraulic die cushion (SPEC §2). No FMI, no I/O, SI
//! units throughout; positions and velocities are positive downward, x = 0 is the
//! cushion's top position.
//!
//! A press slide (a velocity source) pushes the blank holder through a stiff contact.
//! The blank holder sits on a double-rod cylinder whose lower chamber (pressure p_1) is
//! connected through a fixed-displacement axial-piston pump to a low side held at the
//! charge pressure p_c; the cushion force is `A_p p_L` with `p_L = p_1 − p_c`. A servo
//! motor turns the pump under a cascaded speed/current PI drive: turning it faster lets
//! oil out and lets the cushion yield, slowing it builds pressure.
//!
//! State vector ([`PlantState`]): slide position x_s, piston position x_p and velocity
//! v_p, pressure p_1, shaft speed ω, q-current i_q, shaft angle θ and the two drive
//! integrators. The blocks, each with its equations in its module docs:
//!
//! * [`mechanics`](mod@mechanics): contact, moving mass, Stribeck friction, end stops;
//! * [`hydraulics`](mod@hydraulics): chamber pressure, pump flow with its piston ripple, relief and
//!   check valves;
//! * [`drive`](mod@drive): shaft, PMSM q-axis circuit, saturated cascaded PI with anti-windup;
//! * [`plant`](mod@plant): the assembled right-hand side, the outputs, the initial equilibrium;
//! * [`integrate`](mod@integrate): RK4 with sub-steps where the mode changes;
//! * [`slide`](mod@slide): the built-in slide motions (constant, sine, slider-crank, servo);
//! * [`sensors`](mod@sensors): counter-based Gaussian measurement noise.

pub mod drive;
pub mod hydraulics;
pub mod integrate;
pub mod mechanics;
pub mod params;
pub mod plant;
pub mod sensors;
pub mod slide;
pub mod state;

pub use hydraulics::ripple_factor;
pub use integrate::{
    DEFAULT_REFINEMENT, DEFAULT_SOLVER_STEP, EVENT_TOLERANCE, StepStats, integrate, integrate_profile,
    integrate_profile_refined, rk4_step,
};
pub use slide::{Crank, SlideProfile, SpeedChange};
pub use mechanics::{contact_force, contact_indicator, friction};
pub use params::{DriveGains, PlantParams};
pub use plant::{Mode, Rhs, at_rest, derivatives, equilibrium, outputs};
pub use sensors::gaussian_noise;
pub use state::{Drive, PlantOutputs, PlantState};

use std::f64::consts::PI;

/// Pascal per bar.
pub const PA_PER_BAR: f64 = 1e5;

/// Converts a speed in rpm to rad/s.
pub fn rpm_to_rad_per_s(rpm: f64) -> f64 {
    rpm * PI / 30.0
}

/// Converts a speed in rad/s to rpm.
pub fn rad_per_s_to_rpm(omega: f64) -> f64 {
    omega * 30.0 / PI
}
