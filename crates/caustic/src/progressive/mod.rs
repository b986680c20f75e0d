//! Progressive photon mapping: PPM (Hachisuka, Ogaki & Jensen 2008), SPPM (Hachisuka & Jensen
//! 2009) and probabilistic PPM (Knaus & Zwicker 2011), all on one engine ([`engine`]).
//!
//! Every pass traces `photons_per_pass` fresh photon paths. What differs is the eye side and
//! the radius rule:
//! * **ppm** — one eye pass (at the first pass; rebuilt identically on resume) stores
//!   `ppm_samples` fixed hit points per pixel; photon passes update each hit point with
//!   N' = N + αM, R'² = R²·(N + αM)/(N + M), τ' = (τ + Φ)·R'²/R².
//! * **sppm** — a fresh distributed-ray-tracing eye pass every pass (anti-aliasing, glossy,
//!   depth of field), one visible point per pixel, the per-pixel statistics of PPM, direct
//!   light by NEE: L = Ld/passes + τ/(N_emitted·π·R²).
//! * **pppm** — every pass independent: a plain photon-map render (NEE + fixed-radius photon
//!   estimate) at the global radius r²_{i+1} = r²_i·(i + α)/(i + 1); passes are averaged.
//!
//! In scenes with media, sppm and pppm take the camera path through media and add the pass's
//! volume photons along it (the progressive point estimate in media, [`volume`]); ppm refuses
//! them.
//!
//! The photons of a pass are looked up around each visible point in a [`HashGrid`] in a fixed
//! order, so a pass — and a resumed render — is identical for any thread count; with
//! `estimate = splat` each photon is instead splatted into the visible points that cover it
//! ([`splat`]: the same photons per point and the same image up to float summation order). Photons are
//! stored at every non-specular hit except the first one from a light (direct light is NEE's),
//! and a photon counts only if the whole path (eye segments + photon segments) fits in
//! `max_depth`, as for the path tracer. Details and equations: [`engine`].
//!
//! | parameter (`<integrator type="sppm">`, `"ppm"`, `"pppm"`) | default | meaning |
//! |---|---|---|
//! | photons_per_pass (photonCount)  | 100 000 | photon paths emitted per pass (≥ 1) |
//! | initial_radius (initialRadius)  | 0       | initial lookup radius in world units (≥ 0); 0: automatic, 5 · scene radius / max(width, height) (Mitsuba 0.6's rule) |
//! | alpha                           | 2/3     | radius reduction α ∈ (0, 1) |
//! | max_depth (maxDepth)            | -1      | longest path in segments, eye and photon side together (-1: unbounded) |
//! | rr_depth (rrDepth)              | 5       | photon paths start Russian roulette at this depth (≥ 1) |
//! | passes (maxPasses)              | -1      | passes to render (-1: until the time budget / Ctrl-C; otherwise ≥ 1) |
//! | ppm_samples                     | 4       | fixed hit points per pixel, stratified (ppm only; 1 to 4096) |
//! | eye_samples                     | 0       | sppm/pppm: camera samples per pixel and pass for emission and direct light (the first one's visible point gathers the photons); 0: automatic, ⌈photons_per_pass / pixels⌉ in [1, 64] (one eye path per photon path) |
//! | specular_threshold (specularThreshold) | 0.1 | roughness below which a surface is specular; glass always is ([`crate::photon::tracer::is_specular`]) |
//! | hide_emitters                   | false   | camera rays pass through area emitters and do not see the environment (as Mitsuba 3's `path`) |
//! | estimate                        | gather  | how the photons reach the visible points: `gather` (each visible point looks up the photons within its radius in a grid over the photons) or `splat` (each photon adds itself to the visible points whose radius covers it, a grid over the visible points, [`splat`]); the same photons, radii and kernel, so the same image to float summation order |
//! | kernel                          | constant | `constant` (every photon within the radius, weight 1/(π r²)) or `differential`: the photons of caustic paths (LS+D) with photon differentials, each its own elliptical kernel over its footprint, shrinking with the pass schedule ([`engine`], "Photon differentials"); every other photon with the constant kernel. Not in scenes with media |
//! | differential_scale              | 4       | `differential`: factor on every footprint at the first pass (1: each photon's exact share of the light's rays) |
//! | differential_min_radius         | 0.0001  | `differential`: smallest footprint semi-axis at the first pass, relative to the scene's bounding-sphere radius |
//! | differential_max_radius         | 0.05    | `differential`: largest footprint semi-axis at the first pass, relative to the scene radius (a footprint that is not finite gets it) |
//! | footprint_scale                 | 0       | > 0: each visible point's initial radius is this many pixel footprints of its camera path (ray differentials through the specular chain, [`footprint`]), within [10⁻⁴, 0.05] × scene radius, shrinking with the pass schedule; 0: one global `initial_radius` |
//!
//! The scene loader rejects values outside these ranges (naming the parameter). Settings built
//! in code are used as given, except that the engine clamps α into (0, 1] (NaN: 2/3) and treats
//! a non-positive or non-finite `initial_radius` as automatic, so the state stays finite; α = 1
//! (no radius reduction) is allowed there for experiments.
//!
//! ppm keeps its eye samples for the whole render: its per-pixel error cannot fall below their
//! sampling error (e.g. a pixel where one of the `ppm_samples` rays sees a light's reflection
//! in glass); block averages and images without such details converge (tests/progressive.rs).

