//! FMU state through the C entry points: get/set/free, serialize/deserialize, and the
//! refusal of foreign, truncated and corrupt states.

mod common;

use std::ptr::null_mut;

use common::{ERROR, Lag, OK, VR_GAIN, VR_U, VR_Y, callbacks, instantiate, take_log};
use fmi2::Call;
use fmi2::ffi::{self, fmi2Component, fmi2FMUstate};


static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn initialized() -> fmi2Component {
    let c = instantiate("state", &callbacks());
    unsafe {
        assert_eq!(ffi::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::ExitInitializationMode), OK);
    }
    c
}

fn y(c: fmi2Component) -> f64 {
    let mut v = 0.0;
    assert_eq!(unsafe { ffi::get_real::<Lag>(c, &VR_Y, 1, &mut v) }, OK);
    v
}

/// Steps from `t` with a varying input; the outputs after each step.
fn steps(c: fmi2Component, t0: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let u = 1.0 + (k as f64).sin();
            unsafe {
                assert_eq!(ffi::set_real::<Lag>(c, &VR_U, 1, &u), OK);
                assert_eq!(ffi::do_step::<Lag>(c, t0 + k as f64 * 0.01, 0.01, 0), OK);
            }
            y(c)
        })
        .collect()
}

#[test]
fn save_step_restore_step_is_bit_identical() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let c = initialized();
    steps(c, 0.0, 10);
    let mut s: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(ffi::get_fmu_state::<Lag>(c, &mut s), OK);
        assert!(!s.is_null());
        let first = steps(c, 0.1, 20);
        assert_eq!(ffi::set_fmu_state::<Lag>(c, s), OK);
        let again = steps(c, 0.1, 20);
        assert_eq!(first, again);
        // Overwriting an existing state reuses it.
        let before = s;
        assert_eq!(ffi::get_fmu_state::<Lag>(c, &mut s), OK);
        assert_eq!(s, before);
        assert_eq!(ffi::free_fmu_state::<Lag>(c, &mut s), OK);
        assert!(s.is_null(), "freeing sets the pointer to NULL");
        assert_eq!(ffi::free_fmu_state::<Lag>(c, &mut s), OK, "freeing NULL is fine");
        ffi::free_instance::<Lag>(c);
    }
}

#[test]
fn serialize_then_deserialize_into_a_fresh_instance_continues_identically() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let a = initialized();
    steps(a, 0.0, 10);
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag>(a, &mut s), OK);
        let mut size = 0usize;
        assert_eq!(ffi::serialized_fmu_state_size::<Lag>(a, s, &mut size), OK);
        let mut buffer = vec![0i8; size];
        assert_eq!(ffi::serialize_fmu_state::<Lag>(a, s, buffer.as_mut_ptr(), size), OK);
        assert_eq!(ffi::serialize_fmu_state::<Lag>(a, s, buffer.as_mut_ptr(), size - 1), ERROR, "too small a buffer");
        let expected = steps(a, 0.1, 20);

        let b = instantiate("fresh", &callbacks());
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!(ffi::deserialize_fmu_state::<Lag>(b, buffer.as_ptr(), size, &mut t), OK);
        assert_eq!(ffi::set_fmu_state::<Lag>(b, t), OK);
        assert_eq!(steps(b, 0.1, 20), expected, "the fresh instance continues as the original did");
        ffi::free_fmu_state::<Lag>(b, &mut t);
        ffi::free_fmu_state::<Lag>(a, &mut s);
        ffi::free_instance::<Lag>(a);
        ffi::free_instance::<Lag>(b);
    }
}

#[test]
fn truncated_corrupt_and_foreign_states_are_refused_and_change_nothing() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let c = initialized();
    steps(c, 0.0, 5);
    take_log();
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag>(c, &mut s), OK);
        let mut size = 0usize;
        ffi::serialized_fmu_state_size::<Lag>(c, s, &mut size);
        let mut buffer = vec![0i8; size];
        ffi::serialize_fmu_state::<Lag>(c, s, buffer.as_mut_ptr(), size);
        let y_now = y(c);
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!(ffi::deserialize_fmu_state::<Lag>(c, buffer.as_ptr(), size - 3, &mut t), ERROR);
        assert!(t.is_null());
        let mut corrupt = buffer.clone();
        corrupt[size - 2] ^= 0x10;
        assert_eq!(ffi::deserialize_fmu_state::<Lag>(c, corrupt.as_ptr(), size, &mut t), ERROR);
        assert!(take_log().iter().any(|(_, _, m)| m.contains("corrupt")), "the message says why");
        let mut garbage = [7u64; 4];
        assert_eq!(ffi::set_fmu_state::<Lag>(c, garbage.as_mut_ptr().cast()), ERROR, "not one of our states");
        assert_eq!(ffi::set_fmu_state::<Lag>(c, null_mut()), ERROR);
        assert_eq!(y(c), y_now, "nothing changed");
        // A state whose parameters do not validate is refused whole.
        let gain = -1.0;
        assert_eq!(ffi::simple::<Lag>(c, Call::Reset), OK);
        assert_eq!(ffi::set_real::<Lag>(c, &VR_GAIN, 1, &gain), OK);
        assert_eq!(ffi::simple::<Lag>(c, Call::EnterInitializationMode), OK);
        let mut bad: fmi2FMUstate = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag>(c, &mut bad), OK);
        let good = initialized();
        assert_eq!(ffi::set_fmu_state::<Lag>(good, bad), ERROR);
        assert!(take_log().iter().any(|(_, _, m)| m.contains("gain must be >= 0")));
        let mut g = 0.0;
        ffi::get_real::<Lag>(good, &VR_GAIN, 1, &mut g);
        assert_eq!(g, 2.0, "the refused state left the instance as it was");
        for state in [&mut s, &mut bad] {
            ffi::free_fmu_state::<Lag>(c, state);
        }
        ffi::free_instance::<Lag>(c);
        ffi::free_instance::<Lag>(good);
    }
}
