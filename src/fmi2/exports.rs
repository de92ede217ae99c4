//! The exported FMI 2.0 functions, Co-Simulation and Model Exchange. Each one turns the
//! component pointer into an [`Instance`], checks the call against the state table and its
//! arguments, calls one method, and returns its status. Panics are caught here and become
//! fmi2Fatal.
//!
//! Where `unsafe` lives: this file (pointers and arrays from the importer, each use marked
//! with its own SAFETY reason), the boundary every face runs on ([`crate::face::boundary`]:
//! the instance handle and the argument helpers), the FMU-state handles
//! ([`crate::fmu_state::Handles`]: the boxes behind them), and the one call of the importer's
//! logger ([`crate::face::Face::emit`]).
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]

use super::instance::Instance;
use super::states::Func;
use super::types::*;
use crate::engine::values::Value;
use crate::engine::Interface;
use crate::face::boundary::{self, bad_array, null_arg};
use crate::face::Boundary;
use crate::ffi::{slice, slice_mut};
use crate::log::Category;
use crate::model_description;
use crate::sim::{N_EVENT_INDICATORS, N_STATES};
use crate::unit::Kind;
use crate::variables::BaseType;
use crate::{common_exports, ffi_fn, fmu_state_exports, instance_fn, reals_in, reals_out};
use std::ffi::{c_char, c_int, CStr, CString};

static TYPES_PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

/// fmi2GetTypesPlatform: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

/// fmi2GetVersion: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

