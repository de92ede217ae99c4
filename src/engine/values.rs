//! The values of all variables by value reference, with their checks; the inputs a step
//! sees, and the outputs and calculated parameters it writes. Each output is bound to its
//! value reference once, in [`REAL_OUTPUTS`] and [`BOOL_OUTPUTS`].

use super::error::ValueProblem;
use crate::control::observer::ObserverParams;
use crate::control::sensors::SensorParams;
use crate::control::ControlConfig;
use crate::math;
use crate::model::params::{DriverParams, FilmParams, QlvParams, SpringParams};
use crate::model::{Forces, InputPoly, Params};
use crate::sim::{Config, Inputs, MotionMode, Outputs, Simulation};
use crate::variables::{self as vars, vr, Kind, N_VARS, VARIABLES};
use std::ffi::CString;

/// The values of all variables of a variable table, by table index. Strings are kept as C
/// strings, so that a face's string getter can hand out pointers that stay valid until the next call.
/// The plant uses [`VARIABLES`]; the controller unit its own table, with the same layout.
#[derive(Clone, Debug)]
pub struct Values {
    pub reals: Vec<f64>,
    pub ints: Vec<i32>,
    pub bools: Vec<bool>,
    pub strings: Vec<CString>,
}

impl Values {
    /// The start values of the plant's table.
    pub fn start() -> Self {
        Self::start_of(VARIABLES)
    }

    /// The start values of a variable table.
    pub fn start_of(table: &[vars::Var]) -> Self {
        let n = table.len();
        let mut v = Values {
            reals: vec![0.0; n],
            ints: vec![0; n],
            bools: vec![false; n],
            strings: vec![CString::default(); n],
        };
        for (i, var) in table.iter().enumerate() {
            match var.kind {
                Kind::Real { start, .. } => v.reals[i] = start.unwrap_or(0.0),
                Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => v.ints[i] = start,
                Kind::Boolean { start } => v.bools[i] = start,
                Kind::String { start } => v.strings[i] = CString::new(start).unwrap_or_default(),
            }
        }
        v
    }

    pub fn real(&self, vr: u32) -> f64 {
        vars::index_of(vr).map_or(f64::NAN, |i| self.reals[i])
    }
    pub fn int(&self, vr: u32) -> i32 {
        vars::index_of(vr).map_or(0, |i| self.ints[i])
    }
    pub fn bool(&self, vr: u32) -> bool {
        vars::index_of(vr).is_some_and(|i| self.bools[i])
    }
    pub fn set_real(&mut self, vr: u32, v: f64) {
        if let Some(i) = vars::index_of(vr) {
            self.reals[i] = v;
        }
    }
    pub fn set_bool(&mut self, vr: u32, v: bool) {
        if let Some(i) = vars::index_of(vr) {
            self.bools[i] = v;
        }
    }

