//! The module import graph of `src`: every `crate::` path in the code (imports, paths in
//! expressions, `$crate::` in macros, and the crate-root macros a module calls, which belong
//! to the module that defines them) is an edge from the module that writes it to the
//! top-level module it names, and so is every `super::` chain that climbs to the crate root.
//! Comments and the contents of literals are not code and make no edge. A name for the crate
//! root (`use crate as x`), through which no path could be followed, is refused.
//!
//! The layers below, lowest first, are the architecture (the physics knows nothing of the
//! boundary; the faces sit on one scaffold and never on each other): an edge may only run
//! down to a strictly lower layer. That forbids every import running back up (from the
//! engine, model, control, sim or unit to a face or a writer; from one face to another) and,
//! since the layers are ordered, every cycle; the cycle check below names a cycle as such.
//!
//! `cargo test --test import_graph -- --nocapture` prints the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules of `src`, by layer, lowest first. A module may import only from a
/// strictly lower layer.
const LAYERS: &[&[&str]] = &[
    // Helpers without a model: elementary functions, log categories, C strings and arrays.
    &["math", "log", "ffi"],
    // The physics, the sampled control, one run.
    &["model"],
    &["control"],
    &["sim"],
    // The variable table and the FMI-neutral core.
    &["variables"],
    &["engine", "variables3"],
    // The second model (DEController) over the same core.
    &["controller_fmu"],
    // What an instance runs; FMU states, owned by no face.
    &["unit", "fmu_state"],
    // The modelDescription writer.
    &["model_description"],
    // The boundary every face runs on.
    &["face"],
    // The faces.
    &["fmi2", "fmi3"],
    // The FMU's documentation page, written from the table and the writer.
    &["documentation"],
];

/// One source file: its top-level module, its depth below `src` (1 for `src/unit.rs` and
/// `src/engine/mod.rs`, 2 for `src/engine/model.rs`) and its text.
type Source = (String, usize, String);

/// The edges (from, to) of a tree of sources, with their count; macros exported at the crate
/// root count as the module that defines them.
fn edges(sources: &[Source], modules: &BTreeSet<String>) -> BTreeMap<(String, String), usize> {
    let code: Vec<(String, usize, String)> = sources
        .iter()
        .map(|(m, depth, text)| (m.clone(), *depth, strip_comments(text)))
        .collect();
    let mut macros = BTreeMap::new();
    for (m, _, text) in &code {
        let mut exported = false;
        for line in text.lines() {
            let line = line.trim();
            if line.starts_with("#[macro_export]") {
                exported = true;
            } else if let Some(rest) = line.strip_prefix("macro_rules!") {
                if exported {
                    macros.insert(ident(rest.trim_start()).to_string(), m.clone());
                }
                exported = false;
            }
        }
    }
    let mut out = BTreeMap::new();
    for (from, depth, text) in &code {
        for to in crate_paths(text)
            .into_iter()
            .chain(root_paths(text, *depth))
        {
            let target = if modules.contains(&to) {
                Some(to)
            } else {
                macros.get(&to).cloned()
            };
            if let Some(to) = target.filter(|t| t != from) {
                *out.entry((from.clone(), to)).or_insert(0) += 1;
            }
        }
    }
    out
}

/// The code of `text`: comments (`//` and nested `/* */`) removed, and the contents of string,
/// raw string and char literals blanked, so that neither makes an edge; line breaks are kept.
fn strip_comments(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let ident_before = |i: usize| i > 0 && (c[i - 1].is_ascii_alphanumeric() || c[i - 1] == '_');
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c[i] == 'r' && !ident_before(i) && matches!(next, Some('"') | Some('#')) {
            // A raw string r"..." or r#"..."#: up to the quote and as many hashes.
            let mut j = i + 1;
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            i = j + 1;
            while i < c.len() && !(c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#')))
            {
                if c[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1 + hashes;
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\n' {
                    out.push('\n');
                }
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && next == Some('\\') {
            // An escaped char literal ('\'', '\\', '\n', '\u{..}'): up to its closing quote.
            i += 2;
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            i += 3; // a plain char literal such as '"'
            out.push_str("' '");
        } else {
            out.push(c[i]); // code, a lifetime's quote included
            i += 1;
        }
    }
    out
}

/// The leading identifier of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The first segment of every `crate::` path of `text`, groups (`crate::{a, b::c}`) opened.
fn crate_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().next_back();
        rest = &rest[at + "crate::".len()..];
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue; // a longer name ending in "crate"
        }
        let tail = rest.trim_start();
        if let Some(group) = tail.strip_prefix('{') {
            let mut depth = 0;
            let mut item_start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && !c.is_whitespace() => {
                        out.push(ident(&group[i..]).to_string());
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.push(ident(tail).to_string());
        }
    }
    out
}

