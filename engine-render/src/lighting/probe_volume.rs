//! Probe volumes (the source's light-probe proxy volumes, docs/baking.md "Probe volumes"): a
//! large object that moves (a lift, a long crate) is lit by one probe blend at its centre
//! unless its node asks for a volume — then a 3D grid of SH cells over its world bounds, each
//! cell the scene probes' blend at the cell, and every fragment blends the eight cells around
//! it (PROBE_VOLUME variants of Lit). Only what asks for one pays for it.
//!
//! Node `extras.probe_volume`: `true` (cells about one probe spacing apart, 2 to 8 per axis)
//! or `{"resolution": [x, y, z]}` (1 to 16 per axis, at most `MAX_CELLS` in all).

use engine_core::math::{UVec3, Vec3};
use engine_core::scene::{Scene, SceneProbes};

use super::punctual::LightError;

/// The most cells one volume has.
pub const MAX_CELLS: u32 = 512;
/// The most cells along one axis of an authored resolution.
pub const MAX_AXIS: u32 = 16;
/// The most cells along one axis of an automatic resolution.
pub const AUTO_AXIS: u32 = 8;

/// How many cells a node's volume has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// About one probe spacing apart over the object's bounds, 2 to `AUTO_AXIS` per axis.
    Auto,
    /// As authored.
    Cells(UVec3),
}

impl Resolution {
    /// The cells along each axis for an object spanning `extent` in a grid of `spacing`.
    pub fn cells(self, extent: Vec3, spacing: Vec3) -> UVec3 {
        match self {
            Resolution::Cells(c) => c,
            Resolution::Auto => {
                let n = |e: f32, s: f32| {
                    let k = if s > 0.0 && (e / s).is_finite() {
                        (e / s).round().max(0.0) as u32 + 1
                    } else {
                        2
                    };
                    k.clamp(2, AUTO_AXIS)
                };
                UVec3::new(
                    n(extent.x, spacing.x),
                    n(extent.y, spacing.y),
                    n(extent.z, spacing.z),
                )
            }
        }
    }
}

/// The probe volume a node's extras ask for (None: none). A value that is not `true`,
/// `false` or `{"resolution": [x, y, z]}` with whole numbers 1 to `MAX_AXIS` and at most
/// `MAX_CELLS` cells is an error naming the node.
pub fn of_node(
    label: &str,
    extras: Option<&serde_json::Value>,
) -> Result<Option<Resolution>, LightError> {
    let Some(v) = extras.and_then(|e| e.get("probe_volume")) else {
        return Ok(None);
    };
    let err = |problem: String| LightError::Setting {
        node: label.to_string(),
        field: "probe_volume",
        problem,
    };
    if let Some(on) = v.as_bool() {
        return Ok(on.then_some(Resolution::Auto));
    }
    let Some(r) = v
        .as_object()
        .filter(|o| o.len() == 1)
        .and_then(|o| o.get("resolution"))
        .and_then(|r| r.as_array())
    else {
        return Err(err(format!(
            "{v} is not true, false or {{\"resolution\": [x, y, z]}}"
        )));
    };
    let axes: Vec<u32> = r
        .iter()
        .filter_map(|x| x.as_u64())
        .filter(|&x| (1..=MAX_AXIS as u64).contains(&x))
        .map(|x| x as u32)
        .collect();
    if r.len() != 3 || axes.len() != 3 {
        return Err(err(format!(
            "resolution {} is not three whole numbers from 1 to {MAX_AXIS}",
            serde_json::Value::Array(r.clone())
        )));
    }
    let cells = UVec3::new(axes[0], axes[1], axes[2]);
    if cells.x * cells.y * cells.z > MAX_CELLS {
        return Err(err(format!(
            "resolution {cells} has {} cells, more than {MAX_CELLS}",
            cells.x * cells.y * cells.z
        )));
    }
    Ok(Some(Resolution::Cells(cells)))
}

/// Checks every node's `extras.probe_volume` (when a scene is prepared: the frames then read
/// only valid ones).
pub fn check_scene(scene: &Scene) -> Result<(), LightError> {
    for (i, node) in scene.nodes.iter().enumerate() {
        let label = match &node.name {
            Some(n) => format!("{n:?} (#{i})"),
            None => format!("#{i}"),
        };
        of_node(&label, node.extras.as_ref())?;
    }
    Ok(())
}

