//! Materials, textures and images, including the MOES mask packing.
//!
//! Only what the imported materials sample is decoded: an image that no used material
//! references is never read. The metallicRoughness, occlusion and emissive images are consumed
//! by the mask and not kept as textures of their own, so every material has at most three
//! textures: base colour, normal, mask.

use std::collections::HashMap;

use gltf::json;
use gltf::json::validation::Checked;

use super::buffers::{self, Buffers};
use crate::error::{ImportError, ImportWarning};
use crate::image::{decode_rgba8, srgb_to_linear};
use crate::math::{Vec2, Vec3, Vec4};
use crate::scene::{
    AlphaMode, ColorSpace, Filter, Image, ImageId, Material, Sampler, Texture, TextureId,
    TextureRef, TextureUse, UvTransform, Wrap, MAX_LAYERS,
};

/// A texture slot of a glTF material, before import.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slot {
    pub texture: usize,
    pub tex_coord: u32,
    pub transform: UvTransform,
}

/// A glTF material's texture slots, read once.
pub(crate) struct Slots {
    pub base: Option<Slot>,
    pub normal: Option<Slot>,
    pub metallic_roughness: Option<Slot>,
    pub occlusion: Option<Slot>,
    pub emissive: Option<Slot>,
    /// KHR_materials_volume's thicknessTexture.
    pub thickness: Option<Slot>,
    /// `extras.layers`: extra colour layers by glTF texture index (TEXCOORD_0, no transform).
    pub layers: [Option<Slot>; MAX_LAYERS],
}

/// `extras.layers` of material `index`: an array of up to [`MAX_LAYERS`] glTF texture indices
/// (or `{"index": n}` objects), checked here; that each index names a texture is checked when
/// its image is looked up.
fn layer_slots(
    index: usize,
    m: &json::Material,
) -> Result<[Option<Slot>; MAX_LAYERS], ImportError> {
    let mut out = [None; MAX_LAYERS];
    let Some(raw) = m.extras.as_ref() else {
        return Ok(out);
    };
    let Ok(serde_json::Value::Object(extras)) =
        serde_json::from_str::<serde_json::Value>(raw.get())
    else {
        return Ok(out);
    };
    let Some(layers) = extras.get("layers") else {
        return Ok(out);
    };
    let bad = |path: String, problem: String| ImportError::Validation { path, problem };
    let list = layers.as_array().ok_or_else(|| {
        bad(
            format!("materials[{index}].extras.layers"),
            format!("must be an array of texture indices, not {layers}"),
        )
    })?;
    if list.len() > MAX_LAYERS {
        return Err(bad(
            format!("materials[{index}].extras.layers"),
            format!("names {} layers; at most {MAX_LAYERS}", list.len()),
        ));
    }
    for (k, (o, v)) in out.iter_mut().zip(list).enumerate() {
        let texture = v
            .as_u64()
            .or_else(|| v.get("index").and_then(|i| i.as_u64()))
            .ok_or_else(|| {
                bad(
                    format!("materials[{index}].extras.layers[{k}]"),
                    format!("must be a texture index or {{\"index\": n}}, not {v}"),
                )
            })?;
        *o = Some(Slot {
            texture: usize::try_from(texture).unwrap_or(usize::MAX),
            tex_coord: 0,
            transform: UvTransform::default(),
        });
    }
    Ok(out)
}

fn transform_from_info(info: &json::texture::Info) -> (UvTransform, Option<u32>) {
    match info
        .extensions
        .as_ref()
        .and_then(|e| e.texture_transform.as_ref())
    {
        Some(t) => (
            UvTransform {
                offset: Vec2::from_array(t.offset.0),
                rotation: t.rotation.0,
                scale: Vec2::from_array(t.scale.0),
            },
            t.tex_coord,
        ),
        None => (UvTransform::default(), None),
    }
}

