//! The triplanar kinds of the source (its artists' "simple, normal, vegetation and
//! environment"): Lit with every map projected along the three axes of world or object space
//! instead of read through UVs (shaders/common/triplanar.wgsl), for the factory's walls, rock
//! and concrete that have no good UVs. Registered like a user's kinds:
//!
//! - `Triplanar`: base map and MOES mask projected; vertex colours tint as in Lit.
//! - `TriplanarNormal`: and the normal map, through a tangent frame per projection.
//! - `TriplanarVegetation`: and a top layer (the first of `extras.layers`) where the surface
//!   faces `up`, painted by the vertex colour's red channel when the mesh has colours.
//! - `TriplanarEnvironment`: and up to three layers painted over the base by the vertex
//!   colour's red, green and blue channels.
//!
//! The vertex layout carries no UV sets and no tangents ([`Keyword::Triplanar`]): the
//! projection makes both. No alpha test (a cut-out would need the projection in the shadow
//! caster too; a MASK material is refused with an error, not drawn opaque). No wind sway for
//! vegetation: the factory's growth is indoors, on walls and floors, and a vertex animation
//! would also have to move the shadow casters and the physics' view of the mesh.

use engine_core::scene::{AlphaMode, Material};

use super::gpu::MaterialData;
use super::kind::MaterialKind;
use super::library::{keywords, ShaderDesc};
use super::params::Params;
use super::variant::{Keyword, Keywords};

/// What every triplanar kind reacts to: Lit's keywords without the UV-bound ones (UV1), the
/// alpha test and the normal map (the normal-mapped kinds add it); with LIGHTMAP and PROBES
/// (baked light: level geometry is what these kinds paint).
const PROJECTED: Keywords = keywords(&[
    Keyword::BaseMap,
    Keyword::MaskMap,
    Keyword::Emission,
    Keyword::VertexColor,
    Keyword::AdditionalLights,
    Keyword::Shadows,
    Keyword::UnitShadows,
    Keyword::LodFade,
    Keyword::Lightmap,
    Keyword::Probes,
]);

const fn desc(
    file: &'static str,
    source: &'static str,
    extra: &[Keyword],
    always: &[Keyword],
    requires: &'static [(Keyword, Keyword)],
) -> ShaderDesc {
    ShaderDesc {
        file,
        source,
        keywords: PROJECTED.union(keywords(extra)).union(keywords(always)),
        axes: &[super::library::builtin::SHADOW_PCF],
        always: keywords(always),
        requires,
    }
}

/// `Triplanar` (shaders/triplanar.wgsl without NORMAL_MAP).
pub const SIMPLE: ShaderDesc = desc(
    "shaders/triplanar.wgsl",
    include_str!("../../../shaders/triplanar.wgsl"),
    &[],
    &[Keyword::Triplanar],
    &[],
);
/// `TriplanarNormal` (the same file, with NORMAL_MAP when the material has a normal map).
pub const NORMAL: ShaderDesc = desc(
    "shaders/triplanar.wgsl",
    include_str!("../../../shaders/triplanar.wgsl"),
    &[Keyword::NormalMap],
    &[Keyword::Triplanar],
    &[],
);
/// `TriplanarVegetation` (its top layer shows without vertex colours too).
pub const VEGETATION: ShaderDesc = desc(
    "shaders/triplanar_vegetation.wgsl",
    include_str!("../../../shaders/triplanar_vegetation.wgsl"),
    &[Keyword::NormalMap, Keyword::Layers],
    &[Keyword::Triplanar],
    &[],
);
/// `TriplanarEnvironment`: its layers are painted by the vertex colours, so a mesh without
/// them gets no LAYERS (the layer maps are neither bound nor uploaded).
pub const ENVIRONMENT: ShaderDesc = desc(
    "shaders/triplanar_environment.wgsl",
    include_str!("../../../shaders/triplanar_environment.wgsl"),
    &[Keyword::NormalMap, Keyword::Layers],
    &[Keyword::Triplanar],
    &[(Keyword::Layers, Keyword::VertexColor)],
);

