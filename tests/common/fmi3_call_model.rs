//! The state-machine model of the FMI 3.0 C API, Co-Simulation and Model Exchange, shared by the
//! random call-sequence test (`tests/fmi3_call_sequences.rs`, proptest) and the FMI 3.0
//! call-sequence fuzz target (`fuzz/fuzz_targets/fmi3_call_sequence.rs`, libFuzzer): one
//! oracle, two generators.
//!
//! The oracle ([`oracle`]) is written here from the standard's tables (sections 3.2 and 4.2),
//! independently of `src/fmi3/states.rs`: every call returns fmi3OK where the standard allows
//! it in the current state and fmi3Error where it does not, the state moves as the standard
//! says, nothing returns fmi3Fatal, FMU states restore the call state, and no state handle is
//! left behind. A Co-Simulation and a Model Exchange instance run side by side ([`World`]).
//!
//! The first eighteen [`Op`] kinds carry no arguments (the proptest strategy makes these); the
//! others carry the arguments a fuzzer chooses (value references valid or arbitrary, values
//! NaN, infinite or huge, wrong `nValues`, NULL arrays, step sizes and times, serialized bytes
//! good or corrupted, the functions of types and capabilities the FMU does not have). For those
//! the state table decides as above, the arguments decide between fmi3OK and fmi3Error where
//! they are structurally wrong (unknown or mistyped value references, a wrong count, NULL,
//! non-finite states), and every fmi3Error, whatever caused it, leaves the instance as it was:
//! its serialized FMU state is byte-identical before and after ([`World::apply`]).
//! [`run_sequence`] then resets each instance, which must run bit-identically to a fresh one.
#![allow(dead_code)]

use de_actuator::fmi3::exports::*;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::*;
use de_actuator::fmi3::variables::{self as v3, Type3};
use de_actuator::fmu_state::Handles;
use de_actuator::sim::{N_EVENT_INDICATORS, N_STATES};
use de_actuator::variables::by_name;
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// A failed check: its message.
fn fail<T>(msg: String) -> Result<T, String> {
    Err(msg)
}

/// The call state of an instance, as the standard names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum S {
    Instantiated,
    Init,
    Event,
    Continuous,
    Step,
    Terminated,
}

/// An array argument: the real one, or NULL with a count (possibly huge).
#[derive(Clone, Copy, Debug)]
pub enum Arr {
    Some,
    Null(usize),
}

/// The bytes given to fmi3DeserializeFMUState: the last ones serialized, one bit of them
/// flipped, a prefix of them, or arbitrary bytes.
#[derive(Clone, Debug)]
pub enum Bytes {
    Good,
    Flip(usize),
    Truncate(usize),
    Garbage(Vec<u8>),
}

/// A type of the scalar setters and getters besides Float64.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Int32,
    Int64,
    Boolean,
    String,
}

/// One call (or, for the first kinds, one short fixed call pattern).
#[derive(Clone, Debug)]
pub enum Op {
    EnterInit,
    ExitInit,
    DoStep,
    Terminate,
    Reset,
    GetOutput,
    SetInput,
    SetParameter,
    UpdateDiscrete,
    EnterContinuous,
    EnterEvent,
    SetTime,
    GetStates,
    SetStates,
    Derivatives,
    SaveState,
    RestoreState,
    SerializeRoundTrip,
    // With arguments.
    /// fmi3SetFloat64 of these value references and values (nValues = the values' count).
    SetFloat64(Vec<u32>, Vec<f64>, Arr),
    /// fmi3GetFloat64 of these value references into nValues values.
    GetFloat64(Vec<u32>, usize, Arr),
    /// fmi3Set<Ty> of one value reference: the value (a String: NULL if 0).
    SetScalar(Ty, u32, i64),
    /// fmi3Get<Ty> of one value reference.
    GetScalar(Ty, u32),
    /// A getter or setter of a type the FMU has no variable of (Float32 ... UInt64, Binary,
    /// Clock; by index), with one value reference or none, and nValues.
    NoSuchType(u8, Option<u32>, usize),
    /// fmi3DoStep at the current point (None) or another one, of this size.
    StepBy(Option<f64>, f64),
    /// fmi3SetTime.
    SetTimeTo(f64),
    /// fmi3SetContinuousStates of these values.
    SetStatesTo(Vec<f64>, Arr),
    /// 0 derivatives, 1 event indicators, 2 continuous states, 3 nominals, into n values.
    GetArray(u8, usize),
    /// fmi3CompletedIntegratorStep.
    Completed,
    /// fmi3DeserializeFMUState, then (if accepted) fmi3SetFMUState and fmi3FreeFMUState.
    Deserialize(Bytes),
    /// A function of a capability the FMU does not offer (by index).
    NotOffered(u8),
    /// fmi3GetDirectionalDerivative of one unknown, one known and a seed.
    DirectionalDerivative(u32, u32, f64),
}

/// The number of functions `Op::NoSuchType` chooses from.
pub const NO_SUCH_TYPE_FUNCTIONS: u8 = 18;
/// The number of functions `Op::NotOffered` chooses from.
pub const NOT_OFFERED_FUNCTIONS: u8 = 8;

