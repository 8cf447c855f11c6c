//! `game inspect`: a level designer's view of a glTF file.

use std::path::Path;

use engine_core::summary::SceneSummary;

#[derive(serde::Serialize)]
struct Report<'a> {
    file: String,
    default_scene: Option<usize>,
    scenes: Vec<SceneSummary>,
    warnings: Vec<WarningJson<'a>>,
}

#[derive(serde::Serialize)]
struct WarningJson<'a> {
    message: String,
    #[serde(flatten)]
    detail: &'a engine_core::ImportWarning,
}

pub fn run(file: &Path, json: bool) -> Result<(), String> {
    let asset = crate::load_scene_file(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let scenes: Vec<SceneSummary> = asset
        .scenes
        .iter()
        .map(|s| SceneSummary::of(&asset, s))
        .collect();
    if json {
        let report = Report {
            file: file.display().to_string(),
            default_scene: asset.default_scene,
            scenes,
            warnings: asset
                .warnings
                .iter()
                .map(|w| WarningJson {
                    message: w.to_string(),
                    detail: w,
                })
                .collect(),
        };
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        println!("{text}");
        return Ok(());
    }
    println!("{}", file.display());
    for (i, s) in scenes.iter().enumerate() {
        let default = if asset.default_scene == Some(i) {
            " (default)"
        } else {
            ""
        };
        println!("scene {i} '{}'{default}", s.name.as_deref().unwrap_or(""));
        println!("  nodes       {}", s.nodes);
        println!("  primitives  {}", s.primitives);
        println!("  vertices    {}", s.vertices);
        println!("  triangles   {}", s.triangles);
        println!("  materials   {}", s.materials);
        println!("  textures    {}", s.textures);
        println!(
            "  lights      {} directional, {} point, {} spot",
            s.lights.directional, s.lights.point, s.lights.spot
        );
        println!("  cameras     {}", s.cameras);
        match s.aabb {
            Some([min, max]) => println!(
                "  aabb        min ({:.4}, {:.4}, {:.4}) max ({:.4}, {:.4}, {:.4})",
                min[0], min[1], min[2], max[0], max[1], max[2]
            ),
            None => println!("  aabb        (no geometry)"),
        }
        if !s.lod_groups.is_empty() {
            println!("  lod groups  {}", s.lod_groups.len());
        }
        for g in &s.lod_groups {
            let levels: Vec<String> = g
                .levels
                .iter()
                .map(|l| {
                    format!(
                        "'{}' {} triangles from coverage {}",
                        l.node.as_deref().unwrap_or(""),
                        l.triangles,
                        l.coverage
                    )
                })
                .collect();
            println!(
                "    '{}' (bias {}, fade {} s): {}",
                g.name,
                g.bias,
                g.fade_seconds,
                levels.join(", ")
            );
        }
    }
    if asset.warnings.is_empty() {
        println!("no warnings");
    } else {
        println!("warnings:");
        for w in &asset.warnings {
            println!("  - {w}");
        }
    }
    Ok(())
}
