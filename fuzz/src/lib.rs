//! Shared parts of the fuzz targets: the byte decoders (fuzz input -> C-API calls and
//! arguments), a strict logger that checks every message the FMU sends, and the envelope
//! helper that lets the fuzzer edit a serialized FMU state's payload without failing its
//! checksum.
//!
//! The call-sequence oracle is not here: it is `tests/common/call_model.rs`, the same model the
//! proptest suite (`tests/call_sequences.rs`) uses, included below.
//!
//! Faces: the call decoder covers the FMI 2.0 Co-Simulation and Model Exchange calls of the
//! shared model (Model Exchange was added as 11 more `Op` kinds); an FMI 3.0 face adds its own
//! decoder and model next to these. The logger, the message rules and the byte reader are
//! face-neutral.

// Test helpers made public here: lints that only concern public APIs do not apply to them.
#[path = "../../tests/common/mod.rs"]
#[allow(clippy::new_without_default)]
pub mod common;

#[path = "../../tests/common/call_model.rs"]
#[allow(clippy::not_unsafe_ptr_arg_deref)]
pub mod call_model;

#[path = "../../tests/common/fmi3_call_model.rs"]
#[allow(clippy::not_unsafe_ptr_arg_deref)]
pub mod fmi3_call_model;

use call_model::{Arr, Bytes, Op, Vr};
use de_actuator::fmi2::types::*;
use de_actuator::sim::{N_EVENT_INDICATORS, N_STATES};
use de_actuator::variables::VARIABLES;
use std::collections::BTreeSet;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::Mutex;

/// Reads fuzz bytes as a stream of small decisions; past the end every read is 0.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

/// Values that sit on the edges of the checks: NaN, infinities, zeros, huge and tiny numbers,
/// the largest start time accepted and just beyond it, voltages near V_max.
const SPECIAL_F64: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    1e300,
    -1e300,
    1e-300,
    f64::MIN_POSITIVE,
    f64::MAX,
    1e9,
    1.000_000_1e9,
    -1e9,
    5000.0,
    7000.0,
];

/// Step sizes beside 1 ms and the continuous range: refused ones and the edges of the range.
const SPECIAL_STEPS: [f64; 10] = [
    0.0,
    -1e-3,
    1e300,
    f64::NAN,
    f64::INFINITY,
    1e9,
    1e-4,
    0.05,
    1e-6,
    f64::MIN_POSITIVE,
];

const SPECIAL_VR: [u32; 6] = [u32::MAX, 0, 99, 1000, 1 << 31, 2];
const NULL_COUNTS: [usize; 4] = [1, 7, usize::MAX, 1 << 40];

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Reader { data, at: 0 }
    }
    pub fn is_empty(&self) -> bool {
        self.at >= self.data.len()
    }
    /// The bytes read so far (past the end, more than the data has).
    pub fn position(&self) -> usize {
        self.at
    }
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    pub fn raw_f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in b.iter_mut() {
            *x = self.u8();
        }
        f64::from_le_bytes(b)
    }
    /// Up to `max` bytes, length first.
    pub fn bytes(&mut self, max: usize) -> Vec<u8> {
        let n = self.u8() as usize % (max + 1);
        (0..n).map(|_| self.u8()).collect()
    }
    pub fn inst(&mut self) -> usize {
        (self.u8() & 1) as usize
    }
    pub fn slot(&mut self) -> usize {
        (self.u8() & 3) as usize
    }
    /// A value: special (NaN, Inf, huge...), small, any bit pattern, or a voltage-like number.
    pub fn f64(&mut self) -> f64 {
        match self.u8() {
            b @ 0..=15 => SPECIAL_F64[b as usize],
            b @ 16..=127 => (b - 16) as f64 / 111.0 * 20.0 - 10.0,
            128..=191 => self.raw_f64(),
            _ => self.u16() as f64 / 65535.0 * 7000.0,
        }
    }
    /// A communication step size: mostly 1 ms, else 10 us .. 50 ms, else an edge case. Never
    /// a long valid step (a 1e5 s step is 1e8 substeps: valid, bounded, but slow).
    pub fn step(&mut self) -> f64 {
        match self.u8() {
            0..=127 => 1e-3,
            128..=191 => 1e-5 + self.u16() as f64 / 65535.0 * (0.05 - 1e-5),
            b => SPECIAL_STEPS[b as usize % SPECIAL_STEPS.len()],
        }
    }
    pub fn vr(&mut self) -> Vr {
        match self.u8() {
            b @ 0..=199 => Vr::Valid(b as usize % VARIABLES.len()),
            200..=249 => Vr::Raw(self.u32()),
            b => Vr::Raw(SPECIAL_VR[(b - 250) as usize]),
        }
    }
    pub fn arr(&mut self) -> Arr {
        match self.u8() {
            0..=229 => Arr::Some,
            b => Arr::Null(NULL_COUNTS[b as usize % 4]),
        }
    }
    pub fn state_bytes(&mut self) -> Bytes {
        match self.u8() {
            255 => Bytes::Empty,
            b => match b % 4 {
                0 | 1 => Bytes::Good,
                2 => Bytes::Flip(self.u32() as usize),
                _ => match self.u8() & 1 {
                    0 => Bytes::Truncate(self.u16() as usize),
                    _ => Bytes::Garbage(self.bytes(255)),
                },
            },
        }
    }
}

/// Number of `Op` kinds the decoder chooses from (the first byte of each call, modulo this):
/// 26 Co-Simulation and common calls, 11 Model Exchange calls.
pub const OP_KINDS: u8 = 37;

/// Longest sequence decoded from one input: bounds the time of one run.
pub const MAX_OPS: usize = 600;

