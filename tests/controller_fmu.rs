//! DEController through the exported C functions: the GUID selects the controller, which is
//! Co-Simulation only, refuses what it does not provide with a message, keeps its FMU states
//! apart from the plant's (in memory and serialized, refused by name), serializes its states
//! with the plant's envelope and content checks, and feeds its commands from the measurements
//! set at a point.

mod common;

use common::{deserialize, free_state, get_state, serialize, Fmu};
use de_actuator::controller_fmu::saved::{ControllerSaved, SavedValue};
use de_actuator::controller_fmu::variables as cvars;
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::fmu_state::{crc32, FORMAT_VERSION, MAGIC};
use de_actuator::model_description;
use de_actuator::model_description::controller as description;
use de_actuator::variables::{Causality, Kind};
use std::ptr;

fn cvr(name: &str) -> u32 {
    cvars::by_name(name)
        .unwrap_or_else(|| panic!("no controller variable {name}"))
        .vr
}

fn controller() -> Fmu {
    let f = Fmu::of_guid(common::linked(), description::guid());
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    f
}

fn get(f: &Fmu, name: &str) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &cvr(name), 1, &mut v) },
        Status::Ok,
        "{:?}",
        f.messages()
    );
    v
}

fn set(f: &Fmu, name: &str, v: f64) -> Status {
    unsafe { fmi2SetReal(f.c, &cvr(name), 1, &v) }
}

#[test]
fn the_controller_guid_gives_a_co_simulation_controller() {
    let (c, log, _cb) = Fmu::instantiate_with(description::guid(), FMI2_MODEL_EXCHANGE, false);
    assert!(c.is_null());
    let msgs = log.lock().unwrap();
    assert!(
        msgs.last()
            .unwrap()
            .2
            .contains("DEController is a Co-Simulation FMU; it has no Model Exchange interface"),
        "{msgs:?}"
    );
    drop(msgs);
    let f = controller();
    // A plant variable the controller does not have is an unknown value reference.
    let mut v = 0.0;
    let plant_only = common::vr("film.t0");
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &plant_only, 1, &mut v) },
        Status::Error
    );
    assert!(f
        .last_message()
        .contains(&format!("unknown value reference {plant_only}")));
    // Model Exchange calls are refused by the state table.
    assert_eq!(unsafe { fmi2EnterEventMode(f.c) }, Status::Error);
    assert!(
        f.last_message().contains("Model Exchange function"),
        "{}",
        f.last_message()
    );
    // Output derivatives are not provided.
    let mut d = 0.0;
    let o = 1;
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(f.c, &cvr("V1_cmd"), 1, &o, &mut d) },
        Status::Error
    );
    assert!(f
        .last_message()
        .contains("DEController does not provide output derivatives"));
    // An empty call asks for nothing and succeeds, as on the plant.
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(f.c, &cvr("V1_cmd"), 0, &o, &mut d) },
        Status::Ok
    );
}

#[test]
fn a_plant_state_does_not_restore_into_the_controller() {
    let c = controller();
    let p = Fmu::started(&[], &[]);
    let mut ps: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(p.c, &mut ps) }, Status::Ok);
    // Handles are per instance; a foreign live handle is refused as foreign or by kind.
    assert_eq!(unsafe { fmi2SetFMUstate(c.c, ps) }, Status::Error);
    let m = c.last_message();
    assert!(
        m.contains("belongs to a DEActuator instance; this instance is DEController"),
        "{m}"
    );
    let mut cs: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(c.c, &mut cs) }, Status::Ok);
    assert_eq!(unsafe { fmi2SetFMUstate(p.c, cs) }, Status::Error);
    assert!(p
        .last_message()
        .contains("belongs to a DEController instance"));
    unsafe {
        fmi2FreeFMUstate(p.c, &mut ps);
        fmi2FreeFMUstate(c.c, &mut cs);
    }
}

