//! Regression tests of what the fuzz targets (`fuzz/`) found, through the C API. Each input
//! that crashed a target is also kept in `fuzz/regressions/<target>/`, which `fuzz/run.sh`
//! replays; the tests below replay the same bytes where they are states of the current format.
mod common;

use common::oracle::{instantiation_accepted, reseal, step_end_ok};
use common::{vr, Fmu};
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::model_description;
use std::ffi::CString;
use std::ptr;

/// fmu_state target, `fuzz/regressions/fmu_state/reference_period_subnormal`: a state with
/// `reference.period = 5.4e-312` s was accepted and stepped to F_ref = NaN, because t / P
/// overflows to infinity. The same period set through fmi2SetReal did the same. A period that
/// time cannot resolve must be refused at initialization, naming the parameter, or give finite
/// values; a period of 1 us still runs.
#[test]
fn reference_period_too_short_for_time_is_refused_or_finite() {
    for period in [5.4e-312, 1e-300, 1e-7, 1e-6] {
        let f = Fmu::new();
        assert_eq!(f.setup(0.0), Status::Ok);
        assert_eq!(f.set_real("reference.period", period), Status::Ok);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        let exit = unsafe { fmi2ExitInitializationMode(f.c) };
        if exit == Status::Error {
            assert!(
                f.last_message().contains("reference.period"),
                "P = {period:e}: {}",
                f.last_message()
            );
            assert!(period < 1e-6, "P = {period:e} s refused");
            continue;
        }
        assert_eq!(exit, Status::Ok);
        let mut t = 0.0;
        for _ in 0..10 {
            assert_eq!(
                f.step(t, 1e-3),
                Status::Ok,
                "P = {period:e}: {:?}",
                f.messages()
            );
            t += 1e-3;
            let f_ref = f.real("F_ref");
            let mut rate = f64::NAN;
            let order = 1;
            let s =
                unsafe { fmi2GetRealOutputDerivatives(f.c, &vr("F_ref"), 1, &order, &mut rate) };
            assert_eq!(s, Status::Ok);
            assert!(
                f_ref.is_finite() && rate.is_finite() && f.real("F_int").is_finite(),
                "P = {period:e} s: F_ref = {f_ref}, dF_ref/dt = {rate}"
            );
        }
    }
}

/// Every Real output of `f` is finite.
fn outputs_finite(f: &Fmu) -> Result<(), String> {
    for v in de_actuator::variables::VARIABLES {
        if v.causality == de_actuator::variables::Causality::Output
            && matches!(v.kind, de_actuator::variables::Kind::Real { .. })
        {
            let x = f.real(v.name);
            if !x.is_finite() {
                return Err(format!("{} = {x}", v.name));
            }
        }
    }
    Ok(())
}

/// fmu_state target, `fuzz/regressions/fmu_state/film_lambda_r_subnormal`: with
/// `film.lambda_r = 3.26e-312` (positive, below film.lambda_p, so accepted) a step returned
/// fmi2Discard with F_int = NaN, where every output at the last successful time must be valid.
/// The same value set through fmi2SetReal: refused at initialization naming the parameter, or
/// every step (fmi2OK or fmi2Discard) leaves finite outputs.
#[test]
fn film_lambda_r_near_zero_is_refused_or_finite() {
    for lambda_r in [3.26e-312, 1e-300, 1e-12] {
        let f = Fmu::new();
        assert_eq!(f.setup(0.0), Status::Ok);
        assert_eq!(f.set_real("film.lambda_r", lambda_r), Status::Ok);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        let exit = unsafe { fmi2ExitInitializationMode(f.c) };
        if exit == Status::Error {
            assert!(
                f.last_message().contains("film.lambda_r"),
                "lambda_r = {lambda_r:e}: {}",
                f.last_message()
            );
            continue;
        }
        assert_eq!(exit, Status::Ok);
        if let Err(e) = outputs_finite(&f) {
            panic!("lambda_r = {lambda_r:e}, after initialization: {e}");
        }
        let mut t = 0.0;
        for _ in 0..20 {
            let s = f.step(t, 1e-3);
            assert!(matches!(s, Status::Ok | Status::Discard), "{s:?}");
            if let Err(e) = outputs_finite(&f) {
                panic!(
                    "lambda_r = {lambda_r:e}, after a step to {}: {s:?}: {e}",
                    t + 1e-3
                );
            }
            if s == Status::Discard {
                break;
            }
            t += 1e-3;
        }
    }
}

/// The bytes of a fuzz input kept in `fuzz/regressions/<target>/`.
fn input(target: &str, name: &str) -> Vec<u8> {
    let p = format!(
        "{}/fuzz/regressions/{target}/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn serialize(c: Fmi2Component, s: Fmi2FmuState) -> Vec<u8> {
    let mut n = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c, s, &mut n) },
        Status::Ok
    );
    let mut b = vec![0u8; n];
    let st = unsafe { fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut Fmi2Byte, n) };
    assert_eq!(st, Status::Ok);
    b
}

/// The serialized state of the instance itself.
fn own_state(c: Fmi2Component) -> Vec<u8> {
    let mut s: Fmi2FmuState = ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut s) }, Status::Ok);
    let b = serialize(c, s);
    assert_eq!(unsafe { fmi2FreeFMUstate(c, &mut s) }, Status::Ok);
    b
}

