//! A level's baked data on disk and in the scene model (docs/baking.md, docs/level-format.md).
//!
//! `game bake level.gltf` writes, beside the level, one OpenEXR atlas per scene
//! (`level.scene0.lightmap.exr`) and `level.bake.json`, which lists them with what they were
//! baked from. Loading a level reads that file when it exists and, for each scene it lists:
//! the lightmap layout is made again from the scene's geometry (the generator is
//! deterministic), and its hash must equal the recorded one — geometry edited since the bake
//! makes the scene's entry *stale*: a [`Note`] says so and the scene draws without it, as an
//! unbaked scene does (nothing is guessed). Then [`attach`] gives each lightmapped primitive
//! its atlas coordinates: primitives with an authored TEXCOORD_1 keep their mesh and get an
//! affine map into the atlas; the others get a mesh of their own whose TEXCOORD_1 is the
//! generated layout (vertices split where charts meet; positions, normals and every other
//! stream copied unchanged).
//!
//! Incremental bakes: each entry records a hash of everything the bake read (layout, surfaces,
//! lights and their modes, sky, units, samples, seed, trace settings); `game bake` skips a
//! scene whose hash is unchanged and whose atlas is still there.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use engine_core::image::HdrImage;
use engine_core::math::{UVec3, Vec2, Vec3, Vec4};
use engine_core::scene::{SceneAsset, SceneLightmap, SceneProbes};
use serde::{Deserialize, Serialize};

use crate::scene::StaticGeometry;
use crate::uv::LightmapLayout;

/// The version of `level.bake.json`.
pub const FORMAT: u32 = 1;

/// Bumped whenever the layout generator changes what it makes (older bakes are then stale).
pub const LAYOUT_VERSION: u32 = 1;

/// `level.bake.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BakeFile {
    pub format: u32,
    pub scenes: Vec<BakedScene>,
}

/// One scene's entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BakedScene {
    /// The scene's index in the file.
    pub scene: usize,
    /// Its name, for people reading the file.
    pub name: Option<String>,
    /// The atlas: a file name in the bake file's folder.
    pub lightmap: String,
    /// The atlas in texels.
    pub size: [u32; 2],
    /// The layout's inputs: requested texels per metre, padding, atlas size limit.
    pub density: f32,
    pub padding: u32,
    pub max_size: u32,
    /// [`layout_hash`] of the layout baked, hexadecimal.
    pub layout_hash: String,
    /// [`geometry_hash`] of the static geometry baked, hexadecimal.
    pub geometry_hash: String,
    /// [`Fnv`] of everything the bake read, hexadecimal.
    pub inputs_hash: String,
    pub samples: u32,
    pub seed: u64,
    /// The scene's light probes, when baked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probes: Option<BakedProbes>,
    /// The shadow mask (a file name in the same folder, the atlas's size), when the scene has
    /// mixed directional lights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_mask: Option<String>,
}

/// A scene's probe grid: an OpenEXR image 9 texels wide, one row per probe (x fastest, then
/// y, then z), texel i the SH coefficient i of the irradiance over π (the renderer's form),
/// alpha 1 for a valid probe and 0 for a buried one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BakedProbes {
    /// A file name in the bake file's folder.
    pub file: String,
    pub origin: [f32; 3],
    pub spacing: [f32; 3],
    pub counts: [u32; 3],
    /// Directions traced per probe.
    pub samples: u32,
}

/// The bounds of `triangles` (min, max); an empty list gives an inverted box, which
/// [`probe_grid_spec`] refuses.
pub fn bounds(triangles: &[[Vec3; 3]]) -> (Vec3, Vec3) {
    triangles.iter().flatten().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), c| (lo.min(*c), hi.max(*c)),
    )
}

