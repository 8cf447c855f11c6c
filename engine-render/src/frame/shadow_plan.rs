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

use super::lod::NodeLod;
use super::scene_gpu::PrimGpu;
use super::shadows_gpu::{atlas_grid, CasterKey, CasterPush, ShadowData, MAX_CASCADE_TILES};
use super::view::DrawData;
use crate::camera::{transform_box, CameraSetup, Frustum};
use crate::lighting::cascades::{
    casts_into, enclosing_sphere, CascadeSettings, FitInput, ShadowFit,
};
use crate::lighting::punctual::{PunctualLight, ShadowMode, ShadowSettings};
use crate::lighting::shadow_units::{Assignment, SHADOW_UNITS};
use crate::material::gpu::{texture_mask, Materials};
use crate::material::{Keywords, MaterialRegistry, PassTag, Queue};

/// One shadow caster of the frame (an opaque primitive of a node whose kind casts).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Caster {
    pub scene: u32,
    pub prim: (usize, usize),
    /// Its geometry's content identity (what a tile holds does not depend on slots).
    pub content: u128,
    /// Its caster pipeline (and with it the stride: position at 0, normal at 12).
    pub key: CasterKey,
    /// For an alpha-clipped one: its material's set 1 and material slot (the alpha test
    /// reads them).
    pub material_set: Option<vk::DescriptorSet>,
    pub material_slot: u32,
    pub world: Mat4,
    pub normal: Mat3,
    pub cull: vk::CullModeFlags,
    pub mirrored: bool,
    pub center: Vec3,
    pub radius: f32,
    /// Its share of a LOD cross-fade (0: none), as the view's draw of it has.
    pub fade: f32,
    /// Static geometry whose shadows are in its scene's shadow mask (a lightmapped primitive
    /// of a scene with a mask): lights in the mask's Always mode leave it out (`Omit`).
    pub baked: bool,
}

/// Which casters a light's shadow maps leave out: none, or in the shadow mask's Always mode
/// the baked ones (`Caster::baked`) of the scene whose mask holds the light (`Some(slot)`),
/// or of any scene (`None`) — their shadows come from the mask.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum Omit {
    #[default]
    Nothing,
    Baked(Option<u32>),
}

impl Omit {
    /// The omission of a light with shadow mask `mask`.
    pub fn of(mask: Option<crate::lighting::LightMask>) -> Omit {
        match mask {
            Some(m) if m.mode == engine_core::light::MaskMode::Always => {
                Omit::Baked(m.scene.map(|s| s.0))
            }
            _ => Omit::Nothing,
        }
    }

    /// Whether the light's shadow maps draw `c`.
    pub fn keeps(&self, c: &Caster) -> bool {
        match *self {
            Omit::Nothing => true,
            Omit::Baked(None) => !c.baked,
            Omit::Baked(Some(s)) => !(c.baked && c.scene == s),
        }
    }
}

