//! The C side: pointer checks, the panic boundary, and the generic bodies of every
//! exported function. The only file of the crate with `unsafe`.
//!
//! Each exported function is one short call into [`guard`], which turns the handle
//! into an [`Instance`], catches panics (a panic becomes fmi3Fatal and a log line,
//! never an abort of the importing process) and logs every error it returns.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{CStr, CString};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi2::instance::LogSink;
// The fmi2 layer's status: its values are FMI 3.0's (fmi2Pending, the one extra, never occurs).
use fmi2::Status as LayerStatus;
use fmi2::{Context, Error, Result};

use crate::instance::{Call, Instance};
// The C types are re-exported: `fmi3::ffi::fmi3Instance` and the like stay valid.
pub use crate::types::*;
use crate::{Export, instantiation_token};

/// The heap object behind an `fmi3Instance`. The tag lets a handle of another model,
/// of the model's FMI 2.0 shell, or garbage that happens to be readable be refused.
#[repr(C)]
struct Handle<E: Export> {
    tag: u64,
    instance: Instance<E>,
}

fn fnv(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

fn tag_of<E: Export>() -> u64 {
    fnv(<E::Model as fmi2::Model>::INFO.model_identifier) ^ 0x464d_4933_4641_4345 // "FMI3FACE"
}

/// The importer's message callback with its environment.
struct Logger {
    callback: unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String),
    environment: fmi3InstanceEnvironment,
}

// The environment pointer belongs to the importer, which calls us from the thread
// that owns the instance; we only hand it back to its own callback.
unsafe impl Send for Logger {}

impl Logger {
    fn emit(&self, status: LayerStatus, category: &str, message: &str) {
        // FMI 3.0 messages are plain text, not printf formats: no escaping of `%`.
        let text = CString::new(fmi3_wording(message).replace('\0', " ")).unwrap_or_default();
        let category = CString::new(category).unwrap_or_default();
        // SAFETY: the callback is the importer's; both strings outlive the call.
        unsafe { (self.callback)(self.environment, status as fmi3Status, category.as_ptr(), text.as_ptr()) };
    }
}

/// The inner fmi2 instance words a few of its messages in FMI 2.0 terms (its state
/// StepComplete, the function that set the stop time, the step's warning prefix); an
/// FMI 3.0 importer reads them in its own.
fn fmi3_wording(message: &str) -> String {
    message
        .replace("in state StepComplete", "in state StepMode")
        .replace("set in fmi2SetupExperiment", "set in fmi3EnterInitializationMode")
        .replace("fmi2DoStep: ", "fmi3DoStep: ")
}

fn sink(logger: Option<Logger>) -> LogSink {
    Box::new(move |status, category, message| {
        if let Some(l) = &logger {
            l.emit(status, category, message);
        }
    })
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Turn a handle into its instance, refusing NULL and foreign handles.
///
/// # Safety
/// `c` is NULL or a pointer returned by an instantiate function of this crate and
/// not freed.
unsafe fn instance<'a, E: Export>(c: fmi3Instance) -> Option<&'a mut Instance<E>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: the tag is the first field of a repr(C) Handle, for every model.
    let tag = unsafe { *(c as *const u64) };
    if tag != tag_of::<E>() {
        return None;
    }
    // SAFETY: the tag says this is our Handle<E>.
    Some(unsafe { &mut (*(c as *mut Handle<E>)).instance })
}

/// Run one exported function's body on the instance behind `c`.
///
/// # Safety
/// `c` is NULL or a pointer returned by an instantiate function of this crate and not freed.
pub unsafe fn guard<E: Export>(c: fmi3Instance, call: Call, body: impl FnOnce(&mut Instance<E>) -> Result<()>) -> fmi3Status {
    // SAFETY: forwarded from the caller.
    let Some(inst) = (unsafe { instance::<E>(c) }) else {
        // Without an instance there is no logger to report to.
        eprintln!(
            "{}: invalid fmi3Instance (NULL or not a {} instance)",
            call.c_name(),
            <E::Model as fmi2::Model>::INFO.model_identifier
        );
        return LayerStatus::Error as fmi3Status;
    };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(())) => LayerStatus::Ok as fmi3Status,
        Ok(Err(e)) => {
            inst.log_error(call, &e);
            e.status as fmi3Status
        }
        Err(payload) => {
            inst.set_fatal();
            let message = format!("internal error (panic): {}", panic_message(payload.as_ref()));
            inst.log_error(call, &Error::fatal(message));
            LayerStatus::Fatal as fmi3Status
        }
    }
}

