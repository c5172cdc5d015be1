//! One FMI 3.0 instance on the safe side of the boundary: the FMI 3.0 call-sequence
//! table, and the translation of FMI 3.0 calls (arrays, types, modes) into calls of an
//! inner [`fmi2::Instance`], which owns the model, its table-driven get/set with unit
//! conversion and range checks, validation, the clock checks of a step and the sealed
//! state buffers.
//!
//! The FMI 3.0 state is derived from the inner one, never stored beside it, so a
//! restored FMU state brings both back at once: the inner Instantiated is FMI 3.0's
//! Instantiated or, while the importer configures, Configuration Mode; StepComplete is
//! Step Mode.

use fmi2::instance::LogSink;
use fmi2::{Context, Error, Model, Result, Status};

use crate::Export;
use crate::layout::{Kind, Layout, Type};

/// The Co-Simulation states of the FMI 3.0 state machine that an FMU without Event
/// Mode, clocks and tunable structural parameters can be in. `Error` stands for the
/// standard's states after fmi3Error, `Fatal` for after fmi3Fatal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
    Fatal,
}

impl State {
    /// Every state, for tests that walk the table.
    pub const ALL: [State; 7] = [
        State::Instantiated,
        State::ConfigurationMode,
        State::InitializationMode,
        State::StepMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    const fn bit(self) -> Mask {
        1 << self as u8
    }
}

/// Every FMI 3.0 function that takes an instance; `fmi3` plus the variant's name is
/// the C name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat32,
    GetFloat64,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetInt32,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBoolean,
    GetString,
    GetBinary,
    GetClock,
    SetFloat32,
    SetFloat64,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetInt32,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBoolean,
    SetString,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
}

/// A set of [`State`]s, one bit each.
pub type Mask = u8;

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

const NEVER: Mask = 0;
const LIVE: Mask = mask(&[
    S::Instantiated,
    S::ConfigurationMode,
    S::InitializationMode,
    S::StepMode,
    S::Terminated,
    S::Error,
]);
/// Where values can be read: the standard's Initialization Mode, Step Mode and
/// Terminated, and after an error for diagnosis (as FMI 2.0 allows).
const READABLE: Mask = mask(&[S::InitializationMode, S::StepMode, S::Terminated, S::Error]);
/// Where parameters and inputs can be set; which of them, the variability decides.
const WRITABLE: Mask = mask(&[S::Instantiated, S::InitializationMode, S::StepMode]);
/// Where an FMU state can be taken or restored: not in Configuration Mode, which a
/// state does not record.
const STATEFUL: Mask = mask(&[S::Instantiated, S::InitializationMode, S::StepMode, S::Terminated, S::Error]);

const NO_EVENT_MODE: &str = "it has no Event Mode (hasEventMode = false; eventModeUsed must be false)";
const NO_CLOCKS: &str = "it has no clocks";
const NO_MODEL_EXCHANGE: &str = "it implements Co-Simulation only, not Model Exchange";

