//! The transport layer (issue 15): the shared random walk: one function, [`walk`], produces the path tracer's paths, the
//! camera ([`TransportMode::Radiance`]) and light ([`TransportMode::Importance`]) subpaths of
//! the bidirectional family (light tracing, BDPT, VCM and its BPM / PPM modes), the eye paths
//! of the progressive photon mappers (ppm, sppm, pppm: to the first non-specular vertex) and
//! every photon path (the photon mapper's maps and the progressive passes, with Jensen's
//! roulette, [`Roulette::Albedo`]) and the photon mapper's camera paths and final-gather rays
//! (through specular chains to the first non-specular surface). With
//! `WalkSettings::mis` it also carries the recursive MIS
//! quantities of Georgiev et al. 2012 ("Light transport simulation with vertex connection and
//! merging", and its technical report "Implementing vertex connection and merging"): dVCM,
//! dVC and dVM (tech. report eqs. 31–38, 44–49). The weights of every technique are then
//! computed from the two subpaths' quantities at the vertices being joined, never by walking
//! a path again ([`mis`]).
//!
//! The other building blocks every estimator shares: [`nee`], next-event estimation (a light
//! sample record with every density the estimators' weights need, and the shadow ray);
//! [`emission`], the start of every light path (photon and light subpaths); [`visibility`],
//! the transmittance of a segment between two vertices.
//!
//! Conventions (those of the technical report):
//! * `mis(x)` is x^β (β = 2: power heuristic, β = 1: balance heuristic);
//! * cosines in the MIS quantities are geometric (|n_g · ω|), so that every technique uses the
//!   same density for the same path; the contributions themselves use the BSDFs' own shading
//!   cosines;
//! * η_VCM = π r² N_L, with N_L the number of light subpaths per iteration; vertex connection
//!   enters weights as 1/η_VCM (`vc_weight`), merging as η_VCM (`vm_weight`), either set to 0
//!   when that family of techniques is off.
//!
//! Russian roulette is not part of the MIS densities (weights of all techniques for a path
//! still sum to one, which is all unbiasedness needs); it only adds variance where it fires.
//!
//! **The walk's shape, and where media go** (no medium exists yet; the shape is there so that
//! adding them changes the walk's body, not its callers' structure):
//! * every traced segment is reported to `on_segment` as a [`Segment`]: origin, direction,
//!   the distance to the next surface, the sampled collision distance, how it ended
//!   ([`SegmentEnding`]), the medium it crossed ([`SubpathState::medium`], `None` = vacuum, the
//!   only value today) and the throughput carried along it. A ray that leaves the scene is the
//!   segment that ended [`SegmentEnding::Escaped`] (what `on_miss` used to be). Light subpaths
//!   will leave photon beams from these segments (Jarosz et al. 2011, "A comprehensive theory
//!   of volumetric radiance estimation using photon points and beams");
//! * with media the walk samples a collision distance in the segment's medium (delta /
//!   ratio tracking against a majorant); a collision before the surface ends the segment in
//!   the medium (a new `SegmentEnding::Medium`), the throughput takes the distance-sampling
//!   weight, and the vertex handed to `on_vertex` is a medium vertex (a new
//!   `Vertex::Medium`, with the phase function in place of the BSDF). Today every segment
//!   reaches the next surface (`t_collision == t_surface`) and every vertex is
//!   [`Vertex::Surface`]; the callers destructure it with an irrefutable `let`, which the
//!   medium variant will turn into a compile error at each estimator that must decide what a
//!   medium vertex means for it;
//! * the MIS quantities take, per segment, a distance-sampling density factor besides the
//!   solid-angle densities and the cosines ([`mis::DistanceDensity`]: the forward density of
//!   the segment's end, σ_t·T at a medium collision or T through a medium to a surface, and
//!   the reverse one of its start; 1 and 1 in vacuum, so multiplying by them changes no bit
//!   today). The volumetric MIS follows Křivánek et al. 2014 ("Unifying points, beams, and
//!   paths in volumetric light transport simulation"); a medium vertex's "cosine" is 1;
//! * visibility between vertices is a transmittance ([`visibility`]), so connections and
//!   next-event estimation through media need no change in the estimators.

pub mod emission;
pub mod mis;
pub mod nee;
pub mod visibility;

pub use emission::{sample_emission, EmissionRecord};
pub use mis::MisConsts;
pub use nee::{next_event, LightStrategy, NeeSample};
pub use visibility::{transmittance, transmittance_to_infinity, SegmentEnd};

use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler};
use crate::scene::Scene;
use glam::Vec3;

