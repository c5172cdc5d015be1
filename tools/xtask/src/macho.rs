//! The darwin64 binaries as macOS loads them, read from the bytes: a universal (fat)
//! file with one Mach-O slice per CPU, the libraries each slice links, the oldest
//! macOS it declares, the symbols it exports, and, for Apple silicon, which refuses
//! unsigned code, its ad-hoc signature checked page by page. Also the writer of the
//! universal file, since no tool on a Linux machine makes one without an Xcode.
//!
//! The readers check every offset, so a truncated or foreign file is an error, never
//! a panic.

use anyhow::{Context, Result, bail, ensure};
use sha2::{Digest, Sha256};

/// `cputype` of the two slices a darwin64 binary carries.
pub const CPU_X86_64: u32 = 0x0100_0007;
pub const CPU_ARM64: u32 = 0x0100_000c;

/// The oldest macOS each slice must load on: Rust's own baselines, and the first macOS
/// of Apple silicon.
pub const MACOS_BASELINES: [(u32, [u32; 2]); 2] = [(CPU_X86_64, [10, 12]), (CPU_ARM64, [11, 0])];

/// The FMI functions whose export the checks require (a library without them would
/// load and then fail at the first call).
const FMI_EXPORTS: [&str; 6] =
    ["_fmi2GetVersion", "_fmi2GetTypesPlatform", "_fmi2Instantiate", "_fmi2DoStep", "_fmi2GetReal", "_fmi2FreeInstance"];

const FAT_MAGIC: u32 = 0xcafe_babe;
const MH_MAGIC_64: u32 = 0xfeed_facf;
/// Slices start on 16 KiB boundaries, the page size of Apple silicon.
const FAT_ALIGN_LOG2: u32 = 14;

