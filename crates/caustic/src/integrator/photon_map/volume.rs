//! `photonmapper` in participating media (issue 17, estimators 1 and 2): the camera path
//! through media, the volume photon map and its two estimates along camera segments.
//!
//! **Split of the light.** In a scene with media the photon tracer fills three maps
//! ([`crate::photon::tracer`], "Media"): the global map without direct photons and without
//! caustic paths, the caustic map (LS+D), and the volume map: a photon at every medium
//! collision of depth ≥ 2, so never at the first vertex after emission. The camera path
//! follows specular surfaces and null boundaries to the first non-specular surface x, with the
//! transmittance of every medium segment (closed form, or ratio tracking in heterogeneous
//! media), and adds
//! * at x: direct light by NEE through media ([`crate::transport::next_event_in`]), the
//!   caustic map's estimate and the global map's (neither holds direct light, and they hold
//!   disjoint paths); no final gathering and no irradiance cache (a gather ray would cross
//!   media, whose in-scattering it would have to estimate too);
//! * along every camera segment in a medium, [0, t_s) with t_s the next surface:
//!   L_m = ∫ T(0, t) [σ_s(x_t) L_ss(x_t) + σ_s ∫ p L_ms](x_t) dt, where
//!   - single scattering L_ss (light straight from an emitter, through media and null
//!     boundaries only) by **ray marching**: n = ⌈t_s / Δ⌉ steps of length t_s / n with one
//!     jittered offset u (t_i = (i + u) t_s / n, a stratified estimate of the integral), at
//!     each a light sample with transmittance × phase function; T(0, t_i) is the product of the
//!     step transmittances (each unbiased, independent: ratio tracking in heterogeneous media);
//!   - multiple scattering (every light path of ≥ 2 vertices ending in the medium: the volume
//!     map) by one of
//!     - `volume_estimate = raymarch`: the **volume radiance estimate** of Jensen & Christensen
//!       1998 (eq. 8 there) at every march point: Σ p(ω, ω_p) ΔΦ_p / (4/3 π r³) over the
//!       k = `volume_lookup_size` nearest photons (the k-th left out, r its distance: the k − 1
//!       rule of the surface estimate, [`crate::photon::radiance_estimate`]), with the 3D
//!       kernel [`crate::photon::Kernel::weight_3d`]. Photons are stored with the flux the walk
//!       gives them at a collision, Φ T σ_s / p(t), so their density is σ_s times the fluence:
//!       the sum estimates σ_s ∫ p L already (no division by σ_s);
//!     - `volume_estimate = bre` (default): the **beam radiance estimate** of Jarosz, Zwicker &
//!       Jensen 2008 (eq. 12 there): every photon gets a radius r_p, its k-nearest-neighbour
//!       distance in the volume map (at most `volume_lookup_radius`), a [`BoundsBvh`] holds the
//!       photon spheres, and the camera segment gathers every photon whose sphere it crosses
//!       with the foot of the perpendicular on [0, t_s) ([`point_on_segment`]: photons behind
//!       the origin or beyond the surface do not count): Σ T(0, t_p) p(ω, ω_p) ΔΦ_p K₂(d_p, r_p),
//!       K₂ the normalised 2D kernel ([`crate::photon::Kernel::weight`]). It is the integral of
//!       the 3D estimate along the ray with the transmittance taken at the foot of the
//!       perpendicular, one query per segment instead of one per step.
//!
//! **Media tags.** Every volume photon records the medium it scattered in
//! ([`Photon::in_medium`], in the record's normal slot: still 24 bytes), and both estimates
//! gather only the photons of the segment's medium, with that medium's phase function: the
//! k nearest photons of that medium, and BRE radii from the k nearest of the photon's own
//! medium. Untagged, a query in thin fog beside a dense medium would take the dense medium's
//! photons (their σ_s and fluence) with the fog's phase function: a bias of the density
//! contrast at every boundary between media (the k-NN search, reaching for the dense
//! photons, also shrinks its sphere onto them), `tests/volume_medium_tags.rs`. What is left at a
//! boundary is the kernel's reach out of its medium (fewer photons of that medium there), as
//! at the fog's outer boundary: first order in r.
//! Depth: a camera segment reached in d segments counts photons of at most `max_depth` − d
//! segments, single scattering only where d < `max_depth` (as volpath's NEE at a medium
//! vertex), and null boundaries count no depth (Mitsuba 3's volpath).

