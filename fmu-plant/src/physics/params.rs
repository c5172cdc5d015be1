//! Plant parameters: one flat struct of SI values whose `Default` is the table of
//! SPEC §2, plus the quantities derived from them (torque constant, drive gains).
//!
//! The servo drive's PI gains are not free parameters; they follow from the designed
//! loop bandwidths by pole placement on the idealised loops:
//!
//! * speed loop, with the current loop taken as ideal (`i_q = i_q,ref`), plant
//!   `J ω̇ = K_t i_q`: the PI `k_pω + k_iω/s` gives the characteristic polynomial
//!   `s² + (K_t k_pω / J) s + K_t k_iω / J`, which equals `s² + 2ζω_n s + ω_n²` for
//!   `k_pω = 2ζω_n J / K_t` and `k_iω = ω_n² J / K_t`;
//! * current loop, plant `1 / (L_q s + R_s)` (back-EMF treated as a disturbance): the PI
//!   zero `k_ii / k_pi = R_s / L_q` cancels the electrical pole, leaving the open loop
//!   `ω_c / s`, i.e. a first-order closed loop of bandwidth `ω_c`, for
//!   `k_pi = L_q ω_c` and `k_ii = R_s ω_c`.

use std::f64::consts::TAU;

/// Every physical parameter of the die-cushion plant, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParams {
    /// Effective piston area A_p (annulus of the double-rod cylinder), m².
    pub piston_area: f64,
    /// Cylinder stroke L, m.
    pub stroke: f64,
    /// Dead volume V_d of the high-pressure side (lines, pump, chamber at full stroke), m³.
    pub dead_volume: f64,
    /// Effective bulk modulus β_e of the oil including hose compliance, Pa.
    pub bulk_modulus: f64,
    /// Charge (boost) pressure p_c of the low side over tank, Pa.
    pub charge_pressure: f64,
    /// Cracking pressure p_relief of the relief valve, on p_1 over tank, Pa.
    pub relief_pressure: f64,
    /// Linearised flow gain K_r of the open relief valve, m³/(s·Pa).
    pub relief_gain: f64,
    /// Linearised flow gain K_cv of the anti-cavitation check valve, m³/(s·Pa).
    pub check_valve_gain: f64,
    /// Number of pump pistons N (sets the flow ripple).
    pub piston_count: u32,
    /// Pump displacement D_p, m³ per revolution.
    pub pump_displacement: f64,
    /// Total laminar leakage coefficient C_t (pump and cylinder), m³/(s·Pa).
    pub leakage_coefficient: f64,
    /// Motor pole pairs p_n.
    pub pole_pairs: u32,
    /// Permanent-magnet flux linkage ψ_f, Wb.
    pub flux_linkage: f64,
    /// Stator resistance R_s, Ω.
    pub stator_resistance: f64,
    /// q-axis inductance L_q, H.
    pub q_inductance: f64,
    /// Rotor inertia J of motor plus pump, kg·m².
    pub inertia: f64,
    /// Viscous shaft damping D, N·m·s/rad.
    pub shaft_damping: f64,
    /// Drive current limit i_max (on the q-axis current reference), A.
    pub current_limit: f64,
    /// Drive voltage limit U_max (on the q-axis voltage), V.
    pub voltage_limit: f64,
    /// Designed natural frequency ω_n of the speed loop, rad/s.
    pub speed_loop_bandwidth: f64,
    /// Designed damping ratio ζ of the speed loop, dimensionless.
    pub speed_loop_damping: f64,
    /// Designed bandwidth ω_c of the current loop, rad/s.
    pub current_loop_bandwidth: f64,
    /// Moving mass m_t of piston, rods and blank holder, kg.
    pub moving_mass: f64,
    /// Gravitational acceleration g (acts downward, the positive direction), m/s².
    pub gravity: f64,
    /// Stiffness K of the slide–blank-holder contact, N/m.
    pub contact_stiffness: f64,
    /// Damping c_c of the slide–blank-holder contact (Kelvin–Voigt, SPEC §6), N·s/m.
    pub contact_damping: f64,
    /// Viscous friction coefficient B_p of the piston, N·s/m.
    pub viscous_damping: f64,
    /// Stiffness K_es of the cylinder end stops, N/m.
    pub end_stop_stiffness: f64,
    /// Damping c_es of the cylinder end stops, N·s/m.
    pub end_stop_damping: f64,
    /// Coulomb (kinetic) friction force F_k, N.
    pub coulomb_friction: f64,
    /// Static (breakaway) friction force F_j, N.
    pub static_friction: f64,
    /// Stribeck velocity v_s, m/s.
    pub stribeck_velocity: f64,
    /// Stribeck exponent τ, dimensionless.
    pub stribeck_exponent: f64,
    /// Velocity scale v_ε of the tanh that smooths the friction sign, m/s.
    pub friction_smoothing_velocity: f64,
    /// Whether the pump's piston-count flow ripple is modelled (`false`: r(θ) ≡ 1).
    pub ripple: bool,
}

