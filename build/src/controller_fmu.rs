//! Writes DEController.fmu: the controller's modelDescription.xml, the FMU library (the same
//! shared library as DEActuator.fmu, named after DEController's model identifier: the GUID
//! given to fmi2Instantiate selects the controller), and its documentation page.

use crate::archive::{self, Entry};
use crate::sbom;
use crate::stamp::Stamp;
use de_actuator::controller_fmu::{variables::VARIABLES, MODEL_IDENTIFIER};
use de_actuator::model_description::controller as description;
use de_actuator::model_description::xml_escape;
use de_actuator::variables::{Causality, Kind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const INTRO: &str = r#"
<p><b>DEController</b> is the force controller of the dielectric-elastomer actuator of
R. Vertechy et al., <i>Compliant actuation based on dielectric elastomers for a force-feedback
device</i>, as an FMI 2.0 Co-Simulation FMU of its own: the steady-state Kalman observer
designed at initialization (eq 19), discretized exactly for a zero-order hold (eq 16), the state
feedback of eq 17 with gain <code>controller.G</code>, and the reciprocal activation of eq 18
with the commands clamped at <code>V_max</code> and reported by <code>V1_saturated</code>,
<code>V2_saturated</code>. The reference is the triangle (<code>reference.amplitude</code>,
<code>reference.period</code>) or the input <code>F_ref_in</code>
(<code>reference.use_input</code>). It is the controller that DEActuator.fmu embeds, the same
code and the same parameters: its <code>controller.L[i,j]</code> equal the plant's.</p>
<h2>Coupling</h2>
<p>Connect the plant's <code>delta_meas</code> and <code>F_int_meas</code> to the inputs of the
same names, and <code>V1_cmd</code>, <code>V2_cmd</code> to the plant's <code>V1_in</code>,
<code>V2_in</code> (with the plant's <code>controller.enabled = false</code>). The controller
ticks every <code>controller.Ts</code> from the start time; use that as the communication step.
The tick at a communication point t_k is evaluated from the inputs as they are at t_k, so the
commands declare direct feedthrough from the measurements: set them before you read the
commands (Gauss-Seidel order: plant step, measurements to the controller, commands to the
plant) and the loop equals the embedded one exactly. The observer reaches tick k with the
measurement held since t_(k-1), so only the first tick (the estimate starts from y_0) reads
the measurement of its own time: a Jacobi master differs from the embedded loop by that first
tick only.</p>
<p>FMU states can be saved and restored in memory (<code>canGetAndSetFMUstate</code>) and
serialized (<code>canSerializeFMUstate</code>): a serialized state deserialized into another
DEController instance continues bit for bit. Deserialization checks the bytes (checksum,
format version, GUID) and the content (every value in its variable's domain, the controller's
clock on its sample grid, the estimate finite, the commands within [0, V_max] and consistent
with their saturation flags) before anything is written; a state of DEActuator.fmu is refused
by name. A state handle belongs to the instance that created it: only that instance may
overwrite or free it.</p>
"#;

fn page() -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{MODEL_IDENTIFIER}</title></head><body>\n<h1>{MODEL_IDENTIFIER}</h1>\n{INTRO}\n<h2>Variables</h2>\n<table border=\"1\" cellpadding=\"3\">\n<tr><th>name</th><th>vr</th><th>causality</th><th>start</th><th>unit</th><th>description</th></tr>\n"
    );
    for v in VARIABLES {
        let (start, unit) = match v.kind {
            Kind::Real { start, unit, .. } => (start.map(|x| format!("{x}")), unit.to_string()),
            Kind::Boolean { start } if v.causality != Causality::Output => {
                (Some(start.to_string()), String::new())
            }
            Kind::String { start } => (Some(format!("\"{start}\"")), String::new()),
            _ => (None, String::new()),
        };
        let _ = writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            xml_escape(v.name),
            v.vr,
            v.causality,
            start.unwrap_or_default(),
            xml_escape(&unit),
            xml_escape(v.description)
        );
    }
    s.push_str("</table>\n</body></html>\n");
    s
}

/// Writes `dir/DEController.fmu` around the FMU library `binary` (and the Windows DLL
/// `win64` and the universal macOS library `darwin64`, when they were built); returns its path.
/// Like DEActuator.fmu, it carries the build's stamp (`generationTool` with the commit,
/// `generationDateAndTime`, the zip entries' dates) and the bill of materials of its library.
pub fn write(
    binary: &[u8],
    win64: Option<&[u8]>,
    darwin64: Option<&[u8]>,
    dir: &Path,
    stamp: &Stamp,
    sbom: &sbom::Sources,
) -> Result<PathBuf, String> {
    let out = dir.join(format!("{MODEL_IDENTIFIER}.fmu"));
    let time = stamp.zip_time()?;
    let so = format!("binaries/linux64/{MODEL_IDENTIFIER}.so");
    let entry = |name: String, data: Vec<u8>| Entry { name, data, time };
    let mut entries = vec![
        entry(
            "modelDescription.xml".into(),
            stamp.apply(&description::xml())?.into_bytes(),
        ),
        entry(so.clone(), binary.to_vec()),
        entry("documentation/index.html".into(), page().into_bytes()),
        entry(
            "documentation/sbom.cdx.json".into(),
            sbom.cyclonedx(&so)?.into_bytes(),
        ),
    ];
    if let Some(dll) = win64 {
        entries.push(entry(
            format!("binaries/win64/{MODEL_IDENTIFIER}.dll"),
            dll.to_vec(),
        ));
    }
    if let Some(dylib) = darwin64 {
        entries.push(entry(
            format!("binaries/darwin64/{MODEL_IDENTIFIER}.dylib"),
            dylib.to_vec(),
        ));
    }
    archive::write(&out, &entries)?;
    Ok(out)
}
