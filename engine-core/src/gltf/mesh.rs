//! Mesh primitives: vertex streams, triangle lists, generated normals and tangents.

use gltf::json;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use super::accessor;
use super::buffers::Buffers;
use crate::error::{ImportError, ImportWarning};
use crate::math::{Aabb, Vec2, Vec3, Vec4};
use crate::scene::Primitive;

/// What the importer needs to know about a primitive's material to decide on tangents.
pub(crate) struct MaterialNeeds {
    /// UV set of the normal map, when the material has one.
    pub normal_map_uv: Option<u32>,
}

fn vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}
fn vec2s(v: &[f32]) -> Vec<Vec2> {
    v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
}
fn vec4s(v: &[f32], dims: usize) -> Vec<Vec4> {
    v.chunks_exact(dims)
        .map(|c| Vec4::new(c[0], c[1], c[2], if dims == 4 { c[3] } else { 1.0 }))
        .collect()
}

/// A primitive mode as the glTF specification spells it, with its number.
fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Points => "POINTS (0)",
        Mode::Lines => "LINES (1)",
        Mode::LineLoop => "LINE_LOOP (2)",
        Mode::LineStrip => "LINE_STRIP (3)",
        Mode::Triangles => "TRIANGLES (4)",
        Mode::TriangleStrip => "TRIANGLE_STRIP (5)",
        Mode::TriangleFan => "TRIANGLE_FAN (6)",
    }
}

pub(crate) struct PrimitiveContext<'a> {
    pub mesh: usize,
    pub mesh_name: &'a str,
    pub primitive: usize,
}

impl PrimitiveContext<'_> {
    /// An accessor's error, placed: which mesh, primitive and attribute read it.
    fn placed(&self, attribute: &str) -> impl Fn(ImportError) -> ImportError + '_ {
        let attribute = attribute.to_owned();
        move |e| match e {
            ImportError::InvalidAccessor { accessor, reason } => ImportError::InvalidAccessor {
                accessor,
                reason: format!(
                    "{reason} (read as {attribute} of mesh {} ('{}') primitive {})",
                    self.mesh, self.mesh_name, self.primitive
                ),
            },
            other => other,
        }
    }

    fn invalid(&self, reason: impl Into<String>) -> ImportError {
        ImportError::InvalidPrimitive {
            mesh: self.mesh,
            name: self.mesh_name.to_string(),
            primitive: self.primitive,
            reason: reason.into(),
        }
    }
}

