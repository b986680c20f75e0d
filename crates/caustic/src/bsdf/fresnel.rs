//! Fresnel equations and reflection/refraction helpers in the local shading frame (normal +z),
//! written after Mitsuba 3's `fresnel.h` so that renders can be compared with it.

use crate::math::Color;
use glam::Vec3;

/// Result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FresnelDielectric {
    /// Unpolarised reflectance F.
    pub r: f32,
    /// Signed cosine of the transmitted direction (opposite sign to cos θi; 0 under TIR).
    pub cos_theta_t: f32,
    /// Relative IOR η_t/η_i for the side `cos_theta_i` lies on.
    pub eta_it: f32,
    /// Its reciprocal η_i/η_t.
    pub eta_ti: f32,
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface with relative IOR
/// `eta` = η_int/η_ext. `cos_theta_i` ≥ 0 means the incident direction is outside.
/// Total internal reflection gives `r = 1`; `eta == 1` gives `r = 0`.
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> FresnelDielectric {
    let outside = cos_theta_i >= 0.0;
    let rcp_eta = 1.0 / eta;
    let (eta_it, eta_ti) = if outside { (eta, rcp_eta) } else { (rcp_eta, eta) };
    // Snell's law: cos²θt = 1 − (η_i/η_t)² sin²θi.
    let cos_theta_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * eta_ti * eta_ti;
    let cos_i = cos_theta_i.abs();
    let cos_t = cos_theta_t_sqr.max(0.0).sqrt();
    let r = if eta == 1.0 {
        0.0
    } else if cos_i == 0.0 {
        1.0
    } else {
        // Amplitude ratios of the s- and p-polarised waves (Born & Wolf §1.5).
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
        let r = 0.5 * (a_s * a_s + a_p * a_p);
        if r.is_finite() {
            r.clamp(0.0, 1.0)
        } else {
            1.0
        }
    };
    let cos_theta_t = if cos_theta_i >= 0.0 { -cos_t } else { cos_t };
    FresnelDielectric { r, cos_theta_t, eta_it, eta_ti }
}

/// Unpolarised Fresnel reflectance of a conductor with complex relative IOR η + i·k, per colour
/// channel (Moeller, "Optics", 1988, as in Mitsuba 3's `fresnel_conductor`). `eta = 0, k = 1`
/// gives exactly 1 (a perfect mirror).
#[inline]
pub fn fresnel_conductor(cos_theta_i: f32, eta: Color, k: Color) -> Color {
    let c = cos_theta_i.clamp(-1.0, 1.0);
    Color::new(
        fresnel_conductor_1(c, eta.r, k.r),
        fresnel_conductor_1(c, eta.g, k.g),
        fresnel_conductor_1(c, eta.b, k.b),
    )
}

#[inline]
fn fresnel_conductor_1(cos_theta_i: f32, eta_r: f32, eta_i: f32) -> f32 {
    let cos2 = cos_theta_i * cos_theta_i;
    let sin2 = 1.0 - cos2;
    let sin4 = sin2 * sin2;
    let temp_1 = eta_r * eta_r - eta_i * eta_i - sin2;
    let a2_pb2 = (temp_1 * temp_1 + 4.0 * eta_i * eta_i * eta_r * eta_r).max(0.0).sqrt();
    let a = (0.5 * (a2_pb2 + temp_1)).max(0.0).sqrt();
    let term_1 = a2_pb2 + cos2;
    let term_2 = 2.0 * cos_theta_i * a;
    let r_s = (term_1 - term_2) / (term_1 + term_2);
    let term_3 = a2_pb2 * cos2 + sin4;
    let term_4 = term_2 * sin2;
    let r_p = r_s * (term_3 - term_4) / (term_3 + term_4);
    let r = 0.5 * (r_s + r_p);
    if r.is_finite() {
        r.clamp(0.0, 1.0)
    } else {
        // Only reachable for degenerate inputs such as eta = k = 0 at grazing angles.
        1.0
    }
}

