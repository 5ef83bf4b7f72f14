//! What a soak run reports, its failures and its text summary.

use super::*;

/// A change on the path, as the report lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathEvent {
    pub frame: u64,
    pub change: String,
}

/// Virtual texture counters, summed over every scene the run loaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct VtTotals {
    /// Cache slots of each scene's material.
    pub slots: u32,
    /// Pages the feedback asked for that were not resident.
    pub page_faults: u64,
    pub uploads: u64,
    /// Pages pushed out of a full cache to make room for another.
    pub evictions: u64,
    pub max_lod_bias: f32,
}

/// The process's page faults (from `/proc/self/stat`; `None` off Linux).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OsPageFaults {
    pub minor: u64,
    pub major: u64,
}

/// Frame times, in milliseconds, from the start of a frame's changes to the end of its
/// readback and virtual texture update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameTimes {
    pub mean_ms: f64,
    pub p50_ms: f64,
    pub p95_ms: f64,
    pub max_ms: f64,
    pub slowest_frame: u64,
}

impl FrameTimes {
    /// Mean, median, 95th percentile and slowest of `times` (milliseconds per frame).
    pub fn of(times: &[f64]) -> Self {
        let mut sorted = times.to_vec();
        sorted.sort_by(f64::total_cmp);
        let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        let (slowest, max_ms) =
            times.iter().enumerate().fold((0, 0.0), |(bi, bm), (i, &m)| if m > bm { (i, m) } else { (bi, bm) });
        FrameTimes {
            mean_ms: times.iter().sum::<f64>() / times.len() as f64,
            p50_ms: quantile(0.5),
            p95_ms: quantile(0.95),
            max_ms,
            slowest_frame: slowest as u64 + 1,
        }
    }
}

