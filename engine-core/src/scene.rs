//! The scene model: what a glTF file becomes once imported.
//!
//! A [`SceneAsset`] is one file. It owns the shared resources (meshes, materials, textures,
//! images, cameras, lights) and one [`Scene`] per glTF scene; each scene owns its node tree
//! (flattened, parents before children) with local transforms and world matrices.

use crate::error::ImportWarning;
use crate::guid::Guid;
use crate::math::{Aabb, Mat3, Mat4, Vec2, Vec3, Vec4};

pub type MeshId = usize;
pub type MaterialId = usize;
pub type TextureId = usize;
pub type ImageId = usize;
pub type CameraId = usize;
pub type LightId = usize;
/// Index of a node inside its [`Scene::nodes`].
pub type NodeId = usize;

/// One imported file.
#[derive(Debug, Clone, Default)]
pub struct SceneAsset {
    /// The file's identity used for derived GUIDs (its file name).
    pub source: String,
    pub scenes: Vec<Scene>,
    /// glTF's `scene`: the one to show when a tool is not told which.
    pub default_scene: Option<usize>,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub images: Vec<Image>,
    pub cameras: Vec<Camera>,
    pub lights: Vec<Light>,
    pub warnings: Vec<ImportWarning>,
}

impl SceneAsset {
    /// The default scene, else the first one.
    pub fn main_scene(&self) -> Option<&Scene> {
        self.default_scene
            .and_then(|i| self.scenes.get(i))
            .or_else(|| self.scenes.first())
    }

    /// The material of a primitive (`None` means glTF's default material).
    pub fn material(&self, id: Option<MaterialId>) -> &Material {
        static DEFAULT: std::sync::OnceLock<Material> = std::sync::OnceLock::new();
        id.and_then(|i| self.materials.get(i))
            .unwrap_or_else(|| DEFAULT.get_or_init(Material::default))
    }
}

/// One glTF scene: a forest of nodes.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub name: Option<String>,
    /// All nodes of the scene, each parent before its children.
    pub nodes: Vec<Node>,
    pub roots: Vec<NodeId>,
    /// The glTF scene's `extras` (scene-wide settings such as `post_fx`), as authored.
    pub extras: Option<serde_json::Value>,
    /// Its LOD groups (`MSFT_lod` or nodes' `extras.lod`), checked: levels of different
    /// groups never share a node.
    pub lod_groups: Vec<crate::lod::LodGroup>,
    /// Baked light for the scene's static geometry (docs/baking.md), attached after import
    /// by whoever loads the bake (`engine_bake::baked`); None when the scene has none, and then
    /// nothing of lightmaps exists on the GPU.
    pub lightmap: Option<SceneLightmap>,
    /// Baked light probes for what moves (crates, the robot, LOD levels the bake left out),
    /// attached with the lightmap; None: dynamic objects get the ambient term.
    pub probes: Option<SceneProbes>,
}

/// A regular grid of L2 SH light probes: `counts` along x, y, z, the first at `origin`,
/// `spacing` apart.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneProbes {
    pub origin: crate::math::Vec3,
    pub spacing: crate::math::Vec3,
    pub counts: crate::math::UVec3,
    /// Per probe (x fastest, then y, then z): the irradiance over π as SH (each radiance
    /// coefficient times its band's Â_l / π: the renderer's ambient form), photometric.
    pub coefficients: Vec<[crate::math::Vec3; 9]>,
    /// Per probe: whether it sees the level from open space (false for a probe buried in a
    /// wall, which sees back faces: it is left out of the blend).
    pub valid: Vec<bool>,
    /// Occlusion probes: per probe and shadow-mask channel (`light::mask_channels`: r, g,
    /// b, a), how much of that channel's mixed light reaches it past the static geometry (1
    /// lit, 0 occluded; 1 where no light of the channel reaches) — what moves takes its
    /// static shadows from these (beyond the shadow distance, or everywhere in Always mode).
    /// Empty: none baked (everything reaches).
    pub occlusion: Vec<[f32; 4]>,
}

