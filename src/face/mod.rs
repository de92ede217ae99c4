//! The boundary that every face (FMI 2.0, FMI 3.0; the plant and the controller FMU) runs on,
//! written once. A face implements [`Face`]: its status type and status mapping, its state
//! enum and state table, its logger and message escaping; an instance of the face holds a
//! [`Core`] and implements [`Boundary`]. The handle checks, NULL and array checks, the
//! state-table check, the logging, the wording of engine errors and notices, the debug-logging
//! categories and the FMU-state functions are then generic code here ([`boundary`]), and the
//! panic boundary is one macro ([`ffi_fn!`](crate::ffi_fn)).

pub mod boundary;

use crate::engine::model::Notice;
use crate::engine::{CoreError, Interface, Phase};
use crate::fmu_state::check::Entered;
use crate::fmu_state::{HeldState, Identity};
use crate::log::{Category, LOG_CATEGORIES};
use crate::unit::{Kind, Unit};
use std::ffi::{CStr, CString};
use std::fmt;

/// A function of a face that takes an instance: its name and its rows of the state table.
pub trait FaceFunc: Copy {
    type State: Copy;
    /// The C name, e.g. "fmi2DoStep".
    fn name(self) -> &'static str;
    /// May it be called in `state` of an instance of `interface`?
    fn allowed_for(self, interface: Interface, state: Self::State) -> bool;
    /// Does `interface` have this function at all?
    fn belongs_to(self, interface: Interface) -> bool;
}

/// A face: its C types as far as the boundary needs them, its state table and its status
/// mapping.
pub trait Face: Sized + 'static {
    /// The face's status (fmi2Status, fmi3Status).
    type Status: Copy + PartialEq + fmt::Debug;
    /// The call states of the face's state machine.
    type State: Copy + PartialEq + fmt::Debug + 'static;
    /// The face's functions that take an instance.
    type Func: FaceFunc<State = Self::State>;
    /// The importer's logger.
    type Logger: Copy;
    /// The importer's environment pointer, handed back to the logger.
    type Env: Copy;

    const OK: Self::Status;
    const WARNING: Self::Status;
    const DISCARD: Self::Status;
    const ERROR: Self::Status;
    const FATAL: Self::Status;
    /// The states every face has (see [`face_head!`](crate::face_head)).
    const INSTANTIATED: Self::State;
    const INITIALIZATION_MODE: Self::State;
    const EVENT_MODE: Self::State;
    const CONTINUOUS_TIME_MODE: Self::State;
    const TERMINATED: Self::State;
    /// The state after a caught panic: only freeing the instance may follow.
    const FATAL_STATE: Self::State;
    /// The state of a Co-Simulation run after initialization.
    const STEPPING: Self::State;
    /// The envelope's identity of the face's states.
    const IDENTITY: Identity;
    /// The call states by their code in a saved state's payload.
    const CODED: &'static [Self::State];
    /// The call states a Co-Simulation instance saves.
    const CO_SIMULATION: Entered<'static, Self::State>;
    /// The name of an FMU-state argument in messages ("FMUstate", "FMUState").
    const FMU_STATE: &'static str;

    /// Which variables may be set in `state`.
    fn phase(state: Self::State) -> Phase {
        if state == Self::INSTANTIATED || state == Self::INITIALIZATION_MODE {
            Phase::Configuring
        } else if state == Self::CONTINUOUS_TIME_MODE {
            Phase::ContinuousTime
        } else {
            Phase::Running
        }
    }

    /// The state's name, for messages.
    fn state_name(s: Self::State) -> &'static str;
    /// The GUID (instantiationToken) that the face's plant states carry.
    fn token() -> &'static str;
    /// The GUID that the face's DEController states carry, if the face serves DEController.
    fn controller_token() -> Option<&'static str> {
        None
    }
    /// What a message puts before an interface's name to name an instance: "a ", "an FMI 3.0 ".
    const INSTANCE: &'static str;

    /// How a message names an instance of `i`: "a Co-Simulation", "an FMI 3.0 Co-Simulation".
    fn instance(i: Interface) -> String {
        format!("{}{}", Self::INSTANCE, i.name())
    }
    /// The message of a call of `f`, a function of the other interface only.
    fn wrong_interface(f: Self::Func, i: Interface) -> String;
    /// What the face adds to the wording of an engine error: a reference to its standard.
    fn cite(_e: &CoreError) -> &'static str {
        ""
    }
    /// Hands one message to the importer's logger: the face escapes it as its standard wants
    /// and calls the logger.
    ///
    /// # Safety
    /// `logger` and `env` are what the importer gave at instantiation.
    unsafe fn emit(
        logger: Self::Logger,
        env: Self::Env,
        name: &CStr,
        status: Self::Status,
        category: &CStr,
        label: &[u8],
        msg: &str,
    );
}

