//! One FMI 3.0 instance: the engine's [`Model`](crate::engine::model::Model) behind the
//! FMI 3.0 calling conventions: the call state, the logger, the FMI 3.0 variables (arrays,
//! `time`, event indicators) mapped to the engine's value references, and the mapping of
//! engine errors to a logged message and an fmi3Status. Safe Rust, apart from the one call of the importer's logger.

use super::states::{Func, State, CODED};
use super::types::{Fmi3InstanceEnvironment, LogMessageFn, Status};
use super::variables::{self as v3, Type3, Var3};
use crate::engine::values::{Value, Values};
use crate::engine::{CoreError, Interface, Phase};
use crate::face::{Boundary, Core, Face};
use crate::fmu_state::check::Entered;
use crate::fmu_state::Identity;
use crate::log::Category;
use crate::unit::{Kind, Unit};
use crate::variables::BaseType;
use std::ffi::{CStr, CString};

/// The FMI 3.0 face: its status mapping, state table and logger.
pub struct Fmi3;

impl Face for Fmi3 {
    crate::face_head!(
        Status,
        State,
        Func,
        Option<LogMessageFn>,
        Fmi3InstanceEnvironment
    );
    const STEPPING: State = State::StepMode;
    const IDENTITY: Identity = Identity::new("FMI 3.0", 2, 3);
    const CODED: &'static [State] = &CODED;
    const CO_SIMULATION: Entered<'static, State> = Entered {
        mine: &[
            State::Instantiated,
            State::InitializationMode,
            State::StepMode,
            State::Terminated,
        ],
        running: &[State::StepMode],
        // A run that ended at the stroke stays in Step Mode until fmi3Terminate.
        ended: &[State::StepMode, State::Terminated],
        only_ended: &[],
    };
    const INSTANCE: &'static str = "an FMI 3.0 ";
    const FMU_STATE: &'static str = "FMUState";

    fn token() -> &'static str {
        super::model_description::instantiation_token()
    }

    fn wrong_interface(f: Func, i: Interface) -> String {
        format!(
            "{} is not a function of FMI 3.0 {}, which this instance was instantiated for",
            f.name(),
            i.name()
        )
    }

    unsafe fn emit(
        logger: Option<LogMessageFn>,
        env: Fmi3InstanceEnvironment,
        name: &CStr,
        status: Status,
        category: &CStr,
        label: &[u8],
        msg: &str,
    ) {
        let Some(logger) = logger else { return };
        // Plain text (no printf format in FMI 3.0), with the instance name, which the FMI 3.0
        // logger does not get.
        let name = String::from_utf8_lossy(name.to_bytes());
        let msg_c = crate::ffi::log_text(label, &format!("{name}: {msg}"), false);
        // SAFETY: the importer's callback; both strings are valid and NUL-terminated for the
        // duration of the call.
        unsafe { logger(env, status, category.as_ptr(), msg_c.as_ptr()) }
    }
}

/// An FMI 3.0 instance.
pub struct Instance {
    core: Core<Fmi3>,
    model: Unit,
    /// Co-Simulation: the importer allows early return (fmi3InstantiateCoSimulation).
    early_return_allowed: bool,
}

crate::boundary_impl!(Instance, Fmi3);

/// What fmi3DoStep reports besides its status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    pub terminate: bool,
    /// The step ended before its end (only where the importer allows early return).
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// What fmi3UpdateDiscreteStates reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscreteUpdate {
    pub terminate: bool,
    pub next_event_time: Option<f64>,
}

impl Instance {
    pub fn new(
        name: CString,
        env: Fmi3InstanceEnvironment,
        logger: Option<LogMessageFn>,
        logging_on: bool,
        interface: Interface,
    ) -> Self {
        // The variable index is built here, once per process (a Once), so that no get or set
        // of a real-time loop is the first to touch it.
        let _ = v3::by_vr(0);
        Instance {
            core: Core::new(name, env, logger, logging_on, State::Instantiated),
            model: Unit::new(Kind::Plant, interface),
            early_return_allowed: false,
        }
    }

    /// Co-Simulation: the importer allows fmi3DoStep to return early.
    pub fn allow_early_return(&mut self, allowed: bool) {
        self.early_return_allowed = allowed;
    }

    pub fn values(&self) -> &Values {
        self.model.values()
    }

