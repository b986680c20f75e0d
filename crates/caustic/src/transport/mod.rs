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
//! **Media** (issue 16; the shape the architecture issue prepared):
//! * every traced segment is reported to `on_segment` as a [`Segment`]: origin, direction,
//!   the distance to the next surface, the sampled collision distance, how it ended
//!   ([`SegmentEnding`]), the medium it crossed ([`SubpathState::medium`], `None` = vacuum) and
//!   the throughput at its start (the state handed beside it already carries the segment's
//!   free-flight weight, what arrives at its end). A ray that leaves the scene is the segment
//!   that ended [`SegmentEnding::Escaped`]. Light subpaths will leave photon beams from these
//!   segments (Jarosz et al. 2011, "A comprehensive theory of volumetric radiance estimation
//!   using photon points and beams");
//! * in a medium the walk samples a collision distance along the segment
//!   ([`crate::medium::Medium::sample_interaction`]); a collision before the surface ends the
//!   segment in the medium ([`SegmentEnding::Medium`]), the throughput takes the
//!   distance-sampling weight (T·σ_s/p; absorption is folded into it), and the vertex handed
//!   to `on_vertex` is a [`Vertex::Medium`], where the phase function is sampled in place of a
//!   BSDF (exactly: weight 1). A segment that reaches the surface takes T/P;
//! * the medium changes at surfaces that bound media by the winding of the surface and the
//!   new direction (`Shape::target_medium`: exterior on the side of the winding normal, as
//!   Mitsuba 3's `SurfaceInteraction::target_medium`); index-matched boundaries (the `null`
//!   BSDF) are crossed without a vertex when `WalkSettings::null_is_vertex` is off (volpath and
//!   photons: they count no depth and keep the last real vertex's density for emission MIS,
//!   as Mitsuba 3's volpath keeps `last_scatter_direction_pdf`);
//! * the MIS quantities take, per segment, a distance-sampling density factor besides the
//!   solid-angle densities and the cosines ([`mis::DistanceDensity`]: the forward density of
//!   the segment's end, and the reverse one of its start; 1 and 1 in vacuum). The volumetric
//!   MIS follows Křivánek et al. 2014 ("Unifying points, beams, and paths in volumetric light
//!   transport simulation"); a medium vertex's "cosine" is 1. The bidirectional estimators
//!   refuse scenes with media until that is done (`job::registry::check_media`);
//! * visibility between vertices is a transmittance ([`visibility`]: the `_in` forms take the
//!   start medium and a sampler), next-event estimation from medium vertices and from
//!   medium-boundary surfaces is [`nee::next_event_in`].

pub mod differential;
pub mod emission;
pub mod march;
pub mod mis;
pub mod nee;
pub mod visibility;

pub use emission::{emission_medium, sample_emission, EmissionRecord};
pub use mis::MisConsts;
pub use nee::{next_event, next_event_in, LightStrategy, NeeOrigin, NeeSample};
pub use visibility::{
    transmittance, transmittance_in, transmittance_to_infinity, transmittance_to_infinity_in, SegmentEnd,
};