/// KHR_texture_transform on normal and occlusion textures, which gltf-json keeps as raw JSON:
/// parsed with the same schema type as on the other textures, so a wrongly typed field is the
/// same error wherever it is written (it was silently defaulted here).
fn transform_from_value(
    v: Option<&serde_json::Value>,
    path: impl FnOnce() -> String,
) -> Result<(UvTransform, Option<u32>), ImportError> {
    let Some(v) = v else {
        return Ok((UvTransform::default(), None));
    };
    let t: json::extensions::texture::TextureTransform = serde_json::from_value(v.clone())
        .map_err(|e| ImportError::Validation {
            path: path(),
            problem: format!("not a valid KHR_texture_transform: {e}"),
        })?;
    Ok((
        UvTransform {
            offset: Vec2::from_array(t.offset.0),
            rotation: t.rotation.0,
            scale: Vec2::from_array(t.scale.0),
        },
        t.tex_coord,
    ))
}

fn slot(
    index: usize,
    tex_coord: u32,
    (transform, override_uv): (UvTransform, Option<u32>),
) -> Slot {
    Slot {
        texture: index,
        tex_coord: override_uv.unwrap_or(tex_coord),
        transform,
    }
}

pub(crate) fn slots(index: usize, m: &json::Material) -> Result<Slots, ImportError> {
    let info = |i: &json::texture::Info| slot(i.index.value(), i.tex_coord, transform_from_info(i));
    let pbr = &m.pbr_metallic_roughness;
    let path = |name: &str| {
        let name = name.to_owned();
        move || format!("materials[{index}].{name}.extensions.KHR_texture_transform")
    };
    let normal = match &m.normal_texture {
        Some(n) => {
            let ext = n.extensions.as_ref();
            let ext = ext.and_then(|e| e.others.get("KHR_texture_transform"));
            let t = transform_from_value(ext, path("normalTexture"))?;
            Some(slot(n.index.value(), n.tex_coord, t))
        }
        None => None,
    };
    let occlusion = match &m.occlusion_texture {
        Some(n) => {
            let ext = n.extensions.as_ref();
            let ext = ext.and_then(|e| e.others.get("KHR_texture_transform"));
            let t = transform_from_value(ext, path("occlusionTexture"))?;
            Some(slot(n.index.value(), n.tex_coord, t))
        }
        None => None,
    };
    let s = Slots {
        base: pbr.base_color_texture.as_ref().map(info),
        metallic_roughness: pbr.metallic_roughness_texture.as_ref().map(info),
        emissive: m.emissive_texture.as_ref().map(info),
        normal,
        occlusion,
        thickness: m
            .extensions
            .as_ref()
            .and_then(|e| e.volume.as_ref())
            .and_then(|v| v.thickness_texture.as_ref())
            .map(info),
        layers: layer_slots(index, m)?,
    };
    // Every slot's transform must be finite (a NaN offset samples garbage on every pixel).
    for (name, slot) in [
        ("pbrMetallicRoughness.baseColorTexture", &s.base),
        (
            "pbrMetallicRoughness.metallicRoughnessTexture",
            &s.metallic_roughness,
        ),
        ("emissiveTexture", &s.emissive),
        ("normalTexture", &s.normal),
        ("occlusionTexture", &s.occlusion),
        (
            "extensions.KHR_materials_volume.thicknessTexture",
            &s.thickness,
        ),
    ] {
        if let Some(t) = slot {
            let u = t.transform;
            if !(u.offset.is_finite() && u.rotation.is_finite() && u.scale.is_finite()) {
                return Err(ImportError::Validation {
                    path: path(name)(),
                    problem: "offset, rotation and scale must be finite".into(),
                });
            }
        }
    }
    Ok(s)
}

/// The glTF image a texture samples.
pub(crate) fn texture_image(root: &json::Root, texture: usize) -> Result<usize, ImportError> {
    root.textures
        .get(texture)
        .map(|t| t.source.value())
        .ok_or_else(|| ImportError::Validation {
            path: "materials[].*Texture.index".into(),
            problem: format!("texture {texture}: there is no such texture"),
        })
}

