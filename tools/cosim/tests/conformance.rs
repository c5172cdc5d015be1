//! FMI 2.0 conformance of both packaged FMUs, through their shared libraries:
//!
//! 1. Randomised call sequences with random arguments (proptest), checked against a
//!    mirrored model of the Co-Simulation state machine that predicts, call by call,
//!    which calls must be refused and which must succeed.
//! 2. Eight instances of each FMU stepped in parallel threads give bit-identical
//!    results to the same eight run one after the other.
//! 3. Repeated instantiate/free cycles.
//!
//! The random sequences use the raw function table (`Fmu::functions`): the safe
//! `Instance` wrapper refuses calls after an error itself, which is exactly what these
//! tests must not do.

mod common;

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::io::Write as _;
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::{Barrier, Mutex};
use std::time::{Duration, Instant};

use cosim::ffi::{self as raw, Functions, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate};
use cosim::{Causality, Fmu, Instance, ModelDescription, Variability, VariableKind};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

use common::{fmu_dir, plant_fmu};

const OK: i32 = 0;
const DISCARD: i32 = 2;
const ERROR: i32 = 3;
const FATAL: i32 = 4;

fn controller_fmu() -> PathBuf {
    let path = fmu_dir().join("DieCushionController.fmu");
    assert!(path.is_file(), "{} not found: build the FMUs with `cargo xtask dist`", path.display());
    path
}

// ---------------------------------------------------------------------------------
// A logger for raw instances.

type ForwardFn = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// The component environment of a raw instance: cosim's C logger (`cosim_logger`)
/// formats the message and calls the function in the first field.
#[repr(C)]
struct Sink {
    forward: ForwardFn,
    messages: Mutex<Vec<(i32, String)>>,
}

unsafe extern "C" fn forward(env: *mut c_void, _name: *const c_char, status: c_int, _cat: *const c_char, msg: *const c_char) {
    // SAFETY: the environment is the Sink handed to fmi2Instantiate, alive until after
    // fmi2FreeInstance; the message is NULL or NUL-terminated for the call.
    let (sink, text) = unsafe {
        (&*(env as *const Sink), if msg.is_null() { String::new() } else { CStr::from_ptr(msg).to_string_lossy().into_owned() })
    };
    let mut messages = sink.messages.lock().unwrap_or_else(|e| e.into_inner());
    if messages.len() < 10_000 {
        messages.push((status, text));
    }
}

impl Sink {
    fn new() -> Box<Sink> {
        Box::new(Sink { forward, messages: Mutex::new(Vec::new()) })
    }

    fn take(&self) -> Vec<(i32, String)> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

fn callbacks_for(sink: &Sink) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: Some(raw::cosim_logger),
        allocateMemory: Some(raw::calloc),
        freeMemory: Some(raw::free),
        stepFinished: None,
        componentEnvironment: sink as *const Sink as *mut c_void,
    })
}

// ---------------------------------------------------------------------------------
// The mirrored state machine.

/// The FMI 2.0 Co-Simulation states an instance of these FMUs can be in (no step is
/// ever pending, so StepInProgress, StepFailed and StepCanceled are unreachable).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    Fatal,
}

/// The functions of the table that take an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    StatusQuery,
}

/// The standard's table (FMI 2.0, section 4.2.4) for the reachable states, plus the
/// export layer's one extension (fmi2FreeInstance after fmi2Fatal).
fn allowed(f: F, s: St) -> bool {
    use St::*;
    let states: &[St] = match f {
        F::SetDebugLogging => &[Instantiated, InitializationMode, StepComplete, Terminated, Error],
        F::FreeInstance => &[Instantiated, InitializationMode, StepComplete, Terminated, Error, Fatal],
        F::Reset | F::FmuState => &[Instantiated, InitializationMode, StepComplete, Terminated, Error],
        F::SetupExperiment | F::EnterInitializationMode => &[Instantiated],
        F::ExitInitializationMode => &[InitializationMode],
        F::Terminate | F::DoStep => &[StepComplete],
        F::Get | F::GetDirectionalDerivative => &[InitializationMode, StepComplete, Terminated, Error],
        F::Set | F::SetRealInputDerivatives => &[Instantiated, InitializationMode, StepComplete],
        F::GetRealOutputDerivatives => &[StepComplete, Terminated, Error],
        F::CancelStep => &[],
        F::StatusQuery => &[StepComplete, Terminated],
    };
    states.contains(&s)
}

/// What the mirror knows about the instance. `None` means "unknown" (after a
/// successful fmi2SetFMUstate, which restores a clock and stop time from the past).
#[derive(Clone, Copy, Debug)]
struct Mirror {
    state: St,
    time: Option<f64>,
    start: Option<f64>,
    stop: Option<Option<f64>>,
}

impl Mirror {
    fn fresh() -> Self {
        Mirror { state: St::Instantiated, time: Some(0.0), start: Some(0.0), stop: Some(None) }
    }
}

/// The factor from a variable's interface unit to SI, for the units whose factor
/// exceeds 1 (a finite value can overflow only through those): the layer refuses
/// values whose SI value is not finite.
fn si_factor(var: &cosim::ScalarVariable) -> f64 {
    match var.unit.as_deref() {
        Some("bar" | "bar/s") => 1e5,
        Some("Hz") => std::f64::consts::TAU,
        _ => 1.0,
    }
}

/// The layer's communication-point tolerance (ARCHITECTURE.md, "The path of one
/// fmi2DoStep call").
fn tolerance(t: f64) -> f64 {
    1e-12 + 64.0 * f64::EPSILON * t.abs()
}

/// What a call must return.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Exactly this status.
    Is(i32),
    /// fmi2OK, fmi2Warning, fmi2Discard or fmi2Error. Never fmi2Fatal: in these FMUs
    /// it only comes from a panic caught at the layer's boundary, an internal error
    /// that no call sequence or argument may provoke.
    Legal,
}

// ---------------------------------------------------------------------------------
// Random operations.

/// Value references and the two array pointers of a get/set call.
#[derive(Clone, Debug)]
struct Arrays {
    vrs: Vec<u32>,
    null_vrs: bool,
    null_values: bool,
}

#[derive(Clone, Copy, Debug)]
enum TimeArg {
    /// The FMU's own time.
    Exact,
    /// Near the tolerance, on both sides of it: `time + k·1e-14·max(1, |time|)`.
    Drift(i8),
    /// Grossly off.
    Off(f64),
    /// Any value at all.
    Raw(f64),
}

#[derive(Clone, Copy, Debug)]
enum StopArg {
    Undefined,
    After(f64),
    Raw(f64),
}

#[derive(Clone, Copy, Debug)]
enum Categories {
    All,
    Known,
    Unknown,
    NullArray,
    NullEntry,
}

#[derive(Clone, Copy, Debug)]
enum StatusFn {
    Status,
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Copy, Debug)]
enum Mutation {
    None,
    Truncate(f64),
    Flip(f64, u8),
    Append(u8),
}

#[derive(Clone, Copy, Debug)]
enum BadInstantiate {
    WrongGuid,
    NullGuid,
    EmptyName,
    NullName,
    ModelExchange,
    NullCallbacks,
}

#[derive(Clone, Debug)]
enum Op {
    SetDebugLogging(bool, Categories),
    SetupExperiment(f64, StopArg),
    Enter,
    Exit,
    Terminate,
    Reset,
    CancelStep,
    DoStep(TimeArg, f64),
    GetReal(Arrays),
    GetInteger(Arrays),
    GetBoolean(Arrays),
    GetString(Arrays),
    SetReal(Arrays, Vec<f64>),
    SetInteger(Arrays, Vec<i32>),
    SetBoolean(Arrays, Vec<i32>),
    SetString(Arrays),
    Status(StatusFn, i32, bool),
    Derivative(u8),
    GetState { null_out: bool, reuse: bool },
    SetState(usize),
    FreeState(usize),
    StateSize(usize),
    SerializeRoundTrip(usize, Mutation),
    DeserializeGarbage(Vec<u8>),
    FreeAndInstantiate(bool),
    InstantiateBad(BadInstantiate),
}

fn real_value() -> BoxedStrategy<f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        3 => 0.0..2000.0f64,
        1 => 1e-9..1e-3f64,
        1 => prop::sample::select(vec![
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, -1.0, 1.0, 1e300, -1e300,
            f64::MIN_POSITIVE, f64::MAX, -f64::MAX, 1e305, 5e-324, 0.8e9, 400.0, 401.0, 1e-7, 1e-5,
        ]),
        1 => any::<f64>(),
    ]
    .boxed()
}

fn int_value() -> BoxedStrategy<i32> {
    prop_oneof![
        3 => -3..300i32,
        1 => prop::sample::select(vec![0, 1, 2, 3, 4, 5, -1, i32::MIN, i32::MAX, 50, 51, 99, 100, 200, 201, 1000, 1001]),
    ]
    .boxed()
}

