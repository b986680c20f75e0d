//! `photonmapper` — two-pass photon mapping after Jensen (2001, ch. 9; Jensen & Christensen,
//! SIGGRAPH 2000 course 8). A preprocess traces photons into a global map (L(S|D)*D) and a
//! caustic map (LS+D) ([`crate::photon::tracer`]); rendering follows camera rays through
//! specular surfaces and splits the radiance at the first non-specular hit x into
//! * direct light, by next-event estimation (`direct_samples` light samples),
//! * caustics, by a radiance estimate in the caustic map at x,
//! * indirect light, by **final gathering**: `gather_samples` BSDF-sampled rays (on glossy
//!   surfaces `glossy_samples`) that follow specular chains to the next non-specular surface y,
//!   where the global map's radiance estimate stands for all light leaving y; on a `diffuse`
//!   y that is the irradiance precomputed at the nearest of every fourth photon (Christensen
//!   1999, [`crate::photon::precomputed`]; `precomputed_irradiance`), one neighbour instead of
//!   `gather_lookup_size`.
//!
//! Rough surfaces followed as specular (glass of any roughness, anything below
//! `specular_threshold`) take one light sample on the camera path, MIS-weighted (power
//! heuristic) against the walk's BSDF sample reaching an emitter, as the path tracer does:
//! with BSDF sampling alone a small light's highlight in rough glass was a cloud of fireflies
//! (the glossy Cornell box at 32 spp: relative MSE 1.9e-3 → 1.1e-3, bench/RESULTS.md).
//!
//! A gather ray that reaches an emitter, directly or through specular surfaces, or escapes to
//! an environment adds nothing: that light is direct (NEE) or a caustic (caustic map) at x, so
//! nothing is counted twice. One rule decides what is specular everywhere:
//! [`crate::photon::tracer::is_specular`] with `specular_threshold`.
//! `direct_visualization` instead shows the global map's estimate at x (the blotchy image of
//! a raw photon map).
//!
//! **Near gather hits** (Jensen 2001, ch. 9; Jensen & Christensen 2000): the global map's
//! estimate at a gather hit y is a blur over a disc of radius up to r (the largest lookup
//! radius). From x that disc subtends about π r²/t² at distance t; where the gather ray's
//! density p(ω) makes that worth more than one sample, p(ω)·π r²/t² > 1, the blur shows in the
//! image: near a concave edge (for a cosine-sampled ray, t ≲ r) the disc reaches past the edge,
//! where no photons can be, and the estimate darkens; in a glossy reflection (p ≫ 1) the blur
//! itself is what the reflection shows. Such a hit is evaluated one bounce further instead:
//! direct light at y by one NEE sample, the caustic map at y, and one BSDF-sampled ray to the
//! next surface, where the global map is used (gather rays leaving y that reach an emitter add
//! nothing, as at x).
//!
//! | parameter (Mitsuba 0.6 camelCase also accepted) | default | meaning |
//! |---|---|---|
//! | global_photons (globalPhotons)   | 250 000 | photons in the global map |
//! | caustic_photons (causticPhotons) | 250 000 | photons in the caustic map |
//! | lookup_size (lookupSize)         | 120     | photons per radiance estimate (k nearest) at camera paths' first non-specular hits (caustic map; global map with `direct_visualization`) |
//! | gather_lookup_size                | 40      | the same for the global map at the end of gather rays (the cache's records and per-sample gathers average many of them; half the cost of 120 per ray) |
//! | global_lookup_radius (globalLookupRadius)   | 0.05   | largest search radius in the global map, relative to the scene's bounding-sphere radius (also the r of the near-hit rule) |
//! | caustic_lookup_radius (causticLookupRadius) | 0.025 | the same for the caustic map (Mitsuba: 0.0125; at that size estimates with fewer than 8 photons are dropped over the faint caustics of light reflected off the glass sphere, 0.5 % of the default scene's light — bench/RESULTS.md) |
//! | direct_samples (directSamples)   | 1       | light samples for direct illumination at x, per camera sample |
//! | glossy_samples (glossySamples)   | 1       | BSDF samples at a glossy x, per camera sample |
//! | gather_samples                    | 1       | final-gather rays at a diffuse x per camera sample (without the cache, where it has no record, or on BSDFs it does not serve) |
//! | max_depth (maxDepth)              | -1      | longest camera path in segments (-1: unbounded) |
//! | rr_depth (rrDepth)                | 5       | Russian roulette for photon paths starts at this depth |
//! | kernel                            | cone    | `constant`, `cone` (k = 1.1) or `gaussian` |
//! | caustic_kernel                    | knn     | the caustic map's estimate: `knn` (k = `lookup_size` nearest within `caustic_lookup_radius`, with `kernel`) or `differential` (photon differentials: every photon's own elliptical Epanechnikov kernel, [`crate::photon::differential`]) |
//! | differential_scale                | 16      | `differential`: factor on every photon's footprint (larger: smoother, more bias); at 1 each footprint is the photon's exact share of the light's rays, which overlaps about one other photon (as noisy as k = 1); 16 was best on glass_ball_focus at 25 k and 250 k photons (bench/RESULTS.md) |
//! | differential_min_radius           | 0.0001  | `differential`: smallest footprint semi-axis, relative to the scene's bounding-sphere radius |
//! | differential_max_radius           | 0.025   | `differential`: largest footprint semi-axis, relative to the scene radius (a photon whose footprint is not finite gets it) |
//! | specular_threshold                | 0.1     | roughness below which a surface is specular; glass (transmission without a diffuse lobe) always is ([`crate::photon::tracer::is_specular`]) |
//! | direct_visualization              | false   | show the global map's estimate at the first non-specular hit |
//! | irradiance_cache                  | true    | cache the final gather's irradiance at `diffuse` and `roughplastic` surfaces ([`super::irradiance_cache`]) |
//! | irrcache_quality (quality)        | 0.5     | error bound a: records with Ward weight w > 1/a are blended (smaller: more records) |
//! | irrcache_resolution (resolution)  | 14      | a record gathers resolution × 2·resolution stratified rays (14: 392) |
//! | irrcache_gradients (gradients)    | true    | extrapolate records with Ward & Heckbert's rotational and translational gradients (bounded, see [`super::irradiance_cache`]) |
//! | precomputed_irradiance            | true    | gather rays ending on a `diffuse` surface use the global map's irradiance precomputed at every 4th photon, nearest one (Christensen 1999; [`crate::photon::precomputed`]) instead of a `gather_lookup_size` estimate |
//! | precomputed_caustics              | false   | the caustic map's estimate at a camera path's first `diffuse` hit reads the caustic irradiance precomputed at every 4th caustic photon, nearest one, estimated from `lookup_size` of the others (as `precomputed_irradiance`), instead of a `lookup_size` estimate there; where no such point lies within `caustic_lookup_radius`, the estimate is made there (`caustic_kernel = knn` only). Faster (the glossy Cornell box: render −17 %, same error: its caustics on diffuse walls are faint) but biased in a focused caustic, whose steep density makes the nearest precomputed point lie on the dense side: cornell_caustic's caustic +2–4 % per 32×32 block, its relative MSE at 60 s 2.9e-3 against 1.1e-3 (bench/RESULTS.md). Off by default |
//! | hide_emitters                     | false   | camera rays pass through area emitters and do not see the environment (as Mitsuba 3's `path`) |
//! | volume_photons (volumePhotons)    | 250 000 | photons in the volume map (scenes with media; [`volume`]) |
//! | volume_lookup_size (volumeLookupSize) | 120 | k of the volume radiance estimate, and of the BRE's per-photon radii |
//! | volume_lookup_radius (volumeLookupRadius) | 0.05 | largest volume lookup radius and BRE photon radius, relative to the scene's bounding-sphere radius |
//! | volume_estimate                   | bre     | multiple scattering along camera segments in media: `bre` (beam radiance estimate, Jarosz et al. 2008) or `raymarch` (volume radiance estimate at every step, Jensen & Christensen 1998) |
//! | step_size (stepSize)              | 0 (auto) | ray-marching step in world units for single scattering (and `raymarch`'s lookups); 0: the scene radius / 64 |
//!
//! **Media** ([`volume`]): in a scene with participating media the camera path goes through
//! media with their transmittance, single scattering along its segments is ray-marched with
//! NEE, multiple scattering comes from the volume photon map (BRE or ray marching), and the
//! first non-specular surface takes NEE, the caustic map and the global map (no final gather,
//! no irradiance cache there).
//!
//! With the irradiance cache, a prepass before rendering fills the cache at the corners and
//! centres of the pixels (a lattice of half-pixel spacing, coarse to fine in fixed waves: the
//! image is identical for any thread count); rendering only reads it, and the indirect light
//! at a `diffuse` x becomes ρ/π · E(x). Record radii are at least one pixel footprint (the
//! square root of the pixel's area on the surface; the record count stays bounded by the
//! image) and at most 0.2 of the scene radius. A point no record covers within the error
//! bound uses the records within twice the bound, and only where even those are missing (about
//! ten per million samples on the default scene) falls back to the per-sample final gather.
//! `roughplastic` is served too: its diffuse base sees the light through the coating, L_d =
//! ρ / (1 − R_int) · T(θo) / (π η²) · E_T with E_T = ∫ T(θ) L cos θ dω, which its records hold
//! (each gather ray weighted by T, record key per shape so materials never mix); the
//! coating's reflection takes one sample of its own lobe per camera sample (weight F·G/G1).
//! The per-sample gather of the whole BSDF was most of the glossy Cornell box floor's noise
//! (its share of the per-sample variance 22 % → 5 %, all of it 0.031 → 0.024 per sample).
//! Other BSDFs keep the per-sample gather. Ctrl-C and the time budget stop the prepass between
//! waves; rendering then falls back to per-sample gathers where the cache has no records.
//!
//! **Spending a time budget** (issue 14, section 3). The error of a render in a budget falls
//! with the number of camera samples (anti-aliasing, the light's edges, glossy and specular
//! chains, direct light) once the photon maps and the cache are good enough, so:
//! * the preprocess gets at most [`PREPROCESS_SHARE`] of the budget ([`preprocess_budget`]):
//!   photon tracing up to [`TRACE_SHARE`] of that share (it ends after the batch of 65 536
//!   paths in which that runs out; the default maps take well under it), the cache prepass the
//!   rest (it ends between two waves of 64 records); the render gets everything left;
//! * the render goes in **rounds** ([`crate::estimator::RoundsEstimator`]): R independent
//!   sets of photon maps and irradiance cache, each serving the samples of its R-th of the
//!   budget, R = [`PREPROCESS_SHARE`] · budget / (the first preprocess's time), at most 16.
//!   One set's noise (the cache's records, the precomputed irradiance, the caustic map's k
//!   nearest photons) is the same in every sample and does not average out with samples; over
//!   R sets it falls as 1/R (cornell_glossy 256², 60 s: relative MSE 3.3e-4 in one round,
//!   1.7e-4 in 4–6 rounds, bench/RESULTS.md). Renders by spp, with a checkpoint or with
//!   `--variance` keep one set (their passes must share it). This replaced growing the
//!   caustic map with the budget (1 M photons at 60 s): a denser map made every lookup fill
//!   its k and halved the sample rate, while its error per lookup stays ~1/k at any density;
//! * where no record may serve (below), the per-sample gather; a record's reach is bounded by
//!   the lookup point's clearance along its normal, so that a panel just under a ceiling
//!   (a Cornell box's light, 1 cm down) does not get the bright ceiling's irradiance in the
//!   strip it shades (cornell_glossy 256²: that pixel row was +17 %;
//!   `tests/irradiance_cache.rs`);
//! * per camera sample the work is small and fixed: one light sample, and one gather ray where
//!   the cache does not serve (glossy points, a point no record covers) and one for rough
//!   plastic's coating, as a
//!   path tracer spends it; many camera samples average these, and the classic 16 light
//!   samples and 64 gather rays per sample are a parameter away for renders by spp;
//! * the cache's work is amortised: one prepass, then every sample of every pass reads it
//!   (diffuse points seen through glass included: the prepass follows camera paths through
//!   specular chains, and relaxed lookups cover the other branches). Record radii are at
//!   least [`IRRCACHE_R_MIN_PIXELS`] pixel footprints at 64² and proportionally more at larger
//!   images, so the record count (the prepass's cost) does not grow with the resolution;
//! * [`crate::render::run`] holds the rest of the budget to the tile: batches sized by the
//!   costliest pass so far, the last one cut at the deadline, its finished tiles kept in the
//!   image (`tests/time_budget.rs`).
//!
//! [`PhotonMapper::work`] counts what the samples did (tests bound it per camera sample).
//!
//! Files: this one (settings, the maps and the budget, the camera path and the split of the
//! light at its first non-specular hit), `photon_map/gather.rs` (direct light by NEE, final
//! gathering with the near-hit rule) and `photon_map/cache_prepass.rs` (the irradiance cache's
//! sites and prepass).

