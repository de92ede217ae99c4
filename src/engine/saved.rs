//! The content of an FMU state, free of any envelope: what is saved of a [`Model`], and the
//! checks that make a decoded state one the FMU could have produced. A face adds its call
//! state (an opaque code here) and wraps the whole in its envelope.

use super::config::{validate, MAX_START_TIME};
use super::error::{ConfigError, CoreError, ValueProblem};
use super::model::{Interface, Model, INTERPOLATED_INPUTS};
use super::values::{value_problem, write_calculated, Value, Values};
use crate::sim::{RestoreError, RunKind, SimState, Simulation};
use crate::variables::{self as vars, vr, Causality, Kind, N_VARS, VARIABLES};
use serde::{Deserialize, Serialize};
use std::ffi::CString;

/// The saved content. Arrays are vectors (serde has no arrays this long); their lengths are
/// checked against the variable table on decoding.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct Saved {
    /// The face's call state, as the face encodes it.
    pub call_state: u8,
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    strings: Vec<Vec<u8>>,
    derivs: Vec<[f64; 2]>,
    start_time: f64,
    /// The stop time of the experiment, if defined.
    stop_time: Option<f64>,
    /// The run, absent before initialization and while initialization values are unsettled.
    sim: Option<SimState>,
    dirty: bool,
    /// 0 (the last step completed) or 2 (it was discarded at the stroke).
    last_step_status: u8,
    terminated: bool,
}

/// Why decoded content is not a state this FMU could have produced.
#[derive(Clone, Debug, PartialEq)]
pub enum ContentError {
    /// A saved array does not have one entry per variable of the table.
    Length { what: &'static str, found: usize },
    /// A saved string variable holds a NUL byte (it could not reach C).
    Nul { name: &'static str },
    /// A saved parameter, input or output violates its variable's declared domain (an
    /// output: it is not finite).
    Value {
        name: &'static str,
        problem: ValueProblem,
    },
    /// A saved input derivative is NaN or infinite.
    DerivativeNotFinite,
    /// A saved input derivative is not zero on a variable that takes none (`name`): only
    /// delta_in, delta_dot_in and F_ext_in of a Co-Simulation instance keep derivatives.
    Derivative { name: &'static str },
    /// A saved output of the controller's sampled part (`name`) is not what the saved run's
    /// controller holds: every step and event update writes them from it.
    Sampled {
        name: &'static str,
        saved: f64,
        run: f64,
    },
    /// A saved output that a Co-Simulation run copies from its plant state (`name`: delta,
    /// delta_dot, V1, V2) is not the saved plant state's (found by fuzzing).
    Copied {
        name: &'static str,
        saved: f64,
        run: f64,
    },
    /// The last step status and the terminated flag are not a pair the FMU produces.
    StepStatus {
        last_step_status: u8,
        terminated: bool,
    },
    /// The experiment, or the run's presence, breaks a rule of every model's state.
    Experiment(ExperimentError),
    /// The saved parameters do not make a valid configuration.
    Config(ConfigError),
    /// The saved run cannot be rebuilt.
    Run(RestoreError),
}

impl From<ExperimentError> for ContentError {
    fn from(e: ExperimentError) -> Self {
        ContentError::Experiment(e)
    }
}

impl std::fmt::Display for ContentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ContentError::Length { what, found } => {
                write!(f, "{found} {what} where the variable table has {N_VARS}")
            }
            ContentError::Nul { name } => write!(f, "string {name} holds a NUL byte"),
            ContentError::Value { name, problem } => write!(f, "{name} = {problem}"),
            ContentError::DerivativeNotFinite => f.write_str("an input derivative is not finite"),
            ContentError::Derivative { name } => write!(
                f,
                "{name} has an input derivative, which this instance keeps only for delta_in, \
                 delta_dot_in and F_ext_in (Co-Simulation)"
            ),
            ContentError::Sampled { name, saved, run } => write!(
                f,
                "{name} = {saved} where the saved run's controller holds {run}: the sampled \
                 outputs are written from the controller's state"
            ),
            ContentError::Copied { name, saved, run } => write!(
                f,
                "{name} = {saved} where the saved run's plant state holds {run}: a \
                 Co-Simulation run writes delta, delta_dot, V1 and V2 from its state"
            ),
            ContentError::StepStatus {
                last_step_status,
                terminated,
            } => write!(
                f,
                "last step status {last_step_status}, terminated = {terminated} do not go together"
            ),
            ContentError::Experiment(e) => e.fmt(f),
            ContentError::Config(e) => e.fmt(f),
            ContentError::Run(e) => e.fmt(f),
        }
    }
}