/// Decodes fuzz bytes into a sequence of C-API calls of the shared call model.
pub fn decode_ops(data: &[u8]) -> Vec<Op> {
    let mut r = Reader::new(data);
    let mut ops = Vec::new();
    while !r.is_empty() && ops.len() < MAX_OPS {
        let tag = r.u8() % OP_KINDS;
        let op = match tag {
            0 => Op::Instantiate(r.inst(), r.u8() % 8),
            1 => Op::Free(r.inst()),
            2 => {
                let i = r.inst();
                let t = if r.u8() < 192 { 0.0 } else { r.f64() };
                Op::Setup(i, t)
            }
            3 => Op::EnterInit(r.inst()),
            4 => Op::ExitInit(r.inst()),
            5 => Op::Terminate(r.inst()),
            6 => Op::Reset(r.inst()),
            7 => {
                let i = r.inst();
                let n = r.u8() % 5;
                let vals = (0..n).map(|_| (r.vr(), r.f64())).collect();
                Op::SetReal(i, vals, r.arr())
            }
            8 => Op::SetInteger(r.inst(), r.vr(), r.u32() as i32),
            9 => Op::SetBoolean(r.inst(), r.vr(), r.u8() as i8 as i32),
            10 => Op::SetString(r.inst(), r.vr(), r.u8() & 1 == 1),
            11 => {
                let i = r.inst();
                let n = r.u8() % 7;
                let vrs = (0..n).map(|_| r.vr()).collect();
                Op::GetReal(i, vrs, r.arr())
            }
            12 => Op::GetInteger(r.inst(), r.vr()),
            13 => Op::GetBoolean(r.inst(), r.vr()),
            14 => Op::GetString(r.inst(), r.vr()),
            15 => {
                let i = r.inst();
                let t = if r.u8() < 230 { None } else { Some(r.f64()) };
                Op::DoStep(i, t, r.step())
            }
            16 => Op::CancelStep(r.inst()),
            17 => Op::Status(r.inst(), r.u8() as i8 as i32),
            18 => Op::InputDerivative(r.inst(), r.vr(), r.u8() as i8 as i32, r.f64()),
            19 => Op::OutputDerivative(r.inst(), r.vr(), r.u8() as i8 as i32),
            20 => Op::GetState(r.inst(), r.slot()),
            21 => Op::SetState(r.inst(), r.slot()),
            22 => Op::FreeState(r.inst(), r.slot()),
            23 => Op::Serialize(r.inst(), r.slot(), r.u8() & 1 == 1),
            24 => Op::Deserialize(r.inst(), r.state_bytes()),
            25 => Op::DebugLogging(r.inst(), r.u8() & 1 == 1, r.u8() % 4),
            // Model Exchange (also sent to Co-Simulation instances, where each is an error).
            26 => Op::EnterEventMode(r.inst()),
            27 => Op::NewDiscreteStates(r.inst()),
            28 => Op::EnterContinuousTimeMode(r.inst()),
            29 => Op::CompletedIntegratorStep(r.inst()),
            30 => {
                let i = r.inst();
                let t = if r.u8() < 200 {
                    r.u16() as f64 / 65535.0 * 0.5
                } else {
                    r.f64()
                };
                Op::SetTime(i, t)
            }
            31 => {
                let i = r.inst();
                let n = if r.u8() < 220 {
                    N_STATES
                } else {
                    r.u8() as usize % 12
                };
                let x = (0..n)
                    .map(|_| match r.u8() {
                        0..=219 => (r.u16() as f64 / 65535.0 - 0.5) * 0.02,
                        _ => r.f64(),
                    })
                    .collect();
                Op::SetContinuousStates(i, x, r.arr())
            }
            32..=35 => {
                let i = r.inst();
                let right = if tag == 33 {
                    N_EVENT_INDICATORS
                } else {
                    N_STATES
                };
                let n = if r.u8() < 220 {
                    right
                } else {
                    r.u8() as usize % 12
                };
                match tag {
                    32 => Op::GetDerivatives(i, n),
                    33 => Op::GetEventIndicators(i, n),
                    34 => Op::GetContinuousStates(i, n),
                    _ => Op::GetNominals(i, n),
                }
            }
            _ => Op::DirectionalDerivative(r.inst(), r.vr(), r.vr(), r.f64()),
        };
        ops.push(op);
    }
    ops
}

/// What the `controller` target makes of an Instantiate call's variant byte (modulo 8): mostly
/// DEController instances (Co-Simulation, with loggingOn, and the Model Exchange interface it
/// refuses), sometimes a plant instance beside it (whose states it must refuse) or a wrong GUID.
pub const CONTROLLER_VARIANTS: [u8; 8] = [
    call_model::CONTROLLER_CS,
    call_model::CONTROLLER_CS,
    call_model::CONTROLLER_LOGGING,
    call_model::CONTROLLER_ME,
    call_model::CONTROLLER_CS,
    2, // the plant, Co-Simulation
    3, // the plant, Model Exchange
    0, // a wrong GUID
];

/// [`decode_ops`] for the `controller` target: the same calls, with instances of DEController
/// ([`CONTROLLER_VARIANTS`]); value references index the controller's table there.
pub fn decode_controller_ops(data: &[u8]) -> Vec<Op> {
    decode_ops(data)
        .into_iter()
        .map(|op| match op {
            Op::Instantiate(i, v) => Op::Instantiate(i, CONTROLLER_VARIANTS[v as usize % 8]),
            op => op,
        })
        .collect()
}