/// Replays an `fmu_state` input as the target does: the flags byte's bit 0 reseals, the rest
/// goes to fmi2DeSerializeFMUstate of an instance that ran 1 ms. Returns the status, the
/// handle, the last message, and whether the instance's own state stayed byte-identical.
fn replay_state(f: &Fmu, data: &[u8]) -> (Status, Fmi2FmuState, String, bool) {
    let (&flags, bytes) = data.split_first().expect("a flags byte");
    let mut bytes = bytes.to_vec();
    if flags & 1 == 1 {
        reseal(&mut bytes);
    }
    let before = own_state(f.c);
    let mut s: Fmi2FmuState = ptr::null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut s)
    };
    let same = own_state(f.c) == before;
    (st, s, f.last_message(), same)
}

/// An fmu_state input refused with a message that contains each of `why`, the instance
/// untouched and no handle made.
fn assert_refused(name: &str, why: &[&str]) {
    assert_refused_bytes(name, &input("fmu_state", name), why);
}

/// As [`assert_refused`], for an input given by its bytes.
fn assert_refused_bytes(name: &str, data: &[u8], why: &[&str]) {
    let f = Fmu::started(&[], &[]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    let (st, s, msg, same) = replay_state(&f, data);
    assert_eq!(st, Status::Error, "{name} accepted");
    assert!(s.is_null(), "{name}: a handle for a refused state");
    assert!(same, "{name}: the refusal changed the instance");
    for w in why {
        assert!(msg.contains(w), "{name}: {msg:?} does not name {w:?}");
    }
}

/// The inputs of findings 1-4 as found (`reference_period_subnormal`,
/// `film_lambda_r_subnormal`, `controller_internals_nan`, `saved_output_nan`) are states of
/// the format before the interface byte: today they are refused at the envelope, with or
/// without the fixes, naming the unknown interface, and prove only that. Each fix is proved by
/// the same forgery in the current format (the `_2` inputs, in the tests below), which reaches
/// the rule the fix added.
#[test]
fn inputs_of_the_format_before_the_interface_byte_are_refused_at_the_envelope() {
    for name in [
        "reference_period_subnormal",
        "film_lambda_r_subnormal",
        "controller_internals_nan",
        "saved_output_nan",
    ] {
        assert_refused(name, &["unknown interface (code 38)"]);
    }
}

/// fmu_state target, finding 1 in the current format (`reference_period_subnormal_2`: a state
/// with a run, stepped 1 ms, whose reference.period is 5.4e-312 s): refused at
/// fmi2DeSerializeFMUstate by the parameter rule (`check_reference_period`), naming the period.
/// Without the rule it is accepted and steps to F_ref = NaN.
#[test]
fn a_state_with_a_reference_period_below_the_resolution_of_time_is_refused() {
    assert_refused(
        "reference_period_subnormal_2",
        &[
            "reference.period = ",
            "violates reference.period >= the shortest period",
        ],
    );
}

/// fmu_state target, finding 2 in the current format (`film_lambda_r_subnormal_2`: a state with
/// a run whose film.lambda_r is 3.26e-312): refused at fmi2DeSerializeFMUstate by the film's
/// finite-forces rule (`ConfigError::FilmForces`), naming the parameter.
#[test]
fn a_state_with_film_constants_that_overflow_is_refused() {
    assert_refused(
        "film_lambda_r_subnormal_2",
        &[
            "film.lambda_r = ",
            "the film's forces at rest are not finite",
        ],
    );
}

/// fmu_state target, finding 3 (`controller_internals_nan_2`, the current format): a state
/// whose controller holds NaN estimates, samples and held measurements, with every output
/// finite, was accepted, and one step later est.* were NaN while the step returned fmi2OK. A
/// run never holds them (its samples are of a finite plant state), so `ControlState::check`
/// refuses the state, naming the first field.
#[test]
fn controller_internals_nan_are_refused() {
    assert_refused(
        "controller_internals_nan_2",
        &["meas[0] = NaN", "not finite"],
    );
}

/// fmu_state target, finding 4 (`saved_output_nan_2`, the current format): a state with a run
/// whose saved delta_ddot is NaN was accepted, and fmi2GetReal returned NaN until the next
/// step. `Saved::into_model` refuses it, naming the output.
#[test]
fn saved_output_nan_is_refused() {
    assert_refused(
        "saved_output_nan_2",
        &["delta_ddot = NaN", "not a finite number"],
    );
}

/// fmu_state target, `crash-d5265dbb...` (60 s CI run): a terminated state whose saved F_ve2 is
/// NaN was accepted; its next step was refused (fmi2Error, terminated, as saved) and left
/// F_ve2 NaN. The saved output is refused by name.
#[test]
fn terminated_state_with_nan_output_is_refused() {
    assert_refused(
        "crash-d5265dbbc4993c976fbfff6b2055d9df9920ac1e",
        &["F_ve2 = NaN", "not a finite number"],
    );
}

/// fmu_state target, `restored_clock_off_grid_2`: a state at t = 0.005000000130967237 s, 1.3e-10
/// s after the grid point 5 ms, was accepted, and its next 1 ms step ended at 6 ms. No step
/// ends that close to a grid point without ending on it: the time is refused, naming the point.
#[test]
fn restored_time_beside_the_grid_is_refused() {
    assert_refused(
        "restored_clock_off_grid_2",
        &[
            "time 0.005000000130967237 s",
            "substep grid point at 0.005 s",
        ],
    );
}

/// The time of a Co-Simulation instance (fmi2LastSuccessfulTime).
fn time(f: &Fmu) -> f64 {
    let mut t = f64::NAN;
    let s = unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
    assert_eq!(s, Status::Ok);
    t
}

/// fmu_state target, `restored_clock_off_grid` (an oracle bug): the input is a state in
/// initialization mode, without a run, with sensor.Ts = 9.999997671693564e-4 s. Its first 1 ms
/// step ends at the sample instant 0.9999997671693564 ms, 2.3e-10 s before t + h: a sample
/// within the grid tolerance (1e-6 solver.max_step) of a communication point is taken as
/// that point, as documented (docs/fmi.md). The oracle's bound was 1e-12 relative; its rule
/// (`common::oracle::step_end_ok`) is now the FMU's. The same happens with the parameter set
/// through fmi2SetReal.
#[test]
fn a_step_ends_on_a_sample_within_the_grid_tolerance() {
    let ts = 9.999997671693564e-4;
    let f = Fmu::started(&[("sensor.Ts", ts)], &[]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    let now = time(&f);
    assert_eq!(now, ts, "the step ends at the sample instant");
    assert!(
        step_end_ok(0.0, 1e-3, now, 1e-3),
        "the oracle refuses t = {now}"
    );
    // The next step from the communication point the master holds goes on from there.
    assert_eq!(f.step(1e-3, 1e-3), Status::Ok, "{:?}", f.messages());
    assert!(step_end_ok(1e-3, 1e-3, time(&f), 1e-3), "{}", time(&f));
    // A step that ends farther from t + h than the tolerance is refused by the oracle.
    assert!(!step_end_ok(0.0, 1e-3, 1e-3 - 2e-9, 1e-3));
    assert!(!step_end_ok(0.0, 1e-3, 1e-3 + 2e-9, 1e-3));

    // The fuzz input itself: accepted, initialized, and its step ends where the oracle allows.
    let g = Fmu::started(&[], &[]);
    assert_eq!(g.step(0.0, 1e-3), Status::Ok);
    let (st, s, msg, _) = replay_state(&g, &input("fmu_state", "restored_clock_off_grid"));
    assert_eq!(st, Status::Ok, "{msg}");
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s) }, Status::Ok);
    let mut s = s;
    assert_eq!(unsafe { fmi2FreeFMUstate(g.c, &mut s) }, Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(g.c) }, Status::Error);
    assert_eq!(unsafe { fmi2ExitInitializationMode(g.c) }, Status::Ok);
    assert_eq!(g.step(0.0, 1e-3), Status::Ok, "{:?}", g.messages());
    let now = time(&g);
    assert!(step_end_ok(0.0, 1e-3, now, 1e-3), "t = {now}");
}