/// Why the saved experiment, or the presence of a saved run, is not what a model saves: the
/// rules that every model's state keeps (the plant's and DEController's alike).
#[derive(Clone, Debug, PartialEq)]
pub enum ExperimentError {
    /// The saved start time violates |startTime| <= MAX_START_TIME.
    StartTime(f64),
    /// The saved stop time is not finite or lies before the start time.
    StopTime { stop: f64, start: f64 },
    /// A run is saved while the initialization values are unsettled.
    UnsettledRun,
    /// Settled initialization values are saved without a run (a model saves a state without
    /// a run as unsettled: the run is rebuilt from the values).
    SettledWithoutRun,
}

impl std::fmt::Display for ExperimentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExperimentError::StartTime(t) => write!(
                f,
                "start time {t} s violates |startTime| <= {MAX_START_TIME} s"
            ),
            ExperimentError::StopTime { stop, start } => write!(
                f,
                "stop time {stop} s violates start time {start} s <= stop time < inf"
            ),
            ExperimentError::UnsettledRun => {
                f.write_str("a run saved with unsettled initialization values")
            }
            ExperimentError::SettledWithoutRun => {
                f.write_str("settled initialization values saved without a run")
            }
        }
    }
}

/// The rules of a saved experiment and run, the same for every model: the start time and
/// stop time as setting up the experiment accepts them (the same check,
/// [`super::table::check_experiment`]), and the initialization values unsettled (`dirty`)
/// exactly when no run is saved (`has_run`).
pub fn check_saved_experiment(
    start: f64,
    stop: Option<f64>,
    dirty: bool,
    has_run: bool,
) -> Result<(), ExperimentError> {
    match super::table::check_experiment(start, stop) {
        Err(CoreError::StartTime { value, .. }) => return Err(ExperimentError::StartTime(value)),
        Err(CoreError::StopTime { start, stop }) => {
            return Err(ExperimentError::StopTime { stop, start })
        }
        _ => {}
    }
    match (dirty, has_run) {
        (true, true) => Err(ExperimentError::UnsettledRun),
        (false, false) => Err(ExperimentError::SettledWithoutRun),
        _ => Ok(()),
    }
}

impl Saved {
    /// The content of `m` in call state `call_state`.
    pub fn of(m: &Model, call_state: u8) -> Saved {
        let v = &m.values;
        Saved {
            call_state,
            reals: v.reals.to_vec(),
            ints: v.ints.to_vec(),
            bools: v.bools.to_vec(),
            strings: v.strings.iter().map(|c| c.as_bytes().to_vec()).collect(),
            derivs: m.derivs.to_vec(),
            start_time: m.start_time,
            stop_time: m.stop_time,
            // An unsettled simulation is rebuilt from the values anyway (initialization mode).
            sim: m
                .sim
                .as_ref()
                .filter(|_| !m.dirty)
                .map(|sim| sim.saved_state()),
            dirty: m.dirty || m.sim.is_none(),
            last_step_status: if m.failed { 2 } else { 0 },
            terminated: m.failed,
        }
    }

