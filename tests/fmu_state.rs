//! FMU states through the exported functions: get/set/free, serialization and its envelope,
//! rejection of corrupt bytes, handle misuse, and Reset.

mod common;

use common::{deserialize, free_state, get_state, serialize, vr, Fmu};
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::fmu_state::{crc32, FORMAT_VERSION, MAGIC};
use de_actuator::variables::{Causality, Kind, N_VARS, VARIABLES};
use std::ptr;

/// Every Real output and the two Boolean outputs, bit for bit.
fn outputs(f: &Fmu) -> Vec<u64> {
    let mut out = vec![];
    for v in VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        match v.kind {
            Kind::Real { .. } => out.push(f.real(v.name).to_bits()),
            Kind::Boolean { .. } => {
                let mut b = 0;
                assert_eq!(unsafe { fmi2GetBoolean(f.c, &v.vr, 1, &mut b) }, Status::Ok);
                out.push(b as u64);
            }
            _ => {}
        }
    }
    out
}

/// Steps from t0 to t1 in steps of h, with the inputs `inputs(t)` set before each step (and
/// their derivatives, in position mode), recording every output after each step.
fn run(f: &Fmu, t0: f64, t1: f64, h: f64, inputs: &dyn Fn(&Fmu, f64)) -> Vec<Vec<u64>> {
    let n = ((t1 - t0) / h).round() as usize;
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        inputs(f, t);
        assert_eq!(f.step(t, h), Status::Ok, "{:?}", f.messages());
        rows.push(outputs(f));
    }
    rows
}

struct Case {
    name: &'static str,
    make: fn() -> Fmu,
    inputs: fn(&Fmu, f64),
}

fn no_inputs(_: &Fmu, _: f64) {}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "profile, controller and noise on (the default)",
            make: || Fmu::started(&[], &[]),
            inputs: no_inputs,
        },
        Case {
            name: "profile, open loop",
            make: || Fmu::open_loop(&[], &[]),
            inputs: |f, t| {
                f.set_real("V1_in", 3000.0 + 2000.0 * (3.0 * t).sin());
                f.set_real("V2_in", 2500.0);
            },
        },
        Case {
            name: "position with input derivatives, controller on",
            make: || Fmu::started(&[], &[("motion.mode", 2)]),
            inputs: |f, t| {
                let w = 2.0 * std::f64::consts::PI * 0.7;
                let (x, v) = (0.008 * (w * t).sin(), 0.008 * w * (w * t).cos());
                f.set_real("delta_in", x);
                f.set_real("delta_dot_in", v);
                f.set_real("V1_in", 4000.0);
                let (vr_x, vr_v) = (vr("delta_in"), vr("delta_dot_in"));
                unsafe {
                    fmi2SetRealInputDerivatives(f.c, &vr_x, 1, &1, &v);
                    fmi2SetRealInputDerivatives(f.c, &vr_v, 1, &1, &(-w * w * x));
                }
            },
        },
        Case {
            name: "force mode, controller on, against a spring-damper hand",
            make: || Fmu::started(&[], &[("motion.mode", 3)]),
            inputs: |f, t| {
                let (x, v) = (f.real("delta"), f.real("delta_dot"));
                f.set_real("F_ext_in", -300.0 * x - 2.0 * v + 0.5 * (1.3 * t).sin());
            },
        },
    ]
}

/// Run 3 s, save, continue to 6 s (A); restore, continue to 6 s again (B): bit-identical. The
/// same through serialized bytes set into a second instance (C).
#[test]
fn restored_runs_are_bit_identical_in_every_mode() {
    let h = 1e-3;
    for case in cases() {
        let f = (case.make)();
        let first = run(&f, 0.0, 3.0, h, &case.inputs);
        assert!(!first.is_empty());
        let s = get_state(&f);
        let bytes = serialize(&f, s);
        let a = run(&f, 3.0, 6.0, h, &case.inputs);
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
        let b = run(&f, 3.0, 6.0, h, &case.inputs);
        assert!(a == b, "{}: in-process restore differs", case.name);

        // Another instance, which had run something else, from the bytes.
        let g = Fmu::open_loop(&[("motion.amplitude", 0.002)], &[]);
        run(&g, 0.0, 0.5, h, &no_inputs);
        let (st, s2) = deserialize(&g, &bytes);
        assert_eq!(st, Status::Ok, "{}: {:?}", case.name, g.messages());
        assert_eq!(unsafe { fmi2SetFMUstate(g.c, s2) }, Status::Ok);
        let c = run(&g, 3.0, 6.0, h, &case.inputs);
        assert!(a == c, "{}: restore from bytes differs", case.name);
        free_state(&g, s2);
        free_state(&f, s);
    }
}

