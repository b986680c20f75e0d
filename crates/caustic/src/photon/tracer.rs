//! Photon emission and tracing (Jensen 2001, ch. 5): photons leave the lights as flux packets,
//! follow the adjoint BSDFs ([`TransportMode::Importance`]) with Russian roulette by
//! reflectance, and are stored at non-specular surfaces in two maps.
//!
//! | setting              | default   | meaning |
//! |----------------------|-----------|---------|
//! | `global_photons`     | 250 000   | photons wanted in the global map (0: no global map) |
//! | `caustic_photons`    | 250 000   | photons wanted in the caustic map (0: no caustic map) |
//! | `max_depth`          | -1        | longest photon path in segments (-1: unbounded; 1: only direct hits are stored) |
//! | `rr_depth`           | 1         | segment count from which Russian roulette applies (1: from the first bounce, as Jensen) |
//! | `specular_threshold` | 0.1       | a surface whose [`Bsdf::roughness`] is below this is specular |
//! | `max_emitted_factor` | 100       | a map stops after `factor × requested` emitted paths, full or not (with a warning) |
//! | `batch_paths`        | 65 536    | photon paths per parallel batch; the stop flag is checked between batches |
//! | `time_limit`         | none      | stop after the batch during which this much time has elapsed |
//! | `seed`               | 0         | with the pass number, the key of every path's random numbers |
//! | `projection_maps`    | true      | emit caustic-map photons only towards specular shapes ([`ProjectionMap`]) |
//! | `photon_differentials` | false   | caustic photons carry photon differentials and are also stored with their elliptical footprint ([`PhotonMaps::caustic_footprints`], [`super::differential`]) |
//!
//! **Emission.** A light is chosen in proportion to power (`Scene::emission_sampler`), then
//! [`Light::sample_emission`] gives a ray and the weight Le·|cos θ|/(pdf_pos·pdf_dir); the path
//! starts with flux Φ₀ = weight / pmf. For a diffuse area light that is Le·A·π (origin uniform
//! on the area, cosine-weighted direction), for a point light 4π·I, for a directional light
//! E·πR² through a disk covering the scene's bounding sphere, for environments πR²∫L dω. The
//! photon's flux as in Jensen, Φp = Φ₀/N, follows once N, the number of paths emitted for the
//! map, is known.
//!
//! **What a stored photon's flux means.** Once [`trace_photons`] returns, every photon holds
//! its flux already divided by the number of paths emitted *for its map*
//! ([`PhotonMaps::global_emitted`], [`PhotonMaps::caustic_emitted`]): the sum of a map's
//! photon fluxes estimates the flux arriving at the surfaces it covers, in watts, and a density
//! estimate needs no further normalisation. (During tracing the photons hold Φ₀-scaled flux and
//! are rescaled once at the end, because a map that fills "until N stored" only knows its
//! emission count at the end.)
//!
//! **Russian roulette** (Jensen 2001, §5.2; flux stays constant in expectation): at a bounce
//! with BSDF weight w = f·|cos θ|/pdf the path survives with q = min(1, max(Φ·w)/max(Φ)) and
//! continues with Φ' = Φ·w/q, so photons keep their largest channel (equal-flux photons are
//! what density estimation wants). Glass and mirrors (w = 1) never end a path by roulette; a
//! hard cap of [`MAX_BOUNCES`] segments ends endless paths between perfect mirrors.
//!
//! **Classification** — one rule, [`is_specular`]: roughness below `specular_threshold` (delta
//! lobes have roughness 0). At every hit on a non-specular surface a photon is stored in the
//! global map (L(S|D)*D: direct photons included, the integrator decides what to use). A
//! photon goes to the caustic map at the first non-specular hit after ≥ 1 specular bounces
//! and only specular bounces before (LS+D); a caustic path ends there. `mask`'s pass-through
//! (`BsdfFlags::NULL`) is not a scattering event and changes neither the classification nor
//! the depth.
//!
//! **Streams.** Paths are traced in batches; each path is keyed on (seed, pass, stream, path
//! index) and batches merge in path order, so the maps are identical for any thread count. A
//! map takes the photons of every path of its stream emitted while it is not yet full and
//! counts those paths as its emissions; whole paths only (truncating a path would bias it), so
//! a map may end with a few more photons than requested. The unprojected stream (emission as
//! above) fills the global map. With `projection_maps` (the default) a second, projected
//! stream fills the caustic map: photons leave the lights only towards the bounding spheres of
//! specular shapes, with the density of that restricted emission in Φ₀ ([`ProjectionMap`];
//! Jensen 2001, §5.1.3), and its paths end at their first non-specular hit. Without projection
//! one stream fills both maps, and once only the caustic map is filling, paths end at their
//! first non-specular hit.
//!
//! **Flux accounting** ([`TraceStats`], per stream: [`PhotonMaps::stats`] for the unprojected
//! and [`PhotonMaps::projected_stats`] for the projected one, each over every path of its
//! stream traced, divided by the number of those paths): per path, exactly, Φ₀ = escaped + absorbed + truncated, where escaped is the flux of
//! the ray that leaves the scene, truncated the flux of a path cut by `max_depth`, by the
//! bounce cap or by the caustic-only early end, and absorbed := Σ over bounces of (Φ_in −
//! Φ_out) with Φ_out the flux continuing (0 when roulette or the BSDF ends the path). A single
//! term can be negative where roulette boosts a survivor; in expectation it is the flux the
//! surfaces absorb. Sums are kept in f64 so the identity holds to rounding.
//!
//! **Media** (issues 16 and 17). Photons travel the shared walk through media: free flights
//! by the medium's sampling (the throughput takes T·σ_s/p at a collision and T/P at a surface,
//! so a photon map behind fog holds the attenuated flux in expectation), phase-function
//! sampling at collisions, Jensen's albedo roulette judging each collision's weight. In a
//! scene with media a third map fills from the unprojected stream, the **volume map**
//! (`volume_photons`): a photon (the same 24-byte [`Photon`], its normal slot holding the index
//! of its medium, [`Photon::in_medium`]) at every
//! medium collision except a path's first vertex (depth 1: single scattering, which the photon
//! mapper takes by NEE along camera rays; otherwise direct light would count twice). Light
//! that reached the medium through glass is never direct: its photons are stored. There too
//! the global map leaves out direct photons (depth 1; NEE at surfaces) and the caustic
//! paths' photons (LS+D, which the caustic map holds), so the photon mapper adds both maps.
//! The accounting then splits the absorbed flux: `absorbed_media_flux` is what free flights
//! and medium collisions took (Φ_in − Φ_out there, with roulette's losses and gains at the
//! collision where it fired), the rest of `absorbed_flux` what surfaces took.
//!
//! **Progressive passes.** [`trace_photon_pass`] traces exactly N paths of the unprojected
//! stream into one reused buffer, stores no photon at the first hit from the light (the
//! progressive integrators take direct light from next-event estimation) and divides fluxes
//! by N.

