//! Helpers shared by the integration tests that compare images.
#![allow(dead_code)] // each test binary uses a subset

use caustic::film::Filter;
use caustic::integrator::ppb::{PpbRenderer, PpbSettings};
use caustic::integrator::vcm::BidirRenderer;
use caustic::integrator::{BidirSettings, Integrator, IntegratorSettings, PhotonMapSettings};
use caustic::job::{self, Overrides, RenderJob};
use caustic::math::{Color, Sampler};
use caustic::render::{RenderOptions, RenderResult};
use caustic::scene::xml::LoadOptions;
use caustic::scene::Scene;
use glam::Vec2;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scene with its job; derefs to the scene.
pub struct Loaded {
    pub scene: Scene,
    pub job: RenderJob,
}

impl std::ops::Deref for Loaded {
    type Target = Scene;
    fn deref(&self) -> &Scene {
        &self.scene
    }
}

impl std::ops::DerefMut for Loaded {
    fn deref_mut(&mut self) -> &mut Scene {
        &mut self.scene
    }
}

impl Loaded {
    /// The job's per-pixel integrator (its preprocess run to completion).
    pub fn integrator(&self) -> Integrator {
        caustic::job::registry::pixel_integrator(&self.scene, &self.job.integrator, self.job.seed).unwrap()
    }

    /// The whole render of the job (`caustic::job::render::render_scene`).
    pub fn render(&self, opts: &RenderOptions) -> Result<RenderResult, String> {
        job::render::render_scene(&self.scene, &self.job, opts)
    }
}

/// Loads a scene file with `-D` defaults.
pub fn load(path: &Path, defaults: &[(&str, String)]) -> Loaded {
    let opts = LoadOptions { defaults: defaults.iter().map(|(k, v)| (k.to_string(), v.clone())).collect() };
    let l = job::load_file(path, &opts, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    Loaded { scene: l.scene, job: l.job }
}

/// Loads a scene from a string (relative paths against the repository root).
pub fn load_xml(xml: &str) -> Result<Loaded, String> {
    let l = job::load_str(xml, "test.xml", &repo(), &LoadOptions::default(), &Overrides::default())
        .map_err(|e| e.to_string())?;
    Ok(Loaded { scene: l.scene, job: l.job })
}

/// Loads `scenes/NAME` at `res`² with the photon mapper and a box filter.
pub fn load_photon_mapped(name: &str, res: usize, settings: PhotonMapSettings) -> Loaded {
    let mut l = load(&repo().join("scenes").join(name), &[("res", res.to_string())]);
    l.job.integrator = IntegratorSettings::PhotonMap(settings);
    l.scene.filter = Filter::Box;
    l
}

pub fn mean(img: &[Color]) -> Color {
    img.iter().copied().sum::<Color>() / img.len() as f32
}

/// Pixels that see the (tiny, very bright) light directly, even partially, are left out of the
/// comparisons: with a box filter their value is mostly pixel-coverage noise of the light's
/// edge, for every estimator alike, and says nothing about the estimators.
pub fn masked(img: &[Color], reference: &[Color]) -> Vec<Color> {
    img.iter().zip(reference).map(|(&a, r)| if r.average() < 1.5 { a } else { Color::BLACK }).collect()
}

/// Mean relative error of 8×8 block averages, ε = 1 % of the reference mean.
pub fn block_error(a: &[Color], b: &[Color], w: usize, h: usize) -> f64 {
    let eps = 0.01 * b.iter().map(|c| c.average() as f64).sum::<f64>() / b.len() as f64;
    let (mut sum, mut n) = (0.0, 0);
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            let (mut x, mut y) = (0.0f64, 0.0f64);
            for j in by..(by + 8).min(h) {
                for i in bx..(bx + 8).min(w) {
                    x += a[j * w + i].average() as f64;
                    y += b[j * w + i].average() as f64;
                }
            }
            sum += (x - y).abs() / (y + 64.0 * eps);
            n += 1;
        }
    }
    sum / n as f64
}

/// A committed Mitsuba 3 reference (`tests/reference/NAME.{ref,var,json}`): the per-pixel mean,
/// the variance of that mean, and the samples per pixel behind it (`spp` × `runs`).
pub struct MitsubaReference {
    pub mean: Vec<Color>,
    pub var: Vec<Color>,
    pub samples: u32,
}

