//! The shader registry: each shader is a [`ShaderDesc`] (its file name, source, the material
//! keywords and global axes it reacts to), registered the same way whether the engine ships
//! it or a user's material kind or post effect brings it. Variants are compiled on first
//! request and cached; `#include` resolves through the library's include table, which starts
//! with `shaders/common/` and takes a user's files too.

use std::collections::HashMap;
use std::sync::Arc;

use super::shader::{CompiledShader, ShaderError};
use super::variant::{builtin_include, compile_in, GlobalAxis, Keyword, Keywords, VariantCtx};

/// A shader: a WGSL file with `vs_main` and `fs_main`, and the axes its variants vary on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ShaderDesc {
    /// The name errors report and the cache is keyed by (`shaders/lit.wgsl`); unique.
    pub file: &'static str,
    pub source: &'static str,
    /// The material keywords this shader reacts to (others are dropped from its variant key,
    /// so an Unlit material with a normal map shares the Unlit variant without one).
    pub keywords: Keywords,
    /// The global axes it reacts to (values from the profile's `RenderConfig`).
    pub axes: &'static [GlobalAxis],
    /// Keywords every variant has (also in `keywords`): the kind's own inputs, like
    /// [`Keyword::SurfaceCoords`], not a material's toggles. Usually none.
    pub always: Keywords,
    /// Pairs `(a, b)`: a variant has `a` only together with `b` (without `b`, `a` is dropped,
    /// and with it whatever `a` binds: textures `a` would read are then neither bound nor
    /// uploaded). For inputs that mean nothing alone — TriplanarEnvironment's layers are
    /// painted by the vertex colours. Usually none.
    pub requires: &'static [(Keyword, Keyword)],
}

impl ShaderDesc {
    /// A shader without variants.
    pub const fn plain(file: &'static str, source: &'static str) -> ShaderDesc {
        ShaderDesc {
            file,
            source,
            keywords: Keywords::NONE,
            axes: &[],
            always: Keywords::NONE,
            requires: &[],
        }
    }

    /// The variant a draw with `keywords` gets: those this shader reacts to, and its
    /// `always` ones, less those whose `requires` partner is missing.
    pub fn variant(&self, keywords: Keywords) -> Keywords {
        let mut k = keywords.masked(self.keywords).union(self.always);
        for &(a, b) in self.requires {
            if !k.has(b) {
                k = k.set(a, false);
            }
        }
        k
    }
}

/// The set of `list` (const, for [`ShaderDesc`]s).
pub const fn keywords(list: &[Keyword]) -> Keywords {
    let mut bits = 0u32;
    let mut i = 0;
    while i < list.len() {
        bits |= 1 << list[i] as u32;
        i += 1;
    }
    Keywords(bits)
}

/// The engine's own shaders.
pub mod builtin {
    use super::*;

