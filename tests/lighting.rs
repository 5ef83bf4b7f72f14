//! Every lighting model's WGSL against its CPU port (`render::pipelines::lighting::cpu`): a compute probe
//! composes the model's file with frame.wgsl and shading.wgsl, as the surface shaders do, and
//! shades known points (the ambient term and the sum over the lights included); the CPU lights the same points with the same uniforms. Then the
//! properties the formulas promise, measured on the GPU's output.

mod common;

use common::bracket::Bracket;
use glam::{Mat4, Vec3};
use tessera::gpu::read_buffer;
use tessera::render::base::uniforms::FrameUniforms;
use tessera::render::pipelines::lighting::{self, LightingInfo, MODELS, ShadedPoint};
use tessera::render::pipelines::shaders::{Composition, ShaderSource, embedded};
use tessera::scene::camera::Camera;
use tessera::settings::{Light, LightSet, Reflectance, RenderSettings};
use wgpu::util::DeviceExt;

const PROBE: &str = "#include \"frame.wgsl\"
#include \"shading.wgsl\"

struct ProbePoint {
    world_pos: vec3<f32>,
    roughness: f32,
    normal: vec3<f32>,
    albedo: vec3<f32>,
    specular: vec3<f32>,
}

@group(1) @binding(0) var<storage, read> probe_in: array<ProbePoint>;
@group(1) @binding(1) var<storage, read_write> probe_out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&probe_in) {
        return;
    }
    let q = probe_in[id.x];
    var p: SurfacePoint;
    p.world_pos = q.world_pos;
    p.normal = q.normal;
    p.albedo = q.albedo;
    p.specular = q.specular;
    p.roughness = q.roughness;
    probe_out[id.x] = shade(p);
}
";

/// Linear output allowed between the shader and its port, relative to the output where it
/// exceeds 1 (a sharp highlight's peak reaches thousands): far below one 8-bit step (2/255 is
/// the bar for rendered pixels); the two differ by `pow` against `powi` and the order
/// of float operations.
const TOLERANCE: f32 = 2e-3;

/// A point as the probe's storage buffer holds it (vec3s padded to 16 bytes; the roughness in
/// the first one's padding).
fn pack(p: &ShadedPoint) -> [f32; 16] {
    let v = |v: Vec3| [v.x, v.y, v.z, 0.0];
    let mut out = [0.0; 16];
    for (i, part) in [v(p.world_pos), v(p.normal), v(p.albedo), v(p.specular)].iter().enumerate() {
        out[4 * i..4 * i + 4].copy_from_slice(part);
    }
    out[3] = p.roughness;
    out
}

struct Probe {
    harness: common::Harness,
}

impl Probe {
    /// The model's output at `points` under `uniforms`, lit on the GPU.
    fn light(&self, model: &LightingInfo, uniforms: &FrameUniforms, points: &[ShadedPoint]) -> Vec<Vec3> {
        let gpu = &self.harness.gpu;
        let files =
            embedded().map(|(n, t)| (n.to_string(), t.to_string())).chain([("probe.wgsl".into(), PROBE.into())]);
        let lighting = lighting::by_name(model.name).unwrap();
        let source = ShaderSource::from_memory(files)
            .load_composed("probe.wgsl", Composition { lighting, ..Default::default() })
            .unwrap_or_else(|e| panic!("{e:#}"));
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lighting probe"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("lighting probe"),
            layout: None,
            module: &module,
            entry_point: Some("probe"),
            compilation_options: Default::default(),
            cache: None,
        });
        let init = |contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
        };
        let frame = init(bytemuck::bytes_of(uniforms), wgpu::BufferUsages::UNIFORM);
        let packed: Vec<[f32; 16]> = points.iter().map(pack).collect();
        let input = init(bytemuck::cast_slice(&packed), wgpu::BufferUsages::STORAGE);
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: points.len() as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let group = |i: u32, entries: &[wgpu::BindGroupEntry]| {
            let layout = pipeline.get_bind_group_layout(i);
            device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries })
        };
        let frame_group = group(0, &[wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() }]);
        let io_group = group(
            1,
            &[
                wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
            ],
        );
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &frame_group, &[]);
            pass.set_bind_group(1, &io_group, &[]);
            pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        let bytes = read_buffer(device, &gpu.queue, &output, output.size()).unwrap();
        let out: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        out.iter().map(|o| Vec3::new(o[0], o[1], o[2])).collect()
    }
}

