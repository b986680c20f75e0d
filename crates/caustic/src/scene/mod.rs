//! The scene: the world only — shapes, BSDFs, lights, camera and film, with the accelerator.
//! How it is rendered (integrator, samples, seed) is a `crate::job::RenderJob` beside it.
//! Built by the Mitsuba XML loader ([`xml`], which also hands out the `<integrator>`'s
//! parameters as a format-neutral [`params::ParamSet`]) or directly through [`SceneParts`].

pub mod builtin;
pub mod error;
pub mod mesh_io;
pub mod params;
pub mod serialized;
pub mod xml;

pub use error::SceneError;

use crate::accel::{Accel, Instancing, NO_INSTANCE};
use crate::bsdf::Bsdf;
use crate::camera::Camera;
use crate::film::Filter;
use crate::geometry::{offset_ray_origin, Aabb, Ray, SurfaceInteraction};
use crate::light::{Light, LightSampler};
use crate::medium::Medium;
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
    /// Shape groups (ranges of `shapes`, in group space) and their instances.
    pub instancing: Instancing,
    /// Participating media (shapes' `interior`/`exterior` and `camera_medium` index them).
    pub media: Vec<Medium>,
    /// The medium the camera sits in.
    pub camera_medium: Option<u32>,
}

#[derive(Debug)]
pub struct Scene {
    pub shapes: Vec<Shape>,
    pub bsdfs: Vec<Bsdf>,
    pub lights: Vec<Light>,
    /// Indices of infinite lights (evaluated when a ray escapes).
    pub infinite_lights: Vec<u32>,
    /// Light selection of next-event estimation (infinite lights by count, finite ones by
    /// power: [`LightSampler::next_event`]); every MIS density standing for a next-event
    /// sample uses it.
    pub light_sampler: LightSampler,
    /// Light selection of emission (photons, light subpaths): by power.
    pub emission_sampler: LightSampler,
    pub accel: Accel,
    pub camera: Camera,
    pub filter: Filter,
    pub bounds: Aabb,
    pub center: Vec3,
    pub radius: f32,
    /// Participating media ([`crate::medium`]); empty for a scene without.
    pub media: Vec<Medium>,
    /// The medium camera rays start in.
    pub camera_medium: Option<u32>,
}

impl Scene {
    pub fn new(parts: SceneParts) -> Result<Scene, SceneError> {
        let SceneParts { shapes, bsdfs, mut lights, camera, filter, instancing, media, camera_medium } = parts;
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
            if s.interior.into_iter().chain(s.exterior).any(|m| m as usize >= media.len()) {
                return Err(SceneError::invalid(format!("shape '{}' refers to a missing medium", s.name)));
            }
        }
        if camera_medium.is_some_and(|m| m as usize >= media.len()) {
            return Err(SceneError::invalid("the camera refers to a missing medium"));
        }
        // A shape with the `null` BSDF, no emitter and no medium is invisible: left out of the
        // accelerator, no ray of any estimator (camera, light, photon, shadow, connection) meets
        // it (`bsdf::null`). One with an emitter stays, and its pass-through is a delta vertex;
        // one that bounds a medium stays, an index-matched boundary where the medium changes.
        let accel = Accel::build_instanced(&shapes, &instancing, |i| {
            let s = &shapes[i];
            !(matches!(bsdfs[s.bsdf as usize], Bsdf::Null(_)) && s.light.is_none() && !s.is_medium_transition())
        });
        let bounds = accel.bounds();
        let (center, radius) = if bounds.is_empty() { (Vec3::ZERO, 1.0) } else { bounds.bounding_sphere() };
        let radius = radius.max(1e-3);
        for l in lights.iter_mut() {
            l.set_scene_bounds(center, radius);
        }
        let infinite_lights =
            lights.iter().enumerate().filter(|(_, l)| l.is_infinite()).map(|(i, _)| i as u32).collect();
        let light_sampler = LightSampler::next_event(&lights, &shapes);
        let emission_sampler = LightSampler::power(&lights, &shapes);
        Ok(Scene {
            shapes,
            bsdfs,
            lights,
            infinite_lights,
            light_sampler,
            emission_sampler,
            accel,
            camera,
            filter,
            bounds,
            center,
            radius,
            media,
            camera_medium,
        })
    }

    /// Closest hit along the ray.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(&self.shapes, ray)?;
        let shape = &self.shapes[hit.shape as usize];
        let si = if hit.instance == NO_INSTANCE {
            shape.interaction(ray, hit.t, hit.prim, hit.u, hit.v, hit.shape)
        } else {
            // A group's shape, hit in group space: build the interaction there and carry it
            // to world space (points and tangents by to_world, normals by its inverse
            // transpose; the winding side is the group's, as Mitsuba 3's instances keep it).
            let inst = self.accel.instance(hit.instance);
            let (local, s) = inst.to_group(ray)?;
            let m = &inst.to_world;
            let mut si = shape.interaction(&local, hit.t * s, hit.prim, hit.u, hit.v, hit.shape);
            si.p = m.point(si.p);
            si.t = hit.t;
            si.ng = m.normal(si.ng).normalize();
            let n = m.normal(si.sh_frame.n).normalize();
            si.sh_frame = crate::math::Frame::from_normal_tangent(n, m.vector(si.sh_frame.s));
            si.dp_du = m.vector(si.dp_du);
            si.dp_dv = m.vector(si.dp_dv);
            si.wi = si.sh_frame.to_local(-ray.d);
            si
        };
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

    /// True when anything blocks the segment between the surface point `p` (geometric normal
    /// `ng`) and the point `q` with normal `nq` (zero when `q` is on no surface: a point light,
    /// the camera). Both ends are moved off their own surfaces towards each other and the ray
    /// is aimed between the moved ends (pbrt-v4's `SpawnRayTo` at both ends). Aiming from the
    /// unmoved `p`, as a one-ended offset does, lets the segment's end dip into a convex light
    /// near its silhouette (a small sphere's rim), which then occludes itself. With the far end
    /// on the outer side of `q`'s tangent plane and the near end seeing `q`'s front, the segment
    /// cannot cross a convex surface through `q`.
    #[inline]
    pub fn occluded_to(&self, p: Vec3, ng: Vec3, q: Vec3, nq: Vec3) -> bool {
        let o = offset_ray_origin(p, ng, q - p);
        let target = if nq == Vec3::ZERO { q } else { offset_ray_origin(q, nq, p - q) };
        let to = target - o;
        let len = to.length();
        if !(len > 0.0) || !len.is_finite() {
            return false;
        }
        self.accel.occluded(&self.shapes, &Ray::with_tmax(o, to / len, len * (1.0 - 1e-4)))
    }

    /// Shadow test for a light sample taken from the surface point `p` (normal `ng`): towards
    /// the light point for lights with a position, along `wi` to infinity for the others.
    #[inline]
    pub fn occluded_light(&self, p: Vec3, ng: Vec3, ls: &crate::light::LightSample) -> bool {
        if ls.dist.is_finite() {
            self.occluded_to(p, ng, ls.p, ls.n)
        } else {
            self.occluded(p, ng, ls.wi, f32::INFINITY)
        }
    }

    /// True when the scene has participating media.
    #[inline]
    pub fn has_media(&self) -> bool {
        !self.media.is_empty()
    }

    /// Spawns a ray leaving the surface point in direction `d`.
    #[inline]
    pub fn spawn_ray(si: &SurfaceInteraction, d: Vec3) -> Ray {
        Ray::new(offset_ray_origin(si.p, si.ng, d), d)
    }
}
