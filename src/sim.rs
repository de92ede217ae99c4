//! The simulation of one actuator run, free of FMI: motion couplings, the substep loop on a
//! fixed time grid, stroke limits, and the outputs. The FMI layer owns one [`Simulation`].

use crate::control::observer::DesignError;
use crate::control::{
    Clocks, ControlConfig, ControlLoop, ControlState, ControlStateError, PassedOver,
};
use crate::math;
use crate::model::actuator::ImposedSubstep;
use crate::model::dual::Dual;
use crate::model::qlv::{QlvStepFactors, GAUSS_NODES};
use crate::model::spring::AssemblyError;
use crate::model::{Forces, InputPoly, Motion, Params, Plant, PlantState, StrokeError};
use serde::{Deserialize, Serialize};
use std::cell::Cell;

mod me;
pub use me::{
    nominals, ContinuousOutputs, Evaluation, EventResult, MeInputs, N_EVENT_INDICATORS, N_STATES,
};
use std::f64::consts::PI;

/// How the actuator output is coupled to its environment (`motion.mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionMode {
    /// The test bench: delta(t) = A sin(2 pi f t).
    Profile = 1,
    /// delta_in and delta_dot_in impose the motion.
    Position = 2,
    /// F_ext_in is the force of the environment; the mechanics are integrated.
    Force = 3,
}

impl MotionMode {
    pub fn from_i32(v: i32) -> Option<Self> {
        match v {
            1 => Some(MotionMode::Profile),
            2 => Some(MotionMode::Position),
            3 => Some(MotionMode::Force),
            _ => None,
        }
    }
}

/// Everything fixed for a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    pub params: Params,
    pub mode: MotionMode,
    /// Profile amplitude (m) and frequency (Hz).
    pub amplitude: f64,
    pub frequency: f64,
    /// Initial position and velocity in force mode (m, m/s).
    pub delta_start: f64,
    pub delta_dot_start: f64,
    /// Largest internal substep (s); substeps lie on the grid k * max_step.
    pub max_step: f64,
    /// Sensors, observer, controller and reference.
    pub control: ControlConfig,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            params: Params::default(),
            mode: MotionMode::Profile,
            amplitude: 0.01,
            frequency: 0.5,
            delta_start: 0.0,
            delta_dot_start: 0.0,
            max_step: 1e-3,
            control: ControlConfig::default(),
        }
    }
}

/// The inputs over one communication step, as polynomials anchored at the step start.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    /// Voltage commands V1_in, V2_in (V), held over the step.
    pub v_cmd: [f64; 2],
    pub delta: InputPoly,
    pub delta_dot: InputPoly,
    pub f_ext: InputPoly,
    /// Reference force input F_ref_in (N), used when reference.use_input is true.
    pub f_ref: f64,
}

/// The outputs of the plant at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Outputs {
    pub delta: f64,
    pub delta_dot: f64,
    pub delta_ddot: f64,
    pub f_int: f64,
    pub f_act: f64,
    pub f_s: f64,
    pub v: [f64; 2],
    pub f_em: [f64; 2],
    pub f_ve: [f64; 2],
    /// Held sensor samples [delta_meas, F_int_meas].
    pub meas: [f64; 2],
    /// Reference force at the current time (N).
    pub f_ref: f64,
    /// Commands sent to the drivers (V) and their saturation.
    pub v_cmd: [f64; 2],
    pub saturated: [bool; 2],
    /// Observer estimate [delta, delta_dot, F_dist, F_int] (the state of eq 15.3, reordered).
    pub est: [f64; 4],
    /// True disturbance of the linear model, eq 14: F_int - m delta_ddot - K_l delta - F_em,l.
    pub f_dist: f64,
}

/// A step that left the admissible range: the run stopped at `time`, which is still valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepError {
    pub time: f64,
    pub cause: StrokeError,
}

/// Why [`Simulation::do_step`] stopped before the end of the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepStop {
    /// The stroke or the mechanism's range was left (a Discard): the run ends.
    Stroke(StepError),
    /// The step took more substeps than its bound [`Simulation::max_substeps`] (`max`): an
    /// internal invariant failed (unreachable, see there), the FMU's fault, not the
    /// model's. The run stopped at `time`, the end of its last substep, where every result
    /// is valid.
    SubstepBound { time: f64, max: f64 },
    /// The controller passed the events due at `time` over (`cause`): a sample or estimate
    /// would not have been finite. The run ends there.
    PassedOver { time: f64, cause: PassedOver },
}

#[cfg(test)]
thread_local! {
    /// A substep bound that replaces [`Simulation::max_substeps`] in this thread's tests, to
    /// reach the unreachable [`StepStop::SubstepBound`].
    pub(crate) static SUBSTEP_BOUND_FOR_TESTS: Cell<Option<f64>> = const { Cell::new(None) };
}

/// Why a run cannot start ([`Simulation::new`]).
#[derive(Clone, Debug, PartialEq)]
pub enum StartError {
    /// The position at the start time is outside the stroke or the mechanism's range.
    InitialPosition { delta: f64, cause: StrokeError },
    /// The observer design of eq 19 failed.
    Observer(DesignError),
    /// The controller's first estimate at the start time would not be finite.
    Estimate(PassedOver),
    /// An output at the start time (`name`) is not finite: the inputs or parameters are
    /// beyond what the model can evaluate (an infinite acceleration (F_ext_in - F_act) / m).
    OutputNotFinite {
        name: &'static str,
        value: f64,
        t: f64,
    },
}

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartError::InitialPosition { delta, cause } => write!(
                f,
                "the initial position delta = {delta} m is not admissible: {cause}"
            ),
            StartError::Observer(e) => write!(f, "the observer cannot be designed: {e}"),
            StartError::Estimate(cause) => write!(f, "at the start time: {cause}"),
            StartError::OutputNotFinite { name, value, t } => write!(
                f,
                "{name} = {value} at the start time {t} s is not finite: the inputs or \
                 parameters are beyond what the model can evaluate"
            ),
        }
    }
}

/// Why a saved run cannot be rebuilt ([`Simulation::from_state`]).
#[derive(Clone, Debug, PartialEq)]
pub enum RestoreError {
    /// The time is not finite or lies before the start time.
    Time { time: f64, start: f64 },
    /// A plant state component is NaN or infinite.
    NotFinite,
    /// The saved position is outside the stroke or the mechanism's range.
    Position { delta: f64, cause: StrokeError },
    /// An applied voltage lies outside [0, V_max].
    Voltage { film: usize, v: f64, v_max: f64 },
    /// A QLV state h_i of a film (`state` = i - 1) lies outside the values eq 8 reaches from
    /// a relaxed start at the saved position ([`Plant::qlv_state_limits`]).
    Qlv {
        film: usize,
        state: usize,
        h: f64,
        low: f64,
        high: f64,
    },
    /// The observer design of eq 19 failed.
    Observer(DesignError),
    /// The controller's state is not one the loop could be in at the time.
    Control(ControlStateError),
    /// A stepped run's time lies within the grid tolerance of a grid point or an event
    /// instant (`what`, at `point`) without being on it: a step ending that close ends on it.
    OffGrid {
        time: f64,
        what: &'static str,
        point: f64,
        eps: f64,
    },
}

/// How a restored run's time came about, which decides what its time and clocks obey.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    /// Co-Simulation: stepped by the FMU itself; `ended`: it stopped at the stroke inside a
    /// substep (a Discard).
    Stepped { ended: bool },
    /// Model Exchange: the importer sets the time (anywhere from the start time on).
    TimeSet,
}