fn sampler(root: &json::Root, texture: usize) -> Sampler {
    use json::texture::{MagFilter, MinFilter, WrappingMode};
    let Some(s) = root
        .textures
        .get(texture)
        .and_then(|t| t.sampler.as_ref())
        .and_then(|s| root.samplers.get(s.value()))
    else {
        return Sampler::default();
    };
    let wrap = |w: &Checked<WrappingMode>| match w {
        Checked::Valid(WrappingMode::ClampToEdge) => Wrap::ClampToEdge,
        Checked::Valid(WrappingMode::MirroredRepeat) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    };
    let mag_filter = match s.mag_filter {
        Some(Checked::Valid(MagFilter::Nearest)) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min_filter, mipmap_filter) = match s.min_filter {
        Some(Checked::Valid(f)) => match f {
            MinFilter::Nearest => (Filter::Nearest, None),
            MinFilter::Linear => (Filter::Linear, None),
            MinFilter::NearestMipmapNearest => (Filter::Nearest, Some(Filter::Nearest)),
            MinFilter::LinearMipmapNearest => (Filter::Linear, Some(Filter::Nearest)),
            MinFilter::NearestMipmapLinear => (Filter::Nearest, Some(Filter::Linear)),
            MinFilter::LinearMipmapLinear => (Filter::Linear, Some(Filter::Linear)),
        },
        _ => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler {
        mag_filter,
        min_filter,
        mipmap_filter,
        wrap_u: wrap(&s.wrap_s),
        wrap_v: wrap(&s.wrap_t),
    }
}

/// Reads the encoded bytes of glTF image `index` (URI or bufferView) and names its source.
pub(crate) fn image_bytes(
    root: &json::Root,
    buffers: &mut Buffers,
    base_dir: Option<&std::path::Path>,
    index: usize,
) -> Result<(Vec<u8>, String), ImportError> {
    let img = root
        .images
        .get(index)
        .ok_or_else(|| ImportError::Validation {
            path: "textures[].source".into(),
            problem: format!("image {index}: there is no such image"),
        })?;
    let source_err = |uri: &str, message: String| ImportError::ImageSource {
        image: index,
        uri: uri.to_string(),
        message,
    };
    match (&img.uri, &img.buffer_view) {
        (Some(uri), _) => {
            let bytes =
                buffers::load_uri(uri, base_dir, buffers.asset_root).map_err(|e| match e {
                    buffers::UriError::Unsupported => source_err(
                        &buffers::shorten(uri),
                        "this URI scheme is not loaded (relative paths and base64 data URIs only)"
                            .into(),
                    ),
                    buffers::UriError::NotFound(p) => source_err(
                        uri,
                        format!(
                            "the texture file was not found (looked for {})",
                            p.display()
                        ),
                    ),
                    buffers::UriError::Io(p, m) => {
                        source_err(uri, format!("could not read {}: {m}", p.display()))
                    }
                    buffers::UriError::Base64(m) => {
                        source_err(&buffers::shorten(uri), format!("invalid data URI: {m}"))
                    }
                    buffers::UriError::OutsideRoot(decoded, root) => {
                        ImportError::OutsideAssetRoot {
                            what: format!("image {index}"),
                            uri: decoded,
                            root,
                        }
                    }
                })?;
            Ok((bytes, buffers::shorten(uri)))
        }
        (None, Some(view)) => {
            let (data, _) = buffers.view(view.value())?;
            Ok((data.to_vec(), format!("bufferView {}", view.value())))
        }
        (None, None) => Err(source_err("", "has neither a uri nor a bufferView".into())),
    }
}

/// Decodes the images in parallel (one worker per core, at most one per image).
pub(crate) fn decode_all(
    encoded: Vec<(usize, Vec<u8>, String)>,
) -> Result<Vec<(usize, Image)>, ImportError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let n = encoded.len();
    let workers = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(n);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Image, String>>>> = Mutex::new(vec![None; n]);
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= n {
            break;
        }
        let (_, bytes, source) = &encoded[i];
        let r = decode_rgba8(bytes, source);
        if let Ok(mut g) = results.lock() {
            g[i] = Some(r);
        }
    };
    if workers <= 1 {
        work();
    } else {
        std::thread::scope(|s| {
            for _ in 0..workers {
                s.spawn(work);
            }
        });
    }
    let results = results.into_inner().unwrap_or_default();
    let mut out = Vec::with_capacity(n);
    for ((index, _, source), r) in encoded.into_iter().zip(results) {
        match r {
            Some(Ok(img)) => out.push((index, img)),
            Some(Err(message)) => {
                return Err(ImportError::ImageDecode {
                    image: index,
                    uri: source,
                    message,
                })
            }
            None => {
                return Err(ImportError::ImageDecode {
                    image: index,
                    uri: source,
                    message: "the decoder did not run".into(),
                })
            }
        }
    }
    Ok(out)
}

