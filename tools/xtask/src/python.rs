//! Python environments with exactly pinned packages, each reinstalled only when its
//! requirements file changes: `.venv` with `tests/python/requirements.txt` for the
//! importer tests and the bench (plus the system libraries those packages
//! load, from apt when missing), and the build tools of `dist` (see `cross.rs`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::{exec, root};

/// The importer tests' interpreter, creating or refreshing `.venv` first.
pub fn ensure_venv() -> Result<PathBuf> {
    let python = ensure_venv_at(&root().join(".venv"), &root().join("tests").join("python").join("requirements.txt"))?;
    ensure_system_libraries()?;
    Ok(python)
}

/// The interpreter of the venv at `venv`, created if missing and brought to the pins
/// of `requirements` when they differ from what was installed last.
pub fn ensure_venv_at(venv: &Path, requirements: &Path) -> Result<PathBuf> {
    let python = venv.join("bin").join("python");
    if !python.exists() {
        let system = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        exec(Command::new(system).args(["-m", "venv"]).arg(venv))?;
    }
    let wanted = fs::read_to_string(requirements)?;
    let stamp = venv.join("installed-requirements.txt");
    if fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        exec(Command::new(&python).args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"]).arg(requirements))?;
        fs::write(&stamp, wanted)?;
    }
    Ok(python)
}

/// Shared libraries that pinned wheels load but do not bundle: (Debian package, file).
/// ecospy's `libecosc.so` needs Intel TBB.
const SYSTEM_LIBRARIES: &[(&str, &str)] = &[("libtbb12", "libtbb.so.12")];

/// Install the Debian packages of [`SYSTEM_LIBRARIES`] whose library the dynamic
/// linker cannot find.
fn ensure_system_libraries() -> Result<()> {
    let cache = Command::new("ldconfig").arg("-p").output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    let cache = cache.unwrap_or_default();
    let missing: Vec<&str> =
        SYSTEM_LIBRARIES.iter().filter(|(_, file)| !cache.contains(file)).map(|(package, _)| *package).collect();
    if missing.is_empty() {
        return Ok(());
    }
    exec(Command::new("apt-get").arg("update"))
        .and_then(|()| {
            exec(Command::new("apt-get")
                .args(["install", "-y", "--no-install-recommends"])
                .args(&missing)
                .env("DEBIAN_FRONTEND", "noninteractive"))
        })
        .with_context(|| format!("the importer tests need the system packages {}", missing.join(", ")))
}
