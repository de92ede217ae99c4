//! Forged FMU states: payloads with a valid envelope and checksum but content the FMU could
//! never have produced are refused, and every state the FMU does produce round-trips. The
//! payload layout is mirrored in `tests/common/forge.rs`, independently of the FMU's; the
//! first test checks that the mirror re-encodes a real state byte for byte.
mod common;
#[path = "common/forge.rs"]
mod forge;

use common::{deserialize, get_state, serialize, Fmu};
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::model::{Params, Plant};
use de_actuator::variables::{by_name, index_of};
use forge::{decode, elastic_range, encode, envelope, other_film_and_qlv, Saved};
use std::ptr;

fn set_state(f: &Fmu, s: Fmi2FmuState) -> Status {
    unsafe { fmi2SetFMUstate(f.c, s) }
}

/// A serialized state of a default instance after `n` ms.
fn base(n: usize) -> Vec<u8> {
    let f = Fmu::started(&[], &[]);
    for k in 0..n {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    let s = get_state(&f);
    serialize(&f, s)
}

fn ri(name: &str) -> usize {
    index_of(by_name(name).unwrap().vr).unwrap()
}

/// DeSerialize's status and the last log message, on a fresh instance.
fn refused(b: &[u8]) -> String {
    let f = Fmu::new();
    let (st, s) = deserialize(&f, b);
    assert_eq!(st, Status::Error, "accepted");
    assert!(s.is_null());
    f.last_message()
}

#[test]
fn the_mirror_re_encodes_a_state_exactly() {
    let b = base(10);
    let (h, s) = decode(&b);
    assert_eq!(encode(&h, &s), b);
}

#[test]
fn forged_contents_are_refused() {
    let b = base(10);
    let (h, good) = decode(&b);
    let forge = |f: &dyn Fn(&mut Saved)| {
        let mut s = good.clone();
        f(&mut s);
        encode(&h, &s)
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "a tick due now",
            forge(&|s| s.sim.as_mut().unwrap().control.next_tick -= 1),
            "does not follow the time",
        ),
        (
            "a sample far ahead",
            forge(&|s| s.sim.as_mut().unwrap().control.next_sample += 5),
            "does not follow the time",
        ),
        (
            "an all-zero noise generator",
            forge(&|s| s.sim.as_mut().unwrap().control.rng = [0; 4]),
            "all zero",
        ),
        (
            "call state stepCanceled",
            forge(&|s| s.state = 4),
            "never enters",
        ),
        ("call state error", forge(&|s| s.state = 6), "never enters"),
        (
            "stepFailed without a Discard",
            forge(&|s| s.state = 3),
            "do not go together",
        ),
        (
            "terminated without a Discard",
            forge(&|s| s.terminated = true),
            "do not go together",
        ),
        (
            "a run with unsettled values",
            forge(&|s| s.dirty = true),
            "unsettled",
        ),
        (
            "a start time beyond 1e9 s",
            forge(&|s| s.start_time = 1e11),
            "startTime",
        ),
        (
            "a stop time before the start",
            forge(&|s| s.stop_time = Some(-1.0)),
            "stop time",
        ),
        (
            "a NaN stop time",
            forge(&|s| s.stop_time = Some(f64::NAN)),
            "stop time",
        ),
        (
            "a time before the start",
            forge(&|s| s.sim.as_mut().unwrap().time = -1.0),
            "before the start time",
        ),
        (
            "a command above V_max",
            forge(&|s| s.sim.as_mut().unwrap().control.v_cmd[1] = 1e9),
            "outside [0, V_max",
        ),
        (
            "a NaN QLV state",
            forge(&|s| s.sim.as_mut().unwrap().plant.h[0][1] = f64::NAN),
            "not finite",
        ),
        (
            "a position out of the stroke",
            forge(&|s| s.sim.as_mut().unwrap().plant.delta = 0.03),
            "not admissible",
        ),
        (
            "a voltage above V_max",
            forge(&|s| s.sim.as_mut().unwrap().plant.v[0] = 7000.0),
            "outside [0, V_max",
        ),
        (
            "a parameter below its minimum",
            forge(&|s| s.reals[ri("m")] = -1.0),
            "below its minimum",
        ),
        (
            "an invalid enumeration item",
            forge(&|s| s.ints[ri("motion.mode")] = 7),
            "not an item",
        ),
        (
            "a NUL in a string",
            forge(&|s| s.strings[ri("label")] = b"a\0b".to_vec()),
            "NUL",
        ),
        (
            "a short variable vector",
            forge(&|s| {
                s.reals.pop();
            }),
            "where the variable table has",
        ),
    ];
    for (name, bytes, why) in cases {
        let msg = refused(&bytes);
        assert!(msg.contains(why), "{name}: {msg}");
    }
}

