//! Film: Mitsuba-compatible pixel reconstruction. A sample at continuous film position `pos`
//! (pixels, (0,0) the top-left corner, pixel centres at +0.5) is splatted to every pixel whose
//! centre lies within the filter radius, with weight w(dx)·w(dy); a pixel's value is
//! Σ w·L / Σ w. Tiles accumulate into private blocks that are merged in a fixed order, so the
//! image does not depend on the thread count.

pub mod channels;

pub use crate::image_io::format::{ComponentFormat, FilmFormat, PixelFormat};
pub use channels::{develop_channels, Channel, ChannelBlock, ChannelFilm};

use crate::math::Color;
use glam::Vec2;

/// Reconstruction filters with Mitsuba 3's definitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Radius 0.5, weight 1: each sample lands in exactly one pixel.
    Box,
    /// Mitsuba's `gaussian`: radius 4σ, exp(−x²/2σ²) minus its value at the radius.
    Gaussian { stddev: f32 },
    /// Mitsuba's `tent`: radius 1 (configurable), 1 − |x|/r.
    Tent { radius: f32 },
}

impl Filter {
    #[inline]
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box => 0.5,
            Filter::Gaussian { stddev } => 4.0 * stddev,
            Filter::Tent { radius } => radius,
        }
    }

    /// 1D weight; the 2D filter is separable.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        match *self {
            Filter::Box => {
                if x.abs() <= 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Gaussian { stddev } => {
                let alpha = -1.0 / (2.0 * stddev * stddev);
                let r = 4.0 * stddev;
                let bias = (alpha * r * r).exp();
                ((alpha * x * x).exp() - bias).max(0.0)
            }
            Filter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0),
        }
    }
}

/// Filter importance sampling (as in pbrt-v4): draws a sample's offset from the pixel centre
/// with density ∝ the 2D filter, so a per-pixel estimator (SPPM, PPM) measures the same
/// filtered pixel Σ w·L / Σ w as the film's splatting. Box and tent are inverted exactly
/// (weight 1); the Gaussian is tabulated (piecewise constant, [`FILTER_TABLE_BINS`] bins over
/// its support) and each sample carries the exact correction w(x) / (p(x) · ∫w), whose
/// expectation is 1.
#[derive(Clone, Debug)]
pub struct FilterSampler {
    filter: Filter,
    /// Gaussian only: the 1D table over [−r, r] and ∫w over the support.
    table: Option<(crate::math::Distribution1D, f32)>,
}

/// Bins of the tabulated 1D filter density.
pub const FILTER_TABLE_BINS: usize = 128;

impl FilterSampler {
    pub fn new(filter: Filter) -> FilterSampler {
        let table = match filter {
            Filter::Box | Filter::Tent { .. } => None,
            Filter::Gaussian { .. } => {
                let r = filter.radius();
                let sub = 16;
                let n = FILTER_TABLE_BINS * sub;
                let dx = 2.0 * r / n as f32;
                // Each bin's weight is w's mean over the bin (midpoint rule on 16 sub-cells).
                let mut bins = vec![0.0f32; FILTER_TABLE_BINS];
                let mut integral = 0.0f64;
                for i in 0..n {
                    let v = filter.eval(-r + (i as f32 + 0.5) * dx);
                    bins[i / sub] += v / sub as f32;
                    integral += v as f64 * dx as f64;
                }
                Some((crate::math::Distribution1D::new(&bins), integral as f32))
            }
        };
        FilterSampler { filter, table }
    }

    pub fn filter(&self) -> Filter {
        self.filter
    }

    /// The reconstruction filter normalised to unit integral over the plane,
    /// w(x)·w(y) / (∫w)², at `offset` (pixels) from a pixel centre: the weight with which a
    /// splatted sample (a light path reaching the camera) enters that pixel, so that splats
    /// estimate the same filtered pixel Σ w·L / Σ w as camera samples drawn by
    /// [`FilterSampler::sample`]. Box: 1 inside the pixel.
    #[inline]
    pub fn normalized_weight(&self, offset: Vec2) -> f32 {
        let w = self.filter.eval(offset.x) * self.filter.eval(offset.y);
        if w == 0.0 {
            return 0.0;
        }
        let i = self.integral_1d();
        w / (i * i)
    }

