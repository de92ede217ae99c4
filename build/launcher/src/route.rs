//! The build route of the FMU library: which toolchain links it, for which FMI platform
//! folder, and the pinned tools that route needs.
//!
//! - x86-64 Linux (default): `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17`, with
//!   zig as the linker against glibc 2.17 stubs, so that the library loads on every glibc from
//!   2.17 on (the manylinux2014 baseline). cargo-zigbuild and zig come from PyPI (the
//!   `cargo-zigbuild` and `ziglang` wheels) into a venv in `target/tools/zig/`, pinned by
//!   version and hash in `build/launcher/zig-requirements.txt`.
//! - `--host-build`, and Windows and macOS: plain `cargo build` with the host's toolchain.
//!
//! Either way one cargo run builds the library and the packager together, in one target
//! directory with one profile and one set of flags, so every dependency compiles once.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The glibc baseline of the default Linux route.
pub const GLIBC_BASELINE: &str = "2.17";

/// An FMI 2.0 platform: the `binaries/` folder and the library's file name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Platform {
    pub folder: &'static str,
    /// The library file cargo writes for the crate `de_actuator`.
    pub cargo_file: &'static str,
    /// The extension of the library inside the FMU (`DEActuator.<ext>`).
    pub ext: &'static str,
}

/// The platform of the machine `cargo fmu` runs on, where FMI 2.0 names one.
pub fn host_platform() -> Result<Platform, String> {
    let (os, arch) = (std::env::consts::OS, std::env::consts::ARCH);
    match (os, arch) {
        ("linux", "x86_64") => Ok(Platform {
            folder: "linux64",
            cargo_file: "libde_actuator.so",
            ext: "so",
        }),
        ("windows", "x86_64") => Ok(Platform {
            folder: "win64",
            cargo_file: "de_actuator.dll",
            ext: "dll",
        }),
        // FMI 2.0 has one macOS folder; tools put x86-64 and arm64 libraries into darwin64.
        ("macos", "x86_64" | "aarch64") => Ok(Platform {
            folder: "darwin64",
            cargo_file: "libde_actuator.dylib",
            ext: "dylib",
        }),
        _ => Err(format!(
            "FMI 2.0 has no binaries/ folder for {os} on {arch} (linux64, win64 and darwin64 are 64-bit x86 Linux, Windows, macOS)"
        )),
    }
}

/// How the library is built.
pub struct Route {
    pub platform: Platform,
    /// `Some(triple)` for the zig route, the cargo `--target` it builds for.
    pub zig_target: Option<String>,
    pub profile: &'static str,
}

impl Route {
    pub fn choose(host_build: bool, profiling: bool) -> Result<Self, String> {
        let platform = host_platform()?;
        let zig = platform.folder == "linux64" && !host_build;
        Ok(Route {
            platform,
            zig_target: zig.then(|| format!("x86_64-unknown-linux-gnu.{GLIBC_BASELINE}")),
            profile: if profiling { "fmu-profiling" } else { "fmu" },
        })
    }

    /// What the route is, for the log line.
    pub fn describe(&self) -> String {
        match &self.zig_target {
            Some(t) => format!(
                "{} via cargo-zigbuild --target {t} (glibc {GLIBC_BASELINE}), profile {}",
                self.platform.folder, self.profile
            ),
            None => format!(
                "{} with the host toolchain, profile {}",
                self.platform.folder, self.profile
            ),
        }
    }

    /// The directory cargo writes the artifacts of this route to.
    pub fn out_dir(&self, target_dir: &Path) -> PathBuf {
        let dir = match &self.zig_target {
            // cargo-zigbuild strips the glibc suffix from the triple it passes to cargo.
            Some(t) => target_dir.join(t.split('.').next().unwrap_or(t)),
            None => target_dir.to_path_buf(),
        };
        dir.join(self.profile)
    }

