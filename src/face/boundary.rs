//! The C boundary, written once for every face: the panic boundary, the instance handle,
//! NULL and array arguments, and the FMU-state functions (get, set, free, serialized size,
//! serialize, deserialize).
//!
//! The SAFETY argument of the boundary is made here, once: a non-NULL instance pointer is
//! one the face's instantiate function created (a `Box<I>` turned into a raw pointer) and its
//! free function has not yet freed, which is the importer's obligation under the standard; a
//! non-NULL argument pointer points to what the face's C signature says, valid for the call.

use super::{Boundary, Face, FaceFunc, Snapshot};
use crate::controller_fmu::saved::ControllerSaved;
use crate::engine::saved::Saved;
use crate::engine::Interface;
use crate::ffi::{panic_text, slice, slice_mut, too_long};
use crate::fmu_state::check::{call_state_of, check_call_state, code_of, Entered};
use crate::fmu_state::envelope::{decode_payload, open_payload};
use crate::fmu_state::{
    open, restore_check, seal, CallStates, Expected, HandleError, Handles, Inconsistency,
    StateError,
};
use crate::log::Category;
use crate::model_description as md;
use crate::unit::{Kind, Unit};
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The status of face `F` of instance type `I`.
type Status<I> = <<I as Boundary>::F as Face>::Status;
/// The function type of face `F` of instance type `I`.
type Func<I> = <<I as Boundary>::F as Face>::Func;

/// The value an export returns when a panic was caught: by return type, the face's Fatal
/// status, NULL, or nothing.
pub trait PanicDefault {
    fn panic_default() -> Self;
}

impl PanicDefault for () {
    fn panic_default() {}
}

impl<T> PanicDefault for *mut T {
    fn panic_default() -> Self {
        std::ptr::null_mut()
    }
}

impl<T> PanicDefault for *const T {
    fn panic_default() -> Self {
        std::ptr::null()
    }
}

/// Runs an export's body: a panic becomes the return type's [`PanicDefault`].
pub fn panic_boundary<R: PanicDefault>(body: impl FnOnce() -> R) -> R {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|_| R::panic_default())
}

/// Defines an exported C function whose body runs inside the panic boundary
/// ([`panic_boundary`]): a panic returns the return type's [`PanicDefault`] instead of
/// unwinding into the importer.
#[macro_export]
macro_rules! ffi_fn {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $(#[$meta])*
        #[no_mangle]
        pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
            $crate::face::boundary::panic_boundary(move || -> $ret { $body })
        }
    };
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $crate::ffi_fn!($(#[$meta])* fn $name($($arg: $ty),*) -> () $body);
    };
}

/// Runs `body` on the instance behind `c`: NULL gives the face's Error, a call in the wrong
/// state gives Error with a log message, and a panic gives Fatal (the instance is then in its
/// fatal state, and the panic is logged).
///
/// # Safety
/// A non-NULL `c` is an `I` created by the face's instantiate function and not yet freed.
pub unsafe fn with_instance<I: Boundary>(
    c: *mut c_void,
    f: Func<I>,
    body: impl FnOnce(&mut I) -> Status<I>,
) -> Status<I> {
    if c.is_null() {
        return I::F::ERROR;
    }
    let ptr = c as *mut I;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract (see the module documentation).
        let inst = unsafe { &mut *ptr };
        if let Err(s) = inst.check_state(f) {
            return s;
        }
        body(inst)
    }));
    match result {
        Ok(s) => s,
        Err(panic) => {
            let what = panic_text(&*panic);
            // SAFETY: as above; the closure's borrow has ended.
            let inst = unsafe { &mut *ptr };
            inst.set_fatal();
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.log(
                    I::F::FATAL,
                    Category::Fatal,
                    &format!("{}: internal error: {what}", f.name()),
                )
            }));
            I::F::FATAL
        }
    }
}