#[test]
fn the_gain_is_the_plants_and_commands_follow_the_first_measurement() {
    let c = controller();
    let p = Fmu::started(&[], &[]);
    for i in 1..=4 {
        for j in 1..=2 {
            let n = format!("controller.L[{i},{j}]");
            assert_eq!(get(&c, &n).to_bits(), p.real(&n).to_bits(), "{n}");
        }
    }
    // At t_0 the commands follow the measurement just set (the first estimate starts there).
    assert_eq!(set(&c, "F_int_meas", 0.05), Status::Ok);
    let a = [get(&c, "V1_cmd"), get(&c, "V2_cmd")];
    assert_eq!(set(&c, "F_int_meas", -0.05), Status::Ok);
    let b = [get(&c, "V1_cmd"), get(&c, "V2_cmd")];
    // F_c = -F_dist_hat + G (0 - F_int_hat) = -4 F_int_meas at rest: V1 for +, V2 for -.
    assert!(
        a[0] > 0.0 && a[1] == 0.0 && b[0] == 0.0 && b[1] > 0.0,
        "{a:?} {b:?}"
    );
    assert_eq!(set(&c, "delta_meas", f64::NAN), Status::Error);
    assert!(c.last_message().contains("delta_meas = NaN"));
    assert_eq!(c.step(0.0, 1e-3), Status::Ok);
    assert_eq!(c.step(0.5, 1e-3), Status::Error);
    assert!(c.last_message().contains("does not match the FMU's time"));
    assert_ne!(description::guid(), model_description::guid());
}

// ---- serialized controller states ----

/// Non-default settings (each differs from its default), so that a field that is not saved,
/// or restored from the defaults, shows.
const NON_DEFAULT: &[(&str, f64)] = &[
    ("controller.G", 2.0),
    ("controller.U1", 5.0),
    ("controller.W_force", 2e-4),
    ("controller.m", 0.12),
    ("reference.amplitude", 1.2),
    ("reference.period", 5.0),
];

/// A controller initialized with `params` (set in initialization mode).
fn controller_with(params: &[(&str, f64)]) -> Fmu {
    let f = Fmu::of_guid(common::linked(), description::guid());
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    for (n, v) in params {
        assert_eq!(set(&f, n, *v), Status::Ok, "{n}");
    }
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
    f
}

/// Every output of the controller (reals and Booleans), bit for bit.
fn outputs(f: &Fmu) -> Vec<u64> {
    let mut out = vec![];
    for v in cvars::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        match v.kind {
            Kind::Real { .. } => out.push(get(f, v.name).to_bits()),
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

/// Steps k0..k1 (1 ms) with recorded-like measurements, the outputs read after setting them
/// and after each step (the large force saturates the commands now and then).
fn run(f: &Fmu, k0: usize, k1: usize) -> Vec<Vec<u64>> {
    let mut rows = vec![];
    for k in k0..k1 {
        let t = k as f64 * 1e-3;
        assert_eq!(set(f, "delta_meas", 0.004 * (7.0 * t).sin()), Status::Ok);
        assert_eq!(
            set(f, "F_int_meas", 2.5 * (3.0 * t).cos() - 0.2),
            Status::Ok
        );
        rows.push(outputs(f));
        assert_eq!(f.step(t, 1e-3), Status::Ok, "{:?}", f.messages());
        rows.push(outputs(f));
    }
    rows
}

/// The serialized bytes of the instance's current state.
fn bytes_now(f: &Fmu) -> Vec<u8> {
    let s = get_state(f);
    let b = serialize(f, s);
    free_state(f, s);
    b
}

/// A state serialized after 300 ticks (non-default parameters, the tunable gain changed
/// during the run) and deserialized into another controller instance, which had run
/// something else, continues bit for bit: every output, after every input and every step.
/// The bytes carry DEController's GUID and re-serialize to themselves.
#[test]
fn a_serialized_controller_state_continues_bit_for_bit_in_another_instance() {
    let f = controller_with(NON_DEFAULT);
    run(&f, 0, 150);
    assert_eq!(set(&f, "controller.G", 4.0), Status::Ok);
    run(&f, 150, 300);
    let s = get_state(&f);
    let bytes = serialize(&f, s);
    let guid = description::guid().as_bytes();
    assert!(bytes.windows(guid.len()).any(|w| w == guid));
    assert_eq!(&bytes[..8], MAGIC);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
        FORMAT_VERSION
    );
    let a = run(&f, 300, 600);
    let flat: Vec<u64> = a.iter().flatten().copied().collect();
    assert!(
        a.iter().any(|r| r != &a[0]) && flat.contains(&1),
        "the run moves and saturates"
    );

    let g = controller_with(&[("controller.G", 1.0)]);
    run(&g, 0, 40);
    let (st, s2) = deserialize(&g, &bytes);
    assert_eq!(st, Status::Ok, "{:?}", g.messages());
    assert_eq!(
        serialize(&g, s2),
        bytes,
        "the deserialized state re-serializes to itself"
    );
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s2) }, Status::Ok);
    assert_eq!(get(&g, "controller.G"), 4.0);
    assert!(run(&g, 300, 600) == a, "restore from bytes differs");
    // In memory, the same.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
    assert!(run(&f, 300, 600) == a, "in-process restore differs");
    free_state(&g, s2);
    free_state(&f, s);

    // States before the run: instantiated, and in initialization mode with a parameter set.
    let h = Fmu::of_guid(common::linked(), description::guid());
    assert_eq!(h.setup(0.0), Status::Ok);
    let s0 = bytes_now(&h);
    assert_eq!(unsafe { fmi2EnterInitializationMode(h.c) }, Status::Ok);
    assert_eq!(set(&h, "reference.amplitude", 0.7), Status::Ok);
    let s1 = bytes_now(&h);
    let k = Fmu::of_guid(common::linked(), description::guid());
    for (bytes, amplitude) in [(&s0, 1.5), (&s1, 0.7)] {
        let (st, s) = deserialize(&k, bytes);
        assert_eq!(st, Status::Ok, "{:?}", k.messages());
        assert_eq!(unsafe { fmi2SetFMUstate(k.c, s) }, Status::Ok);
        free_state(&k, s);
        assert_eq!(bytes_now(&k), *bytes);
        if amplitude == 0.7 {
            // A read in initialization mode builds the run (and so changes the bytes).
            assert_eq!(get(&k, "reference.amplitude"), 0.7);
        }
    }
    assert_eq!(unsafe { fmi2ExitInitializationMode(k.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(h.c) }, Status::Ok);
    assert!(run(&k, 0, 100) == run(&h, 0, 100));
}