/// A read-only view of `n` elements, refusing NULL where `n > 0`.
///
/// # Safety
/// If non-NULL, `ptr` points to `n` initialized elements.
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(Error::error(format!("{what} is NULL but {n} elements were passed")))
    } else {
        // SAFETY: guaranteed by the caller.
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// A writable view of `n` elements, refusing NULL where `n > 0`.
///
/// # Safety
/// If non-NULL, `ptr` points to `n` writable elements.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if ptr.is_null() {
        Err(Error::error(format!("{what} is NULL but {n} elements were passed")))
    } else {
        // SAFETY: guaranteed by the caller.
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// Booleans written by foreign code, read as bytes: any non-zero byte is true (a byte
/// other than 0 or 1 would not be a valid Rust `bool`).
///
/// # Safety
/// If non-NULL, `ptr` points to `n` bytes.
unsafe fn booleans(ptr: *const fmi3Boolean, n: usize, what: &str) -> Result<Vec<bool>> {
    // SAFETY: a bool has the size and alignment of a byte.
    Ok(unsafe { slice(ptr as *const u8, n, what) }?.iter().map(|&b| b != 0).collect())
}

/// A NUL-terminated string argument, refusing NULL and invalid UTF-8.
///
/// # Safety
/// If non-NULL, `s` is a NUL-terminated string.
unsafe fn string<'a>(s: fmi3String, what: &str) -> Result<&'a str> {
    if s.is_null() {
        return Err(Error::error(format!("{what} is NULL")));
    }
    // SAFETY: guaranteed by the caller.
    unsafe { CStr::from_ptr(s) }.to_str().map_err(|_| Error::error(format!("{what} is not valid UTF-8")))
}

/// A pointer for one output value.
///
/// # Safety
/// If non-NULL, `p` is writable.
unsafe fn out<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T> {
    // SAFETY: guaranteed by the caller.
    unsafe { p.as_mut() }.ok_or_else(|| Error::error(format!("{what} is NULL")))
}

/// `fmi3GetVersion`.
pub fn get_version() -> fmi3String {
    c"3.0".as_ptr()
}

fn report(logger: &Option<Logger>, function: &str, message: &str) {
    match logger {
        Some(l) => l.emit(LayerStatus::Error, "logStatusError", &format!("{function}: {message}")),
        None => eprintln!("{function}: {message}"),
    }
}

/// `fmi3InstantiateCoSimulation`: returns NULL, after logging why, when the arguments
/// are refused (among them `eventModeUsed = true`: this FMU has no Event Mode).
///
/// # Safety
/// Pointer arguments are NULL or valid as the FMI standard defines them.
pub unsafe fn instantiate_co_simulation<E: Export>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    n_required_intermediate: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    const FUNCTION: &str = "fmi3InstantiateCoSimulation";
    let logger = log_message.map(|callback| Logger { callback, environment });
    let checked = (|| -> std::result::Result<(String, Context), String> {
        // SAFETY: instance_name is NULL or NUL-terminated.
        let name = unsafe { string(instance_name, "instanceName") }.map_err(|e| e.message)?;
        if name.is_empty() {
            return Err("instanceName is empty".into());
        }
        if event_mode_used {
            return Err("eventModeUsed = true is not supported: this FMU has no Event Mode (hasEventMode = false)".into());
        }
        if n_required_intermediate > 0 {
            return Err(format!(
                "{n_required_intermediate} intermediate variables were required, but this FMU provides no intermediate update"
            ));
        }
        // SAFETY: token is NULL or NUL-terminated.
        let given = unsafe { string(token, "instantiationToken") }.map_err(|e| e.message)?;
        let expected = instantiation_token::<E>();
        if given != expected {
            return Err(format!("instantiationToken mismatch: the importer passed {given}, this binary is {expected}"));
        }
        // FMI 3.0 passes a plain path to the resources directory (no URI); NULL or
        // empty is fine for models that need no resources.
        // SAFETY: resource_path is NULL or NUL-terminated.
        let resource_dir = unsafe { string(resource_path, "resourcePath") }
            .ok()
            .filter(|p| !p.is_empty())
            .map(std::path::PathBuf::from);
        Ok((name.to_owned(), Context { resource_dir }))
    })();
    let (name, context) = match checked {
        Ok(ok) => ok,
        Err(message) => {
            report(&logger, FUNCTION, &message);
            return std::ptr::null_mut();
        }
    };
    let created = catch_unwind(AssertUnwindSafe(|| {
        let sink_logger = log_message.map(|callback| Logger { callback, environment });
        Instance::<E>::new(&name, logging_on, sink(sink_logger), context)
    }));
    match created {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Handle { tag: tag_of::<E>(), instance })) as fmi3Instance,
        Ok(Err(e)) => {
            report(&logger, FUNCTION, &e.message);
            std::ptr::null_mut()
        }
        Err(payload) => {
            report(&logger, FUNCTION, &format!("internal error (panic): {}", panic_message(payload.as_ref())));
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: logged
/// and refused with NULL, since this FMU implements Co-Simulation only.
pub fn instantiate_unsupported(function: &str, environment: fmi3InstanceEnvironment, log_message: fmi3LogMessageCallback) -> fmi3Instance {
    let logger = log_message.map(|callback| Logger { callback, environment });
    report(&logger, function, "this FMU implements Co-Simulation only (use fmi3InstantiateCoSimulation)");
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`; a NULL instance is ignored, as the standard asks.
///
/// # Safety
/// `c` is NULL or a live handle of this model; it is invalid afterwards.
pub unsafe fn free_instance<E: Export>(c: fmi3Instance) {
    if c.is_null() {
        return;
    }
    // SAFETY: forwarded from the caller.
    let status = unsafe { guard::<E>(c, Call::FreeInstance, |inst| inst.check(Call::FreeInstance)) };
    if status == LayerStatus::Ok as fmi3Status {
        // SAFETY: guard accepted the handle, so it is a Box<Handle<E>> from instantiate.
        drop(unsafe { Box::from_raw(c as *mut Handle<E>) });
    }
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// `categories` is NULL or holds `n` string pointers.
pub unsafe fn set_debug_logging<E: Export>(c: fmi3Instance, on: fmi3Boolean, n: usize, categories: *const fmi3String) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::SetDebugLogging, |inst| {
            let names = slice(categories, n, "categories")?
                .iter()
                .map(|&s| string(s, "a category").map(str::to_owned))
                .collect::<Result<Vec<_>>>()?;
            inst.set_debug_logging(on, &names)
        })
    }
}

/// `fmi3EnterInitializationMode`, which carries the experiment's start and stop time.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn enter_initialization_mode<E: Export>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    unsafe { guard::<E>(c, Call::EnterInitializationMode, |inst| inst.enter_initialization_mode(start, stop_defined.then_some(stop))) }
}

/// Functions that take only the instance; the unsupported ones log why.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn simple<E: Export>(c: fmi3Instance, call: Call) -> fmi3Status {
    unsafe {
        guard::<E>(c, call, |inst| match call {
            Call::EnterConfigurationMode => inst.enter_configuration_mode(),
            Call::ExitConfigurationMode => inst.exit_configuration_mode(),
            Call::ExitInitializationMode => inst.exit_initialization_mode(),
            Call::Terminate => inst.terminate(),
            Call::Reset => inst.reset(),
            // Every other function reaching here is unsupported: check logs why.
            other => inst.check(other).and(Err(Error::error(format!("{} is not implemented", other.c_name())))),
        })
    }
}

/// `fmi3GetFloat64`.
///
/// # Safety
/// `vr` holds `nvr` and `value` holds `n` elements, or is NULL where the count is 0.
pub unsafe fn get_float64<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *mut fmi3Float64, n: usize) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::GetFloat64, |inst| inst.get_float64(slice(vr, nvr, "valueReferences")?, slice_mut(value, n, "values")?))
    }
}

/// `fmi3SetFloat64`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_float64<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *const fmi3Float64, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::SetFloat64, |inst| inst.set_float64(slice(vr, nvr, "valueReferences")?, slice(value, n, "values")?)) }
}

/// `fmi3GetInt32`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_int32<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *mut fmi3Int32, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::GetInt32, |inst| inst.get_int32(slice(vr, nvr, "valueReferences")?, slice_mut(value, n, "values")?)) }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_int32<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *const fmi3Int32, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::SetInt32, |inst| inst.set_int32(slice(vr, nvr, "valueReferences")?, slice(value, n, "values")?)) }
}

/// `fmi3GetUInt64`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_uint64<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *mut fmi3UInt64, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::GetUInt64, |inst| inst.get_uint64(slice(vr, nvr, "valueReferences")?, slice_mut(value, n, "values")?)) }
}

/// `fmi3SetUInt64`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_uint64<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *const fmi3UInt64, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::SetUInt64, |inst| inst.set_uint64(slice(vr, nvr, "valueReferences")?, slice(value, n, "values")?)) }
}

/// `fmi3GetBoolean`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_boolean<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *mut fmi3Boolean, n: usize) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::GetBoolean, |inst| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            // Written as bytes: the importer's buffer may hold anything before.
            let out = slice_mut(value as *mut u8, n, "values")?;
            let mut flags = vec![false; n];
            inst.get_boolean(vrs, &mut flags)?;
            out.iter_mut().zip(flags).for_each(|(o, f)| *o = u8::from(f));
            Ok(())
        })
    }
}

/// `fmi3SetBoolean`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_boolean<E: Export>(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *const fmi3Boolean, n: usize) -> fmi3Status {
    unsafe { guard::<E>(c, Call::SetBoolean, |inst| inst.set_boolean(slice(vr, nvr, "valueReferences")?, &booleans(value, n, "values")?)) }
}

/// The get and set functions of the types this FMU has no variables of (Float32, the
/// 8-, 16- and 64-bit integers, UInt32, String, Binary): OK for no value references,
/// else fmi3Error naming what the first one is.
///
/// # Safety
/// `vr` holds `nvr` elements or is NULL with `nvr = 0`.
pub unsafe fn no_variables<E: Export>(c: fmi3Instance, call: Call, vr: *const fmi3ValueReference, nvr: usize, type_name: &str) -> fmi3Status {
    unsafe { guard::<E>(c, call, |inst| inst.no_variables_of_type(call, slice(vr, nvr, "valueReferences")?, type_name)) }
}

/// `fmi3DoStep`: the four outputs are written whenever their pointers are valid,
/// also when the step fails (`lastSuccessfulTime` is then the time before it).
///
/// # Safety
/// The output pointers are NULL or writable.
pub unsafe fn do_step<E: Export>(
    c: fmi3Instance,
    current: fmi3Float64,
    step: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::DoStep, |inst| {
            let event = out(event_handling_needed, "eventHandlingNeeded")?;
            let terminate = out(terminate_simulation, "terminateSimulation")?;
            let early = out(early_return, "earlyReturn")?;
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            let result = inst.do_step(current, step);
            // No events, never a request to stop, never an early return: the step
            // either completes or fails as a whole.
            *event = false;
            *terminate = false;
            *early = false;
            *last = inst.time();
            result
        })
    }
}

/// The tagged box behind an `fmi3FMUState`: the sealed bytes, with a tag so that a
/// pointer that is not one of ours is refused.
#[repr(C)]
struct StateBox {
    tag: u64,
    bytes: Vec<u8>,
}

fn state_tag<E: Export>() -> u64 {
    tag_of::<E>() ^ 0x5354_4154_4553_5445 // "STATESTE": distinct from instance handles
}

/// The buffer behind an `fmi3FMUState`, refusing NULL and foreign pointers.
///
/// # Safety
/// `s` is NULL or a state returned by this FMU and not freed.
unsafe fn state_box<'a, E: Export>(s: fmi3FMUState) -> Result<&'a mut StateBox> {
    if s.is_null() {
        return Err(Error::error("the FMU state is NULL"));
    }
    // SAFETY: the tag is the first field of a repr(C) StateBox.
    if unsafe { *(s as *const u64) } != state_tag::<E>() {
        return Err(Error::error("the FMU state was not created by this FMU"));
    }
    // SAFETY: the tag says this is our StateBox.
    Ok(unsafe { &mut *(s as *mut StateBox) })
}

fn new_state_box<E: Export>(bytes: Vec<u8>) -> fmi3FMUState {
    Box::into_raw(Box::new(StateBox { tag: state_tag::<E>(), bytes })) as fmi3FMUState
}

/// `fmi3GetFMUState`: a new state, or the given one overwritten.
///
/// # Safety
/// `state` is NULL or points to NULL or to a state of this FMU.
pub unsafe fn get_fmu_state<E: Export>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::GetFMUState, |inst| {
            let slot = out(state, "FMUState")?;
            let bytes = inst.save_state()?;
            if slot.is_null() {
                *slot = new_state_box::<E>(bytes);
            } else {
                state_box::<E>(*slot)?.bytes = bytes;
            }
            Ok(())
        })
    }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// `state` is NULL or a state of this FMU.
pub unsafe fn set_fmu_state<E: Export>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::SetFMUState, |inst| {
            let b = state_box::<E>(state)?;
            inst.restore_state(&b.bytes)
        })
    }
}

/// `fmi3FreeFMUState`: frees and sets the pointer to NULL; a NULL state is fine.
///
/// # Safety
/// `state` is NULL or points to NULL or to a state of this FMU.
pub unsafe fn free_fmu_state<E: Export>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::FreeFMUState, |inst| {
            inst.check(Call::FreeFMUState)?;
            let slot = out(state, "FMUState")?;
            if !slot.is_null() {
                state_box::<E>(*slot)?;
                drop(Box::from_raw(*slot as *mut StateBox));
                *slot = std::ptr::null_mut();
            }
            Ok(())
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// `state` is NULL or a state of this FMU; `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<E: Export>(c: fmi3Instance, state: fmi3FMUState, size: *mut usize) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::SerializedFMUStateSize, |inst| {
            inst.check(Call::SerializedFMUStateSize)?;
            *out(size, "size")? = state_box::<E>(state)?.bytes.len();
            Ok(())
        })
    }
}

