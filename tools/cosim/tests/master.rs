//! The master end to end: SSP files in, results out.

mod common;

use std::path::PathBuf;

use cosim::ssp::ParameterValue;
use cosim::{LoadOptions, RunOptions, SimulationResult, System, SystemDescription, pack_ssp};

use common::{experiment, first_reaching, fmu_dir, plant_fmu};

fn plant_only() -> System {
    plant_fmu(); // fails with instructions when the FMU has not been built
    let options = LoadOptions { fmu_dirs: vec![fmu_dir()], ..LoadOptions::default() };
    System::from_ssp_with(experiment("plant_only"), &options).unwrap()
}

fn half_second(record: &[&str]) -> RunOptions {
    RunOptions {
        stop_time: Some(0.5),
        step_size: Some(1e-3),
        record: Some(record.iter().map(|s| s.to_string()).collect()),
    }
}

fn pressure(result: &SimulationResult) -> Vec<f64> {
    result.column("plant.pressure").unwrap()
}

#[test]
fn the_plant_holds_10_bar_at_the_equilibrium_pump_speed() {
    let mut system = plant_only();
    // A start value on the input, applied like a parameter before initialization.
    system.set_parameter("plant.pump_speed_cmd", "649.714").unwrap();
    let result = system.run(&half_second(&["plant.pressure", "plant.pump_speed"])).unwrap();
    assert_eq!(result.rows.len(), 501);
    let p = pressure(&result);
    let worst = p.iter().map(|x| (x - 10.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.1, "pressure strayed {worst} bar from 10 bar");
    let speed = result.column("plant.pump_speed").unwrap();
    assert!((speed[500] - 649.714).abs() < 5.0, "pump speed {}", speed[500]);
}

#[test]
fn with_the_pump_stopped_the_pressure_rises_from_10_to_100_bar_in_about_165_ms() {
    let mut system = plant_only();
    system.set_parameter("plant.pump_speed_cmd", "0").unwrap();
    let result = system.run(&half_second(&["plant.pressure"])).unwrap();
    let p = pressure(&result);
    assert!((p[0] - 10.0).abs() < 1e-9, "starts at {} bar", p[0]);
    let time = result.time();
    let t100 = time[first_reaching(&p, 100.0).expect("the pressure reaches 100 bar")];
    // SPEC §2: ≈ 0.165 s (the pump needs a few ms to stop), within 5 %.
    assert!((t100 - 0.165).abs() <= 0.05 * 0.165, "100 bar reached at {t100} s");
}

#[test]
fn the_time_grid_is_exact_and_reruns_repeat_exactly() {
    let mut system = plant_only();
    let options = half_second(&["plant.pressure_sensor", "plant.position"]);
    let first = system.run(&options).unwrap();
    for (k, t) in first.time().iter().enumerate() {
        assert_eq!(*t, k as f64 * 1e-3, "t_{k}");
    }
    // The second run resets the instance and re-applies the SSD's parameters.
    let second = system.run(&options).unwrap();
    assert_eq!(first, second);
}

#[test]
fn parameters_from_the_ssd_and_the_command_line_are_applied_and_checked() {
    let mut system = plant_only();
    system.set_parameter("plant.slide_speed", "0.01").unwrap();
    let slow = system.run(&half_second(&["plant.velocity"])).unwrap();
    // The plant starts in equilibrium, moving with the slide: the override took effect
    // before initialization.
    let v = slow.column("plant.velocity").unwrap();
    assert!((v[0] - 0.01).abs() < 1e-12, "initial velocity {} m/s", v[0]);

    assert!(system.set_parameter("plant.no_such", "1").unwrap_err().to_string().contains("no_such"));
    assert!(system.set_parameter("nobody.slide_speed", "1").is_err());
    assert!(system.set_parameter("plant.sensor_noise", "maybe").is_err());

    // A value the FMU refuses surfaces with the FMU's own message.
    let mut system = plant_only();
    system.set_parameter("plant.initial_pressure", "500").unwrap();
    let err = format!("{:#}", system.run(&half_second(&["plant.pressure"])).unwrap_err());
    assert!(err.contains("initial_pressure") && err.contains("500"), "{err}");
}

#[test]
fn cleared_overrides_give_the_ssd_run_back() {
    let mut system = plant_only();
    let options = half_second(&["plant.velocity", "plant.pressure"]);
    let described = system.run(&options).unwrap();
    system.set_parameter("plant.slide_speed", "0.01").unwrap();
    let slow = system.run(&options).unwrap();
    assert_ne!(described, slow, "the override changed nothing");
    system.clear_overrides();
    assert_eq!(system.run(&options).unwrap(), described);
}

#[test]
fn runs_that_do_not_fit_the_grid_are_refused() {
    let mut system = plant_only();
    let options = RunOptions { stop_time: Some(0.0105), step_size: Some(1e-3), record: None };
    let err = system.run(&options).unwrap_err().to_string();
    assert!(err.contains("whole number"), "{err}");
    let options = RunOptions { stop_time: Some(1.0), step_size: Some(-1e-3), record: None };
    assert!(system.run(&options).is_err());
}

#[test]
fn the_default_recording_is_every_output_and_csv_follows_fmpy() {
    let mut system = plant_only();
    let result = system.run(&RunOptions { stop_time: Some(0.05), ..RunOptions::default() }).unwrap();
    // The step comes from the SSD's annotation: 1 ms.
    assert_eq!(result.rows.len(), 51);
    let names = result.names();
    assert_eq!(names[0], "time");
    assert!(names.contains(&"plant.pressure") && names.contains(&"plant.electrical_power"), "{names:?}");

    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    result.write_csv(&csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let expected: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    assert_eq!(header, expected.join(","));
    assert!(header.starts_with(r#""time","plant.pressure","#), "{header}");
    let first: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(first.len(), names.len());
    assert_eq!(first, result.rows[0]);
    assert_eq!(text.lines().count(), 52);
}

#[test]
fn the_plot_is_a_real_png() {
    let mut system = plant_only();
    let result = system.run(&half_second(&["plant.pressure", "plant.pump_speed", "plant.position"])).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("plot.png");
    result.plot_png(&png, &["plant.pressure", "plant.pump_speed", "plant.position"]).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 20_000, "a 1200x760 plot of three signals is more than {} bytes", bytes.len());
}

#[test]
fn the_shipped_experiments_parse() {
    for (name, stop, profile, step_value) in [("E1", 3.0, 2, 100.0), ("E2", 2.5, 3, 200.0)] {
        let d = SystemDescription::read(experiment(name)).unwrap();
        assert_eq!(d.name, name);
        assert_eq!(
            (d.experiment.start_time, d.experiment.stop_time, d.experiment.step_size),
            (0.0, Some(stop), Some(1e-3))
        );
        let names: Vec<&str> = d.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["plant", "controller"]);
        assert_eq!(d.component("plant").unwrap().source, "resources/DieCushionPlant.fmu");
        assert_eq!(d.component("controller").unwrap().source, "resources/DieCushionController.fmu");

        let links: Vec<(String, String)> =
            d.connections.iter().map(|c| (c.start.to_string(), c.end.to_string())).collect();
        assert_eq!(
            links,
            [
                ("plant.pressure_sensor".to_string(), "controller.pressure".to_string()),
                ("plant.position_sensor".to_string(), "controller.position".to_string()),
                ("controller.pump_speed_cmd".to_string(), "plant.pump_speed_cmd".to_string()),
                ("plant.pump_speed".to_string(), "controller.pump_speed".to_string()),
            ]
        );

        let value = |component: &str, parameter: &str| {
            d.component(component).unwrap().parameters.iter().find(|p| p.name == parameter).map(|p| p.value.clone())
        };
        assert_eq!(value("plant", "slide_profile"), Some(ParameterValue::Integer(profile)));
        assert_eq!(value("plant", "sensor_noise"), Some(ParameterValue::Boolean(true)));
        assert_eq!(value("controller", "ref_profile"), Some(ParameterValue::Integer(2)));
        assert_eq!(value("controller", "ref_initial"), Some(ParameterValue::Real(10.0)));
        assert_eq!(value("controller", "ref_step_time"), Some(ParameterValue::Real(1.0)));
        assert_eq!(value("controller", "ref_step_value"), Some(ParameterValue::Real(step_value)));
    }
    let e1 = SystemDescription::read(experiment("E1")).unwrap();
    assert_eq!(
        e1.component("plant").unwrap().parameters.iter().find(|p| p.name == "slide_speed").unwrap().value,
        ParameterValue::Real(0.02)
    );
    let e2 = SystemDescription::read(experiment("E2")).unwrap();
    let plant = e2.component("plant").unwrap();
    let get = |n: &str| plant.parameters.iter().find(|p| p.name == n).unwrap().value.clone();
    assert_eq!(
        (get("slide_amplitude"), get("slide_frequency")),
        (ParameterValue::Real(0.03), ParameterValue::Real(0.2))
    );
}

#[test]
fn a_missing_fmu_is_reported_with_where_it_was_looked_for() {
    let d = SystemDescription::read(experiment("E1")).unwrap();
    let controller = d.component("controller").unwrap();
    let nowhere = vec![PathBuf::from("/nonexistent")];
    let err = d.resolve_source(controller, &nowhere).unwrap_err().to_string();
    assert!(err.contains("DieCushionController.fmu") && err.contains("/nonexistent"), "{err}");
}

#[test]
fn a_packed_ssp_runs_like_the_bare_ssd() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("plant only.ssp");
    pack_ssp(&experiment("plant_only"), &[plant_fmu()], &ssp).unwrap();

    let mut archive = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let mut names: Vec<String> =
        (0..archive.len()).map(|i| archive.by_index(i).unwrap().name().unwrap().to_string()).collect();
    names.sort();
    assert_eq!(names, ["SystemStructure.ssd", "resources/DieCushionPlant.fmu"]);

    let options = half_second(&["plant.pressure", "plant.pressure_sensor"]);
    let from_archive = System::from_ssp(&ssp).unwrap().run(&options).unwrap();
    let from_ssd = plant_only().run(&options).unwrap();
    assert_eq!(from_archive, from_ssd);

    // Packing checks that every component's source is provided.
    let err = pack_ssp(&experiment("E1"), &[plant_fmu()], &dir.path().join("E1.ssp")).unwrap_err();
    assert!(err.to_string().contains("DieCushionController.fmu"), "{err}");
    assert!(!dir.path().join("E1.ssp").exists(), "nothing is written when a source is missing");
}

/// Two plants in one system: `a` held at equilibrium, and `b` whose pump command is
/// `a`'s actual pump speed, through a connection (with `factor`) — so `b` holds its
/// pressure only if the connection carries the value.
fn two_plants(factor: f64) -> String {
    let source = plant_fmu().display().to_string();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="pair">
  <ssd:System name="pair">
    <ssd:Connectors><ssd:Connector name="b_pressure" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="a" source="{source}">
        <ssd:Connectors><ssd:Connector name="pump_speed" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="a"><ssv:Parameters>
            <ssv:Parameter name="pump_speed_cmd"><ssv:Real value="649.714"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="{source}">
        <ssd:Connectors>
          <ssd:Connector name="pump_speed_cmd" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pressure" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="pump_speed" endElement="b" endConnector="pump_speed_cmd">
        <ssc:LinearTransformation factor="{factor}" offset="0"/>
      </ssd:Connection>
      <ssd:Connection startElement="b" startConnector="pressure" endConnector="b_pressure"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.3"/>
</ssd:SystemStructureDescription>"#
    )
}