/// Defines an exported function of a face that takes an instance: the instance pointer `c`
/// and the arguments of the C signature, then `|inst, f| body`, which runs on the instance
/// inside [`with_instance`] (NULL, state table, panic boundary) with `f` the function's
/// [`FaceFunc`] value. The body is ordinary Rust over the instance and the importer's
/// arguments, bound as a closure outside the unsafe call of [`with_instance`]: each raw
/// operation in it (a pointer of the C signature read or written, an unsafe helper called)
/// has its own `unsafe` block and SAFETY note, as `deny(unsafe_op_in_unsafe_fn)` asks.
#[macro_export]
macro_rules! instance_fn {
    ($(#[$meta:meta])* $name:ident: $inst:ty, $func:expr,
     ($($arg:ident: $ty:ty),* $(,)?) => |$i:ident, $f:ident| $body:expr) => {
        $(#[$meta])*
        #[no_mangle]
        #[allow(unused_variables)]
        pub unsafe extern "C" fn $name(
            c: *mut std::ffi::c_void,
            $($arg: $ty),*
        ) -> <<$inst as $crate::face::Boundary>::F as $crate::face::Face>::Status {
            let $f = $func;
            let body = |$i: &mut $inst| $body;
            // SAFETY: `c` is NULL or an instance of `$inst` that the face's instantiate
            // function created and its free function has not freed (the importer's
            // obligation, see the documentation of `face::boundary`).
            unsafe { $crate::face::boundary::with_instance::<$inst>(c, $f, body) }
        }
    };
}

/// Defines an export that fills an output array of `$expected` reals through the instance
/// method `$method(f, out)`: `$name(c, p, n)`, refusing NULL and wrong lengths.
#[macro_export]
macro_rules! reals_out {
    ($(#[$meta:meta])* $name:ident: $inst:ty, $func:expr, $what:literal, $expected:expr, $method:ident) => {
        $crate::instance_fn!($(#[$meta])* $name: $inst, $func, (p: *mut f64, n: usize) => |inst, f| {
            let (what, expected) = ($what, $expected);
            let fill = |i: &mut $inst, o: &mut [f64]| i.$method(f, o);
            // SAFETY: `p` is NULL or the importer's array of `n` writable reals (the C
            // signature).
            unsafe { $crate::face::boundary::reals(inst, f, p, n, what, expected, fill) }
        });
    };
}

/// Defines an export that hands an input array of reals to the instance method
/// `$method(f, x)`: `$name(c, x, n)`, refusing NULL arrays.
#[macro_export]
macro_rules! reals_in {
    ($(#[$meta:meta])* $name:ident: $inst:ty, $func:expr, $what:literal, $method:ident) => {
        $crate::instance_fn!($(#[$meta])* $name: $inst, $func, (x: *const f64, n: usize) => |inst, f| {
            // SAFETY: `x` is NULL or the importer's array of `n` reals (the C signature).
            match unsafe { $crate::ffi::slice(x, n) } {
                Some(x) => inst.$method(f, x),
                None => $crate::face::boundary::bad_array(inst, f, $what, n),
            }
        });
    };
}

/// Defines the exports whose meaning and C signature are the same in every face: free
/// instance, set debug logging, exit initialization mode, terminate, reset, enter event mode,
/// enter continuous-time mode, completed integrator step, and the function that takes the
/// experiment (tolerance, start time, stop time): FMI 2.0's setup experiment, FMI 3.0's enter
/// initialization mode. `$bool` is the face's Boolean type and `$func` its function enum,
/// whose variants for these functions are named alike in every face (SetDebugLogging,
/// ExitInitializationMode, Terminate, Reset, EnterEventMode, EnterContinuousTimeMode,
/// CompletedIntegratorStep); the face gives the C names, and for the experiment its function
/// variant and the instance method that takes `(start, Option<stop>)`.
#[macro_export]
macro_rules! common_exports {
    ($inst:ty, $bool:ty, $func:ident; free $free:ident, debug $debug:ident,
     exit $exit:ident, terminate $term:ident, reset $reset:ident, event $event:ident,
     continuous $ct:ident, completed $done:ident,
     experiment $exp:ident = $fexp:ident => $mexp:ident $(,)?) => {
        $crate::instance_fn!(
            #[doc = concat!(stringify!($exp), ": start time and, if defined, stop time.")]
            $exp: $inst, $func::$fexp,
            (_tolerance_defined: $bool, _tolerance: f64, start_time: f64, stop_time_defined: $bool, stop_time: f64)
                => |inst, f| inst.$mexp(start_time, (stop_time_defined != 0).then_some(stop_time))
        );
        #[doc = concat!(stringify!($free), ": frees the instance and every FMU state it still owns.")]
        #[no_mangle]
        pub unsafe extern "C" fn $free(c: *mut std::ffi::c_void) {
            // SAFETY: see the documentation of `face::boundary`.
            unsafe { $crate::face::boundary::free_instance::<$inst>(c) }
        }
        $crate::instance_fn!(
            #[doc = concat!(stringify!($debug), ": switches log categories (all when none is named).")]
            $debug: $inst, $func::SetDebugLogging,
            (logging_on: $bool, n: usize, categories: *const *const std::ffi::c_char) => |inst, f|
                // SAFETY: `categories` is NULL or the importer's array of `n` C strings, each
                // NULL or NUL-terminated (the C signature).
                unsafe { $crate::face::boundary::debug_logging(inst, f, logging_on != 0, n, categories) }
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($exit), ": validates the parameters and starts the run.")]
            $exit: $inst, $func::ExitInitializationMode, () => |inst, f| inst.exit_initialization_mode(f)
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($term), ".")]
            $term: $inst, $func::Terminate, () => |inst, f| inst.terminate()
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($reset), ": back to the state right after instantiation.")]
            $reset: $inst, $func::Reset, () => |inst, f| inst.reset()
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($event), " (Model Exchange).")]
            $event: $inst, $func::EnterEventMode, () => |inst, f| inst.enter_event_mode()
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($ct), " (Model Exchange).")]
            $ct: $inst, $func::EnterContinuousTimeMode, () => |inst, f| inst.enter_continuous_time_mode()
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($done), ": no step events here.")]
            $done: $inst, $func::CompletedIntegratorStep,
            (_no_set_prior: $bool, enter_event_mode: *mut $bool, terminate_simulation: *mut $bool)
                => |inst, f|
                // SAFETY: both pointers are NULL or point to the importer's booleans.
                unsafe { $crate::face::boundary::completed_integrator_step(
                    inst, f, enter_event_mode, terminate_simulation) }
        );
    };
}

