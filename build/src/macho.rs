//! The macOS libraries of the darwin64 route (build/launcher/src/macos.rs): the universal
//! file of FMI 2.0's `binaries/darwin64/`, and the checks of every slice, read with the
//! `object` crate (the packager cannot load a Mach-O file on Linux):
//! - a 64-bit `MH_DYLIB` of the expected CPU, install name (`LC_ID_DYLIB`) `@rpath/<model>.dylib`;
//! - it links only `/usr/lib/libSystem.B.dylib`, has no `LC_RPATH`, and its `LC_BUILD_VERSION`
//!   says macOS with minos 11.0;
//! - it exports exactly the FMI functions of the interface, read twice: from dyld's export
//!   trie and from the symbol table;
//! - its code signature (required on arm64, which runs no unsigned code) is valid: the
//!   CodeDirectory's hash of every page of the file up to the signature, and of each special
//!   slot, is recomputed ([`sha256`]) and compared.
//!
//! tests/python/test_macos_binary.py checks the packaged files again with a second parser (LIEF).

use object::macho;
use object::read::macho::{FatArch, MachHeader, MachOFatFile32, MachOFile64};
use object::{Endianness, Object};
use std::collections::BTreeSet;

/// The one library the dylib may link: the C library, system calls and threads of macOS.
pub const LIBSYSTEM: &str = "/usr/lib/libSystem.B.dylib";

/// The oldest macOS the libraries are built for, as LC_BUILD_VERSION encodes it (11.0.0).
pub const MIN_OS: u32 = 11 << 16;

/// The alignment of each slice in the universal file: 2^14, the arm64 page size.
pub const FAT_ALIGN: u32 = 14;

/// What the FMU library exports beside the FMI functions (with `-Zdefault-visibility=hidden`
/// nothing else): the Mach-O header of the image under its two names, which zig's linker
/// always exports from a dylib, and the two weak definitions of the Rust standard library's
/// `@available` support (`std::sys::platform_version`), which it defines public for C code
/// linked with it.
pub const ALWAYS_EXPORTED: &[&str] = &[
    "__mh_dylib_header",
    "___dso_handle",
    "___isOSVersionAtLeast",
    "___isPlatformVersionAtLeast",
];

/// What the checks found, for the log line.
#[derive(Debug, PartialEq)]
pub struct Summary {
    pub arch: &'static str,
    pub exports: usize,
    /// `Some((pages, identifier))` when the slice is signed.
    pub signature: Option<(usize, String)>,
}

/// The CPU of a slice: its name, Mach-O cputype and cpusubtype.
pub fn cpu(data: &[u8]) -> Result<(&'static str, u32, u32), String> {
    let header = macho::MachHeader64::<Endianness>::parse(data, 0)
        .map_err(|e| format!("not a 64-bit Mach-O file: {e}"))?;
    let endian = header
        .endian()
        .map_err(|e| format!("not a 64-bit Mach-O file: {e}"))?;
    let (cputype, sub) = (header.cputype(endian), header.cpusubtype(endian));
    let (name, all) = match cputype {
        macho::CPU_TYPE_ARM64 => ("arm64", macho::CPU_SUBTYPE_ARM64_ALL),
        macho::CPU_TYPE_X86_64 => ("x86_64", macho::CPU_SUBTYPE_X86_64_ALL),
        t => return Err(format!("cputype {t:#x} is neither arm64 nor x86_64")),
    };
    // The capability bits (the high byte: CPU_SUBTYPE_LIB64, arm64e's pointer-auth ABI
    // version) aside, the subtype must be the plain one: an arm64e slice, say, would be
    // packaged as arm64 and not load in an arm64 process.
    if sub & !macho::CPU_SUBTYPE_MASK != all {
        return Err(format!(
            "the {name} file's cpusubtype is {sub:#x}, not {name}'s generic subtype {all:#x} (CPU_SUBTYPE_{}_ALL)",
            name.to_uppercase()
        ));
    }
    Ok((name, cputype, sub))
}