/// Builds engine materials from glTF materials, given the decoded glTF images.
pub(crate) struct MaterialBuilder<'a> {
    pub root: &'a json::Root,
    /// Decoded glTF images by glTF index.
    pub decoded: HashMap<usize, Image>,
    pub images: Vec<Image>,
    pub textures: Vec<Texture>,
    image_ids: HashMap<usize, ImageId>,
    texture_ids: HashMap<(ImageId, TextureUse, [u8; 5]), TextureId>,
    masks: HashMap<[Option<usize>; 3], (ImageId, Vec3, f32)>,
}

fn sampler_key(s: &Sampler) -> [u8; 5] {
    [
        s.mag_filter as u8,
        s.min_filter as u8,
        s.mipmap_filter.map_or(9, |f| f as u8),
        s.wrap_u as u8,
        s.wrap_v as u8,
    ]
}

impl<'a> MaterialBuilder<'a> {
    pub fn new(root: &'a json::Root, decoded: HashMap<usize, Image>) -> Self {
        Self {
            root,
            decoded,
            images: Vec::new(),
            textures: Vec::new(),
            image_ids: HashMap::new(),
            texture_ids: HashMap::new(),
            masks: HashMap::new(),
        }
    }

    fn image_id(&mut self, gltf_image: usize) -> Result<ImageId, ImportError> {
        if let Some(&id) = self.image_ids.get(&gltf_image) {
            return Ok(id);
        }
        // Every image a used material samples was decoded before materials are built; an
        // image missing here is a bug, reported as an error rather than an empty texture.
        let img = self
            .decoded
            .remove(&gltf_image)
            .ok_or_else(|| ImportError::ImageSource {
                image: gltf_image,
                uri: String::new(),
                message: "was not decoded before its material was built".into(),
            })?;
        self.images.push(img);
        let id = self.images.len() - 1;
        self.image_ids.insert(gltf_image, id);
        Ok(id)
    }

    fn texture(&mut self, image: ImageId, sampler: Sampler, usage: TextureUse) -> TextureId {
        let key = (image, usage, sampler_key(&sampler));
        if let Some(&id) = self.texture_ids.get(&key) {
            return id;
        }
        let color_space = match usage {
            TextureUse::BaseColor => ColorSpace::Srgb,
            TextureUse::Normal | TextureUse::Mask | TextureUse::Thickness => ColorSpace::Linear,
        };
        self.textures.push(Texture {
            image,
            sampler,
            color_space,
            usage,
        });
        let id = self.textures.len() - 1;
        self.texture_ids.insert(key, id);
        id
    }

    fn plain(&mut self, s: Slot, usage: TextureUse) -> Result<TextureRef, ImportError> {
        let gi = texture_image(self.root, s.texture)?;
        let image = self.image_id(gi)?;
        let texture = self.texture(image, sampler(self.root, s.texture), usage);
        Ok(TextureRef {
            texture,
            tex_coord: s.tex_coord,
            transform: s.transform,
        })
    }

