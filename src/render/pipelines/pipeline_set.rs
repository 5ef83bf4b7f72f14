//! Every pipeline the renderer draws with: each surface-detail technique's for every
//! composition of its shader (material module × lighting model), rasteriser state and, for
//! direct textures, LOD bias; and the virtual textures' feedback pass. The default lighting
//! model's are compiled up front, so that switching techniques is instant (thesis 6.6);
//! another model's when a frame first asks for it.

use std::collections::{HashMap, HashSet};

use anyhow::Result;

use super::shaders::{Composition, FEEDBACK_SHADER, MaterialVariant, ShaderSource};
use super::techniques::{self, Geometry};
use crate::render::base::mesh_gpu;
use crate::render::base::pipeline::{self, RenderPipelineSpec};
use crate::render::materials::feedback;
use crate::render::tess::{displacement, visibility};
use crate::settings::{RenderSettings, SurfaceDetail};

/// Which pipelines a scene draws with: its shaders' composition and a specialisation by
/// pipeline constant: for direct textures, whether their lookups take the LOD bias
/// (`LOD_BIASED` in material_direct.wgsl; the virtual texture's always do); for virtual ones,
/// whether a debug view shows the pages (`VT_DEBUG` in material_vt.wgsl). Code a constant
/// leaves out costs lavapipe nothing, where code behind a uniform branch costs every pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    pub composition: Composition,
    /// `LOD_BIASED` for direct textures, `VT_DEBUG` for virtual ones.
    pub specialised: bool,
}

impl Variant {
    /// The variants of `composition`: with and without its specialisation.
    fn of(composition: Composition) -> impl Iterator<Item = Variant> {
        [false, true].into_iter().map(move |specialised| Variant { composition, specialised })
    }

    /// The fragment stage's pipeline constants.
    fn constants(self, b: &PipelineBuild) -> Vec<(&'static str, f64)> {
        match (self.specialised, self.composition.material) {
            (false, MaterialVariant::Direct) => vec![],
            (true, MaterialVariant::Direct) => vec![("LOD_BIASED", 1.0)],
            (debug, MaterialVariant::Virtual) => {
                [("VT_DEBUG", f64::from(u8::from(debug)))].into_iter().chain(b.vt_constants()).collect()
            }
        }
    }
}

/// How a technique's pipeline rasterises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RasterKey {
    pub wireframe: bool,
    pub cull: bool,
}

impl RasterKey {
    pub fn of(settings: &RenderSettings) -> Self {
        Self { wireframe: settings.wireframe, cull: settings.cull_back_faces }
    }
}

/// The pipeline layouts of one material variant.
pub struct Layouts {
    mesh: wgpu::PipelineLayout,
    /// Uniform mode's domain pass: the tessellated draw's groups and the chunk's (group 3).
    domain: wgpu::PipelineLayout,
    /// Adaptive mode's domain pass: the tessellated draw's groups and adaptive mode's own.
    adaptive_domain: wgpu::PipelineLayout,
    /// The visibility buffer's shading pass: the tessellated draw's groups and the buffer's.
    shade: wgpu::PipelineLayout,
}

impl Layouts {
    /// Both material variants' layouts: the frame's group, the material's (direct or virtual)
    /// and, for tessellated techniques, the draw's own.
    pub fn all(
        device: &wgpu::Device,
        frame: &wgpu::BindGroupLayout,
        (direct, virtual_): (&wgpu::BindGroupLayout, &wgpu::BindGroupLayout),
        [tessellated_draw, domain, adaptive_domain, visibility]: [&wgpu::BindGroupLayout; 4],
    ) -> HashMap<MaterialVariant, Layouts> {
        MaterialVariant::ALL
            .into_iter()
            .map(|v| {
                let material = match v {
                    MaterialVariant::Direct => direct,
                    MaterialVariant::Virtual => virtual_,
                };
                let mesh = pipeline::pipeline_layout(device, "mesh", &[frame, material]);
                let domain =
                    pipeline::pipeline_layout(device, "domain pass", &[frame, material, tessellated_draw, domain]);
                let groups = [frame, material, tessellated_draw, adaptive_domain];
                let adaptive_domain = pipeline::pipeline_layout(device, "adaptive domain pass", &groups);
                let groups = [frame, material, tessellated_draw, visibility];
                let shade = pipeline::pipeline_layout(device, "visibility shading", &groups);
                (v, Layouts { mesh, domain, adaptive_domain, shade })
            })
            .collect()
    }
}

