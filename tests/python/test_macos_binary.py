"""The macOS libraries inside the three FMUs (docs/platforms.md), read with LIEF, a second
Mach-O parser beside the packager's `object` check (build/src/macho.rs). Nothing here can run a
Mach-O file: these are the checks that stand in for a run.

- DEActuator.fmu and DEController.fmu carry a universal `binaries/darwin64/` dylib of x86_64
  and arm64, whose slices are byte for byte the thin `binaries/x86_64-darwin/` and
  `binaries/aarch64-darwin/` dylibs of DEActuator-fmi3.fmu (for the plant);
- every slice exports exactly the functions that the official FMI 2.0 and 3.0 headers declare
  (read from the headers fmpy ships, not from the project's lists), links only libSystem, has
  the install name `@rpath/<model identifier>.dylib` and macOS 11.0 as its minimum;
- the arm64 slices carry a code signature that is valid: its CodeDirectory's SHA-256 of every
  page is recomputed here with hashlib and compared, and one changed byte of the code fails;
- no path of the build machine is in them."""

import hashlib
import os
import re
import struct
import zipfile
from pathlib import Path

import lief
import pytest

from fmu_driver import ROOT

FMU_DIR = ROOT / "target" / "fmu"
FAT = {
    "DEActuator.fmu": ("binaries/darwin64/DEActuator.dylib", "@rpath/DEActuator.dylib"),
    "DEController.fmu": ("binaries/darwin64/DEController.dylib", "@rpath/DEController.dylib"),
}
THIN = {"x86_64": "binaries/x86_64-darwin/DEActuator.dylib", "arm64": "binaries/aarch64-darwin/DEActuator.dylib"}
# Exported beside the FMI functions: the image's Mach-O header under its two names (zig's
# linker), and the weak `@available` helpers of the Rust standard library.
LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle", "___isOSVersionAtLeast", "___isPlatformVersionAtLeast"}
CPU = {lief.MachO.Header.CPU_TYPE.X86_64: "x86_64", lief.MachO.Header.CPU_TYPE.ARM64: "arm64"}
LOAD = {lief.MachO.LoadCommand.TYPE.LOAD_DYLIB, lief.MachO.LoadCommand.TYPE.LOAD_WEAK_DYLIB,
        lief.MachO.LoadCommand.TYPE.REEXPORT_DYLIB, lief.MachO.LoadCommand.TYPE.LAZY_LOAD_DYLIB,
        lief.MachO.LoadCommand.TYPE.LOAD_UPWARD_DYLIB}

lief.logging.disable()


def header_functions():
    """The function names the official headers declare (FMI2_Export / FMI3_Export lines)."""
    import fmpy
    code = Path(fmpy.__file__).parent / "c-code"
    names = set()
    for header, prefix in (("fmi2Functions.h", "FMI2"), ("fmi3Functions.h", "FMI3")):
        found = re.findall(rf"{prefix}_Export\s+\w+TYPE\s+(\w+);", (code / header).read_text())
        assert found, f"no {prefix}_Export declarations in {header}"
        names.update(found)
    return names


# cputype -> (arch, the generic cpusubtype: CPU_SUBTYPE_X86_64_ALL, CPU_SUBTYPE_ARM64_ALL).
FAT_CPUS = {0x01000007: ("x86_64", 3), 0x0100000C: ("arm64", 0)}


def fat_slices(data):
    """The slices of a universal file, read from its big-endian fat header: {arch: bytes}.
    Exactly one x86_64 and one arm64 slice, each of its CPU's generic subtype (not arm64e)."""
    magic, n = struct.unpack_from(">II", data, 0)
    assert magic == 0xCAFEBABE, hex(magic)
    assert n == 2, f"{n} slices, not 2 (x86_64 and arm64)"
    out = {}
    for i in range(n):
        cputype, sub, offset, size, align = struct.unpack_from(">IIIII", data, 8 + 20 * i)
        assert align == 14 and offset % (1 << 14) == 0, (cputype, offset, align)
        arch, generic = FAT_CPUS[cputype]
        assert sub & 0x00FFFFFF == generic, f"{arch} slice: cpusubtype {sub:#x}, not {generic}"
        assert arch not in out, f"two {arch} slices"
        out[arch] = data[offset:offset + size]
    return out


@pytest.fixture(scope="module")
def libraries():
    """{(fmu, arch): (bytes, install name)} of every slice, and the thin FMI 3.0 files."""
    out, thin = {}, {}
    for fmu, (member, name) in FAT.items():
        with zipfile.ZipFile(FMU_DIR / fmu) as z:
            assert member in z.namelist(), f"{fmu} has no {member}"
            for arch, data in fat_slices(z.read(member)).items():
                out[(fmu, arch)] = (data, name)
    with zipfile.ZipFile(FMU_DIR / "DEActuator-fmi3.fmu") as z:
        for arch, member in THIN.items():
            assert member in z.namelist(), f"DEActuator-fmi3.fmu has no {member}"
            thin[arch] = z.read(member)
    return out, thin


