//! Named values of Mitsuba scenes: indices of refraction by material name, and the rough
//! conversion of sampled spectra ("wavelength:value" pairs) to linear sRGB.

use crate::math::Color;

/// Mitsuba's table of named indices of refraction (`include/mitsuba/render/ior.h`).
pub const IOR_TABLE: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Index of refraction of a named material (case-insensitive).
pub fn ior_by_name(name: &str) -> Option<f32> {
    let lower = name.trim().to_ascii_lowercase();
    IOR_TABLE.iter().find(|(n, _)| *n == lower).map(|&(_, v)| v)
}

/// Piecewise-Gaussian lobe of the CIE 1931 fit of Wyman, Sloan and Shirley 2013 (eq. 2).
fn lobe(x: f64, mu: f64, s1: f64, s2: f64) -> f64 {
    let t = (x - mu) / if x < mu { s1 } else { s2 };
    (-0.5 * t * t).exp()
}

/// CIE 1931 colour matching functions, multi-lobe fit (Wyman et al. 2013, eq. 3).
fn cie_xyz(l: f64) -> [f64; 3] {
    let x =
        1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    [x, y, z]
}

fn xyz_to_linear_srgb(c: [f64; 3]) -> [f64; 3] {
    [
        3.2404542 * c[0] - 1.5371385 * c[1] - 0.4985314 * c[2],
        -0.9692660 * c[0] + 1.8760108 * c[1] + 0.0415560 * c[2],
        0.0556434 * c[0] - 0.2040259 * c[1] + 1.0572252 * c[2],
    ]
}

/// Integrates `f` against the CIE functions over 360–830 nm and converts to linear sRGB.
fn spectrum_rgb(f: impl Fn(f64) -> f64) -> [f64; 3] {
    let mut xyz = [0.0f64; 3];
    let mut l = 360.0;
    while l <= 830.0 {
        let v = f(l);
        let m = cie_xyz(l);
        for k in 0..3 {
            xyz[k] += m[k] * v;
        }
        l += 1.0;
    }
    xyz_to_linear_srgb(xyz)
}

/// Rough RGB of a sampled spectrum given as (wavelength in nm, value) pairs with increasing
/// wavelengths: linear interpolation between samples, zero outside them (as Mitsuba's
/// irregular spectrum), then normalised per channel so that a flat spectrum of value 1 over
/// the visible range maps to RGB (1, 1, 1). Negative channels are clamped to 0.
pub fn sampled_spectrum_to_rgb(pairs: &[(f64, f64)]) -> Color {
    let eval = |l: f64| -> f64 {
        match pairs {
            [] => 0.0,
            [(w, v)] => {
                if (l - w).abs() < 0.5 {
                    *v
                } else {
                    0.0
                }
            }
            _ => {
                if l < pairs[0].0 || l > pairs[pairs.len() - 1].0 {
                    return 0.0;
                }
                let i = pairs.partition_point(|&(w, _)| w <= l).clamp(1, pairs.len() - 1);
                let (w0, v0) = pairs[i - 1];
                let (w1, v1) = pairs[i];
                let t = if w1 > w0 { (l - w0) / (w1 - w0) } else { 0.0 };
                v0 + t * (v1 - v0)
            }
        }
    };
    let white = spectrum_rgb(|_| 1.0);
    let rgb = spectrum_rgb(eval);
    Color::new((rgb[0] / white[0]) as f32, (rgb[1] / white[1]) as f32, (rgb[2] / white[2]) as f32).map(|x| x.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_spectrum_is_grey_and_red_is_red() {
        let g = sampled_spectrum_to_rgb(&[(360.0, 0.5), (830.0, 0.5)]);
        assert!((g.r - 0.5).abs() < 1e-3 && (g.g - 0.5).abs() < 1e-3 && (g.b - 0.5).abs() < 1e-3, "{g:?}");
        let r = sampled_spectrum_to_rgb(&[(360.0, 0.0), (590.0, 0.0), (600.0, 1.0), (830.0, 1.0)]);
        assert!(r.r > 2.0 * r.g && r.r > 2.0 * r.b, "{r:?}");
    }

    #[test]
    fn ior_names() {
        assert_eq!(ior_by_name("BK7"), Some(1.5046));
        assert_eq!(ior_by_name("acrylic glass"), Some(1.49));
        assert_eq!(ior_by_name("unobtainium"), None);
    }
}
