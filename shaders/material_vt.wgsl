// A material's maps through the software virtual texture (group 1): the same functions as
// material_direct.wgsl, answered from four physical caches that share one slot layout, found
// through a page table that always leads to a resident page. Rust side: src/render/materials/virtual_texture.rs
// (resources) and src/vt/ (residency, streaming).
//
// Every texture read here is at level 0 of a one-level texture: the mip is chosen by address.
// (lavapipe takes one level for several lanes when the level varies, see height_atlas.rs.)
// The feedback pass of the techniques that march the view ray marches it as they do.
#include "parallax_march.wgsl"

const VT_PAYLOAD: u32 = 128u;
const VT_BORDER: u32 = 4u;
const VT_STORED: u32 = 136u;

// Levels `table` holds: `render::materials::virtual_texture::TABLE_LEVELS`.
const VT_TABLE_LEVELS: u32 = 24u;
// A page-table entry: the slot's column and row in the cache (VT_TABLE_SLOT_BITS each) and,
// from VT_TABLE_LEVEL_SHIFT up, the level of the page the slot holds.
// `render::materials::virtual_texture::{TABLE_SLOT_BITS, TABLE_LEVEL_SHIFT}`.
const VT_TABLE_SLOT_BITS: u32 = 12u;
const VT_TABLE_LEVEL_SHIFT: u32 = 24u;
// A page request: the page's column and row (VT_FEEDBACK_PAGE_BITS each), from
// VT_FEEDBACK_LEVEL_SHIFT up its level, and VT_FEEDBACK_VALID, which zeros (no request) lack.
// `render::materials::feedback::{PAGE_BITS, LEVEL_SHIFT, VALID}`.
const VT_FEEDBACK_PAGE_BITS: u32 = 13u;
const VT_FEEDBACK_LEVEL_SHIFT: u32 = 26u;
const VT_FEEDBACK_VALID: u32 = 0x80000000u;

// One page request of the main pass: the page word and the virtual texture's id, as the
// separate feedback pass's texels hold them. Rust twin: `render::materials::feedback::PageRequest`.
struct PageRequest {
    page: u32,
    texture: u32,
}

// The main pass's page requests, one slot per tile (`frame.feedback_tile`), cleared to zeros
// before the pass. Lines marked "in-pass feedback" are left out for an adapter that cannot
// write storage from fragments or force early depth tests (src/render/pipelines/shaders.rs).
@group(0) @binding(3) var<storage, read_write> page_requests: array<PageRequest>; // in-pass feedback

// This fragment's slot in `page_requests`, where it is the pixel of its tile that asks this
// frame (-1: it asks nothing); whether it asks for the vertex stage's height page instead of
// its own lookup's, and that lookup's mip (set by `material_fragment`).
var<private> vt_request_slot: i32 = -1;
var<private> vt_request_heights: bool = false;
var<private> vt_height_mip: f32 = -1.0;

// Where one level's page table lies in `page_table`, and its page grid: the lookups compute
// the grid (`vt_page`); the field fills the element to the 16 bytes a uniform array's
// stride takes, with the value a reader expects. Rust twin: `render::materials::virtual_texture::VtTableLevel`.
struct VtTableLevel {
    origin: vec2<u32>,
    pages: vec2<u32>,
}

// Rust twin: `render::materials::virtual_texture::VtUniforms`.
struct VtUniforms {
    // Multiplied by the specular map.
    specular_color: vec3<f32>,
    // Mip levels added to every lookup while the working set exceeds the cache.
    lod_bias: f32,
    // Level-0 size in texels.
    size: vec2<u32>,
    levels: u32,
    // Cache slots per row (for the Rust side: page-table entries hold a slot's column and
    // row already).
    slots_per_row: u32,
    // The cache textures' size in texels.
    cache_size: vec2<f32>,
    // 1 when the texture clamps at its edges; else it repeats.
    clamp_edges: u32,
    // This texture's id in the feedback.
    feedback_id: u32,
    // The most anisotropic probes a lookup takes.
    max_probes: u32,
    // Uniform arrays of structs start on 16 bytes.
    @align(16) table: array<VtTableLevel, VT_TABLE_LEVELS>,
}

@group(1) @binding(0) var<uniform> vt: VtUniforms;
@group(1) @binding(1) var color_cache: texture_2d<f32>;
@group(1) @binding(2) var normal_cache: texture_2d<f32>;
@group(1) @binding(3) var specular_cache: texture_2d<f32>;
@group(1) @binding(4) var height_cache: texture_2d<f32>;
// Entry per page and level: the resident slot's column and row in the cache (12 bits each)
// and, above them, the level of the page it holds.
@group(1) @binding(5) var page_table: texture_2d<u32>;
// Bilinear, clamped, no mips: filtering never leaves a slot because pages carry borders.
@group(1) @binding(6) var vt_sampler: sampler;