/// What one slice of a Mach-O file says about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Slice {
    pub cpu: u32,
    /// `LC_ID_DYLIB`: the name the library gives itself.
    pub install_name: Option<String>,
    /// The libraries it links (`LC_LOAD_DYLIB`, weak and re-exported ones too).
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
    match be32(data, 0)? {
        FAT_MAGIC => {
            let count = be32(data, 4)? as usize;
            ensure!(count > 0 && count < 16, "a universal file with {count} slices");
            (0..count)
                .map(|i| {
                    let entry = 8 + 20 * i;
                    let (offset, size) = (be32(data, entry + 8)? as usize, be32(data, entry + 12)? as usize);
                    let thin = data.get(offset..offset.saturating_add(size)).context("a slice lies outside the file")?;
                    let slice = thin_slice(thin)?;
                    ensure!(slice.cpu == be32(data, entry)?, "slice {i}'s CPU differs from its entry in the header");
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
    out.extend(FAT_MAGIC.to_be_bytes());
    out.extend((thin.len() as u32).to_be_bytes());
    let mut offset = (8 + 20 * thin.len()).next_multiple_of(align);
    let mut placed = Vec::new();
    for t in thin {
        ensure!(le32(t, 0)? == MH_MAGIC_64, "not a 64-bit Mach-O file");
        let size = u32::try_from(t.len()).context("a slice over 4 GiB")?;
        for field in [le32(t, 4)?, le32(t, 8)?, offset as u32, size, FAT_ALIGN_LOG2] {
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
        let name = name(cpu);
        let s = slices.iter().find(|s| s.cpu == cpu).expect("checked above");
        let foreign: Vec<&String> =
            s.dylibs.iter().filter(|d| !(d.starts_with("/usr/lib/") || d.starts_with("/System/Library/"))).collect();
        ensure!(foreign.is_empty(), "{name}: links libraries that macOS does not have: {foreign:?}");
        ensure!(!s.dylibs.is_empty(), "{name}: links no library at all, not even libSystem");
        let min = s.min_macos.with_context(|| format!("{name}: declares no minimum macOS"))?;
        ensure!(min <= baseline, "{name}: needs macOS {}.{}, newer than {}.{}", min[0], min[1], baseline[0], baseline[1]);
        let missing: Vec<&str> = FMI_EXPORTS.iter().copied().filter(|f| !s.exports.iter().any(|e| e == f)).collect();
        ensure!(missing.is_empty(), "{name}: does not export {missing:?}");
        if cpu == CPU_ARM64 {
            match s.signature_valid {
                Some(true) => {}
                Some(false) => bail!("{name}: its code signature does not match its pages"),
                None => bail!("{name}: unsigned, and Apple silicon loads signed code only"),
            }
        }
        summary.push(format!("{name} (macOS ≥ {}.{})", min[0], min[1]));
    }
    Ok(summary.join(", "))
}

fn thin_slice(m: &[u8]) -> Result<Slice> {
    ensure!(le32(m, 0)? == MH_MAGIC_64, "not a 64-bit little-endian Mach-O file");
    let mut slice = Slice {
        cpu: le32(m, 4)?,
        install_name: None,
        dylibs: Vec::new(),
        min_macos: None,
        exports: Vec::new(),
        signature_valid: None,
    };
    let commands = le32(m, 16)? as usize;
    let mut at = 32;
    for _ in 0..commands {
        let (cmd, size) = (le32(m, at)?, le32(m, at + 4)? as usize);
        ensure!(size >= 8, "a load command of {size} bytes");
        match cmd {
            // LC_LOAD_DYLIB, LC_LOAD_WEAK_DYLIB, LC_REEXPORT_DYLIB; then LC_ID_DYLIB
            0xc | 0x8000_0018 | 0x8000_001f => slice.dylibs.push(load_command_string(m, at, size)?),
            0xd => slice.install_name = Some(load_command_string(m, at, size)?),
            // LC_BUILD_VERSION (minos after the platform), LC_VERSION_MIN_MACOSX
            0x32 => slice.min_macos = Some(version(le32(m, at + 12)?)),
            0x24 => slice.min_macos = Some(version(le32(m, at + 8)?)),
            0x2 => slice.exports = external_symbols(m, at)?,
            0x1d => slice.signature_valid = Some(signature_matches(m, le32(m, at + 8)? as usize)?),
            _ => {}
        }
        at += size;
    }
    Ok(slice)
}

/// The string a dylib load command names, at the offset its first field gives.
fn load_command_string(m: &[u8], at: usize, size: usize) -> Result<String> {
    let offset = le32(m, at + 8)? as usize;
    ensure!(offset < size, "a library name outside its load command");
    let bytes = m.get(at + offset..at + size).context("a load command outside the file")?;
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    Ok(String::from_utf8_lossy(&bytes[..end]).into_owned())
}

/// `xxxx.yy.zz` in nibbles, as Mach-O stores versions.
fn version(v: u32) -> [u32; 2] {
    [v >> 16, (v >> 8) & 0xff]
}

/// The names of the defined external symbols of an `LC_SYMTAB` at `at`.
fn external_symbols(m: &[u8], at: usize) -> Result<Vec<String>> {
    let (symbols, count) = (le32(m, at + 8)? as usize, le32(m, at + 12)? as usize);
    let (strings, strings_size) = (le32(m, at + 16)? as usize, le32(m, at + 20)? as usize);
    let table = m.get(strings..strings.saturating_add(strings_size)).context("the string table lies outside the file")?;
    let mut names = Vec::new();
    for i in 0..count {
        let entry = symbols + 16 * i;
        let kind = *m.get(entry + 4).context("the symbol table lies outside the file")?;
        // N_EXT, and N_TYPE = N_SECT: defined here, visible outside.
        if kind & 0x01 != 0 && kind & 0x0e == 0x0e {
            let name = le32(m, entry)? as usize;
            let rest = table.get(name..).context("a symbol name outside the string table")?;
            let end = rest.iter().position(|&b| b == 0).context("a symbol name is not NUL-terminated")?;
            names.push(String::from_utf8_lossy(&rest[..end]).into_owned());
        }
    }
    Ok(names)
}

/// Whether the code directory of the signature at `offset` holds the SHA-256 of every
/// page it covers: what macOS checks of an ad-hoc signature.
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
    crate::binaries::bytes(data, at).map(u32::from_be_bytes)
}

fn le32(data: &[u8], at: usize) -> Result<u32> {
    crate::binaries::bytes(data, at).map(u32::from_le_bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal thin Mach-O: the header, one LC_ID_DYLIB and one LC_LOAD_DYLIB.
    fn thin(cpu: u32, id: &str) -> Vec<u8> {
        let command = |cmd: u32, name: &str| {
            let size = (24 + name.len() + 1).next_multiple_of(8);
            let mut c = Vec::new();
            for field in [cmd, size as u32, 24, 0, 0, 0] {
                c.extend(field.to_le_bytes());
            }
            c.extend(name.as_bytes());
            c.resize(size, 0);
            c
        };
        let commands = [command(0xd, id), command(0xc, "/usr/lib/libSystem.B.dylib")].concat();
        let mut m = Vec::new();
        for field in [MH_MAGIC_64, cpu, 0, 6, 2, commands.len() as u32, 0, 0] {
            m.extend(field.to_le_bytes());
        }
        m.extend(commands);
        m
    }

    #[test]
    fn a_universal_file_reads_back_as_its_slices() {
        let (intel, arm) = (thin(CPU_X86_64, "@rpath/A.dylib"), thin(CPU_ARM64, "@rpath/A.dylib"));
        let fat = universal(&[intel.clone(), arm.clone()]).unwrap();
        let read = slices(&fat).unwrap();
        assert_eq!(read, [slices(&intel).unwrap().remove(0), slices(&arm).unwrap().remove(0)]);
        assert_eq!(read[1].cpu, CPU_ARM64);
        assert_eq!(read[0].dylibs, ["/usr/lib/libSystem.B.dylib"]);
        assert_eq!(read[0].install_name.as_deref(), Some("@rpath/A.dylib"));
        // The second slice starts on a 16 KiB boundary.
        assert_eq!(be32(&fat, 8 + 20 + 8).unwrap() % (1 << 14), 0);
    }

    #[test]
    fn the_checks_refuse_what_a_mac_would() {
        let fat = universal(&[thin(CPU_X86_64, "@rpath/A.dylib"), thin(CPU_ARM64, "@rpath/A.dylib")]).unwrap();
        // No minimum macOS, no exports, no signature: each named.
        let e = check_darwin64(&fat).unwrap_err().to_string();
        assert!(e.contains("declares no minimum macOS"), "{e}");
        let only_intel = universal(&[thin(CPU_X86_64, "@rpath/A.dylib")]).unwrap();
        assert!(check_darwin64(&only_intel).unwrap_err().to_string().contains("no arm64 slice"));
        assert!(slices(&fat[..40]).is_err());
        assert!(slices(b"\x7fELF\x02\x01\x01\x00").is_err());
    }
}
