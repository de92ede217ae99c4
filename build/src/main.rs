//! The packager behind `cargo fmu` (run by the launcher in `build/launcher`, which builds the
//! library first and passes its path): checks that the library exports every FMI function,
//! and writes `target/fmu/DEActuator.fmu`; or, with `--merge`, combines FMUs. Options: see
//! `cargo fmu --help` (module `cli`) and docs/platforms.md.
//!
//! Besides modelDescription.xml (stamped with the commit, `stamp`), the binary and
//! documentation/ (index.html, a Fig. 10 thumbnail, the licence, the binary's bill of materials `sbom.cdx.json` from `sbom`), the FMU carries `model.png` (its icon) and the reference result
//! of its default experiment in `extra/org.fmi-standard.fmi-ls-ref/`, computed by loading the
//! built binary and running it. The archive is reproducible (`archive`). Beside it,
//! `DEActuator-fmi3.fmu`: the same binary as an FMI 3.0 FMU (`fmi3`).

mod archive;
mod cli;
mod controller_fmu;
mod exports;
mod fmi3;
mod icon;
mod macho;
mod master;
mod merge;
mod pe;
mod reference;
mod sbom;
mod ssp;
mod stamp;

use de_actuator::{documentation, model_description};
use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("DEACTUATOR_FMU_TARGET_DIR")
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR"))
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

/// Loads the library and checks its exports; returns the names that are missing.
fn missing_symbols(lib: &Path) -> Result<Vec<&'static str>, String> {
    let l = de_actuator_driver::Library::open(lib)?;
    let missing: Vec<_> = exports::required()
        .filter(|n| l.symbol(n).is_none())
        .collect();
    if missing.is_empty() {
        let p = l
            .symbol("fmi2GetVersion")
            .ok_or("the library does not export fmi2GetVersion")?;
        // SAFETY: fmi2GetVersion has this signature (fmi2Functions.h) and returns a static
        // NUL-terminated string.
        let v = unsafe {
            let get_version: extern "C" fn() -> *const std::ffi::c_char = std::mem::transmute(p);
            CStr::from_ptr(get_version()).to_string_lossy().into_owned()
        };
        if v != "2.0" {
            return Err(format!("fmi2GetVersion returned \"{v}\", not \"2.0\""));
        }
    }
    Ok(missing)
}

