//! Value paths of the C API that the reference runs do not reach: the output derivatives of
//! every continuous output (against a central difference of the outputs), the warnings and
//! errors that name what was refused.

mod common;

use common::{vr, Fmu};
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;

const CONTINUOUS: [&str; 12] = [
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
];

/// A coupling: its name, Real and Integer start values.
type Case<'a> = (&'a str, Vec<(&'a str, f64)>, Vec<(&'a str, i32)>);

/// An open-loop run with both films driven, stepped to `t` (in steps of at most 1 ms).
fn run_to(reals: &[(&str, f64)], ints: &[(&str, i32)], t: f64) -> Fmu {
    let f = Fmu::open_loop(reals, ints);
    let mut now = 0.0;
    while now < t {
        let h = (t - now).min(1e-3);
        assert_eq!(f.step(now, h), Status::Ok, "{:?}", f.messages());
        now = if t - now <= 1e-3 { t } else { now + h };
    }
    f
}

fn derivative(f: &Fmu, name: &str) -> f64 {
    let mut d = f64::NAN;
    let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(name), 1, &1, &mut d) };
    assert_eq!(s, Status::Ok, "{name}: {:?}", f.messages());
    d
}

/// dy/dt of every continuous output against (y(t + e) - y(t - e)) / 2e, in the profile and the
/// force coupling, at t = 50 ms where the drivers still rise (dV/dt ~ 5e3 V/s).
#[test]
fn every_output_derivative_matches_a_central_difference() {
    let cases: [Case; 2] = [
        (
            "profile",
            vec![("V1_in", 3000.0), ("V2_in", 4500.0)],
            vec![],
        ),
        (
            "force",
            vec![("V1_in", 3000.0), ("V2_in", 4500.0), ("F_ext_in", 0.1)],
            vec![("motion.mode", 3)],
        ),
    ];
    let (t, e) = (0.05, 1e-6);
    for (mode, reals, ints) in &cases {
        let f = run_to(reals, ints, t);
        let (a, b) = (run_to(reals, ints, t + e), run_to(reals, ints, t - e));
        for name in CONTINUOUS {
            if *mode == "force" && name == "delta_ddot" {
                continue; // m delta_ddot = F_ext - F_act: its rate is -dF_act/dt / m, checked below
            }
            let an = derivative(&f, name);
            let fd = (a.real(name) - b.real(name)) / (2.0 * e);
            // Rounding of the difference: eps |y| / e (4e-7 V/s for 3000 V); otherwise the
            // e^2 truncation, below 1e-8 relative (the unit test in sim.rs measures 1.3e-9).
            let tol = 1e-7 * (1.0 + an.abs()) + 1e-15 * a.real(name).abs() / e;
            assert!(
                (an - fd).abs() <= tol,
                "{mode}: d{name}/dt = {an}, central difference {fd}"
            );
        }
        if *mode == "force" {
            let m = 0.105;
            let want = -derivative(&f, "F_act") / m;
            assert!((derivative(&f, "delta_ddot") - want).abs() <= 1e-9 * want.abs().max(1.0));
        }
    }
}

#[test]
fn output_derivatives_refuse_what_is_not_an_output() {
    let f = run_to(&[], &[], 0.01);
    let mut d = f64::NAN;
    // The sampled (discrete) outputs are piecewise constant: their derivative is 0.
    for name in ["V1_cmd", "est.F_int", "delta_meas"] {
        let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(name), 1, &1, &mut d) };
        assert_eq!((s, d), (Status::Ok, 0.0), "{name}");
    }
    // The triangle reference falls at 4 A / P = 1 N/s at t = 0.01 s.
    let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr("F_ref"), 1, &1, &mut d) };
    assert_eq!(s, Status::Ok);
    assert!((d + 1.0).abs() < 1e-12, "dF_ref/dt = {d}");
    for name in ["V1_in", "controller.L[1,1]"] {
        let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(name), 1, &1, &mut d) };
        assert_eq!(s, Status::Error, "{name}");
        assert!(f.last_message().contains(name), "{}", f.last_message());
    }
    let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr("F_int"), 1, &2, &mut d) };
    assert_eq!(s, Status::Error);
    assert!(f.last_message().contains("order 2"), "{}", f.last_message());
}

/// Absurd but finite parameters can overflow a rate that no value overflows: the profile's
/// `m A (2 pi f)^2` is bounded at initialization (finite at m = 1e307 kg, A = 10 mm, f = 5 Hz:
/// 9.87e307 N), but `dF_int/dt = m A (2 pi f)^3` is 3.1e309 N/s there, which is infinite; and
/// the triangle reference of 1e303 N over a 1 us period falls at 4 A / P = 4e309 N/s. The call
/// is a Discard naming the output and the time: nothing is written, the instance is as
/// before, and the other outputs' rates (and the run) go on.
#[test]
fn output_derivatives_that_overflow_are_a_discard_and_write_nothing() {
    let cases: [Case; 2] = [
        (
            "F_int",
            vec![
                ("m", 1e307),
                ("motion.amplitude", 0.01),
                ("motion.frequency", 5.0),
            ],
            vec![],
        ),
        (
            "F_ref",
            vec![("reference.amplitude", 1e303), ("reference.period", 1e-6)],
            vec![],
        ),
    ];
    for (name, reals, ints) in &cases {
        let f = if *name == "F_ref" {
            Fmu::started(reals, ints)
        } else {
            Fmu::open_loop(reals, ints)
        };
        let t = 2.5e-7;
        assert_eq!(f.step(0.0, t), Status::Ok, "{name}: {:?}", f.messages());
        let (status, d) = rates(&f, &["delta", name], &[1, 1]);
        assert_eq!(status, Status::Discard, "{name}");
        assert_eq!(d, [7.0, 7.0], "{name}: written");
        let m = f.last_message();
        assert!(
            m.contains(&format!("the derivative of {name} at t = {t} s is"))
                && m.contains("not finite")
                && m.contains("nothing was written"),
            "{m}"
        );
        // The other rates are answered, and the run goes on.
        assert!(derivative(&f, "delta").is_finite(), "{name}");
        assert_eq!(f.step(t, 1e-3), Status::Ok, "{name}: {:?}", f.messages());
    }
}

