//! What the render benchmarks share: the design's §9 reference scene, statistics helpers.

#![allow(dead_code)]

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uv_sphere, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;

/// The process's peak resident memory so far (VmHWM), in MB, where /proc says it.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// "median [min–max]".
pub fn spread(v: &[f64], digits: usize) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.d$} [{lo:.d$}–{hi:.d$}]", median(v.to_vec()), d = digits)
}

pub fn material(r: f32, g: f32, b: f32, metallic: f32, roughness: f32) -> Material {
    Material {
        base_color: Vec4::new(r, g, b, 1.0),
        metallic,
        roughness,
        ..Default::default()
    }
}

/// Ground 40 m, 20×20 boxes of 1 m on a 1.5 m grid, 48 spheres of 1,040 triangles in a ring
/// above them; 4 materials.
pub fn reference_scene() -> SceneAsset {
    let mut b = SceneBuilder::new("reference");
    let m_ground = b.material(material(0.5, 0.5, 0.5, 0.0, 0.9));
    let m_box_a = b.material(material(0.8, 0.3, 0.2, 0.0, 0.5));
    let m_box_b = b.material(material(0.2, 0.4, 0.8, 0.0, 0.3));
    let m_sphere = b.material(material(0.9, 0.8, 0.5, 1.0, 0.2));
    let g = b.mesh(ground(40.0), Some(m_ground));
    b.node(Some(g), Mat4::IDENTITY);
    let box_a = b.mesh(cuboid(Vec3::splat(0.5)), Some(m_box_a));
    let box_b = b.mesh(cuboid(Vec3::splat(0.5)), Some(m_box_b));
    for i in 0..20 {
        for j in 0..20 {
            let p = Vec3::new(i as f32 * 1.5 - 14.25, 0.5, j as f32 * 1.5 - 14.25);
            let mesh = if (i + j) % 2 == 0 { box_a } else { box_b };
            b.node(Some(mesh), Mat4::from_translation(p));
        }
    }
    let sphere = b.mesh(uv_sphere(0.6, 32, 17), Some(m_sphere));
    for k in 0..48 {
        let a = k as f32 / 48.0 * std::f32::consts::TAU;
        let p = Vec3::new(a.cos() * 12.0, 2.5 + (k % 3) as f32, a.sin() * 12.0);
        b.node(Some(sphere), Mat4::from_translation(p));
    }
    b.build()
}

/// The reference camera at 640×360.
pub fn reference_camera() -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            Vec3::new(0.0, 14.0, 26.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(0.8, 640.0 / 360.0, 0.1, 200.0),
        position: Vec3::new(0.0, 14.0, 26.0),
    }
}

/// Runs this bench binary again with `var=case` (the set-up in a process of its own, so its
/// memory and caches are its own) and returns what follows `RESULT ` on its output, or the
/// failure's stderr.
pub fn case_in_process(var: &str, case: &str) -> Result<String, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::process::Command::new(exe)
        .env(var, case)
        .output()
        .map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .map(str::to_string)
        .ok_or_else(|| String::from_utf8_lossy(&out.stderr).into_owned())
}
