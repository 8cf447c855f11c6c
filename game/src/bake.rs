//! `game bake`: lightmaps for every scene of a glTF file (docs/baking.md).
//!
//! Per scene: the bake scene from the file (static geometry, materials, lights by their
//! `extras.mode`), lightmap UVs (the file's TEXCOORD_1 where a primitive has it, generated at
//! `--density` texels per metre elsewhere, or the scene's `extras.lightmap_density`), every
//! texel's irradiance with `--samples` paths plus the exact direct light of baked lights,
//! dilated into the charts' padding, written as
//! 32-bit float OpenEXR beside the file (or in `--out`) with `<stem>.bake.json`, which the
//! level's loaders read (`game render`, `game view`). A scene whose inputs did not change
//! since the last bake (same hash, atlas still there) is skipped unless `--force`. Progress
//! goes to standard error about twice a second, with an estimate of the time left.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use engine_bake::baked::{self, BakeFile, BakedScene};
use engine_bake::lightmap::{bake_with, Quality};
use engine_bake::scene::SceneOptions;
use engine_bake::TraceSettings;
use engine_core::math::Vec3;

pub struct Options {
    pub out: Option<PathBuf>,
    pub density: f32,
    pub samples: u32,
    pub seed: u64,
    /// Display-relative sky radiance (None: the renderer's ambient term).
    pub sky: Option<[f32; 3]>,
    /// Bake every scene even when its inputs did not change.
    pub force: bool,
    /// Metres between light probes (0: no probes).
    pub probe_spacing: f32,
    /// Directions traced per probe.
    pub probe_samples: u32,
    /// Keep the lightmap's Monte Carlo noise (no bilateral filter).
    pub no_denoise: bool,
}

/// The most probes a scene's grid holds (the spacing grows beyond it).
pub const MAX_PROBES: u64 = 32_768;

/// Padding round each chart, texels (bilinear filtering reads one beyond; one more keeps a
/// halved atlas, switch's, clear of its neighbours).
pub const PADDING: u32 = 2;
/// The largest atlas side.
pub const MAX_ATLAS: u32 = 4096;

/// What a run did: the atlases written and the scenes skipped as unchanged.
pub struct Outcome {
    pub written: Vec<PathBuf>,
    pub unchanged: Vec<usize>,
}

/// Bakes every scene file of a level: a manifest (`level.json`: each of its scene files, in
/// its order) or one glTF file.
pub fn run_level(path: &Path, o: &Options) -> Result<Outcome, String> {
    let manifest = crate::level::manifest_of(path)?;
    let mut all = Outcome {
        written: Vec::new(),
        unchanged: Vec::new(),
    };
    for entry in &manifest.scenes {
        let file = manifest.folder.join(&entry.file);
        let done = run(&file, o)?;
        all.written.extend(done.written);
        all.unchanged.extend(done.unchanged);
    }
    Ok(all)
}

