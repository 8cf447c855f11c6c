//! # engine-ik
//!
//! Owns: FABRIK chains with joint constraints and procedural legged locomotion (legs, gait
//! matrix, step curves, body pose). Surfaces are reached through a small query trait that the
//! game implements with engine-physics.
//!
//! Must not depend on: engine-render, engine-physics (only through the trait) or glTF.
//!
//! Nothing is built here yet: see the issue "FABRIK solver and procedural legged locomotion".
