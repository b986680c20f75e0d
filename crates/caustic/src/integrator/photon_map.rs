//! `photonmapper` — two-pass photon mapping after Jensen (2001, ch. 9; Jensen & Christensen,
//! SIGGRAPH 2000 course 8). A preprocess traces photons into a global map (L(S|D)*D) and a
//! caustic map (LS+D) ([`crate::photon::tracer`]); rendering follows camera rays through
//! specular surfaces and splits the radiance at the first non-specular hit x into
//! * direct light, by next-event estimation (`direct_samples` light samples),
//! * caustics, by a radiance estimate in the caustic map at x,
//! * indirect light, by **final gathering**: `gather_samples` BSDF-sampled rays (on glossy
//!   surfaces `glossy_samples`) that follow specular chains to the next non-specular surface y,
//!   where the global map's radiance estimate stands for all light leaving y.
//!
//! A gather ray that reaches an emitter, directly or through specular surfaces, or escapes to
//! an environment adds nothing: that light is direct (NEE) or a caustic (caustic map) at x, so
//! nothing is counted twice. One rule decides what is specular everywhere:
//! [`crate::photon::tracer::is_specular`] with `specular_threshold`.
//! `direct_visualization` instead shows the global map's estimate at x (the blotchy image of
//! a raw photon map).
//!
//! | parameter (Mitsuba 0.6 camelCase also accepted) | default | meaning |
//! |---|---|---|
//! | global_photons (globalPhotons)   | 250 000 | photons in the global map |
//! | caustic_photons (causticPhotons) | 250 000 | photons in the caustic map |
//! | lookup_size (lookupSize)         | 120     | photons per radiance estimate (k nearest) |
//! | global_lookup_radius (globalLookupRadius)   | 0.05   | largest search radius in the global map, relative to the scene's bounding-sphere radius |
//! | caustic_lookup_radius (causticLookupRadius) | 0.0125 | the same for the caustic map |
//! | direct_samples (directSamples)   | 16      | light samples for direct illumination at x |
//! | glossy_samples (glossySamples)   | 32      | BSDF samples at a glossy x |
//! | gather_samples                    | 64      | final-gather rays at a diffuse x |
//! | max_depth (maxDepth)              | -1      | longest camera path in segments (-1: unbounded) |
//! | rr_depth (rrDepth)                | 5       | Russian roulette for photon paths starts at this depth |
//! | kernel                            | cone    | `constant`, `cone` (k = 1.1) or `gaussian` |
//! | specular_threshold                | 0.1     | roughness below which a surface is specular |
//! | direct_visualization              | false   | show the global map's estimate at the first non-specular hit |
//! | irradiance_cache                  | true    | cache the final gather's irradiance at `diffuse` surfaces ([`super::irradiance_cache`]) |
//! | irrcache_quality (quality)        | 1.0     | error bound a: records with Ward weight w > 1/a are blended (smaller: more records) |
//! | irrcache_resolution (resolution)  | 14      | a record gathers resolution × 2·resolution stratified rays (14: 392) |
//! | irrcache_gradients (gradients)    | false   | use Ward & Heckbert's rotational and translational gradients (off by default: on the default scene they extrapolate bright blotches along the ceiling–wall edges, bench/RESULTS.md) |
//!
//! With the irradiance cache, a prepass before rendering fills the cache at the pixel centres
//! (coarse to fine, in fixed waves: the image is identical for any thread count); rendering
//! only reads it, and the indirect light at a `diffuse` x becomes ρ/π · E(x). Points no record
//! covers (a few percent of samples: sub-pixel positions the prepass did not see) fall back
//! to the per-sample final gather, so the cache never extrapolates beyond its error bound.
//! Other BSDFs keep the per-sample gather. Record radii R_i are clamped to [0.01, 0.2] of the
//! scene's bounding-sphere radius and to E/‖∇_t E‖.

use super::irradiance_cache::{HemisphereGather, IrradianceCache};
use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler, INV_PI};
use crate::photon::tracer::{is_specular, trace_photons, PhotonTraceSettings, TraceProgress};
use crate::photon::{radiance_estimate, EstimateSettings, KdTree, Kernel, KnnHeap, Photon};
use crate::scene::Scene;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

