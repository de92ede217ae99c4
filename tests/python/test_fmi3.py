"""The FMI 3.0 FMU (DEActuator-fmi3.fmu): fmpy validates it and runs both of its interfaces,
and each agrees with the FMI 2.0 Co-Simulation run of the same experiment (the default Fig. 10
run, open loop, force mode up to the stroke end). Ecos (ecospy), a second FMI 3.0 importer,
runs it too."""

import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import importers as imp
from fmu_driver import FMU_PATH

FMU2 = str(FMU_PATH)
FMU3 = str(FMU_PATH.with_name("DEActuator-fmi3.fmu"))
V_MAX = 6700.0
FORCE = {"motion.mode": 3, "controller.enabled": False, "V1_in": 2000.0, "F_ext_in": 1.0}


def at_times(res, times):
    """The row recorded last at each time: after the event iteration at event instants."""
    idx = np.searchsorted(res["time"], times, side="right") - 1
    return res[idx]


def cs(fmu, start, stop, names, **kw):
    return simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=1e-3,
                        start_values=start, output=names, **kw)


def me(start, stop, names, logger=None):
    return simulate_fmu(FMU3, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                        stop_time=stop, output_interval=1e-3, start_values=start, output=names,
                        logger=logger)


def test_validates_and_declares_fmi3():
    assert validate_fmu(FMU3) == []
    md = read_model_description(FMU3)
    md2 = read_model_description(FMU2)
    assert md.fmiVersion == "3.0"
    assert md.instantiationToken != md2.guid
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "DEActuator"
    # fmpy 0.3.32 reads only FMI 2.0's singular providesDirectionalDerivative: check the XML.
    with zipfile.ZipFile(FMU3) as z:
        xml = z.read("modelDescription.xml").decode()
    me_element = xml[xml.index("<ModelExchange"):xml.index("/>", xml.index("<ModelExchange"))]
    assert 'providesDirectionalDerivatives="true"' in me_element
    assert "binaries/x86_64-linux/DEActuator.so" in zipfile.ZipFile(FMU3).namelist()
    assert not md.coSimulation.hasEventMode
    assert len(md.eventIndicators) == 2 and len(md.derivatives) == 8
    by_name = {v.name: v for v in md.modelVariables}
    gain = by_name["controller.L"]
    assert gain.valueReference == 320 and [int(d.start) for d in gain.dimensions] == [4, 2]
    assert by_name["time"].causality == "independent"
    assert by_name["motion.mode"].type == "Enumeration"
    # Every FMI 2.0 variable is there under its name, with its value reference, except the
    # elements of controller.L, which the array holds.
    for v in md2.modelVariables:
        if v.name.startswith("controller.L["):
            assert v.name not in by_name
        else:
            assert by_name[v.name].valueReference == v.valueReference, v.name


def test_fig10_co_simulation_matches_fmi2():
    """The default Fig. 10 run: F_int within 1e-9 N of the FMI 2.0 CS run (measured 0: the
    same engine steps the same grid)."""
    names = ["F_int", "delta", "F_int_meas", "V1", "V2"]
    a = cs(FMU2, {}, 12.0, names)
    b = cs(FMU3, {}, 12.0, names)
    assert np.array_equal(a["time"], b["time"])
    assert np.max(np.abs(a["F_int"] - b["F_int"])) < 1e-9
    for n in names[1:]:
        assert np.max(np.abs(a[n] - b[n])) < 1e-9, n


def test_fig10_model_exchange_matches_fmi2_co_simulation():
    """The default Fig. 10 run through FMI 3.0 Model Exchange (CVode, rtol 1e-10): F_int
    within 1e-5 N of the FMI 2.0 CS run (measured 2.1e-7 N), as for FMI 2.0 Model Exchange."""
    names = ["F_int", "F_int_meas"]
    a = cs(FMU2, {}, 12.0, names)
    b = at_times(me({}, 12.0, names), a["time"])
    assert np.max(np.abs(b["F_int"] - a["F_int"])) < 1e-5
    assert np.max(np.abs(b["F_int_meas"] - a["F_int_meas"])) < 1e-5


@pytest.mark.parametrize("v1,v2", [(V_MAX, 0.0), (3000.0, 4500.0)])
def test_open_loop_matches_fmi2(v1, v2):
    """Open loop (Figs. 5/6 settings): FMI 3.0 CS within 1e-9 N of FMI 2.0 CS, FMI 3.0 ME
    within 1e-6 N."""
    start = {"controller.enabled": False, "V1_in": v1, "V2_in": v2}
    names = ["F_int", "F_ve1", "F_ve2"]
    a = cs(FMU2, start, 4.0, names)
    b = cs(FMU3, start, 4.0, names)
    assert np.max(np.abs(a["F_int"] - b["F_int"])) < 1e-9
    m = at_times(me(start, 4.0, names), a["time"])
    assert np.max(np.abs(m["F_int"] - a["F_int"])) < 1e-6