/// Defines the six FMU-state exports of a face (get, set, free, serialized size, serialize,
/// deserialize), each through [`instance_fn!`](crate::instance_fn) with the function value
/// given, over the generic functions of this module; `$byte` is the face's byte type.
#[macro_export]
macro_rules! fmu_state_exports {
    ($inst:ty, $byte:ty; get $get:ident = $fget:expr; set $set:ident = $fset:expr;
     free $free:ident = $ffree:expr; size $size:ident = $fsize:expr;
     serialize $ser:ident = $fser:expr; deserialize $de:ident = $fde:expr $(;)?) => {
        $crate::instance_fn!(
            #[doc = concat!(stringify!($get), ": a copy of everything that determines the future.")]
            $get: $inst, $fget, (state: *mut *mut std::ffi::c_void) => |inst, f|
                // SAFETY: `state` is NULL or points to the importer's FMU-state variable.
                unsafe { $crate::face::boundary::get_state(inst, f, state) }
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($set), ": restores a live state of this face.")]
            $set: $inst, $fset, (state: *mut std::ffi::c_void) => |inst, f|
                $crate::face::boundary::set_state(inst, f, state)
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($free), ": frees a state this instance created.")]
            $free: $inst, $ffree, (state: *mut *mut std::ffi::c_void) => |inst, f|
                // SAFETY: `state` is NULL or points to the importer's FMU-state variable.
                unsafe { $crate::face::boundary::free_state(inst, f, state) }
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($size), ": the size of the envelope of a live state.")]
            $size: $inst, $fsize, (state: *mut std::ffi::c_void, size: *mut usize) => |inst, f|
                // SAFETY: `size` is NULL or points to the importer's size_t.
                unsafe { $crate::face::boundary::serialized_size(inst, f, state, size) }
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($ser), ": writes the envelope of a live state.")]
            $ser: $inst, $fser, (state: *mut std::ffi::c_void, out: *mut $byte, size: usize) => |inst, f| {
                let size_fn = stringify!($size);
                // SAFETY: `out` is NULL or the importer's buffer of `size` writable bytes.
                unsafe { $crate::face::boundary::serialize_into(inst, f, state, out as *mut u8, size, size_fn) }
            }
        );
        $crate::instance_fn!(
            #[doc = concat!(stringify!($de), ": checks an envelope and makes it a live state.")]
            $de: $inst, $fde,
            (bytes: *const $byte, size: usize, state: *mut *mut std::ffi::c_void) => |inst, f|
                // SAFETY: `bytes` is NULL or the importer's `size` readable bytes, `state` NULL
                // or its FMU-state variable.
                unsafe { $crate::face::boundary::deserialize_from(inst, f, bytes as *const u8, size, state) }
        );
    };
}