mod cache_prepass;
mod gather;
mod params;
mod volume;

pub use cache_prepass::{IRRCACHE_R_MIN_PIXELS, IRRCACHE_R_MIN_WIDTH};
pub use volume::{VolumeEstimate, VolumeMap};

use super::irradiance_cache::{CacheProgress, IrradianceCache, Query};
use crate::bsdf::{shading_correction, Bsdf, BsdfFlags, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler, INV_PI};
use crate::photon::differential::FootprintPhoton;
use crate::photon::precomputed::{nearest_irradiance, precompute_irradiance, PRECOMPUTED_STRIDE};
use crate::photon::tracer::{is_specular, trace_photons, PhotonTraceSettings, TraceProgress};
use crate::photon::{radiance_estimate, EstimateSettings, KdTree, Kernel, KnnHeap, Photon};
use crate::scene::Scene;
use crate::spatial::footprint_bvh::FootprintBvh;
use crate::transport::{
    emission_mis_weight, escaped_emission_mis, sample_light_mis, walk, MisConsts, SegmentEnding, SubpathState,
    SurfaceVertex, Vertex, Visit,
};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Clone, Debug, PartialEq)]
pub struct PhotonMapSettings {
    pub global_photons: usize,
    pub caustic_photons: usize,
    pub lookup_size: usize,
    pub gather_lookup_size: usize,
    pub global_lookup_radius: f32,
    pub caustic_lookup_radius: f32,
    pub direct_samples: u32,
    pub glossy_samples: u32,
    pub gather_samples: u32,
    pub max_depth: i32,
    pub rr_depth: i32,
    pub kernel: Kernel,
    pub specular_threshold: f32,
    pub direct_visualization: bool,
    pub irradiance_cache: bool,
    pub irrcache_quality: f32,
    pub irrcache_resolution: u32,
    pub irrcache_gradients: bool,
    pub precomputed_irradiance: bool,
    pub precomputed_caustics: bool,
    pub hide_emitters: bool,
    /// Photons in the volume map (scenes with media; [`volume`]).
    pub volume_photons: usize,
    /// k of the volume radiance estimate and of the BRE's photon radii.
    pub volume_lookup_size: usize,
    /// Largest volume lookup radius (and BRE photon radius), relative to the scene radius.
    pub volume_lookup_radius: f32,
    pub volume_estimate: VolumeEstimate,
    /// Volume estimates gather only the photons of the query's medium (true; the loader has
    /// no name for it: tests turn it off to measure the leak across media, [`volume`]).
    pub volume_medium_tags: bool,
    /// Ray-marching step in world units (0: the scene radius / 64).
    pub step_size: f32,
    /// The caustic map's radiance estimate.
    pub caustic_kernel: CausticKernel,
    /// `differential`: factor on every photon's footprint.
    pub differential_scale: f32,
    /// `differential`: bounds of the footprint's semi-axes, relative to the scene radius.
    pub differential_min_radius: f32,
    pub differential_max_radius: f32,
}

