//! The state-machine model of the FMI 2.0 Co-Simulation C API, shared by the random
//! call-sequence test (`tests/call_sequences.rs`, proptest) and the call-sequence fuzz target
//! (`fuzz/fuzz_targets/call_sequence.rs`, libFuzzer): one oracle, two generators.
//!
//! Co-Simulation and Model Exchange instances side by side (Model Exchange calls also go to
//! Co-Simulation instances, where each is an error). An [`Op`] is one C-API call with its arguments (value references valid or raw, values
//! including NaN, Inf and huge numbers, NULL arrays with huge counts, step sizes, FMU-state
//! slots, serialized bytes good or corrupted). [`apply`] makes the call and checks it against
//! the standard's state machines (the crate's CS table of section 4.2.4, and the ME table of
//! section 3.2.3 written here independently, [`me_allowed`]), which the model tracks per instance: no crash, no fmi2Fatal, fmi2Error in every forbidden state,
//! and the state moves as the standard says. [`run_sequence`] applies a whole sequence, then
//! resets each instance, which must run bit-identically to a fresh one, and checks that no
//! FMU-state handle outlives its instance.
//!
//! The including crate must also include `tests/common/mod.rs` as `crate::common`.
#![allow(dead_code)]

use crate::common::{self, Fmu};
use de_actuator::controller_fmu::variables::VARIABLES as CONTROLLER_VARIABLES;
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::states::{Func, State};
use de_actuator::fmi2::types::*;
use de_actuator::fmu_state;
use de_actuator::model_description;
use de_actuator::model_description::controller as controller_description;
use de_actuator::sim::{N_EVENT_INDICATORS, N_STATES};
use de_actuator::variables::{vr, Kind, VARIABLES};
use std::ffi::{c_char, CString};
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `prop_assert!` without proptest: a failed check returns its message as the error.
macro_rules! ensure {
    ($cond:expr) => {
        if !$cond {
            return Err(format!("assertion failed: {}", stringify!($cond)));
        }
    };
    ($cond:expr, $($fmt:tt)+) => {
        if !$cond {
            return Err(format!("assertion failed: {}: {}", stringify!($cond), format!($($fmt)+)));
        }
    };
}

/// `prop_assert_eq!` without proptest.
macro_rules! ensure_eq {
    ($a:expr, $b:expr) => {{
        let (a, b) = (&$a, &$b);
        if a != b {
            return Err(format!(
                "assertion failed: `{} == {}`: left {:?}, right {:?}",
                stringify!($a), stringify!($b), a, b
            ));
        }
    }};
    ($a:expr, $b:expr, $($fmt:tt)+) => {{
        let (a, b) = (&$a, &$b);
        if a != b {
            return Err(format!(
                "assertion failed: `{} == {}`: left {:?}, right {:?}: {}",
                stringify!($a), stringify!($b), a, b, format!($($fmt)+)
            ));
        }
    }};
}

pub static CALLS: AtomicUsize = AtomicUsize::new(0);

/// The time-event checks of accepted fmi2SetTime and fmi2CompletedIntegratorStep calls: held
/// to the exact rule (the next event known and not within 1e-9 s), or to "either".
pub static EVENT_CHECKS_EXACT: AtomicUsize = AtomicUsize::new(0);
pub static EVENT_CHECKS_EITHER: AtomicUsize = AtomicUsize::new(0);