/// The state of a subpath between two vertices: the next ray and the MIS quantities.
#[derive(Clone, Copy, Debug)]
pub struct SubpathState {
    /// Origin of the next segment (already offset off the surface).
    pub origin: Vec3,
    /// Unit direction of the next segment.
    pub dir: Vec3,
    /// Camera paths: radiance weight; light paths: flux weight (Le·cos / (pdf · pmf) times
    /// the BSDF weights so far).
    pub throughput: Color,
    /// Segments so far, counting the one about to be traced (1 for the first ray).
    pub path_length: u32,
    /// The light subpath started on a finite light (the first segment's length enters dVCM).
    pub is_finite_light: bool,
    /// Every scattering so far was a delta lobe (camera paths: emission then needs no MIS in
    /// merging-only modes).
    pub specular_path: bool,
    pub d_vcm: f32,
    pub d_vc: f32,
    pub d_vm: f32,
    /// Largest channel of the throughput at the start (Russian roulette compares against it).
    pub rr_reference: f32,
    /// The vertex the current segment leaves (not offset; the camera's position at first).
    pub last_p: Vec3,
    /// Solid-angle density of the BSDF sample that chose `dir` (1 for the first segment),
    /// and whether that lobe was delta: what the path tracer's emission MIS needs.
    pub last_pdf: f32,
    pub last_delta: bool,
    /// Radiance transport: Π η² over refractions (Russian roulette divides it out, as
    /// Mitsuba 3 does); 1 for importance transport.
    pub eta_scale: f32,
    /// Far end of the next segment (a camera's far clip for the first ray; then ∞).
    pub tmax: f32,
    /// The medium the next segment travels in (`None`: vacuum, the only value until media
    /// exist).
    pub medium: Option<u32>,
}

impl SubpathState {
    /// A subpath about to trace its first segment from `origin` along `dir`, with zero MIS
    /// quantities (callers set them with [`mis::light_start`] / [`mis::camera_start`]).
    pub fn new(origin: Vec3, dir: Vec3, throughput: Color) -> SubpathState {
        SubpathState {
            origin,
            dir,
            throughput,
            path_length: 1,
            is_finite_light: true,
            specular_path: true,
            d_vcm: 0.0,
            d_vc: 0.0,
            d_vm: 0.0,
            rr_reference: throughput.max_component().max(1e-30),
            last_p: origin,
            last_pdf: 1.0,
            last_delta: true,
            eta_scale: 1.0,
            tmax: f32::INFINITY,
            medium: None,
        }
    }
}

/// A scattering vertex of a walk, as its callback sees it: a surface vertex today; with media
/// also a medium vertex (module documentation).
#[derive(Clone, Copy, Debug)]
pub enum Vertex<'a> {
    Surface(SurfaceVertex<'a>),
}

/// A vertex on a surface: the hit and the BSDF there.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceVertex<'a> {
    pub si: &'a SurfaceInteraction,
    pub bsdf: &'a Bsdf,
}

/// How a traced segment ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentEnding {
    /// At the next surface (a [`Vertex::Surface`] follows).
    Surface,
    /// Nothing within the segment's reach: the ray left the scene (or passed the camera's far
    /// clip); the walk ends [`WalkEnd::Escaped`].
    Escaped,
}

/// One traced segment of a walk, reported to the segment callback before the vertex it ends
/// at (module documentation).
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    /// Origin (offset off the surface it leaves) and unit direction.
    pub origin: Vec3,
    pub dir: Vec3,
    /// Distance to the next surface along the ray (infinite when it escapes).
    pub t_surface: f32,
    /// The sampled collision distance in the segment's medium: equal to `t_surface` when the
    /// segment reaches the surface (always, today: no media).
    pub t_collision: f32,
    pub ending: SegmentEnding,
    /// The medium the segment crosses (`None`: vacuum, the only value today).
    pub medium: Option<u32>,
    /// The throughput carried along the segment (before the weight of anything at its end).
    pub throughput: Color,
}

/// What the per-vertex callback of [`walk`] tells the walk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visit {
    /// Sample the BSDF and go on.
    Continue,
    /// End the subpath here.
    Stop,
}

/// Settings of one walk.
#[derive(Clone, Copy, Debug)]
pub struct WalkSettings {
    pub mode: TransportMode,
    /// The walk samples no further scattering once `path_length >= max_scatter_length`.
    pub max_scatter_length: u32,
    /// Russian roulette starts once `path_length > rr_depth`.
    pub rr_depth: u32,
    /// Carry the MIS quantities (bidirectional methods); the path tracer, whose MIS needs only
    /// `last_pdf`, turns this off and saves the reverse densities.
    pub mis: bool,
    pub roulette: Roulette,
    /// Whether a pass-through (mask `NULL` lobe) counts as a vertex: it lengthens the path and
    /// may end it by Russian roulette (the MIS walks, which treat it as a delta vertex). The
    /// photon tracer counts only real scattering (`false`).
    pub null_is_vertex: bool,
}

