//! What a shipped binary needs from the system that loads it, read from the file
//! itself: the glibc versions an ELF shared object requires (`.gnu.version_r`) and the
//! DLLs a PE image imports (import and delay-import directories). `dist` refuses a
//! cross build that needs more than the baseline, and the tests check the packaged
//! archives with the same readers.
//!
//! Both readers take the file as bytes and check every offset, so a truncated or
//! foreign file is an error, never a panic.

use anyhow::{Context, Result, bail, ensure};

/// The newest glibc a shipped linux64 binary may need: the manylinux2014 baseline
/// (RHEL/CentOS 7), which RHEL 8, SLES 15 and Ubuntu 20.04 all exceed.
pub const GLIBC_BASELINE: [u32; 2] = [2, 17];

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
    pub file: String,
    pub version: String,
}

/// Every version requirement in the `.gnu.version_r` section of a 64-bit
/// little-endian ELF file (empty when it has none).
pub fn elf_version_needs(elf: &[u8]) -> Result<Vec<VersionNeed>> {
    ensure!(elf.get(..4) == Some(b"\x7fELF".as_slice()), "not an ELF file");
    ensure!(elf.get(4) == Some(&2) && elf.get(5) == Some(&1), "not a 64-bit little-endian ELF file");
    let section_offset = u64_at(elf, 0x28)? as usize;
    let entry_size = u16_at(elf, 0x3a)? as usize;
    let count = u16_at(elf, 0x3c)? as usize;
    ensure!(count > 0 && entry_size >= 0x40, "the ELF file has no section headers");
    let header = |i: usize| section_offset + i * entry_size;
    const SHT_GNU_VERNEED: u32 = 0x6fff_fffe;
    let mut needs = Vec::new();
    for i in 0..count {
        if u32_at(elf, header(i) + 4)? != SHT_GNU_VERNEED {
            continue;
        }
        let (start, size) = (u64_at(elf, header(i) + 0x18)? as usize, u64_at(elf, header(i) + 0x20)? as usize);
        let section = elf.get(start..start.saturating_add(size)).context("the version section lies outside the file")?;
        let strings_index = u32_at(elf, header(i) + 0x28)? as usize;
        ensure!(strings_index < count, "the version section names no string table");
        let strings_offset = u64_at(elf, header(strings_index) + 0x18)? as usize;
        let strings_size = u64_at(elf, header(strings_index) + 0x20)? as usize;
        let strings = elf
            .get(strings_offset..strings_offset.saturating_add(strings_size))
            .context("the string table lies outside the file")?;
        // Verneed entries (16 bytes), each heading a chain of Vernaux entries (16 bytes);
        // the chains are linked by byte offsets, bounded here by the section's size.
        let mut need = 0usize;
        for _ in 0..section.len() / 16 + 1 {
            let aux_count = u16_at(section, need + 2)?;
            let file = c_string(strings, u32_at(section, need + 4)? as usize)?;
            let mut aux = need + u32_at(section, need + 8)? as usize;
            for _ in 0..aux_count {
                let version = c_string(strings, u32_at(section, aux + 8)? as usize)?;
                needs.push(VersionNeed { file: file.clone(), version });
                aux += u32_at(section, aux + 12)? as usize;
            }
            match u32_at(section, need + 12)? {
                0 => break,
                next => need += next as usize,
            }
        }
    }
    Ok(needs)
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

/// The DLLs a PE image (32- or 64-bit) imports, directly or delay-loaded, as written.
pub fn pe_imports(pe: &[u8]) -> Result<Vec<String>> {
    ensure!(pe.get(..2) == Some(b"MZ".as_slice()), "not a PE file (no MZ header)");
    let header = u32_at(pe, 0x3c)? as usize;
    ensure!(pe.get(header..header + 4) == Some(b"PE\0\0".as_slice()), "not a PE file (no PE signature)");
    let sections = u16_at(pe, header + 6)? as usize;
    let optional = header + 24;
    let optional_size = u16_at(pe, header + 20)? as usize;
    let directories = match u16_at(pe, optional)? {
        0x20b => optional + 112,
        0x10b => optional + 96,
        magic => bail!("unknown PE optional header magic {magic:#x}"),
    };
    let directory_count = u32_at(pe, directories - 4)? as usize;
    let table = optional + optional_size;
    // An RVA is an address in the loaded image: find the section holding it.
    let file_offset = |rva: usize| -> Result<usize> {
        for i in 0..sections {
            let s = table + i * 40;
            let (size, address) = (u32_at(pe, s + 8)? as usize, u32_at(pe, s + 12)? as usize);
            let (raw_size, raw) = (u32_at(pe, s + 16)? as usize, u32_at(pe, s + 20)? as usize);
            if (address..address + size.max(raw_size)).contains(&rva) {
                return Ok(raw + (rva - address));
            }
        }
        bail!("address {rva:#x} lies in no section")
    };
    let mut dlls = Vec::new();
    // (directory index, descriptor size, offset of the name's RVA in a descriptor)
    for (index, descriptor_size, name_field) in [(1, 20, 12), (13, 32, 4)] {
        if index >= directory_count {
            continue;
        }
        let rva = u32_at(pe, directories + index * 8)? as usize;
        if rva == 0 {
            continue;
        }
        let mut descriptor = file_offset(rva)?;
        loop {
            let entry = pe.get(descriptor..descriptor + descriptor_size).context("an import descriptor is cut off")?;
            if entry.iter().all(|&b| b == 0) {
                break;
            }
            let name = file_offset(u32_at(pe, descriptor + name_field)? as usize)?;
            dlls.push(c_string(pe, name)?);
            descriptor += descriptor_size;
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

pub(crate) fn bytes<const N: usize>(data: &[u8], at: usize) -> Result<[u8; N]> {
    data.get(at..at.saturating_add(N))
        .and_then(|b| b.try_into().ok())
        .with_context(|| format!("the file is cut off at byte {at}"))
}

fn u16_at(data: &[u8], at: usize) -> Result<u16> {
    bytes(data, at).map(u16::from_le_bytes)
}

fn u32_at(data: &[u8], at: usize) -> Result<u32> {
    bytes(data, at).map(u32::from_le_bytes)
}

fn u64_at(data: &[u8], at: usize) -> Result<u64> {
    bytes(data, at).map(u64::from_le_bytes)
}

fn c_string(data: &[u8], at: usize) -> Result<String> {
    let rest = data.get(at..).with_context(|| format!("a name at byte {at} lies outside the file"))?;
    let end = rest.iter().position(|&b| b == 0).context("a name is not NUL-terminated")?;
    Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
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

    #[test]
    fn a_non_system_dll_is_refused() {
        assert!(is_windows_system_dll("KERNEL32.dll") && is_windows_system_dll("api-ms-win-core-synch-l1-2-0.dll"));
        for dll in ["libgcc_s_seh-1.dll", "libwinpthread-1.dll", "vcruntime140.dll", "fmu_plant.dll"] {
            assert!(!is_windows_system_dll(dll), "{dll}");
        }
        assert!(pe_imports(b"\x7fELF").is_err());
    }

    /// The binary at `entry` in a packaged FMU.
    fn packaged(model_identifier: &str, entry: &str) -> Vec<u8> {
        let path = dist::fmu_dir().join(format!("{model_identifier}.fmu"));
        let file = std::fs::File::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e}; package the FMUs with `cargo xtask dist`", path.display()));
        let mut archive = zip::ZipArchive::new(file).unwrap();
        let names: Vec<String> = archive.file_names().map(|n| n.unwrap().into_owned()).collect();
        let mut bytes = Vec::new();
        archive
            .by_name(entry)
            .unwrap_or_else(|_| {
                panic!("{} has no {entry} (it has {names:?}); `cargo xtask dist` without --host-only builds it", path.display())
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
                assert_eq!(s.install_name.as_deref(), Some(format!("@rpath/{id}.dylib").as_str()), "no build path inside");
                assert!(s.dylibs.iter().any(|d| d.starts_with("/usr/lib/libSystem")), "{:?}", s.dylibs);
            }
            // The signature check sees a changed byte of the Apple silicon code.
            let fat_entry = 8 + 20 * read.iter().position(|s| s.cpu == CPU_ARM64).unwrap();
            let offset = u32::from_be_bytes(dylib[fat_entry + 8..fat_entry + 12].try_into().unwrap()) as usize;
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
            assert!(imports.iter().any(|d| d.eq_ignore_ascii_case("kernel32.dll")), "{imports:?}");
        }
    }
}
