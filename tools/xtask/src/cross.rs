//! The cross builds of `cargo xtask dist`, and the tools they need, installed here
//! when they are missing:
//!
//! - **linux64 for old systems**: cargo-zigbuild with zig as the linker, both from
//!   PyPI (pinned in `tools/xtask/zig-requirements.txt`, installed into
//!   `target/zig/venv`), links against the glibc 2.17 symbol versions whatever glibc
//!   this machine has. Built in `target/zig`.
//! - **win64**: the `x86_64-pc-windows-gnu` target with MinGW-w64's gcc as the linker
//!   (`.cargo/config.toml`). Where the host toolchain has the target's standard
//!   library (`rustup target add`), that is used; otherwise Debian's `rustc-web`,
//!   `cargo-web` and `rust-web-src` (one version, installed together) build the
//!   standard library from source (`-Zbuild-std`, which a stable compiler allows under
//!   `RUSTC_BOOTSTRAP=1`). Built in `target/win64`.
//! - **darwin64**: `x86_64-apple-darwin` and `aarch64-apple-darwin`, linked by zig (which
//!   carries the macOS system library stubs and signs Apple silicon code ad hoc), with
//!   the host's standard libraries of those targets or else Debian's Rust building them
//!   from source, as for win64. `dist` joins the two into one universal file. Built in
//!   `target/darwin`.
//! - **aarch64-linux** (64-bit ARM Linux, FMI 3.0 archives only): cargo-zigbuild
//!   against glibc 2.17 as for linux64, with the host's standard library of
//!   `aarch64-unknown-linux-gnu` or else Debian's Rust building it from source. Built
//!   in `target/aarch64`.
//!
//! Each cross build has its own target directory: their compiler, linker and
//! environment differ from the host build's, and sharing `target/release` would make
//! each build invalidate the other's cache.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail, ensure};

use crate::{cargo, exec, python, root};

/// The Rust target of the win64 binaries.
pub const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";
/// MinGW-w64's gcc, the linker of [`WINDOWS_TARGET`] (named in `.cargo/config.toml`).
pub const WINDOWS_LINKER: &str = "x86_64-w64-mingw32-gcc";
/// The host target, which zig links against glibc 2.17 when given this suffix.
const LINUX_TARGET: &str = "x86_64-unknown-linux-gnu";
const LINUX_BASELINE_SUFFIX: &str = ".2.17";
/// The Rust target of the 64-bit ARM Linux binaries.
pub const AARCH64_LINUX_TARGET: &str = "aarch64-unknown-linux-gnu";
/// MinGW-w64's gcc package.
const MINGW_PACKAGE: &str = "gcc-mingw-w64-x86-64";

/// The target directory of the zig build.
pub fn zig_target_dir() -> PathBuf {
    root().join("target").join("zig")
}

/// The Rust targets of the darwin64 binaries, each with the oldest macOS it is built
/// for (`MACOSX_DEPLOYMENT_TARGET`): Rust's own baseline for Intel Macs, and the first
/// macOS of Apple silicon.
pub const DARWIN_TARGETS: [(&str, &str); 2] = [("x86_64-apple-darwin", "10.12"), ("aarch64-apple-darwin", "11.0")];
/// Debian's Rust that can build a standard library from source, for any target.
const DEBIAN_RUST_PACKAGES: &[&str] = &["rustc-web", "cargo-web", "rust-web-src"];

/// The target directory of the darwin builds.
pub fn darwin_target_dir() -> PathBuf {
    root().join("target").join("darwin")
}

/// The target directory of the Windows builds.
pub fn windows_target_dir() -> PathBuf {
    root().join("target").join("win64")
}

/// cargo-zigbuild and its zig, from the pinned venv.
#[derive(Debug)]
pub struct Zig {
    cargo_zigbuild: PathBuf,
    zig: PathBuf,
}

