//! The aarch64-linux binaries tested for real: our master cross-built for 64-bit ARM
//! Linux runs the FMI 3.0 archives' `binaries/aarch64-linux` libraries under
//! qemu-user, and the tests of this module compare its results with the same systems
//! run by the x86-64 `cosim` on the x86_64-linux libraries.
//!
//! `prepare` (called by `cargo xtask test` before the Rust tests) installs qemu-user
//! and the ARM C library (its dynamic loader and libc, which qemu finds under
//! [`SYSROOT`]) when they are missing, and builds `cosim` for aarch64-linux into
//! `target/qemu/bin`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::binaries::{Machine, check_linux_program};
use crate::cross::{self, Aarch64Linux};
use crate::root;

/// Debian's user-mode emulators, and the aarch64 C library for cross builds.
const PACKAGES: &[&str] = &["qemu-user", "libc6-arm64-cross"];

/// Where Debian's `libc6-arm64-cross` puts the ARM dynamic loader and libraries: the
/// sysroot `qemu-aarch64 -L` reads the ELF interpreter from.
pub const SYSROOT: &str = "/usr/aarch64-linux-gnu";

/// The emulator of 64-bit ARM Linux programs.
const EMULATOR: &str = "qemu-aarch64";

/// Where the aarch64 test program is run from.
pub fn bin_dir() -> PathBuf {
    root().join("target").join("qemu").join("bin")
}

/// qemu-user, the ARM C library, and `cosim` for aarch64-linux in `target/qemu/bin`.
pub fn prepare(arm: &Aarch64Linux) -> Result<()> {
    if !cross::on_path(EMULATOR) || !Path::new(SYSROOT).join("lib").join("ld-linux-aarch64.so.1").is_file() {
        cross::apt_install(PACKAGES)?;
    }
    let bin = bin_dir();
    std::fs::create_dir_all(&bin)?;
    println!("xtask: building cosim for aarch64-linux ({})", arm.describe());
    let built = arm.build(&["--package", "cosim", "--bin", "cosim"])?;
    let exe = bin.join("cosim");
    std::fs::copy(built.join("cosim"), &exe).context("copying the aarch64 cosim")?;
    // Run under an emulator, a program for the wrong machine would fail obscurely.
    let bytes = std::fs::read(&exe).with_context(|| format!("reading {}", exe.display()))?;
    let newest = check_linux_program(&bytes, Machine::Aarch64).with_context(|| exe.display().to_string())?;
    println!("xtask: {}: Aarch64, needs at most {newest}", exe.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::process::Command;

    use super::*;
    use crate::compare::{Table, parse, worst_relative_difference};
    use crate::dist;

    /// A command that runs the aarch64 Linux program `exe` under qemu-user.
    fn command(exe: &Path) -> Command {
        let mut c = Command::new(EMULATOR);
        c.arg("-L").arg(SYSROOT).arg(exe);
        c
    }

    /// Run `cosim run <ssd> …` on the FMI 3.0 archives once with the x86-64 binary and
    /// once for aarch64 under qemu, and return both results.
    fn run_both(name: &str, ssd: &Path, extra: &[&str]) -> (Table, Table) {
        let out = root().join("target").join("qemu").join("out");
        std::fs::create_dir_all(&out).unwrap();
        let x86_csv = out.join(format!("{name}-x86_64-linux.csv"));
        let arm_csv = out.join(format!("{name}-aarch64-linux.csv"));
        for csv in [&x86_csv, &arm_csv] {
            let _ = std::fs::remove_file(csv);
        }
        let cosim = root().join("target").join("release").join("cosim");
        assert!(cosim.is_file(), "{} is missing: `cargo xtask test` builds it", cosim.display());
        let arm = bin_dir().join("cosim");
        assert!(arm.is_file(), "{} is missing: `cargo xtask test` builds it and installs qemu", arm.display());
        let run = |mut c: Command, csv: &Path, what: &str| {
            let output = c
                .arg("run")
                .arg(ssd)
                .arg("--fmu-dir")
                .arg(dist::fmu3_dir())
                .arg("--output")
                .arg(csv)
                .args(extra)
                .output()
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(
                output.status.success(),
                "{what} failed with {}: {}{}",
                output.status,
                String::from_utf8_lossy(&output.stdout),
                String::from_utf8_lossy(&output.stderr)
            );
        };
        run(Command::new(&cosim), &x86_csv, "x86_64-linux");
        run(command(&arm), &arm_csv, "aarch64-linux under qemu");
        let read = |p: &Path| parse(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())));
        (read(&x86_csv), read(&arm_csv))
    }

    fn assert_agree(name: &str, ssd: &Path, extra: &[&str], rows: usize) {
        let (x86, arm) = run_both(name, ssd, extra);
        // The run covered the experiment: a result cut short would compare equal on
        // the rows it has.
        assert_eq!(x86.rows.len(), rows, "{name}: rows of the x86_64-linux run");
        let (worst, at) = worst_relative_difference(&x86, &arm).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!("{name}: aarch64-linux under qemu against x86_64-linux, worst relative difference {worst:e} ({at})");
        assert!(worst <= 1e-9, "{name}: aarch64-linux and x86_64-linux differ by {worst:e} relative, at {at}");
    }

    #[test]
    fn e1_closed_loop_on_aarch64_under_qemu_agrees_with_x86_64() {
        let e1 = root().join("experiments").join("E1").join("SystemStructure.ssd");
        // 3 s at 1 ms, and the initial row.
        assert_agree("E1", &e1, &[], 3001);
    }

    #[test]
    fn the_aarch64_cosim_is_an_arm_program_that_needs_no_newer_glibc_than_2_17() {
        let bytes = std::fs::read(bin_dir().join("cosim")).expect("`cargo xtask test` builds the aarch64 cosim");
        check_linux_program(&bytes, Machine::Aarch64).unwrap();
        assert!(check_linux_program(&bytes, Machine::X86_64).is_err());
    }
}
