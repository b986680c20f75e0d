//! Volume photons tagged by medium (issue 17): a volume estimate gathers only the photons of
//! its query's medium. The scene: a sphere of dense, forward-scattering medium inside thin
//! isotropic fog (an index-matched, null boundary between them), under a small area light.
//! Untagged, the fog near the sphere takes the dense medium's photons (17× its σ_s) with the
//! fog's phase function; tagged, every estimate agrees with volpath block by block.
//!
//! * [`photonmapper_gathers_the_query_medium_only`]: ray marching and the BRE, tagged (the
//!   default) against volpath over 2×2-pixel blocks (replicas: independent photon maps), and
//!   untagged (`volume_medium_tags = false`) measurably off near the sphere.
//! * [`pppm_and_ppb_agree_with_volpath_across_media`]: pppm's fixed-radius point–beam
//!   estimate (its passes as replicas) and ppb's beams (kept per medium) against volpath.

mod common;

use caustic::film::Filter;
use caustic::integrator::photon_map::VolumeEstimate;
use caustic::integrator::ppb::PpbSettings;
use caustic::integrator::{IntegratorSettings, PhotonMapSettings};
use caustic::math::Sampler;
use caustic::progressive::{ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
use common::{load_xml, Iterations};
use glam::Vec2;
use rayon::prelude::*;

const RES: u32 = 8;
/// Blocks of BLOCK × BLOCK pixels.
const BLOCK: u32 = 2;

/// Thin fog (σ_t 0.3, albedo 0.9, isotropic) in a null cube of side 2; a null sphere of
/// radius 0.6 inside it holding a dense medium (σ_t 5, albedo 0.9, HG g = 0.7); a small area
/// light above.
fn scene() -> common::Loaded {
    let xml = format!(
        r#"<scene version="3.0.0"><integrator type="volpath"/>
        <sensor type="perspective"><float name="fov" value="40"/>
            <transform name="to_world"><lookat origin="0,0,-4.5" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="{RES}"/><integer name="height" value="{RES}"/></film></sensor>
        <medium type="homogeneous" id="fog"><float name="sigma_t" value="0.2"/><float name="albedo" value="0.9"/></medium>
        <medium type="homogeneous" id="dense"><float name="sigma_t" value="8"/><float name="albedo" value="0.9"/>
            <phase type="hg"><float name="g" value="0.9"/></phase></medium>
        <shape type="cube"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <shape type="sphere"><float name="radius" value="0.5"/><bsdf type="null"/>
            <ref name="interior" id="dense"/><ref name="exterior" id="fog"/></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="25.6"/><translate y="1.2" z="-2.5"/></transform>
            <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape></scene>"#
    );
    let mut l = load_xml(&xml).unwrap();
    l.scene.filter = Filter::Box;
    l
}

/// Channel-averaged block means of each replica: `[replica][block]`.
fn blocks(r: &Iterations) -> Vec<Vec<f64>> {
    let nb = RES / BLOCK;
    r.iter()
        .map(|img| {
            let mut b = vec![0.0f64; (nb * nb) as usize];
            for (p, v) in img.iter().enumerate() {
                let (x, y) = (p as u32 % RES / BLOCK, p as u32 / RES / BLOCK);
                b[(y * nb + x) as usize] += (v[0] + v[1] + v[2]) as f64 / 3.0 / (BLOCK * BLOCK) as f64;
            }
            b
        })
        .collect()
}

/// Mean and variance of the mean per block.
fn block_moments(r: &Iterations) -> Vec<(f64, f64)> {
    let b = blocks(r);
    let n = b.len() as f64;
    (0..b[0].len())
        .map(|k| {
            let m = b.iter().map(|x| x[k]).sum::<f64>() / n;
            (m, b.iter().map(|x| (x[k] - m).powi(2)).sum::<f64>() / ((n - 1.0) * n))
        })
        .collect()
}

/// Per block: z of `a` against `b` with a relative bias allowance `tol` (the kernels' reach
/// out of their medium at every boundary, first order in r), and the relative error.
fn block_z(a: &Iterations, b: &Iterations, tol: f64) -> Vec<(f64, f64)> {
    block_moments(a)
        .iter()
        .zip(block_moments(b))
        .map(|(&(ma, va), (mb, vb))| {
            let d = ((ma - mb).abs() - tol * mb.abs()).max(0.0);
            (d / (va + vb).max(1e-30).sqrt(), (ma - mb) / mb.abs().max(1e-12))
        })
        .collect()
}

fn print(what: &str, z: &[(f64, f64)]) -> (f64, f64) {
    let nb = (RES / BLOCK) as usize;
    eprintln!("{what}: relative error per block (z beyond the allowance)");
    for row in z.chunks(nb) {
        let line: Vec<String> = row.iter().map(|(z, e)| format!("{:+6.1} % ({z:4.1})", 100.0 * e)).collect();
        eprintln!("  {}", line.join("  "));
    }
    let zmax = z.iter().map(|x| x.0).fold(0.0, f64::max);
    let emax = z.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
    (zmax, emax)
}

/// A photonmapper image per photon-map seed (`spp` camera samples a pixel).
fn photonmapper(l: &common::Loaded, settings: &IntegratorSettings, replicas: u64, spp: u32) -> Iterations {
    (0..replicas)
        .map(|seed| {
            let integrator = caustic::job::registry::pixel_integrator(&l.scene, settings, 100 + seed).unwrap();
            (0..RES * RES)
                .into_par_iter()
                .map(|px| {
                    let mut sum = [0.0f32; 3];
                    for s in 0..spp {
                        let mut sampler = Sampler::new(seed ^ 0x5eed, 1, px, s);
                        let pos = Vec2::new((px % RES) as f32, (px / RES) as f32) + sampler.next_2d();
                        let ray = l.scene.camera.generate_ray(pos, Vec2::splat(0.5));
                        let c = integrator.li(&l.scene, &ray, &mut sampler);
                        assert!(c.is_valid(), "{c:?}");
                        for (a, v) in sum.iter_mut().zip(c.to_array()) {
                            *a += v / spp as f32;
                        }
                    }
                    sum
                })
                .collect()
        })
        .collect()
}

fn pm(estimate: VolumeEstimate, tags: bool) -> IntegratorSettings {
    IntegratorSettings::PhotonMap(PhotonMapSettings {
        volume_photons: 100_000,
        volume_lookup_size: 32,
        volume_lookup_radius: 0.05,
        volume_estimate: estimate,
        volume_medium_tags: tags,
        global_photons: 0,
        caustic_photons: 0,
        ..Default::default()
    })
}

/// Per block: the paired difference untagged − tagged (the same photon maps and camera
/// samples; replicas as samples) relative to the tagged value, and its z.
fn paired(untagged: &Iterations, tagged: &Iterations) -> Vec<(f64, f64)> {
    let (u, t) = (blocks(untagged), blocks(tagged));
    let n = u.len() as f64;
    (0..u[0].len())
        .map(|k| {
            let d: Vec<f64> = u.iter().zip(&t).map(|(a, b)| a[k] - b[k]).collect();
            let m = d.iter().sum::<f64>() / n;
            let se = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / ((n - 1.0) * n)).sqrt();
            let mt = t.iter().map(|x| x[k]).sum::<f64>() / n;
            (m / se.max(1e-30), m / mt.abs().max(1e-12))
        })
        .collect()
}

