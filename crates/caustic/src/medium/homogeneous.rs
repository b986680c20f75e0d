//! `homogeneous` — a medium of constant density (Mitsuba 3's `homogeneous`).
//!
//! | parameter       | type          | default | meaning |
//! |-----------------|---------------|---------|---------|
//! | sigma_t         | float, rgb or constvolume | 1 | extinction coefficient (per scene unit), before `scale`; an `<rgb>` must lie in [0, 1] (Mitsuba 3 reads it as a bounded reflectance: larger extinctions through `scale`) |
//! | albedo          | float, rgb or constvolume | 0.75 | single-scattering albedo σ_s/σ_t, in [0, 1] |
//! | scale           | float         | 1       | multiplies `sigma_t` |
//! | sample_emitters | boolean       | true    | next-event estimation at scattering vertices in this medium |
//! | (nested phase)  | phase         | isotropic | the phase function |
//!
//! Closed forms: transmittance T(t) = exp(−σ_t t) per channel; free-flight distances are
//! sampled by inverting it, t = −ln(1 − u)/σ_t (pbrt-v4 §14.1.1, Mitsuba 3's
//! `HomogeneousMedium::sample_interaction`).
//!
//! RGB extinction (spectrally varying σ_t): the distance is sampled with one channel's
//! extinction. How the sample is weighted is [`ChannelPdf`]:
//! * `Path` (the default): single-sample spectral MIS over whole paths (the balance heuristic
//!   over the three channels' path densities, Veach 1997 §9.2.4; pbrt-v4's `r_u` rescaled
//!   path probabilities, §14.1.4; Mitsuba 3's volpathmis): one channel per path, and the walk
//!   keeps the ratio of every channel's path density to the chosen one's
//!   (`transport::SubpathState::spectral_pdf`). Throughput weights stay bounded by 3 · albedo
//!   per scattering in every channel;
//! * `Segment`: the same one segment at a time (the channel drawn anew per segment, the
//!   sample divided by the average of the channels' densities for that segment);
//! * `Single`: Mitsuba 3 volpath's estimator, the sample divided by the chosen channel's
//!   density alone: T(t)σ_s / (σ_t,c T_c(t)) at a collision, T(t)/T_c(t) at the surface,
//!   unbounded as T_k/T_c in chromatic media.
//!
//! All three are unbiased. The measurement that chose `Path` is in bench/RESULTS.md
//! ("Participating media: RGB free-flight sampling").

use super::MediumSample;
use crate::math::{Color, Sampler};

/// How an RGB free-flight sample is weighted (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelPdf {
    /// Spectral MIS over whole paths (the default; the walk's `spectral_pdf`).
    Path,
    /// Spectral MIS per segment: the average of the three channels' densities.
    Segment,
    /// The sampled channel's density only (Mitsuba 3's volpath).
    Single,
}

/// A free-flight sample drawn with one channel's extinction, for spectral MIS over paths:
/// the sample's value (σ_s·T at a collision, T at the end) and its density under each
/// channel's strategy (σ_t,k T_k at a collision, T_k at the end).
#[derive(Clone, Copy, Debug)]
pub struct ChannelSample {
    pub t: f32,
    pub scattered: bool,
    pub value: Color,
    pub pdf: Color,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homogeneous {
    /// Extinction σ_t (after `scale`) and scattering σ_s = albedo · σ_t.
    pub sigma_t: Color,
    pub sigma_s: Color,
    pub channel_pdf: ChannelPdf,
}

/// e^{−σ t} with e^{−0·∞} = 1.
#[inline]
fn tr1(sigma: f32, t: f32) -> f32 {
    if sigma == 0.0 {
        1.0
    } else {
        (-sigma * t).exp()
    }
}

impl Homogeneous {
    /// `sigma_t` already scaled; `albedo` in [0, 1] (the loader checks both).
    pub fn new(sigma_t: Color, albedo: Color) -> Homogeneous {
        Homogeneous { sigma_t, sigma_s: sigma_t * albedo, channel_pdf: ChannelPdf::Path }
    }

    /// T(t) per channel.
    #[inline]
    pub fn transmittance(&self, t: f32) -> Color {
        Color::new(tr1(self.sigma_t.r, t), tr1(self.sigma_t.g, t), tr1(self.sigma_t.b, t))
    }

    /// Density of a collision at `t` given the transmittance there, and of passing `t`
    /// without one (module documentation: averaged over channels, or channel `c`'s).
    #[inline]
    fn densities(&self, tr: Color, c: usize) -> (f32, f32) {
        let coll = self.sigma_t * tr;
        match self.channel_pdf {
            ChannelPdf::Path | ChannelPdf::Segment => (coll.average(), tr.average()),
            ChannelPdf::Single => (coll.to_array()[c], tr.to_array()[c]),
        }
    }

    /// Free-flight sampling along `[0, tmax)` (see [`MediumSample`]). Consumes two 1D samples
    /// (channel, distance) unless the medium is vacuum.
    #[inline]
    pub fn sample_interaction(&self, tmax: f32, sampler: &mut Sampler) -> MediumSample {
        if self.sigma_t.is_black() {
            return MediumSample::passed(tmax);
        }
        let c = ((sampler.next_1d() * 3.0) as usize).min(2);
        let u = sampler.next_1d();
        let sigma_c = self.sigma_t.to_array()[c];
        let t = if sigma_c > 0.0 { -(1.0 - u).ln() / sigma_c } else { f32::INFINITY };
        if t < tmax {
            let tr = self.transmittance(t);
            let (p, _) = self.densities(tr, c);
            let weight = if p > 0.0 { self.sigma_s * tr / p } else { Color::BLACK };
            // Reverse: the same density for the segment walked back to a surface start.
            MediumSample { t, scattered: true, weight, pdf_forward: p, pdf_reverse: tr.average() }
        } else {
            let tr = self.transmittance(tmax);
            let (_, p) = self.densities(tr, c);
            let weight = if p > 0.0 { tr / p } else { Color::BLACK };
            MediumSample { t: tmax, scattered: false, weight, pdf_forward: p, pdf_reverse: p }
        }
    }