/// The probe grid over a scene's static geometry bounds `lo`..`hi`: the box grown by half a
/// spacing on every side, probes `spacing` apart centred in it (at least two along each
/// axis, so a flat level still has a layer above its floor); the spacing grows by 1.25×
/// until there are at most `max_probes`.
pub fn probe_grid_spec(
    lo: Vec3,
    hi: Vec3,
    spacing: f32,
    max_probes: u64,
) -> Option<crate::GridSpec> {
    let ok = lo.is_finite() && hi.is_finite() && spacing.is_finite() && spacing > 0.0;
    if !ok || lo.cmpgt(hi).any() {
        return None;
    }
    let mut s = spacing;
    for _ in 0..64 {
        let size = hi - lo + Vec3::splat(s);
        let counts = (size / s).ceil().as_uvec3().max(UVec3::splat(2));
        let n = counts.x as u64 * counts.y as u64 * counts.z as u64;
        if n <= max_probes.max(8) {
            let centre = (lo + hi) * 0.5;
            let origin = centre - (counts - UVec3::ONE).as_vec3() * s * 0.5;
            return Some(crate::GridSpec {
                origin,
                spacing: Vec3::splat(s),
                counts,
            });
        }
        s *= 1.25;
    }
    None
}

/// A baked grid as the renderer's probes (irradiance over π) and as the file's image: 9
/// texels a row (the coefficients, alpha the validity), a tenth holding the occlusion of the
/// four mask channels (rgba) when `occlusion` has one entry per probe.
pub fn probes_of(grid: &crate::ProbeGrid, occlusion: &[[f32; 4]]) -> (SceneProbes, HdrImage) {
    let coefficients: Vec<[Vec3; 9]> = grid
        .probes
        .iter()
        .map(|p| engine_core::sh::irradiance_over_pi(&p.radiance))
        .collect();
    let valid: Vec<bool> = grid.probes.iter().map(|p| p.valid()).collect();
    let with_occlusion = !occlusion.is_empty() && occlusion.len() == coefficients.len();
    let width = if with_occlusion { 10 } else { 9 };
    let mut pixels = Vec::with_capacity(width * coefficients.len());
    for (k, (c, &v)) in coefficients.iter().zip(&valid).enumerate() {
        for x in c {
            pixels.push([x.x, x.y, x.z, if v { 1.0 } else { 0.0 }]);
        }
        if with_occlusion {
            let o = occlusion[k];
            pixels.push(o);
        }
    }
    let image = HdrImage {
        width: width as u32,
        height: coefficients.len() as u32,
        pixels,
    };
    (
        SceneProbes {
            origin: grid.origin,
            spacing: grid.spacing,
            counts: grid.counts,
            coefficients,
            valid,
            occlusion: if with_occlusion {
                occlusion.to_vec()
            } else {
                Vec::new()
            },
        },
        image,
    )
}

/// The occlusion probes of `grid`: per probe and mask channel, 1 where one ray from the probe
/// to the channel's light that reaches it (`BakeScene::mask_visibility`, the mask's rule)
/// escapes the static geometry, 0 where it is blocked; 1 where no light of the channel
/// reaches the probe.
pub fn probe_occlusion(
    scene: &crate::BakeScene,
    grid: &crate::ProbeGrid,
    lights: &[crate::MaskLight],
) -> Vec<[f32; 4]> {
    let (nx, ny) = (grid.counts.x as usize, grid.counts.y as usize);
    (0..grid.probes.len())
        .map(|k| {
            let c = UVec3::new(
                (k % nx) as u32,
                ((k / nx) % ny) as u32,
                (k / (nx * ny)) as u32,
            );
            let p = grid.origin + grid.spacing * c.as_vec3();
            let mut o = [1.0f32; 4];
            for light in lights {
                // The ray leaves the probe towards the light (no face to lift it off).
                let towards = match light.source {
                    crate::MaskSource::Directional { direction } => -direction,
                    crate::MaskSource::Local { position, .. } => position - p,
                };
                let slot = &mut o[(light.channel as usize).min(3)];
                if let Some(seen) = scene.mask_visibility(p, towards.normalize_or_zero(), light) {
                    *slot = slot.min(seen as u32 as f32);
                }
            }
            o
        })
        .collect()
}

