//! The abuse cases of the FMI 2.0 suite (fmi2/tests and tests/python: illegal call
//! sequences, NULL pointers, unknown value references, NaN inputs, out-of-range
//! parameters, corrupt state buffers, panics, failed steps), for the FMI 3.0 functions,
//! plus the cases FMI 3.0 adds (nValues, structural parameters, Event Mode,
//! unsupported functions). Each asserts the status and the logged message; only the
//! two without a usable instance (NULL and foreign handles) have no logger to reach.

mod common;

use std::ptr::{null, null_mut};

use common::*;
use fmi3::Call;
use fmi3::ffi::{self, fmi3FMUState};

fn free(c: fmi3::ffi::fmi3Instance) {
    unsafe { ffi::free_instance::<Lag3>(c) };
}

#[test]
fn abuse_01_do_step_before_initialization() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(step(c, 0.0, 0.01).0, ERROR);
    assert!(log.logged_error("fmi3DoStep is not allowed in state Instantiated"));
    free(c);
}

#[test]
fn abuse_02_exit_initialization_mode_without_entering_it() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(unsafe { ffi::simple::<Lag3>(c, Call::ExitInitializationMode) }, ERROR);
    assert!(log.logged_error("illegal call sequence: fmi3ExitInitializationMode"));
    free(c);
}

#[test]
fn abuse_03_enter_initialization_mode_twice() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(unsafe { ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, false, 0.0) }, ERROR);
    assert!(log.logged_error("fmi3EnterInitializationMode is not allowed in state StepMode"));
    free(c);
}

#[test]
fn abuse_04_terminate_before_initialization() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(unsafe { ffi::simple::<Lag3>(c, Call::Terminate) }, ERROR);
    assert!(log.logged_error("fmi3Terminate is not allowed in state Instantiated"));
    free(c);
}

#[test]
fn abuse_05_get_before_initialization() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(get(c, VR_Y).0, ERROR);
    assert!(log.logged_error("fmi3GetFloat64 is not allowed in state Instantiated"));
    free(c);
}

#[test]
fn abuse_06_null_instance_is_refused() {
    // No instance, so no logger: the layer writes to stderr and returns fmi3Error.
    assert_eq!(set(null_mut(), VR_U, 1.0), ERROR);
    assert_eq!(step(null_mut(), 0.0, 0.01).0, ERROR);
    // fmi3FreeInstance(NULL) is a no-op by the standard.
    free(null_mut());
}

#[test]
fn abuse_07_an_instance_of_another_model_is_refused() {
    let log = Log::default();
    let other = instantiate::<Other>(&log);
    assert!(!other.is_null());
    assert_eq!(get(other, VR_Y).0, ERROR, "a Lag body must refuse an Other handle");
    unsafe { ffi::free_instance::<Other>(other) };
}

#[test]
fn abuse_08_null_value_references_with_a_count() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    let mut v = [0.0];
    assert_eq!(unsafe { ffi::get_float64::<Lag3>(c, null(), 1, v.as_mut_ptr(), 1) }, ERROR);
    assert!(log.logged_error("valueReferences is NULL but 1 elements were passed"));
    free(c);
}

#[test]
fn abuse_09_null_values_with_a_count() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(unsafe { ffi::set_float64::<Lag3>(c, &VR_U, 1, null(), 1) }, ERROR);
    assert!(log.logged_error("values is NULL"));
    free(c);
}

#[test]
fn abuse_10_unknown_value_reference() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(get(c, 999).0, ERROR);
    assert!(log.logged_error("unknown value reference 999"));
    // A hidden array element has no value reference of its own.
    assert_eq!(get(c, VR_X + 1).0, ERROR);
    assert!(log.logged_error("unknown value reference 8"));
    free(c);
}

#[test]
fn abuse_11_value_reference_of_another_type() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(get(c, VR_ORDER).0, ERROR);
    assert!(log.logged_error("`order` (value reference 4) is a Int32, not a Float64"));
    let mut v = [0i32];
    assert_eq!(unsafe { ffi::get_int32::<Lag3>(c, &VR_U, 1, v.as_mut_ptr(), 1) }, ERROR);
    assert!(log.logged_error("is a Float64, not a Int32"));
    // A type this FMU has no variables of.
    assert_eq!(unsafe { ffi::no_variables::<Lag3>(c, Call::GetFloat32, &VR_U, 1, "Float32") }, ERROR);
    assert!(log.logged_error("is a Float64, not a Float32"));
    free(c);
}

#[test]
fn abuse_12_nan_input() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(set(c, VR_U, f64::NAN), ERROR);
    assert!(log.logged_error("`u` (value reference 2) must be finite, got NaN"));
    assert_eq!(get(c, VR_U), (OK, 1.0), "nothing was applied");
    free(c);
}

#[test]
fn abuse_13_infinite_parameter() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(set(c, VR_GAIN, f64::INFINITY), ERROR);
    assert!(log.logged_error("must be finite, got inf"));
    free(c);
}

