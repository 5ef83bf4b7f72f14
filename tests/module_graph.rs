//! The modules of `src/` import in one direction only: the command line on top, then the front
//! ends, the renderer, and the CPU-side data below. Read from the sources (every `crate::NAME`
//! outside comments, strings and `#[cfg(test)]` items is an edge to the top-level module NAME,
//! and so is every use of a macro whose body names `$crate::NAME`), checked for circles, and
//! held to the graph ARCHITECTURE.md draws. The renderer's own modules (`src/render/`) import
//! in no circle either. Library modules know nothing of clap.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The source without its comments (line comments, doc comments and block comments).
fn code_of(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(after) = rest.strip_prefix("/*") {
            rest = after.split_once("*/").map_or("", |(_, r)| r);
        } else if rest.starts_with("//") {
            rest = rest.split_once('\n').map_or("", |(_, r)| r);
            out.push('\n');
        } else if let Some(after) = rest.strip_prefix('"') {
            // Strings are kept out of the scan too: they may hold `//` or `crate::`.
            let mut chars = after.char_indices();
            let mut end = after.len();
            while let Some((i, c)) = chars.next() {
                match c {
                    '\\' => {
                        chars.next();
                    }
                    '"' => {
                        end = i + 1;
                        break;
                    }
                    _ => {}
                }
            }
            out.push_str("\"\"");
            rest = &after[end..];
        } else if let Some(len) = char_literal_len(rest) {
            // A char literal ('"' among them) is no string's start; a lifetime is kept.
            out.push_str("' '");
            rest = &rest[len..];
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// `code` (comments and strings already out) without its `#[cfg(test)]` items: what only the
/// tests build is not the program's structure.
fn without_test_items(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        // The item ends at its first `;` outside braces, or where its first brace closes.
        let mut depth = 0usize;
        let mut end = item.len();
        for (i, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 1 => {
                    end = i + 1;
                    break;
                }
                '}' => depth = depth.saturating_sub(1),
                ';' if depth == 0 => {
                    end = i + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The program's code of `path`: no comments, strings or test items.
fn program_code(path: &Path) -> String {
    without_test_items(&code_of(&std::fs::read_to_string(path).unwrap()))
}

/// The identifier at the start of `s`.
fn ident(s: &str) -> String {
    s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect()
}

/// Each `macro_rules!` macro of `codes` → the top-level modules its body names as `$crate::NAME`,
/// which every use of the macro imports.
fn macro_imports(codes: &[String]) -> BTreeMap<String, BTreeSet<String>> {
    let mut macros = BTreeMap::new();
    for code in codes {
        for (at, _) in code.match_indices("macro_rules!") {
            let rest = code[at + 12..].trim_start();
            let name = ident(rest);
            let body = rest.split_once('{').map_or("", |(_, b)| b);
            let mut depth = 1usize;
            let end = body
                .char_indices()
                .find(|&(_, c)| {
                    match c {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        _ => {}
                    }
                    depth == 0
                })
                .map_or(body.len(), |(i, _)| i);
            let names = body[..end].match_indices("$crate::").map(|(i, _)| ident(&body[i + 8..])).collect();
            macros.insert(name, names);
        }
    }
    macros
}

/// The length in bytes of the char literal `rest` starts with (`'x'`, `'\''`, `'\u{1F600}'`),
/// or `None` where its `'` begins a lifetime or a label.
fn char_literal_len(rest: &str) -> Option<usize> {
    let body = rest.strip_prefix('\'')?;
    let inner = if let Some(escaped) = body.strip_prefix('\\') {
        1 + escaped.find('\'')?
    } else {
        body.chars().next()?.len_utf8()
    };
    (body[inner..].starts_with('\'')).then_some(inner + 2)
}

/// Top-level module → the top-level modules it names.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let codes: Vec<String> = files.iter().map(|f| program_code(f)).collect();
    let macros = macro_imports(&codes);
    let module_of = |path: &Path| -> Option<String> {
        let rel = path.strip_prefix(&src).unwrap();
        let first = rel.components().next()?.as_os_str().to_string_lossy().into_owned();
        let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
        (name != "main" && name != "lib").then_some(name)
    };
    let modules: BTreeSet<String> = files.iter().filter_map(|f| module_of(f)).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = modules.iter().map(|m| (m.clone(), BTreeSet::new())).collect();
    for (file, code) in files.iter().zip(&codes) {
        let Some(from) = module_of(file) else { continue };
        let mut names: Vec<String> = code.match_indices("crate::").map(|(at, _)| ident(&code[at + 7..])).collect();
        for (m, imports) in &macros {
            if code.contains(&format!("{m}!")) {
                names.extend(imports.iter().cloned());
            }
        }
        for name in names {
            if name != from && modules.contains(&name) {
                graph.get_mut(&from).unwrap().insert(name);
            }
        }
    }
    graph
}

/// The names a path continues with after `prefix` at each of its uses in `code`: the one name
/// of `prefix::name`, or each first name of a group `prefix::{a, b::c}`.
fn names_after(code: &str, prefix: &str) -> Vec<String> {
    let mut names = Vec::new();
    for (at, _) in code.match_indices(prefix) {
        let rest = &code[at + prefix.len()..];
        match rest.strip_prefix('{') {
            Some(group) => {
                let mut depth = 0usize;
                let mut first = true;
                for (i, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => first = true,
                        c if first && !c.is_whitespace() => {
                            names.push(ident(&group[i..]));
                            first = false;
                        }
                        _ => {}
                    }
                }
            }
            None => names.push(ident(rest)),
        }
    }
    names
}

/// The renderer's modules (`src/render/`, its front `mod.rs` aside, which declares and
/// re-exports them all) → the renderer modules each names, as `crate::render::NAME`, or as
/// `super::NAME` from a file of its own folder (`super::super::NAME` one folder down).
fn render_graph() -> BTreeMap<String, BTreeSet<String>> {
    let render = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join("render");
    let mut files = Vec::new();
    rust_files(&render, &mut files);
    let module_of = |path: &Path| -> Option<(String, usize)> {
        let rel = path.strip_prefix(&render).unwrap();
        let first = rel.components().next()?.as_os_str().to_string_lossy().into_owned();
        let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
        (name != "mod").then_some((name, rel.components().count()))
    };
    let modules: BTreeSet<String> = files.iter().filter_map(|f| module_of(f)).map(|m| m.0).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = modules.iter().map(|m| (m.clone(), BTreeSet::new())).collect();
    for file in &files {
        let Some((from, depth)) = module_of(file) else { continue };
        let code = program_code(file);
        let mut names = names_after(&code, "crate::render::");
        // From render/x.rs, `super::` is the renderer; from render/x/y.rs, `super::super::`.
        let up = if depth == 1 { "super::".to_string() } else { "super::".repeat(depth) };
        names.extend(names_after(&code, &up).into_iter().filter(|_| depth <= 2));
        for name in names {
            if name != from && modules.contains(&name) {
                graph.get_mut(&from).unwrap().insert(name);
            }
        }
    }
    graph
}

/// A circle in `graph`, as the modules along it, if there is one.
fn find_circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == m) {
            let mut circle = path[i..].to_vec();
            circle.push(m.to_string());
            return Some(circle);
        }
        if done.contains(m) {
            return None;
        }
        path.push(m.to_string());
        for next in &graph[m] {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

#[test]
fn src_modules_import_in_no_circle() {
    let graph = module_graph();
    for (m, deps) in &graph {
        eprintln!("{m} → {}", deps.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    if let Some(circle) = find_circle(&graph) {
        panic!("modules import in a circle: {}", circle.join(" → "));
    }
}

#[test]
fn the_renderer_s_modules_import_in_no_circle() {
    let graph = render_graph();
    for (m, deps) in &graph {
        eprintln!("render::{m} → {}", deps.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    assert!(graph["frame"].contains("adaptive"), "the scan misses render/'s own imports: {graph:?}");
    if let Some(circle) = find_circle(&graph) {
        panic!("render's modules import in a circle: {}", circle.join(" → "));
    }
}

#[test]
fn macros_import_what_they_name_and_test_items_import_nothing() {
    let codes = [program_code_of("#[macro_export]\nmacro_rules! m { () => { $crate::gpu::X }; }")];
    assert_eq!(macro_imports(&codes)["m"], BTreeSet::from(["gpu".to_string()]));
    let code = without_test_items(&code_of(
        "use crate::a;\n#[cfg(test)]\nmod tests { use crate::b; fn f() { crate::c } }\n#[cfg(test)]\nuse crate::d;\ncrate::e",
    ));
    assert!(code.contains("crate::a") && code.contains("crate::e"), "{code}");
    for hidden in ["crate::b", "crate::c", "crate::d"] {
        assert!(!code.contains(hidden), "{hidden} in {code}");
    }
    assert_eq!(names_after("use super::{a, b::{c, d}, e};", "super::"), ["a", "b", "e"]);
}

fn program_code_of(text: &str) -> String {
    without_test_items(&code_of(text))
}

#[test]
fn the_circle_check_finds_a_circle() {
    let edges = [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")];
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, to) in edges {
        graph.entry(from.into()).or_default().insert(to.into());
        graph.entry(to.into()).or_default();
    }
    assert_eq!(find_circle(&graph).unwrap(), ["a", "b", "c", "a"]);
    graph.get_mut("c").unwrap().remove("a");
    assert_eq!(find_circle(&graph), None);
}

#[test]
fn comments_and_strings_are_not_imports() {
    let code = code_of("use crate::a; // crate::b\n/* crate::c */ let s = \"crate::d \\\" crate::e\"; crate::f");
    assert!(code.contains("crate::a") && code.contains("crate::f"), "{code}");
    for hidden in ["crate::b", "crate::c", "crate::d", "crate::e"] {
        assert!(!code.contains(hidden), "{hidden} in {code}");
    }
    // A char literal of a quote starts no string, and a lifetime is no char literal.
    let code = code_of("s.trim_matches('\"'); crate::g; fn f<'a>(x: &'a str) -> char { '\\'' } crate::h \"crate::i\"");
    assert!(code.contains("crate::g") && code.contains("crate::h") && code.contains("<'a>"), "{code}");
    assert!(!code.contains("crate::i"), "{code}");
}

/// The graph ARCHITECTURE.md draws: the lines `module → dep, dep` of its fenced block that
/// follows the heading "Module graph".
fn drawn_graph() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md")).unwrap();
    let section = text.split_once("## Module graph").expect("ARCHITECTURE.md has a \"Module graph\" section").1;
    let block = section.split("```").nth(1).expect("a fenced block in the Module graph section");
    block
        .lines()
        .filter_map(|l| l.split_once('→'))
        .map(|(m, deps)| {
            let deps = deps.split(',').map(str::trim).filter(|d| !d.is_empty()).map(String::from).collect();
            (m.trim().to_string(), deps)
        })
        .collect()
}

#[test]
fn architecture_md_draws_the_module_graph_as_it_is() {
    assert_eq!(drawn_graph(), module_graph(), "ARCHITECTURE.md's module graph (left) is not the code's (right)");
}

#[test]
fn only_the_command_line_knows_clap() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    for file in files {
        if file.ends_with("cli.rs") {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&file).unwrap());
        assert!(!code.contains("clap"), "{}: names clap; the command line maps its own types", file.display());
    }
}