    /// fmi3EnterInitializationMode: the experiment, then initialization mode.
    pub fn enter_initialization_mode(&mut self, start: f64, stop: Option<f64>) -> Status {
        if let Err(e) = self.model.setup_experiment(start, stop) {
            return self.fail(Func::EnterInitializationMode, e);
        }
        Boundary::enter_initialization_mode(self)
    }

    /// Checks that every value reference of `vrs` is an FMI 3.0 variable of type `ty` and
    /// that they hold `n_values` values together; [`var`] then looks each up again (an index,
    /// so that a get or set keeps no list: nothing allocates on the step path).
    fn resolve(&self, f: Func, vrs: &[u32], ty: Type3, n_values: usize) -> Result<(), Status> {
        let mut n = 0;
        for &vr in vrs {
            let Some(var) = v3::by_vr(vr) else {
                return Err(self.error(&format!("{}: unknown value reference {vr}", f.name())));
            };
            if var.ty() != ty {
                return Err(self.error(&format!(
                    "{}: value reference {vr} is {}, a {} variable, not {}",
                    f.name(),
                    var.name(),
                    var.ty().name(),
                    ty.name()
                )));
            }
            n += var.len();
        }
        if n != n_values {
            return Err(self.error(&format!(
                "{}: nValues = {n_values}, but the {} value references hold {n} values",
                f.name(),
                vrs.len()
            )));
        }
        Ok(())
    }

