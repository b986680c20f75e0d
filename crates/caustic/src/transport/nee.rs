//! Next-event estimation, once for every estimator: choose a light (`Scene::light_sampler`:
//! lights at infinity by count, finite lights by power, or for the unidirectional estimators
//! by their importance at the receiver, [`crate::light::LightSampler`]), a point on it
//! seen from the receiver, weigh the sample with the estimator's own rule and test the segment's
//! visibility ([`super::visibility`]).
//!
//! [`next_event`] draws the light sample and hands the estimator a [`NeeSample`] with every
//! density the estimators' weights need; the estimator returns the unshadowed contribution
//! (BSDF × radiance × its weight / density), and only a non-black contribution pays for the
//! shadow ray, whose transmittance multiplies it. The estimators differ only in that closure:
//! * the path tracer and SPPM's visible points ([`super::sample_light_mis`]): power heuristic
//!   against BSDF sampling (Veach 1997, §9.2.4), `pdf_dir` and `pmf`;
//! * the photon mapper's direct light: no MIS (the gather excludes emitters), f·Le/(pmf·pdf);
//! * the bidirectional family's s = 1 technique: the weight of Georgiev 2012's technical
//!   report, eqs. 39–40, from `pdf_dir`, `pdf_emit`, `cos_light`, `is_delta` and `pmf`.
//!
//! From a medium vertex ([`NeeOrigin::Medium`]) the receiver is a point without a normal and
//! the shadow ray starts in the vertex's medium; from a surface that bounds a medium it starts
//! in the medium on the light's side ([`next_event_in`]).
//!
//! How the point on the light is chosen is the estimator's [`LightStrategy`]: the light's own
//! sampling (spheres by solid angle, environment maps by luminance) for the unidirectional
//! estimators, or uniformly by area for the bidirectional family, whose MIS weights need a
//! density of the light point that does not depend on the receiver (a light subpath's first
//! vertex, report eq. 31).

use super::visibility::{transmittance_in, transmittance_to_infinity_in, SegmentEnd};
use crate::geometry::SurfaceInteraction;
use crate::light::{Light, Receiver};
use crate::math::{warp, Color, Sampler, INV_PI, PI};
use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// How next-event estimation chooses the point on the chosen light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightStrategy {
    /// [`Light::sample_li`]: the lowest-variance density each light offers (spheres by solid
    /// angle); every light kind. The path tracer, SPPM, the photon mapper.
    Native,
    /// Area lights uniformly by area (density 1/A whatever the receiver), point and spot lights
    /// at their position, lights at infinity as `Native` (their emission samples directions
    /// with the same density): the bidirectional family.
    Area,
}

/// One light sample of next-event estimation, as seen from the receiver.
#[derive(Clone, Copy, Debug)]
pub struct NeeSample {
    /// Index of the light in `Scene::lights` and the probability of having chosen it
    /// (`Scene::light_sampler`).
    pub light: usize,
    pub pmf: f32,
    /// The probability that emission chooses the same light (`Scene::emission_sampler`):
    /// `pdf_emit`'s selection factor.
    pub emission_pmf: f32,
    /// The point on the light and its geometric normal (zero for point and spot lights and
    /// lights at infinity).
    pub p: Vec3,
    pub n: Vec3,
    /// Unit direction from the receiver towards the light, and the distance (infinite for
    /// lights at infinity).
    pub wi: Vec3,
    pub dist: f32,
    /// Radiance arriving along −`wi`. The estimate of the light's contribution is
    /// `radiance / (pmf · pdf_dir)`; for delta lights `pdf_dir` is a convention, not a density:
    /// [`LightStrategy::Native`] puts the 1/d² of a point light into `radiance` with
    /// `pdf_dir` = 1 (pbrt's), [`LightStrategy::Area`] returns the intensity with
    /// `pdf_dir` = d² (the technical report's, which its MIS weights expect).
    pub radiance: Color,
    /// Solid-angle density of choosing `wi` from the receiver, before `pmf`.
    pub pdf_dir: f32,
    /// Density of the light emitting the same ray the other way (position × direction, as
    /// [`Light::sample_emission`] samples it), before `pmf`: what the bidirectional MIS weights
    /// compare against.
    pub pdf_emit: f32,
    /// |cos| at the light between its normal and −`wi` (1 for lights without a normal).
    pub cos_light: f32,
    /// Delta in position or direction: BSDF sampling cannot find this light.
    pub is_delta: bool,
    /// The light has a position (a finite segment ends on it).
    pub is_finite: bool,
}

impl NeeSample {
    /// pmf · pdf_dir: the density the contribution is divided by.
    #[inline]
    pub fn pdf(&self) -> f32 {
        self.pmf * self.pdf_dir
    }
}

