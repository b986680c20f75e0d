//! The camera samples' estimates (emission seen through specular chains, direct light at the
//! visible point, and each pass's photon estimate there) shared between neighbouring pixels,
//! for sppm with a filter wider than a pixel.
//!
//! Each pixel draws its camera samples around its centre by filter importance sampling
//! ([`FilterSampler::sample`]), which a per-pixel estimator needs for its visible point: the
//! photon statistics N and R of a pixel belong to that pixel alone. The values need not stay
//! there: every sample also serves each pixel q whose filter covers it, as in
//! Mitsuba's film, which splats each sample with weight w_q(x) and divides Σ w·L by Σ w.
//! Here the samples are not spread uniformly (each was drawn around its own pixel), so the
//! weight is w_q(x) / λ(x), λ the sum of all pixels' sampling densities at x
//! ([`FilterSampler::sample_density`]); Σ w·L / Σ w over all passes then converges to the
//! filtered pixel ∫ w_q L / ∫ w_q that filter importance sampling estimates, fed by the
//! samples of about 4πσ² ≈ 3 pixels' worth of neighbours for Mitsuba's default Gaussian
//! (σ = 0.5): a third of the variance on a bright light's edge, its image in a glass ball,
//! a highlight. The ratio matters: an unbiased Σ w_q L / (k λ) per pass (Campbell's theorem,
//! `film::tests::samples_splatted_by_their_density_estimate_every_filtered_pixel`) carries
//! the noise of how many samples happen to fall near a pixel, which on a smooth wall is
//! 200 times the light sampling's own; the ratio cancels it, and summed over all passes its
//! bias falls as 1/passes. A ratio over all passes does not split into independent batches,
//! so pppm, whose batches must merge into exactly one render ([`crate::passes`]), keeps each
//! pixel's samples in it; ppm keeps its fixed hit points.
//!
//! The photons go the same way, into a film of their own beside it. SPPM's update
//! τ' = (τ + Φ_i)·R'²/R² makes a pixel's τ_N/(π R_N²) the plain sum Σ_i Φ_i/(π R_i²) of its
//! per-pass estimates (each taken with the radius of its pass), so each pass's estimate at
//! the first camera sample's visible point is splatted with that sample's weight, and the
//! pixel holds Σ w·Φ_i/(π R_i²) / Σ w over the first samples of all passes: the same filtered
//! pixel, from about three pixels' visible points per pass. Neighbouring visible points of one
//! pass share photons where the radius spans pixels, so the gain is smaller than for direct
//! light (glass_ball_focus at 256², 300 passes: relative MSE −24 %; bench/RESULTS.md); the
//! radius itself still shrinks by each pixel's own photon counts.
//!
//! The image is cut into strips of [`STRIP_ROWS`] rows. The thread that renders a strip
//! splats into the strip's own buffer, which holds the strip and the rows its samples can
//! reach above and below it ([`EyeFilm::border`]); after the pass the buffers are added into
//! the state's `eye` row by row, in strip order. Strips do not depend on the thread count, so
//! a pass is bit-identical for any number of threads. The buffers are sized by the
//! resolution once and reused every pass.

use crate::film::{Filter, FilterSampler};
use crate::math::Color;
use glam::Vec2;
use rayon::prelude::*;

/// Rows of pixels per strip.
pub(super) const STRIP_ROWS: u32 = 8;

/// Where a camera sample lies on the film and the filter importance sampling weight its
/// radiance already carries (the throughput the eye path started with).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct FilmSample {
    /// Film position in pixels ((0, 0) the top-left corner).
    pub(super) pos: Vec2,
    pub(super) weight: f32,
}

/// One strip's splat buffer: rows `y0..=y1` of the image, every column.
#[derive(Clone, Debug, Default)]
pub(super) struct Strip {
    y0: i32,
    y1: i32,
    /// Per pixel (Σ w·r, Σ w·g, Σ w·b, Σ w) of the camera samples' emission and direct light,
    /// then the same of the first samples' photon estimates: two films, each its own ratio
    /// over the samples that carry that part.
    data: Vec<[f32; 8]>,
}