fn arrays(n_vars: u32, len: usize) -> impl Strategy<Value = Arrays> {
    let vr = prop_oneof![8 => 0..n_vars, 1 => n_vars..n_vars + 10, 1 => Just(u32::MAX)];
    (prop::collection::vec(vr, len), prop::bool::weighted(0.05), prop::bool::weighted(0.05))
        .prop_map(|(vrs, null_vrs, null_values)| Arrays { vrs, null_vrs, null_values })
}

fn with_values<T: std::fmt::Debug + Clone>(
    n_vars: u32,
    value: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = (Arrays, Vec<T>)> {
    (0..5usize).prop_flat_map(move |len| (arrays(n_vars, len), prop::collection::vec(value.clone(), len)))
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => prop::sample::select(vec![1e-3, 1e-3, 5e-4, 2e-3, 5e-3]),
        2 => 1e-6..1e-2f64,
        2 => prop::sample::select(vec![
            0.0, -0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e6, f64::MAX, 5e-324, f64::MIN_POSITIVE,
        ]),
        1 => any::<f64>(),
    ]
}

fn time_arg() -> impl Strategy<Value = TimeArg> {
    prop_oneof![
        8 => Just(TimeArg::Exact),
        2 => any::<i8>().prop_map(TimeArg::Drift),
        1 => prop::sample::select(vec![1.0, -1.0, 1e-3, 1e9]).prop_map(TimeArg::Off),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), any::<f64>()].prop_map(TimeArg::Raw),
    ]
}

fn op(n_vars: u32) -> impl Strategy<Value = Op> {
    let start = prop_oneof![
        6 => Just(0.0),
        1 => prop::sample::select(vec![0.5, -1.0, 1e9, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        1 => any::<f64>(),
    ];
    let stop = prop_oneof![
        2 => Just(StopArg::Undefined),
        3 => prop::sample::select(vec![0.01, 0.03, 1.0, 0.0, -1.0]).prop_map(StopArg::After),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), any::<f64>()].prop_map(StopArg::Raw),
    ];
    let categories = prop::sample::select(vec![
        Categories::All,
        Categories::Known,
        Categories::Unknown,
        Categories::NullArray,
        Categories::NullEntry,
    ]);
    let status_fn =
        prop::sample::select(vec![StatusFn::Status, StatusFn::Real, StatusFn::Integer, StatusFn::Boolean, StatusFn::String]);
    let mutation = prop_oneof![
        2 => Just(Mutation::None),
        1 => (0.0..1.0f64).prop_map(Mutation::Truncate),
        2 => (0.0..1.0f64, 1..=255u8).prop_map(|(at, x)| Mutation::Flip(at, x)),
        1 => any::<u8>().prop_map(Mutation::Append),
    ];
    let bad = prop::sample::select(vec![
        BadInstantiate::WrongGuid,
        BadInstantiate::NullGuid,
        BadInstantiate::EmptyName,
        BadInstantiate::NullName,
        BadInstantiate::ModelExchange,
        BadInstantiate::NullCallbacks,
    ]);
    let slot = 0..4usize;
    prop_oneof![
        1 => (any::<bool>(), categories).prop_map(|(on, c)| Op::SetDebugLogging(on, c)),
        3 => (start, stop).prop_map(|(s, t)| Op::SetupExperiment(s, t)),
        4 => Just(Op::Enter),
        4 => Just(Op::Exit),
        2 => Just(Op::Terminate),
        2 => Just(Op::Reset),
        1 => Just(Op::CancelStep),
        20 => (time_arg(), step_size()).prop_map(|(t, h)| Op::DoStep(t, h)),
        3 => (0..5usize).prop_flat_map(move |n| arrays(n_vars, n)).prop_map(Op::GetReal),
        1 => (0..5usize).prop_flat_map(move |n| arrays(n_vars, n)).prop_map(Op::GetInteger),
        1 => (0..5usize).prop_flat_map(move |n| arrays(n_vars, n)).prop_map(Op::GetBoolean),
        1 => (0..3usize).prop_flat_map(move |n| arrays(n_vars, n)).prop_map(Op::GetString),
        6 => with_values(n_vars, real_value()).prop_map(|(a, v)| Op::SetReal(a, v)),
        2 => with_values(n_vars, int_value()).prop_map(|(a, v)| Op::SetInteger(a, v)),
        1 => with_values(n_vars, prop::sample::select(vec![0, 1, 2, -1])).prop_map(|(a, v)| Op::SetBoolean(a, v)),
        1 => (0..3usize).prop_flat_map(move |n| arrays(n_vars, n)).prop_map(Op::SetString),
        2 => (status_fn, -1..5i32, prop::bool::weighted(0.1)).prop_map(|(f, k, null)| Op::Status(f, k, null)),
        1 => (0..3u8).prop_map(Op::Derivative),
        3 => (prop::bool::weighted(0.1), prop::bool::weighted(0.2)).prop_map(|(null_out, reuse)| Op::GetState { null_out, reuse }),
        3 => slot.clone().prop_map(Op::SetState),
        1 => slot.clone().prop_map(Op::FreeState),
        1 => slot.clone().prop_map(Op::StateSize),
        2 => (slot, mutation).prop_map(|(s, m)| Op::SerializeRoundTrip(s, m)),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(Op::DeserializeGarbage),
        1 => any::<bool>().prop_map(Op::FreeAndInstantiate),
        1 => bad.prop_map(Op::InstantiateBad),
    ]
}

/// A case starts like a real importer does, most of the time, so that the random
/// calls reach the running states often: instantiate, set up with a short stop time,
/// enter and leave initialization mode; then the random operations.
fn case(n_vars: u32) -> impl Strategy<Value = Vec<Op>> {
    let prologue = prop_oneof![
        1 => Just(vec![]),
        3 => Just(vec![Op::SetupExperiment(0.0, StopArg::After(0.03)), Op::Enter, Op::Exit]),
    ];
    (prologue, prop::collection::vec(op(n_vars), 1..60)).prop_map(|(mut p, ops)| {
        p.extend(ops);
        p
    })
}

// ---------------------------------------------------------------------------------
// The harness.

/// Budgets that keep a case short: at most this much simulated time per case, and the
/// parameters that set the cost of a simulated second never made more expensive than
/// their defaults (an accepted value beyond the limit is replaced by the limit, so the
/// refusal of invalid values is still exercised).
const SIMULATED_TIME_BUDGET: f64 = 0.03;
const REAL_FLOORS: [(&str, f64); 2] = [("solver_step", 2e-5), ("sample_time", 1e-3)];
const INTEGER_CEILINGS: [(&str, i32); 2] = [("prediction_horizon", 30), ("max_iterations", 50)];

/// A call that takes this long is a hang: the watchdog prints the case so far and
/// aborts the test process (a hang cannot be failed any other way).
const HANG: Duration = Duration::from_secs(20);

/// The running case of each fuzzing thread, for the watchdog: when its current
/// operation started and the trail so far.
static RUNNING: Mutex<Vec<(String, Instant, Vec<String>)>> = Mutex::new(Vec::new());

fn watchdog_note(fmu: &str, trail: &[String]) {
    let mut running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
    running.retain(|(f, _, _)| f != fmu);
    running.push((fmu.to_string(), Instant::now(), trail.to_vec()));
}

fn start_watchdog() {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        std::thread::spawn(|| {
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
                if let Some((fmu, _, trail)) = running.iter().find(|(_, t, _)| t.elapsed() > HANG) {
                    // Straight to stderr: the test harness's capture would lose it on abort.
                    let _ = writeln!(
                        std::io::stderr(),
                        "{fmu}: a call has run for over {HANG:?}: a hang. The case so far:\n  {}",
                        trail.join("\n  ")
                    );
                    std::process::abort();
                }
            }
        });
    });
}

/// Counts over all cases of one FMU.
#[derive(Debug, Default)]
struct Stats {
    cases: usize,
    calls: usize,
    refused_sequence: usize,
    statuses: BTreeMap<i32, usize>,
    steps_run: usize,
    skipped_steps: usize,
    states_restored: usize,
}

/// One FMU under test: its function table and model description.
struct Subject<'a> {
    f: &'a Functions,
    md: &'a ModelDescription,
    resource_uri: CString,
    guid: CString,
}

