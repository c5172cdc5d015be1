//! The FMI 2.0 Co-Simulation export layer shared by the die cushion FMUs.
//!
//! A model implements [`Model`]: a variable table, an initialization and a step.
//! Everything else an importer expects — the C ABI, pointer checks, the call-sequence
//! state machine, logging, the modelDescription.xml — lives here, written once.
//! [`export_fmi2!`] emits every FMI 2.0 common and Co-Simulation function for a model.
//!
//! `ffi.rs` is the only file with `unsafe` code and `extern "C"` functions; the
//! FMI 2.0 types it uses are in [`types`], which importers (cosim) use too.

pub mod ffi;
pub mod instance;
pub mod logger;
pub mod model_description;
pub mod resources;
pub mod state;
pub mod status;
pub mod types;
pub mod units;
pub mod variable;

pub use instance::{Call, Instance, State};
pub use status::{Error, Result, Status};
pub use variable::{Access, BaseType, Causality, EnumType, Initial, Variability, Variable};

/// Static facts about a model, written into the modelDescription.
#[derive(Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Name of the shared library in `binaries/<platform>/` and prefix of nothing:
    /// the functions are exported under their standard names.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    pub default_experiment: DefaultExperiment,
}

/// The `<DefaultExperiment>` element.
#[derive(Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// What the layer tells a model when it is created.
#[derive(Debug, Default)]
pub struct Context {
    /// The decoded resource directory, when the importer gave one.
    pub resource_dir: Option<std::path::PathBuf>,
}

/// A model the layer can export as an FMI 2.0 Co-Simulation FMU.
///
/// `Default` builds the model before the table's start values are applied; the
/// layer then sets every start value through the table, so the table is the one
/// place where start values live.
pub trait Model: Default + Send + 'static {
    /// Names, version and default experiment.
    const INFO: ModelInfo;

    /// The variable table. The value reference of a variable is its index.
    fn variables() -> &'static [Variable<Self>];

    /// Extra HTML for `documentation/index.html`: the model's equations.
    fn documentation() -> &'static str {
        ""
    }

    /// Recompute the initial state from the current parameters and inputs.
    /// Called on entering initialization mode, after each set while in it, and on
    /// leaving it, so outputs read during initialization are consistent.
    fn initialize(&mut self, start_time: f64) -> std::result::Result<(), String>;

    /// Check the whole parameter set; called at `fmi2ExitInitializationMode`.
    fn validate(&self) -> std::result::Result<(), String> {
        Ok(())
    }

    /// Advance from `time` by `step` seconds. An `Err` fails the step (fmi2Error).
    fn do_step(&mut self, time: f64, step: f64) -> std::result::Result<(), String>;

    /// A condition the last step found that the user should know of but that does not
    /// fail the step (an operating point no control can hold, say). The layer takes it
    /// after every successful step and logs it with status fmi2Warning under
    /// `logStatusWarning`, whether debug logging is on or not; the step still returns
    /// fmi2OK, since the results are valid and some importers stop on fmi2Warning.
    fn take_warning(&mut self) -> Option<String> {
        None
    }

    /// Write everything that affects the future and is not a settable variable of the
    /// table (those the layer saves itself): states, integrators, caches of outputs.
    fn save_state(&self, out: &mut state::StateWriter);

    /// Read back what [`Model::save_state`] wrote; the table's settable variables are
    /// already restored when this runs.
    fn restore_state(&mut self, input: &mut state::StateReader) -> std::result::Result<(), String>;
}

/// A stable identifier of the model's interface: it changes whenever a variable's
/// name, type, causality, variability or order changes, so a stale modelDescription
/// is refused at instantiation.
pub fn guid<M: Model>() -> String {
    // FNV-1a, twice with different offsets, gives 128 bits without a dependency.
    let mut text = format!("{}|{}|", M::INFO.model_identifier, M::INFO.version);
    for v in M::variables() {
        text.push_str(&format!(
            "{}:{:?}:{}:{}:{};",
            v.name,
            v.base_type(),
            v.causality.as_str(),
            v.variability.as_str(),
            v.unit().name
        ));
    }
    let fnv = |offset: u64| {
        text.bytes().fold(offset, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
