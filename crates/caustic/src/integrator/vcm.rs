//! The bidirectional family on one algorithm: light tracing, bidirectional path tracing and
//! vertex connection and merging (Georgiev, Křivánek, Davidovič, Slusallek 2012; Hachisuka,
//! Pantaleoni, Jensen 2012 call the same estimator UPS), with bidirectional photon mapping
//! and progressive photon mapping as its merging-only modes — the structure of SmallVCM's
//! `VertexCM`, with every switch a named [`BidirMode`] (never chosen silently).
//!
//! One iteration (one sample per pixel, [`BidirRenderer::iteration`]):
//! 1. **Light subpaths.** N_L = width · height light subpaths are traced by the shared random
//!    walk ([`crate::transport::walk`], importance transport). Every vertex on a non-delta
//!    surface is stored (for connections and merging) and connected to the camera (t = 1,
//!    light tracing), splatting through the film's filter.
//! 2. **Hash grid.** The stored vertices go into the [`HashGrid`] with the iteration's merge
//!    radius r_i = r_1 · i^((α − 1)/2) (i = 1, 2, …; r_1 = `radius_factor` × scene radius).
//! 3. **Camera subpaths.** One per pixel, drawn through the film's filter (filter importance
//!    sampling), by the same walk in radiance transport. At each non-delta vertex: next-event
//!    estimation (s = 1), connection to every vertex of the light subpath with the pixel's
//!    index (s ≥ 2), and merging with the light vertices within r_i (vertex merging). Emission
//!    found by the walk is the s = 0 technique.
//!
//! All weights come from the recursive quantities of [`crate::transport::mis`] (the technical
//! report's eqs. 31–49); merging is normalised by 1/(π r² N_L) (eq. 11). Light tracing and
//! PPM have weight 1 everywhere, so their subpaths do not carry the quantities. The per-pixel
//! result of an iteration is the camera estimate plus the splats; the image is the mean of
//! the iterations, so a render can stop after any iteration.
//!
//! | parameter (`<integrator type="vcm">`, `"bdpt"`, `"lighttracer"`/`"ptracer"`) | default | meaning |
//! |---|---|---|
//! | mode (vcm only)  | vcm    | `vcm` (connections + merging), `bpm` (merging only: bidirectional photon mapping), `ppm` (merging at the first non-delta camera vertex only) |
//! | max_depth        | -1     | longest path in segments (-1: unbounded) |
//! | rr_depth         | 5      | subpaths start Russian roulette after this many segments (≥ 1) |
//! | radius_factor    | 0.003  | vcm/bpm/ppm: initial merge radius as a fraction of the scene's bounding-sphere radius (> 0) |
//! | alpha            | 0.75   | vcm/bpm/ppm: radius reduction, r_i = r_1 · i^((α−1)/2), α ∈ (0, 1] |
//! | footprint_scale  | 0      | vcm/bpm/ppm: > 0: the camera path's first vertex after its delta chain merges with radius `footprint_scale` × its pixel footprint (ray differentials, within [10⁻⁴, 0.05] × scene radius) × i^((α−1)/2), every other vertex with r_i; 0: r_i everywhere |
//! | heuristic        | power  | `power` (β = 2) or `balance` (β = 1) |
//! | hide_emitters    | false  | emitters seen directly by the camera are black (paths of one segment; as Mitsuba 3's `ptracer`, the rest of the image is unchanged) |
//!
//! **Footprint radii** (issue 18, `footprint_scale` > 0). The camera ray carries its pixel's
//! ray differential through the delta chain ([`crate::progressive::footprint`], as SPPM's
//! visible points); at the first vertex x_m whose earlier scatterings were all delta (the
//! visible point) the merge radius is r_m = clamp(s · w(x_m)) · i^((α−1)/2) instead of r_i.
//! Its merges gather within r_m and are normalised by 1/(π r_m² N_L), and every MIS weight
//! takes η_m = π r_m² N_L for that vertex: the camera side's NEE, connections and merges
//! there, the scattering that leaves it ([`SubpathState::merge_radius`],
//! [`mis::on_scatter_at`]), and a light vertex connected to the camera (t = 1), which is
//! that vertex for the path it makes, with the footprint of the camera ray through its film
//! position. Why only x_m can have a radius of its own with exact weights is derived in
//! [`crate::transport::mis`]. A light vertex merged with x_m takes r_m (the kernel and its
//! weight use the same radius). Off, every number is as before.
//!
//! Every light and sensor is supported (issue 14 §6). Area lights are sampled uniformly by
//! area in next-event estimation (the path tracer samples spheres by solid angle): every
//! technique must use the same densities. Lights at infinity (`constant`, `envmap`) and
//! `directional` emit from a disk covering the scene's bounding sphere (pbrt-v4's
//! `SampleLe`; the envmap's directions by its luminance distribution, the one next-event
//! estimation uses), next-event estimation connects to them, and camera subpaths that leave
//! the scene find the non-delta ones; their MIS quantities are SmallVCM's background light's
//! (no area measure at the light: p_direct is the direction's solid-angle density, no cosine
//! at the light, and the first segment's length stays out of dVCM). Light subpaths connect to
//! the pinhole, to a point on a thin lens, or along the view direction to an orthographic
//! sensor ([`crate::camera::Camera::connect`]). Emitters seen directly (camera paths of one
//! segment) have weight 1; the light tracer, which has no camera paths, leaves them black.
//!
//! Media (issue 16): the light tracer walks through them (light subpaths start in their
//! light's medium; collisions are [`Vertex::Medium`]s connected to the camera with the phase
//! function in place of the BSDF; every camera connection, emission points' included, takes
//! the transmittance through media and null boundaries, which count no depth as in volpath).
//! BDPT, VCM and its modes refuse media until UPBP (`job::registry::check_media`).