/// Runs `body` on an output array of `n` reals, refusing NULL arrays and lengths other than
/// `expected`.
///
/// # Safety
/// A non-NULL `p` points to `n` writable reals.
pub unsafe fn reals<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    p: *mut f64,
    n: usize,
    what: &str,
    expected: usize,
    body: impl FnOnce(&mut I, &mut [f64]) -> Status<I>,
) -> Status<I> {
    if n != expected {
        return inst.error(&format!(
            "{}: {what} has {n} elements; this FMU has {expected}",
            f.name()
        ));
    }
    // SAFETY: the caller's contract.
    match unsafe { slice_mut(p, n) } {
        Some(out) => body(inst, out),
        None => bad_array(inst, f, what, n),
    }
}

/// "`<function>: <what> is NULL`", as an error.
pub fn null_arg<I: Boundary>(inst: &I, f: Func<I>, what: &str) -> Status<I> {
    inst.error(&format!("{}: {what} is NULL", f.name()))
}

/// An array argument that is NULL with n > 0, or whose n no array can have.
pub fn bad_array<I: Boundary>(inst: &I, f: Func<I>, what: &str, n: usize) -> Status<I> {
    if too_long::<f64>(n) {
        inst.error(&format!("{}: n = {n} is larger than any array", f.name()))
    } else {
        null_arg(inst, f, what)
    }
}

/// The four arrays of a directional derivative: unknowns, knowns, seed and sensitivity.
pub type DirectionalArrays<'a> = (&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]);

/// The arrays of a directional derivative, each given as a pointer and its length, or the
/// status of the refused call when one is NULL or longer than any array; the message names
/// them as `what` (in the face's words).
///
/// # Safety
/// Each non-NULL pointer points to as many elements as its length says, the sensitivity's
/// writable, for `'a`.
pub unsafe fn directional_arrays<'a, I: Boundary>(
    inst: &I,
    f: Func<I>,
    what: &str,
    unknowns: (*const u32, usize),
    knowns: (*const u32, usize),
    seed: (*const f64, usize),
    sensitivity: (*mut f64, usize),
) -> Result<DirectionalArrays<'a>, Status<I>> {
    // SAFETY: as the caller promises.
    let arrays = unsafe {
        (
            slice(unknowns.0, unknowns.1),
            slice(knowns.0, knowns.1),
            slice(seed.0, seed.1),
            slice_mut(sensitivity.0, sensitivity.1),
        )
    };
    match arrays {
        (Some(u), Some(k), Some(s), Some(out)) => Ok((u, k, s, out)),
        _ => {
            let n = unknowns.1.max(knowns.1).max(seed.1).max(sensitivity.1);
            Err(bad_array(inst, f, what, n))
        }
    }
}

