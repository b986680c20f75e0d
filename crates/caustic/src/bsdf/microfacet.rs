//! Microfacet normal distributions (Beckmann and GGX / Trowbridge–Reitz), Smith masking and
//! visible-normal sampling, in the local shading frame. Formulas follow Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces", and Mitsuba 3's `microfacet.h`
//! (including its rational approximation of the Beckmann masking function), so that renders
//! can be compared with Mitsuba 3.
//!
//! Visible normals are sampled with Heitz 2018, "Sampling the GGX Distribution of Visible
//! Normals" (GGX) and with the stretch / 1-D inversion of Heitz & d'Eon 2014 using the
//! Newton-based inversion of Jakob 2014, "An Improved Visible Normal Sampling Routine for the
//! Beckmann Distribution" (Beckmann). Both sample D_wi(m) = G1(wi, m)·max(0, wi·m)·D(m)/cos θi.

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use crate::math::{warp, PI};
use glam::{Vec2, Vec3};

/// Which normal distribution function a rough BSDF uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetType {
    Beckmann,
    Ggx,
}

/// Smallest roughness accepted; smaller (or invalid) values are clamped, as in Mitsuba 3.
pub const MIN_ALPHA: f32 = 1e-4;

/// An (anisotropic) microfacet distribution with roughness `alpha_u` along the local x axis
/// (the tangent) and `alpha_v` along y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    pub kind: MicrofacetType,
    pub alpha_u: f32,
    pub alpha_v: f32,
}

/// NaN, negative and tiny values become [`MIN_ALPHA`]; huge ones are capped so that the
/// distribution stays finite.
#[inline]
fn sanitize_alpha(a: f32) -> f32 {
    if a.is_nan() || a < MIN_ALPHA {
        MIN_ALPHA
    } else {
        a.min(1e4)
    }
}

impl Microfacet {
    /// Clamps the roughness to [`MIN_ALPHA`]; NaN maps to `MIN_ALPHA`.
    #[inline]
    pub fn new(kind: MicrofacetType, alpha_u: f32, alpha_v: f32) -> Microfacet {
        Microfacet { kind, alpha_u: sanitize_alpha(alpha_u), alpha_v: sanitize_alpha(alpha_v) }
    }