    /// The cargo command that builds the library and the packager.
    /// `tools_dir` receives the pinned tools, `target_dir` the build.
    pub fn command(
        &self,
        root: &Path,
        tools_dir: &Path,
        target_dir: &Path,
    ) -> Result<Command, String> {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(root);
        match &self.zig_target {
            Some(t) => {
                let venv = install_zig_tools(root, tools_dir)?;
                let bin = venv.join("bin");
                let path = std::env::var_os("PATH").unwrap_or_default();
                let mut paths = vec![bin];
                paths.extend(std::env::split_paths(&path));
                cmd.env(
                    "PATH",
                    std::env::join_paths(paths).map_err(|e| e.to_string())?,
                );
                // zig's caches stay under target/ too.
                cmd.env("ZIG_GLOBAL_CACHE_DIR", tools_dir.join("zig-cache"));
                cmd.env("ZIG_LOCAL_CACHE_DIR", tools_dir.join("zig-cache"));
                cmd.args(["zigbuild", "--target", t]);
            }
            None => {
                cmd.arg("build");
            }
        }
        cmd.args(["--quiet", "--profile", self.profile])
            .args(["-p", "de-actuator", "--lib"])
            .args(["-p", "de-actuator-build", "--bin", "package-fmu"])
            .arg("--target-dir")
            .arg(target_dir)
            .env(
                "CARGO_ENCODED_RUSTFLAGS",
                remap_flags(
                    root,
                    &std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into()),
                )
                .join("\x1f"),
            );
        Ok(cmd)
    }
}

/// `--remap-path-prefix` flags for the workspace, the cargo home and the Rust sysroot, so
/// that no path of the build machine ends up in the library (panic locations, debug info),
/// which also makes it independent of where the checkout lies. `rustc` names the compiler
/// whose sysroot is remapped.
pub(crate) fn remap_flags(root: &Path, rustc: &std::ffi::OsStr) -> Vec<String> {
    let mut remaps = vec![format!("--remap-path-prefix={}=.", root.display())];
    let cargo_home = std::env::var("CARGO_HOME").map(PathBuf::from).or_else(|_| {
        std::env::var("HOME")
            .or_else(|_| std::env::var("USERPROFILE"))
            .map(|h| PathBuf::from(h).join(".cargo"))
    });
    if let Ok(home) = cargo_home {
        remaps.push(format!("--remap-path-prefix={}=cargo", home.display()));
    }
    if let Ok(out) = Command::new(rustc).args(["--print", "sysroot"]).output() {
        let sysroot = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if !sysroot.is_empty() {
            remaps.push(format!("--remap-path-prefix={sysroot}=rust"));
        }
    }
    remaps
}

/// Installs the pinned cargo-zigbuild and zig into the venv `target/tools/zig/` (once; again
/// when the requirements change) and returns the venv.
pub(crate) fn install_zig_tools(root: &Path, tools_dir: &Path) -> Result<PathBuf, String> {
    let req_path = root.join("build/launcher/zig-requirements.txt");
    let req = std::fs::read(&req_path).map_err(|e| format!("{}: {e}", req_path.display()))?;
    let venv = tools_dir.join("zig");
    let stamp = venv.join("installed-requirements.txt");
    let python = venv.join("bin/python");
    if python.exists() && std::fs::read(&stamp).ok().as_deref() == Some(&req[..]) {
        return Ok(venv);
    }
    eprintln!(
        "cargo fmu: installing the pinned cargo-zigbuild and zig (from PyPI) into {}",
        venv.display()
    );
    let _ = std::fs::remove_dir_all(&venv);
    let py = std::env::var_os("PYTHON").unwrap_or_else(|| "python3".into());
    let ok = Command::new(&py)
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        let _ = std::fs::remove_dir_all(&venv);
        return Err(format!(
            "'{} -m venv {}' failed: the glibc 2.17 route needs Python 3 with its venv module (Debian: apt install python3-venv); `cargo fmu --host-build` links with the host's glibc instead",
            py.to_string_lossy(),
            venv.display()
        ));
    }
    let ok = Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(["--no-deps", "--require-hashes", "--only-binary=:all:", "-r"])
        .arg(&req_path)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        let _ = std::fs::remove_dir_all(&venv);
        return Err(format!(
            "pip could not install {} (it needs PyPI)",
            req_path.display()
        ));
    }
    std::fs::write(&stamp, &req).map_err(|e| format!("{}: {e}", stamp.display()))?;
    Ok(venv)
}