impl SceneProbes {
    /// Whether the grid is usable: counts ≥ 1, finite origin, spacing above 0, one entry per
    /// probe in both lists, every coefficient finite.
    pub fn check(&self) -> Result<(), String> {
        let n = self.counts.x as u64 * self.counts.y as u64 * self.counts.z as u64;
        if self.counts.min_element() == 0 || !self.origin.is_finite() {
            return Err(format!(
                "a grid of {:?} probes at {:?}",
                self.counts, self.origin
            ));
        }
        if !self.spacing.is_finite() || self.spacing.min_element() <= 0.0 {
            return Err(format!("probe spacing {:?} (above 0)", self.spacing));
        }
        if !self.occlusion.is_empty() && self.occlusion.len() as u64 != n {
            return Err(format!(
                "{} occlusion entries for {n} probes",
                self.occlusion.len()
            ));
        }
        if !self
            .occlusion
            .iter()
            .flatten()
            .all(|o| (0.0..=1.0).contains(o))
        {
            return Err("a probe's occlusion is outside [0, 1]".into());
        }
        if self.coefficients.len() as u64 != n || self.valid.len() as u64 != n {
            return Err(format!(
                "{} coefficient sets and {} validity flags for {n} probes",
                self.coefficients.len(),
                self.valid.len()
            ));
        }
        if !self.coefficients.iter().flatten().all(|c| c.is_finite()) {
            return Err("a probe coefficient is not finite".into());
        }
        Ok(())
    }

    /// The probes around `p` and their trilinear weights (8 pairs; ≥ 0, summing to 1):
    /// outside the grid the nearest face's probes (clamped); a non-finite `p`, the first.
    pub fn trilinear(
        origin: crate::math::Vec3,
        spacing: crate::math::Vec3,
        counts: crate::math::UVec3,
        p: crate::math::Vec3,
    ) -> [(usize, f32); 8] {
        use crate::math::{UVec3, Vec3};
        let counts = counts.max(UVec3::ONE);
        let max = (counts - UVec3::ONE).as_vec3();
        let g = ((p - origin) / spacing).clamp(Vec3::ZERO, max);
        let g = if g.is_finite() { g } else { Vec3::ZERO };
        let base = g.floor().min((max - Vec3::ONE).max(Vec3::ZERO));
        let f = (g - base).clamp(Vec3::ZERO, Vec3::ONE);
        let b = base.as_uvec3();
        let index = |c: UVec3| {
            let c = c.min(counts - UVec3::ONE);
            (c.x + counts.x * (c.y + counts.y * c.z)) as usize
        };
        std::array::from_fn(|k| {
            let o = UVec3::new(k as u32 & 1, (k as u32 >> 1) & 1, (k as u32 >> 2) & 1);
            let w = |axis: usize| if o[axis] == 1 { f[axis] } else { 1.0 - f[axis] };
            (index(b + o), w(0) * w(1) * w(2))
        })
    }

    /// The weights of the blend at `p`: the trilinear ones of the surrounding valid probes,
    /// renormalised (if none of the eight is valid, all eight as they are).
    pub fn blend(&self, p: crate::math::Vec3) -> [(usize, f32); 8] {
        let w = Self::trilinear(self.origin, self.spacing, self.counts, p);
        let valid = |k: usize| self.valid.get(k).copied().unwrap_or(false);
        let total: f32 = w.iter().filter(|(k, _)| valid(*k)).map(|(_, x)| x).sum();
        w.map(|(k, x)| {
            let x = if total > 1e-6 {
                if valid(k) {
                    x / total
                } else {
                    0.0
                }
            } else {
                x
            };
            (k, x)
        })
    }

    /// The SH at `p` ([`SceneProbes::blend`] of the coefficients).
    pub fn sample(&self, p: crate::math::Vec3) -> [crate::math::Vec3; 9] {
        let mut out = [crate::math::Vec3::ZERO; 9];
        for (k, x) in self.blend(p) {
            if x == 0.0 {
                continue;
            }
            if let Some(c) = self.coefficients.get(k) {
                for (o, c) in out.iter_mut().zip(c) {
                    *o += *c * x;
                }
            }
        }
        out
    }