use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::Receiver;
use crate::math::{Color, Sampler};
use crate::medium::{Medium, PhaseFunction};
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
    /// How light selection saw `last_p` ([`crate::light::Receiver`]: its oriented geometric
    /// normal, zero in a medium or at the camera, and whether its BSDF only reflects): the
    /// unidirectional estimators' emission MIS asks for the selection probability there.
    pub last_n: Vec3,
    pub last_one_sided: bool,
    /// Radiance transport: Π η² over refractions (Russian roulette divides it out, as
    /// Mitsuba 3 does); 1 for importance transport.
    pub eta_scale: f32,
    /// Far end of the next segment (a camera's far clip for the first ray; then ∞).
    pub tmax: f32,
    /// The medium the next segment travels in (`None`: vacuum); camera paths start in
    /// `Scene::camera_medium`.
    pub medium: Option<u32>,
    /// Spectral MIS over the path in chromatic media (`medium::ChannelPdf::Path`): the
    /// channel whose extinction samples free flights (chosen at the first medium segment;
    /// `u8::MAX` before), and every channel's path density relative to their average
    /// (WHITE until a chromatic medium is crossed). The throughput is already the one-sample
    /// MIS estimate f / mean_c(p_c); this is what carries it to the next segment.
    pub channel: u8,
    pub spectral_pdf: Color,
    /// How far the subpath's true start lies behind `origin` along `dir`: a camera ray starts
    /// on the near-clip plane, but the MIS quantities convert its density to the first hit's
    /// area measure over the distance from the pinhole or lens point, as the light
    /// subpaths' connections to the camera measure it (`Camera::connect`). 0 once the
    /// first segment is traced, and for every other subpath.
    pub start_offset: f32,
    /// A merge radius of the current vertex's own (issue 18, [`mis`]'s per-vertex radii): set
    /// by the walk's `on_vertex` callback ([`walk_mut`]); the scattering there then takes its
    /// mis(η) ([`mis::on_scatter_at`]) and clears it. 0: the iteration's radius.
    pub merge_radius: f32,
}

impl SubpathState {
    /// The previous vertex as light selection sees it.
    #[inline]
    pub fn last_receiver(&self) -> Receiver {
        Receiver { p: self.last_p, n: self.last_n, one_sided: self.last_one_sided }
    }

    /// Records the surface vertex `si` as the one the next segment leaves.
    #[inline]
    pub fn set_last_surface(&mut self, scene: &Scene, si: &SurfaceInteraction) {
        let r = scene.receiver(si);
        self.last_p = r.p;
        self.last_n = r.n;
        self.last_one_sided = r.one_sided;
    }

    /// Continues a camera path along the BSDF sample `bs` taken at `si` on `shape` (the
    /// photon-mapping family's camera paths through specular vertices in media): the
    /// throughput, the vertex the emission MIS refers to, the medium on the far side and the
    /// next ray; then Russian roulette once the path is longer than `rr_depth` (survival
    /// min(max throughput, 0.95)). False when the path ends.
    #[inline]
    pub fn follow(
        &mut self,
        scene: &Scene,
        si: &SurfaceInteraction,
        shape: &crate::shape::Shape,
        bs: &crate::bsdf::BsdfSample,
        rr_depth: u32,
        sampler: &mut Sampler,
    ) -> bool {
        self.throughput *= bs.weight;
        self.set_last_surface(scene, si);
        self.last_pdf = bs.pdf;
        self.last_delta = bs.flags.intersects(BsdfFlags::DELTA);
        self.medium = shape.target_medium(si.winding_normal(), bs.wo, self.medium);
        self.origin = Scene::spawn_ray(si, bs.wo).o;
        self.dir = bs.wo;
        self.tmax = f32::INFINITY;
        self.path_length += 1;
        if self.path_length > rr_depth {
            let q = self.throughput.max_component().min(0.95);
            if !(sampler.next_1d() < q) {
                return false;
            }
            self.throughput /= q;
        }
        !self.throughput.is_black() && self.throughput.is_valid()
    }

    /// Crosses the index-matched boundary `si` of `shape` without a vertex (no depth, no
    /// MIS change): the medium on the far side and the rest of the segment's range. False
    /// when no range is left (a far clip ends behind the boundary).
    #[inline]
    pub fn cross_null(&mut self, si: &SurfaceInteraction, shape: &crate::shape::Shape) -> bool {
        self.medium = shape.target_medium(si.winding_normal(), self.dir, self.medium);
        let next = Scene::spawn_ray(si, self.dir);
        self.tmax = if self.tmax.is_finite() { self.tmax - si.t - (next.o - si.p).length() } else { f32::INFINITY };
        self.origin = next.o;
        self.tmax > 0.0
    }