pub fn mitsuba_reference(name: &str) -> MitsubaReference {
    let dir = repo().join("crates/caustic/tests/reference");
    let read = |ext: &str| caustic::image_io::read_image(&dir.join(format!("{name}.{ext}.exr")), true).unwrap().data;
    let json = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    let num = |key: &str| -> u32 {
        let k = format!("\"{key}\"");
        let rest = &json[json.find(&k).unwrap_or_else(|| panic!("{name}.json: no {key}")) + k.len()..];
        let rest = rest.trim_start().trim_start_matches(':').trim_start();
        rest[..rest.find([',', '}', '\n']).unwrap_or(rest.len())].trim().parse().unwrap()
    };
    MitsubaReference { mean: read("ref"), var: read("var"), samples: num("spp") * num("runs") }
}

/// Per-iteration images of one render: `[iteration][pixel]`.
pub type Iterations = Vec<Vec<[f32; 3]>>;

/// Path tracing (the job's settings, a path tracer's), one sample per pixel per iteration,
/// box filter (uniform in the pixel).
pub fn render_path(scene: &Scene, settings: &IntegratorSettings, iterations: u32, seed: u64) -> Iterations {
    let integrator = caustic::job::registry::pixel_integrator(scene, settings, seed).unwrap();
    let (w, h) = (scene.camera.width, scene.camera.height);
    (0..iterations)
        .map(|s| {
            (0..w * h)
                .into_par_iter()
                .map(|pixel| {
                    let (x, y) = (pixel % w, pixel / w);
                    let mut sampler = Sampler::new(seed, 0, pixel, s);
                    let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                    let lens = sampler.next_2d();
                    let ray = scene.camera.generate_ray(pos, lens);
                    let l = integrator.li(scene, &ray, &mut sampler);
                    if l.is_valid() {
                        l.to_array()
                    } else {
                        [0.0; 3]
                    }
                })
                .collect()
        })
        .collect()
}

/// A bidirectional render; iteration i's image is the growth of the film's sums.
pub fn render_bidir(scene: &Scene, settings: &BidirSettings, iterations: u32, seed: u64) -> Iterations {
    let mut r = BidirRenderer::new(scene, settings.clone()).unwrap();
    let mut prev = vec![[0f64; 3]; (scene.camera.width * scene.camera.height) as usize];
    (0..iterations)
        .map(|_| {
            r.iteration(seed);
            pass_delta(&r.film().data, &mut prev)
        })
        .collect()
}

/// Two-sided critical value for α = 1e-3, the per-pixel threshold of the render z-tests.
pub const Z_CRIT: f64 = 3.290_527;

/// Per-pixel, per-channel mean of `iterations` and the variance of that mean (every
/// iteration is an independent sample of a pixel).
pub fn pixel_moments(iterations: &Iterations) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let n = iterations.len() as f64;
    let pixels = iterations.first().map_or(0, |i| i.len());
    let mut mean = vec![[0f64; 3]; pixels];
    let mut var = vec![[0f64; 3]; pixels];
    for img in iterations {
        for (p, v) in img.iter().enumerate() {
            for c in 0..3 {
                mean[p][c] += v[c] as f64 / n;
            }
        }
    }
    for img in iterations {
        for (p, v) in img.iter().enumerate() {
            for c in 0..3 {
                var[p][c] += (v[c] as f64 - mean[p][c]).powi(2) / ((n - 1.0) * n);
            }
        }
    }
    (mean, var)
}

/// The outcome of a per-pixel z-test of two renders.
pub struct ZTest {
    /// Fraction of pixels with |z| < [`Z_CRIT`] in every channel.
    pub pass_fraction: f64,
    /// Largest |z| and its pixel.
    pub worst: (usize, f64),
    /// Whole-image mean of each render (channel average), and the z of their difference.
    pub means: (f64, f64),
    pub image_z: f64,
}

