//! The layout of `src/`: no import circle between the library's modules
//! (files), so that every module reads as a layer above the ones it uses.
//!
//! Every path a library file names (`use crate::…`, `use super::…`,
//! `crate::a::b` in code, nested `{…}` groups included; comments and doc
//! links left out) is resolved to the deepest module it reaches; a `mod.rs`
//! depends on what it re-exports (`pub use`), not on the modules it merely
//! declares. A use of an item that a parent re-exports counts as a use of
//! the parent, so reaching up through a re-export is a circle too.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module path, from the crate root: `["allocate", "general", "wrench_space"]`.
type Module = Vec<String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module of a library file (`src/a/b.rs` and `src/a/b/mod.rs` are `a::b`).
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// The code of a file without comments (line comments, doc comments),
/// string literals and its unit tests (a `#[cfg(test)]` module, at the end
/// of the file by this crate's convention, whose `super` is the file itself).
fn code(text: &str) -> String {
    let mut out = String::new();
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    for line in text.lines() {
        let mut in_str = false;
        let mut prev = ' ';
        let mut cleaned = String::new();
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if !in_str && c == '/' && chars.get(i + 1) == Some(&'/') {
                break;
            }
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str {
                cleaned.push(c);
            }
            prev = c;
            i += 1;
        }
        out.push_str(&cleaned);
        out.push('\n');
    }
    out
}

/// Every path starting at `crate::` or `super::` in `code`, with `use`
/// groups expanded: each as its segments.
fn paths(code: &str) -> Vec<(Vec<String>, bool)> {
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..bytes.len().min(i + 7)].iter().collect();
        let starts = (rest.starts_with("crate::") || rest.starts_with("super::"))
            && (i == 0
                || !(bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_' || bytes[i - 1] == ':'));
        if !starts {
            i += 1;
            continue;
        }
        // Is this path in a `pub use`?
        let line_start = code[..bytes[..i].iter().map(|c| c.len_utf8()).sum::<usize>()]
            .rfind('\n')
            .map_or(0, |k| k + 1);
        let byte_i: usize = bytes[..i].iter().map(|c| c.len_utf8()).sum();
        let public = code[line_start..byte_i].trim_start().starts_with("pub use")
            || code[line_start..byte_i]
                .trim_start()
                .starts_with("pub(crate) use");
        let (tree, next) = use_tree(&bytes, i);
        for p in tree {
            out.push((p, public));
        }
        i = next.max(i + 1);
    }
    out
}

/// Parses a path with optional `{…}` groups from `s[i..]`: every leaf path,
/// and where it ends.
fn use_tree(s: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix = Vec::new();
    loop {
        let start = i;
        while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
            i += 1;
        }
        if i > start {
            prefix.push(s[start..i].iter().collect::<String>());
        }
        if i + 1 < s.len() && s[i] == ':' && s[i + 1] == ':' {
            i += 2;
            if i < s.len() && s[i] == '{' {
                i += 1;
                let mut leaves = Vec::new();
                loop {
                    while i < s.len() && (s[i].is_whitespace() || s[i] == ',') {
                        i += 1;
                    }
                    if i >= s.len() || s[i] == '}' {
                        i += 1;
                        break;
                    }
                    let (sub, next) = use_tree(s, i);
                    for mut p in sub {
                        let mut full = prefix.clone();
                        full.append(&mut p);
                        leaves.push(full);
                    }
                    // Skip `as alias` and the like up to the next separator.
                    i = next;
                    while i < s.len() && s[i] != ',' && s[i] != '}' {
                        i += 1;
                    }
                }
                return (leaves, i);
            }
            continue;
        }
        return (vec![prefix], i);
    }
}

