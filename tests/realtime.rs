//! Nothing on the step path enters the kernel, takes a lock or allocates: fmi2DoStep,
//! fmi2GetReal, fmi2SetReal and fmi2GetBoolean, and fmi3DoStep, fmi3GetFloat64, fmi3SetFloat64
//! and fmi3GetBoolean, in every motion mode (docs/performance.md, "Real-time use").
//!
//! Dynamically, over 10^5 steps after initialization in each mode and face, each run in a
//! child process (fork) so that this harness survives what the child meets:
//! - a seccomp filter (SECCOMP_MODE_FILTER) that traps every system call except exit_group:
//!   the SIGSYS handler writes the call's number, the FMI function and the step into a page
//!   shared with the parent, and exits;
//! - a counting global allocator: every alloc, realloc and dealloc in the window is counted,
//!   the first one located the same way;
//! - the importer's logger counts its calls (a message is formatted, hence allocated).
//!
//! Statically, over every path (taken or not) from the eight functions in this executable's
//! code: the direct-call graph from `objdump -d` (calls, tail jumps and function addresses
//! taken) holds no atomic read-modify-write instruction (`lock`-prefixed, or `xchg` with memory:
//! every Mutex, RwLock, Once, spin lock and reference count needs one, contended or not, and an
//! uncontended `Mutex` makes no system call the filter could see), no `syscall` instruction and
//! no call into a shared library other than memcpy, memmove, memset and memcmp (clock_gettime
//! and the other vDSO calls enter no kernel either, and are refused too). The walk stops at
//! the paths that only an error takes: a panic, an allocation (counted above) and the FMU's
//! message functions; they are named below. A call through a function pointer that the code
//! loads from data (a `dyn` trait's vtable) is not followed: the dynamic part covers what such
//! a call would run on the paths taken.
//!
//! Runs with `harness = false`: the process is single-threaded when it forks.

use de_actuator::fmi2::exports as f2;
use de_actuator::fmi2::types::{CallbackFunctions, Fmi2Component, LoggerFn, Status as S2};
use de_actuator::fmi3::exports as f3;
use de_actuator::fmi3::model_description::instantiation_token;
use de_actuator::fmi3::types::Status as S3;
use de_actuator::model_description;
use de_actuator::variables;
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::ffi::{c_char, c_int, c_void, CString};
use std::process::Command;
use std::ptr::null;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering::Relaxed};

/// Steps per mode and face in the window.
const STEPS: u64 = 100_000;
/// Steps before the window: the once-per-run notices (an input the mode ignores) come here.
const WARM_UP: u64 = 10;

// ---- the child's report, in a page shared with the parent ----

#[repr(C)]
struct Report {
    /// 1 when the child finished its window.
    done: AtomicU64,
    /// The FMI function being called (index into CALLS) and the step.
    call: AtomicU64,
    step: AtomicU64,
    /// The trapped system call (+1; 0: none) and the allocator calls in the window.
    syscall: AtomicU64,
    allocs: AtomicU64,
    /// The first allocation in the window: function and step (+1; 0: none), and its size.
    alloc_call: AtomicU64,
    alloc_step: AtomicU64,
    alloc_size: AtomicU64,
    /// Logger calls in the window, and a failed FMI status (+1; 0: none) with its call.
    logged: AtomicU64,
    failed: AtomicU64,
    /// The last allocation's step (+1; 0: none), and the first logger call's function and
    /// step (+1; 0: none).
    alloc_last_step: AtomicU64,
    logged_call: AtomicU64,
    logged_step: AtomicU64,
}

static REPORT: AtomicPtr<Report> = AtomicPtr::new(std::ptr::null_mut());
static ARMED: AtomicBool = AtomicBool::new(false);

fn report() -> Option<&'static Report> {
    // SAFETY: REPORT is NULL or the shared page, mapped for the process's life.
    unsafe { REPORT.load(Relaxed).as_ref() }
}

const CALLS: [&str; 8] = [
    "fmi2SetReal",
    "fmi2DoStep",
    "fmi2GetReal",
    "fmi2GetBoolean",
    "fmi3SetFloat64",
    "fmi3DoStep",
    "fmi3GetFloat64",
    "fmi3GetBoolean",
];

struct Counting;

