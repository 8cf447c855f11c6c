//! Every uniform, storage and push-constant struct the renderer writes is one `#[repr(C)]` Rust
//! type; here each is checked against naga's reflection of the WGSL struct it feeds — size and
//! every member's offset — so the two cannot drift apart (the foundation once documented
//! 176 bytes for a 160-byte material block).

use std::mem::{offset_of, size_of};

use engine_render::frame::view::{DrawData, FrameData, SkyPush};
use engine_render::material::library::builtin;
use engine_render::material::variant::{preprocess, Keywords};
use engine_render::material::MaterialData;
use engine_render::post_fx::{
    BakeLinearPush, BakePush, BloomPush, FinalLutPush, FinalPush, FxaaPush,
};

/// (span, [(member name, offset)]) of the WGSL struct `name` in `source` (after includes).
fn reflect(file: &'static str, source: &str, name: &str) -> (u32, Vec<(String, u32)>) {
    reflect_with(file, source, name, Keywords::NONE)
}

fn reflect_with(
    file: &'static str,
    source: &str,
    name: &str,
    keywords: Keywords,
) -> (u32, Vec<(String, u32)>) {
    let text = preprocess(file, source, keywords).unwrap();
    let module = naga::front::wgsl::parse_str(&text).unwrap();
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in {file}"));
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            *span,
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        ),
        other => panic!("{name} is {other:?}"),
    }
}

fn check(file: &'static str, source: &str, wgsl: &str, size: usize, offsets: &[(&str, usize)]) {
    let (span, members) = reflect(file, source, wgsl);
    assert_eq!(
        span as usize, size,
        "{wgsl}: WGSL {span} bytes, Rust {size}"
    );
    assert_eq!(
        members.len(),
        offsets.len(),
        "{wgsl}: WGSL members {members:?}"
    );
    for ((name, offset), (rust_name, rust_offset)) in members.iter().zip(offsets) {
        assert_eq!(name, rust_name, "{wgsl}: member order");
        assert_eq!(*offset as usize, *rust_offset, "{wgsl}.{name}");
    }
}

const SCENE: &str = "#include \"common/scene.wgsl\"\n";

#[test]
fn frame_constants_match_the_wgsl_struct() {
    check(
        "scene",
        SCENE,
        "FrameData",
        size_of::<FrameData>(),
        &[
            ("view_proj", offset_of!(FrameData, view_proj)),
            ("camera_pos", offset_of!(FrameData, camera_pos)),
            ("to_light", offset_of!(FrameData, to_light)),
            ("light", offset_of!(FrameData, light)),
            ("sh", offset_of!(FrameData, sh)),
            ("more_suns", offset_of!(FrameData, more_suns)),
            ("more_sun_count", offset_of!(FrameData, more_sun_count)),
            ("exposure", offset_of!(FrameData, exposure)),
            ("fog_color", offset_of!(FrameData, fog_color)),
            ("fog_distance", offset_of!(FrameData, fog_distance)),
            ("fog_height", offset_of!(FrameData, fog_height)),
            ("fog_volumes", offset_of!(FrameData, fog_volumes)),
        ],
    );
    assert_eq!(size_of::<FrameData>(), 960);
}

#[test]
fn draw_records_match_the_wgsl_struct() {
    check(
        "scene",
        SCENE,
        "DrawData",
        size_of::<DrawData>(),
        &[
            ("world", offset_of!(DrawData, world)),
            ("n0", offset_of!(DrawData, n0)),
            ("n1", offset_of!(DrawData, n1)),
            ("n2", offset_of!(DrawData, n2)),
            ("material", offset_of!(DrawData, material)),
        ],
    );
}

#[test]
fn the_material_block_matches_the_wgsl_struct() {
    check(
        "scene",
        SCENE,
        "MaterialData",
        size_of::<MaterialData>(),
        &[
            ("base_color", offset_of!(MaterialData, base_color)),
            ("emission", offset_of!(MaterialData, emission)),
            ("params", offset_of!(MaterialData, params)),
            ("uv_base0", offset_of!(MaterialData, uv_base0)),
            ("uv_base1", offset_of!(MaterialData, uv_base1)),
            ("uv_normal0", offset_of!(MaterialData, uv_normal0)),
            ("uv_normal1", offset_of!(MaterialData, uv_normal1)),
            ("uv_mask0", offset_of!(MaterialData, uv_mask0)),
            ("uv_mask1", offset_of!(MaterialData, uv_mask1)),
            ("uv_thickness0", offset_of!(MaterialData, uv_thickness0)),
            ("uv_thickness1", offset_of!(MaterialData, uv_thickness1)),
            ("sets", offset_of!(MaterialData, sets)),
            ("extra", offset_of!(MaterialData, extra)),
        ],
    );
    assert_eq!(size_of::<MaterialData>(), 320);
}

