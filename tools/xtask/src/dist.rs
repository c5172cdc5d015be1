//! Build the FMUs in release and package each into `target/fmu/<modelIdentifier>.fmu`.

use std::fs;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use zip::write::SimpleFileOptions;

use crate::{FMUS, Fmu, cargo, root, exec};

/// Where the packaged FMUs go.
pub fn fmu_dir() -> PathBuf {
    root().join("target").join("fmu")
}

/// Build and package every FMU; returns the archive paths.
pub fn run() -> Result<Vec<PathBuf>> {
    let mut build = cargo();
    build.args(["build", "--release", "--quiet"]);
    for fmu in FMUS {
        build.args(["--package", fmu.package]);
    }
    exec(&mut build)?;
    fs::create_dir_all(fmu_dir())?;
    let archives = FMUS.iter().map(package).collect::<Result<Vec<_>>>()?;
    for a in &archives {
        println!("packaged {}", a.display());
    }
    Ok(archives)
}

/// The generated modelDescription and documentation of one FMU, in a scratch dir.
pub fn describe(fmu: &Fmu) -> Result<PathBuf> {
    let release = root().join("target").join("release");
    let scratch = root().join("target").join("fmu-staging").join(fmu.model_identifier);
    fs::create_dir_all(&scratch)?;
    exec(std::process::Command::new(release.join(fmu.describe_bin)).arg(&scratch))?;
    Ok(scratch)
}

fn package(fmu: &Fmu) -> Result<PathBuf> {
    let release = root().join("target").join("release");
    let staging = describe(fmu)?;
    let library = release.join(format!("lib{}.so", fmu.lib));
    let archive = fmu_dir().join(format!("{}.fmu", fmu.model_identifier));
    let entries = [
        ("modelDescription.xml".to_owned(), staging.join("modelDescription.xml")),
        ("documentation/index.html".to_owned(), staging.join("documentation").join("index.html")),
        (format!("binaries/linux64/{}.so", fmu.model_identifier), library),
    ];
    let file = fs::File::create(&archive).with_context(|| format!("creating {}", archive.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    for (name, path) in entries {
        let bytes = fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        // The binary is stored, not deflated: inflating it was most of the time an
        // importer takes to load the FMU (≈ 3 ms for the controller's 1.1 MB), and
        // loading happens for every run of a tuning generation; the archive grows by
        // about 0.9 MB.
        let options = if name.ends_with(".so") {
            options.compression_method(zip::CompressionMethod::Stored).unix_permissions(0o755)
        } else {
            options.unix_permissions(0o644)
        };
        zip.start_file(name, options)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()?;
    Ok(archive)
}
