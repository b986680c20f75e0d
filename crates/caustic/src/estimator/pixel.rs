//! The adapter of the per-pixel integrators (`path`, `photonmapper`, `direct`, `moment`, `aov`): a pass is one sample per
//! pixel, over tiles in parallel (rayon). Random numbers are keyed on (seed, pixel, sample
//! index) and tiles merge in a fixed order, so the image is identical for any thread count. A
//! stop flag or the driver's deadline (a time budget) ends a batch after the tiles in flight;
//! the finished tiles' samples are kept as a partial batch ([`Estimator::partial_sums`]: in
//! the image, not in checkpoints), except with extra channels (`moment`, `aov`), whose
//! unfinished batch is dropped. Batch
//! sizes — about a million samples, a sixteenth of that under a time budget, fewer for
//! expensive estimators — depend on the image size, the requested passes, the integrator and
//! whether there is a budget, never on the thread count or the clock.

use super::Estimator;
use crate::film::{Block, ChannelBlock, ChannelFilm, Film};
use crate::integrator::Integrator;
use crate::math::{Color, SamplePattern, Sampler};
use crate::scene::Scene;
use glam::Vec2;
use rayon::prelude::*;
use std::ops::Deref;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

pub const TILE_SIZE: u32 = 16;

/// Samples per pixel in one batch: about a million samples, a pure function of the image
/// size and the requested spp (never of the thread count).
pub fn samples_per_pass(width: u32, height: u32, spp: u32) -> u32 {
    let pixels = (width as u64 * height as u64).max(1);
    ((1u64 << 20) / pixels).clamp(1, 64).min(spp.max(1) as u64) as u32
}

/// A per-pixel integrator (owned, boxed or borrowed: `I` derefs to it) as an [`Estimator`].
pub struct PixelEstimator<'a, I: Deref<Target = Integrator>> {
    scene: &'a Scene,
    pub integrator: I,
    seed: u64,
    pattern: SamplePattern,
    first: u32,
    done: u32,
    film: Film,
    tiles: Vec<(u32, u32, u32, u32)>,
    blocks: Vec<Block>,
    /// The extra channels (`moment`, `aov`): a film and one block per tile; None without.
    channels: Option<ChannelFilm>,
    channel_blocks: Vec<Option<ChannelBlock>>,
    /// Per tile: whether the batch in flight finished it.
    tile_done: Vec<bool>,
    /// The finished tiles of the last batch, when it was cut short.
    partial: Option<Film>,
    invalid: u64,
}

impl<'a, I: Deref<Target = Integrator>> PixelEstimator<'a, I> {
    /// Samples `first_sample`, `first_sample + 1`, … of every pixel, streams keyed on `seed`.
    pub fn new(scene: &'a Scene, integrator: I, seed: u64, first_sample: u32) -> PixelEstimator<'a, I> {
        let (w, h) = (scene.camera.width, scene.camera.height);
        let film = Film::new(w, h, scene.filter);
        let tiles: Vec<(u32, u32, u32, u32)> = (0..h.div_ceil(TILE_SIZE))
            .flat_map(|ty| {
                (0..w.div_ceil(TILE_SIZE)).map(move |tx| {
                    let x = tx * TILE_SIZE;
                    let y = ty * TILE_SIZE;
                    (x, y, TILE_SIZE.min(w - x), TILE_SIZE.min(h - y))
                })
            })
            .collect();
        let blocks = tiles.iter().map(|&(x, y, tw, th)| film.block(x, y, tw, th)).collect();
        let names = integrator.channel_names();
        let n = names.len();
        let channels = (n > 0).then(|| ChannelFilm::new(w, h, names));
        let channel_blocks = tiles
            .iter()
            .map(|&(x, y, tw, th)| (n > 0).then(|| ChannelBlock::new(x, y, tw, th, scene.filter, n)))
            .collect();
        PixelEstimator {
            scene,
            integrator,
            seed,
            pattern: SamplePattern::INDEPENDENT,
            first: first_sample,
            done: 0,
            film,
            tile_done: vec![false; tiles.len()],
            tiles,
            blocks,
            channels,
            channel_blocks,
            partial: None,
            invalid: 0,
        }
    }
}

impl<I: Deref<Target = Integrator>> PixelEstimator<'_, I> {
    /// Draws the camera samples from `pattern` (Mitsuba's stratified and low-discrepancy
    /// samplers) instead of independently.
    pub fn with_pattern(mut self, pattern: SamplePattern) -> Self {
        self.pattern = pattern;
        self
    }
}

