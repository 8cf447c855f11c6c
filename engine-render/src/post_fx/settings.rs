//! What a level (or a caller) says about its post effects: exposure, bloom, colour grading,
//! tone mapping and FXAA, read from a `post_fx` object in the scene's or the camera node's
//! `extras` (docs/level-format.md) or from a `--post-fx settings.json` file, validated with
//! typed errors that name the field. Unknown fields are errors (a typo must not silently do
//! nothing).
//!
//! Two sets of defaults: [`PostFxSettings::none`] (the engine API's: no effect, unit exposure,
//! byte-identical to a bare final pass) and [`PostFxSettings::level_default`] (what a level
//! that says nothing gets: AgX tone mapping, a modest scattering bloom, FXAA medium, and the
//! physical exposure when the level has glTF lights).

use serde_json::{Map, Value};

/// The EV100 at which glTF's photometric lights (lux, candela) render as Blender renders its
/// radiometric ones: Blender's exporter multiplies watts by 683 lm/W, and a camera at EV100
/// `e` maps luminance L to `L / (1.2 × 2^e)`, so `1.2 × 2^e = 683`.
pub const PHYSICAL_EV100: f32 = 9.152_717;

/// The exposure multiplier of a camera at `ev100` (the saturation-based sensor model with
/// K = 12.5, q = 0.65: maximum luminance 1.2 × 2^EV100 maps to 1).
pub fn ev100_to_exposure(ev100: f32) -> f32 {
    1.0 / (1.2 * 2f32.powf(ev100))
}

/// How the view is exposed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExposureSettings {
    /// A physical camera exposure: lights are divided by `1.2 × 2^ev100` before shading
    /// (pre-exposure: the HDR target holds display-relative values, so f16 does not
    /// overflow). None: lights as given (the engine's own units, exposure 1). With `auto`,
    /// the reference exposure display-relative sources are authored at, and where the
    /// adaptation starts.
    pub ev100: Option<f32>,
    /// Auto exposure (a luminance histogram; post_fx/auto_exposure.rs). None: manual.
    pub auto: Option<super::auto_exposure::AutoExposureSettings>,
}

/// Bloom's two modes (design §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BloomMode {
    /// Adds the blurred light above the threshold (cheaper look, adds energy).
    Additive,
    /// Moves a fraction (`intensity`) of the light above the threshold into its blur:
    /// total energy is kept.
    Scattering,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BloomSettings {
    /// None: no bloom (no pass, no image).
    pub mode: Option<BloomMode>,
    /// Additive: the blur's weight; scattering: the fraction scattered, in [0, 1].
    pub intensity: f32,
    /// Brightness (max of r, g, b, after exposure) where bloom starts.
    pub threshold: f32,
    /// Soft knee in [0, 1]: the fraction of the threshold over which bloom fades in.
    pub knee: f32,
    /// How much each coarser level contributes when upsampling, in [0, 1].
    pub scatter: f32,
    /// Firefly suppression: the prefilter weights samples by 1 / (1 + luminance).
    pub fireflies: bool,
    /// Bicubic (B-spline) upsampling instead of bilinear.
    pub bicubic: bool,
}

impl BloomSettings {
    pub fn off() -> BloomSettings {
        BloomSettings {
            mode: None,
            ..BloomSettings::modest()
        }
    }

    /// The level default: scattering, 20 % of the light above 1.0 with a half knee.
    pub fn modest() -> BloomSettings {
        BloomSettings {
            mode: Some(BloomMode::Scattering),
            intensity: 0.2,
            threshold: 1.0,
            knee: 0.5,
            scatter: 0.7,
            fireflies: true,
            bicubic: false,
        }
    }
}

/// Split toning: shadows and highlights tinted in gamma space, with a balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitToning {
    /// Grey 0.5 is neutral.
    pub shadows: [f32; 3],
    pub highlights: [f32; 3],
    /// -100..100: moves the split towards the highlights (positive) or the shadows.
    pub balance: f32,
}

/// Shadows / midtones / highlights tints, weighted by luminance ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowsMidtonesHighlights {
    pub shadows: [f32; 3],
    pub midtones: [f32; 3],
    pub highlights: [f32; 3],
    pub shadows_start: f32,
    pub shadows_end: f32,
    pub highlights_start: f32,
    pub highlights_end: f32,
}

/// The colour-grading operations, in the order they are applied (design §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradingSettings {
    /// Stops: c × 2^post_exposure.
    pub post_exposure: f32,
    /// -100..100: temperature and tint of the white balance (LMS).
    pub temperature: f32,
    pub tint: f32,
    /// -100..100, around ACEScc mid grey in ACEScc.
    pub contrast: f32,
    /// Multiplies the colour (linear RGB, may exceed 1).
    pub color_filter: [f32; 3],
    pub split_toning: SplitToning,
    /// Rows: the weights of (r, g, b) in the output red, green and blue.
    pub channel_mixer: [[f32; 3]; 3],
    pub smh: ShadowsMidtonesHighlights,
    /// Degrees, -180..180.
    pub hue_shift: f32,
    /// -100..100.
    pub saturation: f32,
}

