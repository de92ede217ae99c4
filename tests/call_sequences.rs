//! Random call sequences through the C ABI (proptest), Co-Simulation and Model Exchange
//! instances side by side: random fmi2 functions in random states,
//! random and out-of-range value references, NaN/Inf/huge/negative values, NULL pointers, zero
//! and huge counts, bad step sizes, states freed twice or by another instance, and random or
//! corrupted serialized bytes.
//!
//! Checked on every call: no crash, no fmi2Fatal (a caught panic), fmi2Error for every call in a
//! state where the standard forbids it, and the state machine moves as the standard says. At
//! the end of every sequence each instance is reset and must then run bit-identically to a fresh
//! one, and no FMU state handle is left behind.
//!
//! The budget is `CALL_SEQUENCE_CASES` sequences (default 600) of 50 to 300 calls: at least
//! 100,000 calls. A longer run: `CALL_SEQUENCE_CASES=20000 cargo test --release --test call_sequences`.
//!
//! The model and its checks are in `tests/common/call_model.rs`, shared with the fuzz target
//! `fuzz/fuzz_targets/call_sequence.rs`; this file only generates the sequences.

#[path = "common/call_model.rs"]
mod call_model;
mod common;

use call_model::{run_sequence, Arr, Bytes, Op, References, Vr};
use de_actuator::sim::{N_EVENT_INDICATORS, N_STATES};
use de_actuator::variables::VARIABLES;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(f64::NAN),
        2 => Just(f64::INFINITY),
        2 => Just(f64::NEG_INFINITY),
        2 => Just(0.0),
        2 => Just(-1.0),
        2 => Just(1e300),
        2 => Just(-1e300),
        1 => Just(1e-300),
        1 => Just(f64::MIN_POSITIVE),
        10 => -10.0f64..10.0,
        6 => 0.0f64..7000.0,
    ]
}

fn vr() -> impl Strategy<Value = Vr> {
    prop_oneof![
        8 => (0usize..VARIABLES.len()).prop_map(Vr::Valid),
        1 => any::<u32>().prop_map(Vr::Raw),
        1 => prop_oneof![Just(u32::MAX), Just(0u32), Just(99u32), Just(1000u32)].prop_map(Vr::Raw),
    ]
}

fn arr() -> impl Strategy<Value = Arr> {
    prop_oneof![
        9 => Just(Arr::Some),
        1 => prop_oneof![Just(1usize), Just(7usize), Just(usize::MAX), Just(1usize << 40)].prop_map(Arr::Null),
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        10 => Just(1e-3),
        4 => 1e-5f64..0.05,
        1 => Just(0.0),
        1 => Just(-1e-3),
        1 => Just(1e300),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e9),
    ]
}

