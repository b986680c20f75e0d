//! `conductor` — a smooth conductor (metal): delta reflection weighted by the complex Fresnel
//! reflectance (as Mitsuba 3's `conductor`).
//!
//! | parameter            | type             | default | meaning |
//! |----------------------|------------------|---------|---------|
//! | material             | string           | none    | preset name (see [`named_conductor`]); `none` = perfect mirror |
//! | eta, k               | spectrum         | from `material` | real and imaginary part of the relative IOR |
//! | specular_reflectance | spectrum/texture | 1.0     | factor on the reflection |
//!
//! Material `none` is η = 0, k = 1, for which the Fresnel term is exactly 1.

use super::fresnel::{fresnel_conductor, reflect_local};
use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Conductor {
    pub eta: Color,
    pub k: Color,
    pub specular_reflectance: Texture,
}

impl Conductor {
    pub fn new(eta: Color, k: Color, specular_reflectance: Texture) -> Conductor {
        Conductor { eta: eta.sanitized(), k: k.sanitized(), specular_reflectance }
    }

    /// Material `none`: a perfect mirror scaled by `specular_reflectance`.
    pub fn mirror(specular_reflectance: Texture) -> Conductor {
        Conductor { eta: Color::BLACK, k: Color::WHITE, specular_reflectance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> Color {
        Color::BLACK
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> f32 {
        0.0
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, _u1: f32, _u2: Vec2) -> Option<LocalSample> {
        let cos_theta_i = si.wi.z;
        if cos_theta_i <= 0.0 {
            return None;
        }
        let weight = self.specular_reflectance.eval(si.uv) * fresnel_conductor(cos_theta_i, self.eta, self.k);
        Some(LocalSample { wo: reflect_local(si.wi), pdf: 1.0, weight, eta: 1.0, flags: BsdfFlags::DELTA_REFLECTION })
    }
}

#[inline]
fn rgb(eta: (f32, f32, f32), k: (f32, f32, f32)) -> (Color, Color) {
    (Color::new(eta.0, eta.1, eta.2), Color::new(k.0, k.1, k.2))
}

/// RGB (η, k) of a Mitsuba 3 conductor preset (`<string name="material" value="Au"/>`).
///
/// Source: Mitsuba 3.9.1 itself, variant `scalar_rgb`: the values of `eta` and `k` that
/// `mi.traverse(mi.load_dict({'type': 'conductor', 'material': NAME}))` reports, i.e. its
/// spectral data (`data/ior/NAME.{eta,k}.spd`, the PBRT / Luxpop set, Palik et al.) reduced to
/// linear sRGB by Mitsuba's `spectrum_list_to_srgb` (negative channels clamped to 0, as Mitsuba
/// does). `none` is the perfect mirror. `Ni` is accepted as an alias of `Ni_palik` (Mitsuba
/// itself only knows the latter).
#[rustfmt::skip]
pub fn named_conductor(name: &str) -> Option<(Color, Color)> {
    match name {
        "none" => Some((Color::BLACK, Color::WHITE)),
        "Ni" => named_conductor("Ni_palik"),
        "Ag" => Some(rgb((0.1552762, 0.116727956, 0.13838764), (4.8283544, 3.1222224, 2.1469011))),
        "Al" => Some(rgb((1.6575009, 0.8804047, 0.52124447), (9.223811, 6.269502, 4.837004))),
        "AlAs" => Some(rgb((3.605296, 3.2329378, 2.2163186), (0.0006794373, 0.0, 0.007512709))),
        "AlAs_palik" => Some(rgb((3.605296, 3.2329378, 2.2163186), (0.0006794373, 0.0, 0.007512709))),
        "AlSb" => Some(rgb((0.0, 4.1393747, 4.6692543), (0.0, 0.09400908, 1.30057))),
        "AlSb_palik" => Some(rgb((0.0, 4.1393747, 4.6692543), (0.0, 0.09400908, 1.30057))),
        "Au" => Some(rgb((0.14303598, 0.37530708, 1.4420453), (3.982997, 2.3855565, 1.6033592))),
        "Be" => Some(rgb((4.1850123, 3.1850293, 2.7840612), (3.835466, 3.0101223, 2.868994))),
        "Be_palik" => Some(rgb((4.1850123, 3.1850293, 2.7840612), (3.835466, 3.0101223, 2.868994))),
        "Cr" => Some(rgb((4.3696675, 2.9165053, 1.6549046), (5.206547, 4.231306, 3.7546988))),
        "CsI" => Some(rgb((2.1448996, 1.7023189, 1.6624272), (0.0, 0.0, 0.0))),
        "CsI_palik" => Some(rgb((2.1448996, 1.7023189, 1.6624272), (0.0, 0.0, 0.0))),
        "Cu" => Some(rgb((0.20100547, 0.9237495, 1.1022154), (3.9132621, 2.4530451, 2.1420898))),
        "Cu2O" => Some(rgb((3.5517726, 2.9498696, 2.7518754), (0.11420702, 0.19389686, 0.6061339))),
        "Cu2O_palik" => Some(rgb((3.5517726, 2.9498696, 2.7518754), (0.11420702, 0.19389686, 0.6061339))),
        "CuO" => Some(rgb((3.247541, 2.4478052, 2.2102196), (0.52108955, 0.57003075, 0.72217894))),
        "CuO_palik" => Some(rgb((3.247541, 2.4478052, 2.2102196), (0.52108955, 0.57003075, 0.72217894))),
        "Cu_palik" => Some(rgb((0.21322851, 0.9197154, 1.1024108), (3.9218733, 2.4573317, 2.136584))),
        "Hg" => Some(rgb((2.3989387, 1.440028, 0.9095704), (6.327587, 4.371925, 3.4217637))),
        "HgTe" => Some(rgb((4.77904, 3.2311962, 2.6599011), (1.6316127, 1.5808104, 1.7292874))),
        "HgTe_palik" => Some(rgb((4.77904, 3.2311962, 2.6599011), (1.6316127, 1.5808104, 1.7292874))),
        "Hg_palik" => Some(rgb((2.3989387, 1.440028, 0.9095704), (6.327587, 4.371925, 3.4217637))),
        "Ir" => Some(rgb((3.0863, 2.0821905, 1.6179146), (5.592153, 4.067088, 3.267312))),
        "Ir_palik" => Some(rgb((3.0863, 2.0821905, 1.6179146), (5.592153, 4.067088, 3.267312))),
        "K" => Some(rgb((0.06404319, 0.046409767, 0.038184915), (2.1041996, 1.34894, 0.9131259))),
        "K_palik" => Some(rgb((0.06404319, 0.046409767, 0.038184915), (2.1041996, 1.34894, 0.9131259))),
        "Li" => Some(rgb((0.26579094, 0.19561832, 0.22094862), (3.540155, 2.3111234, 1.6686072))),
        "Li_palik" => Some(rgb((0.26579094, 0.19561832, 0.22094862), (3.540155, 2.3111234, 1.6686072))),
        "MgO" => Some(rgb((2.0895839, 1.6507235, 1.594879), (4.3326952e-12, 0.0, 2.4986457e-11))),
        "MgO_palik" => Some(rgb((2.0895839, 1.6507235, 1.594879), (4.3326952e-12, 0.0, 2.4986457e-11))),
        "Mo" => Some(rgb((4.483974, 3.5251307, 2.7763104), (4.1114373, 3.420827, 3.1506073))),
        "Mo_palik" => Some(rgb((4.483974, 3.5251307, 2.7763104), (4.1114373, 3.420827, 3.1506073))),
        "Na_palik" => Some(rgb((0.060269356, 0.056140948, 0.061988432), (3.1792734, 2.1124904, 1.5790411))),
        "Nb" => Some(rgb((3.420074, 2.7900932, 2.3956294), (3.4413946, 2.7376661, 2.5797458))),
        "Nb_palik" => Some(rgb((3.420074, 2.7900932, 2.3956294), (3.4413946, 2.7376661, 2.5797458))),
        "Ni_palik" => Some(rgb((2.3673046, 1.6633731, 1.4670781), (4.4988117, 3.050153, 2.3454392))),
        "Rh" => Some(rgb((2.5857935, 1.8602164, 1.5542634), (6.7822604, 4.702987, 3.976073))),
        "Rh_palik" => Some(rgb((2.5857935, 1.8602164, 1.5542634), (6.7822604, 4.702987, 3.976073))),
        "Se" => Some(rgb((4.0583115, 2.842935, 2.8208535), (0.75404954, 0.6384435, 0.52180755))),
        "Se-e" => Some(rgb((5.722849, 4.165736, 4.0813384), (0.8711363, 1.1051575, 1.5653203))),
        "Se-e_palik" => Some(rgb((5.722849, 4.165736, 4.0813384), (0.8711363, 1.1051575, 1.5653203))),
        "Se_palik" => Some(rgb((4.0583115, 2.842935, 2.8208535), (0.75404954, 0.6384435, 0.52180755))),
        "SiC" => Some(rgb((3.1723416, 2.5259717, 2.4793706), (7.5376636e-07, 0.0, 1.0192531e-05))),
        "SiC_palik" => Some(rgb((3.1723416, 2.5259717, 2.4793706), (7.5376636e-07, 0.0, 1.0192531e-05))),
        "SnTe" => Some(rgb((4.5242496, 1.981645, 1.2815913), (0.0, 0.0, 0.0))),
        "SnTe_palik" => Some(rgb((4.5242496, 1.981645, 1.2815913), (0.0, 0.0, 0.0))),
        "Ta" => Some(rgb((2.062721, 2.3929389, 2.6279287), (2.4083598, 1.7414864, 1.9470278))),
        "Ta_palik" => Some(rgb((2.062721, 2.3929389, 2.6279287), (2.4083598, 1.7414864, 1.9470278))),
        "Te" => Some(rgb((7.3902335, 4.482105, 2.637106), (3.2560222, 3.5270588, 3.2920542))),
        "Te-e" => Some(rgb((7.508907, 4.2964287, 2.3699877), (5.5839286, 4.947205, 3.9975922))),
        "Te-e_palik" => Some(rgb((7.508907, 4.2964287, 2.3699877), (5.5839286, 4.947205, 3.9975922))),
        "Te_palik" => Some(rgb((7.3902335, 4.482105, 2.637106), (3.2560222, 3.5270588, 3.2920542))),
        "ThF4" => Some(rgb((1.8307136, 1.4422286, 1.3876476), (0.0, 0.0, 0.0))),
        "ThF4_palik" => Some(rgb((1.8307136, 1.4422286, 1.3876476), (0.0, 0.0, 0.0))),
        "TiC" => Some(rgb((3.7005284, 2.8374221, 2.582287), (3.265635, 2.3515892, 2.1727905))),
        "TiC_palik" => Some(rgb((3.7005284, 2.8374221, 2.582287), (3.265635, 2.3515892, 2.1727905))),
        "TiN" => Some(rgb((1.6484497, 1.150516, 1.3798234), (3.368328, 1.9434981, 1.1020677))),
        "TiN_palik" => Some(rgb((1.6484497, 1.150516, 1.3798234), (3.368328, 1.9434981, 1.1020677))),
        "TiO2" => Some(rgb((3.45661, 2.8017359, 2.905175), (0.00010526484, 0.0, 0.0006528865))),
        "TiO2-e" => Some(rgb((3.1065645, 2.5131683, 2.5824444), (2.9751605e-05, 0.0, 0.00018269809))),
        "TiO2-e_palik" => Some(rgb((3.1065645, 2.5131683, 2.5824444), (2.9751605e-05, 0.0, 0.00018269809))),
        "TiO2_palik" => Some(rgb((3.45661, 2.8017359, 2.905175), (0.00010526484, 0.0, 0.0006528865))),
        "VC" => Some(rgb((3.657566, 2.752736, 2.532672), (3.0683007, 2.1986873, 1.9631927))),
        "VC_palik" => Some(rgb((3.657566, 2.752736, 2.532672), (3.0683007, 2.1986873, 1.9631927))),
        "VN" => Some(rgb((2.8656023, 2.119189, 1.9400911), (3.0322425, 2.0561156, 1.6163063))),
        "VN_palik" => Some(rgb((2.8656023, 2.119189, 1.9400911), (3.0322425, 2.0561156, 1.6163063))),
        "V_palik" => Some(rgb((4.277582, 3.5129488, 2.7610714), (3.4913008, 2.8894548, 3.111522))),
        "W" => Some(rgb((4.3708167, 3.3002465, 2.9984074), (3.5006406, 2.604874, 2.2732332))),
        "a-C" => Some(rgb((2.9440458, 2.2271364, 1.9681617), (0.8874649, 0.7992985, 0.81529))),
        "d-C" => Some(rgb((2.7087197, 2.3188257, 2.2288976), (0.0, 0.0, 0.0))),
        "d-C_palik" => Some(rgb((2.7087197, 2.3188257, 2.2288976), (0.0, 0.0, 0.0))),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_exist_and_are_valid() {
        for name in ["Au", "Ag", "Cu", "Al", "Cr", "W", "Ni", "Ni_palik", "none", "Cu_palik", "a-C"] {
            let (eta, k) = named_conductor(name).unwrap_or_else(|| panic!("{name} missing"));
            assert!(eta.is_valid() && k.is_valid(), "{name}");
        }
        assert!(named_conductor("gold").is_none());
        // Gold reflects red more than blue at normal incidence.
        let (eta, k) = named_conductor("Au").unwrap_or((Color::BLACK, Color::BLACK));
        let f = fresnel_conductor(1.0, eta, k);
        assert!(f.r > 0.9 && f.b < 0.5, "{f:?}");
    }
}