impl GradingSettings {
    pub const IDENTITY: GradingSettings = GradingSettings {
        post_exposure: 0.0,
        temperature: 0.0,
        tint: 0.0,
        contrast: 0.0,
        color_filter: [1.0; 3],
        split_toning: SplitToning {
            shadows: [0.5; 3],
            highlights: [0.5; 3],
            balance: 0.0,
        },
        channel_mixer: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        smh: ShadowsMidtonesHighlights {
            shadows: [1.0; 3],
            midtones: [1.0; 3],
            highlights: [1.0; 3],
            shadows_start: 0.0,
            shadows_end: 0.3,
            highlights_start: 0.55,
            highlights_end: 1.0,
        },
        hue_shift: 0.0,
        saturation: 0.0,
    };

    /// Whether grading changes nothing: every operation at its neutral value (the split-toning
    /// balance does nothing while both tints are grey, the luminance ranges nothing while every
    /// tint is white).
    pub fn is_identity(&self) -> bool {
        let n = GradingSettings::IDENTITY;
        let st = &self.split_toning;
        let smh = &self.smh;
        self.post_exposure == 0.0
            && self.temperature == 0.0
            && self.tint == 0.0
            && self.contrast == 0.0
            && self.color_filter == n.color_filter
            && st.shadows == n.split_toning.shadows
            && st.highlights == n.split_toning.highlights
            && self.channel_mixer == n.channel_mixer
            && [smh.shadows, smh.midtones, smh.highlights] == [[1.0; 3]; 3]
            && self.hue_shift == 0.0
            && self.saturation == 0.0
    }
}

/// The tone curves, applied after grading through the same LUT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ToneMapping {
    /// Clamp to [0, 1].
    None,
    /// c / (1 + c) per channel.
    Reinhard,
    /// Unity's "Neutral" (Hable's curve with Unity's parameters, white 5.3).
    Neutral,
    /// Stephen Hill's fit of the ACES RRT + sRGB ODT (with its AP1 matrices).
    Aces,
    /// Troy Sobotka's AgX base with Benjamin Wrensch's polynomial fit (Blender 4's default).
    Agx,
    /// Khronos PBR Neutral (base colours survive: for product-like materials).
    KhronosNeutral,
}

impl ToneMapping {
    pub const ALL: [ToneMapping; 6] = [
        ToneMapping::None,
        ToneMapping::Reinhard,
        ToneMapping::Neutral,
        ToneMapping::Aces,
        ToneMapping::Agx,
        ToneMapping::KhronosNeutral,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ToneMapping::None => "none",
            ToneMapping::Reinhard => "reinhard",
            ToneMapping::Neutral => "neutral",
            ToneMapping::Aces => "aces",
            ToneMapping::Agx => "agx",
            ToneMapping::KhronosNeutral => "khronos_neutral",
        }
    }

    /// The shader's code for it (lut_bake.wgsl's `tonemap`).
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// FXAA's quality presets: how far the edge search walks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FxaaQuality {
    Low,
    Medium,
    High,
}

impl FxaaQuality {
    /// Search steps along the edge in each direction.
    pub fn steps(self) -> u32 {
        match self {
            FxaaQuality::Low => 4,
            FxaaQuality::Medium => 8,
            FxaaQuality::High => 12,
        }
    }
}

/// Whether grading `g` under tone curve `t` needs the LUT (else the final pass is the bare
/// exposure × clamp × encode).
pub fn uses_lut(g: &GradingSettings, t: ToneMapping) -> bool {
    t != ToneMapping::None || !g.is_identity()
}

/// Every post-FX setting of a view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostFxSettings {
    pub exposure: ExposureSettings,
    pub fog: FogSettings,
    pub bloom: BloomSettings,
    pub grading: GradingSettings,
    pub tone_mapping: ToneMapping,
    pub fxaa: Option<FxaaQuality>,
}

/// How fog thickens with the distance from the camera (Unity's three modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FogMode {
    /// From none at `start` to `max_opacity` at `end`.
    Linear,
    /// `1 − e^(−density · (d − start))`.
    Exponential,
    /// `1 − e^(−(density · (d − start))²)`.
    ExponentialSquared,
}

