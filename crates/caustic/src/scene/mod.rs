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

use crate::accel::{Accel, Hit, Instancing, NO_INSTANCE};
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
    /// Per light: the medium a light path leaving it starts in, for lights with one position
    /// (point, spot, projector: [`Scene::medium_at`] of the position, found once); `None` for
    /// the others (area lights find theirs per emitted ray, lights at infinity start outside
    /// every shape: in vacuum).
    pub light_media: Vec<Option<u32>>,
    /// The medium of points no medium boundary encloses: the camera's medium when the camera
    /// sits in a medium without a boundary around it (Mitsuba 3 lets a sensor reference a
    /// medium that fills the scene), else vacuum.
    pub outer_medium: Option<u32>,
}

/// At most this many surfaces are crossed by a [`Scene::medium_at`] probe before it gives up
/// (and answers the outer medium).
const MEDIUM_PROBE_MAX_CROSSINGS: u32 = 256;

impl Scene {
    pub fn new(parts: SceneParts) -> Result<Scene, SceneError> {
        let SceneParts { mut shapes, bsdfs, mut lights, camera, filter, instancing, media, camera_medium } = parts;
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
        for s in shapes.iter_mut() {
            // Only BSDFs (their textures) and area emitters (their radiance) read a hit's uv.
            let light_reads_uv = match s.light.map(|l| lights.get(l as usize)) {
                None => false,
                Some(Some(Light::Area(a))) => a.radiance.reads_uv(),
                Some(_) => true,
            };
            s.uv_needed = s.uv_needed && (bsdfs[s.bsdf as usize].reads_uv() || light_reads_uv);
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
            light_media: Vec::new(),
            outer_medium: None,
        }
        .with_light_media())
    }

    /// Fills `outer_medium` and `light_media` (a probe ray each; nothing without media).
    fn with_light_media(mut self) -> Scene {
        if self.media.is_empty() {
            self.light_media = vec![None; self.lights.len()];
            return self;
        }
        let cam = self.camera.position();
        self.outer_medium = match self.probe_boundary(cam) {
            None => self.camera_medium,
            Some(_) => None,
        };
        self.light_media = self.lights.iter().map(|l| l.delta_position().and_then(|p| self.medium_at(p))).collect();
        self
    }

    /// The medium the point `p` lies in (`None`: vacuum), as the walk would see it arriving
    /// there: the first surface that bounds a medium along a probe ray from `p` decides, by
    /// its winding and the probe's direction (`Shape::target_medium` of the direction back
    /// towards `p`); surfaces that bound no medium are crossed. A point no boundary encloses
    /// lies in [`Scene::outer_medium`]. Used where a light path starts at a point that no
    /// scene element names the medium of (Mitsuba 3 needs none there: its volpath never
    /// starts a path at an emitter).
    pub fn medium_at(&self, p: Vec3) -> Option<u32> {
        if self.media.is_empty() {
            return None;
        }
        self.probe_boundary(p).unwrap_or(self.outer_medium)
    }

    /// `Some(medium on p's side)` of the first medium boundary along the probe ray, `None`
    /// when the probe leaves the scene (or crosses too many surfaces) without meeting one.
    fn probe_boundary(&self, p: Vec3) -> Option<Option<u32>> {
        // An irrational direction: a probe along an axis would graze axis-aligned walls.
        let d = Vec3::new(0.284_268, 0.913_327, 0.291_502).normalize();
        let mut ray = Ray::new(p, d);
        for _ in 0..MEDIUM_PROBE_MAX_CROSSINGS {
            let si = self.intersect(&ray)?;
            let shape = &self.shapes[si.shape as usize];
            if shape.is_medium_transition() {
                return Some(shape.target_medium(si.winding_normal(), -d, None));
            }
            ray = Ray::new(offset_ray_origin(si.p, si.ng, d), d);
        }
        None
    }

    /// Closest hit along the ray. Its `uv` is filled in for shapes whose BSDF or emitter reads
    /// it ([`Shape::uv_needed`]); [`Scene::intersect_with_uv`] fills it in everywhere.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        self.closest_hit_with(ray, false)
    }

    /// Closest hit along the ray with its `uv` on every shape (for output that shows it, such
    /// as the `aov` integrator's `uv` channel).
    pub fn intersect_with_uv(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        self.closest_hit_with(ray, true)
    }

    /// The closest hit's distance, shape and primitive only, without its
    /// [`SurfaceInteraction`]: for callers that may not need the interaction (a free flight
    /// in a medium mostly ends before the surface), which then build it with
    /// [`Scene::hit_interaction`]. `scene.intersect(ray)` is
    /// `scene.closest_hit(ray).and_then(|h| scene.hit_interaction(ray, &h))`.
    #[inline]
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.accel.intersect(&self.shapes, ray)
    }

    /// The interaction of the hit `hit` of [`Scene::closest_hit`] along the same ray (`None`
    /// where it is not finite: degenerate geometry, which [`Scene::intersect`] treats as a miss).
    #[inline]
    pub fn hit_interaction(&self, ray: &Ray, hit: &Hit) -> Option<SurfaceInteraction> {
        self.interaction_at(ray, hit, false)
    }

    #[inline]
    fn closest_hit_with(&self, ray: &Ray, with_uv: bool) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(&self.shapes, ray)?;
        self.interaction_at(ray, &hit, with_uv)
    }

    #[inline]
    fn interaction_at(&self, ray: &Ray, hit: &Hit, with_uv: bool) -> Option<SurfaceInteraction> {
        let shape = &self.shapes[hit.shape as usize];
        let si = if hit.instance == NO_INSTANCE {
            shape.interaction(ray, hit.t, hit.prim, hit.u, hit.v, hit.shape, with_uv)
        } else {
            // A group's shape, hit in group space: build the interaction there and carry it
            // to world space (points and tangents by to_world, normals by its inverse
            // transpose; the winding side is the group's, as Mitsuba 3's instances keep it).
            let inst = self.accel.instance(hit.instance);
            let (local, s) = inst.to_group(ray)?;
            let m = &inst.to_world;
            let mut si = shape.interaction(&local, hit.t * s, hit.prim, hit.u, hit.v, hit.shape, with_uv);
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

    /// The surface vertex `si` as light selection sees it ([`crate::light::Receiver`]): its
    /// geometric normal turned to the side the path arrived from, one-sided when its BSDF
    /// only reflects.
    #[inline]
    pub fn receiver(&self, si: &SurfaceInteraction) -> crate::light::Receiver {
        let towards_prev = si.sh_frame.to_world(si.wi);
        let n = if si.ng.dot(towards_prev) < 0.0 { -si.ng } else { si.ng };
        let one_sided = !self.bsdfs[self.shapes[si.shape as usize].bsdf as usize]
            .flags()
            .intersects(crate::bsdf::BsdfFlags::TRANSMISSION);
        crate::light::Receiver { p: si.p, n, one_sided }
    }

    /// True when the scene has participating media.
    #[inline]
    pub fn has_media(&self) -> bool {
        !self.media.is_empty()
    }

    /// Warnings about the media after a render: one per heterogeneous medium in which a
    /// density lookup exceeded its majorant (delta and ratio tracking are then biased:
    /// darker in the medium's denser parts), naming the medium and the count. The CLI
    /// prints them after the render.
    pub fn medium_warnings(&self) -> Vec<String> {
        self.media
            .iter()
            .filter_map(|m| match &m.kind {
                crate::medium::MediumKind::Heterogeneous(h) if h.majorant_violations() > 0 => Some(format!(
                    "medium '{}': {} density lookups exceeded the majorant grid (free-flight sampling and transmittance are biased there); the volume's 'max_value' is below its data or the grid misses a peak",
                    m.name,
                    h.majorant_violations()
                )),
                _ => None,
            })
            .collect()
    }

    /// Spawns a ray leaving the surface point in direction `d`.
    #[inline]
    pub fn spawn_ray(si: &SurfaceInteraction, d: Vec3) -> Ray {
        Ray::new(offset_ray_origin(si.p, si.ng, d), d)
    }
}