/// Decodes a resource URI (`file:/`, `file:///`, `file://localhost/`, percent-encoded) into a
/// path. Returns None for other forms.
pub fn resource_path(uri: &str) -> Option<String> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .or_else(|| uri.strip_prefix("file:///"))
        .or_else(|| uri.strip_prefix("file:/"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len() + 1);
    out.push(b'/');
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

ffi_fn! {
    /// fmi2Instantiate: a new Co-Simulation or Model Exchange instance, or NULL with a message.
    fn fmi2Instantiate(
        instance_name: Fmi2String,
        fmu_type: c_int,
        guid: Fmi2String,
        resource_location: Fmi2String,
        functions: *const CallbackFunctions,
        _visible: Fmi2Boolean,
        logging_on: Fmi2Boolean,
    ) -> Fmi2Component {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, points to the importer's callback struct.
        let cb = unsafe { &*functions };
        let Some(logger) = cb.logger else {
            return std::ptr::null_mut();
        };
        let env = cb.component_environment;
        let name = if instance_name.is_null() {
            CString::default()
        } else {
            // SAFETY: a NUL-terminated string from the importer.
            unsafe { CStr::from_ptr(instance_name) }.to_owned()
        };
        let interface = match fmu_type {
            FMI2_CO_SIMULATION => Some(Interface::CoSimulation),
            FMI2_MODEL_EXCHANGE => Some(Interface::ModelExchange),
            _ => None,
        };
        let given = if guid.is_null() {
            None
        } else {
            // SAFETY: a NUL-terminated string from the importer.
            Some(
                unsafe { CStr::from_ptr(guid) }
                    .to_string_lossy()
                    .into_owned(),
            )
        };
        // The GUID says which model of this library is meant: the plant's or DEController's.
        let kind = if given.as_deref() == Some(model_description::controller::guid()) {
            Kind::Controller
        } else {
            Kind::Plant
        };
        let inst = Instance::new(
            name,
            env,
            logger,
            logging_on != 0,
            kind,
            interface.unwrap_or(Interface::CoSimulation),
        );
        let fail = |msg: &str| {
            inst.error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if instance_name.is_null() || inst.name().as_bytes().is_empty() {
            return fail("instanceName must be a non-empty string");
        }
        if interface.is_none() {
            return fail(&format!(
                "fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
            ));
        }
        let expected = model_description::guid();
        if kind == Kind::Plant && given.as_deref() != Some(expected) {
            return fail(&format!(
                "fmuGUID {} does not match this binary's {expected}: the modelDescription.xml belongs to another build",
                given.as_deref().unwrap_or("NULL")
            ));
        }
        if kind == Kind::Controller && interface == Some(Interface::ModelExchange) {
            return fail(&format!(
                "{} is a Co-Simulation FMU; it has no Model Exchange interface",
                kind.name()
            ));
        }
        if !resource_location.is_null() {
            // SAFETY: a NUL-terminated string from the importer.
            let uri = unsafe { CStr::from_ptr(resource_location) }.to_string_lossy();
            if resource_path(&uri).is_none() {
                inst.log(
                    Status::Warning,
                    Category::Warning,
                    &format!("fmi2Instantiate: fmuResourceLocation \"{uri}\" is not a file URI; this FMU needs no resources"),
                );
            }
        }
        Box::into_raw(Box::new(inst)) as Fmi2Component
    }
}

common_exports!(Instance, Fmi2Boolean, Func; free fmi2FreeInstance, debug fmi2SetDebugLogging,
    exit fmi2ExitInitializationMode, terminate fmi2Terminate, reset fmi2Reset, event fmi2EnterEventMode,
    continuous fmi2EnterContinuousTimeMode, completed fmi2CompletedIntegratorStep,
    experiment fmi2SetupExperiment = SetupExperiment => setup_experiment);

instance_fn!(
    /// fmi2EnterInitializationMode.
    fmi2EnterInitializationMode: Instance, Func::EnterInitializationMode,
    () => |inst, f| inst.enter_initialization_mode()
);

/// The value references and the output array of a getter, or the refusal of a NULL array.
///
/// # Safety
/// `vr` and `value` are NULL or point to `n` elements, `value` writable, for `'a`.
unsafe fn get_arrays<'a, T>(
    inst: &Instance,
    f: Func,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut T,
) -> Result<(&'a [u32], &'a mut [T]), Status> {
    // SAFETY: the caller's contract.
    match unsafe { (slice(vr, n), slice_mut(value, n)) } {
        (Some(vrs), Some(out)) => Ok((vrs, out)),
        _ => Err(bad_array(inst, f, "vr or value", n)),
    }
}

macro_rules! getter {
    ($name:ident, $func:expr, $t:ty, $base:expr, |$inst:ident, $i:ident| $read:expr) => {
        instance_fn!(
            /// Reads variables of one base type by value reference.
            $name: Instance, $func, (vr: *const Fmi2ValueReference, n: usize, value: *mut $t) => |inst, f| {
                // SAFETY: `vr` and `value` are NULL or the importer's arrays of `n` elements.
                match unsafe { get_arrays(inst, f, vr, n, value) } {
                    Ok((vrs, out)) => inst.get(f, vrs, out, $base, |$inst, $i| $read),
                    Err(s) => s,
                }
            }
        );
    };
}

instance_fn!(
    /// fmi2GetReal: reads Real variables by value reference ([`Instance::get_reals`]).
    fmi2GetReal: Instance, Func::GetReal, (vr: *const Fmi2ValueReference, n: usize, value: *mut f64) => |inst, f| {
        // SAFETY: `vr` and `value` are NULL or the importer's arrays of `n` elements.
        match unsafe { get_arrays(inst, f, vr, n, value) } {
            Ok((vrs, out)) => inst.get_reals(vrs, out),
            Err(s) => s,
        }
    }
);
getter!(
    fmi2GetInteger,
    Func::GetInteger,
    Fmi2Integer,
    BaseType::Integer,
    |s, i| s.ints[i]
);
getter!(
    fmi2GetBoolean,
    Func::GetBoolean,
    Fmi2Boolean,
    BaseType::Boolean,
    |s, i| s.bools[i] as Fmi2Boolean
);
getter!(
    fmi2GetString,
    Func::GetString,
    Fmi2String,
    BaseType::String,
    |s, i| s.strings[i].as_ptr()
);

macro_rules! setter {
    ($name:ident, $func:expr, $t:ty, $base:expr, |$x:ident| $conv:expr) => {
        instance_fn!(
            /// Writes variables of one base type by value reference, all checked first.
            $name: Instance, $func, (vr: *const Fmi2ValueReference, n: usize, value: *const $t) => |inst, f| {
                // SAFETY: `vr` and `value` are NULL or the importer's arrays of `n` elements.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(value, n) }) else {
                    return bad_array(inst, f, "vr or value", n);
                };
                inst.set(f, vrs, |k| { let $x = vals[k]; $conv }, $base)
            }
        );
    };
}

setter!(fmi2SetReal, Func::SetReal, f64, BaseType::Real, |x| {
    Value::Real(x)
});
setter!(
    fmi2SetInteger,
    Func::SetInteger,
    Fmi2Integer,
    BaseType::Integer,
    |x| Value::Int(x)
);
setter!(
    fmi2SetBoolean,
    Func::SetBoolean,
    Fmi2Boolean,
    BaseType::Boolean,
    |x| Value::Bool(x != 0)
);

instance_fn!(
    /// fmi2SetString: copies the strings, all checked first.
    fmi2SetString: Instance, Func::SetString,
    (vr: *const Fmi2ValueReference, n: usize, value: *const Fmi2String) => |inst, f| {
        // SAFETY: `vr` and `value` are NULL or the importer's arrays of `n` elements.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(value, n) }) else {
            return bad_array(inst, Func::SetString, "vr or value", n);
        };
        let mut strings = Vec::with_capacity(n);
        for &p in vals {
            if p.is_null() {
                return null_arg(inst, Func::SetString, "a string value");
            }
            // SAFETY: a non-NULL string of the importer's array, NUL-terminated.
            strings.push(unsafe { CStr::from_ptr(p) }.to_owned());
        }
        inst.set_strings(vrs, &strings)
    }
);

