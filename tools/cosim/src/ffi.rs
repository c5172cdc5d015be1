//! The FMI C interfaces as seen from the importer: for FMI 2.0 the table of every
//! common and Co-Simulation function, for FMI 3.0 the table of the functions this
//! master calls, each resolved once with libloading when an FMU's shared library is
//! opened, and the C callbacks (`logger.c`, the C library's allocator) handed to FMI
//! 2.0 FMUs. The C types and signatures are `fmi2::types` (re-exported here) and
//! `fmi3::types`: the same descriptions of the standards the FMUs export with.

use std::ffi::c_void;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use libloading::Library;

// The standard's C types and function signatures are the fmi2 crate's, the same the
// FMUs export with; re-exported so that users of this table need no second import.
pub use fmi2::types::*;

unsafe extern "C" {
    /// The C logger of `logger.c`: formats the message and forwards it to the `LogSink`
    /// that `env` points to.
    pub fn cosim_logger(
        env: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    /// The C library's calloc, the allocator FMUs expect.
    pub fn calloc(count: usize, size: usize) -> *mut c_void;
    /// The C library's free.
    pub fn free(object: *mut c_void);
}

use fmi3::types as v3;

macro_rules! functions {
    ($(#[$table_doc:meta])* $table:ident { $( $(#[$doc:meta])* $field:ident = $symbol:literal : $ty:ty ;)+ }) => {
        $(#[$table_doc])*
        ///
        /// The pointers are valid while the [`Library`] they came from is loaded: the
        /// `Binary` that owns both keeps them together.
        #[derive(Clone, Copy, Debug)]
        pub struct $table {
            $( $(#[$doc])* pub $field: $ty, )+
        }

        impl $table {
            /// Resolve every function, failing with the name of the first one missing.
            ///
            /// # Safety
            /// `library` must be a binary of the FMI version of this table: each
            /// symbol is trusted to have the standard's signature.
            unsafe fn resolve(library: &Library, path: &Path) -> Result<Self> {
                Ok($table {
                    $( $field: {
                        // SAFETY: the type is the standard's signature for this symbol
                        // (the caller vouches for the binary's FMI version); the
                        // pointer is copied out and outlives the Symbol borrow only
                        // because the Library is kept alive next to it in `Binary`.
                        let symbol = unsafe {
                            library.get::<$ty>($symbol)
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
    /// Every FMI 2.0 common and Co-Simulation function of one shared library.
    Functions {
    /// `fmi2GetTypesPlatform`.
    get_types_platform = "fmi2GetTypesPlatform": fmi2GetTypesPlatformTYPE;
    /// `fmi2GetVersion`.
    get_version = "fmi2GetVersion": fmi2GetVersionTYPE;
    /// `fmi2SetDebugLogging`.
    set_debug_logging = "fmi2SetDebugLogging": fmi2SetDebugLoggingTYPE;
    /// `fmi2Instantiate`.
    instantiate = "fmi2Instantiate": fmi2InstantiateTYPE;
    /// `fmi2FreeInstance`.
    free_instance = "fmi2FreeInstance": fmi2FreeInstanceTYPE;
    /// `fmi2SetupExperiment`.
    setup_experiment = "fmi2SetupExperiment": fmi2SetupExperimentTYPE;
    /// `fmi2EnterInitializationMode`.
    enter_initialization_mode = "fmi2EnterInitializationMode": fmi2EnterInitializationModeTYPE;
    /// `fmi2ExitInitializationMode`.
    exit_initialization_mode = "fmi2ExitInitializationMode": fmi2ExitInitializationModeTYPE;
    /// `fmi2Terminate`.
    terminate = "fmi2Terminate": fmi2TerminateTYPE;
    /// `fmi2Reset`.
    reset = "fmi2Reset": fmi2ResetTYPE;
    /// `fmi2GetReal`.
    get_real = "fmi2GetReal": fmi2GetRealTYPE;
    /// `fmi2GetInteger`.
    get_integer = "fmi2GetInteger": fmi2GetIntegerTYPE;
    /// `fmi2GetBoolean`.
    get_boolean = "fmi2GetBoolean": fmi2GetBooleanTYPE;
    /// `fmi2GetString`.
    get_string = "fmi2GetString": fmi2GetStringTYPE;
    /// `fmi2SetReal`.
    set_real = "fmi2SetReal": fmi2SetRealTYPE;
    /// `fmi2SetInteger`.
    set_integer = "fmi2SetInteger": fmi2SetIntegerTYPE;
    /// `fmi2SetBoolean`.
    set_boolean = "fmi2SetBoolean": fmi2SetBooleanTYPE;
    /// `fmi2SetString`.
    set_string = "fmi2SetString": fmi2SetStringTYPE;
    /// `fmi2GetFMUstate`.
    get_fmu_state = "fmi2GetFMUstate": fmi2GetFMUstateTYPE;
    /// `fmi2SetFMUstate`.
    set_fmu_state = "fmi2SetFMUstate": fmi2SetFMUstateTYPE;
    /// `fmi2FreeFMUstate`.
    free_fmu_state = "fmi2FreeFMUstate": fmi2FreeFMUstateTYPE;
    /// `fmi2SerializedFMUstateSize`.
    serialized_fmu_state_size = "fmi2SerializedFMUstateSize": fmi2SerializedFMUstateSizeTYPE;
    /// `fmi2SerializeFMUstate`.
    serialize_fmu_state = "fmi2SerializeFMUstate": fmi2SerializeFMUstateTYPE;
    /// `fmi2DeSerializeFMUstate`.
    deserialize_fmu_state = "fmi2DeSerializeFMUstate": fmi2DeSerializeFMUstateTYPE;
    /// `fmi2GetDirectionalDerivative`.
    get_directional_derivative = "fmi2GetDirectionalDerivative": fmi2GetDirectionalDerivativeTYPE;
    /// `fmi2SetRealInputDerivatives`.
    set_real_input_derivatives = "fmi2SetRealInputDerivatives": fmi2SetRealInputDerivativesTYPE;
    /// `fmi2GetRealOutputDerivatives`.
    get_real_output_derivatives = "fmi2GetRealOutputDerivatives": fmi2GetRealOutputDerivativesTYPE;
    /// `fmi2DoStep`.
    do_step = "fmi2DoStep": fmi2DoStepTYPE;
    /// `fmi2CancelStep`.
    cancel_step = "fmi2CancelStep": fmi2CancelStepTYPE;
    /// `fmi2GetStatus`.
    get_status = "fmi2GetStatus": fmi2GetStatusTYPE;
    /// `fmi2GetRealStatus`.
    get_real_status = "fmi2GetRealStatus": fmi2GetRealStatusTYPE;
    /// `fmi2GetIntegerStatus`.
    get_integer_status = "fmi2GetIntegerStatus": fmi2GetIntegerStatusTYPE;
    /// `fmi2GetBooleanStatus`.
    get_boolean_status = "fmi2GetBooleanStatus": fmi2GetBooleanStatusTYPE;
    /// `fmi2GetStringStatus`.
    get_string_status = "fmi2GetStringStatus": fmi2GetStringStatusTYPE;
    }
}

functions! {
    /// The FMI 3.0 functions this master calls on a Co-Simulation FMU.
    Functions3 {
    /// `fmi3GetVersion`.
    get_version = "fmi3GetVersion": v3::fmi3GetVersionTYPE;
    /// `fmi3SetDebugLogging`.
    set_debug_logging = "fmi3SetDebugLogging": v3::fmi3SetDebugLoggingTYPE;
    /// `fmi3InstantiateCoSimulation`.
    instantiate_co_simulation = "fmi3InstantiateCoSimulation": v3::fmi3InstantiateCoSimulationTYPE;
    /// `fmi3FreeInstance`.
    free_instance = "fmi3FreeInstance": v3::fmi3FreeInstanceTYPE;
    /// `fmi3EnterInitializationMode`.
    enter_initialization_mode = "fmi3EnterInitializationMode": v3::fmi3EnterInitializationModeTYPE;
    /// `fmi3ExitInitializationMode`.
    exit_initialization_mode = "fmi3ExitInitializationMode": v3::fmi3ExitInitializationModeTYPE;
    /// `fmi3Terminate`.
    terminate = "fmi3Terminate": v3::fmi3TerminateTYPE;
    /// `fmi3Reset`.
    reset = "fmi3Reset": v3::fmi3ResetTYPE;
    /// `fmi3GetFloat64`.
    get_float64 = "fmi3GetFloat64": v3::fmi3GetFloat64TYPE;
    /// `fmi3SetFloat64`.
    set_float64 = "fmi3SetFloat64": v3::fmi3SetFloat64TYPE;
    /// `fmi3GetInt32`.
    get_int32 = "fmi3GetInt32": v3::fmi3GetInt32TYPE;
    /// `fmi3SetInt32`.
    set_int32 = "fmi3SetInt32": v3::fmi3SetInt32TYPE;
    /// `fmi3GetInt64` (enumerations).
    get_int64 = "fmi3GetInt64": v3::fmi3GetInt64TYPE;
    /// `fmi3SetInt64` (enumerations).
    set_int64 = "fmi3SetInt64": v3::fmi3SetInt64TYPE;
    /// `fmi3GetBoolean`.
    get_boolean = "fmi3GetBoolean": v3::fmi3GetBooleanTYPE;
    /// `fmi3SetBoolean`.
    set_boolean = "fmi3SetBoolean": v3::fmi3SetBooleanTYPE;
    /// `fmi3GetString`.
    get_string = "fmi3GetString": v3::fmi3GetStringTYPE;
    /// `fmi3SetString`.
    set_string = "fmi3SetString": v3::fmi3SetStringTYPE;
    /// `fmi3DoStep`.
    do_step = "fmi3DoStep": v3::fmi3DoStepTYPE;
    }
}

/// The function table of one binary, by FMI version.
#[derive(Clone, Copy, Debug)]
pub enum Api {
    /// An FMI 2.0 binary.
    Fmi2(Functions),
    /// An FMI 3.0 binary.
    Fmi3(Functions3),
}

/// The FMI version of a binary to open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

/// An opened FMU shared library and its resolved function table.
#[derive(Debug)]
pub struct Binary {
    /// Declared before `library` so that nothing can observe the pointers after the
    /// library is unloaded (fields drop in declaration order; fn pointers drop trivially).
    api: Api,
    _library: Library,
}

impl Binary {
    /// Load `path` (dlopen, or LoadLibrary on Windows) and resolve the functions of
    /// FMI `version`.
    ///
    /// # Safety
    /// Loading a shared library runs its initializers, and its exports are trusted to
    /// have the signatures of FMI `version`: `path` must be a binary of that version.
    pub unsafe fn open(path: &Path, version: Version) -> Result<Self> {
        // SAFETY: the caller vouches for the library (see the function's contract).
        let library = unsafe { load(path) }.with_context(|| format!("cannot load {}", path.display()))?;
        // SAFETY: as above, the caller vouches for the binary's FMI version.
        let api = unsafe {
            match version {
                Version::Fmi2 => Api::Fmi2(Functions::resolve(&library, path)?),
                Version::Fmi3 => Api::Fmi3(Functions3::resolve(&library, path)?),
            }
        };
        Ok(Binary { api, _library: library })
    }

    /// The function table.
    pub fn api(&self) -> &Api {
        &self.api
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
