//! The darwin64 route: the FMU library for macOS (FMI 2.0 `binaries/darwin64`, a universal
//! dylib; FMI 3.0 `binaries/aarch64-darwin` and `binaries/x86_64-darwin`), built on a Debian
//! x86-64 Linux machine (docs/platforms.md).
//!
//! - The tools: Debian's Rust with its standard library's source (`debian`) and the pinned
//!   cargo-zigbuild and zig of the glibc 2.17 route (`route`): zig ships the `libSystem`
//!   stub that the dylib links against.
//! - ONE `RUSTC_BOOTSTRAP=1 MACOSX_DEPLOYMENT_TARGET=11.0 cargo zigbuild --profile fmu --lib
//!   -Zbuild-std=std,panic_unwind --target aarch64-apple-darwin --target
//!   x86_64-apple-darwin` in `target/fmu-build-darwin64/`, with `-Zdefault-visibility=hidden`
//!   (without it zig's Mach-O linker ignores rustc's export list and exports every symbol).
//! - The install names are set at link time by [`linker_wrapper`], never patched afterwards
//!   (a patch would break the arm64 slice's ad-hoc signature, which the linker writes): the
//!   FMU library's link is run twice from the same objects, as `@rpath/DEActuator.dylib` and
//!   as `@rpath/DEController.dylib` (the controller FMU's file).
//! - The packager writes the universal file and checks every slice (`build/src/macho.rs`).
//!
//! A machine without Debian's apt gets a refusal with the reason; `cargo fmu --platform
//! linux64` builds without this route.

use crate::debian::{CARGO, RUSTC, STD_SOURCE};
use std::path::{Path, PathBuf};

/// The Rust targets of the route and their FMI 3.0 platform folders.
pub const TARGETS: [(&str, &str); 2] = [
    ("aarch64-apple-darwin", "aarch64-darwin"),
    ("x86_64-apple-darwin", "x86_64-darwin"),
];

/// The oldest macOS the libraries load on (LC_BUILD_VERSION's minos; checked by the packager).
pub const DEPLOYMENT_TARGET: &str = "11.0";

/// The model identifiers whose install names the link writes: the plant's (cargo's output)
/// and the controller's (a second output beside it, `deps/DEController.dylib`).
pub const PLANT: &str = "DEActuator";
pub const CONTROLLER: &str = "DEController";

/// The linker of `target`: the zig `cc` wrapper that cargo-zigbuild names in `CC_<target>`,
/// run with the install name `@rpath/DEActuator.dylib` for the FMU library, and once more
/// from the same inputs with `@rpath/DEController.dylib` into `deps/DEController.dylib`.
/// Every other link passes through unchanged.
pub fn linker_wrapper(target: &str) -> String {
    let var = format!("CC_{}", target.replace('-', "_"));
    format!(
        r#"#!/bin/sh
# Written by cargo fmu (build/launcher/src/macos.rs): the linker of {target}, which sets the
# install names of the FMU library at link time.
set -e
cc="${var}"
[ -n "$cc" ] || {{ echo "cargo fmu: {var} is not set (cargo zigbuild sets it)" >&2; exit 1; }}
out=""
prev=""
for a in "$@"; do
  if [ "$prev" = "-o" ]; then out="$a"; fi
  prev="$a"
done
case "$out" in
  */libde_actuator.dylib) ;;
  *) exec "$cc" "$@" ;;
esac
# The profile's `strip`, done by the linker before it signs (rustc would strip afterwards with
# rust-objcopy, which Debian's Rust lacks): no local symbols (-x), no debug notes (-S).
strip=""
if [ "$DEACTUATOR_DARWIN64_STRIP" = 1 ]; then strip="-Wl,-x -Wl,-S"; fi
second="$(dirname "$out")/{CONTROLLER}.dylib"
rm -f "$second"
n=$#
i=0
prev=""
for a in "$@"; do
  i=$((i + 1))
  if [ "$prev" = "-o" ]; then a="$second"; fi
  set -- "$@" "$a"
  prev="$a"
  [ "$i" -lt "$n" ] || break