/// The head of a face's `impl Face`: its associated types (`$status`, `$state`, `$func`,
/// `$logger`, `$env`) and the constants every face spells the same way: its status mapping
/// (`$status` has the variants Ok, Warning, Discard, Error, Fatal) and the states every face
/// has (`$state`, declared by [`face_states!`](crate::face_states), has Instantiated,
/// InitializationMode, EventMode, ContinuousTimeMode, Terminated, Fatal).
#[macro_export]
macro_rules! face_head {
    ($status:ident, $state:ident, $func:ty, $logger:ty, $env:ty) => {
        type Status = $status;
        type State = $state;
        type Func = $func;
        type Logger = $logger;
        type Env = $env;

        const OK: $status = $status::Ok;
        const WARNING: $status = $status::Warning;
        const DISCARD: $status = $status::Discard;
        const ERROR: $status = $status::Error;
        const FATAL: $status = $status::Fatal;
        const INSTANTIATED: $state = $state::Instantiated;
        const INITIALIZATION_MODE: $state = $state::InitializationMode;
        const EVENT_MODE: $state = $state::EventMode;
        const CONTINUOUS_TIME_MODE: $state = $state::ContinuousTimeMode;
        const TERMINATED: $state = $state::Terminated;
        const FATAL_STATE: $state = $state::Fatal;
        fn state_name(s: $state) -> &'static str {
            s.name()
        }
    };
}

/// Declares a face's state enum `$name`: the states every face's state machine begins with
/// (Instantiated, InitializationMode, and Model Exchange's EventMode and ContinuousTimeMode,
/// in that order, so that their bits are the same in every face), then the face's own
/// `$variant`s (which must include Terminated and Fatal, see [`face_head!`](crate::face_head)).
#[macro_export]
macro_rules! face_states {
    ($(#[$meta:meta])* pub enum $name:ident { $($(#[$vmeta:meta])* $variant:ident,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name {
            /// After instantiation and after a reset.
            Instantiated,
            /// Between entering and exiting initialization mode.
            InitializationMode,
            /// Model Exchange: at an event (enter event mode, new or update discrete states).
            EventMode,
            /// Model Exchange: the integrator's steps.
            ContinuousTimeMode,
            $($(#[$vmeta])* $variant,)*
        }

        impl $name {
            /// Every state, in the order of declaration.
            pub const ALL: &'static [$name] = &[
                $name::Instantiated,
                $name::InitializationMode,
                $name::EventMode,
                $name::ContinuousTimeMode,
                $($name::$variant,)*
            ];
        }
    };
}

/// Defines `const fn mask(states: &[$state]) -> $bits`: the bit set of a list of states (each
/// state's `bit()`), from which a face writes its state table.
#[macro_export]
macro_rules! state_mask {
    ($state:ty, $bits:ty) => {
        const fn mask(states: &[$state]) -> $bits {
            let mut m = 0;
            let mut i = 0;
            while i < states.len() {
                m |= states[i].bit();
                i += 1;
            }
            m
        }
    };
}

/// Implements [`FaceFunc`] for a face's function enum `$func` over its state enum `$state`,
/// from their inherent `name`, `allowed_for` and `belongs_to` (the face's state table).
#[macro_export]
macro_rules! face_func {
    ($func:ty, $state:ty) => {
        impl $crate::face::FaceFunc for $func {
            type State = $state;
            fn name(self) -> &'static str {
                <$func>::name(self)
            }
            fn allowed_for(self, i: $crate::engine::Interface, s: $state) -> bool {
                <$func>::allowed_for(self, i, s)
            }
            fn belongs_to(self, i: $crate::engine::Interface) -> bool {
                <$func>::belongs_to(self, i)
            }
        }
    };
}