/// Encodes a sequence for `decode_ops` (the seed generator's side). Values are written as
/// their exact bits, value references by table index.
pub fn encode_ops(ops: &[Op]) -> Vec<u8> {
    let mut out = Vec::new();
    let f = |out: &mut Vec<u8>, x: f64| {
        out.push(128);
        out.extend_from_slice(&x.to_le_bytes());
    };
    let vr = |out: &mut Vec<u8>, v: Vr| match v {
        Vr::Valid(i) => out.push((i % VARIABLES.len()) as u8),
        Vr::Raw(x) => {
            out.push(200);
            out.extend_from_slice(&x.to_le_bytes());
        }
    };
    for op in ops {
        match op {
            Op::Instantiate(i, v) => out.extend([0, *i as u8, *v]),
            Op::Free(i) => out.extend([1, *i as u8]),
            Op::Setup(i, t) => {
                out.extend([2, *i as u8, 255]);
                f(&mut out, *t);
            }
            Op::EnterInit(i) => out.extend([3, *i as u8]),
            Op::ExitInit(i) => out.extend([4, *i as u8]),
            Op::Terminate(i) => out.extend([5, *i as u8]),
            Op::Reset(i) => out.extend([6, *i as u8]),
            Op::SetReal(i, vals, _) => {
                out.extend([7, *i as u8, vals.len() as u8]);
                for (v, x) in vals {
                    vr(&mut out, *v);
                    f(&mut out, *x);
                }
                out.push(0);
            }
            Op::SetInteger(i, v, x) => {
                out.extend([8, *i as u8]);
                vr(&mut out, *v);
                out.extend_from_slice(&x.to_le_bytes());
            }
            Op::SetBoolean(i, v, x) => {
                out.extend([9, *i as u8]);
                vr(&mut out, *v);
                out.push(*x as u8);
            }
            Op::GetReal(i, vrs, _) => {
                out.extend([11, *i as u8, vrs.len() as u8]);
                for v in vrs {
                    vr(&mut out, *v);
                }
                out.push(0);
            }
            Op::DoStep(i, _, _) => out.extend([15, *i as u8, 0, 0]),
            Op::Status(i, k) => out.extend([17, *i as u8, *k as u8]),
            Op::OutputDerivative(i, v, o) => {
                out.extend([19, *i as u8]);
                vr(&mut out, *v);
                out.push(*o as u8);
            }
            Op::GetState(i, s) => out.extend([20, *i as u8, *s as u8]),
            Op::SetState(i, s) => out.extend([21, *i as u8, *s as u8]),
            Op::FreeState(i, s) => out.extend([22, *i as u8, *s as u8]),
            Op::Serialize(i, s, small) => out.extend([23, *i as u8, *s as u8, *small as u8]),
            Op::Deserialize(i, _) => out.extend([24, *i as u8, 0]),
            Op::SetString(i, v, null) => {
                out.extend([10, *i as u8]);
                vr(&mut out, *v);
                out.push(*null as u8);
            }
            Op::GetInteger(i, v) | Op::GetBoolean(i, v) | Op::GetString(i, v) => {
                let tag = match op {
                    Op::GetInteger(..) => 12,
                    Op::GetBoolean(..) => 13,
                    _ => 14,
                };
                out.extend([tag, *i as u8]);
                vr(&mut out, *v);
            }
            Op::CancelStep(i) => out.extend([16, *i as u8]),
            Op::InputDerivative(i, v, o, x) => {
                out.extend([18, *i as u8]);
                vr(&mut out, *v);
                out.push(*o as u8);
                f(&mut out, *x);
            }
            Op::DebugLogging(i, on, which) => out.extend([25, *i as u8, *on as u8, *which]),
            Op::EnterEventMode(i) => out.extend([26, *i as u8]),
            Op::NewDiscreteStates(i) => out.extend([27, *i as u8]),
            Op::EnterContinuousTimeMode(i) => out.extend([28, *i as u8]),
            Op::CompletedIntegratorStep(i) => out.extend([29, *i as u8]),
            Op::SetTime(i, t) => {
                out.extend([30, *i as u8, 255]);
                f(&mut out, *t);
            }
            Op::SetContinuousStates(i, x, _) => {
                out.extend([31, *i as u8, 255, x.len() as u8]);
                for v in x {
                    out.push(255);
                    f(&mut out, *v);
                }
                out.push(0);
            }
            Op::GetDerivatives(i, n)
            | Op::GetEventIndicators(i, n)
            | Op::GetContinuousStates(i, n)
            | Op::GetNominals(i, n) => {
                let tag = match op {
                    Op::GetDerivatives(..) => 32,
                    Op::GetEventIndicators(..) => 33,
                    Op::GetContinuousStates(..) => 34,
                    _ => 35,
                };
                out.extend([tag, *i as u8, 255, *n as u8]);
            }
            Op::DirectionalDerivative(i, u, k, d) => {
                out.extend([36, *i as u8]);
                vr(&mut out, *u);
                vr(&mut out, *k);
                f(&mut out, *d);
            }
        }
    }
    out
}

/// Number of FMI 3.0 `Op` kinds the FMI 3.0 decoder chooses from (`fmi3_call_model::op_index`).
pub const FMI3_OP_KINDS: u8 = 31;

/// An FMI 3.0 value reference: a variable's (by index into the FMI 3.0 table), or any number.
fn vr3(r: &mut Reader) -> u32 {
    let all = de_actuator::fmi3::variables::all();
    match r.u8() {
        b @ 0..=199 => all[b as usize % all.len()].vr(),
        200..=249 => r.u32(),
        b => SPECIAL_VR[(b - 250) as usize],
    }
}

/// Up to `max - 1` FMI 3.0 value references and an nValues: the elements of these variables
/// (arrays count all theirs, unknown references one), or mostly so, else a wrong count.
fn vrs_and_count(r: &mut Reader, max: u8) -> (Vec<u32>, usize) {
    let n = r.u8() % max;
    let vrs: Vec<u32> = (0..n).map(|_| vr3(r)).collect();
    let right: usize = vrs
        .iter()
        .map(|&v| de_actuator::fmi3::variables::by_vr(v).map_or(1, |x| x.len()))
        .sum();
    let k = match r.u8() {
        0..=239 => right,
        b => b as usize % 12,
    };
    (vrs, k)
}

