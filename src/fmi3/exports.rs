//! The exported FMI 3.0 functions, Co-Simulation and Model Exchange, from the same library as
//! the fmi2 ones. Each turns the instance pointer into an [`Instance`], checks the call
//! against the state table and its arguments, calls one method, and returns its status.
//! Panics are caught here and become fmi3Fatal. Every function of the FMI 3.0 headers is
//! exported; those of capabilities this FMU does not offer return fmi3Error with a message.
//!
//! Where `unsafe` lives: this file (pointers and arrays from the importer, each use marked
//! with its own SAFETY reason), the boundary every face runs on ([`crate::face::boundary`]),
//! the FMU-state handles ([`crate::fmu_state::Handles`], shared by every face) and the one
//! call of the importer's logger ([`crate::face::Face::emit`]).
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]

use super::instance::{DiscreteUpdate, Instance, StepResult};
use super::model_description::instantiation_token;
use super::states::Func;
use super::types::*;
use super::variables::{self as v3, Type3, Var3};

use crate::engine::values::Value;
use crate::engine::{Interface, Phase};
use crate::face::boundary::{self, bad_array, null_arg};
use crate::face::Boundary;
use crate::ffi::{slice, slice_mut};
use crate::sim::{N_EVENT_INDICATORS, N_STATES};
use crate::unit::Unit;
use crate::{common_exports, fmu_state_exports, instance_fn, reals_in, reals_out};
use std::ffi::{c_char, CStr, CString};

static VERSION: &CStr = c"3.0";

/// fmi3GetVersion: "3.0".
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

/// A copy of a C string, or None for NULL.
unsafe fn string(p: Fmi3String) -> Option<CString> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a NUL-terminated string from the importer.
        Some(unsafe { CStr::from_ptr(p) }.to_owned())
    }
}

/// What an instantiate function asks for.
struct Kind {
    f: &'static str,
    interface: Interface,
    /// Why the request is refused, if it is.
    refuse: Option<String>,
    early_return_allowed: bool,
}

/// The checks of the instantiate functions; the instance, or NULL with a message.
unsafe fn instantiate(
    kind: Kind,
    instance_name: Fmi3String,
    token: Fmi3String,
    logging_on: Fmi3Boolean,
    env: Fmi3InstanceEnvironment,
    logger: Option<LogMessageFn>,
) -> Fmi3Instance {
    let Kind {
        f,
        interface,
        refuse,
        early_return_allowed,
    } = kind;
    // A panic gives NULL (the panic boundary).
    boundary::panic_boundary(|| {
        // SAFETY: the importer's strings.
        let name = unsafe { string(instance_name) };
        let mut inst = Instance::new(
            name.clone().unwrap_or_default(),
            env,
            logger,
            logging_on != 0,
            interface,
        );
        inst.allow_early_return(early_return_allowed);
        let fail = |msg: &str| {
            inst.error(&format!("{f}: {msg}"));
            std::ptr::null_mut()
        };
        if name.as_ref().is_none_or(|n| n.as_bytes().is_empty()) {
            return fail("instanceName must be a non-empty string");
        }
        if let Some(why) = refuse {
            return fail(&why);
        }
        let expected = instantiation_token();
        // SAFETY: the importer's string.
        let given = unsafe { string(token) }.map(|t| t.to_string_lossy().into_owned());
        if given.as_deref() != Some(expected) {
            return fail(&format!(
                "instantiationToken {} does not match this binary's {expected}: the modelDescription.xml belongs to another build",
                given.as_deref().unwrap_or("NULL")
            ));
        }
        Box::into_raw(Box::new(inst)) as Fmi3Instance
    })
}

/// fmi3InstantiateModelExchange: a new Model Exchange instance, or NULL with a message.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    env: Fmi3InstanceEnvironment,
    logger: Option<LogMessageFn>,
) -> Fmi3Instance {
    // SAFETY: the importer's strings and callback.
    unsafe {
        instantiate(
            Kind {
                f: "fmi3InstantiateModelExchange",
                interface: Interface::ModelExchange,
                refuse: None,
                early_return_allowed: false,
            },
            instance_name,
            token,
            logging_on,
            env,
            logger,
        )
    }
}

