//! Random call sequences through the FMI 3.0 C ABI (proptest), a Co-Simulation and a Model
//! Exchange instance side by side, checked against the oracle of the FMI 3.0 state machine in
//! `tests/common/fmi3_call_model.rs` (written from the standard's tables, sections 3.2 and 4.2,
//! independently of `src/fmi3/states.rs`, and shared with the fuzz target
//! `fuzz/fuzz_targets/fmi3_call_sequence.rs`): every call returns fmi3OK where the standard
//! allows it in the current state and fmi3Error where it does not, the state moves as the
//! standard says, nothing returns fmi3Fatal, FMU states restore the call state, every instance
//! once reset runs as a fresh one, and no state handle is left behind.
//!
//! Budget: `FMI3_CALL_SEQUENCE_CASES` sequences (default 200) of 20 to 120 calls.

#[path = "common/fmi3_call_model.rs"]
mod fmi3_call_model;

use fmi3_call_model::{run_sequence, Op, References};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// One of the model's calls without arguments, on the Co-Simulation (false) or the Model
/// Exchange (true) instance.
fn op() -> impl Strategy<Value = (bool, Op)> {
    use Op::*;
    let ops = prop_oneof![
        Just(EnterInit),
        Just(ExitInit),
        Just(DoStep),
        Just(DoStep),
        Just(Terminate),
        Just(Reset),
        Just(GetOutput),
        Just(SetInput),
        Just(SetParameter),
        Just(UpdateDiscrete),
        Just(EnterContinuous),
        Just(EnterEvent),
        Just(SetTime),
        Just(GetStates),
        Just(SetStates),
        Just(Derivatives),
        Just(SaveState),
        Just(RestoreState),
        Just(SerializeRoundTrip),
    ];
    (any::<bool>(), ops)
}

/// The tests of this binary one at a time: `run_sequence` counts every live state handle.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn event_checks() -> (usize, usize) {
    use std::sync::atomic::Ordering::Relaxed;
    (
        fmi3_call_model::EVENT_CHECKS_EXACT.load(Relaxed),
        fmi3_call_model::EVENT_CHECKS_EITHER.load(Relaxed),
    )
}

/// Model Exchange times set before, at and past the next time event (the fuzz seed
/// `fmi3_call_sequence/time_events`): fmi3SetTime is fmi3OK past the event too;
/// fmi3CompletedIntegratorStep asks for event mode exactly past it and warns exactly at the
/// first completed step past it (again after an FMU state is restored, and for the next
/// event), through an FMU state and without the first event update (initialization took the
/// samples at the start, the next event is at 1 ms). The model knows the event at each of
/// these calls.
#[test]
fn set_time_and_completed_integrator_step_follow_the_next_time_event() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ops = fmi3_call_model::time_events_sequence();
    let (exact0, either0) = event_checks();
    let references = References::new();
    run_sequence(&ops, Some(&references)).unwrap_or_else(|e| panic!("{e}"));
    let (exact, either) = event_checks();
    // Two per Completed (its status and enterEventMode), exact but three: the two of the
    // Completed at the event at 1 ms (within 1e-9 s of the event the FMU may take a time on
    // either side: either) and the status of the next one past it (the FMU may have told the
    // event already at 1 ms).
    assert_eq!(
        (exact - exact0, either - either0),
        (13, 3),
        "exact and either checks"
    );
}

/// The getters of the types this FMU has no variable of (Float32 ... UInt64, Binary, Clock)
/// refuse every value reference and write nothing into the values (nor the Binary sizes),
/// with nValues 0 to 2, in each interface and from Initialization Mode on; with no value
/// references and nValues = 0 they succeed, still writing nothing.
#[test]
fn getters_of_absent_types_write_nothing() {
    use Op::*;
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut ops = vec![];
    for me in [false, true] {
        ops.extend([(me, EnterInit)]);
        for k in 0..fmi3_call_model::NO_SUCH_TYPE_FUNCTIONS / 2 {
            for n in 0..3 {
                ops.push((me, NoSuchType(k, Some(1), n)));
                ops.push((me, NoSuchType(k, None, n)));
            }
        }
        ops.push((me, ExitInit));
        for k in 0..fmi3_call_model::NO_SUCH_TYPE_FUNCTIONS / 2 {
            ops.push((me, NoSuchType(k, Some(u32::MAX), 2)));
        }
    }
    run_sequence(&ops, None).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn random_call_sequences_follow_the_fmi3_state_machine() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let cases = std::env::var("FMI3_CALL_SEQUENCE_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x3f3f_3003),
        ..Config::default()
    });
    let reference = References::new();
    let result = runner.run(&proptest::collection::vec(op(), 20..120), |ops| {
        run_sequence(&ops, Some(&reference)).map_err(TestCaseError::fail)
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}
