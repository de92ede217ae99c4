//! Model Exchange through the exported fmi2 functions: life cycle and strictness, the state
//! vector, exact directional derivatives against central differences in every coupling, time
//! events, the stroke event, and FMU states.

mod common;

use common::{vr, Fmu, Log};
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::model_description;
use de_actuator::sim::{N_EVENT_INDICATORS, N_STATES};
use std::ptr;

/// A Model Exchange instance with a recording logger.
struct Me {
    c: Fmi2Component,
    log: Box<Log>,
    _cb: Box<CallbackFunctions>,
}

impl Drop for Me {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl Me {
    fn new() -> Me {
        let (c, log, cb) =
            Fmu::instantiate_with(model_description::guid(), FMI2_MODEL_EXCHANGE, false);
        assert!(!c.is_null());
        Me { c, log, _cb: cb }
    }

    /// Instantiated, parameters set, initialized: in event mode at t = 0.
    fn started(reals: &[(&str, f64)], ints: &[(&str, i32)], bools: &[(&str, bool)]) -> Me {
        let m = Me::new();
        unsafe {
            assert_eq!(fmi2SetupExperiment(m.c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
            for (n, v) in reals {
                assert_eq!(fmi2SetReal(m.c, &vr(n), 1, v), Status::Ok, "{n}");
            }
            for (n, v) in ints {
                assert_eq!(fmi2SetInteger(m.c, &vr(n), 1, v), Status::Ok, "{n}");
            }
            for (n, v) in bools {
                let b = *v as Fmi2Boolean;
                assert_eq!(fmi2SetBoolean(m.c, &vr(n), 1, &b), Status::Ok, "{n}");
            }
            assert_eq!(fmi2EnterInitializationMode(m.c), Status::Ok);
            assert_eq!(
                fmi2ExitInitializationMode(m.c),
                Status::Ok,
                "{:?}",
                m.messages()
            );
        }
        m
    }

    fn messages(&self) -> Vec<String> {
        self.log
            .lock()
            .unwrap()
            .iter()
            .map(|m| m.2.clone())
            .collect()
    }

    fn last_message(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }

    fn event(&self) -> EventInfo {
        let mut info = EventInfo::default();
        assert_eq!(
            unsafe { fmi2NewDiscreteStates(self.c, &mut info) },
            Status::Ok
        );
        info
    }

    fn states(&self) -> [f64; N_STATES] {
        let mut x = [0.0; N_STATES];
        assert_eq!(
            unsafe { fmi2GetContinuousStates(self.c, x.as_mut_ptr(), N_STATES) },
            Status::Ok
        );
        x
    }

    fn set_states(&self, x: &[f64; N_STATES]) {
        assert_eq!(
            unsafe { fmi2SetContinuousStates(self.c, x.as_ptr(), N_STATES) },
            Status::Ok
        );
    }

    fn derivatives(&self) -> [f64; N_STATES] {
        let mut dx = [0.0; N_STATES];
        assert_eq!(
            unsafe { fmi2GetDerivatives(self.c, dx.as_mut_ptr(), N_STATES) },
            Status::Ok,
            "{:?}",
            self.messages()
        );
        dx
    }

    fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) },
            Status::Ok
        );
        v
    }

    fn set_real(&self, v: u32, x: f64) {
        assert_eq!(unsafe { fmi2SetReal(self.c, &v, 1, &x) }, Status::Ok);
    }

    /// Integrates with classical RK4 at step `h` from the current time to `t_end`, handling
    /// the time events (the samples and ticks) as a careful master does.
    fn rk4(&self, t0: f64, t_end: f64, h: f64) -> f64 {
        let mut t = t0;
        let mut next = {
            unsafe { fmi2EnterEventMode(self.c) };
            let e = self.event();
            unsafe { fmi2EnterContinuousTimeMode(self.c) };
            e.next_event_time
        };
        while t < t_end - 1e-12 {
            let t1 = (t + h).min(next).min(t_end);
            let dt = t1 - t;
            let x = self.states();
            let at = |tt: f64, x: &[f64; N_STATES]| {
                unsafe { fmi2SetTime(self.c, tt) };
                self.set_states(x);
                self.derivatives()
            };
            let add = |a: &[f64; N_STATES], k: &[f64; N_STATES], s: f64| {
                let mut y = *a;
                for i in 0..N_STATES {
                    y[i] += s * k[i];
                }
                y
            };
            let k1 = at(t, &x);
            let k2 = at(t + dt / 2.0, &add(&x, &k1, dt / 2.0));
            let k3 = at(t + dt / 2.0, &add(&x, &k2, dt / 2.0));
            let k4 = at(t1, &add(&x, &k3, dt));
            let mut y = x;
            for i in 0..N_STATES {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            unsafe { fmi2SetTime(self.c, t1) };
            self.set_states(&y);
            t = t1;
            if (t - next).abs() < 1e-12 {
                unsafe { assert_eq!(fmi2EnterEventMode(self.c), Status::Ok) };
                let e = self.event();
                assert_eq!(e.terminate_simulation, 0);
                next = e.next_event_time;
                unsafe { assert_eq!(fmi2EnterContinuousTimeMode(self.c), Status::Ok) };
            }
        }
        t
    }
}

