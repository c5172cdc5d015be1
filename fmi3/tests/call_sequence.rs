//! The call-sequence table against behaviour: every function in every state an
//! instance can reach returns what the table says, and the table covers each
//! function of the header once.

mod common;

use std::ptr::{null, null_mut};

use common::*;
use fmi3::ffi::{self, fmi3FMUState, fmi3Instance};
use fmi3::instance::CALL_SEQUENCE;
use fmi3::{Call, State};

/// An instance driven into `state` through the C functions.
fn instance_in(log: &Log, state: State) -> fmi3Instance {
    let c = instantiate::<Lag3>(log);
    unsafe {
        match state {
            State::Instantiated => {}
            State::ConfigurationMode => assert_eq!(ffi::simple::<Lag3>(c, Call::EnterConfigurationMode), OK),
            State::InitializationMode => assert_eq!(ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, false, 0.0), OK),
            State::StepMode => initialize(c),
            State::Terminated => {
                initialize(c);
                assert_eq!(ffi::simple::<Lag3>(c, Call::Terminate), OK);
            }
            State::Error | State::Fatal => {
                initialize(c);
                assert_eq!(set(c, VR_U, if state == State::Error { -1.0 } else { 42.0 }), OK);
                step(c, 0.0, 0.01);
            }
        }
    }
    log.take();
    c
}

/// A state of the model and its serialization, taken from a separate instance in
/// Step Mode (which stays alive as long as the state).
fn a_state(log: &Log) -> (fmi3Instance, fmi3FMUState, Vec<u8>) {
    let helper = instance_in(log, State::StepMode);
    let mut s: fmi3FMUState = null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(ffi::get_fmu_state::<Lag3>(helper, &mut s), OK);
        assert_eq!(ffi::serialized_fmu_state_size::<Lag3>(helper, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(ffi::serialize_fmu_state::<Lag3>(helper, s, bytes.as_mut_ptr(), size), OK);
        (helper, s, bytes)
    }
}

/// Call `call` on `c` with arguments that succeed when the state allows the call.
unsafe fn invoke(c: fmi3Instance, call: Call, state: fmi3FMUState, serialized: &[u8]) -> i32 {
    let mut f = [0.0f64; 1];
    let mut i = [0i32; 1];
    let mut u = [0u64; 1];
    let mut b = [false; 1];
    unsafe {
        match call {
            Call::SetDebugLogging => ffi::set_debug_logging::<Lag3>(c, true, 0, null()),
            Call::EnterInitializationMode => ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, false, 0.0),
            Call::GetFloat64 => ffi::get_float64::<Lag3>(c, &VR_U, 1, f.as_mut_ptr(), 1),
            Call::SetFloat64 => ffi::set_float64::<Lag3>(c, &VR_U, 1, &1.0, 1),
            Call::GetInt32 => ffi::get_int32::<Lag3>(c, &VR_ORDER, 1, i.as_mut_ptr(), 1),
            Call::SetInt32 => ffi::set_int32::<Lag3>(c, &VR_ORDER, 1, &2, 1),
            Call::GetUInt64 => ffi::get_uint64::<Lag3>(c, &VR_POINTS, 1, u.as_mut_ptr(), 1),
            Call::SetUInt64 => ffi::set_uint64::<Lag3>(c, &VR_POINTS, 1, &3, 1),
            Call::GetBoolean => ffi::get_boolean::<Lag3>(c, &VR_ENABLED, 1, b.as_mut_ptr(), 1),
            Call::SetBoolean => ffi::set_boolean::<Lag3>(c, &VR_ENABLED, 1, &false, 1),
            Call::GetFMUState => {
                let mut s: fmi3FMUState = null_mut();
                let status = ffi::get_fmu_state::<Lag3>(c, &mut s);
                ffi::free_fmu_state::<Lag3>(c, &mut s);
                status
            }
            Call::SetFMUState => ffi::set_fmu_state::<Lag3>(c, state),
            Call::FreeFMUState => {
                let mut none: fmi3FMUState = null_mut();
                ffi::free_fmu_state::<Lag3>(c, &mut none)
            }
            Call::SerializedFMUStateSize => ffi::serialized_fmu_state_size::<Lag3>(c, state, &mut 0),
            Call::SerializeFMUState => {
                let mut buffer = vec![0u8; 4096];
                ffi::serialize_fmu_state::<Lag3>(c, state, buffer.as_mut_ptr(), buffer.len())
            }
            Call::DeserializeFMUState => {
                let mut out: fmi3FMUState = null_mut();
                let status = ffi::deserialize_fmu_state::<Lag3>(c, serialized.as_ptr(), serialized.len(), &mut out);
                if !out.is_null() {
                    ffi::free_fmu_state::<Lag3>(c, &mut out);
                }
                status
            }
            Call::DoStep => step(c, 0.0, 0.01).0,
            Call::GetFloat32 | Call::GetInt8 | Call::GetUInt8 | Call::GetInt16 | Call::GetUInt16 | Call::GetUInt32
            | Call::GetInt64 | Call::GetString | Call::GetBinary | Call::SetFloat32 | Call::SetInt8 | Call::SetUInt8
            | Call::SetInt16 | Call::SetUInt16 | Call::SetUInt32 | Call::SetInt64 | Call::SetString | Call::SetBinary => {
                ffi::no_variables::<Lag3>(c, call, null(), 0, "a type without variables")
            }
            other => ffi::simple::<Lag3>(c, other),
        }
    }
}

