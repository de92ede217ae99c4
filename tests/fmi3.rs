//! The FMI 3.0 face through its exported C functions: a run that agrees with the FMI 2.0
//! face, strictness (wrong calls, NULL, NaN, unknown value references, wrong array sizes, the
//! capabilities not offered), the stroke end through terminateSimulation, Model Exchange and
//! its directional derivatives, and FMU states, including the refusal of the other face's
//! states.

mod common;
#[path = "common/forge.rs"]
mod forge;

use common::{vr, Fmu};
use de_actuator::fmi2::exports as f2;
use de_actuator::fmi3::exports::*;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

type Log = Mutex<Vec<(Status, String, String)>>;

unsafe extern "C" fn record(env: *mut c_void, status: Status, cat: Fmi3String, msg: Fmi3String) {
    let log = &*(env as *const Log);
    let s = |p: *const c_char| CStr::from_ptr(p).to_string_lossy().into_owned();
    log.lock().unwrap().push((status, s(cat), s(msg)));
}

struct Fmu3 {
    c: Fmi3Instance,
    log: Box<Log>,
}

impl Fmu3 {
    fn try_new(
        me: bool,
        token: &str,
        event_mode: bool,
        early_return: bool,
    ) -> (Fmi3Instance, Box<Log>) {
        let log: Box<Log> = Box::default();
        let name = CString::new("t3").unwrap();
        let token = CString::new(token).unwrap();
        let env = &*log as *const Log as *mut c_void;
        let c = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    env,
                    Some(record),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    event_mode as u8,
                    early_return as u8,
                    null(),
                    0,
                    env,
                    Some(record),
                    None,
                )
            }
        };
        (c, log)
    }

    fn new(me: bool) -> Self {
        let (c, log) = Self::try_new(me, instantiation_token(), false, false);
        assert!(!c.is_null());
        Fmu3 { c, log }
    }

    /// Instantiated, the given reals and integers set, initialized.
    fn started(me: bool, reals: &[(&str, f64)], enums: &[(&str, i64)], controller: bool) -> Self {
        let f = Self::new(me);
        let on = controller as u8;
        assert_eq!(
            unsafe { fmi3SetBoolean(f.c, &vr("controller.enabled"), 1, &on, 1) },
            Status::Ok
        );
        for (n, v) in reals {
            assert_eq!(f.set(n, *v), Status::Ok, "{n}: {:?}", f.messages());
        }
        for (n, v) in enums {
            assert_eq!(
                unsafe { fmi3SetInt64(f.c, &vr(n), 1, v, 1) },
                Status::Ok,
                "{n}"
            );
        }
        assert_eq!(
            unsafe { fmi3EnterInitializationMode(f.c, 0, 0.0, 0.0, 0, 0.0) },
            Status::Ok
        );
        assert_eq!(
            unsafe { fmi3ExitInitializationMode(f.c) },
            Status::Ok,
            "{:?}",
            f.messages()
        );
        f
    }

    fn set(&self, name: &str, v: f64) -> Status {
        unsafe { fmi3SetFloat64(self.c, &vr(name), 1, &v, 1) }
    }

    fn get(&self, name: &str) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { fmi3GetFloat64(self.c, &vr(name), 1, &mut v, 1) };
        assert_eq!(s, Status::Ok, "{name}: {:?}", self.messages());
        v
    }

    fn step(&self, t: f64, h: f64) -> (Status, bool, bool, f64) {
        let (mut ev, mut term, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        let s = unsafe { fmi3DoStep(self.c, t, h, 1, &mut ev, &mut term, &mut early, &mut last) };
        if s == Status::Ok {
            assert_eq!(ev, 0, "eventHandlingNeeded is written, and false");
        }
        (s, term == 1, early == 1, last)
    }

    fn messages(&self) -> Vec<String> {
        self.log
            .lock()
            .unwrap()
            .iter()
            .map(|m| m.2.clone())
            .collect()
    }

    fn last_message(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }

    /// Expects fmi3Error and a last message containing every one of `words`.
    fn refused(&self, s: Status, words: &[&str]) {
        assert_eq!(s, Status::Error, "{:?}", self.messages());
        let m = self.last_message();
        for w in words {
            assert!(m.contains(w), "{m:?} lacks {w:?}");
        }
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

/// F_int of the Fig. 10 run is bit-identical through both faces (same engine, no input
/// derivatives), at a non-default controller gain and spring too.
#[test]
fn co_simulation_agrees_with_the_fmi2_face() {
    for params in [vec![], vec![("controller.G", 2.0), ("spring.k1", 40.0)]] {
        let a = Fmu::started(&params, &[]);
        let b = Fmu3::started(false, &params, &[], true);
        let mut t = 0.0;
        for _ in 0..2000 {
            assert_eq!(a.step(t, 1e-3), de_actuator::fmi2::types::Status::Ok);
            let (s, term, _, last) = b.step(t, 1e-3);
            assert_eq!(s, Status::Ok, "{:?}", b.messages());
            assert!(!term);
            t += 1e-3;
            assert!((last - t).abs() < 1e-12, "lastSuccessfulTime {last} at {t}");
            for n in ["F_int", "delta", "V1", "F_int_meas", "est.F_int"] {
                assert_eq!(a.real(n).to_bits(), b.get(n).to_bits(), "{n} at {t}");
            }
        }
        let mut time = f64::NAN;
        assert_eq!(
            unsafe { fmi3GetFloat64(b.c, &0, 1, &mut time, 1) },
            Status::Ok
        );
        assert!((time - t).abs() < 1e-12, "time = {time}");
    }
}

/// controller.L: one value reference, eight values, row-major, the FMI 2.0 scalars.
#[test]
fn the_kalman_gain_is_read_as_one_array() {
    let a = Fmu::started(&[], &[]);
    let b = Fmu3::started(false, &[], &[], true);
    let mut l = [f64::NAN; 8];
    assert_eq!(
        unsafe { fmi3GetFloat64(b.c, &320, 1, l.as_mut_ptr(), 8) },
        Status::Ok
    );
    for i in 1..=4 {
        for j in 1..=2 {
            let name = format!("controller.L[{i},{j}]");
            assert_eq!(l[2 * (i - 1) + (j - 1)], a.real(&name), "{name}");
        }
    }
    assert!(l.iter().all(|x| x.is_finite()) && l.iter().any(|&x| x != 0.0));
    // A mixed request: scalar, array, scalar.
    let vrs = [vr("F_int"), 320, vr("delta")];
    let mut out = [f64::NAN; 10];
    assert_eq!(
        unsafe { fmi3GetFloat64(b.c, vrs.as_ptr(), 3, out.as_mut_ptr(), 10) },
        Status::Ok
    );
    assert_eq!(&out[1..9], &l);
    assert_eq!(out[0], b.get("F_int"));
    assert_eq!(out[9], b.get("delta"));
    // Eight values expected, seven given.
    let s = unsafe { fmi3GetFloat64(b.c, &320, 1, l.as_mut_ptr(), 7) };
    b.refused(s, &["fmi3GetFloat64", "nValues = 7", "hold 8 values"]);
    // The elements have no value reference of their own in FMI 3.0.
    let s = unsafe { fmi3GetFloat64(b.c, &321, 1, l.as_mut_ptr(), 1) };
    b.refused(s, &["unknown value reference 321"]);
    // A calculated parameter cannot be set.
    let s = unsafe { fmi3SetFloat64(b.c, &320, 1, l.as_ptr(), 8) };
    b.refused(s, &["fmi3SetFloat64", "controller.L[1,1]"]);
}

#[test]
fn wrong_calls_are_refused_with_a_message() {
    let f = Fmu3::new(false);
    // NULL instance.
    assert_eq!(
        unsafe {
            fmi3DoStep(
                null_mut(),
                0.0,
                1e-3,
                0,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
            )
        },
        Status::Error
    );
    // Wrong state.
    let (s, ..) = f.step(0.0, 1e-3);
    f.refused(s, &["fmi3DoStep called in state Instantiated"]);
    let mut v = 0.0;
    let s = unsafe { fmi3GetFloat64(f.c, &vr("F_int"), 1, &mut v, 1) };
    f.refused(s, &["fmi3GetFloat64 called in state Instantiated"]);
    // A Model Exchange function on a Co-Simulation instance.
    let s = unsafe { fmi3SetTime(f.c, 0.0) };
    f.refused(
        s,
        &["fmi3SetTime is not a function of FMI 3.0 Co-Simulation"],
    );
    // NaN, out of range, unknown vr, wrong type, NULL arrays.
    f.refused(f.set("d", f64::NAN), &["fmi3SetFloat64", "d = NaN"]);
    f.refused(f.set("r_m", -1.0), &["r_m"]);
    let s = unsafe { fmi3SetFloat64(f.c, &999, 1, &1.0, 1) };
    f.refused(s, &["unknown value reference 999"]);
    let s = unsafe { fmi3SetFloat64(f.c, &vr("motion.mode"), 1, &1.0, 1) };
    f.refused(s, &["motion.mode", "Int64 (Enumeration)", "not Float64"]);
    let s = unsafe { fmi3SetInt32(f.c, &vr("motion.mode"), 1, &2, 1) };
    f.refused(s, &["motion.mode", "not Int32"]);
    let s = unsafe { fmi3SetInt64(f.c, &vr("motion.mode"), 1, &7, 1) };
    f.refused(s, &["motion.mode", "7"]);
    let s = unsafe { fmi3SetFloat64(f.c, null(), 1, &1.0, 1) };
    f.refused(s, &["is NULL"]);
    let s = unsafe { fmi3SetFloat64(f.c, &vr("d"), 1, &1.0, 2) };
    f.refused(s, &["nValues = 2", "hold 1 values"]);
    let s = unsafe { fmi3SetFloat64(f.c, &0, 1, &1.0, 1) };
    f.refused(s, &["time is the independent variable"]);
    // Nothing was changed by the refused calls.
    assert_eq!(
        unsafe { fmi3EnterInitializationMode(f.c, 0, 0.0, 0.0, 0, 0.0) },
        Status::Ok
    );
    assert_eq!(f.get("d"), 0.020);
    // Types the FMU has none of: fine with no value reference, refused with one.
    assert_eq!(
        unsafe { fmi3GetFloat32(f.c, null(), 0, null_mut(), 0) },
        Status::Ok
    );
    let mut x = 0f32;
    let s = unsafe { fmi3GetFloat32(f.c, &vr("d"), 1, &mut x, 1) };
    f.refused(
        s,
        &[
            "fmi3GetFloat32",
            "d, a Float64 variable",
            "no variable of this type",
        ],
    );
    // Capabilities not offered.
    f.refused(
        unsafe { fmi3EnterConfigurationMode(f.c) },
        &["not offered", "structural parameters"],
    );
    f.refused(unsafe { fmi3EnterStepMode(f.c) }, &["hasEventMode = false"]);
    let s =
        unsafe { fmi3GetAdjointDerivative(f.c, null(), 0, null(), 0, null(), 0, null_mut(), 0) };
    f.refused(s, &["providesAdjointDerivatives = false"]);
    // A stop time before the start time; a NaN start time.
    let g = Fmu3::new(false);
    let s = unsafe { fmi3EnterInitializationMode(g.c, 0, 0.0, 1.0, 1, 0.5) };
    g.refused(s, &["fmi3EnterInitializationMode", "stopTime = 0.5"]);
    let s = unsafe { fmi3EnterInitializationMode(g.c, 0, 0.0, f64::NAN, 0, 0.0) };
    g.refused(s, &["startTime = NaN"]);
    // Stepping: NaN step, output pointers NULL, step past the stop time.
    let h = Fmu3::started(false, &[], &[], true);
    let (s, ..) = h.step(0.0, f64::NAN);
    h.refused(s, &["fmi3DoStep"]);
    let s = unsafe {
        fmi3DoStep(
            h.c,
            0.0,
            1e-3,
            0,
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
        )
    };
    h.refused(
        s,
        &["eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL"],
    );
}

#[test]
fn instantiation_checks_token_and_capabilities() {
    let (c, log) = Fmu3::try_new(
        false,
        "{00000000-0000-0000-0000-000000000000}",
        false,
        false,
    );
    assert!(c.is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("instantiationToken"));
    // The FMI 2.0 GUID is not the token.
    let (c, _) = Fmu3::try_new(true, de_actuator::model_description::guid(), false, false);
    assert!(c.is_null());
    let (c, log) = Fmu3::try_new(false, instantiation_token(), true, false);
    assert!(c.is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("hasEventMode = false"));
    // No logger is allowed in FMI 3.0.
    let name = CString::new("x").unwrap();
    let token = CString::new(instantiation_token()).unwrap();
    let c = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            null_mut(),
            None,
        )
    };
    assert!(!c.is_null());
    assert_eq!(unsafe { fmi3SetTime(c, 0.0) }, Status::Error);
    unsafe { fmi3FreeInstance(c) };
    assert_eq!(
        unsafe { CStr::from_ptr(fmi3GetVersion()) }
            .to_str()
            .unwrap(),
        "3.0"
    );
}