use super::differential::{Ellipse, EmissionSpread, FootprintPhoton, PhotonDifferential};
use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{capacity_with_headroom, Color, Sampler};
use crate::photon::projection::ProjectionMap;
use crate::photon::record::Photon;
use crate::scene::Scene;
use crate::transport::emission::{emission_medium, sample_emission};
use crate::transport::{
    walk, MisConsts, Roulette, SegmentEnding, SubpathState, SurfaceVertex, Vertex, Visit, WalkEnd, WalkSettings,
};

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Hard cap on the segments of one photon path (ends paths trapped between perfect mirrors).
pub const MAX_BOUNCES: u32 = 1024;

/// Photons reserved beyond a map's request for the path that fills it.
const MAP_SLACK: usize = 64;

/// Photon paths traced by one parallel work item.
const CHUNK_PATHS: usize = 1024;

/// Settings of [`trace_photons`]; see the module documentation for the table of defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct PhotonTraceSettings {
    pub global_photons: usize,
    pub caustic_photons: usize,
    pub max_depth: i32,
    pub rr_depth: i32,
    pub specular_threshold: f32,
    pub max_emitted_factor: usize,
    pub batch_paths: usize,
    pub time_limit: Option<Duration>,
    pub seed: u64,
    /// Emit caustic-map photons only towards specular shapes ([`ProjectionMap`]).
    pub projection_maps: bool,
    /// Photons wanted in the volume map (0: none; module documentation, "Media").
    pub volume_photons: usize,
    /// Trace photon differentials for the caustic map ([`super::differential`]).
    pub photon_differentials: bool,
}

impl Default for PhotonTraceSettings {
    fn default() -> Self {
        PhotonTraceSettings {
            global_photons: 250_000,
            caustic_photons: 250_000,
            max_depth: -1,
            rr_depth: 1,
            specular_threshold: 0.1,
            max_emitted_factor: 100,
            batch_paths: 65_536,
            time_limit: None,
            seed: 0,
            projection_maps: true,
            volume_photons: 0,
            photon_differentials: false,
        }
    }
}

/// The one rule deciding whether a surface is specular (no photon stored, caustic paths pass
/// through it, camera paths follow it by sampling the BSDF) — shared with the integrators that
/// read the maps: a roughness below `specular_threshold`, or glass of any roughness (a BSDF
/// with transmission and no diffuse lobe). A density estimate on glass blurs light that
/// arrives from both sides and refracts by the surface's own normal: on a rough glass sphere
/// at the threshold (cornell_glossy's, α = 0.1) it was 4–5 % dark and blotchy, where following
/// the glass to the diffuse surfaces behind it is what the path tracer does, without bias.
#[inline]
pub fn is_specular(bsdf: &Bsdf, specular_threshold: f32) -> bool {
    let glass = bsdf.flags().intersects(BsdfFlags::TRANSMISSION) && !bsdf.flags().intersects(BsdfFlags::DIFFUSE);
    glass || bsdf.roughness() < specular_threshold
}

/// Flux accounting over every traced path, each divided by [`TraceStats::paths`] (watts).
/// `emitted = absorbed + escaped + truncated` holds to rounding (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceStats {
    pub emitted_flux: Color,
    /// Everything absorbed: at surfaces and in media.
    pub absorbed_flux: Color,
    /// The part of `absorbed_flux` absorbed in media (free flights and medium collisions).
    pub absorbed_media_flux: Color,
    pub escaped_flux: Color,
    /// Flux of paths cut by `max_depth`, [`MAX_BOUNCES`] or the caustic-only early end.
    pub truncated_flux: Color,
    /// Flux a global map would hold had it taken every traced path.
    pub stored_flux_global: Color,
    /// Flux a caustic map would hold had it taken every traced path.
    pub stored_flux_caustic: Color,
    /// Flux a volume map would hold had it taken every traced path (medium collisions at
    /// depth ≥ 2).
    pub stored_flux_volume: Color,
    /// Photon paths traced (including those emitted after both maps were full in the last batch).
    pub paths: u64,
    /// Path segments traced (rays cast).
    pub segments: u64,
}

/// Progress, reported after every batch.
#[derive(Clone, Copy, Debug)]
pub struct TraceProgress {
    pub global_stored: usize,
    pub global_wanted: usize,
    pub caustic_stored: usize,
    pub caustic_wanted: usize,
    pub paths: u64,
    pub elapsed: Duration,
}