/// The content rules of a restored state, one forgery each, every field named; a refused
/// state leaves everything byte-identical: the instance (its own serialized state before and
/// after) and an existing state handle it was to overwrite.
#[test]
fn content_rules_refuse_and_change_nothing() {
    let b = base(10);
    let (h, good) = decode(&b);
    let forge = |f: &dyn Fn(&mut Saved)| {
        let mut s = good.clone();
        f(&mut s);
        encode(&h, &s)
    };
    type Edit = fn(&mut Saved);
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "a NaN estimate",
            |s| s.sim.as_mut().unwrap().control.xhat[1] = f64::NAN,
            "xhat[1] = NaN is not finite",
        ),
        (
            "an infinite held sample",
            |s| s.sim.as_mut().unwrap().control.meas[1] = f64::INFINITY,
            "meas[1] = inf is not finite",
        ),
        (
            "a NaN held measurement",
            |s| s.sim.as_mut().unwrap().control.held_y[0] = f64::NAN,
            "held_y[0] = NaN is not finite",
        ),
        (
            "a held force that is not eq 13",
            |s| s.sim.as_mut().unwrap().control.held_f_em += 1e-6,
            "held_f_em = ",
        ),
        (
            "a saturation flag below V_max",
            |s| s.sim.as_mut().unwrap().control.saturated[0] = true,
            "saturated[0] = true",
        ),
        (
            "a NaN output",
            |s| s.reals[ri("F_ve2")] = f64::NAN,
            "F_ve2 = NaN is not a finite number",
        ),
        (
            "an output that is not the controller's",
            |s| s.reals[ri("V2_cmd")] += 1.0,
            "V2_cmd = ",
        ),
        (
            "a derivative of a voltage command",
            |s| s.derivs[ri("V2_in")] = [1.0, 0.0],
            "V2_in has an input derivative",
        ),
        (
            "a time 1e-10 s beside the grid",
            |s| s.sim.as_mut().unwrap().time += 1e-10,
            "substep grid point at",
        ),
        (
            "a QLV state beyond what eq 8 reaches",
            |s| s.sim.as_mut().unwrap().plant.h[0][1] = 9e252,
            "the QLV state h12 = 9e252 N of film 1 is outside [",
        ),
        (
            "settled values without a run",
            |s| s.sim = None,
            "settled initialization values saved without a run",
        ),
    ];
    let f = Fmu::started(&[], &[]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    let existing = get_state(&f);
    let own = serialize(&f, get_state(&f));
    let held = serialize(&f, existing);
    for (name, edit, why) in cases {
        let bytes = forge(&edit);
        for overwrite in [false, true] {
            let mut p = if overwrite { existing } else { ptr::null_mut() };
            let st = unsafe {
                fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut p)
            };
            assert_eq!(st, Status::Error, "{name}: accepted");
            let msg = f.last_message();
            assert!(msg.contains(why), "{name}: {msg}");
            assert_eq!(
                p,
                if overwrite { existing } else { ptr::null_mut() },
                "{name}"
            );
            assert_eq!(
                serialize(&f, existing),
                held,
                "{name}: the existing state changed"
            );
            assert_eq!(
                serialize(&f, get_state(&f)),
                own,
                "{name}: the instance changed"
            );
        }
    }
}