/// Next-event estimation at `si`: chooses a light (`Scene::light_sampler`) and a point on it by `strategy`,
/// calls `contribution` with the sample (the estimator's BSDF value, weight and division by
/// the density; it returns black to skip the sample), and returns that contribution times the
/// transmittance of the segment to the light (black when it is blocked; no shadow ray for a
/// black contribution). Consumes one 1D and one 2D sample whether or not the scene has lights,
/// so that sample streams stay aligned. The receiver is taken to be in vacuum (no medium
/// before a medium boundary): [`next_event_in`] is the medium-aware form.
#[inline]
pub fn next_event(
    scene: &Scene,
    si: &SurfaceInteraction,
    strategy: LightStrategy,
    sampler: &mut Sampler,
    contribution: impl FnOnce(&NeeSample) -> Color,
) -> Color {
    next_event_in(scene, NeeOrigin::Surface(si), None, strategy, sampler, contribution)
}

/// Where next-event estimation starts: a surface vertex, or a scattering vertex in a medium (a
/// point with no normal).
#[derive(Clone, Copy, Debug)]
pub enum NeeOrigin<'a> {
    Surface(&'a SurfaceInteraction),
    Medium(Vec3),
}

/// [`next_event`] from a surface or medium vertex, with `medium` the medium the walk is in at
/// the vertex. The shadow ray's transmittance is [`transmittance_in`]: through media and
/// index-matched boundaries. At a surface that bounds a medium the shadow ray starts in the
/// medium on the side it leaves towards the light (`Shape::target_medium` of the light's
/// direction), not in the medium the walk arrived in: Mitsuba 3 issue #538 (a surface's NEE
/// ignoring the medium on its far side, or attenuating a light outside by the medium inside).
#[inline]
pub fn next_event_in(
    scene: &Scene,
    origin: NeeOrigin,
    medium: Option<u32>,
    strategy: LightStrategy,
    sampler: &mut Sampler,
    contribution: impl FnOnce(&NeeSample) -> Color,
) -> Color {
    let u_light = sampler.next_1d();
    let u = sampler.next_2d();
    let p = match origin {
        NeeOrigin::Surface(si) => si.p,
        NeeOrigin::Medium(p) => p,
    };
    // The unidirectional estimators choose the light by its importance at the receiver; the
    // bidirectional family by the receiver-free rule its MIS weights assume.
    let chosen = match strategy {
        LightStrategy::Native => {
            let receiver = match origin {
                NeeOrigin::Surface(si) => scene.receiver(si),
                NeeOrigin::Medium(p) => Receiver::point(p),
            };
            scene.light_sampler.sample_at(&receiver, u_light)
        }
        LightStrategy::Area => scene.light_sampler.sample(u_light),
    };
    let Some((light, pmf, _)) = chosen else {
        return Color::BLACK;
    };
    let Some(s) = sample_light(scene, light, pmf, p, strategy, u) else {
        return Color::BLACK;
    };
    let c = contribution(&s);
    if c.is_black() {
        return Color::BLACK;
    }
    let (from, medium) = match origin {
        NeeOrigin::Surface(si) => {
            (SegmentEnd::surface(si), scene.shapes[si.shape as usize].target_medium(si.winding_normal(), s.wi, medium))
        }
        NeeOrigin::Medium(p) => (SegmentEnd::point(p), medium),
    };
    let tr = if s.is_finite {
        transmittance_in(scene, from, SegmentEnd { p: s.p, n: s.n }, medium, sampler)
    } else {
        transmittance_to_infinity_in(scene, from, s.wi, medium, sampler)
    };
    if tr.is_black() {
        return Color::BLACK;
    }
    c * tr
}

/// The point on light `light` (chosen with probability `pmf`) that `strategy` picks from the
/// receiver at `p` with the 2D sample `u`; `None` for no sample (zero density or radiance,
/// the back of a one-sided emitter).
#[inline]
pub fn sample_light(
    scene: &Scene,
    light_index: usize,
    pmf: f32,
    p: Vec3,
    strategy: LightStrategy,
    u: Vec2,
) -> Option<NeeSample> {
    let light = &scene.lights[light_index];
    match strategy {
        LightStrategy::Native => sample_light_native(scene, light, light_index, pmf, p, u),
        LightStrategy::Area => sample_light_area(scene, light, light_index, pmf, p, u),
    }
}