//! Memory: the light vertices of one iteration (≈ 140 B each, a few per pixel; connecting
//! modes) and their 48-byte merge records (three times: per chunk, concatenated, and in the
//! grid's slot order) with the grid (merging modes); all buffers are reused between
//! iterations.
//!
//! Files: this one (modes, settings, the iteration and the subpaths) and `vcm/techniques.rs`
//! (the techniques at a camera vertex: emission, NEE, connection, merging).

mod params;
mod techniques;

use crate::bsdf::{Bsdf, TransportMode};
use crate::film::{Film, PixelFilter};
use crate::geometry::SurfaceInteraction;
use crate::light::Light;
use crate::math::{Color, Sampler, Transform};
use crate::progressive::footprint::EyeDifferential;
use crate::scene::Scene;
use crate::spatial::HashGrid;
use crate::transport::emission::{sample_emission, EmissionRecord};
use crate::transport::mis::{self, VertexMis};
use crate::transport::{
    geo_cos, transmittance, transmittance_in, walk, walk_mut, MediumVertex, MisConsts, SegmentEnd, SegmentEnding,
    SubpathState, SurfaceVertex, Vertex, Visit, WalkSettings,
};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Which techniques the algorithm uses (SmallVCM's algorithm switch, made explicit).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BidirMode {
    /// Light subpaths connected to the camera only (`lighttracer`, `ptracer`): no camera
    /// subpaths. Area emitters seen directly come from connecting each emission point to the
    /// camera (Mitsuba's `ptracer`); emitters seen through delta surfaces stay black.
    LightTrace,
    /// All connections, no merging (`bdpt`).
    Bdpt,
    /// Connections and merging (`vcm`).
    Vcm,
    /// Merging at every non-delta camera vertex, no connections except emission found by
    /// camera paths through delta chains (`vcm` mode `bpm`).
    Bpm,
    /// Merging at the first non-delta camera vertex only, with weight 1 (`vcm` mode `ppm`).
    Ppm,
}

