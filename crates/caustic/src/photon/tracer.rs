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
//!
//! **Emission.** A light is chosen in proportion to power (`Scene::light_sampler`), then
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
//! **Two maps, one stream.** Paths are traced in batches; each path is keyed on (seed, pass,
//! path index) and batches merge in path order, so the maps are identical for any thread
//! count. Each map takes the photons of every path emitted while it is not yet full and counts
//! those paths as its emissions; whole paths only (truncating a path would bias it), so a map
//! may end with a few more photons than requested. When only the caustic map is still filling,
//! paths end at their first non-specular hit.
//!
//! **Flux accounting** ([`TraceStats`], over every path traced, divided by the number of
//! paths): per path, exactly, Φ₀ = escaped + absorbed + truncated, where escaped is the flux of
//! the ray that leaves the scene, truncated the flux of a path cut by `max_depth`, by the
//! bounce cap or by the caustic-only early end, and absorbed := Σ over bounces of (Φ_in −
//! Φ_out) with Φ_out the flux continuing (0 when roulette or the BSDF ends the path). A single
//! term can be negative where roulette boosts a survivor; in expectation it is the flux the
//! surfaces absorb. Sums are kept in f64 so the identity holds to rounding.
//!
//! TODO(projection maps): Jensen aims caustic photons at the bounding spheres of specular
//! objects (with the pdf correction); here caustic photons come from the same stream as global
//! ones, which is correct but slow for small specular objects in large scenes.

use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::math::{Color, Sampler};
use crate::photon::record::Photon;
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Hard cap on the segments of one photon path (ends paths trapped between perfect mirrors).
pub const MAX_BOUNCES: u32 = 1024;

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
        }
    }
}

/// The one rule deciding whether a surface is specular (no photon stored, caustic paths pass
/// through it) — shared with the integrators that read the maps.
#[inline]
pub fn is_specular(bsdf: &Bsdf, specular_threshold: f32) -> bool {
    bsdf.roughness() < specular_threshold
}

/// Flux accounting over every traced path, each divided by [`TraceStats::paths`] (watts).
/// `emitted = absorbed + escaped + truncated` holds to rounding (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceStats {
    pub emitted_flux: Color,
    pub absorbed_flux: Color,
    pub escaped_flux: Color,
    /// Flux of paths cut by `max_depth`, [`MAX_BOUNCES`] or the caustic-only early end.
    pub truncated_flux: Color,
    /// Flux a global map would hold had it taken every traced path.
    pub stored_flux_global: Color,
    /// Flux a caustic map would hold had it taken every traced path.
    pub stored_flux_caustic: Color,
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
    /// Paths emitted for the global map (the N of Φp = Φ/N).
    pub global_emitted: u64,
    /// Paths emitted for the caustic map.
    pub caustic_emitted: u64,
    pub stats: TraceStats,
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
    escaped: Flux64,
    truncated: Flux64,
    stored_global: Flux64,
    stored_caustic: Flux64,
    segments: u64,
}

impl StatSums {
    fn merge(&mut self, o: &StatSums) {
        self.emitted.merge(&o.emitted);
        self.absorbed.merge(&o.absorbed);
        self.escaped.merge(&o.escaped);
        self.truncated.merge(&o.truncated);
        self.stored_global.merge(&o.stored_global);
        self.stored_caustic.merge(&o.stored_caustic);
        self.segments += o.segments;
    }
}

/// Output of one chunk of paths; reused across batches (cleared, not reallocated).
#[derive(Default)]
struct ChunkBuffer {
    global: Vec<Photon>,
    caustic: Vec<Photon>,
    /// Per path: end offsets of its photons in `global` and `caustic`.
    path_ends: Vec<(u32, u32)>,
    stats: StatSums,
}

impl ChunkBuffer {
    fn clear(&mut self) {
        self.global.clear();
        self.caustic.clear();
        self.path_ends.clear();
        self.stats = StatSums::default();
    }
}

/// What the current batch must produce.
#[derive(Clone, Copy)]
struct Needs {
    global: bool,
    caustic: bool,
}

/// Per-map fill state.
struct MapFill {
    name: &'static str,
    wanted: usize,
    cap: u64,
    photons: Vec<Photon>,
    emitted: u64,
    done: bool,
}

