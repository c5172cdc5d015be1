//! The FMI 2.0 vocabulary, written once for both sides of the C interface: the FMUs'
//! export layer ([`crate::ffi`]) and the importer (`cosim`).
//!
//! - the C types of `fmi2TypesPlatform.h`, the callback struct of `fmi2FunctionTypes.h`,
//!   and one function-pointer type per FMI 2.0 common and Co-Simulation function;
//! - the enumerations of the standard with their C values or XML spellings:
//!   [`Status`], [`Causality`], [`Variability`], [`Initial`] and [`BaseType`].
//!
//! Types only: nothing here calls C or is exported to C, so an importer can use this
//! module without taking in the export layer's behaviour.
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::fmt;
use std::str::FromStr;

/// `fmi2Component`: the FMU's opaque instance handle.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's opaque pointer, handed back to callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque saved state.
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`.
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type fmi2Real = f64;
/// `fmi2Integer`.
pub type fmi2Integer = c_int;
/// `fmi2Boolean`: [`fmi2True`] or [`fmi2False`].
pub type fmi2Boolean = c_int;
/// `fmi2Char`.
pub type fmi2Char = c_char;
/// `fmi2String`: a NUL-terminated string.
pub type fmi2String = *const c_char;
/// `fmi2Byte`: an element of a serialized state.
pub type fmi2Byte = c_char;
/// `fmi2Status` as the C enum's integer; [`Status`] gives it a name.
pub type fmi2Status = c_int;
/// `fmi2Type`: [`FMI2_MODEL_EXCHANGE`] or [`FMI2_COSIMULATION`].
pub type fmi2Type = c_int;
/// `fmi2StatusKind`, the argument of the `fmi2Get*Status` functions.
pub type fmi2StatusKind = c_int;

/// `fmi2True`.
#[allow(non_upper_case_globals)]
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
#[allow(non_upper_case_globals)]
pub const fmi2False: fmi2Boolean = 0;
/// `fmi2ModelExchange` in `fmi2Type`.
pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
/// `fmi2CoSimulation` in `fmi2Type`.
pub const FMI2_COSIMULATION: fmi2Type = 1;

/// The logger callback: C-variadic, and the message is a printf format.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
>;
/// `fmi2CallbackAllocateMemory`: calloc-like.
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`: free-like.
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished`: only for an asynchronous `fmi2DoStep`.
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

/// `fmi2CallbackFunctions`, field for field. Every callback may be NULL (`None`) as
/// far as the layout goes; the standard requires `logger`, `allocateMemory` and
/// `freeMemory` of an importer.
#[repr(C)]
#[derive(Debug)]
#[allow(non_snake_case)]
pub struct fmi2CallbackFunctions {
    /// The message sink.
    pub logger: fmi2CallbackLogger,
    /// The allocator for FMUs that use the importer's memory management.
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// The deallocator that goes with `allocateMemory`.
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Called when an asynchronous step ends.
    pub stepFinished: fmi2StepFinished,
    /// Handed back to `logger` and `stepFinished`.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// The signatures of the FMI 2.0 functions, as `fmi2FunctionTypes.h` names them
/// (`fmi2DoStepTYPE` for `fmi2DoStep`). The importer resolves symbols to these types,
/// and [`crate::export_fmi2!`] checks at compile time that its exports coerce to them.
macro_rules! function_types {
    ($( $ty:ident = fn($($arg:ty),*) $(-> $ret:ty)? ;)+) => {
        $(
            #[doc = concat!("The signature of `", stringify!($ty), "` without its `TYPE` suffix.")]
            pub type $ty = unsafe extern "C" fn($($arg),*) $(-> $ret)?;
        )+
    };
}

function_types! {
    fmi2GetTypesPlatformTYPE = fn() -> fmi2String;
    fmi2GetVersionTYPE = fn() -> fmi2String;
    fmi2SetDebugLoggingTYPE = fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    fmi2InstantiateTYPE = fn(
        fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean
    ) -> fmi2Component;
    fmi2FreeInstanceTYPE = fn(fmi2Component);
    fmi2SetupExperimentTYPE =
        fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
    fmi2EnterInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    fmi2ExitInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    fmi2TerminateTYPE = fn(fmi2Component) -> fmi2Status;
    fmi2ResetTYPE = fn(fmi2Component) -> fmi2Status;
    fmi2GetRealTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
    fmi2SetRealTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
    fmi2SetIntegerTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
    fmi2SetBooleanTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
    fmi2SetStringTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
    fmi2GetFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SetFMUstateTYPE = fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    fmi2FreeFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SerializedFMUstateSizeTYPE = fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
    fmi2SerializeFMUstateTYPE = fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
    fmi2DeSerializeFMUstateTYPE = fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
    fmi2GetDirectionalDerivativeTYPE = fn(
        fmi2Component, *const fmi2ValueReference, usize, *const fmi2ValueReference, usize, *const fmi2Real, *mut fmi2Real
    ) -> fmi2Status;
    fmi2SetRealInputDerivativesTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
    fmi2GetRealOutputDerivativesTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
    fmi2DoStepTYPE = fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    fmi2CancelStepTYPE = fn(fmi2Component) -> fmi2Status;
    fmi2GetStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
    fmi2GetRealStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;
}

/// `fmi2Status`, with the numeric values of the C header.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// fmi2OK.
    Ok = 0,
    /// fmi2Warning: the call succeeded, but something deserves attention.
    Warning = 1,
    /// fmi2Discard: the step was not completed (Co-Simulation only).
    Discard = 2,
    /// fmi2Error: the call failed; the instance only accepts reset or free.
    Error = 3,
    /// fmi2Fatal: every instance of the FMU is corrupted.
    Fatal = 4,
    /// fmi2Pending: an asynchronous step is running.
    Pending = 5,
}

impl Status {
    /// From the C enum's integer; an out-of-range value counts as an error, since a
    /// status the standard does not define cannot be a success.
    pub fn from_raw(raw: fmi2Status) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => Status::Error,
        }
    }

    /// The C enum's integer.
    pub fn raw(self) -> fmi2Status {
        self as fmi2Status
    }

    /// The C name, `fmi2OK` … `fmi2Pending`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A modelDescription attribute value that names no item of its enumeration.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// The attribute: `causality`, `variability`, `initial` or `base type`.
    pub kind: &'static str,
    /// The text that was read.
    pub text: String,
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown {} \"{}\"", self.kind, self.text)
    }
}

impl std::error::Error for UnknownName {}

/// An enumeration of the standard spelled in modelDescription.xml: the enum, its
/// spelling both ways, and `Display` with that spelling.
macro_rules! spelled_enum {
    ($(#[$doc:meta])* $name:ident ($kind:literal) { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name { $($(#[$vdoc])* $variant),+ }

        impl $name {
            /// Every value, in the standard's order.
            pub const ALL: &[$name] = &[$($name::$variant),+];

            /// The spelling in modelDescription.xml.
            pub fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }

        impl FromStr for $name {
            type Err = UnknownName;
            fn from_str(s: &str) -> Result<Self, UnknownName> {
                match s {
                    $($text => Ok($name::$variant),)+
                    other => Err(UnknownName { kind: $kind, text: other.to_owned() }),
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.pad(self.as_str())
            }
        }
    };
}

spelled_enum!(
    /// `causality` of a variable.
    Causality("causality") {
        /// A parameter set before initialization.
        Parameter = "parameter",
        /// Computed from parameters.
        CalculatedParameter = "calculatedParameter",
        /// An input.
        Input = "input",
        /// An output.
        Output = "output",
        /// An internal variable.
        Local = "local",
        /// The independent variable (time).
        Independent = "independent",
    }
);

spelled_enum!(
    /// `variability` of a variable.
    Variability("variability") {
        /// Never changes.
        Constant = "constant",
        /// Fixed after initialization.
        Fixed = "fixed",
        /// Changes only at events the master triggers.
        Tunable = "tunable",
        /// Changes only at events.
        Discrete = "discrete",
        /// Changes at any time (Real only).
        Continuous = "continuous",
    }
);

spelled_enum!(
    /// `initial` of a variable.
    Initial("initial") {
        /// The start value is used as given.
        Exact = "exact",
        /// The start value is a guess for an iteration.
        Approx = "approx",
        /// The FMU computes the value during initialization.
        Calculated = "calculated",
    }
);

spelled_enum!(
    /// The base type of a variable: the name of its type element in the XML.
    BaseType("base type") {
        /// fmi2Real.
        Real = "Real",
        /// fmi2Integer.
        Integer = "Integer",
        /// fmi2Boolean.
        Boolean = "Boolean",
        /// fmi2String.
        String = "String",
        /// An enumeration, read and written through fmi2GetInteger/fmi2SetInteger.
        Enumeration = "Enumeration",
    }
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_map_like_the_c_enum_both_ways() {
        let all = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal, Status::Pending];
        assert_eq!((0..6).map(Status::from_raw).collect::<Vec<_>>(), all);
        for (raw, status) in all.into_iter().enumerate() {
            assert_eq!(status.raw(), raw as fmi2Status);
        }
        assert_eq!(Status::from_raw(17), Status::Error);
        assert_eq!(Status::from_raw(-1), Status::Error);
        assert_eq!(Status::Discard.to_string(), "fmi2Discard");
        assert_eq!(Status::Ok.to_string(), "fmi2OK");
    }

    #[test]
    fn spellings_read_back_and_unknown_ones_are_named() {
        for c in Causality::ALL {
            assert_eq!(c.as_str().parse::<Causality>(), Ok(*c));
        }
        for v in Variability::ALL {
            assert_eq!(v.to_string().parse::<Variability>(), Ok(*v));
        }
        for i in Initial::ALL {
            assert_eq!(i.as_str().parse::<Initial>(), Ok(*i));
        }
        for t in BaseType::ALL {
            assert_eq!(t.as_str().parse::<BaseType>(), Ok(*t));
        }
        assert_eq!(Causality::CalculatedParameter.as_str(), "calculatedParameter");
        let err = "Output".parse::<Causality>().unwrap_err();
        assert_eq!(err.to_string(), "unknown causality \"Output\"");
        assert_eq!("steady".parse::<Variability>().unwrap_err().text, "steady");
    }

    #[test]
    fn the_callback_struct_has_the_c_layout() {
        // Five pointer-sized fields, no padding: what every C importer passes.
        assert_eq!(std::mem::size_of::<fmi2CallbackFunctions>(), 5 * std::mem::size_of::<*const c_void>());
        assert_eq!(std::mem::offset_of!(fmi2CallbackFunctions, componentEnvironment), 4 * std::mem::size_of::<usize>());
    }
}
