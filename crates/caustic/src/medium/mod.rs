//! Participating media (issue 16): the media a ray travels through between surfaces, their
//! phase functions and the volumes that describe heterogeneous densities.
//!
//! The interface every estimator uses (through the transport layer's walk and visibility
//! query, never directly):
//! * [`Medium::sample_interaction`]: free-flight sampling along a ray segment `[0, tmax)`: either
//!   a real collision at `t < tmax` (a scattering vertex follows, with the phase function of the
//!   medium), or the segment reaches `tmax` (the surface, or escape with `tmax = ∞`). The sample
//!   carries the throughput factor of the segment (transmittance × σ_s / density at a collision,
//!   transmittance / probability when the surface is reached): the walk multiplies its
//!   throughput by it and needs nothing else. It also carries the distance-sampling densities
//!   the bidirectional MIS will take (`mis::DistanceDensity`).
//! * [`Medium::transmittance`]: the transmittance of a segment (closed form where the medium
//!   allows it, else ratio tracking against the majorant: unbiased, never zero inside a medium).
//!
//! Layout: `homogeneous.rs` (closed forms), `heterogeneous.rs` (delta and ratio tracking over a
//! majorant grid, `majorant.rs`), `volume.rs` (the `constvolume` and `gridvolume` textures of
//! Mitsuba 3, `.vol` files), `phase.rs` (isotropic and Henyey–Greenstein).

use crate::math::Color;

/// What free-flight sampling along a segment gave.
#[derive(Clone, Copy, Debug)]
pub struct MediumSample {
    /// Distance of the sampled real collision along the (unit-direction) ray; `tmax` when the
    /// segment reached its end without one.
    pub t: f32,
    /// Whether a real collision (scattering) happened before `tmax`. Absorption is folded into
    /// `weight` (as Mitsuba 3's volpath and pbrt do): there is no absorbed ending.
    pub scattered: bool,
    /// Factor for the path throughput: at a collision T(t)·σ_s(t) / p(t), at the end
    /// T(tmax) / P(no collision before tmax). Zero when the path dies (e.g. all channels
    /// absorbed).
    pub weight: Color,
    /// Forward distance-sampling density of the sample (p(t) at a collision, P(t ≥ tmax) at
    /// the end), a scalar for the MIS quantities; reverse density for the same segment walked
    /// the other way (p_rev at the segment start, same conventions).
    pub pdf_forward: f32,
    pub pdf_reverse: f32,
}

pub mod heterogeneous;
pub mod majorant;
pub mod volume;
