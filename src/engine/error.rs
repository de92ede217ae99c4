//! Typed errors of the core. Each names the variable or the constraint that failed; an FMI
//! face turns one into message text once (`Display`), prefixed with the function name.

use crate::control::observer::DesignError;
use crate::control::PassedOver;
use crate::model::params::FilmParams;
use crate::model::spring::AssemblyError;
use crate::model::StrokeError;
use crate::sim::{RestoreError, StartError};
use crate::variables::BaseType;
use std::fmt;

/// What is wrong with a value for its variable (checked before anything is written).
#[derive(Clone, Debug, PartialEq)]
pub enum ValueProblem {
    NotFinite(f64),
    BelowMin {
        value: f64,
        min: f64,
    },
    AboveMax {
        value: f64,
        max: f64,
    },
    IntOutside {
        value: i32,
        min: Option<i32>,
        max: Option<i32>,
    },
    /// Not an item of the enumeration type `ty`, whose items (name, value, description)
    /// are `items`.
    NotAnItem {
        value: i32,
        ty: &'static str,
        items: &'static [(&'static str, i32, &'static str)],
    },
}

impl fmt::Display for ValueProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueProblem::NotFinite(x) => write!(f, "{x} is not a finite number"),
            ValueProblem::BelowMin { value, min } => {
                write!(f, "{value} is below its minimum {min}")
            }
            ValueProblem::AboveMax { value, max } => {
                write!(f, "{value} is above its maximum {max}")
            }
            ValueProblem::IntOutside { value, min, max } => {
                write!(f, "{value} is outside [{min:?}, {max:?}]")
            }
            ValueProblem::NotAnItem { value, ty, items } => {
                write!(f, "{value} is not an item of {ty} (")?;
                for (i, (name, v, _)) in items.iter().enumerate() {
                    let sep = if i == 0 { "" } else { ", " };
                    write!(f, "{sep}{v} = {name}")?;
                }
                f.write_str(")")
            }
        }
    }
}

/// Why a variable may not be set now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NotSettable {
    Output,
    CalculatedParameter,
    /// A fixed parameter once the run is initialized.
    FixedAfterInitialization,
    /// Constant, local or independent.
    Other,
    /// A parameter or discrete input while the integrator runs (Model Exchange
    /// continuous-time mode takes only continuous inputs).
    NotInContinuousTime,
}

/// A value reference that cannot be read or written as asked.
#[derive(Clone, Debug, PartialEq)]
pub enum ValueError {
    UnknownVr(u32),
    WrongType {
        name: &'static str,
        vr: u32,
        is: BaseType,
        wanted: BaseType,
    },
    NotSettable {
        name: &'static str,
        why: NotSettable,
    },
    Invalid {
        name: &'static str,
        problem: ValueProblem,
    },
    NotAnInput(&'static str),
    NotAnOutput(&'static str),
    /// An input derivative that is not finite.
    DerivativeNotFinite {
        name: &'static str,
        value: f64,
    },
    /// A derivative order this FMU does not provide.
    Order {
        order: i32,
        supported: &'static str,
    },
    /// A string value with an interior NUL byte cannot be stored.
    NulInString(&'static str),
}

impl fmt::Display for ValueError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueError::UnknownVr(v) => write!(f, "unknown value reference {v}"),
            ValueError::WrongType {
                name,
                vr,
                is,
                wanted,
            } => write!(
                f,
                "variable {name} (value reference {vr}) is of type {is:?}, not {wanted:?}"
            ),
            ValueError::NotSettable { name, why } => {
                let why = match why {
                    NotSettable::Output => "it is an output",
                    NotSettable::CalculatedParameter => "it is a calculated parameter",
                    NotSettable::FixedAfterInitialization => {
                        "it is a fixed parameter and initialization has ended"
                    }
                    NotSettable::Other => "it may not be set",
                    NotSettable::NotInContinuousTime => {
                        "only continuous inputs may be set in continuous-time mode"
                    }
                };
                write!(f, "{name} cannot be set: {why}")
            }
            ValueError::Invalid { name, problem } => {
                write!(f, "{name} = {problem}; the value was not changed")
            }
            ValueError::NotAnInput(name) => write!(f, "{name} is not an input"),
            ValueError::NotAnOutput(name) => write!(f, "{name} is not an output"),
            ValueError::DerivativeNotFinite { name, value } => write!(
                f,
                "derivative of {name} = {value} is not finite; nothing was changed"
            ),
            ValueError::Order { order, supported } => {
                write!(f, "order {order} is not supported ({supported})")
            }
            ValueError::NulInString(name) => write!(f, "the value of {name} holds a NUL byte"),
        }
    }
}

