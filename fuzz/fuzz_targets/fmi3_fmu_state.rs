//! Fuzz target: fmi3DeserializeFMUState on arbitrary bytes, then a few steps, on a
//! Co-Simulation or a Model Exchange instance: the FMI 3.0 counterpart of `fmu_state`.
//!
//! Input: one flags byte, then the bytes handed to fmi3DeserializeFMUState. Flags: bit 0 reseals
//! the envelope (payload length and CRC-32 rewritten after the instantiationToken, so that edits
//! reach the payload decoder); bits 1-3 the number of steps (0-7); bits 4-5 the step size
//! (1 ms, 0.1 ms, 10 ms, 50 ms); bit 6 deserializes into an existing state (overwrite); bit 7
//! a Model Exchange instance instead of Co-Simulation. The seeds are states the FMU itself
//! produced through the FMI 3.0 face (`examples/gen_seeds.rs`), so the target does not depend
//! on the payload's data format.
//!
//! Oracle: the call returns fmi3OK or fmi3Error, nothing else. Refused: no state is created or
//! changed, and the instance is unchanged (its own serialized state is byte-identical).
//! Accepted: the state re-serializes to bytes that deserialize to the same bytes again; it can
//! be set; then, as a state the FMU could produce: a state before the run initializes (or is
//! refused, as through the API); Co-Simulation steps return fmi3OK, advance time by the step
//! (to rounding) or end the run inside it (terminateSimulation, lastSuccessfulTime in the
//! step, the next step refused); Model Exchange explicit Euler steps (states, derivatives,
//! time, fmi3CompletedIntegratorStep, event iteration when asked) return fmi3OK or fmi3Discard
//! (derivatives beyond the mechanism), or fmi3Warning from the first completed step past a
//! missed time event; every output stays finite, |delta| < d, the
//! parameters as they were; and a second instance restored from the same state runs
//! bit-identically. No handle is left behind.
#![no_main]

use de_actuator::fmi3::exports::*;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::*;
use de_actuator::fmu_state;
use de_actuator::sim::N_STATES;
use de_actuator::variables::{vr, Causality};
// The instances of the shared FMI 3.0 call model: created with this binary's token, freed on
// drop, and their own state serialized by `snapshot`.
use de_actuator_fuzz::fmi3_call_model::Inst;
use de_actuator_fuzz::{deserialize_then_run, real_vrs, reseal_for};
use libfuzzer_sys::fuzz_target;

fn get(c: Fmi3Instance, vrs: &[u32]) -> (Status, Vec<f64>) {
    let mut out = vec![f64::NAN; vrs.len()];
    let s = unsafe { fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len()) };
    (s, out)
}

/// The model's time (`time`, value reference 0), if it can be read.
fn time(c: Fmi3Instance) -> Option<f64> {
    let (s, t) = get(c, &[de_actuator::fmi3::variables::TIME_VR]);
    (s == Status::Ok).then_some(t[0])
}

/// The checks after each step: every output finite, |delta| < d, parameters unchanged.
fn check_outputs(
    c: Fmi3Instance,
    outputs: &[u32],
    params: &[u32],
    p0: &[f64],
    d: Option<f64>,
) -> Vec<f64> {
    let (gs, y) = get(c, outputs);
    assert_eq!(gs, Status::Ok, "outputs after a step");
    // Every output, the controller's held samples and estimates included (est.*, delta_meas,
    // F_int_meas): a restored state's controller internals are checked by content
    // (finding 3), as in `fmu_state`.
    for (v, x) in outputs.iter().zip(&y) {
        assert!(x.is_finite(), "output vr {v} = {x} after a step");
    }
    if let Some(d) = d {
        let delta = y[outputs.iter().position(|&v| v == vr::DELTA).unwrap()];
        assert!(delta.abs() < d, "|delta| = {delta} >= d = {d}");
    }
    let p = get(c, params).1;
    assert!(
        p.iter().zip(p0).all(|(a, b)| a.to_bits() == b.to_bits()),
        "parameters changed"
    );
    y
}

