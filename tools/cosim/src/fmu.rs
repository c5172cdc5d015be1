//! Loading an FMU: unzip the archive, read its modelDescription.xml, and open its
//! Linux binary once. Instances share the loaded FMU through an `Arc`, so the shared
//! library and the unpacked files outlive every instance made from them.

use std::fmt::Write as _;
use std::fs::File;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};

use crate::ffi::{Binary, Functions};
use crate::instance::{FmiError, Instance, InstanceOptions};
use crate::model_description::ModelDescription;

/// A loaded FMU: cheap to clone, safe to share between threads.
#[derive(Clone, Debug)]
pub struct Fmu {
    shared: Arc<Shared>,
}

/// What an FMU's instances keep alive.
#[derive(Debug)]
pub(crate) struct Shared {
    // Field order is drop order: unload the library before deleting its file.
    pub(crate) binary: Binary,
    pub(crate) model: ModelDescription,
    pub(crate) resource_uri: String,
    pub(crate) path: PathBuf,
    pub(crate) dir: tempfile::TempDir,
}

impl Fmu {
    /// Unpack the .fmu at `path`, parse its model description, and open
    /// `binaries/linux64/<modelIdentifier>.so` with every FMI 2.0 function resolved.
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let file = File::open(path).with_context(|| format!("cannot open FMU {}", path.display()))?;
        let mut archive =
            zip::ZipArchive::new(file).with_context(|| format!("{} is not a zip archive", path.display()))?;
        let dir = tempfile::Builder::new()
            .prefix("cosim-fmu-")
            .tempdir()
            .context("cannot create a directory to unpack the FMU into")?;
        archive.extract(dir.path()).with_context(|| format!("cannot unpack {}", path.display()))?;

        let xml_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path)
            .with_context(|| format!("{} has no readable modelDescription.xml", path.display()))?;
        let model =
            ModelDescription::parse(&xml).with_context(|| format!("modelDescription.xml of {}", path.display()))?;

        let platform = platform_dir()?;
        let library =
            dir.path().join("binaries").join(platform).join(format!("{}.so", model.co_simulation.model_identifier));
        if !library.is_file() {
            bail!(
                "{} has no binary for this platform: binaries/{platform}/{}.so is missing",
                path.display(),
                model.co_simulation.model_identifier
            );
        }
        // SAFETY: the library is the binary an FMU archive names for this platform;
        // trusting it to be an FMI 2.0 binary is what importing an FMU means.
        let binary = unsafe { Binary::open(&library) }?;
        check_version(binary.functions(), path)?;

        // Pass a resources URI even when the archive has no resources folder: some
        // FMUs refuse a NULL location, and none may rely on its existence.
        let resource_uri = file_uri(&dir.path().join("resources"));
        Ok(Fmu { shared: Arc::new(Shared { binary, model, resource_uri, path: path.to_path_buf(), dir }) })
    }

    /// The parsed modelDescription.xml.
    pub fn model(&self) -> &ModelDescription {
        &self.shared.model
    }

    /// The .fmu file this was loaded from.
    pub fn path(&self) -> &Path {
        &self.shared.path
    }

    /// Where the archive was unpacked (deleted when the last user is dropped).
    pub fn unpacked_dir(&self) -> &Path {
        self.shared.dir.path()
    }

    /// The `fmuResourceLocation` passed to fmi2Instantiate.
    pub fn resource_uri(&self) -> &str {
        &self.shared.resource_uri
    }

    /// The resolved FMI function table, for calls this crate does not wrap.
    pub fn functions(&self) -> &Functions {
        self.shared.binary.functions()
    }

    /// Instantiate a Co-Simulation slave called `name` with default options.
    pub fn instantiate(&self, name: &str) -> Result<Instance, FmiError> {
        self.instantiate_with(name, &InstanceOptions::default())
    }

    /// Instantiate a Co-Simulation slave called `name`.
    pub fn instantiate_with(&self, name: &str, options: &InstanceOptions) -> Result<Instance, FmiError> {
        Instance::new(self.shared.clone(), name, options)
    }
}

/// The `binaries/` folder name for this machine.
fn platform_dir() -> Result<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Ok("linux64"),
        ("linux", "x86") => Ok("linux32"),
        (os, arch) => bail!("no FMI 2.0 platform folder is defined for {os}/{arch}"),
    }
}

fn check_version(functions: &Functions, path: &Path) -> Result<()> {
    // SAFETY: fmi2GetVersion takes no arguments and returns a static NUL-terminated string.
    let version = unsafe { (functions.get_version)() };
    if version.is_null() {
        bail!("{}: fmi2GetVersion returned NULL", path.display());
    }
    // SAFETY: non-null, and the standard makes it a NUL-terminated string.
    let version = unsafe { std::ffi::CStr::from_ptr(version) }.to_string_lossy();
    if version != "2.0" {
        bail!("{}: fmi2GetVersion returned \"{version}\", expected \"2.0\"", path.display());
    }
    Ok(())
}

/// A `file:///…` URI for an absolute local path, percent-encoding every byte outside
/// RFC 3986's unreserved set (so spaces become `%20`).
pub fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut uri = String::from("file://");
    for &b in absolute.as_os_str().as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(b as char);
        } else {
            // Writing to a String cannot fail.
            let _ = write!(uri, "%{b:02X}");
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_absolute_and_percent_encoded() {
        assert_eq!(file_uri(Path::new("/tmp/a b/résources")), "file:///tmp/a%20b/r%C3%A9sources");
        assert_eq!(file_uri(Path::new("/x/y_z-1.0~")), "file:///x/y_z-1.0~");
        assert!(file_uri(Path::new("rel")).starts_with("file:///"));
    }

    #[test]
    fn a_missing_file_names_the_path() {
        let err = Fmu::load("/nonexistent/X.fmu").unwrap_err();
        assert!(format!("{err:#}").contains("/nonexistent/X.fmu"));
    }
}