impl Counting {
    fn count(size: usize) {
        if !ARMED.load(Relaxed) {
            return;
        }
        if let Some(r) = report() {
            if r.allocs.fetch_add(1, Relaxed) == 0 {
                r.alloc_call.store(r.call.load(Relaxed), Relaxed);
                r.alloc_step.store(r.step.load(Relaxed) + 1, Relaxed);
                r.alloc_size.store(size as u64, Relaxed);
            }
            r.alloc_last_step.store(r.step.load(Relaxed) + 1, Relaxed);
        }
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        Self::count(l.size());
        // SAFETY: forwarded as received.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        Self::count(l.size());
        // SAFETY: forwarded as received.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        Self::count(n);
        // SAFETY: forwarded as received.
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The importer's loggers: they count, and do nothing that allocates or calls the kernel.
unsafe extern "C" fn logger2(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _cat: *const c_char,
    _msg: *const c_char,
) {
    logged();
}

unsafe extern "C" fn logger3(_env: *mut c_void, _s: S3, _cat: *const c_char, _msg: *const c_char) {
    logged();
}

/// Counts a logger call in the window (the first located as an allocation is).
fn logged() {
    if let (true, Some(r)) = (ARMED.load(Relaxed), report()) {
        if r.logged.fetch_add(1, Relaxed) == 0 {
            r.logged_call.store(r.call.load(Relaxed), Relaxed);
            r.logged_step.store(r.step.load(Relaxed) + 1, Relaxed);
        }
    }
}

/// SIGSYS from the filter: record the system call (siginfo's si_syscall, after si_call_addr)
/// and leave through exit_group, the one call the filter lets through.
extern "C" fn on_sigsys(_sig: c_int, info: *mut libc::siginfo_t, _ctx: *mut c_void) {
    // SAFETY: the kernel's siginfo for SIGSYS: _sigsys { void *call_addr; int syscall; ... } at
    // offset 16 on 64-bit Linux.
    let nr = unsafe { *((info as *const u8).add(16 + 8) as *const c_int) };
    if let Some(r) = report() {
        r.syscall.store(nr as u64 + 1, Relaxed);
    }
    // SAFETY: _exit is async-signal-safe.
    unsafe { libc::_exit(3) }
}

/// Traps every system call but exit_group (x86-64; any other architecture is killed).
fn install_filter() {
    use libc::{sock_filter, sock_fprog, BPF_ABS, BPF_JEQ, BPF_JMP, BPF_K, BPF_LD, BPF_RET, BPF_W};
    const ARCH_X86_64: u32 = 0xc000_003e;
    let stmt = |code: u32, k: u32| sock_filter {
        code: code as u16,
        jt: 0,
        jf: 0,
        k,
    };
    let jeq = |k: u32, jt: u8, jf: u8| sock_filter {
        code: (BPF_JMP | BPF_JEQ | BPF_K) as u16,
        jt,
        jf,
        k,
    };
    let prog = [
        stmt(BPF_LD | BPF_W | BPF_ABS, 4), // seccomp_data.arch
        jeq(ARCH_X86_64, 1, 0),
        stmt(BPF_RET | BPF_K, libc::SECCOMP_RET_KILL_PROCESS),
        stmt(BPF_LD | BPF_W | BPF_ABS, 0), // seccomp_data.nr
        jeq(libc::SYS_exit_group as u32, 0, 1),
        stmt(BPF_RET | BPF_K, libc::SECCOMP_RET_ALLOW),
        stmt(BPF_RET | BPF_K, libc::SECCOMP_RET_TRAP),
    ];
    let fprog = sock_fprog {
        len: prog.len() as u16,
        filter: prog.as_ptr() as *mut sock_filter,
    };
    // SAFETY: plain syscalls with a valid filter program.
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = on_sigsys as *const () as usize;
        sa.sa_flags = libc::SA_SIGINFO;
        assert_eq!(libc::sigaction(libc::SIGSYS, &sa, std::ptr::null_mut()), 0);
        assert_eq!(libc::prctl(libc::PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), 0);
        assert_eq!(
            libc::prctl(
                libc::PR_SET_SECCOMP,
                libc::SECCOMP_MODE_FILTER,
                &fprog as *const sock_fprog
            ),
            0,
            "seccomp filter refused"
        );
    }
}

// ---- the runs ----

#[derive(Clone, Copy, Debug)]
struct Case {
    name: &'static str,
    mode: i32,
    controller: bool,
    /// V1_in, V2_in, delta_in, F_ext_in (each mode ignores some: told once, in the warm-up).
    inputs: [f64; 4],
    /// The step of the window from which V1_in lies above V_max (open loop): the driver clamps
    /// it, and the step's once-per-run notice (a warning) comes there, inside the window.
    saturate_at: Option<u64>,
    /// logStatusWarning on: the notice is then formatted and logged, once, in its step (the
    /// one allocation and logger call allowed); off (every other case), nothing is.
    warnings: bool,
}

/// The step of the saturating cases at which V1_in jumps above V_max.
const SATURATE_AT: u64 = WARM_UP + 5_000;

const CASES: [Case; 7] = [
    Case {
        name: "profile, closed loop (default)",
        mode: 1,
        controller: true,
        inputs: [2000.0, 2000.0, 0.0, 0.0],
        saturate_at: None,
        warnings: false,
    },
    Case {
        name: "profile, open loop",
        mode: 1,
        controller: false,
        inputs: [2000.0, 2000.0, 0.0, 0.0],
        saturate_at: None,
        warnings: false,
    },
    // The step that clamps V1_in gives its notice in the window: with logStatusWarning off it
    // formats nothing (Boundary::tell is not a cold path here); with it on, once.
    Case {
        name: "profile, open loop, V1_in above V_max, warnings off",
        mode: 1,
        controller: false,
        inputs: [2000.0, 2000.0, 0.0, 0.0],
        saturate_at: Some(SATURATE_AT),
        warnings: false,
    },
    Case {
        name: "profile, open loop, V1_in above V_max, warnings on",
        mode: 1,
        controller: false,
        inputs: [2000.0, 2000.0, 0.0, 0.0],
        saturate_at: Some(SATURATE_AT),
        warnings: true,
    },
    Case {
        name: "position, closed loop",
        mode: 2,
        controller: true,
        inputs: [2000.0, 2000.0, 0.001, 0.0],
        saturate_at: None,
        warnings: false,
    },
    Case {
        name: "position, open loop",
        mode: 2,
        controller: false,
        inputs: [2000.0, 2000.0, 0.001, 0.0],
        saturate_at: None,
        warnings: false,
    },
    Case {
        name: "force, open loop",
        mode: 3,
        controller: false,
        inputs: [2000.0, 2000.0, 0.0, 0.3],
        saturate_at: None,
        warnings: false,
    },
];

fn vr(name: &str) -> u32 {
    variables::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

fn vrs<const N: usize>(names: [&str; N]) -> [u32; N] {
    names.map(vr)
}

/// Marks the call about to be made (and the step), for the report.
#[inline(always)]
fn at(call: usize, k: u64) {
    if let Some(r) = report() {
        r.call.store(call as u64, Relaxed);
        r.step.store(k, Relaxed);
    }
}

fn fail(call: usize, status: i32) -> ! {
    if let Some(r) = report() {
        r.call.store(call as u64, Relaxed);
        r.failed.store(status as u64 + 1, Relaxed);
    }
    // SAFETY: exit_group, allowed by the filter.
    unsafe { libc::_exit(4) }
}

/// The step of communication point k: 1 ms, every third a 0.7 ms step (partial substeps).
fn h_of(k: u64) -> f64 {
    if k % 3 == 2 {
        7e-4
    } else {
        1e-3
    }
}

/// The inputs of step k: V1_in moves by a few volts, so that every SetReal writes new values.
fn inputs_of(c: &Case, k: u64) -> [f64; 4] {
    let mut u = c.inputs;
    u[0] += (k % 10) as f64;
    if c.saturate_at.is_some_and(|at| k >= at) {
        u[0] = 7000.0; // above V_max = 6700 V
    }
    u
}

/// The child: an FMI 2.0 instance in `c`'s mode, initialized, warmed up, then the window
/// under the filter. Never returns.
fn child2(c: &Case) -> ! {
    let cb = CallbackFunctions {
        // SAFETY: a non-variadic callee of a variadic call without variadic arguments has the
        // same ABI on x86-64 (as the project's driver does).
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    c_int,
                    *const c_char,
                    *const c_char,
                ),
                LoggerFn,
            >(logger2)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let name = CString::new("realtime").unwrap();
    let guid = CString::new(model_description::guid()).unwrap();
    let res = CString::new("file:///tmp/resources").unwrap();
    let warn = CString::new("logStatusWarning").unwrap();
    let ins = vrs(["V1_in", "V2_in", "delta_in", "F_ext_in"]);
    let outs = vrs(["delta", "F_int", "F_act", "V1"]);
    let flags = vrs(["V1_saturated", "V2_saturated"]);
    // SAFETY: the FMI 2.0 calling sequence with valid strings, arrays and callbacks that
    // outlive the instance (the child exits with it alive).
    unsafe {
        let comp: Fmi2Component =
            f2::fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), res.as_ptr(), &cb, 0, 0);
        assert!(!comp.is_null());
        // The once-per-run warnings (the first clamped command) are turned off, as in a loop
        // that must not allocate (docs/performance.md); on in the case that counts them.
        let on = c.warnings as c_int;
        assert_eq!(f2::fmi2SetDebugLogging(comp, on, 1, &warn.as_ptr()), S2::Ok);
        assert_eq!(f2::fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0), S2::Ok);
        let on = c.controller as c_int;
        assert_eq!(
            f2::fmi2SetBoolean(comp, &vr("controller.enabled"), 1, &on),
            S2::Ok
        );
        assert_eq!(
            f2::fmi2SetInteger(comp, &vr("motion.mode"), 1, &c.mode),
            S2::Ok
        );
        assert_eq!(f2::fmi2EnterInitializationMode(comp), S2::Ok);
        assert_eq!(f2::fmi2ExitInitializationMode(comp), S2::Ok);
        let (mut y, mut b) = ([0.0; 4], [0; 2]);
        let mut t = 0.0;
        for k in 0..WARM_UP + STEPS {
            if k == WARM_UP {
                install_filter();
                ARMED.store(true, Relaxed);
            }
            let u = inputs_of(c, k);
            let h = h_of(k);
            at(0, k);
            let s = f2::fmi2SetReal(comp, ins.as_ptr(), 4, u.as_ptr());
            if s != S2::Ok {
                fail(0, s as i32);
            }
            at(1, k);
            let s = f2::fmi2DoStep(comp, t, h, 1);
            if s != S2::Ok {
                fail(1, s as i32);
            }
            at(2, k);
            let s = f2::fmi2GetReal(comp, outs.as_ptr(), 4, y.as_mut_ptr());
            if s != S2::Ok {
                fail(2, s as i32);
            }
            at(3, k);
            let s = f2::fmi2GetBoolean(comp, flags.as_ptr(), 2, b.as_mut_ptr());
            if s != S2::Ok {
                fail(3, s as i32);
            }
            t += h;
        }
        std::hint::black_box((y, b));
        ARMED.store(false, Relaxed);
        report().unwrap().done.store(1, Relaxed);
        libc::_exit(0)
    }
}

