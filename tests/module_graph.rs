//! The modules of `src/` import in one direction only: the command line on top, then the front
//! ends, the renderer, and the CPU-side data below. Read from the sources (every `crate::NAME`
//! outside comments, strings and `#[cfg(test)]` items is an edge to the top-level module NAME,
//! and so is every use of a macro whose body names `$crate::NAME`), checked for circles, and
//! held to the graph ARCHITECTURE.md draws. The renderer's own modules (`src/render/`) import
//! in no circle either. Library modules know nothing of clap.

use std::collections::{BTreeMap, BTreeSet};
#[path = "common/source.rs"]
mod source;

use source::{code_of, rust_files};
use std::path::{Path, PathBuf};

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

/// The renderer's rooms (`src/render/NAME/`), lowest first. A file imports from its own room
/// and the rooms below it; the front (the files of `src/render/` itself) from every room. The
/// few imports that run back up are listed in ARCHITECTURE.md.
const RENDER_ROOMS: [&str; 5] = ["base", "tess", "materials", "pipelines", "record"];

/// A renderer file's module, from its path under `src/render/`: `room/file` in a room, `file`
/// in the front; `None` for the `mod.rs` files, which only declare and re-export.
fn render_module(rel: &Path) -> Option<String> {
    let parts: Vec<String> =
        rel.components().map(|c| c.as_os_str().to_string_lossy().trim_end_matches(".rs").to_string()).collect();
    (parts.last()? != "mod").then(|| parts.join("/"))
}

/// The rank of a renderer module's room in `RENDER_ROOMS`; the front ranks above them all.
fn room_rank(module: &str) -> usize {
    let room = module.split_once('/').map_or("", |(room, _)| room);
    RENDER_ROOMS.iter().position(|r| *r == room).unwrap_or(RENDER_ROOMS.len())
}

/// The paths a use continues with after a prefix, up to their first two names: `a::b` of
/// `prefix::a::b::C`, and each path of a group, `prefix::{a, b::{c, d}}` giving a, b::c, b::d.
fn paths_in(rest: &str, base: &[String], out: &mut Vec<Vec<String>>) {
    let rest = rest.trim_start();
    if base.len() == 2 {
        out.push(base.to_vec());
        return;
    }
    if let Some(group) = rest.strip_prefix('{') {
        let mut depth = 0usize;
        let mut start = 0;
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    paths_in(&group[start..i], base, out);
                    return;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    paths_in(&group[start..i], base, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        return;
    }
    let name = ident(rest);
    if name.is_empty() || name == "self" {
        if !base.is_empty() {
            out.push(base.to_vec());
        }
        return;
    }
    let mut path = base.to_vec();
    path.push(name.clone());
    match rest[name.len()..].trim_start().strip_prefix("::") {
        Some(after) => paths_in(after, &path, out),
        None => out.push(path),
    }
}

/// Every path `code` names after `prefix` where `prefix` is the whole of the path's start
/// (`super::x` in `super::super::x` is not counted), as its first two names.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices(prefix) {
        let rest = &code[at + prefix.len()..];
        if !code[..at].ends_with(':') && !rest.starts_with(prefix) {
            paths_in(rest, &[], &mut out);
        }
    }
    out
}

/// The renderer's imports among its own files.
struct RenderGraph {
    /// Each file's module (see `render_module`) → the modules it imports.
    edges: BTreeMap<String, BTreeSet<String>>,
    /// `crate::render::` paths that name no module of the renderer: an item taken through
    /// the front's re-exports, which hides the module that defines it.
    through_the_front: Vec<String>,
}

/// Reads `src/render/`: `crate::render::a::b`, and `super::a` (`super::super::a` from a room)
/// resolved from the file's own folder, each to the module it names.
fn render_graph() -> RenderGraph {
    let render = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join("render");
    let mut files = Vec::new();
    rust_files(&render, &mut files);
    let sources: Vec<(PathBuf, String)> =
        files.iter().map(|f| (f.strip_prefix(&render).unwrap().to_path_buf(), program_code(f))).collect();
    render_graph_of(&sources)
}

/// `render_graph` of the files given as (path under `src/render/`, program code).
fn render_graph_of(files: &[(PathBuf, String)]) -> RenderGraph {
    let modules: BTreeSet<String> = files.iter().filter_map(|(rel, _)| render_module(rel)).collect();
    let resolve = |path: &[String]| -> Option<String> {
        let two = path.get(..2).map(|p| p.join("/"));
        two.filter(|m| modules.contains(m)).or_else(|| path.first().filter(|m| modules.contains(*m)).cloned())
    };
    let mut graph = RenderGraph { edges: BTreeMap::new(), through_the_front: Vec::new() };
    for (rel, code) in files {
        let Some(from) = render_module(rel) else { continue };
        let folder: Vec<String> =
            from.split('/').map(String::from).collect::<Vec<_>>()[..from.matches('/').count()].to_vec();
        let mut names: Vec<Vec<String>> = Vec::new();
        for path in paths_after(code, "crate::render::") {
            match resolve(&path) {
                Some(_) => names.push(path),
                None => graph.through_the_front.push(format!("{from}: crate::render::{}", path.join("::"))),
            }
        }
        let relative = |path: Vec<String>| [folder.clone(), path].concat();
        names.extend(paths_after(code, "super::").into_iter().map(relative));
        if !folder.is_empty() {
            names.extend(paths_after(code, "super::super::"));
        }
        let deps = graph.edges.entry(from.clone()).or_default();
        deps.extend(names.iter().filter_map(|p| resolve(p)).filter(|m| *m != from));
    }
    graph
}

