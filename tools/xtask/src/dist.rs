//! Build the FMUs in release and package each into `target/fmu/<modelIdentifier>.fmu`
//! with one binary per platform:
//!
//! - `binaries/linux64/<id>.so`, linked by zig against glibc 2.17 so that it loads on
//!   RHEL 8, SLES 15, Ubuntu 20.04 and every newer Linux (`cross.rs`);
//! - `binaries/win64/<id>.dll`, cross-built with MinGW-w64 (`cross.rs`);
//! - `binaries/darwin64/<id>.dylib`, one universal file with an Intel and an Apple
//!   silicon slice, linked by zig (`cross.rs`, `macho.rs`).
//!
//! The cross builds install their tools when missing. When one cannot (no network,
//! not root, no apt), `dist` says so and packages what it could: linux64 linked
//! against this machine's glibc, or no win64 or darwin64. `--host-only` skips them on
//! purpose, for quick iterations and for `demo`, whose experiments load the linux64
//! binary alone. `cargo xtask test` requires them all.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use zip::write::SimpleFileOptions;

use crate::binaries::{check_glibc_baseline, check_windows_imports};
use crate::cross::{Darwin, Windows, Zig, darwin_target_dir};
use crate::macho;
use crate::{FMUS, Fmu, cargo, exec, root};

/// Where the packaged FMUs go.
pub fn fmu_dir() -> PathBuf {
    root().join("target").join("fmu")
}

/// Which binaries to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Only the host build: linux64 linked against this machine's glibc, no win64 or darwin64.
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
    /// The universal darwin64 libraries, named `<id>.dylib`.
    darwin64: Option<PathBuf>,
}

/// Build and package every FMU; returns the archive paths.
pub fn run(options: Options) -> Result<Vec<PathBuf>> {
    let built = if options.host_only {
        note("--host-only: the linux64 binaries are linked against this machine's glibc, not the 2.17 baseline, and no win64 or darwin64 binaries are built");
        Built { linux64: build_host()?, linux64_baseline: false, win64: None, darwin64: None }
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
        Built { linux64, linux64_baseline, win64, darwin64 }
    };
    fs::create_dir_all(fmu_dir())?;
    let archives = FMUS.iter().map(|fmu| package(fmu, &built)).collect::<Result<Vec<_>>>()?;
    let mut platforms = vec![if built.linux64_baseline { "linux64 (glibc ≥ 2.17)" } else { "linux64 (this machine's glibc)" }];
    platforms.extend(built.win64.as_ref().map(|_| "win64"));
    platforms.extend(built.darwin64.as_ref().map(|_| "darwin64 (x86_64 + arm64)"));
    let platforms = platforms.join(", ");
    for a in &archives {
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
    for fmu in FMUS {
        build.args(["--package", fmu.package]);
    }
    exec(&mut build)?;
    Ok(root().join("target").join("release"))
}

/// A difference from the full build, printed so that it is never silent.
fn note(message: &str) {
    eprintln!("xtask dist: note: {message}");
}

/// The zig build of the FMU packages, each library checked against the glibc baseline.
fn build_linux64() -> Result<PathBuf> {
    let started = Instant::now();
    let zig = Zig::ensure()?;
    let dir = zig.build(&FMUS.iter().map(|f| f.package).collect::<Vec<_>>())?;
    for fmu in FMUS {
        let library = dir.join(format!("lib{}.so", fmu.lib));
        let bytes = read(&library)?;
        let newest = check_glibc_baseline(&bytes).with_context(|| library.display().to_string())?;
        println!("xtask dist: {} needs at most {newest}", library.display());
    }
    println!("xtask dist: linux64 against glibc 2.17 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The Windows build of the FMU libraries, each checked to import system DLLs only.
fn build_win64() -> Result<PathBuf> {
    let started = Instant::now();
    let windows = Windows::ensure()?;
    println!("xtask dist: building win64 binaries ({})", windows.describe());
    let mut what = vec!["--lib"];
    for fmu in FMUS {
        what.extend(["--package", fmu.package]);
    }
    let dir = windows.build(&what)?;
    for fmu in FMUS {
        let library = dir.join(format!("{}.dll", fmu.lib));
        let bytes = read(&library)?;
        check_windows_imports(&bytes).with_context(|| library.display().to_string())?;
    }
    println!("xtask dist: win64 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The darwin64 libraries: both slices of each FMU's, joined into one universal file
/// and checked as macOS would load it.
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
    println!("xtask dist: darwin64 in {:.0} s", started.elapsed().as_secs_f64());
    Ok(dir)
}

/// The generated modelDescription and documentation of one FMU, in a scratch dir,
/// written by its describe program in the folder `programs`.
pub fn describe(fmu: &Fmu, programs: &Path) -> Result<PathBuf> {
    let scratch = root().join("target").join("fmu-staging").join(fmu.model_identifier);
    fs::create_dir_all(&scratch)?;
    exec(std::process::Command::new(programs.join(fmu.describe_bin)).arg(&scratch))?;
    Ok(scratch)
}

fn package(fmu: &Fmu, built: &Built) -> Result<PathBuf> {
    let staging = describe(fmu, &built.linux64)?;
    let archive = fmu_dir().join(format!("{}.fmu", fmu.model_identifier));
    let id = fmu.model_identifier;
    // A fixed order and fixed timestamps: the same build gives the same archive.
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
    let file = fs::File::create(&archive).with_context(|| format!("creating {}", archive.display()))?;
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
    Ok(archive)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    fs::read(path).with_context(|| format!("reading {}", path.display()))
}