/// The child of the FMI 3.0 face (see [`child2`]).
fn child3(c: &Case) -> ! {
    let name = CString::new("realtime").unwrap();
    let token = CString::new(instantiation_token()).unwrap();
    let warn = CString::new("logStatusWarning").unwrap();
    let ins = vrs(["V1_in", "V2_in", "delta_in", "F_ext_in"]);
    let outs = vrs(["delta", "F_int", "F_act", "V1"]);
    let flags = vrs(["V1_saturated", "V2_saturated"]);
    // SAFETY: the FMI 3.0 calling sequence with valid strings and arrays.
    unsafe {
        let inst = f3::fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            0,
            0,
            null(),
            0,
            std::ptr::null_mut(),
            Some(logger3),
            None,
        );
        assert!(!inst.is_null());
        let on = c.warnings as u8;
        assert_eq!(f3::fmi3SetDebugLogging(inst, on, 1, &warn.as_ptr()), S3::Ok);
        let on = c.controller as u8;
        assert_eq!(
            f3::fmi3SetBoolean(inst, &vr("controller.enabled"), 1, &on, 1),
            S3::Ok
        );
        let mode = c.mode as i64;
        assert_eq!(
            f3::fmi3SetInt64(inst, &vr("motion.mode"), 1, &mode, 1),
            S3::Ok
        );
        assert_eq!(
            f3::fmi3EnterInitializationMode(inst, 0, 0.0, 0.0, 0, 0.0),
            S3::Ok
        );
        assert_eq!(f3::fmi3ExitInitializationMode(inst), S3::Ok);
        let (mut y, mut b) = ([0.0; 4], [0u8; 2]);
        let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        let mut t = 0.0;
        for k in 0..WARM_UP + STEPS {
            if k == WARM_UP {
                install_filter();
                ARMED.store(true, Relaxed);
            }
            let u = inputs_of(c, k);
            let h = h_of(k);
            at(4, k);
            let s = f3::fmi3SetFloat64(inst, ins.as_ptr(), 4, u.as_ptr(), 4);
            if s != S3::Ok {
                fail(4, s as i32);
            }
            at(5, k);
            let s = f3::fmi3DoStep(inst, t, h, 1, &mut ev, &mut term, &mut early, &mut last);
            if s != S3::Ok || term != 0 {
                fail(5, s as i32);
            }
            at(6, k);
            let s = f3::fmi3GetFloat64(inst, outs.as_ptr(), 4, y.as_mut_ptr(), 4);
            if s != S3::Ok {
                fail(6, s as i32);
            }
            at(7, k);
            let s = f3::fmi3GetBoolean(inst, flags.as_ptr(), 2, b.as_mut_ptr(), 2);
            if s != S3::Ok {
                fail(7, s as i32);
            }
            t += h;
        }
        std::hint::black_box((y, b));
        ARMED.store(false, Relaxed);
        report().unwrap().done.store(1, Relaxed);
        libc::_exit(0)
    }
}

