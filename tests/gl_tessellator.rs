//! Holds the CPU tessellators (`tessera::tess::pattern`, the uniform one the displacement draws
//! with, and `tessera::tess::general`, every level and spacing) to a real OpenGL tessellator.
//! Mesa's llvmpipe, driven headless through EGL, tessellates triangle patches
//! (`layout(triangles, SPACING, ccw)`) and hands `gl_TessCoord` back through transform
//! feedback. Both must give the same triangles, as point sets up to Mesa's fixed-point error,
//! wound the same way.
//!
//! Needs no GPU, X server or window, but these Debian packages, which CI must install:
//! `libegl1` (the GLVND loader, libEGL.so.1), `libegl-mesa0` (Mesa's EGL vendor library) and
//! `libgl1-mesa-dri` (llvmpipe). Without them the test fails at once and names the missing one.

mod common;

use std::collections::HashMap;
use std::ffi::{CStr, c_char, c_void};
use std::fmt::{Display, Write as _};

use common::tess_cases::cases;
use glow::HasContext;
use khronos_egl as egl;
use tessera::tess::general::{Spacing, TessLevels, tessellate};
use tessera::tess::pattern::{MAX_LEVEL, TessPattern};

/// A triangle as the barycentric weights of its three points.
type Tri = [[f64; 3]; 3];

/// Twice the 1.5 · 64² triangles of a level-64 patch, so an implementation that emits too many
/// shows up in the count instead of being cut off at the buffer's end.
const CAPACITY: u32 = 3 * 64 * 64;
const FLOATS_PER_TRIANGLE: usize = 9;

const VERTEX_SHADER: &str = "#version 450 core
void main() { gl_Position = vec4(0.0); }
";
const CONTROL_SHADER: &str = "#version 450 core
layout(vertices = 3) out;
uniform float level;
void main() {
    gl_TessLevelOuter[0] = level;
    gl_TessLevelOuter[1] = level;
    gl_TessLevelOuter[2] = level;
    gl_TessLevelInner[0] = level;
}
";
const EVALUATION_SHADER: &str = "#version 450 core
layout(triangles, equal_spacing, ccw) in;
out vec3 tc;
void main() { tc = gl_TessCoord; }
";

const EGL_PLATFORM_DEVICE_EXT: egl::Enum = 0x313F;
type QueryDevices = unsafe extern "system" fn(egl::Int, *mut *mut c_void, *mut egl::Int) -> egl::Boolean;
type QueryDeviceString = unsafe extern "system" fn(*mut c_void, egl::Int) -> *const c_char;

/// Per-coordinate tolerance at level `n`. Mesa's tessellator (the D3D11 reference one) works in
/// 16.16 fixed point and puts the k-th point of an edge at k · round(2¹⁶/n): the rounding of the
/// reciprocal grows to n/4 units of 2⁻¹⁶ by the middle of an edge, and w = 1 − u − v carries
/// the errors of both u and v. So a flat 2e-5 is far too tight: llvmpipe is off by up to 2.6e-4
/// (level 53), inside this bound of (n/2 + 4) · 2⁻¹⁶ (4.7e-4 there). Distinct pattern points
/// are at least 2/(3n) ≥ 0.01 apart in some weight, so no point can snap to a wrong one.
fn tolerance(n: u32) -> f64 {
    (f64::from(n) / 2.0 + 4.0) / 65536.0
}

#[test]
fn cpu_pattern_matches_mesa_tessellator() {
    let mesa = Mesa::new().unwrap_or_else(|e| panic!("{e}"));
    let mut failures = Vec::new();
    let mut triangles = 0;
    for n in 1..=MAX_LEVEL {
        let gl = mesa.tessellate(n).unwrap_or_else(|e| panic!("{}, level {n}: {e}", mesa.renderer));
        let cmp =
            Comparison::new(format!("level {n}"), tolerance(n), &gl, &TessPattern::new(n).barycentric_triangles());
        triangles += gl.len();
        if !cmp.matches() {
            failures.push(cmp);
        }
    }
    if failures.is_empty() {
        println!("{}: all {MAX_LEVEL} levels match the CPU pattern ({triangles} triangles)", mesa.renderer);
        return;
    }
    let mut msg = format!(
        "the CPU pattern differs from {} at {} of {MAX_LEVEL} levels (tolerance (n/2 + 4)·2⁻¹⁶ per weight; points \
         are (gl_TessCoord.x, .y, .z); ccw is counter-clockwise in the (x, y) plane)\n",
        mesa.renderer,
        failures.len()
    );
    // The first few levels in detail, a few more in a line each, the rest by number: enough to
    // fix the reference by, short enough to read.
    for (i, f) in failures.iter().take(8).enumerate() {
        f.describe(&mut msg, i < 3);
    }
    if failures.len() > 8 {
        let rest: Vec<String> = failures[8..].iter().map(|f| f.label.clone()).collect();
        let _ = writeln!(msg, "{} differ too", rest.join(", "));
    }
    panic!("{msg}");
}

