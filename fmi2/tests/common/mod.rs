//! A small model and a capturing logger for the export-layer tests.
#![allow(dead_code)]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;

use fmi2::ffi::{self, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component};
use fmi2::units;
use fmi2::{DefaultExperiment, EnumType, Model, ModelInfo, Variable};

/// First-order lag y' = (gain·u + offset − y)/tau; u = 42 panics, u = −1 fails the step.
#[derive(Default)]
pub struct Lag {
    pub gain: f64,
    pub offset: f64,
    pub tau: f64,
    pub u: f64,
    pub y: f64,
    pub order: i32,
    pub enabled: bool,
    pub mode: i32,
}

pub static MODE: EnumType =
    EnumType { name: "Mode", description: "test enumeration", items: &[("off", "nothing"), ("on", "everything")] };

type V = Variable<Lag>;

pub static VARIABLES: [V; 8] = [
    V::parameter("gain", &units::BAR, 2.0, "fixed gain", |m| m.gain, |m, v| m.gain = v),
    V::parameter("offset", &units::BAR, 0.0, "tunable offset", |m| m.offset, |m, v| m.offset = v).tunable(),
    V::parameter("tau", &units::S, 0.1, "time constant", |m| m.tau, |m, v| m.tau = v).range(1e-3, 10.0),
    V::input("u", &units::ONE, 1.0, "input", |m| m.u, |m, v| m.u = v),
    V::output("y", &units::BAR, "output", |m| m.y),
    V::integer_parameter("order", 1, "an integer", |m| m.order, |m, v| m.order = v).integer_range(1, 3),
    V::boolean_parameter("enabled", true, "a flag", |m| m.enabled, |m, v| m.enabled = v),
    V::enum_parameter("mode", &MODE, 2, "an enumeration", |m| m.mode, |m, v| m.mode = v),
];

impl Model for Lag {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Lag",
        model_identifier: "Lag",
        description: "test model",
        version: "1",
        author: "tests",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 },
    };
    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        self.y = self.gain * self.u + self.offset;
        Ok(())
    }
    fn validate(&self) -> Result<(), String> {
        if self.gain < 0.0 { Err(format!("gain must be >= 0, got {}", self.gain)) } else { Ok(()) }
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        if self.u == 42.0 {
            panic!("the answer");
        }
        if self.u == -1.0 {
            return Err("u = -1 is refused".into());
        }
        self.y += h / self.tau * (self.gain * self.u + self.offset / 1e5 * 1e5 - self.y);
        Ok(())
    }
    fn save_state(&self, out: &mut fmi2::state::StateWriter) {
        out.f64(self.y);
    }
    fn restore_state(&mut self, input: &mut fmi2::state::StateReader) -> Result<(), String> {
        self.y = input.f64()?;
        Ok(())
    }
}

/// Messages the logger received, as (status, category, message).
pub static LOG: Mutex<Vec<(i32, String, String)>> = Mutex::new(Vec::new());

extern "C" fn capture(_env: *mut c_void, _name: *const c_char, status: c_int, category: *const c_char, message: *const c_char) {
    // SAFETY: the FMU passes NUL-terminated strings.
    let text = |p| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push((status, text(category), text(message)));
}

/// Callback functions whose logger records into [`LOG`].
pub fn callbacks() -> fmi2CallbackFunctions {
    // Stable Rust cannot define a C-variadic function. The FMU always calls the
    // logger with exactly five arguments, which the x86-64 and AArch64 SysV ABIs
    // pass the same way to a variadic and a non-variadic callee.
    let logger: fmi2CallbackLogger = Some(unsafe {
        std::mem::transmute::<
            extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
            unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...),
        >(capture)
    });
    fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// A fresh instance through the C entry point, with the right GUID.
pub fn instantiate(name: &str, callbacks: &fmi2CallbackFunctions) -> fmi2Component {
    let name = std::ffi::CString::new(name).unwrap();
    let guid = std::ffi::CString::new(fmi2::guid::<Lag>()).unwrap();
    unsafe {
        ffi::instantiate::<Lag>(name.as_ptr(), ffi::FMI2_COSIMULATION, guid.as_ptr(), std::ptr::null(), callbacks, 0, 0)
    }
}

/// Messages logged since the last call, emptied.
pub fn take_log() -> Vec<(i32, String, String)> {
    std::mem::take(&mut *LOG.lock().unwrap())
}

/// FMI status codes as the C functions return them.
pub const OK: i32 = fmi2::Status::Ok as i32;
pub const DISCARD: i32 = fmi2::Status::Discard as i32;
pub const ERROR: i32 = fmi2::Status::Error as i32;
pub const FATAL: i32 = fmi2::Status::Fatal as i32;

/// Value references of [`VARIABLES`].
pub const VR_GAIN: u32 = 0;
pub const VR_OFFSET: u32 = 1;
pub const VR_TAU: u32 = 2;
pub const VR_U: u32 = 3;
pub const VR_Y: u32 = 4;
pub const VR_ORDER: u32 = 5;
pub const VR_ENABLED: u32 = 6;
pub const VR_MODE: u32 = 7;

// The logger records into one global list, so the tests of a file run one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

/// Hold this while a test uses the logger; the log starts empty.
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    let guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    take_log();
    guard
}