/// The names of the system calls a planted bug would make, for the message.
fn syscall_name(nr: u64) -> &'static str {
    match nr as i64 {
        libc::SYS_write => "write",
        libc::SYS_futex => "futex",
        libc::SYS_mmap => "mmap",
        libc::SYS_munmap => "munmap",
        libc::SYS_brk => "brk",
        libc::SYS_clock_gettime => "clock_gettime",
        libc::SYS_getrandom => "getrandom",
        libc::SYS_sched_yield => "sched_yield",
        libc::SYS_openat => "openat",
        libc::SYS_read => "read",
        _ => "see the syscall table",
    }
}

/// A child running, with its shared page.
struct Child {
    what: String,
    pid: libc::pid_t,
    page: *mut c_void,
    /// The one notice the window must log (with logStatusWarning on): the step function
    /// (index into CALLS) and the step; its formatting may allocate there, and nowhere else.
    notice: Option<(u64, u64)>,
}

/// Forks a child that runs `run` (all children run at once: the machine's cores share them).
fn spawn(what: String, notice: Option<(u64, u64)>, run: impl FnOnce()) -> Child {
    // SAFETY: an anonymous shared page; the parent is single-threaded (harness = false), so
    // the child may run Rust code after fork.
    unsafe {
        let page = libc::mmap(
            std::ptr::null_mut(),
            4096,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_SHARED | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        assert_ne!(page, libc::MAP_FAILED);
        let pid = libc::fork();
        assert!(pid >= 0, "fork failed");
        if pid == 0 {
            REPORT.store(page as *mut Report, Relaxed);
            run();
            libc::_exit(5);
        }
        Child {
            what,
            pid,
            page,
            notice,
        }
    }
}

fn call_name(i: u64) -> &'static str {
    CALLS.get(i as usize).copied().unwrap_or("?")
}