/// `fmi2GetRealOutputDerivatives` of `names` with `orders`, into `[7.0; n]`: its status and
/// what it left there.
fn rates(f: &Fmu, names: &[&str], orders: &[i32]) -> (Status, Vec<f64>) {
    let refs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
    let mut d = vec![7.0; names.len()];
    let s = unsafe {
        fmi2GetRealOutputDerivatives(
            f.c,
            refs.as_ptr(),
            refs.len(),
            orders.as_ptr(),
            d.as_mut_ptr(),
        )
    };
    (s, d)
}

/// Nothing is written unless every value reference, order and rate of the call is valid,
/// wherever the bad one stands: an order 2 or a variable that is not an output after a valid
/// one is refused with fmi2Error and leaves the caller's array as it was. An empty call
/// succeeds and touches nothing.
#[test]
fn output_derivatives_write_nothing_unless_every_one_is_answered() {
    let f = run_to(&[], &[], 0.01);
    for (names, orders, words) in [
        (["delta", "F_int"], [1, 2], "order 2"),
        (["delta", "V1_in"], [1, 1], "V1_in"),
        (["V1_in", "delta"], [1, 1], "V1_in"),
    ] {
        let (s, d) = rates(&f, &names, &orders);
        assert_eq!(s, Status::Error, "{names:?} {orders:?}");
        assert_eq!(d, [7.0, 7.0], "{names:?} {orders:?}: written");
        assert!(f.last_message().contains(words), "{}", f.last_message());
    }
    let (s, d) = rates(&f, &["delta", "F_int"], &[1, 1]);
    assert_eq!(s, Status::Ok);
    assert!(d.iter().all(|x| x.is_finite() && *x != 7.0), "{d:?}");
    let mut x = 7.0;
    let s = unsafe { fmi2GetRealOutputDerivatives(f.c, &vr("delta"), 0, &1, &mut x) };
    assert_eq!((s, x), (Status::Ok, 7.0));
}

#[test]
fn input_derivatives_of_held_inputs_are_ignored_with_a_warning() {
    let f = Fmu::open_loop(&[], &[("motion.mode", 2)]);
    let n = f.messages().len();
    let s = unsafe { fmi2SetRealInputDerivatives(f.c, &vr("delta_in"), 1, &1, &0.01) };
    assert_eq!(s, Status::Ok);
    assert_eq!(f.messages().len(), n, "{:?}", f.messages());
    let s = unsafe { fmi2SetRealInputDerivatives(f.c, &vr("V1_in"), 1, &1, &100.0) };
    assert_eq!(s, Status::Warning);
    assert!(f.last_message().contains("V1_in"), "{}", f.last_message());
    // The accepted derivative acts: delta follows delta_in + 0.01 t over the step.
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    assert!(
        (f.real("delta") - 1e-5).abs() < 1e-15,
        "{}",
        f.real("delta")
    );
}

#[test]
fn refused_sets_name_the_reason() {
    let f = Fmu::new();
    assert_eq!(f.setup(0.0), Status::Ok);
    assert_eq!(f.set_real("F_int", 1.0), Status::Error);
    assert!(
        f.last_message().contains("F_int") && f.last_message().contains("output"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real("controller.L[1,1]", 1.0), Status::Error);
    assert!(
        f.last_message().contains("calculated parameter"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real("d", -0.01), Status::Error);
    assert!(
        f.last_message().contains("below its minimum"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real("d", 0.0205), Status::Ok);
}

/// A sample due just after a communication point is taken at its own time, not at the point
/// (the "due now" tolerance is 1e-9 of solver.max_step, 1e-12 s here): with sensor.Ts =
/// 1.0000001 ms and no noise, the step to 1 ms still holds the sample of t = 0 (delta = 0 in
/// the profile), and the step to 2 ms has taken the one at 1.0000001 ms.
#[test]
fn a_sample_just_after_a_grid_point_waits_for_its_time() {
    let f = Fmu::open_loop(
        &[
            ("sensor.Ts", 1.0000001e-3),
            ("sensor.var_pos", 0.0),
            ("sensor.var_force", 0.0),
        ],
        &[],
    );
    assert_eq!(f.real("delta_meas"), 0.0);
    assert_eq!(f.step(0.0, 1e-3), Status::Ok);
    assert_eq!(
        f.real("delta_meas"),
        0.0,
        "the sample at 1.0000001 ms taken at 1 ms"
    );
    assert_eq!(f.step(1e-3, 1e-3), Status::Ok);
    assert_ne!(
        f.real("delta_meas"),
        0.0,
        "the sample at 1.0000001 ms not taken"
    );
}
