//! Rays, bounds and surface interactions.

pub mod bounds;
pub mod differential;
pub mod interaction;
pub mod ray;

pub use bounds::Aabb;
pub use interaction::SurfaceInteraction;
pub use ray::{offset_ray_origin, Ray};
