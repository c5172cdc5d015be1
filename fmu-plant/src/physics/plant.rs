//! The assembled plant: the right-hand side, the reported outputs, and the equilibrium
//! the simulation starts from.
//!
//! **Equilibrium.** With the slide moving at a constant v and the piston following it
//! (v_p = v, v̇_p = 0), each block balances on its own, given p_L and x_p:
//!
//! * mechanics: the contact carries `F_c = A_p p_L + B_p v + F_f(v) − m_t g + F_es`, so
//!   the contact is compressed by `F_c / K` (clamped at 0: below the pressure that holds
//!   the cushion up against gravity, the slide cannot be in contact at rest);
//! * hydraulics: ṗ_1 = 0 needs `q_pump = A_p v − C_t p_L − q_relief + q_check`; with the
//!   ripple at its mean (1) the pump speed is `ω = 2π q_pump / D_p`;
//! * shaft: ω̇ = 0 needs `i_q = (D ω − (D_p/2π) p_L) / K_t`;
//! * motor: di_q/dt = 0 needs `U_q = R_s i_q + p_n ω ψ_f`;
//! * drive: with ω_ref = ω and i_q,ref = i_q both errors are zero, so the PI outputs are
//!   their integrators: `I_ω = i_q` and `I_i = U_q`.
//!
//! With the ripple on this is the equilibrium of the mean flow; the state then oscillates
//! around it at the ripple frequency.
//!
//! The plant starts from this balance at the profile's velocity at the start time,
//! v_slide(t_0), for every profile. A profile that is accelerating at t_0 (the slider
//! crank: −0.010 m/s² at its default 130°) is not at rest in this sense: the balance
//! leaves out m_t·a (3 N against a contact force of ≈ 1.8 kN), and the pressure starts
//! to follow the changing displaced flow from the first step on.

use std::f64::consts::TAU;

use super::drive::{
    back_emf, current_rate, drive_signals, drive_signals_with, pump_torque, shaft_acceleration,
};
use super::hydraulics::{
    Ripple, check_valve_flow, hydraulics_branches, pressure_rate, pump_flow, pump_flow_with,
    relief_flow,
};
use super::mechanics::{
    contact_force, contact_indicator, mechanics_branches, passive_force, piston_acceleration,
};
use super::params::{DriveGains, PlantParams};
use super::state::{Drive, PlantOutputs, PlantState};

/// Time derivative of every state: the full right-hand side of SPEC §2.
///
/// Allocation-free. Prepares the parameter-only constants on every call; a loop should
/// build one [`Rhs`] and call [`Rhs::eval`] instead.
pub fn derivatives(p: &PlantParams, s: &PlantState, d: &Drive) -> PlantState {
    Rhs::new(p).eval(s, d)
}

/// The right-hand side with what depends on the parameters alone (the drive gains, the
/// ripple's constants) evaluated once: recomputing them (two of the ripple's three sines,
/// the gains' divisions) was about a sixth of the cost of an evaluation.
#[derive(Clone, Debug)]
pub struct Rhs<'a> {
    p: &'a PlantParams,
    gains: DriveGains,
    ripple: Ripple,
}

impl<'a> Rhs<'a> {
    /// Prepares the right-hand side of the plant with parameters `p`.
    pub fn new(p: &'a PlantParams) -> Self {
        Self {
            p,
            gains: p.drive_gains(),
            ripple: Ripple::new(p.piston_count),
        }
    }

