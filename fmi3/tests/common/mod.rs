//! A small model with an array group, and a capturing logger, for the fmi3 tests.
#![allow(dead_code)]

use std::ffi::{CStr, CString, c_char};
use std::sync::Mutex;

use fmi2::{DefaultExperiment, Model, ModelInfo, Variable, units};
use fmi3::ffi::{self, fmi3Instance, fmi3InstanceEnvironment, fmi3Status};
use fmi3::{Array, ArrayGroup, Export};

/// First-order lag y' = (gain·u − y)/tau, plus a lookup table of `points` points
/// (x_k in m, p_k in bar); y starts at the table's last pressure when it has points.
/// u = 42 panics, u = −1 fails the step.
#[derive(Default)]
pub struct Lag {
    pub gain: f64,
    pub tau: f64,
    pub u: f64,
    pub y: f64,
    pub order: i32,
    pub enabled: bool,
    pub points: i32,
    pub xs: [f64; 4],
    pub ps: [f64; 4],
}

type V = Variable<Lag>;

pub static VARIABLES: [V; 15] = [
    V::parameter("gain", &units::ONE, 2.0, "fixed gain", |m| m.gain, |m, v| m.gain = v),
    V::parameter("tau", &units::S, 0.1, "time constant", |m| m.tau, |m, v| m.tau = v).range(1e-3, 10.0),
    V::input("u", &units::ONE, 1.0, "input", |m| m.u, |m, v| m.u = v),
    V::output("y", &units::BAR, "output", |m| m.y),
    V::integer_parameter("order", 1, "an integer", |m| m.order, |m, v| m.order = v).integer_range(1, 3),
    V::boolean_parameter("enabled", true, "a flag", |m| m.enabled, |m, v| m.enabled = v),
    V::integer_parameter("points", 2, "table points", |m| m.points, |m, v| m.points = v).integer_range(0, 4),
    V::parameter("x_1", &units::M, 0.1, "x", |m| m.xs[0], |m, v| m.xs[0] = v).range(0.0, 1.0),
    V::parameter("x_2", &units::M, 0.2, "x", |m| m.xs[1], |m, v| m.xs[1] = v).range(0.0, 1.0),
    V::parameter("x_3", &units::M, 0.3, "x", |m| m.xs[2], |m, v| m.xs[2] = v).range(0.0, 1.0),
    V::parameter("x_4", &units::M, 0.4, "x", |m| m.xs[3], |m, v| m.xs[3] = v).range(0.0, 1.0),
    V::parameter("p_1", &units::BAR, 10.0, "p", |m| m.ps[0], |m, v| m.ps[0] = v),
    V::parameter("p_2", &units::BAR, 20.0, "p", |m| m.ps[1], |m, v| m.ps[1] = v),
    V::parameter("p_3", &units::BAR, 30.0, "p", |m| m.ps[2], |m, v| m.ps[2] = v),
    V::parameter("p_4", &units::BAR, 40.0, "p", |m| m.ps[3], |m, v| m.ps[3] = v),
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
        self.y = if self.points > 0 { self.ps[self.points as usize - 1] } else { self.gain * self.u };
        Ok(())
    }
    fn validate(&self) -> Result<(), String> {
        if self.gain < 0.0 {
            return Err(format!("gain must be >= 0, got {}", self.gain));
        }
        let n = self.points as usize;
        if self.xs[..n].windows(2).any(|w| w[1] <= w[0]) {
            return Err("the table's x must increase".into());
        }
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        if self.u == 42.0 {
            panic!("the answer");
        }
        if self.u == -1.0 {
            return Err("u = -1 is refused".into());
        }
        self.y += h / self.tau * (self.gain * self.u * 1e5 - self.y);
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

/// The FMI 3.0 export of [`Lag`]: x_1..4 and p_1..4 as arrays `x` and `p` of length `points`.
pub struct Lag3;

impl Export for Lag3 {
    type Model = Lag;
    const ARRAYS: &'static [ArrayGroup] = &[ArrayGroup {
        size: "points",
        arrays: &[
            Array { name: "x", description: "table x", first: "x_1" },
            Array { name: "p", description: "table p", first: "p_1" },
        ],
    }];
}

/// Another export of the same model, for foreign-handle tests.
pub struct Other;

impl Export for Other {
    type Model = fmi2_other::Other;
}

pub mod fmi2_other {
    //! A second model, whose handles the first one must refuse.
    use super::*;

    #[derive(Default)]
    pub struct Other {
        pub y: f64,
    }

    pub static VARIABLES: [Variable<Other>; 1] = [Variable::output("y", &units::ONE, "y", |m| m.y)];