/// A parameter value or combination that no run can have (checked at the end of
/// initialization). Each names the parameter, its value and the bound.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    /// `name > 0` is violated.
    NotPositive { name: &'static str, value: f64 },
    /// `name >= 0` is violated.
    Negative { name: &'static str, value: f64 },
    /// `name relation bound_name = bound` is violated (relation: "<", ">", "<=").
    Order {
        name: &'static str,
        value: f64,
        relation: &'static str,
        bound_name: &'static str,
        bound: f64,
    },
    /// `lo <= name <= hi` is violated (units in `unit`).
    Range {
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
        unit: &'static str,
    },
    /// The bias-spring mechanism does not assemble over the stroke 0 <= x <= 2 d.
    Assembly { cause: AssemblyError, stroke: f64 },
    /// The film's constants or its forces at rest (eqs 2 and 9) are not finite: the
    /// parameters they are made of (found by fuzzing), with the values.
    FilmForces(Box<FilmForces>),
    /// The largest Maxwell force, `k_em 2d V_max^2` at the far end of the stroke (eq 2), is
    /// not finite (found by fuzzing): `V_max`, with the coefficient and the stroke.
    MaxwellForce { v_max: f64, k_em: f64, x: f64 },
    /// The profile's largest inertial force, `m A (2 pi f)^2` with `A` at most d (a larger
    /// amplitude leaves the stroke first), is not finite (eq 14).
    InertialForce {
        m: f64,
        amplitude: f64,
        frequency: f64,
    },
}

/// The film's constants and forces at rest (eqs 2 and 9), and what they are made of.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmForces {
    pub r_major: f64,
    pub r_minor: f64,
    pub d: f64,
    pub film: FilmParams,
    /// The film's volume (m3).
    pub vol: f64,
    /// The Maxwell coefficient of eq 2.
    pub k_em: f64,
    /// F_e (N) and K_e (N/m) of eq 9 at x = d.
    pub f_e: f64,
    pub k_e: f64,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::NotPositive { name, value } => {
                write!(f, "{name} = {value} violates {name} > 0")
            }
            ConfigError::Negative { name, value } => {
                write!(f, "{name} = {value} violates {name} >= 0")
            }
            ConfigError::Order {
                name,
                value,
                relation,
                bound_name,
                bound,
            } => write!(
                f,
                "{name} = {value} violates {name} {relation} {bound_name} = {bound}"
            ),
            ConfigError::Range {
                name,
                value,
                lo,
                hi,
                unit,
            } => write!(f, "{name} = {value} violates {lo}{unit} <= {name} <= {hi}{unit}"),
            ConfigError::Assembly { cause, stroke } => write!(
                f,
                "spring.e, spring.r_c, spring.r_r: {cause}; the mechanism must assemble over the whole stroke 0 <= x <= 2 d = {stroke} m"
            ),
            ConfigError::FilmForces(e) => {
                let FilmForces { film: p, .. } = &**e;
                write!(
                    f,
                    "r_M = {}, r_m = {}, d = {}, film.t0 = {}, film.lambda_p = {}, film.lambda_r = {}, film.eps_r = {}, film.chi = {}, film.xi = {}, film.C1..C3 = {:?}: the film's forces at rest are not finite (volume {} m3, Maxwell coefficient {} of eq 2, F_e = {} N and K_e = {} N/m of eq 9)",
                    e.r_major, e.r_minor, e.d, p.t0, p.lambda_p, p.lambda_r, p.eps_r, p.chi, p.xi, p.yeoh, e.vol, e.k_em, e.f_e, e.k_e
                )
            }
            ConfigError::InertialForce { m, amplitude, frequency } => write!(
                f,
                "m = {m} kg, motion.amplitude = {amplitude} m, motion.frequency = {frequency} Hz: the profile's largest inertial force m A (2 pi f)^2 (eq 14, A at most d) is not finite"
            ),
            ConfigError::MaxwellForce { v_max, k_em, x } => write!(
                f,
                "V_max = {v_max} V: the largest Maxwell force k_em x V_max^2 (eq 2, at x = 2 d = {x} m, with the film's Maxwell coefficient k_em = {k_em} N/(m V^2) of r_M, r_m, film.t0, film.lambda_p, film.eps_r and film.chi) is not finite"
            ),
        }
    }
}

