//! A glTF primitive's attributes and indices, each accessor checked against its buffer before
//! the `gltf` crate's reader sees it, appended to the mesh under the node's transform.

use super::*;

/// A primitive's attributes, checked and read.
struct PrimitiveData {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    tangents: Option<Vec<[f32; 4]>>,
    uvs: Option<Vec<[f32; 2]>>,
    /// Triangle list indices into `positions`.
    triangles: Vec<u32>,
}

impl GltfFile<'_> {
    pub(super) fn append_primitive(
        &self,
        b: &mut MeshBuilder,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
        primitive: &gltf::Primitive<'_>,
        world: Mat4,
        warnings: &mut Vec<String>,
    ) -> Result<()> {
        let part = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        use gltf::mesh::Mode;
        if !matches!(primitive.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            warnings.push(format!("{part}: {:?}, not triangles: not drawn", primitive.mode()));
            return Ok(());
        }
        let data = self.read_primitive(primitive, &part, b)?;
        let base = b.vertices.len() as u32;
        let linear = Mat3::from_mat4(world);
        let normal_matrix = linear.inverse().transpose();
        let mirrored = linear.determinant() < 0.0;
        for (i, p) in data.positions.iter().enumerate() {
            let position = world.transform_point3(Vec3::from(*p));
            if !position.is_finite() {
                bail!(
                    "{}: {part}: vertex {i} has a non-finite position (after its node's transform)",
                    self.path.display()
                );
            }
            let normal = data.normals.as_ref().map_or(Vec3::ZERO, |n| normal_matrix * Vec3::from(n[i]));
            let uv = data.uvs.as_ref().map_or([0.0; 2], |uv| [uv[i][0], 1.0 - uv[i][1]]);
            let uv = if uv.iter().all(|c| c.is_finite()) { uv } else { [0.0; 2] };
            b.vertices.push(Vertex { position: position.into(), normal: normal.into(), uv, tangent: [0.0; 4] });
            b.given_tangents.push(data.tangents.as_ref().map(|t| {
                let [x, y, z, w] = t[i];
                let t3 = linear * Vec3::new(x, y, z);
                [t3.x, t3.y, t3.z, if mirrored { -w } else { w }]
            }));
        }
        let start = b.indices.len() as u32;
        for t in data.triangles.chunks_exact(3) {
            let t = if mirrored { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] };
            b.indices.extend(t.map(|i| base + i));
        }
        b.any_missing_normals |= data.normals.is_none();
        b.has_uvs &= data.uvs.is_some();
        let material = primitive.material().index().map(|m| match b.used_materials.iter().position(|&u| u == m) {
            Some(i) => i,
            None => {
                b.used_materials.push(m);
                b.used_materials.len() - 1
            }
        });
        let name = [node.name(), mesh.name()].into_iter().flatten().next().map_or_else(|| part.clone(), str::to_string);
        b.parts.push(MeshPart { name, indices: start..b.indices.len() as u32, material });
        Ok(())
    }

    /// Checks each accessor's type and range, and the caps, then reads the attributes.
    fn read_primitive(&self, primitive: &gltf::Primitive<'_>, part: &str, b: &MeshBuilder) -> Result<PrimitiveData> {
        use gltf::Semantic;
        let fail = |what: String| anyhow!("{}: {part}: {what}", self.path.display());
        let positions = primitive.get(&Semantic::Positions).ok_or_else(|| fail("no POSITION attribute".into()))?;
        let count = positions.count();
        self.check_accessor(&positions, "POSITION", &[DataType::F32], Dimensions::Vec3)?;
        let optional = |semantic: Semantic, name: &str, types: &[DataType], dims: Dimensions| -> Result<Option<()>> {
            let Some(a) = primitive.get(&semantic) else { return Ok(None) };
            self.check_accessor(&a, name, types, dims)?;
            if a.count() != count {
                return Err(fail(format!("{name} has {} elements, POSITION {count}", a.count())));
            }
            Ok(Some(()))
        };
        let has_normals = optional(Semantic::Normals, "NORMAL", &[DataType::F32], Dimensions::Vec3)?.is_some();
        let has_tangents = optional(Semantic::Tangents, "TANGENT", &[DataType::F32], Dimensions::Vec4)?.is_some();
        let uv_types = [DataType::F32, DataType::U8, DataType::U16];
        let has_uvs = optional(Semantic::TexCoords(0), "TEXCOORD_0", &uv_types, Dimensions::Vec2)?.is_some();
        let index_count = match primitive.indices() {
            Some(a) => {
                self.check_accessor(&a, "indices", &[DataType::U8, DataType::U16, DataType::U32], Dimensions::Scalar)?;
                a.count()
            }
            None => count,
        };
        let triangles = match primitive.mode() {
            gltf::mesh::Mode::Triangles => index_count / 3,
            _ => index_count.saturating_sub(2),
        };
        if (b.vertices.len() + count) as u64 > MAX_OBJ_VERTICES
            || (b.indices.len() / 3 + triangles) as u64 > MAX_OBJ_TRIANGLES
        {
            return Err(fail(format!(
                "the scene passes {MAX_OBJ_VERTICES} vertices or {MAX_OBJ_TRIANGLES} triangles, the most tessera loads"
            )));
        }
        let reader = primitive.reader(|buffer| self.buffers.get(buffer.index()).map(Vec::as_slice));
        let read_fail = || fail("an attribute cannot be read from its buffer".into());
        let positions: Vec<[f32; 3]> = reader.read_positions().ok_or_else(read_fail)?.collect();
        let normals = has_normals.then(|| reader.read_normals().map(Iterator::collect)).flatten();
        let tangents = has_tangents.then(|| reader.read_tangents().map(Iterator::collect)).flatten();
        let uvs = has_uvs.then(|| reader.read_tex_coords(0).map(|t| t.into_f32().collect())).flatten();
        let order: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if let Some((i, bad)) = order.iter().enumerate().find(|(_, v)| **v as usize >= count) {
            return Err(fail(format!("index {i} is {bad}, out of range for {count} vertices")));
        }
        let triangles = triangle_list(primitive.mode(), &order).map_err(fail)?;
        Ok(PrimitiveData { positions, normals, tangents, uvs, triangles })
    }

    /// An accessor the reader may be given: a type tessera reads, dense, its elements inside
    /// its buffer view and the view inside its buffer.
    fn check_accessor(&self, a: &gltf::Accessor<'_>, what: &str, types: &[DataType], dims: Dimensions) -> Result<()> {
        let name = format!("{}: accessors[{}] ({what})", self.path.display(), a.index());
        if !types.contains(&a.data_type()) || a.dimensions() != dims {
            let wanted: Vec<String> = types.iter().map(|&t| type_name(t, dims)).collect();
            bail!("{name}: {}, where tessera reads {}", type_name(a.data_type(), a.dimensions()), wanted.join(" or "));
        }
        if a.sparse().is_some() {
            bail!("{name}: a sparse accessor, which tessera does not read");
        }
        let Some(view) = a.view() else { bail!("{name}: no bufferView") };
        if a.count() == 0 {
            bail!("{name}: no elements");
        }
        let element = a.size();
        let stride = view.stride().unwrap_or(element);
        if stride < element {
            bail!("{name}: a byteStride of {stride}, less than one element ({element} bytes)");
        }
        let end = stride
            .checked_mul(a.count() - 1)
            .and_then(|s| s.checked_add(a.offset()))
            .and_then(|s| s.checked_add(element));
        match end {
            Some(end) if end <= view.length() => {}
            _ => bail!(
                "{name}: out of range: {} elements from byte {} pass the end of bufferViews[{}] ({} bytes)",
                a.count(),
                a.offset(),
                view.index(),
                view.length()
            ),
        }
        let buffer = &self.buffers[view.buffer().index()];
        if view.offset().checked_add(view.length()).is_none_or(|end| end > buffer.len()) {
            bail!(
                "{name}: bufferViews[{}] (bytes {} to {}) is out of range of buffers[{}] ({} bytes)",
                view.index(),
                view.offset(),
                view.offset().saturating_add(view.length()),
                view.buffer().index(),
                buffer.len()
            );
        }
        Ok(())
    }
}

