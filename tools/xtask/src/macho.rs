//! The darwin64 binaries as macOS loads them, read with the `object` crate: a universal
//! (fat) file with one Mach-O slice per CPU, the libraries each slice links, the
//! oldest macOS it declares, the symbols it exports, and, for Apple silicon, which
//! refuses unsigned code, its ad-hoc signature checked page by page. Also the writer
//! of the universal file, since no tool on a Linux machine makes one without an Xcode
//! and `object` only reads them.
//!
//! Every offset is checked (by `object`, or here for the signature), so a truncated or
//! foreign file is an error, never a panic.

use anyhow::{Context, Result, bail, ensure};
use object::macho::{self, MachHeader64};
use object::read::macho::{FatArch as _, LoadCommandVariant, MachHeader as _, MachOFatFile32, MachOFile64, Nlist as _};
use object::{FileKind, LittleEndian};
use sha2::{Digest, Sha256};

use crate::binaries::text;

/// `cputype` of the Intel slice a darwin64 binary carries.
pub const CPU_X86_64: u32 = macho::CPU_TYPE_X86_64;
/// `cputype` of the Apple silicon slice a darwin64 binary carries.
pub const CPU_ARM64: u32 = macho::CPU_TYPE_ARM64;

/// The oldest macOS each slice must load on: Rust's own baselines, and the first macOS
/// of Apple silicon.
pub const MACOS_BASELINES: [(u32, [u32; 2]); 2] = [(CPU_X86_64, [10, 12]), (CPU_ARM64, [11, 0])];

/// The FMI functions whose export the checks require (a library without them would
/// load and then fail at the first call).
const FMI_EXPORTS: [&str; 6] = [
    "_fmi2GetVersion",
    "_fmi2GetTypesPlatform",
    "_fmi2Instantiate",
    "_fmi2DoStep",
    "_fmi2GetReal",
    "_fmi2FreeInstance",
];

/// Slices start on 16 KiB boundaries, the page size of Apple silicon.
const FAT_ALIGN_LOG2: u32 = 14;

/// What one slice of a Mach-O file says about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Slice {
    /// The CPU it runs on (`cputype`).
    pub cpu: u32,
    /// `LC_ID_DYLIB`: the name the library gives itself.
    pub install_name: Option<String>,
    /// The libraries it links (`LC_LOAD_DYLIB`, weak, lazy, upward and re-exported ones too).
    pub dylibs: Vec<String>,
    /// The oldest macOS it declares (`LC_BUILD_VERSION` or `LC_VERSION_MIN_MACOSX`).
    pub min_macos: Option<[u32; 2]>,
    /// Names of the external symbols it defines.
    pub exports: Vec<String>,
    /// `None` unsigned; else whether every page's hash matches its code directory.
    pub signature_valid: Option<bool>,
}

/// The slices of a universal file, or the one slice of a thin 64-bit Mach-O file.
pub fn slices(data: &[u8]) -> Result<Vec<Slice>> {
    match FileKind::parse(data).context("not a Mach-O file")? {
        FileKind::MachOFat32 => {
            let fat = MachOFatFile32::parse(data).context("not a readable universal file")?;
            let count = fat.arches().len();
            ensure!(count > 0 && count < 16, "a universal file with {count} slices");
            fat.arches()
                .iter()
                .enumerate()
                .map(|(i, arch)| {
                    let slice =
                        thin_slice(arch.data(data).with_context(|| format!("slice {i} lies outside the file"))?)?;
                    ensure!(slice.cpu == arch.cputype(), "slice {i}'s CPU differs from its entry in the header");
                    Ok(slice)
                })
                .collect()
        }
        _ => Ok(vec![thin_slice(data)?]),
    }
}

