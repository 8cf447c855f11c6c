//! Scenes made in code: primitive shapes with every stream a renderer needs (positions,
//! normals, UVs, tangents) and a builder that assembles meshes, materials and nodes into a
//! [`SceneAsset`] the same shape the glTF importer produces. Used by tests and benchmarks,
//! and by tools that generate levels.

use crate::guid::Guid;
use crate::math::{Aabb, Mat4, Transform, Vec2, Vec3, Vec4};
use crate::scene::{
    ColorSpace, Image, Material, Mesh, Node, Primitive, Sampler, Scene, SceneAsset, Texture,
    TextureRef, TextureUse,
};

fn finish(mut p: Primitive) -> Primitive {
    p.bounds = Aabb::from_points(p.positions.iter().copied());
    p
}

/// A `size`² image of one RGBA8 colour.
pub fn uniform_image(name: &str, size: u32, rgba: [u8; 4]) -> Image {
    Image {
        source: name.to_string(),
        width: size,
        height: size,
        pixels: rgba.repeat((size * size) as usize),
    }
}

/// A UV sphere of `radius` with `segments` around and `rings` from pole to pole
/// (counter-clockwise from outside, glTF's front face).
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Primitive {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut p = Primitive::default();
    let mut uv = Vec::new();
    let mut tangents = Vec::new();
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for s in 0..=segments {
            let u = s as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            p.positions.push(n * radius);
            p.normals.push(n);
            uv.push(Vec2::new(u, v));
            // d(position)/du, normalised (undefined at the poles: any perpendicular).
            let t = Vec3::new(-phi.sin(), 0.0, -phi.cos());
            tangents.push(t.extend(1.0));
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + row;
            // The triangle touching a pole with two of its corners would be degenerate.
            if r > 0 {
                p.indices.extend_from_slice(&[a, b, a + 1]);
            }
            if r + 1 < rings {
                p.indices.extend_from_slice(&[a + 1, b, b + 1]);
            }
        }
    }
    p.uv0 = Some(uv);
    p.tangents = Some(tangents);
    finish(p)
}

/// An axis-aligned box centred on the origin with half extents `h`, 24 vertices (flat
/// normals per face), each face's UVs covering 0..1.
pub fn cuboid(h: Vec3) -> Primitive {
    let mut p = Primitive::default();
    let mut uv = Vec::new();
    let mut tangents = Vec::new();
    // (normal, u axis, v axis) per face; u x v = normal so that the winding is CCW outside.
    let faces = [
        (Vec3::X, -Vec3::Z, Vec3::Y),
        (-Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, -Vec3::Z),
        (-Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (-Vec3::Z, -Vec3::X, Vec3::Y),
    ];
    for (n, u, v) in faces {
        let base = p.positions.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            p.positions.push((n + u * a + v * b) * h);
            p.normals.push(n);
            uv.push(Vec2::new((a + 1.0) * 0.5, (1.0 - b) * 0.5));
            tangents.push(u.extend(1.0));
        }
        p.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    p.uv0 = Some(uv);
    p.tangents = Some(tangents);
    finish(p)
}

/// A square of side `size` in the XZ plane facing +Y.
pub fn ground(size: f32) -> Primitive {
    let h = size * 0.5;
    let mut p = Primitive {
        positions: vec![
            Vec3::new(-h, 0.0, h),
            Vec3::new(h, 0.0, h),
            Vec3::new(h, 0.0, -h),
            Vec3::new(-h, 0.0, -h),
        ],
        normals: vec![Vec3::Y; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    };
    p.uv0 = Some(vec![
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 0.0),
    ]);
    p.tangents = Some(vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4]);
    finish(p)
}

/// Assembles a one-scene asset in code.
#[derive(Debug, Default)]
pub struct SceneBuilder {
    asset: SceneAsset,
    scene: Scene,
}

impl SceneBuilder {
    pub fn new(name: &str) -> Self {
        SceneBuilder {
            asset: SceneAsset {
                source: name.to_string(),
                ..Default::default()
            },
            scene: Scene {
                name: Some(name.to_string()),
                ..Default::default()
            },
        }
    }

    pub fn material(&mut self, m: Material) -> usize {
        self.asset.materials.push(m);
        self.asset.materials.len() - 1
    }

    /// A texture of `image` for `usage` (sRGB for base colour, linear otherwise; glTF's
    /// default sampler), referenced through TEXCOORD_0 without a transform.
    pub fn texture(&mut self, image: Image, usage: TextureUse) -> TextureRef {
        self.asset.images.push(image);
        self.asset.textures.push(Texture {
            image: self.asset.images.len() - 1,
            sampler: Sampler::default(),
            color_space: if usage == TextureUse::BaseColor {
                ColorSpace::Srgb
            } else {
                ColorSpace::Linear
            },
            usage,
        });
        TextureRef {
            texture: self.asset.textures.len() - 1,
            tex_coord: 0,
            transform: Default::default(),
        }
    }

    /// A mesh of one primitive with material `material`.
    pub fn mesh(&mut self, mut p: Primitive, material: Option<usize>) -> usize {
        p.material = material;
        self.asset.meshes.push(Mesh {
            name: None,
            primitives: vec![p],
        });
        self.asset.meshes.len() - 1
    }

