//! The one table of estimators: every name `--integrator`, `<integrator type=…>` and Python's
//! `integrator=` accept, each with its parameter parser (which lives beside its estimator),
//! and [`build`], the one place that turns settings into a renderer of passes
//! ([`crate::estimator::Estimator`]) for the driver. Adding an estimator is one row here, a
//! settings struct with `from_params`, an `Estimator` implementation and its arm in
//! [`build`].

use crate::estimator::{
    BidirEstimator, Estimator, PixelEstimator, PpbEstimator, ProgressiveEstimator, RoundsEstimator,
};
use crate::integrator::photon_map::Preprocess;
use crate::integrator::ppb::{PpbRenderer, PpbSettings};
use crate::integrator::vcm::BidirRenderer;
use crate::integrator::{
    AovIntegrator, AovSettings, BidirMode, BidirSettings, DirectIntegrator, DirectSettings, Integrator,
    IntegratorSettings, MomentIntegrator, MomentSettings, PathIntegrator, PathSettings, PhotonMapSettings,
    PhotonMapper,
};
use crate::math::{SamplePattern, SamplerKind, SamplerSpec};
use crate::progressive::{ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
use crate::scene::params::{Origin, ParamSet, PluginSpec};
use crate::scene::{Scene, SceneError};

/// One estimator: its name, what it is, and how its settings are read.
pub struct Entry {
    pub name: &'static str,
    pub summary: &'static str,
    parse: fn(&ParamSet) -> Result<IntegratorSettings, SceneError>,
}

macro_rules! bidir {
    ($mode:expr, $reads_mode:expr) => {
        |p: &ParamSet| BidirSettings::from_params(p, $mode, $reads_mode).map(IntegratorSettings::Bidir)
    };
}
macro_rules! progressive {
    ($method:expr) => {
        |p: &ParamSet| ProgressiveSettings::from_params(p, $method).map(IntegratorSettings::Progressive)
    };
}

/// Every estimator, in the order `--help` and errors list them.
pub const REGISTRY: &[Entry] = &[
    Entry {
        name: "path",
        summary: "path tracing with next-event estimation and MIS",
        parse: |p| PathSettings::from_params(p).map(IntegratorSettings::Path),
    },
    Entry {
        name: "volpath",
        summary: "volumetric path tracing: participating media, NEE through media, MIS (Mitsuba's volpath)",
        parse: |p| {
            PathSettings::from_params(p).map(|s| IntegratorSettings::Path(PathSettings { volumetric: true, ..s }))
        },
    },
    Entry {
        name: "volpathmis",
        summary: "accepted as volpath, with a warning (no separate spectral-MIS estimator)",
        parse: |p| {
            PathSettings::from_params(p).map(|s| IntegratorSettings::Path(PathSettings { volumetric: true, ..s }))
        },
    },
    Entry {
        name: "photonmapper",
        summary: "Jensen's photon mapping: global and caustic maps, final gathering, irradiance cache",
        parse: |p| PhotonMapSettings::from_params(p).map(IntegratorSettings::PhotonMap),
    },
    Entry {
        name: "direct",
        summary: "direct illumination: emitter and BSDF samples combined by MIS (Mitsuba's direct)",
        parse: |p| DirectSettings::from_params(p).map(IntegratorSettings::Direct),
    },
    Entry {
        name: "moment",
        summary: "nested per-pixel integrators with the mean and second moment of their samples as extra channels",
        parse: |p| MomentSettings::from_params(p, &settings).map(IntegratorSettings::Moment),
    },
    Entry {
        name: "aov",
        summary: "arbitrary output variables (depth, position, normals, uv, ...) as extra channels",
        parse: |p| AovSettings::from_params(p, &settings).map(IntegratorSettings::Aov),
    },
    Entry {
        name: "ppm",
        summary: "progressive photon mapping (fixed hit points)",
        parse: progressive!(ProgressiveMethod::Ppm),
    },
    Entry {
        name: "sppm",
        summary: "stochastic progressive photon mapping",
        parse: progressive!(ProgressiveMethod::Sppm),
    },
    Entry {
        name: "pppm",
        summary: "probabilistic progressive photon mapping (independent passes)",
        parse: progressive!(ProgressiveMethod::Pppm),
    },
    Entry {
        name: "ppb",
        summary: "progressive photon beams: beam × beam estimates in homogeneous media, photons and NEE on surfaces",
        parse: |p| PpbSettings::from_params(p).map(IntegratorSettings::Ppb),
    },
    Entry {
        name: "lighttracer",
        summary: "light tracing (particle tracing to the camera)",
        parse: bidir!(BidirMode::LightTrace, false),
    },
    Entry { name: "ptracer", summary: "Mitsuba's name of lighttracer", parse: bidir!(BidirMode::LightTrace, false) },
    Entry { name: "bdpt", summary: "bidirectional path tracing", parse: bidir!(BidirMode::Bdpt, false) },
    Entry {
        name: "vcm",
        summary: "vertex connection and merging (parameter mode: vcm, bpm or ppm)",
        parse: bidir!(BidirMode::Vcm, true),
    },
    Entry {
        name: "bpm",
        summary: "bidirectional photon mapping (vcm, mode bpm)",
        parse: bidir!(BidirMode::Bpm, false),
    },
    Entry {
        name: "vcm:bpm",
        summary: "bidirectional photon mapping (vcm, mode bpm)",
        parse: bidir!(BidirMode::Bpm, false),
    },
    Entry {
        name: "vcm:ppm",
        summary: "progressive photon mapping on vcm's merging",
        parse: bidir!(BidirMode::Ppm, false),
    },
];

/// The entry called `name`.
pub fn lookup(name: &str) -> Option<&'static Entry> {
    REGISTRY.iter().find(|e| e.name == name)
}

