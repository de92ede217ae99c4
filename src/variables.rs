//! The variable table: the single source of truth for value references, types, causality,
//! variability, start values, units, and descriptions. The getters and setters, the rules of
//! what may be set when, the modelDescription.xml and the documentation all come from it.

/// The plant's model identifier: the name of the shared library inside DEActuator.fmu, its
/// modelName, and the name an instance of the plant reports.
pub const MODEL_IDENTIFIER: &str = "DEActuator";

/// Causality of a variable (FMI 2.0 section 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// Variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// The value type and its attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Real {
        start: Option<f64>,
        unit: &'static str,
        display_unit: &'static str,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        start: i32,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: bool,
    },
    String {
        start: &'static str,
    },
    /// An Enumeration of the type named `ty` in [`ENUMERATIONS`]; the value is an Integer.
    Enumeration {
        ty: &'static str,
        start: i32,
    },
}

/// The FMI base type a variable is read and written with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    #[inline]
    pub fn base_type(&self) -> BaseType {
        match self {
            Kind::Real { .. } => BaseType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => BaseType::Integer,
            Kind::Boolean { .. } => BaseType::Boolean,
            Kind::String { .. } => BaseType::String,
        }
    }
}

/// One model variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub description: &'static str,
    /// Knowns this variable depends on, by name (ModelStructure); empty for the held outputs.
    pub depends_on: &'static [&'static str],
}

/// An enumeration type: name, description, and (item name, value, description).
pub struct EnumType {
    pub name: &'static str,
    pub items: &'static [(&'static str, i32, &'static str)],
}

pub const ENUMERATIONS: &[EnumType] = &[EnumType {
    name: "MotionMode",
    items: &[
        (
            "profile",
            1,
            "imposed sinusoid delta = A sin(2 pi f t): the paper's test bench",
        ),
        ("position", 2, "delta_in and delta_dot_in impose the motion"),
        (
            "force",
            3,
            "F_ext_in drives the output; m delta_ddot = F_ext - F_act",
        ),
    ],
}];

/// A unit: name, SI base-unit exponents (kg, m, s, A, rad) and its display units (name, factor).
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub rad: i32,
    pub display: &'static [(&'static str, f64)],
}

pub const UNITS: &[Unit] = &[
    Unit {
        name: "m",
        kg: 0,
        m: 1,
        s: 0,
        a: 0,
        rad: 0,
        display: &[("mm", 1000.0)],
    },
    Unit {
        name: "m/s",
        kg: 0,
        m: 1,
        s: -1,
        a: 0,
        rad: 0,
        display: &[("mm/s", 1000.0)],
    },
    Unit {
        name: "m/s2",
        kg: 0,
        m: 1,
        s: -2,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "N/s",
        kg: 1,
        m: 1,
        s: -3,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "V/s",
        kg: 1,
        m: 2,
        s: -4,
        a: -1,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "kg",
        kg: 1,
        m: 0,
        s: 0,
        a: 0,
        rad: 0,
        display: &[("g", 1000.0)],
    },
    Unit {
        name: "s",
        kg: 0,
        m: 0,
        s: 1,
        a: 0,
        rad: 0,
        display: &[("ms", 1000.0)],
    },
    Unit {
        name: "Hz",
        kg: 0,
        m: 0,
        s: -1,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "1/s",
        kg: 0,
        m: 0,
        s: -1,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "N",
        kg: 1,
        m: 1,
        s: -2,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "Pa",
        kg: 1,
        m: -1,
        s: -2,
        a: 0,
        rad: 0,
        display: &[("kPa", 0.001)],
    },
    Unit {
        name: "V",
        kg: 1,
        m: 2,
        s: -3,
        a: -1,
        rad: 0,
        display: &[("kV", 0.001)],
    },
    Unit {
        name: "rad",
        kg: 0,
        m: 0,
        s: 0,
        a: 0,
        rad: 1,
        display: &[("deg", 57.295_779_513_082_32)],
    },
    Unit {
        name: "N/m",
        kg: 1,
        m: 0,
        s: -2,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "m2",
        kg: 0,
        m: 2,
        s: 0,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "N2",
        kg: 2,
        m: 2,
        s: -4,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "N2/s",
        kg: 2,
        m: 2,
        s: -5,
        a: 0,
        rad: 0,
        display: &[],
    },
    Unit {
        name: "N.m/rad",
        kg: 1,
        m: 2,
        s: -2,
        a: 0,
        rad: -1,
        display: &[("mN.m/rad", 1000.0)],
    },
];

