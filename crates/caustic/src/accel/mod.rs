//! Ray-scene acceleration (PLACEHOLDER: linear scan until the BVH lands).

use crate::geometry::{Aabb, Ray};
use crate::shape::Shape;

/// The closest hit found by the accelerator (full interaction is built afterwards).
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub shape: u32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Debug, Default)]
pub struct Accel {
    prims: Vec<(u32, u32)>,
    bounds: Aabb,
}

impl Accel {
    pub fn build(shapes: &[Shape]) -> Accel {
        let mut prims = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (s, shape) in shapes.iter().enumerate() {
            bounds = bounds.union(&shape.bounds());
            for p in 0..shape.primitive_count() {
                prims.push((s as u32, p as u32));
            }
        }
        Accel { prims, bounds }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn intersect(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        let mut r = *ray;
        let mut best = None;
        for &(s, p) in &self.prims {
            if let Some((t, u, v)) = shapes[s as usize].intersect_primitive(p, &r) {
                r.tmax = t;
                best = Some(Hit { t, shape: s, prim: p, u, v });
            }
        }
        best
    }

    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        self.prims.iter().any(|&(s, p)| shapes[s as usize].intersect_primitive(p, ray).is_some())
    }
}
