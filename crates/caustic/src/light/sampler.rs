//! Light selection. Two distributions over `Scene::lights`:
//! * [`LightSampler::next_event`] for next-event estimation: pbrt-v4's `BVHLightSampler` rule
//!   (Pharr et al., *Physically Based Rendering*, 4th ed., §12.6.3): each light at infinity
//!   with power is chosen with probability 1 / (n_infinite + 1) — by count, the finite lights
//!   counting as one more — and the finite lights share the rest in proportion to power
//!   (all of it when there are no infinite lights, nothing when there are no finite ones).
//!   Power alone gives a constant sky, whose "power" is that of a sphere around the whole
//!   scene, nearly all selections even where a small spot light lights what the camera sees
//!   (Mitsuba 3's `spot_direct` test: sky 0.993, spot 0.0068).
//!   At a receiver ([`LightSampler::sample_at`], [`LightSampler::pmf_at`]: the unidirectional
//!   estimators), the finite lights' share is split by each light's importance there instead
//!   of by power alone ([`super::bounds`], pbrt-v4's `LightBounds::Importance`): distance,
//!   the emitter's orientation, a spot's cone and the receiver's cosine. A light that cannot
//!   reach the receiver is not chosen. Mitsuba 3 chooses uniformly; power alone gave a 16 m²
//!   ceiling light a tenth of the choices where it, not a point light below, lights the
//!   surface (mitsuba-data `roughplastic`: 3.4× Mitsuba's per-pixel variance in a tenth of
//!   the pixels). With more than [`MAX_SPATIAL_LIGHTS`] finite lights the O(n) evaluation
//!   is not done and selection stays by power (a light BVH, pbrt-v4's `BVHLightSampler`,
//!   is what many-light scenes need).
//!   The bidirectional family keeps the receiver-free rule: its MIS weights need the
//!   selection probability of a light subpath's start before a receiver exists
//!   (`LightStrategy::Area`).
//! * [`LightSampler::power`] for emission (photons, light subpaths): flux is what those
//!   paths distribute, so selection stays proportional to it.
//!
//! Every density that stands for "next-event estimation would choose this light" (MIS of
//! emission found by BSDF sampling, p_direct of the bidirectional family) uses
//! `Scene::light_sampler`; every one that stands for "a light path starts here" uses
//! `Scene::emission_sampler`.

use super::bounds::{LightBounds, Receiver};
use super::Light;
use crate::math::Distribution1D;
use crate::shape::{Geometry, Shape};
use glam::Vec3;

/// At most this many finite lights are weighed one by one at each receiver.
pub const MAX_SPATIAL_LIGHTS: usize = 32;

#[derive(Clone, Debug)]
pub struct LightSampler {
    distribution: Distribution1D,
    /// The finite lights' bounds for selection at a receiver (empty: by power alone; also
    /// with fewer than two finite lights, where the split cannot change anything).
    spatial: Vec<(u32, LightBounds)>,
    /// Light index → its position in `spatial` (u32::MAX: a light at infinity or none).
    slot: Vec<u32>,
    /// The probability that `distribution` chooses a finite light.
    finite_share: f32,
}

impl LightSampler {
    /// Power-proportional selection; lights with zero power are never chosen.
    pub fn power(lights: &[Light], shapes: &[Shape]) -> LightSampler {
        let w: Vec<f32> = lights.iter().map(|l| l.power(shapes).average()).collect();
        LightSampler::global(Distribution1D::new(&w))
    }

    fn global(distribution: Distribution1D) -> LightSampler {
        LightSampler { distribution, spatial: Vec::new(), slot: Vec::new(), finite_share: 0.0 }
    }

