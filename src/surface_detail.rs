//! The surface-detail techniques' one table. Each row gives a technique's `SurfaceDetail`
//! variant, its names on the command line, its panel label and viewer key, its WGSL file under
//! `shaders/techniques/` and entry points, and what it reads. A technique that needs no GPU code
//! of its own is its WGSL file and its row; a tessellated one adds its module under
//! `render::tess`. Below everything: the settings, the renderer and the front ends all
//! read it.

/// How a technique makes the triangles it shades.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// The mesh as it is, through the shared vertex stage (`vs_main`, mesh_vertex.wgsl); the
    /// technique's file adds its fragment stage.
    Mesh,
    /// The tessellation pattern, displaced per patch by the technique's own domain passes and
    /// vertex stage (`render::tess::displacement`). A mesh that cannot be tessellated is
    /// drawn with normal mapping instead, the closest technique that needs no pattern.
    Tessellated,
}

/// A surface-detail technique's row: its names, its keys, its WGSL and its entry points.
#[derive(Debug)]
pub struct DetailInfo {
    /// The name `--technique` takes (and reference images and reports use).
    pub name: &'static str,
    /// Other names `--technique` takes.
    pub aliases: &'static [&'static str],
    /// What the panel shows.
    pub label: &'static str,
    /// The viewer's digit key for it (1 to 9), or none.
    pub key: Option<u8>,
    /// The file's path under the shader folder.
    pub file: &'static str,
    /// The file as compiled in.
    pub source: &'static str,
    pub vertex: &'static str,
    pub fragment: &'static str,
    pub geometry: Geometry,
    /// Whether it reads textures across the surface, which needs UVs.
    pub needs_uvs: bool,
    /// Whether it reads the height map, so that the displace ratio and the bump scale apply.
    pub uses_height: bool,
    /// Whether it reads the maps where the view ray meets the height field
    /// (parallax_march.wgsl), so that its feedback pass marches the ray too.
    pub marches_view_ray: bool,
}