fn uniforms(settings: &RenderSettings) -> FrameUniforms {
    FrameUniforms::new(&Camera::default(), settings, Mat4::IDENTITY, 1.0, false, 1.0)
}

/// Seeded points on and around the unit sphere, facing every way (lit, unlit, seen edge-on).
fn points(n: usize) -> Vec<ShadedPoint> {
    let mut state = 0x853c_49e6_748f_ea9b_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let dir = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize_or(Vec3::Y);
            let normal = (dir + 0.3 * Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5)).normalize_or(dir);
            ShadedPoint {
                world_pos: dir * 0.5,
                normal,
                albedo: Vec3::new(next(), next(), next()),
                specular: Vec3::splat(next()),
                // Down to 0: the product with the panel's roughness then falls under the least.
                roughness: next(),
            }
        })
        .collect()
}

/// The largest difference, relative where the output exceeds 1.
fn max_difference(a: &[Vec3], b: &[Vec3]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (*x - *y).abs().max_element() / y.abs().max_element().max(1.0)).fold(0.0, f32::max)
}

#[test]
fn every_lighting_model_equals_its_cpu_port() {
    let probe = Probe { harness: common::Harness::new() };
    let pts = points(4096);
    let cases = [
        (Reflectance::default(), RenderSettings::default().lights),
        (Reflectance { roughness: 0.1, fresnel_f0: 0.9, diffuse_share: 0.2, metallic: 1.0 }, three_lights()),
    ];
    for (reflectance, lights) in cases {
        let settings = RenderSettings { reflectance, lights, ..Default::default() };
        let u = uniforms(&settings);
        for model in MODELS {
            let gpu = probe.light(model, &u, &pts);
            let cpu: Vec<Vec3> = pts.iter().map(|p| lighting::cpu::shade(model, &u, p)).collect();
            let d = max_difference(&gpu, &cpu);
            let n = lights.lights().len();
            println!(
                "{}: GPU against the CPU port, {n} lights, largest difference {d:.2e} ({reflectance:?})",
                model.name
            );
            assert!(d <= TOLERANCE, "{}: {d} ({reflectance:?})", model.name);
            assert!(gpu.iter().all(|c| c.is_finite()), "{}: a NaN or infinity", model.name);
        }
    }
    // The comparison can fail: each model's output against every other model's port.
    let u = uniforms(&RenderSettings::default());
    for a in MODELS {
        let gpu = probe.light(a, &u, &pts);
        for b in MODELS.iter().filter(|b| b.name != a.name) {
            let cpu: Vec<Vec3> = pts.iter().map(|p| lighting::cpu::shade(b, &u, p)).collect();
            assert!(max_difference(&gpu, &cpu) > 10.0 * TOLERANCE, "{} passes as {}", a.name, b.name);
        }
    }
    probe.harness.assert_no_errors();
}

/// A directional light, a coloured point light near the points and a dim one from below.
fn three_lights() -> LightSet {
    let point = Light { color: Vec3::new(1.0, 0.6, 0.3), ..Light::point(Vec3::new(0.8, 0.4, 0.9), 1.2) };
    let below = Light { intensity: 0.3, ..Light::sun(-120.0, -30.0) };
    LightSet::new(0.1, &[Light::sun(35.0, 40.0), point, below]).unwrap()
}