impl Zig {
    /// The pinned cargo-zigbuild and zig, installing them on first use.
    pub fn ensure() -> Result<Zig> {
        let venv = zig_target_dir().join("venv");
        let python = python::ensure_venv_at(&venv, &root().join("tools").join("xtask").join("zig-requirements.txt"))
            .context("installing cargo-zigbuild and ziglang from PyPI")?;
        // Named explicitly, so that a different zig on PATH is never picked up.
        let out = Command::new(&python)
            .args(["-c", "import os, ziglang; print(os.path.join(os.path.dirname(ziglang.__file__), 'zig'))"])
            .output()
            .context("asking the venv where ziglang's zig is")?;
        ensure!(out.status.success(), "the venv's ziglang is broken: {}", String::from_utf8_lossy(&out.stderr));
        let zig = PathBuf::from(String::from_utf8(out.stdout)?.trim());
        ensure!(zig.is_file(), "ziglang installed no zig at {}", zig.display());
        Ok(Zig { cargo_zigbuild: venv.join("bin").join("cargo-zigbuild"), zig })
    }

    /// Build `packages` (their libraries and programs) linked against glibc 2.17;
    /// returns the folder that holds the built files.
    pub fn build(&self, packages: &[&str]) -> Result<PathBuf> {
        let mut build = Command::new(&self.cargo_zigbuild);
        build
            .current_dir(root())
            .env("CARGO_ZIGBUILD_ZIG_PATH", &self.zig)
            .args(["zigbuild", "--release", "--locked", "--quiet", "--target"])
            .arg(format!("{LINUX_TARGET}{LINUX_BASELINE_SUFFIX}"))
            .arg("--target-dir")
            .arg(zig_target_dir());
        for p in packages {
            build.args(["--package", p]);
        }
        exec(&mut build)?;
        Ok(zig_target_dir().join(LINUX_TARGET).join("release"))
    }
}

/// Debian's rustc and cargo, which build a target's standard library from its source
/// (`-Zbuild-std`) where the host toolchain lacks it.
#[derive(Debug)]
struct DebianRust {
    cargo: PathBuf,
    rustc: PathBuf,
    rustdoc: PathBuf,
    version: String,
}

impl DebianRust {
    /// Installs the packages (with `extra` ones) when missing.
    fn ensure(extra: &[&str]) -> Result<DebianRust> {
        apt_install(&[DEBIAN_RUST_PACKAGES, extra].concat())?;
        let bin = Path::new("/usr/bin");
        let (cargo, rustc, rustdoc) = (bin.join("cargo"), bin.join("rustc"), bin.join("rustdoc"));
        let out =
            Command::new(&rustc).arg("--version").output().with_context(|| format!("running {}", rustc.display()))?;
        ensure!(out.status.success(), "{} --version failed", rustc.display());
        let version = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        let library = Path::new("/usr/lib/rustlib/src/rust/library");
        ensure!(library.join("std").is_dir(), "{version} has no standard library source at {}", library.display());
        Ok(DebianRust { cargo, rustc, rustdoc, version })
    }

    /// Points `command` (a cargo, or cargo-zigbuild) at this compiler, allowing build-std.
    fn configure(&self, command: &mut Command) {
        command.env("RUSTC", &self.rustc).env("RUSTDOC", &self.rustdoc).env("RUSTC_BOOTSTRAP", "1");
    }
}

/// The argument that builds the standard library from source.
const BUILD_STD: &str = "-Zbuild-std=std,panic_unwind";

/// zig and a Rust for the aarch64-linux binaries.
#[derive(Debug)]
pub struct Aarch64Linux {
    zig: Zig,
    /// `None`: the host toolchain has the target's standard library.
    rust: Option<DebianRust>,
}

/// The target directory of the aarch64-linux build.
pub fn aarch64_target_dir() -> PathBuf {
    root().join("target").join("aarch64")
}

impl Aarch64Linux {
    /// zig, and Debian's Rust unless the host has the target, installing what is missing.
    pub fn ensure() -> Result<Aarch64Linux> {
        let zig = Zig::ensure()?;
        let rust = if host_has_target(AARCH64_LINUX_TARGET) { None } else { Some(DebianRust::ensure(&[])?) };
        Ok(Aarch64Linux { zig, rust })
    }