impl MapFill {
    fn new(name: &'static str, wanted: usize, factor: usize) -> MapFill {
        let cap = (wanted as u64).saturating_mul(factor.max(1) as u64);
        MapFill { name, wanted, cap, photons: Vec::with_capacity(wanted), emitted: 0, done: wanted == 0 }
    }

    /// Takes one path's photons (whole paths only) and counts the path as emitted.
    #[inline]
    fn take_path(&mut self, photons: &[Photon], warnings: &mut Vec<String>) {
        if self.done {
            return;
        }
        self.emitted += 1;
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
    fn finish(mut self) -> (Vec<Photon>, u64) {
        if self.emitted > 0 {
            let s = (1.0 / self.emitted as f64) as f32;
            for p in self.photons.iter_mut() {
                *p = Photon::new(p.position, p.direction(), p.normal(), p.flux() * s, p.depth());
            }
        }
        (self.photons, self.emitted)
    }
}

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
    if scene.light_sampler.sample(0.5).is_none() && !(global.done && caustic.done) {
        warnings.push("photon tracing: the scene has no light with positive power; the photon maps are empty".into());
        global.done = true;
        caustic.done = true;
    }

    let batch = settings.batch_paths.max(1);
    let chunks = batch.div_ceil(CHUNK_PATHS);
    let mut buffers: Vec<ChunkBuffer> = (0..chunks).map(|_| ChunkBuffer::default()).collect();
    let mut sums = StatSums::default();
    let mut paths: u64 = 0;
    let mut interrupted = false;

    while !(global.done && caustic.done) {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) || settings.time_limit.is_some_and(|t| start.elapsed() >= t)
        {
            interrupted = true;
            break;
        }
        let needs = Needs { global: !global.done, caustic: !caustic.done };
        let first = paths;
        buffers.par_iter_mut().enumerate().for_each(|(c, buf)| {
            buf.clear();
            let begin = (c * CHUNK_PATHS).min(batch);
            let end = ((c + 1) * CHUNK_PATHS).min(batch);
            for i in begin..end {
                trace_path(scene, settings, pass, first + i as u64, needs, buf);
                buf.path_ends.push((buf.global.len() as u32, buf.caustic.len() as u32));
            }
        });
        // Merge in path order: deterministic whatever the scheduling.
        for buf in &buffers {
            sums.merge(&buf.stats);
            let (mut g0, mut c0) = (0usize, 0usize);
            for &(g1, c1) in &buf.path_ends {
                let (g1, c1) = (g1 as usize, c1 as usize);
                global.take_path(&buf.global[g0..g1], &mut warnings);
                caustic.take_path(&buf.caustic[c0..c1], &mut warnings);
                (g0, c0) = (g1, c1);
            }
        }
        paths += batch as u64;
        if let Some(report) = progress {
            report(TraceProgress {
                global_stored: global.photons.len(),
                global_wanted: global.wanted,
                caustic_stored: caustic.photons.len(),
                caustic_wanted: caustic.wanted,
                paths,
                elapsed: start.elapsed(),
            });
        }
    }

    let stats = TraceStats {
        emitted_flux: sums.emitted.per(paths),
        absorbed_flux: sums.absorbed.per(paths),
        escaped_flux: sums.escaped.per(paths),
        truncated_flux: sums.truncated.per(paths),
        stored_flux_global: sums.stored_global.per(paths),
        stored_flux_caustic: sums.stored_caustic.per(paths),
        paths,
        segments: sums.segments,
    };
    let (global, global_emitted) = global.finish();
    let (caustic, caustic_emitted) = caustic.finish();
    PhotonMaps {
        global,
        caustic,
        global_emitted,
        caustic_emitted,
        stats,
        interrupted,
        elapsed: start.elapsed(),
        warnings,
    }
}

