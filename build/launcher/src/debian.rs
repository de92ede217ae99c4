//! Debian's Rust with the source of its standard library, shared by the routes that compile
//! the standard library for another target (`windows`, `macos`): `rustc-web`, `cargo-web`
//! and `rust-web-src` (Rust 1.96, bookworm-security), installed with apt when missing. They
//! go to `/usr/bin`, beside rustup's toolchain, which they do not touch: the routes call them
//! by their absolute paths.

use std::path::Path;
use std::process::Command;

/// The Debian packages of the toolchain (bookworm-security has the `-web` Rust 1.96).
pub const RUST_PACKAGES: &[&str] = &["rustc-web", "cargo-web", "rust-web-src"];

/// The toolchain of the packages, by absolute path (rustup's `cargo` and `rustc` come first
/// on PATH).
pub const CARGO: &str = "/usr/bin/cargo";
pub const RUSTC: &str = "/usr/bin/rustc";
/// Where `rust-web-src` puts the standard library's source.
pub const STD_SOURCE: &str = "/usr/lib/rustlib/src/rust";

/// The oldest Rust that builds the crate's dependencies (nalgebra 0.35, wide 1.8, postcard 1.2).
const MIN_RUST: (u32, u32) = (1, 90);

fn installed(pkg: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", pkg])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
        .unwrap_or(false)
}

/// `apt-get` as root, or through `sudo -n`; an error that says why when neither works.
fn apt_get(route: &str, packages: &[&str], args: &[&str]) -> Result<bool, String> {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    let mut cmd = if root {
        Command::new("apt-get")
    } else {
        let sudo_ok = Command::new("sudo")
            .args(["-n", "true"])
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if !sudo_ok {
            return Err(format!(
                "the {route} route needs the Debian packages {} and cannot install them: run as root or with passwordless sudo, or install them yourself (apt-get install {}); `cargo fmu --platform linux64` builds without {route}",
                packages.join(", "),
                packages.join(" ")
            ));
        }
        let mut c = Command::new("sudo");
        c.args(["-n", "apt-get"]);
        c
    };
    // Waits for apt's lock while another install (tests/run_all.sh's, say) holds it.
    cmd.env("DEBIAN_FRONTEND", "noninteractive")
        .args(["-o", "DPkg::Lock::Timeout=900"])
        .args(args);
    Ok(cmd.status().map(|s| s.success()).unwrap_or(false))
}

/// The Debian packages of a route whose own are `extra`: [`RUST_PACKAGES`], then `extra`.
pub fn packages<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    RUST_PACKAGES.iter().chain(extra).copied().collect()
}

/// Checks that this is a Debian-like x86-64 Linux machine, installs the missing packages of
/// the route `route` ([`RUST_PACKAGES`] and its own, `extra`), and checks the toolchain and
/// `tools`. `elsewhere` says where else the route's folder can be built.
pub fn install(route: &str, extra: &[&str], tools: &[&str], elsewhere: &str) -> Result<(), String> {
    let packages = &packages(extra)[..];
    // The routes build side by side: one apt at a time (the second then finds its packages).
    static APT: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = APT.lock().unwrap_or_else(|e| e.into_inner());
    if std::env::consts::OS != "linux" || std::env::consts::ARCH != "x86_64" {
        return Err(format!(
            "the {route} route builds on x86-64 Linux (Debian), not on {} {}; {elsewhere}",
            std::env::consts::OS,
            std::env::consts::ARCH
        ));
    }
    let apt = Command::new("apt-get").arg("--version").output().is_ok();
    if !Path::new("/etc/debian_version").exists() || !apt {
        return Err(format!(
            "the {route} route needs a Debian machine (bookworm or newer, with apt-get): it installs Debian's {}; build with `cargo fmu --platform linux64`, or {elsewhere}",
            packages.join(", ")
        ));
    }
    let missing: Vec<&str> = packages.iter().copied().filter(|p| !installed(p)).collect();
    if !missing.is_empty() {
        eprintln!(
            "cargo fmu: installing the Debian packages of the {route} route: {}",
            missing.join(" ")
        );
        let mut args = vec!["install", "-y", "-qq", "--no-install-recommends"];
        args.extend(&missing);
        if !apt_get(route, packages, &args)? {
            // A fresh machine may have no package lists yet.
            let ok =
                apt_get(route, packages, &["update", "-qq"])? && apt_get(route, packages, &args)?;
            if !ok {
                return Err(format!(
                    "apt-get could not install {} (rustc-web, cargo-web and rust-web-src come from Debian bookworm-security: is it in the apt sources?)",
                    missing.join(" ")
                ));
            }
        }
    }
    for tool in [CARGO, RUSTC].iter().chain(tools) {
        if !Path::new(tool).exists() {
            return Err(format!(
                "{tool} is missing although its package is installed"
            ));
        }
    }
    let version = Command::new(RUSTC)
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .map_err(|e| format!("{RUSTC}: {e}"))?;
    let v: Vec<u32> = version
        .split_whitespace()
        .nth(1)
        .unwrap_or("")
        .split('.')
        .filter_map(|x| x.parse().ok())
        .collect();
    if v.len() < 2 || (v[0], v[1]) < MIN_RUST {
        return Err(format!(
            "{RUSTC} is `{}`: the {route} route needs Rust {}.{} or newer (Debian's rustc-web); Debian's plain `rustc` package is too old",
            version.trim(),
            MIN_RUST.0,
            MIN_RUST.1
        ));
    }
    // Not pinned (bookworm-security keeps only the latest rustc-web): the log says which.
    eprintln!("cargo fmu: {route} route with Debian's {}", version.trim());
    if !Path::new(STD_SOURCE).join("library/std").is_dir() {
        return Err(format!(
            "{STD_SOURCE}/library/std is missing: the {route} route compiles the standard library from rust-web-src"
        ));
    }
    Ok(())
}

/// Debian's cargo with Debian's rustc, allowed the unstable `-Zbuild-std`, in `root`; without
/// rustup's wrappers and toolchain choice, which are not for this cargo.
pub fn cargo(root: &Path) -> Command {
    let mut cmd = Command::new(CARGO);
    cmd.current_dir(root)
        .env("RUSTC", RUSTC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env_remove("RUSTC_WRAPPER")
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("RUSTDOC");
    cmd
}

/// Writes the wrapper script `name` with `text` into `tools_dir/<route>/` (again when it
/// changed) and returns its path.
pub fn wrapper(
    tools_dir: &Path,
    route: &str,
    name: &str,
    text: &str,
) -> Result<std::path::PathBuf, String> {
    let dir = tools_dir.join(route);
    let path = dir.join(name);
    if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_route_installs_the_rust_packages_and_its_own() {
        assert_eq!(
            super::packages(&["gcc-mingw-w64-x86-64"]),
            [
                "rustc-web",
                "cargo-web",
                "rust-web-src",
                "gcc-mingw-w64-x86-64"
            ]
        );
        assert_eq!(super::packages(&[]), super::RUST_PACKAGES);
    }
}
