//! The progressive engine: one pass = (eye pass where the method needs one) + photon pass +
//! update, for the three rules of [`super::ProgressiveMethod`].
//!
//! **Eye side.** A camera ray follows specular surfaces ([`is_specular`], the one rule) and
//! collects the emission it meets on the way (area lights hit directly or through specular
//! chains, infinite lights on escape: next-event estimation cannot find those). At a rough
//! surface followed as specular (roughness below the threshold) it also takes one light
//! sample, MIS-weighted (power heuristic) against the walk's BSDF sample, whose emission hits
//! are weighted alike: a point light's highlight in such a surface has no other path (ppm's
//! fixed hit points keep theirs, as they keep the rest of their eye path). Its first
//! non-specular hit within `max_depth` is the *visible point* x, with throughput β. At x,
//! direct light comes from next-event estimation (one light sample and one BSDF sample, MIS
//! with the power heuristic, as in [`crate::integrator::path`]); everything else from the
//! photons of the pass: the photon pass stores no photon at the first hit from a light.
//! sppm and pppm trace one camera ray per pixel and pass, its offset drawn from the film's
//! reconstruction filter ([`crate::film::FilterSampler`]: filter importance sampling as in pbrt-v4, so the
//! per-pixel estimate is the same filtered pixel the path tracer's film splats — pbrt-v3's SPPM
//! ignores the filter, which turns a Gaussian-filtered reference into a box-filtered one —
//! with Mitsuba's border pixels, [`crate::film::BorderCorrection`]). sppm with a filter wider than a
//! pixel splats each camera sample's emission and direct light to every pixel its filter
//! covers ([`super::eye_film`], Σ w·L / Σ w over all passes in the state's `eye`), and the
//! first sample's photon estimate of the pass likewise (`eye_photons`); only the photon
//! statistics N, R (and τ) of that visible point stay with the pixel. ppm
//! traces `ppm_samples` stratified rays per pixel (warped by the same filter sampler)
//! once, with pass key 0, and keeps those hit points (re-traced identically on resume), with a
//! fresh NEE sample every pass.
//!
//! **Gather.** The photons of the pass go into a [`HashGrid`] (cell edge 2 × the mean radius
//! of the slots that have received photons); each visible point sums, over the photons within
//! its radius whose normal agrees with its own (`cos > 0.5`, either side on transmissive
//! surfaces, as [`crate::photon::EstimateSettings::accepts`]) and whose path is short enough
//! for `max_depth` (eye segments + photon segments ≤ max_depth),
//! Φ = β · Σ f_r(x, ω_o, ω_p) Φ_p  and  M = the number of those photons
//! (f_r without the cosine: [`Bsdf::eval`] includes |cos θ|, divided out as in
//! `integrator::photon_map`). Each slot is gathered by one thread in the grid's fixed order, so
//! a pass is bit-identical for any thread count.
//!
//! **Splat** (`estimate = splat`, [`super::splat`]): the same sums the other way round. Each
//! slot's visible point and radius are found first (the first camera sample's eye path, kept
//! with its sampler so that its direct light continues exactly as in the fused loop; ppm's
//! fixed points), the photons (in trace order, no photon grid) are splatted into a grid over
//! the visible points with the same kernel ([`Receiver`], shared with the gather), and the
//! fused loop then takes each slot's Σ and M from the splat. M, the radii and the eye side are
//! bit-identical to the gather's; Φ differs by the order of its f32 sum.
//!
//! **Updates** (photon fluxes are already divided by the paths of their pass):
//! * ppm / sppm (Hachisuka et al. 2008, eqs. 6–11; Hachisuka & Jensen 2009, §4):
//!   if M > 0: N' = N + αM, R'² = R²·N'/(N + M), τ' = (τ + Φ)·R'²/R²;
//!   L = ld/passes + τ/(passes·π·R²). τ_N/R_N² = Σ_i Φ_i/R_i², so the photon term is the mean
//!   of the per-pass estimates Φ_i/(π R_i²), which sppm with shared samples averages over
//!   neighbouring pixels instead (`eye_photons`, [`super::eye_film`]).
//! * pppm (Knaus & Zwicker 2011, eq. 15 and §4.2): pass i (1-based) adds
//!   ld_i + Φ_i/(π r_i²) to `ld`, L = ld/passes, and r²_{i+1} = r²_i·(i + α)/(i + 1).
//!
//! **Footprint radii** (issue 18, `footprint_scale` > 0). The camera ray of the visible point
//! carries its pixel's ray differential through the specular chain ([`super::footprint`]);
//! at x the pixel footprint w(x) gives r₀(x) = `footprint_scale` · w(x) within scene-relative
//! bounds. ppm/sppm: a slot takes r₀ of its current visible point times the pass schedule
//! √s_i, s_i = Π_{j=1}^{i−1} (j + α)/(j + 1) ≈ i^(α−1) (pass i, 1-based), for every pass until
//! its first photons arrive; from then on Hachisuka's rule above shrinks it (its R² → 0 is
//! what makes the estimate consistent, whatever R₀). pppm: pass i gathers with
//! r_i(x)² = r₀(x)² · r_i²/r₁², the global sequence's shrink applied to each visible point's
//! own radius, so every pass is a kernel estimate with a radius fixed before its photons are
//! traced, and r_i(x) → 0 at the rate Knaus & Zwicker need. A caustic focused by glass is
//! then gathered at the pixel's own size instead of the scene's global radius (the blur of
//! the focused spot), and the walls seen through a magnifying ball get a radius as large as
//! their magnified pixel.
//!
//! **Photon differentials** (issue 18, `kernel = differential`). The photon pass traces
//! photon differentials for caustic paths (LS+D: every scattering before the photon
//! specular, [`crate::photon::differential`]) and stores those photons apart, each with the
//! elliptical footprint its share of the pass's `photons_per_pass` paths spans; every other
//! photon stays in the grid with the constant kernel, so the two estimates add without
//! counting a photon twice. Pass i (0-based) scales every footprint by
//! `differential_scale` · √s_i and bounds its semi-axes to [`differential_min_radius`,
//! `differential_max_radius`] · scene radius · √s_i, with s_i the pass schedule of the
//! footprint radii above (≈ (i + 1)^(α−1)). Each visible point (the first camera sample's)
//! adds β Σ f_r Φ_p K_p(x) over the footprints covering it ([`footprint_estimate`]: the
//! constant kernel's photon filter, each photon's own Epanechnikov kernel, ∫ K dA = 1) to the
//! pass's direct light, which every method averages over passes (`ld`). So each pass is a
//! kernel estimate whose kernels were fixed before its photons were traced and shrink at the
//! rate of Knaus & Zwicker's pppm radii: the average converges as pppm does, for sppm and ppm
//! too (their per-pixel statistics then hold the other photons only). A photon focused by
//! glass keeps the tiny footprint of its focus, where the radius of a visible point holds the
//! blur of the scene-relative global radius.
//!
//! **Random numbers.** Eye paths are keyed (seed, pass, pixel, [`EYE_KEY`] | sample), ppm's
//! per-pass NEE (seed, pass, slot, [`NEE_KEY`]) and photon path j (seed, pass, j, 0)
//! ([`crate::photon::tracer::trace_photon_pass`]): the streams never overlap, and `pass` is the 0-based pass index.
//!
//! **Memory.** The photon buffer, the tracer's chunk buffers, the grid and (ppm) the fixed hit
//! points are owned by the renderer and reused every pass; a pass allocates nothing once they
//! have reached their peak size.

