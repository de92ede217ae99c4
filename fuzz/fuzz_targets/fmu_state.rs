//! Fuzz target 1: fmi2DeSerializeFMUstate on arbitrary bytes, then a few steps.
//!
//! Input: one flags byte, then the bytes handed to fmi2DeSerializeFMUstate. Flags: bit 0 reseals
//! the envelope (payload length and CRC-32 rewritten, so that edits reach the payload decoder);
//! bits 1-3 the number of steps (0-7); bits 4-5 the step size (1 ms, 0.1 ms, 10 ms, 50 ms);
//! bit 6 deserializes into an existing state (overwrite) instead of a new one. The seeds are
//! states the FMU itself produced (`examples/gen_seeds.rs`, run before fuzzing), so the target
//! does not depend on the payload's data format.
//!
//! Oracle: the call returns fmi2OK or fmi2Error, nothing else. Refused: no state is created or
//! changed, and the instance is unchanged (its own serialized state is byte-identical). Accepted:
//! the state re-serializes to bytes that deserialize to the same bytes again; it can be set;
//! then, as a state the FMU could produce, every Real output is finite right after the restore
//! and after every step, the controller's held samples and estimates included; a step returns
//! fmi2OK or fmi2Discard, or fmi2Error only for a documented reason (the call state it was
//! saved in, the stop time, too many substeps); |delta| < d and the parameters stay as they
//! were, time advances by the step (to the grid tolerance, `common::oracle::step_end_ok`), and
//! a second instance restored from the same state runs bit-identically.
#![no_main]

use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::fmu_state;
use de_actuator::variables::Causality;
use de_actuator_fuzz::{common, deserialize_then_run, real_vrs, reseal};
use libfuzzer_sys::fuzz_target;

/// The documented reasons a step from an accepted state is refused (fmi2Error), by the words
/// of their messages: a call state that does not step (stepFailed, terminated, as saved), a
/// step past the stop time, a step that would take too many substeps.
const DOCUMENTED_REFUSALS: [&str; 3] = [
    "called in state",
    "ends after stopTime",
    "would take more than",
];

fn get(c: Fmi2Component, vrs: &[u32]) -> (Status, Vec<f64>) {
    let mut out = vec![f64::NAN; vrs.len()];
    let s = unsafe { fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
    (s, out)
}

fn time(c: Fmi2Component) -> Option<f64> {
    let mut t = f64::NAN;
    (unsafe { fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) } == Status::Ok).then_some(t)
}

/// Every Real output of `c` is finite; `when` says where, for the message.
fn assert_outputs_finite(c: Fmi2Component, outputs: &[u32], when: &str) -> Vec<f64> {
    let (s, y) = get(c, outputs);
    assert_eq!(s, Status::Ok, "outputs {when}");
    for (v, x) in outputs.iter().zip(&y) {
        assert!(x.is_finite(), "output vr {v} = {x} {when}");
    }
    y
}

/// What one instance did from the restored state: statuses and output bits of every step.
fn run_from(f: &common::Fmu, state: Fmi2FmuState, steps: usize, h: f64) -> Vec<u64> {
    let c = f.c;
    assert_eq!(unsafe { fmi2SetFMUstate(c, state) }, Status::Ok);
    let outputs = real_vrs(|v| v.causality == Causality::Output);
    let params = real_vrs(|v| v.causality == Causality::Parameter);
    let mut trace = vec![];
    // A state before the run: initialize it (the parameters may be refused there, as through
    // the API); a state with a run answers fmi2GetRealStatus.
    if time(c).is_none() {
        let enter = unsafe { fmi2EnterInitializationMode(c) };
        assert!(
            matches!(enter, Status::Ok | Status::Error),
            "enter: {enter:?}"
        );
        let exit = unsafe { fmi2ExitInitializationMode(c) };
        assert!(matches!(exit, Status::Ok | Status::Error), "exit: {exit:?}");
        trace.push(exit as u64);
        if exit != Status::Ok {
            return trace;
        }
    }
    // The outputs right after a restore are the saved values: finite, as every output of a
    // run is (the decoder refuses others).
    assert_outputs_finite(c, &outputs, "of a restored run");
    let (s, p0) = get(c, &params);
    assert_eq!(s, Status::Ok);
    let param = |vr: u32| p0[params.iter().position(|&v| v == vr).unwrap()];
    let d = param(de_actuator::variables::vr::D);
    let max_step = param(de_actuator::variables::vr::SOLVER_MAX_STEP);
    for _ in 0..steps {
        let t = time(c).expect("a run has a time");
        let s = unsafe { fmi2DoStep(c, t, h, 1) };
        trace.push(s as u64);
        // Every output finite after every step, whatever its status: the plant's, and the
        // controller's held samples and estimates (est.*, delta_meas, F_int_meas) too.
        let y = assert_outputs_finite(c, &outputs, &format!("after a step from t = {t}: {s:?}"));
        let delta = y[outputs
            .iter()
            .position(|&v| v == de_actuator::variables::vr::DELTA)
            .unwrap()];
        assert!(delta.abs() < d, "|delta| = {delta} >= d = {d}");
        assert_eq!(
            get(c, &params)
                .1
                .iter()
                .map(|x| x.to_bits())
                .collect::<Vec<_>>(),
            p0.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            "parameters changed"
        );
        trace.extend(y.iter().map(|x| x.to_bits()));
        let now = time(c).expect("time after a step");
        match s {
            // The FMU keeps time on its substep grid (`common::oracle::step_end_ok`).
            Status::Ok => assert!(
                common::oracle::step_end_ok(t, h, now, max_step),
                "time {now} after a step of {h} from {t}"
            ),
            Status::Discard => {
                // Inside the step, or at its end on the FMU's grid (a run that ends at the end
                // of a step, finding 11's checks): within the grid tolerance of t + h.
                assert!(
                    now >= t && (now <= t + h || common::oracle::step_end_ok(t, h, now, max_step)),
                    "last successful time {now} outside [{t}, {}]",
                    t + h
                );
                let again = unsafe { fmi2DoStep(c, now, h, 1) };
                assert_eq!(again, Status::Error, "doStep in stepFailed");
                break;
            }
            // Refused only for a documented reason (the call state the run was saved in,
            // stepFailed or terminated; the stop time; too many substeps): nothing moved.
            Status::Error => {
                assert_eq!(now, t, "a refused step moved time");
                let m = f.last_message();
                assert!(
                    DOCUMENTED_REFUSALS.iter().any(|r| m.contains(r)),
                    "a step from an accepted state refused for no documented reason: {m}"
                );
                break;
            }
            other => panic!("doStep returned {other:?}"),
        }
    }
    trace
}

fuzz_target!(|data: &[u8]| {
    let Some((&flags, bytes)) = data.split_first() else {
        return;
    };
    let mut bytes = bytes.to_vec();
    if flags & 1 == 1 {
        reseal(&mut bytes);
    }
    let steps = ((flags >> 1) & 7) as usize;
    let h = [1e-3, 1e-4, 1e-2, 0.05][((flags >> 4) & 3) as usize];
    let overwrite = flags & 0x40 != 0;

    let a = common::Fmu::started(&[], &[]);
    assert_eq!(a.step(0.0, 1e-3), Status::Ok);
    deserialize_then_run(
        &a,
        &bytes,
        overwrite,
        |f, state| run_from(f, state, steps, h),
        common::Fmu::new,
    );
    drop(a);
    assert!(fmu_state::Handles::live() == 0, "state handles left behind");
});