/// One volume of a frame: `cells` along each axis over the box `lo..hi`; cell (i, j, k) stands
/// at `lo + (hi − lo) × (i, j, k) / (cells − 1)` (the box's centre along an axis of one cell).
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    pub cells: UVec3,
    /// Cell coordinates of a point p: `p × scale + offset` (0 along an axis of one cell).
    pub scale: Vec3,
    pub offset: Vec3,
    /// Per cell (x fastest): the probes' blend (irradiance over π) and the four mask channels'
    /// occlusion.
    pub sh: Vec<([Vec3; 9], [f32; 4])>,
}

impl Volume {
    /// The volume of `cells` over `lo..hi` (finite, lo ≤ hi) sampled from `grid`.
    pub fn sample(grid: &SceneProbes, lo: Vec3, hi: Vec3, cells: UVec3) -> Volume {
        let cells = cells.max(UVec3::ONE);
        let steps = (cells - UVec3::ONE).as_vec3();
        let extent = hi - lo;
        let at = |c: UVec3| {
            let t = Vec3::select(
                steps.cmpgt(Vec3::ZERO),
                c.as_vec3() / steps,
                Vec3::splat(0.5),
            );
            lo + extent * t
        };
        let mut sh = Vec::with_capacity((cells.x * cells.y * cells.z) as usize);
        for z in 0..cells.z {
            for y in 0..cells.y {
                for x in 0..cells.x {
                    let p = at(UVec3::new(x, y, z));
                    sh.push((grid.sample(p), grid.sample_occlusion(p)));
                }
            }
        }
        let scale = Vec3::select(
            steps.cmpgt(Vec3::ZERO) & extent.cmpgt(Vec3::ZERO),
            steps / extent,
            Vec3::ZERO,
        );
        Volume {
            cells,
            scale,
            offset: -lo * scale,
            sh,
        }
    }