/// The oracle: is `op` allowed for an instance of this interface in state `s`, and where does
/// it lead? None: fmi3Error, nothing changes.
pub fn oracle(me: bool, s: S, op: &Op) -> Option<S> {
    use Op::*;
    use S::*;
    let any_alive = true;
    let getters = matches!(s, Init | Event | Continuous | Step | Terminated);
    let setters = if me {
        matches!(s, Instantiated | Init | Event | Continuous)
    } else {
        matches!(s, Instantiated | Init | Step)
    };
    let evaluations = me && matches!(s, Init | Event | Continuous | Terminated);
    match (op, me) {
        (EnterInit, _) => (s == Instantiated).then_some(Init),
        (ExitInit, false) => (s == Init).then_some(Step),
        (ExitInit, true) => (s == Init).then_some(Event),
        (DoStep | StepBy(..), false) => (s == Step).then_some(Step),
        (Terminate, false) => (s == Step).then_some(Terminated),
        (Terminate, true) => matches!(s, Event | Continuous).then_some(Terminated),
        (Reset, _) => any_alive.then_some(Instantiated),
        (GetOutput | GetFloat64(..) | GetScalar(..) | DirectionalDerivative(..), _) => {
            getters.then_some(s)
        }
        (SetInput | SetFloat64(..) | SetScalar(..), _) => setters.then_some(s),
        (NoSuchType(k, ..), _) => {
            let setter = *k >= NO_SUCH_TYPE_FUNCTIONS / 2;
            (if setter { setters } else { getters }).then_some(s)
        }
        // A fixed parameter: before the end of initialization only.
        (SetParameter, _) => matches!(s, Instantiated | Init).then_some(s),
        (UpdateDiscrete, true) => (s == Event).then_some(s),
        (EnterContinuous, true) => (s == Event).then_some(Continuous),
        (EnterEvent, true) => (s == Continuous).then_some(Event),
        (SetTime | SetTimeTo(_), true) => matches!(s, Event | Continuous).then_some(s),
        (GetStates, true) => matches!(s, Init | Event | Continuous | Terminated).then_some(s),
        (SetStates | SetStatesTo(..) | Completed, true) => (s == Continuous).then_some(s),
        (Derivatives, true) => evaluations.then_some(s),
        (GetArray(k, _), true) => match k % 4 {
            0..=2 => evaluations.then_some(s),
            _ => matches!(s, Instantiated | Event | Continuous | Terminated).then_some(s),
        },
        (SaveState | RestoreState | SerializeRoundTrip | Deserialize(_), _) => Some(s),
        // A capability the FMU does not offer: refused in every state.
        (NotOffered(_), _) => None,
        // A function of the other interface.
        _ => None,
    }
}

unsafe extern "C" fn quiet(_: Fmi3InstanceEnvironment, _: Status, _: Fmi3String, _: Fmi3String) {}

/// The logger with `FMI3_CALL_MODEL_LOG` set (to read what a failing sequence was told).
unsafe extern "C" fn loud(_: Fmi3InstanceEnvironment, s: Status, _: Fmi3String, m: Fmi3String) {
    // SAFETY: the FMU passes a NUL-terminated message.
    let m = unsafe { std::ffi::CStr::from_ptr(m) }.to_string_lossy();
    eprintln!("[{s:?}] {m}");
}

fn logger() -> LogMessageFn {
    if std::env::var_os("FMI3_CALL_MODEL_LOG").is_some() {
        loud
    } else {
        quiet
    }
}

/// What the model knows of an instance besides its handle, and what an FMU state restores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mark {
    pub state: S,
    /// Communication point of the next DoStep.
    pub t: f64,
    /// The run ended inside a step (terminateSimulation): only Terminate and Reset move on.
    pub ended: bool,
    /// Values were set by arguments a fuzzer chose (inputs, parameters, states, time): the
    /// fixed patterns' results then depend on them (a parameter may make initialization fail,
    /// huge states make derivatives fmi3Discard), so they are held to "fmi3OK or an fmi3Error
    /// that changes nothing".
    pub perturbed: bool,
    /// Model Exchange: the time as last set (the start time, 0, after initialization).
    pub time: f64,
    /// Model Exchange: the next time event, tracked across every operation. None before the
    /// run and once an event update ends it or defines none; after
    /// fmi3ExitInitializationMode the first sample or tick after the start ([`first_event`]);
    /// then as each fmi3UpdateDiscreteStates gives it. An FMU state restores it with the rest
    /// of the mark; nothing else moves it (values, states and the time leave the clocks where
    /// they are).
    pub next_event: Option<f64>,
    /// Model Exchange: whether fmi3CompletedIntegratorStep has warned about the passed next
    /// time event (None: not known, the time came within 1e-9 s of it). False when fresh,
    /// after fmi3Reset, initialization, a restored FMU state, a new next event and a time
    /// set before the event; true after a completed step past it.
    pub told: Option<bool>,
}

impl Mark {
    const FRESH: Mark = Mark {
        state: S::Instantiated,
        t: 0.0,
        ended: false,
        perturbed: false,
        time: 0.0,
        next_event: None,
        told: Some(false),
    };
}

/// The first time event of a run from the start time 0: initialization takes the samples
/// and ticks due at the start, so the next is one period on, the shorter of sensor.Ts and
/// controller.Ts (as set by the sequence, read back). None if they cannot be read.
fn first_event(c: Fmi3Instance) -> Option<f64> {
    let vrs = [
        by_name("sensor.Ts").unwrap().vr,
        by_name("controller.Ts").unwrap().vr,
    ];
    let mut ts = [f64::NAN; 2];
    let s = unsafe { fmi3GetFloat64(c, vrs.as_ptr(), 2, ts.as_mut_ptr(), 2) };
    (s == Status::Ok).then(|| ts[0].min(ts[1]))
}