/// Counts one time-event check, exact or not.
fn event_check(exact: bool) {
    if exact {
        EVENT_CHECKS_EXACT.fetch_add(1, Ordering::Relaxed);
    } else {
        EVENT_CHECKS_EITHER.fetch_add(1, Ordering::Relaxed);
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Vr {
    Valid(usize),
    Raw(u32),
}

impl Vr {
    /// The value reference, for an instance of the plant or (`ctl`) of DEController, whose
    /// own table `Valid` indexes.
    fn get(self, ctl: bool) -> u32 {
        let table = if ctl { CONTROLLER_VARIABLES } else { VARIABLES };
        match self {
            Vr::Valid(i) => table[i % table.len()].vr,
            Vr::Raw(v) => v,
        }
    }
}

/// Instantiate variants of DEController (the plant's are 0-7): Co-Simulation, Model Exchange
/// (refused: the controller has no such interface), Co-Simulation with loggingOn.
pub const CONTROLLER_CS: u8 = 8;
pub const CONTROLLER_ME: u8 = 9;
pub const CONTROLLER_LOGGING: u8 = 10;

/// A count with NULL or valid arrays: `Null(n)` passes NULL with n (possibly huge).
#[derive(Clone, Copy, Debug)]
pub enum Arr {
    Some,
    Null(usize),
}

#[derive(Clone, Debug)]
pub enum Bytes {
    Good,
    Flip(usize),
    Truncate(usize),
    Garbage(Vec<u8>),
    Empty,
}

#[derive(Clone, Debug)]
pub enum Op {
    Instantiate(usize, u8),
    Free(usize),
    Setup(usize, f64),
    EnterInit(usize),
    ExitInit(usize),
    Terminate(usize),
    Reset(usize),
    SetReal(usize, Vec<(Vr, f64)>, Arr),
    SetInteger(usize, Vr, i32),
    SetBoolean(usize, Vr, i32),
    SetString(usize, Vr, bool),
    GetReal(usize, Vec<Vr>, Arr),
    GetInteger(usize, Vr),
    GetBoolean(usize, Vr),
    GetString(usize, Vr),
    DoStep(usize, Option<f64>, f64),
    CancelStep(usize),
    Status(usize, i32),
    InputDerivative(usize, Vr, i32, f64),
    OutputDerivative(usize, Vr, i32),
    GetState(usize, usize),
    SetState(usize, usize),
    FreeState(usize, usize),
    Serialize(usize, usize, bool),
    Deserialize(usize, Bytes),
    DebugLogging(usize, bool, u8),
    // Model Exchange.
    EnterEventMode(usize),
    NewDiscreteStates(usize),
    EnterContinuousTimeMode(usize),
    CompletedIntegratorStep(usize),
    SetTime(usize, f64),
    SetContinuousStates(usize, Vec<f64>, Arr),
    GetDerivatives(usize, usize),
    GetEventIndicators(usize, usize),
    GetContinuousStates(usize, usize),
    GetNominals(usize, usize),
    DirectionalDerivative(usize, Vr, Vr, f64),
}

/// The Model Exchange state machine of FMI 2.0 section 3.2.3, written here from the
/// specification, independently of the crate's table: the states in which `f` may be called.
pub fn me_allowed(f: Func, s: State) -> bool {
    use State::*;
    let alive = matches!(
        s,
        Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error
    );
    let getters = matches!(
        s,
        InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error
    );
    match f {
        Func::SetDebugLogging | Func::Reset => alive,
        Func::FreeInstance => true,
        Func::SetupExperiment | Func::EnterInitializationMode => s == Instantiated,
        Func::ExitInitializationMode => s == InitializationMode,
        Func::Terminate | Func::EnterEventMode | Func::SetTime => {
            matches!(s, EventMode | ContinuousTimeMode)
        }
        Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => getters,
        Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => matches!(
            s,
            Instantiated | InitializationMode | EventMode | ContinuousTimeMode
        ),
        Func::GetFmuState
        | Func::SetFmuState
        | Func::FreeFmuState
        | Func::SerializedFmuStateSize
        | Func::SerializeFmuState
        | Func::DeSerializeFmuState => alive,
        Func::GetDirectionalDerivative | Func::GetEventIndicators | Func::GetContinuousStates => {
            getters
        }
        Func::NewDiscreteStates | Func::EnterContinuousTimeMode => s == EventMode,
        Func::CompletedIntegratorStep | Func::SetContinuousStates => s == ContinuousTimeMode,
        Func::GetDerivatives => matches!(s, EventMode | ContinuousTimeMode | Terminated | Error),
        Func::GetNominalsOfContinuousStates => matches!(
            s,
            Instantiated | EventMode | ContinuousTimeMode | Terminated | Error
        ),
        // Co-Simulation only.
        Func::SetRealInputDerivatives
        | Func::GetRealOutputDerivatives
        | Func::DoStep
        | Func::CancelStep
        | Func::GetStatus
        | Func::GetRealStatus
        | Func::GetIntegerStatus
        | Func::GetBooleanStatus
        | Func::GetStringStatus => false,
    }
}

/// An instance slot: the component and what the standard says its state is.
pub struct Inst {
    c: Fmi2Component,
    _log: Box<common::Log>,
    _cb: Box<CallbackFunctions>,
    state: State,
    t: f64,
    t0: f64,
    /// A Model Exchange instance.
    me: bool,
    /// The next time event of a Model Exchange instance, tracked across every operation:
    /// None before the run (a new instance, Reset, initialization); after
    /// ExitInitializationMode the first sample or tick after the start ([`first_event`]);
    /// then as each event update gives it (None once an update ends the run); and as a
    /// restored FMU state holds it. Nothing else moves it: values, states and the time set
    /// by the importer leave the clocks where they are, and an operation on one instance
    /// never changes the other's.
    next_event: Option<f64>,
    /// Whether fmi2CompletedIntegratorStep has warned about the passed next time event
    /// (None: not known, the time came within 1e-9 s of it): false on a new instance, Reset,
    /// ExitInitializationMode, a restored FMU state, a new next event, and a time set before
    /// the event; true after a completed step past it.
    told: Option<bool>,
    /// A DEController instance.
    ctl: bool,
}

/// A state handle slot: the handle (live or stale) and the call state and time it holds.
#[derive(Clone, Copy)]
pub struct Handle {
    p: Fmi2FmuState,
    live: bool,
    owner: usize,
    state: State,
    t: f64,
    t0: f64,
    me: bool,
    ctl: bool,
    /// The next time event when the state was got.
    next_event: Option<f64>,
}

pub struct World {
    inst: [Option<Inst>; 2],
    handles: [Option<Handle>; 4],
    bytes: Option<(Vec<u8>, Handle)>,
}

impl Drop for World {
    /// A failing case must not leave instances (and their states) to the next one.
    fn drop(&mut self) {
        for x in self.inst.iter_mut() {
            if let Some(x) = x.take() {
                unsafe { fmi2FreeInstance(x.c) };
            }
        }
    }
}

/// A new handle may reuse the address of a freed one: stale copies of that address now name the
/// new state (memory-safe, but no longer detectable as stale), so the model forgets them.
pub fn forget_aliases(w: &mut World, p: Fmi2FmuState) {
    for h in w.handles.iter_mut() {
        if h.is_some_and(|h| h.p == p && !h.live) {
            *h = None;
        }
    }
}

pub fn check(status: Status, allowed: bool, what: &str) -> Result<Status, String> {
    CALLS.fetch_add(1, Ordering::Relaxed);
    ensure!(
        !matches!(status, Status::Fatal | Status::Pending),
        "{what}: {status:?}"
    );
    if !allowed {
        ensure_eq!(status, Status::Error, "{} in a forbidden state", what);
    }
    Ok(status)
}

pub fn comp(w: &World, i: usize) -> Fmi2Component {
    w.inst[i].as_ref().map_or(ptr::null_mut(), |x| x.c)
}

pub fn allowed(w: &World, i: usize, f: Func) -> bool {
    w.inst[i].as_ref().is_some_and(|x| {
        if x.me {
            me_allowed(f, x.state)
        } else {
            f.allowed_in(x.state)
        }
    })
}

pub fn is_me(w: &World, i: usize) -> bool {
    w.inst[i].as_ref().is_some_and(|x| x.me)
}

pub fn is_ctl(w: &World, i: usize) -> bool {
    w.inst[i].as_ref().is_some_and(|x| x.ctl)
}

/// Whether a state of this kind (interface and model) may be restored into instance `i`.
fn same_kind(w: &World, i: usize, me: bool, ctl: bool) -> bool {
    w.inst[i]
        .as_ref()
        .is_some_and(|x| x.me == me && x.ctl == ctl)
}

/// The values oracle of a DEController instance: the voltage commands are finite, within
/// [0, V_max] (eq 18, clamped), and a saturation flag is set only at V_max.
fn check_commands(c: Fmi2Component) -> Result<(), String> {
    let vrs = [vr::V1_CMD, vr::V2_CMD, vr::V_MAX];
    let mut y = [f64::NAN; 3];
    let s = unsafe { fmi2GetReal(c, vrs.as_ptr(), 3, y.as_mut_ptr()) };
    if s != Status::Ok {
        return Ok(());
    }
    let mut sat = [0; 2];
    let bvrs = [vr::V1_SATURATED, vr::V2_SATURATED];
    let sb = unsafe { fmi2GetBoolean(c, bvrs.as_ptr(), 2, sat.as_mut_ptr()) };
    ensure_eq!(sb, Status::Ok, "saturation flags of the controller");
    for j in 0..2 {
        ensure!(
            y[j].is_finite() && y[j] >= 0.0 && y[j] <= y[2],
            "V{}_cmd = {} outside [0, V_max = {}]",
            j + 1,
            y[j],
            y[2]
        );
        ensure!(
            sat[j] == 0 || y[j] == y[2],
            "V{}_saturated with V{}_cmd = {} below V_max = {}",
            j + 1,
            j + 1,
            y[j],
            y[2]
        );
    }
    Ok(())
}

pub fn apply(w: &mut World, op: &Op) -> Result<(), String> {
    apply_op(w, op)
}

/// The first time event of a run that starts at `t0`: initialization takes the samples and
/// ticks due at the start, so the next is one period on, the shorter of sensor.Ts and
/// controller.Ts (as set by the sequence, read back). None if they cannot be read.
fn first_event(c: Fmi2Component, t0: f64) -> Option<f64> {
    let vrs = [vr::SENSOR_TS, vr::CONTROLLER_TS];
    let mut ts = [f64::NAN; 2];
    let s = unsafe { fmi2GetReal(c, vrs.as_ptr(), 2, ts.as_mut_ptr()) };
    (s == Status::Ok).then(|| t0 + ts[0].min(ts[1]))
}

/// Whether time `t` lies past the time event `next` (None when unknown or too close to
/// call: within 1e-9 s).
fn past(t: f64, next: Option<f64>) -> Option<bool> {
    let te = next?;
    ((t - te).abs() > 1e-9).then_some(t > te)
}

fn apply_op(w: &mut World, op: &Op) -> Result<(), String> {
    match *op {
        Op::Instantiate(i, variant) => {
            if let Some(x) = w.inst[i].take() {
                unsafe { fmi2FreeInstance(x.c) };
                for h in w.handles.iter_mut().flatten() {
                    if h.owner == i {
                        h.live = false;
                    }
                }
            }
            let ctl = variant >= CONTROLLER_CS;
            let guid = match variant {
                0 => "{bad}",
                _ if ctl => controller_description::guid(),
                _ => model_description::guid(),
            };
            let me = matches!(variant, 3 | 4);
            let ty = if variant == 1 {
                5 // neither fmi2ModelExchange nor fmi2CoSimulation
            } else if me || variant == CONTROLLER_ME {
                FMI2_MODEL_EXCHANGE
            } else {
                FMI2_CO_SIMULATION
            };
            let logging = variant == 2 || variant == CONTROLLER_LOGGING;
            let (c, log, cb) = Fmu::instantiate_with(guid, ty, logging);
            CALLS.fetch_add(1, Ordering::Relaxed);
            if variant <= 1 || variant == CONTROLLER_ME {
                ensure!(c.is_null());
            } else {
                ensure!(!c.is_null());
                w.inst[i] = Some(Inst {
                    c,
                    _log: log,
                    _cb: cb,
                    state: State::Instantiated,
                    t: 0.0,
                    t0: 0.0,
                    me,
                    next_event: None,
                    told: Some(false),
                    ctl,
                });
            }
        }
        Op::Free(i) => {
            if let Some(x) = w.inst[i].take() {
                unsafe { fmi2FreeInstance(x.c) };
                // Its states went with it.
                for h in w.handles.iter_mut().flatten() {
                    if h.owner == i {
                        h.live = false;
                    }
                }
            } else {
                unsafe { fmi2FreeInstance(ptr::null_mut()) };
            }
            CALLS.fetch_add(1, Ordering::Relaxed);
        }
        Op::Setup(i, t0) => {
            let ok = allowed(w, i, Func::SetupExperiment);
            let s = check(
                unsafe { fmi2SetupExperiment(comp(w, i), 0, 0.0, t0, 0, 0.0) },
                ok,
                "setup",
            )?;
            if ok {
                ensure_eq!(s == Status::Ok, t0.abs() <= 1e9);
            }
            if s == Status::Ok {
                w.inst[i].as_mut().unwrap().t0 = t0;
            }
        }
        Op::EnterInit(i) => {
            let ok = allowed(w, i, Func::EnterInitializationMode);
            let s = check(
                unsafe { fmi2EnterInitializationMode(comp(w, i)) },
                ok,
                "enter",
            )?;
            if ok {
                ensure_eq!(s, Status::Ok);
                let x = w.inst[i].as_mut().unwrap();
                x.state = State::InitializationMode;
                x.next_event = None;
            }
        }
        Op::ExitInit(i) => {
            let ok = allowed(w, i, Func::ExitInitializationMode);
            let s = check(
                unsafe { fmi2ExitInitializationMode(comp(w, i)) },
                ok,
                "exit",
            )?;
            if s == Status::Ok {
                let c = comp(w, i);
                let x = w.inst[i].as_mut().unwrap();
                x.state = if x.me {
                    State::EventMode
                } else {
                    State::StepComplete
                };
                x.t = x.t0;
                x.next_event = if x.me { first_event(c, x.t0) } else { None };
                x.told = Some(false);
            }
        }
        Op::Terminate(i) => {
            let ok = allowed(w, i, Func::Terminate);
            let s = check(unsafe { fmi2Terminate(comp(w, i)) }, ok, "terminate")?;
            if ok {
                ensure_eq!(s, Status::Ok);
                w.inst[i].as_mut().unwrap().state = State::Terminated;
            }
        }
        Op::Reset(i) => {
            let ok = allowed(w, i, Func::Reset);
            let s = check(unsafe { fmi2Reset(comp(w, i)) }, ok, "reset")?;
            if ok {
                ensure_eq!(s, Status::Ok);
                let x = w.inst[i].as_mut().unwrap();
                x.state = State::Instantiated;
                x.t0 = 0.0;
                x.next_event = None;
                x.told = Some(false);
            }
        }
        Op::SetReal(i, ref vals, a) => {
            let vrs: Vec<u32> = vals.iter().map(|v| v.0.get(is_ctl(w, i))).collect();
            let xs: Vec<f64> = vals.iter().map(|v| v.1).collect();
            let s = match a {
                Arr::Some => unsafe {
                    fmi2SetReal(comp(w, i), vrs.as_ptr(), vrs.len(), xs.as_ptr())
                },
                Arr::Null(n) => unsafe { fmi2SetReal(comp(w, i), ptr::null(), n, ptr::null()) },
            };
            let ok = allowed(w, i, Func::SetReal);
            check(s, ok, "setReal")?;
            if matches!(a, Arr::Null(_)) {
                ensure_eq!(s, Status::Error);
            }
        }
        Op::SetInteger(i, v, x) => {
            let vr = v.get(is_ctl(w, i));
            let ok = allowed(w, i, Func::SetInteger);
            check(
                unsafe { fmi2SetInteger(comp(w, i), &vr, 1, &x) },
                ok,
                "setInteger",
            )?;
        }
        Op::SetBoolean(i, v, x) => {
            let vr = v.get(is_ctl(w, i));
            let ok = allowed(w, i, Func::SetBoolean);
            check(
                unsafe { fmi2SetBoolean(comp(w, i), &vr, 1, &x) },
                ok,
                "setBoolean",
            )?;
        }
        Op::SetString(i, v, null) => {
            let vr = v.get(is_ctl(w, i));
            let text = CString::new("fuzz").unwrap();
            let p: Fmi2String = if null { ptr::null() } else { text.as_ptr() };
            let ok = allowed(w, i, Func::SetString);
            let s = check(
                unsafe { fmi2SetString(comp(w, i), &vr, 1, &p) },
                ok,
                "setString",
            )?;
            if null {
                ensure_eq!(s, Status::Error);
            }
        }
        Op::GetReal(i, ref vrs, a) => {
            let vrs: Vec<u32> = vrs.iter().map(|v| v.get(is_ctl(w, i))).collect();
            let mut out = vec![0.0; vrs.len()];
            let s = match a {
                Arr::Some => unsafe {
                    fmi2GetReal(comp(w, i), vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                },
                Arr::Null(n) => unsafe { fmi2GetReal(comp(w, i), ptr::null(), n, ptr::null_mut()) },
            };
            let ok = allowed(w, i, Func::GetReal);
            check(s, ok, "getReal")?;
            let by_vr = if is_ctl(w, i) {
                de_actuator::controller_fmu::variables::by_vr
            } else {
                de_actuator::variables::by_vr
            };
            let all_real = vrs
                .iter()
                .all(|&v| by_vr(v).is_some_and(|x| matches!(x.kind, Kind::Real { .. })));
            if ok && matches!(a, Arr::Some) && all_real {
                // Valid reads succeed, except in initialization mode with invalid parameters,
                // and in Model Exchange at states the importer set whose outputs overflow
                // (1e160 V: F_em = k x V^2, eq 2), a Discard that names the output
                // (docs/fuzzing.md, findings 12 and 18). With the messages silenced, the
                // model asks again with logStatusDiscard on (a refused read changes nothing
                // the importer can see) and turns it off again.
                let init = w.inst[i].as_ref().unwrap().state == State::InitializationMode;
                let me = w.inst[i].as_ref().is_some_and(|x| x.me);
                let overflow = s == Status::Discard && me && {
                    let said = |w: &World| {
                        w.inst[i].as_ref().is_some_and(|x| {
                            x._log.lock().unwrap().last().is_some_and(|m| {
                                m.2.contains("cannot be evaluated at these states")
                                    && m.2.contains("is not finite there")
                            })
                        })
                    };
                    said(w) || {
                        let discards = [c"logStatusDiscard".as_ptr()];
                        let c = comp(w, i);
                        let mut again = vec![0.0; vrs.len()];
                        unsafe {
                            fmi2SetDebugLogging(c, 1, 1, discards.as_ptr());
                            fmi2GetReal(c, vrs.as_ptr(), vrs.len(), again.as_mut_ptr());
                            fmi2SetDebugLogging(c, 0, 1, discards.as_ptr());
                        }
                        said(w)
                    }
                };
                ensure!(
                    s == Status::Ok || init || overflow,
                    "getReal of valid Reals: {:?}",
                    s
                );
            }
            if matches!(a, Arr::Null(_)) {
                ensure_eq!(s, Status::Error);
            }
            if s == Status::Ok && is_ctl(w, i) {
                check_commands(comp(w, i))?;
            }
        }
        Op::GetInteger(i, v) => {
            let vr = v.get(is_ctl(w, i));
            let mut x = 0;
            let ok = allowed(w, i, Func::GetInteger);
            check(
                unsafe { fmi2GetInteger(comp(w, i), &vr, 1, &mut x) },
                ok,
                "getInteger",
            )?;
        }
        Op::GetBoolean(i, v) => {
            let vr = v.get(is_ctl(w, i));
            let mut x = 0;
            let ok = allowed(w, i, Func::GetBoolean);
            check(
                unsafe { fmi2GetBoolean(comp(w, i), &vr, 1, &mut x) },
                ok,
                "getBoolean",
            )?;
        }
        Op::GetString(i, v) => {
            let vr = v.get(is_ctl(w, i));
            let mut x: Fmi2String = ptr::null();
            let ok = allowed(w, i, Func::GetString);
            let s = check(
                unsafe { fmi2GetString(comp(w, i), &vr, 1, &mut x) },
                ok,
                "getString",
            )?;
            if s == Status::Ok {
                ensure!(!x.is_null());
            }
        }
        Op::DoStep(i, t, h) => {
            let now = w.inst[i].as_ref().map_or(0.0, |x| x.t);
            let t = t.unwrap_or(now);
            let ok = allowed(w, i, Func::DoStep);
            let s = check(unsafe { fmi2DoStep(comp(w, i), t, h, 1) }, ok, "doStep")?;
            let valid = t == now && h > 0.0 && h <= 0.05;
            // DEController refuses a step whose estimate would not be finite (huge held
            // measurements, docs/fuzzing.md finding 11), changing nothing.
            let not_finite = s == Status::Error
                && is_ctl(w, i)
                && w.inst[i].as_ref().is_some_and(|x| {
                    x._log.lock().unwrap().last().is_some_and(|m| {
                        m.2.contains("would not be finite") && m.2.contains("nothing was changed")
                    })
                });
            if ok && valid && !not_finite {
                ensure!(
                    matches!(s, Status::Ok | Status::Discard),
                    "valid doStep: {:?}",
                    s
                );
            }
            if ok && (h <= 0.0 || h.is_nan()) {
                ensure_eq!(s, Status::Error);
            }
            let c = comp(w, i);
            if let Some(x) = w.inst[i].as_mut() {
                match s {
                    Status::Ok => x.t = t + h,
                    Status::Discard => {
                        x.state = State::StepFailed;
                        let mut last = 0.0;
                        unsafe { fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) };
                        x.t = last;
                    }
                    _ => {}
                }
            }
        }
        Op::CancelStep(i) => {
            let ok = allowed(w, i, Func::CancelStep);
            check(unsafe { fmi2CancelStep(comp(w, i)) }, ok, "cancelStep")?;
        }
        Op::Status(i, kind) => {
            let c = comp(w, i);
            let ok = allowed(w, i, Func::GetStatus);
            let mut st = 0;
            let mut r = 0.0;
            let mut b = 0;
            let mut n = 0;
            let mut s: Fmi2String = ptr::null();
            check(unsafe { fmi2GetStatus(c, kind, &mut st) }, ok, "getStatus")?;
            check(
                unsafe { fmi2GetRealStatus(c, kind, &mut r) },
                ok,
                "getRealStatus",
            )?;
            check(
                unsafe { fmi2GetBooleanStatus(c, kind, &mut b) },
                ok,
                "getBooleanStatus",
            )?;
            check(
                unsafe { fmi2GetIntegerStatus(c, kind, &mut n) },
                ok,
                "getIntegerStatus",
            )?;
            check(
                unsafe { fmi2GetStringStatus(c, kind, &mut s) },
                ok,
                "getStringStatus",
            )?;
            check(
                unsafe { fmi2GetRealStatus(c, kind, ptr::null_mut()) },
                false,
                "getRealStatus NULL",
            )?;
        }
        Op::InputDerivative(i, v, order, x) => {
            let vr = v.get(is_ctl(w, i));
            let ok = allowed(w, i, Func::SetRealInputDerivatives);
            check(
                unsafe { fmi2SetRealInputDerivatives(comp(w, i), &vr, 1, &order, &x) },
                ok,
                "setRealInputDerivatives",
            )?;
        }
        Op::OutputDerivative(i, v, order) => {
            let vr = v.get(is_ctl(w, i));
            // A sentinel no refused call may overwrite (0.0 is the rate of a sampled output).
            let mut x = 7.0;
            let ok = allowed(w, i, Func::GetRealOutputDerivatives);
            let s = check(
                unsafe { fmi2GetRealOutputDerivatives(comp(w, i), &vr, 1, &order, &mut x) },
                ok,
                "getRealOutputDerivatives",
            )?;
            // A rate is answered only when it is finite; a refusal writes nothing.
            ensure!(
                s != Status::Ok || x.is_finite(),
                "getRealOutputDerivatives of {vr}: OK with {x}"
            );
            ensure!(
                s == Status::Ok || x == 7.0,
                "getRealOutputDerivatives of {vr}: {s:?}, and {x} written"
            );
        }
        Op::GetState(i, k) => {
            let ok = allowed(w, i, Func::GetFmuState);
            // Into the slot's handle (overwrite) if live, else a new one. A state belongs to
            // the instance that created it: another instance may not overwrite it.
            let (mut p, foreign) = match w.handles[k] {
                Some(h) if h.live => (h.p, h.owner != i),
                _ => (ptr::null_mut(), false),
            };
            let reuse = !p.is_null();
            // A handle of the other model (plant or DEController) is always another
            // instance's, so the ownership rule refuses it first.
            let s = check(
                unsafe { fmi2GetFMUstate(comp(w, i), &mut p) },
                ok,
                "getFMUstate",
            )?;
            if ok && foreign {
                ensure_eq!(
                    s,
                    Status::Error,
                    "getFMUstate into another instance's state"
                );
                ensure!(
                    p == w.handles[k].unwrap().p,
                    "the foreign handle was replaced"
                );
            } else if ok {
                ensure_eq!(s, Status::Ok);
                let owner = if reuse {
                    w.handles[k].unwrap().owner
                } else {
                    i
                };
                if !reuse {
                    if let Some(old) = w.handles[k] {
                        ensure!(!old.live);
                    }
                    forget_aliases(w, p);
                }
                let x = w.inst[i].as_ref().unwrap();
                w.handles[k] = Some(Handle {
                    p,
                    live: true,
                    owner,
                    state: x.state,
                    t: x.t,
                    t0: x.t0,
                    me: x.me,
                    ctl: x.ctl,
                    next_event: x.next_event,
                });
            }
        }
        Op::SetState(i, k) => {
            let h = w.handles[k];
            let p = h.map_or(ptr::null_mut(), |h| h.p);
            let ok = allowed(w, i, Func::SetFmuState);
            let s = check(unsafe { fmi2SetFMUstate(comp(w, i), p) }, ok, "setFMUstate")?;
            match h {
                Some(h) if ok && h.live && same_kind(w, i, h.me, h.ctl) => {
                    ensure_eq!(s, Status::Ok);
                    let x = w.inst[i].as_mut().unwrap();
                    x.state = h.state;
                    x.t = h.t;
                    x.t0 = h.t0;
                    x.next_event = h.next_event;
                    x.told = Some(false);
                }
                _ => ensure_eq!(s, Status::Error),
            }
        }
        Op::FreeState(i, k) => {
            let h = w.handles[k];
            let mut p = h.map_or(ptr::null_mut(), |h| h.p);
            let ok = allowed(w, i, Func::FreeFmuState);
            let s = check(
                unsafe { fmi2FreeFMUstate(comp(w, i), &mut p) },
                ok,
                "freeFMUstate",
            )?;
            if let Some(mut hh) = h {
                if ok && hh.live && hh.owner == i {
                    ensure_eq!(s, Status::Ok);
                    ensure!(p.is_null());
                    hh.live = false;
                    w.handles[k] = Some(hh);
                } else if ok {
                    ensure_eq!(s, Status::Error, "stale or foreign free");
                }
            }
        }
        Op::Serialize(i, k, small) => {
            let h = w.handles[k];
            let p = h.map_or(ptr::null_mut(), |h| h.p);
            let c = comp(w, i);
            let ok = allowed(w, i, Func::SerializedFmuStateSize);
            let mut n = 0usize;
            let s = check(
                unsafe { fmi2SerializedFMUstateSize(c, p, &mut n) },
                ok,
                "stateSize",
            )?;
            if s == Status::Ok {
                let hh = h.unwrap();
                ensure!(hh.live);
                let size = if small { n / 2 } else { n };
                let mut buf = vec![0u8; size];
                let s2 = check(
                    unsafe { fmi2SerializeFMUstate(c, p, buf.as_mut_ptr() as *mut c_char, size) },
                    ok,
                    "serialize",
                )?;
                ensure_eq!(s2 == Status::Ok, !small);
                if !small {
                    w.bytes = Some((buf, hh));
                }
            } else if let Some(hh) = h {
                // Both models serialize their states (canSerializeFMUstate = true): a live
                // state of the instance's own model must serialize; one of the other model
                // may be refused.
                ensure!(
                    !ok || !hh.live || hh.ctl != is_ctl(w, i),
                    "stateSize refused for a live state of the same model"
                );
            }
        }
        Op::Deserialize(i, ref b) => {
            let good = w.bytes.clone();
            let data = match (b, &good) {
                (Bytes::Good, Some(g)) => g.0.clone(),
                (Bytes::Flip(bit), Some(g)) if !g.0.is_empty() => {
                    let mut d = g.0.clone();
                    let bit = bit % (d.len() * 8);
                    d[bit / 8] ^= 1 << (bit % 8);
                    d
                }
                (Bytes::Truncate(n), Some(g)) => g.0[..n % g.0.len().max(1)].to_vec(),
                (Bytes::Garbage(v), _) => v.clone(),
                _ => vec![],
            };
            let expect_ok = matches!(b, Bytes::Good)
                && good
                    .as_ref()
                    .is_some_and(|g| same_kind(w, i, g.1.me, g.1.ctl));
            let ok = allowed(w, i, Func::DeSerializeFmuState);
            let mut p: Fmi2FmuState = ptr::null_mut();
            let s = check(
                unsafe {
                    fmi2DeSerializeFMUstate(
                        comp(w, i),
                        data.as_ptr() as *const c_char,
                        data.len(),
                        &mut p,
                    )
                },
                ok,
                "deserialize",
            )?;
            if ok {
                ensure_eq!(s == Status::Ok, expect_ok, "deserialize {:?}", b);
            }
            if s == Status::Ok {
                let g = good.unwrap();
                // Into a free slot, else free what it replaces first.
                forget_aliases(w, p);
                let k = w
                    .handles
                    .iter()
                    .position(|h| h.is_none_or(|h| !h.live))
                    .unwrap_or(0);
                if let Some(old) = w.handles[k] {
                    if old.live {
                        let mut q = old.p;
                        let owner_c = comp(w, old.owner);
                        check(
                            unsafe { fmi2FreeFMUstate(owner_c, &mut q) },
                            true,
                            "free replaced",
                        )?;
                    }
                }
                w.handles[k] = Some(Handle {
                    p,
                    live: true,
                    owner: i,
                    ..g.1
                });
            } else {
                ensure!(p.is_null());
            }
        }
        Op::DebugLogging(i, on, which) => {
            let known = c"logCalls";
            let unknown = c"noSuchCategory";
            let cats: Vec<Fmi2String> = match which {
                0 => vec![],
                1 => vec![known.as_ptr()],
                2 => vec![unknown.as_ptr()],
                _ => vec![ptr::null()],
            };
            let ok = allowed(w, i, Func::SetDebugLogging);
            let s = check(
                unsafe { fmi2SetDebugLogging(comp(w, i), on as i32, cats.len(), cats.as_ptr()) },
                ok,
                "setDebugLogging",
            )?;
            if ok {
                ensure_eq!(s == Status::Ok, which <= 1);
            }
            if on && s == Status::Ok {
                // Keep the run fast: logCalls off again.
                let off = [known.as_ptr()];
                unsafe { fmi2SetDebugLogging(comp(w, i), 0, 1, off.as_ptr()) };
            }
        }
        Op::EnterEventMode(i) => {
            let ok = allowed(w, i, Func::EnterEventMode);
            let s = check(
                unsafe { fmi2EnterEventMode(comp(w, i)) },
                ok,
                "enterEventMode",
            )?;
            if ok {
                ensure_eq!(s, Status::Ok);
                w.inst[i].as_mut().unwrap().state = State::EventMode;
            }
        }
        Op::NewDiscreteStates(i) => {
            let ok = allowed(w, i, Func::NewDiscreteStates);
            let mut info = EventInfo::default();
            let logged = |w: &World| {
                w.inst[i]
                    .as_ref()
                    .map_or(0, |x| x._log.lock().unwrap().len())
            };
            let before = logged(w);
            let s = check(
                unsafe { fmi2NewDiscreteStates(comp(w, i), &mut info) },
                ok,
                "newDiscreteStates",
            )?;
            let told_skipped = |w: &World| {
                w.inst[i].as_ref().is_some_and(|x| {
                    x._log
                        .lock()
                        .unwrap()
                        .last()
                        .is_some_and(|m| m.2.contains("(the next event time) was skipped"))
                })
            };
            // Whether the update was refused for a time event the importer passed: the FMU
            // says so. With its error messages off (fmi2SetDebugLogging(fmi2False) of every
            // category), it says nothing: the model then turns logStatusError on, asks again
            // (a refused update changes nothing) and turns it off again.
            let skipped = s == Status::Error
                && if logged(w) > before {
                    told_skipped(w)
                } else {
                    let errors = [c"logStatusError".as_ptr()];
                    let c = comp(w, i);
                    unsafe { fmi2SetDebugLogging(c, 1, 1, errors.as_ptr()) };
                    let again = unsafe { fmi2NewDiscreteStates(c, &mut info) };
                    let told = again == Status::Error && told_skipped(w);
                    unsafe { fmi2SetDebugLogging(c, 0, 1, errors.as_ptr()) };
                    told
                };
            if ok && !skipped {
                ensure_eq!(s, Status::Ok);
                let x = w.inst[i].as_mut().unwrap();
                let next = (info.terminate_simulation == 0 && info.next_event_time_defined == 1)
                    .then_some(info.next_event_time);
                if next != x.next_event {
                    x.told = Some(false);
                }
                x.next_event = next;
                ensure_eq!(info.new_discrete_states_needed, 0);
                ensure_eq!(info.values_of_continuous_states_changed, 0);
                let t = w.inst[i].as_ref().unwrap().t;
                // The next sample or tick lies ahead, unless the run ended.
                ensure!(
                    info.terminate_simulation == 1
                        || (info.next_event_time_defined == 1 && info.next_event_time > t),
                    "{:?} at t = {}",
                    info,
                    t
                );
            }
            check(
                unsafe { fmi2NewDiscreteStates(comp(w, i), ptr::null_mut()) },
                false,
                "newDiscreteStates NULL",
            )?;
        }
        Op::EnterContinuousTimeMode(i) => {
            let ok = allowed(w, i, Func::EnterContinuousTimeMode);
            let s = check(
                unsafe { fmi2EnterContinuousTimeMode(comp(w, i)) },
                ok,
                "enterContinuousTimeMode",
            )?;
            if ok {
                ensure_eq!(s, Status::Ok);
                w.inst[i].as_mut().unwrap().state = State::ContinuousTimeMode;
            }
        }
        Op::CompletedIntegratorStep(i) => {
            let ok = allowed(w, i, Func::CompletedIntegratorStep);
            let (mut e, mut t) = (7, 7);
            let s = check(
                unsafe { fmi2CompletedIntegratorStep(comp(w, i), 1, &mut e, &mut t) },
                ok,
                "completedIntegratorStep",
            )?;
            if ok {
                ensure_eq!(t, 0);
                // Event mode is asked for exactly when the time has passed the next time
                // event; no step events otherwise. The first step past an event is told
                // with fmi2Warning, once; later ones are fmi2OK.
                let x = w.inst[i].as_mut().unwrap();
                let p = past(x.t, x.next_event);
                event_check(p.is_some());
                match p {
                    Some(passed) => {
                        ensure_eq!(e, passed as i32, "t = {} next {:?}", x.t, x.next_event);
                        let warn = passed && x.told != Some(true);
                        if x.told.is_some() || !passed {
                            ensure_eq!(
                                s == Status::Warning,
                                warn,
                                "completedIntegratorStep t = {} next {:?} told {:?}",
                                x.t,
                                x.next_event,
                                x.told
                            );
                        }
                        ensure!(s == Status::Ok || s == Status::Warning);
                        if passed {
                            x.told = Some(true);
                        }
                    }
                    // Within 1e-9 s of the event (the FMU's own tolerance is relative to
                    // solver.max_step), or no event (the run ended): either.
                    None => {
                        ensure!(e == 0 || e == 1);
                        ensure!(s == Status::Ok || s == Status::Warning);
                        x.told = None;
                    }
                }
            }
        }
        Op::SetTime(i, t) => {
            let ok = allowed(w, i, Func::SetTime);
            let s = check(unsafe { fmi2SetTime(comp(w, i), t) }, ok, "setTime")?;
            if ok {
                let x = w.inst[i].as_ref().unwrap();
                let valid = t.is_finite() && t >= x.t0;
                // Taken without a word, past the next time event too (told by
                // fmi2CompletedIntegratorStep); a time before the event lets it be told again.
                ensure_eq!(s == Status::Ok, valid, "setTime {}", t);
                if valid {
                    let x = w.inst[i].as_mut().unwrap();
                    match past(t, x.next_event) {
                        Some(true) => {}
                        Some(false) => x.told = Some(false),
                        None => x.told = None,
                    }
                }
            }
            if s == Status::Ok || s == Status::Warning {
                w.inst[i].as_mut().unwrap().t = t;
            }
        }
        Op::SetContinuousStates(i, ref x, a) => {
            let ok = allowed(w, i, Func::SetContinuousStates);
            let s = match a {
                Arr::Some => unsafe { fmi2SetContinuousStates(comp(w, i), x.as_ptr(), x.len()) },
                Arr::Null(n) => unsafe { fmi2SetContinuousStates(comp(w, i), ptr::null(), n) },
            };
            check(s, ok, "setContinuousStates")?;
            if ok {
                let valid = matches!(a, Arr::Some)
                    && x.len() == N_STATES
                    && x.iter().all(|v| v.is_finite());
                ensure_eq!(s == Status::Ok, valid, "setContinuousStates {:?}", x);
            }
        }
        Op::GetDerivatives(i, n) => {
            let ok = allowed(w, i, Func::GetDerivatives);
            let mut out = vec![0.0; n];
            let s = check(
                unsafe { fmi2GetDerivatives(comp(w, i), out.as_mut_ptr(), n) },
                ok,
                "getDerivatives",
            )?;
            if ok && n != N_STATES {
                ensure_eq!(s, Status::Error);
            }
            // Beyond the mechanism's range the integrator is asked to reduce its step.
            ensure!(matches!(s, Status::Ok | Status::Discard | Status::Error));
        }
        Op::GetEventIndicators(i, n) => {
            let ok = allowed(w, i, Func::GetEventIndicators);
            let mut out = vec![0.0; n];
            let s = check(
                unsafe { fmi2GetEventIndicators(comp(w, i), out.as_mut_ptr(), n) },
                ok,
                "getEventIndicators",
            )?;
            if ok && n != N_EVENT_INDICATORS {
                ensure_eq!(s, Status::Error);
            }
        }
        Op::GetContinuousStates(i, n) => {
            let ok = allowed(w, i, Func::GetContinuousStates);
            let mut out = vec![0.0; n];
            let s = check(
                unsafe { fmi2GetContinuousStates(comp(w, i), out.as_mut_ptr(), n) },
                ok,
                "getContinuousStates",
            )?;
            if ok && n != N_STATES {
                ensure_eq!(s, Status::Error);
            }
        }
        Op::GetNominals(i, n) => {
            let ok = allowed(w, i, Func::GetNominalsOfContinuousStates);
            let mut out = vec![0.0; n];
            let s = check(
                unsafe { fmi2GetNominalsOfContinuousStates(comp(w, i), out.as_mut_ptr(), n) },
                ok,
                "getNominals",
            )?;
            if ok {
                ensure_eq!(s == Status::Ok, n == N_STATES);
            }
            if s == Status::Ok {
                ensure!(out.iter().all(|v| *v > 0.0));
            }
        }
        Op::DirectionalDerivative(i, u, k, d) => {
            let (u, k) = (u.get(is_ctl(w, i)), k.get(is_ctl(w, i)));
            let mut out = 0.0;
            let ok = allowed(w, i, Func::GetDirectionalDerivative) && is_me(w, i);
            let s = check(
                unsafe { fmi2GetDirectionalDerivative(comp(w, i), &u, 1, &k, 1, &d, &mut out) },
                ok,
                "getDirectionalDerivative",
            )?;
            if !d.is_finite() {
                ensure_eq!(s, Status::Error);
            }
        }
    }
    Ok(())
}

/// A freshly initialized Model Exchange instance: its states, derivatives and outputs after
/// the first event and 20 explicit Euler steps of 1 ms.
pub fn default_run_me(c: Fmi2Component) -> Vec<u64> {
    let names = ["F_int", "delta", "F_int_meas", "V1"];
    let vrs: Vec<u32> = names.iter().map(|n| common::vr(n)).collect();
    let mut out = vec![];
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
        let mut info = EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), Status::Ok);
        assert_eq!(fmi2EnterContinuousTimeMode(c), Status::Ok);
        let (mut x, mut dx, mut y) = ([0.0; N_STATES], [0.0; N_STATES], [0.0; 4]);
        for k in 1..=20 {
            assert_eq!(
                fmi2GetContinuousStates(c, x.as_mut_ptr(), N_STATES),
                Status::Ok
            );
            assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), N_STATES), Status::Ok);
            for j in 0..N_STATES {
                x[j] += 1e-3 * dx[j];
            }
            assert_eq!(fmi2SetTime(c, k as f64 * 1e-3), Status::Ok);
            assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), N_STATES), Status::Ok);
            assert_eq!(fmi2EnterEventMode(c), Status::Ok);
            assert_eq!(fmi2NewDiscreteStates(c, &mut info), Status::Ok);
            assert_eq!(fmi2EnterContinuousTimeMode(c), Status::Ok);
            fmi2GetReal(c, vrs.as_ptr(), 4, y.as_mut_ptr());
            out.extend(y.iter().chain(&x).map(|v| v.to_bits()));
        }
    }
    out
}