/// Force mode out of the stroke: terminateSimulation with lastSuccessfulTime at the FMI 2.0
/// face's stop time (fmi2LastSuccessfulTime), the outputs valid there; earlyReturn only where
/// the importer allowed it; a further step is refused.
#[test]
fn leaving_the_stroke_sets_terminate_simulation() {
    let reals = [("V1_in", 2000.0), ("F_ext_in", 1.0)];
    let a = Fmu::open_loop(&reals, &[("motion.mode", 3)]);
    let mut t = 0.0;
    while a.step(t, 1e-3) == de_actuator::fmi2::types::Status::Ok {
        t += 1e-3;
    }
    let mut t2 = f64::NAN;
    unsafe { f2::fmi2GetRealStatus(a.c, 2, &mut t2) };
    for early in [false, true] {
        let b = {
            let (c, log) = Fmu3::try_new(false, instantiation_token(), false, early);
            let f = Fmu3 { c, log };
            let off = 0u8;
            unsafe { fmi3SetBoolean(f.c, &vr("controller.enabled"), 1, &off, 1) };
            for (n, v) in reals {
                f.set(n, v);
            }
            unsafe { fmi3SetInt64(f.c, &vr("motion.mode"), 1, &3, 1) };
            unsafe { fmi3EnterInitializationMode(f.c, 0, 0.0, 0.0, 0, 0.0) };
            assert_eq!(unsafe { fmi3ExitInitializationMode(f.c) }, Status::Ok);
            f
        };
        let mut t = 0.0;
        let last = loop {
            let (s, term, er, last) = b.step(t, 1e-3);
            assert_eq!(s, Status::Ok, "{:?}", b.messages());
            if term {
                assert_eq!(er, early);
                break last;
            }
            assert!(!er);
            t += 1e-3;
        };
        assert_eq!(last, t2);
        assert!(last > t && last < t + 1e-3);
        assert_eq!(b.get("delta"), a.real("delta"));
        assert_eq!(b.get("F_int"), a.real("F_int"));
        assert!(b
            .messages()
            .iter()
            .any(|m| m.contains("terminateSimulation")));
        let (s, ..) = b.step(t + 1e-3, 1e-3);
        b.refused(s, &["the run ended", "fmi3Terminate"]);
        assert_eq!(unsafe { fmi3Terminate(b.c) }, Status::Ok);
    }
}