    /// What builds the binaries, for the build's progress line.
    pub fn describe(&self) -> String {
        match &self.rust {
            None => format!("the host toolchain's {AARCH64_LINUX_TARGET}, linked by zig against glibc 2.17"),
            Some(rust) => format!(
                "Debian's {}, building std for {AARCH64_LINUX_TARGET}, linked by zig against glibc 2.17",
                rust.version
            ),
        }
    }

    /// `cargo zigbuild --release` for [`AARCH64_LINUX_TARGET`] against glibc 2.17 with
    /// the extra arguments `what` (packages and targets); returns the folder of the
    /// built files.
    pub fn build(&self, what: &[&str]) -> Result<PathBuf> {
        let mut build = Command::new(&self.zig.cargo_zigbuild);
        build.current_dir(root()).env("CARGO_ZIGBUILD_ZIG_PATH", &self.zig.zig);
        if let Some(rust) = &self.rust {
            rust.configure(&mut build);
        }
        build
            .args(["zigbuild", "--release", "--locked", "--quiet", "--target"])
            .arg(format!("{AARCH64_LINUX_TARGET}{LINUX_BASELINE_SUFFIX}"))
            .arg("--target-dir")
            .arg(aarch64_target_dir())
            // As for win64: the symbol tables are of no use to an importer; the
            // exports are in the dynamic symbol table, which stays.
            .env("CARGO_PROFILE_RELEASE_STRIP", "symbols");
        if self.rust.is_some() {
            build.arg(BUILD_STD);
        }
        exec(build.args(what))?;
        Ok(aarch64_target_dir().join(AARCH64_LINUX_TARGET).join("release"))
    }
}

/// Which Rust builds for [`WINDOWS_TARGET`].
#[derive(Debug)]
enum WindowsRust {
    /// The host toolchain has the target's standard library.
    Installed,
    /// Debian's, building the standard library from its source.
    BuildStd(DebianRust),
}

/// A Rust toolchain and linker for the win64 binaries.
#[derive(Debug)]
pub struct Windows {
    rust: WindowsRust,
}

impl Windows {
    /// The host toolchain when it has the target, else Debian's, installing what is
    /// missing (apt) on first use.
    pub fn ensure() -> Result<Windows> {
        if host_has_target(WINDOWS_TARGET) {
            if !on_path(WINDOWS_LINKER) {
                apt_install(&[MINGW_PACKAGE])?;
            }
            return Ok(Windows { rust: WindowsRust::Installed });
        }
        Ok(Windows { rust: WindowsRust::BuildStd(DebianRust::ensure(&[MINGW_PACKAGE])?) })
    }

    /// What builds the binaries, for the build's progress line.
    pub fn describe(&self) -> String {
        match &self.rust {
            WindowsRust::Installed => format!("the host toolchain's {WINDOWS_TARGET}"),
            WindowsRust::BuildStd(rust) => format!("Debian's {}, building std for {WINDOWS_TARGET}", rust.version),
        }
    }

    /// `cargo build --release` for [`WINDOWS_TARGET`] with the extra arguments
    /// `what` (packages and targets); returns the folder of the built files.
    pub fn build(&self, what: &[&str]) -> Result<PathBuf> {
        let mut build = match &self.rust {
            WindowsRust::Installed => cargo(),
            WindowsRust::BuildStd(rust) => {
                let mut c = Command::new(&rust.cargo);
                c.current_dir(root());
                rust.configure(&mut c);
                c
            }
        };
        build
            .args(["build", "--release", "--locked", "--quiet", "--target", WINDOWS_TARGET, "--target-dir"])
            .arg(windows_target_dir())
            // The DLLs' symbol tables are of no use to an importer and are most of
            // their size; their exports are kept (they are not symbols).
            .env("CARGO_PROFILE_RELEASE_STRIP", "symbols");
        if let WindowsRust::BuildStd(_) = self.rust {
            build.arg(BUILD_STD);
        }
        exec(build.args(what))?;
        Ok(windows_target_dir().join(WINDOWS_TARGET).join("release"))
    }
}

/// zig and a Rust for the darwin64 binaries.
#[derive(Debug)]
pub struct Darwin {
    zig: Zig,
    /// `None`: the host toolchain has both targets' standard libraries.
    rust: Option<DebianRust>,
}