/// z = (a − b) / sqrt(var_a + var_b) per pixel and channel, as in `tests/bidir.rs` and
/// `tests/mitsuba_reference.rs` (with the same floor for pixels both renders give exactly),
/// and the z of the whole-image means from the per-iteration image means.
pub fn z_test(a: &Iterations, b: &Iterations) -> ZTest {
    let ((ma, va), (mb, vb)) = (pixel_moments(a), pixel_moments(b));
    let mut pass = 0usize;
    let mut worst = (0usize, 0.0f64);
    for p in 0..ma.len() {
        let mut zmax = 0.0f64;
        for c in 0..3 {
            let (x, y) = (ma[p][c], mb[p][c]);
            let v = (va[p][c] + vb[p][c]).max((1e-5 * x.abs().max(y.abs())).powi(2) + 1e-14);
            zmax = zmax.max(((x - y) / v.sqrt()).abs());
        }
        pass += (zmax < Z_CRIT) as usize;
        if zmax > worst.1 {
            worst = (p, zmax);
        }
    }
    let image = |r: &Iterations| -> (f64, f64) {
        let per: Vec<f64> = r
            .iter()
            .map(|img| img.iter().map(|v| (v[0] + v[1] + v[2]) as f64 / 3.0).sum::<f64>() / img.len() as f64)
            .collect();
        let n = per.len() as f64;
        let m = per.iter().sum::<f64>() / n;
        (m, per.iter().map(|x| (x - m).powi(2)).sum::<f64>() / ((n - 1.0) * n))
    };
    let ((ia, iva), (ib, ivb)) = (image(a), image(b));
    ZTest {
        pass_fraction: pass as f64 / ma.len().max(1) as f64,
        worst,
        means: (ia, ib),
        image_z: (ia - ib) / (iva + ivb).max(1e-30).sqrt(),
    }
}

/// Loads a scene file with load options.
pub fn load_with(path: &Path, opts: &LoadOptions) -> Loaded {
    let l = job::load_file(path, opts, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    Loaded { scene: l.scene, job: l.job }
}

/// The fog box of the media tests (a null cube of side 2; σ_t 1.5, albedo 0.9, HG 0.3) over a
/// diffuse floor just below it (surface photons, direct light through fog), under a small area
/// light, with a glass sphere in the fog (a volumetric caustic in dense fog) or without; `res`²
/// pixels, box filter (every sample stays in its pixel, for whole-image means).
pub fn fog_floor(res: u32, glass: bool) -> Loaded {
    let sphere = if glass {
        r#"<shape type="sphere"><float name="radius" value="0.45"/><point name="center" x="0" y="0.2" z="0"/>
            <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf><ref name="exterior" id="fog"/></shape>"#
    } else {
        ""
    };
    let xml = format!(
        r#"<scene version="3.0.0"><integrator type="volpath"/>
        <sensor type="perspective"><float name="fov" value="40"/>
            <transform name="to_world"><lookat origin="0,0,-4.5" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>
        <medium type="homogeneous" id="fog"><float name="sigma_t" value="1.5"/><float name="albedo" value="0.9"/>
            <phase type="hg"><float name="g" value="0.3"/></phase></medium>
        <shape type="cube"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        {sphere}
        <shape type="rectangle"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/><translate y="-1.01"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="1.8"/></transform>
            <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape></scene>"#
    );
    let mut l = load_xml(&xml).unwrap();
    l.scene.filter = Filter::Box;
    l
}

/// A ppb render with its passes as samples (each pass: the change of the renderer's sums).
pub fn render_ppb(scene: &Scene, settings: &PpbSettings, passes: u32, seed: u64) -> Iterations {
    let mut r = PpbRenderer::new(scene, settings.clone()).unwrap();
    let pixels = (scene.camera.width * scene.camera.height) as usize;
    let mut prev = vec![[0.0f64; 3]; pixels];
    (0..passes)
        .map(|_| {
            r.pass(seed);
            pass_delta(r.sums(), &mut prev)
        })
        .collect()
}

/// One pass as a sample: each pixel's running sums now minus `prev` (RGB), with `prev` moved
/// on to the sums.
pub fn pass_delta(sums: &[[f64; 4]], prev: &mut [[f64; 3]]) -> Vec<[f32; 3]> {
    sums.iter()
        .zip(prev.iter_mut())
        .map(|(s, p)| {
            let v = [(s[0] - p[0]) as f32, (s[1] - p[1]) as f32, (s[2] - p[2]) as f32];
            *p = [s[0], s[1], s[2]];
            v
        })
        .collect()
}
