//! The whole call-sequence table through the C entry points: every FMI 2.0 function
//! that takes an instance, called in every state the `Lag` test model can reach
//! (Instantiated, InitializationMode, StepComplete, Terminated, Error after a failed
//! step, Fatal after a panic), checked against the FMI 2.0 standard's Co-Simulation
//! state machine (section 4.2.4) as written out independently below, against
//! `fmi2::instance::CALL_SEQUENCE`, and for the state the instance is left in.
//! Plus `fmi2Reset` from every state.
//!
//! StepInProgress, StepFailed and StepCanceled are not reachable: every step of these
//! FMUs completes synchronously (a failed step is fmi2Error, not fmi2Discard), so no
//! test can put an instance there; the table is still compared for them.

mod common;

use std::ptr::{null, null_mut};

use common::*;
use fmi2::ffi::{self, fmi2Component, fmi2FMUstate};
use fmi2::instance::{CALL_SEQUENCE, status_kind};
use fmi2::{Call, State};

/// The step every driver takes; Terminated is reached at this time.
const H: f64 = 0.01;

/// Every call of `fmi2::Call` with its name in the FMI 2.0 header. The match has no
/// wildcard, so a new `Call` variant does not compile until it is listed here too.
fn c_name(call: Call) -> &'static str {
    match call {
        Call::SetDebugLogging => "fmi2SetDebugLogging",
        Call::FreeInstance => "fmi2FreeInstance",
        Call::SetupExperiment => "fmi2SetupExperiment",
        Call::EnterInitializationMode => "fmi2EnterInitializationMode",
        Call::ExitInitializationMode => "fmi2ExitInitializationMode",
        Call::Terminate => "fmi2Terminate",
        Call::Reset => "fmi2Reset",
        Call::GetReal => "fmi2GetReal",
        Call::GetInteger => "fmi2GetInteger",
        Call::GetBoolean => "fmi2GetBoolean",
        Call::GetString => "fmi2GetString",
        Call::SetReal => "fmi2SetReal",
        Call::SetInteger => "fmi2SetInteger",
        Call::SetBoolean => "fmi2SetBoolean",
        Call::SetString => "fmi2SetString",
        Call::GetFMUstate => "fmi2GetFMUstate",
        Call::SetFMUstate => "fmi2SetFMUstate",
        Call::FreeFMUstate => "fmi2FreeFMUstate",
        Call::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
        Call::SerializeFMUstate => "fmi2SerializeFMUstate",
        Call::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
        Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
        Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
        Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
        Call::DoStep => "fmi2DoStep",
        Call::CancelStep => "fmi2CancelStep",
        Call::GetStatus => "fmi2GetStatus",
        Call::GetRealStatus => "fmi2GetRealStatus",
        Call::GetIntegerStatus => "fmi2GetIntegerStatus",
        Call::GetBooleanStatus => "fmi2GetBooleanStatus",
        Call::GetStringStatus => "fmi2GetStringStatus",
    }
}

/// Every call, in the order of the standard's table.
const ALL_CALLS: [Call; 31] = [
    Call::SetDebugLogging,
    Call::FreeInstance,
    Call::SetupExperiment,
    Call::EnterInitializationMode,
    Call::ExitInitializationMode,
    Call::Terminate,
    Call::Reset,
    Call::GetReal,
    Call::GetInteger,
    Call::GetBoolean,
    Call::GetString,
    Call::SetReal,
    Call::SetInteger,
    Call::SetBoolean,
    Call::SetString,
    Call::GetFMUstate,
    Call::SetFMUstate,
    Call::FreeFMUstate,
    Call::SerializedFMUstateSize,
    Call::SerializeFMUstate,
    Call::DeSerializeFMUstate,
    Call::GetDirectionalDerivative,
    Call::SetRealInputDerivatives,
    Call::GetRealOutputDerivatives,
    Call::DoStep,
    Call::CancelStep,
    Call::GetStatus,
    Call::GetRealStatus,
    Call::GetIntegerStatus,
    Call::GetBooleanStatus,
    Call::GetStringStatus,
];

/// The states a test can put a `Lag` instance in.
const REACHABLE: [State; 6] =
    [State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated, State::Error, State::Fatal];

