//! One FMU instance (a Co-Simulation slave) that frees itself when dropped.
//!
//! Every FMI call goes through one private helper, which turns the returned status
//! into a `Result` carrying the message the FMU logged during that call, and tracks
//! just enough of the FMI state machine to clean up correctly on drop: terminate if
//! initialized and not yet terminated, then `fmi2FreeInstance`.

use std::ffi::{CStr, CString, c_void};
use std::fmt;
use std::ptr::NonNull;

use anyhow::{Result, anyhow, bail};

use fmi2::types::{
    FMI2_COSIMULATION, Status, fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2False, fmi2Status, fmi2String,
    fmi2True,
};

use crate::ffi::{self, Api};
use crate::fmu::Fmu;
use crate::logger::{LogMessage, LogSink, log_message3};
use crate::model_description::{ModelDescription, ScalarVariable, Value, VariableKind};

/// A failed FMI call: which instance, which function, the status, and the last
/// message the FMU logged during the call.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmiError {
    /// Instance name.
    pub instance: String,
    /// FMI function, e.g. "fmi2DoStep".
    pub function: &'static str,
    /// The returned status (Discard, Error, Fatal or Pending).
    pub status: Status,
    /// The last message logged during the call, if any.
    pub message: Option<String>,
}

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The status in the called function's own vocabulary (fmi3Status has the
        // numbers of fmi2Status for OK … Fatal).
        let status = if self.function.starts_with("fmi3") {
            fmi3::types::Status::from_raw(self.status as i32).name()
        } else {
            self.status.name()
        };
        write!(f, "{}: {} returned {status}", self.instance, self.function)?;
        match &self.message {
            Some(m) => write!(f, ": {m}"),
            None => write!(f, " (the FMU logged no message)"),
        }
    }
}

impl std::error::Error for FmiError {}

/// How to instantiate.
#[derive(Clone, Debug, Default)]
pub struct InstanceOptions {
    /// `loggingOn` of fmi2Instantiate: the FMU's debug logging. Well-behaved FMUs log
    /// errors even when it is off.
    pub logging_on: bool,
    /// Print every message to stderr as it arrives, as well as storing it.
    pub echo_log: bool,
    /// `visible` of fmi2Instantiate.
    pub visible: bool,
}

/// The experiment of `fmi2SetupExperiment`, which FMI 3.0 passes to
/// `fmi3EnterInitializationMode` instead.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Experiment {
    tolerance: Option<f64>,
    start: f64,
    stop: Option<f64>,
}

/// Where the instance is in the FMI 2.0 (or 3.0) Co-Simulation state machine, as far as
/// cleaning up needs to know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Terminated,
    Failed,
    Fatal,
}

// Instantiating is the instance's business: the loader (`fmu.rs`) knows nothing of
// instances, so the dependency runs one way, from here to there.
impl Fmu {
    /// Instantiate a Co-Simulation slave called `name` with default options.
    pub fn instantiate(&self, name: &str) -> Result<Instance, FmiError> {
        self.instantiate_with(name, &InstanceOptions::default())
    }

    /// Instantiate a Co-Simulation slave called `name`.
    pub fn instantiate_with(&self, name: &str, options: &InstanceOptions) -> Result<Instance, FmiError> {
        Instance::new(self.clone(), name, options)
    }
}

/// An FMU instance. Dropping it terminates (if needed) and frees it.
#[derive(Debug)]
pub struct Instance {
    component: NonNull<c_void>,
    name: String,
    phase: Phase,
    /// For FMI 3.0, what `setup_experiment` was given, passed on when initializing.
    experiment: Experiment,
    /// For FMI 3.0, the value references of enumerations, sorted.
    enumerations: Vec<u32>,
    // Dropped after `Drop::drop` has freed the FMU instance, which is the last user of
    // the sink (its component environment), the callbacks, the strings and the library.
    log: Box<LogSink>,
    _callbacks: Box<fmi2CallbackFunctions>,
    _strings: [CString; 3],
    fmu: Fmu,
}