/// call_sequence target, `deserialize_good_refused`: a Model Exchange instance in event mode
/// whose time the master set past pending time events (fmi2SetTime(0.0078) with samples due
/// every 1 ms) saved a state that fmi2DeSerializeFMUstate refused ("the next controller sample
/// ... does not follow the time"): a state the FMU produced did not round-trip. In Model
/// Exchange the importer sets the time, so the clocks need only follow each other; the
/// restored instance reports the missed event at the next fmi2NewDiscreteStates, as the
/// original does.
#[test]
fn a_model_exchange_state_past_a_missed_event_round_trips() {
    let run = |c: Fmi2Component| unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
        let mut info = std::mem::zeroed();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), Status::Ok);
        // Past the pending time event at 1 ms: taken without a word (told only by
        // fmi2CompletedIntegratorStep).
        assert_eq!(fmi2SetTime(c, 0.007812619211108568), Status::Ok);
    };
    let guid = model_description::guid();
    let (a, log_a, _cb_a) = Fmu::instantiate_with(guid, FMI2_MODEL_EXCHANGE, false);
    run(a);
    let mut s: Fmi2FmuState = ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(a, &mut s) }, Status::Ok);
    let bytes = serialize(a, s);
    let (b, log_b, _cb_b) = Fmu::instantiate_with(guid, FMI2_MODEL_EXCHANGE, false);
    let mut r: Fmi2FmuState = ptr::null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(b, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut r)
    };
    assert_eq!(st, Status::Ok, "{:?}", log_b.lock().unwrap().last());
    assert_eq!(
        serialize(b, r),
        bytes,
        "the state re-serializes identically"
    );
    assert_eq!(unsafe { fmi2SetFMUstate(b, r) }, Status::Ok);
    for (c, log) in [(a, &log_a), (b, &log_b)] {
        let mut info = unsafe { std::mem::zeroed() };
        assert_eq!(
            unsafe { fmi2NewDiscreteStates(c, &mut info) },
            Status::Error
        );
        let m = log.lock().unwrap().last().cloned().expect("a message");
        assert!(m.2.contains("0.001"), "the missed event is named: {m:?}");
    }
    unsafe {
        fmi2FreeFMUstate(a, &mut s);
        fmi2FreeFMUstate(b, &mut r);
        fmi2FreeInstance(a);
        fmi2FreeInstance(b);
    }
}