/// Decodes fuzz bytes into a sequence of calls of the shared FMI 3.0 model
/// (`tests/common/fmi3_call_model.rs`), each on the Co-Simulation or the Model Exchange
/// instance.
pub fn decode_fmi3_ops(data: &[u8]) -> Vec<(bool, fmi3_call_model::Op)> {
    use fmi3_call_model::{Arr as A, Bytes as B, Op as O, Ty};
    let mut r = Reader::new(data);
    let mut ops = Vec::new();
    while !r.is_empty() && ops.len() < MAX_OPS {
        let head = r.u8();
        let pick = head & 0x80 != 0;
        let arr = |r: &mut Reader| match r.u8() {
            0..=229 => A::Some,
            b => A::Null(NULL_COUNTS[b as usize % 4]),
        };
        let tag = (head & 0x7f) % FMI3_OP_KINDS;
        let op = match tag {
            0 => O::EnterInit,
            1 => O::ExitInit,
            2 => O::DoStep,
            3 => O::Terminate,
            4 => O::Reset,
            5 => O::GetOutput,
            6 => O::SetInput,
            7 => O::SetParameter,
            8 => O::UpdateDiscrete,
            9 => O::EnterContinuous,
            10 => O::EnterEvent,
            11 => O::SetTime,
            12 => O::GetStates,
            13 => O::SetStates,
            14 => O::Derivatives,
            15 => O::SaveState,
            16 => O::RestoreState,
            17 => O::SerializeRoundTrip,
            18 => {
                let (vrs, k) = vrs_and_count(&mut r, 5);
                let vals = (0..k).map(|_| r.f64()).collect();
                O::SetFloat64(vrs, vals, arr(&mut r))
            }
            19 => {
                let (vrs, k) = vrs_and_count(&mut r, 7);
                O::GetFloat64(vrs, k, arr(&mut r))
            }
            20 | 21 => {
                let ty = [Ty::Int32, Ty::Int64, Ty::Boolean, Ty::String][r.u8() as usize % 4];
                let v = vr3(&mut r);
                if tag == 20 {
                    let x = match r.u8() {
                        0..=127 => r.u8() as i64 % 4,
                        128..=191 => r.u32() as i32 as i64,
                        _ => (r.u32() as i64).wrapping_mul(r.u32() as i64 + 1),
                    };
                    O::SetScalar(ty, v, x)
                } else {
                    O::GetScalar(ty, v)
                }
            }
            22 => {
                let k = r.u8() % fmi3_call_model::NO_SUCH_TYPE_FUNCTIONS;
                let v = (r.u8() & 1 == 1).then(|| vr3(&mut r));
                O::NoSuchType(k, v, (r.u8() % 3) as usize)
            }
            23 => {
                let t = if r.u8() < 230 { None } else { Some(r.f64()) };
                O::StepBy(t, r.step())
            }
            24 => {
                let t = if r.u8() < 200 {
                    // Before the first sample at 1 ms: no event is passed.
                    r.u16() as f64 / 65535.0 * 9e-4
                } else {
                    r.f64()
                };
                O::SetTimeTo(t)
            }
            25 => {
                let n = if r.u8() < 220 {
                    N_STATES
                } else {
                    r.u8() as usize % 12
                };
                let x = (0..n)
                    .map(|_| match r.u8() {
                        0..=219 => (r.u16() as f64 / 65535.0 - 0.5) * 0.02,
                        _ => r.f64(),
                    })
                    .collect();
                O::SetStatesTo(x, arr(&mut r))
            }
            26 => {
                let k = r.u8() % 4;
                let right = if k == 1 { N_EVENT_INDICATORS } else { N_STATES };
                let n = if r.u8() < 220 {
                    right
                } else {
                    r.u8() as usize % 12
                };
                O::GetArray(k, n)
            }
            27 => O::Completed,
            28 => O::Deserialize(match r.state_bytes() {
                Bytes::Good => B::Good,
                Bytes::Flip(b) => B::Flip(b),
                Bytes::Truncate(n) => B::Truncate(n),
                Bytes::Garbage(g) => B::Garbage(g),
                Bytes::Empty => B::Garbage(vec![]),
            }),
            29 => O::NotOffered(r.u8() % fmi3_call_model::NOT_OFFERED_FUNCTIONS),
            _ => O::DirectionalDerivative(vr3(&mut r), vr3(&mut r), r.f64()),
        };
        ops.push((pick, op));
    }
    ops
}

