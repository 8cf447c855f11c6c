//! Shader variants, the engine's answer to the source's `shader_feature` keywords: a WGSL file
//! marks optional code with `#if KEYWORD` / `#ifnot KEYWORD` / `#else` / `#endif` lines, a
//! [`Keywords`] set chooses which parts are kept, and a [`ShaderLibrary`] compiles each
//! (shader, keywords) pair the first time a draw asks for it and caches it. Variants nobody
//! asks for are never compiled.
//!
//! Two kinds of axes: *material* keywords ([`Keyword`], toggled per material by what it has)
//! and *global* axes ([`GlobalAxis`], one value per run from the profile's configuration,
//! written `#if AXIS_VALUE`). A shader declares which of each it reacts to (its
//! `material::library::ShaderDesc`), so the variants that can be requested are the subsets of
//! its material keywords times one value per global axis — the exhaustive test grows linearly
//! with global values, not as 2^n.
//!
//! `#include "common/name.wgsl"` inserts a shared file registered in the shader library (the
//! scene bindings, the BRDF). Every output line remembers the file and line it came from, so
//! compile errors are reported at the real file:line:column.

use super::shader::{compile, CompiledShader, ShaderError};

/// One optional feature of a shader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Keyword {
    /// The material has a base colour texture.
    BaseMap = 0,
    /// A tangent-space normal map (the vertex layout then carries tangents).
    NormalMap = 1,
    /// The MOES mask (metallic, occlusion, emission, smoothness).
    MaskMap = 2,
    /// A non-zero emission colour.
    Emission = 3,
    /// Alpha-tested (glTF MASK): fragments under the cutoff are discarded.
    AlphaClip = 4,
    /// Per-vertex colours (COLOR_0) multiply the base colour.
    VertexColor = 5,
    /// Some texture reads TEXCOORD_1 (the vertex layout then carries the second UV set).
    Uv1 = 6,
    /// Point or spot lights reach the object (set per draw from its light list, not from the
    /// material; the pipeline then binds the frame's lights as set 2).
    AdditionalLights = 7,
    /// Directional shadow cascades exist this frame (set per frame when a shadowed
    /// directional light shines, not from the material; the pipeline then binds the shadow
    /// atlases as set 3).
    Shadows = 8,
    /// Point or spot lights reaching the object hold shadow units this frame (set per draw,
    /// with `AdditionalLights`; set 3 as for `Shadows`). Separate from `Shadows` because the
    /// unit lookup in the light loop costs lavapipe even where no light has units.
    UnitShadows = 9,
    /// A thickness map (KHR_materials_volume's `thicknessTexture`), read by kinds that
    /// transmit light through the surface (Ice); Lit does not react to it.
    ThicknessMap = 10,
    /// The fragment stage gets the object-space position and TEXCOORD_0 (the vertex layout
    /// then carries UV0): a kind's own input, on for every variant of shaders that list it in
    /// `ShaderDesc::always` (EmissionGradient's energy runs along them), never a material's.
    SurfaceCoords = 11,
    /// The maps are projected along the three axes of world or object space (the triplanar
    /// kinds' own, in their `ShaderDesc::always`): the vertex layout then carries no UV sets
    /// and no tangents — the projection makes both.
    Triplanar = 12,
    /// The material's extra colour layers (`extras.layers`, set 1 bindings 8–13, one per
    /// layer; a layer the material does not name shows its base map): on when the material
    /// has a base map and its named layers exist.
    Layers = 13,
    /// A scene-stage full-screen pass over a multisampled target (MSAA): it reads the depth
    /// of each sample (the fog before the transparent queue); not a material's.
    Multisampled = 14,
    /// A transparent draw the frame's fog applies to (set per draw, not from the material:
    /// the frame has fog and the material's `extras.fog` is not false): its colour is fogged
    /// at its own depth (`forward_fog` in shaders/common/scene.wgsl). Never with `AlphaClip`
    /// (a transparent material is not alpha-tested), so those variants are not requestable.
    Fog = 15,
    /// Mid LOD cross-fade (set per draw by frame/lod.rs, not from the material): fragments
    /// outside the draw's share of the screen-space dither are discarded, the fade read from
    /// `DrawData.material.y` (`lod_fade_clip` in shaders/common/scene.wgsl). Only fading draws
    /// take it: a discard costs early depth tests.
    LodFade = 16,
    /// The draw's static object has baked light (set per draw from the scene's lightmap, not
    /// from the material): its diffuse ambient is the lightmap's irradiance, read through
    /// TEXCOORD_1 (the vertex layout then carries it) mapped into the scene's atlas by the
    /// draw's record, set 1 bindings 14–15 (`lightmap_irradiance` in
    /// shaders/common/forward.wgsl).
    Lightmap = 17,
    /// The draw's object is lit by the scene's light probes (set per draw, not from the
    /// material: a draw without a lightmap where a scene of the frame has probes): its ambient
    /// SH is its own, blended on the CPU at its bounds' centre and stored in the per-draw ring
    /// (`sh_at` in shaders/common/lighting.wgsl). Never with `Lightmap`.
    Probes = 18,
    /// The draw's object asks for a probe volume (node `extras.probe_volume`; with `Probes`):
    /// its probe block is a 3D grid of SH cells over its bounds and each fragment blends the
    /// eight around it (`load_probes` in shaders/common/lighting.wgsl).
    ProbeVolume = 19,
}