/// Bakes every scene of `file`.
pub fn run(file: &Path, o: &Options) -> Result<Outcome, String> {
    if !(o.samples >= 1 && o.samples <= 1 << 20) {
        return Err(format!(
            "--samples {}: 1 to 1048576 paths per texel",
            o.samples
        ));
    }
    if !(o.probe_spacing.is_finite() && o.probe_spacing >= 0.0) {
        return Err(format!(
            "--probe-spacing {}: metres, 0 for no probes",
            o.probe_spacing
        ));
    }
    if !(o.probe_samples >= 1 && o.probe_samples <= 1 << 20) {
        return Err(format!(
            "--probe-samples {}: 1 to 1048576 directions per probe",
            o.probe_samples
        ));
    }
    let asset = crate::load_scene_file(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let folder = match &o.out {
        Some(dir) => {
            crate::out_folder(dir)?;
            dir.clone()
        }
        None => file
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
    };
    let stem = file
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let bake_path = baked::bake_file_path(&folder.join(format!("{stem}.gltf")));
    // The previous bake, for incremental runs (an unreadable one is replaced).
    let previous = match baked::read(&bake_path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("bake: {e}: baking every scene again");
            None
        }
    };
    let sky = o.sky.unwrap_or([engine_render::DEFAULT_AMBIENT; 3]);
    let mut entries = Vec::new();
    let mut outcome = Outcome {
        written: Vec::new(),
        unchanged: Vec::new(),
    };
    for (k, scene) in asset.scenes.iter().enumerate() {
        let name = scene.name.clone().unwrap_or_else(|| format!("scene {k}"));
        let named = |e: String| format!("{}: {name}: {e}", file.display());
        // The level's exposure: emission and the sky are display-relative, lights photometric.
        let exposure = engine_render::post_fx::PostFxSettings::from_scene(scene, None)
            .map_err(|e| named(e.to_string()))?
            .light_exposure();
        let options = SceneOptions {
            sky: Vec3::from_array(sky),
            display_to_physical: 1.0 / exposure,
        };
        let built = engine_bake::scene::from_scene_with(&asset, scene, &options)
            .map_err(|e| named(e.to_string()))?;
        if built.triangles.is_empty() {
            eprintln!("bake {name}: no static triangles, nothing to bake");
            continue;
        }
        // The scene's own texel density (`extras.lightmap_density`), else `--density`.
        let density = match scene
            .extras
            .as_ref()
            .and_then(|e| e.get("lightmap_density"))
        {
            None => o.density,
            Some(v) => v.as_f64().map(|d| d as f32).ok_or_else(|| {
                named(format!(
                    "extras.lightmap_density: {v} is not a number of texels per metre"
                ))
            })?,
        };
        let layout = engine_bake::uv::generate_grouped(
            &built.triangles,
            &built.group_of,
            &built.authored,
            density,
            PADDING,
            MAX_ATLAS,
        )
        .map_err(|e| named(e.to_string()))?;
        let settings = TraceSettings::default();
        let layout_hash = baked::layout_hash(&layout);
        let geometry_hash = baked::geometry_hash_of(
            &built.triangles,
            &built.group_of,
            &built.groups,
            &built.authored,
        );
        let mut inputs = layout_hash;
        inputs.u64(geometry_hash.0);
        built.scene.fingerprint(&mut inputs);
        inputs.f32(options.display_to_physical);
        inputs.u64(o.samples as u64);
        inputs.u64(o.seed);
        inputs.u64(settings.rr_after as u64);
        inputs.u64(settings.max_bounces as u64);
        inputs.f32(o.probe_spacing);
        inputs.u64(o.no_denoise as u64);
        inputs.u64(o.probe_samples as u64);
        // Where the probes stand: over the static geometry's bounds.
        let (lo, hi) = engine_bake::baked::bounds(&built.triangles);
        let grid = (o.probe_spacing > 0.0)
            .then(|| baked::probe_grid_spec(lo, hi, o.probe_spacing, MAX_PROBES))
            .flatten();
        let probes_name = format!("{stem}.scene{k}.probes.exr");
        // The mixed lights of the shadow mask, each with its channel; what they are decides
        // the mask (and the probes' occlusion).
        let mask_lights = engine_bake::scene::mask_lights(&asset, scene);
        inputs.bytes(format!("{mask_lights:?}").as_bytes());
        for n in engine_core::light::unmasked_lights(&asset, scene) {
            let label = scene.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("#{n}"));
            eprintln!(
                "bake {name}: mixed light {label:?} overlaps four lights that hold the shadow \
                 mask's channels: it gets none, its shadows are real time only (give the \
                 lights ranges that meet less)"
            );
        }
        let mask_name = format!("{stem}.scene{k}.shadowmask.exr");
        let atlas_name = format!("{stem}.scene{k}.lightmap.exr");
        let path = folder.join(&atlas_name);
        let entry = BakedScene {
            scene: k,
            name: scene.name.clone(),
            lightmap: atlas_name,
            size: layout.size.to_array(),
            density,
            padding: PADDING,
            max_size: MAX_ATLAS,
            layout_hash: layout_hash.hex(),
            geometry_hash: geometry_hash.hex(),
            inputs_hash: inputs.hex(),
            samples: o.samples,
            seed: o.seed,
            probes: grid.map(|g| baked::BakedProbes {
                file: probes_name.clone(),
                origin: g.origin.to_array(),
                spacing: g.spacing.to_array(),
                counts: g.counts.to_array(),
                samples: o.probe_samples,
            }),
            shadow_mask: (!mask_lights.is_empty()).then(|| mask_name.clone()),
        };
        let probes_there = (grid.is_none() || folder.join(&probes_name).is_file())
            && (mask_lights.is_empty() || folder.join(&mask_name).is_file());
        let same = previous
            .as_ref()
            .and_then(|p| p.scenes.iter().find(|e| e.scene == k))
            .is_some_and(|e| *e == entry && path.is_file() && probes_there);
        if same && !o.force {
            eprintln!(
                "bake {name}: unchanged since the last bake ({}), skipped (--force bakes it)",
                path.display()
            );
            outcome.unchanged.push(k);
            entries.push(entry);
            continue;
        }
        let start = Instant::now();
        let last = Mutex::new(start);
        // On a terminal one bar redrawn in place; elsewhere (a log, CI) a line each time.
        let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
        let progress = |done: usize, total: usize| {
            let Ok(mut last) = last.lock() else { return };
            let now = Instant::now();
            if now.duration_since(*last).as_secs_f32() < 0.5 && done < total {
                return;
            }
            *last = now;
            let line = progress_line(&name, done, total, now.duration_since(start).as_secs_f32());
            if terminal {
                eprint!("\r{line}");
                if done >= total {
                    eprintln!();
                }
            } else {
                eprintln!("{line}");
            }
        };
        eprintln!(
            "bake {name}: {} triangles, {} charts, {}x{} atlas at {:.2} texels/m, {} paths a texel",
            built.triangles.len(),
            layout.charts.len(),
            layout.size.x,
            layout.size.y,
            layout.texels_per_metre,
            o.samples
        );
        let quality = Quality {
            samples: o.samples,
            seed: o.seed,
            threads: 0,
            denoise: !o.no_denoise,
        };
        let map = bake_with(
            &built.scene,
            &built.triangles,
            &layout,
            quality,
            &settings,
            &progress,
        );
        map.to_image()
            .save_exr(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!(
            "bake {name}: wrote {} in {:.1} s",
            path.display(),
            start.elapsed().as_secs_f32()
        );
        outcome.written.push(path);
        if !mask_lights.is_empty() {
            let mask = engine_bake::lightmap::bake_shadow_mask(
                &built.scene,
                &built.triangles,
                &layout,
                &mask_lights,
            );
            let file = folder.join(&mask_name);
            mask.save_exr(&file)
                .map_err(|e| format!("{}: {e}", file.display()))?;
            eprintln!(
                "bake {name}: wrote {} ({} mixed light(s) in its channels)",
                file.display(),
                mask_lights.len()
            );
        }
        if let Some(spec) = grid {
            let n = spec.counts.x * spec.counts.y * spec.counts.z;
            eprintln!(
                "bake {name}: {n} probes ({}x{}x{}, {:.2} m apart), {} directions each",
                spec.counts.x, spec.counts.y, spec.counts.z, spec.spacing.x, o.probe_samples
            );
            let t = Instant::now();
            let probes = engine_bake::ProbeGrid::bake(
                &built.scene,
                spec,
                o.probe_samples,
                o.seed,
                0,
                &settings,
            )
            .ok_or_else(|| named(format!("a probe grid of {:?}", spec.counts)))?;
            // Occlusion probes for the mixed lights of the shadow mask (what moves takes its
            // static shadows from them where the mask's lights use it).
            let occlusion = if mask_lights.is_empty() {
                Vec::new()
            } else {
                baked::probe_occlusion(&built.scene, &probes, &mask_lights)
            };
            let (scene_probes, image) = baked::probes_of(&probes, &occlusion);
            let buried = scene_probes.valid.iter().filter(|v| !**v).count();
            let file = folder.join(&probes_name);
            image
                .save_exr(&file)
                .map_err(|e| format!("{}: {e}", file.display()))?;
            eprintln!(
                "bake {name}: wrote {} in {:.1} s ({buried} probes inside geometry, left out of blends)",
                file.display(),
                t.elapsed().as_secs_f32()
            );
        }
        entries.push(entry);
    }
    baked::write(
        &bake_path,
        &BakeFile {
            format: baked::FORMAT,
            scenes: entries,
        },
    )
    .map_err(|e| e.to_string())?;
    eprintln!("bake: wrote {}", bake_path.display());
    Ok(outcome)
}

