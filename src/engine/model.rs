//! One FMU instance without its FMI face: the values by value reference and their checks, the
//! experiment, the run, and its Model Exchange form. Every method returns a typed
//! [`CoreError`]; a face words it once and maps it to its status.

use super::config::validate;
use super::error::{CoreError, StepError, ValueError};
use super::table::{check_step, table_model, Table};
use super::values::{
    inputs_of, output_not_finite, write_finite_step_outputs, write_outputs, write_step_outputs,
    write_stopped_step_outputs, Value, Values, REAL_OUTPUTS,
};
use crate::control::PassedOver;
use crate::model::{Forces, StrokeError};
use crate::sim::{
    self, EventResult, Inputs, MeInputs, MotionMode, Simulation, StartError, StepStop,
    N_EVENT_INDICATORS, N_STATES,
};
use crate::variables::{self as vars, vr, BaseType, Causality, N_VARS};

/// The plant's variable table.
const PLANT: Table = Table {
    by_vr: vars::by_vr,
    index_of: vars::index_of,
};
use std::ffi::CString;

/// The interface an instance serves, fixed when it is created.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    /// The other interface.
    pub fn other(self) -> Interface {
        match self {
            Interface::CoSimulation => Interface::ModelExchange,
            Interface::ModelExchange => Interface::CoSimulation,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// Which variables may be set now, as the face's state machine decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Before the end of initialization: every parameter but constants, and the inputs.
    Configuring,
    /// A running simulation at a communication point or in event mode: inputs and tunable
    /// parameters.
    Running,
    /// Model Exchange continuous-time mode: continuous inputs only.
    ContinuousTime,
}

/// The real inputs whose derivatives are used over a step (Co-Simulation).
pub(super) const INTERPOLATED_INPUTS: [u32; 3] = [vr::DELTA_IN, vr::DELTA_DOT_IN, vr::F_EXT_IN];

/// The continuous inputs of the Model Exchange right-hand side, in [`MeInputs`] order.
const ME_INPUTS: [u32; 5] = [
    vr::V1_IN,
    vr::V2_IN,
    vr::DELTA_IN,
    vr::DELTA_DOT_IN,
    vr::F_EXT_IN,
];

/// Longest single step, in internal substeps: bounds the time one step can take.
const MAX_SUBSTEPS_PER_CALL: f64 = 1e8;
/// The longest list of value references [`Model::get_reals_fast`] reads in one pass over the
/// references (an importer's loop reads a few outputs; a longer list takes two passes).
const FAST_READ: usize = 8;

/// A step that ended the run with a Discard: early, because the stroke was left, or at its
/// end, because an output there is not finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeStop {
    /// The step [t, end] that was asked for.
    pub t: f64,
    pub end: f64,
    /// Where the run stopped: every result up to here is valid.
    pub time: f64,
    pub cause: StopCause,
}

/// Why a step ended the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopCause {
    /// The stroke or the mechanism's range was left, or the plant state became NaN or
    /// infinite.
    Stroke(StrokeError),
    /// The step reached its end with a finite plant state, but output `name` is not finite
    /// there (`value`): the inputs or parameters are beyond what the model can evaluate (an
    /// overflow of `m delta_ddot` in F_int, eq 14, found by fuzzing). It keeps its last value.
    OutputNotFinite { name: &'static str, value: f64 },
    /// The controller passed the events due at the stop over: a sample or estimate would not
    /// have been finite.
    PassedOver(PassedOver),
}

impl StrokeStop {
    /// Where the run stopped, for a face's message: "at t = .. s, inside the step [.., ..] s",
    /// or, when the step reached its end, "at the end of the step [.., ..] s".
    pub fn place(&self) -> String {
        match self.cause {
            StopCause::OutputNotFinite { .. } => {
                format!("at the end of the step [{}, {}] s", self.t, self.end)
            }
            _ => format!(
                "at t = {} s, inside the step [{}, {}] s",
                self.time, self.t, self.end
            ),
        }
    }
}

impl std::fmt::Display for StopCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopCause::Stroke(e) => e.fmt(f),
            StopCause::PassedOver(e) => e.fmt(f),
            StopCause::OutputNotFinite { name, value } => write!(
                f,
                "{name} = {value} is not finite there (it keeps its last value, and the other \
                 outputs are those of the end): the inputs or parameters are beyond what the \
                 model can evaluate"
            ),
        }
    }
}

/// The outcome of a Model Exchange event update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub terminate: Option<StopCause>,
    pub next_event_time: Option<f64>,
}

/// The inputs that a configuration may leave unused, for [`Notice::IgnoredInput`].
const WATCHED_INPUTS: [u32; 6] = [
    vr::V1_IN,
    vr::V2_IN,
    vr::DELTA_IN,
    vr::DELTA_DOT_IN,
    vr::F_EXT_IN,
    vr::F_REF_IN,
];

/// Something the user should be told once per run (a warning, not an error).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Notice {
    /// An input was set that the configuration does not use; `why` names the setting.
    IgnoredInput {
        name: &'static str,
        why: &'static str,
    },
    /// A voltage command was clamped to [0, V_max] (`controller`: the controller's command
    /// saturated; else the open-loop input was outside the range).
    Clamped {
        film: usize,
        command: f64,
        v_max: f64,
        t: f64,
        controller: bool,
    },
}

