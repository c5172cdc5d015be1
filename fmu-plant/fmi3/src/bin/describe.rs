//! Writes this FMU's modelDescription.xml, documentation/index.html and
//! terminalsAndIcons/terminalsAndIcons.xml into a directory, for packaging:
//! `describe <dir>`.

fn main() -> std::io::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    fmi3::model_description::write_package_files::<fmu_plant_fmi3::Plant>(&dir)
}
