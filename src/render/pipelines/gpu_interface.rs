//! What the Rust side and the WGSL side share, listed once: the structs both lay out, the
//! constants both use, and the functions every material module and lighting model must offer.
//! The composer checks the functions of every shader it loads; the tests below reflect every
//! composed shader with naga and hold each struct and constant to its Rust twin
//! (`gpu::layout`).

use anyhow::{Result, bail};

#[cfg(test)]
use crate::gpu::layout::RustLayout;

/// A function an interchangeable WGSL module offers: its name, parameter types and result
/// type, as WGSL spells them.
#[derive(Debug, Clone, Copy)]
pub struct WgslFunction {
    pub name: &'static str,
    pub params: &'static [&'static str],
    pub result: &'static str,
}

/// What the surface shaders call in the `<material>` slot (material_direct.wgsl,
/// material_vt.wgsl).
pub const MATERIAL_FUNCTIONS: &[WgslFunction] = &[
    // Colour, normal (when asked) and specular at one uv, found together.
    WgslFunction { name: "material_texels", params: &["vec2<f32>", "bool"], result: "MaterialTexels" },
    // The same with the footprint of given screen-space derivatives of the uv.
    WgslFunction {
        name: "material_texels_grad",
        params: &["vec2<f32>", "vec2<f32>", "vec2<f32>", "bool"],
        result: "MaterialTexels",
    },
    // Heights one level-0 texel to either side: (+u, −u, +v, −v).
    WgslFunction { name: "height_cross", params: &["vec2<f32>"], result: "vec4<f32>" },
    // The same with the footprint of given screen-space derivatives.
    WgslFunction { name: "height_cross_grad", params: &["vec2<f32>", "vec2<f32>", "vec2<f32>"], result: "vec4<f32>" },
    // Where the fragment is, and the mip its heights were read at: the virtual texture's page
    // requests from the main pass.
    WgslFunction { name: "material_fragment", params: &["vec4<f32>", "f32"], result: "()" },
    // Level-0 size of the height map in texels.
    WgslFunction { name: "height_size", params: &[], result: "vec2<f32>" },
    // The vertex stage's height at a fractional mip, the same bits in every invocation.
    WgslFunction { name: "height_exact", params: &["vec2<f32>", "f32"], result: "f32" },
];

/// What shading.wgsl calls in the `<lighting>` slot (each file under lighting/): the light a
/// surface point sends towards the eye from one light of unit irradiance (linear RGB, before
/// the light's colour and falloff); shading.wgsl adds the ambient term and sums the lights.
pub const LIGHTING_FUNCTIONS: &[WgslFunction] =
    &[WgslFunction { name: "lighting_model", params: &["SurfacePoint", "LightVectors"], result: "vec3<f32>" }];

/// A naga type as WGSL spells it (structs by name).
fn wgsl_type(module: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
    let scalar = |s: naga::Scalar| match (s.kind, s.width) {
        (naga::ScalarKind::Float, 4) => "f32".to_string(),
        (naga::ScalarKind::Uint, 4) => "u32".to_string(),
        (naga::ScalarKind::Sint, 4) => "i32".to_string(),
        (naga::ScalarKind::Bool, _) => "bool".to_string(),
        (kind, width) => format!("{kind:?}{}", u32::from(width) * 8),
    };
    let t = &module.types[ty];
    match &t.inner {
        naga::TypeInner::Scalar(s) => scalar(*s),
        naga::TypeInner::Vector { size, scalar: s } => format!("vec{}<{}>", *size as u8, scalar(*s)),
        naga::TypeInner::Matrix { columns, rows, scalar: s } => {
            format!("mat{}x{}<{}>", *columns as u8, *rows as u8, scalar(*s))
        }
        _ => t.name.clone().unwrap_or_else(|| format!("{:?}", t.inner)),
    }
}

/// Whether `module` defines every function of `functions` with its signature.
pub fn check_functions(module: &naga::Module, functions: &[WgslFunction]) -> Result<()> {
    for want in functions {
        let Some((_, f)) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(want.name)) else {
            bail!("no function {} (its interface: {})", want.name, signature(want));
        };
        let params: Vec<String> = f.arguments.iter().map(|a| wgsl_type(module, a.ty)).collect();
        let result = f.result.as_ref().map_or_else(|| "()".to_string(), |r| wgsl_type(module, r.ty));
        if params != want.params || result != want.result {
            bail!("{} is fn({}) -> {result}; its interface is {}", want.name, params.join(", "), signature(want));
        }
    }
    Ok(())
}

fn signature(f: &WgslFunction) -> String {
    format!("fn {}({}) -> {}", f.name, f.params.join(", "), f.result)
}

