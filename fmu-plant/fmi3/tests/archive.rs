//! The FMI 3.0 archive's generated files and the shell's exports.

use fmu_plant_fmi3::Plant;

/// The committed copy of a generated file under `modelDescription/fmi3/`, rewritten
/// (and the test failed) when it is stale, as for the FMI 2.0 XML.
fn check_fresh(file: &str, generated: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/fmi3").join(file);
    fmi2::model_description::ensure_committed(&path, generated).unwrap();
}

#[test]
fn the_committed_model_description_is_fresh() {
    check_fresh("DieCushionPlant.xml", &fmi3::model_description::model_description::<Plant>());
}

#[test]
fn the_committed_terminals_are_fresh() {
    check_fresh("DieCushionPlant.terminalsAndIcons.xml", &fmi3::model_description::terminals_and_icons::<Plant>());
}

#[test]
fn the_layout_of_the_table_is_valid() {
    fmi3::Layout::of::<Plant>().unwrap();
}

#[test]
fn the_loop_signals_are_terminals() {
    let names: Vec<&str> = fmi3::model_description::terminals::<Plant>().iter().map(|t| t.name).collect();
    for loop_signal in ["pressure", "position", "pump_speed", "pump_speed_cmd"] {
        assert!(names.contains(&loop_signal), "{loop_signal} is not a terminal: {names:?}");
    }
}

/// fmpy and other importers resolve every FMI 3.0 symbol and refuse a binary that
/// lacks one: the built library must export all of `fmi3FunctionTypes.h`.
#[test]
fn the_shared_library_exports_every_fmi3_function() {
    // The test binary is target/<profile>/deps/<name>. `cargo test` builds the
    // library into deps/ (and copies it up only on `cargo build`), so the one beside
    // the test is the library of this very build.
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    let lib = dir.join(format!("{}fmu_plant_fmi3{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    // SAFETY: loading our own FMU library runs no initializers with preconditions.
    let library = unsafe { libloading::Library::new(&lib) }.unwrap_or_else(|e| panic!("{}: {e}", lib.display()));
    let missing: Vec<&str> = fmi3::types::FUNCTION_NAMES
        .iter()
        .filter(|name| unsafe { library.get::<*const ()>(name.as_bytes()) }.is_err())
        .copied()
        .collect();
    assert!(missing.is_empty(), "{} does not export {missing:?}", lib.display());
    assert_eq!(fmi3::types::FUNCTION_NAMES.len(), 75);
}