/// fmi3InstantiateCoSimulation: a new Co-Simulation instance (no event mode, no intermediate
/// update; early return only at the stroke), or NULL with a message.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    early_return_allowed: Fmi3Boolean,
    _required_intermediate: *const Fmi3ValueReference,
    _n_required_intermediate: usize,
    env: Fmi3InstanceEnvironment,
    logger: Option<LogMessageFn>,
    _intermediate_update: Option<IntermediateUpdateFn>,
) -> Fmi3Instance {
    let refuse = (event_mode_used != 0).then(|| {
        "eventModeUsed = true, but this FMU has no Co-Simulation event mode (hasEventMode = false)"
            .to_string()
    });
    // SAFETY: the importer's strings and callback.
    unsafe {
        instantiate(
            Kind {
                f: "fmi3InstantiateCoSimulation",
                interface: Interface::CoSimulation,
                refuse,
                early_return_allowed: early_return_allowed != 0,
            },
            instance_name,
            token,
            logging_on,
            env,
            logger,
        )
    }
}

/// fmi3InstantiateScheduledExecution: refused (NULL): the FMU offers no Scheduled Execution.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    env: Fmi3InstanceEnvironment,
    logger: Option<LogMessageFn>,
    _clock_update: Option<ClockUpdateFn>,
    _lock: Option<LockPreemptionFn>,
    _unlock: Option<LockPreemptionFn>,
) -> Fmi3Instance {
    // SAFETY: the importer's strings and callback.
    unsafe {
        instantiate(
            Kind {
                f: "fmi3InstantiateScheduledExecution",
                interface: Interface::CoSimulation,
                refuse: Some(
                    "this FMU offers Co-Simulation and Model Exchange, not Scheduled Execution"
                        .into(),
                ),
                early_return_allowed: false,
            },
            instance_name,
            token,
            logging_on,
            env,
            logger,
        )
    }
}

// FMI 3.0 takes the experiment as it enters initialization mode.
common_exports!(Instance, Fmi3Boolean, Func; free fmi3FreeInstance, debug fmi3SetDebugLogging,
    exit fmi3ExitInitializationMode, terminate fmi3Terminate, reset fmi3Reset, event fmi3EnterEventMode,
    continuous fmi3EnterContinuousTimeMode, completed fmi3CompletedIntegratorStep,
    experiment fmi3EnterInitializationMode = EnterInitializationMode => enter_initialization_mode);

/// `time` and the event indicators, the Float64 variables the engine does not hold.
fn special_float64(m: &mut Unit, v: &Var3, phase: Phase) -> Result<f64, crate::engine::CoreError> {
    match v {
        Var3::Indicator(k) => {
            let mut z = [0.0; N_EVENT_INDICATORS];
            m.event_indicators(&mut z, phase)?;
            Ok(z[*k])
        }
        _ => Ok(m.time()),
    }
}

fn no_special<T>(_: &mut Unit, _: &Var3, _: Phase) -> Result<T, crate::engine::CoreError> {
    unreachable!("only Float64 has variables outside the engine")
}

macro_rules! getter {
    ($name:ident, $t:ty, $ty:expr, |$s:ident, $i:ident| $read:expr, $special:expr) => {
        instance_fn!(
            /// Reads variables of one type by value reference (arrays as all their elements).
            $name: Instance, Func::Get(stringify!($name)),
            (vr: *const Fmi3ValueReference, n_vr: usize, values: *mut $t, n_values: usize) => |inst, f| {
                // SAFETY: `vr` and `values` are NULL or the importer's arrays of `n_vr` and
                // `n_values` elements, `values` writable.
                let (Some(vrs), Some(out)) = (unsafe { slice(vr, n_vr) }, unsafe { slice_mut(values, n_values) }) else {
                    return bad_array(inst, f, "valueReferences or values", n_vr.max(n_values));
                };
                inst.get(f, $ty, vrs, out, |$s, $i| $read, $special)
            }
        );
    };
}

