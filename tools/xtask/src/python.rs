//! The Python environment for the importer tests and the demo: a venv at `.venv`
//! with the pinned packages of `tests/python/requirements.txt`, reinstalled only
//! when that file changes.

use std::fs;
use std::path::PathBuf;
use std::process::Command;

use anyhow::Result;

use crate::{root, exec};

/// The venv's interpreter, creating or refreshing the venv first.
pub fn ensure_venv() -> Result<PathBuf> {
    let venv = root().join(".venv");
    let python = venv.join("bin").join("python");
    if !python.exists() {
        let system = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        exec(Command::new(system).args(["-m", "venv"]).arg(&venv))?;
    }
    let requirements = root().join("tests").join("python").join("requirements.txt");
    let wanted = fs::read_to_string(&requirements)?;
    let stamp = venv.join("installed-requirements.txt");
    if fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        exec(Command::new(&python).args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"]).arg(&requirements))?;
        fs::write(&stamp, wanted)?;
    }
    Ok(python)
}
