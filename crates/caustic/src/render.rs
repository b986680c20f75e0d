//! The render loop: passes of samples over tiles in parallel (rayon). Random numbers are keyed
//! on (seed, pass, pixel, sample index) and tiles merge in a fixed order, so the image is
//! identical for any thread count. A stop flag ends the render after the current tile (the
//! unfinished pass is dropped). A time budget is held by prediction: a pass starts only if the
//! longest pass so far fits in what is left of the budget (the first pass always runs), and
//! with a budget passes are a sixteenth of their usual size (about 65 536 samples), so that
//! what is left unused or overrun at the end stays a small fraction of the budget. Pass sizes depend on the image size, spp, the
//! integrator and whether there is a budget, never on the thread count or the clock.

use crate::film::{Block, Film};
use crate::integrator::Integrator;
use crate::math::{Color, Sampler};
use crate::scene::Scene;
use glam::Vec2;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

pub const TILE_SIZE: u32 = 16;

/// Progress reported after every pass.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub spp_done: u32,
    pub spp_total: u32,
    pub elapsed: Duration,
}

pub struct RenderOptions<'a> {
    pub spp: u32,
    pub seed: u64,
    /// Index of the first sample (pass) to render: samples `first_sample..first_sample + spp`
    /// are drawn, so batches rendered apart with the same seed add up to one render
    /// ([`crate::passes`]). 0 for an ordinary render.
    pub first_sample: u32,
    /// Render no longer than this: no pass starts that would, by the longest pass so far, end
    /// after it (at least one pass is rendered).
    pub time_limit: Option<Duration>,
    /// Set from another thread (e.g. Ctrl-C) to stop after the current tile.
    pub stop: Option<&'a AtomicBool>,
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

impl<'a> RenderOptions<'a> {
    pub fn new(spp: u32, seed: u64) -> Self {
        RenderOptions { spp, seed, first_sample: 0, time_limit: None, stop: None, progress: None }
    }
}

#[derive(Debug)]
pub struct RenderResult {
    pub film: Film,
    /// Samples per pixel in every completed pass.
    pub spp_done: u32,
    pub elapsed: Duration,
    /// True when a stop request or the time budget ended the render early.
    pub interrupted: bool,
    /// Samples whose radiance was NaN, infinite or negative (replaced by black).
    pub invalid_samples: u64,
}

impl RenderResult {
    pub fn samples_per_second(&self) -> f64 {
        let n = self.spp_done as f64 * self.film.width as f64 * self.film.height as f64;
        n / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// Samples per pixel in one pass: about a million samples per pass, a pure function of the
/// image size and the requested spp (never of the thread count).
pub fn samples_per_pass(width: u32, height: u32, spp: u32) -> u32 {
    let pixels = (width as u64 * height as u64).max(1);
    ((1u64 << 20) / pixels).clamp(1, 64).min(spp.max(1) as u64) as u32
}

/// Renders `spp` samples per pixel (or until the time budget / stop flag).
pub fn render(scene: &Scene, integrator: &Integrator, opts: &RenderOptions) -> RenderResult {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut film = Film::new(w, h, scene.filter);
    let tiles: Vec<(u32, u32, u32, u32)> = (0..h.div_ceil(TILE_SIZE))
        .flat_map(|ty| {
            (0..w.div_ceil(TILE_SIZE)).map(move |tx| {
                let x = tx * TILE_SIZE;
                let y = ty * TILE_SIZE;
                (x, y, TILE_SIZE.min(w - x), TILE_SIZE.min(h - y))
            })
        })
        .collect();
    let start = Instant::now();
    // Expensive estimators (final gathering) get proportionally smaller passes, so that time
    // budgets and progress stay responsive; still independent of the thread count.
    let mut per_pass = (samples_per_pass(w, h, opts.spp) / integrator.relative_cost()).max(1);
    if opts.time_limit.is_some() {
        // Short passes (about 65 536 samples): the prediction then misses by little even when
        // other load on the machine changes what a pass costs.
        per_pass = per_pass.div_ceil(16);
    }
    let mut longest_pass = Duration::ZERO;
    let invalid = AtomicU64::new(0);
    let mut done = 0u32;
    let mut interrupted = false;
    let mut blocks: Vec<Block> = tiles.iter().map(|&(x, y, tw, th)| film.block(x, y, tw, th)).collect();
    while done < opts.spp {
        let n = per_pass.min(opts.spp - done);
        if let Some(limit) = opts.time_limit {
            // Budget held by prediction: the next pass costs at most about the longest so far.
            if done > 0 && start.elapsed() + longest_pass > limit {
                interrupted = true;
                break;
            }
        }
        let pass_start = Instant::now();
        let stopped = AtomicBool::new(false);
        blocks.par_iter_mut().zip(tiles.par_iter()).for_each(|(block, &(x0, y0, tw, th))| {
            if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                stopped.store(true, Ordering::Relaxed);
                return;
            }
            block.clear();
            let mut bad = 0u64;
            for y in y0..y0 + th {
                for x in x0..x0 + tw {
                    let pixel = y * w + x;
                    let s0 = opts.first_sample.saturating_add(done);
                    for s in s0..s0.saturating_add(n) {
                        let mut sampler = Sampler::new(opts.seed, 0, pixel, s);
                        let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                        let lens = sampler.next_2d();
                        let ray = scene.camera.generate_ray(pos, lens);
                        let mut l = integrator.li(scene, &ray, &mut sampler);
                        if !l.is_valid() {
                            bad += 1;
                            l = Color::BLACK;
                        }
                        block.put(pos, l);
                    }
                }
            }
            integrator.flush_counters();
            if bad > 0 {
                invalid.fetch_add(bad, Ordering::Relaxed);
            }
        });
        if stopped.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        for b in &blocks {
            film.merge(b);
        }
        done += n;
        longest_pass = longest_pass.max(pass_start.elapsed());
        if let Some(p) = opts.progress {
            p(Progress { spp_done: done, spp_total: opts.spp, elapsed: start.elapsed() });
        }
    }
    RenderResult {
        film,
        spp_done: done,
        elapsed: start.elapsed(),
        interrupted,
        invalid_samples: invalid.load(Ordering::Relaxed),
    }
}