/// Slow (≈ 75 s on 2 cores): `cargo test --release -p caustic --test volume_medium_tags --
/// --ignored`. Measured (2026-12-21, 8 photon maps of 100 000 photons, k = 32): tagged, every
/// block within 3 % + 4.5 σ of volpath (largest z beyond that 2.4, ray marching; BRE 0.6);
/// untagged, the four blocks over the sphere shift by +6 to +11 % (ray marching; paired z
/// 11–16) and +3 to +5 % (BRE; paired z 13–26), the lower two +10 % (z 3.5 beyond the 3 %
/// allowance against volpath) and +5 % (z 1.4). The camera sees the dense medium's back-scatter
/// (g = 0.9: its phase function there is ≈ 1/30 of the fog's isotropic one), where photons
/// leaking into the fog count many times over.
#[test]
#[ignore]
fn photonmapper_gathers_the_query_medium_only() {
    let l = scene();
    let volpath = common::render_path(&l.scene, &l.job.integrator, 16384, 7);
    let (reps, tol) = (8, 0.03);
    let mut out = Vec::new();
    for estimate in [VolumeEstimate::RayMarch, VolumeEstimate::Bre] {
        let spp = if estimate == VolumeEstimate::RayMarch { 16 } else { 64 };
        let tagged = photonmapper(&l, &pm(estimate, true), reps, spp);
        let (z, e) = print(&format!("{} tagged", estimate.name()), &block_z(&tagged, &volpath, tol));
        let untagged = photonmapper(&l, &pm(estimate, false), reps, spp);
        let (zu, eu) = print(&format!("{} untagged", estimate.name()), &block_z(&untagged, &volpath, tol));
        let (zp, ep) = print(&format!("{} untagged − tagged (paired z)", estimate.name()), &paired(&untagged, &tagged));
        out.push((estimate, z, e, zu, eu, zp, ep));
    }
    for (estimate, z, e, zu, eu, zp, ep) in out {
        let name = estimate.name();
        assert!(z < 4.5, "{name}: tagged, a block off by z = {z:.1} (error up to {:.1} %)", 100.0 * e);
        assert!(zp > 6.0 && ep > 0.04, "{name}: untagged − tagged {:.1} % (z {zp:.1})", 100.0 * ep);
        eprintln!("{name}: untagged against volpath: z {zu:.1} beyond the allowance, error up to {:.1} %", 100.0 * eu);
    }
}