fn fmi3_states(f: &Fmu3) -> [f64; 8] {
    let mut x = [0.0; 8];
    assert_eq!(
        unsafe { fmi3GetContinuousStates(f.c, x.as_mut_ptr(), 8) },
        Status::Ok
    );
    x
}

fn update(f: &Fmu3) -> (bool, Option<f64>) {
    let (mut a, mut term, mut b, mut c, mut def, mut next) = (0u8, 0u8, 0u8, 0u8, 0u8, 0.0);
    let s = unsafe {
        fmi3UpdateDiscreteStates(f.c, &mut a, &mut term, &mut b, &mut c, &mut def, &mut next)
    };
    assert_eq!(s, Status::Ok, "{:?}", f.messages());
    (term == 1, (def == 1).then_some(next))
}

/// Model Exchange: the derivatives, indicators and directional derivatives of the FMI 3.0
/// face equal the FMI 2.0 face's at the same time and states, and the directional
/// derivative matches central differences of fmi3GetContinuousStateDerivatives.
#[test]
fn model_exchange_agrees_with_the_fmi2_face() {
    let reals = [("V1_in", 3000.0), ("V2_in", 1000.0), ("F_ext_in", 0.3)];
    let b = Fmu3::started(true, &reals, &[("motion.mode", 3)], false);
    let (term, next) = update(&b);
    assert!(!term && next.is_some());
    assert_eq!(unsafe { fmi3EnterContinuousTimeMode(b.c) }, Status::Ok);
    let (a, _log, _cb) = Fmu::instantiate_with(de_actuator::model_description::guid(), 0, false);
    let set2 =
        |n: &str, v: f64| unsafe { de_actuator::fmi2::exports::fmi2SetReal(a, &vr(n), 1, &v) };
    unsafe {
        f2::fmi2SetupExperiment(a, 0, 0.0, 0.0, 0, 0.0);
        let off = 0;
        f2::fmi2SetBoolean(a, &vr("controller.enabled"), 1, &off);
        for (n, v) in reals {
            set2(n, v);
        }
        f2::fmi2SetInteger(a, &vr("motion.mode"), 1, &3);
        f2::fmi2EnterInitializationMode(a);
        f2::fmi2ExitInitializationMode(a);
        let mut info = de_actuator::fmi2::types::EventInfo::default();
        f2::fmi2NewDiscreteStates(a, &mut info);
        f2::fmi2EnterContinuousTimeMode(a);
    }
    let mut x = fmi3_states(&b);
    x[0] = 0.004;
    x[1] = -0.02;
    x[2] = 0.05;
    unsafe {
        assert_eq!(fmi3SetTime(b.c, 1e-4), Status::Ok);
        assert_eq!(fmi3SetContinuousStates(b.c, x.as_ptr(), 8), Status::Ok);
        f2::fmi2SetTime(a, 1e-4);
        f2::fmi2SetContinuousStates(a, x.as_ptr(), 8);
    }
    let (mut d2, mut d3) = ([0.0; 8], [0.0; 8]);
    unsafe {
        f2::fmi2GetDerivatives(a, d2.as_mut_ptr(), 8);
        assert_eq!(
            fmi3GetContinuousStateDerivatives(b.c, d3.as_mut_ptr(), 8),
            Status::Ok
        );
    }
    assert_eq!(d2, d3);
    let (mut z2, mut z3) = ([0.0; 2], [0.0; 2]);
    unsafe {
        f2::fmi2GetEventIndicators(a, z2.as_mut_ptr(), 2);
        assert_eq!(fmi3GetEventIndicators(b.c, z3.as_mut_ptr(), 2), Status::Ok);
    }
    assert_eq!(z2, z3);
    // The indicators are also variables (540, 541).
    let mut zv = [0.0; 2];
    assert_eq!(
        unsafe { fmi3GetFloat64(b.c, [540, 541].as_ptr(), 2, zv.as_mut_ptr(), 2) },
        Status::Ok
    );
    assert_eq!(zv, z3);
    // d der / d x0 and d F_int / d x0, against central differences.
    let unknowns: Vec<u32> = (520..528).chain([vr("F_int")]).collect();
    let mut dd = [0.0; 9];
    let s = unsafe {
        fmi3GetDirectionalDerivative(
            b.c,
            unknowns.as_ptr(),
            9,
            &500,
            1,
            &1.0,
            1,
            dd.as_mut_ptr(),
            9,
        )
    };
    assert_eq!(s, Status::Ok, "{:?}", b.messages());
    let h = 1e-7;
    let eval = |dx: f64| {
        let mut y = x;
        y[0] += dx;
        let mut d = [0.0; 8];
        unsafe {
            fmi3SetContinuousStates(b.c, y.as_ptr(), 8);
            fmi3GetContinuousStateDerivatives(b.c, d.as_mut_ptr(), 8);
        }
        (d, b.get("F_int"))
    };
    let (dp, fp) = eval(h);
    let (dm, fm) = eval(-h);
    for k in 0..8 {
        let fd = (dp[k] - dm[k]) / (2.0 * h);
        assert!(
            (dd[k] - fd).abs() <= 1e-5 * fd.abs().max(1.0),
            "der {k}: {} vs {fd}",
            dd[k]
        );
    }
    let fd = (fp - fm) / (2.0 * h);
    assert!(
        (dd[8] - fd).abs() <= 1e-5 * fd.abs().max(1.0),
        "F_int: {} vs {fd}",
        dd[8]
    );
    // Wrong sizes and a non-scalar known.
    let s = unsafe {
        fmi3GetDirectionalDerivative(
            b.c,
            unknowns.as_ptr(),
            9,
            &500,
            1,
            &1.0,
            1,
            dd.as_mut_ptr(),
            8,
        )
    };
    b.refused(s, &["nSensitivity = 8"]);
    let s = unsafe {
        fmi3GetDirectionalDerivative(
            b.c,
            unknowns.as_ptr(),
            1,
            &320,
            1,
            &1.0,
            1,
            dd.as_mut_ptr(),
            1,
        )
    };
    b.refused(s, &["controller.L", "neither a state"]);
    let s = unsafe { fmi3GetContinuousStateDerivatives(b.c, d3.as_mut_ptr(), 7) };
    b.refused(s, &["derivatives has 7 elements; this FMU has 8"]);
    let mut y = x;
    y[3] = f64::INFINITY;
    let s = unsafe { fmi3SetContinuousStates(b.c, y.as_ptr(), 8) };
    b.refused(s, &["fmi3SetContinuousStates", "inf is not finite"]);
    let mut n = 0usize;
    assert_eq!(
        unsafe { fmi3GetNumberOfContinuousStates(b.c, &mut n) },
        Status::Ok
    );
    assert_eq!(n, 8);
    unsafe { f2::fmi2FreeInstance(a) };
}