def parse(data):
    fat = lief.MachO.parse(list(data))
    assert fat is not None and fat.size == 1
    return fat.at(0)


def test_universal_files_hold_both_slices_and_the_fmi3_folders_the_thin_ones(libraries):
    out, thin = libraries
    assert {a for (_, a) in out} == {"x86_64", "arm64"}
    for arch in thin:
        assert out[("DEActuator.fmu", arch)][0] == thin[arch], arch
    # LIEF reads the universal file too, and finds the same two CPUs.
    with zipfile.ZipFile(FMU_DIR / "DEActuator.fmu") as z:
        fat = lief.MachO.parse(list(z.read(FAT["DEActuator.fmu"][0])))
    assert sorted(CPU[fat.at(i).header.cpu_type] for i in range(fat.size)) == ["arm64", "x86_64"]


def test_each_slice_exports_exactly_the_fmi_functions_of_the_headers(libraries):
    want = {"_" + n for n in header_functions()} | LINKER_SYMBOLS
    assert len(want) == 44 + 75 + len(LINKER_SYMBOLS)
    for key, (data, _) in libraries[0].items():
        b = parse(data)
        trie = b.dyld_exports_trie if b.has_dyld_exports_trie else b.dyld_info
        names = {e.symbol.name for e in trie.exports}
        assert names == want, (key, sorted(want - names), sorted(names - want))


def test_each_slice_links_only_libsystem_with_its_install_name_and_macos_11(libraries):
    for (fmu, arch), (data, name) in libraries[0].items():
        b = parse(data)
        assert CPU[b.header.cpu_type] == arch
        assert b.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB
        ids = [c.name for c in b.commands if c.command == lief.MachO.LoadCommand.TYPE.ID_DYLIB]
        assert ids == [name], (fmu, arch, ids)
        libs = [c.name for c in b.commands if c.command in LOAD]
        assert libs == ["/usr/lib/libSystem.B.dylib"], (fmu, arch, libs)
        assert not [c for c in b.commands if c.command == lief.MachO.LoadCommand.TYPE.RPATH]
        assert b.build_version.platform == lief.MachO.BuildVersion.PLATFORMS.MACOS
        assert list(b.build_version.minos) == [11, 0, 0], (fmu, arch)


def verify_signature(data, offset, size):
    """Checks the embedded signature at `offset`: the CodeDirectory's hash of every page up to
    the signature, recomputed with hashlib. Returns the number of pages; raises AssertionError."""
    blob = data[offset:offset + size]
    magic, _, count = struct.unpack_from(">III", blob, 0)
    assert magic == 0xFADE0CC0, hex(magic)
    slots = dict(struct.unpack_from(">II", blob, 12 + 8 * i) for i in range(count))
    cd = blob[slots[0]:]
    (cd_magic, _, version, flags, hash_offset, _, n_special, n_code, code_limit,
     hash_size, hash_type, _, page_log) = struct.unpack_from(">IIIIIIIIIBBBB", cd, 0)
    assert cd_magic == 0xFADE0C02 and version >= 0x20001
    assert flags & 0x2, "ad hoc"
    assert (hash_type, hash_size) == (2, 32), "SHA-256"
    assert code_limit == offset, "the signature covers the whole file before it"
    page = 1 << page_log
    assert n_code == -(-code_limit // page)
    for i in range(n_code):
        stored = cd[hash_offset + 32 * i:hash_offset + 32 * (i + 1)]
        got = hashlib.sha256(data[i * page:min((i + 1) * page, code_limit)]).digest()
        assert got == stored, f"page {i} does not match its hash"
    return n_code


def test_the_arm64_slices_carry_a_valid_signature_and_one_changed_byte_breaks_it(libraries):
    for (fmu, arch), (data, _) in libraries[0].items():
        b = parse(data)
        if arch != "arm64":
            continue
        assert b.has_code_signature, fmu
        cs = b.code_signature
        assert verify_signature(data, cs.data_offset, cs.data_size) > 10
        text = b.get_section("__text")
        bad = bytearray(data)
        bad[text.offset + text.size // 2] ^= 1
        with pytest.raises(AssertionError, match="does not match its hash"):
            verify_signature(bytes(bad), cs.data_offset, cs.data_size)


def test_no_path_of_the_build_machine(libraries):
    for key, (data, _) in libraries[0].items():
        for p in (str(ROOT), os.path.expanduser("~"), "/usr/lib/rustlib", "/usr/src"):
            assert p.encode() not in data, (key, p)