/// The first segment after every `super::` chain of `text` that climbs to the crate root
/// from a file at `depth` (`super::super::fmi2` in `src/engine/model.rs`). A chain written
/// in an inline module (`mod tests`) climbs one module less than counted here, which can only
/// add an edge, never hide one.
fn root_paths(text: &str, depth: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("super::") {
        let before = rest[..at].chars().next_back();
        let mut tail = &rest[at..];
        let mut climbs = 0;
        while let Some(t) = tail.strip_prefix("super::") {
            climbs += 1;
            tail = t.trim_start();
        }
        rest = tail;
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') || climbs < depth {
            continue;
        }
        out.push(ident(tail).to_string());
    }
    out
}

/// Where a source names the crate root by another name (`use crate as x`, `crate::{self as
/// x}`, `extern crate self as x`), through which no path could be followed.
fn crate_aliases(sources: &[Source]) -> Vec<String> {
    let mut out = Vec::new();
    for (m, _, text) in sources {
        let code: String = strip_comments(text)
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        for alias in [
            "crate as ",
            "crate::{self as ",
            "crate::{ self as ",
            "crate self as ",
        ] {
            if code.contains(alias) {
                out.push(format!(
                    "{m} names the crate root by another name (`{}`)",
                    alias.trim()
                ));
            }
        }
    }
    out
}

/// The cycles of the graph: each set of two or more modules that reach one another (a
/// strongly connected component), as a sorted list.
fn cycles(edges: &BTreeMap<(String, String), usize>) -> Vec<Vec<String>> {
    let mut next: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (from, to) in edges.keys() {
        next.entry(from).or_default().insert(to);
        next.entry(to).or_default();
    }
    let reach = |m: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![m];
        while let Some(x) = stack.pop() {
            for &n in &next[x] {
                if seen.insert(n) {
                    stack.push(n);
                }
            }
        }
        seen
    };
    let reached: BTreeMap<&str, BTreeSet<&str>> = next.keys().map(|&m| (m, reach(m))).collect();
    let mut out = BTreeSet::new();
    for (&m, r) in &reached {
        let scc: Vec<String> = r
            .iter()
            .filter(|&&n| n != m && reached[n].contains(m))
            .chain(std::iter::once(&m))
            .map(|s| s.to_string())
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        if scc.len() > 1 {
            out.insert(scc);
        }
    }
    out.into_iter().collect()
}

/// The layer of each module.
fn layer_of() -> BTreeMap<&'static str, usize> {
    let mut out = BTreeMap::new();
    for (i, layer) in LAYERS.iter().enumerate() {
        for &m in *layer {
            out.insert(m, i);
        }
    }
    out
}

/// What is wrong with a graph: edges that do not run down, a cycle, modules of no layer.
fn problems(edges: &BTreeMap<(String, String), usize>, modules: &BTreeSet<String>) -> Vec<String> {
    let layer = layer_of();
    let mut out = Vec::new();
    for m in modules {
        if !layer.contains_key(m.as_str()) {
            out.push(format!("module {m} is in no layer of LAYERS"));
        }
    }
    for ((from, to), n) in edges {
        if let (Some(&a), Some(&b)) = (layer.get(from.as_str()), layer.get(to.as_str())) {
            if b >= a {
                out.push(format!(
                    "{from} -> {to} ({n} path(s)) runs {} (layer {a} to layer {b})",
                    if b == a { "sideways" } else { "back up" }
                ));
            }
        }
    }
    for c in cycles(edges) {
        out.push(format!("cycle: {} reach one another", c.join(", ")));
    }
    out
}

/// The sources of `src`: (top-level module, text) for every .rs file but lib.rs.
fn sources() -> (Vec<Source>, BTreeSet<String>) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    let mut modules = BTreeSet::new();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("src is readable") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(&src).expect("below src");
            let first = rel.components().next().expect("a component");
            let module = Path::new(first.as_os_str())
                .file_stem()
                .expect("a name")
                .to_string_lossy()
                .into_owned();
            if module == "lib" {
                continue;
            }
            modules.insert(module.clone());
            let parts = rel.components().count();
            let depth = if path.file_name().is_some_and(|n| n == "mod.rs") {
                parts - 1
            } else {
                parts
            };
            out.push((
                module,
                depth,
                std::fs::read_to_string(&path).expect("utf-8 source"),
            ));
        }
    }
    out.sort();
    (out, modules)
}