// Pipeline constants, so that lavapipe runs only the code a pipeline needs: there every
// sample site in a shader costs each pixel whether its branch is taken or not, and a loop
// whose count is not a constant costs more than its iterations.
// The debug views' code, only in their own pipelines.
override VT_DEBUG: bool = false;
// The renderer filters trilinearly only (anisotropy 1): every lookup takes one probe, so the
// probe loops fold to one iteration.
override VT_ISOTROPIC: bool = false;

fn vt_level_size(level: u32) -> vec2<u32> {
    return max(vt.size >> vec2<u32>(level), vec2<u32>(1u));
}

fn vt_wrap(uv: vec2<f32>) -> vec2<f32> {
    if vt.clamp_edges != 0u {
        return clamp(uv, vec2<f32>(0.0), vec2<f32>(0.99999994));
    }
    return uv - floor(uv);
}

// The page under `uv` at `level`, by its page grid (`vt::layout::Layout::level_pages`,
// computed rather than read from `vt.table`: a per-pixel index into a uniform array is a
// gather lane by lane on a CPU adapter).
fn vt_page(uv: vec2<f32>, level: u32) -> vec2<u32> {
    let size = vt_level_size(level);
    let p = vec2<u32>(uv * vec2<f32>(size) / f32(VT_PAYLOAD));
    return min(p, (size + (VT_PAYLOAD - 1u)) / VT_PAYLOAD - 1u);
}

struct VtHit {
    slot: u32,
    // The level of the page in the slot: `level` itself or a coarser fallback.
    level: u32,
    // That page's place in its level's grid.
    page: vec2<u32>,
}

// One lookup: the slot holding `uv` at `level`, or its nearest resident ancestor.
fn vt_find(uv: vec2<f32>, level: u32) -> VtHit {
    return vt_find_page(vt_page(uv, level), level);
}

// `vt_find` of the page at `level` that `vt_page` gave.
fn vt_find_page(page: vec2<u32>, level: u32) -> VtHit {
    let e = textureLoad(page_table, vec2<i32>(vt.table[level].origin + page), 0).r;
    var hit: VtHit;
    hit.slot = e & ((1u << VT_TABLE_LEVEL_SHIFT) - 1u);
    hit.level = max(e >> VT_TABLE_LEVEL_SHIFT, level);
    hit.page = page >> vec2<u32>(hit.level - level);
    return hit;
}

// A slot's column and row, as the page table stores them, to texels.
fn vt_slot_origin(slot: u32) -> vec2<u32> {
    return vec2<u32>(slot & ((1u << VT_TABLE_SLOT_BITS) - 1u), slot >> VT_TABLE_SLOT_BITS) * VT_STORED;
}

// Screen-space derivatives of the virtual uv, and what an anisotropic filter makes of them:
// probes along the footprint's major axis, each the size of its minor axis.
struct VtGrad {
    // The major axis in uv units, and how many probes share it.
    axis: vec2<f32>,
    probes: u32,
    lod: f32,
}

fn vt_grad(uv: vec2<f32>) -> VtGrad {
    return vt_grad_from(dpdx(uv), dpdy(uv));
}

// `vt_grad` from given screen-space derivatives of the uv.
fn vt_grad_from(dx: vec2<f32>, dy: vec2<f32>) -> VtGrad {
    let size = vec2<f32>(vt.size);
    let lx = length(dx * size);
    let ly = length(dy * size);
    let major = max(max(lx, ly), 1e-6);
    let minor = max(min(lx, ly), 1e-6);
    let probes = min(ceil(major / minor), f32(vt.max_probes));
    var g: VtGrad;
    g.axis = select(dy, dx, lx >= ly);
    // At least one, even where the derivatives are degenerate.
    g.probes = select(max(u32(probes), 1u), 1u, VT_ISOTROPIC);
    g.lod = log2(major / f32(g.probes)) + vt.lod_bias + frame.lod_offset + frame.lod_bias;
    return g;
}

