//! `principled` — the Disney principled BSDF as Mitsuba 3 defines it (`src/bsdfs/principled.cpp`;
//! Burley 2012, "Physically Based Shading at Disney"; Burley 2015, "Extending the Disney BRDF to
//! a BSDF with Integrated Subsurface Scattering"): a diffuse base with retro-reflection, fake
//! subsurface (flatness) and sheen, a GGX specular reflection whose Fresnel blends dielectric,
//! metallic and tinted terms, a GGX rough transmission (spec_trans) and a GTR1 clearcoat.
//!
//! | parameter                          | type          | default | meaning |
//! |------------------------------------|---------------|---------|---------|
//! | base_color                         | spectrum/texture | 0.5  | colour of the material |
//! | roughness                          | float/texture | 0.5     | roughness of the main specular lobes (α = roughness²) |
//! | anisotropic                        | float/texture | 0.0     | anisotropy of the main lobes |
//! | metallic                           | float/texture | 0.0     | metallicness |
//! | spec_trans                         | float/texture | 0.0     | blends the BRDF (0) and the transmissive BSDF (1) |
//! | eta                                | float         | —       | interior / exterior IOR (1 becomes 1.001 with spec_trans) |
//! | specular                           | float         | 0.5     | instead of eta: η = 2/(1 − √(0.08·specular)) − 1 |
//! | spec_tint                          | float/texture | 0.0     | base-colour tint of the dielectric reflection |
//! | sheen, sheen_tint                  | float/texture | 0.0     | sheen lobe and its tint |
//! | flatness                           | float/texture | 0.0     | diffuse (0) ↔ Hanrahan–Krueger fake subsurface (1) |
//! | clearcoat, clearcoat_gloss         | float/texture | 0.0     | GTR1 clearcoat lobe and its gloss |
//! | diffuse_reflectance_sampling_rate  | float         | 1.0     | lobe-selection weight of the cosine lobe |
//! | main_specular_sampling_rate        | float         | 1.0     | lobe-selection weight of the GGX lobes |
//! | clearcoat_sampling_rate            | float         | 1.0     | lobe-selection weight of the clearcoat |
//!
//! A lobe whose weight is not given (or given as the float 0) is off, as Mitsuba's `get_flag`
//! decides. eval, pdf, sample and the lobe-selection probabilities are Mitsuba's, formula by
//! formula (checked value by value in `mitsuba_reference.rs`), including its clearcoat, which
//! is D·F·G·|cos θo|/4 without the 1/(4 cos θi cos θo) of a microfacet BRDF. One deliberate
//! difference: from the back side without transmission (`bsdf` weight 0) Mitsuba's `sample`
//! draws nothing while its `pdf` is not 0; here `pdf` is 0 there too (eval is 0 in both).
//!
//! Where Mitsuba's variants disagree, caustic follows the vectorised ones (`llvm_ad_rgb`, which
//! renders the references of `tests/mitsuba_reference.rs`): Mitsuba's `eval` nests the sheen
//! under `if (any_or<true>(diffuse_active))`, so `scalar_rgb` drops the sheen wherever the
//! diffuse base's weight (1 − metallic)(1 − spec_trans) is 0 — at spec_trans = 1 exactly, a
//! jump, since the sheen's own weight is sheen·(1 − metallic) — while `llvm_ad_rgb` evaluates
//! it under its own mask `sheen_active` (front side, reflection, metallic < 1).

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::{Microfacet, MicrofacetType};
use super::principled_helpers::*;
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Principled {
    pub base_color: Texture,
    pub roughness: Texture,
    pub anisotropic: LobeWeight,
    pub metallic: LobeWeight,
    pub spec_trans: LobeWeight,
    pub spec_tint: LobeWeight,
    pub sheen: LobeWeight,
    pub sheen_tint: LobeWeight,
    pub flatness: LobeWeight,
    pub clearcoat: LobeWeight,
    pub clearcoat_gloss: Texture,
    /// Relative IOR (interior / exterior).
    pub eta: f32,
    pub diffuse_reflectance_sampling_rate: f32,
    pub main_specular_sampling_rate: f32,
    pub clearcoat_sampling_rate: f32,
}

/// How the relative IOR is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrincipledIor {
    Eta(f32),
    Specular(f32),
}

/// The scalar weights at one shading point.
struct Weights {
    anisotropic: f32,
    roughness: f32,
    metallic: f32,
    clearcoat: f32,
    /// (1 − metallic)(1 − spec_trans): the diffuse base.
    brdf: f32,
    /// (1 − metallic)·spec_trans: the transmission.
    bsdf: f32,
}