/// Patches drawn together, each tagged with its number. Measured: at 256 patches a draw,
/// llvmpipe hands back the triangles of large random patches mixed between patches; at 16 a
/// draw every patch matches.
const BATCH: usize = 16;

#[test]
fn general_tessellator_matches_mesa_for_every_small_combination_and_random_fractional_levels() {
    let mesa = Mesa::new().unwrap_or_else(|e| panic!("{e}"));
    let general = mesa.general().unwrap_or_else(|e| panic!("{}: {e}", mesa.renderer));
    let mut failures = Vec::new();
    let (mut patches, mut triangles) = (0, 0);
    for spacing in Spacing::ALL {
        let cases = cases(spacing);
        for batch in cases.chunks(BATCH) {
            let gl = general.tessellate(&mesa.gl, spacing, batch).unwrap_or_else(|e| panic!("{}: {e}", mesa.renderer));
            for (levels, gl) in batch.iter().zip(gl) {
                let max = levels.outer.iter().chain([&levels.inner]).fold(1f32, |m, &l| m.max(l));
                let label = format!("{} {:?} inner {}", spacing.glsl(), levels.outer, levels.inner);
                let cpu = tessellate(*levels, spacing).barycentric_triangles();
                let cmp = Comparison::new(label, tolerance(max.ceil().min(64.0) as u32), &gl, &cpu);
                triangles += gl.len();
                if !cmp.matches() {
                    failures.push(cmp);
                }
            }
            patches += batch.len();
        }
    }
    // Negative controls: the comparison must tell another spacing, and outer levels given to
    // the wrong edges, from GL's own.
    let odd = TessLevels { outer: [3.3, 5.6, 2.2], inner: 4.4 };
    let gl = &general.tessellate(&mesa.gl, Spacing::FractionalOdd, &[odd]).expect("GL tessellates")[0];
    let other_spacing = tessellate(odd, Spacing::FractionalEven).barycentric_triangles();
    let rotated =
        tessellate(TessLevels { outer: [5.6, 2.2, 3.3], ..odd }, Spacing::FractionalOdd).barycentric_triangles();
    for (what, cpu) in [("another spacing", other_spacing), ("rotated outer levels", rotated)] {
        assert!(!Comparison::new(what.into(), tolerance(6), gl, &cpu).matches(), "{what} passed for GL's pattern");
    }
    if failures.is_empty() {
        println!("{}: all {patches} patches match the general CPU tessellator ({triangles} triangles)", mesa.renderer);
        return;
    }
    let mut msg = format!(
        "the general CPU tessellator differs from {} on {} of {patches} patches\n",
        mesa.renderer,
        failures.len()
    );
    for (i, f) in failures.iter().take(8).enumerate() {
        f.describe(&mut msg, i < 3);
    }
    panic!("{msg}");
}

/// One patch's GL output against the CPU pattern.
struct Comparison {
    label: String,
    gl_count: usize,
    cpu_count: usize,
    only_gl: Vec<Tri>,
    only_cpu: Vec<Tri>,
    /// GL points with no CPU point within the tolerance.
    stray: Vec<[f64; 3]>,
    /// Triangles with the same three points but the opposite orientation.
    wound_differently: usize,
    gl_ccw: usize,
    cpu_ccw: usize,
}