/// The instance goes on exactly as a twin that was never given anything.
fn unchanged(f: &Fmu, twin: &Fmu, k0: usize) {
    assert_eq!(
        bytes_now(f),
        bytes_now(twin),
        "the instance's state changed"
    );
    assert!(run(f, k0, k0 + 50) == run(twin, k0, k0 + 50));
}

/// A serialized plant state given to the controller, and a controller state given to the
/// plant, are refused by name with fmi2Error, whatever the plant's interface; no handle is
/// made and the instance is unchanged.
#[test]
fn plant_and_controller_states_are_refused_by_name() {
    let c = controller_with(&[]);
    let twin = controller_with(&[]);
    run(&c, 0, 20);
    run(&twin, 0, 20);
    let p = Fmu::started(&[], &[]);
    assert_eq!(p.step(0.0, 1e-3), Status::Ok);
    let plant_cs = {
        let s = get_state(&p);
        let b = serialize(&p, s);
        free_state(&p, s);
        b
    };
    let plant_me = {
        let (m, _log, _cb) =
            Fmu::instantiate_with(model_description::guid(), FMI2_MODEL_EXCHANGE, false);
        assert!(!m.is_null());
        let mut s: Fmi2FmuState = ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(m, &mut s) }, Status::Ok);
        let mut n = 0;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(m, s, &mut n) },
            Status::Ok
        );
        let mut b = vec![0u8; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(m, s, b.as_mut_ptr() as *mut Fmi2Byte, n) },
            Status::Ok
        );
        unsafe { fmi2FreeInstance(m) };
        b
    };
    assert_eq!(plant_me[12], 1, "a Model Exchange state");
    for (what, bytes) in [("Co-Simulation", &plant_cs), ("Model Exchange", &plant_me)] {
        let (st, out) = deserialize(&c, bytes);
        assert_eq!(st, Status::Error, "{what}");
        assert!(out.is_null(), "{what}");
        let m = c.last_message();
        assert!(
            m.contains(
                "fmi2DeSerializeFMUstate: the state is a DEActuator state, given to DEController"
            ),
            "{what}: {m}"
        );
        assert!(m.contains("Nothing was changed"), "{m}");
    }
    unchanged(&c, &twin, 20);

    let ctl = bytes_now(&c);
    let ptwin = Fmu::started(&[], &[]);
    assert_eq!(ptwin.step(0.0, 1e-3), Status::Ok);
    let (st, out) = deserialize(&p, &ctl);
    assert_eq!(st, Status::Error);
    assert!(out.is_null());
    let m = p.last_message();
    assert!(
        m.contains("the state is a DEController state, given to DEActuator"),
        "{m}"
    );
    let mut t = 1e-3;
    for _ in 0..50 {
        assert_eq!(p.step(t, 1e-3), Status::Ok);
        assert_eq!(ptwin.step(t, 1e-3), Status::Ok);
        t += 1e-3;
        assert_eq!(p.real("F_int").to_bits(), ptwin.real("F_int").to_bits());
    }
}

