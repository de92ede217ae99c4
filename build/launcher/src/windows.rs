//! The win64 route: the FMU library as a Windows DLL (`binaries/win64/DEActuator.dll`), built
//! on a Debian x86-64 Linux machine (docs/platforms.md).
//!
//! - The tools are Debian packages, installed with apt when missing: `rustc-web`, `cargo-web`
//!   and `rust-web-src` (Rust 1.96 with the source of its standard library, bookworm-security)
//!   and `gcc-mingw-w64-x86-64` (the linker and the Windows import libraries). They go to
//!   `/usr/bin`, beside rustup's toolchain, which they do not touch: this route calls them by
//!   their absolute paths.
//! - `RUSTC_BOOTSTRAP=1 cargo build --locked --profile fmu --lib -Zbuild-std=std,panic_unwind
//!   --target x86_64-pc-windows-gnu`, in `target/fmu-build-win64/`: the Windows standard
//!   library is compiled from that source with the crate's own flags (5 to 8 minutes on two
//!   cores, once; then cached there). All Rust code is linked statically, so the DLL needs no
//!   MinGW runtime DLL (libgcc's unwinder comes from `libgcc_eh.a`).
//! - Reproducible: the workspace, the cargo home and the standard library's source are
//!   remapped, the linker writes no time stamp into the PE header, and the import libraries
//!   that rustc makes with dlltool for std's `raw-dylib` imports (`bcryptprimitives.dll`,
//!   `api-ms-win-core-synch-l1-2-0.dll`) are made by a wrapper ([`DLLTOOL_WRAPPER`]) that
//!   runs dlltool in the output's folder with relative names (dlltool names a symbol of each
//!   import library after its output path: the checkout's location and a random temporary
//!   folder), and the linker runs through [`LINKER_WRAPPER`], with relative input names
//!   (GNU ld orders the import tables by input file name, which moved the DLL's layout
//!   between two checkouts).
//!
//! A machine without Debian's apt gets a refusal with the reason; `cargo fmu --platform
//! linux64` builds without this route.

use crate::debian::{CARGO, RUSTC, STD_SOURCE};
use std::path::{Path, PathBuf};

/// The Rust target of the route.
pub const TARGET: &str = "x86_64-pc-windows-gnu";

/// The Debian packages of the route beside Debian's Rust with its std source
/// (`debian::RUST_PACKAGES`, which `debian::install` adds): `gcc-mingw-w64-x86-64` (the
/// linker and the Windows import libraries).
pub const PACKAGES: &[&str] = &["gcc-mingw-w64-x86-64"];

/// The linker of the route.
const LINKER: &str = "/usr/bin/x86_64-w64-mingw32-gcc";

/// `-C dlltool` of the route: dlltool with the paths that rustc passes (`-d`, `-l`,
/// `--temp-prefix`, all in one temporary folder) made relative to that folder, so that the
/// import libraries do not depend on where the build runs.
pub const DLLTOOL_WRAPPER: &str = r#"#!/bin/sh
# Written by cargo fmu (build/launcher/src/windows.rs): dlltool with relative paths.
set -e
out=""
prev=""
for a in "$@"; do
  if [ "$prev" = "-l" ]; then out="$a"; fi
  prev="$a"
