//! The win64 binaries tested for real: our master cross-built as `cosim.exe` runs the
//! packaged FMUs' DLLs under Wine, and the tests of this module compare its results
//! with the same systems run by the Linux `cosim` on the linux64 binaries.
//!
//! `prepare` (called by `cargo xtask test` before the Rust tests) installs Wine when
//! it is missing, builds `cosim.exe` and the `bcryptprimitives.dll` stand-in into
//! `target/wine/bin`, and creates the Wine prefix `target/wine/prefix`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, ensure};

use crate::cross::{self, WINDOWS_LINKER, Windows};
use crate::{exec, root};

/// Debian's 64-bit Wine.
const WINE_PACKAGE: &str = "wine64";

/// Where the Windows test programs are run from: `cosim.exe` and the stand-in DLL.
pub fn bin_dir() -> PathBuf {
    root().join("target").join("wine").join("bin")
}

/// The Wine prefix (the emulated `C:` drive and registry) of the tests.
pub fn prefix() -> PathBuf {
    root().join("target").join("wine").join("prefix")
}

/// The 64-bit Wine loader: `wine64` on PATH, Debian's, or a `wine` that runs 64-bit
/// programs.
fn loader() -> Option<PathBuf> {
    if cross::on_path("wine64") {
        return Some("wine64".into());
    }
    let debian = Path::new("/usr/lib/wine/wine64");
    if debian.is_file() {
        return Some(debian.to_path_buf());
    }
    cross::on_path("wine").then(|| "wine".into())
}

/// A command that runs the Windows program `exe` under Wine in the tests' prefix.
pub fn command(exe: &Path) -> Result<Command> {
    let loader = loader().context("Wine is not installed: `cargo xtask test` installs it")?;
    let mut c = Command::new(loader);
    c.arg(exe)
        .env("WINEPREFIX", prefix())
        .env("WINEDEBUG", "-all")
        // No Mono or Gecko: nothing here uses .NET or HTML, and their installers
        // would ask through a window.
        .env("WINEDLLOVERRIDES", "mscoree,mshtml=");
    Ok(c)
}

/// Wine, `cosim.exe` and the stand-in DLL in `target/wine/bin`, and a ready prefix.
pub fn prepare(windows: &Windows) -> Result<()> {
    if loader().is_none() {
        cross::apt_install(&[WINE_PACKAGE])?;
    }
    let bin = bin_dir();
    std::fs::create_dir_all(&bin)?;
    println!("xtask: building cosim.exe ({})", windows.describe());
    let built = windows.build(&["--package", "cosim", "--bin", "cosim"])?;
    std::fs::copy(built.join("cosim.exe"), bin.join("cosim.exe")).context("copying cosim.exe")?;
    // Rebuilt every time: it takes a fraction of a second.
    exec(
        Command::new(WINDOWS_LINKER)
            .args(["-O2", "-shared", "-s", "-o"])
            .arg(bin.join("bcryptprimitives.dll"))
            .arg(root().join("tools").join("xtask").join("src").join("bcryptprimitives.c"))
            .arg("-lbcrypt"),
    )?;
    // wineboot writes the registry through wineserver, which saves it when it exits:
    // the prefix counts as ready once both are done.
    let ready = prefix().join("ready");
    if !ready.is_file() {
        println!("xtask: creating the Wine prefix {}", prefix().display());
        std::fs::create_dir_all(prefix())?;
        let mut boot = command(Path::new("wineboot"))?;
        let status = boot.arg("--init").status().context("running wineboot")?;
        ensure!(status.success(), "wineboot --init failed with {status}");
        let server = [Path::new("/usr/lib/wine/wineserver64"), Path::new("/usr/lib/wine/wineserver")]
            .into_iter()
            .find(|p| p.is_file())
            .map(Path::to_path_buf)
            .or_else(|| cross::on_path("wineserver").then(|| "wineserver".into()));
        if let Some(server) = server {
            exec(Command::new(server).arg("-w").env("WINEPREFIX", prefix()))?;
        }
        std::fs::write(&ready, "")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dist;

    /// A Linux path as the Windows side sees it: Wine maps the drive `Z:` to `/`.
    fn windows_path(path: &Path) -> String {
        let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        format!("Z:{}", absolute.display()).replace('/', "\\")
    }

    use crate::compare::{Table, parse, worst_relative_difference};

    /// Run `cosim run <ssd> …` once with the Linux binary and once under Wine, and
    /// return both results.
    fn run_both(name: &str, ssd: &Path, extra: &[&str]) -> (Table, Table) {
        let out = root().join("target").join("wine").join("out");
        std::fs::create_dir_all(&out).unwrap();
        let linux_csv = out.join(format!("{name}-linux64.csv"));
        let windows_csv = out.join(format!("{name}-win64.csv"));
        for csv in [&linux_csv, &windows_csv] {
            let _ = std::fs::remove_file(csv);
        }
        let cosim = root().join("target").join("release").join("cosim");
        assert!(cosim.is_file(), "{} is missing: `cargo xtask test` builds it", cosim.display());
        let linux = Command::new(&cosim)
            .arg("run")
            .arg(ssd)
            .arg("--fmu-dir")
            .arg(dist::fmu_dir())
            .arg("--output")
            .arg(&linux_csv)
            .args(extra)
            .output()
            .unwrap();
        assert!(linux.status.success(), "linux64: {}", String::from_utf8_lossy(&linux.stderr));

        let exe = bin_dir().join("cosim.exe");
        assert!(exe.is_file(), "{} is missing: `cargo xtask test` builds it and sets up Wine", exe.display());
        let windows = command(&exe)
            .unwrap()
            .arg("run")
            .arg(windows_path(ssd))
            .arg("--fmu-dir")
            .arg(windows_path(&dist::fmu_dir()))
            .arg("--output")
            .arg(windows_path(&windows_csv))
            .args(extra)
            .output()
            .unwrap();
        assert!(
            windows.status.success(),
            "win64 under Wine failed with {}: {}{}",
            windows.status,
            String::from_utf8_lossy(&windows.stdout),
            String::from_utf8_lossy(&windows.stderr)
        );
        let read = |p: &Path| parse(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())));
        (read(&linux_csv), read(&windows_csv))
    }

    fn assert_agree(name: &str, ssd: &Path, extra: &[&str], rows: usize) {
        let (linux, windows) = run_both(name, ssd, extra);
        // The run covered the experiment: a result cut short would compare equal on
        // the rows it has.
        assert_eq!(linux.rows.len(), rows, "{name}: rows of the linux64 run");
        let (worst, at) = worst_relative_difference(&linux, &windows).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!("{name}: win64 under Wine against linux64, worst relative difference {worst:e} ({at})");
        assert!(worst <= 1e-9, "{name}: win64 and linux64 differ by {worst:e} relative, at {at}");
    }

    #[test]
    fn e1_closed_loop_under_wine_agrees_with_linux64() {
        let e1 = root().join("experiments").join("E1").join("SystemStructure.ssd");
        // 3 s at 1 ms, and the initial row.
        assert_agree("E1", &e1, &[], 3001);
    }

    #[test]
    fn the_plant_alone_under_wine_agrees_with_linux64() {
        let plant = root().join("experiments").join("plant_only").join("SystemStructure.ssd");
        // A pump speed that builds pressure against the slide, through relief and ripple.
        assert_agree("plant_only", &plant, &["--set", "plant.pump_speed_cmd=1200", "--stop", "1.0"], 1001);
    }
}