/// Payload bytes that are not a postcard encoding of the state, under a valid checksum: an
/// `Option` tag or a boolean outside {0, 1}, a sequence length beyond the payload, a varint
/// that never ends, and a byte after the last field.
#[test]
fn malformed_encodings_are_refused() {
    let b = base(10);
    let (h, good) = decode(&b);
    let p = postcard::to_allocvec(&good).unwrap();
    // `Saved` ends with dirty, last_step_status, terminated: one byte each.
    let n = p.len();
    assert_eq!(&p[n - 3..], &[0, 0, 0]);
    // The run (`sim`) is an Option just before them: its tag is where the encoding of the
    // fields before it ends.
    let mut prefix = good.clone();
    prefix.sim = None;
    let tag_at = postcard::to_allocvec(&prefix).unwrap().len() - 4;
    assert_eq!(p[tag_at], 1, "the Option tag of the run");
    // The bytes of the reals' length varint (the reals are 8 bytes each).
    let len_bytes = postcard::to_allocvec(&good.reals).unwrap().len() - 8 * good.reals.len();
    assert_eq!(
        &p[1 + len_bytes..1 + len_bytes + 8],
        good.reals[0].to_le_bytes()
    );
    let with = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut q = p.clone();
        f(&mut q);
        envelope(&h, &q)
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("terminated = 2", with(&|q| q[n - 1] = 2), "does not decode"),
        (
            "dirty = 0xff",
            with(&|q| q[n - 3] = 0xff),
            "does not decode",
        ),
        (
            "an Option tag 2",
            with(&|q| q[tag_at] = 2),
            "does not decode",
        ),
        (
            // The reals' length (after the call state) claims more than the payload holds.
            "a vector longer than the payload",
            with(&|q| {
                q.splice(1..1 + len_bytes, [0xff, 0xff, 0x03]);
            }),
            "does not decode",
        ),
        (
            "a varint that never ends",
            with(&|q| {
                q.truncate(1);
                q.extend_from_slice(&[0x80; 12]);
            }),
            "does not decode",
        ),
        (
            "a byte after the last field",
            with(&|q| q.push(0)),
            "after its last field",
        ),
    ];
    for (name, bytes, why) in cases {
        let msg = refused(&bytes);
        assert!(msg.contains(why), "{name}: {msg}");
    }
}

/// Calculated parameters are recomputed from the parameters, not taken from the bytes.
#[test]
fn calculated_parameters_are_recomputed() {
    let b = base(10);
    let (h, mut s) = decode(&b);
    s.reals[ri("qlv.c2")] = -999.0;
    s.reals[ri("controller.L[1,1]")] = 1.0;
    let f = Fmu::new();
    let (st, p) = deserialize(&f, &encode(&h, &s));
    assert_eq!(st, Status::Ok);
    assert_eq!(set_state(&f, p), Status::Ok);
    let fresh = Fmu::started(&[], &[]);
    assert_eq!(f.real("qlv.c2"), fresh.real("qlv.c2"));
    assert_eq!(f.real("controller.L[1,1]"), fresh.real("controller.L[1,1]"));
}