use super::{PhotonMapper, CAMERA_RR_DEPTH};
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler};
use crate::medium::Medium;
use crate::photon::tracer::is_specular;
use crate::photon::{KdTree, Kernel, KnnHeap, Photon};
use crate::scene::Scene;
use crate::spatial::beams::{point_on_segment, sphere_bounds, BoundsBvh};
use crate::transport::march::{exit_distance, march};
use crate::transport::{
    area_emission_mis, escaped_emission_mis, next_event_in, sample_light_mis_in, LightStrategy, NeeOrigin, SubpathState,
};
use glam::Vec3;
use rayon::prelude::*;
use std::cell::RefCell;

/// How multiple scattering along camera segments is estimated (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VolumeEstimate {
    /// The volume radiance estimate at every ray-marching step.
    RayMarch,
    /// The beam radiance estimate, one query per segment.
    #[default]
    Bre,
}

impl VolumeEstimate {
    pub fn name(&self) -> &'static str {
        match self {
            VolumeEstimate::RayMarch => "raymarch",
            VolumeEstimate::Bre => "bre",
        }
    }
}

/// Most surfaces (null boundaries and specular vertices) a camera path crosses.
const MAX_CROSSINGS: u32 = 1024;

thread_local! {
    static VOLUME_KNN: RefCell<KnnHeap> = RefCell::new(KnnHeap::new(1));
}

/// The volume photon map: a kd-tree of [`Photon`] records (24 bytes: position, flux, the
/// direction `wi`, the medium index in the normal slot), and for the BRE each photon's radius
/// and a BVH over the photon spheres.
#[derive(Debug, Default)]
pub struct VolumeMap {
    map: KdTree<Photon>,
    /// Per photon of `map.points()`: the BRE radius (empty for ray marching).
    radii: Vec<f32>,
    bvh: BoundsBvh,
    /// Largest squared lookup radius.
    r2_max: f32,
    k: usize,
    /// Gather only the query medium's photons (false: every photon, the leak that
    /// `tests/volume_medium_tags.rs` measures).
    medium_tags: bool,
}

impl VolumeMap {
    /// The map of `photons`; with `bre`, every photon's radius is its distance to the k-th
    /// nearest other photon of its medium (at most `r_max`) and the spheres go into the BVH.
    pub fn build(photons: Vec<Photon>, k: usize, r_max: f32, bre: bool) -> VolumeMap {
        VolumeMap::build_with(photons, k, r_max, bre, true)
    }

    /// [`VolumeMap::build`]; with `medium_tags` false the estimates and radii take the photons
    /// of every medium (tests measure that bias with it).
    pub fn build_with(photons: Vec<Photon>, k: usize, r_max: f32, bre: bool, medium_tags: bool) -> VolumeMap {
        let map = KdTree::build(photons);
        let r2_max = r_max * r_max;
        let (radii, bvh) = if bre && !map.is_empty() {
            // k + 1: the photon itself is its own nearest neighbour.
            let radii: Vec<f32> = map
                .points()
                .par_iter()
                .map_init(
                    || KnnHeap::new(k + 1),
                    |found, p| {
                        let m = p.medium();
                        map.k_nearest_where(p.position, r2_max, found, |q| !medium_tags || q.medium() == m);
                        found.search_radius2().sqrt()
                    },
                )
                .collect();
            let bounds: Vec<_> = map.points().iter().zip(&radii).map(|(p, &r)| sphere_bounds(p.position, r)).collect();
            let bvh = BoundsBvh::build(&bounds);
            (radii, bvh)
        } else {
            (Vec::new(), BoundsBvh::default())
        };
        VolumeMap { map, radii, bvh, r2_max, k, medium_tags }
    }

