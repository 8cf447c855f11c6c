//! The gravity system: sources placed in a level and the field they add up to.

pub mod field;
pub mod shape;

pub use field::{Applied, GravityField, GravitySample, GravitySource, SourceId, Tier};
pub use shape::Shape;
