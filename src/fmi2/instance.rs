//! One FMI 2.0 instance: the engine's [`Model`](crate::engine::model::Model) behind the
//! FMI 2.0 calling conventions: the call state of the Co-Simulation or Model Exchange state
//! machine, the logger, and the mapping of engine errors to a logged message and an
//! fmi2Status. Safe Rust; the
//! `extern "C"` layer in `exports.rs` calls into it.

use super::states::{Func, State};
use super::types::{EventInfo as Fmi2EventInfo, Fmi2ComponentEnvironment, LoggerFn, Status};
use super::types::{FMI2_FALSE, FMI2_TRUE};
use crate::engine::error::StepError;
use crate::engine::values::{Value, Values};
use crate::engine::{CoreError, Interface, Phase};
use crate::face::boundary::DirectionalArrays;
use crate::face::{Boundary, Core, Face};
use crate::fmu_state::check::Entered;
use crate::fmu_state::Identity;
use crate::log::Category;
use crate::unit::{Kind, Unit};
use crate::variables::BaseType;
use std::ffi::{CStr, CString};

/// The FMI 2.0 face: its status mapping, state table and logger.
pub struct Fmi2;

impl Face for Fmi2 {
    crate::face_head!(Status, State, Func, LoggerFn, Fmi2ComponentEnvironment);
    const STEPPING: State = State::StepComplete;
    const IDENTITY: Identity = Identity::new("FMI 2.0", 0, 1);
    const CODED: &'static [State] = &[
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::EventMode,
        State::ContinuousTimeMode,
    ];
    const CO_SIMULATION: Entered<'static, State> = Entered {
        mine: &[
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::StepFailed,
            State::Terminated,
        ],
        running: &[State::StepComplete, State::StepFailed],
        // A Discard ends the run; CS stays stepFailed until Terminate, Reset or a restore.
        ended: &[State::StepFailed, State::Terminated],
        only_ended: &[State::StepFailed],
    };
    const INSTANCE: &'static str = "a ";
    const FMU_STATE: &'static str = "FMUstate";

    fn token() -> &'static str {
        crate::model_description::guid()
    }

    fn controller_token() -> Option<&'static str> {
        Some(crate::model_description::controller::guid())
    }

    fn wrong_interface(f: Func, i: Interface) -> String {
        format!(
            "{} is a {} function; this instance was instantiated for {}",
            f.name(),
            i.other().name(),
            i.name()
        )
    }

    fn cite(e: &CoreError) -> &'static str {
        match e {
            CoreError::Step(StepError::PastStop { .. }) => " (FMI 2.0 section 2.1.6)",
            _ => "",
        }
    }

    unsafe fn emit(
        logger: LoggerFn,
        env: Fmi2ComponentEnvironment,
        name: &CStr,
        status: Status,
        category: &CStr,
        label: &[u8],
        msg: &str,
    ) {
        // The message is a printf format: '%' and '#' (which would start a variable reference
        // #r12#, FMI 2.0 section 2.1.5) are escaped.
        let msg_c = crate::ffi::log_text(label, msg, true);
        // SAFETY: the logger was checked non-NULL at instantiation; all strings are valid and
        // NUL-terminated for the duration of the call.
        unsafe {
            logger(
                env,
                name.as_ptr(),
                status as i32,
                category.as_ptr(),
                msg_c.as_ptr(),
            );
        }
    }
}

/// An FMU instance.
pub struct Instance {
    core: Core<Fmi2>,
    model: Unit,
}

crate::boundary_impl!(Instance, Fmi2);

impl Instance {
    pub fn new(
        name: CString,
        env: Fmi2ComponentEnvironment,
        logger: LoggerFn,
        logging_on: bool,
        kind: Kind,
        interface: Interface,
    ) -> Self {
        Instance {
            core: Core::new(name, env, logger, logging_on, State::Instantiated),
            model: Unit::new(kind, interface),
        }
    }

    /// The values, for the getters (after [`Instance::get`] brought them up to date).
    pub fn values(&self) -> &Values {
        self.model.values()
    }

    /// fmi2SetupExperiment: the start time, and the stop time when `stop_time` is Some.
    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Status {
        let r = self.model.setup_experiment(start_time, stop_time);
        self.status(Func::SetupExperiment, r)
    }

    /// Reads values: `read(values, index)` for each value reference.
    pub fn get<T>(
        &mut self,
        f: Func,
        vrs: &[u32],
        out: &mut [T],
        ty: BaseType,
        read: impl Fn(&Values, usize) -> T,
    ) -> Status {
        let phase = self.phase();
        let r = self.model.get(vrs, out, ty, phase, read);
        self.status(f, r)
    }