/// The result of [`trace_photons`]. Photon fluxes are normalised by their map's emission count.
#[derive(Clone, Debug, Default)]
pub struct PhotonMaps {
    pub global: Vec<Photon>,
    pub caustic: Vec<Photon>,
    /// With `photon_differentials`: the caustic photons again, in the same order, each with
    /// its footprint (semi-axes already scaled to the map's emission count, unbounded).
    pub caustic_footprints: Vec<FootprintPhoton>,
    /// Photons at medium collisions of depth ≥ 2 (module documentation, "Media"); their
    /// normal is their direction.
    pub volume: Vec<Photon>,
    /// Paths emitted for the global map (the N of Φp = Φ/N).
    pub global_emitted: u64,
    /// Paths emitted for the caustic map.
    pub caustic_emitted: u64,
    /// Paths emitted for the volume map.
    pub volume_emitted: u64,
    /// Accounting of the unprojected stream (every path when projection maps are off).
    pub stats: TraceStats,
    /// Accounting of the projected caustic stream (zero when it did not run). Its emitted
    /// flux per path is the power sent towards specular targets, not the lights' power.
    pub projected_stats: TraceStats,
    /// True when the stop flag or the time limit ended tracing before both maps were done.
    pub interrupted: bool,
    pub elapsed: Duration,
    pub warnings: Vec<String>,
}

/// f64 RGB accumulator (keeps the flux identity exact to rounding over millions of paths).
#[derive(Clone, Copy, Debug, Default)]
struct Flux64([f64; 3]);

