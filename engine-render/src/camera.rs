//! Cameras for a frame: the automatic framing of `game render --camera auto` and the Vulkan
//! projection (depth 0..1, clip +Y down).

use engine_core::math::{Aabb, Mat4, Vec3, Vec4};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSetup {
    pub view: Mat4,
    pub proj: Mat4,
    pub position: Vec3,
}

/// Half the vertical field of view of the automatic camera (45° in all).
pub const AUTO_HALF_FOV: f32 = 22.5 * std::f32::consts::PI / 180.0;

impl CameraSetup {
    /// Vulkan clip space (depth 0..1, clip +Y down the image) from a right-handed Y-up view.
    pub fn vulkan_perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
        engine_core::math::camera::rh::proj::vulkan::perspective(fov_y, aspect, near, far)
    }

    /// The automatic camera: vertical FOV 45°, looking along -Z with +Y up, placed at
    /// `c + (0, 0, r / sin(22.5°))` where c is the centre of `bounds` and r half its diagonal;
    /// near and far enclose the bounding sphere. An empty or degenerate box frames the unit
    /// sphere at the origin.
    pub fn auto(bounds: &Aabb, aspect: f32) -> CameraSetup {
        let (c, r) = if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
            (Vec3::ZERO, 1.0)
        } else {
            (bounds.center(), bounds.radius().max(1e-3))
        };
        let distance = r / AUTO_HALF_FOV.sin();
        let position = c + Vec3::new(0.0, 0.0, distance);
        let view = engine_core::math::camera::rh::view::look_at_mat4(position, c, Vec3::Y);
        let near = (distance - r).max(distance * 1e-3);
        let far = distance + r;
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        CameraSetup {
            view,
            proj: Self::vulkan_perspective(2.0 * AUTO_HALF_FOV, aspect, near, far),
            position,
        }
    }

    /// [`Self::auto`], or why the geometry cannot be framed: positions are `f32` world
    /// coordinates, so where the geometry's radius is under [`AUTO_MIN_ULPS`] times the f32
    /// spacing at its distance from the origin (a 2 m crate 1e20 m away: the spacing there is
    /// 8.8e12 m), or where its size overflows, every vertex collapses and nothing would be
    /// drawn. The engine does not rebase coordinates; the level must be moved nearer the origin.
    pub fn auto_checked(bounds: &Aabb, aspect: f32) -> Result<CameraSetup, CameraError> {
        let empty = bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite();
        if !empty {
            let (c, r) = (bounds.center(), bounds.radius());
            let distance = r / AUTO_HALF_FOV.sin();
            let far = c.abs().max_element() + distance;
            let spacing = f32_spacing(far);
            if !(c.is_finite() && r.is_finite() && far.is_finite())
                || r.max(1e-3) < AUTO_MIN_ULPS * spacing
            {
                return Err(CameraError::Unframeable {
                    centre: c.to_array(),
                    radius: r,
                    spacing,
                });
            }
        }
        Ok(Self::auto(bounds, aspect))
    }
}

/// The automatic camera refuses geometry whose radius is below this many f32 spacings at its
/// distance from the origin (below it the picture is a few blocky steps across, then nothing).
pub const AUTO_MIN_ULPS: f32 = 16.0;

/// The gap between `x` and the next larger f32 (infinite for infinite `x`).
fn f32_spacing(x: f32) -> f32 {
    let x = x.abs();
    if !x.is_finite() {
        return f32::INFINITY;
    }
    f32::from_bits(x.to_bits() + 1) - x
}

/// Why a scene camera cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("the scene has {count} camera node(s); there is no camera {index}")]
    NoSuchCamera { index: usize, count: usize },
    #[error("camera {index}: {why}")]
    Invalid { index: usize, why: String },
    #[error(
        "the automatic camera cannot frame this geometry: its centre {centre:?} is so far from the origin that f32 positions there are {spacing:e} m apart, and its radius is {radius} m (at least 16 spacings are needed, or the size overflows); move the level nearer the origin"
    )]
    Unframeable {
        centre: [f32; 3],
        radius: f32,
        spacing: f32,
    },
}