/// Fog from the depth texture (the `fog` post effect, post_fx/fog.rs): distance fog and height
/// fog, each optional, in one colour. The fraction of the scene kept is the product of the two
/// transmittances; `max_opacity` caps the fog's share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FogSettings {
    /// Linear HDR colour (display-relative like emission: values of the frame's scale).
    pub color: [f32; 3],
    /// Distance fog (None: none).
    pub mode: Option<FogMode>,
    /// Metres from the camera where distance fog starts, and where linear fog is full.
    pub start: f32,
    pub end: f32,
    /// Per metre, for the exponential modes.
    pub density: f32,
    /// Height fog (None: none): `height_density · e^(−height_falloff · (y − height_base))` per
    /// metre at height y, integrated exactly along the view ray.
    pub height: Option<HeightFog>,
    /// At most this share of fog (0..1).
    pub max_opacity: f32,
    /// Whether pixels showing the sky (nothing drawn: depth at the far plane) are fogged, as at
    /// `sky_distance` metres.
    pub sky: bool,
    pub sky_distance: f32,
    /// Regions where the fog is kept out (or, with include volumes, the only regions with
    /// fog): nodes' `extras.fog_volume` (`PostFxSettings::from_scene`).
    pub volumes: FogVolumes,
}

/// How many fog volumes a scene may have.
pub const MAX_FOG_VOLUMES: usize = 8;

/// The shape of a fog volume, in its node's space: the box [−1, 1]³ (Blender's default cube;
/// the node's scale gives its half sizes) or the unit sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FogShape {
    Box,
    Sphere,
}

/// Whether fog is kept out of a volume or only allowed inside such volumes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FogVolumeMode {
    /// No fog along the parts of a view ray inside it (a room, a cave mouth).
    Exclude,
    /// Fog only along the parts of view rays inside some include volume (a pit, a vent).
    Include,
}

/// One fog volume: world to the shape's space (the inverse of its node's world matrix), its
/// shape and mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FogVolume {
    pub world_to_local: [f32; 16],
    pub shape: FogShape,
    pub mode: FogVolumeMode,
}

/// Up to [`MAX_FOG_VOLUMES`] fog volumes (a fixed array so that the settings stay `Copy`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FogVolumes {
    list: [Option<FogVolume>; MAX_FOG_VOLUMES],
}

impl FogVolumes {
    pub const NONE: FogVolumes = FogVolumes {
        list: [None; MAX_FOG_VOLUMES],
    };

    /// The volumes of `list`, or None when there are more than [`MAX_FOG_VOLUMES`].
    pub fn new(list: &[FogVolume]) -> Option<FogVolumes> {
        if list.len() > MAX_FOG_VOLUMES {
            return None;
        }
        let mut v = FogVolumes::NONE;
        for (o, x) in v.list.iter_mut().zip(list) {
            *o = Some(*x);
        }
        Some(v)
    }

    pub fn iter(&self) -> impl Iterator<Item = &FogVolume> {
        self.list.iter().flatten()
    }

    pub fn len(&self) -> usize {
        self.iter().count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Default for FogVolumes {
    fn default() -> Self {
        FogVolumes::NONE
    }
}

impl FogVolume {
    /// Whether world point `p` is inside the shape.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let m = &self.world_to_local;
        let q: Vec<f64> = (0..3)
            .map(|r| {
                m[r] as f64 * p[0]
                    + m[4 + r] as f64 * p[1]
                    + m[8 + r] as f64 * p[2]
                    + m[12 + r] as f64
            })
            .collect();
        match self.shape {
            FogShape::Box => q.iter().all(|x| x.abs() <= 1.0),
            FogShape::Sphere => q.iter().map(|x| x * x).sum::<f64>() <= 1.0,
        }
    }
}

/// Fog thinning with height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightFog {
    pub base: f32,
    pub falloff: f32,
    pub density: f32,
}

impl FogSettings {
    /// No fog (the effect is inactive: no pass, no pipeline).
    pub const OFF: FogSettings = FogSettings {
        color: [0.5, 0.55, 0.6],
        mode: None,
        start: 0.0,
        end: 100.0,
        density: 0.05,
        height: None,
        max_opacity: 1.0,
        sky: false,
        sky_distance: 1000.0,
        volumes: FogVolumes::NONE,
    };

    /// Whether there is any fog to draw.
    pub fn is_on(&self) -> bool {
        (self.mode.is_some() || self.height.is_some()) && self.max_opacity > 0.0
    }
}

impl Default for PostFxSettings {
    fn default() -> Self {
        PostFxSettings::none()
    }
}

impl PostFxSettings {
    /// No effect at all: the frame is exposure × clamp × encode.
    pub fn none() -> PostFxSettings {
        PostFxSettings {
            exposure: ExposureSettings {
                ev100: None,
                auto: None,
            },
            fog: FogSettings::OFF,
            bloom: BloomSettings::off(),
            grading: GradingSettings::IDENTITY,
            tone_mapping: ToneMapping::None,
            fxaa: None,
        }
    }

    /// What a level that says nothing gets: tone mapping (AgX) so that values above 1 keep
    /// their gradation, a modest scattering bloom so bright emitters read as bright, FXAA
    /// medium, and the physical exposure [`PHYSICAL_EV100`] when `physical_lights` (the level
    /// has glTF lights, which are photometric).
    pub fn level_default(physical_lights: bool) -> PostFxSettings {
        PostFxSettings {
            exposure: ExposureSettings {
                ev100: physical_lights.then_some(PHYSICAL_EV100),
                auto: None,
            },
            fog: FogSettings::OFF,
            bloom: BloomSettings::modest(),
            grading: GradingSettings::IDENTITY,
            tone_mapping: ToneMapping::Agx,
            fxaa: Some(FxaaQuality::Medium),
        }
    }

