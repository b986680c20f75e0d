//! Emission sampling, once for every light path: the photon tracer's paths
//! ([`crate::photon::tracer`], its unprojected stream), the light subpaths of the
//! bidirectional family (light tracing, BDPT, VCM and its BPM / PPM modes).
//!
//! [`sample_emission`] chooses a light in proportion to power (`Scene::emission_sampler`), a ray leaving it
//! ([`crate::light::Light::sample_emission`]) and returns an [`EmissionRecord`]: the ray, the
//! flux its path starts with, and the densities the bidirectional MIS quantities start from
//! (Georgiev 2012's technical report, eqs. 31–33). What a light subpath does with them is the
//! estimator's: the photon tracer keeps the flux, VCM also sets dVCM, dVC and dVM.
//! (The caustic map's projected emission, towards specular shapes only, is the photon
//! layer's own: [`crate::photon::projection`].)

use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::Scene;
use glam::Vec3;

/// A ray leaving a light, chosen with the light.
#[derive(Clone, Copy, Debug)]
pub struct EmissionRecord {
    /// Index of the light in `Scene::lights` and the probability of having chosen it
    /// (`Scene::emission_sampler`).
    pub light: usize,
    pub pmf: f32,
    /// The probability that next-event estimation chooses the same light
    /// (`Scene::light_sampler`): p_direct's selection factor.
    pub nee_pmf: f32,
    /// The first segment (its origin already offset off an area light's surface).
    pub ray: Ray,
    /// Normal at the origin (zero for point and spot lights; the direction of travel for
    /// lights at infinity, whose origin is on a disk facing the scene).
    pub n: Vec3,
    /// Φ₀ = Le·|cos θ| / (pdf_pos · pdf_dir · pmf): the flux the path starts with (the
    /// estimator divides by the number of paths).
    pub flux: Color,
    /// Densities of the origin (area measure, 1 for a delta position) and of the direction
    /// (solid angle, 1 for a delta direction), before `pmf`.
    pub pdf_pos: f32,
    pub pdf_dir: f32,
    /// |cos θ| between the normal at the origin and the direction (1 for a delta position).
    pub cos_light: f32,
    /// Delta in position (point, spot) or in direction (directional).
    pub delta_pos: bool,
    pub delta_dir: bool,
    /// The light has a position (the first segment's length enters the MIS quantities).
    pub is_finite: bool,
    /// The medium the first segment travels in (`Scene::light_media` for lights with one
    /// position, `Scene::medium_at` of the offset origin for area lights, vacuum for lights
    /// at infinity): a light path's [`super::SubpathState::medium`].
    pub medium: Option<u32>,
}

impl EmissionRecord {
    /// Delta in position or direction: no camera path can hit this light.
    #[inline]
    pub fn is_delta(&self) -> bool {
        self.delta_pos || self.delta_dir
    }

    /// p_emit: the density of the emitted ray, position × direction × pmf (report eq. 31's
    /// p₀ · p→).
    #[inline]
    pub fn emission_pdf_w(&self) -> f32 {
        self.pdf_pos * self.pdf_dir * self.pmf
    }

    /// p_direct: the density with which next-event estimation in the bidirectional family
    /// ([`super::LightStrategy::Area`]) picks the same light point, × its selection
    /// probability (`nee_pmf`, not the emission `pmf`). Finite lights: the
    /// area density of the point (1 for a delta position, by the report's convention).
    /// Lights at infinity have no area measure: the solid-angle density of the direction
    /// (SmallVCM's background light "lies about the pdf being in area measure"; 1 for a
    /// directional light), and the first segment's length then stays out of dVCM
    /// ([`super::mis::on_hit`]).
    #[inline]
    pub fn direct_pdf_a(&self) -> f32 {
        if self.is_finite {
            self.pdf_pos * self.nee_pmf
        } else {
            self.pdf_dir * self.nee_pmf
        }
    }
}

/// What a camera subpath's MIS weight needs when it leaves the scene along `dir` and finds the
/// light at infinity `light` (report eq. 43's quantities for a background light, as SmallVCM's
/// `BackgroundLight::GetRadiance`): (p_direct, p_emit), each × its own selection probability:
/// the solid-angle density with which next-event estimation chooses `dir` (the direction
/// towards the light) × `Scene::light_sampler`'s pmf, and the density of the light emitting
/// the ray back along −`dir` from the scene's disk × `Scene::emission_sampler`'s.
#[inline]
pub fn escaped_pdfs(scene: &Scene, light: usize, dir: Vec3) -> (f32, f32) {
    let l = &scene.lights[light];
    let pdf_li = l.pdf_li(&scene.shapes, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, dir);
    let pdf_emit = super::nee::emission_pdf(scene, l, -dir, 1.0, -dir, pdf_li);
    (pdf_li * scene.light_sampler.pmf(light), pdf_emit * scene.emission_sampler.pmf(light))
}

/// Chooses a light by power (one 1D sample) and a ray leaving it (a 2D sample for the position,
/// one for the direction, consumed in that order). `None` when the scene has no light with
/// power, or the sample has zero density or carries no valid flux (the path is emitted and
/// carries nothing).
#[inline]
pub fn sample_emission(scene: &Scene, sampler: &mut Sampler) -> Option<EmissionRecord> {
    let (light, pmf, _) = scene.emission_sampler.sample(sampler.next_1d())?;
    let u_pos = sampler.next_2d();
    let u_dir = sampler.next_2d();
    let l = &scene.lights[light];
    let es = l.sample_emission(&scene.shapes, u_pos, u_dir)?;
    if !(es.pdf_pos > 0.0) || !(es.pdf_dir > 0.0) {
        return None;
    }
    let flux = es.weight / pmf;
    if !flux.is_valid() || flux.is_black() {
        return None;
    }
    Some(EmissionRecord {
        light,
        pmf,
        nee_pmf: scene.light_sampler.pmf(light),
        ray: es.ray,
        n: es.n,
        flux,
        pdf_pos: es.pdf_pos,
        pdf_dir: es.pdf_dir,
        cos_light: if es.delta_pos { 1.0 } else { es.n.dot(es.ray.d).abs() },
        delta_pos: es.delta_pos,
        delta_dir: es.delta_dir,
        is_finite: !l.is_infinite(),
        medium: emission_medium(scene, light, &es.ray),
    })
}

/// The medium a light path from `light` starting with `ray` travels in first (see
/// [`EmissionRecord::medium`]); shared with the caustic map's projected emission.
#[inline]
pub fn emission_medium(scene: &Scene, light: usize, ray: &Ray) -> Option<u32> {
    if scene.media.is_empty() {
        return None;
    }
    let l = &scene.lights[light];
    if l.is_infinite() {
        None
    } else if l.delta_position().is_some() {
        scene.light_media[light]
    } else {
        scene.medium_at(ray.o)
    }
}
