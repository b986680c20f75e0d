//! Spectra in an RGB renderer, reduced to linear sRGB exactly as Mitsuba 3's RGB variants do
//! (`Properties::get_texture_impl` in `src/core/properties.cpp`, `spectrum_list_to_srgb` in
//! `src/core/spectrum.cpp`, the CIE 1931 and D65 tables of `include/mitsuba/core/spectrum.h`).
//!
//! How a `<spectrum>` becomes RGB depends on what reads it ([`SpectrumRole`]):
//!
//! | spectrum        | reflectance (bounded)              | unbounded (`eta`, `k`, …)      | emission (`radiance`, `intensity`, …) |
//! |-----------------|------------------------------------|--------------------------------|---------------------------------------|
//! | uniform `v`     | `v`                                | `v`                            | `v · xyz_to_srgb(1, 1, 1)` = `v · (1.2048, 0.9483, 0.9089)` |
//! | sampled pairs   | ∫ s · D65 · CIE → sRGB, clipped to [0, 1] | ∫ s · D65 · CIE → sRGB, ≥ 0 | ∫ s · CIE → sRGB (no D65), ≥ 0 |
//!
//! The integral is Mitsuba's: 1000 equally spaced wavelengths over 360–830 nm, the spectrum
//! linearly interpolated between its samples and zero outside them, normalised so that a unit
//! spectrum has luminance 1 (Y / 106.75…; D65 / 98.997…).

// Tables and constants are quoted digit for digit from Mitsuba, as are the values it printed.
#![allow(clippy::excessive_precision)]

use super::Color;

/// Smallest and largest wavelength of the CIE tables (nm).
pub const CIE_MIN: f64 = 360.0;
pub const CIE_MAX: f64 = 830.0;
const CIE_SAMPLES: usize = 95;
/// A unit spectrum integrates to luminance 1 (`MI_CIE_Y_NORMALIZATION`).
const CIE_Y_NORMALIZATION: f64 = 1.0 / 106.7502593994140625;
/// The D65 table integrates to luminance 1 (`MI_CIE_D65_NORMALIZATION`).
const CIE_D65_NORMALIZATION: f64 = 1.0 / 98.99741751876255;
/// Wavelengths at which `spectrum_list_to_srgb` evaluates the integrand.
const INTEGRATION_STEPS: usize = 1000;

/// How the reader of a spectrum uses it (Mitsuba's `get_texture`, `get_unbounded_texture` and
/// `get_emissive_texture`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumRole {
    /// A reflectance or transmittance: weighted by D65, clipped to [0, 1].
    Reflectance,
    /// A physical quantity that may exceed 1 (a conductor's `eta` and `k`, roughness): weighted
    /// by D65, negative channels clipped to 0.
    Unbounded,
    /// Emitted radiance, intensity or irradiance: no D65 weight, negative channels clipped to 0;
    /// a uniform spectrum is not grey in sRGB (its white point is D65).
    Emission,
}

/// A `<spectrum>` value: one number for all wavelengths, or samples at increasing wavelengths.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    Uniform(f64),
    /// (wavelength in nm, value) pairs, at least two, wavelengths strictly increasing.
    Sampled(Vec<(f64, f64)>),
}

impl Spectrum {
    /// A sampled spectrum, checked as Mitsuba checks it (`Properties::Spectrum`).
    pub fn sampled(pairs: Vec<(f64, f64)>) -> Result<Spectrum, String> {
        if pairs.len() < 2 {
            return Err(format!("a sampled spectrum needs at least two wavelength:value pairs, got {}", pairs.len()));
        }
        if let Some(&(w, v)) = pairs.iter().find(|(w, v)| !w.is_finite() || !v.is_finite()) {
            return Err(format!("the spectrum has a NaN or infinite entry ({w}:{v})"));
        }
        if let Some(i) = (1..pairs.len()).find(|&i| pairs[i].0 <= pairs[i - 1].0) {
            return Err(format!("wavelengths must increase ({} after {})", pairs[i].0, pairs[i - 1].0));
        }
        Ok(Spectrum::Sampled(pairs))
    }