    /// The blend a fragment at `p` gets (the shader's `load_probes`, on the CPU): trilinear over
    /// the eight cells around it, clamped to the box.
    pub fn blend(&self, p: Vec3) -> [Vec3; 9] {
        let dims = self.cells;
        let top = (dims - UVec3::ONE).as_vec3();
        let c = (p * self.scale + self.offset).clamp(Vec3::ZERO, top);
        let base = c
            .floor()
            .as_uvec3()
            .min(dims.max(UVec3::splat(2)) - UVec3::splat(2));
        let f = c - base.as_vec3();
        let mut out = [Vec3::ZERO; 9];
        for corner in 0..8u32 {
            let o = UVec3::new(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            let cell = (base + o).min(dims - UVec3::ONE);
            let w3 = Vec3::select(o.cmpeq(UVec3::ONE), f, Vec3::ONE - f);
            let w = w3.x * w3.y * w3.z;
            let k = (cell.x + dims.x * (cell.y + dims.y * cell.z)) as usize;
            if let Some((sh, _)) = self.sh.get(k) {
                for (o, c) in out.iter_mut().zip(sh) {
                    *o += *c * w;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid whose c0 is affine in position (c0 = 1 + x − 0.5 y + 2 z, the others 0): the
    /// probes' trilinear blend reproduces it, so must a volume's cells and its blend at any
    /// point of its box — and clamped to the box outside it.
    #[test]
    fn a_volume_reproduces_an_affine_field_inside_its_box() {
        let f = |p: Vec3| 1.0 + p.x - 0.5 * p.y + 2.0 * p.z;
        let counts = UVec3::new(5, 3, 4);
        let (origin, spacing) = (Vec3::new(-2.0, 0.0, -1.0), Vec3::new(1.5, 1.0, 0.75));
        let mut coefficients = Vec::new();
        for z in 0..counts.z {
            for y in 0..counts.y {
                for x in 0..counts.x {
                    let p = origin + spacing * UVec3::new(x, y, z).as_vec3();
                    let mut c = [Vec3::ZERO; 9];
                    c[0] = Vec3::splat(f(p));
                    coefficients.push(c);
                }
            }
        }
        let n = coefficients.len();
        let grid = SceneProbes {
            origin,
            spacing,
            counts,
            coefficients,
            valid: vec![true; n],
            occlusion: Vec::new(),
        };
        let (lo, hi) = (Vec3::new(-1.3, 0.2, -0.6), Vec3::new(3.1, 1.7, 1.2));
        for cells in [UVec3::new(4, 2, 3), UVec3::new(1, 5, 2), UVec3::ONE] {
            let v = Volume::sample(&grid, lo, hi, cells);
            assert_eq!(v.sh.len() as u32, cells.x * cells.y * cells.z);
            for k in 0..40 {
                let t = Vec3::new(
                    (k as f32 * 0.37) % 1.0,
                    (k as f32 * 0.61) % 1.0,
                    (k as f32 * 0.83) % 1.0,
                );
                let mut p = lo + (hi - lo) * t;
                // An axis of one cell holds the box's centre value along it.
                for a in 0..3 {
                    if cells[a] == 1 {
                        p[a] = (lo[a] + hi[a]) * 0.5;
                    }
                }
                let got = v.blend(p)[0].x;
                assert!(
                    (got - f(p)).abs() < 1e-4,
                    "{cells} at {p}: {got} vs {}",
                    f(p)
                );
            }
            // Outside the box: the nearest point of it.
            let out = hi + Vec3::new(2.0, 1.0, 3.0);
            let edge = if cells == UVec3::ONE {
                (lo + hi) * 0.5
            } else {
                hi
            };
            let want = f(Vec3::select(cells.cmpeq(UVec3::ONE), (lo + hi) * 0.5, edge));
            assert!((v.blend(out)[0].x - want).abs() < 1e-4);
        }
        // A flat box (a plane of zero thickness) and a point-sized one: every cell stands in
        // it, the blend anywhere is the value there — finite, no division by the extent.
        let flat = Volume::sample(
            &grid,
            Vec3::new(-1.0, 0.5, -0.5),
            Vec3::new(2.0, 0.5, 1.0),
            UVec3::new(3, 3, 3),
        );
        let p = Vec3::new(0.3, 0.5, 0.2);
        assert!((flat.blend(p + Vec3::Y * 9.0)[0].x - f(p)).abs() < 1e-4);
        let dot = Volume::sample(&grid, p, p, UVec3::splat(4));
        assert!(dot.scale == Vec3::ZERO && (dot.blend(Vec3::splat(50.0))[0].x - f(p)).abs() < 1e-4);
    }

    #[test]
    fn authored_resolutions_are_checked() {
        let of =
            |v: serde_json::Value| of_node("n", Some(&serde_json::json!({ "probe_volume": v })));
        assert_eq!(of(serde_json::json!(true)), Ok(Some(Resolution::Auto)));
        assert_eq!(of(serde_json::json!(false)), Ok(None));
        assert_eq!(
            of(serde_json::json!({"resolution": [4, 2, 8]})),
            Ok(Some(Resolution::Cells(UVec3::new(4, 2, 8))))
        );
        for bad in [
            serde_json::json!({"resolution": [4, 2]}),
            serde_json::json!({"resolution": [0, 2, 2]}),
            serde_json::json!({"resolution": [17, 2, 2]}),
            serde_json::json!({"resolution": [16, 16, 16]}),
            serde_json::json!({"resolution": [2.5, 2, 2]}),
            serde_json::json!({"resolution": [2, 2, 2], "x": 1}),
            serde_json::json!("yes"),
        ] {
            assert!(of(bad.clone()).is_err(), "{bad} accepted");
        }
        assert_eq!(of_node("n", None), Ok(None));
        // Automatic: about one spacing apart, 2 to 8 per axis; a degenerate spacing gives 2.
        let auto = Resolution::Auto;
        assert_eq!(
            auto.cells(Vec3::new(6.0, 0.1, 100.0), Vec3::splat(2.0)),
            UVec3::new(4, 2, 8)
        );
        assert_eq!(auto.cells(Vec3::ONE, Vec3::ZERO), UVec3::splat(2));
    }
}