/// The caustic map's radiance estimate (`caustic_kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CausticKernel {
    /// k nearest photons within `caustic_lookup_radius`, with `kernel` (Jensen 2001).
    Knn,
    /// Photon differentials (Schjøth et al. 2007): each photon's own elliptical kernel
    /// ([`crate::photon::differential`]).
    Differential,
}

impl Default for PhotonMapSettings {
    fn default() -> Self {
        PhotonMapSettings {
            global_photons: 250_000,
            caustic_photons: 250_000,
            lookup_size: 120,
            gather_lookup_size: 40,
            global_lookup_radius: 0.05,
            caustic_lookup_radius: 0.025,
            direct_samples: 1,
            glossy_samples: 1,
            gather_samples: 1,
            max_depth: -1,
            rr_depth: 5,
            kernel: Kernel::Cone { k: 1.1 },
            specular_threshold: 0.1,
            direct_visualization: false,
            irradiance_cache: true,
            irrcache_quality: 0.5,
            irrcache_resolution: 14,
            irrcache_gradients: true,
            precomputed_irradiance: true,
            precomputed_caustics: false,
            hide_emitters: false,
            volume_photons: 250_000,
            volume_lookup_size: 120,
            volume_lookup_radius: 0.05,
            volume_estimate: VolumeEstimate::Bre,
            volume_medium_tags: true,
            step_size: 0.0,
            caustic_kernel: CausticKernel::Knn,
            differential_scale: 16.0,
            differential_min_radius: 1e-4,
            differential_max_radius: 0.025,
        }
    }
}

/// What the caller of [`PhotonMapper::build_with`] controls and hears during the preprocess.
#[derive(Clone, Copy, Default)]
pub struct Preprocess<'a> {
    /// Set from another thread (e.g. Ctrl-C) to end photon tracing, or the irradiance-cache
    /// prepass between two waves; what was computed is kept.
    pub stop: Option<&'a AtomicBool>,
    /// Photon-tracing progress.
    pub trace_progress: Option<&'a (dyn Fn(TraceProgress) + Sync)>,
    /// Irradiance-cache prepass progress, after every wave.
    pub cache_progress: Option<&'a (dyn Fn(CacheProgress) + Sync)>,
    /// Budget for the whole preprocess, counted from the call: photon tracing ends after the
    /// batch in which [`TRACE_SHARE`] of it runs out, the cache prepass before the next wave
    /// once all of it has. A render's budget gives [`preprocess_budget`] of it here.
    pub time_limit: Option<Duration>,
    /// The whole render's time budget from now, when the render may go in rounds of
    /// independent maps ([`crate::estimator::RoundsEstimator`]; the job registry reads it,
    /// the preprocess does not). None: one set of maps for every sample.
    pub render_budget: Option<Duration>,
}

/// The largest share of a render's time budget the preprocess (photon tracing and the cache
/// prepass) may use; the camera samples get the rest (module documentation).
pub const PREPROCESS_SHARE: f64 = 0.25;

/// The largest share of the preprocess's budget photon tracing may use.
pub const TRACE_SHARE: f64 = 0.4;

/// The preprocess's budget within a render's time budget `total`.
pub fn preprocess_budget(total: Duration) -> Duration {
    total.mul_f64(PREPROCESS_SHARE)
}

/// Work done while rendering, summed over every camera sample so far
/// ([`PhotonMapper::work`]): what the time goes into, for tests and the bench.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorkCounts {
    /// Camera samples (calls of [`PhotonMapper::li`]).
    pub camera_samples: u64,
    /// Light samples of next-event estimation at camera paths' first non-specular hits.
    pub light_samples: u64,
    /// Per-sample final-gather rays traced at camera paths' first non-specular hits.
    pub gather_rays: u64,
    /// First non-specular hits whose indirect light an irradiance-cache record served.
    pub cache_served: u64,
    /// `diffuse` hits no cache record covered (each traced a per-sample gather instead).
    pub fallback_gathers: u64,
}

impl WorkCounts {
    /// Adds `o`'s counts.
    pub fn add(&mut self, o: &WorkCounts) {
        self.camera_samples += o.camera_samples;
        self.light_samples += o.light_samples;
        self.gather_rays += o.gather_rays;
        self.cache_served += o.cache_served;
        self.fallback_gathers += o.fallback_gathers;
    }
}

