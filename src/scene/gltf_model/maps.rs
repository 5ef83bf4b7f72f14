//! A glTF metallic-roughness material as tessera's maps.

use super::*;

/// Every level of a colour map times a linear factor per channel (alpha stays): a glTF colour
/// factor multiplies linear colour.
pub(super) fn scale_color(map: &mut TextureData, factor: [f32; 3]) {
    if factor == [1.0; 3] {
        return;
    }
    let table: Vec<[u8; 3]> = (0..=255u8).map(|c| factor.map(|f| linear_to_srgb(srgb_to_linear(c) * f))).collect();
    for level in &mut map.mips {
        for texel in level.chunks_exact_mut(4) {
            for (ch, c) in texel[..3].iter_mut().enumerate() {
                *c = table[usize::from(*c)][ch];
            }
        }
    }
}

/// A metallic-roughness texture as tessera's roughness map: its green (roughness) times the
/// factor, in every colour channel.
pub(super) fn roughness_from_green(map: &mut TextureData, factor: f32) {
    for level in &mut map.mips {
        for texel in level.chunks_exact_mut(4) {
            let r = (f32::from(texel[1]) * factor).round().clamp(0.0, 255.0) as u8;
            texel.copy_from_slice(&[r, r, r, 255]);
        }
    }
}

impl GltfFile<'_> {
    /// One glTF material as tessera's maps: base colour (times its factor), the normal map, the
    /// roughness from the metallic-roughness texture's green (times its factor; the factor alone
    /// where there is no texture). The single-map overrides replace what they name. Metalness
    /// and occlusion are noted, not drawn with: the panel's metallic applies to every material.
    pub(super) fn material(
        &self,
        m: gltf::Material<'_>,
        overrides: &MapOverrides,
        images: &mut HashMap<(usize, MapKind), TextureData>,
    ) -> Result<Material> {
        let name = m.name().map_or_else(|| format!("materials[{}]", m.index().unwrap_or(0)), str::to_string);
        let pbr = m.pbr_metallic_roughness();
        let (mut notes, mut warnings) = (Vec::new(), Vec::new());
        let mut texture = |info: gltf::Texture<'_>, set: u32, kind: MapKind, warnings: &mut Vec<String>| {
            if set != 0 {
                warnings.push(format!("the {} texture reads TEXCOORD_{set}: drawn with TEXCOORD_0", kind.label()));
            }
            self.image(info.source(), kind, images, warnings)
        };
        let [r, g, b, _] = pbr.base_color_factor();
        let color = match (&overrides.color, pbr.base_color_texture()) {
            (Some(p), _) => load_map(p, MapKind::Color, &mut warnings)?,
            (None, Some(info)) => {
                let mut map = texture(info.texture(), info.tex_coord(), MapKind::Color, &mut warnings)?;
                scale_color(&mut map, [r, g, b]);
                map
            }
            (None, None) => {
                let c = [r, g, b].map(linear_to_srgb);
                TextureData::constant_rgba(MapKind::Color, [c[0], c[1], c[2], 255])
            }
        };
        let normal = match (&overrides.normal, m.normal_texture()) {
            (Some(p), _) => {
                let convention = overrides.normal_convention.unwrap_or_default();
                Some(load_normal_map(p, convention, &mut notes, &mut warnings)?)
            }
            (None, Some(n)) => {
                if n.scale() != 1.0 {
                    notes.push(format!("normal scale {}: drawn at 1", n.scale()));
                }
                Some(texture(n.texture(), n.tex_coord(), MapKind::Normal, &mut warnings)?)
            }
            (None, None) => None,
        };
        let roughness = match pbr.metallic_roughness_texture() {
            Some(info) => {
                let mut map = texture(info.texture(), info.tex_coord(), MapKind::Specular, &mut warnings)?;
                roughness_from_green(&mut map, pbr.roughness_factor());
                ("the metallic-roughness texture's green".to_string(), map)
            }
            None => {
                let r = (pbr.roughness_factor().clamp(0.0, 1.0) * 255.0).round() as u8;
                (
                    format!("roughness factor {}", pbr.roughness_factor()),
                    TextureData::constant_rgba(MapKind::Specular, [r, r, r, 255]),
                )
            }
        };
        notes.push(format!("metallic factor {}: the panel's metallic is drawn with", pbr.metallic_factor()));
        if m.occlusion_texture().is_some() {
            notes.push("occlusion texture: not drawn with".into());
        }
        let mut optional =
            |p: &Option<PathBuf>, kind: MapKind| p.as_ref().map(|p| load_map(p, kind, &mut warnings)).transpose();
        let specular = optional(&overrides.specular, MapKind::Specular)?;
        let height = optional(&overrides.height, MapKind::Height)?;
        let maps = DecodedMaps { color, normal, specular, roughness: Some(roughness), height };
        Ok(maps.into_material(&name, notes, warnings))
    }

    /// An image decoded as `kind`'s map, once per image and kind.
    fn image(
        &self,
        image: gltf::Image<'_>,
        kind: MapKind,
        images: &mut HashMap<(usize, MapKind), TextureData>,
        warnings: &mut Vec<String>,
    ) -> Result<TextureData> {
        let key = (image.index(), kind);
        if let Some(map) = images.get(&key) {
            return Ok(map.clone());
        }
        // Names the image in messages; without an extension, the bytes tell the format.
        let label = PathBuf::from(format!("images[{}]", image.index()));
        let map = match &self.images[image.index()] {
            ImageSource::Uri(Resolved::File(p)) => load_map(p, kind, warnings),
            ImageSource::Uri(Resolved::Bytes(bytes)) => TextureData::from_bytes(bytes, kind, &label),
            &ImageSource::View(index) => {
                let view = self.document.views().nth(index).expect("validated index");
                match self.buffers[view.buffer().index()]
                    .get(view.offset()..view.offset().saturating_add(view.length()))
                {
                    Some(bytes) => TextureData::from_bytes(bytes, kind, &label),
                    None => Err(anyhow!("{}: bufferViews[{index}] is out of range of its buffer", label.display())),
                }
            }
        }
        .map_err(|e| anyhow!("{}: {e:#}", self.path.display()))?;
        images.insert(key, map.clone());
        Ok(map)
    }
}
