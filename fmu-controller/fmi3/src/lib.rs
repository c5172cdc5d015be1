//! The FMI 3.0 Co-Simulation shell of `DieCushionController`: the C exports of the
//! shared `fmi3` layer over the model of the `fmu-controller` crate, the same model
//! and variable table as the FMI 2.0 shell. It holds no model code.

use fmi3::{Array, ArrayGroup, Export, Terminal};

/// The controller as exported in FMI 3.0: the stroke pressure profile's scalars
/// `profile_stroke_1..8` and `profile_pressure_1..8` as two Float64 arrays whose
/// length is the structural parameter `profile_points`; its signals as terminals.
#[derive(Debug)]
pub struct Controller;

impl Export for Controller {
    type Model = fmu_controller::DieCushionController;
    const ARRAYS: &'static [ArrayGroup] = &[ArrayGroup {
        size: "profile_points",
        arrays: &[
            Array { name: "profile_stroke", description: "Stroke of each profile point (m)", first: "profile_stroke_1" },
            Array { name: "profile_pressure", description: "Pressure of each profile point (bar)", first: "profile_pressure_1" },
        ],
    }];
    const TERMINALS: &'static [Terminal] = &[
        // The four connections of the control loop.
        Terminal { name: "pressure", variable: "pressure", description: "Cushion pressure (bar)" },
        Terminal { name: "position", variable: "position", description: "Piston position (m)" },
        Terminal { name: "pump_speed", variable: "pump_speed", description: "Actual pump speed (rpm)" },
        Terminal { name: "pump_speed_cmd", variable: "pump_speed_cmd", description: "Pump speed command (rpm)" },
        // The press slide.
        Terminal { name: "slide_velocity", variable: "slide_velocity", description: "Slide velocity, downward positive (m/s)" },
        Terminal { name: "press_position", variable: "press_position", description: "Press slide position in the cushion frame (m)" },
        Terminal { name: "slide_position", variable: "slide_position", description: "Slide position in the cushion frame (m)" },
    ];
}

fmi3::export_fmi3!(Controller);
