//! `cargo fmu`: builds the FMU library and the packager, then runs the packager, which checks
//! the library and writes `target/fmu/DEActuator.fmu` (see `cargo fmu --help` and
//! docs/platforms.md).
//!
//! This launcher has no dependencies. It picks the build route (`route`), runs ONE cargo
//! build of the library (`de-actuator`, cdylib) and of the packager (`de-actuator-build`,
//! which links the same crate as an rlib for the modelDescription and documentation) in
//! `target/fmu-build/`, so the FMU crate and its dependencies compile once, with the flags
//! of the shipped library. Then it runs that packager with the library's path.

#[path = "../../src/cli.rs"]
#[allow(dead_code)] // the packager reads the options this launcher only forwards
mod cli;
mod debian;
mod macos;
mod route;
mod windows;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn run() -> Result<ExitCode, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opts = cli::parse(args.clone())?;
    if opts.help {
        print!("{}", cli::usage());
        return Ok(ExitCode::SUCCESS);
    }
    let root = workspace_root();
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let fmu_target = target_dir.join("fmu-build");
    // The pinned tools of the build route (CARGO_FMU_TOOLS_DIR lets several checkouts share them).
    let tools_dir = std::env::var_os("CARGO_FMU_TOOLS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir.join("tools"));
    let route = route::Route::choose(opts.host_build, opts.profiling)?;
    let host = route.platform.folder;
    // The platforms to build: the host's (its library gives the reference run) and, from
    // x86-64 Linux, win64 and darwin64 unless `--platform` says otherwise (or for profiling).
    let platforms: Vec<String> = if !opts.platforms.is_empty() {
        opts.platforms.clone()
    } else if host == "linux64" && !opts.profiling {
        vec!["linux64".into(), "win64".into(), "darwin64".into()]
    } else {
        vec![host.into()]
    };
    let packaging = opts.merge.is_empty() && !opts.print_variable_table;
    if packaging {
        check_platforms(host, &platforms, opts.profiling)?;
        eprintln!("cargo fmu: building {}", route.describe());
    }
    let status = route
        .command(&root, &tools_dir, &fmu_target)?
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("the build of the FMU library and the packager failed".into());
    }
    let dir = route.out_dir(&fmu_target);
    let exe = dir.join(format!("package-fmu{}", std::env::consts::EXE_SUFFIX));
    let mut packager = std::process::Command::new(&exe);
    // Only the DLL built here is packaged, never one the caller's environment names.
    packager.env_remove("DEACTUATOR_FMU_WIN64_LIB");
    for (_, folder) in macos::TARGETS {
        for role in ["LIB", "CONTROLLER"] {
            packager.env_remove(darwin_env(folder, role));
        }
    }
    // The win64 and darwin64 routes build side by side: each ends with the serial compile of
    // the FMU crate (one codegen unit), which the other's work fills in.
    let win64 = packaging && host != "win64" && platforms.iter().any(|p| p == "win64");
    let darwin64 = packaging && host != "darwin64" && platforms.iter().any(|p| p == "darwin64");
    let (dll, thin) = std::thread::scope(|s| {
        let darwin = darwin64.then(|| {
            s.spawn(|| {
                macos::build(
                    &root,
                    &target_dir.join("fmu-build-darwin64"),
                    &tools_dir,
                    route.profile,
                )
            })
        });
        let dll = win64.then(|| {
            windows::build(
                &root,
                &target_dir.join("fmu-build-win64"),
                &tools_dir,
                route.profile,
            )
        });
        let thin = darwin.map(|h| {
            h.join()
                .unwrap_or_else(|_| Err("the darwin64 build stopped".into()))
        });
        (dll, thin)
    });
    let (dll, thin) = both(dll.transpose(), thin.transpose())?;
    if let Some(dll) = dll {
        packager.env("DEACTUATOR_FMU_WIN64_LIB", dll);
    }
    if let Some(thin) = thin {
        for t in thin {
            packager.env(darwin_env(t.fmi3_folder, "LIB"), t.plant);
            packager.env(darwin_env(t.fmi3_folder, "CONTROLLER"), t.controller);
        }
    }
    let status = packager
        .args(&args)
        .env("DEACTUATOR_FMU_LIB", dir.join(route.platform.cargo_file))
        .env("DEACTUATOR_FMU_PLATFORM", route.platform.folder)
        .env("DEACTUATOR_FMU_LIB_EXT", route.platform.ext)
        .env("DEACTUATOR_FMU_ROUTE", route.describe())
        .env("DEACTUATOR_FMU_ROOT", &root)
        .env("DEACTUATOR_FMU_TARGET_DIR", &target_dir)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    Ok(if status.success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Checks the `--platform` list `platforms` of a packaging build on the host folder `host`.
fn check_platforms(host: &str, platforms: &[String], profiling: bool) -> Result<(), String> {
    if !platforms.iter().any(|p| p == host) {
        return Err(format!(
            "--platform {}: the host's folder {host} must be among them (the packager loads that library for the reference result)",
            platforms.join(",")
        ));
    }
    if let Some(p) = platforms
        .iter()
        .find(|p| *p != host && !(host == "linux64" && (*p == "win64" || *p == "darwin64")))
    {
        return Err(format!(
            "--platform {p}: it cannot be built on this machine ({host}); build it natively and merge (`cargo fmu --merge`, docs/platforms.md)"
        ));
    }
    if profiling && host != "darwin64" && platforms.iter().any(|p| p == "darwin64") {
        return Err(
            "--profiling --platform darwin64: the darwin64 route cannot build a profiling library (its linker would keep the debug map, which names the build machine's object files, and nothing here can run or profile it); profile with `cargo fmu --profiling` alone, or on a Mac"
                .into(),
        );
    }
    Ok(())
}

/// The results of the two cross routes, which build side by side: both errors when both
/// failed, not only the first.
fn both<A, B>(
    win64: Result<Option<A>, String>,
    darwin64: Result<Option<B>, String>,
) -> Result<(Option<A>, Option<B>), String> {
    match (win64, darwin64) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
        (Err(a), Err(b)) => Err(format!(
            "both cross routes failed: win64: {a}; darwin64: {b}"
        )),
    }
}