#[test]
fn the_table_names_every_function_with_an_instance_once() {
    // 75 functions, less fmi3GetVersion and the three fmi3Instantiate….
    assert_eq!(CALL_SEQUENCE.len(), fmi3::types::FUNCTION_NAMES.len() - 4);
    for (call, mask, reason) in CALL_SEQUENCE {
        assert!(fmi3::types::FUNCTION_NAMES.contains(&call.c_name().as_str()), "{call:?}");
        assert_eq!(CALL_SEQUENCE.iter().filter(|(c, _, _)| *c == call).count(), 1, "{call:?}");
        // An unsupported function is allowed in no state; a supported one in some.
        assert_eq!(reason.is_some(), mask == 0, "{call:?}");
    }
    // Key cells of the standard's state machine without Event Mode.
    assert!(Call::DoStep.allowed_in(State::StepMode) && !Call::DoStep.allowed_in(State::InitializationMode));
    assert!(Call::SetUInt64.allowed_in(State::ConfigurationMode) && !Call::SetFloat64.allowed_in(State::ConfigurationMode));
    assert!(Call::ExitConfigurationMode.allowed_in(State::ConfigurationMode));
    assert!(!Call::EnterConfigurationMode.allowed_in(State::StepMode), "no Reconfiguration Mode");
    assert!(Call::FreeInstance.allowed_in(State::Fatal) && !Call::Reset.allowed_in(State::Fatal));
    assert!(!Call::EnterEventMode.supported() && !Call::EnterStepMode.supported());
}

#[test]
fn every_function_in_every_reachable_state_returns_what_the_table_says() {
    let states = [
        State::Instantiated,
        State::ConfigurationMode,
        State::InitializationMode,
        State::StepMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
    let mut checked = 0;
    for state in states {
        for &(call, _, reason) in &CALL_SEQUENCE {
            if call == Call::FreeInstance {
                continue; // below
            }
            let log = Log::default();
            let c = instance_in(&log, state);
            let (helper, saved, serialized) = a_state(&log);
            log.take();
            let status = unsafe { invoke(c, call, saved, &serialized) };
            let messages = log.take();
            let illegal = messages.iter().any(|(_, _, m)| m.contains("illegal call sequence"));
            if reason.is_some() {
                assert_eq!(status, ERROR, "{call:?} in {state:?}");
                assert!(messages.iter().any(|(_, _, m)| m.contains("is not supported by this FMU")), "{call:?}: {messages:?}");
            } else if call.allowed_in(state) {
                assert!(!illegal, "{call:?} in {state:?} is allowed, yet: {messages:?}");
                // Allowed calls with valid arguments succeed, except where the
                // variable's own rule refuses (a fixed parameter in Step Mode, a
                // structural parameter outside Configuration Mode).
                let variable_rule = matches!(
                    (call, state),
                    (Call::SetInt32 | Call::SetBoolean, State::StepMode) | (Call::SetUInt64, State::Instantiated | State::InitializationMode | State::StepMode)
                );
                if variable_rule {
                    assert_eq!(status, ERROR, "{call:?} in {state:?}");
                } else {
                    assert_eq!(status, OK, "{call:?} in {state:?}: {messages:?}");
                }
            } else {
                assert_eq!(status, ERROR, "{call:?} in {state:?}");
                assert!(illegal, "{call:?} in {state:?}: {messages:?}");
            }
            checked += 1;
            unsafe {
                let mut saved = saved;
                ffi::free_fmu_state::<Lag3>(helper, &mut saved);
                ffi::free_instance::<Lag3>(helper);
                ffi::free_instance::<Lag3>(c);
            }
        }
        // fmi3FreeInstance is accepted in every state, even after fmi3Fatal.
        let log = Log::default();
        let c = instance_in(&log, state);
        unsafe { ffi::free_instance::<Lag3>(c) };
        assert!(log.take().is_empty(), "freeing in {state:?} logs nothing");
    }
    assert_eq!(checked, 7 * 70);
}
