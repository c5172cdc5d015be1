//! Loading an FMU: unzip the archive, read its modelDescription.xml, and open the
//! binary of the platform this program runs on once: for FMI 2.0
//! `binaries/linux64/*.so`, `binaries/win64/*.dll`, `binaries/darwin64/*.dylib`; for
//! FMI 3.0 the platform tuple's folder (`binaries/x86_64-linux/*.so`,
//! `binaries/aarch64-linux/*.so`, `binaries/x86_64-windows/*.dll`,
//! `binaries/aarch64-darwin/*.dylib`, …). Instances (made in
//! `instance.rs`) each hold a clone of the [`Fmu`], which shares the loaded FMU
//! through an `Arc`, so the shared library and the unpacked files outlive every
//! instance made from them.

use std::fmt::Write as _;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};

use crate::ffi::{Api, Binary, Functions, Version};
use crate::model_description::ModelDescription;

/// A loaded FMU: cheap to clone, safe to share between threads.
#[derive(Clone, Debug)]
pub struct Fmu {
    shared: Arc<Shared>,
}

/// What an FMU's instances keep alive (each holds an `Fmu`).
#[derive(Debug)]
struct Shared {
    // Field order is drop order: unload the library before deleting its file.
    binary: Binary,
    model: ModelDescription,
    resource_uri: String,
    path: PathBuf,
    dir: tempfile::TempDir,
}

impl Fmu {
    /// Unpack the .fmu at `path`, parse its model description, and open this
    /// platform's binary, `binaries/<platform>/<modelIdentifier>.<so|dll|dylib>`, with
    /// the functions of the FMI version its model description declares resolved.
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

        let version = if model.is_fmi3() { Version::Fmi3 } else { Version::Fmi2 };
        let platform = match version {
            Version::Fmi2 => Platform::current()?,
            Version::Fmi3 => Platform::current3()?,
        };
        let library = binary_path(dir.path(), &model.co_simulation.model_identifier, platform)
            .map_err(|why| anyhow::anyhow!("{} {why}", path.display()))?;
        // SAFETY: the library is the binary an FMU archive names for this platform;
        // trusting it to be a binary of the FMI version its model description declares
        // is what importing an FMU means.
        let binary = unsafe { Binary::open(&library, version) }?;
        check_version(binary.api(), path)?;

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

    /// The `resourcePath` passed to fmi3InstantiateCoSimulation: the resources
    /// folder as an absolute path with a trailing separator, as FMI 3.0 asks.
    pub fn resource_path(&self) -> String {
        let mut path = std::path::absolute(self.shared.dir.path().join("resources"))
            .unwrap_or_else(|_| self.shared.dir.path().join("resources"))
            .to_string_lossy()
            .into_owned();
        path.push(std::path::MAIN_SEPARATOR);
        path
    }

    /// The resolved function table of either version.
    pub fn api(&self) -> &Api {
        self.shared.binary.api()
    }

    /// The resolved FMI 2.0 function table, for calls this crate does not wrap;
    /// `None` for an FMI 3.0 FMU.
    pub fn functions(&self) -> Option<&Functions> {
        match self.api() {
            Api::Fmi2(f) => Some(f),
            Api::Fmi3(_) => None,
        }
    }
}

/// An FMI 2.0 platform: where in `binaries/` its shared library sits, and how that
/// library's name ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The folder under `binaries/`: `linux64`, `win64`, `darwin64`, …
    pub folder: &'static str,
    /// The file name extension of the shared library, without the dot.
    pub extension: &'static str,
}

impl Platform {
    /// The platform this program runs on.
    pub fn current() -> Result<Platform> {
        Platform::of(std::env::consts::OS, std::env::consts::ARCH)
    }

    /// The platform of an operating system and architecture, as Rust names them in
    /// `std::env::consts`.
    pub fn of(os: &str, arch: &str) -> Result<Platform> {
        let (folder, extension) = match (os, arch) {
            ("linux", "x86_64") => ("linux64", "so"),
            ("linux", "x86") => ("linux32", "so"),
            ("windows", "x86_64") => ("win64", "dll"),
            ("windows", "x86") => ("win32", "dll"),
            // FMI 2.0 names one 64-bit macOS platform; importers look there for the
            // binary on Apple silicon too (a universal or arm64 dylib).
            ("macos", "x86_64" | "aarch64") => ("darwin64", "dylib"),
            (os, arch) => bail!("no FMI 2.0 platform folder is defined for {os}/{arch}"),
        };
        Ok(Platform { folder, extension })
    }