/// The space the maps are projected in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    /// World space: the texture stays in the world as the object moves (walls, terrain).
    World,
    /// The mesh's own space: the texture moves with the object (props, doors).
    Object,
}

/// The parameters, with the defaults a material that names none gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriplanarParams {
    /// The blend's exponent k: each projection weighs |n_axis|^k (1: soft, 64: hard seams).
    pub sharpness: f32,
    /// Repeats of the maps per unit of the projection space.
    pub scale: f32,
    pub space: Space,
    /// Vegetation: the direction the top layer grows on (normalised), where it starts
    /// (`cover`: the cosine between the normal and `up` at the middle of the transition) and
    /// how soft the transition is (± `softness` round `cover`).
    pub up: [f32; 3],
    pub cover: f32,
    pub softness: f32,
}

impl Default for TriplanarParams {
    fn default() -> Self {
        TriplanarParams {
            sharpness: 4.0,
            scale: 1.0,
            space: Space::World,
            up: [0.0, 1.0, 0.0],
            cover: 0.6,
            softness: 0.1,
        }
    }
}

/// The keys the kinds read from `extras` (`layers` is read by the importer,
/// engine_core::scene::Material::layers).
pub const KEYS: &[&str] = &[
    "sharpness",
    "scale",
    "space",
    "up",
    "cover",
    "softness",
    "layers",
];

impl TriplanarParams {
    /// `m`'s parameters (defaults for those it does not name), or the first wrong one and why.
    pub fn of(m: &Material) -> Result<TriplanarParams, String> {
        let e = Params(&m.extras);
        let d = TriplanarParams::default();
        Ok(TriplanarParams {
            sharpness: e.number("sharpness", 1.0, 64.0)?.unwrap_or(d.sharpness),
            scale: e.number("scale", 1.0e-4, 1.0e4)?.unwrap_or(d.scale),
            space: match e.choice("space", &["world", "object"])? {
                Some(1) => Space::Object,
                _ => Space::World,
            },
            up: e.direction("up")?.unwrap_or(d.up),
            cover: e.number("cover", -1.0, 1.0)?.unwrap_or(d.cover),
            softness: e.number("softness", 0.0, 2.0)?.unwrap_or(d.softness),
        })
    }

    /// The rows of the material block's `extra` the shaders read.
    pub fn rows(&self) -> [[f32; 4]; 8] {
        let mut rows = [[0.0; 4]; 8];
        rows[0] = [
            self.sharpness,
            self.scale,
            (self.space == Space::Object) as u32 as f32,
            0.0,
        ];
        rows[1] = [self.up[0], self.up[1], self.up[2], self.cover];
        rows[2] = [self.softness, 0.0, 0.0, 0.0];
        rows
    }
}

/// Which of the four.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Simple,
    Normal,
    Vegetation,
    Environment,
}

/// A triplanar kind.
pub struct Triplanar(pub Variant);

