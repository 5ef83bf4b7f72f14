//! `tessera bench --report DIR`: every bench mode in turn, each run as it runs alone (Table 7.1
//! with its adaptive rows, `--adaptive`, `--vt`, `--techniques`), written into one folder as
//! Markdown and JSON beside the adapter's name, features and limits: a GPU's whole table from
//! one command.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use super::{BenchOptions, BenchVt, ModeOutput};
use crate::gpu::GpuContext;

/// Makes one mode's options from the report's own.
type ModeEdit = fn(&mut BenchOptions);

/// The report's parts, in the order they run: the file stem, the title, and its options. Only
/// the `vt` part compares textures; `--vt off` still takes Table 7.1 from plain textures.
const MODES: [(&str, &str, ModeEdit); 4] = [
    ("table-7.1", "Table 7.1, with the adaptive row", |o| o.vt = table_textures(o.vt)),
    ("adaptive", "Adaptive against uniform tessellation (`bench --adaptive`)", |o| {
        (o.adaptive, o.vt) = (true, table_textures(o.vt));
    }),
    ("vt", "Virtual against direct textures (`bench --vt`)", |o| o.vt = BenchVt::Compare),
    ("techniques", "Every technique, cost against quality (`bench --techniques`)", |o| {
        (o.techniques, o.vt) = (true, table_textures(o.vt));
    }),
];

/// The textures a part other than `vt` runs with: as asked, but never the comparison.
fn table_textures(vt: BenchVt) -> BenchVt {
    if vt == BenchVt::Compare { BenchVt::On } else { vt }
}

/// The adapter the report ran on: what it is and what it allows.
#[derive(Serialize, Debug)]
pub struct AdapterReport {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    pub features: Vec<String>,
    /// Every `wgpu::Limits` field the device was created with, by name.
    pub limits: Vec<(String, u64)>,
}

impl AdapterReport {
    pub fn of(gpu: &GpuContext) -> Self {
        let info = gpu.adapter.get_info();
        let features = gpu.device.features().iter_names().map(|(name, _)| name.to_string()).collect();
        Self {
            name: info.name,
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver,
            driver_info: info.driver_info,
            features,
            limits: limit_fields(&gpu.device.limits()),
        }
    }

    fn markdown(&self) -> String {
        let mut out = format!(
            "## Adapter\n\n{} ({}, {}), driver {} {}\n\nFeatures: {}\n\n| limit | value |\n|---|---:|\n",
            self.name,
            self.backend,
            self.device_type,
            self.driver,
            self.driver_info,
            self.features.join(", ")
        );
        for (name, value) in &self.limits {
            out += &format!("| {name} | {value} |\n");
        }
        out
    }
}

/// `wgpu::Limits`' fields by name, read from its `Debug` form (every field is an integer; the
/// crate derives `Serialize` only behind a feature this project does not build).
fn limit_fields(limits: &wgpu::Limits) -> Vec<(String, u64)> {
    let text = format!("{limits:?}");
    let body = text.split_once('{').and_then(|(_, rest)| rest.rsplit_once('}')).map_or("", |(body, _)| body);
    body.split(',')
        .filter_map(|field| {
            let (name, value) = field.split_once(':')?;
            Some((name.trim().to_string(), value.trim().parse().ok()?))
        })
        .collect()
}

/// Runs every mode with `args`' shared options (frames, runs, size, MSAA, models) and writes
/// `DIR/report.md`, `DIR/report.json` and each part's own pair. A folder that exists is
/// refused without `--force`.
pub fn run(args: &BenchOptions, dir: &Path) -> Result<()> {
    if dir.exists() && !args.force {
        bail!("{}: exists; pass --force to write the report into it", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot make the folder", dir.display()))?;
    let adapter = AdapterReport::of(&GpuContext::headless()?);
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))
    };
    let mut markdown = format!("# tessera bench --report\n\n{}\n\n{}\n", options_line(args), adapter.markdown());
    let mut json = serde_json::Map::new();
    json.insert("adapter".into(), serde_json::to_value(&adapter)?);
    for (stem, title, mode) in MODES {
        let mut options = BenchOptions { report: None, json: None, plot: None, ..args.clone() };
        mode(&mut options);
        let started = std::time::Instant::now();
        let ModeOutput { markdown: part, json: value } = super::run_mode(&options)?;
        let seconds = started.elapsed().as_secs_f64();
        eprintln!("bench --report: {title} in {seconds:.0} s");
        write(&format!("{stem}.md"), &format!("{part}\n"))?;
        write(&format!("{stem}.json"), &(serde_json::to_string_pretty(&value)? + "\n"))?;
        markdown += &format!("\n## {title}\n\nRan in {seconds:.0} s.\n\n{part}\n");
        json.insert(stem.into(), value);
    }
    write("adapter.md", &adapter.markdown())?;
    write("report.md", &markdown)?;
    write("report.json", &(serde_json::to_string_pretty(&json)? + "\n"))?;
    println!("{markdown}");
    eprintln!("bench --report: wrote {}", dir.join("report.md").display());
    Ok(())
}

/// The options every part ran with, in the words of the command line.
fn options_line(args: &BenchOptions) -> String {
    let or_default = |v: Option<u32>, what: &str| v.map_or(format!("{what} by default"), |v| format!("{what} {v}"));
    let models = if args.models.is_empty() {
        "each mode's own models".to_string()
    } else {
        args.models.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
    };
    format!(
        "Options: {}{}, {}, {}×{}, {}× MSAA wanted, anisotropy {}, Table 7.1 {}; models: {models}.",
        if args.quick { "--quick, " } else { "" },
        or_default(args.frames, "frames"),
        or_default(args.runs, "runs"),
        args.width.map_or("default width".to_string(), |w| w.to_string()),
        args.height.map_or("default height".to_string(), |h| h.to_string()),
        args.msaa,
        args.anisotropy,
        if args.vt == BenchVt::Off { "from plain textures" } else { "through the virtual texture" },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_part_runs_its_own_mode_whatever_vt_asks() {
        for asked in [BenchVt::On, BenchVt::Off, BenchVt::Compare] {
            let base = BenchOptions { quick: true, vt: asked, ..Default::default() };
            for (stem, _, edit) in MODES {
                let mut o = base.clone();
                edit(&mut o);
                let compares = o.vt == BenchVt::Compare;
                assert_eq!(
                    (compares, o.adaptive, o.techniques),
                    (stem == "vt", stem == "adaptive", stem == "techniques"),
                    "{stem} with {asked:?}"
                );
                if stem == "table-7.1" && asked != BenchVt::Compare {
                    assert_eq!(o.vt, asked, "Table 7.1 keeps --vt {asked:?}");
                }
            }
        }
    }

    #[test]
    fn every_limit_is_read_by_name() {
        let limits = wgpu::Limits::default();
        let fields = limit_fields(&limits);
        let get = |name: &str| fields.iter().find(|(n, _)| n == name).map(|f| f.1);
        assert_eq!(get("max_bind_groups"), Some(u64::from(limits.max_bind_groups)));
        assert_eq!(get("max_buffer_size"), Some(limits.max_buffer_size));
        assert_eq!(get("max_storage_buffer_binding_size"), Some(limits.max_storage_buffer_binding_size));
        // Every field of the Debug form parsed: as many values as names.
        assert_eq!(fields.len(), format!("{limits:?}").matches(':').count());
    }
}
