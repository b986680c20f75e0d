//! The photon mapper's irradiance-cache prepass (module documentation of [`super`]): the sites
//! of a lattice over the image, coarse to fine, each the first `diffuse` hit of its camera ray
//! through specular surfaces, and one cache per camera depth when `max_depth` is bounded.

use super::{PhotonMapper, CAMERA_RR_DEPTH, GATHER_BUF};
use crate::bsdf::Bsdf;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::integrator::irradiance_cache::{CacheProgress, HemisphereGather, IrradianceCache, Query};
use crate::math::{Color, Sampler, INV_PI};
use crate::photon::tracer::is_specular;
use crate::scene::Scene;
use crate::transport::{walk, MisConsts, SubpathState, SurfaceVertex, Vertex, Visit};
use glam::Vec2;

/// Irradiance-cache record radii are at least this many pixel footprints of a 64-pixel-wide
/// image ([`IRRCACHE_R_MIN_WIDTH`]): at 256², four footprints. With one footprint at any size
/// the record count grew with the image width (default scene: 1 622 records at 64², 3 308 at
/// 128², 6 857 at 256², a 30 s prepass on 2 cores); now it stays about that of 64², where one
/// footprint was measured best: two gave the same image at 64² with 1 046 records but a worse
/// one at 32² (the glossy box's block error against Mitsuba 1.1 % → 1.4 %), three a worse one
/// at 64².
pub const IRRCACHE_R_MIN_PIXELS: f32 = 1.0;
/// Image width at which records are at least one pixel footprint (module documentation).
pub const IRRCACHE_R_MIN_WIDTH: u32 = 64;
/// ...and at most this fraction of the scene radius.
const IRRCACHE_R_MAX: f32 = 0.2;

/// The largest record radius in `scene`.
pub(super) fn irrcache_r_max(scene: &Scene) -> f32 {
    IRRCACHE_R_MAX * scene.radius
}

/// Sampler pass key of the irradiance-cache prepass (the render uses pass 0).
pub(super) const IRRCACHE_PASS: u32 = 0x1CAC_4E00;

/// A candidate site of the cache prepass: the first non-specular hit of its camera ray and
/// the pixel footprint there.
pub(super) struct Site {
    pub(super) si: SurfaceInteraction,
    pub(super) footprint: f32,
    /// Camera segments up to `si`.
    pub(super) depth: u32,
    /// The site's BSDF (`diffuse` or `roughplastic`).
    pub(super) bsdf: Bsdf,
    /// Its [`clearance`] (traced once, for the coverage test and the record).
    pub(super) clearance: f32,
}

/// The irradiance-cache record key of a surface the cache serves ([`Record::key`]): 0 for
/// `diffuse` (plain irradiance E), 1 + the shape's index for `roughplastic` (E_T, weighted by
/// the coating's transmittance, which depends on the material); None for the others.
///
/// [`Record::key`]: crate::integrator::irradiance_cache::Record::key
pub(super) fn cache_key(si: &SurfaceInteraction, bsdf: &Bsdf) -> Option<u32> {
    match bsdf {
        Bsdf::Diffuse(_) => Some(0),
        Bsdf::RoughPlastic(_) => Some(1 + si.shape),
        _ => None,
    }
}

/// The distance from `si` along its shading normal to the nearest surface, up to `r_max`
/// (`f32::INFINITY` beyond): the irradiance cache's clearance of a point (module
/// documentation of [`crate::integrator::irradiance_cache`]). A record's radius never
/// exceeds the clearance of the point it serves or of its own site: an occluder parallel to
/// the surface and closer than the smallest record radius (a light panel 1 cm under a
/// ceiling) is otherwise invisible to records beside it, which covered the strip it shades.
pub(super) fn clearance(scene: &Scene, si: &SurfaceInteraction, r_max: f32) -> f32 {
    let n = si.ns();
    let mut ray = Scene::spawn_ray(si, n);
    ray.tmax = r_max;
    match scene.closest_hit(&ray) {
        Some(hit) if hit.t < r_max => hit.t,
        _ => f32::INFINITY,
    }
}

