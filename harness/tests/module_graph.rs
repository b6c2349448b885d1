//! No module imports one that imports it back (ARCHITECTURE.md, "Layers"),
//! and no source file is over 900 lines.
//!
//! The graph is read from the sources of both crates: each file is a
//! module, and it depends on every module that a `crate::…`, `super::…`
//! or `self::…` path in its code names (comments and `#[cfg(test)]`
//! modules left out, and test files such as `tests.rs`; a module and its
//! own ancestors or descendants are one module's inside, not an
//! edge). The test fails naming every cycle, as strongly connected
//! components.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module's path inside its crate (`runner::execute`; the root is "").
type Module = String;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn module_of(src: &Path, file: &Path) -> Option<Module> {
    let rel = file.strip_prefix(src).ok()?.with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|l| l == "tests") {
        return None; // a module of tests, which may use anything
    }
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    if parts == ["lib"] || parts == ["main"] {
        parts.clear();
    }
    Some(parts.join("::"))
}

/// The code of a file without its comments and its inline test modules.
fn code(text: &str) -> String {
    let cut = text.find("#[cfg(test)]\nmod ").unwrap_or(text.len());
    text[..cut]
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The `::`-separated paths that start right after `prefix` (`crate::`,
/// `super::`, `self::`), braces opened: `a::b::{c, d::e}` gives `a::b::c`
/// and `a::b::d::e`.
fn paths_after(code: &str, prefix: &str) -> Vec<(usize, String)> {
    let mut out = vec![];
    let mut at = 0;
    while let Some(i) = code[at..].find(prefix) {
        let start = at + i;
        at = start + prefix.len();
        if start > 0 && code[..start].ends_with(|c: char| is_ident(c) || c == ':') {
            continue; // `super::super::x` is read from its first `super::`
        }
        let mut supers = 0;
        let mut rest = &code[at..];
        while prefix == "super::" && rest.starts_with("super::") {
            supers += 1;
            rest = &rest["super::".len()..];
        }
        expand(rest, String::new(), &mut |p| out.push((supers, p)));
    }
    out
}

fn expand(rest: &str, base: String, emit: &mut dyn FnMut(String)) {
    let ident: String = rest.chars().take_while(|&c| is_ident(c)).collect();
    if ident.is_empty() {
        if let Some(inner) = rest.strip_prefix('{') {
            let mut depth = 0;
            let mut item = String::new();
            for c in inner.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        expand(item.trim(), base.clone(), emit);
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
            expand(item.trim(), base, emit);
        }
        return;
    }
    let path = if base.is_empty() {
        ident.clone()
    } else {
        format!("{base}::{ident}")
    };
    let after = &rest[ident.len()..];
    match after.strip_prefix("::") {
        Some(more) => {
            emit(path.clone());
            expand(more, path, emit);
        }
        None => emit(path),
    }
}

/// The longest prefix of `path` that is a module.
fn resolve(path: &str, modules: &BTreeSet<Module>) -> Option<Module> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len())
        .rev()
        .map(|k| parts[..k].join("::"))
        .find(|m| modules.contains(m))
}

fn related(a: &str, b: &str) -> bool {
    let inside = |outer: &str, inner: &str| {
        outer.is_empty() || inner == outer || inner.starts_with(&format!("{outer}::"))
    };
    inside(a, b) || inside(b, a)
}

fn graph(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = vec![];
    sources(src, &mut files);
    let modules: BTreeMap<Module, PathBuf> = files
        .iter()
        .filter_map(|f| module_of(src, f).map(|m| (m, f.clone())))
        .collect();
    let names: BTreeSet<Module> = modules.keys().cloned().collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, file) in &modules {
        let text = code(&std::fs::read_to_string(file).unwrap());
        let parent = |n: usize| {
            let mut parts: Vec<&str> = if m.is_empty() {
                vec![]
            } else {
                m.split("::").collect()
            };
            for _ in 0..=n {
                parts.pop();
            }
            parts.join("::")
        };
        let mut targets = vec![];
        for (_, p) in paths_after(&text, "crate::") {
            targets.push(p);
        }
        for (n, p) in paths_after(&text, "super::") {
            let base = parent(n);
            targets.push(if base.is_empty() {
                p
            } else {
                format!("{base}::{p}")
            });
        }
        for (_, p) in paths_after(&text, "self::") {
            targets.push(if m.is_empty() { p } else { format!("{m}::{p}") });
        }
        for t in targets {
            if let Some(to) = resolve(&t, &names) {
                if !related(m, &to) {
                    edges.entry(m.clone()).or_default().insert(to);
                }
            }
        }
    }
    edges
}

