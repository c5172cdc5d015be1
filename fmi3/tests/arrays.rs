//! Arrays over consecutive table entries, sized by a structural parameter: the
//! layout, get and set of whole arrays, Configuration Mode, FMU states and the XML.

mod common;

use std::ptr::null_mut;

use common::*;
use fmi3::ffi::{self, fmi3FMUState, fmi3Instance};
use fmi3::{Call, Kind, Layout};

fn configure_points(c: fmi3Instance, n: u64) {
    unsafe {
        assert_eq!(ffi::simple::<Lag3>(c, Call::EnterConfigurationMode), OK);
        assert_eq!(ffi::set_uint64::<Lag3>(c, &VR_POINTS, 1, &n, 1), OK);
        let mut back = 0u64;
        assert_eq!(ffi::get_uint64::<Lag3>(c, &VR_POINTS, 1, &mut back, 1), OK);
        assert_eq!(back, n);
        assert_eq!(ffi::simple::<Lag3>(c, Call::ExitConfigurationMode), OK);
    }
}

fn get_many(c: fmi3Instance, vrs: &[u32], n: usize) -> (i32, Vec<f64>) {
    let mut v = vec![f64::NAN; n];
    let s = unsafe { ffi::get_float64::<Lag3>(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n) };
    (s, v)
}

fn set_many(c: fmi3Instance, vrs: &[u32], values: &[f64]) -> i32 {
    unsafe { ffi::set_float64::<Lag3>(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
}

#[test]
fn the_layout_shows_arrays_at_their_first_element_and_hides_the_rest() {
    let layout = Layout::of::<Lag3>().unwrap();
    assert_eq!(layout.kind(VR_POINTS), Some(Kind::Size { max: 4 }));
    assert_eq!(layout.kind(VR_X), Some(Kind::Array { group: 0, array: 0, size: VR_POINTS as usize, max: 4 }));
    assert_eq!(layout.kind(VR_P), Some(Kind::Array { group: 0, array: 1, size: VR_POINTS as usize, max: 4 }));
    assert_eq!(layout.kind(VR_X + 1), None);
    assert_eq!(layout.kind(VR_P + 3), None);
    assert_eq!(layout.kind(VR_TIME), Some(Kind::Time));
    assert_eq!(layout.time_vr(), VR_TIME);
    // A hidden element's dependencies are its array's.
    assert_eq!(layout.exposed_vr(VR_P as usize + 2), VR_P);
    assert_eq!(layout.variables().count(), 15 - 6 + 1);
}

#[test]
fn arrays_transfer_their_current_length_in_interface_units() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    // Two points by default: x and p give two values each.
    assert_eq!(set_many(c, &[VR_X, VR_P], &[0.15, 0.25, 12.0, 24.0]), OK);
    configure_points(c, 3);
    assert_eq!(set_many(c, &[VR_P], &[1.0, 2.0, 3.5]), OK);
    initialize(c);
    let (s, v) = get_many(c, &[VR_X, VR_P, VR_TIME], 7);
    assert_eq!(s, OK);
    // x_3 keeps its start value; y starts at the last point's pressure.
    assert_eq!(v, vec![0.15, 0.25, 0.3, 1.0, 2.0, 3.5, 0.0]);
    // The model works in SI: 3.5 bar.
    let inst_p = get(c, VR_Y);
    assert_eq!(inst_p, (OK, 3.5));
    unsafe { ffi::free_instance::<Lag3>(c) };
}

#[test]
fn an_array_set_checks_every_element_and_applies_all_or_none() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    assert_eq!(set_many(c, &[VR_X], &[0.5, 1.5]), ERROR);
    assert!(log.logged_error("`x_2` (value reference 8) = 1.5 m is outside [0, 1]"));
    initialize(c);
    assert_eq!(get_many(c, &[VR_X], 2), (OK, vec![0.1, 0.2]), "x_1 was not applied either");
    unsafe { ffi::free_instance::<Lag3>(c) };
}

#[test]
fn an_empty_array_transfers_nothing() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    configure_points(c, 0);
    assert_eq!(set_many(c, &[VR_X, VR_P], &[]), OK);
    initialize(c);
    assert_eq!(get_many(c, &[VR_X, VR_U, VR_P], 1), (OK, vec![1.0]));
    unsafe { ffi::free_instance::<Lag3>(c) };
}

#[test]
fn configuration_mode_is_entered_from_instantiated_only_and_not_saved() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    unsafe {
        assert_eq!(ffi::simple::<Lag3>(c, Call::EnterConfigurationMode), OK);
        let mut s: fmi3FMUState = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag3>(c, &mut s), ERROR);
        assert!(log.logged_error("fmi3GetFMUState is not allowed in state ConfigurationMode"));
        assert_eq!(ffi::enter_initialization_mode::<Lag3>(c, false, 0.0, 0.0, false, 0.0), ERROR);
        assert!(log.logged_error("not allowed in state ConfigurationMode"));
        // Reset leaves Configuration Mode too.
        assert_eq!(ffi::simple::<Lag3>(c, Call::Reset), OK);
        initialize(c);
        assert_eq!(ffi::simple::<Lag3>(c, Call::EnterConfigurationMode), ERROR);
        assert!(log.logged_error("fmi3EnterConfigurationMode is not allowed in state StepMode"));
        ffi::free_instance::<Lag3>(c);
    }
}