/// Whether time `t` lies past the time event `next` (None when unknown or too close to
/// call: within 1e-9 s; the FMU's own tolerance is relative to solver.max_step).
fn past(t: f64, next: Option<f64>) -> Option<bool> {
    let te = next?;
    ((t - te).abs() > 1e-9).then_some(t > te)
}

/// The last serialized FMU state: its bytes, what it restores, and its interface.
#[derive(Clone, Debug)]
pub struct Serialized {
    pub bytes: Vec<u8>,
    pub mark: Mark,
    pub me: bool,
}

/// One instance and what the model knows of it.
pub struct Inst {
    pub me: bool,
    pub c: Fmi3Instance,
    pub m: Mark,
    saved: Option<(Fmi3FmuState, Mark)>,
    x: Option<[f64; 8]>,
    /// What the last fmi3UpdateDiscreteStates returned: terminateSimulation,
    /// nextEventTimeDefined, nextEventTime.
    update: Option<(bool, bool, f64)>,
    /// What the last fmi3CompletedIntegratorStep returned as enterEventMode.
    enter_event_mode: Option<bool>,
}

impl Inst {
    /// A fresh instance of Model Exchange (`me`) or Co-Simulation.
    pub fn new(me: bool) -> Inst {
        let name = CString::new("seq3").unwrap();
        let token = CString::new(instantiation_token()).unwrap();
        let c = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    null_mut(),
                    Some(logger()),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    0,
                    0,
                    null(),
                    0,
                    null_mut(),
                    Some(logger()),
                    None,
                )
            }
        };
        assert!(!c.is_null());
        Inst {
            me,
            c,
            m: Mark::FRESH,
            saved: None,
            x: None,
            update: None,
            enter_event_mode: None,
        }
    }

    /// The instance's own FMU state, serialized: what "unchanged" is compared by.
    pub fn snapshot(&self) -> Vec<u8> {
        let c = self.c;
        let mut h = null_mut();
        unsafe {
            assert_eq!(fmi3GetFMUState(c, &mut h), Status::Ok);
            let mut n = 0;
            assert_eq!(fmi3SerializedFMUStateSize(c, h, &mut n), Status::Ok);
            let mut b = vec![0u8; n];
            assert_eq!(fmi3SerializeFMUState(c, h, b.as_mut_ptr(), n), Status::Ok);
            assert_eq!(fmi3FreeFMUState(c, &mut h), Status::Ok);
            b
        }
    }

    /// Runs `op`; returns its status, and None for operations skipped because they need
    /// something the model does not have (a saved state, states read before).
    pub fn run(&mut self, op: &Op, bytes: &mut Option<Serialized>) -> Option<Status> {
        let c = self.c;
        let vr = |n: &str| by_name(n).unwrap().vr;
        let s = unsafe {
            match op {
                Op::EnterInit => fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
                Op::ExitInit => fmi3ExitInitializationMode(c),
                Op::DoStep => return self.run(&Op::StepBy(None, 1e-3), bytes),
                Op::Terminate => fmi3Terminate(c),
                Op::Reset => fmi3Reset(c),
                Op::GetOutput => {
                    let mut v = [0.0; 9];
                    fmi3GetFloat64(c, [vr("F_int"), 320].as_ptr(), 2, v.as_mut_ptr(), 9)
                }
                Op::SetInput => fmi3SetFloat64(c, &vr("V1_in"), 1, &1000.0, 1),
                Op::SetParameter => fmi3SetFloat64(c, &vr("m"), 1, &0.1, 1),
                Op::UpdateDiscrete => {
                    let (mut a, mut b, mut d, mut e, mut f, mut n) = (0, 0, 0, 0, 0, 0.0);
                    let s =
                        fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut n);
                    if s == Status::Ok && (b > 1 || f > 1) {
                        return Some(Status::Fatal);
                    }
                    self.update = Some((b == 1, f == 1, n));
                    s
                }
                Op::EnterContinuous => fmi3EnterContinuousTimeMode(c),
                Op::EnterEvent => fmi3EnterEventMode(c),
                // The start time: the model's time never passes an event in these sequences.
                Op::SetTime => fmi3SetTime(c, 0.0),
                Op::GetStates => {
                    let mut x = [0.0; 8];
                    let s = fmi3GetContinuousStates(c, x.as_mut_ptr(), 8);
                    if s == Status::Ok {
                        self.x = Some(x);
                    }
                    s
                }
                Op::SetStates => {
                    let x = self.x?;
                    fmi3SetContinuousStates(c, x.as_ptr(), 8)
                }
                Op::Derivatives => {
                    let mut d = [0.0; 8];
                    fmi3GetContinuousStateDerivatives(c, d.as_mut_ptr(), 8)
                }
                Op::SaveState => {
                    let mut h = self.saved.map_or(null_mut(), |s| s.0);
                    let s = fmi3GetFMUState(c, &mut h);
                    assert_eq!(s, Status::Ok);
                    self.saved = Some((h, self.m));
                    s
                }
                Op::RestoreState => {
                    let (h, m) = self.saved?;
                    let s = fmi3SetFMUState(c, h);
                    assert_eq!(s, Status::Ok);
                    self.m = m;
                    self.m.told = Some(false);
                    self.x = None;
                    return Some(s);
                }
                Op::SerializeRoundTrip => {
                    let (h, m) = self.saved?;
                    let mut n = 0;
                    assert_eq!(fmi3SerializedFMUStateSize(c, h, &mut n), Status::Ok);
                    let mut b = vec![0u8; n];
                    assert_eq!(fmi3SerializeFMUState(c, h, b.as_mut_ptr(), n), Status::Ok);
                    let mut h2 = null_mut();
                    let s = fmi3DeserializeFMUState(c, b.as_ptr(), n, &mut h2);
                    assert_eq!(s, Status::Ok);
                    assert_eq!(fmi3SetFMUState(c, h2), Status::Ok);
                    assert_eq!(fmi3FreeFMUState(c, &mut h2), Status::Ok);
                    self.m = m;
                    self.m.told = Some(false);
                    self.x = None;
                    *bytes = Some(Serialized {
                        bytes: b,
                        mark: m,
                        me: self.me,
                    });
                    return Some(s);
                }
                Op::SetFloat64(vrs, vals, a) => match a {
                    Arr::Some => {
                        fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len())
                    }
                    Arr::Null(n) => fmi3SetFloat64(c, null(), *n, null(), *n),
                },
                Op::GetFloat64(vrs, n, a) => match a {
                    Arr::Some => {
                        let mut out = vec![0.0; *n];
                        fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), *n)
                    }
                    Arr::Null(k) => fmi3GetFloat64(c, null(), *k, null_mut(), *k),
                },
                Op::SetScalar(ty, v, x) => match ty {
                    Ty::Int32 => fmi3SetInt32(c, v, 1, &(*x as i32), 1),
                    Ty::Int64 => fmi3SetInt64(c, v, 1, x, 1),
                    Ty::Boolean => fmi3SetBoolean(c, v, 1, &(*x as u8), 1),
                    Ty::String => {
                        let text = CString::new(format!("s{x}")).unwrap();
                        let p = if *x == 0 { null() } else { text.as_ptr() };
                        fmi3SetString(c, v, 1, &p, 1)
                    }
                },
                Op::GetScalar(ty, v) => match ty {
                    Ty::Int32 => fmi3GetInt32(c, v, 1, &mut 0, 1),
                    Ty::Int64 => fmi3GetInt64(c, v, 1, &mut 0, 1),
                    Ty::Boolean => fmi3GetBoolean(c, v, 1, &mut 0, 1),
                    Ty::String => {
                        let mut p: Fmi3String = null();
                        let s = fmi3GetString(c, v, 1, &mut p, 1);
                        if s == Status::Ok && p.is_null() {
                            return Some(Status::Fatal);
                        }
                        s
                    }
                },
                Op::NoSuchType(k, v, n) => no_such_type(c, *k, *v, *n),
                Op::StepBy(t, h) => {
                    let (mut a, mut b, mut e) = (7, 7, 7);
                    let mut l = f64::NAN;
                    let t = t.unwrap_or(self.m.t);
                    let s = fmi3DoStep(c, t, *h, 0, &mut a, &mut b, &mut e, &mut l);
                    if s == Status::Ok {
                        if a > 1 || b > 1 || e > 1 || a == 1 {
                            // Broken flags, or event handling asked of a CS instance without
                            // event mode.
                            return Some(Status::Fatal);
                        }
                        if b != 0 {
                            self.m.ended = true;
                            self.m.t = l;
                        } else {
                            self.m.t = t + h;
                        }
                    }
                    s
                }
                Op::SetTimeTo(t) => fmi3SetTime(c, *t),
                Op::SetStatesTo(x, a) => match a {
                    Arr::Some => fmi3SetContinuousStates(c, x.as_ptr(), x.len()),
                    Arr::Null(n) => fmi3SetContinuousStates(c, null(), *n),
                },
                Op::GetArray(k, n) => {
                    let mut out = vec![0.0; *n];
                    let p = out.as_mut_ptr();
                    match k % 4 {
                        0 => fmi3GetContinuousStateDerivatives(c, p, *n),
                        1 => fmi3GetEventIndicators(c, p, *n),
                        2 => fmi3GetContinuousStates(c, p, *n),
                        _ => fmi3GetNominalsOfContinuousStates(c, p, *n),
                    }
                }
                Op::Completed => {
                    let (mut e, mut t) = (7, 7);
                    let s = fmi3CompletedIntegratorStep(c, 1, &mut e, &mut t);
                    if s == Status::Ok && (e > 1 || t > 1) {
                        return Some(Status::Fatal);
                    }
                    self.enter_event_mode = Some(e == 1);
                    s
                }
                Op::Deserialize(b) => {
                    let good = bytes.as_ref();
                    let data = match (b, good) {
                        (Bytes::Good, Some(g)) => g.bytes.clone(),
                        (Bytes::Flip(bit), Some(g)) if !g.bytes.is_empty() => {
                            let mut d = g.bytes.clone();
                            let bit = bit % (d.len() * 8);
                            d[bit / 8] ^= 1 << (bit % 8);
                            d
                        }
                        (Bytes::Truncate(n), Some(g)) => {
                            g.bytes[..n % g.bytes.len().max(1)].to_vec()
                        }
                        (Bytes::Garbage(v), _) => v.clone(),
                        _ => return None,
                    };
                    let mut h = null_mut();
                    let s = fmi3DeserializeFMUState(c, data.as_ptr(), data.len(), &mut h);
                    if s != Status::Ok {
                        if !h.is_null() {
                            return Some(Status::Fatal);
                        }
                        return Some(s);
                    }
                    let g = good.expect("accepted bytes are the good ones");
                    let set = fmi3SetFMUState(c, h);
                    assert_eq!(fmi3FreeFMUState(c, &mut h), Status::Ok);
                    if set == Status::Ok {
                        self.m = g.mark;
                        self.m.told = Some(false);
                        self.x = None;
                    }
                    set
                }
                Op::NotOffered(k) => not_offered(c, *k),
                Op::DirectionalDerivative(u, k, seed) => {
                    let mut out = 0.0;
                    fmi3GetDirectionalDerivative(c, u, 1, k, 1, seed, 1, &mut out, 1)
                }
            }
        };
        Some(s)
    }
}