// Where in the cache probe `i` of a lookup through `hit` reads: probes spread along the
// footprint's major axis, averaged by the caller. Anisotropic filtering is done here rather
// than by the sampler because neighbouring pixels may read pages in unrelated slots, and a
// sampler's own footprint logic (llvmpipe's) then reaches across slots. Every probe uses the
// page found for the centre; one that would leave its border is held at the border's edge,
// which only shortens the footprint of the most anisotropic lookups near page edges (no
// branch, so no second lookup for every SIMD lane).
fn vt_probe(uv: vec2<f32>, hit: VtHit, g: VtGrad, i: u32) -> vec2<f32> {
    let size = vec2<f32>(vt_level_size(hit.level));
    let base = vec2<f32>(hit.page * VT_PAYLOAD);
    let reach = f32(VT_BORDER) - 0.5;
    let probe = uv + g.axis * ((f32(i) + 0.5) / f32(g.probes) - 0.5);
    let t = clamp(probe * size - base, vec2<f32>(-reach), vec2<f32>(f32(VT_PAYLOAD) + reach));
    return (vec2<f32>(vt_slot_origin(hit.slot)) + t + f32(VT_BORDER)) / vt.cache_size;
}

// The two mip levels a trilinear lookup blends: x the finer, y the coarser, z the coarser's
// weight (0 when the finer alone will do).
fn vt_levels(g: VtGrad) -> vec3<f32> {
    let last = f32(vt.levels - 1u);
    let m = clamp(g.lod, 0.0, last);
    let l0 = floor(m);
    let w = select(m - l0, 0.0, l0 >= last || m - l0 < 1.0 / 256.0);
    return vec3<f32>(l0, min(l0 + 1.0, last), w);
}

// One level of `material_texels`, from its page lookup: every map at each probe.
fn vt_texels_at(uv: vec2<f32>, hit: VtHit, g: VtGrad, with_normal: bool) -> MaterialTexels {
    var t: MaterialTexels;
    for (var i = 0u; i < g.probes; i++) {
        let p = vt_probe(uv, hit, g, i);
        t.color += textureSampleLevel(color_cache, vt_sampler, p, 0.0).rgb;
        if with_normal {
            t.normal += textureSampleLevel(normal_cache, vt_sampler, p, 0.0).xyz;
        }
        let s = textureSampleLevel(specular_cache, vt_sampler, p, 0.0);
        t.specular += s.rgb;
        t.roughness += s.a;
    }
    let k = 1.0 / f32(g.probes);
    t.color *= k;
    t.normal *= k;
    t.specular *= k;
    t.roughness *= k;
    return t;
}

// Where the fragment is, and the mip displacement's vertex stage read heights at (negative:
// none): picks whether this pixel writes its tile's page request this frame. The pixel turns
// each frame, from a different start in each tile, so every pixel asks within
// `feedback_tile`² frames. Under displacement, every other tile asks for the vertex stage's
// height page: that lookup has no pixels of its own, and its mip can be finer than any the
// pixels want.
fn material_fragment(position: vec4<f32>, height_mip: f32) {
    let n = frame.feedback_tile;
    if n == 0u {
        return;
    }
    // The tile is a power of two a side, so shifts and masks stand in for divisions, which
    // a SIMD fragment stage on a CPU (llvmpipe) runs lane by lane.
    let shift = countTrailingZeros(n);
    let pixel = vec2<u32>(position.xy);
    let tile = pixel >> vec2<u32>(shift);
    var h = tile.x * 0x8da6b343u ^ tile.y * 0xd8163841u;
    h = (h ^ (h >> 15u)) * 0x2c1b3c6du;
    let local = pixel & vec2<u32>(n - 1u);
    if ((h + frame.feedback_frame) & (n * n - 1u)) == ((local.y << shift) | local.x) {
        vt_request_slot = i32(tile.y * frame.feedback_tiles_x + tile.x);
    }
    vt_request_heights = frame.feedback_vertex_heights != 0u && height_mip >= 0.0
        && ((tile.x + tile.y + frame.feedback_frame) & 1u) == 1u;
    vt_height_mip = height_mip;
}

// Writes this fragment's page request, where it asks: the finer trilinear level's `page` of
// a lookup at `uv`, or the vertex stage's height page there.
fn vt_request(uv: vec2<f32>, level: u32, page: vec2<u32>) {
    if vt_request_slot >= 0 {
        let heights = vt_height_level(vt_height_mip);
        let word = select(vt_request_word(level, page), vt_request_word(heights, vt_page(uv, heights)), vt_request_heights);
        page_requests[vt_request_slot] = PageRequest(word, vt.feedback_id); // in-pass feedback
    }
}

