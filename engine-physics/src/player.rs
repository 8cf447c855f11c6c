//! The sphere player: moved by the gravity field plus input in the plane perpendicular to its
//! up, collide-and-slide against the environment with sphere sweeps (continuous, so no
//! tunnelling), grounded relative to the local up, jump along up, stable on walkable slopes.
//! Deterministic: the same inputs give a bit-identical trajectory (no threads, no time).
//!
//! And the camera rig that follows the player's up at a bounded angular speed.

use engine_core::math::{Quat, Vec3};

use crate::env::EnvironmentQueries;
use crate::gravity::GravityField;

/// Ground whose normal is this close to up (cosine) holds the player down onto it.
pub const SNAP_FLATNESS: f32 = 0.999;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayerConfig {
    pub radius: f32,
    /// Top speed from input (m/s).
    pub speed: f32,
    /// How fast the velocity in the walking plane approaches the input's (m/s²).
    pub acceleration: f32,
    /// Speed along up given by a jump (m/s).
    pub jump_speed: f32,
    /// Steepest walkable ground, angle between its normal and up (radians).
    pub max_slope: f32,
    /// Gap kept between the sphere and surfaces (m).
    pub skin: f32,
    /// How far below the sphere ground still counts (m).
    pub ground_probe: f32,
}