/// What one instance did from the restored state: statuses and output bits.
fn run_from(me: bool, c: Fmi3Instance, state: Fmi3FmuState, steps: usize, h: f64) -> Vec<u64> {
    assert_eq!(unsafe { fmi3SetFMUState(c, state) }, Status::Ok);
    let outputs = real_vrs(|v| v.causality == Causality::Output);
    let params = real_vrs(|v| v.causality == Causality::Parameter);
    let mut trace = vec![];
    // A state before the run (Instantiated or Initialization Mode; the time cannot be read or
    // is the start time): enter and exit initialization as far as the call state allows.
    let enter = unsafe { fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0) };
    assert!(
        matches!(enter, Status::Ok | Status::Error),
        "enter: {enter:?}"
    );
    let exit = unsafe { fmi3ExitInitializationMode(c) };
    assert!(matches!(exit, Status::Ok | Status::Error), "exit: {exit:?}");
    trace.push(enter as u64 * 8 + exit as u64);
    let (s, p0) = get(c, &params);
    if s != Status::Ok {
        // Instantiated (the parameters of an initialization refused cannot be read there).
        return trace;
    }
    let d = p0[params.iter().position(|&v| v == vr::D).unwrap()];
    if me {
        run_me(c, steps, h, &outputs, &params, &p0, &mut trace);
        return trace;
    }
    for _ in 0..steps {
        let Some(t) = time(c) else { break };
        let (mut ev, mut term, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let s = unsafe { fmi3DoStep(c, t, h, 0, &mut ev, &mut term, &mut early, &mut last) };
        trace.push(s as u64);
        match s {
            Status::Ok => {
                assert!(
                    ev == 0 && term <= 1 && early == 0,
                    "flags {ev} {term} {early}"
                );
                let y = check_outputs(c, &outputs, &params, &p0, Some(d));
                trace.extend(y.iter().map(|x| x.to_bits()));
                let now = time(c).expect("time after a step");
                if term == 1 {
                    // Inside the step, or at its end: where a run that ends at the end of a
                    // step (finding 11's checks) stops, the step's end on the FMU's grid,
                    // within the grid tolerance of t + h (`step_end_ok`; finding 14).
                    let max_step = p0[params
                        .iter()
                        .position(|&v| v == vr::SOLVER_MAX_STEP)
                        .unwrap()];
                    let at_end =
                        de_actuator_fuzz::common::oracle::step_end_ok(t, h, last, max_step);
                    assert!(
                        last >= t && (last <= t + h || at_end) && now == last,
                        "lastSuccessfulTime {last} (time {now}) outside [{t}, {}]",
                        t + h
                    );
                    let mut again = [0u8; 3];
                    let mut l2 = 0.0;
                    let s2 = unsafe {
                        fmi3DoStep(
                            c,
                            now,
                            h,
                            0,
                            &mut again[0],
                            &mut again[1],
                            &mut again[2],
                            &mut l2,
                        )
                    };
                    assert_eq!(s2, Status::Error, "a step after the end of the run");
                    break;
                }
                // The FMU keeps time on its substep grid, as on the FMI 2.0 face.
                let max_step = p0[params
                    .iter()
                    .position(|&v| v == vr::SOLVER_MAX_STEP)
                    .unwrap()];
                assert!(
                    de_actuator_fuzz::common::oracle::step_end_ok(t, h, now, max_step),
                    "time {now} after a step of {h} from {t}"
                );
            }
            // Refused in the call state the run was saved in (Terminated, ended): nothing moved.
            Status::Error => {
                assert_eq!(time(c), Some(t), "a refused step moved time");
                break;
            }
            other => panic!("fmi3DoStep returned {other:?}"),
        }
    }
    trace
}