    /// The multiplier lights are pre-exposed by (1 without a physical exposure).
    pub fn light_exposure(&self) -> f32 {
        match self.exposure.ev100 {
            Some(ev) if ev.is_finite() => ev100_to_exposure(ev),
            _ => 1.0,
        }
    }

    /// Whether the final pass needs the grading LUT.
    pub fn needs_lut(&self) -> bool {
        uses_lut(&self.grading, self.tone_mapping)
    }

    /// A level's settings: [`Self::level_default`] (physical exposure when the scene has glTF
    /// lights), then the scene's `extras.post_fx`, then the `extras.post_fx` of the camera
    /// node `camera` (the index among the scene's camera nodes, as `CameraSetup::from_scene`
    /// counts them) when given: a camera's settings override the scene's, field by field.
    pub fn from_scene(
        scene: &engine_core::scene::Scene,
        camera: Option<usize>,
    ) -> Result<PostFxSettings, PostFxSettingsError> {
        let physical = scene.nodes.iter().any(|n| n.light.is_some());
        let mut s = PostFxSettings::level_default(physical);
        let name = scene.name.as_deref().unwrap_or("");
        if let Some(v) = scene.extras.as_ref().and_then(|e| e.get("post_fx")) {
            s = PostFxSettings::from_json(v, s, &format!("scene {name:?} extras"))?;
        }
        s.fog.volumes = fog_volumes(scene)?;
        if let Some(i) = camera {
            let node = scene.nodes.iter().filter(|n| n.camera.is_some()).nth(i);
            if let Some(node) = node {
                if let Some(v) = node.extras.as_ref().and_then(|e| e.get("post_fx")) {
                    let label = node.name.as_deref().unwrap_or("");
                    s = PostFxSettings::from_json(v, s, &format!("camera node {label:?} extras"))?;
                }
            }
        }
        Ok(s)
    }

