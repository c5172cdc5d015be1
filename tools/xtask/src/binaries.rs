//! What a shipped binary needs from the system that loads it, read from the file
//! itself with the `object` crate: the glibc versions an ELF shared object requires
//! (`.gnu.version_r`) and the DLLs a PE image imports (import and delay-import
//! directories). `dist` refuses a cross build that needs more than the baseline, and
//! the tests check the packaged archives with the same readers.
//!
//! `object` checks every offset, so a truncated or foreign file is an error, never a
//! panic.

use anyhow::{Context, Result, bail, ensure};
use object::pe::{ImageNtHeaders32, ImageNtHeaders64};
use object::read::elf::ElfFile64;
use object::read::pe::{ImageNtHeaders, PeFile};
use object::{FileKind, LittleEndian};

/// The newest glibc a shipped linux64 binary may need: the manylinux2014 baseline
/// (RHEL/CentOS 7), which RHEL 8, SLES 15 and Ubuntu 20.04 all exceed.
pub const GLIBC_BASELINE: [u32; 2] = [2, 17];

/// The FMI 2.0 functions an FMU's binary must export: every common and Co-Simulation
/// one, supported or not (fmpy refuses a binary that lacks one).
pub const FMI2_EXPORTS: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The FMI 3.0 functions an FMU's binary must export, whatever interface types it
/// implements: every function of `fmi3FunctionTypes.h`, from the one description of
/// the standard that the FMUs export with.
pub const FMI3_EXPORTS: &[&str] = fmi3::types::FUNCTION_NAMES;

/// DLLs that every Windows 10 or later has (Rust's standard library on windows-gnu
/// imports the first eight); `api-ms-win-*` API sets are accepted too. Anything
/// else, such as MinGW's `libgcc_s_seh-1.dll` or `libwinpthread-1.dll`, would have
/// to be shipped beside the FMU's binary.
const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "ucrtbase.dll",
    "user32.dll",
    "shell32.dll",
    "ole32.dll",
    "oleaut32.dll",
    "secur32.dll",
    "crypt32.dll",
    "dbghelp.dll",
];

/// One version requirement of an ELF file: `GLIBC_2.14` from `libc.so.6`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VersionNeed {
    /// The library that must provide the version.
    pub file: String,
    /// The version's name.
    pub version: String,
}

/// Every version requirement in the `.gnu.version_r` section of a 64-bit
/// little-endian ELF file (empty when it has none).
pub fn elf_version_needs(elf: &[u8]) -> Result<Vec<VersionNeed>> {
    ensure!(elf.starts_with(b"\x7fELF"), "not an ELF file");
    let file = ElfFile64::<LittleEndian>::parse(elf).context("not a readable 64-bit little-endian ELF file")?;
    let (endian, sections) = (file.endian(), file.elf_section_table());
    let Some((mut needs, strings_index)) = sections.gnu_verneed(endian, elf)? else {
        return Ok(Vec::new());
    };
    let strings = sections.strings(endian, elf, strings_index).context("the version section names no string table")?;
    let mut found = Vec::new();
    while let Some((need, mut versions)) = needs.next()? {
        let file = text(need.file(endian, strings)?);
        while let Some(version) = versions.next()? {
            found.push(VersionNeed { file: file.clone(), version: text(version.name(endian, strings)?) });
        }
    }
    Ok(found)
}

/// `GLIBC_2.3.4` → `[2, 3, 4]`; `None` for what is not a numbered glibc version
/// (`GLIBC_PRIVATE`, another library's versions).
pub fn glibc_version(name: &str) -> Option<Vec<u32>> {
    name.strip_prefix("GLIBC_")?.split('.').map(|part| part.parse().ok()).collect()
}