/// One universal file of thin 64-bit Mach-O files, in the order given.
pub fn universal(thin: &[Vec<u8>]) -> Result<Vec<u8>> {
    ensure!(!thin.is_empty(), "no slice to put in a universal file");
    let align = 1usize << FAT_ALIGN_LOG2;
    let mut out = Vec::new();
    out.extend(macho::FAT_MAGIC.to_be_bytes());
    out.extend((thin.len() as u32).to_be_bytes());
    let mut offset = (8 + 20 * thin.len()).next_multiple_of(align);
    let mut placed = Vec::new();
    for t in thin {
        let header =
            MachHeader64::<LittleEndian>::parse(t.as_slice(), 0).context("not a 64-bit little-endian Mach-O file")?;
        let size = u32::try_from(t.len()).context("a slice over 4 GiB")?;
        let (cpu, subtype) = (header.cputype(LittleEndian), header.cpusubtype(LittleEndian));
        for field in [cpu, subtype, offset as u32, size, FAT_ALIGN_LOG2] {
            out.extend(field.to_be_bytes());
        }
        placed.push(offset);
        offset = (offset + t.len()).next_multiple_of(align);
    }
    for (t, at) in thin.iter().zip(placed) {
        out.resize(at, 0);
        out.extend(t);
    }
    Ok(out)
}

/// Fails, saying why, unless a darwin64 binary has an Intel and an Apple silicon slice
/// that each link only libraries every Mac has, load on the baseline macOS, export the
/// FMI functions and, on Apple silicon, carry a valid signature; returns a summary.
pub fn check_darwin64(data: &[u8]) -> Result<String> {
    let slices = slices(data)?;
    let name = |cpu| if cpu == CPU_ARM64 { "arm64" } else { "x86_64" };
    for (cpu, _) in MACOS_BASELINES {
        ensure!(slices.iter().any(|s| s.cpu == cpu), "no {} slice", name(cpu));
    }
    let mut summary = Vec::new();
    for (cpu, baseline) in MACOS_BASELINES {
        let s = slices.iter().find(|s| s.cpu == cpu).expect("checked above");
        summary.push(check_slice(s, baseline, &FMI_EXPORTS)?);
    }
    Ok(summary.join(", "))
}

/// The checks of [`check_darwin64`] for one thin FMI 3.0 binary of the platform
/// tuple `tuple` (`x86_64-darwin` or `aarch64-darwin`), which must export every FMI
/// 3.0 Co-Simulation function; returns a summary.
pub fn check_thin(data: &[u8], tuple: &str) -> Result<String> {
    let cpu = match tuple {
        "x86_64-darwin" => CPU_X86_64,
        "aarch64-darwin" => CPU_ARM64,
        _ => bail!("{tuple} is not a darwin platform tuple"),
    };
    ensure!(FileKind::parse(data).ok() == Some(FileKind::MachO64), "not a thin 64-bit Mach-O file");
    let s = thin_slice(data)?;
    ensure!(s.cpu == cpu, "built for CPU type {:#x}, not {tuple}'s {cpu:#x}", s.cpu);
    let baseline = MACOS_BASELINES.iter().find(|(c, _)| *c == cpu).expect("both CPUs have a baseline").1;
    let exports: Vec<String> = crate::binaries::FMI3_EXPORTS.iter().map(|f| format!("_{f}")).collect();
    check_slice(&s, baseline, &exports.iter().map(String::as_str).collect::<Vec<_>>())
}

