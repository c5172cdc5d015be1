//! Loading the packaged plant FMU and driving single instances by hand.

mod common;

use std::io::Write as _;
use std::thread;

use cosim::{Causality, FmiError, Fmu, Instance, Status, Value, Variability, VariableKind};

use common::plant_fmu;

#[test]
fn the_variable_table_is_parsed() {
    let fmu = Fmu::load(plant_fmu()).unwrap();
    let md = fmu.model();
    assert_eq!(md.model_name, "DieCushionPlant");
    assert_eq!(md.co_simulation.model_identifier, "DieCushionPlant");
    assert!(md.guid.starts_with('{') && md.guid.ends_with('}'), "guid {}", md.guid);
    assert!(md.co_simulation.can_handle_variable_communication_step_size);

    let pressure = md.variable("pressure").unwrap();
    assert_eq!(pressure.causality, Causality::Output);
    assert_eq!(pressure.kind, VariableKind::Real);
    assert_eq!(pressure.unit.as_deref(), Some("bar"));

    let cmd = md.variable("pump_speed_cmd").unwrap();
    assert_eq!(
        (cmd.causality, cmd.unit.as_deref(), cmd.start.clone()),
        (Causality::Input, Some("rpm"), Some(Value::Real(0.0)))
    );

    let initial = md.variable("initial_pressure").unwrap();
    assert_eq!((initial.causality, initial.variability), (Causality::Parameter, Variability::Fixed));
    assert_eq!((initial.min, initial.max, initial.start.clone()), (Some(0.0), Some(400.0), Some(Value::Real(10.0))));

    assert_eq!(md.variable("sensor_noise").unwrap().kind, VariableKind::Boolean);
    assert_eq!(md.variable("noise_seed").unwrap().kind, VariableKind::Integer);
    // Integer or Enumeration, depending on the plant's version; both travel as integers.
    let profile = md.variable("slide_profile").unwrap();
    assert!(matches!(profile.kind, VariableKind::Integer | VariableKind::Enumeration));
    assert_eq!(md.parse_value(profile, "3").unwrap(), Value::Integer(3));

    let outputs: Vec<&str> = md.outputs().map(|v| v.name.as_str()).collect();
    for name in ["pressure", "pressure_sensor", "position", "position_sensor", "velocity", "pump_speed"] {
        assert!(outputs.contains(&name), "{name} is not an output: {outputs:?}");
    }
    let experiment = md.default_experiment.as_ref().unwrap();
    assert_eq!((experiment.stop_time, experiment.step_size), (Some(3.0), Some(0.001)));
    assert!(fmu.resource_uri().starts_with("file:///") && fmu.resource_uri().ends_with("/resources"));
}

#[test]
fn a_refused_parameter_reports_the_fmus_message() {
    let fmu = Fmu::load(plant_fmu()).unwrap();
    let mut plant = fmu.instantiate("plant").unwrap();
    let vr = fmu.model().variable("initial_pressure").unwrap().value_reference;
    let err: FmiError = plant.set_real(&[vr], &[500.0]).unwrap_err();
    assert_eq!((err.status, err.function, err.instance.as_str()), (Status::Error, "fmi2SetReal", "plant"));
    let message = err.message.clone().expect("the FMU logs why it refuses");
    assert!(message.contains("initial_pressure") && message.contains("500"), "{message}");
    assert!(err.to_string().contains(&message), "{err}");
    assert!(plant.log().iter().any(|m| m.message == message && m.status == Status::Error));

    // After fmi2Error only fmi2Reset is allowed: cosim refuses other calls itself.
    let refused = plant.do_step(0.0, 1e-3).unwrap_err();
    assert!(refused.to_string().contains("not called"), "{refused}");
    plant.reset().unwrap();
    plant.set_real_by_name("initial_pressure", 20.0).unwrap();

    // The by-name API reports the same error, through anyhow.
    let mut other = fmu.instantiate("other").unwrap();
    let err = other.set_real_by_name("initial_pressure", -1.0).unwrap_err();
    assert!(err.downcast_ref::<FmiError>().is_some());
    assert!(err.to_string().contains("initial_pressure"), "{err}");
    let unknown = other.set_real_by_name("no_such_variable", 1.0).unwrap_err();
    assert!(unknown.to_string().contains("no_such_variable"), "{unknown}");
}

/// Set up and initialize an instance for a run of `stop` s with the pump at `rpm`.
fn initialize(plant: &mut Instance, rpm: f64, stop: f64) {
    plant.set_real_by_name("pump_speed_cmd", rpm).unwrap();
    plant.setup_experiment(None, 0.0, Some(stop)).unwrap();
    plant.enter_initialization_mode().unwrap();
    plant.exit_initialization_mode().unwrap();
}

