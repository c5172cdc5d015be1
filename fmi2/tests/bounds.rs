//! `check_declared_bounds` on the test model: it finds a bound the model enforces but
//! does not declare, and only that one.

mod common;

use common::Lag;

#[test]
fn an_enforced_but_undeclared_bound_is_reported_with_its_value() {
    // Lag refuses gain < 0 in its validation but declares no min for it (probed at -1e6 times its start, 2); tau's declared
    // range is enforced by fmi2SetReal, and order's by fmi2SetInteger.
    let problems = fmi2::variable::check_declared_bounds::<Lag>(&[]).unwrap_err();
    let lines: Vec<&str> = problems.lines().collect();
    assert_eq!(lines.len(), 1, "{problems}");
    assert!(lines[0].starts_with("gain = -2000000: refused (gain must be >= 0"), "{problems}");
}

#[test]
fn a_relational_bound_named_by_the_caller_is_not_probed() {
    assert_eq!(fmi2::variable::check_declared_bounds::<Lag>(&["gain"]), Ok(()));
}