    /// The FMI 3.0 platform this program runs on.
    pub fn current3() -> Result<Platform> {
        Platform::of3(std::env::consts::OS, std::env::consts::ARCH)
    }

    /// The FMI 3.0 platform (`<arch>-<os>` tuple) of an operating system and
    /// architecture, as Rust names them.
    pub fn of3(os: &str, arch: &str) -> Result<Platform> {
        let (folder, extension) = match (os, arch) {
            ("linux", "x86_64") => ("x86_64-linux", "so"),
            ("linux", "aarch64") => ("aarch64-linux", "so"),
            ("linux", "x86") => ("x86-linux", "so"),
            ("windows", "x86_64") => ("x86_64-windows", "dll"),
            ("windows", "x86") => ("x86-windows", "dll"),
            ("windows", "aarch64") => ("aarch64-windows", "dll"),
            ("macos", "x86_64") => ("x86_64-darwin", "dylib"),
            ("macos", "aarch64") => ("aarch64-darwin", "dylib"),
            (os, arch) => bail!("no FMI 3.0 platform tuple is defined for {os}/{arch}"),
        };
        Ok(Platform { folder, extension })
    }
}

/// The binary of `platform` in an unpacked FMU, or why there is none: the message
/// names the file looked for and the platforms the FMU does have binaries for.
fn binary_path(unpacked: &Path, model_identifier: &str, platform: Platform) -> Result<PathBuf, String> {
    let relative = format!("binaries/{}/{model_identifier}.{}", platform.folder, platform.extension);
    let library = unpacked.join(&relative);
    if library.is_file() {
        return Ok(library);
    }
    let mut present: Vec<String> = std::fs::read_dir(unpacked.join("binaries"))
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .filter(|e| e.path().is_dir())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    present.sort();
    let has = if present.is_empty() {
        "it has no binaries at all".to_owned()
    } else {
        format!("it has binaries for {}", present.join(", "))
    };
    Err(format!(
        "has no binary for {}, the platform this program runs on ({relative} is missing); {has}",
        platform.folder
    ))
}

fn check_version(api: &Api, path: &Path) -> Result<()> {
    // SAFETY: fmiXGetVersion takes no arguments and returns a static NUL-terminated string.
    let (function, version) = match api {
        Api::Fmi2(f) => ("fmi2GetVersion", unsafe { (f.get_version)() }),
        Api::Fmi3(f) => ("fmi3GetVersion", unsafe { (f.get_version)() }),
    };
    if version.is_null() {
        bail!("{}: {function} returned NULL", path.display());
    }
    // SAFETY: non-null, and the standard makes it a NUL-terminated string.
    let version = unsafe { std::ffi::CStr::from_ptr(version) }.to_string_lossy();
    let expected = match api {
        Api::Fmi2(_) => version == "2.0",
        // "3.0", or a later 3.x release with the same ABI.
        Api::Fmi3(_) => version.starts_with("3."),
    };
    if !expected {
        let wanted = if matches!(api, Api::Fmi2(_)) { "2.0" } else { "3.x" };
        bail!("{}: {function} returned \"{version}\", expected \"{wanted}\"", path.display());
    }
    Ok(())
}

/// A `file:///…` URI for an absolute local path, percent-encoding every byte outside
/// RFC 3986's unreserved set (so spaces become `%20`). On Windows, `C:\x\y` becomes
/// `file:///C:/x/y` and a share `\\server\x` becomes `file://server/x`.
pub fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    #[cfg(unix)]
    let uri = {
        use std::os::unix::ffi::OsStrExt;
        uri_of(absolute.as_os_str().as_bytes(), false)
    };
    // Windows paths are UTF-16 and may hold unpaired surrogates, which no URI can
    // spell: those become U+FFFD (temporary folders never have them).
    #[cfg(not(unix))]
    let uri = uri_of(absolute.to_string_lossy().as_bytes(), cfg!(windows));
    uri
}