/// strings target, `instantiate_accepted` (an oracle bug): fmi2Instantiate("y", Co-Simulation,
/// "{a1296b1b-...}") returned an instance where the oracle expected a refusal. That GUID is
/// DEController.fmu's: the binary serves both FMUs and instantiates the model a GUID names.
/// (The input carries DEController's current GUID, which changed when its states became
/// serializable; the finding had the one before.)
/// The oracle (`common::oracle::instantiation_accepted`) now accepts both GUIDs, and still
/// nothing else.
#[test]
fn the_controller_guid_instantiates_the_controller() {
    let data = input("strings", "instantiate_accepted");
    // flags, then the name "y" (length 1), then the GUID bytes (length 38).
    assert_eq!(&data[..3], &[0x04, 0x01, b'y']);
    let guid = &data[4..4 + data[3] as usize];
    assert_eq!(guid, model_description::controller::guid().as_bytes());
    assert!(instantiation_accepted(Some(b"y"), Some(guid), false));
    let g = CString::new(guid).unwrap();
    let (c, _log, _cb) = Fmu::instantiate_with(g.to_str().unwrap(), FMI2_CO_SIMULATION, false);
    assert!(!c.is_null(), "the controller's GUID is refused");
    unsafe { fmi2FreeInstance(c) };
    let plant = model_description::guid().as_bytes();
    // DEController.fmu has no Model Exchange interface.
    assert!(!instantiation_accepted(Some(b"y"), Some(guid), true));
    let (c, _log, _cb) = Fmu::instantiate_with(g.to_str().unwrap(), FMI2_MODEL_EXCHANGE, false);
    assert!(
        c.is_null(),
        "the controller instantiated for Model Exchange"
    );
    for me in [false, true] {
        assert!(instantiation_accepted(Some(b"y"), Some(plant), me));
        assert!(!instantiation_accepted(Some(b""), Some(plant), me));
        assert!(!instantiation_accepted(None, Some(guid), me));
        assert!(!instantiation_accepted(Some(b"y"), Some(b"{a1296b1b}"), me));
        assert!(!instantiation_accepted(Some(b"y"), None, me));
    }
}

/// fmi3_call_sequence target, `fuzz/regressions/fmi3_call_sequence/own_state_refused_negative_voltage`:
/// a Model Exchange instance accepted, through SetContinuousStates, an applied voltage of
/// -2.3e-6 V (an integrator's trial state), and then refused the state it had itself
/// serialized ("the applied voltage V1 ... is outside [0, V_max]"). A Model Exchange state is
/// held to what SetContinuousStates accepts: any finite values, a voltage below zero, a
/// position beyond the stroke and a QLV state beyond the bound of eq 8 among them. Both faces share the rule; here through FMI 2.0.
#[test]
fn a_model_exchange_state_the_importer_set_round_trips() {
    use de_actuator::sim::N_STATES;
    let guid = model_description::guid();
    let v1 = N_STATES - 2; // the states end with the applied voltages V1, V2
    for (what, index, value) in [
        ("V1 below zero", v1, -2.3e-6),
        ("V2 above V_max", v1 + 1, 7000.0),
        ("delta beyond the stroke", 0, 0.03),
        ("h12 beyond the QLV bound of eq 8", 3, 9e252),
    ] {
        let (a, _log_a, _cb_a, mut x) = model_exchange_at_half_a_millisecond(None);
        unsafe {
            x[index] = value;
            assert_eq!(fmi2SetContinuousStates(a, x.as_ptr(), N_STATES), Status::Ok);
        }
        let mut s: Fmi2FmuState = ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(a, &mut s) }, Status::Ok);
        let bytes = serialize(a, s);
        let (b, log_b, _cb_b) = Fmu::instantiate_with(guid, FMI2_MODEL_EXCHANGE, false);
        let mut r: Fmi2FmuState = ptr::null_mut();
        let st = unsafe {
            fmi2DeSerializeFMUstate(b, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut r)
        };
        assert_eq!(st, Status::Ok, "{what}: {:?}", log_b.lock().unwrap().last());
        assert_eq!(serialize(b, r), bytes, "{what}: re-serializes identically");
        assert_eq!(unsafe { fmi2SetFMUstate(b, r) }, Status::Ok);
        // The restored instance holds the states set and evaluates as the original does.
        let mut y = [0.0; N_STATES];
        let (mut da, mut db) = ([0.0; N_STATES], [0.0; N_STATES]);
        unsafe {
            assert_eq!(
                fmi2GetContinuousStates(b, y.as_mut_ptr(), N_STATES),
                Status::Ok
            );
            let sa = fmi2GetDerivatives(a, da.as_mut_ptr(), N_STATES);
            let sb = fmi2GetDerivatives(b, db.as_mut_ptr(), N_STATES);
            assert_eq!(sa, sb, "{what}: derivatives' status");
        }
        assert_eq!(y.map(f64::to_bits), x.map(f64::to_bits), "{what}: states");
        assert_eq!(
            da.map(f64::to_bits),
            db.map(f64::to_bits),
            "{what}: derivatives"
        );
        unsafe {
            fmi2FreeFMUstate(a, &mut s);
            fmi2FreeFMUstate(b, &mut r);
            fmi2FreeInstance(a);
            fmi2FreeInstance(b);
        }
    }
}

/// A DEController instance set up for Co-Simulation (not yet initialized).
fn controller() -> Fmu {
    let f = Fmu::of_guid(common::linked(), model_description::controller::guid());
    assert_eq!(f.setup(0.0), Status::Ok);
    f
}