/// The photon maps and what the renderer needs to query them.
#[derive(Debug)]
pub struct PhotonMapper {
    pub settings: PhotonMapSettings,
    global: KdTree<Photon>,
    caustic: KdTree<Photon>,
    /// With `caustic_kernel = differential`: the caustic photons with their bounded
    /// footprints, for the per-photon kernel estimate.
    caustic_footprints: Option<FootprintBvh<FootprintPhoton>>,
    /// The global map's irradiance at every [`PRECOMPUTED_STRIDE`]-th photon
    /// (`precomputed_irradiance`), for gather rays ending on `diffuse` surfaces.
    precomputed: Option<KdTree<Photon>>,
    /// The caustic map's irradiance at every [`PRECOMPUTED_STRIDE`]-th caustic photon
    /// (`precomputed_caustics`), for first hits on `diffuse` surfaces whose photon-depth limit
    /// is [`PhotonMapper::precomputed_caustic_depth`].
    precomputed_caustic: Option<KdTree<Photon>>,
    precomputed_caustic_depth: u32,
    /// The photon-depth limit the precomputed irradiance holds (that of gather hits at depth
    /// 2; `u32::MAX` with unbounded `max_depth`): it serves only queries with this limit.
    precomputed_depth: u32,
    global_r2: f32,
    caustic_r2: f32,
    /// π r² of the near-hit rule (r: the global map's largest lookup radius).
    near_area: f32,
    estimate: EstimateSettings,
    /// Messages from the photon pass (e.g. a caustic map that could not fill).
    pub warnings: Vec<String>,
    /// True when a stop request or the time limit ended photon tracing or the cache prepass.
    pub interrupted: bool,
    irradiance_cache: Option<IrradianceCache>,
    /// With a bounded `max_depth`: the caches of sites the camera reaches in 2, 3, …
    /// segments (through specular surfaces), one per depth, since their records hold light of
    /// paths one segment shorter per segment of the camera's ([`PhotonMapper::cache_for`]).
    deep_caches: Vec<IrradianceCache>,
    /// [`WorkCounts`] flushed from the rendering threads ([`PhotonMapper::flush_counters`]).
    work: std::sync::Mutex<WorkCounts>,
    /// The volume photon map (empty without media).
    volume: VolumeMap,
}

thread_local! {
    static KNN: RefCell<KnnHeap> = RefCell::new(KnnHeap::new(1));
    static NEAREST: RefCell<KnnHeap> = RefCell::new(KnnHeap::new(1));
    static GATHER_BUF: RefCell<Vec<(Color, f32)>> = const { RefCell::new(Vec::new()) };
    /// This thread's [`WorkCounts`] not yet flushed, and the mapper they belong to (its
    /// address): counting costs no atomic per sample.
    static WORK: std::cell::Cell<(usize, WorkCounts)> = const {
        std::cell::Cell::new((0, WorkCounts {
            camera_samples: 0, light_samples: 0, gather_rays: 0, cache_served: 0, fallback_gathers: 0,
        }))
    };
}

/// Camera paths end long specular chains by Russian roulette after this many segments.
const CAMERA_RR_DEPTH: u32 = 16;