impl std::fmt::Display for Notice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Notice::IgnoredInput { name, why } => write!(
                f,
                "{name} is set but not used: {why} (told once per run)"
            ),
            Notice::Clamped {
                film,
                command,
                v_max,
                t,
                controller: true,
            } => write!(
                f,
                "at t = {t} s the controller's command for film {} ({command} V) saturates at [0, V_max = {v_max}] V; V{}_saturated reports each period (told once per run)",
                film + 1,
                film + 1
            ),
            Notice::Clamped {
                film,
                command,
                v_max,
                t,
                controller: false,
            } => write!(
                f,
                "at t = {t} s V{}_in = {command} V is clamped to [0, V_max = {v_max}] V (told once per run)",
                film + 1
            ),
        }
    }
}

/// An FMU instance, protocol-neutral. `Clone` is its FMU state.
#[derive(Clone, Debug)]
pub struct Model {
    pub(super) interface: Interface,
    pub(super) values: Values,
    /// First and second time derivatives of the inputs for the next step, by table index.
    pub(super) derivs: [[f64; 2]; N_VARS],
    pub(super) start_time: f64,
    /// The stop time of the experiment, when the importer defined one: no step may pass it.
    pub(super) stop_time: Option<f64>,
    pub(super) sim: Option<Simulation>,
    /// The values changed since the run was last built (initialization): rebuild on read.
    pub(super) dirty: bool,
    /// The run ended at the stroke (Co-Simulation Discard, Model Exchange terminate).
    pub(super) failed: bool,
    /// Notices already given in this run: bit k for WATCHED_INPUTS[k], bits 8 and 9 for the
    /// clamping of film 1 and 2.
    pub(super) told: u16,
}

impl Model {
    pub fn new(interface: Interface) -> Self {
        Model {
            interface,
            values: Values::start(),
            derivs: [[0.0; 2]; N_VARS],
            start_time: 0.0,
            stop_time: None,
            sim: None,
            dirty: true,
            failed: false,
            told: 0,
        }
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    fn model_exchange(&self) -> bool {
        self.interface == Interface::ModelExchange
    }

    /// Back to the state right after instantiation.
    pub fn reset(&mut self) {
        *self = Model::new(self.interface);
    }

    /// The label prefixed to log messages (the `label` parameter).
    pub fn label(&self) -> &CString {
        &self.values.strings[vars::index_of(vr::LABEL).unwrap_or(0)]
    }

    /// The values (for the getters of a face).
    pub fn values(&self) -> &Values {
        &self.values
    }

    pub fn run(&self) -> Option<&Simulation> {
        self.sim.as_ref()
    }

    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    pub fn enter_initialization(&mut self) {
        self.dirty = true;
    }

    /// Builds the run from the current values at the start time.
    fn build_simulation(&self) -> Result<Simulation, CoreError> {
        let cfg = self.values.config();
        validate(&cfg)?;
        let inputs = self.inputs(self.start_time);
        let sim = Simulation::new(cfg, self.start_time, &inputs)?;
        // A run starts with finite outputs: a state saved in it then restores (its outputs
        // are checked there), and no step begins from values that are already infinite.
        let o = if self.model_exchange() {
            sim.me_outputs(&inputs)
        } else {
            sim.outputs(&inputs)
        };
        if let Some((v, value)) = REAL_OUTPUTS
            .iter()
            .map(|(v, get)| (*v, get(&o)))
            .find(|(_, x)| !x.is_finite())
        {
            return Err(StartError::OutputNotFinite {
                name: vars::by_vr(v).map_or("?", |x| x.name),
                value,
                t: self.start_time,
            }
            .into());
        }
        Ok(sim)
    }

    /// Ends initialization: the run starts. On an error the values stay as they are, to be
    /// corrected.
    pub fn exit_initialization(&mut self) -> Result<(), CoreError> {
        self.sim = Some(self.build_simulation()?);
        self.dirty = false;
        self.told = 0;
        self.write_outputs();
        self.clear_derivatives();
        Ok(())
    }

    /// Why input `v` is unused by the configuration, if it is.
    fn unused_because(&self, v: u32) -> Option<&'static str> {
        let b = |v| self.values.bool(v);
        let mode = self.values.int(vr::MOTION_MODE);
        match v {
            vr::V1_IN | vr::V2_IN if b(vr::CONTROLLER_ENABLED) => {
                Some("controller.enabled = true, so the embedded controller commands the drivers")
            }
            vr::DELTA_IN | vr::DELTA_DOT_IN if mode != MotionMode::Position as i32 => {
                Some("motion.mode is not position")
            }
            vr::F_EXT_IN if mode != MotionMode::Force as i32 => Some("motion.mode is not force"),
            vr::F_REF_IN if !b(vr::REFERENCE_USE_INPUT) => {
                Some("reference.use_input = false, so the triangle reference is used")
            }
            _ => None,
        }
    }