/// The FMI 2.0 standard's Co-Simulation table (section 4.2.4, "Co-Simulation state
/// machine"), written out from the standard, not from `CALL_SEQUENCE`: whether `call`
/// may be made in `state`. The one deliberate extension of the export layer,
/// `fmi2FreeInstance` after fmi2Fatal, is not in here; the caller adds it.
fn standard_allows(call: Call, state: State) -> bool {
    use State::*;
    let states: &[State] = match call {
        Call::SetDebugLogging => {
            &[Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error]
        }
        Call::FreeInstance
        | Call::Reset
        | Call::GetFMUstate
        | Call::SetFMUstate
        | Call::FreeFMUstate
        | Call::SerializedFMUstateSize
        | Call::SerializeFMUstate
        | Call::DeSerializeFMUstate => {
            &[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        Call::SetupExperiment | Call::EnterInitializationMode => &[Instantiated],
        Call::ExitInitializationMode => &[InitializationMode],
        Call::Terminate => &[StepComplete, StepFailed],
        Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString | Call::GetDirectionalDerivative => {
            &[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        Call::SetReal | Call::SetInteger | Call::SetBoolean | Call::SetString | Call::SetRealInputDerivatives => {
            &[Instantiated, InitializationMode, StepComplete]
        }
        Call::GetRealOutputDerivatives => &[StepComplete, StepFailed, StepCanceled, Terminated, Error],
        Call::DoStep => &[StepComplete],
        Call::CancelStep => &[StepInProgress],
        Call::GetStatus
        | Call::GetRealStatus
        | Call::GetIntegerStatus
        | Call::GetBooleanStatus
        | Call::GetStringStatus => &[StepComplete, StepInProgress, StepFailed, Terminated],
    };
    states.contains(&state)
}

/// The standard's table plus the layer's documented extension.
fn expected_allowed(call: Call, state: State) -> bool {
    standard_allows(call, state) || (call == Call::FreeInstance && state == State::Fatal)
}

fn get_real(c: fmi2Component, vr: u32) -> (i32, f64) {
    let mut v = f64::NAN;
    let s = unsafe { ffi::get_real::<Lag>(c, &vr, 1, &mut v) };
    (s, v)
}

fn set_real(c: fmi2Component, vr: u32, v: f64) -> i32 {
    unsafe { ffi::set_real::<Lag>(c, &vr, 1, &v) }
}

/// An instance in a given state, with an FMU state taken right after instantiation
/// and that state serialized, for the FMU-state functions to work on.
struct Fixture {
    c: fmi2Component,
    snapshot: fmi2FMUstate,
    serialized: Vec<u8>,
}

impl Fixture {
    /// Free the snapshot through a helper instance (the fixture's own may be Fatal,
    /// where fmi2FreeFMUstate is refused) and the fixture's instance, unless freed.
    fn release(mut self, instance_freed: bool) {
        self.release_snapshot();
        if !instance_freed {
            unsafe { ffi::free_instance::<Lag>(self.c) };
        }
        assert!(take_log().iter().all(|(s, _, _)| *s < ERROR), "releasing the fixture failed");
    }

    fn release_snapshot(&mut self) {
        if !self.snapshot.is_null() {
            let cb = callbacks();
            let helper = instantiate("helper", &cb);
            unsafe {
                assert_eq!(ffi::free_fmu_state::<Lag>(helper, &mut self.snapshot), OK, "{:?}", take_log());
                ffi::free_instance::<Lag>(helper);
            }
        }
    }
}

/// A fresh instance driven into `state`, with `gain` = 3 and `u` = 0.5 set away from
/// their start values (2 and 1), so that a reset has something to undo.
fn instance_in(state: State) -> fmi2Component {
    let mut fixture = fixture_in(state);
    fixture.release_snapshot();
    fixture.c
}

/// [`instance_in`] with the FMU state of the instance right after instantiation.
fn fixture_in(state: State) -> Fixture {
    let cb = callbacks();
    let c = instantiate("seq", &cb);
    assert!(!c.is_null(), "instantiation failed: {:?}", take_log());
    let mut snapshot = null_mut();
    let mut n = 0;
    unsafe {
        assert_eq!(ffi::get_fmu_state::<Lag>(c, &mut snapshot), OK, "fmi2GetFMUstate after instantiation");
        assert!(!snapshot.is_null());
        assert_eq!(ffi::serialized_fmu_state_size::<Lag>(c, snapshot, &mut n), OK);
        assert!(n > 0, "a serialized state holds at least its header");
        let mut serialized = vec![0u8; n];
        assert_eq!(ffi::serialize_fmu_state::<Lag>(c, snapshot, serialized.as_mut_ptr().cast(), n), OK);
        assert!(take_log().iter().all(|(s, _, _)| *s < ERROR));
        let fixture = Fixture { c, snapshot, serialized };
        assert_eq!(set_real(c, VR_GAIN, 3.0), OK);
        assert_eq!(set_real(c, VR_U, 0.5), OK);
        assert_eq!(ffi::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 1, 1.0), OK);
        if state == State::Instantiated {
            return fixture;
        }
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
        if state == State::InitializationMode {
            take_log();
            return fixture;
        }
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), OK);
        match state {
            State::StepComplete => {}
            State::Terminated => {
                assert_eq!(ffi::do_step::<Lag>(c, 0.0, H, 1), OK);
                assert_eq!(ffi::simple::<Lag>(c, Call::Terminate), OK);
            }
            // The Lag model fails a step with u = -1 and panics in a step with u = 42.
            State::Error => {
                assert_eq!(set_real(c, VR_U, -1.0), OK);
                assert_eq!(ffi::do_step::<Lag>(c, 0.0, H, 1), ERROR);
            }
            State::Fatal => {
                assert_eq!(set_real(c, VR_U, 42.0), OK);
                assert_eq!(ffi::do_step::<Lag>(c, 0.0, H, 1), FATAL);
            }
            other => panic!("state {other:?} cannot be reached by the Lag model"),
        }
        take_log();
        fixture
    }
}

/// Which state the instance is in, told apart by three calls that change nothing:
/// fmi2GetReal (readable states), fmi2SetString with no values (writable states) and
/// fmi2GetRealStatus (status states). Their pattern differs between every two
/// reachable states. Empties the log.
fn observed_state(c: fmi2Component) -> State {
    let readable = get_real(c, VR_Y).0 == OK;
    let writable = unsafe { ffi::set_string::<Lag>(c, null(), 0, null()) } == OK;
    let mut t = 0.0;
    let status = unsafe { ffi::get_real_status::<Lag>(c, status_kind::LAST_SUCCESSFUL_TIME, &mut t) } == OK;
    take_log();
    match (readable, writable, status) {
        (false, true, false) => State::Instantiated,
        (true, true, false) => State::InitializationMode,
        (true, true, true) => State::StepComplete,
        (true, false, true) => State::Terminated,
        (true, false, false) => State::Error,
        (false, false, false) => State::Fatal,
        pattern => panic!("no reachable state answers (GetReal, SetString, GetRealStatus) = {pattern:?}"),
    }
}

/// What one call returned: its status and the messages logged with status ≥ Error.
struct Outcome {
    status: Option<i32>,
    errors: Vec<String>,
}

/// Make `call` on the fixture's instance with valid arguments for the `Lag` model
/// (value references of the right type, non-NULL arrays, the current time for
/// fmi2DoStep, the fixture's FMU state and its serialization).
/// `fmi2FreeInstance` returns nothing: its status is `None`, and the instance is gone.
///
/// # Safety
/// The fixture's instance is live.
unsafe fn invoke(fixture: &mut Fixture, call: Call) -> Outcome {
    let c = fixture.c;
    take_log();
    let status = unsafe {
        match call {
            Call::SetDebugLogging => Some(ffi::set_debug_logging::<Lag>(c, 1, 0, null())),
            Call::FreeInstance => {
                ffi::free_instance::<Lag>(c);
                None
            }
            Call::SetupExperiment => Some(ffi::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 1, 1.0)),
            Call::EnterInitializationMode
            | Call::ExitInitializationMode
            | Call::Terminate
            | Call::Reset
            | Call::CancelStep
            | Call::GetDirectionalDerivative
            | Call::SetRealInputDerivatives
            | Call::GetRealOutputDerivatives => Some(ffi::simple::<Lag>(c, call)),
            Call::GetFMUstate
            | Call::SetFMUstate
            | Call::FreeFMUstate
            | Call::SerializedFMUstateSize
            | Call::SerializeFMUstate
            | Call::DeSerializeFMUstate => Some(fmu_state_call(fixture, call)),
            Call::GetReal => Some(get_real(c, VR_Y).0),
            Call::GetInteger => {
                let mut v = 0;
                Some(ffi::get_integer::<Lag>(c, &VR_ORDER, 1, &mut v))
            }
            Call::GetBoolean => {
                let mut v = 0;
                Some(ffi::get_boolean::<Lag>(c, &VR_ENABLED, 1, &mut v))
            }
            // The model has no String variables: zero of them is the valid call.
            Call::GetString => Some(ffi::get_string::<Lag>(c, null(), 0, null_mut())),
            Call::SetString => Some(ffi::set_string::<Lag>(c, null(), 0, null())),
            Call::SetReal => Some(set_real(c, VR_U, 0.5)),
            Call::SetInteger => Some(ffi::set_integer::<Lag>(c, &VR_ORDER, 1, &2)),
            Call::SetBoolean => Some(ffi::set_boolean::<Lag>(c, &VR_ENABLED, 1, &0)),
            Call::DoStep => Some(ffi::do_step::<Lag>(c, 0.0, H, 1)),
            Call::GetStatus | Call::GetIntegerStatus | Call::GetStringStatus => {
                Some(ffi::unavailable_status::<Lag>(c, call, status_kind::DO_STEP_STATUS))
            }
            Call::GetRealStatus => {
                let mut t = f64::NAN;
                Some(ffi::get_real_status::<Lag>(c, status_kind::LAST_SUCCESSFUL_TIME, &mut t))
            }
            Call::GetBooleanStatus => {
                let mut b = 7;
                Some(ffi::get_boolean_status::<Lag>(c, status_kind::TERMINATED, &mut b))
            }
        }
    };
    let errors = take_log().into_iter().filter(|(s, _, _)| *s >= ERROR).map(|(_, _, m)| m).collect();
    Outcome { status, errors }
}