/// Value references, one constant per variable. Append only: users store these numbers.
pub mod vr {
    pub const R_RING: u32 = 1;
    pub const R_PLATFORM: u32 = 2;
    pub const D: u32 = 3;
    pub const M: u32 = 4;
    pub const V_MAX: u32 = 5;
    pub const FILM_T0: u32 = 10;
    pub const FILM_LAMBDA_P: u32 = 11;
    pub const FILM_LAMBDA_R: u32 = 12;
    pub const FILM_EPS_R: u32 = 13;
    pub const FILM_CHI: u32 = 14;
    pub const FILM_XI: u32 = 15;
    pub const FILM_C1: u32 = 16;
    pub const FILM_C2: u32 = 17;
    pub const FILM_C3: u32 = 18;
    pub const QLV_C0: u32 = 20;
    pub const QLV_C1: u32 = 21;
    pub const QLV_C2: u32 = 22;
    pub const QLV_NU1: u32 = 23;
    pub const QLV_NU2: u32 = 24;
    pub const SPRING_E: u32 = 30;
    pub const SPRING_R_C: u32 = 31;
    pub const SPRING_R_R: u32 = 32;
    pub const SPRING_K1: u32 = 33;
    pub const SPRING_K2: u32 = 34;
    pub const SPRING_K3: u32 = 35;
    pub const SPRING_THETA_C0: u32 = 36;
    pub const SPRING_THETA_P0: u32 = 37;
    pub const DRIVER_F_C: u32 = 40;
    pub const DRIVER_ENABLED: u32 = 41;
    pub const MOTION_MODE: u32 = 50;
    pub const MOTION_AMPLITUDE: u32 = 51;
    pub const MOTION_FREQUENCY: u32 = 52;
    pub const MOTION_DELTA_START: u32 = 53;
    pub const MOTION_DELTA_DOT_START: u32 = 54;
    pub const SOLVER_MAX_STEP: u32 = 60;
    pub const LABEL: u32 = 70;
    pub const SENSOR_TS: u32 = 300;
    pub const SENSOR_VAR_POS: u32 = 301;
    pub const SENSOR_VAR_FORCE: u32 = 302;
    pub const SENSOR_NOISE: u32 = 303;
    pub const SENSOR_SEED: u32 = 304;
    pub const CONTROLLER_ENABLED: u32 = 310;
    pub const CONTROLLER_TS: u32 = 311;
    pub const CONTROLLER_M: u32 = 312;
    pub const CONTROLLER_K_L: u32 = 313;
    pub const CONTROLLER_U1: u32 = 314;
    pub const CONTROLLER_U2: u32 = 315;
    pub const CONTROLLER_W_POS: u32 = 316;
    pub const CONTROLLER_W_FORCE: u32 = 317;
    pub const CONTROLLER_G: u32 = 318;
    /// `controller.L[i,j]` is L_FIRST + 2 (i - 1) + (j - 1).
    pub const CONTROLLER_L_FIRST: u32 = 320;
    pub const REFERENCE_USE_INPUT: u32 = 330;
    pub const REFERENCE_AMPLITUDE: u32 = 331;
    pub const REFERENCE_PERIOD: u32 = 332;
    pub const V1_IN: u32 = 100;
    pub const V2_IN: u32 = 101;
    pub const DELTA_IN: u32 = 102;
    pub const DELTA_DOT_IN: u32 = 103;
    pub const F_EXT_IN: u32 = 104;
    pub const F_REF_IN: u32 = 105;
    pub const DELTA: u32 = 200;
    pub const DELTA_DOT: u32 = 201;
    pub const DELTA_DDOT: u32 = 202;
    pub const F_INT: u32 = 203;
    pub const F_ACT: u32 = 204;
    pub const F_S: u32 = 205;
    pub const V1: u32 = 206;
    pub const V2: u32 = 207;
    pub const F_EM1: u32 = 208;
    pub const F_EM2: u32 = 209;
    pub const F_VE1: u32 = 210;
    pub const F_VE2: u32 = 211;
    pub const DELTA_MEAS: u32 = 400;
    pub const F_INT_MEAS: u32 = 401;
    pub const F_REF: u32 = 402;
    pub const V1_CMD: u32 = 403;
    pub const V2_CMD: u32 = 404;
    pub const V1_SATURATED: u32 = 405;
    pub const V2_SATURATED: u32 = 406;
    pub const EST_DELTA: u32 = 407;
    pub const EST_DELTA_DOT: u32 = 408;
    pub const EST_F_DIST: u32 = 409;
    pub const EST_F_INT: u32 = 410;
    pub const F_DIST: u32 = 411;
    /// The continuous states (Model Exchange), in the order of the state vector, and their
    /// derivatives.
    pub const STATE_FIRST: u32 = 500;
    pub const DER_FIRST: u32 = 520;
}