/// A state of one instance may be set into another instance directly.
#[test]
fn a_state_moves_between_instances() {
    let f = Fmu::started(&[], &[]);
    run(&f, 0.0, 1.0, 1e-3, &no_inputs);
    let s = get_state(&f);
    let a = run(&f, 1.0, 1.5, 1e-3, &no_inputs);
    let g = Fmu::started(&[("reference.amplitude", 0.5)], &[]);
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s) }, Status::Ok);
    assert_eq!(g.real("reference.amplitude"), 1.5);
    assert!(run(&g, 1.0, 1.5, 1e-3, &no_inputs) == a);
    // Freeing it from the instance that did not create it is refused; its owner frees it.
    let mut s2 = s;
    assert_eq!(unsafe { fmi2FreeFMUstate(g.c, &mut s2) }, Status::Error);
    assert!(g.last_message().contains("created by another instance"));
    free_state(&f, s);
}

/// A state saved before a failed step rolls the instance back out of stepFailed.
#[test]
fn a_state_rolls_back_a_discarded_step() {
    let f = Fmu::started(&[("motion.amplitude", 0.025)], &[]);
    let s = get_state(&f);
    let mut t = 0.0;
    while f.step(t, 0.01) == Status::Ok {
        t += 0.01;
    }
    assert_eq!(f.step(t, 0.01), Status::Error);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
    assert_eq!(f.step(0.0, 0.01), Status::Ok, "{:?}", f.messages());
    let mut term = 1;
    unsafe { fmi2GetBooleanStatus(f.c, FMI2_TERMINATED, &mut term) };
    assert_eq!(term, FMI2_FALSE);
    free_state(&f, s);
}

/// States taken before initialization restore the call state and the start values set so far.
#[test]
fn states_before_initialization() {
    let f = Fmu::new();
    f.setup(0.0);
    let s0 = get_state(&f);
    assert_eq!(f.set_real("motion.amplitude", 0.004), Status::Ok);
    unsafe { fmi2EnterInitializationMode(f.c) };
    let s1 = get_state(&f);
    let bytes = serialize(&f, s1);
    unsafe { fmi2ExitInitializationMode(f.c) };
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s0) }, Status::Ok);
    assert_eq!(f.real_checked("motion.amplitude"), Err(Status::Error));
    assert_eq!(f.set_real("motion.amplitude", 0.003), Status::Ok);
    let (st, s2) = deserialize(&f, &bytes);
    assert_eq!(st, Status::Ok, "{:?}", f.messages());
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s2) }, Status::Ok);
    assert_eq!(f.real("motion.amplitude"), 0.004);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    assert_eq!(f.step(0.0, 0.1), Status::Ok);
    for s in [s0, s1, s2] {
        free_state(&f, s);
    }
}

/// A state belongs to the instance that created it: fmi2GetFMUstate or
/// fmi2DeSerializeFMUstate of another instance into it is refused with fmi2Error and a message
/// naming the rule, and the state, its handle and both instances are unchanged. Reading it
/// (set, serialize) from another instance stays allowed.
#[test]
fn another_instances_state_is_not_overwritten() {
    let f = Fmu::started(&[], &[]);
    run(&f, 0.0, 0.3, 1e-3, &no_inputs);
    let s = get_state(&f);
    let saved = serialize(&f, s);
    let g = Fmu::started(&[("motion.amplitude", 0.004)], &[]);
    run(&g, 0.0, 0.1, 1e-3, &no_inputs);
    let g_before = {
        let gs = get_state(&g);
        let b = serialize(&g, gs);
        free_state(&g, gs);
        b
    };
    let mut p = s;
    assert_eq!(unsafe { fmi2GetFMUstate(g.c, &mut p) }, Status::Error);
    assert_eq!(p, s, "the handle is not replaced");
    let m = g.last_message();
    assert!(m.starts_with("fmi2GetFMUstate: FMUstate"), "{m}");
    assert!(
        m.contains("was created by another instance, and only the instance that created an FMU state may overwrite it"),
        "{m}"
    );
    let (st, q) = {
        let mut q = s;
        let st = unsafe {
            fmi2DeSerializeFMUstate(
                g.c,
                g_before.as_ptr() as *const Fmi2Byte,
                g_before.len(),
                &mut q,
            )
        };
        (st, q)
    };
    assert_eq!(st, Status::Error);
    assert_eq!(q, s);
    assert!(g
        .last_message()
        .contains("only the instance that created an FMU state may overwrite it"));
    // The state is still f's, with f's content; g is as it was.
    assert_eq!(serialize(&f, s), saved);
    assert_eq!(serialize(&g, s), saved, "another instance may read it");
    let gs = get_state(&g);
    assert_eq!(serialize(&g, gs), g_before);
    free_state(&g, gs);
    // Its owner still overwrites it in place.
    let mut own = s;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut own) }, Status::Ok);
    assert_eq!(own, s);
    free_state(&f, s);
}