/// What the pipelines are built for: the renderer's shaders, layouts and targets.
pub struct PipelineBuild<'a> {
    pub device: &'a wgpu::Device,
    pub shaders: &'a ShaderSource,
    pub layouts: &'a HashMap<MaterialVariant, Layouts>,
    pub color_format: wgpu::TextureFormat,
    pub samples: u32,
    /// Wireframes are line lists (no POLYGON_MODE_LINE, or forced).
    pub line_list_wireframe: bool,
    /// The renderer's most anisotropic taps (1: trilinear only).
    pub anisotropy: u16,
    /// The page requests come from the separate feedback pass, whose pipelines are then
    /// built (its shader is validated either way).
    pub separate_feedback: bool,
}

impl PipelineBuild<'_> {
    /// The constants of every pipeline that reads a virtual texture (`VT_ISOTROPIC`).
    fn vt_constants(&self) -> [(&'static str, f64); 1] {
        [("VT_ISOTROPIC", f64::from(u8::from(self.anisotropy <= 1)))]
    }
}

/// One shader module the pipelines are made from: a technique's (or, for `None`, the feedback
/// pass's) in one composition.
type ModuleKey = (Composition, Option<SurfaceDetail>);

/// Which vertex-stage height pages the feedback pass asks for besides the pixels' own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FeedbackHeights {
    None,
    /// Uniform displacement's, at the frame's level (`vs_feedback_displaced`).
    Uniform,
    /// Adaptive displacement's, at the level each corner gets from the screen
    /// (`vs_feedback_adaptive`).
    Adaptive,
    /// None, but the pixels ask for the page where their view ray lands instead of their own
    /// (`vs_feedback_ray`, `fs_feedback_ray`), for the techniques that march it.
    Ray,
}

/// One technique's pipeline: its variant and rasteriser state.
type TechniqueKey = (Variant, SurfaceDetail, RasterKey);

/// Which points a tessellated technique's domain pass evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DomainMode {
    /// Uniform mode's: every pattern point of a chunk of patches (`cs_domain`).
    Uniform,
    /// Adaptive mode's: the points the pattern pass emitted (`cs_domain_adaptive`).
    Adaptive,
}

impl DomainMode {
    fn entry(self) -> &'static str {
        match self {
            Self::Uniform => displacement::DOMAIN_ENTRY,
            Self::Adaptive => displacement::ADAPTIVE_DOMAIN_ENTRY,
        }
    }
}

/// One domain pass: its composition, technique and mode (it takes no specialisation, which
/// is the fragment stage's).
type DomainKey = (Composition, SurfaceDetail, DomainMode);

/// A tessellated technique's visibility draw: its composition, technique and culling (its
/// fragment stage reads no material, so it takes no specialisation either).
type VisibleKey = (Composition, SurfaceDetail, bool);

pub struct PipelineSet {
    techniques: HashMap<TechniqueKey, wgpu::RenderPipeline>,
    /// Each tessellated technique's domain passes.
    domains: HashMap<DomainKey, wgpu::ComputePipeline>,
    /// Each tessellated technique's visibility draw and shading pass.
    visible: HashMap<VisibleKey, wgpu::RenderPipeline>,
    shade: HashMap<(Variant, SurfaceDetail), wgpu::RenderPipeline>,
    /// The feedback pass, by culling and which vertex-stage height pages it also asks for.
    feedback: HashMap<(bool, FeedbackHeights), wgpu::RenderPipeline>,
    /// The composed WGSL of each module, so that a reload rebuilds only what changed.
    sources: HashMap<ModuleKey, String>,
    /// The compositions whose modules are made: the default lighting model's from the start,
    /// the others when a frame first asks for them.
    built: HashSet<Composition>,
    /// Compositions whose shaders failed to build since the last reload: frames draw them
    /// with the default lighting model instead of trying again every frame.
    failed: HashSet<Composition>,
    /// Each technique module made. Its pipelines (variants × rasteriser states: 8 a
    /// technique, and a tessellated one's two domain passes) are built one by one when a frame
    /// first draws with them: llvmpipe spends most of a renderer's start-up on pipelines and
    /// keeps every compiled pipeline's code, and a frame draws with at most four.
    modules: HashMap<ModuleKey, wgpu::ShaderModule>,
}