/// One raw instance with the memory its callbacks point to.
struct Live {
    c: fmi2Component,
    sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

struct Harness<'a, 's> {
    subject: &'a Subject<'a>,
    stats: &'s mut Stats,
    live: Option<Live>,
    mirror: Mirror,
    /// FMU states made by fmi2GetFMUstate or fmi2DeSerializeFMUstate, not yet freed.
    slots: Vec<fmi2FMUstate>,
    budget: f64,
    /// What happened, for the failure message.
    trail: Vec<String>,
}

fn fail(message: String) -> TestCaseError {
    TestCaseError::fail(message)
}

impl<'a, 's> Harness<'a, 's> {
    fn instantiate(&mut self, logging: bool) -> Result<(), TestCaseError> {
        let sink = Sink::new();
        let callbacks = callbacks_for(&sink);
        let name = c"conformance";
        // SAFETY: every pointer is to a NUL-terminated string or to the callbacks, kept
        // alive in `Live` until after fmi2FreeInstance.
        let c = unsafe {
            (self.subject.f.instantiate)(
                name.as_ptr(),
                raw::FMI2_COSIMULATION,
                self.subject.guid.as_ptr(),
                self.subject.resource_uri.as_ptr(),
                &*callbacks,
                raw::fmi2False,
                if logging { raw::fmi2True } else { raw::fmi2False },
            )
        };
        if c.is_null() {
            return Err(fail(format!("fmi2Instantiate returned NULL: {:?}", sink.take())));
        }
        self.live = Some(Live { c, sink, _callbacks: callbacks });
        self.mirror = Mirror::fresh();
        self.slots.clear();
        Ok(())
    }

    /// Free the outstanding FMU states (where the state machine allows it) and the
    /// instance.
    fn release(&mut self) {
        let Some(live) = self.live.take() else { return };
        let f = self.subject.f;
        for mut s in self.slots.drain(..) {
            // SAFETY: `s` was returned by this FMU and not freed; refused after Fatal.
            unsafe { (f.free_fmu_state)(live.c, &mut s) };
        }
        // SAFETY: a live instance, never used again.
        unsafe { (f.free_instance)(live.c) };
        drop(live);
    }

    fn c(&self) -> fmi2Component {
        self.live.as_ref().expect("an instance is live").c
    }

    fn variable(&self, vr: u32) -> Option<&cosim::ScalarVariable> {
        self.subject.md.variables.iter().find(|v| v.value_reference == vr)
    }

    /// Judge one call: record its status, check it against the expectation, and for
    /// every fmi2Error or fmi2Fatal require a logged reason naming the function (and,
    /// for a refused call sequence with valid pointers, the words "illegal call
    /// sequence" and the state).
    fn judge(&mut self, name: &str, status: i32, expect: Expect, sequence: bool, pointers_valid: bool) -> Result<(), TestCaseError> {
        self.stats.calls += 1;
        *self.stats.statuses.entry(status).or_default() += 1;
        let log = self.live.as_ref().map(|l| l.sink.take()).unwrap_or_default();
        self.trail.push(format!("{name} -> {status} (mirror {:?}) {:?}", self.mirror.state, log.last()));
        if !(0..=4).contains(&status) {
            return Err(fail(format!("{name} returned {status}, which is no fmi2Status")));
        }
        match expect {
            Expect::Is(want) if status != want => {
                return Err(fail(format!(
                    "{name} in {:?} returned {status}, the state machine and arguments require {want}; log {log:?}",
                    self.mirror.state
                )));
            }
            Expect::Legal if status == FATAL => {
                return Err(fail(format!("{name} in {:?} returned fmi2Fatal (a panic in the FMU): {log:?}", self.mirror.state)));
            }
            _ => {}
        }
        if status >= ERROR {
            let named = log.iter().any(|(s, m)| *s >= ERROR && m.contains(name));
            if !named {
                return Err(fail(format!("{name} returned {status} without logging an error naming it: {log:?}")));
            }
            if sequence && pointers_valid {
                self.stats.refused_sequence += 1;
                let wanted = format!("illegal call sequence: {name} is not allowed in state {:?}", self.mirror.state);
                if !log.iter().any(|(_, m)| m.contains(&wanted)) {
                    return Err(fail(format!("{name} refused without `{wanted}`: {log:?}")));
                }
            }
        }
        Ok(())
    }

    /// The state and clock the FMU reports, from three calls that change nothing:
    /// fmi2GetReal of no variables (readable states), fmi2SetString of no variables
    /// (writable states) and fmi2GetRealStatus(fmi2LastSuccessfulTime) (the states
    /// after initialization). The pattern differs between any two reachable states.
    fn probe(&mut self) -> Result<(St, Option<f64>), TestCaseError> {
        let f = self.subject.f;
        let c = self.c();
        let mut t = f64::NAN;
        // SAFETY: a live instance; no arrays are read or written for n = 0.
        let (readable, writable, status) = unsafe {
            (
                (f.get_real)(c, null(), 0, null_mut()) == OK,
                (f.set_string)(c, null(), 0, null()) == OK,
                (f.get_real_status)(c, 2, &mut t) == OK,
            )
        };
        self.live.as_ref().expect("live").sink.take();
        let state = match (readable, writable, status) {
            (false, true, false) => St::Instantiated,
            (true, true, false) => St::InitializationMode,
            (true, true, true) => St::StepComplete,
            (true, false, true) => St::Terminated,
            (true, false, false) => St::Error,
            (false, false, false) => St::Fatal,
            pattern => return Err(fail(format!("no state answers (GetReal, SetString, GetRealStatus) = {pattern:?}"))),
        };
        Ok((state, status.then_some(t)))
    }

    /// After every operation: the instance still answers, and it is in the state (and
    /// at the time) the mirror predicts. Where the mirror cannot know (after a restored
    /// FMU state, or an allowed call whose success depends on the model), it adopts
    /// what the FMU reports, as long as that is a state the call could lead to.
    fn verify(&mut self, adopt: &[St]) -> Result<(), TestCaseError> {
        if self.live.is_none() {
            return Ok(());
        }
        let (state, time) = self.probe()?;
        if state != self.mirror.state {
            if adopt.contains(&state) {
                self.mirror.state = state;
            } else {
                return Err(fail(format!("the FMU is in {state:?}, the state machine says {:?}", self.mirror.state)));
            }
        }
        if let Some(t) = time {
            match self.mirror.time {
                Some(m) if m.to_bits() != t.to_bits() && !(m.is_nan() && t.is_nan()) => {
                    return Err(fail(format!("fmi2GetRealStatus says t = {t}, the mirror expects {m}")));
                }
                _ => self.mirror.time = Some(t),
            }
        }
        Ok(())
    }

    /// Replace accepted values that would make simulated time more expensive than the
    /// defaults (see [`REAL_FLOORS`]).
    fn cheapen_reals(&self, arrays: &Arrays, values: &mut [f64]) {
        for (vr, v) in arrays.vrs.iter().zip(values.iter_mut()) {
            if let Some(var) = self.variable(*vr)
                && let Some((_, floor)) = REAL_FLOORS.iter().find(|(n, _)| *n == var.name)
                && v.is_finite()
                && var.min.is_none_or(|m| *v >= m)
                && *v < *floor
            {
                *v = *floor;
            }
        }
    }

    fn cheapen_integers(&self, arrays: &Arrays, values: &mut [i32]) {
        for (vr, v) in arrays.vrs.iter().zip(values.iter_mut()) {
            if let Some(var) = self.variable(*vr)
                && let Some((_, ceiling)) = INTEGER_CEILINGS.iter().find(|(n, _)| *n == var.name)
                && var.max.is_none_or(|m| f64::from(*v) <= m)
                && *v > *ceiling
            {
                *v = *ceiling;
            }
        }
    }

    /// Whether a get of `arrays` of one of `kinds` must succeed in an allowed state.
    fn get_ok(&self, arrays: &Arrays, kinds: &[VariableKind]) -> bool {
        let n = arrays.vrs.len();
        (n == 0 || !(arrays.null_vrs || arrays.null_values))
            && arrays.vrs.iter().all(|&vr| self.variable(vr).is_some_and(|v| kinds.contains(&v.kind)))
    }

    /// Whether `var` may be set now (FMI 2.0: inputs and parameters before
    /// initialization; inputs and tunable parameters afterwards).
    fn settable(&self, var: &cosim::ScalarVariable) -> bool {
        match var.causality {
            Causality::Input => true,
            Causality::Parameter => self.mirror.state != St::StepComplete || var.variability == Variability::Tunable,
            _ => false,
        }
    }

    fn in_range(var: &cosim::ScalarVariable, v: f64) -> bool {
        var.min.is_none_or(|m| v >= m) && var.max.is_none_or(|m| v <= m)
    }

    fn int_valid(&self, var: &cosim::ScalarVariable, v: i32) -> bool {
        match var.kind {
            VariableKind::Enumeration => var
                .declared_type
                .as_deref()
                .and_then(|t| self.subject.md.enumeration(t))
                .is_some_and(|e| e.items.iter().any(|(_, x)| *x == v)),
            _ => Self::in_range(var, f64::from(v)),
        }
    }