    /// Calls `f(x, y, w)` for each pixel of columns `0..width` and rows `rows.0..=rows.1` whose
    /// filter footprint holds the image point `pos`, with its weight w =
    /// [`FilterSampler::normalized_weight`] > 0: where a splat at `pos` lands. Box: the one pixel
    /// holding `pos`, weight 1 (a point on a pixel edge goes to the pixel on its right / below).
    #[inline]
    pub fn for_each_splat_pixel(&self, pos: Vec2, width: i32, rows: (i32, i32), mut f: impl FnMut(i32, i32, f32)) {
        if self.filter == Filter::Box {
            let (x, y) = (pos.x.floor() as i32, pos.y.floor() as i32);
            if x >= 0 && x < width && y >= rows.0 && y <= rows.1 {
                f(x, y, 1.0);
            }
            return;
        }
        let fr = self.filter.radius();
        let x0 = ((pos.x - 0.5 - fr).ceil() as i32).max(0);
        let x1 = ((pos.x - 0.5 + fr).floor() as i32).min(width - 1);
        let y0 = ((pos.y - 0.5 - fr).ceil() as i32).max(rows.0);
        let y1 = ((pos.y - 0.5 + fr).floor() as i32).min(rows.1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let w = self.normalized_weight(Vec2::new(x as f32 + 0.5 - pos.x, y as f32 + 0.5 - pos.y));
                if w != 0.0 {
                    f(x, y, w);
                }
            }
        }
    }

    /// ∫w over the filter's 1D support (pixels).
    #[inline]
    pub fn integral_1d(&self) -> f32 {
        match self.filter {
            Filter::Box => 1.0,
            Filter::Tent { radius } => radius,
            Filter::Gaussian { .. } => self.table.as_ref().map(|(_, i)| *i).unwrap_or(1.0),
        }
    }

    /// One axis: (offset in pixels, weight).
    #[inline]
    fn sample_1d(&self, u: f32) -> (f32, f32) {
        match self.filter {
            Filter::Box => (u - 0.5, 1.0),
            Filter::Tent { radius } => {
                // Inverse CDF of the triangle 1 − |x|/r on [−r, r].
                let x = if u < 0.5 { -1.0 + (2.0 * u).sqrt() } else { 1.0 - (2.0 * (1.0 - u)).max(0.0).sqrt() };
                (x * radius, 1.0)
            }
            Filter::Gaussian { .. } => {
                let Some((dist, integral)) = &self.table else { return (u - 0.5, 1.0) };
                let r = self.filter.radius();
                let (t, pdf, _) = dist.sample_continuous(u);
                let x = -r + 2.0 * r * t;
                // pdf is per unit of t; per pixel unit it is pdf / 2r.
                let p = pdf / (2.0 * r);
                let w = if p > 0.0 && *integral > 0.0 { self.filter.eval(x) / (p * integral) } else { 0.0 };
                (x, w)
            }
        }
    }

    /// Offset from the pixel centre (pixels) and the sample's weight (1 for box and tent).
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (x, wx) = self.sample_1d(u.x);
        let (y, wy) = self.sample_1d(u.y);
        (Vec2::new(x, y), wx * wy)
    }

    /// The density (per pixel unit) with which [`Self::sample_1d`] draws offset `x` along one
    /// axis: the filter's own normalised shape for box and tent, the tabulated one for the
    /// Gaussian.
    #[inline]
    fn pdf_1d(&self, x: f32) -> f32 {
        match self.filter {
            Filter::Box => {
                if (-0.5..0.5).contains(&x) {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0) / radius,
            Filter::Gaussian { .. } => {
                let r = self.filter.radius();
                match &self.table {
                    Some((dist, _)) if x.abs() <= r => dist.pdf_continuous((x + r) / (2.0 * r)) / (2.0 * r),
                    Some(_) => 0.0,
                    None => (x.abs() <= 0.5) as u32 as f32,
                }
            }
        }
    }

    /// Σ over the pixel centres c of one axis (`0..n` pixels, centres at i + 0.5) of
    /// [`Self::pdf_1d`]`(x − c)`.
    #[inline]
    fn density_1d(&self, x: f32, n: u32) -> f32 {
        let r = self.filter.radius();
        let lo = ((x - 0.5 - r).ceil() as i64).max(0);
        let hi = ((x - 0.5 + r).floor() as i64).min(n as i64 - 1);
        (lo..=hi).map(|i| self.pdf_1d(x - (i as f32 + 0.5))).sum()
    }

    /// How densely one camera sample in every pixel of a `width` × `height` image, each drawn
    /// by [`Self::sample`] around its own pixel's centre, covers the film position `pos`:
    /// λ(pos) = Σ_pixels p_pixel(pos) (samples per unit area). With it, any camera sample
    /// can serve every pixel whose filter covers it: Σ_samples w_q(x) L(x) / (k λ(x)), with
    /// w_q = [`Self::normalized_weight`] and k samples per pixel, is an unbiased estimate of
    /// pixel q's filtered value ∫ w_q L (Campbell's theorem: E Σ g(x_s) = ∫ g k λ) — the
    /// per-pixel estimator of filter importance sampling, but fed by the samples of all
    /// neighbouring pixels, as Mitsuba's splatting film is. Separable, like the filter.
    #[inline]
    pub fn sample_density(&self, pos: Vec2, width: u32, height: u32) -> f32 {
        self.density_1d(pos.x, width) * self.density_1d(pos.y, height)
    }
}