impl BidirMode {
    pub fn name(self) -> &'static str {
        match self {
            BidirMode::LightTrace => "lighttracer",
            BidirMode::Bdpt => "bdpt",
            BidirMode::Vcm => "vcm",
            BidirMode::Bpm => "vcm:bpm",
            BidirMode::Ppm => "vcm:ppm",
        }
    }

    fn uses_vc(self) -> bool {
        matches!(self, BidirMode::Bdpt | BidirMode::Vcm)
    }

    fn uses_vm(self) -> bool {
        matches!(self, BidirMode::Vcm | BidirMode::Bpm | BidirMode::Ppm)
    }

    /// Whether the subpaths carry the recursive MIS quantities: light tracing has one
    /// technique, and PPM weighs its merges 1 (emission only counts through delta chains),
    /// so neither needs them.
    fn uses_mis(self) -> bool {
        matches!(self, BidirMode::Bdpt | BidirMode::Vcm | BidirMode::Bpm)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct BidirSettings {
    pub mode: BidirMode,
    pub max_depth: i32,
    pub rr_depth: i32,
    pub radius_factor: f32,
    pub alpha: f32,
    /// 2: power heuristic, 1: balance heuristic.
    pub mis_power: f32,
    /// Emitters seen directly by the camera are black.
    pub hide_emitters: bool,
    /// Footprint merge radii at the end of the camera's delta chain when positive (module
    /// documentation); 0: off.
    pub footprint_scale: f32,
}

impl BidirSettings {
    pub fn new(mode: BidirMode) -> BidirSettings {
        BidirSettings {
            mode,
            max_depth: -1,
            rr_depth: 5,
            radius_factor: 0.003,
            alpha: 0.75,
            mis_power: 2.0,
            hide_emitters: false,
            footprint_scale: 0.0,
        }
    }
}

/// A stored light-subpath vertex.
#[derive(Clone, Copy, Debug)]
pub struct LightVertex {
    pub si: SurfaceInteraction,
    pub throughput: Color,
    /// Segments from the light to this vertex.
    pub path_length: u32,
    pub mis: VertexMis,
}

/// What merging needs of a light vertex (the camera vertex's BSDF is the one evaluated):
/// 48 bytes, copied into the hash grid's slot order so that a query reads neighbours.
#[derive(Clone, Copy, Debug)]
pub struct MergeRecord {
    pub p: Vec3,
    /// Direction towards the previous light vertex (world space).
    pub wi: Vec3,
    pub throughput: Color,
    pub path_length: u32,
    pub d_vcm: f32,
    pub d_vm: f32,
}

impl MergeRecord {
    const ZERO: MergeRecord =
        MergeRecord { p: Vec3::ZERO, wi: Vec3::ZERO, throughput: Color::BLACK, path_length: 0, d_vcm: 0.0, d_vm: 0.0 };
}

const _: () = assert!(std::mem::size_of::<MergeRecord>() == 48);

/// One chunk's output of the light pass (reused between iterations).
#[derive(Default)]
struct LightChunk {
    vertices: Vec<LightVertex>,
    /// End (exclusive) of each path's vertices in `vertices`.
    ends: Vec<u32>,
    /// Merging modes: every stored vertex as a [`MergeRecord`], and the bounds of their
    /// positions (the hash grid then needs no pass of its own to find them).
    merge: Vec<MergeRecord>,
    merge_lower: Vec3,
    merge_upper: Vec3,
    /// Light-tracing splats binned by band of [`SPLAT_BAND`] image rows (a splat whose filter
    /// footprint spans two bands is in both): bands are then splatted in parallel, each
    /// touching a cache-sized strip of the image.
    splats: Vec<Vec<(Vec2, Color)>>,
    invalid: u64,
}

/// Image rows per splatting band.
const SPLAT_BAND: usize = 8;

/// Edge of the pixel tiles the camera pass traces (and height of its parallel bands).
const TILE: usize = 8;

/// Light subpaths per parallel work item.
const LIGHT_CHUNK: usize = 1024;

/// The renderer's state: settings, per-iteration buffers and the accumulated image.
pub struct BidirRenderer<'a> {
    scene: &'a Scene,
    pub settings: BidirSettings,
    world_to_camera: Transform,
    /// The filter the camera paths sample and the splats use, with Mitsuba's border pixels.
    filter: PixelFilter,
    max_length: u32,
    base_radius: f32,
    chunks: Vec<LightChunk>,
    /// The chunks' merge records in chunk order (the grid's items) and in slot order.
    merge_flat: Vec<MergeRecord>,
    merge_slotted: Vec<MergeRecord>,
    grid: HashGrid,
    /// Per-pixel camera estimate of the current iteration.
    camera: Vec<Color>,
    /// Σ over iterations of (camera estimate + splats), per pixel.
    accum: Vec<[f64; 3]>,
    /// Index of the next iteration (the iterations before `first_iteration` were rendered
    /// elsewhere or not at all: see [`BidirRenderer::start_at`]).
    pub iterations: u32,
    first_iteration: u32,
    pub invalid_samples: u64,
}