/// States the FMU produced with non-finite outputs and estimates (a force input of 1e300 N
/// over a tiny step) still round-trip; so does the state after a Discard.
#[test]
fn every_produced_state_round_trips() {
    let f = Fmu::started(&[("F_ext_in", 1e300)], &[("motion.mode", 3)]);
    assert_eq!(f.step(0.0, 1e-12), Status::Ok, "{:?}", f.messages());
    assert!(!f.real("delta_ddot").is_finite() || f.real("delta_ddot").abs() > 1e290);
    let b = serialize(&f, get_state(&f));
    let probe = Fmu::new();
    let (st, _) = deserialize(&probe, &b);
    assert_eq!(st, Status::Ok, "{:?}", probe.messages());
    let g = Fmu::open_loop(&[], &[("motion.mode", 3)]);
    g.set_real("F_ext_in", 1e308);
    assert_eq!(g.step(0.0, 1e-3), Status::Discard);
    let b = serialize(&g, get_state(&g));
    let h = Fmu::new();
    let (st, p) = deserialize(&h, &b);
    assert_eq!(st, Status::Ok, "{:?}", h.messages());
    assert_eq!(set_state(&h, p), Status::Ok);
    assert_eq!(h.step(0.0, 1e-3), Status::Error); // stepFailed, as saved
    assert_eq!(unsafe { fmi2Terminate(h.c) }, Status::Ok);
}

/// The substep grid holds at large times: a time-invariant open-loop force run started at
/// t0 = 1e8 s gives what the same run started at 0 gives.
#[test]
fn the_grid_holds_at_large_start_times() {
    let run = |t0: f64| {
        let f = Fmu::new();
        f.setup(t0);
        unsafe {
            let off = 0;
            fmi2SetBoolean(f.c, &common::vr("controller.enabled"), 1, &off);
        }
        f.set_int("motion.mode", 3);
        f.set_real("sensor.Ts", 1.0);
        f.set_real("controller.Ts", 1.0);
        f.set_real("V1_in", 1500.0);
        unsafe {
            fmi2EnterInitializationMode(f.c);
            assert_eq!(fmi2ExitInitializationMode(f.c), Status::Ok);
        }
        assert_eq!(f.step(t0, 0.2), Status::Ok, "{:?}", f.messages());
        f.real("delta")
    };
    let d0 = run(0.0);
    for t0 in [1e5, 1e7, 1e8, 5e8] {
        let d = run(t0);
        assert!((d - d0).abs() < 1e-9, "t0 = {t0}: {d} vs {d0}");
    }
}