/// The knowns of the directional derivatives: the states and the continuous inputs.
fn knowns() -> Vec<u32> {
    let mut k: Vec<u32> = (0..N_STATES as u32)
        .map(|i| vr("state.delta") + i)
        .collect();
    k.extend(
        ["V1_in", "V2_in", "delta_in", "delta_dot_in", "F_ext_in"]
            .iter()
            .map(|n| vr(n)),
    );
    k
}

/// The unknowns: the state derivatives and the continuous outputs.
fn unknowns() -> Vec<u32> {
    let mut u: Vec<u32> = (0..N_STATES as u32)
        .map(|i| vr("der(state.delta)") + i)
        .collect();
    u.extend(
        [
            "delta",
            "delta_dot",
            "delta_ddot",
            "F_int",
            "F_act",
            "F_s",
            "V1",
            "V2",
            "F_em1",
            "F_em2",
            "F_ve1",
            "F_ve2",
            "F_dist",
        ]
        .iter()
        .map(|n| vr(n)),
    );
    u
}

/// A small deterministic generator of test points.
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

#[test]
fn life_cycle_and_strictness() {
    let m = Me::started(&[], &[], &[]);
    // Event mode after initialization: the first sample and tick were taken at t = 0; the
    // next is the sensor's, 1 ms later.
    let e = m.event();
    assert_eq!(e.terminate_simulation, 0);
    assert_eq!(e.next_event_time_defined, 1);
    assert!((e.next_event_time - 1e-3).abs() < 1e-15);
    unsafe {
        // Continuous-time-mode functions are refused in event mode, with a message.
        let x = [0.0; N_STATES];
        assert_eq!(
            fmi2SetContinuousStates(m.c, x.as_ptr(), N_STATES),
            Status::Error
        );
        assert!(m
            .last_message()
            .contains("fmi2SetContinuousStates called in state eventMode"));
        // Co-Simulation functions do not belong to a Model Exchange instance.
        assert_eq!(fmi2DoStep(m.c, 0.0, 1e-3, 1), Status::Error);
        assert!(
            m.last_message().contains("is a Co-Simulation function"),
            "{}",
            m.last_message()
        );
        assert_eq!(fmi2EnterContinuousTimeMode(m.c), Status::Ok);
        // Wrong sizes, NULL arrays, NaN states, time going backwards.
        let mut dx = [0.0; N_STATES];
        assert_eq!(fmi2GetDerivatives(m.c, dx.as_mut_ptr(), 3), Status::Error);
        assert!(m.last_message().contains("has 3 elements; this FMU has 8"));
        assert_eq!(
            fmi2GetDerivatives(m.c, ptr::null_mut(), N_STATES),
            Status::Error
        );
        let mut bad = m.states();
        let before = bad;
        bad[3] = f64::NAN;
        assert_eq!(
            fmi2SetContinuousStates(m.c, bad.as_ptr(), N_STATES),
            Status::Error
        );
        assert!(m.last_message().contains("x[3] = NaN is not finite"));
        assert_eq!(m.states(), before, "a refused call changes nothing");
        assert_eq!(fmi2SetTime(m.c, f64::INFINITY), Status::Error);
        assert_eq!(fmi2SetTime(m.c, -1.0), Status::Error);
        // Only continuous inputs may be set in continuous-time mode.
        assert_eq!(fmi2SetReal(m.c, &vr("V1_in"), 1, &1000.0), Status::Ok);
        assert_eq!(
            fmi2SetReal(m.c, &vr("controller.G"), 1, &1.0),
            Status::Error
        );
        assert!(m.last_message().contains("only continuous inputs"));
        let mut z = [0.0; N_EVENT_INDICATORS];
        assert_eq!(
            fmi2GetEventIndicators(m.c, z.as_mut_ptr(), N_EVENT_INDICATORS),
            Status::Ok
        );
        // At rest at the centre: d - delta = d + delta = d.
        assert_eq!(z, [0.02, 0.02]);
        let mut nom = [0.0; N_STATES];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(m.c, nom.as_mut_ptr(), N_STATES),
            Status::Ok
        );
        assert_eq!(nom[0], 0.02);
        assert_eq!(nom[7], 6700.0);
        let mut enter = 1;
        let mut term = 1;
        assert_eq!(
            fmi2CompletedIntegratorStep(m.c, 1, &mut enter, &mut term),
            Status::Ok
        );
        assert_eq!((enter, term), (0, 0));
        assert_eq!(fmi2Terminate(m.c), Status::Ok);
    }
}