fn run() -> Result<Option<PathBuf>, String> {
    let opts = cli::parse(std::env::args().skip(1))?;
    if opts.help {
        print!("{}", cli::usage());
        return Ok(None);
    }
    let root = std::env::var_os("DEACTUATOR_FMU_ROOT").map_or_else(workspace_root, PathBuf::from);
    let target = target_dir(&root);
    let default_out = |dir: &str| {
        target
            .join(dir)
            .join(format!("{}.fmu", model_description::MODEL_IDENTIFIER))
    };
    if !opts.merge.is_empty() {
        let out = opts.out.clone().unwrap_or_else(|| default_out("fmu"));
        let summary = merge::merge(&opts.merge, &out)?;
        eprintln!("merged {summary}");
        return Ok(Some(out));
    }
    let xml = model_description::xml();
    if opts.print_variable_table {
        print!("{}", documentation::markdown_table());
        return Ok(None);
    }
    // The checked-in descriptions: the plant's FMI 2.0 one (packaged below), its FMI 3.0 one
    // and DEController's.
    for (rel, text) in model_description::checked_in() {
        let md_path = root.join(rel);
        if opts.write_model_description {
            if let Some(dir) = md_path.parent() {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            std::fs::write(&md_path, &text).map_err(|e| format!("{}: {e}", md_path.display()))?;
            eprintln!("wrote {}", md_path.display());
        }
        let on_disk = std::fs::read_to_string(&md_path).unwrap_or_default();
        if on_disk != text {
            return Err(format!(
                "{} differs from the variable table: run `cargo fmu --write-model-description` and commit it",
                md_path.display()
            ));
        }
    }

    // The launcher built the library (build/launcher/src/route.rs) and says where it is.
    let env = |k: &str| {
        std::env::var(k).map_err(|_| {
            format!("{k} is not set: the packager is run by `cargo fmu`, which builds the library first")
        })
    };
    let lib = PathBuf::from(env("DEACTUATOR_FMU_LIB")?);
    let platform = env("DEACTUATOR_FMU_PLATFORM")?;
    let ext = env("DEACTUATOR_FMU_LIB_EXT")?;
    let missing = missing_symbols(&lib)?;
    if !missing.is_empty() {
        return Err(format!(
            "{} does not export: {}",
            lib.display(),
            missing.join(", ")
        ));
    }

    let out = opts.out.clone().unwrap_or_else(|| {
        default_out(if opts.profiling {
            "fmu-profiling"
        } else {
            "fmu"
        })
    });
    let stamp = stamp::Stamp::of(&root)?;
    let time = stamp.zip_time()?;
    let packaged_xml = stamp.apply(&xml)?;
    let binary = std::fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
    let binary_copy = binary.clone();
    let reference = reference::compute(&lib, &xml)?;
    // The Windows DLL of the win64 route (build/launcher/src/windows.rs), when it was built:
    // checked from its PE headers (it cannot be loaded here; tests/windows/run.sh runs it
    // under wine and compares every output with this library's, bit for bit).
    let win64 = match std::env::var_os("DEACTUATOR_FMU_WIN64_LIB") {
        None => None,
        Some(p) => {
            let p = PathBuf::from(p);
            let dll = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            let names = exports::all();
            let s = pe::check_dll(&dll, &names).map_err(|e| format!("{}: {e}", p.display()))?;
            eprintln!(
                "cargo fmu: win64 DLL: {} bytes, exports the {} FMI functions, imports {}",
                dll.len(),
                s.exports,
                s.imports.join(", ")
            );
            Some(dll)
        }
    };
    let darwin = darwin64()?;
    let entry = |name: String, data: Vec<u8>| archive::Entry { name, data, time };
    let mut entries = vec![
        entry("modelDescription.xml".into(), packaged_xml.into_bytes()),
        entry(
            format!(
                "binaries/{platform}/{}.{ext}",
                model_description::MODEL_IDENTIFIER
            ),
            binary,
        ),
        entry("model.png".into(), icon::png()),
    ];
    if let Some(dll) = &win64 {
        entries.push(entry(
            format!("binaries/win64/{}.dll", model_description::MODEL_IDENTIFIER),
            dll.clone(),
        ));
    }
    if let Some(d) = &darwin {
        entries.push(entry(
            format!(
                "binaries/darwin64/{}.dylib",
                model_description::MODEL_IDENTIFIER
            ),
            d.plant.clone(),
        ));
    }
    entries.extend(documentation::files().into_iter().map(|(n, d)| entry(n, d)));
    entries.extend(
        reference
            .ls_ref_files()
            .into_iter()
            .map(|(n, d)| entry(n, d)),
    );
    let so = format!(
        "binaries/{platform}/{}.{ext}",
        model_description::MODEL_IDENTIFIER
    );
    let sbom = sbom::Sources::of(&root)?;
    entries.push(entry(
        "documentation/sbom.cdx.json".into(),
        sbom.cyclonedx(&so)?.into_bytes(),
    ));
    archive::write(&out, &entries)?;
    // The controller FMU (the same library) and the SSP bench, beside the plant.
    let dir = out.parent().unwrap_or(Path::new("."));
    let controller = controller_fmu::write(
        &binary_copy,
        win64.as_deref(),
        darwin.as_ref().map(|d| d.controller.as_slice()),
        dir,
        &stamp,
        &sbom,
    )?;
    let bench = ssp::write(&out, &controller, dir, &stamp)?;
    eprintln!("wrote {} and {}", controller.display(), bench.display());
    // The FMI 3.0 FMU beside it, from the same binary and reference run.
    let fmi3_fmu = fmi3::package(
        &lib,
        out.parent().unwrap_or(Path::new(".")),
        &fmi3::Binaries {
            linux: &binary_copy,
            win64: win64.as_deref(),
            darwin: darwin.as_ref().map_or(&[][..], |d| d.thin.as_slice()),
        },
        &fmi3::Shared {
            docs: &documentation::files(),
            icon: &icon::png(),
            reference: &reference,
            stamp: &stamp,
            sbom: &sbom,
        },
    )?;
    eprintln!("wrote {}", fmi3_fmu.display());
    if opts.cross_check {
        for kind in ["cs", "me"] {
            let dir =
                reference.write_cross_check(&target.join("cross-check"), &out, kind, &platform)?;
            eprintln!("wrote {}", dir.display());
            let dir =
                fmi3::write_cross_check(&reference, &target.join("cross-check"), &fmi3_fmu, kind)?;
            eprintln!("wrote {}", dir.display());
        }
    }
    Ok(Some(out))
}

/// The macOS libraries of the darwin64 route (build/launcher/src/macos.rs), when it ran.
struct Darwin {
    /// The universal plant library of FMI 2.0's `binaries/darwin64/`.
    plant: Vec<u8>,
    /// The universal controller library (install name `@rpath/DEController.dylib`).
    controller: Vec<u8>,
    /// The thin plant libraries by FMI 3.0 folder (`x86_64-darwin`, `aarch64-darwin`).
    thin: Vec<(String, Vec<u8>)>,
}

/// The slices of the universal files, in their order, and the variables that name them.
const DARWIN_SLICES: [(&str, &str, &str); 2] = [
    ("x86_64-darwin", "X86_64", "x86_64"),
    ("aarch64-darwin", "AARCH64", "arm64"),
];

/// Reads the thin macOS libraries the launcher built, checks each from its Mach-O headers
/// (it cannot be loaded here: `macho`), and makes and checks the universal files.
fn darwin64() -> Result<Option<Darwin>, String> {
    let var = |arch: &str, role: &str| format!("DEACTUATOR_FMU_DARWIN64_{arch}_{role}");
    let given = DARWIN_SLICES
        .iter()
        .flat_map(|(_, a, _)| [var(a, "LIB"), var(a, "CONTROLLER")])
        .filter(|v| std::env::var_os(v).is_some())
        .count();
    if given == 0 {
        return Ok(None);
    }
    if given != 2 * DARWIN_SLICES.len() {
        return Err("the darwin64 route passed only some of its libraries".into());
    }
    let names = exports::all();
    let mut thin = vec![];
    let mut controllers = vec![];
    for (folder, arch, cpu) in DARWIN_SLICES {
        for (role, model) in [
            ("LIB", model_description::MODEL_IDENTIFIER),
            ("CONTROLLER", de_actuator::controller_fmu::MODEL_IDENTIFIER),
        ] {
            let p = PathBuf::from(std::env::var_os(var(arch, role)).unwrap_or_default());
            let data = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            let s = macho::check_dylib(
                &data,
                &names,
                macho::ALWAYS_EXPORTED,
                &format!("@rpath/{model}.dylib"),
            )
            .map_err(|e| format!("{}: {e}", p.display()))?;
            if s.arch != cpu {
                return Err(format!(
                    "{}: an {} library, given for {folder}",
                    p.display(),
                    s.arch
                ));
            }
            let signed = match &s.signature {
                Some((pages, id)) => format!("ad-hoc signature of {pages} pages valid ({id})"),
                None => "unsigned".into(),
            };
            eprintln!(
                "cargo fmu: darwin64 {model} {}: {} bytes, exports the {} FMI functions (and {}), links only {}, macOS 11.0, {signed}",
                s.arch,
                data.len(),
                s.exports - macho::ALWAYS_EXPORTED.len(),
                macho::ALWAYS_EXPORTED.join(", "),
                macho::LIBSYSTEM
            );
            if role == "LIB" {
                thin.push((folder.to_string(), data));
            } else {
                controllers.push(data);
            }
        }
    }
    let universal = |slices: &[&[u8]]| -> Result<Vec<u8>, String> {
        let fat = macho::universal(slices)?;
        macho::check_universal(&fat, slices)?;
        Ok(fat)
    };
    let plant = universal(&thin.iter().map(|(_, d)| d.as_slice()).collect::<Vec<_>>())?;
    let controller = universal(&controllers.iter().map(Vec::as_slice).collect::<Vec<_>>())?;
    eprintln!(
        "cargo fmu: darwin64 universal libraries (x86_64, arm64): {} and {} bytes",
        plant.len(),
        controller.len()
    );
    Ok(Some(Darwin {
        plant,
        controller,
        thin,
    }))
}

fn main() -> ExitCode {
    match run() {
        Ok(out) => {
            if let Some(out) = out {
                println!("{}", out.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("cargo fmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}
