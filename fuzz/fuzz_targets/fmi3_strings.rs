//! Fuzz target: the string and binary arguments of the FMI 3.0 C API: instance name,
//! instantiationToken, resource path, fmi3SetString values (several per call, with the count
//! right or wrong), fmi3SetBinary and fmi3GetBinary (this FMU has no Binary variable), and
//! fmi3SetDebugLogging categories.
//!
//! Input: a flags byte (bits 0-1 the instantiate function: Co-Simulation, Model Exchange,
//! Scheduled Execution, Co-Simulation with eventModeUsed; bit 2 instanceName NULL; bits 3-4
//! the token: this binary's, this binary's with one byte changed, arbitrary bytes, NULL; bit 5
//! resource path NULL; bit 6 loggingOn; bit 7 earlyReturnAllowed), then length-prefixed byte
//! strings: the name, the token edit or bytes, the resource path, the categories, then calls:
//! fmi3SetString of up to three (value reference, string) pairs, or fmi3SetBinary /
//! fmi3GetBinary of value references with sizes. Each string is cut at its first NUL byte, as
//! C would read it.
//!
//! Oracle: an instance is returned exactly when the name is non-empty, the token is this
//! binary's and the function is one the FMU offers (Co-Simulation without event mode, Model
//! Exchange), whatever the resource path; a refusal is logged as an error; every logger call
//! carries this instance's environment, a declared category, and a message that names the
//! instance; fmi3SetString succeeds exactly for String variables with nValues equal to their
//! count and changes nothing when refused, fmi3GetString returns the bytes set; fmi3SetBinary
//! and fmi3GetBinary refuse every value reference, naming it, without touching the values,
//! and accept none with nValues = 0 (fmi3GetBinary, a getter, only from Initialization Mode
//! on: in Instantiated the state table refuses it); a refused call's message carries the label; categories
//! are accepted exactly when all are declared; fmi3Reset restores the start value.
#![no_main]

use de_actuator::fmi3::exports::*;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::*;
use de_actuator::fmi3::variables::{self as v3, Type3};
use de_actuator::variables::vr;
use de_actuator_fuzz::{
    categories_declared, check_log, check_refusal_message, cstring, identity_bytes, strict_logger3,
    Reader, Recorder,
};
use libfuzzer_sys::fuzz_target;
use std::ffi::{CStr, CString};
use std::ptr::null;

fn get_label(c: Fmi3Instance) -> Vec<u8> {
    let mut p: Fmi3String = null();
    assert_eq!(
        unsafe { fmi3GetString(c, &vr::LABEL, 1, &mut p, 1) },
        Status::Ok
    );
    assert!(!p.is_null());
    unsafe { CStr::from_ptr(p) }.to_bytes().to_vec()
}

/// A value reference: the label, any variable of the FMI 3.0 table, or any number.
fn any_vr(r: &mut Reader) -> u32 {
    let all = v3::all();
    match r.u8() {
        0..=127 => vr::LABEL,
        128..=223 => all[r.u8() as usize % all.len()].vr(),
        _ => r.u32(),
    }
}