/// fmi2GetFMUstate with a non-NULL state overwrites it in place.
#[test]
fn getting_into_an_existing_state_overwrites_it() {
    let f = Fmu::started(&[], &[]);
    let mut s = get_state(&f);
    run(&f, 0.0, 0.5, 1e-3, &no_inputs);
    let before = s;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, Status::Ok);
    assert_eq!(s, before);
    let a = run(&f, 0.5, 0.7, 1e-3, &no_inputs);
    unsafe { fmi2SetFMUstate(f.c, s) };
    assert!(run(&f, 0.5, 0.7, 1e-3, &no_inputs) == a);
    free_state(&f, s);
}

fn envelope_with(guid: &[u8], version: u32, payload: &[u8]) -> Vec<u8> {
    envelope_for(0, guid, version, payload)
}

/// An envelope with the interface byte `iface` (0 Co-Simulation, 1 Model Exchange).
fn envelope_for(iface: u8, guid: &[u8], version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&version.to_le_bytes());
    out.push(iface);
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Splits a valid envelope into (guid, payload).
fn parts(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let glen = u16::from_le_bytes([bytes[13], bytes[14]]) as usize;
    let guid = bytes[15..15 + glen].to_vec();
    let p0 = 15 + glen + 8;
    (guid, bytes[p0..bytes.len() - 4].to_vec())
}