#[test]
fn abuse_14_real_parameter_out_of_range() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(set(c, VR_TAU, 11.0), ERROR);
    assert!(log.logged_error("`tau` (value reference 1) = 11 s is outside [0.001, 10]"));
    free(c);
}

#[test]
fn abuse_15_integer_parameter_out_of_range() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    let v = 4i32;
    assert_eq!(unsafe { ffi::set_int32::<Lag3>(c, &VR_ORDER, 1, &v, 1) }, ERROR);
    assert!(log.logged_error("`order` (value reference 4) = 4 is outside [1, 3]"));
    free(c);
}

#[test]
fn abuse_16_fixed_parameter_after_initialization() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(set(c, VR_GAIN, 3.0), ERROR);
    assert!(log.logged_error("`gain` (value reference 0) (parameter, fixed) cannot be set in state StepMode"));
    free(c);
}

#[test]
fn abuse_17_invalid_parameter_set_is_refused_at_exit_of_initialization() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(set(c, VR_GAIN, -1.0), OK, "no range is declared; the model checks the whole set");
    unsafe {
        assert_eq!(ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(ffi::simple::<Lag3>(c, Call::ExitInitializationMode), ERROR);
    }
    assert!(log.logged_error("gain must be >= 0, got -1"));
    free(c);
}

#[test]
fn abuse_18_non_positive_step_size() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(step(c, 0.0, 0.0), (ERROR, 0.0));
    assert!(log.logged_error("communicationStepSize must be finite and > 0"));
    assert_eq!(step(c, 0.0, f64::NAN).0, ERROR);
    assert!(log.logged_error("communicationStepSize must be finite and > 0, got NaN"));
    free(c);
}

#[test]
fn abuse_19_wrong_communication_point() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(step(c, 0.0, 0.01), (OK, 0.01));
    // The failed step reports the time it did not leave.
    assert_eq!(step(c, 0.5, 0.01), (ERROR, 0.01));
    assert!(log.logged_error("currentCommunicationPoint 0.5 does not match the FMU's time 0.01"));
    free(c);
}

#[test]
fn abuse_20_step_past_the_stop_time() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(step(c, 0.0, 1.5).0, ERROR);
    assert!(log.logged_error("would pass the stop time 1 set in fmi3EnterInitializationMode"));
    free(c);
}

#[test]
fn abuse_21_wrong_instantiation_token_empty_name_and_event_mode() {
    let log = Log::default();
    assert!(instantiate_with::<Lag3>(&log, "lag", "{not-the-token}", false).is_null());
    assert!(log.logged_error("instantiationToken mismatch: the importer passed {not-the-token}"));
    assert!(instantiate_with::<Lag3>(&log, "", &fmi3::instantiation_token::<Lag3>(), false).is_null());
    assert!(log.logged_error("instanceName is empty"));
    assert!(instantiate_with::<Lag3>(&log, "lag", &fmi3::instantiation_token::<Lag3>(), true).is_null());
    assert!(log.logged_error("eventModeUsed = true is not supported"));
    // Model Exchange and Scheduled Execution are refused with a message too.
    let env = &log as *const Log as fmi3::ffi::fmi3InstanceEnvironment;
    assert!(ffi::instantiate_unsupported("fmi3InstantiateModelExchange", env, Some(capture)).is_null());
    assert!(log.logged_error("implements Co-Simulation only"));
}

#[test]
fn abuse_22_corrupt_truncated_and_foreign_state_buffers() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    unsafe {
        let mut s: fmi3FMUState = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag3>(c, &mut s), OK);
        let mut size = 0usize;
        assert_eq!(ffi::serialized_fmu_state_size::<Lag3>(c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(ffi::serialize_fmu_state::<Lag3>(c, s, bytes.as_mut_ptr(), size), OK);
        let mut corrupt = bytes.clone();
        corrupt[size - 1] ^= 1;
        let mut out: fmi3FMUState = null_mut();
        assert_eq!(ffi::deserialize_fmu_state::<Lag3>(c, corrupt.as_ptr(), size, &mut out), ERROR);
        assert!(log.logged_error("checksum mismatch"));
        assert_eq!(ffi::deserialize_fmu_state::<Lag3>(c, bytes.as_ptr(), size - 3, &mut out), ERROR);
        assert!(log.logged_error("the FMU state was refused"));
        assert!(out.is_null(), "nothing was created");
        // A state of another model is refused by its tag.
        let other = instantiate::<Other>(&log);
        let mut foreign: fmi3FMUState = null_mut();
        assert_eq!(ffi::enter_initialization_mode::<Other>(other, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(ffi::get_fmu_state::<Other>(other, &mut foreign), OK);
        assert_eq!(ffi::set_fmu_state::<Lag3>(c, foreign), ERROR);
        assert!(log.logged_error("the FMU state was not created by this FMU"));
        assert_eq!(ffi::set_fmu_state::<Lag3>(c, null_mut()), ERROR);
        assert!(log.logged_error("the FMU state is NULL"));
        // A too small buffer.
        assert_eq!(ffi::serialize_fmu_state::<Lag3>(c, s, bytes.as_mut_ptr(), size - 1), ERROR);
        assert!(log.logged_error(&format!("the buffer holds {} bytes", size - 1)));
        assert_eq!(ffi::free_fmu_state::<Other>(other, &mut foreign), OK);
        assert!(foreign.is_null());
        assert_eq!(ffi::free_fmu_state::<Lag3>(c, &mut s), OK);
        ffi::free_instance::<Other>(other);
    }
    free(c);
}

#[test]
fn abuse_23_a_panic_in_the_model_becomes_fatal_and_is_logged() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(set(c, VR_U, 42.0), OK);
    assert_eq!(step(c, 0.0, 0.01).0, FATAL);
    assert!(log.logged_error("internal error (panic): the answer"));
    // After fmi3Fatal only fmi3FreeInstance is accepted.
    assert_eq!(get(c, VR_Y).0, ERROR);
    assert!(log.logged_error("not allowed in state Fatal"));
    free(c);
}

#[test]
fn abuse_24_a_failed_step_leaves_the_instance_in_error() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(set(c, VR_U, -1.0), OK);
    assert_eq!(step(c, 0.0, 0.01), (ERROR, 0.0));
    assert!(log.logged_error("step from t = 0 failed: u = -1 is refused"));
    assert_eq!(step(c, 0.0, 0.01).0, ERROR);
    assert!(log.logged_error("fmi3DoStep is not allowed in state Error"));
    // Values stay readable for diagnosis, and reset recovers.
    assert_eq!(get(c, VR_U), (OK, -1.0));
    assert_eq!(unsafe { ffi::simple::<Lag3>(c, Call::Reset) }, OK);
    assert_eq!(set(c, VR_U, 1.0), OK);
    free(c);
}

