//! A bake scene from an imported glTF scene: every mesh instance's triangles in world space,
//! a surface per triangle from its material, the scene's `KHR_lights_punctual` lights.
//!
//! Albedo: the base colour factor times the base colour texture at the hit (bilinear,
//! repeating, through the map's TEXCOORD set and KHR_texture_transform: `TexturedAlbedo`);
//! the texture's mean stands in for primitives without the UV set. Cut-outs (alpha mode MASK)
//! let rays through where their alpha is under the cutoff. Emission: the material's linear
//! emission (factor × strength). Unlit and transparent (blended) materials are surfaces like
//! the others. Lights: a directional light's illuminance is colour × intensity
//! (lux) along the node's −Z; point and spot lights colour × intensity (candela) at the node,
//! spots along −Z, with their range — the units and conventions the renderer uses.
//!
//! What is baked: the static geometry — every mesh node but crates (`extras.crate`: bodies
//! that move) and the coarser levels of LOD groups (they stand where level 0 stands; they are
//! lit by the ambient term when shown), with their subtrees. Lights by their node's
//! `extras.mode` (engine_core::light::LightMode): realtime ones are left out, mixed ones give
//! their bounced light only, baked ones their direct light too.
//!
//! Generators (`extras.generator`) switch their glow at run time, so their emission is not
//! baked (the lightmap would keep the glow of a generator switched off); they still block and
//! reflect light.
//!
//! Units: lights are photometric; emission and the sky are authored display-relative (as the
//! renderer draws them, docs/rendering.md): `display_to_physical` (the reciprocal of the
//! level's light exposure) brings them to the lights' units, so the lightmap holds one
//! quantity that the renderer pre-exposes like a light.

use engine_core::image::srgb_to_linear;
use engine_core::light::LightMode;
use engine_core::math::{Vec2, Vec3, Vec4};
use engine_core::scene::{ColorSpace, LightKind, NodeId, Scene, SceneAsset};

use crate::{AlbedoMap, BakeError, BakeScene, Light, Surface, TexturedAlbedo};

/// What `from_scene` built: the scene and, per triangle, where it came from.
pub struct FromScene {
    pub scene: BakeScene,
    /// World-space triangles, in the order of the scene's surfaces.
    pub triangles: Vec<[Vec3; 3]>,
    /// Per triangle: (node, mesh, primitive, triangle index in the primitive).
    pub sources: Vec<(usize, usize, usize, u32)>,
    /// Per triangle: its group (an index into `groups`).
    pub group_of: Vec<u32>,
    /// The groups: (node, primitive index in its mesh), one per drawn primitive.
    pub groups: Vec<(NodeId, usize)>,
    /// Per triangle: its corners' TEXCOORD_1, when the primitive has it.
    pub authored: Vec<Option<[Vec2; 3]>>,
}

/// How [`from_scene_with`] builds the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    /// Constant sky radiance, display-relative (as the renderer's ambient term).
    pub sky: Vec3,
    /// What display-relative quantities (emission, the sky) are multiplied by to be in the
    /// lights' units: 1 / the level's light exposure (1 without a physical exposure).
    pub display_to_physical: f32,
}

/// Which nodes are not static geometry: crates, the coarser levels of LOD groups, and their
/// subtrees (nodes come parents first).
pub fn dynamic_nodes(scene: &Scene) -> Vec<bool> {
    let mut out = vec![false; scene.nodes.len()];
    for g in &scene.lod_groups {
        for l in g.levels.iter().skip(1) {
            if let Some(x) = out.get_mut(l.node) {
                *x = true;
            }
        }
    }
    for (i, node) in scene.nodes.iter().enumerate() {
        let moving = node
            .extras
            .as_ref()
            .is_some_and(|e| e.get("crate").is_some());
        let inherited = node
            .parent
            .is_some_and(|p| out.get(p).copied().unwrap_or(false));
        out[i] = out[i] || moving || inherited;
    }
    out
}

