//! Ray marching along a medium segment (Jensen & Christensen 1998, §4.2): single scattering by
//! a light sample at jittered steps, weighted by the transmittance up to each step, plus what
//! the caller adds at each point (the volume photon map's estimate). Shared by `photonmapper`'s
//! volume estimate (`integrator::photon_map::volume`) and the progressive point estimate in
//! media (`progressive::volume`).

use super::{next_event_in, LightStrategy, NeeOrigin};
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