impl Flux64 {
    #[inline]
    fn add(&mut self, c: Color) {
        self.0[0] += c.r as f64;
        self.0[1] += c.g as f64;
        self.0[2] += c.b as f64;
    }
    #[inline]
    fn merge(&mut self, o: &Flux64) {
        for i in 0..3 {
            self.0[i] += o.0[i];
        }
    }
    fn per(&self, n: u64) -> Color {
        let s = 1.0 / (n.max(1) as f64);
        Color::new((self.0[0] * s) as f32, (self.0[1] * s) as f32, (self.0[2] * s) as f32)
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct StatSums {
    emitted: Flux64,
    absorbed: Flux64,
    absorbed_media: Flux64,
    escaped: Flux64,
    truncated: Flux64,
    stored_global: Flux64,
    stored_caustic: Flux64,
    stored_volume: Flux64,
    segments: u64,
}

impl StatSums {
    fn merge(&mut self, o: &StatSums) {
        self.emitted.merge(&o.emitted);
        self.absorbed.merge(&o.absorbed);
        self.absorbed_media.merge(&o.absorbed_media);
        self.escaped.merge(&o.escaped);
        self.truncated.merge(&o.truncated);
        self.stored_global.merge(&o.stored_global);
        self.stored_caustic.merge(&o.stored_caustic);
        self.stored_volume.merge(&o.stored_volume);
        self.segments += o.segments;
    }

    fn stats(&self, paths: u64) -> TraceStats {
        TraceStats {
            emitted_flux: self.emitted.per(paths),
            absorbed_flux: self.absorbed.per(paths),
            absorbed_media_flux: self.absorbed_media.per(paths),
            escaped_flux: self.escaped.per(paths),
            truncated_flux: self.truncated.per(paths),
            stored_flux_global: self.stored_global.per(paths),
            stored_flux_caustic: self.stored_caustic.per(paths),
            stored_flux_volume: self.stored_volume.per(paths),
            paths,
            segments: self.segments,
        }
    }
}

/// Output of one chunk of paths; reused across batches (cleared, not reallocated).
#[derive(Default)]
struct ChunkBuffer {
    global: Vec<Photon>,
    caustic: Vec<Photon>,
    /// With photon differentials: `caustic` with footprints (same length).
    caustic_footprints: Vec<FootprintPhoton>,
    volume: Vec<Photon>,
    /// Per path: end offsets of its photons in `global`, `caustic` and `volume`.
    path_ends: Vec<(u32, u32, u32)>,
    stats: StatSums,
}

impl ChunkBuffer {
    /// After a batch: a photon buffer that had to grow in it (it was smaller than this
    /// batch's count) gets [`capacity_with_headroom`], so that the next batches' counts, which
    /// scatter around the same mean, fit without growing it again. A buffer that did not grow
    /// is left alone: its capacity depends on the first batches, not on the largest count so far.
    fn keep_headroom(&mut self, capacities_before: [usize; 4]) {
        fn headroom<T>(v: &mut Vec<T>, before: usize) {
            if v.capacity() > before {
                let want = capacity_with_headroom(v.len());
                if want > v.capacity() {
                    v.reserve_exact(want - v.len());
                }
            }
        }
        headroom(&mut self.global, capacities_before[0]);
        headroom(&mut self.caustic, capacities_before[1]);
        headroom(&mut self.volume, capacities_before[2]);
        headroom(&mut self.caustic_footprints, capacities_before[3]);
    }

    fn capacities(&self) -> [usize; 4] {
        [self.global.capacity(), self.caustic.capacity(), self.volume.capacity(), self.caustic_footprints.capacity()]
    }

    fn clear(&mut self) {
        self.global.clear();
        self.caustic.clear();
        self.caustic_footprints.clear();
        self.volume.clear();
        self.path_ends.clear();
        self.stats = StatSums::default();
    }
}

/// What the current batch must produce.
#[derive(Clone, Copy)]
struct Needs {
    global: bool,
    caustic: bool,
    /// Store photons at the first hit from the light too (false for progressive passes, whose
    /// direct light comes from next-event estimation).
    direct: bool,
    volume: bool,
    /// The global map leaves out the caustic paths' photons (LS+D: the caustic map holds
    /// them), so that an estimate may add both maps (the photon mapper in media scenes).
    global_excludes_caustic: bool,
    /// With photon differentials: the caustic photons only with their footprints, not also
    /// plain (a progressive pass uses the footprints alone).
    footprints_only: bool,
}

/// Per-map fill state.
struct MapFill {
    name: &'static str,
    wanted: usize,
    cap: u64,
    photons: Vec<Photon>,
    /// The photons with footprints (photon differentials; empty otherwise).
    footprints: Vec<FootprintPhoton>,
    emitted: u64,
    done: bool,
}

impl MapFill {
    fn new(name: &'static str, wanted: usize, factor: usize) -> MapFill {
        let cap = (wanted as u64).saturating_mul(factor.max(1) as u64);
        // The last path may overshoot `wanted` by a few photons: room for them up front, so a
        // full map is never reallocated (a copy would briefly double its memory).
        let photons = Vec::with_capacity(if wanted == 0 { 0 } else { wanted + MAP_SLACK });
        MapFill { name, wanted, cap, photons, footprints: Vec::new(), emitted: 0, done: wanted == 0 }
    }

    /// Takes one path's photons (whole paths only) and counts the path as emitted.
    #[inline]
    fn take_path(&mut self, photons: &[Photon], footprints: &[FootprintPhoton], warnings: &mut Vec<String>) {
        if self.done {
            return;
        }
        self.emitted += 1;
        self.footprints.extend_from_slice(footprints);
        if self.photons.len() + photons.len() > self.photons.capacity() {
            // Only the last path crosses `wanted`: grow by what it needs (no doubling of a
            // full map's memory).
            self.photons.reserve_exact(photons.len());
        }
        self.photons.extend_from_slice(photons);
        if self.photons.len() >= self.wanted {
            self.done = true;
        } else if self.emitted >= self.cap {
            self.done = true;
            warnings.push(format!(
                "{} photon map: only {} of {} photons stored after {} emitted photon paths (the cap); \
                 the scene{} sends little light along the paths this map stores",
                self.name,
                self.photons.len(),
                self.wanted,
                self.emitted,
                if self.name == "caustic" { " has few or no specular surfaces or" } else { "" },
            ));
        }
    }

    /// Divides every photon's flux by the emission count (see the module documentation).
    fn finish(self) -> (Vec<Photon>, u64) {
        self.finish_with_footprints().0
    }

    /// [`MapFill::finish`], and the footprints with the same fluxes and their semi-axes scaled
    /// from the shares of one emitted path to those of `emitted` ([`super::differential`]).
    fn finish_with_footprints(mut self) -> ((Vec<Photon>, u64), Vec<FootprintPhoton>) {
        if self.emitted > 0 {
            let s = (1.0 / self.emitted as f64) as f32;
            for p in self.photons.iter_mut() {
                // The flux only: a volume photon's normal slot holds its medium.
                p.set_flux(p.flux() * s);
            }
            let r = (1.0 / (self.emitted as f64).sqrt()) as f32;
            for (f, p) in self.footprints.iter_mut().zip(&self.photons) {
                f.photon = *p;
                f.scale_and_bound(r, 0.0, f32::INFINITY);
            }
        }
        ((self.photons, self.emitted), self.footprints)
    }
}

/// How a path's first ray leaves the light.
#[derive(Clone, Copy)]
enum Emission<'a> {
    /// [`crate::transport::emission::sample_emission`]: a light chosen by power,
    /// [`Light::sample_emission`] on it (the global stream).
    Unprojected,
    /// Towards the specular targets (the caustic stream when projection maps are on).
    Projected(&'a ProjectionMap),
}

/// Set in the high key word of projected paths, so the two streams never share random numbers.
const PROJECTED_KEY_BIT: u32 = 1 << 31;

/// Traces photons until both maps hold the requested numbers (or reach their emission cap),
/// the stop flag is set, or the time limit passes. Identical output for any thread count for
/// a given (scene, settings, pass). `pass` keys the random numbers (progressive methods trace
/// one set of maps per pass).
pub fn trace_photons(
    scene: &Scene,
    settings: &PhotonTraceSettings,
    pass: u32,
    stop: Option<&AtomicBool>,
    progress: Option<&(dyn Fn(TraceProgress) + Sync)>,
) -> PhotonMaps {
    let start = Instant::now();
    let mut warnings = Vec::new();
    let mut global = MapFill::new("global", settings.global_photons, settings.max_emitted_factor);
    let mut caustic = MapFill::new("caustic", settings.caustic_photons, settings.max_emitted_factor);
    let volume_wanted = if scene.has_media() { settings.volume_photons } else { 0 };
    let mut volume = MapFill::new("volume", volume_wanted, settings.max_emitted_factor);
    if scene.emission_sampler.sample(0.5).is_none() && !(global.done && caustic.done && volume.done) {
        warnings.push("photon tracing: the scene has no light with positive power; the photon maps are empty".into());
        global.done = true;
        caustic.done = true;
        volume.done = true;
    }
    // In media the photon mapper adds the global and the caustic map at a surface and takes
    // direct light by NEE: the global map then holds neither (module documentation, "Media").
    let media = scene.has_media();
    let projection = if settings.projection_maps && !caustic.done {
        let map = ProjectionMap::new(scene, settings.specular_threshold);
        if map.is_empty() {
            warnings.push(
                "caustic photon map: no light sees a specular surface (projection maps); the caustic map is empty"
                    .into(),
            );
            caustic.done = true;
        }
        Some(map)
    } else {
        None
    };

    let batch = settings.batch_paths.max(1);
    let chunks = batch.div_ceil(CHUNK_PATHS);
    let mut buffers: Vec<ChunkBuffer> = (0..chunks).map(|_| ChunkBuffer::default()).collect();
    let mut projected_buffers: Vec<ChunkBuffer> = Vec::new();
    let mut sums = StatSums::default();
    let mut projected_sums = StatSums::default();
    let mut paths: u64 = 0;
    let mut projected_paths: u64 = 0;
    let mut interrupted = false;

    while !(global.done && caustic.done && volume.done) {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) || settings.time_limit.is_some_and(|t| start.elapsed() >= t)
        {
            interrupted = true;
            break;
        }
        // The unprojected stream fills the global map, and the caustic map too when projection
        // is off; the projected stream fills only the caustic map.
        let projected = projection.as_ref().filter(|_| !caustic.done);
        let needs = Needs {
            global: !global.done,
            caustic: !caustic.done && projection.is_none(),
            direct: !media,
            volume: !volume.done,
            global_excludes_caustic: media,
            footprints_only: false,
        };
        if needs.global || needs.caustic || needs.volume {
            trace_batch(scene, settings, pass, paths, batch, needs, Emission::Unprojected, &mut buffers);
            // Merge in path order: deterministic whatever the scheduling.
            for buf in &buffers {
                sums.merge(&buf.stats);
                let (mut g0, mut c0, mut v0) = (0usize, 0usize, 0usize);
                for &(g1, c1, v1) in &buf.path_ends {
                    let (g1, c1, v1) = (g1 as usize, c1 as usize, v1 as usize);
                    global.take_path(&buf.global[g0..g1], &[], &mut warnings);
                    if projection.is_none() {
                        let fp = buf.caustic_footprints.get(c0..c1).unwrap_or(&[]);
                        caustic.take_path(&buf.caustic[c0..c1], fp, &mut warnings);
                    }
                    volume.take_path(&buf.volume[v0..v1], &[], &mut warnings);
                    (g0, c0, v0) = (g1, c1, v1);
                }
            }
            paths += batch as u64;
        }
        if let Some(map) = projected {
            if projected_buffers.is_empty() {
                projected_buffers = (0..chunks).map(|_| ChunkBuffer::default()).collect();
            }
            let needs = Needs {
                global: false,
                caustic: true,
                direct: true,
                volume: false,
                global_excludes_caustic: false,
                footprints_only: false,
            };
            let emission = Emission::Projected(map);
            trace_batch(scene, settings, pass, projected_paths, batch, needs, emission, &mut projected_buffers);
            for buf in &projected_buffers {
                projected_sums.merge(&buf.stats);
                let mut c0 = 0usize;
                for &(_, c1, _) in &buf.path_ends {
                    let fp = buf.caustic_footprints.get(c0..c1 as usize).unwrap_or(&[]);
                    caustic.take_path(&buf.caustic[c0..c1 as usize], fp, &mut warnings);
                    c0 = c1 as usize;
                }
            }
            projected_paths += batch as u64;
        }
        if let Some(report) = progress {
            report(TraceProgress {
                global_stored: global.photons.len(),
                global_wanted: global.wanted,
                caustic_stored: caustic.photons.len(),
                caustic_wanted: caustic.wanted,
                paths: paths + projected_paths,
                elapsed: start.elapsed(),
            });
        }
    }

    let stats = sums.stats(paths);
    let projected_stats = projected_sums.stats(projected_paths);
    let (global, global_emitted) = global.finish();
    let ((caustic, caustic_emitted), caustic_footprints) = caustic.finish_with_footprints();
    let (volume, volume_emitted) = volume.finish();
    PhotonMaps {
        global,
        caustic,
        caustic_footprints,
        volume,
        global_emitted,
        caustic_emitted,
        volume_emitted,
        stats,
        projected_stats,
        interrupted,
        elapsed: start.elapsed(),
        warnings,
    }
}

/// Traces paths `first .. first + batch` of one stream in parallel into `buffers`.
#[allow(clippy::too_many_arguments)]
fn trace_batch(
    scene: &Scene,
    settings: &PhotonTraceSettings,
    pass: u32,
    first: u64,
    batch: usize,
    needs: Needs,
    emission: Emission<'_>,
    buffers: &mut [ChunkBuffer],
) {
    buffers.par_iter_mut().enumerate().for_each(|(c, buf)| {
        buf.clear();
        let begin = (c * CHUNK_PATHS).min(batch);
        let end = ((c + 1) * CHUNK_PATHS).min(batch);
        buf.path_ends.reserve_exact(end - begin);
        let capacities = buf.capacities();
        for i in begin..end {
            trace_path(scene, settings, pass, first + i as u64, needs, emission, buf);
            buf.path_ends.push((buf.global.len() as u32, buf.caustic.len() as u32, buf.volume.len() as u32));
        }
        buf.keep_headroom(capacities);
    });
}

/// Traces one photon path, appending its photons and flux accounting to `buf`.
fn trace_path(
    scene: &Scene,
    settings: &PhotonTraceSettings,
    pass: u32,
    index: u64,
    needs: Needs,
    emission: Emission<'_>,
    buf: &mut ChunkBuffer,
) {
    let stream = if matches!(emission, Emission::Projected(_)) { PROJECTED_KEY_BIT } else { 0 };
    let mut sampler = Sampler::new(settings.seed, pass, index as u32, (index >> 32) as u32 | stream);
    // An emitted path with zero flux returns here (it still counts as emitted).
    let (ray, flux, medium, spread) = match emission {
        Emission::Unprojected => {
            let Some(e) = sample_emission(scene, &mut sampler) else {
                return;
            };
            let spread = EmissionSpread {
                n: e.n,
                pdf_pos: (!e.delta_pos).then_some(e.pdf_pos),
                pdf_dir: (!e.delta_dir).then_some(e.pdf_dir),
            };
            (e.ray, e.flux, e.medium, spread)
        }
        Emission::Projected(map) => {
            let (light_index, pmf, _) = map.lights.sample_discrete(sampler.next_1d());
            if !(pmf > 0.0) {
                return;
            }
            let u_pos = sampler.next_2d();
            let u_sel = sampler.next_1d();
            let u_dir = sampler.next_2d();
            let Some(light) = scene.lights.get(light_index) else {
                return;
            };
            let Some((ray, weight, spread)) = map.sample_emission(scene, light, u_pos, u_sel, u_dir) else {
                return;
            };
            (ray, weight / pmf, emission_medium(scene, light_index, &ray), spread)
        }
    };
    if !flux.is_valid() || flux.is_black() {
        return;
    }
    buf.stats.emitted.add(flux);

    // The shared random walk (light side, no MIS quantities) with Jensen's roulette and mask
    // pass-throughs not counted: `path_length` is the photon's depth (segments of real
    // scattering, including the one arriving).
    let max_depth = if settings.max_depth < 0 { MAX_BOUNCES } else { (settings.max_depth as u32).min(MAX_BOUNCES) };
    let walk_settings = WalkSettings {
        mode: TransportMode::Importance,
        max_scatter_length: u32::MAX,
        rr_depth: settings.rr_depth.max(1) as u32,
        mis: false,
        roulette: Roulette::Albedo,
        null_is_vertex: false,
    };
    let mut state = SubpathState { tmax: ray.tmax, medium, ..SubpathState::new(ray.o, ray.d, flux) };
    // Caustic state: every scattering so far was specular, and how many there were. A
    // scattering happened between two vertices when the depth grew (not at a pass-through).
    let mut only_specular = true;
    let mut specular_bounces = 0u32;
    let (mut prev_depth, mut prev_specular) = (1u32, false);
    let mut vertices = 0u32;
    // Photon differentials of a possible caustic path ([`super::differential`]), and the last
    // specular vertex, whose scattering is applied once the next vertex shows its outgoing
    // direction.
    let mut differential = (settings.photon_differentials && needs.caustic)
        .then(|| PhotonDifferential::from_emission(ray.o, ray.d, &spread));
    let mut pending: Option<SurfaceInteraction> = None;
    // Flux accounting per event (module documentation): the flux that arrived at the last
    // vertex, and whether that vertex was in a medium.
    let mut arrived: Option<(Color, bool)> = None;
    let (mut absorbed_surfaces, mut absorbed_media) = (Flux64::default(), Flux64::default());
    let end = walk(
        scene,
        &walk_settings,
        &MisConsts::NONE,
        &mut state,
        &mut sampler,
        |seg, st| {
            // What the last vertex took (scattering weight and roulette), then what this
            // segment's free flight took (transmittance, absorption at a collision).
            if let Some((a, in_medium)) = arrived {
                let taken = a - seg.throughput;
                if in_medium {
                    absorbed_media.add(taken);
                } else {
                    absorbed_surfaces.add(taken);
                }
            }
            if seg.medium.is_some() {
                absorbed_media.add(seg.throughput - st.throughput);
            }
            arrived = Some((st.throughput, seg.ending == SegmentEnding::Medium));
        },
        |v, st, _| {
            vertices += 1;
            let depth = st.path_length;
            let (si, bsdf) = match *v {
                Vertex::Surface(SurfaceVertex { si, bsdf }) => (si, bsdf),
                Vertex::Medium(mv) => {
                    // A volume photon at every collision but the first vertex after emission
                    // (depth 1: single scattering, which the photon mapper takes by NEE
                    // along its camera rays). A medium scattering is no specular bounce:
                    // what follows is not a caustic.
                    if depth > 1 {
                        if needs.volume {
                            buf.volume.push(Photon::in_medium(mv.p, mv.wi, st.throughput, depth, mv.medium_index));
                        }
                        buf.stats.stored_volume.add(st.throughput);
                    }
                    only_specular = false;
                    differential = None;
                    (prev_depth, prev_specular) = (depth, false);
                    if !(needs.global || needs.volume) || depth >= max_depth || vertices >= MAX_BOUNCES {
                        return Visit::Stop;
                    }
                    return Visit::Continue;
                }
            };
            if depth > prev_depth && prev_specular {
                specular_bounces += 1;
            }
            if let Some(df) = differential.as_mut() {
                if let Some(psi) = pending.take() {
                    // A scattering happened there (not a pass-through): out along `st.dir`.
                    if depth > prev_depth {
                        let shape = &scene.shapes[psi.shape as usize];
                        df.scatter(shape, &psi, &scene.bsdfs[shape.bsdf as usize], st.dir);
                    }
                }
                df.transfer(si.p, si.ng);
            }
            let specular = is_specular(bsdf, settings.specular_threshold);
            let flux = st.throughput;
            if !specular {
                let wi = -st.dir;
                let caustic_path = only_specular && specular_bounces > 0;
                if needs.global && (needs.direct || depth > 1) && !(needs.global_excludes_caustic && caustic_path) {
                    buf.global.push(Photon::new(si.p, wi, si.ns(), flux, depth));
                }
                buf.stats.stored_global.add(flux);
                if caustic_path {
                    if needs.caustic {
                        let photon = Photon::new(si.p, wi, si.ns(), flux, depth);
                        if !(needs.footprints_only && differential.is_some()) {
                            buf.caustic.push(photon);
                        }
                        if let Some(df) = &differential {
                            // A footprint that is not finite is bounded later (the largest).
                            let inf = Ellipse { major: si.dp_du, a: f32::INFINITY, b: f32::INFINITY };
                            let e = df.footprint(si.ng).unwrap_or(inf);
                            buf.caustic_footprints.push(FootprintPhoton::new(photon, &e));
                        }
                    }
                    buf.stats.stored_caustic.add(flux);
                }
                only_specular = false;
                differential = None;
                if !(needs.global || needs.volume) {
                    // Only the caustic map is filling and this path can add nothing more to it.
                    return Visit::Stop;
                }
            }
            if depth >= max_depth || vertices >= MAX_BOUNCES {
                return Visit::Stop;
            }
            if specular && differential.is_some() {
                pending = Some(*si);
            }
            (prev_depth, prev_specular) = (depth, specular);
            Visit::Continue
        },
    );
    // Flux bookkeeping: what is left at the end escaped or was cut off; what the last vertex
    // held when the walk ended there was absorbed there.
    let stats = &mut buf.stats;
    stats.segments += vertices as u64 + (end == WalkEnd::Escaped) as u64;
    let left = state.throughput;
    match end {
        WalkEnd::Escaped => stats.escaped.add(left),
        WalkEnd::Stopped | WalkEnd::MaxLength => stats.truncated.add(left),
        WalkEnd::Absorbed => {
            if let Some((a, in_medium)) = arrived {
                if in_medium {
                    absorbed_media.add(a);
                } else {
                    absorbed_surfaces.add(a);
                }
            }
        }
    }
    stats.absorbed.merge(&absorbed_surfaces);
    stats.absorbed.merge(&absorbed_media);
    stats.absorbed_media.merge(&absorbed_media);
}

/// Settings of [`trace_photon_pass`]: one pass of a progressive photon mapper.
#[derive(Clone, Debug, PartialEq)]
pub struct PhotonPassSettings {
    /// Photon paths emitted in the pass (exactly this many).
    pub paths: usize,
    /// Longest photon path in segments (-1: unbounded).
    pub max_depth: i32,
    /// Segment count from which Russian roulette applies.
    pub rr_depth: i32,
    pub specular_threshold: f32,
    pub seed: u64,
    /// Paths per parallel batch; `stop` is checked between batches.
    pub batch_paths: usize,
}

impl Default for PhotonPassSettings {
    fn default() -> Self {
        PhotonPassSettings {
            paths: 100_000,
            max_depth: -1,
            rr_depth: 5,
            specular_threshold: 0.1,
            seed: 0,
            batch_paths: 65_536,
        }
    }
}

/// Per-chunk scratch of [`trace_photon_pass`], kept between passes so that a pass allocates
/// nothing once the buffers have reached their peak size.
#[derive(Default)]
pub struct PhotonPassBuffers {
    chunks: Vec<ChunkBuffer>,
}

impl PhotonPassBuffers {
    pub fn new() -> PhotonPassBuffers {
        PhotonPassBuffers::default()
    }