    pub fn build(
        &mut self,
        index: usize,
        warnings: &mut Vec<ImportWarning>,
    ) -> Result<Material, ImportError> {
        let m = &self.root.materials[index];
        let s = slots(index, m)?;
        let pbr = &m.pbr_metallic_roughness;
        let strength = m
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |e| e.emissive_strength.0);
        let mut emissive = Vec3::from_array(m.emissive_factor.0) * strength;
        let base_texture = s
            .base
            .map(|b| self.plain(b, TextureUse::BaseColor))
            .transpose()?;
        let normal_texture = s
            .normal
            .map(|b| self.plain(b, TextureUse::Normal))
            .transpose()?;
        let thickness_texture = s
            .thickness
            .map(|b| self.plain(b, TextureUse::Thickness))
            .transpose()?;
        let mut layers = [None; MAX_LAYERS];
        for (o, l) in layers.iter_mut().zip(s.layers) {
            *o = l
                .map(|l| self.plain(l, TextureUse::BaseColor))
                .transpose()?;
        }

        // MOES mask from whichever of metallicRoughness, occlusion, emissive exist.
        let sources = [s.metallic_roughness, s.occlusion, s.emissive];
        let mut mask_texture = None;
        if let Some(first) = sources.iter().flatten().next().copied() {
            let names = [
                "metallicRoughnessTexture",
                "occlusionTexture",
                "emissiveTexture",
            ];
            for (src, name) in sources.iter().zip(names) {
                if let Some(src) = src {
                    if src.tex_coord != first.tex_coord || src.transform != first.transform {
                        warnings.push(ImportWarning::MaskUvMismatch {
                            material: index,
                            source: name.into(),
                        });
                    }
                }
            }
            let mut key = [None; 3];
            for (k, src) in key.iter_mut().zip(sources) {
                if let Some(src) = src {
                    *k = Some(texture_image(self.root, src.texture)?);
                }
            }
            let (image, hue, hue_error) = match self.masks.get(&key) {
                Some(v) => *v,
                None => {
                    let get = |i: Option<usize>| {
                        i.and_then(|i| {
                            self.decoded
                                .get(&i)
                                .or_else(|| self.image_ids.get(&i).map(|&id| &self.images[id]))
                        })
                    };
                    let (img, hue, err) = pack_mask(
                        get(key[0]),
                        get(key[1]),
                        get(key[2]),
                        format!("mask(material {index})"),
                    );
                    self.images.push(img);
                    let v = (self.images.len() - 1, hue, err);
                    self.masks.insert(key, v);
                    v
                }
            };
            if key[2].is_some() {
                emissive *= hue;
                if hue_error > 2.0 / 255.0 {
                    warnings.push(ImportWarning::EmissiveHueLost {
                        material: index,
                        max_error: hue_error,
                    });
                }
            }
            let texture = self.texture(image, sampler(self.root, first.texture), TextureUse::Mask);
            mask_texture = Some(TextureRef {
                texture,
                tex_coord: first.tex_coord,
                transform: first.transform,
            });
        }