fn is_string(v: u32) -> bool {
    v3::by_vr(v).is_some_and(|x| x.ty() == Type3::String)
}

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let flags = r.u8();
    let name = cstring(r.bytes(64));
    let token_ok = instantiation_token().as_bytes().to_vec();
    let token_bytes = identity_bytes(&mut r, (flags >> 3) & 3, &token_ok);
    let token = token_bytes.map(cstring);
    let path = cstring(r.bytes(96));
    let n_cats = r.u8() % 4;
    let cats: Vec<CString> = (0..n_cats).map(|_| cstring(r.bytes(24))).collect();
    let kind = flags & 3;
    let name_null = flags & 4 != 0;
    let path_null = flags & 32 != 0;
    let logging_on = (flags & 64 != 0) as Fmi3Boolean;
    let early = (flags & 128 != 0) as Fmi3Boolean;

    let expected_name = if name_null {
        vec![]
    } else {
        name.as_bytes().to_vec()
    };
    let rec = Recorder::new(&expected_name);
    let env = rec.env();
    let np = if name_null { null() } else { name.as_ptr() };
    let tp = token.as_ref().map_or(null(), |g| g.as_ptr());
    let pp = if path_null { null() } else { path.as_ptr() };
    let logger = Some(strict_logger3 as LogMessageFn);
    let c = unsafe {
        match kind {
            0 | 3 => fmi3InstantiateCoSimulation(
                np,
                tp,
                pp,
                0,
                logging_on,
                (kind == 3) as Fmi3Boolean,
                early,
                null(),
                0,
                env,
                logger,
                None,
            ),
            1 => fmi3InstantiateModelExchange(np, tp, pp, 0, logging_on, env, logger),
            _ => fmi3InstantiateScheduledExecution(
                np, tp, pp, 0, logging_on, env, logger, None, None, None,
            ),
        }
    };
    let should = !name_null
        && !name.as_bytes().is_empty()
        && token.as_ref().is_some_and(|g| g.as_bytes() == token_ok)
        && matches!(kind, 0 | 1);
    assert_eq!(!c.is_null(), should, "instantiate (kind {kind})");
    if c.is_null() {
        let m = rec.messages();
        assert!(
            m.iter().any(|m| m.status == Status::Error as i32),
            "refused without a message"
        );
        check_log(&rec);
        return;
    }
    let me = kind == 1;

    // Calls in Instantiated: strings set, binaries refused (the reads again after entering
    // Initialization Mode, where a getter may be called).
    let mut label = Vec::new();
    let mut binaries_read = Vec::new();
    while !r.is_empty() {
        match r.u8() % 4 {
            0 | 1 => {
                let n = 1 + r.u8() as usize % 3;
                let pairs: Vec<(u32, CString)> = (0..n)
                    .map(|_| (any_vr(&mut r), cstring(r.bytes(200))))
                    .collect();
                let vrs: Vec<u32> = pairs.iter().map(|p| p.0).collect();
                let mut ptrs: Vec<Fmi3String> = pairs.iter().map(|p| p.1.as_ptr()).collect();
                // nValues: right, one short, or a NULL value in place of a string.
                let mode = r.u8() % 8;
                let n_values = if mode == 6 { n - 1 } else { n };
                if mode == 7 {
                    ptrs[0] = null();
                }
                let s = unsafe { fmi3SetString(c, vrs.as_ptr(), n, ptrs.as_ptr(), n_values) };
                let valid = vrs.iter().all(|&v| is_string(v)) && mode < 6;
                assert_eq!(
                    s == Status::Ok,
                    valid,
                    "fmi3SetString {vrs:?} (mode {mode}): {s:?}"
                );
                assert!(matches!(s, Status::Ok | Status::Error));
                // The last value given for the label is what it holds; a refused call changes
                // nothing (checked by the label read after initialization).
                if valid {
                    if let Some(p) = pairs.iter().rev().find(|p| p.0 == vr::LABEL) {
                        label = p.1.as_bytes().to_vec();
                    }
                }
            }
            2 => {
                // fmi3SetBinary: no Binary variable; the values are never read.
                let n = r.u8() as usize % 3;
                let vrs: Vec<u32> = (0..n).map(|_| any_vr(&mut r)).collect();
                let blob = r.bytes(32);
                let sizes = vec![blob.len(); n];
                let values: Vec<Fmi3Binary> = vec![blob.as_ptr(); n];
                let n_values = if r.u8() & 1 == 1 {
                    n
                } else {
                    r.u8() as usize % 4
                };
                let s = unsafe {
                    fmi3SetBinary(
                        c,
                        vrs.as_ptr(),
                        n,
                        sizes.as_ptr(),
                        values.as_ptr(),
                        n_values,
                    )
                };
                check_binary(&rec, s, &vrs, n_values, "fmi3SetBinary");
            }
            _ => {
                let n = r.u8() as usize % 3;
                let vrs: Vec<u32> = (0..n).map(|_| any_vr(&mut r)).collect();
                let mut sizes = vec![usize::MAX; n];
                let mut values: Vec<Fmi3Binary> = vec![null(); n];
                let n_values = if r.u8() & 1 == 1 {
                    n
                } else {
                    r.u8() as usize % 4
                };
                let s = unsafe {
                    fmi3GetBinary(
                        c,
                        vrs.as_ptr(),
                        n,
                        sizes.as_mut_ptr(),
                        values.as_mut_ptr(),
                        n_values,
                    )
                };
                // A getter in Instantiated: refused by the state table (FMI 3.0 section 3.2),
                // whatever the arguments.
                assert_eq!(s, Status::Error, "fmi3GetBinary in Instantiated");
                binaries_read.push((vrs, n_values));
                assert!(
                    sizes.iter().all(|&z| z == usize::MAX) && values.iter().all(|p| p.is_null()),
                    "fmi3GetBinary wrote values"
                );
            }
        }
    }
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            Status::Ok
        );
    }
    assert_eq!(get_label(c), label);
    for (vrs, n_values) in binaries_read {
        let n = vrs.len();
        let mut sizes = vec![usize::MAX; n];
        let mut values: Vec<Fmi3Binary> = vec![null(); n];
        let s = unsafe {
            fmi3GetBinary(
                c,
                vrs.as_ptr(),
                n,
                sizes.as_mut_ptr(),
                values.as_mut_ptr(),
                n_values,
            )
        };
        check_binary(&rec, s, &vrs, n_values, "fmi3GetBinary");
        assert!(
            sizes.iter().all(|&z| z == usize::MAX) && values.iter().all(|p| p.is_null()),
            "fmi3GetBinary wrote values"
        );
    }

    // A refused call is logged, and the message still carries the label.
    let (mut a, mut b, mut e, mut l) = (0, 0, 0, 0.0);
    assert_eq!(
        unsafe { fmi3DoStep(c, 0.0, 1e-3, 0, &mut a, &mut b, &mut e, &mut l) },
        Status::Error
    );
    let last = rec
        .messages()
        .last()
        .cloned()
        .expect("a refused call is logged");
    check_refusal_message(&last.text, &last.text, b"fmi3DoStep", &label);

    // Categories: accepted exactly when every one is declared.
    let ptrs: Vec<Fmi3String> = cats.iter().map(|s| s.as_ptr()).collect();
    let s = unsafe { fmi3SetDebugLogging(c, 1, ptrs.len(), ptrs.as_ptr()) };
    assert_eq!(
        s == Status::Ok,
        categories_declared(&cats),
        "fmi3SetDebugLogging {cats:?}"
    );

    unsafe {
        assert_eq!(fmi3ExitInitializationMode(c), Status::Ok);
        if me {
            let (mut a, mut b, mut d, mut e, mut f, mut n) = (0, 0, 0, 0, 0, 0.0);
            assert_eq!(
                fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut n),
                Status::Ok
            );
            assert_eq!(fmi3EnterContinuousTimeMode(c), Status::Ok);
            assert_eq!(fmi3SetTime(c, 5e-4), Status::Ok);
        } else {
            let (mut a, mut b, mut e, mut l) = (0, 0, 0, 0.0);
            assert_eq!(
                fmi3DoStep(c, 0.0, 1e-3, 0, &mut a, &mut b, &mut e, &mut l),
                Status::Ok
            );
        }
    }
    // The label is a fixed parameter: refused after initialization, kept.
    let other = c"changed";
    let p = other.as_ptr();
    assert_eq!(
        unsafe { fmi3SetString(c, &vr::LABEL, 1, &p, 1) },
        Status::Error
    );
    assert_eq!(get_label(c), label);
    unsafe {
        assert_eq!(fmi3Terminate(c), Status::Ok);
        assert_eq!(fmi3Reset(c), Status::Ok);
        assert_eq!(
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            Status::Ok
        );
    }
    assert_eq!(get_label(c), b"", "fmi3Reset keeps the label");
    unsafe { fmi3FreeInstance(c) };
    check_log(&rec);
});

/// A Binary getter or setter: fmi3OK only with no value references and nValues = 0; else
/// fmi3Error with a message naming the value reference (or the count).
fn check_binary(rec: &Recorder, s: Status, vrs: &[u32], n_values: usize, f: &str) {
    if vrs.is_empty() && n_values == 0 {
        assert_eq!(s, Status::Ok, "{f} of nothing");
        return;
    }
    assert_eq!(s, Status::Error, "{f} {vrs:?} nValues {n_values}");
    let last = rec.messages().last().cloned().expect("a refusal is logged");
    let text = String::from_utf8_lossy(&last.text);
    assert!(text.contains(f), "{text}");
    if let Some(v) = vrs.first() {
        assert!(text.contains(&v.to_string()), "{text}");
    }
}