/// Strongly connected components of more than one module (Tarjan).
fn cycles(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    struct State<'a> {
        edges: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<Module>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on.insert(v);
        let edges = s.edges;
        for w in edges.get(v).into_iter().flatten() {
            if !s.index.contains_key(w.as_str()) {
                visit(s, w);
                let lw = s.low[w.as_str()];
                let lv = s.low[v];
                s.low.insert(v, lv.min(lw));
            } else if s.on.contains(w.as_str()) {
                let iw = s.index[w.as_str()];
                let lv = s.low[v];
                s.low.insert(v, lv.min(iw));
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = vec![];
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
                comp.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: vec![],
        on: BTreeSet::new(),
        out: vec![],
    };
    let nodes: BTreeSet<&str> = edges
        .iter()
        .flat_map(|(k, v)| std::iter::once(k.as_str()).chain(v.iter().map(String::as_str)))
        .collect();
    for v in nodes {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.out
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for krate in ["schema", "renderer", "harness"] {
        let edges = graph(&root.join(krate).join("src"));
        // Modules that import another: two in the small schema crate
        // (journal and records), many in the others.
        let least = if krate == "schema" { 2 } else { 6 };
        assert!(edges.len() >= least, "{krate}: the graph was not read");
        let found = cycles(&edges);
        assert!(
            found.is_empty(),
            "{krate}: modules that import each other: {found:#?}"
        );
    }
}

/// The reader finds what a file names, and the check finds a cycle.
#[test]
fn paths_are_read_and_a_cycle_is_found() {
    let text = "use crate::runner::{execute::Executor, header};\nuse super::super::x::Y;\n// crate::commented\nfn f() { crate::a::b(); }";
    let code = code(text);
    let mut crate_paths: Vec<String> = paths_after(&code, "crate::")
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    crate_paths.sort();
    assert_eq!(
        crate_paths,
        [
            "a",
            "a::b",
            "runner",
            "runner::execute",
            "runner::execute::Executor",
            "runner::header"
        ]
    );
    assert_eq!(
        paths_after(&code, "super::"),
        [(1, "x".into()), (1, "x::Y".into())]
    );
    let mut g: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    g.entry("c".into()).or_default().insert("d".into());
    assert_eq!(cycles(&g), [vec!["a".to_string(), "b".into(), "c".into()]]);
    assert!(related("runner", "runner::execute") && !related("runner::execute", "runner::header"));
}

/// Every source file stays small enough to read in one sitting: at most
/// 900 lines, inline tests included.
#[test]
fn no_source_file_is_over_900_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut long = vec![];
    for krate in ["schema", "renderer", "harness"] {
        let mut files = vec![];
        sources(&root.join(krate).join("src"), &mut files);
        for f in files {
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            if n > 900 {
                long.push(format!("{} ({n} lines)", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "files over 900 lines: {long:#?}");
}

/// The harness's layers, lowest first: each may use the ones before it,
/// never one after it (ARCHITECTURE.md, "Layers"). The leaves (`stats`,
/// `shell`, `error_text`, `signals`) sit below them all.
const LAYERS: [&str; 6] = ["results", "gate", "measure", "writers", "commands", "cli"];

#[test]
fn no_layer_uses_one_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut found = vec![];
    for (i, layer) in LAYERS.iter().enumerate() {
        let mut files = vec![];
        let dir = src.join(layer);
        if dir.is_dir() {
            sources(&dir, &mut files);
        } else {
            files.push(src.join(format!("{layer}.rs")));
        }
        assert!(!files.is_empty(), "{layer}: no sources read");
        for file in files {
            let text = code(&std::fs::read_to_string(&file).unwrap());
            for (_, path) in paths_after(&text, "crate::") {
                let top = path.split("::").next().unwrap_or_default();
                if LAYERS[i + 1..].contains(&top) {
                    found.push(format!("{} uses crate::{path}", file.display()));
                }
            }
        }
    }
    found.sort();
    found.dedup();
    assert!(found.is_empty(), "layers used from below: {found:#?}");
}
