//! An FMU without a binary for the platform the master runs on is refused with a
//! message that says which platforms it does have.

mod common;

use cosim::{Fmu, Platform};

use common::plant_fmu;

#[test]
fn an_fmu_without_our_platforms_binary_names_the_platforms_it_has() {
    let here = Platform::current().unwrap();
    let original = std::fs::read(plant_fmu()).unwrap();
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(original)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let stripped = dir.path().join("Elsewhere.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&stripped).unwrap());
    let ours = format!("binaries/{}/", here.folder);
    let mut others = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        if name.starts_with(&ours) {
            continue;
        }
        if let Some(platform) = name.strip_prefix("binaries/").and_then(|rest| rest.split('/').next()) {
            others.push(platform.to_owned());
        }
        out.start_file(&name, zip::write::SimpleFileOptions::default()).unwrap();
        std::io::copy(&mut entry, &mut out).unwrap();
    }
    out.finish().unwrap();
    // The packaged plant has binaries for more than one platform.
    assert!(!others.is_empty(), "{} ships only {}", plant_fmu().display(), here.folder);

    let err = format!("{:#}", Fmu::load(&stripped).unwrap_err());
    assert!(err.contains("Elsewhere.fmu") && err.contains(&format!("no binary for {}", here.folder)), "{err}");
    assert!(err.contains(&format!("binaries/{}/DieCushionPlant.{} is missing", here.folder, here.extension)), "{err}");
    for platform in &others {
        assert!(err.contains(platform.as_str()), "{err} does not name {platform}");
    }
}

#[test]
fn the_packaged_plant_loads_from_the_binary_of_this_platform() {
    let here = Platform::current().unwrap();
    let fmu = Fmu::load(plant_fmu()).unwrap();
    let binary = fmu.unpacked_dir().join("binaries").join(here.folder).join(format!("DieCushionPlant.{}", here.extension));
    assert!(binary.is_file(), "{}", binary.display());
    let mut plant = fmu.instantiate("plant").unwrap();
    plant.setup_experiment(None, 0.0, None).unwrap();
    plant.enter_initialization_mode().unwrap();
    plant.exit_initialization_mode().unwrap();
    plant.do_step(0.0, 1e-3).unwrap();
    // The plant starts in equilibrium at its initial pressure (10 bar by default).
    let pressure = plant.get_real_by_name("pressure").unwrap();
    assert!((pressure - 10.0).abs() < 0.5, "{pressure}");
}