/// One FMU-state function with valid arguments: the fixture's state (taken right
/// after instantiation) and its serialization. States this call creates are freed
/// again, so that only the call itself is judged; a successful fmi2GetFMUstate must
/// return a non-NULL state, fmi2FreeFMUstate must set the pointer to NULL, and the
/// size must fit the serialization.
///
/// # Safety
/// The fixture's instance is live.
unsafe fn fmu_state_call(fixture: &mut Fixture, call: Call) -> i32 {
    let c = fixture.c;
    unsafe {
        match call {
            Call::GetFMUstate => {
                let mut s = null_mut();
                let status = ffi::get_fmu_state::<Lag>(c, &mut s);
                if status == OK {
                    assert!(!s.is_null(), "fmi2GetFMUstate returned OK and a NULL state");
                    assert_eq!(ffi::free_fmu_state::<Lag>(c, &mut s), OK);
                }
                status
            }
            Call::SetFMUstate => ffi::set_fmu_state::<Lag>(c, fixture.snapshot),
            Call::FreeFMUstate => {
                let status = ffi::free_fmu_state::<Lag>(c, &mut fixture.snapshot);
                if status == OK {
                    assert!(fixture.snapshot.is_null(), "fmi2FreeFMUstate returned OK but left the pointer set");
                }
                status
            }
            Call::SerializedFMUstateSize => {
                let mut n = usize::MAX;
                let status = ffi::serialized_fmu_state_size::<Lag>(c, fixture.snapshot, &mut n);
                if status == OK {
                    assert_eq!(n, fixture.serialized.len(), "the size of the fixture's state");
                }
                status
            }
            Call::SerializeFMUstate => {
                let mut buffer = vec![0u8; fixture.serialized.len()];
                let status =
                    ffi::serialize_fmu_state::<Lag>(c, fixture.snapshot, buffer.as_mut_ptr().cast(), buffer.len());
                if status == OK {
                    assert_eq!(buffer, fixture.serialized, "serializing the same state twice");
                }
                status
            }
            Call::DeSerializeFMUstate => {
                let mut s = null_mut();
                let status = ffi::deserialize_fmu_state::<Lag>(
                    c,
                    fixture.serialized.as_ptr().cast(),
                    fixture.serialized.len(),
                    &mut s,
                );
                if status == OK {
                    assert!(!s.is_null(), "fmi2DeSerializeFMUstate returned OK and a NULL state");
                    assert_eq!(ffi::free_fmu_state::<Lag>(c, &mut s), OK);
                }
                status
            }
            other => unreachable!("{other:?} is not an FMU-state function"),
        }
    }
}