/// The streamer's hook (engine-core `Streamer::with_attach`): each streamed scene file gets
/// its bake file's lightmaps and probes on the loading thread, notes on standard error.
pub fn attach_hook() -> engine_core::streaming::Attach {
    std::sync::Arc::new(|asset, path| {
        let notes = baked::load(asset, path).map_err(|e| e.to_string())?;
        for n in notes {
            eprintln!("{}: scene {}: {}", path.display(), n.scene, n.message);
        }
        Ok(())
    })
}

/// Attaches the lightmaps of `level`'s bake file (if any) to `asset`, saying on standard
/// error what it attached and why a scene draws unbaked.
pub fn attach_baked(
    asset: &mut engine_core::scene::SceneAsset,
    level: &Path,
) -> Result<(), String> {
    let notes = baked::load(asset, level).map_err(|e| e.to_string())?;
    for n in notes {
        eprintln!("{}: scene {}: {}", level.display(), n.scene, n.message);
    }
    for (k, s) in asset.scenes.iter().enumerate() {
        if let Some(lm) = &s.lightmap {
            eprintln!(
                "{}: scene {k}: lightmap {}x{}, {} primitives baked, {} light probes",
                level.display(),
                lm.image.width,
                lm.image.height,
                lm.transforms.len(),
                s.probes.as_ref().map_or(0, |p| p.coefficients.len())
            );
        }
    }
    Ok(())
}