impl Keyword {
    pub const ALL: [Keyword; 20] = [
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
        Keyword::ThicknessMap,
        Keyword::SurfaceCoords,
        Keyword::Triplanar,
        Keyword::Layers,
        Keyword::Multisampled,
        Keyword::Fog,
        Keyword::LodFade,
        Keyword::Lightmap,
        Keyword::Probes,
        Keyword::ProbeVolume,
    ];

    /// The name used in `#if` lines.
    pub fn name(self) -> &'static str {
        match self {
            Keyword::BaseMap => "BASE_MAP",
            Keyword::NormalMap => "NORMAL_MAP",
            Keyword::MaskMap => "MASK_MAP",
            Keyword::Emission => "EMISSION",
            Keyword::AlphaClip => "ALPHA_CLIP",
            Keyword::VertexColor => "VERTEX_COLOR",
            Keyword::Uv1 => "UV1",
            Keyword::AdditionalLights => "ADDITIONAL_LIGHTS",
            Keyword::Shadows => "SHADOWS",
            Keyword::UnitShadows => "UNIT_SHADOWS",
            Keyword::ThicknessMap => "THICKNESS_MAP",
            Keyword::SurfaceCoords => "SURFACE_COORDS",
            Keyword::Triplanar => "TRIPLANAR",
            Keyword::Layers => "LAYERS",
            Keyword::Multisampled => "MULTISAMPLED",
            Keyword::Fog => "FOG",
            Keyword::LodFade => "LOD_FADE",
            Keyword::Lightmap => "LIGHTMAP",
            Keyword::Probes => "PROBES",
            Keyword::ProbeVolume => "PROBE_VOLUME",
        }
    }

    pub fn from_name(name: &str) -> Option<Keyword> {
        Keyword::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A set of keywords (a bit per [`Keyword`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Keywords(pub u32);

impl Keywords {
    pub const NONE: Keywords = Keywords(0);

    pub fn with(self, k: Keyword) -> Keywords {
        Keywords(self.0 | 1 << k as u32)
    }

    pub fn set(self, k: Keyword, on: bool) -> Keywords {
        if on {
            self.with(k)
        } else {
            Keywords(self.0 & !(1 << k as u32))
        }
    }

    pub fn has(self, k: Keyword) -> bool {
        self.0 & (1 << k as u32) != 0
    }

    /// The keywords of either.
    pub const fn union(self, other: Keywords) -> Keywords {
        Keywords(self.0 | other.0)
    }

    /// Only the keywords in `allowed`.
    pub fn masked(self, allowed: Keywords) -> Keywords {
        Keywords(self.0 & allowed.0)
    }

    pub fn iter(self) -> impl Iterator<Item = Keyword> {
        Keyword::ALL.into_iter().filter(move |k| self.has(*k))
    }

    /// Every subset of `self` (for tests that compile every variant), ascending: the
    /// submasks of the set, walked without visiting the masks outside it.
    pub fn subsets(self) -> impl Iterator<Item = Keywords> {
        let full = self.0;
        let mut next = Some(0u32);
        std::iter::from_fn(move || {
            let s = next?;
            // The next submask above s: set the lowest clear bit of the set, clear below.
            next = (s != full).then(|| (s | !full).wrapping_add(1) & full);
            Some(Keywords(s))
        })
    }
}

impl std::fmt::Display for Keywords {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<_> = self.iter().map(Keyword::name).collect();
        if names.is_empty() {
            f.write_str("(none)")
        } else {
            f.write_str(&names.join(" "))
        }
    }
}

/// The text to compile and, per output line (0-based), the file and 1-based line it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Preprocessed {
    pub text: String,
    pub origin: Vec<(&'static str, u32)>,
}

impl Preprocessed {
    /// Moves a compile error from the preprocessed text to the file and line it came from.
    pub fn locate(&self, mut e: ShaderError) -> ShaderError {
        if let Some(&(file, line)) = e
            .line
            .checked_sub(1)
            .and_then(|l| self.origin.get(l as usize))
        {
            e.file = file.to_string();
            e.line = line;
        }
        e
    }
}

/// A global axis: one value per run (`#if NAME_VALUE` selects lines).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GlobalAxis {
    pub name: &'static str,
    pub values: &'static [&'static str],
}