/// Every `use` path that starts at the module itself (`use child::x`,
/// `use self::x`, a mod.rs's re-exports), with whether it is public.
fn relative_uses(code: &str) -> Vec<(Vec<String>, bool)> {
    let mut out = Vec::new();
    for stmt in code.split(';') {
        let t = stmt.trim_start();
        let (public, rest) = if let Some(r) = t.strip_prefix("pub use ") {
            (true, r)
        } else if let Some(r) = t.strip_prefix("pub(crate) use ") {
            (true, r)
        } else if let Some(r) = t.strip_prefix("use ") {
            (false, r)
        } else {
            continue;
        };
        let chars: Vec<char> = rest.trim_start().chars().collect();
        let (tree, _) = use_tree(&chars, 0);
        for p in tree {
            if !matches!(p.first().map(String::as_str), Some("crate" | "super")) {
                out.push((p, public));
            }
        }
    }
    out
}

/// The deepest module of `known` that `path` (relative to `from`) names.
fn resolve(from: &Module, path: &[String], known: &BTreeSet<Module>) -> Option<Module> {
    let mut at: Module = Vec::new();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => rest = &path[1..],
        Some("super") => {
            at = from.clone();
            while rest.first().is_some_and(|s| s == "super") {
                at.pop();
                rest = &rest[1..];
            }
        }
        Some("self") => {
            at = from.clone();
            rest = &path[1..];
        }
        Some(first) => {
            // A child module, named from its parent.
            let mut child = from.clone();
            child.push(first.to_string());
            if !known.contains(&child) {
                return None;
            }
            at = from.clone();
        }
        None => return None,
    }
    for seg in rest {
        let mut next = at.clone();
        next.push(seg.clone());
        if known.contains(&next) {
            at = next;
        } else {
            break;
        }
    }
    Some(at)
}

#[test]
fn the_library_has_no_import_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    // The command line is the binary, above the library: not part of it.
    files.retain(|f| {
        let rel = f.strip_prefix(&src).unwrap();
        !(rel.starts_with("cli") || rel == Path::new("main.rs"))
    });
    let known: BTreeSet<Module> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for f in &files {
        let from = module_of(&src, f);
        // A child file's `super::` is its parent module; a mod.rs's is its
        // own parent, so a file `a/b.rs` refers up from `a::b`.
        let is_mod = f
            .file_name()
            .is_some_and(|n| n == "mod.rs" || n == "lib.rs");
        let text = code(&std::fs::read_to_string(f).unwrap());
        let mut found = paths(&text);
        found.extend(relative_uses(&text));
        for (path, public) in found {
            let Some(to) = resolve(&from, &path, &known) else {
                continue;
            };
            // A mod.rs's own children are declared, not used, unless re-exported.
            let own_child = to.len() > from.len() && to.starts_with(&from);
            if to == from || (is_mod && own_child && !public) {
                continue;
            }
            edges.entry(from.clone()).or_default().insert(to);
        }
    }
    // Depth-first search for a circle.
    fn visit(
        m: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        match state.get(m) {
            Some(2) => return None,
            Some(1) => {
                let k = stack.iter().position(|x| x == m).unwrap_or(0);
                let mut circle = stack[k..].to_vec();
                circle.push(m.clone());
                return Some(circle);
            }
            _ => {}
        }
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for n in edges.get(m).into_iter().flatten() {
            if let Some(c) = visit(n, edges, state, stack) {
                return Some(c);
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in &known {
        let mut stack = Vec::new();
        if let Some(circle) = visit(m, &edges, &mut state, &mut stack) {
            let names: Vec<String> = circle
                .iter()
                .map(|m| {
                    if m.is_empty() {
                        "crate".to_string()
                    } else {
                        m.join("::")
                    }
                })
                .collect();
            panic!("an import circle: {}", names.join(" -> "));
        }
    }
    // The check itself can fail: the edges it found are real ones.
    let reusable = vec!["allocate".to_string(), "reusable".to_string()];
    let dispatch = vec!["allocate".to_string(), "dispatch".to_string()];
    assert!(
        edges.get(&reusable).is_some_and(|e| e.contains(&dispatch)),
        "the scan missed reusable -> dispatch: {:?}",
        edges.get(&reusable)
    );
}