/// controller_state target, finding 10 (`fuzz/regressions/controller_state/value_nan_after_steps`,
/// an FMU bug): a DEController state before the run with `reference.period = 2.9e-315` s
/// initialized, and its steps returned fmi2OK with F_ref = NaN (both commands at V_max). The
/// plant refuses such a period since finding 1; DEController's own parameter check had only
/// `reference.period > 0`. Both models now share the rule (`check_reference_period`):
/// through fmi2SetReal, a period below 1 us is refused at ExitInitializationMode naming it,
/// and 1 us runs with a finite reference.
#[test]
fn controller_reference_period_too_short_for_time_is_refused() {
    for period in [2.90116612e-315, 5.4e-312, 1e-300, 1e-7, 1e-6] {
        let f = controller();
        assert_eq!(f.set_real("reference.period", period), Status::Ok);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        let exit = unsafe { fmi2ExitInitializationMode(f.c) };
        if period < 1e-6 {
            assert_eq!(exit, Status::Error, "P = {period:e} s accepted");
            let m = f.last_message();
            assert!(
                m.contains("reference.period") && m.contains(">= the shortest period"),
                "P = {period:e}: {m}"
            );
            continue;
        }
        assert_eq!(exit, Status::Ok, "{:?}", f.messages());
        for k in 0..10 {
            assert_eq!(f.step(k as f64 * 1e-3, 1e-3), Status::Ok);
            let f_ref = f.real("F_ref");
            assert!(f_ref.is_finite(), "P = {period:e} s: F_ref = {f_ref}");
        }
    }
}

/// The same finding, as the fuzz input replays it: the state (the input from its envelope's
/// magic on, after the target's flags, count and nine measurement bytes) is of the current
/// format and is accepted, as a state before the run is (its parameters are checked where
/// the API checks them); initializing it is refused naming the period. And a state with a
/// run whose period was forged to the same value is refused at fmi2DeSerializeFMUstate by
/// content, naming the period, the instance untouched.
#[test]
fn controller_state_with_too_short_reference_period_is_refused() {
    let guid = model_description::controller::guid();
    let data = input("controller_state", "value_nan_after_steps");
    let at = data
        .windows(8)
        .position(|w| w == b"DEActFMU")
        .expect("an envelope");
    assert_eq!(at, 2 + 9 * 9, "the envelope follows the measurements");
    let mut bytes = data[at..].to_vec();
    common::oracle::reseal_for(&mut bytes, guid.as_bytes());
    let f = controller();
    let mut s: Fmi2FmuState = ptr::null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut s)
    };
    assert_eq!(st, Status::Ok, "{}", f.last_message());
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(f.c) },
        Status::Error,
        "the finding's state initialized"
    );
    assert!(
        f.last_message()
            .contains("290116612 violates reference.period >= the shortest period"),
        "{}",
        f.last_message()
    );

    // A state with a run: a marker period, set through the API, replaced in the payload.
    let marker = 6.123456789f64;
    let g = controller();
    assert_eq!(g.set_real("reference.period", marker), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(g.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(g.c) }, Status::Ok);
    assert_eq!(g.step(0.0, 1e-3), Status::Ok);
    let mut bytes = own_state(g.c);
    let pattern = marker.to_le_bytes();
    let hits: Vec<usize> = (0..bytes.len() - 8)
        .filter(|&i| bytes[i..i + 8] == pattern)
        .collect();
    assert_eq!(hits.len(), 1, "the marker period once in the payload");
    bytes[hits[0]..hits[0] + 8].copy_from_slice(&2.90116612e-315f64.to_le_bytes());
    common::oracle::reseal_for(&mut bytes, guid.as_bytes());
    let before = own_state(g.c);
    let mut s: Fmi2FmuState = ptr::null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(g.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut s)
    };
    assert_eq!(st, Status::Error, "a forged period with a run accepted");
    assert!(s.is_null());
    assert_eq!(own_state(g.c), before, "the refusal changed the instance");
    let m = g.last_message();
    assert!(
        m.contains("290116612 violates reference.period >= the shortest period"),
        "{m}"
    );
}