    /// fmi2GetReal: the fast path of a Co-Simulation loop's read, else [`Self::get`].
    #[inline]
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let phase = self.phase();
        if self.model.get_reals_fast(vrs, out, phase) {
            return Status::Ok;
        }
        self.get_reals_general(vrs, out)
    }

    /// [`Self::get_reals`] off its fast path (kept out of line, so that the fast path does not
    /// pay for its frame).
    #[inline(never)]
    fn get_reals_general(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get(Func::GetReal, vrs, out, BaseType::Real, |s, i| s.reals[i])
    }

    /// Writes values after checking all of them: on any error nothing is changed.
    pub fn set(
        &mut self,
        f: Func,
        vrs: &[u32],
        value_at: impl Fn(usize) -> Value,
        ty: BaseType,
    ) -> Status {
        let phase = self.phase();
        let r = self.model.set(vrs, value_at, ty, phase);
        if r.is_ok() && phase != Phase::Configuring {
            let notices = self.model.take_notices(vrs);
            self.tell(f, notices);
        }
        self.status(f, r)
    }

    /// Sets string values (checked first, as for the other types).
    pub fn set_strings(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        let phase = self.phase();
        let r = self.model.set_strings(vrs, values, phase);
        self.status(Func::SetString, r)
    }

    /// fmi2SetRealInputDerivatives: each element with its own order, all checked first.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Status {
        let f = Func::SetRealInputDerivatives;
        match self.model.set_input_derivatives(vrs, orders, values) {
            Err(e) => self.fail(f, e),
            Ok(ignored) if ignored.is_empty() => Status::Ok,
            Ok(ignored) => {
                self.log(
                    Status::Warning,
                    Category::Warning,
                    &format!(
                        "{}: {} are sampled voltage commands and are held over the step; their derivatives are ignored",
                        f.name(),
                        ignored.join(", ")
                    ),
                );
                Status::Warning
            }
        }
    }

    /// fmi2GetRealOutputDerivatives: one order per value reference; nothing is written unless
    /// every one is answered.
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Status {
        let r = self.model.output_derivatives(vrs, orders, out);
        self.status(Func::GetRealOutputDerivatives, r)
    }

    /// fmi2DoStep (inline into the export, so that the step pays one call frame less).
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let f = Func::DoStep;
        let r = self.model.do_step(t, h);
        if self.model.clamp_news() {
            if let Some(n) = self.model.take_clamp_notices() {
                self.tell(f, n.into_iter().flatten());
            }
        }
        match r {
            Err(e) => self.fail(f, e),
            Ok(None) => Status::Ok,
            Ok(Some(stop)) => {
                self.core.state = State::StepFailed;
                self.log(
                    Status::Discard,
                    Category::Discard,
                    &format!(
                        "{}: stopped {}: {}. Results up to t = {} s are valid (fmi2LastSuccessfulTime).",
                        f.name(),
                        stop.place(),
                        stop.cause,
                        stop.time
                    ),
                );
                Status::Discard
            }
        }
    }

    /// The status of the last step: fmi2Discard once a step stopped at the stroke.
    pub fn last_step_status(&self) -> Status {
        if self.model.failed() {
            Status::Discard
        } else {
            Status::Ok
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.model.time()
    }

    pub fn terminated(&self) -> bool {
        self.model.failed()
    }

    // ---- Model Exchange ----

    /// fmi2GetDirectionalDerivative (Model Exchange only): `dvUnknown = J dvKnown`, exact.
    pub fn directional_derivative(&mut self, arrays: DirectionalArrays<'_>) -> Status {
        let f = Func::GetDirectionalDerivative;
        let (unknowns, knowns, dv_known, dv_unknown) = arrays;
        match self.model_exchange_only(f, "providesDirectionalDerivative") {
            Ok(()) => self.directional(f, unknowns, knowns, dv_known, dv_unknown),
            Err(s) => s,
        }
    }

    /// fmi2NewDiscreteStates: the stroke check, the samples and ticks due now, and the next
    /// time event.
    pub fn new_discrete_states(&mut self, info: &mut Fmi2EventInfo) -> Status {
        let update = match self.discrete_update(Func::NewDiscreteStates) {
            Ok(u) => u,
            Err(s) => return s,
        };
        info.new_discrete_states_needed = FMI2_FALSE;
        info.nominals_of_continuous_states_changed = FMI2_FALSE;
        info.values_of_continuous_states_changed = FMI2_FALSE;
        info.terminate_simulation = FMI2_FALSE;
        info.next_event_time_defined = FMI2_FALSE;
        info.next_event_time = 0.0;
        match update {
            None => info.terminate_simulation = FMI2_TRUE,
            Some(Some(t)) => {
                info.next_event_time_defined = FMI2_TRUE;
                info.next_event_time = t;
            }
            Some(None) => {}
        }
        Status::Ok
    }

    /// fmi2GetDerivatives.
    pub fn derivatives(&mut self, f: Func, out: &mut [f64]) -> Status {
        let r = self.model.derivatives(out);
        self.status(f, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A serialized FMI 2.0 state carries the guid of the modelDescription.xml it belongs to
    /// (read from the XML text), so that a state is refused by another FMU.
    #[test]
    fn a_serialized_state_carries_the_model_descriptions_guid() {
        let xml = crate::model_description::xml();
        let guid = xml
            .split("guid=\"")
            .nth(1)
            .and_then(|s| s.split('"').next());
        let guid = guid.expect("a guid attribute").as_bytes();
        assert!(guid.len() > 8);
        let snap = crate::face::Snapshot::<Fmi2> {
            state: State::Instantiated,
            model: Unit::new(Kind::Plant, Interface::CoSimulation),
        };
        let bytes = crate::face::boundary::serialize(&snap).expect("a plant state serializes");
        assert!(bytes.windows(guid.len()).any(|w| w == guid));
    }
}
