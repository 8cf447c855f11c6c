//! `game bake`: lightmaps for every scene of a glTF file (docs/baking.md).
//!
//! Per scene: the bake scene from the file (triangles, materials, lights), lightmap UVs
//! generated at `--density` texels per metre, every texel's irradiance with `--samples` paths
//! plus the exact direct light, dilated into the charts' padding, written as 32-bit float
//! OpenEXR beside the file (or in `--out`). Progress goes to standard error about twice a
//! second, with an estimate of the time left.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use engine_bake::lightmap::{bake_with, Quality};
use engine_bake::TraceSettings;
use engine_core::math::Vec3;

pub struct Options {
    pub out: Option<PathBuf>,
    pub density: f32,
    pub samples: u32,
    pub seed: u64,
    pub sky: [f32; 3],
}

/// Bakes every scene of `file`; the EXR files written.
pub fn run(file: &Path, o: &Options) -> Result<Vec<PathBuf>, String> {
    if !(o.samples >= 1 && o.samples <= 1 << 20) {
        return Err(format!(
            "--samples {}: 1 to 1048576 paths per texel",
            o.samples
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
    let mut written = Vec::new();
    for (k, scene) in asset.scenes.iter().enumerate() {
        let name = scene.name.clone().unwrap_or_else(|| format!("scene {k}"));
        let built = engine_bake::scene::from_scene(&asset, scene, Vec3::from_array(o.sky))
            .map_err(|e| format!("{}: {name}: {e}", file.display()))?;
        if built.triangles.is_empty() {
            eprintln!("bake {name}: no triangles, nothing to bake");
            continue;
        }
        let layout = engine_bake::uv::generate(&built.triangles, o.density, 2, 4096)
            .map_err(|e| format!("{}: {name}: {e}", file.display()))?;
        let start = Instant::now();
        let last = Mutex::new(start);
        let progress = |done: usize, total: usize| {
            let Ok(mut last) = last.lock() else { return };
            let now = Instant::now();
            if now.duration_since(*last).as_secs_f32() < 0.5 && done < total {
                return;
            }
            *last = now;
            let t = now.duration_since(start).as_secs_f32();
            let left = t / done.max(1) as f32 * (total - done) as f32;
            eprintln!(
                "bake {name}: {:5.1}% ({done} of {total} texels), {t:.1} s, about {left:.0} s left",
                100.0 * done as f32 / total.max(1) as f32
            );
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
        };
        let map = bake_with(
            &built.scene,
            &built.triangles,
            &layout,
            quality,
            &TraceSettings::default(),
            &progress,
        );
        let path = folder.join(format!("{stem}.scene{k}.lightmap.exr"));
        map.to_image()
            .save_exr(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!(
            "bake {name}: wrote {} in {:.1} s",
            path.display(),
            start.elapsed().as_secs_f32()
        );
        written.push(path);
    }
    Ok(written)
}
