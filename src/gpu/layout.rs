//! Structs shared with WGSL, declared once in Rust with named fields (`gpu_struct!`), and the
//! check that holds each to the WGSL struct of the same name: every field at the same offset,
//! of the same size and scalar kind, and the same total size. The tests run it over every
//! composed shader (`render::pipelines::shaders`), so a field renamed, moved or retyped on one side fails
//! there rather than on the GPU.

use anyhow::{Result, anyhow, bail};

/// The scalar a field is made of: what naga calls its scalar kind and width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuScalar {
    F32,
    U32,
    I32,
    /// A struct of its own, checked as its own [`GpuLayout`].
    Struct,
}

/// Types a GPU struct's fields may have: scalars and arrays of them (vectors, matrices, arrays).
pub trait GpuType {
    const SCALAR: GpuScalar;
}

impl GpuType for f32 {
    const SCALAR: GpuScalar = GpuScalar::F32;
}
impl GpuType for u32 {
    const SCALAR: GpuScalar = GpuScalar::U32;
}
impl GpuType for i32 {
    const SCALAR: GpuScalar = GpuScalar::I32;
}
impl<T: GpuType, const N: usize> GpuType for [T; N] {
    const SCALAR: GpuScalar = T::SCALAR;
}

/// One field of a GPU struct as Rust lays it out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuField {
    pub name: &'static str,
    pub offset: usize,
    pub size: usize,
    pub scalar: GpuScalar,
}

impl GpuField {
    /// Fields named `_…` pad the Rust struct to the size WGSL rounds it up to; WGSL has no
    /// member for them.
    pub fn is_padding(&self) -> bool {
        self.name.starts_with('_')
    }
}

/// A Rust struct with a WGSL twin of the same name.
pub trait GpuLayout: bytemuck::Pod {
    const WGSL_NAME: &'static str;
    fn fields() -> Vec<GpuField>;
}

/// The layout of `T`, for [`check_layout`].
#[derive(Debug, Clone)]
pub struct RustLayout {
    pub name: &'static str,
    pub size: usize,
    pub fields: Vec<GpuField>,
}

impl RustLayout {
    pub fn of<T: GpuLayout>() -> Self {
        Self { name: T::WGSL_NAME, size: std::mem::size_of::<T>(), fields: T::fields() }
    }
}

/// Declares a `#[repr(C)]`, `Pod` struct and its [`GpuLayout`] (its WGSL twin has its name).
#[macro_export]
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $( $(#[$fmeta])* $fvis $field: $ty ),*
        }

        impl $crate::gpu::layout::GpuType for $name {
            const SCALAR: $crate::gpu::layout::GpuScalar = $crate::gpu::layout::GpuScalar::Struct;
        }

        impl $crate::gpu::layout::GpuLayout for $name {
            const WGSL_NAME: &'static str = stringify!($name);
            fn fields() -> Vec<$crate::gpu::layout::GpuField> {
                vec![$($crate::gpu::layout::GpuField {
                    name: stringify!($field),
                    offset: std::mem::offset_of!($name, $field),
                    size: std::mem::size_of::<$ty>(),
                    scalar: <$ty as $crate::gpu::layout::GpuType>::SCALAR,
                }),*]
            }
        }
    };
}

/// The scalar a naga type is made of, where it is one tessera shares with Rust.
fn naga_scalar(module: &naga::Module, ty: naga::Handle<naga::Type>) -> Option<GpuScalar> {
    let scalar = match &module.types[ty].inner {
        naga::TypeInner::Scalar(s) | naga::TypeInner::Vector { scalar: s, .. } => *s,
        naga::TypeInner::Matrix { scalar, .. } => *scalar,
        naga::TypeInner::Array { base, .. } => return naga_scalar(module, *base),
        naga::TypeInner::Atomic(s) => *s,
        naga::TypeInner::Struct { .. } => return Some(GpuScalar::Struct),
        _ => return None,
    };
    match (scalar.kind, scalar.width) {
        (naga::ScalarKind::Float, 4) => Some(GpuScalar::F32),
        (naga::ScalarKind::Uint, 4) => Some(GpuScalar::U32),
        (naga::ScalarKind::Sint, 4) => Some(GpuScalar::I32),
        _ => None,
    }
}

