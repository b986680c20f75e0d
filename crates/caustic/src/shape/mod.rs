//! Shapes: triangle meshes (also used for `rectangle` and `cube`), analytic spheres, disks and
//! cylinders.
//!
//! The accelerator only needs bounds and a per-primitive intersection returning (t, u, v);
//! [`Shape::interaction`] then builds the full [`SurfaceInteraction`] once, for the closest hit.

pub mod cylinder;
pub mod disk;
pub mod mesh;
pub mod sphere;

pub use cylinder::Cylinder;
pub use disk::Disk;
pub use mesh::TriangleMesh;
pub use sphere::Sphere;

use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::texture::mesh_attribute::{MeshPoint, TexPoint};
use glam::{Vec2, Vec3};

/// A point sampled on a shape's surface.
#[derive(Clone, Copy, Debug)]
pub struct PositionSample {
    pub p: Vec3,
    /// Geometric normal (respecting `flip_normals`), on the side of the shading normal as a
    /// hit's [`SurfaceInteraction::ng`] (for a mesh wound against its vertex normals).
    pub n: Vec3,
    pub uv: Vec2,
    /// Density with respect to surface area.
    pub pdf: f32,
    /// The triangle sampled (meshes; 0 for the other shapes): what a `mesh_attribute`
    /// texture looks up.
    pub prim: u32,
}

impl PositionSample {
    /// Where textures look the sample up on shape `shape` (uv, and the mesh point for
    /// `mesh_attribute`).
    #[inline]
    pub fn tex_point(&self, shape: u32) -> TexPoint {
        TexPoint { uv: self.uv, mesh: Some(MeshPoint { shape, prim: self.prim, p: self.p }) }
    }
}

/// A point sampled on a shape as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct DirectionSample {
    pub p: Vec3,
    pub n: Vec3,
    pub uv: Vec2,
    /// Unit direction from the reference point to `p`.
    pub d: Vec3,
    pub dist: f32,
    /// Density with respect to solid angle at the reference point.
    pub pdf: f32,
    /// The triangle sampled (meshes; 0 for the other shapes).
    pub prim: u32,
}

impl DirectionSample {
    /// Where textures look the sample up on shape `shape`.
    #[inline]
    pub fn tex_point(&self, shape: u32) -> TexPoint {
        TexPoint { uv: self.uv, mesh: Some(MeshPoint { shape, prim: self.prim, p: self.p }) }
    }
}

#[derive(Clone, Debug)]
pub enum Geometry {
    Mesh(TriangleMesh),
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
}

/// A shape in the scene: geometry plus the indices of what is attached to it.
#[derive(Clone, Debug)]
pub struct Shape {
    pub geometry: Geometry,
    /// Index into `Scene::bsdfs`.
    pub bsdf: u32,
    /// Index into `Scene::lights` when the shape is an area emitter.
    pub light: Option<u32>,
    /// The `id` from the scene file, or a generated name (for messages).
    pub name: String,
    /// Indices into `Scene::media` of the media inside and outside the shape (the inside is
    /// the side opposite the winding normal, as Mitsuba 3's `target_medium`); a shape with
    /// neither does not change the medium a ray travels in.
    pub interior: Option<u32>,
    pub exterior: Option<u32>,
    /// Whether hits and samples on the shape need their (u, v): true unless
    /// [`crate::scene::Scene::new`] finds that neither the shape's BSDF nor its emitter reads
    /// them. Where false, spheres leave `uv` zero (their atan2 and acos are a large part of a
    /// hit's cost); the other shapes compute it anyway. [`crate::scene::Scene::intersect_with_uv`]
    /// computes it regardless.
    pub uv_needed: bool,
}

impl Shape {
    pub fn new(geometry: Geometry, bsdf: u32, name: impl Into<String>) -> Shape {
        Shape { geometry, bsdf, light: None, name: name.into(), interior: None, exterior: None, uv_needed: true }
    }

    /// True when the shape bounds a medium on either side (Mitsuba 3's
    /// `is_medium_transition`).
    #[inline]
    pub fn is_medium_transition(&self) -> bool {
        self.interior.is_some() || self.exterior.is_some()
    }

    /// The medium a ray leaving the surface in direction `d` travels in: exterior on the side
    /// of the winding normal `n_winding`, interior on the other (Mitsuba 3's `target_medium`);
    /// `current` when the shape bounds no medium.
    #[inline]
    pub fn target_medium(&self, n_winding: Vec3, d: Vec3, current: Option<u32>) -> Option<u32> {
        if !self.is_medium_transition() {
            current
        } else if n_winding.dot(d) > 0.0 {
            self.exterior
        } else {
            self.interior
        }
    }