impl Darwin {
    /// zig, and Debian's Rust unless the host has both targets, installing what is missing.
    pub fn ensure() -> Result<Darwin> {
        let zig = Zig::ensure()?;
        let rust =
            if DARWIN_TARGETS.iter().all(|(t, _)| host_has_target(t)) { None } else { Some(DebianRust::ensure(&[])?) };
        Ok(Darwin { zig, rust })
    }

    /// What builds the binaries, for the build's progress line.
    pub fn describe(&self) -> String {
        match &self.rust {
            None => "the host toolchain's darwin targets, linked by zig".to_owned(),
            Some(rust) => format!("Debian's {}, building std for both darwin targets, linked by zig", rust.version),
        }
    }

    /// The library of `package` for each of [`DARWIN_TARGETS`], in that order, naming
    /// itself `@rpath/<install_name>.dylib` rather than its build path.
    pub fn build(&self, package: &str, lib: &str, install_name: &str) -> Result<Vec<PathBuf>> {
        let mut built = Vec::new();
        for (target, oldest_macos) in DARWIN_TARGETS {
            let mut build = Command::new(&self.zig.cargo_zigbuild);
            build
                .current_dir(root())
                .env("CARGO_ZIGBUILD_ZIG_PATH", &self.zig.zig)
                .env("MACOSX_DEPLOYMENT_TARGET", oldest_macos);
            if let Some(rust) = &self.rust {
                rust.configure(&mut build);
            }
            // `rustc`, not `build`: the install name is a link argument of this library
            // alone. Not stripped: stripping after the link would void the signature.
            build.args(["rustc", "--release", "--locked", "--quiet", "--target", target, "--target-dir"]);
            build.arg(darwin_target_dir()).args(["--package", package, "--lib"]);
            if self.rust.is_some() {
                build.arg(BUILD_STD);
            }
            build.args(["--", "-C", &format!("link-arg=-Wl,-install_name,@rpath/{install_name}.dylib")]);
            exec(&mut build)?;
            built.push(darwin_target_dir().join(target).join("release").join(format!("lib{lib}.dylib")));
        }
        Ok(built)
    }
}

/// Whether the toolchain that runs us has the standard library of `target`.
fn host_has_target(target: &str) -> bool {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let Ok(out) = Command::new(rustc).args(["--print", "target-libdir", "--target", target]).output() else {
        return false;
    };
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    out.status.success()
        && std::fs::read_dir(dir)
            .map(|entries| {
                entries.filter_map(|e| e.ok()).any(|e| e.file_name().to_string_lossy().starts_with("libstd-"))
            })
            .unwrap_or(false)
}

/// Whether `program` is found on PATH.
pub fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join(program).is_file()))
}

/// Install the Debian packages of `packages` that are not installed yet, running
/// `apt-get update` first (once per run). Fails with what to do when this machine
/// cannot: no apt-get, or not root.
pub fn apt_install(packages: &[&str]) -> Result<()> {
    let missing: Vec<&str> = packages.iter().copied().filter(|p| !dpkg_installed(p)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let wanted = missing.join(" ");
    if !on_path("apt-get") {
        bail!("{wanted} must be installed, and this machine has no apt-get to install them with");
    }
    let uid = Command::new("id").arg("-u").output().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    if uid.as_deref().ok() != Some("0") {
        bail!("{wanted} must be installed: run `apt-get install {wanted}` as root");
    }
    static UPDATED: AtomicBool = AtomicBool::new(false);
    let apt = |args: &[&str]| {
        exec(
            Command::new("apt-get")
                .args(args)
                .env("DEBIAN_FRONTEND", "noninteractive")
                // Progress is noise; errors come on stderr.
                .stdout(Stdio::null()),
        )
    };
    println!("xtask: installing {wanted} (apt)");
    if !UPDATED.swap(true, Ordering::SeqCst) {
        apt(&["update", "-q"])?;
    }
    let mut args = vec!["install", "-y", "-q"];
    args.extend(&missing);
    apt(&args)
}

fn dpkg_installed(package: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", package])
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).ends_with("install ok installed"))
}
