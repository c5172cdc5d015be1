//! Build the FMUs in release and package each twice: an FMI 2.0 archive
//! `target/fmu/<modelIdentifier>.fmu` and an FMI 3.0 archive
//! `target/fmu/fmi3/<modelIdentifier>.fmu`.
//!
//! The FMI 2.0 archives hold one binary per platform the standard names:
//!
//! - `binaries/linux64/<id>.so`, linked by zig against glibc 2.17 so that it loads on
//!   RHEL 8, SLES 15, Ubuntu 20.04 and every newer Linux (`cross.rs`);
//! - `binaries/win64/<id>.dll`, cross-built with MinGW-w64 (`cross.rs`);
//! - `binaries/darwin64/<id>.dylib`, one universal file with an Intel and an Apple
//!   silicon slice, linked by zig (`cross.rs`, `macho.rs`).
//!
//! FMI 2.0 names no folder for 64-bit ARM Linux, and fmpy (on such a machine) looks in
//! `binaries/linux64`, which holds the x86-64 library: so the aarch64-linux build ships
//! in the FMI 3.0 archives alone, whose platform tuples tell the two apart:
//! `binaries/{x86_64-linux,aarch64-linux,x86_64-windows,x86_64-darwin,aarch64-darwin}/`,
//! one thin binary each. They also carry `terminalsAndIcons/terminalsAndIcons.xml`
//! and whatever else the FMI 3.0 describe programs write.
//!
//! The cross builds install their tools when missing. When one cannot (no network,
//! not root, no apt), `dist` says so and packages what it could: linux64 linked
//! against this machine's glibc, or no win64, darwin64 or aarch64-linux. `--host-only`
//! skips them on purpose, for quick iterations and for `demo`, whose experiments load
//! the host's binaries alone (both archive versions are still written: the host's
//! FMI 3.0 libraries cost one more link each). `cargo xtask test` requires them all.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use zip::write::SimpleFileOptions;

use crate::binaries::{FMI2_EXPORTS, FMI3_EXPORTS, Machine, check_linux, check_windows_imports};
use crate::cross::{Aarch64Linux, Darwin, Windows, Zig, darwin_target_dir};
use crate::macho;
use crate::{FMUS, FMUS3, Fmu, cargo, exec, root};

/// Where the packaged FMI 2.0 FMUs go.
pub fn fmu_dir() -> PathBuf {
    root().join("target").join("fmu")
}

/// Where the packaged FMI 3.0 FMUs go.
pub fn fmu3_dir() -> PathBuf {
    fmu_dir().join("fmi3")
}

/// Which binaries to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Only the host build: linux64 linked against this machine's glibc, no cross builds.
    pub host_only: bool,
    /// Fail, instead of packaging without it, when a cross build is not possible.
    pub every_platform: bool,
}

/// The folders holding each platform's freshly built libraries (linux64's also holds
/// the describe programs).
struct Built {
    linux64: PathBuf,
    /// Whether the linux64 libraries were linked against the glibc 2.17 baseline.
    linux64_baseline: bool,
    win64: Option<PathBuf>,
    /// The universal darwin64 libraries, named `<id>.dylib`, and beside them the thin
    /// ones `x86_64-darwin/<id>.dylib` and `aarch64-darwin/<id>.dylib`.
    darwin64: Option<PathBuf>,
    /// The aarch64-linux libraries (FMI 3.0 only).
    aarch64_linux: Option<PathBuf>,
}

/// Every package whose libraries and describe programs are built.
fn packages() -> Vec<&'static str> {
    FMUS.iter().chain(FMUS3).map(|f| f.package).collect()
}