fn serialize(f: &Fmu3, st: Fmi3FmuState) -> Vec<u8> {
    let mut n = 0;
    assert_eq!(
        unsafe { fmi3SerializedFMUStateSize(f.c, st, &mut n) },
        Status::Ok
    );
    let mut buf = vec![0u8; n];
    assert_eq!(
        unsafe { fmi3SerializeFMUState(f.c, st, buf.as_mut_ptr(), n) },
        Status::Ok
    );
    buf
}

/// A state saved after 300 steps and restored (in memory and through bytes, into a fresh
/// instance) continues bit-identically; corrupt bytes and the other face's states are refused
/// with messages that name the cause, and change nothing.
#[test]
fn fmu_states_round_trip_and_the_other_face_is_refused() {
    let f = Fmu3::started(false, &[], &[], true);
    let mut t = 0.0;
    for _ in 0..300 {
        f.step(t, 1e-3);
        t += 1e-3;
    }
    let mut st: Fmi3FmuState = null_mut();
    assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut st) }, Status::Ok);
    let bytes = serialize(&f, st);
    assert_eq!(bytes[12], 2, "interface byte of FMI 3.0 Co-Simulation");
    // A forged content (the saved output F_int NaN, the checksum recomputed) is refused by
    // the FMI 3.0 face as by the FMI 2.0 one, with fmi3Error naming the field and the rule.
    let f_int = f.get("F_int").to_le_bytes();
    let at: Vec<usize> = (0..bytes.len() - 8)
        .filter(|&i| bytes[i..i + 8] == f_int)
        .collect();
    assert_eq!(at.len(), 1, "F_int's bytes occur once");
    let mut forged = bytes.clone();
    forged[at[0]..at[0] + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let end = forged.len() - 4;
    let crc = de_actuator::fmu_state::crc32(&forged[..end]);
    forged[end..].copy_from_slice(&crc.to_le_bytes());
    let mut st3: Fmi3FmuState = null_mut();
    let h = Fmu3::new(false);
    let s = unsafe { fmi3DeserializeFMUState(h.c, forged.as_ptr(), forged.len(), &mut st3) };
    h.refused(
        s,
        &[
            "fmi3DeserializeFMUState",
            "F_int = NaN is not a finite number",
            "Nothing was changed",
        ],
    );
    assert!(st3.is_null());
    let run = |g: &Fmu3, t0: f64| {
        let mut t = t0;
        (0..200)
            .map(|_| {
                g.step(t, 1e-3);
                t += 1e-3;
                g.get("F_int")
            })
            .collect::<Vec<_>>()
    };
    let first = run(&f, t);
    assert_eq!(unsafe { fmi3SetFMUState(f.c, st) }, Status::Ok);
    assert_eq!(run(&f, t), first);
    let g = Fmu3::new(false);
    let mut st2: Fmi3FmuState = null_mut();
    let s = unsafe { fmi3DeserializeFMUState(g.c, bytes.as_ptr(), bytes.len(), &mut st2) };
    assert_eq!(s, Status::Ok, "{:?}", g.messages());
    assert_eq!(unsafe { fmi3SetFMUState(g.c, st2) }, Status::Ok);
    assert_eq!(run(&g, t), first);
    // Corrupt bytes.
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 1;
    let mut st3: Fmi3FmuState = null_mut();
    let s = unsafe { fmi3DeserializeFMUState(g.c, bad.as_ptr(), bad.len(), &mut st3) };
    g.refused(s, &["checksum mismatch", "Nothing was changed"]);
    assert!(st3.is_null());
    // A Model Exchange instance refuses a Co-Simulation state.
    let m = Fmu3::new(true);
    let s = unsafe { fmi3DeserializeFMUState(m.c, bytes.as_ptr(), bytes.len(), &mut st3) };
    m.refused(
        s,
        &["saved by an FMI 3.0 Co-Simulation instance; this instance is FMI 3.0 Model Exchange"],
    );
    // The FMI 2.0 face refuses the FMI 3.0 bytes, and the reverse.
    let a = Fmu::started(&[], &[]);
    let mut s2: *mut c_void = null_mut();
    let r = unsafe {
        f2::fmi2DeSerializeFMUstate(a.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s2)
    };
    assert_eq!(r, de_actuator::fmi2::types::Status::Error);
    assert!(
        a.last_message().contains(
            "saved by an FMI 3.0 Co-Simulation instance; this instance is FMI 2.0 Co-Simulation"
        ),
        "{}",
        a.last_message()
    );
    unsafe { f2::fmi2GetFMUstate(a.c, &mut s2) };
    let mut n = 0;
    unsafe { f2::fmi2SerializedFMUstateSize(a.c, s2, &mut n) };
    let mut b2 = vec![0u8; n];
    unsafe { f2::fmi2SerializeFMUstate(a.c, s2, b2.as_mut_ptr() as *mut c_char, n) };
    let s = unsafe { fmi3DeserializeFMUState(g.c, b2.as_ptr(), b2.len(), &mut st3) };
    g.refused(
        s,
        &["saved by an FMI 2.0 Co-Simulation instance; this instance is FMI 3.0 Co-Simulation"],
    );
    // An FMI 2.0 handle given to the FMI 3.0 face, and the reverse.
    let s = unsafe { fmi3SetFMUState(g.c, s2) };
    g.refused(
        s,
        &["a state of the FMI 2.0 face of this FMU, not of FMI 3.0"],
    );
    let r = unsafe { f2::fmi2SetFMUstate(a.c, st) };
    assert_eq!(r, de_actuator::fmi2::types::Status::Error);
    assert!(
        a.last_message().contains("a state of the FMI 3.0 face"),
        "{}",
        a.last_message()
    );
    // Freeing: by another instance refused, by its owner fine; the instance frees the rest.
    let s = unsafe { fmi3FreeFMUState(g.c, &mut st) };
    g.refused(s, &["created by another instance"]);
    assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut st) }, Status::Ok);
    assert!(st.is_null());
}