/// What selects a variant's lines: the material keywords, the global axes the shader declares
/// with their values, and where `#include` finds files.
#[derive(Clone, Copy)]
pub struct VariantCtx<'a> {
    pub keywords: Keywords,
    pub axes: &'a [GlobalAxis],
    /// (axis, value) for this run; an axis not listed takes its first value.
    pub globals: &'a [(&'static str, &'static str)],
    pub includes: &'a dyn Fn(&str) -> Option<(&'static str, &'static str)>,
}

impl VariantCtx<'_> {
    /// The value of `axis` in this variant.
    pub fn value(&self, axis: &GlobalAxis) -> &'static str {
        self.globals
            .iter()
            .find(|(a, _)| *a == axis.name)
            .map(|(_, v)| *v)
            .or_else(|| axis.values.first().copied())
            .unwrap_or("")
    }

    /// Whether `name` (a material keyword or `AXIS_VALUE`) is on; None if it names nothing.
    fn on(&self, name: &str) -> Option<bool> {
        if let Some(k) = Keyword::from_name(name) {
            return Some(self.keywords.has(k));
        }
        for axis in self.axes {
            if let Some(v) = name
                .strip_prefix(axis.name)
                .and_then(|r| r.strip_prefix('_'))
            {
                if axis.values.contains(&v) {
                    return Some(self.value(axis) == v);
                }
            }
        }
        None
    }
}

/// The shared files the engine ships (`shaders/common/`).
pub fn builtin_include(name: &str) -> Option<(&'static str, &'static str)> {
    match name {
        "common/scene.wgsl" => Some((
            "shaders/common/scene.wgsl",
            include_str!("../../../shaders/common/scene.wgsl"),
        )),
        "common/lighting.wgsl" => Some((
            "shaders/common/lighting.wgsl",
            include_str!("../../../shaders/common/lighting.wgsl"),
        )),
        "common/forward.wgsl" => Some((
            "shaders/common/forward.wgsl",
            include_str!("../../../shaders/common/forward.wgsl"),
        )),
        "common/fog_pieces.wgsl" => Some((
            "shaders/common/fog_pieces.wgsl",
            include_str!("../../../shaders/common/fog_pieces.wgsl"),
        )),
        "common/fog_math.wgsl" => Some((
            "shaders/common/fog_math.wgsl",
            include_str!("../../../shaders/common/fog_math.wgsl"),
        )),
        "common/triplanar.wgsl" => Some((
            "shaders/common/triplanar.wgsl",
            include_str!("../../../shaders/common/triplanar.wgsl"),
        )),
        "common/shadows.wgsl" => Some((
            "shaders/common/shadows.wgsl",
            include_str!("../../../shaders/common/shadows.wgsl"),
        )),
        "common/fullscreen.wgsl" => Some((
            "shaders/common/fullscreen.wgsl",
            include_str!("../../../shaders/common/fullscreen.wgsl"),
        )),
        "common/sky.wgsl" => Some((
            "shaders/common/sky.wgsl",
            include_str!("../../../shaders/common/sky.wgsl"),
        )),
        "post_fx/color.wgsl" => Some((
            "shaders/post_fx/color.wgsl",
            include_str!("../../../shaders/post_fx/color.wgsl"),
        )),
        "post_fx/fog_common.wgsl" => Some((
            "shaders/post_fx/fog_common.wgsl",
            include_str!("../../../shaders/post_fx/fog_common.wgsl"),
        )),
        "post_fx/bloom_common.wgsl" => Some((
            "shaders/post_fx/bloom_common.wgsl",
            include_str!("../../../shaders/post_fx/bloom_common.wgsl"),
        )),
        _ => None,
    }
}

