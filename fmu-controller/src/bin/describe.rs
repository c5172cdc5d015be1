//! Writes this FMU's modelDescription.xml and documentation/index.html into a
//! directory, for packaging: `describe <dir>`.

fn main() -> std::io::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(dir.join("documentation"))?;
    std::fs::write(dir.join("modelDescription.xml"), fmu_controller::model_description())?;
    std::fs::write(dir.join("documentation").join("index.html"), fmu_controller::documentation())
}
