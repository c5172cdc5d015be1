//! The C side: pointer checks, the panic boundary, and the generic
//! bodies of every exported function. The only file of the workspace with `unsafe`.
//!
//! Each exported function is one short call into [`guard`], which turns the handle
//! into an [`Instance`], catches panics (a panic becomes fmi2Fatal and a log line,
//! never an abort of the importing process) and logs every error it returns.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::{Call, Instance, LogSink};
use crate::status::{Error, Result};
// The C types are re-exported: `fmi2::ffi::fmi2Component` and the like stay valid.
pub use crate::types::*;
use crate::{Context, Model, guid, resources};

/// The heap object behind an `fmi2Component`. The tag lets a handle of another
/// model (or garbage that happens to be readable) be refused instead of used.
#[repr(C)]
struct Handle<M: Model> {
    tag: u64,
    instance: Instance<M>,
}

fn tag_of<M: Model>() -> u64 {
    M::INFO.model_identifier.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// The importer's logger with its environment and our copy of the instance name.
struct Logger {
    callback: unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
}

// The environment pointer belongs to the importer, which calls us from the thread
// that owns the instance; we only hand it back to its own callback.
unsafe impl Send for Logger {}

impl Logger {
    fn emit(&self, status: Status, category: &str, message: &str) {
        let text = CString::new(crate::logger::escape_percent(message).replace('\0', " ")).unwrap_or_default();
        let category = CString::new(category).unwrap_or_default();
        // SAFETY: the callback is the importer's logger; every pointer is a valid
        // NUL-terminated string that outlives the call.
        unsafe {
            (self.callback)(self.environment, self.instance_name.as_ptr(), status as c_int, category.as_ptr(), text.as_ptr())
        };
    }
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
/// `c` is NULL or a pointer returned by [`instantiate`] for some model and not freed.
unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: the tag is the first field of a repr(C) Handle, for every model.
    let tag = unsafe { *(c as *const u64) };
    if tag != tag_of::<M>() {
        return None;
    }
    // SAFETY: the tag says this is our Handle<M>.
    Some(unsafe { &mut (*(c as *mut Handle<M>)).instance })
}

/// Run one exported function's body on the instance behind `c`.
///
/// # Safety
/// `c` as for [`instance`].
pub unsafe fn guard<M: Model>(c: fmi2Component, call: Call, body: impl FnOnce(&mut Instance<M>) -> Result<()>) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        // Without an instance there is no logger to report to.
        eprintln!("{}: invalid fmi2Component (NULL or not a {} instance)", call.c_name(), M::INFO.model_identifier);
        return Status::Error as fmi2Status;
    };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(())) => Status::Ok as fmi2Status,
        Ok(Err(e)) => {
            inst.log_error(call, &e);
            e.status as fmi2Status
        }
        Err(payload) => {
            inst.set_fatal();
            let message = format!("internal error (panic): {}", panic_message(payload.as_ref()));
            inst.log_error(call, &Error::fatal(message));
            Status::Fatal as fmi2Status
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
        Err(Error::error(format!("{what} is NULL but {n} elements were requested")))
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
        Err(Error::error(format!("{what} is NULL but {n} elements were requested")))
    } else {
        // SAFETY: guaranteed by the caller.
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// A NUL-terminated string argument, refusing NULL and invalid UTF-8.
///
/// # Safety
/// If non-NULL, `s` is a NUL-terminated string.
unsafe fn string<'a>(s: fmi2String, what: &str) -> Result<&'a str> {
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

pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: returns NULL, after logging why, when the arguments are refused.
///
/// # Safety
/// Pointer arguments are NULL or valid as the FMI standard defines them.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: a non-NULL callback struct is valid for the duration of the call.
    let Some(functions) = (unsafe { functions.as_ref() }) else {
        eprintln!("fmi2Instantiate: the callback functions are NULL");
        return std::ptr::null_mut();
    };
    // SAFETY: instance_name is NULL or NUL-terminated.
    let name = unsafe { string(instance_name, "instanceName") }.ok().filter(|n| !n.is_empty());
    let logger = functions.logger.map(|callback| Logger {
        callback,
        environment: functions.componentEnvironment,
        instance_name: CString::new(name.unwrap_or("?")).unwrap_or_default(),
    });
    let checked = (|| -> std::result::Result<(&str, Context), String> {
        let name = name.ok_or("instanceName is NULL or empty")?;
        if fmu_type != FMI2_COSIMULATION {
            return Err(format!("fmuType {fmu_type} is not supported: this FMU implements Co-Simulation only"));
        }
        // SAFETY: fmu_guid is NULL or NUL-terminated.
        let given = unsafe { string(fmu_guid, "fmuGUID") }.map_err(|e| e.message)?;
        let expected = guid::<M>();
        if given != expected {
            return Err(format!("GUID mismatch: the importer passed {given}, this binary is {expected}"));
        }
        // A NULL or unusable location is fine for models that need no resources.
        // SAFETY: resource_location is NULL or NUL-terminated.
        let resource_dir = unsafe { string(resource_location, "fmuResourceLocation") }.ok().and_then(resources::resource_dir);
        Ok((name, Context { resource_dir }))
    })();
    let (name, context) = match checked {
        Ok(ok) => ok,
        Err(message) => {
            match &logger {
                Some(l) => l.emit(Status::Error, "logStatusError", &format!("fmi2Instantiate: {message}")),
                None => eprintln!("fmi2Instantiate: {message}"),
            }
            return std::ptr::null_mut();
        }
    };
    let created = catch_unwind(AssertUnwindSafe(move || Instance::<M>::new(name, logging_on != 0, sink(logger), context)));
    match created {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Handle { tag: tag_of::<M>(), instance })) as fmi2Component,
        Ok(Err(e)) => {
            eprintln!("fmi2Instantiate: {}", e.message);
            std::ptr::null_mut()
        }
        Err(payload) => {
            eprintln!("fmi2Instantiate: internal error (panic): {}", panic_message(payload.as_ref()));
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` is NULL or a live handle of this model; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: forwarded from the caller.
    let status = unsafe { guard::<M>(c, Call::FreeInstance, |inst| inst.check(Call::FreeInstance)) };
    if status == Status::Ok as fmi2Status {
        // SAFETY: guard accepted the handle, so it is a Box<Handle<M>> from instantiate.
        drop(unsafe { Box::from_raw(c as *mut Handle<M>) });
    }
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` is NULL or holds `n` string pointers.
pub unsafe fn set_debug_logging<M: Model>(c: fmi2Component, on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SetDebugLogging, |inst| {
            let names = slice(categories, n, "categories")?
                .iter()
                .map(|&s| string(s, "a category").map(str::to_owned))
                .collect::<Result<Vec<_>>>()?;
            inst.set_debug_logging(on != 0, &names)
        })
    }
}