impl PhotonMapper {
    /// The prepass over a lattice of half-pixel spacing (pixel corners and centres; above
    /// [`IRRCACHE_R_MIN_WIDTH`] pixels wide, the spacing grows with the smallest record radius
    /// so that the lattice has the same number of points), coarse to fine: strides of 16, 8, 4,
    /// 2 and 1 lattice steps, each in row-major order, so early waves spread records over the
    /// image and later ones fill in where records are small. Returns the cache and whether the
    /// fill completed.
    ///
    /// With a bounded `max_depth` the sites are sorted by the camera depth they are reached at
    /// and each depth fills its own cache (the first is depth 1, the direct view; the others
    /// follow in order, one for every depth some site has): a record's gathers then stop at
    /// `max_depth` counted from its own site. Unbounded, one cache serves every depth.
    pub(super) fn fill_irradiance_caches(
        &self,
        scene: &Scene,
        seed: u64,
        stop: impl Fn() -> bool,
        mut progress: impl FnMut(CacheProgress),
    ) -> (Vec<IrradianceCache>, bool) {
        let s = &self.settings;
        let r_max = irrcache_r_max(scene);
        let (w, h) = (scene.camera.width, scene.camera.height);
        let r_min_scale = (w.max(h) as f32 / IRRCACHE_R_MIN_WIDTH as f32).max(1.0);
        let step = 0.5 * r_min_scale;
        let (lw, lh) = ((w as f32 / step) as u32 + 1, (h as f32 / step) as u32 + 1);
        let mut sites: Vec<(u32, u32)> = Vec::with_capacity((lw as usize) * (lh as usize));
        const COARSEST: u32 = 16;
        let mut stride = COARSEST;
        while stride >= 1 {
            for y in (0..lh).step_by(stride as usize) {
                for x in (0..lw).step_by(stride as usize) {
                    let coarser = stride < COARSEST && x % (2 * stride) == 0 && y % (2 * stride) == 0;
                    if !coarser {
                        sites.push((x, y));
                    }
                }
            }
            stride /= 2;
        }
        let hemisphere = HemisphereGather::new(s.irrcache_resolution);
        let site_at = |i: usize| {
            let (x, y) = sites[i];
            let mut sampler = Sampler::new(seed, IRRCACHE_PASS, i as u32, 0);
            let pos = Vec2::new(x as f32, y as f32) * step;
            self.site(scene, pos, &mut sampler)
        };
        // The depths the caches are for (0: every depth, when max_depth is unbounded).
        let depths: Vec<u32> = if self.settings.max_depth < 0 {
            vec![0]
        } else {
            use rayon::prelude::*;
            let found: Vec<u32> =
                (0..sites.len()).into_par_iter().filter_map(|i| site_at(i).map(|s| s.depth)).collect();
            let mut d: Vec<u32> = std::iter::once(1).chain(found).collect();
            d.sort_unstable();
            d.dedup();
            d
        };
        let compute = |i: usize, site: &Site| {
            let si = &site.si;
            let mut sampler = Sampler::new(seed, IRRCACHE_PASS, i as u32, 1);
            let mut jitter = Sampler::new(seed, IRRCACHE_PASS, i as u32, 2);
            let c = site.clearance;
            let r_min = (IRRCACHE_R_MIN_PIXELS * site.footprint * r_min_scale).min(c);
            GATHER_BUF
                .with(|buf| {
                    hemisphere.record(
                        si.p,
                        &si.sh_frame,
                        r_min,
                        r_max.min(c),
                        &mut buf.borrow_mut(),
                        || jitter.next_2d(),
                        // Cosine-weighted directions: p(ω) = cos θ / π.
                        |d| {
                            let cos = si.sh_frame.to_local(d).z;
                            let pdf = cos * INV_PI;
                            let (l, t) = self.gather_hit(
                                scene,
                                Scene::spawn_ray(si, d),
                                &mut sampler,
                                false,
                                pdf,
                                site.depth + 1,
                            );
                            // Rough plastic's records hold E_T: its diffuse base sees light through the coating.
                            match &site.bsdf {
                                Bsdf::RoughPlastic(rp) => (l * rp.transmittance_weight(cos), t),
                                _ => (l, t),
                            }
                        },
                    )
                })
                .map(|mut rec| {
                    rec.key = cache_key(si, &site.bsdf).unwrap_or(0);
                    rec
                })
        };
        let mut caches = Vec::with_capacity(depths.len());
        for &depth in &depths {
            let mut cache = IrradianceCache::new(scene.bounds, r_max, s.irrcache_quality, s.irrcache_gradients);
            let site = |i: usize| {
                let site = site_at(i)?;
                let key = cache_key(&site.si, &site.bsdf)?;
                let q = Query { p: site.si.p, n: site.si.ns(), clearance: site.clearance, key };
                (depth == 0 || site.depth == depth).then_some((q, site))
            };
            let complete = cache.fill(sites.len(), hemisphere.ray_count(), site, compute, &stop, &mut progress);
            caches.push(cache);
            if !complete {
                return (caches, false);
            }
        }
        (caches, true)
    }

