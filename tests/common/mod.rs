//! Test helpers that drive the FMU through its exported C functions, as an importer does, with
//! the project's FMI driver (`de-actuator-driver`). The functions come from the FMU crate
//! linked into the test executable ([`linked`]), so that a test may mix the driver's calls with
//! direct calls of `de_actuator::fmi2::exports` on the same component, and so that a counting
//! global allocator sees the FMU's allocations; [`binary`] loads the same functions from the
//! built shared library instead (`tests/driver.rs` checks that both run bit-identically).
#![allow(dead_code)]

pub mod oracle;

use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::model_description;
use de_actuator::variables;
use de_actuator_driver::fmi2::{self as drv, Status as DrvStatus};
#[allow(unused_imports)]
pub use de_actuator_driver::fmi2::{Api, Instance, Log, Message};
use std::ffi::{c_int, c_void, CString};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// The FMU's FMI 2.0 exports linked into this executable, by name. Rust takes a linked
/// function's address only by naming it, so the names are written here once; [`linked`]
/// refuses to run if they and the driver's tables ([`drv::functions`]) differ.
pub fn linked_functions() -> Vec<(&'static str, *const c_void)> {
    macro_rules! named {
        ($($f:ident),* $(,)?) => {
            vec![$((stringify!($f), $f as *const c_void)),*]
        };
    }
    named!(
        fmi2GetTypesPlatform,
        fmi2GetVersion,
        fmi2SetDebugLogging,
        fmi2Instantiate,
        fmi2FreeInstance,
        fmi2SetupExperiment,
        fmi2EnterInitializationMode,
        fmi2ExitInitializationMode,
        fmi2Terminate,
        fmi2Reset,
        fmi2GetReal,
        fmi2GetInteger,
        fmi2GetBoolean,
        fmi2GetString,
        fmi2SetReal,
        fmi2SetInteger,
        fmi2SetBoolean,
        fmi2SetString,
        fmi2GetFMUstate,
        fmi2SetFMUstate,
        fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate,
        fmi2DeSerializeFMUstate,
        fmi2GetDirectionalDerivative,
        fmi2SetRealInputDerivatives,
        fmi2GetRealOutputDerivatives,
        fmi2DoStep,
        fmi2CancelStep,
        fmi2GetStatus,
        fmi2GetRealStatus,
        fmi2GetIntegerStatus,
        fmi2GetBooleanStatus,
        fmi2GetStringStatus,
        fmi2EnterEventMode,
        fmi2NewDiscreteStates,
        fmi2EnterContinuousTimeMode,
        fmi2CompletedIntegratorStep,
        fmi2SetTime,
        fmi2SetContinuousStates,
        fmi2GetDerivatives,
        fmi2GetEventIndicators,
        fmi2GetContinuousStates,
        fmi2GetNominalsOfContinuousStates,
    )
}

/// Ok if `linked` and `driver` hold the same names; Err names those missing from either side
/// and any name given twice.
pub fn same_names<'a>(
    linked: impl IntoIterator<Item = &'a str>,
    driver: impl IntoIterator<Item = &'a str>,
) -> Result<(), String> {
    let (linked, driver): (Vec<_>, Vec<_>) =
        (linked.into_iter().collect(), driver.into_iter().collect());
    let twice = |v: &[&'a str]| -> Vec<&'a str> {
        v.iter()
            .enumerate()
            .filter(|(i, n)| v[..*i].contains(n))
            .map(|(_, n)| *n)
            .collect()
    };
    let not_in = |a: &[&'a str], b: &[&'a str]| -> Vec<&'a str> {
        a.iter().filter(|n| !b.contains(n)).copied().collect()
    };
    let problems: Vec<String> = [
        ("not linked", not_in(&driver, &linked)),
        ("not in the driver's tables", not_in(&linked, &driver)),
        ("linked twice", twice(&linked)),
        ("twice in the driver's tables", twice(&driver)),
    ]
    .into_iter()
    .filter(|(_, names)| !names.is_empty())
    .map(|(what, names)| format!("{what}: {}", names.join(", ")))
    .collect();
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("; "))
    }
}

