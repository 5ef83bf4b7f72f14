//! Every frame test bracketed: each `Bracket` of the GPU tests (tests/common/bracket.rs) has
//! its row in docs/thresholds.md, with the same bars and a measured value on either side of
//! them, and each is checked both ways, on a correct and on a broken picture. Every test that
//! renders frames checks a bracket, or is listed in [`NOT_A_MATCH`] with what it asserts
//! instead. Read from the sources; no GPU.
//!
//! `TESSERA_UPDATE_THRESHOLDS=1 cargo test --test thresholds` writes the measured columns from
//! the values the GPU tests recorded since the last update (target/tmp/brackets.tsv).

#[path = "common/bracket.rs"]
#[allow(dead_code)]
mod bracket;
#[path = "common/source.rs"]
mod source;

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

const TABLE: &str = "docs/thresholds.md";
const UPDATE_ENV: &str = "TESSERA_UPDATE_THRESHOLDS";
const HEADER: &str =
    "| bracket | file | metric | pass ≤ | fail ≥ | correct (worst) | broken (least) | broken picture |";

/// Tests that render frames but assert a property of one frame, not that two match.
const NOT_A_MATCH: [(&str, &str, &str); 17] = [
    (
        "gl_backend.rs",
        "gl_takes_the_forward_path_and_says_why",
        "asked for the visibility buffer, GL names the fallback and draws the forward frame to the pixel",
    ),
    (
        "frames.rs",
        "back_face_culling_hides_the_inside",
        "from inside, every pixel is the clear colour culled and none unculled",
    ),
    (
        "displacement.rs",
        "back_faces_seen_through_the_surface_are_counted",
        "the crack counter flags every pixel of an inside view",
    ),
    (
        "displacement.rs",
        "positive_ratios_grow_the_silhouette_and_negative_ones_shrink_it",
        "the silhouette grows and shrinks by over 2 %",
    ),
    (
        "displacement.rs",
        "the_gpu_pre_pass_builds_the_cpu_reference_pattern_at_every_level",
        "index buffers equal the CPU pattern; no frame",
    ),
    (
        "adaptive.rs",
        "a_budget_the_adapter_cannot_hold_fails_headless_and_draws_uniform_levels_in_a_window",
        "an error path, and which path a frame takes",
    ),
    ("bad_inputs.rs", "every_bad_input_is_refused_cleanly", "error lines and exit codes"),
    (
        "lighting.rs",
        "every_combination_renders_without_errors_through_both_material_paths",
        "each combination draws the model without a wgpu error",
    ),
    (
        "visibility.rs",
        "auto_takes_it_for_small_triangles_and_says_why_it_falls_back",
        "which path a frame takes, and why",
    ),
    (
        "cli.rs",
        "render_writes_a_png_and_stats_and_never_overwrites",
        "a PNG and its stats are written, and kept without --force",
    ),
    ("cli.rs", "the_procedural_rock_bakes_and_renders", "the render has the rock's many colours"),
    ("cli.rs", "gen_image_writes_a_test_image_that_bakes_in_strips", "the generated image's texels; no frame"),
    ("cli.rs", "a_model_of_three_materials_pages_them_all", "each material's pages stream"),
    ("cli.rs", "bench_techniques_reports_every_technique_against_the_truth", "the report's rows"),
    ("cli.rs", "render_takes_a_background_a_camera_and_culling_of_its_own", "the options reach the frame"),
    ("cli.rs", "gallery_draws_every_lighting_model_and_technique_labelled", "every cell has a label and a model"),
    ("cli.rs", "vector_options_take_a_negative_first_value", "the camera is taken"),
];

/// Calls that draw a frame to compare.
const RENDERS: [&str; 6] =
    [".render(", "render_virtual(", "render_spec(", ".render_split(", "image::open(", "load_png("];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One `const NAME: Bracket = Bracket { .. }` of the test sources.
#[derive(Debug)]
struct Declared {
    konst: String,
    file: String,
    name: String,
    metric: String,
    pass: f64,
    fail: f64,
    breakage: String,
}

