//! What the Rust side and the WGSL side share, listed once: the structs both lay out, and the
//! constants both use. The test below reflects every composed shader with naga and holds each
//! to its Rust twin (`gpu::layout`).

use crate::gpu::layout::RustLayout;

/// Every struct with a WGSL twin of the same name.
pub fn shared_structs() -> Vec<RustLayout> {
    vec![
        RustLayout::of::<super::uniforms::FrameUniforms>(),
        RustLayout::of::<super::uniforms::MaterialUniforms>(),
        RustLayout::of::<super::vt_gpu::VtUniforms>(),
        RustLayout::of::<super::vt_gpu::VtTableLevel>(),
        RustLayout::of::<super::displace::TessParams>(),
        RustLayout::of::<super::displace::PartUniforms>(),
        RustLayout::of::<super::displace::PatternPoint>(),
        RustLayout::of::<super::raw::RawParams>(),
    ]
}

/// Every integer constant with a WGSL twin: (its WGSL name, its Rust value).
pub fn shared_constants() -> Vec<(&'static str, i64)> {
    use crate::vt::layout::{PAGE_BORDER, PAGE_PAYLOAD, PAGE_STORED};
    vec![
        ("VT_PAYLOAD", PAGE_PAYLOAD.into()),
        ("VT_BORDER", PAGE_BORDER.into()),
        ("VT_STORED", PAGE_STORED.into()),
        ("VT_TABLE_LEVELS", super::vt_gpu::TABLE_LEVELS as i64),
        ("VT_TABLE_SLOT_BITS", super::vt_gpu::TABLE_SLOT_BITS.into()),
        ("VT_TABLE_LEVEL_SHIFT", super::vt_gpu::TABLE_LEVEL_SHIFT.into()),
        ("VT_FEEDBACK_PAGE_BITS", super::feedback::PAGE_BITS.into()),
        ("VT_FEEDBACK_LEVEL_SHIFT", super::feedback::LEVEL_SHIFT.into()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{check_layout, wgsl_constant};
    use crate::render::shaders::{ENTRY_POINTS, MATERIAL_SHADERS, MaterialVariant, ShaderSource};

    /// Every composed shader: each entry shader, with each material module where it takes one.
    fn composed_modules() -> Vec<(String, naga::Module)> {
        let src = ShaderSource::default();
        let mut modules = Vec::new();
        for name in ENTRY_POINTS {
            let variants: &[MaterialVariant] =
                if MATERIAL_SHADERS.contains(name) { &MaterialVariant::ALL } else { &[MaterialVariant::Direct] };
            for &v in variants {
                let text = src.load_variant(name, v).unwrap_or_else(|e| panic!("{e:#}"));
                modules.push((format!("{name} ({v:?})"), naga::front::wgsl::parse_str(&text).unwrap()));
            }
        }
        modules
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