/// Fails, listing them, when an ELF file needs a glibc newer than [`GLIBC_BASELINE`]
/// or glibc's private ABI; returns the newest glibc version it needs.
pub fn check_glibc_baseline(elf: &[u8]) -> Result<String> {
    let needs = elf_version_needs(elf)?;
    let glibc: Vec<&VersionNeed> = needs.iter().filter(|n| n.version.starts_with("GLIBC_")).collect();
    let too_new: Vec<String> = glibc
        .iter()
        .filter(|n| glibc_version(&n.version).is_none_or(|v| v.as_slice() > GLIBC_BASELINE.as_slice()))
        .map(|n| format!("{} ({})", n.version, n.file))
        .collect();
    if !too_new.is_empty() {
        bail!("needs glibc newer than {}.{}: {}", GLIBC_BASELINE[0], GLIBC_BASELINE[1], too_new.join(", "));
    }
    let newest = glibc.iter().max_by_key(|n| glibc_version(&n.version)).context("needs no glibc version at all")?;
    Ok(newest.version.clone())
}

/// The names an ELF shared object exports (defined symbols of its dynamic symbol table).
pub fn elf_exports(elf: &[u8]) -> Result<Vec<String>> {
    use object::Object as _;
    let file = object::File::parse(elf).context("not a readable object file")?;
    Ok(file.exports()?.iter().map(|e| text(e.name())).collect())
}

/// Fails, naming them, when a binary's exports lack any of `required`.
pub fn check_exports(exports: &[String], required: &[&str]) -> Result<()> {
    let missing: Vec<&&str> = required.iter().filter(|r| !exports.iter().any(|e| e == *r)).collect();
    ensure!(missing.is_empty(), "does not export {missing:?}");
    Ok(())
}

/// The machines a Linux FMU binary is built for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Machine {
    /// x86-64 (`EM_X86_64`).
    X86_64,
    /// 64-bit ARM (`EM_AARCH64`).
    Aarch64,
}

impl Machine {
    fn e_machine(self) -> u16 {
        match self {
            Machine::X86_64 => object::elf::EM_X86_64,
            Machine::Aarch64 => object::elf::EM_AARCH64,
        }
    }
}

/// Every check of a Linux FMU binary: a 64-bit little-endian ELF shared object for
/// `machine`, needing no glibc newer than [`GLIBC_BASELINE`], exporting `required`.
/// Returns a one-line summary.
pub fn check_linux(elf: &[u8], machine: Machine, required: &[&str]) -> Result<String> {
    use object::read::elf::FileHeader as _;
    let file = elf_of(elf, machine)?;
    ensure!(file.elf_header().e_type(file.endian()) == object::elf::ET_DYN, "is not a shared object");
    let newest = check_glibc_baseline(elf)?;
    check_exports(&elf_exports(elf)?, required)?;
    Ok(format!("{machine:?}, needs at most {newest}, exports all {} FMI functions", required.len()))
}

/// The checks of a Linux program (a test tool, not shipped): built for `machine`,
/// needing no glibc newer than [`GLIBC_BASELINE`]; returns the newest it needs.
pub fn check_linux_program(elf: &[u8], machine: Machine) -> Result<String> {
    elf_of(elf, machine)?;
    check_glibc_baseline(elf)
}

/// `elf` parsed, if it is a 64-bit little-endian ELF file for `machine`.
fn elf_of(elf: &[u8], machine: Machine) -> Result<ElfFile64<'_, LittleEndian>> {
    use object::read::elf::FileHeader as _;
    ensure!(elf.starts_with(b"\x7fELF"), "not an ELF file");
    let file = ElfFile64::<LittleEndian>::parse(elf).context("not a readable 64-bit little-endian ELF file")?;
    let found = file.elf_header().e_machine(file.endian());
    ensure!(found == machine.e_machine(), "is built for ELF machine {found}, not {machine:?} ({})", machine.e_machine());
    Ok(file)
}

/// The DLLs a PE image (32- or 64-bit) imports, directly or delay-loaded, as written.
pub fn pe_imports(pe: &[u8]) -> Result<Vec<String>> {
    ensure!(pe.starts_with(b"MZ"), "not a PE file (no MZ header)");
    match FileKind::parse(pe).context("not a readable PE file")? {
        FileKind::Pe64 => imported_dlls::<ImageNtHeaders64>(pe),
        FileKind::Pe32 => imported_dlls::<ImageNtHeaders32>(pe),
        kind => bail!("not a PE image but {kind:?}"),
    }
}