    /// Free-flight sampling along `[0, tmax)` with channel `channel`'s extinction (see
    /// [`ChannelSample`]). Consumes one 1D sample unless the medium is vacuum.
    #[inline]
    pub fn sample_channel(&self, tmax: f32, channel: usize, sampler: &mut Sampler) -> ChannelSample {
        if self.sigma_t.is_black() {
            return ChannelSample { t: tmax, scattered: false, value: Color::WHITE, pdf: Color::WHITE };
        }
        let sigma_c = self.sigma_t.to_array()[channel.min(2)];
        let u = sampler.next_1d();
        let t = if sigma_c > 0.0 { -(1.0 - u).ln() / sigma_c } else { f32::INFINITY };
        if t < tmax {
            let tr = self.transmittance(t);
            ChannelSample { t, scattered: true, value: self.sigma_s * tr, pdf: self.sigma_t * tr }
        } else {
            let tr = self.transmittance(tmax);
            ChannelSample { t: tmax, scattered: false, value: tr, pdf: tr }
        }
    }

    /// Single-scattering albedo σ_s/σ_t (0 where σ_t = 0).
    pub fn albedo(&self) -> Color {
        self.sigma_s.safe_div(self.sigma_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::chi2::pearson;

    /// Free-flight distances against their density, binned in the cdf of the claimed density
    /// on [0, tmax) plus one bin for "reached tmax": both channel modes, grey and chromatic.
    #[test]
    fn free_flight_sampling_chi2() {
        let media = [
            Homogeneous::new(Color::splat(1.3), Color::splat(0.8)),
            Homogeneous::new(Color::new(0.5, 2.0, 6.0), Color::WHITE),
            Homogeneous::new(Color::new(0.0, 1.0, 3.0), Color::WHITE),
        ];
        let tmax = 1.2f32;
        let bins = 40;
        let n = 200_000;
        for m in media {
            let m = Homogeneous { channel_pdf: ChannelPdf::Segment, ..m };
            // The procedure's actual density: the channel mixture mean_c σ_c e^{−σ_c t}.
            let cdf = |t: f64| -> f64 {
                let s = m.sigma_t.to_array();
                s.iter().map(|&s| 1.0 - (-(s as f64) * t).exp()).sum::<f64>() / 3.0
            };
            let mut observed = vec![0.0f64; bins + 1];
            let mut sampler = Sampler::new(11, 0, 0, 0);
            for _ in 0..n {
                let ms = m.sample_interaction(tmax, &mut sampler);
                if ms.scattered {
                    assert!(ms.t >= 0.0 && ms.t < tmax);
                    let b = ((ms.t / tmax) * bins as f32) as usize;
                    observed[b.min(bins - 1)] += 1.0;
                    // The claimed density is the mixture's.
                    let pdf: f64 =
                        m.sigma_t.to_array().iter().map(|&s| s as f64 * (-(s as f64) * ms.t as f64).exp()).sum::<f64>()
                            / 3.0;
                    assert!((ms.pdf_forward as f64 - pdf).abs() < 1e-4 * pdf.max(1e-3), "{} vs {pdf}", ms.pdf_forward);
                } else {
                    assert_eq!(ms.t, tmax);
                    observed[bins] += 1.0;
                }
            }
            let mut expected: Vec<f64> = (0..bins)
                .map(|b| {
                    let (a, c) = (b as f64 / bins as f64 * tmax as f64, (b + 1) as f64 / bins as f64 * tmax as f64);
                    (cdf(c) - cdf(a)) * n as f64
                })
                .collect();
            expected.push((1.0 - cdf(tmax as f64)) * n as f64);
            let (stat, dof, p) = pearson(&observed, &expected, 5.0);
            assert!(p > 1e-3, "{m:?}: chi2 {stat} dof {dof} p {p}");
        }
    }

    /// E[weight] over the procedure is the integral it estimates: with σ_s = σ_t the mean
    /// collision weight plus the mean surface weight equals ∫₀^tmax σ_t T + T(tmax) = 1 per
    /// channel, in both channel modes.
    #[test]
    fn weights_are_unbiased() {
        for mode in [ChannelPdf::Segment, ChannelPdf::Single] {
            let m = Homogeneous { channel_pdf: mode, ..Homogeneous::new(Color::new(0.3, 2.0, 5.0), Color::WHITE) };
            let mut s = Sampler::new(5, 0, 0, 0);
            let n = 400_000;
            let mut sum = [0.0f64; 3];
            let mut surf = [0.0f64; 3];
            for _ in 0..n {
                let ms = m.sample_interaction(0.7, &mut s);
                let w = ms.weight.to_array();
                for k in 0..3 {
                    sum[k] += w[k] as f64;
                    if !ms.scattered {
                        surf[k] += w[k] as f64;
                    }
                }
            }
            let tr = m.transmittance(0.7).to_array();
            for k in 0..3 {
                assert!((sum[k] / n as f64 - 1.0).abs() < 0.01, "{mode:?} channel {k}: {}", sum[k] / n as f64);
                assert!(
                    (surf[k] / n as f64 - tr[k] as f64).abs() < 0.01,
                    "{mode:?} channel {k}: surface {}",
                    surf[k] / n as f64
                );
            }
        }
    }
}