impl std::fmt::Display for RestoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RestoreError::Time { time, start } => write!(
                f,
                "time {time} s is not finite or before the start time {start} s"
            ),
            RestoreError::NotFinite => write!(
                f,
                "the plant state (delta, delta_dot, QLV states, voltages) is not finite"
            ),
            RestoreError::Position { delta, cause } => write!(
                f,
                "the saved position delta = {delta} m is not admissible: {cause}"
            ),
            RestoreError::Voltage { film, v, v_max } => write!(
                f,
                "the applied voltage V{} = {v} V is outside [0, V_max = {v_max}] V",
                film + 1
            ),
            RestoreError::Qlv {
                film,
                state,
                h,
                low,
                high,
            } => write!(
                f,
                "the QLV state h{}{} = {h:e} N of film {} is outside [{low:e}, {high:e}] N, the \
                 values eq 8 reaches at this position from a relaxed start: h = c{} (F_e - Fbar), \
                 Fbar a weighted mean of the film's past elastic forces (with 0, widened by their \
                 span)",
                film + 1,
                state + 1,
                film + 1,
                state + 1
            ),
            RestoreError::Observer(e) => write!(f, "the observer cannot be designed: {e}"),
            RestoreError::Control(e) => e.fmt(f),
            RestoreError::OffGrid {
                time,
                what,
                point,
                eps,
            } => write!(
                f,
                "time {time} s lies within {eps} s (1e-6 solver.max_step) of the {what} at \
                 {point} s without being on it: a step that ends that close to it ends on it"
            ),
        }
    }
}

/// The continuous state that determines the future of a run: what an FMU state saves
/// ([`Simulation::saved_state`]) and a run is rebuilt from ([`Simulation::from_state`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    pub time: f64,
    pub plant: PlantState,
    pub control: ControlState,
}

/// The time and plant state of a live run; its controller state is kept in one place, the
/// control loop's ([`Simulation::control`]), not copied at every tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunState {
    pub time: f64,
    pub plant: PlantState,
}

/// One run of the actuator.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub cfg: Config,
    plant: Plant,
    pub state: RunState,
    ctl: ControlLoop,
    /// QLV factors of a full grid substep, computed once.
    full_factors: QlvStepFactors,
    /// The drivers' decay factor over a full grid substep, computed once.
    full_decay: f64,
    /// The elastic forces of both films (eq 9) at the last delta they were evaluated at: the
    /// end of a substep is the start of the next one and the state the forces are needed at.
    last_fe: Cell<Option<(f64, [f64; 2])>>,
    /// The profile's sin(omega t) and cos(omega t) at the last time they were evaluated at
    /// (the end of a substep, which is the start of the next, the sample and the outputs
    /// there), keyed by the bits of the time ([`NO_TIME`]: none yet).
    last_sine: Cell<(u64, f64, f64)>,
    /// sin and cos of omega s_k max_step at the Gauss nodes s_k of a full substep: the
    /// profile's positions there by angle addition from its sine and cosine at the start.
    node_sincos: [[f64; 2]; 3],
    /// The shortest of the substep, sample and tick periods ([`Self::substep_quotient`]),
    /// computed once for the run.
    shortest_period: f64,
    /// The profile's angular frequency 2 pi frequency ([`Self::sine`]), computed once.
    omega: f64,
}

/// The key of an empty time cache: the bits of a NaN, which no time of a run has.
const NO_TIME: u64 = u64::MAX;

/// Relative tolerance (of solver.max_step) under which two times are the same grid point.
/// A master that sums its step sizes drifts off the grid by rounding: 1.2e-12 s after 12 s
/// of 1 ms steps (more in longer runs), beyond 1e-9 max_step, which moved a sample due at a
/// communication point into the next step. 1e-6 max_step (1 ns at 1 ms) covers that drift
/// and lies far below any period.
const GRID_EPS: f64 = 1e-6;

/// The substeps a step takes before [`Simulation::do_step`] checks its cap, max_substeps (a
/// 1 ms step of the default run takes one).
const SUBSTEPS_BEFORE_CAP: u32 = 4;

/// The cap of the bisection for the last admissible time: 1e-12 s tolerance over a substep
/// of at most 1 s (solver.max_step <= 1 s) takes ceil(log2(1e12)) = 40 halvings.
pub const MAX_BISECTIONS: u32 = 40;

impl Simulation {
    /// Starts a run at `t_start` from the relaxed state (docs/model.md, "Viscoelasticity"): designs
    /// the observer, and takes the first sample and controller tick at `t_start`.
    pub fn new(cfg: Config, t_start: f64, inputs: &Inputs) -> Result<Self, StartError> {
        let plant = Plant::new(cfg.params.clone());
        let (delta, delta_dot) = match cfg.mode {
            MotionMode::Profile => {
                let k = Self::sine(&cfg).kinematics(t_start);
                (k[0], k[1])
            }
            MotionMode::Position => (inputs.delta.at(t_start), inputs.delta_dot.at(t_start)),
            MotionMode::Force => (cfg.delta_start, cfg.delta_dot_start),
        };
        plant
            .check_stroke(delta)
            .map_err(|cause| StartError::InitialPosition { delta, cause })?;
        let ctl =
            ControlLoop::new(Self::loop_config(&cfg), t_start).map_err(StartError::Observer)?;
        let full_factors = plant.qlv_factors(cfg.max_step);
        let full_decay = plant.driver_decay(cfg.max_step);
        let node_sincos = Self::node_sincos(&cfg);
        let shortest_period = Self::shortest_period(&cfg);
        let omega = 2.0 * PI * cfg.frequency;
        let mut start = plant.relaxed_state(delta, delta_dot);
        if !cfg.params.driver.enabled && !cfg.control.enabled {
            // An ideal driver applies the clamped command from the first instant.
            start.v = inputs.v_cmd.map(|u| plant.clamp_command(u));
        }
        let mut sim = Simulation {
            state: RunState {
                time: t_start,
                plant: start,
            },
            plant,
            cfg,
            ctl,
            full_factors,
            full_decay,
            last_fe: Cell::new(None),
            last_sine: Cell::new((NO_TIME, 0.0, 0.0)),
            node_sincos,
            shortest_period,
            omega,
        };
        if !sim.process_events(inputs) {
            return Err(match sim.ctl.passed_over() {
                Some(PassedOver::Sample { f_int }) => StartError::OutputNotFinite {
                    name: "F_int",
                    value: f_int,
                    t: t_start,
                },
                other => StartError::Estimate(other.unwrap_or(PassedOver::Estimate)),
            });
        }
        if !sim.cfg.params.driver.enabled && sim.cfg.control.enabled {
            sim.state.plant.v = sim.ctl.state.v_cmd;
        }
        Ok(sim)
    }

