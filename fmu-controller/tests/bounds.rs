//! Every bound the controller enforces on a parameter is declared in its modelDescription.

#[test]
fn every_enforced_bound_is_declared_and_every_declared_bound_enforced() {
    if let Err(problems) = fmi2::variable::check_declared_bounds::<fmu_controller::DieCushionController>(&["speed_max"]) {
        panic!("the controller's declared bounds differ from the ones it enforces:\n{problems}");
    }
}
