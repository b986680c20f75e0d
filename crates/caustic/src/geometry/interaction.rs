use crate::math::Frame;
use glam::{Vec2, Vec3};

/// Everything an integrator or BSDF needs to know about a ray–surface hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Hit position in world space.
    pub p: Vec3,
    /// Ray distance.
    pub t: f32,
    /// Geometric normal, on the side of the shading normal (pbrt-v4's `FaceForward(n, ns)`), not
    /// flipped to face the ray. For a mesh whose winding disagrees with its vertex normals this
    /// is the negated face normal (see `winding_flipped`); the adjoint shading correction, ray
    /// offsets and one-sided emitters use this side, so a mesh renders the same whichever way it
    /// is wound.
    pub ng: Vec3,
    /// True when `ng` is the negation of the winding normal (the face normal the triangle's
    /// vertex order gives, after `flip_normals`): the shape's orientation, which says which
    /// side is inside for media (Mitsuba 3's `target_medium`). See [`Self::winding_normal`].
    pub winding_flipped: bool,
    /// Shading frame (interpolated normal, possibly perturbed by a normal map).
    pub sh_frame: Frame,
    /// Texture coordinates.
    pub uv: Vec2,
    /// dp/du tangent (for normal maps and anisotropic BSDFs); may be zero.
    pub dp_du: Vec3,
    /// dp/dv (for bump maps), with Mitsuba 3's parameterisation and magnitudes; may be zero.
    pub dp_dv: Vec3,
    /// Direction towards the ray's origin, in the shading frame (Mitsuba's `si.wi`).
    pub wi: Vec3,
    /// Index of the shape in `Scene::shapes`.
    pub shape: u32,
    /// Primitive index inside the shape (triangle index).
    pub prim: u32,
}

impl SurfaceInteraction {
    /// A hit on an analytic shape (sphere, disk, cylinder): shading normal = geometric normal
    /// `n`, the shading frame's tangent along `dp_du`; `wi`, `shape` and `prim` are filled in
    /// by [`crate::shape::Shape::interaction`].
    #[inline]
    pub fn analytic(p: Vec3, t: f32, n: Vec3, dp_du: Vec3, dp_dv: Vec3, uv: Vec2) -> SurfaceInteraction {
        SurfaceInteraction {
            p,
            t,
            ng: n,
            sh_frame: Frame::from_normal_tangent(n, dp_du),
            uv,
            dp_du,
            dp_dv,
            winding_flipped: false,
            wi: Vec3::Z,
            shape: 0,
            prim: 0,
        }
    }

    /// A hit at the origin whose geometric and shading frames are the world frame (normal +z),
    /// with `wi` given in that frame: the setting in which BSDFs are tested and tabulated.
    pub fn with_local_frame(wi: Vec3) -> SurfaceInteraction {
        SurfaceInteraction {
            p: Vec3::ZERO,
            t: 1.0,
            ng: Vec3::Z,
            winding_flipped: false,
            sh_frame: Frame { s: Vec3::X, t: Vec3::Y, n: Vec3::Z },
            uv: Vec2::splat(0.5),
            dp_du: Vec3::X,
            dp_dv: Vec3::Y,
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
    /// The geometric normal on the shape's outward side as its winding (and `flip_normals`)
    /// defines it: `ng`, or `-ng` where that was flipped towards the shading normal. Interior
    /// and exterior (media) follow this side; shading follows `ng`.
    #[inline]
    pub fn winding_normal(&self) -> Vec3 {
        if self.winding_flipped {
            -self.ng
        } else {
            self.ng
        }
    }
    /// Shading normal in world space.
    #[inline]
    pub fn ns(&self) -> Vec3 {
        self.sh_frame.n
    }
}
