//! The one visibility query of every estimator: the transmittance of a segment between two
//! vertices (shadow rays of next-event estimation, connections of the bidirectional family,
//! light vertices connected to the camera).
//!
//! Today the world has only surfaces, so a segment is either clear ([`Color::WHITE`]) or blocked
//! ([`Color::BLACK`]), answered by the acceleration structure's any-hit query
//! ([`Scene::occluded_to`], [`Scene::occluded`]). With participating media the same calls
//! return the real transmittance T(x ↔ y): the segment is then traced surface to surface
//! through the media it crosses, index-matched boundaries are passed, an opaque surface still
//! blocks it, and each medium's part is estimated by ratio tracking (Novák, Selle, Jarosz
//! 2014, "Residual ratio tracking for estimating attenuation in participating media", §3):
//! T = Π (1 − σ_t(x_i)/σ̄) over the tentative collisions x_i of a majorant σ̄. Ratio tracking is
//! unbiased for any majorant and never returns zero inside a medium, which next-event
//! estimation and the MIS weights of the bidirectional family need. That version will also take
//! the medium the segment starts in and a sampler; the callers already multiply their
//! contribution by the returned colour (exact for WHITE) and skip black segments, so only this
//! file changes.
//!
//! Both ends are moved off their own surfaces towards each other ([`Scene::occluded_to`]): the
//! normals are the ends' geometric normals, zero for an end on no surface (a point or spot light,
//! the pinhole camera).

use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::scene::Scene;
use glam::Vec3;

/// One end of a segment: a point and the geometric normal of the surface it lies on (zero when
/// it lies on none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentEnd {
    pub p: Vec3,
    pub n: Vec3,
}

impl SegmentEnd {
    /// A surface vertex (its geometric normal).
    #[inline]
    pub fn surface(si: &SurfaceInteraction) -> SegmentEnd {
        SegmentEnd { p: si.p, n: si.ng }
    }

    /// A point on no surface (point and spot lights, the pinhole).
    #[inline]
    pub fn point(p: Vec3) -> SegmentEnd {
        SegmentEnd { p, n: Vec3::ZERO }
    }
}

/// Transmittance of the segment between `from` and `to`: WHITE when nothing blocks it, BLACK
/// when something does (module documentation: with media, the ratio-tracking estimate).
#[inline]
pub fn transmittance(scene: &Scene, from: SegmentEnd, to: SegmentEnd) -> Color {
    if scene.occluded_to(from.p, from.n, to.p, to.n) {
        Color::BLACK
    } else {
        Color::WHITE
    }
}

/// Transmittance from `from` along the unit direction `d` out of the scene (lights at
/// infinity).
#[inline]
pub fn transmittance_to_infinity(scene: &Scene, from: SegmentEnd, d: Vec3) -> Color {
    if scene.occluded(from.p, from.n, d, f32::INFINITY) {
        Color::BLACK
    } else {
        Color::WHITE
    }
}
