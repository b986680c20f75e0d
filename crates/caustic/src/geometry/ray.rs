use glam::Vec3;

/// A ray with a parametric extent [0, tmax]; origins are offset off surfaces by
/// [`offset_ray_origin`] rather than with a global epsilon in the intersector.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub tmax: f32,
}

impl Ray {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, tmax: f32::INFINITY }
    }
    #[inline]
    pub fn with_tmax(o: Vec3, d: Vec3, tmax: f32) -> Ray {
        Ray { o, d, tmax }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Moves `p` off the surface with geometric normal `ng` towards the side `d` points to. The
/// offset scales with the magnitude of the coordinates (floating-point error grows with them).
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, d: Vec3) -> Vec3 {
    let mag = p.abs().max_element().max(1.0);
    let eps = 1e-4 * mag;
    let off = ng * eps;
    if d.dot(ng) < 0.0 {
        p - off
    } else {
        p + off
    }
}