/// One progress report of a bake: a 20-cell bar, the share done, the texels, the time so far
/// and the time left at the rate so far.
fn progress_line(name: &str, done: usize, total: usize, seconds: f32) -> String {
    let share = if total == 0 {
        1.0
    } else {
        (done.min(total) as f32 / total as f32).clamp(0.0, 1.0)
    };
    let cells = (share * 20.0).floor() as usize;
    let left = seconds / done.max(1) as f32 * total.saturating_sub(done) as f32;
    format!(
        "bake {name}: [{}{}] {:5.1}% ({done} of {total} texels), {seconds:.1} s, about {left:.0} s left",
        "#".repeat(cells),
        ".".repeat(20 - cells),
        100.0 * share
    )
}

#[cfg(test)]
mod tests {
    /// The bar fills one cell per 5 % and the estimate is the time so far scaled to what is
    /// left; nothing to do is a full bar, not a division by zero.
    #[test]
    fn the_progress_line_shows_a_bar_and_the_time_left() {
        assert_eq!(
            super::progress_line("hall", 250, 1000, 2.0),
            "bake hall: [#####...............]  25.0% (250 of 1000 texels), 2.0 s, about 6 s left"
        );
        assert_eq!(
            super::progress_line("x", 0, 0, 0.0),
            "bake x: [####################] 100.0% (0 of 0 texels), 0.0 s, about 0 s left"
        );
        assert!(super::progress_line("x", 999, 1000, 1.0).contains("[###################.]"));
    }
}