impl PipelineSet {
    /// The shader modules of the default lighting model with either material module, and the
    /// feedback pass's pipelines where the renderer asks through it. Each (composition,
    /// technique) shader module is composed, validated and made once, whatever the variants
    /// and rasteriser states later built from it ([`ensure_pipelines`](Self::ensure_pipelines)).
    pub fn build(b: &PipelineBuild) -> Result<Self> {
        Self::rebuild(b, None).map(|(set, _)| set)
    }

    fn empty() -> Self {
        Self {
            techniques: HashMap::new(),
            domains: HashMap::new(),
            visible: HashMap::new(),
            shade: HashMap::new(),
            feedback: HashMap::new(),
            sources: HashMap::new(),
            built: HashSet::new(),
            failed: HashSet::new(),
            modules: HashMap::new(),
        }
    }

    /// The compositions a renderer starts with.
    fn startup() -> impl Iterator<Item = Composition> {
        MaterialVariant::ALL.into_iter().map(|material| Composition { material, ..Default::default() })
    }

    /// The same compositions as `previous` (or the startup ones) again, taking `previous`'s
    /// pipelines for each module whose composed source has not changed: a reload compiles only
    /// what an edit touched (llvmpipe keeps each compiled pipeline's machine code in memory it
    /// does not hand back). Every composition's shaders are composed and validated, built or
    /// not, so a reload refuses a broken file whichever model it belongs to. Returns the set
    /// and how many modules were made anew.
    pub fn rebuild(b: &PipelineBuild, previous: Option<&PipelineSet>) -> Result<(Self, usize)> {
        let mut composed: HashMap<Composition, Vec<(SurfaceDetail, String)>> = HashMap::new();
        for composition in Composition::all() {
            composed.insert(composition, Self::compose(b, composition)?);
        }
        let mut set = Self::empty();
        let mut made = 0;
        let compositions: Vec<Composition> = match previous {
            Some(p) => p.built.iter().copied().collect(),
            None => Self::startup().collect(),
        };
        for composition in compositions {
            let sources = composed.remove(&composition).unwrap_or_default();
            made += set.add_composition(b, composition, sources, previous);
        }
        // The separate feedback pass lights nothing: one set, built with the default lighting
        // model, where the renderer uses it.
        let composition = Composition { material: MaterialVariant::Virtual, ..Default::default() };
        let source = b.shaders.load_composed(FEEDBACK_SHADER, composition)?;
        let key = (composition, None);
        set.feedback = match previous.filter(|p| p.sources.get(&key) == Some(&source)) {
            Some(p) => p.feedback.clone(),
            None if b.separate_feedback => {
                made += 1;
                b.feedback_pipelines(&pipeline::shader_module(b.device, FEEDBACK_SHADER, &source))
            }
            None => HashMap::new(),
        };
        set.sources.insert(key, source);
        Ok((set, made))
    }

    /// Makes `composition`'s shader modules if no frame has asked for it yet. A failure is
    /// logged once and the composition drawn with the default lighting model until the next
    /// reload.
    pub fn ensure(&mut self, b: &PipelineBuild, composition: Composition) {
        if self.built.contains(&composition) || self.failed.contains(&composition) {
            return;
        }
        let start = std::time::Instant::now();
        match Self::compose(b, composition).map(|sources| self.add_composition(b, composition, sources, None)) {
            Ok(_) => log::info!(
                "shader modules for {} with {:?} textures made in {:.0} ms",
                super::lighting::LightingInfo::of(composition.lighting).name,
                composition.material,
                start.elapsed().as_secs_f64() * 1000.0
            ),
            Err(e) => {
                log::error!("{e:#}; drawing with the default lighting model instead");
                self.failed.insert(composition);
            }
        }
    }