/// The mean linear RGB of a texture's image (white for a reference that names nothing).
fn mean_colour(asset: &SceneAsset, texture: usize) -> Vec3 {
    let Some(image) = asset
        .textures
        .get(texture)
        .and_then(|t| asset.images.get(t.image))
    else {
        return Vec3::ONE;
    };
    let mut sum = [0.0f64; 3];
    let n = image.pixels.len() / 4;
    if n == 0 {
        return Vec3::ONE;
    }
    for px in image.pixels.chunks_exact(4) {
        for (s, &c) in sum.iter_mut().zip(px) {
            *s += srgb_to_linear(c as f32 / 255.0) as f64;
        }
    }
    Vec3::new(
        (sum[0] / n as f64) as f32,
        (sum[1] / n as f64) as f32,
        (sum[2] / n as f64) as f32,
    )
}

/// A texture's image as linear colours (sRGB decoded for colour textures), with its alpha
/// when `alpha` (a cut-out reads it).
fn albedo_map(image: &engine_core::scene::Image, space: ColorSpace, alpha: bool) -> AlbedoMap {
    let n = image.width as usize * image.height as usize;
    if image.pixels.len() != 4 * n || n == 0 {
        return white();
    }
    let decode = |c: u8| {
        let v = c as f32 / 255.0;
        if space == ColorSpace::Srgb {
            srgb_to_linear(v)
        } else {
            v
        }
    };
    AlbedoMap {
        width: image.width,
        height: image.height,
        texels: image
            .pixels
            .chunks_exact(4)
            .map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2])))
            .collect(),
        alpha: if alpha {
            image
                .pixels
                .chunks_exact(4)
                .map(|p| p[3] as f32 / 255.0)
                .collect()
        } else {
            Vec::new()
        },
    }
}

/// A one-texel white map (what an unreadable texture, or a cut-out without one, reads).
fn white() -> AlbedoMap {
    AlbedoMap {
        width: 1,
        height: 1,
        texels: vec![Vec3::ONE],
        alpha: Vec::new(),
    }
}

/// Builds the bake scene of `scene` under a constant `sky` (in the lights' units).
pub fn from_scene(asset: &SceneAsset, scene: &Scene, sky: Vec3) -> Result<FromScene, BakeError> {
    from_scene_with(
        asset,
        scene,
        &SceneOptions {
            sky,
            display_to_physical: 1.0,
        },
    )
}

/// The static geometry of a scene in world space, as the baker and the lightmap layout see
/// it (cheap: no BVH, no materials), per triangle with where it came from.
#[derive(Debug, Clone, Default)]
pub struct StaticGeometry {
    pub triangles: Vec<[Vec3; 3]>,
    /// Per triangle: (node, mesh, primitive, triangle index in the primitive).
    pub sources: Vec<(usize, usize, usize, u32)>,
    /// Per triangle: its group (an index into `groups`).
    pub group_of: Vec<u32>,
    /// The groups: (node, primitive index in its mesh), one per drawn primitive.
    pub groups: Vec<(NodeId, usize)>,
    /// Per triangle: its corners' TEXCOORD_1, when the primitive has it.
    pub authored: Vec<Option<[Vec2; 3]>>,
}

/// The static geometry of `scene` (every mesh node but [`dynamic_nodes`]).
pub fn static_geometry(asset: &SceneAsset, scene: &Scene) -> StaticGeometry {
    let dynamic = dynamic_nodes(scene);
    let mut g = StaticGeometry::default();
    for (ni, node) in scene.nodes.iter().enumerate() {
        if dynamic[ni] {
            continue;
        }
        let Some((mi, mesh)) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let group = g.groups.len() as u32;
            g.groups.push((ni, pi));
            for (j, t) in p.indices.chunks_exact(3).enumerate() {
                let corner = |i: u32| {
                    p.positions
                        .get(i as usize)
                        .map_or(Vec3::NAN, |v| node.world.transform_point3(*v))
                };
                g.triangles.push([corner(t[0]), corner(t[1]), corner(t[2])]);
                g.sources.push((ni, mi, pi, j as u32));
                g.group_of.push(group);
                g.authored.push(p.uv1.as_ref().and_then(|uv| {
                    Some([
                        *uv.get(t[0] as usize)?,
                        *uv.get(t[1] as usize)?,
                        *uv.get(t[2] as usize)?,
                    ])
                }));
            }
        }
    }
    g
}

