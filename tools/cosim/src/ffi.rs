//! The FMI 2.0 C interface as seen from the importer: C types, the callback struct,
//! and the table of every common and Co-Simulation function, resolved once with
//! libloading when an FMU's shared library is opened.

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use libloading::Library;

/// `fmi2Component`: the FMU's opaque instance handle.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's opaque pointer, handed back to callbacks.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`.
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Real`.
pub type Real = f64;
/// `fmi2Integer`.
pub type Integer = c_int;
/// `fmi2Boolean` (`fmi2True` = 1, `fmi2False` = 0).
pub type Boolean = c_int;
/// `fmi2String`.
pub type FmiString = *const c_char;
/// `fmi2Byte`.
pub type Byte = c_char;
/// `fmi2Status` as the C enum's integer.
pub type RawStatus = c_int;
/// `fmi2Type`: 0 = Model Exchange, 1 = Co-Simulation.
pub type FmuType = c_int;
/// `fmi2StatusKind`.
pub type StatusKind = c_int;

/// `fmi2CoSimulation`.
pub const CO_SIMULATION: FmuType = 1;
/// `fmi2True`.
pub const TRUE: Boolean = 1;
/// `fmi2False`.
pub const FALSE: Boolean = 0;

/// `fmi2CallbackLogger`: C-variadic, the message is a printf format.
pub type CallbackLogger = unsafe extern "C" fn(
    env: ComponentEnvironment,
    instance_name: FmiString,
    status: RawStatus,
    category: FmiString,
    message: FmiString,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type CallbackAllocateMemory = unsafe extern "C" fn(count: usize, size: usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type CallbackFreeMemory = unsafe extern "C" fn(object: *mut c_void);
/// `fmi2StepFinished`.
pub type StepFinished = unsafe extern "C" fn(env: ComponentEnvironment, status: RawStatus);

/// `fmi2CallbackFunctions`, field for field.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    /// Message sink.
    pub logger: CallbackLogger,
    /// calloc-like allocator.
    pub allocate_memory: CallbackAllocateMemory,
    /// free-like deallocator.
    pub free_memory: CallbackFreeMemory,
    /// Only for asynchronous doStep, which this master never asks for.
    pub step_finished: Option<StepFinished>,
    /// Handed back to `logger` and `step_finished`.
    pub component_environment: ComponentEnvironment,
}

unsafe extern "C" {
    /// The C logger of `logger.c`: formats the message and forwards it to the `LogSink`
    /// that `env` points to.
    pub fn cosim_logger(
        env: ComponentEnvironment,
        instance_name: FmiString,
        status: RawStatus,
        category: FmiString,
        message: FmiString,
        ...
    );
    /// The C library's calloc, the allocator FMUs expect.
    pub fn calloc(count: usize, size: usize) -> *mut c_void;
    /// The C library's free.
    pub fn free(object: *mut c_void);
}

macro_rules! functions {
    ($( $(#[$doc:meta])* $field:ident = $symbol:literal : fn($($arg:ty),*) $(-> $ret:ty)? ;)+) => {
        /// Every FMI 2.0 common and Co-Simulation function of one shared library.
        ///
        /// The pointers are valid while the [`Library`] they came from is loaded: the
        /// `Binary` that owns both keeps them together.
        #[derive(Clone, Copy, Debug)]
        pub struct Functions {
            $( $(#[$doc])* pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )+
        }

        impl Functions {
            /// Resolve every function, failing with the name of the first one missing.
            ///
            /// # Safety
            /// `library` must be an FMI 2.0 binary: each symbol is trusted to have the
            /// standard's signature.
            unsafe fn resolve(library: &Library, path: &Path) -> Result<Self> {
                Ok(Functions {
                    $( $field: {
                        // SAFETY: the type is the standard's signature for this symbol
                        // (the caller vouches that this is an FMI 2.0 binary); the
                        // pointer is copied out and outlives the Symbol borrow only
                        // because the Library is kept alive next to it in `Binary`.
                        let symbol = unsafe {
                            library.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>($symbol)
                        }
                        .map_err(|e| anyhow!("{} does not export the FMI function {}: {e}", path.display(), $symbol))?;
                        *symbol
                    }, )+
                })
            }
        }
    };
}

functions! {
    /// `fmi2GetTypesPlatform`.
    get_types_platform = "fmi2GetTypesPlatform": fn() -> *const c_char;
    /// `fmi2GetVersion`.
    get_version = "fmi2GetVersion": fn() -> *const c_char;
    /// `fmi2SetDebugLogging`.
    set_debug_logging = "fmi2SetDebugLogging": fn(Component, Boolean, usize, *const FmiString) -> RawStatus;
    /// `fmi2Instantiate`.
    instantiate = "fmi2Instantiate":
        fn(FmiString, FmuType, FmiString, FmiString, *const CallbackFunctions, Boolean, Boolean) -> Component;
    /// `fmi2FreeInstance`.
    free_instance = "fmi2FreeInstance": fn(Component);
    /// `fmi2SetupExperiment`.
    setup_experiment = "fmi2SetupExperiment": fn(Component, Boolean, Real, Real, Boolean, Real) -> RawStatus;
    /// `fmi2EnterInitializationMode`.
    enter_initialization_mode = "fmi2EnterInitializationMode": fn(Component) -> RawStatus;
    /// `fmi2ExitInitializationMode`.
    exit_initialization_mode = "fmi2ExitInitializationMode": fn(Component) -> RawStatus;
    /// `fmi2Terminate`.
    terminate = "fmi2Terminate": fn(Component) -> RawStatus;
    /// `fmi2Reset`.
    reset = "fmi2Reset": fn(Component) -> RawStatus;
    /// `fmi2GetReal`.
    get_real = "fmi2GetReal": fn(Component, *const ValueReference, usize, *mut Real) -> RawStatus;
    /// `fmi2GetInteger`.
    get_integer = "fmi2GetInteger": fn(Component, *const ValueReference, usize, *mut Integer) -> RawStatus;
    /// `fmi2GetBoolean`.
    get_boolean = "fmi2GetBoolean": fn(Component, *const ValueReference, usize, *mut Boolean) -> RawStatus;
    /// `fmi2GetString`.
    get_string = "fmi2GetString": fn(Component, *const ValueReference, usize, *mut FmiString) -> RawStatus;
    /// `fmi2SetReal`.
    set_real = "fmi2SetReal": fn(Component, *const ValueReference, usize, *const Real) -> RawStatus;
    /// `fmi2SetInteger`.
    set_integer = "fmi2SetInteger": fn(Component, *const ValueReference, usize, *const Integer) -> RawStatus;
    /// `fmi2SetBoolean`.
    set_boolean = "fmi2SetBoolean": fn(Component, *const ValueReference, usize, *const Boolean) -> RawStatus;
    /// `fmi2SetString`.
    set_string = "fmi2SetString": fn(Component, *const ValueReference, usize, *const FmiString) -> RawStatus;
    /// `fmi2GetFMUstate`.
    get_fmu_state = "fmi2GetFMUstate": fn(Component, *mut FmuState) -> RawStatus;
    /// `fmi2SetFMUstate`.
    set_fmu_state = "fmi2SetFMUstate": fn(Component, FmuState) -> RawStatus;
    /// `fmi2FreeFMUstate`.
    free_fmu_state = "fmi2FreeFMUstate": fn(Component, *mut FmuState) -> RawStatus;
    /// `fmi2SerializedFMUstateSize`.
    serialized_fmu_state_size = "fmi2SerializedFMUstateSize": fn(Component, FmuState, *mut usize) -> RawStatus;
    /// `fmi2SerializeFMUstate`.
    serialize_fmu_state = "fmi2SerializeFMUstate": fn(Component, FmuState, *mut Byte, usize) -> RawStatus;
    /// `fmi2DeSerializeFMUstate`.
    deserialize_fmu_state = "fmi2DeSerializeFMUstate": fn(Component, *const Byte, usize, *mut FmuState) -> RawStatus;
    /// `fmi2GetDirectionalDerivative`.
    get_directional_derivative = "fmi2GetDirectionalDerivative":
        fn(Component, *const ValueReference, usize, *const ValueReference, usize, *const Real, *mut Real) -> RawStatus;
    /// `fmi2SetRealInputDerivatives`.
    set_real_input_derivatives = "fmi2SetRealInputDerivatives":
        fn(Component, *const ValueReference, usize, *const Integer, *const Real) -> RawStatus;
    /// `fmi2GetRealOutputDerivatives`.
    get_real_output_derivatives = "fmi2GetRealOutputDerivatives":
        fn(Component, *const ValueReference, usize, *const Integer, *mut Real) -> RawStatus;
    /// `fmi2DoStep`.
    do_step = "fmi2DoStep": fn(Component, Real, Real, Boolean) -> RawStatus;
    /// `fmi2CancelStep`.
    cancel_step = "fmi2CancelStep": fn(Component) -> RawStatus;
    /// `fmi2GetStatus`.
    get_status = "fmi2GetStatus": fn(Component, StatusKind, *mut RawStatus) -> RawStatus;
    /// `fmi2GetRealStatus`.
    get_real_status = "fmi2GetRealStatus": fn(Component, StatusKind, *mut Real) -> RawStatus;
    /// `fmi2GetIntegerStatus`.
    get_integer_status = "fmi2GetIntegerStatus": fn(Component, StatusKind, *mut Integer) -> RawStatus;
    /// `fmi2GetBooleanStatus`.
    get_boolean_status = "fmi2GetBooleanStatus": fn(Component, StatusKind, *mut Boolean) -> RawStatus;
    /// `fmi2GetStringStatus`.
    get_string_status = "fmi2GetStringStatus": fn(Component, StatusKind, *mut FmiString) -> RawStatus;
}

/// An opened FMU shared library and its resolved function table.
#[derive(Debug)]
pub struct Binary {
    /// Declared before `library` so that nothing can observe the pointers after the
    /// library is unloaded (fields drop in declaration order; fn pointers drop trivially).
    functions: Functions,
    _library: Library,
}

impl Binary {
    /// Load `path` (dlopen, or LoadLibrary on Windows) and resolve every FMI 2.0 function.
    ///
    /// # Safety
    /// Loading a shared library runs its initializers, and its exports are trusted to
    /// have the FMI 2.0 signatures: `path` must be an FMI 2.0 binary.
    pub unsafe fn open(path: &Path) -> Result<Self> {
        // SAFETY: the caller vouches for the library (see the function's contract).
        let library = unsafe { load(path) }.with_context(|| format!("cannot load {}", path.display()))?;
        // SAFETY: as above, the caller vouches that this is an FMI 2.0 binary.
        let functions = unsafe { Functions::resolve(&library, path) }?;
        Ok(Binary { functions, _library: library })
    }

    /// The function table.
    pub fn functions(&self) -> &Functions {
        &self.functions
    }
}

/// dlopen with RTLD_NOW, which reports unresolved symbols here, with the library's
/// name, instead of at some later call, and RTLD_LOCAL, which keeps two FMUs'
/// identical fmi2* names apart.
///
/// # Safety
/// As for [`Binary::open`].
#[cfg(unix)]
unsafe fn load(path: &Path) -> Result<Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: passed on from the caller.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

/// LoadLibraryEx with the altered search path, so that DLLs the FMU's binary depends
/// on are looked for in its own folder first, as the FMI standard asks. Windows
/// resolves every import at load time and keeps each DLL's exports to itself.
///
/// # Safety
/// As for [`Binary::open`].
#[cfg(windows)]
unsafe fn load(path: &Path) -> Result<Library, libloading::Error> {
    use libloading::os::windows::{LOAD_WITH_ALTERED_SEARCH_PATH, Library};
    // SAFETY: passed on from the caller.
    unsafe { Library::load_with_flags(path, LOAD_WITH_ALTERED_SEARCH_PATH) }.map(Into::into)
}