impl<'a> BidirRenderer<'a> {
    /// The renderer for `scene` (every light and camera caustic has is supported; the
    /// `Result` is for what a scene could hold that the family cannot render).
    pub fn new(scene: &'a Scene, settings: BidirSettings) -> Result<BidirRenderer<'a>, String> {
        let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
        let max_length = if settings.max_depth < 0 { u32::MAX / 4 } else { settings.max_depth as u32 };
        Ok(BidirRenderer {
            scene,
            world_to_camera: scene.camera.to_world.inverse(),
            filter: PixelFilter::new(scene.filter, scene.camera.width, scene.camera.height),
            max_length,
            base_radius: settings.radius_factor * scene.radius,
            settings,
            chunks: Vec::new(),
            merge_flat: Vec::new(),
            merge_slotted: Vec::new(),
            grid: HashGrid::new(),
            camera: vec![Color::BLACK; w * h],
            accum: vec![[0.0; 3]; w * h],
            iterations: 0,
            first_iteration: 0,
            invalid_samples: 0,
        })
    }

    /// N_L: one light subpath per pixel.
    pub fn light_paths(&self) -> usize {
        self.camera.len()
    }

    /// The merge radius of iteration `i` (0-based): r_1 · (i + 1)^((α − 1)/2).
    pub fn merge_radius(&self, i: u32) -> f32 {
        let a = self.settings.alpha.clamp(1e-3, 1.0);
        (self.base_radius * ((i + 1) as f32).powf(0.5 * (a - 1.0))).max(1e-7)
    }

    /// Whether camera paths carry ray differentials for footprint radii.
    fn footprints(&self) -> bool {
        self.settings.footprint_scale > 0.0 && self.settings.mode.uses_vm()
    }

    /// The merge radius of iteration `i` (0-based) at a vertex with pixel footprint `w`
    /// (module documentation): clamp(s · w) · (i + 1)^((α − 1)/2); 0 (the iteration's
    /// radius) where the footprint is unknown.
    pub fn footprint_radius(&self, w: f32, i: u32) -> f32 {
        if !(w > 0.0) {
            return 0.0;
        }
        let a = self.settings.alpha.clamp(1e-3, 1.0);
        let r0 = crate::progressive::footprint::initial_radius_from_footprint(
            w,
            self.settings.footprint_scale,
            self.scene.radius,
        );
        (r0 * ((i + 1) as f32).powf(0.5 * (a - 1.0))).max(1e-7)
    }

    /// Makes iteration `first` (0-based) the next one, with its sampler streams and merge
    /// radius, and clears the accumulated image: batches of iterations rendered apart add up
    /// to one render ([`crate::passes`]).
    pub fn start_at(&mut self, first: u32) {
        self.iterations = first;
        self.first_iteration = first;
        self.accum.iter_mut().for_each(|a| *a = [0.0; 3]);
    }

    /// Iterations accumulated since [`BidirRenderer::start_at`] (all of them without it).
    pub fn iterations_done(&self) -> u32 {
        self.iterations - self.first_iteration
    }

    /// The mean of the iterations so far, as a film (Σ per pixel, weight = iterations done).
    pub fn film(&self) -> Film {
        let (w, h) = (self.scene.camera.width, self.scene.camera.height);
        let mut film = Film::new(w, h, self.scene.filter);
        let n = self.iterations_done() as f64;
        for (d, a) in film.data.iter_mut().zip(&self.accum) {
            *d = [a[0], a[1], a[2], n];
        }
        film
    }

    /// Renders one iteration with sampler streams keyed on (seed, iteration index).
    pub fn iteration(&mut self, seed: u64) {
        let it = self.iterations;
        let mode = self.settings.mode;
        let radius = self.merge_radius(it);
        let n_light = self.light_paths();
        let c = MisConsts::new(self.settings.mis_power, mode.uses_vc(), mode.uses_vm(), radius, n_light as f32);

        // 1. Light subpaths, in fixed chunks (the result is the same for any thread count).
        let n_chunks = n_light.div_ceil(LIGHT_CHUNK);
        let n_bands = (self.scene.camera.height as usize).div_ceil(SPLAT_BAND);
        let mut chunks = std::mem::take(&mut self.chunks);
        chunks.resize_with(n_chunks, LightChunk::default);
        {
            let ctx = Ctx { r: self, c, radius, it };
            chunks.par_iter_mut().enumerate().for_each(|(ci, chunk)| {
                chunk.vertices.clear();
                chunk.ends.clear();
                chunk.merge.clear();
                (chunk.merge_lower, chunk.merge_upper) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                chunk.splats.resize_with(n_bands, Vec::new);
                chunk.splats.iter_mut().for_each(Vec::clear);
                chunk.invalid = 0;
                let lo = ci * LIGHT_CHUNK;
                let hi = (lo + LIGHT_CHUNK).min(n_light);
                for path in lo..hi {
                    ctx.trace_light_path(seed, it, path as u32, chunk);
                    chunk.ends.push(chunk.vertices.len() as u32);
                }
            });
        }
        self.chunks = chunks;

        // 2. The hash grid over the light vertices (merging modes only).
        if mode.uses_vm() {
            // The chunks' records, concatenated in chunk order by all threads (one slice of
            // `merge_flat` per chunk; the vector keeps its length between iterations, so only
            // growth writes new elements before the copy).
            let total = self.chunks.iter().map(|c| c.merge.len()).sum();
            self.merge_flat.resize(total, MergeRecord::ZERO);
            let mut rest = self.merge_flat.as_mut_slice();
            let mut parts = Vec::with_capacity(self.chunks.len());
            for chunk in &self.chunks {
                let (part, tail) = rest.split_at_mut(chunk.merge.len());
                parts.push((part, &chunk.merge));
                rest = tail;
            }
            parts.into_par_iter().for_each(|(dst, src)| dst.copy_from_slice(src));
            let bounds = self.chunks.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c.merge_lower), hi.max(c.merge_upper))
            });
            self.grid.build_from_in_bounds(&self.merge_flat, |r| r.p, 2.0 * radius, bounds);
            // The records in the grid's slot order: a query then reads records of the cells
            // it just scanned, which the previous query (the neighbouring pixel's) mostly
            // touched too. With SmallVCM's radius a query finds only ~0.4 light vertices, but
            // a random read of each costs more (a miss the query waits on) than this copy
            // (independent reads that overlap): 25 ms less in the camera pass for 8 ms here
            // (512², two threads).
            self.grid.gather(&self.merge_flat, &mut self.merge_slotted);
        }

        // 3. Camera subpaths, one per pixel.
        if mode != BidirMode::LightTrace {
            let w = self.scene.camera.width as usize;
            let mut camera = std::mem::take(&mut self.camera);
            let invalid = AtomicU64::new(0);
            {
                let ctx = Ctx { r: self, c, radius, it };
                // Bands of TILE rows in parallel, each traced in TILE × TILE tiles: neighbouring
                // camera vertices merge with the same light vertices, which a tile finds in
                // cache (a row of 512 pixels had evicted them before the next row came back).
                camera.par_chunks_mut(w * TILE).enumerate().for_each(|(band, rows)| {
                    let mut bad = 0;
                    let h = rows.len() / w;
                    for x0 in (0..w).step_by(TILE) {
                        for dy in 0..h {
                            for x in x0..(x0 + TILE).min(w) {
                                let y = band * TILE + dy;
                                let l = ctx.trace_camera_path(seed, it, x as u32, y as u32);
                                rows[dy * w + x] = if l.is_valid() {
                                    l
                                } else {
                                    bad += 1;
                                    Color::BLACK
                                };
                            }
                        }
                    }
                    if bad > 0 {
                        invalid.fetch_add(bad, Ordering::Relaxed);
                    }
                });
            }
            self.invalid_samples += invalid.load(Ordering::Relaxed);
            for (a, l) in self.accum.iter_mut().zip(&camera) {
                a[0] += l.r as f64;
                a[1] += l.g as f64;
                a[2] += l.b as f64;
            }
            self.camera = camera;
        }

        // Light-tracing splats: bands of rows in parallel, each in chunk order (the same
        // sums for any thread count).
        let (w, h) = (self.scene.camera.width as i32, self.scene.camera.height as i32);
        let (filter, border) = (&self.filter.sampler, &self.filter.border);
        let chunks = &self.chunks;
        self.invalid_samples += chunks.iter().map(|c| c.invalid).sum::<u64>();
        let band_len = SPLAT_BAND * w as usize;
        self.accum.par_chunks_mut(band_len).enumerate().for_each(|(band, rows)| {
            let row0 = (band * SPLAT_BAND) as i32;
            let row1 = (row0 + SPLAT_BAND as i32).min(h) - 1;
            for chunk in chunks {
                let Some(splats) = chunk.splats.get(band) else { continue };
                for &(pos, l) in splats {
                    filter.for_each_splat_pixel(pos, w, (row0, row1), |x, y, wgt| {
                        let wgt = (wgt * border.pixel_factor(x as u32, y as u32)) as f64;
                        let a = &mut rows[((y - row0) * w + x) as usize];
                        a[0] += wgt * l.r as f64;
                        a[1] += wgt * l.g as f64;
                        a[2] += wgt * l.b as f64;
                    });
                }
            }
        });
        self.iterations += 1;
    }

    /// The stored vertices of light subpath `path` (the one camera path `path` connects to).
    #[inline]
    fn light_path(&self, path: usize) -> &[LightVertex] {
        let chunk = &self.chunks[path / LIGHT_CHUNK];
        let i = path % LIGHT_CHUNK;
        let lo = if i == 0 { 0 } else { chunk.ends[i - 1] as usize };
        let hi = chunk.ends.get(i).map_or(lo, |&e| e as usize);
        &chunk.vertices[lo..hi]
    }
}

