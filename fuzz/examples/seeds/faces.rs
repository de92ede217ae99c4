//! The seeds of the targets over the FMI 3.0 face and DEController.fmu (a module of
//! `gen_seeds`): FMU states this build produces through the FMI 3.0 exports
//! (`fmi3_fmu_state`), DEController's states where it serializes them and the plant's, which it
//! must refuse (`controller_state`), and the structured inputs of `fmi3_call_sequence`,
//! `fmi3_strings` and `controller`, written with the targets' encoders.

use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::fmi3::exports as f3;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::{Fmi3Instance, Status as S3};
use de_actuator::model_description::controller as description;
use de_actuator::variables::vr;
use de_actuator_fuzz::call_model::{Arr, Bytes, Op, Vr};
use de_actuator_fuzz::common::{linked, Fmu};
use de_actuator_fuzz::fmi3_call_model::Inst;
use de_actuator_fuzz::fmi3_call_model::{Bytes as B3, Op as O3};
use de_actuator_fuzz::{encode_fmi3_ops, encode_ops};
use std::path::Path;
use std::ptr::null_mut;

/// The FMI 3.0 instance's own state, serialized.
fn state3(c: &Inst) -> Vec<u8> {
    c.snapshot()
}

fn set3(c: Fmi3Instance, v: u32, x: f64) {
    assert_eq!(unsafe { f3::fmi3SetFloat64(c, &v, 1, &x, 1) }, S3::Ok);
}

/// fmi3_fmu_state seeds: (name, flags, state). Flags as the target reads them: bit 0 reseal,
/// bits 1-3 steps, bits 4-5 step size, bit 6 overwrite, bit 7 Model Exchange.
fn fmi3_states() -> Vec<(&'static str, u8, Vec<u8>)> {
    let reseal_7 = 0b0000_1111;
    let mut out = vec![];
    unsafe {
        // Co-Simulation: instantiated, initialization, a run at 0 and 30 ms, terminated, a
        // run that ended at the stroke (terminateSimulation).
        let i = Inst::new(false);
        let c = i.c;
        out.push(("cs_instantiated", reseal_7, state3(&i)));
        assert_eq!(
            f3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            S3::Ok
        );
        set3(c, index_vr("motion.amplitude"), 0.004);
        out.push(("cs_initialization", reseal_7, state3(&i)));
        assert_eq!(f3::fmi3ExitInitializationMode(c), S3::Ok);
        out.push(("cs_t0", reseal_7, state3(&i)));
        for k in 0..30 {
            let (mut a, mut b, mut e, mut l) = (0, 0, 0, 0.0);
            assert_eq!(
                f3::fmi3DoStep(c, k as f64 * 1e-3, 1e-3, 0, &mut a, &mut b, &mut e, &mut l),
                S3::Ok
            );
        }
        out.push(("cs_30ms", reseal_7 | 0x40, state3(&i)));
        assert_eq!(f3::fmi3Terminate(c), S3::Ok);
        out.push(("cs_terminated", reseal_7, state3(&i)));
        drop(i);

        let i = Inst::new(false);
        let c = i.c;
        assert_eq!(
            f3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            S3::Ok
        );
        let ints = [vr::MOTION_MODE];
        assert_eq!(f3::fmi3SetInt64(c, ints.as_ptr(), 1, &3, 1), S3::Ok);
        let b = [vr::CONTROLLER_ENABLED];
        assert_eq!(f3::fmi3SetBoolean(c, b.as_ptr(), 1, &0, 1), S3::Ok);
        assert_eq!(f3::fmi3ExitInitializationMode(c), S3::Ok);
        set3(c, vr::F_EXT_IN, 200.0);
        let mut t = 0.0;
        for _ in 0..100_000 {
            let (mut a, mut term, mut e, mut l) = (0, 0, 0, 0.0);
            assert_eq!(
                f3::fmi3DoStep(c, t, 1e-3, 0, &mut a, &mut term, &mut e, &mut l),
                S3::Ok
            );
            if term == 1 {
                break;
            }
            t += 1e-3;
        }
        out.push(("cs_ended", reseal_7, state3(&i)));
        drop(i);

        // Model Exchange: instantiated, event mode after initialization, continuous time
        // after a few explicit Euler steps.
        let i = Inst::new(true);
        let c = i.c;
        out.push(("me_instantiated", reseal_7 | 0x80, state3(&i)));
        assert_eq!(
            f3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            S3::Ok
        );
        assert_eq!(f3::fmi3ExitInitializationMode(c), S3::Ok);
        out.push(("me_event", reseal_7 | 0x80, state3(&i)));
        let (mut a, mut b, mut d, mut e, mut f, mut n) = (0, 0, 0, 0, 0, 0.0);
        assert_eq!(
            f3::fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut n),
            S3::Ok
        );
        assert_eq!(f3::fmi3EnterContinuousTimeMode(c), S3::Ok);
        let (mut x, mut dx) = ([0.0; 8], [0.0; 8]);
        for k in 1..=4 {
            assert_eq!(f3::fmi3GetContinuousStates(c, x.as_mut_ptr(), 8), S3::Ok);
            assert_eq!(
                f3::fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), 8),
                S3::Ok
            );
            for j in 0..8 {
                x[j] += 1e-4 * dx[j];
            }
            assert_eq!(f3::fmi3SetTime(c, k as f64 * 1e-4), S3::Ok);
            assert_eq!(f3::fmi3SetContinuousStates(c, x.as_ptr(), 8), S3::Ok);
        }
        out.push(("me_continuous", reseal_7 | 0x80, state3(&i)));
        // A Model Exchange state given to a Co-Simulation instance (refused by interface).
        out.push(("me_into_cs", reseal_7, state3(&i)));
        drop(i);
    }
    out
}