/// A restored Co-Simulation state's QLV states are held to eq 8 through the FMI 3.0 face:
/// `Fbar_i = F_e - h_i / c_i` within `[lo - S, hi + S]`, `[lo, hi]` the elastic force's range
/// over the stroke with 0 (eq 9, sampled here on a grid of its own), `S = hi - lo`, in profile
/// and position mode; `h_i = 0` where `c_i = 0`; force mode and Model Exchange accept any
/// finite value.
#[test]
fn restored_qlv_states_are_held_to_eq_8() {
    use de_actuator::model::{Params, Plant};
    use forge::{decode, elastic_range, encode, other_film_and_qlv};
    let (p1, other) = other_film_and_qlv();
    let pd = Params::default();
    let mut p0 = pd.clone();
    p0.qlv.c1 = 0.0;
    // One step, its outputs finite; in position mode the imposed position jumps between -19
    // and +19 mm every 30 ms.
    use de_actuator::sim::MotionMode;
    const PROFILE: i64 = MotionMode::Profile as i64;
    const POSITION: i64 = MotionMode::Position as i64;
    const FORCE: i64 = MotionMode::Force as i64;
    let step = |f: &Fmu3, k: usize, mode: i64| {
        if mode == POSITION {
            let x = if k % 60 < 30 { -0.019 } else { 0.019 };
            assert_eq!(f.set("delta_in", x), Status::Ok);
        }
        let (s, term, ..) = f.step(k as f64 * 1e-3, 1e-3);
        assert!(s == Status::Ok && !term, "{mode} {k}: {:?}", f.messages());
        for y in ["F_int", "delta", "F_ve1", "F_ve2"] {
            assert!(f.get(y).is_finite(), "mode {mode} at {k} ms: {y}");
        }
    };
    let restore = |into: &Fmu3, b: &[u8]| {
        let mut st: Fmi3FmuState = null_mut();
        let s = unsafe { fmi3DeserializeFMUState(into.c, b.as_ptr(), b.len(), &mut st) };
        (s, st)
    };
    let now = |f: &Fmu3| {
        let mut st: Fmi3FmuState = null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut st) }, Status::Ok);
        let b = serialize(f, st);
        assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut st) }, Status::Ok);
        b
    };
    // Restored and set, the forged h12 (say) reads back as `state.h12`; 21 steps on (through a
    // jump at 120 ms in position mode) the state restores again.
    let accepted = |b: &[u8], mode: i64, name: &str, h: f64| {
        let g = Fmu3::new(false);
        let (s, st) = restore(&g, b);
        let what = format!("{name} = {h}");
        assert_eq!(s, Status::Ok, "mode {mode}, {what}: {:?}", g.messages());
        assert_eq!(unsafe { fmi3SetFMUState(g.c, st) }, Status::Ok);
        let read = g.get(&format!("state.{name}"));
        assert_eq!(
            read.to_bits(),
            h.to_bits(),
            "mode {mode}, {what}: read {read}"
        );
        for k in 100..121 {
            step(&g, k, mode);
        }
        let again = now(&g);
        assert_eq!(
            restore(&Fmu3::new(false), &again).0,
            Status::Ok,
            "mode {mode}, {what}"
        );
    };
    // (motion.mode, controller on, reals, the parameters they make).
    type Run<'a> = (i64, bool, &'a [(&'a str, f64)], &'a Params);
    let profile_c1_0 = [("qlv.c1", 0.0)];
    let runs: [Run; 3] = [
        (PROFILE, true, &profile_c1_0, &p0),
        (POSITION, false, &other, &p1),
        (FORCE, false, &[("V1_in", 2000.0), ("V2_in", 2000.0)], &pd),
    ];
    for (mode, controller, reals, params) in runs {
        let f = Fmu3::started(false, reals, &[("motion.mode", mode)], controller);
        for k in 0..100 {
            step(&f, k, mode);
        }
        let good = now(&f);
        let (head, saved) = decode(&good);
        assert!(
            encode(&head, &saved) == good,
            "the mirror re-encodes the FMI 3.0 state"
        );
        let st = saved.sim.as_ref().unwrap().plant;
        let plant = Plant::new(params.clone());
        let (lo, hi) = elastic_range(&plant);
        let c = plant.params.qlv.c();
        let fe = plant.elastic_forces(st.delta);
        let forged = |j: usize, i: usize, h: f64| {
            let mut s = saved.clone();
            s.sim.as_mut().unwrap().plant.h[j][i] = h;
            encode(&head, &s)
        };
        for (j, i) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let name = format!("h{}{}", j + 1, i + 1);
            let span = hi[j] - lo[j];
            if c[i] == 0.0 {
                // No memory: h_i stays 0, and any other value is refused.
                assert!(st.h[j][i].abs() <= 1e-12, "{name} = {}", st.h[j][i]);
                let (s, p) = restore(&f, &forged(j, i, 1e-9));
                f.refused(s, &[&format!("the QLV state {name} = 1e-9 N"), "eq 8"]);
                assert!(p.is_null());
                continue;
            }
            let fbar = fe[j] - st.h[j][i] / c[i];
            if mode != FORCE {
                assert!(
                    fbar >= lo[j] - 1e-9 * span && fbar <= hi[j] + 1e-9 * span,
                    "mode {mode}: {name} implies Fbar = {fbar} outside [{}, {}]",
                    lo[j],
                    hi[j]
                );
            }
            // h = c (F_e - x) for Fbar = x.
            let h_at = |x: f64| c[i] * (fe[j] - x);
            let (a, b) = (h_at(hi[j] + span), h_at(lo[j] - span));
            let (low, high) = (a.min(b), a.max(b));
            let beyond = [hi[j] + 1.001 * span, lo[j] - 1.001 * span].map(h_at);
            for h in beyond.into_iter().chain([9e252, -9e252]) {
                let (s, p) = restore(&f, &forged(j, i, h));
                if mode == FORCE {
                    // Force mode: RK4 keeps no such relation; only finiteness is asked.
                    assert_eq!(
                        s,
                        Status::Ok,
                        "force mode, {name} = {h}: {:?}",
                        f.messages()
                    );
                    assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut { p }) }, Status::Ok);
                    continue;
                }
                let what = format!("the QLV state {name} = {h:e} N of film {}", j + 1);
                f.refused(s, &["fmi3DeserializeFMUState", &what, "eq 8"]);
                assert!(p.is_null());
                assert!(
                    now(&f) == good,
                    "mode {mode}, {name} = {h}: the instance changed"
                );
                // The interval the message reports is the one computed here.
                let m = f.last_message();
                let inner = m
                    .split("outside [")
                    .nth(1)
                    .and_then(|r| r.split("] N").next());
                let ends: Vec<f64> = inner
                    .unwrap_or_default()
                    .split(", ")
                    .filter_map(|x| x.parse().ok())
                    .collect();
                let tol = 1e-3 * c[i].abs() * span;
                assert!(
                    ends.len() == 2 && (ends[0] - low).abs() < tol && (ends[1] - high).abs() < tol,
                    "mode {mode}: {m:?}, not [{low:e}, {high:e}]"
                );
            }
            if mode != FORCE {
                for x in [hi[j] + 0.99 * span, lo[j] - 0.99 * span] {
                    accepted(&forged(j, i, h_at(x)), mode, &name, h_at(x));
                }
            }
        }
    }
    // Model Exchange: the states are the importer's; a QLV state far beyond eq 8's reach is
    // set, saved and restored.
    let m = Fmu3::started(true, &[], &[], false);
    let _ = update(&m);
    assert_eq!(unsafe { fmi3EnterContinuousTimeMode(m.c) }, Status::Ok);
    let mut x = fmi3_states(&m);
    x[3] = 9e252;
    assert_eq!(
        unsafe { fmi3SetContinuousStates(m.c, x.as_ptr(), 8) },
        Status::Ok
    );
    let saved = now(&m);
    let n = Fmu3::new(true);
    let (s, st) = restore(&n, &saved);
    assert_eq!(s, Status::Ok, "{:?}", n.messages());
    assert_eq!(unsafe { fmi3SetFMUState(n.c, st) }, Status::Ok);
    assert_eq!(fmi3_states(&n)[3], 9e252);
}