/// `fmi2SetupExperiment`. The tolerance is accepted and not used: the FMUs
/// integrate with a fixed step.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe { guard::<M>(c, Call::SetupExperiment, |inst| inst.setup_experiment(start, (stop_defined != 0).then_some(stop))) }
}

/// Functions that take only the instance.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn simple<M: Model>(c: fmi2Component, call: Call) -> fmi2Status {
    unsafe {
        guard::<M>(c, call, |inst| match call {
            Call::EnterInitializationMode => inst.enter_initialization_mode(),
            Call::ExitInitializationMode => inst.exit_initialization_mode(),
            Call::Terminate => inst.terminate(),
            Call::Reset => inst.reset(),
            other => inst.unsupported(other),
        })
    }
}

/// `fmi2GetReal`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn get_real<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Real) -> fmi2Status {
    unsafe { guard::<M>(c, Call::GetReal, |inst| inst.get_real(slice(vr, n, "vr")?, slice_mut(value, n, "value")?)) }
}

/// `fmi2SetReal`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn set_real<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Real) -> fmi2Status {
    unsafe { guard::<M>(c, Call::SetReal, |inst| inst.set_real(slice(vr, n, "vr")?, slice(value, n, "value")?)) }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn get_integer<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Integer) -> fmi2Status {
    unsafe { guard::<M>(c, Call::GetInteger, |inst| inst.get_integer(slice(vr, n, "vr")?, slice_mut(value, n, "value")?)) }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn set_integer<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Integer) -> fmi2Status {
    unsafe { guard::<M>(c, Call::SetInteger, |inst| inst.set_integer(slice(vr, n, "vr")?, slice(value, n, "value")?)) }
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn get_boolean<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::GetBoolean, |inst| {
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(value, n, "value")?;
            let mut flags = vec![false; n];
            inst.get_boolean(vrs, &mut flags)?;
            out.iter_mut().zip(flags).for_each(|(o, f)| *o = fmi2Boolean::from(f));
            Ok(())
        })
    }
}

/// `fmi2SetBoolean`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn set_boolean<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Boolean) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SetBoolean, |inst| {
            let flags: Vec<bool> = slice(value, n, "value")?.iter().map(|&b| b != 0).collect();
            inst.set_boolean(slice(vr, n, "vr")?, &flags)
        })
    }
}