use super::eye_film::{EyeFilm, FilmSample, STRIP_ROWS};
use super::footprint::{camera_differential, initial_radius_from_footprint, pixel_footprint, scatter, surface_frame};
use super::splat::SplatBuffers;
use super::volume::{self, VolumePass};
use super::{PhotonEstimate, PhotonKernel, ProgressiveMethod, ProgressiveSettings};
use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::film::PixelFilter;
use crate::geometry::differential::{RayDifferential, SurfaceFrame};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler};
use crate::photon::differential::FootprintPhoton;
use crate::photon::record::MAX_STORED_DEPTH;
use crate::photon::tracer::{
    is_specular, trace_photon_pass_into, trace_photon_pass_with_volume, PhotonPassBuffers, PhotonPassOutput,
    PhotonPassSettings, MAX_BOUNCES,
};
use crate::photon::{EstimateSettings, Photon};
use crate::scene::Scene;
use crate::spatial::footprint_bvh::FootprintBvh;
use crate::spatial::HashGrid;
use crate::transport::{area_emission_mis, emission_mis_weight, escaped_emission_mis, sample_light_mis};
use crate::transport::{walk, MisConsts, SegmentEnding, SubpathState, SurfaceVertex, Vertex, Visit, WalkSettings};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Everything a checkpoint holds: resuming from it continues the render exactly. Per-slot
/// arrays have `width · height · slots_per_pixel` entries, slot `s` of pixel `(x, y)` at
/// `(y · width + x) · slots_per_pixel + s`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressiveState {
    pub method: ProgressiveMethod,
    pub width: u32,
    pub height: u32,
    /// 1 for sppm/pppm, `ppm_samples` for ppm.
    pub slots_per_pixel: u32,
    pub seed: u64,
    /// Completed passes.
    pub passes: u32,
    /// Photon paths emitted over all completed passes.
    pub photons_emitted: u64,
    /// Wall-clock seconds over all completed passes (summed over resumed sessions).
    pub elapsed_secs: f64,
    /// pppm: the global radius² of the next pass; ppm/sppm: the initial radius² used.
    pub radius2: f64,
    /// ppm/sppm: Σ over passes of direct light + emission seen through specular chains;
    /// pppm: Σ over passes of the whole pass estimate.
    pub ld: Vec<[f64; 3]>,
    /// ppm/sppm: accumulated flux τ (per-pass normalised photon flux × BSDF × throughput);
    /// with `eye_photons` the image takes the photons from there and τ is the pixel's own
    /// statistic only. pppm: unused (zeros).
    pub tau: Vec<[f64; 3]>,
    /// ppm/sppm: the photon count statistic N. pppm: unused (zeros).
    pub n: Vec<f64>,
    /// ppm/sppm: the current radius² R² of each slot. pppm: the global radius² of the last
    /// pass (the initial one before the first pass), the same in every slot.
    pub r2: Vec<f64>,
    /// sppm with a filter wider than a pixel: per pixel, Σ over passes of the camera
    /// samples' emission and direct light splatted to it and of their weights,
    /// (Σ w·L, Σ w) as a film holds them ([`super::eye_film`]); `ld` then holds the rest.
    /// Empty where each pixel's camera samples stay in it (ppm, pppm, the box filter, sppm
    /// renders begun before checkpoint version 6), whose `ld` holds them.
    pub eye: Vec<[f64; 4]>,
    /// sppm with a filter wider than a pixel (checkpoint version 7): per pixel, Σ over passes
    /// of the first camera sample's photon estimate Φ_i/(π R_i²) (and the footprint photons')
    /// splatted to it, and of those samples' weights ([`super::eye_film`]); the image then
    /// takes the photons from here and `tau` only keeps the per-pixel statistic that drives
    /// the radius. Empty where each pixel keeps its photons (with `eye` empty, and sppm
    /// renders begun with checkpoint version 6).
    pub eye_photons: Vec<[f64; 4]>,
}

impl ProgressiveState {
    /// Number of slots (entries of the per-slot arrays).
    pub fn slots(&self) -> usize {
        self.width as usize * self.height as usize * self.slots_per_pixel as usize
    }

    /// The current estimate of one slot.
    #[inline]
    fn slot_radiance(&self, slot: usize) -> [f64; 3] {
        if self.passes == 0 {
            return [0.0; 3];
        }
        let p = self.passes as f64;
        let ld = self.ld[slot];
        let eye = self.eye_radiance(slot);
        match self.method {
            ProgressiveMethod::Pppm => [0, 1, 2].map(|c| ld[c] / p + eye[c]),
            ProgressiveMethod::Sppm if !self.eye_photons.is_empty() => {
                // τ_N/(π R_N²) = Σ_i Φ_i/(π R_i²) (each update scales τ by R'²/R²): the sum of
                // per-pass estimates, which the shared film averages over neighbouring pixels.
                let photons = ratio(self.eye_photons.get(slot));
                [0, 1, 2].map(|c| ld[c] / p + eye[c] + photons[c])
            }
            ProgressiveMethod::Ppm | ProgressiveMethod::Sppm => {
                // L = ld/passes + τ/(passes·π·R²) (τ holds per-pass normalised flux).
                let r2 = self.r2[slot];
                let density = if r2 > 0.0 { 1.0 / (p * std::f64::consts::PI * r2) } else { 0.0 };
                let tau = self.tau[slot];
                [0, 1, 2].map(|c| ld[c] / p + tau[c] * density + eye[c])
            }
        }
    }

    /// The shared camera samples' estimate Σ w·L / Σ w at a slot (sppm has one slot per
    /// pixel); black without [`Self::eye`].
    #[inline]
    pub fn eye_radiance(&self, slot: usize) -> [f64; 3] {
        ratio(self.eye.get(slot))
    }

    /// The current estimate, one colour per pixel (row-major, top row first).
    pub fn image(&self) -> Vec<Color> {
        let k = self.slots_per_pixel.max(1) as usize;
        let pixels = self.width as usize * self.height as usize;
        (0..pixels)
            .map(|px| {
                let mut sum = [0.0f64; 3];
                for slot in px * k..(px + 1) * k {
                    let l = self.slot_radiance(slot);
                    for c in 0..3 {
                        sum[c] += l[c];
                    }
                }
                Color::new((sum[0] / k as f64) as f32, (sum[1] / k as f64) as f32, (sum[2] / k as f64) as f32)
            })
            .collect()
    }

    /// The current lookup radius per pixel (mean over the pixel's slots; pppm: the global one).
    pub fn radius_image(&self) -> Vec<f32> {
        let k = self.slots_per_pixel.max(1) as usize;
        self.r2.chunks(k).map(|s| (s.iter().map(|r2| r2.max(0.0).sqrt()).sum::<f64>() / k as f64) as f32).collect()
    }

    /// Mean lookup radius over slots (pppm: the global radius of the last pass).
    pub fn mean_radius(&self) -> f64 {
        if self.r2.is_empty() {
            return self.radius2.max(0.0).sqrt();
        }
        self.r2.iter().map(|r2| r2.max(0.0).sqrt()).sum::<f64>() / self.r2.len() as f64
    }
}

/// A shared film's pixel (Σ w·L, Σ w) as L; black without samples.
#[inline]
fn ratio(e: Option<&[f64; 4]>) -> [f64; 3] {
    match e {
        Some(e) if e[3] > 0.0 => [e[0] / e[3], e[1] / e[3], e[2] / e[3]],
        _ => [0.0; 3],
    }
}

/// What one pass did.
#[derive(Clone, Copy, Debug)]
pub struct PassStats {
    /// 1-based number of the pass just completed.
    pub pass: u32,
    pub pass_time: Duration,
    pub mean_radius: f64,
    /// Photon paths emitted in this pass.
    pub photons_emitted: u64,
    /// Photons stored (at non-specular surfaces) in this pass.
    pub photons_stored: usize,
}

/// Sampler key bit (4th word) of eye paths; photon paths use 0 there.
pub const EYE_KEY: u32 = 1 << 30;
/// Sampler key bit of ppm's per-pass next-event estimation at its fixed hit points.
pub const NEE_KEY: u32 = 1 << 29;
/// Photon paths per parallel batch (the stop flag is checked between batches).
const BATCH_PATHS: usize = 65_536;
/// Eye paths longer than this many segments continue by Russian roulette (keeps endless
/// specular chains finite without bias), as in `integrator::photon_map`.
pub(super) const EYE_RR_DEPTH: u32 = 16;

/// A visible point: the first non-specular hit of an eye path.
#[derive(Clone, Copy, Debug)]
pub(super) struct VisiblePoint {
    pub(super) si: SurfaceInteraction,
    /// Throughput of the eye path up to x (importance × specular weights).
    pub(super) beta: Color,
    /// Eye segments up to x (1: seen directly).
    pub(super) depth: u32,
    /// The camera path's pixel footprint at x (world units, [`super::footprint`]); 0 when the
    /// eye path carried no differential.
    pub(super) footprint: f32,
}

/// `estimate = splat`: one slot's eye side, found before the photons are splatted.
#[derive(Clone, Debug)]
struct EyeSlot {
    /// sppm/pppm: the first camera sample's eye path (ppm: unused, its hit points are fixed).
    hit: EyeHit,
    /// sppm/pppm: that sample's sampler after `trace_eye`, which its direct light continues.
    sampler: Sampler,
    /// sppm/pppm: where that sample lies on the film, for [`EyeFilm`].
    film: FilmSample,
    /// The slot's radius² for this pass.
    r2: f64,
    /// The slot's visible point in the splat's point list (`u32::MAX`: none).
    point: u32,
}

/// What an eye path found: the emission on its way and its visible point, if any.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct EyeHit {
    pub(super) emitted: Color,
    pub(super) point: Option<VisiblePoint>,
}