/// Hemispherical average of the dielectric Fresnel reflectance, ∫ F(cos θ) 2 cos θ dcos θ,
/// approximated as in Mitsuba 3: Egan & Hilgeman (1973) for η < 1, d'Eon & Irving (2011) for
/// η ≥ 1.
#[inline]
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let inv = 1.0 / eta;
    if eta < 1.0 {
        0.0636 * inv + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        // Horner form of 0.919317 − 3.4793 η⁻¹ + 6.75335 η⁻² − 7.80989 η⁻³ + 4.98554 η⁻⁴
        // − 1.36881 η⁻⁵.
        0.919317 + inv * (-3.4793 + inv * (6.75335 + inv * (-7.80989 + inv * (4.98554 + inv * -1.36881))))
    }
}

/// Mirror reflection about the local normal +z.
#[inline]
pub fn reflect_local(wi: Vec3) -> Vec3 {
    Vec3::new(-wi.x, -wi.y, wi.z)
}

/// Mirror reflection of `wi` about the (micro)normal `m`.
#[inline]
pub fn reflect_about(wi: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * wi.dot(m)) - wi
}

/// Refraction about the local normal, given the results of [`fresnel_dielectric`].
#[inline]
pub fn refract_local(wi: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_theta_t)
}

/// Refraction of `wi` through a microfacet with normal `m` (`cos_theta_t`, `eta_ti` from
/// [`fresnel_dielectric`] evaluated with `wi·m`).
#[inline]
pub fn refract_about(wi: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (wi.dot(m) * eta_ti + cos_theta_t) - wi * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_and_tir() {
        let f = fresnel_dielectric(1.0, 1.5);
        assert!((f.r - 0.04).abs() < 1e-6, "{f:?}");
        assert!((f.cos_theta_t + 1.0).abs() < 1e-6);
        assert_eq!(f.eta_it, 1.5);
        // From inside, beyond the critical angle: total internal reflection.
        let f = fresnel_dielectric(-0.2, 1.5);
        assert_eq!(f.r, 1.0);
        assert_eq!(f.cos_theta_t, 0.0);
        // Index matched.
        assert_eq!(fresnel_dielectric(0.3, 1.0).r, 0.0);
        // Grazing.
        assert_eq!(fresnel_dielectric(0.0, 1.5).r, 1.0);
    }

    #[test]
    fn dielectric_is_symmetric_under_refraction() {
        // F is the same for the incident and the refracted direction (Stokes relations).
        for &c in &[0.9f32, 0.5, 0.2] {
            let f = fresnel_dielectric(c, 1.5);
            let back = fresnel_dielectric(f.cos_theta_t, 1.5);
            assert!((f.r - back.r).abs() < 1e-5, "{c}: {} vs {}", f.r, back.r);
        }
    }

    #[test]
    fn conductor_mirror_and_dielectric_limit() {
        let m = fresnel_conductor(0.3, Color::BLACK, Color::WHITE);
        assert!((m.r - 1.0).abs() < 1e-6 && (m.b - 1.0).abs() < 1e-6, "{m:?}");
        // k = 0 reduces to the dielectric formula.
        for &c in &[1.0f32, 0.7, 0.3, 0.05] {
            let a = fresnel_conductor(c, Color::splat(1.5), Color::BLACK).r;
            let b = fresnel_dielectric(c, 1.5).r;
            assert!((a - b).abs() < 1e-5, "{c}: {a} vs {b}");
        }
    }

    #[test]
    fn diffuse_reflectance_matches_numerical_integral() {
        for &eta in &[1.33f32, 1.5, 1.0 / 1.5] {
            let n = 20_000;
            let mut acc = 0.0f64;
            for i in 0..n {
                let mu = (i as f64 + 0.5) / n as f64;
                acc += fresnel_dielectric(mu as f32, eta).r as f64 * 2.0 * mu / n as f64;
            }
            let approx = fresnel_diffuse_reflectance(eta) as f64;
            assert!((acc - approx).abs() < 0.01, "eta {eta}: {acc} vs {approx}");
        }
    }

    #[test]
    fn refraction_obeys_snell() {
        let wi = Vec3::new(0.6, 0.0, 0.8);
        let f = fresnel_dielectric(wi.z, 1.5);
        let wt = refract_local(wi, f.cos_theta_t, f.eta_ti);
        assert!((wt.length() - 1.0).abs() < 1e-5);
        assert!((wt.x.abs() * 1.5 - 0.6).abs() < 1e-5);
        let wt2 = refract_about(wi, Vec3::Z, f.cos_theta_t, f.eta_ti);
        assert!((wt - wt2).length() < 1e-5);
    }
}