    /// The notices not yet given in this run: inputs set (away from their start values) that
    /// the configuration ignores, and commands clamped to [0, V_max]. Each is returned once.
    pub fn take_notices(&mut self, set: &[u32]) -> Vec<Notice> {
        let mut out = vec![];
        if self.sim.is_none() {
            return out;
        }
        for (k, &v) in WATCHED_INPUTS.iter().enumerate() {
            let bit = 1u16 << k;
            if self.told & bit != 0 {
                continue;
            }
            let i = vars::index_of(v).unwrap_or(0);
            let start = match vars::VARIABLES[i].kind {
                crate::variables::Kind::Real { start, .. } => start.unwrap_or(0.0),
                _ => 0.0,
            };
            let touched = set.contains(&v) || self.values.reals[i] != start;
            if let (true, Some(why)) = (touched, self.unused_because(v)) {
                self.told |= bit;
                out.push(Notice::IgnoredInput {
                    name: vars::VARIABLES[i].name,
                    why,
                });
            }
        }
        out
    }

    /// The clamping notice, checked after a step or an event (no allocation when there is
    /// nothing new).
    fn clamp_notice(&mut self) -> Option<Notice> {
        let sim = self.sim.as_ref()?;
        let controller = sim.cfg.control.enabled;
        let v_max = sim.cfg.params.v_max;
        for film in 0..2 {
            let bit = 1u16 << (8 + film);
            if self.told & bit != 0 {
                continue;
            }
            let (clamped, command) = if controller {
                let st = &sim.control().state;
                (st.saturated[film], st.v_cmd[film])
            } else {
                let u = self.values.real([vr::V1_IN, vr::V2_IN][film]);
                (!(0.0..=v_max).contains(&u), u)
            };
            if clamped {
                self.told |= bit;
                return Some(Notice::Clamped {
                    film,
                    command,
                    v_max,
                    t: sim.time(),
                    controller,
                });
            }
        }
        None
    }

    /// The clamping notices after a step or an event (the common case, both already told
    /// or neither film clamped, inline).
    #[inline]
    pub fn take_clamp_notices(&mut self) -> Option<[Option<Notice>; 2]> {
        if !self.clamp_news() {
            return None;
        }
        let first = self.clamp_notice()?;
        Some([Some(first), self.clamp_notice()])
    }

    /// Whether `clamp_notice` has a notice to give: a film not yet told whose
    /// command is clamped (the same test, without building the notice).
    #[inline(always)]
    pub fn clamp_news(&self) -> bool {
        let Some(sim) = self.sim.as_ref() else {
            return false;
        };
        const V_IN: [usize; 2] = [vars::index_const(vr::V1_IN), vars::index_const(vr::V2_IN)];
        let v_max = sim.cfg.params.v_max;
        (0..2).any(|film| {
            self.told & (1u16 << (8 + film)) == 0
                && if sim.cfg.control.enabled {
                    sim.control().state.saturated[film]
                } else {
                    let u = self.values.reals.get(V_IN[film]).copied();
                    u.is_some_and(|u| !(0.0..=v_max).contains(&u))
                }
        })
    }

    /// Before values are read: in initialization the run is rebuilt from changed values; in
    /// Model Exchange the outputs follow the time, states and inputs.
    fn refresh(&mut self, phase: Phase) -> Result<(), CoreError> {
        if !self.ensure_run(phase)? && self.model_exchange() && self.sim.is_some() {
            self.write_outputs();
            // The importer may set any finite states, and what they give may overflow (a
            // voltage of 1e160 V in F_em = k_em x V^2, eq 2): no value of the run is read
            // that is not finite.
            if let Some((name, value)) = output_not_finite(&self.values) {
                return Err(CoreError::NotFiniteAt { name, value });
            }
        }
        Ok(())
    }

    /// In initialization, rebuilds the run from changed values (and its outputs); true if it
    /// did.
    fn ensure_run(&mut self, phase: Phase) -> Result<bool, CoreError> {
        if self.dirty && phase == Phase::Configuring {
            self.sim = Some(self.build_simulation()?);
            self.dirty = false;
            self.write_outputs();
            return Ok(true);
        }
        Ok(false)
    }

    /// The inputs over a step starting at `t`.
    fn inputs(&self, t: f64) -> Inputs {
        inputs_of(&self.values, &self.derivs, t)
    }

    fn clear_derivatives(&mut self) {
        // Their table indices, constants.
        const INDEX: [usize; INTERPOLATED_INPUTS.len()] = [
            vars::index_const(INTERPOLATED_INPUTS[0]),
            vars::index_const(INTERPOLATED_INPUTS[1]),
            vars::index_const(INTERPOLATED_INPUTS[2]),
        ];
        for i in INDEX {
            self.derivs[i] = [0.0; 2];
        }
    }

    fn write_outputs(&mut self) {
        let me = self.model_exchange();
        write_outputs(&mut self.values, &self.derivs, self.sim.as_ref(), me);
    }

    /// Checks that every value reference names a variable of type `ty`.
    pub fn resolve(vrs: &[u32], ty: BaseType) -> Result<(), ValueError> {
        PLANT.resolve(vrs, ty)
    }