/// fmu_state target, finding 11 (`fuzz/regressions/fmu_state/v_max_maxwell_overflow`, found
/// on the final code of the round): a state before the run with `V_max = 8.98e157` V (and
/// `film.t0 = 4.97e25` m, `film.lambda_p = 4.08`: positive, so accepted) initialized, and its
/// first 1 ms step returned fmi2OK with `F_int = inf`: `V^2` overflows in the Maxwell force
/// `x V^2` (eq 2) once the driver's voltage is past about 6.7e154 V (at x = 2d = 0.04 m). The same values set through
/// fmi2SetReal did the same. The largest Maxwell force, at `V_max` and the far end of the
/// stroke `x = 2d`, must be finite: ExitInitializationMode refuses, naming V_max and eq 2; just
/// below the bound the run initializes and its twenty 1 ms steps return fmi2OK with finite
/// outputs.
#[test]
fn v_max_whose_maxwell_force_overflows_is_refused() {
    let absurd = [
        ("V_max", 8.98323131306154e157),
        ("film.t0", 4.974971532878122e25),
        ("film.lambda_p", 4.083302594045393),
    ];
    for reals in [&absurd[..], &absurd[..1], &[("V_max", 1e156)][..]] {
        let f = Fmu::new();
        assert_eq!(f.setup(0.0), Status::Ok);
        for (name, x) in reals {
            assert_eq!(f.set_real(name, *x), Status::Ok, "{name}");
        }
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        assert_eq!(
            unsafe { fmi2ExitInitializationMode(f.c) },
            Status::Error,
            "{reals:?} initialized"
        );
        let m = f.last_message();
        assert!(
            m.contains(&format!("V_max = {} V", reals[0].1))
                && m.contains("Maxwell force")
                && m.contains("eq 2")
                && m.contains("not finite"),
            "{m}"
        );
    }
    // Below the bound (2d V^2 = 4e306 is finite), the run starts and every step is OK and finite.
    let f = Fmu::new();
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(f.set_real("V_max", 1e154), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    for k in 0..20 {
        let t = f64::from(k) * 1e-3;
        let s = f.step(t, 1e-3);
        assert_eq!(s, Status::Ok, "the step from {t} s: {:?}", f.messages());
        outputs_finite(&f).unwrap_or_else(|e| panic!("after a step to {}: {e}", t + 1e-3));
    }
    // The finding's input: the state, saved in Initialization Mode before the run, is
    // accepted (its parameters are checked when the run is built), and the run it would
    // build is refused, naming V_max.
    let f = Fmu::started(&[], &[]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    let (st, mut s, msg, _) = replay_state(&f, &input("fmu_state", "v_max_maxwell_overflow"));
    assert_eq!(st, Status::Ok, "{msg}");
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Error);
    assert!(
        f.last_message().contains("V_max = 89832313130615") && f.last_message().contains("eq 2"),
        "{}",
        f.last_message()
    );
}

/// What finding 11 showed beyond V_max: a step may produce a force that is not finite from a
/// finite plant state, where no parameter bound can help, because the inputs drive it.
/// Position mode with `m = 1e307` kg and an imposed acceleration of 100 m/s^2 (the derivative
/// of delta_dot_in, fmi2SetRealInputDerivatives): `F_int = m delta_ddot + F_act` overflows
/// (eq 14), inside the stroke.
/// - A step whose substep ends at a sample (the 1 ms step, sensor.Ts = 1 ms): the sensor would
///   sample F_int = inf into the controller, whose state could then never be restored. The run
///   stops there without taking the sample, a Discard naming it.
/// - A step that ends between samples (0.5 ms): it reaches its end, where F_int is not
///   finite; the run ends there, a Discard naming the output, which keeps its last value.
///
/// Either way every output stays finite, and the state saved there restores into a new
/// instance.
#[test]
fn a_step_whose_force_overflows_is_discarded_with_finite_outputs() {
    for (h, stop, place, why) in [
        (
            1e-3,
            2e-3,
            "stopped at t = 0.002 s, inside the step [0.001, 0.002] s",
            "the force sensor's sample of F_int = inf is not finite (it is not taken",
        ),
        (
            5e-4,
            1.5e-3,
            "stopped at the end of the step [0.001, 0.0015] s",
            "F_int = inf is not finite there (it keeps its last value",
        ),
    ] {
        let f = Fmu::open_loop(&[("m", 1e307)], &[("motion.mode", 2)]);
        assert_eq!(f.step(0.0, 1e-3), Status::Ok);
        let before = f.real("F_int");
        assert!(before.is_finite());
        let order = 1;
        let accel = 100.0;
        let s = unsafe { fmi2SetRealInputDerivatives(f.c, &vr("delta_dot_in"), 1, &order, &accel) };
        assert_eq!(s, Status::Ok);
        assert_eq!(
            f.step(1e-3, h),
            Status::Discard,
            "h = {h}: {:?}",
            f.messages()
        );
        let m = f.last_message();
        assert!(m.contains(why) && m.contains(place), "h = {h}: {m}");
        outputs_finite(&f).unwrap_or_else(|e| panic!("h = {h}, after the Discard: {e}"));
        assert_eq!(
            f.real("F_int"),
            before,
            "h = {h}: F_int keeps its last value"
        );
        let mut t = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) },
            Status::Ok
        );
        assert_eq!(t, stop, "h = {h}");
        assert_eq!(f.step(t, 1e-3), Status::Error, "doStep in stepFailed");
        // The state saved after the Discard restores into a new instance.
        let b = own_state(f.c);
        let g = Fmu::new();
        let mut s: Fmi2FmuState = ptr::null_mut();
        let st =
            unsafe { fmi2DeSerializeFMUstate(g.c, b.as_ptr() as *const Fmi2Byte, b.len(), &mut s) };
        assert_eq!(st, Status::Ok, "h = {h}: {:?}", g.messages());
        assert_eq!(unsafe { fmi2SetFMUstate(g.c, s) }, Status::Ok);
        assert_eq!(unsafe { fmi2FreeFMUstate(g.c, &mut s) }, Status::Ok);
        assert_eq!(g.real("F_int"), before);
    }
}

/// The profile's counterpart of finding 11: with `m = 1e307` kg, the profile's inertial force
/// `m A (2 pi f)^2` overflows at A = 0.01 m and f = 10 Hz (3.9e308 N). ExitInitializationMode
/// refuses it, naming m, the amplitude and the frequency; at f = 1 Hz (3.9e306 N) the run
/// starts and its twenty 1 ms steps return fmi2OK with finite outputs.
#[test]
fn a_profile_whose_inertial_force_overflows_is_refused() {
    for (frequency, ok) in [(10.0, false), (1.0, true)] {
        let f = Fmu::new();
        assert_eq!(f.setup(0.0), Status::Ok);
        for (name, x) in [
            ("m", 1e307),
            ("motion.amplitude", 0.01),
            ("motion.frequency", frequency),
        ] {
            assert_eq!(f.set_real(name, x), Status::Ok, "{name}");
        }
        assert_eq!(f.set_int("motion.mode", 1), Status::Ok);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        let exit = unsafe { fmi2ExitInitializationMode(f.c) };
        if !ok {
            assert_eq!(exit, Status::Error, "f = {frequency} Hz initialized");
            let m = f.last_message();
            assert!(
                m.contains(&format!(
                    "m = {} kg, motion.amplitude = 0.01 m, motion.frequency = 10 Hz",
                    1e307
                )) && m.contains("inertial force")
                    && m.contains("not finite"),
                "{m}"
            );
            continue;
        }
        assert_eq!(exit, Status::Ok, "{:?}", f.messages());
        for k in 0..20 {
            let t = f64::from(k) * 1e-3;
            let s = f.step(t, 1e-3);
            assert_eq!(s, Status::Ok, "the step from {t} s: {:?}", f.messages());
            outputs_finite(&f).unwrap_or_else(|e| panic!("after a step to {}: {e}", t + 1e-3));
        }
    }
}