    /// The level's settings: `level_default(physical_lights)` with the fields `post_fx`
    /// gives replaced. `source` names where it came from in errors (e.g. `scene extras`).
    pub fn from_json(
        post_fx: &Value,
        base: PostFxSettings,
        source: &str,
    ) -> Result<PostFxSettings, PostFxSettingsError> {
        let mut s = base;
        let r = Reader::object(post_fx, source, "post_fx")?;
        r.only(&[
            "exposure",
            "fog",
            "bloom",
            "grading",
            "tone_mapping",
            "fxaa",
        ])?;
        if let Some(f) = r.child("fog")? {
            f.only(&[
                "mode",
                "color",
                "start",
                "end",
                "density",
                "height",
                "max_opacity",
                "sky",
                "sky_distance",
            ])?;
            let fog = &mut s.fog;
            if let Some(m) = f.choice(
                "mode",
                &["off", "linear", "exponential", "exponential_squared"],
            )? {
                fog.mode = [
                    None,
                    Some(FogMode::Linear),
                    Some(FogMode::Exponential),
                    Some(FogMode::ExponentialSquared),
                ][m];
            }
            f.color(&mut fog.color, "color", 0.0, 1e4)?;
            f.set(&mut fog.start, "start", 0.0, 1e6)?;
            f.set(&mut fog.end, "end", 0.0, 1e6)?;
            f.set(&mut fog.density, "density", 0.0, 1e3)?;
            f.set(&mut fog.max_opacity, "max_opacity", 0.0, 1.0)?;
            f.flag(&mut fog.sky, "sky")?;
            f.set(&mut fog.sky_distance, "sky_distance", 0.0, 1e6)?;
            if fog.mode == Some(FogMode::Linear) && fog.end <= fog.start {
                return Err(f.err("end", "linear fog's end must be beyond its start".into()));
            }
            match f.get("height") {
                None => {}
                Some(Value::Bool(false)) | Some(Value::Null) => fog.height = None,
                Some(_) => {
                    let h = f.child("height")?.expect("present");
                    h.only(&["base", "falloff", "density"])?;
                    let mut x = fog.height.unwrap_or(HeightFog {
                        base: 0.0,
                        falloff: 0.5,
                        density: 0.05,
                    });
                    h.set(&mut x.base, "base", -1e6, 1e6)?;
                    h.set(&mut x.falloff, "falloff", 0.0, 1e3)?;
                    h.set(&mut x.density, "density", 0.0, 1e3)?;
                    fog.height = Some(x);
                }
            }
        }
        if let Some(e) = r.child("exposure")? {
            e.only(&["ev100", "auto"])?;
            match e.get("auto") {
                None => {}
                Some(Value::Bool(false)) | Some(Value::Null) => s.exposure.auto = None,
                Some(Value::Bool(true)) => {
                    s.exposure.auto = Some(s.exposure.auto.unwrap_or_default());
                }
                Some(_) => {
                    let a = e.child("auto")?.expect("present");
                    a.only(&[
                        "min_ev100",
                        "max_ev100",
                        "low_percent",
                        "high_percent",
                        "speed_dark_to_light",
                        "speed_light_to_dark",
                        "compensation",
                    ])?;
                    let mut x = s.exposure.auto.unwrap_or_default();
                    a.set(&mut x.min_ev100, "min_ev100", -20.0, 30.0)?;
                    a.set(&mut x.max_ev100, "max_ev100", -20.0, 30.0)?;
                    a.set(&mut x.low_percent, "low_percent", 0.0, 100.0)?;
                    a.set(&mut x.high_percent, "high_percent", 0.0, 100.0)?;
                    a.set(
                        &mut x.speed_dark_to_light,
                        "speed_dark_to_light",
                        0.0,
                        100.0,
                    )?;
                    a.set(
                        &mut x.speed_light_to_dark,
                        "speed_light_to_dark",
                        0.0,
                        100.0,
                    )?;
                    a.set(&mut x.compensation, "compensation", -16.0, 16.0)?;
                    if x.min_ev100 > x.max_ev100 || x.low_percent > x.high_percent {
                        return Err(a.err(
                            "min_ev100",
                            "min_ev100 must not exceed max_ev100, nor low_percent high_percent"
                                .into(),
                        ));
                    }
                    s.exposure.auto = Some(x);
                }
            }
            if let Some(v) = e.get("ev100") {
                s.exposure.ev100 = if v.is_null() {
                    None
                } else {
                    Some(e.number("ev100", -20.0, 30.0)?.expect("present"))
                };
            }
        }
        if let Some(b) = r.child("bloom")? {
            b.only(&[
                "mode",
                "intensity",
                "threshold",
                "knee",
                "scatter",
                "fireflies",
                "bicubic",
            ])?;
            if let Some(m) = b.choice("mode", &["off", "additive", "scattering"])? {
                s.bloom.mode = match m {
                    0 => None,
                    1 => Some(BloomMode::Additive),
                    _ => Some(BloomMode::Scattering),
                };
            }
            let max_intensity = if s.bloom.mode == Some(BloomMode::Additive) {
                100.0
            } else {
                1.0
            };
            b.set(&mut s.bloom.intensity, "intensity", 0.0, max_intensity)?;
            b.set(&mut s.bloom.threshold, "threshold", 0.0, 1e4)?;
            b.set(&mut s.bloom.knee, "knee", 0.0, 1.0)?;
            b.set(&mut s.bloom.scatter, "scatter", 0.0, 1.0)?;
            b.flag(&mut s.bloom.fireflies, "fireflies")?;
            b.flag(&mut s.bloom.bicubic, "bicubic")?;
        }
        if let Some(g) = r.child("grading")? {
            g.only(&[
                "post_exposure",
                "temperature",
                "tint",
                "contrast",
                "color_filter",
                "split_toning",
                "channel_mixer",
                "shadows_midtones_highlights",
                "hue_shift",
                "saturation",
            ])?;
            let gr = &mut s.grading;
            g.set(&mut gr.post_exposure, "post_exposure", -16.0, 16.0)?;
            g.set(&mut gr.temperature, "temperature", -100.0, 100.0)?;
            g.set(&mut gr.tint, "tint", -100.0, 100.0)?;
            g.set(&mut gr.contrast, "contrast", -100.0, 100.0)?;
            g.color(&mut gr.color_filter, "color_filter", 0.0, 100.0)?;
            g.set(&mut gr.hue_shift, "hue_shift", -180.0, 180.0)?;
            g.set(&mut gr.saturation, "saturation", -100.0, 100.0)?;
            if let Some(t) = g.child("split_toning")? {
                t.only(&["shadows", "highlights", "balance"])?;
                t.color(&mut gr.split_toning.shadows, "shadows", 0.0, 1.0)?;
                t.color(&mut gr.split_toning.highlights, "highlights", 0.0, 1.0)?;
                t.set(&mut gr.split_toning.balance, "balance", -100.0, 100.0)?;
            }
            if let Some(m) = g.child("channel_mixer")? {
                m.only(&["red", "green", "blue"])?;
                for (i, row) in ["red", "green", "blue"].into_iter().enumerate() {
                    m.color(&mut gr.channel_mixer[i], row, -2.0, 2.0)?;
                }
            }
            if let Some(t) = g.child("shadows_midtones_highlights")? {
                t.only(&[
                    "shadows",
                    "midtones",
                    "highlights",
                    "shadows_start",
                    "shadows_end",
                    "highlights_start",
                    "highlights_end",
                ])?;
                let smh = &mut gr.smh;
                t.color(&mut smh.shadows, "shadows", 0.0, 100.0)?;
                t.color(&mut smh.midtones, "midtones", 0.0, 100.0)?;
                t.color(&mut smh.highlights, "highlights", 0.0, 100.0)?;
                t.set(&mut smh.shadows_start, "shadows_start", 0.0, 100.0)?;
                t.set(&mut smh.shadows_end, "shadows_end", 0.0, 100.0)?;
                t.set(&mut smh.highlights_start, "highlights_start", 0.0, 100.0)?;
                t.set(&mut smh.highlights_end, "highlights_end", 0.0, 100.0)?;
                if smh.shadows_start > smh.shadows_end || smh.highlights_start > smh.highlights_end
                {
                    return Err(t.err(
                        "shadows_start",
                        "each range's start must not exceed its end".into(),
                    ));
                }
            }
        }
        let names: Vec<&str> = ToneMapping::ALL.iter().map(|t| t.name()).collect();
        if let Some(i) = r.choice("tone_mapping", &names)? {
            s.tone_mapping = ToneMapping::ALL[i];
        }
        if let Some(i) = r.choice("fxaa", &["off", "low", "medium", "high"])? {
            s.fxaa = [
                None,
                Some(FxaaQuality::Low),
                Some(FxaaQuality::Medium),
                Some(FxaaQuality::High),
            ][i];
        }
        Ok(s)
    }
}

