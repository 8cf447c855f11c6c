//! `game ik-demo --out dir/`: the robot walking over a box's edge and down its side while its
//! up turns from +Y to +X, its feet placed on the box through the environment queries, drawn
//! from the side on the CPU (docs/ik.md).

use std::path::Path;

use engine_core::canvas::{Canvas, BLACK};
use engine_core::math::{Vec2, Vec3};
use engine_ik::surfaces::Profile;
use engine_physics::env::shapes::cube;
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry};

use crate::surfaces::LevelSurfaces;
use engine_ik::{GaitMatrix, Input, LegPhase, Locomotion, MoveState, Rig};

const DT: f32 = 1.0 / 60.0;

/// Ground point, forward and up of the demo path at time t: along the top toward the edge,
/// round it with a 0.2 m turn, down the side.
pub fn path(t: f32) -> (Vec3, Vec3, Vec3) {
    let s = 0.3 * t - 1.0;
    if s < 0.0 {
        (Vec3::new(s, 0.0, 0.0), Vec3::X, Vec3::Y)
    } else {
        let a = (s / 0.2).min(std::f32::consts::FRAC_PI_2);
        let up = Vec3::new(a.sin(), a.cos(), 0.0);
        let forward = Vec3::new(a.cos(), -a.sin(), 0.0);
        let along = (s - 0.2 * std::f32::consts::FRAC_PI_2).max(0.0);
        (Vec3::new(0.0, -along, 0.0), forward, up)
    }
}

struct View {
    width: u32,
    height: u32,
    min: Vec2,
    scale: f32,
}

impl View {
    fn px(&self, p: Vec3) -> Vec2 {
        Vec2::new(
            (p.x - self.min.x) * self.scale,
            self.height as f32 - (p.y - self.min.y) * self.scale,
        )
    }
}

fn draw(c: &mut Canvas, v: &View, loco: &Locomotion, alpha: f32) {
    let mix = |col: [u8; 3]| -> [u8; 3] {
        let k = alpha.clamp(0.0, 1.0);
        [
            (255.0 - (255.0 - col[0] as f32) * k) as u8,
            (255.0 - (255.0 - col[1] as f32) * k) as u8,
            (255.0 - (255.0 - col[2] as f32) * k) as u8,
        ]
    };
    // Far legs (negative body-left... seen from +Z, legs with z < body z) first, lighter.
    let mut order: Vec<usize> = (0..loco.legs.len()).collect();
    order.sort_by(|&a, &b| {
        loco.legs[a].pose.joints[0]
            .z
            .total_cmp(&loco.legs[b].pose.joints[0].z)
    });
    for i in order {
        let leg = &loco.legs[i];
        let near = leg.pose.joints[0].z > loco.body_position.z;
        let colour = mix(if near { [40, 40, 40] } else { [150, 150, 150] });
        for w in leg.pose.joints.windows(2) {
            c.thick_line(v.px(w[0]), v.px(w[1]), 3.0, colour);
        }
        for j in &leg.pose.joints {
            c.disc(v.px(*j), 2.5, colour);
        }
        let foot = match leg.phase {
            LegPhase::Moving { .. } => [230, 140, 30],
            LegPhase::Tucked => [120, 120, 220],
            _ => [40, 160, 60],
        };
        c.disc(v.px(leg.pose.tip()), 4.0, mix(foot));
    }
    // The body as the controller models it, seen from the side: the hull of its spheres
    // (a slab 0.36 m long and 0.1 m tall with rounded ends), and its up.
    let r = loco.body_rotation;
    let b = loco.body_position;
    let (half, radius) = loco
        .rig
        .body
        .iter()
        .fold((0.0f32, 0.0f32), |(h, rad), (c, s)| {
            (h.max(c.z.abs()), rad.max(*s))
        });
    let blue = mix([30, 60, 160]);
    for y in [radius, -radius] {
        let (a, e) = (Vec3::new(0.0, y, -half), Vec3::new(0.0, y, half));
        c.thick_line(v.px(b + r * a), v.px(b + r * e), 3.0, blue);
    }
    for (end, sign) in [(half, 1.0f32), (-half, -1.0)] {
        let arc = |k: u32| {
            let a = std::f32::consts::PI * (k as f32 / 8.0 - 0.5);
            b + r * Vec3::new(0.0, radius * a.sin(), end + sign * radius * a.cos())
        };
        for k in 0..8 {
            c.thick_line(v.px(arc(k)), v.px(arc(k + 1)), 3.0, blue);
        }
    }
    c.thick_line(
        v.px(b),
        v.px(b + loco.body_up() * 0.15),
        2.0,
        mix([200, 40, 40]),
    );
}