instance_fn!(
    /// fmi2SetRealInputDerivatives: derivatives of delta_in, delta_dot_in, F_ext_in over the next step.
    fmi2SetRealInputDerivatives: Instance, Func::SetRealInputDerivatives,
    (
        vr: *const Fmi2ValueReference,
        n: usize,
        order: *const Fmi2Integer,
        value: *const f64,
    ) => |inst, f| {
        // SAFETY: `vr`, `order` and `value` are NULL or the importer's arrays of `n` elements.
        let (Some(vrs), Some(orders), Some(vals)) =
            (unsafe { (slice(vr, n), slice(order, n), slice(value, n)) })
        else {
            return bad_array(inst, f, "vr, order or value", n);
        };
        inst.set_input_derivatives(vrs, orders, vals)
    }
);

instance_fn!(
    /// fmi2GetRealOutputDerivatives: exact first derivatives of the Real outputs.
    fmi2GetRealOutputDerivatives: Instance, Func::GetRealOutputDerivatives,
    (
        vr: *const Fmi2ValueReference,
        n: usize,
        order: *const Fmi2Integer,
        value: *mut f64,
    ) => |inst, f| {
        // SAFETY: `vr`, `order` and `value` are NULL or the importer's arrays of `n` elements,
        // `value` writable.
        let (Some(vrs), Some(orders), Some(out)) =
            (unsafe { (slice(vr, n), slice(order, n), slice_mut(value, n)) })
        else {
            return bad_array(inst, f, "vr, order or value", n);
        };
        inst.get_output_derivatives(vrs, orders, out)
    }
);

instance_fn!(
    /// fmi2GetDirectionalDerivative: exact partial derivatives (Model Exchange).
    fmi2GetDirectionalDerivative: Instance, Func::GetDirectionalDerivative,
    (
        unknown: *const Fmi2ValueReference,
        n_unknown: usize,
        known: *const Fmi2ValueReference,
        n_known: usize,
        dv_known: *const f64,
        dv_unknown: *mut f64,
    ) => |inst, f| {
        let what = "vUnknown_ref, vKnown_ref, dvKnown or dvUnknown";
        // SAFETY: each pointer is NULL or the importer's array, dvKnown of one element per
        // known, dvUnknown (writable) of one per unknown.
        match unsafe { boundary::directional_arrays(inst, f, what, (unknown, n_unknown), (known, n_known), (dv_known, n_known), (dv_unknown, n_unknown)) } {
            Ok(arrays) => inst.directional_derivative(arrays),
            Err(s) => s,
        }
    }
);

fmu_state_exports!(Instance, Fmi2Byte; get fmi2GetFMUstate = Func::GetFmuState;
    set fmi2SetFMUstate = Func::SetFmuState; free fmi2FreeFMUstate = Func::FreeFmuState;
    size fmi2SerializedFMUstateSize = Func::SerializedFmuStateSize;
    serialize fmi2SerializeFMUstate = Func::SerializeFmuState;
    deserialize fmi2DeSerializeFMUstate = Func::DeSerializeFmuState);

instance_fn!(
    /// fmi2DoStep: one communication step (Co-Simulation).
    fmi2DoStep: Instance, Func::DoStep,
    (t: f64, h: f64, _no_set_prior: Fmi2Boolean) => |inst, f| inst.do_step(t, h)
);

instance_fn!(
    /// fmi2CancelStep: refused, steps are synchronous.
    fmi2CancelStep: Instance, Func::CancelStep,
    () => |inst, f| inst.error("fmi2CancelStep: steps are not asynchronous")
);

instance_fn!(
    /// fmi2GetStatus: fmi2DoStepStatus.
    fmi2GetStatus: Instance, Func::GetStatus, (kind: c_int, value: *mut c_int) => |inst, f| {
        if value.is_null() {
            return null_arg(inst, Func::GetStatus, "value");
        }
        match kind {
            FMI2_DO_STEP_STATUS => {
                let status = inst.last_step_status() as c_int;
                // SAFETY: a non-NULL pointer to the importer's fmi2Status.
                unsafe { *value = status };
                Status::Ok
            }
            _ => status_kind_mismatch(inst, Func::GetStatus, kind, "fmi2DoStepStatus"),
        }
    }
);

fn status_kind_mismatch(inst: &Instance, f: Func, kind: c_int, valid: &str) -> Status {
    if (0..=3).contains(&kind) {
        inst.log(
            Status::Discard,
            Category::Discard,
            &format!(
                "{}: status kind {kind} is not provided by this function (it provides {valid})",
                f.name()
            ),
        );
        Status::Discard
    } else {
        inst.error(&format!("{}: {kind} is not an fmi2StatusKind", f.name()))
    }
}

