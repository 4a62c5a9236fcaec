//! The layering of the workspace's code as a test: the files of
//! nlbm-core import each other without cycles, and the harness's runner
//! and its cases do not import each other, except through a gathering error type (an item
//! whose name ends in `Error`, which every layer may name).
//!
//! The graph is read from the source text: every `crate::`, `super::` and
//! `self::` path in a file's code (comments and strings excluded), and
//! every `pub use` of a child module, resolved to the file that defines the
//! longest matching module. It sees what a reader sees, which is the
//! point: a cycle here is two files a reader cannot understand one before
//! the other.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Module path (`["solver", "loading"]`) of every `.rs` file under `src`.
fn modules(src: &Path) -> BTreeMap<Vec<String>, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let rel = p.strip_prefix(src).unwrap();
            let mut parts: Vec<String> = rel
                .iter()
                .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
                .collect();
            if matches!(
                parts.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                parts.pop();
            }
            out.insert(parts, p);
        }
    }
    out
}

/// The code of a file without comments, string literals and test modules.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        // drop string literals (paths in messages are not imports)
        let mut in_str = false;
        let mut prev = ' ';
        for c in line.chars() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str {
                out.push(c);
            }
            prev = c;
        }
        out.push('\n');
    }
    out
}

/// The paths a file names: `(module path, imported item names)`, with
/// `use a::{b, c}` groups expanded one level.
fn named_paths(module: &[String], code: &str) -> Vec<(Vec<String>, Vec<String>)> {
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    // inline modules (`mod sealed { .. }`): their names and the brace
    // depth they opened at, so `super::` inside one means the file's module
    let mut depth = 0usize;
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            _ => {}
        }
        let word_start = i == 0 || !(bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_');
        if word_start && bytes[i..].iter().take(4).copied().eq("mod ".chars()) {
            let name: String = bytes[i + 4..]
                .iter()
                .take_while(|c| c.is_alphanumeric() || **c == '_')
                .collect();
            let after = bytes[i + 4 + name.len()..]
                .iter()
                .find(|c| !c.is_whitespace());
            if after == Some(&'{') {
                inline.push((name, depth));
            }
        }
        let module: Vec<String> = module
            .iter()
            .cloned()
            .chain(inline.iter().map(|(n, _)| n.clone()))
            .collect();
        let module = &module[..];
        let starts = ["crate::", "super::", "self::"]
            .iter()
            .find(|s| bytes[i..].iter().take(s.len()).copied().eq(s.chars()));
        let boundary = i == 0
            || !(bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_' || bytes[i - 1] == ':');
        if starts.is_none() || !boundary {
            i += 1;
            continue;
        }
        // the path's segments up to a group, a generic or the end
        let mut j = i;
        let mut seg = String::new();
        let mut segs = Vec::new();
        while j < bytes.len() {
            let c = bytes[j];
            if c.is_alphanumeric() || c == '_' {
                seg.push(c);
                j += 1;
            } else if c == ':' && bytes.get(j + 1) == Some(&':') {
                segs.push(std::mem::take(&mut seg));
                j += 2;
            } else {
                break;
            }
        }
        let mut items = Vec::new();
        if !seg.is_empty() {
            items.push(seg);
        } else if bytes.get(j) == Some(&'{') {
            // the group's top-level entries: their first segments
            let mut depth = 0;
            let mut entry = String::new();
            for &c in &bytes[j..] {
                match c {
                    '{' => {
                        depth += 1;
                        if depth == 1 {
                            continue;
                        }
                    }
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    ',' if depth == 1 => {
                        items.push(std::mem::take(&mut entry));
                        continue;
                    }
                    _ => {}
                }
                entry.push(c);
            }
            items.push(entry);
            items = items
                .iter()
                .map(|s| s.trim().split("::").next().unwrap_or("").trim().to_string())
                .filter(|s| !s.is_empty() && s != "self")
                .collect();
        }
        let mut path: Vec<String> = Vec::new();
        let mut segs = segs.into_iter();
        match segs.next().as_deref() {
            Some("crate") => {}
            Some("super") => {
                path.extend(module.iter().cloned());
                path.pop();
            }
            Some("self") => path.extend(module.iter().cloned()),
            _ => {}
        }
        for s in segs {
            if s == "super" {
                path.pop();
            } else {
                path.push(s);
            }
        }
        out.push((path, items));
        i = j.max(i + 1);
    }
    // `pub use child::X` / `pub use child;` in a module's own file
    for line in code.lines() {
        let t = line.trim_start();
        if let Some(rest) = t
            .strip_prefix("pub use ")
            .or_else(|| t.strip_prefix("pub(crate) use "))
        {
            let first = rest.split("::").next().unwrap_or("").trim_end_matches(';');
            if !first.is_empty() && !["crate", "super", "self"].contains(&first) {
                let mut p = module.to_vec();
                p.push(first.to_string());
                out.push((p, vec!["*".into()]));
            }
        }
    }
    out
}