use Causality as C;
use Variability as V;

const fn real(
    start: f64,
    unit: &'static str,
    display_unit: &'static str,
    min: Option<f64>,
    max: Option<f64>,
) -> Kind {
    Kind::Real {
        start: Some(start),
        unit,
        display_unit,
        min,
        max,
    }
}

const fn real_out(unit: &'static str, display_unit: &'static str) -> Kind {
    Kind::Real {
        start: None,
        unit,
        display_unit,
        min: None,
        max: None,
    }
}

const fn param(name: &'static str, vr: u32, kind: Kind, description: &'static str) -> Var {
    Var {
        name,
        vr,
        kind,
        causality: C::Parameter,
        variability: V::Fixed,
        description,
        depends_on: &[],
    }
}

const fn input(name: &'static str, vr: u32, kind: Kind, description: &'static str) -> Var {
    Var {
        name,
        vr,
        kind,
        causality: C::Input,
        variability: V::Continuous,
        description,
        depends_on: &[],
    }
}

const fn output(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display: &'static str,
    depends_on: &'static [&'static str],
    description: &'static str,
) -> Var {
    Var {
        name,
        vr,
        kind: real_out(unit, display),
        causality: C::Output,
        variability: V::Continuous,
        description,
        depends_on,
    }
}

const fn discrete(name: &'static str, vr: u32, kind: Kind, description: &'static str) -> Var {
    Var {
        name,
        vr,
        kind,
        causality: C::Output,
        variability: V::Discrete,
        description,
        depends_on: HELD,
    }
}

const fn gain(name: &'static str, vr: u32, description: &'static str) -> Var {
    Var {
        name,
        vr,
        kind: real_out("", ""),
        causality: C::CalculatedParameter,
        variability: V::Fixed,
        description,
        depends_on: &[
            "controller.m",
            "controller.K_l",
            "controller.U1",
            "controller.U2",
            "controller.W_pos",
            "controller.W_force",
        ],
    }
}

/// A continuous state of Model Exchange (a local).
const fn state(name: &'static str, vr: u32, unit: &'static str, description: &'static str) -> Var {
    Var {
        name,
        vr,
        kind: real_out(unit, ""),
        causality: C::Local,
        variability: V::Continuous,
        description,
        depends_on: &[],
    }
}

const POS: Option<f64> = Some(0.0);
const ONE: Option<f64> = Some(1.0);

/// Outputs are computed by the step (or by initialization) and held between steps: inputs
/// set at a communication point act from there on, so no output depends directly on an input.
const HELD: &[&str] = &[];