/// Waits for a child and says what it met (None: nothing).
fn collect(c: Child) -> Option<String> {
    let Child {
        what,
        pid,
        page,
        notice,
    } = c;
    // SAFETY: the child's pid and its shared page, unmapped here once.
    unsafe {
        let r = &*(page as *const Report);
        let mut status = 0;
        assert_eq!(libc::waitpid(pid, &mut status, 0), pid);
        let call = |i: u64| CALLS.get(i as usize).copied().unwrap_or("?");
        let mut problems = vec![];
        let nr = r.syscall.load(Relaxed);
        if nr > 0 {
            problems.push(format!(
                "system call {} ({}) in {} at step {}",
                nr - 1,
                syscall_name(nr - 1),
                call(r.call.load(Relaxed)),
                r.step.load(Relaxed)
            ));
        }
        let n = r.allocs.load(Relaxed);
        let logged = r.logged.load(Relaxed);
        // With the notice expected: logged once, in its step, and allocating only there.
        let in_notice = |call: u64, step: u64| notice == Some((call, step));
        let notice_ok = match notice {
            None => true,
            Some((call, step)) => {
                if !(logged == 1
                    && in_notice(r.logged_call.load(Relaxed), r.logged_step.load(Relaxed) - 1))
                {
                    problems.push(format!(
                        "{logged} logger call(s) where one, the notice of {} at step {step}, was due (the first in {} at step {})",
                        call_name(call),
                        call_name(r.logged_call.load(Relaxed)),
                        r.logged_step.load(Relaxed) as i64 - 1
                    ));
                }
                n == 0
                    || (in_notice(r.alloc_call.load(Relaxed), r.alloc_step.load(Relaxed) - 1)
                        && r.alloc_last_step.load(Relaxed) == r.alloc_step.load(Relaxed))
            }
        };
        if n > 0 && (notice.is_none() || !notice_ok) {
            problems.push(format!(
                "{n} allocator call(s), the first in {} at step {} ({} bytes)",
                call(r.alloc_call.load(Relaxed)),
                r.alloc_step.load(Relaxed) - 1,
                r.alloc_size.load(Relaxed)
            ));
        }
        if logged > 0 && notice.is_none() {
            problems.push(format!(
                "{logged} logger call(s), the first in {} at step {}",
                call(r.logged_call.load(Relaxed)),
                r.logged_step.load(Relaxed) - 1
            ));
        }
        let failed = r.failed.load(Relaxed);
        if failed > 0 {
            problems.push(format!(
                "{} returned status {} at step {}",
                call(r.call.load(Relaxed)),
                failed - 1,
                r.step.load(Relaxed)
            ));
        }
        if r.done.load(Relaxed) != 1 && problems.is_empty() {
            problems.push(format!("the child ended early (wait status {status:#x})"));
        }
        libc::munmap(page, 4096);
        (!problems.is_empty()).then(|| format!("{what}: {}", problems.join("; ")))
    }
}

