//! The plant's state vector, its inputs over a step, and the signals it reports.

/// The nine continuous states of the plant and its two energy integrals, SI.
///
/// [`derivatives`](super::derivatives) returns the same struct holding the time derivative
/// of each field (m/s, m/s², Pa/s, rad/s², A/s, A/s, V/s, W, W). The energies are
/// integrated by the same RK4 as the physics, so they are exact to its order and saved
/// with the FMU state; nothing in the dynamics reads them.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlantState {
    /// Slide position x_s (positive downward), m.
    pub slide_position: f64,
    /// Piston position x_p (0 = top of stroke, positive downward), m.
    pub piston_position: f64,
    /// Piston velocity v_p, m/s.
    pub piston_velocity: f64,
    /// High-side pressure p_1 over tank, Pa.
    pub high_pressure: f64,
    /// Pump shaft speed ω (positive = releasing oil), rad/s.
    pub shaft_speed: f64,
    /// Motor q-axis current i_q, A.
    pub q_current: f64,
    /// Pump shaft angle θ, rad; kept in [0, 2π) between steps.
    pub shaft_angle: f64,
    /// Speed-PI integrator state ∫ k_iω (ω_ref − ω) dt, in A (a current reference).
    pub speed_integral: f64,
    /// Current-PI integrator state ∫ k_ii (i_q,ref − i_q) dt, in V (a voltage).
    pub current_integral: f64,
    /// Mechanical work the slide did on the cushion, ∫ F_c v_s dt, J.
    pub mechanical_work: f64,
    /// Electrical energy into the motor, ∫ P_el dt (negative = returned), J.
    pub electrical_energy: f64,
}

impl PlantState {
    /// Number of fields, the length of [`to_array`](Self::to_array).
    pub const LEN: usize = 11;

    /// The fields in declaration order, for the integrator's arithmetic and saved states.
    pub fn to_array(&self) -> [f64; Self::LEN] {
        [
            self.slide_position,
            self.piston_position,
            self.piston_velocity,
            self.high_pressure,
            self.shaft_speed,
            self.q_current,
            self.shaft_angle,
            self.speed_integral,
            self.current_integral,
            self.mechanical_work,
            self.electrical_energy,
        ]
    }

    /// Inverse of [`to_array`](Self::to_array).
    pub fn from_array(a: [f64; Self::LEN]) -> Self {
        let [
            slide_position,
            piston_position,
            piston_velocity,
            high_pressure,
            shaft_speed,
            q_current,
            shaft_angle,
            speed_integral,
            current_integral,
            mechanical_work,
            electrical_energy,
        ] = a;
        PlantState {
            slide_position,
            piston_position,
            piston_velocity,
            high_pressure,
            shaft_speed,
            q_current,
            shaft_angle,
            speed_integral,
            current_integral,
            mechanical_work,
            electrical_energy,
        }
    }
}

/// The plant's inputs, held constant over one call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Pump speed command ω_ref to the servo drive, rad/s.
    pub shaft_speed_ref: f64,
    /// Press slide velocity v_slide (positive downward), m/s.
    pub slide_velocity: f64,
}

/// Everything the interface reports, SI.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlantOutputs {
    /// Load pressure p_L = p_1 − p_c, Pa.
    pub load_pressure: f64,
    /// Piston position x_p, m.
    pub piston_position: f64,
    /// Piston velocity v_p, m/s.
    pub piston_velocity: f64,
    /// Blank-holder force A_p p_L, N.
    pub cushion_force: f64,
    /// Slide–cushion contact force max(0, K δ + c_c δ̇) for δ = x_s − x_p > 0, else 0, N;
    /// 0 when the slide has lost contact (the contact cannot pull).
    pub contact_force: f64,
    /// Pump shaft speed ω, rad/s.
    pub shaft_speed: f64,
    /// Electromagnetic motor torque K_t i_q (negative = braking/regenerating), N·m.
    pub motor_torque: f64,
    /// Motor q-axis current i_q, A.
    pub motor_current: f64,
    /// Pump flow out of the high side, q_pump including ripple, m³/s.
    pub pump_flow: f64,
    /// Electrical power into the motor, 1.5 U_q i_q (negative = regenerating), W.
    pub electrical_power: f64,
    /// Flow through the relief valve, m³/s.
    pub relief_flow: f64,
    /// Slide position x_s the plant uses (cushion frame, downward positive), m.
    pub slide_position: f64,
    /// Mechanical work the slide did on the cushion, ∫ F_c v_s dt, J.
    pub mechanical_work: f64,
    /// Electrical energy into the motor, ∫ P_el dt (negative = returned), J.
    pub electrical_energy: f64,
}

impl PlantOutputs {
    /// Number of fields, the length of [`to_array`](Self::to_array).
    pub const LEN: usize = 14;

    /// The fields in declaration order, for saved states.
    pub fn to_array(&self) -> [f64; Self::LEN] {
        [
            self.load_pressure,
            self.piston_position,
            self.piston_velocity,
            self.cushion_force,
            self.contact_force,
            self.shaft_speed,
            self.motor_torque,
            self.motor_current,
            self.pump_flow,
            self.electrical_power,
            self.relief_flow,
            self.slide_position,
            self.mechanical_work,
            self.electrical_energy,
        ]
    }

    /// Inverse of [`to_array`](Self::to_array).
    pub fn from_array(a: [f64; Self::LEN]) -> Self {
        let [
            load_pressure,
            piston_position,
            piston_velocity,
            cushion_force,
            contact_force,
            shaft_speed,
            motor_torque,
            motor_current,
            pump_flow,
            electrical_power,
            relief_flow,
            slide_position,
            mechanical_work,
            electrical_energy,
        ] = a;
        PlantOutputs {
            load_pressure,
            piston_position,
            piston_velocity,
            cushion_force,
            contact_force,
            shaft_speed,
            motor_torque,
            motor_current,
            pump_flow,
            electrical_power,
            relief_flow,
            slide_position,
            mechanical_work,
            electrical_energy,
        }
    }
}
