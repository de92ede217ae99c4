//! The content of a serialized DEController state, free of any envelope: what is saved of a
//! [`ControllerModel`], and the checks that make a decoded state one the controller could have
//! produced. The envelope (magic, format version, interface byte, GUID, CRC-32) is the plant's
//! (the FMU-state envelope, which seals this content as it seals the plant's); the GUID field carries DEController's GUID, so that a
//! plant state given to the controller, or the reverse, is refused by name before this
//! payload is read.
//!
//! Every field is checked before anything is built: each value has its variable's type, the
//! parameters and inputs their declared domains (as if set through the API), the outputs and
//! calculated parameters are finite (they are recomputed from the run before any read), the
//! experiment is valid, and a saved run fits its time: the clock on the controller's grid
//! (k controller.Ts from the start), the observer internals finite, and the commands, their
//! saturation flags and the held electric force as the last tick left them (eqs 13, 17, 18).

use super::model::{ControllerModel, Run};
use super::variables::{N_VARS, VARIABLES};
use crate::control::observer::DesignError;
use crate::control::{Clocks, ControlLoop, ControlState, ControlStateError};
use crate::engine::error::{ConfigError, ValueProblem};
use crate::engine::saved::{check_saved_experiment, ExperimentError};
use crate::engine::table::STOP_TIME_EPS;
use crate::engine::values::{value_problem, Value, Values};
use crate::variables::{Causality, Kind};
use serde::{Deserialize, Serialize};
use std::ffi::CString;

/// One variable's saved value, of the variable's type.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub enum SavedValue {
    Real(f64),
    Int(i32),
    Bool(bool),
    Str(Vec<u8>),
}

impl SavedValue {
    fn type_name(&self) -> &'static str {
        match self {
            SavedValue::Real(_) => "Real",
            SavedValue::Int(_) => "Integer",
            SavedValue::Bool(_) => "Boolean",
            SavedValue::Str(_) => "String",
        }
    }
}

/// A saved run: the time and the state of the sampled loop (the observer estimate, the held
/// samples and force, the commands and the clocks). The loop's matrices are recomputed from
/// the parameters (eq 19), which is deterministic, so the run goes on bit for bit.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SavedRun {
    pub time: f64,
    pub control: ControlState,
}

/// The saved content of a DEController instance.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ControllerSaved {
    /// The face's call state, as the face encodes it.
    pub call_state: u8,
    /// One value per variable of the controller's table, in table order.
    pub values: Vec<SavedValue>,
    pub start_time: f64,
    /// The stop time of the experiment, if defined.
    pub stop_time: Option<f64>,
    /// The run, absent before initialization and while initialization values are unsettled.
    pub run: Option<SavedRun>,
    pub dirty: bool,
}

