//! The software bill of materials of the shipped binary: a CycloneDX 1.5 JSON document,
//! `documentation/sbom.cdx.json` in the FMU.
//!
//! It lists what is linked into the FMU library and nothing else: the crates reached from the
//! FMU crate over normal dependency edges for the build target, without procedural macros
//! (they run in the compiler and are not linked), build dependencies or dev-dependencies, as
//! `cargo tree -e normal,no-proc-macro --target <host>` resolves them (features and platform
//! as in `cargo build -p de-actuator`); and the Rust standard library of the toolchain, which
//! is linked statically. Each crate carries its license expression, repository, package URL
//! and the SHA-256 of its `.crate` file from `Cargo.lock`. A dependency from anywhere but
//! crates.io is refused. The document holds no time stamp and no random serial number, so
//! the same sources give the same bytes.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// One crate of the binary.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Crate {
    name: String,
    version: String,
    license: String,
    repository: String,
}

impl Crate {
    fn bom_ref(&self) -> String {
        format!("pkg:cargo/{}@{}", self.name, self.version)
    }
}

/// The resolved graph: the root crate, the linked crates and who depends on whom.
#[derive(Debug)]
struct Graph {
    root: Crate,
    crates: BTreeSet<Crate>,
    edges: BTreeMap<String, BTreeSet<String>>,
}

/// Parses `cargo tree --prefix depth --format '{p}|{l}|{r}'`. Lines look like
/// `2nalgebra v0.35.0|Apache-2.0|https://github.com/dimforge/nalgebra`, with ` (*)` appended
/// where a crate's dependencies were shown before. A source in parentheses after the version
/// (a path, a git URL, another registry) is refused below the root.
fn parse_tree(out: &str) -> Result<Graph, String> {
    let mut stack: Vec<String> = vec![];
    let mut root = None;
    let mut crates = BTreeSet::new();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in out.lines().filter(|l| !l.trim().is_empty()) {
        let digits = line.chars().take_while(char::is_ascii_digit).count();
        let depth: usize = line[..digits]
            .parse()
            .map_err(|_| format!("cargo tree line without a depth: {line}"))?;
        let body = line[digits..].trim_end();
        let body = body.strip_suffix(" (*)").unwrap_or(body);
        let mut fields = body.splitn(3, '|');
        let (p, license, repository) = (
            fields.next().unwrap_or_default(),
            fields.next().unwrap_or_default(),
            fields.next().unwrap_or_default(),
        );
        let mut words = p.splitn(3, ' ');
        let name = words.next().unwrap_or_default().to_string();
        let version = words
            .next()
            .and_then(|v| v.strip_prefix('v'))
            .ok_or_else(|| format!("cargo tree line without a version: {line}"))?
            .to_string();
        if let (Some(source), true) = (words.next(), depth > 0) {
            return Err(format!(
                "{name} {version} comes from {source}, not from crates.io: the SBOM (and cargo deny) accept crates.io only"
            ));
        }
        let c = Crate {
            name,
            version,
            // Cargo's old `A/B` license syntax means `A OR B` in SPDX.
            license: license.replace('/', " OR "),
            repository: repository.to_string(),
        };
        stack.truncate(depth);
        if let Some(parent) = stack.last() {
            edges.entry(parent.clone()).or_default().insert(c.bom_ref());
        }
        stack.push(c.bom_ref());
        if depth == 0 {
            if root.is_some() {
                return Err("cargo tree printed two roots".into());
            }
            root = Some(c);
        } else {
            crates.insert(c);
        }
    }
    let root = root.ok_or("cargo tree printed nothing")?;
    Ok(Graph {
        root,
        crates,
        edges,
    })
}

/// The `checksum` of each crates.io package in `Cargo.lock` (the SHA-256 of its `.crate`
/// file), by (name, version).
fn lock_checksums(lock: &str) -> BTreeMap<(String, String), String> {
    let mut out = BTreeMap::new();
    for block in lock.split("[[package]]").skip(1) {
        let field = |key: &str| {
            block.lines().find_map(|l| {
                l.strip_prefix(key)
                    .and_then(|r| r.trim().strip_prefix('='))
                    .map(|v| v.trim().trim_matches('"').to_string())
            })
        };
        if let (Some(n), Some(v), Some(c)) = (field("name "), field("version "), field("checksum "))
        {
            out.insert((n, v), c);
        }
    }
    out
}