/// The state an allowed call leaves the instance in.
fn successor(call: Call, state: State) -> State {
    match call {
        Call::EnterInitializationMode => State::InitializationMode,
        Call::ExitInitializationMode | Call::DoStep => State::StepComplete,
        Call::Terminate => State::Terminated,
        Call::Reset => State::Instantiated,
        _ => state,
    }
}

/// The status an allowed call must return with the (valid) arguments of [`invoke`].
fn allowed_status(call: Call, state: State) -> i32 {
    match call {
        // The layer has no step that is ever pending: the status queries it cannot
        // answer are fmi2Discard (FMI 2.0: "the requested status is not available").
        Call::GetStatus | Call::GetIntegerStatus | Call::GetStringStatus => DISCARD,
        // Fixed parameters may not be set once initialized; the Lag model has no
        // tunable Integer or Boolean to use instead.
        Call::SetInteger | Call::SetBoolean if state == State::StepComplete => ERROR,
        // Unsupported (capability flags false): refused with a reason, never silently OK.
        Call::GetDirectionalDerivative | Call::SetRealInputDerivatives | Call::GetRealOutputDerivatives => ERROR,
        // Everything else, the FMU-state functions included: the arguments are valid.
        _ => OK,
    }
}

/// The table in `fmi2::instance` is the standard's table (plus the one documented
/// extension) in all nine states, and it lists every call exactly once.
#[test]
fn call_sequence_table_equals_the_standard_in_every_state() {
    assert_eq!(CALL_SEQUENCE.len(), ALL_CALLS.len());
    for call in ALL_CALLS {
        assert_eq!(CALL_SEQUENCE.iter().filter(|(c, _)| *c == call).count(), 1, "{call:?} listed once");
        assert_eq!(call.c_name(), c_name(call), "the layer's name of {call:?}");
        for state in State::ALL {
            assert_eq!(
                call.allowed_in(state),
                expected_allowed(call, state),
                "{} in {state:?}: CALL_SEQUENCE disagrees with the FMI 2.0 table",
                c_name(call)
            );
        }
    }
    // The extension: an importer can always release an instance, even after fmi2Fatal.
    assert!(!standard_allows(Call::FreeInstance, State::Fatal) && Call::FreeInstance.allowed_in(State::Fatal));
}