/// Keys the light subpaths' random streams apart from the camera subpaths'.
const LIGHT_STREAM: u64 = 0x4C49_4748_5450_4154;
/// Keys the lens sample of the light tracer's emitter-to-camera connection (t = 0).
const EMITTER_LENS_STREAM: u64 = 0x454D_4954_4C45_4E53;
/// Keys the ratio tracking of that connection's transmittance (heterogeneous media only).
const EMITTER_TR_STREAM: u64 = 0x454D_4954_5452_414E;

/// The per-iteration context the subpath tracers share (read-only).
struct Ctx<'r, 's> {
    r: &'r BidirRenderer<'s>,
    c: MisConsts,
    radius: f32,
    /// The iteration (0-based: the footprint radii's schedule).
    it: u32,
}

impl Ctx<'_, '_> {
    fn scene(&self) -> &Scene {
        self.r.scene
    }

    /// Light subpath `path` (the one camera path `path` connects to): emission, then the walk.
    fn trace_light_path(&self, seed: u64, it: u32, path: u32, out: &mut LightChunk) {
        let scene = self.scene();
        let mode = self.r.settings.mode;
        let mut sampler = Sampler::new(seed ^ LIGHT_STREAM, it, path, 0);
        let Some(e) = sample_emission(scene, &mut sampler) else { return };
        if mode == BidirMode::LightTrace && !self.r.settings.hide_emitters {
            self.connect_emitter_to_camera(&e, seed, it, path, out);
        }
        // Area lights: NEE picks the point uniformly by area (density pdf_pos); delta
        // positions: 1 by convention (the report's); lights at infinity: the direction's
        // solid-angle density, and cos_light = 1 (SmallVCM's background light).
        let (d_vcm, d_vc, d_vm) =
            mis::light_start(e.emission_pdf_w(), e.direct_pdf_a(), e.cos_light, e.is_delta(), &self.c);
        let mut state = SubpathState {
            d_vcm,
            d_vc,
            d_vm,
            is_finite_light: e.is_finite,
            medium: e.medium,
            ..SubpathState::new(e.ray.o, e.ray.d, e.flux)
        };
        let max = self.r.max_length;
        // A vertex at length L connects to the camera for a path of L + 1 segments; light
        // tracing and PPM (every technique has weight 1) need no MIS quantities.
        let mut settings = WalkSettings::new(
            TransportMode::Importance,
            max.saturating_sub(1),
            self.r.settings.rr_depth.max(1) as u32,
            mode.uses_mis(),
        );
        // Through media (the light tracer only: the others refuse them) index-matched
        // boundaries count no depth, as in volpath; without media the walk is unchanged.
        settings.null_is_vertex = !scene.has_media();
        let (store, merge) = (mode.uses_vc(), mode.uses_vm());
        let to_camera = mode.uses_vc() || mode == BidirMode::LightTrace;
        let lens = scene.camera.needs_lens_sample();
        walk(
            scene,
            &settings,
            &self.c,
            &mut state,
            &mut sampler,
            |_, _| {},
            |v, st, sampler| {
                let (si, bsdf) = match *v {
                    Vertex::Surface(SurfaceVertex { si, bsdf }) => (si, bsdf),
                    Vertex::Medium(mv) => {
                        // Only the light tracer meets media (the others refuse them:
                        // `job::registry::check_media`): a collision connects to the camera
                        // with the phase function in place of the BSDF.
                        if to_camera && st.path_length < max {
                            let u_lens = if lens { sampler.next_2d() } else { Vec2::ZERO };
                            self.connect_medium_to_camera(&mv, st, u_lens, sampler, out);
                        }
                        return if st.path_length + 2 > max { Visit::Stop } else { Visit::Continue };
                    }
                };
                if bsdf.flags().has_smooth() {
                    if store {
                        out.vertices.push(LightVertex {
                            si: *si,
                            throughput: st.throughput,
                            path_length: st.path_length,
                            mis: VertexMis::from(st),
                        });
                    }
                    if merge {
                        // (Stored vertices are finite: the scene's intersection checks.)
                        out.merge_lower = out.merge_lower.min(si.p);
                        out.merge_upper = out.merge_upper.max(si.p);
                        out.merge.push(MergeRecord {
                            p: si.p,
                            wi: si.to_world(si.wi),
                            throughput: st.throughput,
                            path_length: st.path_length,
                            d_vcm: st.d_vcm,
                            d_vm: st.d_vm,
                        });
                    }
                    if to_camera && st.path_length < max {
                        // A thin lens's connection samples a lens point (the pinhole's
                        // streams stay as they were).
                        let u_lens = if lens { sampler.next_2d() } else { Vec2::ZERO };
                        self.connect_to_camera(si, bsdf, st, u_lens, sampler, out);
                    }
                }
                if !settings.null_is_vertex && bsdf.null_transmission(si).is_some() {
                    // Media: a boundary Mitsuba's volpath may cross without a depth (null,
                    // mask, thin dielectric); the walk ends the path if it scatters instead.
                    Visit::Continue
                } else if st.path_length + 2 > max {
                    Visit::Stop
                } else {
                    Visit::Continue
                }
            },
        );
    }