/// A JSON string literal.
fn js(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for ch in s.chars() {
        match ch {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\r' => o.push_str("\\r"),
            '\t' => o.push_str("\\t"),
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// The CycloneDX document of a graph, `rustc` the toolchain's version (`1.95.0`), `target` the
/// build target and `binary` the library's path inside the FMU.
fn document(
    g: &Graph,
    checksums: &BTreeMap<(String, String), String>,
    rustc: &str,
    target: &str,
    binary: &str,
) -> Result<String, String> {
    let std_ref = format!("rust-std@{rustc}");
    let mut comps = vec![];
    for c in &g.crates {
        let sha = checksums
            .get(&(c.name.clone(), c.version.clone()))
            .ok_or_else(|| format!("{} {} has no checksum in Cargo.lock", c.name, c.version))?;
        let mut refs = vec![format!(
            "{{\"type\": \"distribution\", \"url\": {}}}",
            js(&format!(
                "https://crates.io/api/v1/crates/{}/{}/download",
                c.name, c.version
            ))
        )];
        if !c.repository.is_empty() {
            refs.push(format!(
                "{{\"type\": \"vcs\", \"url\": {}}}",
                js(&c.repository)
            ));
        }
        comps.push(format!(
            "    {{\n      \"type\": \"library\",\n      \"bom-ref\": {r},\n      \"name\": {n},\n      \"version\": {v},\n      \"scope\": \"required\",\n      \"licenses\": [{{\"expression\": {l}}}],\n      \"purl\": {r},\n      \"hashes\": [{{\"alg\": \"SHA-256\", \"content\": {h}}}],\n      \"externalReferences\": [{x}]\n    }}",
            r = js(&c.bom_ref()),
            n = js(&c.name),
            v = js(&c.version),
            l = js(&c.license),
            h = js(sha),
            x = refs.join(", "),
        ));
    }
    comps.push(format!(
        "    {{\n      \"type\": \"library\",\n      \"bom-ref\": {r},\n      \"name\": \"rust-std\",\n      \"version\": {v},\n      \"description\": \"the Rust standard library (std, core, alloc) of the toolchain, linked statically\",\n      \"scope\": \"required\",\n      \"licenses\": [{{\"expression\": \"MIT OR Apache-2.0\"}}],\n      \"externalReferences\": [{{\"type\": \"vcs\", \"url\": \"https://github.com/rust-lang/rust\"}}]\n    }}",
        r = js(&std_ref),
        v = js(rustc),
    ));
    let root_ref = g.root.bom_ref();
    let mut deps = vec![];
    let mut all: Vec<String> = g.crates.iter().map(Crate::bom_ref).collect();
    all.insert(0, root_ref.clone());
    for r in &all {
        let mut on: Vec<String> = g
            .edges
            .get(r)
            .map(|s| s.iter().cloned().collect())
            .unwrap_or_default();
        if *r == root_ref {
            on.push(std_ref.clone());
        }
        let on: Vec<String> = on.iter().map(|x| js(x)).collect();
        deps.push(format!(
            "    {{\"ref\": {}, \"dependsOn\": [{}]}}",
            js(r),
            on.join(", ")
        ));
    }
    deps.push(format!(
        "    {{\"ref\": {}, \"dependsOn\": []}}",
        js(&std_ref)
    ));
    Ok(format!(
        "{{\n  \"bomFormat\": \"CycloneDX\",\n  \"specVersion\": \"1.5\",\n  \"version\": 1,\n  \"metadata\": {{\n    \"tools\": {{\"components\": [{{\"type\": \"application\", \"name\": \"de-actuator-build\", \"version\": {tv}, \"description\": \"cargo fmu, the packager of the FMU\"}}]}},\n    \"component\": {{\n      \"type\": \"library\",\n      \"bom-ref\": {rr},\n      \"name\": {rn},\n      \"version\": {rv},\n      \"description\": \"the FMU's shared library\",\n      \"licenses\": [{{\"expression\": {rl}}}],\n      \"properties\": [\n        {{\"name\": \"de-actuator:binary\", \"value\": {b}}},\n        {{\"name\": \"de-actuator:rust-target\", \"value\": {t}}},\n        {{\"name\": \"de-actuator:rustc\", \"value\": {rc}}}\n      ]\n    }}\n  }},\n  \"components\": [\n{c}\n  ],\n  \"dependencies\": [\n{d}\n  ]\n}}\n",
        tv = js(env!("CARGO_PKG_VERSION")),
        rr = js(&root_ref),
        rn = js(&g.root.name),
        rv = js(&g.root.version),
        rl = js(&g.root.license),
        b = js(binary),
        t = js(target),
        rc = js(rustc),
        c = comps.join(",\n"),
        d = deps.join(",\n"),
    ))
}

fn run(cmd: &mut Command) -> Result<String, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8(out.stdout).map_err(|e| e.to_string())
}

/// What every SBOM of one build is made of, read once: the crate graph, the checksums of
/// `Cargo.lock` and the toolchain. Each FMU carries the same library under its own path, so
/// each gets its own document from these ([`Sources::cyclonedx`]).
pub struct Sources {
    graph: Graph,
    checksums: BTreeMap<(String, String), String>,
    release: String,
    host: String,
}

impl Sources {
    /// The sources of the FMU crate's library as built in `root`.
    pub fn of(root: &Path) -> Result<Self, String> {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let vv = run(Command::new(&rustc).arg("-vV"))?;
        let field = |k: &str| {
            vv.lines()
                .find_map(|l| l.strip_prefix(k))
                .map(|v| v.trim().to_string())
                .ok_or_else(|| format!("`rustc -vV` prints no {k}"))
        };
        let (host, release) = (field("host:")?, field("release:")?);
        let tree = run(Command::new(&cargo).current_dir(root).args([
            "tree",
            "--quiet",
            "-p",
            "de-actuator",
            "-e",
            "normal,no-proc-macro",
            "--target",
            &host,
            "--prefix",
            "depth",
            "--format",
            "{p}|{l}|{r}",
        ]))?;
        let graph = parse_tree(&tree)?;
        let lock = std::fs::read_to_string(root.join("Cargo.lock"))
            .map_err(|e| format!("Cargo.lock: {e}"))?;
        Ok(Sources {
            graph,
            checksums: lock_checksums(&lock),
            release,
            host,
        })
    }

    /// The SBOM of the library at `binary` inside its FMU.
    pub fn cyclonedx(&self, binary: &str) -> Result<String, String> {
        document(
            &self.graph,
            &self.checksums,
            &self.release,
            &self.host,
            binary,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TREE: &str = "0de-actuator v0.1.0 (/somewhere)|MIT|\n\
        1libc v0.2.191|MIT OR Apache-2.0|https://github.com/rust-lang/libc\n\
        1nalgebra v0.35.0|Apache-2.0|https://github.com/dimforge/nalgebra\n\
        2matrixmultiply v0.3.11|MIT/Apache-2.0|https://github.com/bluss/matrixmultiply/\n\
        3rawpointer v0.2.1|MIT/Apache-2.0|https://github.com/bluss/rawpointer/\n\
        2num-traits v0.2.19|MIT OR Apache-2.0|https://github.com/rust-num/num-traits\n\
        1postcard v1.2.0|MIT OR Apache-2.0|https://github.com/jamesmunns/postcard\n\
        2num-traits v0.2.19|MIT OR Apache-2.0|https://github.com/rust-num/num-traits (*)\n";

    #[test]
    fn the_tree_becomes_crates_and_edges() {
        let g = parse_tree(TREE).unwrap();
        assert_eq!(g.root.name, "de-actuator");
        let names: Vec<_> = g.crates.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "libc",
                "matrixmultiply",
                "nalgebra",
                "num-traits",
                "postcard",
                "rawpointer"
            ]
        );
        let mm = g
            .crates
            .iter()
            .find(|c| c.name == "matrixmultiply")
            .unwrap();
        assert_eq!(mm.license, "MIT OR Apache-2.0");
        let on = |r: &str| g.edges[r].iter().cloned().collect::<Vec<_>>();
        assert_eq!(
            on("pkg:cargo/de-actuator@0.1.0"),
            [
                "pkg:cargo/libc@0.2.191",
                "pkg:cargo/nalgebra@0.35.0",
                "pkg:cargo/postcard@1.2.0"
            ]
        );
        assert_eq!(
            on("pkg:cargo/postcard@1.2.0"),
            ["pkg:cargo/num-traits@0.2.19"]
        );
        assert_eq!(
            on("pkg:cargo/matrixmultiply@0.3.11"),
            ["pkg:cargo/rawpointer@0.2.1"]
        );
    }

    #[test]
    fn a_crate_from_elsewhere_is_refused() {
        let t = "0de-actuator v0.1.0 (/x)|MIT|\n1evil v1.0.0 (https://example.org/evil#abc)|MIT|\n";
        assert!(parse_tree(t).unwrap_err().contains("not from crates.io"));
    }

    #[test]
    fn checksums_come_from_the_lock_file() {
        let lock = "version = 4\n\n[[package]]\nname = \"libc\"\nversion = \"0.2.191\"\nsource = \"registry+https://github.com/rust-lang/crates.io-index\"\nchecksum = \"abc\"\n\n[[package]]\nname = \"de-actuator\"\nversion = \"0.1.0\"\n";
        let c = lock_checksums(lock);
        assert_eq!(c.len(), 1);
        assert_eq!(c[&("libc".into(), "0.2.191".into())], "abc");
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(js("a\"b\\c\n\u{1}"), "\"a\\\"b\\\\c\\n\\u0001\"");
    }
}
