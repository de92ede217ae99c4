"""Model Exchange through fmpy (CVode at tight tolerance, and fmpy's fixed-step Euler),
compared with the Co-Simulation run of the same experiment: open loop (the settings of
Figs. 5/6), force mode up to the stroke event, and the paper's Fig. 10 run with the
controller and the sensor noise on."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import tracking
from fmu_driver import FMU_PATH

FMU = str(FMU_PATH)
V_MAX = 6700.0


def at_times(res, times):
    """The row recorded last at each time: after the event iteration at event instants."""
    idx = np.searchsorted(res["time"], times, side="right") - 1
    return res[idx]


def cs_run(start, stop, names):
    return simulate_fmu(FMU, fmi_type="CoSimulation", stop_time=stop, output_interval=1e-3,
                        start_values=start, output=names)


def me_run(start, stop, names, solver="CVode", rtol=1e-10, step=1e-3):
    kw = dict(relative_tolerance=rtol) if solver == "CVode" else dict(step_size=step)
    return simulate_fmu(FMU, fmi_type="ModelExchange", solver=solver, stop_time=stop,
                        output_interval=step if solver == "Euler" else 1e-3,
                        start_values=start, output=names, **kw)


def test_both_interfaces_validate():
    assert validate_fmu(FMU) == []
    md = read_model_description(FMU)
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "DEActuator"
    assert md.modelExchange.providesDirectionalDerivative
    assert md.numberOfEventIndicators == 2
    states = [v.name for v in md.modelVariables if v.derivative is not None]
    assert len(md.derivatives) == 8 and len(states) == 8


@pytest.mark.parametrize("v1,v2", [(V_MAX, 0.0), (0.0, V_MAX), (3000.0, 4500.0)])
def test_open_loop_cvode_matches_co_simulation(v1, v2):
    """Figs. 5/6 settings (10 mm at 0.5 Hz, open loop): F_int within 1e-6 N (measured 2.3e-7 N
    at V1 = V_max: CVode at rtol 1e-10 against the CS exact-exponential substeps)."""
    start = {"controller.enabled": False, "V1_in": v1, "V2_in": v2}
    names = ["F_int", "delta", "F_ve1", "F_ve2"]
    cs = cs_run(start, 4.0, names)
    me = at_times(me_run(start, 4.0, names), cs["time"])
    assert np.max(np.abs(me["F_int"] - cs["F_int"])) < 1e-6
    # The imposed profile is the same function of time in both.
    assert np.max(np.abs(me["delta"] - cs["delta"])) < 1e-15


def test_euler_converges_to_co_simulation_at_first_order():
    """fmpy's forward Euler at small fixed steps (2e-5 and 1e-5 s): the error against CS
    halves with the step (first order; measured 5.7e-4 and 2.8e-4 N), and the Richardson
    extrapolation 2 y(h/2) - y(h) of the two runs agrees with CS to 1e-6 N: the Model
    Exchange right-hand side integrates to the Co-Simulation result."""
    start = {"controller.enabled": False, "V1_in": V_MAX}
    cs = cs_run(start, 0.5, ["F_int"])
    runs = [at_times(me_run(start, 0.5, ["F_int"], solver="Euler", step=h), cs["time"])["F_int"]
            for h in (2e-5, 1e-5)]
    errs = [np.max(np.abs(r - cs["F_int"])) for r in runs]
    assert 1.8 < errs[0] / errs[1] < 2.2, errs
    assert errs[1] < 4e-4, errs
    richardson = 2.0 * runs[1] - runs[0]
    assert np.max(np.abs(richardson - cs["F_int"])) < 1e-6


def test_force_mode_matches_and_the_stroke_event_is_located(capfd):
    """Force mode (the mechanics integrated) driven out of the stroke: delta within 1e-8 m of
    CS, and the run ends at the CS stroke time within 1e-9 s, with terminateSimulation and a
    message."""
    start = {"motion.mode": 3, "controller.enabled": False, "V1_in": 2000.0, "F_ext_in": 1.0}
    cs = cs_run(start, 1.0, ["delta", "F_int"])
    t_cs = cs["time"][-1]
    assert t_cs < 0.1, "the CS run must stop at the stroke (fmi2Discard)"
    # The message reaches fmpy's default logger, which prints it. (A logger passed to
    # simulate_fmu stays fmpy's process-wide logger proxy after the call returns, and a
    # later FMU message through it crashes the process: fmpy's "experimental" logger.)
    me = me_run(start, 1.0, ["delta", "F_int"])
    logs = capfd.readouterr().out.splitlines()
    t_me = me["time"][-1]
    assert abs(t_me - t_cs) < 1e-9, (t_me, t_cs)
    # On the 1 ms grid before the stroke, and at the end, where both stand at d.
    n = len(cs) - 1
    m = at_times(me, cs["time"][:n])
    assert np.max(np.abs(m["delta"] - cs["delta"][:n])) < 1e-8
    assert abs(me["delta"][-1] - cs["delta"][-1]) < 1e-8
    assert any("leaves the stroke" in s for s in logs), logs[-3:]


def test_fig10_default_run_matches_co_simulation():
    """The paper's Fig. 10 run (controller, observer and sensor noise on): F_int within 1e-5 N
    (measured 2.1e-7 N), the same noise sequence in the samples, and the same saturation
    windows."""
    names = ["F_int", "F_ref", "F_int_meas", "delta_meas", "V1_saturated", "V2_saturated"]
    cs = cs_run({}, 12.0, names)
    me = at_times(me_run({}, 12.0, names), cs["time"])
    assert np.max(np.abs(me["F_int"] - cs["F_int"])) < 1e-5
    # The samples differ only by the integration error of the truth: the noise (sigma about
    # 1e-3 N and 3e-5 m) is the same draw.
    assert np.max(np.abs(me["F_int_meas"] - cs["F_int_meas"])) < 1e-5
    assert np.max(np.abs(me["delta_meas"] - cs["delta_meas"])) < 1e-9
    t = cs["time"]
    for flag in ("V1_saturated", "V2_saturated"):
        assert tracking.windows(t, me[flag].astype(bool)) == tracking.windows(t, cs[flag].astype(bool))


# Run in a child process: a Python logger callback handed to the FMU here would outlive
# this test's instance in fmpy's process (a later test crashed in the logger).
_DEFAULT_ME_RUN = r"""
import json, sys
from fmpy import simulate_fmu
messages, calls = [], []
def logger(_env, _name, status, _category, message):
    messages.append((status, message.decode("utf-8", "replace")))