        let [r, g, b, a] = pbr.base_color_factor.0;
        // Factors the schema bounds (glTF 2.0 material.schema.json): out of range or not
        // finite is an error naming the field as written in the file.
        let field = |name: &str, problem: String| ImportError::Validation {
            path: format!("materials[{index}].{name}"),
            problem,
        };
        let unit = |v: f32| v.is_finite() && (0.0..=1.0).contains(&v);
        if ![r, g, b, a].into_iter().all(unit) {
            return Err(field(
                "pbrMetallicRoughness.baseColorFactor",
                format!("{:?} must be four numbers in [0, 1]", [r, g, b, a]),
            ));
        }
        for (name, v) in [
            ("pbrMetallicRoughness.metallicFactor", pbr.metallic_factor.0),
            (
                "pbrMetallicRoughness.roughnessFactor",
                pbr.roughness_factor.0,
            ),
        ] {
            if !unit(v) {
                return Err(field(name, format!("{v} must be in [0, 1]")));
            }
        }
        if !emissive.is_finite() || emissive.min_element() < 0.0 {
            return Err(field(
                "emissiveFactor",
                format!(
                    "the emission {emissive} (emissiveFactor × KHR_materials_emissive_strength) must be finite and not negative"
                ),
            ));
        }
        // KHR_materials_volume (its schema's ranges: thickness >= 0, distance > 0, colour in
        // [0, 1]); absent means thin-walled and no absorption.
        let volume = m.extensions.as_ref().and_then(|e| e.volume.as_ref());
        let thickness = volume.map_or(0.0, |v| v.thickness_factor.0);
        let attenuation_distance = volume.map_or(f32::INFINITY, |v| v.attenuation_distance.0);
        let attenuation_color = volume.map_or([1.0; 3], |v| v.attenuation_color.0);
        let volume_field = |name: &str| format!("extensions.KHR_materials_volume.{name}");
        if !(thickness.is_finite() && thickness >= 0.0) {
            return Err(field(
                &volume_field("thicknessFactor"),
                format!("{thickness} must be a finite number >= 0"),
            ));
        }
        if attenuation_distance.is_nan() || attenuation_distance <= 0.0 {
            return Err(field(
                &volume_field("attenuationDistance"),
                format!("{attenuation_distance} must be > 0"),
            ));
        }
        if !attenuation_color.into_iter().all(unit) {
            return Err(field(
                &volume_field("attenuationColor"),
                format!("{attenuation_color:?} must be three numbers in [0, 1]"),
            ));
        }
        let alpha_mode = match m.alpha_mode {
            Checked::Valid(json::material::AlphaMode::Mask) => AlphaMode::Mask,
            Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
            _ => AlphaMode::Opaque,
        };
        let extras = match m
            .extras
            .as_ref()
            .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        {
            Some(serde_json::Value::Object(o)) => o,
            _ => serde_json::Map::new(),
        };
        Ok(Material {
            name: m.name.clone(),
            base_color: Vec4::new(r, g, b, a),
            base_texture,
            metallic: pbr.metallic_factor.0,
            roughness: pbr.roughness_factor.0,
            normal_texture,
            normal_scale: m.normal_texture.as_ref().map_or(1.0, |n| n.scale),
            occlusion_strength: m.occlusion_texture.as_ref().map_or(1.0, |o| o.strength.0),
            emissive,
            mask_texture,
            alpha_mode,
            alpha_cutoff: m.alpha_cutoff.as_ref().map_or(0.5, |c| c.0),
            double_sided: m.double_sided,
            unlit: m.extensions.as_ref().is_some_and(|e| e.unlit.is_some()),
            shader: extras
                .get("shader")
                .and_then(|s| s.as_str())
                .map(str::to_string),
            extras,
            thickness,
            thickness_texture,
            attenuation_distance,
            attenuation_color: Vec3::from_array(attenuation_color),
            layers,
        })
    }
}