    /// Writes the state and derivative locals (read on demand: no step pays for them).
    fn write_states(&mut self) {
        let Some(sim) = &self.sim else { return };
        let inputs = self.inputs(sim.time());
        let x = sim.me_states();
        let der = sim.me_derivatives(&inputs).unwrap_or([f64::NAN; N_STATES]);
        for k in 0..N_STATES {
            self.values.set_real(vr::STATE_FIRST + k as u32, x[k]);
            self.values.set_real(vr::DER_FIRST + k as u32, der[k]);
        }
    }

    /// Input derivatives of one order (Co-Simulation). Returns the names of the inputs whose
    /// derivatives are ignored (sampled voltage commands), for a warning.
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Vec<&'static str>, CoreError> {
        Self::resolve(vrs, BaseType::Real)?;
        // Every element is checked before any is written: on an error nothing changes.
        let mut ignored = vec![];
        for ((&v, &x), &order) in vrs.iter().zip(values).zip(orders) {
            if !(1..=2).contains(&order) {
                return Err(ValueError::Order {
                    order,
                    supported: "1 or 2",
                }
                .into());
            }
            let var = vars::by_vr(v).ok_or(ValueError::UnknownVr(v))?;
            if var.causality != Causality::Input {
                return Err(ValueError::NotAnInput(var.name).into());
            }
            if !x.is_finite() {
                return Err(ValueError::DerivativeNotFinite {
                    name: var.name,
                    value: x,
                }
                .into());
            }
            if !INTERPOLATED_INPUTS.contains(&v) && !ignored.contains(&var.name) {
                ignored.push(var.name);
            }
        }
        for ((&v, &x), &order) in vrs.iter().zip(values).zip(orders) {
            if INTERPOLATED_INPUTS.contains(&v) {
                let i = vars::index_of(v).unwrap_or(0);
                self.derivs[i][order as usize - 1] = x;
            }
        }
        Ok(ignored)
    }

    /// First derivatives of Real outputs (Co-Simulation), `orders[k]` the order asked of
    /// `vrs[k]`: continuous outputs answer their rate, sampled ones 0. The rates are
    /// evaluated once; the references, the orders and the rates are all checked before
    /// anything is written.
    pub fn output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Result<(), CoreError> {
        Self::resolve(vrs, BaseType::Real)?;
        if let Some(&order) = orders.iter().find(|&&o| o != 1) {
            return Err(ValueError::Order {
                order,
                supported: "maxOutputDerivativeOrder = 1",
            }
            .into());
        }
        let sim = self.sim.as_ref().ok_or(CoreError::NoRun)?;
        let d = sim.output_derivatives(&self.inputs(sim.time()));
        let name = |v: u32| vars::by_vr(v).map_or("?", |v| v.name);
        let rate = |v: u32| {
            REAL_OUTPUTS
                .iter()
                .find(|(w, _)| *w == v)
                .map(|(_, get)| get(&d))
                .ok_or_else(|| CoreError::from(ValueError::NotAnOutput(name(v))))
        };
        // Every reference an output and every rate finite before anything is written: absurd
        // but finite parameters or input derivatives can overflow a rate (RateNotFinite).
        for &v in vrs {
            let value = rate(v)?;
            if !value.is_finite() {
                return Err(CoreError::RateNotFinite {
                    name: name(v),
                    value,
                    t: sim.time(),
                });
            }
        }
        for (o, &v) in out.iter_mut().zip(vrs) {
            *o = rate(v)?;
        }
        Ok(())
    }

    /// One communication step [t, t + h] (Co-Simulation). `Ok(Some(stop))` when the run
    /// stopped at the stroke inside it; the run has then ended.
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Option<StrokeStop>, CoreError> {
        let sim = self.sim.as_mut().ok_or(CoreError::NoRun)?;
        let now = sim.time();
        check_step(t, h, now, self.stop_time)?;
        if sim.beyond_substeps(t + h, MAX_SUBSTEPS_PER_CALL) {
            return Err(StepError::TooLong {
                h,
                max_substeps: MAX_SUBSTEPS_PER_CALL,
            }
            .into());
        }
        let inputs = inputs_of(&self.values, &self.derivs, now);
        let result = sim.step_to(t + h, &inputs);
        // The outputs at the end of the step, from the inputs the step integrated. Each
        // output that is finite is written; one that is not (an overflow of absurd inputs or
        // parameters, such as an infinite acceleration (F_ext_in - F_act) / m, or m delta_ddot
        // in F_int) keeps its last value: none of the run's results is ever infinite, and a
        // state saved there restores. A completed step with such an output ends the run.
        match &result {
            Ok(forces) => {
                if !write_step_outputs(&mut self.values, sim, &inputs, *forces) {
                    return Ok(self.output_stop(t, h, &inputs, *forces));
                }
            }
            Err(_) => write_stopped_step_outputs(&mut self.values, sim, &inputs),
        }
        self.clear_derivatives();
        match result {
            Ok(_) => Ok(None),
            Err(StepStop::Stroke(e)) => {
                self.failed = true;
                Ok(Some(StrokeStop {
                    t,
                    end: t + h,
                    time: e.time,
                    cause: StopCause::Stroke(e.cause),
                }))
            }
            Err(StepStop::PassedOver { time, cause }) => {
                self.failed = true;
                Ok(Some(StrokeStop {
                    t,
                    end: t + h,
                    time,
                    cause: StopCause::PassedOver(cause),
                }))
            }
            Err(StepStop::SubstepBound { time, max }) => Err(StepError::SubstepBound {
                t,
                end: t + h,
                time,
                max,
            }
            .into()),
        }
    }

    /// A completed step whose outputs are not all finite ([`write_step_outputs`]): each
    /// finite output is written, one that is not keeps its last value, and the run ends
    /// there, naming the first that is not.
    #[cold]
    #[inline(never)]
    fn output_stop(
        &mut self,
        t: f64,
        h: f64,
        inputs: &Inputs,
        forces: Option<Forces<f64>>,
    ) -> Option<StrokeStop> {
        let sim = self.sim.as_ref()?;
        let written = write_finite_step_outputs(&mut self.values, sim, inputs, forces);
        let time = sim.time();
        self.clear_derivatives();
        let (name, value) = written.err()?;
        self.failed = true;
        Some(StrokeStop {
            t,
            end: t + h,
            time,
            cause: StopCause::OutputNotFinite { name, value },
        })
    }

    /// The fast path of a face's Real read: when nothing is stale (Co-Simulation, or the run already
    /// built) and every value reference names a Real variable other than the state and
    /// derivative locals, reads them into `out` and returns true, one table look-up per value;
    /// else returns false and writes nothing (the general path then checks, refreshes and
    /// reads: [`super::table::TableModel::get`]). The values are those the general path reads.
    #[inline]
    pub fn get_reals_fast(&self, vrs: &[u32], out: &mut [f64], phase: Phase) -> bool {
        if (self.dirty && phase == Phase::Configuring) || self.model_exchange() {
            return false;
        }
        // An importer's loop reads a few values: each value reference is looked up once, its
        // table index kept, and the values read from the kept indices once all are known.
        if vrs.len() > FAST_READ {
            return self.get_reals_fast_long(vrs, out);
        }
        let mut index = [0u16; FAST_READ];
        for (k, &v) in index.iter_mut().zip(vrs) {
            match vars::plain_real_index(v) {
                Some(i) => *k = i as u16,
                None => return false,
            }
        }
        for (o, &i) in out.iter_mut().zip(&index) {
            *o = self.values.reals[usize::from(i)];
        }
        true
    }

    /// [`Self::get_reals_fast`] for a list longer than [`FAST_READ`]: all value references
    /// checked, then read.
    #[inline(never)]
    fn get_reals_fast_long(&self, vrs: &[u32], out: &mut [f64]) -> bool {
        if !vrs.iter().all(|&v| vars::plain_real_index(v).is_some()) {
            return false;
        }
        for (o, &v) in out.iter_mut().zip(vrs) {
            *o = vars::plain_real_index(v).map_or(f64::NAN, |i| self.values.reals[i]);
        }
        true
    }

    /// The run ended at the stroke.
    pub fn failed(&self) -> bool {
        self.failed
    }

    /// The time up to which results are valid.
    pub fn time(&self) -> f64 {
        self.sim.as_ref().map_or(self.start_time, |s| s.time())
    }

    // ---- Model Exchange ----

    fn run_mut(&mut self) -> Result<&mut Simulation, CoreError> {
        self.sim.as_mut().ok_or(CoreError::NoRun)
    }

    fn check_len(what: &'static str, given: usize, expected: usize) -> Result<(), CoreError> {
        if given == expected {
            Ok(())
        } else {
            Err(CoreError::Length {
                what,
                given,
                expected,
            })
        }
    }

    /// The time of the integrator (set time, Model Exchange): finite, and not before the start time.
    pub fn set_time(&mut self, t: f64) -> Result<(), CoreError> {
        let start = self.start_time;
        let sim = self.run_mut()?;
        if !t.is_finite() || t < start {
            return Err(CoreError::TimeValue { t, start });
        }
        sim.set_me_time(t);
        Ok(())
    }

    /// The continuous states into `out` (length [`N_STATES`]).
    pub fn continuous_states(&mut self, out: &mut [f64], phase: Phase) -> Result<(), CoreError> {
        Self::check_len("x", out.len(), N_STATES)?;
        self.ensure_run(phase)?;
        let sim = self.sim.as_ref().ok_or(CoreError::NoRun)?;
        out.copy_from_slice(&sim.me_states());
        Ok(())
    }

    /// Sets the continuous states, all finite, else nothing changes.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), CoreError> {
        Self::check_len("x", x.len(), N_STATES)?;
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NotFiniteState {
                what: "x",
                index,
                value,
            });
        }
        let mut s = [0.0; N_STATES];
        s.copy_from_slice(x);
        self.run_mut()?.set_me_states(&s);
        Ok(())
    }

    /// The state derivatives into `out`; an Evaluation error where the mechanism cannot be
    /// evaluated (beyond its range).
    pub fn derivatives(&self, out: &mut [f64]) -> Result<(), CoreError> {
        Self::check_len("derivatives", out.len(), N_STATES)?;
        let sim = self.sim.as_ref().ok_or(CoreError::NoRun)?;
        let der = sim
            .me_derivatives(&self.inputs(sim.time()))
            .map_err(CoreError::Evaluation)?;
        // One test for the eight.
        let z = crate::math::zero_if_finite;
        let [a, b, c, d, e, f, g, h] = der;
        if (((z(a) + z(b)) + (z(c) + z(d))) + ((z(e) + z(f)) + (z(g) + z(h)))).is_nan() {
            return Err(derivative_not_finite(&der));
        }
        out.copy_from_slice(&der);
        Ok(())
    }

    /// The event indicators d - delta and d + delta into `out`.
    pub fn event_indicators(&mut self, out: &mut [f64], phase: Phase) -> Result<(), CoreError> {
        Self::check_len("eventIndicators", out.len(), N_EVENT_INDICATORS)?;
        self.ensure_run(phase)?;
        let sim = self.sim.as_ref().ok_or(CoreError::NoRun)?;
        out.copy_from_slice(&sim.me_event_indicators(&self.inputs(sim.time())));
        Ok(())
    }

    /// The nominal values of the states into `out`.
    pub fn nominals(&self, out: &mut [f64]) -> Result<(), CoreError> {
        Self::check_len("x_nominal", out.len(), N_STATES)?;
        let cfg = self.values.config();
        out.copy_from_slice(&sim::nominals(cfg.params.v_max, cfg.params.d));
        Ok(())
    }

    /// Event mode: the stroke check, then the samples and ticks due now.
    pub fn event_update(&mut self) -> Result<EventInfo, CoreError> {
        let t = self.time();
        let inputs = self.inputs(t);
        let result = self.run_mut()?.me_event_update(&inputs);
        if let EventResult::MissedEvent { event } = result {
            return Err(CoreError::MissedEvent { event, t });
        }
        self.write_outputs();
        Ok(match result {
            EventResult::StrokeLeft(cause) => {
                self.failed = true;
                EventInfo {
                    terminate: Some(StopCause::Stroke(cause)),
                    next_event_time: None,
                }
            }
            EventResult::PassedOver(cause) => {
                self.failed = true;
                EventInfo {
                    terminate: Some(StopCause::PassedOver(cause)),
                    next_event_time: None,
                }
            }
            EventResult::Continue { next } => EventInfo {
                terminate: None,
                next_event_time: Some(next),
            },
            EventResult::MissedEvent { .. } => unreachable!("returned above"),
        })
    }

    /// Model Exchange: the time event that the integrator's time has passed without an
    /// event update at it, if any.
    pub fn passed_event(&self) -> Option<f64> {
        self.sim.as_ref().and_then(|s| s.me_passed_event())
    }

    /// The next time event (sample or tick) after the current time.
    pub fn next_event_time(&self) -> Option<f64> {
        self.sim.as_ref().map(|s| s.me_next_event())
    }

    /// Directional derivative (Model Exchange): `dv_unknown = J dv_known` for unknowns among
    /// the derivatives and outputs, knowns among the states and the continuous inputs; exact,
    /// by forward-mode dual numbers through the right-hand side.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
        phase: Phase,
    ) -> Result<(), CoreError> {
        Self::resolve(unknowns, BaseType::Real)?;
        Self::resolve(knowns, BaseType::Real)?;
        self.ensure_run(phase)?;
        let sim = self.sim.as_ref().ok_or(CoreError::NoRun)?;
        let mut dx = [0.0; N_STATES];
        let mut du = [0.0; 5];
        let mut df_ref_in = 0.0;
        for (&v, &s) in knowns.iter().zip(dv_known) {
            if !s.is_finite() {
                let name = vars::by_vr(v).map_or("?", |v| v.name);
                return Err(ValueError::DerivativeNotFinite { name, value: s }.into());
            }
            if let Some(k) = state_index(v, vr::STATE_FIRST) {
                dx[k] += s;
            } else if let Some(k) = ME_INPUTS.iter().position(|&w| w == v) {
                du[k] += s;
            } else if v == vr::F_REF_IN {
                df_ref_in += s;
            } else {
                let name = vars::by_vr(v).map_or("?", |v| v.name);
                return Err(ValueError::NotAnInput(name).into());
            }
        }
        let seeds = MeInputs {
            v_in: [du[0], du[1]],
            delta_in: du[2],
            delta_dot_in: du[3],
            f_ext: du[4],
        };
        let e = sim
            .me_directional(&self.inputs(sim.time()), &dx, &seeds)
            .map_err(CoreError::Evaluation)?;
        let c = &e.out;
        let use_input = self.values.config().control.reference_from_input;
        for (o, &v) in dv_unknown.iter_mut().zip(unknowns) {
            *o = if let Some(k) = state_index(v, vr::DER_FIRST) {
                e.der[k].d
            } else {
                match v {
                    vr::DELTA => c.delta.d,
                    vr::DELTA_DOT => c.delta_dot.d,
                    vr::DELTA_DDOT => c.delta_ddot.d,
                    vr::F_INT => c.f_int.d,
                    vr::F_ACT => c.f_act.d,
                    vr::F_S => c.f_s.d,
                    vr::V1 => c.v[0].d,
                    vr::V2 => c.v[1].d,
                    vr::F_EM1 => c.f_em[0].d,
                    vr::F_EM2 => c.f_em[1].d,
                    vr::F_VE1 => c.f_ve[0].d,
                    vr::F_VE2 => c.f_ve[1].d,
                    vr::F_DIST => c.f_dist.d,
                    vr::F_REF if use_input => df_ref_in,
                    _ => {
                        let var = vars::by_vr(v).expect("resolved");
                        if var.causality == Causality::Output {
                            // Sampled outputs and the time-given reference: constant in the
                            // states and inputs.
                            0.0
                        } else {
                            return Err(ValueError::NotAnOutput(var.name).into());
                        }
                    }
                }
            };
        }
        Ok(())
    }
}