    /// The occlusion of the four mask channels at `p` (the same blend; 1 without occlusion
    /// probes).
    pub fn sample_occlusion(&self, p: crate::math::Vec3) -> [f32; 4] {
        if self.occlusion.is_empty() {
            return [1.0; 4];
        }
        let mut out = [0.0f32; 4];
        for (k, x) in self.blend(p) {
            if let Some(o) = self.occlusion.get(k) {
                for c in 0..4 {
                    out[c] += o[c] * x;
                }
            }
        }
        out
    }
}

/// A scene's lightmap: one atlas of irradiance and, per lightmapped primitive of a node, the
/// affine map from its TEXCOORD_1 into the atlas.
#[derive(Debug, Clone, Default)]
pub struct SceneLightmap {
    /// Irradiance arriving at each texel's surface point (linear RGB, photometric: lux where
    /// the level's lights are glTF's), alpha 1 where a texel is covered or dilated, 0 where
    /// no chart is.
    pub image: crate::image::HdrImage,
    /// `(node, primitive index in the node's mesh)` → `(scale.x, scale.y, offset.x,
    /// offset.y)`: the atlas UV is `uv1 × scale + offset` (0..1 over the atlas, v down).
    pub transforms: std::collections::BTreeMap<(NodeId, usize), crate::math::Vec4>,
    /// The shadow mask, the atlas's size: per texel, channel c (red, green, blue, alpha) is
    /// how much of the mixed light with mask channel c (`light::mask_channels`) that reaches
    /// the texel gets there past the static geometry (1 lit, 0 occluded; 1 where no light of
    /// the channel reaches); the coverage is the atlas's alpha. None when no light has a
    /// channel.
    pub shadow_mask: Option<crate::image::HdrImage>,
}

impl Scene {
    /// World-space bounds of every mesh vertex of the scene (exact: vertices are transformed,
    /// not boxes).
    pub fn world_aabb(&self, asset: &SceneAsset) -> Aabb {
        let mut b = Aabb::EMPTY;
        for node in &self.nodes {
            if let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m)) {
                for p in &mesh.primitives {
                    for v in &p.positions {
                        b.grow(node.world.transform_point3(*v));
                    }
                }
            }
        }
        b
    }

    pub fn find(&self, name: &str) -> Option<&Node> {
        self.nodes.iter().find(|n| n.name.as_deref() == Some(name))
    }
}

#[derive(Debug, Clone)]
pub struct Node {
    pub name: Option<String>,
    pub guid: Guid,
    /// The node's index in the glTF file (for messages and round trips).
    pub gltf_index: usize,
    pub parent: Option<NodeId>,
    pub children: Vec<NodeId>,
    pub transform: crate::math::Transform,
    /// The authored local matrix (equal to `transform.to_matrix()` unless authored as a matrix).
    pub local: Mat4,
    pub world: Mat4,
    pub mesh: Option<MeshId>,
    pub camera: Option<CameraId>,
    pub light: Option<LightId>,
    /// The node's glTF `extras`, kept as JSON for gameplay data.
    pub extras: Option<serde_json::Value>,
}

#[derive(Debug, Clone, Default)]
pub struct Mesh {
    pub name: Option<String>,
    pub primitives: Vec<Primitive>,
}

/// A triangle list with its vertex streams. All streams present have `positions.len()`
/// entries; `indices.len()` is a multiple of 3 and every index is below `positions.len()`.
#[derive(Debug, Clone, Default)]
pub struct Primitive {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// xyz tangent, w = bitangent sign (glTF convention). Present when authored, or generated
    /// with MikkTSpace when the material has a normal map; absent otherwise (nothing uses it).
    pub tangents: Option<Vec<Vec4>>,
    pub uv0: Option<Vec<Vec2>>,
    pub uv1: Option<Vec<Vec2>>,
    /// Linear RGBA vertex colours (COLOR_0).
    pub colors: Option<Vec<Vec4>>,
    pub indices: Vec<u32>,
    pub material: Option<MaterialId>,
    /// Object-space bounds of `positions`.
    pub bounds: Aabb,
}