getter!(
    fmi3GetFloat64,
    f64,
    Type3::Float64,
    |s, i| s.reals[i],
    special_float64
);
getter!(
    fmi3GetInt32,
    i32,
    Type3::Int32,
    |s, i| s.ints[i],
    no_special
);
getter!(
    fmi3GetInt64,
    i64,
    Type3::Int64,
    |s, i| s.ints[i] as i64,
    no_special
);
getter!(
    fmi3GetBoolean,
    Fmi3Boolean,
    Type3::Boolean,
    |s, i| s.bools[i] as Fmi3Boolean,
    no_special
);
getter!(
    fmi3GetString,
    Fmi3String,
    Type3::String,
    |s, i| s.strings[i].as_ptr(),
    no_special
);

macro_rules! setter {
    ($name:ident, $t:ty, $ty:expr, |$x:ident| $conv:expr) => {
        instance_fn!(
            /// Writes variables of one type by value reference, all checked first.
            $name: Instance, Func::Set(stringify!($name)),
            (vr: *const Fmi3ValueReference, n_vr: usize, values: *const $t, n_values: usize) => |inst, f| {
                // SAFETY: `vr` and `values` are NULL or the importer's arrays of `n_vr` and
                // `n_values` elements.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n_vr) }, unsafe { slice(values, n_values) }) else {
                    return bad_array(inst, f, "valueReferences or values", n_vr.max(n_values));
                };
                inst.set(f, $ty, vrs, vals.len(), |k| { let $x = vals[k]; $conv })
            }
        );
    };
}

setter!(fmi3SetFloat64, f64, Type3::Float64, |x| Value::Real(x));
setter!(fmi3SetInt32, i32, Type3::Int32, |x| Value::Int(x));
setter!(fmi3SetInt64, i64, Type3::Int64, |x| {
    // Out of i32 range: an invalid item either way; saturate so the engine names the value.
    Value::Int(x.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
});
setter!(
    fmi3SetBoolean,
    Fmi3Boolean,
    Type3::Boolean,
    |x| Value::Bool(x != 0)
);

instance_fn!(
    /// fmi3SetString: copies the strings, all checked first.
    fmi3SetString: Instance, Func::Set("fmi3SetString"),
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        values: *const Fmi3String,
        n_values: usize,
    ) => |inst, f| {
        // SAFETY: `vr` and `values` are NULL or the importer's arrays of `n_vr` and
        // `n_values` elements.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n_vr) }, unsafe { slice(values, n_values) }) else {
            return bad_array(inst, f, "valueReferences or values", n_vr.max(n_values));
        };
        let mut strings = Vec::with_capacity(vals.len());
        for &p in vals {
            // SAFETY: a string of the importer's array: NULL or NUL-terminated.
            match unsafe { string(p) } {
                Some(s) => strings.push(s),
                None => return null_arg(inst, f, "a string value"),
            }
        }
        inst.set_strings(vrs, &strings)
    }
);

/// The getters and setters of types this FMU has no variable of: every value reference is
/// unknown; with none, fmi3OK.
macro_rules! no_variables_of_type {
    ($name:ident, $t:ty, $($mutability:tt)+) => {
        /// This FMU has no variable of this type: any value reference is refused.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            n_vr: usize,
            _values: $($mutability)+ $t,
            n_values: usize,
        ) -> Status {
            let f = if stringify!($name).starts_with("fmi3Get") {
                Func::Get(stringify!($name))
            } else {
                Func::Set(stringify!($name))
            };
            // SAFETY: `vr` is NULL or the importer's array of `n_vr` value references.
            let body = |inst: &mut Instance| unsafe { refuse_type(inst, f, vr, n_vr, n_values) };
            // SAFETY: `c` is NULL or the importer's live instance (see `face::boundary`).
            unsafe { boundary::with_instance::<Instance>(c, f, body) }
        }
    };
}