instance_fn!(
    /// fmi2GetRealStatus: fmi2LastSuccessfulTime.
    fmi2GetRealStatus: Instance, Func::GetRealStatus, (kind: c_int, value: *mut f64) => |inst, f| {
        if value.is_null() {
            return null_arg(inst, Func::GetRealStatus, "value");
        }
        match kind {
            FMI2_LAST_SUCCESSFUL_TIME => {
                let time = inst.last_successful_time();
                // SAFETY: a non-NULL pointer to the importer's fmi2Real.
                unsafe { *value = time };
                Status::Ok
            }
            _ => {
                status_kind_mismatch(inst, Func::GetRealStatus, kind, "fmi2LastSuccessfulTime")
            }
        }
    }
);

instance_fn!(
    /// fmi2GetIntegerStatus: no status kind.
    fmi2GetIntegerStatus: Instance, Func::GetIntegerStatus,
    (kind: c_int, value: *mut c_int) => |inst, f| {
        if value.is_null() {
            return null_arg(inst, Func::GetIntegerStatus, "value");
        }
        status_kind_mismatch(inst, Func::GetIntegerStatus, kind, "no status kind")
    }
);

instance_fn!(
    /// fmi2GetBooleanStatus: fmi2Terminated.
    fmi2GetBooleanStatus: Instance, Func::GetBooleanStatus,
    (kind: c_int, value: *mut Fmi2Boolean) => |inst, f| {
        if value.is_null() {
            return null_arg(inst, Func::GetBooleanStatus, "value");
        }
        match kind {
            FMI2_TERMINATED => {
                let terminated = if inst.terminated() { FMI2_TRUE } else { FMI2_FALSE };
                // SAFETY: a non-NULL pointer to the importer's fmi2Boolean.
                unsafe { *value = terminated };
                Status::Ok
            }
            _ => status_kind_mismatch(inst, Func::GetBooleanStatus, kind, "fmi2Terminated"),
        }
    }
);

instance_fn!(
    /// fmi2GetStringStatus: no status kind.
    fmi2GetStringStatus: Instance, Func::GetStringStatus,
    (kind: c_int, value: *mut Fmi2String) => |inst, f| {
        if value.is_null() {
            return null_arg(inst, Func::GetStringStatus, "value");
        }
        status_kind_mismatch(
            inst,
            Func::GetStringStatus,
            kind,
            "no status kind; steps are never pending",
        )
    }
);

// ---- Model Exchange ----

instance_fn!(
    /// fmi2NewDiscreteStates: samples, controller ticks and the stroke check at an event.
    fmi2NewDiscreteStates: Instance, Func::NewDiscreteStates, (info: *mut EventInfo) => |inst, f| {
        if info.is_null() {
            return null_arg(inst, f, "fmi2EventInfo");
        }
        // SAFETY: a non-NULL pointer to the importer's fmi2EventInfo.
        let info = unsafe { &mut *info };
        inst.new_discrete_states(info)
    }
);

reals_in!(
    /// fmi2SetContinuousStates: the integrator's states, all finite.
    fmi2SetContinuousStates: Instance, Func::SetContinuousStates, "x", set_continuous_states
);
instance_fn!(
    /// fmi2SetTime: the integrator's time.
    fmi2SetTime: Instance, Func::SetTime, (time: f64) => |inst, f| inst.set_time(f, time)
);
reals_out!(
    /// fmi2GetDerivatives: the state derivatives; fmi2Discard where the mechanism cannot be evaluated.
    fmi2GetDerivatives: Instance, Func::GetDerivatives, "derivatives", N_STATES, derivatives
);
reals_out!(
    /// fmi2GetEventIndicators: d - delta and d + delta.
    fmi2GetEventIndicators: Instance, Func::GetEventIndicators, "eventIndicators", N_EVENT_INDICATORS, event_indicators
);
reals_out!(
    /// fmi2GetContinuousStates.
    fmi2GetContinuousStates: Instance, Func::GetContinuousStates, "x", N_STATES, continuous_states
);
reals_out!(
    /// fmi2GetNominalsOfContinuousStates: m, m/s, N, V scales of the states.
    fmi2GetNominalsOfContinuousStates: Instance, Func::GetNominalsOfContinuousStates, "x_nominal", N_STATES, nominals
);

#[cfg(test)]
mod tests {
    use super::resource_path;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources").as_deref(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(resource_path("file:/tmp/x").as_deref(), Some("/tmp/x"));
        assert_eq!(
            resource_path("file://localhost/tmp/x").as_deref(),
            Some("/tmp/x")
        );
        assert_eq!(resource_path("http://host/x"), None);
        assert_eq!(resource_path("file:///bad%zz"), None);
    }
}