fn index_vr(name: &str) -> u32 {
    de_actuator::variables::by_name(name).unwrap().vr
}

fn fmi2_state(c: Fmi2Component) -> Option<Vec<u8>> {
    let mut s: Fmi2FmuState = null_mut();
    let mut n = 0;
    unsafe {
        assert_eq!(fmi2GetFMUstate(c, &mut s), Status::Ok);
        let r = if fmi2SerializedFMUstateSize(c, s, &mut n) == Status::Ok {
            let mut b = vec![0u8; n];
            assert_eq!(
                fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut Fmi2Byte, n),
                Status::Ok
            );
            Some(b)
        } else {
            None
        };
        assert_eq!(fmi2FreeFMUstate(c, &mut s), Status::Ok);
        r
    }
}

/// controller_state seeds: the flags byte, the measurements, the state bytes. DEController's
/// own states where it serializes them (not yet: canSerializeFMUstate = false), and plant
/// states, which it must refuse.
fn controller_states() -> Vec<(String, Vec<u8>)> {
    let reseal_7 = 0b0000_1111u8;
    // Three measurement triples, written as exact bits (Reader::f64 tag 128).
    let meas = |m: &[[f64; 3]]| {
        let mut out = vec![m.len() as u8];
        for t in m {
            for x in t {
                out.push(128);
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out
    };
    let m = meas(&[[1e-4, 0.05, 0.0], [2e-4, -0.05, 0.1], [f64::NAN, 0.0, 0.0]]);
    let mut out = vec![];
    let ctl = Fmu::of_guid(linked(), description::guid());
    let mut own = vec![("controller_instantiated", fmi2_state(ctl.c))];
    assert_eq!(ctl.setup(0.0), Status::Ok);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(ctl.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(ctl.c), Status::Ok);
    }
    own.push(("controller_t0", fmi2_state(ctl.c)));
    for k in 0..20 {
        let y = [1e-4 * k as f64, 0.01 * k as f64];
        let vrs = [vr::DELTA_MEAS, vr::F_INT_MEAS];
        unsafe { assert_eq!(fmi2SetReal(ctl.c, vrs.as_ptr(), 2, y.as_ptr()), Status::Ok) };
        assert_eq!(ctl.step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    own.push(("controller_20ms", fmi2_state(ctl.c)));
    unsafe { assert_eq!(fmi2Terminate(ctl.c), Status::Ok) };
    own.push(("controller_terminated", fmi2_state(ctl.c)));
    for (name, b) in own {
        if let Some(b) = b {
            out.push((name.to_string(), [&[reseal_7][..], &m, &b].concat()));
        }
    }
    let plant = Fmu::started(&[], &[]);
    let b = fmi2_state(plant.c).expect("the plant serializes");
    out.push(("plant_t0".into(), [&[reseal_7][..], &m, &b].concat()));
    out.push(("plant_unsealed".into(), [&[0x4e][..], &m, &b].concat()));
    out.push(("empty".into(), vec![0x4f, 0]));
    out
}

fn v(vr: u32) -> Vr {
    Vr::Valid(de_actuator::controller_fmu::variables::index_of(vr).expect("a controller variable"))
}

/// controller seeds: call sequences of DEController instances (variant byte 0: Co-Simulation;
/// 3: Model Exchange, refused; 5: a plant instance).
fn controller_sequences() -> Vec<(&'static str, Vec<Op>)> {
    let mut happy = vec![
        Op::Instantiate(0, 0),
        Op::Setup(0, 0.0),
        Op::EnterInit(0),
        Op::SetReal(0, vec![(v(vr::CONTROLLER_G), 2.0)], Arr::Some),
        Op::ExitInit(0),
    ];
    for k in 0..30 {
        happy.push(Op::SetReal(
            0,
            vec![
                (v(vr::DELTA_MEAS), 1e-4 * k as f64),
                (v(vr::F_INT_MEAS), 0.2 - 0.01 * k as f64),
            ],
            Arr::Some,
        ));
        happy.push(Op::GetReal(
            0,
            vec![v(vr::V1_CMD), v(vr::V2_CMD), v(vr::EST_F_INT)],
            Arr::Some,
        ));
        happy.push(Op::DoStep(0, None, 1e-3));
        if k == 10 {
            happy.push(Op::GetState(0, 1));
        }
    }
    happy.extend([
        Op::SetState(0, 1),
        Op::Serialize(0, 1, false),
        Op::Deserialize(0, Bytes::Good),
        Op::GetBoolean(0, v(vr::V1_SATURATED)),
        Op::Terminate(0),
    ]);
    let mixed = vec![
        Op::Instantiate(0, 0),
        Op::Instantiate(1, 5),
        Op::Setup(0, 0.0),
        Op::EnterInit(0),
        Op::ExitInit(0),
        Op::Setup(1, 0.0),
        Op::EnterInit(1),
        Op::ExitInit(1),
        Op::DoStep(1, None, 1e-3),
        Op::GetState(1, 0),
        Op::SetState(0, 0),
        Op::GetState(0, 0),
        Op::Serialize(1, 0, false),
        Op::Deserialize(0, Bytes::Good),
        Op::GetState(0, 2),
        Op::SetState(1, 2),
        Op::Serialize(0, 2, false),
        Op::FreeState(1, 0),
        Op::DoStep(0, None, 1e-3),
        Op::Instantiate(1, 3),
    ];
    let bad = vec![
        Op::Instantiate(0, 3),
        Op::Instantiate(0, 7),
        Op::Instantiate(0, 0),
        Op::SetReal(
            0,
            vec![
                (v(vr::DELTA_MEAS), f64::NAN),
                (v(vr::CONTROLLER_TS), 0.0),
                (Vr::Raw(9999), 1.0),
            ],
            Arr::Some,
        ),
        Op::SetReal(0, vec![(v(vr::V_MAX), 1e300)], Arr::Some),
        Op::EnterInit(0),
        Op::SetReal(0, vec![(v(vr::CONTROLLER_TS), 1e-9)], Arr::Some),
        Op::ExitInit(0),
        Op::SetReal(0, vec![(v(vr::CONTROLLER_TS), 1e-3)], Arr::Some),
        Op::ExitInit(0),
        Op::SetReal(0, vec![(v(vr::F_INT_MEAS), f64::INFINITY)], Arr::Some),
        Op::SetReal(0, vec![(v(vr::F_REF_IN), 1e300)], Arr::Some),
        Op::GetReal(0, vec![v(vr::V1_CMD), v(vr::V2_CMD)], Arr::Some),
        Op::OutputDerivative(0, v(vr::V1_CMD), 1),
        Op::EnterEventMode(0),
        Op::DoStep(0, Some(0.5), 1e-3),
        Op::DoStep(0, None, 1e9),
        Op::Status(0, 2),
    ];
    // Measurements that drive both commands to saturation and to zero, in turn.
    let mut saturation = vec![
        Op::Instantiate(0, 0),
        Op::Setup(0, 0.0),
        Op::EnterInit(0),
        Op::ExitInit(0),
    ];
    for k in 0..12 {
        let f = [40.0, -40.0, 0.0][k % 3];
        saturation.extend([
            Op::SetReal(0, vec![(v(vr::F_INT_MEAS), f)], Arr::Some),
            Op::GetReal(0, vec![v(vr::V1_CMD), v(vr::V2_CMD)], Arr::Some),
            Op::DoStep(0, None, 1e-3),
        ]);
    }
    vec![
        ("happy_path", happy),
        ("with_plant", mixed),
        ("bad_arguments", bad),
        ("saturation", saturation),
    ]
}

/// fmi3_call_sequence seeds: the proptest's calls in useful orders, and calls with arguments.
fn fmi3_sequences() -> Vec<(&'static str, Vec<(bool, O3)>)> {
    use O3::*;
    let cs = |ops: Vec<O3>| ops.into_iter().map(|o| (false, o)).collect::<Vec<_>>();
    let me = |ops: Vec<O3>| ops.into_iter().map(|o| (true, o)).collect::<Vec<_>>();
    let mut happy = cs(vec![
        EnterInit,
        SetParameter,
        ExitInit,
        SetInput,
        DoStep,
        DoStep,
        SaveState,
        DoStep,
        RestoreState,
        SerializeRoundTrip,
        GetOutput,
        Deserialize(B3::Good),
        Terminate,
        Reset,
    ]);
    happy.extend(me(vec![
        EnterInit,
        ExitInit,
        UpdateDiscrete,
        EnterContinuous,
        GetStates,
        Derivatives,
        SetTimeTo(4e-4),
        SetStates,
        Completed,
        GetArray(1, 2),
        GetArray(3, 8),
        SaveState,
        SerializeRoundTrip,
        EnterEvent,
        UpdateDiscrete,
        Terminate,
    ]));
    let values = cs(vec![
        SetFloat64(
            vec![vr::V1_IN],
            vec![f64::NAN],
            de_actuator_fuzz::fmi3_call_model::Arr::Some,
        ),
        SetFloat64(
            vec![vr::CONTROLLER_L_FIRST],
            vec![1.0; 8],
            de_actuator_fuzz::fmi3_call_model::Arr::Some,
        ),
        EnterInit,
        SetFloat64(
            vec![vr::D],
            vec![-1.0],
            de_actuator_fuzz::fmi3_call_model::Arr::Some,
        ),
        ExitInit,
        SetFloat64(
            vec![vr::D],
            vec![0.01],
            de_actuator_fuzz::fmi3_call_model::Arr::Some,
        ),
        ExitInit,
        StepBy(None, 0.02),
        NoSuchType(7, Some(vr::LABEL), 1),
        NoSuchType(16, None, 0),
        NotOffered(3),
        DirectionalDerivative(vr::F_INT, vr::V1_IN, 1.0),
    ]);
    let mut both = vec![];
    for k in 0..8 {
        both.push((k % 2 == 0, EnterInit));
        both.push((k % 2 == 0, ExitInit));
    }
    both.extend(me(vec![
        UpdateDiscrete,
        EnterContinuous,
        SetStatesTo(vec![0.0; 8], de_actuator_fuzz::fmi3_call_model::Arr::Some),
        SaveState,
    ]));
    both.extend(cs(vec![SaveState, SerializeRoundTrip]));
    both.push((true, Deserialize(B3::Good)));
    vec![
        ("happy_path", happy),
        ("values", values),
        ("both", both),
        (
            "time_events",
            de_actuator_fuzz::fmi3_call_model::time_events_sequence(),
        ),
    ]
}

/// fmi3_strings seeds, in the target's layout.
fn fmi3_strings() -> Vec<(&'static str, Vec<u8>)> {
    let lp = |b: &[u8]| {
        let mut v = vec![b.len() as u8];
        v.extend_from_slice(b);
        v
    };
    let mut out = vec![];
    // Co-Simulation, exact token: name, path, one category, SetString of the label, a
    // SetBinary and a GetBinary of the label's value reference.
    let mut s = vec![0u8];
    s.extend(lp(b"inst 1"));
    s.extend(lp(b"file:///data/a%20b/resources/"));
    s.push(1);
    s.extend(lp(b"logStatusError"));
    s.extend([0, 1, 0]);
    s.extend(lp(b"50% ## #r3# done"));
    s.push(0);
    s.extend([2, 1, 0]);
    s.extend(lp(b"\x01\x02"));
    s.push(1);
    s.extend([3, 1, 0, 1]);
    out.push(("label_binary", s));
    // Model Exchange, token with one byte changed.
    let mut s = vec![0b0000_1001u8];
    s.extend(lp(b"me"));
    s.extend([3, b'x']);
    s.extend(lp(b"/abs/path"));
    s.push(0);
    out.push(("token_edited", s));
    // Scheduled Execution (refused), arbitrary token bytes.
    let mut s = vec![0b0001_0010u8];
    s.extend(lp(b"se"));
    s.extend(lp(instantiation_token().as_bytes()));
    out.push(("scheduled_execution", s));
    // Co-Simulation with eventModeUsed (refused), logging on.
    out.push(("event_mode_used", [vec![0b0100_0011u8], lp(b"cs")].concat()));
    // Model Exchange: two strings in one call, one short nValues.
    let mut s = vec![0b1000_0001u8];
    s.extend(lp(b"two"));
    s.extend(lp(b""));
    s.push(2);
    s.extend(lp(b"logStatusWarning"));
    s.extend(lp(b"nonsense"));
    s.extend([0, 1, 0]);
    s.extend(lp(b"a"));
    s.push(0);
    s.extend(lp(b"b"));
    s.push(6);
    out.push(("count_short", s));
    out.push(("null_everything", vec![0b0011_1100u8]));
    out
}

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).expect("seed directory");
    std::fs::write(dir.join(name), bytes).expect("seed file");
}

/// Writes the seeds of the five targets under `root`.
pub fn write_all(root: &Path) {
    for (name, flags, bytes) in fmi3_states() {
        write(
            &root.join("fmi3_fmu_state"),
            name,
            &[&[flags][..], &bytes].concat(),
        );
    }
    for (name, bytes) in controller_states() {
        write(&root.join("controller_state"), &name, &bytes);
    }
    for (name, ops) in controller_sequences() {
        write(&root.join("controller"), name, &encode_ops(&ops));
    }
    for (name, ops) in fmi3_sequences() {
        write(
            &root.join("fmi3_call_sequence"),
            name,
            &encode_fmi3_ops(&ops),
        );
    }
    for (name, bytes) in fmi3_strings() {
        write(&root.join("fmi3_strings"), name, &bytes);
    }
}