/// The getters (first half) and setters of the types this FMU has no variable of.
unsafe fn no_such_type(c: Fmi3Instance, k: u8, v: Option<u32>, n: usize) -> Status {
    let vr = v.unwrap_or(0);
    let (vp, nv) = match v {
        Some(_) => (&vr as *const u32, 1),
        None => (null(), 0),
    };
    // Values are never read or written: a refusal comes first, and no values with no
    // value references is fmi3OK. A buffer of nValues (at most 16) values all the same, filled
    // with a pattern that must be there after the call.
    const PATTERN: u64 = 0xa5a5_5a5a_c3c3_3c3c;
    let mut buf = [PATTERN; 16];
    let p = buf.as_mut_ptr() as *mut u8;
    let n = n.min(16);
    let mut sizes = [usize::MAX; 16];
    let s = unsafe {
        match k % NO_SUCH_TYPE_FUNCTIONS {
            0 => fmi3GetFloat32(c, vp, nv, p as *mut f32, n),
            1 => fmi3GetInt8(c, vp, nv, p as *mut i8, n),
            2 => fmi3GetUInt8(c, vp, nv, p, n),
            3 => fmi3GetInt16(c, vp, nv, p as *mut i16, n),
            4 => fmi3GetUInt16(c, vp, nv, p as *mut u16, n),
            5 => fmi3GetUInt32(c, vp, nv, p as *mut u32, n),
            6 => fmi3GetUInt64(c, vp, nv, p as *mut u64, n),
            7 => fmi3GetBinary(c, vp, nv, sizes.as_mut_ptr(), p as *mut Fmi3Binary, n),
            8 => fmi3GetClock(c, vp, nv, p),
            9 => fmi3SetFloat32(c, vp, nv, p as *const f32, n),
            10 => fmi3SetInt8(c, vp, nv, p as *const i8, n),
            11 => fmi3SetUInt8(c, vp, nv, p, n),
            12 => fmi3SetInt16(c, vp, nv, p as *const i16, n),
            13 => fmi3SetUInt16(c, vp, nv, p as *const u16, n),
            14 => fmi3SetUInt32(c, vp, nv, p as *const u32, n),
            15 => fmi3SetUInt64(c, vp, nv, p as *const u64, n),
            16 => fmi3SetBinary(c, vp, nv, sizes.as_ptr(), p as *const Fmi3Binary, n),
            _ => fmi3SetClock(c, vp, nv, p),
        }
    };
    // A getter that wrote a value (or a size) of a variable the FMU does not have: a broken
    // output argument, which the model reports as fmi3Fatal.
    if buf.iter().any(|&x| x != PATTERN) || sizes.iter().any(|&z| z != usize::MAX) {
        return Status::Fatal;
    }
    s
}