/// The probes an entry and its image describe (the image must be 9 × the probe count, or 10
/// with occlusion).
pub fn probes_from(e: &BakedProbes, image: &HdrImage) -> Result<SceneProbes, String> {
    let counts = UVec3::from_array(e.counts);
    let n = counts.x as u64 * counts.y as u64 * counts.z as u64;
    let w = image.width as u64;
    if !(w == 9 || w == 10) || image.height as u64 != n || image.pixels.len() as u64 != w * n {
        return Err(format!(
            "a {}x{} probe image for {n} probes (9 or 10 x {n})",
            image.width, image.height
        ));
    }
    let rows = image.pixels.chunks_exact(w as usize);
    let coefficients = rows
        .clone()
        .map(|row| std::array::from_fn(|i| Vec3::new(row[i][0], row[i][1], row[i][2])))
        .collect();
    let valid = rows.clone().map(|row| row[0][3] > 0.5).collect();
    let occlusion = if w == 10 {
        rows.map(|row| row[9]).collect()
    } else {
        Vec::new()
    };
    let p = SceneProbes {
        origin: Vec3::from_array(e.origin),
        spacing: Vec3::from_array(e.spacing),
        counts,
        coefficients,
        valid,
        occlusion,
    };
    p.check()?;
    Ok(p)
}

/// What a scene loses when its shadow mask cannot be used.
const NO_MASK: &str =
    "mixed lights cast no static shadow from the mask (the scene is drawn without it)";

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BakedError {
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: format {found}, this build reads format {FORMAT}")]
    Format { path: String, found: u32 },
    #[error("{path}: scene {scene}: the level has {scenes} scenes")]
    NoScene {
        path: String,
        scene: usize,
        scenes: usize,
    },
    #[error("{path}: scene {scene}: lightmap {name:?} must be a file name in the same folder")]
    FileName {
        path: String,
        scene: usize,
        name: String,
    },
    #[error("scene {scene}: a {found:?} image for a {expected:?} layout")]
    ImageSize {
        scene: usize,
        found: [u32; 2],
        expected: [u32; 2],
    },
}

/// Something a load noticed that is not an error: the scene draws without its lightmap.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    pub scene: usize,
    pub message: String,
}

/// 64-bit FNV-1a: a content hash for change detection (not for security).
#[derive(Debug, Clone, Copy)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }

    pub fn f32(&mut self, v: f32) {
        self.bytes(&v.to_bits().to_le_bytes());
    }

    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The hash of a layout: the generator's version, the atlas size, every triangle's corners
/// in texels and every chart's rectangle and group.
pub fn layout_hash(layout: &LightmapLayout) -> Fnv {
    let mut h = Fnv::default();
    h.u64(LAYOUT_VERSION as u64);
    h.u64(layout.size.x as u64);
    h.u64(layout.size.y as u64);
    h.u64(layout.padding as u64);
    for uv in &layout.uv {
        match uv {
            None => h.u64(u64::MAX),
            Some(c) => c.iter().for_each(|p| {
                h.f32(p.x);
                h.f32(p.y);
            }),
        }
    }
    for c in &layout.charts {
        h.u64(c.group as u64);
        h.u64(((c.min.x as u64) << 32) | c.min.y as u64);
        h.u64(((c.size.x as u64) << 32) | c.size.y as u64);
    }
    h
}

/// The hash of a scene's static geometry: every triangle's world corners, group and authored
/// TEXCOORD_1, and the groups (a node moved, a mesh edited, a UV set changed all differ).
pub fn geometry_hash(g: &StaticGeometry) -> Fnv {
    geometry_hash_of(&g.triangles, &g.group_of, &g.groups, &g.authored)
}