    pub fn len(&self) -> usize {
        self.map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    pub fn photons(&self) -> &[Photon] {
        self.map.points()
    }

    /// The BRE radius of photon `i` of [`VolumeMap::photons`] (`None` for ray marching).
    pub fn radius(&self, i: usize) -> Option<f32> {
        self.radii.get(i).copied()
    }

    /// Bytes held: photon records, radii and the BVH.
    pub fn memory_bytes(&self) -> usize {
        self.map.memory_bytes() + self.radii.len() * 4 + self.bvh.memory_bytes()
    }

    /// The volume radiance estimate at `x` in medium `m` (`medium`, the scene's medium `m`)
    /// towards `wi` (−the ray direction): σ_s ∫ p L over the photons of medium `m` and depth ≤
    /// `limit` (module documentation).
    #[allow(clippy::too_many_arguments)]
    pub fn radiance_estimate(&self, kernel: Kernel, m: u32, medium: &Medium, x: Vec3, wi: Vec3, limit: u32) -> Color {
        if self.map.is_empty() || limit < 2 {
            return Color::BLACK;
        }
        VOLUME_KNN.with(|cell| {
            let mut found = cell.borrow_mut();
            if found.k() != self.k {
                found.set_k(self.k);
            }
            let tags = self.medium_tags;
            self.map.k_nearest_where(x, self.r2_max, &mut found, |p| p.depth() <= limit && (!tags || p.medium() == m));
            let r2 = found.search_radius2();
            // The k − 1 rule: the k-th photon lies on the sphere's boundary.
            let skip = if found.is_full() { found.farthest_slot() } else { None };
            let photons = self.map.points();
            let mut sum = Color::BLACK;
            for (slot, n) in found.neighbors().iter().enumerate() {
                if Some(slot) == skip {
                    continue;
                }
                let p = &photons[n.index as usize];
                let w = kernel.weight_3d(n.dist2, r2);
                if w > 0.0 {
                    sum += p.flux() * (w * medium.phase.eval(wi, p.direction()));
                }
            }
            sum
        })
    }

    /// The beam radiance estimate along `o + t d`, t ∈ [0, t_end), in medium `m` (`medium`):
    /// the photons of medium `m` (module documentation).
    #[allow(clippy::too_many_arguments)]
    pub fn beam_radiance_estimate(
        &self,
        kernel: Kernel,
        m: u32,
        medium: &Medium,
        o: Vec3,
        d: Vec3,
        t_end: f32,
        limit: u32,
        sampler: &mut Sampler,
    ) -> Color {
        if self.bvh.is_empty() || limit < 2 {
            return Color::BLACK;
        }
        let photons = self.map.points();
        let wi = -d;
        let mut sum = Color::BLACK;
        self.bvh.for_each_on_segment(o, d, t_end, |i| {
            let p = &photons[i as usize];
            if p.depth() > limit || (self.medium_tags && p.medium() != m) {
                return;
            }
            let r = self.radii[i as usize];
            let Some(hit) = point_on_segment(p.position, r, o, d, t_end) else { return };
            let w = kernel.weight(hit.d2, r * r);
            if !(w > 0.0) {
                return;
            }
            let tr = medium.transmittance(o, d, hit.t, sampler);
            sum += tr * p.flux() * (w * medium.phase.eval(wi, p.direction()));
        });
        sum
    }
}

impl PhotonMapper {
    /// The ray-marching step (world units).
    fn step_size(&self, scene: &Scene) -> f32 {
        if self.settings.step_size > 0.0 {
            self.settings.step_size
        } else {
            scene.radius / 64.0
        }
    }

    /// Radiance scattered towards the camera along `o + t d`, t ∈ [0, t_end), in medium `m`,
    /// for a segment reached in `depth` segments (module documentation).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn medium_segment(
        &self,
        scene: &Scene,
        m: u32,
        o: Vec3,
        d: Vec3,
        t_end: f32,
        depth: u32,
        sampler: &mut Sampler,
    ) -> Color {
        let medium = &scene.media[m as usize];
        let limit = self.photon_depth_limit(depth);
        let nee = depth < self.max_depth();
        if !(t_end > 0.0) || !t_end.is_finite() {
            return Color::BLACK;
        }
        let kernel = self.settings.kernel;
        let wi = -d;
        let estimate = self.settings.volume_estimate;
        let march_photons = estimate == VolumeEstimate::RayMarch && limit >= 2 && !self.volume.is_empty();
        let mut sum = Color::BLACK;
        if nee || march_photons {
            sum += march(scene, m, o, d, t_end, self.step_size(scene), nee, sampler, |x| {
                if march_photons {
                    self.volume.radiance_estimate(kernel, m, medium, x, wi, limit)
                } else {
                    Color::BLACK
                }
            });
        }
        if estimate == VolumeEstimate::Bre {
            sum += self.volume.beam_radiance_estimate(kernel, m, medium, o, d, t_end, limit, sampler);
        }
        sum
    }