/// Free instance: frees the instance behind `c` (NULL does nothing) and every FMU state it
/// still owns, inside the panic boundary.
///
/// # Safety
/// A non-NULL `c` is an `I` created by the face's instantiate function (`Box::into_raw`) and
/// not yet freed; it is freed once (the importer's obligation).
pub unsafe fn free_instance<I: Boundary>(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    panic_boundary(|| {
        // SAFETY: the caller's contract.
        let inst = unsafe { Box::from_raw(c as *mut I) };
        // The states it still owns go with it: nothing leaks.
        Handles::free_all_of(inst.id());
        drop(inst);
    })
}

/// Set debug logging: the importer's `n` category names (all categories when none is
/// named), every name checked before any switch changes.
///
/// # Safety
/// A non-NULL `categories` points to `n` C strings, each NULL or NUL-terminated.
pub unsafe fn debug_logging<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Status<I> {
    // SAFETY: the caller's contract.
    let Some(cats) = (unsafe { slice(categories, n) }) else {
        return bad_array(inst, f, "categories", n);
    };
    let mut names = Vec::with_capacity(n);
    for &p in cats {
        if p.is_null() {
            return null_arg(inst, f, "a category");
        }
        // SAFETY: NUL-terminated strings from the importer.
        names.push(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned());
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    inst.set_debug_logging(f, on, &refs)
}

/// Completed integrator step (Model Exchange): this FMU has no step events and never ends a
/// run here, so terminateSimulation is false; enterEventMode is true exactly when the time
/// has passed the next time event without an event update at it. The integrator accepted a
/// step over the event: the first such call for an event logs a warning naming the event
/// and the time, and returns Warning; later calls past the same event ask for event mode
/// with OK and no log (docs/model-exchange.md).
///
/// # Safety
/// Non-NULL pointers point to the importer's booleans.
pub unsafe fn completed_integrator_step<I: Boundary, B: From<bool>>(
    inst: &mut I,
    f: Func<I>,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
) -> Status<I> {
    if enter_event_mode.is_null() || terminate_simulation.is_null() {
        return null_arg(inst, f, "enterEventMode or terminateSimulation");
    }
    let passed = inst.model().passed_event();
    // SAFETY: non-NULL pointers to the importer's booleans.
    unsafe {
        *enter_event_mode = B::from(passed.is_some());
        *terminate_simulation = B::from(false);
    }
    match passed {
        Some(event) if inst.core().told_event != Some(event) => {
            inst.core_mut().told_event = Some(event);
            let t = inst.model().time();
            inst.log(
                I::F::WARNING,
                Category::Warning,
                &format!(
                    "{}: time = {t} s is past the time event at {event} s (the next event time), which was not handled: the sampled outputs stay at their values before it. enterEventMode is true, but the discrete states can be updated only at {event} s (NewDiscreteStates past it is refused), so set the time and the states back to {event} s (integrate to each next event time)",
                    f.name()
                ),
            );
            I::F::WARNING
        }
        _ => I::F::OK,
    }
}

/// A handle that is not a live state of this face.
fn not_a_state<I: Boundary>(inst: &I, f: Func<I>, state: *mut c_void) -> Status<I> {
    let this = I::F::IDENTITY.face;
    if let Some(face) = Handles::face_of(state).filter(|&x| x != this) {
        return inst.error(&format!(
            "{}: {state:?} is a state of the {face} face of this FMU, not of {this}; nothing was changed",
            f.name()
        ));
    }
    inst.error(&format!(
        "{}: {state:?} is not a live FMU state of this FMU (never created, or freed already); nothing was changed",
        f.name()
    ))
}

/// Hands `snap` to the importer through `state`: a new state when `*state` is NULL, else it
/// overwrites the live state `*state` names (get FMU state, deserialize FMU state), which
/// must be one this instance created: a state belongs to its instance, and another
/// instance's is refused (docs/fmi.md, "FMU-state handles").
///
/// # Safety
/// A non-NULL `state` points to the importer's FMU-state variable.
unsafe fn put_state<I: Boundary>(
    inst: &I,
    f: Func<I>,
    state: *mut *mut c_void,
    snap: Snapshot<I::F>,
) -> Status<I> {
    if state.is_null() {
        return null_arg(inst, f, I::F::FMU_STATE);
    }
    // SAFETY: a non-NULL pointer to the importer's FMU-state variable.
    let current = unsafe { *state };
    if current.is_null() {
        let p = Handles::register(snap, inst.id());
        // SAFETY: as above.
        unsafe { *state = p };
        return I::F::OK;
    }
    match Handles::with_owned(current, inst.id(), |s: &mut Snapshot<I::F>| *s = snap) {
        Ok(()) => I::F::OK,
        Err(HandleError::Foreign) => inst.error(&format!(
            "{}: {} {current:?} was created by another instance, and only the instance that \
             created an FMU state may overwrite it (or free it); pass NULL for a new state. \
             Nothing was changed",
            f.name(),
            I::F::FMU_STATE
        )),
        Err(HandleError::NotLive) => not_a_state(inst, f, current),
    }
}

/// Get FMU state: a copy of everything that determines the future.
///
/// # Safety
/// A non-NULL `state` points to the importer's FMU-state variable.
pub unsafe fn get_state<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    state: *mut *mut c_void,
) -> Status<I> {
    let snap = inst.snapshot();
    // SAFETY: the caller's contract.
    unsafe { put_state(inst, f, state, snap) }
}

