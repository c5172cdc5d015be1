//! The committed system descriptions are what the scenario definitions generate, they
//! read back as the scenarios say, and they name only variables the FMUs have (checked
//! against the committed modelDescription files, so no FMU needs to be built).

use cosim::ssp::ParameterValue;
use cosim::{Causality, ModelDescription, SystemDescription};
use experiments::experiments_dir;
use experiments::scenario::{self, Value};

#[test]
fn the_committed_ssd_files_are_the_generated_ones() {
    let mut stale = Vec::new();
    for s in scenario::all() {
        let path = experiments_dir().join(s.name).join("SystemStructure.ssd");
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if committed != scenario::ssd(&s) {
            stale.push(path.display().to_string());
        }
    }
    assert!(stale.is_empty(), "stale: {stale:?}; run `cargo run -p experiments -- --write-ssp` and commit the files");
}

fn model(name: &str) -> ModelDescription {
    let path = experiments_dir().join("../modelDescription").join(format!("{name}.xml"));
    ModelDescription::parse(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn each_ssd_reads_back_as_its_scenario_and_names_real_variables() {
    let plant = model("DieCushionPlant");
    let controller = model("DieCushionController");
    for s in scenario::all() {
        let d = SystemDescription::parse(&scenario::ssd(&s), &experiments_dir()).unwrap();
        assert_eq!((d.name.as_str(), d.system_name.as_str()), (s.name, s.name));
        assert_eq!((d.experiment.start_time, d.experiment.stop_time, d.experiment.step_size), (0.0, Some(s.stop_time), Some(1e-3)));
        for (component, md, expected) in [("plant", &plant, &s.plant), ("controller", &controller, &s.controller)] {
            let c = d.component(component).unwrap();
            let read: Vec<(&str, ParameterValue)> = c.parameters.iter().map(|p| (p.name.as_str(), p.value.clone())).collect();
            let want: Vec<(&str, ParameterValue)> = expected
                .iter()
                .map(|p| {
                    let v = match p.value {
                        Value::Real(x) => ParameterValue::Real(x),
                        Value::Integer(i) => ParameterValue::Integer(i),
                        Value::Boolean(b) => ParameterValue::Boolean(b),
                    };
                    (p.name, v)
                })
                .collect();
            assert_eq!(read, want, "{}: {component}", s.name);
            for p in &c.parameters {
                let v = md.require_variable(&p.name).unwrap_or_else(|e| panic!("{}: {component}.{}: {e}", s.name, p.name));
                assert_eq!(v.causality, Causality::Parameter, "{}: {component}.{}", s.name, p.name);
            }
            for k in &c.connectors {
                let v = md.require_variable(&k.name).unwrap_or_else(|e| panic!("{}: {component}.{}: {e}", s.name, k.name));
                let causality = if k.kind == "input" { Causality::Input } else { Causality::Output };
                assert_eq!(v.causality, causality, "{}: connector {component}.{}", s.name, k.name);
            }
        }
        let links: Vec<String> = d.connections.iter().map(|c| format!("{} -> {}", c.start, c.end)).collect();
        assert_eq!(links.len(), 3 + usize::from(s.pump_speed_feedback) + usize::from(s.slide_position_feedback), "{}: {links:?}", s.name);
        assert_eq!(links.contains(&"plant.pump_speed -> controller.pump_speed".to_owned()), s.pump_speed_feedback, "{}", s.name);
        assert_eq!(
            links.contains(&"plant.slide_position -> controller.slide_position".to_owned()),
            s.slide_position_feedback,
            "{}",
            s.name
        );
    }
}