/// Whether `module` declares a struct named like `rust`; then, whether the two agree.
/// `Ok(false)`: the module has no such struct.
pub fn check_layout(module: &naga::Module, rust: &RustLayout) -> Result<bool> {
    let Some((_, ty)) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(rust.name)) else {
        return Ok(false);
    };
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        bail!("{} is not a struct in WGSL", rust.name);
    };
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).map_err(|e| anyhow!("{}: {e}", rust.name))?;
    let named: Vec<&GpuField> = rust.fields.iter().filter(|f| !f.is_padding()).collect();
    for m in members {
        let name = m.name.as_deref().unwrap_or("(unnamed)");
        let Some(f) = named.iter().find(|f| f.name == name) else {
            bail!("{}.{name}: in WGSL, not in Rust", rust.name);
        };
        let size = layouter[m.ty].size as usize;
        let scalar = naga_scalar(module, m.ty);
        if (f.offset, f.size, Some(f.scalar)) != (m.offset as usize, size, scalar) {
            bail!(
                "{}.{name}: Rust has offset {}, {} bytes of {:?}; WGSL has offset {}, {size} bytes of {scalar:?}",
                rust.name,
                f.offset,
                f.size,
                f.scalar,
                m.offset
            );
        }
    }
    if let Some(f) = named.iter().find(|f| !members.iter().any(|m| m.name.as_deref() == Some(f.name))) {
        bail!("{}.{}: in Rust, not in WGSL", rust.name, f.name);
    }
    if rust.size != *span as usize {
        bail!("{}: {} bytes in Rust, {span} in WGSL", rust.name, rust.size);
    }
    Ok(true)
}

/// The value of the WGSL constant `name` in `module`, where it is an integer literal.
pub fn wgsl_constant(module: &naga::Module, name: &str) -> Option<i64> {
    let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name))?;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => Some(i64::from(v)),
        naga::Expression::Literal(naga::Literal::I32(v)) => Some(i64::from(v)),
        naga::Expression::Literal(naga::Literal::AbstractInt(v)) => Some(v),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::gpu_struct! {
        struct Probe {
            a: [f32; 3],
            b: u32,
            c: [[f32; 4]; 2],
        }
    }

    fn module(wgsl: &str) -> naga::Module {
        naga::front::wgsl::parse_str(wgsl).unwrap()
    }

    #[test]
    fn a_struct_matching_its_wgsl_twin_passes_and_every_kind_of_drift_fails() {
        let rust = RustLayout::of::<Probe>();
        let ok = "struct Probe { a: vec3<f32>, b: u32, c: array<vec4<f32>, 2> }";
        assert!(check_layout(&module(ok), &rust).unwrap());
        assert!(!check_layout(&module("struct Other { a: f32 }"), &rust).unwrap());
        for (wgsl, says) in [
            ("struct Probe { a: vec3<f32>, b: f32, c: array<vec4<f32>, 2> }", "Probe.b"),
            ("struct Probe { b: u32, a: vec3<f32>, c: array<vec4<f32>, 2> }", "Probe.b"),
            ("struct Probe { a: vec3<f32>, b: u32, c: array<vec4<f32>, 3> }", "Probe.c"),
            ("struct Probe { a: vec3<f32>, bee: u32, c: array<vec4<f32>, 2> }", "Probe.bee"),
            ("struct Probe { a: vec3<f32>, c: array<vec4<f32>, 2> }", "Probe.b"),
            ("struct Probe { a: vec3<f32>, b: u32, c: array<vec4<f32>, 2>, d: vec4<f32> }", "Probe.d"),
        ] {
            let e = check_layout(&module(wgsl), &rust).unwrap_err().to_string();
            assert!(e.contains(says), "{wgsl}: {e}");
        }
    }

    #[test]
    fn integer_constants_are_read_from_wgsl() {
        let m = module("const A: u32 = 128u;\nconst B: i32 = -7;\nconst C: f32 = 1.0;");
        assert_eq!(wgsl_constant(&m, "A"), Some(128));
        assert_eq!(wgsl_constant(&m, "B"), Some(-7));
        assert_eq!(wgsl_constant(&m, "C"), None);
        assert_eq!(wgsl_constant(&m, "D"), None);
    }
}
