//! What an instance runs: the plant ([`Model`]) or the controller
//! ([`ControllerModel`]). A face holds a `Unit` and calls these methods; each forwards
//! to the model it is. The controller is Co-Simulation only: the plant's Model Exchange, input
//! derivative and output derivative calls answer [`CoreError::NotProvided`] for it.

use crate::controller_fmu::variables::MODEL_IDENTIFIER as CONTROLLER_IDENTIFIER;
use crate::controller_fmu::ControllerModel;
use crate::engine::model::{EventInfo, Interface, Model, Notice, Phase, StrokeStop};
use crate::engine::table::TableModel;
use crate::engine::values::{Value, Values};
use crate::engine::CoreError;
use crate::variables::{BaseType, MODEL_IDENTIFIER};
use std::ffi::CString;

/// Which model an instance runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// DEActuator.fmu: the actuator with its embedded controller (CS and ME).
    Plant,
    /// DEController.fmu: the controller alone (CS).
    Controller,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Plant => MODEL_IDENTIFIER,
            Kind::Controller => CONTROLLER_IDENTIFIER,
        }
    }
}

/// The model behind one instance. Not boxed: the instance itself lives in one heap box, and
/// the plant's calls (the hot path) keep their one indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Unit {
    Plant(Model),
    Controller(ControllerModel),
}

macro_rules! both {
    ($self:expr, $m:ident => $e:expr) => {
        match $self {
            Unit::Plant($m) => $e,
            Unit::Controller($m) => $e,
        }
    };
}

impl Unit {
    pub fn new(kind: Kind, interface: Interface) -> Self {
        match kind {
            Kind::Plant => Unit::Plant(Model::new(interface)),
            Kind::Controller => Unit::Controller(ControllerModel::new()),
        }
    }

    pub fn kind(&self) -> Kind {
        match self {
            Unit::Plant(_) => Kind::Plant,
            Unit::Controller(_) => Kind::Controller,
        }
    }

    fn plant(&mut self, what: &'static str) -> Result<&mut Model, CoreError> {
        match self {
            Unit::Plant(m) => Ok(m),
            Unit::Controller(_) => Err(CoreError::NotProvided {
                what,
                model: Kind::Controller.name(),
            }),
        }
    }

    pub fn interface(&self) -> Interface {
        match self {
            Unit::Plant(m) => m.interface(),
            Unit::Controller(_) => Interface::CoSimulation,
        }
    }

    pub fn label(&self) -> &CString {
        both!(self, m => m.label())
    }

    pub fn values(&self) -> &Values {
        both!(self, m => m.values())
    }

    pub fn reset(&mut self) {
        both!(self, m => m.reset())
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CoreError> {
        both!(self, m => m.setup_experiment(start, stop))
    }

    pub fn enter_initialization(&mut self) {
        both!(self, m => m.enter_initialization())
    }

    pub fn exit_initialization(&mut self) -> Result<(), CoreError> {
        both!(self, m => m.exit_initialization())
    }

    /// The plant's once-per-run notices; the controller has none.
    pub fn take_notices(&mut self, set: &[u32]) -> Vec<Notice> {
        match self {
            Unit::Plant(m) => m.take_notices(set),
            Unit::Controller(_) => vec![],
        }
    }

    /// Whether [`Self::take_clamp_notices`] has a notice to give (a controller unit gives
    /// none): the step's test, inline, of the common case (none).
    #[inline(always)]
    pub fn clamp_news(&self) -> bool {
        match self {
            Unit::Plant(m) => m.clamp_news(),
            Unit::Controller(_) => false,
        }
    }

    pub fn take_clamp_notices(&mut self) -> Option<[Option<Notice>; 2]> {
        match self {
            Unit::Plant(m) => m.take_clamp_notices(),
            Unit::Controller(_) => None,
        }
    }

    pub fn get<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: BaseType,
        phase: Phase,
        read: impl Fn(&Values, usize) -> T,
    ) -> Result<(), CoreError> {
        both!(self, m => m.get(vrs, out, ty, phase, read))
    }

