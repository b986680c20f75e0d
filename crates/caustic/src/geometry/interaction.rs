use crate::math::Frame;
use glam::{Vec2, Vec3};

/// Everything an integrator or BSDF needs to know about a ray–surface hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Hit position in world space.
    pub p: Vec3,
    /// Ray distance.
    pub t: f32,
    /// Geometric normal, on the shape's outward side (after `flip_normals`), not flipped to face
    /// the ray.
    pub ng: Vec3,
    /// Shading frame (interpolated normal, possibly perturbed by a normal map).
    pub sh_frame: Frame,
    /// Texture coordinates.
    pub uv: Vec2,
    /// dp/du tangent (for normal maps and anisotropic BSDFs); may be zero.
    pub dp_du: Vec3,
    /// Direction towards the ray's origin, in the shading frame (Mitsuba's `si.wi`).
    pub wi: Vec3,
    /// Index of the shape in `Scene::shapes`.
    pub shape: u32,
    /// Primitive index inside the shape (triangle index).
    pub prim: u32,
}

impl SurfaceInteraction {
    /// A hit at the origin whose geometric and shading frames are the world frame (normal +z),
    /// with `wi` given in that frame: the setting in which BSDFs are tested and tabulated.
    pub fn with_local_frame(wi: Vec3) -> SurfaceInteraction {
        SurfaceInteraction {
            p: Vec3::ZERO,
            t: 1.0,
            ng: Vec3::Z,
            sh_frame: Frame { s: Vec3::X, t: Vec3::Y, n: Vec3::Z },
            uv: Vec2::splat(0.5),
            dp_du: Vec3::X,
            wi,
            shape: 0,
            prim: 0,
        }
    }

    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.sh_frame.to_world(v)
    }
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        self.sh_frame.to_local(v)
    }
    /// Shading normal in world space.
    #[inline]
    pub fn ns(&self) -> Vec3 {
        self.sh_frame.n
    }
}