/// Encodes a sequence of argument-free FMI 3.0 calls for `decode_fmi3_ops` (the seed
/// generator's side), with a few calls with arguments written out.
pub fn encode_fmi3_ops(ops: &[(bool, fmi3_call_model::Op)]) -> Vec<u8> {
    use fmi3_call_model::{op_index, Op as O};
    let mut out = Vec::new();
    for (pick, op) in ops {
        out.push(op_index(op) | if *pick { 0x80 } else { 0 });
        match op {
            O::StepBy(None, h) => {
                out.push(0);
                out.push(128);
                out.extend_from_slice(
                    &(((h - 1e-5) / (0.05 - 1e-5) * 65535.0) as u16).to_le_bytes(),
                );
            }
            // Below 0.9 ms on the decoder's grid, else the value itself.
            O::SetTimeTo(t) if (0.0..9e-4).contains(t) => {
                out.push(0);
                out.extend_from_slice(&((t / 9e-4 * 65535.0) as u16).to_le_bytes());
            }
            O::SetTimeTo(t) => {
                out.extend([200, 128]);
                out.extend_from_slice(&t.to_le_bytes());
            }
            O::SetFloat64(vrs, vals, _) => {
                out.push(vrs.len() as u8);
                for v in vrs {
                    out.push(200);
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.push(0);
                for x in vals {
                    out.push(128);
                    out.extend_from_slice(&x.to_le_bytes());
                }
                out.push(0);
            }
            O::GetArray(k, _) => out.extend([*k, 0]),
            O::SetStatesTo(x, _) => {
                if x.len() == N_STATES {
                    out.push(0);
                } else {
                    out.extend([255, x.len() as u8]);
                }
                for v in x {
                    out.extend([255, 128]);
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.push(0);
            }
            O::NoSuchType(k, v, n) => {
                out.push(*k);
                match v {
                    Some(v) => {
                        out.extend([1, 200]);
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                    None => out.push(0),
                }
                out.push(*n as u8);
            }
            O::DirectionalDerivative(u, k, seed) => {
                for v in [u, k] {
                    out.push(200);
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.push(128);
                out.extend_from_slice(&seed.to_le_bytes());
            }
            O::Deserialize(_) => out.push(0),
            O::NotOffered(k) => out.push(*k),
            _ => {}
        }
    }
    out
}

/// The envelope reseal, shared with the regression tests (`tests/common/oracle.rs`).
pub use common::oracle::{reseal, reseal_for};

/// One logger call: status, category and message bytes.
#[derive(Clone, Debug)]
pub struct Message {
    pub status: c_int,
    pub category: Vec<u8>,
    pub text: Vec<u8>,
}

/// The logger's side of one instance: the instance name it must be called with, what it
/// received, and every rule a call broke.
pub struct Recorder {
    pub name: Vec<u8>,
    pub messages: Mutex<Vec<Message>>,
    pub violations: Mutex<Vec<String>>,
}

/// Environments handed out and not yet retired: the logger dereferences only these, so a
/// wrong componentEnvironment is a recorded violation, not undefined behaviour.
static LIVE_ENVS: Mutex<BTreeSet<usize>> = Mutex::new(BTreeSet::new());
/// Logger calls whose environment was not a live one.
pub static FOREIGN_ENV_CALLS: Mutex<Vec<String>> = Mutex::new(Vec::new());

impl Recorder {
    /// A recorder that expects `name`; keep it boxed and alive while the instance is.
    pub fn new(name: &[u8]) -> Box<Recorder> {
        let r = Box::new(Recorder {
            name: name.to_vec(),
            messages: Mutex::default(),
            violations: Mutex::default(),
        });
        LIVE_ENVS
            .lock()
            .unwrap()
            .insert(&*r as *const Recorder as usize);
        r
    }
    pub fn env(&self) -> *mut c_void {
        self as *const Recorder as *mut c_void
    }
    /// Callbacks with this recorder's logger and environment, and `step_finished` as given.
    pub fn callbacks(&self, step_finished: Option<StepFinishedFn>) -> CallbackFunctions {
        // SAFETY: the FMU calls the logger with exactly the five fixed arguments (its message
        // is already formatted); on x86-64 and AArch64 that call is ABI-compatible with this
        // non-variadic function, as fmpy's loggers rely on too.
        let logger: LoggerFn =
            unsafe { std::mem::transmute(strict_logger as unsafe extern "C" fn(_, _, _, _, _)) };
        CallbackFunctions {
            logger: Some(logger),
            allocate_memory: None,
            free_memory: None,
            step_finished,
            component_environment: self.env(),
        }
    }
    pub fn messages(&self) -> Vec<Message> {
        self.messages.lock().unwrap().clone()
    }
    pub fn violations(&self) -> Vec<String> {
        self.violations.lock().unwrap().clone()
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        LIVE_ENVS
            .lock()
            .unwrap()
            .remove(&(self as *const Recorder as usize));
    }
}

/// Checks a logged message against FMI 2.0 section 2.1.5 (fmi2CallbackLogger): it is a printf
/// format with no arguments, so every '%' is doubled; '#' starts a variable reference
/// `#<r|i|b|s><valueReference>#`, and a literal '#' is written "##".
pub fn message_rule_violation(text: &[u8]) -> Option<String> {
    let mut i = 0;
    while i < text.len() {
        match text[i] {
            b'%' => {
                if text.get(i + 1) != Some(&b'%') {
                    return Some(format!(
                        "a '%' at byte {i} is not escaped as '%%' (the message is a printf format)"
                    ));
                }
                i += 2;
            }
            b'#' => {
                if text.get(i + 1) == Some(&b'#') {
                    i += 2;
                    continue;
                }
                let ty = text.get(i + 1).copied();
                let mut j = i + 2;
                while text.get(j).is_some_and(|c| c.is_ascii_digit()) {
                    j += 1;
                }
                if matches!(ty, Some(b'r' | b'i' | b'b' | b's'))
                    && j > i + 2
                    && text.get(j) == Some(&b'#')
                {
                    i = j + 1;
                } else {
                    return Some(format!(
                        "a '#' at byte {i} is neither '##' nor a variable reference #<type><vr>#"
                    ));
                }
            }
            _ => i += 1,
        }
    }
    None
}

/// Undoes the escapes of `message_rule_violation`'s rules: "%%" -> '%', "##" -> '#'.
pub fn unescape(text: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len());
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        out.push(c);
        i += if (c == b'%' || c == b'#') && text.get(i + 1) == Some(&c) {
            2
        } else {
            1
        };
    }
    out
}

unsafe extern "C" fn strict_logger(
    env: *mut c_void,
    name: Fmi2String,
    status: c_int,
    category: Fmi2String,
    message: Fmi2String,
) {
    if !LIVE_ENVS.lock().unwrap().contains(&(env as usize)) {
        FOREIGN_ENV_CALLS
            .lock()
            .unwrap()
            .push(format!("logger called with componentEnvironment {env:?}"));
        return;
    }
    // SAFETY: a live recorder (checked above), alive as long as its instance.
    let rec = unsafe { &*(env as *const Recorder) };
    let mut bad = Vec::new();
    let text = |p: *const c_char| {
        // SAFETY: the FMU passes NUL-terminated strings (or NULL, checked).
        (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_bytes().to_vec())
    };
    match text(name) {
        Some(n) if n == rec.name => {}
        n => bad.push(format!(
            "instanceName {:?} where the instance is {:?}",
            n.map(|n| String::from_utf8_lossy(&n).into_owned()),
            String::from_utf8_lossy(&rec.name)
        )),
    }
    if !(0..=4).contains(&status) {
        bad.push(format!("status {status} is not an fmi2Status"));
    }
    let category = text(category).unwrap_or_else(|| {
        bad.push("category is NULL".into());
        vec![]
    });
    let known = de_actuator::log::LOG_CATEGORIES;
    if !known.iter().any(|c| c.0.as_bytes() == category) {
        bad.push(format!(
            "category {:?} is not declared",
            String::from_utf8_lossy(&category)
        ));
    }
    let msg = text(message).unwrap_or_else(|| {
        bad.push("message is NULL".into());
        vec![]
    });
    if let Some(v) = message_rule_violation(&msg) {
        bad.push(format!("{v}: {:?}", String::from_utf8_lossy(&msg)));
    }
    rec.violations.lock().unwrap().extend(bad);
    rec.messages.lock().unwrap().push(Message {
        status,
        category,
        text: msg,
    });
}

/// The FMI 3.0 logger (fmi3LogMessageCallback): checks each call against the recorder its
/// environment names: a live environment, a declared category, a status that is an
/// fmi3Status, and a message (plain text in FMI 3.0, no printf format) that names the instance,
/// which the FMI 3.0 callback is not given otherwise.
///
/// # Safety
/// `env` is any pointer (only live recorders are dereferenced); `category` and `message` are
/// NULL or NUL-terminated strings, as the FMU passes them.
pub unsafe extern "C" fn strict_logger3(
    env: *mut c_void,
    status: de_actuator::fmi3::types::Status,
    category: *const c_char,
    message: *const c_char,
) {
    if !LIVE_ENVS.lock().unwrap().contains(&(env as usize)) {
        FOREIGN_ENV_CALLS.lock().unwrap().push(format!(
            "fmi3 logger called with instanceEnvironment {env:?}"
        ));
        return;
    }
    // SAFETY: a live recorder (checked above), alive as long as its instance.
    let rec = unsafe { &*(env as *const Recorder) };
    let mut bad = Vec::new();
    let text = |p: *const c_char| {
        // SAFETY: the FMU passes NUL-terminated strings (or NULL, checked).
        (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_bytes().to_vec())
    };
    // A value outside the enum would already be undefined behaviour on the FMU's side; read
    // it as the integer it is.
    let code = status as i32;
    if !(0..=4).contains(&code) {
        bad.push(format!("status {code} is not an fmi3Status"));
    }
    let category = text(category).unwrap_or_else(|| {
        bad.push("category is NULL".into());
        vec![]
    });
    if !de_actuator::log::LOG_CATEGORIES
        .iter()
        .any(|c| c.0.as_bytes() == category)
    {
        bad.push(format!(
            "category {:?} is not declared",
            String::from_utf8_lossy(&category)
        ));
    }
    let msg = text(message).unwrap_or_else(|| {
        bad.push("message is NULL".into());
        vec![]
    });
    let name = format!("{}: ", String::from_utf8_lossy(&rec.name));
    if !msg.windows(name.len()).any(|w| w == name.as_bytes()) {
        bad.push(format!(
            "message does not name the instance {name:?}: {:?}",
            String::from_utf8_lossy(&msg)
        ));
    }
    rec.violations.lock().unwrap().extend(bad);
    rec.messages.lock().unwrap().push(Message {
        status: code,
        category,
        text: msg,
    });
}

// ---- the string targets' helpers (`strings`, `fmi3_strings`) ----

/// `b` as C reads it: cut at its first NUL byte.
pub fn cstring(mut b: Vec<u8>) -> CString {
    if let Some(n) = b.iter().position(|&c| c == 0) {
        b.truncate(n);
    }
    CString::new(b).expect("cut at the first NUL")
}

/// Whether `needle` occurs in `hay` (an empty needle always does).
pub fn contains(hay: &[u8], needle: &[u8]) -> bool {
    needle.is_empty() || hay.windows(needle.len()).any(|w| w == needle)
}

/// The logger rules held for `rec`'s instance: no violation recorded, and no logger call with
/// an environment that was not a live one.
pub fn check_log(rec: &Recorder) {
    let v = rec.violations();
    assert!(v.is_empty(), "logger rules broken: {v:?}");
    let f = FOREIGN_ENV_CALLS.lock().unwrap().clone();
    assert!(f.is_empty(), "{f:?}");
}

/// The GUID or instantiationToken argument of an instantiation, by `how` (0-3): `ok` itself,
/// `ok` with one byte changed or appended, arbitrary bytes, or NULL (None).
pub fn identity_bytes(r: &mut Reader, how: u8, ok: &[u8]) -> Option<Vec<u8>> {
    match how & 3 {
        0 => Some(ok.to_vec()),
        1 => {
            let mut g = ok.to_vec();
            let at = r.u8() as usize % (g.len() + 1);
            let b = r.u8();
            if at == g.len() {
                g.push(b);
            } else {
                g[at] = b;
            }
            Some(g)
        }
        2 => Some(r.bytes(64)),
        _ => None,
    }
}

/// The value references of the plant's Real variables that `kind` selects (both faces share
/// the plant's table and value references).
pub fn real_vrs(kind: fn(&de_actuator::variables::Var) -> bool) -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| matches!(v.kind, de_actuator::variables::Kind::Real { .. }) && kind(v))
        .map(|v| v.vr)
        .collect()
}