impl Principled {
    /// The relative IOR as Mitsuba derives it (`has_spec_trans`: whether transmission is on).
    pub fn relative_ior(ior: PrincipledIor, has_spec_trans: bool) -> f32 {
        match ior {
            PrincipledIor::Eta(e) if has_spec_trans && e == 1.0 => 1.001,
            PrincipledIor::Eta(e) => e,
            PrincipledIor::Specular(s) => {
                let s = if has_spec_trans && s == 0.0 { 1e-3 } else { s };
                2.0 / (1.0 - (0.08 * s).sqrt()) - 1.0
            }
        }
    }

    pub fn flags(&self) -> BsdfFlags {
        let f = BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::GLOSSY_REFLECTION;
        if self.spec_trans.is_some() {
            f | BsdfFlags::GLOSSY_TRANSMISSION
        } else {
            f
        }
    }

    /// The largest roughness among the lobes ([`super::Bsdf::roughness`]): infinite while the
    /// diffuse base can be non-zero, else the main lobes' largest α.
    pub fn roughness(&self) -> f32 {
        let constant = |w: &LobeWeight| match w {
            None => Some(0.0),
            Some(Texture::Constant(c)) => Some(c.average()),
            Some(_) => None,
        };
        match (constant(&self.metallic), constant(&self.spec_trans)) {
            (Some(m), Some(t)) if (1.0 - m) * (1.0 - t) <= 0.0 => {
                let aniso = self.anisotropic.as_ref().map_or(0.0, |t| t.max_value());
                let (ax, ay) = calc_dist_params(aniso, self.roughness.max_value(), self.anisotropic.is_some());
                ax.max(ay)
            }
            _ => f32::INFINITY,
        }
    }

    #[inline]
    fn weights(&self, uv: Vec2) -> Weights {
        let metallic = weight_at(&self.metallic, uv);
        let spec_trans = weight_at(&self.spec_trans, uv);
        Weights {
            anisotropic: weight_at(&self.anisotropic, uv),
            roughness: self.roughness.eval_1(uv),
            metallic,
            clearcoat: weight_at(&self.clearcoat, uv),
            brdf: (1.0 - metallic) * (1.0 - spec_trans),
            bsdf: (1.0 - metallic) * spec_trans,
        }
    }

    #[inline]
    fn distribution(&self, w: &Weights) -> Microfacet {
        let (ax, ay) = calc_dist_params(w.anisotropic, w.roughness, self.anisotropic.is_some());
        Microfacet::new(MicrofacetType::Ggx, ax, ay)
    }

    /// Lobe-selection probabilities (spec reflect, spec trans, clearcoat, diffuse), normalised,
    /// for the dielectric Fresnel `f` of the main lobe (Mitsuba's `sample` and `pdf`).
    #[inline]
    fn probabilities(&self, w: &Weights, front_side: bool, f: f32) -> [f32; 4] {
        let srate = self.main_specular_sampling_rate;
        let (mut reflect, mut trans, mut clearcoat, mut diffuse) = if front_side {
            (
                srate * (1.0 - w.bsdf * (1.0 - f)),
                srate * w.bsdf * (1.0 - f),
                0.25 * w.clearcoat * self.clearcoat_sampling_rate,
                w.brdf * self.diffuse_reflectance_sampling_rate,
            )
        } else {
            (f, 1.0 - f, 0.0, 0.0)
        };
        if self.spec_trans.is_none() {
            trans = 0.0;
        }
        if self.clearcoat.is_none() {
            clearcoat = 0.0;
        }
        let rcp = 1.0 / (reflect + trans + clearcoat + diffuse);
        reflect *= rcp;
        trans *= rcp;
        clearcoat *= rcp;
        diffuse *= rcp;
        [reflect, trans, clearcoat, diffuse]
    }