impl MaterialKind for Triplanar {
    fn name(&self) -> &'static str {
        match self.0 {
            Variant::Simple => "Triplanar",
            Variant::Normal => "TriplanarNormal",
            Variant::Vegetation => "TriplanarVegetation",
            Variant::Environment => "TriplanarEnvironment",
        }
    }
    fn shader(&self) -> ShaderDesc {
        match self.0 {
            Variant::Simple => SIMPLE,
            Variant::Normal => NORMAL,
            Variant::Vegetation => VEGETATION,
            Variant::Environment => ENVIRONMENT,
        }
    }
    fn check(&self, m: &Material) -> Result<(), String> {
        TriplanarParams::of(m)?;
        if m.alpha_mode == AlphaMode::Mask {
            return Err("alpha mode MASK is not supported by the triplanar kinds (the cut-out would need the projection in the shadow caster); use OPAQUE or BLEND".into());
        }
        let vegetation = self.0 == Variant::Vegetation;
        if !vegetation
            && ["up", "cover", "softness"]
                .iter()
                .any(|k| m.extras.contains_key(*k))
        {
            return Err(format!(
                "`up`, `cover` and `softness` are read by TriplanarVegetation, not {}",
                self.name()
            ));
        }
        let named = m.layers.iter().flatten().count();
        match self.0 {
            Variant::Simple | Variant::Normal if named > 0 => Err(format!(
                "`layers` is read by TriplanarVegetation and TriplanarEnvironment, not {}",
                self.name()
            )),
            Variant::Simple | Variant::Normal => Ok(()),
            _ if m.base_texture.is_none() => Err(format!(
                "{} needs a base colour texture (the layer under the others)",
                self.name()
            )),
            Variant::Vegetation if named != 1 || m.layers[0].is_none() => Err(
                "TriplanarVegetation needs exactly one entry in `layers` (the top layer)".into(),
            ),
            _ if named == 0 => Err("TriplanarEnvironment needs 1 to 3 entries in `layers`".into()),
            _ => Ok(()),
        }
    }
    fn parameters(&self, m: &Material) -> MaterialData {
        let mut d = MaterialData::from_material(m);
        d.extra = TriplanarParams::of(m).unwrap_or_default().rows();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::library::ShaderLibrary;
    use serde_json::json;

    fn with(shader: &str, extras: serde_json::Value) -> Material {
        let mut extras = extras.as_object().unwrap().clone();
        extras.insert("shader".into(), json!(shader));
        Material {
            shader: Some(shader.into()),
            extras,
            ..Default::default()
        }
    }

    #[test]
    fn parameters_read_with_defaults_and_bad_ones_are_named() {
        let d = TriplanarParams::of(&with("Triplanar", json!({}))).unwrap();
        assert_eq!(d, TriplanarParams::default());
        let p = TriplanarParams::of(&with(
            "TriplanarVegetation",
            json!({"sharpness": 8, "scale": 0.5, "space": "object", "up": [0, 0, 2], "cover": 0.2}),
        ))
        .unwrap();
        assert_eq!(p.rows()[0], [8.0, 0.5, 1.0, 0.0]);
        assert_eq!(p.rows()[1], [0.0, 0.0, 1.0, 0.2]);
        for (extras, says) in [
            (
                json!({"sharpness": 0.5}),
                "`sharpness` must be within 1 and 64",
            ),
            (json!({"scale": 0}), "`scale` must be within"),
            (json!({"space": "tangent"}), "`space` must be one of"),
            (json!({"up": [0, 0, 0]}), "`up` must not be zero"),
            (json!({"cover": 2}), "`cover` must be within -1 and 1"),
        ] {
            let e = TriplanarParams::of(&with("Triplanar", extras.clone())).unwrap_err();
            assert!(e.starts_with(says), "{extras}: {e}");
        }
    }

    #[test]
    fn the_kinds_refuse_what_they_cannot_draw() {
        let tex = engine_core::scene::TextureRef {
            texture: 0,
            tex_coord: 0,
            transform: Default::default(),
        };
        let check = |v: Variant, m: &Material| Triplanar(v).check(m);
        let mut m = with("Triplanar", json!({}));
        assert!(check(Variant::Simple, &m).is_ok());
        m.alpha_mode = AlphaMode::Mask;
        assert!(check(Variant::Simple, &m).unwrap_err().contains("MASK"));
        let mut m = with("Triplanar", json!({"cover": 0.3}));
        assert!(check(Variant::Normal, &m).unwrap_err().contains("`cover`"));
        m.extras.remove("cover");
        m.layers[0] = Some(tex);
        assert!(check(Variant::Simple, &m).unwrap_err().contains("`layers`"));
        // Layered kinds need a base map and their layers.
        assert!(check(Variant::Environment, &m)
            .unwrap_err()
            .contains("base colour texture"));
        m.base_texture = Some(tex);
        assert!(check(Variant::Environment, &m).is_ok());
        assert!(check(Variant::Vegetation, &m).is_ok());
        m.layers[1] = Some(tex);
        assert!(check(Variant::Vegetation, &m)
            .unwrap_err()
            .contains("exactly one"));
        m.layers = [None; 3];
        assert!(check(Variant::Environment, &m)
            .unwrap_err()
            .contains("1 to 3"));
    }

    /// The projection is every variant's, and it removes the UV and tangent streams (but for
    /// TEXCOORD_1 in LIGHTMAP variants: the lightmap is not projected).
    #[test]
    fn every_variant_projects_and_reads_no_uvs_or_tangents() {
        use crate::material::vertex::VertexLayout;
        for shader in [SIMPLE, NORMAL, VEGETATION, ENVIRONMENT] {
            for k in ShaderLibrary::requestable(&shader) {
                assert!(k.has(Keyword::Triplanar));
                let l = VertexLayout::of(k);
                assert!(!l.uv0 && !l.tangent, "{} {k:?}", shader.file);
                assert_eq!(l.uv1, k.has(Keyword::Lightmap), "{} {k:?}", shader.file);
            }
        }
        assert!(
            !SIMPLE.keywords.has(Keyword::NormalMap) && NORMAL.keywords.has(Keyword::NormalMap)
        );
    }

    /// TriplanarEnvironment's layers need vertex colours to show: without them the mesh's
    /// variant has no LAYERS and the scene prepares (uploads) only the base map; with them,
    /// the base and both layers. Vegetation's top layer shows (and is uploaded) either way.
    #[test]
    fn environment_layers_are_only_prepared_for_meshes_with_vertex_colours() {
        use crate::material::gpu::{texture_mask, variant_of};
        use engine_core::procedural::{cuboid, uniform_image, SceneBuilder};
        use engine_core::scene::{Material, TextureUse};
        for (colours, kind, layers) in [
            (false, "TriplanarEnvironment", false),
            (true, "TriplanarEnvironment", true),
            (false, "TriplanarVegetation", true),
        ] {
            let mut b = SceneBuilder::new("layers");
            let base = b.texture(
                uniform_image("base", 2, [200, 0, 0, 255]),
                TextureUse::BaseColor,
            );
            let l1 = b.texture(
                uniform_image("l1", 2, [0, 200, 0, 255]),
                TextureUse::BaseColor,
            );
            let l2 = b.texture(
                uniform_image("l2", 2, [0, 0, 200, 255]),
                TextureUse::BaseColor,
            );
            let mut extras = serde_json::Map::new();
            extras.insert("shader".into(), kind.into());
            let m = Material {
                shader: Some(kind.into()),
                extras,
                base_texture: Some(base),
                // Vegetation takes one layer (its top), the environment up to three.
                layers: [
                    Some(l1),
                    Some(l2).filter(|_| kind == "TriplanarEnvironment"),
                    None,
                ],
                ..Default::default()
            };
            let mi = b.material(m.clone());
            let mut p = cuboid(engine_core::math::Vec3::ONE);
            p.uv0 = None;
            p.tangents = None;
            if colours {
                p.colors = Some(vec![
                    engine_core::math::Vec4::X + engine_core::math::Vec4::W;
                    p.positions.len()
                ]);
            }
            let mesh = b.mesh(p.clone(), Some(mi));
            b.node(Some(mesh), engine_core::math::Mat4::IDENTITY);
            let asset = b.build();
            let shader = if kind == "TriplanarEnvironment" {
                ENVIRONMENT
            } else {
                VEGETATION
            };
            let k = variant_of(&shader, &asset, &m, &p, false);
            assert_eq!(
                k.has(Keyword::Layers),
                layers,
                "{kind} colours {colours}: {k:?}"
            );
            assert_eq!(texture_mask(k) >> 4 != 0, layers);
            let prepared = crate::prepare_scene(
                &asset,
                &asset.scenes[0],
                &crate::profile::RenderConfig::default(),
                &crate::material::MaterialRegistry::default(),
            )
            .unwrap();
            let want = match (layers, kind) {
                (false, _) => 1,
                (true, "TriplanarEnvironment") => 3,
                (true, _) => 2,
            };
            assert_eq!(prepared.textures.len(), want, "{kind} colours {colours}");
        }
    }
}