    /// Every technique's shader in `composition`, composed and validated.
    fn compose(b: &PipelineBuild, composition: Composition) -> Result<Vec<(SurfaceDetail, String)>> {
        let gl = b.device.adapter_info().backend == wgpu::Backend::Gl;
        SurfaceDetail::ALL
            .into_iter()
            .map(|detail| {
                let source = b.shaders.load_composed(techniques::info(detail).file, composition)?;
                Ok((detail, if gl { super::shaders::one_sampler_per_texture(source) } else { source }))
            })
            .collect()
    }

    /// The modules of `composition` from its composed `sources`, each taken from `previous`
    /// where its source is unchanged (with the pipelines `previous` had built from it);
    /// returns how many were made anew.
    fn add_composition(
        &mut self,
        b: &PipelineBuild,
        composition: Composition,
        sources: Vec<(SurfaceDetail, String)>,
        previous: Option<&PipelineSet>,
    ) -> usize {
        let mut made = 0;
        for (detail, source) in sources {
            let key = (composition, Some(detail));
            match previous.filter(|p| p.sources.get(&key) == Some(&source)) {
                Some(p) => {
                    let same = |(v, d, _): &TechniqueKey| v.composition == composition && *d == detail;
                    self.techniques.extend(p.techniques.iter().filter(|(k, _)| same(k)).map(|(k, v)| (*k, v.clone())));
                    let same_domain = |(c, d, _): &DomainKey| *c == composition && *d == detail;
                    let domains = p.domains.iter().filter(|(k, _)| same_domain(k));
                    self.domains.extend(domains.map(|(k, v)| (*k, v.clone())));
                    let visible = p.visible.iter().filter(|((c, d, _), _)| *c == composition && *d == detail);
                    self.visible.extend(visible.map(|(k, v)| (*k, v.clone())));
                    let shade = p.shade.iter().filter(|((v, d), _)| v.composition == composition && *d == detail);
                    self.shade.extend(shade.map(|(k, v)| (*k, v.clone())));
                    if let Some(m) = p.modules.get(&key) {
                        self.modules.insert(key, m.clone());
                    }
                }
                None => {
                    made += 1;
                    self.modules.insert(key, pipeline::shader_module(b.device, techniques::info(detail).file, &source));
                }
            }
            self.sources.insert(key, source);
        }
        self.built.insert(composition);
        made
    }

    /// Builds each of `keys`' pipelines that no frame has drawn with yet, and for a
    /// tessellated technique its domain pass in each of `modes`: the key's own, or where its
    /// composition failed to build, the default lighting model's, which frames draw instead
    /// ([`ensure`](Self::ensure) first).
    pub fn ensure_pipelines(
        &mut self,
        b: &PipelineBuild,
        keys: impl IntoIterator<Item = TechniqueKey>,
        modes: &[DomainMode],
    ) {
        for key in keys {
            let key = self.drawn_key(key);
            let (variant, detail, _) = key;
            let Some(module) = self.modules.get(&(variant.composition, Some(detail))) else {
                continue;
            };
            self.techniques.entry(key).or_insert_with(|| b.technique_pipeline(module, key));
            if techniques::info(detail).geometry != Geometry::Tessellated {
                continue;
            }
            for &mode in modes {
                let domain = (variant.composition, detail, mode);
                let material = variant.composition.material;
                self.domains.entry(domain).or_insert_with(|| b.domain_pipeline(module, material, mode));
            }
        }
    }

    /// Builds a tessellated technique's visibility draw (culled or not) and shading pass in
    /// `variant` where no frame has drawn with them yet.
    pub fn ensure_visibility(&mut self, b: &PipelineBuild, variant: Variant, detail: SurfaceDetail, cull: bool) {
        let (variant, detail, _) = self.drawn_key((variant, detail, RasterKey { wireframe: false, cull }));
        let Some(module) = self.modules.get(&(variant.composition, Some(detail))) else {
            return;
        };
        let material = variant.composition.material;
        let visible = (variant.composition, detail, cull);
        self.visible.entry(visible).or_insert_with(|| b.visible_pipeline(module, material, cull));
        self.shade.entry((variant, detail)).or_insert_with(|| {
            let layout = &b.layouts[&material].shade;
            let mut constants = variant.constants(b);
            if material == MaterialVariant::Direct {
                constants.extend([("GRAD_PROBES", 1.0), ("GRAD_MAX_PROBES", f64::from(b.anisotropy))]);
            }
            visibility::shade_pipeline(b.device, layout, module, &constants, b.color_format)
        });
    }