/// Runs passes of one progressive method on a scene, holding the state and the per-pass
/// buffers (reused every pass: memory does not grow with the number of passes).
pub struct ProgressiveRenderer<'s> {
    pub scene: &'s Scene,
    pub settings: ProgressiveSettings,
    state: ProgressiveState,
    /// ppm: the fixed hit points, one per slot (traced at the first pass run).
    fixed: Vec<EyeHit>,
    fixed_ready: bool,
    photons: Vec<Photon>,
    /// The pass's photons in the grid's slot order (queries read them next to the grid's
    /// own arrays: 1.3–1.6× faster than indexing `photons`, bench/RESULTS.md "Hash grid").
    sorted: Vec<Photon>,
    grid: HashGrid,
    photon_buffers: PhotonPassBuffers,
    /// Camera samples are drawn from the film's filter (a per-pixel estimator cannot splat).
    filter: PixelFilter,
    /// `estimate = splat`: the slots' eye side, the visible points' kernels and the splat's
    /// grid and sums ([`super::splat`]), reused every pass.
    eye_slots: Vec<EyeSlot>,
    receivers: Vec<Receiver>,
    splat: SplatBuffers,
    /// Scenes with media: the pass's volume photons and their BVH ([`super::volume`]).
    volume: Option<VolumePass>,
    /// `kernel = differential`: the tracer's buffer for the pass's caustic photons with their
    /// footprints, and the hierarchy they are handed to (the two swap their allocations every
    /// pass: no copy, nothing allocated once both have reached their peak size).
    footprint_photons: Vec<FootprintPhoton>,
    footprints: FootprintBvh<FootprintPhoton>,
    /// sppm with a filter wider than a pixel: the strips' buffers into which camera samples
    /// splat their emission and direct light ([`super::eye_film`]).
    eye_film: EyeFilm,
}

/// Whether a fresh render shares each camera sample's own estimate between the pixels whose
/// filter covers it ([`super::eye_film`]): sppm with any filter but the box. Not pppm: its
/// passes are independent so that batches rendered apart merge into exactly one render
/// ([`crate::passes`]), and the shared estimate is a ratio over all passes, which does not
/// split into batches. Not ppm: its hit points are fixed.
fn shares_eye_samples(settings: &ProgressiveSettings, filter: crate::film::Filter) -> bool {
    settings.method == ProgressiveMethod::Sppm && EyeFilm::shares(filter)
}

/// α as used by the engine: values outside (0, 1] are clamped into it, NaN becomes 2/3 (the
/// scene loader rejects them; this only keeps the state finite for programmatic settings).
fn effective_alpha(alpha: f32) -> f64 {
    if alpha.is_nan() {
        2.0 / 3.0
    } else {
        (alpha as f64).clamp(1e-3, 1.0)
    }
}

/// The initial radius: `initial_radius` when positive and finite, else Mitsuba 0.6's
/// automatic 5 · scene radius / max(width, height).
pub fn initial_radius(scene: &Scene, settings: &ProgressiveSettings) -> f32 {
    if settings.initial_radius > 0.0 && settings.initial_radius.is_finite() {
        settings.initial_radius
    } else {
        5.0 * scene.radius / scene.camera.width.max(scene.camera.height).max(1) as f32
    }
}

/// Camera samples per pixel and pass for emission and direct light (sppm, pppm):
/// `eye_samples`, or with 0 (automatic) about one eye path per photon path,
/// ⌈photons_per_pass / pixels⌉ clamped to [1, 64] — so neither side dominates a pass.
pub fn eye_samples(settings: &ProgressiveSettings, width: u32, height: u32) -> u32 {
    if settings.eye_samples > 0 {
        return settings.eye_samples;
    }
    let pixels = (width as u64 * height as u64).max(1);
    (settings.photons_per_pass as u64).div_ceil(pixels).clamp(1, 64) as u32
}

/// Slots per pixel for these settings.
pub fn slots_per_pixel(settings: &ProgressiveSettings) -> u32 {
    match settings.method {
        ProgressiveMethod::Ppm => settings.ppm_samples.max(1),
        ProgressiveMethod::Sppm | ProgressiveMethod::Pppm => 1,
    }
}

impl<'s> ProgressiveRenderer<'s> {
    /// A fresh render (no pass done yet) with the camera's resolution.
    pub fn new(scene: &'s Scene, settings: ProgressiveSettings, seed: u64) -> ProgressiveRenderer<'s> {
        let (width, height) = (scene.camera.width, scene.camera.height);
        let slots_per_pixel = slots_per_pixel(&settings);
        let n = width as usize * height as usize * slots_per_pixel as usize;
        let radius2 = (initial_radius(scene, &settings) as f64).powi(2);
        let state = ProgressiveState {
            method: settings.method,
            width,
            height,
            slots_per_pixel,
            seed,
            passes: 0,
            photons_emitted: 0,
            elapsed_secs: 0.0,
            radius2,
            ld: vec![[0.0; 3]; n],
            tau: vec![[0.0; 3]; n],
            n: vec![0.0; n],
            r2: vec![radius2; n],
            eye: if shares_eye_samples(&settings, scene.filter) {
                vec![[0.0; 4]; width as usize * height as usize]
            } else {
                Vec::new()
            },
            eye_photons: if shares_eye_samples(&settings, scene.filter) {
                vec![[0.0; 4]; width as usize * height as usize]
            } else {
                Vec::new()
            },
        };
        ProgressiveRenderer::with_state(scene, settings, state)
    }

    /// pppm only: a render whose next pass is pass `first_pass` (0-based) of the global
    /// sequence, with that pass's radius (the recurrence of [`Self::run_pass`] applied
    /// `first_pass` times, so the radius is bit-identical to a render that ran the earlier
    /// passes). Its `ld` then sums only the passes run from here: batches of passes rendered
    /// apart add up to one render ([`crate::passes`]).
    pub fn pppm_starting_at(
        scene: &'s Scene,
        settings: ProgressiveSettings,
        seed: u64,
        first_pass: u32,
    ) -> Result<ProgressiveRenderer<'s>, String> {
        if settings.method != ProgressiveMethod::Pppm {
            return Err(format!(
                "'{}' passes depend on all earlier passes (per-pixel statistics); only pppm passes are independent",
                settings.method.name()
            ));
        }
        let mut r = ProgressiveRenderer::new(scene, settings, seed);
        let alpha = effective_alpha(r.settings.alpha);
        for i in 1..=first_pass {
            r.state.radius2 *= (i as f64 + alpha) / (i as f64 + 1.0);
        }
        let r2 = r.state.radius2;
        r.state.r2.iter_mut().for_each(|x| *x = r2);
        r.state.passes = first_pass;
        Ok(r)
    }

    fn with_state(scene: &'s Scene, settings: ProgressiveSettings, state: ProgressiveState) -> ProgressiveRenderer<'s> {
        let fixed =
            if state.method == ProgressiveMethod::Ppm { vec![EyeHit::default(); state.slots()] } else { Vec::new() };
        ProgressiveRenderer {
            scene,
            settings,
            state,
            fixed,
            fixed_ready: false,
            filter: PixelFilter::new(scene.filter, scene.camera.width, scene.camera.height),
            photons: Vec::new(),
            sorted: Vec::new(),
            grid: HashGrid::new(),
            photon_buffers: PhotonPassBuffers::new(),
            eye_slots: Vec::new(),
            receivers: Vec::new(),
            splat: SplatBuffers::default(),
            volume: scene.has_media().then(VolumePass::default),
            footprint_photons: Vec::new(),
            footprints: FootprintBvh::build(Vec::new()),
            eye_film: EyeFilm::default(),
        }
    }

    /// Continues from a checkpointed state; an error names what does not match (method,
    /// resolution, slots).
    pub fn from_state(
        scene: &'s Scene,
        settings: ProgressiveSettings,
        state: ProgressiveState,
    ) -> Result<ProgressiveRenderer<'s>, String> {
        if state.method != settings.method {
            return Err(format!(
                "the checkpoint holds a '{}' render, the scene asks for '{}'",
                state.method.name(),
                settings.method.name()
            ));
        }
        let (w, h) = (scene.camera.width, scene.camera.height);
        if (state.width, state.height) != (w, h) {
            return Err(format!("the checkpoint is {}x{}, the scene renders {w}x{h}", state.width, state.height));
        }
        let k = slots_per_pixel(&settings);
        if state.slots_per_pixel != k {
            return Err(format!(
                "the checkpoint has {} slots per pixel, the settings need {k} (ppm_samples)",
                state.slots_per_pixel
            ));
        }
        let n = state.slots();
        for (name, len) in
            [("ld", state.ld.len()), ("tau", state.tau.len()), ("n", state.n.len()), ("r2", state.r2.len())]
        {
            if len != n {
                return Err(format!("the checkpoint's '{name}' has {len} entries; expected {n}"));
            }
        }
        if !(state.radius2 > 0.0 && state.radius2.is_finite()) {
            return Err(format!("the checkpoint's radius² is {}; expected a finite value > 0", state.radius2));
        }
        let finite3 = |v: &[[f64; 3]]| v.iter().all(|c| c.iter().all(|x| x.is_finite()));
        if !finite3(&state.ld) || !finite3(&state.tau) {
            return Err("the checkpoint's radiance sums hold non-finite values".into());
        }
        if !state.n.iter().all(|x| *x >= 0.0 && x.is_finite()) {
            return Err("the checkpoint's photon counts N are not all finite and ≥ 0".into());
        }
        if !state.eye.is_empty() {
            if state.eye.len() != w as usize * h as usize {
                return Err(format!(
                    "the checkpoint's 'eye' has {} entries; expected {} (one per pixel) or none",
                    state.eye.len(),
                    w as usize * h as usize
                ));
            }
            if !shares_eye_samples(&settings, scene.filter) {
                return Err(format!(
                    "the checkpoint's camera samples are shared between pixels, which '{}' with this scene's filter does not do",
                    settings.method.name()
                ));
            }
            if !state.eye.iter().all(|e| e.iter().all(|x| x.is_finite()) && e[3] >= 0.0) {
                return Err("the checkpoint's shared camera-sample sums hold non-finite or negative weights".into());
            }
        }
        if !state.eye_photons.is_empty() {
            if state.eye_photons.len() != state.eye.len() {
                return Err(format!(
                    "the checkpoint's 'eye_photons' has {} entries; expected {} (as 'eye') or none",
                    state.eye_photons.len(),
                    state.eye.len()
                ));
            }
            if !state.eye_photons.iter().all(|e| e.iter().all(|x| x.is_finite()) && e[3] >= 0.0) {
                return Err("the checkpoint's shared photon sums hold non-finite or negative weights".into());
            }
        }
        if !state.r2.iter().all(|x| *x > 0.0 && x.is_finite()) {
            return Err("the checkpoint's radii are not all finite and > 0".into());
        }
        if !(state.elapsed_secs >= 0.0 && state.elapsed_secs.is_finite()) {
            return Err(format!("the checkpoint's elapsed time is {}", state.elapsed_secs));
        }
        Ok(ProgressiveRenderer::with_state(scene, settings, state))
    }