/// Model Exchange: event iteration where the call state needs it, then explicit Euler steps.
#[allow(clippy::too_many_arguments)]
fn run_me(
    c: Fmi3Instance,
    steps: usize,
    h: f64,
    outputs: &[u32],
    params: &[u32],
    p0: &[f64],
    trace: &mut Vec<u64>,
) {
    let update = || {
        let (mut a, mut b, mut n1, mut n2, mut def, mut next) = (7u8, 7u8, 7u8, 7u8, 7u8, 0.0);
        let s = unsafe {
            fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut n1, &mut n2, &mut def, &mut next)
        };
        assert!(matches!(s, Status::Ok | Status::Error), "update: {s:?}");
        // The next time event, where the update succeeded and defined one.
        let next = (s == Status::Ok && def == 1).then_some(next);
        (s, b == 1, next)
    };
    // In Event Mode (after initialization, or saved there): one update, into continuous time.
    let (s, _, mut next_event) = update();
    trace.push(s as u64);
    let s = unsafe { fmi3EnterContinuousTimeMode(c) };
    trace.push(s as u64);
    let h = h.min(1e-3) / 4.0;
    for _ in 0..steps {
        let Some(t) = time(c) else { return };
        let (mut x, mut dx) = ([0.0; N_STATES], [0.0; N_STATES]);
        let s = unsafe { fmi3GetContinuousStates(c, x.as_mut_ptr(), N_STATES) };
        trace.push(s as u64);
        if s != Status::Ok {
            return;
        }
        let s = unsafe { fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), N_STATES) };
        assert!(
            matches!(s, Status::Ok | Status::Discard),
            "derivatives: {s:?}"
        );
        trace.push(s as u64);
        if s == Status::Discard {
            return;
        }
        // As a master does: the step ends at the next time event if that comes first.
        let target = match next_event {
            Some(te) if te > t => (t + h).min(te),
            _ => t + h,
        };
        let dt = target - t;
        for j in 0..N_STATES {
            x[j] += dt * dx[j];
        }
        if !x.iter().all(|v| v.is_finite()) {
            return;
        }
        // Past the event too (a state saved past it): taken without a word.
        let st = unsafe { fmi3SetTime(c, target) };
        assert_eq!(st, Status::Ok, "setTime to {target}");
        assert_eq!(
            unsafe { fmi3SetContinuousStates(c, x.as_ptr(), N_STATES) },
            Status::Ok
        );
        let (mut enter, mut term) = (7u8, 7u8);
        let s = unsafe { fmi3CompletedIntegratorStep(c, 1, &mut enter, &mut term) };
        match next_event {
            // Up to the event: no word. Past it (a state saved past it): told with a warning,
            // the first (and here only) completed step past it.
            Some(te) if target <= te => assert_eq!(s, Status::Ok, "completedIntegratorStep"),
            Some(_) => assert_eq!(s, Status::Warning, "completedIntegratorStep past the event"),
            // Not known (the update was refused: saved past a missed event).
            None => assert!(
                matches!(s, Status::Ok | Status::Warning),
                "completedIntegratorStep: {s:?}"
            ),
        }
        assert!(enter <= 1 && term <= 1);
        let (gs, _) = get(c, outputs);
        assert!(
            matches!(gs, Status::Ok | Status::Discard),
            "outputs: {gs:?}"
        );
        trace.push(gs as u64);
        if gs == Status::Ok {
            // The integrator's own Euler states may pass the stroke end before the event
            // indicators stop it: |delta| < d is the Co-Simulation run's to keep.
            let y = check_outputs(c, outputs, params, p0, None);
            trace.extend(y.iter().map(|v| v.to_bits()));
        }
        if term == 1 {
            return;
        }
        if enter == 1 || next_event == Some(target) {
            assert_eq!(unsafe { fmi3EnterEventMode(c) }, Status::Ok);
            let (s, end, next) = update();
            trace.push(s as u64);
            if s != Status::Ok || end {
                return;
            }
            next_event = next;
            assert_eq!(unsafe { fmi3EnterContinuousTimeMode(c) }, Status::Ok);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&flags, bytes)) = data.split_first() else {
        return;
    };
    let mut bytes = bytes.to_vec();
    if flags & 1 == 1 {
        reseal_for(&mut bytes, instantiation_token().as_bytes());
    }
    let steps = ((flags >> 1) & 7) as usize;
    let h = [1e-3, 1e-4, 1e-2, 0.05][((flags >> 4) & 3) as usize];
    let overwrite = flags & 0x40 != 0;
    let me = flags & 0x80 != 0;

    let a = Inst::new(me);
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(a.c, 0, 0.0, 0.0, 0, 0.0),
            Status::Ok
        );
        assert_eq!(fmi3ExitInitializationMode(a.c), Status::Ok);
    }
    deserialize_then_run(
        &a,
        &bytes,
        overwrite,
        |inst, state| run_from(me, inst.c, state, steps, h),
        || Inst::new(me),
    );
    drop(a);
    assert!(fmu_state::Handles::live() == 0, "state handles left behind");
});
