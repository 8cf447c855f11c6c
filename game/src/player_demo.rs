//! `game player-demo --out dir/`: the sphere player walking round a box planet (box gravity,
//! a 4 m cube), jumping now and then; the trajectory drawn from the side (docs/environment.md).

use std::path::Path;

use engine_core::canvas::{hsv, Canvas, BLACK};
use engine_core::math::{Vec2, Vec3};
use engine_physics::env::shapes::cube;
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry};
use engine_physics::gravity::{Faces, GravityField, GravitySource, Shape};
use engine_physics::player::{Player, PlayerConfig, PlayerInput};

const DT: f32 = 1.0 / 60.0;

/// A 4 m cube centred on the origin with box gravity on every face (9.81 m/s², full to 1 m
/// out, none beyond 8 m): the demo's planet, and the simulation tests'.
pub fn box_planet() -> (GravityField, EnvironmentQueries) {
    let mut field = GravityField::new();
    field.add(GravitySource::new(
        Shape::Box {
            half: Vec3::splat(2.0),
            inner: 0.0,
            inner_falloff: 0.0,
            outer: 1.0,
            outer_falloff: 8.0,
            faces: Faces::ALL,
        },
        9.81,
    ));
    let mut env = EnvironmentQueries::new();
    env.add(SceneGeometry::from_triangles(
        cube(Vec3::ZERO, Vec3::splat(2.0)),
        vec![],
        BuildPreset::Fast,
    ));
    (field, env)
}

pub fn run(out: &Path, seconds: f32) -> Result<std::path::PathBuf, String> {
    let valid = seconds > 0.0 && seconds <= 120.0;
    if !valid {
        return Err("seconds must be in (0, 120]".into());
    }
    crate::out_folder(out)?;
    let (field, env) = box_planet();
    let mut player = Player::new(PlayerConfig::default(), Vec3::new(-1.0, 3.5, 0.0));
    let frames = (seconds / DT).round() as u32;
    let mut trace = Vec::with_capacity(frames as usize);
    for k in 0..frames {
        let input = PlayerInput {
            move_dir: player.up.cross(Vec3::Z),
            jump: k == 200,
        };
        player.step(DT, input, &field, &env);
        trace.push((player.position, player.up, player.grounded));
    }

    let (w, h) = (640u32, 640u32);
    let scale = 52.0;
    let px = |p: Vec3| Vec2::new(w as f32 / 2.0 + p.x * scale, h as f32 / 2.0 - p.y * scale);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let corner = px(Vec3::new(-2.0, 2.0, 0.0));
    let far = px(Vec3::new(2.0, -2.0, 0.0));
    c.fill_rect(
        corner.x as i64,
        corner.y as i64,
        far.x as i64,
        far.y as i64,
        [215, 215, 215],
    );
    for (i, (p, up, grounded)) in trace.iter().enumerate() {
        let colour = hsv(300.0 * i as f32 / trace.len() as f32, 0.9, 0.85);
        c.disc(px(*p), if *grounded { 1.5 } else { 2.5 }, colour);
        if i % 30 == 0 {
            c.line(px(*p), px(*p + *up * 0.5), BLACK);
        }
    }
    let start = trace.first().map(|t| t.0).unwrap_or_default();
    let end = trace.last().map(|t| t.0).unwrap_or_default();
    c.disc(px(start), 5.0, [0, 150, 0]);
    c.disc(px(end), 5.0, [200, 0, 0]);
    c.text(
        10,
        10,
        "SPHERE PLAYER ROUND A BOX PLANET (SIDE VIEW)",
        2,
        BLACK,
    );
    c.text(
        10,
        34,
        "COLOUR: TIME (RED TO VIOLET)  LINES: UP EVERY 0.5 S",
        1,
        BLACK,
    );
    c.text(
        10,
        46,
        "SMALL DOTS: GROUNDED  LARGE: IN THE AIR  GREEN: START  RED: END",
        1,
        BLACK,
    );
    let file = out.join("trajectory.png");
    c.save_png(&file)?;
    Ok(file)
}