done
[ -n "$out" ] || exec x86_64-w64-mingw32-dlltool "$@"
dir="$(dirname "$out")"
cd "$dir"
prev=""
for a in "$@"; do
  case "$prev" in
    -l|-d|--temp-prefix) case "$a" in "$dir"/*) a="${a#"$dir"/}" ;; esac ;;
  esac
  set -- "$@" "$a"
  prev="$a"
  shift
done
exec x86_64-w64-mingw32-dlltool "$@"
"#;

/// The linker of the route: MinGW-w64 gcc run in the build's target folder, with the paths
/// below it made relative. GNU ld orders the import tables (`.idata$*`) by input file name
/// (`SORT(*)` in its PE linker script): with absolute names, the rlibs in the target folder
/// sorted before or after MinGW's `/usr/lib/.../libkernel32.a` depending on where the checkout
/// lies, and the DLL's import tables and call sites moved with it. Relative names sort the
/// same wherever the build runs.
pub const LINKER_WRAPPER: &str = r#"#!/bin/sh
# Written by cargo fmu (build/launcher/src/windows.rs): the linker with relative paths.
set -e
base="$DEACTUATOR_WIN64_TARGET_DIR"
[ -n "$base" ] || exec x86_64-w64-mingw32-gcc "$@"
cd "$base"
for a in "$@"; do
  case "$a" in
    "$base"/*) a="${a#"$base"/}" ;;
    -L"$base"/*) a="-L${a#-L"$base"/}" ;;
    @"$base"/*) a="@${a#@"$base"/}" ;;
  esac
  set -- "$@" "$a"
  shift
done
exec x86_64-w64-mingw32-gcc "$@"
"#;

/// Checks that this is a Debian-like x86-64 Linux machine and installs the missing packages.
fn install_tools() -> Result<(), String> {
    crate::debian::install(
        "win64",
        PACKAGES,
        &[LINKER],
        "on Windows, `cargo fmu` builds binaries/win64 natively; build win64 there and merge (`cargo fmu --merge`, docs/platforms.md)",
    )
}

fn wrapper(tools_dir: &Path, name: &str, text: &str) -> Result<PathBuf, String> {
    crate::debian::wrapper(tools_dir, "win64", name, text)
}

/// Builds the DLL with `profile` into `target_dir` (the route's tools go to `tools_dir`) and
/// returns its path.
pub fn build(
    root: &Path,
    target_dir: &Path,
    tools_dir: &Path,
    profile: &str,
) -> Result<PathBuf, String> {
    install_tools()?;
    let dlltool = wrapper(tools_dir, "dlltool", DLLTOOL_WRAPPER)?;
    let linker = wrapper(tools_dir, "linker", LINKER_WRAPPER)?;
    // rustc's temporary folder (the export list, the symbol object) inside the target folder,
    // so that the linker wrapper makes its paths relative too.
    let tmp = target_dir.join("tmp");
    std::fs::create_dir_all(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    // The wrapper compares absolute paths: the target folder as the kernel spells it.
    let target_dir = target_dir
        .canonicalize()
        .map_err(|e| format!("{}: {e}", target_dir.display()))?;
    let mut flags = crate::route::remap_flags(root, RUSTC.as_ref());
    flags.push(format!("-Cdlltool={}", dlltool.display()));
    flags.push(format!("--remap-path-prefix={STD_SOURCE}=rust"));
    // No time stamp in the PE header (binutils' default), so that two builds are the same bytes.
    flags.push("-Clink-arg=-Wl,--no-insert-timestamp".into());
    eprintln!(
        "cargo fmu: building win64 with Debian's Rust ({TARGET}, -Zbuild-std; the first build compiles the standard library: minutes)"
    );
    let status = crate::debian::cargo(root)
        .args(["build", "--quiet", "--locked", "--profile", profile])
        .args(["-p", "de-actuator", "--lib"])
        .args(["-Zbuild-std=std,panic_unwind", "--target", TARGET])
        .arg("--target-dir")
        .arg(&target_dir)
        .env(
            format!(
                "CARGO_TARGET_{}_LINKER",
                TARGET.to_uppercase().replace('-', "_")
            ),
            &linker,
        )
        .env("DEACTUATOR_WIN64_TARGET_DIR", &target_dir)
        .env("TMPDIR", &tmp)
        .env("CARGO_ENCODED_RUSTFLAGS", flags.join("\x1f"))
        .status()
        .map_err(|e| format!("cannot run {CARGO}: {e}"))?;
    if !status.success() {
        return Err(format!(
            "the win64 build ({CARGO} build --target {TARGET}) failed"
        ));
    }
    Ok(target_dir
        .join(TARGET)
        .join(profile)
        .join("de_actuator.dll"))
}