    /// The engine's value references of the variables of `vrs` (arrays expanded), or the
    /// first one that the engine does not hold (`time`, the event indicators).
    fn engine_vrs(vrs: &[u32]) -> Result<EngineVrs, &'static Var3> {
        let mut out = EngineVrs::default();
        for &vr in vrs {
            match var(vr) {
                Var3::Scalar(s) => out.push(s.vr),
                Var3::Array { elements, .. } => elements.iter().for_each(|e| out.push(e.vr)),
                v => return Err(v),
            }
        }
        Ok(out)
    }

    /// Reads values of type `ty`: `read(values, index)` for each engine variable. `time` and
    /// the event indicators (Float64 only) come from `special`.
    #[allow(clippy::too_many_arguments)]
    pub fn get<T>(
        &mut self,
        f: Func,
        ty: Type3,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Values, usize) -> T,
        special: impl Fn(&mut Unit, &Var3, Phase) -> Result<T, CoreError>,
    ) -> Status {
        if let Err(s) = self.resolve(f, vrs, ty, out.len()) {
            return s;
        }
        let base = base_type(ty);
        let phase = self.phase();
        // Runs of engine variables are read in one engine call each. Every pass takes at least
        // one value reference, so that the passes are bounded by their number.
        let mut at = 0;
        let mut k = 0;
        for _ in 0..vrs.len() {
            if k >= vrs.len() {
                break;
            }
            let run = vrs[k..]
                .iter()
                .take_while(|&&vr| matches!(var(vr), Var3::Scalar(_) | Var3::Array { .. }))
                .count();
            if run > 0 {
                let evrs = Self::engine_vrs(&vrs[k..k + run]).unwrap_or_default();
                let evrs = evrs.as_slice();
                let n = evrs.len();
                let r = self
                    .model
                    .get(evrs, &mut out[at..at + n], base, phase, &read);
                if let Err(e) = r {
                    return self.fail(f, e);
                }
                at += n;
                k += run;
            } else {
                match special(&mut self.model, var(vrs[k]), phase) {
                    Ok(x) => out[at] = x,
                    Err(e) => return self.fail(f, e),
                }
                at += 1;
                k += 1;
            }
        }
        Status::Ok
    }

    /// Writes values of type `ty` after checking all of them: on any error nothing changes.
    pub fn set(
        &mut self,
        f: Func,
        ty: Type3,
        vrs: &[u32],
        n_values: usize,
        value_at: impl Fn(usize) -> Value,
    ) -> Status {
        if let Err(s) = self.resolve(f, vrs, ty, n_values) {
            return s;
        }
        let evrs = match Self::engine_vrs(vrs) {
            Ok(e) => e,
            Err(v) => return self.not_settable(f, v),
        };
        let evrs = evrs.as_slice();
        let phase = self.phase();
        let r = self.model.set(evrs, value_at, base_type(ty), phase);
        if r.is_ok() && phase != Phase::Configuring {
            let notices = self.model.take_notices(evrs);
            self.tell(f, notices);
        }
        self.status(f, r)
    }

    fn not_settable(&self, f: Func, v: &Var3) -> Status {
        let why = match v {
            Var3::Time => "the independent variable; its value is set by fmi3EnterInitializationMode, fmi3SetTime and fmi3DoStep",
            _ => "an event indicator, computed from the states",
        };
        self.error(&format!("{}: {} is {why}", f.name(), v.name()))
    }

    /// fmi3SetString (checked first, as for the other types).
    pub fn set_strings(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        let f = Func::Set("fmi3SetString");
        if let Err(s) = self.resolve(f, vrs, Type3::String, values.len()) {
            return s;
        }
        let evrs = Self::engine_vrs(vrs).unwrap_or_default();
        let phase = self.phase();
        let r = self.model.set_strings(evrs.as_slice(), values, phase);
        self.status(f, r)
    }

    /// A scalar variable of the engine among the knowns or unknowns of a derivative call.
    fn scalar(&self, f: Func, vr: u32) -> Result<u32, Status> {
        match v3::by_vr(vr) {
            Some(Var3::Scalar(s)) => Ok(s.vr),
            Some(v) => Err(self.error(&format!(
                "{}: {} (value reference {vr}) is neither a state, an input nor an output",
                f.name(),
                v.name()
            ))),
            None => Err(self.error(&format!("{}: unknown value reference {vr}", f.name()))),
        }
    }

    /// fmi3GetOutputDerivatives: one order per value reference.
    pub fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], out: &mut [f64]) -> Status {
        let f = Func::GetOutputDerivatives;
        if out.len() != vrs.len() {
            return self.error(&format!(
                "{}: nValues = {}, but the {} scalar outputs hold {} values",
                f.name(),
                out.len(),
                vrs.len(),
                vrs.len()
            ));
        }
        // Every value reference a scalar first; a scalar's FMI 3.0 value reference is its FMI
        // 2.0 one (`variables3`), so the engine takes them as they are, evaluates the rates once
        // and checks every reference, order and rate before it writes anything.
        for &v in vrs {
            match self.scalar(f, v) {
                Ok(s) => debug_assert_eq!(s, v),
                Err(s) => return s,
            }
        }
        match self.model.output_derivatives(vrs, orders, out) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(f, e),
        }
    }

    /// fmi3DoStep. Leaving the stroke ends the run inside the step: fmi3OK with
    /// terminateSimulation and the time of the stop as lastSuccessfulTime, every output
    /// valid there; where the importer allows early return, earlyReturn is set too, so that
    /// it records the outputs at lastSuccessfulTime rather than at the step's end.
    pub fn do_step(&mut self, t: f64, h: f64, result: &mut StepResult) -> Status {
        let f = Func::DoStep;
        result.terminate = false;
        result.early_return = false;
        result.last_successful_time = self.model.time();
        if self.model.failed() {
            return self.error(&format!(
                "{}: the run ended at t = {} s (terminateSimulation); call fmi3Terminate",
                f.name(),
                self.model.time()
            ));
        }
        let r = self.model.do_step(t, h);
        if let Some(n) = self.model.take_clamp_notices() {
            self.tell(f, n.into_iter().flatten());
        }
        result.last_successful_time = self.model.time();
        match r {
            Err(e) => self.fail(f, e),
            Ok(None) => Status::Ok,
            Ok(Some(stop)) => {
                result.terminate = true;
                result.early_return = self.early_return_allowed;
                self.log(
                    Status::Ok,
                    Category::Discard,
                    &format!(
                        "{}: the run ends {}: {}. Outputs are valid there (lastSuccessfulTime); terminateSimulation is set",
                        f.name(),
                        stop.place(),
                        stop.cause
                    ),
                );
                Status::Ok
            }
        }
    }

    // ---- Model Exchange ----

    /// fmi3UpdateDiscreteStates: the stroke check, the samples and ticks due now, and the
    /// next time event.
    pub fn update_discrete_states(&mut self, out: &mut DiscreteUpdate) -> Status {
        *out = DiscreteUpdate::default();
        match self.discrete_update(Func::UpdateDiscreteStates) {
            Err(s) => return s,
            Ok(None) => out.terminate = true,
            Ok(Some(next)) => out.next_event_time = next,
        }
        Status::Ok
    }

    /// fmi3GetContinuousStateDerivatives; in Initialization Mode (where the run is built from
    /// the values on demand) through the `der(...)` variables.
    pub fn derivatives(&mut self, f: Func, out: &mut [f64]) -> Status {
        let phase = self.phase();
        let r = if phase == Phase::Configuring {
            let vrs: [u32; crate::sim::N_STATES] =
                std::array::from_fn(|k| crate::variables::vr::DER_FIRST + k as u32);
            self.model
                .get(&vrs, out, BaseType::Real, phase, |v, i| v.reals[i])
        } else {
            self.model.derivatives(out)
        };
        self.status(f, r)
    }

    /// fmi3GetDirectionalDerivative: `sensitivity = J seed`, exact (Model Exchange).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Status {
        let f = Func::GetDirectionalDerivative;
        if let Err(s) = self.model_exchange_only(f, "providesDirectionalDerivatives") {
            return s;
        }
        if seed.len() != knowns.len() || sensitivity.len() != unknowns.len() {
            return self.error(&format!(
                "{}: nSeed = {} and nSensitivity = {} must equal nKnowns = {} and nUnknowns = {} (every known and unknown is a scalar)",
                f.name(),
                seed.len(),
                sensitivity.len(),
                knowns.len(),
                unknowns.len()
            ));
        }
        let mut u = Vec::with_capacity(unknowns.len());
        let mut k = Vec::with_capacity(knowns.len());
        for (list, out) in [(unknowns, &mut u), (knowns, &mut k)] {
            for &vr in list {
                match self.scalar(f, vr) {
                    Ok(v) => out.push(v),
                    Err(s) => return s,
                }
            }
        }
        self.directional(f, &u, &k, seed, sensitivity)
    }
}

