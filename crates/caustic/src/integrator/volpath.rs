//! `volpath` — volumetric path tracing (Mitsuba 3's `volpath`): the path tracer of
//! [`super::path`] on the medium-aware walk of [`crate::transport`], with free-flight sampling
//! in every medium a segment crosses, phase-function sampling at medium vertices, next-event
//! estimation from surfaces and medium vertices through media and index-matched boundaries,
//! and MIS (power heuristic) between emitter sampling and BSDF / phase sampling.
//!
//! | parameter        | type    | default | meaning |
//! |------------------|---------|---------|---------|
//! | max_depth        | integer | -1      | longest path in real scattering events + 1 (-1: unbounded; 1: only emitters seen directly) |
//! | rr_depth         | integer | 5       | Russian roulette once more than this many real scatterings happened |
//! | hide_emitters    | boolean | false   | emitters are not seen directly (through null boundaries neither) |
//! | max_sample_value | float   | 0 (off) | clamp each sample's largest channel (biased) |
//!
//! Depth as Mitsuba 3's volpath counts it: every real scattering (surface or medium) adds
//! one, crossing a `null` boundary adds none (nor may it end the path by Russian roulette);
//! emission is counted at depth < max_depth, next-event estimation happens at depth + 1 <
//! max_depth. `volpathmis` (Mitsuba's spectral-MIS variant) is accepted as an alias with a
//! warning: its spectral MIS is the channel-averaged free-flight density every homogeneous
//! medium here uses anyway (`medium::homogeneous`), but the emission MIS is volpath's.
//!
//! Differences from Mitsuba 3's volpath, none of which changes the expectation: shadow rays
//! take the closed-form transmittance (Mitsuba tracks it by delta tracking: a 0/1 estimate per
//! medium); the free-flight channel is chosen per segment, not once per path; the colour of
//! a segment's density is averaged over channels ([`crate::medium::ChannelPdf`]).

use super::path::{clamp_sample, PathSettings};
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::Ray;
use crate::math::{power_heuristic, Color, Sampler};
use crate::scene::Scene;
use crate::transport::{
    area_emission_mis, escaped_emission_mis, next_event_in, sample_light_mis_in, walk, LightStrategy, MediumVertex,
    MisConsts, NeeOrigin, Roulette, SegmentEnding, SubpathState, SurfaceVertex, Vertex, Visit, WalkSettings,
};

/// Radiance along the camera ray `primary` (module documentation).
pub fn li(settings: &PathSettings, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
    let max_depth = if settings.max_depth < 0 { u32::MAX } else { settings.max_depth as u32 };
    if max_depth == 0 {
        return Color::BLACK;
    }
    let hide = settings.hide_emitters;
    // Mitsuba 3 skips the area emitters of the first segment when it starts in vacuum.
    let primary = &if hide && scene.camera_medium.is_none() {
        crate::transport::skip_area_emitters(scene, primary)
    } else {
        *primary
    };
    let walk_settings = WalkSettings {
        mode: TransportMode::Radiance,
        max_scatter_length: max_depth,
        // Mitsuba's volpath rolls once depth > rr_depth (its path: depth ≥ rr_depth).
        rr_depth: (settings.rr_depth.max(1) as u32).saturating_add(1),
        mis: false,
        roulette: Roulette::Throughput,
        null_is_vertex: false,
    };
    let mut state = SubpathState {
        tmax: primary.tmax,
        medium: scene.camera_medium,
        ..SubpathState::new(primary.o, primary.d, Color::WHITE)
    };
    let mut l = Color::BLACK;
    let mut l_env = Color::BLACK;
    walk(
        scene,
        &walk_settings,
        &MisConsts::NONE,
        &mut state,
        sampler,
        |seg, st| {
            if seg.ending != SegmentEnding::Escaped || (st.path_length == 1 && hide) {
                return;
            }
            l_env += escaped_emission_mis(scene, st);
        },
        |v, st, sampler| match *v {
            Vertex::Surface(SurfaceVertex { si, bsdf }) => {
                if !(st.path_length == 1 && hide) {
                    l += area_emission_mis(scene, si, st);
                }
                if matches!(bsdf, Bsdf::Null(_)) {
                    // An index-matched boundary: crossed, whatever the depth.
                    return Visit::Continue;
                }
                if st.path_length >= max_depth {
                    // A thin dielectric's transmission or a mask's pass-through counts no depth
                    // (Mitsuba flags it `Null`): the walk crosses it and ends the path only if
                    // the sampled lobe scatters.
                    return if bsdf.null_transmission(si).is_some() { Visit::Continue } else { Visit::Stop };
                }
                if bsdf.flags().has_smooth() {
                    l += st.throughput * sample_light_mis_in(scene, si, st.medium, bsdf, sampler);
                }
                Visit::Continue
            }
            Vertex::Medium(MediumVertex { p, wi, medium_index, medium, phase }) => {
                if st.path_length >= max_depth {
                    return Visit::Stop;
                }
                if medium.sample_emitters {
                    l += st.throughput
                        * next_event_in(
                            scene,
                            NeeOrigin::Medium(p),
                            Some(medium_index),
                            LightStrategy::Native,
                            sampler,
                            |ls| {
                                let f = phase.eval(wi, ls.wi);
                                let pdf_light = ls.pdf();
                                let w =
                                    if ls.is_delta { 1.0 } else { power_heuristic(pdf_light, phase.pdf(wi, ls.wi)) };
                                ls.radiance * (f * w / pdf_light)
                            },
                        );
                }
                Visit::Continue
            }
        },
    );
    clamp_sample(l + l_env, settings.max_sample_value)
}