    pub const LIT: ShaderDesc = ShaderDesc {
        file: "shaders/lit.wgsl",
        source: include_str!("../../../shaders/lit.wgsl"),
        keywords: LIT_KEYWORDS.union(keywords(&[
            Keyword::Fog,
            Keyword::Lightmap,
            Keyword::Probes,
            Keyword::ProbeVolume,
        ])),
        axes: &[SHADOW_PCF],
        always: Keywords::NONE,
        requires: &[],
    };
    /// Lit's surface keywords (Lit adds FOG; kinds built on Lit's surface, like Ice, add what
    /// they read).
    pub const LIT_KEYWORDS: Keywords = keywords(&[
        Keyword::BaseMap,
        Keyword::NormalMap,
        Keyword::MaskMap,
        Keyword::Emission,
        Keyword::AlphaClip,
        Keyword::VertexColor,
        Keyword::Uv1,
        Keyword::AdditionalLights,
        Keyword::Shadows,
        Keyword::UnitShadows,
        Keyword::LodFade,
    ]);
    pub const UNLIT: ShaderDesc = ShaderDesc {
        file: "shaders/unlit.wgsl",
        source: include_str!("../../../shaders/unlit.wgsl"),
        keywords: keywords(&[
            Keyword::BaseMap,
            Keyword::AlphaClip,
            Keyword::VertexColor,
            Keyword::Uv1,
            Keyword::Fog,
            Keyword::LodFade,
        ]),
        axes: &[],
        always: Keywords::NONE,
        requires: &[],
    };
    /// Flat magenta: materials asking for a shader the engine does not have.
    pub const ERROR: ShaderDesc = ShaderDesc::plain(
        "shaders/error.wgsl",
        include_str!("../../../shaders/error.wgsl"),
    );
    pub const SKY: ShaderDesc = ShaderDesc::plain(
        "shaders/sky.wgsl",
        include_str!("../../../shaders/sky.wgsl"),
    );
    pub const SKY_EQUIRECT: ShaderDesc = ShaderDesc::plain(
        "shaders/sky_equirect.wgsl",
        include_str!("../../../shaders/sky_equirect.wgsl"),
    );
    pub const GIZMO: ShaderDesc = ShaderDesc::plain(
        "shaders/gizmo.wgsl",
        include_str!("../../../shaders/gizmo.wgsl"),
    );
    pub const FINAL: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/final.wgsl",
        include_str!("../../../shaders/post_fx/final.wgsl"),
    );
    pub const FINAL_LUT: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/final_lut.wgsl",
        include_str!("../../../shaders/post_fx/final_lut.wgsl"),
    );
    pub const LUT_BAKE_LINEAR: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/lut_bake_linear.wgsl",
        include_str!("../../../shaders/post_fx/lut_bake_linear.wgsl"),
    );
    pub const LUT_BAKE: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/lut_bake.wgsl",
        include_str!("../../../shaders/post_fx/lut_bake.wgsl"),
    );
    pub const BLOOM_PREFILTER: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/bloom_prefilter.wgsl",
        include_str!("../../../shaders/post_fx/bloom_prefilter.wgsl"),
    );
    pub const BLOOM_DOWN: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/bloom_down.wgsl",
        include_str!("../../../shaders/post_fx/bloom_down.wgsl"),
    );
    pub const BLOOM_BLUR: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/bloom_blur.wgsl",
        include_str!("../../../shaders/post_fx/bloom_blur.wgsl"),
    );
    pub const BLOOM_UP: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/bloom_up.wgsl",
        include_str!("../../../shaders/post_fx/bloom_up.wgsl"),
    );
    pub const BLOOM_COMBINE: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/bloom_combine.wgsl",
        include_str!("../../../shaders/post_fx/bloom_combine.wgsl"),
    );
    pub const FXAA: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/fxaa.wgsl",
        include_str!("../../../shaders/post_fx/fxaa.wgsl"),
    );
    pub const LUMINANCE_HISTOGRAM: ShaderDesc = ShaderDesc::plain(
        "shaders/post_fx/luminance_histogram.wgsl",
        include_str!("../../../shaders/post_fx/luminance_histogram.wgsl"),
    );
    pub const SKY_BACKDROP: ShaderDesc = ShaderDesc::plain(
        "shaders/sky_backdrop.wgsl",
        include_str!("../../../shaders/sky_backdrop.wgsl"),
    );

    /// Depth-only shadow casters (frame/shadows_gpu.rs), with the material's alpha test
    /// for alpha-clipped ones.
    pub const SHADOW_CASTER: ShaderDesc = ShaderDesc {
        file: "shaders/shadow_caster.wgsl",
        source: include_str!("../../../shaders/shadow_caster.wgsl"),
        keywords: keywords(&[
            Keyword::AlphaClip,
            Keyword::BaseMap,
            Keyword::Uv1,
            Keyword::VertexColor,
            Keyword::LodFade,
        ]),
        axes: &[],
        always: Keywords::NONE,
        requires: &[],
    };

    /// The shadow filter of lit shaders: a tent N texels wide (`RenderConfig::shadows.pcf`).
    pub const SHADOW_PCF: GlobalAxis = GlobalAxis {
        name: "SHADOW_PCF",
        values: &["5", "2", "3", "7"],
    };

    /// Every shader the engine ships (the exhaustive compile test walks these).
    pub const ALL: [ShaderDesc; 17] = [
        LIT,
        UNLIT,
        ERROR,
        SKY,
        SKY_EQUIRECT,
        GIZMO,
        FINAL,
        SHADOW_CASTER,
        crate::material::generator_energy::SHADER,
        crate::material::ice::SHADER,
        crate::material::emission_gradient::SHADER,
        crate::material::triplanar::SIMPLE,
        crate::material::triplanar::NORMAL,
        crate::material::triplanar::VEGETATION,
        crate::material::triplanar::ENVIRONMENT,
        crate::post_fx::fog::SHADER,
        crate::post_fx::fog::VOLUMES_SHADER,
    ];
}

/// A variant's identity: (file, material keywords, the global axes' values).
pub(crate) type VariantKey = (&'static str, Keywords, Vec<&'static str>);