/// The test files, by name relative to tests/ (common's files as `common/NAME.rs`).
fn test_files() -> Vec<(String, String)> {
    let mut paths = Vec::new();
    source::rust_files(&root().join("tests"), &mut paths);
    paths.sort();
    let tests = root().join("tests");
    paths
        .into_iter()
        .filter(|p| !p.ends_with("thresholds.rs"))
        .map(|p| (p.strip_prefix(&tests).unwrap().display().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect()
}

/// The value of `field: VALUE,` in a struct literal's text: a string's contents (escapes as
/// written; the declarations keep to plain text) or a number as written.
fn field<'a>(literal: &'a str, field: &str) -> Option<&'a str> {
    let at = literal.find(&format!("{field}:"))? + field.len() + 1;
    let rest = literal[at..].trim_start();
    if let Some(s) = rest.strip_prefix('"') {
        return s.find('"').map(|end| &s[..end]);
    }
    rest.find([',', '\n', '}']).map(|end| rest[..end].trim())
}

fn declared_in(file: &str, text: &str) -> Vec<Declared> {
    let mut out = Vec::new();
    let marker = ": Bracket = Bracket {";
    let mut rest = text;
    while let Some(at) = rest.find(marker) {
        let konst = rest[..at].rsplit(|c: char| !(c.is_alphanumeric() || c == '_')).next().unwrap().to_string();
        let body = &rest[at + marker.len()..];
        let literal = &body[..body.find("};").unwrap_or_else(|| panic!("{file}: {konst} does not end in `}};`"))];
        let get = |f: &str| field(literal, f).unwrap_or_else(|| panic!("{file}: {konst} has no literal {f}"));
        let number =
            |f: &str| get(f).parse::<f64>().unwrap_or_else(|_| panic!("{file}: {konst}.{f} is not a number literal"));
        out.push(Declared {
            konst: konst.clone(),
            file: file.to_string(),
            name: get("name").to_string(),
            metric: get("metric").to_string(),
            pass: number("pass"),
            fail: number("fail"),
            breakage: get("breakage").to_string(),
        });
        rest = &body[literal.len()..];
    }
    out
}

fn declared() -> Vec<Declared> {
    test_files().iter().flat_map(|(file, text)| declared_in(file, text)).collect()
}

/// A row of the table.
#[derive(Debug, Clone)]
struct Row {
    name: String,
    file: String,
    metric: String,
    pass: String,
    fail: String,
    good: String,
    broken: String,
    breakage: String,
}

impl Row {
    fn line(&self) -> String {
        let cells =
            [&self.name, &self.file, &self.metric, &self.pass, &self.fail, &self.good, &self.broken, &self.breakage];
        format!("| {} |", cells.map(|c| c.as_str()).join(" | "))
    }
}

/// The table's text before it, and its rows.
fn table_of(text: &str) -> (String, Vec<Row>) {
    let at = text.find(HEADER).unwrap_or_else(|| panic!("{TABLE}: no table with the header {HEADER}"));
    let rows = text[at..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<String> = l.trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect();
            assert_eq!(c.len(), 8, "{TABLE}: a row of other than 8 cells: {l}");
            Row {
                name: c[0].clone(),
                file: c[1].clone(),
                metric: c[2].clone(),
                pass: c[3].clone(),
                fail: c[4].clone(),
                good: c[5].clone(),
                broken: c[6].clone(),
                breakage: c[7].clone(),
            }
        })
        .collect();
    (text[..at].to_string(), rows)
}