impl WalkSettings {
    /// The walk of the path tracer and the bidirectional family: Mitsuba 3's roulette, mask
    /// pass-throughs counted as vertices.
    pub fn new(mode: TransportMode, max_scatter_length: u32, rr_depth: u32, mis: bool) -> WalkSettings {
        WalkSettings { mode, max_scatter_length, rr_depth, mis, roulette: Roulette::Throughput, null_is_vertex: true }
    }
}

/// Russian roulette rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Roulette {
    /// Mitsuba 3: survival ∝ throughput · η² relative to the starting throughput, capped at
    /// 0.95 (camera paths and the bidirectional family).
    Throughput,
    /// Jensen 2001, §5.2: survival = the scattering's albedo, max(Φ·w) / max(Φ) capped at 1,
    /// so a surviving photon keeps its flux (photon maps prefer photons of equal power).
    Albedo,
    /// Survival ∝ throughput relative to the starting throughput, capped at 0.95, without
    /// Mitsuba's η² (the photon mapper's camera paths through long specular chains).
    Plain,
}

/// Why a walk ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WalkEnd {
    /// A ray left the scene (after `on_segment` saw it end [`SegmentEnding::Escaped`]).
    Escaped,
    /// `on_vertex` returned [`Visit::Stop`].
    Stopped,
    /// `path_length` reached `max_scatter_length`.
    MaxLength,
    /// No BSDF sample, Russian roulette, a zero or invalid throughput, or (with MIS) a
    /// grazing hit or zero density: the subpath's flux was absorbed.
    Absorbed,
}

/// The light-sampling half of next-event estimation for the unidirectional estimators (path
/// tracer, SPPM's visible points) on [`next_event`]: one light chosen by power, one point on
/// it by the light's own sampling, weighted
/// against BSDF sampling with the power heuristic (Veach 1997, §9.2.4); radiance arriving at
/// `si` and leaving towards `si.wi`, for a unit throughput. Consumes one 1D and one 2D sample
/// whether or not the scene has lights.
#[inline]
pub fn sample_light_mis(scene: &Scene, si: &SurfaceInteraction, bsdf: &Bsdf, sampler: &mut Sampler) -> Color {
    next_event(scene, si, LightStrategy::Native, sampler, |ls| {
        let f = bsdf.eval(TransportMode::Radiance, si, ls.wi);
        if f.is_black() {
            return Color::BLACK;
        }
        let pdf_light = ls.pdf();
        let w = if ls.is_delta {
            1.0
        } else {
            crate::math::power_heuristic(pdf_light, bsdf.pdf(TransportMode::Radiance, si, ls.wi))
        };
        f * ls.radiance * (w / pdf_light)
    })
}

/// The camera ray `ray` continued through every area emitter it meets (Mitsuba 3's
/// `skip_area_emitters`, what `hide_emitters` does to primary rays in its `path` and
/// `direct`): emitters seen directly are not there for the camera, which sees what lies
/// behind them. The ray's remaining length is kept; at most 64 emitters are skipped.
pub fn skip_area_emitters(scene: &Scene, ray: &Ray) -> Ray {
    let mut r = *ray;
    for _ in 0..64 {
        let Some(si) = scene.intersect(&r) else { break };
        if scene.shapes[si.shape as usize].light.is_none() {
            break;
        }
        let next = Scene::spawn_ray(&si, r.d);
        let tmax = r.tmax - si.t - (next.o - si.p).length();
        if !(tmax > 0.0) {
            // The emitter ends the ray's range: nothing behind it within the far clip.
            return Ray::with_tmax(next.o, r.d, 0.0);
        }
        r = Ray::with_tmax(next.o, r.d, tmax);
    }
    r
}

/// MIS weight of emission found by BSDF sampling against next-event estimation (power
/// heuristic). `pdf_li` is the solid-angle density with which NEE would have chosen the same
/// point, before the light-selection probability; after a delta lobe NEE could not have.
#[inline]
pub fn emission_mis_weight(
    scene: &Scene,
    light: u32,
    prev_delta: bool,
    prev_pdf: f32,
    pdf_li: impl FnOnce() -> f32,
) -> f32 {
    if prev_delta {
        1.0
    } else {
        crate::math::power_heuristic(prev_pdf, scene.light_sampler.pmf(light as usize) * pdf_li())
    }
}

/// |n_g · ω|: the cosine every MIS density conversion uses.
#[inline]
pub fn geo_cos(si: &SurfaceInteraction, w: Vec3) -> f32 {
    si.ng.dot(w).abs()
}