/// A variant's compilation with everything it reads (source, keywords, globals, includes),
/// owned, so that it can run on any thread.
pub(crate) struct CompileJob {
    pub key: VariantKey,
    shader: ShaderDesc,
    keywords: Keywords,
    globals: Vec<(&'static str, &'static str)>,
    includes: HashMap<&'static str, (&'static str, &'static str)>,
}

impl CompileJob {
    /// Preprocesses and compiles the variant (naga).
    pub fn run(&self) -> Result<CompiledShader, ShaderError> {
        let includes = &self.includes;
        let resolve = |name: &str| builtin_include(name).or_else(|| includes.get(name).copied());
        let ctx = VariantCtx {
            keywords: self.keywords,
            axes: self.shader.axes,
            globals: &self.globals,
            includes: &resolve,
        };
        compile_in(self.shader.file, self.shader.source, &ctx)
    }
}

/// A variant: cached already, or to compile.
pub(crate) enum VariantJob {
    Ready(Arc<CompiledShader>),
    Compile(CompileJob),
}

/// Compiled variants, each compiled once on first request.
pub struct ShaderLibrary {
    cache: HashMap<VariantKey, Arc<CompiledShader>>,
    includes: HashMap<&'static str, (&'static str, &'static str)>,
    sources: HashMap<&'static str, &'static str>,
    globals: Vec<(&'static str, &'static str)>,
    compiles: u32,
}

impl Default for ShaderLibrary {
    fn default() -> Self {
        Self::new(Vec::new())
    }
}

impl ShaderLibrary {
    /// A library for a run whose global axes take `globals` (the profile's).
    pub fn new(globals: Vec<(&'static str, &'static str)>) -> Self {
        ShaderLibrary {
            cache: HashMap::new(),
            includes: HashMap::new(),
            sources: HashMap::new(),
            globals,
            compiles: 0,
        }
    }

    /// Makes `#include "name"` insert `source` (reported as `file`). Shipped names
    /// (`common/...`) cannot be replaced.
    pub fn register_include(
        &mut self,
        name: &'static str,
        file: &'static str,
        source: &'static str,
    ) -> Result<(), ShaderError> {
        if builtin_include(name).is_some() {
            return Err(ShaderError {
                file: file.to_string(),
                line: 0,
                column: 0,
                message: format!("{name:?} is a shipped include and cannot be replaced"),
            });
        }
        self.includes.insert(name, (file, source));
        Ok(())
    }

    /// The variant of `shader` for `keywords` (restricted to the shader's keywords) with this
    /// run's global values.
    pub fn get(
        &mut self,
        shader: &ShaderDesc,
        keywords: Keywords,
    ) -> Result<Arc<CompiledShader>, ShaderError> {
        match self.job(shader, keywords)? {
            VariantJob::Ready(c) => Ok(c),
            VariantJob::Compile(job) => {
                let compiled = Arc::new(job.run()?);
                Ok(self.insert(job.key, compiled))
            }
        }
    }

    /// What [`Self::get`] would do, split so that the compile can run on another thread: the
    /// cached variant, or a self-contained compile job (its result goes back through
    /// [`Self::insert`]).
    pub(crate) fn job(
        &mut self,
        shader: &ShaderDesc,
        keywords: Keywords,
    ) -> Result<VariantJob, ShaderError> {
        let k = shader.variant(keywords);
        let ctx_globals: Vec<&'static str> = shader
            .axes
            .iter()
            .map(|a| {
                self.globals
                    .iter()
                    .find(|(n, _)| *n == a.name)
                    .map(|(_, v)| *v)
                    .or_else(|| a.values.first().copied())
                    .unwrap_or("")
            })
            .collect();
        let key = (shader.file, k, ctx_globals);
        match self.sources.get(shader.file) {
            Some(src) if *src != shader.source => {
                return Err(ShaderError {
                    file: shader.file.to_string(),
                    line: 0,
                    column: 0,
                    message: "two different shaders registered under one file name".into(),
                })
            }
            _ => {
                self.sources.insert(shader.file, shader.source);
            }
        }
        if let Some(c) = self.cache.get(&key) {
            return Ok(VariantJob::Ready(c.clone()));
        }
        Ok(VariantJob::Compile(CompileJob {
            key,
            shader: *shader,
            keywords: k,
            globals: self.globals.clone(),
            includes: self.includes.clone(),
        }))
    }