/// One slice: system libraries only, loads on `baseline`, exports `exports`, signed
/// on Apple silicon.
fn check_slice(s: &Slice, baseline: [u32; 2], exports: &[&str]) -> Result<String> {
    let name = if s.cpu == CPU_ARM64 { "arm64" } else { "x86_64" };
    let foreign: Vec<&String> =
        s.dylibs.iter().filter(|d| !(d.starts_with("/usr/lib/") || d.starts_with("/System/Library/"))).collect();
    ensure!(foreign.is_empty(), "{name}: links libraries that macOS does not have: {foreign:?}");
    ensure!(!s.dylibs.is_empty(), "{name}: links no library at all, not even libSystem");
    let min = s.min_macos.with_context(|| format!("{name}: declares no minimum macOS"))?;
    ensure!(min <= baseline, "{name}: needs macOS {}.{}, newer than {}.{}", min[0], min[1], baseline[0], baseline[1]);
    let missing: Vec<&str> = exports.iter().copied().filter(|f| !s.exports.iter().any(|e| e == f)).collect();
    ensure!(missing.is_empty(), "{name}: does not export {missing:?}");
    if s.cpu == CPU_ARM64 {
        match s.signature_valid {
            Some(true) => {}
            Some(false) => bail!("{name}: its code signature does not match its pages"),
            None => bail!("{name}: unsigned, and Apple silicon loads signed code only"),
        }
    }
    Ok(format!("{name} (macOS ≥ {}.{})", min[0], min[1]))
}

fn thin_slice(m: &[u8]) -> Result<Slice> {
    let file = MachOFile64::<LittleEndian>::parse(m).context("not a readable 64-bit little-endian Mach-O file")?;
    let endian = file.endian();
    let mut slice = Slice {
        cpu: file.macho_header().cputype(endian),
        install_name: None,
        dylibs: Vec::new(),
        min_macos: None,
        exports: Vec::new(),
        signature_valid: None,
    };
    let mut commands = file.macho_load_commands()?;
    while let Some(command) = commands.next()? {
        match command.variant()? {
            LoadCommandVariant::Dylib(d) => slice.dylibs.push(text(command.string(endian, d.dylib.name)?)),
            LoadCommandVariant::IdDylib(d) => slice.install_name = Some(text(command.string(endian, d.dylib.name)?)),
            LoadCommandVariant::BuildVersion(b) => slice.min_macos = Some(version(b.minos.get(endian))),
            LoadCommandVariant::VersionMin(v) if command.cmd() == macho::LC_VERSION_MIN_MACOSX => {
                slice.min_macos = Some(version(v.version.get(endian)));
            }
            LoadCommandVariant::LinkeditData(l) if command.cmd() == macho::LC_CODE_SIGNATURE => {
                slice.signature_valid = Some(signature_matches(m, l.dataoff.get(endian) as usize)?);
            }
            _ => {}
        }
    }
    let symbols = file.macho_symbol_table();
    for symbol in symbols.iter() {
        // N_EXT, and N_TYPE = N_SECT: defined here, visible outside.
        if !symbol.is_stab() && symbol.n_type() & macho::N_EXT != 0 && symbol.n_type() & macho::N_TYPE == macho::N_SECT
        {
            slice.exports.push(text(symbol.name(endian, symbols.strings())?));
        }
    }
    Ok(slice)
}

/// `xxxx.yy.zz` in nibbles, as Mach-O stores versions.
fn version(v: u32) -> [u32; 2] {
    [v >> 16, (v >> 8) & 0xff]
}

/// Whether the code directory of the signature at `offset` holds the SHA-256 of every
/// page it covers: what macOS checks of an ad-hoc signature.
///
/// `object` locates the signature (`LC_CODE_SIGNATURE`) but does not read it: the
/// SuperBlob and its CodeDirectory, big-endian whatever the slice, are read here.
fn signature_matches(m: &[u8], offset: usize) -> Result<bool> {
    ensure!(be32(m, offset)? == 0xfade_0cc0, "the code signature is not a signature blob");
    let blobs = be32(m, offset + 8)? as usize;
    for i in 0..blobs {
        let blob = offset + be32(m, offset + 12 + 8 * i + 4)? as usize;
        if be32(m, blob)? != 0xfade_0c02 {
            continue;
        }
        let hash_offset = be32(m, blob + 16)? as usize;
        let slots = be32(m, blob + 28)? as usize;
        let code_limit = be32(m, blob + 32)? as usize;
        let (hash_size, hash_type, page_log2) = (byte(m, blob + 36)?, byte(m, blob + 37)?, byte(m, blob + 39)?);
        ensure!(hash_type == 2 && hash_size == 32, "a code directory hashed with type {hash_type}, not SHA-256");
        ensure!(page_log2 > 0 && page_log2 < 32, "a code directory with 2^{page_log2}-byte pages");
        let page = 1usize << page_log2;
        ensure!(slots == code_limit.div_ceil(page), "{slots} page hashes for {code_limit} bytes of code");
        let code = m.get(..code_limit).context("the signed code lies outside the file")?;
        return Ok(code.chunks(page).enumerate().all(|(k, chunk)| {
            let at = blob + hash_offset + 32 * k;
            m.get(at..at + 32).is_some_and(|h| h == Sha256::digest(chunk).as_slice())
        }));
    }
    bail!("the code signature has no code directory")
}