    /// The parameters this right-hand side was prepared for.
    pub fn params(&self) -> &'a PlantParams {
        self.p
    }

    /// Time derivative of every state at `s` under the inputs `d` (see [`derivatives`]).
    ///
    /// Always inlined: in the RK4 step the four evaluations then schedule together, about
    /// a tenth faster than a call each (measured).
    #[inline(always)]
    pub fn eval(&self, s: &PlantState, d: &Drive) -> PlantState {
        let p = self.p;
        let p_load = s.high_pressure - p.charge_pressure;
        let q_pump = pump_flow_with(p, &self.ripple, s.shaft_speed, s.shaft_angle);
        let drive = drive_signals_with(p, &self.gains, s, d.shaft_speed_ref);
        let f_c = contact_force(
            p,
            s.slide_position,
            s.piston_position,
            d.slide_velocity,
            s.piston_velocity,
        );
        PlantState {
            slide_position: d.slide_velocity,
            piston_position: s.piston_velocity,
            piston_velocity: piston_acceleration(
                p,
                f_c,
                s.piston_position,
                s.piston_velocity,
                p_load,
            ),
            high_pressure: pressure_rate(
                p,
                s.piston_position,
                s.piston_velocity,
                s.high_pressure,
                q_pump,
            ),
            shaft_speed: shaft_acceleration(p, s.q_current, s.shaft_speed, p_load),
            q_current: current_rate(p, drive.voltage, s.q_current, s.shaft_speed),
            shaft_angle: s.shaft_speed,
            speed_integral: drive.speed_integral_rate,
            current_integral: drive.current_integral_rate,
            mechanical_work: f_c * d.slide_velocity,
            electrical_energy: 1.5 * drive.voltage * s.q_current,
        }
    }

    /// The contact's event function at `s` with the slide moving at `slide_velocity`
    /// (see [`contact_indicator`]), m: positive exactly while the contact pushes.
    pub fn contact_indicator(&self, s: &PlantState, slide_velocity: f64) -> f64 {
        contact_indicator(
            self.p,
            s.slide_position,
            s.piston_position,
            slide_velocity,
            s.piston_velocity,
        )
    }
}

/// The discrete mode of the right-hand side at a state: one bit per branch it takes.
///
/// Within one mode the right-hand side is smooth and RK4 keeps its fourth order; across
/// a change of mode it drops to first order, which is where the integrator refines its
/// step (see [`integrate`](mod@super::integrate)). Bits 0–5 are the drive's
/// ([`DriveSignals::branches`](super::drive::DriveSignals::branches): speed and current PI
/// clamped high/low, integrator frozen), bits 6–9 the mechanics'
/// ([`mechanics_branches`]: contact, bottom/top end stop, stop force clamped), bits
/// 10–12 the hydraulics' ([`hydraulics_branches`]: relief open, check valve open, volume
/// floored).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Mode(u16);

impl Mode {
    /// Where the mechanics' bits start.
    pub const MECHANICS_SHIFT: u32 = 6;
    /// Where the hydraulics' bits start.
    pub const HYDRAULICS_SHIFT: u32 = 10;

    /// The raw bits.
    pub fn bits(self) -> u16 {
        self.0
    }

    /// The drive's branch bits: the speed PI's in bits 0–2, the current PI's in 3–5.
    pub fn drive(self) -> u8 {
        (self.0 & 0x3f) as u8
    }

    /// The mechanics' branch bits (see [`mechanics_branches`]).
    pub fn mechanics(self) -> u8 {
        ((self.0 >> Self::MECHANICS_SHIFT) & 0xf) as u8
    }

    /// Whether the contact pushes (the mechanics' contact bit).
    pub fn contact(self) -> bool {
        self.mechanics() & super::mechanics::CONTACT != 0
    }

    /// The hydraulics' branch bits (see [`hydraulics_branches`]).
    pub fn hydraulics(self) -> u8 {
        ((self.0 >> Self::HYDRAULICS_SHIFT) & 0x7) as u8
    }
}

impl Rhs<'_> {
    /// The discrete mode at state `s` under the speed command `omega_ref` (rad/s) with the
    /// slide moving at `slide_velocity` (m/s): the damped contact's clamp depends on it.
    pub fn mode(&self, s: &PlantState, omega_ref: f64, slide_velocity: f64) -> Mode {
        let p = self.p;
        let drive = drive_signals_with(p, &self.gains, s, omega_ref).branches;
        let mechanics = mechanics_branches(
            p,
            s.slide_position,
            s.piston_position,
            slide_velocity,
            s.piston_velocity,
        );
        let hydraulics = hydraulics_branches(p, s.piston_position, s.high_pressure);
        Mode(
            u16::from(drive)
                | (u16::from(mechanics) << Mode::MECHANICS_SHIFT)
                | (u16::from(hydraulics) << Mode::HYDRAULICS_SHIFT),
        )
    }
}