fn imported_dlls<Pe: ImageNtHeaders>(pe: &[u8]) -> Result<Vec<String>> {
    let file = PeFile::<Pe>::parse(pe).context("not a readable PE file")?;
    let mut dlls = Vec::new();
    if let Some(table) = file.import_table()? {
        let mut descriptors = table.descriptors()?;
        while let Some(d) = descriptors.next()? {
            dlls.push(text(table.name(d.name.get(LittleEndian))?));
        }
    }
    if let Some(table) = file.data_directories().delay_load_import_table(pe, &file.section_table())? {
        let mut descriptors = table.descriptors()?;
        while let Some(d) = descriptors.next()? {
            dlls.push(text(table.name(d.dll_name_rva.get(LittleEndian))?));
        }
    }
    Ok(dlls)
}

/// Fails, naming them, when a PE image imports a DLL that is not part of Windows;
/// returns the DLLs it imports.
pub fn check_windows_imports(pe: &[u8]) -> Result<Vec<String>> {
    let dlls = pe_imports(pe)?;
    ensure!(!dlls.is_empty(), "imports no DLL at all, not even kernel32.dll");
    let foreign: Vec<&String> = dlls.iter().filter(|d| !is_windows_system_dll(d)).collect();
    if !foreign.is_empty() {
        bail!("imports DLLs that Windows does not have: {foreign:?} (all imports: {dlls:?})");
    }
    Ok(dlls)
}

fn is_windows_system_dll(name: &str) -> bool {
    let name = name.to_ascii_lowercase();
    name.starts_with("api-ms-win-") || WINDOWS_SYSTEM_DLLS.contains(&name.as_str())
}

/// A name read from a binary, as text.
pub(crate) fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[cfg(test)]
mod tests {
    //! The readers on binaries at hand, then the packaged archives themselves.

    use std::io::Read as _;

    use super::*;
    use crate::{FMUS, dist};

    #[test]
    fn glibc_versions_compare_by_number() {
        assert_eq!(glibc_version("GLIBC_2.3.4"), Some(vec![2, 3, 4]));
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
        assert_eq!(glibc_version("GCC_3.0"), None);
        assert!(glibc_version("GLIBC_2.3.4").unwrap() < GLIBC_BASELINE.to_vec());
        assert!(glibc_version("GLIBC_2.17").unwrap() <= GLIBC_BASELINE.to_vec());
        assert!(glibc_version("GLIBC_2.18").unwrap() > GLIBC_BASELINE.to_vec());
    }

    #[test]
    fn the_elf_reader_finds_what_this_test_program_needs() {
        // This test binary is linked against the host's glibc, with no baseline.
        let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let needs = elf_version_needs(&me).unwrap();
        assert!(needs.iter().any(|n| n.file == "libc.so.6" && n.version == "GLIBC_2.2.5"), "{needs:?}");
        let check = check_glibc_baseline(&me);
        let newest = needs.iter().filter_map(|n| glibc_version(&n.version)).max().unwrap();
        // Whatever the host's glibc, the check agrees with the newest version read.
        assert_eq!(check.is_ok(), newest <= GLIBC_BASELINE.to_vec(), "{check:?}");
        assert!(elf_version_needs(&me[..100]).is_err());
        assert!(elf_version_needs(b"MZ not an ELF file").is_err());
    }

    /// `elf` with the version name `from` in its dynamic string table renamed `to`
    /// (padded with NULs to the same length), as if it had been linked against it.
    fn renamed_version(elf: &[u8], from: &str, to: &str) -> Vec<u8> {
        use object::{Object as _, ObjectSection as _};
        assert!(to.len() <= from.len(), "{to} is longer than {from}");
        let file = object::File::parse(elf).unwrap();
        let (start, size) = file.section_by_name(".dynstr").unwrap().file_range().unwrap();
        let (start, size) = (start as usize, size as usize);
        let needle = format!("\0{from}\0").into_bytes();
        let at = start + elf[start..start + size].windows(needle.len()).position(|w| w == needle).unwrap() + 1;
        let mut renamed = elf.to_vec();
        renamed[at..at + from.len()].fill(0);
        renamed[at..at + to.len()].copy_from_slice(to.as_bytes());
        renamed
    }

