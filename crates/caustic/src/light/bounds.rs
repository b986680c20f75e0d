//! Bounds of a finite light for next-event selection at a receiver: pbrt-v4's `LightBounds`
//! (Pharr, Jakob & Humphreys, *Physically Based Rendering*, 4th ed., §12.6.1–12.6.3; after
//! Conty Estevez & Kulla 2018, "Importance sampling of many lights with adaptive tree
//! splitting"): a box around the emitter, its power φ, a cone of emission normals (axis `w`,
//! half-angle θ_o) and the angle θ_e beyond the normals that emission reaches.
//!
//! [`LightBounds::importance`] is pbrt-v4's bound of the light's contribution at a receiver:
//! φ · cos θ' / d², with θ' the smallest angle between the emission cone and the direction to
//! the receiver that the box allows (zero beyond θ_o + θ_e), times the receiver's bounded
//! cosine. Two departures from pbrt, both to keep every selection probability positive where a
//! light can contribute:
//! * Area emitters are bounded as two-sided. Which side of a mesh emits follows its normals
//!   (mis-wound meshes, `flip_normals`), and a wrong side here would give a lit point zero
//!   probability: an unbiased sampler may spend a little on the dark side instead.
//! * The receiver's cosine is signed for reflection-only BSDFs (a light entirely below the
//!   tangent plane lights nothing there, which pbrt's |cos| cannot tell) and floored at
//!   [`RECEIVER_FLOOR`], since shading normals and bump maps can let light from just below
//!   the geometric plane through.

use crate::geometry::Aabb;
use glam::Vec3;

/// Smallest factor the receiver's cosine bound multiplies a light's importance by.
pub const RECEIVER_FLOOR: f32 = 1.0 / 64.0;

/// Where next-event estimation starts, as light selection sees it: a point, the geometric
/// normal on the side the path arrived from (zero for a point in a medium or the camera), and
/// whether the BSDF there only reflects (then light from behind the normal does not count).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Receiver {
    pub p: Vec3,
    pub n: Vec3,
    pub one_sided: bool,
}

impl Receiver {
    /// A receiver without a normal (a medium vertex): every direction counts.
    #[inline]
    pub fn point(p: Vec3) -> Receiver {
        Receiver { p, n: Vec3::ZERO, one_sided: false }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LightBounds {
    center: Vec3,
    /// Radius of the box's bounding sphere, and (half the box diagonal)², the smallest squared
    /// distance the importance divides by (pbrt-v4 clamps d² the same way, near the light).
    radius: f32,
    min_d2: f32,
    phi: f32,
    /// Emission axis and the cosine of the normal cone's half-angle (−1: every direction).
    w: Vec3,
    cos_theta_o: f32,
    /// Cosine of how far beyond the normal cone emission reaches (0: a hemisphere, Lambertian
    /// emitters).
    cos_theta_e: f32,
    two_sided: bool,
}

/// cos(max(0, θ_a − θ_b)) from the sines and cosines of both (pbrt-v4's `cosSubClamped`).
#[inline]
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}

/// sin(max(0, θ_a − θ_b)) (pbrt-v4's `sinSubClamped`).
#[inline]
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

impl LightBounds {
    /// Bounds of an emitter filling `bounds` with power `phi`, emission normals in the cone
    /// around `w` of half-angle acos(`cos_theta_o`) and reaching acos(`cos_theta_e`) beyond.
    pub fn new(bounds: Aabb, phi: f32, w: Vec3, cos_theta_o: f32, cos_theta_e: f32, two_sided: bool) -> LightBounds {
        let half_diag = (bounds.max - bounds.min).length() * 0.5;
        LightBounds {
            center: bounds.center(),
            radius: half_diag,
            min_d2: (half_diag * half_diag).max(1e-12),
            phi: if phi.is_finite() { phi.max(0.0) } else { 0.0 },
            w: w.normalize_or_zero(),
            cos_theta_o,
            cos_theta_e,
            two_sided,
        }
    }

    /// A light at one point emitting in every direction (point lights).
    pub fn point(p: Vec3, phi: f32) -> LightBounds {
        LightBounds::new(Aabb { min: p, max: p }, phi, Vec3::Z, -1.0, 0.0, false)
    }

    /// A light at one point emitting into the cone around `axis` of half-angle
    /// acos(`cos_cutoff`) and nothing outside (spot lights, projectors).
    pub fn cone(p: Vec3, phi: f32, axis: Vec3, cos_cutoff: f32) -> LightBounds {
        // θ_e: a sliver beyond the cutoff, so that rounding at the cone's edge keeps the
        // directions the light does reach.
        LightBounds::new(Aabb { min: p, max: p }, phi, axis, cos_cutoff, (1e-3f32).cos(), false)
    }

