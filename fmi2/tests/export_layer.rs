//! The export layer through its C entry points: call sequences, pointer checks,
//! value references, GUID, panics, logging and the generated XML.

mod common;

use std::ffi::CString;
use std::ptr::{null, null_mut};

use common::*;
use fmi2::ffi::{self, fmi2Component};
use fmi2::Call;


unsafe fn initialize(c: fmi2Component) {
    unsafe {
        assert_eq!(ffi::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 1, 1.0), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), OK);
    }
}

fn get_real(c: fmi2Component, vr: u32) -> (i32, f64) {
    let mut v = f64::NAN;
    let s = unsafe { ffi::get_real::<Lag>(c, &vr, 1, &mut v) };
    (s, v)
}

fn set_real(c: fmi2Component, vr: u32, v: f64) -> i32 {
    unsafe { ffi::set_real::<Lag>(c, &vr, 1, &v) }
}

fn last_error() -> String {
    take_log().into_iter().filter(|(s, _, _)| *s >= ERROR).map(|(_, _, m)| m).next_back().unwrap_or_default()
}

#[test]
fn start_values_are_applied_and_a_step_integrates() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("lag", &cb);
    assert!(!c.is_null());
    unsafe { initialize(c) };
    assert_eq!(get_real(c, VR_Y), (OK, 2.0), "y starts at gain·u = 2·1");
    assert_eq!(set_real(c, VR_U, 2.0), OK);
    assert_eq!(unsafe { ffi::do_step::<Lag>(c, 0.0, 0.01, 1) }, OK);
    // y += h/tau·(2·2 − 2) = 0.1·2
    let (s, y) = get_real(c, VR_Y);
    assert_eq!(s, OK);
    assert!((y - 2.2).abs() < 1e-12, "y = {y}");
    unsafe { ffi::free_instance::<Lag>(c) };
}