impl Comparison {
    fn new(label: String, tol: f64, gl: &[Tri], cpu: &[Tri]) -> Self {
        let points = Points::new(cpu);
        let exact = |t: &Tri| t.map(|p| points.nearest(p, 0.0).expect("every CPU point is among the CPU points"));
        // CPU triangles by their point set, as a multiset so that duplicates cannot hide.
        let mut unmatched: HashMap<[usize; 3], Vec<usize>> = HashMap::new();
        for (i, t) in cpu.iter().enumerate() {
            unmatched.entry(sorted(exact(t))).or_default().push(i);
        }

        let (mut only_gl, mut stray, mut wound_differently) = (Vec::new(), Vec::new(), 0);
        for t in gl {
            let ids = t.map(|p| points.nearest(p, tol));
            for (p, id) in t.iter().zip(ids) {
                if id.is_none() && !stray.contains(p) {
                    stray.push(*p);
                }
            }
            let [Some(a), Some(b), Some(c)] = ids else {
                only_gl.push(*t);
                continue;
            };
            match unmatched.get_mut(&sorted([a, b, c])).and_then(Vec::pop) {
                Some(i) if rotated_to_min([a, b, c]) != rotated_to_min(exact(&cpu[i])) => wound_differently += 1,
                Some(_) => {}
                None => only_gl.push(*t),
            }
        }
        let mut only_cpu: Vec<Tri> = unmatched.into_values().flatten().map(|i| cpu[i]).collect();
        // Both lists by centroid, so that the first few of each lie near the same patch corner
        // and show the same spot both ways.
        let by_centroid = |a: &Tri, b: &Tri| centroid(b).partial_cmp(&centroid(a)).expect("weights are not NaN");
        only_gl.sort_by(by_centroid);
        only_cpu.sort_by(by_centroid);
        Self {
            label,
            gl_count: gl.len(),
            cpu_count: cpu.len(),
            only_gl,
            only_cpu,
            stray,
            wound_differently,
            gl_ccw: gl.iter().filter(|t| signed_area(t) > 0.0).count(),
            cpu_ccw: cpu.iter().filter(|t| signed_area(t) > 0.0).count(),
        }
    }

    fn matches(&self) -> bool {
        self.gl_count == self.cpu_count
            && self.only_gl.is_empty()
            && self.only_cpu.is_empty()
            && self.stray.is_empty()
            && self.wound_differently == 0
    }

    /// One line, and with `detail` the first few differing triangles and stray points.
    fn describe(&self, out: &mut String, detail: bool) {
        let _ = writeln!(
            out,
            "{}: {} triangles from GL, {} from the CPU; {} only in GL, {} only in the CPU, {} GL points off \
             the CPU points, {} wound differently (ccw: GL {}/{}, CPU {}/{})",
            self.label,
            self.gl_count,
            self.cpu_count,
            self.only_gl.len(),
            self.only_cpu.len(),
            self.stray.len(),
            self.wound_differently,
            self.gl_ccw,
            self.gl_count,
            self.cpu_ccw,
            self.cpu_count,
        );
        if !detail {
            return;
        }
        const FEW: usize = 4;
        for (label, tris) in [("only in GL: ", &self.only_gl), ("only in CPU:", &self.only_cpu)] {
            for t in tris.iter().take(FEW) {
                let _ = writeln!(out, "  {label} [{}, {}, {}]", point(t[0]), point(t[1]), point(t[2]));
            }
        }
        for p in self.stray.iter().take(FEW) {
            let _ = writeln!(out, "  GL point off the CPU points: {}", point(*p));
        }
    }
}

/// The CPU pattern's distinct points, sorted by their first weight for range lookups.
struct Points(Vec<[f64; 3]>);

impl Points {
    fn new(tris: &[Tri]) -> Self {
        let mut points: Vec<[f64; 3]> = tris.iter().flatten().copied().collect();
        points.sort_by(|a, b| a.partial_cmp(b).expect("weights are not NaN"));
        points.dedup();
        Self(points)
    }

    /// The point nearest `p` in the max norm, if it lies within `tol`.
    fn nearest(&self, p: [f64; 3], tol: f64) -> Option<usize> {
        let start = self.0.partition_point(|q| q[0] < p[0] - tol);
        (start..self.0.len())
            .take_while(|&i| self.0[i][0] <= p[0] + tol)
            .map(|i| (i, (0..3).map(|k| (self.0[i][k] - p[k]).abs()).fold(0.0, f64::max)))
            .filter(|&(_, d)| d <= tol)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }
}

fn sorted(mut ids: [usize; 3]) -> [usize; 3] {
    ids.sort_unstable();
    ids
}

/// A triangle's cyclic order, whichever point it starts at.
fn rotated_to_min(ids: [usize; 3]) -> [usize; 3] {
    let first = (0..3).min_by_key(|&i| ids[i]).expect("three points");
    [0, 1, 2].map(|k| ids[(first + k) % 3])
}

