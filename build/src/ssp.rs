//! Writes DEActuatorBench.ssp (SSP 1.0): the paper's test bench as a system. The plant
//! (DEActuator.fmu, its embedded controller off) and the controller (DEController.fmu) are
//! wired as in the paper's Fig. 9 loop: the plant's sampled measurements go to the controller,
//! the controller's commands to the plant's driver inputs.
//!
//! - `SystemStructure.ssd`: the closed-loop bench, bound to the Fig. 10 parameter set.
//! - `OpenLoop.ssd`: the plant alone, bound to the first of the open-loop sets of Figs. 5/6.
//! - `resources/<set>_<unit>.ssv`: the sets `Fig10` (plant and controller) and the six
//!   open-loop runs of Figs. 5 and 6, `Fig5_1mHz_*` and `Fig6_0.5Hz_*` with `V0`
//!   (V1 = V2 = 0), `V1max`, `V2max` (plant only).
//! - `resources/DEActuator.fmu`, `resources/DEController.fmu`.
//!
//! Each set is bound at its component with the FMU's own variable names: the form that
//! libcosim, OMSimulator and fmpy's SSP reader all take (libcosim does not resolve
//! hierarchical names bound at the system level). The components are `plant` and
//! `force_controller`: no component is named like the first part of a variable name
//! (`controller.Ts`, `controller.enabled`), since OMSimulator strips a leading
//! `<component>.` from a bound name and would look for `Ts` in the controller.
//!
//! Each system carries OMSimulator's tool annotation (`org.openmodelica`, an SSP 1.0
//! `ssc:Annotation`): a weakly coupled system with its fixed-step master `oms-ma` at the
//! 1 ms step, without which OMSimulator cannot tell the system type and aborts. Other tools
//! skip annotations of types they do not know.

use crate::archive::{self, Entry};
use crate::stamp::Stamp;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const NS: &str = "xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
                  xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
                  xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"";

/// The namespace of OMSimulator's annotations (its schema's location, as OMSimulator writes it).
const OMS_NS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";

/// The component name of the controller FMU (see the module's documentation).
pub const CONTROLLER: &str = "force_controller";

/// The communication step of the bench (s): the controller's and the sensor's period.
const STEP: f64 = 1e-3;

/// The bench's file name.
pub const FILE_NAME: &str = "DEActuatorBench.ssp";