fn plain(keywords: Keywords) -> VariantCtx<'static> {
    VariantCtx {
        keywords,
        axes: &[],
        globals: &[],
        includes: &builtin_include,
    }
}

/// Preprocesses and compiles `source` (named `file`) for `keywords` with the built-in
/// includes and no global axes, errors located in the real file.
pub fn compile_variant(
    file: &'static str,
    source: &str,
    keywords: Keywords,
) -> Result<CompiledShader, ShaderError> {
    compile_in(file, source, &plain(keywords))
}

/// Preprocesses and compiles `source` in `ctx`, errors located in the real file (the shader's
/// or an included one).
pub fn compile_in(
    file: &'static str,
    source: &str,
    ctx: &VariantCtx<'_>,
) -> Result<CompiledShader, ShaderError> {
    let pre = preprocess_in(file, source, ctx)?;
    compile(file, &pre.text).map_err(|e| pre.locate(e))
}

/// [`preprocess_with_origin`] without the line map.
pub fn preprocess(
    file: &'static str,
    source: &str,
    keywords: Keywords,
) -> Result<String, ShaderError> {
    preprocess_with_origin(file, source, keywords).map(|p| p.text)
}

/// [`preprocess_in`] with the built-in includes and no global axes.
pub fn preprocess_with_origin(
    file: &'static str,
    source: &str,
    keywords: Keywords,
) -> Result<Preprocessed, ShaderError> {
    preprocess_in(file, source, &plain(keywords))
}

/// Keeps the lines of `source` that `ctx` selects. Directives: `#if NAME`, `#ifnot NAME`
/// (`NAME` a material keyword or `AXIS_VALUE` of a declared global axis; `A|B|...`: any of
/// them), `#include "file"`, `#else`, `#endif` (nestable, alone on their line after optional
/// spaces). An unknown name, an unmatched `#else`/`#endif` or an unclosed `#if` is an error
/// at its line.
pub fn preprocess_in(
    file: &'static str,
    source: &str,
    ctx: &VariantCtx<'_>,
) -> Result<Preprocessed, ShaderError> {
    let mut out = Preprocessed {
        text: String::with_capacity(source.len()),
        origin: Vec::new(),
    };
    expand(file, source, ctx, &mut out, 0)?;
    Ok(out)
}

