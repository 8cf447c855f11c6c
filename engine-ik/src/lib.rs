//! # engine-ik
//!
//! Owns: FABRIK chains with joint constraints and procedural legged locomotion (legs, gait
//! matrix, step curves, body pose). Surfaces are reached through a small query trait that the
//! game implements with engine-physics.
//!
//! Must not depend on: engine-render, engine-physics (only through the trait) or glTF (rigs
//! are read from engine-core's scene model).
//!
//! Built: chains with hinge, cone, ellipse and twist limits; FABRIK and CCD; keyframed curves;
//! gait matrices; rigs; procedural locomotion in any gravity. See `docs/ik.md`.

pub mod chain;
pub mod curve;
pub mod gait;
pub mod locomotion;
pub mod rig;
pub mod solve;
pub mod surfaces;

pub use chain::{Chain, ChainError, Frame, Joint, Pose, Swing};
pub use curve::{Curve, CurveError, Key};
pub use gait::GaitMatrix;
pub use locomotion::{
    swing_path, FrameReport, Input, Leg, LegPhase, Locomotion, MoveState, StepStyle, SurfaceHit,
    SurfaceQuery,
};
pub use rig::{LegRig, Rig, RigError};
pub use solve::{ccd, fabrik, IkError, Outcome, SolveOptions, SolveReport};