/// The states in which each function may be called, after the FMI 3.0 standard's
/// Co-Simulation state machine (section 4.2) for an FMU without Event Mode, clocks
/// and tunable structural parameters (so no Reconfiguration Mode):
/// `fmi3ExitInitializationMode` enters Step Mode directly, the structural parameters
/// are set only in Configuration Mode (entered from Instantiated), and a function
/// with a reason in the third column is not supported in any state: it logs the
/// reason and returns fmi3Error. One deliberate extension, as in FMI 2.0:
/// `fmi3FreeInstance` is also accepted after fmi3Fatal, so an importer can always
/// release the memory.
pub const CALL_SEQUENCE: [(Call, Mask, Option<&str>); 71] = [
    (Call::SetDebugLogging, LIVE, None),
    (Call::FreeInstance, LIVE | S::Fatal.bit(), None),
    (Call::EnterInitializationMode, S::Instantiated.bit(), None),
    (Call::ExitInitializationMode, S::InitializationMode.bit(), None),
    (Call::EnterEventMode, NEVER, Some(NO_EVENT_MODE)),
    (Call::Terminate, S::StepMode.bit(), None),
    (Call::Reset, LIVE, None),
    (Call::GetFloat32, READABLE, None),
    (Call::GetFloat64, READABLE, None),
    (Call::GetInt8, READABLE, None),
    (Call::GetUInt8, READABLE, None),
    (Call::GetInt16, READABLE, None),
    (Call::GetUInt16, READABLE, None),
    (Call::GetInt32, READABLE, None),
    (Call::GetUInt32, READABLE, None),
    (Call::GetInt64, READABLE, None),
    // Structural parameters can be read back while they are being configured.
    (Call::GetUInt64, READABLE | S::ConfigurationMode.bit(), None),
    (Call::GetBoolean, READABLE, None),
    (Call::GetString, READABLE, None),
    (Call::GetBinary, READABLE, None),
    (Call::GetClock, NEVER, Some(NO_CLOCKS)),
    (Call::SetFloat32, WRITABLE, None),
    (Call::SetFloat64, WRITABLE, None),
    (Call::SetInt8, WRITABLE, None),
    (Call::SetUInt8, WRITABLE, None),
    (Call::SetInt16, WRITABLE, None),
    (Call::SetUInt16, WRITABLE, None),
    (Call::SetInt32, WRITABLE, None),
    (Call::SetUInt32, WRITABLE, None),
    (Call::SetInt64, WRITABLE, None),
    // The structural parameters are UInt64 and are set in Configuration Mode.
    (Call::SetUInt64, WRITABLE | S::ConfigurationMode.bit(), None),
    (Call::SetBoolean, WRITABLE, None),
    (Call::SetString, WRITABLE, None),
    (Call::SetBinary, WRITABLE, None),
    (Call::SetClock, NEVER, Some(NO_CLOCKS)),
    (Call::GetNumberOfVariableDependencies, NEVER, Some("the dependencies are declared in the modelDescription's ModelStructure")),
    (Call::GetVariableDependencies, NEVER, Some("the dependencies are declared in the modelDescription's ModelStructure")),
    (Call::GetFMUState, STATEFUL, None),
    (Call::SetFMUState, STATEFUL, None),
    (Call::FreeFMUState, LIVE, None),
    (Call::SerializedFMUStateSize, LIVE, None),
    (Call::SerializeFMUState, LIVE, None),
    (Call::DeserializeFMUState, LIVE, None),
    (Call::GetDirectionalDerivative, NEVER, Some("it provides no directional derivatives")),
    (Call::GetAdjointDerivative, NEVER, Some("it provides no adjoint derivatives")),
    (Call::EnterConfigurationMode, S::Instantiated.bit(), None),
    (Call::ExitConfigurationMode, S::ConfigurationMode.bit(), None),
    (Call::GetIntervalDecimal, NEVER, Some(NO_CLOCKS)),
    (Call::GetIntervalFraction, NEVER, Some(NO_CLOCKS)),
    (Call::GetShiftDecimal, NEVER, Some(NO_CLOCKS)),
    (Call::GetShiftFraction, NEVER, Some(NO_CLOCKS)),
    (Call::SetIntervalDecimal, NEVER, Some(NO_CLOCKS)),
    (Call::SetIntervalFraction, NEVER, Some(NO_CLOCKS)),
    (Call::SetShiftDecimal, NEVER, Some(NO_CLOCKS)),
    (Call::SetShiftFraction, NEVER, Some(NO_CLOCKS)),
    (Call::EvaluateDiscreteStates, NEVER, Some(NO_EVENT_MODE)),
    (Call::UpdateDiscreteStates, NEVER, Some(NO_EVENT_MODE)),
    (Call::EnterContinuousTimeMode, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::CompletedIntegratorStep, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::SetTime, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::SetContinuousStates, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetContinuousStateDerivatives, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetEventIndicators, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetContinuousStates, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetNominalsOfContinuousStates, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetNumberOfEventIndicators, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::GetNumberOfContinuousStates, NEVER, Some(NO_MODEL_EXCHANGE)),
    (Call::EnterStepMode, NEVER, Some("without Event Mode, fmi3ExitInitializationMode enters Step Mode itself")),
    (Call::GetOutputDerivatives, NEVER, Some("it provides no output derivatives (maxOutputDerivativeOrder = 0)")),
    (Call::DoStep, S::StepMode.bit(), None),
    (Call::ActivateModelPartition, NEVER, Some("it implements Co-Simulation only, not Scheduled Execution")),
];

impl Call {
    fn row(self) -> (Mask, Option<&'static str>) {
        CALL_SEQUENCE.iter().find(|(c, _, _)| *c == self).map_or((NEVER, Some("unknown function")), |&(_, m, r)| (m, r))
    }