#[test]
fn two_lights_are_the_sum_of_each_alone() {
    let probe = Probe { harness: common::Harness::new() };
    let pts = points(4096);
    let a = Light::sun(35.0, 40.0);
    let b = Light { color: Vec3::new(0.4, 0.7, 1.0), ..Light::point(Vec3::new(-0.9, 0.5, 0.8), 1.5) };
    let shaded = |model: &LightingInfo, lights: &[Light]| {
        let settings = RenderSettings { lights: LightSet::new(0.15, lights).unwrap(), ..Default::default() };
        probe.light(model, &uniforms(&settings), &pts)
    };
    for model in MODELS {
        let (none, one, other, both) =
            (shaded(model, &[]), shaded(model, &[a]), shaded(model, &[b]), shaded(model, &[a, b]));
        // (A alone − ambient) + (B alone − ambient) + ambient.
        let sum: Vec<Vec3> = (0..pts.len()).map(|i| one[i] + other[i] - none[i]).collect();
        let d = max_difference(&both, &sum);
        println!("{}: both lights against the sum of each alone, largest difference {d:.2e}", model.name);
        assert!(d <= 2.0 / 255.0, "{}: {d}", model.name);
        // The check can fail: one light alone is not both.
        assert!(max_difference(&both, &one) > 10.0 * 2.0 / 255.0, "{}: light B adds nothing", model.name);
    }
    probe.harness.assert_no_errors();
}

/// Normals swept through the mirror direction of the default light and camera, in 1/4° steps.
fn sweep() -> (Vec<ShadedPoint>, Vec3) {
    let camera = Camera::default().position;
    let light = RenderSettings::default().lights.lights()[0].vector;
    let at = Vec3::ZERO;
    let h = (light + (camera - at).normalize()).normalize();
    let side = h.cross(Vec3::Y).normalize();
    let pts = (-240..=240)
        .map(|i| {
            let a = (i as f32 * 0.25).to_radians();
            let normal = h * a.cos() + side * a.sin();
            // No albedo: the output is the highlight alone, whose peak the diffuse term would shift.
            ShadedPoint { world_pos: at, normal, albedo: Vec3::ZERO, specular: Vec3::ONE, roughness: 1.0 }
        })
        .collect();
    (pts, h)
}

/// Degrees of normal tilt over which the highlight stays above half its peak (above the
/// diffuse floor).
fn highlight_width(out: &[Vec3]) -> f32 {
    let floor = out.iter().map(|c| c.x).fold(f32::MAX, f32::min);
    let peak = out.iter().map(|c| c.x).fold(f32::MIN, f32::max);
    out.iter().filter(|c| c.x - floor > (peak - floor) / 2.0).count() as f32 * 0.25
}

#[test]
fn the_formulas_keep_their_promises() {
    let probe = Probe { harness: common::Harness::new() };
    let model = |name| MODELS.iter().find(|m| m.name == name).unwrap();
    // Lambert never exceeds ambient × albedo + light × albedo.
    let u = uniforms(&RenderSettings::default());
    let pts = points(4096);
    for (p, c) in pts.iter().zip(probe.light(model("lambert"), &u, &pts)) {
        let most = (u.ambient + 1.0) * p.albedo * Vec3::from(u.lights[0].color);
        assert!(c.cmple(most + 1e-5).all(), "{c} above {most}");
    }
    // Phong's and Blinn-Phong's highlights peak where the CPU formula puts the peak: on the
    // half vector (Blinn-Phong) and on the mirror direction (Phong), the same normal here.
    let (sweep, _) = sweep();
    for name in ["blinn-phong", "phong"] {
        let gpu = probe.light(model(name), &u, &sweep);
        let cpu: Vec<Vec3> = sweep.iter().map(|p| lighting::cpu::shade(model(name), &u, p)).collect();
        let argmax = |v: &[Vec3]| (0..v.len()).max_by(|&a, &b| v[a].x.total_cmp(&v[b].x)).unwrap();
        assert!(argmax(&gpu).abs_diff(argmax(&cpu)) <= 1, "{name}: the peak moved");
        assert!(argmax(&gpu).abs_diff(sweep.len() / 2) <= 1, "{name}: the peak is off the mirror normal");
    }
    // Cook-Torrance's highlight narrows as m falls.
    let widths: Vec<f32> = [0.6, 0.3, 0.15]
        .iter()
        .map(|&m| {
            let settings = RenderSettings {
                reflectance: Reflectance { roughness: m, ..Default::default() },
                ..Default::default()
            };
            highlight_width(&probe.light(model("cook-torrance"), &uniforms(&settings), &sweep))
        })
        .collect();
    println!("Cook-Torrance highlight widths at m = 0.6, 0.3, 0.15: {widths:?} degrees");
    assert!(widths[0] > widths[1] && widths[1] > widths[2], "{widths:?}");
    probe.harness.assert_no_errors();
}