    #[test]
    fn a_binary_linked_against_a_newer_glibc_is_refused_by_name() {
        let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let newer = renamed_version(&me, "GLIBC_2.2.5", "GLIBC_3.0");
        let needs = elf_version_needs(&newer).unwrap();
        assert!(needs.iter().any(|n| n.file == "libc.so.6" && n.version == "GLIBC_3.0"), "{needs:?}");
        let e = check_glibc_baseline(&newer).unwrap_err().to_string();
        assert!(e.contains("needs glibc newer than 2.17") && e.contains("GLIBC_3.0 (libc.so.6)"), "{e}");
    }

    #[test]
    fn a_non_system_dll_is_refused() {
        assert!(is_windows_system_dll("KERNEL32.dll") && is_windows_system_dll("api-ms-win-core-synch-l1-2-0.dll"));
        for dll in ["libgcc_s_seh-1.dll", "libwinpthread-1.dll", "vcruntime140.dll", "fmu_plant.dll"] {
            assert!(!is_windows_system_dll(dll), "{dll}");
        }
        assert!(pe_imports(b"\x7fELF").is_err());
    }

    /// The binary at `entry` in a packaged FMI 2.0 FMU.
    fn packaged(model_identifier: &str, entry: &str) -> Vec<u8> {
        packaged_in(&dist::fmu_dir(), model_identifier, entry)
    }