/// The variable that passes a thin macOS library to the packager: `role` `LIB` (the plant's)
/// or `CONTROLLER`, for the FMI 3.0 folder `folder` (`DEACTUATOR_FMU_DARWIN64_AARCH64_LIB`, ...).
fn darwin_env(folder: &str, role: &str) -> String {
    let arch = folder.trim_end_matches("-darwin").to_uppercase();
    format!("DEACTUATOR_FMU_DARWIN64_{arch}_{role}")
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cargo fmu: error: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list(p: &[&str]) -> Vec<String> {
        p.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn profiling_refuses_darwin64_and_keeps_the_other_rules() {
        let all = list(&["linux64", "win64", "darwin64"]);
        check_platforms("linux64", &all, false).unwrap();
        check_platforms("linux64", &list(&["linux64", "win64"]), true).unwrap();
        let e = check_platforms("linux64", &all, true).unwrap_err();
        assert!(e.contains("--profiling --platform darwin64"), "{e}");
        let e = check_platforms("linux64", &list(&["win64"]), false).unwrap_err();
        assert!(e.contains("must be among them"), "{e}");
        let e = check_platforms("win64", &list(&["win64", "darwin64"]), false).unwrap_err();
        assert!(e.contains("--platform darwin64: it cannot be built"), "{e}");
        // A Mac profiles its own library.
        check_platforms("darwin64", &list(&["darwin64"]), true).unwrap();
    }

    #[test]
    fn both_route_errors_are_shown() {
        let ok: Result<Option<u8>, String> = Ok(Some(1));
        assert_eq!(both(ok.clone(), Ok(None::<u8>)), Ok((Some(1), None)));
        assert_eq!(
            both(Err::<Option<u8>, _>("w".into()), Ok(Some(2u8))),
            Err("w".into())
        );
        assert_eq!(both(ok, Err::<Option<u8>, _>("d".into())), Err("d".into()));
        let e = both(
            Err::<Option<u8>, _>("no mingw".into()),
            Err::<Option<u8>, _>("no zig".into()),
        )
        .unwrap_err();
        assert!(
            e.contains("win64: no mingw") && e.contains("darwin64: no zig"),
            "{e}"
        );
    }
}