/// The imports that run from a room up to a higher one (or to the front).
fn upward_imports(graph: &RenderGraph) -> BTreeSet<(String, String)> {
    let mut up = BTreeSet::new();
    for (from, deps) in &graph.edges {
        up.extend(deps.iter().filter(|to| room_rank(to) > room_rank(from)).map(|to| (from.clone(), to.clone())));
    }
    up
}

/// The imports ARCHITECTURE.md lets run back up: its lines `` - `from` → `to`: why `` under
/// "Imports that run back up".
fn listed_upward_imports() -> BTreeSet<(String, String)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md")).unwrap();
    let section =
        text.split_once("Imports that run back up").expect("ARCHITECTURE.md lists the imports that run back up").1;
    let section = section.split("\n#").next().unwrap();
    let mut listed = BTreeSet::new();
    for line in section.lines().filter_map(|l| l.strip_prefix("- `")) {
        let Some((from, rest)) = line.split_once("` → `") else { continue };
        let Some((to, why)) = rest.split_once("`:") else { continue };
        assert!(why.trim().len() > 20, "ARCHITECTURE.md gives no reason for {from} → {to}");
        listed.insert((from.to_string(), to.to_string()));
    }
    listed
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
fn the_renderer_s_files_import_in_no_circle() {
    let graph = render_graph();
    for (m, deps) in &graph.edges {
        eprintln!("render::{m} → {}", deps.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    let draw = &graph.edges["record/draw"];
    assert!(draw.contains("tess/adaptive") && draw.contains("renderer"), "the scan misses render/'s imports: {draw:?}");
    if let Some(circle) = find_circle(&graph.edges) {
        panic!("render's files import in a circle: {}", circle.join(" → "));
    }
}

#[test]
fn the_renderer_s_rooms_import_downward_but_for_the_few_listed() {
    let graph = render_graph();
    assert!(
        graph.through_the_front.is_empty(),
        "inside render/, name the module that defines an item, not the front's re-export: {:?}",
        graph.through_the_front
    );
    for base in graph.edges.keys().filter(|m| room_rank(m) == 0) {
        assert!(graph.edges[base].iter().all(|d| room_rank(d) == 0), "base/ imports from above: {base}");
    }
    let up = upward_imports(&graph);
    assert!(up.len() <= 3, "more than 3 imports run back up in render/: {up:?}");
    assert_eq!(
        listed_upward_imports(),
        up,
        "ARCHITECTURE.md's imports that run back up (left) are not the code's (right)"
    );
}

#[test]
fn the_render_scan_resolves_paths_and_groups() {
    let mut out = Vec::new();
    paths_in("{a, b::{c, d::E}, f::G}; x", &[], &mut out);
    assert_eq!(out, [vec!["a"], vec!["b", "c"], vec!["b", "d"], vec!["f", "G"]]);
    assert_eq!(paths_after("use super::super::x::Y; super::z", "super::"), [vec!["z"]]);
    assert_eq!(render_module(Path::new("tess/adaptive.rs")).as_deref(), Some("tess/adaptive"));
    assert_eq!(render_module(Path::new("tess/mod.rs")), None);
    assert!(room_rank("base/pipeline") < room_rank("record/draw") && room_rank("record/draw") < room_rank("renderer"));
}

#[test]
fn the_render_checks_see_a_circle_an_upward_import_and_one_through_the_front() {
    let file = |path: &str, code: &str| (PathBuf::from(path), program_code_of(code));
    let files = [
        file("mod.rs", "pub mod base; pub use base::a::Item;"),
        file("renderer.rs", "use super::tess::b::B;"),
        file("base/a.rs", "use crate::render::tess::b::B;"),
        file("tess/b.rs", "use crate::render::base::a::A; use super::super::Item;"),
        file("tess/c.rs", "use super::{b, d::D};"),
        file("tess/d.rs", "use crate::render::Item;"),
    ];
    let graph = render_graph_of(&files);
    assert_eq!(graph.edges["tess/c"], BTreeSet::from(["tess/b".to_string(), "tess/d".to_string()]));
    assert_eq!(find_circle(&graph.edges).unwrap(), ["base/a", "tess/b", "base/a"]);
    assert_eq!(upward_imports(&graph), BTreeSet::from([("base/a".to_string(), "tess/b".to_string())]));
    assert_eq!(graph.through_the_front, ["tess/d: crate::render::Item"]);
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
    let cli = src.join("cli");
    for file in files {
        if file.starts_with(&cli) {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&file).unwrap());
        assert!(!code.contains("clap"), "{}: names clap; the command line maps its own types", file.display());
    }
}

/// A file holds one idea: past 600 lines it holds several, or its tests belong in a file of
/// their own (`NAME/tests.rs`).
const MAX_FILE_LINES: usize = 600;

#[test]
fn no_source_file_is_over_600_lines() {
    let mut files = Vec::new();
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).unwrap().lines().count();
            (lines > MAX_FILE_LINES).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(files.len() > 100 && long.is_empty(), "over {MAX_FILE_LINES} lines: {long:?}");
}
