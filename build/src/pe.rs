//! Checks of the Windows DLL (`binaries/win64/DEActuator.dll`) from its PE headers, read with
//! the `object` crate (the packager cannot load a DLL on Linux): a 64-bit x86 DLL, no time
//! stamp (two builds are the same bytes), exports exactly the FMI functions of the interface
//! (the same lists as the Linux library's check, `exports` and `fmi3`), and imports only
//! DLLs that every Windows 10 and 11 has. tests/windows/test_pe.py checks the same with a
//! second parser (pefile).

use object::pe::{IMAGE_FILE_DLL, IMAGE_FILE_MACHINE_AMD64};
use object::read::pe::PeFile64;
use object::{LittleEndian as LE, Object};
use std::collections::BTreeSet;

/// The DLLs the library may import: Windows system DLLs present on every Windows 10 and 11
/// (no MinGW runtime: no libgcc_s*, libwinpthread*, libstdc++*). `bcryptprimitives.dll`
/// (ProcessPrng, used by Rust's std for HashMap seeds) is in Windows since 8; `msvcrt.dll`
/// is the C runtime that MinGW links against, part of Windows since NT 4.
pub const ALLOWED_IMPORTS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "bcryptprimitives.dll",
    "userenv.dll",
    "ws2_32.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
];

/// What the headers say, for the log line.
#[derive(Debug)]
pub struct Summary {
    pub exports: usize,
    pub imports: Vec<String>,
}

/// Checks the DLL `data` against the exported names `expected`.
pub fn check_dll(data: &[u8], expected: &[&str]) -> Result<Summary, String> {
    // `object` reads the headers in place and needs them aligned: a fresh heap copy is (the
    // bytes of `include_bytes!` or of a slice into an archive need not be).
    let owned = data.to_vec();
    let file =
        PeFile64::parse(owned.as_slice()).map_err(|e| format!("not a 64-bit PE file: {e}"))?;
    let header = &file.nt_headers().file_header;
    let machine = header.machine.get(LE);
    if machine != IMAGE_FILE_MACHINE_AMD64 {
        return Err(format!("machine is {machine:#x}, not x86-64 (0x8664)"));
    }
    if header.characteristics.get(LE) & IMAGE_FILE_DLL == 0 {
        return Err("the PE file is not a DLL (IMAGE_FILE_DLL is not set)".into());
    }
    let stamp = header.time_date_stamp.get(LE);
    if stamp != 0 {
        return Err(format!(
            "the PE header carries the time stamp {stamp}: the build is not reproducible (link with --no-insert-timestamp)"
        ));
    }
    let exported: BTreeSet<String> = file
        .exports()
        .map_err(|e| format!("cannot read the export table: {e}"))?
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect();
    let want: BTreeSet<String> = expected.iter().map(|s| s.to_string()).collect();
    crate::exports::compare("DLL's export table", &exported, &want)?;
    let imports: BTreeSet<String> = file
        .imports()
        .map_err(|e| format!("cannot read the import table: {e}"))?
        .iter()
        .map(|i| String::from_utf8_lossy(i.library()).to_ascii_lowercase())
        .collect();
    let foreign: Vec<&String> = imports
        .iter()
        .filter(|l| !ALLOWED_IMPORTS.contains(&l.as_str()))
        .collect();
    if !foreign.is_empty() {
        return Err(format!(
            "the DLL imports {foreign:?}, which are not Windows system DLLs (allowed: {})",
            ALLOWED_IMPORTS.join(", ")
        ));
    }
    Ok(Summary {
        exports: exported.len(),
        imports: imports.into_iter().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // Two 4 kB DLLs made by tests/data/pe/make.sh: `good.dll` exports fmi2GetVersion and
    // imports KERNEL32.dll; `bad.dll` also exports `helper` and imports libwinpthread-1.dll.
    const GOOD: &[u8] = include_bytes!("../../tests/data/pe/good.dll");
    const BAD: &[u8] = include_bytes!("../../tests/data/pe/bad.dll");

    #[test]
    fn a_dll_with_exactly_the_expected_exports_and_system_imports_passes() {
        let s = check_dll(GOOD, &["fmi2GetVersion"]).unwrap();
        assert_eq!(s.exports, 1);
        assert_eq!(s.imports, ["kernel32.dll"]);
    }

    #[test]
    fn a_missing_export_is_named() {
        let e = check_dll(GOOD, &["fmi2GetVersion", "fmi2DoStep"]).unwrap_err();
        assert!(e.contains("missing [\"fmi2DoStep\"]"), "{e}");
    }

    #[test]
    fn an_export_that_is_no_fmi_function_is_named() {
        let e = check_dll(BAD, &["fmi2GetVersion"]).unwrap_err();
        assert!(e.contains("not FMI [\"helper\"]"), "{e}");
    }

    #[test]
    fn the_mingw_runtime_is_refused() {
        let e = check_dll(BAD, &["fmi2GetVersion", "helper"]).unwrap_err();
        assert!(
            e.contains("imports [\"libwinpthread-1.dll\"]")
                && e.contains("not Windows system DLLs"),
            "{e}"
        );
        for l in [
            "libgcc_s_seh-1.dll",
            "libwinpthread-1.dll",
            "libstdc++-6.dll",
        ] {
            assert!(!ALLOWED_IMPORTS.contains(&l), "{l}");
        }
    }

    #[test]
    fn a_time_stamp_is_refused() {
        let mut dll = GOOD.to_vec();
        // The COFF header follows "PE\0\0" at e_lfanew; its time stamp is at offset 4 of it.
        let pe = u32::from_le_bytes(dll[0x3c..0x40].try_into().unwrap()) as usize;
        dll[pe + 8..pe + 12].copy_from_slice(&1_700_000_000u32.to_le_bytes());
        let e = check_dll(&dll, &["fmi2GetVersion"]).unwrap_err();
        assert!(e.contains("time stamp 1700000000"), "{e}");
    }

    #[test]
    fn an_elf_file_is_not_a_dll() {
        let e = check_dll(b"\x7fELF\x02\x01\x01\0 not a PE file at all", &[]).unwrap_err();
        assert!(e.contains("not a 64-bit PE file"), "{e}");
    }
}
