//! The scene: shapes, BSDFs, lights, camera, film and render settings, with the accelerator.
//! Built by the Mitsuba XML loader ([`xml`]) or directly through [`SceneParts`].

pub mod builtin;
pub mod error;
pub mod mesh_io;
pub mod xml;

pub use error::SceneError;

use crate::accel::Accel;
use crate::bsdf::Bsdf;
use crate::camera::Camera;
use crate::film::Filter;
use crate::geometry::{offset_ray_origin, Aabb, Ray, SurfaceInteraction};
use crate::integrator::IntegratorSettings;
use crate::light::{Light, LightSampler};
use crate::shape::Shape;
use glam::Vec3;

/// Everything needed to build a [`Scene`].
#[derive(Clone, Debug)]
pub struct SceneParts {
    pub shapes: Vec<Shape>,
    pub bsdfs: Vec<Bsdf>,
    pub lights: Vec<Light>,
    pub camera: Camera,
    pub filter: Filter,
    pub spp: u32,
    pub seed: u64,
    pub integrator: IntegratorSettings,
}

#[derive(Debug)]
pub struct Scene {
    pub shapes: Vec<Shape>,
    pub bsdfs: Vec<Bsdf>,
    pub lights: Vec<Light>,
    /// Indices of infinite lights (evaluated when a ray escapes).
    pub infinite_lights: Vec<u32>,
    /// Power-proportional light selection.
    pub light_sampler: LightSampler,
    pub accel: Accel,
    pub camera: Camera,
    pub filter: Filter,
    pub spp: u32,
    pub seed: u64,
    pub integrator: IntegratorSettings,
    pub bounds: Aabb,
    pub center: Vec3,
    pub radius: f32,
}

impl Scene {
    pub fn new(parts: SceneParts) -> Result<Scene, SceneError> {
        let SceneParts { shapes, bsdfs, mut lights, camera, filter, spp, seed, integrator } = parts;
        if camera.width == 0 || camera.height == 0 {
            return Err(SceneError::invalid(format!(
                "film is {}x{}; width and height must be at least 1",
                camera.width, camera.height
            )));
        }
        for s in &shapes {
            if s.bsdf as usize >= bsdfs.len() {
                return Err(SceneError::invalid(format!("shape '{}' refers to a missing BSDF", s.name)));
            }
        }
        let accel = Accel::build(&shapes);
        let bounds = accel.bounds();
        let (center, radius) = if bounds.is_empty() { (Vec3::ZERO, 1.0) } else { bounds.bounding_sphere() };
        let radius = radius.max(1e-3);
        for l in lights.iter_mut() {
            l.set_scene_bounds(center, radius);
        }
        let infinite_lights =
            lights.iter().enumerate().filter(|(_, l)| l.is_infinite()).map(|(i, _)| i as u32).collect();
        let light_sampler = LightSampler::power(&lights, &shapes);
        Ok(Scene {
            shapes,
            bsdfs,
            lights,
            infinite_lights,
            light_sampler,
            accel,
            camera,
            filter,
            spp,
            seed,
            integrator,
            bounds,
            center,
            radius,
        })
    }

    /// Closest hit along the ray.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(&self.shapes, ray)?;
        let shape = &self.shapes[hit.shape as usize];
        let si = shape.interaction(ray, hit.t, hit.prim, hit.u, hit.v, hit.shape);
        if si.p.is_finite() && si.ng.is_finite() && si.sh_frame.n.is_finite() {
            Some(si)
        } else {
            None
        }
    }

    /// True when anything blocks the segment from `p` (on a surface with normal `ng`) along
    /// the unit direction `d` for `dist` (infinite for lights at infinity).
    #[inline]
    pub fn occluded(&self, p: Vec3, ng: Vec3, d: Vec3, dist: f32) -> bool {
        let o = offset_ray_origin(p, ng, d);
        let tmax = if dist.is_finite() { (dist - (o - p).length()) * (1.0 - 1e-4) } else { f32::INFINITY };
        if tmax <= 0.0 {
            return false;
        }
        self.accel.occluded(&self.shapes, &Ray::with_tmax(o, d, tmax))
    }

    /// Spawns a ray leaving the surface point in direction `d`.
    #[inline]
    pub fn spawn_ray(si: &SurfaceInteraction, d: Vec3) -> Ray {
        Ray::new(offset_ray_origin(si.p, si.ng, d), d)
    }
}