    /// Heap bytes held (capacity, not length).
    pub fn memory_bytes(&self) -> usize {
        self.chunks.capacity() * std::mem::size_of::<ChunkBuffer>()
            + self
                .chunks
                .iter()
                .map(|c| {
                    (c.global.capacity() + c.caustic.capacity() + c.volume.capacity()) * std::mem::size_of::<Photon>()
                        + c.caustic_footprints.capacity() * std::mem::size_of::<FootprintPhoton>()
                        + c.path_ends.capacity() * std::mem::size_of::<(u32, u32, u32)>()
                })
                .sum::<usize>()
    }
}

/// One photon pass of progressive photon mapping: emits exactly `settings.paths` photon paths
/// (light chosen by power, [`Light::sample_emission`], Russian roulette as in
/// [`trace_photons`]) and stores into `out` (cleared first, its allocation reused) a photon at
/// every non-specular hit *except the first hit from the light*: progressive integrators take
/// direct light from next-event estimation, and a photon there would count it twice. Fluxes
/// are divided by `settings.paths`, so the photons of one pass estimate the flux arriving at
/// the surfaces (watts). Path `i` is keyed on (seed, pass, i), and batches merge in path
/// order: `out` is identical for any thread count and batch size.
///
/// Returns `None` when `stop` was set before the last batch finished (`out` then holds a
/// partial pass and must be discarded). The accounting is that of [`TraceStats`] (its
/// `stored_flux_global` includes the first hits that are not stored).
pub fn trace_photon_pass(
    scene: &Scene,
    settings: &PhotonPassSettings,
    pass: u32,
    out: &mut Vec<Photon>,
    buffers: &mut PhotonPassBuffers,
    stop: Option<&AtomicBool>,
) -> Option<TraceStats> {
    trace_photon_pass_with_volume(scene, settings, pass, out, None, buffers, stop)
}

/// Where [`trace_photon_pass_into`] puts a pass's photons (each buffer cleared first, its
/// allocation reused).
pub struct PhotonPassOutput<'a> {
    /// A photon at every non-specular hit but the first from the light (with `footprints`:
    /// but the caustic paths' photons, which go there instead).
    pub surface: &'a mut Vec<Photon>,
    /// Scenes with media: a volume photon at every medium collision but a path's first vertex
    /// (module documentation, "Media").
    pub volume: Option<&'a mut Vec<Photon>>,
    /// Photon differentials ([`super::differential`]): the photons of caustic paths (LS+D,
    /// every scattering before them specular), each with its footprint ellipse for this
    /// pass's `paths` (unbounded: the caller scales and bounds it). They are then not in
    /// `surface`, so that the two estimates add up without counting a photon twice.
    pub footprints: Option<&'a mut Vec<FootprintPhoton>>,
}