    /// The irradiance cache for a diffuse point the camera reaches in `depth` segments.
    pub(super) fn cache_for(&self, depth: u32) -> Option<&IrradianceCache> {
        if !self.cache_serves(depth) {
            return None;
        }
        if self.settings.max_depth < 0 || depth == 1 {
            return self.irradiance_cache.as_ref();
        }
        self.deep_caches.get(depth as usize - 2)
    }

    /// The candidate site seen through film position `pos`: the first non-specular hit of the
    /// camera ray if the cache serves it ([`PhotonMapper::first_cached_hit`]) and the pixel
    /// footprint there: path length × the angle between neighbouring pixels' rays /
    /// √|cos θ| (the square root of the pixel's area on the surface).
    pub(super) fn site(&self, scene: &Scene, pos: Vec2, sampler: &mut Sampler) -> Option<Site> {
        let lens = Vec2::splat(0.5);
        let ray = scene.camera.generate_ray(pos, lens);
        let next = scene.camera.generate_ray(pos + Vec2::X, lens);
        let pixel_angle = (next.d - ray.d).length();
        let (si, bsdf, length, depth) = self.first_cached_hit(scene, ray, sampler)?;
        let footprint = length * pixel_angle / si.wi.z.abs().max(0.05).sqrt();
        let clearance = clearance(scene, &si, irrcache_r_max(scene));
        Some(Site { si, footprint, depth, bsdf, clearance })
    }

    /// Follows a camera ray through specular surfaces as [`PhotonMapper::li`] does and
    /// returns its first non-specular hit if the cache serves it (a front-lit `diffuse`
    /// surface with indirect light still within `max_depth`), with the length of the path.
    pub(super) fn first_cached_hit(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
    ) -> Option<(SurfaceInteraction, Bsdf, f32, u32)> {
        let max_depth = self.max_depth();
        // Camera paths of at most CAMERA_RR_DEPTH segments: li's roulette starts after them.
        let within = |depth: u32| depth < max_depth && depth <= CAMERA_RR_DEPTH;
        if !within(1) {
            return None;
        }
        let mut length = 0.0;
        let mut found = None;
        let settings = self.chain_walk(u32::MAX);
        let mut state = SubpathState { tmax: ray.tmax, ..SubpathState::new(ray.o, ray.d, Color::WHITE) };
        walk(
            scene,
            &settings,
            &MisConsts::NONE,
            &mut state,
            sampler,
            |_, _| {},
            |v, st, _| {
                // This estimator refuses scenes with media (`job::registry::check_media`).
                let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
                let depth = st.path_length;
                if !within(depth) {
                    return Visit::Stop;
                }
                length += si.t;
                if is_specular(bsdf, self.settings.specular_threshold) {
                    return Visit::Continue;
                }
                let served = cache_key(si, bsdf).is_some() && si.wi.z > 0.0 && self.cache_serves(depth);
                found = served.then(|| (*si, bsdf.clone(), length, depth));
                Visit::Stop
            },
        );
        found
    }
}