pub mod checkpoint;
pub mod engine;
mod eye_film;
pub mod footprint;
mod params;
pub mod splat;
pub mod volume;

pub use checkpoint::{CheckpointMeta, CHECKPOINT_VERSION};
pub use engine::{PassStats, ProgressiveRenderer, ProgressiveState};

/// Which member of the progressive family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressiveMethod {
    Ppm,
    Sppm,
    Pppm,
}

impl ProgressiveMethod {
    pub fn name(self) -> &'static str {
        match self {
            ProgressiveMethod::Ppm => "ppm",
            ProgressiveMethod::Sppm => "sppm",
            ProgressiveMethod::Pppm => "pppm",
        }
    }
}

/// How a pass's photons reach the visible points (`estimate`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhotonEstimate {
    /// Each visible point gathers the photons within its radius (a grid over photons).
    Gather,
    /// Each photon splats into the visible points whose radius covers it (a grid over visible
    /// points, [`splat`]).
    Splat,
}

impl PhotonEstimate {
    pub fn name(self) -> &'static str {
        match self {
            PhotonEstimate::Gather => "gather",
            PhotonEstimate::Splat => "splat",
        }
    }
}

/// The kernel the photons of a pass are estimated with at a visible point (`kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhotonKernel {
    /// Every photon within the visible point's radius, each weighted 1/(π r²) (the constant
    /// kernel of PPM, SPPM and PPPM).
    Constant,
    /// Photon differentials (Schjøth et al. 2007) for the caustic paths' photons (LS+D):
    /// each its own elliptical kernel over its footprint, scaled by the pass schedule
    /// ([`engine`], "Photon differentials"); every other photon with the constant kernel.
    Differential,
}

impl PhotonKernel {
    pub fn name(self) -> &'static str {
        match self {
            PhotonKernel::Constant => "constant",
            PhotonKernel::Differential => "differential",
        }
    }
}

/// Settings of the progressive integrators; the table in the module documentation is the one
/// place that lists them with their defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressiveSettings {
    pub method: ProgressiveMethod,
    pub photons_per_pass: usize,
    /// World units; 0 = automatic.
    pub initial_radius: f32,
    pub alpha: f32,
    pub max_depth: i32,
    pub rr_depth: i32,
    /// -1 = until the time budget.
    pub passes: i64,
    pub ppm_samples: u32,
    /// sppm/pppm camera samples per pixel and pass for emission and direct light (0: automatic).
    pub eye_samples: u32,
    pub specular_threshold: f32,
    /// Camera rays pass through area emitters and do not see the environment.
    pub hide_emitters: bool,
    /// Positive: per-visible-point initial radius = this × the camera path's pixel footprint
    /// ([`footprint`]); 0: the global `initial_radius`.
    pub footprint_scale: f32,
    /// Gather (default) or splat the photons ([`PhotonEstimate`]).
    pub estimate: PhotonEstimate,
    /// Constant (default) or photon differentials ([`PhotonKernel`]).
    pub kernel: PhotonKernel,
    /// `differential`: factor on every footprint at the first pass.
    pub differential_scale: f32,
    /// `differential`: bounds of the footprints' semi-axes at the first pass, relative to the
    /// scene radius.
    pub differential_min_radius: f32,
    pub differential_max_radius: f32,
}

impl ProgressiveSettings {
    pub fn new(method: ProgressiveMethod) -> ProgressiveSettings {
        ProgressiveSettings {
            method,
            photons_per_pass: 100_000,
            initial_radius: 0.0,
            alpha: 2.0 / 3.0,
            max_depth: -1,
            rr_depth: 5,
            passes: -1,
            ppm_samples: 4,
            eye_samples: 0,
            specular_threshold: 0.1,
            hide_emitters: false,
            footprint_scale: 0.0,
            estimate: PhotonEstimate::Gather,
            kernel: PhotonKernel::Constant,
            differential_scale: 4.0,
            differential_min_radius: 1e-4,
            differential_max_radius: 0.05,
        }
    }
}