/// The signals the interface reports at state `s` under the inputs `d`.
///
/// Only `electrical_power` depends on an input (ω_ref, through the speed PI's
/// proportional path into U_q); everything else is a function of the state alone.
pub fn outputs(p: &PlantParams, s: &PlantState, d: &Drive) -> PlantOutputs {
    let p_load = s.high_pressure - p.charge_pressure;
    let drive = drive_signals(p, s, d.shaft_speed_ref);
    PlantOutputs {
        load_pressure: p_load,
        piston_position: s.piston_position,
        piston_velocity: s.piston_velocity,
        cushion_force: p.piston_area * p_load,
        contact_force: contact_force(
            p,
            s.slide_position,
            s.piston_position,
            d.slide_velocity,
            s.piston_velocity,
        ),
        shaft_speed: s.shaft_speed,
        motor_torque: p.torque_constant() * s.q_current,
        motor_current: s.q_current,
        pump_flow: pump_flow(p, s.shaft_speed, s.shaft_angle),
        electrical_power: 1.5 * drive.voltage * s.q_current,
        relief_flow: relief_flow(p, s.high_pressure),
        slide_position: s.slide_position,
        mechanical_work: s.mechanical_work,
        electrical_energy: s.electrical_energy,
    }
}

/// The steady state at slide velocity `slide_velocity` (m/s), load pressure
/// `load_pressure` (Pa) and piston position `piston_position` (m); see the module docs.
///
/// Slide and piston move together, so the contact's damper carries nothing and its
/// compression is the spring's alone. The shaft angle and both energies start at 0. The drive is assumed to be commanded ω_ref equal to the
/// returned `shaft_speed`. If the required current or voltage exceeds the drive's limits
/// the state is returned anyway: it is then not holdable and the plant will leave it.
pub fn equilibrium(
    p: &PlantParams,
    slide_velocity: f64,
    load_pressure: f64,
    piston_position: f64,
) -> PlantState {
    let v = slide_velocity;
    let p_1 = load_pressure + p.charge_pressure;
    let contact = -passive_force(p, piston_position, v, load_pressure);
    let compression = (contact / p.contact_stiffness).max(0.0);

    let q_pump = p.piston_area * v - p.leakage_coefficient * load_pressure - relief_flow(p, p_1)
        + check_valve_flow(p, p_1);
    let omega = TAU * q_pump / p.pump_displacement;
    let i_q = (p.shaft_damping * omega - pump_torque(p, load_pressure)) / p.torque_constant();
    let u_q = p.stator_resistance * i_q + back_emf(p, omega);

    PlantState {
        slide_position: piston_position + compression,
        piston_position,
        piston_velocity: v,
        high_pressure: p_1,
        shaft_speed: omega,
        q_current: i_q,
        shaft_angle: 0.0,
        speed_integral: i_q,
        current_integral: u_q,
        mechanical_work: 0.0,
        electrical_energy: 0.0,
    }
}

/// The start of a stroke from above (SPEC §6): the cushion at rest at `piston_position`
/// (m) with p_L = `load_pressure` (Pa), the slide `gap` (m) above the blank holder.
///
/// Pump, motor and drive take the values of [`equilibrium`] at rest (the pump turning just
/// fast enough to pass the leakage). The piston is at rest but not in balance unless
/// A_p p_L = m_t g: the smoothed friction lets it creep, which is what the cushion does
/// until a controller holds it.
pub fn at_rest(p: &PlantParams, load_pressure: f64, piston_position: f64, gap: f64) -> PlantState {
    PlantState {
        slide_position: piston_position - gap,
        ..equilibrium(p, 0.0, load_pressure, piston_position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parts of the equilibrium the drive must see: zero errors, so its outputs are
    /// its integrators and the shaft and motor rates vanish.
    #[test]
    fn equilibrium_drive_errors_vanish() {
        let p = PlantParams {
            ripple: false,
            ..PlantParams::default()
        };
        let s = equilibrium(&p, 0.02, 10e5, 0.02);
        let d = drive_signals(&p, &s, s.shaft_speed);
        assert!((d.current_ref - s.q_current).abs() < 1e-12);
        assert!((d.voltage - s.current_integral).abs() < 1e-9);
        assert!(shaft_acceleration(&p, s.q_current, s.shaft_speed, 10e5).abs() < 1e-9);
    }
}