unsafe fn refuse_type(
    inst: &Instance,
    f: Func,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    n_values: usize,
) -> Status {
    // SAFETY: the importer's array of n_vr value references.
    let Some(vrs) = (unsafe { slice(vr, n_vr) }) else {
        return bad_array(inst, f, "valueReferences", n_vr);
    };
    match vrs.first() {
        None if n_values == 0 => Status::Ok,
        None => inst.error(&format!(
            "{}: nValues = {n_values}, but no value references",
            f.name()
        )),
        Some(&v) => match v3::by_vr(v) {
            Some(var) => inst.error(&format!(
                "{}: value reference {v} is {}, a {} variable; this FMU has no variable of this type",
                f.name(),
                var.name(),
                var.ty().name()
            )),
            None => inst.error(&format!("{}: unknown value reference {v}", f.name())),
        },
    }
}

no_variables_of_type!(fmi3GetFloat32, f32, *mut);
no_variables_of_type!(fmi3GetInt8, i8, *mut);
no_variables_of_type!(fmi3GetUInt8, u8, *mut);
no_variables_of_type!(fmi3GetInt16, i16, *mut);
no_variables_of_type!(fmi3GetUInt16, u16, *mut);
no_variables_of_type!(fmi3GetUInt32, u32, *mut);
no_variables_of_type!(fmi3GetUInt64, u64, *mut);
no_variables_of_type!(fmi3SetFloat32, f32, *const);
no_variables_of_type!(fmi3SetInt8, i8, *const);
no_variables_of_type!(fmi3SetUInt8, u8, *const);
no_variables_of_type!(fmi3SetInt16, i16, *const);
no_variables_of_type!(fmi3SetUInt16, u16, *const);
no_variables_of_type!(fmi3SetUInt32, u32, *const);
no_variables_of_type!(fmi3SetUInt64, u64, *const);

instance_fn!(
    /// fmi3GetBinary: this FMU has no Binary variable.
    fmi3GetBinary: Instance, Func::Get("fmi3GetBinary"),
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        _sizes: *mut usize,
        _values: *mut Fmi3Binary,
        n_values: usize,
    ) => |inst, f|
        // SAFETY: `vr` is NULL or the importer's array of `n_vr` value references.
        unsafe { refuse_type(inst, f, vr, n_vr, n_values) }
);

instance_fn!(
    /// fmi3SetBinary: this FMU has no Binary variable.
    fmi3SetBinary: Instance, Func::Set("fmi3SetBinary"),
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        _sizes: *const usize,
        _values: *const Fmi3Binary,
        n_values: usize,
    ) => |inst, f|
        // SAFETY: `vr` is NULL or the importer's array of `n_vr` value references.
        unsafe { refuse_type(inst, f, vr, n_vr, n_values) }
);

instance_fn!(
    /// fmi3GetClock: this FMU has no clock.
    fmi3GetClock: Instance, Func::Get("fmi3GetClock"),
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        _values: *mut Fmi3Clock,
    ) => |inst, f|
        // SAFETY: `vr` is NULL or the importer's array of `n_vr` value references.
        unsafe { refuse_type(inst, f, vr, n_vr, 0) }
);

instance_fn!(
    /// fmi3SetClock: this FMU has no clock.
    fmi3SetClock: Instance, Func::Set("fmi3SetClock"),
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        _values: *const Fmi3Clock,
    ) => |inst, f|
        // SAFETY: `vr` is NULL or the importer's array of `n_vr` value references.
        unsafe { refuse_type(inst, f, vr, n_vr, 0) }
);