/// Functions of capabilities this FMU does not offer.
unsafe fn not_offered(c: Fmi3Instance, k: u8) -> Status {
    let mut n = 0usize;
    let mut x = [0.0f64; 4];
    let vr = 1u32;
    unsafe {
        match k % NOT_OFFERED_FUNCTIONS {
            0 => fmi3EnterConfigurationMode(c),
            1 => fmi3ExitConfigurationMode(c),
            2 => fmi3EvaluateDiscreteStates(c),
            3 => fmi3EnterStepMode(c),
            4 => fmi3GetNumberOfVariableDependencies(c, vr, &mut n),
            5 => fmi3GetIntervalDecimal(c, &vr, 1, x.as_mut_ptr(), null_mut()),
            6 => fmi3ActivateModelPartition(c, vr, 0.0),
            _ => fmi3GetAdjointDerivative(c, &vr, 1, &vr, 1, x.as_ptr(), 1, x.as_mut_ptr(), 1),
        }
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

/// The FMI 3.0 variable of value reference `v`, if any.
fn var3(v: u32) -> Option<&'static v3::Var3> {
    v3::by_vr(v)
}

/// What the arguments alone decide, in a state the table allows: Some(false) where they are
/// structurally wrong (fmi3Error whatever the values), Some(true) where the call must succeed,
/// None where the values decide (fmi3OK or fmi3Error, both checked for "nothing changed").
fn by_arguments(inst: &Inst, op: &Op) -> Option<bool> {
    let typed = |vrs: &[u32], ty: Type3| -> Option<usize> {
        vrs.iter()
            .map(|&v| var3(v).filter(|x| x.ty() == ty).map(|x| x.len()))
            .sum()
    };
    match op {
        Op::SetFloat64(vrs, vals, a) => match (a, typed(vrs, Type3::Float64)) {
            (Arr::Null(n), _) => (*n == 0).then_some(true).or(Some(false)),
            (_, Some(n)) if n == vals.len() => None,
            _ => Some(false),
        },
        Op::GetFloat64(vrs, n, a) => match (a, typed(vrs, Type3::Float64)) {
            (Arr::Null(k), _) => (*k == 0).then_some(true).or(Some(false)),
            // Reads of valid Float64 variables of a Co-Simulation instance succeed, except in
            // Initialization Mode, where the run is built from parameters that may be invalid;
            // a Model Exchange instance may answer fmi3Discard (derivatives and event
            // indicators of states beyond the mechanism).
            (_, Some(k)) if k == *n => (!inst.me && inst.m.state != S::Init).then_some(true),
            _ => Some(false),
        },
        Op::SetScalar(ty, v, x) => {
            let want = match ty {
                Ty::Int32 => Type3::Int32,
                Ty::Int64 => Type3::Int64,
                Ty::Boolean => Type3::Boolean,
                Ty::String => Type3::String,
            };
            if typed(&[*v], want).is_none() || (*ty == Ty::String && *x == 0) {
                Some(false)
            } else {
                None
            }
        }
        Op::GetScalar(ty, v) => {
            let want = match ty {
                Ty::Int32 => Type3::Int32,
                Ty::Int64 => Type3::Int64,
                Ty::Boolean => Type3::Boolean,
                Ty::String => Type3::String,
            };
            match typed(&[*v], want) {
                None => Some(false),
                Some(_) => (inst.m.state != S::Init).then_some(true),
            }
        }
        // The clock functions (8, 17) have no nValues: no value references is fmi3OK there.
        Op::NoSuchType(k, v, n) => {
            let clock = matches!(k % NO_SUCH_TYPE_FUNCTIONS, 8 | 17);
            Some(v.is_none() && (*n == 0 || clock))
        }
        Op::StepBy(t, h) => {
            let now = t.is_none_or(|t| t == inst.m.t);
            // A point within rounding of the current one may be taken as it.
            let near = t.is_none_or(|t| (t - inst.m.t).abs() <= 1e-9 * inst.m.t.abs().max(1.0));
            let valid = now && *h > 0.0 && *h <= 0.05 && !inst.m.ended;
            // Valid: fmi3OK (terminateSimulation tells the stroke end). Not positive, NaN,
            // another point, or after the end: fmi3Error.
            if valid {
                Some(true)
            } else if !near || h.is_nan() || *h <= 0.0 || inst.m.ended {
                Some(false)
            } else {
                None
            }
        }
        // From the start time on: fmi3OK, past the next time event too.
        Op::SetTimeTo(t) if t.is_finite() && *t >= 0.0 => Some(true),
        Op::SetTimeTo(_) => Some(false),
        Op::SetStatesTo(x, a) => {
            Some(matches!(a, Arr::Some) && x.len() == N_STATES && x.iter().all(|v| v.is_finite()))
        }
        Op::GetArray(k, n) => {
            let right = if k % 4 == 1 {
                N_EVENT_INDICATORS
            } else {
                N_STATES
            };
            if *n != right {
                Some(false)
            } else if k % 4 == 3 {
                Some(true)
            } else {
                None
            }
        }
        Op::DirectionalDerivative(_, _, seed) if !seed.is_finite() => Some(false),
        Op::DirectionalDerivative(..) => None,
        // fmi3OK, or fmi3Warning the first time past the next time event (checked in
        // `World::apply`, which tracks the event).
        Op::Completed => None,
        _ => Some(true),
    }
}

/// The instances of a sequence, a Co-Simulation one and a Model Exchange one, and the last
/// serialized FMU state.
pub struct World {
    pub insts: [Inst; 2],
    bytes: Option<Serialized>,
}

impl Default for World {
    fn default() -> Self {
        Self::new()
    }
}

impl World {
    pub fn new() -> World {
        World {
            insts: [Inst::new(false), Inst::new(true)],
            bytes: None,
        }
    }

    /// Runs `op` on instance `pick` (false: Co-Simulation, true: Model Exchange) and checks it
    /// against the oracle.
    pub fn apply(&mut self, pick: bool, op: &Op) -> Result<(), String> {
        let inst = &mut self.insts[pick as usize];
        let before = inst.m;
        let expect = oracle(inst.me, before.state, op);
        let fixed = (op_index(op) as usize) < FIXED_KINDS;
        // The fixed patterns on unperturbed instances are held to the table alone (the
        // proptest's oracle); everything else also to "an fmi3Error changes nothing". Not in
        // Initialization Mode: there the run is built on demand from the parameters by any
        // evaluation, refused or not, and a built run is part of the serialized state.
        let snap =
            ((!fixed || before.perturbed) && before.state != S::Init).then(|| inst.snapshot());
        let must_ok = match op {
            Op::Deserialize(b) => Some(
                matches!(b, Bytes::Good) && self.bytes.as_ref().is_some_and(|g| g.me == inst.me),
            ),
            // A step after the end of the run is refused (fmi3Terminate is due).
            Op::DoStep if before.ended => Some(false),
            _ if fixed && before.perturbed && depends_on_values(op) => None,
            _ if fixed => Some(true),
            _ => by_arguments(inst, op),
        };
        let Some(status) = inst.run(op, &mut self.bytes) else {
            return Ok(());
        };
        let what = format!("{op:?} in {:?} (me = {})", before.state, inst.me);
        if matches!(status, Status::Fatal) {
            return fail(format!("{what}: fmi3Fatal (or a broken output argument)"));
        }
        match expect {
            Some(next) => {
                match must_ok {
                    Some(true) if status != Status::Ok => {
                        return fail(format!("{what}: {status:?}, expected fmi3OK"))
                    }
                    Some(false) if status != Status::Error => {
                        return fail(format!("{what}: {status:?}, expected fmi3Error"))
                    }
                    None if matches!(op, Op::Completed) => {
                        // fmi3Warning exactly on the first completed step past the next time
                        // event (told once); either where the event is not known, within
                        // 1e-9 s of the time, or whether it was told is not known.
                        let passed = past(before.time, before.next_event);
                        let want = match (passed, before.told) {
                            (Some(false), _) => Some(false),
                            (Some(true), Some(told)) => Some(!told),
                            _ => None,
                        };
                        event_check(want.is_some());
                        let ok = match want {
                            Some(true) => status == Status::Warning,
                            Some(false) => status == Status::Ok,
                            None => matches!(status, Status::Ok | Status::Warning),
                        };
                        if !ok {
                            return fail(format!(
                                "{what}: {status:?} at time {} with the next event {:?} (told {:?})",
                                before.time, before.next_event, before.told
                            ));
                        }
                    }
                    _ => {}
                }
                // fmi3CompletedIntegratorStep asks for event mode exactly when the time has
                // passed the next time event.
                if matches!(op, Op::Completed) && matches!(status, Status::Ok | Status::Warning) {
                    let passed = past(before.time, before.next_event);
                    event_check(passed.is_some());
                    if let (Some(p), Some(e)) = (passed, inst.enter_event_mode) {
                        if p != e {
                            return fail(format!(
                                "{what}: enterEventMode = {e} at time {} with the next event {:?}",
                                before.time, before.next_event
                            ));
                        }
                    }
                }
                // The first completed step past a time event is told with fmi3Warning, and
                // accepted.
                let status = if matches!(op, Op::Completed) && status == Status::Warning {
                    Status::Ok
                } else {
                    status
                };
                let restores = matches!(
                    op,
                    Op::RestoreState | Op::SerializeRoundTrip | Op::Deserialize(_)
                );
                if status == Status::Ok && !restores {
                    inst.m.state = next;
                    match op {
                        Op::Reset | Op::EnterInit => {
                            inst.m.t = 0.0;
                            inst.m.ended = false;
                            inst.m.time = 0.0;
                            inst.m.next_event = None;
                            inst.m.told = Some(false);
                        }
                        Op::ExitInit if inst.me => {
                            inst.m.next_event = first_event(inst.c);
                            inst.m.told = Some(false);
                        }
                        Op::UpdateDiscrete => {
                            let next = match inst.update {
                                Some((false, true, next)) => Some(next),
                                _ => None,
                            };
                            if next != inst.m.next_event {
                                inst.m.told = Some(false);
                            }
                            inst.m.next_event = next;
                        }
                        Op::SetTime => {
                            inst.m.time = 0.0;
                            inst.m.told = Some(false);
                        }
                        Op::SetTimeTo(t) => {
                            inst.m.time = *t;
                            inst.m.perturbed = true;
                            match past(*t, inst.m.next_event) {
                                Some(true) => {}
                                Some(false) => inst.m.told = Some(false),
                                None => inst.m.told = None,
                            }
                        }
                        Op::Completed => match past(inst.m.time, inst.m.next_event) {
                            Some(true) => inst.m.told = Some(true),
                            Some(false) => {}
                            None => inst.m.told = None,
                        },
                        Op::SetFloat64(..) | Op::SetScalar(..) | Op::SetStatesTo(..) => {
                            inst.m.perturbed = true
                        }
                        _ => {}
                    }
                    if matches!(op, Op::Reset) {
                        inst.m.perturbed = false;
                        inst.x = None;
                    }
                }
            }
            None => {
                if status != Status::Error {
                    return fail(format!("{what}: {status:?}, expected fmi3Error"));
                }
            }
        }
        if status == Status::Error {
            if let Some(snap) = snap {
                if inst.snapshot() != snap {
                    return fail(format!("{what}: fmi3Error changed the instance"));
                }
            }
            // Nothing moved.
            if inst.m != before && !matches!(op, Op::RestoreState | Op::SerializeRoundTrip) {
                inst.m = before;
            }
        }
        Ok(())
    }
}

/// The time-event checks of accepted fmi3CompletedIntegratorStep calls (status and
/// enterEventMode): held
/// to the exact rule (the next event known and not within 1e-9 s), or to "either".
pub static EVENT_CHECKS_EXACT: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(0);
pub static EVENT_CHECKS_EITHER: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(0);

fn event_check(exact: bool) {
    let c = if exact {
        &EVENT_CHECKS_EXACT
    } else {
        &EVENT_CHECKS_EITHER
    };
    c.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// The fixed patterns whose success depends on the values set before (parameters that make
/// initialization fail, inputs that end the run at the stroke, states beyond the mechanism).
fn depends_on_values(op: &Op) -> bool {
    use Op::*;
    matches!(
        op,
        ExitInit
            | DoStep
            | GetOutput
            | SetParameter
            | UpdateDiscrete
            | GetStates
            | SetStates
            | Derivatives
    )
}

/// The kinds without arguments (the proptest's).
pub const FIXED_KINDS: usize = 18;

/// The index of `op`'s kind (the order of [`Op`]).
pub fn op_index(op: &Op) -> u8 {
    use Op::*;
    match op {
        EnterInit => 0,
        ExitInit => 1,
        DoStep => 2,
        Terminate => 3,
        Reset => 4,
        GetOutput => 5,
        SetInput => 6,
        SetParameter => 7,
        UpdateDiscrete => 8,
        EnterContinuous => 9,
        EnterEvent => 10,
        SetTime => 11,
        GetStates => 12,
        SetStates => 13,
        Derivatives => 14,
        SaveState => 15,
        RestoreState => 16,
        SerializeRoundTrip => 17,
        SetFloat64(..) => 18,
        GetFloat64(..) => 19,
        SetScalar(..) => 20,
        GetScalar(..) => 21,
        NoSuchType(..) => 22,
        StepBy(..) => 23,
        SetTimeTo(_) => 24,
        SetStatesTo(..) => 25,
        GetArray(..) => 26,
        Completed => 27,
        Deserialize(_) => 28,
        NotOffered(_) => 29,
        DirectionalDerivative(..) => 30,
    }
}

/// What a fresh, initialized instance runs: Co-Simulation, 20 steps of 1 ms; Model Exchange,
/// 20 explicit Euler steps of 0.04 ms from the first event (no event passed). Outputs and
/// states as bits.
pub fn default_run(me: bool, c: Fmi3Instance) -> Vec<u64> {
    let vrs: Vec<u32> = ["F_int", "delta", "F_int_meas", "V1"]
        .iter()
        .map(|n| by_name(n).unwrap().vr)
        .collect();
    let mut out = vec![];
    let mut y = [0.0; 4];
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            Status::Ok
        );
        assert_eq!(fmi3ExitInitializationMode(c), Status::Ok);
        if me {
            let (mut a, mut b, mut d, mut e, mut f, mut n) = (0, 0, 0, 0, 0, 0.0);
            assert_eq!(
                fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut n),
                Status::Ok
            );
            assert_eq!(fmi3EnterContinuousTimeMode(c), Status::Ok);
            let (mut x, mut dx) = ([0.0; N_STATES], [0.0; N_STATES]);
            for k in 1..=20 {
                assert_eq!(
                    fmi3GetContinuousStates(c, x.as_mut_ptr(), N_STATES),
                    Status::Ok
                );
                assert_eq!(
                    fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), N_STATES),
                    Status::Ok
                );
                for j in 0..N_STATES {
                    x[j] += 4e-5 * dx[j];
                }
                assert_eq!(fmi3SetTime(c, k as f64 * 4e-5), Status::Ok);
                assert_eq!(fmi3SetContinuousStates(c, x.as_ptr(), N_STATES), Status::Ok);
                fmi3GetFloat64(c, vrs.as_ptr(), 4, y.as_mut_ptr(), 4);
                out.extend(y.iter().chain(&x).map(|v| v.to_bits()));
            }
        } else {
            for k in 0..20 {
                let (mut a, mut b, mut e, mut l) = (0, 0, 0, 0.0);
                assert_eq!(
                    fmi3DoStep(c, k as f64 * 1e-3, 1e-3, 0, &mut a, &mut b, &mut e, &mut l),
                    Status::Ok
                );
                fmi3GetFloat64(c, vrs.as_ptr(), 4, y.as_mut_ptr(), 4);
                out.extend(y.iter().map(|v| v.to_bits()));
            }
        }
    }
    out
}

