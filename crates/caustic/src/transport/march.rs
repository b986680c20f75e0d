//! Ray marching along a medium segment (Jensen & Christensen 1998, §4.2): single scattering by
//! a light sample at jittered steps, weighted by the transmittance up to each step, plus what
//! the caller adds at each point (the volume photon map's estimate). Shared by `photonmapper`'s
//! volume estimate (`integrator::photon_map::volume`) and the progressive point estimate in
//! media (`progressive::volume`). Also single scattering by one equiangular distance sample
//! (Kulla & Fajardo 2012) for `ppb`, whose passes are many and cheap.

use super::nee::sample_light;
use super::{next_event_in, LightStrategy, NeeOrigin};
use crate::light::Receiver;
use crate::math::{Color, Sampler};
use crate::medium::{Medium, MediumKind};
use crate::scene::Scene;
use glam::Vec3;

/// Most ray-marching steps on one segment.
pub const MAX_STEPS: u32 = 1 << 14;

/// σ_s at `p`.
#[inline]
fn sigma_s(medium: &Medium, p: Vec3) -> Color {
    match &medium.kind {
        MediumKind::Homogeneous(h) => h.sigma_s,
        MediumKind::Heterogeneous(h) => h.sigma_s(p),
    }
}

/// Where the ray `o + t d` leaves the scene's bounding sphere (0 outside it): the end of a
/// medium segment that escapes.
pub fn exit_distance(scene: &Scene, o: Vec3, d: Vec3) -> f32 {
    let oc = o - scene.center;
    let b = oc.dot(d);
    let c = oc.length_squared() - scene.radius * scene.radius;
    let disc = b * b - c;
    if disc <= 0.0 {
        return 0.0;
    }
    (-b + disc.sqrt()).max(0.0)
}

/// Ray marching along `o + t d`, t ∈ [0, t_end), in medium `m` (module documentation):
/// n = ⌈t_end / `step`⌉ steps (at most [`MAX_STEPS`]) with one jittered offset, at each point
/// x_i the single scattering σ_s L_ss by a light sample (with `nee`) plus `at(x_i)`, weighted
/// by T(0, t_i) (the product of the steps' transmittances) and the step length. An unbiased
/// (stratified) estimate of ∫ T(0, t) [σ_s L_ss + at](x_t) dt when `at` is a point function.
#[allow(clippy::too_many_arguments)]
pub fn march(
    scene: &Scene,
    m: u32,
    o: Vec3,
    d: Vec3,
    t_end: f32,
    step: f32,
    nee: bool,
    sampler: &mut Sampler,
    mut at: impl FnMut(Vec3) -> Color,
) -> Color {
    let medium = &scene.media[m as usize];
    let wi = -d;
    let mut sum = Color::BLACK;
    let n = ((t_end / step).ceil() as u32).clamp(1, MAX_STEPS);
    let dt = t_end / n as f32;
    let u = sampler.next_1d();
    let mut tr = Color::WHITE;
    let mut t_prev = 0.0f32;
    for i in 0..n {
        let t = (i as f32 + u) * dt;
        tr *= medium.transmittance(o + d * t_prev, d, t - t_prev, sampler);
        t_prev = t;
        if tr.is_black() {
            break;
        }
        let x = o + d * t;
        let mut lx = Color::BLACK;
        if nee {
            let ss = next_event_in(scene, NeeOrigin::Medium(x), Some(m), LightStrategy::Native, sampler, |ls| {
                ls.radiance * (medium.phase.eval(wi, ls.wi) / ls.pdf())
            });
            lx += sigma_s(medium, x) * ss;
        }
        lx += at(x);
        sum += tr * lx * dt;
    }
    sum
}

/// A distance on [0, `t_end`) along `o + t d` with density ∝ 1/|x_t − y|² (equiangular
/// sampling towards `y`, Kulla & Fajardo 2012, eq. 5–6) and its density; `None` when `y` lies
/// on the line (within 10⁻⁶ · `t_end`), where the density degenerates.
#[inline]
pub fn sample_equiangular(o: Vec3, d: Vec3, t_end: f32, y: Vec3, u: f32) -> Option<(f32, f32)> {
    let delta = (y - o).dot(d);
    let dist = (y - o - d * delta).length();
    if !(dist > 1e-6 * t_end) || !(t_end > 0.0) {
        return None;
    }
    let theta_a = (-delta / dist).atan();
    let theta_b = ((t_end - delta) / dist).atan();
    let span = theta_b - theta_a;
    if !(span > 0.0) {
        return None;
    }
    let t = (delta + dist * (theta_a + u * span).tan()).clamp(0.0, t_end);
    let x = t - delta;
    let pdf = dist / (span * (dist * dist + x * x));
    (pdf > 0.0 && pdf.is_finite()).then_some((t, pdf))
}