    /// Runs one pass (eye pass where the method needs one, photon pass, update). `stop` may
    /// end photon tracing early; the pass is then discarded and `None` returned (the state is
    /// that of the last completed pass).
    pub fn run_pass(&mut self, stop: Option<&AtomicBool>) -> Option<PassStats> {
        let start = Instant::now();
        let scene = self.scene;
        let eye = EyeSettings::new(&self.settings);
        let pass = self.state.passes;
        if self.state.method == ProgressiveMethod::Ppm && !self.fixed_ready {
            self.trace_fixed_points(&eye);
        }

        // Photon pass. Photon paths get one segment less than max_depth: the eye path has ≥ 1.
        let photon_settings = self.photon_pass_settings();
        let differential = self.settings.kernel == PhotonKernel::Differential;
        let out = PhotonPassOutput {
            surface: &mut self.photons,
            volume: self.volume.as_mut().map(|v| &mut v.photons),
            footprints: differential.then_some(&mut self.footprint_photons),
        };
        trace_photon_pass_into(scene, &photon_settings, pass, out, &mut self.photon_buffers, stop)?;
        if differential {
            // Footprints at the first pass: `differential_scale` × the photon's share, within
            // the bounds; all three shrink with the pass schedule (module documentation).
            let g = pass_schedule2(effective_alpha(self.settings.alpha), pass).sqrt() as f32;
            let r = scene.radius;
            let (lo, hi) =
                (self.settings.differential_min_radius * r * g, self.settings.differential_max_radius * r * g);
            let scale = self.settings.differential_scale * g;
            for f in self.footprint_photons.iter_mut() {
                f.scale_and_bound(scale, lo, hi);
            }
            self.footprints.rebuild(&mut self.footprint_photons);
        }
        if let Some(v) = self.volume.as_mut() {
            // The volume radius follows the global schedule (d = 2, [`super::volume`]).
            let alpha = effective_alpha(self.settings.alpha);
            let r2 = (initial_radius(scene, &self.settings) as f64).powi(2) * pass_schedule2(alpha, pass);
            v.build(r2.sqrt() as f32);
        }

        if self.settings.estimate == PhotonEstimate::Gather {
            let cell = (2.0 * self.mean_active_radius()) as f32;
            self.grid.build_from(&self.photons, |p| p.position, cell.max(1e-6 * scene.radius));
            // Keep the sorted copy's capacity in step with the photon buffer's (which grows by
            // 1/8 when a pass stores more than ever before), so it reallocates as rarely.
            self.sorted.clear();
            self.sorted.reserve(self.photons.capacity());
            self.grid.gather(&self.photons, &mut self.sorted);
        } else {
            self.eye_and_splat(&eye, pass);
        }

        self.update(&eye, pass);

        let dt = start.elapsed();
        let state = &mut self.state;
        state.passes += 1;
        state.photons_emitted += self.settings.photons_per_pass as u64;
        state.elapsed_secs += dt.as_secs_f64();
        if state.method == ProgressiveMethod::Pppm {
            // Knaus & Zwicker 2011, eq. 15: r²_{i+1} = r²_i (i + α)/(i + 1), i = 1-based pass.
            let i = state.passes as f64;
            let alpha = effective_alpha(self.settings.alpha);
            state.radius2 *= (i + alpha) / (i + 1.0);
        }
        Some(PassStats {
            pass: state.passes,
            pass_time: dt,
            mean_radius: state.mean_radius(),
            photons_emitted: self.settings.photons_per_pass as u64,
            photons_stored: self.photons.len(),
        })
    }

    pub fn state(&self) -> &ProgressiveState {
        &self.state
    }

    pub fn into_state(self) -> ProgressiveState {
        self.state
    }

    pub fn image(&self) -> Vec<Color> {
        self.state.image()
    }

    /// Heap bytes held by the per-pass buffers (capacity, not length): photons (twice: traced
    /// and grid-sorted), the grid, the tracer's chunk buffers and ppm's fixed hit points.
    pub fn buffer_bytes(&self) -> usize {
        (self.photons.capacity() + self.sorted.capacity()) * std::mem::size_of::<Photon>()
            + self.grid.memory_bytes()
            + self.photon_buffers.memory_bytes()
            + self.fixed.capacity() * std::mem::size_of::<EyeHit>()
            + self.eye_slots.capacity() * std::mem::size_of::<EyeSlot>()
            + self.receivers.capacity() * std::mem::size_of::<Receiver>()
            + self.splat.memory_bytes()
            + self.volume.as_ref().map_or(0, VolumePass::memory_bytes)
            + self.footprint_photons.capacity() * std::mem::size_of::<FootprintPhoton>()
            + self.footprints.memory_bytes()
            + self.eye_film.memory_bytes()
    }

    /// Mean radius of the slots that have received photons (all slots when none has; pppm:
    /// the radius of this pass): the grid's cell edge is twice this.
    fn mean_active_radius(&self) -> f64 {
        let s = &self.state;
        if s.method == ProgressiveMethod::Pppm {
            return s.radius2.sqrt();
        }
        let (mut sum, mut count) = (0.0f64, 0usize);
        for (r2, n) in s.r2.iter().zip(&s.n) {
            if *n > 0.0 {
                sum += r2.sqrt();
                count += 1;
            }
        }
        if count > 0 {
            sum / count as f64
        } else {
            s.mean_radius()
        }
    }

    /// ppm: traces the fixed hit points, `ppm_samples` stratified jittered rays per pixel with
    /// pass key 0 (the same on every run and resume).
    fn trace_fixed_points(&mut self, eye: &EyeSettings) {
        let scene = self.scene;
        let (w, seed) = (self.state.width, self.state.seed);
        let k = self.state.slots_per_pixel.max(1) as usize;
        let filter = &self.filter;
        self.fixed.par_chunks_mut(k).enumerate().for_each(|(pixel, slots)| {
            let (x, y) = (pixel as u32 % w, pixel as u32 / w);
            for (s, hit) in slots.iter_mut().enumerate() {
                let mut sampler = Sampler::new(seed, 0, pixel as u32, EYE_KEY | s as u32);
                // Stratified in the unit square, then warped by the filter's inverse CDF (which
                // keeps the strata).
                let (pos, weight) = filter.sample(x, y, stratified(s, k, sampler.next_2d()));
                let lens = sampler.next_2d();
                if weight == 0.0 {
                    // Outside the image ([`crate::film::BorderCorrection`]): no hit point.
                    *hit = EyeHit::default();
                    continue;
                }
                let ray = scene.camera.generate_ray(pos, lens);
                let rd = eye.footprints.then(|| camera_differential(&scene.camera, pos, lens));
                *hit = trace_eye(scene, eye, ray, rd, weight, &mut sampler);
            }
        });
        self.fixed_ready = true;
    }

    /// `estimate = splat`, before [`Self::update`]: each slot's visible point and radius for
    /// this pass, then the photons splatted into them ([`super::splat`]).
    fn eye_and_splat(&mut self, eye: &EyeSettings, pass: u32) {
        self.collect_visible_points(eye, pass);
        self.splat_photons();
    }

