//! Chi-square goodness-of-fit tests for every warp in `math/warp.rs` and for the piecewise
//! constant distributions, plus tests showing that the harness rejects wrong pdfs.
//!
//! Family-wise significance 1 % over the passing tests of this file (Šidák correction); each
//! test draws 10⁵–2·10⁵ samples with a fixed seed, so results are reproducible.

use caustic::math::chi2::{chi2_plane, chi2_sphere, pearson, sidak_alpha, ChiSquareResult};
use caustic::math::{warp, Distribution1D, Distribution2D, Sampler};
use glam::Vec2;

/// Number of chi-square tests in this file that must pass.
const PASSING_TESTS: usize = 15;
const SAMPLES: usize = 100_000;

fn alpha() -> f64 {
    sidak_alpha(0.01, PASSING_TESTS)
}

fn assert_passes(name: &str, r: &ChiSquareResult) {
    assert!(r.passes(alpha()), "{name}: rejected at alpha {:.2e}: {r:?}", alpha());
}

fn assert_fails(name: &str, r: &ChiSquareResult) {
    assert!(!r.passes(alpha()), "{name}: a wrong pdf was accepted: {r:?}");
}

/// Theta bins such that about 20 equal-area bins cover z ∈ [cos_max, 1] and the cone's edge
/// is a bin edge (pdf midpoints never straddle it).
fn cone_theta_bins(cos_max: f32) -> usize {
    for inside in 20..40 {
        let t = 2.0 * inside as f64 / (1.0 - cos_max as f64);
        if (t - t.round()).abs() < 1e-9 {
            return t.round() as usize;
        }
    }
    panic!("cos_max {cos_max} does not fall on a bin edge");
}

fn cone(cos_max: f32, seed: u64) -> ChiSquareResult {
    chi2_sphere(
        cone_theta_bins(cos_max),
        40,
        SAMPLES,
        seed,
        |s| Some(warp::square_to_uniform_cone(s.next_2d(), cos_max)),
        |w| warp::uniform_cone_pdf(w, cos_max) as f64,
    )
}

#[test]
fn concentric_disk_is_uniform() {
    // The harness integrates the pdf by a 6×6 midpoint rule per bin. With 48 bins every bin the
    // rim crosses holds a midpoint inside the disk (checked offline; with 40 some do not), and
    // the quadrature error at the rim stays well below the statistic's spread.
    let r = chi2_plane(
        Vec2::splat(-1.0),
        Vec2::splat(1.0),
        48,
        SAMPLES,
        1,
        |s| Some(warp::square_to_uniform_disk_concentric(s.next_2d())),
        |p| if p.length_squared() <= 1.0 { warp::uniform_disk_pdf() as f64 } else { 0.0 },
    );
    assert_passes("concentric disk", &r);
}

#[test]
fn cosine_hemisphere() {
    let r = chi2_sphere(
        20,
        40,
        SAMPLES,
        2,
        |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
        |w| warp::cosine_hemisphere_pdf(w) as f64,
    );
    assert_passes("cosine hemisphere", &r);
}

#[test]
fn uniform_sphere() {
    let r = chi2_sphere(
        20,
        40,
        SAMPLES,
        3,
        |s| Some(warp::square_to_uniform_sphere(s.next_2d())),
        |_| warp::uniform_sphere_pdf() as f64,
    );
    assert_passes("uniform sphere", &r);
}

#[test]
fn uniform_hemisphere() {
    let r = chi2_sphere(
        20,
        40,
        SAMPLES,
        4,
        |s| Some(warp::square_to_uniform_hemisphere(s.next_2d())),
        |w| warp::uniform_hemisphere_pdf(w) as f64,
    );
    assert_passes("uniform hemisphere", &r);
}

#[test]
fn uniform_cone_for_narrow_to_wide_apertures() {
    // Binary fractions: exact in f32, so the sampled z never falls below the bin edge.
    for (i, cos_max) in [0.968_75f32, 0.875, 0.5, 0.0, -0.5].into_iter().enumerate() {
        assert_passes(&format!("cone cos_max {cos_max}"), &cone(cos_max, 10 + i as u64));
    }
}

#[test]
fn uniform_triangle_barycentrics() {
    // The domain is a little wider than the unit square so that no pdf midpoint falls
    // exactly on the hypotenuse b1 + b2 = 1 (which would count a half-covered cell as full);
    // 48 bins keep the midpoint rule's error along the hypotenuse small (see the disk test).
    let r = chi2_plane(
        Vec2::ZERO,
        Vec2::new(1.01, 1.0),
        48,
        SAMPLES,
        5,
        |s| Some(warp::square_to_uniform_triangle(s.next_2d())),
        |b| if b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 { 2.0 } else { 0.0 },
    );
    assert_passes("uniform triangle", &r);
}

const WEIGHTS_1D: [f32; 10] = [1.0, 0.0, 3.0, 0.5, 2.0, 0.0, 0.0, 4.0, 1.0, 0.25];

#[test]
fn distribution_1d_continuous() {
    let d = Distribution1D::new(&WEIGHTS_1D);
    let mut worst = 0.0f32;
    // Second coordinate uniform: a 2D test of a 1D density; bins are aligned with the steps.
    let r = chi2_plane(
        Vec2::ZERO,
        Vec2::ONE,
        20,
        SAMPLES,
        6,
        |s| {
            let (x, pdf, _) = d.sample_continuous(s.next_1d());
            worst = worst.max((pdf - d.pdf_continuous(x)).abs());
            Some(Vec2::new(x, s.next_1d()))
        },
        |p| d.pdf_continuous(p.x) as f64,
    );
    assert_passes("distribution 1D continuous", &r);
    assert!(worst < 1e-6, "returned pdf differs from pdf_continuous by {worst}");
}