    /// Parses a `value` attribute: one number (uniform) or `wavelength:value` pairs separated by
    /// commas or spaces (Mitsuba's `Properties::Spectrum(std::string_view)`).
    pub fn parse(s: &str) -> Result<Spectrum, String> {
        let tokens: Vec<&str> = s.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).collect();
        match tokens.as_slice() {
            [] => return Err("empty spectrum".into()),
            [t] if !t.contains(':') => {
                let v: f64 =
                    t.parse().map_err(|_| format!("expected a number or wavelength:value pairs, got '{t}'"))?;
                if !v.is_finite() {
                    return Err(format!("the spectrum value '{t}' is NaN or infinite"));
                }
                return Ok(Spectrum::Uniform(v));
            }
            _ => {}
        }
        let mut pairs = Vec::with_capacity(tokens.len());
        for t in tokens {
            let (w, v) = t.split_once(':').ok_or_else(|| format!("expected wavelength:value pairs, got '{t}'"))?;
            let w: f64 = w.trim().parse().map_err(|_| format!("bad wavelength '{w}' in '{t}'"))?;
            let v: f64 = v.trim().parse().map_err(|_| format!("bad value '{v}' in '{t}'"))?;
            pairs.push((w, v));
        }
        Spectrum::sampled(pairs)
    }

    /// Parses the text of a `.spd` file: one `wavelength value` pair per line, `#` comment
    /// lines and blank lines skipped, anything after the two numbers ignored (Mitsuba's
    /// `Properties::Spectrum(const fs::path &)`). Errors name the 1-based line.
    pub fn parse_spd(text: &str) -> Result<Spectrum, String> {
        let mut pairs = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut it = line.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty());
            let mut number = |what: &str| -> Result<f64, String> {
                let t = it.next().ok_or_else(|| format!("line {}: no {what} in '{line}'", i + 1))?;
                t.parse::<f64>().map_err(|_| format!("line {}: expected a {what}, got '{t}'", i + 1))
            };
            let w = number("wavelength")?;
            let v = number("value")?;
            pairs.push((w, v));
        }
        Spectrum::sampled(pairs)
    }

    /// The linear sRGB colour Mitsuba 3's RGB variants give this spectrum when read as `role`.
    pub fn to_rgb(&self, role: SpectrumRole) -> Color {
        match (self, role) {
            (Spectrum::Uniform(v), SpectrumRole::Emission) => {
                let w = xyz_to_srgb([1.0; 3]);
                Color::new((v * w[0]) as f32, (v * w[1]) as f32, (v * w[2]) as f32)
            }
            (Spectrum::Uniform(v), _) => Color::splat(*v as f32),
            (Spectrum::Sampled(pairs), role) => {
                let bounded = role == SpectrumRole::Reflectance;
                let d65 = role != SpectrumRole::Emission;
                let c = spectrum_list_to_srgb(pairs, bounded, d65);
                Color::new(c[0] as f32, c[1] as f32, c[2] as f32)
            }
        }
    }
}