impl Strip {
    /// Splats one camera sample's values (each carrying the sample's filter weight) into the
    /// pixels its filter covers: (w·L, w) with w = w_q / λ, `eye` into the first film and
    /// `photons` into the second; `None` (or a value that is not valid) leaves that film alone.
    #[inline]
    pub(super) fn splat(
        &mut self,
        filter: &FilterSampler,
        s: FilmSample,
        eye: Option<Color>,
        photons: Option<Color>,
        width: u32,
        height: u32,
    ) {
        if !(s.weight > 0.0) {
            // The filter's rim: a weight of 0 carries nothing.
            return;
        }
        let inv_weight = 1.0 / s.weight;
        let eye = eye.map(|l| l * inv_weight).filter(Color::is_valid);
        let photons = photons.map(|l| l * inv_weight).filter(Color::is_valid);
        if eye.is_none() && photons.is_none() {
            return;
        }
        let inv_density = 1.0 / filter.sample_density(s.pos, width, height);
        if !inv_density.is_finite() {
            return;
        }
        let add = |d: &mut [f32; 8], w: f32| {
            if let Some(l) = eye {
                d[0] += w * l.r;
                d[1] += w * l.g;
                d[2] += w * l.b;
                d[3] += w;
            }
            if let Some(l) = photons {
                d[4] += w * l.r;
                d[5] += w * l.g;
                d[6] += w * l.b;
                d[7] += w;
            }
        };
        // The filter is separable: w_q = w(dx)·w(dy) / (∫w)², one weight per column and row
        // ([`FilterSampler::for_each_splat_pixel`] written out, each 1D weight once).
        let f = filter.filter();
        let r = f.radius();
        let norm = inv_density / (filter.integral_1d() * filter.integral_1d());
        let x0 = ((s.pos.x - 0.5 - r).ceil() as i32).max(0);
        let x1 = ((s.pos.x - 0.5 + r).floor() as i32).min(width as i32 - 1);
        let y0 = ((s.pos.y - 0.5 - r).ceil() as i32).max(self.y0);
        let y1 = ((s.pos.y - 0.5 + r).floor() as i32).min(self.y1);
        const MAX: usize = 16;
        let nx = (x1 - x0 + 1).max(0) as usize;
        if nx > MAX {
            // A filter wider than 15 pixels: each weight in full.
            let (first, data) = (self.y0, &mut self.data);
            filter.for_each_splat_pixel(s.pos, width as i32, (self.y0, self.y1), |x, y, wq| {
                add(&mut data[(y - first) as usize * width as usize + x as usize], wq * inv_density);
            });
            return;
        }
        let mut wx = [0.0f32; MAX];
        for (i, w) in wx.iter_mut().enumerate().take(nx) {
            *w = f.eval(x0 as f32 + i as f32 + 0.5 - s.pos.x);
        }
        for y in y0..=y1 {
            let wy = f.eval(y as f32 + 0.5 - s.pos.y) * norm;
            if wy == 0.0 {
                continue;
            }
            let row = &mut self.data[(y - self.y0) as usize * width as usize + x0 as usize..][..nx];
            for (d, &wxi) in row.iter_mut().zip(&wx[..nx]) {
                add(d, wxi * wy);
            }
        }
    }
}

/// The strips' buffers of one render ([`super::engine::ProgressiveRenderer`]).
#[derive(Clone, Debug, Default)]
pub(super) struct EyeFilm {
    width: u32,
    height: u32,
    strips: Vec<Strip>,
}

impl EyeFilm {
    /// Whether sppm shares the camera samples between pixels with this filter: every
    /// filter but the box, whose samples lie in their own pixel only.
    pub(super) fn shares(filter: Filter) -> bool {
        filter != Filter::Box
    }

    /// Rows above and below a strip that its samples reach: a sample lies within the filter
    /// radius r of its pixel's centre and serves the pixels within r of it.
    fn border(filter: Filter) -> i32 {
        (2.0 * filter.radius()).ceil() as i32 + 1
    }

    /// One buffer per strip of [`STRIP_ROWS`] rows of a `width` × `height` image, zeroed;
    /// allocated on the first call and reused after it. Without `shared` the strips hold no
    /// pixels (the per-pixel estimate: nothing is splatted).
    pub(super) fn clear(&mut self, filter: Filter, width: u32, height: u32, shared: bool) -> &mut [Strip] {
        let n = height.div_ceil(STRIP_ROWS) as usize;
        let sized = |s: &Strip| if shared { !s.data.is_empty() || s.y1 < s.y0 } else { s.data.is_empty() };
        if (self.width, self.height) != (width, height) || self.strips.len() != n || !self.strips.iter().all(sized) {
            let b = Self::border(filter);
            self.strips = (0..n as i32)
                .map(|s| {
                    let y0 = (s * STRIP_ROWS as i32 - b).max(0);
                    let y1 = ((s + 1) * STRIP_ROWS as i32 - 1 + b).min(height as i32 - 1);
                    let pixels = if shared { (y1 - y0 + 1).max(0) as usize * width as usize } else { 0 };
                    Strip { y0, y1, data: vec![[0.0; 8]; pixels] }
                })
                .collect();
            (self.width, self.height) = (width, height);
        } else {
            for s in &mut self.strips {
                s.data.iter_mut().for_each(|c| *c = [0.0; 8]);
            }
        }
        &mut self.strips
    }

    /// Adds the strips' splats into `eye` and `photons` (one entry per pixel, row-major, or
    /// empty: that film is not kept), each pixel's in strip order.
    pub(super) fn add_to(&self, eye: &mut [[f64; 4]], photons: &mut [[f64; 4]]) {
        let w = self.width as usize;
        if w == 0 {
            return;
        }
        let strips = &self.strips[..];
        let add = |film: &mut [[f64; 4]], lanes: usize| {
            film.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
                let y = y as i32;
                for s in strips.iter().filter(|s| s.y0 <= y && y <= s.y1) {
                    let src = &s.data[(y - s.y0) as usize * w..][..w];
                    for (d, c) in row.iter_mut().zip(src) {
                        for i in 0..4 {
                            d[i] += c[lanes + i] as f64;
                        }
                    }
                }
            });
        };
        add(eye, 0);
        add(photons, 4);
    }

    pub(super) fn memory_bytes(&self) -> usize {
        self.strips.capacity() * std::mem::size_of::<Strip>()
            + self.strips.iter().map(|s| s.data.capacity() * std::mem::size_of::<[f32; 8]>()).sum::<usize>()
    }
}