    #[inline]
    pub fn primitive_count(&self) -> usize {
        match &self.geometry {
            Geometry::Mesh(m) => m.indices.len(),
            Geometry::Sphere(_) | Geometry::Disk(_) | Geometry::Cylinder(_) => 1,
        }
    }

    pub fn bounds(&self) -> Aabb {
        match &self.geometry {
            Geometry::Mesh(m) => m.bounds(),
            Geometry::Sphere(s) => s.bounds(),
            Geometry::Disk(d) => d.bounds(),
            Geometry::Cylinder(c) => c.bounds(),
        }
    }

    #[inline]
    pub fn primitive_bounds(&self, prim: u32) -> Aabb {
        match &self.geometry {
            Geometry::Mesh(m) => m.triangle_bounds(prim),
            Geometry::Sphere(s) => s.bounds(),
            Geometry::Disk(d) => d.bounds(),
            Geometry::Cylinder(c) => c.bounds(),
        }
    }

    /// Intersects one primitive; returns (t, u, v) with `t` in (0, ray.tmax).
    #[inline]
    pub fn intersect_primitive(&self, prim: u32, ray: &Ray) -> Option<(f32, f32, f32)> {
        match &self.geometry {
            Geometry::Mesh(m) => m.intersect_triangle(prim, ray),
            Geometry::Sphere(s) => s.intersect(ray),
            Geometry::Disk(d) => d.intersect(ray),
            Geometry::Cylinder(c) => c.intersect(ray),
        }
    }

    /// Full interaction for a hit found by the accelerator; (u, v) may be left zero where
    /// neither `with_uv` nor [`Shape::uv_needed`] asks for it.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn interaction(
        &self,
        ray: &Ray,
        t: f32,
        prim: u32,
        u: f32,
        v: f32,
        shape_index: u32,
        with_uv: bool,
    ) -> SurfaceInteraction {
        let mut si = match &self.geometry {
            Geometry::Mesh(m) => m.interaction(ray, t, prim, u, v),
            Geometry::Sphere(s) => s.interaction(ray, t, u, v, with_uv || self.uv_needed),
            Geometry::Disk(d) => d.interaction(ray, t, u, v),
            Geometry::Cylinder(c) => c.interaction(ray, t, u, v),
        };
        si.shape = shape_index;
        si.prim = prim;
        si.wi = si.sh_frame.to_local(-ray.d);
        si
    }

    pub fn surface_area(&self) -> f32 {
        match &self.geometry {
            Geometry::Mesh(m) => m.surface_area(),
            Geometry::Sphere(s) => s.surface_area(),
            Geometry::Disk(d) => d.surface_area(),
            Geometry::Cylinder(c) => c.surface_area(),
        }
    }

    /// Uniform sample over the surface area. `u` is in [0,1)^2.
    #[inline]
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        match &self.geometry {
            Geometry::Mesh(m) => m.sample_position(u),
            Geometry::Sphere(s) => s.sample_position(u, self.uv_needed),
            Geometry::Disk(d) => d.sample_position(u),
            Geometry::Cylinder(c) => c.sample_position(u),
        }
    }

    #[inline]
    pub fn pdf_position(&self) -> f32 {
        let a = self.surface_area();
        if a > 0.0 {
            1.0 / a
        } else {
            0.0
        }
    }

    /// Samples a point as seen from `ref_p`; the pdf is in solid angle. Spheres sample the
    /// visible cone; other shapes sample area and convert.
    #[inline]
    pub fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<DirectionSample> {
        if let Geometry::Sphere(s) = &self.geometry {
            if let Some(ds) = s.sample_direction(ref_p, u, self.uv_needed) {
                return Some(ds);
            }
        }
        let ps = self.sample_position(u);
        let to = ps.p - ref_p;
        let dist2 = to.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let dist = dist2.sqrt();
        let d = to / dist;
        let cos = ps.n.dot(-d).abs();
        if !(cos > 0.0) {
            return None;
        }
        let pdf = ps.pdf * dist2 / cos;
        if !pdf.is_finite() {
            return None;
        }
        Some(DirectionSample { p: ps.p, n: ps.n, uv: ps.uv, d, dist, pdf, prim: ps.prim })
    }

    /// Solid-angle density of [`Shape::sample_direction`] for the point `p` with geometric
    /// normal `n` seen from `ref_p`.
    #[inline]
    pub fn pdf_direction(&self, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
        if let Geometry::Sphere(s) = &self.geometry {
            if let Some(pdf) = s.pdf_direction(ref_p) {
                return pdf;
            }
        }
        let to = p - ref_p;
        let dist2 = to.length_squared();
        let cos = n.dot(to).abs() / dist2.sqrt();
        if !(cos > 0.0) {
            return 0.0;
        }
        self.pdf_position() * dist2 / cos
    }
}
