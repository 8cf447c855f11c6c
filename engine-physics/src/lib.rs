//! # engine-physics
//!
//! Owns: gravity sources and the gravity field (tiers, toggles), the environment query system
//! (a BVH over scene triangles built with `obvhs`: closest point, ray cast, sphere sweep,
//! overlap) and the sphere player controller with its camera rig.
//!
//! Must not depend on: engine-render or engine-ik.
//!
//! Built so far: gravity source shapes (plane, sphere, box, finite plane) and the field with
//! tiers and toggles ([`gravity`]). Cylinder, L-shape, per-face box, the spatial index,
//! authoring and tools of the issue "Gravity system", and the environment queries, are not
//! built yet.

pub mod gravity;