/// [`Light::sample_li`] as a [`NeeSample`].
#[inline]
fn sample_light_native(
    scene: &Scene,
    light: &Light,
    light_index: usize,
    pmf: f32,
    p: Vec3,
    u: Vec2,
) -> Option<NeeSample> {
    let ls = light.sample_li(&scene.shapes, p, u)?;
    if !(ls.pdf > 0.0) || ls.radiance.is_black() {
        return None;
    }
    let cos_light = if ls.n == Vec3::ZERO { 1.0 } else { ls.n.dot(-ls.wi).abs() };
    Some(NeeSample {
        light: light_index,
        pmf,
        emission_pmf: scene.emission_sampler.pmf(light_index),
        p: ls.p,
        n: ls.n,
        wi: ls.wi,
        dist: ls.dist,
        radiance: ls.radiance,
        pdf_dir: ls.pdf,
        pdf_emit: emission_pdf(scene, light, ls.n, cos_light, -ls.wi, ls.pdf),
        cos_light,
        is_delta: ls.is_delta,
        is_finite: ls.dist.is_finite(),
    })
}

/// SmallVCM's `Illuminate` for our lights (area lights uniformly by area; point and spot
/// lights with the report's convention for `pdf_dir`, [`NeeSample::radiance`]; lights at
/// infinity by their own sampling, the density their emission samples directions with:
/// uniform for `constant`, by luminance for `envmap`, 1 for `directional`, with cos_light = 1
/// as SmallVCM's background and directional lights).
#[inline]
fn sample_light_area(
    scene: &Scene,
    light: &Light,
    light_index: usize,
    pmf: f32,
    p: Vec3,
    u: Vec2,
) -> Option<NeeSample> {
    let s = match light {
        Light::Area(a) => {
            let shape = &scene.shapes[a.shape as usize];
            let ps = shape.sample_position(u);
            let to = ps.p - p;
            let dist2 = to.length_squared();
            if !(dist2 > 0.0) || !(ps.pdf > 0.0) {
                return None;
            }
            let dist = dist2.sqrt();
            let wi = to / dist;
            let cos_light = ps.n.dot(-wi);
            if !(cos_light > 0.0) {
                return None;
            }
            let radiance = light.radiance_area(ps.n, ps.tex_point(a.shape), -wi);
            NeeSample {
                light: light_index,
                pmf,
                emission_pmf: scene.emission_sampler.pmf(light_index),
                p: ps.p,
                n: ps.n,
                wi,
                dist,
                radiance,
                pdf_dir: ps.pdf * dist2 / cos_light,
                pdf_emit: ps.pdf * cos_light * INV_PI,
                cos_light,
                is_delta: false,
                is_finite: true,
            }
        }
        Light::Point(_) | Light::Spot(_) | Light::Projector(_) => {
            // Delta positions: the report's convention puts 1/d² into pdf_dir and returns the
            // intensity.
            let position = light.delta_position()?;
            let to = position - p;
            let dist2 = to.length_squared();
            if !(dist2 > 0.0) {
                return None;
            }
            let dist = dist2.sqrt();
            let wi = to / dist;
            let radiance = light.intensity_towards(-wi);
            if radiance.is_black() {
                return None;
            }
            let pdf_emit = light.pdf_emission_direction(-wi);
            NeeSample {
                light: light_index,
                pmf,
                emission_pmf: scene.emission_sampler.pmf(light_index),
                p: position,
                n: Vec3::ZERO,
                wi,
                dist,
                radiance,
                pdf_dir: dist2,
                pdf_emit,
                cos_light: 1.0,
                is_delta: true,
                is_finite: true,
            }
        }
        Light::Directional(_) | Light::Constant(_) | Light::Envmap(_) => {
            return sample_light_native(scene, light, light_index, pmf, p, u)
        }
    };
    if s.radiance.is_black() || !(s.pdf_dir > 0.0) {
        return None;
    }
    Some(s)
}

/// Density with which [`Light::sample_emission`] emits the ray leaving the light point (normal
/// `n`, |cos| `cos_light`) in direction `d` (away from the light), before the light-selection
/// pmf; `pdf_li` is the solid-angle density [`Light::sample_li`] gave the same direction (the
/// environment map samples emission directions as it samples next-event directions).
#[inline]
pub fn emission_pdf(scene: &Scene, light: &Light, n: Vec3, cos_light: f32, d: Vec3, pdf_li: f32) -> f32 {
    let disk = |radius: f32| 1.0 / (PI * radius * radius);
    match light {
        Light::Area(a) => {
            if n.dot(d) > 0.0 {
                scene.shapes[a.shape as usize].pdf_position() * cos_light * INV_PI
            } else {
                0.0
            }
        }
        Light::Point(_) | Light::Spot(_) | Light::Projector(_) => light.pdf_emission_direction(d),
        Light::Directional(l) => disk(l.scene_radius),
        Light::Constant(l) => disk(l.scene_radius) * warp::uniform_sphere_pdf(),
        // The map's emission origin is on the disk of the scene's bounding sphere.
        Light::Envmap(e) => disk(e.scene_radius) * pdf_li,
    }
}