#[test]
fn every_lighting_model_renders_through_both_material_paths() {
    use tessera::assets::models::BuiltinModel;
    use tessera::scene::{ModelChoice, Scene, SceneSpec};
    // Anisotropy 1: both paths filter trilinearly with the same math.
    let mut h = common::Harness::with_config(|c| c.anisotropy = 1);
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Sphere),
        material: Some("bricks".into()),
        ..Default::default()
    };
    let scene = Scene::load(&spec).unwrap();
    let bg = common::background(&mut h, &RenderSettings::default());
    let mut frames: Vec<(&str, _, _, Vec<bool>)> = Vec::new();
    for model in lighting::all() {
        let settings = RenderSettings { lighting: model, ..Default::default() };
        let camera = Camera::default();
        let direct = h.render(&scene, &camera, &settings, common::W, common::H);
        let config = tessera::render::materials::virtual_texture::VtConfig::default();
        let (paged, _, _) = h.render_virtual(&scene, &camera, &settings, (common::W, common::H), config);
        let mask: Vec<bool> =
            common::covered(&direct, bg).iter().zip(common::covered(&paged, bg)).map(|(a, b)| *a || b).collect();
        let name = lighting::LightingInfo::of(model).name;
        LIGHTING_VT.good(name, common::flip_mean_masked(&direct, &paged, &mask));
        frames.push((name, direct, paged, mask));
    }
    // Each model draws its own picture: another model's direct render is told apart.
    for (i, (name, _, paged, mask)) in frames.iter().enumerate() {
        let (other, direct, _, _) = &frames[(i + 1) % frames.len()];
        LIGHTING_VT.broken(&format!("{name} against {other}"), common::flip_mean_masked(direct, paged, mask));
    }
    h.assert_no_errors();
}

/// The two material paths differ by the virtual texture's own error (tests/virtual_texture.rs
/// holds it); a lighting model must not add to it.
const LIGHTING_VT: Bracket = Bracket {
    name: "every lighting model draws through both material paths alike",
    metric: "mean FLIP over the model, virtual texture against direct, anisotropy 1",
    pass: 0.015,
    fail: 0.025,
    breakage: "the direct render of the next lighting model",
};

/// 8-bit sRGB of a linear value, as the render target stores it.
fn srgb8(c: f32) -> i32 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round() as i32
}

const FORMULA: Bracket = Bracket {
    name: "a rendered cube face is each model's formula",
    metric: "largest channel distance from the CPU port, in 8-bit sRGB steps",
    pass: 2.0,
    fail: 3.0,
    breakage: "the formula with the light 5° off; where the model reads roughness, without the roughness map",
};