    /// Radiance along `primary` in a scene with media (module documentation).
    pub(super) fn li_media(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        let max_depth = self.max_depth();
        let hide = self.settings.hide_emitters;
        // As volpath: the area emitters of the first segment are skipped when it starts in
        // vacuum.
        let primary = if hide && scene.camera_medium.is_none() {
            crate::transport::skip_area_emitters(scene, primary)
        } else {
            *primary
        };
        let mut st = SubpathState {
            tmax: primary.tmax,
            medium: scene.camera_medium,
            ..SubpathState::new(primary.o, primary.d, Color::WHITE)
        };
        let mut l = Color::BLACK;
        for _ in 0..MAX_CROSSINGS {
            let ray = Ray::with_tmax(st.origin, st.dir, st.tmax);
            let hit = scene.intersect(&ray);
            if let Some(m) = st.medium {
                let t_end = match &hit {
                    Some(si) => si.t,
                    None if st.tmax.is_finite() => st.tmax,
                    None => exit_distance(scene, st.origin, st.dir),
                };
                l += st.throughput * self.medium_segment(scene, m, st.origin, st.dir, t_end, st.path_length, sampler);
                let reach = if hit.is_some() || st.tmax.is_finite() { t_end } else { f32::INFINITY };
                st.throughput *= scene.media[m as usize].transmittance(st.origin, st.dir, reach, sampler);
                if st.throughput.is_black() || !st.throughput.is_valid() {
                    break;
                }
            }
            let Some(si) = hit else {
                if !(hide && st.path_length == 1) {
                    l += escaped_emission_mis(scene, &st);
                }
                break;
            };
            if !(hide && st.path_length == 1) {
                l += area_emission_mis(scene, &si, &st);
            }
            let shape = &scene.shapes[si.shape as usize];
            let bsdf = &scene.bsdfs[shape.bsdf as usize];
            if matches!(bsdf, Bsdf::Null(_)) {
                // An index-matched boundary: crossed without a vertex (no depth).
                if !st.cross_null(&si, shape) {
                    break;
                }
                continue;
            }
            if st.path_length >= max_depth {
                break;
            }
            if !is_specular(bsdf, self.settings.specular_threshold) {
                l += st.throughput * self.first_hit_media(scene, &si, bsdf, st.medium, sampler, st.path_length);
                break;
            }
            // A specular vertex: the light it reflects towards the camera by a light sample
            // where the lobe is rough (MIS against the BSDF sample), then follow the sample.
            if bsdf.flags().has_smooth() {
                l += st.throughput * sample_light_mis_in(scene, &si, st.medium, bsdf, sampler);
            }
            let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d()) else {
                break;
            };
            if !st.follow(scene, &si, shape, &bs, CAMERA_RR_DEPTH, sampler) {
                break;
            }
        }
        l
    }

    /// The light leaving the first non-specular hit `si` (in or beside `medium`, reached in
    /// `depth` segments) towards the camera: NEE through media, the caustic map and the global
    /// map (module documentation).
    fn first_hit_media(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        medium: Option<u32>,
        sampler: &mut Sampler,
        depth: u32,
    ) -> Color {
        let limit = self.photon_depth_limit(depth);
        let mut lx = Color::BLACK;
        if !self.settings.direct_visualization {
            let n = self.settings.direct_samples.max(1);
            self.count(|c| c.light_samples += n as u64);
            let mut direct = Color::BLACK;
            for _ in 0..n {
                direct += next_event_in(scene, NeeOrigin::Surface(si), medium, LightStrategy::Native, sampler, |ls| {
                    let f = bsdf.eval(TransportMode::Radiance, si, ls.wi);
                    if f.is_black() {
                        return Color::BLACK;
                    }
                    f * ls.radiance / ls.pdf()
                });
            }
            lx += direct / n as f32;
        }
        lx += self.estimate(&self.caustic, self.caustic_r2, si, bsdf, limit);
        lx += self.estimate(&self.global, self.global_r2, si, bsdf, limit);
        lx
    }
}