#[derive(Clone, Debug, PartialEq)]
pub struct PhotonMapSettings {
    pub global_photons: usize,
    pub caustic_photons: usize,
    pub lookup_size: usize,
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
}

impl Default for PhotonMapSettings {
    fn default() -> Self {
        PhotonMapSettings {
            global_photons: 250_000,
            caustic_photons: 250_000,
            lookup_size: 120,
            global_lookup_radius: 0.05,
            caustic_lookup_radius: 0.0125,
            direct_samples: 16,
            glossy_samples: 32,
            gather_samples: 64,
            max_depth: -1,
            rr_depth: 5,
            kernel: Kernel::Cone { k: 1.1 },
            specular_threshold: 0.1,
            direct_visualization: false,
            irradiance_cache: true,
            irrcache_quality: 1.0,
            irrcache_resolution: 14,
            irrcache_gradients: false,
        }
    }
}

/// The photon maps and what the renderer needs to query them.
#[derive(Debug)]
pub struct PhotonMapper {
    pub settings: PhotonMapSettings,
    global: KdTree<Photon>,
    caustic: KdTree<Photon>,
    global_r2: f32,
    caustic_r2: f32,
    estimate: EstimateSettings,
    /// Messages from the photon pass (e.g. a caustic map that could not fill).
    pub warnings: Vec<String>,
    pub interrupted: bool,
    irradiance_cache: Option<IrradianceCache>,
    /// Render-time lookups no cache record covered (each traced a per-sample gather).
    fallback_gathers: AtomicU64,
    exp: [f32; 12],
}

thread_local! {
    static KNN: RefCell<KnnHeap> = RefCell::new(KnnHeap::new(1));
    static GATHER_BUF: RefCell<Vec<(Color, f32)>> = const { RefCell::new(Vec::new()) };
}

/// TEMPORARY experiment knob.
pub(crate) fn exp_knob(name: &str, default: f32) -> f32 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Longest specular chain followed by a gather ray before it gives up.
const MAX_GATHER_CHAIN: u32 = 32;

/// Irradiance-cache record radii R_i are clamped to these fractions of the scene radius.
const IRRCACHE_R_MIN: f32 = 0.01;
const IRRCACHE_R_MAX: f32 = 0.2;

/// Sampler pass key of the irradiance-cache prepass (the render uses pass 0).
const IRRCACHE_PASS: u32 = 0x1CAC_4E00;

