//! The integer codes of the controller's interface: the values its enumeration
//! parameters take and its status outputs report. They cross the FMI boundary as plain
//! Integers, so this module is their one definition, read by the controller's variable
//! table and by every tool that sets or reads them (the tools link this crate).

/// Values of the `strategy` parameter (the order of [`crate::control::Strategy::ALL`]).
pub mod strategy {
    /// PID with feedforward.
    pub const PID: i32 = 1;
    /// MPC with finite-difference velocity (the paper's baseline).
    pub const MPC: i32 = 2;
    /// MPC fed by the ESO, with the hand-set weights.
    pub const ESO_MPC: i32 = 3;
    /// MPC fed by the ESO, with the GA-tuned weights (the default).
    pub const GA_ESO_MPC: i32 = 4;
}

/// Values of the `ref_profile` parameter.
pub mod ref_profile {
    /// The `pressure_ref` input.
    pub const EXTERNAL: i32 = 1;
    /// The built-in step (ramped).
    pub const STEP: i32 = 2;
    /// The step, then two more levels.
    pub const LEVELS: i32 = 3;
}

/// Values of the `input_penalty` parameter.
pub mod input_penalty {
    /// `S (u − u_ss)²`.
    pub const DEVIATION: i32 = 1;
    /// `S u²`, the paper's form.
    pub const ABSOLUTE: i32 = 2;
}

/// Values of the `qp_solver` parameter and the `qp_solver_used` output.
pub mod qp_solver {
    /// No QP solver gave the command (pid, or the fallback): `qp_solver_used` only.
    pub const NONE: i32 = 0;
    /// The dense dual active-set solver, with Clarabel when it fails.
    pub const ACTIVE_SET: i32 = 1;
    /// Clarabel's interior-point method alone.
    pub const CLARABEL: i32 = 2;
}

/// Values of the `solver_status` output.
pub mod solver_status {
    /// Solved to full accuracy.
    pub const SOLVED: i32 = 0;
    /// Solved to reduced accuracy.
    pub const ALMOST_SOLVED: i32 = 1;
    /// Both solvers failed: the PID fallback gave the command.
    pub const FALLBACK: i32 = 2;
    /// No QP in this strategy (pid).
    pub const NOT_USED: i32 = 3;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DieCushionController;

    /// The item names of the enumeration `variable`, in value order (item i is value i + 1).
    fn items(variable: &str) -> Vec<&'static str> {
        let ty = fmi2::variable::enumeration::<DieCushionController>(variable).unwrap_or_else(|| panic!("no enumeration {variable}"));
        ty.items.iter().map(|(n, _)| *n).collect()
    }

    /// The XML's enumeration items give each value the name its code has here: a code
    /// and an item list that drifted apart would set one strategy and describe another.
    #[test]
    fn the_enumerations_items_carry_the_codes() {
        let named = |variable: &str, codes: &[(&str, i32)]| {
            let items = items(variable);
            assert_eq!(items.len(), codes.len(), "{variable}: {items:?}");
            for (name, code) in codes {
                assert_eq!(items[(*code - 1) as usize], *name, "{variable} = {code}");
            }
        };
        let strategies: Vec<(&str, i32)> = crate::control::Strategy::ALL.iter().map(|s| (s.name(), s.code())).collect();
        named("strategy", &strategies);
        named("ref_profile", &[("external", ref_profile::EXTERNAL), ("step", ref_profile::STEP), ("levels", ref_profile::LEVELS)]);
        named("input_penalty", &[("deviation", input_penalty::DEVIATION), ("absolute", input_penalty::ABSOLUTE)]);
        named("qp_solver", &[("active_set", qp_solver::ACTIVE_SET), ("clarabel", qp_solver::CLARABEL)]);
    }
}