fn expand(
    file: &'static str,
    source: &str,
    ctx: &VariantCtx<'_>,
    out: &mut Preprocessed,
    depth: u32,
) -> Result<(), ShaderError> {
    let err = |line: usize, message: String| ShaderError {
        file: file.to_string(),
        line: line as u32 + 1,
        column: 1,
        message,
    };
    // Stack of (this branch is kept, the enclosing region is kept, opening line).
    let mut stack: Vec<(bool, bool, usize)> = Vec::new();
    let mut live = true;
    for (i, line) in source.lines().enumerate() {
        let t = line.trim_start();
        let mut words = t.split_whitespace();
        let directive = words.next().filter(|w| w.starts_with('#'));
        match directive {
            Some(d @ ("#if" | "#ifnot")) => {
                let name = words
                    .next()
                    .ok_or_else(|| err(i, format!("{d} without a keyword")))?;
                // `A|B`: any of them.
                let mut any = false;
                for n in name.split('|') {
                    any |= ctx
                        .on(n)
                        .ok_or_else(|| err(i, format!("unknown keyword {n:?}")))?;
                }
                let on = any == (d == "#if");
                stack.push((on, live, i));
                live = live && on;
            }
            Some("#else") => {
                let top = stack
                    .last_mut()
                    .ok_or_else(|| err(i, "#else without #if".into()))?;
                top.0 = !top.0;
                live = top.1 && top.0;
            }
            Some("#endif") => {
                let (_, outer, _) = stack
                    .pop()
                    .ok_or_else(|| err(i, "#endif without #if".into()))?;
                live = outer;
            }
            Some("#include") => {
                if live {
                    let name = words
                        .next()
                        .map(|w| w.trim_matches('"'))
                        .ok_or_else(|| err(i, "#include without a file".into()))?;
                    let (inc_file, inc_source) = (ctx.includes)(name)
                        .ok_or_else(|| err(i, format!("no shader include named {name:?}")))?;
                    if depth >= 4 {
                        return Err(err(i, "#include nested more than 4 deep".into()));
                    }
                    expand(inc_file, inc_source, ctx, out, depth + 1)?;
                    continue;
                }
            }
            Some(other) => return Err(err(i, format!("unknown directive {other}"))),
            None => {
                if live {
                    out.text.push_str(line);
                }
            }
        }
        out.text.push('\n');
        out.origin.push((file, i as u32 + 1));
    }
    if let Some(&(_, _, open)) = stack.last() {
        return Err(err(open, "#if without #endif".into()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preprocess_keeps_the_selected_lines_and_the_line_numbers() {
        let src = "a\n#if BASE_MAP\nb\n#if EMISSION\nc\n#else\nd\n#endif\n#else\ne\n#endif\n#ifnot UV1\nf\n#endif\ng";
        let none = preprocess("t", src, Keywords::NONE).unwrap();
        let lines: Vec<_> = none.lines().collect();
        assert_eq!(lines.len(), 15);
        assert_eq!(
            lines
                .iter()
                .copied()
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>(),
            ["a", "e", "f", "g"]
        );
        let base = preprocess("t", src, Keywords::NONE.with(Keyword::BaseMap)).unwrap();
        assert_eq!(base.lines().nth(6), Some("d"));
        assert_eq!(
            base.lines().filter(|l| !l.is_empty()).collect::<Vec<_>>(),
            ["a", "b", "d", "f", "g"]
        );
        let both = Keywords::NONE
            .with(Keyword::BaseMap)
            .with(Keyword::Emission)
            .with(Keyword::Uv1);
        let both = preprocess("t", src, both).unwrap();
        assert_eq!(
            both.lines().filter(|l| !l.is_empty()).collect::<Vec<_>>(),
            ["a", "b", "c", "g"]
        );
    }

    #[test]
    fn preprocess_errors_name_the_line() {
        let e = preprocess("x.wgsl", "a\n#if NOPE\n#endif", Keywords::NONE).unwrap_err();
        assert_eq!((e.line, e.file.as_str()), (2, "x.wgsl"));
        let e = preprocess("x.wgsl", "a\nb\n#endif", Keywords::NONE).unwrap_err();
        assert_eq!(e.line, 3);
        let e = preprocess("x.wgsl", "#if UV1\na", Keywords::NONE).unwrap_err();
        assert_eq!(e.line, 1, "{e}");
        let e = preprocess("x.wgsl", "#include foo", Keywords::NONE).unwrap_err();
        assert_eq!(e.line, 1);
        let e = preprocess("x.wgsl", "\n#if UV1|NOPE\n#endif", Keywords::NONE).unwrap_err();
        assert_eq!(e.line, 2);
        let any = "#if UV1|EMISSION\nx\n#endif";
        let on = preprocess("x", any, Keywords::NONE.with(Keyword::Emission)).unwrap();
        assert_eq!(on.trim(), "x");
        let off = preprocess("x", any, Keywords::NONE.with(Keyword::BaseMap)).unwrap();
        assert_eq!(off.trim(), "");
    }

    #[test]
    fn includes_expand_and_errors_point_into_the_included_file() {
        let src = "// a\n#include \"common/scene.wgsl\"\nfn f() -> f32 {\n  return 1.0 +;\n}";
        let pre = preprocess_with_origin("t.wgsl", src, Keywords::NONE).unwrap();
        let inc = builtin_include("common/scene.wgsl").unwrap().1;
        assert!(pre.text.contains("struct FrameData"));
        // scene.wgsl includes fog_math.wgsl and fog_pieces.wgsl in place of two #include lines.
        let pieces = builtin_include("common/fog_pieces.wgsl").unwrap().1;
        let math = builtin_include("common/fog_math.wgsl").unwrap().1;
        assert_eq!(
            pre.origin.len(),
            1 + inc.lines().count() - 2 + math.lines().count() + pieces.lines().count() + 3
        );
        assert_eq!(pre.origin[0], ("t.wgsl", 1));
        assert_eq!(pre.origin[1], ("shaders/common/scene.wgsl", 1));
        // The error on t.wgsl's line 4 is reported there, not at its place in the expansion.
        let e = compile_variant("t.wgsl", src, Keywords::NONE).unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("t.wgsl", 4), "{e}");
        // An error inside the included file names it.
        let e = compile_variant(
            "t.wgsl",
            "#include \"common/scene.wgsl\"\nfn g() -> u32 { return frame; }",
            Keywords::NONE,
        )
        .unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("t.wgsl", 2), "{e}");
        let e = preprocess("t.wgsl", "#include \"nope.wgsl\"", Keywords::NONE).unwrap_err();
        assert_eq!(e.line, 1);
        // Inside a disabled block an include is skipped, unknown or not.
        preprocess(
            "t.wgsl",
            "#if UV1\n#include \"nope.wgsl\"\n#endif",
            Keywords::NONE,
        )
        .unwrap();
    }

    #[test]
    fn a_compile_error_inside_a_variant_points_into_the_file() {
        // Line 3 is only compiled with EMISSION; its error must say line 3.
        let src = "fn f() -> f32 {\n#if EMISSION\n  return 1.0 +;\n#else\n  return 1.0;\n#endif\n}";
        let text = preprocess("v.wgsl", src, Keywords::NONE.with(Keyword::Emission)).unwrap();
        let e = compile("v.wgsl", &text).unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        let text = preprocess("v.wgsl", src, Keywords::NONE).unwrap();
        compile("v.wgsl", &text).unwrap();
    }

    #[test]
    fn subsets_enumerate_every_combination() {
        let k = Keywords::NONE.with(Keyword::BaseMap).with(Keyword::Uv1);
        let s: Vec<_> = k.subsets().collect();
        assert_eq!(s.len(), 4);
        assert!(s.iter().all(|x| x.masked(k) == *x));
        assert_eq!(Keywords(0x7f).subsets().count(), 128);
        // Sparse and high bits: only the set's own combinations, ascending.
        let sparse: Vec<u32> = Keywords(1 << 16 | 1 << 3).subsets().map(|k| k.0).collect();
        assert_eq!(sparse, [0, 1 << 3, 1 << 16, 1 << 16 | 1 << 3]);
        assert_eq!(Keywords(u32::MAX >> 15).subsets().count(), 1 << 17);
    }
}

#[cfg(test)]
mod global_axis_tests {
    use super::*;

    const PCF: GlobalAxis = GlobalAxis {
        name: "PCF",
        values: &["1", "3", "5"],
    };

    #[test]
    fn global_axes_select_one_value_and_unknown_values_are_errors() {
        let src =
            "#if PCF_1\none\n#endif\n#if PCF_3|PCF_5\nwide\n#endif\n#if BASE_MAP\nbase\n#endif";
        let lines = |globals: &[(&'static str, &'static str)], k: Keywords| {
            let ctx = VariantCtx {
                keywords: k,
                axes: &[PCF],
                globals,
                includes: &builtin_include,
            };
            preprocess_in("t", src, &ctx)
                .unwrap()
                .text
                .lines()
                .filter(|l| !l.is_empty())
                .map(str::to_string)
                .collect::<Vec<_>>()
        };
        // Not listed: the first value.
        assert_eq!(lines(&[], Keywords::NONE), ["one"]);
        assert_eq!(lines(&[("PCF", "5")], Keywords::NONE), ["wide"]);
        assert_eq!(
            lines(&[("PCF", "3")], Keywords::NONE.with(Keyword::BaseMap)),
            ["wide", "base"]
        );
        // A value the axis does not have, or an axis the shader does not declare.
        let ctx = VariantCtx {
            keywords: Keywords::NONE,
            axes: &[PCF],
            globals: &[],
            includes: &builtin_include,
        };
        let e = preprocess_in("t", "\n#if PCF_7\n#endif", &ctx).unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        let e = preprocess_in("t", "#if CASCADES_4\n#endif", &ctx).unwrap_err();
        assert_eq!(e.line, 1, "{e}");
    }
}