/// Iterations of a progressive pppm render: each pass's image.
fn pppm(l: &common::Loaded, radius: f32, passes: u32) -> Iterations {
    let settings = ProgressiveSettings {
        photons_per_pass: 20_000,
        initial_radius: radius,
        alpha: 1.0,
        eye_samples: 4,
        ..ProgressiveSettings::new(ProgressiveMethod::Pppm)
    };
    let mut r = ProgressiveRenderer::new(&l.scene, settings, 5);
    let mut prev = vec![[0.0f64; 3]; (RES * RES) as usize];
    (1..=passes)
        .map(|i| {
            r.run_pass(None).unwrap();
            r.image()
                .iter()
                .zip(prev.iter_mut())
                .map(|(c, p)| {
                    let total = [c.r as f64 * i as f64, c.g as f64 * i as f64, c.b as f64 * i as f64];
                    let v = [(total[0] - p[0]) as f32, (total[1] - p[1]) as f32, (total[2] - p[2]) as f32];
                    *p = total;
                    v
                })
                .collect()
        })
        .collect()
}

fn ppb(l: &common::Loaded, radius: f32, passes: u32) -> Iterations {
    let s = PpbSettings { photons_per_pass: 4000, beam_radius: radius, alpha: 1.0, ..PpbSettings::default() };
    common::render_ppb(&l.scene, &s, passes, 3)
}

#[test]
fn pppm_and_ppb_agree_with_volpath_across_media() {
    let l = scene();
    let volpath = common::render_path(&l.scene, &l.job.integrator, 16384, 7);
    let (z, e) = print("pppm r = 0.05", &block_z(&pppm(&l, 0.05, 48), &volpath, 0.04));
    assert!(z < 4.5, "pppm: a block off by z = {z:.1} (error up to {:.1} %)", 100.0 * e);
    let (z, e) = print("ppb r = 0.02", &block_z(&ppb(&l, 0.02, 128), &volpath, 0.04));
    assert!(z < 4.5, "ppb: a block off by z = {z:.1} (error up to {:.1} %)", 100.0 * e);
}