    /// Each slot's visible point and radius for this pass (sppm/pppm: its first camera
    /// sample, kept with its sampler so that the update continues it exactly as the gather
    /// does; ppm: the fixed hit point), and the list of visible points with their radii and
    /// kernels that the splat reads.
    fn collect_visible_points(&mut self, eye: &EyeSettings, pass: u32) {
        let scene = self.scene;
        let method = self.state.method;
        let (w, seed) = (self.state.width, self.state.seed);
        let k = self.state.slots_per_pixel.max(1) as usize;
        let radius = SlotRadius::new(scene, &self.settings, &self.state, eye, pass);
        let n_slots = self.state.slots();
        if self.eye_slots.len() != n_slots {
            let blank = EyeSlot {
                hit: EyeHit::default(),
                sampler: Sampler::new(0, 0, 0, 0),
                film: FilmSample::default(),
                r2: 0.0,
                point: u32::MAX,
            };
            self.eye_slots.resize(n_slots, blank);
        }
        let (fixed, filter, st) = (&self.fixed[..], &self.filter, &self.state);
        self.eye_slots.par_chunks_mut(k).enumerate().for_each(|(pixel, slots)| {
            for (s, e) in slots.iter_mut().enumerate() {
                let slot = pixel * k + s;
                let base = if method == ProgressiveMethod::Pppm { radius.pass_r2 } else { st.r2[slot] };
                let vp = match method {
                    ProgressiveMethod::Ppm => fixed[slot].point,
                    ProgressiveMethod::Sppm | ProgressiveMethod::Pppm => {
                        let (hit, sampler, _, film) =
                            trace_camera_sample(scene, eye, filter, seed, pass, w, pixel, 0, None);
                        (e.hit, e.sampler, e.film) = (hit, sampler, film);
                        hit.point
                    }
                };
                e.r2 = vp.as_ref().map_or(base, |vp| radius.r2(vp, base, st.n[slot]));
            }
        });
        let (points, receivers) = (&mut self.splat.points, &mut self.receivers);
        points.clear();
        receivers.clear();
        for (slot, e) in self.eye_slots.iter_mut().enumerate() {
            let vp = if method == ProgressiveMethod::Ppm { &fixed[slot].point } else { &e.hit.point };
            e.point = u32::MAX;
            if let Some(vp) = vp {
                e.point = points.len() as u32;
                // The radius the gather queries with.
                points.push((vp.si.p, (e.r2 as f32).sqrt()));
                receivers.push(Receiver::new(scene, vp, eye.max_depth));
            }
        }
    }

    /// Splats the pass's photons into the visible points [`Self::collect_visible_points`]
    /// listed: `splat.sums`/`splat.counts` per point.
    fn splat_photons(&mut self) {
        let scene = self.scene;
        self.splat.grid.build(&self.splat.points);
        let receivers = &self.receivers[..];
        self.splat.splat(&self.photons, |i, p| {
            let r = &receivers[i as usize];
            r.contribution(&scene.bsdfs[r.bsdf as usize], p)
        });
    }

    /// Benchmarks (`benches/photon_splat.rs`, issue 18): traces the photons and the visible
    /// points of the next pass without running it (the state is unchanged), so that
    /// [`Self::estimate_prepared`] can time the gather and the splat on the same photons and
    /// visible points.
    pub fn prepare_estimate(&mut self) {
        let eye = EyeSettings::new(&self.settings);
        let pass = self.state.passes;
        if self.state.method == ProgressiveMethod::Ppm && !self.fixed_ready {
            self.trace_fixed_points(&eye);
        }
        let photon_settings = self.photon_pass_settings();
        // Without a stop flag the pass always completes; the benchmark's scenes have no media.
        let _ = trace_photon_pass_with_volume(
            self.scene,
            &photon_settings,
            pass,
            &mut self.photons,
            None,
            &mut self.photon_buffers,
            None,
        );
        self.collect_visible_points(&eye, pass);
    }

    /// The photon tracer's settings of every pass.
    fn photon_pass_settings(&self) -> PhotonPassSettings {
        PhotonPassSettings {
            paths: self.settings.photons_per_pass,
            max_depth: if self.settings.max_depth < 0 { -1 } else { (self.settings.max_depth - 1).max(0) },
            rr_depth: self.settings.rr_depth.max(1),
            specular_threshold: self.settings.specular_threshold,
            seed: self.state.seed,
            batch_paths: BATCH_PATHS,
        }
    }

    /// The photon estimate of every visible point [`Self::prepare_estimate`] traced, by
    /// `estimate` (gather: build the photon grid and query it at each point; splat: build the
    /// visible-point grid and splat each photon), whole, as a pass runs it. Returns
    /// (Σ M over the points, Σ of the flux sums' channel means): equal for both up to the
    /// flux sums' rounding.
    pub fn estimate_prepared(&mut self, estimate: PhotonEstimate) -> (u64, f64) {
        match estimate {
            PhotonEstimate::Splat => {
                self.splat_photons();
                let m = self.splat.counts.iter().map(|&m| m as u64).sum();
                (m, self.splat.sums.iter().map(|c| c.average() as f64).sum())
            }
            PhotonEstimate::Gather => {
                let scene = self.scene;
                let cell = (2.0 * self.mean_active_radius()) as f32;
                self.grid.build_from(&self.photons, |p| p.position, cell.max(1e-6 * scene.radius));
                self.sorted.clear();
                self.sorted.reserve(self.photons.capacity());
                self.grid.gather(&self.photons, &mut self.sorted);
                let eye = EyeSettings::new(&self.settings);
                let lookup = Lookup { photons: &self.sorted, grid: &self.grid, max_depth: eye.max_depth };
                let (method, fixed) = (self.state.method, &self.fixed[..]);
                self.eye_slots
                    .par_iter()
                    .enumerate()
                    .map(|(slot, e)| {
                        let vp = if method == ProgressiveMethod::Ppm { &fixed[slot].point } else { &e.hit.point };
                        match vp {
                            Some(vp) => {
                                let (sum, m) = lookup.gather(scene, vp, e.r2);
                                (m as u64, sum.average() as f64)
                            }
                            None => (0, 0.0),
                        }
                    })
                    .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
            }
        }
    }

