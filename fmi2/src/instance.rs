//! One FMU instance on the safe side of the boundary: the call-sequence state
//! machine, the communication-point checks and the table-driven get/set dispatch.

use crate::logger::{Categories, LOG_CATEGORIES};
use crate::state::{self, StateWriter};
use crate::status::{Error, Result, Status};
use crate::variable::{Access, BaseType, Variable};
use crate::{Context, Model};

/// The Co-Simulation states of the FMI 2.0 state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl State {
    /// Every state, for tests that walk the table.
    pub const ALL: [State; 9] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// Every FMI 2.0 function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

type Mask = u16;

const fn mask(states: &[State]) -> Mask {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

use State as S;

const ANY_LIVE: Mask = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const RESETTABLE: Mask = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const READABLE: Mask = mask(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const WRITABLE: Mask = mask(&[S::Instantiated, S::InitializationMode, S::StepComplete]);
const STATUS_QUERY: Mask = mask(&[S::StepComplete, S::StepInProgress, S::StepFailed, S::Terminated]);

/// The states in which each function may be called, after the FMI 2.0 standard's
/// Co-Simulation state machine (section 4.2.4). One deliberate extension:
/// `fmi2FreeInstance` is also accepted after fmi2Fatal, so an importer can always
/// release the memory.
pub const CALL_SEQUENCE: [(Call, Mask); 31] = [
    (Call::SetDebugLogging, ANY_LIVE),
    (Call::FreeInstance, RESETTABLE | S::Fatal.bit()),
    (Call::SetupExperiment, S::Instantiated.bit()),
    (Call::EnterInitializationMode, S::Instantiated.bit()),
    (Call::ExitInitializationMode, S::InitializationMode.bit()),
    (Call::Terminate, mask(&[S::StepComplete, S::StepFailed])),
    (Call::Reset, RESETTABLE),
    (Call::GetReal, READABLE),
    (Call::GetInteger, READABLE),
    (Call::GetBoolean, READABLE),
    (Call::GetString, READABLE),
    (Call::SetReal, WRITABLE),
    (Call::SetInteger, WRITABLE),
    (Call::SetBoolean, WRITABLE),
    (Call::SetString, WRITABLE),
    (Call::GetFMUstate, RESETTABLE),
    (Call::SetFMUstate, RESETTABLE),
    (Call::FreeFMUstate, RESETTABLE),
    (Call::SerializedFMUstateSize, RESETTABLE),
    (Call::SerializeFMUstate, RESETTABLE),
    (Call::DeSerializeFMUstate, RESETTABLE),
    (Call::GetDirectionalDerivative, READABLE),
    (Call::SetRealInputDerivatives, WRITABLE),
    (Call::GetRealOutputDerivatives, mask(&[S::StepComplete, S::StepFailed, S::StepCanceled, S::Terminated, S::Error])),
    (Call::DoStep, S::StepComplete.bit()),
    (Call::CancelStep, S::StepInProgress.bit()),
    (Call::GetStatus, STATUS_QUERY),
    (Call::GetRealStatus, STATUS_QUERY),
    (Call::GetIntegerStatus, STATUS_QUERY),
    (Call::GetBooleanStatus, STATUS_QUERY),
    (Call::GetStringStatus, STATUS_QUERY),
];

impl Call {
    /// Whether the standard allows this call in `state`.
    pub fn allowed_in(self, state: State) -> bool {
        CALL_SEQUENCE.iter().any(|&(c, m)| c == self && m & state.bit() != 0)
    }

    /// The C name, for messages.
    pub fn c_name(self) -> String {
        format!("fmi2{self:?}")
    }
}

/// `fmi2StatusKind` values.
pub mod status_kind {
    pub const DO_STEP_STATUS: i32 = 0;
    pub const PENDING_STATUS: i32 = 1;
    pub const LAST_SUCCESSFUL_TIME: i32 = 2;
    pub const TERMINATED: i32 = 3;
}

/// Where log messages go: the importer's callback, wrapped by the FFI side.
pub type LogSink = Box<dyn FnMut(Status, &str, &str) + Send>;

/// A checked value with the table setter that applies it.
type Setter<M, T> = (fn(&mut M, T), T);

/// One instance: the model plus everything the standard asks the FMU to track.
pub struct Instance<M: Model> {
    name: String,
    state: State,
    model: M,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    categories: Categories,
    sink: LogSink,
}

/// How far `currentCommunicationPoint` may be from the FMU's own clock. The FMU takes
/// the master's clock after every step (`time = t + h`), so a master that accumulates
/// `t += h` matches it exactly and one that computes `t = k·h` differs by an ulp or
/// two: 64 ulps of `t` plus a picosecond covers both, at any run length, and stays a
/// small fraction of a sample even at very large times.
fn time_tolerance(t: f64) -> f64 {
    1e-12 + 64.0 * f64::EPSILON * t.abs()
}

/// An SI value in interface units. Dividing by a factor such as π/30 (rpm) can miss
/// the value that was set by one ulp; the shortest nearby decimal that maps to the
/// same SI value is returned instead, so 1500 rpm reads back as 1500, not
/// 1500.0000000000002. The choice never changes which SI value is reported.
fn to_interface(si: f64, factor: f64) -> f64 {
    let v = si / factor;
    if factor == 1.0 || v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(14 - v.abs().log10().floor() as i32);
    let rounded = (v * scale).round() / scale;
    if rounded * factor == si { rounded } else { v }
}

impl<M: Model> Instance<M> {
    /// A new instance with every start value of the table applied.
    pub fn new(name: &str, logging_on: bool, sink: LogSink, _context: Context) -> Result<Self> {
        let mut instance = Instance {
            name: name.to_owned(),
            state: State::Instantiated,
            model: M::default(),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            categories: Categories::new(logging_on),
            sink,
        };
        instance.apply_start_values()?;
        Ok(instance)
    }

    /// The instance name the importer gave.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current state of the state machine.
    pub fn state(&self) -> State {
        self.state
    }

    /// The model, for tests and tools that drive the safe API.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Mutable access to the model, for tests (e.g. to force a failure).
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// The FMU's current time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Send a message to the importer if its category is switched on.
    pub fn log(&mut self, status: Status, category: &str, message: &str) {
        if self.categories.passes(category, status) {
            (self.sink)(status, category, message);
        }
    }

    /// Log an error under its status's category.
    pub fn log_error(&mut self, call: Call, error: &Error) {
        let message = format!("{}: {}", call.c_name(), error.message);
        self.log(error.status, error.status.log_category(), &message);
    }

    /// Mark the instance as unusable after a panic.
    pub fn set_fatal(&mut self) {
        self.state = State::Fatal;
    }

    /// Refuse a call the state machine does not allow now.
    pub fn check(&self, call: Call) -> Result<()> {
        if call.allowed_in(self.state) {
            Ok(())
        } else {
            Err(Error::error(format!("illegal call sequence: {} is not allowed in state {:?}", call.c_name(), self.state)))
        }
    }

    fn apply_start_values(&mut self) -> Result<()> {
        for v in M::variables() {
            match &v.access {
                Access::Real { unit, start: Some(s), set: Some(set), .. } => set(&mut self.model, s * unit.factor),
                Access::Integer { start: Some(s), set: Some(set), .. } => set(&mut self.model, *s),
                Access::Enumeration { start: Some(s), set: Some(set), .. } => set(&mut self.model, *s),
                Access::Boolean { start: Some(s), set: Some(set), .. } => set(&mut self.model, *s),
                _ => {}
            }
        }
        Ok(())
    }

    /// `fmi2SetDebugLogging`: no categories means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<()> {
        self.check(Call::SetDebugLogging)?;
        let mut indices = Vec::with_capacity(categories.len());
        for c in categories {
            let known = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
            let i = Categories::index(c)
                .ok_or_else(|| Error::error(format!("unknown log category `{c}`; known: {known}")))?;
            indices.push(i);
        }
        if indices.is_empty() {
            self.categories.set(None, on);
        }
        for i in indices {
            self.categories.set(Some(i), on);
        }
        Ok(())
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<()> {
        self.check(Call::SetupExperiment)?;
        if !start_time.is_finite() {
            return Err(Error::error(format!("startTime must be finite, got {start_time}")));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return Err(Error::error(format!("stopTime {stop} must be finite and not before startTime {start_time}")));
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    fn refresh_initial_state(&mut self) -> std::result::Result<(), String> {
        self.model.validate()?;
        self.model.initialize(self.start_time)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        self.check(Call::EnterInitializationMode)?;
        self.state = State::InitializationMode;
        // Parameters may still change in this mode; the decisive check is on exit.
        if let Err(why) = self.refresh_initial_state() {
            self.log(Status::Ok, "logEvents", &format!("initial state not yet consistent: {why}"));
        }
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: the parameters are checked as a whole here.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        self.check(Call::ExitInitializationMode)?;
        self.refresh_initial_state().map_err(Error::error)?;
        self.time = self.start_time;
        self.state = State::StepComplete;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        self.check(Call::Terminate)?;
        self.state = State::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<()> {
        self.check(Call::Reset)?;
        self.model = M::default();
        self.apply_start_values()?;
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        Ok(())
    }

    fn variable(vr: u32, wanted: &[BaseType]) -> Result<&'static Variable<M>> {
        let vars = M::variables();
        let v = vars.get(vr as usize).ok_or_else(|| {
            Error::error(format!("unknown value reference {vr} (this FMU has 0..{})", vars.len()))
        })?;
        if !wanted.contains(&v.base_type()) {
            return Err(Error::error(format!(
                "{} is of type {:?}, not {}",
                v.label(vr),
                v.base_type(),
                wanted.iter().map(|t| format!("{t:?}")).collect::<Vec<_>>().join(" or ")
            )));
        }
        Ok(v)
    }

    fn check_settable(&self, v: &Variable<M>, vr: u32) -> Result<()> {
        let running = self.state == State::StepComplete;
        if v.settable(running) {
            Ok(())
        } else {
            Err(Error::error(format!(
                "{} ({}, {}) cannot be set in state {:?}",
                v.label(vr),
                v.causality.as_str(),
                v.variability.as_str(),
                self.state
            )))
        }
    }

    fn after_set(&mut self) {
        if self.state == State::InitializationMode
            && let Err(why) = self.refresh_initial_state()
        {
            self.log(Status::Ok, "logEvents", &format!("initial state not yet consistent: {why}"));
        }
    }

    fn check_lengths(call: Call, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(Error::error(format!("{}: {vrs} value references but {values} values", call.c_name())))
        }
    }

    /// `fmi2GetReal`, in interface units.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        self.check(Call::GetReal)?;
        Self::check_lengths(Call::GetReal, vrs.len(), values.len())?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Access::Real { unit, get, .. } = &Self::variable(vr, &[BaseType::Real])?.access else { unreachable!() };
            *out = to_interface(get(&self.model), unit.factor);
        }
        Ok(())
    }

    /// `fmi2SetReal`, in interface units. Either every value is applied or none.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        self.check(Call::SetReal)?;
        Self::check_lengths(Call::SetReal, vrs.len(), values.len())?;
        self.set_all(vrs, values, Self::checked_real)
    }

    /// The setter and SI value of one `fmi2SetReal` value, or why it is refused.
    fn checked_real(&self, vr: u32, value: f64) -> Result<Setter<M, f64>> {
        let v = Self::variable(vr, &[BaseType::Real])?;
        self.check_settable(v, vr)?;
        let Access::Real { unit, min, max, set: Some(set), .. } = &v.access else { unreachable!() };
        if !value.is_finite() {
            return Err(Error::error(format!("{} must be finite, got {value}", v.label(vr))));
        }
        let below = min.is_some_and(|m| value < m);
        let above = max.is_some_and(|m| value > m);
        if below || above {
            return Err(Error::error(format!(
                "{} = {value} {} is outside [{}, {}]",
                v.label(vr),
                unit.name,
                min.map_or("-inf".into(), |m| m.to_string()),
                max.map_or("inf".into(), |m| m.to_string())
            )));
        }
        let si = value * unit.factor;
        if !si.is_finite() {
            return Err(Error::error(format!("{} = {value} {} overflows in SI units", v.label(vr), unit.name)));
        }
        Ok((*set, si))
    }

    /// Checks every value of a call first, then applies them all, so that a call applies
    /// either every value or none, then refreshes the initial state. Two passes instead of
    /// a list of checked setters: inputs are set every communication step, without
    /// allocating.
    fn set_all<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        checked: fn(&Self, u32, T) -> Result<Setter<M, T>>,
    ) -> Result<()> {
        for (&vr, &value) in vrs.iter().zip(values) {
            checked(self, vr, value)?;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            // Checked above against the same state, so this cannot fail now.
            if let Ok((set, value)) = checked(self, vr, value) {
                set(&mut self.model, value);
            }
        }
        self.after_set();
        Ok(())
    }

    /// `fmi2GetInteger`, also for enumerations.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        self.check(Call::GetInteger)?;
        Self::check_lengths(Call::GetInteger, vrs.len(), values.len())?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = match &Self::variable(vr, &[BaseType::Integer, BaseType::Enumeration])?.access {
                Access::Integer { get, .. } | Access::Enumeration { get, .. } => get(&self.model),
                _ => unreachable!(),
            };
        }
        Ok(())
    }

    /// `fmi2SetInteger`, also for enumerations. Either every value is applied or none.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        self.check(Call::SetInteger)?;
        Self::check_lengths(Call::SetInteger, vrs.len(), values.len())?;
        self.set_all(vrs, values, Self::checked_integer)
    }

    /// The setter of one `fmi2SetInteger` value, or why it is refused.
    fn checked_integer(&self, vr: u32, value: i32) -> Result<Setter<M, i32>> {
        let v = Self::variable(vr, &[BaseType::Integer, BaseType::Enumeration])?;
        self.check_settable(v, vr)?;
        let set = match &v.access {
            Access::Integer { min, max, set: Some(set), .. } => {
                if min.is_some_and(|m| value < m) || max.is_some_and(|m| value > m) {
                    return Err(Error::error(format!(
                        "{} = {value} is outside [{}, {}]",
                        v.label(vr),
                        min.unwrap_or(i32::MIN),
                        max.unwrap_or(i32::MAX)
                    )));
                }
                set
            }
            Access::Enumeration { ty, set: Some(set), .. } => {
                if !ty.contains(value) {
                    return Err(Error::error(format!(
                        "{} = {value} is not an item of {} ({})",
                        v.label(vr),
                        ty.name,
                        ty.listing()
                    )));
                }
                set
            }
            _ => unreachable!(),
        };
        Ok((*set, value))
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        self.check(Call::GetBoolean)?;
        Self::check_lengths(Call::GetBoolean, vrs.len(), values.len())?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Access::Boolean { get, .. } = &Self::variable(vr, &[BaseType::Boolean])?.access else { unreachable!() };
            *out = get(&self.model);
        }
        Ok(())
    }

    /// `fmi2SetBoolean`. Either every value is applied or none.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        self.check(Call::SetBoolean)?;
        Self::check_lengths(Call::SetBoolean, vrs.len(), values.len())?;
        self.set_all(vrs, values, Self::checked_boolean)
    }

    /// The setter of one `fmi2SetBoolean` value, or why it is refused.
    fn checked_boolean(&self, vr: u32, value: bool) -> Result<Setter<M, bool>> {
        let v = Self::variable(vr, &[BaseType::Boolean])?;
        self.check_settable(v, vr)?;
        let Access::Boolean { set: Some(set), .. } = &v.access else { unreachable!() };
        Ok((*set, value))
    }

    /// `fmi2GetString`: these models have no String variables.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<()> {
        self.check(Call::GetString)?;
        vrs.iter().try_for_each(|&vr| Self::variable(vr, &[BaseType::String]).map(|_| ()))
    }

    /// `fmi2SetString`: these models have no String variables.
    pub fn set_string(&mut self, vrs: &[u32]) -> Result<()> {
        self.check(Call::SetString)?;
        vrs.iter().try_for_each(|&vr| Self::variable(vr, &[BaseType::String]).map(|_| ()))
    }

    /// `fmi2DoStep`: checks the arguments against the FMU's clock, then steps.
    pub fn do_step(&mut self, current: f64, step: f64) -> Result<()> {
        self.check(Call::DoStep)?;
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::error(format!("communicationStepSize must be finite and > 0, got {step}")));
        }
        if !current.is_finite() || (current - self.time).abs() > time_tolerance(self.time) {
            return Err(Error::error(format!(
                "currentCommunicationPoint {current} does not match the FMU's time {}",
                self.time
            )));
        }
        if current + step == current {
            return Err(Error::error(format!(
                "a step of {step} s from t = {current} s is below the resolution of the time and would not advance it"
            )));
        }
        if let Some(stop) = self.stop_time
            && current + step > stop + time_tolerance(stop)
        {
            return Err(Error::error(format!(
                "a step from {current} by {step} would pass the stop time {stop} set in fmi2SetupExperiment"
            )));
        }
        if let Err(why) = self.model.do_step(current, step) {
            self.state = State::Error;
            return Err(Error::error(format!("step from t = {current} failed: {why}")));
        }
        if let Some(warning) = self.model.take_warning() {
            self.log(Status::Warning, Status::Warning.log_category(), &format!("fmi2DoStep: {warning}"));
        }
        self.time = current + step;
        Ok(())
    }

    /// `fmi2GetRealStatus`: only the last successful time is known.
    pub fn real_status(&self, kind: i32) -> Result<f64> {
        self.check(Call::GetRealStatus)?;
        if kind == status_kind::LAST_SUCCESSFUL_TIME {
            Ok(self.time)
        } else {
            Err(Error { status: Status::Discard, message: format!("status kind {kind} is not a Real status") })
        }
    }

    /// `fmi2GetBooleanStatus`: only "terminated", which this FMU never requests.
    pub fn boolean_status(&self, kind: i32) -> Result<bool> {
        self.check(Call::GetBooleanStatus)?;
        if kind == status_kind::TERMINATED {
            Ok(false)
        } else {
            Err(Error { status: Status::Discard, message: format!("status kind {kind} is not a Boolean status") })
        }
    }

    /// The status queries this FMU has no answer for (steps are synchronous).
    pub fn unavailable_status(&self, call: Call, kind: i32) -> Result<()> {
        self.check(call)?;
        Err(Error {
            status: Status::Discard,
            message: format!("status kind {kind} is not available: this FMU completes every step synchronously"),
        })
    }

    /// `fmi2GetFMUstate`: the instance's state as a sealed byte buffer.
    pub fn save_state(&self) -> Result<Vec<u8>> {
        self.check(Call::GetFMUstate)?;
        Ok(self.sealed_state())
    }

    fn sealed_state(&self) -> Vec<u8> {
        let mut w = StateWriter::default();
        w.u64(State::ALL.iter().position(|s| *s == self.state).unwrap_or(0) as u64);
        w.f64(self.time);
        w.f64(self.start_time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        for v in M::variables() {
            match &v.access {
                Access::Real { get, set: Some(_), .. } => w.f64(get(&self.model)),
                Access::Integer { get, set: Some(_), .. } | Access::Enumeration { get, set: Some(_), .. } => {
                    w.i32(get(&self.model))
                }
                Access::Boolean { get, set: Some(_), .. } => w.bool(get(&self.model)),
                _ => {}
            }
        }
        self.model.save_state(&mut w);
        state::seal(&crate::guid::<M>(), w)
    }

    /// `fmi2SetFMUstate` and the restoring half of `fmi2DeSerializeFMUstate`. A buffer
    /// that is refused, or whose parameters do not validate, leaves the instance as it was.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        self.check(Call::SetFMUstate)?;
        let backup = self.sealed_state();
        let result = self.apply_state(bytes, true);
        if let Err(why) = result {
            // The backup is this instance's own state, valid or not: no validation.
            self.apply_state(&backup, false).expect("a state this instance just wrote restores");
            return Err(Error::error(format!("the FMU state was refused: {why}")));
        }
        Ok(())
    }

    fn apply_state(&mut self, bytes: &[u8], validate: bool) -> std::result::Result<(), String> {
        let mut r = state::open(&crate::guid::<M>(), bytes)?;
        let restored = *State::ALL.get(r.u64()? as usize).ok_or("the state names no known FMI state")?;
        if restored == State::Fatal {
            return Err("a state saved after fmi2Fatal cannot be restored".into());
        }
        let (time, start_time) = (r.f64()?, r.f64()?);
        let stop_time = if r.bool()? { Some(r.f64()?) } else { r.f64().map(|_| None)? };
        for v in M::variables() {
            match &v.access {
                Access::Real { set: Some(set), .. } => set(&mut self.model, r.f64()?),
                Access::Integer { set: Some(set), .. } | Access::Enumeration { set: Some(set), .. } => {
                    set(&mut self.model, r.i32()?)
                }
                Access::Boolean { set: Some(set), .. } => set(&mut self.model, r.bool()?),
                _ => {}
            }
        }
        if validate && restored != State::Instantiated {
            self.model.validate().map_err(|e| format!("its parameters do not validate: {e}"))?;
        }
        self.model.restore_state(&mut r)?;
        if !r.is_empty() {
            return Err("the state holds more than this model reads".into());
        }
        self.state = restored;
        self.time = time;
        self.start_time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    /// Check a serialized state without restoring it (`fmi2DeSerializeFMUstate`).
    pub fn check_serialized_state(&self, bytes: &[u8]) -> Result<()> {
        self.check(Call::DeSerializeFMUstate)?;
        state::open(&crate::guid::<M>(), bytes).map(|_| ()).map_err(|why| Error::error(format!("the FMU state was refused: {why}")))
    }

    /// A function this FMU does not support; the capability flags say so too.
    pub fn unsupported(&self, call: Call) -> Result<()> {
        self.check(call)?;
        Err(Error::error(format!("{} is not supported by this FMU (see its capability flags)", call.c_name())))
    }
}