// ---- the static check ----

/// One function of the disassembly.
#[derive(Default)]
struct Func {
    name: String,
    /// Functions it calls, jumps to or takes the address of (by address).
    refs: BTreeSet<u64>,
    /// Shared-library functions it calls (names before '@').
    external: BTreeSet<String>,
    /// Atomic read-modify-write and syscall instructions (text).
    atomic: Vec<String>,
    /// Indirect calls whose target the disassembly cannot name.
    indirect: usize,
}

/// Where the walk stops: paths only an error takes. Each is checked dynamically when it runs
/// (the allocation counter, the filter, the logger count).
fn cold(name: &str) -> bool {
    const PREFIXES: &[&str] = &[
        // Panics (the C boundary turns one into fmi2Fatal; not a real-time path).
        "core::panicking::",
        "std::panicking::begin_panic",
        "std::panicking::rust_panic",
        "std::panicking::panic_count::",
        "std::panicking::try::cleanup",
        "std::panicking::catch_unwind::cleanup",
        "std::panic::resume_unwind",
        "core::result::unwrap_failed",
        "core::option::unwrap_failed",
        "core::option::expect_failed",
        "core::slice::index::",
        "core::cell::panic_already",
        "alloc::raw_vec::handle_error",
        "alloc::raw_vec::capacity_overflow",
        "alloc::alloc::handle_alloc_error",
        "__rust_start_panic",
        "rust_panic",
        "_Unwind_",
        "de_actuator::ffi::panic_text",
        // Allocation (counted at run time): the global allocator is this test's counter.
        "__rustc::__rust_alloc",
        "__rustc::__rust_dealloc",
        "__rustc::__rust_realloc",
        "__rustc::__rust_alloc_zeroed",
        "__rust_alloc",
        "__rust_dealloc",
        "__rust_realloc",
        "__rust_alloc_zeroed",
        // The FMI 3.0 variable index, built once per process by the first fmi3Instantiate*
        // (a Once); afterwards OnceLock::get_or_init is one acquire load.
        "std::sync::once_lock::OnceLock<T>::initialize",
        // The FMU's messages (an error, a Discard at the stroke end, a once-per-run warning):
        // formatted and handed to the importer's logger, which may do anything. Not
        // Boundary::tell, which the step calls: with its category off it must format nothing
        // (the walk goes through it, and the saturating cases run it in the window).
        "alloc::fmt::format",
        "de_actuator::face::Boundary::log",
        "de_actuator::face::Boundary::fail",
        "de_actuator::face::Boundary::error",
    ];
    PREFIXES.iter().any(|p| name.starts_with(p))
}