/// A state belongs to the instance that created it: fmi3GetFMUState or
/// fmi3DeserializeFMUState of another instance into it is refused with fmi3Error and a
/// message naming the rule; the handle and its content are unchanged, and its owner still
/// overwrites it.
#[test]
fn another_instances_state_is_not_overwritten() {
    let f = Fmu3::started(false, &[], &[], true);
    let mut t = 0.0;
    for _ in 0..100 {
        f.step(t, 1e-3);
        t += 1e-3;
    }
    let mut st: Fmi3FmuState = null_mut();
    assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut st) }, Status::Ok);
    let saved = serialize(&f, st);
    let g = Fmu3::started(false, &[], &[], true);
    let mut p = st;
    let s = unsafe { fmi3GetFMUState(g.c, &mut p) };
    g.refused(
        s,
        &[
            "fmi3GetFMUState: FMUState",
            "was created by another instance, and only the instance that created an FMU state may overwrite it",
        ],
    );
    assert_eq!(p, st);
    let fresh = {
        let mut gs: Fmi3FmuState = null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(g.c, &mut gs) }, Status::Ok);
        let b = serialize(&g, gs);
        assert_eq!(unsafe { fmi3FreeFMUState(g.c, &mut gs) }, Status::Ok);
        b
    };
    let s = unsafe { fmi3DeserializeFMUState(g.c, fresh.as_ptr(), fresh.len(), &mut p) };
    g.refused(
        s,
        &[
            "fmi3DeserializeFMUState",
            "only the instance that created an FMU state may overwrite it",
        ],
    );
    assert_eq!(p, st);
    assert_eq!(serialize(&f, st), saved);
    let mut own = st;
    assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut own) }, Status::Ok);
    assert_eq!(own, st);
    assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut st) }, Status::Ok);
}