/// Every function in every reachable state. A call the table forbids returns
/// fmi2Error, logs "illegal call sequence: <function> is not allowed in state
/// <state>" and leaves the state as it was. A call the table allows is never refused
/// as a sequence error; it returns the status the standard gives for it with valid
/// arguments (OK, or Discard for unavailable status kinds, or Error with a reason
/// naming the function for unsupported functions and fixed parameters), and leaves
/// the instance in the successor state of the state machine. The FMU-state functions
/// get a state taken right after instantiation: restoring it returns to Instantiated.
#[test]
fn every_function_in_every_reachable_state_returns_what_the_standard_says() {
    let _g = serial();
    let mut cells = 0;
    for state in REACHABLE {
        let c = instance_in(state);
        assert_eq!(observed_state(c), state, "the driver reaches {state:?}");
        unsafe { ffi::free_instance::<Lag>(c) };
        for call in ALL_CALLS {
            let mut fixture = fixture_in(state);
            let c = fixture.c;
            let name = c_name(call);
            let outcome = unsafe { invoke(&mut fixture, call) };
            let sequence_errors: Vec<&String> =
                outcome.errors.iter().filter(|m| m.contains("illegal call sequence")).collect();
            if expected_allowed(call, state) {
                assert!(sequence_errors.is_empty(), "{name} is allowed in {state:?} but was refused: {sequence_errors:?}");
                match (call, outcome.status) {
                    (Call::FreeInstance, None) => {
                        assert!(outcome.errors.is_empty(), "{name} in {state:?} logged {:?}", outcome.errors);
                        fixture.release(true);
                        cells += 1;
                        continue;
                    }
                    (_, Some(status)) => {
                        let expected = allowed_status(call, state);
                        assert_eq!(
                            status, expected,
                            "{name} in {state:?} returned {status}, expected {expected}; log {:?}",
                            outcome.errors
                        );
                    }
                    (_, None) => unreachable!(),
                }
                if outcome.status == Some(ERROR) {
                    assert!(
                        outcome.errors.iter().any(|m| m.starts_with(name)),
                        "the refusal of {name} in {state:?} names the function: {:?}",
                        outcome.errors
                    );
                }
                let after = observed_state(c);
                if call == Call::SetFMUstate && outcome.status == Some(OK) {
                    // The fixture's state was taken in Instantiated: restoring it goes back there.
                    assert_eq!(after, State::Instantiated, "{name} in {state:?} restored the wrong state");
                } else {
                    let expected = if outcome.status == Some(OK) || outcome.status == Some(DISCARD) {
                        successor(call, state)
                    } else {
                        state
                    };
                    assert_eq!(after, expected, "{name} in {state:?} left the instance in {after:?}");
                }
            } else {
                assert_eq!(outcome.status, Some(ERROR), "{name} is not allowed in {state:?}: must be fmi2Error");
                let wanted = format!("illegal call sequence: {name} is not allowed in state {state:?}");
                assert!(
                    outcome.errors.iter().any(|m| m.contains(&wanted)),
                    "{name} in {state:?}: expected a log line containing `{wanted}`, got {:?}",
                    outcome.errors
                );
                assert_eq!(observed_state(c), state, "a refused {name} changed the state");
            }
            fixture.release(false);
            cells += 1;
        }
    }
    assert_eq!(cells, REACHABLE.len() * ALL_CALLS.len());
}