#[test]
fn a_state_restores_the_array_length_and_elements() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    configure_points(c, 4);
    initialize(c);
    unsafe {
        let mut s: fmi3FMUState = null_mut();
        assert_eq!(ffi::get_fmu_state::<Lag3>(c, &mut s), OK);
        let before = get_many(c, &[VR_P], 4);
        assert_eq!(ffi::simple::<Lag3>(c, Call::Reset), OK);
        configure_points(c, 1);
        assert_eq!(ffi::set_fmu_state::<Lag3>(c, s), OK);
        assert_eq!(get_many(c, &[VR_P], 4), before);
        let mut n = 0u64;
        assert_eq!(ffi::get_uint64::<Lag3>(c, &VR_POINTS, 1, &mut n, 1), OK);
        assert_eq!(n, 4);
        assert_eq!(ffi::free_fmu_state::<Lag3>(c, &mut s), OK);
        ffi::free_instance::<Lag3>(c);
    }
}

#[test]
fn the_model_description_declares_the_arrays_with_their_dimension() {
    let xml = fmi3::model_description::model_description::<Lag3>();
    assert!(xml.contains(r#"<UInt64 name="points" valueReference="6" description="table points" causality="structuralParameter" variability="fixed" initial="exact" min="0" max="4" start="2"/>"#), "{xml}");
    assert!(xml.contains(r#"<Float64 name="x" valueReference="7" description="table x" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" max="1.0" start="0.1 0.2">"#), "{xml}");
    assert!(xml.contains(r#"<Float64 name="p" valueReference="11" description="table p" causality="parameter" variability="fixed" initial="exact" unit="bar" start="10.0 20.0">"#), "{xml}");
    assert_eq!(xml.matches(r#"<Dimension valueReference="6"/>"#).count(), 2);
    assert!(!xml.contains(r#"name="x_2""#) && !xml.contains(r#"name="p_1""#));
    assert!(xml.contains(r#"<Float64 name="time" valueReference="15" description="Simulation time" causality="independent" variability="continuous" unit="s"/>"#));
    assert!(xml.contains(r#"<Output valueReference="3" dependencies=""/>"#));
    // y's initial value depends on every parameter, arrays counted once.
    assert!(xml.contains(r#"<InitialUnknown valueReference="3" dependencies="0 1 2 4 5 6 7 11""#), "{xml}");
    assert!(xml.contains(r#"hasEventMode="false""#) && xml.contains(r#"fmiVersion="3.0""#));
    assert!(xml.contains(&format!(r#"instantiationToken="{}""#, fmi3::instantiation_token::<Lag3>())));
}

#[test]
fn the_token_changes_with_the_array_declarations() {
    assert_ne!(fmi3::instantiation_token::<Lag3>(), fmi2::guid::<Lag>());
    assert_eq!(fmi3::instantiation_token::<Lag3>().len(), fmi2::guid::<Lag>().len());
}

#[test]
fn array_declarations_that_do_not_fit_the_table_are_refused() {
    use fmi3::{Array, ArrayGroup, Export};
    struct TooLong;
    impl Export for TooLong {
        type Model = Lag;
        // points allows 4 elements, and u, an input, follows tau.
        const ARRAYS: &'static [ArrayGroup] =
            &[ArrayGroup { size: "points", arrays: &[Array { name: "q", description: "", first: "tau" }] }];
    }
    struct NotAnInteger;
    impl Export for NotAnInteger {
        type Model = Lag;
        const ARRAYS: &'static [ArrayGroup] = &[ArrayGroup { size: "gain", arrays: &[] }];
    }
    let e = Layout::of::<TooLong>().unwrap_err();
    assert!(e.contains("element 2 of `q` (`u`) is not a Real of the first element's causality"), "{e}");
    let e = Layout::of::<NotAnInteger>().unwrap_err();
    assert!(e.contains("array size `gain` must be an Integer parameter"), "{e}");
    // Instantiation refuses such an export with the reason.
    let log = Log::default();
    assert!(instantiate::<TooLong>(&log).is_null());
    assert!(log.logged_error("the FMU's array declarations are invalid"));
}

#[test]
fn the_state_follows_the_inner_instance() {
    let log = Log::default();
    let c = instantiate::<Lag3>(&log);
    initialize(c);
    assert_eq!(step(c, 0.0, 0.5), (OK, 0.5));
    assert_eq!(unsafe { ffi::simple::<Lag3>(c, Call::Terminate) }, OK);
    assert_eq!(get(c, VR_TIME), (OK, 0.5));
    assert_eq!(step(c, 0.5, 0.1).0, ERROR);
    assert!(log.logged_error("fmi3DoStep is not allowed in state Terminated"));
    unsafe { ffi::free_instance::<Lag3>(c) };
}
