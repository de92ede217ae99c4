"""`cargo fmu` as a command-line tool: its help, its errors, and `--merge` of FMUs that differ
only in their platform folders, or that it must refuse (docs/platforms.md)."""

import subprocess
import zipfile

import pytest
from fmpy import simulate_fmu

from fmu_driver import FMU_PATH, ROOT

LIB = "binaries/linux64/DEActuator.so"
WIN_LIB = "binaries/win64/DEActuator.dll"
MAC_LIB = "binaries/darwin64/DEActuator.dylib"
OPTIONS = ["--out", "--write-model-description", "--print-variable-table", "--cross-check", "--profiling",
           "--host-build", "--platform", "--merge", "--help"]


def cargo_fmu(*args):
    return subprocess.run(["cargo", "fmu", *map(str, args)], cwd=ROOT, capture_output=True, text=True)


def test_help_lists_every_option():
    for flag in ["--help", "-h"]:
        r = cargo_fmu(flag)
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith("cargo fmu:") and "Usage: cargo fmu" in r.stdout
        for opt in OPTIONS:
            assert f"  {opt}" in r.stdout, opt


@pytest.mark.parametrize("args, message", [
    (["--cross-chek"], "unknown option '--cross-chek' (did you mean '--cross-check'?)"),
    (["--profilling"], "unknown option '--profilling' (did you mean '--profiling'?)"),
    (["--no-such-option-at-all"], "unknown option '--no-such-option-at-all'; see cargo fmu --help"),
    (["-x"], "unknown option '-x'"),
    (["DEActuator.fmu"], "unexpected argument 'DEActuator.fmu'"),
    (["--out"], "--out needs a path"),
    (["--out", "--cross-check"], "--out needs a path"),
    (["--cross-check", "--cross-check"], "--cross-check given twice"),
    (["--merge"], "--merge needs at least two FMUs, got 0"),
    (["--merge", "a.fmu"], "--merge needs at least two FMUs, got 1"),
    (["--merge", "a.fmu", "b.fmu", "--cross-check"], "--merge builds nothing and takes only --out, not --cross-check"),
    (["--platform", "win65"], "--platform: unknown platform folder 'win65' (known: linux64, win64, darwin64)"),
    (["--platform", "win64,win64"], "--platform: win64 given twice"),
    (["--platform"], "--platform needs a list of platform folders"),
    (["--platform", "win64"], "--platform win64: the host's folder linux64 must be among them"),
    (["--merge", "a.fmu", "b.fmu", "--platform", "win64"], "--merge builds nothing and takes only --out, not --platform"),
])
def test_bad_command_lines_fail_with_a_message(args, message):
    r = cargo_fmu(*args)
    assert r.returncode != 0
    assert f"cargo fmu: error: {message}" in r.stderr, r.stderr
    assert r.stdout == ""


def rewrite(src, dst, drop=(), add=None, change=None):
    """Copies the FMU `src` to `dst` without the entries in `drop`, with `add` (name -> bytes)
    and with `change` (name -> function of the old bytes)."""
    add, change = add or {}, change or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename in drop:
                continue
            data = zin.read(info)
            if info.filename in change:
                data = change[info.filename](data)
            zout.writestr(info, data)
        for name, data in add.items():
            zout.writestr(zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0)), data)
    return dst


@pytest.fixture(scope="module")
def platforms(tmp_path_factory):
    """The packaged FMU (linux64, win64, darwin64) split in two: one without win64, one without
    linux64; the two differ only in their platform folders, like FMUs built on two machines."""
    d = tmp_path_factory.mktemp("merge")
    with zipfile.ZipFile(FMU_PATH) as z:
        assert {LIB, WIN_LIB, MAC_LIB} <= set(z.namelist()), "cargo fmu writes linux64, win64 and darwin64"
    linux = rewrite(FMU_PATH, d / "linux.fmu", drop={WIN_LIB})
    win = rewrite(FMU_PATH, d / "win.fmu", drop={LIB})
    return d, linux, win


def test_merge_combines_the_platform_folders(platforms):
    d, linux, win = platforms
    out = d / "merged.fmu"
    r = cargo_fmu("--merge", linux, win, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "linux64" in r.stderr and "win64" in r.stderr
    with zipfile.ZipFile(out) as m, zipfile.ZipFile(FMU_PATH) as orig:
        names = set(m.namelist())
        assert names == set(orig.namelist())
        for n in orig.namelist():
            assert m.read(n) == orig.read(n), n
        assert m.namelist()[0] == "modelDescription.xml"
    # The archive writer of the merge is the packager's: the merge rebuilds the FMU's bytes.
    assert out.read_bytes() == FMU_PATH.read_bytes()
    # The merged FMU still runs on this platform, with the same result as the original.
    a = simulate_fmu(str(out), stop_time=0.5, output_interval=0.01, output=["F_int"])
    b = simulate_fmu(str(FMU_PATH), stop_time=0.5, output_interval=0.01, output=["F_int"])
    assert (a["F_int"] == b["F_int"]).all()
    # The order of the inputs does not matter: the same bytes.
    out2 = d / "merged-reversed.fmu"
    assert cargo_fmu("--merge", win, linux, "--out", out2).returncode == 0
    assert out2.read_bytes() == out.read_bytes()


def refusal(tmp, **kw):
    other = rewrite(FMU_PATH, tmp / "other.fmu", **kw)
    r = cargo_fmu("--merge", FMU_PATH, other, "--out", tmp / "never.fmu")
    assert r.returncode != 0
    assert not (tmp / "never.fmu").exists()
    return r.stderr


def test_merge_refuses_another_guid(tmp_path):
    md = zipfile.ZipFile(FMU_PATH).read("modelDescription.xml").decode()
    guid = md.split(' guid="')[1].split('"')[0]
    other = "{00000000-0000-0000-0000-000000000000}"
    err = refusal(tmp_path, change={"modelDescription.xml": lambda b: b.replace(guid.encode(), other.encode())})
    assert f"has GUID {guid}" in err and f"has GUID {other}" in err and "different models" in err, err


def test_merge_refuses_another_model_description(tmp_path):
    err = refusal(tmp_path, change={"modelDescription.xml": lambda b: b.replace(b'generationDateAndTime="',
                                                                               b'generationDateAndTime="1')})
    assert "modelDescription.xml of" in err and "differ (same GUID) from line 2, column" in err, err
    assert "generationDateAndTime=\"1" in err and "same commit" in err, err


def test_merge_refuses_two_different_libraries_for_one_platform(tmp_path):
    err = refusal(tmp_path, change={LIB: lambda b: b + b"\0"})
    assert f"both carry {LIB} (linux64) with different bytes" in err, err


def test_merge_refuses_other_differences(tmp_path):
    err = refusal(tmp_path, change={"documentation/index.html": lambda b: b + b"<!-- -->"})
    assert "documentation/index.html differs between" in err, err
    err = refusal(tmp_path, drop={"model.png"})
    assert "has model.png and" in err and "does not" in err, err


def test_merge_refuses_what_is_not_an_fmu(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    r = cargo_fmu("--merge", FMU_PATH, bad)
    assert r.returncode != 0 and "not an FMU (zip) file" in r.stderr, r.stderr
    r = cargo_fmu("--merge", FMU_PATH, tmp_path / "missing.fmu")
    assert r.returncode != 0 and "missing.fmu" in r.stderr, r.stderr
