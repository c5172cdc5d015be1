//! The integer codes of the plant's interface: the values of its `slide_profile`
//! enumeration and of its `slide_input` parameter. They cross the FMI boundary as plain Integers, so this module is their
//! one definition, read by the plant's variable table and by the tools (which link this
//! crate).

/// Values of the `slide_profile` parameter.
pub mod slide_profile {
    /// The `slide_velocity` input (a press model).
    pub const EXTERNAL: i32 = 1;
    /// A constant `slide_speed`.
    pub const CONSTANT: i32 = 2;
    /// `slide_amplitude · sin(2π · slide_frequency · t)`.
    pub const SINE: i32 = 3;
    /// A slider-crank press.
    pub const CRANK: i32 = 4;
    /// A servo press's motion.
    pub const SERVO: i32 = 5;
}

/// Values of the `slide_input` parameter: what the external profile reads.
pub mod slide_input {
    /// The `slide_velocity` input alone; the plant integrates the slide's position.
    pub const VELOCITY: i32 = 0;
    /// `press_position` at each communication point and `slide_velocity` within the step.
    pub const POSITION_AND_VELOCITY: i32 = 1;
}

#[cfg(test)]
mod tests {
    use super::slide_profile;
    use crate::DieCushionPlant;

    /// The XML's `slide_profile` items give each value the name its code has here.
    #[test]
    fn the_slide_profile_items_carry_the_codes() {
        let ty = fmi2::variable::enumeration::<DieCushionPlant>("slide_profile").expect("slide_profile is an enumeration");
        let items: Vec<&str> = ty.items.iter().map(|(n, _)| *n).collect();
        let codes = [
            ("external", slide_profile::EXTERNAL),
            ("constant", slide_profile::CONSTANT),
            ("sine", slide_profile::SINE),
            ("crank", slide_profile::CRANK),
            ("servo", slide_profile::SERVO),
        ];
        assert_eq!(items.len(), codes.len(), "{items:?}");
        for (name, code) in codes {
            assert_eq!(items[(code - 1) as usize], name, "slide_profile = {code}");
        }
    }
}