    /// Checks every field and rebuilds the model for `interface`; nothing outside is
    /// touched. The rules, field by field (docs/fmi.md, "What a restored state must satisfy"):
    /// - `call_state`: checked against the face's table by [`crate::fmu_state::restore_check`];
    /// - `reals`, `ints`, `bools`, `strings`, `derivs`: one entry per variable; parameters and
    ///   inputs in their declared domain; Co-Simulation outputs finite; strings without NUL.
    ///   Booleans need no rule of their own (both values are valid for every Boolean
    ///   parameter and input; the Boolean outputs, the saturation flags, must be the
    ///   controller's), nor do the bytes of a string beyond NUL (the label is escaped when
    ///   logged);
    /// - `derivs`: finite, and non-zero only where the FMU keeps them;
    /// - `start_time`, `stop_time`: as setting up the experiment accepts them. A run time past the
    ///   stop time needs no rule: the FMU reaches the stop time (to its grid tolerance), and
    ///   the next step is refused there as documented (`StepError::PastStop`);
    /// - `sim`: the configuration valid, the run's time, plant and controller as
    ///   [`Simulation::from_state`] checks them, the sampled outputs the controller's;
    /// - `dirty`: a run only with settled values, settled values only with a run;
    /// - `last_step_status`, `terminated`: the pairs the FMU produces.
    pub fn into_model(self, interface: Interface) -> Result<Model, ContentError> {
        let lens = [
            ("reals", self.reals.len()),
            ("integers", self.ints.len()),
            ("booleans", self.bools.len()),
            ("strings", self.strings.len()),
            ("input derivatives", self.derivs.len()),
        ];
        for (what, n) in lens {
            if n != N_VARS {
                return Err(ContentError::Length { what, found: n });
            }
        }
        let mut values = Values::start();
        values.reals.copy_from_slice(&self.reals);
        values.ints.copy_from_slice(&self.ints);
        values.bools.copy_from_slice(&self.bools);
        for (i, bytes) in self.strings.into_iter().enumerate() {
            match CString::new(bytes) {
                Ok(s) => values.strings[i] = s,
                Err(_) => {
                    return Err(ContentError::Nul {
                        name: VARIABLES[i].name,
                    })
                }
            }
        }
        for (i, var) in VARIABLES.iter().enumerate() {
            let v = match var.kind {
                Kind::Real { .. } => Value::Real(values.reals[i]),
                Kind::Integer { .. } | Kind::Enumeration { .. } => Value::Int(values.ints[i]),
                Kind::Boolean { .. } | Kind::String { .. } => continue,
            };
            // Parameters and inputs as if set through the API; Co-Simulation outputs finite
            // (and in their declared range), as every output of a run is: a run starts with
            // finite outputs (`Model::build_simulation`), a step ends at a finite plant state
            // (a non-finite one is a Discard at the last finite state, with the outputs valid
            // there), and before a run the outputs hold their start values. Calculated
            // parameters are recomputed below; the locals (the Model Exchange states and
            // derivatives) are written from the run before every read, so what the bytes
            // hold of them is never seen.
            let problem = match var.causality {
                Causality::Parameter | Causality::Input => value_problem(var, v),
                Causality::Output if interface == Interface::CoSimulation => value_problem(var, v),
                // Model Exchange outputs are recomputed from the run before every read
                // (`Model::refresh`): what the bytes hold of them is never seen.
                Causality::Output
                | Causality::CalculatedParameter
                | Causality::Local
                | Causality::Independent => None,
            };
            if let Some(problem) = problem {
                return Err(ContentError::Value {
                    name: var.name,
                    problem,
                });
            }
        }
        let mut derivs = [[0.0; 2]; N_VARS];
        derivs.copy_from_slice(&self.derivs);
        if derivs.iter().flatten().any(|x| !x.is_finite()) {
            return Err(ContentError::DerivativeNotFinite);
        }
        // Setting input derivatives (Co-Simulation only) keeps the derivatives of the
        // interpolated inputs and ignores the others.
        for (i, d) in derivs.iter().enumerate() {
            let kept = interface == Interface::CoSimulation
                && INTERPOLATED_INPUTS.contains(&VARIABLES[i].vr);
            if !kept && d.iter().any(|&x| x != 0.0) {
                return Err(ContentError::Derivative {
                    name: VARIABLES[i].name,
                });
            }
        }
        // The combinations the FMU produces: a Discard ends the run (terminated).
        let failed = self.last_step_status == 2;
        if !matches!(self.last_step_status, 0 | 2) || self.terminated != failed {
            return Err(ContentError::StepStatus {
                last_step_status: self.last_step_status,
                terminated: self.terminated,
            });
        }
        check_saved_experiment(
            self.start_time,
            self.stop_time,
            self.dirty,
            self.sim.is_some(),
        )?;
        let kind = match interface {
            Interface::CoSimulation => RunKind::Stepped { ended: failed },
            Interface::ModelExchange => RunKind::TimeSet,
        };
        let sim = match self.sim {
            Some(st) => {
                let cfg = values.config();
                validate(&cfg).map_err(ContentError::Config)?;
                let sim = Simulation::from_state(cfg, self.start_time, st, kind)
                    .map_err(ContentError::Run)?;
                check_sampled(&values, &sim)?;
                if interface == Interface::CoSimulation {
                    check_copied(&values, &sim)?;
                }
                Some(sim)
            }
            None => None,
        };
        write_calculated(&mut values, sim.as_ref());
        let mut m = Model::new(interface);
        m.values = values;
        m.derivs = derivs;
        m.start_time = self.start_time;
        m.stop_time = self.stop_time;
        // Checked above: unsettled exactly when there is no run.
        m.dirty = self.dirty;
        m.sim = sim;
        m.failed = failed;
        Ok(m)
    }
}