    /// Whether this FMU implements the function at all.
    pub fn supported(self) -> bool {
        self.row().1.is_none()
    }

    /// Whether the table allows this call in `state`.
    pub fn allowed_in(self, state: State) -> bool {
        self.row().0 & state.bit() != 0
    }

    /// The C name, for messages.
    pub fn c_name(self) -> String {
        format!("fmi3{self:?}")
    }
}

/// What the slots of a get or set transfer: a table entry's value or the time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Table(u32),
    Time,
}

/// One FMI 3.0 instance: an fmi2 instance of the same model, the Configuration Mode
/// flag and the FMI 3.0 layout of the table.
pub struct Instance<E: Export> {
    inner: fmi2::Instance<E::Model>,
    configuring: bool,
    layout: Layout,
}

impl<E: Export> Instance<E> {
    /// A new instance with every start value of the table applied; refused when the
    /// shell's array declarations do not fit the table.
    pub fn new(name: &str, logging_on: bool, sink: LogSink, context: Context) -> Result<Self> {
        let layout = Layout::of::<E>().map_err(|e| Error::error(format!("the FMU's array declarations are invalid: {e}")))?;
        let inner = fmi2::Instance::new(name, logging_on, sink, context)?;
        Ok(Instance { inner, configuring: false, layout })
    }

    /// The current state of the FMI 3.0 state machine.
    pub fn state(&self) -> State {
        use fmi2::State as F;
        match self.inner.state() {
            F::Instantiated if self.configuring => State::ConfigurationMode,
            F::Instantiated => State::Instantiated,
            F::InitializationMode => State::InitializationMode,
            F::StepComplete => State::StepMode,
            F::Terminated => State::Terminated,
            F::Fatal => State::Fatal,
            F::Error | F::StepFailed | F::StepCanceled | F::StepInProgress => State::Error,
        }
    }

    /// The inner fmi2 instance, for tests and tools that drive the safe API.
    pub fn inner(&self) -> &fmi2::Instance<E::Model> {
        &self.inner
    }

    /// Mutable access to the inner instance, for tests (e.g. to force a failure).
    pub fn inner_mut(&mut self) -> &mut fmi2::Instance<E::Model> {
        &mut self.inner
    }

    /// The FMI 3.0 layout of the table.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The FMU's current time.
    pub fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Log an error under its status's category, named by the FMI 3.0 function.
    pub fn log_error(&mut self, call: Call, error: &Error) {
        let message = format!("{}: {}", call.c_name(), error.message);
        self.inner.log(error.status, error.status.log_category(), &message);
    }

    /// Mark the instance as unusable after a panic.
    pub fn set_fatal(&mut self) {
        self.inner.set_fatal();
    }

    /// Refuse a call the table does not support or allow now.
    pub fn check(&self, call: Call) -> Result<()> {
        let (_, reason) = call.row();
        if let Some(reason) = reason {
            return Err(Error::error(format!("{} is not supported by this FMU: {reason}", call.c_name())));
        }
        if call.allowed_in(self.state()) {
            Ok(())
        } else {
            Err(Error::error(format!("illegal call sequence: {} is not allowed in state {:?}", call.c_name(), self.state())))
        }
    }

