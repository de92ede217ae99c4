"""The packaged FMU validates, and its modelDescription carries what importers rely on."""

import datetime
import os
import re
import subprocess
import zipfile

import pytest

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_driver import FMU_PATH, ROOT


def test_validate_fmu_finds_no_problems():
    assert validate_fmu(str(FMU_PATH)) == []


def test_archive_layout():
    names = set(zipfile.ZipFile(FMU_PATH).namelist())
    assert {"modelDescription.xml", "binaries/linux64/DEActuator.so", "documentation/index.html"} <= names


def git(*args):
    return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True).stdout.strip()


# Every archive `cargo fmu` writes, and the checked-in modelDescription of each FMU.
FMUS = {
    "DEActuator.fmu": "modelDescription/modelDescription.xml",
    "DEActuator-fmi3.fmu": "modelDescription/fmi3/modelDescription.xml",
    "DEController.fmu": "modelDescription/controller/modelDescription.xml",
}
ARCHIVES = [*FMUS, "DEActuatorBench.ssp"]


def build_epoch():
    return int(os.environ.get("SOURCE_DATE_EPOCH") or git("log", "-1", "--format=%ct", "HEAD"))


@pytest.mark.parametrize("fmu", FMUS)
def test_packaged_model_description_is_the_checked_in_one_stamped_with_the_commit(fmu):
    """The packaged modelDescription of each FMU is its checked-in one plus generationTool (with
    the commit) and generationDateAndTime from SOURCE_DATE_EPOCH or the commit time, never the
    clock."""
    packaged = zipfile.ZipFile(FMU_PATH.with_name(fmu)).read("modelDescription.xml").decode()
    m = re.search(r' generationTool="de-actuator ([^" ]+) \(commit ([0-9a-f]{12})(\+modified)?\)" '
                  r'generationDateAndTime="([^"]+)"', packaged)
    assert m, packaged[:600]
    version, commit, modified, when = m.groups()
    checked_in = (ROOT / FMUS[fmu]).read_text()
    assert packaged.replace(m.group(0), f' generationTool="de-actuator {version}"') == checked_in
    assert commit == git("rev-parse", "--short=12", "HEAD")
    assert bool(modified) == bool(git("status", "--porcelain", "--untracked-files=no"))
    expected = datetime.datetime.fromtimestamp(build_epoch(), datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    assert when == expected


@pytest.mark.parametrize("archive", ARCHIVES)
def test_every_zip_entry_carries_the_build_date(archive):
    """The zip entries of every archive carry the build's date (the zip format's two-second
    resolution), not the clock's nor zip's 1980 default; each is a file of mode 0644, and in each
    FMU the modelDescription comes first."""
    epoch = build_epoch()
    infos = zipfile.ZipFile(FMU_PATH.with_name(archive)).infolist()
    for info in infos:
        stamped = datetime.datetime(*info.date_time, tzinfo=datetime.timezone.utc).timestamp()
        assert epoch - 2 < stamped <= epoch, (archive, info.filename, info.date_time)
        assert info.external_attr >> 16 == 0o100644, (archive, info.filename, oct(info.external_attr >> 16))
    if archive in FMUS:
        assert infos[0].filename == "modelDescription.xml"


def test_model_description_content():
    md = read_model_description(str(FMU_PATH))
    assert md.fmiVersion == "2.0"
    assert md.variableNamingConvention == "structured"
    cs = md.coSimulation
    assert cs.modelIdentifier == "DEActuator"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canInterpolateInputs
    assert cs.maxOutputDerivativeOrder == 1
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 12.0, 1e-3)
    by_name = {v.name: v for v in md.modelVariables}
    # The variable names of the interface, as the issue fixes them.
    for name in ["r_M", "r_m", "d", "m", "V_max", "film.t0", "film.lambda_p", "film.lambda_r", "film.eps_r",
                 "film.chi", "film.xi", "film.C1", "film.C2", "film.C3", "qlv.c0", "qlv.c1", "qlv.c2",
                 "qlv.nu1", "qlv.nu2", "spring.e", "spring.r_c", "spring.r_r", "spring.k1", "spring.k2",
                 "spring.k3", "spring.theta_c0", "spring.theta_p0", "driver.f_c", "driver.enabled",
                 "motion.mode", "motion.amplitude", "motion.frequency", "V1_in", "V2_in", "delta_in",
                 "delta_dot_in", "F_ext_in", "delta", "delta_dot", "delta_ddot", "F_int", "F_act", "F_s",
                 "V1", "V2", "F_em1", "F_em2", "F_ve1", "F_ve2"]:
        assert name in by_name, name
    assert by_name["qlv.c2"].causality == "calculatedParameter"
    assert by_name["motion.mode"].type == "Enumeration"
    assert by_name["motion.mode"].variability == "fixed"
    assert by_name["driver.enabled"].type == "Boolean"
    assert by_name["d"].unit == "m" and by_name["d"].displayUnit == "mm"
    assert by_name["V1"].displayUnit == "kV"
    assert by_name["spring.theta_c0"].displayUnit == "deg"
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert {u.variable.name for u in md.outputs} == outputs
    initial = {u.variable.name for u in md.initialUnknowns}
    calculated = {v.name for v in md.modelVariables if v.causality == "calculatedParameter"}
    assert calculated == {"qlv.c2"} | {f"controller.L[{i},{j}]" for i in range(1, 5) for j in (1, 2)}
    states = {v.name for v in md.modelVariables if v.name.startswith("state.")}
    derivatives = {v.name for v in md.modelVariables if v.derivative is not None}
    assert len(states) == len(derivatives) == 8
    assert {d.variable.name for d in md.derivatives} == derivatives
    assert initial == outputs | calculated | states | derivatives
    c2 = next(u for u in md.initialUnknowns if u.variable.name == "qlv.c2")
    assert {d.name for d in c2.dependencies} == {"qlv.c0", "qlv.c1"}


def test_no_path_of_the_build_machine_in_the_fmu():
    """The library is built with the workspace, cargo home and toolchain paths remapped: the
    FMU carries no path of the machine that built it (debug info, panic locations)."""
    import os
    import subprocess

    sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True, text=True).stdout.strip()
    cargo_home = os.environ.get("CARGO_HOME", os.path.expanduser("~/.cargo"))
    needles = [str(ROOT), cargo_home, sysroot]
    with zipfile.ZipFile(FMU_PATH) as z:
        for name in z.namelist():
            data = z.read(name)
            for n in needles:
                assert n.encode() not in data, f"{name} contains {n!r}"
