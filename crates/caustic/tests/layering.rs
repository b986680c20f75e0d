//! The library's layering (issue 15, `../shared/STYLE.md`): a module imports only from the
//! layers below it, or from its own layer, and the top-level modules form no cycle.
//!
//! ```text
//! 0 math
//! 1 geometry, texture, image_io
//! 2 shape, bsdf, light, camera, film, medium, phase
//! 3 accel
//! 4 scene            (the world only)
//! 5 transport, spatial
//! 6 photon
//! 7 estimators       (integrator, progressive, estimator)
//! 8 render driver    (render, passes, driver)
//! 9 job / registry   (job, registry, config)
//! ```
//!
//! The check reads every file under `src/` with comments and string literals removed, and
//! sees `use crate::…` (also grouped: `use crate::{a::X, b}`), inline `crate::a::b` paths and
//! `super::` paths (resolved against the file's module). Code after `#[cfg(test)]` (the unit
//! tests at the end of a file) is not read. Edges inside one top-level module are not checked.
//!
//! [`KNOWN_VIOLATIONS`] lists edges against the layering that the code may still have (empty
//! since issue 15's restructuring): the check fails on any upward edge that is not listed, on
//! any cycle among the top-level modules that no listed edge closes, and on a listed edge that
//! no longer exists (so the list only shrinks).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LAYERS: &[(&str, u32)] = &[
    ("math", 0),
    ("geometry", 1),
    ("texture", 1),
    ("image_io", 1),
    ("shape", 2),
    ("bsdf", 2),
    ("light", 2),
    ("camera", 2),
    ("film", 2),
    ("medium", 2),
    ("phase", 2),
    ("accel", 3),
    ("scene", 4),
    ("transport", 5),
    ("spatial", 5),
    ("photon", 6),
    ("integrator", 7),
    ("progressive", 7),
    ("estimator", 7),
    ("render", 8),
    ("passes", 8),
    ("driver", 8),
    ("job", 9),
    ("registry", 9),
    ("config", 9),
];

/// Edges (from → to) against the layering that today's code still has: upward imports and the
/// edge that closes a cycle inside one layer. Issue 15 removes them; none may be added.
const KNOWN_VIOLATIONS: &[(&str, &str)] = &[];

/// Module path of a source file relative to `src/`: `lib.rs` → [], `a.rs` and `a/mod.rs` →
/// [a], `a/b.rs` → [a, b].
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().to_string()).collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// The source with comments, string and char literals blanked, cut at the first `#[cfg(test)]`.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c == b'r' && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#')) && !prev_is_ident(b, i) {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' && b.get(i + 2) == Some(&b'\'') {
            out.push_str("' '");
            i += 3;
        } else if c == b'\'' && b.get(i + 1) == Some(&b'\\') {
            // '\n', '\u{…}'
            let mut j = i + 2;
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            out.push(c as char);
            i += 1;
        }
    }
    match out.find("#[cfg(test)]") {
        Some(k) => out[..k].to_string(),
        None => out,
    }
}

fn prev_is_ident(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

fn ident_at(s: &str) -> Option<&str> {
    let end = s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(s.len());
    (end > 0).then(|| &s[..end])
}

/// The first path segment of each item of a `{…}` group starting at `s` (just after `{`).
fn group_heads(s: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut item_start = true;
    for (k, ch) in s.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => item_start = true,
            c if item_start && depth == 0 && !c.is_whitespace() => {
                item_start = false;
                if let Some(id) = ident_at(&s[k..]) {
                    heads.push(id.to_string());
                }
            }
            _ => {}
        }
    }
    heads
}

/// Top-level modules a file's code refers to (other than its own).
fn references(module: &[String], code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let own = module.first().cloned().unwrap_or_default();
    let bytes = code.as_bytes();
    let mut add = |path: Vec<String>| {
        if let Some(top) = path.first() {
            if *top != own && top != "self" && top != "super" && top != "crate" {
                out.insert(top.clone());
            }
        }
    };
    for (k, _) in code.match_indices("crate::") {
        if prev_is_ident(bytes, k) {
            continue;
        }
        let rest = &code[k + 7..];
        if let Some(g) = rest.strip_prefix('{') {
            for h in group_heads(g) {
                add(vec![h]);
            }
        } else if let Some(id) = ident_at(rest) {
            add(vec![id.to_string()]);
        }
    }
    let mut k = 0;
    while let Some(off) = code[k..].find("super::") {
        let start = k + off;
        k = start + 7;
        if prev_is_ident(bytes, start) || (start >= 2 && &code[start - 2..start] == "::") {
            continue; // counted from the first `super::` of a chain
        }
        let mut base: Vec<String> = module.to_vec();
        let mut rest = &code[start..];
        while let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
        }
        k = code.len() - rest.len();
        let heads: Vec<String> = if let Some(g) = rest.strip_prefix('{') {
            group_heads(g)
        } else {
            ident_at(rest).map(|s| s.to_string()).into_iter().collect()
        };
        for h in heads {
            let mut p = base.clone();
            p.push(h);
            add(p);
        }
    }
    out
}

/// Top-level module → the top-level modules it refers to, for the tree under `src`.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let module = module_path(f.strip_prefix(src).unwrap());
        let Some(top) = module.first().cloned() else { continue };
        let code = code_only(&std::fs::read_to_string(&f).unwrap());
        graph.entry(top).or_default().extend(references(&module, &code));
    }
    graph
}