/// `fmi2GetString`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn get_string<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2String) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::GetString, |inst| {
            slice_mut(value, n, "value")?;
            inst.get_string(slice(vr, n, "vr")?)
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// `vr` and `value` are NULL or hold `n` elements.
pub unsafe fn set_string<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2String) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SetString, |inst| {
            slice(value, n, "value")?;
            inst.set_string(slice(vr, n, "vr")?)
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn do_step<M: Model>(c: fmi2Component, current: fmi2Real, step: fmi2Real, _no_prior: fmi2Boolean) -> fmi2Status {
    unsafe { guard::<M>(c, Call::DoStep, |inst| inst.do_step(current, step)) }
}

/// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: never available.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn unavailable_status<M: Model>(c: fmi2Component, call: Call, kind: fmi2StatusKind) -> fmi2Status {
    unsafe { guard::<M>(c, call, |inst| inst.unavailable_status(call, kind)) }
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::GetRealStatus, |inst| {
            let v = out(value, "value")?;
            *v = inst.real_status(kind)?;
            Ok(())
        })
    }
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::GetBooleanStatus, |inst| {
            let v = out(value, "value")?;
            *v = fmi2Boolean::from(inst.boolean_status(kind)?);
            Ok(())
        })
    }
}

/// The heap object behind an `fmi2FMUstate`: a sealed state buffer, tagged so that a
/// pointer that is not one of ours is refused.
#[repr(C)]
struct StateBox {
    tag: u64,
    bytes: Vec<u8>,
}

fn state_tag<M: Model>() -> u64 {
    tag_of::<M>() ^ 0x5354_4154_4553_5445 // "STATESTE": distinct from instance handles
}

/// The buffer behind an `fmi2FMUstate`, refusing NULL and foreign pointers.
///
/// # Safety
/// `s` is NULL or a state returned by this FMU and not freed.
unsafe fn state_box<'a, M: Model>(s: fmi2FMUstate) -> Result<&'a mut StateBox> {
    if s.is_null() {
        return Err(Error::error("the FMU state is NULL"));
    }
    // SAFETY: the tag is the first field of a repr(C) StateBox.
    if unsafe { *(s as *const u64) } != state_tag::<M>() {
        return Err(Error::error("the FMU state was not created by this FMU"));
    }
    // SAFETY: the tag says this is our StateBox.
    Ok(unsafe { &mut *(s as *mut StateBox) })
}

fn new_state_box<M: Model>(bytes: Vec<u8>) -> fmi2FMUstate {
    Box::into_raw(Box::new(StateBox { tag: state_tag::<M>(), bytes })) as fmi2FMUstate
}