/// The fog volumes of `scene`: every node whose `extras.fog_volume` is `"exclude"`,
/// `"include"` or `{"mode": ..., "shape": "box" | "sphere"}` (box by default), placed by the
/// node's world matrix. Errors name the node.
pub fn fog_volumes(scene: &engine_core::scene::Scene) -> Result<FogVolumes, PostFxSettingsError> {
    let mut list = Vec::new();
    for node in &scene.nodes {
        let Some(v) = node.extras.as_ref().and_then(|e| e.get("fog_volume")) else {
            continue;
        };
        let label = format!("node {:?} extras", node.name.as_deref().unwrap_or(""));
        let bad = |path: &str, problem: String| PostFxSettingsError {
            source_name: label.clone(),
            path: path.to_string(),
            problem,
        };
        let mode_of = |m: &Value, path: &str| match m.as_str() {
            Some("exclude") => Ok(FogVolumeMode::Exclude),
            Some("include") => Ok(FogVolumeMode::Include),
            _ => Err(bad(
                path,
                format!("must be \"exclude\" or \"include\", not {m}"),
            )),
        };
        let (mode, shape) = match v {
            Value::String(_) => (mode_of(v, "fog_volume")?, FogShape::Box),
            Value::Object(o) => {
                for k in o.keys() {
                    if k != "mode" && k != "shape" {
                        return Err(bad(
                            &format!("fog_volume.{k}"),
                            "unknown setting (the settings here are mode, shape)".into(),
                        ));
                    }
                }
                let mode = mode_of(o.get("mode").unwrap_or(&Value::Null), "fog_volume.mode")?;
                let shape = match o.get("shape").map(|s| s.as_str()) {
                    None | Some(Some("box")) => FogShape::Box,
                    Some(Some("sphere")) => FogShape::Sphere,
                    _ => {
                        return Err(bad(
                            "fog_volume.shape",
                            format!("must be \"box\" or \"sphere\", not {}", o["shape"]),
                        ))
                    }
                };
                (mode, shape)
            }
            _ => {
                return Err(bad(
                    "fog_volume",
                    format!("must be \"exclude\", \"include\" or an object, not {v}"),
                ))
            }
        };
        let det = node.world.determinant();
        if !node.world.is_finite() || det.abs() < 1e-12 {
            return Err(bad(
                "fog_volume",
                "the node's world matrix is not finite or has no volume (a zero scale)".into(),
            ));
        }
        list.push(FogVolume {
            world_to_local: node.world.inverse().to_cols_array(),
            shape,
            mode,
        });
    }
    FogVolumes::new(&list).ok_or_else(|| PostFxSettingsError {
        source_name: format!("scene {:?}", scene.name.as_deref().unwrap_or("")),
        path: "fog_volume".into(),
        problem: format!(
            "{} nodes are fog volumes; at most {MAX_FOG_VOLUMES}",
            list.len()
        ),
    })
}

/// A `post_fx` setting that is not valid, with where it was and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: {path}: {problem}")]
pub struct PostFxSettingsError {
    pub source_name: String,
    /// e.g. `post_fx.bloom.threshold`.
    pub path: String,
    pub problem: String,
}

/// Reads one JSON object of the settings, with typed errors that name the field.
struct Reader<'v> {
    map: &'v Map<String, Value>,
    source: &'v str,
    path: String,
}

