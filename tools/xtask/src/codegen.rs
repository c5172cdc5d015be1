//! Rewrite the committed `modelDescription/<modelIdentifier>.xml` from the variable tables.
//! The FMU crates' tests fail while these files are stale.

use std::fs;

use anyhow::Result;

use crate::{FMUS, cargo, dist, root, exec};

pub fn run() -> Result<()> {
    let mut build = cargo();
    build.args(["build", "--release", "--quiet"]);
    for fmu in FMUS {
        build.args(["--package", fmu.package, "--bin", fmu.describe_bin]);
    }
    exec(&mut build)?;
    let target = root().join("modelDescription");
    fs::create_dir_all(&target)?;
    for fmu in FMUS {
        let generated = dist::describe(fmu, &root().join("target").join("release"))?.join("modelDescription.xml");
        let committed = target.join(format!("{}.xml", fmu.model_identifier));
        fs::copy(&generated, &committed)?;
        println!("wrote {}", committed.display());
    }
    Ok(())
}