    /// The visibility draw of [`ensure_visibility`](Self::ensure_visibility).
    pub fn visible(&self, variant: Variant, detail: SurfaceDetail, cull: bool) -> &wgpu::RenderPipeline {
        let (variant, detail, _) = self.drawn_key((variant, detail, RasterKey { wireframe: false, cull }));
        &self.visible[&(variant.composition, detail, cull)]
    }

    /// The shading pass of [`ensure_visibility`](Self::ensure_visibility).
    pub fn shade(&self, variant: Variant, detail: SurfaceDetail) -> &wgpu::RenderPipeline {
        let (variant, detail, _) = self.drawn_key((variant, detail, RasterKey { wireframe: false, cull: false }));
        &self.shade[&(variant, detail)]
    }

    /// The pipelines a frame of `detail` in `variant` may draw with: the technique's own, the
    /// mesh technique a tessellated one falls back to on a mesh that cannot have it, and normal
    /// mapping, which height techniques fall back to on materials without height
    /// (`techniques::{mesh_stand_in, for_material}`).
    pub fn frame_keys(
        variant: Variant,
        detail: SurfaceDetail,
        raster: RasterKey,
    ) -> impl Iterator<Item = TechniqueKey> {
        [detail, techniques::mesh_stand_in(detail), SurfaceDetail::NormalMap].map(|d| (variant, d, raster)).into_iter()
    }

    /// Every pipeline of `composition`: each variant, technique and rasteriser state (for a
    /// test that builds them all, with both domain modes).
    pub fn every_key(composition: Composition) -> impl Iterator<Item = TechniqueKey> {
        Variant::of(composition).flat_map(|variant| {
            SurfaceDetail::ALL
                .into_iter()
                .flat_map(move |detail| Self::raster_keys().map(move |raster| (variant, detail, raster)))
        })
    }

    /// The key a frame draws with for `key`: its own, or where its composition failed to
    /// build, the default lighting model's.
    fn drawn_key(&self, (variant, detail, raster): TechniqueKey) -> TechniqueKey {
        if self.built.contains(&variant.composition) {
            return (variant, detail, raster);
        }
        let lighting = crate::settings::LightingModel::default();
        let fallback = Variant { composition: Composition { lighting, ..variant.composition }, ..variant };
        (fallback, detail, raster)
    }

    fn raster_keys() -> impl Iterator<Item = RasterKey> {
        [false, true].into_iter().flat_map(|wireframe| [true, false].map(|cull| RasterKey { wireframe, cull }))
    }

    /// The pipeline, or where its composition failed to build (see [`ensure`](Self::ensure)),
    /// the default lighting model's; built by [`ensure_pipelines`](Self::ensure_pipelines)
    /// before the frame that draws with it is recorded.
    pub fn technique(&self, variant: Variant, detail: SurfaceDetail, raster: RasterKey) -> &wgpu::RenderPipeline {
        &self.techniques[&self.drawn_key((variant, detail, raster))]
    }

    /// A tessellated technique's domain pass in `variant` (or, where its composition failed to
    /// build, the default lighting model's), built with its draw's pipelines.
    pub fn domain(&self, variant: Variant, detail: SurfaceDetail, mode: DomainMode) -> &wgpu::ComputePipeline {
        let (variant, detail, _) = self.drawn_key((variant, detail, RasterKey { wireframe: false, cull: false }));
        &self.domains[&(variant.composition, detail, mode)]
    }

    pub fn feedback(&self, cull: bool, heights: FeedbackHeights) -> &wgpu::RenderPipeline {
        &self.feedback[&(cull, heights)]
    }

    /// The shader files the pipelines are built from, for the reload check.
    pub fn entry_files() -> impl Iterator<Item = &'static str> {
        super::shaders::material_shaders()
    }
}