/// The universal (fat) file of the thin Mach-O files `slices`: `FAT_MAGIC`, then per slice
/// cputype, cpusubtype, offset, size and alignment (big-endian), and each slice at the next
/// multiple of 2^[`FAT_ALIGN`], in the order given.
pub fn universal(slices: &[&[u8]]) -> Result<Vec<u8>, String> {
    if slices.is_empty() {
        return Err("a universal file needs at least one slice".into());
    }
    let align = 1usize << FAT_ALIGN;
    let mut out = Vec::new();
    out.extend(macho::FAT_MAGIC.to_be_bytes());
    out.extend((slices.len() as u32).to_be_bytes());
    let mut offset = (8 + 20 * slices.len()).next_multiple_of(align);
    let mut seen = BTreeSet::new();
    let mut layout = vec![];
    for s in slices {
        let (name, cputype, sub) = cpu(s)?;
        if !seen.insert(cputype) {
            return Err(format!("two {name} slices for one universal file"));
        }
        let (off, size) = (u32::try_from(offset), u32::try_from(s.len()));
        let (Ok(off), Ok(size)) = (off, size) else {
            return Err("a universal file with 32-bit offsets holds at most 4 GB".into());
        };
        for v in [cputype, sub, off, size, FAT_ALIGN] {
            out.extend(v.to_be_bytes());
        }
        layout.push(offset);
        offset = (offset + s.len()).next_multiple_of(align);
    }
    for (s, at) in slices.iter().zip(layout) {
        out.resize(at, 0);
        out.extend_from_slice(s);
    }
    Ok(out)
}

/// Checks that the universal file `fat` holds exactly the thin files `thin`, byte for byte,
/// each aligned to 2^[`FAT_ALIGN`] and named by its own cputype.
pub fn check_universal(fat: &[u8], thin: &[&[u8]]) -> Result<(), String> {
    let file = MachOFatFile32::parse(fat).map_err(|e| format!("not a universal file: {e}"))?;
    let arches = file.arches();
    if arches.len() != thin.len() {
        return Err(format!(
            "the universal file has {} slices, not {}",
            arches.len(),
            thin.len()
        ));
    }
    for (arch, want) in arches.iter().zip(thin) {
        let data = arch
            .data(fat)
            .map_err(|e| format!("a slice of the universal file: {e}"))?;
        let (name, cputype, sub) = cpu(want)?;
        if arch.cputype() != cputype || arch.cpusubtype() != sub {
            return Err(format!(
                "the universal file's entry for {name} says cputype {:#x}/{:#x}",
                arch.cputype(),
                arch.cpusubtype()
            ));
        }
        if arch.align() != FAT_ALIGN || arch.offset() % (1 << FAT_ALIGN) != 0 {
            return Err(format!("the {name} slice is not aligned to 2^{FAT_ALIGN}"));
        }
        if data != *want {
            return Err(format!(
                "the {name} slice differs from the thin {name} library"
            ));
        }
    }
    Ok(())
}