// SAFETY: FMI 2.0 allows an instance to be called from any thread as long as no two
// calls on it run at the same time, which `&mut self` on every call guarantees. The log
// sink it points the FMU to is a Mutex, so the FMU may log from any thread. Instance is
// deliberately not Sync.
unsafe impl Send for Instance {}

impl Instance {
    fn new(fmu: Fmu, name: &str, options: &InstanceOptions) -> Result<Instance, FmiError> {
        let instantiate = match fmu.api() {
            Api::Fmi2(_) => "fmi2Instantiate",
            Api::Fmi3(_) => "fmi3InstantiateCoSimulation",
        };
        let usage = |message: String| FmiError {
            instance: name.to_string(),
            function: instantiate,
            status: Status::Error,
            message: Some(message),
        };
        let c_name = CString::new(name).map_err(|_| usage("the instance name contains a NUL byte".into()))?;
        let guid = CString::new(fmu.model().guid.as_str()).map_err(|_| usage("the GUID contains a NUL byte".into()))?;
        let location = match fmu.api() {
            Api::Fmi2(_) => fmu.resource_uri().to_owned(),
            Api::Fmi3(_) => fmu.resource_path(),
        };
        let uri = CString::new(location).map_err(|_| usage("the resource location contains a NUL byte".into()))?;
        let log = Box::new(LogSink::named(options.echo_log, name));
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(ffi::cosim_logger),
            allocateMemory: Some(ffi::calloc),
            freeMemory: Some(ffi::free),
            // Only for asynchronous doStep, which this master never asks for.
            stepFinished: None,
            componentEnvironment: &*log as *const LogSink as *mut c_void,
        });
        let mark = log.mark();
        // SAFETY: every pointer is to a NUL-terminated string, to the callbacks or to
        // the log sink, all owned by the Instance being built and so alive until after
        // the instance is freed.
        let component = unsafe {
            match fmu.api() {
                Api::Fmi2(f) => (f.instantiate)(
                    c_name.as_ptr(),
                    FMI2_COSIMULATION,
                    guid.as_ptr(),
                    uri.as_ptr(),
                    &*callbacks,
                    if options.visible { fmi2True } else { fmi2False },
                    if options.logging_on { fmi2True } else { fmi2False },
                ),
                // No event mode, no early return, no intermediate variables: the same
                // fixed-step master as for FMI 2.0.
                Api::Fmi3(f) => (f.instantiate_co_simulation)(
                    c_name.as_ptr(),
                    guid.as_ptr(),
                    uri.as_ptr(),
                    options.visible,
                    options.logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    &*log as *const LogSink as *mut c_void,
                    Some(log_message3),
                    None,
                ),
            }
        };
        let Some(component) = NonNull::new(component) else {
            return Err(FmiError {
                instance: name.to_string(),
                function: instantiate,
                status: Status::Error,
                message: Some(log.since(mark).pop().map_or_else(|| "returned NULL".to_string(), |m| m.message)),
            });
        };
        // FMI 3.0 reads and writes enumerations as Int64, Integers (Int32) apart.
        let mut enumerations: Vec<u32> = match fmu.api() {
            Api::Fmi2(_) => Vec::new(),
            Api::Fmi3(_) => fmu
                .model()
                .variables
                .iter()
                .filter(|v| v.kind == VariableKind::Enumeration)
                .map(|v| v.value_reference)
                .collect(),
        };
        enumerations.sort_unstable();
        Ok(Instance {
            component,
            name: name.to_string(),
            phase: Phase::Instantiated,
            experiment: Experiment::default(),
            enumerations,
            log,
            _callbacks: callbacks,
            _strings: [c_name, guid, uri],
            fmu,
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU's model description.
    pub fn model(&self) -> &ModelDescription {
        self.fmu.model()
    }

    /// Messages the FMU has logged (the most recent ones, up to a bound).
    pub fn log(&self) -> Vec<LogMessage> {
        self.log.messages()
    }

    /// Remove and return the logged messages.
    pub fn take_log(&mut self) -> Vec<LogMessage> {
        self.log.take()
    }

    /// The C name of a function in this instance's FMI version.
    fn named(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        match self.fmu.api() {
            Api::Fmi2(_) => fmi2,
            Api::Fmi3(_) => fmi3,
        }
    }

    /// Run one FMI call and map its status. `call` gets the function table and the
    /// instance; it must make exactly one FMI call on that instance. (fmi3Status has
    /// fmi2Status's numbers for OK … Fatal.)
    fn call(
        &mut self,
        function: &'static str,
        call: impl FnOnce(&Api, fmi2Component) -> fmi2Status,
    ) -> Result<Status, FmiError> {
        match self.phase {
            Phase::Fatal => return Err(self.refused(function, "an earlier call returned Fatal")),
            Phase::Failed if !function.ends_with("Reset") => {
                return Err(self.refused(function, "an earlier call returned Error; only a reset is allowed"));
            }
            _ => {}
        }
        let mark = self.log.mark();
        let status = Status::from_raw(call(self.fmu.api(), self.component.as_ptr()));
        match status {
            Status::Ok | Status::Warning => return Ok(status),
            Status::Error => self.phase = Phase::Failed,
            Status::Fatal => self.phase = Phase::Fatal,
            Status::Discard | Status::Pending => {}
        }
        Err(FmiError {
            instance: self.name.clone(),
            function,
            status,
            message: self.log.since(mark).pop().map(|m| m.message),
        })
    }

    fn refused(&self, function: &'static str, why: &str) -> FmiError {
        FmiError {
            instance: self.name.clone(),
            function,
            status: Status::Error,
            message: Some(format!("not called: {why}")),
        }
    }

    fn check_lengths(&self, function: &'static str, vrs: usize, values: usize) -> Result<(), FmiError> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.refused(function, &format!("{vrs} value references but {values} values")))
        }
    }

    /// `fmi2SetDebugLogging` / `fmi3SetDebugLogging` for the given categories (empty: all).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), FmiError> {
        let function = self.named("fmi2SetDebugLogging", "fmi3SetDebugLogging");
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<Result<_, _>>()
            .map_err(|_| self.refused(function, "a category contains a NUL byte"))?;
        let pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; the array holds `len` valid C strings.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.set_debug_logging)(
                        c,
                        if on { fmi2True } else { fmi2False },
                        pointers.len(),
                        pointers.as_ptr(),
                    ),
                    Api::Fmi3(f) => (f.set_debug_logging)(c, on, pointers.len(), pointers.as_ptr()),
                }
            }
        })?;
        Ok(())
    }

    /// `fmi2SetupExperiment`. FMI 3.0 has no such call: the values are kept and
    /// passed to `fmi3EnterInitializationMode`.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        if let Api::Fmi3(_) = self.fmu.api() {
            self.experiment = Experiment { tolerance, start, stop };
            return Ok(());
        }
        let (tol_defined, tol) = tolerance.map_or((fmi2False, 0.0), |t| (fmi2True, t));
        let (stop_defined, stop) = stop.map_or((fmi2False, 0.0), |t| (fmi2True, t));
        self.call("fmi2SetupExperiment", |api, c| match api {
            // SAFETY: `c` is this live instance; the arguments are plain values.
            Api::Fmi2(f) => unsafe { (f.setup_experiment)(c, tol_defined, tol, start, stop_defined, stop) },
            Api::Fmi3(_) => unreachable!("returned above"),
        })?;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`, or `fmi3EnterInitializationMode` with the
    /// values of [`Instance::setup_experiment`].
    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        let function = self.named("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        let e = self.experiment;
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; the arguments are plain values.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.enter_initialization_mode)(c),
                    Api::Fmi3(f) => (f.enter_initialization_mode)(
                        c,
                        e.tolerance.is_some(),
                        e.tolerance.unwrap_or(0.0),
                        e.start,
                        e.stop.is_some(),
                        e.stop.unwrap_or(0.0),
                    ),
                }
            }
        })?;
        self.phase = Phase::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode` / `fmi3ExitInitializationMode` (an FMI 3.0
    /// Co-Simulation instance without event mode is then in step mode).
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        let function = self.named("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.exit_initialization_mode)(c),
                    Api::Fmi3(f) => (f.exit_initialization_mode)(c),
                }
            }
        })?;
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// `fmi2DoStep` / `fmi3DoStep` from `t` over `h`. Returns Ok or Warning; Discard
    /// is an error here because a fixed-step master has no way to retry with a
    /// smaller step, and so is an FMI 3.0 FMU's request to terminate the simulation.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Status, FmiError> {
        let function = self.named("fmi2DoStep", "fmi3DoStep");
        let (mut event, mut terminate, mut early, mut reached) = (false, false, false, t);
        // noSetFMUStatePriorToCurrentPoint = true: this master never rolls back.
        let status = self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; the out-pointers are to locals.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.do_step)(c, t, h, fmi2True),
                    Api::Fmi3(f) => (f.do_step)(c, t, h, true, &mut event, &mut terminate, &mut early, &mut reached),
                }
            }
        })?;
        if terminate {
            return Err(FmiError {
                instance: self.name.clone(),
                function,
                status: Status::Discard,
                message: Some(format!("the FMU asked to terminate the simulation at t = {reached} s")),
            });
        }
        Ok(status)
    }

    /// `fmi2Terminate` / `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        let function = self.named("fmi2Terminate", "fmi3Terminate");
        // SAFETY: `c` is this live instance.
        self.call(function, |api, c| unsafe {
            match api {
                Api::Fmi2(f) => (f.terminate)(c),
                Api::Fmi3(f) => (f.terminate)(c),
            }
        })?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset` / `fmi3Reset`: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<(), FmiError> {
        let function = self.named("fmi2Reset", "fmi3Reset");
        // SAFETY: `c` is this live instance.
        self.call(function, |api, c| unsafe {
            match api {
                Api::Fmi2(f) => (f.reset)(c),
                Api::Fmi3(f) => (f.reset)(c),
            }
        })?;
        self.phase = Phase::Instantiated;
        self.experiment = Experiment::default();
        Ok(())
    }

    /// `fmi2GetReal` / `fmi3GetFloat64` into `values` (same length as `vrs`).
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        let function = self.named("fmi2GetReal", "fmi3GetFloat64");
        self.check_lengths(function, vrs.len(), values.len())?;
        let n = vrs.len();
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; both arrays have `n` elements (scalars).
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.get_real)(c, vrs.as_ptr(), n, values.as_mut_ptr()),
                    Api::Fmi3(f) => (f.get_float64)(c, vrs.as_ptr(), n, values.as_mut_ptr(), n),
                }
            }
        })?;
        Ok(())
    }

    /// `fmi2SetReal` / `fmi3SetFloat64`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let function = self.named("fmi2SetReal", "fmi3SetFloat64");
        self.check_lengths(function, vrs.len(), values.len())?;
        let n = vrs.len();
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; both arrays have `n` elements (scalars).
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.set_real)(c, vrs.as_ptr(), n, values.as_ptr()),
                    Api::Fmi3(f) => (f.set_float64)(c, vrs.as_ptr(), n, values.as_ptr(), n),
                }
            }
        })?;
        Ok(())
    }

    /// The positions in `vrs` of FMI 3.0 enumerations (read as Int64), and of the rest.
    fn split_enumerations(&self, vrs: &[u32]) -> (Vec<usize>, Vec<usize>) {
        (0..vrs.len()).partition(|&i| self.enumerations.binary_search(&vrs[i]).is_ok())
    }

    /// `fmi2GetInteger` (also for enumerations); for FMI 3.0 `fmi3GetInt32`, and
    /// `fmi3GetInt64` for enumerations.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        let function = self.named("fmi2GetInteger", "fmi3GetInt32");
        self.check_lengths(function, vrs.len(), values.len())?;
        let (enums, ints) = self.split_enumerations(vrs);
        if enums.is_empty() {
            let n = vrs.len();
            self.call(function, |api, c| {
                // SAFETY: `c` is this live instance; both arrays have `n` elements.
                unsafe {
                    match api {
                        Api::Fmi2(f) => (f.get_integer)(c, vrs.as_ptr(), n, values.as_mut_ptr()),
                        Api::Fmi3(f) => (f.get_int32)(c, vrs.as_ptr(), n, values.as_mut_ptr(), n),
                    }
                }
            })?;
            return Ok(());
        }
        let int_vrs: Vec<u32> = ints.iter().map(|&i| vrs[i]).collect();
        let mut int_values = vec![0i32; int_vrs.len()];
        if !int_vrs.is_empty() {
            self.get_integer(&int_vrs, &mut int_values)?;
        }
        let enum_vrs: Vec<u32> = enums.iter().map(|&i| vrs[i]).collect();
        let mut enum_values = vec![0i64; enum_vrs.len()];
        let n = enum_vrs.len();
        self.call("fmi3GetInt64", |api, c| match api {
            // SAFETY: `c` is this live instance; both arrays have `n` elements.
            Api::Fmi3(f) => unsafe { (f.get_int64)(c, enum_vrs.as_ptr(), n, enum_values.as_mut_ptr(), n) },
            Api::Fmi2(_) => unreachable!("FMI 2.0 instances have no enumerations apart"),
        })?;
        for (&i, v) in ints.iter().zip(int_values) {
            values[i] = v;
        }
        for (&i, v) in enums.iter().zip(enum_values) {
            values[i] = i32::try_from(v).map_err(|_| {
                self.refused("fmi3GetInt64", &format!("enumeration value {v} of {} exceeds 32 bits", vrs[i]))
            })?;
        }
        Ok(())
    }

    /// `fmi2SetInteger` (also for enumerations); for FMI 3.0 `fmi3SetInt32`, and
    /// `fmi3SetInt64` for enumerations.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        let function = self.named("fmi2SetInteger", "fmi3SetInt32");
        self.check_lengths(function, vrs.len(), values.len())?;
        let (enums, ints) = self.split_enumerations(vrs);
        if enums.is_empty() {
            let n = vrs.len();
            self.call(function, |api, c| {
                // SAFETY: `c` is this live instance; both arrays have `n` elements.
                unsafe {
                    match api {
                        Api::Fmi2(f) => (f.set_integer)(c, vrs.as_ptr(), n, values.as_ptr()),
                        Api::Fmi3(f) => (f.set_int32)(c, vrs.as_ptr(), n, values.as_ptr(), n),
                    }
                }
            })?;
            return Ok(());
        }
        if !ints.is_empty() {
            let int_vrs: Vec<u32> = ints.iter().map(|&i| vrs[i]).collect();
            let int_values: Vec<i32> = ints.iter().map(|&i| values[i]).collect();
            self.set_integer(&int_vrs, &int_values)?;
        }
        let enum_vrs: Vec<u32> = enums.iter().map(|&i| vrs[i]).collect();
        let enum_values: Vec<i64> = enums.iter().map(|&i| i64::from(values[i])).collect();
        let n = enum_vrs.len();
        self.call("fmi3SetInt64", |api, c| match api {
            // SAFETY: `c` is this live instance; both arrays have `n` elements.
            Api::Fmi3(f) => unsafe { (f.set_int64)(c, enum_vrs.as_ptr(), n, enum_values.as_ptr(), n) },
            Api::Fmi2(_) => unreachable!("FMI 2.0 instances have no enumerations apart"),
        })?;
        Ok(())
    }

    /// `fmi2GetBoolean` / `fmi3GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmiError> {
        let function = self.named("fmi2GetBoolean", "fmi3GetBoolean");
        self.check_lengths(function, vrs.len(), values.len())?;
        let n = vrs.len();
        let mut raw = vec![fmi2False; n];
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; the arrays have `n` elements, and
            // fmi3Boolean is C's bool, as Rust's bool is.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.get_boolean)(c, vrs.as_ptr(), n, raw.as_mut_ptr()),
                    Api::Fmi3(f) => (f.get_boolean)(c, vrs.as_ptr(), n, values.as_mut_ptr(), n),
                }
            }
        })?;
        if let Api::Fmi2(_) = self.fmu.api() {
            for (v, r) in values.iter_mut().zip(raw) {
                *v = r != fmi2False;
            }
        }
        Ok(())
    }

    /// `fmi2SetBoolean` / `fmi3SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        let function = self.named("fmi2SetBoolean", "fmi3SetBoolean");
        self.check_lengths(function, vrs.len(), values.len())?;
        let n = vrs.len();
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| if b { fmi2True } else { fmi2False }).collect();
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; the arrays have `n` elements.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.set_boolean)(c, vrs.as_ptr(), n, raw.as_ptr()),
                    Api::Fmi3(f) => (f.set_boolean)(c, vrs.as_ptr(), n, values.as_ptr(), n),
                }
            }
        })?;
        Ok(())
    }

    /// `fmi2GetString` / `fmi3GetString`, copied out (the FMU's strings are only
    /// valid until its next call).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, FmiError> {
        let function = self.named("fmi2GetString", "fmi3GetString");
        let n = vrs.len();
        let mut raw: Vec<fmi2String> = vec![std::ptr::null(); n];
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; both arrays have `n` elements.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.get_string)(c, vrs.as_ptr(), n, raw.as_mut_ptr()),
                    Api::Fmi3(f) => (f.get_string)(c, vrs.as_ptr(), n, raw.as_mut_ptr(), n),
                }
            }
        })?;
        Ok(raw
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned a NUL-terminated string that stays valid
                    // until its next call; it is copied right away.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// `fmi2SetString` / `fmi3SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        let function = self.named("fmi2SetString", "fmi3SetString");
        self.check_lengths(function, vrs.len(), values.len())?;
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(*s))
            .collect::<Result<_, _>>()
            .map_err(|_| self.refused(function, "a value contains a NUL byte"))?;
        let pointers: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        let n = vrs.len();
        self.call(function, |api, c| {
            // SAFETY: `c` is this live instance; both arrays have `n` elements, the
            // strings live until after the call.
            unsafe {
                match api {
                    Api::Fmi2(f) => (f.set_string)(c, vrs.as_ptr(), n, pointers.as_ptr()),
                    Api::Fmi3(f) => (f.set_string)(c, vrs.as_ptr(), n, pointers.as_ptr(), n),
                }
            }
        })?;
        Ok(())
    }

    fn variable(&self, name: &str) -> Result<ScalarVariable> {
        Ok(self.fmu.model().require_variable(name)?.clone())
    }

    /// The value of the variable called `name`, typed by its base type.
    pub fn get(&mut self, name: &str) -> Result<Value> {
        let v = self.variable(name)?;
        let vr = [v.value_reference];
        Ok(match v.kind {
            VariableKind::Real => {
                let mut x = [0.0];
                self.get_real(&vr, &mut x)?;
                Value::Real(x[0])
            }
            VariableKind::Integer | VariableKind::Enumeration => {
                let mut x = [0];
                self.get_integer(&vr, &mut x)?;
                Value::Integer(x[0])
            }
            VariableKind::Boolean => {
                let mut x = [false];
                self.get_boolean(&vr, &mut x)?;
                Value::Boolean(x[0])
            }
            VariableKind::String => Value::String(self.get_string(&vr)?.remove(0)),
        })
    }

    /// Set the variable called `name`. Integers are accepted for Real variables, and
    /// integral reals for Integer and Enumeration variables.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        let v = self.variable(name)?;
        let vr = [v.value_reference];
        match (v.kind, value) {
            (VariableKind::Real, Value::Real(x)) => self.set_real(&vr, &[*x])?,
            (VariableKind::Real, Value::Integer(i)) => self.set_real(&vr, &[f64::from(*i)])?,
            (VariableKind::Integer | VariableKind::Enumeration, Value::Integer(i)) => self.set_integer(&vr, &[*i])?,
            (VariableKind::Integer | VariableKind::Enumeration, Value::Real(x))
                if x.fract() == 0.0 && (f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(x) =>
            {
                self.set_integer(&vr, &[*x as i32])?
            }
            (VariableKind::Boolean, Value::Boolean(b)) => self.set_boolean(&vr, &[*b])?,
            (VariableKind::String, Value::String(s)) => self.set_string(&vr, &[s])?,
            (kind, value) => bail!("{}.{name} is {kind:?}; it cannot be set to {value}", self.name),
        }
        Ok(())
    }

    /// The Real variable called `name`.
    pub fn get_real_by_name(&mut self, name: &str) -> Result<f64> {
        match self.get(name)? {
            Value::Real(x) => Ok(x),
            other => Err(anyhow!("{name} is not Real (it is {other})")),
        }
    }

    /// Set the Real variable called `name`.
    pub fn set_real_by_name(&mut self, name: &str, value: f64) -> Result<()> {
        self.set(name, &Value::Real(value))
    }

    /// The Integer or Enumeration variable called `name`.
    pub fn get_integer_by_name(&mut self, name: &str) -> Result<i32> {
        match self.get(name)? {
            Value::Integer(x) => Ok(x),
            other => Err(anyhow!("{name} is not Integer (it is {other})")),
        }
    }

    /// Set the Integer or Enumeration variable called `name`.
    pub fn set_integer_by_name(&mut self, name: &str, value: i32) -> Result<()> {
        self.set(name, &Value::Integer(value))
    }

    /// The Boolean variable called `name`.
    pub fn get_boolean_by_name(&mut self, name: &str) -> Result<bool> {
        match self.get(name)? {
            Value::Boolean(x) => Ok(x),
            other => Err(anyhow!("{name} is not Boolean (it is {other})")),
        }
    }

    /// Set the Boolean variable called `name`.
    pub fn set_boolean_by_name(&mut self, name: &str, value: bool) -> Result<()> {
        self.set(name, &Value::Boolean(value))
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let api = *self.fmu.api();
        let c = self.component.as_ptr();
        match self.phase {
            // After fmi2Fatal the standard allows no further call on any instance of
            // the FMU, not even fmi2FreeInstance: leaking is the only safe choice.
            Phase::Fatal => return,
            // SAFETY: `c` is this live instance, initialized and not yet terminated.
            // A failure is of no use here: the instance is freed right after.
            Phase::Stepping => unsafe {
                match api {
                    Api::Fmi2(f) => (f.terminate)(c),
                    Api::Fmi3(f) => (f.terminate)(c),
                };
            },
            Phase::Instantiated | Phase::Initializing | Phase::Terminated | Phase::Failed => {}
        }
        // SAFETY: `c` is this live instance and is never used again; the callbacks and
        // log sink it points to are dropped only after this.
        unsafe {
            match api {
                Api::Fmi2(f) => (f.free_instance)(c),
                Api::Fmi3(f) => (f.free_instance)(c),
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_instance_function_status_and_message() {
        let e = FmiError {
            instance: "plant".into(),
            function: "fmi2SetReal",
            status: Status::Error,
            message: Some("x is outside [0, 1]".into()),
        };
        assert_eq!(e.to_string(), "plant: fmi2SetReal returned fmi2Error: x is outside [0, 1]");
        let e = FmiError { function: "fmi3DoStep", status: Status::Discard, message: None, ..e };
        assert_eq!(e.to_string(), "plant: fmi3DoStep returned fmi3Discard (the FMU logged no message)");
    }
}