/// Packs the MOES mask. Returns the mask image, the emissive hue (linear RGB whose product with
/// the mask's B channel reproduces the emissive texture) and the largest per-channel linear
/// error of that factorisation.
///
/// The mask takes the size of the source with the most pixels (not the widest and the tallest
/// of different sources: a 16384×1 and a 1×16384 image make a 16384×1 mask, not 16384²); the
/// other sources are sampled bilinearly on the fly, and the emissive colour is evaluated per
/// pixel in two passes, so the only allocation is the output itself (4 bytes a pixel, bounded
/// by the decoders' 16384² limit).
pub(crate) fn pack_mask(
    mr: Option<&Image>,
    occ: Option<&Image>,
    em: Option<&Image>,
    source: String,
) -> (Image, Vec3, f32) {
    let present = [mr, occ, em];
    let (width, height) = present
        .iter()
        .flatten()
        .fold(None::<(u32, u32)>, |best, i| match best {
            Some((w, h)) if (w as u64 * h as u64) >= (i.width as u64 * i.height as u64) => {
                Some((w, h))
            }
            _ => Some((i.width.max(1), i.height.max(1))),
        })
        .unwrap_or((1, 1));
    // Channel `c` of `img` at output pixel (x, y): the image itself at its size, else a
    // bilinear sample at the pixel's centre.
    let sample = |img: &Image, x: u32, y: u32, c: usize| -> u8 {
        if img.width == width && img.height == height {
            return img.pixels[((y * width + x) * 4) as usize + c];
        }
        let (iw, ih) = (img.width.max(1), img.height.max(1));
        let fx = ((x as f32 + 0.5) * iw as f32 / width as f32 - 0.5).clamp(0.0, (iw - 1) as f32);
        let fy = ((y as f32 + 0.5) * ih as f32 / height as f32 - 0.5).clamp(0.0, (ih - 1) as f32);
        let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(iw - 1), (y0 + 1).min(ih - 1));
        let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
        let at = |x: u32, y: u32| img.pixels[((y * iw + x) * 4) as usize + c] as f32;
        let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
        let bottom = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
        (top * (1.0 - ty) + bottom * ty).round().clamp(0.0, 255.0) as u8
    };
    // sRGB to linear for every byte value.
    let to_linear: Vec<f32> = (0..256).map(|v| srgb_to_linear(v as f32 / 255.0)).collect();
    let emissive = |x: u32, y: u32| -> Option<Vec3> {
        let em = em?;
        Some(Vec3::new(
            to_linear[sample(em, x, y, 0) as usize],
            to_linear[sample(em, x, y, 1) as usize],
            to_linear[sample(em, x, y, 2) as usize],
        ))
    };
    // Pass 1: hue = mask-weighted mean of c / mask, with mask = max channel.
    let mut hue_sum = Vec3::ZERO;
    let mut weight = 0.0f64;
    if em.is_some() {
        for y in 0..height {
            for x in 0..width {
                let c = emissive(x, y).expect("em is present");
                let m = c.max_element();
                if m > 0.0 {
                    hue_sum += c; // (c / m) * m
                    weight += m as f64;
                }
            }
        }
    }
    let hue = if weight > 0.0 {
        hue_sum / weight as f32
    } else {
        Vec3::ONE
    };
    // Pass 2: the mask.
    let n = width as usize * height as usize;
    let mut pixels = vec![0u8; n * 4];
    let mut max_error = 0.0f32;
    for y in 0..height {
        for x in 0..width {
            let o = ((y * width + x) * 4) as usize;
            let px = &mut pixels[o..o + 4];
            px[0] = mr.map_or(255, |m| sample(m, x, y, 2));
            px[1] = occ.map_or(255, |m| sample(m, x, y, 0));
            px[2] = match emissive(x, y) {
                Some(c) => {
                    let m = c.max_element();
                    let q = (m * 255.0).round().clamp(0.0, 255.0) as u8;
                    let approx = hue * (q as f32 / 255.0);
                    max_error = max_error.max((approx - c).abs().max_element());
                    q
                }
                None => 255,
            };
            px[3] = mr.map_or(0, |m| 255 - sample(m, x, y, 1));
        }
    }
    (
        Image {
            source,
            width,
            height,
            pixels,
        },
        hue,
        max_error,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Image {
        let mut pixels = Vec::new();
        for y in 0..h {
            for x in 0..w {
                pixels.extend_from_slice(&f(x, y));
            }
        }
        Image {
            source: "t".into(),
            width: w,
            height: h,
            pixels,
        }
    }

    #[test]
    fn mask_channels_follow_moes() {
        // metallicRoughness: G = roughness 64, B = metal 200; occlusion R = 30.
        let mr = img(2, 2, |_, _| [0, 64, 200, 255]);
        let occ = img(2, 2, |_, _| [30, 0, 0, 255]);
        let (m, hue, err) = pack_mask(Some(&mr), Some(&occ), None, "m".into());
        assert_eq!(m.texel(1, 1), [200, 30, 255, 255 - 64]);
        assert_eq!(hue, Vec3::ONE);
        assert_eq!(err, 0.0);
        // Only occlusion: metal channel neutral 255, smoothness 0 (the factors then decide).
        let (m, _, _) = pack_mask(None, Some(&occ), None, "m".into());
        assert_eq!(m.texel(0, 0), [255, 30, 255, 0]);
    }

    #[test]
    fn emissive_of_one_hue_factorises_exactly_and_of_two_hues_reports_error() {
        // Pure red at two brightnesses: hue (1, 0, 0), mask = linear brightness.
        let em = img(2, 1, |x, _| {
            if x == 0 {
                [255, 0, 0, 255]
            } else {
                [128, 0, 0, 255]
            }
        });
        let (m, hue, err) = pack_mask(None, None, Some(&em), "m".into());
        assert!((hue - Vec3::X).length() < 1e-6, "{hue}");
        assert_eq!(m.texel(0, 0)[2], 255);
        let expected = (srgb_to_linear(128.0 / 255.0) * 255.0).round() as u8;
        assert_eq!(m.texel(1, 0)[2], expected);
        assert!(err < 1.0 / 255.0, "{err}");
        // Red and green: no single hue reproduces both.
        let em = img(2, 1, |x, _| {
            if x == 0 {
                [255, 0, 0, 255]
            } else {
                [0, 255, 0, 255]
            }
        });
        let (_, hue, err) = pack_mask(None, None, Some(&em), "m".into());
        assert!((hue - Vec3::new(0.5, 0.5, 0.0)).length() < 1e-6, "{hue}");
        assert!(err > 0.4, "{err}");
    }

    #[test]
    fn a_wide_and_a_tall_source_make_a_mask_of_one_of_them_not_their_product() {
        // The abort the hardening review found: 16384×1 and 1×16384 made a 16384² mask (1 GiB
        // plus a float copy). Now the mask is the larger source's size (here the first).
        let wide = img(16384, 1, |_, _| [0, 64, 200, 255]);
        let tall = img(1, 16384, |_, _| [30, 0, 0, 255]);
        let (m, _, _) = pack_mask(Some(&wide), Some(&tall), None, "m".into());
        assert_eq!((m.width, m.height), (16384, 1));
        assert_eq!(m.pixels.len(), 16384 * 4);
        assert!(m
            .pixels
            .chunks_exact(4)
            .all(|p| p == [200, 30, 255, 255 - 64]));
    }

    #[test]
    fn mask_takes_the_largest_source_size() {
        let mr = img(4, 4, |_, _| [0, 0, 100, 255]);
        let occ = img(2, 2, |_, _| [50, 0, 0, 255]);
        let (m, _, _) = pack_mask(Some(&mr), Some(&occ), None, "m".into());
        assert_eq!((m.width, m.height), (4, 4));
        // A constant image stays constant when resampled.
        assert!(m.pixels.chunks_exact(4).all(|p| p == [100, 50, 255, 255]));
    }

    #[test]
    fn texture_transform_from_raw_json() {
        let v = serde_json::json!({"offset": [0.5, 0.25], "rotation": 1.5, "scale": [2, 3], "texCoord": 1});
        let (t, uv) = transform_from_value(Some(&v), String::new).unwrap();
        assert_eq!(t.offset, Vec2::new(0.5, 0.25));
        assert_eq!(t.rotation, 1.5);
        assert_eq!(t.scale, Vec2::new(2.0, 3.0));
        assert_eq!(uv, Some(1));
        assert_eq!(
            transform_from_value(None, String::new).unwrap(),
            (UvTransform::default(), None)
        );
        // Wrong types are errors carrying the path given.
        let bad = serde_json::json!({"scale": "big"});
        match transform_from_value(Some(&bad), || "here".into()) {
            Err(ImportError::Validation { path, .. }) => assert_eq!(path, "here"),
            other => panic!("{other:?}"),
        }
    }
}