/// Builds one primitive; `Ok(None)` for a primitive this engine does not draw (points, lines),
/// reported as a warning.
pub(crate) fn build_primitive(
    root: &json::Root,
    buffers: &mut Buffers,
    prim: &json::mesh::Primitive,
    ctx: PrimitiveContext,
    needs: &MaterialNeeds,
    warnings: &mut Vec<ImportWarning>,
) -> Result<Option<Primitive>, ImportError> {
    let mode = match prim.mode {
        Checked::Valid(m) => m,
        Checked::Invalid => return Err(ctx.invalid("unknown primitive mode")),
    };
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        warnings.push(ImportWarning::SkippedNonTrianglePrimitive {
            mesh: ctx.mesh,
            primitive: ctx.primitive,
            mode: mode_name(mode).into(),
        });
        return Ok(None);
    }
    let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
    let pos_acc =
        attr(Semantic::Positions).ok_or_else(|| ctx.invalid("it has no POSITION attribute"))?;
    let vertex_count = accessor::count(root, pos_acc).unwrap_or(0);
    // Every attribute must have as many elements as POSITION: checked before reading any.
    for (semantic, index) in &prim.attributes {
        if let Checked::Valid(s) = semantic {
            let n = accessor::count(root, index.value()).unwrap_or(0);
            if n != vertex_count {
                return Err(ctx.invalid(format!(
                    "attribute {} has {n} elements but POSITION has {vertex_count}",
                    s.to_string()
                )));
            }
        }
    }
    let (p, _) =
        accessor::read_floats(root, buffers, pos_acc, &[3]).map_err(ctx.placed("POSITION"))?;
    let mut positions = vec3s(&p);
    let n = positions.len();
    let mut normals = match attr(Semantic::Normals) {
        Some(i) => Some(vec3s(
            &accessor::read_floats(root, buffers, i, &[3])
                .map_err(ctx.placed("NORMAL"))?
                .0,
        )),
        None => None,
    };
    let mut tangents = match attr(Semantic::Tangents) {
        Some(i) => Some(vec4s(
            &accessor::read_floats(root, buffers, i, &[4])
                .map_err(ctx.placed("TANGENT"))?
                .0,
            4,
        )),
        None => None,
    };
    let mut uv0 = match attr(Semantic::TexCoords(0)) {
        Some(i) => Some(vec2s(
            &accessor::read_floats(root, buffers, i, &[2])
                .map_err(ctx.placed("TEXCOORD_0"))?
                .0,
        )),
        None => None,
    };
    let mut uv1 = match attr(Semantic::TexCoords(1)) {
        Some(i) => Some(vec2s(
            &accessor::read_floats(root, buffers, i, &[2])
                .map_err(ctx.placed("TEXCOORD_1"))?
                .0,
        )),
        None => None,
    };
    let mut colors = match attr(Semantic::Colors(0)) {
        Some(i) => {
            let (c, dims) =
                accessor::read_floats(root, buffers, i, &[3, 4]).map_err(ctx.placed("COLOR_0"))?;
            Some(vec4s(&c, dims))
        }
        None => None,
    };

    // Indices: authored (range-checked) or generated.
    let raw: Vec<u32> = match prim.indices {
        Some(i) => {
            accessor::read_indices(root, buffers, i.value()).map_err(ctx.placed("indices"))?
        }
        None => (0..n as u32).collect(),
    };
    if let Some((position, &index)) = raw.iter().enumerate().find(|(_, &i)| i as usize >= n) {
        return Err(ImportError::IndexOutOfRange {
            mesh: ctx.mesh,
            name: ctx.mesh_name.to_string(),
            primitive: ctx.primitive,
            position,
            index,
            vertex_count: n,
        });
    }
    let mut indices = match mode {
        Mode::TriangleStrip => strip_to_list(&raw),
        Mode::TriangleFan => fan_to_list(&raw),
        _ => raw,
    };
    let extra = indices.len() % 3;
    if extra != 0 {
        indices.truncate(indices.len() - extra);
        warnings.push(ImportWarning::TruncatedIndices {
            mesh: ctx.mesh,
            primitive: ctx.primitive,
            dropped: extra,
        });
    }

    if normals.is_none() {
        // glTF: "When normals are not specified, client implementations MUST calculate flat
        // normals": each triangle gets its own three vertices.
        let unweld = |v: &mut Option<Vec<Vec2>>| {
            if let Some(s) = v.as_mut() {
                *s = indices.iter().map(|&i| s[i as usize]).collect();
            }
        };
        unweld(&mut uv0);
        unweld(&mut uv1);
        if let Some(c) = colors.as_mut() {
            *c = indices.iter().map(|&i| c[i as usize]).collect();
        }
        if let Some(t) = tangents.as_mut() {
            *t = indices.iter().map(|&i| t[i as usize]).collect();
        }
        positions = indices.iter().map(|&i| positions[i as usize]).collect();
        normals = Some(flat_normals(&positions));
        indices = (0..positions.len() as u32).collect();
        warnings.push(ImportWarning::GeneratedFlatNormals {
            mesh: ctx.mesh,
            primitive: ctx.primitive,
        });
    }
    let normals = normals.unwrap_or_default();

    if tangents.is_none() {
        if let Some(set) = needs.normal_map_uv {
            let uv = if set == 0 { uv0.as_ref() } else { uv1.as_ref() };
            if let Some(uv) = uv {
                tangents = Some(mikktspace_tangents(&positions, &normals, uv, &indices));
                warnings.push(ImportWarning::GeneratedTangents {
                    mesh: ctx.mesh,
                    primitive: ctx.primitive,
                });
            }
        }
    }

    let bounds = Aabb::from_points(positions.iter().copied());
    Ok(Some(Primitive {
        positions,
        normals,
        tangents,
        uv0,
        uv1,
        colors,
        indices,
        material: None,
        bounds,
    }))
}

/// glTF 2.0 3.7.2.1: strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}).
pub(crate) fn strip_to_list(s: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(s.len().saturating_sub(2) * 3);
    for i in 0..s.len().saturating_sub(2) {
        out.extend_from_slice(&[s[i], s[i + 1 + i % 2], s[i + 2 - i % 2]]);
    }
    out
}

/// glTF 2.0 3.7.2.1: fan triangle i is (v_{i+1}, v_{i+2}, v_0).
pub(crate) fn fan_to_list(s: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(s.len().saturating_sub(2) * 3);
    for i in 0..s.len().saturating_sub(2) {
        out.extend_from_slice(&[s[i + 1], s[i + 2], s[0]]);
    }
    out
}