/// Every variable of the FMU, in the order of the modelDescription.
pub const VARIABLES: &[Var] = &[
    // Geometry and mass.
    param(
        "r_M",
        vr::R_RING,
        real(0.040, "m", "mm", POS, None),
        "internal radius of the frame rings r_M",
    ),
    param(
        "r_m",
        vr::R_PLATFORM,
        real(0.012, "m", "mm", POS, None),
        "external radius of the moving platform r_m (< r_M)",
    ),
    param(
        "d",
        vr::D,
        real(0.020, "m", "mm", POS, None),
        "half ring distance; central position x = d; stroke |delta| < d",
    ),
    param(
        "m",
        vr::M,
        real(0.105, "kg", "g", POS, None),
        "effective moving mass, sensor included (eq 14)",
    ),
    param(
        "V_max",
        vr::V_MAX,
        real(6700.0, "V", "kV", POS, None),
        "maximum driver voltage",
    ),
    // Film, eqs 2 and 9.
    param(
        "film.t0",
        vr::FILM_T0,
        real(1.5e-3, "m", "mm", POS, None),
        "undeformed film thickness t0",
    ),
    param(
        "film.lambda_p",
        vr::FILM_LAMBDA_P,
        real(4.0, "", "", POS, None),
        "equibiaxial pre-stretch lambda_p (> lambda_r)",
    ),
    param(
        "film.lambda_r",
        vr::FILM_LAMBDA_R,
        real(1.6, "", "", POS, None),
        "permanent set lambda_r",
    ),
    param(
        "film.eps_r",
        vr::FILM_EPS_R,
        real(4.5, "", "", POS, None),
        "relative permittivity (eq 2)",
    ),
    param(
        "film.chi",
        vr::FILM_CHI,
        real(0.6, "", "", POS, None),
        "correction factor of the Maxwell force chi (eq 2)",
    ),
    param(
        "film.xi",
        vr::FILM_XI,
        real(0.93, "", "", POS, None),
        "correction factor of the elastic force xi (eq 9)",
    ),
    param(
        "film.C1",
        vr::FILM_C1,
        real(30488.0, "Pa", "kPa", None, None),
        "Yeoh constant C1 (eq 9)",
    ),
    param(
        "film.C2",
        vr::FILM_C2,
        real(151.0, "Pa", "kPa", None, None),
        "Yeoh constant C2 (eq 9)",
    ),
    param(
        "film.C3",
        vr::FILM_C3,
        real(8.0, "Pa", "kPa", None, None),
        "Yeoh constant C3 (eq 9)",
    ),
    // QLV, eqs 3-8.
    param(
        "qlv.c0",
        vr::QLV_C0,
        real(0.83, "", "", None, None),
        "long-term coefficient c0 of g(t) (eq 5)",
    ),
    param(
        "qlv.c1",
        vr::QLV_C1,
        real(0.22, "", "", None, None),
        "Prony coefficient c1 of g(t) (eq 5)",
    ),
    Var {
        name: "qlv.c2",
        vr: vr::QLV_C2,
        kind: Kind::Real {
            start: None,
            unit: "",
            display_unit: "",
            min: None,
            max: None,
        },
        causality: C::CalculatedParameter,
        variability: V::Fixed,
        description: "Prony coefficient c2 = 1 - c0 - c1 (eq 5); may be negative",
        depends_on: &["qlv.c0", "qlv.c1"],
    },
    param(
        "qlv.nu1",
        vr::QLV_NU1,
        real(4.30, "1/s", "", POS, None),
        "relaxation rate nu1 (eq 5)",
    ),
    param(
        "qlv.nu2",
        vr::QLV_NU2,
        real(0.70, "1/s", "", POS, None),
        "relaxation rate nu2 (eq 5)",
    ),
    // Bias spring, eqs 10-11.
    param(
        "spring.e",
        vr::SPRING_E,
        real(0.032, "m", "mm", POS, None),
        "slider-crank eccentricity e",
    ),
    param(
        "spring.r_c",
        vr::SPRING_R_C,
        real(0.0345, "m", "mm", POS, None),
        "crank length r_c",
    ),
    param(
        "spring.r_r",
        vr::SPRING_R_R,
        real(0.0212, "m", "mm", POS, None),
        "connecting-rod length r_r",
    ),
    param(
        "spring.k1",
        vr::SPRING_K1,
        real(1e-3, "N.m/rad", "mN.m/rad", POS, None),
        "torsional stiffness of joint 1",
    ),
    param(
        "spring.k2",
        vr::SPRING_K2,
        real(1e-3, "N.m/rad", "mN.m/rad", POS, None),
        "torsional stiffness of joint 2",
    ),
    param(
        "spring.k3",
        vr::SPRING_K3,
        real(51e-3, "N.m/rad", "mN.m/rad", POS, None),
        "torsional stiffness of joint 3",
    ),
    param(
        "spring.theta_c0",
        vr::SPRING_THETA_C0,
        real(0.453_785_605_518_525_7, "rad", "deg", None, None),
        "undeflected crank angle theta_c0 (26 deg)",
    ),
    param(
        "spring.theta_p0",
        vr::SPRING_THETA_P0,
        real(4.049_163_864_626_845, "rad", "deg", None, None),
        "undeflected rod angle theta_p0 (232 deg)",
    ),
    // Drivers.
    param(
        "driver.f_c",
        vr::DRIVER_F_C,
        real(12.0, "Hz", "", POS, None),
        "cut-off frequency of the HV drivers' first-order low-pass",
    ),
    param(
        "driver.enabled",
        vr::DRIVER_ENABLED,
        Kind::Boolean { start: true },
        "true: 12 Hz drivers; false: ideal drivers (V = clamped command)",
    ),
    // Motion.
    param(
        "motion.mode",
        vr::MOTION_MODE,
        Kind::Enumeration {
            ty: "MotionMode",
            start: 1,
        },
        "motion coupling: 1 profile, 2 position, 3 force",
    ),
    param(
        "motion.amplitude",
        vr::MOTION_AMPLITUDE,
        real(0.01, "m", "mm", POS, None),
        "profile amplitude A (profile mode)",
    ),
    param(
        "motion.frequency",
        vr::MOTION_FREQUENCY,
        real(0.5, "Hz", "", POS, None),
        "profile frequency f (profile mode)",
    ),
    param(
        "motion.delta_start",
        vr::MOTION_DELTA_START,
        real(0.0, "m", "mm", None, None),
        "initial position (force mode)",
    ),
    param(
        "motion.delta_dot_start",
        vr::MOTION_DELTA_DOT_START,
        real(0.0, "m/s", "mm/s", None, None),
        "initial velocity (force mode)",
    ),
    param(
        "solver.max_step",
        vr::SOLVER_MAX_STEP,
        real(1e-3, "s", "ms", POS, ONE),
        "largest internal substep; substeps lie on the grid k*max_step",
    ),
    param(
        "label",
        vr::LABEL,
        Kind::String { start: "" },
        "free text that prefixes this instance's log messages",
    ),
    // Sensors.
    param(
        "sensor.Ts",
        vr::SENSOR_TS,
        real(1e-3, "s", "ms", POS, None),
        "sampling period of delta_meas and F_int_meas",
    ),
    param(
        "sensor.var_pos",
        vr::SENSOR_VAR_POS,
        real(8e-10, "m2", "", POS, None),
        "variance of the position sensor noise",
    ),
    param(
        "sensor.var_force",
        vr::SENSOR_VAR_FORCE,
        real(1e-4, "N2", "", POS, None),
        "variance of the force sensor noise",
    ),
    param(
        "sensor.noise",
        vr::SENSOR_NOISE,
        Kind::Boolean { start: true },
        "add zero-mean Gaussian noise to the samples",
    ),
    param(
        "sensor.seed",
        vr::SENSOR_SEED,
        Kind::Integer {
            start: 1,
            min: None,
            max: None,
        },
        "seed of the sensor noise: the same seed gives the same samples",
    ),
    // Controller, eqs 15-19.
    param(
        "controller.enabled",
        vr::CONTROLLER_ENABLED,
        Kind::Boolean { start: true },
        "true: the embedded force controller drives the films; false: V1_in and V2_in do",
    ),
    param(
        "controller.Ts",
        vr::CONTROLLER_TS,
        real(1e-3, "s", "ms", POS, None),
        "controller and observer period",
    ),
    param(
        "controller.m",
        vr::CONTROLLER_M,
        real(0.105, "kg", "g", POS, None),
        "mass of the controller's linear model (eq 14)",
    ),
    param(
        "controller.K_l",
        vr::CONTROLLER_K_L,
        real(66.5, "N/m", "", None, None),
        "stiffness of the controller's linear model (eqs 13, 14, 17)",
    ),
    param(
        "controller.U1",
        vr::CONTROLLER_U1,
        real(10.0, "N2/s", "", POS, None),
        "intensity of the process noise u1 (drives F_int in eq 15.2 as printed)",
    ),
    param(
        "controller.U2",
        vr::CONTROLLER_U2,
        real(10.0, "N2/s", "", POS, None),
        "intensity of the process noise u2 (drives F_dist in eq 15.2 as printed)",
    ),
    param(
        "controller.W_pos",
        vr::CONTROLLER_W_POS,
        real(8e-10, "m2", "", POS, None),
        "position measurement noise variance assumed by the observer",
    ),
    param(
        "controller.W_force",
        vr::CONTROLLER_W_FORCE,
        real(1e-4, "N2", "", POS, None),
        "force measurement noise variance assumed by the observer",
    ),
    Var {
        name: "controller.G",
        vr: vr::CONTROLLER_G,
        kind: real(3.0, "", "", POS, None),
        causality: C::Parameter,
        variability: V::Tunable,
        description: "force error gain G of eq 17 (tunable during the run)",
        depends_on: &[],
    },
    gain(
        "controller.L[1,1]",
        vr::CONTROLLER_L_FIRST,
        "Kalman gain (eq 19): delta_dot row, position innovation",
    ),
    gain(
        "controller.L[1,2]",
        vr::CONTROLLER_L_FIRST + 1,
        "Kalman gain (eq 19): delta_dot row, force innovation",
    ),
    gain(
        "controller.L[2,1]",
        vr::CONTROLLER_L_FIRST + 2,
        "Kalman gain (eq 19): delta row, position innovation",
    ),
    gain(
        "controller.L[2,2]",
        vr::CONTROLLER_L_FIRST + 3,
        "Kalman gain (eq 19): delta row, force innovation",
    ),
    gain(
        "controller.L[3,1]",
        vr::CONTROLLER_L_FIRST + 4,
        "Kalman gain (eq 19): F_dist row, position innovation",
    ),
    gain(
        "controller.L[3,2]",
        vr::CONTROLLER_L_FIRST + 5,
        "Kalman gain (eq 19): F_dist row, force innovation",
    ),
    gain(
        "controller.L[4,1]",
        vr::CONTROLLER_L_FIRST + 6,
        "Kalman gain (eq 19): F_int row, position innovation",
    ),
    gain(
        "controller.L[4,2]",
        vr::CONTROLLER_L_FIRST + 7,
        "Kalman gain (eq 19): F_int row, force innovation",
    ),
    // Reference force.
    param(
        "reference.use_input",
        vr::REFERENCE_USE_INPUT,
        Kind::Boolean { start: false },
        "true: the reference is the input F_ref_in; false: the internal triangle",
    ),
    param(
        "reference.amplitude",
        vr::REFERENCE_AMPLITUDE,
        real(1.5, "N", "", None, None),
        "amplitude of the triangle reference (0 at t = 0, -A at P/4, +A at 3P/4)",
    ),
    param(
        "reference.period",
        vr::REFERENCE_PERIOD,
        real(6.0, "s", "", POS, None),
        "period P of the triangle reference",
    ),
    // Inputs.
    input(
        "V1_in",
        vr::V1_IN,
        real(0.0, "V", "kV", None, None),
        "voltage command of film 1's driver (clamped to [0, V_max])",
    ),
    input(
        "V2_in",
        vr::V2_IN,
        real(0.0, "V", "kV", None, None),
        "voltage command of film 2's driver (clamped to [0, V_max])",
    ),
    input(
        "delta_in",
        vr::DELTA_IN,
        real(0.0, "m", "mm", None, None),
        "imposed position (position mode)",
    ),
    input(
        "delta_dot_in",
        vr::DELTA_DOT_IN,
        real(0.0, "m/s", "mm/s", None, None),
        "imposed velocity (position mode)",
    ),
    input(
        "F_ext_in",
        vr::F_EXT_IN,
        real(0.0, "N", "", None, None),
        "force of the environment on the output, along +delta (force mode)",
    ),
    input(
        "F_ref_in",
        vr::F_REF_IN,
        real(0.0, "N", "", None, None),
        "desired interaction force (when reference.use_input)",
    ),
    // Outputs.
    output(
        "delta",
        vr::DELTA,
        "m",
        "mm",
        HELD,
        "output position from the central location x = d",
    ),
    output(
        "delta_dot",
        vr::DELTA_DOT,
        "m/s",
        "mm/s",
        HELD,
        "output velocity",
    ),
    output(
        "delta_ddot",
        vr::DELTA_DDOT,
        "m/s2",
        "",
        HELD,
        "output acceleration",
    ),
    output(
        "F_int",
        vr::F_INT,
        "N",
        "",
        HELD,
        "interaction force F_int = m delta_ddot + F_act, applied by the environment (eq 14)",
    ),
    output("F_act", vr::F_ACT, "N", "", HELD, "actuator force, eq 12"),
    output(
        "F_s",
        vr::F_S,
        "N",
        "",
        HELD,
        "bias spring force F_s(d + delta), eq 11",
    ),
    output(
        "V1",
        vr::V1,
        "V",
        "kV",
        HELD,
        "applied voltage of film 1, after the driver",
    ),
    output(
        "V2",
        vr::V2,
        "V",
        "kV",
        HELD,
        "applied voltage of film 2, after the driver",
    ),
    output(
        "F_em1",
        vr::F_EM1,
        "N",
        "",
        HELD,
        "Maxwell force of film 1, eq 2",
    ),
    output(
        "F_em2",
        vr::F_EM2,
        "N",
        "",
        HELD,
        "Maxwell force of film 2, eq 2",
    ),
    output(
        "F_ve1",
        vr::F_VE1,
        "N",
        "",
        HELD,
        "viscoelastic force of film 1, eq 8",
    ),
    output(
        "F_ve2",
        vr::F_VE2,
        "N",
        "",
        HELD,
        "viscoelastic force of film 2, eq 8",
    ),
    discrete(
        "delta_meas",
        vr::DELTA_MEAS,
        real_out("m", "mm"),
        "sampled, noisy position (held between samples)",
    ),
    discrete(
        "F_int_meas",
        vr::F_INT_MEAS,
        real_out("N", ""),
        "sampled, noisy interaction force (held between samples)",
    ),
    output(
        "F_ref",
        vr::F_REF,
        "N",
        "",
        HELD,
        "desired interaction force",
    ),
    discrete(
        "V1_cmd",
        vr::V1_CMD,
        real_out("V", "kV"),
        "voltage command of film 1 before the driver (eq 18, clamped)",
    ),
    discrete(
        "V2_cmd",
        vr::V2_CMD,
        real_out("V", "kV"),
        "voltage command of film 2 before the driver (eq 18, clamped)",
    ),
    discrete(
        "V1_saturated",
        vr::V1_SATURATED,
        Kind::Boolean { start: false },
        "the V1 command was clamped at V_max",
    ),
    discrete(
        "V2_saturated",
        vr::V2_SATURATED,
        Kind::Boolean { start: false },
        "the V2 command was clamped at V_max",
    ),
    discrete(
        "est.delta",
        vr::EST_DELTA,
        real_out("m", "mm"),
        "observer estimate of delta (eq 16)",
    ),
    discrete(
        "est.delta_dot",
        vr::EST_DELTA_DOT,
        real_out("m/s", "mm/s"),
        "observer estimate of delta_dot (eq 16)",
    ),
    discrete(
        "est.F_dist",
        vr::EST_F_DIST,
        real_out("N", ""),
        "observer estimate of the disturbance force (eq 16)",
    ),
    discrete(
        "est.F_int",
        vr::EST_F_INT,
        real_out("N", ""),
        "observer estimate of the interaction force (eq 16)",
    ),
    output(
        "F_dist",
        vr::F_DIST,
        "N",
        "",
        HELD,
        "true disturbance of the linear model: F_int - m delta_ddot - K_l delta - F_em,l (eq 14)",
    ),
    // Continuous states of Model Exchange and their derivatives.
    state(
        "state.delta",
        vr::STATE_FIRST,
        "m",
        "position: integrated in force mode; held at its initial value in profile and position mode, where the motion is imposed",
    ),
    state(
        "state.delta_dot",
        vr::STATE_FIRST + 1,
        "m/s",
        "velocity: integrated in force mode; held at its initial value in profile and position mode",
    ),
    state(
        "state.h11",
        vr::STATE_FIRST + 2,
        "N",
        "QLV state h_1 of film 1 (eq 8)",
    ),
    state(
        "state.h12",
        vr::STATE_FIRST + 3,
        "N",
        "QLV state h_2 of film 1 (eq 8)",
    ),
    state(
        "state.h21",
        vr::STATE_FIRST + 4,
        "N",
        "QLV state h_1 of film 2 (eq 8)",
    ),
    state(
        "state.h22",
        vr::STATE_FIRST + 5,
        "N",
        "QLV state h_2 of film 2 (eq 8)",
    ),
    state(
        "state.V1",
        vr::STATE_FIRST + 6,
        "V",
        "driver 1 output voltage (12 Hz low-pass); held when driver.enabled = false",
    ),
    state(
        "state.V2",
        vr::STATE_FIRST + 7,
        "V",
        "driver 2 output voltage (12 Hz low-pass); held when driver.enabled = false",
    ),
    state(
        "der(state.delta)",
        vr::DER_FIRST,
        "m/s",
        "time derivative of state.delta",
    ),
    state(
        "der(state.delta_dot)",
        vr::DER_FIRST + 1,
        "m/s2",
        "time derivative of state.delta_dot",
    ),
    state(
        "der(state.h11)",
        vr::DER_FIRST + 2,
        "N/s",
        "time derivative of state.h11",
    ),
    state(
        "der(state.h12)",
        vr::DER_FIRST + 3,
        "N/s",
        "time derivative of state.h12",
    ),
    state(
        "der(state.h21)",
        vr::DER_FIRST + 4,
        "N/s",
        "time derivative of state.h21",
    ),
    state(
        "der(state.h22)",
        vr::DER_FIRST + 5,
        "N/s",
        "time derivative of state.h22",
    ),
    state(
        "der(state.V1)",
        vr::DER_FIRST + 6,
        "V/s",
        "time derivative of state.V1",
    ),
    state(
        "der(state.V2)",
        vr::DER_FIRST + 7,
        "V/s",
        "time derivative of state.V2",
    ),
];