/// A function of a capability this FMU does not offer: fmi3Error naming the capability.
unsafe fn not_offered(c: Fmi3Instance, name: &'static str, capability: &str) -> Status {
    let f = Func::NotOffered(name);
    let body = |inst: &mut Instance| {
        inst.error(&format!("{name}: not offered by this FMU ({capability})"))
    };
    // SAFETY: `c` is NULL or the importer's live instance (see `face::boundary`).
    unsafe { boundary::with_instance::<Instance>(c, f, body) }
}

/// fmi3GetNumberOfVariableDependencies: not offered (providesPerElementDependencies = false).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: Fmi3Instance,
    _vr: Fmi3ValueReference,
    _n: *mut usize,
) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3GetNumberOfVariableDependencies",
            "providesPerElementDependencies = false; the ModelStructure lists the dependencies",
        )
    }
}

/// fmi3GetVariableDependencies: not offered (providesPerElementDependencies = false).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: Fmi3Instance,
    _dependent: Fmi3ValueReference,
    _element_of_dependent: *mut usize,
    _independents: *mut Fmi3ValueReference,
    _element_of_independents: *mut usize,
    _kinds: *mut i32,
    _n: usize,
) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3GetVariableDependencies",
            "providesPerElementDependencies = false; the ModelStructure lists the dependencies",
        )
    }
}

/// fmi3GetAdjointDerivative: not offered (providesAdjointDerivatives = false).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    c: Fmi3Instance,
    _unknowns: *const Fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const Fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const f64,
    _n_seed: usize,
    _sensitivity: *mut f64,
    _n_sensitivity: usize,
) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3GetAdjointDerivative",
            "providesAdjointDerivatives = false; use fmi3GetDirectionalDerivative",
        )
    }
}

/// fmi3EnterConfigurationMode: not offered (no structural parameters).
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: Fmi3Instance) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3EnterConfigurationMode",
            "it has no structural parameters",
        )
    }
}

/// fmi3ExitConfigurationMode: not offered (no structural parameters).
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: Fmi3Instance) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3ExitConfigurationMode",
            "it has no structural parameters",
        )
    }
}

macro_rules! clock_function {
    ($name:ident, $($arg:ident: $t:ty),*) => {
        /// A clock function: not offered (this FMU has no clocks).
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, $($arg: $t),*) -> Status {
            $(let _ = $arg;)*
            // SAFETY: the importer's instance.
            unsafe { not_offered(c, stringify!($name), "it has no clocks") }
        }
    };
}

clock_function!(fmi3GetIntervalDecimal, vr: *const u32, n: usize, intervals: *mut f64, qualifiers: *mut i32);
clock_function!(fmi3GetIntervalFraction, vr: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut i32);
clock_function!(fmi3GetShiftDecimal, vr: *const u32, n: usize, shifts: *mut f64);
clock_function!(fmi3GetShiftFraction, vr: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64);
clock_function!(fmi3SetIntervalDecimal, vr: *const u32, n: usize, intervals: *const f64);
clock_function!(fmi3SetIntervalFraction, vr: *const u32, n: usize, counters: *const u64, resolutions: *const u64);
clock_function!(fmi3SetShiftDecimal, vr: *const u32, n: usize, shifts: *const f64);
clock_function!(fmi3SetShiftFraction, vr: *const u32, n: usize, counters: *const u64, resolutions: *const u64);
clock_function!(fmi3ActivateModelPartition, clock: u32, time: f64);

/// fmi3EvaluateDiscreteStates: not offered (providesEvaluateDiscreteStates = false).
#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: Fmi3Instance) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3EvaluateDiscreteStates",
            "providesEvaluateDiscreteStates = false",
        )
    }
}

/// fmi3EnterStepMode: not offered (hasEventMode = false: an instance is in Step Mode after
/// initialization).
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Status {
    // SAFETY: the importer's instance.
    unsafe {
        not_offered(
            c,
            "fmi3EnterStepMode",
            "hasEventMode = false: after fmi3ExitInitializationMode the instance is in Step Mode",
        )
    }
}