    /// The camera's connection to the world point `p` (`u_lens` picks a thin lens's point),
    /// when its film position lies within the reconstruction filter's reach of the image.
    #[inline]
    fn camera_connection(&self, p: Vec3, u_lens: Vec2) -> Option<crate::camera::CameraConnection> {
        let cam = &self.scene().camera;
        let conn = cam.connect(&self.r.world_to_camera, p, u_lens)?;
        let (pos, fr) = (conn.film, self.r.filter.sampler.filter().radius());
        (pos.x > -fr && pos.y > -fr && pos.x < cam.width as f32 + fr && pos.y < cam.height as f32 + fr).then_some(conn)
    }

    /// t = 1: connects a light vertex to the camera (the pinhole, a point on the thin lens
    /// picked by `u_lens`, or its projection on an orthographic sensor:
    /// [`crate::camera::Camera::connect`]) and splats the contribution (report eq. 46 for the
    /// weight; the camera's importance per unit pixel area is `factor / dist2`, d_image²/cos³θ
    /// over the squared distance for a pinhole, [`crate::camera::Camera::image_plane_dist`]).
    /// The connection's transmittance is taken through media and index-matched boundaries
    /// ([`transmittance_in`], from the medium on the camera's side of the surface:
    /// `Shape::target_medium`); `sampler` serves the ratio tracking of heterogeneous media.
    fn connect_to_camera(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        st: &SubpathState,
        u_lens: Vec2,
        sampler: &mut Sampler,
        out: &mut LightChunk,
    ) {
        let scene = self.scene();
        let Some(conn) = self.camera_connection(si.p, u_lens) else { return };
        let pos = conn.film;
        let (dir, dist2) = (conn.dir, conn.dist2);
        // Light tracing alone needs no densities: the BSDF value only.
        let light_trace = self.r.settings.mode == BidirMode::LightTrace;
        let (f, rev) = if light_trace {
            (bsdf.eval(TransportMode::Importance, si, dir), 0.0)
        } else {
            let (f, _, rev) = bsdf.eval_pdfs(TransportMode::Importance, si, dir);
            (f, rev)
        };
        if f.is_black() {
            return;
        }
        let cos_y = geo_cos(si, dir);
        let w = if light_trace {
            1.0
        } else {
            let camera_pdf_a = conn.factor * cos_y / dist2;
            // With footprint radii this vertex is the camera path's first for the path it
            // makes: its merge takes the footprint of the camera ray through `pos`.
            let r1 = if self.r.footprints() {
                let w = crate::progressive::footprint::direct_footprint(&scene.camera, pos, u_lens, si);
                self.r.footprint_radius(w, self.it)
            } else {
                0.0
            };
            if r1 > 0.0 {
                let c1 = self.c.with_merge_radius(r1);
                mis::weight_camera_connect(&VertexMis::from(st), camera_pdf_a, rev, &c1)
            } else {
                mis::weight_camera_connect(&VertexMis::from(st), camera_pdf_a, rev, &self.c)
            }
        };
        let l = st.throughput * f * (w * conn.factor / (dist2 * self.c.light_paths));
        if !l.is_valid() {
            out.invalid += 1;
            return;
        }
        if l.is_black() {
            return;
        }
        let medium = scene.shapes[si.shape as usize].target_medium(si.winding_normal(), dir, st.medium);
        let tr = transmittance_in(scene, SegmentEnd::surface(si), SegmentEnd::point(conn.p), medium, sampler);
        if tr.is_black() {
            return;
        }
        self.splat(pos, l * tr, out);
    }

