//! # engine-physics
//!
//! Owns: gravity sources and the gravity field (tiers, toggles), the environment query system
//! (a BVH over scene triangles built with `obvhs`: closest point, ray cast, sphere sweep,
//! overlap) and the sphere player controller with its camera rig.
//!
//! Must not depend on: engine-render or engine-ik.
//!
//! Nothing is built here yet: see the issues "Gravity system" and "Environment query system".