/// Shared-library functions allowed on the step path (no kernel, no lock).
const EXTERNAL_OK: &[&str] = &["memcpy", "memmove", "memset", "memcmp", "bcmp"];

fn parse_target(op: &str) -> Option<(u64, String)> {
    // "1c2d4 <name>" or "# 1c2d4 <name>" (a rip-relative operand's comment).
    let lt = op.find('<')?;
    let gt = op.rfind('>')?;
    let addr = op[..lt].trim().trim_start_matches('#').trim();
    let addr = addr.rsplit(' ').next()?;
    Some((
        u64::from_str_radix(addr, 16).ok()?,
        op[lt + 1..gt].to_string(),
    ))
}

/// A slot of the global offset table: the address it is relocated to, or the shared-library
/// symbol it binds.
enum Slot {
    Local(u64),
    External(String),
}

fn objdump(args: &[&str]) -> String {
    let exe = std::env::current_exe().expect("current_exe");
    let out = Command::new("objdump")
        .args(args)
        .arg(&exe)
        .output()
        .expect("objdump (binutils) must be installed");
    assert!(out.status.success(), "objdump {args:?} failed");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The dynamic relocations: position-independent code calls a function of this executable
/// through a GOT slot (`mov slot(%rip),%rax; call *%rax`), which the loader fills.
fn got_slots() -> BTreeMap<u64, Slot> {
    let mut slots = BTreeMap::new();
    for line in objdump(&["-R", "-C", "-w"]).lines() {
        let mut w = line.split_whitespace();
        let (Some(a), Some(ty), Some(v)) = (w.next(), w.next(), w.next()) else {
            continue;
        };
        let Ok(a) = u64::from_str_radix(a, 16) else {
            continue;
        };
        let slot = match ty {
            "R_X86_64_RELATIVE" => v
                .strip_prefix("*ABS*+0x")
                .and_then(|x| u64::from_str_radix(x, 16).ok())
                .map(Slot::Local),
            "R_X86_64_GLOB_DAT" | "R_X86_64_JUMP_SLOT" | "R_X86_64_64" => {
                Some(Slot::External(v.split('@').next().unwrap_or(v).to_string()))
            }
            _ => None,
        };
        if let Some(slot) = slot {
            slots.insert(a, slot);
        }
    }
    slots
}

fn disassemble() -> BTreeMap<u64, Func> {
    let slots = got_slots();
    let text = objdump(&["-d", "--no-show-raw-insn", "-C", "-w"]);
    let mut funcs: BTreeMap<u64, Func> = BTreeMap::new();
    let mut cur: Option<u64> = None;
    for line in text.lines() {
        if let Some(head) = line.strip_suffix(">:") {
            if let Some((a, n)) = head.split_once(" <") {
                if let Ok(a) = u64::from_str_radix(a, 16) {
                    funcs.insert(
                        a,
                        Func {
                            name: n.to_string(),
                            ..Func::default()
                        },
                    );
                    cur = Some(a);
                    continue;
                }
            }
        }
        let (Some(a), Some((_, ins))) = (cur, line.split_once(":\t")) else {
            continue;
        };
        let f = funcs.get_mut(&a).unwrap();
        let ins = ins.trim();
        let (mnem, ops) = ins.split_once(' ').unwrap_or((ins, ""));
        let ops = ops.trim();
        if mnem == "lock"
            || (mnem.starts_with("xchg") && ops.contains('('))
            || mnem == "syscall"
            || mnem == "sysenter"
            || mnem == "int"
        {
            f.atomic.push(ins.to_string());
        }
        if let Some((t, name)) = parse_target(ops) {
            let base = name.split('+').next().unwrap_or("");
            if let Some(slot) = slots.get(&t) {
                // A GOT slot, read by a call or a load (the call through a register follows).
                match slot {
                    Slot::Local(x) => {
                        f.refs.insert(*x);
                    }
                    Slot::External(e) => {
                        f.external.insert(e.clone());
                    }
                }
            } else if base.contains("@plt") || base.contains("@GLIBC") || base.contains("@@") {
                if mnem.starts_with("call") || mnem.starts_with("jmp") {
                    f.external
                        .insert(base.split('@').next().unwrap_or("").to_string());
                }
            } else if !name.contains('+') && t != a {
                // A call, a tail jump or a function's address taken (lea), at a function's
                // first byte.
                f.refs.insert(t);
            }
        } else if mnem.starts_with("call") && ops.starts_with('*') {
            f.indirect += 1;
        }
    }
    funcs
}

/// Problems on the paths from `roots` (names); empty when there are none.
fn static_problems(roots: &[&str]) -> Vec<String> {
    let funcs = disassemble();
    let by_name: BTreeMap<&str, u64> = funcs.iter().map(|(&a, f)| (f.name.as_str(), a)).collect();
    let mut parent: BTreeMap<u64, Option<u64>> = BTreeMap::new();
    let mut queue = VecDeque::new();
    for r in roots {
        let a = *by_name
            .get(r)
            .unwrap_or_else(|| panic!("{r} is not in the disassembly"));
        parent.insert(a, None);
        queue.push_back(a);
    }
    let mut problems = vec![];
    // The path from a root, shortened to the root, the last function of the FMU crate and
    // what it reaches from there.
    let path = |mut a: u64, parent: &BTreeMap<u64, Option<u64>>| {
        let mut names = vec![];
        while let Some(&p) = parent.get(&a) {
            names.push(funcs[&a].name.as_str());
            match p {
                Some(p) => a = p,
                None => break,
            }
        }
        names.reverse();
        let last_own = names
            .iter()
            .rposition(|n| n.starts_with("de_actuator::") || n.starts_with("<de_actuator::"))
            .unwrap_or(0);
        let mut shown = vec![names[0]];
        if last_own > 1 {
            shown.push("...");
        }
        shown.extend(&names[last_own.max(1)..]);
        shown.join(" -> ")
    };
    while let Some(a) = queue.pop_front() {
        let f = &funcs[&a];
        if let Some(i) = f.atomic.first() {
            problems.push(format!(
                "`{i}` ({} such instruction(s)) in {}",
                f.atomic.len(),
                path(a, &parent)
            ));
        }
        for e in &f.external {
            if !EXTERNAL_OK.contains(&e.as_str()) && !cold(e) {
                problems.push(format!("a call of {e} in {}", path(a, &parent)));
            }
        }
        for &t in &f.refs {
            if let Some(g) = funcs.get(&t) {
                if !cold(&g.name) && !parent.contains_key(&t) {
                    parent.insert(t, Some(a));
                    queue.push_back(t);
                }
            }
        }
    }
    let reached = parent.len();
    eprintln!("static walk: {reached} functions on the step path");
    problems
}

fn main() {
    let only = std::env::args().nth(1);
    let mut problems = vec![];
    let t0 = std::time::Instant::now();
    let mut children = vec![];
    for c in &CASES {
        for (face, child) in [("FMI 2.0", child2 as fn(&Case) -> !), ("FMI 3.0", child3)] {
            let what = format!("{face}, {}", c.name);
            if only.as_deref().is_some_and(|o| !what.contains(o)) {
                continue;
            }
            // The step function's index in CALLS: fmi2DoStep 1, fmi3DoStep 5.
            let do_step = if face == "FMI 2.0" { 1 } else { 5 };
            let notice = c.saturate_at.filter(|_| c.warnings).map(|k| (do_step, k));
            children.push(spawn(what, notice, || child(c)));
        }
    }
    for c in children {
        let what = c.what.clone();
        let notice = c.notice.is_some();
        match collect(c) {
            None if notice => eprintln!(
                "{what}: {STEPS} steps, no system call; one message, the notice, allocating in its step only"
            ),
            None => eprintln!("{what}: {STEPS} steps, no system call, allocation or message"),
            Some(p) => problems.push(p),
        }
    }
    eprintln!("dynamic check: {:.1} s", t0.elapsed().as_secs_f64());
    let t0 = std::time::Instant::now();
    problems.extend(static_problems(&CALLS));
    eprintln!("static check: {:.1} s", t0.elapsed().as_secs_f64());
    if problems.is_empty() {
        eprintln!("realtime: ok");
    } else {
        for p in problems.iter().take(12) {
            eprintln!("FAILED: {p}");
        }
        if problems.len() > 12 {
            eprintln!("FAILED: ... and {} more", problems.len() - 12);
        }
        std::process::exit(1);
    }
}