    /// The half vector of (wi, wo), turned to +z: wi + wo for reflection, wi + η·wo for
    /// refraction (η along the path).
    #[inline]
    fn half_vector(wi: Vec3, wo: Vec3, reflect: bool, eta_path: f32) -> Vec3 {
        let wh = (wi + wo * if reflect { 1.0 } else { eta_path }).normalize_or_zero();
        mulsign(wh, wh.z)
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wi = si.wi;
        let cos_i = wi.z;
        if cos_i == 0.0 {
            return Color::BLACK;
        }
        let uv = si.uv;
        let w = self.weights(uv);
        let base_color = self.base_color.eval(uv);
        let cos_o = wo.z;
        let reflect = cos_i * cos_o > 0.0;
        let refract = cos_i * cos_o < 0.0;
        let front_side = cos_i > 0.0;
        let eta_path = if front_side { self.eta } else { 1.0 / self.eta };
        let inv_eta_path = if front_side { 1.0 / self.eta } else { self.eta };
        let distr = self.distribution(&w);
        let wh = Self::half_vector(wi, wo, reflect, eta_path);
        let fr = fresnel_dielectric(wi.dot(wh), self.eta);
        let f_dielectric = fr.r;

        let spec_reflect_active = reflect && mac_mic_compatible(wh, wi, wo, cos_i, true) && f_dielectric > 0.0;
        let clearcoat_active = self.clearcoat.is_some()
            && w.clearcoat > 0.0
            && reflect
            && mac_mic_compatible(wh, wi, wo, cos_i, true)
            && front_side;
        let spec_trans_active = self.spec_trans.is_some()
            && w.bsdf > 0.0
            && refract
            && mac_mic_compatible(wh, wi, wo, cos_i, false)
            && f_dielectric < 1.0;
        let diffuse_active = w.brdf > 0.0 && reflect && front_side;

        let d = distr.d(wh);
        let g = distr.g(wi, wo, wh);
        let mut value = Color::BLACK;

        if spec_reflect_active {
            let lum = if self.spec_tint.is_some() { base_color.luminance() } else { 1.0 };
            let spec_tint = weight_at(&self.spec_tint, uv);
            let f = principled_fresnel(
                f_dielectric,
                w.metallic,
                spec_tint,
                base_color,
                lum,
                wi.dot(wh),
                front_side,
                w.bsdf,
                self.eta,
                self.metallic.is_some(),
                self.spec_tint.is_some(),
            );
            value += f * (d * g / (4.0 * cos_i.abs()));
        }
        if spec_trans_active {
            // Solid-angle compression of radiance (Veach 1997, §5.2); importance keeps it.
            let scale = match mode {
                TransportMode::Radiance => inv_eta_path * inv_eta_path,
                TransportMode::Importance => 1.0,
            };
            let (wi_h, wo_h) = (wi.dot(wh), wo.dot(wh));
            let denom = wi_h + eta_path * wo_h;
            let t = (scale * (1.0 - f_dielectric) * d * g * eta_path * eta_path * wi_h * wo_h
                / (cos_i * denom * denom))
                .abs();
            value += base_color.sqrt() * (w.bsdf * t);
        }
        if clearcoat_active {
            let gloss = self.clearcoat_gloss.eval_1(uv);
            let fcc = calc_schlick_1(0.04, wi.dot(wh), self.eta);
            let dcc = Gtr1::for_gloss(gloss).eval(wh);
            let gcc = smith_ggx1(wi, wh, 0.25) * smith_ggx1(wo, wh, 0.25);
            value += Color::splat(w.clearcoat * 0.25 * fcc * dcc * gcc * cos_o.abs());
        }
        if diffuse_active {
            let fo = schlick_weight(cos_o.abs());
            let fi = schlick_weight(cos_i.abs());
            let f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
            let cos_theta_d = wh.dot(wo);
            let rr = 2.0 * w.roughness * cos_theta_d * cos_theta_d;
            let f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
            let lobe = if self.flatness.is_some() {
                let flatness = weight_at(&self.flatness, uv);
                let fss90 = rr / 2.0;
                let fss = lerp(1.0, fss90, fo) * lerp(1.0, fss90, fi);
                let f_ss = 1.25 * (fss * (1.0 / (cos_o.abs() + cos_i.abs()) - 0.5) + 0.5);
                lerp(f_diff + f_retro, f_ss, flatness)
            } else {
                f_diff + f_retro
            };
            value += base_color * (w.brdf * cos_o.abs() * INV_PI * lobe);
        }
        // Sheen has its own mask (Mitsuba's `sheen_active`), not the diffuse base's: it is on
        // where the base is off too (spec_trans = 1), as Mitsuba's vectorised variants
        // evaluate it (module documentation).
        let sheen = weight_at(&self.sheen, uv);
        if self.sheen.is_some() && sheen > 0.0 && reflect && front_side && 1.0 - w.metallic > 0.0 {
            let fd = schlick_weight(wh.dot(wo).abs());
            let c_sheen = if self.sheen_tint.is_some() {
                let sheen_tint = weight_at(&self.sheen_tint, uv);
                let c_tint = tint_color(base_color, base_color.luminance());
                Color::WHITE * (1.0 - sheen_tint) + c_tint * sheen_tint
            } else {
                Color::WHITE
            };
            value += c_sheen * (sheen * (1.0 - w.metallic) * fd * cos_o.abs());
        }
        value
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wi = si.wi;
        let cos_i = wi.z;
        if cos_i == 0.0 {
            return 0.0;
        }
        let w = self.weights(si.uv);
        let front_side = cos_i > 0.0;
        if !(front_side || self.spec_trans.is_some() && w.bsdf > 0.0) {
            // `sample` draws nothing here (module documentation).
            return 0.0;
        }
        let eta_path = if front_side { self.eta } else { 1.0 / self.eta };
        let cos_o = wo.z;
        let reflect = cos_i * cos_o > 0.0;
        let refract = cos_i * cos_o < 0.0;
        let wh = Self::half_vector(wi, wo, reflect, eta_path);
        let distr = self.distribution(&w);
        let f = fresnel_dielectric(wi.dot(wh), self.eta).r;
        let [p_reflect, p_trans, p_clearcoat, p_diffuse] = self.probabilities(&w, front_side, f);

        let (wi_h, wo_h) = (wi.dot(wh), wo.dot(wh));
        let dwh_dwo = if self.spec_trans.is_some() && !reflect {
            let denom = wi_h + eta_path * wo_h;
            (eta_path * eta_path * wo_h / (denom * denom)).abs()
        } else {
            (1.0 / (4.0 * wo_h)).abs()
        };
        let wi_front = mulsign(wi, cos_i);
        let mut pdf = 0.0;
        let reflect_macmic = reflect && mac_mic_compatible(wh, wi, wo, cos_i, true);
        if reflect_macmic {
            pdf += p_reflect * distr.pdf_visible(wi_front, wh) * dwh_dwo;
        }
        if reflect {
            pdf += p_diffuse * warp::cosine_hemisphere_pdf(wo);
        }
        if self.spec_trans.is_some() && refract && mac_mic_compatible(wh, wi, wo, cos_i, false) {
            pdf += p_trans * distr.pdf_visible(wi_front, wh) * dwh_dwo;
        }
        if self.clearcoat.is_some() && reflect_macmic {
            let gloss = self.clearcoat_gloss.eval_1(si.uv);
            pdf += p_clearcoat * Gtr1::for_gloss(gloss).pdf(wh) * dwh_dwo;
        }
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        let cos_i = wi.z;
        if cos_i == 0.0 {
            return None;
        }
        let w = self.weights(si.uv);
        let bsdf = if self.spec_trans.is_some() { w.bsdf } else { 0.0 };
        let front_side = cos_i > 0.0;
        if !(front_side || bsdf > 0.0) {
            return None;
        }
        let distr = self.distribution(&w);
        let (m_spec, _) = distr.sample_visible(mulsign(wi, cos_i), u2);
        let fr = fresnel_dielectric(wi.dot(m_spec), self.eta);
        let [_, p_trans, p_clearcoat, p_diffuse] = self.probabilities(&w, front_side, fr.r);

        let (wo, flags, eta) = if u1 < p_diffuse {
            let wo = warp::square_to_cosine_hemisphere(u2);
            if cos_i * wo.z <= 0.0 {
                return None;
            }
            (wo, BsdfFlags::DIFFUSE_REFLECTION, 1.0)
        } else if self.clearcoat.is_some() && u1 < p_diffuse + p_clearcoat {
            let m_cc = Gtr1::for_gloss(self.clearcoat_gloss.eval_1(si.uv)).sample(u2);
            let wo = reflect_about(wi, m_cc);
            if !(mac_mic_compatible(m_cc, wi, wo, cos_i, true) && cos_i * wo.z > 0.0) {
                return None;
            }
            (wo, BsdfFlags::GLOSSY_REFLECTION, 1.0)
        } else if self.spec_trans.is_some() && u1 < p_diffuse + p_clearcoat + p_trans {
            let wo = refract_about(wi, m_spec, fr.cos_theta_t, fr.eta_ti);
            if !(mac_mic_compatible(m_spec, wi, wo, cos_i, false) && cos_i * wo.z < 0.0) {
                return None;
            }
            (wo, BsdfFlags::GLOSSY_TRANSMISSION, fr.eta_it)
        } else {
            let wo = reflect_about(wi, m_spec);
            if !(mac_mic_compatible(m_spec, wi, wo, cos_i, true) && cos_i * wo.z > 0.0) {
                return None;
            }
            (wo, BsdfFlags::GLOSSY_REFLECTION, 1.0)
        };
        let pdf = self.pdf(mode, si, wo);
        if !positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(mode, si, wo) / pdf;
        Some(LocalSample { wo, pdf, weight, eta, flags })
    }
}