/// The engine's base type of an FMI 3.0 type.
fn base_type(ty: Type3) -> BaseType {
    match ty {
        Type3::Float64 => BaseType::Real,
        Type3::Int32 | Type3::Int64 => BaseType::Integer,
        Type3::Boolean => BaseType::Boolean,
        Type3::String => BaseType::String,
    }
}

/// The FMI 3.0 variable of a value reference that [`Instance::resolve`] checked.
fn var(vr: u32) -> &'static Var3 {
    v3::by_vr(vr).unwrap_or(&Var3::Time)
}

/// Capacity of [`EngineVrs`] on the stack.
const STACK_VRS: usize = 32;

/// The engine's value references of one get or set: up to [`STACK_VRS`] on the stack (no
/// allocation on the step path), more on the heap.
#[derive(Default)]
struct EngineVrs {
    stack: [u32; STACK_VRS],
    n: usize,
    heap: Vec<u32>,
}

impl EngineVrs {
    fn push(&mut self, vr: u32) {
        if self.heap.is_empty() && self.n < STACK_VRS {
            self.stack[self.n] = vr;
            self.n += 1;
        } else {
            if self.heap.is_empty() {
                self.heap.extend_from_slice(&self.stack[..self.n]);
            }
            self.heap.push(vr);
        }
    }