/// Traces the subpath of `state` through the scene: every segment is reported to
/// `on_segment` (with the state as it travels the segment), and for every surface hit the MIS
/// quantities are brought to the hit (tech. report eqs. 31–33 / 44–46: multiply dVCM by the
/// squared distance, divide all three by the cosine at the hit and the distance-sampling
/// density, [`mis::on_hit`]), `on_vertex` sees the vertex, and unless it stops the walk the
/// BSDF is sampled and the quantities are carried across the scattering (eqs. 34–38 / 47–49).
/// A segment that leaves the scene ends the walk after `on_segment` saw it
/// ([`SegmentEnding::Escaped`]). The same code serves camera and light subpaths: only
/// `settings.mode` differs.
#[inline]
pub fn walk(
    scene: &Scene,
    settings: &WalkSettings,
    mis: &MisConsts,
    state: &mut SubpathState,
    sampler: &mut Sampler,
    mut on_segment: impl FnMut(&Segment, &SubpathState),
    mut on_vertex: impl FnMut(&Vertex, &SubpathState, &mut Sampler) -> Visit,
) -> WalkEnd {
    loop {
        let ray = Ray::with_tmax(state.origin, state.dir, state.tmax);
        // Media: a collision distance sampled in `state.medium` before the surface would end
        // the segment in the medium here (module documentation).
        let segment = |t_surface: f32, ending: SegmentEnding, state: &SubpathState| Segment {
            origin: state.origin,
            dir: state.dir,
            t_surface,
            t_collision: t_surface,
            ending,
            medium: state.medium,
            throughput: state.throughput,
        };
        let Some(si) = scene.intersect(&ray) else {
            on_segment(&segment(f32::INFINITY, SegmentEnding::Escaped, state), state);
            return WalkEnd::Escaped;
        };
        on_segment(&segment(si.t, SegmentEnding::Surface, state), state);
        if settings.mis {
            let cos_in = geo_cos(&si, state.dir);
            if !(cos_in > 0.0) {
                return WalkEnd::Absorbed;
            }
            mis::on_hit(state, si.t * si.t, cos_in, mis::DistanceDensity::VACUUM, mis);
        }
        let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
        let vertex = Vertex::Surface(SurfaceVertex { si: &si, bsdf });
        if on_vertex(&vertex, state, sampler) == Visit::Stop {
            return WalkEnd::Stopped;
        }
        if state.path_length >= settings.max_scatter_length {
            return WalkEnd::MaxLength;
        }
        let u1 = sampler.next_1d();
        let u2 = sampler.next_2d();
        let Some(bs) = bsdf.sample(settings.mode, &si, u1, u2) else {
            return WalkEnd::Absorbed;
        };
        let delta = bs.flags.intersects(BsdfFlags::DELTA);
        let vertex = settings.null_is_vertex || !bs.flags.contains(BsdfFlags::NULL);
        if settings.mis {
            if bs.flags.contains(BsdfFlags::NULL) {
                // A pass-through (mask) is not a scattering event, but the hit update above
                // already counted it: the MIS quantities treat it as a delta vertex.
                mis::on_scatter(state, geo_cos(&si, bs.wo), 0.0, 0.0, true, mis);
            } else {
                let (fwd, rev) = if delta { (0.0, 0.0) } else { bsdf.pdfs(settings.mode, &si, bs.wo) };
                if !delta && !(fwd > 0.0) {
                    return WalkEnd::Absorbed;
                }
                mis::on_scatter(state, geo_cos(&si, bs.wo), fwd, rev, delta, mis);
            }
        }
        let before = state.throughput;
        state.throughput *= bs.weight;
        if settings.mode == TransportMode::Radiance && bs.flags.intersects(BsdfFlags::TRANSMISSION) {
            state.eta_scale *= bs.eta * bs.eta;
        }
        state.last_p = si.p;
        state.last_pdf = bs.pdf;
        state.last_delta = delta;
        if !delta {
            state.specular_path = false;
        }
        state.origin = Scene::spawn_ray(&si, bs.wo).o;
        state.dir = bs.wo;
        state.tmax = f32::INFINITY;
        if vertex {
            state.path_length += 1;
            if state.path_length > settings.rr_depth {
                let q = match settings.roulette {
                    Roulette::Throughput => {
                        (state.throughput.max_component() / state.rr_reference * state.eta_scale).min(0.95)
                    }
                    Roulette::Albedo => (state.throughput.max_component() / before.max_component()).min(1.0),
                    Roulette::Plain => (state.throughput.max_component() / state.rr_reference).min(0.95),
                };
                if !(sampler.next_1d() < q) {
                    return WalkEnd::Absorbed;
                }
                state.throughput /= q;
            }
        }
        if state.throughput.is_black() || !state.throughput.is_valid() {
            return WalkEnd::Absorbed;
        }
    }
}