#[test]
fn connections_carry_outputs_to_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |factor: f64| {
        let path = dir.path().join(format!("pair{factor}.ssd"));
        std::fs::write(&path, two_plants(factor)).unwrap();
        let mut system = System::from_ssp(&path).unwrap();
        // No step in the SSD: it comes from the FMUs' DefaultExperiment (1 ms).
        let options = RunOptions {
            record: Some(vec!["b.pressure".into(), "b_pressure".into(), "b.pump_speed_cmd".into()]),
            ..RunOptions::default()
        };
        system.run(&options).unwrap()
    };
    let connected = run(1.0);
    assert_eq!(connected.rows.len(), 301);
    let p = connected.column("b.pressure").unwrap();
    assert!(p.iter().all(|x| (x - 10.0).abs() < 0.5), "b is fed a's equilibrium speed and holds 10 bar");
    // The system connector is an alias of the component output it is connected to.
    assert_eq!(connected.column("b_pressure").unwrap(), p);
    let cmd = connected.column("b.pump_speed_cmd").unwrap();
    assert!((cmd[0] - 649.714).abs() < 0.01, "b's command starts at a's initial speed, got {}", cmd[0]);

    // Declared connectors are checked against the FMU, connected or not.
    let wrong = two_plants(1.0).replace(
        r#"<ssd:Connector name="pump_speed" kind="output">"#,
        r#"<ssd:Connector name="pump_speed" kind="input">"#,
    );
    let path = dir.path().join("wrong.ssd");
    std::fs::write(&path, wrong).unwrap();
    let err = format!("{:#}", System::from_ssp(&path).unwrap_err());
    assert!(err.contains("a.pump_speed is declared as input but the variable is output"), "{err}");

    let cut = run(0.0);
    let p = cut.column("b.pressure").unwrap();
    assert!(p[300] > 100.0, "with factor 0 b's pump stops and its pressure rises, got {} bar", p[300]);
}