#[test]
fn imports_run_down_the_layers_and_never_in_a_cycle() {
    let (sources, modules) = sources();
    let graph = edges(&sources, &modules);
    println!("import graph of src (from -> to: number of crate:: paths):");
    for ((from, to), n) in &graph {
        println!("  {from} -> {to}: {n}");
    }
    let mut found = problems(&graph, &modules);
    found.extend(crate_aliases(&sources));
    assert!(found.is_empty(), "{}", found.join("\n"));
    // The graph is read at all: the faces import the scaffold.
    assert!(graph.contains_key(&("fmi2".to_string(), "face".to_string())));
}

/// The checker itself: a planted back-import, a sideways import between the faces, a cycle,
/// grouped and `$crate::` paths, macros and comments.
#[test]
fn the_checker_finds_back_imports_and_cycles() {
    let modules: BTreeSet<String> = ["engine", "unit", "face", "fmi2", "fmi3", "model"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let src = |m: &str, t: &str| (m.to_string(), 1, t.to_string());
    let clean = vec![
        src(
            "engine",
            "use crate::model::X;\n/// [`crate::unit::Unit`]\n",
        ),
        src(
            "face",
            "#[macro_export]\nmacro_rules! instance_fn { () => { $crate::unit::Unit } }\n",
        ),
        src("fmi2", "use crate::{instance_fn, engine::{a, b}};\n"),
        src("fmi3", "let s = \"// not a comment\"; crate::face::x();\n"),
    ];
    let g = edges(&clean, &modules);
    let want: BTreeSet<(String, String)> = [
        ("engine", "model"),
        ("face", "unit"),
        ("fmi2", "face"),
        ("fmi2", "engine"),
        ("fmi3", "face"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(g.keys().cloned().collect::<BTreeSet<_>>(), want);
    assert!(
        problems(&g, &modules).is_empty(),
        "{:?}",
        problems(&g, &modules)
    );

    let mut planted = clean.clone();
    planted.push(src("engine", "fn f() { crate::face::boundary::x() }\n"));
    let p = problems(&edges(&planted, &modules), &modules);
    assert!(p.iter().any(|s| s.starts_with("engine -> face")), "{p:?}");

    let mut sideways = clean.clone();
    sideways.push(src("fmi3", "use crate::fmi2::fmu_state::Handles;\n"));
    let p = problems(&edges(&sideways, &modules), &modules);
    assert!(
        p.iter()
            .any(|s| s.contains("fmi3 -> fmi2") && s.contains("sideways")),
        "{p:?}"
    );

    // Paths that climb with super:: to the root; comments, strings and char literals that
    // hide nothing: each must be seen.
    for (depth, text) in [
        (2, "use super::super::fmi2::exports::X;\n"),
        (
            1,
            "let q = '\"'; let u = \"a//b\"; crate::face::boundary::x();\n",
        ),
        (
            1,
            "let q = '\\''; /* crate::model */ let u = r#\"x\"#; crate::face::x();\n",
        ),
        (
            1,
            "/* outer /* inner */ still a comment */ crate::fmi3::x();\n",
        ),
    ] {
        let mut hidden = clean.clone();
        hidden.push(("engine".to_string(), depth, text.to_string()));
        let p = problems(&edges(&hidden, &modules), &modules);
        assert!(
            p.iter().any(|s| s.starts_with("engine -> f")),
            "{text}: {p:?}"
        );
    }
    // A super:: that stays inside its module, and crate:: in a comment or a string, make none.
    let mut inside = clean.clone();
    inside.push((
        "engine".to_string(),
        2,
        "use super::face::X; // crate::face\n/* crate::fmi2 */ let s = \"crate::fmi3\";\n"
            .to_string(),
    ));
    assert_eq!(edges(&inside, &modules).keys().count(), want.len());
    // The crate root by another name is refused.
    for text in [
        "use crate as root;",
        "use crate::{self as root, model};",
        "extern crate self as r;",
    ] {
        let aliased = vec![src("engine", text)];
        assert_eq!(crate_aliases(&aliased).len(), 1, "{text}");
    }
    assert!(crate_aliases(&clean).is_empty());

    let mut cyclic = clean;
    cyclic.push(src("model", "use crate::engine::Y;\n"));
    let p = problems(&edges(&cyclic, &modules), &modules);
    assert!(p.iter().any(|s| s.starts_with("cycle: ")), "{p:?}");

    let mut unplaced = modules.clone();
    unplaced.insert("newface".to_string());
    let p = problems(&BTreeMap::new(), &unplaced);
    assert_eq!(p, ["module newface is in no layer of LAYERS"]);
}
