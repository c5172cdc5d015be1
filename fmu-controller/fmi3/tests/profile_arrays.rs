//! The controller's stroke profile through FMI 3.0: `profile_points` set in
//! Configuration Mode sizes the arrays, whose elements are the table's
//! `profile_stroke_k` and `profile_pressure_k`, the same values FMI 2.0 sets one by one.

use fmi2::Model;
use fmi3::Call;
use fmi3::ffi;
use fmu_controller::DieCushionController;
use fmu_controller_fmi3::Controller;

fn vr(name: &str) -> u32 {
    DieCushionController::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}")) as u32
}

#[test]
fn the_arrays_are_the_profile_scalars_of_the_table() {
    let token = std::ffi::CString::new(fmi3::instantiation_token::<Controller>()).unwrap();
    let c = unsafe {
        ffi::instantiate_co_simulation::<Controller>(
            c"c".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    let (points, stroke, pressure) = (vr("profile_points"), vr("profile_stroke_1"), vr("profile_pressure_1"));
    let values = [0.0, 0.01, 0.03, 60.0, 90.0, 140.0];
    unsafe {
        assert_eq!(ffi::simple::<Controller>(c, Call::EnterConfigurationMode), 0);
        assert_eq!(ffi::set_uint64::<Controller>(c, &points, 1, &3, 1), 0);
        assert_eq!(ffi::simple::<Controller>(c, Call::ExitConfigurationMode), 0);
        let vrs = [stroke, pressure];
        assert_eq!(ffi::set_float64::<Controller>(c, vrs.as_ptr(), 2, values.as_ptr(), 6), 0);
        // Too few values for two arrays of three: refused.
        assert_eq!(ffi::set_float64::<Controller>(c, vrs.as_ptr(), 2, values.as_ptr(), 4), 3);
        assert_eq!(ffi::enter_initialization_mode::<Controller>(c, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(ffi::simple::<Controller>(c, Call::ExitInitializationMode), 0);
    }
    // The FMI 2.0 instance of the same model, set scalar by scalar, holds the same.
    let sink: fmi2::instance::LogSink = Box::new(|s, _, m| eprintln!("{s:?}: {m}"));
    let mut two = fmi2::Instance::<DieCushionController>::new("two", false, sink, fmi2::Context::default()).unwrap();
    two.set_integer(&[points], &[3]).unwrap();
    let scalars = [stroke, stroke + 1, stroke + 2, pressure, pressure + 1, pressure + 2];
    two.set_real(&scalars, &values).unwrap();
    two.setup_experiment(0.0, None).unwrap();
    two.enter_initialization_mode().unwrap();
    two.exit_initialization_mode().unwrap();
    let mut from_two = [0.0; 6];
    two.get_real(&scalars, &mut from_two).unwrap();
    let mut from_three = [0.0; 6];
    unsafe {
        let vrs = [stroke, pressure];
        assert_eq!(ffi::get_float64::<Controller>(c, vrs.as_ptr(), 2, from_three.as_mut_ptr(), 6), 0);
        ffi::free_instance::<Controller>(c);
    }
    assert_eq!(from_two, values);
    assert_eq!(from_three, values);
}

#[test]
fn an_array_set_writes_the_profile_scalars_in_order() {
    let sink: fmi2::instance::LogSink = Box::new(|s, _, m| eprintln!("{s:?}: {m}"));
    let mut three = fmi3::Instance::<Controller>::new("three", false, sink, fmi2::Context::default()).unwrap();
    let (points, stroke, pressure) = (vr("profile_points"), vr("profile_stroke_1"), vr("profile_pressure_1"));
    three.enter_configuration_mode().unwrap();
    three.set_uint64(&[points], &[2]).unwrap();
    three.exit_configuration_mode().unwrap();
    three.set_float64(&[pressure, stroke], &[150.0, 160.0, 0.02, 0.04]).unwrap();
    three.enter_initialization_mode(0.0, None).unwrap();
    // Read through the fmi2 table: the array elements are these scalars, in order, and
    // the third point keeps its start values.
    let mut got = [0.0; 6];
    let scalars = [stroke, stroke + 1, stroke + 2, pressure, pressure + 1, pressure + 2];
    three.inner_mut().get_real(&scalars, &mut got).unwrap();
    assert_eq!(got, [0.02, 0.04, 0.02, 150.0, 160.0, 100.0]);
}