/// Implements [`Boundary`] for a face's instance type `$inst` of face `$face`, whose fields
/// `core` ([`Core`]) and `model` ([`Unit`]) are the boundary's.
#[macro_export]
macro_rules! boundary_impl {
    ($inst:ty, $face:ty) => {
        impl $crate::face::Boundary for $inst {
            type F = $face;
            fn core(&self) -> &$crate::face::Core<$face> {
                &self.core
            }
            fn core_mut(&mut self) -> &mut $crate::face::Core<$face> {
                &mut self.core
            }
            fn model(&self) -> &$crate::unit::Unit {
                &self.model
            }
            fn model_mut(&mut self) -> &mut $crate::unit::Unit {
                &mut self.model
            }
            fn label(&self) -> &std::ffi::CStr {
                self.model.label()
            }
        }
    };
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A new instance id, unique in the process across every face (the owner of FMU states).
pub fn next_instance_id() -> u64 {
    NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// What every instance of a face holds besides its model: its name, the importer's logger
/// and environment, its call state, its log switches, and its id.
pub struct Core<F: Face> {
    name: CString,
    env: F::Env,
    logger: F::Logger,
    /// The call state.
    pub state: F::State,
    log_enabled: [bool; 5],
    /// Unique in the process: owner of the FMU states this instance creates.
    id: u64,
    /// The passed time event CompletedIntegratorStep has warned about (Model Exchange):
    /// told once per event, again only after the time went back before it, a reset or a
    /// restored FMU state. Not part of an FMU state.
    pub told_event: Option<f64>,
}

impl<F: Face> Core<F> {
    pub fn new(
        name: CString,
        env: F::Env,
        logger: F::Logger,
        logging_on: bool,
        state: F::State,
    ) -> Self {
        Core {
            name,
            env,
            logger,
            state,
            log_enabled: [true, true, true, true, logging_on],
            id: next_instance_id(),
            told_event: None,
        }
    }
}

/// Everything that determines an instance's future (get FMU state): the call state and the
/// model (every value, the experiment, the run). Not the logger, the name or the log
/// switches, which belong to the instance a state is set into.
pub struct Snapshot<F: Face> {
    pub state: F::State,
    pub model: Unit,
}

impl<F: Face> Clone for Snapshot<F> {
    fn clone(&self) -> Self {
        Snapshot {
            state: self.state,
            model: self.model.clone(),
        }
    }
}

impl<F: Face> fmt::Debug for Snapshot<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Snapshot")
            .field("state", &self.state)
            .field("model", &self.model)
            .finish()
    }
}

impl<F: Face> HeldState for Snapshot<F> {
    fn face(&self) -> &'static str {
        F::IDENTITY.face
    }
}

/// An instance of a face: its [`Core`] and its model. The provided methods are the face
/// helpers, written once.
pub trait Boundary {
    type F: Face;
    fn core(&self) -> &Core<Self::F>;
    fn core_mut(&mut self) -> &mut Core<Self::F>;
    fn model(&self) -> &Unit;
    fn model_mut(&mut self) -> &mut Unit;
    /// The label prefixed to log messages (the `label` parameter).
    fn label(&self) -> &CStr;

    fn id(&self) -> u64 {
        self.core().id
    }

    fn name(&self) -> &CString {
        &self.core().name
    }

    fn interface(&self) -> Interface {
        self.model().interface()
    }

    /// The model this instance runs (chosen at instantiation).
    fn kind(&self) -> Kind {
        self.model().kind()
    }

    /// A panic was caught: only freeing the instance may follow.
    fn set_fatal(&mut self) {
        self.core_mut().state = Self::F::FATAL_STATE;
    }

    /// Get FMU state: a copy of everything that determines the future.
    fn snapshot(&self) -> Snapshot<Self::F> {
        Snapshot {
            state: self.core().state,
            model: self.model().clone(),
        }
    }

    /// Set FMU state.
    fn restore(&mut self, snap: &Snapshot<Self::F>) {
        self.core_mut().state = snap.state;
        self.core_mut().told_event = None;
        self.model_mut().clone_from(&snap.model);
    }

    /// Sends a message to the importer's logger, if its category is enabled.
    fn log(&self, status: <Self::F as Face>::Status, cat: Category, msg: &str) {
        let core = self.core();
        if !core.log_enabled[cat as usize] {
            return;
        }
        let cat_c = CString::new(LOG_CATEGORIES[cat as usize].0).unwrap_or_default();
        // SAFETY: the logger and environment the importer gave at instantiation.
        unsafe {
            Self::F::emit(
                core.logger,
                core.env,
                &core.name,
                status,
                &cat_c,
                self.label().to_bytes(),
                msg,
            )
        };
    }

    /// Logs `msg` as an error and returns the face's error status.
    fn error(&self, msg: &str) -> <Self::F as Face>::Status {
        self.log(Self::F::ERROR, Category::Error, msg);
        Self::F::ERROR
    }

    /// Words an engine error once, "`<function>: <error>`", and returns the error status; a
    /// right-hand side that cannot be evaluated is a Discard (the integrator should reduce
    /// its step), and so is an output rate that is not finite (the instance is as before and
    /// the run may go on).
    fn fail(&self, f: <Self::F as Face>::Func, e: CoreError) -> <Self::F as Face>::Status {
        let msg = format!("{}: {e}{}", f.name(), Self::F::cite(&e));
        if matches!(
            e,
            CoreError::Evaluation(_)
                | CoreError::NotFiniteAt { .. }
                | CoreError::RateNotFinite { .. }
        ) {
            self.log(Self::F::DISCARD, Category::Discard, &msg);
            return Self::F::DISCARD;
        }
        self.error(&msg)
    }