/// [`trace_photon_pass`] that also fills `volume` (cleared first, allocation reused) with the
/// pass's volume photons: one at every medium collision but a path's first vertex (module
/// documentation, "Media"), fluxes divided by `settings.paths` as the surface photons'. With
/// `volume` = `None` it is [`trace_photon_pass`].
pub fn trace_photon_pass_with_volume(
    scene: &Scene,
    settings: &PhotonPassSettings,
    pass: u32,
    out: &mut Vec<Photon>,
    volume: Option<&mut Vec<Photon>>,
    buffers: &mut PhotonPassBuffers,
    stop: Option<&AtomicBool>,
) -> Option<TraceStats> {
    let out = PhotonPassOutput { surface: out, volume, footprints: None };
    trace_photon_pass_into(scene, settings, pass, out, buffers, stop)
}

/// One photon pass into the buffers of `out` ([`PhotonPassOutput`]; [`trace_photon_pass`]
/// for the rules, the keys and the normalisation: footprint photons' fluxes are divided by
/// `settings.paths` too, and their footprints scaled from one path's share to
/// 1/`settings.paths`, [`super::differential`]).
pub fn trace_photon_pass_into(
    scene: &Scene,
    settings: &PhotonPassSettings,
    pass: u32,
    out: PhotonPassOutput<'_>,
    buffers: &mut PhotonPassBuffers,
    stop: Option<&AtomicBool>,
) -> Option<TraceStats> {
    let PhotonPassOutput { surface: out, mut volume, mut footprints } = out;
    out.clear();
    if let Some(v) = volume.as_deref_mut() {
        v.clear();
    }
    if let Some(f) = footprints.as_deref_mut() {
        f.clear();
    }
    let differentials = footprints.is_some();
    let trace = PhotonTraceSettings {
        global_photons: settings.paths,
        caustic_photons: 0,
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
        specular_threshold: settings.specular_threshold,
        seed: settings.seed,
        batch_paths: settings.batch_paths,
        projection_maps: false,
        photon_differentials: differentials,
        ..PhotonTraceSettings::default()
    };
    let paths = settings.paths;
    let batch = settings.batch_paths.clamp(1, paths.max(1));
    let chunks = batch.div_ceil(CHUNK_PATHS);
    if buffers.chunks.len() < chunks {
        buffers.chunks.resize_with(chunks, ChunkBuffer::default);
    }
    let needs = Needs {
        global: true,
        caustic: differentials,
        direct: false,
        volume: volume.is_some(),
        global_excludes_caustic: differentials,
        footprints_only: true,
    };
    let mut sums = StatSums::default();
    let mut done = 0usize;
    // Grows `v` for `extra` more entries with headroom: photon counts vary from pass to pass,
    // so later passes do not grow it again, and growth never doubles it.
    fn reserve<T>(v: &mut Vec<T>, extra: usize) {
        let want = v.len() + extra;
        if want > v.capacity() {
            v.reserve_exact(capacity_with_headroom(want) - v.len());
        }
    }
    while done < paths {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return None;
        }
        let n = batch.min(paths - done);
        let used = &mut buffers.chunks[..n.div_ceil(CHUNK_PATHS)];
        trace_batch(scene, &trace, pass, done as u64, n, needs, Emission::Unprojected, used);
        reserve(out, used.iter().map(|b| b.global.len()).sum());
        if let Some(v) = volume.as_deref_mut() {
            reserve(v, used.iter().map(|b| b.volume.len()).sum());
            for buf in used.iter() {
                v.extend_from_slice(&buf.volume);
            }
        }
        if let Some(f) = footprints.as_deref_mut() {
            reserve(f, used.iter().map(|b| b.caustic_footprints.len()).sum());
            for buf in used.iter() {
                f.extend_from_slice(&buf.caustic_footprints);
            }
        }
        for buf in used.iter() {
            sums.merge(&buf.stats);
            out.extend_from_slice(&buf.global);
        }
        done += n;
    }
    if paths > 0 {
        let s = (1.0 / paths as f64) as f32;
        for p in out.iter_mut().chain(volume.into_iter().flat_map(|v| v.iter_mut())) {
            p.set_flux(p.flux() * s);
        }
        let r = (1.0 / (paths as f64).sqrt()) as f32;
        for f in footprints.into_iter().flat_map(|f| f.iter_mut()) {
            f.photon.set_flux(f.photon.flux() * s);
            f.scale_and_bound(r, 0.0, f32::INFINITY);
        }
    }
    Some(sums.stats(paths as u64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Dielectric, Diffuse};
    use crate::texture::Texture;

    #[test]
    fn specular_rule_uses_roughness_and_follows_glass() {
        let glass = Bsdf::Dielectric(Dielectric::new(1.5, 1.0, Texture::constant(1.0), Texture::constant(1.0)));
        let mirror = Bsdf::Conductor(crate::bsdf::Conductor::new(Color::BLACK, Color::BLACK, Texture::constant(1.0)));
        let diffuse = Bsdf::Diffuse(Diffuse::new(Texture::constant(0.5)));
        assert!(is_specular(&glass, 0.1));
        assert!(is_specular(&mirror, 0.1));
        assert!(!is_specular(&diffuse, 0.1));
        assert!(!is_specular(&diffuse, f32::INFINITY));
        // A zero threshold makes no reflector specular (roughness 0 is not below 0); glass is
        // followed at any threshold (no density estimate on a transmissive surface).
        assert!(!is_specular(&mirror, 0.0));
        assert!(is_specular(&glass, 0.0));
    }

    #[test]
    fn rescaling_keeps_photons_and_divides_flux() {
        let p = Photon::new(glam::Vec3::ONE, glam::Vec3::Y, glam::Vec3::Y, Color::new(3.0, 2.0, 1.0), 2);
        let fill = MapFill {
            name: "global",
            wanted: 1,
            cap: 10,
            photons: vec![p],
            footprints: Vec::new(),
            emitted: 4,
            done: true,
        };
        let (photons, emitted) = fill.finish();
        assert_eq!(emitted, 4);
        let q = photons[0];
        assert_eq!((q.position, q.direction(), q.normal(), q.depth()), (p.position, p.direction(), p.normal(), 2));
        assert!((q.flux().r - 0.75).abs() < 1e-5 && (q.flux().b - 0.25).abs() < 1e-5);
    }
}