/// The measured pressure over `steps` steps of 1 ms.
fn run(mut plant: Instance, steps: u32) -> Vec<f64> {
    initialize(&mut plant, 0.0, f64::from(steps) * 1e-3);
    let vr = plant.model().variable("pressure_sensor").unwrap().value_reference;
    let mut out = Vec::new();
    for k in 0..steps {
        plant.do_step(f64::from(k) * 1e-3, 1e-3).unwrap();
        let mut p = [0.0];
        plant.get_real(&[vr], &mut p).unwrap();
        out.push(p[0]);
    }
    plant.terminate().unwrap();
    out
}

#[test]
fn two_instances_in_two_threads_give_identical_results() {
    let fmu = Fmu::load(plant_fmu()).unwrap();
    // Instances are Send: made here, stepped concurrently there.
    let a = fmu.instantiate("a").unwrap();
    let b = fmu.instantiate("b").unwrap();
    let (ra, rb) = thread::scope(|s| {
        let ta = s.spawn(move || run(a, 300));
        let tb = s.spawn(move || run(b, 300));
        (ta.join().unwrap(), tb.join().unwrap())
    });
    assert_eq!(ra.len(), 300);
    assert!(ra.iter().any(|&p| p > 50.0), "the pressure should rise with the pump stopped");
    assert_eq!(ra, rb, "same FMU, same parameters, same seed: the same trajectory");
}

#[test]
fn repeated_load_instantiate_drop_cycles_free_everything() {
    let path = plant_fmu();
    let mut dirs = Vec::new();
    for cycle in 0..50 {
        let fmu = Fmu::load(&path).unwrap();
        dirs.push(fmu.unpacked_dir().to_path_buf());
        let mut plant = fmu.instantiate(&format!("plant{cycle}")).unwrap();
        match cycle % 5 {
            // Dropped right after instantiation.
            0 => {}
            // Dropped in initialization mode (no fmi2Terminate allowed there).
            1 => {
                plant.setup_experiment(None, 0.0, None).unwrap();
                plant.enter_initialization_mode().unwrap();
            }
            // Dropped while stepping: Drop terminates first.
            2 => {
                initialize(&mut plant, 650.0, 1.0);
                for k in 0..5 {
                    plant.do_step(f64::from(k) * 1e-3, 1e-3).unwrap();
                }
            }
            // Dropped after terminating.
            3 => {
                initialize(&mut plant, 650.0, 1.0);
                plant.do_step(0.0, 1e-3).unwrap();
                plant.terminate().unwrap();
            }
            // The Fmu handle goes first; the instance keeps the library loaded.
            _ => {
                initialize(&mut plant, 650.0, 1.0);
                drop(fmu);
                plant.do_step(0.0, 1e-3).unwrap();
                drop(plant);
                continue;
            }
        }
        drop(plant);
        drop(fmu);
    }
    for dir in dirs {
        assert!(!dir.exists(), "{} was not removed", dir.display());
    }
}

#[test]
fn a_binary_without_the_fmi_functions_is_refused_by_name() {
    // The plant's archive with its binary swapped for a library that is no FMU.
    let original = std::fs::read(plant_fmu()).unwrap();
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(original)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("Broken.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&broken).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    let not_an_fmu = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .into_iter()
        .find_map(|p| std::fs::read(p).ok())
        .expect("libm to stand in for a broken binary");
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        out.start_file(&name, options).unwrap();
        if name.ends_with(".so") {
            out.write_all(&not_an_fmu).unwrap();
        } else {
            std::io::copy(&mut entry, &mut out).unwrap();
        }
    }
    out.finish().unwrap();
    let err = Fmu::load(&broken).unwrap_err();
    assert!(format!("{err:#}").contains("does not export the FMI function fmi2GetTypesPlatform"), "{err:#}");
}

#[test]
fn values_round_trip_by_name() {
    let fmu = Fmu::load(plant_fmu()).unwrap();
    let mut plant = fmu.instantiate("plant").unwrap();
    plant.set("slide_speed", &Value::Real(0.03)).unwrap();
    plant.set_integer_by_name("noise_seed", 7).unwrap();
    plant.set_boolean_by_name("ripple", false).unwrap();
    // Values can be read from initialization mode on.
    plant.setup_experiment(None, 0.0, None).unwrap();
    plant.enter_initialization_mode().unwrap();
    assert_eq!(plant.get("slide_speed").unwrap(), Value::Real(0.03));
    assert_eq!(plant.get_integer_by_name("noise_seed").unwrap(), 7);
    assert!(!plant.get_boolean_by_name("ripple").unwrap());
    let err = plant.set("ripple", &Value::Real(1.0)).unwrap_err();
    assert!(err.to_string().contains("Boolean"), "{err}");
}

#[test]
fn instances_and_systems_can_move_between_threads() {
    fn send<T: Send>() {}
    fn send_sync<T: Send + Sync>() {}
    send::<Instance>();
    send::<cosim::System>();
    send_sync::<Fmu>();
}