/// A parameter value of a set.
#[derive(Clone, Copy)]
pub enum Value {
    Real(f64, &'static str),
    Int(i32),
    Bool(bool),
}

/// A connector: name, kind, type element.
type Connector = (&'static str, &'static str, &'static str);

const PLANT_CONNECTORS: &[Connector] = &[
    ("V1_in", "input", "<ssc:Real unit=\"V\"/>"),
    ("V2_in", "input", "<ssc:Real unit=\"V\"/>"),
    ("delta_meas", "output", "<ssc:Real unit=\"m\"/>"),
    ("F_int_meas", "output", "<ssc:Real unit=\"N\"/>"),
    ("delta", "output", "<ssc:Real unit=\"m\"/>"),
    ("F_int", "output", "<ssc:Real unit=\"N\"/>"),
    ("V1", "output", "<ssc:Real unit=\"V\"/>"),
    ("V2", "output", "<ssc:Real unit=\"V\"/>"),
];

const CONTROLLER_CONNECTORS: &[Connector] = &[
    ("delta_meas", "input", "<ssc:Real unit=\"m\"/>"),
    ("F_int_meas", "input", "<ssc:Real unit=\"N\"/>"),
    ("V1_cmd", "output", "<ssc:Real unit=\"V\"/>"),
    ("V2_cmd", "output", "<ssc:Real unit=\"V\"/>"),
    ("F_ref", "output", "<ssc:Real unit=\"N\"/>"),
    ("V1_saturated", "output", "<ssc:Boolean/>"),
    ("V2_saturated", "output", "<ssc:Boolean/>"),
    ("est.F_int", "output", "<ssc:Real unit=\"N\"/>"),
];

/// (start element, start connector, end element, end connector).
const CONNECTIONS: &[(&str, &str, &str, &str)] = &[
    ("plant", "delta_meas", CONTROLLER, "delta_meas"),
    ("plant", "F_int_meas", CONTROLLER, "F_int_meas"),
    (CONTROLLER, "V1_cmd", "plant", "V1_in"),
    (CONTROLLER, "V2_cmd", "plant", "V2_in"),
];

fn component(w: &mut String, name: &str, source: &str, connectors: &[Connector], binding: &str) {
    let _ = writeln!(
        w,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"{source}\" implementation=\"CoSimulation\">"
    );
    let _ = writeln!(w, "        <ssd:Connectors>");
    for (c, kind, ty) in connectors {
        let _ = writeln!(
            w,
            "          <ssd:Connector name=\"{c}\" kind=\"{kind}\">{ty}</ssd:Connector>"
        );
    }
    let _ = writeln!(w, "        </ssd:Connectors>");
    let _ = writeln!(w, "        <ssd:ParameterBindings>");
    let _ = writeln!(
        w,
        "          <ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" source=\"{binding}\"/>"
    );
    let _ = writeln!(w, "        </ssd:ParameterBindings>");
    let _ = writeln!(w, "      </ssd:Component>");
}

/// An SSD: the plant alone (`set` bound to it) or the bench (`set` bound to both units, each
/// from its own file `resources/<set>_<unit>.ssv`).
fn ssd(name: &str, bench: bool, set: &str, stop_time: f64) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        w,
        "<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"{name}\">"
    );
    let _ = writeln!(w, "  <ssd:System name=\"{name}\">");
    let _ = writeln!(w, "    <ssd:Elements>");
    component(
        &mut w,
        "plant",
        "resources/DEActuator.fmu",
        PLANT_CONNECTORS,
        &format!("resources/{set}_plant.ssv"),
    );
    if bench {
        component(
            &mut w,
            CONTROLLER,
            "resources/DEController.fmu",
            CONTROLLER_CONNECTORS,
            &format!("resources/{set}_controller.ssv"),
        );
    }
    let _ = writeln!(w, "    </ssd:Elements>");
    if bench {
        let _ = writeln!(w, "    <ssd:Connections>");
        for (a, ac, b, bc) in CONNECTIONS {
            let _ = writeln!(
                w,
                "      <ssd:Connection startElement=\"{a}\" startConnector=\"{ac}\" endElement=\"{b}\" endConnector=\"{bc}\"/>"
            );
        }
        let _ = writeln!(w, "    </ssd:Connections>");
    }
    // OMSimulator's system type: weakly coupled, its fixed-step master (module documentation).
    let _ = writeln!(w, "    <ssd:Annotations>");
    let _ = writeln!(w, "      <ssc:Annotation type=\"org.openmodelica\">");
    let _ = writeln!(w, "        <oms:Annotations xmlns:oms=\"{OMS_NS}\">");
    let _ = writeln!(w, "          <oms:SimulationInformation>");
    let _ = writeln!(
        w,
        "            <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{STEP:?}\" absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>"
    );
    let _ = writeln!(w, "          </oms:SimulationInformation>");
    let _ = writeln!(w, "        </oms:Annotations>");
    let _ = writeln!(w, "      </ssc:Annotation>");
    let _ = writeln!(w, "    </ssd:Annotations>");
    let _ = writeln!(w, "  </ssd:System>");
    let _ = writeln!(
        w,
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop_time:?}\"/>"
    );
    let _ = writeln!(w, "</ssd:SystemStructureDescription>");
    w
}

fn ssv(name: &str, params: &[(&str, Value)]) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(w, "<ssv:ParameterSet {NS} version=\"1.0\" name=\"{name}\">");
    let _ = writeln!(w, "  <ssv:Parameters>");
    for (p, v) in params {
        let ty = match v {
            Value::Real(x, "") => format!("<ssv:Real value=\"{x:?}\"/>"),
            Value::Real(x, unit) => format!("<ssv:Real value=\"{x:?}\" unit=\"{unit}\"/>"),
            Value::Int(n) => format!("<ssv:Integer value=\"{n}\"/>"),
            Value::Bool(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
        };
        let _ = writeln!(w, "    <ssv:Parameter name=\"{p}\">{ty}</ssv:Parameter>");
    }
    let _ = writeln!(w, "  </ssv:Parameters>");
    let _ = writeln!(w, "</ssv:ParameterSet>");
    w
}

