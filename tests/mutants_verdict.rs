//! The verdict of `tests/mutants.sh` (docs/testing.md, "Mutation testing"), with a stand-in
//! `cargo` that plays cargo-mutants: its exit code and its `missed.txt` and `timeout.txt`.
//! A timed-out mutant counts as caught; a missed one fails the run unless
//! `tests/mutants-equivalent.txt` lists it; cargo-mutants' own failures pass through.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// A scratch folder of its own for each case.
fn scratch(case: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "de-actuator-mutants-verdict-{}-{case}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("bin")).unwrap();
    d
}

/// The stand-in: `cargo mutants --version` says the pinned version (tests/cargo-tools.txt);
/// a run writes the lists it is given into `--output`'s mutants.out and exits with `rc`.
fn stub(dir: &Path, rc: i32, missed: &str, timeout: &str) {
    let version = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cargo-tools.txt"),
    )
    .unwrap()
    .lines()
    .find_map(|l| l.strip_prefix("cargo-mutants ").map(str::to_owned))
    .expect("cargo-mutants is pinned");
    std::fs::write(dir.join("missed.txt"), missed).unwrap();
    std::fs::write(dir.join("timeout.txt"), timeout).unwrap();
    let script = format!(
        r#"#!/usr/bin/env bash
[ "$1" = mutants ] || exit 99
shift
if [ "$1" = --version ]; then echo "cargo-mutants {version}"; exit 0; fi
out=""
while [ $# -gt 0 ]; do
  if [ "$1" = --output ]; then out="$2"; fi
  shift
done
mkdir -p "$out/mutants.out"
cp "{d}/missed.txt" "{d}/timeout.txt" "$out/mutants.out/"
exit {rc}
"#,
        d = dir.display()
    );
    let cargo = dir.join("bin/cargo");
    std::fs::write(&cargo, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&cargo, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Runs the wrapper on one file with the stand-in first on the PATH: its exit code and output.
fn verdict(case: &str, rc: i32, missed: &str, timeout: &str) -> (i32, String) {
    let d = scratch(case);
    stub(&d, rc, missed, timeout);
    let path = format!(
        "{}:{}",
        d.join("bin").display(),
        std::env::var("PATH").unwrap()
    );
    let out = Command::new("bash")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mutants.sh"))
        .arg("src/sim.rs")
        .env("PATH", path)
        .env("MUTANTS_OUT", d.join("out"))
        .output()
        .expect("bash runs");
    let _ = std::fs::remove_dir_all(&d);
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap_or(-1), text)
}

/// An entry of tests/mutants-equivalent.txt, as cargo-mutants writes it (with a line:column).
fn listed() -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mutants-equivalent.txt"),
    )
    .unwrap();
    let entry = text
        .lines()
        .find(|l| !l.starts_with('#') && !l.trim().is_empty())
        .expect("an entry");
    let entry = entry.split("  #").next().unwrap().trim_end();
    let (file, rest) = entry.split_once(": ").unwrap();
    format!("{file}:12:5: {rest}\n")
}

const TIMED_OUT: &str = "src/sim.rs:800:9: replace Simulation::shortest_period -> f64 with -1.0\n";
const MISSED: &str = "src/sim.rs:10:5: replace f -> bool with true\n";

#[test]
fn a_timed_out_mutant_counts_as_caught_and_is_printed() {
    let (rc, out) = verdict("timeout", 3, "", TIMED_OUT);
    assert_eq!(rc, 0, "{out}");
    assert!(
        out.contains("timed out, counted as caught") && out.contains("shortest_period"),
        "{out}"
    );
}

#[test]
fn a_missed_mutant_beside_a_timeout_still_fails() {
    // cargo-mutants exits 3 when any mutant timed out, even if others were missed.
    let (rc, out) = verdict("timeout-missed", 3, MISSED, TIMED_OUT);
    assert_eq!(rc, 2, "{out}");
    assert!(
        out.contains("not listed as equivalent") && out.contains("replace f -> bool with true"),
        "{out}"
    );
    let (rc, out) = verdict("timeout-listed", 3, &listed(), TIMED_OUT);
    assert_eq!(rc, 0, "{out}");
    assert!(out.contains("every missed mutant is listed"), "{out}");
}

#[test]
fn missed_mutants_fail_unless_listed() {
    let (rc, out) = verdict("missed", 2, MISSED, "");
    assert_eq!(rc, 2, "{out}");
    let (rc, out) = verdict("listed", 2, &listed(), "");
    assert_eq!(rc, 0, "{out}");
    let (rc, out) = verdict("clean", 0, "", "");
    assert_eq!(rc, 0, "{out}");
}

#[test]
fn cargo_mutants_own_failures_pass_through() {
    // 4: the baseline tests fail without any mutation; 1: a usage error.
    for rc in [1, 4] {
        let (got, out) = verdict(&format!("rc{rc}"), rc, "", "");
        assert_eq!(got, rc, "{out}");
    }
}