/// Checks the thin dylib `data` against the exported C names `expected` (without Mach-O's
/// leading underscore), the other exported symbols `extra` (as Mach-O spells them) and the
/// install name `install_name`.
pub fn check_dylib(
    data: &[u8],
    expected: &[&str],
    extra: &[&str],
    install_name: &str,
) -> Result<Summary, String> {
    let (arch, _, _) = cpu(data)?;
    let file = MachOFile64::<Endianness>::parse(data)
        .map_err(|e| format!("not a 64-bit Mach-O file: {e}"))?;
    let endian = file.endian();
    let header = file.macho_header();
    if header.filetype(endian) != macho::MH_DYLIB {
        return Err(format!(
            "filetype {} is not MH_DYLIB",
            header.filetype(endian)
        ));
    }
    let mut commands = header
        .load_commands(endian, data, 0)
        .map_err(|e| format!("load commands: {e}"))?;
    let (mut id, mut libs, mut builds) = (vec![], vec![], vec![]);
    let (mut trie, mut signature, mut text) = (None, None, None);
    while let Some(lc) = commands.next().map_err(|e| format!("load commands: {e}"))? {
        let name_of = || {
            let d = lc
                .data::<macho::DylibCommand<Endianness>>()
                .map_err(|e| format!("a dylib command: {e}"))?;
            lc.string(endian, d.dylib.name)
                .map(|s| String::from_utf8_lossy(s).into_owned())
                .map_err(|e| format!("a dylib name: {e}"))
        };
        let linkedit = || {
            lc.data::<macho::LinkeditDataCommand<Endianness>>()
                .map(|c| (c.dataoff.get(endian), c.datasize.get(endian)))
                .map_err(|e| format!("a linkedit command: {e}"))
        };
        match lc.cmd() {
            macho::LC_ID_DYLIB => id.push(name_of()?),
            macho::LC_LOAD_DYLIB
            | macho::LC_LOAD_WEAK_DYLIB
            | macho::LC_REEXPORT_DYLIB
            | macho::LC_LAZY_LOAD_DYLIB
            | macho::LC_LOAD_UPWARD_DYLIB => libs.push(name_of()?),
            macho::LC_RPATH => return Err("the dylib carries an LC_RPATH".into()),
            macho::LC_VERSION_MIN_MACOSX => {
                return Err("LC_VERSION_MIN_MACOSX instead of LC_BUILD_VERSION".into())
            }
            macho::LC_BUILD_VERSION => {
                let b = lc
                    .data::<macho::BuildVersionCommand<Endianness>>()
                    .map_err(|e| format!("LC_BUILD_VERSION: {e}"))?;
                builds.push((b.platform.get(endian), b.minos.get(endian)));
            }
            macho::LC_DYLD_EXPORTS_TRIE => trie = Some(linkedit()?),
            macho::LC_DYLD_INFO | macho::LC_DYLD_INFO_ONLY => {
                let d = lc
                    .data::<macho::DyldInfoCommand<Endianness>>()
                    .map_err(|e| format!("LC_DYLD_INFO: {e}"))?;
                if d.export_size.get(endian) != 0 {
                    trie = Some((d.export_off.get(endian), d.export_size.get(endian)));
                }
            }
            macho::LC_CODE_SIGNATURE => signature = Some(linkedit()?),
            macho::LC_SEGMENT_64 => {
                if let Some((seg, _)) =
                    lc.segment_64().map_err(|e| format!("LC_SEGMENT_64: {e}"))?
                {
                    if seg.segname == *b"__TEXT\0\0\0\0\0\0\0\0\0\0" {
                        text = Some((seg.fileoff.get(endian), seg.filesize.get(endian)));
                    }
                }
            }
            _ => {}
        }
    }
    if id != [install_name] {
        return Err(format!(
            "the install name (LC_ID_DYLIB) is {id:?}, not {install_name:?}"
        ));
    }
    if libs != [LIBSYSTEM] {
        return Err(format!(
            "the dylib links {libs:?}; only {LIBSYSTEM} is allowed"
        ));
    }
    if builds != [(macho::PLATFORM_MACOS, MIN_OS)] {
        let shown: Vec<String> = builds
            .iter()
            .map(|(p, v)| {
                format!(
                    "platform {p} minos {}.{}.{}",
                    v >> 16,
                    (v >> 8) & 0xff,
                    v & 0xff
                )
            })
            .collect();
        return Err(format!(
            "LC_BUILD_VERSION says {shown:?}, not macOS (platform 1) with minos 11.0.0"
        ));
    }
    // The exports, from dyld's trie and from the symbol table: both must be the FMI functions.
    let want: BTreeSet<String> = expected
        .iter()
        .map(|n| format!("_{n}"))
        .chain(extra.iter().map(|s| s.to_string()))
        .collect();
    let (off, size) = trie.ok_or("the dylib has no export trie")?;
    let bytes = range(data, off, size).ok_or("the export trie lies outside the file")?;
    let from_trie: BTreeSet<String> = export_trie(bytes)?.into_iter().collect();
    let from_symtab: BTreeSet<String> = file
        .exports()
        .map_err(|e| format!("the symbol table: {e}"))?
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect();
    for (what, got) in [
        ("dylib's export trie", &from_trie),
        ("dylib's symbol table", &from_symtab),
    ] {
        crate::exports::compare(what, got, &want)?;
    }
    let signature = match signature {
        Some((off, size)) => Some(verify_signature(data, off, size, text)?),
        None if arch == "arm64" => {
            return Err("the arm64 slice has no code signature (LC_CODE_SIGNATURE)".into())
        }
        None => None,
    };
    Ok(Summary {
        arch,
        exports: from_trie.len(),
        signature,
    })
}

fn range(data: &[u8], off: u32, size: u32) -> Option<&[u8]> {
    data.get(off as usize..(off as usize).checked_add(size as usize)?)
}