instance_fn!(
    /// fmi3GetDirectionalDerivative: exact partial derivatives (Model Exchange).
    fmi3GetDirectionalDerivative: Instance, Func::GetDirectionalDerivative,
    (
        unknowns: *const Fmi3ValueReference,
        n_unknowns: usize,
        knowns: *const Fmi3ValueReference,
        n_knowns: usize,
        seed: *const f64,
        n_seed: usize,
        sensitivity: *mut f64,
        n_sensitivity: usize,
    ) => |inst, f| {
        let (what, seed, sensitivity) = ("unknowns, knowns, seed or sensitivity", (seed, n_seed), (sensitivity, n_sensitivity));
        // SAFETY: each pointer is NULL or the importer's array of as many elements as its
        // length says, the sensitivity writable.
        let arrays = unsafe { boundary::directional_arrays(inst, f, what, (unknowns, n_unknowns), (knowns, n_knowns), seed, sensitivity) };
        arrays.map_or_else(|s| s, |(u, k, s, out)| inst.directional_derivative(u, k, s, out))
    }
);

instance_fn!(
    /// fmi3GetOutputDerivatives: exact first derivatives of the Float64 outputs.
    fmi3GetOutputDerivatives: Instance, Func::GetOutputDerivatives,
    (
        vr: *const Fmi3ValueReference,
        n_vr: usize,
        orders: *const i32,
        values: *mut f64,
        n_values: usize,
    ) => |inst, f| {
        // SAFETY: `vr` and `orders` are NULL or the importer's arrays of `n_vr` elements,
        // `values` NULL or its writable array of `n_values`.
        let (Some(vrs), Some(ord), Some(out)) =
            (unsafe { (slice(vr, n_vr), slice(orders, n_vr), slice_mut(values, n_values)) })
        else {
            return bad_array(
                inst,
                f,
                "valueReferences, orders or values",
                n_vr.max(n_values),
            );
        };
        inst.output_derivatives(vrs, ord, out)
    }
);

/// Writes `v` through an output pointer the importer may not have passed.
unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() {
        // SAFETY: a non-NULL pointer to the importer's variable.
        unsafe { *p = v }
    }
}

instance_fn!(
    /// fmi3DoStep: one communication step; leaving the stroke sets terminateSimulation (and
    /// earlyReturn where allowed), with lastSuccessfulTime where the run stopped.
    fmi3DoStep: Instance, Func::DoStep,
    (
        t: f64,
        h: f64,
        _no_set_prior: Fmi3Boolean,
        event_handling_needed: *mut Fmi3Boolean,
        terminate_simulation: *mut Fmi3Boolean,
        early_return: *mut Fmi3Boolean,
        last_successful_time: *mut f64,
    ) => |inst, f| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return null_arg(
                inst,
                f,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
            );
        }
        let mut r = StepResult {
            terminate: false,
            early_return: false,
            last_successful_time: t,
        };
        let s = inst.do_step(t, h, &mut r);
        // SAFETY: pointers to the importer's variables (checked non-NULL above).
        unsafe {
            put(event_handling_needed, FMI3_FALSE);
            put(terminate_simulation, r.terminate as Fmi3Boolean);
            put(early_return, r.early_return as Fmi3Boolean);
            put(last_successful_time, r.last_successful_time);
        }
        s
    }
);

// ---- Model Exchange ----

instance_fn!(
    /// fmi3UpdateDiscreteStates: samples, controller ticks and the stroke check at an event.
    fmi3UpdateDiscreteStates: Instance, Func::UpdateDiscreteStates,
    (
        discrete_states_need_update: *mut Fmi3Boolean,
        terminate_simulation: *mut Fmi3Boolean,
        nominals_changed: *mut Fmi3Boolean,
        values_changed: *mut Fmi3Boolean,
        next_event_time_defined: *mut Fmi3Boolean,
        next_event_time: *mut f64,
    ) => |inst, f| {
        let ptrs = [
            discrete_states_need_update,
            terminate_simulation,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ];
        if ptrs.iter().any(|p| p.is_null()) || next_event_time.is_null() {
            return null_arg(inst, f, "an output argument");
        }
        let mut u = DiscreteUpdate::default();
        let s = inst.update_discrete_states(&mut u);
        let defined = u.next_event_time.is_some() as Fmi3Boolean;
        // SAFETY: pointers to the importer's variables (checked non-NULL above).
        unsafe {
            put(discrete_states_need_update, FMI3_FALSE);
            put(terminate_simulation, u.terminate as Fmi3Boolean);
            put(nominals_changed, FMI3_FALSE);
            put(values_changed, FMI3_FALSE);
            put(next_event_time_defined, defined);
            put(next_event_time, u.next_event_time.unwrap_or(0.0));
        }
        s
    }
);