impl Default for PlantParams {
    fn default() -> Self {
        const BAR: f64 = 1e5;
        Self {
            piston_area: 3.436e-3,
            stroke: 0.20,
            dead_volume: 1.0e-4,
            bulk_modulus: 0.8e9,
            charge_pressure: 5.0 * BAR,
            relief_pressure: 250.0 * BAR,
            relief_gain: 2e-10,
            check_valve_gain: 2e-10,
            piston_count: 9,
            pump_displacement: 6.3e-6,
            leakage_coefficient: 5e-13,
            pole_pairs: 4,
            flux_linkage: 0.25,
            stator_resistance: 0.6,
            q_inductance: 8e-3,
            inertia: 4e-3,
            shaft_damping: 2e-3,
            current_limit: 42.0,
            voltage_limit: 311.0,
            speed_loop_bandwidth: TAU * 120.0,
            speed_loop_damping: 0.7,
            current_loop_bandwidth: TAU * 1000.0,
            moving_mass: 300.0,
            gravity: 9.81,
            contact_stiffness: 5e7,
            contact_damping: 5e4,
            viscous_damping: 3000.0,
            end_stop_stiffness: 1e9,
            end_stop_damping: 1e5,
            coulomb_friction: 1200.0,
            static_friction: 1500.0,
            stribeck_velocity: 0.008,
            stribeck_exponent: 2.0,
            friction_smoothing_velocity: 1e-3,
            ripple: true,
        }
    }
}

/// The four PI gains of the servo drive, derived from the loop bandwidths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveGains {
    /// Speed-loop proportional gain k_pω, A/(rad/s).
    pub speed_kp: f64,
    /// Speed-loop integral gain k_iω, A/rad.
    pub speed_ki: f64,
    /// Current-loop proportional gain k_pi, V/A.
    pub current_kp: f64,
    /// Current-loop integral gain k_ii, V/(A·s).
    pub current_ki: f64,
}

impl PlantParams {
    /// Motor torque constant K_t = 1.5 p_n ψ_f, N·m/A (amplitude-invariant dq frame, i_d = 0).
    pub fn torque_constant(&self) -> f64 {
        1.5 * f64::from(self.pole_pairs) * self.flux_linkage
    }

    /// Pump torque (and flow) per unit pressure and speed, D_p / 2π, m³/rad.
    pub fn displacement_per_radian(&self) -> f64 {
        self.pump_displacement / TAU
    }

    /// PI gains of the drive by pole placement (see the module docs).
    pub fn drive_gains(&self) -> DriveGains {
        let kt = self.torque_constant();
        let wn = self.speed_loop_bandwidth;
        let wc = self.current_loop_bandwidth;
        DriveGains {
            speed_kp: 2.0 * self.speed_loop_damping * wn * self.inertia / kt,
            speed_ki: wn * wn * self.inertia / kt,
            current_kp: self.q_inductance * wc,
            current_ki: self.stator_resistance * wc,
        }
    }

    /// Checks that the parameters describe a physical plant the integrator can run.
    ///
    /// The error message names the first offending field and its value.
    pub fn validate(&self) -> Result<(), String> {
        // Quantities that divide something or set a time scale must be strictly positive.
        let positive = [
            ("piston_area", self.piston_area),
            ("stroke", self.stroke),
            ("dead_volume", self.dead_volume),
            ("bulk_modulus", self.bulk_modulus),
            ("relief_pressure", self.relief_pressure),
            ("pump_displacement", self.pump_displacement),
            ("flux_linkage", self.flux_linkage),
            ("stator_resistance", self.stator_resistance),
            ("q_inductance", self.q_inductance),
            ("inertia", self.inertia),
            ("current_limit", self.current_limit),
            ("voltage_limit", self.voltage_limit),
            ("speed_loop_bandwidth", self.speed_loop_bandwidth),
            ("speed_loop_damping", self.speed_loop_damping),
            ("current_loop_bandwidth", self.current_loop_bandwidth),
            ("moving_mass", self.moving_mass),
            ("contact_stiffness", self.contact_stiffness),
            ("end_stop_stiffness", self.end_stop_stiffness),
            ("stribeck_velocity", self.stribeck_velocity),
            ("stribeck_exponent", self.stribeck_exponent),
            (
                "friction_smoothing_velocity",
                self.friction_smoothing_velocity,
            ),
        ];
        // Gains, losses and forces where zero means "absent" (no leakage, no relief valve, ...).
        let non_negative = [
            ("charge_pressure", self.charge_pressure),
            ("relief_gain", self.relief_gain),
            ("check_valve_gain", self.check_valve_gain),
            ("leakage_coefficient", self.leakage_coefficient),
            ("shaft_damping", self.shaft_damping),
            ("contact_damping", self.contact_damping),
            ("viscous_damping", self.viscous_damping),
            ("end_stop_damping", self.end_stop_damping),
            ("coulomb_friction", self.coulomb_friction),
            ("static_friction", self.static_friction),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {value}"));
            }
        }
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} must be finite and >= 0, got {value}"));
            }
        }
        // Gravity may be zero or negative (a horizontal or inverted test rig), but not NaN.
        if !self.gravity.is_finite() {
            return Err(format!("gravity must be finite, got {}", self.gravity));
        }
        if self.piston_count == 0 {
            return Err("piston_count must be >= 1, got 0".to_owned());
        }
        if self.pole_pairs == 0 {
            return Err("pole_pairs must be >= 1, got 0".to_owned());
        }
        if self.static_friction < self.coulomb_friction {
            return Err(format!(
                "static_friction ({}) must be >= coulomb_friction ({})",
                self.static_friction, self.coulomb_friction
            ));
        }
        // A relief valve that cracks below the charge pressure would be open at rest.
        if self.relief_pressure <= self.charge_pressure {
            return Err(format!(
                "relief_pressure ({}) must be > charge_pressure ({})",
                self.relief_pressure, self.charge_pressure
            ));
        }
        Ok(())
    }
}