/// The position of `v` in the block of [`N_STATES`] value references starting at `first`.
fn state_index(v: u32, first: u32) -> Option<usize> {
    (first..first + N_STATES as u32)
        .contains(&v)
        .then(|| (v - first) as usize)
}

/// A continuous state or a state derivative (read on demand).
fn is_state_or_derivative(v: u32) -> bool {
    state_index(v, vr::STATE_FIRST).is_some() || state_index(v, vr::DER_FIRST).is_some()
}

table_model! {
    Model, PLANT;

    #[inline]
    fn before_read(&mut self, vrs: &[u32], ty: BaseType, phase: Phase) -> Result<(), CoreError> {
        // The run is up to date, and a Co-Simulation step wrote the outputs: nothing to do.
        let stale = (self.dirty && phase == Phase::Configuring) || self.model_exchange();
        if stale {
            self.refresh(phase)?;
        }
        if ty == BaseType::Real && vrs.iter().any(|&v| is_state_or_derivative(v)) {
            self.write_states();
        }
        Ok(())
    }

    fn before_write(&mut self, vr: u32, index: usize, value: Value) {
        // The one tunable parameter reaches the running simulation at once.
        if let (vr::CONTROLLER_G, Value::Real(g), Some(sim)) = (vr, value, self.sim.as_mut()) {
            sim.set_gain(g);
        }
        // A new value starts a new polynomial: derivatives must be given again.
        if let Value::Real(_) = value {
            self.derivs[index] = [0.0; 2];
        }
    }
}