/// [`geometry_hash`] of the parts (what `scene::FromScene` holds, without copying them).
pub fn geometry_hash_of(
    triangles: &[[Vec3; 3]],
    group_of: &[u32],
    groups: &[(engine_core::scene::NodeId, usize)],
    authored: &[Option<[Vec2; 3]>],
) -> Fnv {
    let mut h = Fnv::default();
    for (t, &grp) in triangles.iter().zip(group_of) {
        h.u64(grp as u64);
        t.iter().flat_map(|c| c.to_array()).for_each(|x| h.f32(x));
    }
    for a in authored {
        match a {
            None => h.u64(u64::MAX),
            Some(c) => c.iter().flat_map(|p| p.to_array()).for_each(|x| h.f32(x)),
        }
    }
    for &(n, p) in groups {
        h.u64(n as u64);
        h.u64(p as u64);
    }
    h
}

/// Where a level's bake file lies: `level.bake.json` beside `level.gltf`.
pub fn bake_file_path(level: &Path) -> PathBuf {
    let stem = level
        .file_stem()
        .map_or("level".into(), |s| s.to_string_lossy().into_owned());
    level.with_file_name(format!("{stem}.bake.json"))
}

/// Reads a bake file (None when there is none).
pub fn read(path: &Path) -> Result<Option<BakeFile>, BakedError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(BakedError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })
        }
    };
    let file: BakeFile = serde_json::from_str(&text).map_err(|e| BakedError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    if file.format != FORMAT {
        return Err(BakedError::Format {
            path: path.display().to_string(),
            found: file.format,
        });
    }
    Ok(Some(file))
}