/// `fmi3SerializeFMUState`.
///
/// # Safety
/// `state` is NULL or a state of this FMU; `buffer` is NULL or holds `size` bytes.
pub unsafe fn serialize_fmu_state<E: Export>(c: fmi3Instance, state: fmi3FMUState, buffer: *mut fmi3Byte, size: usize) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::SerializeFMUState, |inst| {
            inst.check(Call::SerializeFMUState)?;
            let bytes = &state_box::<E>(state)?.bytes;
            if size < bytes.len() {
                return Err(Error::error(format!("the buffer holds {size} bytes, the state needs {}", bytes.len())));
            }
            slice_mut(buffer, bytes.len(), "serializedState")?.copy_from_slice(bytes);
            Ok(())
        })
    }
}

/// `fmi3DeserializeFMUState`: checks the buffer, then makes a new state of it.
///
/// # Safety
/// `buffer` is NULL or holds `size` bytes; `state` is NULL or writable.
pub unsafe fn deserialize_fmu_state<E: Export>(c: fmi3Instance, buffer: *const fmi3Byte, size: usize, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        guard::<E>(c, Call::DeserializeFMUState, |inst| {
            let bytes = slice(buffer, size, "serializedState")?;
            inst.check_serialized_state(bytes)?;
            let slot = out(state, "FMUState")?;
            if slot.is_null() {
                *slot = new_state_box::<E>(bytes.to_vec());
            } else {
                // Reuse the given state, as for fmi3GetFMUState.
                state_box::<E>(*slot)?.bytes = bytes.to_vec();
            }
            Ok(())
        })
    }
}