/// An accessor's type as the specification writes it: `5126 (float) VEC3`.
fn type_name(t: DataType, dims: Dimensions) -> String {
    let component = match t {
        DataType::I8 => "5120 (byte)",
        DataType::U8 => "5121 (unsigned byte)",
        DataType::I16 => "5122 (short)",
        DataType::U16 => "5123 (unsigned short)",
        DataType::U32 => "5125 (unsigned int)",
        DataType::F32 => "5126 (float)",
    };
    format!("{component} {}", format!("{dims:?}").to_uppercase())
}

/// A triangle list from a primitive's vertex order, strips and fans unrolled as the
/// specification's section 3.7.2.1 orders their corners.
pub(super) fn triangle_list(mode: gltf::mesh::Mode, order: &[u32]) -> std::result::Result<Vec<u32>, String> {
    use gltf::mesh::Mode;
    Ok(match mode {
        Mode::Triangles => {
            if !order.len().is_multiple_of(3) {
                return Err(format!("{} indices, not a whole number of triangles", order.len()));
            }
            order.to_vec()
        }
        Mode::TriangleStrip => (0..order.len().saturating_sub(2))
            .flat_map(|i| [order[i], order[i + 1 + i % 2], order[i + 2 - i % 2]])
            .collect(),
        _ => (1..order.len().saturating_sub(1)).flat_map(|i| [order[i], order[i + 1], order[0]]).collect(),
    })
}
