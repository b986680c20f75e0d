//! Mitsuba 3's samplers (`stratified`, `multijitter`, `orthogonal`, `ldsampler`): the strata
//! each pattern promises, in every dimension (the dimensions are padded, each with its own
//! shuffle); uniform marginals across pixels (chi-square); lower error than independent
//! sampling on a smooth integrand; and a path tracer drawing from each pattern that agrees
//! with the independent one (per-pixel z-test over independent blocks).

mod common;

use caustic::math::chi2::{chi2_survival, pearson, sidak_alpha};
use caustic::math::{SamplePattern, Sampler, SamplerKind, SamplerSpec};
use glam::Vec2;
use rayon::prelude::*;

const PATTERNED: [SamplerKind; 5] = [
    SamplerKind::Stratified,
    SamplerKind::Multijitter,
    SamplerKind::Orthogonal,
    SamplerKind::LowDiscrepancy,
    SamplerKind::Sobol,
];

fn pattern(kind: SamplerKind, spp: u32) -> SamplePattern {
    SamplerSpec { kind, jitter: true }.pattern(spp)
}

/// The n samples of one pixel: `dims` 1D draws, then 2D draws of the same count.
fn draws(p: &SamplePattern, pixel: u32, block: u32, dims: usize) -> Vec<(Vec<f32>, Vec<Vec2>)> {
    (0..p.count)
        .map(|i| {
            let mut s = Sampler::for_pixel(p, 9, pixel, block * p.count + i);
            let a: Vec<f32> = (0..dims).map(|_| s.next_1d()).collect();
            let b: Vec<Vec2> = (0..dims).map(|_| s.next_2d()).collect();
            (a, b)
        })
        .collect()
}

fn one_per_cell(points: impl Iterator<Item = (usize, usize)>, nx: usize, ny: usize) -> bool {
    let mut cells = vec![0u32; nx * ny];
    for (x, y) in points {
        if x >= nx || y >= ny {
            return false;
        }
        cells[y * nx + x] += 1;
    }
    cells.iter().all(|&c| c == 1)
}

#[test]
fn every_dimension_is_stratified_into_n() {
    for kind in PATTERNED {
        for spp in [16u32, 25, 64] {
            let p = pattern(kind, spp);
            let n = p.count as usize;
            for (pixel, block) in [(0u32, 0u32), (517, 3)] {
                let d = draws(&p, pixel, block, 12);
                for dim in 0..12 {
                    let ok = one_per_cell(d.iter().map(|(a, _)| ((a[dim] * n as f32) as usize, 0)), n, 1);
                    assert!(ok, "{kind:?} n {n}: 1D dimension {dim} is not stratified into {n}");
                    // A 2D draw's axes: stratified into n (Latin hypercube), except the plain
                    // stratified sampler's m × m grid, whose axes hold m strata of m each.
                    let (k, per) = if kind == SamplerKind::Stratified { (p.res_x as usize, p.res_x) } else { (n, 1) };
                    for axis in 0..2 {
                        let mut cells = vec![0u32; k];
                        for (_, b) in &d {
                            cells[((b[dim][axis] * k as f32) as usize).min(k - 1)] += 1;
                        }
                        let ok = cells.iter().all(|&c| c == per);
                        assert!(ok, "{kind:?} n {n}: 2D dimension {dim}, axis {axis} is not stratified into {k}");
                    }
                }
            }
        }
    }
}

#[test]
fn two_dimensional_strata_hold_in_every_dimension() {
    for spp in [16u32, 64] {
        // Stratified: one sample per cell of the m × m grid.
        let p = pattern(SamplerKind::Stratified, spp);
        let m = p.res_x as usize;
        let d = draws(&p, 3, 1, 6);
        for dim in 0..6 {
            let cells = d.iter().map(|(_, b)| ((b[dim].x * m as f32) as usize, (b[dim].y * m as f32) as usize));
            assert!(one_per_cell(cells, m, m), "stratified n {spp}, 2D dimension {dim}");
        }
        // Multijitter: one per cell of the x × y grid.
        let p = pattern(SamplerKind::Multijitter, spp);
        let (rx, ry) = (p.res_x as usize, p.res_y as usize);
        let d = draws(&p, 3, 1, 6);
        for dim in 0..6 {
            let cells = d.iter().map(|(_, b)| ((b[dim].x * rx as f32) as usize, (b[dim].y * ry as f32) as usize));
            assert!(one_per_cell(cells, rx, ry), "multijitter n {spp}, 2D dimension {dim}");
        }
        // ldsampler and sobol: (0, 2)-nets, every elementary interval of volume 1/n holds one
        // sample (sobol's Owen scrambling keeps the net).
        for kind in [SamplerKind::LowDiscrepancy, SamplerKind::Sobol] {
            let p = pattern(kind, spp);
            let n = p.count as usize;
            let bits = n.trailing_zeros();
            let d = draws(&p, 3, 1, 6);
            for dim in 0..6 {
                for bx in 0..=bits {
                    let (nx, ny) = (1usize << bx, 1usize << (bits - bx));
                    let cells =
                        d.iter().map(|(_, b)| ((b[dim].x * nx as f32) as usize, (b[dim].y * ny as f32) as usize));
                    assert!(one_per_cell(cells, nx, ny), "{kind:?} n {n}, dimension {dim}, {nx}x{ny} intervals");
                }
            }
        }
    }
    // Orthogonal arrays of strength 2: any two of the first p + 1 dimensions fill the p × p grid.
    for spp in [25u32, 49] {
        let p = pattern(SamplerKind::Orthogonal, spp);
        let m = p.res_x as usize;
        let d = draws(&p, 11, 0, m + 1);
        for j in 0..=m {
            for k in j + 1..=m {
                let cells = d.iter().map(|(a, _)| ((a[j] * m as f32) as usize, (a[k] * m as f32) as usize));
                assert!(one_per_cell(cells, m, m), "orthogonal p {m}: dimensions {j} and {k}");
            }
        }
    }
}