simulate_fmu(sys.argv[1], fmi_type="ModelExchange", stop_time=0.5, output=["F_int"],
             logger=logger, fmi_call_logger=calls.append)
print(json.dumps({"messages": messages, "calls": [c for c in calls
      if c.startswith(("fmi2SetTime", "fmi2CompletedIntegratorStep"))]}))
"""


def test_default_cvode_run_sets_time_past_events_without_a_warning():
    """fmpy's default Model Exchange run (CVode, its default tolerance) over the first 0.5 s
    of the default experiment: CVode evaluates past each time event and interpolates back, so
    fmi2SetTime past the next event is no warning (fmi2OK, no message); fmpy then sets the
    time to the event and handles it, so no step past an event is completed either: no
    "past the time event" message and no warning from fmi2SetTime or
    fmi2CompletedIntegratorStep."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _DEFAULT_ME_RUN, FMU], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    run = json.loads(out.strip().splitlines()[-1])
    past = [m for m in run["messages"] if "past the time event" in m[1]]
    assert past == [], f"{len(past)} messages, the first: {past[:1]}"
    warned = [c for c in run["calls"] if not c.endswith("-> OK")]
    assert warned == [], f"{len(warned)} calls not OK, the first: {warned[:1]}"
    # CVode did evaluate past events: the run reached them (the check is not vacuous).
    assert sum(c.startswith("fmi2SetTime") for c in run["calls"]) > 500