/// An absurd but accepted input that makes the forces overflow ends the run with a Discard
/// at the last finite state, which round-trips, instead of stepping on with NaN. (Absurd
/// parameters whose film forces are not even finite at rest, such as r_M = 1e300, are
/// refused at initialization, naming them: found by fuzzing, `tests/fuzz_regressions.rs`.)
#[test]
fn an_overflowing_run_is_discarded_and_round_trips() {
    let f = Fmu::new();
    assert_eq!(f.set_real("r_M", 1e300), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, Status::Error);
    let m = f.last_message();
    assert!(m.contains("r_M = ") && m.contains("not finite"), "{m}");
    // The same input at the start: the acceleration (F_ext_in - F_act) / m is infinite at
    // once, so initialization refuses it, naming the output (found by fuzzing: a state with
    // such an output was accepted, `tests/fuzz_regressions.rs`).
    let g = Fmu::new();
    g.setup(0.0);
    g.set_int("motion.mode", 3);
    g.set_real("F_ext_in", 1e308);
    assert_eq!(unsafe { fmi2EnterInitializationMode(g.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(g.c) }, Status::Error);
    let m = g.last_message();
    assert!(m.contains("delta_ddot = inf at the start time"), "{m}");
    // Set during the run, it stops the next step where it begins: a Discard, with the
    // outputs valid there (those of the step before, all finite), in a state that round-trips.
    let f = Fmu::open_loop(&[], &[("motion.mode", 3)]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    let before = f.real("delta_ddot");
    assert_eq!(f.set_real("F_ext_in", 1e308), Status::Ok);
    assert_eq!(f.step(1e-3, 1e-3), Status::Discard);
    assert!(
        f.last_message().contains("NaN or infinite"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.real("delta_ddot"), before);
    for (v, _) in de_actuator::engine::values::REAL_OUTPUTS {
        let mut x = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(f.c, v, 1, &mut x) }, Status::Ok);
        assert!(x.is_finite(), "vr {v} = {x}");
    }
    let b = serialize(&f, get_state(&f));
    let probe = Fmu::new();
    assert_eq!(
        deserialize(&probe, &b).0,
        Status::Ok,
        "{:?}",
        probe.messages()
    );
    // A force that stops the step where it began with finite outputs: they are written, the
    // outputs at that time with the input the step integrated (F_int = F_ext_in).
    let f = Fmu::open_loop(&[], &[("motion.mode", 3)]);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    assert_eq!(f.set_real("F_ext_in", 1e307), Status::Ok);
    assert_eq!(f.step(1e-3, 1e-3), Status::Discard);
    assert_eq!(f.real("F_int"), 1e307);
}

/// The QLV states h_i (eq 8) of a Co-Simulation state of imposed motion: from the relaxed
/// start, h_i = c_i (F_e - Fbar_i) with Fbar_i a weighted mean of past F_e (and 0), so Fbar_i
/// stays in the span [lo, hi] of F_e over the stroke; the FMU accepts Fbar_i in
/// [lo - S, hi + S] (S = hi - lo). Here, through serialized states, with lo and hi sampled on
/// their own: a state with Fbar_i beyond that (by 0.1 % of S, or h = +-9e252 N) is refused,
/// named, changing nothing; one just inside is accepted, and stepped on with jumps of the
/// imposed position across the stroke, its states restore again (the set is closed under
/// the update). The profile run is the default (Fig. 10); position mode runs at other film
/// and QLV parameters. The states of both runs keep Fbar_i in [lo, hi] to 12 s. Force mode,
/// integrated by RK4, is not held to this (docs/fmi.md): a long force-mode state whose h21
/// has drifted beyond it restores.
#[test]
fn qlv_states_beyond_eq_8_are_refused() {
    let p0 = Params::default();
    let (p1, position_reals) = other_film_and_qlv();
    // Position mode: the imposed position jumps between -19 and +19 mm every 100 ms.
    let jump = |f: &Fmu, k: usize| {
        let x = if k % 200 < 100 { -0.019 } else { 0.019 };
        assert_eq!(f.set_real("delta_in", x), Status::Ok);
    };
    let position = || Fmu::open_loop(&position_reals, &[("motion.mode", 2)]);
    let runs: [(&str, &dyn Fn() -> Fmu, Params); 2] = [
        ("profile", &|| Fmu::started(&[], &[]), p0.clone()),
        ("position", &position, p1),
    ];
    let step = |f: &Fmu, mode: &str, k: usize| {
        if mode == "position" {
            jump(f, k);
        }
        let s = f.step(k as f64 * 1e-3, 1e-3);
        assert_eq!(s, Status::Ok, "{mode} at {k} ms: {:?}", f.messages());
    };
    for (mode, make, params) in runs {
        let plant = Plant::new(params);
        let (lo, hi) = elastic_range(&plant);
        let c = plant.params.qlv.c();
        // The Fbar_i a plant state implies, and how far it leaves [lo, hi], in spans.
        let fbar = |st: &de_actuator::model::actuator::PlantState, j: usize, i: usize| {
            plant.elastic_forces(st.delta)[j] - st.h[j][i] / c[i]
        };
        let beyond = |x: f64, j: usize| (lo[j] - x).max(x - hi[j]).max(0.0) / (hi[j] - lo[j]);
        let f = make();
        for k in 0..100 {
            step(&f, mode, k);
        }
        let b = serialize(&f, get_state(&f));
        let (head, good) = decode(&b);
        let st = good.sim.as_ref().unwrap().plant;
        for (j, i) in [(0, 1), (1, 0)] {
            assert!(
                beyond(fbar(&st, j, i), j) < 1e-9,
                "{mode}: h{}{}",
                j + 1,
                i + 1
            );
            let forged = |x: f64| {
                let mut s = good.clone();
                // h = c (F_e - Fbar) for this Fbar.
                let h = c[i] * (plant.elastic_forces(st.delta)[j] - x);
                s.sim.as_mut().unwrap().plant.h[j][i] = h;
                (h, encode(&head, &s))
            };
            let span = hi[j] - lo[j];
            let own = serialize(&f, get_state(&f));
            let outside = [hi[j] + 1.001 * span, lo[j] - 1.001 * span];
            let absurd = [9e252, -9e252].map(|h| {
                let mut s = good.clone();
                s.sim.as_mut().unwrap().plant.h[j][i] = h;
                (h, encode(&head, &s))
            });
            for (h, bytes) in outside.map(forged).into_iter().chain(absurd) {
                let (st, p) = deserialize(&f, &bytes);
                assert_eq!(st, Status::Error, "{mode}: h = {h} accepted");
                assert!(p.is_null());
                let msg = f.last_message();
                let name = format!(
                    "the QLV state h{}{} = {h:e} N of film {}",
                    j + 1,
                    i + 1,
                    j + 1
                );
                assert!(msg.contains(&name) && msg.contains("eq 8"), "{mode}: {msg}");
                assert_eq!(
                    serialize(&f, get_state(&f)),
                    own,
                    "{mode}: the instance changed"
                );
            }
            // Just inside, at either edge: accepted; stepped on across the stroke, every state
            // restores again.
            for x in [hi[j] + 0.99 * span, lo[j] - 0.99 * span] {
                let probe = Fmu::new();
                let (st, p) = deserialize(&probe, &forged(x).1);
                assert_eq!(st, Status::Ok, "{mode}: {:?}", probe.messages());
                assert_eq!(set_state(&probe, p), Status::Ok);
                for k in 100..400 {
                    jump(&probe, k);
                    let s = probe.step(k as f64 * 1e-3, 1e-3);
                    assert_eq!(s, Status::Ok, "{mode}: {:?}", probe.messages());
                    if k % 50 == 0 {
                        let again = serialize(&probe, get_state(&probe));
                        let other = Fmu::new();
                        let (s, _) = deserialize(&other, &again);
                        assert_eq!(s, Status::Ok, "{mode} at {k} ms: {:?}", other.messages());
                    }
                }
            }
        }
        // On to 12 s: Fbar stays in [lo, hi] and the end state restores.
        for k in 100..12_000 {
            step(&f, mode, k);
        }
        let b = serialize(&f, get_state(&f));
        let end = decode(&b).1.sim.unwrap().plant;
        for (j, i) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let x = beyond(fbar(&end, j, i), j);
            assert!(
                x < 1e-9,
                "{mode} at 12 s: h{}{} = {}: {x}",
                j + 1,
                i + 1,
                end.h[j][i]
            );
        }
        let probe = Fmu::new();
        let (s, _) = deserialize(&probe, &b);
        assert_eq!(s, Status::Ok, "{mode}: {:?}", probe.messages());
    }
    // Force mode: 30 ms steps, no QLV decay (nu = 0), 372 s: RK4 has taken h21 well beyond what
    // eq 8 gives; the state restores (force mode is not held to the rule).
    let reals = [
        ("motion.delta_start", 0.003),
        ("film.C1", 1.7 * p0.film.yeoh[0]),
        ("film.lambda_p", 4.4),
        ("qlv.c1", 0.4),
        ("qlv.nu1", 0.0),
        ("qlv.nu2", 0.0),
        ("solver.max_step", 0.03),
        ("sensor.Ts", 0.03),
        ("controller.Ts", 0.03),
    ];
    let f = Fmu::open_loop(&reals, &[("motion.mode", 3)]);
    for k in 0..12_401 {
        let t = k as f64 * 0.03;
        f.set_real("F_ext_in", 1.4 * (7.0 * t).cos());
        f.set_real(
            "V1_in",
            if (t / 0.4).fract() < 0.5 {
                3000.0
            } else {
                500.0
            },
        );
        assert_eq!(
            f.step(t, 0.03),
            Status::Ok,
            "force at {t} s: {:?}",
            f.messages()
        );
    }
    let b = serialize(&f, get_state(&f));
    let end = decode(&b).1.sim.unwrap().plant;
    let mut p = p0.clone();
    p.film.yeoh[0] *= 1.7;
    p.film.lambda_p = 4.4;
    p.qlv.c1 = 0.4;
    p.qlv.nu = [0.0, 0.0];
    let plant = Plant::new(p);
    assert!(
        plant.qlv_state_beyond(end.h, end.delta).is_some(),
        "no drift: {:?}",
        end.h
    );
    let probe = Fmu::new();
    let (s, _) = deserialize(&probe, &b);
    assert_eq!(s, Status::Ok, "force: {:?}", probe.messages());
}