/// Every estimator name, comma-separated (for messages and `--help`).
pub fn names() -> String {
    REGISTRY.iter().map(|e| e.name).collect::<Vec<_>>().join(", ")
}

/// Every estimator name.
pub fn name_list() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.name).collect()
}

/// Builds an estimator's settings from its type and parameters: an unknown type, a bad value
/// or a parameter nobody read is an error at the place it was written (file:line, `-P`, the
/// keyword).
pub fn settings(spec: &PluginSpec) -> Result<IntegratorSettings, SceneError> {
    let entry = lookup(&spec.ty)
        .ok_or_else(|| spec.params.error(format!("unknown integrator type '{}' (supported: {})", spec.ty, names())))?;
    let params = spec.params.fresh();
    let s = (entry.parse)(&params)?;
    params.finish()?;
    Ok(s)
}

/// An estimator's default settings.
pub fn defaults(name: &str) -> Result<IntegratorSettings, SceneError> {
    let what = format!("integrator '{name}'");
    settings(&PluginSpec { ty: name.to_string(), params: ParamSet::new(what.clone(), Origin::Other(what)) })
}

/// Ok when the settings' estimator renders independent passes; otherwise why not.
pub fn check_pass_independent(settings: &IntegratorSettings) -> Result<(), String> {
    match settings {
        IntegratorSettings::Progressive(p) if p.method != ProgressiveMethod::Pppm => Err(format!(
            "integrator '{}' is not pass-independent (each pass updates the per-pixel statistics of the \
             previous one); use 'pppm', the probabilistic form whose passes are independent",
            p.method.name()
        )),
        _ => Ok(()),
    }
}

/// The checks building the estimator would make, without its preprocess (a caller probing a
/// job learns of unsupported lights or cameras here).
pub fn check(scene: &Scene, settings: &IntegratorSettings) -> Result<(), String> {
    check_media(scene, settings)?;
    if let IntegratorSettings::Bidir(b) = settings {
        BidirRenderer::new(scene, b.clone())?;
    }
    Ok(())
}

