//! The progressive point estimate in media for `sppm` and `pppm` (issue 17, estimator 4): the
//! eye side of a pass in a scene with participating media, and the pass's volume photons.
//!
//! **Eye side.** The camera path follows null boundaries (no vertex, no depth, as Mitsuba 3's
//! volpath) and specular surfaces to its first non-specular surface x, the visible point,
//! with the transmittance of every medium segment in its throughput β (closed form, or ratio
//! tracking in heterogeneous media) — the camera path of `photonmapper` in media
//! ([`crate::integrator::photon_map`], `photon_map/volume.rs`). It adds
//! * the emission it meets (MIS-weighted against the light samples of rough specular
//!   vertices, as there), direct light at x by a light sample through media (the pass's
//!   photons hold no direct light: [`crate::photon::tracer::trace_photon_pass_with_volume`]);
//! * along every camera segment in a medium, [0, t_s) with t_s the next surface:
//!   - single scattering by ray marching with a light sample at every step
//!     ([`crate::integrator::photon_map::march`], step = scene radius / 64, one jittered
//!     offset: an unbiased stratified estimate of ∫ T σ_s L_ss dt);
//!   - multiple scattering from the pass's **volume photons** (every medium collision of a
//!     photon path but its first vertex after emission, flux Φ_p divided by the pass's paths)
//!     by the **beam radiance estimate with one fixed radius per pass** (Jarosz, Zwicker &
//!     Jensen 2008, eq. 12, with the constant kernel): Σ T(0, t_p) p(ω, ω_p) Φ_p / (π r_i²)
//!     over the photons whose perpendicular distance to the segment is below r_i and whose
//!     foot t_p lies on [0, t_s). It is the 3D estimate Σ p Φ_p / (4/3 π r³) integrated
//!     along the ray; a point–beam estimate, so its kernel is 2D.
//!
//! **Radius schedule.** The point–beam kernel has dimension d = 2, the surface estimate's:
//! r_i² = r_1² · Π_{j<i} (j + α)/(j + 1) ≈ r_1² · i^(α−1), i.e. r_i = r_1 · i^((α−1)/d) with
//! d = 2 (Knaus & Zwicker 2011, eq. 15; the schedules of Jarosz et al. 2011 and SmallUPBP),
//! the global sequence of pppm, whose pass i is then an independent photon-map render at
//! radius r_i and whose average converges to the volpath result. r_1 is the surface's
//! `initial_radius` (automatic: 5 · scene radius / max(width, height)). sppm keeps
//! Hachisuka's per-pixel statistics for the surface part; its volume part is this
//! probabilistic estimate too (a camera ray is no point that could carry N and R), added to the
//! pass's direct light, so that L = (Σ_i ld_i + volume_i)/passes + τ/(passes · π R²). Both
//! therefore checkpoint and resume unchanged, and pppm's passes stay independent (rendered
//! apart and merged, [`crate::passes`]). ppm (fixed hit points) refuses media.
//!
//! Only the photons of the segment's medium are gathered (each volume photon records its
//! medium, [`Photon::in_medium`]), with that medium's phase function: photons of a dense
//! medium beside thin fog would otherwise add their density to the fog's estimate near the
//! boundary (`tests/volume_medium_tags.rs`). Depth: a camera segment reached in d
//! segments counts volume photons of at most `max_depth` − d segments and single scattering
//! only where d < `max_depth`; footprint radii (`footprint_scale`) are not carried through
//! media (the visible point takes the global radius).
//!
//! **Memory.** A volume photon is the 24-byte [`Photon`]; a pass adds its sphere box (24 B),
//! the BVH's index (4 B) and nodes (32 B per ≤ 4 photons): ≈ 60 B per volume photon, buffers
//! reused from pass to pass.