#[test]
fn push_constants_match_the_wgsl_structs() {
    let sky = [
        ("inv_view_proj", offset_of!(SkyPush, inv_view_proj)),
        ("zenith", offset_of!(SkyPush, zenith)),
        ("horizon", offset_of!(SkyPush, horizon)),
        ("ground", offset_of!(SkyPush, ground)),
    ];
    for s in [builtin::SKY, builtin::SKY_EQUIRECT, builtin::SKY_BACKDROP] {
        check(s.file, s.source, "Sky", size_of::<SkyPush>(), &sky);
    }
    check(
        builtin::FINAL.file,
        builtin::FINAL.source,
        "Final",
        size_of::<FinalPush>(),
        &[
            ("exposure", offset_of!(FinalPush, exposure)),
            ("encode", offset_of!(FinalPush, encode)),
        ],
    );
    check(
        builtin::FINAL_LUT.file,
        builtin::FINAL_LUT.source,
        "FinalLut",
        size_of::<FinalLutPush>(),
        &[
            ("exposure", offset_of!(FinalLutPush, exposure)),
            ("encode", offset_of!(FinalLutPush, encode)),
            ("size", offset_of!(FinalLutPush, size)),
            ("pad", offset_of!(FinalLutPush, pad)),
        ],
    );
    check(
        builtin::LUT_BAKE_LINEAR.file,
        builtin::LUT_BAKE_LINEAR.source,
        "BakeLinear",
        size_of::<BakeLinearPush>(),
        &[
            ("wb0", offset_of!(BakeLinearPush, wb)),
            ("wb1", offset_of!(BakeLinearPush, wb) + 16),
            ("wb2", offset_of!(BakeLinearPush, wb) + 32),
            (
                "filter_contrast",
                offset_of!(BakeLinearPush, filter_contrast),
            ),
            ("split_shadows", offset_of!(BakeLinearPush, split_shadows)),
            (
                "split_highlights",
                offset_of!(BakeLinearPush, split_highlights),
            ),
        ],
    );
    check(
        builtin::LUT_BAKE.file,
        builtin::LUT_BAKE.source,
        "Bake",
        size_of::<BakePush>(),
        &[
            ("mix0", offset_of!(BakePush, mix)),
            ("mix1", offset_of!(BakePush, mix) + 16),
            ("mix2", offset_of!(BakePush, mix) + 32),
            ("shadows", offset_of!(BakePush, shadows)),
            ("midtones", offset_of!(BakePush, midtones)),
            ("highlights", offset_of!(BakePush, highlights)),
            ("misc", offset_of!(BakePush, misc)),
        ],
    );
    let bloom = [
        ("threshold", offset_of!(BloomPush, threshold)),
        ("mode", offset_of!(BloomPush, mode)),
        ("extra", offset_of!(BloomPush, extra)),
    ];
    for s in [
        builtin::BLOOM_PREFILTER,
        builtin::BLOOM_DOWN,
        builtin::BLOOM_BLUR,
        builtin::BLOOM_UP,
        builtin::BLOOM_COMBINE,
    ] {
        check(
            s.file,
            s.source,
            "BloomParams",
            size_of::<BloomPush>(),
            &bloom,
        );
    }
    check(
        builtin::FXAA.file,
        builtin::FXAA.source,
        "Fxaa",
        size_of::<FxaaPush>(),
        &[
            ("inv_size", offset_of!(FxaaPush, inv_size)),
            ("steps", offset_of!(FxaaPush, steps)),
            ("linear", offset_of!(FxaaPush, linear)),
        ],
    );
    // Within lavapipe's 128 bytes of push constants.
    assert!(size_of::<SkyPush>() <= 128);
    assert!(size_of::<BakeLinearPush>() <= 128 && size_of::<BakePush>() <= 128);
}

#[test]
fn the_check_catches_a_drifted_struct() {
    // A WGSL struct with a member the Rust side lacks, and one with a padded member: both
    // must be told apart from the real layout.
    let drifted = "struct FrameData { view_proj: mat4x4<f32>, camera_pos: vec4<f32>, extra: vec4<f32>, to_light: vec4<f32>, light: vec4<f32>, sh: array<vec4<f32>, 9>, };\nvar<private> f: FrameData;";
    let (span, members) = reflect("drift", drifted, "FrameData");
    assert_ne!(span as usize, size_of::<FrameData>());
    let to_light = members.iter().find(|m| m.0 == "to_light").unwrap().1;
    assert_eq!(to_light, 96);
    assert_ne!(to_light as usize, offset_of!(FrameData, to_light));
    let padded = "struct Final { exposure: f32, encode: vec2<f32>, };\nvar<private> f: Final;";
    let (span, members) = reflect("pad", padded, "Final");
    // vec2 aligns to 8: encode moves to offset 8 and the struct to 16 bytes.
    assert_eq!((span, members[1].1), (16, 8));
    assert_ne!(span as usize, size_of::<FinalPush>());
}