/// The payload of a controller envelope, decoded.
fn payload_of(bytes: &[u8]) -> ControllerSaved {
    let glen = u16::from_le_bytes([bytes[13], bytes[14]]) as usize;
    let p0 = 15 + glen + 8;
    let (saved, rest) = postcard::take_from_bytes(&bytes[p0..bytes.len() - 4]).unwrap();
    assert!(rest.is_empty());
    saved
}

/// The envelope of `bytes` around another payload, with a recomputed checksum: a forged state.
fn forged(bytes: &[u8], saved: &ControllerSaved) -> Vec<u8> {
    let glen = u16::from_le_bytes([bytes[13], bytes[14]]) as usize;
    let mut out = bytes[..15 + glen].to_vec();
    let payload = postcard::to_allocvec(saved).unwrap();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Corrupt controller states are refused with fmi2Error and a message naming the field and
/// the rule, before anything is written: every single-bit flip, and forged payloads (the
/// checksum recomputed) that break one content rule each. The instance is unchanged.
#[test]
fn corrupt_controller_states_are_refused() {
    let c = controller_with(NON_DEFAULT);
    let twin = controller_with(NON_DEFAULT);
    run(&c, 0, 120);
    run(&twin, 0, 120);
    let good = bytes_now(&c);
    let saved = payload_of(&good);
    assert_eq!(forged(&good, &saved), good, "the forging is exact");
    for i in 0..good.len() * 8 {
        let mut b = good.clone();
        b[i / 8] ^= 1 << (i % 8);
        assert_eq!(deserialize(&c, &b).0, Status::Error, "bit {i}");
    }
    let idx = |name: &str| cvars::index_of(cvars::by_name(name).unwrap().vr).unwrap();
    type Edit = Box<dyn Fn(&mut ControllerSaved)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "unknown call state",
            Box::new(|s| s.call_state = 200),
            "unknown call state 200",
        ),
        (
            "stepFailed, which the controller never enters",
            Box::new(|s| s.call_state = 3),
            "call state stepFailed, which a Co-Simulation instance of this FMU never enters",
        ),
        (
            "stepComplete without a run",
            Box::new(|s| {
                s.run = None;
                s.dirty = true
            }),
            "call state stepComplete without a run",
        ),
        (
            "settled values without a run",
            Box::new(|s| s.run = None),
            "settled initialization values saved without a run",
        ),
        (
            "a NaN parameter",
            Box::new(move |s| s.values[idx("controller.G")] = SavedValue::Real(f64::NAN)),
            "controller.G = NaN is not a finite number",
        ),
        (
            "a NaN output",
            Box::new(move |s| s.values[idx("est.F_int")] = SavedValue::Real(f64::NAN)),
            "est.F_int = NaN is not a finite number",
        ),
        (
            "a NaN estimate",
            Box::new(|s| s.run.as_mut().unwrap().control.xhat[3] = f64::NAN),
            "the controller's xhat[3] = NaN is not finite",
        ),
        (
            "a clock off the grid",
            Box::new(|s| {
                let c = &mut s.run.as_mut().unwrap().control;
                c.next_tick += 2;
                c.next_sample += 2;
            }),
            "the next controller sample (next_sample) at 0.122",
        ),
        (
            "the tick at the time already taken",
            Box::new(|s| {
                let c = &mut s.run.as_mut().unwrap().control;
                c.next_tick += 1;
                c.next_sample += 1;
            }),
            "the last tick taken (next_tick - 1 = 120) at 0.12",
        ),
        (
            "a command above V_max",
            Box::new(|s| s.run.as_mut().unwrap().control.v_cmd[0] = 1e4),
            "V are outside [0, V_max = 6700] V",
        ),
        (
            "a saturation flag without the command",
            Box::new(|s| {
                let c = &mut s.run.as_mut().unwrap().control;
                c.saturated = [true, false];
                c.v_cmd = [10.0, 0.0];
            }),
            "saturated[0] = true with v_cmd[0] = 10 V",
        ),
        (
            "a held force that is not eq 13",
            Box::new(|s| s.run.as_mut().unwrap().control.held_f_em *= 1.5),
            "is not the electric force of eq 13",
        ),
        (
            "a run time before the start",
            Box::new(|s| s.run.as_mut().unwrap().time = -1.0),
            "the run's time -1 s violates start time 0 s <= time",
        ),
        (
            "a value of another type",
            Box::new(move |s| s.values[idx("controller.Ts")] = SavedValue::Int(1)),
            "controller.Ts is saved as a Integer value",
        ),
    ];
    for (name, edit, why) in &cases {
        let mut s = saved.clone();
        edit(&mut s);
        let (st, out) = deserialize(&c, &forged(&good, &s));
        assert_eq!(st, Status::Error, "{name}");
        assert!(out.is_null(), "{name}");
        let m = c.last_message();
        assert!(m.contains(why), "{name}: {m}");
        assert!(m.contains("fmi2DeSerializeFMUstate"), "{name}: {m}");
    }
    unchanged(&c, &twin, 120);
}