    /// t = 1 from a collision in a medium (the light tracer through media): as
    /// [`Ctx::connect_to_camera`] with the phase function's value p(ω_i, ω_cam) in place of
    /// the BSDF's (a medium vertex has no cosine: the free-flight weight T·σ_s/p is already in
    /// the throughput), times the transmittance to the camera through the media and null
    /// boundaries between.
    fn connect_medium_to_camera(
        &self,
        mv: &MediumVertex,
        st: &SubpathState,
        u_lens: Vec2,
        sampler: &mut Sampler,
        out: &mut LightChunk,
    ) {
        let scene = self.scene();
        let Some(conn) = self.camera_connection(mv.p, u_lens) else { return };
        let pos = conn.film;
        let f = mv.phase.eval(mv.wi, conn.dir);
        let l = st.throughput * (f * conn.factor / (conn.dist2 * self.c.light_paths));
        if !l.is_valid() {
            out.invalid += 1;
            return;
        }
        if l.is_black() {
            return;
        }
        let tr =
            transmittance_in(scene, SegmentEnd::point(mv.p), SegmentEnd::point(conn.p), Some(mv.medium_index), sampler);
        if tr.is_black() {
            return;
        }
        self.splat(pos, l * tr, out);
    }

    /// t = 0 of the light tracer: the emission point of an area light seen by the camera
    /// (Mitsuba 3's `ptracer`, `sample_visible_emitters`; the light tracer has no camera path
    /// to find emitters). The point was chosen with density pmf · pdf_pos, and a diffuse
    /// emitter's radiance there is Φ₀ · pmf · pdf_pos · pdf_dir / cos θ (the emission
    /// record's flux, [`crate::transport::emission::EmissionRecord`]), so the splat is
    /// Le · cos θ_cam · We / (pmf · pdf_pos · d²). Delta lights and lights at infinity are not
    /// seen this way. A thin lens's point comes from a stream of its own, so the light
    /// subpath's random numbers stay those of the walk.
    fn connect_emitter_to_camera(&self, e: &EmissionRecord, seed: u64, it: u32, path: u32, out: &mut LightChunk) {
        let scene = self.scene();
        if !matches!(scene.lights[e.light], Light::Area(_)) || e.is_delta() || !(e.cos_light > 0.0) {
            return;
        }
        let cam = &scene.camera;
        let u_lens = if cam.needs_lens_sample() {
            Sampler::new(seed ^ LIGHT_STREAM ^ EMITTER_LENS_STREAM, it, path, 0).next_2d()
        } else {
            Vec2::ZERO
        };
        let p = e.ray.o;
        let Some(conn) = self.camera_connection(p, u_lens) else { return };
        let pos = conn.film;
        let cos_cam = e.n.dot(conn.dir);
        if !(cos_cam > 0.0) {
            return; // the back of a one-sided emitter
        }
        let l = e.flux * (e.pdf_dir * cos_cam / e.cos_light * conn.factor / (conn.dist2 * self.c.light_paths));
        if !l.is_valid() {
            out.invalid += 1;
            return;
        }
        if l.is_black() {
            return;
        }
        // Through the medium the emitted ray leaves into (the emitter's front side, the
        // camera's side too), with a stream of its own for ratio tracking.
        let tr = if scene.has_media() {
            let mut tr_sampler = Sampler::new(seed ^ LIGHT_STREAM ^ EMITTER_TR_STREAM, it, path, 0);
            transmittance_in(scene, SegmentEnd { p, n: e.n }, SegmentEnd::point(conn.p), e.medium, &mut tr_sampler)
        } else {
            transmittance(scene, SegmentEnd { p, n: e.n }, SegmentEnd::point(conn.p))
        };
        if tr.is_black() {
            return;
        }
        self.splat(pos, l * tr, out);
    }