    /// Next-event selection (pbrt-v4's rule, module docs): lights at infinity by count with
    /// the finite lights as one more, the finite lights by power among themselves. Lights
    /// with zero power are never chosen.
    pub fn next_event(lights: &[Light], shapes: &[Shape]) -> LightSampler {
        let power: Vec<f64> = lights.iter().map(|l| (l.power(shapes).average() as f64).max(0.0)).collect();
        let is_used = |i: usize| power[i] > 0.0 && power[i].is_finite();
        let n_infinite = (0..lights.len()).filter(|&i| lights[i].is_infinite() && is_used(i)).count();
        let finite_power: f64 =
            (0..lights.len()).filter(|&i| !lights[i].is_infinite() && is_used(i)).map(|i| power[i]).sum();
        let slots = n_infinite as f64 + if finite_power > 0.0 { 1.0 } else { 0.0 };
        let w: Vec<f32> = (0..lights.len())
            .map(|i| {
                if !is_used(i) {
                    0.0
                } else if lights[i].is_infinite() {
                    (1.0 / slots) as f32
                } else {
                    (power[i] / finite_power / slots) as f32
                }
            })
            .collect();
        let distribution = Distribution1D::new(&w);
        let finite: Vec<usize> = (0..lights.len()).filter(|&i| !lights[i].is_infinite() && is_used(i)).collect();
        if finite.len() < 2 || finite.len() > MAX_SPATIAL_LIGHTS {
            return LightSampler::global(distribution);
        }
        let mut slot = vec![u32::MAX; lights.len()];
        let mut spatial = Vec::with_capacity(finite.len());
        for &i in &finite {
            slot[i] = spatial.len() as u32;
            spatial.push((i as u32, bounds_of(&lights[i], shapes, power[i] as f32)));
        }
        let finite_share = finite.iter().map(|&i| distribution.discrete_pdf(i)).sum();
        LightSampler { distribution, spatial, slot, finite_share }
    }

    pub fn uniform(n: usize) -> LightSampler {
        LightSampler::global(Distribution1D::new(&vec![1.0; n]))
    }

    /// The importance of every finite light at `r` (into `w`) and their sum.
    #[inline]
    fn importances(&self, r: &Receiver, w: &mut [f32; MAX_SPATIAL_LIGHTS]) -> f32 {
        let mut total = 0.0;
        for (k, (_, b)) in self.spatial.iter().enumerate() {
            w[k] = b.importance(r);
            total += w[k];
        }
        total
    }

    /// [`LightSampler::sample`] at a receiver (module docs): lights at infinity as there, the
    /// finite lights' share split by their importance at `r` (by power where none has any).
    /// With at most one finite light this is `sample`, bit for bit.
    #[inline]
    pub fn sample_at(&self, r: &Receiver, u: f32) -> Option<(usize, f32, f32)> {
        let (i, p, ur) = self.sample(u)?;
        if self.spatial.is_empty() || self.slot[i] == u32::MAX {
            return Some((i, p, ur));
        }
        // The finite group was chosen; `ur` locates the choice within it by power. Re-find
        // the group's own uniform variate, then choose by importance.
        let mut w = [0.0f32; MAX_SPATIAL_LIGHTS];
        let total = self.importances(r, &mut w);
        if !(total > 0.0) || !total.is_finite() {
            return Some((i, p, ur));
        }
        let cum_before: f32 = self.spatial[..self.slot[i] as usize]
            .iter()
            .map(|(l, _)| self.distribution.discrete_pdf(*l as usize))
            .sum();
        let v = ((cum_before + ur * p) / self.finite_share).clamp(0.0, 0.99999994);
        let target = v * total;
        let mut acc = 0.0;
        let last = self.spatial.len() - 1;
        for (k, (l, _)) in self.spatial.iter().enumerate() {
            if w[k] > 0.0 && (target < acc + w[k] || k == last) {
                let vr = ((target - acc) / w[k]).clamp(0.0, 0.99999994);
                return Some((*l as usize, self.finite_share * (w[k] / total), vr));
            }
            acc += w[k];
        }
        // Rounding left the target past the last light with importance: take that one.
        let k = (0..self.spatial.len()).rev().find(|&k| w[k] > 0.0)?;
        Some((self.spatial[k].0 as usize, self.finite_share * (w[k] / total), 0.5))
    }