#[test]
fn the_light_record_matches_the_wgsl_struct() {
    use engine_render::lighting::punctual::LightData;
    use engine_render::material::variant::Keyword;
    let (span, members) = reflect_with(
        "shaders/lit.wgsl",
        engine_render::material::library::builtin::LIT.source,
        "LightData",
        Keywords::NONE.with(Keyword::AdditionalLights),
    );
    assert_eq!(span as usize, size_of::<LightData>());
    let want = [
        ("position", offset_of!(LightData, position)),
        ("color", offset_of!(LightData, color)),
        ("direction", offset_of!(LightData, direction)),
        ("spot", offset_of!(LightData, spot)),
    ];
    assert_eq!(
        members,
        want.iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect::<Vec<_>>()
    );
}

#[test]
fn the_shadow_structs_match_the_wgsl_structs() {
    use engine_render::frame::shadows_gpu::{CasterPush, ShadowData};
    use engine_render::material::variant::Keyword;
    use engine_render::material::variant::{builtin_include, preprocess_in, VariantCtx};
    let ctx = VariantCtx {
        keywords: Keywords::NONE.with(Keyword::Shadows),
        axes: builtin::LIT.axes,
        globals: &[],
        includes: &builtin_include,
    };
    let text = preprocess_in("shaders/lit.wgsl", builtin::LIT.source, &ctx)
        .unwrap()
        .text;
    let (span, members) = reflect_with("shaders/lit.wgsl", &text, "ShadowData", Keywords::NONE);
    assert_eq!(span as usize, size_of::<ShadowData>());
    let want = [
        (
            "cascade_view_proj",
            offset_of!(ShadowData, cascade_view_proj),
        ),
        ("cascade_sphere", offset_of!(ShadowData, cascade_sphere)),
        ("cascade_tile", offset_of!(ShadowData, cascade_tile)),
        ("suns", offset_of!(ShadowData, suns)),
        ("strength", offset_of!(ShadowData, strength)),
        ("atlas", offset_of!(ShadowData, atlas)),
        ("view", offset_of!(ShadowData, view)),
        ("origin", offset_of!(ShadowData, origin)),
        ("mode", offset_of!(ShadowData, mode)),
        ("unit_view_proj", offset_of!(ShadowData, unit_view_proj)),
        ("units", offset_of!(ShadowData, units)),
    ];
    assert_eq!(
        members,
        want.iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect::<Vec<_>>()
    );
    check(
        "shaders/shadow_caster.wgsl",
        builtin::SHADOW_CASTER.source,
        "Caster",
        size_of::<CasterPush>(),
        &[
            ("view_proj", offset_of!(CasterPush, view_proj)),
            ("light", offset_of!(CasterPush, light)),
            ("bias", offset_of!(CasterPush, bias)),
        ],
    );
}

#[test]
fn fog_blocks_match_the_wgsl_structs() {
    use engine_render::post_fx::fog::{FogPush, FogVolumeData, FogVolumesData, VOLUMES_SHADER};
    let fog = [
        ("inv_view_proj", offset_of!(FogPush, inv_view_proj)),
        ("camera", offset_of!(FogPush, camera)),
        ("color", offset_of!(FogPush, color)),
        ("distance", offset_of!(FogPush, distance)),
        ("height", offset_of!(FogPush, height)),
    ];
    let (file, source) = (VOLUMES_SHADER.file, VOLUMES_SHADER.source);
    check(file, source, "Fog", size_of::<FogPush>(), &fog);
    assert!(size_of::<FogPush>() <= 128);
    check(
        file,
        source,
        "FogVolume",
        size_of::<FogVolumeData>(),
        &[
            ("rows", offset_of!(FogVolumeData, rows)),
            ("kind", offset_of!(FogVolumeData, kind)),
        ],
    );
    check(
        file,
        source,
        "FogVolumes",
        size_of::<FogVolumesData>(),
        &[
            ("count", offset_of!(FogVolumesData, count)),
            ("list", offset_of!(FogVolumesData, list)),
        ],
    );
}