    fn as_slice(&self) -> &[u32] {
        if self.heap.is_empty() {
            &self.stack[..self.n]
        } else {
            &self.heap
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Update discrete states (the shared `Boundary::discrete_update`) after initialization of
    /// a Model Exchange instance: the run goes on, and the next time event is the sensor's
    /// first sample after t = 0, one sample period (1 ms by default) later.
    #[test]
    fn update_discrete_states_goes_on_to_the_next_sample() {
        let mut inst = Instance::new(
            c"me".into(),
            std::ptr::null_mut(),
            None,
            false,
            Interface::ModelExchange,
        );
        assert_eq!(inst.enter_initialization_mode(0.0, None), Status::Ok);
        assert_eq!(
            inst.exit_initialization_mode(Func::ExitInitializationMode),
            Status::Ok
        );
        let mut out = DiscreteUpdate {
            terminate: true,
            next_event_time: None,
        };
        assert_eq!(inst.update_discrete_states(&mut out), Status::Ok);
        assert!(!out.terminate);
        let next = out.next_event_time.expect("a next time event");
        assert!((next - 1e-3).abs() < 1e-15, "next time event {next}");
    }

    /// A Model Exchange instance just instantiated.
    fn me() -> Instance {
        Instance::new(
            c"me".into(),
            std::ptr::null_mut(),
            None,
            false,
            Interface::ModelExchange,
        )
    }

    /// fmi3GetFloat64 of `time` and two scalar parameters: `time` from `special`, the
    /// parameters at their declared start values (the table of variables), each in its place.
    #[test]
    fn get_reads_scalar_variables_at_their_start() {
        let mut inst = me();
        let starts: Vec<(u32, f64)> = v3::all()
            .iter()
            .filter_map(|v| match v {
                Var3::Scalar(s) => match s.kind {
                    crate::variables::Kind::Real { start: Some(x), .. }
                        if s.causality == crate::variables::Causality::Parameter =>
                    {
                        Some((s.vr, x))
                    }
                    _ => None,
                },
                _ => None,
            })
            .take(2)
            .collect();
        assert_eq!(starts.len(), 2);
        let vrs = [v3::TIME_VR, starts[0].0, starts[1].0];
        let mut out = [f64::NAN; 3];
        let st = inst.get(
            Func::Get("fmi3GetFloat64"),
            Type3::Float64,
            &vrs,
            &mut out,
            |v, i| v.reals[i],
            |_, v, _| match v {
                Var3::Time => Ok(-7.5),
                _ => panic!("only time is special here"),
            },
        );
        assert_eq!(st, Status::Ok);
        assert_eq!(out, [-7.5, starts[0].1, starts[1].1]);
    }

    /// fmi3GetContinuousStateDerivatives in Initialization Mode (through the der(...)
    /// variables) gives what the run gives (Model Exchange, Event Mode) at the same states.
    #[test]
    fn derivatives_in_initialization_mode_are_the_runs() {
        let mut inst = me();
        let f = Func::Evaluate("fmi3GetContinuousStateDerivatives");
        assert_eq!(inst.enter_initialization_mode(0.0, None), Status::Ok);
        let mut at_init = [f64::NAN; crate::sim::N_STATES];
        assert_eq!(inst.derivatives(f, &mut at_init), Status::Ok);
        assert_eq!(
            inst.exit_initialization_mode(Func::ExitInitializationMode),
            Status::Ok
        );
        let mut running = [f64::NAN; crate::sim::N_STATES];
        assert_eq!(inst.derivatives(f, &mut running), Status::Ok);
        for (a, b) in at_init.iter().zip(&running) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{at_init:?} vs {running:?}"
            );
        }
    }

    /// A function of the other interface is refused with a message that names it and the
    /// interface the instance was instantiated for.
    #[test]
    fn wrong_interface_names_the_function_and_the_interface() {
        let msg = Fmi3::wrong_interface(Func::DoStep, Interface::ModelExchange);
        assert!(msg.starts_with("fmi3DoStep is not a function of FMI 3.0 Model Exchange"));
    }

    /// The engine's value references of a get or set stay in order past the stack's capacity.
    #[test]
    fn engine_vrs_keep_their_order_on_the_heap() {
        for n in [0, 1, STACK_VRS, STACK_VRS + 1, 3 * STACK_VRS] {
            let mut e = EngineVrs::default();
            for vr in 0..n as u32 {
                e.push(1000 + vr);
            }
            let want: Vec<u32> = (0..n as u32).map(|vr| 1000 + vr).collect();
            assert_eq!(e.as_slice(), want.as_slice(), "{n} value references");
            // Up to the stack's capacity nothing is allocated (the real-time path).
            assert_eq!(
                e.heap.capacity() == 0,
                n <= STACK_VRS,
                "{n} value references"
            );
        }
    }

    /// fmi3SetFloat64 of every Float64 parameter with a start value and a range (more than
    /// the stack holds, arrays expanded), then fmi3GetFloat64 of the same: each reads back what
    /// was set, in its place.
    #[test]
    fn set_then_get_float64_parameters() {
        let mut inst = me();
        let mut vrs = vec![];
        let mut values = vec![];
        for v in v3::all() {
            let Var3::Scalar(s) = v else { continue };
            if s.causality != crate::variables::Causality::Parameter {
                continue;
            }
            if let crate::variables::Kind::Real {
                start: Some(x),
                min,
                max,
                ..
            } = s.kind
            {
                // A value inside the range that differs from the start.
                let y = if x != 0.0 { 1.05 * x } else { 1e-3 };
                if min.is_some_and(|lo| y < lo) || max.is_some_and(|hi| y > hi) {
                    continue;
                }
                vrs.push(s.vr);
                values.push(y);
            }
        }
        assert!(vrs.len() > STACK_VRS, "{} parameters", vrs.len());
        let f = Func::Set("fmi3SetFloat64");
        let st = inst.set(f, Type3::Float64, &vrs, values.len(), |k| {
            Value::Real(values[k])
        });
        assert_eq!(st, Status::Ok);
        let mut out = vec![f64::NAN; vrs.len()];
        let st = inst.get(
            Func::Get("fmi3GetFloat64"),
            Type3::Float64,
            &vrs,
            &mut out,
            |v, i| v.reals[i],
            |_, _, _| panic!("no special variable here"),
        );
        assert_eq!(st, Status::Ok);
        assert_eq!(out, values);
    }