/// Every kind of bad bytes is refused with a message, and the instance goes on exactly as if
/// nothing had been called.
#[test]
fn corrupt_states_are_rejected_and_change_nothing() {
    let f = Fmu::started(&[], &[]);
    run(&f, 0.0, 0.5, 1e-3, &no_inputs);
    let s = get_state(&f);
    let good = serialize(&f, s);
    let reference = {
        let g = Fmu::started(&[], &[]);
        run(&g, 0.0, 0.5, 1e-3, &no_inputs);
        run(&g, 0.5, 0.8, 1e-3, &no_inputs)
    };
    let (guid, payload) = parts(&good);
    assert_eq!(envelope_with(&guid, FORMAT_VERSION, &payload), good);
    let mut other_guid = guid.clone();
    other_guid[1] ^= 0x01;
    let mut garbage = vec![0u8; 4096];
    let mut x = 0x1234_5678_9abc_def0u64;
    for b in &mut garbage {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        *b = x as u8;
    }
    let mut bad_payload = payload.clone();
    // An unknown call state, under a valid checksum.
    bad_payload[0] = 200;
    // The first real comes after the 1-byte call state and the vector length, a postcard
    // varint (7 bits a byte); it is the value of the first variable, as its 8 exact bytes.
    let mut first = 1;
    let mut n = N_VARS;
    while n >= 0x80 {
        n >>= 7;
        first += 1;
    }
    first += 1;
    assert!(matches!(VARIABLES[0].kind, Kind::Real { .. }));
    assert_eq!(
        payload[first..first + 8],
        f.real(VARIABLES[0].name).to_le_bytes(),
        "the payload layout changed"
    );
    let mut nan_payload = payload.clone();
    nan_payload[first..first + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let trailing_payload = [&payload[..], &[0]].concat();
    let mut bad_bool = payload.clone();
    // The payload ends with the `terminated` flag: a byte that is neither 0 nor 1.
    *bad_bool.last_mut().unwrap() = 2;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", vec![], "truncated"),
        ("garbage", garbage, "magic number"),
        (
            "other GUID",
            envelope_with(&other_guid, FORMAT_VERSION, &payload),
            "GUID",
        ),
        (
            "newer version",
            envelope_with(&guid, FORMAT_VERSION + 1, &payload),
            "newer",
        ),
        (
            "version 0",
            envelope_with(&guid, 0, &payload),
            "unknown format version 0 (this FMU reads 2)",
        ),
        (
            "version 1 (bincode payload, before stop times and interfaces)",
            envelope_with(&guid, 1, &payload),
            "format version 1 is older than this FMU's (2)",
        ),
        (
            "a Model Exchange state",
            envelope_for(1, &guid, FORMAT_VERSION, &payload),
            "saved by an FMI 2.0 Model Exchange instance",
        ),
        (
            "an unknown interface",
            envelope_for(7, &guid, FORMAT_VERSION, &payload),
            "unknown interface",
        ),
        ("truncated", good[..good.len() - 1].to_vec(), "truncated"),
        ("half", good[..good.len() / 2].to_vec(), "truncated"),
        ("trailing byte", [&good[..], &[0]].concat(), "bytes where"),
        (
            "payload of wrong shape",
            envelope_with(&guid, FORMAT_VERSION, &payload[..payload.len() - 3]),
            "does not decode",
        ),
        (
            "a byte after the payload's last field",
            envelope_with(&guid, FORMAT_VERSION, &trailing_payload),
            "1 byte(s) after its last field",
        ),
        (
            "a boolean that is neither 0 nor 1",
            envelope_with(&guid, FORMAT_VERSION, &bad_bool),
            "does not decode",
        ),
        (
            "unknown call state",
            envelope_with(&guid, FORMAT_VERSION, &bad_payload),
            "unknown call state",
        ),
        (
            "NaN value",
            envelope_with(&guid, FORMAT_VERSION, &nan_payload),
            "not a finite number",
        ),
    ];
    for (name, bytes, why) in &cases {
        let (st, out) = deserialize(&f, bytes);
        assert_eq!(st, Status::Error, "{name}");
        assert!(out.is_null(), "{name}");
        let msg = f.last_message();
        assert!(msg.contains(why), "{name}: {msg}");
        assert!(msg.contains("fmi2DeSerializeFMUstate"), "{name}: {msg}");
    }
    // Every single-bit flip of the good bytes is caught.
    for i in 0..good.len() * 8 {
        let mut b = good.clone();
        b[i / 8] ^= 1 << (i % 8);
        assert_eq!(deserialize(&f, &b).0, Status::Error, "bit {i}");
    }
    // The instance was untouched by all of it.
    assert!(run(&f, 0.5, 0.8, 1e-3, &no_inputs) == reference);
    free_state(&f, s);
}

/// A real state of format version 1 (bincode payload), written by the FMU before the payload
/// became postcard (default run at t = 1 s): refused with both versions named, and the instance
/// is untouched.
#[test]
fn a_version_1_state_is_refused_by_name() {
    let old = include_bytes!("data/fmu_state_v1.bin");
    assert_eq!(&old[..8], MAGIC);
    assert_eq!(u32::from_le_bytes(old[8..12].try_into().unwrap()), 1);
    let f = Fmu::started(&[], &[]);
    run(&f, 0.0, 0.2, 1e-3, &no_inputs);
    let reference = {
        let g = Fmu::started(&[], &[]);
        run(&g, 0.0, 0.2, 1e-3, &no_inputs);
        run(&g, 0.2, 0.4, 1e-3, &no_inputs)
    };
    let (st, out) = deserialize(&f, old);
    assert_eq!(st, Status::Error);
    assert!(out.is_null());
    let msg = f.last_message();
    assert!(
        msg.contains("format version 1 is older than this FMU's (2)"),
        "{msg}"
    );
    assert!(run(&f, 0.2, 0.4, 1e-3, &no_inputs) == reference);
}

