//! The FMI 3.0 vocabulary, written once for both sides of the C interface: the FMUs'
//! export layer ([`crate::ffi`]) and the importer (`cosim`).
//!
//! - the C types of `fmi3PlatformTypes.h`, the callback types and enumerations of
//!   `fmi3FunctionTypes.h`, and one function-pointer type per FMI 3.0 function
//!   (`fmi3DoStepTYPE` for `fmi3DoStep`), for all three interface types, since an
//!   FMU must export every symbol even when it implements only Co-Simulation;
//! - [`Status`], the `fmi3Status` enumeration with its C values.
//!
//! Types only: nothing here calls C or is exported to C, so an importer can use this
//! module without taking in the export layer's behaviour.
#![allow(non_camel_case_types, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_void};
use std::fmt;

/// `fmi3Instance`: the FMU's opaque instance handle.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's opaque pointer, handed back to callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: an opaque saved state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`.
pub type fmi3ValueReference = u32;
/// `fmi3Float32`.
pub type fmi3Float32 = f32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Int8`.
pub type fmi3Int8 = i8;
/// `fmi3UInt8`.
pub type fmi3UInt8 = u8;
/// `fmi3Int16`.
pub type fmi3Int16 = i16;
/// `fmi3UInt16`.
pub type fmi3UInt16 = u16;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3UInt32`.
pub type fmi3UInt32 = u32;
/// `fmi3Int64`.
pub type fmi3Int64 = i64;
/// `fmi3UInt64`.
pub type fmi3UInt64 = u64;
/// `fmi3Boolean`: C99 `bool`, which has Rust's `bool` layout. A side that reads
/// booleans written by foreign code reads them as bytes first (any non-zero byte is
/// true), since a byte other than 0 or 1 is not a valid Rust `bool`.
pub type fmi3Boolean = bool;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`: a NUL-terminated string.
pub type fmi3String = *const c_char;
/// `fmi3Byte`: an element of a serialized state or a binary value.
pub type fmi3Byte = u8;
/// `fmi3Binary`: a pointer to bytes whose length travels separately.
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock`: [`fmi3ClockActive`] or [`fmi3ClockInactive`].
pub type fmi3Clock = bool;
/// `fmi3Status` as the C enum's integer; [`Status`] gives it a name.
pub type fmi3Status = c_int;
/// `fmi3DependencyKind` as the C enum's integer.
pub type fmi3DependencyKind = c_int;
/// `fmi3IntervalQualifier` as the C enum's integer.
pub type fmi3IntervalQualifier = c_int;

/// `fmi3True`.
pub const fmi3True: fmi3Boolean = true;
/// `fmi3False`.
pub const fmi3False: fmi3Boolean = false;
/// `fmi3ClockActive`.
pub const fmi3ClockActive: fmi3Clock = true;
/// `fmi3ClockInactive`.
pub const fmi3ClockInactive: fmi3Clock = false;

/// `fmi3Independent` in `fmi3DependencyKind`.
pub const fmi3Independent: fmi3DependencyKind = 0;
/// `fmi3Constant` in `fmi3DependencyKind`.
pub const fmi3Constant: fmi3DependencyKind = 1;
/// `fmi3Fixed` in `fmi3DependencyKind`.
pub const fmi3Fixed: fmi3DependencyKind = 2;
/// `fmi3Tunable` in `fmi3DependencyKind`.
pub const fmi3Tunable: fmi3DependencyKind = 3;
/// `fmi3Discrete` in `fmi3DependencyKind`.
pub const fmi3Discrete: fmi3DependencyKind = 4;
/// `fmi3Dependent` in `fmi3DependencyKind`.
pub const fmi3Dependent: fmi3DependencyKind = 5;

/// `fmi3IntervalNotYetKnown` in `fmi3IntervalQualifier`.
pub const fmi3IntervalNotYetKnown: fmi3IntervalQualifier = 0;
/// `fmi3IntervalUnchanged` in `fmi3IntervalQualifier`.
pub const fmi3IntervalUnchanged: fmi3IntervalQualifier = 1;
/// `fmi3IntervalChanged` in `fmi3IntervalQualifier`.
pub const fmi3IntervalChanged: fmi3IntervalQualifier = 2;

/// `fmi3LogMessageCallback`: unlike FMI 2.0's logger it is not variadic, the message
/// is plain text (no printf format) and the instance name is not passed.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
/// `fmi3IntermediateUpdateCallback`: called by an FMU inside `fmi3DoStep`
/// (this project's FMUs never call it: `providesIntermediateUpdate = false`).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
/// `fmi3ClockUpdateCallback` (Scheduled Execution).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// The signatures of the FMI 3.0 functions, as `fmi3FunctionTypes.h` names them.
/// The importer resolves symbols to these types, and [`crate::export_fmi3!`] checks at
/// compile time that its exports coerce to them.
macro_rules! function_types {
    ($( $ty:ident = fn($($arg:ty),*) $(-> $ret:ty)? ;)+) => {
        $(
            #[doc = concat!("The signature of `", stringify!($ty), "` without its `TYPE` suffix.")]
            pub type $ty = unsafe extern "C" fn($($arg),*) $(-> $ret)?;
        )+
        /// The C name of every FMI 3.0 function, in the header's order: the symbols an
        /// FMU must export, whatever interface types it implements.
        pub const FUNCTION_NAMES: &[&str] = &[$(
            // `fmi3DoStepTYPE` names `fmi3DoStep`.
            const_strip_type(stringify!($ty)),
        )+];
    };
}