    /// Read back what a successful set wrote, where the state allows reading: the last
    /// value set for each variable.
    fn read_back(&mut self, kind: VariableKind, vrs: &[u32], expected: &[f64]) -> Result<(), TestCaseError> {
        if !allowed(F::Get, self.mirror.state) || vrs.is_empty() {
            return Ok(());
        }
        let mut last: BTreeMap<u32, f64> = BTreeMap::new();
        for (vr, v) in vrs.iter().zip(expected) {
            last.insert(*vr, *v);
        }
        let f = self.subject.f;
        let c = self.c();
        let vrs: Vec<u32> = last.keys().copied().collect();
        let (status, got): (i32, Vec<f64>) = match kind {
            VariableKind::Real => {
                let mut out = vec![f64::NAN; vrs.len()];
                // SAFETY: arrays of vrs.len() elements.
                let s = unsafe { (f.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                (s, out)
            }
            VariableKind::Boolean => {
                let mut out = vec![7; vrs.len()];
                // SAFETY: arrays of vrs.len() elements.
                let s = unsafe { (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                (s, out.into_iter().map(f64::from).collect())
            }
            _ => {
                let mut out = vec![-7; vrs.len()];
                // SAFETY: arrays of vrs.len() elements.
                let s = unsafe { (f.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                (s, out.into_iter().map(f64::from).collect())
            }
        };
        self.judge("fmi2Get (read back)", status, Expect::Is(OK), false, true)?;
        for ((vr, want), got) in last.iter().zip(got) {
            // Interface ↔ SI conversion rounds; subnormal values may underflow to 0.
            let close = got == *want || (got - want).abs() <= 1e-12 * want.abs() || (got - want).abs() < 1e-300;
            if !close {
                let name = self.variable(*vr).map_or("?", |v| v.name.as_str()).to_string();
                return Err(fail(format!("{name} (vr {vr}) was set to {want} (OK) but reads back {got}")));
            }
        }
        Ok(())
    }

    fn run(&mut self, ops: &[Op]) -> Result<(), TestCaseError> {
        self.instantiate(false)?;
        for op in ops {
            let started = Instant::now();
            self.trail.push(format!("{op:?}"));
            watchdog_note(&self.subject.md.model_name, &self.trail);
            self.apply(op)?;
            if started.elapsed() > Duration::from_secs(5) {
                return Err(fail(format!("{op:?} took {:?}: a hang in the making", started.elapsed())));
            }
        }
        Ok(())
    }

    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let f = self.subject.f;
        let c = self.c();
        let state = self.mirror.state;
        let legal = |fun: F| allowed(fun, state);
        // Each arm makes the call(s), judges them, updates the mirror, and says which
        // states the probe may find if the mirror could not predict the outcome.
        let adopt: Vec<St> = match op {
            Op::SetDebugLogging(on, cats) => {
                let known = c"logStatusError";
                let unknown = c"logNothingAtAll";
                let (n, ptr, valid): (usize, Vec<raw::fmi2String>, bool) = match cats {
                    Categories::All => (0, vec![], true),
                    Categories::Known => (1, vec![known.as_ptr()], true),
                    Categories::Unknown => (1, vec![unknown.as_ptr()], false),
                    Categories::NullArray => (1, vec![], false),
                    Categories::NullEntry => (1, vec![null()], false),
                };
                let p = if matches!(cats, Categories::NullArray) { null() } else { ptr.as_ptr() };
                // SAFETY: `p` is NULL or holds `n` string pointers (NULL or valid).
                let s = unsafe { (f.set_debug_logging)(c, i32::from(*on), n, p) };
                let expect = Expect::Is(if legal(F::SetDebugLogging) && valid { OK } else { ERROR });
                self.judge("fmi2SetDebugLogging", s, expect, !legal(F::SetDebugLogging), valid)?;
                vec![]
            }
            Op::SetupExperiment(start, stop) => {
                let (defined, stop_value) = match stop {
                    StopArg::Undefined => (false, 0.0),
                    StopArg::After(d) => (true, start + d),
                    StopArg::Raw(x) => (true, *x),
                };
                // SAFETY: plain values.
                let s = unsafe { (f.setup_experiment)(c, raw::fmi2False, 0.0, *start, i32::from(defined), stop_value) };
                let valid = start.is_finite() && (!defined || (stop_value.is_finite() && stop_value >= *start));
                let ok = legal(F::SetupExperiment) && valid;
                self.judge("fmi2SetupExperiment", s, Expect::Is(if ok { OK } else { ERROR }), !legal(F::SetupExperiment), true)?;
                if ok {
                    self.mirror.start = Some(*start);
                    self.mirror.time = Some(*start);
                    self.mirror.stop = Some(defined.then_some(stop_value));
                }
                vec![]
            }
            Op::Enter => {
                // SAFETY: a live instance.
                let s = unsafe { (f.enter_initialization_mode)(c) };
                let ok = legal(F::EnterInitializationMode);
                self.judge("fmi2EnterInitializationMode", s, Expect::Is(if ok { OK } else { ERROR }), !ok, true)?;
                if ok {
                    self.mirror.state = St::InitializationMode;
                }
                vec![]
            }
            Op::Exit => {
                // SAFETY: a live instance.
                let s = unsafe { (f.exit_initialization_mode)(c) };
                let ok = legal(F::ExitInitializationMode);
                // The parameter set as a whole is checked here: it may be refused.
                self.judge("fmi2ExitInitializationMode", s, if ok { Expect::Legal } else { Expect::Is(ERROR) }, !ok, true)?;
                if ok && s == OK {
                    self.mirror.state = St::StepComplete;
                    self.mirror.time = self.mirror.start;
                }
                if ok && s == FATAL {
                    self.mirror.state = St::Fatal;
                }
                vec![]
            }
            Op::Terminate => {
                // SAFETY: a live instance.
                let s = unsafe { (f.terminate)(c) };
                let ok = legal(F::Terminate);
                self.judge("fmi2Terminate", s, Expect::Is(if ok { OK } else { ERROR }), !ok, true)?;
                if ok {
                    self.mirror.state = St::Terminated;
                }
                vec![]
            }
            Op::Reset => {
                // SAFETY: a live instance.
                let s = unsafe { (f.reset)(c) };
                let ok = legal(F::Reset);
                self.judge("fmi2Reset", s, Expect::Is(if ok { OK } else { ERROR }), !ok, true)?;
                if ok {
                    self.mirror = Mirror::fresh();
                }
                vec![]
            }
            Op::CancelStep => {
                // SAFETY: a live instance.
                let s = unsafe { (f.cancel_step)(c) };
                // Only allowed while a step is pending, which never happens here.
                let ok = legal(F::CancelStep);
                self.judge("fmi2CancelStep", s, Expect::Is(if ok { OK } else { ERROR }), !ok, true)?;
                vec![]
            }
            Op::DoStep(t_arg, h) => return self.do_step(*t_arg, *h),
            Op::GetReal(a) | Op::GetInteger(a) | Op::GetBoolean(a) | Op::GetString(a) => {
                let n = a.vrs.len();
                let vr_ptr = if a.null_vrs { null() } else { a.vrs.as_ptr() };
                let mut reals = vec![0.0f64; n];
                let mut ints = vec![0i32; n];
                let mut strings: Vec<raw::fmi2String> = vec![null(); n];
                let (name, kinds, s) = match op {
                    Op::GetReal(_) => {
                        let p = if a.null_values { null_mut() } else { reals.as_mut_ptr() };
                        // SAFETY: each pointer is NULL or holds n elements.
                        ("fmi2GetReal", &[VariableKind::Real][..], unsafe { (f.get_real)(c, vr_ptr, n, p) })
                    }
                    Op::GetInteger(_) => {
                        let p = if a.null_values { null_mut() } else { ints.as_mut_ptr() };
                        // SAFETY: as above.
                        let kinds = &[VariableKind::Integer, VariableKind::Enumeration][..];
                        ("fmi2GetInteger", kinds, unsafe { (f.get_integer)(c, vr_ptr, n, p) })
                    }
                    Op::GetBoolean(_) => {
                        let p = if a.null_values { null_mut() } else { ints.as_mut_ptr() };
                        // SAFETY: as above.
                        ("fmi2GetBoolean", &[VariableKind::Boolean][..], unsafe { (f.get_boolean)(c, vr_ptr, n, p) })
                    }
                    _ => {
                        let p = if a.null_values { null_mut() } else { strings.as_mut_ptr() };
                        // SAFETY: as above.
                        ("fmi2GetString", &[VariableKind::String][..], unsafe { (f.get_string)(c, vr_ptr, n, p) })
                    }
                };
                let ok = legal(F::Get) && self.get_ok(a, kinds);
                let pointers_valid = n == 0 || !(a.null_vrs || a.null_values);
                self.judge(name, s, Expect::Is(if ok { OK } else { ERROR }), !legal(F::Get), pointers_valid)?;
                if s == OK && matches!(op, Op::GetBoolean(_)) && ints.iter().any(|&b| b != 0 && b != 1) {
                    return Err(fail(format!("fmi2GetBoolean returned {ints:?}: not fmi2True/fmi2False")));
                }
                vec![]
            }
            Op::SetReal(a, values) => {
                let mut values = values.clone();
                self.cheapen_reals(a, &mut values);
                let n = a.vrs.len();
                let vr_ptr = if a.null_vrs { null() } else { a.vrs.as_ptr() };
                let v_ptr = if a.null_values { null() } else { values.as_ptr() };
                // SAFETY: each pointer is NULL or holds n elements.
                let s = unsafe { (f.set_real)(c, vr_ptr, n, v_ptr) };
                let pointers_valid = n == 0 || !(a.null_vrs || a.null_values);
                let values_ok = a.vrs.iter().zip(&values).all(|(&vr, &v)| {
                    self.variable(vr).is_some_and(|var| {
                        var.kind == VariableKind::Real
                            && self.settable(var)
                            && v.is_finite()
                            && (v * si_factor(var)).is_finite()
                            && Self::in_range(var, v)
                    })
                });
                let ok = legal(F::Set) && pointers_valid && values_ok;
                self.judge("fmi2SetReal", s, Expect::Is(if ok { OK } else { ERROR }), !legal(F::Set), pointers_valid)?;
                if ok {
                    self.read_back(VariableKind::Real, &a.vrs, &values)?;
                }
                vec![]
            }
            Op::SetInteger(a, values) | Op::SetBoolean(a, values) => {
                let boolean = matches!(op, Op::SetBoolean(..));
                let mut values = values.clone();
                if !boolean {
                    self.cheapen_integers(a, &mut values);
                }
                let n = a.vrs.len();
                let vr_ptr = if a.null_vrs { null() } else { a.vrs.as_ptr() };
                let v_ptr = if a.null_values { null() } else { values.as_ptr() };
                // SAFETY: each pointer is NULL or holds n elements.
                let s = unsafe {
                    if boolean { (f.set_boolean)(c, vr_ptr, n, v_ptr) } else { (f.set_integer)(c, vr_ptr, n, v_ptr) }
                };
                let pointers_valid = n == 0 || !(a.null_vrs || a.null_values);
                let values_ok = a.vrs.iter().zip(&values).all(|(&vr, &v)| {
                    self.variable(vr).is_some_and(|var| {
                        self.settable(var)
                            && if boolean {
                                var.kind == VariableKind::Boolean
                            } else {
                                matches!(var.kind, VariableKind::Integer | VariableKind::Enumeration) && self.int_valid(var, v)
                            }
                    })
                });
                let ok = legal(F::Set) && pointers_valid && values_ok;
                let name = if boolean { "fmi2SetBoolean" } else { "fmi2SetInteger" };
                self.judge(name, s, Expect::Is(if ok { OK } else { ERROR }), !legal(F::Set), pointers_valid)?;
                if ok {
                    let (kind, expected): (VariableKind, Vec<f64>) = if boolean {
                        (VariableKind::Boolean, values.iter().map(|&b| f64::from(i32::from(b != 0))).collect())
                    } else {
                        (VariableKind::Integer, values.iter().map(|&v| f64::from(v)).collect())
                    };
                    self.read_back(kind, &a.vrs, &expected)?;
                }
                vec![]
            }
            Op::SetString(a) => {
                let n = a.vrs.len();
                let texts: Vec<CString> = (0..n).map(|i| CString::new(format!("text {i}")).expect("no NUL")).collect();
                let ptrs: Vec<raw::fmi2String> = texts.iter().map(|t| t.as_ptr()).collect();
                let vr_ptr = if a.null_vrs { null() } else { a.vrs.as_ptr() };
                let v_ptr = if a.null_values { null() } else { ptrs.as_ptr() };
                // SAFETY: each pointer is NULL or holds n elements.
                let s = unsafe { (f.set_string)(c, vr_ptr, n, v_ptr) };
                // These FMUs have no String variables: only the empty set succeeds.
                let ok = legal(F::Set) && n == 0;
                let pointers_valid = n == 0 || !(a.null_vrs || a.null_values);
                self.judge("fmi2SetString", s, Expect::Is(if ok { OK } else { ERROR }), !legal(F::Set), pointers_valid)?;
                vec![]
            }
            Op::Status(which, kind, null_out) => {
                let ok = legal(F::StatusQuery);
                let mut real = f64::NAN;
                let mut int = -7;
                let mut text: raw::fmi2String = null();
                // SAFETY: each output pointer is NULL or writable.
                let (name, s, expected) = unsafe {
                    match which {
                        StatusFn::Real => {
                            let p = if *null_out { null_mut() } else { &mut real };
                            let want = if *null_out || !ok { ERROR } else if *kind == 2 { OK } else { DISCARD };
                            ("fmi2GetRealStatus", (f.get_real_status)(c, *kind, p), want)
                        }
                        StatusFn::Boolean => {
                            let p = if *null_out { null_mut() } else { &mut int };
                            let want = if *null_out || !ok { ERROR } else if *kind == 3 { OK } else { DISCARD };
                            ("fmi2GetBooleanStatus", (f.get_boolean_status)(c, *kind, p), want)
                        }
                        // No step is ever pending: these are never available.
                        StatusFn::Status => {
                            let p = if *null_out { null_mut() } else { &mut int };
                            ("fmi2GetStatus", (f.get_status)(c, *kind, p), if ok { DISCARD } else { ERROR })
                        }
                        StatusFn::Integer => {
                            let p = if *null_out { null_mut() } else { &mut int };
                            ("fmi2GetIntegerStatus", (f.get_integer_status)(c, *kind, p), if ok { DISCARD } else { ERROR })
                        }
                        StatusFn::String => {
                            let p = if *null_out { null_mut() } else { &mut text };
                            ("fmi2GetStringStatus", (f.get_string_status)(c, *kind, p), if ok { DISCARD } else { ERROR })
                        }
                    }
                };
                let pointers_valid = !*null_out || matches!(which, StatusFn::Status | StatusFn::Integer | StatusFn::String);
                self.judge(name, s, Expect::Is(expected), !ok, pointers_valid)?;
                if s == OK && matches!(which, StatusFn::Real) && self.mirror.time.is_some_and(|t| t.to_bits() != real.to_bits()) {
                    return Err(fail(format!("fmi2LastSuccessfulTime is {real}, the mirror says {:?}", self.mirror.time)));
                }
                if s == OK && matches!(which, StatusFn::Boolean) && int != 0 {
                    return Err(fail("fmi2Terminated is true, but these FMUs never ask to terminate".into()));
                }
                vec![]
            }
            Op::Derivative(which) => {
                // Not supported (the capability flags say so): refused in every state.
                // SAFETY: n = 0, so no array is touched.
                let (name, fun, s) = unsafe {
                    match which {
                        0 => (
                            "fmi2GetDirectionalDerivative",
                            F::GetDirectionalDerivative,
                            (f.get_directional_derivative)(c, null(), 0, null(), 0, null(), null_mut()),
                        ),
                        1 => (
                            "fmi2SetRealInputDerivatives",
                            F::SetRealInputDerivatives,
                            (f.set_real_input_derivatives)(c, null(), 0, null(), null()),
                        ),
                        _ => (
                            "fmi2GetRealOutputDerivatives",
                            F::GetRealOutputDerivatives,
                            (f.get_real_output_derivatives)(c, null(), 0, null(), null_mut()),
                        ),
                    }
                };
                self.judge(name, s, Expect::Is(ERROR), !legal(fun), true)?;
                vec![]
            }
            Op::GetState { null_out, reuse } => {
                let ok = legal(F::FmuState);
                let reuse = *reuse && !self.slots.is_empty();
                let mut s_ptr: fmi2FMUstate = if reuse { self.slots[0] } else { null_mut() };
                let out: *mut fmi2FMUstate = if *null_out { null_mut() } else { &mut s_ptr };
                // SAFETY: `out` is NULL or points to NULL or to a live state of this FMU.
                let s = unsafe { (f.get_fmu_state)(c, out) };
                let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
                self.judge("fmi2GetFMUstate", s, expect, !ok, !*null_out)?;
                if s == OK && !*null_out {
                    if s_ptr.is_null() {
                        return Err(fail("fmi2GetFMUstate returned OK and a NULL state".into()));
                    }
                    if reuse {
                        if s_ptr != self.slots[0] {
                            self.slots[0] = s_ptr;
                        }
                    } else {
                        self.slots.push(s_ptr);
                    }
                }
                vec![]
            }
            Op::SetState(i) => {
                let ok = legal(F::FmuState);
                let state_ptr = self.slots.get(i % self.slots.len().max(1)).copied().unwrap_or(null_mut());
                // SAFETY: NULL or a live state of this FMU.
                let s = unsafe { (f.set_fmu_state)(c, state_ptr) };
                let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
                self.judge("fmi2SetFMUstate", s, expect, !ok, !state_ptr.is_null())?;
                if ok && s == OK {
                    // The clock, the stop time and the state come from the saved state.
                    self.stats.states_restored += 1;
                    self.mirror.time = None;
                    self.mirror.start = None;
                    self.mirror.stop = None;
                    vec![St::Instantiated, St::InitializationMode, St::StepComplete, St::Terminated, St::Error]
                } else if ok && s == FATAL {
                    self.mirror.state = St::Fatal;
                    vec![]
                } else {
                    vec![]
                }
            }
            Op::FreeState(i) => {
                let ok = legal(F::FmuState);
                let index = i % self.slots.len().max(1);
                let mut none: fmi2FMUstate = null_mut();
                let slot: *mut fmi2FMUstate = match self.slots.get_mut(index) {
                    Some(p) => p,
                    None => &mut none, // a pointer to NULL: nothing to free, fine by the standard
                };
                // SAFETY: points to NULL or to a live state of this FMU.
                let s = unsafe { (f.free_fmu_state)(c, slot) };
                let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
                self.judge("fmi2FreeFMUstate", s, expect, !ok, true)?;
                if s == OK && index < self.slots.len() {
                    if !self.slots[index].is_null() {
                        return Err(fail("fmi2FreeFMUstate returned OK but did not set the state to NULL".into()));
                    }
                    self.slots.remove(index);
                }
                vec![]
            }
            Op::StateSize(i) => {
                let ok = legal(F::FmuState);
                let state_ptr = self.slots.get(i % self.slots.len().max(1)).copied().unwrap_or(null_mut());
                let mut size = usize::MAX;
                // SAFETY: NULL or a live state; `size` is writable.
                let s = unsafe { (f.serialized_fmu_state_size)(c, state_ptr, &mut size) };
                let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
                self.judge("fmi2SerializedFMUstateSize", s, expect, !ok, !state_ptr.is_null())?;
                vec![]
            }
            Op::SerializeRoundTrip(i, mutation) => return self.serialize_round_trip(*i, *mutation),
            Op::DeserializeGarbage(bytes) => {
                let ok = legal(F::FmuState);
                let mut out: fmi2FMUstate = null_mut();
                // SAFETY: `bytes` holds bytes.len() bytes; `out` is writable.
                let s = unsafe { (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut out) };
                let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
                self.judge("fmi2DeSerializeFMUstate", s, expect, !ok, !bytes.is_empty())?;
                if s == OK && !out.is_null() {
                    self.slots.push(out);
                }
                vec![]
            }
            Op::FreeAndInstantiate(logging) => {
                // fmi2FreeInstance is allowed in every reachable state (after fmi2Fatal by
                // the layer's extension) and returns nothing: the next instance must work.
                assert!(legal(F::FreeInstance));
                self.release();
                self.instantiate(*logging)?;
                vec![]
            }
            Op::InstantiateBad(kind) => {
                self.instantiate_bad(*kind)?;
                vec![]
            }
        };
        self.verify(&adopt)
    }

    fn do_step(&mut self, t_arg: TimeArg, h: f64) -> Result<(), TestCaseError> {
        let f = self.subject.f;
        let c = self.c();
        let m = self.mirror;
        let legal = allowed(F::DoStep, m.state);
        let base = m.time.unwrap_or(0.0);
        let t = match t_arg {
            TimeArg::Exact => base,
            TimeArg::Drift(k) => base + f64::from(k) * 1e-14 * base.abs().max(1.0),
            TimeArg::Off(d) => base + d,
            TimeArg::Raw(x) => x,
        };
        // A step must also advance the clock: t + h == t is refused.
        let h_ok = h.is_finite() && h > 0.0 && t + h != t;
        // Known to be refused by the arguments (None: the mirror does not know the clock).
        let t_ok = m.time.map(|time| t.is_finite() && (t - time).abs() <= tolerance(time));
        let stop_ok = match m.stop {
            Some(None) => Some(true),
            Some(Some(stop)) => Some(t + h <= stop + tolerance(stop)),
            None => None,
        };
        let refused = !legal || !h_ok || t_ok == Some(false) || stop_ok == Some(false);
        if !refused && h > self.budget {
            // Would run: beyond the case's simulated-time budget, not a conformance matter.
            self.stats.skipped_steps += 1;
            return Ok(());
        }
        // SAFETY: plain values.
        let s = unsafe { (f.do_step)(c, t, h, raw::fmi2True) };
        let certain = t_ok.is_some() && stop_ok.is_some();
        let expect = if refused { Expect::Is(ERROR) } else { Expect::Legal };
        self.judge("fmi2DoStep", s, expect, !legal, true)?;
        let mut adopt = vec![];
        if !refused {
            self.budget -= h;
            self.stats.steps_run += 1;
            match s {
                OK => self.mirror.time = if certain { Some(t + h) } else { None },
                FATAL => self.mirror.state = St::Fatal,
                // Refused by an argument the mirror did not know, or a failed step.
                _ if !certain => {
                    self.mirror.time = None;
                    adopt = vec![St::StepComplete, St::Error];
                }
                _ => self.mirror.state = St::Error,
            }
        }
        self.verify(&adopt)
    }

    fn serialize_round_trip(&mut self, i: usize, mutation: Mutation) -> Result<(), TestCaseError> {
        let f = self.subject.f;
        let c = self.c();
        let ok = allowed(F::FmuState, self.mirror.state);
        let expect = if ok { Expect::Legal } else { Expect::Is(ERROR) };
        let Some(&state_ptr) = self.slots.get(i % self.slots.len().max(1)) else { return Ok(()) };
        let mut size = 0usize;
        // SAFETY: a live state of this FMU; `size` is writable.
        let s = unsafe { (f.serialized_fmu_state_size)(c, state_ptr, &mut size) };
        self.judge("fmi2SerializedFMUstateSize", s, expect, !ok, true)?;
        if s != OK {
            return self.verify(&[]);
        }
        if size == 0 || size > 1 << 24 {
            return Err(fail(format!("fmi2SerializedFMUstateSize says {size} bytes")));
        }
        let mut buffer = vec![0u8; size];
        // SAFETY: `buffer` holds `size` bytes.
        let s = unsafe { (f.serialize_fmu_state)(c, state_ptr, buffer.as_mut_ptr().cast(), size) };
        self.judge("fmi2SerializeFMUstate", s, expect, !ok, true)?;
        if s != OK {
            return self.verify(&[]);
        }
        match mutation {
            Mutation::None => {}
            Mutation::Truncate(at) => buffer.truncate((at * size as f64) as usize),
            Mutation::Flip(at, x) => {
                let k = ((at * size as f64) as usize).min(size - 1);
                buffer[k] ^= x;
            }
            Mutation::Append(b) => buffer.push(b),
        }
        let mut out: fmi2FMUstate = null_mut();
        // SAFETY: `buffer` holds buffer.len() bytes; `out` is writable.
        let s = unsafe { (f.deserialize_fmu_state)(c, buffer.as_ptr().cast(), buffer.len(), &mut out) };
        self.judge("fmi2DeSerializeFMUstate", s, expect, !ok, !buffer.is_empty())?;
        if matches!(mutation, Mutation::None) && ok && s != OK {
            return Err(fail(format!("an intact serialized state ({size} bytes) was refused")));
        }
        if s == OK && !out.is_null() {
            self.slots.push(out);
        }
        self.verify(&[])
    }

    /// fmi2Instantiate with one argument wrong returns NULL (and must not crash).
    fn instantiate_bad(&mut self, kind: BadInstantiate) -> Result<(), TestCaseError> {
        let f = self.subject.f;
        let sink = Sink::new();
        let callbacks = callbacks_for(&sink);
        let wrong = c"{00000000-0000-0000-0000-000000000000}";
        let name = c"bad";
        let empty = c"";
        let (n, ty, guid, cb): (*const c_char, i32, *const c_char, *const fmi2CallbackFunctions) = match kind {
            BadInstantiate::WrongGuid => (name.as_ptr(), raw::FMI2_COSIMULATION, wrong.as_ptr(), &*callbacks),
            BadInstantiate::NullGuid => (name.as_ptr(), raw::FMI2_COSIMULATION, null(), &*callbacks),
            BadInstantiate::EmptyName => (empty.as_ptr(), raw::FMI2_COSIMULATION, self.subject.guid.as_ptr(), &*callbacks),
            BadInstantiate::NullName => (null(), raw::FMI2_COSIMULATION, self.subject.guid.as_ptr(), &*callbacks),
            BadInstantiate::ModelExchange => (name.as_ptr(), 0, self.subject.guid.as_ptr(), &*callbacks),
            BadInstantiate::NullCallbacks => (name.as_ptr(), raw::FMI2_COSIMULATION, self.subject.guid.as_ptr(), null()),
        };
        // SAFETY: each pointer is NULL or valid for the call.
        let c = unsafe { (f.instantiate)(n, ty, guid, self.subject.resource_uri.as_ptr(), cb, raw::fmi2False, raw::fmi2False) };
        self.stats.calls += 1;
        if !c.is_null() {
            // SAFETY: the FMU returned an instance; free it before failing.
            unsafe { (f.free_instance)(c) };
            return Err(fail(format!("fmi2Instantiate with {kind:?} returned an instance")));
        }
        Ok(())
    }
}

/// How many random cases run per FMU (unless `PROPTEST_CASES` says otherwise).
const CASES: u32 = 300;
/// The generator's seed (unless `PROPTEST_RNG_SEED` says otherwise).
const SEED: u64 = 0x00c0_ffee_2026;

fn fuzz(path: PathBuf) -> Stats {
    let fmu = Fmu::load(&path).unwrap();
    let subject = Subject {
        f: fmu.functions().expect("an FMI 2.0 FMU"),
        md: fmu.model(),
        resource_uri: CString::new(fmu.resource_uri()).unwrap(),
        guid: CString::new(fmu.model().guid.as_str()).unwrap(),
    };
    let n_vars = u32::try_from(fmu.model().variables.len()).unwrap();
    let stats = RefCell::new(Stats::default());
    start_watchdog();
    // A fixed seed keeps CI reproducible; PROPTEST_RNG_SEED and PROPTEST_CASES explore.
    let mut config = Config { failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_CASES").is_none() {
        config.cases = CASES;
    }
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = RngSeed::Fixed(SEED);
    }
    let cases = config.cases;
    let seed = config.rng_seed;
    let mut runner = TestRunner::new(config);
    let started = Instant::now();
    let result = runner.run(&case(n_vars), |ops| {
        let mut stats = stats.borrow_mut();
        stats.cases += 1;
        let mut harness = Harness {
            subject: &subject,
            stats: &mut stats,
            live: None,
            mirror: Mirror::fresh(),
            slots: Vec::new(),
            budget: SIMULATED_TIME_BUDGET,
            trail: Vec::new(),
        };
        let outcome = harness.run(&ops);
        let trail = std::mem::take(&mut harness.trail);
        harness.release();
        outcome.map_err(|e| fail(format!("{e}\ntrail (op, then call -> status, mirror state, last log line):\n  {}", trail.join("\n  "))))
    });
    RUNNING.lock().unwrap_or_else(|e| e.into_inner()).retain(|(f, _, _)| *f != fmu.model().model_name);
    let stats = stats.into_inner();
    // Straight to stderr, so the count shows without --nocapture too.
    let _ = writeln!(
        std::io::stderr(),
        "{}: {} cases ({} incl. shrinking, seed {seed:?}) in {:.1} s: {} calls, statuses {:?}, {} refused as \
         illegal sequences, {} steps run ({} skipped for the time budget), {} FMU states restored",
        fmu.model().model_name,
        cases,
        stats.cases,
        started.elapsed().as_secs_f64(),
        stats.calls,
        stats.statuses,
        stats.refused_sequence,
        stats.steps_run,
        stats.skipped_steps,
        stats.states_restored
    );
    if let Err(e) = result {
        panic!("{}: {e}", fmu.model().model_name);
    }
    stats
}

/// Random call sequences with random arguments against the plant FMU: no crash, no
/// hang, every status an fmi2Status; each call the mirrored state machine (or its
/// arguments) rules out returns fmi2Error with a message naming the function (and the
/// state, for a sequence error); each call it rules in returns OK where the standard
/// fixes the outcome; after every call the FMU still answers and is in the predicted
/// state at the predicted time.
#[test]
fn random_call_sequences_against_the_plant() {
    let stats = fuzz(plant_fmu());
    assert!(stats.cases >= 100, "cases ran: {stats:?}");
    assert!(stats.refused_sequence > 100, "the sequences exercise refusals: {stats:?}");
    assert!(stats.steps_run > 100, "the sequences reach stepping: {stats:?}");
}

/// The same against the controller FMU.
#[test]
fn random_call_sequences_against_the_controller() {
    let stats = fuzz(controller_fmu());
    assert!(stats.cases >= 100, "cases ran: {stats:?}");
    assert!(stats.refused_sequence > 100, "the sequences exercise refusals: {stats:?}");
    assert!(stats.steps_run > 100, "the sequences reach stepping: {stats:?}");
}

// ---------------------------------------------------------------------------------
// Findings of the random sequences, kept as plain tests.

/// Found by the random sequences (shrunk): in initialization mode a parameter may hold
/// a value that only `fmi2ExitInitializationMode` refuses (the standard lets the
/// importer fix it until then). Saving that state and restoring it must not be fatal:
/// the restore either succeeds or is refused, the instance stays usable in
/// initialization mode, and leaving it then names the bad parameter.
fn restoring_a_state_from_initialization_mode(path: PathBuf, name: &str, value: f64) {
    let fmu = Fmu::load(&path).unwrap();
    let f = fmu.functions().expect("an FMI 2.0 FMU");
    let sink = Sink::new();
    let callbacks = callbacks_for(&sink);
    let guid = CString::new(fmu.model().guid.as_str()).unwrap();
    let uri = CString::new(fmu.resource_uri()).unwrap();
    let vr = fmu.model().variable(name).unwrap().value_reference;
    // SAFETY: valid strings and callbacks that outlive the instance; arrays of one.
    unsafe {
        let c = (f.instantiate)(c"restore".as_ptr(), raw::FMI2_COSIMULATION, guid.as_ptr(), uri.as_ptr(), &*callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!((f.set_real)(c, &vr, 1, &value), OK, "{name} = {value} is accepted before initialization");
        assert_eq!((f.enter_initialization_mode)(c), OK);
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!((f.get_fmu_state)(c, &mut state), OK, "{:?}", sink.take());
        let status = (f.set_fmu_state)(c, state);
        let log = sink.take();
        assert!(status == OK || status == ERROR, "fmi2SetFMUstate returned {status}: {log:?}");
        // Still in initialization mode: values can be read, and leaving it names the
        // parameter.
        assert_eq!((f.get_real)(c, &vr, 1, &mut 0.0), OK, "the instance still answers");
        assert_eq!((f.exit_initialization_mode)(c), ERROR, "{name} = {value} is refused on leaving initialization mode");
        let log = sink.take();
        assert!(log.iter().any(|(_, m)| m.contains(name)), "the refusal names {name}: {log:?}");
        assert_eq!((f.free_fmu_state)(c, &mut state), OK);
        (f.free_instance)(c);
    }
}

#[test]
fn restoring_a_plant_state_saved_before_its_parameters_validate_is_not_fatal() {
    restoring_a_state_from_initialization_mode(plant_fmu(), "piston_area", -0.0);
}

#[test]
fn restoring_a_controller_state_saved_before_its_parameters_validate_is_not_fatal() {
    restoring_a_state_from_initialization_mode(controller_fmu(), "speed_max", 0.0);
}

/// Found by the random sequences: a finite value in interface units whose SI value
/// overflows (1.8e308 bar is 1.8e313 Pa) must not slip past the finiteness check: it
/// is refused, or it reads back finite. Checked on an input of each FMU and on a
/// tunable parameter of the plant, once running.
#[test]
fn finite_interface_values_that_overflow_in_si_units_are_refused() {
    for (path, name) in
        [(controller_fmu(), "pressure"), (controller_fmu(), "pressure_ref"), (plant_fmu(), "pressure_noise")]
    {
        let fmu = Fmu::load(&path).unwrap();
        let mut i = fmu.instantiate("overflow").unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        if i.set_real_by_name(name, f64::MAX).is_ok() {
            let back = i.get_real_by_name(name).unwrap();
            assert!(back.is_finite(), "{}: {name} = {:e} bar was accepted and reads back {back}", fmu.model().model_name, f64::MAX);
        }
    }
}

/// Found by the random sequences (shrunk): the layer accepts a communication point
/// within 1e-12 s + 64 ulps of the FMU's clock, which at t = 1e15 s is 14 s (it was
/// once 1e-9·|t| = 10⁶ s there, and catching up 10⁹ samples hung). A step of 1 ms from
/// a point 1 s ahead must finish promptly (about 1000 controller samples); the step
/// runs in a thread and must finish within 10 s.
#[test]
fn a_step_from_a_tolerated_communication_point_at_a_large_time_does_not_hang() {
    let fmu = Fmu::load(controller_fmu()).unwrap();
    let mut c = fmu.instantiate("late").unwrap();
    let start = 1e15;
    c.setup_experiment(None, start, None).unwrap();
    c.enter_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let current = start + 1.0; // within the tolerance of 64 ulps of 1e15 (14 s)
        let status = c.do_step(current, 1e-3).map(|_| ()).map_err(|e| e.to_string());
        let _ = done.send(status);
        // A thread that never finishes is left to the end of the test process.
        std::mem::forget(c);
    });
    match finished.recv_timeout(Duration::from_secs(10)) {
        Ok(status) => eprintln!("the step returned {status:?}"),
        Err(_) => panic!(
            "fmi2DoStep(t = {:e}, h = 1e-3) after fmi2SetupExperiment(startTime = {start:e}) has not returned in 10 s",
            start + 1.0
        ),
    }
}

// ---------------------------------------------------------------------------------
// Parallel instances.

const RUN_STEPS: u32 = 300;
const STEP: f64 = 1e-3;

/// The bits of every Real, Integer and Boolean output after each step.
type Trajectory = Vec<u64>;

fn outputs(instance: &mut Instance) -> Trajectory {
    let md = instance.model().clone();
    let mut bits = Vec::new();
    for v in md.outputs() {
        let vr = [v.value_reference];
        match v.kind {
            VariableKind::Real => {
                let mut x = [0.0];
                instance.get_real(&vr, &mut x).unwrap();
                bits.push(x[0].to_bits());
            }
            VariableKind::Integer | VariableKind::Enumeration => {
                let mut x = [0];
                instance.get_integer(&vr, &mut x).unwrap();
                bits.push(x[0] as u64);
            }
            VariableKind::Boolean => {
                let mut x = [false];
                instance.get_boolean(&vr, &mut x).unwrap();
                bits.push(u64::from(x[0]));
            }
            VariableKind::String => {}
        }
    }
    bits
}

/// A reproducible pseudo-random number in [−1, 1) for (seed, k): SplitMix64.
fn noise(seed: u32, k: u32) -> f64 {
    let mut z = (u64::from(seed) << 32 | u64::from(k)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// The plant as in E1 (20 mm/s, noise on with seed `seed`), with a pump command that
/// steps down at 0.1 s so the pressure builds, plus a wobble.
fn plant_run(fmu: &Fmu, seed: u32, start: &Barrier) -> Trajectory {
    let mut p = fmu.instantiate(&format!("plant{seed}")).unwrap();
    p.set_integer_by_name("noise_seed", seed as i32).unwrap();
    p.setup_experiment(None, 0.0, Some(f64::from(RUN_STEPS) * STEP)).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    let cmd = p.model().variable("pump_speed_cmd").unwrap().value_reference;
    start.wait();
    let mut out = Vec::new();
    for k in 0..RUN_STEPS {
        let t = f64::from(k) * STEP;
        let u = 649.714 - if t >= 0.1 { 150.0 } else { 0.0 } + 20.0 * (std::f64::consts::TAU * 7.0 * t).sin();
        p.set_real(&[cmd], &[u]).unwrap();
        p.do_step(t, STEP).unwrap();
        out.extend(outputs(&mut p));
    }
    out
}

/// The controller with the shipped ga_eso_mpc, a reference step at 0.1 s, and a
/// measured pressure that follows it with a lag plus seeded noise.
fn controller_run(fmu: &Fmu, seed: u32, start: &Barrier) -> Trajectory {
    let mut c = fmu.instantiate(&format!("controller{seed}")).unwrap();
    c.set_integer_by_name("strategy", 4).unwrap();
    c.set_real_by_name("ref_step_time", 0.1).unwrap();
    c.set_real_by_name("initial_command", 649.714).unwrap();
    c.setup_experiment(None, 0.0, Some(f64::from(RUN_STEPS) * STEP)).unwrap();
    c.enter_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    let md = c.model().clone();
    let vrs = [md.variable("pressure").unwrap().value_reference, md.variable("position").unwrap().value_reference];
    start.wait();
    let mut out = Vec::new();
    for k in 0..RUN_STEPS {
        let t = f64::from(k) * STEP;
        let built = if t >= 0.1 { 90.0 * (1.0 - (-(t - 0.1) / 0.03).exp()) } else { 0.0 };
        c.set_real(&vrs, &[10.0 + built + 0.3 * noise(seed, k), 0.02 * t]).unwrap();
        c.do_step(t, STEP).unwrap();
        out.extend(outputs(&mut c));
    }
    out
}

type RunFn = fn(&Fmu, u32, &Barrier) -> Trajectory;

/// Eight instances stepped at once in eight threads (released together by a barrier,
/// sharing one loaded library) and the same eight run one after another give the same
/// outputs, bit for bit: no global mutable state couples the instances.
fn parallel_equals_serial(path: PathBuf, run: RunFn) {
    let fmu = Fmu::load(path).unwrap();
    let seeds: Vec<u32> = (1..=8).collect();
    let barrier = Barrier::new(seeds.len());
    let parallel: Vec<Trajectory> = std::thread::scope(|s| {
        let (fmu, barrier) = (&fmu, &barrier);
        let handles: Vec<_> = seeds.iter().map(|&seed| s.spawn(move || run(fmu, seed, barrier))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let alone = Barrier::new(1);
    let serial: Vec<Trajectory> = seeds.iter().map(|&seed| run(&fmu, seed, &alone)).collect();
    let n_out = fmu.model().outputs().count();
    for (i, (p, s)) in parallel.iter().zip(&serial).enumerate() {
        assert_eq!(p.len(), RUN_STEPS as usize * n_out);
        if let Some(k) = p.iter().zip(s).position(|(a, b)| a != b) {
            let name = &fmu.model().outputs().nth(k % n_out).unwrap().name;
            panic!(
                "seed {}: {name} differs at step {} between the parallel and the serial run ({:e} vs {:e})",
                seeds[i],
                k / n_out,
                f64::from_bits(p[k]),
                f64::from_bits(s[k])
            );
        }
    }
    // The seeds matter (so the comparison is not between eight copies of one run).
    assert_ne!(serial[0], serial[1], "different noise seeds give different runs");
}

#[test]
fn eight_plants_in_parallel_threads_equal_eight_serial_runs() {
    parallel_equals_serial(plant_fmu(), plant_run);
}

#[test]
fn eight_controllers_in_parallel_threads_equal_eight_serial_runs() {
    parallel_equals_serial(controller_fmu(), controller_run);
}

// ---------------------------------------------------------------------------------
// Instantiate/free cycles.

/// 200 instantiate → initialize → one step → free cycles per FMU all succeed, and the
/// last cycle's outputs equal the first's bit for bit: nothing of a freed instance
/// leaks into the next one.
fn instantiate_free_cycles(path: PathBuf, input: &str, value: f64) {
    let fmu = Fmu::load(path).unwrap();
    let mut first: Option<Trajectory> = None;
    for cycle in 0..200 {
        let mut i = fmu.instantiate(&format!("cycle{cycle}")).unwrap_or_else(|e| panic!("cycle {cycle}: {e}"));
        i.set_real_by_name(input, value).unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, 0.01).unwrap();
        let out = outputs(&mut i);
        match &first {
            None => first = Some(out),
            Some(f) => assert_eq!(&out, f, "cycle {cycle} differs from cycle 0"),
        }
        // Dropping terminates and frees; every other cycle frees without terminating.
        if cycle % 2 == 0 {
            i.terminate().unwrap();
        }
    }
}

#[test]
fn two_hundred_instantiate_free_cycles_of_the_plant() {
    instantiate_free_cycles(plant_fmu(), "pump_speed_cmd", 500.0);
}

#[test]
fn two_hundred_instantiate_free_cycles_of_the_controller() {
    instantiate_free_cycles(controller_fmu(), "pressure", 20.0);
}

/// The model descriptions declare what the random sequences rely on: both FMUs can
/// get, set and serialize their state, provide no directional derivatives and no
/// output derivatives (so those calls are refused), and can run several instances
/// per process.
#[test]
fn capability_flags_match_what_the_sequences_expect() {
    for path in [plant_fmu(), controller_fmu()] {
        let fmu = Fmu::load(&path).unwrap();
        let xml = std::fs::read_to_string(fmu.unpacked_dir().join("modelDescription.xml")).unwrap();
        for flag in [
            "canGetAndSetFMUstate=\"true\"",
            "canSerializeFMUstate=\"true\"",
            "providesDirectionalDerivative=\"false\"",
            "maxOutputDerivativeOrder=\"0\"",
            "canBeInstantiatedOnlyOncePerProcess=\"false\"",
        ] {
            assert!(xml.contains(flag), "{}: {flag} expected", path.display());
        }
        assert!(fmu.model().variables.iter().all(|v| v.kind != VariableKind::String), "no String variables");
    }
}