/// The broken shader edit and what came of it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShaderEditReport {
    pub frame: u64,
    pub file: String,
    pub breakage: String,
    /// naga refused the edited sources (checked apart from the reload).
    pub edit_invalid: bool,
    /// The renderer's reload refused the edit and kept the old shaders.
    pub reload_refused: bool,
    /// Frames drawn after the refused reload with the old shaders, and how many of them came
    /// out blank (a single colour).
    pub frames_on_old_shaders: u64,
    pub blank_frames_on_old_shaders: u64,
    pub restored_frame: Option<u64>,
    /// The reload after the file was put back succeeded.
    pub restored_reload_ok: bool,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PathCounts {
    pub technique_switches: u64,
    pub level_changes: u64,
    pub resizes: u64,
    pub model_reloads: u64,
    pub material_reloads: u64,
    /// Scenes loaded and uploaded, the first one and the returns to the start included.
    pub scene_loads: u64,
    pub shader_reloads: u64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SoakReport {
    pub frames: u64,
    pub seed: u64,
    pub adapter: String,
    pub min_size: u32,
    pub max_size: u32,
    pub msaa: u32,
    pub max_triangles: u64,
    /// Setup (device, renderer, first scene) before the first frame.
    pub setup_s: f64,
    /// The frames, reloads included.
    pub run_s: f64,
    pub fps: f64,
    pub frame_times: FrameTimes,
    /// wgpu validation (uncaptured) errors over the whole run, setup included: must be 0.
    pub validation_errors: u64,
    /// The first few of them.
    pub error_samples: Vec<String>,
    /// Memory after frame [`RSS_FRAME`] (absent for shorter runs) and after the last frame.
    pub memory_at_rss_frame: Option<MemorySample>,
    pub memory_end: MemorySample,
    /// Every reading, the first and the last included (see [`memory_frames`]).
    pub memory_readings: Vec<MemorySample>,
    pub memory_growth: MemoryGrowth,
    /// The process's peak resident set (`VmHWM`).
    pub rss_peak_bytes: Option<u64>,
    pub gpu_allocated_peak_bytes: Option<u64>,
    pub vt: VtTotals,
    pub os_page_faults: Option<OsPageFaults>,
    pub counts: PathCounts,
    pub max_triangles_drawn: u64,
    /// Frames drawn with fewer triangles than asked for (the renderer's own budget).
    pub tess_clamped_frames: u64,
    /// Frames (not in wireframe) that came out a single colour.
    pub blank_frames: Vec<u64>,
    pub shader_edit: Option<ShaderEditReport>,
    /// [`path_checksum`] of the path, in hex: equal for equal seeds.
    pub path_checksum: String,
    pub path: Vec<PathEvent>,
}

impl SoakReport {
    /// What went wrong; empty when the soak passed.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.validation_errors > 0 {
            f.push(format!(
                "{} wgpu validation error(s), the first: {}",
                self.validation_errors,
                self.error_samples.first().map_or("", String::as_str)
            ));
        }
        let g = &self.memory_growth;
        if let (true, Some(p)) = (g.checked, g.judged_percent())
            && p > g.limit_percent
        {
            f.push(format!(
                "memory ({}) grew {p:.2} % from the first third of the run to the last, lowest reading \
                 against lowest reading (limit {} %)",
                g.judged, g.limit_percent
            ));
        }
        if let (true, Some(p)) = (g.checked, g.objects_percent())
            && p > g.limit_percent
        {
            f.push(format!(
                "the device's live objects grew {p:.2} % from the first third of the run to the last, lowest \
                 count against lowest count (limit {} %)",
                g.limit_percent
            ));
        }
        if !self.blank_frames.is_empty() {
            f.push(format!("frame(s) {:?} came out blank", self.blank_frames));
        }
        if let Some(s) = &self.shader_edit {
            if !s.edit_invalid {
                f.push(format!("the broken edit of {} passed naga's validation", s.file));
            }
            if !s.reload_refused {
                f.push(format!("the shader reload took the broken {}", s.file));
            }
            if s.blank_frames_on_old_shaders > 0 || s.frames_on_old_shaders == 0 {
                f.push("frames did not go on with the old shaders after the refused reload".to_string());
            }
            if !s.restored_reload_ok {
                f.push(format!("the shaders did not reload after {} was put back", s.file));
            }
        }
        f
    }

    /// A readable block for the terminal.
    pub fn summary(&self) -> String {
        let lines = [self.run_lines(), self.memory_lines(), self.path_lines()].concat();
        lines.iter().map(|l| format!("{l}\n")).collect()
    }

    /// The run: what it was, its time and its validation errors.
    fn run_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        let mut line = |l: String| lines.push(l);
        line(format!(
            "soak: {} frames, seed {}, {}, targets {}..={} px, {}× MSAA, {} VT slots, at most {} displaced triangles",
            self.frames,
            self.seed,
            self.adapter,
            self.min_size,
            self.max_size,
            self.msaa,
            self.vt.slots,
            self.max_triangles
        ));
        let t = &self.frame_times;
        line(format!(
            "  time        {:.1} s for the frames ({:.2} fps) after {:.1} s of setup; frame ms: mean {:.0}, p50 {:.0}, \
             p95 {:.0}, max {:.0} (frame {})",
            self.run_s, self.fps, self.setup_s, t.mean_ms, t.p50_ms, t.p95_ms, t.max_ms, t.slowest_frame
        ));
        line(format!("  validation  {} wgpu error(s)", self.validation_errors));
        lines
    }

    /// Memory at frame `RSS_FRAME` and at the end, its growth, and the GPU's bytes.
    fn memory_lines(&self) -> Vec<String> {
        let mib = |b: u64| b as f64 / f64::from(1u32 << 20);
        let opt_mib = |b: Option<u64>| b.map_or("n/a".to_string(), |b| format!("{:.1} MiB", mib(b)));
        let mut lines = Vec::new();
        let mut line = |l: String| lines.push(l);
        let g = &self.memory_growth;
        let pct = |p: Option<f64>| p.map_or(String::new(), |p| format!(" ({p:+.2} %)"));
        let at = |f: fn(&MemorySample) -> Option<u64>| {
            format!("{} → {}", opt_mib(self.memory_at_rss_frame.as_ref().and_then(f)), opt_mib(f(&self.memory_end)))
        };
        line(format!(
            "  memory      frame {RSS_FRAME} → end: RSS {}{}, trimmed {}{}, heap in use {}{}, held by tessera {}{}; \
             peak RSS {}",
            at(|m| m.rss_bytes),
            pct(g.end_to_end.rss),
            at(|m| m.rss_trimmed_bytes),
            pct(g.end_to_end.rss_trimmed),
            at(|m| m.heap_bytes),
            pct(g.end_to_end.heap),
            at(MemorySample::held_bytes),
            pct(g.end_to_end.held),
            opt_mib(self.rss_peak_bytes)
        ));
        self.growth_lines().into_iter().for_each(&mut line);
        let gpu = |m: &MemorySample| {
            format!(
                "textures {:.2} MiB (scene {:.2} + target {:.2}), scene buffers {:.2} MiB, device allocator {}",
                mib(m.scene_texture_bytes + m.target_texture_bytes),
                mib(m.scene_texture_bytes),
                mib(m.target_texture_bytes),
                mib(m.scene_buffer_bytes),
                opt_mib(m.gpu_allocated_bytes)
            )
        };
        if let Some(m) = &self.memory_at_rss_frame {
            line(format!("  GPU @{:<6}  {}", m.frame, gpu(m)));
        }
        line(format!(
            "  GPU @end     {}; allocator peak {}",
            gpu(&self.memory_end),
            opt_mib(self.gpu_allocated_peak_bytes)
        ));
        lines
    }

    /// The growth floor to floor, of each quantity and of the one judged.
    fn growth_lines(&self) -> Vec<String> {
        let opt_mib = |b: u64| format!("{:.1} MiB", b as f64 / f64::from(1u32 << 20));
        let g = &self.memory_growth;
        let mut lines = Vec::new();
        let mut line = |l: String| lines.push(l);
        let f = &g.floor_to_floor;
        let pct = |p: Option<f64>| p.map_or("n/a".to_string(), |p| format!("{p:+.2} %"));
        line(format!(
            "  floors      lowest reading, first third of the run → last third: RSS {}, trimmed {}, heap in use {}, \
             held by tessera {}",
            pct(f.rss),
            pct(f.rss_trimmed),
            pct(f.heap),
            pct(f.held)
        ));
        let floors = g.floors.map_or(String::new(), |(a, b)| format!(" ({} → {})", opt_mib(a), opt_mib(b)));
        line(format!(
            "  growth      {}",
            match (g.judged_percent(), g.checked) {
                (Some(p), true) =>
                    format!("{} {p:+.2} % floor to floor{floors}, limit {} %", g.judged, g.limit_percent),
                (Some(p), false) => {
                    format!(
                        "{} {p:+.2} % floor to floor{floors}, not judged under {RSS_CHECK_MIN_FRAMES} frames",
                        g.judged
                    )
                }
                (None, _) => format!("not measured (no reading at frame {RSS_FRAME})"),
            }
        ));
        if let Some(l) = self.objects_line() {
            line(l);
        }
        lines
    }

    /// The device's live objects at frame [`RSS_FRAME`] and at the end, and their growth floor
    /// to floor, where the backend counts them.
    fn objects_line(&self) -> Option<String> {
        let (a, b) = (self.memory_at_rss_frame?.gpu_objects?, self.memory_end.gpu_objects?);
        let kinds = [
            ("buffers", a.buffers, b.buffers),
            ("views", a.texture_views, b.texture_views),
            ("samplers", a.samplers, b.samplers),
            ("bind groups", a.bind_groups, b.bind_groups),
            ("shader modules", a.shader_modules, b.shader_modules),
            ("render pipelines", a.render_pipelines, b.render_pipelines),
            ("compute pipelines", a.compute_pipelines, b.compute_pipelines),
            ("all", a.total(), b.total()),
        ];
        let counts: Vec<String> = kinds.iter().map(|(k, a, b)| format!("{k} {a} → {b}")).collect();
        let growth = self.memory_growth.objects_percent().map_or("n/a".to_string(), |p| format!("{p:+.2} %"));
        Some(format!("  objects     frame {RSS_FRAME} → end: {}; floor to floor {growth}", counts.join(", ")))
    }

    /// What the path did: the virtual texture, page faults, switches, frames, the shader edit,
    /// and the verdict.
    fn path_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        let mut line = |l: String| lines.push(l);
        line(format!(
            "  VT          {} page faults, {} uploads, {} evictions, LOD bias up to {}",
            self.vt.page_faults, self.vt.uploads, self.vt.evictions, self.vt.max_lod_bias
        ));
        if let Some(p) = self.os_page_faults {
            line(format!("  OS faults   {} minor, {} major", p.minor, p.major));
        }
        let c = &self.counts;
        line(format!(
            "  path        {} technique switches, {} level changes, {} resizes, {} model and {} material reloads \
             ({} scene loads), {} shader reloads; checksum {}",
            c.technique_switches,
            c.level_changes,
            c.resizes,
            c.model_reloads,
            c.material_reloads,
            c.scene_loads,
            c.shader_reloads,
            self.path_checksum
        ));
        line(format!(
            "  frames      up to {} triangles, {} clamped by the renderer's budget, {} blank",
            self.max_triangles_drawn,
            self.tess_clamped_frames,
            self.blank_frames.len()
        ));
        match &self.shader_edit {
            Some(e) => line(format!(
                "  shaders     frame {}: {} in {} {} by naga, reload {}; {} frame(s) on the old shaders ({} blank); \
                 put back at frame {}: reload {}",
                e.frame,
                e.breakage,
                e.file,
                if e.edit_invalid { "refused" } else { "accepted" },
                if e.reload_refused { "refused" } else { "TAKEN" },
                e.frames_on_old_shaders,
                e.blank_frames_on_old_shaders,
                e.restored_frame.map_or("-".to_string(), |f| f.to_string()),
                if e.restored_reload_ok { "ok" } else { "FAILED" }
            )),
            None => line("  shaders     no broken edit (the run is too short)".to_string()),
        }
        let failures = self.failures();
        if failures.is_empty() {
            line("  result      ok".to_string());
        } else {
            line(format!("  result      FAILED: {}", failures.join("; ")));
        }
        lines
    }
}