/// Set FMU state: restores a live state of this face, of the instance's interface and model.
pub fn set_state<I: Boundary>(inst: &mut I, f: Func<I>, state: *mut c_void) -> Status<I> {
    if state.is_null() {
        return null_arg(inst, f, I::F::FMU_STATE);
    }
    let (iface, kind) = (inst.interface(), inst.kind());
    let mut saved_kind = None;
    match Handles::with_live(state, |s: &mut Snapshot<I::F>| {
        saved_kind = Some(s.model.kind());
        (s.model.interface() == iface && s.model.kind() == kind).then(|| inst.restore(s))
    }) {
        Some(Some(())) => I::F::OK,
        Some(None) if saved_kind != Some(kind) => inst.error(&format!(
            "{}: the state belongs to a {} instance; this instance is {}. Nothing was changed",
            f.name(),
            saved_kind.map_or("?", |k| k.name()),
            kind.name()
        )),
        Some(None) => inst.error(&format!(
            "{}: the state belongs to {} instance; this instance is {}. Nothing was changed",
            f.name(),
            I::F::instance(iface.other()),
            iface.name()
        )),
        None => not_a_state(inst, f, state),
    }
}

/// Free FMU state: frees a state this instance created, and sets `*state` to NULL.
///
/// # Safety
/// A non-NULL `state` points to the importer's FMU-state variable.
pub unsafe fn free_state<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    state: *mut *mut c_void,
) -> Status<I> {
    if state.is_null() {
        return null_arg(inst, f, I::F::FMU_STATE);
    }
    // SAFETY: a non-NULL pointer to the importer's FMU-state variable.
    let handle = unsafe { *state };
    if handle.is_null() {
        return I::F::OK;
    }
    match Handles::free(handle, inst.id()) {
        Ok(()) => {
            // SAFETY: as above.
            unsafe { *state = std::ptr::null_mut() };
            I::F::OK
        }
        Err(HandleError::Foreign) => inst.error(&format!(
            "{}: state {handle:?} was created by another instance; free it there. Nothing was freed",
            f.name()
        )),
        Err(HandleError::NotLive) => not_a_state(inst, f, handle),
    }
}

/// The GUID (FMI 3.0: instantiationToken) that the states of model `kind` carry in face `F`,
/// if the face serves that model.
fn token_of<F: Face>(kind: Kind) -> Option<&'static str> {
    match kind {
        Kind::Plant => Some(F::token()),
        Kind::Controller => F::controller_token(),
    }
}

