//! The command line of `cargo fmu`, shared by the launcher (`build/launcher`, which builds the
//! library) and the packager (`package-fmu`, which writes the FMU): both parse the same
//! arguments with this module, so they cannot disagree about them.

use std::path::PathBuf;

/// What `cargo fmu` was asked to do.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Write the FMU here instead of `target/fmu/DEActuator.fmu`.
    pub out: Option<PathBuf>,
    pub write_model_description: bool,
    pub print_variable_table: bool,
    pub cross_check: bool,
    /// Keep debug info and symbols (for profilers); written to `target/fmu-profiling/`.
    pub profiling: bool,
    /// Build with the host's own toolchain and C library instead of the glibc 2.17 route.
    pub host_build: bool,
    /// The FMI 2.0 platform folders to build (`--platform linux64,win64`); empty: the
    /// default of the host (on x86-64 Linux: linux64, win64 and darwin64, see docs/platforms.md).
    pub platforms: Vec<String>,
    /// Combine the platform folders of these FMUs into one.
    pub merge: Vec<PathBuf>,
    pub help: bool,
}

/// The options, with their argument and their help line.
pub const OPTIONS: &[(&str, &str, &str)] = &[
    (
        "--out",
        "PATH",
        "write the FMU to PATH (default target/fmu/DEActuator.fmu; with --profiling target/fmu-profiling/DEActuator.fmu)",
    ),
    (
        "--write-model-description",
        "",
        "regenerate the checked-in descriptions in modelDescription/ (the plant's FMI 2.0 and FMI 3.0 ones, DEController's), then package",
    ),
    (
        "--print-variable-table",
        "",
        "print the variable table as Markdown and exit",
    ),
    (
        "--cross-check",
        "",
        "also write the FMI Cross-Check package below target/cross-check/",
    ),
    (
        "--profiling",
        "",
        "keep debug info and symbols in the library (for callgrind, perf); same code otherwise",
    ),
    (
        "--host-build",
        "",
        "link with the host's toolchain and C library, not the glibc 2.17 baseline (development)",
    ),
    (
        "--platform",
        "LIST",
        "build only these binaries/ folders, comma separated: linux64, win64, darwin64 (default on x86-64 Linux: all three)",
    ),
    (
        "--merge",
        "A.fmu B.fmu ...",
        "combine the binaries/<platform>/ folders of FMUs built on different machines into one FMU",
    ),
    ("--help", "", "print this help and exit (also -h)"),
];

/// The usage text of `cargo fmu --help`.
pub fn usage() -> String {
    let mut s = String::from(
        "cargo fmu: builds the DEActuator library and packages target/fmu/DEActuator.fmu\n\n\
         Usage: cargo fmu [OPTIONS]\n       cargo fmu --merge A.fmu B.fmu ... [--out PATH]\n\n\
         On x86-64 Linux the library is linked against glibc 2.17 with cargo-zigbuild and zig\n\
         (installed and pinned by the build into target/tools/); on Debian, the Windows DLL\n\
         (binaries/win64) and the macOS dylibs (binaries/darwin64) are built beside it with\n\
         Debian's Rust. On Windows and macOS the native toolchain builds the host's folder.\n\
         The FMU is reproducible: its dates come from SOURCE_DATE_EPOCH or the commit.\n\nOptions:\n",
    );
    for (name, arg, help) in OPTIONS {
        let left = if arg.is_empty() {
            name.to_string()
        } else {
            format!("{name} {arg}")
        };
        s.push_str(&format!("  {left:<28} {help}\n"));
    }
    s
}

/// The platform folders `--platform` accepts: the host's, and win64 and darwin64 from x86-64
/// Linux (the routes of build/launcher/src/windows.rs and macos.rs).
pub const PLATFORMS: &[&str] = &["linux64", "win64", "darwin64"];

/// Levenshtein distance, for "did you mean".
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn unknown(arg: &str) -> String {
    let best = OPTIONS
        .iter()
        .map(|(n, _, _)| (distance(arg, n), *n))
        .min()
        .filter(|(d, _)| *d <= 3);
    match best {
        Some((_, n)) => {
            format!("unknown option '{arg}' (did you mean '{n}'?); see cargo fmu --help")
        }
        None => format!("unknown option '{arg}'; see cargo fmu --help"),
    }
}