/// Ok when the estimator of `settings` renders the scene's participating media (or the scene
/// has none): `path`/`volpath`, `photonmapper` (volume photon map), the light tracer
/// (`lighttracer`/`ptracer`), `ppb` (homogeneous media), `sppm`/`pppm` (volume photons,
/// `progressive::volume`), and `moment`/`aov` nesting only those. The others refuse,
/// naming themselves, rather than render the media as vacuum: media in BDPT and VCM come with
/// UPBP, and Mitsuba 3's `direct` ignores media.
pub fn check_media(scene: &Scene, settings: &IntegratorSettings) -> Result<(), String> {
    if !scene.has_media() {
        return Ok(());
    }
    // Volume photons record their medium in 16 bits (`photon::record::MAX_MEDIUM_TAG`).
    let tags = crate::photon::record::MAX_MEDIUM_TAG as usize + 1;
    if matches!(settings, IntegratorSettings::PhotonMap(_) | IntegratorSettings::Progressive(_))
        && scene.media.len() > tags
    {
        return Err(format!(
            "integrator '{}' tags each volume photon with its medium in 16 bits; the scene has {} media (at most {tags})",
            settings.name(),
            scene.media.len()
        ));
    }
    match settings {
        IntegratorSettings::PhotonMap(p) if p.caustic_kernel == crate::integrator::photon_map::CausticKernel::Differential => {
            Err("integrator 'photonmapper' with caustic_kernel = differential does not support participating media yet \
                 (photon differentials are not traced through media); use caustic_kernel = knn"
                .into())
        }
        IntegratorSettings::Path(_) | IntegratorSettings::PhotonMap(_) => Ok(()),
        IntegratorSettings::Bidir(b) if b.mode == BidirMode::LightTrace => Ok(()),
        IntegratorSettings::Ppb(p) => crate::integrator::ppb::check_scene(scene, p),
        // sppm/pppm: the progressive point estimate in media (`progressive::volume`).
        IntegratorSettings::Progressive(p) if p.method != ProgressiveMethod::Ppm => {
            if p.estimate == crate::progressive::PhotonEstimate::Splat {
                Err(format!(
                    "integrator '{}' with estimate = splat does not support participating media yet (its volume photons are gathered); use estimate = gather",
                    p.method.name()
                ))
            } else if p.kernel == crate::progressive::PhotonKernel::Differential {
                Err(format!(
                    "integrator '{}' with kernel = differential does not support participating media yet (photon differentials are not traced through media); use kernel = constant",
                    p.method.name()
                ))
            } else {
                Ok(())
            }
        }
        IntegratorSettings::Moment(m) => m.nested.iter().try_for_each(|(_, s)| check_media(scene, s)),
        IntegratorSettings::Aov(a) => a.nested.iter().try_for_each(|(_, s)| check_media(scene, s)),
        other => {
            let names: Vec<&str> = scene.media.iter().map(|m| m.name.as_str()).collect();
            Err(format!(
                "integrator '{}' does not support participating media, and the scene has {} ({}); render it with 'volpath'",
                other.name(),
                if names.len() == 1 { "a medium".to_string() } else { format!("{} media", names.len()) },
                names.join(", ")
            ))
        }
    }
}

/// Warnings about the integrator a scene asks for: `volpathmis` is rendered as `volpath`;
/// `path` on a scene with media is rendered as `volpath` (Mitsuba 3's `path` ignores media).
pub fn integrator_warnings(scene: &Scene, requested: &str, settings: &IntegratorSettings) -> Vec<String> {
    let mut w = Vec::new();
    if requested == "volpathmis" {
        w.push(
            "integrator 'volpathmis' is rendered by 'volpath' (caustic has no separate spectral-MIS volumetric path tracer; its homogeneous media already average the free-flight density over channels); benchmarks report it as volpath".to_string(),
        );
    }
    let path_on_media = |s: &IntegratorSettings| matches!(s, IntegratorSettings::Path(p) if !p.volumetric);
    let nested_path = match settings {
        IntegratorSettings::Moment(m) => m.nested.iter().any(|(_, s)| path_on_media(s)),
        IntegratorSettings::Aov(a) => a.nested.iter().any(|(_, s)| path_on_media(s)),
        s => path_on_media(s),
    };
    if scene.has_media() && nested_path {
        w.push(format!(
            "integrator 'path' ignores participating media in Mitsuba 3; this scene has {} media, so caustic renders them with 'volpath' (null boundaries then count no bounce); ask for 'volpath' to silence this",
            scene.media.len()
        ));
    }
    w
}

