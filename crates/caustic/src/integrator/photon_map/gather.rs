//! The photon mapper's direct light at a point (next-event estimation) and its final-gather
//! rays through specular chains with the near-hit rule (module documentation of [`super`]).

use super::PhotonMapper;
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Color, Sampler};
use crate::photon::tracer::is_specular;
use crate::scene::Scene;
use crate::transport::{
    next_event, walk, LightStrategy, MisConsts, Roulette, SegmentEnding, SubpathState, SurfaceVertex, Vertex, Visit,
    WalkSettings,
};

/// Longest specular chain followed by a gather ray before it gives up.
const MAX_GATHER_CHAIN: u32 = 32;

/// Near gather hits evaluated one bounce further, at most, per gather ray.
const NEAR_HIT_BOUNCES: u32 = 1;

impl PhotonMapper {
    /// Direct light at `si` by next-event estimation, averaged over `samples` light samples.
    pub(super) fn direct(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        sampler: &mut Sampler,
        samples: u32,
    ) -> Color {
        let n = samples.max(1);
        let mut sum = Color::BLACK;
        for _ in 0..n {
            // No MIS: gather rays that reach an emitter add nothing (module documentation).
            let c = next_event(scene, si, LightStrategy::Native, sampler, |ls| {
                let f = bsdf.eval(TransportMode::Radiance, si, ls.wi);
                if f.is_black() {
                    return Color::BLACK;
                }
                f * ls.radiance / ls.pdf()
            });
            if !c.is_black() {
                sum += c;
            }
        }
        sum / n as f32
    }

    /// Follows a BSDF-sampled gather ray through specular surfaces to the next non-specular
    /// surface and returns the global map's estimate there (times the chain's throughput).
    /// `delta_start`: the ray left x through a delta lobe (e.g. plastic's coating), which NEE
    /// cannot sample, so emitters it reaches through specular surfaces do count. `pdf`: the
    /// solid-angle density the ray's direction was sampled with (infinite for a delta lobe),
    /// for the near-hit rule.
    pub(super) fn gather(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        delta_start: bool,
        pdf: f32,
        depth: u32,
    ) -> Color {
        self.gather_hit(scene, ray, sampler, delta_start, pdf, depth).0
    }

    /// [`PhotonMapper::gather`], also returning the distance to the ray's first hit
    /// (infinite when it escapes), which the irradiance cache needs for R_i. A non-specular
    /// hit y with p(ω)·π r² > ‖y − x‖² is evaluated one bounce further (module documentation).
    pub(super) fn gather_hit(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        delta_start: bool,
        pdf: f32,
        depth: u32,
    ) -> (Color, f32) {
        // `depth`: camera segments up to the surface this ray hits; a vertex k segments
        // further is at depth + k. The chain ends when a vertex would lie beyond `max_depth`
        // or after MAX_GATHER_CHAIN hits (checked at the vertex, which the walk has already
        // intersected, so that every chain consumes the random numbers it always did).
        let first_depth = depth;
        let max_depth = self.max_depth();
        if first_depth > max_depth {
            return (Color::BLACK, f32::INFINITY);
        }
        let beyond = |st: &SubpathState| {
            let k = st.path_length - 1;
            k >= MAX_GATHER_CHAIN || first_depth.saturating_add(k) > max_depth
        };
        // Emitters count when the ray left x (or the last near hit) through a delta lobe.
        let mut delta_start = delta_start;
        let mut near_area = pdf * self.near_area;
        // The previous vertex was a near hit: the lobe the walk sampled there decides the two.
        let mut after_near = false;
        let after_near_update = |st: &SubpathState, delta_start: &mut bool, near_area: &mut f32| {
            *delta_start = st.last_delta;
            *near_area = if st.last_delta { f32::INFINITY } else { st.last_pdf * self.near_area };
        };
        // Light gathered at near hits on the way.
        let mut near = Color::BLACK;
        let mut near_bounces = NEAR_HIT_BOUNCES;
        let mut origin = ray.o;
        let mut first = f32::INFINITY;
        let mut result = None;
        let mut escaped = false;
        let settings = self.chain_walk(u32::MAX);
        let mut state = SubpathState { tmax: ray.tmax, ..SubpathState::new(ray.o, ray.d, Color::WHITE) };
        walk(
            scene,
            &settings,
            &MisConsts::NONE,
            &mut state,
            sampler,
            |seg, _| escaped |= seg.ending == SegmentEnding::Escaped,
            |v, st, sampler| {
                // This estimator refuses scenes with media (`job::registry::check_media`).
                let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
                if beyond(st) {
                    return Visit::Stop;
                }
                if after_near {
                    after_near_update(st, &mut delta_start, &mut near_area);
                    after_near = false;
                }
                let depth = first_depth + (st.path_length - 1);
                if st.path_length == 1 {
                    first = si.t;
                }
                let throughput = st.throughput;
                let emitted = match scene.shapes[si.shape as usize].light {
                    Some(light) if delta_start => {
                        throughput * scene.lights[light as usize].radiance_area(si.ng, si, -st.dir)
                    }
                    _ => Color::BLACK,
                };
                if !is_specular(bsdf, self.settings.specular_threshold) {
                    if near_bounces > 0 && (si.p - origin).length_squared() < near_area {
                        // Jensen 2001, ch. 9: one more bounce instead of the blurry estimate.
                        near_bounces -= 1;
                        near += emitted;
                        if depth >= max_depth {
                            return Visit::Stop;
                        }
                        near += throughput * self.direct(scene, si, bsdf, sampler, 1);
                        let limit = self.photon_depth_limit(depth);
                        near += throughput * self.caustic_estimate(si, bsdf, limit);
                        // The walk samples the BSDF (no sample: the chain ends with `near`).
                        after_near = true;
                        origin = si.p;
                        return Visit::Continue;
                    }
                    let limit = self.photon_depth_limit(depth);
                    let estimate = self.gather_estimate(si, bsdf, limit);
                    result = Some(near + emitted + throughput * estimate);
                    return Visit::Stop;
                }
                if !emitted.is_black() {
                    result = Some(near + emitted);
                    return Visit::Stop;
                }
                Visit::Continue
            },
        );
        if let Some(l) = result {
            return (l, first);
        }
        if escaped && !beyond(&state) {
            if after_near {
                after_near_update(&state, &mut delta_start, &mut near_area);
            }
            if delta_start {
                let le: Color =
                    scene.infinite_lights.iter().map(|&i| scene.lights[i as usize].radiance_infinite(state.dir)).sum();
                return (near + state.throughput * le, first);
            }
        }
        (near, first)
    }

    /// Walk settings of the photon mapper's camera paths and gather rays: radiance transport,
    /// no MIS quantities, the caller's callback ends the path; roulette (without η²) after
    /// `rr_depth` segments.
    pub(super) fn chain_walk(&self, rr_depth: u32) -> WalkSettings {
        WalkSettings {
            roulette: Roulette::Plain,
            ..WalkSettings::new(TransportMode::Radiance, u32::MAX, rr_depth, false)
        }
    }
}
