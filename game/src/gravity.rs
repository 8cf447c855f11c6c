//! `game gravity`: a level designer's probe of a level's gravity field (docs/gravity.md).

use std::path::Path;

use engine_core::math::{Vec2, Vec3};
use engine_physics::gravity::slice::{self, Axis, Slice};
use engine_physics::gravity::{level_from_scene, GravityLevel, Tier};
use serde::Serialize;

/// Parses `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("expected x,y,z, got {s:?}"));
    };
    let num = |t: &str| {
        t.parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{t:?} in {s:?} is not a finite number"))
    };
    Ok(Vec3::new(num(x)?, num(y)?, num(z)?))
}

/// Parses `x=3.5` (or y=, z=).
pub fn parse_slice(s: &str) -> Result<(Axis, f32), String> {
    let (axis, off) = s
        .split_once('=')
        .ok_or_else(|| format!("expected x=<offset>, y=<offset> or z=<offset>, got {s:?}"))?;
    let axis = match axis.trim() {
        "x" | "X" => Axis::X,
        "y" | "Y" => Axis::Y,
        "z" | "Z" => Axis::Z,
        other => return Err(format!("slice axis must be x, y or z, got {other:?}")),
    };
    let off: f32 = off
        .trim()
        .parse()
        .ok()
        .filter(|v: &f32| v.is_finite())
        .ok_or_else(|| format!("slice offset {off:?} is not a finite number"))?;
    Ok((axis, off))
}

/// Parses `u0,v0,u1,v1`.
pub fn parse_extent(s: &str) -> Result<(Vec2, Vec2), String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("extent {s:?}: expected four finite numbers u0,v0,u1,v1"))?;
    match v.as_slice() {
        [a, b, c, d] if !((c - a).is_finite() && (d - b).is_finite()) => Err(format!(
            "extent {s:?}: u1 - u0 and v1 - v0 overflow; each side must be below {:e} m",
            f32::MAX
        )),
        [a, b, c, d] if a < c && b < d => Ok((Vec2::new(*a, *b), Vec2::new(*c, *d))),
        _ => Err(format!(
            "extent {s:?}: expected u0,v0,u1,v1 with u0 < u1 and v0 < v1"
        )),
    }
}

/// Components with -0.0 written as 0.0.
fn arr(v: Vec3) -> [f32; 3] {
    (v + Vec3::ZERO).to_array()
}

#[derive(Serialize)]
struct SourceJson<'a> {
    id: u32,
    name: &'a str,
    shape: &'static str,
    tier: &'static str,
}

#[derive(Serialize)]
struct PointJson<'a> {
    point: [f32; 3],
    acceleration: [f32; 3],
    magnitude: f32,
    up: [f32; 3],
    tier: &'static str,
    sources: Vec<SourceJson<'a>>,
}

pub fn load(file: &Path) -> Result<GravityLevel, String> {
    let asset = crate::load_scene_file(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let scene = asset
        .main_scene()
        .ok_or_else(|| format!("{}: the file has no scene", file.display()))?;
    level_from_scene(scene).map_err(|e| format!("{}: {e}", file.display()))
}

pub struct SliceArgs {
    pub axis: Axis,
    pub offset: f32,
    pub out: std::path::PathBuf,
    pub size: u32,
    pub extent: Option<(Vec2, Vec2)>,
}

pub fn run(
    file: &Path,
    at: &[Vec3],
    up: Vec3,
    slice_args: Option<SliceArgs>,
) -> Result<(), String> {
    let level = load(file)?;
    if at.is_empty() && slice_args.is_none() {
        return Err(
            "nothing to do: give --at x,y,z and/or --slice axis=offset --out file.png".into(),
        );
    }
    if !at.is_empty() {
        let mut report = Vec::new();
        for &p in at {
            let (s, ids) = level.field.sample_with_sources(p, up);
            let sources = ids
                .iter()
                .map(|&id| {
                    let src = level.field.source(id).expect("ids come from the field");
                    SourceJson {
                        id: id.0,
                        name: level.name_of(id).unwrap_or(""),
                        shape: src.shape.kind(),
                        tier: match src.tier {
                            Tier::Normal => "normal",
                            Tier::LastResort => "last_resort",
                        },
                    }
                })
                .collect();
            report.push(PointJson {
                point: arr(p),
                acceleration: arr(s.acceleration),
                magnitude: s.acceleration.length(),
                up: arr(s.up),
                tier: s.tier.name(),
                sources,
            });
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    }
    if let Some(a) = slice_args {
        if a.size == 0 || a.size > 8192 {
            return Err(format!("--size must be 1..=8192, got {}", a.size));
        }
        let mut spec = Slice::framing(&level.field, a.axis, a.offset, a.size);
        if let Some((min, max)) = a.extent {
            spec.min = min;
            spec.max = max;
        }
        let pic = slice::render(&level.field, &spec)?;
        pic.canvas.save_png(&a.out)?;
        eprintln!(
            "wrote {} ({}x{} px, u {}..{}, v {}..{}, full brightness = {:.3} m/s²)",
            a.out.display(),
            pic.canvas.width,
            pic.canvas.height,
            spec.min.x,
            spec.max.x,
            spec.min.y,
            spec.max.y,
            pic.max_magnitude
        );
    }
    Ok(())
}
