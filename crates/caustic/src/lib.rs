//! caustic — a physically based renderer built around photon mapping.
//!
//! The library is organised as in `shared/STYLE.md`: closed enums with static dispatch for
//! shapes, BSDFs, textures, lights and cameras; integrators are estimators over the same
//! building blocks.

// `!(x > 0.0)` is used on purpose throughout: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod bsdf;
pub mod camera;
pub mod estimator;
pub mod film;
pub mod geometry;
pub mod image_io;
pub mod integrator;
pub mod job;
pub mod light;
pub mod math;
pub mod medium;
pub mod passes;
pub mod photon;
pub mod progressive;
pub mod render;
pub mod scene;
pub mod shape;
pub mod spatial;
pub mod texture;
pub mod transport;

pub use math::Color;
pub use scene::Scene;