/// DEController's counterpart of finding 11: its loop takes only finite values too. A force
/// measurement of f64::MAX N (finite, so accepted) starts the estimate at it; the next tick's
/// estimate (eq 16) overflows. The step is refused with fmi2Error naming the estimate and the
/// time, and nothing changes: the outputs and the serialized state are those before the step,
/// every output finite. The loop holds the huge sample, so the next step is refused too;
/// after fmi2Reset the FMU runs again with a measurement of 0.3 N.
#[test]
fn controller_estimate_that_overflows_refuses_the_step() {
    let f = controller();
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    assert_eq!(f.set_real("F_int_meas", f64::MAX), Status::Ok);
    let mut t = 0.0;
    let mut refused = false;
    for _ in 0..5 {
        let before = own_state(f.c);
        let s = f.step(t, 1e-3);
        if s == Status::Error {
            let m = f.last_message();
            assert!(
                m.contains("the observer's estimate est.* (eq 16) would not be finite")
                    && m.contains("nothing was changed"),
                "{m}"
            );
            assert_eq!(
                own_state(f.c),
                before,
                "the refused step changed the instance"
            );
            refused = true;
            break;
        }
        assert_eq!(s, Status::Ok, "{:?}", f.messages());
        t += 1e-3;
    }
    assert!(refused, "the estimate of f64::MAX N never overflowed");
    for name in ["V1_cmd", "V2_cmd", "est.F_int", "est.delta"] {
        assert!(f.real(name).is_finite(), "{name}");
    }
    assert_eq!(
        f.step(t, 1e-3),
        Status::Error,
        "the held sample is still there"
    );
    assert_eq!(unsafe { fmi2Reset(f.c) }, Status::Ok);
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    assert_eq!(f.set_real("F_int_meas", 0.3), Status::Ok);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok, "{:?}", f.messages());
    assert_eq!(f.step(1e-3, 1e-3), Status::Ok, "{:?}", f.messages());
}

/// fmi3_fmu_state target, finding 12 (`fuzz/regressions/fmi3_fmu_state/me_output_overflow`,
/// found 17 min into the one-hour run on the code with finding 11 fixed): a Model Exchange
/// instance holds any finite states the importer sets, and the outputs and derivatives it
/// computed from them could be infinite with fmi3OK (the input: `F_int = inf` after an Euler
/// step). Here through FMI 2.0 in force mode with a voltage state of 1e160 V (finite, so
/// SetContinuousStates takes it): F_em = k_em x V^2 overflows (eq 2), and with it delta_ddot
/// and der(delta_dot) = (F_ext_in - F_act) / m (eq 14). fmi2GetReal of an output and
/// fmi2GetDerivatives now return fmi2Discard naming the value that is not finite (the
/// integrator should reduce its step, as where the mechanism cannot be evaluated), and write
/// nothing; back at finite states both return fmi2OK with finite values.
#[test]
fn model_exchange_values_that_overflow_are_a_discard() {
    use de_actuator::sim::N_STATES;
    let (a, log, _cb, mut x) = model_exchange_at_half_a_millisecond(Some(3));
    let good = x;
    x[N_STATES - 2] = 1e160; // V1
    let outputs = [vr("F_int"), vr("delta_ddot"), vr("F_em1")];
    unsafe {
        assert_eq!(fmi2SetContinuousStates(a, x.as_ptr(), N_STATES), Status::Ok);
        let mut y = [7.0; 3];
        let s = fmi2GetReal(a, outputs.as_ptr(), 3, y.as_mut_ptr());
        let m = log
            .lock()
            .unwrap()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default();
        assert_eq!(s, Status::Discard, "{m}");
        assert!(
            m.contains("is not finite") && m.contains("reduce the step"),
            "{m}"
        );
        assert_eq!(y, [7.0; 3], "a Discard wrote values");
        let mut d = [7.0; N_STATES];
        let s = fmi2GetDerivatives(a, d.as_mut_ptr(), N_STATES);
        let m = log
            .lock()
            .unwrap()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default();
        assert_eq!(s, Status::Discard, "{m}");
        assert!(m.contains("is not finite"), "{m}");
        assert_eq!(
            fmi2SetContinuousStates(a, good.as_ptr(), N_STATES),
            Status::Ok
        );
        let s = fmi2GetReal(a, outputs.as_ptr(), 3, y.as_mut_ptr());
        assert_eq!(s, Status::Ok);
        assert!(y.iter().all(|v| v.is_finite()), "{y:?}");
        assert_eq!(fmi2GetDerivatives(a, d.as_mut_ptr(), N_STATES), Status::Ok);
        assert!(d.iter().all(|v| v.is_finite()), "{d:?}");
        fmi2FreeInstance(a);
    }
}