    /// The bound of the light's contribution at `r` (module docs); 0 where it cannot
    /// contribute.
    #[inline]
    pub fn importance(&self, r: &Receiver) -> f32 {
        let to_r = r.p - self.center;
        let d2_true = to_r.length_squared();
        let d2 = d2_true.max(self.min_d2);
        let wi = if d2_true > 0.0 { to_r / d2_true.sqrt() } else { self.w };
        // Angle from the emission axis to the receiver.
        let mut cos_w = self.w.dot(wi);
        if self.two_sided {
            cos_w = cos_w.abs();
        }
        let sin_w = safe_sqrt(1.0 - cos_w * cos_w);
        // Half-angle the box subtends at the receiver (everything when inside its sphere).
        let cos_b = if d2_true <= self.radius * self.radius {
            -1.0
        } else {
            safe_sqrt(1.0 - self.radius * self.radius / d2_true)
        };
        let sin_b = safe_sqrt(1.0 - cos_b * cos_b);
        let sin_o = safe_sqrt(1.0 - self.cos_theta_o * self.cos_theta_o);
        let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, self.cos_theta_o);
        let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, self.cos_theta_o);
        let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if cos_p <= self.cos_theta_e {
            return 0.0;
        }
        let mut importance = self.phi * cos_p / d2;
        if r.n != Vec3::ZERO {
            // Angle at the receiver between its normal and the direction to the light.
            let mut cos_i = -wi.dot(r.n);
            if !r.one_sided {
                cos_i = cos_i.abs();
            }
            let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
            let cos_pi = cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
            importance *= cos_pi.clamp(RECEIVER_FLOOR, 1.0);
        }
        if importance.is_finite() {
            importance.max(0.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_z(phi: f32) -> LightBounds {
        LightBounds::new(
            Aabb { min: Vec3::new(-0.5, -0.5, 0.0), max: Vec3::new(0.5, 0.5, 0.0) },
            phi,
            Vec3::Z,
            1.0,
            0.0,
            true,
        )
    }

    #[test]
    fn falls_off_with_distance_and_the_receivers_cosine() {
        let b = LightBounds::point(Vec3::ZERO, 4.0);
        let near = b.importance(&Receiver::point(Vec3::new(0.0, 0.0, 1.0)));
        let far = b.importance(&Receiver::point(Vec3::new(0.0, 0.0, 2.0)));
        assert!((near / far - 4.0).abs() < 1e-4, "{near} {far}");
        // A one-sided receiver facing the light, edge-on, and facing away (floored).
        let facing = Receiver { p: Vec3::new(0.0, 0.0, 2.0), n: -Vec3::Z, one_sided: true };
        let away = Receiver { n: Vec3::Z, ..facing };
        let two_sided_away = Receiver { one_sided: false, ..away };
        assert!((b.importance(&facing) - far).abs() < 1e-6);
        assert!((b.importance(&away) - far * RECEIVER_FLOOR).abs() < 1e-6);
        assert!((b.importance(&two_sided_away) - far).abs() < 1e-6);
    }

    #[test]
    fn planar_emitters_bound_their_cosine_and_reach_both_sides() {
        let b = quad_z(1.0);
        let above = b.importance(&Receiver::point(Vec3::new(0.0, 0.0, 10.0)));
        let below = b.importance(&Receiver::point(Vec3::new(0.0, 0.0, -10.0)));
        let side = b.importance(&Receiver::point(Vec3::new(10.0, 0.0, 1.0)));
        assert!(above > 0.0 && (above - below).abs() < 1e-9);
        // Far to the side the cosine bound (≈ 0.1 + the box's angle) cuts the importance.
        assert!(side < 0.25 * above && side > 0.0, "{side} {above}");
        // In the plane, far away: the emitter is edge-on.
        assert_eq!(b.importance(&Receiver::point(Vec3::new(1e4, 0.0, 0.0))), 0.0);
    }

    #[test]
    fn cones_light_nothing_outside() {
        let b = LightBounds::cone(Vec3::ZERO, 1.0, Vec3::Z, 30f32.to_radians().cos());
        assert!(b.importance(&Receiver::point(Vec3::new(0.0, 0.0, 1.0))) > 0.0);
        assert!(b.importance(&Receiver::point(Vec3::new(0.45, 0.0, 1.0))) > 0.0);
        assert_eq!(b.importance(&Receiver::point(Vec3::new(0.7, 0.0, 1.0))), 0.0);
        assert_eq!(b.importance(&Receiver::point(Vec3::new(0.0, 0.0, -1.0))), 0.0);
    }

    #[test]
    fn a_receiver_inside_the_bounds_sees_the_whole_light() {
        let b = quad_z(2.0);
        let r = Receiver { p: Vec3::new(0.1, 0.0, 0.01), n: Vec3::X, one_sided: true };
        let i = b.importance(&r);
        assert!(i.is_finite() && i > 0.0);
    }
}
