//! A frame's directional shadows, planned on the CPU: which directional lights cast (their
//! settings say so and a receiver is drawn), their cascades (`lighting/cascades.rs`), which
//! shadow casters each cascade's tile draws, which tiles must be drawn again (their
//! projection or casters changed) and the data the lit shaders read. The renderer turns the
//! plan into the `shadows` pass (`passes/shadows.rs`).

use std::collections::HashMap;
use std::hash::{Hash, Hasher};

use ash::vk;
use engine_core::math::{Mat3, Mat4, Vec3};
use engine_core::scene::{Scene, SceneAsset};

use super::scene_gpu::PrimGpu;
use super::shadows_gpu::{atlas_grid, CasterPush, ShadowData, MAX_CASCADE_TILES};
use super::view::DrawData;
use crate::camera::{transform_box, CameraSetup};
use crate::lighting::cascades::{cascades, casts_into, CascadeSettings};
use crate::lighting::punctual::{ShadowMode, ShadowSettings};
use crate::material::gpu::MaterialGpu;
use crate::material::{Cull, MaterialRegistry, PassTag, Queue};

/// One shadow caster of the frame (an opaque primitive of a node whose kind casts).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Caster {
    pub scene: u32,
    pub prim: (usize, usize),
    /// Its geometry's content identity (what a tile holds does not depend on slots).
    pub content: u128,
    /// Bytes per vertex (position at 0, normal at 12).
    pub stride: u32,
    pub world: Mat4,
    pub normal: Mat3,
    pub cull: vk::CullModeFlags,
    pub mirrored: bool,
    pub center: Vec3,
    pub radius: f32,
}

impl Caster {
    pub fn record(&self) -> DrawData {
        let n = self.normal;
        DrawData {
            world: self.world.to_cols_array(),
            n0: n.x_axis.extend(0.0).to_array(),
            n1: n.y_axis.extend(0.0).to_array(),
            n2: n.z_axis.extend(0.0).to_array(),
            material: [0; 4],
        }
    }
}

/// Appends the shadow casters of `scene` (slot `slot`): every primitive of a node with a
/// finite transform whose material is opaque and whose kind has a shadow-caster state.
#[allow(clippy::too_many_arguments)]
pub(crate) fn collect_casters(
    out: &mut Vec<Caster>,
    slot: u32,
    asset: &SceneAsset,
    scene: &Scene,
    prims: &HashMap<(usize, usize), PrimGpu>,
    materials: &[MaterialGpu],
    kinds: &MaterialRegistry,
) {
    let default_material = engine_core::scene::Material::default();
    for node in &scene.nodes {
        let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        if !node.world.is_finite() {
            continue;
        }
        let normal = Mat3::from_mat4(node.world).inverse().transpose();
        let normal = if normal.is_finite() {
            normal
        } else {
            Mat3::IDENTITY
        };
        let mirrored = Mat3::from_mat4(node.world).determinant() < 0.0;
        for (pi, p) in mesh.1.primitives.iter().enumerate() {
            let Some(gpu) = prims.get(&(mesh.0, pi)) else {
                continue;
            };
            let material = crate::material::gpu::Materials::index_of(asset, p);
            let mg = &materials[material];
            if mg.queue != Queue::Opaque {
                continue;
            }
            let m = asset.materials.get(material).unwrap_or(&default_material);
            let Some(state) = kinds.get(mg.kind).state(PassTag::ShadowCaster, m) else {
                continue;
            };
            let (lo, hi) = transform_box(node.world, gpu.local_min, gpu.local_max);
            if !lo.is_finite() || !hi.is_finite() {
                continue;
            }
            let cull = match state.cull {
                Cull::Material if mg.double_sided => vk::CullModeFlags::NONE,
                Cull::Material | Cull::Back => vk::CullModeFlags::BACK,
                Cull::Front => vk::CullModeFlags::FRONT,
                Cull::None => vk::CullModeFlags::NONE,
            };
            out.push(Caster {
                scene: slot,
                prim: (mesh.0, pi),
                content: gpu.content,
                stride: 4 * gpu.layout.floats() as u32,
                world: node.world,
                normal,
                cull,
                mirrored,
                center: (lo + hi) * 0.5,
                radius: (hi - lo).length() * 0.5,
            });
        }
    }
}