/// Twice the signed area in the (u, v) = (x, y) plane: positive when counter-clockwise.
fn signed_area(t: &Tri) -> f64 {
    let [a, b, c] = t;
    (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
}

fn centroid(t: &Tri) -> [f64; 3] {
    [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0)
}

fn point(p: [f64; 3]) -> String {
    format!("({:.6}, {:.6}, {:.6})", p[0], p[1], p[2])
}

fn install(package: &str, problem: impl Display) -> String {
    format!("{problem}; install the Debian package {package} (the test needs libegl1, libegl-mesa0, libgl1-mesa-dri)")
}

/// A headless OpenGL 4.5 core context on Mesa's software EGL device, with the tessellation
/// program bound and transform feedback set up. The context stays current on the test's
/// thread for the value's life, which is all that the unsafe GL calls on `gl` ask for.
struct Mesa {
    renderer: String,
    gl: glow::Context,
    level: Option<glow::UniformLocation>,
    feedback: glow::Buffer,
    query: glow::Query,
    egl: egl::DynamicInstance<egl::EGL1_5>,
    display: egl::Display,
    context: egl::Context,
}

impl Mesa {
    fn new() -> Result<Self, String> {
        // SAFETY: libEGL.so.1 is the system's EGL loader, which implements the EGL API.
        let egl = unsafe { egl::DynamicInstance::<egl::EGL1_5>::load_required() }
            .map_err(|e| install("libegl1", format_args!("cannot load libEGL.so.1 with EGL 1.5: {e}")))?;
        let display = software_display(&egl)?;
        egl.initialize(display).map_err(|e| {
            install("libgl1-mesa-dri", format_args!("eglInitialize fails on Mesa's software device, no llvmpipe: {e}"))
        })?;
        egl.bind_api(egl::OPENGL_API)
            .map_err(|e| install("libegl-mesa0", format_args!("EGL offers no desktop OpenGL: {e}")))?;
        // SURFACE_TYPE 0 accepts configs without window surfaces, since nothing is ever shown.
        let config = egl
            .choose_first_config(display, &[egl::RENDERABLE_TYPE, egl::OPENGL_BIT, egl::SURFACE_TYPE, 0, egl::NONE])
            .ok()
            .flatten()
            .ok_or_else(|| install("libgl1-mesa-dri", "Mesa's software EGL device offers no OpenGL config"))?;
        let attribs = [
            egl::CONTEXT_MAJOR_VERSION,
            4,
            egl::CONTEXT_MINOR_VERSION,
            5,
            egl::CONTEXT_OPENGL_PROFILE_MASK,
            egl::CONTEXT_OPENGL_CORE_PROFILE_BIT,
            egl::NONE,
        ];
        let context = egl.create_context(display, config, None, &attribs).map_err(|e| {
            install("libgl1-mesa-dri", format_args!("llvmpipe gives no OpenGL 4.5 core context (tessellation): {e}"))
        })?;
        egl.make_current(display, None, None, Some(context)).map_err(|e| {
            install("libegl-mesa0", format_args!("cannot make a context current without a surface: {e}"))
        })?;
        // SAFETY: the context is current on this thread, and the loader returns its entry points.
        let gl = unsafe {
            glow::Context::from_loader_function(|name| {
                egl.get_proc_address(name).map_or(std::ptr::null(), |f| f as *const c_void)
            })
        };
        let (renderer, max_level) = unsafe {
            let renderer = format!(
                "{}, OpenGL {}",
                gl.get_parameter_string(glow::RENDERER),
                gl.get_parameter_string(glow::VERSION)
            );
            (renderer, gl.get_parameter_i32(glow::MAX_TESS_GEN_LEVEL))
        };
        if gl.version().major < 4 || max_level < MAX_LEVEL as i32 {
            let problem = format!("{renderer} lacks tessellation up to level {MAX_LEVEL} (its maximum: {max_level})");
            return Err(install("libgl1-mesa-dri", problem));
        }
        let (level, feedback, query) = unsafe { setup(&gl) }.map_err(|e| format!("{renderer}: {e}"))?;
        Ok(Self { renderer, gl, level, feedback, query, egl, display, context })
    }

    /// The triangles of one patch at level `n`, as GL emits them.
    fn tessellate(&self, n: u32) -> Result<Vec<Tri>, String> {
        let gl = &self.gl;
        let count = unsafe {
            gl.uniform_1_f32(self.level.as_ref(), n as f32);
            gl.begin_query(glow::PRIMITIVES_GENERATED, self.query);
            gl.begin_transform_feedback(glow::TRIANGLES);
            gl.draw_arrays(glow::PATCHES, 0, 3);
            gl.end_transform_feedback();
            gl.end_query(glow::PRIMITIVES_GENERATED);
            gl.get_query_parameter_u32(self.query, glow::QUERY_RESULT)
        };
        if count > CAPACITY {
            return Err(format!("GL generated {count} triangles, more than the {CAPACITY} the buffer holds"));
        }
        let mut floats = vec![0f32; count as usize * FLOATS_PER_TRIANGLE];
        let error = unsafe {
            gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(self.feedback));
            gl.get_buffer_sub_data(glow::TRANSFORM_FEEDBACK_BUFFER, 0, bytemuck::cast_slice_mut(&mut floats));
            gl.get_error()
        };
        if error != glow::NO_ERROR {
            return Err(format!("GL error {error:#x}"));
        }
        let weights = |t: &[f32], v: usize| [0, 1, 2].map(|k| f64::from(t[3 * v + k]));
        Ok(floats.chunks_exact(FLOATS_PER_TRIANGLE).map(|t| [0, 1, 2].map(|v| weights(t, v))).collect())
    }
}