    /// Logs the notices of the engine as warnings, once each per run; true if there were any.
    /// With logStatusWarning off, nothing is formatted (nothing allocates: a real-time loop
    /// turns it off, docs/performance.md).
    fn tell(&self, f: <Self::F as Face>::Func, notices: impl IntoIterator<Item = Notice>) -> bool {
        let on = self.core().log_enabled[Category::Warning as usize];
        let mut any = false;
        for n in notices {
            if on {
                self.log(
                    Self::F::WARNING,
                    Category::Warning,
                    &format!("{}: {n}", f.name()),
                );
            }
            any = true;
        }
        any
    }

    /// The status of an engine call.
    #[inline]
    fn status(
        &self,
        f: <Self::F as Face>::Func,
        r: Result<(), CoreError>,
    ) -> <Self::F as Face>::Status {
        match r {
            Ok(()) => Self::F::OK,
            Err(e) => self.fail(f, e),
        }
    }

    /// Checks the call against the state table; logs "`<function> called in state <state>`".
    /// The allowed call without call logging is the inlined fast path of every call.
    #[inline]
    fn check_state(&self, f: <Self::F as Face>::Func) -> Result<(), <Self::F as Face>::Status> {
        if f.allowed_for(self.interface(), self.core().state)
            && !self.core().log_enabled[Category::Calls as usize]
        {
            return Ok(());
        }
        self.check_state_slow(f)
    }

    /// [`Self::check_state`] when the call is refused or call logging is on.
    #[cold]
    #[inline(never)]
    fn check_state_slow(
        &self,
        f: <Self::F as Face>::Func,
    ) -> Result<(), <Self::F as Face>::Status> {
        let iface = self.interface();
        let state = self.core().state;
        if f.allowed_for(iface, state) {
            if self.core().log_enabled[Category::Calls as usize] {
                self.log(Self::F::OK, Category::Calls, f.name());
            }
            Ok(())
        } else if !f.belongs_to(iface) {
            Err(self.error(&Self::F::wrong_interface(f, iface)))
        } else {
            Err(self.error(&format!(
                "{} called in state {}",
                f.name(),
                Self::F::state_name(state)
            )))
        }
    }

    /// Which variables may be set in the current state.
    fn phase(&self) -> Phase {
        Self::F::phase(self.core().state)
    }