/// A directional light that casts this frame: its index (0 the sun, k + 1 `more_suns[k]`),
/// the unit vector towards it and its settings.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadowedSun {
    pub index: usize,
    pub to_light: Vec3,
    pub settings: ShadowSettings,
}

/// One tile to draw this frame.
pub(crate) struct TileDraw {
    pub tile: u32,
    pub push: CasterPush,
    /// Indices into the plan's casters, ascending.
    pub casters: Vec<u32>,
}

/// The frame's directional shadows.
pub(crate) struct Plan {
    pub data: ShadowData,
    /// Ring order (sorted so that equal geometry is adjacent).
    pub casters: Vec<Caster>,
    pub draws: Vec<TileDraw>,
    /// What each tile holds after this frame.
    pub holds: Vec<Option<u64>>,
    pub tiles: u32,
    /// Tiles kept from earlier frames.
    pub reused: u32,
}

/// What the planner needs beyond the lights and casters.
pub(crate) struct PlanInput<'a> {
    pub camera: &'a CameraSetup,
    pub settings: &'a CascadeSettings,
    pub tile: u32,
    /// The profile's filter width (bias scales with it).
    pub pcf: u32,
    /// Whether the device pancakes by depth clamp (else the caster shader clamps).
    pub depth_clamp: bool,
    /// What the atlas's tiles hold now (None: no atlas of this shape yet).
    pub holds: Option<&'a [Option<u64>]>,
}