/// Eight threads run the same FMI 3.0 CS experiment with states saved and restored: the
/// same numbers in each.
#[test]
fn threads_are_independent() {
    let results: Vec<Vec<u64>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..8)
            .map(|_| {
                s.spawn(|| {
                    let f = Fmu3::started(false, &[], &[], true);
                    let mut t = 0.0;
                    let mut st: Fmi3FmuState = null_mut();
                    let mut out = vec![];
                    for k in 0..400 {
                        if k == 100 {
                            unsafe { fmi3GetFMUState(f.c, &mut st) };
                        }
                        f.step(t, 1e-3);
                        t += 1e-3;
                        out.push(f.get("F_int").to_bits());
                    }
                    unsafe { fmi3FreeFMUState(f.c, &mut st) };
                    out
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(results.iter().all(|r| r == &results[0]));
}

/// The FMI 3.0 Model Exchange face tells a passed time event as the FMI 2.0 face does:
/// fmi3SetTime past the next sample returns fmi3OK without a word; the first
/// fmi3CompletedIntegratorStep past it asks for event mode and returns fmi3Warning naming the
/// event time, once; later ones ask with fmi3OK and no log, until the time is set back.
#[test]
fn a_passed_time_event_is_told_when_it_happens() {
    let b = Fmu3::started(true, &[], &[], true);
    let (term, next) = update(&b);
    assert!(!term);
    let te = next.expect("a next time event");
    assert!((te - 1e-3).abs() < 1e-15, "next event {te}");
    assert_eq!(unsafe { fmi3EnterContinuousTimeMode(b.c) }, Status::Ok);
    let completed = |want: Status| {
        let (mut e, mut t) = (7u8, 7u8);
        assert_eq!(
            unsafe { fmi3CompletedIntegratorStep(b.c, 1, &mut e, &mut t) },
            want
        );
        assert_eq!(t, 0);
        e
    };
    let x = fmi3_states(&b);
    assert_eq!(unsafe { fmi3SetTime(b.c, te) }, Status::Ok);
    assert_eq!(completed(Status::Ok), 0);
    let n = b.messages().len();
    assert_eq!(unsafe { fmi3SetTime(b.c, 1.5e-3) }, Status::Ok);
    let mut d = [0.0; 8];
    unsafe {
        assert_eq!(fmi3SetContinuousStates(b.c, x.as_ptr(), 8), Status::Ok);
        assert_eq!(
            fmi3GetContinuousStateDerivatives(b.c, d.as_mut_ptr(), 8),
            Status::Ok
        );
    }
    assert_eq!(b.messages().len(), n, "SetTime past the event says nothing");
    assert_eq!(completed(Status::Warning), 1);
    let log = b.log.lock().unwrap()[n..].to_vec();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].0, Status::Warning);
    assert!(
        log[0].2.contains("fmi3CompletedIntegratorStep")
            && log[0].2.contains("time event at 0.001 s")
            && log[0].2.contains("time = 0.0015 s"),
        "{log:?}"
    );
    let n = b.messages().len();
    assert_eq!(unsafe { fmi3SetTime(b.c, 1.6e-3) }, Status::Ok);
    assert_eq!(completed(Status::Ok), 1);
    assert_eq!(b.messages().len(), n);
    assert_eq!(unsafe { fmi3SetTime(b.c, te) }, Status::Ok);
    assert_eq!(completed(Status::Ok), 0);
}

/// fmi3GetOutputDerivatives checks every value reference, order and rate before it writes:
/// with m = 1e307 kg, A = 10 mm and f = 5 Hz the profile's dF_int/dt = m A (2 pi f)^3 is
/// infinite although every value is finite (value_paths.rs has the FMI 2.0 case). The call
/// is a Discard naming F_int, the caller's array is untouched, and the run goes on; so is an
/// order 2 or an array variable (`controller.L`) after a valid reference, refused with
/// fmi3Error. delta's rate alone is given, and an empty call touches nothing.
#[test]
fn an_output_derivative_that_overflows_is_refused_and_nothing_is_written() {
    let reals = [
        ("m", 1e307),
        ("motion.amplitude", 0.01),
        ("motion.frequency", 5.0),
    ];
    let f = Fmu3::started(false, &reals, &[], false);
    assert_eq!(f.step(0.0, 1e-3).0, Status::Ok, "{:?}", f.messages());
    let call = |refs: &[u32], orders: &[i32], d: &mut [f64]| unsafe {
        fmi3GetOutputDerivatives(
            f.c,
            refs.as_ptr(),
            refs.len(),
            orders.as_ptr(),
            d.as_mut_ptr(),
            d.len(),
        )
    };
    let mut d = [7.0, 7.0];
    let s = call(&[vr("delta"), vr("F_int")], &[1, 1], &mut d);
    assert_eq!(s, Status::Discard, "{:?}", f.messages());
    let m = f.last_message();
    assert!(
        m.contains("the derivative of F_int at t = 0.001 s") && m.contains("not finite"),
        "{m}"
    );
    assert_eq!(d, [7.0, 7.0], "written");
    for (refs, orders, words) in [
        ([vr("delta"), vr("F_act")], [1, 2], "order 2"),
        ([vr("delta"), 320], [1, 1], "controller.L"),
    ] {
        let s = call(&refs, &orders, &mut d);
        f.refused(s, &[words]);
        assert_eq!(d, [7.0, 7.0], "{words}: written");
    }
    let s = call(&[vr("delta")], &[1], &mut d[..1]);
    assert_eq!(s, Status::Ok, "{:?}", f.messages());
    assert!(d[0].is_finite() && d[0] != 7.0 && d[1] == 7.0, "{d:?}");
    let mut e = [7.0];
    assert_eq!(call(&[], &[], &mut e[..0]), Status::Ok);
    assert_eq!(f.step(1e-3, 1e-3).0, Status::Ok, "{:?}", f.messages());
}