impl Drop for Mesa {
    fn drop(&mut self) {
        let _ = self.egl.make_current(self.display, None, None, None);
        let _ = self.egl.destroy_context(self.display, self.context);
        let _ = self.egl.terminate(self.display);
    }
}

// Each patch carries its number in its vertices: llvmpipe runs a long draw in chunks, and
// gl_PrimitiveID restarts with each.
const GENERAL_VERTEX_SHADER: &str = "#version 450 core
layout(location = 0) in vec4 levels;
layout(location = 1) in float id;
out vec4 lv;
out float vid;
void main() { lv = levels; vid = id; gl_Position = vec4(0.0); }
";
const GENERAL_CONTROL_SHADER: &str = "#version 450 core
layout(vertices = 3) out;
in vec4 lv[];
in float vid[];
patch out float pid;
void main() {
    pid = vid[0];
    gl_TessLevelOuter[0] = lv[0].x;
    gl_TessLevelOuter[1] = lv[0].y;
    gl_TessLevelOuter[2] = lv[0].z;
    gl_TessLevelInner[0] = lv[0].w;
}
";
/// `SPACING` is replaced by each spacing's GLSL name.
const GENERAL_EVALUATION_SHADER: &str = "#version 450 core
layout(triangles, SPACING, ccw) in;
patch in float pid;
out vec3 tc;
out float patch_id;
void main() { tc = gl_TessCoord; patch_id = pid; }
";
/// Per vertex of the feedback: `tc` and `patch_id`.
const GENERAL_FLOATS_PER_VERTEX: usize = 4;

/// Programs that take each patch's levels from its vertices, one per spacing.
struct General {
    programs: HashMap<Spacing, glow::Program>,
    vertex_array: glow::VertexArray,
    levels: glow::Buffer,
    feedback: glow::Buffer,
}

impl Mesa {
    fn general(&self) -> Result<General, String> {
        let gl = &self.gl;
        // SAFETY: the context is current on this thread for `self`'s life.
        unsafe {
            let mut programs = HashMap::new();
            for spacing in Spacing::ALL {
                let evaluation = GENERAL_EVALUATION_SHADER.replace("SPACING", spacing.glsl());
                let shaders = [
                    (glow::VERTEX_SHADER, GENERAL_VERTEX_SHADER),
                    (glow::TESS_CONTROL_SHADER, GENERAL_CONTROL_SHADER),
                    (glow::TESS_EVALUATION_SHADER, evaluation.as_str()),
                ];
                programs.insert(spacing, program(gl, &shaders, &["tc", "patch_id"])?);
            }
            let vertex_array = gl.create_vertex_array()?;
            let levels = gl.create_buffer()?;
            gl.bind_vertex_array(Some(vertex_array));
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(levels));
            gl.enable_vertex_attrib_array(0);
            gl.vertex_attrib_pointer_f32(0, 4, glow::FLOAT, false, 20, 0);
            gl.enable_vertex_attrib_array(1);
            gl.vertex_attrib_pointer_f32(1, 1, glow::FLOAT, false, 20, 16);
            let feedback = gl.create_buffer()?;
            Ok(General { programs, vertex_array, levels, feedback })
        }
    }
}