/// The first state derivative of `der` that is not finite, as the error that names it.
#[cold]
#[inline(never)]
fn derivative_not_finite(der: &[f64; N_STATES]) -> CoreError {
    let k = der.iter().position(|d| !d.is_finite()).unwrap_or(0);
    CoreError::NotFiniteAt {
        name: vars::by_vr(vr::DER_FIRST + k as u32).map_or("?", |x| x.name),
        value: der[k],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::table::TableModel;

    /// The fast path of a face's Real read takes the plain Real variables of a running Co-Simulation and
    /// reads what the general path reads; it leaves everything else to the general path: a
    /// state local, an unknown or non-Real value reference, a stale run, Model Exchange.
    #[test]
    fn the_fast_read_takes_plain_reals_only() {
        let mut m = Model::new(Interface::CoSimulation);
        m.setup_experiment(0.0, None).unwrap();
        m.enter_initialization();
        let vrs = [
            vr::DELTA,
            vr::F_INT,
            vr::F_ACT,
            vr::V1,
            vr::QLV_C2,
            vr::V1_IN,
        ];
        let mut out = [0.0; 6];
        // Configuring with values changed: the run must be rebuilt first.
        assert!(!m.get_reals_fast(&vrs, &mut out, Phase::Configuring));
        assert_eq!(out, [0.0; 6]);
        m.exit_initialization().unwrap();
        m.do_step(0.0, 0.25).unwrap();
        assert!(m.get_reals_fast(&vrs, &mut out, Phase::Running));
        let mut general = [0.0; 6];
        m.get(
            &vrs,
            &mut general,
            BaseType::Real,
            Phase::Running,
            |v, i| v.reals[i],
        )
        .unwrap();
        assert_eq!(out.map(f64::to_bits), general.map(f64::to_bits));
        assert!(out[0] != 0.0 && out[1] != 0.0);
        // A list longer than FAST_READ (two passes) reads the same values.
        let long: Vec<u32> = vrs.iter().chain(&vrs).copied().collect();
        let mut out_long = [0.0; 12];
        assert!(m.get_reals_fast(&long, &mut out_long, Phase::Running));
        assert_eq!(out_long[..6], out[..]);
        assert_eq!(out_long[6..], out[..]);
        // A value reference off the fast path anywhere in the list: nothing is written, not
        // even the values before it (short and long lists).
        for other in [vr::STATE_FIRST, vr::DER_FIRST + 3, vr::MOTION_MODE, 60_000] {
            let mut one = [7.0];
            let mut two = [7.0; 2];
            assert!(!m.get_reals_fast(&[vr::DELTA, other], &mut two, Phase::Running));
            assert_eq!(two, [7.0; 2]);
            assert!(!m.get_reals_fast(&[other], &mut one, Phase::Running));
            assert_eq!(one, [7.0]);
            let mut long = long.clone();
            long[10] = other;
            let mut out_long = [7.0; 12];
            assert!(!m.get_reals_fast(&long, &mut out_long, Phase::Running));
            assert_eq!(out_long, [7.0; 12]);
        }
        let mut me = Model::new(Interface::ModelExchange);
        me.setup_experiment(0.0, None).unwrap();
        me.enter_initialization();
        me.exit_initialization().unwrap();
        assert!(!me.get_reals_fast(&vrs, &mut out, Phase::Running));
    }

    /// A step that stops at the stroke after it began, at a state whose outputs overflow
    /// (position mode, m = 1e10 kg, an imposed acceleration ramp of 1e308 m/s^3: F_int =
    /// m delta_ddot = inf at the stop), writes no output that is not finite: each keeps its
    /// last value, so that the saved state restores and the run's outputs stay finite.
    #[test]
    fn a_stop_past_the_start_writes_only_finite_outputs() {
        use crate::engine::saved::Saved;
        let mut m = Model::new(Interface::CoSimulation);
        m.setup_experiment(0.0, None).unwrap();
        m.enter_initialization();
        let reals = [
            (vr::MOTION_MODE, None),
            (vr::M, Some(1e10)),
            (vr::DELTA_IN, Some(0.019)),
        ];
        for (v, x) in reals {
            match x {
                Some(x) => m.set(&[v], |_| Value::Real(x), BaseType::Real, Phase::Configuring),
                None => m.set(
                    &[v],
                    |_| Value::Int(2),
                    BaseType::Integer,
                    Phase::Configuring,
                ),
            }
            .unwrap();
        }
        m.exit_initialization().unwrap();
        m.do_step(0.0, 1e-3).unwrap();
        let before: Vec<f64> = REAL_OUTPUTS
            .iter()
            .map(|(v, _)| m.values.real(*v))
            .collect();
        // delta_in leaves the stroke 1e-4 s into the step; delta_dot_in's acceleration grows
        // as 1e308 (t - t0) m/s^2, 1e304 there.
        m.set_input_derivatives(&[vr::DELTA_IN], &[1], &[10.0])
            .unwrap();
        m.set_input_derivatives(&[vr::DELTA_DOT_IN], &[2], &[1e308])
            .unwrap();
        let inputs = m.inputs(1e-3);
        let stop = m
            .do_step(1e-3, 1e-3)
            .unwrap()
            .expect("stopped at the stroke");
        assert!(stop.time > 1e-3 && stop.time < 1.2e-3, "{stop:?}");
        let sim = m.sim.as_ref().unwrap();
        let at_stop = sim.outputs(&inputs);
        assert!(!at_stop.f_int.is_finite(), "{at_stop:?}");
        for (k, (v, get)) in REAL_OUTPUTS.iter().enumerate() {
            let x = m.values.real(*v);
            let name = vars::by_vr(*v).unwrap().name;
            assert!(x.is_finite(), "{name} = {x}");
            if !get(&at_stop).is_finite() {
                assert_eq!(x, before[k], "{name} keeps its last value");
            }
        }
        assert!(Saved::of(&m, 3).into_model(Interface::CoSimulation).is_ok());
    }

    /// A step beyond its substep bound (an internal invariant, reached here by lowering the
    /// bound to 5 for a 10 ms step of ten substeps) is a step error of its own, the FMU's
    /// failure (fmi2Error at the face, not the stroke's Discard), naming the bound; the run
    /// stays at the end of its last substep, not ended, with the outputs valid there.
    #[test]
    fn a_step_beyond_its_substep_bound_is_an_error() {
        let mut m = Model::new(Interface::CoSimulation);
        m.setup_experiment(0.0, None).unwrap();
        m.enter_initialization();
        m.exit_initialization().unwrap();
        crate::sim::SUBSTEP_BOUND_FOR_TESTS.with(|b| b.set(Some(5.0)));
        let r = m.do_step(0.0, 0.01);
        crate::sim::SUBSTEP_BOUND_FOR_TESTS.with(|b| b.set(None));
        let e = r.expect_err("an error, not a stroke stop");
        assert_eq!(
            e,
            CoreError::Step(StepError::SubstepBound {
                t: 0.0,
                end: 0.01,
                time: 0.005,
                max: 5.0
            })
        );
        let text = e.to_string();
        assert!(
            text.contains("took more than its bound of 5 substeps")
                && text.contains("internal invariant")
                && text.contains("stopped at t = 0.005 s"),
            "{text}"
        );
        assert!(!m.failed());
        assert_eq!(m.time(), 0.005);
        let sim = m.sim.as_ref().unwrap();
        let o = sim.outputs(&m.inputs(0.005));
        assert_eq!(m.values.real(vr::F_INT), o.f_int);
        assert_eq!(m.values.real(vr::DELTA), o.delta);
    }
}