/// What is not checked (docs/fmi.md): a Co-Simulation output computed from the plant state but
/// not copied from it, here `F_ve1 = c0 F_e + h11 + h12` (eq 8), is accepted forged; a read
/// returns the forged value until a step writes the outputs from the state, and the steps are
/// those of the saved state.
#[test]
fn an_output_not_copied_from_the_state_is_read_as_saved_until_a_step() {
    let good = base(50);
    let (head, mut s) = decode(&good);
    let k = ri("F_ve1");
    let real = s.reals[k];
    s.reals[k] = real + 1.0;
    let forged = encode(&head, &s);
    let (a, b) = (Fmu::new(), Fmu::new());
    for (f, bytes) in [(&a, &forged), (&b, &good)] {
        let (st, p) = deserialize(f, bytes);
        assert_eq!(st, Status::Ok, "{:?}", f.messages());
        assert_eq!(set_state(f, p), Status::Ok);
    }
    assert_eq!(a.real("F_ve1"), real + 1.0);
    assert_eq!(b.real("F_ve1"), real);
    for k in 50..60 {
        let t = k as f64 * 1e-3;
        assert_eq!((a.step(t, 1e-3), b.step(t, 1e-3)), (Status::Ok, Status::Ok));
        for y in ["F_ve1", "F_int", "delta"] {
            assert_eq!(a.real(y).to_bits(), b.real(y).to_bits(), "{y} at {k} ms");
        }
    }
}