/// Traces one photon path, appending its photons and flux accounting to `buf`.
fn trace_path(
    scene: &Scene,
    settings: &PhotonTraceSettings,
    pass: u32,
    index: u64,
    needs: Needs,
    buf: &mut ChunkBuffer,
) {
    let mut sampler = Sampler::new(settings.seed, pass, index as u32, (index >> 32) as u32);
    let Some((light_index, pmf, _)) = scene.light_sampler.sample(sampler.next_1d()) else {
        return;
    };
    let u_pos = sampler.next_2d();
    let u_dir = sampler.next_2d();
    let Some(es) = scene.lights[light_index].sample_emission(&scene.shapes, u_pos, u_dir) else {
        return; // an emitted path with zero flux
    };
    let mut flux = es.weight / pmf;
    if !flux.is_valid() || flux.is_black() {
        return;
    }
    let stats = &mut buf.stats;
    stats.emitted.add(flux);

    let max_depth = if settings.max_depth < 0 { MAX_BOUNCES } else { (settings.max_depth as u32).min(MAX_BOUNCES) };
    let rr_depth = settings.rr_depth.max(1) as u32;
    let mut ray = es.ray;
    // Segments of the path so far, including `ray`.
    let mut depth = 1u32;
    // Caustic state: every scattering so far was specular, and how many there were.
    let mut only_specular = true;
    let mut specular_bounces = 0u32;
    let mut steps = 0u32;
    loop {
        stats.segments += 1;
        steps += 1;
        let Some(si) = scene.intersect(&ray) else {
            stats.escaped.add(flux);
            return;
        };
        let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
        let specular = is_specular(bsdf, settings.specular_threshold);
        if !specular {
            let wi = -ray.d;
            if needs.global {
                buf.global.push(Photon::new(si.p, wi, si.ns(), flux, depth));
            }
            stats.stored_global.add(flux);
            if only_specular && specular_bounces > 0 {
                if needs.caustic {
                    buf.caustic.push(Photon::new(si.p, wi, si.ns(), flux, depth));
                }
                stats.stored_caustic.add(flux);
            }
            only_specular = false;
            if !needs.global {
                // Only the caustic map is filling and this path can add nothing more to it.
                stats.truncated.add(flux);
                return;
            }
        }
        if depth >= max_depth || steps >= MAX_BOUNCES {
            stats.truncated.add(flux);
            return;
        }
        let u1 = sampler.next_1d();
        let u2 = sampler.next_2d();
        let Some(bs) = bsdf.sample(TransportMode::Importance, &si, u1, u2) else {
            stats.absorbed.add(flux);
            return;
        };
        let null = bs.flags.contains(BsdfFlags::NULL);
        let mut next = flux * bs.weight;
        if !null {
            if specular {
                specular_bounces += 1;
            }
            depth += 1;
            // Russian roulette by reflectance (Jensen 2001, §5.2): Φ' = Φ·w/q.
            if depth > rr_depth {
                let q = (next.max_component() / flux.max_component()).min(1.0);
                let u = sampler.next_1d();
                if !(u < q) {
                    stats.absorbed.add(flux);
                    return;
                }
                next /= q;
            }
        }
        if !next.is_valid() || next.is_black() {
            stats.absorbed.add(flux);
            return;
        }
        stats.absorbed.add(flux - next);
        flux = next;
        ray = Scene::spawn_ray(&si, bs.wo);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Dielectric, Diffuse};
    use crate::texture::Texture;

    #[test]
    fn specular_rule_uses_roughness() {
        let glass = Bsdf::Dielectric(Dielectric::new(1.5, 1.0, Texture::constant(1.0), Texture::constant(1.0)));
        let diffuse = Bsdf::Diffuse(Diffuse::new(Texture::constant(0.5)));
        assert!(is_specular(&glass, 0.1));
        assert!(!is_specular(&diffuse, 0.1));
        // A zero threshold makes nothing specular (roughness 0 is not below 0).
        assert!(!is_specular(&glass, 0.0));
    }

    #[test]
    fn rescaling_keeps_photons_and_divides_flux() {
        let p = Photon::new(glam::Vec3::ONE, glam::Vec3::Y, glam::Vec3::Y, Color::new(3.0, 2.0, 1.0), 2);
        let fill = MapFill { name: "global", wanted: 1, cap: 10, photons: vec![p], emitted: 4, done: true };
        let (photons, emitted) = fill.finish();
        assert_eq!(emitted, 4);
        let q = photons[0];
        assert_eq!((q.position, q.direction(), q.normal(), q.depth()), (p.position, p.direction(), p.normal(), 2));
        assert!((q.flux().r - 0.75).abs() < 1e-5 && (q.flux().b - 0.25).abs() < 1e-5);
    }
}