/// A measured value or a bar as the table shows it: at most five decimals, no trailing zeros.
fn number(v: f64) -> String {
    let text = format!("{v:.5}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The worst correct value and the least broken one each bracket recorded.
fn recorded() -> BTreeMap<String, (Option<f64>, Option<f64>)> {
    let text = std::fs::read_to_string(bracket::record_path()).unwrap_or_default();
    let mut out: BTreeMap<String, (Option<f64>, Option<f64>)> = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('\t').collect();
        let (Some(name), Some(kind), Some(Ok(value))) =
            (cells.first(), cells.get(1), cells.get(2).map(|v| v.parse::<f64>()))
        else {
            continue;
        };
        let entry = out.entry(name.to_string()).or_default();
        match *kind {
            "good" => entry.0 = Some(entry.0.map_or(value, |v: f64| v.max(value))),
            _ => entry.1 = Some(entry.1.map_or(value, |v: f64| v.min(value))),
        }
    }
    out
}

/// The table as the declarations and the records make it, keeping measured values that were
/// not recorded again.
fn updated_table(old: &[Row]) -> Vec<Row> {
    let records = recorded();
    declared()
        .into_iter()
        .map(|d| {
            let previous = old.iter().find(|r| r.name == d.name);
            let keep = |pick: fn(&Row) -> &String| {
                let cell = previous.map_or("not measured".to_string(), |r| pick(r).clone());
                cell.parse::<f64>().map_or(cell, number)
            };
            let (good, broken) = records.get(&d.name).copied().unwrap_or_default();
            Row {
                good: good.map_or_else(|| keep(|r| &r.good), number),
                broken: broken.map_or_else(|| keep(|r| &r.broken), number),
                name: d.name,
                file: d.file,
                metric: d.metric,
                pass: number(d.pass),
                fail: number(d.fail),
                breakage: d.breakage,
            }
        })
        .collect()
}

#[test]
fn the_table_lists_every_bracket_with_its_bars_and_a_value_on_either_side() {
    let path = root().join(TABLE);
    let text = std::fs::read_to_string(&path).unwrap();
    let (before, rows) = table_of(&text);
    let rows = if std::env::var(UPDATE_ENV).is_ok_and(|v| v == "1") {
        assert!(std::env::var_os("CI").is_none(), "{UPDATE_ENV}=1 is refused under CI");
        let rows = updated_table(&rows);
        let after = text[before.len()..].lines().skip(2).skip_while(|l| l.starts_with('|')).collect::<Vec<_>>();
        let mut out = format!("{before}{HEADER}\n|---|---|---|---:|---:|---:|---:|---|\n");
        rows.iter().for_each(|r| out += &format!("{}\n", r.line()));
        after.iter().for_each(|l| out += &format!("{l}\n"));
        std::fs::write(&path, out).unwrap();
        let _ = std::fs::remove_file(bracket::record_path());
        rows
    } else {
        rows
    };
    let declared = declared();
    let mut names = BTreeSet::new();
    for d in &declared {
        assert!(names.insert(d.name.clone()), "two brackets are named {}", d.name);
        assert!(d.pass < d.fail, "{}: the pass bar {} leaves no room below the fail bar {}", d.name, d.pass, d.fail);
        let row = rows.iter().find(|r| r.name == d.name).unwrap_or_else(|| panic!("{TABLE} has no row for {}", d.name));
        let cells = (row.file.as_str(), row.metric.as_str(), row.breakage.as_str());
        assert_eq!(cells, (d.file.as_str(), d.metric.as_str(), d.breakage.as_str()), "{TABLE}: {}'s row", d.name);
        let parse =
            |cell: &str| cell.parse::<f64>().unwrap_or_else(|_| panic!("{TABLE}: {}: {cell} is no number", d.name));
        assert_eq!((parse(&row.pass), parse(&row.fail)), (d.pass, d.fail), "{TABLE}: {}'s bars", d.name);
        assert!(
            parse(&row.good) <= d.pass,
            "{TABLE}: {}: the correct picture's {} is above its pass bar",
            d.name,
            row.good
        );
        assert!(
            parse(&row.broken) >= d.fail,
            "{TABLE}: {}: the broken picture's {} is below its fail bar",
            d.name,
            row.broken
        );
    }
    for row in &rows {
        assert!(names.contains(&row.name), "{TABLE}: {} is no bracket of the tests", row.name);
    }
}

/// A file's functions: name, whether it is a test, and its body (comments and strings out).
fn functions(code: &str) -> Vec<(String, bool, String)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(at) = code[from..].find("fn ").map(|i| i + from) {
        from = at + 3;
        if at > 0 && code[..at].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let name: String = code[from..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        let Some(open) = body_start(&code[from..]).map(|i| i + from) else {
            continue;
        };
        let mut depth = 0;
        let close = code[open..]
            .char_indices()
            .find(|&(_, c)| {
                depth += match c {
                    '{' => 1,
                    '}' => -1,
                    _ => 0,
                };
                depth == 0
            })
            .map_or(code.len(), |(i, _)| open + i);
        let item_start = code[..at].rfind(['}', ';']).map_or(0, |i| i + 1);
        let is_test = code[item_start..at].contains("#[test]");
        out.push((name, is_test, code[open..close].to_string()));
    }
    out
}

/// Where the body of the function whose signature `rest` starts in opens: the first `{`
/// outside the signature's brackets, or `None` for a declaration that ends in `;`.
fn body_start(rest: &str) -> Option<usize> {
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' | '<' => depth += 1,
            ')' | ']' | '>' => depth -= 1,
            '{' if depth <= 0 => return Some(i),
            ';' if depth <= 0 => return None,
            _ => {}
        }
    }
    None
}

/// `code` with the line breaks rustfmt puts in a method chain taken out (`X\n    .good(` reads
/// as `X.good(`).
fn joined_chains(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    for (i, line) in code.lines().enumerate() {
        let trimmed = line.trim_start();
        if i > 0 && !trimmed.starts_with('.') {
            out.push('\n');
        }
        out.push_str(if trimmed.starts_with('.') { trimmed } else { line });
    }
    out
}