use super::engine::{EyeHit, EyeSettings, VisiblePoint, EYE_RR_DEPTH};
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::{Aabb, Ray};
use crate::math::{Color, Sampler};
use crate::medium::Medium;
use crate::photon::tracer::{is_specular, MAX_BOUNCES};
use crate::photon::Photon;
use crate::scene::Scene;
use crate::spatial::beams::{point_on_segment, sphere_bounds, BoundsBvh};
use crate::transport::march::{exit_distance, march};
use crate::transport::{
    area_emission_mis, escaped_emission_mis, next_event_in, sample_light_mis_in, LightStrategy, NeeOrigin, SubpathState,
};
use glam::Vec3;

/// Most surfaces (null boundaries and specular vertices) a camera path crosses.
const MAX_CROSSINGS: u32 = 1024;

/// One pass's volume photons, their radius and the BVH over their spheres; the buffers are
/// kept from pass to pass.
#[derive(Debug, Default)]
pub struct VolumePass {
    /// Filled by the photon pass (fluxes already divided by the pass's paths).
    pub(super) photons: Vec<Photon>,
    bounds: Vec<Aabb>,
    bvh: BoundsBvh,
    radius: f32,
}

impl VolumePass {
    /// Builds the BVH over the photons' spheres of radius `radius` (this pass's r_i).
    pub(super) fn build(&mut self, radius: f32) {
        self.radius = radius;
        self.bounds.clear();
        self.bounds.extend(self.photons.iter().map(|p| sphere_bounds(p.position, radius)));
        self.bvh.rebuild(&self.bounds);
    }

    /// Heap bytes held (capacity).
    pub fn memory_bytes(&self) -> usize {
        self.photons.capacity() * std::mem::size_of::<Photon>()
            + self.bounds.capacity() * std::mem::size_of::<Aabb>()
            + self.bvh.memory_bytes()
    }

    /// Volume photons of the last pass.
    pub fn len(&self) -> usize {
        self.photons.len()
    }

    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// The fixed-radius beam radiance estimate along `o + t d`, t ∈ [0, t_end), in medium `m`
    /// (`medium`), over its photons of at most `limit` segments (module documentation).
    #[allow(clippy::too_many_arguments)]
    fn estimate(
        &self,
        m: u32,
        medium: &Medium,
        o: Vec3,
        d: Vec3,
        t_end: f32,
        limit: u32,
        sampler: &mut Sampler,
    ) -> Color {
        if self.bvh.is_empty() || limit < 2 || !(self.radius > 0.0) {
            return Color::BLACK;
        }
        let r = self.radius;
        // Jarosz et al. 2008, eq. 12, constant 2D kernel 1/(π r²).
        let norm = std::f32::consts::FRAC_1_PI / (r * r);
        let wi = -d;
        let mut sum = Color::BLACK;
        self.bvh.for_each_on_segment(o, d, t_end, |i| {
            let p = &self.photons[i as usize];
            if p.depth() > limit || p.medium() != m {
                return;
            }
            let Some(hit) = point_on_segment(p.position, r, o, d, t_end) else { return };
            let tr = medium.transmittance(o, d, hit.t, sampler);
            sum += tr * p.flux() * (norm * medium.phase.eval(wi, p.direction()));
        });
        sum
    }
}