/// Why decoded content is not a state the controller could have produced. Each names the
/// field and the rule.
#[derive(Clone, Debug, PartialEq)]
pub enum ContentError {
    /// Not one value per variable of the table.
    Length { found: usize },
    /// A value of another type than its variable's.
    Type {
        name: &'static str,
        saved: &'static str,
    },
    /// A saved string holds a NUL byte (it could not reach C).
    Nul { name: &'static str },
    /// A parameter or input violates its variable's declared domain.
    Value {
        name: &'static str,
        problem: ValueProblem,
    },
    /// An output or calculated parameter is NaN or infinite.
    NotFinite { name: &'static str, value: f64 },
    /// The experiment, or the run's presence, breaks a rule of every model's state (the
    /// plant's rules: [`check_saved_experiment`]).
    Experiment(ExperimentError),
    /// The saved parameters do not make a valid configuration.
    Config(ConfigError),
    /// The observer cannot be designed for the saved parameters (eq 19).
    Design(DesignError),
    /// The run's time is not finite, lies before the start time or after the stop time.
    Time {
        time: f64,
        start: f64,
        stop: Option<f64>,
    },
    /// The loop's internals violate a rule of the controller.
    Internals(InternalsError),
}

/// Why a saved loop state is not one the controller leaves at its time (the rules of
/// [`check_internals`]).
#[derive(Clone, Debug, PartialEq)]
pub enum InternalsError {
    /// A rule of every sampled loop ([`ControlState::check`]): finite held values, commands
    /// and saturation flags, reciprocal activation, the held force of eq 13, the clocks.
    Control(ControlStateError),
    /// The sample and tick counters differ (the controller samples at each tick).
    Counters { next_sample: u64, next_tick: u64 },
    /// A tick at or after the time was taken (`k`, at `at`): the tick at a communication
    /// point is pending until the step that starts there.
    TickTaken { k: u64, at: f64, time: f64 },
    /// The held measurement is not the sample the last tick read.
    HeldSample { held: [f64; 2], sample: [f64; 2] },
    /// Before the first tick, the loop state differs from the initial one.
    NotInitial,
    /// The noise generator's state is not the seed's (the controller's sensor stage has no
    /// noise, so its generator never advances).
    Noise,
}

impl std::fmt::Display for InternalsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InternalsError::Control(e) => e.fmt(f),
            InternalsError::Counters {
                next_sample,
                next_tick,
            } => write!(
                f,
                "the next sample (next_sample = {next_sample}) and the next tick (next_tick = \
                 {next_tick}) differ; the controller samples at each tick"
            ),
            InternalsError::TickTaken { k, at, time } => write!(
                f,
                "the last tick taken (next_tick - 1 = {k}) at {at} s is not before the time \
                 {time} s: DEController takes the tick at a communication point in the step \
                 that starts there"
            ),
            InternalsError::HeldSample { held, sample } => write!(
                f,
                "the held measurement held_y = {held:?} is not the sample meas = {sample:?} \
                 that the last tick read (the controller samples at each tick)"
            ),
            InternalsError::NotInitial => f.write_str(
                "before the first tick (next_tick = 0) the controller's state must be the \
                 initial one (no estimate, samples or commands yet)",
            ),
            InternalsError::Noise => f.write_str(
                "the noise generator's state (rng) is not the seed's; the controller's sensor \
                 stage has no noise, so it never advances",
            ),
        }
    }
}

impl std::fmt::Display for ContentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ContentError::Length { found } => write!(
                f,
                "{found} values where DEController's variable table has {N_VARS}"
            ),
            ContentError::Type { name, saved } => write!(
                f,
                "{name} is saved as a {saved} value, which is not its variable's type"
            ),
            ContentError::Nul { name } => write!(f, "string {name} holds a NUL byte"),
            ContentError::Value { name, problem } => write!(f, "{name} = {problem}"),
            ContentError::NotFinite { name, value } => {
                write!(f, "{name} = {value} is not a finite number")
            }
            ContentError::Experiment(e) => e.fmt(f),
            ContentError::Config(e) => e.fmt(f),
            ContentError::Design(e) => write!(f, "the observer cannot be designed: {e}"),
            ContentError::Time { time, start, stop } => match stop {
                Some(stop) => write!(
                    f,
                    "the run's time {time} s violates start time {start} s <= time <= stop \
                     time {stop} s"
                ),
                None => write!(
                    f,
                    "the run's time {time} s violates start time {start} s <= time < inf"
                ),
            },
            ContentError::Internals(e) => e.fmt(f),
        }
    }
}

/// The checks of a saved loop state `s` at time `time`, for the loop `fresh` as
/// initialization builds it (its configuration, start time and initial state): first the
/// rules of every sampled loop ([`ControlState::check`]) with the controller's clock rule
/// (the tick due at the time is pending, evaluated from the inputs of that communication
/// point: [`Clocks::Pending`]), then those that DEController adds, whose sensor stage is the
/// identity sampled at each tick: equal sample and tick counters, the noise generator at its
/// seed, every tick taken before the time (the one at it is pending), the initial state
/// before the first tick, and the held observer input equal to the held sample.
pub fn check_internals(
    time: f64,
    s: &ControlState,
    fresh: &ControlLoop,
) -> Result<(), InternalsError> {
    s.check(&fresh.cfg, fresh.t_start(), Clocks::Pending(time))
        .map_err(InternalsError::Control)?;
    if s.next_sample != s.next_tick {
        return Err(InternalsError::Counters {
            next_sample: s.next_sample,
            next_tick: s.next_tick,
        });
    }
    if s.rng != fresh.state.rng {
        return Err(InternalsError::Noise);
    }
    if s.next_tick >= 1 {
        // The tick at a communication point is taken by the step that starts there: every
        // tick taken lies before the time (model.rs, "Coupling semantics").
        let last = fresh.t_start() + (s.next_tick - 1) as f64 * fresh.cfg.ts;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(last < time) {
            return Err(InternalsError::TickTaken {
                k: s.next_tick - 1,
                at: last,
                time,
            });
        }
    }
    if s.next_tick == 0 {
        // Nothing has run: the state is the one the loop starts from.
        return if *s == fresh.state {
            Ok(())
        } else {
            Err(InternalsError::NotInitial)
        };
    }
    if s.held_y != s.meas {
        return Err(InternalsError::HeldSample {
            held: s.held_y,
            sample: s.meas,
        });
    }
    Ok(())
}

