//! The FMI 3.0 plant through its C bodies computes bit for bit what the FMI 2.0
//! instance of the same model computes: one model crate, one table, two interfaces.

use std::ffi::{CStr, c_char};

use fmi2::Model;
use fmi3::ffi::{self, fmi3InstanceEnvironment, fmi3Status};
use fmu_plant::DieCushionPlant;
use fmu_plant_fmi3::Plant;

unsafe extern "C" fn print(_env: fmi3InstanceEnvironment, status: fmi3Status, _category: *const c_char, message: *const c_char) {
    eprintln!("{status}: {}", unsafe { CStr::from_ptr(message) }.to_string_lossy());
}

fn vr(name: &str) -> u32 {
    DieCushionPlant::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}")) as u32
}

#[test]
fn half_a_second_of_steps_is_bit_identical_through_both_interfaces() {
    let h = 1e-3;
    let schedule = |k: usize| match k {
        0..150 => 650.0,
        150..300 => 1500.0,
        300..400 => -400.0,
        _ => 900.0,
    };
    let outputs: Vec<u32> = DieCushionPlant::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == fmi2::Causality::Output && v.base_type() == fmi2::BaseType::Real)
        .map(|(i, _)| i as u32)
        .collect();

    let sink: fmi2::instance::LogSink = Box::new(|s, _, m| eprintln!("{s:?}: {m}"));
    let mut two = fmi2::Instance::<DieCushionPlant>::new("two", false, sink, fmi2::Context::default()).unwrap();
    two.setup_experiment(0.0, None).unwrap();
    two.set_real(&[vr("slide_speed")], &[0.02]).unwrap();
    two.enter_initialization_mode().unwrap();
    two.exit_initialization_mode().unwrap();

    let name = c"three";
    let token = std::ffi::CString::new(fmi3::instantiation_token::<Plant>()).unwrap();
    let c = unsafe {
        ffi::instantiate_co_simulation::<Plant>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(print),
            None,
        )
    };
    assert!(!c.is_null());
    let mut a = vec![0.0; outputs.len()];
    let mut b = vec![0.0; outputs.len()];
    unsafe {
        assert_eq!(ffi::set_float64::<Plant>(c, &vr("slide_speed"), 1, &0.02, 1), 0);
        assert_eq!(ffi::enter_initialization_mode::<Plant>(c, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(ffi::simple::<Plant>(c, fmi3::Call::ExitInitializationMode), 0);
        let cmd = vr("pump_speed_cmd");
        let mut t = 0.0;
        for k in 0..500 {
            two.set_real(&[cmd], &[schedule(k)]).unwrap();
            assert_eq!(ffi::set_float64::<Plant>(c, &cmd, 1, &schedule(k), 1), 0);
            two.do_step(t, h).unwrap();
            let (mut e, mut term, mut early, mut last) = (true, true, true, 0.0);
            assert_eq!(ffi::do_step::<Plant>(c, t, h, true, &mut e, &mut term, &mut early, &mut last), 0);
            assert!(!e && !term && !early);
            t += h;
            assert_eq!(last, t);
            two.get_real(&outputs, &mut a).unwrap();
            assert_eq!(ffi::get_float64::<Plant>(c, outputs.as_ptr(), outputs.len(), b.as_mut_ptr(), b.len()), 0);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "step {}", k + 1);
        }
        ffi::free_instance::<Plant>(c);
    }
    // The run moved the cushion: the comparison is of something.
    let p = outputs.iter().position(|&o| o == vr("pressure")).unwrap();
    assert!((a[p] - 10.0).abs() > 1.0, "pressure {}", a[p]);
}