    impl Model for Other {
        const INFO: ModelInfo = ModelInfo { model_identifier: "Other", model_name: "Other", ..Lag::INFO };
        fn variables() -> &'static [Variable<Self>] {
            &VARIABLES
        }
        fn initialize(&mut self, _t: f64) -> Result<(), String> {
            Ok(())
        }
        fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), String> {
            Ok(())
        }
        fn save_state(&self, _out: &mut fmi2::state::StateWriter) {}
        fn restore_state(&mut self, _input: &mut fmi2::state::StateReader) -> Result<(), String> {
            Ok(())
        }
    }
}

/// Value references (the table's indices; arrays take their first element's).
pub const VR_GAIN: u32 = 0;
pub const VR_TAU: u32 = 1;
pub const VR_U: u32 = 2;
pub const VR_Y: u32 = 3;
pub const VR_ORDER: u32 = 4;
pub const VR_ENABLED: u32 = 5;
pub const VR_POINTS: u32 = 6;
pub const VR_X: u32 = 7;
pub const VR_P: u32 = 11;
pub const VR_TIME: u32 = 15;

/// FMI status codes as the C functions return them.
pub const OK: fmi3Status = 0;
pub const ERROR: fmi3Status = 3;
pub const FATAL: fmi3Status = 4;

/// What one instance's logger received: (status, category, message).
#[derive(Default)]
pub struct Log(pub Mutex<Vec<(fmi3Status, String, String)>>);

impl Log {
    /// The messages so far, emptied.
    pub fn take(&self) -> Vec<(fmi3Status, String, String)> {
        std::mem::take(&mut *self.0.lock().unwrap())
    }

    /// Whether an error (or worse) containing `text` was logged since the last take;
    /// empties the log.
    pub fn logged_error(&self, text: &str) -> bool {
        let all = self.take();
        let found = all.iter().any(|(s, _, m)| *s >= ERROR && m.contains(text));
        if !found {
            eprintln!("no error containing {text:?} in {all:?}");
        }
        found
    }
}

/// The logger callback: records into the `Log` passed as instance environment.
pub unsafe extern "C" fn capture(env: fmi3InstanceEnvironment, status: fmi3Status, category: *const c_char, message: *const c_char) {
    // SAFETY: the environment is the `Log` the test passed; the FMU passes
    // NUL-terminated strings.
    let log = unsafe { &*(env as *const Log) };
    let text = |p| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    log.0.lock().unwrap().push((status, text(category), text(message)));
}

/// A fresh instance of `E` with the right token, logging into `log`.
pub fn instantiate<E: Export>(log: &Log) -> fmi3Instance {
    instantiate_with::<E>(log, "lag", &fmi3::instantiation_token::<E>(), false)
}

/// An instance with the given name, token and eventModeUsed.
pub fn instantiate_with<E: Export>(log: &Log, name: &str, token: &str, event_mode: bool) -> fmi3Instance {
    let name = CString::new(name).unwrap();
    let token = CString::new(token).unwrap();
    unsafe {
        ffi::instantiate_co_simulation::<E>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            event_mode,
            false,
            std::ptr::null(),
            0,
            log as *const Log as fmi3InstanceEnvironment,
            Some(capture),
            None,
        )
    }
}

/// Enter and leave initialization mode (start 0, stop 1).
pub fn initialize(c: fmi3Instance) {
    unsafe {
        assert_eq!(ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, true, 1.0), OK);
        assert_eq!(ffi::simple::<Lag3>(c, fmi3::Call::ExitInitializationMode), OK);
    }
}

/// fmi3GetFloat64 of one scalar.
pub fn get(c: fmi3Instance, vr: u32) -> (fmi3Status, f64) {
    let mut v = f64::NAN;
    let s = unsafe { ffi::get_float64::<Lag3>(c, &vr, 1, &mut v, 1) };
    (s, v)
}

/// fmi3SetFloat64 of one scalar.
pub fn set(c: fmi3Instance, vr: u32, v: f64) -> fmi3Status {
    unsafe { ffi::set_float64::<Lag3>(c, &vr, 1, &v, 1) }
}

/// fmi3DoStep with every output.
pub fn step(c: fmi3Instance, t: f64, h: f64) -> (fmi3Status, f64) {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    let s = unsafe { ffi::do_step::<Lag3>(c, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
    if s == OK || s == ERROR && !last.is_nan() {
        // Written whenever the instance ran the step, completed or not.
        assert!(!event && !terminate && !early, "a step never needs events, termination or early return");
    }
    (s, last)
}
