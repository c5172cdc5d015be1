//! The generated ModelStructure and header: InitialUnknowns with the dependencies the
//! layer derives from the variable table, a DefaultExperiment tolerance, and a
//! generation tool and date that come from the build, not the clock.

use fmi2::model_description::{self, DEFAULT_TOLERANCE, RELEASE, initial_dependencies};
use fmi2::units;
use fmi2::{Access, Causality, DefaultExperiment, EnumType, Model, ModelInfo, Variability, Variable};

/// Outputs that depend on the inputs in different ways at initialization:
/// - `p` follows input `a` only in mode `follow` (a dependence one mode hides);
/// - `q` never reads an input;
/// - `r` = max(b, 0): only some values of `b` move it;
/// - `twice_k` is a calculated parameter;
/// - input `c` is read by nothing, input `d` makes initialization fail when negative.
#[derive(Default)]
struct Switch {
    mode: i32,
    k: f64,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    p: f64,
    q: f64,
    r: f64,
}

static MODE: EnumType =
    EnumType { name: "Mode", description: "what p is", items: &[("own", "p = k"), ("follow", "p = a")] };

type V = Variable<Switch>;

static VARIABLES: [V; 10] = [
    V::input("a", &units::ONE, 0.0, "followed in mode follow", |m| m.a, |m, v| m.a = v),
    V::input("b", &units::ONE, 0.0, "clipped at 0", |m| m.b, |m, v| m.b = v),
    V::input("c", &units::ONE, 0.0, "unused", |m| m.c, |m, v| m.c = v),
    V::input("d", &units::ONE, 0.0, "must not be negative", |m| m.d, |m, v| m.d = v),
    V::output("p", &units::ONE, "k or a", |m| m.p),
    V::output("q", &units::ONE, "2 k", |m| m.q),
    V::output("r", &units::ONE, "max(b, 0)", |m| m.r),
    V::enum_parameter("mode", &MODE, 1, "own or follow", |m| m.mode, |m, v| m.mode = v),
    V::parameter("k", &units::ONE, 3.0, "a gain", |m| m.k, |m, v| m.k = v),
    Variable {
        name: "twice_k",
        description: "2 k, computed at initialization",
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        access: Access::Real { unit: &units::ONE, start: None, min: None, max: None, get: |m| 2.0 * m.k, set: None },
    },
];

impl Model for Switch {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Switch",
        model_identifier: "Switch",
        description: "test model",
        version: "1",
        author: "tests",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
    };
    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        if self.d < 0.0 {
            return Err(format!("d = {} must not be negative", self.d));
        }
        self.p = if self.mode == 2 { self.a } else { self.k };
        self.q = 2.0 * self.k;
        self.r = self.b.max(0.0);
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

/// Names instead of indices, for readable assertions.
fn named(dependencies: &[(usize, Vec<usize>)]) -> Vec<(&'static str, Vec<&'static str>)> {
    dependencies.iter().map(|(u, ks)| (VARIABLES[*u].name, ks.iter().map(|k| VARIABLES[*k].name).collect())).collect()
}

#[test]
fn initial_unknowns_list_the_parameters_and_the_inputs_they_were_seen_to_depend_on() {
    assert_eq!(
        named(&initial_dependencies::<Switch>()),
        [
            // a shows only from the mode `follow`; d's refused values count as a dependence.
            ("p", vec!["a", "d", "mode", "k"]),
            ("q", vec!["d", "mode", "k"]),
            // b = -1 leaves r at 0, b = 1 does not.
            ("r", vec!["b", "d", "mode", "k"]),
            ("twice_k", vec!["d", "mode", "k"]),
        ]
    );
}

#[test]
fn the_model_structure_carries_the_dependencies_and_their_kinds() {
    let xml = model_description::model_description::<Switch>();
    // 1-based: a = 1, b = 2, d = 4, p = 5, mode = 8, k = 9, twice_k = 10.
    assert!(xml.contains(r#"<Unknown index="5" dependencies="" dependenciesKind=""/>"#), "{xml}");
    let four = "dependent dependent dependent dependent";
    let p = format!(r#"<Unknown index="5" dependencies="1 4 8 9" dependenciesKind="{four}"/>"#);
    assert!(xml.contains(&p), "{xml}");
    let three = "dependent dependent dependent";
    assert!(xml.contains(&format!(r#"<Unknown index="10" dependencies="4 8 9" dependenciesKind="{three}"/>"#)));
    let initial = &xml[xml.find("<InitialUnknowns>").unwrap()..xml.find("</InitialUnknowns>").unwrap()];
    assert_eq!(initial.matches("<Unknown ").count(), 4, "outputs and the calculated parameter: {initial}");
    // The Outputs list stays the outputs only.
    let outputs = &xml[xml.find("<Outputs>").unwrap()..xml.find("</Outputs>").unwrap()];
    assert_eq!(outputs.matches("<Unknown ").count(), 3);
}

#[test]
fn the_header_has_a_tolerance_and_a_generation_tool_and_date_from_the_build() {
    let xml = model_description::model_description::<Switch>();
    assert_eq!(DEFAULT_TOLERANCE, 1e-4);
    assert!(
        xml.contains(r#"<DefaultExperiment startTime="0.0" stopTime="1.0" tolerance="0.0001" stepSize="0.1"/>"#),
        "{xml}"
    );
    assert!(xml.contains(&format!(r#"generationTool="die-cushion fmi2 export layer {}""#, env!("CARGO_PKG_VERSION"))));
    assert!(xml.contains(&format!(r#"generationDateAndTime="{}""#, RELEASE.1)));
    assert_eq!(xml, model_description::model_description::<Switch>(), "the same text every time");
}

#[test]
fn the_release_date_belongs_to_this_version_of_the_layer() {
    // Bumping the crate's version without a new release date fails here.
    assert_eq!(RELEASE.0, env!("CARGO_PKG_VERSION"), "update fmi2::model_description::RELEASE with the version");
    // xs:dateTime in UTC, as FMI 2.0 asks: YYYY-MM-DDThh:mm:ssZ.
    let date = RELEASE.1.as_bytes();
    assert_eq!(date.len(), 20, "{}", RELEASE.1);
    for (i, c) in date.iter().enumerate() {
        let expected_separator = match i {
            4 | 7 => Some(b'-'),
            10 => Some(b'T'),
            13 | 16 => Some(b':'),
            19 => Some(b'Z'),
            _ => None,
        };
        match expected_separator {
            Some(s) => assert_eq!(*c, s, "{} at {i}", RELEASE.1),
            None => assert!(c.is_ascii_digit(), "{} at {i}", RELEASE.1),
        }
    }
}