    /// The file at `entry` in the FMU `<model_identifier>.fmu` of the folder `dir`.
    fn packaged_in(dir: &std::path::Path, model_identifier: &str, entry: &str) -> Vec<u8> {
        let path = dir.join(format!("{model_identifier}.fmu"));
        let file = std::fs::File::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e}; package the FMUs with `cargo xtask dist`", path.display()));
        let mut archive = zip::ZipArchive::new(file).unwrap();
        let names: Vec<String> = archive.file_names().map(|n| n.unwrap().into_owned()).collect();
        let mut bytes = Vec::new();
        archive
            .by_name(entry)
            .unwrap_or_else(|_| {
                panic!(
                    "{} has no {entry} (it has {names:?}); `cargo xtask dist` without --host-only builds it",
                    path.display()
                )
            })
            .read_to_end(&mut bytes)
            .unwrap();
        bytes
    }

    #[test]
    fn every_fmu_ships_linux64_win64_and_darwin64() {
        for fmu in FMUS {
            let path = dist::fmu_dir().join(format!("{}.fmu", fmu.model_identifier));
            let archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
            let mut found: Vec<String> =
                archive.file_names().map(|n| n.unwrap().into_owned()).filter(|n| n.starts_with("binaries/")).collect();
            let id = fmu.model_identifier;
            let mut expected = vec![
                format!("binaries/linux64/{id}.so"),
                format!("binaries/win64/{id}.dll"),
                format!("binaries/darwin64/{id}.dylib"),
            ];
            expected.sort();
            found.sort();
            assert_eq!(found, expected, "{}", path.display());
        }
    }

    #[test]
    fn no_shipped_linux64_binary_needs_a_glibc_newer_than_2_17() {
        for fmu in FMUS {
            let so = packaged(fmu.model_identifier, &format!("binaries/linux64/{}.so", fmu.model_identifier));
            let newest = check_glibc_baseline(&so).unwrap_or_else(|e| panic!("{}: {e:#}", fmu.model_identifier));
            // The libraries do use glibc: a reader that saw nothing would pass anything.
            assert!(glibc_version(&newest).unwrap() >= vec![2, 2, 5], "{newest}");
            // The same library, had its newest need been newer, is refused.
            let e = check_glibc_baseline(&renamed_version(&so, &newest, "GLIBC_3.0")).unwrap_err().to_string();
            assert!(e.contains("GLIBC_3.0 (libc.so.6)"), "{}: {e}", fmu.model_identifier);
        }
    }

    #[test]
    fn every_shipped_darwin64_binary_loads_on_intel_and_apple_silicon_macs() {
        use crate::macho::{CPU_ARM64, check_darwin64, slices};
        for fmu in FMUS {
            let id = fmu.model_identifier;
            let dylib = packaged(id, &format!("binaries/darwin64/{id}.dylib"));
            check_darwin64(&dylib).unwrap_or_else(|e| panic!("{id}: {e:#}"));
            let read = slices(&dylib).unwrap();
            for s in &read {
                assert_eq!(
                    s.install_name.as_deref(),
                    Some(format!("@rpath/{id}.dylib").as_str()),
                    "no build path inside"
                );
                assert!(s.dylibs.iter().any(|d| d.starts_with("/usr/lib/libSystem")), "{:?}", s.dylibs);
            }
            // The signature check sees a changed byte of the Apple silicon code.
            use object::read::macho::{FatArch as _, MachOFatFile32};
            let fat = MachOFatFile32::parse(dylib.as_slice()).unwrap();
            let offset = fat.arches().iter().find(|a| a.cputype() == CPU_ARM64).unwrap().offset.get(object::BigEndian);
            let offset = offset as usize;
            let mut tampered = dylib.clone();
            tampered[offset + 0x2000] ^= 0xff;
            let e = check_darwin64(&tampered).unwrap_err().to_string();
            assert!(e.contains("signature does not match"), "{id}: {e}");
        }
    }

    #[test]
    fn no_shipped_win64_binary_needs_a_dll_beyond_windows() {
        for fmu in FMUS {
            let dll = packaged(fmu.model_identifier, &format!("binaries/win64/{}.dll", fmu.model_identifier));
            let imports = check_windows_imports(&dll).unwrap_or_else(|e| panic!("{}: {e:#}", fmu.model_identifier));
            let kernel32 =
                imports.iter().find(|d| d.eq_ignore_ascii_case("kernel32.dll")).expect("imports kernel32.dll");
            // The same library, had it imported MinGW's runtime instead, is refused by name.
            let (written, foreign) = (format!("{kernel32}\0").into_bytes(), b"libgcc32.dll\0");
            let mut tampered = dll.clone();
            let places: Vec<usize> =
                tampered.windows(written.len()).enumerate().filter(|(_, w)| *w == written).map(|(at, _)| at).collect();
            assert!(!places.is_empty(), "{kernel32} is not written as it was read");
            for at in places {
                tampered[at..at + foreign.len()].copy_from_slice(foreign);
            }
            let e = check_windows_imports(&tampered).unwrap_err().to_string();
            assert!(e.contains("Windows does not have: [\"libgcc32.dll\"]"), "{}: {e}", fmu.model_identifier);
        }
    }

    #[test]
    fn the_linux_check_refuses_the_wrong_machine_and_a_missing_export() {
        let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let e = check_linux(&me, Machine::Aarch64, &[]).unwrap_err().to_string();
        assert!(e.contains("not Aarch64 (183)") && e.contains("machine 62"), "{e}");
        for fmu in FMUS {
            let id = fmu.model_identifier;
            let so = packaged(id, &format!("binaries/linux64/{id}.so"));
            let exports = elf_exports(&so).unwrap();
            check_exports(&exports, FMI2_EXPORTS).unwrap_or_else(|e| panic!("{id}: {e:#}"));
            let e = check_exports(&exports, &["fmi2DoStep", "fmi2NoSuchFunction"]).unwrap_err().to_string();
            assert_eq!(e, "does not export [\"fmi2NoSuchFunction\"]");
        }
    }

    /// The FMI 3.0 platform tuples every FMI 3.0 archive ships, with the file suffix.
    const FMI3_PLATFORMS: [(&str, &str); 5] = [
        ("aarch64-darwin", "dylib"),
        ("aarch64-linux", "so"),
        ("x86_64-darwin", "dylib"),
        ("x86_64-linux", "so"),
        ("x86_64-windows", "dll"),
    ];

    #[test]
    fn every_fmi3_fmu_ships_five_platforms_and_its_fmi3_files() {
        for fmu in crate::FMUS3 {
            let id = fmu.model_identifier;
            let path = dist::fmu3_dir().join(format!("{id}.fmu"));
            let file = std::fs::File::open(&path)
                .unwrap_or_else(|e| panic!("{}: {e}; package the FMUs with `cargo xtask dist`", path.display()));
            let archive = zip::ZipArchive::new(file).unwrap();
            let names: Vec<String> = archive.file_names().map(|n| n.unwrap().into_owned()).collect();
            let mut binaries: Vec<&String> = names.iter().filter(|n| n.starts_with("binaries/")).collect();
            binaries.sort();
            let expected: Vec<String> =
                FMI3_PLATFORMS.iter().map(|(t, ext)| format!("binaries/{t}/{id}.{ext}")).collect();
            assert_eq!(binaries, expected.iter().collect::<Vec<_>>(), "{}", path.display());
            for required in ["modelDescription.xml", "terminalsAndIcons/terminalsAndIcons.xml"] {
                assert!(names.iter().any(|n| n == required), "{} has no {required}: {names:?}", path.display());
            }
            assert!(names.iter().any(|n| n.starts_with("documentation/")), "{}: {names:?}", path.display());
            let xml = String::from_utf8(packaged_in(&dist::fmu3_dir(), id, "modelDescription.xml")).unwrap();
            assert!(xml.contains("fmiVersion=\"3.0\""), "{id}: not an FMI 3.0 modelDescription");
            assert!(xml.contains(&format!("modelIdentifier=\"{id}\"")), "{id}: another modelIdentifier");
        }
    }

    #[test]
    fn every_shipped_fmi3_binary_passes_its_platforms_checks() {
        for fmu in crate::FMUS3 {
            let id = fmu.model_identifier;
            let get =
                |tuple: &str, ext: &str| packaged_in(&dist::fmu3_dir(), id, &format!("binaries/{tuple}/{id}.{ext}"));
            for (tuple, machine) in [("x86_64-linux", Machine::X86_64), ("aarch64-linux", Machine::Aarch64)] {
                let so = get(tuple, "so");
                let summary = check_linux(&so, machine, FMI3_EXPORTS).unwrap_or_else(|e| panic!("{id} {tuple}: {e:#}"));
                println!("{id} {tuple}: {summary}");
                let other = if machine == Machine::X86_64 { Machine::Aarch64 } else { Machine::X86_64 };
                assert!(check_linux(&so, other, FMI3_EXPORTS).is_err(), "{id} {tuple} passes as {other:?}");
                let newest = check_glibc_baseline(&so).unwrap();
                let e = check_glibc_baseline(&renamed_version(&so, &newest, "GLIBC_3.0")).unwrap_err().to_string();
                assert!(e.contains("GLIBC_3.0 (libc.so.6)"), "{id} {tuple}: {e}");
            }
            let dll = get("x86_64-windows", "dll");
            check_windows_imports(&dll).unwrap_or_else(|e| panic!("{id} x86_64-windows: {e:#}"));
            let exports: Vec<String> = {
                use object::Object as _;
                object::File::parse(dll.as_slice()).unwrap().exports().unwrap().iter().map(|e| text(e.name())).collect()
            };
            check_exports(&exports, FMI3_EXPORTS).unwrap_or_else(|e| panic!("{id} x86_64-windows: {e:#}"));
            for tuple in dist::DARWIN_TUPLES {
                let dylib = get(tuple, "dylib");
                crate::macho::check_thin(&dylib, tuple).unwrap_or_else(|e| panic!("{id} {tuple}: {e:#}"));
                let other = if tuple == "x86_64-darwin" { "aarch64-darwin" } else { "x86_64-darwin" };
                let e = crate::macho::check_thin(&dylib, other).unwrap_err().to_string();
                assert!(e.contains(&format!("not {other}'s")), "{id} {tuple}: {e}");
                let slice = &crate::macho::slices(&dylib).unwrap()[0];
                assert_eq!(
                    slice.install_name.as_deref(),
                    Some(format!("@rpath/{id}.dylib").as_str()),
                    "no build path inside"
                );
            }
        }
    }
}