/// Writes a bake file.
pub fn write(path: &Path, file: &BakeFile) -> Result<(), BakedError> {
    let text = serde_json::to_string_pretty(file).map_err(|e| BakedError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(|e| BakedError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The atlas of an entry: a plain file name (no folder, no `..`) in `folder`.
pub fn lightmap_path(
    folder: &Path,
    bake_file: &Path,
    e: &BakedScene,
) -> Result<PathBuf, BakedError> {
    plain_file(folder, bake_file, e.scene, &e.lightmap)
}

/// `name` in `folder` when it is a plain file name (no folder, no `..`, not absolute).
fn plain_file(
    folder: &Path,
    bake_file: &Path,
    scene: usize,
    name: &str,
) -> Result<PathBuf, BakedError> {
    let file = Path::new(name);
    let plain = file.components().count() == 1
        && matches!(
            file.components().next(),
            Some(std::path::Component::Normal(_))
        );
    if !plain {
        return Err(BakedError::FileName {
            path: bake_file.display().to_string(),
            scene,
            name: name.to_string(),
        });
    }
    Ok(folder.join(file))
}

/// Reads the bake file of the level at `level` (if any) and attaches each scene's lightmap to
/// `asset`. Stale or missing atlases are notes (that scene draws unbaked); a malformed bake
/// file is an error.
pub fn load(asset: &mut SceneAsset, level: &Path) -> Result<Vec<Note>, BakedError> {
    let path = bake_file_path(level);
    let Some(file) = read(&path)? else {
        return Ok(Vec::new());
    };
    let folder = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let mut notes = Vec::new();
    for e in &file.scenes {
        if e.scene >= asset.scenes.len() {
            return Err(BakedError::NoScene {
                path: path.display().to_string(),
                scene: e.scene,
                scenes: asset.scenes.len(),
            });
        }
        let image_path = lightmap_path(&folder, &path, e)?;
        let probes_path = match &e.probes {
            Some(p) => Some(plain_file(&folder, &path, e.scene, &p.file)?),
            None => None,
        };
        let mask_path = match &e.shadow_mask {
            Some(m) => Some(plain_file(&folder, &path, e.scene, m)?),
            None => None,
        };
        // What the entry asks the layout generator for is held to the atlas budget before
        // anything is generated (a bake file is input like any other).
        let sane = e.density.is_finite()
            && e.density > 0.0
            && e.density <= 10_000.0
            && e.padding <= 64
            && (16..=engine_core::image::MAX_DIMENSION).contains(&e.max_size)
            && e.size[0] <= e.max_size
            && e.size[1] <= e.max_size;
        if !sane {
            return Err(BakedError::Parse {
                path: path.display().to_string(),
                message: format!(
                    "scene {}: density {}, padding {}, atlas {:?} within {} (density in (0, \
                     10000], padding at most 64, atlas sides within 16..={})",
                    e.scene,
                    e.density,
                    e.padding,
                    e.size,
                    e.max_size,
                    engine_core::image::MAX_DIMENSION
                ),
            });
        }
        let geometry = crate::scene::static_geometry(asset, &asset.scenes[e.scene]);
        let stale = |message: String| Note {
            scene: e.scene,
            message,
        };
        if geometry_hash(&geometry).hex() != e.geometry_hash {
            notes.push(stale(
                "the static geometry changed since the bake: drawn unbaked; run `game bake` \
                 again"
                    .into(),
            ));
            continue;
        }
        let layout = match crate::uv::generate_grouped(
            &geometry.triangles,
            &geometry.group_of,
            &geometry.authored,
            e.density,
            e.padding,
            e.max_size,
        ) {
            Ok(l) => l,
            Err(err) => {
                notes.push(stale(format!("the lightmap layout: {err}; drawn unbaked")));
                continue;
            }
        };
        if layout_hash(&layout).hex() != e.layout_hash {
            notes.push(stale(
                "the geometry changed since the bake (its lightmap layout differs): drawn \
                 unbaked; run `game bake` again"
                    .into(),
            ));
            continue;
        }
        let image_size = (layout.size.x, layout.size.y);
        let image = match HdrImage::load_exr(&image_path) {
            Ok(i) => i,
            Err(err) => {
                notes.push(stale(format!(
                    "{}: {err}; drawn unbaked",
                    image_path.display()
                )));
                continue;
            }
        };
        attach(asset, e.scene, &geometry, &layout, image)?;
        if let Some(file) = mask_path {
            let size = [image_size.0, image_size.1];
            match HdrImage::load_exr(&file) {
                Ok(m)
                    if [m.width, m.height] == size
                        && m.pixels.iter().flatten().all(|v| (0.0..=1.0).contains(v)) =>
                {
                    if let Some(lm) = asset.scenes[e.scene].lightmap.as_mut() {
                        lm.shadow_mask = Some(m);
                    }
                }
                Ok(m) if [m.width, m.height] == size => notes.push(stale(format!(
                    "{}: a shadow mask value outside [0, 1]; {NO_MASK}",
                    file.display()
                ))),
                Ok(m) => notes.push(stale(format!(
                    "{}: a {}x{} shadow mask for a {}x{} atlas; {NO_MASK}",
                    file.display(),
                    m.width,
                    m.height,
                    size[0],
                    size[1]
                ))),
                Err(err) => notes.push(stale(format!("{}: {err}; {NO_MASK}", file.display()))),
            }
        }
        if let (Some(p), Some(file)) = (&e.probes, probes_path) {
            match HdrImage::load_exr(&file)
                .map_err(|err| err.to_string())
                .and_then(|img| probes_from(p, &img))
            {
                Ok(probes) => asset.scenes[e.scene].probes = Some(probes),
                Err(err) => notes.push(stale(format!(
                    "{}: {err}; dynamic objects get the ambient term",
                    file.display()
                ))),
            }
        }
    }
    Ok(notes)
}

/// Attaches a baked atlas to scene `scene`: the scene's `lightmap` (the image and each
/// primitive's TEXCOORD_1 → atlas map) and, for primitives without authored TEXCOORD_1, new
/// meshes carrying the layout as TEXCOORD_1 (their nodes point at them). Returns how many
/// primitives are lightmapped.
pub fn attach(
    asset: &mut SceneAsset,
    scene: usize,
    geometry: &StaticGeometry,
    layout: &LightmapLayout,
    image: HdrImage,
) -> Result<usize, BakedError> {
    if [image.width, image.height] != layout.size.to_array() {
        return Err(BakedError::ImageSize {
            scene,
            found: [image.width, image.height],
            expected: layout.size.to_array(),
        });
    }
    let atlas = layout.size.as_vec2();
    let mut transforms = BTreeMap::new();
    let mut authored_groups = vec![false; geometry.groups.len()];
    for c in &layout.charts {
        if let Some(t) = c.uv1_transform {
            authored_groups[c.group as usize] = true;
            transforms.insert(geometry.groups[c.group as usize], t);
        }
    }
    // Generated groups: per node, per primitive, each triangle's corners in atlas UV.
    let mut generated: BTreeMap<usize, BTreeMap<usize, Corners>> = BTreeMap::new();
    for (t, &(ni, _, pi, j)) in geometry.sources.iter().enumerate() {
        if authored_groups[geometry.group_of[t] as usize] {
            continue;
        }
        let uv = layout
            .uv
            .get(t)
            .copied()
            .flatten()
            .map_or([Vec2::ZERO; 3], |c| c.map(|p| p / atlas));
        generated
            .entry(ni)
            .or_default()
            .entry(pi)
            .or_default()
            .push((j, uv));
    }
    let Some(sc) = asset.scenes.get(scene) else {
        return Ok(0);
    };
    let mut remap = Vec::new();
    for (ni, prims) in generated {
        let Some(mi) = sc.nodes[ni].mesh else {
            continue;
        };
        let mut mesh = asset.meshes[mi].clone();
        for (pi, tris) in prims {
            split_with_uv1(&mut mesh.primitives[pi], &tris);
            transforms.insert((ni, pi), Vec4::new(1.0, 1.0, 0.0, 0.0));
        }
        remap.push((ni, mesh));
    }
    for (ni, mesh) in remap {
        asset.meshes.push(mesh);
        let id = asset.meshes.len() - 1;
        asset.scenes[scene].nodes[ni].mesh = Some(id);
    }
    let count = transforms.len();
    asset.scenes[scene].lightmap = Some(SceneLightmap {
        image,
        transforms,
        shadow_mask: None,
    });
    Ok(count)
}

/// Per triangle of a primitive: its index and its corners' atlas UVs.
type Corners = Vec<(u32, [Vec2; 3])>;

/// Gives `p` TEXCOORD_1 from per-triangle corners (`tris`: triangle index, corner UVs):
/// a vertex used with two different UVs becomes two vertices.
fn split_with_uv1(p: &mut engine_core::scene::Primitive, tris: &[(u32, [Vec2; 3])]) {
    let mut uv_of: HashMap<u32, [Vec2; 3]> = HashMap::new();
    for &(j, uv) in tris {
        uv_of.insert(j, uv);
    }
    let mut index: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut from: Vec<u32> = Vec::new();
    let mut uv1 = Vec::new();
    let mut indices = Vec::with_capacity(p.indices.len());
    for (j, t) in p.indices.chunks_exact(3).enumerate() {
        let uv = uv_of.get(&(j as u32)).copied().unwrap_or([Vec2::ZERO; 3]);
        for (k, &v) in t.iter().enumerate() {
            let key = (v, [uv[k].x.to_bits(), uv[k].y.to_bits()]);
            let next = from.len() as u32;
            let i = *index.entry(key).or_insert_with(|| {
                from.push(v);
                uv1.push(uv[k]);
                next
            });
            indices.push(i);
        }
    }
    // (Every stream has one entry per position: the importer's invariant.)
    fn gather<T: Copy>(s: &[T], from: &[u32]) -> Vec<T> {
        from.iter()
            .filter_map(|&i| s.get(i as usize).copied())
            .collect()
    }
    p.positions = gather(&p.positions, &from);
    p.normals = gather(&p.normals, &from);
    p.tangents = p.tangents.as_ref().map(|s| gather(s, &from));
    p.uv0 = p.uv0.as_ref().map(|s| gather(s, &from));
    p.colors = p.colors.as_ref().map(|s| gather(s, &from));
    p.uv1 = Some(uv1);
    p.indices = indices;
}