#[test]
fn a_rendered_cube_face_is_each_models_formula_within_2_of_255() {
    use tessera::assets::models::BuiltinModel;
    use tessera::scene::{ModelChoice, Scene, SceneSpec};
    // A flat face of known normal, white albedo (no colour texture) and a known specular map,
    // seen head-on: every pixel's position, normal, view and light direction are known, so the
    // CPU port predicts its colour. Two materials: the colour alone (the documented constant
    // specular, no roughness map), and the colour with a constant roughness map of 128 (the
    // specular made from it, 255 − 128, and the roughness scaling the panel's).
    let dir = std::env::temp_dir().join(format!("tessera-lighting-{}", std::process::id()));
    let rough_dir = dir.join("rough");
    std::fs::create_dir_all(&rough_dir).unwrap();
    for d in [&dir, &rough_dir] {
        image::RgbaImage::from_pixel(4, 4, image::Rgba([255, 255, 255, 255])).save(d.join("color.png")).unwrap();
    }
    image::GrayImage::from_pixel(4, 4, image::Luma([128])).save(rough_dir.join("roughness.png")).unwrap();
    let default_specular = f32::from(tessera::scene::material::DEFAULT_SPECULAR) / 255.0;
    let materials = [(&dir, default_specular, 1.0), (&rough_dir, 127.0 / 255.0, 128.0 / 255.0)];
    let mut harness = common::Harness::new();
    let mut worst = Vec::new();
    for (material, specular, roughness) in materials {
        let spec = SceneSpec {
            model: ModelChoice::Builtin(BuiltinModel::Cube),
            material: Some(material.display().to_string()),
            ..Default::default()
        };
        let scene = Scene::load(&spec).unwrap();
        let face = FacePoints::new(&scene);
        // The thesis' light, and that light with a warm point light close to the face, whose
        // falloff and direction change across it.
        let near = Light { color: Vec3::new(1.0, 0.7, 0.4), ..Light::point(Vec3::new(0.3, 0.2, face.z + 0.8), 0.6) };
        // With the roughness map, a sun nearly behind the camera puts the highlight on the face,
        // where the roughness shapes it.        // Dimmed, so that the white face does not saturate.
        let first =
            if roughness < 1.0 { Light { intensity: 0.45, ..Light::sun(25.0, 20.0) } } else { Light::default() };
        let light_sets = [LightSet::new(0.15, &[first]).unwrap(), LightSet::new(0.1, &[first, near]).unwrap()];
        // And a strong Fresnel term, so that the highlight the roughness shapes stands out.
        let reflectance = if roughness < 1.0 {
            Reflectance { fresnel_f0: 0.9, diffuse_share: 0.2, ..Default::default() }
        } else {
            Reflectance::default()
        };
        for (model, lights) in lighting::all().flat_map(|m| light_sets.iter().map(move |l| (m, *l))) {
            let settings = RenderSettings {
                lighting: model,
                detail: tessera::settings::SurfaceDetail::BlinnPhong,
                color_texture: false,
                lights,
                reflectance,
                ..Default::default()
            };
            let image = harness.render(&scene, &face.camera, &settings, face.w, face.h);
            let u =
                FrameUniforms::new(&face.camera, &settings, Mat4::IDENTITY, face.w as f32 / face.h as f32, true, 0.0);
            let info = lighting::LightingInfo::of(model);
            // The negative controls: the light 5° off where the frame has it; the roughness map
            // left out, where the model reads roughness.
            let mut off = u;
            off.lights[0].vector =
                (glam::Quat::from_rotation_y(5f32.to_radians()) * Vec3::from(u.lights[0].vector)).into();
            let reads_roughness = info.params.contains(&lighting::LightingParam::Roughness) && roughness < 1.0;
            let (mut largest, mut largest_off, mut largest_unscaled) = (0, 0, 0);
            for (x, y, at) in face.points() {
                let point = ShadedPoint {
                    world_pos: at,
                    normal: Vec3::Z,
                    albedo: Vec3::ONE,
                    specular: Vec3::splat(specular),
                    roughness,
                };
                let got = image.pixel(x, y);
                let diff = |u: &FrameUniforms, p: &ShadedPoint| {
                    let want = lighting::cpu::shade(info, u, p).to_array().map(srgb8);
                    (0..3).map(|k| (i32::from(got[k]) - want[k]).abs()).max().unwrap()
                };
                largest = largest.max(diff(&u, &point));
                largest_off = largest_off.max(diff(&off, &point));
                largest_unscaled = largest_unscaled.max(diff(&u, &ShadedPoint { roughness: 1.0, ..point }));
            }
            worst.push((info.name, lights.lights().len(), roughness < 1.0, largest));
            let what =
                format!("{} with {} lights, roughness map {}", info.name, lights.lights().len(), roughness < 1.0);
            FORMULA.good(&what, f64::from(largest));
            FORMULA.broken(&format!("{what}, the light 5° off"), f64::from(largest_off));
            if reads_roughness {
                // The roughness rides in the specular map's alpha through the virtual texture too.
                let config = tessera::render::materials::virtual_texture::VtConfig::default();
                let (paged, _, _) = harness.render_virtual(&scene, &face.camera, &settings, (face.w, face.h), config);
                let from_formula = face.points().into_iter().map(|(x, y, at)| {
                    let p = ShadedPoint {
                        world_pos: at,
                        normal: Vec3::Z,
                        albedo: Vec3::ONE,
                        specular: Vec3::splat(specular),
                        roughness,
                    };
                    let (got, want) = (paged.pixel(x, y), lighting::cpu::shade(info, &u, &p).to_array().map(srgb8));
                    (0..3).map(|k| (i32::from(got[k]) - want[k]).abs()).max().unwrap()
                });
                FORMULA.good(&format!("{what}, through the virtual texture"), f64::from(from_formula.max().unwrap()));
                FORMULA.broken(&format!("{what}, the roughness map left out"), f64::from(largest_unscaled));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("largest difference in 8-bit sRGB steps (model, lights, roughness map, steps): {worst:?}");
    harness.assert_no_errors();
}

/// The cube's +z face seen head-on, and the world position under sampled pixels of its middle
/// (away from its edges' multisampled pixels).
struct FacePoints {
    z: f32,
    camera: Camera,
    w: u32,
    h: u32,
}

impl FacePoints {
    fn new(scene: &tessera::scene::Scene) -> Self {
        let z = scene.mesh.vertices.iter().map(|v| v.position[2]).fold(f32::MIN, f32::max);
        let camera = Camera::looking_at(Vec3::new(0.0, 0.0, z + 2.0), Vec3::new(0.0, 0.0, z), 40f32.to_radians());
        Self { z, camera, w: common::W, h: common::H }
    }

    /// (x, y, the face's point under that pixel's centre).
    fn points(&self) -> Vec<(u32, u32, Vec3)> {
        let (w, h) = (self.w, self.h);
        let inverse = self.camera.view_projection(w as f32 / h as f32).inverse();
        let mut out = Vec::new();
        for y in (h / 4..3 * h / 4).step_by(5) {
            for x in (w / 4..3 * w / 4).step_by(5) {
                let ndc = |z: f32| {
                    let p = inverse
                        * glam::Vec4::new(
                            (x as f32 + 0.5) / w as f32 * 2.0 - 1.0,
                            1.0 - (y as f32 + 0.5) / h as f32 * 2.0,
                            z,
                            1.0,
                        );
                    p.truncate() / p.w
                };
                let (near, far) = (ndc(0.0), ndc(1.0));
                out.push((x, y, near + (far - near) * ((self.z - near.z) / (far.z - near.z))));
            }
        }
        out
    }
}

#[test]
fn every_combination_renders_without_errors_through_both_material_paths() {
    use tessera::assets::models::BuiltinModel;
    use tessera::render::Offscreen;
    use tessera::scene::{ModelChoice, Scene, SceneSpec};
    use tessera::settings::{SurfaceDetail, TessMode};
    let mut h = common::Harness::new();
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Cube),
        material: Some("bricks".into()),
        ..Default::default()
    };
    let scene = Scene::load(&spec).unwrap();
    let camera = Camera::default();
    let (w, hgt) = (64, 48);
    let off = Offscreen::new(&h.gpu, &h.renderer, w, hgt);
    let config = tessera::render::materials::virtual_texture::VtConfig::default();
    let direct = h.renderer.upload_scene(&h.gpu, &scene);
    let paged = h.renderer.upload_scene_virtual(&h.gpu, &scene, config).unwrap();
    let background = common::background(&mut h, &RenderSettings::default());
    let mut drawn = 0;
    for mut gpu_scene in [direct, paged] {
        for model in lighting::all() {
            for detail in SurfaceDetail::ALL {
                for tess_mode in [TessMode::Uniform, TessMode::Adaptive] {
                    if tess_mode == TessMode::Adaptive && detail != SurfaceDetail::Displacement {
                        continue;
                    }
                    let settings = RenderSettings { lighting: model, detail, tess_mode, ..Default::default() };
                    let (image, _) = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, &settings).unwrap();
                    let name = format!("{} × {:?} ({tess_mode:?})", LightingInfo::of(model).name, detail);
                    let covered = common::covered(&image, background).iter().filter(|c| **c).count();
                    assert!(covered > (w * hgt / 10) as usize, "{name}: the model is missing ({covered} pixels)");
                    let errors = h.gpu.take_errors();
                    assert!(errors.is_empty(), "{name}: {errors:#?}");
                    drawn += 1;
                }
            }
        }
    }
    println!("{drawn} combinations drawn, plain and through virtual textures, without a wgpu error");
    assert_eq!(drawn, 2 * lighting::MODELS.len() * (SurfaceDetail::ALL.len() + 1));
}