fn uleb(data: &[u8], at: &mut usize) -> Result<u64, String> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let b = *data
            .get(*at)
            .ok_or("the export trie ends inside a number")?;
        *at += 1;
        v |= u64::from(b & 0x7f) << shift;
        if b & 0x80 == 0 {
            return Ok(v);
        }
    }
    Err("a number of the export trie is longer than 64 bits".into())
}

/// The names in dyld's export trie `trie` (`LC_DYLD_EXPORTS_TRIE`): each node holds its
/// terminal information (a ULEB128 size, then that many bytes; size 0 for no symbol) and its
/// edges (a count byte, then for each edge a NUL-terminated label and the ULEB128 offset of
/// the child). A symbol's name is the labels on its path.
pub fn export_trie(trie: &[u8]) -> Result<Vec<String>, String> {
    let mut names = vec![];
    let mut visited = BTreeSet::new();
    let mut stack = vec![(0usize, Vec::<u8>::new())];
    while let Some((node, prefix)) = stack.pop() {
        if !visited.insert(node) {
            return Err(format!("the export trie visits offset {node} twice"));
        }
        let mut at = node;
        let terminal = uleb(trie, &mut at)? as usize;
        if terminal > 0 {
            names.push(String::from_utf8_lossy(&prefix).into_owned());
        }
        at = at
            .checked_add(terminal)
            .filter(|&a| a < trie.len())
            .ok_or("an export trie node runs past the trie")?;
        let edges = trie[at];
        at += 1;
        for _ in 0..edges {
            let len = trie[at.min(trie.len())..]
                .iter()
                .position(|&b| b == 0)
                .ok_or("an edge label of the export trie is not terminated")?;
            let mut name = prefix.clone();
            name.extend_from_slice(&trie[at..at + len]);
            at += len + 1;
            let child = uleb(trie, &mut at)? as usize;
            if child >= trie.len() {
                return Err(format!(
                    "an export trie edge points past the trie ({child})"
                ));
            }
            stack.push((child, name));
        }
    }
    names.sort();
    Ok(names)
}

const CSMAGIC_EMBEDDED_SIGNATURE: u32 = 0xfade_0cc0;
const CSMAGIC_CODEDIRECTORY: u32 = 0xfade_0c02;
const CSSLOT_CODEDIRECTORY: u32 = 0;
const CSSLOT_ALTERNATE_CODEDIRECTORIES: u32 = 0x1000;
const CS_HASHTYPE_SHA256: u8 = 2;
const CS_HASHTYPE_SHA256_TRUNCATED: u8 = 3;
/// The special slots whose content is a blob of the signature itself (requirements,
/// entitlements, DER entitlements); the others name files outside a dylib (Info.plist,
/// resources) and must hash as zeros.
const BLOB_SLOTS: &[u32] = &[2, 5, 7];

fn be32(data: &[u8], at: usize) -> Result<u32, String> {
    data.get(at..at + 4)
        .map(|b| u32::from_be_bytes(b.try_into().unwrap_or_default()))
        .ok_or_else(|| format!("the code signature ends at {at}"))
}

