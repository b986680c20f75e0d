//! Instancing: a `shapegroup`'s shapes live once, in the group's own space, under a BVH of
//! their own; each `instance` is one primitive of the top-level BVH, a transform and a
//! reference to its group (the two-level BVH of pbrt-v4's `TransformedPrimitive` / Embree's
//! instances). A ray that reaches an instance's box is carried into group space — origin and
//! direction through the inverse transform, the direction renormalised and the ray's extent
//! scaled to match — and the group's BVH answers. Groups do not nest (Mitsuba 3: a shapegroup
//! cannot hold another), so a traversal is at most two levels deep.

use super::bvh::Bvh;
use crate::geometry::{Aabb, Ray};
use crate::math::Transform;
use glam::Vec3;
use std::ops::Range;

/// What the scene asks to instance: the ranges of `Scene::shapes` that are groups (not in the
/// top-level BVH: seen only through instances), and the instances (group, to_world).
#[derive(Clone, Debug, Default)]
pub struct Instancing {
    pub groups: Vec<Range<u32>>,
    pub instances: Vec<(u32, Transform)>,
}

/// A group's BVH (over the shapes of its range, in group space).
#[derive(Clone, Debug)]
pub struct Group {
    pub shapes: Range<u32>,
    pub(super) bvh: Bvh,
    pub bounds: Aabb,
}

/// One instance: a group seen through `to_world`.
#[derive(Clone, Debug)]
pub struct Instance {
    pub group: u32,
    pub to_world: Transform,
    /// World-space bounds: the group's box through `to_world` (its eight corners).
    pub bounds: Aabb,
}

impl Instance {
    pub fn new(group: u32, to_world: Transform, group_bounds: &Aabb) -> Instance {
        let mut bounds = Aabb::EMPTY;
        if !group_bounds.is_empty() {
            for i in 0..8 {
                let pick = |bit: usize, lo: f32, hi: f32| if i & bit != 0 { hi } else { lo };
                let c = Vec3::new(
                    pick(1, group_bounds.min.x, group_bounds.max.x),
                    pick(2, group_bounds.min.y, group_bounds.max.y),
                    pick(4, group_bounds.min.z, group_bounds.max.z),
                );
                let w = to_world.point(c);
                bounds = bounds.union(&Aabb { min: w, max: w });
            }
        }
        Instance { group, to_world, bounds }
    }

    /// The world ray in group space, unit direction, and the factor `s` with
    /// t_group = s · t_world. None when the transform degenerates the ray.
    #[inline]
    pub fn to_group(&self, ray: &Ray) -> Option<(Ray, f32)> {
        let o = self.to_world.inv.transform_point3(ray.o);
        let d = self.to_world.inv.transform_vector3(ray.d);
        let s = d.length();
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let tmax = if ray.tmax.is_finite() { ray.tmax * s } else { ray.tmax };
        Some((Ray::with_tmax(o, d / s, tmax), s))
    }
}