impl<'v> Reader<'v> {
    fn object(v: &'v Value, source: &'v str, path: &str) -> Result<Self, PostFxSettingsError> {
        match v.as_object() {
            Some(map) => Ok(Reader {
                map,
                source,
                path: path.to_string(),
            }),
            None => Err(PostFxSettingsError {
                source_name: source.to_string(),
                path: path.to_string(),
                problem: format!("expected an object, found {v}"),
            }),
        }
    }

    fn err(&self, field: &str, problem: String) -> PostFxSettingsError {
        PostFxSettingsError {
            source_name: self.source.to_string(),
            path: format!("{}.{field}", self.path),
            problem,
        }
    }

    fn get(&self, field: &str) -> Option<&'v Value> {
        self.map.get(field)
    }

    fn only(&self, known: &[&str]) -> Result<(), PostFxSettingsError> {
        for k in self.map.keys() {
            if !known.contains(&k.as_str()) {
                return Err(self.err(
                    k,
                    format!(
                        "unknown setting (the settings here are {})",
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn child(&self, field: &str) -> Result<Option<Reader<'v>>, PostFxSettingsError> {
        match self.map.get(field) {
            None => Ok(None),
            Some(v) => Reader::object(v, self.source, &format!("{}.{field}", self.path)).map(Some),
        }
    }

    fn number(&self, field: &str, lo: f32, hi: f32) -> Result<Option<f32>, PostFxSettingsError> {
        match self.map.get(field) {
            None => Ok(None),
            Some(v) => match v.as_f64() {
                Some(x) if x >= lo as f64 && x <= hi as f64 => Ok(Some(x as f32)),
                _ => Err(self.err(field, format!("{v} must be a number in [{lo}, {hi}]"))),
            },
        }
    }

    fn set(&self, out: &mut f32, field: &str, lo: f32, hi: f32) -> Result<(), PostFxSettingsError> {
        if let Some(x) = self.number(field, lo, hi)? {
            *out = x;
        }
        Ok(())
    }

    fn flag(&self, out: &mut bool, field: &str) -> Result<(), PostFxSettingsError> {
        match self.map.get(field) {
            None => Ok(()),
            Some(Value::Bool(b)) => {
                *out = *b;
                Ok(())
            }
            Some(v) => Err(self.err(field, format!("{v} must be true or false"))),
        }
    }

    fn color(
        &self,
        out: &mut [f32; 3],
        field: &str,
        lo: f32,
        hi: f32,
    ) -> Result<(), PostFxSettingsError> {
        let Some(v) = self.map.get(field) else {
            return Ok(());
        };
        let bad = || {
            self.err(
                field,
                format!("{v} must be [r, g, b] with each number in [{lo}, {hi}]"),
            )
        };
        let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(bad)?;
        let mut c = [0.0; 3];
        for (o, x) in c.iter_mut().zip(a) {
            match x.as_f64() {
                Some(x) if x >= lo as f64 && x <= hi as f64 => *o = x as f32,
                _ => return Err(bad()),
            }
        }
        *out = c;
        Ok(())
    }

    fn choice(&self, field: &str, names: &[&str]) -> Result<Option<usize>, PostFxSettingsError> {
        match self.map.get(field) {
            None => Ok(None),
            Some(v) => v
                .as_str()
                .and_then(|s| names.iter().position(|n| *n == s))
                .map(Some)
                .ok_or_else(|| {
                    self.err(
                        field,
                        format!(
                            "{v} is not one of {}",
                            names
                                .iter()
                                .map(|n| format!("\"{n}\""))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn physical_ev100_maps_683_lux_to_one() {
        assert!((ev100_to_exposure(PHYSICAL_EV100) * 683.0 - 1.0).abs() < 1e-5);
        // EV100 0: luminance 1.2 maps to 1.
        assert!((ev100_to_exposure(0.0) - 1.0 / 1.2).abs() < 1e-7);
    }

    #[test]
    fn a_file_that_says_nothing_gets_the_level_defaults() {
        let s = PostFxSettings::from_json(&json!({}), PostFxSettings::level_default(true), "t")
            .unwrap();
        assert_eq!(s, PostFxSettings::level_default(true));
        assert_eq!(s.tone_mapping, ToneMapping::Agx);
        assert_eq!(s.bloom.mode, Some(BloomMode::Scattering));
        assert_eq!(s.exposure.ev100, Some(PHYSICAL_EV100));
        assert_eq!(PostFxSettings::level_default(false).exposure.ev100, None);
        assert!(!PostFxSettings::none().needs_lut());
        assert!(s.needs_lut());
    }

    #[test]
    fn a_camera_overrides_its_scene_field_by_field() {
        let mut b = engine_core::procedural::SceneBuilder::new("level");
        b.node(None, engine_core::math::Mat4::IDENTITY);
        let mut asset = b.build();
        let scene = &mut asset.scenes[0];
        scene.extras =
            Some(json!({"post_fx": {"tone_mapping": "aces", "bloom": {"intensity": 0.5}}}));
        scene.nodes[0].name = Some("cam".into());
        scene.nodes[0].camera = Some(0);
        scene.nodes[0].extras = Some(json!({"post_fx": {"bloom": {"threshold": 2.0}}}));
        let scene = &mut asset.scenes[0];
        let s = PostFxSettings::from_scene(scene, Some(0)).unwrap();
        assert_eq!(s.tone_mapping, ToneMapping::Aces);
        assert_eq!((s.bloom.intensity, s.bloom.threshold), (0.5, 2.0));
        // No lights: no physical exposure.
        assert_eq!(s.exposure.ev100, None);
        let scene_only = PostFxSettings::from_scene(scene, None).unwrap();
        assert_eq!(scene_only.bloom.threshold, 1.0);
        scene.nodes[0].extras = Some(json!({"post_fx": {"bloom": {"threshold": "high"}}}));
        let e = PostFxSettings::from_scene(scene, Some(0)).unwrap_err();
        assert_eq!(e.source_name, "camera node \"cam\" extras");
        assert_eq!(e.path, "post_fx.bloom.threshold");
    }

    #[test]
    fn fields_are_read_and_bad_ones_named() {
        let base = PostFxSettings::none();
        let s = PostFxSettings::from_json(
            &json!({"exposure": {"ev100": 12.5}, "tone_mapping": "aces", "fxaa": "high",
                    "bloom": {"mode": "additive", "intensity": 2.0, "threshold": 0.8},
                    "grading": {"contrast": 20, "channel_mixer": {"red": [0.5, 0.5, 0]},
                                "split_toning": {"balance": -30}}}),
            base,
            "scene extras",
        )
        .unwrap();
        assert_eq!(s.exposure.ev100, Some(12.5));
        assert_eq!(s.tone_mapping, ToneMapping::Aces);
        assert_eq!(s.fxaa, Some(FxaaQuality::High));
        assert_eq!(s.exposure.auto, None);
        let a = PostFxSettings::from_json(
            &json!({"exposure": {"auto": {"compensation": 1.5, "max_ev100": 12}}}),
            base,
            "t",
        )
        .unwrap();
        let auto = a.exposure.auto.unwrap();
        assert_eq!((auto.compensation, auto.max_ev100), (1.5, 12.0));
        assert_eq!(auto.low_percent, 40.0, "the rest default");
        let on = PostFxSettings::from_json(&json!({"exposure": {"auto": true}}), base, "t");
        assert_eq!(on.unwrap().exposure.auto, Some(Default::default()));
        assert_eq!(s.bloom.mode, Some(BloomMode::Additive));
        assert_eq!(s.bloom.intensity, 2.0);
        assert_eq!(s.grading.contrast, 20.0);
        assert_eq!(s.grading.channel_mixer[0], [0.5, 0.5, 0.0]);
        assert_eq!(s.grading.channel_mixer[1], [0.0, 1.0, 0.0]);
        // A balance alone does nothing (both tints grey).
        let mut g = GradingSettings::IDENTITY;
        g.split_toning.balance = -30.0;
        assert!(g.is_identity());
        // Ranges alone do nothing either; a tint does.
        g.smh.shadows_end = 0.6;
        assert!(g.is_identity());
        g.smh.midtones = [1.0, 0.9, 1.0];
        assert!(!g.is_identity());
        let mut h = GradingSettings::IDENTITY;
        h.split_toning.highlights = [0.6, 0.5, 0.5];
        assert!(!h.is_identity());
        let cases = [
            (
                json!({"bloom": {"threshold": -1}}),
                "post_fx.bloom.threshold",
            ),
            (json!({"tone_mapping": "filmic"}), "post_fx.tone_mapping"),
            (
                json!({"grading": {"contrst": 1}}),
                "post_fx.grading.contrst",
            ),
            (
                json!({"grading": {"color_filter": [1, 1]}}),
                "post_fx.grading.color_filter",
            ),
            (
                json!({"bloom": {"mode": "scattering", "intensity": 1.5}}),
                "post_fx.bloom.intensity",
            ),
            (
                json!({"exposure": {"ev100": "bright"}}),
                "post_fx.exposure.ev100",
            ),
            (json!({"fxaa": true}), "post_fx.fxaa"),
            (
                json!({"exposure": {"auto": {"speed": 2}}}),
                "post_fx.exposure.auto.speed",
            ),
            (
                json!({"exposure": {"auto": {"min_ev100": 10, "max_ev100": 2}}}),
                "post_fx.exposure.auto.min_ev100",
            ),
            (json!([1]), "post_fx"),
            (
                json!({"grading": {"shadows_midtones_highlights": {"shadows_start": 0.5, "shadows_end": 0.2}}}),
                "post_fx.grading.shadows_midtones_highlights.shadows_start",
            ),
        ];
        for (v, path) in cases {
            let e = PostFxSettings::from_json(&v, base, "scene extras").unwrap_err();
            assert_eq!(e.path, path, "{v}: {e}");
            assert_eq!(e.source_name, "scene extras");
        }
    }
}