    /// Records the medium vertex at `p` as the one the next segment leaves.
    #[inline]
    pub fn set_last_point(&mut self, p: Vec3) {
        self.last_p = p;
        self.last_n = Vec3::ZERO;
        self.last_one_sided = false;
    }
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
            last_n: Vec3::ZERO,
            last_one_sided: false,
            eta_scale: 1.0,
            tmax: f32::INFINITY,
            medium: None,
            channel: u8::MAX,
            spectral_pdf: Color::WHITE,
            start_offset: 0.0,
            merge_radius: 0.0,
        }
    }
}

/// A scattering vertex of a walk, as its callback sees it: on a surface, or in a medium
/// (module documentation).
#[derive(Clone, Copy, Debug)]
pub enum Vertex<'a> {
    Surface(SurfaceVertex<'a>),
    Medium(MediumVertex<'a>),
}

/// A real collision in a medium: the point, the direction back along the arriving segment
/// (Mitsuba's `mi.wi`), the medium (index into `Scene::media` and the medium) and its phase
/// function.
#[derive(Clone, Copy, Debug)]
pub struct MediumVertex<'a> {
    pub p: Vec3,
    pub wi: Vec3,
    pub medium_index: u32,
    pub medium: &'a Medium,
    pub phase: &'a PhaseFunction,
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
    /// At a real collision in the segment's medium before the surface (a [`Vertex::Medium`]
    /// follows).
    Medium,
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
    /// segment reaches the surface or escapes.
    pub t_collision: f32,
    pub ending: SegmentEnding,
    /// The medium the segment crosses (`None`: vacuum).
    pub medium: Option<u32>,
    /// The throughput at the segment's start (before its free-flight weight and the weight of
    /// anything at its end).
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
    sample_light_mis_in(scene, si, None, bsdf, sampler)
}