impl Caster {
    pub fn record(&self) -> DrawData {
        let n = self.normal;
        DrawData {
            world: self.world.to_cols_array(),
            n0: n.x_axis.extend(0.0).to_array(),
            n1: n.y_axis.extend(0.0).to_array(),
            n2: n.z_axis.extend(0.0).to_array(),
            material: [self.material_slot, self.fade.to_bits(), 0, 0],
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
    lod: &[NodeLod],
    prims: &HashMap<(usize, usize), PrimGpu>,
    materials: &Materials,
    kinds: &MaterialRegistry,
) {
    let default_material = engine_core::scene::Material::default();
    let masked = scene.lightmap.as_ref().filter(|l| l.shadow_mask.is_some());
    for (ni, node) in scene.nodes.iter().enumerate() {
        let level = lod.get(ni).copied().unwrap_or(NodeLod::Draw);
        // The casters of the view's LOD levels only (the caster shader dithers as the view).
        let Some(fade) = super::lod::draw_of(level, true) else {
            continue;
        };
        let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        let Some((normal, mirrored)) = super::draw_list::node_frame(node.world) else {
            continue;
        };
        for (pi, p) in mesh.1.primitives.iter().enumerate() {
            let Some(gpu) = prims.get(&(mesh.0, pi)) else {
                continue;
            };
            let material = Materials::index_of(asset, p);
            let mg = &materials.list[material];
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
            let cull = super::draw_list::cull_mode(state.cull, mg.double_sided);
            // Alpha-clipped: the material's test in the caster, when its data is on the GPU;
            // else (never drawn by the camera's kinds) cast solid.
            let forward = gpu.keywords.masked(kinds.get(mg.kind).shader().keywords);
            let mut key = CasterKey::of(gpu.layout, forward);
            let material_set = materials
                .sets
                .get(&(material, texture_mask(forward)))
                .copied();
            let material_slot = mg.slot.unwrap_or(0);
            if key.clip.is_some()
                && (mg.slot.is_none() || (key.mask != 0 && material_set.is_none()))
            {
                key = CasterKey::of(gpu.layout, Keywords::NONE);
            }
            if fade != 0.0 {
                key = key.fading();
            }
            out.push(Caster {
                scene: slot,
                prim: (mesh.0, pi),
                content: gpu.content,
                material_set: material_set.filter(|_| key.mask != 0),
                material_slot,
                key,
                world: node.world,
                normal,
                cull,
                mirrored,
                center: (lo + hi) * 0.5,
                radius: (hi - lo).length() * 0.5,
                fade,
                baked: masked.is_some_and(|l| l.transforms.contains_key(&(ni, pi))),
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
    /// The casters its cascades leave out.
    pub omit: Omit,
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
    /// Where the tiles go (the profile's or the renderer's `shadow_fit`).
    pub fit: &'a dyn ShadowFit,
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
    casters: &[Caster],
    input: &PlanInput<'_>,
    data: &mut ShadowData,
) -> Option<Plan> {
    let s = input.settings;
    let mut all = Vec::new();
    let sphere = enclosing_sphere(casters.iter().map(|k| (k.center, k.radius)));
    for sun in suns.iter().take(4) {
        let mut cs = input.fit.fit(&FitInput {
            view: input.camera.view,
            proj: input.camera.proj,
            to_light: sun.to_light,
            settings: s,
            tile: input.tile,
            pull_back: sun.settings.near_plane,
            casters: sphere,
        });
        // What the shader cannot use is dropped (that part of the view goes unshadowed).
        cs.retain(|c| {
            c.view_proj.is_finite()
                && c.center.is_finite()
                && c.radius > 0.0
                && c.radius.is_finite()
        });
        cs.truncate(4);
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
    data.atlas[0] = 1.0 / w as f32;
    data.atlas[1] = 1.0 / h as f32;
    distance_data(data, input.camera, s);
    data.mode = [s.blend.code(), 0, 0, 0];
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
            .filter(|(_, k)| sun.omit.keeps(k) && casts_into(c, k.center, k.radius))
            .map(|(j, _)| j as u32)
            .collect();
        let id = tile_identity(&push, (input.tile, w * h), casters, &inside);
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
        draws,
        holds,
        tiles,
        reused,
    })
}

/// Writes what the shaders' shadow-distance fade reads (`shadow_fade`): 1 / the shadow
/// distance, 1 / its fade, the camera's forward direction (w the cascade fade) and position.
pub(crate) fn distance_data(data: &mut ShadowData, camera: &CameraSetup, s: &CascadeSettings) {
    let forward = forward_of(camera);
    data.atlas[2] = 1.0 / s.distance;
    data.atlas[3] = 1.0 / s.distance_fade.max(1e-4);
    data.view = forward.extend(s.cascade_fade.clamp(0.0, 1.0)).to_array();
    data.origin = camera.position.extend(1.0).to_array();
}

/// The unit direction `camera` looks along (its view's −Z in world space).
pub(crate) fn forward_of(camera: &CameraSetup) -> Vec3 {
    camera
        .view
        .inverse()
        .transform_vector3(-Vec3::Z)
        .normalize_or_zero()
}

/// Whether a point or spot light's shadow units would be read by no pixel: its shadow mask is
/// in Distance mode (it shadows beyond the shadow distance) and its whole range lies beyond
/// the shadow distance of the camera at `eye` looking along unit `forward` (depth along the
/// view). Such a light asks for no unit.
pub(crate) fn wholly_beyond(
    light: &PunctualLight,
    eye: Vec3,
    forward: Vec3,
    s: &CascadeSettings,
) -> bool {
    let distance_mode = light
        .mask
        .is_some_and(|m| m.mode == engine_core::light::MaskMode::Distance);
    let Some(r) = light.reach() else {
        return false;
    };
    distance_mode && (light.position - eye).dot(forward) - r > s.distance
}

/// Sorts the frame's casters into ring order: equal geometry adjacent, so that a tile's
/// casters merge into instanced draws; then by transform, so that the order (and what a tile
/// is found to hold) does not depend on the order the scenes listed them in.
pub(crate) fn sort_casters(casters: &mut [Caster]) {
    let bits = |m: &Mat4| m.to_cols_array().map(f32::to_bits);
    casters.sort_by(|a, b| {
        (
            a.key,
            a.content,
            a.scene,
            a.prim,
            a.cull.as_raw(),
            a.mirrored,
        )
            .cmp(&(
                b.key,
                b.content,
                b.scene,
                b.prim,
                b.cull.as_raw(),
                b.mirrored,
            ))
            .then_with(|| bits(&a.world).cmp(&bits(&b.world)))
    });
}

impl ShadowData {
    pub(crate) fn zeroed_data() -> ShadowData {
        bytemuck::Zeroable::zeroed()
    }
}

/// The cube faces of a point light in unit order: the axis each looks along and its up.
pub(crate) const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// How far a light's shadow reaches: its range, or for an infinite range the distance at
/// which its inverse-square light falls to 1% of a candela-metre (at least 10 m).
pub(crate) fn shadow_far(light: &PunctualLight) -> f32 {
    match light.reach() {
        Some(r) => r,
        None => (light.intensity.max(0.0) * 100.0).sqrt().max(10.0),
    }
}

/// The world → clip matrices of a light's shadow units (one for a spot light, six for a
/// point light), each for a `tile`-texel tile whose field of view is widened so that a
/// filter `pcf` texels wide at its edge stays inside it; and the tangent of the half field of
/// view. None for a light that cannot have them (a spot cone wider than 170°, a light that
/// reaches nothing or is not finite).
pub(crate) fn unit_projections(
    light: &PunctualLight,
    tile: u32,
    pcf: u32,
) -> Option<(Vec<Mat4>, f32)> {
    let near = light.shadows.near_plane.max(1e-3);
    let far = shadow_far(light);
    if !light.position.is_finite() || far.is_nan() || far <= near || !far.is_finite() {
        return None;
    }
    // Texels of margin at each edge: the filter's reach plus one for the bilinear step.
    let margin = (pcf as f32 * 0.5 + 1.5) * 2.0 / tile as f32;
    let look = |dir: Vec3, up: Vec3| {
        engine_core::math::camera::rh::view::look_at_mat4(light.position, light.position + dir, up)
    };
    match light.cone {
        Some(cone) => {
            let half = cone.outer.clamp(1e-3, 85f32.to_radians());
            if cone.outer.is_nan() || cone.outer > 85f32.to_radians() {
                return None;
            }
            let tan = half.tan() * (1.0 + margin);
            let dir = light.direction;
            if dir == Vec3::ZERO || !dir.is_finite() {
                return None;
            }
            let up = if dir.y.abs() > 0.99 { Vec3::X } else { Vec3::Y };
            let proj = CameraSetup::vulkan_perspective(2.0 * tan.atan(), 1.0, near, far);
            Some((vec![proj * look(dir, up)], tan))
        }
        None => {
            let tan = 1.0 + margin;
            let proj = CameraSetup::vulkan_perspective(2.0 * tan.atan(), 1.0, near, far);
            Some((
                CUBE_FACES
                    .iter()
                    .map(|(d, u)| proj * look(*d, *u))
                    .collect(),
                tan,
            ))
        }
    }
}

/// The point and spot lights' shadow units of a frame.
pub(crate) struct UnitPlan {
    /// Per unit: its world → clip matrix (zero where unused).
    pub view_proj: [[f32; 16]; SHADOW_UNITS],
    /// Per light (index into the frame's lights) with units: its first unit, unit count and
    /// the tile draws of its units.
    pub lights: Vec<(usize, u8, u8)>,
    pub draws: Vec<TileDraw>,
    /// What each unit holds after this frame.
    pub holds: Vec<Option<u64>>,
    pub reused: u32,
    pub asked: u32,
    pub used: u32,
}

/// Plans the units `assignment` gave the frame's `lights`: their projections, the casters
/// each unit draws (those whose bounds meet its frustum) and which units are kept (same
/// projection and casters as what they hold).
pub(crate) fn plan_units(
    lights: &[PunctualLight],
    keys: &[u64],
    assignment: &Assignment,
    casters: &[Caster],
    tile: u32,
    pcf: u32,
    holds: Option<&[Option<u64>]>,
) -> UnitPlan {
    let mut out = UnitPlan {
        view_proj: [[0.0; 16]; SHADOW_UNITS],
        lights: Vec::new(),
        draws: Vec::new(),
        holds: vec![None; SHADOW_UNITS],
        reused: 0,
        asked: assignment.asked,
        used: 0,
    };
    for (li, light) in lights.iter().enumerate() {
        let Some(units) = keys.get(li).and_then(|k| assignment.units.get(k)) else {
            continue;
        };
        let Some((projections, tan)) = unit_projections(light, tile, pcf) else {
            continue;
        };
        if projections.len() != units.len() {
            continue;
        }
        // Units of one light are handed out lowest first: contiguous for a new light, and a
        // kept light keeps its own. The shader reads first + face, so insist on contiguity.
        let first = units[0];
        if units.iter().enumerate().any(|(k, u)| *u != first + k as u8) {
            continue;
        }
        out.lights.push((li, first, units.len() as u8));
        out.used += units.len() as u32;
        let filter = if light.shadows.mode == ShadowMode::Hard {
            1.0
        } else {
            (pcf as f32 * 0.5).max(1.0)
        };
        // A texel at 1 m from the light, in metres; the caster scales it by its distance.
        let texel = 2.0 * tan / tile as f32 * filter;
        for (k, vp) in projections.iter().enumerate() {
            let unit = units[k] as usize;
            out.view_proj[unit] = vp.to_cols_array();
            let push = CasterPush {
                view_proj: vp.to_cols_array(),
                light: light.position.extend(1.0).to_array(),
                bias: [
                    light.shadows.depth_bias * texel,
                    light.shadows.normal_bias * texel,
                    0.0,
                    1.0,
                ],
            };
            let frustum = Frustum::from_clip(*vp);
            let omit = Omit::of(light.mask);
            let inside: Vec<u32> = casters
                .iter()
                .enumerate()
                .filter(|(_, c)| {
                    let r = Vec3::splat(c.radius);
                    omit.keeps(c) && frustum.intersects_box(c.center - r, c.center + r)
                })
                .map(|(j, _)| j as u32)
                .collect();
            let id = tile_identity(&push, (tile, 4 * tile), casters, &inside);
            out.holds[unit] = Some(id);
            let kept = holds
                .and_then(|h| h.get(unit).copied().flatten())
                .is_some_and(|old| old == id);
            if kept {
                out.reused += 1;
            } else {
                out.draws.push(TileDraw {
                    tile: unit as u32,
                    push,
                    casters: inside,
                });
            }
        }
    }
    out
}

/// What a tile drawn with `push` over `casters[inside]` into an atlas of `shape` holds.
fn tile_identity(push: &CasterPush, shape: (u32, u32), casters: &[Caster], inside: &[u32]) -> u64 {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    bytemuck::bytes_of(push).hash(&mut hasher);
    shape.hash(&mut hasher);
    for &j in inside {
        let k = &casters[j as usize];
        k.content.hash(&mut hasher);
        bytemuck::bytes_of(&k.world.to_cols_array()).hash(&mut hasher);
        (k.cull.as_raw(), k.mirrored, k.key, k.fade.to_bits()).hash(&mut hasher);
        // What an alpha test reads: the material (its slot and set).
        if k.key.clip.is_some() {
            use ash::vk::Handle;
            (k.scene, k.material_slot, k.material_set.map(|s| s.as_raw())).hash(&mut hasher);
        }
    }
    hasher.finish()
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
            key: CasterKey::of(Default::default(), Keywords::NONE),
            material_set: None,
            material_slot: 0,
            world: Mat4::from_translation(center),
            normal: Mat3::IDENTITY,
            cull: vk::CullModeFlags::BACK,
            mirrored: false,
            center,
            radius: 0.9,
            fade: 0.0,
            baked: false,
        }
    }

    fn sun() -> ShadowedSun {
        ShadowedSun {
            index: 0,
            to_light: Vec3::new(0.3, 1.0, 0.1).normalize(),
            settings: ShadowSettings::default(),
            omit: Omit::Nothing,
        }
    }

    #[test]
    fn unchanged_tiles_are_reused_and_a_moved_caster_redraws_only_its_tiles() {
        let settings = CascadeSettings::default();
        let cam = camera(Vec3::new(0.0, 2.0, 5.0));
        let input = |holds| PlanInput {
            camera: &cam,
            settings: &settings,
            fit: &crate::lighting::cascades::ViewCascades,
            tile: 256,
            pcf: 5,
            depth_clamp: true,
            holds,
        };
        let near = caster(Vec3::new(0.0, 0.0, 3.0));
        let far = caster(Vec3::new(0.0, 0.0, -30.0));
        let run = |list: Vec<Caster>, holds| {
            let mut list = list;
            sort_casters(&mut list);
            let mut data = ShadowData::zeroed_data();
            let p = plan(&[sun()], &list, &input(holds), &mut data).unwrap();
            (p, list)
        };
        let (first, first_casters) = run(vec![near, far], None);
        assert_eq!(first.tiles, 4);
        assert_eq!((first.draws.len(), first.reused), (4, 0));
        // Same everything: nothing drawn.
        let (again, _) = run(vec![far, near], Some(&first.holds));
        assert_eq!((again.draws.len(), again.reused), (0, 4));
        // The far caster moves: only tiles it is in (or was in) are drawn again.
        let moved = caster(Vec3::new(0.5, 0.0, -30.0));
        let (third, third_casters) = run(vec![near, moved], Some(&again.holds));
        let with_far = |p: &Plan, casters: &[Caster]| -> Vec<u32> {
            p.draws
                .iter()
                .filter(|d| {
                    d.casters
                        .iter()
                        .any(|&j| casters[j as usize].center.z < -10.0)
                })
                .map(|d| d.tile)
                .collect()
        };
        let far_tiles = with_far(&first, &first_casters);
        let redrawn: Vec<u32> = third.draws.iter().map(|d| d.tile).collect();
        assert!(!far_tiles.is_empty() && far_tiles.len() < 4);
        // Drawn again: the tiles the caster was in or is in now, and no other.
        let mut expected = far_tiles.clone();
        expected.extend(with_far(&third, &third_casters));
        expected.sort();
        expected.dedup();
        assert_eq!(redrawn, expected);
        // The nearest cascade holds only the near caster: kept.
        assert!(!redrawn.contains(&0));
        assert_eq!(third.reused as usize, 4 - redrawn.len());
    }

    #[test]
    fn cube_faces_cover_every_direction_with_room_for_the_filter() {
        let light = PunctualLight {
            node: 0,
            position: Vec3::new(1.0, 2.0, 3.0),
            direction: Vec3::ZERO,
            color: Vec3::ONE,
            intensity: 10.0,
            range: Some(8.0),
            cone: None,
            shadows: ShadowSettings::default(),
            mask: None,
        };
        let (faces, tan) = unit_projections(&light, 512, 5).unwrap();
        assert_eq!(faces.len(), 6);
        // Widened by (2.5 + 1.5) texels at each edge of a 512-texel face.
        assert!((tan - (1.0 + 8.0 / 512.0)).abs() < 1e-6);
        for i in 0..2000 {
            let f = i as f32;
            let d = Vec3::new((f * 0.71).sin(), (f * 1.37).cos(), (f * 0.23).sin()).normalize();
            // The shader's face: the major axis.
            let a = d.abs();
            let face = if a.x >= a.y && a.x >= a.z {
                if d.x > 0.0 {
                    0
                } else {
                    1
                }
            } else if a.y >= a.z {
                if d.y > 0.0 {
                    2
                } else {
                    3
                }
            } else if d.z > 0.0 {
                4
            } else {
                5
            };
            let q = faces[face] * (light.position + d * 4.0).extend(1.0);
            let ndc = q.truncate() / q.w;
            // Inside the face, with the filter's margin to spare, and in depth range.
            assert!(
                q.w > 0.0 && ndc.x.abs() <= 1.0 / (1.0 + 7.9 / 512.0),
                "{d} {ndc}"
            );
            assert!(ndc.y.abs() <= 1.0 / (1.0 + 7.9 / 512.0), "{d} {ndc}");
            assert!((0.0..=1.0).contains(&ndc.z), "{d} {ndc}");
        }
        // A spot light: one unit; a cone wider than 170° or a light that reaches nothing: none.
        let spot = PunctualLight {
            direction: Vec3::NEG_Y,
            cone: Some(crate::lighting::punctual::Cone {
                inner: 0.3,
                outer: 0.6,
            }),
            ..light.clone()
        };
        assert_eq!(unit_projections(&spot, 512, 5).unwrap().0.len(), 1);
        let wide = PunctualLight {
            cone: Some(crate::lighting::punctual::Cone {
                inner: 1.0,
                outer: 1.5,
            }),
            ..spot.clone()
        };
        assert!(unit_projections(&wide, 512, 5).is_none());
        let none = PunctualLight {
            range: Some(0.0),
            ..light.clone()
        };
        assert!(unit_projections(&none, 512, 5).is_none());
        let nan = PunctualLight {
            position: Vec3::NAN,
            ..light
        };
        assert!(unit_projections(&nan, 512, 5).is_none());
    }

    #[test]
    fn what_a_fit_returns_that_the_shader_cannot_use_is_dropped() {
        use crate::lighting::cascades::{Cascade, FitInput, ShadowFit, ViewCascades};
        // A fit returning a NaN cascade, one of radius 0, then six good ones: the plan keeps
        // the first four good ones.
        struct Broken;
        impl ShadowFit for Broken {
            fn name(&self) -> &'static str {
                "broken"
            }
            fn fit(&self, i: &FitInput<'_>) -> Vec<Cascade> {
                let good = ViewCascades.fit(i)[0];
                let mut nan = good;
                nan.view_proj.x_axis.x = f32::NAN;
                let zero = Cascade {
                    radius: 0.0,
                    ..good
                };
                let mut v = vec![nan, zero];
                v.extend(std::iter::repeat_n(good, 6));
                v
            }
        }
        let settings = CascadeSettings::default();
        let cam = camera(Vec3::new(0.0, 2.0, 5.0));
        let input = PlanInput {
            camera: &cam,
            settings: &settings,
            fit: &Broken,
            tile: 256,
            pcf: 3,
            depth_clamp: true,
            holds: None,
        };
        let mut data = ShadowData::zeroed_data();
        let p = plan(&[sun()], &[], &input, &mut data).unwrap();
        assert_eq!(p.tiles, 4);
        assert_eq!(data.suns[0], [0, 4, 0, 0]);
        assert!(data
            .cascade_view_proj
            .iter()
            .flatten()
            .all(|v| v.is_finite()));
        // A fit that returns nothing: no plan (the light goes unshadowed).
        struct Nothing;
        impl ShadowFit for Nothing {
            fn name(&self) -> &'static str {
                "nothing"
            }
            fn fit(&self, _: &FitInput<'_>) -> Vec<Cascade> {
                Vec::new()
            }
        }
        let input = PlanInput {
            fit: &Nothing,
            ..input
        };
        assert!(plan(&[sun()], &[], &input, &mut ShadowData::zeroed_data()).is_none());
    }

    #[test]
    fn shader_data_selects_the_nested_cascades_and_marks_hard_lights() {
        let settings = CascadeSettings::default();
        let cam = camera(Vec3::new(0.0, 2.0, 5.0));
        let input = PlanInput {
            camera: &cam,
            settings: &settings,
            fit: &crate::lighting::cascades::ViewCascades,
            tile: 512,
            pcf: 3,
            depth_clamp: false,
            holds: None,
        };
        let mut hard = sun();
        hard.index = 2;
        hard.settings.mode = ShadowMode::Hard;
        hard.settings.strength = 0.5;
        let mut data = ShadowData::zeroed_data();
        let p = plan(&[sun(), hard], &[], &input, &mut data).unwrap();
        let p_data = data;
        assert_eq!(p.tiles, 8);
        assert_eq!(p_data.suns[0], [0, 4, 0, 0]);
        assert_eq!(p_data.suns[2], [4, 4, 1, 0]);
        assert_eq!(p_data.suns[1], [0, 0, 0, 0]);
        assert_eq!(p_data.strength, [1.0, 0.0, 0.5, 0.0]);
        // 8 tiles: a 3 × 3 grid of 512² tiles.
        assert_eq!(p_data.atlas[0], 1.0 / 1536.0);
        assert_eq!(p_data.cascade_tile[4], [512.0, 512.0, 512.0, 0.0]);
        // A point just in front of the camera is in cascade 0; one 49 m ahead in the last.
        let fwd = Vec3::new(0.0, -0.5, -1.0).normalize();
        assert_eq!(cascade_of(&p_data, 0, cam.position + fwd * 1.0), Some(0));
        assert_eq!(cascade_of(&p_data, 0, cam.position + fwd * 49.0), Some(3));
        // Farther along the view: never a nearer cascade.
        let mut last = 0;
        for d in 1..50 {
            let c = cascade_of(&p_data, 0, cam.position + fwd * d as f32).unwrap();
            assert!(c >= last, "{d} m: cascade {c} after {last}");
            last = c;
        }
        assert_eq!(last, 3);
        assert_eq!(cascade_of(&p_data, 0, cam.position + fwd * 150.0), None);
        // No depth clamp: the caster shader clamps.
        assert!(p.draws.iter().all(|d| d.push.bias[2] == 1.0));
    }
}