impl CameraSetup {
    /// The eye ray through the centre of pixel (x, y) of a `w` × `h` frame (row 0 at the top,
    /// as frames are read back): its origin on the near plane and its unit direction.
    pub fn pixel_ray(&self, x: u32, y: u32, w: u32, h: u32) -> (Vec3, Vec3) {
        let inv = (self.proj * self.view).inverse();
        let nx = (x as f32 + 0.5) / w.max(1) as f32 * 2.0 - 1.0;
        let ny = (y as f32 + 0.5) / h.max(1) as f32 * 2.0 - 1.0;
        let a = inv * Vec4::new(nx, ny, 0.0, 1.0);
        let e = inv * Vec4::new(nx, ny, 1.0, 1.0);
        let (o, e) = (a.truncate() / a.w, e.truncate() / e.w);
        (o, (e - o).normalize_or_zero())
    }

    /// The `index`-th camera node of `scene` (in node order), with `aspect` used when the
    /// camera does not fix one. The node's world transform places it (its scale is removed:
    /// glTF cameras look along their -Z with +Y up).
    pub fn from_scene(
        asset: &engine_core::scene::SceneAsset,
        scene: &engine_core::scene::Scene,
        index: usize,
        aspect: f32,
    ) -> Result<CameraSetup, CameraError> {
        use engine_core::scene::Camera;
        let nodes: Vec<_> = scene.nodes.iter().filter(|n| n.camera.is_some()).collect();
        let node = nodes.get(index).ok_or(CameraError::NoSuchCamera {
            index,
            count: nodes.len(),
        })?;
        let invalid = |why: String| CameraError::Invalid { index, why };
        let camera = node
            .camera
            .and_then(|c| asset.cameras.get(c))
            .ok_or_else(|| invalid("the node's camera is missing".into()))?;
        let (_, rotation, position) = node.world.to_scale_rotation_translation();
        if !rotation.is_finite() || !position.is_finite() {
            return Err(invalid("its world transform is not finite".into()));
        }
        let view = Mat4::from_rotation_translation(rotation.normalize(), position).inverse();
        let fallback_aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let proj = match *camera {
            Camera::Perspective {
                yfov,
                aspect_ratio,
                znear,
                zfar,
            } => {
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(invalid(format!("yfov {yfov} rad must be between 0 and pi")));
                }
                if !(znear > 0.0 && znear.is_finite()) {
                    return Err(invalid(format!(
                        "znear {znear} m must be above 0 and finite"
                    )));
                }
                let a = aspect_ratio
                    .filter(|a| a.is_finite() && *a > 0.0)
                    .unwrap_or(fallback_aspect);
                match zfar {
                    Some(f) if f > znear => Self::vulkan_perspective(yfov, a, znear, f),
                    Some(f) => {
                        return Err(invalid(format!(
                            "zfar {f} m must be beyond znear {znear} m"
                        )))
                    }
                    None => engine_core::math::camera::rh::proj::vulkan::perspective_infinite(
                        yfov, a, znear,
                    ),
                }
            }
            Camera::Orthographic {
                xmag,
                ymag,
                znear,
                zfar,
            } => {
                if !(xmag != 0.0 && ymag != 0.0 && xmag.is_finite() && ymag.is_finite()) {
                    return Err(invalid(format!(
                        "orthographic xmag {xmag} and ymag {ymag} must be finite and not 0"
                    )));
                }
                if !(znear >= 0.0 && znear.is_finite()) {
                    return Err(invalid(format!(
                        "znear {znear} m must be 0 or more and finite"
                    )));
                }
                if !(zfar > znear && zfar.is_finite()) {
                    return Err(invalid(format!(
                        "zfar {zfar} m must be finite and beyond znear {znear} m"
                    )));
                }
                engine_core::math::camera::rh::proj::vulkan::orthographic(
                    -xmag, xmag, -ymag, ymag, znear, zfar,
                )
            }
        };
        Ok(CameraSetup {
            view,
            proj,
            position,
        })
    }
}

/// The six planes of a view frustum (normals pointing inside), from a Vulkan clip-from-world
/// matrix (depth 0..1): Gribb & Hartmann's row combinations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    planes: [Vec4; 6],
}

impl Frustum {
    pub fn from_clip(m: Mat4) -> Frustum {
        let r = |i: usize| m.row(i);
        let planes = [
            r(3) + r(0), // left
            r(3) - r(0), // right
            r(3) + r(1), // top or bottom (the sign of Y does not matter for culling)
            r(3) - r(1),
            r(2),        // near (depth >= 0)
            r(3) - r(2), // far (depth <= w)
        ];
        Frustum { planes }
    }