    /// The eye pass (sppm, pppm) or the fixed points' NEE (ppm), the photon estimate (the
    /// gather, or the sums [`Self::eye_and_splat`] left) and the update, fused per pixel: each
    /// slot is computed by one thread in a fixed order.
    fn update(&mut self, eye: &EyeSettings, pass: u32) {
        let scene = self.scene;
        let method = self.state.method;
        let (w, seed) = (self.state.width, self.state.seed);
        let k = self.state.slots_per_pixel.max(1) as usize;
        let alpha = effective_alpha(self.settings.alpha);
        let radius = SlotRadius::new(scene, &self.settings, &self.state, eye, pass);
        let pass_r2 = radius.pass_r2;
        let photons = &self.sorted[..];
        let grid = &self.grid;
        let fixed = &self.fixed[..];
        let filter = &self.filter;
        let media = self.volume.as_ref();
        let eye_samples = eye_samples(&self.settings, self.state.width, self.state.height);
        let lookup = Lookup { photons, grid, max_depth: eye.max_depth };
        let footprints = (self.settings.kernel == PhotonKernel::Differential).then_some(&self.footprints);
        // The footprint photons' estimate at a visible point (β included), black without.
        let differential = |vp: &VisiblePoint| -> Color {
            match footprints {
                Some(f) => vp.beta * footprint_estimate(scene, f, vp, eye.max_depth),
                None => Color::BLACK,
            }
        };
        // splat: the slots' eye side and photon sums of this pass; gather: none.
        let splatted = self.settings.estimate == PhotonEstimate::Splat;
        let eye_slots = if splatted { &self.eye_slots[..] } else { &[] };
        let (splat_sums, splat_counts) = (&self.splat.sums[..], &self.splat.counts[..]);
        let estimate = |slot: usize, vp: &VisiblePoint, r2: f64| -> (Color, u32) {
            match eye_slots.get(slot) {
                Some(e) => {
                    debug_assert_eq!(e.r2, r2);
                    let i = e.point as usize;
                    (splat_sums.get(i).copied().unwrap_or(Color::BLACK), splat_counts.get(i).copied().unwrap_or(0))
                }
                None => lookup.gather(scene, vp, r2),
            }
        };
        // sppm with a filter wider than a pixel: the camera samples' own part goes to the
        // strips' buffers ([`super::eye_film`]) and from there into every pixel it serves.
        let h = self.state.height;
        let shared = !self.state.eye.is_empty();
        let shared_photons = !self.state.eye_photons.is_empty();
        let strips = self.eye_film.clear(filter.sampler.filter(), w, h, shared);
        let strip_slots = STRIP_ROWS as usize * w as usize * k;
        let st = &mut self.state;
        (
            st.ld.par_chunks_mut(strip_slots),
            st.tau.par_chunks_mut(strip_slots),
            st.n.par_chunks_mut(strip_slots),
            st.r2.par_chunks_mut(strip_slots),
            strips.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(strip_index, (ld, tau, n, r2, strip))| {
                let first_pixel = strip_index * STRIP_ROWS as usize * w as usize;
                for (i, (((ld, tau), n), r2)) in
                    ld.chunks_mut(k).zip(tau.chunks_mut(k)).zip(n.chunks_mut(k)).zip(r2.chunks_mut(k)).enumerate()
                {
                    let pixel = first_pixel + i;
                    for s in 0..k {
                        let slot = pixel * k + s;
                        let mut slot_r2 = if method == ProgressiveMethod::Pppm { pass_r2 } else { r2[s] };
                        let mut ld_pass = Color::BLACK;
                        let mut ld_volume = Color::BLACK;
                        let (mut phi, mut m) = (Color::BLACK, 0u32);
                        match method {
                            ProgressiveMethod::Ppm => {
                                let hit = &fixed[slot];
                                let mut sampler = Sampler::new(seed, pass, slot as u32, NEE_KEY);
                                ld_pass = hit.emitted;
                                if let Some(vp) = &hit.point {
                                    ld_pass += vp.beta * direct_light(scene, &vp.si, &mut sampler);
                                    ld_pass += differential(vp);
                                    slot_r2 = radius.r2(vp, slot_r2, n[s]);
                                    let (sum, count) = estimate(slot, vp, slot_r2);
                                    phi = vp.beta * sum;
                                    m = count;
                                }
                            }
                            ProgressiveMethod::Sppm | ProgressiveMethod::Pppm => {
                                // `eye_samples` camera samples for emission + direct light (their
                                // mean is an unbiased pass estimate of that part); the first one's
                                // visible point also gathers the photons (and the footprints').
                                let mut ld_footprints = Color::BLACK;
                                for j in 0..eye_samples {
                                    // Scenes with media: [`super::volume`] (direct light included;
                                    // `estimate = splat` is refused there, `job::registry`).
                                    let (hit, mut sampler, v, film) = match eye_slots.get(slot) {
                                        Some(e) if j == 0 && media.is_none() => {
                                            (e.hit, e.sampler.clone(), Color::BLACK, e.film)
                                        }
                                        _ => trace_camera_sample(scene, eye, filter, seed, pass, w, pixel, j, media),
                                    };
                                    if v.is_valid() {
                                        ld_volume += v;
                                    }
                                    let mut l = hit.emitted;
                                    if let Some(vp) = hit.point.as_ref().filter(|_| media.is_none()) {
                                        l += vp.beta * direct_light(scene, &vp.si, &mut sampler);
                                    }
                                    if let Some(vp) = &hit.point {
                                        if j == 0 {
                                            ld_footprints = differential(vp);
                                            slot_r2 = radius.r2(vp, slot_r2, n[s]);
                                            let (sum, count) = estimate(slot, vp, slot_r2);
                                            phi = vp.beta * sum;
                                            m = count;
                                        }
                                    }
                                    if shared {
                                        // The first sample also takes this pass's photon
                                        // estimate at its visible point to every pixel its
                                        // filter covers; one that found no visible point (or
                                        // an invalid sum) brings zero and its weight, as it
                                        // does to the pixel it belongs to.
                                        let photons = (shared_photons && j == 0).then(|| {
                                            let mut p = phi * (1.0 / (std::f64::consts::PI * slot_r2)) as f32;
                                            if ld_footprints.is_valid() {
                                                p += ld_footprints;
                                            }
                                            if p.is_valid() {
                                                p
                                            } else {
                                                Color::BLACK
                                            }
                                        });
                                        strip.splat(&filter.sampler, film, Some(l), photons, w, h);
                                    } else if l.is_valid() {
                                        ld_pass += l;
                                    }
                                }
                                ld_pass /= eye_samples as f32;
                                if !shared_photons && ld_footprints.is_valid() {
                                    ld_pass += ld_footprints;
                                }
                                if media.is_some() {
                                    // The volume photons' estimate of the first eye sample.
                                    ld_pass += ld_volume;
                                }
                            }
                        }
                        // NaN, infinite or negative contributions never reach the state.
                        let ld_pass = if ld_pass.is_valid() { ld_pass } else { Color::BLACK };
                        let phi = if phi.is_valid() { phi } else { Color::BLACK };
                        match method {
                            ProgressiveMethod::Pppm => {
                                // Knaus & Zwicker 2011, eq. 9 with a constant kernel: Φ/(π r_i²).
                                let density = 1.0 / (std::f64::consts::PI * slot_r2);
                                for c in 0..3 {
                                    ld[s][c] += ld_pass[c] as f64 + phi[c] as f64 * density;
                                }
                                r2[s] = slot_r2;
                            }
                            ProgressiveMethod::Ppm | ProgressiveMethod::Sppm => {
                                for c in 0..3 {
                                    ld[s][c] += ld_pass[c] as f64;
                                }
                                // The footprint radius of a slot that has not received photons yet.
                                r2[s] = slot_r2;
                                let mut scale = 1.0;
                                if m > 0 {
                                    // Hachisuka et al. 2008, eqs. 7–11: N' = N + αM,
                                    // R'² = R²·N'/(N + M), τ' = (τ + Φ)·R'²/R².
                                    let m = m as f64;
                                    let n_new = n[s] + alpha * m;
                                    let r2_new = r2[s] * n_new / (n[s] + m);
                                    if r2_new > 0.0 && r2_new.is_finite() {
                                        scale = r2_new / r2[s];
                                        n[s] = n_new;
                                        r2[s] = r2_new;
                                    }
                                }
                                for c in 0..3 {
                                    tau[s][c] = (tau[s][c] + phi[c] as f64) * scale;
                                }
                            }
                        }
                    }
                }
            });
        if shared {
            let st = &mut self.state;
            self.eye_film.add_to(&mut st.eye, &mut st.eye_photons);
        }
    }
}

/// Π_{j=1}^{pass} (j + α)/(j + 1): the factor by which pppm's radius² has shrunk before pass
/// `pass` (0-based), Knaus & Zwicker 2011, eq. 15 — ≈ pass^(α−1).
fn pass_schedule2(alpha: f64, pass: u32) -> f64 {
    (1..=pass).fold(1.0, |f, j| f * (j as f64 + alpha) / (j as f64 + 1.0))
}

/// What the eye side needs from the settings.
#[derive(Clone, Copy, Debug)]
pub(super) struct EyeSettings {
    /// Longest path in segments (u32::MAX: unbounded).
    pub(super) max_depth: u32,
    pub(super) specular_threshold: f32,
    pub(super) hide_emitters: bool,
    /// Camera rays carry ray differentials to their visible point (`footprint_scale` > 0).
    footprints: bool,
}

impl EyeSettings {
    fn new(s: &ProgressiveSettings) -> EyeSettings {
        EyeSettings {
            max_depth: if s.max_depth < 0 { u32::MAX } else { s.max_depth as u32 },
            specular_threshold: s.specular_threshold,
            hide_emitters: s.hide_emitters,
            footprints: s.footprint_scale > 0.0 && s.footprint_scale.is_finite(),
        }
    }
}

/// Offset in the pixel of stratified sample `s` of `k`: rows of ⌈√k⌉ cells (the last row may
/// hold fewer), each row as high as its share of the k samples, so every cell has area 1/k and
/// the jittered samples are uniform over the pixel.
fn stratified(s: usize, k: usize, u: Vec2) -> Vec2 {
    let k = k.max(1);
    let s = s.min(k - 1);
    let per_row = (k as f64).sqrt().ceil() as usize;
    let row = s / per_row;
    let in_row = (k - row * per_row).min(per_row);
    let col = s % per_row;
    let y0 = (row * per_row) as f32 / k as f32;
    let h = in_row as f32 / k as f32;
    Vec2::new(((col as f32 + u.x) / in_row as f32).min(1.0 - f32::EPSILON), (y0 + u.y * h).min(1.0 - f32::EPSILON))
}