/// Single scattering along `o + t d`, t ∈ [0, t_end), in medium `m`: one unbiased sample of
/// ∫ T(0, t) σ_s(x_t) L_ss(x_t, −d) dt. The distance is drawn equiangularly towards a point
/// sampled on a light from the segment's midpoint (uniform on the segment when that light is
/// at infinity or the point lies on the line); at x_t next-event estimation samples a light
/// afresh (the first point only shapes the distance density, which is positive on the whole
/// segment, so the estimate stays unbiased).
pub fn single_scatter(scene: &Scene, m: u32, o: Vec3, d: Vec3, t_end: f32, sampler: &mut Sampler) -> Color {
    if !(t_end > 0.0) || !t_end.is_finite() {
        return Color::BLACK;
    }
    let medium = &scene.media[m as usize];
    let u_light = sampler.next_1d();
    let u = sampler.next_2d();
    let u_t = sampler.next_1d();
    let mid = o + d * (0.5 * t_end);
    let towards = scene
        .light_sampler
        .sample_at(&Receiver::point(mid), u_light)
        .and_then(|(light, pmf, _)| sample_light(scene, light, pmf, mid, LightStrategy::Native, u))
        .filter(|s| s.is_finite)
        .and_then(|s| sample_equiangular(o, d, t_end, s.p, u_t));
    let (t, pdf_t) = towards.unwrap_or((u_t * t_end, 1.0 / t_end));
    let x = o + d * t;
    let wi = -d;
    let ss = next_event_in(scene, NeeOrigin::Medium(x), Some(m), LightStrategy::Native, sampler, |ls| {
        let pdf = ls.pdf();
        if !(pdf > 0.0) {
            return Color::BLACK;
        }
        ls.radiance * (medium.phase.eval(wi, ls.wi) / pdf)
    });
    if ss.is_black() {
        return Color::BLACK;
    }
    medium.transmittance(o, d, t, sampler) * sigma_s(medium, x) * ss * (1.0 / pdf_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The equiangular density integrates to one over the segment and is the derivative of the
    /// sampled distance's CDF (midpoint rule against the inverse map).
    #[test]
    fn equiangular_density_normalised_and_consistent() {
        let o = Vec3::new(0.1, -0.2, 0.3);
        let d = Vec3::new(0.6, 0.0, 0.8);
        for (y, t_end) in
            [(Vec3::new(1.0, 0.5, 1.0), 3.0f32), (Vec3::new(-2.0, 0.05, 0.0), 1.5), (Vec3::new(3.0, 0.01, 4.0), 10.0)]
        {
            let n = 20_000;
            let mut integral = 0.0f64;
            for i in 0..n {
                let t = (i as f32 + 0.5) / n as f32 * t_end;
                // The density at t from the formula, through a sample landing there.
                let delta = (y - o).dot(d);
                let dist = (y - o - d * delta).length();
                let span = ((t_end - delta) / dist).atan() - (-delta / dist).atan();
                let u = (((t - delta) / dist).atan() - (-delta / dist).atan()) / span;
                let (ts, pdf) = sample_equiangular(o, d, t_end, y, u).unwrap();
                assert!((ts - t).abs() < 1e-3 * t_end, "{ts} vs {t}");
                integral += pdf as f64 * (t_end / n as f32) as f64;
            }
            assert!((integral - 1.0).abs() < 1e-3, "∫ pdf = {integral}");
            // A histogram of samples against the density (chi-square-free check: 8 bins).
            let bins = 8;
            let mut hist = vec![0u32; bins];
            let m = 80_000;
            for i in 0..m {
                let (t, _) = sample_equiangular(o, d, t_end, y, (i as f32 + 0.5) / m as f32).unwrap();
                hist[((t / t_end * bins as f32) as usize).min(bins - 1)] += 1;
            }
            for (b, &c) in hist.iter().enumerate() {
                let (a, z) = (b as f32 / bins as f32 * t_end, (b + 1) as f32 / bins as f32 * t_end);
                let k = 400;
                let expected: f64 = (0..k)
                    .map(|j| {
                        let t = a + (j as f32 + 0.5) / k as f32 * (z - a);
                        let delta = (y - o).dot(d);
                        let dist = (y - o - d * delta).length();
                        let span = ((t_end - delta) / dist).atan() - (-delta / dist).atan();
                        (dist / (span * (dist * dist + (t - delta) * (t - delta)))) as f64 * ((z - a) / k as f32) as f64
                    })
                    .sum();
                let got = c as f64 / m as f64;
                assert!((got - expected).abs() < 2e-3, "bin {b}: {got} vs {expected}");
            }
        }
        // On the line: no density.
        assert!(sample_equiangular(o, d, 2.0, o + d, 0.5).is_none());
    }
}