/// Face normals of an unwelded triangle list. A degenerate (zero-area) triangle gets +Y so
/// that no normal is NaN.
pub(crate) fn flat_normals(positions: &[Vec3]) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(positions.len());
    for t in positions.chunks_exact(3) {
        let n = (t[1] - t[0])
            .cross(t[2] - t[0])
            .try_normalize()
            .unwrap_or(Vec3::Y);
        out.extend_from_slice(&[n, n, n]);
    }
    out
}

struct MikkGeometry<'a> {
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    uvs: &'a [Vec2],
    indices: &'a [u32],
    out: Vec<Vec4>,
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.indices[face * 3 + vert] as usize].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.indices[face * 3 + vert] as usize].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.indices[face * 3 + vert] as usize].to_array()
    }
    fn set_tangent(&mut self, t: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        let i = self.indices[face * 3 + vert] as usize;
        // Vertices that MikkTSpace cannot give a frame (isolated degenerate faces) keep the
        // default +X tangent with a positive sign.
        self.out[i] = t.map_or(Vec4::new(1.0, 0.0, 0.0, 1.0), |t| {
            Vec4::from_array(t.tangent_encoded())
        });
    }
}

/// MikkTSpace tangents (glTF's recommended algorithm), written per vertex.
pub(crate) fn mikktspace_tangents(
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
    indices: &[u32],
) -> Vec<Vec4> {
    let mut g = MikkGeometry {
        positions,
        normals,
        uvs,
        indices,
        out: vec![Vec4::new(1.0, 0.0, 0.0, 1.0); positions.len()],
    };
    // The crate's error type has no variants: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut g);
    g.out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_winding() {
        // Strip 0 1 2 3: triangles (0,1,2) and (1,3,2), i.e. OpenGL's (2,1,3) rotated: both
        // wind the same way.
        assert_eq!(strip_to_list(&[0, 1, 2, 3]), vec![0, 1, 2, 1, 3, 2]);
        assert_eq!(fan_to_list(&[0, 1, 2, 3]), vec![1, 2, 0, 2, 3, 0]);
        assert!(strip_to_list(&[0, 1]).is_empty());
        assert!(fan_to_list(&[]).is_empty());
    }

    #[test]
    fn flat_normals_of_ccw_triangle_and_degenerate() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
        ];
        let n = flat_normals(&p);
        assert_eq!(n[0], Vec3::Z);
        assert_eq!(n[3], Vec3::Y);
        assert!(n.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn mikktspace_on_a_quad_gives_the_analytic_frame() {
        // A quad in the XY plane facing +Z with u along +X and v along -Y (glTF's v points
        // down the image): T = dP/du = +X, B = dP/dv = -Y, N = +Z, and since
        // cross(N, T) = +Y = -B the handedness sign is -1.
        let positions = [
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(0., 1., 0.),
        ];
        let normals = [Vec3::Z; 4];
        let uvs = [
            Vec2::new(0., 1.),
            Vec2::new(1., 1.),
            Vec2::new(1., 0.),
            Vec2::new(0., 0.),
        ];
        let t = mikktspace_tangents(&positions, &normals, &uvs, &[0, 1, 2, 0, 2, 3]);
        for v in &t {
            assert!((v.truncate() - Vec3::X).length() < 1e-6, "{v}");
            assert_eq!(v.w, -1.0);
        }
        // With v along +Y instead, B = +Y = cross(N, T): sign +1.
        let uvs_up = [
            Vec2::new(0., 0.),
            Vec2::new(1., 0.),
            Vec2::new(1., 1.),
            Vec2::new(0., 1.),
        ];
        let t = mikktspace_tangents(&positions, &normals, &uvs_up, &[0, 1, 2, 0, 2, 3]);
        for v in &t {
            assert!((v.truncate() - Vec3::X).length() < 1e-6, "{v}");
            assert_eq!(v.w, 1.0);
        }
        // A quad rotated so that u runs along +Y: T = +Y.
        let uvs_rot = [
            Vec2::new(0., 0.),
            Vec2::new(0., 1.),
            Vec2::new(1., 1.),
            Vec2::new(1., 0.),
        ];
        let t = mikktspace_tangents(&positions, &normals, &uvs_rot, &[0, 1, 2, 0, 2, 3]);
        for v in &t {
            assert!((v.truncate() - Vec3::Y).length() < 1e-6, "{v}");
        }
    }
}
