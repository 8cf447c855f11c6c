//! Every shader and every variant the engine can request compiles, passes naga's validator and,
//! when `spirv-val` is installed (CI installs spirv-tools), the SPIR-V validator for Vulkan 1.3.

use engine_render::material::library::{builtin, ShaderLibrary};
use engine_render::material::Keywords;
use engine_render::profile::PROFILES;

fn spirv_val() -> Option<std::path::PathBuf> {
    let ok = std::process::Command::new("spirv-val")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then(|| "spirv-val".into())
}

#[test]
fn every_variant_of_every_shader_compiles_and_validates() {
    let val = spirv_val();
    // CI (CI=true) installs spirv-tools: there a missing spirv-val is a failure, not a skip.
    if std::env::var_os("CI_REQUIRE_SPIRV_VAL").is_some()
        || std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false")
    {
        assert!(val.is_some(), "spirv-val is required here");
    }
    let dir = std::env::temp_dir().join(format!("alone-spirv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Every requestable variant: the subsets of each shader's material keywords, in each
    // shipped profile's configuration (global axes take one value per run, so the count grows
    // with the number of global values, not as 2^n).
    let mut configs: Vec<Vec<(&'static str, &'static str)>> = Vec::new();
    for p in PROFILES {
        let g = p.config().globals().unwrap();
        if !configs.contains(&g) {
            configs.push(g);
        }
    }
    // Split over the machine's cores (each thread its own library): naga and spirv-val are
    // the whole cost.
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let (mut count, mut compiles, mut spirv_validated) = (0, 0, 0);
    for globals in configs {
        // (Kinds sharing a file, like Triplanar and TriplanarNormal, share variants: each
        // (file, keywords) once.)
        let mut seen = std::collections::HashSet::new();
        let jobs: Vec<_> = builtin::ALL
            .iter()
            .flat_map(|shader| {
                let all: Vec<Keywords> = ShaderLibrary::requestable(shader).collect();
                let set: std::collections::HashSet<Keywords> = all.iter().copied().collect();
                all.into_iter()
                    .map(move |k| (*shader, k, spirv_checked(shader, &set, k)))
            })
            .filter(|(shader, k, _)| seen.insert((shader.file, *k)))
            .collect();
        let chunk = jobs.len().div_ceil(threads);
        let done: Vec<(usize, u32, usize)> = std::thread::scope(|scope| {
            let handles: Vec<_> = jobs
                .chunks(chunk)
                .enumerate()
                .map(|(t, part)| {
                    let (globals, val, dir) = (globals.clone(), val.clone(), dir.clone());
                    scope.spawn(move || {
                        let mut lib = ShaderLibrary::new(globals);
                        let mut validated = 0usize;
                        for (shader, k, check) in part {
                            let name = shader.file;
                            let compiled = lib
                                .get(shader, *k)
                                .unwrap_or_else(|e| panic!("{name} [{k}]: {e}"));
                            let stages: Vec<_> =
                                compiled.entry_points.iter().map(|e| e.1.as_str()).collect();
                            assert!(
                                stages.contains(&"vs_main") && stages.contains(&"fs_main"),
                                "{name} [{k}]: {stages:?}"
                            );
                            if let Some(val) = val.as_ref().filter(|_| *check) {
                                validated += 1;
                                let path = dir.join(format!("{t}.spv"));
                                let bytes: Vec<u8> = compiled
                                    .spirv
                                    .iter()
                                    .flat_map(|w| w.to_le_bytes())
                                    .collect();
                                std::fs::write(&path, bytes).unwrap();
                                let out = std::process::Command::new(val)
                                    .args(["--target-env", "vulkan1.3"])
                                    .arg(&path)
                                    .output()
                                    .unwrap();
                                assert!(
                                    out.status.success(),
                                    "{name} [{k}]: {}",
                                    String::from_utf8_lossy(&out.stderr)
                                );
                            }
                        }
                        (part.len(), lib.compiles(), validated)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (n, c, v) in done {
            count += n;
            compiles += c;
            spirv_validated += v;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    // Lit 2^11 - 2^9 (its surface's ten keywords and FOG, never FOG with ALPHA_CLIP), Ice
    // 2^12 - 2^10 (and the thickness map), EmissionGradient 2^10 (Lit's surface, its
    // SURFACE_COORDS always on), Unlit 2^5 - 2^3, shadow caster 2^4, error, sky, final, gizmo,
    // equirectangular sky, GeneratorEnergy, fog and fog with volumes (2 each: MULTISAMPLED),
    // triplanar.wgsl 2^8 (Triplanar's 2^7 are TriplanarNormal's without the normal map),
    // triplanar_vegetation 2^9 (the projection always on), triplanar_environment 2^9 - 2^7
    // (LAYERS only with VERTEX_COLOR: its layers are painted by the colours); in two
    // configurations (pc and switch differ in the shadow filter, SHADOW_PCF).
    // Each of those with and without LOD_FADE (LOD cross-fades), but for the nine shaders
    // without it (error, sky, final, gizmo, equirectangular sky, fog and fog with volumes);
    // Lit and the three triplanar kinds each also with LIGHTMAP or PROBES (baked light: one
    // or the other, never both), Lit also with PROBES and PROBE_VOLUME.
    assert_eq!(
        count,
        2 * (2 * (4 * 1536 + 3072 + 1024 + 24 + 16 + 1 + 3 * 256 + 3 * 512 + 3 * 384) + 9)
    );
    assert_eq!(compiles as usize, count);
    println!("{count} variants compiled and validated by naga, {spirv_validated} by spirv-val");
    if val.is_some() {
        // At least every variant without the keywords checked on a subset (over a quarter).
        assert!(spirv_validated > count / 4, "{spirv_validated}");
    }
}

/// Whether `spirv-val` checks variant `k` of `shader` too (naga validates every one). All
/// variants without LOD_FADE, LIGHTMAP, PROBES and PROBE_VOLUME; with one of them (PROBES and
/// PROBE_VOLUME count as one block: the volume only changes how the SH is loaded), those whose other keywords
/// are at most one, or a largest requestable set (no requestable variant adds a keyword to it):
/// LOD_FADE's block (a flat varying at location 15 and a discard at the top of the fragment
/// stage), LIGHTMAP's (TEXCOORD_1 at location 3, a varying at 16, bindings 14-15 and one term
/// of the ambient) and PROBES' (a flat varying at 17, set 0 binding 3 and where the SH is read)
/// touch no other keyword's lines, so their collisions would show with the most varyings and
/// bindings present, and on their own. This halves the test's time (spirv-val
/// is three quarters of it).
fn spirv_checked(
    shader: &engine_render::material::ShaderDesc,
    requestable: &std::collections::HashSet<Keywords>,
    k: Keywords,
) -> bool {
    use engine_render::material::variant::Keyword;
    let apart = Keywords::NONE
        .with(Keyword::LodFade)
        .with(Keyword::Lightmap)
        .with(Keyword::Probes)
        .with(Keyword::ProbeVolume);
    if k.0 & apart.0 == 0 {
        return true;
    }
    let optional = Keywords(shader.keywords.0 & !shader.always.0);
    let others = Keywords(k.0 & optional.0 & !apart.0);
    others.iter().count() <= 1
        || !optional
            .iter()
            .any(|j| !k.has(j) && requestable.contains(&k.with(j)))
}

#[test]
fn a_broken_shader_reports_its_file_line_and_column() {
    use engine_render::material::variant::{
        builtin_include, compile_in, Keyword, Keywords, VariantCtx,
    };
    // Lit's surface (common/forward.wgsl, which lit.wgsl includes) with a typo injected on a
    // known line of a variant-only block, served through the include table.
    let src = builtin_include("common/forward.wgsl").unwrap().1;
    let line = src
        .lines()
        .position(|l| l.contains("emission = m.emission.rgb;"))
        .unwrap();
    let broken: String = src
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == line {
                "    emission = m.emision.rgb;\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let broken: &'static str = Box::leak(broken.into_boxed_str());
    let includes = |name: &str| {
        if name == "common/forward.wgsl" {
            Some(("shaders/common/forward.wgsl", broken))
        } else {
            builtin_include(name)
        }
    };
    let ctx = |keywords| VariantCtx {
        keywords,
        axes: builtin::LIT.axes,
        globals: &[],
        includes: &includes,
    };
    // The include sits above that line in lit.wgsl: the error is still reported at the
    // included file's own line.
    let k = Keywords::NONE
        .with(Keyword::Emission)
        .with(Keyword::Shadows);
    let e = compile_in(builtin::LIT.file, builtin::LIT.source, &ctx(k)).unwrap_err();
    assert_eq!(e.line as usize, line + 1, "{e}");
    assert!(e.column > 0);
    assert!(
        e.to_string().starts_with("shaders/common/forward.wgsl:"),
        "{e}"
    );
    // Without EMISSION the broken line is not compiled at all.
    compile_in(builtin::LIT.file, builtin::LIT.source, &ctx(Keywords::NONE)).unwrap();
}

#[test]
fn every_shadow_filter_width_compiles() {
    // The shipped profiles use 5 (pc) and 3 (switch); a profile may pick 2 or 7.
    use engine_render::material::variant::{Keyword, Keywords};
    for pcf in ["2", "3", "5", "7"] {
        let mut lib = ShaderLibrary::new(vec![("SHADOW_PCF", pcf)]);
        for k in [Keywords::NONE.with(Keyword::Shadows), builtin::LIT.keywords] {
            lib.get(&builtin::LIT, k)
                .unwrap_or_else(|e| panic!("SHADOW_PCF {pcf} [{k}]: {e}"));
        }
    }
}
