//! Extra named channels beside the film's RGB: the arbitrary output variables (AOVs) of the
//! `moment` and `aov` integrators (Mitsuba 3's `_arg_0.X`, `m2__arg_0.X`, `dd.y.T`, …).
//! Each sample carries one value per channel and is splatted with the same reconstruction
//! filter weights as its radiance, so a channel's pixel is Σ w·v / Σ w with the Σ w of the
//! RGB film — as Mitsuba's image block does with its AOV channels. Blocks merge into the
//! channel film in a fixed order, like [`super::Block`]s, so the channels do not depend on the
//! thread count either.

use super::Filter;
use glam::Vec2;

/// The channels' names, in output order (after R, G, B).
pub type ChannelNames = Vec<String>;

/// Per-pixel sums Σ w·v of every channel, for a block of pixels (a tile plus the filter's
/// border, laid out as the RGB [`super::Block`] of the same tile).
#[derive(Clone, Debug)]
pub struct ChannelBlock {
    pub x0: i32,
    pub y0: i32,
    pub width: u32,
    pub height: u32,
    /// Channels per pixel.
    pub channels: usize,
    /// `channels` sums per pixel, row-major.
    pub data: Vec<f64>,
    filter: Filter,
}

impl ChannelBlock {
    /// Block of `channels` channels covering the pixels [x, x+w) × [y, y+h) plus the filter
    /// border (the same geometry as [`super::Block::new`]).
    pub fn new(x: u32, y: u32, w: u32, h: u32, filter: Filter, channels: usize) -> ChannelBlock {
        let border = if filter == Filter::Box { 0 } else { (filter.radius() - 0.5).ceil().max(0.0) as i32 };
        let width = w + 2 * border as u32;
        let height = h + 2 * border as u32;
        ChannelBlock {
            x0: x as i32 - border,
            y0: y as i32 - border,
            width,
            height,
            channels,
            data: vec![0.0; (width * height) as usize * channels],
            filter,
        }
    }

    pub fn clear(&mut self) {
        self.data.iter_mut().for_each(|d| *d = 0.0);
    }

    /// Splats one sample's channel values at film position `pos` (image pixels) with the
    /// filter's weights (those [`super::Block::put`] gives its radiance).
    #[inline]
    pub fn put(&mut self, pos: Vec2, values: &[f32]) {
        let n = self.channels;
        debug_assert_eq!(values.len(), n);
        if self.filter == Filter::Box {
            let px = pos.x.floor() as i32 - self.x0;
            let py = pos.y.floor() as i32 - self.y0;
            if px >= 0 && py >= 0 && (px as u32) < self.width && (py as u32) < self.height {
                let at = (py as u32 * self.width + px as u32) as usize * n;
                for (d, &v) in self.data[at..at + n].iter_mut().zip(values) {
                    *d += v as f64;
                }
            }
            return;
        }
        let r = self.filter.radius();
        let lo_x = (pos.x - 0.5 - r).ceil() as i32;
        let hi_x = (pos.x - 0.5 + r).floor() as i32;
        let lo_y = (pos.y - 0.5 - r).ceil() as i32;
        let hi_y = (pos.y - 0.5 + r).floor() as i32;
        for y in lo_y..=hi_y {
            let py = y - self.y0;
            if py < 0 || py as u32 >= self.height {
                continue;
            }
            let wy = self.filter.eval(y as f32 + 0.5 - pos.y);
            if wy == 0.0 {
                continue;
            }
            for x in lo_x..=hi_x {
                let px = x - self.x0;
                if px < 0 || px as u32 >= self.width {
                    continue;
                }
                // The same f32 product as the RGB block's weight.
                let w = self.filter.eval(x as f32 + 0.5 - pos.x) * wy;
                if w == 0.0 {
                    continue;
                }
                let at = (py as u32 * self.width + px as u32) as usize * n;
                for (d, &v) in self.data[at..at + n].iter_mut().zip(values) {
                    *d += (w * v) as f64;
                }
            }
        }
    }
}

/// The channels of the image being rendered: Σ w·v per pixel and channel, row-major from the
/// top-left; developed with the RGB film's Σ w ([`develop_channels`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelFilm {
    pub width: u32,
    pub height: u32,
    pub names: ChannelNames,
    /// `names.len()` sums per pixel.
    pub data: Vec<f64>,
}

impl ChannelFilm {
    pub fn new(width: u32, height: u32, names: ChannelNames) -> ChannelFilm {
        let n = names.len();
        ChannelFilm { width, height, names, data: vec![0.0; width as usize * height as usize * n] }
    }

    /// Adds a block (pixels outside the image are dropped).
    pub fn merge(&mut self, b: &ChannelBlock) {
        let n = self.names.len();
        debug_assert_eq!(b.channels, n);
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
                let src = (by * b.width + bx) as usize * n;
                let dst = (y as u32 * self.width + x as u32) as usize * n;
                for k in 0..n {
                    self.data[dst + k] += b.data[src + k];
                }
            }
        }
    }
}

pub use crate::image_io::Channel;

/// The channels developed with the RGB film's weights (`weights[i]` = Σ w of pixel i, the
/// fourth entry of the film's sums): Σ w·v / Σ w, 0 where no weight; never NaN or Inf.
pub fn develop_channels(film: &ChannelFilm, weights: &[[f64; 4]]) -> Vec<Channel> {
    let n = film.names.len();
    film.names
        .iter()
        .enumerate()
        .map(|(k, name)| Channel {
            name: name.clone(),
            values: weights
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let v = if s[3] > 0.0 { (film.data[i * n + k] / s[3]) as f32 } else { 0.0 };
                    if v.is_finite() {
                        v
                    } else {
                        0.0
                    }
                })
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::Film;
    use super::*;
    use crate::math::Color;

    /// A channel carrying the radiance's red develops to the red of the RGB film, for every
    /// filter: both are splatted with the same weights.
    #[test]
    fn channels_share_the_film_weights() {
        for filter in [Filter::Box, Filter::Gaussian { stddev: 0.5 }, Filter::Tent { radius: 1.0 }] {
            let mut film = Film::new(8, 8, filter);
            let mut ch = ChannelFilm::new(8, 8, vec!["a".into(), "b".into()]);
            let mut rng = crate::math::Sampler::new(3, 0, 0, 0);
            for ty in 0..2 {
                for tx in 0..2 {
                    let mut b = film.block(tx * 4, ty * 4, 4, 4);
                    let mut c = ChannelBlock::new(tx * 4, ty * 4, 4, 4, filter, 2);
                    for _ in 0..64 {
                        let p = Vec2::new((tx * 4) as f32, (ty * 4) as f32) + rng.next_2d() * 4.0;
                        let r = rng.next_1d();
                        b.put(p, Color::new(r, 0.0, 0.0));
                        c.put(p, &[r, 2.0]);
                    }
                    film.merge(&b);
                    ch.merge(&c);
                }
            }
            let dev = develop_channels(&ch, &film.data);
            for (i, c) in film.image().iter().enumerate() {
                assert!((dev[0].values[i] - c.r).abs() < 1e-5, "{filter:?}");
                if film.data[i][3] > 0.0 {
                    assert!((dev[1].values[i] - 2.0).abs() < 1e-5, "{filter:?}");
                }
            }
        }
    }
}