/// A refused call's message (`text`, unescaped) names the function and, where the label is
/// UTF-8, carries the label (the instance's messages keep it); `raw` is the message as
/// logged, for the assertion's text.
pub fn check_refusal_message(text: &[u8], raw: &[u8], function: &[u8], label: &[u8]) {
    assert!(
        contains(text, function),
        "{:?}",
        String::from_utf8_lossy(raw)
    );
    if std::str::from_utf8(label).is_ok() {
        assert!(
            contains(text, label),
            "label lost: {:?}",
            String::from_utf8_lossy(raw)
        );
    }
}

/// Whether every category is one the FMU declares (SetDebugLogging accepts exactly those).
pub fn categories_declared(cats: &[CString]) -> bool {
    cats.iter().all(|s| {
        de_actuator::log::LOG_CATEGORIES
            .iter()
            .any(|k| k.0.as_bytes() == s.as_bytes())
    })
}

// ---- the restore-then-step frame of the FMU-state targets (`fmu_state`, `fmi3_fmu_state`) ----

/// The FMU-state functions of one face, on one instance, as [`deserialize_then_run`] calls
/// them. Every call but the deserialization under test must succeed.
pub trait StateFace {
    /// The face's FMU-state handle.
    type State: Copy + PartialEq + std::fmt::Debug;
    /// The null handle.
    const NULL: Self::State;
    /// Get(FMU)State into `s` (a new handle, or the one in `s`).
    fn get_state(&self, s: &mut Self::State);
    /// The bytes of state `s` (SerializedFMUstateSize, then SerializeFMUstate).
    fn serialize(&self, s: Self::State) -> Vec<u8>;
    /// DeSerializeFMUstate of `b` into `s`: true for OK, false for Error; any other status
    /// breaks the oracle (panics).
    fn deserialize(&self, b: &[u8], s: &mut Self::State) -> bool;
    /// Free(FMU)State of `s`.
    fn free_state(&self, s: &mut Self::State);
    /// The instance's own state, serialized: what "unchanged" is compared by.
    fn own_state(&self) -> Vec<u8> {
        let mut s = Self::NULL;
        self.get_state(&mut s);
        let b = self.serialize(s);
        self.free_state(&mut s);
        b
    }
}