    /// Rebuilds a run at a saved state: the derived quantities (plant constants, observer
    /// design, QLV factors) are recomputed from `cfg`, which is deterministic, so the run goes on
    /// bit for bit as the saved one would have. The state is checked first: a finite time, a
    /// finite plant state; for a stepped run (Co-Simulation), a position the mechanism can
    /// reach, voltages in [0, V_max] and, for imposed motion, QLV states eq 8 can reach
    /// ([`Plant::qlv_state_limits`]); a Model Exchange run holds the states the importer set
    /// (`fmi2SetContinuousStates` takes any finite values, an integrator's trial states among
    /// them), so it is held to no more than that; a controller state the loop could be in at that time
    /// ([`ControlState::check`]), and for a run that steps on, a time where a step can end
    /// (`Simulation::check_grid`). `kind` says how the time came about.
    pub fn from_state(
        cfg: Config,
        t_start: f64,
        state: SimState,
        kind: RunKind,
    ) -> Result<Self, RestoreError> {
        if !t_start.is_finite() || !state.time.is_finite() || state.time < t_start {
            return Err(RestoreError::Time {
                time: state.time,
                start: t_start,
            });
        }
        let p = &state.plant;
        if !p.is_finite() {
            return Err(RestoreError::NotFinite);
        }
        let plant = Plant::new(cfg.params.clone());
        if kind != RunKind::TimeSet {
            plant
                .check_stroke(p.delta)
                .map_err(|cause| RestoreError::Position {
                    delta: p.delta,
                    cause,
                })?;
            for (film, &v) in p.v.iter().enumerate() {
                if !(v >= 0.0 && v <= cfg.params.v_max) {
                    return Err(RestoreError::Voltage {
                        film,
                        v,
                        v_max: cfg.params.v_max,
                    });
                }
            }
            // Imposed motion only: force mode integrates eq 8 by RK4, whose states keep no
            // such relation to F_e ([`Plant::qlv_state_limits`]).
            if cfg.mode != MotionMode::Force {
                if let Some((film, state, h, (low, high))) = plant.qlv_state_beyond(p.h, p.delta) {
                    return Err(RestoreError::Qlv {
                        film,
                        state,
                        h,
                        low,
                        high,
                    });
                }
            }
        }
        let ctl = ControlLoop::with_state(Self::loop_config(&cfg), t_start, state.control)
            .map_err(RestoreError::Observer)?;
        let clocks = match kind {
            RunKind::Stepped { ended: false } => Clocks::Processed(state.time),
            RunKind::Stepped { ended: true } => Clocks::Stopped(state.time),
            RunKind::TimeSet => Clocks::EachOther,
        };
        ctl.check_state(clocks).map_err(RestoreError::Control)?;
        let full_factors = plant.qlv_factors(cfg.max_step);
        let full_decay = plant.driver_decay(cfg.max_step);
        let node_sincos = Self::node_sincos(&cfg);
        let shortest_period = Self::shortest_period(&cfg);
        let omega = 2.0 * PI * cfg.frequency;
        let sim = Simulation {
            cfg,
            plant,
            state: RunState {
                time: state.time,
                plant: state.plant,
            },
            ctl,
            full_factors,
            full_decay,
            last_fe: Cell::new(None),
            last_sine: Cell::new((NO_TIME, 0.0, 0.0)),
            node_sincos,
            shortest_period,
            omega,
        };
        // The start is where a run begins, wherever it lies; a stopped run does not step on.
        if kind == (RunKind::Stepped { ended: false }) && sim.state.time != t_start {
            sim.check_grid()?;
        }
        Ok(sim)
    }

    /// Checks that a stepped run's time `t` lies where a step can end ([`Simulation::do_step`]):
    /// every substep ends on a substep grid point, an event instant, or the step's end, and
    /// the step's end only when no point lies within the grid tolerance of it (below it: the
    /// loop stops on the point; above it: the point is taken as the end). So a time is either
    /// exactly a point (whatever lies beside it) or farther than the tolerance from every
    /// point. The points are computed as the step computes them (`k * max_step`,
    /// `t_start + k Ts`), and so are the comparisons; at large times, where the tolerance is
    /// below the resolution of time, the rule refuses nothing.
    fn check_grid(&self) -> Result<(), RestoreError> {
        let t = self.state.time;
        let h = self.cfg.max_step;
        let eps = GRID_EPS * h;
        let k = (t / h).round();
        let c = &self.ctl.state;
        let previous = |k: u64, at: &dyn Fn(u64) -> f64| k.checked_sub(1).map(at);
        // The nearest grid point is the only one that can lie within the tolerance
        // (1e-6 of the spacing).
        let points = [
            ("substep grid point", Some(k * h)),
            (
                "last sample",
                previous(c.next_sample, &|k| self.ctl.sample_time(k)),
            ),
            ("next sample", Some(self.ctl.sample_time(c.next_sample))),
            (
                "last tick",
                previous(c.next_tick, &|k| self.ctl.tick_time(k)),
            ),
            ("next tick", Some(self.ctl.tick_time(c.next_tick))),
        ];
        if points.iter().any(|&(_, p)| p == Some(t)) {
            return Ok(());
        }
        // No point is `t` now; the comparisons are the step loop's, in its floating point.
        for (what, point) in points {
            let Some(point) = point else { continue };
            if point <= t + eps && point >= t - eps {
                return Err(RestoreError::OffGrid {
                    time: t,
                    what,
                    point,
                    eps,
                });
            }
        }
        Ok(())
    }

    /// The controller's configuration, with the plant's stroke and voltage limit.
    fn loop_config(cfg: &Config) -> ControlConfig {
        ControlConfig {
            d: cfg.params.d,
            v_max: cfg.params.v_max,
            ..cfg.control.clone()
        }
    }

    /// The controller loop (gain, configuration, and the controller state).
    pub fn control(&self) -> &ControlLoop {
        &self.ctl
    }

    /// The state that determines the future of the run, as an FMU state saves it.
    pub fn saved_state(&self) -> SimState {
        SimState {
            time: self.state.time,
            plant: self.state.plant,
            control: self.ctl.state.clone(),
        }
    }

    /// Tunes the force error gain G of eq 17 during the run.
    pub fn set_gain(&mut self, g: f64) {
        self.ctl.cfg.g = g;
        self.cfg.control.g = g;
    }

    /// Takes the samples and runs the controller ticks due at the current time. Returns the
    /// forces of eq 12 at the current plant state when the sample evaluated them (the
    /// outputs at the end of a step need them at the same state: [`Self::step_to`]).
    #[inline(always)]
    fn process_events(&mut self, inputs: &Inputs) -> bool {
        let events = self.ctl.event_times();
        let mut forces = None;
        self.process_events_at(inputs, events, events[0].min(events[1]), &mut forces)
    }

    /// [`Self::process_events`] with the controller's [`ControlLoop::event_times`] and their
    /// minimum, the next event, already computed (by the substep that ends here: nothing
    /// between changes them).
    #[inline(always)]
    fn process_events_at(
        &mut self,
        inputs: &Inputs,
        events: [f64; 2],
        next_event: f64,
        end_forces: &mut Option<Forces<f64>>,
    ) -> bool {
        let t = self.state.time;
        // The controller's own test: with a tolerance of the substep's instead, an event a
        // unit in the last place after t (rounding of t_start + k Ts) stayed pending where the
        // loop would call it due, and the state saved there was refused.
        if !self.ctl.is_due(next_event, t) {
            *end_forces = None;
            return true;
        }
        let (truth, forces) = self.measured_truth(inputs);
        *end_forces = forces;
        // A sample or an estimate that is not finite (an overflow of absurd inputs or
        // parameters, such as m delta_ddot in F_int, eq 14) is not taken: the loop holds only
        // finite values, and the run stops here ([`Self::passed_over_stop`]).
        self.ctl
            .on_events_at(events, t, truth, inputs.v_cmd, inputs.f_ref)
    }

    /// The stop of a step at events the controller passed over ([`Self::process_events_at`]).
    #[cold]
    #[inline(never)]
    fn passed_over_stop(&self) -> StepStop {
        StepStop::PassedOver {
            time: self.state.time,
            cause: self.ctl.passed_over().unwrap_or(PassedOver::Estimate),
        }
    }

    /// What the sensors read at the current time: [delta, F_int], the fields of
    /// [`Self::plant_outputs`] without building the rest of them, and the forces of eq 12 they
    /// were computed from (None where the mechanism does not assemble).
    #[inline(always)]
    fn measured_truth(&self, inputs: &Inputs) -> ([f64; 2], Option<Forces<f64>>) {
        let s = &self.state.plant;
        let t = self.state.time;
        let f = match self.forces_at(s) {
            Ok(f) => f,
            // As plant_outputs: Outputs::default().
            Err(_) => return ([0.0, 0.0], None),
        };
        let f_int = match self.cfg.mode {
            MotionMode::Force => inputs.f_ext.at(t),
            _ => self.cfg.params.m * self.kinematics(&self.motion(inputs), t)[2] + f.f_act,
        };
        ([s.delta, f_int], Some(f))
    }