/// The arguments of a step that cannot be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    NotFinite {
        t: f64,
        h: f64,
    },
    NotPositive(f64),
    /// The communication point is not the FMU's time.
    Time {
        t: f64,
        now: f64,
    },
    /// The step ends after the stop time of the experiment.
    PastStop {
        t: f64,
        end: f64,
        stop: f64,
    },
    TooLong {
        h: f64,
        max_substeps: f64,
    },
    /// The step [t, end] took more substeps than its bound `max` (an internal invariant of
    /// the FMU, unreachable by the argument of `Simulation::max_substeps`): the run stopped
    /// at `time`, where its results are valid.
    SubstepBound {
        t: f64,
        end: f64,
        time: f64,
        max: f64,
    },
    /// DEController: the controller would take a value that is not finite at `t` (`cause`),
    /// so the step is refused and nothing changes.
    ControllerNotFinite {
        t: f64,
        cause: PassedOver,
    },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::NotFinite { t, h } => write!(
                f,
                "currentCommunicationPoint = {t} and communicationStepSize = {h} must be finite"
            ),
            StepError::NotPositive(h) => write!(f, "communicationStepSize = {h} must be > 0"),
            StepError::Time { t, now } => write!(
                f,
                "currentCommunicationPoint = {t} does not match the FMU's time {now} (restore a state to step from elsewhere)"
            ),
            StepError::PastStop { t, end, stop } => write!(
                f,
                "the step [{t}, {end}] s ends after stopTime = {stop} s set in the experiment setup"
            ),
            StepError::ControllerNotFinite { t, cause } => write!(
                f,
                "at t = {t} s {cause}; nothing was changed (the values the controller holds \
                 cannot be propagated: Reset, or restore an earlier FMU state)"
            ),
            StepError::TooLong { h, max_substeps } => write!(
                f,
                "communicationStepSize = {h} s would take more than {max_substeps} substeps of solver.max_step"
            ),
            StepError::SubstepBound { t, end, time, max } => write!(
                f,
                "the step [{t}, {end}] s took more than its bound of {max} substeps: an internal \
                 invariant of the FMU failed (please report it); the run stopped at t = {time} s, \
                 where its results are valid"
            ),
        }
    }
}