    /// The run configuration these values describe.
    pub fn config(&self) -> Config {
        let r = |v| self.real(v);
        Config {
            params: Params {
                r_major: r(vr::R_RING),
                r_minor: r(vr::R_PLATFORM),
                d: r(vr::D),
                m: r(vr::M),
                v_max: r(vr::V_MAX),
                film: FilmParams {
                    t0: r(vr::FILM_T0),
                    lambda_p: r(vr::FILM_LAMBDA_P),
                    lambda_r: r(vr::FILM_LAMBDA_R),
                    eps_r: r(vr::FILM_EPS_R),
                    chi: r(vr::FILM_CHI),
                    xi: r(vr::FILM_XI),
                    yeoh: [r(vr::FILM_C1), r(vr::FILM_C2), r(vr::FILM_C3)],
                },
                qlv: QlvParams {
                    c0: r(vr::QLV_C0),
                    c1: r(vr::QLV_C1),
                    nu: [r(vr::QLV_NU1), r(vr::QLV_NU2)],
                },
                spring: SpringParams {
                    e: r(vr::SPRING_E),
                    r_c: r(vr::SPRING_R_C),
                    r_r: r(vr::SPRING_R_R),
                    k: [r(vr::SPRING_K1), r(vr::SPRING_K2), r(vr::SPRING_K3)],
                    theta_c0: r(vr::SPRING_THETA_C0),
                    theta_p0: r(vr::SPRING_THETA_P0),
                },
                driver: DriverParams {
                    f_c: r(vr::DRIVER_F_C),
                    enabled: self.bool(vr::DRIVER_ENABLED),
                },
            },
            mode: MotionMode::from_i32(self.int(vr::MOTION_MODE)).unwrap_or(MotionMode::Profile),
            amplitude: r(vr::MOTION_AMPLITUDE),
            frequency: r(vr::MOTION_FREQUENCY),
            delta_start: r(vr::MOTION_DELTA_START),
            delta_dot_start: r(vr::MOTION_DELTA_DOT_START),
            max_step: r(vr::SOLVER_MAX_STEP),
            control: control_config(
                r,
                |v| self.bool(v),
                SensorParams {
                    ts: r(vr::SENSOR_TS),
                    var: [r(vr::SENSOR_VAR_POS), r(vr::SENSOR_VAR_FORCE)],
                    noise: self.bool(vr::SENSOR_NOISE),
                    seed: self.int(vr::SENSOR_SEED),
                },
                self.bool(vr::CONTROLLER_ENABLED),
            ),
        }
    }
}

/// The embedded controller's configuration (eqs 15-19) from the values `r` (reals) and `b`
/// (booleans) by value reference, of either table, with the sensor stage `sensor` and the
/// switch `enabled`.
pub fn control_config(
    r: impl Fn(u32) -> f64,
    b: impl Fn(u32) -> bool,
    sensor: SensorParams,
    enabled: bool,
) -> ControlConfig {
    ControlConfig {
        sensor,
        observer: ObserverParams {
            m: r(vr::CONTROLLER_M),
            k_l: r(vr::CONTROLLER_K_L),
            u: [r(vr::CONTROLLER_U1), r(vr::CONTROLLER_U2)],
            w: [r(vr::CONTROLLER_W_POS), r(vr::CONTROLLER_W_FORCE)],
        },
        enabled,
        ts: r(vr::CONTROLLER_TS),
        g: r(vr::CONTROLLER_G),
        reference_from_input: b(vr::REFERENCE_USE_INPUT),
        reference_amplitude: r(vr::REFERENCE_AMPLITUDE),
        reference_period: r(vr::REFERENCE_PERIOD),
        d: r(vr::D),
        v_max: r(vr::V_MAX),
    }
}

/// What is wrong with `value` for `var` (finite, within min/max, a valid enumeration item),
/// or None.
pub fn value_problem(var: &vars::Var, value: Value) -> Option<ValueProblem> {
    match (var.kind, value) {
        (Kind::Real { min, max, .. }, Value::Real(x)) => {
            if !x.is_finite() {
                return Some(ValueProblem::NotFinite(x));
            }
            if let Some(min) = min.filter(|&lo| x < lo) {
                return Some(ValueProblem::BelowMin { value: x, min });
            }
            if let Some(max) = max.filter(|&hi| x > hi) {
                return Some(ValueProblem::AboveMax { value: x, max });
            }
        }
        (Kind::Integer { min, max, .. }, Value::Int(x))
            if min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi) =>
        {
            return Some(ValueProblem::IntOutside { value: x, min, max });
        }
        (Kind::Enumeration { ty, .. }, Value::Int(x)) => {
            let items = vars::ENUMERATIONS
                .iter()
                .find(|e| e.name == ty)
                .map_or(&[][..], |e| e.items);
            if !items.iter().any(|it| it.1 == x) {
                return Some(ValueProblem::NotAnItem {
                    value: x,
                    ty,
                    items,
                });
            }
        }
        _ => {}
    }
    None
}