/// Pearson's correlation coefficient of pairs.
fn correlation(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    let (mx, my) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in pairs {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    sxy / (sxx * syy).sqrt()
}

/// The offsets of a sample inside its strata (x·n mod 1) must be independent from one
/// dimension to another. Mitsuba 3's ldsampler XOR-scrambles every dimension of a pixel with
/// the same word, so those offsets are equal in all dimensions (correlation 1), and a product
/// of per-bounce factors gets a variance orders of magnitude above independent sampling.
#[test]
fn offsets_inside_strata_are_uncorrelated_across_dimensions() {
    for kind in PATTERNED {
        let p = pattern(kind, 16);
        let n = p.count as f64;
        let frac = |v: f32| (v as f64 * n).fract();
        let (mut one, mut two) = (Vec::new(), Vec::new());
        for pixel in 0..2000 {
            for (a, b) in draws(&p, pixel, 0, 4) {
                one.push((frac(a[0]), frac(a[3])));
                two.push((frac(b[1].x), frac(b[2].x)));
                two.push((frac(b[1].y), frac(b[3].y)));
            }
        }
        // 32 000 pairs: the standard error of r is about 0.006.
        for (what, pairs) in [("1D", &one), ("2D", &two)] {
            let r = correlation(pairs);
            assert!(r.abs() < 0.05, "{kind:?}: {what} offsets inside strata correlate across dimensions, r = {r}");
        }
    }
}

#[test]
fn marginals_are_uniform_across_pixels() {
    // Sample 5 of 16 384 pixels in 1D dimensions 0, 3 and 9 (64 bins) and 2D dimension 4
    // (8 × 8 bins). Without jitter, values sit at the 16 stratum centres: checked at that scale.
    let pixels = 16_384u32;
    let cases = PATTERNED.len() * 5 + 2 * 3;
    let alpha = sidak_alpha(0.01, cases);
    let check = |hist: &[f64], what: String| {
        let expected = vec![pixels as f64 / hist.len() as f64; hist.len()];
        let (x, dof, _) = pearson(hist, &expected, 5.0);
        let pv = chi2_survival(x, dof as f64);
        assert!(pv > alpha, "{what}: chi2 {x:.1} dof {dof} p {pv:.2e}");
    };
    for kind in PATTERNED {
        let p = pattern(kind, 16);
        for dim in [0usize, 3, 9] {
            let mut hist = vec![0f64; 64];
            for pixel in 0..pixels {
                let mut s = Sampler::for_pixel(&p, 4, pixel, 5);
                for _ in 0..dim {
                    s.next_1d();
                }
                let v = s.next_1d();
                assert!((0.0..1.0).contains(&v), "{kind:?}: {v} outside [0, 1)");
                hist[(v * 64.0) as usize] += 1.0;
            }
            check(&hist, format!("{kind:?} 1D dimension {dim}"));
        }
        // Two 1D dimensions of one sample are independent: their joint histogram is flat.
        let mut hist = vec![0f64; 64];
        for pixel in 0..pixels {
            let mut s = Sampler::for_pixel(&p, 4, pixel, 5);
            s.next_1d();
            let (u, v) = (s.next_1d(), s.next_1d());
            hist[(u * 8.0) as usize + 8 * (v * 8.0) as usize] += 1.0;
        }
        check(&hist, format!("{kind:?} 1D dimensions 1 and 2 jointly"));
        let mut hist = vec![0f64; 64];
        for pixel in 0..pixels {
            let mut s = Sampler::for_pixel(&p, 4, pixel, 5);
            for _ in 0..4 {
                s.next_2d();
            }
            let q = s.next_2d();
            assert!((0.0..1.0).contains(&q.x) && (0.0..1.0).contains(&q.y), "{kind:?}: {q} outside [0, 1)²");
            hist[(q.x * 8.0) as usize + 8 * (q.y * 8.0) as usize] += 1.0;
        }
        check(&hist, format!("{kind:?} 2D dimension 4"));
    }
    for kind in [SamplerKind::Stratified, SamplerKind::Multijitter] {
        let p = SamplerSpec { kind, jitter: false }.pattern(16);
        for dim in [0usize, 3, 9] {
            let mut hist = vec![0f64; 16];
            for pixel in 0..pixels {
                let mut s = Sampler::for_pixel(&p, 4, pixel, 5);
                for _ in 0..dim {
                    s.next_1d();
                }
                let v = s.next_1d();
                let k = v * 16.0;
                assert!((k.fract() - 0.5).abs() < 1e-3, "{kind:?} without jitter: {v} is not a stratum centre");
                hist[k as usize] += 1.0;
            }
            check(&hist, format!("{kind:?} (no jitter) dimension {dim}"));
        }
    }
}

#[test]
fn patterns_lower_the_error_of_a_smooth_integral() {
    // ∫∫ sin(2x)(1 + y²) over [0,1]² = (1 − cos 2)/2 · 4/3, with 64 samples per pixel in 2D
    // dimension 3, over 2 000 pixels: squared error relative to independent sampling's.
    let f = |q: Vec2| (q.x * 2.0).sin() * (1.0 + q.y * q.y);
    let exact = ((1.0 - 2f64.cos()) / 2.0) * (4.0 / 3.0);
    let mse = |p: &SamplePattern| -> f64 {
        (0..2000u32)
            .into_par_iter()
            .map(|pixel| {
                let mut sum = 0.0f64;
                for i in 0..64 {
                    let mut s = Sampler::for_pixel(p, 1, pixel, i);
                    for _ in 0..3 {
                        s.next_2d();
                    }
                    sum += f(s.next_2d()) as f64;
                }
                (sum / 64.0 - exact).powi(2)
            })
            .sum::<f64>()
            / 2000.0
    };
    let independent = mse(&SamplePattern::INDEPENDENT);
    for kind in PATTERNED {
        // Orthogonal needs a prime squared: 64 rounds to 121, so compare at the first 64 of
        // its 121 (a partial block still beats independent, by less).
        let p = pattern(kind, 64);
        let ratio = mse(&p) / independent;
        let bound = if kind == SamplerKind::Orthogonal { 0.5 } else { 0.05 };
        assert!(ratio < bound, "{kind:?}: squared error {ratio:.4} of independent sampling's (bound {bound})");
    }
}

#[test]
fn path_tracer_on_each_pattern_agrees_with_independent_sampling() {
    let l = common::load(&common::repo().join("scenes/cornell_glossy.xml"), &[("res", "16".into())]);
    let scene = &l.scene;
    let settings = &l.job.integrator;
    let independent = common::render_path(scene, settings, 256, 1);
    for kind in PATTERNED {
        let p = pattern(kind, 16);
        let n = p.count;
        // The mean of each block of n samples is one independent estimate of the pixel.
        let blocks = 256 / n;
        let integrator = caustic::job::registry::pixel_integrator(scene, settings, 1).unwrap();
        let (w, h) = (scene.camera.width, scene.camera.height);
        let iterations: Vec<Vec<[f32; 3]>> = (0..blocks)
            .map(|b| {
                (0..w * h)
                    .into_par_iter()
                    .map(|pixel| {
                        let (x, y) = (pixel % w, pixel / w);
                        let mut acc = [0f32; 3];
                        for i in 0..n {
                            let mut sampler = Sampler::for_pixel(&p, 2, pixel, b * n + i);
                            let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                            let lens = sampler.next_2d();
                            let ray = scene.camera.generate_ray(pos, lens);
                            let li = integrator.li(scene, &ray, &mut sampler);
                            if li.is_valid() {
                                for (a, v) in acc.iter_mut().zip(li.to_array()) {
                                    *a += v / n as f32;
                                }
                            }
                        }
                        acc
                    })
                    .collect()
            })
            .collect();
        // Compare block means with independent blocks of the same size.
        let grouped: Vec<Vec<[f32; 3]>> = independent
            .chunks(n as usize)
            .filter(|c| c.len() == n as usize)
            .map(|c| {
                (0..c[0].len())
                    .map(|px| {
                        let mut a = [0f32; 3];
                        for img in c {
                            for ch in 0..3 {
                                a[ch] += img[px][ch] / n as f32;
                            }
                        }
                        a
                    })
                    .collect()
            })
            .collect();
        let z = common::z_test(&iterations, &grouped);
        assert!(
            z.pass_fraction > 0.99 && z.image_z.abs() < 4.0,
            "{kind:?}: pass {:.4}, image means {:?} (z {:.2}), worst pixel {:?}",
            z.pass_fraction,
            z.means,
            z.image_z,
            z.worst
        );
    }
}