/// The sampled outputs of a run are copies of its controller's state (written by every step
/// and event update, and by nothing else): they must be the saved controller's.
fn check_sampled(values: &Values, sim: &Simulation) -> Result<(), ContentError> {
    let c = &sim.control().state;
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    let sampled = [
        (vr::DELTA_MEAS, c.meas[0]),
        (vr::F_INT_MEAS, c.meas[1]),
        (vr::V1_CMD, c.v_cmd[0]),
        (vr::V2_CMD, c.v_cmd[1]),
        (vr::EST_DELTA_DOT, c.xhat[0]),
        (vr::EST_DELTA, c.xhat[1]),
        (vr::EST_F_DIST, c.xhat[2]),
        (vr::EST_F_INT, c.xhat[3]),
    ];
    let flags = [
        (vr::V1_SATURATED, c.saturated[0]),
        (vr::V2_SATURATED, c.saturated[1]),
    ];
    let reals = sampled.iter().map(|&(v, run)| (v, values.real(v), run));
    let bools = flags.iter().map(|&(v, run)| (v, b(values.bool(v)), b(run)));
    for (v, saved, run) in reals.chain(bools) {
        if saved != run {
            return Err(ContentError::Sampled {
                name: vars::by_vr(v).map_or("?", |x| x.name),
                saved,
                run,
            });
        }
    }
    Ok(())
}