/// The inputs over a step starting at `t`, from the held values and input derivatives.
#[inline(always)]
pub fn inputs_of(values: &Values, derivs: &[[f64; 2]; N_VARS], t: f64) -> Inputs {
    // The plant's values have N_VARS entries: indexing the array needs no checks.
    match <&[f64; N_VARS]>::try_from(&values.reals[..]) {
        Ok(reals) => inputs_from(reals, derivs, t),
        Err(_) => inputs_from(&values.reals[..], derivs, t),
    }
}

/// [`inputs_of`] on the values as an array (no bounds checks) or, should the table have
/// another length, as a slice.
#[inline(always)]
fn inputs_from<R: std::ops::Index<usize, Output = f64> + ?Sized>(
    reals: &R,
    derivs: &[[f64; 2]; N_VARS],
    t: f64,
) -> Inputs {
    // The inputs' table indices, evaluated at compile time (a `const` item, not a call on
    // the step path).
    const V1_IN: usize = vars::index_const(vr::V1_IN);
    const V2_IN: usize = vars::index_const(vr::V2_IN);
    const DELTA_IN: usize = vars::index_const(vr::DELTA_IN);
    const DELTA_DOT_IN: usize = vars::index_const(vr::DELTA_DOT_IN);
    const F_EXT_IN: usize = vars::index_const(vr::F_EXT_IN);
    const F_REF_IN: usize = vars::index_const(vr::F_REF_IN);
    let poly = |i: usize| InputPoly {
        t0: t,
        c: [reals[i], derivs[i][0], derivs[i][1]],
    };
    Inputs {
        v_cmd: [reals[V1_IN], reals[V2_IN]],
        delta: poly(DELTA_IN),
        delta_dot: poly(DELTA_DOT_IN),
        f_ext: poly(F_EXT_IN),
        f_ref: reals[F_REF_IN],
    }
}

/// Writes the outputs and calculated parameters of `sim` into `values`: they are a function
/// of the run's state and the held inputs.
pub fn write_outputs(
    values: &mut Values,
    derivs: &[[f64; 2]; N_VARS],
    sim: Option<&Simulation>,
    model_exchange: bool,
) {
    let inputs = sim.map(|s| inputs_of(values, derivs, s.time()));
    write_outputs_with(values, sim, inputs.as_ref(), model_exchange);
}

/// As [`write_outputs`], with the inputs the run saw: after a Co-Simulation step these are
/// the step's polynomials, anchored at its start, so that extrapolated inputs (delta_in,
/// delta_dot_in, F_ext_in with their derivatives) are evaluated at its end.
pub fn write_outputs_with(
    values: &mut Values,
    sim: Option<&Simulation>,
    inputs: Option<&Inputs>,
    model_exchange: bool,
) {
    write_calculated(values, sim);
    let (Some(sim), Some(inputs)) = (sim, inputs) else {
        return;
    };
    let o = if model_exchange {
        sim.me_outputs(inputs)
    } else {
        sim.outputs(inputs)
    };
    write_output_values(values, &o);
}