done
shift "$n"
"$cc" "$@" $strip -Wl,-install_name,@rpath/{CONTROLLER}.dylib
for a in "$@"; do
  if [ "$a" = "$second" ]; then a="$out"; fi
  set -- "$@" "$a"
  shift
done
exec "$cc" "$@" $strip -Wl,-install_name,@rpath/{PLANT}.dylib
"#
    )
}

/// The thin libraries of one target.
pub struct Thin {
    /// The FMI 3.0 folder (`aarch64-darwin`, `x86_64-darwin`).
    pub fmi3_folder: &'static str,
    /// The plant's library (install name `@rpath/DEActuator.dylib`).
    pub plant: PathBuf,
    /// The controller's (install name `@rpath/DEController.dylib`).
    pub controller: PathBuf,
}

/// Builds the thin libraries of both targets with `profile` into `target_dir` (the route's
/// tools go to `tools_dir`).
pub fn build(
    root: &Path,
    target_dir: &Path,
    tools_dir: &Path,
    profile: &str,
) -> Result<Vec<Thin>, String> {
    crate::debian::install(
        "darwin64",
        &[],
        &[],
        "on macOS, `cargo fmu` builds binaries/darwin64 natively; build it there and merge (`cargo fmu --merge`, docs/platforms.md)",
    )?;
    let venv = crate::route::install_zig_tools(root, tools_dir)?;
    std::fs::create_dir_all(target_dir).map_err(|e| format!("{}: {e}", target_dir.display()))?;
    let target_dir = target_dir
        .canonicalize()
        .map_err(|e| format!("{}: {e}", target_dir.display()))?;
    // The profile's own strip setting, which the linker wrapper applies.
    let strip = if profile == "fmu" { "1" } else { "0" };
    let mut flags = vec!["-Zdefault-visibility=hidden".to_string()];
    flags.extend(crate::route::remap_flags(root, RUSTC.as_ref()));
    flags.push(format!("--remap-path-prefix={STD_SOURCE}=rust"));
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut paths = vec![venv.join("bin")];
    paths.extend(std::env::split_paths(&path));
    let mut cmd = crate::debian::cargo(root);
    cmd.args(["zigbuild", "--quiet", "--locked", "--profile", profile])
        .args(["-p", "de-actuator", "--lib", "-Zbuild-std=std,panic_unwind"]);
    for (target, _) in TARGETS {
        cmd.args(["--target", target]);
        let linker = crate::debian::wrapper(
            tools_dir,
            "darwin64",
            &format!("linker-{target}"),
            &linker_wrapper(target),
        )?;
        cmd.env(
            format!(
                "CARGO_TARGET_{}_LINKER",
                target.to_uppercase().replace('-', "_")
            ),
            linker,
        );
    }
    eprintln!(
        "cargo fmu: building darwin64 with Debian's Rust and zig ({}, -Zbuild-std; the first build compiles the standard library twice: minutes)",
        TARGETS.map(|t| t.0).join(", ")
    );
    let status = cmd
        .arg("--target-dir")
        .arg(&target_dir)
        .env(
            "PATH",
            std::env::join_paths(paths).map_err(|e| e.to_string())?,
        )
        .env("MACOSX_DEPLOYMENT_TARGET", DEPLOYMENT_TARGET)
        // The linker strips (the wrapper), not rustc: a strip after the link would need
        // rust-objcopy and would have to sign again.
        .env(
            format!(
                "CARGO_PROFILE_{}_STRIP",
                profile.to_uppercase().replace('-', "_")
            ),
            "none",
        )
        .env("DEACTUATOR_DARWIN64_STRIP", strip)
        .env("ZIG_GLOBAL_CACHE_DIR", tools_dir.join("zig-cache"))
        .env("ZIG_LOCAL_CACHE_DIR", tools_dir.join("zig-cache"))
        .env("CARGO_ENCODED_RUSTFLAGS", flags.join("\x1f"))
        // The zig wrappers are cargo-zigbuild's own, for these targets.
        .env_remove("CC_aarch64_apple_darwin")
        .env_remove("CC_x86_64_apple_darwin")
        // cargo-zigbuild reads SDKROOT (a macOS SDK to link against instead of zig's stubs): a
        // caller's would change the bytes.
        .env_remove("SDKROOT")
        .status()
        .map_err(|e| format!("cannot run {CARGO} zigbuild: {e}"))?;
    if !status.success() {
        return Err(format!(
            "the darwin64 build ({CARGO} zigbuild --target {}) failed",
            TARGETS.map(|t| t.0).join(" --target ")
        ));
    }
    TARGETS
        .iter()
        .map(|(target, folder)| {
            let deps = target_dir.join(target).join(profile).join("deps");
            let thin = Thin {
                fmi3_folder: folder,
                plant: deps.join("libde_actuator.dylib"),
                controller: deps.join(format!("{CONTROLLER}.dylib")),
            };
            for p in [&thin.plant, &thin.controller] {
                if !p.is_file() {
                    return Err(format!(
                        "{} is missing after the darwin64 build (the linker wrapper writes both libraries in one link; remove {} and build again)",
                        p.display(),
                        thin.plant.display()
                    ));
                }
            }
            Ok(thin)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    /// Runs the wrapper of x86_64 with a stand-in for zig's cc that logs its arguments, one
    /// line per run, each argument in brackets (so that one with a space stays one), and
    /// returns the lines.
    fn links(dir: &Path, args: &[&str], strip: &str) -> Vec<String> {
        use std::os::unix::fs::PermissionsExt;
        let log = dir.join("log");
        let _ = std::fs::remove_file(&log);
        let cc = dir.join("cc");
        std::fs::write(
            &cc,
            format!(
                "#!/bin/sh\n{{ printf '[%s]' \"$@\"; echo; }} >> '{}'\n",
                log.display()
            ),
        )
        .unwrap();
        let wrapper = dir.join("linker");
        std::fs::write(&wrapper, linker_wrapper("x86_64-apple-darwin")).unwrap();
        for p in [&cc, &wrapper] {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        let status = Command::new(&wrapper)
            .args(args)
            .env("CC_x86_64_apple_darwin", &cc)
            .env("DEACTUATOR_DARWIN64_STRIP", strip)
            .status()
            .unwrap();
        assert!(status.success());
        std::fs::read_to_string(&log)
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    }

    #[test]
    fn the_fmu_library_is_linked_twice_with_the_two_install_names() {
        let dir = std::env::temp_dir().join(format!("macos-wrapper-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = "/t/deps/libde_actuator.dylib";
        let lines = links(
            &dir,
            &["-arch", "x86_64", "a b.o", "-o", out, "-lSystem"],
            "1",
        );
        // "a b.o" stays one argument in both links.
        assert_eq!(
            lines,
            [
                "[-arch][x86_64][a b.o][-o][/t/deps/DEController.dylib][-lSystem][-Wl,-x][-Wl,-S][-Wl,-install_name,@rpath/DEController.dylib]",
                "[-arch][x86_64][a b.o][-o][/t/deps/libde_actuator.dylib][-lSystem][-Wl,-x][-Wl,-S][-Wl,-install_name,@rpath/DEActuator.dylib]",
            ]
        );
        // Without the profile's strip, the symbols stay; any other link passes through as it is.
        let lines = links(&dir, &["x.o", "-o", out], "0");
        assert!(lines.iter().all(|l| !l.contains("-Wl,-x")), "{lines:?}");
        let lines = links(&dir, &["x .o", "-o", "/t/deps/build_script"], "1");
        assert_eq!(lines, ["[x .o][-o][/t/deps/build_script]"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
