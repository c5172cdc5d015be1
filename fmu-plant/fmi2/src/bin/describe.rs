//! Writes this FMU's modelDescription.xml and documentation/index.html into a
//! directory, for packaging: `describe <dir>`.

fn main() -> std::io::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    fmi2::model_description::write_package_files::<fmu_plant::DieCushionPlant>(&dir)
}