/// [`sample_light_mis`] from a surface vertex lying in (or bounding) `medium`: the shadow ray
/// takes the transmittance of the media it crosses ([`nee::next_event_in`]).
#[inline]
pub fn sample_light_mis_in(
    scene: &Scene,
    si: &SurfaceInteraction,
    medium: Option<u32>,
    bsdf: &Bsdf,
    sampler: &mut Sampler,
) -> Color {
    nee::next_event_in(scene, nee::NeeOrigin::Surface(si), medium, LightStrategy::Native, sampler, |ls| {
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

/// Radiance of the infinite lights along the escaped direction of `state` (its last segment
/// left the scene), MIS-weighted against the light sample of the vertex it left (1 after the
/// camera or a delta lobe), times the path's throughput: what the unidirectional estimators
/// add when a camera path escapes.
#[inline]
pub fn escaped_emission_mis(scene: &Scene, state: &SubpathState) -> Color {
    let mut l = Color::BLACK;
    for &li in &scene.infinite_lights {
        let light = &scene.lights[li as usize];
        let le = light.radiance_infinite(state.dir);
        if le.is_black() {
            continue;
        }
        let pdf_light = || light.pdf_li(&scene.shapes, state.last_p, state.dir, state.dir, state.dir);
        l += state.throughput
            * le
            * emission_mis_weight(scene, li, &state.last_receiver(), state.last_delta, state.last_pdf, pdf_light);
    }
    l
}

/// Radiance emitted by the area light at `si` (if its shape is one) towards the walk's
/// previous vertex, MIS-weighted against next-event estimation there, times the path's
/// throughput.
#[inline]
pub fn area_emission_mis(scene: &Scene, si: &SurfaceInteraction, state: &SubpathState) -> Color {
    let Some(light_index) = scene.shapes[si.shape as usize].light else { return Color::BLACK };
    let light = &scene.lights[light_index as usize];
    let le = light.radiance_area(si.ng, si, -state.dir);
    if le.is_black() {
        return Color::BLACK;
    }
    let pdf_light = || light.pdf_li(&scene.shapes, state.last_p, si.p, si.ng, state.dir);
    state.throughput
        * le
        * emission_mis_weight(scene, light_index, &state.last_receiver(), state.last_delta, state.last_pdf, pdf_light)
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
/// point, before the light-selection probability (that of choosing `light` at `prev`, the
/// vertex whose NEE it would have been); after a delta lobe NEE could not have.
#[inline]
pub fn emission_mis_weight(
    scene: &Scene,
    light: u32,
    prev: &Receiver,
    prev_delta: bool,
    prev_pdf: f32,
    pdf_li: impl FnOnce() -> f32,
) -> f32 {
    if prev_delta {
        1.0
    } else {
        crate::math::power_heuristic(prev_pdf, scene.light_sampler.pmf_at(prev, light as usize) * pdf_li())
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
    on_segment: impl FnMut(&Segment, &SubpathState),
    mut on_vertex: impl FnMut(&Vertex, &SubpathState, &mut Sampler) -> Visit,
) -> WalkEnd {
    walk_mut(scene, settings, mis, state, sampler, on_segment, |v, st, s| on_vertex(v, st, s))
}

/// [`walk`] whose `on_vertex` may change the state: the bidirectional family sets
/// [`SubpathState::merge_radius`] at a vertex with a merge radius of its own.
#[inline]
pub fn walk_mut(
    scene: &Scene,
    settings: &WalkSettings,
    mis: &MisConsts,
    state: &mut SubpathState,
    sampler: &mut Sampler,
    mut on_segment: impl FnMut(&Segment, &SubpathState),
    mut on_vertex: impl FnMut(&Vertex, &mut SubpathState, &mut Sampler) -> Visit,
) -> WalkEnd {
    loop {
        let ray = Ray::with_tmax(state.origin, state.dir, state.tmax);
        // In a medium the surface interaction waits until the free flight reaches the surface
        // (most end before it); elsewhere it is built at once, as `Scene::intersect` does.
        let closest = scene.closest_hit(&ray);
        let mut hit = if state.medium.is_none() { closest.and_then(|h| scene.hit_interaction(&ray, &h)) } else { None };
        let t_surface = match state.medium {
            None => hit.as_ref().map_or(f32::INFINITY, |si| si.t),
            Some(_) => closest.map_or(f32::INFINITY, |h| h.t),
        };
        let start_throughput = state.throughput;
        let segment = |t_collision: f32, ending: SegmentEnding, state: &SubpathState| Segment {
            origin: state.origin,
            dir: state.dir,
            t_surface,
            t_collision,
            ending,
            medium: state.medium,
            throughput: start_throughput,
        };
        let mut distance = mis::DistanceDensity::VACUUM;
        if let Some(m) = state.medium {
            let medium = &scene.media[m as usize];
            let reach = closest.map_or(state.tmax, |h| h.t);
            let ms = sample_medium(medium, state, reach, sampler);
            distance = mis::DistanceDensity { fwd: ms.pdf_forward, rev: ms.pdf_reverse };
            if ms.scattered {
                on_segment(&segment(ms.t, SegmentEnding::Medium, state), state);
                if state.throughput.is_black() || !state.throughput.is_valid() {
                    return WalkEnd::Absorbed;
                }
                let p = state.origin + state.dir * ms.t;
                if settings.mis {
                    let t = ms.t + state.start_offset;
                    mis::on_hit(state, t * t, 1.0, distance, mis);
                }
                let wi = -state.dir;
                let vertex = Vertex::Medium(MediumVertex { p, wi, medium_index: m, medium, phase: &medium.phase });
                if on_vertex(&vertex, state, sampler) == Visit::Stop {
                    return WalkEnd::Stopped;
                }
                if state.path_length >= settings.max_scatter_length {
                    return WalkEnd::MaxLength;
                }
                let ps = medium.phase.sample(wi, sampler.next_2d());
                if !(ps.pdf > 0.0) {
                    return WalkEnd::Absorbed;
                }
                if settings.mis {
                    // Phase functions are symmetric: the reverse density is the forward one.
                    mis::on_scatter(state, 1.0, ps.pdf, ps.pdf, false, mis);
                }
                // Jensen's albedo roulette judges the whole collision: the free flight's
                // weight (σ_s/σ_t for a grey homogeneous medium, absorption folded in) and the
                // phase sample's (1), so a surviving photon keeps its flux in media too.
                let before = start_throughput;
                state.throughput *= ps.weight;
                state.set_last_point(p);
                state.last_pdf = ps.pdf;
                // No next-event estimation in this medium: emission found by phase sampling
                // takes the whole weight, as after a delta lobe (Mitsuba 3's volpath puts such
                // vertices into its `specular_chain`).
                state.last_delta = !medium.sample_emitters;
                state.specular_path = false;
                state.origin = p;
                state.start_offset = 0.0;
                state.dir = ps.wo;
                state.tmax = f32::INFINITY;
                state.path_length += 1;
                if !roulette(settings, state, before, sampler) {
                    return WalkEnd::Absorbed;
                }
                continue;
            }
            hit = closest.and_then(|h| scene.hit_interaction(&ray, &h));
        }
        let Some(si) = hit else {
            on_segment(&segment(f32::INFINITY, SegmentEnding::Escaped, state), state);
            return WalkEnd::Escaped;
        };
        on_segment(&segment(si.t, SegmentEnding::Surface, state), state);
        if state.medium.is_some() && (state.throughput.is_black() || !state.throughput.is_valid()) {
            return WalkEnd::Absorbed;
        }
        if settings.mis {
            let cos_in = geo_cos(&si, state.dir);
            if !(cos_in > 0.0) {
                return WalkEnd::Absorbed;
            }
            let t = si.t + state.start_offset;
            mis::on_hit(state, t * t, cos_in, distance, mis);
        }
        let shape = &scene.shapes[si.shape as usize];
        let bsdf = &scene.bsdfs[shape.bsdf as usize];
        let vertex = Vertex::Surface(SurfaceVertex { si: &si, bsdf });
        if on_vertex(&vertex, state, sampler) == Visit::Stop {
            return WalkEnd::Stopped;
        }
        // An index-matched boundary that is no vertex is crossed even at the last depth
        // (Mitsuba 3's volpath: a null crossing does not count). In scenes with media the
        // lobes Mitsuba flags `Null` (a mask's pass-through, a thin dielectric's
        // transmission) are such crossings too ([`Bsdf::is_null_lobe`]); visibility passes
        // them with their weight ([`Bsdf::null_transmission`]).
        let media_null = !settings.null_is_vertex && scene.has_media();
        let pass_through = media_null && matches!(bsdf, Bsdf::Null(_));
        let last = state.path_length >= settings.max_scatter_length;
        if last && !pass_through && !(media_null && bsdf.null_transmission(&si).is_some()) {
            return WalkEnd::MaxLength;
        }
        let u1 = sampler.next_1d();
        let u2 = sampler.next_2d();
        let Some(bs) = bsdf.sample(settings.mode, &si, u1, u2) else {
            return WalkEnd::Absorbed;
        };
        let delta = bs.flags.intersects(BsdfFlags::DELTA);
        let null = if media_null { bsdf.is_null_lobe(bs.flags) } else { bs.flags.contains(BsdfFlags::NULL) };
        if last && !null {
            return WalkEnd::MaxLength;
        }
        let vertex = settings.null_is_vertex || !null;
        if settings.mis {
            if null {
                // A pass-through (mask) is not a scattering event, but the hit update above
                // already counted it: the MIS quantities treat it as a delta vertex.
                mis::on_scatter(state, geo_cos(&si, bs.wo), 0.0, 0.0, true, mis);
            } else {
                let (fwd, rev) = if delta { (0.0, 0.0) } else { bsdf.pdfs(settings.mode, &si, bs.wo) };
                if !delta && !(fwd > 0.0) {
                    return WalkEnd::Absorbed;
                }
                if state.merge_radius > 0.0 {
                    let here = mis.with_merge_radius(state.merge_radius);
                    mis::on_scatter_at(state, geo_cos(&si, bs.wo), fwd, rev, delta, &here, mis);
                    state.merge_radius = 0.0;
                } else {
                    mis::on_scatter(state, geo_cos(&si, bs.wo), fwd, rev, delta, mis);
                }
            }
        }
        let before = state.throughput;
        state.throughput *= bs.weight;
        if settings.mode == TransportMode::Radiance && bs.flags.intersects(BsdfFlags::TRANSMISSION) {
            state.eta_scale *= bs.eta * bs.eta;
        }
        // (Without media a pass-through keeps today's bookkeeping: image hashes unchanged.)
        if vertex || !scene.has_media() {
            state.set_last_surface(scene, &si);
            state.last_pdf = bs.pdf;
            state.last_delta = delta;
        }
        if !delta {
            state.specular_path = false;
        }
        state.medium = shape.target_medium(si.winding_normal(), bs.wo, state.medium);
        state.origin = Scene::spawn_ray(&si, bs.wo).o;
        state.start_offset = 0.0;
        state.dir = bs.wo;
        state.tmax = f32::INFINITY;
        if vertex {
            state.path_length += 1;
            if !roulette(settings, state, before, sampler) {
                return WalkEnd::Absorbed;
            }
        }
        if state.throughput.is_black() || !state.throughput.is_valid() {
            return WalkEnd::Absorbed;
        }
    }
}

/// Free-flight sampling of the state's next segment in `medium` up to `reach`, with the
/// segment's weight multiplied into the throughput: spectral MIS over the path where the
/// medium offers it (`SubpathState::spectral_pdf`: with r the channels' path densities
/// relative to their mean and p this segment's, the throughput takes f · mean(r) / mean(r·p)
/// and r becomes r·p / mean(r·p)), else the medium's own weight. The sample's `weight` is
/// then already in the throughput.
#[inline]
fn sample_medium(
    medium: &Medium,
    state: &mut SubpathState,
    reach: f32,
    sampler: &mut Sampler,
) -> crate::medium::MediumSample {
    if state.channel == u8::MAX {
        state.channel = ((sampler.next_1d() * 3.0) as u8).min(2);
    }
    match medium.sample_interaction_channel(state.origin, state.dir, reach, state.channel as usize, sampler) {
        Some(cs) => {
            let r = state.spectral_pdf * cs.pdf;
            let mean = r.average();
            if mean > 0.0 {
                state.throughput *= cs.value * (state.spectral_pdf.average() / mean);
                state.spectral_pdf = r / mean;
            } else {
                state.throughput = Color::BLACK;
            }
            crate::medium::MediumSample {
                t: cs.t,
                scattered: cs.scattered,
                // Already in the throughput.
                weight: Color::WHITE,
                pdf_forward: cs.pdf.average(),
                pdf_reverse: cs.pdf.average(),
            }
        }
        None => {
            let ms = medium.sample_interaction(state.origin, state.dir, reach, sampler);
            state.throughput *= ms.weight;
            ms
        }
    }
}

/// Russian roulette after a scattering (`before`: the throughput before it) once
/// `path_length > rr_depth`: false when the path ends, else the throughput is divided by the
/// survival probability.
#[inline]
fn roulette(settings: &WalkSettings, state: &mut SubpathState, before: Color, sampler: &mut Sampler) -> bool {
    if state.path_length <= settings.rr_depth {
        return true;
    }
    let q = match settings.roulette {
        Roulette::Throughput => (state.throughput.max_component() / state.rr_reference * state.eta_scale).min(0.95),
        Roulette::Albedo => (state.throughput.max_component() / before.max_component()).min(1.0),
        Roulette::Plain => (state.throughput.max_component() / state.rr_reference).min(0.95),
    };
    if !(sampler.next_1d() < q) {
        return false;
    }
    state.throughput /= q;
    true
}