    /// `fmi3SetDebugLogging`: no categories means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<()> {
        self.check(Call::SetDebugLogging)?;
        self.inner.set_debug_logging(on, categories)
    }

    /// `fmi3EnterConfigurationMode`.
    pub fn enter_configuration_mode(&mut self) -> Result<()> {
        self.check(Call::EnterConfigurationMode)?;
        self.configuring = true;
        Ok(())
    }

    /// `fmi3ExitConfigurationMode`: back to Instantiated.
    pub fn exit_configuration_mode(&mut self) -> Result<()> {
        self.check(Call::ExitConfigurationMode)?;
        self.configuring = false;
        Ok(())
    }

    /// `fmi3EnterInitializationMode`, which also carries FMI 2.0's fmi2SetupExperiment.
    /// The tolerance is accepted and not used: the FMUs integrate with a fixed step.
    pub fn enter_initialization_mode(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<()> {
        self.check(Call::EnterInitializationMode)?;
        self.inner.setup_experiment(start_time, stop_time)?;
        self.inner.enter_initialization_mode()
    }

    /// `fmi3ExitInitializationMode`: the parameters are checked as a whole, and the
    /// instance enters Step Mode.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        self.check(Call::ExitInitializationMode)?;
        self.inner.exit_initialization_mode()
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        self.check(Call::Terminate)?;
        self.inner.terminate()
    }

    /// `fmi3Reset`: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<()> {
        self.check(Call::Reset)?;
        self.inner.reset()?;
        self.configuring = false;
        Ok(())
    }

    /// `` `name` (value reference N) ``, with the FMI 3.0 name.
    fn label(&self, vr: u32, kind: Kind) -> String {
        let name = match kind {
            Kind::Array { group, array, .. } => E::ARRAYS[group].arrays[array].name,
            Kind::Time => "time",
            _ => E::Model::variables()[vr as usize].name,
        };
        format!("`{name}` (value reference {vr})")
    }

    fn kind(&self, vr: u32) -> Result<Kind> {
        self.layout.kind(vr).ok_or_else(|| {
            Error::error(format!("unknown value reference {vr}: this FMU has no variable with it"))
        })
    }

    /// The slots that `vrs` of type `want` stand for: one per scalar, the current
    /// length of each array.
    fn expand(&self, vrs: &[u32], want: Type) -> Result<Vec<Slot>> {
        let table = E::Model::variables();
        let mut slots = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let kind = self.kind(vr)?;
            let ty = Layout::type_of(table, vr, kind);
            if ty != want {
                return Err(Error::error(format!("{} is a {}, not a {}", self.label(vr, kind), ty.as_str(), want.as_str())));
            }
            match kind {
                Kind::Array { size, max, .. } => {
                    let n = Layout::length(table, self.inner.model(), size, max) as u32;
                    slots.extend((vr..vr + n).map(Slot::Table));
                }
                Kind::Time => slots.push(Slot::Time),
                _ => slots.push(Slot::Table(vr)),
            }
        }
        Ok(slots)
    }

    fn check_count(call: Call, slots: usize, n_values: usize) -> Result<()> {
        if slots == n_values {
            Ok(())
        } else {
            Err(Error::error(format!(
                "{}: the value references stand for {slots} values (arrays at their current size), but nValues is {n_values}",
                call.c_name()
            )))
        }
    }

    fn table_vrs(slots: &[Slot]) -> Vec<u32> {
        slots.iter().filter_map(|s| if let Slot::Table(vr) = s { Some(*vr) } else { None }).collect()
    }

    /// `fmi3GetFloat64`, in interface units; an array gives its current elements.
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        self.check(Call::GetFloat64)?;
        let slots = self.expand(vrs, Type::Float64)?;
        Self::check_count(Call::GetFloat64, slots.len(), values.len())?;
        let table_vrs = Self::table_vrs(&slots);
        let mut got = vec![0.0; table_vrs.len()];
        self.inner.get_real(&table_vrs, &mut got)?;
        let mut got = got.into_iter();
        for (slot, out) in slots.iter().zip(values.iter_mut()) {
            *out = match slot {
                Slot::Table(_) => got.next().expect("one value per table slot"),
                Slot::Time => self.inner.time(),
            };
        }
        Ok(())
    }

    /// `fmi3SetFloat64`, in interface units; either every value is applied or none.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        self.check(Call::SetFloat64)?;
        let slots = self.expand(vrs, Type::Float64)?;
        Self::check_count(Call::SetFloat64, slots.len(), values.len())?;
        if slots.contains(&Slot::Time) {
            return Err(Error::error("`time` is the independent variable and cannot be set"));
        }
        self.inner.set_real(&Self::table_vrs(&slots), values)
    }

    /// `fmi3GetInt32`: Integers and enumerations of the table.
    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        self.check(Call::GetInt32)?;
        let slots = self.expand(vrs, Type::Int32)?;
        Self::check_count(Call::GetInt32, slots.len(), values.len())?;
        self.inner.get_integer(&Self::table_vrs(&slots), values)
    }

    /// `fmi3SetInt32`; either every value is applied or none.
    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        self.check(Call::SetInt32)?;
        let slots = self.expand(vrs, Type::Int32)?;
        Self::check_count(Call::SetInt32, slots.len(), values.len())?;
        self.inner.set_integer(&Self::table_vrs(&slots), values)
    }

    /// `fmi3GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        self.check(Call::GetBoolean)?;
        let slots = self.expand(vrs, Type::Boolean)?;
        Self::check_count(Call::GetBoolean, slots.len(), values.len())?;
        self.inner.get_boolean(&Self::table_vrs(&slots), values)
    }

    /// `fmi3SetBoolean`; either every value is applied or none.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        self.check(Call::SetBoolean)?;
        let slots = self.expand(vrs, Type::Boolean)?;
        Self::check_count(Call::SetBoolean, slots.len(), values.len())?;
        self.inner.set_boolean(&Self::table_vrs(&slots), values)
    }

    /// `fmi3GetUInt64`: the array sizes, readable in Configuration Mode too.
    pub fn get_uint64(&mut self, vrs: &[u32], values: &mut [u64]) -> Result<()> {
        self.check(Call::GetUInt64)?;
        let slots = self.expand(vrs, Type::UInt64)?;
        Self::check_count(Call::GetUInt64, slots.len(), values.len())?;
        let table = E::Model::variables();
        for (vr, out) in Self::table_vrs(&slots).into_iter().zip(values.iter_mut()) {
            // The inner instance would refuse a read in (its) Instantiated state, so
            // the size is read through the table's getter, as fmi2GetInteger does.
            if let fmi2::Access::Integer { get, .. } = &table[vr as usize].access {
                *out = get(self.inner.model()).max(0) as u64;
            }
        }
        Ok(())
    }

    /// `fmi3SetUInt64`: the array sizes, in Configuration Mode only; either every
    /// value is applied or none.
    pub fn set_uint64(&mut self, vrs: &[u32], values: &[u64]) -> Result<()> {
        self.check(Call::SetUInt64)?;
        let slots = self.expand(vrs, Type::UInt64)?;
        Self::check_count(Call::SetUInt64, slots.len(), values.len())?;
        let mut narrowed = Vec::with_capacity(values.len());
        for (&vr, &value) in vrs.iter().zip(values) {
            let kind = self.kind(vr)?;
            if self.state() != State::ConfigurationMode {
                return Err(Error::error(format!(
                    "{} is a structural parameter: set it in Configuration Mode (fmi3EnterConfigurationMode), not in {:?}",
                    self.label(vr, kind),
                    self.state()
                )));
            }
            let Kind::Size { max } = kind else { unreachable!("expand admits only sizes as UInt64") };
            if value > max as u64 {
                return Err(Error::error(format!("{} = {value} is outside [0, {max}]", self.label(vr, kind))));
            }
            narrowed.push(value as i32);
        }
        // The inner instance is in its Instantiated state, where fixed parameters are
        // settable; it checks the declared range once more and applies all or none.
        self.inner.set_integer(&Self::table_vrs(&slots), &narrowed)
    }

    /// The get and set functions of the types this FMU has no variables of: nothing
    /// to transfer is fine, any value reference is refused with what it is.
    pub fn no_variables_of_type(&mut self, call: Call, vrs: &[u32], type_name: &str) -> Result<()> {
        self.check(call)?;
        let table = E::Model::variables();
        // The first value reference is refused with what it is instead.
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => {
                let kind = self.kind(vr)?;
                let ty = Layout::type_of(table, vr, kind);
                Err(Error::error(format!("{} is a {}, not a {type_name}", self.label(vr, kind), ty.as_str())))
            }
        }
    }

    /// `fmi3DoStep`: checks the arguments against the FMU's clock, then steps. The
    /// caller reports [`Instance::time`] as `lastSuccessfulTime` either way.
    pub fn do_step(&mut self, current: f64, step: f64) -> Result<()> {
        self.check(Call::DoStep)?;
        self.inner.do_step(current, step)
    }

    /// `fmi3GetFMUState`: the instance's state as a sealed byte buffer.
    pub fn save_state(&self) -> Result<Vec<u8>> {
        self.check(Call::GetFMUState)?;
        self.inner.save_state()
    }

    /// `fmi3SetFMUState`: a buffer that is refused leaves the instance as it was.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        self.check(Call::SetFMUState)?;
        self.inner.restore_state(bytes)
    }

    /// Check a serialized state without restoring it (`fmi3DeserializeFMUState`).
    pub fn check_serialized_state(&self, bytes: &[u8]) -> Result<()> {
        self.check(Call::DeserializeFMUState)?;
        self.inner.check_serialized_state(bytes)
    }

    /// Log a message through the inner instance's filter.
    pub fn log(&mut self, status: Status, category: &str, message: &str) {
        self.inner.log(status, category, message);
    }
}