/// Build and package every FMU; returns the archive paths (FMI 2.0, then FMI 3.0).
pub fn run(options: Options) -> Result<Vec<PathBuf>> {
    let built = if options.host_only {
        note(
            "--host-only: the linux64 binaries are linked against this machine's glibc, not the 2.17 baseline, and no win64, darwin64 or aarch64-linux binaries are built",
        );
        Built { linux64: build_host()?, linux64_baseline: false, win64: None, darwin64: None, aarch64_linux: None }
    } else {
        // The zig build gives the describe programs too, so that a full build
        // compiles the FMU crates for Linux once.
        let (linux64, linux64_baseline) = match build_linux64() {
            Ok(dir) => (dir, true),
            Err(e) if !options.every_platform => {
                note(&format!(
                    "no glibc 2.17 build ({e:#}): the linux64 binaries are linked against this machine's glibc and may not load on older systems"
                ));
                (build_host()?, false)
            }
            Err(e) => return Err(e.context("building the linux64 binaries against glibc 2.17")),
        };
        let win64 = optional(build_win64(), options, "win64", "Windows")?;
        let darwin64 = optional(build_darwin64(), options, "darwin64", "macOS")?;
        let aarch64_linux = optional(build_aarch64_linux(), options, "aarch64-linux", "64-bit ARM Linux")?;
        Built { linux64, linux64_baseline, win64, darwin64, aarch64_linux }
    };
    fs::create_dir_all(fmu3_dir())?;
    let mut archives = FMUS.iter().map(|fmu| package(fmu, &built)).collect::<Result<Vec<_>>>()?;
    archives.extend(FMUS3.iter().map(|fmu| package3(fmu, &built)).collect::<Result<Vec<_>>>()?);
    let linux = if built.linux64_baseline { "glibc ≥ 2.17" } else { "this machine's glibc" };
    let mut fmi2 = vec![format!("linux64 ({linux})")];
    let mut fmi3 = vec![format!("x86_64-linux ({linux})")];
    if built.win64.is_some() {
        fmi2.push("win64".into());
        fmi3.push("x86_64-windows".into());
    }
    if built.darwin64.is_some() {
        fmi2.push("darwin64 (x86_64 + arm64)".into());
        fmi3.extend(["x86_64-darwin".into(), "aarch64-darwin".into()]);
    }
    if built.aarch64_linux.is_some() {
        fmi3.push("aarch64-linux (glibc ≥ 2.17)".into());
    }
    for a in &archives {
        let platforms = if a.starts_with(fmu3_dir()) { fmi3.join(", ") } else { fmi2.join(", ") };
        println!("packaged {} [{platforms}]", a.display());
    }
    Ok(archives)
}

/// A cross build's folder; when it failed, a note and `None`, unless every platform is required.
fn optional(built: Result<PathBuf>, options: Options, platform: &str, system: &str) -> Result<Option<PathBuf>> {
    match built {
        Ok(dir) => Ok(Some(dir)),
        Err(e) if !options.every_platform => {
            note(&format!("no {platform} build ({e:#}): the FMUs ship no {system} binaries"));
            Ok(None)
        }
        Err(e) => Err(e.context(format!("building the {platform} binaries"))),
    }
}

/// The FMU packages built for this machine alone; returns `target/release`.
fn build_host() -> Result<PathBuf> {
    let mut build = cargo();
    build.args(["build", "--release", "--quiet"]);
    for p in packages() {
        build.args(["--package", p]);
    }
    exec(&mut build)?;
    Ok(root().join("target").join("release"))
}

/// A difference from the full build, printed so that it is never silent.
fn note(message: &str) {
    eprintln!("xtask dist: note: {message}");
}

/// The FMI functions the binary of an FMU of this version must export.
fn exports_of(fmu: &Fmu) -> &'static [&'static str] {
    if FMUS3.iter().any(|f| f.package == fmu.package) { FMI3_EXPORTS } else { FMI2_EXPORTS }
}