fn bytes() -> impl Strategy<Value = Bytes> {
    prop_oneof![
        3 => Just(Bytes::Good),
        3 => any::<usize>().prop_map(Bytes::Flip),
        2 => any::<usize>().prop_map(Bytes::Truncate),
        2 => proptest::collection::vec(any::<u8>(), 0..600).prop_map(Bytes::Garbage),
        1 => Just(Bytes::Empty),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let i = 0usize..2;
    let s = 0usize..4;
    prop_oneof![
        3 => (i.clone(), 0u8..8).prop_map(|(i, v)| Op::Instantiate(i, v)),
        1 => i.clone().prop_map(Op::Free),
        3 => (i.clone(), prop_oneof![4 => Just(0.0), 1 => value()]).prop_map(|(i, t)| Op::Setup(i, t)),
        4 => i.clone().prop_map(Op::EnterInit),
        4 => i.clone().prop_map(Op::ExitInit),
        1 => i.clone().prop_map(Op::Terminate),
        1 => i.clone().prop_map(Op::Reset),
        10 => (i.clone(), proptest::collection::vec((vr(), value()), 0..4), arr())
            .prop_map(|(i, v, a)| Op::SetReal(i, v, a)),
        2 => (i.clone(), vr(), prop_oneof![Just(i32::MIN), Just(-1), Just(0), Just(1), Just(2), Just(3), Just(4), Just(i32::MAX)])
            .prop_map(|(i, v, x)| Op::SetInteger(i, v, x)),
        2 => (i.clone(), vr(), prop_oneof![Just(0), Just(1), Just(2), Just(-7)]).prop_map(|(i, v, x)| Op::SetBoolean(i, v, x)),
        1 => (i.clone(), vr(), any::<bool>()).prop_map(|(i, v, n)| Op::SetString(i, v, n)),
        6 => (i.clone(), proptest::collection::vec(vr(), 0..6), arr()).prop_map(|(i, v, a)| Op::GetReal(i, v, a)),
        1 => (i.clone(), vr()).prop_map(|(i, v)| Op::GetInteger(i, v)),
        1 => (i.clone(), vr()).prop_map(|(i, v)| Op::GetBoolean(i, v)),
        1 => (i.clone(), vr()).prop_map(|(i, v)| Op::GetString(i, v)),
        20 => (i.clone(), prop_oneof![9 => Just(None), 1 => value().prop_map(Some)], step_size())
            .prop_map(|(i, t, h)| Op::DoStep(i, t, h)),
        1 => i.clone().prop_map(Op::CancelStep),
        2 => (i.clone(), -1i32..5).prop_map(|(i, k)| Op::Status(i, k)),
        2 => (i.clone(), vr(), -1i32..4, value()).prop_map(|(i, v, o, x)| Op::InputDerivative(i, v, o, x)),
        2 => (i.clone(), vr(), -1i32..4).prop_map(|(i, v, o)| Op::OutputDerivative(i, v, o)),
        4 => (i.clone(), s.clone()).prop_map(|(i, s)| Op::GetState(i, s)),
        4 => (i.clone(), s.clone()).prop_map(|(i, s)| Op::SetState(i, s)),
        3 => (i.clone(), s.clone()).prop_map(|(i, s)| Op::FreeState(i, s)),
        3 => (i.clone(), s.clone(), any::<bool>()).prop_map(|(i, s, small)| Op::Serialize(i, s, small)),
        3 => (i.clone(), bytes()).prop_map(|(i, b)| Op::Deserialize(i, b)),
        1 => (i.clone(), any::<bool>(), 0u8..4).prop_map(|(i, on, c)| Op::DebugLogging(i, on, c)),
        // Model Exchange calls, also on Co-Simulation instances (where each is an error).
        4 => i.clone().prop_map(Op::EnterEventMode),
        4 => i.clone().prop_map(Op::NewDiscreteStates),
        4 => i.clone().prop_map(Op::EnterContinuousTimeMode),
        2 => i.clone().prop_map(Op::CompletedIntegratorStep),
        4 => (i.clone(), prop_oneof![6 => 0.0f64..0.5, 1 => value()]).prop_map(|(i, t)| Op::SetTime(i, t)),
        4 => (i.clone(), proptest::collection::vec(prop_oneof![6 => -0.01f64..0.01, 1 => value()], 0..10), arr())
            .prop_map(|(i, x, a)| Op::SetContinuousStates(i, x, a)),
        4 => (i.clone(), prop_oneof![8 => Just(N_STATES), 1 => 0usize..12]).prop_map(|(i, n)| Op::GetDerivatives(i, n)),
        2 => (i.clone(), prop_oneof![8 => Just(N_EVENT_INDICATORS), 1 => 0usize..4]).prop_map(|(i, n)| Op::GetEventIndicators(i, n)),
        2 => (i.clone(), prop_oneof![8 => Just(N_STATES), 1 => 0usize..12]).prop_map(|(i, n)| Op::GetContinuousStates(i, n)),
        1 => (i.clone(), prop_oneof![8 => Just(N_STATES), 1 => 0usize..12]).prop_map(|(i, n)| Op::GetNominals(i, n)),
        2 => (i, vr(), vr(), value()).prop_map(|(i, u, k, d)| Op::DirectionalDerivative(i, u, k, d)),
    ]
}

#[test]
fn random_call_sequences() {
    let cases: u32 = std::env::var("CALL_SEQUENCE_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600);
    let reference = References::new();
    // A fixed seed: CI runs the same sequences every time; CALL_SEQUENCE_SEED explores others.
    let seed: u64 = std::env::var("CALL_SEQUENCE_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2026);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..Config::default()
    });
    // This binary runs one test at a time, as run_sequence's handle check needs.
    let result = runner.run(&proptest::collection::vec(op(), 50..300), |ops| {
        run_sequence(&ops, &reference).map_err(TestCaseError::fail)
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let n = call_model::calls();
    eprintln!("random_call_sequences: {cases} sequences, {n} calls, no crash");
    // The time-event checks are exact wherever the model knows the next event.
    let exact = call_model::EVENT_CHECKS_EXACT.load(std::sync::atomic::Ordering::Relaxed);
    let either = call_model::EVENT_CHECKS_EITHER.load(std::sync::atomic::Ordering::Relaxed);
    eprintln!("time-event checks of CompletedIntegratorStep: {exact} exact, {either} either");
    if cases >= 600 {
        assert!(n >= 100_000, "only {n} calls");
    }
}