fn byte(data: &[u8], at: usize) -> Result<u8> {
    data.get(at).copied().with_context(|| format!("the file is cut off at byte {at}"))
}

fn be32(data: &[u8], at: usize) -> Result<u32> {
    data.get(at..at.saturating_add(4))
        .map(|b| u32::from_be_bytes(b.try_into().expect("four bytes")))
        .with_context(|| format!("the file is cut off at byte {at}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a synthesised thin Mach-O declares.
    struct Made<'a> {
        cpu: u32,
        dylibs: &'a [&'a str],
        /// `LC_BUILD_VERSION`'s minos, as `[major, minor]`.
        min_macos: Option<[u32; 2]>,
        exports: &'a [&'a str],
    }

    /// A minimal thin Mach-O: the header, LC_ID_DYLIB, one LC_LOAD_DYLIB per library,
    /// LC_BUILD_VERSION when asked, and LC_SYMTAB with the exported symbols.
    fn thin(made: &Made) -> Vec<u8> {
        let words = |fields: &[u32]| fields.iter().flat_map(|f| f.to_le_bytes()).collect::<Vec<u8>>();
        let dylib = |cmd: u32, name: &str| {
            let size = (24 + name.len() + 1).next_multiple_of(8);
            let mut c = words(&[cmd, size as u32, 24, 0, 0, 0]);
            c.extend(name.as_bytes());
            c.resize(size, 0);
            c
        };
        let mut commands = vec![dylib(macho::LC_ID_DYLIB, "@rpath/A.dylib")];
        commands.extend(made.dylibs.iter().map(|d| dylib(macho::LC_LOAD_DYLIB, d)));
        if let Some([major, minor]) = made.min_macos {
            commands.push(words(&[macho::LC_BUILD_VERSION, 24, macho::PLATFORM_MACOS, major << 16 | minor << 8, 0, 0]));
        }
        let sizeofcmds = commands.iter().map(Vec::len).sum::<usize>() + 24;
        let (symoff, nsyms) = (32 + sizeofcmds, made.exports.len());
        let mut strings = vec![0u8];
        let mut symbols = Vec::new();
        for name in made.exports {
            symbols.extend(words(&[strings.len() as u32]));
            // N_EXT | N_SECT in section 1, no description, at address 0.
            symbols.extend([macho::N_EXT | macho::N_SECT, 1, 0, 0]);
            symbols.extend(0u64.to_le_bytes());
            strings.extend(name.as_bytes());
            strings.push(0);
        }
        let stroff = symoff + 16 * nsyms;
        commands.push(words(&[macho::LC_SYMTAB, 24, symoff as u32, nsyms as u32, stroff as u32, strings.len() as u32]));
        let ncmds = commands.len() as u32;
        let mut m = words(&[macho::MH_MAGIC_64, made.cpu, 0, macho::MH_DYLIB, ncmds, sizeofcmds as u32, 0, 0]);
        m.extend(commands.concat());
        m.extend(symbols);
        m.extend(strings);
        m
    }

    const LIBSYSTEM: &str = "/usr/lib/libSystem.B.dylib";

    /// A slice that passes every check but the signature's.
    fn good(cpu: u32) -> Made<'static> {
        let min_macos = MACOS_BASELINES.iter().find(|(c, _)| *c == cpu).map(|(_, v)| *v);
        Made { cpu, dylibs: &[LIBSYSTEM], min_macos, exports: &FMI_EXPORTS }
    }

    #[test]
    fn a_universal_file_reads_back_as_its_slices() {
        let (intel, arm) = (thin(&good(CPU_X86_64)), thin(&good(CPU_ARM64)));
        let fat = universal(&[intel.clone(), arm.clone()]).unwrap();
        let read = slices(&fat).unwrap();
        assert_eq!(read, [slices(&intel).unwrap().remove(0), slices(&arm).unwrap().remove(0)]);
        assert_eq!(read[1].cpu, CPU_ARM64);
        assert_eq!(read[0].dylibs, [LIBSYSTEM]);
        assert_eq!(read[0].install_name.as_deref(), Some("@rpath/A.dylib"));
        assert_eq!(read[0].min_macos, Some([10, 12]));
        assert_eq!(read[1].min_macos, Some([11, 0]));
        assert_eq!(read[1].exports, FMI_EXPORTS);
        assert_eq!(read[1].signature_valid, None);
        // The second slice starts on a 16 KiB boundary.
        assert_eq!(be32(&fat, 8 + 20 + 8).unwrap() % (1 << 14), 0);
        // Bytes at any address read the same: a zip entry's buffer need not be aligned.
        let shifted = [&[0u8][..], &arm].concat();
        assert_eq!(slices(&shifted[1..]).unwrap(), slices(&arm).unwrap());
    }

    #[test]
    fn the_checks_refuse_what_a_mac_would() {
        let refusal = |intel: Made, arm: Made| {
            check_darwin64(&universal(&[thin(&intel), thin(&arm)]).unwrap()).unwrap_err().to_string()
        };
        // Everything right but the signature: Apple silicon refuses it.
        let e = refusal(good(CPU_X86_64), good(CPU_ARM64));
        assert!(e.contains("arm64: unsigned"), "{e}");
        let e = refusal(Made { min_macos: None, ..good(CPU_X86_64) }, good(CPU_ARM64));
        assert!(e.contains("x86_64: declares no minimum macOS"), "{e}");
        let e = refusal(good(CPU_X86_64), Made { min_macos: Some([12, 0]), ..good(CPU_ARM64) });
        assert!(e.contains("arm64: needs macOS 12.0, newer than 11.0"), "{e}");
        let e = refusal(
            Made { dylibs: &[LIBSYSTEM, "/opt/homebrew/lib/libgcc_s.1.dylib"], ..good(CPU_X86_64) },
            good(CPU_ARM64),
        );
        assert!(e.contains("does not have: [\"/opt/homebrew/lib/libgcc_s.1.dylib\"]"), "{e}");
        let e = refusal(good(CPU_X86_64), Made { dylibs: &[], ..good(CPU_ARM64) });
        assert!(e.contains("arm64: links no library at all"), "{e}");
        let e = refusal(Made { exports: &FMI_EXPORTS[1..], ..good(CPU_X86_64) }, good(CPU_ARM64));
        assert!(e.contains("x86_64: does not export [\"_fmi2GetVersion\"]"), "{e}");
        let only_intel = universal(&[thin(&good(CPU_X86_64))]).unwrap();
        assert!(check_darwin64(&only_intel).unwrap_err().to_string().contains("no arm64 slice"));
        let fat = universal(&[thin(&good(CPU_X86_64)), thin(&good(CPU_ARM64))]).unwrap();
        assert!(slices(&fat[..40]).is_err());
        assert!(slices(b"\x7fELF\x02\x01\x01\x00").is_err());
        assert!(universal(&[b"\x7fELF\x02\x01\x01\x00 not a Mach-O file at all".to_vec()]).is_err());
    }
}