/// The lights of `scene`'s shadow mask, each with its channel
/// (`engine_core::light::mask_channels`, the rule the renderer reads the mask with): a
/// directional light along its node's −Z, a point or spot light at its node with its range.
pub fn mask_lights(asset: &SceneAsset, scene: &Scene) -> Vec<crate::MaskLight> {
    engine_core::light::mask_channels(asset, scene)
        .into_iter()
        .filter_map(|(n, channel)| {
            let node = scene.nodes.get(n)?;
            let light = asset.lights.get(node.light?)?;
            let source = match light.kind {
                LightKind::Directional => crate::MaskSource::Directional {
                    direction: node
                        .world
                        .transform_vector3(Vec3::NEG_Z)
                        .normalize_or_zero(),
                },
                _ => crate::MaskSource::Local {
                    position: node.world.w_axis.truncate(),
                    range: light.range.filter(|r| r.is_finite()),
                },
            };
            Some(crate::MaskLight { channel, source })
        })
        .collect()
}

/// Builds the bake scene of `scene` with `options`.
pub fn from_scene_with(
    asset: &SceneAsset,
    scene: &Scene,
    options: &SceneOptions,
) -> Result<FromScene, BakeError> {
    let default = engine_core::scene::Material::default();
    let k = options.display_to_physical;
    if !(k.is_finite() && k > 0.0) {
        return Err(BakeError::Scale(k));
    }
    let geometry = static_geometry(asset, scene);
    // Generators (`extras.generator`, with their subtrees) switch their glow at run time:
    // their emission is not baked (they still block and reflect light).
    let mut switching = vec![false; scene.nodes.len()];
    for (i, node) in scene.nodes.iter().enumerate() {
        let own = node
            .extras
            .as_ref()
            .is_some_and(|e| e.get("generator").is_some());
        let inherited = node
            .parent
            .is_some_and(|p| switching.get(p).copied().unwrap_or(false));
        switching[i] = own || inherited;
    }
    // One surface per primitive (and whether its node switches), reused by its triangles.
    let mut by_primitive: std::collections::HashMap<(usize, usize, bool), Surface> =
        Default::default();
    let mut surfaces = Vec::with_capacity(geometry.triangles.len());
    for &(ni, mi, pi, _) in &geometry.sources {
        let switches = switching[ni];
        let surface = *by_primitive.entry((mi, pi, switches)).or_insert_with(|| {
            let m = asset.meshes[mi].primitives[pi]
                .material
                .and_then(|m| asset.materials.get(m))
                .unwrap_or(&default);
            let base: Vec4 = m.base_color;
            let tex = m
                .base_texture
                .map_or(Vec3::ONE, |t| mean_colour(asset, t.texture));
            Surface {
                albedo: (base.truncate() * tex).clamp(Vec3::ZERO, Vec3::ONE),
                emission: if switches {
                    Vec3::ZERO
                } else {
                    m.emissive.max(Vec3::ZERO) * k
                },
            }
        });
        surfaces.push(surface);
    }
    // Textured albedo: each base map once, linear (with its alpha for cut-outs); per triangle
    // its corners' UVs (the map's set, its KHR_texture_transform applied). A cut-out (alpha
    // mode MASK) without a base map reads a white texel: its base colour's alpha decides.
    // Blended (transparent) surfaces block light like opaque ones; vertex colours' alpha is
    // not read.
    let mut maps: Vec<AlbedoMap> = Vec::new();
    let mut map_of: std::collections::HashMap<(Option<usize>, bool), u32> = Default::default();
    let mut textured = Vec::with_capacity(geometry.triangles.len());
    for (t, &(_, mi, pi, j)) in geometry.sources.iter().enumerate() {
        let p = &asset.meshes[mi].primitives[pi];
        let m = p
            .material
            .and_then(|m| asset.materials.get(m))
            .unwrap_or(&default);
        let cut = m.alpha_mode == engine_core::scene::AlphaMode::Mask;
        let cutout = cut.then_some((m.alpha_cutoff, m.base_color.w));
        let factor = m.base_color.truncate().max(Vec3::ZERO);
        let corners = geometry.triangles[t];
        let textured_entry = m.base_texture.and_then(|r| {
            let uvs = if r.tex_coord == 1 {
                p.uv1.as_ref()
            } else {
                p.uv0.as_ref()
            }?;
            let tex = asset.textures.get(r.texture)?;
            let image = asset.images.get(tex.image)?;
            let corner = |k: usize| -> Option<Vec2> {
                let v = *p.indices.get(3 * j as usize + k)? as usize;
                Some(r.transform.apply(*uvs.get(v)?))
            };
            let uv = [corner(0)?, corner(1)?, corner(2)?];
            let map = *map_of.entry((Some(r.texture), cut)).or_insert_with(|| {
                maps.push(albedo_map(image, tex.color_space, cut));
                maps.len() as u32 - 1
            });
            Some(TexturedAlbedo {
                map,
                factor,
                corners,
                uv,
                cutout,
            })
        });
        // (A base map without usable UVs stays opaque with the map's mean colour.)
        let entry = textured_entry.or_else(|| {
            cutout
                .filter(|_| m.base_texture.is_none())
                .map(|cutout| TexturedAlbedo {
                    map: *map_of.entry((None, true)).or_insert_with(|| {
                        maps.push(white());
                        maps.len() as u32 - 1
                    }),
                    factor,
                    corners,
                    uv: [Vec2::ZERO; 3],
                    cutout: Some(cutout),
                })
        });
        textured.push(entry);
    }
    let StaticGeometry {
        triangles,
        sources,
        group_of,
        groups,
        authored,
    } = geometry;
    let mut lights = Vec::new();
    let mut indirect_only = Vec::new();
    for node in &scene.nodes {
        let Some(l) = node.light.and_then(|l| asset.lights.get(l)) else {
            continue;
        };
        let mode =
            LightMode::from_extras(node.extras.as_ref()).map_err(|problem| BakeError::Light {
                index: lights.len(),
                problem: format!(
                    "node {}: {problem}",
                    node.name.as_deref().unwrap_or("(unnamed)")
                ),
            })?;
        if mode == LightMode::Realtime {
            continue;
        }
        indirect_only.push(mode == LightMode::Mixed);
        let colour = Vec3::from_array(l.color) * l.intensity;
        let position = node.world.transform_point3(Vec3::ZERO);
        let forward = node
            .world
            .transform_vector3(Vec3::NEG_Z)
            .normalize_or_zero();
        lights.push(match l.kind {
            LightKind::Directional => Light::Directional {
                direction: forward,
                illuminance: colour,
            },
            LightKind::Point => Light::Point {
                position,
                intensity: colour,
                range: l.range,
            },
            LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => Light::Spot {
                position,
                direction: forward,
                intensity: colour,
                range: l.range,
                inner: inner_cone_angle,
                outer: outer_cone_angle,
            },
        });
    }
    let mut scene = BakeScene::new(triangles.clone(), surfaces, options.sky * k)?
        .with_lights(lights)?
        .with_indirect_only(indirect_only)?;
    if textured.iter().any(Option::is_some) {
        scene = scene.with_albedo_maps(maps, textured)?;
    }
    Ok(FromScene {
        scene,
        triangles,
        sources,
        group_of,
        groups,
        authored,
    })
}
