//! The one table of estimators: every name `--integrator`, `<integrator type=…>` and Python's
//! `integrator=` accept, each with its parameter parser (which lives beside its estimator).
//! Adding an estimator is one row here, a settings struct with `from_params`, and its
//! renderer.

use crate::integrator::{BidirMode, BidirSettings, IntegratorSettings, PathSettings, PhotonMapSettings};
use crate::progressive::{ProgressiveMethod, ProgressiveSettings};
use crate::scene::params::{Origin, ParamSet, PluginSpec};
use crate::scene::SceneError;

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
        name: "photonmapper",
        summary: "Jensen's photon mapping: global and caustic maps, final gathering, irradiance cache",
        parse: |p| PhotonMapSettings::from_params(p).map(IntegratorSettings::PhotonMap),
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