/// One past the largest value reference.
pub const VR_LIMIT: usize = {
    let mut max = 0;
    let mut i = 0;
    while i < VARIABLES.len() {
        if VARIABLES[i].vr as usize > max {
            max = VARIABLES[i].vr as usize;
        }
        i += 1;
    }
    max + 1
};

/// Table index of each value reference (`u16::MAX` where none). Panics at compile time on a
/// duplicate value reference.
const VR_INDEX: [u16; VR_LIMIT] = {
    let mut map = [u16::MAX; VR_LIMIT];
    let mut i = 0;
    while i < VARIABLES.len() {
        let vr = VARIABLES[i].vr as usize;
        assert!(map[vr] == u16::MAX, "duplicate value reference");
        map[vr] = i as u16;
        i += 1;
    }
    map
};

/// Number of variables.
pub const N_VARS: usize = VARIABLES.len();

/// The table index of a value reference, if it names a variable.
#[inline]
pub fn index_of(vr: u32) -> Option<usize> {
    let i = *VR_INDEX.get(vr as usize)?;
    (i != u16::MAX).then_some(i as usize)
}

/// For each value reference: the table index of a Real variable other than the state and
/// derivative locals (which are written on demand), else u16::MAX. The read of an
/// importer's loop ([`crate::engine::model::Model::get_reals_fast`]) needs nothing else.
const PLAIN_REAL: [u16; VR_LIMIT] = {
    let mut map = [u16::MAX; VR_LIMIT];
    let mut i = 0;
    while i < VARIABLES.len() {
        let v = VARIABLES[i].vr;
        // The locals are the continuous states and their derivatives (`state`).
        let local = matches!(VARIABLES[i].causality, Causality::Local);
        if matches!(VARIABLES[i].kind, Kind::Real { .. }) && !local {
            map[v as usize] = i as u16;
        }
        i += 1;
    }
    map
};