/// `"fmi3DoStepTYPE"` without its `TYPE` suffix, at compile time.
const fn const_strip_type(name: &'static str) -> &'static str {
    let bytes = name.as_bytes();
    let (head, _) = bytes.split_at(bytes.len() - 4);
    match std::str::from_utf8(head) {
        Ok(s) => s,
        Err(_) => panic!("function type names are ASCII"),
    }
}

type VRs = *const fmi3ValueReference;

function_types! {
    // Common functions.
    fmi3GetVersionTYPE = fn() -> fmi3String;
    fmi3SetDebugLoggingTYPE = fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
    fmi3InstantiateModelExchangeTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, fmi3LogMessageCallback
    ) -> fmi3Instance;
    fmi3InstantiateCoSimulationTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean,
        VRs, usize, fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3IntermediateUpdateCallback
    ) -> fmi3Instance;
    fmi3InstantiateScheduledExecutionTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, fmi3LogMessageCallback,
        fmi3ClockUpdateCallback, fmi3LockPreemptionCallback, fmi3UnlockPreemptionCallback
    ) -> fmi3Instance;
    fmi3FreeInstanceTYPE = fn(fmi3Instance);
    fmi3EnterInitializationModeTYPE =
        fn(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> fmi3Status;
    fmi3ExitInitializationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3EnterEventModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3TerminateTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3ResetTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3GetFloat32TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Float32, usize) -> fmi3Status;
    fmi3GetFloat64TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetInt8TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Int8, usize) -> fmi3Status;
    fmi3GetUInt8TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3UInt8, usize) -> fmi3Status;
    fmi3GetInt16TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Int16, usize) -> fmi3Status;
    fmi3GetUInt16TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3UInt16, usize) -> fmi3Status;
    fmi3GetInt32TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Int32, usize) -> fmi3Status;
    fmi3GetUInt32TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3UInt32, usize) -> fmi3Status;
    fmi3GetInt64TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Int64, usize) -> fmi3Status;
    fmi3GetUInt64TYPE = fn(fmi3Instance, VRs, usize, *mut fmi3UInt64, usize) -> fmi3Status;
    fmi3GetBooleanTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Boolean, usize) -> fmi3Status;
    fmi3GetStringTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3String, usize) -> fmi3Status;
    fmi3GetBinaryTYPE = fn(fmi3Instance, VRs, usize, *mut usize, *mut fmi3Binary, usize) -> fmi3Status;
    fmi3GetClockTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Clock) -> fmi3Status;
    fmi3SetFloat32TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Float32, usize) -> fmi3Status;
    fmi3SetFloat64TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Float64, usize) -> fmi3Status;
    fmi3SetInt8TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Int8, usize) -> fmi3Status;
    fmi3SetUInt8TYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt8, usize) -> fmi3Status;
    fmi3SetInt16TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Int16, usize) -> fmi3Status;
    fmi3SetUInt16TYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt16, usize) -> fmi3Status;
    fmi3SetInt32TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Int32, usize) -> fmi3Status;
    fmi3SetUInt32TYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt32, usize) -> fmi3Status;
    fmi3SetInt64TYPE = fn(fmi3Instance, VRs, usize, *const fmi3Int64, usize) -> fmi3Status;
    fmi3SetUInt64TYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt64, usize) -> fmi3Status;
    fmi3SetBooleanTYPE = fn(fmi3Instance, VRs, usize, *const fmi3Boolean, usize) -> fmi3Status;
    fmi3SetStringTYPE = fn(fmi3Instance, VRs, usize, *const fmi3String, usize) -> fmi3Status;
    fmi3SetBinaryTYPE = fn(fmi3Instance, VRs, usize, *const usize, *const fmi3Binary, usize) -> fmi3Status;
    fmi3SetClockTYPE = fn(fmi3Instance, VRs, usize, *const fmi3Clock) -> fmi3Status;
    fmi3GetNumberOfVariableDependenciesTYPE = fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
    fmi3GetVariableDependenciesTYPE = fn(
        fmi3Instance, fmi3ValueReference, *mut usize, *mut fmi3ValueReference, *mut usize, *mut fmi3DependencyKind, usize
    ) -> fmi3Status;
    fmi3GetFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SetFMUStateTYPE = fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    fmi3FreeFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SerializedFMUStateSizeTYPE = fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
    fmi3SerializeFMUStateTYPE = fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
    fmi3DeserializeFMUStateTYPE = fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
    fmi3GetDirectionalDerivativeTYPE = fn(
        fmi3Instance, VRs, usize, VRs, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize
    ) -> fmi3Status;
    fmi3GetAdjointDerivativeTYPE = fn(
        fmi3Instance, VRs, usize, VRs, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize
    ) -> fmi3Status;
    fmi3EnterConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3ExitConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3GetIntervalDecimalTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Float64, *mut fmi3IntervalQualifier) -> fmi3Status;
    fmi3GetIntervalFractionTYPE =
        fn(fmi3Instance, VRs, usize, *mut fmi3UInt64, *mut fmi3UInt64, *mut fmi3IntervalQualifier) -> fmi3Status;
    fmi3GetShiftDecimalTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3Float64) -> fmi3Status;
    fmi3GetShiftFractionTYPE = fn(fmi3Instance, VRs, usize, *mut fmi3UInt64, *mut fmi3UInt64) -> fmi3Status;
    fmi3SetIntervalDecimalTYPE = fn(fmi3Instance, VRs, usize, *const fmi3Float64) -> fmi3Status;
    fmi3SetIntervalFractionTYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    fmi3SetShiftDecimalTYPE = fn(fmi3Instance, VRs, usize, *const fmi3Float64) -> fmi3Status;
    fmi3SetShiftFractionTYPE = fn(fmi3Instance, VRs, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    fmi3EvaluateDiscreteStatesTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3UpdateDiscreteStatesTYPE = fn(
        fmi3Instance, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Float64
    ) -> fmi3Status;
    // Model Exchange.
    fmi3EnterContinuousTimeModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3CompletedIntegratorStepTYPE = fn(fmi3Instance, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status;
    fmi3SetTimeTYPE = fn(fmi3Instance, fmi3Float64) -> fmi3Status;
    fmi3SetContinuousStatesTYPE = fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
    fmi3GetContinuousStateDerivativesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetEventIndicatorsTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetContinuousStatesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetNominalsOfContinuousStatesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetNumberOfEventIndicatorsTYPE = fn(fmi3Instance, *mut usize) -> fmi3Status;
    fmi3GetNumberOfContinuousStatesTYPE = fn(fmi3Instance, *mut usize) -> fmi3Status;
    // Co-Simulation.
    fmi3EnterStepModeTYPE = fn(fmi3Instance) -> fmi3Status;
    fmi3GetOutputDerivativesTYPE = fn(fmi3Instance, VRs, usize, *const fmi3Int32, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3DoStepTYPE = fn(
        fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Float64
    ) -> fmi3Status;
    // Scheduled Execution.
    fmi3ActivateModelPartitionTYPE = fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;
}

/// `fmi3Status`, with the numeric values of the C header. FMI 3.0 has no `Pending`:
/// steps are synchronous.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// fmi3OK.
    Ok = 0,
    /// fmi3Warning: the call succeeded, but something deserves attention.
    Warning = 1,
    /// fmi3Discard: the call's result is not usable (a step was not completed).
    Discard = 2,
    /// fmi3Error: the call failed; the instance only accepts reset or free.
    Error = 3,
    /// fmi3Fatal: every instance of the FMU is corrupted.
    Fatal = 4,
}

impl Status {
    /// From the C enum's integer; an out-of-range value counts as an error, since a
    /// status the standard does not define cannot be a success.
    pub fn from_raw(raw: fmi3Status) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            4 => Status::Fatal,
            _ => Status::Error,
        }
    }

    /// The C enum's integer.
    pub fn raw(self) -> fmi3Status {
        self as fmi3Status
    }

    /// The C name, `fmi3OK` … `fmi3Fatal`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi3OK",
            Status::Warning => "fmi3Warning",
            Status::Discard => "fmi3Discard",
            Status::Error => "fmi3Error",
            Status::Fatal => "fmi3Fatal",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_map_like_the_c_enum_both_ways() {
        let all = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal];
        assert_eq!((0..5).map(Status::from_raw).collect::<Vec<_>>(), all);
        for (raw, status) in all.into_iter().enumerate() {
            assert_eq!(status.raw(), raw as fmi3Status);
        }
        // 5 is fmi2Pending, which FMI 3.0 does not have.
        assert_eq!(Status::from_raw(5), Status::Error);
        assert_eq!(Status::from_raw(-1), Status::Error);
        assert_eq!(Status::Discard.to_string(), "fmi3Discard");
    }

    #[test]
    fn every_function_of_the_header_is_named_once() {
        // fmi3FunctionTypes.h declares 75 function types.
        assert_eq!(FUNCTION_NAMES.len(), 75);
        let unique: std::collections::HashSet<_> = FUNCTION_NAMES.iter().collect();
        assert_eq!(unique.len(), FUNCTION_NAMES.len());
        assert!(FUNCTION_NAMES.contains(&"fmi3DoStep"));
        assert!(FUNCTION_NAMES.contains(&"fmi3InstantiateCoSimulation"));
        assert!(FUNCTION_NAMES.iter().all(|n| n.starts_with("fmi3") && !n.ends_with("TYPE")));
    }

    #[test]
    fn c_bool_is_one_byte() {
        assert_eq!(std::mem::size_of::<fmi3Boolean>(), 1);
        assert_eq!(std::mem::size_of::<fmi3ValueReference>(), 4);
    }
}