    /// Caches a variant a [`CompileJob`] compiled (the first one in wins, should two jobs
    /// have compiled the same variant) and returns the cached one.
    pub(crate) fn insert(
        &mut self,
        key: VariantKey,
        compiled: Arc<CompiledShader>,
    ) -> Arc<CompiledShader> {
        match self.cache.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => e.get().clone(),
            std::collections::hash_map::Entry::Vacant(e) => {
                self.compiles += 1;
                e.insert(compiled).clone()
            }
        }
    }

    /// How many variants were compiled (cache misses).
    pub fn compiles(&self) -> u32 {
        self.compiles
    }

    /// The variants compiled so far: (file, material keywords), sorted.
    pub fn variants(&self) -> Vec<(&'static str, Keywords)> {
        let mut v: Vec<_> = self.cache.keys().map(|k| (k.0, k.1)).collect();
        v.sort();
        v
    }

    /// The variants of `shader` that can be requested in a run with `globals`: every subset
    /// of its material keywords (the global axes take the run's value).
    pub fn requestable(shader: &ShaderDesc) -> impl Iterator<Item = Keywords> {
        let (always, requires) = (shader.always, shader.requires);
        Keywords(shader.keywords.0 & !always.0)
            .subsets()
            .map(move |k| k.union(always))
            // Fog is set on transparent draws only, which are never alpha-tested.
            .filter(|k| !(k.has(Keyword::Fog) && k.has(Keyword::AlphaClip)))
            // A draw has baked light from its lightmap or from probes, not both.
            .filter(|k| !(k.has(Keyword::Lightmap) && k.has(Keyword::Probes)))
            // A probe volume is a kind of probe light.
            .filter(|k| !k.has(Keyword::ProbeVolume) || k.has(Keyword::Probes))
            .filter(move |k| requires.iter().all(|&(a, b)| !k.has(a) || k.has(b)))
    }
}

#[cfg(test)]
mod tests {
    use super::builtin::*;
    use super::*;

    #[test]
    fn the_library_compiles_each_variant_once_and_masks_unused_keywords() {
        let mut lib = ShaderLibrary::default();
        let k = Keywords::NONE.with(Keyword::BaseMap);
        lib.get(&UNLIT, k).unwrap();
        lib.get(&UNLIT, k).unwrap();
        // NORMAL_MAP means nothing to Unlit: same variant.
        lib.get(&UNLIT, k.with(Keyword::NormalMap)).unwrap();
        assert_eq!(lib.compiles(), 1);
        lib.get(&LIT, k).unwrap();
        assert_eq!(lib.compiles(), 2);
        assert_eq!(lib.variants(), vec![(LIT.file, k), (UNLIT.file, k)]);
    }

    #[test]
    fn user_includes_resolve_and_shipped_ones_cannot_be_replaced() {
        let mut lib = ShaderLibrary::default();
        lib.register_include(
            "mine/tint.wgsl",
            "game/tint.wgsl",
            "fn tint() -> f32 { return 0.5; }",
        )
        .unwrap();
        assert!(lib
            .register_include("common/scene.wgsl", "x.wgsl", "")
            .is_err());
        const USER: ShaderDesc = ShaderDesc::plain(
            "game/user.wgsl",
            "#include \"mine/tint.wgsl\"\n#include \"common/fullscreen.wgsl\"\n@fragment fn fs_main() -> @location(0) vec4<f32> { return vec4<f32>(tint()); }",
        );
        let c = lib.get(&USER, Keywords::NONE).unwrap();
        assert_eq!(c.entry_points.len(), 2);
        // Another source under the same name is refused, not silently cached.
        const CLASH: ShaderDesc = ShaderDesc::plain("game/user.wgsl", "// other");
        assert!(lib.get(&CLASH, Keywords::NONE).is_err());
    }

    #[test]
    fn global_values_come_from_the_run() {
        const AXIS: GlobalAxis = GlobalAxis {
            name: "BLUR",
            values: &["LOW", "HIGH"],
        };
        const S: ShaderDesc = ShaderDesc {
            file: "t/blur.wgsl",
            source: "#include \"common/fullscreen.wgsl\"\n@fragment fn fs_main() -> @location(0) vec4<f32> {\n#if BLUR_LOW\n  return vec4<f32>(0.0);\n#else\n  return vec4<f32>(1.0);\n#endif\n}",
            keywords: Keywords::NONE,
            axes: &[AXIS],
            always: Keywords::NONE,
            requires: &[],
        };
        let mut low = ShaderLibrary::default();
        let mut high = ShaderLibrary::new(vec![("BLUR", "HIGH")]);
        let a = low.get(&S, Keywords::NONE).unwrap();
        let b = high.get(&S, Keywords::NONE).unwrap();
        assert_ne!(a.spirv, b.spirv);
    }
}