fn background(v: &View) -> Canvas {
    let mut c = Canvas::new(v.width, v.height, [255, 255, 255]);
    let edge = Profile::edge();
    for w in edge.points.windows(2) {
        let (a, b) = (
            Vec3::new(w[0].x, w[0].y, 0.0),
            Vec3::new(w[1].x, w[1].y, 0.0),
        );
        c.thick_line(v.px(a), v.px(b), 5.0, [110, 110, 110]);
    }
    // The box's solid below the top and left of the side.
    for y in 0..v.height {
        for x in 0..v.width {
            let wx = v.min.x + x as f32 / v.scale;
            let wy = v.min.y + (v.height - y) as f32 / v.scale;
            if wx < -0.01 && wy < -0.01 {
                c.put(x as i64, y as i64, [225, 225, 225]);
            }
        }
    }
    c
}

/// One row per modelled part of the robot and frame, for checking its clearance from the box
/// independently (`t,part,leg,x,y,z,radius`; part is body, joint, bone or tip).
fn write_points(csv: &mut impl std::io::Write, t: f32, loco: &Locomotion) -> std::io::Result<()> {
    for (c, r) in &loco.rig.body {
        let p = loco.body_position + loco.body_rotation * *c;
        writeln!(csv, "{t:.4},body,-1,{},{},{},{r}", p.x, p.y, p.z)?;
    }
    for (i, leg) in loco.legs.iter().enumerate() {
        let j = &leg.pose.joints;
        for p in &j[..j.len() - 1] {
            let r = loco.rig.joint_radius;
            writeln!(csv, "{t:.4},joint,{i},{},{},{},{r}", p.x, p.y, p.z)?;
        }
        for w in j.windows(2) {
            for k in 1..4 {
                let p = w[0].lerp(w[1], k as f32 / 4.0);
                writeln!(csv, "{t:.4},bone,{i},{},{},{},0", p.x, p.y, p.z)?;
            }
        }
        let p = leg.pose.tip();
        writeln!(csv, "{t:.4},tip,{i},{},{},{},0", p.x, p.y, p.z)?;
    }
    Ok(())
}

/// Writes `frame_NNN.png` every `every` seconds for `seconds`, `overview.png` with a
/// ghosted snapshot each second, and `points.csv` (every modelled part of the robot, every
/// frame); returns the files written.
pub fn run(out: &Path, seconds: f32, every: f32) -> Result<Vec<std::path::PathBuf>, String> {
    let valid = seconds > 0.0 && seconds <= 60.0 && every >= DT;
    if !valid {
        return Err("seconds must be in (0, 60] and the interval at least one frame".into());
    }
    crate::out_folder(out)?;
    // The level: a 2 x 2 x 4 m box whose top is y = 0 (x < 0) and whose side is x = 0
    // (y < 0), baked into the environment queries; the feet find it through them.
    let mut env = EnvironmentQueries::new();
    env.add(SceneGeometry::from_triangles(
        cube(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 2.0)),
        vec![],
        BuildPreset::default(),
    ));
    let surface = LevelSurfaces(&env);
    let (p0, f0, u0) = path(0.0);
    let mut loco = Locomotion::new(Rig::robot(), GaitMatrix::walk(4), p0, u0, f0, &surface);
    let view = View {
        width: 720,
        height: 560,
        min: Vec2::new(-1.1, -1.15),
        scale: 360.0,
    };
    let mut overview = background(&view);
    let mut written = Vec::new();
    let points_file = out.join("points.csv");
    let mut points = std::io::BufWriter::new(
        std::fs::File::create(&points_file)
            .map_err(|e| format!("{}: {e}", points_file.display()))?,
    );
    let io = |e: std::io::Error| format!("{}: {e}", points_file.display());
    std::io::Write::write_all(&mut points, b"t,part,leg,x,y,z,radius\n").map_err(io)?;
    let frames = (seconds / DT).round() as u32;
    let every_frames = (every / DT).round().max(1.0) as u32;
    for k in 0..=frames {
        let t = k as f32 * DT;
        if k > 0 {
            let (position, forward, up) = path(t);
            loco.update(
                DT,
                Input {
                    position,
                    forward,
                    up,
                    state: MoveState::Walk,
                    airborne: false,
                },
                &surface,
            );
        }
        write_points(&mut points, t, &loco).map_err(io)?;
        if k % every_frames == 0 {
            let mut c = background(&view);
            draw(&mut c, &view, &loco, 1.0);
            c.text(12, 12, &format!("T = {t:.2} S   FRAME {k}"), 2, BLACK);
            c.text(
                12,
                36,
                "GREEN: PLANTED  ORANGE: STEPPING  RED: BODY UP",
                1,
                BLACK,
            );
            let file = out.join(format!("frame_{:03}.png", written.len()));
            c.save_png(&file)?;
            written.push(file);
        }
        if k % 60 == 0 {
            draw(&mut overview, &view, &loco, 0.35 + 0.65 * t / seconds);
        }
    }
    overview.text(
        12,
        12,
        "ROBOT OVER A BOX EDGE, ONE SNAPSHOT A SECOND",
        2,
        BLACK,
    );
    let file = out.join("overview.png");
    overview.save_png(&file)?;
    written.push(file);
    std::io::Write::flush(&mut points).map_err(io)?;
    written.push(points_file);
    Ok(written)
}