    /// Set debug logging: all categories when `categories` is empty; a bad name changes
    /// nothing.
    fn set_debug_logging(
        &mut self,
        f: <Self::F as Face>::Func,
        on: bool,
        categories: &[&str],
    ) -> <Self::F as Face>::Status {
        if categories.is_empty() {
            self.core_mut().log_enabled = [on; 5];
            return Self::F::OK;
        }
        // Check all names first, so that a bad name changes nothing.
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => idx.push(i),
                None => {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
                    return self.error(&format!(
                        "{}: unknown log category \"{c}\" (known: {})",
                        f.name(),
                        known.join(", ")
                    ));
                }
            }
        }
        for i in idx {
            self.core_mut().log_enabled[i] = on;
        }
        Self::F::OK
    }

    // ---- Model Exchange, the same in every face ----

    /// Set time: the integrator's time. A time past the next time event is taken without a
    /// word: interpolating integrators (CVODE) evaluate past an event and then set the time
    /// back to it, so only [`completed_integrator_step`](boundary::completed_integrator_step),
    /// the call that accepts a step, tells a passed event. A time back before the event
    /// lets the next passing of it be told again.
    fn set_time(&mut self, f: <Self::F as Face>::Func, t: f64) -> <Self::F as Face>::Status {
        let r = self.model_mut().set_time(t);
        if r.is_ok() && self.model().passed_event().is_none() {
            self.core_mut().told_event = None;
        }
        self.status(f, r)
    }

    /// Set continuous states: the integrator's states, all finite.
    fn set_continuous_states(
        &mut self,
        f: <Self::F as Face>::Func,
        x: &[f64],
    ) -> <Self::F as Face>::Status {
        let r = self.model_mut().set_continuous_states(x);
        self.status(f, r)
    }

    /// Get continuous states.
    fn continuous_states(
        &mut self,
        f: <Self::F as Face>::Func,
        out: &mut [f64],
    ) -> <Self::F as Face>::Status {
        let phase = self.phase();
        let r = self.model_mut().continuous_states(out, phase);
        self.status(f, r)
    }

    /// Get event indicators: d - delta and d + delta.
    fn event_indicators(
        &mut self,
        f: <Self::F as Face>::Func,
        out: &mut [f64],
    ) -> <Self::F as Face>::Status {
        let phase = self.phase();
        let r = self.model_mut().event_indicators(out, phase);
        self.status(f, r)
    }

    /// Get nominals of continuous states.
    fn nominals(
        &mut self,
        f: <Self::F as Face>::Func,
        out: &mut [f64],
    ) -> <Self::F as Face>::Status {
        let r = self.model_mut().nominals(out);
        self.status(f, r)
    }

    // ---- The life cycle, the same in every face ----

    /// Enter initialization mode (after the experiment is set up).
    fn enter_initialization_mode(&mut self) -> <Self::F as Face>::Status {
        self.core_mut().state = Self::F::INITIALIZATION_MODE;
        self.model_mut().enter_initialization();
        Self::F::OK
    }

    /// Exit initialization mode: validates the parameters and starts the run; on an error the
    /// instance stays in initialization mode, so that parameters can be corrected.
    fn exit_initialization_mode(
        &mut self,
        f: <Self::F as Face>::Func,
    ) -> <Self::F as Face>::Status {
        match self.model_mut().exit_initialization() {
            Ok(()) => {
                self.core_mut().state = match self.interface() {
                    Interface::CoSimulation => Self::F::STEPPING,
                    Interface::ModelExchange => Self::F::EVENT_MODE,
                };
                let notices = self.model_mut().take_notices(&[]);
                self.tell(f, notices);
                Self::F::OK
            }
            Err(e) => self.fail(f, e),
        }
    }

    /// Terminate.
    fn terminate(&mut self) -> <Self::F as Face>::Status {
        self.core_mut().state = Self::F::TERMINATED;
        Self::F::OK
    }

    /// Reset: back to the state right after instantiation.
    fn reset(&mut self) -> <Self::F as Face>::Status {
        self.core_mut().state = Self::F::INSTANTIATED;
        self.core_mut().told_event = None;
        self.model_mut().reset();
        Self::F::OK
    }

    /// Enter event mode (Model Exchange).
    fn enter_event_mode(&mut self) -> <Self::F as Face>::Status {
        self.core_mut().state = Self::F::EVENT_MODE;
        Self::F::OK
    }

    /// Enter continuous-time mode (Model Exchange).
    fn enter_continuous_time_mode(&mut self) -> <Self::F as Face>::Status {
        self.core_mut().state = Self::F::CONTINUOUS_TIME_MODE;
        Self::F::OK
    }

    /// Refuses `f` on a Co-Simulation instance: `capability` names the attribute that says so.
    fn model_exchange_only(
        &self,
        f: <Self::F as Face>::Func,
        capability: &str,
    ) -> Result<(), <Self::F as Face>::Status> {
        if self.interface() == Interface::CoSimulation {
            return Err(self.error(&format!(
                "{}: provided for Model Exchange only (CoSimulation {capability} = false)",
                f.name()
            )));
        }
        Ok(())
    }

    /// Update discrete states (Model Exchange): the stroke check, the samples and ticks due
    /// now. Ok(None) when the run ends here (logged), else Ok(Some(next time event)).
    fn discrete_update(
        &mut self,
        f: <Self::F as Face>::Func,
    ) -> Result<Option<Option<f64>>, <Self::F as Face>::Status> {
        let r = self.model_mut().event_update();
        if let Some(n) = self.model_mut().take_clamp_notices() {
            self.tell(f, n.into_iter().flatten());
        }
        match r {
            Err(e) => Err(self.fail(f, e)),
            Ok(ev) => match ev.terminate {
                Some(cause) => {
                    self.log(
                        Self::F::OK,
                        Category::Discard,
                        &format!(
                            "{}: the run ends at t = {} s: {cause}. Results up to here are valid; the states are kept as the integrator left them.",
                            f.name(),
                            self.model().time()
                        ),
                    );
                    Ok(None)
                }
                None => Ok(Some(ev.next_event_time)),
            },
        }
    }

    /// Get directional derivative (Model Exchange): `dv_unknown = J dv_known`, exact, over
    /// the engine's value references.
    fn directional(
        &mut self,
        f: <Self::F as Face>::Func,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> <Self::F as Face>::Status {
        let phase = self.phase();
        let r = self
            .model_mut()
            .directional_derivative(unknowns, knowns, dv_known, dv_unknown, phase);
        self.status(f, r)
    }
}