// The fragment-stage maps at `uv`, trilinear and anisotropic, sharing the derivatives, the
// levels and the page lookups (the maps share one slot layout). `with_normal` is a constant
// at every call, so the normal cache is read only where shaded.
fn material_texels(uv_in: vec2<f32>, with_normal: bool) -> MaterialTexels {
    return material_texels_grad(uv_in, dpdx(uv_in), dpdy(uv_in), with_normal);
}

// `material_texels` with the footprint of given derivatives (a uv that jumps between pixels,
// as a parallax march's does, takes its surface's).
fn material_texels_grad(uv_in: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>, with_normal: bool) -> MaterialTexels {
    let g = vt_grad_from(dx, dy);
    let uv = vt_wrap(uv_in);
    let l = vt_levels(g);
    let level = u32(l.x);
    let page = vt_page(uv, level);
    vt_request(uv, level, page);
    var t = vt_texels_at(uv, vt_find_page(page, level), g, with_normal);
    if l.z > 0.0 {
        let c = vt_texels_at(uv, vt_find(uv, u32(l.y)), g, with_normal);
        t.color = mix(t.color, c.color, l.z);
        t.normal = mix(t.normal, c.normal, l.z);
        t.specular = mix(t.specular, c.specular, l.z);
        t.roughness = mix(t.roughness, c.roughness, l.z);
    }
    if VT_DEBUG {
        t.color = vt_debug_color(uv, g);
    }
    t.specular *= vt.specular_color;
    return t;
}

// One level of `height_cross`: the centre's page serves all four taps, which lie within one
// level-0 texel of it and so inside its border.
fn vt_heights_at(uv: vec2<f32>, level: u32, g: VtGrad) -> vec4<f32> {
    let hit = vt_find(uv, level);
    let d = 1.0 / vec2<f32>(vt.size);
    var h = vec4<f32>(0.0);
    for (var i = 0u; i < g.probes; i++) {
        h.x += textureSampleLevel(height_cache, vt_sampler, vt_probe(uv + vec2<f32>(d.x, 0.0), hit, g, i), 0.0).r;
        h.y += textureSampleLevel(height_cache, vt_sampler, vt_probe(uv - vec2<f32>(d.x, 0.0), hit, g, i), 0.0).r;
        h.z += textureSampleLevel(height_cache, vt_sampler, vt_probe(uv + vec2<f32>(0.0, d.y), hit, g, i), 0.0).r;
        h.w += textureSampleLevel(height_cache, vt_sampler, vt_probe(uv - vec2<f32>(0.0, d.y), hit, g, i), 0.0).r;
    }
    return h / f32(g.probes);
}

// Heights one level-0 texel to either side of `uv`: (+u, −u, +v, −v), for bump mapping.
fn height_cross(uv_in: vec2<f32>) -> vec4<f32> {
    return height_cross_grad(uv_in, dpdx(uv_in), dpdy(uv_in));
}