/// A DEController run at a large start time (the master's time accumulated step by step,
/// `t += h`, as masters do) saves states that restore and go on bit for bit, at the default
/// tick and at short ones. The time snaps to a tick within `at_tolerance` of the step's end;
/// where that tolerance lay between a half and one unit in the last place of the time, a
/// tick one unit before the end was neither taken nor snapped to, and the state that held it
/// pending was refused (found by review, at 1e9 s with Ts = 0.1 ms, 1e8 s with 10 us, 9e6 s
/// with 1 us and 3e8 s with 50 us).
#[test]
fn controller_states_at_large_start_times_restore() {
    let default = (0..=24).map(|k| (1e5 * 10f64.powf(k as f64 / 6.0), 1e-3));
    let short = [(1e9, 1e-4), (1e8, 1e-5), (9e6, 1e-6), (3e8, 5e-5)];
    for (t0, ts) in std::iter::once((1_647_098.0, 1e-3))
        .chain(default)
        .chain(short)
    {
        let make = || {
            let f = Fmu::of_guid(common::linked(), description::guid());
            assert_eq!(f.setup(t0), Status::Ok);
            assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
            assert_eq!(set(&f, "controller.Ts", ts), Status::Ok);
            assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Ok);
            f
        };
        let f = make();
        let mut t = t0;
        for k in 0..6 {
            assert_eq!(set(&f, "F_int_meas", 0.3 * k as f64), Status::Ok);
            assert_eq!(f.step(t, 1e-3), Status::Ok, "t0 = {t0}: {:?}", f.messages());
            t += 1e-3;
            let bytes = bytes_now(&f);
            let g = make();
            let (s, p) = deserialize(&g, &bytes);
            let at = format!("t0 = {t0}, Ts = {ts}, step {k}");
            assert_eq!(s, Status::Ok, "{at}: {:?}", g.messages());
            assert_eq!(unsafe { fmi2SetFMUstate(g.c, p) }, Status::Ok);
            let (a, b) = (f.step(t, 1e-3), g.step(t, 1e-3));
            assert_eq!((a, b), (Status::Ok, Status::Ok), "{at}");
            assert!(outputs(&f) == outputs(&g), "{at}");
            let (s, p) = deserialize(&f, &bytes);
            assert_eq!(s, Status::Ok);
            assert_eq!(unsafe { fmi2SetFMUstate(f.c, p) }, Status::Ok);
        }
    }
}