// The handles go to the FMU, which checks them (an unknown one is refused, not dereferenced).
#[allow(clippy::not_unsafe_ptr_arg_deref)]
impl StateFace for common::Fmu {
    type State = Fmi2FmuState;
    const NULL: Fmi2FmuState = std::ptr::null_mut();
    fn get_state(&self, s: &mut Fmi2FmuState) {
        use de_actuator::fmi2::exports::fmi2GetFMUstate;
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, s) }, Status::Ok);
    }
    fn serialize(&self, s: Fmi2FmuState) -> Vec<u8> {
        use de_actuator::fmi2::exports::{fmi2SerializeFMUstate, fmi2SerializedFMUstateSize};
        let mut n = 0;
        let st = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) };
        assert_eq!(st, Status::Ok, "the size of an accepted state");
        let mut b = vec![0u8; n];
        let st = unsafe { fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr() as *mut Fmi2Byte, n) };
        assert_eq!(st, Status::Ok, "serializing after the size was given");
        b
    }
    fn deserialize(&self, b: &[u8], s: &mut Fmi2FmuState) -> bool {
        use de_actuator::fmi2::exports::fmi2DeSerializeFMUstate;
        let st =
            unsafe { fmi2DeSerializeFMUstate(self.c, b.as_ptr() as *const Fmi2Byte, b.len(), s) };
        match st {
            Status::Ok => true,
            Status::Error => false,
            other => panic!("fmi2DeSerializeFMUstate returned {other:?}"),
        }
    }
    fn free_state(&self, s: &mut Fmi2FmuState) {
        use de_actuator::fmi2::exports::fmi2FreeFMUstate;
        assert_eq!(unsafe { fmi2FreeFMUstate(self.c, s) }, Status::Ok);
    }
}

// The handles go to the FMU, which checks them (an unknown one is refused, not dereferenced).
#[allow(clippy::not_unsafe_ptr_arg_deref)]
impl StateFace for fmi3_call_model::Inst {
    type State = de_actuator::fmi3::types::Fmi3FmuState;
    const NULL: Self::State = std::ptr::null_mut();
    fn get_state(&self, s: &mut Self::State) {
        use de_actuator::fmi3::{exports::fmi3GetFMUState, types::Status as S3};
        assert_eq!(unsafe { fmi3GetFMUState(self.c, s) }, S3::Ok);
    }
    fn serialize(&self, s: Self::State) -> Vec<u8> {
        use de_actuator::fmi3::exports::{fmi3SerializeFMUState, fmi3SerializedFMUStateSize};
        use de_actuator::fmi3::types::Status as S3;
        let mut n = 0;
        let st = unsafe { fmi3SerializedFMUStateSize(self.c, s, &mut n) };
        assert_eq!(st, S3::Ok, "the size of an accepted state");
        let mut b = vec![0u8; n];
        let st = unsafe { fmi3SerializeFMUState(self.c, s, b.as_mut_ptr(), n) };
        assert_eq!(st, S3::Ok, "serializing after the size was given");
        b
    }
    fn deserialize(&self, b: &[u8], s: &mut Self::State) -> bool {
        use de_actuator::fmi3::{exports::fmi3DeserializeFMUState, types::Status as S3};
        match unsafe { fmi3DeserializeFMUState(self.c, b.as_ptr(), b.len(), s) } {
            S3::Ok => true,
            S3::Error => false,
            other => panic!("fmi3DeserializeFMUState returned {other:?}"),
        }
    }
    fn free_state(&self, s: &mut Self::State) {
        use de_actuator::fmi3::{exports::fmi3FreeFMUState, types::Status as S3};
        assert_eq!(unsafe { fmi3FreeFMUState(self.c, s) }, S3::Ok);
    }
}