// `height_cross` with the footprint of given derivatives.
fn height_cross_grad(uv_in: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> vec4<f32> {
    let g = vt_grad_from(dx, dy);
    let uv = vt_wrap(uv_in);
    let l = vt_levels(g);
    let a = vt_heights_at(uv, u32(l.x), g);
    if l.z > 0.0 {
        return mix(a, vt_heights_at(uv, u32(l.y), g), l.z);
    }
    return a;
}

// The debug views: a colour per mip level, or per page, of what the finer trilinear tap reads.
fn vt_debug_color(uv: vec2<f32>, g: VtGrad) -> vec3<f32> {
    let level = u32(clamp(floor(g.lod), 0.0, f32(vt.levels - 1u)));
    let hit = vt_find(uv, level);
    if frame.vt_debug == 1u {
        let palette = array<vec3<f32>, 8>(
            vec3<f32>(0.9, 0.1, 0.1), vec3<f32>(0.95, 0.55, 0.1), vec3<f32>(0.9, 0.9, 0.1), vec3<f32>(0.2, 0.8, 0.2),
            vec3<f32>(0.1, 0.8, 0.8), vec3<f32>(0.2, 0.3, 0.95), vec3<f32>(0.6, 0.2, 0.9), vec3<f32>(0.9, 0.9, 0.9),
        );
        return palette[hit.level % 8u];
    }
    var h = hit.page.x * 0x8da6b343u ^ hit.page.y * 0xd8163841u ^ hit.level * 0xcb1ab31fu;
    h = (h ^ (h >> 15u)) * 0x2c1b3c6du;
    h = h ^ (h >> 12u);
    return vec3<f32>(f32(h & 0xffu), f32((h >> 8u) & 0xffu), f32((h >> 16u) & 0xffu)) / 255.0 * 0.8 + 0.2;
}

fn height_size() -> vec2<f32> {
    return vec2<f32>(vt.size);
}

// A level-`hit.level` height texel by index; indices one past the page's payload land in its
// border.
fn vt_height_texel(hit: VtHit, i: vec2<i32>) -> f32 {
    let s = clamp(i - vec2<i32>(hit.page * VT_PAYLOAD) + i32(VT_BORDER), vec2<i32>(0), vec2<i32>(i32(VT_STORED) - 1));
    return textureLoad(height_cache, vec2<i32>(vt_slot_origin(hit.slot)) + s, 0).r;
}

fn vt_height_bilinear(uv: vec2<f32>, level: u32) -> f32 {
    let hit = vt_find(uv, level);
    let x = uv * vec2<f32>(vt_level_size(hit.level)) - 0.5;
    let i = vec2<i32>(floor(x));
    let f = x - floor(x);
    let h00 = vt_height_texel(hit, i);
    let h10 = vt_height_texel(hit, i + vec2<i32>(1, 0));
    let h01 = vt_height_texel(hit, i + vec2<i32>(0, 1));
    let h11 = vt_height_texel(hit, i + vec2<i32>(1, 1));
    return mix(mix(h00, h10, f.x), mix(h01, h11, f.x), f.y);
}

// Vertex-stage height at an explicit mip, filtered by hand from texel loads so that every
// invocation evaluating a shared point gets the same bits. The LOD biases coarsen it too, so
// that an oversubscribed cache sheds geometric detail as well as texture detail.
fn height_exact(uv_in: vec2<f32>, mip: f32) -> f32 {
    let uv = vt_wrap(uv_in);
    let last = f32(vt.levels - 1u);
    let m = clamp(mip + vt.lod_bias + frame.lod_bias, 0.0, last);
    let l0 = floor(m);
    let a = vt_height_bilinear(uv, u32(l0));
    let l1 = min(l0 + 1.0, last);
    return mix(a, vt_height_bilinear(uv, u32(l1)), m - l0);
}

// The separate feedback pass (where the main pass writes no requests): the page this pixel's
// finest lookup wants and the virtual texture's id; the clear value 0 means none. Under
// displacement, one pixel of each 2×2 block asks instead for the page the vertex stage reads
// heights from there and one for the next coarser level (its trilinear partner).
@fragment
fn fs_feedback(in: FeedbackOut) -> @location(0) vec2<u32> {
    let quad = (u32(in.clip.x) & 1u) | ((u32(in.clip.y) & 1u) << 1u);
    let heights = frame.feedback_vertex_heights != 0u && quad >= 2u;
    return feedback_request(in.uv, vt_grad(in.uv), heights, in.height_mip + f32(quad & 1u));
}

// The request for a lookup at `uv_in` of footprint `g`, or with `heights` for the vertex
// stage's height lookup there at `height_mip`.
fn feedback_request(uv_in: vec2<f32>, g: VtGrad, heights: bool, height_mip: f32) -> vec2<u32> {
    let uv = vt_wrap(uv_in);
    var level = u32(clamp(floor(g.lod), 0.0, f32(vt.levels - 1u)));
    if heights {
        level = vt_height_level(height_mip);
    }
    return vec2<u32>(vt_request_word(level, vt_page(uv, level)), vt.feedback_id);
}

// The finer level the vertex stage's height lookup at `height_mip` reads (`height_exact`).
fn vt_height_level(height_mip: f32) -> u32 {
    return u32(clamp(floor(height_mip + vt.lod_bias + frame.lod_bias), 0.0, f32(vt.levels - 1u)));
}

// A page request as the feedback carries it.
fn vt_request_word(level: u32, page: vec2<u32>) -> u32 {
    return (level << VT_FEEDBACK_LEVEL_SHIFT) | (page.y << VT_FEEDBACK_PAGE_BITS) | page.x | VT_FEEDBACK_VALID;
}

// The techniques that march the view ray ask for the page where it lands, the heights on the
// way being coarser or at it.
@fragment
fn fs_feedback_ray(in: FeedbackRayOut) -> @location(0) vec2<u32> {
    let view = normalize(in.view);
    let mip = max(parallax_mip(in.uv) - frame.lod_offset, 0.0);
    let hit = parallax_march(in.uv, view, mip, parallax_steps(view), true);
    return feedback_request(hit.uv, vt_grad(in.uv), false, -1.0);
}