/// A freshly initialized DEController instance: its commands, saturation-free estimates and
/// flags over 20 steps of 1 ms, with measurements set before each step (direct feedthrough).
pub fn default_run_ctl(c: Fmi2Component) -> Vec<u64> {
    let vrs = [vr::V1_CMD, vr::V2_CMD, vr::EST_F_INT, vr::EST_DELTA];
    let meas = [vr::DELTA_MEAS, vr::F_INT_MEAS];
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
    }
    let mut out = vec![];
    let mut y = [0.0; 4];
    for k in 0..20 {
        let t = k as f64 * 1e-3;
        let m = [1e-4 * (k as f64).sin(), 0.05 * (0.3 * k as f64).cos()];
        unsafe {
            assert_eq!(fmi2SetReal(c, meas.as_ptr(), 2, m.as_ptr()), Status::Ok);
            assert_eq!(fmi2GetReal(c, vrs.as_ptr(), 4, y.as_mut_ptr()), Status::Ok);
            assert_eq!(fmi2DoStep(c, t, 1e-3, 1), Status::Ok);
        }
        out.extend(y.iter().map(|v| v.to_bits()));
    }
    out
}

/// F_int and delta of 20 steps of a freshly initialized default instance.
pub fn default_run(c: Fmi2Component) -> Vec<u64> {
    let names = ["F_int", "delta", "F_int_meas", "V1"];
    let vrs: Vec<u32> = names.iter().map(|n| common::vr(n)).collect();
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
    }
    let mut out = vec![];
    let mut y = [0.0; 4];
    for k in 0..20 {
        assert_eq!(
            unsafe { fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1) },
            Status::Ok
        );
        unsafe { fmi2GetReal(c, vrs.as_ptr(), 4, y.as_mut_ptr()) };
        out.extend(y.iter().map(|v| v.to_bits()));
    }
    out
}