/// Plans the directional shadows of `suns` (at most four) with `casters`. None when no
/// light has a cascade (a degenerate camera or light).
pub(crate) fn plan(
    suns: &[ShadowedSun],
    mut casters: Vec<Caster>,
    input: &PlanInput<'_>,
) -> Option<Plan> {
    let s = input.settings;
    let mut data = ShadowData::zeroed_data();
    let mut all = Vec::new();
    for sun in suns.iter().take(4) {
        let cs = cascades(
            input.camera.view,
            input.camera.proj,
            sun.to_light,
            s,
            input.tile,
            sun.settings.near_plane,
        );
        if cs.is_empty() || all.len() + cs.len() > MAX_CASCADE_TILES {
            continue;
        }
        data.suns[sun.index] = [
            all.len() as u32,
            cs.len() as u32,
            (sun.settings.mode == ShadowMode::Hard) as u32,
            0,
        ];
        data.strength[sun.index] = sun.settings.strength.clamp(0.0, 1.0);
        for c in cs {
            all.push((*sun, c));
        }
    }
    if all.is_empty() {
        return None;
    }
    let tiles = all.len() as u32;
    let (cols, rows) = atlas_grid(tiles);
    let (w, h) = (cols * input.tile, rows * input.tile);
    let forward = input
        .camera
        .view
        .inverse()
        .transform_vector3(-Vec3::Z)
        .normalize_or_zero();
    data.atlas = [
        1.0 / w as f32,
        1.0 / h as f32,
        1.0 / s.distance,
        1.0 / s.distance_fade.max(1e-4),
    ];
    data.view = forward.extend(s.cascade_fade.clamp(0.0, 1.0)).to_array();
    data.origin = input.camera.position.extend(1.0).to_array();
    data.mode = [s.blend.code(), 0, 0, 0];
    // Equal geometry adjacent, so that a tile's casters merge into instanced draws; then by
    // transform, so that the order (and what a tile is found to hold) does not depend on the
    // order the scenes listed them in.
    let bits = |m: &Mat4| m.to_cols_array().map(f32::to_bits);
    casters.sort_by(|a, b| {
        (
            a.stride,
            a.content,
            a.scene,
            a.prim,
            a.cull.as_raw(),
            a.mirrored,
        )
            .cmp(&(
                b.stride,
                b.content,
                b.scene,
                b.prim,
                b.cull.as_raw(),
                b.mirrored,
            ))
            .then_with(|| bits(&a.world).cmp(&bits(&b.world)))
    });
    let mut draws = Vec::new();
    let mut holds = Vec::with_capacity(tiles as usize);
    let mut reused = 0;
    for (i, (sun, c)) in all.iter().enumerate() {
        let x0 = (i as u32 % cols) * input.tile;
        let y0 = (i as u32 / cols) * input.tile;
        data.cascade_view_proj[i] = c.view_proj.to_cols_array();
        data.cascade_sphere[i] = c.center.extend(c.radius * c.radius).to_array();
        data.cascade_tile[i] = [x0 as f32, y0 as f32, input.tile as f32, 0.0];
        // Bias in world units: the light's settings in texels of this cascade, wider for a
        // wider filter (its taps reach further over a slope).
        let filter = if sun.settings.mode == ShadowMode::Hard {
            1.0
        } else {
            (input.pcf as f32 * 0.5).max(1.0)
        };
        let texel = c.texel * filter;
        let push = CasterPush {
            view_proj: c.view_proj.to_cols_array(),
            light: sun.to_light.extend(0.0).to_array(),
            bias: [
                sun.settings.depth_bias * texel,
                sun.settings.normal_bias * texel,
                if input.depth_clamp { 0.0 } else { 1.0 },
                0.0,
            ],
        };
        let inside: Vec<u32> = casters
            .iter()
            .enumerate()
            .filter(|(_, k)| casts_into(c, k.center, k.radius))
            .map(|(j, _)| j as u32)
            .collect();
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        bytemuck::bytes_of(&push).hash(&mut hasher);
        (w, h).hash(&mut hasher);
        for &j in &inside {
            let k = &casters[j as usize];
            k.content.hash(&mut hasher);
            bytemuck::bytes_of(&k.world.to_cols_array()).hash(&mut hasher);
            (k.cull.as_raw(), k.mirrored).hash(&mut hasher);
        }
        let id = hasher.finish();
        holds.push(Some(id));
        let kept = input
            .holds
            .and_then(|h| h.get(i).copied().flatten())
            .is_some_and(|old| old == id);
        if kept {
            reused += 1;
        } else {
            draws.push(TileDraw {
                tile: i as u32,
                push,
                casters: inside,
            });
        }
    }
    Some(Plan {
        data,
        casters,
        draws,
        holds,
        tiles,
        reused,
    })
}

impl ShadowData {
    fn zeroed_data() -> ShadowData {
        bytemuck::Zeroable::zeroed()
    }
}