/// Follows a camera ray through specular surfaces to its visible point, adding the emission it
/// meets (which next-event estimation at a later vertex cannot find).
/// `weight` is the filter-sampling weight of the camera sample ([`crate::film::FilterSampler::sample`]).
/// `rd`: the camera ray's differential, carried through the specular chain to the visible
/// point's footprint ([`super::footprint`]).
fn trace_eye(
    scene: &Scene,
    eye: &EyeSettings,
    ray: Ray,
    mut rd: Option<RayDifferential>,
    weight: f32,
    sampler: &mut Sampler,
) -> EyeHit {
    let mut hit = EyeHit::default();
    if eye.max_depth == 0 {
        return hit;
    }
    // The shared walk (camera side, no MIS quantities): it stops at the first non-specular
    // vertex; Russian roulette from EYE_RR_DEPTH segments keeps endless specular chains
    // finite.
    let settings = WalkSettings::new(TransportMode::Radiance, u32::MAX, EYE_RR_DEPTH, false);
    let hide = eye.hide_emitters;
    let ray = if hide { crate::transport::skip_area_emitters(scene, &ray) } else { ray };
    let mut state = SubpathState { tmax: ray.tmax, ..SubpathState::new(ray.o, ray.d, Color::splat(weight)) };
    let mut escaped = false;
    // The specular vertex the differential was last transferred to, scattered lazily once the
    // walk has chosen the next direction (`st.dir` at the next vertex).
    let mut pending: Option<(SurfaceFrame, SurfaceInteraction)> = None;
    walk(
        scene,
        &settings,
        &MisConsts::NONE,
        &mut state,
        sampler,
        |seg, st| escaped |= seg.ending == SegmentEnding::Escaped && !(hide && st.path_length == 1),
        |v, st, sampler| {
            // Scenes with media take `super::volume::trace_eye`; ppm refuses them
            // (`job::registry::check_media`).
            let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
            if let Some(r) = rd.as_mut() {
                if let Some((frame, prev)) = pending.take() {
                    let prev_bsdf = &scene.bsdfs[scene.shapes[prev.shape as usize].bsdf as usize];
                    *r = scatter(r, &frame, prev_bsdf, &prev, st.dir);
                }
                // Transfer to this hit: the distance along the differential's own ray.
                let t = (si.p - r.o).dot(r.d);
                *r = r.transfer(t, si.ng);
                r.o = si.p;
            }
            if !(hide && st.path_length == 1) {
                // MIS-weighted against the light sample of the previous (rough specular)
                // vertex; 1 after the camera or a delta lobe.
                hit.emitted += area_emission_mis(scene, si, st);
            }
            if st.path_length >= eye.max_depth || st.path_length >= MAX_BOUNCES {
                return Visit::Stop;
            }
            if !is_specular(bsdf, eye.specular_threshold) {
                let footprint = rd.as_ref().map_or(0.0, pixel_footprint);
                let footprint = if footprint.is_finite() { footprint } else { 0.0 };
                hit.point = Some(VisiblePoint { si: *si, beta: st.throughput, depth: st.path_length, footprint });
                return Visit::Stop;
            }
            if bsdf.flags().has_smooth() {
                // A rough surface followed as specular (roughness below the threshold): the
                // light it reflects or refracts towards the camera by a light sample with MIS
                // against the walk's BSDF sample, as `photonmapper` and the path tracer do;
                // without it a point light's highlight in such a surface is lost (no BSDF
                // sample can hit a delta light).
                hit.emitted += st.throughput * sample_light_mis(scene, si, bsdf, sampler);
            }
            if let Some(r) = &rd {
                let shape = &scene.shapes[si.shape as usize];
                pending = Some((surface_frame(shape, si, r.do_dx, r.do_dy), *si));
            }
            Visit::Continue
        },
    );
    if escaped {
        // Seen directly or through specular surfaces only: MIS-weighted against the light
        // sample of the last rough specular vertex.
        hit.emitted += escaped_emission_mis(scene, &state);
    }
    hit
}

/// Direct light leaving `si` towards `si.wi`: one light sample and one BSDF sample combined
/// with the power heuristic (Veach 1997, §9.2.4), as in `integrator::path`. Only called for
/// visible points with at least one segment left within `max_depth`.
fn direct_light(scene: &Scene, si: &SurfaceInteraction, sampler: &mut Sampler) -> Color {
    let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
    // Light sample.
    let mut l = crate::transport::sample_light_mis(scene, si, bsdf, sampler);
    // BSDF sample: emission it reaches directly, weighted against the light sample.
    let receiver = scene.receiver(si);
    if let Some(bs) = bsdf.sample(TransportMode::Radiance, si, sampler.next_1d(), sampler.next_2d()) {
        let ray = Scene::spawn_ray(si, bs.wo);
        let delta = bs.flags.intersects(BsdfFlags::DELTA);
        match scene.intersect(&ray) {
            None => {
                for &li in &scene.infinite_lights {
                    let light = &scene.lights[li as usize];
                    let le = light.radiance_infinite(ray.d);
                    if le.is_black() {
                        continue;
                    }
                    let pdf_li = || light.pdf_li(&scene.shapes, si.p, ray.d, ray.d, ray.d);
                    l += bs.weight * le * emission_mis_weight(scene, li, &receiver, delta, bs.pdf, pdf_li);
                }
            }
            Some(hit) => {
                if let Some(li) = scene.shapes[hit.shape as usize].light {
                    let light = &scene.lights[li as usize];
                    let le = light.radiance_area(hit.ng, &hit, -ray.d);
                    if !le.is_black() {
                        let pdf_li = || light.pdf_li(&scene.shapes, si.p, hit.p, hit.ng, ray.d);
                        l += bs.weight * le * emission_mis_weight(scene, li, &receiver, delta, bs.pdf, pdf_li);
                    }
                }
            }
        }
    }
    l
}

/// Each slot's radius for a pass: the state's, or with footprint radii (issue 18, module
/// documentation) r₀(x) from the camera path's pixel footprint, times the pass schedule's
/// factor √(Π_{j<i} (j + α)/(j + 1)).
struct SlotRadius {
    method: ProgressiveMethod,
    footprints: bool,
    /// pppm: the global radius² of this pass.
    pass_r2: f64,
    global_r2: f64,
    schedule2: f64,
    footprint_scale: f32,
    scene_radius: f32,
}

impl SlotRadius {
    fn new(
        scene: &Scene,
        settings: &ProgressiveSettings,
        state: &ProgressiveState,
        eye: &EyeSettings,
        pass: u32,
    ) -> SlotRadius {
        let alpha = effective_alpha(settings.alpha);
        SlotRadius {
            method: state.method,
            footprints: eye.footprints,
            pass_r2: state.radius2,
            global_r2: (initial_radius(scene, settings) as f64).powi(2),
            schedule2: if eye.footprints { pass_schedule2(alpha, pass) } else { 1.0 },
            footprint_scale: settings.footprint_scale,
            scene_radius: scene.radius,
        }
    }

    /// The radius² visible point `vp` gathers with, given the slot's `r2` (pppm: the pass's)
    /// and photon count `n`.
    fn r2(&self, vp: &VisiblePoint, r2: f64, n: f64) -> f64 {
        if !self.footprints || vp.footprint <= 0.0 {
            return r2;
        }
        let r0 = initial_radius_from_footprint(vp.footprint, self.footprint_scale, self.scene_radius) as f64;
        match self.method {
            // pppm: every pass, r_i(x)² = r₀(x)² · r_i²/r₁² of the global sequence.
            ProgressiveMethod::Pppm => r0 * r0 * (self.pass_r2 / self.global_r2),
            // ppm/sppm: until the first photons arrive; then the statistics' own rule.
            _ if n == 0.0 => r0 * r0 * self.schedule2,
            _ => r2,
        }
    }
}

/// Camera sample `j` of `pixel` in pass `pass` (sppm, pppm): a film position from the
/// filter, a lens sample, and its eye path; the sampler is returned for the direct light
/// that continues it. Only sample 0 carries a ray differential (its visible point is the
/// one that meets the photons). In a scene with media ([`volume::trace_eye`]) the eye path
/// walks through them and the third value is the volume estimate along it (black without).
#[allow(clippy::too_many_arguments)]
fn trace_camera_sample(
    scene: &Scene,
    eye: &EyeSettings,
    filter: &PixelFilter,
    seed: u64,
    pass: u32,
    width: u32,
    pixel: usize,
    j: u32,
    media: Option<&VolumePass>,
) -> (EyeHit, Sampler, Color, FilmSample) {
    let (x, y) = (pixel as u32 % width, pixel as u32 / width);
    let mut sampler = Sampler::new(seed, pass, pixel as u32, EYE_KEY | j);
    let (pos, weight) = filter.sample(x, y, sampler.next_2d());
    let lens = sampler.next_2d();
    if weight == 0.0 {
        // Outside the image ([`crate::film::BorderCorrection`]): the sample measures nothing.
        return (EyeHit::default(), sampler, Color::BLACK, FilmSample { pos, weight });
    }
    let ray = scene.camera.generate_ray(pos, lens);
    let (hit, v) = match media {
        Some(vp) => volume::trace_eye(scene, eye, ray, weight, &mut sampler, vp, j == 0),
        None => {
            let rd = (j == 0 && eye.footprints).then(|| camera_differential(&scene.camera, pos, lens));
            (trace_eye(scene, eye, ray, rd, weight, &mut sampler), Color::BLACK)
        }
    };
    (hit, sampler, v, FilmSample { pos, weight })
}