impl Primitive {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Heap bytes held by this primitive's streams (for memory reports).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.positions.capacity() * size_of::<Vec3>()
            + self.normals.capacity() * size_of::<Vec3>()
            + self
                .tangents
                .as_ref()
                .map_or(0, |t| t.capacity() * size_of::<Vec4>())
            + self
                .uv0
                .as_ref()
                .map_or(0, |t| t.capacity() * size_of::<Vec2>())
            + self
                .uv1
                .as_ref()
                .map_or(0, |t| t.capacity() * size_of::<Vec2>())
            + self
                .colors
                .as_ref()
                .map_or(0, |t| t.capacity() * size_of::<Vec4>())
            + self.indices.capacity() * size_of::<u32>()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlphaMode {
    Opaque,
    /// Alpha-tested: fragments with alpha below the cutoff are discarded.
    Mask,
    Blend,
}

/// The engine's material. Textures: base colour (sRGB), normal (linear), and one MOES mask
/// (linear; R metallic, G occlusion, B emission mask, A smoothness) packed at import from
/// glTF's metallicRoughness, occlusion and emissive textures. The shader combines them as
///
/// ```text
/// metallic   = metallic_factor * mask.r
/// occlusion  = 1 + occlusion_strength * (mask.g - 1)
/// emission   = emissive * mask.b
/// smoothness = 1 - roughness_factor * (1 - mask.a)      (roughness = 1 - smoothness)
/// ```
///
/// and without a mask texture every mask channel reads as (1, 1, 1, 0), i.e. the factors.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    /// Linear RGBA.
    pub base_color: Vec4,
    pub base_texture: Option<TextureRef>,
    pub metallic: f32,
    /// glTF's roughness factor (the perceptual roughness = 1 - smoothness).
    pub roughness: f32,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    pub occlusion_strength: f32,
    /// Linear RGB emission = emissiveFactor x KHR_materials_emissive_strength (x the hue of the
    /// emissive texture, when one was packed into the mask).
    pub emissive: Vec3,
    pub mask_texture: Option<TextureRef>,
    pub alpha_mode: AlphaMode,
    pub alpha_cutoff: f32,
    pub double_sided: bool,
    /// KHR_materials_unlit.
    pub unlit: bool,
    /// The shader the author asked for in the material's `extras.shader` (e.g. "Ice",
    /// "GeneratorEnergy"); `None` means the standard Lit (or Unlit with `unlit`). A renderer
    /// that does not know the name draws the material in magenta in development builds.
    pub shader: Option<String>,
    /// The material's `extras` object as authored (the shader's parameters live there; the
    /// renderer's material kind reads and validates the ones it knows). Empty when none.
    pub extras: serde_json::Map<String, serde_json::Value>,
    /// KHR_materials_volume: the thickness of the volume under the surface in the mesh's
    /// units (`thicknessFactor`; 0: thin-walled, the default), its map (the G channel scales
    /// the factor), and the Beer–Lambert absorption: white light turns `attenuation_color`
    /// after travelling `attenuation_distance` (world units; infinite: no absorption). Lit
    /// ignores them; kinds that transmit light (Ice) read them.
    pub thickness: f32,
    pub thickness_texture: Option<TextureRef>,
    pub attenuation_distance: f32,
    pub attenuation_color: Vec3,
    /// Extra colour layers (sRGB, like the base map) named by glTF texture index in the
    /// material's `extras.layers` (up to [`MAX_LAYERS`], in order): the layers painted over
    /// the base by vertex colour (TriplanarEnvironment) or laid on top by the surface's
    /// orientation (TriplanarVegetation). Lit ignores them.
    pub layers: [Option<TextureRef>; MAX_LAYERS],
}

/// How many extra colour layers a material can name in `extras.layers`.
pub const MAX_LAYERS: usize = 3;

impl Material {
    /// Smoothness = 1 - roughness factor (the source game's convention).
    pub fn smoothness(&self) -> f32 {
        1.0 - self.roughness
    }

