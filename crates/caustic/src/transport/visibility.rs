//! The one visibility query of every estimator: the transmittance of a segment between two
//! vertices (shadow rays of next-event estimation, connections of the bidirectional family,
//! light vertices connected to the camera).
//!
//! Two forms:
//! * [`transmittance`] / [`transmittance_to_infinity`]: surfaces only, a segment is clear
//!   ([`Color::WHITE`]) or blocked ([`Color::BLACK`]) by the acceleration structure's any-hit
//!   query ([`Scene::occluded_to`], [`Scene::occluded`]). The estimators that refuse scenes
//!   with media (the bidirectional and photon-mapping families, `job::registry::check_media`)
//!   use these.
//! * [`transmittance_in`] / [`transmittance_to_infinity_in`]: the real transmittance T(x ↔ y)
//!   through participating media, given the medium the segment starts in and a sampler. The
//!   segment is traced surface to surface: index-matched boundaries (the `null` BSDF) are
//!   passed and change the medium by their winding (Mitsuba 3's `target_medium`), any other
//!   surface blocks it, and each medium's part multiplies in that medium's
//!   [`crate::medium::Medium::transmittance`]: the closed form exp(−σ_t d) for homogeneous
//!   media, ratio tracking for heterogeneous ones (Novák, Selle, Jarosz 2014, "Residual ratio
//!   tracking for estimating attenuation in participating media", §3: T = Π (1 − σ_t(x_i)/σ̄)
//!   over the tentative collisions x_i of a majorant σ̄, unbiased and never zero inside a
//!   medium). Mitsuba 3's volpath estimates it by delta tracking in its shadow rays (a 0/1
//!   estimate for homogeneous media too); the closed form has no variance. In a scene without
//!   media these are the surfaces-only form, bit for bit and without samples.
//!
//! Both ends are moved off their own surfaces towards each other ([`Scene::occluded_to`]): the
//! normals are the ends' geometric normals, zero for an end on no surface (a point or spot light,
//! the pinhole camera).

use crate::geometry::{offset_ray_origin, Ray, SurfaceInteraction};
use crate::math::{Color, Sampler};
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

/// Transmittance of the segment between `from` and `to` through the media it crosses, starting
/// in `medium` (module documentation).
#[inline]
pub fn transmittance_in(
    scene: &Scene,
    from: SegmentEnd,
    to: SegmentEnd,
    medium: Option<u32>,
    sampler: &mut Sampler,
) -> Color {
    if !scene.has_media() {
        return transmittance(scene, from, to);
    }
    // The ends moved off their surfaces towards each other, as `Scene::occluded_to`.
    let o = offset_ray_origin(from.p, from.n, to.p - from.p);
    let target = if to.n == Vec3::ZERO { to.p } else { offset_ray_origin(to.p, to.n, from.p - to.p) };
    let v = target - o;
    let len = v.length();
    if !(len > 0.0) || !len.is_finite() {
        return Color::WHITE;
    }
    trace(scene, o, v / len, len * (1.0 - 1e-4), medium, sampler)
}

/// Transmittance from `from` along the unit direction `d` out of the scene, starting in
/// `medium` (zero in the channels of a medium that reaches infinity with σ_t > 0).
#[inline]
pub fn transmittance_to_infinity_in(
    scene: &Scene,
    from: SegmentEnd,
    d: Vec3,
    medium: Option<u32>,
    sampler: &mut Sampler,
) -> Color {
    if !scene.has_media() {
        return transmittance_to_infinity(scene, from, d);
    }
    trace(scene, offset_ray_origin(from.p, from.n, d), d, f32::INFINITY, medium, sampler)
}

/// Most boundaries one shadow ray crosses (a guard against a ray caught in coplanar surfaces).
const MAX_CROSSINGS: usize = 256;

fn trace(
    scene: &Scene,
    mut o: Vec3,
    d: Vec3,
    mut remaining: f32,
    mut medium: Option<u32>,
    sampler: &mut Sampler,
) -> Color {
    let mut tr = Color::WHITE;
    for _ in 0..MAX_CROSSINGS {
        let ray = Ray::with_tmax(o, d, remaining);
        let hit = scene.closest_hit(&ray);
        let seg = hit.as_ref().map_or(remaining, |h| h.t);
        if let Some(m) = medium {
            tr *= scene.media[m as usize].transmittance(o, d, seg, sampler);
            if tr.is_black() {
                return Color::BLACK;
            }
        }
        let Some(hit) = hit else { return tr };
        let shape = &scene.shapes[hit.shape as usize];
        let bsdf = &scene.bsdfs[shape.bsdf as usize];
        if !bsdf.has_null_transmission() {
            return Color::BLACK; // blocked: no interaction needed
        }
        // A passable hit whose interaction is not finite (degenerate geometry) ends the
        // segment there, unblocked.
        let Some(si) = scene.hit_interaction(&ray, &hit) else { return tr };
        // Index-matched boundaries pass; masks and thin dielectrics pass with what they let
        // through (Mitsuba 3's volpath: `eval_null_transmission`); anything else blocks.
        match bsdf.null_transmission(&si) {
            Some(t) => {
                tr *= t;
                if tr.is_black() {
                    return Color::BLACK;
                }
            }
            None => return Color::BLACK,
        }
        medium = shape.target_medium(si.winding_normal(), d, medium);
        let next = offset_ray_origin(si.p, si.ng, d);
        remaining -= si.t + (next - si.p).length();
        if !(remaining > 0.0) {
            return tr;
        }
        o = next;
    }
    Color::BLACK
}