def test_force_mode_and_the_stroke_end():
    """Force mode driven out of the stroke. FMI 2.0 CS ends with fmi2Discard at
    fmi2LastSuccessfulTime; FMI 3.0 CS (early return allowed) ends with terminateSimulation
    at the same time, delta within 1e-9 m; FMI 3.0 ME locates the stroke event within 1e-9 s
    of it, delta within 1e-8 m, with a message."""
    names = ["delta", "F_int"]
    a = cs(FMU2, FORCE, 1.0, names)
    t_end = a["time"][-1]
    assert t_end < 0.1, "the run must stop at the stroke"
    logs = []
    b = cs(FMU3, FORCE, 1.0, names, early_return_allowed=True,
           logger=lambda *x: logs.append(x[-1].decode()))
    assert abs(b["time"][-1] - t_end) < 1e-12, (b["time"][-1], t_end)
    assert np.max(np.abs(b["delta"] - a["delta"])) < 1e-9
    assert np.max(np.abs(b["F_int"] - a["F_int"])) < 1e-9
    assert any("terminateSimulation" in s for s in logs), logs[-3:]
    # Without early return, fmpy records the end of the step; the outputs are those at
    # lastSuccessfulTime.
    c = cs(FMU3, FORCE, 1.0, names)
    assert c["time"][-1] > t_end and abs(c["delta"][-1] - a["delta"][-1]) < 1e-9
    logs = []
    m = me(FORCE, 1.0, names, logger=lambda *x: logs.append(x[-1].decode()))
    assert abs(m["time"][-1] - t_end) < 1e-9, (m["time"][-1], t_end)
    n = len(a) - 1
    assert np.max(np.abs(at_times(m, a["time"][:n])["delta"] - a["delta"][:n])) < 1e-8
    assert abs(m["delta"][-1] - a["delta"][-1]) < 1e-8
    assert any("leaves the stroke" in s for s in logs), logs[-3:]


@pytest.mark.parametrize("config", ["default", "open-loop"])
def test_ecos_runs_the_fmi3_fmu(config):
    """Ecos (ecospy) loads the FMI 3.0 FMU and runs the default experiment and the open-loop
    configuration: bit-identical to its run of the FMI 2.0 FMU, and within 1e-8 N of fmpy's
    FMI 3.0 CS run (Ecos sums its steps in floating point: its times drift from k h by
    3e-11 s at most over the run)."""
    cfg = imp.CONFIGS[config]
    t3, r3 = imp.run_ecos(cfg, fmu=FMU_PATH.with_name("DEActuator-fmi3.fmu"))
    t2, r2 = imp.run_ecos(cfg)
    assert len(t3) == imp.STEPS + 1
    assert np.array_equal(r3["F_int"], r2["F_int"]) and np.array_equal(r3["delta"], r2["delta"])
    f = cs(FMU3, cfg, imp.STOP, ["F_int"])
    assert np.max(np.abs(t3 - f["time"])) < 1e-10
    assert np.max(np.abs(r3["F_int"] - f["F_int"])) < 1e-8


@pytest.mark.parametrize("kind", ["cs", "me"])
def test_cross_check_packages_of_the_fmi3_fmu(kind):
    """`cargo fmu --cross-check` writes fmus/3.0/{cs,me}/x86_64-linux/...; fmpy's cross-check
    validation finds no problem, and fmpy's FMI 3.0 run reproduces the reference (CS to
    1e-9 N: the reference comes from the FMI 2.0 CS face; ME to 1e-5 N)."""
    from fmpy.cross_check.validate_vendor_repo import read_csv, validate_test_fmu

    tool, version = read_model_description(FMU3).generationTool.split()[:2]
    d = FMU_PATH.parents[1] / "cross-check" / "fmus" / "3.0" / kind / "x86_64-linux" / tool / version / "DEActuator"
    assert validate_test_fmu(str(d)) == []
    ref = read_csv(str(d / "DEActuator_ref.csv"))
    fmu = str(d / "DEActuator.fmu")
    if kind == "cs":
        r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=12.0, output_interval=1e-3,
                         output=["F_int"])
        tol = 1e-9
    else:
        r = me({}, 12.0, ["F_int"])
        tol = 1e-5
    # The CSV prints times rounded to the grid: match each to the row recorded at it.
    got = at_times(r, ref["time"] + 1e-9)
    assert np.max(np.abs(got["F_int"] - ref["F_int"])) < tol