#[test]
fn illegal_call_sequences_are_errors_naming_function_and_state() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("seq", &cb);
    unsafe {
        assert_eq!(ffi::do_step::<Lag>(c, 0.0, 0.01, 1), ERROR);
        let msg = last_error();
        assert!(msg.contains("fmi2DoStep") && msg.contains("Instantiated"), "{msg}");
        assert_eq!(get_real(c, VR_Y).0, ERROR, "no GetReal before initialization mode");
        assert!(last_error().contains("illegal call sequence"));
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), ERROR);
        assert_eq!(ffi::simple::<Lag>(c, Call::Terminate), ERROR);
        initialize(c);
        assert_eq!(ffi::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert!(last_error().contains("StepComplete"));
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), ERROR);
        assert_eq!(ffi::simple::<Lag>(c, Call::CancelStep), ERROR, "no step is ever in progress");
        assert_eq!(ffi::simple::<Lag>(c, Call::Terminate), OK);
        assert_eq!(ffi::do_step::<Lag>(c, 0.0, 0.01, 1), ERROR);
        assert!(last_error().contains("Terminated"));
        // Reset goes back to Instantiated with the start values.
        assert_eq!(ffi::simple::<Lag>(c, Call::Reset), OK);
        initialize(c);
        assert_eq!(get_real(c, VR_Y), (OK, 2.0));
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn do_step_checks_step_size_time_and_stop_time() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("step", &cb);
    unsafe {
        initialize(c);
        for h in [0.0, -0.1, f64::NAN] {
            assert_eq!(ffi::do_step::<Lag>(c, 0.0, h, 1), ERROR, "h = {h}");
            assert!(last_error().contains("communicationStepSize"));
        }
        assert_eq!(ffi::do_step::<Lag>(c, 0.5, 0.01, 1), ERROR);
        assert!(last_error().contains("does not match"));
        // Accumulated rounding is tolerated: 0.1 + 0.2 != 0.3 exactly.
        let mut t = 0.0;
        for _ in 0..10 {
            assert_eq!(ffi::do_step::<Lag>(c, t, 0.1, 1), OK, "t = {t}");
            t += 0.1;
        }
        assert_eq!(ffi::do_step::<Lag>(c, 1.0, 0.01, 1), ERROR, "past stopTime = 1");
        assert!(last_error().contains("stop time"));
        // None of the refused calls changed the state: stepping on works.
        assert_eq!(ffi::simple::<Lag>(c, Call::Terminate), OK);
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn null_pointers_and_unknown_value_references_are_refused() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("null", &cb);
    unsafe {
        initialize(c);
        let mut v = 0.0;
        assert_eq!(ffi::get_real::<Lag>(c, null(), 1, &mut v), ERROR);
        assert!(last_error().contains("vr is NULL"));
        let vr = VR_Y;
        assert_eq!(ffi::get_real::<Lag>(c, &vr, 1, null_mut()), ERROR);
        assert!(last_error().contains("value is NULL"));
        assert_eq!(ffi::get_real::<Lag>(c, null(), 0, null_mut()), OK, "n = 0 needs no arrays");
        assert_eq!(get_real(c, 99).0, ERROR);
        assert!(last_error().contains("unknown value reference 99"));
        let mut i = 0;
        assert_eq!(ffi::get_integer::<Lag>(c, &vr, 1, &mut i), ERROR, "y is Real");
        assert!(last_error().contains("not Integer"));
        assert_eq!(ffi::get_real_status::<Lag>(c, 2, null_mut()), ERROR);
        // NULL and foreign handles.
        assert_eq!(ffi::do_step::<Lag>(null_mut(), 0.0, 0.1, 1), ERROR);
        let mut not_an_instance = [0u64; 8];
        assert_eq!(ffi::do_step::<Lag>(not_an_instance.as_mut_ptr().cast(), 0.0, 0.1, 1), ERROR);
        ffi::free_instance::<Lag>(null_mut());
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn instantiate_refuses_wrong_guid_type_name_and_null_callbacks() {
    let _g = serial();
    let cb = callbacks();
    let name = CString::new("x").unwrap();
    let guid = CString::new(fmi2::guid::<Lag>()).unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let empty = CString::new("").unwrap();
    unsafe {
        let c = ffi::instantiate::<Lag>(name.as_ptr(), 1, wrong.as_ptr(), null(), &cb, 0, 0);
        assert!(c.is_null());
        assert!(last_error().contains("GUID mismatch"));
        assert!(ffi::instantiate::<Lag>(name.as_ptr(), 1, null(), null(), &cb, 0, 0).is_null());
        assert!(last_error().contains("fmuGUID is NULL"));
        assert!(ffi::instantiate::<Lag>(name.as_ptr(), 0, guid.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(last_error().contains("Co-Simulation only"));
        assert!(ffi::instantiate::<Lag>(empty.as_ptr(), 1, guid.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(ffi::instantiate::<Lag>(null(), 1, guid.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(last_error().contains("instanceName"));
        assert!(ffi::instantiate::<Lag>(name.as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0).is_null());
        // No logger and a NULL environment are fine.
        let quiet = fmi2::ffi::fmi2CallbackFunctions { logger: None, ..callbacks() };
        let c = ffi::instantiate::<Lag>(name.as_ptr(), 1, guid.as_ptr(), null(), &quiet, 0, 0);
        assert!(!c.is_null());
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn a_panic_in_the_model_becomes_fatal_and_is_logged() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("panic", &cb);
    unsafe {
        initialize(c);
        assert_eq!(set_real(c, VR_U, 42.0), OK);
        assert_eq!(ffi::do_step::<Lag>(c, 0.0, 0.01, 1), FATAL);
        let log = take_log();
        assert!(log.iter().any(|(s, cat, m)| *s == FATAL && cat == "logStatusFatal" && m.contains("the answer")), "{log:?}");
        // After fatal, only freeing is allowed.
        assert_eq!(ffi::simple::<Lag>(c, Call::Reset), ERROR);
        assert_eq!(get_real(c, VR_Y).0, ERROR);
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn a_failed_step_is_an_error_and_leaves_the_instance_in_error_state() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("fail", &cb);
    unsafe {
        initialize(c);
        assert_eq!(set_real(c, VR_U, -1.0), OK);
        assert_eq!(ffi::do_step::<Lag>(c, 0.0, 0.01, 1), ERROR);
        assert!(last_error().contains("u = -1 is refused"));
        assert_eq!(get_real(c, VR_Y).0, OK, "values stay readable in Error");
        assert_eq!(ffi::do_step::<Lag>(c, 0.0, 0.01, 1), ERROR);
        assert_eq!(ffi::simple::<Lag>(c, Call::Reset), OK);
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn fixed_parameters_are_refused_after_initialization_tunable_ones_and_inputs_accepted() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("params", &cb);
    unsafe {
        initialize(c);
        assert_eq!(set_real(c, VR_GAIN, 3.0), ERROR);
        let msg = last_error();
        assert!(msg.contains("`gain`") && msg.contains("fixed") && msg.contains("StepComplete"), "{msg}");
        assert_eq!(get_real(c, VR_GAIN), (OK, 2.0), "the refused value was not applied");
        assert_eq!(set_real(c, VR_OFFSET, 1.0), OK);
        assert_eq!(set_real(c, VR_U, 0.5), OK);
        assert_eq!(set_real(c, VR_Y, 0.5), ERROR, "outputs are never set");
        let order = VR_ORDER;
        assert_eq!(ffi::set_integer::<Lag>(c, &order, 1, &2), ERROR);
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn bad_values_are_refused_with_the_name_and_value_and_nothing_is_applied() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("values", &cb);
    unsafe {
        assert_eq!(set_real(c, VR_U, f64::NAN), ERROR);
        assert!(last_error().contains("`u`"));
        assert_eq!(set_real(c, VR_TAU, 0.0), ERROR);
        let msg = last_error();
        assert!(msg.contains("`tau`") && msg.contains("outside"), "{msg}");
        // A batch with one bad value applies none of them.
        let vrs = [VR_GAIN, VR_TAU];
        assert_eq!(ffi::set_real::<Lag>(c, vrs.as_ptr(), 2, [5.0, -1.0].as_ptr()), ERROR);
        let (order, mode, enabled) = (VR_ORDER, VR_MODE, VR_ENABLED);
        assert_eq!(ffi::set_integer::<Lag>(c, &order, 1, &7), ERROR);
        assert!(last_error().contains("`order` (value reference 5) = 7"));
        assert_eq!(ffi::set_integer::<Lag>(c, &mode, 1, &3), ERROR);
        assert!(last_error().contains("not an item of Mode"));
        assert_eq!(ffi::set_boolean::<Lag>(c, &enabled, 1, &0), OK);
        // Validation of the whole set at exit of initialization mode.
        assert_eq!(set_real(c, VR_GAIN, -1.0), OK, "no range declared, model validates");
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), ERROR);
        assert!(last_error().contains("gain must be >= 0"));
        assert_eq!(set_real(c, VR_GAIN, 5.0), OK, "still in initialization mode: fix and retry");
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), OK);
        assert_eq!(get_real(c, VR_GAIN), (OK, 5.0));
        let mut b = 1;
        assert_eq!(ffi::get_boolean::<Lag>(c, &enabled, 1, &mut b), OK);
        assert_eq!(b, 0);
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn debug_logging_filters_categories_and_escapes_percent() {
    let _g = serial();
    let cb = callbacks();
    let c = instantiate("log", &cb);
    let events = CString::new("logEvents").unwrap();
    let bogus = CString::new("logNothing").unwrap();
    unsafe {
        assert_eq!(ffi::set_debug_logging::<Lag>(c, 1, 1, &events.as_ptr()), OK);
        assert_eq!(ffi::set_debug_logging::<Lag>(c, 1, 1, &bogus.as_ptr()), ERROR);
        assert!(last_error().contains("unknown log category `logNothing`"));
        assert_eq!(ffi::set_debug_logging::<Lag>(c, 1, 1, null()), ERROR);
        assert_eq!(ffi::set_debug_logging::<Lag>(c, 0, 0, null()), OK, "all categories off");
        assert_eq!(set_real(c, VR_TAU, 100.0), ERROR, "errors are reported even with logging off");
        assert!(last_error().contains("[0.001, 10]"));
    }
    assert_eq!(fmi2::logger::escape_percent("5% of 100%"), "5%% of 100%%");
    unsafe { ffi::free_instance::<Lag>(c) };
}

#[test]
fn model_description_lists_every_variable_with_a_complete_model_structure() {
    let xml = fmi2::model_description::model_description::<Lag>();
    assert!(xml.contains(&format!("guid=\"{}\"", fmi2::guid::<Lag>())));
    assert_eq!(xml.matches("<ScalarVariable").count(), 8);
    let no_feedthrough = "<Unknown index=\"5\" dependencies=\"\" dependenciesKind=\"\"/>";
    assert!(xml.contains(no_feedthrough), "y is the 5th variable\n{xml}");
    // At initialization y = gain·u + offset: the parameters and the input u.
    assert!(xml.contains("<Unknown index=\"5\" dependencies=\"1 2 3 4 6 7 8\""), "{xml}");
    assert!(xml.contains("causality=\"parameter\" variability=\"tunable\" initial=\"exact\""));
    assert!(xml.contains("<Real unit=\"bar\" start=\"2.0\"/>"));
    assert!(xml.contains("<BaseUnit kg=\"1\" m=\"-1\" s=\"-2\" factor=\"100000.0\"/>"));
    // Enumerations are ranged Integers (libcosim ignores Enumeration variables).
    assert!(xml.contains("description=\"an enumeration (1 = off, 2 = on)\""), "{xml}");
    assert!(xml.contains("<Integer min=\"1\" max=\"2\" start=\"2\"/>"));
    assert_eq!(xml, fmi2::model_description::model_description::<Lag>(), "deterministic");
}

#[test]
fn the_call_sequence_table_matches_the_standard_on_key_cells() {
    use fmi2::State::*;
    assert!(Call::SetReal.allowed_in(Instantiated) && Call::SetReal.allowed_in(StepComplete));
    assert!(!Call::SetReal.allowed_in(Terminated) && !Call::SetReal.allowed_in(StepFailed));
    assert!(Call::GetReal.allowed_in(Error) && !Call::GetReal.allowed_in(Instantiated));
    assert!(Call::Terminate.allowed_in(StepFailed) && !Call::Terminate.allowed_in(InitializationMode));
    assert!(Call::FreeInstance.allowed_in(Fatal) && !Call::Reset.allowed_in(Fatal));
    for state in fmi2::State::ALL {
        assert_eq!(Call::DoStep.allowed_in(state), state == StepComplete, "{state:?}");
    }
}

#[test]
fn the_variable_table_checker_accepts_a_sound_table() {
    assert_eq!(fmi2::variable::check_table(&common::VARIABLES), Ok(()));
}