    /// A get or set is checked whole before anything is read or written: an unknown value
    /// reference, one of another type, a wrong nValues and `time` (not settable) are refused.
    #[test]
    fn get_and_set_refuse_bad_value_references() {
        let mut inst = me();
        let real = v3::all()
            .iter()
            .find_map(|v| match v {
                Var3::Scalar(s) if s.causality == crate::variables::Causality::Parameter => {
                    match s.kind {
                        crate::variables::Kind::Real { start: Some(_), .. } => Some(s.vr),
                        _ => None,
                    }
                }
                _ => None,
            })
            .unwrap();
        let boolean = v3::all()
            .iter()
            .find_map(|v| match v {
                Var3::Scalar(s) if v.ty() == Type3::Boolean => Some(s.vr),
                _ => None,
            })
            .unwrap();
        let get = |inst: &mut Instance, vrs: &[u32], n: usize| {
            let mut out = vec![0.0; n];
            inst.get(
                Func::Get("fmi3GetFloat64"),
                Type3::Float64,
                vrs,
                &mut out,
                |v, i| v.reals[i],
                |_, _, _| Ok(0.0),
            )
        };
        assert_eq!(get(&mut inst, &[real], 1), Status::Ok);
        assert_eq!(get(&mut inst, &[real, 9_999_999], 2), Status::Error);
        assert_eq!(get(&mut inst, &[real, boolean], 2), Status::Error);
        assert_eq!(get(&mut inst, &[real], 2), Status::Error);
        let f = Func::Set("fmi3SetFloat64");
        let before = inst.values().reals.clone();
        for (vrs, n) in [
            (vec![real, 9_999_999], 2),
            (vec![real, boolean], 2),
            (vec![real], 2),
            (vec![real, v3::TIME_VR], 2),
        ] {
            let st = inst.set(f, Type3::Float64, &vrs, n, |_| Value::Real(0.5));
            assert_eq!(st, Status::Error, "{vrs:?}");
        }
        assert_eq!(inst.values().reals, before, "a refused set changes nothing");
    }

    /// Counts the messages of each status (the environment is a `[usize; 5]`).
    unsafe extern "C" fn count(
        env: Fmi3InstanceEnvironment,
        status: Status,
        _cat: crate::fmi3::types::Fmi3String,
        _msg: crate::fmi3::types::Fmi3String,
    ) {
        // SAFETY: the test's counters, alive while the instance is.
        unsafe { (*(env as *mut [usize; 5]))[status as usize] += 1 };
    }

    /// An input the configuration ignores (V1_in with the controller on) is told once, as a
    /// warning, when it is set after initialization; a refused set (NaN) tells nothing.
    #[test]
    fn an_ignored_input_is_told_once_after_initialization() {
        let mut counts = [0usize; 5];
        let mut inst = Instance::new(
            c"cs".into(),
            &mut counts as *mut [usize; 5] as Fmi3InstanceEnvironment,
            Some(count),
            false,
            Interface::CoSimulation,
        );
        let v1 = crate::variables::by_name("V1_in").unwrap().vr;
        let f = Func::Set("fmi3SetFloat64");
        let set =
            |inst: &mut Instance, x: f64| inst.set(f, Type3::Float64, &[v1], 1, |_| Value::Real(x));
        assert_eq!(inst.enter_initialization_mode(0.0, None), Status::Ok);
        assert_eq!(
            inst.exit_initialization_mode(Func::ExitInitializationMode),
            Status::Ok
        );
        let warnings = counts[Status::Warning as usize];
        assert_eq!(set(&mut inst, f64::NAN), Status::Error);
        assert_eq!(
            counts[Status::Warning as usize],
            warnings,
            "a refused set tells nothing"
        );
        assert_eq!(set(&mut inst, 1500.0), Status::Ok);
        assert_eq!(
            counts[Status::Warning as usize],
            warnings + 1,
            "told when set"
        );
        assert_eq!(set(&mut inst, 1600.0), Status::Ok);
        assert_eq!(counts[Status::Warning as usize], warnings + 1, "told once");
    }
}