impl PipelineBuild<'_> {
    fn technique_pipeline(
        &self,
        module: &wgpu::ShaderModule,
        (variant, detail, raster): TechniqueKey,
    ) -> wgpu::RenderPipeline {
        let info = techniques::info(detail);
        let layouts = &self.layouts[&variant.composition.material];
        // A tessellated technique's vertex stage fetches its domain pass's points.
        let (layout, buffers) = match info.geometry {
            Geometry::Mesh => (&layouts.mesh, [Some(mesh_gpu::VERTEX_LAYOUT)]),
            Geometry::Tessellated => (&layouts.mesh, [Some(crate::render::tess::displaced_points::DOMAIN_LAYOUT)]),
        };
        let vertex = info.vertex;
        let line_list = raster.wireframe && self.line_list_wireframe;
        RenderPipelineSpec {
            layout,
            module,
            vertex,
            buffers: &buffers,
            fragment: info.fragment,
            constants: &variant.constants(self),
            primitive: pipeline::primitive_state(raster.wireframe, raster.cull, line_list),
            targets: &[Some(pipeline::opaque_target(self.color_format))],
            samples: self.samples,
        }
        .build(self.device)
    }

    /// The visibility draw: the domain pass's points into the visibility targets.
    fn visible_pipeline(
        &self,
        module: &wgpu::ShaderModule,
        material: MaterialVariant,
        cull: bool,
    ) -> wgpu::RenderPipeline {
        RenderPipelineSpec {
            layout: &self.layouts[&material].mesh,
            module,
            vertex: visibility::DRAW_VERTEX,
            buffers: &[Some(crate::render::tess::displaced_points::VISIBLE_LAYOUT)],
            fragment: visibility::DRAW_FRAGMENT,
            constants: &[],
            primitive: pipeline::primitive_state(false, cull, false),
            targets: &visibility::draw_targets(),
            samples: self.samples,
        }
        .build(self.device)
    }

    fn domain_pipeline(
        &self,
        module: &wgpu::ShaderModule,
        material: MaterialVariant,
        mode: DomainMode,
    ) -> wgpu::ComputePipeline {
        let layouts = &self.layouts[&material];
        let layout = match mode {
            DomainMode::Uniform => &layouts.domain,
            DomainMode::Adaptive => &layouts.adaptive_domain,
        };
        // Default constants, as a vertex stage gets them: the specialisations are the
        // fragment stage's.
        pipeline::compute_pipeline_in(self.device, "domain pass", layout, module, mode.entry())
    }

    fn feedback_pipelines(
        &self,
        module: &wgpu::ShaderModule,
    ) -> HashMap<(bool, FeedbackHeights), wgpu::RenderPipeline> {
        let layout = &self.layouts[&MaterialVariant::Virtual].mesh;
        let mut out = HashMap::new();
        let welded: &[Option<wgpu::VertexBufferLayout>] =
            &[Some(mesh_gpu::VERTEX_LAYOUT), Some(displacement::WELD_LOD_LAYOUT)];
        for cull in [true, false] {
            let mesh = &[Some(mesh_gpu::VERTEX_LAYOUT)];
            for heights in
                [FeedbackHeights::None, FeedbackHeights::Uniform, FeedbackHeights::Adaptive, FeedbackHeights::Ray]
            {
                let (vertex, buffers, fragment): (&str, &[Option<wgpu::VertexBufferLayout>], &str) = match heights {
                    FeedbackHeights::None => ("vs_feedback", mesh, "fs_feedback"),
                    FeedbackHeights::Uniform => ("vs_feedback_displaced", welded, "fs_feedback"),
                    FeedbackHeights::Adaptive => ("vs_feedback_adaptive", welded, "fs_feedback"),
                    FeedbackHeights::Ray => ("vs_feedback_ray", mesh, "fs_feedback_ray"),
                };
                let spec = RenderPipelineSpec {
                    layout,
                    module,
                    vertex,
                    buffers,
                    fragment,
                    constants: &self.vt_constants(),
                    primitive: pipeline::primitive_state(false, cull, false),
                    targets: &[Some(pipeline::opaque_target(feedback::FORMAT))],
                    samples: 1,
                };
                out.insert((cull, heights), spec.build(self.device));
            }
        }
        out
    }
}

/// How wireframes are drawn on this adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireframeMode {
    /// `PolygonMode::Line` on the triangle list.
    PolygonLine,
    /// A line list of every triangle edge, for adapters without POLYGON_MODE_LINE.
    LineList,
}