    /// Normal distribution D(m) (per unit projected area: ∫ D(m) cos θm dm = 1).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        let cos_theta = m.z;
        let cos2 = cos_theta * cos_theta;
        let (xu, yv) = (m.x / self.alpha_u, m.y / self.alpha_v);
        let result = match self.kind {
            // Walter et al. 2007, eq. 25 (anisotropic form).
            MicrofacetType::Beckmann => {
                (-(xu * xu + yv * yv) / cos2).exp() / (PI * self.alpha_u * self.alpha_v * cos2 * cos2)
            }
            // Walter et al. 2007, eq. 33 (anisotropic form).
            MicrofacetType::Ggx => {
                let t = xu * xu + yv * yv + cos2;
                1.0 / (PI * self.alpha_u * self.alpha_v * t * t)
            }
        };
        // Also rejects m.z ≤ 0 and NaN.
        if result * cos_theta > 1e-20 && result.is_finite() {
            result
        } else {
            0.0
        }
    }

    /// Smith's masking function G1(v, m) for one direction; 0 when v sees the back of m.
    #[inline]
    pub fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy_alpha_2 = (self.alpha_u * v.x) * (self.alpha_u * v.x) + (self.alpha_v * v.y) * (self.alpha_v * v.y);
        if xy_alpha_2 == 0.0 {
            return 1.0;
        }
        let tan_theta_alpha_2 = xy_alpha_2 / (v.z * v.z);
        let g = match self.kind {
            MicrofacetType::Beckmann => {
                // Rational approximation of the exact Λ (< 0.35 % error; Walter et al. eq. 27).
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    let a2 = a * a;
                    (3.535 * a + 2.181 * a2) / (1.0 + 2.276 * a + 2.577 * a2)
                }
            }
            // Walter et al. 2007, eq. 34.
            MicrofacetType::Ggx => 2.0 / (1.0 + (1.0 + tan_theta_alpha_2).sqrt()),
        };
        if g.is_finite() {
            g
        } else {
            0.0
        }
    }

    /// Separable Smith shadowing-masking G(wi, wo, m) = G1(wi, m)·G1(wo, m).
    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wi, m) * self.smith_g1(wo, m)
    }

    /// Density of [`Microfacet::sample_visible`] over microfacet normals:
    /// D(m)·G1(wi, m)·|wi·m| / cos θi (Heitz & d'Eon 2014, eq. 2). `wi.z` must be > 0.
    #[inline]
    pub fn pdf_visible(&self, wi: Vec3, m: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 0.0;
        }
        let p = self.d(m) * self.smith_g1(wi, m) * wi.dot(m).abs() / wi.z;
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    /// Samples a microfacet normal from the distribution of normals visible from `wi`
    /// (`wi.z > 0`). Returns the normal and its density ([`Microfacet::pdf_visible`]).
    #[inline]
    pub fn sample_visible(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        match self.sample_visible_normal(wi, u) {
            Some(m) => (m, self.pdf_visible(wi, m)),
            None => (Vec3::Z, 0.0),
        }
    }

    /// [`Microfacet::sample_visible`] without the density.
    #[inline]
    fn sample_visible_normal(&self, wi: Vec3, u: Vec2) -> Option<Vec3> {
        let m = match self.kind {
            MicrofacetType::Ggx => self.sample_visible_ggx(wi, u),
            MicrofacetType::Beckmann => self.sample_visible_beckmann(wi, u),
        };
        (m.is_finite() && m.z > 0.0).then_some(m)
    }

    /// Heitz 2018, listing 1: sample the visible hemisphere of the stretched configuration.
    #[inline]
    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let vh = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize_or(Vec3::Z);
        let lensq = vh.x * vh.x + vh.y * vh.y;
        let t1 = if lensq > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { Vec3::X };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let (sp, cp) = warp::sin_cos_turns(u.y);
        let p1 = r * cp;
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * (r * sp);
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(self.alpha_u * nh.x, self.alpha_v * nh.y, nh.z.max(0.0)).normalize_or(Vec3::Z)
    }

    /// Heitz & d'Eon 2014, §4: stretch, sample the slopes of the α = 1 configuration, rotate
    /// and unstretch.
    #[inline]
    fn sample_visible_beckmann(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let wi_p = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize_or(Vec3::Z);
        let r = (wi_p.x * wi_p.x + wi_p.y * wi_p.y).sqrt();
        let (sin_phi, cos_phi) = if r > 1e-7 { (wi_p.y / r, wi_p.x / r) } else { (0.0, 1.0) };
        let (sx, sy) = beckmann_visible_slopes_11(wi_p.z as f64, u);
        let (sx, sy) = (sx as f32, sy as f32);
        let slope_x = (cos_phi * sx - sin_phi * sy) * self.alpha_u;
        let slope_y = (sin_phi * sx + cos_phi * sy) * self.alpha_v;
        Vec3::new(-slope_x, -slope_y, 1.0).normalize_or(Vec3::Z)
    }
}