/// Edges file -> file of the crate under `src`, ignoring imports of error
/// types only.
fn graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mods = modules(src);
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for (module, file) in &mods {
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let e = edges.entry(file.clone()).or_default();
        for (path, items) in named_paths(module, &code) {
            // the longest module prefix of the path, plus a named item that
            // is itself a module
            let mut best: Option<&PathBuf> = None;
            for n in (0..=path.len()).rev() {
                if let Some(f) = mods.get(&path[..n]) {
                    best = Some(f);
                    break;
                }
            }
            let mut targets: Vec<&PathBuf> = Vec::new();
            let mut plain = Vec::new();
            for it in &items {
                let mut sub = path.clone();
                sub.push(it.clone());
                match mods.get(&sub) {
                    Some(f) => targets.push(f),
                    None => plain.push(it),
                }
            }
            let only_errors = !plain.is_empty() && plain.iter().all(|it| it.ends_with("Error"));
            // a path naming only modules (`use crate::solver::{adr, statics}`)
            // leads to those modules, not to their parent
            let names_an_item = !plain.is_empty() || items.is_empty();
            if let Some(f) = best.filter(|_| names_an_item && !only_errors) {
                targets.push(f);
            }
            for t in targets {
                if t != file {
                    e.insert(t.clone());
                }
            }
        }
    }
    edges
}

/// The strongly connected components of more than one file.
fn cycles(edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    // reachability closure is enough at this size (under 100 files)
    let nodes: Vec<&PathBuf> = edges.keys().collect();
    let reach = |from: &PathBuf| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let closure: BTreeMap<&PathBuf, BTreeSet<PathBuf>> =
        nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in &nodes {
        if done.contains(*n) {
            continue;
        }
        let scc: Vec<PathBuf> = nodes
            .iter()
            .filter(|m| m == &n || (closure[*n].contains(**m) && closure[**m].contains(*n)))
            .map(|m| (*m).clone())
            .collect();
        for m in &scc {
            done.insert(m.clone());
        }
        if scc.len() > 1 {
            out.push(scc);
        }
    }
    out
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Each cycle as its files' edges inside it.
fn show(c: &[Vec<PathBuf>], edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>, src: &Path) -> String {
    let name = |p: &PathBuf| p.strip_prefix(src).unwrap().display().to_string();
    let mut out = String::new();
    for scc in c {
        out.push_str("cycle:\n");
        for f in scc {
            let inside: Vec<String> = edges[f]
                .iter()
                .filter(|t| scc.contains(t))
                .map(name)
                .collect();
            out.push_str(&format!("  {} -> {}\n", name(f), inside.join(", ")));
        }
    }
    out
}

#[test]
fn the_files_of_nlbm_core_import_each_other_without_cycles() {
    let src = root().join("nlbm-core/src");
    let g = graph(&src);
    let c = cycles(&g);
    assert!(
        c.is_empty(),
        "import cycles in nlbm-core:\n{}",
        show(&c, &g, &src)
    );
}

#[test]
fn the_harness_runner_and_its_cases_do_not_import_each_other() {
    let src = root().join("nlbm-verify/src");
    let g = graph(&src);
    let c = cycles(&g);
    let bad: Vec<Vec<PathBuf>> = c
        .into_iter()
        .filter(|scc| {
            let names: Vec<String> = scc
                .iter()
                .map(|p| p.strip_prefix(&src).unwrap().display().to_string())
                .collect();
            names.iter().any(|n| n == "run.rs") && names.iter().any(|n| n.starts_with("cases/"))
        })
        .collect();
    assert!(
        bad.is_empty(),
        "run.rs and cases/ import each other:\n{}",
        show(&bad, &g, &src)
    );
}

#[test]
fn the_graph_reader_finds_a_cycle_it_is_shown() {
    // a negative control: two files naming each other form one component
    let dir = std::env::temp_dir().join(format!("nlbm_import_graph_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a;\nmod b;\nmod c;\n").unwrap();
    std::fs::write(dir.join("a.rs"), "use crate::b::Thing;\n").unwrap();
    std::fs::write(
        dir.join("b.rs"),
        "pub fn f() { crate::a::g(); }\n// crate::c::h\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("c.rs"),
        "use crate::a::SomeError;\nuse crate::b::{X, Y};\n",
    )
    .unwrap();
    let c = cycles(&graph(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(c.len(), 1, "{c:?}");
    let names: Vec<String> = c[0]
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    assert_eq!(names, ["a.rs", "b.rs"]);
}