/// `fmi2GetFMUstate`: a new state, or the given one overwritten.
///
/// # Safety
/// `state` is NULL or points to NULL or to a state of this FMU.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::GetFMUstate, |inst| {
            let slot = out(state, "FMUstate")?;
            let bytes = inst.save_state()?;
            if slot.is_null() {
                *slot = new_state_box::<M>(bytes);
            } else {
                state_box::<M>(*slot)?.bytes = bytes;
            }
            Ok(())
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` is NULL or a state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SetFMUstate, |inst| {
            let b = state_box::<M>(state)?;
            inst.restore_state(&b.bytes)
        })
    }
}

/// `fmi2FreeFMUstate`: frees and sets the pointer to NULL; a NULL state is fine.
///
/// # Safety
/// `state` is NULL or points to NULL or to a state of this FMU.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::FreeFMUstate, |inst| {
            inst.check(Call::FreeFMUstate)?;
            let slot = out(state, "FMUstate")?;
            if !slot.is_null() {
                state_box::<M>(*slot)?;
                drop(Box::from_raw(*slot as *mut StateBox));
                *slot = std::ptr::null_mut();
            }
            Ok(())
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` is NULL or a state of this FMU; `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SerializedFMUstateSize, |inst| {
            inst.check(Call::SerializedFMUstateSize)?;
            *out(size, "size")? = state_box::<M>(state)?.bytes.len();
            Ok(())
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `state` is NULL or a state of this FMU; `buffer` is NULL or holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate, buffer: *mut fmi2Byte, size: usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::SerializeFMUstate, |inst| {
            inst.check(Call::SerializeFMUstate)?;
            let bytes = &state_box::<M>(state)?.bytes;
            if size < bytes.len() {
                return Err(Error::error(format!("the buffer holds {size} bytes, the state needs {}", bytes.len())));
            }
            let target = slice_mut(buffer as *mut u8, bytes.len(), "serializedState")?;
            target.copy_from_slice(bytes);
            Ok(())
        })
    }
}

/// `fmi2DeSerializeFMUstate`: checks the buffer, then makes a new state of it.
///
/// # Safety
/// `buffer` is NULL or holds `size` bytes; `state` is NULL or writable.
pub unsafe fn deserialize_fmu_state<M: Model>(c: fmi2Component, buffer: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, Call::DeSerializeFMUstate, |inst| {
            let bytes = slice(buffer as *const u8, size, "serializedState")?;
            inst.check_serialized_state(bytes)?;
            let slot = out(state, "FMUstate")?;
            if !slot.is_null() {
                // Reuse the given state, as for fmi2GetFMUstate.
                state_box::<M>(*slot)?.bytes = bytes.to_vec();
            } else {
                *slot = new_state_box::<M>(bytes.to_vec());
            }
            Ok(())
        })
    }
}

/// Emit every FMI 2.0 common and Co-Simulation function for a [`Model`].
/// Invoke once, in the FMU crate's root.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case)]
        mod fmi2_exports {
            use super::*;
            use $crate::ffi as f;
            use $crate::types::*;
            use $crate::Call;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String { f::get_types_platform() }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> fmi2String { f::get_version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status { unsafe { f::set_debug_logging::<M>(c, on, n, cats) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String, cb: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component { unsafe { f::instantiate::<M>(name, ty, guid, res, cb, visible, logging) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) { unsafe { f::free_instance::<M>(c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: fmi2Component, td: fmi2Boolean, tol: fmi2Real, start: fmi2Real, sd: fmi2Boolean, stop: fmi2Real) -> fmi2Status { unsafe { f::setup_experiment::<M>(c, td, tol, start, sd, stop) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { f::simple::<M>(c, Call::EnterInitializationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { f::simple::<M>(c, Call::ExitInitializationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status { unsafe { f::simple::<M>(c, Call::Terminate) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status { unsafe { f::simple::<M>(c, Call::Reset) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status { unsafe { f::get_real::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status { unsafe { f::get_integer::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status { unsafe { f::get_boolean::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status { unsafe { f::get_string::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status { unsafe { f::set_real::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status { unsafe { f::set_integer::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status { unsafe { f::set_boolean::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status { unsafe { f::set_string::<M>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { f::get_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status { unsafe { f::set_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { f::free_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, n: *mut usize) -> fmi2Status { unsafe { f::serialized_fmu_state_size::<M>(c, s, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, n: usize) -> fmi2Status { unsafe { f::serialize_fmu_state::<M>(c, s, b, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, b: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { f::deserialize_fmu_state::<M>(c, b, n, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: fmi2Component, _u: *const fmi2ValueReference, _nu: usize, _z: *const fmi2ValueReference, _nz: usize, _dv: *const fmi2Real, _dz: *mut fmi2Real) -> fmi2Status { unsafe { f::simple::<M>(c, Call::GetDirectionalDerivative) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status { unsafe { f::simple::<M>(c, Call::SetRealInputDerivatives) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status { unsafe { f::simple::<M>(c, Call::GetRealOutputDerivatives) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status { unsafe { f::do_step::<M>(c, t, h, no_prior) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status { unsafe { f::simple::<M>(c, Call::CancelStep) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, k: fmi2StatusKind, _v: *mut fmi2Status) -> fmi2Status { unsafe { f::unavailable_status::<M>(c, Call::GetStatus, k) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status { unsafe { f::get_real_status::<M>(c, k, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, k: fmi2StatusKind, _v: *mut fmi2Integer) -> fmi2Status { unsafe { f::unavailable_status::<M>(c, Call::GetIntegerStatus, k) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status { unsafe { f::get_boolean_status::<M>(c, k, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, k: fmi2StatusKind, _v: *mut fmi2String) -> fmi2Status { unsafe { f::unavailable_status::<M>(c, Call::GetStringStatus, k) } }

            // Every export must have the signature the importer resolves it to: the
            // one function type of `types`, so the two sides cannot drift apart.
            const _: () = {
                let _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
                let _: fmi2GetVersionTYPE = fmi2GetVersion;
                let _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
                let _: fmi2InstantiateTYPE = fmi2Instantiate;
                let _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
                let _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
                let _: fmi2EnterInitializationModeTYPE = fmi2EnterInitializationMode;
                let _: fmi2ExitInitializationModeTYPE = fmi2ExitInitializationMode;
                let _: fmi2TerminateTYPE = fmi2Terminate;
                let _: fmi2ResetTYPE = fmi2Reset;
                let _: fmi2GetRealTYPE = fmi2GetReal;
                let _: fmi2GetIntegerTYPE = fmi2GetInteger;
                let _: fmi2GetBooleanTYPE = fmi2GetBoolean;
                let _: fmi2GetStringTYPE = fmi2GetString;
                let _: fmi2SetRealTYPE = fmi2SetReal;
                let _: fmi2SetIntegerTYPE = fmi2SetInteger;
                let _: fmi2SetBooleanTYPE = fmi2SetBoolean;
                let _: fmi2SetStringTYPE = fmi2SetString;
                let _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
                let _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
                let _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
                let _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
                let _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
                let _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
                let _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
                let _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
                let _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
                let _: fmi2DoStepTYPE = fmi2DoStep;
                let _: fmi2CancelStepTYPE = fmi2CancelStep;
                let _: fmi2GetStatusTYPE = fmi2GetStatus;
                let _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
                let _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
                let _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
                let _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;
            };
        }
    };
}