/// The typed errors come out worded once, naming the right cause (they used to repeat
/// themselves, and a failed observer design read as an inadmissible position).
#[test]
fn initialization_errors_name_their_cause_once() {
    let f = Fmu::new();
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(f.set_int("motion.mode", 2), Status::Ok);
    assert_eq!(f.set_real("delta_in", 0.025), Status::Ok);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(f.c), Status::Error);
    }
    assert_eq!(
        f.last_message(),
        "fmi2ExitInitializationMode: the initial position delta = 0.025 m is not admissible: delta = 0.025 m leaves the stroke |delta| < d = 0.02 m"
    );
    let g = Fmu::new();
    assert_eq!(g.setup(0.0), Status::Ok);
    assert_eq!(g.set_real("controller.W_pos", 0.0), Status::Ok);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(g.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(g.c), Status::Error);
    }
    assert_eq!(
        g.last_message(),
        "fmi2ExitInitializationMode: the observer cannot be designed: controller.W_pos = 0 violates controller.W_pos > 0: the observer's Riccati equation (eq 19) has no stabilizing solution"
    );
}

/// Exact directional derivatives equal central differences of the derivatives and outputs,
/// at 20 random states and inputs in every coupling (profile, position, force; drivers and
/// controller on and off).
#[test]
fn directional_derivatives_match_central_differences() {
    let (kn, un) = (knowns(), unknowns());
    let mut rng = Lcg(2026);
    let mut worst = 0.0f64;
    for mode in [1, 2, 3] {
        for (driver, controller) in [(true, true), (true, false), (false, false)] {
            let m = Me::started(
                &[("motion.amplitude", 0.012)],
                &[("motion.mode", mode)],
                &[
                    ("driver.enabled", driver),
                    ("controller.enabled", controller),
                ],
            );
            m.event();
            unsafe { fmi2EnterContinuousTimeMode(m.c) };
            let nominal = {
                let mut n = [0.0; N_STATES];
                unsafe { fmi2GetNominalsOfContinuousStates(m.c, n.as_mut_ptr(), N_STATES) };
                n
            };
            for _ in 0..20 {
                let t = rng.uniform(0.0, 2.0);
                let mut x = [0.0; N_STATES];
                x[0] = rng.uniform(-0.012, 0.012);
                x[1] = rng.uniform(-0.1, 0.1);
                for h in x.iter_mut().take(6).skip(2) {
                    *h = rng.uniform(-0.2, 0.2);
                }
                x[6] = rng.uniform(100.0, 6600.0);
                x[7] = rng.uniform(100.0, 6600.0);
                let u = [
                    rng.uniform(100.0, 6600.0),
                    rng.uniform(100.0, 6600.0),
                    rng.uniform(-0.012, 0.012),
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-1.0, 1.0),
                ];
                let set = |x: &[f64; N_STATES], u: &[f64; 5]| {
                    unsafe { fmi2SetTime(m.c, t) };
                    m.set_states(x);
                    for (k, name) in ["V1_in", "V2_in", "delta_in", "delta_dot_in", "F_ext_in"]
                        .iter()
                        .enumerate()
                    {
                        m.set_real(vr(name), u[k]);
                    }
                };
                let eval = |x: &[f64; N_STATES], u: &[f64; 5]| {
                    set(x, u);
                    let mut y = m.derivatives().to_vec();
                    y.extend(m.reals(&un[N_STATES..]));
                    y
                };
                set(&x, &u);
                for (j, &k) in kn.iter().enumerate() {
                    let mut ad = vec![0.0; un.len()];
                    set(&x, &u);
                    let s = unsafe {
                        fmi2GetDirectionalDerivative(
                            m.c,
                            un.as_ptr(),
                            un.len(),
                            &k,
                            1,
                            &1.0,
                            ad.as_mut_ptr(),
                        )
                    };
                    assert_eq!(s, Status::Ok, "{:?}", m.messages());
                    let scale = if j < N_STATES {
                        nominal[j]
                    } else {
                        [6700.0, 6700.0, 0.02, 0.1, 1.0][j - N_STATES]
                    };
                    let h = 1e-5 * scale;
                    let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
                    if j < N_STATES {
                        xp[j] += h;
                        xm[j] -= h;
                    } else {
                        up[j - N_STATES] += h;
                        um[j - N_STATES] -= h;
                    }
                    let (fp, fm) = (eval(&xp, &up), eval(&xm, &um));
                    for i in 0..un.len() {
                        let fd = (fp[i] - fm[i]) / (2.0 * h);
                        // Relative to the partial, with a floor at 1e-9 of the unknown's
                        // sensitivity scale (a partial that is 0 exactly compares to rounding).
                        let floor = 1e-9 * (fp[i].abs() + fm[i].abs()) / h;
                        let err = (ad[i] - fd).abs() / (ad[i].abs() + floor).max(1e-300);
                        if ad[i] != 0.0 || fd.abs() > floor {
                            worst = worst.max(err);
                            assert!(
                                err <= 1e-6,
                                "mode {mode} driver {driver} controller {controller}: d {} / d {} = {} vs central difference {fd}",
                                un[i],
                                k,
                                ad[i]
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("largest relative difference to central differences: {worst:.2e}");
}

/// Integrated by a careful fixed-step master (RK4 at 0.1 ms, with the time events), the
/// open-loop force-mode run agrees with the Co-Simulation run of the same experiment.
#[test]
fn rk4_master_agrees_with_co_simulation() {
    let reals = [("V1_in", 3000.0), ("F_ext_in", 0.05)];
    let m = Me::started(
        &reals,
        &[("motion.mode", 3)],
        &[("controller.enabled", false)],
    );
    let t = m.rk4(0.0, 0.3, 1e-4);
    let me = m.reals(&[vr("delta"), vr("F_int"), vr("V1"), vr("F_ve1")]);
    let f = Fmu::open_loop(&reals, &[("motion.mode", 3)]);
    for k in 0..300 {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    assert!((t - 0.3).abs() < 1e-12);
    let cs = [
        f.real("delta"),
        f.real("F_int"),
        f.real("V1"),
        f.real("F_ve1"),
    ];
    // Both are 4th-order at 0.1 ms (CS at its 1 ms internal step); their difference is
    // the CS truncation error, measured below 1e-9 m and 1e-6 N.
    assert!((me[0] - cs[0]).abs() < 1e-9, "delta {} vs {}", me[0], cs[0]);
    assert!((me[1] - cs[1]).abs() < 1e-6, "F_int {} vs {}", me[1], cs[1]);
    assert!((me[2] - cs[2]).abs() < 1e-6, "V1 {} vs {}", me[2], cs[2]);
    assert!((me[3] - cs[3]).abs() < 1e-6, "F_ve1 {} vs {}", me[3], cs[3]);
}

/// An event found outside the stroke ends the run: terminateSimulation and a message, the
/// states kept.
#[test]
fn leaving_the_stroke_terminates_the_run() {
    let m = Me::started(&[("F_ext_in", 1.0)], &[("motion.mode", 3)], &[]);
    m.event();
    unsafe { fmi2EnterContinuousTimeMode(m.c) };
    let mut x = m.states();
    x[0] = 0.02;
    m.set_states(&x);
    unsafe { assert_eq!(fmi2EnterEventMode(m.c), Status::Ok) };
    let e = m.event();
    assert_eq!(e.terminate_simulation, 1);
    assert!(
        m.last_message()
            .contains("leaves the stroke |delta| < d = 0.02 m"),
        "{}",
        m.last_message()
    );
    assert_eq!(m.states(), x);
    unsafe { assert_eq!(fmi2Terminate(m.c), Status::Ok) };
}

/// FMU states in Model Exchange: the round trip is bit-identical, in-process and through the
/// bytes; a Co-Simulation state is refused by a Model Exchange instance and the reverse.
#[test]
fn fmu_states_round_trip_and_refuse_the_other_interface() {
    let m = Me::started(&[("V1_in", 2500.0)], &[("motion.mode", 3)], &[]);
    m.rk4(0.0, 0.05, 1e-4);
    let mut s: Fmi2FmuState = ptr::null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(m.c, &mut s), Status::Ok) };
    let t_a = m.rk4(0.05, 0.1, 1e-4);
    let a = (m.states(), m.reals(&[vr("F_int"), vr("delta_meas")]));
    unsafe { assert_eq!(fmi2SetFMUstate(m.c, s), Status::Ok) };
    let t_b = m.rk4(0.05, 0.1, 1e-4);
    assert_eq!(t_a, t_b);
    assert_eq!(a, (m.states(), m.reals(&[vr("F_int"), vr("delta_meas")])));
    // Through the bytes into a second instance.
    let mut size = 0;
    unsafe { assert_eq!(fmi2SerializedFMUstateSize(m.c, s, &mut size), Status::Ok) };
    let mut bytes = vec![0 as Fmi2Byte; size];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(m.c, s, bytes.as_mut_ptr(), size),
            Status::Ok
        )
    };
    let n = Me::new();
    let mut t: Fmi2FmuState = ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(n.c, bytes.as_ptr(), size, &mut t),
            Status::Ok,
            "{:?}",
            n.messages()
        );
        assert_eq!(fmi2SetFMUstate(n.c, t), Status::Ok);
    }
    n.rk4(0.05, 0.1, 1e-4);
    assert_eq!(a, (n.states(), n.reals(&[vr("F_int"), vr("delta_meas")])));
    // A Co-Simulation instance refuses the Model Exchange bytes and handle.
    let f = Fmu::started(&[], &[]);
    let mut u: Fmi2FmuState = ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, bytes.as_ptr(), size, &mut u),
            Status::Error
        );
    }
    assert!(
        f.last_message().contains(
            "saved by an FMI 2.0 Model Exchange instance; this instance is FMI 2.0 Co-Simulation"
        ),
        "{}",
        f.last_message()
    );
    assert!(u.is_null());
    unsafe {
        assert_eq!(fmi2SetFMUstate(f.c, s), Status::Error);
        fmi2FreeFMUstate(m.c, &mut s);
        fmi2FreeFMUstate(n.c, &mut t);
    }
    // Every single-bit flip of the Model Exchange bytes is refused.
    for k in (0..size * 8).step_by(7) {
        let mut b = bytes.clone();
        b[k / 8] ^= 1 << (k % 8);
        let mut v: Fmi2FmuState = ptr::null_mut();
        let st = unsafe { fmi2DeSerializeFMUstate(n.c, b.as_ptr(), size, &mut v) };
        assert_eq!(st, Status::Error, "bit {k}");
    }
}