/// The model of this library whose GUID (FMI 2.0) or instantiationToken (FMI 3.0) is `token`,
/// in any face, if it is one of this library's: how a saved state names the model that wrote
/// it ([`Expected::model_of`]).
pub fn model_of(token: &[u8]) -> Option<&'static str> {
    if token == md::guid().as_bytes() || token == md::fmi3::instantiation_token().as_bytes() {
        Some(Kind::Plant.name())
    } else if token == md::controller::guid().as_bytes() {
        Some(Kind::Controller.name())
    } else {
        None
    }
}

/// The envelope of a snapshot of face `F`.
pub fn serialize<F: Face>(snap: &Snapshot<F>) -> Result<Vec<u8>, StateError> {
    let kind = snap.model.kind();
    let token = token_of::<F>(kind).ok_or(StateError::NotSerializable { model: kind.name() })?;
    let interface = F::IDENTITY.code(snap.model.interface());
    let call_state = code_of(F::CODED, snap.state);
    match &snap.model {
        Unit::Plant(m) => seal(interface, &Saved::of(m, call_state), token),
        Unit::Controller(m) => seal(interface, &ControllerSaved::of(m, call_state), token),
    }
}

/// Checks an envelope of face `F` and decodes it into a snapshot for an instance of
/// `interface` running model `kind`. Nothing outside is touched.
pub fn deserialize<F: Face>(
    bytes: &[u8],
    interface: Interface,
    kind: Kind,
) -> Result<Snapshot<F>, StateError> {
    let expected = Expected {
        guid: token_of::<F>(kind).ok_or(StateError::NotSerializable { model: kind.name() })?,
        model: kind.name(),
        model_of,
    };
    match kind {
        Kind::Plant => deserialize_plant(bytes, interface, &expected),
        Kind::Controller => deserialize_controller(bytes, interface, &expected),
    }
}

/// A plant state of face `F` for an instance of `interface`.
fn deserialize_plant<F: Face>(
    bytes: &[u8],
    interface: Interface,
    expected: &Expected,
) -> Result<Snapshot<F>, StateError> {
    let saved = open(bytes, expected, &F::IDENTITY, interface)?;
    // Model Exchange is the same in every face: a terminate at the stroke ends the run in
    // Event Mode.
    let (ev, ct) = (F::EVENT_MODE, F::CONTINUOUS_TIME_MODE);
    let me_mine = [
        F::INSTANTIATED,
        F::INITIALIZATION_MODE,
        ev,
        ct,
        F::TERMINATED,
    ];
    let table = CallStates {
        coded: F::CODED,
        co_simulation: F::CO_SIMULATION,
        model_exchange: Entered {
            mine: &me_mine,
            running: &[ev, ct],
            ended: &[ev, F::TERMINATED],
            only_ended: &[],
        },
        name: F::state_name,
        instance: F::INSTANCE,
    };
    let (state, model) = restore_check(saved, interface, &table)?;
    Ok(Snapshot {
        state,
        model: Unit::Plant(model),
    })
}

/// A DEController state of face `F` (Co-Simulation only). The controller never ends a run
/// early (no Discard): it enters instantiated, initialization mode, stepping and terminated,
/// and has a run in the last two.
fn deserialize_controller<F: Face>(
    bytes: &[u8],
    interface: Interface,
    expected: &Expected,
) -> Result<Snapshot<F>, StateError> {
    let saved: ControllerSaved =
        decode_payload(open_payload(bytes, expected, &F::IDENTITY, interface)?)?;
    let running = [F::STEPPING, F::TERMINATED];
    let mine = [
        F::INSTANTIATED,
        F::INITIALIZATION_MODE,
        F::STEPPING,
        F::TERMINATED,
    ];
    let none = Entered::NONE;
    let table = CallStates {
        coded: F::CODED,
        co_simulation: Entered {
            mine: &mine,
            running: &running,
            ended: &[],
            only_ended: &[],
        },
        model_exchange: none,
        name: F::state_name,
        instance: F::INSTANCE,
    };
    let state = call_state_of(saved.call_state, &table)?;
    let model = saved.into_model().map_err(Inconsistency::Controller)?;
    check_call_state(state, false, model.has_run(), interface, &table)?;
    Ok(Snapshot {
        state,
        model: Unit::Controller(model),
    })
}