    /// A root node drawing `mesh` with the world transform `world` (a TRS matrix).
    pub fn node(&mut self, mesh: Option<usize>, world: Mat4) -> usize {
        let index = self.scene.nodes.len();
        let (scale, rotation, translation) = world.to_scale_rotation_translation();
        self.scene.nodes.push(Node {
            name: Some(format!("node{index}")),
            guid: Guid(index as u128 + 1),
            gltf_index: index,
            parent: None,
            children: Vec::new(),
            transform: Transform {
                translation,
                rotation,
                scale,
            },
            local: world,
            world,
            mesh,
            camera: None,
            light: None,
            extras: None,
        });
        self.scene.roots.push(index);
        index
    }

    /// A root node holding `light` (KHR_lights_punctual: it shines along the node's −Z) with the
    /// world transform `world` and node `extras`; the node's index.
    pub fn light(
        &mut self,
        light: crate::scene::Light,
        world: Mat4,
        extras: Option<serde_json::Value>,
    ) -> usize {
        let node = self.node(None, world);
        self.asset.lights.push(light);
        self.scene.nodes[node].light = Some(self.asset.lights.len() - 1);
        self.scene.nodes[node].extras = extras;
        node
    }

    /// A root node holding a white directional light of `lux` shining along `direction`, with
    /// node `extras`; the node's index.
    pub fn sun(&mut self, direction: Vec3, lux: f32, extras: Option<serde_json::Value>) -> usize {
        let world = Mat4::from_quat(crate::math::Quat::from_rotation_arc(
            Vec3::NEG_Z,
            direction.normalize_or(Vec3::NEG_Y),
        ));
        let sun = crate::scene::Light {
            name: None,
            kind: crate::scene::LightKind::Directional,
            color: [1.0; 3],
            intensity: lux,
            range: None,
        };
        self.light(sun, world, extras)
    }

    /// A LOD group of nodes `levels` (node, coverage threshold; most detailed first) in the
    /// scene's space, checked as an imported one is; its index.
    pub fn lod_group(
        &mut self,
        levels: &[(usize, f32)],
        bias: f32,
        fade_seconds: f32,
    ) -> Result<usize, String> {
        let spec = crate::lod::LodSpec {
            name: format!("lod{}", self.scene.lod_groups.len()),
            anchor: None,
            levels: levels
                .iter()
                .map(|&(node, coverage)| crate::lod::LodLevel { node, coverage })
                .collect(),
            bias,
            fade_seconds,
        };
        let group = crate::lod::LodGroup::build(&self.scene, &self.asset.meshes, spec)?;
        self.scene.lod_groups.push(group);
        if let Err((_, why)) = crate::lod::check_disjoint(&self.scene, &self.scene.lod_groups) {
            self.scene.lod_groups.pop();
            return Err(why);
        }
        Ok(self.scene.lod_groups.len() - 1)
    }

    pub fn build(mut self) -> SceneAsset {
        self.asset.scenes.push(self.scene);
        self.asset.default_scene = Some(0);
        self.asset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's geometric normal agrees with its vertex normals (CCW from outside).
    fn outward(p: &Primitive) {
        for t in p.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|i| p.positions[t[i] as usize]);
            let n = (b - a).cross(c - a);
            if n.length() < 1e-9 {
                continue;
            }
            let vn = p.normals[t[0] as usize] + p.normals[t[1] as usize] + p.normals[t[2] as usize];
            assert!(n.dot(vn) > 0.0, "triangle {t:?} winds inwards");
        }
    }

    #[test]
    fn shapes_wind_outwards_and_bound_themselves() {
        for p in [
            uv_sphere(2.0, 16, 8),
            cuboid(Vec3::new(1.0, 2.0, 3.0)),
            ground(4.0),
        ] {
            outward(&p);
            assert_eq!(p.uv0.as_ref().unwrap().len(), p.positions.len());
            assert!(p.indices.iter().all(|i| (*i as usize) < p.positions.len()));
        }
        let s = uv_sphere(2.0, 16, 8);
        assert!((s.bounds.max - Vec3::splat(2.0)).abs().max_element() < 1e-5);
        assert!(s.positions.iter().all(|v| (v.length() - 2.0).abs() < 1e-5));
        let c = cuboid(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(
            (c.bounds.min, c.bounds.max),
            (Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0))
        );
    }

    #[test]
    fn builder_makes_a_scene_with_world_matrices() {
        let mut b = SceneBuilder::new("t");
        let m = b.material(Material::default());
        let mesh = b.mesh(cuboid(Vec3::ONE), Some(m));
        b.node(Some(mesh), Mat4::from_translation(Vec3::X * 5.0));
        let asset = b.build();
        let scene = asset.main_scene().unwrap();
        let bb = scene.world_aabb(&asset);
        assert_eq!(
            (bb.min, bb.max),
            (Vec3::new(4.0, -1.0, -1.0), Vec3::new(6.0, 1.0, 1.0))
        );
    }
}