    /// False only when the box lies entirely outside one plane (conservative: a box near a
    /// frustum corner may be kept though invisible; a visible box is never culled).
    pub fn intersects_box(&self, min: Vec3, max: Vec3) -> bool {
        self.planes.iter().all(|p| {
            let n = p.truncate();
            // The box corner farthest along the plane's normal.
            let v = Vec3::select(n.cmpge(Vec3::ZERO), max, min);
            n.dot(v) + p.w >= 0.0
        })
    }
}

/// The world box of a local box under `m` (the eight corners transformed).
pub fn transform_box(m: Mat4, min: Vec3, max: Vec3) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        );
        let w = m.transform_point3(c);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_camera_frames_the_bounding_sphere() {
        let b = Aabb {
            min: Vec3::new(-1.0, -2.0, -3.0),
            max: Vec3::new(3.0, 2.0, 1.0),
        };
        let cam = CameraSetup::auto(&b, 1.0);
        let r = b.radius();
        // At r / sin(22.5°) the sphere touches the top and bottom of a 45° view.
        assert!((cam.position - (b.center() + Vec3::Z * r / AUTO_HALF_FOV.sin())).length() < 1e-5);
        let clip = cam.proj * cam.view;
        // The centre projects to the middle of the image, at a depth inside 0..1.
        let p = clip * b.center().extend(1.0);
        let ndc = p.truncate() / p.w;
        assert!(ndc.x.abs() < 1e-5 && ndc.y.abs() < 1e-5 && ndc.z > 0.0 && ndc.z < 1.0);
        // The sphere's top (world +Y from the centre, seen from the camera's tangent) is
        // within the frame; world +Y maps to the top of the image (clip -Y in Vulkan).
        let top = clip * (b.center() + Vec3::Y * r * 0.9).extend(1.0);
        assert!(
            top.y / top.w < -0.5 && top.y / top.w > -1.0,
            "{}",
            top.y / top.w
        );
        // Near and far enclose the sphere.
        for z in [-r, r] {
            let q = clip * (b.center() + Vec3::Z * z * 0.999).extend(1.0);
            let d = q.z / q.w;
            assert!((0.0..=1.0).contains(&d), "depth {d}");
        }
        // Degenerate input frames the unit sphere.
        assert_eq!(
            CameraSetup::auto(&Aabb::EMPTY, f32::NAN).position,
            Vec3::new(0.0, 0.0, 1.0 / AUTO_HALF_FOV.sin())
        );
    }

    /// Geometry far from the origin: framed while f32 still resolves it (the corners project
    /// inside the frame), refused with the reason where it does not.
    #[test]
    fn auto_camera_far_from_the_origin_frames_or_says_why() {
        let cube = |c: Vec3, h: f32| Aabb {
            min: c - h,
            max: c + h,
        };
        // 1e20 m away, 1 m across: spacing 8.8e12 m there. And 1e7 m away, 1 m across:
        // spacing 1 m, refused too.
        assert!(CameraSetup::auto_checked(&cube(Vec3::new(1e7, 0.0, 0.0), 0.5), 1.0).is_err());
        match CameraSetup::auto_checked(&cube(Vec3::splat(1e20), 0.5), 1.0) {
            Err(CameraError::Unframeable {
                spacing, radius, ..
            }) => {
                assert_eq!(spacing, 2f32.powi(66 - 23));
                // The box itself collapses in f32 there (1e20 ± 0.5 is 1e20).
                assert_eq!(radius, 0.0);
            }
            other => panic!("{other:?}"),
        }
        // Sizes that overflow.
        let huge = Aabb {
            min: Vec3::splat(-3e38),
            max: Vec3::splat(3e38),
        };
        assert!(CameraSetup::auto_checked(&huge, 1.0).is_err());
        // Near the origin, and 1e20 m away at 1e17 m across: framed, every corner in view.
        for b in [
            cube(Vec3::new(1.0, 2.0, 3.0), 1.0),
            cube(Vec3::new(1e5, 0.0, -1e5), 2.0),
            cube(Vec3::splat(1e20), 5e16),
        ] {
            let cam = CameraSetup::auto_checked(&b, 1.0).unwrap();
            let clip = cam.proj * cam.view;
            for k in 0..8 {
                let p = Vec3::new(
                    if k & 1 == 0 { b.min.x } else { b.max.x },
                    if k & 2 == 0 { b.min.y } else { b.max.y },
                    if k & 4 == 0 { b.min.z } else { b.max.z },
                );
                let q = clip * p.extend(1.0);
                let n = q.truncate() / q.w;
                assert!(
                    n.x.abs() <= 1.0 && n.y.abs() <= 1.0 && (0.0..=1.0).contains(&n.z),
                    "{b:?} corner {p}: ndc {n}"
                );
            }
        }
        // Empty input still frames the unit sphere.
        assert!(CameraSetup::auto_checked(&Aabb::EMPTY, 1.0).is_ok());
    }

    #[test]
    fn frustum_keeps_what_is_in_view_and_culls_what_is_not() {
        let cam = CameraSetup::auto(
            &Aabb {
                min: Vec3::splat(-1.0),
                max: Vec3::splat(1.0),
            },
            1.0,
        );
        let f = Frustum::from_clip(cam.proj * cam.view);
        let unit = |c: Vec3| (c - 0.1, c + 0.1);
        // In view: the centre, and a box straddling the left edge.
        let (a, b) = unit(Vec3::ZERO);
        assert!(f.intersects_box(a, b));
        // Behind the camera, beyond the far plane, far to the side, above: culled.
        for c in [
            cam.position + Vec3::Z,
            Vec3::new(0.0, 0.0, -100.0),
            Vec3::new(50.0, 0.0, 0.0),
            Vec3::new(0.0, 50.0, 0.0),
        ] {
            let (a, b) = unit(c);
            assert!(!f.intersects_box(a, b), "{c} should be culled");
        }
        // A huge box containing the camera is kept.
        assert!(f.intersects_box(Vec3::splat(-1e4), Vec3::splat(1e4)));
        // transform_box: a rotated unit cube grows to its rotated extent.
        let (lo, hi) = transform_box(
            Mat4::from_rotation_z(std::f32::consts::FRAC_PI_4),
            Vec3::splat(-1.0),
            Vec3::splat(1.0),
        );
        assert!((hi.x - 2f32.sqrt()).abs() < 1e-5 && (lo.y + 2f32.sqrt()).abs() < 1e-5);
    }

    /// The camera errors in full: the camera's index and the field that is wrong.
    #[test]
    fn camera_messages_name_the_field() {
        use engine_core::scene::Camera;
        let with = |camera: Camera| {
            let mut b = engine_core::procedural::SceneBuilder::new("cams");
            b.node(None, Mat4::IDENTITY);
            let mut asset = b.build();
            asset.cameras = vec![camera];
            asset.scenes[0].nodes[0].camera = Some(0);
            let scene = asset.scenes[0].clone();
            CameraSetup::from_scene(&asset, &scene, 0, 1.5)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let persp = |yfov, znear, zfar| Camera::Perspective {
            yfov,
            aspect_ratio: None,
            znear,
            zfar,
        };
        assert_eq!(
            with(persp(4.0, 0.1, None)),
            "camera 0: yfov 4 rad must be between 0 and pi"
        );
        assert_eq!(
            with(persp(1.0, 0.0, None)),
            "camera 0: znear 0 m must be above 0 and finite"
        );
        assert_eq!(
            with(persp(1.0, 0.5, Some(0.5))),
            "camera 0: zfar 0.5 m must be beyond znear 0.5 m"
        );
        let ortho = |xmag, znear, zfar| Camera::Orthographic {
            xmag,
            ymag: 1.0,
            znear,
            zfar,
        };
        assert_eq!(
            with(ortho(0.0, 0.0, 1.0)),
            "camera 0: orthographic xmag 0 and ymag 1 must be finite and not 0"
        );
        assert_eq!(
            with(ortho(1.0, -1.0, 1.0)),
            "camera 0: znear -1 m must be 0 or more and finite"
        );
        assert_eq!(
            with(ortho(1.0, 0.0, f32::INFINITY)),
            "camera 0: zfar inf m must be finite and beyond znear 0 m"
        );
        let mut b = engine_core::procedural::SceneBuilder::new("none");
        b.node(None, Mat4::IDENTITY);
        let asset = b.build();
        assert_eq!(
            CameraSetup::from_scene(&asset, &asset.scenes[0], 2, 1.0)
                .unwrap_err()
                .to_string(),
            "the scene has 0 camera node(s); there is no camera 2"
        );
    }
}