/// Filter importance sampling at the image's border as Mitsuba's film measures it there.
/// The film splats samples drawn inside the image only (`sample_border` off), so a pixel
/// within the filter radius of an edge holds ∫_image w·L / ∫_image w; [`FilterSampler::sample`]
/// draws offsets over the whole filter, part of them outside the image, and measures
/// ∫ w·L / ∫ w over the plane instead (2–7 % off on the corner blocks of a 24² Cornell box).
/// [`BorderCorrection::factor`] multiplies a sample's weight by 1_image(pos) / c(pixel), c
/// the share of the pixel's filter inside the image (E[weight · 1_image] = c), so the
/// estimate becomes Mitsuba's: 1 for pixels farther than the radius from every edge, 0 for
/// a sample outside the image. Light-tracing splats (always inside the image) take 1 / c
/// ([`BorderCorrection::pixel_factor`]). Used by every estimator that samples the filter
/// (the progressive family, the bidirectional family, ppb).
#[derive(Clone, Debug)]
pub struct BorderCorrection {
    width: u32,
    height: u32,
    /// 1 / c per column and per row (the filter is separable).
    inv_x: Vec<f32>,
    inv_y: Vec<f32>,
}

impl BorderCorrection {
    pub fn new(fs: &FilterSampler, width: u32, height: u32) -> BorderCorrection {
        let filter = fs.filter();
        let r = filter.radius();
        let total = fs.integral_1d() as f64;
        // 1 / (∫ w over the offsets that keep pixel i's samples in 0..n) · ∫ w.
        let axis = |n: u32| -> Vec<f32> {
            (0..n)
                .map(|i| {
                    let centre = i as f32 + 0.5;
                    let (a, b) = ((-centre).max(-r), (n as f32 - centre).min(r));
                    if filter == Filter::Box || (a <= -r && b >= r) || !(total > 0.0) {
                        return 1.0;
                    }
                    let cells = 4096;
                    let h = (b - a) as f64 / cells as f64;
                    let inside: f64 =
                        (0..cells).map(|k| filter.eval(a + ((k as f64 + 0.5) * h) as f32) as f64).sum::<f64>() * h;
                    if inside > 0.0 {
                        (total / inside) as f32
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        BorderCorrection { width, height, inv_x: axis(width), inv_y: axis(height) }
    }

    /// 1 / c of pixel (x, y): the factor of a sample known to lie inside the image (a
    /// light-tracing splat at the pixel, weighted by [`FilterSampler::normalized_weight`]).
    #[inline]
    pub fn pixel_factor(&self, x: u32, y: u32) -> f32 {
        match (self.inv_x.get(x as usize), self.inv_y.get(y as usize)) {
            (Some(fx), Some(fy)) => fx * fy,
            _ => 0.0,
        }
    }

    /// The factor for a sample of pixel (x, y) drawn at film position `pos`.
    #[inline]
    pub fn factor(&self, x: u32, y: u32, pos: Vec2) -> f32 {
        let inside = pos.x >= 0.0 && pos.x < self.width as f32 && pos.y >= 0.0 && pos.y < self.height as f32;
        match (inside, self.inv_x.get(x as usize), self.inv_y.get(y as usize)) {
            (true, Some(fx), Some(fy)) => fx * fy,
            _ => 0.0,
        }
    }
}

/// The film's filter as a pixel's camera samples draw it: filter importance sampling
/// ([`FilterSampler`]) with Mitsuba's border pixels ([`BorderCorrection`]), for every
/// estimator that samples the filter per pixel (the progressive family, the bidirectional
/// family, ppb).
#[derive(Clone, Debug)]
pub struct PixelFilter {
    pub sampler: FilterSampler,
    pub border: BorderCorrection,
}

impl PixelFilter {
    pub fn new(filter: Filter, width: u32, height: u32) -> PixelFilter {
        let sampler = FilterSampler::new(filter);
        let border = BorderCorrection::new(&sampler, width, height);
        PixelFilter { sampler, border }
    }

    /// A sample of pixel (x, y) from the 2D sample `u`: its film position and weight (0
    /// outside the image).
    #[inline]
    pub fn sample(&self, x: u32, y: u32, u: Vec2) -> (Vec2, f32) {
        let (offset, weight) = self.sampler.sample(u);
        let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset;
        (pos, weight * self.border.factor(x, y, pos))
    }
}

/// A rectangular accumulation block (a tile plus the filter's border).
#[derive(Clone, Debug)]
pub struct Block {
    /// Pixel coordinates of the block's top-left corner (may be negative with the border).
    pub x0: i32,
    pub y0: i32,
    pub width: u32,
    pub height: u32,
    /// (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel, in f64 like the film, so that a sum of
    /// samples does not depend on how they are cut into passes or batches (beyond f64
    /// summation order; [`crate::passes`]).
    pub data: Vec<[f64; 4]>,
    filter: Filter,
    border: i32,
}

impl Block {
    /// Block covering the pixels [x, x+w) × [y, y+h) of the image plus the filter border.
    pub fn new(x: u32, y: u32, w: u32, h: u32, filter: Filter) -> Block {
        let border = if filter == Filter::Box { 0 } else { (filter.radius() - 0.5).ceil().max(0.0) as i32 };
        let width = w + 2 * border as u32;
        let height = h + 2 * border as u32;
        Block {
            x0: x as i32 - border,
            y0: y as i32 - border,
            width,
            height,
            data: vec![[0.0; 4]; (width * height) as usize],
            filter,
            border,
        }
    }

    pub fn clear(&mut self) {
        self.data.iter_mut().for_each(|d| *d = [0.0; 4]);
    }

    /// Splats a sample at film position `pos` (image pixels).
    #[inline(always)]
    pub fn put(&mut self, pos: Vec2, l: Color) {
        if self.filter == Filter::Box {
            let px = pos.x.floor() as i32 - self.x0;
            let py = pos.y.floor() as i32 - self.y0;
            if px >= 0 && py >= 0 && (px as u32) < self.width && (py as u32) < self.height {
                let d = &mut self.data[(py as u32 * self.width + px as u32) as usize];
                d[0] += l.r as f64;
                d[1] += l.g as f64;
                d[2] += l.b as f64;
                d[3] += 1.0;
            }
            return;
        }
        let r = self.filter.radius();
        // Pixel i has its centre at i + 0.5.
        let lo_x = (pos.x - 0.5 - r).ceil() as i32;
        let hi_x = (pos.x - 0.5 + r).floor() as i32;
        let lo_y = (pos.y - 0.5 - r).ceil() as i32;
        let hi_y = (pos.y - 0.5 + r).floor() as i32;
        const MAXW: usize = 16;
        let mut wx = [0.0f32; MAXW];
        let mut wy = [0.0f32; MAXW];
        let nx = ((hi_x - lo_x + 1).max(0) as usize).min(MAXW);
        let ny = ((hi_y - lo_y + 1).max(0) as usize).min(MAXW);
        for (i, w) in wx.iter_mut().enumerate().take(nx) {
            *w = self.filter.eval(lo_x as f32 + i as f32 + 0.5 - pos.x);
        }
        for (j, w) in wy.iter_mut().enumerate().take(ny) {
            *w = self.filter.eval(lo_y as f32 + j as f32 + 0.5 - pos.y);
        }
        for (j, &wyj) in wy.iter().enumerate().take(ny) {
            let py = lo_y + j as i32 - self.y0;
            if py < 0 || py as u32 >= self.height || wyj == 0.0 {
                continue;
            }
            for (i, &wxi) in wx.iter().enumerate().take(nx) {
                let px = lo_x + i as i32 - self.x0;
                if px < 0 || px as u32 >= self.width {
                    continue;
                }
                let w = wxi * wyj;
                if w == 0.0 {
                    continue;
                }
                let d = &mut self.data[(py as u32 * self.width + px as u32) as usize];
                d[0] += (w * l.r) as f64;
                d[1] += (w * l.g) as f64;
                d[2] += (w * l.b) as f64;
                d[3] += w as f64;
            }
        }
    }

    pub fn border(&self) -> i32 {
        self.border
    }
}

/// The image being rendered: double-precision accumulators per pixel.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub filter: Filter,
    /// (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel.
    pub data: Vec<[f64; 4]>,
}

impl Film {
    pub fn new(width: u32, height: u32, filter: Filter) -> Film {
        Film { width, height, filter, data: vec![[0.0; 4]; (width as usize) * (height as usize)] }
    }

    pub fn clear(&mut self) {
        self.data.iter_mut().for_each(|d| *d = [0.0; 4]);
    }

    pub fn block(&self, x: u32, y: u32, w: u32, h: u32) -> Block {
        Block::new(x, y, w, h, self.filter)
    }

    /// Adds a block (pixels outside the image are dropped).
    pub fn merge(&mut self, b: &Block) {
        for by in 0..b.height {
            let y = b.y0 + by as i32;
            if y < 0 || y as u32 >= self.height {
                continue;
            }
            for bx in 0..b.width {
                let x = b.x0 + bx as i32;
                if x < 0 || x as u32 >= self.width {
                    continue;
                }
                let s = b.data[(by * b.width + bx) as usize];
                let d = &mut self.data[(y as u32 * self.width + x as u32) as usize];
                for k in 0..4 {
                    d[k] += s[k];
                }
            }
        }
    }

    /// Adds another film of the same size (for merging passes rendered elsewhere).
    pub fn merge_film(&mut self, o: &Film) {
        for (d, s) in self.data.iter_mut().zip(&o.data) {
            for k in 0..4 {
                d[k] += s[k];
            }
        }
    }

    /// The developed image, row-major from the top-left; pixels with no weight are black.
    pub fn image(&self) -> Vec<Color> {
        develop(&self.data)
    }
}

/// Σ w·L / Σ w per pixel from (Σ w·r, Σ w·g, Σ w·b, Σ w) sums; black where no weight, never
/// NaN or Inf.
pub fn develop(data: &[[f64; 4]]) -> Vec<Color> {
    data.iter()
        .map(|d| {
            if d[3] > 0.0 {
                Color::new((d[0] / d[3]) as f32, (d[1] / d[3]) as f32, (d[2] / d[3]) as f32).sanitized()
            } else {
                Color::BLACK
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {

    /// Splat weights are the filter normalised over the plane: they sum to 1 over the pixel
    /// centres around any position (midpoint rule on a fine grid of positions), which is what
    /// makes light-tracing splats measure the same pixel as filter-sampled camera rays.
    #[test]
    fn normalized_weight_integrates_to_one() {
        for filter in
            [Filter::Box, Filter::Tent { radius: 1.0 }, Filter::Tent { radius: 1.7 }, Filter::Gaussian { stddev: 0.5 }]
        {
            let fs = FilterSampler::new(filter);
            let r = filter.radius();
            let n = 400;
            let h = 2.0 * r / n as f32;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let off = Vec2::new(-r + (i as f32 + 0.5) * h, -r + (j as f32 + 0.5) * h);
                    sum += fs.normalized_weight(off) as f64 * (h * h) as f64;
                }
            }
            assert!((sum - 1.0).abs() < 2e-3, "{filter:?}: ∫ normalised weight = {sum}");
            // And it is the filter's shape: zero outside the support.
            assert_eq!(fs.normalized_weight(Vec2::new(r + 0.01, 0.0)), 0.0);
        }
    }

    use super::*;
    #[test]
    fn gaussian_matches_mitsuba_shape() {
        let f = Filter::Gaussian { stddev: 0.5 };
        assert_eq!(f.radius(), 2.0);
        assert!(f.eval(2.0).abs() < 1e-7);
        assert!(f.eval(0.0) > f.eval(0.5));
    }
    #[test]
    fn constant_signal_is_reproduced_by_every_filter() {
        for filter in [Filter::Box, Filter::Gaussian { stddev: 0.5 }, Filter::Tent { radius: 1.0 }] {
            let mut film = Film::new(8, 8, filter);
            let mut rng = crate::math::Sampler::new(0, 0, 0, 0);
            for ty in 0..2 {
                for tx in 0..2 {
                    let mut b = film.block(tx * 4, ty * 4, 4, 4);
                    for y in 0..4 {
                        for x in 0..4 {
                            for _ in 0..4 {
                                let p = Vec2::new((tx * 4 + x) as f32, (ty * 4 + y) as f32) + rng.next_2d();
                                b.put(p, Color::new(1.0, 2.0, 3.0));
                            }
                        }
                    }
                    film.merge(&b);
                }
            }
            for c in film.image() {
                assert!((c.r - 1.0).abs() < 1e-5 && (c.g - 2.0).abs() < 1e-5 && (c.b - 3.0).abs() < 1e-5);
            }
        }
    }

    /// E[weight · g(offset)] must equal ∫w·g / ∫w for each filter (g = 1, x², |x|·|y|): the
    /// sampled pixel measures the same filtered value as the film's splatting.
    #[test]
    fn filter_sampler_reproduces_the_filter_moments() {
        for filter in
            [Filter::Box, Filter::Tent { radius: 1.0 }, Filter::Tent { radius: 1.5 }, Filter::Gaussian { stddev: 0.5 }]
        {
            let fs = FilterSampler::new(filter);
            let r = filter.radius();
            // Reference moments by quadrature (separable).
            let n = 20_000;
            let (mut i0, mut i2, mut i1) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..n {
                let x = -r + (i as f32 + 0.5) * 2.0 * r / n as f32;
                let w = filter.eval(x) as f64;
                i0 += w;
                i2 += w * (x * x) as f64;
                i1 += w * x.abs() as f64;
            }
            let (want_x2, want_xy) = (i2 / i0, (i1 / i0) * (i1 / i0));
            let mut rng = crate::math::Sampler::new(7, 0, 0, 0);
            let m = 400_000;
            let (mut s0, mut s2, mut sxy) = (0.0f64, 0.0f64, 0.0f64);
            for _ in 0..m {
                let (o, w) = fs.sample(rng.next_2d());
                assert!(o.x.abs() <= r + 1e-4 && o.y.abs() <= r + 1e-4, "{filter:?}: {o:?} outside the support");
                let w = w as f64;
                s0 += w;
                s2 += w * (o.x * o.x) as f64;
                sxy += w * (o.x.abs() * o.y.abs()) as f64;
            }
            let (got0, got_x2, got_xy) = (s0 / m as f64, s2 / m as f64, sxy / m as f64);
            assert!((got0 - 1.0).abs() < 0.01, "{filter:?}: mean weight {got0}");
            assert!((got_x2 / want_x2 - 1.0).abs() < 0.01, "{filter:?}: E[x²] {got_x2} vs {want_x2}");
            assert!((got_xy / want_xy - 1.0).abs() < 0.01, "{filter:?}: E[|xy|] {got_xy} vs {want_xy}");
        }
    }

    /// Camera samples drawn by [`FilterSampler::sample`] around every pixel of a small image
    /// and splatted to every pixel their filter covers with weight w_q / (k λ)
    /// ([`FilterSampler::sample_density`]) estimate each pixel's filtered value ∫ w_q L of a
    /// non-constant signal without bias — corners and edges included, where λ sums fewer
    /// pixels. Fails if λ counts pixels outside the image or only the sample's own pixel.
    #[test]
    fn samples_splatted_by_their_density_estimate_every_filtered_pixel() {
        let signal = |p: Vec2| 1.0 + 0.5 * (0.9 * p.x).sin() + 0.02 * p.y * p.y;
        let (w, h) = (7u32, 5u32);
        for filter in [Filter::Gaussian { stddev: 0.5 }, Filter::Tent { radius: 1.0 }, Filter::Tent { radius: 1.6 }] {
            let fs = FilterSampler::new(filter);
            let r = filter.radius();
            // Exact ∫ w_q L (midpoint rule over the support).
            let n = 200;
            let step = 2.0 * r / n as f32;
            let exact: Vec<f64> = (0..w * h)
                .map(|q| {
                    let c = Vec2::new((q % w) as f32 + 0.5, (q / w) as f32 + 0.5);
                    let mut s = 0.0f64;
                    for i in 0..n {
                        for j in 0..n {
                            let o = Vec2::new(-r + (i as f32 + 0.5) * step, -r + (j as f32 + 0.5) * step);
                            s += (fs.normalized_weight(o) * signal(c + o)) as f64 * (step * step) as f64;
                        }
                    }
                    s
                })
                .collect();
            let (k, rounds) = (2u32, 40_000u32);
            let mut sum = vec![0.0f64; (w * h) as usize];
            let mut rng = crate::math::Sampler::new(3, 0, 0, 0);
            for _ in 0..rounds {
                for p in 0..w * h {
                    for _ in 0..k {
                        let (o, weight) = fs.sample(rng.next_2d());
                        let pos = Vec2::new((p % w) as f32 + 0.5, (p / w) as f32 + 0.5) + o;
                        // The pixel's own weighted sample, as a renderer holds it: w·L.
                        let l = weight * signal(pos);
                        let scale = 1.0 / (weight * k as f32 * fs.sample_density(pos, w, h));
                        if !scale.is_finite() {
                            // weight 0 (the filter's rim): the sample carries nothing.
                            continue;
                        }
                        fs.for_each_splat_pixel(pos, w as i32, (0, h as i32 - 1), |x, y, wq| {
                            sum[(y as u32 * w + x as u32) as usize] += (l * wq * scale) as f64;
                        });
                    }
                }
            }
            for q in 0..(w * h) as usize {
                let got = sum[q] / rounds as f64;
                assert!(
                    (got / exact[q] - 1.0).abs() < 4e-3,
                    "{filter:?}: pixel ({}, {}) estimates {got}, its filtered value is {}",
                    q as u32 % w,
                    q as u32 / w,
                    exact[q]
                );
            }
        }
    }

    /// Filter-sampled camera samples with the border factor measure each pixel as Mitsuba's
    /// film does: ∫_image w·L / ∫_image w, at the corners and edges of a small image too;
    /// without the factor the corner pixels are off by far more than the tolerance.
    #[test]
    fn border_correction_measures_the_pixels_mitsubas_film_holds() {
        let signal = |p: Vec2| 0.2 + p.x * 0.3 + 0.05 * p.y * p.y;
        let (w, h) = (6u32, 5u32);
        for filter in [Filter::Gaussian { stddev: 0.5 }, Filter::Tent { radius: 1.5 }] {
            let fs = FilterSampler::new(filter);
            let border = BorderCorrection::new(&fs, w, h);
            let r = filter.radius();
            for (x, y) in [(0u32, 0u32), (5, 4), (2, 0), (0, 3), (3, 2)] {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // Mitsuba's value: the filter-weighted mean of the signal over the image.
                let (mut num, mut den) = (0.0f64, 0.0f64);
                let n = 400;
                let step = 2.0 * r / n as f32;
                for i in 0..n {
                    for j in 0..n {
                        let o = Vec2::new(-r + (i as f32 + 0.5) * step, -r + (j as f32 + 0.5) * step);
                        let p = c + o;
                        if p.x < 0.0 || p.y < 0.0 || p.x >= w as f32 || p.y >= h as f32 {
                            continue;
                        }
                        let wt = fs.normalized_weight(o) as f64;
                        num += wt * signal(p) as f64;
                        den += wt;
                    }
                }
                let want = num / den;
                let mut rng = crate::math::Sampler::new(9, x, y, 0);
                let m = 400_000;
                let (mut got, mut plain) = (0.0f64, 0.0f64);
                for _ in 0..m {
                    let (o, weight) = fs.sample(rng.next_2d());
                    let p = c + o;
                    got += (weight * border.factor(x, y, p) * signal(p)) as f64;
                    plain += (weight * signal(p)) as f64;
                }
                let (got, plain) = (got / m as f64, plain / m as f64);
                assert!((got / want - 1.0).abs() < 4e-3, "{filter:?} ({x}, {y}): {got} against {want}");
                if x == 0 && y == 0 {
                    assert!((plain / want - 1.0).abs() > 2e-2, "{filter:?}: the corner must need the factor");
                }
            }
        }
    }
}