/// Makes `SurfaceDetail`, its `ALL` and its rows from the table below: each row's `shader` is
/// its file under `shaders/techniques/`, the rest are `DetailInfo`'s fields.
macro_rules! surface_details {
    ($($(#[$doc:meta])* $variant:ident { shader: $shader:literal, $($field:ident: $value:expr),* $(,)? })*) => {
        /// How a surface's detail is found before it is lit: one row of the table in
        /// `surface_detail.rs`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum SurfaceDetail {
            $($(#[$doc])* $variant,)*
        }

        const COUNT: usize = [$(stringify!($variant)),*].len();

        impl SurfaceDetail {
            /// Every technique, in the table's order: the panel's, the gallery's and the
            /// reports'.
            pub const ALL: [SurfaceDetail; COUNT] = [$(SurfaceDetail::$variant),*];

            /// Its row of the table.
            pub fn info(self) -> &'static DetailInfo {
                match self {
                    $(SurfaceDetail::$variant => {
                        const INFO: DetailInfo = DetailInfo {
                            file: concat!("techniques/", $shader),
                            source: include_str!(concat!("../shaders/techniques/", $shader)),
                            $($field: $value,)*
                        };
                        &INFO
                    })*
                }
            }
        }
    };
}

surface_details! {
    /// No surface detail: the interpolated normal, with the colour and specular maps (thesis
    /// pipeline 1, which it names Blinn-Phong after its lighting).
    BlinnPhong {
        shader: "blinn_phong.wgsl",
        name: "blinn-phong", aliases: &["flat"], label: "Blinn-Phong, no detail (thesis pipeline 1)", key: Some(1),
        vertex: "vs_main", fragment: "fs_blinn_phong", geometry: Geometry::Mesh,
        needs_uvs: false, uses_height: false, marches_view_ray: false,
    }
    /// Tangent-space normal mapping in the interpolated tangent frame (thesis pipeline 2).
    NormalMap {
        shader: "normal_map.wgsl",
        name: "normal-map", aliases: &[], label: "Normal mapping", key: Some(2),
        vertex: "vs_main", fragment: "fs_normal_map", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: false, marches_view_ray: false,
    }
    /// Tessellated displacement with bump-mapped normals (thesis pipeline 3).
    Displacement {
        shader: "displacement.wgsl",
        name: "displacement", aliases: &[], label: "Displacement", key: Some(3),
        vertex: "vs_displaced", fragment: "fs_displace", geometry: Geometry::Tessellated,
        needs_uvs: true, uses_height: true, marches_view_ray: false,
    }
    /// The normal tilted by the height map's slopes (Blinn 1978).
    Bump {
        shader: "bump.wgsl",
        name: "bump", aliases: &[], label: "Bump mapping (Blinn 1978)", key: Some(4),
        vertex: "vs_main", fragment: "fs_bump", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: true, marches_view_ray: false,
    }
    /// Normal mapping at the uv the view ray meets the height field (Kaneko 2001).
    Parallax {
        shader: "parallax.wgsl",
        name: "parallax", aliases: &[], label: "Parallax mapping (Kaneko 2001, offset limiting)", key: Some(5),
        vertex: "vs_main", fragment: "fs_parallax", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: true, marches_view_ray: false,
    }
    /// The view ray marched through the height field in steps (McGuire and McGuire 2005).
    SteepParallax {
        shader: "steep_parallax.wgsl",
        name: "steep-parallax", aliases: &[], label: "Steep parallax mapping (McGuire 2005)", key: Some(6),
        vertex: "vs_main", fragment: "fs_steep_parallax", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: true, marches_view_ray: true,
    }
    /// Steep parallax with the hit refined between the last two steps (Tatarchuk 2006).
    Pom {
        shader: "pom.wgsl",
        name: "pom", aliases: &["parallax-occlusion"], label: "Parallax occlusion mapping (Tatarchuk 2006)", key: Some(7),
        vertex: "vs_main", fragment: "fs_pom", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: true, marches_view_ray: true,
    }
    /// Parallax occlusion mapping with soft self-shadowing towards the light.
    PomShadow {
        shader: "pom_shadow.wgsl",
        name: "pom-shadow", aliases: &[], label: "Parallax occlusion mapping, self-shadowed", key: Some(8),
        vertex: "vs_main", fragment: "fs_pom_shadow", geometry: Geometry::Mesh,
        needs_uvs: true, uses_height: true, marches_view_ray: true,
    }
}

impl SurfaceDetail {
    /// The technique `--technique NAME` names, by its name or an alias.
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.info().name == name || d.info().aliases.contains(&name))
    }

    /// The technique the viewer's digit key `digit` selects.
    pub fn by_key(digit: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.info().key == Some(digit))
    }

    /// The keys the table gives, as the panel names them ("1 to 8").
    pub fn key_range() -> String {
        let keys: Vec<u8> = Self::ALL.iter().filter_map(|d| d.info().key).collect();
        match (keys.iter().min(), keys.iter().max()) {
            (Some(lo), Some(hi)) if lo != hi => format!("{lo} to {hi}"),
            (Some(k), _) => k.to_string(),
            _ => "none".to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        let mut names: Vec<&str> = SurfaceDetail::ALL
            .iter()
            .flat_map(|&d| std::iter::once(d.info().name).chain(d.info().aliases.iter().copied()))
            .collect();
        for d in SurfaceDetail::ALL {
            assert_eq!(SurfaceDetail::by_name(d.info().name), Some(d));
        }
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a name or alias is given twice");
        assert_eq!(SurfaceDetail::by_name("flat"), Some(SurfaceDetail::BlinnPhong));
        assert_eq!(SurfaceDetail::by_name("phong"), None);
    }

    #[test]
    fn keys_are_digits_each_given_once() {
        let mut keys: Vec<u8> = SurfaceDetail::ALL.iter().filter_map(|d| d.info().key).collect();
        assert!(keys.iter().all(|k| (1..=9).contains(k)), "{keys:?}");
        for d in SurfaceDetail::ALL {
            if let Some(k) = d.info().key {
                assert_eq!(SurfaceDetail::by_key(k), Some(d));
            }
        }
        let n = keys.len();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), n, "a key is given twice");
        assert_eq!(SurfaceDetail::key_range(), "1 to 8");
    }

    #[test]
    fn every_row_names_its_own_file() {
        for d in SurfaceDetail::ALL {
            let i = d.info();
            assert!(i.file.starts_with("techniques/") && i.file.ends_with(".wgsl"), "{}", i.file);
            assert!(i.source.contains(&format!("fn {}", i.fragment)), "{}: no {}", i.file, i.fragment);
        }
    }
}