/// Every struct with a WGSL twin of the same name. Only the tests below read the list, and it
/// names structs from across the renderer: outside the tests it would import them all.
#[cfg(test)]
pub fn shared_structs() -> Vec<RustLayout> {
    vec![
        RustLayout::of::<crate::render::base::uniforms::FrameUniforms>(),
        RustLayout::of::<crate::render::base::uniforms::LightUniform>(),
        RustLayout::of::<crate::render::base::uniforms::MaterialUniforms>(),
        RustLayout::of::<crate::render::materials::virtual_texture::VtUniforms>(),
        RustLayout::of::<crate::render::materials::virtual_texture::VtTableLevel>(),
        RustLayout::of::<crate::render::materials::feedback::PageRequest>(),
        RustLayout::of::<crate::render::tess::displacement::TessParams>(),
        RustLayout::of::<crate::render::tess::displacement::PartUniforms>(),
        RustLayout::of::<crate::render::tess::displacement::PatternPoint>(),
        RustLayout::of::<crate::render::tess::displacement::DomainChunk>(),
        RustLayout::of::<crate::render::tess::displaced_points::DisplacedPoint>(),
        RustLayout::of::<crate::render::record::raw::RawParams>(),
        RustLayout::of::<crate::render::record::compare::CompareParams>(),
        RustLayout::of::<crate::render::tess::general_pattern::GeneralParams>(),
        RustLayout::of::<crate::render::tess::general_pattern::PatchLevels>(),
        RustLayout::of::<crate::render::tess::general_pattern::PatchCounts>(),
        RustLayout::of::<crate::tess::patches::WeldRecord>(),
        RustLayout::of::<crate::tess::patches::EdgeRecord>(),
        RustLayout::of::<crate::tess::patches::PatchRecord>(),
        RustLayout::of::<crate::render::tess::adaptive::AdaptiveParams>(),
        RustLayout::of::<crate::render::tess::adaptive::AdaptiveEdge>(),
        RustLayout::of::<crate::render::tess::adaptive::AdaptivePatch>(),
        RustLayout::of::<crate::render::tess::adaptive::EmittedPoint>(),
        RustLayout::of::<crate::render::tess::adaptive::PartArgs>(),
        RustLayout::of::<crate::render::tess::adaptive::DomainWindow>(),
        RustLayout::of::<crate::render::tess::adaptive::AdaptiveCounters>(),
    ]
}