instance_fn!(
    /// fmi3SetTime: the integrator's time.
    fmi3SetTime: Instance, Func::SetTime, (time: f64) => |inst, f| inst.set_time(f, time)
);
reals_in!(
    /// fmi3SetContinuousStates: the integrator's states, all finite.
    fmi3SetContinuousStates: Instance, Func::SetContinuousStates, "continuousStates", set_continuous_states
);
reals_out!(
    /// fmi3GetContinuousStateDerivatives; fmi3Discard where the mechanism cannot be evaluated.
    fmi3GetContinuousStateDerivatives: Instance, Func::Evaluate("fmi3GetContinuousStateDerivatives"), "derivatives", N_STATES, derivatives
);
reals_out!(
    /// fmi3GetEventIndicators: d - delta and d + delta.
    fmi3GetEventIndicators: Instance, Func::Evaluate("fmi3GetEventIndicators"), "eventIndicators", N_EVENT_INDICATORS, event_indicators
);
reals_out!(
    /// fmi3GetContinuousStates.
    fmi3GetContinuousStates: Instance, Func::GetContinuousStates, "continuousStates", N_STATES, continuous_states
);
reals_out!(
    /// fmi3GetNominalsOfContinuousStates: m, m/s, N, V scales of the states.
    fmi3GetNominalsOfContinuousStates: Instance, Func::GetNominalsOfContinuousStates, "nominals", N_STATES, nominals
);

/// Writes a count through the importer's pointer.
unsafe fn number_of(c: Fmi3Instance, name: &'static str, p: *mut usize, n: usize) -> Status {
    let f = Func::GetNumberOf(name);
    let body = |inst: &mut Instance| {
        if p.is_null() {
            return null_arg(inst, f, "the count");
        }
        // SAFETY: a non-NULL pointer to the importer's size_t.
        unsafe { put(p, n) };
        Status::Ok
    };
    // SAFETY: `c` is NULL or the importer's live instance (see `face::boundary`).
    unsafe { boundary::with_instance::<Instance>(c, f, body) }
}

/// fmi3GetNumberOfEventIndicators: 2.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: Fmi3Instance, n: *mut usize) -> Status {
    // SAFETY: the importer's instance and pointer.
    unsafe { number_of(c, "fmi3GetNumberOfEventIndicators", n, N_EVENT_INDICATORS) }
}

/// fmi3GetNumberOfContinuousStates: 8.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: Fmi3Instance, n: *mut usize) -> Status {
    // SAFETY: the importer's instance and pointer.
    unsafe { number_of(c, "fmi3GetNumberOfContinuousStates", n, N_STATES) }
}

// ---- FMU states ----

fmu_state_exports!(Instance, Fmi3Byte; get fmi3GetFMUState = Func::FmuState("fmi3GetFMUState");
    set fmi3SetFMUState = Func::FmuState("fmi3SetFMUState");
    free fmi3FreeFMUState = Func::FmuState("fmi3FreeFMUState");
    size fmi3SerializedFMUStateSize = Func::FmuState("fmi3SerializedFMUStateSize");
    serialize fmi3SerializeFMUState = Func::FmuState("fmi3SerializeFMUState");
    deserialize fmi3DeserializeFMUState = Func::FmuState("fmi3DeserializeFMUState"));
