//! Which map an image of a material folder is, from its file name, as the common texture
//! libraries and tools name them (ambientCG's `Bricks076_1K-JPG_NormalGL.jpg`, Poly Haven's
//! `brick_wall_001_nor_gl_1k.png`, Substance's `Wall_BaseColor.png`, tessera's own
//! `color.png`). The stem is cut into words at `_`, `-`, `.` and spaces, case aside; a map's
//! name is a word, or two or three neighbouring words run together (`nor` + `gl`), so a set
//! prefix (`Bricks076`) and a resolution suffix (`1K`, `2k`) do not matter.

/// What an image of a material folder holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapRole {
    Color,
    Normal(NormalConvention),
    Roughness,
    Specular,
    Height,
    Occlusion,
    Metalness,
}

/// Which way a normal map's green channel points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalConvention {
    /// Green is +v, up the texture (OpenGL, Blender; tessera's own).
    #[default]
    OpenGl,
    /// Green is −v (DirectX, Unreal, Substance's default export): converted on load.
    DirectX,
}

impl MapRole {
    /// What the messages call it.
    pub fn label(self) -> &'static str {
        match self {
            MapRole::Color => "colour",
            MapRole::Normal(NormalConvention::OpenGl) => "normal (OpenGL)",
            MapRole::Normal(NormalConvention::DirectX) => "normal (DirectX)",
            MapRole::Roughness => "roughness",
            MapRole::Specular => "specular",
            MapRole::Height => "height",
            MapRole::Occlusion => "ambient occlusion",
            MapRole::Metalness => "metalness",
        }
    }
}

/// Every name a map goes by, words run together; docs/assets.md's table lists the same.
const NAMES: &[(&str, MapRole)] = &[
    ("color", MapRole::Color),
    ("colour", MapRole::Color),
    ("albedo", MapRole::Color),
    ("basecolor", MapRole::Color),
    ("basecolour", MapRole::Color),
    ("diffuse", MapRole::Color),
    ("diff", MapRole::Color),
    ("normal", MapRole::Normal(NormalConvention::OpenGl)),
    ("normalgl", MapRole::Normal(NormalConvention::OpenGl)),
    ("normalopengl", MapRole::Normal(NormalConvention::OpenGl)),
    ("norgl", MapRole::Normal(NormalConvention::OpenGl)),
    ("nrm", MapRole::Normal(NormalConvention::OpenGl)),
    ("normaldx", MapRole::Normal(NormalConvention::DirectX)),
    ("normaldirectx", MapRole::Normal(NormalConvention::DirectX)),
    ("nordx", MapRole::Normal(NormalConvention::DirectX)),
    ("roughness", MapRole::Roughness),
    ("rough", MapRole::Roughness),
    ("specular", MapRole::Specular),
    ("spec", MapRole::Specular),
    ("height", MapRole::Height),
    ("displacement", MapRole::Height),
    ("disp", MapRole::Height),
    ("bump", MapRole::Height),
    ("ao", MapRole::Occlusion),
    ("ambientocclusion", MapRole::Occlusion),
    ("occlusion", MapRole::Occlusion),
    ("metallic", MapRole::Metalness),
    ("metalness", MapRole::Metalness),
];

/// The map a file stem names, if any. A name inside a longer one counts as the longer one
/// (`NormalGL` is OpenGL's normal map, not `normal` beside an unknown `gl`); a stem that names
/// two different maps (`color_height`) names none.
pub fn role_of(stem: &str) -> Option<MapRole> {
    let lower = stem.to_lowercase();
    let words: Vec<&str> = lower.split(['_', '-', '.', ' ']).filter(|w| !w.is_empty()).collect();
    // (first word, one past the last, the map) of every run of words that is a name.
    let mut found: Vec<(usize, usize, MapRole)> = Vec::new();
    for n in 1..=3 {
        for (start, run) in words.windows(n).enumerate() {
            let joined = run.concat();
            if let Some(&(_, role)) = NAMES.iter().find(|(name, _)| *name == joined) {
                found.push((start, start + n, role));
            }
        }
    }
    let inside = |a: &(usize, usize, MapRole), b: &(usize, usize, MapRole)| {
        b.0 <= a.0 && a.1 <= b.1 && (b.1 - b.0) > (a.1 - a.0)
    };
    let mut roles = found.iter().filter(|a| !found.iter().any(|b| inside(a, b))).map(|m| m.2);
    let first = roles.next()?;
    if roles.all(|r| r == first) { Some(first) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_libraries_names_are_recognised() {
        let gl = MapRole::Normal(NormalConvention::OpenGl);
        let dx = MapRole::Normal(NormalConvention::DirectX);
        for (stem, role) in [
            // tessera's own, and ambientCG's.
            ("color", MapRole::Color),
            ("Colour", MapRole::Color),
            ("Bricks076_1K-JPG_Color", MapRole::Color),
            ("Bricks076_1K-JPG_NormalGL", gl),
            ("Bricks076_1K-JPG_NormalDX", dx),
            ("Bricks076_1K-JPG_Displacement", MapRole::Height),
            ("Bricks076_1K-JPG_Roughness", MapRole::Roughness),
            ("Bricks076_1K-JPG_AmbientOcclusion", MapRole::Occlusion),
            // Poly Haven.
            ("brick_wall_001_diff_1k", MapRole::Color),
            ("brick_wall_001_nor_gl_1k", gl),
            ("brick_wall_001_nor_dx_1k", dx),
            ("brick_wall_001_disp_1k", MapRole::Height),
            ("brick_wall_001_rough_1k", MapRole::Roughness),
            ("brick_wall_001_ao_1k", MapRole::Occlusion),
            // Substance and Blender exports.
            ("Wall_BaseColor", MapRole::Color),
            ("Wall_Base_Color", MapRole::Color),
            ("Wall_Normal_OpenGL", gl),
            ("Wall_Normal_DirectX", dx),
            ("Wall_Metallic", MapRole::Metalness),
            ("wall.albedo", MapRole::Color),
            ("wall diffuse 2k", MapRole::Color),
            ("wall_NRM", gl),
            ("wall_spec", MapRole::Specular),
            ("wall_bump", MapRole::Height),
        ] {
            assert_eq!(role_of(stem), Some(role), "{stem}");
        }
    }

    #[test]
    fn other_names_and_ambiguous_ones_name_no_map() {
        for stem in ["Bricks076", "preview", "brick_wall_001_arm_1k", "colorful", "abnormal", "color_height", "diffs"] {
            assert_eq!(role_of(stem), None, "{stem}");
        }
    }
}