/// Any error of the core.
#[derive(Clone, Debug, PartialEq)]
pub enum CoreError {
    Value(ValueError),
    Config(ConfigError),
    Start(StartError),
    Restore(RestoreError),
    Step(StepError),
    /// startTime not finite or too large.
    StartTime {
        value: f64,
        max: f64,
    },
    /// stopTime not finite or before startTime.
    StopTime {
        start: f64,
        stop: f64,
    },
    /// The run has not been initialized.
    NoRun,
    /// Model Exchange: a state vector or array of the wrong length.
    Length {
        what: &'static str,
        given: usize,
        expected: usize,
    },
    /// Model Exchange: a state or time that is not a finite number.
    NotFiniteState {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// Model Exchange: the right-hand side cannot be evaluated at these states (Discard).
    Evaluation(StrokeError),
    /// Model Exchange: a value computed at these states (`name`, an output or a state
    /// derivative) is not finite: the states the importer set are beyond what the model can
    /// evaluate (Discard; found by fuzzing).
    NotFiniteAt {
        name: &'static str,
        value: f64,
    },
    /// Co-Simulation: the first derivative of an output (`name`) at the current time is not
    /// finite: the parameters or input derivatives make it overflow, such as the triangle's
    /// 4 A / P (eq 17's reference) or the profile's m A (2 pi f)^3 in dF_int/dt (eq 14).
    /// Discard: nothing is written, the instance is as before and the run may go on.
    RateNotFinite {
        name: &'static str,
        value: f64,
        t: f64,
    },
    /// Model Exchange: the integrator passed a time event without stopping at it.
    MissedEvent {
        event: f64,
        t: f64,
    },
    /// A time that is not a finite number, or lies before the start time.
    TimeValue {
        t: f64,
        start: f64,
    },
    /// A function this model does not provide (DEController is Co-Simulation only).
    NotProvided {
        what: &'static str,
        model: &'static str,
    },
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::Value(e) => e.fmt(f),
            CoreError::Config(e) => e.fmt(f),
            CoreError::Start(e) => e.fmt(f),
            CoreError::Restore(e) => e.fmt(f),
            CoreError::Step(e) => e.fmt(f),
            CoreError::StartTime { value, max } => write!(
                f,
                "startTime = {value} s violates |startTime| <= {max} s (beyond it, time cannot resolve a substep)"
            ),
            CoreError::StopTime { start, stop } => write!(
                f,
                "stopTime = {stop} s violates startTime = {start} s <= stopTime < inf"
            ),
            CoreError::NoRun => write!(f, "the run is not initialized"),
            CoreError::Length {
                what,
                given,
                expected,
            } => write!(f, "{what} has {given} elements; this FMU has {expected}"),
            CoreError::NotFiniteState { what, index, value } => {
                write!(f, "{what}[{index}] = {value} is not finite; nothing was changed")
            }
            CoreError::Evaluation(e) => write!(
                f,
                "the model cannot be evaluated at these states: {e}; reduce the step"
            ),
            CoreError::NotFiniteAt { name, value } => write!(
                f,
                "the model cannot be evaluated at these states: {name} = {value} is not \
                 finite there; reduce the step"
            ),
            CoreError::RateNotFinite { name, value, t } => write!(
                f,
                "the derivative of {name} at t = {t} s is {value}, not finite: the parameters \
                 or input derivatives make it overflow; nothing was written"
            ),
            CoreError::MissedEvent { event, t } => write!(
                f,
                "the time event at {event} s (the next event time) was skipped: the time is already {t} s; integrate to each next event time and update the discrete states there. Nothing was changed"
            ),
            CoreError::TimeValue { t, start } => write!(
                f,
                "time = {t} s is not finite or lies before the start time {start} s"
            ),
            CoreError::NotProvided { what, model } => {
                write!(f, "{model} does not provide {what}")
            }
        }
    }
}

impl From<ValueError> for CoreError {
    fn from(e: ValueError) -> Self {
        CoreError::Value(e)
    }
}
impl From<ConfigError> for CoreError {
    fn from(e: ConfigError) -> Self {
        CoreError::Config(e)
    }
}
impl From<StartError> for CoreError {
    fn from(e: StartError) -> Self {
        CoreError::Start(e)
    }
}
impl From<StepError> for CoreError {
    fn from(e: StepError) -> Self {
        CoreError::Step(e)
    }
}
impl From<DesignError> for CoreError {
    fn from(e: DesignError) -> Self {
        CoreError::Start(StartError::Observer(e))
    }
}