impl World {
    /// No instances, no state handles, no serialized bytes yet.
    pub fn new() -> Self {
        World {
            inst: [None, None],
            handles: [None; 4],
            bytes: None,
        }
    }
}

impl Default for World {
    fn default() -> Self {
        Self::new()
    }
}

/// The calls made so far (by [`apply`] and [`check`]) in this process.
pub fn calls() -> usize {
    CALLS.load(Ordering::Relaxed)
}

/// What a fresh instance of each interface runs: [`default_run`] of a Co-Simulation instance
/// and [`default_run_me`] of a Model Exchange one.
pub struct References {
    pub cs: Vec<u64>,
    pub me: Vec<u64>,
    /// [`default_run_ctl`] of a DEController instance.
    pub ctl: Vec<u64>,
}

impl References {
    pub fn new() -> Self {
        let cs = {
            let f = Fmu::new();
            default_run(f.c)
        };
        let me = {
            let (c, _log, _cb) =
                Fmu::instantiate_with(model_description::guid(), FMI2_MODEL_EXCHANGE, false);
            let r = default_run_me(c);
            unsafe { fmi2FreeInstance(c) };
            r
        };
        let ctl = {
            let (c, _log, _cb) =
                Fmu::instantiate_with(controller_description::guid(), FMI2_CO_SIMULATION, false);
            let r = default_run_ctl(c);
            unsafe { fmi2FreeInstance(c) };
            r
        };
        References { cs, me, ctl }
    }
}

impl Default for References {
    fn default() -> Self {
        Self::new()
    }
}

/// Applies `ops` to a fresh world, then checks that every instance, once reset, runs as a
/// fresh one and that no FMU-state handle outlives its instance. The process must run one
/// sequence at a time.
pub fn run_sequence(ops: &[Op], reference: &References) -> Result<(), String> {
    let mut w = World::new();
    for op in ops {
        apply(&mut w, op)?;
    }
    // Every instance is still consistent: after a reset it runs as a fresh one.
    for x in w.inst.iter_mut().flatten() {
        let s = unsafe { fmi2Reset(x.c) };
        ensure_eq!(s, Status::Ok);
        let same = if x.ctl {
            default_run_ctl(x.c) == reference.ctl
        } else if x.me {
            default_run_me(x.c) == reference.me
        } else {
            default_run(x.c) == reference.cs
        };
        ensure!(same, "a reset instance differs from a fresh one");
    }
    drop(w);
    // No state handle outlives its instance.
    ensure!(fmu_state::Handles::live() == 0, "state handles left behind");
    Ok(())
}