impl PhotonMapper {
    /// Traces the photons and builds both maps (the preprocess), then fills the irradiance
    /// cache. `stop` ends photon tracing or the cache prepass early (the maps then hold what
    /// was traced, normalised by what was emitted), `progress` reports photon tracing, and the
    /// preprocess ends when `time_limit` runs out. [`PhotonMapper::build_with`] also reports
    /// the cache prepass.
    pub fn build(
        scene: &Scene,
        settings: PhotonMapSettings,
        seed: u64,
        stop: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(TraceProgress) + Sync)>,
        time_limit: Option<Duration>,
    ) -> PhotonMapper {
        let control =
            Preprocess { stop, trace_progress: progress, cache_progress: None, time_limit, render_budget: None };
        PhotonMapper::build_with(scene, settings, seed, &control)
    }

    /// [`PhotonMapper::build`] with every control of the preprocess ([`Preprocess`]).
    pub fn build_with(scene: &Scene, settings: PhotonMapSettings, seed: u64, control: &Preprocess) -> PhotonMapper {
        let started = Instant::now();
        let media = scene.has_media();
        let trace = PhotonTraceSettings {
            global_photons: if settings.direct_visualization
                || settings.gather_samples > 0
                || settings.glossy_samples > 0
                || media
            {
                settings.global_photons
            } else {
                0
            },
            caustic_photons: if settings.direct_visualization { 0 } else { settings.caustic_photons },
            rr_depth: settings.rr_depth.max(1),
            specular_threshold: settings.specular_threshold,
            seed,
            time_limit: control.time_limit.map(|t| t.mul_f64(TRACE_SHARE)),
            volume_photons: settings.volume_photons,
            photon_differentials: settings.caustic_kernel == CausticKernel::Differential,
            ..PhotonTraceSettings::default()
        };
        let mut maps = trace_photons(scene, &trace, 0, control.stop, control.trace_progress);
        let r = scene.radius;
        let caustic_footprints = (settings.caustic_kernel == CausticKernel::Differential).then(|| {
            let (lo, hi) = (settings.differential_min_radius * r, settings.differential_max_radius * r);
            let mut footprints = std::mem::take(&mut maps.caustic_footprints);
            for f in footprints.iter_mut() {
                f.scale_and_bound(settings.differential_scale, lo, hi);
            }
            FootprintBvh::build(footprints)
        });
        if caustic_footprints.is_some() && media {
            // The job layer refuses this (`job::registry::check_media`); a mapper built
            // directly in code says what it does instead.
            maps.warnings.push(
                "photonmapper: caustic_kernel = differential is not implemented for scenes with media; \
                 their surfaces take the k-nearest caustic estimate"
                    .into(),
            );
        }
        let global = KdTree::build(maps.global);
        let estimate = EstimateSettings { kernel: settings.kernel, ..EstimateSettings::default() };
        let global_r2 = (settings.global_lookup_radius * r).powi(2);
        // Gather rays from the camera's first hits end at depth 2: their photon-depth limit.
        let precomputed_depth = match settings.max_depth {
            m if m < 0 => u32::MAX,
            m => (m as u32).saturating_sub(2),
        };
        let volume = VolumeMap::build_with(
            maps.volume,
            settings.volume_lookup_size,
            settings.volume_lookup_radius * r,
            settings.volume_estimate == VolumeEstimate::Bre,
            settings.volume_medium_tags,
        );
        // In media the camera path takes no gather rays ([`volume`]): no cache, no
        // precomputed irradiance.
        let precomputed =
            (settings.precomputed_irradiance && !settings.direct_visualization && !global.is_empty() && !media).then(
                || {
                    let k = settings.gather_lookup_size;
                    precompute_irradiance(&global, PRECOMPUTED_STRIDE, k, global_r2, &estimate, precomputed_depth)
                },
            );
        let caustic = KdTree::build(maps.caustic);
        let caustic_r2 = (settings.caustic_lookup_radius * r).powi(2);
        // First hits of camera paths are one segment from the camera.
        let precomputed_caustic_depth = match settings.max_depth {
            m if m < 0 => u32::MAX,
            m => (m as u32).saturating_sub(1),
        };
        let precomputed_caustic = (settings.precomputed_caustics
            && settings.caustic_kernel == CausticKernel::Knn
            && !settings.direct_visualization
            && !caustic.is_empty()
            && !media)
            .then(|| {
                let k = settings.lookup_size;
                precompute_irradiance(&caustic, PRECOMPUTED_STRIDE, k, caustic_r2, &estimate, precomputed_caustic_depth)
            });
        let mut mapper = PhotonMapper {
            global,
            precomputed,
            precomputed_depth,
            precomputed_caustic,
            precomputed_caustic_depth,
            caustic,
            caustic_footprints,
            global_r2,
            caustic_r2,
            near_area: std::f32::consts::PI * (settings.global_lookup_radius * r).powi(2),
            estimate,
            warnings: maps.warnings,
            interrupted: maps.interrupted,
            irradiance_cache: None,
            deep_caches: Vec::new(),
            work: Default::default(),
            volume,
            settings,
        };
        let s = &mapper.settings;
        if s.irradiance_cache && !s.direct_visualization && s.max_depth != 1 && !media {
            let stop = || {
                control.stop.is_some_and(|s| s.load(Ordering::Relaxed))
                    || control.time_limit.is_some_and(|t| started.elapsed() >= t)
            };
            let progress = |p: CacheProgress| {
                if let Some(f) = control.cache_progress {
                    f(p);
                }
            };
            let (mut caches, complete) = mapper.fill_irradiance_caches(scene, seed, stop, progress);
            mapper.interrupted |= !complete;
            if !caches.is_empty() {
                mapper.irradiance_cache = Some(caches.remove(0));
            }
            mapper.deep_caches = caches;
        }
        mapper
    }

    /// The irradiance cache, when enabled.
    pub fn irradiance_cache(&self) -> Option<&IrradianceCache> {
        self.irradiance_cache.as_ref()
    }

    /// Render-time points so far that no cache record covered (each traced a per-sample
    /// final gather instead).
    pub fn fallback_gathers(&self) -> u64 {
        self.work().fallback_gathers
    }

    /// The work of every camera sample so far whose thread has flushed its counts
    /// ([`PhotonMapper::flush_counters`]; [`crate::render::render`] does after every tile).
    pub fn work(&self) -> WorkCounts {
        *self.work.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Adds this thread's counts of work into [`PhotonMapper::work`].
    pub fn flush_counters(&self) {
        let (owner, counts) = WORK.with(|w| w.take());
        if owner == self as *const _ as usize {
            self.work.lock().unwrap_or_else(|e| e.into_inner()).add(&counts);
        }
    }

    /// Counts work of this thread for this mapper (counts left by another mapper on this
    /// thread without a flush are dropped).
    #[inline]
    fn count(&self, f: impl FnOnce(&mut WorkCounts)) {
        WORK.with(|w| {
            let (owner, mut counts) = w.get();
            let me = self as *const _ as usize;
            if owner != me {
                counts = WorkCounts::default();
            }
            f(&mut counts);
            w.set((me, counts));
        });
    }

    pub fn global_map(&self) -> &KdTree<Photon> {
        &self.global
    }

    pub fn caustic_map(&self) -> &KdTree<Photon> {
        &self.caustic
    }

    /// The caustic photons with their footprints (`caustic_kernel = differential`).
    pub fn caustic_footprints(&self) -> Option<&FootprintBvh<FootprintPhoton>> {
        self.caustic_footprints.as_ref()
    }

    /// The caustic map's radiance estimate at `si` towards `si.wi` (`caustic_kernel`), from
    /// photons of depth ≤ `max_photon_depth`.
    pub fn caustic_estimate(&self, si: &SurfaceInteraction, bsdf: &Bsdf, max_photon_depth: u32) -> Color {
        if let (Some(pre), true) = (&self.precomputed_caustic, max_photon_depth == self.precomputed_caustic_depth) {
            if let Some(l) = self.precomputed_radiance(pre, self.caustic_r2, si, bsdf) {
                return l;
            }
        }
        match &self.caustic_footprints {
            None => self.estimate(&self.caustic, self.caustic_r2, si, bsdf, max_photon_depth),
            Some(bvh) => self.differential_estimate(bvh, si, bsdf, max_photon_depth),
        }
    }

    /// Photon differentials' estimate (Schjøth et al. 2007): L = Σ f · Φᵢ · Kᵢ(x) over every
    /// photon whose footprint covers x, each with its own elliptical kernel
    /// ([`FootprintPhoton::kernel`], ∫ Kᵢ dA = 1). The same normal and depth filters as the
    /// k-nearest estimate; no minimum photon count (a lone photon's footprint is its own).
    fn differential_estimate(
        &self,
        bvh: &FootprintBvh<FootprintPhoton>,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        max_photon_depth: u32,
    ) -> Color {
        if max_photon_depth == 0 || bvh.is_empty() {
            return Color::BLACK;
        }
        let n = if si.wi.z >= 0.0 { si.ns() } else { -si.ns() };
        let est = &self.estimate;
        if let Bsdf::Diffuse(d) = bsdf {
            if si.wi.z <= 0.0 {
                return Color::BLACK;
            }
            let mut e = Color::BLACK;
            // The kernel first (most candidates of the covering query lie outside their
            // ellipse), with the photon's normal decoded once for it and the normal test.
            bvh.for_each_covering(si.p, |fp| {
                let p = &fp.photon;
                let pn = p.normal();
                let w = fp.kernel_with(si.p, pn);
                if w > 0.0
                    && est.accepts_normal(pn, n)
                    && p.depth() <= max_photon_depth
                    && si.to_local(p.direction()).z > 1e-4
                {
                    e += p.flux() * w;
                }
            });
            return d.reflectance.eval(si) * e * INV_PI;
        }
        // Transmissive surfaces take photons of either side (as the k-nearest estimate).
        let both_sides = bsdf.flags().intersects(BsdfFlags::TRANSMISSION);
        let mut l = Color::BLACK;
        bvh.for_each_covering(si.p, |fp| {
            let p = &fp.photon;
            let pn = p.normal();
            let w = fp.kernel_with(si.p, pn);
            if !(w > 0.0) {
                return;
            }
            let side = if both_sides { pn.dot(n).abs() > est.normal_cos_min } else { est.accepts_normal(pn, n) };
            if !side || p.depth() > max_photon_depth {
                return;
            }
            let wo = p.direction();
            let cos = si.to_local(wo).z.abs();
            if cos > 1e-4 {
                l += bsdf.eval(TransportMode::Radiance, si, wo) * p.flux() * (w / cos);
            }
        });
        l
    }

    /// The volume photon map (empty in scenes without media).
    pub fn volume_map(&self) -> &VolumeMap {
        &self.volume
    }

    /// `max_depth` as a segment count (u32::MAX when unbounded).
    fn max_depth(&self) -> u32 {
        if self.settings.max_depth < 0 {
            u32::MAX
        } else {
            self.settings.max_depth as u32
        }
    }

    /// The longest photon path (segments from the light) that may end at a surface the camera
    /// path reaches in `depth` segments: camera part + photon part ≤ `max_depth` (Mitsuba's
    /// count: 2 is direct light only). Unbounded when `max_depth` is.
    fn photon_depth_limit(&self, depth: u32) -> u32 {
        match self.max_depth() {
            u32::MAX => u32::MAX,
            m => m.saturating_sub(depth),
        }
    }

    /// Whether indirect light (x → y → …: two more segments) fits in `max_depth` at a surface
    /// the camera reaches in `depth` segments, so that a cache may stand for it.
    fn cache_serves(&self, depth: u32) -> bool {
        depth.saturating_add(1) < self.max_depth()
    }

    /// Radiance leaving `si` towards `si.wi` estimated from `map` (Jensen 2001, eq. 7.6):
    /// L = Σ f(wi_p, wo) Φp w(d_p). The photon's flux is incident flux, so the BSDF is used
    /// without its cosine.
    /// Only photons whose paths from the light have at most `max_photon_depth` segments take
    /// part ([`PhotonMapper::photon_depth_limit`]), so that a bounded `max_depth` bounds the
    /// whole path; a sub-map estimate, as consistent as the map's.
    fn estimate(
        &self,
        map: &KdTree<Photon>,
        r2: f32,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        max_photon_depth: u32,
    ) -> Color {
        self.estimate_k(map, r2, si, bsdf, self.settings.lookup_size, max_photon_depth)
    }

    /// [`PhotonMapper::estimate`] from the `k` nearest photons.
    fn estimate_k(
        &self,
        map: &KdTree<Photon>,
        r2: f32,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        k: usize,
        max_photon_depth: u32,
    ) -> Color {
        if max_photon_depth == 0 {
            return Color::BLACK;
        }
        if map.is_empty() {
            return Color::BLACK;
        }
        // Query normal on the viewer's side (photon normals face where the photon came from).
        let n = if si.wi.z >= 0.0 { si.ns() } else { -si.ns() };
        if let Bsdf::Diffuse(d) = bsdf {
            // Lambertian: f = ρ/π for photons arriving above the surface, zero seen from
            // behind; summed once instead of evaluating the BSDF per photon.
            if si.wi.z <= 0.0 {
                return Color::BLACK;
            }
            let e = KNN.with(|cell| {
                let mut found = cell.borrow_mut();
                if found.k() != k {
                    found.set_k(k);
                }
                let est = &self.estimate;
                map.k_nearest_where(si.p, r2, &mut found, |p| est.accepts(p, n) && p.depth() <= max_photon_depth);
                radiance_estimate(map, &found, n, est, |p| {
                    if si.to_local(p.direction()).z > 1e-4 {
                        p.flux()
                    } else {
                        Color::BLACK
                    }
                })
            });
            return d.reflectance.eval(si) * e * INV_PI;
        }
        KNN.with(|cell| {
            let mut found = cell.borrow_mut();
            if found.k() != k {
                found.set_k(k);
            }
            let est = &self.estimate;
            // On a transmissive surface (rough glass) light arrives from both sides: accept
            // photons of either orientation of this surface; elsewhere only the viewer's side
            // (no leaks through thin walls).
            let both_sides = EstimateSettings { normal_cos_min: f32::NEG_INFINITY, ..*est };
            let est = if bsdf.flags().intersects(BsdfFlags::TRANSMISSION) {
                let cos_min = est.normal_cos_min;
                map.k_nearest_where(si.p, r2, &mut found, |p| {
                    p.normal().dot(n).abs() > cos_min && p.depth() <= max_photon_depth
                });
                &both_sides
            } else {
                map.k_nearest_where(si.p, r2, &mut found, |p| est.accepts(p, n) && p.depth() <= max_photon_depth);
                est
            };
            radiance_estimate(map, &found, n, est, |p| {
                let wo = p.direction();
                let cos = si.to_local(wo).z.abs();
                if cos > 1e-4 {
                    bsdf.eval(TransportMode::Radiance, si, wo) * p.flux() / cos
                } else {
                    Color::BLACK
                }
            })
        })
    }

    /// ρ/π · E at a `diffuse` `si` from the precomputed irradiance `pre` nearest to it within
    /// `r2` ([`crate::photon::precomputed`]); black seen from behind; None where it does not
    /// serve (another BSDF, no precomputed point within reach): the k-nearest estimate then.
    fn precomputed_radiance(
        &self,
        pre: &KdTree<Photon>,
        r2: f32,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
    ) -> Option<Color> {
        let Bsdf::Diffuse(d) = bsdf else { return None };
        if si.wi.z <= 0.0 {
            return Some(Color::BLACK);
        }
        let e =
            NEAREST.with(|cell| nearest_irradiance(pre, &mut cell.borrow_mut(), si.p, si.ns(), r2, &self.estimate))?;
        Some(d.reflectance.eval(si) * e * INV_PI)
    }

    /// The global map's radiance estimate at a gather ray's end `si` (k =
    /// `gather_lookup_size`): on a `diffuse` surface, where the photon-depth limit is the one
    /// precomputed (gather hits two segments from the camera, or any with unbounded
    /// `max_depth`), from the nearest precomputed irradiance (Christensen 1999;
    /// [`crate::photon::precomputed`]), otherwise the k-nearest estimate.
    pub(super) fn gather_estimate(&self, si: &SurfaceInteraction, bsdf: &Bsdf, max_photon_depth: u32) -> Color {
        if let (Some(pre), true) = (&self.precomputed, max_photon_depth == self.precomputed_depth) {
            if let Some(l) = self.precomputed_radiance(pre, self.global_r2, si, bsdf) {
                return l;
            }
        }
        let k = self.settings.gather_lookup_size;
        self.estimate_k(&self.global, self.global_r2, si, bsdf, k, max_photon_depth)
    }

    /// Radiance along `primary`: the shared random walk ([`crate::transport::walk`], radiance
    /// transport) through specular surfaces, adding the emission it meets (NEE at a later
    /// vertex cannot find it; after a rough specular vertex MIS-weighted against that vertex's
    /// light sample), to the first non-specular hit x, where
    /// `first_hit` splits the light leaving x. Long specular chains are ended by
    /// Russian roulette after `CAMERA_RR_DEPTH` (16) segments
    /// ([`crate::transport::Roulette::Plain`]).
    pub fn li(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        let max_depth = self.max_depth();
        self.count(|c| c.camera_samples += 1);
        if max_depth == 0 {
            return Color::BLACK;
        }
        if scene.has_media() {
            return self.li_media(scene, primary, sampler);
        }
        let settings = self.chain_walk(CAMERA_RR_DEPTH);
        let hide = self.settings.hide_emitters;
        let primary = if hide { crate::transport::skip_area_emitters(scene, primary) } else { *primary };
        let mut state = SubpathState { tmax: primary.tmax, ..SubpathState::new(primary.o, primary.d, Color::WHITE) };
        let mut l = Color::BLACK;
        let mut escaped = false;
        walk(
            scene,
            &settings,
            &MisConsts::NONE,
            &mut state,
            sampler,
            |seg, st| escaped |= seg.ending == SegmentEnding::Escaped && !(hide && st.path_length == 1),
            |v, st, sampler| {
                // Scenes with media take `li_media`.
                let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
                if let Some(light_index) = scene.shapes[si.shape as usize].light {
                    if !(hide && st.path_length == 1) {
                        let light = &scene.lights[light_index as usize];
                        let le = light.radiance_area(si.ng, si, -st.dir);
                        if !le.is_black() {
                            // MIS against the light sample of the previous (rough specular)
                            // vertex; 1 after the camera or a delta lobe.
                            let pdf_light = || light.pdf_li(&scene.shapes, st.last_p, si.p, si.ng, st.dir);
                            l += st.throughput
                                * le
                                * emission_mis_weight(
                                    scene,
                                    light_index,
                                    &st.last_receiver(),
                                    st.last_delta,
                                    st.last_pdf,
                                    pdf_light,
                                );
                        }
                    }
                }
                if st.path_length == max_depth {
                    return Visit::Stop;
                }
                if is_specular(bsdf, self.settings.specular_threshold) {
                    // A rough surface followed as specular (rough glass, roughness below the
                    // threshold): the light it reflects or refracts towards the camera by a
                    // light sample with MIS against the walk's BSDF sample, as the path tracer
                    // does; BSDF sampling alone makes fireflies of a small light's highlight.
                    if bsdf.flags().has_smooth() {
                        l += st.throughput * sample_light_mis(scene, si, bsdf, sampler);
                    }
                    return Visit::Continue;
                }
                l += st.throughput * self.first_hit(scene, si, bsdf, sampler, st.path_length);
                Visit::Stop
            },
        );
        if escaped {
            // Seen directly or through specular surfaces only: MIS-weighted against the light
            // sample of the last rough specular vertex (1 after the camera or a delta lobe).
            l += escaped_emission_mis(scene, &state);
        }
        l
    }

    /// The light leaving the camera path's first non-specular hit `si` (reached in `depth`
    /// segments) towards the camera, per unit throughput: direct light by NEE, the caustic map,
    /// and indirect light from the irradiance cache or by final gathering (module
    /// documentation); with `direct_visualization` the global map's estimate instead.
    fn first_hit(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        sampler: &mut Sampler,
        depth: u32,
    ) -> Color {
        let max_depth = self.max_depth();
        let limit = self.photon_depth_limit(depth);
        if self.settings.direct_visualization {
            return self.estimate(&self.global, self.global_r2, si, bsdf, limit);
        }
        let light_samples = self.settings.direct_samples.max(1);
        self.count(|c| c.light_samples += light_samples as u64);
        let mut lx = self.direct(scene, si, bsdf, sampler, light_samples);
        lx += self.caustic_estimate(si, bsdf, limit);
        let cached = match (self.cache_for(depth), cache_prepass::cache_key(si, bsdf)) {
            (Some(cache), Some(key)) => {
                if si.wi.z > 0.0 {
                    let (p, n) = (si.p, si.ns());
                    let clearance = cache_prepass::clearance(scene, si, cache_prepass::irrcache_r_max(scene));
                    let q = Query { p, n, clearance, key };
                    let e = cache.irradiance(q).or_else(|| cache.irradiance_relaxed(q));
                    if e.is_some() {
                        self.count(|c| c.cache_served += 1);
                    }
                    match (e, bsdf) {
                        (Some(e), Bsdf::Diffuse(d)) => Some(d.reflectance.eval(si) * e * INV_PI),
                        // Rough plastic: the diffuse base from the cache's E_T, the coating's
                        // reflection by one sample of its own lobe (module documentation).
                        (Some(e), Bsdf::RoughPlastic(rp)) => {
                            let mut l = rp.diffuse_factor(si) * e;
                            if depth + 1 < max_depth {
                                self.count(|c| c.gather_rays += 1);
                                if let Some((wo, pdf, weight)) = rp.sample_specular(si, sampler.next_2d()) {
                                    let world = si.to_world(wo);
                                    let corr = shading_correction(TransportMode::Radiance, si, world, wo);
                                    if let Some(corr) = corr {
                                        let ray = Scene::spawn_ray(si, world);
                                        l += weight * corr * self.gather(scene, ray, sampler, false, pdf, depth + 1);
                                    }
                                }
                            }
                            Some(l)
                        }
                        _ => None,
                    }
                } else {
                    // Seen from behind: a one-sided diffuse surface reflects nothing.
                    Some(Color::BLACK)
                }
            }
            _ => None,
        };
        if let Some(indirect) = cached {
            // Ward et al. 1988: L = ρ/π · E(x) for the Lambertian lobe.
            lx += indirect;
        } else if depth + 1 < max_depth {
            // Indirect light needs two more segments: x → y and one from y.
            let fallback = self.irradiance_cache.is_some() && cache_prepass::cache_key(si, bsdf).is_some();
            let n = if bsdf.flags().intersects(BsdfFlags::DIFFUSE) {
                self.settings.gather_samples
            } else {
                self.settings.glossy_samples
            };
            self.count(|c| {
                c.gather_rays += n as u64;
                c.fallback_gathers += fallback as u64;
            });
            let mut indirect = Color::BLACK;
            for _ in 0..n {
                let Some(bs) = bsdf.sample(TransportMode::Radiance, si, sampler.next_1d(), sampler.next_2d()) else {
                    continue;
                };
                let delta = bs.flags.intersects(BsdfFlags::DELTA);
                let pdf = if delta { f32::INFINITY } else { bs.pdf };
                let ray = Scene::spawn_ray(si, bs.wo);
                indirect += bs.weight * self.gather(scene, ray, sampler, delta, pdf, depth + 1);
            }
            if n > 0 {
                lx += indirect / n as f32;
            }
        }
        lx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::irradiance_cache::HemisphereGather;
    use crate::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
    use crate::scene::xml::{load_str, LoadOptions};
    use glam::{Vec2, Vec3};
    use rayon::prelude::*;

    fn default_scene(res: u32) -> Scene {
        let opts = LoadOptions { defaults: vec![("res".into(), res.to_string())] };
        load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, std::path::Path::new("."), &opts).unwrap().scene
    }

    fn small_maps() -> PhotonMapSettings {
        PhotonMapSettings { global_photons: 2000, caustic_photons: 0, irradiance_cache: false, ..Default::default() }
    }

    /// The footprint of the centre pixel on the back wall (z = −1, seen head-on from
    /// z = 3.9): distance × 2 tan(fov/2)/width.
    #[test]
    fn site_footprint_is_the_pixel_size_on_the_surface() {
        let scene = default_scene(64);
        let pm = PhotonMapper::build(&scene, small_maps(), 1, None, None, None);
        let mut sampler = Sampler::new(1, 2, 3, 4);
        let site = pm.site(&scene, Vec2::new(32.0, 32.0), &mut sampler).expect("back wall");
        let expect = 4.9 * 2.0 * (39.3f32.to_radians() / 2.0).tan() / 64.0;
        assert!((site.si.p.z + 1.0).abs() < 1e-3, "{:?}", site.si.p);
        assert!((site.footprint - expect).abs() < 0.01 * expect, "{} vs {expect}", site.footprint);
    }

    /// A gather ray from a point right next to a vertical edge of the box hits the wall at a
    /// distance well below the lookup radius: the near-hit rule replaces the estimate there by
    /// one more bounce, which the lookup radius switches on and off.
    #[test]
    fn near_gather_hits_take_one_more_bounce() {
        let scene = default_scene(16);
        let settings = PhotonMapSettings { global_photons: 200_000, ..small_maps() };
        let pm = PhotonMapper::build(&scene, settings.clone(), 1, None, None, None);
        // From 0.01 in front of the back wall and 0.01 from the red wall, straight at the back
        // wall: the hit lies 0.01 from the vertical edge between the two.
        let ray = Ray::new(Vec3::new(-0.99, 0.0, -0.99), Vec3::new(0.0, 0.0, -1.0));
        let run = |pm: &PhotonMapper| {
            let mut sum = Color::BLACK;
            for i in 0..2000 {
                let mut s = Sampler::new(7, 0, i, 0);
                sum += pm.gather_hit(&scene, ray, &mut s, false, INV_PI, 2).0;
            }
            sum / 2000.0
        };
        let with = run(&pm);
        let mut far = pm;
        far.near_area = 0.0; // always the estimate
        let without = run(&far);
        eprintln!("near-hit bounce {with:?}, estimate {without:?}");
        // The estimate at the wall's edge sees half a disc of photons (about half the
        // radiance); the extra bounce does not.
        assert!(with.average() > 1.2 * without.average(), "{with:?} vs {without:?}");
    }

    /// Diagnostic behind the defaults (bench/RESULTS.md): the default cache on the default scene
    /// at 64² against a 1 058-ray gather with the same photon maps at one jittered point per
    /// pixel. About 60 s on 2 cores:
    /// `cargo test --release -p caustic --lib cache_interpolation_error -- --ignored --nocapture`.
    #[test]
    #[ignore = "about 60 s: reports the cache's interpolation error"]
    fn cache_interpolation_error() {
        let res = 64u32;
        let scene = default_scene(res);
        let started = Instant::now();
        let pm = PhotonMapper::build(&scene, PhotonMapSettings::default(), 7, None, None, None);
        let build = started.elapsed().as_secs_f64();
        let cache = pm.irradiance_cache().expect("cache on by default");
        let point = |i: u32| {
            let mut s = Sampler::new(99, 5, i, 0);
            let pos = Vec2::new((i % res) as f32, (i / res) as f32) + s.next_2d();
            // Diffuse points only: this compares plain irradiance (key 0).
            pm.first_cached_hit(&scene, scene.camera.generate_ray(pos, Vec2::splat(0.5)), &mut s)
                .and_then(|(si, bsdf, _, _)| matches!(bsdf, Bsdf::Diffuse(_)).then_some(si))
        };
        let hemisphere = HemisphereGather::new(23);
        let pairs: Vec<Option<(f64, f64)>> = (0..res * res)
            .into_par_iter()
            .map(|i| {
                let si = point(i)?;
                let (mut s, mut j) = (Sampler::new(99, 6, i, 0), Sampler::new(99, 7, i, 0));
                let mut buf = Vec::new();
                let dense = hemisphere.record(
                    si.p,
                    &si.sh_frame,
                    0.0,
                    1.0,
                    &mut buf,
                    || j.next_2d(),
                    |d| {
                        pm.gather_hit(
                            &scene,
                            Scene::spawn_ray(&si, d),
                            &mut s,
                            false,
                            si.sh_frame.to_local(d).z * INV_PI,
                            2,
                        )
                    },
                )?;
                let (p, n) = (si.p, si.ns());
                let clearance = cache_prepass::clearance(&scene, &si, cache_prepass::irrcache_r_max(&scene));
                let q = Query { p, n, clearance, key: 0 };
                let cached = cache.irradiance(q).or_else(|| cache.irradiance_relaxed(q))?;
                Some((cached.average() as f64, dense.e.average() as f64))
            })
            .collect();
        let (mut se, mut sum_d, mut sum_e, mut count) = (0.0, 0.0, 0.0, 0usize);
        let mut blocks = vec![(0.0f64, 0.0f64); 64];
        for (i, pair) in pairs.iter().enumerate() {
            let Some((c, e)) = *pair else { continue };
            se += (c - e) * (c - e);
            sum_d += c - e;
            sum_e += e;
            count += 1;
            let (x, y) = (i as u32 % res, i as u32 / res);
            let b = &mut blocks[(y / 8 * 8 + x / 8) as usize];
            b.0 += c - e;
            b.1 += e;
        }
        let block_err = blocks.iter().map(|b| (b.0 / b.1.max(1e-9)).abs()).sum::<f64>() / 64.0;
        eprintln!(
            "{} records, {} gather rays, preprocess {build:.2} s; over {count} points: rms error {:.2}% of the mean E \
             (the dense gather's own noise is about 2 %), mean {:+.2}%, 8x8 blocks {:.2}%",
            cache.len(),
            cache.gather_rays,
            100.0 * (se / count as f64).sqrt() / (sum_e / count as f64),
            100.0 * sum_d / sum_e,
            100.0 * block_err
        );
        assert!(block_err < 0.03, "8x8 block error {:.2}%", 100.0 * block_err);
    }
}