/// An output of a run that is not finite: its name and value.
pub type OutputNotFinite = (&'static str, f64);

/// The outputs after a Co-Simulation step, from the inputs the step integrated, if every one
/// is finite: returns whether they were written. The calculated parameters are not
/// rewritten: they are fixed for a run, and were written when it was built
/// ([`write_outputs`]). When not ([`write_finite_step_outputs`] then writes them).
#[inline(always)]
pub fn write_step_outputs(
    values: &mut Values,
    sim: &Simulation,
    inputs: &Inputs,
    forces: Option<Forces<f64>>,
) -> bool {
    let o = sim.outputs_with(inputs, forces);
    let written = outputs_finite(&o);
    if written {
        write_output_values(values, &o);
    }
    written
}

/// Whether every output of `o`, computed at the end of a step, is finite, from one of them.
/// The plant state (delta, delta_dot, the voltages) is finite, as every substep checks, and
/// so are the controller's held values (samples, estimates, commands), which it checks
/// (`ControlLoop::on_events_at`); the reference is a bounded function of the time. What
/// remains can overflow from finite values: F_int = m delta_ddot + F_act, with F_act =
/// (F_ve1 - F_em1) - (F_ve2 - F_em2) + F_s (eqs 12 and 14), in the profile and in position
/// mode; delta_ddot = (F_ext_in - F_act) / m in force mode. All of them enter F_dist = F_int -
/// m_c delta_ddot - K_l delta - F_em,l (eq 14), and a sum with an infinite or NaN term is never
/// finite: F_dist tells. (A debug build asserts the conclusion, and the fuzz targets run one.)
#[inline(always)]
fn outputs_finite(o: &Outputs) -> bool {
    let finite = o.f_dist.is_finite();
    debug_assert!(
        !finite || REAL_OUTPUTS.iter().all(|(_, get)| get(o).is_finite()),
        "an output is not finite though F_dist is: {o:?}"
    );
    finite
}

/// After a step whose outputs are not all finite ([`write_step_outputs`]): each output that
/// is finite is written; one that is not (an overflow of absurd inputs or parameters from a
/// finite plant state, such as `m delta_ddot` in F_int, eq 14) keeps its last value, which is
/// finite. Returns the first that is not, if one is not (a sum of finite outputs may overflow).
#[cold]
#[inline(never)]
pub fn write_finite_step_outputs(
    values: &mut Values,
    sim: &Simulation,
    inputs: &Inputs,
    forces: Option<Forces<f64>>,
) -> Result<(), OutputNotFinite> {
    write_finite_outputs(values, &sim.outputs_with(inputs, forces))
}

/// After a step that stopped early (at the stroke): the outputs at the time it stopped, each
/// where it is finite; one that is not (an overflow of the inputs or parameters there) keeps
/// its last value, which is finite, as every output of a run is.
#[cold]
#[inline(never)]
pub fn write_stopped_step_outputs(values: &mut Values, sim: &Simulation, inputs: &Inputs) {
    // The stop is the Discard already; an output kept at its last value adds nothing to say.
    let _ = write_finite_outputs(values, &sim.outputs(inputs));
}

/// The first Real output held in `values` that is not finite, if one is not (its name and
/// value): one test for all of them ([`math::zero_if_finite`]). A slot that is not there
/// (never: the indices are the table's) counts as not finite.
pub fn output_not_finite(values: &Values) -> Option<OutputNotFinite> {
    let held = |i: usize| values.reals.get(i).copied().unwrap_or(f64::NAN);
    let z = REAL_OUTPUT_INDEX
        .iter()
        .fold(0.0, |a, &i| a + math::zero_if_finite(held(i)));
    if !z.is_nan() {
        return None;
    }
    REAL_OUTPUT_INDEX
        .iter()
        .zip(REAL_OUTPUTS)
        .find_map(|(&i, (v, _))| {
            let x = held(i);
            (!x.is_finite()).then(|| (vars::by_vr(*v).map_or("?", |var| var.name), x))
        })
}

/// Writes each Real output of `o` that is finite and every Boolean output; returns the first
/// Real output that is not finite (kept at its last value), if one is not.
#[cold]
#[inline(never)]
fn write_finite_outputs(values: &mut Values, o: &Outputs) -> Result<(), OutputNotFinite> {
    let mut first = None;
    for (&i, (v, get)) in REAL_OUTPUT_INDEX.iter().zip(REAL_OUTPUTS) {
        let x = get(o);
        if !x.is_finite() {
            first = first.or(Some((vars::by_vr(*v).map_or("?", |var| var.name), x)));
        } else if let Some(r) = values.reals.get_mut(i) {
            *r = x;
        }
    }
    write_bool_outputs(values, o);
    first.map_or(Ok(()), Err)
}

#[inline(always)]
fn write_output_values(values: &mut Values, o: &Outputs) {
    write_real_outputs(&mut values.reals, o);
    write_bool_outputs(values, o);
}

#[inline(always)]
fn write_bool_outputs(values: &mut Values, o: &Outputs) {
    for (&i, (_, get)) in BOOL_OUTPUT_INDEX.iter().zip(BOOL_OUTPUTS) {
        if let Some(b) = values.bools.get_mut(i) {
            *b = get(o);
        }
    }
}

/// The table index of each Boolean output, in the order of [`BOOL_OUTPUTS`].
const BOOL_OUTPUT_INDEX: [usize; 2] = [
    vars::index_const(BOOL_OUTPUTS[0].0),
    vars::index_const(BOOL_OUTPUTS[1].0),
];

/// Reads one Real output from [`Outputs`].
pub type RealOutput = fn(&Outputs) -> f64;
/// Reads one Boolean output from [`Outputs`].
pub type BoolOutput = fn(&Outputs) -> bool;

/// Defines [`REAL_OUTPUTS`] and, from the same list, the straight-line copy of the outputs
/// that a step writes ([`write_real_outputs`]), so that the two cannot disagree.
macro_rules! real_outputs {
    ($(($vr:expr, |$o:ident| $get:expr)),* $(,)?) => {
        /// Each Real output bound to its value reference, once: the values a step writes and
        /// the output derivatives both read [`Outputs`] through this table.
        pub const REAL_OUTPUTS: &[(u32, RealOutput)] = &[$(($vr, |$o| $get)),*];

        /// The table index of each Real output, in the order of [`REAL_OUTPUTS`].
        const REAL_OUTPUT_INDEX: [usize; REAL_OUTPUTS.len()] = [$(vars::index_const($vr)),*];

        /// Writes the Real outputs of `o`: [`REAL_OUTPUTS`] without its calls through
        /// function pointers and its index look-ups (the indices are constants).
        #[inline(always)]
        fn write_real_outputs(reals: &mut [f64], o: &Outputs) {
            let got = [$({
                let $o = o;
                $get
            }),*];
            // The plant's values have N_VARS entries: indexing the array needs no checks.
            if let Ok(all) = <&mut [f64; N_VARS]>::try_from(&mut *reals) {
                for (&i, x) in REAL_OUTPUT_INDEX.iter().zip(got) {
                    all[i] = x;
                }
            } else {
                for (&i, x) in REAL_OUTPUT_INDEX.iter().zip(got) {
                    if let Some(r) = reals.get_mut(i) {
                        *r = x;
                    }
                }
            }
        }
    };
}

real_outputs![
    (vr::DELTA, |o| o.delta),
    (vr::DELTA_DOT, |o| o.delta_dot),
    (vr::DELTA_DDOT, |o| o.delta_ddot),
    (vr::F_INT, |o| o.f_int),
    (vr::F_ACT, |o| o.f_act),
    (vr::F_S, |o| o.f_s),
    (vr::V1, |o| o.v[0]),
    (vr::V2, |o| o.v[1]),
    (vr::F_EM1, |o| o.f_em[0]),
    (vr::F_EM2, |o| o.f_em[1]),
    (vr::F_VE1, |o| o.f_ve[0]),
    (vr::F_VE2, |o| o.f_ve[1]),
    (vr::DELTA_MEAS, |o| o.meas[0]),
    (vr::F_INT_MEAS, |o| o.meas[1]),
    (vr::F_REF, |o| o.f_ref),
    (vr::V1_CMD, |o| o.v_cmd[0]),
    (vr::V2_CMD, |o| o.v_cmd[1]),
    (vr::EST_DELTA, |o| o.est[0]),
    (vr::EST_DELTA_DOT, |o| o.est[1]),
    (vr::EST_F_DIST, |o| o.est[2]),
    (vr::EST_F_INT, |o| o.est[3]),
    (vr::F_DIST, |o| o.f_dist),
];

/// Each Boolean output bound to its value reference.
pub const BOOL_OUTPUTS: &[(u32, BoolOutput)] = &[
    (vr::V1_SATURATED, |o| o.saturated[0]),
    (vr::V2_SATURATED, |o| o.saturated[1]),
];

/// Writes the calculated parameters: `qlv.c2`, and the Kalman gain `controller.L` of `sim`.
pub fn write_calculated(values: &mut Values, sim: Option<&Simulation>) {
    let c2 = 1.0 - values.real(vr::QLV_C0) - values.real(vr::QLV_C1);
    values.set_real(vr::QLV_C2, c2);
    let Some(sim) = sim else { return };
    let l = *sim.control().gain();
    for i in 0..4 {
        for j in 0..2 {
            values.set_real(vr::CONTROLLER_L_FIRST + 2 * i as u32 + j as u32, l[(i, j)]);
        }
    }
}

/// A value to set, of any non-string base type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Int(i32),
    Bool(bool),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{BaseType, Causality};

    /// A value outside an enumeration names the type's items, "value = name", in order.
    #[test]
    fn a_value_outside_the_enumeration_lists_its_items() {
        let var = VARIABLES.iter().find(|v| v.name == "motion.mode").unwrap();
        let p = value_problem(var, Value::Int(7)).expect("refused");
        assert!(matches!(
            p,
            ValueProblem::NotAnItem {
                value: 7,
                ty: "MotionMode",
                ..
            }
        ));
        assert_eq!(
            p.to_string(),
            "7 is not an item of MotionMode (1 = profile, 2 = position, 3 = force)"
        );
        assert_eq!(value_problem(var, Value::Int(3)), None);
    }

    /// Every output of the table is bound exactly once, Real and Boolean alike.
    #[test]
    fn every_output_is_bound_once() {
        let mut bound: Vec<u32> = REAL_OUTPUTS.iter().map(|b| b.0).collect();
        bound.extend(BOOL_OUTPUTS.iter().map(|b| b.0));
        let mut outputs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
        bound.sort_unstable();
        outputs.sort_unstable();
        assert_eq!(bound, outputs);
        for (v, _) in REAL_OUTPUTS {
            assert_eq!(vars::by_vr(*v).unwrap().kind.base_type(), BaseType::Real);
        }
    }

    /// The straight-line copy writes each output of the table at its value reference: an
    /// Outputs whose fields are all different lands where REAL_OUTPUTS reads them.
    #[test]
    fn the_straight_copy_is_the_table() {
        let mut k = 0.0;
        let mut next = || {
            k += 1.0;
            k
        };
        let o = Outputs {
            delta: next(),
            delta_dot: next(),
            delta_ddot: next(),
            f_int: next(),
            f_act: next(),
            f_s: next(),
            v: [next(), next()],
            f_em: [next(), next()],
            f_ve: [next(), next()],
            meas: [next(), next()],
            f_ref: next(),
            v_cmd: [next(), next()],
            saturated: [true, false],
            est: [next(), next(), next(), next()],
            f_dist: next(),
        };
        let mut values = Values::start();
        write_output_values(&mut values, &o);
        for (v, get) in REAL_OUTPUTS {
            assert_eq!(
                values.real(*v),
                get(&o),
                "{}",
                vars::by_vr(*v).unwrap().name
            );
        }
        assert!(values.bool(vr::V1_SATURATED) && !values.bool(vr::V2_SATURATED));
    }

    /// A step writes every output: values poisoned with NaN all become finite, at
    /// non-default inputs in force mode with the controller on.
    #[test]
    fn a_step_writes_every_output() {
        let mut values = Values::start();
        values.ints[vars::index_of(vr::MOTION_MODE).unwrap()] = 3;
        values.reals[vars::index_of(vr::F_EXT_IN).unwrap()] = 0.2;
        let derivs = [[0.0; 2]; N_VARS];
        let cfg = values.config();
        let inputs = inputs_of(&values, &derivs, 0.0);
        let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
        sim.do_step(0.05, &inputs).unwrap();
        for (v, _) in REAL_OUTPUTS {
            values.reals[vars::index_of(*v).unwrap()] = f64::NAN;
        }
        write_outputs(&mut values, &derivs, Some(&sim), false);
        for (v, _) in REAL_OUTPUTS {
            let x = values.reals[vars::index_of(*v).unwrap()];
            assert!(x.is_finite(), "{} = {x}", vars::by_vr(*v).unwrap().name);
        }
    }
}