/// The photon kernel at one visible point, the one function the gather and the splat share:
/// which photons count (path short enough for `max_depth`, normal agreeing with the point's)
/// and what each adds, f_r(x, ω_o, ω_p) Φ_p.
#[derive(Clone, Copy, Debug)]
struct Receiver {
    si: SurfaceInteraction,
    /// Index of the point's BSDF in `scene.bsdfs`.
    bsdf: u32,
    /// Query normal on the viewer's side (photon normals face where the photon came from).
    n: Vec3,
    /// On a transmissive surface light arrives from both sides.
    two_sided: bool,
    /// Eye segments + photon segments ≤ max_depth; a stored depth saturates at 63.
    depth_limit: u32,
    check_depth: bool,
    cos_min: f32,
}

impl Receiver {
    fn new(scene: &Scene, vp: &VisiblePoint, max_depth: u32) -> Receiver {
        let si = vp.si;
        let bsdf = scene.shapes[si.shape as usize].bsdf;
        let depth_limit = max_depth.saturating_sub(vp.depth);
        Receiver {
            si,
            bsdf,
            n: if si.wi.z >= 0.0 { si.ns() } else { -si.ns() },
            two_sided: scene.bsdfs[bsdf as usize].flags().intersects(BsdfFlags::TRANSMISSION),
            depth_limit,
            check_depth: depth_limit < MAX_STORED_DEPTH,
            cos_min: EstimateSettings::default().normal_cos_min,
        }
    }

    /// `None` when the photon does not count here (not in M); else its contribution (zero at
    /// grazing incidence). `bsdf` is `scene.bsdfs[self.bsdf]`.
    #[inline(always)]
    fn contribution(&self, bsdf: &Bsdf, p: &Photon) -> Option<Color> {
        if self.check_depth && p.depth() > self.depth_limit {
            return None;
        }
        let c = p.normal().dot(self.n);
        if !((if self.two_sided { c.abs() } else { c }) > self.cos_min) {
            return None;
        }
        let wp = p.direction();
        let cos = self.si.to_local(wp).z.abs();
        if cos > 1e-4 {
            // Jensen 2001, eq. 7.6: f_r without the cosine that eval includes.
            Some(bsdf.eval(TransportMode::Radiance, &self.si, wp) * p.flux() / cos)
        } else {
            Some(Color::BLACK)
        }
    }
}

/// The photons of a pass and their grid.
struct Lookup<'a> {
    photons: &'a [Photon],
    grid: &'a HashGrid,
    max_depth: u32,
}

impl Lookup<'_> {
    /// Σ f_r(x, ω_o, ω_p) Φ_p over the photons within √r2 of the visible point that belong to
    /// its surface, and their number M (without the throughput β).
    fn gather(&self, scene: &Scene, vp: &VisiblePoint, r2: f64) -> (Color, u32) {
        let receiver = Receiver::new(scene, vp, self.max_depth);
        let bsdf: &Bsdf = &scene.bsdfs[receiver.bsdf as usize];
        let (mut sum, mut m) = (Color::BLACK, 0u32);
        // Slots index `photons` (sorted into the grid's order), visited in a fixed order.
        self.grid.for_each_slot_within(vp.si.p, (r2 as f32).sqrt(), |i, _d2| {
            let Some(p) = self.photons.get(i as usize) else { return };
            if let Some(c) = receiver.contribution(bsdf, p) {
                m += 1;
                sum += c;
            }
        });
        (sum, m)
    }
}

/// `kernel = differential`: Σ f_r(x, ω_o, ω_p) Φ_p K_p(x) over the footprint photons whose
/// ellipse covers the visible point, with the constant kernel's photon filter ([`Receiver`]:
/// depth, normal) and each photon's own kernel ([`FootprintPhoton::kernel`], ∫ K dA = 1);
/// without the throughput β.
fn footprint_estimate(scene: &Scene, bvh: &FootprintBvh<FootprintPhoton>, vp: &VisiblePoint, max_depth: u32) -> Color {
    if bvh.is_empty() {
        return Color::BLACK;
    }
    let receiver = Receiver::new(scene, vp, max_depth);
    let bsdf: &Bsdf = &scene.bsdfs[receiver.bsdf as usize];
    let mut sum = Color::BLACK;
    bvh.for_each_covering(vp.si.p, |fp| {
        // The kernel first: most candidates of the covering query lie outside their ellipse.
        let w = fp.kernel(vp.si.p);
        if w > 0.0 {
            if let Some(c) = receiver.contribution(bsdf, &fp.photon) {
                sum += c * w;
            }
        }
    });
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_cover_the_pixel_with_equal_areas() {
        for k in [1usize, 2, 3, 4, 5, 7, 9, 16] {
            // Cell corners: u = 0 and u → 1 bound each cell; areas must be 1/k and the cells
            // must not overlap (checked on a fine grid of points).
            let mut hits = vec![0u32; 64 * 64];
            for s in 0..k {
                let a = stratified(s, k, Vec2::ZERO);
                let b = stratified(s, k, Vec2::splat(1.0 - 1e-6));
                let area = (b.x - a.x) * (b.y - a.y);
                assert!((area - 1.0 / k as f32).abs() < 1e-4, "k {k} s {s}: area {area}");
                for j in 0..64 {
                    for i in 0..64 {
                        let p = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0);
                        if p.x >= a.x && p.x < b.x && p.y >= a.y && p.y < b.y {
                            hits[j * 64 + i] += 1;
                        }
                    }
                }
            }
            assert!(hits.iter().all(|&h| h == 1), "k {k}: strata overlap or leave gaps");
        }
    }

    /// The footprint carried through glass (ray differentials, `super::footprint`) equals the
    /// finite difference of real eye paths through neighbouring film positions: the whole chain
    /// of transfer, refraction and the sphere's normal derivatives at every pixel of a glass
    /// ball, and the direct view of the walls.
    #[test]
    fn eye_footprints_match_finite_differences_through_glass() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/glass_ball_focus.xml");
        let opts = crate::scene::xml::LoadOptions { defaults: vec![("res".into(), "64".into())] };
        let loaded = crate::job::load_file(&path, &opts, &crate::job::Overrides::default()).unwrap();
        let scene = &loaded.scene;
        let settings =
            ProgressiveSettings { footprint_scale: 1.0, ..ProgressiveSettings::new(ProgressiveMethod::Sppm) };
        let eye = EyeSettings::new(&settings);
        let eps = 1e-2f32;
        // [seen directly, seen through the ball]: (judged, agreeing).
        let mut counts = [(0u32, 0u32); 2];
        for y in 0..64u32 {
            for x in 0..64u32 {
                let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let lens = Vec2::splat(0.5);
                let trace = |pos: Vec2| {
                    // The same random numbers for the three paths: the same lobes at the glass.
                    let mut sampler = Sampler::new(1, 0, y * 64 + x, EYE_KEY);
                    let rd = camera_differential(&scene.camera, pos, lens);
                    trace_eye(scene, &eye, scene.camera.generate_ray(pos, lens), Some(rd), 1.0, &mut sampler).point
                };
                let (Some(a), Some(bx), Some(by)) =
                    (trace(pos), trace(pos + Vec2::X * eps), trace(pos + Vec2::Y * eps))
                else {
                    continue;
                };
                if a.depth != bx.depth || a.depth != by.depth || a.si.shape != bx.si.shape || a.si.shape != by.si.shape
                {
                    continue;
                }
                let fd = ((bx.si.p - a.si.p) / eps).cross((by.si.p - a.si.p) / eps).length().sqrt();
                let c = &mut counts[(a.depth > 1) as usize];
                c.0 += 1;
                c.1 += ((a.footprint - fd).abs() <= 0.05 * fd) as u32;
            }
        }
        assert!(counts[1].0 > 60, "only {} pixels seen through the ball", counts[1].0);
        for (what, (judged, agree)) in ["directly", "through the ball"].iter().zip(counts) {
            assert!(
                agree as f64 >= 0.95 * judged as f64,
                "{what}: {agree} of {judged} footprints agree with finite differences"
            );
        }
    }

    #[test]
    fn pass_schedule_follows_the_pppm_recurrence() {
        assert_eq!(pass_schedule2(0.5, 0), 1.0);
        assert!((pass_schedule2(0.5, 1) - 0.75).abs() < 1e-12);
        // ≈ C · i^(α−1) for large i.
        let (a, b) = (pass_schedule2(0.5, 1000), pass_schedule2(0.5, 4000));
        assert!(((a / b) - 2.0).abs() < 0.01, "{}", a / b);
    }

    #[test]
    fn alpha_is_kept_finite_and_positive() {
        assert_eq!(effective_alpha(0.5), 0.5);
        assert_eq!(effective_alpha(1.0), 1.0);
        assert_eq!(effective_alpha(2.0), 1.0);
        assert!(effective_alpha(0.0) > 0.0);
        assert!((effective_alpha(f32::NAN) - 2.0 / 3.0).abs() < 1e-12);
    }
}