/// What fresh instances of both interfaces run ([`default_run`]).
pub struct References {
    pub cs: Vec<u64>,
    pub me: Vec<u64>,
}

impl Default for References {
    fn default() -> Self {
        Self::new()
    }
}

impl References {
    pub fn new() -> References {
        let cs = default_run(false, Inst::new(false).c);
        let me = default_run(true, Inst::new(true).c);
        References { cs, me }
    }
}

/// Model Exchange times set before, at and past the next time event, through an FMU state
/// and without the first event update (initialization took the samples at the start, the next
/// event is at 1 ms): the sequence of the proptest
/// `set_time_and_completed_integrator_step_follow_the_next_time_event` and of the fuzz seed
/// `fmi3_call_sequence/time_events`, written once here.
pub fn time_events_sequence() -> Vec<(bool, Op)> {
    use Op::*;
    [
        EnterInit,
        ExitInit,
        EnterContinuous,
        SetTimeTo(4e-4),
        Completed,
        SetTimeTo(5e-4),
        Reset,
        EnterInit,
        ExitInit,
        UpdateDiscrete,
        EnterContinuous,
        SetTimeTo(4e-4),
        Completed,
        SaveState,
        SetTimeTo(1e-3),
        Completed,
        SetTimeTo(1.5e-3),
        Completed,
        Completed,
        SetTimeTo(1.7e-3),
        RestoreState,
        SetTimeTo(1.2e-3),
        Completed,
        SetTimeTo(1e-3),
        EnterEvent,
        UpdateDiscrete,
        EnterContinuous,
        SetTimeTo(1.5e-3),
        Completed,
        SetTimeTo(2.5e-3),
        Completed,
    ]
    .into_iter()
    .map(|o| (true, o))
    .collect()
}

/// Applies `ops` to a fresh [`World`]; then, with `reference`, checks that every instance,
/// once reset, runs as a fresh one; and that no FMU-state handle outlives its instance. The
/// process must run one sequence at a time.
pub fn run_sequence(ops: &[(bool, Op)], reference: Option<&References>) -> Result<(), String> {
    {
        let mut w = World::new();
        for (pick, op) in ops {
            w.apply(*pick, op)?;
        }
        if let Some(r) = reference {
            for inst in &w.insts {
                if unsafe { fmi3Reset(inst.c) } != Status::Ok {
                    return fail("fmi3Reset at the end refused".into());
                }
                let expected = if inst.me { &r.me } else { &r.cs };
                if &default_run(inst.me, inst.c) != expected {
                    return fail(format!(
                        "a reset instance (me = {}) runs differently from a fresh one",
                        inst.me
                    ));
                }
            }
        }
    }
    if Handles::live() != 0 {
        return fail("state handles left behind".into());
    }
    Ok(())
}