#[test]
fn distribution_1d_discrete_and_remapped_sample() {
    let d = Distribution1D::new(&WEIGHTS_1D);
    let total: f32 = WEIGHTS_1D.iter().sum();
    let mut rng = Sampler::new(7, 0, 0, 0);
    let mut observed = vec![0.0f64; WEIGHTS_1D.len()];
    for _ in 0..SAMPLES {
        let (i, p, _) = d.sample_discrete(rng.next_1d());
        assert!((p - WEIGHTS_1D[i] / total).abs() < 1e-6);
        observed[i] += 1.0;
    }
    let expected: Vec<f64> = WEIGHTS_1D.iter().map(|&w| (w / total) as f64 * SAMPLES as f64).collect();
    let (stat, dof, p_value) = pearson(&observed, &expected, 5.0);
    assert!(p_value >= alpha(), "discrete: statistic {stat} dof {dof} p {p_value}");
    // The remapped u must be uniform on [0,1) and independent of the chosen index.
    let r = chi2_plane(
        Vec2::ZERO,
        Vec2::ONE,
        20,
        SAMPLES,
        8,
        |s| {
            let (i, _, ur) = d.sample_discrete(s.next_1d());
            Some(Vec2::new(ur, (d.sample_discrete(0.0).0 == i) as u8 as f32 * 0.5 + 0.25 * s.next_1d()))
        },
        |p| {
            let first = WEIGHTS_1D[0] as f64 / total as f64;
            if p.y < 0.25 {
                4.0 * (1.0 - first)
            } else if (0.5..0.75).contains(&p.y) {
                4.0 * first
            } else {
                0.0
            }
        },
    );
    assert_passes("distribution 1D remapped u", &r);
}

#[test]
fn distribution_2d() {
    let (w, h) = (8, 6);
    let weights: Vec<f32> = (0..w * h).map(|i| if i % 7 == 3 { 0.0 } else { 1.0 + ((i * 37) % 11) as f32 }).collect();
    let d = Distribution2D::new(&weights, w, h);
    let mut worst = 0.0f32;
    let r = chi2_plane(
        Vec2::ZERO,
        Vec2::ONE,
        24,
        SAMPLES,
        9,
        |s| {
            let (p, pdf) = d.sample(s.next_2d());
            worst = worst.max((pdf - d.pdf(p)).abs() / pdf);
            Some(p)
        },
        |p| d.pdf(p) as f64,
    );
    assert_passes("distribution 2D", &r);
    assert!(worst < 1e-5, "returned pdf differs from pdf() by {worst}");
}

/// With many bins, `(i + du) / n` rounds up into the next bin for du close to 1; a sample
/// must stay inside the bin whose pdf it reports (zero-weight neighbours make this visible).
#[test]
fn distribution_samples_stay_in_their_bin() {
    let weights: Vec<f32> = (0..4096).map(|i| if i % 2 == 0 { 1.0 } else { 0.0 }).collect();
    let d = Distribution1D::new(&weights);
    let mut rng = Sampler::new(11, 0, 0, 0);
    for _ in 0..200_000 {
        let (x, pdf, i) = d.sample_continuous(rng.next_1d());
        assert!(i % 2 == 0 && pdf > 0.0);
        assert_eq!(d.pdf_continuous(x), pdf, "x = {x} escaped bin {i}");
    }
}

#[test]
fn harness_rejects_wrong_pdfs() {
    let cos_max = 0.5f32;
    let sample = |s: &mut Sampler| Some(warp::square_to_uniform_cone(s.next_2d(), cos_max));
    let bins = cone_theta_bins(cos_max);
    // Claimed cone narrower than the sampled one: samples where the pdf is zero.
    let narrow = chi2_sphere(bins, 40, SAMPLES, 20, sample, |w| warp::uniform_cone_pdf(w, 0.6) as f64);
    assert_fails("cone pdf for cos_max 0.6", &narrow);
    // Claimed cone wider: integrates to one, but its shape is wrong.
    let wide = chi2_sphere(bins, 40, SAMPLES, 21, sample, |w| warp::uniform_cone_pdf(w, 0.4) as f64);
    assert_fails("cone pdf for cos_max 0.4", &wide);
    // Right shape, wrong normalisation: caught by the integral check.
    let scaled = chi2_sphere(bins, 40, SAMPLES, 22, sample, |w| 1.1 * warp::uniform_cone_pdf(w, cos_max) as f64);
    assert_fails("cone pdf × 1.1", &scaled);
    // A normalised pdf with a slightly wrong shape (cos^1.2 instead of cos) is caught by the
    // statistic alone.
    let shape = chi2_sphere(
        20,
        40,
        SAMPLES,
        23,
        |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
        |w| if w.z > 0.0 { (2.2 / (2.0 * std::f64::consts::PI)) * (w.z as f64).powf(1.2) } else { 0.0 },
    );
    assert!((shape.pdf_integral - 1.0).abs() < 0.01, "{shape:?}");
    assert_fails("cosine^1.2 pdf", &shape);
    // The passing configuration of the same sampler, for contrast.
    let right = chi2_sphere(bins, 40, SAMPLES, 24, sample, |w| warp::uniform_cone_pdf(w, cos_max) as f64);
    assert_passes("cone pdf for the right cos_max", &right);
}
