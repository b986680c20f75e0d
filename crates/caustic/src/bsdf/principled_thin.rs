//! `principledthin` — the thin-surface variant of the principled BSDF as Mitsuba 3 defines it
//! (`src/bsdfs/principledthin.cpp`; Burley 2015, §4): a two-dimensional sheet, the same from
//! both sides, with a diffuse base (retro-reflection, fake subsurface, sheen), a GGX specular
//! reflection, a GGX "transmission" that reflects about the microfacet and flips to the other
//! side (no bending: both sides have the same medium) with roughness scaled by (0.65η − 0.35),
//! and a Lambertian diffuse transmission.
//!
//! | parameter                             | type          | default | meaning |
//! |---------------------------------------|---------------|---------|---------|
//! | base_color                            | spectrum/texture | 0.5  | colour of the material |
//! | roughness                             | float/texture | 0.5     | roughness of the specular lobes |
//! | anisotropic                           | float/texture | 0.0     | anisotropy of the specular lobes |
//! | spec_trans                            | float/texture | 0.0     | weight of the specular lobes (reflection and transmission) |
//! | eta                                   | float/texture | 1.5     | IOR of the sheet |
//! | spec_tint                             | float/texture | 0.0     | base-colour tint of the specular reflection |
//! | sheen, sheen_tint                     | float/texture | 0.0     | sheen lobe and its tint |
//! | flatness                              | float/texture | 0.0     | diffuse (0) ↔ fake subsurface (1) |
//! | diff_trans                            | float/texture | 0.0     | diffuse transmission, 0..2 (halved internally) |
//! | diffuse_reflectance_sampling_rate     | float         | 1.0     | lobe-selection weights ... |
//! | specular_reflectance_sampling_rate    | float         | 1.0     | |
//! | specular_transmittance_sampling_rate  | float         | 1.0     | |
//! | diffuse_transmittance_sampling_rate   | float         | 1.0     | |
//!
//! Lobes are on or off as Mitsuba's `get_flag` decides (given and not the float 0). eval, pdf
//! and sample follow Mitsuba formula by formula (checked in `mitsuba_reference.rs`); the
//! transport mode changes nothing (η = 1 across the sheet).

use super::fresnel::{fresnel_dielectric, reflect_about};
use super::microfacet::{Microfacet, MicrofacetType};
use super::principled_helpers::*;
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct PrincipledThin {
    pub base_color: Texture,
    pub roughness: Texture,
    pub anisotropic: LobeWeight,
    pub spec_trans: LobeWeight,
    pub spec_tint: LobeWeight,
    pub sheen: LobeWeight,
    pub sheen_tint: LobeWeight,
    pub flatness: LobeWeight,
    pub diff_trans: LobeWeight,
    pub eta: Texture,
    pub diffuse_reflectance_sampling_rate: f32,
    pub specular_reflectance_sampling_rate: f32,
    pub specular_transmittance_sampling_rate: f32,
    pub diffuse_transmittance_sampling_rate: f32,
}

struct Weights {
    anisotropic: f32,
    roughness: f32,
    spec_trans: f32,
    /// diff_trans / 2.
    diff_trans: f32,
}

impl PrincipledThin {
    pub fn flags(&self) -> BsdfFlags {
        let f = BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::DIFFUSE_TRANSMISSION | BsdfFlags::GLOSSY_REFLECTION;
        if self.spec_trans.is_some() {
            f | BsdfFlags::GLOSSY_TRANSMISSION
        } else {
            f
        }
    }

    /// [`super::Bsdf::roughness`]: infinite while the diffuse lobes can be non-zero.
    pub fn roughness(&self) -> f32 {
        match &self.spec_trans {
            Some(Texture::Constant(c)) if c.average() >= 1.0 => {
                let aniso = self.anisotropic.as_ref().map_or(0.0, |t| t.max_value());
                let r = self.roughness.max_value() * (0.65 * self.eta.max_value() - 0.35).max(1.0);
                let (ax, ay) = calc_dist_params(aniso, r, self.anisotropic.is_some());
                ax.max(ay)
            }
            _ => f32::INFINITY,
        }
    }

    #[inline]
    fn weights(&self, uv: Vec2) -> Weights {
        Weights {
            anisotropic: weight_at(&self.anisotropic, uv),
            roughness: self.roughness.eval_1(uv),
            spec_trans: weight_at(&self.spec_trans, uv),
            diff_trans: weight_at(&self.diff_trans, uv) / 2.0,
        }
    }