/// Misused handles: NULL, freed twice, never a state, a state from a freed instance.
#[test]
fn misused_handles_are_refused() {
    let f = Fmu::started(&[], &[]);
    let s = get_state(&f);
    let mut bogus = Box::new(0u64);
    let fake = &mut *bogus as *mut u64 as Fmi2FmuState;
    unsafe {
        assert_eq!(fmi2GetFMUstate(f.c, ptr::null_mut()), Status::Error);
        assert_eq!(fmi2SetFMUstate(f.c, ptr::null_mut()), Status::Error);
        assert_eq!(fmi2SetFMUstate(f.c, fake), Status::Error);
        assert!(f.last_message().contains("not a live FMU state"));
        let mut p = fake;
        assert_eq!(fmi2GetFMUstate(f.c, &mut p), Status::Error);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut p), Status::Error);
        let mut null: Fmi2FmuState = ptr::null_mut();
        assert_eq!(fmi2FreeFMUstate(f.c, &mut null), Status::Ok);
        assert_eq!(fmi2FreeFMUstate(f.c, ptr::null_mut()), Status::Error);
        let mut n = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(f.c, fake, &mut n), Status::Error);
        assert_eq!(
            fmi2SerializedFMUstateSize(f.c, s, ptr::null_mut()),
            Status::Error
        );
        let mut small = [0 as Fmi2Byte; 8];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, small.as_mut_ptr(), 8),
            Status::Error
        );
        assert!(f.last_message().contains("needs"));
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, ptr::null_mut(), 100_000),
            Status::Error
        );
        let mut out: Fmi2FmuState = ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, ptr::null(), 10, &mut out),
            Status::Error
        );
        let copy = s;
        free_state(&f, s);
        let mut again = copy;
        assert_eq!(fmi2FreeFMUstate(f.c, &mut again), Status::Error);
        assert_eq!(fmi2SetFMUstate(f.c, copy), Status::Error);
    }
    // States still owned by an instance are freed with it, and then refused.
    let g = Fmu::started(&[], &[]);
    let orphan = get_state(&g);
    drop(g);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, orphan) }, Status::Error);
    // The instance still works.
    assert_eq!(f.step(0.0, 0.01), Status::Ok);
}

/// Run, reset: the instance is a fresh one, in every mode (tests/c_api.rs runs it again after
/// the reset); Reset is accepted after an error and after a discarded step.
#[test]
fn reset_equals_a_fresh_instance_in_every_mode() {
    for case in cases() {
        let f = (case.make)();
        run(&f, 0.0, 0.3, 1e-3, &case.inputs);
        // A bad call first: fmi2Error, then Reset.
        assert_eq!(f.step(42.0, 1e-3), Status::Error);
        assert_eq!(unsafe { fmi2Reset(f.c) }, Status::Ok);
        // The reset instance holds exactly what a brand-new one holds: every value, the call
        // state, no run (the serialized state covers everything that determines the future).
        let fresh_bytes = {
            let h = Fmu::new();
            let st = get_state(&h);
            let b = serialize(&h, st);
            free_state(&h, st);
            b
        };
        let st = get_state(&f);
        assert_eq!(serialize(&f, st), fresh_bytes, "{}", case.name);
        free_state(&f, st);
    }
    let f = Fmu::started(&[("motion.amplitude", 0.025)], &[]);
    let mut t = 0.0;
    while f.step(t, 0.01) == Status::Ok {
        t += 0.01;
    }
    assert_eq!(unsafe { fmi2Reset(f.c) }, Status::Ok);
    assert_eq!(f.setup(0.0), Status::Ok);
}

/// Eight threads step their own instances at once, each saving, serializing and restoring
/// states midway (the handle registry is shared): bit-identical to sequential runs.
#[test]
fn eight_threads_with_states_match_sequential_runs() {
    let work = |k: usize| -> Vec<Vec<u64>> {
        let all = cases();
        let case = &all[k % all.len()];
        let f = (case.make)();
        let mut rows = run(&f, 0.0, 0.4, 1e-3, &case.inputs);
        let s = get_state(&f);
        let bytes = serialize(&f, s);
        rows.extend(run(&f, 0.4, 0.8, 1e-3, &case.inputs));
        let (st, s2) = deserialize(&f, &bytes);
        assert_eq!(st, Status::Ok);
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, s2) }, Status::Ok);
        rows.extend(run(&f, 0.4, 0.8, 1e-3, &case.inputs));
        free_state(&f, s);
        free_state(&f, s2);
        rows
    };
    let sequential: Vec<_> = (0..8).map(work).collect();
    let threaded: Vec<_> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..8).map(|k| sc.spawn(move || work(k))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(sequential == threaded);
}