/// The FMU's exports linked into this executable, as a driver [`Api`].
pub fn linked() -> &'static Arc<Api> {
    static API: OnceLock<Arc<Api>> = OnceLock::new();
    API.get_or_init(|| {
        let linked = linked_functions();
        if let Err(e) = same_names(linked.iter().map(|f| f.0), drv::functions()) {
            panic!("the FMU's linked FMI 2.0 functions and the driver's tables differ: {e}");
        }
        let table = |name: &str| linked.iter().find(|f| f.0 == name).map(|f| f.1);
        // SAFETY: these are the FMU's exports, whose signatures are the FMI 2.0 headers'.
        unsafe { Api::from_lookup(&table) }.expect("the FMU exports every FMI 2.0 CS function")
    })
}

/// The FMU's shared library of this profile (`target/<profile>/libde_actuator.so`, next to the
/// folder of this test executable), loaded by the driver. `cargo test` builds only the rlib for
/// integration tests, so this builds the library (`cargo build --lib`, in the test's own
/// profile) once per test binary.
pub fn binary() -> Arc<Api> {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    let lib = LIB.get_or_init(|| {
        let exe = std::env::current_exe().expect("the test executable's path");
        let dir: PathBuf = exe
            .parent()
            .and_then(|deps| deps.parent())
            .expect("target/<profile>/deps")
            .into();
        // The profile of this test executable: its folder's name, but `dev` writes to debug/.
        let profile = match dir.file_name().and_then(|n| n.to_str()) {
            Some("debug") | None => "dev",
            Some(name) => name,
        };
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = std::process::Command::new(cargo);
        cmd.args(["build", "--quiet", "--lib", "-p", "de-actuator"])
            .args(["--profile", profile])
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        let ok = cmd.status().map(|s| s.success());
        assert!(matches!(ok, Ok(true)), "cargo build --lib failed: {ok:?}");
        dir.join(format!("libde_actuator{}", std::env::consts::DLL_SUFFIX))
    });
    Api::load(lib).unwrap_or_else(|e| panic!("{e}"))
}

/// The rlib's status of a driver status.
pub fn status(s: DrvStatus) -> Status {
    match s {
        DrvStatus::Ok => Status::Ok,
        DrvStatus::Warning => Status::Warning,
        DrvStatus::Discard => Status::Discard,
        DrvStatus::Error => Status::Error,
        DrvStatus::Fatal => Status::Fatal,
        DrvStatus::Pending => Status::Pending,
        DrvStatus::Other(x) => panic!("the FMU returned the status {x}, not an fmi2Status"),
    }
}

/// An FMU instance (driver [`Instance`]) with a recording logger.
pub struct Fmu {
    pub c: Fmi2Component,
    pub log: Arc<Log>,
    pub inst: Instance,
}