    /// The plant's fast Real read ([`Model::get_reals_fast`]); false for the controller.
    #[inline]
    pub fn get_reals_fast(&self, vrs: &[u32], out: &mut [f64], phase: Phase) -> bool {
        match self {
            Unit::Plant(m) => m.get_reals_fast(vrs, out, phase),
            Unit::Controller(_) => false,
        }
    }

    pub fn set(
        &mut self,
        vrs: &[u32],
        value_at: impl Fn(usize) -> Value,
        ty: BaseType,
        phase: Phase,
    ) -> Result<(), CoreError> {
        both!(self, m => m.set(vrs, value_at, ty, phase))
    }

    pub fn set_strings(
        &mut self,
        vrs: &[u32],
        values: &[CString],
        phase: Phase,
    ) -> Result<(), CoreError> {
        both!(self, m => m.set_strings(vrs, values, phase))
    }

    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Vec<&'static str>, CoreError> {
        self.plant("input derivatives (canInterpolateInputs = false)")?
            .set_input_derivatives(vrs, orders, values)
    }

    pub fn output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Result<(), CoreError> {
        // Nothing asked, nothing to check (also where no run or no rate exists): both faces.
        if vrs.is_empty() {
            return Ok(());
        }
        self.plant("output derivatives (maxOutputDerivativeOrder = 0)")?
            .output_derivatives(vrs, orders, out)
    }

    /// One communication step; the controller never stops early.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Option<StrokeStop>, CoreError> {
        match self {
            Unit::Plant(m) => m.do_step(t, h),
            Unit::Controller(m) => m.do_step(t, h).map(|()| None),
        }
    }

    pub fn failed(&self) -> bool {
        match self {
            Unit::Plant(m) => m.failed(),
            Unit::Controller(_) => false,
        }
    }

    pub fn time(&self) -> f64 {
        both!(self, m => m.time())
    }

    // ---- Model Exchange: the plant only ----

    pub fn event_update(&mut self) -> Result<EventInfo, CoreError> {
        self.plant("Model Exchange")?.event_update()
    }

    pub fn set_time(&mut self, t: f64) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.set_time(t)
    }

    /// The time event passed without an event update (Model Exchange); None for the
    /// controller, which has no Model Exchange face.
    pub fn passed_event(&self) -> Option<f64> {
        match self {
            Unit::Plant(m) => m.passed_event(),
            Unit::Controller(_) => None,
        }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.set_continuous_states(x)
    }

    pub fn continuous_states(&mut self, out: &mut [f64], phase: Phase) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.continuous_states(out, phase)
    }

    pub fn derivatives(&mut self, out: &mut [f64]) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.derivatives(out)
    }

    pub fn event_indicators(&mut self, out: &mut [f64], phase: Phase) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.event_indicators(out, phase)
    }

    pub fn nominals(&mut self, out: &mut [f64]) -> Result<(), CoreError> {
        self.plant("Model Exchange")?.nominals(out)
    }

    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
        phase: Phase,
    ) -> Result<(), CoreError> {
        self.plant("directional derivatives")?
            .directional_derivative(unknowns, knowns, dv_known, dv_unknown, phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::vr;

    /// The plant's fast Real read goes through the unit (the engine's test of
    /// `Model::get_reals_fast` checks what it reads); the controller has none.
    #[test]
    fn the_fast_read_is_the_plants() {
        let vrs = [vr::DELTA, vr::F_INT];
        let mut m = Model::new(Interface::CoSimulation);
        m.enter_initialization();
        m.exit_initialization().unwrap();
        m.do_step(0.0, 0.25).unwrap();
        let mut direct = [0.0; 2];
        assert!(m.get_reals_fast(&vrs, &mut direct, Phase::Running));
        let unit = Unit::Plant(m);
        let mut out = [0.0; 2];
        assert!(unit.get_reals_fast(&vrs, &mut out, Phase::Running));
        assert_eq!(out.map(f64::to_bits), direct.map(f64::to_bits));
        let controller = Unit::new(Kind::Controller, Interface::CoSimulation);
        assert!(!controller.get_reals_fast(&vrs, &mut out, Phase::Running));
    }
}