impl<I: Deref<Target = Integrator>> Estimator for PixelEstimator<'_, I> {
    fn name(&self) -> &'static str {
        self.integrator.name()
    }

    fn independent_passes(&self) -> bool {
        true
    }

    fn batch_size(&self, total: u32, budgeted: bool) -> u32 {
        let (w, h) = (self.scene.camera.width, self.scene.camera.height);
        // Expensive estimators (final gathering) get proportionally smaller batches, so that
        // time budgets and progress stay responsive; still independent of the thread count.
        let mut n = (samples_per_pass(w, h, total) / self.integrator.relative_cost()).max(1);
        if budgeted {
            // Short batches (about 65 536 samples): the prediction then misses by little even
            // when other load on the machine changes what a batch costs.
            n = n.div_ceil(16);
        }
        n
    }

    fn render_batch(&mut self, count: u32, stop: Option<&AtomicBool>) -> u32 {
        self.render_batch_until(count, stop, None)
    }

    fn cuts_at_deadline(&self) -> bool {
        true
    }

    fn render_batch_until(&mut self, count: u32, stop: Option<&AtomicBool>, deadline: Option<Instant>) -> u32 {
        let (scene, integrator) = (self.scene, &*self.integrator);
        let s0 = self.first.saturating_add(self.done);
        let seed = self.seed;
        let pattern = self.pattern;
        let invalid = AtomicU64::new(0);
        self.partial = None;
        let tiles = self
            .blocks
            .par_iter_mut()
            .zip(self.channel_blocks.par_iter_mut())
            .zip(self.tile_done.par_iter_mut())
            .zip(self.tiles.par_iter());
        tiles.for_each(|(((block, channel_block), done), &(x0, y0, tw, th))| {
            block.clear();
            *done = false;
            // Read before every tile: a cut batch ends after the tiles in flight.
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) || deadline.is_some_and(|d| Instant::now() >= d) {
                return;
            }
            let mut bad = 0u64;
            // Extra channels (moment, aov): the sample's values splatted beside its radiance.
            let mut values = match channel_block {
                Some(cb) => {
                    cb.clear();
                    vec![0.0f32; cb.channels]
                }
                None => Vec::new(),
            };
            for y in y0..y0 + th {
                for x in x0..x0 + tw {
                    let pixel = scene.camera.pixel_key(x, y);
                    for s in s0..s0.saturating_add(count) {
                        let mut sampler = Sampler::for_pixel(&pattern, seed, pixel, s);
                        let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                        let lens = sampler.next_2d();
                        let ray = scene.camera.generate_ray(pos, lens);
                        let mut l = integrator.sample(scene, &ray, &mut sampler, &mut values);
                        if !l.is_valid() {
                            bad += 1;
                            l = Color::BLACK;
                        }
                        block.put(pos, l);
                        if let Some(cb) = channel_block.as_mut() {
                            cb.put(pos, &values);
                        }
                    }
                }
            }
            integrator.flush_counters();
            if bad > 0 {
                invalid.fetch_add(bad, Ordering::Relaxed);
            }
            *done = true;
        });
        self.invalid += invalid.load(Ordering::Relaxed);
        if self.tile_done.iter().any(|d| !d) {
            // Cut short: the finished tiles become the partial batch (not with extra
            // channels, whose weights would then disagree with the image's).
            if self.channels.is_none() && self.tile_done.iter().any(|&d| d) {
                let (w, h) = (self.scene.camera.width, self.scene.camera.height);
                let mut partial = Film::new(w, h, self.scene.filter);
                for (b, _) in self.blocks.iter().zip(&self.tile_done).filter(|(_, &d)| d) {
                    partial.merge(b);
                }
                self.partial = Some(partial);
            }
            return 0;
        }
        for b in &self.blocks {
            self.film.merge(b);
        }
        if let Some(film) = &mut self.channels {
            for b in self.channel_blocks.iter().flatten() {
                film.merge(b);
            }
        }
        self.done += count;
        count
    }

    fn partial_sums(&self) -> Option<Vec<[f64; 4]>> {
        self.partial.as_ref().map(|f| f.data.clone())
    }

    fn first_pass(&self) -> u32 {
        self.first
    }

    fn passes_done(&self) -> u32 {
        self.done
    }

    fn sums(&self) -> Vec<[f64; 4]> {
        self.film.data.clone()
    }

    fn invalid_samples(&self) -> u64 {
        self.invalid
    }

    fn channel_names(&self) -> Vec<String> {
        self.channels.as_ref().map(|c| c.names.clone()).unwrap_or_default()
    }

    fn channel_sums(&self) -> Vec<f64> {
        self.channels.as_ref().map(|c| c.data.clone()).unwrap_or_default()
    }

    fn warnings(&self) -> Vec<String> {
        self.integrator.warnings()
    }

    fn report(&self, before: bool) -> Vec<String> {
        let Integrator::PhotonMap(pm) = &*self.integrator else { return Vec::new() };
        if before {
            let cache = pm
                .irradiance_cache()
                .map(|c| format!(", irradiance cache {} records ({} gather rays)", c.len(), c.gather_rays))
                .unwrap_or_default();
            vec![format!(
                "photon maps: {} global, {} caustic photons{cache}{}",
                pm.global_map().len(),
                pm.caustic_map().len(),
                if pm.interrupted { " (interrupted)" } else { "" }
            )]
        } else {
            let w = pm.work();
            let per = |n: u64| n as f64 / w.camera_samples.max(1) as f64;
            vec![format!(
                "per camera sample {:.2} light samples, {:.3} gather rays, {:.4} fallback gathers; cache served {} points",
                per(w.light_samples),
                per(w.gather_rays),
                per(w.fallback_gathers),
                w.cache_served
            )]
        }
    }
}