/// Whether `p` lies in a cascade of `plan`'s data for light `index` (the shader's test).
#[cfg(test)]
fn cascade_of(data: &ShadowData, index: usize, p: Vec3) -> Option<u32> {
    let [first, count, _, _] = data.suns[index];
    (0..count).find(|c| {
        let s = engine_core::math::Vec4::from(data.cascade_sphere[(first + c) as usize]);
        p.distance_squared(s.truncate()) < s.w
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: Vec3) -> CameraSetup {
        CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(
                eye,
                eye + Vec3::new(0.0, -0.5, -1.0),
                Vec3::Y,
            ),
            proj: CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 100.0),
            position: eye,
        }
    }

    fn caster(center: Vec3) -> Caster {
        Caster {
            scene: 0,
            prim: (0, 0),
            content: 7,
            stride: 24,
            world: Mat4::from_translation(center),
            normal: Mat3::IDENTITY,
            cull: vk::CullModeFlags::BACK,
            mirrored: false,
            center,
            radius: 0.9,
        }
    }

    fn sun() -> ShadowedSun {
        ShadowedSun {
            index: 0,
            to_light: Vec3::new(0.3, 1.0, 0.1).normalize(),
            settings: ShadowSettings::default(),
        }
    }

    #[test]
    fn unchanged_tiles_are_reused_and_a_moved_caster_redraws_only_its_tiles() {
        let settings = CascadeSettings::default();
        let cam = camera(Vec3::new(0.0, 2.0, 5.0));
        let input = |holds| PlanInput {
            camera: &cam,
            settings: &settings,
            tile: 256,
            pcf: 5,
            depth_clamp: true,
            holds,
        };
        let near = caster(Vec3::new(0.0, 0.0, 3.0));
        let far = caster(Vec3::new(0.0, 0.0, -30.0));
        let first = plan(&[sun()], vec![near, far], &input(None)).unwrap();
        assert_eq!(first.tiles, 4);
        assert_eq!((first.draws.len(), first.reused), (4, 0));
        // Same everything: nothing drawn.
        let again = plan(&[sun()], vec![far, near], &input(Some(&first.holds))).unwrap();
        assert_eq!((again.draws.len(), again.reused), (0, 4));
        // The far caster moves: only tiles it is in (or was in) are drawn again.
        let moved = caster(Vec3::new(0.5, 0.0, -30.0));
        let third = plan(&[sun()], vec![near, moved], &input(Some(&again.holds))).unwrap();
        let with_far = |p: &Plan| -> Vec<u32> {
            p.draws
                .iter()
                .filter(|d| {
                    d.casters
                        .iter()
                        .any(|&j| p.casters[j as usize].center.z < -10.0)
                })
                .map(|d| d.tile)
                .collect()
        };
        let far_tiles = with_far(&first);
        let redrawn: Vec<u32> = third.draws.iter().map(|d| d.tile).collect();
        assert!(!far_tiles.is_empty() && far_tiles.len() < 4);
        // Drawn again: the tiles the caster was in or is in now, and no other.
        let mut expected = far_tiles.clone();
        expected.extend(with_far(&third));
        expected.sort();
        expected.dedup();
        assert_eq!(redrawn, expected);
        // The nearest cascade holds only the near caster: kept.
        assert!(!redrawn.contains(&0));
        assert_eq!(third.reused as usize, 4 - redrawn.len());
    }

    #[test]
    fn shader_data_selects_the_nested_cascades_and_marks_hard_lights() {
        let settings = CascadeSettings::default();
        let cam = camera(Vec3::new(0.0, 2.0, 5.0));
        let input = PlanInput {
            camera: &cam,
            settings: &settings,
            tile: 512,
            pcf: 3,
            depth_clamp: false,
            holds: None,
        };
        let mut hard = sun();
        hard.index = 2;
        hard.settings.mode = ShadowMode::Hard;
        hard.settings.strength = 0.5;
        let p = plan(&[sun(), hard], vec![], &input).unwrap();
        assert_eq!(p.tiles, 8);
        assert_eq!(p.data.suns[0], [0, 4, 0, 0]);
        assert_eq!(p.data.suns[2], [4, 4, 1, 0]);
        assert_eq!(p.data.suns[1], [0, 0, 0, 0]);
        assert_eq!(p.data.strength, [1.0, 0.0, 0.5, 0.0]);
        // 8 tiles: a 3 × 3 grid of 512² tiles.
        assert_eq!(p.data.atlas[0], 1.0 / 1536.0);
        assert_eq!(p.data.cascade_tile[4], [512.0, 512.0, 512.0, 0.0]);
        // A point just in front of the camera is in cascade 0; one 49 m ahead in the last.
        let fwd = Vec3::new(0.0, -0.5, -1.0).normalize();
        assert_eq!(cascade_of(&p.data, 0, cam.position + fwd * 1.0), Some(0));
        assert_eq!(cascade_of(&p.data, 0, cam.position + fwd * 49.0), Some(3));
        // Farther along the view: never a nearer cascade.
        let mut last = 0;
        for d in 1..50 {
            let c = cascade_of(&p.data, 0, cam.position + fwd * d as f32).unwrap();
            assert!(c >= last, "{d} m: cascade {c} after {last}");
            last = c;
        }
        assert_eq!(last, 3);
        assert_eq!(cascade_of(&p.data, 0, cam.position + fwd * 150.0), None);
        // No depth clamp: the caster shader clamps.
        assert!(p.draws.iter().all(|d| d.push.bias[2] == 1.0));
    }
}