/// Every integer constant with a WGSL twin: (its WGSL name, its Rust value). For the tests, as
/// `shared_structs` is.
#[cfg(test)]
pub fn shared_constants() -> Vec<(&'static str, i64)> {
    use crate::scene::mesh::Vertex;
    use crate::vt::layout::{PAGE_BORDER, PAGE_PAYLOAD, PAGE_STORED};
    let floats = |bytes: usize| (bytes / 4) as i64;
    vec![
        ("VT_PAYLOAD", PAGE_PAYLOAD.into()),
        ("MAX_LIGHTS", crate::settings::MAX_LIGHTS as i64),
        ("LIGHT_DIRECTIONAL", crate::render::base::uniforms::LIGHT_DIRECTIONAL.into()),
        ("LIGHT_POINT", crate::render::base::uniforms::LIGHT_POINT.into()),
        ("SPACING_EQUAL", crate::render::tess::general_pattern::SPACING_EQUAL.into()),
        ("SPACING_FRACTIONAL_ODD", crate::render::tess::general_pattern::SPACING_FRACTIONAL_ODD.into()),
        ("SPACING_FRACTIONAL_EVEN", crate::render::tess::general_pattern::SPACING_FRACTIONAL_EVEN.into()),
        ("INNER_FINEST", crate::render::tess::adaptive::INNER_FINEST.into()),
        ("INNER_AREA", crate::render::tess::adaptive::INNER_AREA.into()),
        ("VT_BORDER", PAGE_BORDER.into()),
        ("VT_STORED", PAGE_STORED.into()),
        ("VT_TABLE_LEVELS", crate::render::materials::virtual_texture::TABLE_LEVELS as i64),
        ("VT_TABLE_SLOT_BITS", crate::render::materials::virtual_texture::TABLE_SLOT_BITS.into()),
        ("VT_TABLE_LEVEL_SHIFT", crate::render::materials::virtual_texture::TABLE_LEVEL_SHIFT.into()),
        ("VT_FEEDBACK_PAGE_BITS", crate::render::materials::feedback::PAGE_BITS.into()),
        ("VT_FEEDBACK_LEVEL_SHIFT", crate::render::materials::feedback::LEVEL_SHIFT.into()),
        ("VT_FEEDBACK_VALID", crate::render::materials::feedback::VALID.into()),
        ("DOMAIN_SLICE", crate::render::tess::displacement::DOMAIN_SLICE.into()),
        ("VERTEX_FLOATS", floats(std::mem::size_of::<Vertex>())),
        ("VERTEX_NORMAL", floats(std::mem::offset_of!(Vertex, normal))),
        ("VERTEX_UV", floats(std::mem::offset_of!(Vertex, uv))),
        ("VERTEX_TANGENT", floats(std::mem::offset_of!(Vertex, tangent))),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{check_layout, wgsl_constant};
    use crate::render::pipelines::shaders::{Composition, ShaderSource, entry_shaders};

    /// Every composed shader: each entry shader in each composition.
    fn composed_modules() -> Vec<(String, naga::Module)> {
        let src = ShaderSource::default();
        let mut modules = Vec::new();
        for name in entry_shaders() {
            for c in Composition::all() {
                let text = src.load_composed(name, c).unwrap_or_else(|e| panic!("{e:#}"));
                modules.push((format!("{name} ({c:?})"), naga::front::wgsl::parse_str(&text).unwrap()));
            }
        }
        modules
    }

    #[test]
    fn every_material_module_and_lighting_model_offers_its_interface() {
        for c in Composition::all() {
            for name in crate::render::pipelines::shaders::material_shaders() {
                let text = ShaderSource::default().compose_with(name, c).unwrap();
                let module = naga::front::wgsl::parse_str(&text).unwrap();
                check_functions(&module, MATERIAL_FUNCTIONS).unwrap_or_else(|e| panic!("{name} {c:?}: {e}"));
                check_functions(&module, LIGHTING_FUNCTIONS).unwrap_or_else(|e| panic!("{name} {c:?}: {e}"));
            }
        }
    }

    #[test]
    fn a_missing_function_or_a_wrong_signature_is_refused() {
        let module = |wgsl: &str| naga::front::wgsl::parse_str(wgsl).unwrap();
        let iface = &[WgslFunction { name: "f", params: &["vec2<f32>", "bool"], result: "vec3<f32>" }];
        assert!(
            check_functions(&module("fn f(a: vec2<f32>, b: bool) -> vec3<f32> { return vec3(0.0); }"), iface).is_ok()
        );
        for (wgsl, says) in [
            ("fn g() {}", "no function f"),
            ("fn f(a: vec2<f32>) -> vec3<f32> { return vec3(0.0); }", "fn(vec2<f32>) -> vec3<f32>"),
            ("fn f(a: vec2<f32>, b: u32) -> vec3<f32> { return vec3(0.0); }", "fn(vec2<f32>, u32)"),
            ("fn f(a: vec2<f32>, b: bool) -> vec4<f32> { return vec4(0.0); }", "-> vec4<f32>"),
            ("fn f(a: vec2<f32>, b: bool) {}", "-> ()"),
        ] {
            let e = check_functions(&module(wgsl), iface).unwrap_err().to_string();
            assert!(e.contains(says), "{wgsl}: {e}");
        }
        // The composer refuses a material module without one of its functions, naming the file,
        // even where the shader at hand never calls it (the mesh shader and `height_exact`).
        let cut = |t: &str| t[..t.find("fn height_exact").unwrap()].to_string();
        let files = crate::render::pipelines::shaders::embedded()
            .map(|(n, t)| (n.to_string(), if n == "material_direct.wgsl" { cut(t) } else { t.to_string() }));
        let e = format!(
            "{:#}",
            ShaderSource::from_memory(files).load_validated("techniques/blinn_phong.wgsl").unwrap_err()
        );
        assert!(e.contains("material_direct.wgsl: no function height_exact"), "{e}");
    }

    #[test]
    fn every_shared_struct_matches_its_wgsl_twin_in_every_shader() {
        let modules = composed_modules();
        for rust in shared_structs() {
            let mut found = 0;
            for (name, module) in &modules {
                match check_layout(module, &rust) {
                    Ok(true) => found += 1,
                    Ok(false) => {}
                    Err(e) => panic!("{name}: {e:#}"),
                }
            }
            assert!(found > 0, "no shader declares {}", rust.name);
        }
    }

    #[test]
    fn every_shared_constant_has_its_rust_value_in_wgsl() {
        let modules = composed_modules();
        for (constant, value) in shared_constants() {
            let seen: Vec<i64> = modules.iter().filter_map(|(_, m)| wgsl_constant(m, constant)).collect();
            assert!(!seen.is_empty(), "no shader declares {constant}");
            assert!(seen.iter().all(|&v| v == value), "{constant}: Rust {value}, WGSL {seen:?}");
        }
    }
}