/// The zig build of the FMU packages, each library checked (machine, glibc baseline, exports).
fn build_linux64() -> Result<PathBuf> {
    let started = Instant::now();
    let zig = Zig::ensure()?;
    let dir = zig.build(&packages())?;
    for fmu in FMUS.iter().chain(FMUS3) {
        let library = dir.join(format!("lib{}.so", fmu.lib));
        let summary = check_linux(&read(&library)?, Machine::X86_64, exports_of(fmu))
            .with_context(|| library.display().to_string())?;
        println!("xtask dist: {}: {summary}", library.display());
    }
    println!("xtask dist: linux64 against glibc 2.17 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The aarch64-linux build of the FMI 3.0 libraries, checked as the x86-64 ones are.
fn build_aarch64_linux() -> Result<PathBuf> {
    let started = Instant::now();
    let arm = Aarch64Linux::ensure()?;
    println!("xtask dist: building aarch64-linux binaries ({})", arm.describe());
    let mut what = vec!["--lib"];
    for fmu in FMUS3 {
        what.extend(["--package", fmu.package]);
    }
    let dir = arm.build(&what)?;
    for fmu in FMUS3 {
        let library = dir.join(format!("lib{}.so", fmu.lib));
        let summary = check_linux(&read(&library)?, Machine::Aarch64, FMI3_EXPORTS)
            .with_context(|| library.display().to_string())?;
        println!("xtask dist: {}: {summary}", library.display());
    }
    println!("xtask dist: aarch64-linux against glibc 2.17 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The Windows build of the FMU libraries, each checked to import system DLLs only.
fn build_win64() -> Result<PathBuf> {
    let started = Instant::now();
    let windows = Windows::ensure()?;
    println!("xtask dist: building win64 binaries ({})", windows.describe());
    let mut what = vec!["--lib"];
    for p in packages() {
        what.extend(["--package", p]);
    }
    let dir = windows.build(&what)?;
    for fmu in FMUS.iter().chain(FMUS3) {
        let library = dir.join(format!("{}.dll", fmu.lib));
        let bytes = read(&library)?;
        check_windows_imports(&bytes).with_context(|| library.display().to_string())?;
    }
    println!("xtask dist: win64 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The darwin libraries: for FMI 2.0 both slices of each FMU's joined into one
/// universal file, for FMI 3.0 the two thin files, all checked as macOS would load them.
fn build_darwin64() -> Result<PathBuf> {
    let started = Instant::now();
    let darwin = Darwin::ensure()?;
    println!("xtask dist: building darwin64 binaries ({})", darwin.describe());
    let dir = darwin_target_dir().join("universal");
    fs::create_dir_all(&dir)?;
    for fmu in FMUS {
        let slices = darwin.build(fmu.package, fmu.lib, fmu.model_identifier)?;
        let thin = slices.iter().map(|p| read(p)).collect::<Result<Vec<_>>>()?;
        let library = dir.join(format!("{}.dylib", fmu.model_identifier));
        let universal = macho::universal(&thin)?;
        let summary = macho::check_darwin64(&universal).with_context(|| library.display().to_string())?;
        fs::write(&library, universal).with_context(|| format!("writing {}", library.display()))?;
        println!("xtask dist: {}: {summary}", library.display());
    }
    for fmu in FMUS3 {
        let slices = darwin.build(fmu.package, fmu.lib, fmu.model_identifier)?;
        for (slice, tuple) in slices.iter().zip(DARWIN_TUPLES) {
            let bytes = read(slice)?;
            let summary = macho::check_thin(&bytes, tuple).with_context(|| slice.display().to_string())?;
            let library = dir.join(tuple).join(format!("{}.dylib", fmu.model_identifier));
            fs::create_dir_all(dir.join(tuple))?;
            fs::write(&library, bytes).with_context(|| format!("writing {}", library.display()))?;
            println!("xtask dist: {}: {summary}", library.display());
        }
    }
    println!("xtask dist: darwin in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The FMI 3.0 platform tuples of [`crate::cross::DARWIN_TARGETS`], in that order.
pub const DARWIN_TUPLES: [&str; 2] = ["x86_64-darwin", "aarch64-darwin"];

/// The generated modelDescription and documentation of one FMU, in a scratch dir,
/// written by its describe program in the folder `programs`.
pub fn describe(fmu: &Fmu, programs: &Path) -> Result<PathBuf> {
    let scratch = root().join("target").join("fmu-staging").join(fmu.package);
    // Emptied first: every file in it goes into the archive.
    if scratch.exists() {
        fs::remove_dir_all(&scratch).with_context(|| format!("emptying {}", scratch.display()))?;
    }
    fs::create_dir_all(&scratch)?;
    exec(std::process::Command::new(programs.join(fmu.describe_bin)).arg(&scratch))?;
    Ok(scratch)
}

/// The FMI 2.0 archive of one FMU.
fn package(fmu: &Fmu, built: &Built) -> Result<PathBuf> {
    let staging = describe(fmu, &built.linux64)?;
    let archive = fmu_dir().join(format!("{}.fmu", fmu.model_identifier));
    let id = fmu.model_identifier;
    let mut entries: Vec<(String, PathBuf)> = vec![
        ("modelDescription.xml".to_owned(), staging.join("modelDescription.xml")),
        ("documentation/index.html".to_owned(), staging.join("documentation").join("index.html")),
        (format!("binaries/linux64/{id}.so"), built.linux64.join(format!("lib{}.so", fmu.lib))),
    ];
    if let Some(win64) = &built.win64 {
        entries.push((format!("binaries/win64/{id}.dll"), win64.join(format!("{}.dll", fmu.lib))));
    }
    if let Some(darwin64) = &built.darwin64 {
        entries.push((format!("binaries/darwin64/{id}.dylib"), darwin64.join(format!("{id}.dylib"))));
    }
    write_zip(&archive, entries)
}

/// The FMI 3.0 archive of one FMU: every file its describe program writes
/// (modelDescription.xml, documentation/, terminalsAndIcons/), and one thin binary
/// per platform tuple.
fn package3(fmu: &Fmu, built: &Built) -> Result<PathBuf> {
    let staging = describe(fmu, &built.linux64)?;
    let archive = fmu3_dir().join(format!("{}.fmu", fmu.model_identifier));
    let id = fmu.model_identifier;
    let mut entries = files_under(&staging)?;
    for required in ["modelDescription.xml", "terminalsAndIcons/terminalsAndIcons.xml"] {
        if !entries.iter().any(|(name, _)| name == required) {
            bail!("{} wrote no {required} into {}", fmu.describe_bin, staging.display());
        }
    }
    if !entries.iter().any(|(name, _)| name.starts_with("documentation/")) {
        bail!("{} wrote no documentation/ into {}", fmu.describe_bin, staging.display());
    }
    entries.push((format!("binaries/x86_64-linux/{id}.so"), built.linux64.join(format!("lib{}.so", fmu.lib))));
    if let Some(arm) = &built.aarch64_linux {
        entries.push((format!("binaries/aarch64-linux/{id}.so"), arm.join(format!("lib{}.so", fmu.lib))));
    }
    if let Some(win64) = &built.win64 {
        entries.push((format!("binaries/x86_64-windows/{id}.dll"), win64.join(format!("{}.dll", fmu.lib))));
    }
    if let Some(darwin) = &built.darwin64 {
        for tuple in DARWIN_TUPLES {
            entries.push((format!("binaries/{tuple}/{id}.dylib"), darwin.join(tuple).join(format!("{id}.dylib"))));
        }
    }
    write_zip(&archive, entries)
}

/// Every file under `dir`, as (archive name with `/` separators, path), sorted by name.
fn files_under(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut found = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        for entry in fs::read_dir(&folder).with_context(|| format!("listing {}", folder.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
            } else {
                let relative =
                    path.strip_prefix(dir)?.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>();
                found.push((relative.join("/"), path));
            }
        }
    }
    found.sort();
    Ok(found)
}

/// Zip `entries` into `archive`, in their order, with fixed timestamps and
/// permissions: the same build gives the same archive.
fn write_zip(archive: &Path, entries: Vec<(String, PathBuf)>) -> Result<PathBuf> {
    let file = fs::File::create(archive).with_context(|| format!("creating {}", archive.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    for (name, path) in entries {
        let bytes = read(&path)?;
        // The binaries are stored, not deflated: inflating them was most of the time
        // an importer takes to load the FMU (≈ 3 ms for the controller's 1.1 MB), and
        // loading happens for every run of a tuning generation; the archive grows by
        // about 0.9 MB per binary.
        let options = if name.starts_with("binaries/") {
            options.compression_method(zip::CompressionMethod::Stored).unix_permissions(0o755)
        } else {
            options.unix_permissions(0o644)
        };
        zip.start_file(name, options)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()?;
    Ok(archive.to_path_buf())
}

fn read(path: &Path) -> Result<Vec<u8>> {
    fs::read(path).with_context(|| format!("reading {}", path.display()))
}