/// The outputs a Co-Simulation run copies from its plant state (every step, event update and
/// run build writes them from it; Model Exchange outputs follow the states the importer sets
/// and are computed again before every read): they must be the saved state's, bit for bit.
fn check_copied(values: &Values, sim: &Simulation) -> Result<(), ContentError> {
    let s = &sim.state.plant;
    let copied = [
        (vr::DELTA, s.delta),
        (vr::DELTA_DOT, s.delta_dot),
        (vr::V1, s.v[0]),
        (vr::V2, s.v[1]),
    ];
    for (v, run) in copied {
        let saved = values.real(v);
        if saved.to_bits() != run.to_bits() {
            return Err(ContentError::Copied {
                name: vars::by_vr(v).map_or("?", |x| x.name),
                saved,
                run,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn saved() -> Saved {
        Saved::of(&Model::new(Interface::CoSimulation), 0)
    }

    fn refused(s: Saved) -> (ContentError, String) {
        let e = s.into_model(Interface::CoSimulation).expect_err("refused");
        let text = e.to_string();
        (e, text)
    }

    /// Each check yields its own variant, and the variant words the text the user has
    /// always read (written out here, not rebuilt from the Display).
    #[test]
    fn each_check_has_its_variant_and_its_text() {
        let mut s = saved();
        s.ints.pop();
        let (e, text) = refused(s);
        let found = N_VARS - 1;
        assert_eq!(
            e,
            ContentError::Length {
                what: "integers",
                found
            }
        );
        assert_eq!(
            text,
            format!("{found} integers where the variable table has {N_VARS}")
        );

        let i = VARIABLES
            .iter()
            .position(|v| matches!(v.kind, Kind::String { .. }))
            .unwrap();
        let mut s = saved();
        s.strings[i] = b"a\0b".to_vec();
        let (e, text) = refused(s);
        let name = VARIABLES[i].name;
        assert_eq!(e, ContentError::Nul { name });
        assert_eq!(text, format!("string {name} holds a NUL byte"));

        let i = VARIABLES
            .iter()
            .position(|v| {
                v.causality == Causality::Parameter && matches!(v.kind, Kind::Real { .. })
            })
            .unwrap();
        let mut s = saved();
        s.reals[i] = f64::INFINITY;
        let (e, text) = refused(s);
        let name = VARIABLES[i].name;
        let problem = ValueProblem::NotFinite(f64::INFINITY);
        assert_eq!(e, ContentError::Value { name, problem });
        assert_eq!(text, format!("{name} = inf is not a finite number"));

        let mut s = saved();
        s.derivs[0][1] = f64::NEG_INFINITY;
        let (e, text) = refused(s);
        assert_eq!(e, ContentError::DerivativeNotFinite);
        assert_eq!(text, "an input derivative is not finite");

        let mut s = saved();
        s.last_step_status = 2;
        let (e, text) = refused(s);
        let want = ContentError::StepStatus {
            last_step_status: 2,
            terminated: false,
        };
        assert_eq!(e, want);
        assert_eq!(
            text,
            "last step status 2, terminated = false do not go together"
        );

        let mut s = saved();
        s.start_time = 2.0 * MAX_START_TIME;
        let (e, text) = refused(s);
        assert_eq!(
            e,
            ContentError::Experiment(ExperimentError::StartTime(2.0 * MAX_START_TIME))
        );
        let (t, max) = (2.0 * MAX_START_TIME, MAX_START_TIME);
        assert_eq!(
            text,
            format!("start time {t} s violates |startTime| <= {max} s")
        );

        let mut s = saved();
        s.start_time = 1.0;
        s.stop_time = Some(0.5);
        let (e, text) = refused(s);
        assert_eq!(
            e,
            ContentError::Experiment(ExperimentError::StopTime {
                stop: 0.5,
                start: 1.0
            })
        );
        assert_eq!(
            text,
            "stop time 0.5 s violates start time 1 s <= stop time < inf"
        );

        assert_eq!(
            ContentError::Experiment(ExperimentError::UnsettledRun).to_string(),
            "a run saved with unsettled initialization values"
        );
        // The unchanged content is accepted.
        assert!(saved().into_model(Interface::CoSimulation).is_ok());
    }

    /// The content of a run of `interface` after initialization and, in Co-Simulation, a
    /// step of `h`.
    fn running(interface: Interface, h: f64) -> Saved {
        let mut m = Model::new(interface);
        m.enter_initialization();
        m.exit_initialization().unwrap();
        if interface == Interface::CoSimulation && h > 0.0 {
            m.do_step(0.0, h).unwrap();
        }
        Saved::of(&m, 2)
    }

    fn at(v: u32) -> usize {
        vars::index_of(v).unwrap()
    }

    fn refused_as(s: Saved, interface: Interface) -> (ContentError, String) {
        let e = s.into_model(interface).expect_err("refused");
        let text = e.to_string();
        (e, text)
    }

    /// States of real runs pass every rule, in both interfaces, at and after the start.
    #[test]
    fn states_of_runs_pass() {
        for (i, h) in [
            (Interface::CoSimulation, 0.0),
            (Interface::CoSimulation, 1e-3),
            (Interface::CoSimulation, 3.7e-4),
            (Interface::ModelExchange, 0.0),
        ] {
            assert!(running(i, h).into_model(i).is_ok(), "{i:?} {h}");
        }
    }

    /// Co-Simulation outputs (here delta_ddot): finite, named. Model Exchange outputs are
    /// recomputed before every read, so the same bytes there are no danger.
    #[test]
    fn rule_outputs_finite() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.reals[at(vr::DELTA_DDOT)] = f64::NAN;
        let (e, text) = refused(s);
        let problem = ValueProblem::NotFinite(f64::NAN);
        assert!(
            matches!(&e, ContentError::Value { name: "delta_ddot", problem: p } if p.to_string() == problem.to_string()),
            "{e:?}"
        );
        assert_eq!(text, "delta_ddot = NaN is not a finite number");
        let mut s = running(Interface::ModelExchange, 0.0);
        s.reals[at(vr::DELTA_DDOT)] = f64::NAN;
        assert!(s.into_model(Interface::ModelExchange).is_ok());
    }

    /// derivs: non-zero only on delta_in, delta_dot_in, F_ext_in, and only in Co-Simulation.
    #[test]
    fn rule_derivatives_only_where_kept() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.derivs[at(vr::F_EXT_IN)] = [0.5, -2.0];
        assert!(s.into_model(Interface::CoSimulation).is_ok());
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.derivs[at(vr::V1_IN)][0] = 1.0;
        let (e, text) = refused(s);
        assert_eq!(e, ContentError::Derivative { name: "V1_in" });
        assert!(text.starts_with("V1_in has an input derivative"), "{text}");
        let mut s = running(Interface::ModelExchange, 0.0);
        s.derivs[at(vr::DELTA_IN)][1] = 1.0;
        let (e, _) = refused_as(s, Interface::ModelExchange);
        assert_eq!(e, ContentError::Derivative { name: "delta_in" });
    }

    /// The sampled outputs (V1_cmd ... est.*, the saturation flags) are the saved controller's.
    #[test]
    fn rule_sampled_outputs_are_the_controllers() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.reals[at(vr::EST_F_INT)] += 1e-9;
        let (e, text) = refused(s);
        assert!(
            matches!(
                e,
                ContentError::Sampled {
                    name: "est.F_int",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(
            text.contains("est.F_int = ") && text.contains("controller holds"),
            "{text}"
        );
        let mut s = running(Interface::CoSimulation, 1e-3);
        let i = at(vr::V1_SATURATED);
        s.bools[i] = !s.bools[i];
        let (e, _) = refused(s);
        assert!(
            matches!(
                e,
                ContentError::Sampled {
                    name: "V1_saturated",
                    ..
                }
            ),
            "{e:?}"
        );
    }

    /// dirty: settled initialization values come with a run.
    #[test]
    fn rule_settled_values_need_a_run() {
        let mut s = saved();
        s.dirty = false;
        let (e, text) = refused(s);
        assert_eq!(
            e,
            ContentError::Experiment(ExperimentError::SettledWithoutRun)
        );
        assert_eq!(text, "settled initialization values saved without a run");
    }

    /// sim.control: the controller's rules (`ControlState::check`), here xhat, named.
    #[test]
    fn rule_controller_state() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().control.xhat[2] = f64::INFINITY;
        let (e, text) = refused(s);
        assert!(
            matches!(e, ContentError::Run(RestoreError::Control(_))),
            "{e:?}"
        );
        assert!(
            text.contains("the controller's xhat[2] = inf is not finite"),
            "{text}"
        );
    }

    /// sim.plant.h: the QLV states of a stepped run of imposed motion lie within the values eq 8
    /// reaches, named; Model Exchange holds any finite state.
    #[test]
    fn rule_qlv_states_within_eq_8() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().plant.h[1][0] = 9e252;
        let (e, text) = refused(s);
        assert!(
            matches!(
                e,
                ContentError::Run(RestoreError::Qlv {
                    film: 1,
                    state: 0,
                    h: 9e252,
                    ..
                })
            ),
            "{e:?}"
        );
        let want = "the QLV state h21 = 9e252 N of film 2 is outside [";
        assert!(text.starts_with(want), "{text}");
        assert!(
            text.ends_with(
                "] N, the values eq 8 reaches at this position from a relaxed start: h = c1 \
                 (F_e - Fbar), Fbar a weighted mean of the film's past elastic forces (with 0, \
                 widened by their span)"
            ),
            "{text}"
        );
        let mut s = running(Interface::ModelExchange, 0.0);
        s.sim.as_mut().unwrap().plant.h[1][0] = 9e252;
        assert!(s.into_model(Interface::ModelExchange).is_ok());
    }

    /// sim.time: a stepped run's time is on the grid or beyond its tolerance; the start time
    /// and Model Exchange times are free.
    #[test]
    fn rule_time_where_a_step_ends() {
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().time = 1e-3 + 3e-10;
        let (e, text) = refused(s);
        assert!(
            matches!(
                e,
                ContentError::Run(RestoreError::OffGrid {
                    what: "substep grid point",
                    ..
                })
            ),
            "{e:?}"
        );
        assert!(text.contains("substep grid point at 0.001 s"), "{text}");
        // 1 ms + 3e-9 s lies beyond the tolerance (1e-9 s): a step of that size ends there.
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().time = 1e-3 + 3e-9;
        assert!(s.into_model(Interface::CoSimulation).is_ok());
        // At the tolerance exactly, in the step's floating point (t - 1e-9 == 1 ms and
        // t + 1e-9 == 1 ms), a step would have ended on the point: refused.
        for (h, time) in [(1e-3, 0.001000001), (0.0, 0.000_999_999_000_000_000_1)] {
            let t: f64 = time;
            assert!(t - 1e-9 == 1e-3 || t + 1e-9 == 1e-3, "{t}");
            let mut s = running(Interface::CoSimulation, h);
            s.sim.as_mut().unwrap().time = t;
            let (e, _) = refused(s);
            assert!(
                matches!(e, ContentError::Run(RestoreError::OffGrid { .. })),
                "{t}: {e:?}"
            );
        }
        // 5e-10 s before the grid point and the next sample at 2 ms: refused.
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().time = 1.5e-3;
        assert!(s.into_model(Interface::CoSimulation).is_ok());
        let mut s = running(Interface::CoSimulation, 1e-3);
        s.sim.as_mut().unwrap().time = 2e-3 - 5e-10;
        let (e, _) = refused(s);
        assert!(
            matches!(e, ContentError::Run(RestoreError::OffGrid { .. })),
            "{e:?}"
        );
    }
}