impl ControllerSaved {
    /// The content of `m` in call state `call_state`.
    pub fn of(m: &ControllerModel, call_state: u8) -> Self {
        let v = &m.values;
        let values = VARIABLES
            .iter()
            .enumerate()
            .map(|(i, var)| match var.kind {
                Kind::Real { .. } => SavedValue::Real(v.reals[i]),
                Kind::Integer { .. } | Kind::Enumeration { .. } => SavedValue::Int(v.ints[i]),
                Kind::Boolean { .. } => SavedValue::Bool(v.bools[i]),
                Kind::String { .. } => SavedValue::Str(v.strings[i].as_bytes().to_vec()),
            })
            .collect();
        ControllerSaved {
            call_state,
            values,
            start_time: m.start_time,
            stop_time: m.stop_time,
            // An unsettled run is rebuilt from the values anyway (initialization mode).
            run: m.run.as_ref().filter(|_| !m.dirty).map(|r| SavedRun {
                time: r.time,
                control: r.committed.state.clone(),
            }),
            dirty: m.dirty || m.run.is_none(),
        }
    }

    /// Checks every field and rebuilds the controller.
    pub fn into_model(self) -> Result<ControllerModel, ContentError> {
        if self.values.len() != N_VARS {
            return Err(ContentError::Length {
                found: self.values.len(),
            });
        }
        let mut values = Values::start_of(VARIABLES);
        for (i, (var, saved)) in VARIABLES.iter().zip(self.values).enumerate() {
            let value = match (var.kind, saved) {
                (Kind::Real { .. }, SavedValue::Real(x)) => {
                    values.reals[i] = x;
                    Value::Real(x)
                }
                (Kind::Integer { .. } | Kind::Enumeration { .. }, SavedValue::Int(n)) => {
                    values.ints[i] = n;
                    Value::Int(n)
                }
                (Kind::Boolean { .. }, SavedValue::Bool(b)) => {
                    values.bools[i] = b;
                    continue;
                }
                (Kind::String { .. }, SavedValue::Str(bytes)) => {
                    match CString::new(bytes) {
                        Ok(s) => values.strings[i] = s,
                        Err(_) => return Err(ContentError::Nul { name: var.name }),
                    }
                    continue;
                }
                (_, saved) => {
                    return Err(ContentError::Type {
                        name: var.name,
                        saved: saved.type_name(),
                    })
                }
            };
            // Parameters and inputs as if set through the API; outputs and calculated
            // parameters are rewritten from the run before any read, and finite.
            match (var.causality, value) {
                (Causality::Parameter | Causality::Input, v) => {
                    if let Some(problem) = value_problem(var, v) {
                        return Err(ContentError::Value {
                            name: var.name,
                            problem,
                        });
                    }
                }
                (_, Value::Real(x)) if !x.is_finite() => {
                    return Err(ContentError::NotFinite {
                        name: var.name,
                        value: x,
                    })
                }
                _ => {}
            }
        }
        let (start, stop) = (self.start_time, self.stop_time);
        check_saved_experiment(start, stop, self.dirty, self.run.is_some())
            .map_err(ContentError::Experiment)?;
        let mut m = ControllerModel::new();
        m.values = values;
        m.start_time = self.start_time;
        m.stop_time = self.stop_time;
        // Checked above: unsettled exactly when there is no run.
        m.dirty = self.dirty;
        m.run = match self.run {
            None => None,
            Some(run) => Some(m.restore_run(run)?),
        };
        Ok(m)
    }
}