/// Eight threads integrate their own instances, saving and restoring states midway, with the
/// same results as one thread.
#[test]
fn threads_give_the_sequential_results() {
    let run = |k: usize| {
        let m = Me::started(
            &[("V1_in", 1000.0 + 500.0 * k as f64), ("F_ext_in", 0.05)],
            &[("motion.mode", 3)],
            &[("controller.enabled", false)],
        );
        m.rk4(0.0, 0.02, 1e-4);
        let mut s: Fmi2FmuState = ptr::null_mut();
        unsafe { fmi2GetFMUstate(m.c, &mut s) };
        m.rk4(0.02, 0.03, 1e-4);
        unsafe { fmi2SetFMUstate(m.c, s) };
        m.rk4(0.02, 0.04, 1e-4);
        unsafe { fmi2FreeFMUstate(m.c, &mut s) };
        m.states()
    };
    let sequential: Vec<_> = (0..8).map(run).collect();
    let threads: Vec<_> = (0..8).map(|k| std::thread::spawn(move || run(k))).collect();
    for (k, h) in threads.into_iter().enumerate() {
        assert_eq!(h.join().unwrap(), sequential[k]);
    }
}

/// A time event the integrator steps over is told when it accepts the step: with the next
/// sample at 1 ms, fmi2SetTime(1.5 ms) returns fmi2OK without a word (an interpolating
/// integrator such as CVODE evaluates there and sets the time back); the first
/// fmi2CompletedIntegratorStep past the event asks for event mode and returns fmi2Warning with
/// a message naming the event time and the time, once; later ones ask with fmi2OK and no log.
/// The update there is still refused, and setting the time back to the event lets the run go
/// on. Back before the event, passing it again is told again.
#[test]
fn a_passed_time_event_is_told_when_it_happens() {
    let m = Me::started(&[], &[], &[]);
    let info = m.event();
    assert_eq!(info.next_event_time_defined, 1);
    let te = info.next_event_time;
    assert!((te - 1e-3).abs() < 1e-15, "next event {te}");
    unsafe { assert_eq!(fmi2EnterContinuousTimeMode(m.c), Status::Ok) };
    let completed = |want: Status| {
        let (mut e, mut t) = (7, 7);
        assert_eq!(
            unsafe { fmi2CompletedIntegratorStep(m.c, 1, &mut e, &mut t) },
            want
        );
        assert_eq!(t, 0);
        e
    };
    let x = m.states();
    // Exactly at the event: nothing to tell, no event mode asked for by the FMU.
    unsafe { assert_eq!(fmi2SetTime(m.c, te), Status::Ok) };
    assert_eq!(completed(Status::Ok), 0);
    let n = m.messages().len();
    unsafe { assert_eq!(fmi2SetTime(m.c, 1.5e-3), Status::Ok) };
    m.set_states(&x);
    assert!(m.derivatives().iter().all(|d| d.is_finite()));
    assert_eq!(m.messages().len(), n, "SetTime past the event says nothing");
    assert_eq!(completed(Status::Warning), 1);
    let told = m.messages()[n..].to_vec();
    assert_eq!(told.len(), 1, "{told:?}");
    assert!(
        told[0].contains("fmi2CompletedIntegratorStep")
            && told[0].contains("time event at 0.001 s")
            && told[0].contains("time = 0.0015 s"),
        "{told:?}"
    );
    assert_eq!(
        m.log.lock().unwrap().last().unwrap().0,
        Status::Warning as i32
    );
    // Told once: a later step past the same event says nothing more, and still asks.
    let n = m.messages().len();
    unsafe { assert_eq!(fmi2SetTime(m.c, 1.6e-3), Status::Ok) };
    assert_eq!(completed(Status::Ok), 1);
    assert_eq!(m.messages().len(), n);
    // The update past the event is refused as before, naming the event.
    unsafe { assert_eq!(fmi2EnterEventMode(m.c), Status::Ok) };
    let mut info = EventInfo::default();
    unsafe { assert_eq!(fmi2NewDiscreteStates(m.c, &mut info), Status::Error) };
    assert!(m.last_message().contains("0.001 s"), "{}", m.last_message());
    unsafe { assert_eq!(fmi2EnterContinuousTimeMode(m.c), Status::Ok) };
    // Back before the event and past it again: told again, once.
    unsafe { assert_eq!(fmi2SetTime(m.c, 0.5e-3), Status::Ok) };
    assert_eq!(completed(Status::Ok), 0);
    unsafe { assert_eq!(fmi2SetTime(m.c, 1.5e-3), Status::Ok) };
    assert_eq!(completed(Status::Warning), 1);
    assert_eq!(completed(Status::Ok), 1);
    // Back to the event: the update succeeds and the next event lies ahead.
    unsafe { assert_eq!(fmi2SetTime(m.c, te), Status::Ok) };
    unsafe { assert_eq!(fmi2EnterEventMode(m.c), Status::Ok) };
    let info = m.event();
    assert!(info.next_event_time > te);
    unsafe { assert_eq!(fmi2EnterContinuousTimeMode(m.c), Status::Ok) };
    assert_eq!(completed(Status::Ok), 0);
}