impl Default for PlayerConfig {
    fn default() -> Self {
        PlayerConfig {
            radius: 0.25,
            speed: 3.0,
            acceleration: 30.0,
            jump_speed: 5.0,
            max_slope: 50f32.to_radians(),
            skin: 1e-3,
            ground_probe: 0.02,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlayerInput {
    /// Wanted direction of travel (world); its part in the walking plane is used, length
    /// clamped to 1.
    pub move_dir: Vec3,
    pub jump: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Player {
    pub config: PlayerConfig,
    pub position: Vec3,
    pub velocity: Vec3,
    pub up: Vec3,
    pub grounded: bool,
    pub ground_normal: Vec3,
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// Surfaces hit while moving.
    pub contacts: u32,
    /// Distance pushed out of an overlap at the start of the step.
    pub depenetration: f32,
}

impl Player {
    pub fn new(config: PlayerConfig, position: Vec3) -> Player {
        Player {
            config,
            position,
            velocity: Vec3::ZERO,
            up: Vec3::Y,
            grounded: false,
            ground_normal: Vec3::Y,
        }
    }

    /// Advances one fixed step of `dt` seconds.
    pub fn step(
        &mut self,
        dt: f32,
        input: PlayerInput,
        field: &GravityField,
        env: &EnvironmentQueries,
    ) -> StepReport {
        let mut report = StepReport::default();
        if !(dt > 0.0 && dt.is_finite()) {
            return report;
        }
        let c = self.config;
        let sample = field.sample(self.position, self.up);
        self.up = sample.up;
        let up = self.up;

        // Out of any overlap first (a source switched, a spawn inside a wall).
        if let Some(h) = env.closest_point(self.position, c.radius + c.skin) {
            let push = c.radius + c.skin - h.distance;
            if push > 0.0 {
                let n = (self.position - h.point)
                    .try_normalize()
                    .unwrap_or(h.normal);
                self.position += n * push;
                report.depenetration = push;
            }
        }

        // Velocity: input in the walking plane, gravity unless standing, jump along up.
        let v_up = self.velocity.dot(up);
        let v_plane = self.velocity - up * v_up;
        let wish = input.move_dir - up * input.move_dir.dot(up);
        let wish = if wish.is_finite() {
            wish.clamp_length_max(1.0) * c.speed
        } else {
            Vec3::ZERO
        };
        // On the ground the input sets the walking velocity (no input: stop); in the air it
        // steers at half the rate and never brakes momentum on its own.
        let v_plane = if self.grounded {
            v_plane + (wish - v_plane).clamp_length_max(c.acceleration * dt)
        } else if wish.length_squared() > 0.0 {
            v_plane + (wish - v_plane).clamp_length_max(0.5 * c.acceleration * dt)
        } else {
            v_plane
        };
        let mut v_up = v_up;
        if self.grounded && input.jump {
            v_up = c.jump_speed;
            self.grounded = false;
        }
        self.velocity = v_plane + up * v_up;
        if !self.grounded {
            self.velocity += sample.acceleration * dt;
        } else {
            // Standing: no fall into the ground, no slide down a walkable slope.
            let into = self.velocity.dot(self.ground_normal);
            if into < 0.0 {
                self.velocity -= self.ground_normal * into;
            }
        }

        // Collide and slide.
        let mut disp = self.velocity * dt;
        for _ in 0..4 {
            let dist = disp.length();
            // Done (or a NaN displacement: stop rather than move by it).
            if dist.is_nan() || dist <= 1e-9 {
                break;
            }
            let dir = disp / dist;
            match env.sphere_sweep(self.position, c.radius, dir, dist + c.skin) {
                None => {
                    self.position += disp;
                    break;
                }
                Some(hit) => {
                    report.contacts += 1;
                    let travel = (hit.t - c.skin).clamp(0.0, dist);
                    self.position += dir * travel;
                    let n = hit.normal;
                    let mut rest = disp - dir * travel;
                    let into = rest.dot(n);
                    if into < 0.0 {
                        rest -= n * into;
                    }
                    let vin = self.velocity.dot(n);
                    if vin < 0.0 {
                        self.velocity -= n * vin;
                    }
                    disp = rest;
                }
            }
        }

        // Ground: a surface just below, facing up within the walkable slope.
        self.grounded = false;
        if let Some(h) =
            env.sphere_sweep(self.position, c.radius, -up, c.ground_probe + 2.0 * c.skin)
        {
            if h.normal.dot(up) >= c.max_slope.cos() && self.velocity.dot(up) <= 1e-3 {
                self.grounded = true;
                self.ground_normal = h.normal;
                let into = self.velocity.dot(h.normal);
                if into < 0.0 {
                    self.velocity -= h.normal * into;
                }
                // On ground facing up (not an edge being rounded), stay on it: back down to a
                // skin above it, no speed away from it. Otherwise a player that stepped off a
                // ledge lower than the probe, or slid up a steep wall it pushed into, hovers,
                // rising a little every step until the probe loses the floor (found by level
                // 1's test: the legs then tucked into the wall). Along the ground's normal:
                // straight down would creep down a slope.
                let gap = h.t * up.dot(h.normal) - c.skin;
                if h.normal.dot(up) > SNAP_FLATNESS && gap > c.skin {
                    self.position -= h.normal * gap;
                }
                let away = self.velocity.dot(h.normal);
                if away > 0.0 {
                    self.velocity -= h.normal * away;
                }
            }
        }
        if !self.position.is_finite() || !self.velocity.is_finite() {
            // Never hand NaN back: stop where the last finite state was impossible to keep.
            self.velocity = Vec3::ZERO;
        }
        report
    }
}

/// A camera frame that follows a target up at a bounded angular speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraRig {
    pub up: Vec3,
    /// Kept perpendicular to `up`.
    pub forward: Vec3,
    /// Radians per second.
    pub max_rate: f32,
}

impl CameraRig {
    pub fn new(up: Vec3, forward: Vec3, max_rate: f32) -> CameraRig {
        let up = up.try_normalize().unwrap_or(Vec3::Y);
        let forward = (forward - up * forward.dot(up))
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        CameraRig {
            up,
            forward,
            max_rate,
        }
    }

    pub fn right(&self) -> Vec3 {
        self.forward.cross(self.up)
    }

    /// Turns toward `target_up` by at most `max_rate * dt`. The axis is the one of the
    /// smallest rotation; for a flip of (nearly, within 0.06°) 180° — gravity reversed, as when
    /// the robot falls onto a ceiling — it is the camera's forward: the camera rolls over and
    /// keeps looking where it looked, so "forward" still leads the same way (pitching over
    /// the right instead would turn the view round and send a held stick back). Defined, never
    /// NaN, no snap.
    pub fn update(&mut self, target_up: Vec3, dt: f32) {
        let Some(target) = target_up.try_normalize() else {
            return;
        };
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        let angle = self.up.angle_between(target);
        if angle.is_nan() || angle <= 1e-7 {
            return;
        }
        let axis = match self.up.cross(target).try_normalize() {
            Some(a) if angle < std::f32::consts::PI - 1e-3 => a,
            _ => self
                .forward
                .try_normalize()
                .unwrap_or_else(|| self.up.any_orthonormal_vector()),
        };
        let q = Quat::from_axis_angle(axis, angle.min(self.max_rate * dt));
        self.up = (q * self.up).normalize();
        let f = q * self.forward;
        self.forward = (f - self.up * f.dot(self.up))
            .try_normalize()
            .unwrap_or_else(|| self.up.any_orthonormal_vector());
    }
}
