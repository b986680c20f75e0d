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

impl MediumSample {
    /// A segment that crosses no extinction (vacuum, or outside a grid's bounds): it reaches
    /// `tmax` with weight 1 and densities 1.
    #[inline]
    pub fn passed(tmax: f32) -> MediumSample {
        MediumSample { t: tmax, scattered: false, weight: Color::WHITE, pdf_forward: 1.0, pdf_reverse: 1.0 }
    }
}

pub mod heterogeneous;
pub mod homogeneous;
pub mod majorant;
pub mod phase;
pub mod volume;

pub use heterogeneous::Heterogeneous;
pub use homogeneous::{ChannelPdf, ChannelSample, Homogeneous};
pub use phase::{PhaseFunction, PhaseSample};

use crate::math::Sampler;
use glam::Vec3;

/// A medium of the scene (`Scene::media`): its phase function and its density (closed set,
/// static dispatch: the heterogeneous medium is one more [`MediumKind`] variant and one more arm
/// in each method below).
#[derive(Clone, Debug)]
pub struct Medium {
    /// The `id` from the scene file, or a generated name (for messages).
    pub name: String,
    pub phase: PhaseFunction,
    pub kind: MediumKind,
    /// Next-event estimation at scattering vertices in this medium (Mitsuba 3's
    /// `sample_emitters`, default true).
    pub sample_emitters: bool,
}

#[derive(Clone, Debug)]
pub enum MediumKind {
    Homogeneous(Homogeneous),
    Heterogeneous(Heterogeneous),
}

impl Medium {
    /// Free-flight sampling along the ray `o + t·d`, `t ∈ [0, tmax)` (`d` a unit vector;
    /// `tmax` may be infinite): see [`MediumSample`].
    #[inline]
    pub fn sample_interaction(&self, o: Vec3, d: Vec3, tmax: f32, sampler: &mut Sampler) -> MediumSample {
        match &self.kind {
            MediumKind::Homogeneous(h) => h.sample_interaction(tmax, sampler),
            MediumKind::Heterogeneous(h) => h.sample_interaction(o, d, tmax, sampler),
        }
    }

    /// Free-flight sampling with the distance drawn by channel `channel`'s extinction, for
    /// spectral MIS over whole paths (`ChannelPdf::Path`; the walk keeps the channel per path
    /// and the ratios of the channels' path densities). `None` when the medium does not offer
    /// it: the walk then takes [`Medium::sample_interaction`]'s weight.
    #[inline]
    pub fn sample_interaction_channel(
        &self,
        _o: Vec3,
        _d: Vec3,
        tmax: f32,
        channel: usize,
        sampler: &mut Sampler,
    ) -> Option<ChannelSample> {
        match &self.kind {
            MediumKind::Homogeneous(h) if h.channel_pdf == ChannelPdf::Path => {
                Some(h.sample_channel(tmax, channel, sampler))
            }
            MediumKind::Homogeneous(_) | MediumKind::Heterogeneous(_) => None,
        }
    }

    /// Transmittance of the segment `o + t·d`, `t ∈ [0, tmax)` (closed form here; an unbiased
    /// estimate for heterogeneous media, which take samples).
    #[inline]
    pub fn transmittance(&self, o: Vec3, d: Vec3, tmax: f32, sampler: &mut Sampler) -> Color {
        match &self.kind {
            MediumKind::Homogeneous(h) => h.transmittance(tmax),
            MediumKind::Heterogeneous(h) => h.transmittance(o, d, tmax, sampler),
        }
    }

    /// True for media whose transmittance is exact and needs no samples.
    pub fn is_homogeneous(&self) -> bool {
        matches!(self.kind, MediumKind::Homogeneous(_))
    }
}
