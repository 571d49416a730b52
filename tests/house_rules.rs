//! The house rules of ARCHITECTURE.md that a machine can check: no source file of a crate's
//! `src/` is longer than [`MAX_LINES`], and no two modules of a crate import each other,
//! directly or through a chain (a module using its own parent or children does not count).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Longest source file allowed, unit tests included.
const MAX_LINES: usize = 600;

/// A module path, as its segments (empty for the crate root).
type Module = Vec<String>;
/// Each module's edges to the other modules it names.
type Graph = BTreeMap<Module, BTreeSet<Module>>;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every crate of the workspace: (its folder name, its `src/`).
fn crates() -> Vec<(String, PathBuf)> {
    let mut out = vec![(".".to_string(), repo().join("src"))];
    for e in std::fs::read_dir(repo()).unwrap().flatten() {
        let dir = e.path();
        if dir.join("Cargo.toml").is_file() && dir.join("src").is_dir() {
            out.push((e.file_name().to_string_lossy().into_owned(), dir.join("src")));
        }
    }
    out.sort();
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A file's module path inside its crate (`launcher::run` for `src/launcher/run.rs`, empty for
/// the crate root); `None` for the separate binaries of `src/bin/`.
fn module_of(src: &Path, file: &Path) -> Option<Vec<String>> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    if parts.first().is_some_and(|p| p == "bin") {
        return None;
    }
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    Some(parts)
}

/// The text without its unit tests (a trailing `#[cfg(test)] mod tests`) and comments.
fn code_of(text: &str) -> String {
    let body = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    body.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn ident_at(s: &str) -> &str {
    let end = s.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(s.len());
    &s[..end]
}

/// Every path the code names from `crate::`, `super::` or `self::`, as segments (a `use` group
/// `super::{a, b::c}` gives `super::a` and `super::b`).
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(i) = code[from..].find(start).map(|i| i + from) {
            from = i + start.len();
            if i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_' || bytes[i - 1] == b':') {
                continue;
            }
            let mut segs = vec![start.trim_end_matches("::").to_string()];
            let mut rest = &code[i + start.len()..];
            loop {
                if let Some(group) = rest.strip_prefix('{') {
                    let mut depth = 0;
                    let mut item = true;
                    for (k, c) in group.char_indices() {
                        match c {
                            '{' => depth += 1,
                            '}' if depth == 0 => break,
                            '}' => depth -= 1,
                            ',' if depth == 0 => item = true,
                            c if item && (c.is_alphanumeric() || c == '_') => {
                                item = false;
                                let mut p = segs.clone();
                                p.push(ident_at(&group[k..]).to_string());
                                out.push(p);
                            }
                            _ => {}
                        }
                    }
                    segs.clear();
                    break;
                }
                let id = ident_at(rest);
                if id.is_empty() {
                    break;
                }
                segs.push(id.to_string());
                rest = &rest[id.len()..];
                match rest.strip_prefix("::") {
                    Some(r) => rest = r,
                    None => break,
                }
            }
            if segs.len() > 1 {
                out.push(segs);
            }
        }
    }
    out
}

/// The module a path names, from module `at`: the longest known module its segments reach.
fn resolve(at: &[String], path: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    let (mut base, mut rest) = (at.to_vec(), path);
    match rest[0].as_str() {
        "crate" => {
            base.clear();
            rest = &rest[1..];
        }
        "self" => rest = &rest[1..],
        _ => {
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
        }
    }
    (1..=rest.len()).rev().find_map(|k| {
        let mut m = base.clone();
        m.extend_from_slice(&rest[..k]);
        modules.contains(&m).then_some(m)
    })
}

fn name(m: &[String]) -> String {
    if m.is_empty() { "(root)".into() } else { m.join("::") }
}

/// A cycle of the graph, as module names, if it has one.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit(
        m: &Module,
        graph: &Graph,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<String>> {
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for t in &graph[m] {
            match state.get(t) {
                Some(1) => {
                    let i = stack.iter().position(|s| s == t).unwrap();
                    let mut c: Vec<String> = stack[i..].iter().map(|s| name(s)).collect();
                    c.push(name(t));
                    return Some(c);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(t, graph, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if !state.contains_key(m)
            && let Some(c) = visit(m, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// Each crate's module graph: an edge from a module to every other module it names, leaving
/// out its own ancestors and descendants.
fn module_graphs() -> Vec<(String, Graph)> {
    crates()
        .into_iter()
        .map(|(krate, src)| {
            let mut files = Vec::new();
            rust_files(&src, &mut files);
            let files: Vec<(Vec<String>, PathBuf)> = files
                .into_iter()
                .filter_map(|f| module_of(&src, &f).map(|m| (m, f)))
                .collect();
            let modules: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
            let mut graph = BTreeMap::new();
            for (m, f) in &files {
                let code = code_of(&std::fs::read_to_string(f).unwrap());
                let edges: BTreeSet<Vec<String>> = paths_in(&code)
                    .iter()
                    .filter_map(|p| resolve(m, p, &modules))
                    .filter(|t| !t.starts_with(m) && !m.starts_with(t))
                    .collect();
                graph.insert(m.clone(), edges);
            }
            (krate, graph)
        })
        .collect()
}

#[test]
fn no_source_file_is_longer_than_the_limit() {
    let mut long = Vec::new();
    for (_, src) in crates() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for f in files {
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            if n > MAX_LINES {
                long.push(format!("{} ({n} lines)", f.strip_prefix(repo()).unwrap().display()));
            }
        }
    }
    assert!(
        long.is_empty(),
        "split by responsibility (ARCHITECTURE.md): {}",
        long.join(", ")
    );
}

#[test]
fn no_two_modules_of_a_crate_import_each_other() {
    let graphs = module_graphs();
    assert!(graphs.len() >= 7, "{} crates found", graphs.len());
    let mut cycles = Vec::new();
    for (krate, graph) in &graphs {
        if let Some(c) = find_cycle(graph) {
            cycles.push(format!("{krate}: {}", c.join(" -> ")));
        }
    }
    assert!(cycles.is_empty(), "module cycles: {}", cycles.join("; "));
}

#[test]
fn the_checker_sees_imports_and_cycles() {
    // The rules would pass vacuously if the paths were not read: the launcher's run module
    // must be seen to use its supervisor, and a made-up pair that import each other must be a
    // cycle.
    let graphs = module_graphs();
    let root = &graphs.iter().find(|(k, _)| k == ".").unwrap().1;
    let m = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    assert!(
        root[&m("launcher::run")].contains(&m("launcher::supervisor")),
        "{root:?}"
    );
    let modules: BTreeSet<Vec<String>> = [m("a"), m("b"), m("b::c")].into_iter().collect();
    let p = paths_in("use super::{b::c::X, a};\nfn f() { crate::a::g(); }");
    for want in ["super::b", "super::a", "crate::a::g"] {
        assert!(p.contains(&m(want)), "{want} in {p:?}");
    }
    assert_eq!(resolve(&m("b"), &m("crate::b::c::X"), &modules), Some(m("b::c")));
    assert_eq!(resolve(&m("b::c"), &m("super::super::a::g"), &modules), Some(m("a")));
    let mut g = BTreeMap::new();
    g.insert(m("a"), [m("b")].into_iter().collect::<BTreeSet<_>>());
    g.insert(m("b"), BTreeSet::new());
    assert_eq!(find_cycle(&g), None);
    g.get_mut(&m("b")).unwrap().insert(m("a"));
    assert_eq!(find_cycle(&g), Some(vec!["a".into(), "b".into(), "a".into()]));
}
