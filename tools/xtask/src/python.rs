//! Python environments with exactly pinned packages, each reinstalled only when its
//! requirements file changes: `.venv` with `tests/python/requirements.txt` for the
//! importer tests and the bench, and the build tools of `dist` (see `cross.rs`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Result;

use crate::{exec, root};

/// The importer tests' interpreter, creating or refreshing `.venv` first.
pub fn ensure_venv() -> Result<PathBuf> {
    ensure_venv_at(&root().join(".venv"), &root().join("tests").join("python").join("requirements.txt"))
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