/// Verifies the embedded code signature at `off`, `size` of the file `data`: the SuperBlob,
/// each CodeDirectory in it (the primary and any alternates), the hash of each page of the
/// file up to the signature and of each special slot. `text` is the __TEXT segment's file
/// range, which the CodeDirectory's executable segment must name. Returns the number of
/// pages and the signature's identifier.
pub fn verify_signature(
    data: &[u8],
    off: u32,
    size: u32,
    text: Option<(u64, u64)>,
) -> Result<(usize, String), String> {
    let blob = range(data, off, size).ok_or("the code signature lies outside the file")?;
    // The signature is the last thing in the file: bytes after it would be signed by nothing.
    if off as usize + size as usize != data.len() {
        return Err(format!(
            "the code signature ends at {}, not at the end of the file ({})",
            off as usize + size as usize,
            data.len()
        ));
    }
    if !off.is_multiple_of(16) {
        return Err(format!(
            "the code signature at {off} is not 16-byte aligned"
        ));
    }
    if be32(blob, 0)? != CSMAGIC_EMBEDDED_SIGNATURE {
        return Err(format!(
            "the code signature's magic is {:#x}, not an embedded signature",
            be32(blob, 0)?
        ));
    }
    let length = be32(blob, 4)? as usize;
    if length > blob.len() {
        return Err("the signature's SuperBlob is longer than LC_CODE_SIGNATURE".into());
    }
    let blob = &blob[..length];
    let count = be32(blob, 8)? as usize;
    let mut index = vec![];
    for i in 0..count {
        let (kind, at) = (be32(blob, 12 + 8 * i)?, be32(blob, 16 + 8 * i)? as usize);
        let len = be32(blob, at + 4)? as usize;
        let sub = blob
            .get(at..at.saturating_add(len))
            .ok_or("a blob of the signature runs past it")?;
        index.push((kind, sub));
    }
    let directories: Vec<&[u8]> = index
        .iter()
        .filter(|(k, _)| {
            *k == CSSLOT_CODEDIRECTORY || (*k & 0xfffff000) == CSSLOT_ALTERNATE_CODEDIRECTORIES
        })
        .map(|(_, b)| *b)
        .collect();
    if directories.is_empty() {
        return Err("the signature has no CodeDirectory".into());
    }
    let mut result = None;
    for cd in directories {
        if be32(cd, 0)? != CSMAGIC_CODEDIRECTORY {
            return Err("a CodeDirectory slot holds no CodeDirectory".into());
        }
        let version = be32(cd, 8)?;
        let flags = be32(cd, 12)?;
        let hash_offset = be32(cd, 16)? as usize;
        let ident_offset = be32(cd, 20)? as usize;
        let special = be32(cd, 24)? as usize;
        let slots = be32(cd, 28)? as usize;
        let mut limit = u64::from(be32(cd, 32)?);
        let field = |at: usize| cd.get(at).copied().ok_or("the CodeDirectory is truncated");
        let (hash_size, hash_type, page_log) = (field(36)? as usize, field(37)?, field(39)?);
        // A scatter list would hash only the pages it names: the check hashes every page.
        if version >= 0x20100 && be32(cd, 44)? != 0 {
            return Err(format!(
                "the CodeDirectory has a scatter list (scatterOffset {}): every page must be hashed",
                be32(cd, 44)?
            ));
        }
        if version >= 0x20300 {
            let hi = u64::from(be32(cd, 56)?) << 32 | u64::from(be32(cd, 60)?);
            if hi != 0 {
                limit = hi;
            }
        }
        if flags & 0x2 == 0 && flags & 0x2_0000 == 0 {
            return Err(format!(
                "the CodeDirectory's flags {flags:#x} say neither ad-hoc nor linker-signed"
            ));
        }
        let hash: fn(&[u8]) -> Vec<u8> = match (hash_type, hash_size) {
            (CS_HASHTYPE_SHA256, 32) => |b| sha256(b).to_vec(),
            (CS_HASHTYPE_SHA256_TRUNCATED, 20) => |b| sha256(b)[..20].to_vec(),
            (t, s) => {
                return Err(format!(
                    "the CodeDirectory's hash type {t} (size {s}) is not SHA-256, which this check verifies"
                ))
            }
        };
        if limit != u64::from(off) {
            return Err(format!(
                "the signature covers {limit} bytes, but it starts at {off}: the file's code is not all signed"
            ));
        }
        // 0: one page for the whole code; 12 and 14: x86_64's 4 kB and arm64's 16 kB pages.
        let page = match page_log {
            0 => limit as usize,
            12 | 14 => 1usize << page_log,
            p => {
                return Err(format!(
                    "the CodeDirectory's page size is 2^{p}, not 2^12, 2^14 or one page (0)"
                ))
            }
        };
        let pages = (limit as usize).div_ceil(page.max(1));
        if slots != pages {
            return Err(format!(
                "the CodeDirectory has {slots} page hashes for {pages} pages"
            ));
        }
        let slot = |i: usize| {
            cd.get(hash_offset + i * hash_size..hash_offset + (i + 1) * hash_size)
                .ok_or("a page hash lies outside the CodeDirectory")
        };
        for i in 0..pages {
            let from = i * page;
            let to = (from + page).min(limit as usize);
            if hash(&data[from..to]) != slot(i)? {
                return Err(format!(
                    "the code signature does not match page {i} (bytes {from}..{to}): the file was changed after signing"
                ));
            }
        }
        for s in 1..=special {
            let at = hash_offset
                .checked_sub(s * hash_size)
                .ok_or("a special slot lies before the CodeDirectory")?;
            let stored = cd
                .get(at..at + hash_size)
                .ok_or("a special slot is truncated")?;
            let content = index
                .iter()
                .find(|(k, _)| *k as usize == s)
                .map(|(_, b)| *b);
            let want = match content {
                Some(b) if BLOB_SLOTS.contains(&(s as u32)) => hash(b),
                _ => vec![0; hash_size],
            };
            if stored != want {
                return Err(format!(
                    "the code signature's special slot {s} does not match its content"
                ));
            }
        }
        if version >= 0x20400 {
            let base = u64::from(be32(cd, 64)?) << 32 | u64::from(be32(cd, 68)?);
            let lim = u64::from(be32(cd, 72)?) << 32 | u64::from(be32(cd, 76)?);
            if Some((base, lim)) != text {
                return Err(format!(
                    "the CodeDirectory's executable segment {base}+{lim} is not __TEXT {text:?}"
                ));
            }
        }
        let ident = cd
            .get(ident_offset..)
            .and_then(|b| b.split(|&c| c == 0).next())
            .ok_or("the signature's identifier lies outside the CodeDirectory")?;
        result = Some((pages, String::from_utf8_lossy(ident).into_owned()));
    }
    result.ok_or_else(|| "the signature has no CodeDirectory".into())
}