impl General {
    /// Each patch's triangles, as GL emits them for `spacing`.
    fn tessellate(
        &self,
        gl: &glow::Context,
        spacing: Spacing,
        patches: &[TessLevels],
    ) -> Result<Vec<Vec<Tri>>, String> {
        let vertices: Vec<f32> = patches
            .iter()
            .enumerate()
            .flat_map(|(i, l)| [l.outer[0], l.outer[1], l.outer[2], l.inner, i as f32].repeat(3))
            .collect();
        // Room for the most a patch can make (6144 inside, 3 × 64 more at the transition),
        // with a margin so that too many shows up in the count.
        let capacity = patches.len() * 2 * 6400;
        let bytes = capacity * 3 * GENERAL_FLOATS_PER_VERTEX * size_of::<f32>();
        // SAFETY: the context is current on this thread (`Mesa`), and every buffer is sized for
        // what GL writes or reads.
        let (count, floats) = unsafe {
            gl.use_program(Some(self.programs[&spacing]));
            gl.bind_vertex_array(Some(self.vertex_array));
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.levels));
            gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, bytemuck::cast_slice(&vertices), glow::STREAM_DRAW);
            gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(self.feedback));
            gl.buffer_data_size(glow::TRANSFORM_FEEDBACK_BUFFER, bytes as i32, glow::STREAM_READ);
            gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, Some(self.feedback));
            let query = gl.create_query()?;
            gl.begin_query(glow::PRIMITIVES_GENERATED, query);
            gl.begin_transform_feedback(glow::TRIANGLES);
            gl.draw_arrays(glow::PATCHES, 0, 3 * patches.len() as i32);
            gl.end_transform_feedback();
            gl.end_query(glow::PRIMITIVES_GENERATED);
            let count = gl.get_query_parameter_u32(query, glow::QUERY_RESULT) as usize;
            gl.delete_query(query);
            if count > capacity {
                return Err(format!("GL generated {count} triangles, more than the {capacity} the buffer holds"));
            }
            let mut floats = vec![0f32; count * 3 * GENERAL_FLOATS_PER_VERTEX];
            gl.get_buffer_sub_data(glow::TRANSFORM_FEEDBACK_BUFFER, 0, bytemuck::cast_slice_mut(&mut floats));
            match gl.get_error() {
                glow::NO_ERROR => (count, floats),
                error => return Err(format!("GL error {error:#x}")),
            }
        };
        let mut out = vec![Vec::new(); patches.len()];
        for t in floats.chunks_exact(3 * GENERAL_FLOATS_PER_VERTEX).take(count) {
            let vertex = |v: usize| {
                let at = v * GENERAL_FLOATS_PER_VERTEX;
                [0, 1, 2].map(|k| f64::from(t[at + k]))
            };
            let id = t[3] as usize;
            out.get_mut(id).ok_or_else(|| format!("a triangle of patch {id}, of {} drawn", patches.len()))?.push([
                vertex(0),
                vertex(1),
                vertex(2),
            ]);
        }
        Ok(out)
    }
}

/// Mesa's software device rather than the default display: the test is about llvmpipe, and a
/// machine with a GPU would otherwise hand out its hardware driver.
fn software_display(egl: &egl::DynamicInstance<egl::EGL1_5>) -> Result<egl::Display, String> {
    // GLVND resolves these through its vendor libraries, so without Mesa's they are missing.
    let function = |name: &str| {
        egl.get_proc_address(name).ok_or_else(|| install("libegl-mesa0", format_args!("EGL lacks {name}")))
    };
    let (query_devices, query_string) = (function("eglQueryDevicesEXT")?, function("eglQueryDeviceStringEXT")?);
    // SAFETY: EGL_EXT_device_enumeration and EGL_EXT_device_query define these signatures.
    let (query_devices, query_string) = unsafe {
        (
            std::mem::transmute::<extern "system" fn(), QueryDevices>(query_devices),
            std::mem::transmute::<extern "system" fn(), QueryDeviceString>(query_string),
        )
    };
    let mut devices = [std::ptr::null_mut(); 32];
    let mut count = 0;
    // SAFETY: `devices` has room for as many devices as EGL is told it may write.
    if unsafe { query_devices(devices.len() as egl::Int, devices.as_mut_ptr(), &mut count) } != egl::TRUE {
        return Err(install("libegl-mesa0", "eglQueryDevicesEXT fails"));
    }
    let is_software = |device: *mut c_void| {
        // SAFETY: `device` came from eglQueryDevicesEXT; EGL returns a C string or null.
        let extensions = unsafe { query_string(device, egl::EXTENSIONS) };
        !extensions.is_null()
            && unsafe { CStr::from_ptr(extensions) }
                .to_string_lossy()
                .split(' ')
                .any(|e| e == "EGL_MESA_device_software")
    };
    let software = devices[..count.clamp(0, devices.len() as egl::Int) as usize]
        .iter()
        .copied()
        .find(|&device| is_software(device))
        .ok_or_else(|| {
            install("libegl-mesa0", format_args!("none of the {count} EGL devices is Mesa's software one"))
        })?;
    // SAFETY: an EGLDeviceEXT is what EGL_PLATFORM_DEVICE_EXT takes as its native display.
    unsafe { egl.get_platform_display(EGL_PLATFORM_DEVICE_EXT, software, &[egl::ATTRIB_NONE]) }
        .map_err(|e| install("libegl-mesa0", format_args!("no EGL display on Mesa's software device: {e}")))
}