/// The maximum voltage of the plant's and controller's defaults (V).
const V_MAX: f64 = 6700.0;

/// The Fig. 10 set, per unit: the defaults of both FMUs, written out, with the plant's
/// embedded controller off (the controller FMU commands the drivers).
fn fig10() -> [(String, String); 2] {
    use Value::*;
    [
        (
            "Fig10_plant".into(),
            ssv(
                "Fig10_plant",
                &[
                    ("controller.enabled", Bool(false)),
                    ("motion.amplitude", Real(0.01, "m")),
                    ("motion.frequency", Real(0.5, "Hz")),
                    ("sensor.Ts", Real(STEP, "s")),
                    ("sensor.seed", Int(1)),
                ],
            ),
        ),
        (
            "Fig10_controller".into(),
            ssv(
                "Fig10_controller",
                &[
                    ("controller.Ts", Real(STEP, "s")),
                    ("controller.G", Real(3.0, "")),
                    ("reference.amplitude", Real(1.5, "N")),
                    ("reference.period", Real(6.0, "s")),
                ],
            ),
        ),
    ]
}

/// The open-loop sets of Figs. 5 (1 mHz, quasi-static) and 6 (0.5 Hz), for the plant:
/// (set name, file stem, text).
fn open_loop() -> Vec<(String, String, String)> {
    use Value::*;
    let mut out = vec![];
    for (fig, tag, f) in [("Fig5", "1mHz", 1e-3), ("Fig6", "0.5Hz", 0.5)] {
        for (vtag, v1, v2) in [
            ("V0", 0.0, 0.0),
            ("V1max", V_MAX, 0.0),
            ("V2max", 0.0, V_MAX),
        ] {
            let set = format!("{fig}_{tag}_{vtag}");
            let stem = format!("{set}_plant");
            let text = ssv(
                &stem,
                &[
                    ("controller.enabled", Bool(false)),
                    ("motion.amplitude", Real(0.01, "m")),
                    ("motion.frequency", Real(f, "Hz")),
                    ("V1_in", Real(v1, "V")),
                    ("V2_in", Real(v2, "V")),
                ],
            );
            out.push((set, stem, text));
        }
    }
    out
}

/// Writes `dir/DEActuatorBench.ssp` around the two FMUs; returns its path. Its entries carry
/// the date of the build's stamp, as the FMUs' do.
pub fn write(
    plant_fmu: &Path,
    controller_fmu: &Path,
    dir: &Path,
    stamp: &Stamp,
) -> Result<PathBuf, String> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    let plant = read(plant_fmu)?;
    let controller = read(controller_fmu)?;
    let open = open_loop();
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "SystemStructure.ssd".into(),
            ssd("DEActuatorBench", true, "Fig10", 12.0).into_bytes(),
        ),
        (
            "OpenLoop.ssd".into(),
            ssd("DEActuatorOpenLoop", false, &open[0].0, 1000.0).into_bytes(),
        ),
        ("resources/DEActuator.fmu".into(), plant),
        ("resources/DEController.fmu".into(), controller),
    ];
    for (stem, text) in fig10() {
        entries.push((format!("resources/{stem}.ssv"), text.into_bytes()));
    }
    for (_, stem, text) in open {
        entries.push((format!("resources/{stem}.ssv"), text.into_bytes()));
    }
    let out = dir.join(FILE_NAME);
    let time = stamp.zip_time()?;
    let entries: Vec<Entry> = entries
        .into_iter()
        .map(|(name, data)| Entry { name, data, time })
        .collect();
    archive::write(&out, &entries)?;
    Ok(out)
}