    /// The probability that [`LightSampler::sample_at`] chooses `light` at `r`.
    #[inline]
    pub fn pmf_at(&self, r: &Receiver, light: usize) -> f32 {
        if self.spatial.is_empty() || light >= self.slot.len() || self.slot[light] == u32::MAX {
            return self.pmf(light);
        }
        let mut w = [0.0f32; MAX_SPATIAL_LIGHTS];
        let total = self.importances(r, &mut w);
        if !(total > 0.0) || !total.is_finite() {
            return self.pmf(light);
        }
        self.finite_share * (w[self.slot[light] as usize] / total)
    }

    /// (light index, selection probability, remapped u).
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.distribution.is_empty() {
            return None;
        }
        let (i, p, ur) = self.distribution.sample_discrete(u);
        if p > 0.0 {
            Some((i, p, ur))
        } else {
            None
        }
    }

    #[inline]
    pub fn pmf(&self, light: usize) -> f32 {
        if self.distribution.is_empty() {
            0.0
        } else {
            self.distribution.discrete_pdf(light)
        }
    }
}

/// [`LightBounds`] of a finite light with power `phi`.
fn bounds_of(light: &Light, shapes: &[Shape], phi: f32) -> LightBounds {
    match light {
        Light::Area(a) => {
            let shape = &shapes[a.shape as usize];
            let (w, cos_theta_o) = normal_cone(&shape.geometry);
            LightBounds::new(shape.bounds(), phi, w, cos_theta_o, 0.0, true)
        }
        Light::Point(l) => LightBounds::point(l.position, phi),
        // φ of a cone light: its intensity over the whole sphere, as a point light of the
        // same intensity (pbrt-v4's `SpotLight::Bounds`), so the cone's width is counted once,
        // by the cone.
        Light::Spot(l) => {
            let solid_angle = 2.0 * crate::math::PI * (1.0 - l.cos_cutoff);
            let phi = if solid_angle > 0.0 { phi / solid_angle * 4.0 * crate::math::PI } else { phi };
            LightBounds::cone(l.position, phi, l.frame.n, l.cos_cutoff)
        }
        Light::Projector(l) => {
            // The frustum's corner direction bounds its cone.
            let cos_corner = 1.0 / (1.0 + l.tan_half.length_squared()).sqrt();
            let solid_angle = 2.0 * crate::math::PI * (1.0 - cos_corner);
            let phi = if solid_angle > 0.0 { phi / solid_angle * 4.0 * crate::math::PI } else { phi };
            LightBounds::cone(l.position, phi, l.axis, cos_corner)
        }
        // Not reached (lights at infinity are not weighed at receivers); a bound that never
        // excludes anything.
        _ => LightBounds::point(Vec3::ZERO, phi),
    }
}

/// The axis and cosine of the half-angle of a cone around ±(every geometric normal) of the
/// shape (bounds are two-sided, module docs of [`super::bounds`]); (z, −1) when the normals
/// point every way.
fn normal_cone(g: &Geometry) -> (Vec3, f32) {
    match g {
        Geometry::Disk(d) => (d.normal(), 1.0),
        Geometry::Mesh(m) => {
            let face = |t: &[u32; 3]| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                (b - a).cross(c - a)
            };
            // Area-weighted axis, each face turned into the axis' hemisphere (two-sided).
            let mut axis = Vec3::ZERO;
            for t in &m.indices {
                let n = face(t);
                axis += if axis.dot(n) < 0.0 { -n } else { n };
            }
            let Some(axis) = axis.try_normalize() else { return (Vec3::Z, -1.0) };
            let mut cos_o = 1.0f32;
            for t in &m.indices {
                if let Some(n) = face(t).try_normalize() {
                    cos_o = cos_o.min(n.dot(axis).abs());
                }
            }
            // Rounding: widen a planar cone a little.
            (axis, (cos_o - 1e-4).clamp(-1.0, 1.0))
        }
        Geometry::Sphere(_) | Geometry::Cylinder(_) => (Vec3::Z, -1.0),
    }
}
