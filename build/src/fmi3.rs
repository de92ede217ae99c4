//! The FMI 3.0 FMU, `DEActuator-fmi3.fmu`, beside the FMI 2.0 one: the same binary (it
//! exports both the fmi2* and the fmi3* functions) under `binaries/x86_64-linux/`, the FMI 3.0
//! modelDescription.xml generated from the same variable table, the documentation, the icon
//! (`terminalsAndIcons/icon.png`, and `model.png`, which the documentation page shows) and the
//! reference result of the default experiment.

use crate::archive::{self, Entry};
use crate::reference::Reference;
use crate::sbom;
use crate::stamp::Stamp;
use de_actuator::fmi3::model_description as md3;
use de_actuator::model_description::MODEL_IDENTIFIER;

use std::path::{Path, PathBuf};

/// Checks, through the driver, that the library exports every fmi3 function
/// ([`de_actuator_driver::fmi3::FUNCTIONS`]) and that fmi3GetVersion says "3.0".
fn check_exports(lib: &Path) -> Result<(), String> {
    de_actuator_driver::fmi3::Api::load(lib).map(drop)
}

/// The libraries of the FMI 3.0 FMU: the Linux one, and those of the other routes when they ran.
pub struct Binaries<'a> {
    pub linux: &'a [u8],
    pub win64: Option<&'a [u8]>,
    /// The thin macOS libraries by FMI 3.0 folder (`aarch64-darwin`, `x86_64-darwin`).
    pub darwin: &'a [(String, Vec<u8>)],
}

/// What the FMI 3.0 archive shares with the FMI 2.0 one: the documentation, the icon, the
/// reference result, the build's stamp (`generationTool` with the commit,
/// `generationDateAndTime`, the zip entries' dates) and the bill of materials of the library.
pub struct Shared<'a> {
    pub docs: &'a [(String, Vec<u8>)],
    pub icon: &'a [u8],
    pub reference: &'a Reference,
    pub stamp: &'a Stamp,
    pub sbom: &'a sbom::Sources,
}

/// Writes `DEActuator-fmi3.fmu` into `dir` and returns its path.
pub fn package(
    lib: &Path,
    dir: &Path,
    binaries: &Binaries,
    shared: &Shared,
) -> Result<PathBuf, String> {
    check_exports(lib)?;
    let out = dir.join(format!("{MODEL_IDENTIFIER}-fmi3.fmu"));
    let time = shared.stamp.zip_time()?;
    let entry = |name: String, data: &[u8]| Entry {
        name,
        data: data.to_vec(),
        time,
    };
    let so = format!("binaries/x86_64-linux/{MODEL_IDENTIFIER}.so");
    let mut entries = vec![
        entry(
            "modelDescription.xml".into(),
            shared.stamp.apply(&md3::xml())?.as_bytes(),
        ),
        entry(so.clone(), binaries.linux),
        entry(
            "documentation/sbom.cdx.json".into(),
            shared.sbom.cyclonedx(&so)?.as_bytes(),
        ),
    ];
    if let Some(dll) = binaries.win64 {
        entries.push(entry(
            format!("binaries/x86_64-windows/{MODEL_IDENTIFIER}.dll"),
            dll,
        ));
    }
    // The thin macOS libraries (`aarch64-darwin`, `x86_64-darwin`), when they were built.
    for (folder, dylib) in binaries.darwin {
        entries.push(entry(
            format!("binaries/{folder}/{MODEL_IDENTIFIER}.dylib"),
            dylib,
        ));
    }
    entries.extend([
        entry("terminalsAndIcons/icon.png".into(), shared.icon),
        // The documentation page shows it from the root, as in the FMI 2.0 archive.
        entry("model.png".into(), shared.icon),
    ]);
    entries.extend(shared.docs.iter().map(|(n, d)| entry(n.clone(), d)));
    entries.extend(
        shared
            .reference
            .ls_ref_files()
            .iter()
            .map(|(n, d)| entry(n.clone(), d)),
    );
    archive::write(&out, &entries)?;
    Ok(out)
}

/// Writes the FMI Cross-Check package of the FMI 3.0 FMU for the interface `kind` ("cs" or
/// "me") below `root`: `fmus/3.0/<kind>/x86_64-linux/<tool>/<version>/DEActuator/` with the FMU
/// (named `DEActuator.fmu`, as the layout asks), the reference result and its options, and a
/// README. Returns the directory.
pub fn write_cross_check(
    reference: &Reference,
    root: &Path,
    fmu: &Path,
    kind: &str,
) -> Result<PathBuf, String> {
    use crate::reference::TOOL;
    use de_actuator::model_description::VERSION;
    let dir = root
        .join(format!("fmus/3.0/{kind}/x86_64-linux"))
        .join(TOOL)
        .join(VERSION)
        .join(MODEL_IDENTIFIER);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let write = |name: String, data: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, data).map_err(|e| format!("{}: {e}", p.display()))
    };
    let bytes = std::fs::read(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    write(format!("{MODEL_IDENTIFIER}.fmu"), &bytes)?;
    write(
        format!("{MODEL_IDENTIFIER}_ref.csv"),
        reference.csv().as_bytes(),
    )?;
    write(
        format!("{MODEL_IDENTIFIER}_ref.opt"),
        reference.opt().as_bytes(),
    )?;
    let interface = if kind == "me" {
        "Model Exchange"
    } else {
        "Co-Simulation"
    };
    let readme = format!(
        "{MODEL_IDENTIFIER} {VERSION}, exported by {TOOL} {VERSION} (FMI 3.0 {interface}, x86_64-linux)

The FMI 3.0 archive of the same binary as the FMI 2.0 package of this FMU. Experiment and
reference as there: the default experiment (the paper's Fig. 10 closed-loop force-control run,
{start} s to {stop} s, communication step {step} s), inputs at their start values, so there is
no {MODEL_IDENTIFIER}_in.csv. The reference was computed by the packaging step through the
FMI 2.0 Co-Simulation face of the binary; the FMI 3.0 Co-Simulation face reproduces it
bit for bit, and FMI 3.0 Model Exchange with CVode at relative tolerance 1e-10 to 2.2e-7 N in
F_int.
",
        start = reference.experiment.start,
        stop = reference.experiment.stop,
        step = reference.experiment.step,
    );
    write("README.txt".into(), readme.as_bytes())?;
    Ok(dir)
}