#[test]
fn abuse_25_unknown_log_category() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    let cat = c"logEverything";
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { ffi::set_debug_logging::<Lag3>(c, true, 1, cats.as_ptr()) }, ERROR);
    assert!(log.logged_error("unknown log category `logEverything`"));
    free(c);
}

#[test]
fn abuse_26_n_values_that_do_not_match() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    let mut v = [0.0; 3];
    assert_eq!(unsafe { ffi::get_float64::<Lag3>(c, &VR_P, 1, v.as_mut_ptr(), 3) }, ERROR);
    assert!(log.logged_error("the value references stand for 2 values (arrays at their current size), but nValues is 3"));
    free(c);
}

#[test]
fn abuse_27_structural_parameter_outside_configuration_mode_or_range() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    let n = 3u64;
    assert_eq!(unsafe { ffi::set_uint64::<Lag3>(c, &VR_POINTS, 1, &n, 1) }, ERROR);
    assert!(log.logged_error("`points` (value reference 6) is a structural parameter: set it in Configuration Mode"));
    unsafe {
        assert_eq!(ffi::simple::<Lag3>(c, Call::EnterConfigurationMode), OK);
        let too_many = 5u64;
        assert_eq!(ffi::set_uint64::<Lag3>(c, &VR_POINTS, 1, &too_many, 1), ERROR);
        assert!(log.logged_error("`points` (value reference 6) = 5 is outside [0, 4]"));
        // Only structural parameters can be set in Configuration Mode.
        assert_eq!(set(c, VR_GAIN, 1.0), ERROR);
        assert!(log.logged_error("fmi3SetFloat64 is not allowed in state ConfigurationMode"));
    }
    free(c);
}

#[test]
fn abuse_28_unsupported_functions_log_why() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    for (call, why) in [
        (Call::EnterEventMode, "no Event Mode"),
        (Call::EnterStepMode, "fmi3ExitInitializationMode enters Step Mode itself"),
        (Call::GetDirectionalDerivative, "no directional derivatives"),
        (Call::GetNumberOfVariableDependencies, "ModelStructure"),
        (Call::SetTime, "not Model Exchange"),
        (Call::GetClock, "no clocks"),
        (Call::ActivateModelPartition, "not Scheduled Execution"),
    ] {
        assert_eq!(unsafe { ffi::simple::<Lag3>(c, call) }, ERROR, "{call:?}");
        assert!(log.logged_error(&format!("{} is not supported by this FMU: ", call.c_name())), "{call:?}");
        assert!(!call.supported());
        // logged_error emptied the log; the reason is in the same message.
        assert_eq!(unsafe { ffi::simple::<Lag3>(c, call) }, ERROR);
        assert!(log.logged_error(why), "{call:?}");
    }
    // The refusals did not disturb the instance.
    assert_eq!(step(c, 0.0, 0.01).0, OK);
    free(c);
}

#[test]
fn abuse_29_a_percent_reaches_the_logger_as_written() {
    // FMI 3.0 messages are plain text: unlike FMI 2.0's printf-style logger, no
    // escaping, so the importer sees exactly what the FMU wrote.
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    let cat = c"log%s%n";
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { ffi::set_debug_logging::<Lag3>(c, true, 1, cats.as_ptr()) }, ERROR);
    assert!(log.logged_error("unknown log category `log%s%n`"));
    free(c);
}