/// Compiles and binds the program and sets up the transform feedback buffer and the query.
///
/// # Safety
/// `gl`'s context must be current on this thread.
unsafe fn setup(gl: &glow::Context) -> Result<(Option<glow::UniformLocation>, glow::Buffer, glow::Query), String> {
    unsafe {
        let shaders = [
            (glow::VERTEX_SHADER, VERTEX_SHADER),
            (glow::TESS_CONTROL_SHADER, CONTROL_SHADER),
            (glow::TESS_EVALUATION_SHADER, EVALUATION_SHADER),
        ];
        let program = program(gl, &shaders, &["tc"])?;
        gl.use_program(Some(program));
        let level = gl.get_uniform_location(program, "level");

        // The core profile draws nothing without a vertex array, even one without attributes.
        gl.bind_vertex_array(Some(gl.create_vertex_array()?));
        gl.patch_parameter_i32(glow::PATCH_VERTICES, 3);
        // A context without a surface has no default framebuffer, and GL refuses to draw into a
        // missing one (GL_INVALID_FRAMEBUFFER_OPERATION) even with the rasterizer off.
        let framebuffer = gl.create_framebuffer()?;
        let colour = gl.create_renderbuffer()?;
        gl.bind_renderbuffer(glow::RENDERBUFFER, Some(colour));
        gl.renderbuffer_storage(glow::RENDERBUFFER, glow::RGBA8, 1, 1);
        gl.bind_framebuffer(glow::FRAMEBUFFER, Some(framebuffer));
        gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::COLOR_ATTACHMENT0, glow::RENDERBUFFER, Some(colour));
        gl.enable(glow::RASTERIZER_DISCARD);

        let feedback = gl.create_buffer()?;
        gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(feedback));
        let bytes = CAPACITY as usize * FLOATS_PER_TRIANGLE * size_of::<f32>();
        gl.buffer_data_size(glow::TRANSFORM_FEEDBACK_BUFFER, bytes as i32, glow::STREAM_READ);
        gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, Some(feedback));
        let query = gl.create_query()?;
        match gl.get_error() {
            glow::NO_ERROR => Ok((level, feedback, query)),
            error => Err(format!("GL error {error:#x} while setting up")),
        }
    }
}

/// A linked program of `shaders` whose `feedback` outputs are captured, interleaved.
///
/// # Safety
/// `gl`'s context must be current on this thread.
unsafe fn program(gl: &glow::Context, shaders: &[(u32, &str)], feedback: &[&str]) -> Result<glow::Program, String> {
    unsafe {
        let program = gl.create_program()?;
        for &(kind, source) in shaders {
            let shader = gl.create_shader(kind)?;
            gl.shader_source(shader, source);
            gl.compile_shader(shader);
            if !gl.get_shader_compile_status(shader) {
                return Err(format!("shader does not compile: {}", gl.get_shader_info_log(shader)));
            }
            gl.attach_shader(program, shader);
        }
        gl.transform_feedback_varyings(program, feedback, glow::INTERLEAVED_ATTRIBS);
        gl.link_program(program);
        if !gl.get_program_link_status(program) {
            return Err(format!("program does not link: {}", gl.get_program_info_log(program)));
        }
        Ok(program)
    }
}
