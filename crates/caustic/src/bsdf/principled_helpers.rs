//! Building blocks shared by `principled` and `principledthin`, written after Mitsuba 3's
//! `src/bsdfs/principledhelpers.h` (Burley 2012, "Physically Based Shading at Disney", and
//! Burley 2015, "Extending the Disney BRDF to a BSDF with Integrated Subsurface Scattering"):
//! Schlick weights and Fresnel blends, the roughness → (αx, αy) map, the GTR1 clearcoat
//! distribution and the macro/micro-surface side checks. Local shading frame, normal +z.

use crate::math::{Color, PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

/// An optional lobe weight: Mitsuba's `get_flag` turns a lobe on when its parameter is given
/// and is not the float 0; then the texture is evaluated, otherwise the weight is 0.
pub type LobeWeight = Option<Texture>;

/// Value of an optional weight at `uv` (0 when the lobe is off).
#[inline]
pub fn weight_at(w: &LobeWeight, uv: Vec2) -> f32 {
    w.as_ref().map_or(0.0, |t| t.eval_1(uv))
}

/// `x` with the sign of `s` (drjit's `mulsign`: +0 counts as positive).
#[inline]
pub fn mulsign(x: Vec3, s: f32) -> Vec3 {
    if s.is_sign_negative() {
        -x
    } else {
        x
    }
}

/// drjit's `lerp(a, b, t)` = a·(1 − t) + b·t.
#[inline]
pub fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

/// (1 − cos)⁵ with cos clamped to [0, 1].
#[inline]
pub fn schlick_weight(cos_i: f32) -> f32 {
    let m = (1.0 - cos_i).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// The Schlick weight Mitsuba's `calc_schlick` uses: at |cos θi| when η_it > 1, at the
/// transmitted cosine otherwise (1 under total internal reflection).
#[inline]
fn schlick_weight_for(cos_theta_i: f32, eta: f32) -> f32 {
    let outside = cos_theta_i >= 0.0;
    let rcp_eta = 1.0 / eta;
    let (eta_it, eta_ti) = if outside { (eta, rcp_eta) } else { (rcp_eta, eta) };
    let cos_theta_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * (eta_ti * eta_ti);
    let cos_theta_t = cos_theta_t_sqr.max(0.0).sqrt();
    if eta_it > 1.0 {
        schlick_weight(cos_theta_i.abs())
    } else {
        schlick_weight(cos_theta_t)
    }
}

/// Schlick's approximation R0 + (1 − R0)·w per channel (Mitsuba's `calc_schlick`).
#[inline]
pub fn calc_schlick(r0: Color, cos_theta_i: f32, eta: f32) -> Color {
    let w = schlick_weight_for(cos_theta_i, eta);
    r0 + (Color::WHITE - r0) * w
}

/// The scalar form of [`calc_schlick`].
#[inline]
pub fn calc_schlick_1(r0: f32, cos_theta_i: f32, eta: f32) -> f32 {
    let w = schlick_weight_for(cos_theta_i, eta);
    w * (1.0 - r0) + r0
}

/// R0 of a dielectric with relative IOR `eta`: ((η − 1)/(η + 1))².
#[inline]
pub fn schlick_r0_eta(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// base_color / luminance, or white for a black base (the tint colour of spec_tint, sheen_tint).
#[inline]
pub fn tint_color(base_color: Color, lum: f32) -> Color {
    if lum > 0.0 {
        base_color / lum
    } else {
        Color::WHITE
    }
}

/// Mitsuba's `principled_fresnel`: on the front side the dielectric Fresnel blended with a
/// Schlick metallic term (R0 = base colour) and a tinted Schlick dielectric term; on the back
/// side the dielectric Fresnel times the transmission lobe's weight `bsdf`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn principled_fresnel(
    f_dielectric: f32,
    metallic: f32,
    spec_tint: f32,
    base_color: Color,
    lum: f32,
    cos_theta_i: f32,
    front_side: bool,
    bsdf: f32,
    eta: f32,
    has_metallic: bool,
    has_spec_tint: bool,
) -> Color {
    if !front_side {
        return Color::splat(bsdf * f_dielectric);
    }
    let eta_it = if cos_theta_i >= 0.0 { eta } else { 1.0 / eta };
    let mut f_schlick = Color::BLACK;
    if has_metallic {
        f_schlick += calc_schlick(base_color, cos_theta_i, eta) * metallic;
    }
    if has_spec_tint {
        let f0 = tint_color(base_color, lum) * schlick_r0_eta(eta_it);
        f_schlick += calc_schlick(f0, cos_theta_i, eta) * ((1.0 - metallic) * spec_tint);
    }
    Color::splat((1.0 - metallic) * (1.0 - spec_tint) * f_dielectric) + f_schlick
}

/// Mitsuba's `thin_fresnel`: lerp(F_dielectric, tinted Schlick, spec_tint).
#[inline]
pub fn thin_fresnel(
    f_dielectric: f32,
    spec_tint: f32,
    base_color: Color,
    lum: f32,
    cos_theta_i: f32,
    eta_t: f32,
    has_spec_tint: bool,
) -> Color {
    let f_schlick = if has_spec_tint {
        calc_schlick(tint_color(base_color, lum) * schlick_r0_eta(eta_t), cos_theta_i, eta_t)
    } else {
        Color::BLACK
    };
    Color::splat(f_dielectric * (1.0 - spec_tint)) + f_schlick * spec_tint
}

/// (αx, αy) from roughness and anisotropy (Burley 2012, §B.2): α = roughness², stretched by
/// aspect = √(1 − 0.9·anisotropic), at least 0.001.
#[inline]
pub fn calc_dist_params(anisotropic: f32, roughness: f32, has_anisotropic: bool) -> (f32, f32) {
    let r2 = roughness * roughness;
    if !has_anisotropic {
        let a = r2.max(0.001);
        return (a, a);
    }
    let aspect = (1.0 - 0.9 * anisotropic).sqrt();
    ((r2 / aspect).max(0.001), (r2 * aspect).max(0.001))
}

/// Smith's G1 for GGX with roughness `alpha` (the clearcoat's masking, Mitsuba's `smith_ggx1`).
#[inline]
pub fn smith_ggx1(v: Vec3, wh: Vec3, alpha: f32) -> f32 {
    if v.dot(wh) * v.z <= 0.0 {
        return 0.0;
    }
    if v.z == 1.0 {
        return 1.0;
    }
    let cos2 = v.z * v.z;
    let tan2 = (1.0 - cos2) / cos2;
    2.0 / (1.0 + (1.0 + alpha * alpha * tan2).sqrt())
}

/// Whether `wi` and `wo` see the microfacet `m` from the sides a reflection (or refraction)
/// needs, with `m` turned to `wi`'s side of the macro surface (Mitsuba's
/// `mac_mic_compatibility`).
#[inline]
pub fn mac_mic_compatible(m: Vec3, wi: Vec3, wo: Vec3, cos_theta_i: f32, reflection: bool) -> bool {
    let ms = mulsign(m, cos_theta_i);
    if reflection {
        wi.dot(ms) > 0.0 && wo.dot(ms) > 0.0
    } else {
        wi.dot(ms) > 0.0 && wo.dot(-ms) > 0.0
    }
}

/// Burley's GTR1 distribution (γ = 1), isotropic, for the clearcoat lobe; sampled by its
/// D·cos θ density, not by visible normals (as Mitsuba does).
#[derive(Clone, Copy, Debug)]
pub struct Gtr1 {
    pub alpha: f32,
}

impl Gtr1 {
    /// The clearcoat's GTR1: α = lerp(0.1, 0.001, clearcoat_gloss).
    #[inline]
    pub fn for_gloss(clearcoat_gloss: f32) -> Gtr1 {
        Gtr1 { alpha: lerp(0.1, 0.001, clearcoat_gloss) }
    }

    #[inline]
    pub fn eval(&self, m: Vec3) -> f32 {
        let cos2 = m.z * m.z;
        let a2 = self.alpha * self.alpha;
        let r = (a2 - 1.0) / (PI * a2.ln() * (1.0 + (a2 - 1.0) * cos2));
        if r * m.z > 1e-20 {
            r
        } else {
            0.0
        }
    }

    #[inline]
    pub fn pdf(&self, m: Vec3) -> f32 {
        if m.z < 0.0 {
            0.0
        } else {
            m.z * self.eval(m)
        }
    }

    #[inline]
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let (sin_phi, cos_phi) = (2.0 * PI * u.x).sin_cos();
        let a2 = self.alpha * self.alpha;
        let cos2 = (1.0 - a2.powf(1.0 - u.y)) / (1.0 - a2);
        let sin_theta = (1.0 - cos2).max(0.0).sqrt();
        let cos_theta = cos2.max(0.0).sqrt();
        Vec3::new(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ D(m) cos θm dω = 1 for GTR1 (so its sampling density is normalised).
    #[test]
    fn gtr1_is_normalised() {
        // (The peak at z = 1 is about α² wide: α = 0.03 needs the fine grid.)
        for alpha in [0.03f32, 0.1, 0.5] {
            let d = Gtr1 { alpha };
            let n = 200_000;
            let mut acc = 0.0f64;
            for i in 0..n {
                let z = (i as f64 + 0.5) / n as f64;
                let m = Vec3::new((1.0 - z * z).sqrt() as f32, 0.0, z as f32);
                acc += d.pdf(m) as f64 * 2.0 * std::f64::consts::PI / n as f64;
            }
            assert!((acc - 1.0).abs() < 1e-2, "{alpha}: {acc}");
        }
    }

    #[test]
    fn schlick_limits() {
        assert_eq!(schlick_weight(1.0), 0.0);
        assert_eq!(schlick_weight(0.0), 1.0);
        assert!((calc_schlick_1(0.04, 1.0, 1.5) - 0.04).abs() < 1e-7);
        // Inside beyond the critical angle: the transmitted cosine is 0, F = 1.
        assert!((calc_schlick_1(0.04, -0.1, 1.5) - 1.0).abs() < 1e-6);
    }
}
