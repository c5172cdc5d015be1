//! The FMI 3.0 archives under our master: the same experiments run with the FMI 3.0
//! pair (`target/fmu/fmi3/`) give the same results as with the FMI 2.0 pair, bit for
//! bit. Both shells wrap the same model code, the master's loop is the same, and every
//! value crosses the interface as the same f64 (Float64 is FMI 2.0's Real, Int32 its
//! Integer), so any difference at all would be a fault of one of the two layers.

mod common;

use std::path::PathBuf;

use cosim::{Fmu, LoadOptions, RunOptions, SimulationResult, System};

use common::{experiment, fmu_dir, plant_fmu};

/// The folder of the FMI 3.0 archives.
fn fmu3_dir() -> PathBuf {
    fmu_dir().join("fmi3")
}

/// `experiment` run to its own stop time with the FMUs of `dir`, recording every output.
fn run(name: &str, dir: PathBuf) -> SimulationResult {
    let options = LoadOptions { fmu_dirs: vec![dir.clone()], ..LoadOptions::default() };
    let mut system = System::from_ssp_with(experiment(name), &options)
        .unwrap_or_else(|e| panic!("{name} with the FMUs of {}: {e:#}", dir.display()));
    system.run(&RunOptions::default()).unwrap_or_else(|e| panic!("{name} with the FMUs of {}: {e:#}", dir.display()))
}

/// Fails, naming the first differing signal and sample, unless both results have the
/// same columns and bit-identical values.
fn assert_bit_identical(name: &str, fmi2: &SimulationResult, fmi3: &SimulationResult, rows: usize) {
    assert_eq!(fmi2.names(), fmi3.names(), "{name}: the recorded signals differ");
    assert_eq!(fmi2.rows.len(), rows, "{name}: rows of the FMI 2.0 run");
    assert_eq!(fmi3.rows.len(), rows, "{name}: rows of the FMI 3.0 run");
    // The runs must have moved: a result of constants would pass trivially.
    let pressure = fmi2.column("plant.pressure").expect("the plant's pressure is recorded");
    assert!(pressure.iter().any(|p| (p - pressure[0]).abs() > 1.0), "{name}: the pressure never moved");
    let names = fmi2.names();
    for (i, (a, b)) in fmi2.rows.iter().zip(&fmi3.rows).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{name}: {} at row {i} is {x:e} with FMI 2.0 and {y:e} with FMI 3.0",
                names[c]
            );
        }
    }
}

#[test]
fn the_fmi3_archives_are_fmi3() {
    plant_fmu();
    for id in ["DieCushionPlant", "DieCushionController"] {
        let fmu = Fmu::load(fmu3_dir().join(format!("{id}.fmu"))).unwrap();
        assert_eq!(fmu.model().fmi_version, "3.0", "{id}");
        assert!(fmu.functions().is_none(), "{id}: an FMI 3.0 FMU has no FMI 2.0 table");
        let fmi2 = Fmu::load(fmu_dir().join(format!("{id}.fmu"))).unwrap();
        assert_eq!(fmi2.model().fmi_version, "2.0", "{id}");
        // The scalar variables are the same ones, under the same names.
        let scalar_names = |f: &Fmu| f.model().variables.iter().map(|v| v.name.clone()).collect::<Vec<_>>();
        let fmi3_names = scalar_names(&fmu);
        for v in &fmi2.model().variables {
            let known = fmi3_names.contains(&v.name) || fmu.model().unsupported.iter().any(|(n, _)| n == &v.name);
            // The profile's 8 + 8 scalars are two arrays in FMI 3.0.
            assert!(known || v.name.starts_with("profile_"), "{id}: {} is missing from FMI 3.0", v.name);
        }
    }
}

#[test]
fn e1_with_the_fmi3_pair_is_bit_identical_to_the_fmi2_pair() {
    plant_fmu();
    // 3 s at 1 ms, and the initial row.
    assert_bit_identical("E1", &run("E1", fmu_dir()), &run("E1", fmu3_dir()), 3001);
}

#[test]
fn e2_with_the_fmi3_pair_is_bit_identical_to_the_fmi2_pair() {
    plant_fmu();
    assert_bit_identical("E2", &run("E2", fmu_dir()), &run("E2", fmu3_dir()), 2501);
}

#[test]
fn the_crank_scenario_with_the_fmi3_pair_is_bit_identical_to_the_fmi2_pair() {
    plant_fmu();
    let fmi2 = run("crank", fmu_dir());
    let rows = fmi2.rows.len();
    assert!(rows > 1000, "crank: {rows} rows");
    assert_bit_identical("crank", &fmi2, &run("crank", fmu3_dir()), rows);
}

#[test]
fn an_fmi3_array_is_refused_by_name_not_as_unknown() {
    plant_fmu();
    let controller = Fmu::load(fmu3_dir().join("DieCushionController.fmu")).unwrap();
    let Some((array, why)) = controller.model().unsupported.iter().find(|(n, _)| n == "profile_stroke") else {
        panic!("the FMI 3.0 controller has no profile_stroke array: {:?}", controller.model().unsupported);
    };
    assert!(why.contains("Float64 array"), "{array}: {why}");
    let mut instance = controller.instantiate("c").unwrap();
    let e = instance.get("profile_stroke").unwrap_err().to_string();
    assert!(e.contains("profile_stroke\" is an FMI 3.0 Float64 array"), "{e}");
}