/// Emit every FMI 3.0 function (Co-Simulation, and Model Exchange and Scheduled
/// Execution as refusals, since importers resolve every symbol) for an [`Export`].
/// Invoke once, in the FMU shell crate's root.
#[macro_export]
macro_rules! export_fmi3 {
    ($export:ty) => {
        #[allow(non_snake_case, clippy::too_many_arguments)]
        mod fmi3_exports {
            use super::*;
            use $crate::ffi as f;
            use $crate::types::*;
            use $crate::Call;
            type E = $export;
            type VR = *const fmi3ValueReference;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> fmi3String { f::get_version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(c: fmi3Instance, on: fmi3Boolean, n: usize, cats: *const fmi3String) -> fmi3Status { unsafe { f::set_debug_logging::<E>(c, on, n, cats) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(_name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: fmi3Boolean, _logging: fmi3Boolean, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback) -> fmi3Instance { f::instantiate_unsupported("fmi3InstantiateModelExchange", env, log) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: fmi3String, token: fmi3String, res: fmi3String, visible: fmi3Boolean, logging: fmi3Boolean, event_mode: fmi3Boolean, early: fmi3Boolean, required: VR, n_required: usize, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, update: fmi3IntermediateUpdateCallback) -> fmi3Instance { unsafe { f::instantiate_co_simulation::<E>(name, token, res, visible, logging, event_mode, early, required, n_required, env, log, update) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(_name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: fmi3Boolean, _logging: fmi3Boolean, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, _clock: fmi3ClockUpdateCallback, _lock: fmi3LockPreemptionCallback, _unlock: fmi3UnlockPreemptionCallback) -> fmi3Instance { f::instantiate_unsupported("fmi3InstantiateScheduledExecution", env, log) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) { unsafe { f::free_instance::<E>(c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(c: fmi3Instance, td: fmi3Boolean, tol: fmi3Float64, start: fmi3Float64, sd: fmi3Boolean, stop: fmi3Float64) -> fmi3Status { unsafe { f::enter_initialization_mode::<E>(c, td, tol, start, sd, stop) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::ExitInitializationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::EnterEventMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::Terminate) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::Reset) } }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3Float32, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetFloat32, vr, nvr, "Float32") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(c: fmi3Instance, vr: VR, nvr: usize, v: *mut fmi3Float64, n: usize) -> fmi3Status { unsafe { f::get_float64::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3Int8, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetInt8, vr, nvr, "Int8") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3UInt8, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetUInt8, vr, nvr, "UInt8") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3Int16, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetInt16, vr, nvr, "Int16") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3UInt16, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetUInt16, vr, nvr, "UInt16") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(c: fmi3Instance, vr: VR, nvr: usize, v: *mut fmi3Int32, n: usize) -> fmi3Status { unsafe { f::get_int32::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3UInt32, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetUInt32, vr, nvr, "UInt32") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3Int64, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetInt64, vr, nvr, "Int64") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(c: fmi3Instance, vr: VR, nvr: usize, v: *mut fmi3UInt64, n: usize) -> fmi3Status { unsafe { f::get_uint64::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(c: fmi3Instance, vr: VR, nvr: usize, v: *mut fmi3Boolean, n: usize) -> fmi3Status { unsafe { f::get_boolean::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(c: fmi3Instance, vr: VR, nvr: usize, _v: *mut fmi3String, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetString, vr, nvr, "String") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(c: fmi3Instance, vr: VR, nvr: usize, _s: *mut usize, _v: *mut fmi3Binary, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::GetBinary, vr, nvr, "Binary") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: fmi3Instance, _vr: VR, _nvr: usize, _v: *mut fmi3Clock) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetClock) } }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3Float32, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetFloat32, vr, nvr, "Float32") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(c: fmi3Instance, vr: VR, nvr: usize, v: *const fmi3Float64, n: usize) -> fmi3Status { unsafe { f::set_float64::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3Int8, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetInt8, vr, nvr, "Int8") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3UInt8, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetUInt8, vr, nvr, "UInt8") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3Int16, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetInt16, vr, nvr, "Int16") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3UInt16, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetUInt16, vr, nvr, "UInt16") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(c: fmi3Instance, vr: VR, nvr: usize, v: *const fmi3Int32, n: usize) -> fmi3Status { unsafe { f::set_int32::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3UInt32, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetUInt32, vr, nvr, "UInt32") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3Int64, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetInt64, vr, nvr, "Int64") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(c: fmi3Instance, vr: VR, nvr: usize, v: *const fmi3UInt64, n: usize) -> fmi3Status { unsafe { f::set_uint64::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(c: fmi3Instance, vr: VR, nvr: usize, v: *const fmi3Boolean, n: usize) -> fmi3Status { unsafe { f::set_boolean::<E>(c, vr, nvr, v, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(c: fmi3Instance, vr: VR, nvr: usize, _v: *const fmi3String, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetString, vr, nvr, "String") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(c: fmi3Instance, vr: VR, nvr: usize, _s: *const usize, _v: *const fmi3Binary, _n: usize) -> fmi3Status { unsafe { f::no_variables::<E>(c, Call::SetBinary, vr, nvr, "Binary") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: fmi3Instance, _vr: VR, _nvr: usize, _v: *const fmi3Clock) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetClock) } }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: fmi3Instance, _vr: fmi3ValueReference, _n: *mut usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetNumberOfVariableDependencies) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(c: fmi3Instance, _d: fmi3ValueReference, _ed: *mut usize, _i: *mut fmi3ValueReference, _ei: *mut usize, _k: *mut fmi3DependencyKind, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetVariableDependencies) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { unsafe { f::get_fmu_state::<E>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status { unsafe { f::set_fmu_state::<E>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { unsafe { f::free_fmu_state::<E>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, n: *mut usize) -> fmi3Status { unsafe { f::serialized_fmu_state_size::<E>(c, s, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, b: *mut fmi3Byte, n: usize) -> fmi3Status { unsafe { f::serialize_fmu_state::<E>(c, s, b, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: fmi3Instance, b: *const fmi3Byte, n: usize, s: *mut fmi3FMUState) -> fmi3Status { unsafe { f::deserialize_fmu_state::<E>(c, b, n, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: fmi3Instance, _u: VR, _nu: usize, _k: VR, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sens: *mut fmi3Float64, _nsens: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetDirectionalDerivative) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: fmi3Instance, _u: VR, _nu: usize, _k: VR, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sens: *mut fmi3Float64, _nsens: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetAdjointDerivative) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::EnterConfigurationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::ExitConfigurationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: fmi3Instance, _vr: VR, _n: usize, _i: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetIntervalDecimal) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(c: fmi3Instance, _vr: VR, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetIntervalFraction) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(c: fmi3Instance, _vr: VR, _n: usize, _s: *mut fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetShiftDecimal) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(c: fmi3Instance, _vr: VR, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetShiftFraction) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: fmi3Instance, _vr: VR, _n: usize, _i: *const fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetIntervalDecimal) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(c: fmi3Instance, _vr: VR, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetIntervalFraction) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(c: fmi3Instance, _vr: VR, _n: usize, _s: *const fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetShiftDecimal) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(c: fmi3Instance, _vr: VR, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetShiftFraction) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::EvaluateDiscreteStates) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: fmi3Instance, _a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _nominals_changed: *mut fmi3Boolean, _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _t: *mut fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::UpdateDiscreteStates) } }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::EnterContinuousTimeMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: fmi3Instance, _n: fmi3Boolean, _e: *mut fmi3Boolean, _t: *mut fmi3Boolean) -> fmi3Status { unsafe { f::simple::<E>(c, Call::CompletedIntegratorStep) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, _t: fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetTime) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: fmi3Instance, _x: *const fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::SetContinuousStates) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetContinuousStateDerivatives) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetEventIndicators) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetContinuousStates) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetNominalsOfContinuousStates) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, _n: *mut usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetNumberOfEventIndicators) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, _n: *mut usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetNumberOfContinuousStates) } }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status { unsafe { f::simple::<E>(c, Call::EnterStepMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: fmi3Instance, _vr: VR, _nvr: usize, _o: *const fmi3Int32, _v: *mut fmi3Float64, _n: usize) -> fmi3Status { unsafe { f::simple::<E>(c, Call::GetOutputDerivatives) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, no_prior: fmi3Boolean, event: *mut fmi3Boolean, terminate: *mut fmi3Boolean, early: *mut fmi3Boolean, last: *mut fmi3Float64) -> fmi3Status { unsafe { f::do_step::<E>(c, t, h, no_prior, event, terminate, early, last) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(c: fmi3Instance, _clock: fmi3ValueReference, _t: fmi3Float64) -> fmi3Status { unsafe { f::simple::<E>(c, Call::ActivateModelPartition) } }

            // Every export must have the signature the importer resolves it to: the
            // one function type of `types`, so the two sides cannot drift apart.
            const _: () = {
                let _: fmi3GetVersionTYPE = fmi3GetVersion;
                let _: fmi3SetDebugLoggingTYPE = fmi3SetDebugLogging;
                let _: fmi3InstantiateModelExchangeTYPE = fmi3InstantiateModelExchange;
                let _: fmi3InstantiateCoSimulationTYPE = fmi3InstantiateCoSimulation;
                let _: fmi3InstantiateScheduledExecutionTYPE = fmi3InstantiateScheduledExecution;
                let _: fmi3FreeInstanceTYPE = fmi3FreeInstance;
                let _: fmi3EnterInitializationModeTYPE = fmi3EnterInitializationMode;
                let _: fmi3ExitInitializationModeTYPE = fmi3ExitInitializationMode;
                let _: fmi3EnterEventModeTYPE = fmi3EnterEventMode;
                let _: fmi3TerminateTYPE = fmi3Terminate;
                let _: fmi3ResetTYPE = fmi3Reset;
                let _: fmi3GetFloat32TYPE = fmi3GetFloat32;
                let _: fmi3GetFloat64TYPE = fmi3GetFloat64;
                let _: fmi3GetInt8TYPE = fmi3GetInt8;
                let _: fmi3GetUInt8TYPE = fmi3GetUInt8;
                let _: fmi3GetInt16TYPE = fmi3GetInt16;
                let _: fmi3GetUInt16TYPE = fmi3GetUInt16;
                let _: fmi3GetInt32TYPE = fmi3GetInt32;
                let _: fmi3GetUInt32TYPE = fmi3GetUInt32;
                let _: fmi3GetInt64TYPE = fmi3GetInt64;
                let _: fmi3GetUInt64TYPE = fmi3GetUInt64;
                let _: fmi3GetBooleanTYPE = fmi3GetBoolean;
                let _: fmi3GetStringTYPE = fmi3GetString;
                let _: fmi3GetBinaryTYPE = fmi3GetBinary;
                let _: fmi3GetClockTYPE = fmi3GetClock;
                let _: fmi3SetFloat32TYPE = fmi3SetFloat32;
                let _: fmi3SetFloat64TYPE = fmi3SetFloat64;
                let _: fmi3SetInt8TYPE = fmi3SetInt8;
                let _: fmi3SetUInt8TYPE = fmi3SetUInt8;
                let _: fmi3SetInt16TYPE = fmi3SetInt16;
                let _: fmi3SetUInt16TYPE = fmi3SetUInt16;
                let _: fmi3SetInt32TYPE = fmi3SetInt32;
                let _: fmi3SetUInt32TYPE = fmi3SetUInt32;
                let _: fmi3SetInt64TYPE = fmi3SetInt64;
                let _: fmi3SetUInt64TYPE = fmi3SetUInt64;
                let _: fmi3SetBooleanTYPE = fmi3SetBoolean;
                let _: fmi3SetStringTYPE = fmi3SetString;
                let _: fmi3SetBinaryTYPE = fmi3SetBinary;
                let _: fmi3SetClockTYPE = fmi3SetClock;
                let _: fmi3GetNumberOfVariableDependenciesTYPE = fmi3GetNumberOfVariableDependencies;
                let _: fmi3GetVariableDependenciesTYPE = fmi3GetVariableDependencies;
                let _: fmi3GetFMUStateTYPE = fmi3GetFMUState;
                let _: fmi3SetFMUStateTYPE = fmi3SetFMUState;
                let _: fmi3FreeFMUStateTYPE = fmi3FreeFMUState;
                let _: fmi3SerializedFMUStateSizeTYPE = fmi3SerializedFMUStateSize;
                let _: fmi3SerializeFMUStateTYPE = fmi3SerializeFMUState;
                let _: fmi3DeserializeFMUStateTYPE = fmi3DeserializeFMUState;
                let _: fmi3GetDirectionalDerivativeTYPE = fmi3GetDirectionalDerivative;
                let _: fmi3GetAdjointDerivativeTYPE = fmi3GetAdjointDerivative;
                let _: fmi3EnterConfigurationModeTYPE = fmi3EnterConfigurationMode;
                let _: fmi3ExitConfigurationModeTYPE = fmi3ExitConfigurationMode;
                let _: fmi3GetIntervalDecimalTYPE = fmi3GetIntervalDecimal;
                let _: fmi3GetIntervalFractionTYPE = fmi3GetIntervalFraction;
                let _: fmi3GetShiftDecimalTYPE = fmi3GetShiftDecimal;
                let _: fmi3GetShiftFractionTYPE = fmi3GetShiftFraction;
                let _: fmi3SetIntervalDecimalTYPE = fmi3SetIntervalDecimal;
                let _: fmi3SetIntervalFractionTYPE = fmi3SetIntervalFraction;
                let _: fmi3SetShiftDecimalTYPE = fmi3SetShiftDecimal;
                let _: fmi3SetShiftFractionTYPE = fmi3SetShiftFraction;
                let _: fmi3EvaluateDiscreteStatesTYPE = fmi3EvaluateDiscreteStates;
                let _: fmi3UpdateDiscreteStatesTYPE = fmi3UpdateDiscreteStates;
                let _: fmi3EnterContinuousTimeModeTYPE = fmi3EnterContinuousTimeMode;
                let _: fmi3CompletedIntegratorStepTYPE = fmi3CompletedIntegratorStep;
                let _: fmi3SetTimeTYPE = fmi3SetTime;
                let _: fmi3SetContinuousStatesTYPE = fmi3SetContinuousStates;
                let _: fmi3GetContinuousStateDerivativesTYPE = fmi3GetContinuousStateDerivatives;
                let _: fmi3GetEventIndicatorsTYPE = fmi3GetEventIndicators;
                let _: fmi3GetContinuousStatesTYPE = fmi3GetContinuousStates;
                let _: fmi3GetNominalsOfContinuousStatesTYPE = fmi3GetNominalsOfContinuousStates;
                let _: fmi3GetNumberOfEventIndicatorsTYPE = fmi3GetNumberOfEventIndicators;
                let _: fmi3GetNumberOfContinuousStatesTYPE = fmi3GetNumberOfContinuousStates;
                let _: fmi3EnterStepModeTYPE = fmi3EnterStepMode;
                let _: fmi3GetOutputDerivativesTYPE = fmi3GetOutputDerivatives;
                let _: fmi3DoStepTYPE = fmi3DoStep;
                let _: fmi3ActivateModelPartitionTYPE = fmi3ActivateModelPartition;
            };
        }
    };
}