/// fmi2Reset from every reachable state: allowed everywhere but Fatal. Where allowed
/// it returns OK and the instance is back in Instantiated with the start values
/// (gain = 2 and u = 1 again, after the drivers set 3 and 0.5), and at time 0, so a
/// new run can be set up and stepped from t = 0. After fmi2Fatal it is refused.
#[test]
fn reset_from_every_state_restores_the_start_values_except_after_fatal() {
    let _g = serial();
    for state in REACHABLE {
        let c = instance_in(state);
        let status = unsafe { ffi::simple::<Lag>(c, Call::Reset) };
        let log = take_log();
        if state == State::Fatal {
            assert_eq!(status, ERROR, "reset after fmi2Fatal");
            assert!(
                log.iter().any(|(_, _, m)| m.contains("illegal call sequence: fmi2Reset is not allowed in state Fatal")),
                "{log:?}"
            );
            assert_eq!(observed_state(c), State::Fatal);
        } else {
            assert_eq!(status, OK, "reset from {state:?}: {log:?}");
            assert_eq!(observed_state(c), State::Instantiated, "after a reset from {state:?}");
            unsafe {
                assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
                assert_eq!(get_real(c, VR_GAIN), (OK, 2.0), "gain back at its start value after reset from {state:?}");
                assert_eq!(get_real(c, VR_U), (OK, 1.0), "u back at its start value after reset from {state:?}");
                assert_eq!(get_real(c, VR_Y), (OK, 2.0), "y = gain·u + offset from the start values");
                assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), OK);
                // The clock restarted at 0 (no stop time any more: a long step is fine).
                assert_eq!(ffi::do_step::<Lag>(c, 0.0, 5.0, 1), OK, "after reset from {state:?}: {:?}", take_log());
            }
        }
        unsafe { ffi::free_instance::<Lag>(c) };
        assert!(take_log().iter().all(|(s, _, _)| *s < ERROR), "freeing after reset from {state:?}");
    }
}