/// fmu_state target, finding 13 (`fuzz/regressions/fmu_state/output_not_the_state`, found 33
/// min into the one-hour run on the code with finding 11 fixed, after 1.37 million
/// executions): a forged Co-Simulation state with a run whose saved output `delta` was
/// -8.7e289 m while its plant state held 9.4e-5 m (finite, so the output check passed) was
/// accepted; its next step was refused for a documented reason (the stop time), and the forged
/// output stayed, far outside the stroke. A Co-Simulation run writes delta, delta_dot, V1 and
/// V2 from its plant state: a state whose saved ones differ from it is refused, naming the
/// output, and the instance is unchanged. Its QLV state h21 = 9e252 N is refused first now
/// (the values eq 8 reaches); with that state set to 0 (and the checksum resealed), the
/// outputs are.
#[test]
fn a_state_whose_outputs_are_not_its_plant_state_is_refused() {
    let name = "output_not_the_state";
    assert_refused(
        name,
        &[
            "the QLV state h21 = 8.978116741253313e252 N of film 2",
            "eq 8",
        ],
    );
    let mut data = input("fmu_state", name);
    let h = 8.978116741253313e252f64.to_le_bytes();
    let at: Vec<usize> = (0..data.len() - 8)
        .filter(|&i| data[i..i + 8] == h)
        .collect();
    assert_eq!(at.len(), 1, "the QLV state's bytes occur once");
    data[at[0]..at[0] + 8].copy_from_slice(&0.0f64.to_le_bytes());
    data[0] |= 1; // reseal
    assert_refused_bytes(
        name,
        &data,
        &[
            "delta = -8727484796023266",
            "plant state holds 0.00009424638433144006",
        ],
    );
}

/// A plant Model Exchange instance in continuous-time mode at t = 0.5 ms (in motion mode
/// `mode` when given), with its states.
fn model_exchange_at_half_a_millisecond(
    mode: Option<i32>,
) -> (
    Fmi2Component,
    Box<common::Log>,
    Box<CallbackFunctions>,
    [f64; de_actuator::sim::N_STATES],
) {
    use de_actuator::sim::N_STATES;
    let (a, log, cb) = Fmu::instantiate_with(model_description::guid(), FMI2_MODEL_EXCHANGE, false);
    let mut x = [0.0; N_STATES];
    unsafe {
        assert_eq!(fmi2SetupExperiment(a, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        if let Some(m) = mode {
            assert_eq!(fmi2SetInteger(a, &vr("motion.mode"), 1, &m), Status::Ok);
        }
        assert_eq!(fmi2EnterInitializationMode(a), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(a), Status::Ok);
        let mut info = std::mem::zeroed();
        assert_eq!(fmi2NewDiscreteStates(a, &mut info), Status::Ok);
        assert_eq!(fmi2EnterContinuousTimeMode(a), Status::Ok);
        assert_eq!(fmi2SetTime(a, 0.0005), Status::Ok);
        assert_eq!(
            fmi2GetContinuousStates(a, x.as_mut_ptr(), N_STATES),
            Status::Ok
        );
    }
    (a, log, cb, x)
}

/// controller target, `fuzz/regressions/controller/state_at_a_large_start_time_refused`: a
/// plant instance started at t0 = 1,647,098 s and stepped 1 ms refused its own serialized
/// state: "the next controller sample (next_sample) at 1647098.002 s does not follow the time
/// 1647098.001 s within one period". The instants t0 + k Ts are rounded at the magnitude of
/// t0 (2.3e-10 s there), so two of them one period apart can be further apart than the period
/// plus the due tolerance (1e-12 s). Every state a run saves, at any start time the FMU
/// accepts (up to 1e9 s), must restore and go on bit for bit.
#[test]
fn states_saved_at_large_start_times_restore() {
    let starts =
        std::iter::once(1_647_098.0).chain((0..=48).map(|k| 1e5 * 10f64.powf(k as f64 / 12.0)));
    for t0 in starts {
        let f = Fmu::new();
        assert_eq!(f.setup(t0), Status::Ok);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
        assert_eq!(
            unsafe { fmi2ExitInitializationMode(f.c) },
            Status::Ok,
            "t0 = {t0}"
        );
        let mut t = t0;
        for k in 0..4 {
            assert_eq!(
                f.step(t, 1e-3),
                Status::Ok,
                "t0 = {t0}, step {k}: {:?}",
                f.messages()
            );
            t += 1e-3;
            let bytes = common::serialize(&f, common::get_state(&f));
            let g = Fmu::new();
            let (s, p) = common::deserialize(&g, &bytes);
            assert_eq!(
                s,
                Status::Ok,
                "t0 = {t0}, after step {k}: {:?}",
                g.messages()
            );
            assert_eq!(unsafe { fmi2SetFMUstate(g.c, p) }, Status::Ok);
            let mut u = t;
            for _ in 0..3 {
                let (a, b) = (f.step(u, 1e-3), g.step(u, 1e-3));
                assert_eq!((a, b), (Status::Ok, Status::Ok), "t0 = {t0}");
                assert_eq!(
                    f.real("F_int").to_bits(),
                    g.real("F_int").to_bits(),
                    "t0 = {t0}"
                );
                u += 1e-3;
            }
            // Back to where the saved run was, for the next step.
            let (s, p) = common::deserialize(&f, &bytes);
            assert_eq!(s, Status::Ok);
            assert_eq!(unsafe { fmi2SetFMUstate(f.c, p) }, Status::Ok);
        }
    }
}