impl PhotonMapper {
    /// Traces the photons and builds both maps (the preprocess). `stop` ends photon tracing
    /// early (the maps then hold what was traced, normalised by what was emitted).
    pub fn build(
        scene: &Scene,
        settings: PhotonMapSettings,
        seed: u64,
        stop: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(TraceProgress) + Sync)>,
        time_limit: Option<std::time::Duration>,
    ) -> PhotonMapper {
        let trace = PhotonTraceSettings {
            global_photons: if settings.direct_visualization
                || settings.gather_samples > 0
                || settings.glossy_samples > 0
            {
                settings.global_photons
            } else {
                0
            },
            caustic_photons: if settings.direct_visualization { 0 } else { settings.caustic_photons },
            rr_depth: settings.rr_depth.max(1),
            specular_threshold: settings.specular_threshold,
            seed,
            time_limit,
            ..PhotonTraceSettings::default()
        };
        let maps = trace_photons(scene, &trace, 0, stop, progress);
        let r = scene.radius;
        let mut mapper = PhotonMapper {
            global: KdTree::build(maps.global),
            caustic: KdTree::build(maps.caustic),
            global_r2: (settings.global_lookup_radius * r).powi(2),
            caustic_r2: (settings.caustic_lookup_radius * r).powi(2),
            estimate: EstimateSettings { kernel: settings.kernel, ..EstimateSettings::default() },
            warnings: maps.warnings,
            interrupted: maps.interrupted,
            irradiance_cache: None,
            fallback_gathers: AtomicU64::new(0),
            exp: [
                exp_knob("PM_NEAR", 0.0),
                exp_knob("PM_NEAR_DEPTH", 1.0),
                exp_knob("PM_X2", 0.0),
                exp_knob("PM_X3", 0.0),
                exp_knob("PM_X4", 0.0),
                exp_knob("PM_X5", 0.0),
                exp_knob("PM_X6", 8.0),
                exp_knob("PM_X7", 8.0),
                exp_knob("PM_X8", 0.0),
                exp_knob("PM_X9", 0.0),
                exp_knob("PM_X10", 1.0),
                exp_knob("PM_X11", 0.0),
            ],
            settings,
        };
        super::irradiance_cache::R_MODE.store(mapper.exp[2] as u32, Ordering::Relaxed);
        super::irradiance_cache::GRAD_CLAMP.store(mapper.exp[10] as u32, Ordering::Relaxed);
        let s = &mapper.settings;
        if s.irradiance_cache && !s.direct_visualization && s.max_depth != 1 {
            mapper.irradiance_cache = Some(mapper.fill_irradiance_cache(scene, seed));
        }
        mapper
    }

    /// The irradiance cache, when enabled.
    pub fn irradiance_cache(&self) -> Option<&IrradianceCache> {
        self.irradiance_cache.as_ref()
    }

    /// Render-time points so far that no cache record covered (each traced a full
    /// per-sample final gather instead).
    pub fn fallback_gathers(&self) -> u64 {
        self.fallback_gathers.load(Ordering::Relaxed)
    }

    /// The prepass: candidate sites are the pixel centres, coarse to fine (strides 8, 4, 2,
    /// 1, each in row-major order), so early waves spread records over the image.
    fn fill_irradiance_cache(&self, scene: &Scene, seed: u64) -> IrradianceCache {
        let s = &self.settings;
        let r_min_scene = IRRCACHE_R_MIN * scene.radius;
        let r_max = IRRCACHE_R_MAX * scene.radius;
        let mut cache = IrradianceCache::new(scene.bounds, r_max, s.irrcache_quality, s.irrcache_gradients);
        cache.exp = self.exp;
        let (w, h) = (scene.camera.width, scene.camera.height);
        // Lattice of sites in half-pixel units when exp[4] = 1 (centres and corners).
        let sub = if self.exp[4] > 0.5 { 2u32 } else { 1 };
        let (lw, lh) = if sub == 2 { (2 * w + 1, 2 * h + 1) } else { (w, h) };
        let mut pixels: Vec<(u32, u32)> = Vec::with_capacity((lw as usize) * (lh as usize));
        for stride in [16u32, 8, 4, 2, 1] {
            if sub == 1 && stride == 16 {
                continue;
            }
            let top = if sub == 2 { 16 } else { 8 };
            for y in (0..lh).step_by(stride as usize) {
                for x in (0..lw).step_by(stride as usize) {
                    let coarser = stride < top && x % (2 * stride) == 0 && y % (2 * stride) == 0;
                    if !coarser {
                        pixels.push((x, y));
                    }
                }
            }
        }
        let hemisphere = HemisphereGather::new(s.irrcache_resolution);
        let site = |i: usize| {
            let (x, y) = pixels[i];
            let mut sampler = Sampler::new(seed, IRRCACHE_PASS, i as u32, 0);
            let pos = if sub == 2 {
                glam::Vec2::new(x as f32 * 0.5, y as f32 * 0.5)
            } else {
                glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5)
            };
            let ray = scene.camera.generate_ray(pos, glam::Vec2::splat(0.5));
            let side = scene.camera.generate_ray(pos + glam::Vec2::new(1.0, 0.0), glam::Vec2::splat(0.5));
            let pixel_angle = (side.d - ray.d).length();
            let (si, length) = self.first_cached_hit(scene, ray, &mut sampler)?;
            // Square root of the pixel's area on the surface.
            let cos = si.wi.z.abs().max(0.05);
            let footprint = length * pixel_angle / cos.sqrt();
            Some((si.p, si.ns(), (si, footprint)))
        };
        let compute = |i: usize, (si, footprint): &(SurfaceInteraction, f32)| {
            let mut sampler = Sampler::new(seed, IRRCACHE_PASS, i as u32, 1);
            let r_min = if self.exp[3] > 0.0 { self.exp[3] * footprint } else { r_min_scene };
            let r_max = if self.exp[8] > 0.0 { self.exp[8] * footprint } else { r_max };
            GATHER_BUF.with(|buf| {
                let mut buf = buf.borrow_mut();
                let mut jitter = Sampler::new(seed, IRRCACHE_PASS, i as u32, 2);
                hemisphere.record(
                    si.p,
                    &si.sh_frame,
                    r_min,
                    r_max.max(r_min),
                    &mut buf,
                    || jitter.next_2d(),
                    |d| self.gather_hit(scene, Scene::spawn_ray(si, d), &mut sampler, false),
                )
            })
        };
        cache.fill(pixels.len(), hemisphere.ray_count(), site, compute);
        cache
    }

    /// Follows a camera ray through specular surfaces as [`PhotonMapper::li`] does and
    /// returns its first non-specular hit if the cache serves it (a front-lit `diffuse`
    /// surface with indirect light still within `max_depth`), with the path length.
    fn first_cached_hit(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut Sampler,
    ) -> Option<(SurfaceInteraction, f32)> {
        let max_depth = if self.settings.max_depth < 0 { u32::MAX } else { self.settings.max_depth as u32 };
        let mut depth = 1u32;
        let mut length = 0.0;
        while depth < max_depth && depth <= 16 {
            let si = scene.intersect(&ray)?;
            length += si.t;
            let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
            if !is_specular(bsdf, self.settings.specular_threshold) {
                return (matches!(bsdf, Bsdf::Diffuse(_)) && si.wi.z > 0.0).then_some((si, length));
            }
            let bs = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d())?;
            ray = Scene::spawn_ray(&si, bs.wo);
            depth += 1;
        }
        None
    }

    pub fn global_map(&self) -> &KdTree<Photon> {
        &self.global
    }

    pub fn caustic_map(&self) -> &KdTree<Photon> {
        &self.caustic
    }

    /// Radiance leaving `si` towards `si.wi` estimated from `map` (Jensen 2001, eq. 7.6):
    /// L = Σ f(wi_p, wo) Φp w(d_p). The photon's flux is incident flux, so the BSDF is used
    /// without its cosine.
    fn estimate(&self, map: &KdTree<Photon>, r2: f32, si: &SurfaceInteraction, bsdf: &Bsdf) -> Color {
        if map.is_empty() {
            return Color::BLACK;
        }
        // Query normal on the viewer's side (photon normals face where the photon came from).
        let n = if si.wi.z >= 0.0 { si.ns() } else { -si.ns() };
        KNN.with(|cell| {
            let mut found = cell.borrow_mut();
            if found.k() != self.settings.lookup_size {
                found.set_k(self.settings.lookup_size);
            }
            let mut est_local = self.estimate;
            est_local.min_photons = if std::ptr::eq(map, &self.caustic) { self.exp[6] as usize } else { self.exp[7] as usize };
            let est = &est_local;
            // On a transmissive surface (rough glass) light arrives from both sides: accept
            // photons of either orientation of this surface; elsewhere only the viewer's side
            // (no leaks through thin walls).
            let both_sides = EstimateSettings { normal_cos_min: f32::NEG_INFINITY, ..*est };
            let est = if bsdf.flags().intersects(BsdfFlags::TRANSMISSION) {
                let cos_min = est.normal_cos_min;
                map.k_nearest_where(si.p, r2, &mut found, |p| p.normal().dot(n).abs() > cos_min);
                &both_sides
            } else {
                map.k_nearest_where(si.p, r2, &mut found, |p| est.accepts(p, n));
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

    /// Direct light at `si` by next-event estimation, averaged over `direct_samples` samples.
    fn direct(&self, scene: &Scene, si: &SurfaceInteraction, bsdf: &Bsdf, sampler: &mut Sampler) -> Color {
        self.direct_n(scene, si, bsdf, sampler, self.settings.direct_samples)
    }

    fn direct_n(&self, scene: &Scene, si: &SurfaceInteraction, bsdf: &Bsdf, sampler: &mut Sampler, n: u32) -> Color {
        let n = n.max(1);
        let mut sum = Color::BLACK;
        for _ in 0..n {
            let Some((li, pmf, _)) = scene.light_sampler.sample(sampler.next_1d()) else {
                let _ = sampler.next_2d();
                continue;
            };
            let light = &scene.lights[li];
            let u = sampler.next_2d();
            let Some(ls) = light.sample_li(&scene.shapes, si.p, u) else { continue };
            if !(ls.pdf > 0.0) || ls.radiance.is_black() {
                continue;
            }
            let f = bsdf.eval(TransportMode::Radiance, si, ls.wi);
            if f.is_black() || scene.occluded(si.p, si.ng, ls.wi, ls.dist) {
                continue;
            }
            sum += f * ls.radiance / (pmf * ls.pdf);
        }
        sum / n as f32
    }

    /// Follows a BSDF-sampled gather ray through specular surfaces to the next non-specular
    /// surface and returns the global map's estimate there (times the chain's throughput).
    /// `delta_start`: the ray left x through a delta lobe (e.g. plastic's coating), which NEE
    /// cannot sample, so emitters it reaches through specular surfaces do count.
    fn gather(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, delta_start: bool) -> Color {
        self.gather_hit(scene, ray, sampler, delta_start).0
    }

    /// [`PhotonMapper::gather`], also returning the distance to the ray's first hit
    /// (infinite when it escapes), which the irradiance cache needs for R_i.
    fn gather_hit(&self, scene: &Scene, mut ray: Ray, sampler: &mut Sampler, delta_start: bool) -> (Color, f32) {
        let mut throughput = Color::WHITE;
        let mut first = f32::INFINITY;
        let mut delta_start = delta_start;
        let mut acc = Color::BLACK;
        let mut near_left = self.exp[1] as u32;
        let near2 = (self.exp[0] * self.global_r2.sqrt()).powi(2);
        let mut seg_start = ray.o;
        for chain in 0..MAX_GATHER_CHAIN {
            let Some(si) = scene.intersect(&ray) else {
                if !delta_start {
                    return (acc, first);
                }
                let le: Color =
                    scene.infinite_lights.iter().map(|&i| scene.lights[i as usize].radiance_infinite(ray.d)).sum();
                return (acc + throughput * le, first);
            };
            if chain == 0 {
                first = si.t;
            }
            let shape = &scene.shapes[si.shape as usize];
            let bsdf = &scene.bsdfs[shape.bsdf as usize];
            let emitted = match shape.light {
                Some(light) if delta_start => {
                    throughput * scene.lights[light as usize].radiance_area(si.ng, si.uv, -ray.d)
                }
                _ => Color::BLACK,
            };
            if !is_specular(bsdf, self.settings.specular_threshold) {
                if near_left > 0 && (si.p - seg_start).length_squared() < near2 {
                    near_left -= 1;
                    acc += emitted;
                    acc += throughput * self.direct_n(scene, &si, bsdf, sampler, 1);
                    acc += throughput * self.estimate(&self.caustic, self.caustic_r2, &si, bsdf);
                    let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d())
                    else {
                        return (acc, first);
                    };
                    delta_start = bs.flags.intersects(BsdfFlags::DELTA);
                    throughput *= bs.weight;
                    ray = Scene::spawn_ray(&si, bs.wo);
                    seg_start = si.p;
                    continue;
                }
                return (acc + emitted + throughput * self.estimate(&self.global, self.global_r2, &si, bsdf), first);
            }
            if !emitted.is_black() {
                return (acc + emitted, first);
            }
            let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d()) else {
                return (acc, first);
            };
            throughput *= bs.weight;
            ray = Scene::spawn_ray(&si, bs.wo);
        }
        (acc, first)
    }

    pub fn li(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        let max_depth = if self.settings.max_depth < 0 { u32::MAX } else { self.settings.max_depth as u32 };
        let mut l = Color::BLACK;
        let mut throughput = Color::WHITE;
        let mut ray = *primary;
        let mut depth = 1u32;
        while depth <= max_depth {
            let Some(si) = scene.intersect(&ray) else {
                // Seen directly or through specular surfaces only: NEE could not have found it.
                for &li in &scene.infinite_lights {
                    l += throughput * scene.lights[li as usize].radiance_infinite(ray.d);
                }
                break;
            };
            let shape = &scene.shapes[si.shape as usize];
            if let Some(light) = shape.light {
                l += throughput * scene.lights[light as usize].radiance_area(si.ng, si.uv, -ray.d);
            }
            if depth == max_depth {
                break;
            }
            let bsdf = &scene.bsdfs[shape.bsdf as usize];
            if is_specular(bsdf, self.settings.specular_threshold) {
                let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d()) else {
                    break;
                };
                throughput *= bs.weight;
                ray = Scene::spawn_ray(&si, bs.wo);
                depth += 1;
                // Long specular chains: roulette keeps them finite without bias.
                if depth > 16 {
                    let q = throughput.max_component().min(0.95);
                    if !(sampler.next_1d() < q) {
                        break;
                    }
                    throughput /= q;
                }
                continue;
            }
            // First non-specular hit.
            if self.settings.direct_visualization {
                l += throughput * self.estimate(&self.global, self.global_r2, &si, bsdf);
                break;
            }
            let mut lx = self.direct(scene, &si, bsdf, sampler);
            lx += self.estimate(&self.caustic, self.caustic_r2, &si, bsdf);
            let cached = match (&self.irradiance_cache, bsdf) {
                (Some(cache), Bsdf::Diffuse(d)) if depth < max_depth => {
                    if si.wi.z > 0.0 {
                        cache
                            .irradiance(si.p, si.ns())
                            .or_else(|| if self.exp[9] > 1.0 { cache.irradiance_relaxed(si.p, si.ns(), self.exp[9]) } else { None })
                            .map(|e| d.reflectance.eval(si.uv) * e * INV_PI)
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
            } else if depth < max_depth {
                if self.irradiance_cache.is_some() && matches!(bsdf, Bsdf::Diffuse(_)) {
                    self.fallback_gathers.fetch_add(1, Ordering::Relaxed);
                }
                let n = if bsdf.flags().intersects(BsdfFlags::DIFFUSE) {
                    self.settings.gather_samples
                } else {
                    self.settings.glossy_samples
                };
                let mut indirect = Color::BLACK;
                for _ in 0..n {
                    let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d())
                    else {
                        continue;
                    };
                    let delta = bs.flags.intersects(BsdfFlags::DELTA);
                    indirect += bs.weight * self.gather(scene, Scene::spawn_ray(&si, bs.wo), sampler, delta);
                }
                if n > 0 {
                    lx += indirect / n as f32;
                }
            }
            l += throughput * lx;
            break;
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
    use crate::scene::xml::{load_str, LoadOptions};
    use rayon::prelude::*;

    fn default_scene(res: u32) -> Scene {
        let opts = LoadOptions { defaults: vec![("res".into(), res.to_string())] };
        load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, std::path::Path::new("."), &opts).unwrap().scene
    }

    /// TEMPORARY diagnostic: the cache's interpolation error against a 1 058-ray gather at the
    /// same points, with the same photon maps.
    #[test]
    #[ignore]
    fn cache_interpolation_error() {
        let res = 64u32;
        let scene = default_scene(res);
        let q: f32 = exp_knob("PM_Q", 1.0);
        let settings = PhotonMapSettings {
            irrcache_quality: q,
            irrcache_resolution: exp_knob("PM_RES", 14.0) as u32,
            irrcache_gradients: exp_knob("PM_GRAD", 0.0) > 0.5,
            global_photons: exp_knob("PM_GLOBAL", 250_000.0) as usize,
            lookup_size: exp_knob("PM_K", 120.0) as usize,
            ..Default::default()
        };
        let t0 = std::time::Instant::now();
        let pm = PhotonMapper::build(&scene, settings, 7, None, None, None);
        let build = t0.elapsed().as_secs_f64();
        let cache = pm.irradiance_cache().unwrap();
        let pts: Vec<(u32, u32)> = (0..res).flat_map(|y| (0..res).map(move |x| (x, y))).collect();
        let hemi = HemisphereGather::new(23);
        let point = |i: usize| {
            let (x, y) = pts[i];
            let mut s = Sampler::new(99, 5, i as u32, 0);
            let pos = glam::Vec2::new(x as f32, y as f32) + s.next_2d();
            let ray = scene.camera.generate_ray(pos, glam::Vec2::splat(0.5));
            pm.first_cached_hit(&scene, ray, &mut s).map(|(si, _)| si)
        };
        let ref_name = std::env::var("PM_REF").unwrap_or("/tmp/pm3/eref.txt".into());
        let ref_path = std::path::Path::new(&ref_name);
        let eref: Vec<Option<f32>> = if ref_path.exists() {
            std::fs::read_to_string(ref_path)
                .unwrap()
                .lines()
                .map(|l| l.parse::<f32>().ok())
                .collect()
        } else {
            let v: Vec<Option<f32>> = (0..pts.len())
                .into_par_iter()
                .map(|i| {
                    let si = point(i)?;
                    let rs = exp_knob("PM_REFSEED", 0.0) as u64;
                    let mut s = Sampler::new(99 + rs, 6, i as u32, 0);
                    let mut j = Sampler::new(99 + rs, 7, i as u32, 0);
                    let mut buf = Vec::new();
                    let rec = hemi.record(si.p, &si.sh_frame, 0.0, 1.0, &mut buf, || j.next_2d(), |d| {
                        pm.gather_hit(&scene, Scene::spawn_ray(&si, d), &mut s, false)
                    })?;
                    Some(rec.e.average())
                })
                .collect();
            let txt: Vec<String> = v.iter().map(|e| e.map(|e| e.to_string()).unwrap_or("-".into())).collect();
            std::fs::write(ref_path, txt.join("\n")).unwrap();
            v
        };
        if let Ok(other) = std::env::var("PM_REF2") {
            let o: Vec<Option<f32>> =
                std::fs::read_to_string(other).unwrap().lines().map(|l| l.parse::<f32>().ok()).collect();
            let (mut se, mut sr, mut n) = (0f64, 0f64, 0usize);
            for (a, b) in eref.iter().zip(&o) {
                if let (Some(a), Some(b)) = (a, b) {
                    se += ((a - b) as f64).powi(2);
                    sr += *a as f64;
                    n += 1;
                }
            }
            eprintln!("reference vs reference: rms {:.4} ({:.2}% of mean; one reference: /sqrt2)", (se / n as f64).sqrt(), 100.0 * (se / n as f64).sqrt() / (sr / n as f64));
        }
        let (mut se, mut sb, mut sr, mut n, mut miss) = (0f64, 0f64, 0f64, 0usize, 0usize);
        let mut rows = vec![(0f64, 0f64); 8 * 8];
        let mut dump: Vec<String> = Vec::new();
        for i in 0..pts.len() {
            let (Some(si), Some(er)) = (point(i), eref[i]) else { continue };
            let ec = cache.irradiance(si.p, si.ns()).or_else(|| {
                if pm.exp[9] > 1.0 {
                    cache.irradiance_relaxed(si.p, si.ns(), pm.exp[9])
                } else {
                    None
                }
            });
            let Some(ec) = ec else {
                miss += 1;
                continue;
            };
            let d = (ec.average() - er) as f64;
            dump.push(format!("{} {} {} {}", pts[i].0, pts[i].1, ec.average(), er));
            se += d * d;
            sb += d;
            sr += er as f64;
            n += 1;
            let (x, y) = pts[i];
            let b = &mut rows[(y / 8 * 8 + x / 8) as usize];
            b.0 += d;
            b.1 += er as f64;
        }
        eprintln!(
            "q {q}: {} records, build {build:.2}s, {miss} misses; E error: rms {:.4} (relative to mean E {:.4}: {:.2}%), mean {:+.3}%",
            cache.len(),
            (se / n as f64).sqrt(),
            sr / n as f64,
            100.0 * (se / n as f64).sqrt() / (sr / n as f64),
            100.0 * sb / sr
        );
        std::fs::write(std::env::var("PM_DUMP").unwrap_or("/tmp/pm3/dump.txt".into()), dump.join("\n")).unwrap();
        let berr: f64 = rows.iter().map(|b| (b.0 / b.1.max(1e-9)).abs()).sum::<f64>() / 64.0;
        eprintln!("block mean |relative error| {:.2}%", 100.0 * berr);
        for by in 0..8 {
            let line: Vec<String> = (0..8).map(|bx| format!("{:+4.0}", 100.0 * rows[by * 8 + bx].0 / rows[by * 8 + bx].1.max(1e-9))).collect();
            eprintln!("{}", line.join(" "));
        }
    }
}