    pub fn texture_refs(&self) -> impl Iterator<Item = &TextureRef> {
        [
            &self.base_texture,
            &self.normal_texture,
            &self.mask_texture,
            &self.thickness_texture,
        ]
        .into_iter()
        .chain(&self.layers)
        .flatten()
    }
}

impl Default for Material {
    /// glTF's default material: white, fully metallic, fully rough.
    fn default() -> Self {
        Self {
            name: None,
            base_color: Vec4::ONE,
            base_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_strength: 1.0,
            emissive: Vec3::ZERO,
            mask_texture: None,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            double_sided: false,
            unlit: false,
            shader: None,
            extras: serde_json::Map::new(),
            thickness: 0.0,
            thickness_texture: None,
            attenuation_distance: f32::INFINITY,
            attenuation_color: Vec3::ONE,
            layers: [None; MAX_LAYERS],
        }
    }
}

/// A use of a texture by a material: which UV set, and `KHR_texture_transform`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureRef {
    pub texture: TextureId,
    /// 0 for TEXCOORD_0, 1 for TEXCOORD_1.
    pub tex_coord: u32,
    pub transform: UvTransform,
}

/// `KHR_texture_transform`: uv' = T(offset) * R(rotation) * S(scale) * uv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvTransform {
    pub offset: Vec2,
    /// Radians, counter-clockwise in UV space as the extension defines it.
    pub rotation: f32,
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        Self {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
        }
    }
}

impl UvTransform {
    pub fn is_identity(&self) -> bool {
        *self == Self::default()
    }

    /// The 3x3 matrix of the extension's specification (column-major, for `mat3x3` uniforms).
    pub fn matrix(&self) -> Mat3 {
        let (s, c) = self.rotation.sin_cos();
        let translation = Mat3::from_cols(Vec3::X, Vec3::Y, self.offset.extend(1.0));
        // GLSL of the specification: mat3(c, s, 0, -s, c, 0, 0, 0, 1), column by column.
        let rotation = Mat3::from_cols(Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::Z);
        let scale = Mat3::from_diagonal(self.scale.extend(1.0));
        translation * rotation * scale
    }