/// Visible slopes of the Beckmann distribution with α = 1 for an incident direction with
/// cosine `cos_theta_i` (Jakob 2014: Newton iterations on the CDF of the x slope in the erf
/// domain, then an independent normal slope in y). Computed in f64 for robustness.
fn beckmann_visible_slopes_11(cos_theta_i: f64, u: Vec2) -> (f64, f64) {
    const INV_SQRT_PI: f64 = 0.564_189_583_547_756_3;
    let cos_theta_i = cos_theta_i.clamp(1e-6, 1.0);
    let tan_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0).sqrt() / cos_theta_i;
    let cot_theta_i = 1.0 / tan_theta_i;
    // Search interval in the erf() domain.
    let maxval = erf(cot_theta_i);
    let ux = (u.x as f64).clamp(1e-6, 1.0 - 1e-6);
    let uy = (u.y as f64).clamp(1e-6, 1.0 - 1e-6);
    // Initial guess: the analytic solution for θi = π/2.
    let mut x = maxval - (maxval + 1.0) * erf((-ux.ln()).sqrt());
    // Normalisation of the CDF (Heitz & d'Eon 2014, appendix).
    let tail = if tan_theta_i > 0.0 { INV_SQRT_PI * tan_theta_i * (-cot_theta_i * cot_theta_i).exp() } else { 0.0 };
    let target = ux * (1.0 + maxval + tail);
    for _ in 0..3 {
        let slope = erfinv(x);
        let value = 1.0 + x + INV_SQRT_PI * tan_theta_i * (-slope * slope).exp() - target;
        let derivative = 1.0 - slope * tan_theta_i;
        let step = value / derivative;
        if step.is_finite() {
            x = (x - step).clamp(-1.0 + 1e-12, maxval);
        }
    }
    (erfinv(x), erfinv(2.0 * uy - 1.0))
}

/// Error function (Abramowitz & Stegun 7.1.26 is too coarse near 0; this is the complementary
/// error function of Numerical Recipes, §6.2, with fractional error below 1.2e-7).
pub fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    let r = 1.0 - erfc;
    if x >= 0.0 {
        r
    } else {
        -r
    }
}