impl ControllerModel {
    /// Rebuilds the saved run over these values, after checking it.
    fn restore_run(&self, run: SavedRun) -> Result<Run, ContentError> {
        let cfg = self.config();
        Self::validate(&cfg).map_err(ContentError::Config)?;
        let (t0, t) = (self.start_time, run.time);
        let beyond_stop = self
            .stop_time
            .is_some_and(|stop| t > stop + STOP_TIME_EPS * stop.abs().max(1.0));
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(t.is_finite() && t >= t0) || beyond_stop {
            return Err(ContentError::Time {
                time: t,
                start: t0,
                stop: self.stop_time,
            });
        }
        // The observer designed once (eq 19), as initialization designs it.
        let mut committed = ControlLoop::new(cfg, t0).map_err(ContentError::Design)?;
        check_internals(t, &run.control, &committed).map_err(ContentError::Internals)?;
        committed.state = run.control;
        Ok(Run { committed, time: t })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A controller after `n` steps of 1 ms with changing measurements.
    fn running(n: usize) -> ControllerModel {
        let mut m = ControllerModel::new();
        m.exit_initialization().unwrap();
        for k in 0..n {
            let t = k as f64 * 1e-3;
            let y = [0.004 * (7.0 * t).sin(), 0.6 * (3.0 * t).cos() - 0.2];
            m.set_measurements(y);
            m.do_step(t, 1e-3).unwrap();
        }
        m
    }

    fn refused(s: ControllerSaved) -> String {
        s.into_model().expect_err("refused").to_string()
    }

    /// A real state is accepted and re-saves identically; the run goes on bit for bit.
    #[test]
    fn a_saved_run_round_trips() {
        let m = running(300);
        let s = ControllerSaved::of(&m, 2);
        let back = s.clone().into_model().expect("a real state is accepted");
        assert_eq!(ControllerSaved::of(&back, 2), s);
        let (mut a, mut b) = (m, back);
        a.do_step(0.3, 1e-3).unwrap();
        b.do_step(0.3, 1e-3).unwrap();
        assert_eq!(ControllerSaved::of(&a, 2), ControllerSaved::of(&b, 2));
        // Before initialization too.
        let fresh = ControllerSaved::of(&ControllerModel::new(), 0);
        assert!(fresh.run.is_none() && fresh.dirty);
        assert_eq!(
            ControllerSaved::of(&fresh.clone().into_model().unwrap(), 0),
            fresh
        );
    }

    /// Every state of a run with step sizes off the controller's grid (ticks inside steps,
    /// steps inside a period, summed communication points) is accepted and re-saves to itself.
    #[test]
    fn states_between_ticks_are_accepted() {
        let mut m = ControllerModel::new();
        m.exit_initialization().unwrap();
        let mut t: f64 = 0.0;
        for (k, h) in [0.7e-3, 1e-3, 2.5e-3, 0.3e-3, 1e-3, 1e-4]
            .iter()
            .cycle()
            .take(240)
            .enumerate()
        {
            let y = [0.004 * (5.0 * t).sin(), 2.0 * (2.0 * t).cos()];
            m.set_measurements(y);
            m.do_step(t, *h).unwrap();
            t += h;
            let s = ControllerSaved::of(&m, 2);
            let back = s
                .clone()
                .into_model()
                .unwrap_or_else(|e| panic!("step {k}, t = {t}: {e}"));
            assert_eq!(ControllerSaved::of(&back, 2), s);
        }
    }

    /// A saved run's time may pass the stop time by the step tolerance (STOP_TIME_EPS, 1e-9 s
    /// here), as a step ends there, and no further.
    #[test]
    fn a_run_reaches_the_stop_time_within_its_tolerance() {
        let good = ControllerSaved::of(&running(50), 2);
        let t = good.run.as_ref().unwrap().time;
        assert!((t - 0.05).abs() < 1e-12, "{t}");
        for (stop, accepted) in [(t, true), (t - 0.5e-9, true), (t - 2e-9, false)] {
            let mut s = good.clone();
            s.stop_time = Some(stop);
            match s.into_model() {
                Ok(_) => assert!(accepted, "stop {stop} s, time {t} s: accepted"),
                // Refused by the run-time rule, not by another one.
                Err(e) => assert!(
                    !accepted && matches!(e, ContentError::Time { .. }),
                    "stop {stop} s, time {t} s: {e}"
                ),
            }
        }
    }

    /// Each rule refuses a state that breaks it, and names the field and the rule.
    #[test]
    fn each_rule_names_the_field() {
        let good = ControllerSaved::of(&running(50), 2);
        let run = |f: &dyn Fn(&mut ControlState)| {
            let mut s = good.clone();
            f(&mut s.run.as_mut().unwrap().control);
            refused(s)
        };
        let idx = |name: &str| VARIABLES.iter().position(|v| v.name == name).unwrap();
        let cases: Vec<(String, &str)> = vec![
            (
                {
                    let mut s = good.clone();
                    s.values.pop();
                    refused(s)
                },
                "values where DEController's variable table has",
            ),
            (
                {
                    let mut s = good.clone();
                    s.values[idx("controller.G")] = SavedValue::Bool(true);
                    refused(s)
                },
                "controller.G is saved as a Boolean value",
            ),
            (
                {
                    let mut s = good.clone();
                    s.values[idx("controller.G")] = SavedValue::Real(f64::NAN);
                    refused(s)
                },
                "controller.G = NaN is not a finite number",
            ),
            (
                {
                    let mut s = good.clone();
                    s.values[idx("V1_cmd")] = SavedValue::Real(f64::INFINITY);
                    refused(s)
                },
                "V1_cmd = inf is not a finite number",
            ),
            (
                {
                    let mut s = good.clone();
                    s.values[idx("label")] = SavedValue::Str(b"a\0b".to_vec());
                    refused(s)
                },
                "string label holds a NUL byte",
            ),
            (
                {
                    let mut s = good.clone();
                    s.values[idx("controller.Ts")] = SavedValue::Real(1e-9);
                    refused(s)
                },
                "controller.Ts",
            ),
            (
                {
                    let mut s = good.clone();
                    s.stop_time = Some(0.01);
                    refused(s)
                },
                "violates start time 0 s <= time <= stop time 0.01 s",
            ),
            (
                {
                    let mut s = good.clone();
                    s.dirty = true;
                    refused(s)
                },
                "a run saved with unsettled initialization values",
            ),
            (
                {
                    let mut s = ControllerSaved::of(&ControllerModel::new(), 0);
                    s.dirty = false;
                    refused(s)
                },
                "settled initialization values saved without a run",
            ),
            (run(&|c| c.next_sample += 1), "next_sample = 51"),
            (
                run(&|c| {
                    c.next_sample += 1;
                    c.next_tick += 1
                }),
                "the last tick taken (next_tick - 1 = 50) at 0.05",
            ),
            (
                run(&|c| {
                    c.next_sample -= 1;
                    c.next_tick -= 1
                }),
                "the next controller sample (next_sample) at 0.049",
            ),
            (
                run(&|c| c.xhat[2] = f64::NAN),
                "xhat[2] = NaN is not finite",
            ),
            (
                run(&|c| c.held_f_em = f64::INFINITY),
                "held_f_em = inf is not finite",
            ),
            (
                run(&|c| c.v_cmd[1] = 7000.0),
                "are outside [0, V_max = 6700] V",
            ),
            (
                run(&|c| {
                    c.saturated = [false, true];
                    c.v_cmd = [0.0, 10.0];
                }),
                "saturated[1] = true with v_cmd[1] = 10 V",
            ),
            (
                run(&|c| c.held_f_em += 1e-3),
                "is not the electric force of eq 13",
            ),
            (run(&|c| c.held_y[0] += 1e-6), "the held measurement held_y"),
            (
                run(&|c| c.rng = crate::control::sensors::Rng::new(2)),
                "(rng) is not the seed's",
            ),
        ];
        for (msg, want) in cases {
            assert!(msg.contains(want), "{want}: {msg}");
        }
        // Before the first tick, the state is the initial one.
        let mut m = ControllerModel::new();
        m.exit_initialization().unwrap();
        let mut s = ControllerSaved::of(&m, 2);
        assert!(s.clone().into_model().is_ok());
        s.run.as_mut().unwrap().control.xhat[0] = 1.0;
        assert!(refused(s).contains("before the first tick"));
    }
}