fn layer(m: &str) -> Option<u32> {
    LAYERS.iter().find(|(n, _)| *n == m).map(|&(_, l)| l)
}

/// Every problem of the graph: modules with no layer, edges upwards, cycles.
fn problems(graph: &BTreeMap<String, BTreeSet<String>>, known: &[(&str, &str)]) -> Vec<String> {
    let mut out = Vec::new();
    let mut upward = BTreeSet::new();
    for (from, tos) in graph {
        let Some(lf) = layer(from) else {
            out.push(format!("module `{from}` has no layer in LAYERS"));
            continue;
        };
        for to in tos {
            match layer(to) {
                None => out.push(format!("`{from}` refers to `{to}`, which has no layer in LAYERS")),
                Some(lt) if lt > lf => {
                    upward.insert((from.clone(), to.clone()));
                }
                _ => {}
            }
        }
    }
    for (from, to) in &upward {
        if !known.iter().any(|&(a, b)| a == from && b == to) {
            out.push(format!(
                "`{from}` (layer {}) imports `{to}` (layer {}), a layer above it",
                layer(from).unwrap(),
                layer(to).unwrap()
            ));
        }
    }
    for &(a, b) in known {
        if !graph.get(a).is_some_and(|tos| tos.contains(b)) {
            out.push(format!("known violation `{a}` -> `{b}` is gone: remove it from KNOWN_VIOLATIONS"));
        }
    }
    // Cycles among the top-level modules (edges upward included: they are what makes them).
    let nodes: Vec<&String> = graph.keys().collect();
    for start in &nodes {
        // A path back to `start`, depth-first.
        let mut stack = vec![(start.to_string(), vec![start.to_string()])];
        let mut seen = BTreeSet::new();
        while let Some((n, path)) = stack.pop() {
            for next in graph.get(&n).into_iter().flatten() {
                if next == *start {
                    let mut cycle = path.clone();
                    cycle.push(next.clone());
                    // Report each cycle once: from its smallest module.
                    if cycle.iter().all(|m| m >= *start) {
                        let known_edge = cycle.windows(2).any(|w| known.iter().any(|&(a, b)| a == w[0] && b == w[1]));
                        if !known_edge {
                            out.push(format!("import cycle: {}", cycle.join(" -> ")));
                        }
                    }
                } else if seen.insert(next.clone()) {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    out
}

#[test]
fn library_modules_follow_the_layering() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let graph = module_graph(&src);
    assert!(graph.len() >= 10, "read only {} modules under {}", graph.len(), src.display());
    let p = problems(&graph, KNOWN_VIOLATIONS);
    for (from, tos) in &graph {
        eprintln!("{from} -> {}", tos.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    assert!(p.is_empty(), "layering problems:\n  {}", p.join("\n  "));
}

/// The check itself: a tree with a deliberate upward import (through each form it must see)
/// and a cycle fails; the same tree without them passes.
#[test]
fn layering_check_fails_on_a_deliberate_violation() {
    let dir = std::env::temp_dir().join(format!("caustic-layering-{}", std::process::id()));
    let write = |rel: &str, text: &str| {
        let p: PathBuf = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    };
    let _ = std::fs::remove_dir_all(&dir);
    write("lib.rs", "pub mod math; pub mod scene; pub mod integrator;");
    write("math/mod.rs", "pub fn f() {}");
    write("scene/mod.rs", "use crate::math::f; // crate::integrator in a comment is no import\n pub fn s() { let _ = \"crate::integrator\"; }");
    write("integrator/mod.rs", "use crate::{math::f, scene};\npub mod path;");
    write("integrator/path.rs", "use super::super::scene::s;");
    let clean = module_graph(&dir);
    assert_eq!(problems(&clean, &[]), Vec::<String>::new(), "{clean:?}");

    for (file, text) in [
        ("scene/mod.rs", "use crate::integrator::X;"),
        ("scene/mod.rs", "use crate::{math::f, integrator::X};"),
        ("scene/mod.rs", "fn g() { crate::integrator::run(); }"),
        ("scene/world.rs", "use super::super::integrator::X;"),
        ("math/mod.rs", "pub fn f() { let _ = crate::math::g(); let _ = crate::scene::s(); }"),
    ] {
        let _ = std::fs::remove_dir_all(&dir);
        write("lib.rs", "");
        write("math/mod.rs", "pub fn f() {}");
        write("scene/mod.rs", "use crate::math::f;");
        write("integrator/mod.rs", "use crate::{math::f, scene};");
        write(file, text);
        let g = module_graph(&dir);
        let p = problems(&g, &[]);
        assert!(p.iter().any(|m| m.contains("a layer above it")), "{file}: `{text}` not caught: {p:?} {g:?}");
        assert!(
            file.starts_with("math") || p.iter().any(|m| m.starts_with("import cycle")),
            "{file}: `{text}`: no cycle reported: {p:?}"
        );
    }
    // A listed violation that no longer exists is reported too (the list only shrinks).
    let p = problems(&clean, &[("scene", "camera")]);
    assert!(p.iter().any(|m| m.contains("is gone")), "{p:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