/// Inverse error function on (−1, 1): Giles 2010, "Approximating the erfinv function" (its
/// single-precision rational approximation, relative error below 4e-7); ±6 outside, 0 for NaN.
pub fn erfinv(x: f64) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    if x <= -1.0 {
        return -6.0;
    }
    if x >= 1.0 {
        return 6.0;
    }
    let mut w = -((1.0 - x) * (1.0 + x)).ln();
    let mut p;
    if w < 5.0 {
        w -= 2.5;
        p = 2.810_226_36e-08;
        p = 3.432_739_39e-07 + p * w;
        p = -3.523_387_7e-06 + p * w;
        p = -4.391_506_54e-06 + p * w;
        p = 0.000_218_580_87 + p * w;
        p = -0.001_253_725_03 + p * w;
        p = -0.004_177_681_64 + p * w;
        p = 0.246_640_727 + p * w;
        p = 1.501_409_41 + p * w;
    } else {
        w = w.sqrt() - 3.0;
        p = -0.000_200_214_257;
        p = 0.000_100_950_558 + p * w;
        p = 0.001_349_343_22 + p * w;
        p = -0.003_673_428_44 + p * w;
        p = 0.005_739_507_73 + p * w;
        p = -0.007_622_461_3 + p * w;
        p = 0.009_438_870_47 + p * w;
        p = 1.001_674_06 + p * w;
        p = 2.832_976_82 + p * w;
    }
    p * x
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton iteration on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        // Initial guess (Tricomi), then Newton.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0f64, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pn1 = if n == 0 { 0.0 } else { p0 };
            dp = n as f64 * (x * pn - pn1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// A tensor-product Gauss–Legendre rule on [0, 1]²: (u, weight) pairs.
#[derive(Clone, Debug)]
pub struct QuadratureRule {
    points: Vec<(Vec2, f64)>,
}

impl QuadratureRule {
    /// The rule Mitsuba 3 uses for an interface with relative IOR `eta`: 32 × 32 nodes for
    /// η > 1 and 128 × 128 otherwise (total internal reflection makes the integrand rougher).
    pub fn for_eta(eta: f32) -> QuadratureRule {
        let res = if eta > 1.0 { 32 } else { 128 };
        let (nodes, weights) = gauss_legendre(res);
        let mut points = Vec::with_capacity(res * res);
        for (&nx, &wx) in nodes.iter().zip(&weights) {
            for (&ny, &wy) in nodes.iter().zip(&weights) {
                points.push((Vec2::new((nx * 0.5 + 0.5) as f32, (ny * 0.5 + 0.5) as f32), wx * wy * 0.25));
            }
        }
        QuadratureRule { points }
    }

    fn integrate_visible(&self, distr: &Microfacet, wi: Vec3, f: impl Fn(Vec3) -> f64) -> f32 {
        let mut acc = 0.0f64;
        for &(u, w) in &self.points {
            if let Some(m) = distr.sample_visible_normal(wi, u) {
                acc += f(m) * w;
            }
        }
        acc as f32
    }

    /// Directional albedo of a rough dielectric interface's reflection, ∫ G1(wo)·F over the
    /// visible normals (Mitsuba 3's `eval_reflectance`).
    pub fn reflectance(&self, distr: &Microfacet, wi: Vec3, eta: f32) -> f32 {
        self.integrate_visible(distr, wi, |m| {
            let wo = reflect_about(wi, m);
            if wo.z <= 0.0 || wi.z <= 0.0 {
                return 0.0;
            }
            distr.smith_g1(wo, m) as f64 * fresnel_dielectric(wi.dot(m), eta).r as f64
        })
    }

    /// Directional transmittance of a rough dielectric interface, ∫ G1(wo)·(1 − F) over the
    /// visible normals (Mitsuba 3's `eval_transmittance`).
    pub fn transmittance(&self, distr: &Microfacet, wi: Vec3, eta: f32) -> f32 {
        self.integrate_visible(distr, wi, |m| {
            let f = fresnel_dielectric(wi.dot(m), eta);
            let wo = refract_about(wi, m, f.cos_theta_t, f.eta_ti);
            if wo.z * wi.z >= 0.0 {
                return 0.0;
            }
            distr.smith_g1(wo, m) as f64 * (1.0 - f.r) as f64
        })
    }
}

/// [`QuadratureRule::reflectance`] with Mitsuba's rule for `eta`.
pub fn eval_reflectance(distr: &Microfacet, wi: Vec3, eta: f32) -> f32 {
    QuadratureRule::for_eta(eta).reflectance(distr, wi, eta)
}

/// [`QuadratureRule::transmittance`] with Mitsuba's rule for `eta`.
pub fn eval_transmittance(distr: &Microfacet, wi: Vec3, eta: f32) -> f32 {
    QuadratureRule::for_eta(eta).transmittance(distr, wi, eta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    #[test]
    fn erf_and_erfinv_round_trip() {
        assert!((erf(0.5) - 0.520_499_877_813_046_5).abs() < 2e-7);
        assert!((erf(-1.5) + 0.966_105_146_475_310_7).abs() < 2e-7);
        for &x in &[-0.999_999, -0.9, -0.3, 0.0, 0.2, 0.7, 0.99, 0.999_99] {
            let y = erfinv(x);
            assert!((erf(y) - x).abs() < 1e-6, "{x}: {y}");
        }
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre(8);
        let s: f64 = w.iter().sum();
        assert!((s - 2.0).abs() < 1e-12);
        // ∫ x^14 over [−1, 1] = 2/15, exact for 8 nodes (degree ≤ 15).
        let i: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(14)).sum();
        assert!((i - 2.0 / 15.0).abs() < 1e-12);
    }

    /// ∫ D(m) cos θm dω = 1 and ∫ D_wi(m) dω = 1 (projected-area normalisation and the
    /// visible-normal normalisation), by stratified quadrature over the hemisphere.
    #[test]
    fn distributions_are_normalised() {
        for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
            for (au, av) in [(0.3f32, 0.3f32), (0.2, 0.6)] {
                let distr = Microfacet::new(kind, au, av);
                let wi = Vec3::new(0.5, 0.3, 0.81).normalize();
                let n = 600;
                let (mut proj, mut vis) = (0.0f64, 0.0f64);
                for i in 0..n {
                    for j in 0..n {
                        let z = (i as f64 + 0.5) / n as f64;
                        let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n as f64;
                        let r = (1.0 - z * z).sqrt();
                        let m = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                        let dw = 2.0 * std::f64::consts::PI / (n * n) as f64;
                        proj += distr.d(m) as f64 * z * dw;
                        vis += distr.pdf_visible(wi, m) as f64 * dw;
                    }
                }
                assert!((proj - 1.0).abs() < 5e-3, "{kind:?} {au} {av}: {proj}");
                // The Beckmann G1 is a rational approximation (< 0.35 % error).
                assert!((vis - 1.0).abs() < 6e-3, "{kind:?} {au} {av}: {vis}");
            }
        }
    }

    /// The mean of m.z over sampled visible normals equals its integral against
    /// `pdf_visible` (a first-moment check; the chi-square tests of the BSDFs check the rest).
    #[test]
    fn visible_sampling_matches_its_pdf_in_the_mean() {
        for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
            let distr = Microfacet::new(kind, 0.4, 0.25);
            let wi = Vec3::new(-0.6, 0.2, 0.5).normalize();
            let mut s = Sampler::new(5, 0, 0, 0);
            // E[m.z] under D_wi computed two ways.
            let n = 200_000;
            let mut mean_z = 0.0f64;
            for _ in 0..n {
                let (m, pdf) = distr.sample_visible(wi, s.next_2d());
                assert!(pdf > 0.0 && m.z > 0.0 && (m.length() - 1.0).abs() < 1e-4);
                mean_z += m.z as f64 / n as f64;
            }
            let mut quad = 0.0f64;
            let g = 500;
            for i in 0..g {
                for j in 0..g {
                    let z = (i as f64 + 0.5) / g as f64;
                    let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / g as f64;
                    let r = (1.0 - z * z).sqrt();
                    let m = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                    quad += distr.pdf_visible(wi, m) as f64 * z * 2.0 * std::f64::consts::PI / (g * g) as f64;
                }
            }
            assert!((mean_z - quad).abs() < 3e-3, "{kind:?}: {mean_z} vs {quad}");
        }
    }

    #[test]
    fn degenerate_inputs_are_finite() {
        for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
            let distr = Microfacet::new(kind, 0.0, f32::NAN);
            assert_eq!(distr.alpha_u, MIN_ALPHA);
            assert_eq!(distr.alpha_v, MIN_ALPHA);
            for wi in [Vec3::Z, Vec3::new(1.0, 0.0, 1e-7).normalize(), Vec3::new(0.0, 1.0, 1e-30)] {
                for u in [Vec2::ZERO, Vec2::splat(0.999_999_9), Vec2::new(0.5, 0.25)] {
                    let (m, pdf) = distr.sample_visible(wi, u);
                    assert!(m.is_finite() && pdf.is_finite() && pdf >= 0.0, "{kind:?} {wi} {u}: {m} {pdf}");
                }
            }
            assert_eq!(distr.d(Vec3::X), 0.0);
            assert!(distr.smith_g1(Vec3::X, Vec3::Z).is_finite());
        }
    }

    #[test]
    fn albedo_tables_are_sane() {
        let distr = Microfacet::new(MicrofacetType::Ggx, 0.2, 0.2);
        for &mu in &[0.1f32, 0.5, 1.0] {
            let wi = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
            let r = eval_reflectance(&distr, wi, 1.5);
            let t = eval_transmittance(&distr, wi, 1.5);
            // Single-scattering microfacet models lose energy at grazing angles (≈ 10 % here).
            assert!(r > 0.0 && t > 0.0 && r + t <= 1.0 + 1e-3 && r + t > 0.85, "{mu}: {r} {t}");
        }
    }
}