/// SHA-256 (FIPS 180-4), for the page hashes of code signatures.
pub fn sha256(data: &[u8]) -> [u8; 32] {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend(((data.len() as u64) * 8).to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 64];
        for (i, word) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([word[0], word[1], word[2], word[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let mut v = h;
        for i in 0..64 {
            let s1 = v[4].rotate_right(6) ^ v[4].rotate_right(11) ^ v[4].rotate_right(25);
            let ch = (v[4] & v[5]) ^ (!v[4] & v[6]);
            let t1 = v[7]
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = v[0].rotate_right(2) ^ v[0].rotate_right(13) ^ v[0].rotate_right(22);
            let maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
            let t2 = s0.wrapping_add(maj);
            v = [
                t1.wrapping_add(t2),
                v[0],
                v[1],
                v[2],
                v[3].wrapping_add(t1),
                v[4],
                v[5],
                v[6],
            ];
        }
        for (x, y) in h.iter_mut().zip(v) {
            *x = x.wrapping_add(y);
        }
    }
    let mut out = [0u8; 32];
    for (o, x) in out.chunks_exact_mut(4).zip(h) {
        o.copy_from_slice(&x.to_be_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    // Two dylibs made by tests/data/macho/make.sh with zig: `fmi2GetVersionFixture` exported,
    // install name @rpath/good.dylib, macOS 11.0; the arm64 one signed ad hoc by the linker.
    const ARM64: &[u8] = include_bytes!("../../tests/data/macho/good-aarch64.dylib");
    const X86_64: &[u8] = include_bytes!("../../tests/data/macho/good-x86_64.dylib");
    const NAME: &str = "@rpath/good.dylib";
    const EXPORTS: &[&str] = &["fmi2GetVersionFixture"];
    // zig's linker exports these from every dylib, the C fixture too.
    const LINKER_EXPORTS: &[&str] = ALWAYS_EXPORTED.split_at(2).0;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn sha256_gives_the_fips_180_examples() {
        // FIPS 180-2, appendix B, and the empty message.
        assert_eq!(
            hex(&sha256(b"abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            hex(&sha256(b"")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            hex(&sha256(
                b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
            )),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
        assert_eq!(
            hex(&sha256(&vec![b'a'; 1_000_000])),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"
        );
    }

    #[test]
    fn good_dylibs_pass_and_the_arm64_signature_is_verified() {
        let s = check_dylib(ARM64, EXPORTS, LINKER_EXPORTS, NAME).unwrap();
        assert_eq!(s.arch, "arm64");
        assert_eq!(s.exports, 1 + LINKER_EXPORTS.len());
        let (pages, id) = s.signature.unwrap();
        // The signature starts at 49,392 (llvm-objdump: LC_CODE_SIGNATURE dataoff); the pages
        // are arm64's 16 kB.
        assert_eq!(pages, 49_392usize.div_ceil(16_384));
        assert_eq!(id, "good-aarch64.dylib");
        let s = check_dylib(X86_64, EXPORTS, LINKER_EXPORTS, NAME).unwrap();
        assert_eq!(s.arch, "x86_64");
    }

    /// The file offset of the first occurrence of `needle`.
    fn find(data: &[u8], needle: &[u8]) -> usize {
        data.windows(needle.len())
            .position(|w| w == needle)
            .unwrap()
    }

    #[test]
    fn one_changed_byte_of_the_code_breaks_the_signature() {
        let file = MachOFile64::<Endianness>::parse(ARM64).unwrap();
        let text = object::Object::section_by_name(&file, "__text").unwrap();
        let (at, _) = object::ObjectSection::file_range(&text).unwrap();
        let mut bad = ARM64.to_vec();
        bad[at as usize] ^= 1;
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        let page = at as usize / 16_384;
        assert!(e.contains(&format!("does not match page {page} ")), "{e}");
        // A changed byte of the signature's own page hashes is found too.
        let mut bad = ARM64.to_vec();
        let last = bad.len() - 40;
        bad[last] ^= 0xff;
        assert!(check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).is_err());
    }

    /// The file offset of the arm64 fixture's CodeDirectory.
    fn code_directory() -> usize {
        find(ARM64, &CSMAGIC_CODEDIRECTORY.to_be_bytes())
    }

    #[test]
    fn only_the_page_sizes_of_the_format_are_accepted() {
        let cd = code_directory();
        assert_eq!(ARM64[cd + 39], 14);
        // 64 and 200 would overflow `1 << page_log` (a panic in debug builds).
        for p in [64u8, 200, 13, 1] {
            let mut bad = ARM64.to_vec();
            bad[cd + 39] = p;
            let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
            assert!(e.contains(&format!("page size is 2^{p},")), "{e}");
        }
    }

    #[test]
    fn the_signature_must_end_the_file_and_hash_every_page() {
        // A byte after the signature, which nothing signs.
        let mut bad = ARM64.to_vec();
        bad.push(0);
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("not at the end of the file (49681)"), "{e}");
        // A scatter list (version 0x20400 has the field at 44).
        let cd = code_directory();
        assert_eq!(ARM64[cd + 44..cd + 48], [0; 4]);
        let mut bad = ARM64.to_vec();
        bad[cd + 47] = 0x40;
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("scatter list (scatterOffset 64)"), "{e}");
    }

    #[test]
    fn only_the_generic_cpu_subtypes_are_accepted() {
        // arm64e (2), with and without its pointer-authentication ABI bits, and x86_64h (8).
        for (file, sub) in [(ARM64, 2u32), (ARM64, 0x8000_0002), (X86_64, 8)] {
            let mut bad = file.to_vec();
            bad[8..12].copy_from_slice(&sub.to_le_bytes());
            let e = cpu(&bad).unwrap_err();
            assert!(e.contains(&format!("cpusubtype is {sub:#x}")), "{e}");
            assert!(universal(&[&bad]).is_err());
            assert!(check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).is_err());
        }
        // The capability bits alone (CPU_SUBTYPE_LIB64) are allowed.
        let mut lib64 = X86_64.to_vec();
        lib64[8..12].copy_from_slice(&(3u32 | 0x8000_0000).to_le_bytes());
        assert_eq!(cpu(&lib64).unwrap().0, "x86_64");
    }

    #[test]
    fn an_unsigned_arm64_dylib_is_refused() {
        // LC_CODE_SIGNATURE renamed to a command the check does not know (LC_NOTE's number).
        let mut bad = ARM64.to_vec();
        let at = find(&bad, &macho::LC_CODE_SIGNATURE.to_le_bytes()[..]);
        bad[at..at + 4].copy_from_slice(&macho::LC_NOTE.to_le_bytes());
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("no code signature"), "{e}");
    }

    #[test]
    fn the_install_name_the_libraries_and_the_minimum_os_are_checked() {
        let e = check_dylib(ARM64, EXPORTS, LINKER_EXPORTS, "@rpath/DEActuator.dylib").unwrap_err();
        assert!(
            e.contains("install name (LC_ID_DYLIB) is [\"@rpath/good.dylib\"]"),
            "{e}"
        );
        let mut bad = ARM64.to_vec();
        let at = find(&bad, b"/usr/lib/libSystem.B.dylib");
        bad[at + 19] = b'C';
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("links [\"/usr/lib/libSystem.C.dylib\"]"), "{e}");
        // minos 11.0.0 -> 12.0.0 in LC_BUILD_VERSION (cmd, cmdsize, platform, minos).
        let mut bad = ARM64.to_vec();
        let mut lc = macho::LC_BUILD_VERSION.to_le_bytes().to_vec();
        lc.extend(32u32.to_le_bytes());
        lc.extend(macho::PLATFORM_MACOS.to_le_bytes());
        let at = find(&bad, &lc) + 12;
        bad[at..at + 4].copy_from_slice(&(12u32 << 16).to_le_bytes());
        let e = check_dylib(&bad, EXPORTS, LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("minos 12.0.0"), "{e}");
    }

    #[test]
    fn exports_must_be_exactly_the_fmi_functions() {
        let e = check_dylib(
            ARM64,
            &["fmi2GetVersionFixture", "fmi2DoStep"],
            LINKER_EXPORTS,
            NAME,
        )
        .unwrap_err();
        assert!(
            e.contains("export trie differs") && e.contains("missing [\"_fmi2DoStep\"]"),
            "{e}"
        );
        let e = check_dylib(ARM64, &[], LINKER_EXPORTS, NAME).unwrap_err();
        assert!(e.contains("not FMI [\"_fmi2GetVersionFixture\"]"), "{e}");
    }

    #[test]
    fn the_export_trie_parser_reads_names_and_refuses_broken_tries() {
        // The root has no symbol and one edge "_f"; its child two edges "oo" and "ee" to two
        // terminals (size 2: flags, address).
        let good = [
            0, 1, b'_', b'f', 0, 6, // 0..6: root, edge "_f" -> 6
            0, 2, b'o', b'o', 0, 17, b'e', b'e', 0, 21, // 6..16: edges "oo" -> 17, "ee" -> 21
            0,  // 16: padding
            2, 0, 0x10, 0, // 17: terminal, no edges
            2, 0, 0x20, 0, // 21: terminal, no edges
        ];
        assert_eq!(export_trie(&good).unwrap(), ["_fee", "_foo"]);
        let mut looped = good;
        looped[15] = 0; // "ee" -> the root again
        assert!(export_trie(&looped).unwrap_err().contains("twice"));
        assert!(export_trie(&good[..20]).is_err());
        assert!(export_trie(&[0x80]).is_err());
        assert!(export_trie(&[]).is_err());
    }

    #[test]
    fn the_universal_file_parses_back_into_its_slices() {
        let fat = universal(&[X86_64, ARM64]).unwrap();
        check_universal(&fat, &[X86_64, ARM64]).unwrap();
        // Read back with object's parser: the header fields and each slice's bytes.
        let file = MachOFatFile32::parse(&fat[..]).unwrap();
        let arches = file.arches();
        assert_eq!(arches.len(), 2);
        assert_eq!(arches[0].cputype(), macho::CPU_TYPE_X86_64);
        assert_eq!(arches[1].cputype(), macho::CPU_TYPE_ARM64);
        assert_eq!(arches[0].cpusubtype(), macho::CPU_SUBTYPE_X86_64_ALL);
        assert_eq!(arches[1].cpusubtype(), macho::CPU_SUBTYPE_ARM64_ALL);
        assert_eq!(arches[0].offset(), 1 << 14);
        assert_eq!(
            u64::from(arches[1].offset()),
            (u64::from(arches[0].offset()) + X86_64.len() as u64).next_multiple_of(1 << 14)
        );
        assert!(arches.iter().all(|a| a.align() == 14));
        assert_eq!(arches[0].data(&fat[..]).unwrap(), X86_64);
        assert_eq!(arches[1].data(&fat[..]).unwrap(), ARM64);
        assert_eq!(
            fat.len() as u64,
            u64::from(arches[1].offset()) + ARM64.len() as u64
        );
        // The header is big-endian FAT_MAGIC whatever the host.
        assert_eq!(fat[..8], [0xca, 0xfe, 0xba, 0xbe, 0, 0, 0, 2]);
        // A slice that differs from the thin file, or in another order, is refused.
        assert!(check_universal(&fat, &[ARM64, X86_64]).is_err());
        let mut bad = fat.clone();
        let at = arches[1].offset() as usize + 100;
        bad[at] ^= 1;
        assert!(check_universal(&bad, &[X86_64, ARM64])
            .unwrap_err()
            .contains("arm64 slice differs"));
        assert!(universal(&[ARM64, ARM64])
            .unwrap_err()
            .contains("two arm64 slices"));
        assert!(universal(&[b"not mach-o at all, no".as_slice()]).is_err());
    }
}