/// The URI of an absolute path given as bytes, spelled the Windows way if `windows`.
fn uri_of(path: &[u8], windows: bool) -> String {
    let mut uri = String::from("file://");
    let mut path = path.to_vec();
    if windows {
        for b in &mut path {
            if *b == b'\\' {
                *b = b'/';
            }
        }
        // A verbatim path (`//?/C:/…`, `//?/UNC/server/…`) names the same file as
        // the plain spelling.
        if let Some(rest) = path.strip_prefix(b"//?/UNC/") {
            path = [b"//".as_slice(), rest].concat();
        } else if let Some(rest) = path.strip_prefix(b"//?/") {
            path = rest.to_vec();
        }
        if let Some(share) = path.strip_prefix(b"//") {
            // The server becomes the URI's authority.
            path = share.to_vec();
        } else if path.len() >= 2 && path[0].is_ascii_alphabetic() && path[1] == b':' {
            // `file:///C:/…`: an empty authority, then the drive; its colon stays.
            uri.push('/');
            uri.push(path[0] as char);
            uri.push(':');
            path.drain(..2);
        }
    }
    for &b in &path {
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
    fn windows_paths_become_drive_letter_and_share_uris() {
        assert_eq!(uri_of(br"C:\x\a b\resources", true), "file:///C:/x/a%20b/resources");
        assert_eq!(uri_of(br"\\?\D:\x", true), "file:///D:/x");
        assert_eq!(uri_of(br"\\server\share\x", true), "file://server/share/x");
        assert_eq!(uri_of(br"\\?\UNC\server\share\x", true), "file://server/share/x");
        // The same bytes on Unix are a file name with backslashes and a colon in it.
        assert_eq!(uri_of(br"/C:\x", false), "file:///C%3A%5Cx");
    }

    #[test]
    fn the_platforms_the_tools_run_on_have_their_folder_and_suffix() {
        let cases = [
            (("linux", "x86_64"), ("linux64", "so")),
            (("windows", "x86_64"), ("win64", "dll")),
            (("windows", "x86"), ("win32", "dll")),
            (("macos", "x86_64"), ("darwin64", "dylib")),
            (("macos", "aarch64"), ("darwin64", "dylib")),
        ];
        for ((os, arch), (folder, extension)) in cases {
            assert_eq!(Platform::of(os, arch).unwrap(), Platform { folder, extension }, "{os}/{arch}");
        }
        let tuples = [
            (("linux", "x86_64"), "x86_64-linux"),
            (("linux", "aarch64"), "aarch64-linux"),
            (("windows", "x86_64"), "x86_64-windows"),
            (("macos", "x86_64"), "x86_64-darwin"),
            (("macos", "aarch64"), "aarch64-darwin"),
        ];
        for ((os, arch), folder) in tuples {
            assert_eq!(Platform::of3(os, arch).unwrap().folder, folder, "{os}/{arch}");
        }
        assert!(Platform::of("linux", "aarch64").unwrap_err().to_string().contains("no FMI 2.0 platform folder"));
        let err = Platform::of("freebsd", "riscv64").unwrap_err().to_string();
        assert!(err.contains("freebsd/riscv64"), "{err}");
        let here = Platform::current().unwrap();
        assert_eq!(
            here.extension,
            if cfg!(windows) {
                "dll"
            } else if cfg!(target_os = "macos") {
                "dylib"
            } else {
                "so"
            }
        );
    }

    #[test]
    fn a_missing_platform_binary_names_the_platforms_the_fmu_has() {
        let dir = tempfile::tempdir().unwrap();
        let win64 = Platform::of("windows", "x86_64").unwrap();
        let linux64 = Platform::of("linux", "x86_64").unwrap();
        let why = binary_path(dir.path(), "M", linux64).unwrap_err();
        assert!(why.contains("binaries/linux64/M.so is missing") && why.contains("no binaries at all"), "{why}");

        for folder in ["win64", "darwin64"] {
            std::fs::create_dir_all(dir.path().join("binaries").join(folder)).unwrap();
        }
        std::fs::write(dir.path().join("binaries/win64/M.dll"), b"").unwrap();
        let why = binary_path(dir.path(), "M", linux64).unwrap_err();
        assert!(why.contains("no binary for linux64"), "{why}");
        assert!(why.contains("it has binaries for darwin64, win64"), "{why}");
        assert_eq!(binary_path(dir.path(), "M", win64).unwrap(), dir.path().join("binaries/win64/M.dll"));
        // The model identifier must match too.
        assert!(binary_path(dir.path(), "Other", win64).unwrap_err().contains("binaries/win64/Other.dll is missing"));
    }

    #[test]
    fn a_missing_file_names_the_path() {
        let err = Fmu::load("/nonexistent/X.fmu").unwrap_err();
        assert!(format!("{err:#}").contains("/nonexistent/X.fmu"));
    }
}