    /// The voltage commands the drivers follow: the controller's, or the inputs'.
    #[inline]
    fn commands(&self, inputs: &Inputs) -> [f64; 2] {
        let u = if self.cfg.control.enabled {
            self.ctl.state.v_cmd
        } else {
            inputs.v_cmd
        };
        [
            self.plant.clamp_command(u[0]),
            self.plant.clamp_command(u[1]),
        ]
    }

    /// sin and cos of omega s_k max_step at the Gauss nodes s_k ([`Self::node_sincos`]).
    fn node_sincos(cfg: &Config) -> [[f64; 2]; 3] {
        let omega = 2.0 * PI * cfg.frequency;
        GAUSS_NODES.map(|sk| {
            let (s, c) = math::sin_cos(omega * (sk * cfg.max_step));
            [s, c]
        })
    }

    fn sine(cfg: &Config) -> Motion {
        Motion::Sine {
            amplitude: cfg.amplitude,
            omega: 2.0 * PI * cfg.frequency,
        }
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    pub fn time(&self) -> f64 {
        self.state.time
    }

    fn motion(&self, inputs: &Inputs) -> Motion {
        match self.cfg.mode {
            MotionMode::Position => Motion::Inputs {
                delta: inputs.delta,
                delta_dot: inputs.delta_dot,
            },
            _ => Motion::Sine {
                amplitude: self.cfg.amplitude,
                omega: self.omega,
            },
        }
    }

    /// Advances one substep from `s` at `t0` by `dt`; a state that is not finite is an error.
    #[inline(always)]
    fn advance(
        &self,
        s: &PlantState,
        inputs: &Inputs,
        t0: f64,
        dt: f64,
    ) -> Result<PlantState, StrokeError> {
        let next = self.advance_unchecked(s, inputs, t0, dt)?;
        if next.is_finite() {
            Ok(next)
        } else {
            Err(StrokeError::NonFinite)
        }
    }

    #[inline(always)]
    fn advance_unchecked(
        &self,
        s: &PlantState,
        inputs: &Inputs,
        t0: f64,
        dt: f64,
    ) -> Result<PlantState, StrokeError> {
        let u = self.commands(inputs);
        match self.cfg.mode {
            MotionMode::Force => self.plant.step_force(s, &inputs.f_ext, u, t0, dt),
            _ => {
                let motion = self.motion(inputs);
                let full = dt == self.cfg.max_step;
                let (nodes, [delta1, delta_dot1, _, _]) = match motion {
                    Motion::Sine { amplitude, omega } => {
                        // The positions at the Gauss nodes of a full substep by angle
                        // addition: sin(w (t0 + s_k h)) = sin(w t0) cos(w s_k h) +
                        // cos(w t0) sin(w s_k h), the factors at the nodes fixed for the run.
                        let nodes = full.then(|| {
                            let (s0, c0) = self.sine_at(omega, t0);
                            self.node_sincos
                                .map(|[sk, ck]| amplitude * (s0 * ck + c0 * sk))
                        });
                        let (s1, c1) = self.sine_at(omega, t0 + dt);
                        (nodes, Motion::sine_kinematics(amplitude, omega, s1, c1))
                    }
                    Motion::Inputs { .. } => (None, motion.kinematics(t0 + dt)),
                };
                let partial;
                let (fac, decay) = if full {
                    (&self.full_factors, self.full_decay)
                } else {
                    partial = self.plant.qlv_factors(dt);
                    (&partial, self.plant.driver_decay(dt))
                };
                let sub = ImposedSubstep {
                    end: [delta1, delta_dot1],
                    fac,
                    decay,
                    fe_start: self.cached_elastic_forces(s.delta),
                    nodes,
                };
                let (next, fe_end) = self.plant.step_imposed_with(s, &motion, u, t0, dt, &sub)?;
                self.last_fe.set(Some((delta1, fe_end)));
                Ok(next)
            }
        }
    }

    /// The kinematics of `motion` at `t`; the profile's from its sine and cosine at `t`
    /// ([`Self::sine_at`]).
    #[inline(always)]
    fn kinematics(&self, motion: &Motion, t: f64) -> [f64; 4] {
        match *motion {
            Motion::Sine { amplitude, omega } => {
                let (s, c) = self.sine_at(omega, t);
                Motion::sine_kinematics(amplitude, omega, s, c)
            }
            Motion::Inputs { .. } => motion.kinematics(t),
        }
    }

    /// sin(omega t) and cos(omega t) of the profile, from the one-entry cache when `t` is the
    /// time they were last evaluated at (the same function of the same bits).
    #[inline]
    fn sine_at(&self, omega: f64, t: f64) -> (f64, f64) {
        let (at, s, c) = self.last_sine.get();
        if at == t.to_bits() {
            return (s, c);
        }
        let (s, c) = math::sin_cos(omega * t);
        self.last_sine.set((t.to_bits(), s, c));
        (s, c)
    }

    /// The elastic forces at `delta` if the cache holds them (for the same bits of delta).
    #[inline]
    fn cached_elastic_forces(&self, delta: f64) -> Option<[f64; 2]> {
        match self.last_fe.get() {
            Some((at, fe)) if at.to_bits() == delta.to_bits() => Some(fe),
            _ => None,
        }
    }

    /// Number of substeps a step to `t_end` takes at most (for bounding work per call).
    pub fn substeps_to(&self, t_end: f64) -> f64 {
        self.substep_quotient(t_end).ceil()
    }

    /// Whether [`Self::substeps_to`] `t_end` exceeds `max`, an integer: ceil(x) > max exactly
    /// when x > max, so the quotient is compared without its `ceil` (NaN: false for both).
    #[inline]
    pub fn beyond_substeps(&self, t_end: f64, max: f64) -> bool {
        debug_assert_eq!(max, max.floor());
        self.substep_quotient(t_end) > max
    }

    /// (t_end - time) / the shortest of the substep, sample and tick periods.
    #[inline]
    fn substep_quotient(&self, t_end: f64) -> f64 {
        (t_end - self.state.time) / self.shortest_period
    }

    /// The shortest of the substep, sample and tick periods of `cfg`.
    fn shortest_period(cfg: &Config) -> f64 {
        let c = &cfg.control;
        cfg.max_step.min(c.ts).min(c.sensor.ts)
    }

    /// The most substeps a step over `span` seconds can take: each substep ends at a grid
    /// point k * max_step, a sample, a controller tick or the end of the step, and time
    /// strictly increases, so there are at most ceil(span / period) + 1 of each kind in it,
    /// plus the end. [`Self::do_step`] stops (an error) rather than take more.
    pub fn max_substeps(&self, span: f64) -> f64 {
        #[cfg(test)]
        if let Some(max) = SUBSTEP_BOUND_FOR_TESTS.with(Cell::get) {
            return max;
        }
        let c = &self.cfg.control;
        [self.cfg.max_step, c.sensor.ts, c.ts]
            .iter()
            .map(|p| (span / p).ceil() + 1.0)
            .sum::<f64>()
            + 1.0
    }

    /// Whether `taken` substeps exceed the cap of a step over `span`, [`Self::max_substeps`]
    /// (checked from the fifth substep on, so that short steps do not compute it).
    #[inline]
    fn beyond_substep_cap(&self, taken: u32, span: f64) -> bool {
        taken > SUBSTEPS_BEFORE_CAP && f64::from(taken) > self.max_substeps(span)
    }

    /// Integrates to `t_end`. Substeps end on the grid k * max_step, at the sensor and
    /// controller instants, and at `t_end`, so the result at a grid time does not depend on how
    /// the master cut its steps. If the stroke would be left, the run stops at the last
    /// admissible time (to within 1e-12 s, by bisection) and reports it; every result up to
    /// there stays valid.
    #[inline(always)]
    pub fn do_step(&mut self, t_end: f64, inputs: &Inputs) -> Result<(), StepStop> {
        self.step_to(t_end, inputs).map(|_| ())
    }

    /// [`Self::do_step`], returning the forces of eq 12 at the state reached when the last
    /// substep's sample evaluated them there (None otherwise): the step's outputs
    /// ([`Self::outputs_with`]) take them instead of evaluating them again. Nothing changes
    /// the plant state between that sample and the end of the step.
    #[inline(always)]
    pub fn step_to(
        &mut self,
        t_end: f64,
        inputs: &Inputs,
    ) -> Result<Option<Forces<f64>>, StepStop> {
        let h = self.cfg.max_step;
        let eps = GRID_EPS * h;
        let t_start = self.state.time;
        let mut taken = 0u32;
        let mut end_forces = None;
        // A grid point or event within eps of t_end is taken as t_end, so the internal times
        // are always the canonical k * h however the master accumulates its time.
        while self.state.time < t_end - eps {
            let t = self.state.time;
            taken += 1;
            if self.beyond_substep_cap(taken, t_end - t_start) {
                return Err(StepStop::SubstepBound {
                    time: t,
                    max: self.max_substeps(t_end - t_start),
                });
            }
            // The next grid point strictly after t (a t within rounding of a grid point counts
            // as on it, whatever the sign of t).
            let x = t / h;
            let k = math::floor(x + GRID_EPS + 16.0 * f64::EPSILON * x.abs()) + 1.0;
            let grid = k * h;
            let events = self.ctl.event_times();
            let next_event = events[0].min(events[1]);
            let next = grid.min(next_event);
            let t_next = if next > t_end + eps { t_end } else { next };
            if t_next <= t || t_next.is_nan() {
                // Only reachable if time could no longer resolve a substep; never loop on it.
                return Err(StepStop::Stroke(StepError {
                    time: t,
                    cause: StrokeError::TimeResolution,
                }));
            }
            let full = t_next == grid && (t - (k - 1.0) * h).abs() <= eps;
            let dt = if full { h } else { t_next - t };
            match self.advance(&self.state.plant, inputs, t, dt) {
                Ok(next) => {
                    self.state.plant = next;
                    self.state.time = t_next;
                    if !self.process_events_at(inputs, events, next_event, &mut end_forces) {
                        return Err(self.passed_over_stop());
                    }
                }
                Err(cause) => {
                    let (t_ok, s_ok) = self.last_admissible(&self.state.plant, inputs, t, dt);
                    self.state.plant = s_ok;
                    self.state.time = t_ok;
                    return Err(StepStop::Stroke(StepError { time: t_ok, cause }));
                }
            }
        }
        Ok(end_forces)
    }

    /// Bisection for the latest time in [t0, t0 + dt) that the substep can reach: at most
    /// [`MAX_BISECTIONS`] trial substeps (the 1e-12 s tolerance needs no more for dt <= 1 s;
    /// were the cap reached, the latest admissible time found so far is returned).
    #[cold]
    #[inline(never)]
    fn last_admissible(
        &self,
        s: &PlantState,
        inputs: &Inputs,
        t0: f64,
        dt: f64,
    ) -> (f64, PlantState) {
        let (mut lo, mut hi) = (0.0, dt);
        let mut best = *s;
        let tol = 1e-12_f64.max(1e-15 * t0.abs());
        for _ in 0..MAX_BISECTIONS {
            if hi - lo <= tol {
                break;
            }
            let mid = 0.5 * (lo + hi);
            match self.advance(s, inputs, t0, mid) {
                Ok(next) => {
                    lo = mid;
                    best = next;
                }
                Err(_) => hi = mid,
            }
        }
        (t0 + lo, best)
    }

    /// The forces of eq 12 at `s`, with the elastic forces from their cache when it holds
    /// them at `s.delta` (bit-identical: the same function of the same numbers).
    #[inline(always)]
    fn forces_at(&self, s: &PlantState) -> Result<Forces<f64>, AssemblyError> {
        let fe = match self.cached_elastic_forces(s.delta) {
            Some(fe) => fe,
            None => {
                let fe = self.plant.elastic_forces(s.delta);
                self.last_fe.set(Some((s.delta, fe)));
                fe
            }
        };
        self.plant.forces_with(s.delta, fe, s.h, s.v)
    }

    /// The plant outputs at the current time (the control fields are left at their defaults),
    /// from `forces`, the forces of eq 12 at the current plant state, when given.
    #[inline(always)]
    fn plant_outputs(&self, inputs: &Inputs, forces: Option<Forces<f64>>) -> Outputs {
        let s = &self.state.plant;
        let t = self.state.time;
        // The state was checked when it was reached, so the mechanism assembles here.
        let f = match forces {
            Some(f) => f,
            None => match self.forces_at(s) {
                Ok(f) => f,
                Err(_) => return Outputs::default(),
            },
        };
        let (delta_ddot, f_int) = match self.cfg.mode {
            MotionMode::Force => {
                let f_ext = inputs.f_ext.at(t);
                ((f_ext - f.f_act) / self.cfg.params.m, f_ext)
            }
            _ => {
                let a = self.kinematics(&self.motion(inputs), t)[2];
                (a, self.cfg.params.m * a + f.f_act)
            }
        };
        Outputs {
            delta: s.delta,
            delta_dot: s.delta_dot,
            delta_ddot,
            f_int,
            f_act: f.f_act,
            f_s: f.f_s,
            v: s.v,
            f_em: f.f_em,
            f_ve: f.f_ve,
            ..Outputs::default()
        }
    }

    /// All outputs at the current time.
    #[inline(always)]
    pub fn outputs(&self, inputs: &Inputs) -> Outputs {
        self.outputs_with(inputs, None)
    }

    /// All outputs at the current time, from `forces`, the forces of eq 12 at the current
    /// plant state, when given ([`Self::step_to`]).
    #[inline(always)]
    pub fn outputs_with(&self, inputs: &Inputs, forces: Option<Forces<f64>>) -> Outputs {
        let mut o = self.plant_outputs(inputs, forces);
        self.fill_sampled(&mut o, inputs);
        o
    }

    /// Completes the plant outputs `o` with the sampled ones (samples, commands, estimates),
    /// the reference, and the disturbance of eq 14.
    #[inline(always)]
    fn fill_sampled(&self, o: &mut Outputs, inputs: &Inputs) {
        let c = &self.ctl.state;
        let obs = &self.cfg.control.observer;
        o.meas = c.meas;
        o.f_ref = self.ctl.reference(self.state.time, inputs.f_ref);
        o.v_cmd = c.v_cmd;
        o.saturated = c.saturated;
        o.est = [c.xhat[1], c.xhat[0], c.xhat[2], c.xhat[3]];
        o.f_dist = o.f_int
            - obs.m * o.delta_ddot
            - obs.k_l * o.delta
            - self.ctl.linear_electric_force(o.delta, o.v);
    }

    /// First time derivatives of the outputs at the current time, exact (dual numbers through
    /// eq 12 with the state rates of eq 8 and of the drivers).
    pub fn output_derivatives(&self, inputs: &Inputs) -> Outputs {
        let s = &self.state.plant;
        let t = self.state.time;
        let p = &self.cfg.params;
        let u = self.commands(inputs);
        let (dh, dv) = self.plant.state_rates(s, u);
        let (accel, jerk) = match self.cfg.mode {
            MotionMode::Force => (f64::NAN, f64::NAN),
            _ => {
                let k = self.motion(inputs).kinematics(t);
                (k[2], k[3])
            }
        };
        let acc_now = if self.cfg.mode == MotionMode::Force {
            self.outputs(inputs).delta_ddot
        } else {
            accel
        };
        let delta = Dual::new(s.delta, s.delta_dot);
        let h = [
            [
                Dual::new(s.h[0][0], dh[0][0]),
                Dual::new(s.h[0][1], dh[0][1]),
            ],
            [
                Dual::new(s.h[1][0], dh[1][0]),
                Dual::new(s.h[1][1], dh[1][1]),
            ],
        ];
        let v = [Dual::new(s.v[0], dv[0]), Dual::new(s.v[1], dv[1])];
        let f = match self.plant.forces(delta, h, v) {
            Ok(f) => f,
            Err(_) => return Outputs::default(),
        };
        let (d_acc, d_fint) = match self.cfg.mode {
            MotionMode::Force => {
                let f_ext_rate = inputs.f_ext.rate(t);
                ((f_ext_rate - f.f_act.d) / p.m, f_ext_rate)
            }
            _ => (jerk, p.m * jerk + f.f_act.d),
        };
        // eq 14: F_dist = F_int - m delta_ddot - K_l delta - F_em,l(delta, V).
        let obs = &self.cfg.control.observer;
        let d_lin = self.ctl.linear_electric_force(delta, v).d;
        Outputs {
            delta: s.delta_dot,
            delta_dot: acc_now,
            delta_ddot: d_acc,
            f_int: d_fint,
            f_act: f.f_act.d,
            f_s: f.f_s.d,
            v: dv,
            f_em: [f.f_em[0].d, f.f_em[1].d],
            f_ve: [f.f_ve[0].d, f.f_ve[1].d],
            f_ref: self.ctl.reference_rate(t),
            f_dist: d_fint - obs.m * d_acc - obs.k_l * s.delta_dot - d_lin,
            // The sampled outputs (meas, v_cmd, est, saturated) are piecewise constant: 0.
            ..Outputs::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(cfg: &Config, steps: &[f64], inputs: &Inputs) -> Vec<(f64, Outputs)> {
        let mut sim = Simulation::new(cfg.clone(), 0.0, inputs).unwrap();
        let mut t = 0.0;
        let mut out = vec![];
        for h in steps {
            t += h;
            sim.do_step(t, inputs).unwrap();
            out.push((t, sim.outputs(inputs)));
        }
        out
    }

    /// Profile mode: steps of 1 ms and of 10 ms give the same outputs at common times.
    #[test]
    fn profile_is_step_independent() {
        let cfg = Config::default();
        let inputs = Inputs {
            v_cmd: [6700.0, 0.0],
            ..Default::default()
        };
        let a = run(&cfg, &[1e-3; 2000], &inputs);
        let b = run(&cfg, &[1e-2; 200], &inputs);
        for (i, (tb, ob)) in b.iter().enumerate() {
            let (ta, oa) = a[10 * i + 9];
            assert!((ta - tb).abs() < 1e-12);
            assert!(
                (oa.f_int - ob.f_int).abs() < 1e-12,
                "t={tb}: {} vs {}",
                oa.f_int,
                ob.f_int
            );
        }
    }

    /// A master that sums its 1 ms steps (t += h drifts 1.2e-12 s below the grid by 11.6 s)
    /// gets every sample at the communication point it is due at, as one that computes k h.
    #[test]
    fn summed_communication_points_keep_the_samples() {
        let cfg = Config::default();
        let inputs = Inputs::default();
        let mut exact = Simulation::new(cfg.clone(), 0.0, &inputs).unwrap();
        let mut summed = Simulation::new(cfg, 0.0, &inputs).unwrap();
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        for k in 1..=12_000 {
            t += 1e-3;
            worst = worst.max((t - k as f64 * 1e-3).abs());
            exact.do_step(k as f64 * 1e-3, &inputs).unwrap();
            summed.do_step(t, &inputs).unwrap();
            let (a, b) = (exact.outputs(&inputs), summed.outputs(&inputs));
            assert_eq!(a.meas, b.meas, "k = {k}");
            assert!((a.f_int - b.f_int).abs() < 1e-12, "k = {k}");
        }
        assert!(worst > 1e-12, "{worst}");
    }

    /// A step ends on a sample instant within the grid tolerance of its end, and a restored
    /// time is where a step can end: exactly on that instant (even beside a grid point), or
    /// beyond the tolerance of every point.
    #[test]
    fn restored_times_lie_where_steps_end() {
        let inputs = Inputs::default();
        let stepped = RunKind::Stepped { ended: false };
        let restore = |sim: &Simulation, time: f64, kind: RunKind| {
            let mut st = sim.saved_state();
            st.time = time;
            Simulation::from_state(sim.cfg.clone(), 0.0, st, kind).map(|_| ())
        };
        // A sample 2.3e-10 s before the grid point 1 ms: the 1 ms step ends on the sample.
        let mut cfg = Config::default();
        cfg.control.sensor.ts = 9.999997671693564e-4;
        let mut sim = Simulation::new(cfg.clone(), 0.0, &inputs).unwrap();
        sim.do_step(1e-3, &inputs).unwrap();
        assert_eq!(
            sim.time(),
            cfg.control.sensor.ts,
            "the step ends on the sample"
        );
        assert_eq!(restore(&sim, sim.time(), stepped), Ok(()));
        // A sample at 0.6 ms: a step to 5e-10 s after it ends on it; that time is refused.
        cfg.control.sensor.ts = 6e-4;
        cfg.control.ts = 6e-4;
        let mut sim = Simulation::new(cfg.clone(), 0.0, &inputs).unwrap();
        sim.do_step(6e-4 + 5e-10, &inputs).unwrap();
        assert_eq!(sim.time(), 6e-4);
        assert_eq!(restore(&sim, 6e-4, stepped), Ok(()));
        let e = restore(&sim, 6e-4 + 5e-10, stepped).unwrap_err();
        assert!(
            matches!(
                e,
                RestoreError::OffGrid {
                    what: "last sample",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(
            e.to_string().contains("of the last sample at 0.0006 s"),
            "{e}"
        );
        // 2e-9 s after it (beyond the 1e-9 s tolerance), a step can end.
        assert_eq!(restore(&sim, 6e-4 + 2e-9, stepped), Ok(()));
        // 5e-10 s before the next sample, at 1.2 ms: a step would have ended on it.
        let e = restore(&sim, 1.2e-3 - 5e-10, stepped).unwrap_err();
        assert!(
            matches!(
                e,
                RestoreError::OffGrid {
                    what: "next sample",
                    ..
                }
            ),
            "{e:?}"
        );
        // Model Exchange sets its time freely; a stopped run does not step on.
        for kind in [RunKind::TimeSet, RunKind::Stepped { ended: true }] {
            assert_eq!(restore(&sim, 6e-4 + 5e-10, kind), Ok(()));
        }
    }

    /// After a step and its outputs, the one-entry caches hold the values at the state
    /// reached: F_e at its delta, the profile's kinematics at its time, the forces of eq 12;
    /// each equal to the direct evaluation.
    #[test]
    fn the_caches_hold_the_state_reached() {
        let cfg = Config::default();
        let inputs = Inputs::default();
        let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
        sim.do_step(0.0123, &inputs).unwrap();
        let o = sim.outputs(&inputs);
        let s = sim.state.plant;
        let (at, fe) = sim.last_fe.get().expect("F_e cached");
        assert_eq!((at, fe), (s.delta, sim.plant.elastic_forces(s.delta)));
        let (t, sin, cos) = sim.last_sine.get();
        assert_eq!(t, sim.time().to_bits());
        let omega = 2.0 * PI * sim.cfg.frequency;
        assert_eq!((sin, cos), math::sin_cos(omega * sim.time()));
        assert_eq!(
            sim.kinematics(&Simulation::sine(&sim.cfg), sim.time()),
            Simulation::sine(&sim.cfg).kinematics(sim.time())
        );
        let direct = sim.plant.forces(s.delta, s.h, s.v).unwrap();
        assert_eq!(o.f_act, direct.f_act);
        assert_eq!(sim.cached_elastic_forces(s.delta), Some(fe));
        assert_eq!(sim.cached_elastic_forces(s.delta + 1e-9), None);
        assert_eq!(sim.full_decay, sim.plant.driver_decay(sim.cfg.max_step));
    }

    /// `step_to` hands over the forces of eq 12 only when the sample of its last substep
    /// evaluated them at the state reached (equal to the direct evaluation there, and the
    /// outputs from them equal to those evaluated afresh); a step whose last substep takes no
    /// sample hands over none, not those of an earlier substep's sample.
    #[test]
    fn step_forces_are_those_of_the_state_reached() {
        let cfg = Config::default();
        let inputs = Inputs::default();
        let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
        // 0 -> 1.5 ms: a sample at 1 ms, none at 1.5 ms.
        assert!(sim.step_to(1.5e-3, &inputs).unwrap().is_none());
        // 1.5 -> 3 ms: samples at 2 and 3 ms, the last at the end of the step.
        let f = sim
            .step_to(3e-3, &inputs)
            .unwrap()
            .expect("a sample at the end");
        let s = sim.state.plant;
        let direct = sim.plant.forces(s.delta, s.h, s.v).unwrap();
        assert_eq!(
            [f.f_act, f.f_s, f.f_em[0], f.f_em[1], f.f_ve[0], f.f_ve[1]].map(f64::to_bits),
            [
                direct.f_act,
                direct.f_s,
                direct.f_em[0],
                direct.f_em[1],
                direct.f_ve[0],
                direct.f_ve[1]
            ]
            .map(f64::to_bits)
        );
        let (given, fresh) = (sim.outputs_with(&inputs, Some(f)), sim.outputs(&inputs));
        assert_eq!(format!("{given:?}"), format!("{fresh:?}"));
    }

    /// The profile's positions at the Gauss nodes of a full substep, by angle addition from
    /// sin and cos at its start, agree with A sin(omega (t0 + s_k h)) evaluated directly to
    /// rounding: within 1e-15 A plus the rounding of the node time itself (omega ulp(t)).
    #[test]
    fn gauss_node_positions_by_angle_addition() {
        let cfg = Config::default();
        let sim = Simulation::new(cfg.clone(), 0.0, &Inputs::default()).unwrap();
        let (a, omega, h) = (cfg.amplitude, 2.0 * PI * cfg.frequency, cfg.max_step);
        let mut worst: f64 = 0.0;
        for k in 0..120_000u32 {
            let t0 = f64::from(k) * h;
            let (s0, c0) = sim.sine_at(omega, t0);
            for (j, [sk, ck]) in sim.node_sincos.iter().enumerate() {
                let t = t0 + GAUSS_NODES[j] * h;
                let direct = a * (omega * t).sin();
                let err = (a * (s0 * ck + c0 * sk) - direct).abs();
                let tol = a * (1e-15 + 2.0 * omega * f64::EPSILON * t);
                assert!(err <= tol, "t0 = {t0}, node {j}: {err:e} > {tol:e}");
                worst = worst.max(err / a);
            }
        }
        assert!(worst > 0.0 && worst < 1e-13, "{worst:e}");
    }

    /// Without noise the sensors read what the outputs say at the sample time: delta and
    /// F_int (F_ext in the force coupling, m a + F_act under imposed motion), in each coupling.
    #[test]
    fn the_sensors_read_the_outputs_true_values() {
        for mode in [MotionMode::Profile, MotionMode::Position, MotionMode::Force] {
            let mut cfg = Config {
                mode,
                ..Default::default()
            };
            cfg.control.sensor.noise = false;
            cfg.control.enabled = false;
            let inputs = Inputs {
                v_cmd: [2000.0, 0.0],
                delta: InputPoly::held(0.0, 0.004),
                delta_dot: InputPoly {
                    t0: 0.0,
                    c: [0.0, 0.3, 0.0],
                },
                f_ext: InputPoly::held(0.0, 0.3),
                ..Default::default()
            };
            let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
            // A sample time: the held samples are those of now.
            sim.do_step(0.037, &inputs).unwrap();
            let o = sim.outputs(&inputs);
            assert_eq!(o.meas, [o.delta, o.f_int], "{mode:?}");
            if mode == MotionMode::Force {
                assert_eq!(o.f_int, 0.3);
            }
            assert!(o.f_int != 0.0 && o.delta != 0.0, "{mode:?}");
        }
    }

    /// The bound of a step's substeps: one per grid point, sample and tick, plus the end; a
    /// long step with a sample between ticks stays within it and agrees with shorter steps.
    #[test]
    fn a_step_stays_within_its_substep_bound() {
        let mut cfg = Config::default();
        cfg.control.sensor.ts = 5e-4;
        let sim = Simulation::new(cfg.clone(), 0.0, &Inputs::default()).unwrap();
        assert_eq!(
            sim.max_substeps(0.01),
            (10.0 + 1.0) + (20.0 + 1.0) + (10.0 + 1.0) + 1.0
        );
        assert!(!sim.beyond_substep_cap(8, 1e-3) && sim.beyond_substep_cap(9, 1e-3));
        assert!(!sim.beyond_substep_cap(44, 0.01) && sim.beyond_substep_cap(45, 0.01));
        // The first substeps are not checked (the bound of a negative span is negative).
        assert!(!sim.beyond_substep_cap(3, -1.0) && !sim.beyond_substep_cap(4, -1.0));
        assert!(sim.beyond_substep_cap(5, -1.0));
        let inputs = Inputs::default();
        let long = run(&cfg, &[0.05; 4], &inputs);
        let short = run(&cfg, &[5e-4; 400], &inputs);
        for (i, (t, o)) in long.iter().enumerate() {
            let (ts, os) = short[100 * i + 99];
            assert!((t - ts).abs() < 1e-12);
            assert_eq!(o.meas, os.meas, "t = {t}");
        }
    }

    /// An amplitude beyond the frame stops the run where |delta| reaches d.
    #[test]
    fn profile_beyond_stroke_stops_at_the_frame() {
        let cfg = Config {
            amplitude: 0.025,
            ..Default::default()
        };
        let inputs = Inputs::default();
        let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
        let Err(StepStop::Stroke(err)) = sim.do_step(1.0, &inputs) else {
            panic!("a stroke stop")
        };
        // 0.025 sin(pi t) = 0.02 at t = asin(0.8)/pi.
        let t_hit = (0.8f64).asin() / PI;
        assert!(
            err.time <= t_hit && t_hit - err.time < 1e-9,
            "{} vs {t_hit}",
            err.time
        );
        assert!(matches!(err.cause, StrokeError::OutOfStroke { .. }));
        assert_eq!(sim.time(), err.time);
    }

    /// Output derivatives agree with a finite difference of the outputs along the run.
    #[test]
    fn output_derivatives_match_finite_difference() {
        for mode in [MotionMode::Profile, MotionMode::Force] {
            let mut cfg = Config {
                mode,
                max_step: 1e-4,
                ..Default::default()
            };
            cfg.control.enabled = false;
            let inputs = Inputs {
                v_cmd: [2000.0, 1500.0],
                f_ext: InputPoly {
                    t0: 0.0,
                    c: [0.05, 0.1, 0.0],
                },
                ..Default::default()
            };
            let mut sim = Simulation::new(cfg, 0.0, &inputs).unwrap();
            sim.do_step(0.3, &inputs).unwrap();
            let d = sim.output_derivatives(&inputs);
            let h = 1e-6;
            let mut after = sim.clone();
            after.do_step(0.3 + h, &inputs).unwrap();
            let mut before = Simulation::new(sim.cfg.clone(), 0.0, &inputs).unwrap();
            before.do_step(0.3 - h, &inputs).unwrap();
            let (o1, o0) = (after.outputs(&inputs), before.outputs(&inputs));
            let fd = |a: f64, b: f64| (a - b) / (2.0 * h);
            let pairs = [
                ("delta", d.delta, fd(o1.delta, o0.delta)),
                ("F_int", d.f_int, fd(o1.f_int, o0.f_int)),
                ("F_act", d.f_act, fd(o1.f_act, o0.f_act)),
                ("F_ve1", d.f_ve[0], fd(o1.f_ve[0], o0.f_ve[0])),
                ("V1", d.v[0], fd(o1.v[0], o0.v[0])),
            ];
            // The central difference carries rounding of eps |y| / h: about 4e-7 V/s for
            // V1 (2000 V, while dV1/dt is only 2.3e-5 V/s here; 9.7e-8 measured); the others
            // agree to 1.3e-9 relative at most (F_int), the h^2 truncation being smaller still.
            for (name, an, num) in pairs {
                let tol = if name == "V1" {
                    5e-7
                } else {
                    1e-8 * (1.0 + an.abs())
                };
                assert!((an - num).abs() < tol, "{mode:?} {name}: {an} vs {num}");
            }
        }
    }

    /// A run of `steps` steps of `dt` from the relaxed start, `drive(t)` giving its inputs, and
    /// the most that the Fbar_i its QLV states imply (`F_e - h_i / c_i`, eq 8) leave the span
    /// [lo, hi] of F_e over the stroke with 0, sampled here on its own, as a fraction of the
    /// span: at most rounding for imposed motion, by the argument of `Plant::qlv_state_limits`.
    fn qlv_excess(
        cfg: &Config,
        steps: usize,
        dt: f64,
        drive: impl Fn(f64) -> Inputs,
    ) -> (f64, Simulation) {
        let mut sim = Simulation::new(cfg.clone(), 0.0, &drive(0.0)).unwrap();
        let plant = &sim.plant;
        let d = plant.params.d;
        let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
        for k in 1..4096 {
            let fe = plant.elastic_forces(-d + 2.0 * d * k as f64 / 4096.0);
            for j in 0..2 {
                lo[j] = lo[j].min(fe[j]);
                hi[j] = hi[j].max(fe[j]);
            }
        }
        let c = plant.params.qlv.c();
        let mut worst = 0.0f64;
        for k in 0..steps {
            let t = k as f64 * dt;
            sim.do_step(t + dt, &drive(t)).unwrap();
            let p = &sim.state.plant;
            let fe = sim.plant.elastic_forces(p.delta);
            for j in 0..2 {
                for (i, ci) in c.iter().enumerate() {
                    let fbar = fe[j] - p.h[j][i] / ci;
                    let out = (lo[j] - fbar).max(fbar - hi[j]).max(0.0);
                    worst = worst.max(out / (hi[j] - lo[j]));
                }
            }
        }
        (worst, sim)
    }

    /// The QLV limits of eq 8 (`Plant::qlv_state_limits`) hold for the runs the FMU makes: in
    /// a 12 s Fig. 10 run and in position mode at other film and QLV parameters with jumps of
    /// the imposed position across the stroke (a slow and a fast memory), the implied Fbar
    /// stays in the span of F_e with 0 (to 1e-9 of it), every state restores, and one stepped
    /// on from a forged state at the edge of the limits restores too (the limits are closed
    /// under the update). A state outside them is refused, named; Model Exchange holds any
    /// finite state. Force mode is not held to them: its RK4 drifts from eq 8's relation
    /// without bound over a long memory (nu = 0, 30 ms steps, 372 s: h21 = 8.0 N where eq 8
    /// gives 1.2 N), and such a state restores.
    #[test]
    fn qlv_states_of_runs_lie_within_the_limits_of_eq_8() {
        let mut position = Config {
            mode: MotionMode::Position,
            ..Config::default()
        };
        position.control.enabled = false;
        position.params.film.yeoh[0] *= 1.7;
        position.params.film.lambda_p *= 1.1;
        position.params.qlv.c1 = 0.4;
        position.params.qlv.nu = [900.0, 0.3];
        // Jumps between -19 and +19 mm every 0.1 s, with the films driven.
        let jumps = |t: f64| Inputs {
            delta: InputPoly::held(
                t,
                if (t / 0.2).fract() < 0.5 {
                    -0.019
                } else {
                    0.019
                },
            ),
            v_cmd: [3000.0, 500.0],
            ..Default::default()
        };
        type Drive<'a> = &'a dyn Fn(f64) -> Inputs;
        let cases: [(Config, usize, Drive); 2] = [
            (Config::default(), 12_000, &|_| Inputs::default()),
            (position.clone(), 3_000, &jumps),
        ];
        let kind = RunKind::Stepped { ended: false };
        for (cfg, steps, drive) in cases {
            let (worst, sim) = qlv_excess(&cfg, steps, 1e-3, drive);
            assert!(
                worst <= 1e-9,
                "{:?}: Fbar beyond the span by {worst} of it",
                cfg.mode
            );
            let saved = sim.saved_state();
            assert!(Simulation::from_state(cfg.clone(), 0.0, saved.clone(), kind).is_ok());
            let (low, high) = sim.plant.qlv_state_limits(saved.plant.delta)[0][1];
            let span = high - low;
            for (h, refused) in [
                (9e252, true),
                (high + 1e-3 * span, true),
                (low - 1e-3 * span, true),
                (high - 1e-3 * span, false),
                (low + 1e-3 * span, false),
            ] {
                let mut forged = saved.clone();
                forged.plant.h[0][1] = h;
                let r = Simulation::from_state(cfg.clone(), 0.0, forged.clone(), kind);
                assert_eq!(r.is_err(), refused, "{:?}: h12 = {h}", cfg.mode);
                match r {
                    Err(e) => {
                        assert!(
                            matches!(
                                e,
                                RestoreError::Qlv {
                                    film: 0,
                                    state: 1,
                                    ..
                                }
                            ),
                            "{e:?}"
                        );
                        let text = e.to_string();
                        let want = format!("the QLV state h12 = {h:e} N of film 1 is outside [");
                        assert!(text.starts_with(&want), "{text}");
                        assert!(text.contains("eq 8"), "{text}");
                    }
                    Ok(mut run) => {
                        // Stepped on across the stroke, it stays within the limits.
                        for k in 0..200 {
                            let t = saved.time + k as f64 * 1e-3;
                            run.do_step(t + 1e-3, &jumps(t)).unwrap();
                            let st = run.saved_state();
                            let r = Simulation::from_state(cfg.clone(), 0.0, st, kind);
                            assert!(r.is_ok(), "{:?}: {:?} after {k} steps", cfg.mode, r.err());
                        }
                    }
                }
                // Model Exchange holds any finite state.
                assert!(Simulation::from_state(cfg.clone(), 0.0, forged, RunKind::TimeSet).is_ok());
            }
        }
        // Force mode, the drift of RK4: no limits, the state restores.
        let mut force = Config {
            mode: MotionMode::Force,
            delta_start: 0.003,
            max_step: 0.03,
            ..Config::default()
        };
        force.control.enabled = false;
        force.control.sensor.ts = 0.03;
        force.control.ts = 0.03;
        force.params.film.yeoh[0] *= 1.7;
        force.params.film.lambda_p = 4.4;
        force.params.qlv.c1 = 0.4;
        force.params.qlv.nu = [0.0, 0.0];
        let drive = |t: f64| Inputs {
            f_ext: InputPoly::held(t, 1.4 * (7.0 * t).cos()),
            v_cmd: [
                if (t / 0.4).fract() < 0.5 {
                    3000.0
                } else {
                    500.0
                },
                0.0,
            ],
            ..Default::default()
        };
        let mut sim = Simulation::new(force.clone(), 0.0, &drive(0.0)).unwrap();
        for k in 0..12_401 {
            let t = k as f64 * 0.03;
            sim.do_step(t + 0.03, &drive(t)).unwrap();
        }
        let saved = sim.saved_state();
        assert!(
            sim.plant
                .qlv_state_beyond(saved.plant.h, saved.plant.delta)
                .is_some(),
            "the drift: {:?}",
            saved.plant.h
        );
        assert!(Simulation::from_state(force, 0.0, saved, kind).is_ok());
    }
}
