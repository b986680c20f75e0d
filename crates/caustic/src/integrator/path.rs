//! `path` — unidirectional path tracing with next-event estimation and MIS (power heuristic) on
//! the shared random walk of [`crate::transport`] (the bidirectional methods use it too),
//! Russian roulette after `rr_depth`.
//!
//! | parameter        | type    | default | meaning |
//! |------------------|---------|---------|---------|
//! | max_depth        | integer | -1      | longest path in segments (-1: unbounded; 1: only emitters seen directly) |
//! | rr_depth         | integer | 5       | path depth at which Russian roulette starts |
//! | hide_emitters    | boolean | false   | camera rays pass through area emitters and do not see the environment (Mitsuba 3's `skip_area_emitters`) |
//! | max_sample_value | float   | 0 (off) | clamp each sample's largest channel (biased; off by default) |
//!
//! The same settings with `volumetric` set are `volpath` ([`super::volpath`]), which also
//! renders `path` on a scene with participating media (Mitsuba 3's `path` ignores media; we
//! warn and render them: `crate::job`).

use crate::bsdf::TransportMode;
use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::params::ParamSet;
use crate::scene::{Scene, SceneError};
use crate::transport::{
    area_emission_mis, escaped_emission_mis, sample_light_mis, walk, MisConsts, SegmentEnding, SubpathState,
    SurfaceVertex, Vertex, Visit, WalkSettings,
};

#[derive(Clone, Debug, PartialEq)]
pub struct PathSettings {
    pub max_depth: i32,
    pub rr_depth: i32,
    pub hide_emitters: bool,
    /// 0 disables clamping.
    pub max_sample_value: f32,
    /// `volpath`: participating media ([`super::volpath`]).
    pub volumetric: bool,
}

impl PathSettings {
    /// `path`'s parameters (the table above) from a parameter set (XML, `-P`, Python).
    pub fn from_params(p: &ParamSet) -> Result<PathSettings, SceneError> {
        let d = PathSettings::default();
        let max_sample_value = p.float("max_sample_value", d.max_sample_value)?;
        if !(max_sample_value >= 0.0) {
            return Err(p.error_at(
                "max_sample_value",
                format!("max_sample_value is {max_sample_value}; expected ≥ 0 (0 disables clamping)"),
            ));
        }
        Ok(PathSettings {
            max_depth: p.int_in("max_depth", d.max_depth as i64, -1, i32::MAX as i64)? as i32,
            rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
            hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
            max_sample_value,
            volumetric: false,
        })
    }
}

impl PathSettings {
    /// The registry name: `volpath` when volumetric, else `path`.
    pub fn name(&self) -> &'static str {
        if self.volumetric {
            "volpath"
        } else {
            "path"
        }
    }
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings { max_depth: -1, rr_depth: 5, hide_emitters: false, max_sample_value: 0.0, volumetric: false }
    }
}

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub settings: PathSettings,
}

impl PathIntegrator {
    pub fn new(settings: PathSettings) -> PathIntegrator {
        PathIntegrator { settings }
    }

    /// Radiance along `primary`: the shared random walk ([`crate::transport::walk`],
    /// radiance transport, no bidirectional MIS quantities) with emission found by the walk
    /// and next-event estimation at every vertex with a smooth lobe, combined by MIS.
    pub fn li(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        if self.settings.volumetric || scene.has_media() {
            return super::volpath::li(&self.settings, scene, primary, sampler);
        }
        let max_depth = if self.settings.max_depth < 0 { u32::MAX } else { self.settings.max_depth as u32 };
        if max_depth == 0 {
            return Color::BLACK;
        }
        let hide = self.settings.hide_emitters;
        let primary = &if hide { crate::transport::skip_area_emitters(scene, primary) } else { *primary };
        let walk_settings =
            WalkSettings::new(TransportMode::Radiance, max_depth, self.settings.rr_depth.max(1) as u32, false);
        let mut state = SubpathState { tmax: primary.tmax, ..SubpathState::new(primary.o, primary.d, Color::WHITE) };
        let mut l_env = Color::BLACK;
        let mut l = Color::BLACK;
        walk(
            scene,
            &walk_settings,
            &MisConsts::NONE,
            &mut state,
            sampler,
            |seg, st| {
                if seg.ending != SegmentEnding::Escaped {
                    return;
                }
                if st.path_length == 1 && hide {
                    return;
                }
                l_env += escaped_emission_mis(scene, st);
            },
            |v, st, sampler| {
                // Scenes with media take the volumetric estimator above.
                let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
                // Emission at the hit point, MIS-weighted against light sampling.
                if !(st.path_length == 1 && hide) {
                    l += area_emission_mis(scene, si, st);
                }
                if st.path_length >= max_depth {
                    return Visit::Stop;
                }
                // Next-event estimation.
                if bsdf.flags().has_smooth() {
                    l += st.throughput * sample_light_mis(scene, si, bsdf, sampler);
                }
                Visit::Continue
            },
        );
        clamp_sample(l + l_env, self.settings.max_sample_value)
    }
}

/// `max_sample_value`: the sample scaled so that its largest channel is at most `max` (0: off).
#[inline]
pub(super) fn clamp_sample(mut l: Color, max: f32) -> Color {
    if max > 0.0 {
        let m = l.max_component();
        if m > max {
            l *= max / m;
        }
    }
    l
}