/// Whether `code` holds `call` (`NAME.method(`) with `NAME` a whole name, not the end of a
/// longer one.
fn calls(code: &str, call: &str) -> bool {
    code.match_indices(call)
        .any(|(at, _)| !code[..at].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_'))
}

/// Whether `body`, or a function of the same file it calls, passes `holds`.
fn reaches(fns: &[(String, bool, String)], body: &str, holds: &dyn Fn(&str) -> bool) -> bool {
    let mut seen = BTreeSet::new();
    let mut todo = vec![body.to_string()];
    while let Some(b) = todo.pop() {
        if holds(&b) {
            return true;
        }
        for (name, _, callee) in fns {
            if b.contains(&format!("{name}(")) && seen.insert(name.clone()) {
                todo.push(callee.clone());
            }
        }
    }
    false
}

#[test]
fn every_frame_test_checks_a_bracket_on_both_sides_or_asserts_no_match() {
    let declared = declared();
    let listed: BTreeSet<(String, String)> =
        NOT_A_MATCH.iter().map(|(f, t, _)| (f.to_string(), t.to_string())).collect();
    let (mut unbracketed, mut one_sided, mut seen_listed) = (Vec::new(), Vec::new(), BTreeSet::new());
    for (file, text) in test_files().iter().filter(|(_, t)| t.contains("mod common;") || t.contains("mod bracket;")) {
        let code = joined_chains(&source::code_of(text));
        let fns = functions(&code);
        for (name, _, body) in fns.iter().filter(|f| f.1) {
            if !reaches(&fns, body, &|b| RENDERS.iter().any(|r| b.contains(r))) {
                continue;
            }
            let side = |k: &str, side: &str| reaches(&fns, body, &|b| calls(b, &format!("{k}.{side}(")));
            let checked: Vec<_> =
                declared.iter().map(|d| (d.konst.as_str(), side(&d.konst, "good"), side(&d.konst, "broken"))).collect();
            let bracketed = checked.iter().any(|(_, good, broken)| *good || *broken);
            let key = (file.clone(), name.clone());
            if listed.contains(&key) {
                assert!(!bracketed, "{file}: {name} checks a bracket but is listed as asserting no match");
                seen_listed.insert(key);
            } else if !bracketed {
                unbracketed.push(format!("{file}: {name}"));
            }
            // A test checks each of its brackets on a correct and on a broken picture.
            for (k, good, broken) in checked {
                if good != broken {
                    one_sided.push(format!("{file}: {name} checks {k} on one side only"));
                }
            }
        }
    }
    assert!(unbracketed.is_empty(), "frame tests that check no bracket: {unbracketed:#?}");
    assert!(one_sided.is_empty(), "{one_sided:#?}");
    let stale: Vec<_> = listed.difference(&seen_listed).collect();
    assert!(stale.is_empty(), "NOT_A_MATCH lists tests that are gone or draw no frame: {stale:?}");
}

#[test]
fn the_scan_reads_brackets_tests_and_calls() {
    let text = "const X: Bracket = Bracket {\n    name: \"x\",\n    metric: \"m, over the model\",\n    pass: 0.01,\n    fail: 0.03,\n    breakage: \"b\",\n};";
    let d = declared_in("f.rs", text);
    assert_eq!((d[0].konst.as_str(), d[0].name.as_str(), d[0].metric.as_str()), ("X", "x", "m, over the model"));
    assert_eq!((d[0].pass, d[0].fail), (0.01, 0.03));
    let code = source::code_of(
        "fn helper() { X.good(\"a\", 0.0); }\n#[test]\nfn t() { let a = h.render(); helper(); }\n#[test]\nfn u() { h.render(); }",
    );
    let fns = functions(&code);
    assert_eq!(
        fns.iter().map(|f| (f.0.as_str(), f.1)).collect::<Vec<_>>(),
        [("helper", false), ("t", true), ("u", true)]
    );
    let good = |b: &str| calls(b, "X.good(");
    assert!(reaches(&fns, &fns[1].2, &good), "a helper's check counts for its caller");
    assert!(!reaches(&fns, &fns[2].2, &good), "a test without a check is seen");
    assert!(calls(&joined_chains("X\n        .good(1)"), "X.good("), "a chain rustfmt broke is read whole");
    assert!(!calls("MAX.good(1)", "X.good("), "a longer name is not the bracket's");
}