    /// Adds a light-traced contribution at film position `pos` to the bands it reaches.
    fn splat(&self, pos: Vec2, l: Color, out: &mut LightChunk) {
        let fr = self.r.filter.sampler.filter().radius();
        let b0 = ((pos.y - 0.5 - fr).ceil().max(0.0) as usize) / SPLAT_BAND;
        let b1 = ((pos.y - 0.5 + fr).floor().max(0.0) as usize) / SPLAT_BAND;
        for b in b0..=b1.min(out.splats.len().saturating_sub(1)) {
            out.splats[b].push((pos, l));
        }
    }

    /// Camera subpath of pixel (x, y): the camera estimate of this iteration.
    fn trace_camera_path(&self, seed: u64, it: u32, x: u32, y: u32) -> Color {
        let scene = self.scene();
        let cam = &scene.camera;
        let mode = self.r.settings.mode;
        let pixel = y * cam.width + x;
        let mut sampler = Sampler::new(seed, it, pixel, 0);
        let (pos, fw) = self.r.filter.sample(x, y, sampler.next_2d());
        let lens = sampler.next_2d();
        let ray = cam.generate_ray(pos, lens);
        let Some((camera_pdf_w, finite)) = cam.ray_density(ray.d) else { return Color::BLACK };
        if fw == 0.0 {
            return Color::BLACK;
        }
        let (d_vcm, d_vc, d_vm) = mis::camera_start(camera_pdf_w, &self.c);
        // The first segment's length enters dVCM unless the camera's density is per area
        // already (orthographic).
        let mut state = SubpathState {
            d_vcm,
            d_vc,
            d_vm,
            tmax: ray.tmax,
            is_finite_light: finite,
            // The ray starts on the near-clip plane; its density is the pinhole's (or the lens
            // point's), so the first hit's area conversion counts from there.
            start_offset: if finite { cam.near_clip / cam.forward().dot(ray.d) } else { 0.0 },
            ..SubpathState::new(ray.o, ray.d, Color::splat(fw))
        };
        let max = self.r.max_length;
        let settings =
            WalkSettings::new(TransportMode::Radiance, max, self.r.settings.rr_depth.max(1) as u32, mode.uses_mis());
        let (use_vc, use_vm) = (mode.uses_vc(), mode.uses_vm());
        let light_path = self.r.light_path(pixel as usize);
        // Footprint radii: the ray differential along the delta chain (module documentation).
        let mut eye = self.r.footprints().then(|| EyeDifferential::new(cam, pos, lens));
        let mut l = Color::BLACK;
        // Lights at infinity, found when the walk leaves the scene (a separate sum: the two
        // callbacks cannot share `l`).
        let mut l_env = Color::BLACK;
        walk_mut(
            scene,
            &settings,
            &self.c,
            &mut state,
            &mut sampler,
            |seg, st| {
                if seg.ending == SegmentEnding::Escaped {
                    l_env += st.throughput * self.escaped(st);
                }
            },
            |v, st, sampler| {
                // This estimator refuses scenes with media (`job::registry::check_media`).
                let Vertex::Surface(SurfaceVertex { si, bsdf }) = *v else { return Visit::Stop };
                // The vertex's own merge radius and MIS constants (footprint radii at the end
                // of the delta chain), else the iteration's.
                let mut own: Option<(f32, MisConsts)> = None;
                if let Some(e) = eye.as_mut().filter(|_| st.specular_path) {
                    let w = e.at_vertex(scene, si, st.dir);
                    let r = if bsdf.flags().has_smooth() { self.r.footprint_radius(w, self.it) } else { 0.0 };
                    if r > 0.0 {
                        own = Some((r, self.c.with_merge_radius(r)));
                        st.merge_radius = r;
                    }
                    e.leave_specular(scene, si);
                }
                if let Some(light_index) = scene.shapes[si.shape as usize].light {
                    l += st.throughput * self.emission(si, light_index, st);
                }
                if st.path_length >= max {
                    return Visit::Stop;
                }
                if !bsdf.flags().has_smooth() {
                    return Visit::Continue;
                }
                let own_c = own.as_ref().map(|o| &o.1);
                if use_vc {
                    if st.path_length < max {
                        l += st.throughput * self.nee(si, bsdf, st, sampler, own_c);
                    }
                    for lv in light_path {
                        if lv.path_length + 1 + st.path_length > max {
                            break;
                        }
                        l += st.throughput * lv.throughput * self.connect(si, bsdf, st, lv, own_c);
                    }
                }
                if use_vm {
                    l += st.throughput * self.merge(si, bsdf, st, own);
                    if mode == BidirMode::Ppm {
                        return Visit::Stop;
                    }
                }
                Visit::Continue
            },
        );
        l + l_env
    }
}