/// Parses the arguments (without the program name). An unknown option, a missing value, a
/// stray argument or a contradictory combination is an error with a message.
pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<Options, String> {
    let mut o = Options::default();
    let mut args = args.into_iter().peekable();
    let mut merging = false;
    while let Some(a) = args.next() {
        let flag = |o: &mut bool| -> Result<(), String> {
            if *o {
                return Err(format!("{a} given twice"));
            }
            *o = true;
            Ok(())
        };
        match a.as_str() {
            "-h" | "--help" => o.help = true,
            "--write-model-description" => flag(&mut o.write_model_description)?,
            "--print-variable-table" => flag(&mut o.print_variable_table)?,
            "--cross-check" => flag(&mut o.cross_check)?,
            "--profiling" => flag(&mut o.profiling)?,
            "--host-build" => flag(&mut o.host_build)?,
            "--out" => {
                let p = args.next().filter(|p| !p.starts_with("--"));
                let p = p.ok_or("--out needs a path")?;
                if o.out.replace(PathBuf::from(p)).is_some() {
                    return Err("--out given twice".into());
                }
            }
            "--platform" => {
                let list = args.next().filter(|p| !p.starts_with("--"));
                let list = list.ok_or(
                    "--platform needs a list of platform folders, e.g. linux64 or linux64,win64",
                )?;
                if !o.platforms.is_empty() {
                    return Err("--platform given twice".into());
                }
                for p in list.split(',') {
                    if !PLATFORMS.contains(&p) {
                        return Err(format!(
                            "--platform: unknown platform folder '{p}' (known: {})",
                            PLATFORMS.join(", ")
                        ));
                    }
                    if o.platforms.iter().any(|q| q == p) {
                        return Err(format!("--platform: {p} given twice"));
                    }
                    o.platforms.push(p.to_string());
                }
            }
            "--merge" => {
                if merging {
                    return Err("--merge given twice".into());
                }
                merging = true;
                while let Some(p) = args.next_if(|p| !p.starts_with('-')) {
                    o.merge.push(PathBuf::from(p));
                }
            }
            _ if a.starts_with('-') => return Err(unknown(&a)),
            _ => {
                return Err(format!(
                    "unexpected argument '{a}' (only --merge takes FMU paths); see cargo fmu --help"
                ))
            }
        }
    }
    if o.help {
        return Ok(o);
    }
    if merging {
        if o.merge.len() < 2 {
            return Err(format!(
                "--merge needs at least two FMUs, got {}",
                o.merge.len()
            ));
        }
        let others = [
            (o.write_model_description, "--write-model-description"),
            (o.print_variable_table, "--print-variable-table"),
            (o.cross_check, "--cross-check"),
            (o.profiling, "--profiling"),
            (o.host_build, "--host-build"),
            (!o.platforms.is_empty(), "--platform"),
        ];
        if let Some((_, name)) = others.iter().find(|(on, _)| *on) {
            return Err(format!(
                "--merge builds nothing and takes only --out, not {name}"
            ));
        }
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(args: &[&str]) -> Result<Options, String> {
        parse(args.iter().map(|s| s.to_string()))
    }

    #[test]
    fn options_parse() {
        let o = p(&["--cross-check", "--out", "x.fmu", "--profiling"]).unwrap();
        assert!(o.cross_check && o.profiling && !o.host_build);
        assert_eq!(o.out, Some(PathBuf::from("x.fmu")));
        let o = p(&["--merge", "a.fmu", "b.fmu", "c.fmu", "--out", "m.fmu"]).unwrap();
        assert_eq!(o.merge.len(), 3);
        assert_eq!(o.out, Some(PathBuf::from("m.fmu")));
        assert!(p(&["-h"]).unwrap().help);
    }

    #[test]
    fn errors_name_the_problem() {
        let e = p(&["--cross-chek"]).unwrap_err();
        assert!(
            e.contains("unknown option '--cross-chek'") && e.contains("'--cross-check'"),
            "{e}"
        );
        let e = p(&["--frobnicate-everything-now"]).unwrap_err();
        assert!(
            e.contains("unknown option") && !e.contains("did you mean"),
            "{e}"
        );
        assert!(p(&["--out"]).unwrap_err().contains("--out needs a path"));
        assert!(p(&["--out", "--cross-check"])
            .unwrap_err()
            .contains("--out needs a path"));
        assert!(p(&["stray"])
            .unwrap_err()
            .contains("unexpected argument 'stray'"));
        assert!(p(&["--merge", "a.fmu"])
            .unwrap_err()
            .contains("at least two"));
        assert!(p(&["--merge", "a.fmu", "b.fmu", "--profiling"])
            .unwrap_err()
            .contains("not --profiling"));
        assert!(p(&["--platform", "win65"])
            .unwrap_err()
            .contains("unknown platform folder 'win65'"));
        assert!(p(&["--platform", "win64,win64"])
            .unwrap_err()
            .contains("win64 given twice"));
        assert!(p(&["--platform"]).unwrap_err().contains("--platform needs"));
        assert_eq!(
            p(&["--platform", "linux64,win64"]).unwrap().platforms,
            ["linux64", "win64"]
        );
        assert!(p(&["--profiling", "--profiling"])
            .unwrap_err()
            .contains("twice"));
    }

    #[test]
    fn every_option_is_in_the_usage() {
        let u = usage();
        for (name, _, _) in OPTIONS {
            assert!(u.contains(name), "{name}");
        }
    }
}