    pub fn apply(&self, uv: Vec2) -> Vec2 {
        (self.matrix() * uv.extend(1.0)).truncate()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorSpace {
    Srgb,
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TextureUse {
    BaseColor,
    Normal,
    /// The packed MOES mask.
    Mask,
    /// KHR_materials_volume's thickness map (G channel).
    Thickness,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    Nearest,
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Sampler {
    pub mag_filter: Filter,
    pub min_filter: Filter,
    /// `None`: no mipmaps (glTF's NEAREST / LINEAR min filters).
    pub mipmap_filter: Option<Filter>,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl Default for Sampler {
    /// glTF leaves an absent sampler to the implementation: trilinear, repeat.
    fn default() -> Self {
        Self {
            mag_filter: Filter::Linear,
            min_filter: Filter::Linear,
            mipmap_filter: Some(Filter::Linear),
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
        }
    }
}

/// An image as sampled by a material: the colour space follows from the use.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub image: ImageId,
    pub sampler: Sampler,
    pub color_space: ColorSpace,
    pub usage: TextureUse,
}

/// 8-bit RGBA pixels, rows top to bottom (glTF's UV origin is the top-left corner).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// The URI, or `bufferView N`, or `mask(material N)` for packed masks.
    pub source: String,
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl Image {
    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Camera {
    Perspective {
        /// Vertical field of view in radians.
        yfov: f32,
        /// `None`: use the target's aspect ratio.
        aspect_ratio: Option<f32>,
        znear: f32,
        /// `None`: infinite far plane.
        zfar: Option<f32>,
    },
    Orthographic {
        xmag: f32,
        ymag: f32,
        znear: f32,
        zfar: f32,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum LightKind {
    /// Shines along the node's -Z.
    Directional,
    Point,
    /// Cone along the node's -Z; angles in radians from the axis.
    Spot {
        inner_cone_angle: f32,
        outer_cone_angle: f32,
    },
}

/// `KHR_lights_punctual`. Intensity in glTF units: lux for directional lights, candela for
/// point and spot lights.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Light {
    pub name: Option<String>,
    pub kind: LightKind,
    /// Linear RGB.
    pub color: [f32; 3],
    pub intensity: f32,
    /// `None`: infinite range.
    pub range: Option<f32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 × 2 × 2 grid holding an affine field in c0: reproduced exactly inside by the
    /// trilinear blend; a buried (invalid) probe is left out and the others' weights
    /// renormalised; with all eight invalid, the plain blend; bad grids refused.
    #[test]
    fn probe_blends_reproduce_affine_fields_and_skip_buried_probes() {
        use crate::math::{UVec3, Vec3};
        let f = |p: Vec3| 1.0 + 0.5 * p.x - 0.25 * p.y + 2.0 * p.z;
        let (origin, spacing, counts) = (
            Vec3::new(-1.0, 0.0, 2.0),
            Vec3::new(1.0, 2.0, 0.5),
            UVec3::new(3, 2, 2),
        );
        let mut coefficients = Vec::new();
        for z in 0..2 {
            for y in 0..2 {
                for x in 0..3 {
                    let at = origin + spacing * Vec3::new(x as f32, y as f32, z as f32);
                    let mut c = [Vec3::ZERO; 9];
                    c[0] = Vec3::splat(f(at));
                    coefficients.push(c);
                }
            }
        }
        let mut g = SceneProbes {
            origin,
            spacing,
            counts,
            coefficients,
            valid: vec![true; 12],
            occlusion: Vec::new(),
        };
        assert!(g.check().is_ok());
        for p in [
            Vec3::new(-0.5, 1.0, 2.2),
            Vec3::new(0.7, 0.3, 2.4),
            Vec3::new(-1.0, 2.0, 2.5),
        ] {
            assert!((g.sample(p)[0].x - f(p)).abs() < 1e-5, "{p}");
        }
        // Probe 0 (at the origin) buried: a point in its cell blends the seven others, their
        // weights scaled to sum to one — a constant field stays constant.
        let p = Vec3::new(-0.75, 0.5, 2.1);
        for c in &mut g.coefficients {
            c[0] = Vec3::splat(3.0);
        }
        g.coefficients[0][0] = Vec3::splat(-100.0);
        g.valid[0] = false;
        assert!((g.sample(p)[0].x - 3.0).abs() < 1e-5);
        // All eight of a cell invalid: the plain blend (nothing better to do).
        g.valid = vec![false; 12];
        let w = SceneProbes::trilinear(origin, spacing, counts, p);
        let plain: f32 = w.iter().map(|(k, x)| g.coefficients[*k][0].x * x).sum();
        assert!((g.sample(p)[0].x - plain).abs() < 1e-4);
        g.valid.pop();
        assert!(g.check().is_err());
        g.valid.push(true);
        g.spacing.y = 0.0;
        assert!(g.check().is_err());
    }

    #[test]
    fn uv_transform_matches_extension_example() {
        // By hand from the extension's GLSL: scale (2,1), then rotate 90 degrees, then offset.
        let t = UvTransform {
            offset: Vec2::new(0.5, 0.0),
            rotation: std::f32::consts::FRAC_PI_2,
            scale: Vec2::new(2.0, 1.0),
        };
        // uv (1, 0) -> scaled (2, 0) -> columns (c, s), (-s, c) give (2c, 2s) = (0, 2)
        // -> offset -> (0.5, 2).
        let p = t.apply(Vec2::new(1.0, 0.0));
        assert!((p - Vec2::new(0.5, 2.0)).length() < 1e-6, "{p}");
        assert!(UvTransform::default().is_identity());
        assert_eq!(
            UvTransform::default().apply(Vec2::new(0.3, 0.7)),
            Vec2::new(0.3, 0.7)
        );
    }

    #[test]
    fn default_material_is_gltf_default() {
        let m = Material::default();
        assert_eq!(m.base_color, Vec4::ONE);
        assert_eq!(m.metallic, 1.0);
        assert_eq!(m.smoothness(), 0.0);
        assert_eq!(m.alpha_mode, AlphaMode::Opaque);
    }
}