pub fn vr(name: &str) -> u32 {
    variables::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

impl Fmu {
    /// fmi2Instantiate with any GUID and type, logger recording into the returned log;
    /// the component may be NULL. The callbacks must outlive the component.
    pub fn instantiate_with(
        guid: &str,
        fmu_type: c_int,
        logging_on: bool,
    ) -> (Fmi2Component, Box<Log>, Box<CallbackFunctions>) {
        let log: Box<Log> = Box::default();
        let d = drv::instance::callbacks(&log);
        let cb = Box::new(CallbackFunctions {
            // The driver's fmi2CallbackLogger type is the FMU crate's LoggerFn.
            logger: d.logger,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: d.component_environment,
        });
        let name = CString::new("test").unwrap();
        let guid = CString::new(guid).unwrap();
        let res = CString::new("file:///tmp/resources").unwrap();
        // SAFETY: valid C strings; CallbackFunctions is laid out as fmi2CallbackFunctions.
        let c = unsafe {
            (linked().common.instantiate)(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb as *const CallbackFunctions as *const drv::Callbacks,
                0,
                logging_on as c_int,
            )
        };
        (c, log, cb)
    }

    pub fn new() -> Self {
        Self::of(linked())
    }

    /// A Co-Simulation instance of `api` (logging off).
    pub fn of(api: &Arc<Api>) -> Self {
        Self::of_guid(api, model_description::guid())
    }

    /// A Co-Simulation instance of the model that `guid` names (the plant or the controller).
    pub fn of_guid(api: &Arc<Api>, guid: &str) -> Self {
        let inst = Instance::new(
            api,
            "test",
            FMI2_CO_SIMULATION,
            guid,
            "file:///tmp/resources",
            false,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        Fmu {
            c: inst.c(),
            log: inst.log().clone(),
            inst,
        }
    }

    /// Instantiated, start values set, initialized (embedded controller on, the default).
    pub fn started(reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Self {
        Self::started_with(reals, ints, true)
    }

    /// As `started`, with the embedded controller off: V1_in and V2_in drive the films.
    pub fn open_loop(reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Self {
        Self::started_with(reals, ints, false)
    }

    fn started_with(reals: &[(&str, f64)], ints: &[(&str, i32)], controller: bool) -> Self {
        Self::started_in(linked(), reals, ints, controller)
    }

    /// As `started`/`open_loop`, on the functions of `api`.
    pub fn started_in(
        api: &Arc<Api>,
        reals: &[(&str, f64)],
        ints: &[(&str, i32)],
        controller: bool,
    ) -> Self {
        let f = Self::of(api);
        assert_eq!(f.setup(0.0), Status::Ok);
        assert_eq!(
            status(
                f.inst
                    .set_boolean(&[vr("controller.enabled")], &[controller])
            ),
            Status::Ok
        );
        for (n, v) in reals {
            assert_eq!(f.set_real(n, *v), Status::Ok, "{n}");
        }
        for (n, v) in ints {
            assert_eq!(f.set_int(n, *v), Status::Ok, "{n}");
        }
        assert_eq!(status(f.inst.enter_initialization_mode()), Status::Ok);
        assert_eq!(
            status(f.inst.exit_initialization_mode()),
            Status::Ok,
            "{:?}",
            f.messages()
        );
        f
    }

    pub fn setup(&self, t0: f64) -> Status {
        status(self.inst.setup_experiment(t0))
    }

    pub fn set_real(&self, name: &str, v: f64) -> Status {
        status(self.inst.set_real(&[vr(name)], &[v]))
    }

    pub fn set_int(&self, name: &str, v: i32) -> Status {
        status(self.inst.set_integer(&[vr(name)], &[v]))
    }

    pub fn real(&self, name: &str) -> f64 {
        self.real_checked(name)
            .unwrap_or_else(|s| panic!("{name}: {s:?}: {:?}", self.messages()))
    }

    pub fn real_checked(&self, name: &str) -> Result<f64, Status> {
        let mut v = [f64::NAN];
        match status(self.inst.get_real(&[vr(name)], &mut v)) {
            Status::Ok => Ok(v[0]),
            s => Err(s),
        }
    }

    pub fn step(&self, t: f64, h: f64) -> Status {
        status(self.inst.do_step(t, h))
    }

    pub fn messages(&self) -> Vec<String> {
        self.inst.messages()
    }

    pub fn last_message(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }
}

/// Runs `n` steps of `h` and returns F_int and delta after each.
pub fn trace(f: &Fmu, n: usize, h: f64) -> Vec<(f64, f64)> {
    let mut t = 0.0;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        assert_eq!(f.step(t, h), Status::Ok, "{:?}", f.messages());
        t += h;
        out.push((f.real("F_int"), f.real("delta")));
    }
    out
}

// ---- FMU states through the C functions ----

/// A new FMU state of the instance's current state (fmi2GetFMUstate).
pub fn get_state(f: &Fmu) -> Fmi2FmuState {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, Status::Ok);
    assert!(!s.is_null());
    s
}

/// The serialized bytes of state `s` (fmi2SerializedFMUstateSize, fmi2SerializeFMUstate).
/// The handle is only passed on: the FMU looks it up in its table of live states (a handle
/// it does not know is refused), it never dereferences it.
#[allow(clippy::not_unsafe_ptr_arg_deref)]
pub fn serialize(f: &Fmu, s: Fmi2FmuState) -> Vec<u8> {
    let mut n = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut n) },
        Status::Ok,
        "{:?}",
        f.messages()
    );
    let mut bytes = vec![0u8; n];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr() as *mut Fmi2Byte, n) },
        Status::Ok
    );
    bytes
}

/// fmi2DeSerializeFMUstate of `bytes` into a new state: its status and the state.
pub fn deserialize(f: &Fmu, bytes: &[u8]) -> (Status, Fmi2FmuState) {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    let st = unsafe {
        fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut s)
    };
    (st, s)
}

/// Frees state `s` (fmi2FreeFMUstate), which sets the handle to NULL.
pub fn free_state(f: &Fmu, mut s: Fmi2FmuState) {
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, Status::Ok);
    assert!(s.is_null());
}