/// What a camera path in a scene with media found: in `hit.emitted` the emission, single
/// scattering and direct light at the visible point (already times β), in the second value
/// the volume photons' estimate (only with `gather`), and the visible point.
pub(super) fn trace_eye(
    scene: &Scene,
    eye: &EyeSettings,
    ray: Ray,
    weight: f32,
    sampler: &mut Sampler,
    volume: &VolumePass,
    gather: bool,
) -> (EyeHit, Color) {
    let mut hit = EyeHit::default();
    let mut vol = Color::BLACK;
    let max_depth = eye.max_depth;
    if max_depth == 0 {
        return (hit, vol);
    }
    let hide = eye.hide_emitters;
    let primary =
        if hide && scene.camera_medium.is_none() { crate::transport::skip_area_emitters(scene, &ray) } else { ray };
    let mut st = SubpathState {
        tmax: primary.tmax,
        medium: scene.camera_medium,
        ..SubpathState::new(primary.o, primary.d, Color::splat(weight))
    };
    let step = scene.radius / 64.0;
    for _ in 0..MAX_CROSSINGS {
        let r = Ray::with_tmax(st.origin, st.dir, st.tmax);
        let isect = scene.intersect(&r);
        if let Some(m) = st.medium {
            let t_end = match &isect {
                Some(si) => si.t,
                None if st.tmax.is_finite() => st.tmax,
                None => exit_distance(scene, st.origin, st.dir),
            };
            let medium = &scene.media[m as usize];
            let depth = st.path_length;
            if t_end > 0.0 && t_end.is_finite() {
                if depth < max_depth {
                    hit.emitted += st.throughput
                        * march(scene, m, st.origin, st.dir, t_end, step, true, sampler, |_| Color::BLACK);
                }
                if gather {
                    let limit = max_depth.saturating_sub(depth);
                    vol += st.throughput * volume.estimate(m, medium, st.origin, st.dir, t_end, limit, sampler);
                }
            }
            let reach = if isect.is_some() || st.tmax.is_finite() { t_end } else { f32::INFINITY };
            st.throughput *= medium.transmittance(st.origin, st.dir, reach, sampler);
            if st.throughput.is_black() || !st.throughput.is_valid() {
                break;
            }
        }
        let Some(si) = isect else {
            if !(hide && st.path_length == 1) {
                hit.emitted += escaped_emission_mis(scene, &st);
            }
            break;
        };
        if !(hide && st.path_length == 1) {
            hit.emitted += area_emission_mis(scene, &si, &st);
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
        if st.path_length >= max_depth || st.path_length >= MAX_BOUNCES {
            break;
        }
        if !is_specular(bsdf, eye.specular_threshold) {
            // Direct light by a light sample through media; the photons hold the rest.
            let direct =
                next_event_in(scene, NeeOrigin::Surface(&si), st.medium, LightStrategy::Native, sampler, |ls| {
                    let f = bsdf.eval(TransportMode::Radiance, &si, ls.wi);
                    if f.is_black() {
                        return Color::BLACK;
                    }
                    f * ls.radiance / ls.pdf()
                });
            hit.emitted += st.throughput * direct;
            hit.point = Some(VisiblePoint { si, beta: st.throughput, depth: st.path_length, footprint: 0.0 });
            break;
        }
        // A specular vertex: the light it reflects by a light sample where the lobe is rough
        // (MIS against the BSDF sample), then follow the sample.
        if bsdf.flags().has_smooth() {
            hit.emitted += st.throughput * sample_light_mis_in(scene, &si, st.medium, bsdf, sampler);
        }
        let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d()) else {
            break;
        };
        if !st.follow(scene, &si, shape, &bs, EYE_RR_DEPTH, sampler) {
            break;
        }
    }
    (hit, vol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::{Homogeneous, MediumKind, PhaseFunction};

    /// A query segment gathers the photons of its own medium only: two photons at the same
    /// distance from the segment, one tagged with the query's medium, one with another.
    #[test]
    fn the_estimate_gathers_its_medium_only() {
        let medium = Medium {
            name: "clear".into(),
            phase: PhaseFunction::Isotropic,
            kind: MediumKind::Homogeneous(Homogeneous::new(Color::BLACK, Color::BLACK)),
            sample_emitters: true,
        };
        let mut pass = VolumePass::default();
        pass.photons.push(Photon::in_medium(Vec3::new(0.05, 0.0, 1.0), Vec3::Y, Color::WHITE, 2, 0));
        pass.photons.push(Photon::in_medium(Vec3::new(-0.05, 0.0, 2.0), Vec3::Y, Color::splat(3.0), 2, 1));
        pass.build(0.1);
        let mut s = Sampler::new(1, 2, 3, 4);
        let one = std::f32::consts::FRAC_1_PI / 0.01 / (4.0 * std::f32::consts::PI);
        for (m, flux) in [(0u32, 1.0f32), (1, 3.0), (2, 0.0)] {
            let e = pass.estimate(m, &medium, Vec3::ZERO, Vec3::Z, 4.0, u32::MAX, &mut s);
            assert!((e.r - flux * one).abs() <= 1e-4 * one, "medium {m}: {e:?}, expected {}", flux * one);
        }
    }
}
