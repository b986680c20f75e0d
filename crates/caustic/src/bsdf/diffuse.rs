//! `diffuse` — Lambertian reflection.
//!
//! | parameter   | type           | default | meaning |
//! |-------------|----------------|---------|---------|
//! | reflectance | spectrum/texture | 0.5   | albedo ρ, f = ρ/π |

use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Texture,
}

impl Diffuse {
    pub fn new(reflectance: Texture) -> Diffuse {
        Diffuse { reflectance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        if si.wi.z <= 0.0 || wo.z <= 0.0 {
            return Color::BLACK;
        }
        self.reflectance.eval(si) * (INV_PI * wo.z)
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        Self::density(si.wi, wo)
    }

    /// Density of sampling `wo` from `wi`.
    #[inline]
    fn density(wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 0.0;
        }
        warp::cosine_hemisphere_pdf(wo)
    }

    /// `eval`, `pdf` of `wo` and the reverse `pdf` (of `si.wi` arriving from `wo`) in one call,
    /// bit-identical to the three.
    #[inline]
    pub fn eval_pdfs(&self, si: &SurfaceInteraction, wo: Vec3) -> (Color, f32, f32) {
        (self.eval(TransportMode::Radiance, si, wo), Self::density(si.wi, wo), Self::density(wo, si.wi))
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, _u1: f32, u2: Vec2) -> Option<LocalSample> {
        if si.wi.z <= 0.0 {
            return None;
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        if pdf <= 0.0 {
            return None;
        }
        Some(LocalSample { wo, pdf, weight: self.reflectance.eval(si), eta: 1.0, flags: BsdfFlags::DIFFUSE_REFLECTION })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared evaluation equals `eval`, `pdf` and the reverse `pdf` bit for bit, on both
    /// sides of the surface.
    #[test]
    fn eval_pdfs_is_the_three_calls() {
        let b = Diffuse::new(Texture::constant(0.7));
        let mut rng = crate::math::Sampler::new(5, 0, 0, 0);
        let mut dir = || Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, rng.next_1d() - 0.4).normalize();
        let mode = TransportMode::Importance;
        for _ in 0..10_000 {
            let (wi, wo) = (dir(), dir());
            let si = SurfaceInteraction::with_local_frame(wi);
            let (f, fwd, rev) = b.eval_pdfs(&si, wo);
            assert_eq!(f.r.to_bits(), b.eval(mode, &si, wo).r.to_bits());
            assert_eq!(fwd.to_bits(), b.pdf(mode, &si, wo).to_bits());
            assert_eq!(rev.to_bits(), b.pdf(mode, &SurfaceInteraction::with_local_frame(wo), wi).to_bits());
        }
    }
}