/// The table index of `vr` if it names a Real variable that is not a state or derivative
/// local.
#[inline]
pub fn plain_real_index(vr: u32) -> Option<usize> {
    let i = *PLAIN_REAL.get(vr as usize)?;
    (i != u16::MAX).then_some(i as usize)
}

/// The table index of a value reference known at compile time (a build error if none).
pub const fn index_const(vr: u32) -> usize {
    let i = VR_INDEX[vr as usize];
    assert!(i != u16::MAX, "no variable has this value reference");
    i as usize
}

/// The variable of a value reference.
#[inline]
pub fn by_vr(vr: u32) -> Option<&'static Var> {
    index_of(vr).map(|i| &VARIABLES[i])
}

/// The variable of a name.
pub fn by_name(name: &str) -> Option<&'static Var> {
    VARIABLES.iter().find(|v| v.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_dependencies_are_known() {
        for (i, a) in VARIABLES.iter().enumerate() {
            for b in &VARIABLES[i + 1..] {
                assert_ne!(a.name, b.name);
            }
            for dep in a.depends_on {
                let v =
                    by_name(dep).unwrap_or_else(|| panic!("{}: unknown dependency {dep}", a.name));
                assert_eq!(v.causality, Causality::Parameter, "{}: {dep}", a.name);
            }
            assert_eq!(by_vr(a.vr).unwrap().name, a.name);
        }
        assert!(by_vr(0).is_none() && by_vr(u32::MAX).is_none());
    }

    #[test]
    fn units_are_declared() {
        for v in VARIABLES {
            if let Kind::Real {
                unit, display_unit, ..
            } = v.kind
            {
                if !unit.is_empty() {
                    let u = UNITS
                        .iter()
                        .find(|u| u.name == unit)
                        .unwrap_or_else(|| panic!("{unit}"));
                    assert!(
                        display_unit.is_empty() || u.display.iter().any(|d| d.0 == display_unit)
                    );
                }
            }
        }
    }
}
