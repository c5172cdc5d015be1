//! The controller configurations the FMU ships, for tests that need them without the
//! FMI layer.

use fmu_controller::control::{ControllerParams, Strategy};

/// `ga_eso_mpc` with every value of `tuning/ga_eso_mpc.json` applied, as the FMU's start
/// values apply them (a test of the interface keeps the two equal).
pub fn shipped_ga_eso_mpc() -> ControllerParams {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmu-controller/tuning/ga_eso_mpc.json");
    let tuned: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let gene = |name: &str| tuned["parameters"][format!("controller.{name}")].as_f64().expect("a tuned value");
    let mut params = ControllerParams { strategy: Strategy::GaEsoMpc, ..ControllerParams::default() };
    params.mpc.weight_q = gene("tuned_weight_q");
    params.mpc.weight_s = gene("tuned_weight_s");
    params.mpc.weight_r = gene("tuned_weight_r");
    params.mpc.weight_rho = gene("tuned_weight_rho");
    params.eso.position_bandwidth = gene("tuned_eso_position_bandwidth");
    params.eso.pressure_bandwidth = gene("tuned_eso_pressure_bandwidth");
    params
}
