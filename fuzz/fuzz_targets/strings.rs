//! Fuzz target 3: the string arguments of the C API: instance name, GUID, resource URI,
//! fmi2SetString values and fmi2SetDebugLogging categories.
//!
//! Input: a flags byte (bit 0 instanceName NULL; bits 1-2 the GUID: this binary's, this
//! binary's with one byte changed, arbitrary bytes, NULL; bit 3 resource URI NULL; bit 4
//! loggingOn; bit 5 fmuType Model Exchange), then length-prefixed byte strings: the name, the
//! GUID edit or bytes, the URI, the categories, then (value reference, string) pairs for
//! fmi2SetString. Each string is cut at its first NUL byte, as C would read it.
//!
//! Oracle: fmi2Instantiate succeeds exactly when the name is non-empty and the GUID is one of
//! this binary's (DEActuator.fmu's, for Co-Simulation and Model Exchange, or DEController.fmu's,
//! for Co-Simulation, whose instance is then freed), whatever the URI
//! (`common::oracle::instantiation_accepted`); every logger call carries this
//! instance's componentEnvironment and instance name, a declared category, and a message whose
//! '%' and '#' are escaped (FMI 2.0 section 2.1.5); fmi2SetString sets exactly the String
//! variables and nothing else, and fmi2GetString returns the bytes set; a message about the
//! instance still carries the label set; fmi2Reset restores the start value; categories are
//! accepted exactly when all are declared.
#![no_main]

use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::model_description;
use de_actuator::variables::{by_vr, vr, BaseType, VARIABLES};
use de_actuator_fuzz::{
    categories_declared, check_log, check_refusal_message, cstring, identity_bytes, unescape,
    Reader, Recorder,
};
use libfuzzer_sys::fuzz_target;
use std::ffi::{CStr, CString};
use std::ptr;

fn get_label(c: Fmi2Component) -> Vec<u8> {
    let mut p: Fmi2String = ptr::null();
    assert_eq!(
        unsafe { fmi2GetString(c, &vr::LABEL, 1, &mut p) },
        Status::Ok
    );
    assert!(!p.is_null());
    unsafe { CStr::from_ptr(p) }.to_bytes().to_vec()
}

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let flags = r.u8();
    let name = cstring(r.bytes(64));
    let guid_ok = model_description::guid().as_bytes().to_vec();
    let guid_bytes = identity_bytes(&mut r, (flags >> 1) & 3, &guid_ok);
    let guid = guid_bytes.map(cstring);
    let uri = cstring(r.bytes(96));
    let n_cats = r.u8() % 4;
    let cats: Vec<CString> = (0..n_cats).map(|_| cstring(r.bytes(24))).collect();
    let name_null = flags & 1 == 1;
    let uri_null = flags & 8 != 0;
    let logging_on = (flags & 16 != 0) as Fmi2Boolean;
    let fmu_type = if flags & 32 != 0 {
        FMI2_MODEL_EXCHANGE
    } else {
        FMI2_CO_SIMULATION
    };

    // The resource URI decoder alone: never a panic; a path is absolute.
    if let Some(p) = fmi2_resource_path(&uri) {
        assert!(p.starts_with('/'), "{p}");
    }

    let expected_name = if name_null {
        vec![]
    } else {
        name.as_bytes().to_vec()
    };
    let rec = Recorder::new(&expected_name);
    let cb = rec.callbacks(None);
    let c = unsafe {
        fmi2Instantiate(
            if name_null {
                ptr::null()
            } else {
                name.as_ptr()
            },
            fmu_type,
            guid.as_ref().map_or(ptr::null(), |g| g.as_ptr()),
            if uri_null { ptr::null() } else { uri.as_ptr() },
            &cb,
            0,
            logging_on,
        )
    };
    // Both interfaces are in the modelDescription.
    let should = de_actuator_fuzz::common::oracle::instantiation_accepted(
        (!name_null).then_some(name.as_bytes()),
        guid.as_ref().map(|g| g.as_bytes()),
        fmu_type == FMI2_MODEL_EXCHANGE,
    );
    assert_eq!(!c.is_null(), should, "fmi2Instantiate");
    if !c.is_null() && guid.as_ref().map(|g| g.as_bytes()) != Some(&guid_ok[..]) {
        // DEController.fmu's GUID: the same binary instantiates the controller, whose string
        // arguments are not this target's (it has no label); the logger rules still hold.
        unsafe { fmi2FreeInstance(c) };
        check_log(&rec);
        return;
    }
    if c.is_null() {
        let m = rec.messages();
        assert!(
            m.iter().any(|m| m.status == Status::Error as i32),
            "refused without a message"
        );
        check_log(&rec);
        return;
    }

    // fmi2SetString in instantiated: only String variables, and each value kept as given.
    let mut label = Vec::new();
    while !r.is_empty() {
        let v = match r.u8() {
            0..=127 => vr::LABEL,
            128..=223 => VARIABLES[r.u8() as usize % VARIABLES.len()].vr,
            _ => r.u32(),
        };
        let text = cstring(r.bytes(200));
        let p = text.as_ptr();
        let s = unsafe { fmi2SetString(c, &v, 1, &p) };
        let is_string = by_vr(v).is_some_and(|x| x.kind.base_type() == BaseType::String);
        assert_eq!(s == Status::Ok, is_string, "fmi2SetString vr {v}: {s:?}");
        if is_string {
            label = text.as_bytes().to_vec();
        }
    }
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
    }
    assert_eq!(get_label(c), label);

    // A refused call is logged, and the message still carries the label, unescaped intact.
    assert_eq!(unsafe { fmi2DoStep(c, 0.0, 1e-3, 1) }, Status::Error);
    let last = rec
        .messages()
        .last()
        .cloned()
        .expect("a refused call is logged");
    check_refusal_message(&unescape(&last.text), &last.text, b"fmi2DoStep", &label);

    // Categories: accepted exactly when every one is declared.
    let ptrs: Vec<Fmi2String> = cats.iter().map(|s| s.as_ptr()).collect();
    let s = unsafe { fmi2SetDebugLogging(c, 1, ptrs.len(), ptrs.as_ptr()) };
    assert_eq!(
        s == Status::Ok,
        categories_declared(&cats),
        "fmi2SetDebugLogging {cats:?}"
    );

    unsafe {
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
        if fmu_type == FMI2_CO_SIMULATION {
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), Status::Ok);
        } else {
            // Model Exchange: from event mode into continuous time and one time step.
            let mut info = std::mem::zeroed();
            assert_eq!(fmi2NewDiscreteStates(c, &mut info), Status::Ok);
            assert_eq!(fmi2EnterContinuousTimeMode(c), Status::Ok);
            assert_eq!(fmi2SetTime(c, 5e-4), Status::Ok);
        }
    }
    assert_eq!(get_label(c), label);
    unsafe {
        assert_eq!(fmi2Terminate(c), Status::Ok);
        assert_eq!(fmi2Reset(c), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
    }
    assert_eq!(get_label(c), b"", "fmi2Reset keeps the label");
    unsafe { fmi2FreeInstance(c) };
    check_log(&rec);
});

fn fmi2_resource_path(uri: &CString) -> Option<String> {
    de_actuator::fmi2::exports::resource_path(&uri.to_string_lossy())
}