/// The serialized bytes of a live state of this face.
fn serialized<I: Boundary>(inst: &I, f: Func<I>, state: *mut c_void) -> Result<Vec<u8>, Status<I>> {
    if state.is_null() {
        return Err(null_arg(inst, f, I::F::FMU_STATE));
    }
    match Handles::with_live(state, |s: &mut Snapshot<I::F>| serialize(s)) {
        Some(r) => r.map_err(|e| inst.error(&format!("{}: {e}", f.name()))),
        None => Err(not_a_state(inst, f, state)),
    }
}

/// Serialized FMU state size: the size of the envelope of a live state.
///
/// # Safety
/// A non-NULL `size` points to the importer's size_t.
pub unsafe fn serialized_size<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    state: *mut c_void,
    size: *mut usize,
) -> Status<I> {
    if size.is_null() {
        return null_arg(inst, f, "size");
    }
    match serialized(inst, f, state) {
        Ok(bytes) => {
            // SAFETY: a non-NULL pointer to the importer's size_t.
            unsafe { *size = bytes.len() };
            I::F::OK
        }
        Err(s) => s,
    }
}

/// Serialize FMU state: writes the envelope of a live state into the importer's buffer of
/// `size` bytes; `size_fn` names the function that tells the size needed.
///
/// # Safety
/// A non-NULL `out` points to `size` writable bytes.
pub unsafe fn serialize_into<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
    size_fn: &str,
) -> Status<I> {
    let bytes = match serialized(inst, f, state) {
        Ok(b) => b,
        Err(s) => return s,
    };
    if size < bytes.len() {
        return inst.error(&format!(
            "{}: the buffer holds {size} bytes, the state needs {} ({size_fn})",
            f.name(),
            bytes.len()
        ));
    }
    // SAFETY: the caller's contract; `bytes.len() <= size`.
    let Some(dst) = (unsafe { slice_mut(out, bytes.len()) }) else {
        return null_arg(inst, f, "serializedState");
    };
    dst.copy_from_slice(&bytes);
    I::F::OK
}

/// Deserialize FMU state: checks an envelope and makes it a live state.
///
/// # Safety
/// A non-NULL `bytes` points to `size` readable bytes; a non-NULL `state` points to the
/// importer's FMU-state variable.
pub unsafe fn deserialize_from<I: Boundary>(
    inst: &mut I,
    f: Func<I>,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status<I> {
    // SAFETY: the caller's contract.
    let Some(src) = (unsafe { slice(bytes, size) }) else {
        return null_arg(inst, f, "serializedState");
    };
    match deserialize::<I::F>(src, inst.interface(), inst.kind()) {
        // SAFETY: the caller's contract.
        Ok(snap) => unsafe { put_state(inst, f, state, snap) },
        Err(e) => inst.error(&format!("{}: {e}. Nothing was changed", f.name())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each of this library's GUIDs and tokens names its model, in any face; any other bytes
    /// name none.
    #[test]
    fn model_of_names_the_model_of_each_token() {
        assert_eq!(model_of(md::guid().as_bytes()), Some("DEActuator"));
        let token = md::fmi3::instantiation_token();
        assert_eq!(model_of(token.as_bytes()), Some("DEActuator"));
        assert_eq!(
            model_of(md::controller::guid().as_bytes()),
            Some("DEController")
        );
        assert_eq!(model_of(b"{00000000-0000-0000-0000-000000000000}"), None);
        assert_eq!(model_of(b""), None);
    }
}