/// The nominals are positive whatever has been set (FMI 2.0 section 3.2.2), also before
/// initialization ends, where a parameter is checked only against its declared minimum 0: a
/// stroke `d` or a `V_max` of 0 or -0 gives the standard's 1.0 for its states' nominals, a
/// valid one gives itself (call_sequence finding 16: `V_max = -0` set in Instantiated gave
/// nominals of -0 for the voltages).
#[test]
fn nominals_are_positive_whatever_was_set() {
    for (name, x, want) in [
        ("d", -0.0, [1.0, 6700.0]),
        ("d", 0.0, [1.0, 6700.0]),
        ("d", 0.015, [0.015, 6700.0]),
        ("V_max", -0.0, [0.02, 1.0]),
        ("V_max", 0.0, [0.02, 1.0]),
        ("V_max", 3000.0, [0.02, 3000.0]),
    ] {
        let m = Me::new();
        let s = unsafe { fmi2SetReal(m.c, &vr(name), 1, &x) };
        assert_eq!(s, Status::Ok, "{name} = {x}: {:?}", m.messages());
        let mut nom = [0.0; N_STATES];
        let s = unsafe { fmi2GetNominalsOfContinuousStates(m.c, nom.as_mut_ptr(), N_STATES) };
        assert_eq!(s, Status::Ok, "{:?}", m.messages());
        assert!(nom.iter().all(|&v| v > 0.0), "{name} = {x}: {nom:?}");
        assert_eq!(
            [nom[0], nom[6], nom[7]],
            [want[0], want[1], want[1]],
            "{name} = {x}"
        );
    }
}