/// Mitsuba's `spectrum_list_to_srgb`: integrates the piecewise linear spectrum against the
/// CIE 1931 functions (times D65 when `d65`) and converts XYZ to linear sRGB; clips to [0, 1]
/// when `bounded`, else clips negative channels to 0. `pairs` has at least two entries.
pub fn spectrum_list_to_srgb(pairs: &[(f64, f64)], bounded: bool, d65: bool) -> [f64; 3] {
    let (first, last) = (pairs[0].0, pairs[pairs.len() - 1].0);
    let mut xyz = [0.0f64; 3];
    for i in 0..INTEGRATION_STEPS {
        let w = CIE_MIN + (i as f64 / (INTEGRATION_STEPS - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < first || w > last {
            continue;
        }
        // The interval [w0, w1] holding w (the last one for w == last).
        let index = (pairs.partition_point(|&(x, _)| x <= w).max(1) - 1).min(pairs.len() - 2);
        let ((w0, v0), (w1, v1)) = (pairs[index], pairs[index + 1]);
        let v = ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1);
        let weight = v * if d65 { table(&D65, w) * CIE_D65_NORMALIZATION } else { 1.0 };
        xyz[0] += table(&CIE_X, w) * weight;
        xyz[1] += table(&CIE_Y, w) * weight;
        xyz[2] += table(&CIE_Z, w) * weight;
    }
    let norm = (CIE_MAX - CIE_MIN) * CIE_Y_NORMALIZATION / INTEGRATION_STEPS as f64;
    let rgb = xyz_to_srgb(xyz.map(|c| c * norm));
    if bounded {
        rgb.map(|c| c.clamp(0.0, 1.0))
    } else {
        rgb.map(|c| c.max(0.0))
    }
}

/// CIE XYZ to linear sRGB (ITU-R BT.709 primaries, D65 white), Mitsuba's `xyz_to_srgb`
/// (single-precision coefficients).
pub fn xyz_to_srgb(c: [f64; 3]) -> [f64; 3] {
    const M: [[f32; 3]; 3] =
        [[3.240479, -1.537150, -0.498535], [-0.969256, 1.875991, 0.041556], [0.055648, -0.204043, 1.057311]];
    M.map(|row| row[0] as f64 * c[0] + row[1] as f64 * c[1] + row[2] as f64 * c[2])
}

/// Linear interpolation in a table sampled every 5 nm over [CIE_MIN, CIE_MAX]; 0 outside.
fn table(t: &[f32; CIE_SAMPLES], w: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return 0.0;
    }
    let x = (w - CIE_MIN) * ((CIE_SAMPLES - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (x as usize).min(CIE_SAMPLES - 2);
    let w1 = x - i0 as f64;
    (1.0 - w1) * t[i0] as f64 + w1 * t[i0 + 1] as f64
}

/// CIE 1931 2° colour matching functions x̄, ȳ, z̄ at 360, 365, …, 830 nm (Mitsuba 3
/// `src/core/spectrum.cpp`, `cie1931_tbl`).
#[rustfmt::skip]
const CIE_X: [f32; CIE_SAMPLES] = [
    0.000129900000, 0.000232100000, 0.000414900000, 0.000741600000, 0.001368000000, 0.002236000000,
    0.004243000000, 0.007650000000, 0.014310000000, 0.023190000000, 0.043510000000, 0.077630000000,
    0.134380000000, 0.214770000000, 0.283900000000, 0.328500000000, 0.348280000000, 0.348060000000,
    0.336200000000, 0.318700000000, 0.290800000000, 0.251100000000, 0.195360000000, 0.142100000000,
    0.095640000000, 0.057950010000, 0.032010000000, 0.014700000000, 0.004900000000, 0.002400000000,
    0.009300000000, 0.029100000000, 0.063270000000, 0.109600000000, 0.165500000000, 0.225749900000,
    0.290400000000, 0.359700000000, 0.433449900000, 0.512050100000, 0.594500000000, 0.678400000000,
    0.762100000000, 0.842500000000, 0.916300000000, 0.978600000000, 1.026300000000, 1.056700000000,
    1.062200000000, 1.045600000000, 1.002600000000, 0.938400000000, 0.854449900000, 0.751400000000,
    0.642400000000, 0.541900000000, 0.447900000000, 0.360800000000, 0.283500000000, 0.218700000000,
    0.164900000000, 0.121200000000, 0.087400000000, 0.063600000000, 0.046770000000, 0.032900000000,
    0.022700000000, 0.015840000000, 0.011359160000, 0.008110916000, 0.005790346000, 0.004109457000,
    0.002899327000, 0.002049190000, 0.001439971000, 0.000999949300, 0.000690078600, 0.000476021300,
    0.000332301100, 0.000234826100, 0.000166150500, 0.000117413000, 0.000083075270, 0.000058706520,
    0.000041509940, 0.000029353260, 0.000020673830, 0.000014559770, 0.000010253980, 0.000007221456,
    0.000005085868, 0.000003581652, 0.000002522525, 0.000001776509, 0.000001251141,
];
#[rustfmt::skip]
const CIE_Y: [f32; CIE_SAMPLES] = [
    0.000003917000, 0.000006965000, 0.000012390000, 0.000022020000, 0.000039000000, 0.000064000000,
    0.000120000000, 0.000217000000, 0.000396000000, 0.000640000000, 0.001210000000, 0.002180000000,
    0.004000000000, 0.007300000000, 0.011600000000, 0.016840000000, 0.023000000000, 0.029800000000,
    0.038000000000, 0.048000000000, 0.060000000000, 0.073900000000, 0.090980000000, 0.112600000000,
    0.139020000000, 0.169300000000, 0.208020000000, 0.258600000000, 0.323000000000, 0.407300000000,
    0.503000000000, 0.608200000000, 0.710000000000, 0.793200000000, 0.862000000000, 0.914850100000,
    0.954000000000, 0.980300000000, 0.994950100000, 1.000000000000, 0.995000000000, 0.978600000000,
    0.952000000000, 0.915400000000, 0.870000000000, 0.816300000000, 0.757000000000, 0.694900000000,
    0.631000000000, 0.566800000000, 0.503000000000, 0.441200000000, 0.381000000000, 0.321000000000,
    0.265000000000, 0.217000000000, 0.175000000000, 0.138200000000, 0.107000000000, 0.081600000000,
    0.061000000000, 0.044580000000, 0.032000000000, 0.023200000000, 0.017000000000, 0.011920000000,
    0.008210000000, 0.005723000000, 0.004102000000, 0.002929000000, 0.002091000000, 0.001484000000,
    0.001047000000, 0.000740000000, 0.000520000000, 0.000361100000, 0.000249200000, 0.000171900000,
    0.000120000000, 0.000084800000, 0.000060000000, 0.000042400000, 0.000030000000, 0.000021200000,
    0.000014990000, 0.000010600000, 0.000007465700, 0.000005257800, 0.000003702900, 0.000002607800,
    0.000001836600, 0.000001293400, 0.000000910930, 0.000000641530, 0.000000451810,
];
#[rustfmt::skip]
const CIE_Z: [f32; CIE_SAMPLES] = [
    0.000606100000, 0.001086000000, 0.001946000000, 0.003486000000, 0.006450001000, 0.010549990000,
    0.020050010000, 0.036210000000, 0.067850010000, 0.110200000000, 0.207400000000, 0.371300000000,
    0.645600000000, 1.039050100000, 1.385600000000, 1.622960000000, 1.747060000000, 1.782600000000,
    1.772110000000, 1.744100000000, 1.669200000000, 1.528100000000, 1.287640000000, 1.041900000000,
    0.812950100000, 0.616200000000, 0.465180000000, 0.353300000000, 0.272000000000, 0.212300000000,
    0.158200000000, 0.111700000000, 0.078249990000, 0.057250010000, 0.042160000000, 0.029840000000,
    0.020300000000, 0.013400000000, 0.008749999000, 0.005749999000, 0.003900000000, 0.002749999000,
    0.002100000000, 0.001800000000, 0.001650001000, 0.001400000000, 0.001100000000, 0.001000000000,
    0.000800000000, 0.000600000000, 0.000340000000, 0.000240000000, 0.000190000000, 0.000100000000,
    0.000049999990, 0.000030000000, 0.000020000000, 0.000010000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
    0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000, 0.000000000000,
];

/// CIE D65 illuminant, relative spectral power (100 at 560 nm), same sampling
/// (Mitsuba 3 `include/mitsuba/core/spectrum.h`, `d65_table`).
#[rustfmt::skip]
const D65: [f32; CIE_SAMPLES] = [
    46.6383, 49.3637, 52.0891, 51.0323, 49.9755, 52.3118, 54.6482, 68.7015,
    82.7549, 87.1204, 91.486, 92.4589, 93.4318, 90.057, 86.6823, 95.7736,
    104.865, 110.936, 117.008, 117.41, 117.812, 116.336, 114.861, 115.392,
    115.923, 112.367, 108.811, 109.082, 109.354, 108.578, 107.802, 106.296,
    104.79, 106.239, 107.689, 106.047, 104.405, 104.225, 104.046, 102.023,
    100.0, 98.1671, 96.3342, 96.0611, 95.788, 92.2368, 88.6856, 89.3459,
    90.0062, 89.8026, 89.5991, 88.6489, 87.6987, 85.4936, 83.2886, 83.4939,
    83.6992, 81.863, 80.0268, 80.1207, 80.2146, 81.2462, 82.2778, 80.281,
    78.2842, 74.0027, 69.7213, 70.6652, 71.6091, 72.979, 74.349, 67.9765,
    61.604, 65.7448, 69.8856, 72.4863, 75.087, 69.3398, 63.5927, 55.0054,
    46.4182, 56.6118, 66.8054, 65.0941, 63.3828, 63.8434, 64.304, 61.8779,
    59.4519, 55.7054, 51.959, 54.6998, 57.4406, 58.8765, 60.3125,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Mitsuba 3.9.1, `scalar_rgb`: the `value` that `mi.traverse` reports for the texture
    /// the XML parser made of each spectrum (bench script: see the commit that added this).
    fn assert_mitsuba(label: &str, s: &str, role: SpectrumRole, expected: [f32; 3]) {
        let got = Spectrum::parse(s).unwrap().to_rgb(role).to_array();
        for k in 0..3 {
            let tol = 2e-6 * expected[k].abs().max(1.0);
            assert!((got[k] - expected[k]).abs() <= tol, "{label}: caustic {got:?}, Mitsuba {expected:?}");
        }
    }

    #[test]
    fn emission_spectra_match_mitsuba() {
        use SpectrumRole::Emission;
        assert_mitsuba("area", "400:0, 500:8, 600:15.6, 700:18.4", Emission, [20.710836, 10.854634, 2.771152]);
        assert_mitsuba("uniform", "2", Emission, [2.4095879, 1.896582, 1.8178321]);
        assert_mitsuba("constant", "400:1, 700:2", Emission, [2.1400003, 1.404241, 1.0171397]);
        assert_mitsuba("point", "450:3 550:1 650:0.5", Emission, [0.30828497, 1.3255125, 1.2688519]);
    }

    #[test]
    fn reflectance_spectra_match_mitsuba() {
        use SpectrumRole::Reflectance;
        assert_mitsuba(
            "pairs",
            "400:0.1, 500:0.5, 600:0.7, 700:0.2",
            Reflectance,
            [0.62860447, 0.60458076, 0.27862507],
        );
        assert_mitsuba("flat", "400:0.78, 500:0.78, 600:0.78, 700:0.78", Reflectance, [0.77636677, 0.77981, 0.7760291]);
        assert_mitsuba("clipped above", "360:2, 830:2", Reflectance, [1.0, 1.0, 1.0]);
        assert_mitsuba("clipped below", "500:0, 520:1, 560:1, 580:0", Reflectance, [0.0, 0.7771394, 0.0]);
        assert_mitsuba("uniform", "0.5", Reflectance, [0.5, 0.5, 0.5]);
    }

    #[test]
    fn unbounded_spectra_match_mitsuba() {
        use SpectrumRole::Unbounded;
        assert_mitsuba("eta", "400:1.2, 700:0.3", Unbounded, [0.47067705, 0.77089775, 1.0714531]);
        assert_mitsuba("k", "400:3, 600:4", Unbounded, [0.72284013, 3.871861, 3.239224]);
        assert_mitsuba("uniform", "3", Unbounded, [3.0, 3.0, 3.0]);
    }

    #[test]
    fn spd_files_match_mitsuba() {
        let eta = Spectrum::parse_spd(include_str!("../../../../scenes/reference/spectra/Cu.eta.spd")).unwrap();
        let k = Spectrum::parse_spd(include_str!("../../../../scenes/reference/spectra/Cu.k.spd")).unwrap();
        let close = |got: Color, want: [f32; 3]| (0..3).all(|i| (got[i] - want[i]).abs() <= 2e-6 * want[i].max(1.0));
        // <spectrum name="eta" filename="Cu.eta.spd"/> on a conductor (get_unbounded_texture).
        let (e, kk) = (eta.to_rgb(SpectrumRole::Unbounded), k.to_rgb(SpectrumRole::Unbounded));
        assert!(close(e, [0.10505588, 0.97681886, 1.2032282]), "{e:?}");
        assert!(close(kk, [3.2701628, 2.5896027, 2.366343]), "{kk:?}");
        // The named material "Cu" reduces the same files without D65 (ior.h's ior_from_file):
        // the table of named conductors was printed by Mitsuba, this recomputes it.
        let Spectrum::Sampled(pairs) = &eta else { panic!() };
        let c = spectrum_list_to_srgb(pairs, false, false);
        let named = [0.2010054737329483, 0.9237495064735413, 1.1022154092788696];
        assert!((0..3).all(|i| (c[i] - named[i]).abs() < 2e-6), "{c:?}");
    }

    #[test]
    fn parse_errors_say_what_is_wrong() {
        assert!(Spectrum::parse("").unwrap_err().contains("empty"));
        assert!(Spectrum::parse("400:1").unwrap_err().contains("at least two"));
        assert!(Spectrum::parse("500:1, 400:2").unwrap_err().contains("must increase"));
        assert!(Spectrum::parse("400:1, 500").unwrap_err().contains("wavelength:value"));
        assert!(Spectrum::parse("400:x, 500:1").unwrap_err().contains("bad value"));
        assert!(Spectrum::parse("0.5 0.5").unwrap_err().contains("wavelength:value"));
        assert!(Spectrum::parse("nan").unwrap_err().contains("NaN"));
        assert!(Spectrum::parse_spd("# only a comment\n").unwrap_err().contains("at least two"));
        assert!(Spectrum::parse_spd("400 1\n500\n").unwrap_err().contains("line 2"));
        assert_eq!(
            Spectrum::parse_spd("# c\n\n400 1 # note\n500 2\n").unwrap(),
            Spectrum::Sampled(vec![(400.0, 1.0), (500.0, 2.0)])
        );
    }
}