/// The oracle of a deserialization, shared by the FMU-state targets of both faces: `bytes`
/// given to DeSerializeFMUstate of instance `a` (into a new handle, or with `overwrite` into
/// an existing one). Refused: the handle is as it was, an overwritten one still holds its
/// state. Accepted: the state re-serializes to bytes that deserialize to the same bytes
/// again; `run` (set it, then step as a state the FMU could produce, returning a trace) gives
/// the same trace in `a` and in a `second` instance. Either way `a`'s own state is
/// byte-identical before and after the call, and no handle of the frame is left.
pub fn deserialize_then_run<F: StateFace>(
    a: &F,
    bytes: &[u8],
    overwrite: bool,
    run: impl Fn(&F, F::State) -> Vec<u64>,
    second: impl FnOnce() -> F,
) {
    let before = a.own_state();
    let mut existing = F::NULL;
    let existing_bytes = overwrite.then(|| {
        a.get_state(&mut existing);
        a.serialize(existing)
    });
    let mut state = existing;
    let accepted = a.deserialize(bytes, &mut state);
    assert_eq!(
        a.own_state(),
        before,
        "DeserializeFMUstate changed the instance"
    );
    if accepted {
        assert!(state != F::NULL);
        // Round trip: what was accepted serializes to bytes that are accepted and reproduce
        // themselves.
        let b1 = a.serialize(state);
        let mut again = F::NULL;
        assert!(
            a.deserialize(&b1, &mut again),
            "re-serialized state refused"
        );
        assert_eq!(a.serialize(again), b1, "re-serialized state differs");
        a.free_state(&mut again);
        // Stepping like a state the FMU could produce, twice: in this instance and another.
        let ta = run(a, state);
        let b = second();
        let tb = run(&b, state);
        assert!(ta == tb, "two instances restored from one state diverge");
    } else {
        assert_eq!(state, existing, "a refused state changed the handle");
        if let Some(b) = &existing_bytes {
            assert_eq!(
                &a.serialize(state),
                b,
                "a refused state overwrote the existing one"
            );
        }
    }
    if state != F::NULL {
        a.free_state(&mut state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_rules() {
        assert_eq!(message_rule_violation(b"a %% b ## c #r12# d"), None);
        assert!(message_rule_violation(b"50% done").is_some());
        assert!(message_rule_violation(b"issue #7").is_some());
        assert!(message_rule_violation(b"#x1#").is_some());
        assert!(message_rule_violation(b"#r#").is_some());
        assert_eq!(unescape(b"a %% b ## c"), b"a % b # c");
    }

    /// An edited payload, resealed, reaches the payload decoder: the envelope checks pass.
    #[test]
    fn reseal_lets_an_edit_through_the_envelope() {
        use de_actuator::fmi2::exports::*;
        let f = common::Fmu::started(&[], &[]);
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        let mut n = 0;
        let mut b;
        unsafe {
            assert_eq!(fmi2GetFMUstate(f.c, &mut s), Status::Ok);
            assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut n), Status::Ok);
            b = vec![0u8; n];
            let p = b.as_mut_ptr() as *mut Fmi2Byte;
            assert_eq!(fmi2SerializeFMUstate(f.c, s, p, n), Status::Ok);
            assert_eq!(fmi2FreeFMUstate(f.c, &mut s), Status::Ok);
        }
        // Drop the last payload byte, then reseal: the length and the checksum fit again.
        b.remove(n - 5);
        let deser = |b: &[u8]| {
            let mut s: Fmi2FmuState = std::ptr::null_mut();
            let st = unsafe {
                fmi2DeSerializeFMUstate(f.c, b.as_ptr() as *const Fmi2Byte, b.len(), &mut s)
            };
            if !s.is_null() {
                unsafe { fmi2FreeFMUstate(f.c, &mut s) };
            }
            (st, f.last_message())
        };
        let (st, m) = deser(&b);
        assert_eq!(st, Status::Error);
        assert!(
            m.contains("checksum")
                || m.contains("payload length")
                || m.contains("truncated")
                || m.contains("bytes"),
            "{m}"
        );
        reseal(&mut b);
        let (st, m) = deser(&b);
        assert_eq!(st, Status::Error);
        assert!(
            m.contains("payload does not decode") || m.contains("decode"),
            "{m}"
        );
        assert!(!m.contains("checksum"), "{m}");
    }

    /// The FMI 3.0 decoder reads back what its encoder wrote, for every kind the seeds use.
    #[test]
    fn fmi3_encode_decode_round_trip() {
        use fmi3_call_model::{Arr as A, Bytes as B, Op as O};
        let ops = vec![
            (false, O::EnterInit),
            (true, O::SerializeRoundTrip),
            (
                false,
                O::SetFloat64(vec![3, 77], vec![1.5, f64::INFINITY], A::Some),
            ),
            (true, O::SetTimeTo(9e-4)),
            (true, O::SetTimeTo(0.0)),
            // Past the first sample: written as the value itself.
            (true, O::SetTimeTo(1.5e-3)),
            (true, O::SetTimeTo(2.5e-3)),
            (true, O::SetStatesTo(vec![0.001; N_STATES], A::Some)),
            (true, O::SetStatesTo(vec![-2.0; 3], A::Some)),
            (false, O::GetArray(3, N_STATES)),
            (true, O::GetArray(1, N_EVENT_INDICATORS)),
            (false, O::Deserialize(B::Good)),
            (false, O::NotOffered(5)),
            (true, O::NoSuchType(7, Some(12), 1)),
            (false, O::NoSuchType(16, None, 0)),
            (true, O::DirectionalDerivative(5, 9, -2.0)),
            (false, O::Completed),
        ];
        let back = decode_fmi3_ops(&encode_fmi3_ops(&ops));
        assert_eq!(format!("{ops:?}"), format!("{back:?}"));
    }

    /// An FMI 3.0 state edited and resealed after the instantiationToken reaches the payload
    /// decoder, as the FMI 2.0 one does after the GUID.
    #[test]
    fn reseal_for_the_fmi3_token() {
        use de_actuator::fmi3::exports::*;
        use de_actuator::fmi3::model_description::instantiation_token;
        use de_actuator::fmi3::types::Status as S3;
        static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());
        unsafe extern "C" fn record(_: *mut c_void, _: S3, _: *const c_char, m: *const c_char) {
            let m = unsafe { CStr::from_ptr(m) }.to_string_lossy().into_owned();
            LOG.lock().unwrap().push(m);
        }
        let name = c"reseal3";
        let token = std::ffi::CString::new(instantiation_token()).unwrap();
        unsafe {
            let c = fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(record),
                None,
            );
            assert!(!c.is_null());
            let mut h = std::ptr::null_mut();
            assert_eq!(fmi3GetFMUState(c, &mut h), S3::Ok);
            let mut n = 0;
            assert_eq!(fmi3SerializedFMUStateSize(c, h, &mut n), S3::Ok);
            let mut b = vec![0u8; n];
            assert_eq!(fmi3SerializeFMUState(c, h, b.as_mut_ptr(), n), S3::Ok);
            assert_eq!(fmi3FreeFMUState(c, &mut h), S3::Ok);
            b.remove(n - 5);
            let deser = |b: &[u8]| {
                let mut h = std::ptr::null_mut();
                let s = fmi3DeserializeFMUState(c, b.as_ptr(), b.len(), &mut h);
                assert!(h.is_null());
                (s, LOG.lock().unwrap().last().cloned().unwrap_or_default())
            };
            let (s, m) = deser(&b);
            assert_eq!(s, S3::Error);
            assert!(!m.contains("decode"), "{m}");
            reseal_for(&mut b, instantiation_token().as_bytes());
            let (s, m) = deser(&b);
            assert_eq!(s, S3::Error);
            assert!(m.contains("decode") && !m.contains("checksum"), "{m}");
            fmi3FreeInstance(c);
        }
    }

    #[test]
    fn encode_decode_round_trip() {
        let ops = vec![
            Op::Instantiate(0, 3),
            Op::Setup(0, 0.5),
            Op::EnterInit(0),
            Op::SetReal(
                0,
                vec![(Vr::Valid(3), 1.25), (Vr::Raw(77), f64::INFINITY)],
                Arr::Some,
            ),
            Op::ExitInit(0),
            Op::DoStep(1, None, 1e-3),
            Op::GetState(1, 2),
            Op::Serialize(0, 2, false),
            Op::Deserialize(1, Bytes::Good),
            Op::Instantiate(1, 3),
            Op::SetTime(1, 0.25),
            Op::SetContinuousStates(1, vec![0.001; N_STATES], Arr::Some),
            Op::GetDerivatives(1, N_STATES),
            Op::GetEventIndicators(0, 3),
            Op::DirectionalDerivative(1, Vr::Valid(7), Vr::Raw(5), -2.0),
        ];
        let back = decode_ops(&encode_ops(&ops));
        assert_eq!(format!("{ops:?}"), format!("{back:?}"));
    }
}