    /// The reflection lobe's distribution, and the transmission's with roughness scaled by
    /// (0.65η − 0.35) (Burley 2015, figure 15).
    #[inline]
    fn distributions(&self, w: &Weights, eta_t: f32) -> (Microfacet, Microfacet) {
        let has_aniso = self.anisotropic.is_some();
        let (ax, ay) = calc_dist_params(w.anisotropic, w.roughness, has_aniso);
        let (sx, sy) = calc_dist_params(w.anisotropic, (0.65 * eta_t - 0.35) * w.roughness, has_aniso);
        (Microfacet::new(MicrofacetType::Ggx, ax, ay), Microfacet::new(MicrofacetType::Ggx, sx, sy))
    }

    /// Normalised (spec reflect, spec trans, diffuse reflect, diffuse trans) probabilities.
    #[inline]
    fn probabilities(&self, w: &Weights) -> [f32; 4] {
        let has_st = self.spec_trans.is_some();
        let mut sr = if has_st { w.spec_trans * self.specular_reflectance_sampling_rate / 2.0 } else { 0.0 };
        let mut st = if has_st { w.spec_trans * self.specular_transmittance_sampling_rate / 2.0 } else { 0.0 };
        let mut dr = self.diffuse_reflectance_sampling_rate * (1.0 - w.spec_trans) * (1.0 - w.diff_trans);
        let mut dt = if self.diff_trans.is_some() {
            self.diffuse_transmittance_sampling_rate * (1.0 - w.spec_trans) * w.diff_trans
        } else {
            0.0
        };
        let rcp = 1.0 / (sr + st + dr + dt);
        sr *= rcp;
        st *= rcp;
        dr *= rcp;
        dt *= rcp;
        [sr, st, dr, dt]
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let cos_i_signed = si.wi.z;
        if cos_i_signed == 0.0 {
            return Color::BLACK;
        }
        let uv = si.uv;
        let w = self.weights(uv);
        let eta_t = self.eta.eval_1(uv);
        let base_color = self.base_color.eval(uv);
        // Thin BSDF: symmetric, so work on the front side.
        let wi = mulsign(si.wi, cos_i_signed);
        let wo_t = mulsign(wo, cos_i_signed);
        let cos_i = cos_i_signed.abs();
        let cos_o = wo_t.z;
        let reflect = cos_o > 0.0;
        let refract = cos_o < 0.0;
        let wo_r = Vec3::new(wo_t.x, wo_t.y, wo_t.z.abs());
        let wh = (wi + wo_r).normalize_or_zero();

        let spec_reflect_active = w.spec_trans > 0.0 && reflect && mac_mic_compatible(wh, wi, wo_t, wi.z, true);
        let spec_trans_active = refract && w.spec_trans > 0.0 && mac_mic_compatible(wh, wi, wo_t, wi.z, false);
        let diffuse_reflect_active = reflect && w.spec_trans < 1.0 && w.diff_trans < 1.0;
        let diffuse_trans_active = refract && w.spec_trans < 1.0 && w.diff_trans > 0.0;

        let mut value = Color::BLACK;
        if self.spec_trans.is_some() && (spec_reflect_active || spec_trans_active) {
            let f_dielectric = fresnel_dielectric(wi.dot(wh), eta_t).r;
            let (reflect_distr, trans_distr) = self.distributions(&w, eta_t);
            if spec_reflect_active {
                let lum = if self.spec_tint.is_some() { base_color.luminance() } else { 1.0 };
                let spec_tint = weight_at(&self.spec_tint, uv);
                let f =
                    thin_fresnel(f_dielectric, spec_tint, base_color, lum, wi.dot(wh), eta_t, self.spec_tint.is_some());
                let d = reflect_distr.d(wh);
                let g = reflect_distr.g(wi, wo_t, wh);
                value += f * (w.spec_trans * d * g / (4.0 * cos_i));
            }
            if spec_trans_active {
                let d = trans_distr.d(wh);
                let g = trans_distr.g(wi, wo_t, wh);
                value += base_color * (w.spec_trans * (1.0 - f_dielectric) * d * g / (4.0 * cos_i));
            }
        }
        if diffuse_reflect_active {
            let fo = schlick_weight(cos_o.abs());
            let fi = schlick_weight(cos_i);
            let f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
            let cos_theta_d = wh.dot(wo_t);
            let rr = 2.0 * w.roughness * cos_theta_d * cos_theta_d;
            let f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
            let lobe = if self.flatness.is_some() {
                let flatness = weight_at(&self.flatness, uv);
                let fss90 = rr / 2.0;
                let fss = lerp(1.0, fss90, fo) * lerp(1.0, fss90, fi);
                let f_ss = 1.25 * (fss * (1.0 / (cos_o.abs() + cos_i) - 0.5) + 0.5);
                lerp(f_diff + f_retro, f_ss, flatness)
            } else {
                f_diff + f_retro
            };
            value += base_color * ((1.0 - w.spec_trans) * cos_o * INV_PI * (1.0 - w.diff_trans) * lobe);
            let sheen = weight_at(&self.sheen, uv);
            if self.sheen.is_some() && sheen > 0.0 {
                let fd = schlick_weight(cos_theta_d.abs());
                let c_sheen = if self.sheen_tint.is_some() {
                    let sheen_tint = weight_at(&self.sheen_tint, uv);
                    let c_tint = tint_color(base_color, base_color.luminance());
                    Color::WHITE * (1.0 - sheen_tint) + c_tint * sheen_tint
                } else {
                    Color::WHITE
                };
                value += c_sheen * (sheen * (1.0 - w.spec_trans) * fd * (1.0 - w.diff_trans) * cos_o.abs());
            }
        }
        if self.diff_trans.is_some() && diffuse_trans_active {
            value += base_color * ((1.0 - w.spec_trans) * w.diff_trans * INV_PI * cos_o.abs());
        }
        value
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let cos_i_signed = si.wi.z;
        if cos_i_signed == 0.0 {
            return 0.0;
        }
        let uv = si.uv;
        let w = self.weights(uv);
        let eta_t = self.eta.eval_1(uv);
        let wi = mulsign(si.wi, cos_i_signed);
        let wo_t = mulsign(wo, cos_i_signed);
        let cos_o = wo_t.z;
        let reflect = cos_o > 0.0;
        let refract = cos_o < 0.0;
        let [p_sr, p_st, p_dr, p_dt] = self.probabilities(&w);
        let mut pdf = 0.0;
        if self.spec_trans.is_some() {
            let wo_r = Vec3::new(wo_t.x, wo_t.y, wo_t.z.abs());
            let wh = (wi + wo_r).normalize_or_zero();
            let dwh_dwo = (1.0 / (4.0 * wo_r.dot(wh))).abs();
            let (reflect_distr, trans_distr) = self.distributions(&w, eta_t);
            if reflect && mac_mic_compatible(wh, wi, wo_t, wi.z, true) {
                pdf += p_sr * reflect_distr.pdf_visible(wi, wh) * dwh_dwo;
            }
            if refract && mac_mic_compatible(wh, wi, wo_t, wi.z, false) {
                pdf += p_st * trans_distr.pdf_visible(wi, wh) * dwh_dwo;
            }
        }
        if reflect {
            pdf += p_dr * warp::cosine_hemisphere_pdf(wo_t);
        }
        if self.diff_trans.is_some() && refract {
            pdf += p_dt * warp::cosine_hemisphere_pdf(-wo_t);
        }
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let cos_i = si.wi.z;
        if cos_i == 0.0 {
            return None;
        }
        let uv = si.uv;
        let w = self.weights(uv);
        let wi = mulsign(si.wi, cos_i);
        let [p_sr, p_st, p_dr, _] = self.probabilities(&w);
        let has_st = self.spec_trans.is_some();
        let (wo, flags) = if has_st && u1 < p_sr {
            let (distr, _) = self.distributions(&w, 1.0);
            let (m, _) = distr.sample_visible(wi, u2);
            let wo = reflect_about(wi, m);
            if !(mac_mic_compatible(m, wi, wo, wi.z, true) && wo.z > 0.0) {
                return None;
            }
            (wo, BsdfFlags::GLOSSY_REFLECTION)
        } else if has_st && u1 < p_sr + p_st {
            let (_, distr) = self.distributions(&w, self.eta.eval_1(uv));
            let (m, _) = distr.sample_visible(wi, u2);
            let mut wo = reflect_about(wi, m);
            wo.z = -wo.z;
            if !(mac_mic_compatible(m, wi, wo, wi.z, false) && wo.z < 0.0) {
                return None;
            }
            (wo, BsdfFlags::GLOSSY_TRANSMISSION)
        } else if u1 < p_sr + p_st + p_dr || self.diff_trans.is_none() {
            (warp::square_to_cosine_hemisphere(u2), BsdfFlags::DIFFUSE_REFLECTION)
        } else {
            (-warp::square_to_cosine_hemisphere(u2), BsdfFlags::DIFFUSE_TRANSMISSION)
        };
        let wo = mulsign(wo, cos_i);
        let pdf = self.pdf(mode, si, wo);
        if !positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(mode, si, wo) / pdf;
        Some(LocalSample { wo, pdf, weight, eta: 1.0, flags })
    }
}