/// With substeps shorter than the controller's periods (`solver.max_step` = 0.1 ms, both
/// periods 0.1 s), every state a run saves restores and goes on bit for bit. The step loop
/// called an event due with a tolerance of the substep's (1e-13 s) instead of the
/// controller's (1e-10 s), so a sample one unit in the last place after the end of a step
/// (the rounding of t_start + k Ts near 2,000 s) stayed pending, and the saved state was
/// refused (7 of these 96 states, found by review).
#[test]
fn states_of_runs_with_substeps_shorter_than_the_periods_restore() {
    for j in 0..12 {
        let t0 = 2000.0 + 137.3 * j as f64;
        let reals = [
            ("solver.max_step", 1e-4),
            ("sensor.Ts", 0.1),
            ("controller.Ts", 0.1),
        ];
        let f = Fmu::new();
        assert_eq!(f.setup(t0), Status::Ok);
        for (n, v) in reals {
            assert_eq!(f.set_real(n, v), Status::Ok, "{n}");
        }
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(f.c), Status::Ok);
            assert_eq!(fmi2ExitInitializationMode(f.c), Status::Ok);
        }
        let mut t = t0;
        for k in 0..8 {
            assert_eq!(f.step(t, 0.1), Status::Ok, "{:?}", f.messages());
            t += 0.1;
            let bytes = serialize(&f, get_state(&f));
            let g = Fmu::new();
            let (s, p) = deserialize(&g, &bytes);
            assert_eq!(s, Status::Ok, "t0 = {t0}, step {k}: {:?}", g.messages());
            assert_eq!(set_state(&g, p), Status::Ok);
            if k == 7 {
                assert_eq!((f.step(t, 0.1), g.step(t, 0.1)), (Status::Ok, Status::Ok));
                assert_eq!(f.real("F_int").to_bits(), g.real("F_int").to_bits());
            }
        }
    }
}