/// Builds the estimator of `settings` for passes `first`, `first + 1`, … — running its
/// preprocess (the photon mapper's maps and irradiance cache, keyed on `map_seed`, under
/// `pre`'s stop flag, progress and budget) — with sampling streams keyed on `seed`. The one
/// place that turns settings into a renderer: the driver ([`crate::render::run`]) renders
/// whatever this returns. Errors say what the scene lacks (e.g. an emitter kind the
/// bidirectional family does not take) or that ppm/sppm cannot start past pass 0. `pattern`
/// is the sampler of the per-pixel estimators' camera samples (the others sample
/// independently: [`sampler_warning`]).
pub fn build<'a>(
    scene: &'a Scene,
    settings: &IntegratorSettings,
    pattern: SamplePattern,
    map_seed: u64,
    seed: u64,
    first: u32,
    pre: &Preprocess,
) -> Result<Box<dyn Estimator + 'a>, String> {
    check_media(scene, settings)?;
    Ok(match settings {
        // A time budget renders in rounds of independent maps (`estimator::RoundsEstimator`).
        IntegratorSettings::PhotonMap(s) if pre.render_budget.is_some() => {
            let budget = pre.render_budget.unwrap_or_default();
            Box::new(RoundsEstimator::new(scene, s.clone(), pattern, map_seed, seed, first, pre, budget))
        }
        IntegratorSettings::Path(_)
        | IntegratorSettings::PhotonMap(_)
        | IntegratorSettings::Direct(_)
        | IntegratorSettings::Moment(_)
        | IntegratorSettings::Aov(_) => Box::new(
            PixelEstimator::new(scene, Box::new(build_pixel(scene, settings, map_seed, pre)?), seed, first)
                .with_pattern(pattern),
        ),
        IntegratorSettings::Bidir(b) => {
            Box::new(BidirEstimator::new(BidirRenderer::new(scene, b.clone())?, seed, first))
        }
        IntegratorSettings::Ppb(p) => Box::new(PpbEstimator::new(PpbRenderer::new(scene, p.clone())?, seed, first)),
        IntegratorSettings::Progressive(p) => {
            let r = if first == 0 {
                ProgressiveRenderer::new(scene, p.clone(), seed)
            } else {
                ProgressiveRenderer::pppm_starting_at(scene, p.clone(), seed, first)?
            };
            Box::new(ProgressiveEstimator::new(r, first))
        }
    })
}

/// The warning for a scene whose `<sampler>` is not `independent` rendered by an estimator
/// that does not draw its samples from it (the bidirectional and progressive families trace
/// light paths and iterations whose dimensions follow no per-pixel pattern): they sample
/// independently, and say so rather than silently.
pub fn sampler_warning(settings: &IntegratorSettings, sampler: SamplerSpec) -> Option<String> {
    let pixel = matches!(settings, IntegratorSettings::Path(_) | IntegratorSettings::PhotonMap(_));
    (sampler.kind != SamplerKind::Independent && !pixel).then(|| {
        format!(
            "sampler '{}' drives the camera samples of 'path' and 'photonmapper' only; integrator '{}' samples independently",
            sampler.kind.name(),
            settings.name()
        )
    })
}

/// A per-pixel integrator (`path`, `photonmapper`) with its preprocess run to completion and
/// `seed` for the photon mapper's maps, for callers that evaluate radiance along their own
/// rays (tests, tools); the other families are not per-pixel (an error saying so).
pub fn pixel_integrator(scene: &Scene, settings: &IntegratorSettings, seed: u64) -> Result<Integrator, String> {
    build_pixel(scene, settings, seed, &Preprocess::default())
}

/// A per-pixel integrator with its preprocess (the photon mapper's maps from `map_seed`),
/// `moment`'s and `aov`'s nested ones built the same way.
fn build_pixel(
    scene: &Scene,
    settings: &IntegratorSettings,
    map_seed: u64,
    pre: &Preprocess,
) -> Result<Integrator, String> {
    let nested = |list: &[(String, IntegratorSettings)]| -> Result<Vec<(String, Integrator)>, String> {
        list.iter().map(|(name, s)| Ok((name.clone(), build_pixel(scene, s, map_seed, pre)?))).collect()
    };
    Ok(match settings {
        IntegratorSettings::Path(s) => Integrator::Path(PathIntegrator::new(s.clone())),
        IntegratorSettings::PhotonMap(s) => {
            Integrator::PhotonMap(Box::new(PhotonMapper::build_with(scene, s.clone(), map_seed, pre)))
        }
        IntegratorSettings::Direct(s) => Integrator::Direct(DirectIntegrator::new(s.clone())),
        IntegratorSettings::Moment(m) => Integrator::Moment(Box::new(MomentIntegrator::new(nested(&m.nested)?))),
        IntegratorSettings::Aov(a) => Integrator::Aov(Box::new(AovIntegrator::new(a.aovs.clone(), nested(&a.nested)?))),
        other => return Err(format!("integrator '{}' is not a per-pixel integrator", other.name())),
    })
}
